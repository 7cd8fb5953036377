/* quadmpc: the dual (Goldfarb-Idnani) method of the axis solver (qmpc_x_axis.c).
 * A part of that one translation unit, included once by it after its types and
 * macros, so that the hot loops stay inline: static functions, not a header to
 * include anywhere else. */
#ifndef QMPC_X_AXIS_DUAL_H
#define QMPC_X_AXIS_DUAL_H
#ifndef QMPC_X_AXIS_C
#error "qmpc_x_axis_dual.h is a part of qmpc_x_axis.c"
#endif

/* ------------------------------------------------------------------------ the dual method */

/* Goldfarb-Idnani from the current pair (x, active set): min 1/2 |x - x_start|^2 over the
 * space's constraints. *iterations counts active-set changes against the cap. */
INLINE qmpc_status_t gi_run(gi_t *s, int space, int *iterations, int first_p)
{
    const int nv = space == QMPC_X_SPACE_RELAXED ? NV : NX;
    qmpc_p_real n[NV], d1[NV], z[NV], r[NV];
    for (;;) {
        int p;
        if (first_p >= 0) {
            p = first_p;
            first_p = -1;
        } else if (space == QMPC_X_SPACE_JERK) {
            p = most_violated_jerk(s);
        } else if (space == QMPC_X_SPACE_RELAXED) {
            qmpc_p_real relax[NM];
            relaxations(s->x, relax);
            p = most_violated(s, relax);
        } else {
            p = most_violated(s, 0);
        }
        if (p < 0) {
            return QMPC_SOLVED;
        }
        const qmpc_p_real nn = normal_of(space, p, n);
        s->u[s->q] = ZERO;
        for (;;) {
            int i, k, kdrop = -1, have_t1 = 0, have_t2 = 0;
            qmpc_p_real t1 = ZERO, t2 = ZERO, t, zz;
            if (*iterations >= QMPC_X_MAX_ITER) {
                return QMPC_MAX_ITER;
            }
            zz = direction(s, nv, n, nn, d1, z);
            back_solve(s, d1, r);
            for (k = 0; k < s->q; ++k) {             /* dual step length */
                if (r[k] > QMPC_X_TOL_DEP) {
                    const qmpc_p_real tk = s->u[k] / r[k];
                    if (!have_t1 || tk < t1) {
                        t1 = tk;
                        kdrop = k;
                        have_t1 = 1;
                    }
                }
            }
            if (s->q < nv && zz > QMPC_X_TOL_DEP) {  /* primal step length */
                t2 = -constraint_slack(s, space, p) / zz;
                if (t2 < ZERO) {
                    t2 = ZERO;
                }
                have_t2 = 1;
            }
            if (!have_t1 && !have_t2) {
                return QMPC_INFEASIBLE;
            }
            *iterations += 1;
            t = (have_t2 && (!have_t1 || t2 <= t1)) ? t2 : t1;
            if (!QMPC_P_ISFINITE(t) || (!(have_t2 && t == t2) && kdrop < 0)) {
                /* overflow in the data (finite inputs near the real range's end): no
                 * meaningful step exists; the caller returns a safe jerk */
                return QMPC_MAX_ITER;
            }
            if (have_t2) {
                QMPC_X_UNROLL
                for (i = 0; i < nv; ++i) {
                    s->x[i] += t * z[i];
                }
            }
            for (k = 0; k < s->q; ++k) {
                s->u[k] -= t * r[k];
            }
            s->u[s->q] += t;
            if (have_t2 && t == t2) {
                append(s, nv, p, d1, z, zz);
                break;
            }
            drop(s, nv, kdrop);
        }
    }
}

static qmpc_status_t gi_run_hard(gi_t *s, int *iterations, int first_p)
{
    return gi_run(s, QMPC_X_SPACE_HARD, iterations, first_p);
}

static qmpc_status_t gi_run_relaxed(gi_t *s, int *iterations)
{
    return gi_run(s, QMPC_X_SPACE_RELAXED, iterations, -1);
}

static qmpc_status_t gi_run_jerk(gi_t *s, int *iterations)
{
    return gi_run(s, QMPC_X_SPACE_JERK, iterations, -1);
}

/* Append the constraints ids[0..count) to the factor, skipping every invalid one (out of
 * range, row already active, infinite bound) and every one dependent on those before it. */
