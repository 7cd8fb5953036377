/* quadmpc: dual active-set (Goldfarb-Idnani) solver for one axis of the jerk MPC.
 *
 * The QP is solved in d-coordinates (see codegen/model.py): the cost is ||d||^2, so the
 * Hessian is the identity and the method starts at d = 0 with J = I, never factoring an
 * ill-conditioned matrix. Constraint rows lo <= g_r . d <= hi have unit-norm normals g_r
 * (the G_HAT table of the instance's data header), bounds from the CasADi-generated map
 * qp_bounds().
 *
 * Phase 1 solves the hard problem. If it is infeasible, phase 2 adds one slack per state
 * kind (position, velocity, acceleration) with a quadratic penalty; the jerk rows stay hard,
 * so phase 2 is always feasible. Work is bounded by MAX_ITER active-set changes.
 */
#include "qmpc_x_axis.h"
#include "qmpc_x_axis_data.h"
#include "qmpc_x_maps.h"

#define NV_MAX (QMPC_P_N + QMPC_X_NS)
#define SIDE_LO 0
#define SIDE_HI 1

const int qmpc_x_horizon = QMPC_P_N;
const double qmpc_x_dt = QMPC_P_DT;
const double qmpc_x_weights[4] = {QMPC_X_W_POSITION, QMPC_X_W_VELOCITY, QMPC_X_W_ACCELERATION,
                                  QMPC_X_W_JERK};
const int qmpc_x_max_iter = QMPC_X_MAX_ITER;

typedef struct {
    int nv;                          /* N (phase 1) or N + NS (phase 2) */
    int q;                           /* active constraints */
    qmpc_p_real x[NV_MAX];
    qmpc_p_real J[NV_MAX][NV_MAX];   /* J^T N_A = [R; 0], columns q.. span the free space */
    qmpc_p_real R[NV_MAX][NV_MAX];
    qmpc_p_real u[NV_MAX + 1];       /* multipliers of the active set (+ the one being added) */
    int act[NV_MAX];                 /* active constraint ids: 2 * row + side */
    signed char side_of_row[QMPC_X_M]; /* -1 inactive, else SIDE_LO / SIDE_HI */
    unsigned char rows[QMPC_X_M];      /* rows with a finite bound: the only ones to scan */
    int n_rows;
    const qmpc_p_real (*normal)[QMPC_P_N]; /* unit-norm constraint rows of this space */
    const qmpc_p_real (*normal_t)[QMPC_X_M]; /* the same, transposed (for the scan) */
    const qmpc_p_real *lo, *hi;
} gi_t;

/* Normal of one-sided constraint id = 2*row + side, written as n . x >= b. */
static void constraint_normal(const gi_t *s, int id, qmpc_p_real n[NV_MAX])
{
    const int row = id >> 1;
    const qmpc_p_real sign = (id & 1) ? QMPC_P_LIT(-1.0) : QMPC_P_LIT(1.0);
    int k;
    for (k = 0; k < QMPC_P_N; ++k) {
        n[k] = sign * s->normal[row][k];
    }
    for (k = QMPC_P_N; k < s->nv; ++k) {
        n[k] = QMPC_P_LIT(0.0);
    }
    if (s->nv > QMPC_P_N && QMPC_X_ROW_KIND[row] < QMPC_X_NS) {
        n[QMPC_P_N + QMPC_X_ROW_KIND[row]] = QMPC_X_SLACK_COEF[row];
    }
}

/* Constraint value n . x - b (>= 0 when satisfied). */
static qmpc_p_real constraint_slack(const gi_t *s, int id)
{
    const int row = id >> 1;
    qmpc_p_real gx = QMPC_P_LIT(0.0);
    int k;
    for (k = 0; k < QMPC_P_N; ++k) {
        gx += s->normal[row][k] * s->x[k];
    }
    {
        const qmpc_p_real relax = (s->nv > QMPC_P_N && QMPC_X_ROW_KIND[row] < QMPC_X_NS)
            ? QMPC_X_SLACK_COEF[row] * s->x[QMPC_P_N + QMPC_X_ROW_KIND[row]]
            : QMPC_P_LIT(0.0);
        return (id & 1) ? (s->hi[row] - gx + relax) : (gx - s->lo[row] + relax);
    }
}

