/* quadmpc: the constraint rows and the violation scan of the axis solver (qmpc_x_axis.c).
 * A part of that one translation unit, included once by it after its types and
 * macros, so that the hot loops stay inline: static functions, not a header to
 * include anywhere else. */
#ifndef QMPC_X_AXIS_ROWS_H
#define QMPC_X_AXIS_ROWS_H
#ifndef QMPC_X_AXIS_C
#error "qmpc_x_axis_rows.h is a part of qmpc_x_axis.c"
#endif

/* ------------------------------------------------------------------------ constraint rows */

/* g_row . x over the d-coordinates, from the block's first nonzero column, in column order:
 * exactly the value the scan computes for that row in either layout. */
INLINE qmpc_p_real row_dot(int row, const qmpc_p_real *x)
{
    const int k0 = QMPC_X_G_K0_MAX == 0 ? 0 : QMPC_X_G_K0[row >> 2];
    qmpc_p_real acc = G_AT(row, k0) * x[k0];
    int k;
    QMPC_X_UNROLL
    for (k = k0 + 1; k < NX; ++k) {
        acc += G_AT(row, k) * x[k];
    }
    return acc;
}

/* c_row . x in jerk space (phase B), over the row's nonzero columns. */
static qmpc_p_real jerk_row_dot(int row, const qmpc_p_real *x)
{
    const int k1 = QMPC_X_CB_K1[row];
    int k = QMPC_X_CB_K0[row];
    qmpc_p_real acc = QMPC_X_C_HAT[row][k] * x[k];
    for (++k; k <= k1; ++k) {
        acc += QMPC_X_C_HAT[row][k] * x[k];
    }
    return acc;
}

/* Dense normal of constraint id, written n . x >= b (nv entries); returns |n|^2 (the rows
 * are unit-norm; in phase 2 the slack entry adds to it). */
INLINE qmpc_p_real normal_of(int space, int id, qmpc_p_real n[NV])
{
    const int row = id >> 1;
    const qmpc_p_real sign = (id & 1) ? -ONE : ONE;
    int k;
    if (space == QMPC_X_SPACE_JERK) {
        QMPC_X_UNROLL
        for (k = 0; k < NX; ++k) {
            n[k] = sign * QMPC_X_C_HAT[row][k];
        }
        return ONE;
    }
    QMPC_X_UNROLL
    for (k = 0; k < NX; ++k) {
        n[k] = sign * G_AT(row, k);
    }
    if (space == QMPC_X_SPACE_RELAXED) {
        const qmpc_p_real c = QMPC_X_SLACK_COEF[row];
        for (k = NX; k < NV; ++k) {
            n[k] = ZERO;
        }
        if (QMPC_X_KIND[row] < QMPC_X_NS) {
            n[NX + QMPC_X_KIND[row]] = c;
        }
        return ONE + c * c;
    }
    return ONE;
}

/* Relaxation of a row by the slacks (phase 2 only; the same product as relaxations()). */
INLINE qmpc_p_real row_relax(int space, int row, const qmpc_p_real *x)
{
    if (space == QMPC_X_SPACE_RELAXED) {
        const int kind = QMPC_X_KIND[row];
        return QMPC_X_SLACK_COEF[row] * (kind < QMPC_X_NS ? x[NX + kind] : ZERO);
    }
    return ZERO;
}

/* Constraint value n . x - b (>= 0 when satisfied). */
INLINE qmpc_p_real constraint_slack(const gi_t *s, int space, int id)
{
    const int row = id >> 1;
    const qmpc_p_real gx = space == QMPC_X_SPACE_JERK ? jerk_row_dot(row, s->x) : row_dot(row, s->x);
    const qmpc_p_real relax = row_relax(space, row, s->x);
    return (id & 1) ? (s->hi[row] - gx + relax) : (gx - s->lo[row] + relax);
}

/* Slack relaxation of every row in phase 2: SLACK_COEF[r] * sigma[kind(r)], the jerk rows
 * (coefficient 0) relaxed by 0. */