INLINE void gi_factor(gi_t *s, int space, const short *ids, int count)
{
    const int nv = space == QMPC_X_SPACE_RELAXED ? NV : NX;
    qmpc_p_real n[NV], d1[NV], z[NV];
    int a;
    for (a = 0; a < count && s->q < nv; ++a) {
        const int id = ids[a];
        qmpc_p_real zz;
        if (id < 0 || id >= 2 * NM || s->pen[id >> 1] != ZERO) {
            continue;
        }
        if (!QMPC_P_ISFINITE((id & 1) ? s->hi[id >> 1] : s->lo[id >> 1])) {
            continue;
        }
        zz = direction(s, nv, n, normal_of(space, id, n), d1, z);
        if (s->q < nv && zz > QMPC_X_TOL_DEP) {
            append(s, nv, id, d1, z, zz);
        }
    }
}

/* Start from the constraints ids[0..count) (gi_factor), then x is the minimum-norm point on
 * them as equalities (x = Q y, R^T y = b) and u = R^-1 y its multipliers; the most negative
 * is dropped until u >= 0. The result is a valid starting pair of the dual method. */
INLINE void gi_reform(gi_t *s, int space, const short *ids, int count, int *iterations)
{
    const int nv = space == QMPC_X_SPACE_RELAXED ? NV : NX;
    qmpc_p_real y[NV];
    int i, j, k;
    gi_factor(s, space, ids, count);
    for (;;) {
        qmpc_p_real umin = ZERO;
        int kmin = -1;
        for (j = 0; j < s->q; ++j) {                /* R^T y = b */
            const int id = s->act[j];
            qmpc_p_real acc = (id & 1) ? -s->hi[id >> 1] : s->lo[id >> 1];
            for (i = 0; i < j; ++i) {
                acc -= s->R[j][i] * y[i];
            }
            y[j] = acc / s->R[j][j];
        }
        back_solve(s, y, s->u);                     /* u = R^-1 y */
        for (k = 0; k < s->q; ++k) {
            if (s->u[k] < umin) {
                umin = s->u[k];
                kmin = k;
            }
        }
        if (kmin < 0) {
            break;
        }
        s->u[s->q] = ZERO;
        drop(s, nv, kmin);
        *iterations += 1;
    }
    for (i = 0; i < nv; ++i) {                      /* x = Q y */
        qmpc_p_real acc = ZERO;
        for (j = 0; j < s->q; ++j) {
            acc += s->Q[j][i] * y[j];
        }
        s->x[i] = acc;
    }
}

/* Gram entry n_a . n_b of two phase-1 constraints. */
INLINE qmpc_p_real gram(int ida, int idb)
{
    const int ra = ida >> 1, rb = idb >> 1;
#if QMPC_X_HAVE_GRAM
    const qmpc_p_real g = QMPC_X_GRAM[ra][rb];
#else
    qmpc_p_real g = G_AT(ra, 0) * G_AT(rb, 0);
    int k;
    for (k = 1; k < NX; ++k) {
        g += G_AT(ra, k) * G_AT(rb, k);
    }
#endif
    return ((ida ^ idb) & 1) ? -g : g;
}

/* Warm fast path of phase 1: the previous active set as equalities, from the Cholesky factor
 * of its Gram matrix (no QR factor). The constraint with the most negative multiplier is
 * dropped until u >= 0, as gi_reform does. Succeeds (returns 1, with x = N_A u, u, act and
 * pen set, q constraints and no QR factor) only if the ids are valid and distinct, the factor
 * is well conditioned and every active row is tight at x within the tolerance: then (x, A)
 * is a valid starting pair of the dual method whatever the state held. Returns -1 if every
 * constraint was dropped (the cold start) and 0 otherwise, with s as it was. */
/* warm_fast_start's work; on 0, *marked rows of ids[] are still marked in s->pen (the
 * caller clears them and x). */