static qmpc_p_real hypot2(qmpc_p_real a, qmpc_p_real b)
{
    const qmpc_p_real fa = QMPC_P_FABS(a), fb = QMPC_P_FABS(b);
    const qmpc_p_real big = fa > fb ? fa : fb;
    const qmpc_p_real small = fa > fb ? fb : fa;
    qmpc_p_real t;
    if (big == QMPC_P_LIT(0.0)) {
        return QMPC_P_LIT(0.0);
    }
    t = small / big;
    return big * QMPC_P_SQRT(QMPC_P_LIT(1.0) + t * t);
}

/* Rotate columns a, b of J by (c, s): [Ja Jb] <- [c Ja + s Jb, -s Ja + c Jb]. */
static void rotate_J_columns(gi_t *s, int a, int b, qmpc_p_real c, qmpc_p_real sn)
{
    int i;
    for (i = 0; i < s->nv; ++i) {
        const qmpc_p_real ja = s->J[i][a], jb = s->J[i][b];
        s->J[i][a] = c * ja + sn * jb;
        s->J[i][b] = -sn * ja + c * jb;
    }
}

/* Append the constraint whose d = J^T n is given: Givens-reduce d[q..nv-1] into d[q]. */
static void add_constraint(gi_t *s, int id, qmpc_p_real d[NV_MAX])
{
    int j, i;
    for (j = s->nv - 1; j > s->q; --j) {
        const qmpc_p_real h = hypot2(d[j - 1], d[j]);
        if (h != QMPC_P_LIT(0.0)) {
            const qmpc_p_real c = d[j - 1] / h, sn = d[j] / h;
            d[j - 1] = h;
            d[j] = QMPC_P_LIT(0.0);
            rotate_J_columns(s, j - 1, j, c, sn);
        }
    }
    for (i = 0; i <= s->q; ++i) {
        s->R[i][s->q] = d[i];
    }
    s->act[s->q] = id;
    s->side_of_row[id >> 1] = (signed char)(id & 1);
    s->q += 1;
}

/* Remove active constraint at position k and restore R to upper-triangular form. */
static void drop_constraint(gi_t *s, int k)
{
    int col, i, cc;
    s->side_of_row[s->act[k] >> 1] = -1;
    for (col = k; col < s->q - 1; ++col) {
        s->act[col] = s->act[col + 1];
        s->u[col] = s->u[col + 1];
        for (i = 0; i < s->q; ++i) {
            s->R[i][col] = s->R[i][col + 1];
        }
    }
    s->u[s->q - 1] = s->u[s->q];   /* keep the multiplier of the constraint being added */
    for (col = k; col < s->q - 1; ++col) {
        const qmpc_p_real a = s->R[col][col], b = s->R[col + 1][col];
        const qmpc_p_real h = hypot2(a, b);
        if (h != QMPC_P_LIT(0.0)) {
            const qmpc_p_real c = a / h, sn = b / h;
            for (cc = col; cc < s->q - 1; ++cc) {
                const qmpc_p_real ra = s->R[col][cc], rb = s->R[col + 1][cc];
                s->R[col][cc] = c * ra + sn * rb;
                s->R[col + 1][cc] = -sn * ra + c * rb;
            }
            rotate_J_columns(s, col, col + 1, c, sn);
        }
    }
    for (i = 0; i < s->q; ++i) {
        s->R[i][s->q - 1] = QMPC_P_LIT(0.0);
    }
    s->q -= 1;
}