static void relaxations(const qmpc_p_real *x, qmpc_p_real relax[NM])
{
    qmpc_p_real sig[4];
    int r;
    sig[0] = x[NX];
    sig[1] = x[NX + 1];
    sig[2] = x[NX + 2];
    sig[3] = ZERO;
    for (r = 0; r < NM; ++r) {
        relax[r] = QMPC_X_SLACK_COEF[r] * sig[QMPC_X_KIND[r]];
    }
}

/* Most violated inactive constraint of the jerk-space rows (phase B), or -1. */
static int most_violated_jerk(const gi_t *s)
{
    qmpc_p_real worst = QMPC_X_TOL_FEAS;
    int r, best = -1;
    for (r = 0; r < NM; ++r) {
        qmpc_p_real v, elo, ehi;
        if (s->pen[r] != ZERO) {
            continue;
        }
        v = jerk_row_dot(r, s->x);
        elo = s->lo[r] - v;
        ehi = v - s->hi[r];
        if (elo > worst) {
            worst = elo;
            best = 2 * r + SIDE_LO;
        }
        if (ehi > worst) {
            worst = ehi;
            best = 2 * r + SIDE_HI;
        }
    }
    return best;
}

#if QMPC_X_STRUCTURED_SCAN
/* Every row value g_r . x at once (scan order v, a, j, p), for long horizons: the rows are
 * C R^-1 / ||C R^-1 row||, so with w = R^-1 x (upper triangular) each value is the response
 * of the triple integrator from rest to the jerk sequence w, divided by the row norm:
 * O(N^2 / 2 + N) operations instead of O(4 N^2). */
static void row_values_structured(const qmpc_p_real *x, qmpc_p_real vals[NM])
{
    qmpc_p_real w[QMPC_P_N];
    qmpc_p_real p = ZERO, v = ZERO, a = ZERO;
    int k, j;
    for (k = 0; k < QMPC_P_N; ++k) {
        qmpc_p_real acc = QMPC_X_RINV[k][k] * x[k];
        QMPC_X_UNROLL
        for (j = k + 1; j < QMPC_P_N; ++j) {
            acc += QMPC_X_RINV[k][j] * x[j];
        }
        w[k] = acc;
    }
    for (k = 0; k < QMPC_P_N; ++k) {
        const qmpc_p_real wk = w[k];
        p = ((p + v * QMPC_X_DT1) + a * QMPC_X_DT2H) + wk * QMPC_X_DT3S;
        v = (v + a * QMPC_X_DT1) + wk * QMPC_X_DT2H;
        a = a + wk * QMPC_X_DT1;
        vals[k] = v * QMPC_X_BND_S[k];
        vals[QMPC_P_N + k] = a * QMPC_X_BND_S[QMPC_P_N + k];
        vals[2 * QMPC_P_N + k] = wk * QMPC_X_BND_S[2 * QMPC_P_N + k];
        vals[3 * QMPC_P_N + k] = p * QMPC_X_BND_S[3 * QMPC_P_N + k];
    }
}
#endif

/* Most violated inactive d-space constraint (by more than the tolerance), or -1; relax is
 * null in phase 1. Violation of row r: e = max(lo - v - relax, v - hi - relax), v = g_r . x;
 * the first row with the largest e wins (every code path below picks the same one). */