static int warm_fast_core(gi_t *s, const short *ids_in, int count, short ids[NX], int *marked,
                          int *iterations)
{
    qmpc_p_real L[NX][NX], b[NX], y[NX], u[NX];
    int a, c, k, i, drops = 0;
    if (count <= 0 || count > NX) {
        return 0;
    }
    for (a = 0; a < count; ++a) {
        const int id = ids_in[a];
        if (id < 0 || id >= 2 * NM || s->pen[id >> 1] != ZERO) {
            for (c = 0; c < a; ++c) {
                s->pen[ids[c] >> 1] = ZERO;
            }
            return 0;
        }
        ids[a] = (short)id;
        b[a] = (id & 1) ? -s->hi[id >> 1] : s->lo[id >> 1];
        s->pen[id >> 1] = -QMPC_P_INF;       /* marks the row (distinctness); kept on success */
        if (!QMPC_P_ISFINITE(b[a])) {
            *marked = a + 1;
            return 0;
        }
    }
    for (;;) {
        int kmin = -1;
        qmpc_p_real umin = ZERO;
        for (a = 0; a < count; ++a) {        /* K_A = L L^T */
            for (c = 0; c <= a; ++c) {
                qmpc_p_real acc = gram(ids[a], ids[c]);
                for (k = 0; k < c; ++k) {
                    acc -= L[a][k] * L[c][k];
                }
                if (c < a) {
                    L[a][c] = acc / L[c][c];
                } else if (acc > QMPC_X_PIVOT_MIN) {
                    L[a][a] = QMPC_P_SQRT(acc);
                } else {
                    *marked = count;
                    return 0;
                }
            }
        }
        for (a = 0; a < count; ++a) {        /* L y = b */
            qmpc_p_real acc = b[a];
            for (k = 0; k < a; ++k) {
                acc -= L[a][k] * y[k];
            }
            y[a] = acc / L[a][a];
        }
        for (a = count - 1; a >= 0; --a) {   /* L^T u = y */
            qmpc_p_real acc = y[a];
            for (k = a + 1; k < count; ++k) {
                acc -= L[k][a] * u[k];
            }
            u[a] = acc / L[a][a];
            if (u[a] < umin) {
                umin = u[a];
                kmin = a;
            }
        }
        if (kmin < 0) {
            break;
        }
        s->pen[ids[kmin] >> 1] = ZERO;       /* drop the most negative multiplier */
        for (a = kmin; a < count - 1; ++a) {
            ids[a] = ids[a + 1];
            b[a] = b[a + 1];
        }
        count -= 1;
        drops += 1;
        if (count == 0) {
            *iterations += drops;
            return -1;                       /* nothing left: the cold start */
        }
    }
    for (i = 0; i < NX; ++i) {               /* x = N_A u, from the constant rows */
        s->x[i] = ZERO;
    }
    for (a = 0; a < count; ++a) {
        const qmpc_p_real *g = QMPC_X_G_ROW[ids[a] >> 1];
        const qmpc_p_real ua = (ids[a] & 1) ? -u[a] : u[a];
        QMPC_X_UNROLL
        for (i = 0; i < NX; ++i) {
            s->x[i] += ua * g[i];
        }
    }
    for (a = 0; a < count; ++a) {            /* every active row tight */
        const int id = ids[a];
        const qmpc_p_real v = row_dot(id >> 1, s->x);
        const qmpc_p_real r = (id & 1) ? (s->hi[id >> 1] - v) : (v - s->lo[id >> 1]);
        if (!(QMPC_P_FABS(r) <= QMPC_X_TOL_FEAS)) {
            *marked = count;
            return 0;
        }
    }
    for (a = 0; a < count; ++a) {
        s->act[a] = ids[a];
        s->u[a] = u[a];
    }
    s->q = count;
    *iterations += drops;
    return 1;
}

static int warm_fast_start(gi_t *s, const short *ids_in, int count, int *iterations)
{
    short ids[NX];
    int marked = 0, a, i;
    const int r = warm_fast_core(s, ids_in, count, ids, &marked, iterations);
    if (r == 0) {
        for (a = 0; a < marked; ++a) {
            s->pen[ids[a] >> 1] = ZERO;
        }
        for (i = 0; i < NX; ++i) {
            s->x[i] = ZERO;
        }
    }
    return r;
}

static void gi_reform_hard(gi_t *s, const short *ids, int count, int *iterations)
{
    gi_reform(s, QMPC_X_SPACE_HARD, ids, count, iterations);
}

static void gi_reform_relaxed(gi_t *s, const short *ids, int count, int *iterations)
{
    gi_reform(s, QMPC_X_SPACE_RELAXED, ids, count, iterations);
}

static void gi_clear_active(gi_t *s)
{
    int k;
    for (k = 0; k < s->q; ++k) {
        s->pen[s->act[k] >> 1] = ZERO;
    }
    s->q = 0;
}

static void gi_zero_x(gi_t *s)
{
    int i;
    for (i = 0; i < NV; ++i) {
        s->x[i] = ZERO;
    }
}

#endif /* QMPC_X_AXIS_DUAL_H */