/* Start at the unconstrained minimiser x0 of 1/2 ||x - x0||^2 (x0 = 0 if null). */
static void gi_init(gi_t *s, int nv, const qmpc_p_real (*normal)[QMPC_P_N],
                    const qmpc_p_real (*normal_t)[QMPC_X_M], const qmpc_p_real *lo,
                    const qmpc_p_real *hi, const qmpc_p_real *x0)
{
    int i, j;
    s->nv = nv;
    s->normal = normal;
    s->normal_t = normal_t;
    s->q = 0;
    s->lo = lo;
    s->hi = hi;
    for (i = 0; i < NV_MAX; ++i) {
        s->x[i] = QMPC_P_LIT(0.0);
        s->u[i] = QMPC_P_LIT(0.0);
        s->act[i] = -1;
        for (j = 0; j < NV_MAX; ++j) {
            s->J[i][j] = (i == j) ? QMPC_P_LIT(1.0) : QMPC_P_LIT(0.0);
            s->R[i][j] = QMPC_P_LIT(0.0);
        }
    }
    for (i = 0; x0 != 0 && i < nv; ++i) {
        s->x[i] = x0[i];
    }
    s->u[NV_MAX] = QMPC_P_LIT(0.0);
    s->n_rows = 0;
    for (i = 0; i < QMPC_X_M; ++i) {
        s->side_of_row[i] = -1;
        if (lo[i] != -QMPC_P_INF || hi[i] != QMPC_P_INF) {  /* e.g. p_min/p_max = -+INF */
            s->rows[s->n_rows++] = (unsigned char)i;
        }
    }
}

/* g_r . x for every row r from the transposed table (the d-part of x only): the inner loop
 * runs over rows, which compilers vectorize (restrict: gx aliases neither input). */
static void row_values(const qmpc_p_real (*restrict normal_t)[QMPC_X_M],
                       const qmpc_p_real *restrict x, qmpc_p_real *restrict gx)
{
    int i, k;
    for (i = 0; i < QMPC_X_M; ++i) {
        gx[i] = normal_t[0][i] * x[0];
    }
    for (k = 1; k < QMPC_P_N; ++k) {
        const qmpc_p_real xk = x[k];
        for (i = 0; i < QMPC_X_M; ++i) {
            gx[i] += normal_t[k][i] * xk;
        }
    }
}

/* Most violated inactive constraint, or -1 if all hold within tolerance. One dot product per
 * row serves both of its sides (this scan is most of the solver's work). */
static int most_violated(const gi_t *s)
{
    qmpc_p_real gx[QMPC_X_M];
    int i, best = -1;
    qmpc_p_real worst = -QMPC_X_TOL_FEAS;
    const int relaxed = s->nv > QMPC_P_N;
    row_values(s->normal_t, s->x, gx);
    for (i = 0; i < s->n_rows; ++i) {
        const int row = s->rows[i];
        qmpc_p_real relax = QMPC_P_LIT(0.0), lo_slack, hi_slack;
        if (s->side_of_row[row] >= 0) {
            continue;
        }
        if (relaxed && QMPC_X_ROW_KIND[row] < QMPC_X_NS) {
            relax = QMPC_X_SLACK_COEF[row] * s->x[QMPC_P_N + QMPC_X_ROW_KIND[row]];
        }
        lo_slack = gx[row] - s->lo[row] + relax;
        hi_slack = s->hi[row] - gx[row] + relax;
        if (lo_slack < worst) {
            worst = lo_slack;
            best = 2 * row + SIDE_LO;
        }
        if (hi_slack < worst) {
            worst = hi_slack;
            best = 2 * row + SIDE_HI;
        }
    }
    return best;
}

/* Whether x breaks any row by more than the tolerance: a quick test (no solver set-up)
 * that lets phase B return at once when phase A's answer already holds in jerk space. */
static int violates(const qmpc_p_real (*normal_t)[QMPC_X_M], const qmpc_p_real *lo,
                    const qmpc_p_real *hi, const qmpc_p_real x[QMPC_P_N])
{
    qmpc_p_real gx[QMPC_X_M];
    int i, bad = 0;
    row_values(normal_t, x, gx);
    for (i = 0; i < QMPC_X_M; ++i) {
        bad |= (gx[i] < lo[i] - QMPC_X_TOL_FEAS) | (gx[i] > hi[i] + QMPC_X_TOL_FEAS);
    }
    return bad;
}