#if QMPC_X_USE_SSE2
static int most_violated(gi_t *s, const qmpc_p_real *relax)
{
    qmpc_p_real vals[NM], viol[NM], wl[VW];
    vreal xb[NX], w = V_SET1(-QMPC_P_INF);
    const int nb = s->n_scan >> 2;
    qmpc_p_real wmax;
    int b, k, v, r;
#if QMPC_X_STRUCTURED_SCAN
    row_values_structured(s->x, vals);
    (void)xb;
    (void)k;
    for (b = 0; b < nb; ++b) {
        for (v = 0; v < VPB; ++v) {
            const int r0 = 4 * b + VW * v;
            const vreal acc = V_LOAD(vals + r0);
            vreal elo = V_SUB(V_LOAD(s->lo + r0), acc), ehi = V_SUB(acc, V_LOAD(s->hi + r0)), e;
            if (relax != 0) {
                const vreal rel = V_LOAD(relax + r0);
                elo = V_SUB(elo, rel);
                ehi = V_SUB(ehi, rel);
            }
            e = V_ADD(V_MAX(elo, ehi), V_LOAD(s->pen + r0));
            V_STORE(viol + r0, e);
            w = V_MAX(w, e);
        }
    }
#else
    QMPC_X_UNROLL
    for (k = 0; k < NX; ++k) {
        xb[k] = V_SET1(s->x[k]);
    }
    for (b = 0; b < nb; ++b) {
        const qmpc_p_real *g = &QMPC_X_G_BLK[b][0][0];
        const int k0 = QMPC_X_G_K0_MAX == 0 ? 0 : QMPC_X_G_K0[b];
        for (v = 0; v < VPB; ++v) {
            const int r0 = 4 * b + VW * v;
            vreal acc = V_MUL(V_LOAD(g + 4 * k0 + VW * v), xb[k0]), elo, ehi, e;
            QMPC_X_UNROLL
            for (k = k0 + 1; k < NX; ++k) {
                acc = V_ADD(acc, V_MUL(V_LOAD(g + 4 * k + VW * v), xb[k]));
            }
            elo = V_SUB(V_LOAD(s->lo + r0), acc);
            ehi = V_SUB(acc, V_LOAD(s->hi + r0));
            if (relax != 0) {
                const vreal rel = V_LOAD(relax + r0);
                elo = V_SUB(elo, rel);
                ehi = V_SUB(ehi, rel);
            }
            e = V_ADD(V_MAX(elo, ehi), V_LOAD(s->pen + r0));
            V_STORE(vals + r0, acc);
            V_STORE(viol + r0, e);
            w = V_MAX(w, e);
        }
    }
#endif
    V_STORE(wl, w);
    wmax = wl[0];
    for (v = 1; v < VW; ++v) {
        wmax = wl[v] > wmax ? wl[v] : wmax;
    }
    s->worst = wmax;
    if (!(wmax > QMPC_X_TOL_FEAS)) {
        return -1;
    }
    for (r = 0; viol[r] != wmax; ++r) {
    }
    {
        qmpc_p_real elo = s->lo[r] - vals[r], ehi = vals[r] - s->hi[r];
        if (relax != 0) {
            elo -= relax[r];
            ehi -= relax[r];
        }
        return 2 * r + (ehi > elo ? SIDE_HI : SIDE_LO);
    }
}
#else
static int most_violated(gi_t *s, const qmpc_p_real *relax)
{
    /* one dot product per inactive row, the iterate in registers (or, structured, all rows'
     * values at once) */
    qmpc_p_real worst = -QMPC_P_INF;
    int r, best = -1;
#if QMPC_X_STRUCTURED_SCAN
    qmpc_p_real vals[NM];
    row_values_structured(s->x, vals);
#else
    qmpc_p_real xl[NX];
    QMPC_X_UNROLL
    for (r = 0; r < NX; ++r) {
        xl[r] = s->x[r];
    }
#endif
    for (r = 0; r < s->n_scan; ++r) {
        qmpc_p_real v, elo, ehi, e;
        if (s->pen[r] != ZERO) {
            continue;
        }
#if QMPC_X_STRUCTURED_SCAN
        v = vals[r];
#else
        v = row_dot(r, xl);
#endif
        elo = s->lo[r] - v;
        ehi = v - s->hi[r];
        if (relax != 0) {
            elo -= relax[r];
            ehi -= relax[r];
        }
        e = ehi > elo ? ehi : elo;
        if (e > worst) {
            worst = e;
            best = 2 * r + (ehi > elo ? SIDE_HI : SIDE_LO);
        }
    }
    s->worst = worst;
    return worst > QMPC_X_TOL_FEAS ? best : -1;
}
#endif

#endif /* QMPC_X_AXIS_ROWS_H */