/* Goldfarb-Idnani dual method for min 1/2 ||x - x0||^2 s.t. n_i . x >= b_i. */
static qmpc_status_t gi_solve(gi_t *s, int *iterations)
{
    qmpc_p_real n[NV_MAX], d[NV_MAX], z[NV_MAX], r[NV_MAX];
    for (;;) {
        const int p = most_violated(s);
        if (p < 0) {
            return QMPC_SOLVED;
        }
        s->u[s->q] = QMPC_P_LIT(0.0);
        constraint_normal(s, p, n);
        for (;;) {
            int i, k, kdrop = -1;
            qmpc_p_real t1 = QMPC_P_LIT(0.0), t2 = QMPC_P_LIT(0.0), t, zn = QMPC_P_LIT(0.0);
            int have_t1 = 0, have_t2 = 0;
            if (*iterations >= QMPC_X_MAX_ITER) {
                return QMPC_MAX_ITER;
            }
            for (k = 0; k < s->nv; ++k) {
                qmpc_p_real acc = QMPC_P_LIT(0.0);
                for (i = 0; i < s->nv; ++i) {
                    acc += s->J[i][k] * n[i];
                }
                d[k] = acc;
            }
            for (i = 0; i < s->nv; ++i) {
                qmpc_p_real acc = QMPC_P_LIT(0.0);
                for (k = s->q; k < s->nv; ++k) {
                    acc += s->J[i][k] * d[k];
                }
                z[i] = acc;
                zn += acc * n[i];
            }
            for (k = s->q - 1; k >= 0; --k) {       /* r = R^{-1} d[0..q-1] */
                qmpc_p_real acc = d[k];
                for (i = k + 1; i < s->q; ++i) {
                    acc -= s->R[k][i] * r[i];
                }
                r[k] = acc / s->R[k][k];
            }
            for (k = 0; k < s->q; ++k) {            /* dual step length */
                if (r[k] > QMPC_X_TOL_DEP) {
                    const qmpc_p_real tk = s->u[k] / r[k];
                    if (!have_t1 || tk < t1) {
                        t1 = tk;
                        kdrop = k;
                        have_t1 = 1;
                    }
                }
            }
            if (zn > QMPC_X_TOL_DEP) {              /* primal step length */
                t2 = -constraint_slack(s, p) / zn;
                if (t2 < QMPC_P_LIT(0.0)) {
                    t2 = QMPC_P_LIT(0.0);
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
                for (i = 0; i < s->nv; ++i) {
                    s->x[i] += t * z[i];
                }
            }
            for (k = 0; k < s->q; ++k) {
                s->u[k] -= t * r[k];
            }
            s->u[s->q] += t;
            if (have_t2 && t == t2) {
                add_constraint(s, p, d);
                break;
            }
            drop_constraint(s, kdrop);
        }
    }
}

static void zero_result(qmpc_p_axis_result_t *out, qmpc_status_t status)
{
    int k;
    for (k = 0; k < QMPC_P_N; ++k) {
        out->jerk[k] = QMPC_P_LIT(0.0);
        out->position[k] = QMPC_P_LIT(0.0);
        out->velocity[k] = QMPC_P_LIT(0.0);
        out->acceleration[k] = QMPC_P_LIT(0.0);
    }
    out->iterations = 0;
    out->status = status;
}

/* Exact ZOH prediction of the returned jerk, p0-relative then shifted (float32 accuracy). */
static int predict(const qmpc_p_real state[3], qmpc_p_axis_result_t *out)
{
    const qmpc_p_real *arg[2];
    qmpc_p_real *res[3];
    qmpc_p_real w[QMPC_X_MAPS_SZ_W];
    qmpc_p_real x0[3];
    int k, finite = 1;
    x0[0] = QMPC_P_LIT(0.0);
    x0[1] = state[1];
    x0[2] = state[2];
    arg[0] = x0;
    arg[1] = out->jerk;
    res[0] = out->position;
    res[1] = out->velocity;
    res[2] = out->acceleration;
    qmpc_x_predict(arg, res, 0, w, 0);
    for (k = 0; k < QMPC_P_N; ++k) {
        out->position[k] += state[0];
        finite = finite && QMPC_P_ISFINITE(out->position[k]) && QMPC_P_ISFINITE(out->velocity[k])
                 && QMPC_P_ISFINITE(out->acceleration[k]);
    }
    return finite;
}

/* Jerk from the d-iterate (CasADi map), clamped to the hard box. 0 if not finite. */
static int jerk_from_iterate(const gi_t *s, const qmpc_p_real param[QMPC_X_NPARAM],
                             qmpc_p_real j_max, qmpc_p_axis_result_t *out)
{
    const qmpc_p_real *arg[2];
    qmpc_p_real *res[1];
    qmpc_p_real w[QMPC_X_MAPS_SZ_W];
    int k, finite = 1;
    arg[0] = s->x;
    arg[1] = param;
    res[0] = out->jerk;
    qmpc_x_jerk_from_d(arg, res, 0, w, 0);
    for (k = 0; k < QMPC_P_N; ++k) {
        qmpc_p_real jk = out->jerk[k];
        finite = finite && QMPC_P_ISFINITE(jk);
        jk = jk > j_max ? j_max : jk;
        out->jerk[k] = jk < -j_max ? -j_max : jk;
    }
    return finite;
}

static int bounds_finite(const qmpc_p_real *lo, const qmpc_p_real *hi)
{
    int i;
    for (i = 0; i < QMPC_X_M; ++i) {    /* finite data may still overflow, e.g. |target| ~ 1e38 */
        if (QMPC_P_ISNAN(lo[i]) || QMPC_P_ISNAN(hi[i]) || lo[i] == QMPC_P_INF
            || hi[i] == -QMPC_P_INF) {
            return 0;
        }
    }
    return 1;
}

/* Cheap certificate of infeasibility from the rows that involve j_0 only. */
static int first_jerk_interval_empty(const qmpc_p_real *plo, const qmpc_p_real *phi)
{
    qmpc_p_real lo = -QMPC_P_INF, hi = QMPC_P_INF;
    int i;
    for (i = 0; i < QMPC_X_N_U0_ROWS; ++i) {
        const int r = QMPC_X_U0_ROWS[i];
        lo = plo[r] > lo ? plo[r] : lo;
        hi = phi[r] < hi ? phi[r] : hi;
    }
    return lo > hi + QMPC_X_TOL_FEAS * (QMPC_P_LIT(1.0) + QMPC_P_FABS(hi));
}

qmpc_status_t qmpc_x_axis_solve(const qmpc_p_real state[3], qmpc_p_real target,
                                const qmpc_p_axis_limits_t *limits, qmpc_p_axis_result_t *out)
{
    qmpc_p_real param[QMPC_X_NPARAM];
    qmpc_p_real lo[QMPC_X_M], hi[QMPC_X_M], plo[QMPC_X_M], phi[QMPC_X_M];
    qmpc_p_real w[QMPC_X_MAPS_SZ_W];
    const qmpc_p_real *arg[1];
    qmpc_p_real *res[2];
    gi_t s;
    qmpc_status_t status;
    int iterations = 0;

    if (out == 0) {
        return QMPC_INVALID_INPUT;
    }
    if (state == 0 || limits == 0 || !qmpc_p_axis_limits_valid(limits) || !QMPC_P_ISFINITE(state[0])
        || !QMPC_P_ISFINITE(state[1]) || !QMPC_P_ISFINITE(state[2]) || !QMPC_P_ISFINITE(target)) {
        zero_result(out, QMPC_INVALID_INPUT);
        return QMPC_INVALID_INPUT;
    }
    param[0] = state[0];
    param[1] = state[1];
    param[2] = state[2];
    param[3] = target;
    param[4] = limits->p_min;
    param[5] = limits->p_max;
    param[6] = limits->v_max;
    param[7] = limits->a_min;
    param[8] = limits->a_max;
    param[9] = limits->j_max;
    arg[0] = param;
    res[0] = lo;
    res[1] = hi;
    qmpc_x_qp_bounds(arg, res, 0, w, 0);
    res[0] = plo;
    res[1] = phi;
    qmpc_x_jerk_bounds(arg, res, 0, w, 0);
    if (!bounds_finite(lo, hi) || !bounds_finite(plo, phi)) {
        zero_result(out, QMPC_INVALID_INPUT);
        return QMPC_INVALID_INPUT;
    }

    /* Phase A: the report's problem in d-coordinates (cost-accurate). */
    status = first_jerk_interval_empty(plo, phi) ? QMPC_INFEASIBLE : QMPC_SOLVED;
    if (status == QMPC_SOLVED) {
        gi_init(&s, QMPC_P_N, QMPC_X_G_HAT, QMPC_X_G_HAT_T, lo, hi, 0);
        status = gi_solve(&s, &iterations);
    }
    if (status == QMPC_INFEASIBLE) {
        gi_init(&s, QMPC_P_N + QMPC_X_NS, QMPC_X_G_HAT, QMPC_X_G_HAT_T, lo, hi, 0);
        if (gi_solve(&s, &iterations) == QMPC_MAX_ITER) {
            status = QMPC_MAX_ITER;
        }
    }
    if (!jerk_from_iterate(&s, param, limits->j_max, out)) {
        zero_result(out, QMPC_MAX_ITER);     /* numerically broken iterate: safe zero jerk */
        status = QMPC_MAX_ITER;
    }
    /* Phase B: Euclidean projection of that jerk onto the hard polytope in jerk space, where
     * the constraint rows are well conditioned. In d-space a late acceleration row has norm
     * ~3e5, so float32 rounding there is several m/s^2; here it is at rounding level. The
     * cost is flat along the directions this moves (that flatness is the ill-conditioning). */
    if (status == QMPC_SOLVED && violates(QMPC_X_C_HAT_T, plo, phi, out->jerk)) {
        qmpc_p_real u0[QMPC_P_N];
        int k;
        for (k = 0; k < QMPC_P_N; ++k) {
            u0[k] = out->jerk[k];
        }
        gi_init(&s, QMPC_P_N, QMPC_X_C_HAT, QMPC_X_C_HAT_T, plo, phi, u0);
        status = gi_solve(&s, &iterations);
        for (k = 0; k < QMPC_P_N; ++k) {
            const qmpc_p_real jk = status == QMPC_MAX_ITER ? u0[k] : s.x[k];
            out->jerk[k] = jk > limits->j_max ? limits->j_max
                         : (jk < -limits->j_max ? -limits->j_max : jk);
        }
        if (status == QMPC_INFEASIBLE) {     /* phase A found it feasible: rounding at a tight */
            status = QMPC_SOLVED;            /* corner; keep phase A's jerk, clamped */
            for (k = 0; k < QMPC_P_N; ++k) {
                out->jerk[k] = u0[k];
            }
        }
    }
    if (!predict(state, out)) {              /* overflow of finite inputs, e.g. |v0| ~ 1e38 */
        zero_result(out, QMPC_INVALID_INPUT);
        return QMPC_INVALID_INPUT;
    }
    out->iterations = iterations;
    out->status = status;
    return status;
}

void qmpc_x_axis_solve_batch(int m, const qmpc_p_real *states, const qmpc_p_real *targets,
                             const qmpc_p_axis_limits_t *limits, qmpc_p_real *jerk,
                             int *status, int *iterations)
{
    int i, k;
    qmpc_p_axis_result_t r;
    for (i = 0; i < m; ++i) {
        status[i] = (int)qmpc_x_axis_solve(states + 3 * i, targets[i], limits, &r);
        iterations[i] = r.iterations;
        for (k = 0; k < QMPC_P_N; ++k) {
            jerk[QMPC_P_N * i + k] = r.jerk[k];
        }
    }
}
