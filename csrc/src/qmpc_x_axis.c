/* quadmpc: dual active-set (Goldfarb-Idnani) solver for one axis of the jerk MPC.
 *
 * The QP is solved in d-coordinates (codegen/model.py): the cost is ||d||^2, so the Hessian
 * is the identity and the method starts at d = 0, never factoring an ill-conditioned matrix.
 * Constraint rows lo <= g_r . d <= hi have unit-norm normals g_r (QMPC_X_G_*); the bounds are
 * affine in the inputs (QMPC_X_BND_* tables: the Jacobians of the CasADi map).
 *
 * Factorization: the active normals N_A (n x q) are kept as N_A = Q R with Q orthonormal
 * (n x q, thin) and R upper triangular. Adding a constraint is one Gram-Schmidt step
 * (repeated when it cancels), whose residual is at the same time the primal step direction
 * of the dual method; dropping one is a column shift of R and Givens rotations on two of its
 * rows and two columns of Q at a time. Both cost O(q n): the complement of span(Q), which the
 * textbook method keeps as a full n x n J, is never formed. Why QR and not an LDL^T of the
 * active rows' Gram matrix: the rows are nearly parallel (|cos| up to 0.999998), and a Gram
 * factor squares that conditioning, which float32 cannot afford.
 *
 * Phase 1 solves the hard problem. If it is infeasible, phase 2 adds one slack per state
 * kind (position, velocity, acceleration) with a quadratic penalty, starting from phase 1's
 * final active set; the jerk rows stay hard, so phase 2 is always feasible. Phase B (only
 * when the answer breaks a row in jerk space, which the prediction the result needs anyway
 * shows) projects the jerk onto the rows written in jerk space, where they are well
 * conditioned. Work is bounded by QMPC_X_MAX_ITER active-set changes per attempt.
 *
 * Warm start (qmpc_x_axis_solve_warm): the caller's state holds the previous active set. It
 * is re-formed from the constant tables (invalid or dependent entries dropped, negative
 * multipliers dropped), which gives a valid starting pair of the dual method; the usual scan
 * then either confirms it at once or the method continues from it. So a warm solve passes
 * exactly the optimality tests of a cold one, whatever the state held.
 *
 * Sizes are generation-time constants: every loop runs to N, N + 3 or 4 N, and the core is
 * inlined into one copy per constraint space. No work array is cleared per phase: the active
 * mask is cleared once per solve, then only the active rows' entries.
 */
#define QMPC_X_AXIS_C 1   /* the parts below are included by this file only */
#include "qmpc_x_axis.h"
#include "qmpc_x_axis_data.h"
#include "qmpc_x_maps.h"

/* SSE2 (every x86-64) evaluates the block layout with vector operations: the same IEEE
 * operations in the same order as the scalar code, so results do not depend on it. */
#if !QMPC_X_ROW_LAYOUT && defined(__SSE2__)
#define QMPC_X_USE_SSE2 1
#include <emmintrin.h>
#if QMPC_X_REAL_IS_FLOAT
typedef __m128 vreal;
#define VW 4
#define V_LOAD(p) _mm_loadu_ps(p)
#define V_STORE(p, v) _mm_storeu_ps((p), (v))
#define V_SET1(v) _mm_set1_ps(v)
#define V_ADD(a, b) _mm_add_ps((a), (b))
#define V_SUB(a, b) _mm_sub_ps((a), (b))
#define V_MUL(a, b) _mm_mul_ps((a), (b))
#define V_MAX(a, b) _mm_max_ps((a), (b))
#define V_CMPLT(a, b) _mm_cmplt_ps((a), (b))
#define V_AND(a, b) _mm_and_ps((a), (b))
#define V_ALLSET(m) (_mm_movemask_ps(m) == 0xf)
#else
typedef __m128d vreal;
#define VW 2
#define V_LOAD(p) _mm_loadu_pd(p)
#define V_STORE(p, v) _mm_storeu_pd((p), (v))
#define V_SET1(v) _mm_set1_pd(v)
#define V_ADD(a, b) _mm_add_pd((a), (b))
#define V_SUB(a, b) _mm_sub_pd((a), (b))
#define V_MUL(a, b) _mm_mul_pd((a), (b))
#define V_MAX(a, b) _mm_max_pd((a), (b))
#define V_CMPLT(a, b) _mm_cmplt_pd((a), (b))
#define V_AND(a, b) _mm_and_pd((a), (b))
#define V_ALLSET(m) (_mm_movemask_pd(m) == 0x3)
#endif
#define VPB (4 / VW)                /* vectors per block of 4 rows */
#else
#define QMPC_X_USE_SSE2 0
#endif

#define NX QMPC_P_N                 /* d-coordinates (phase 1) or jerk (phase B) */
#define NV (QMPC_P_N + QMPC_X_NS)   /* with the phase-2 slacks */
#define NM QMPC_X_M
#define NB QMPC_X_NB
#define SIDE_LO 0
#define SIDE_HI 1

/* the public warm-start state has room for NV constraints, and ids fit its shorts */
typedef char qmpc_x_warm_size_check[(NV <= QMPC_P_WARM_MAX_ACTIVE && 2 * NM < 32767) ? 1 : -1];

const int qmpc_x_horizon = QMPC_P_N;
const double qmpc_x_dt = QMPC_P_DT;
const double qmpc_x_weights[4] = {QMPC_X_W_POSITION, QMPC_X_W_VELOCITY, QMPC_X_W_ACCELERATION,
                                  QMPC_X_W_JERK};
const int qmpc_x_max_iter = QMPC_X_MAX_ITER;
const double qmpc_x_resolvable_range[4] = {QMPC_X_RANGE_TARGET_PER_J, QMPC_X_RANGE_POSITION_PER_J,
                                           QMPC_X_RANGE_VELOCITY_PER_J,
                                           QMPC_X_RANGE_ACCELERATION_PER_J};

/* The phase-specific callers pass constant sizes; forcing these helpers inline lets every
 * loop run to a generation-time size. */
#if defined(__GNUC__)
#define INLINE static inline __attribute__((always_inline))
#else
#define INLINE static inline
#endif

#define ZERO QMPC_P_LIT(0.0)
#define G_AT(row, k) (QMPC_X_G_ROW[(row)][(k)])   /* the constraint normal table */
#define ONE QMPC_P_LIT(1.0)

/* Which constraints the method works on. */
enum { QMPC_X_SPACE_HARD = 0, QMPC_X_SPACE_RELAXED = 1, QMPC_X_SPACE_JERK = 2 };

typedef struct {
    qmpc_p_real x[NV];
    qmpc_p_real Q[NV][NV];       /* Q[j][i]: column j of the orthonormal basis */
    qmpc_p_real R[NV][NV];       /* R[j][i], i <= j: column j of the triangular factor */
    qmpc_p_real u[NV + 1];       /* multipliers; u[q] belongs to the constraint being added */
    qmpc_p_real pen[NM];         /* 0: row inactive, -INF: one of its sides is active */
    const qmpc_p_real *lo, *hi;  /* bounds of the space's rows */
    short act[NV];               /* active constraint ids: 2 * row + side */
    qmpc_p_real worst;           /* largest violation of an inactive row at the last scan */
    int q;                       /* active constraints */
    int n_scan;                  /* rows the scan must look at (a multiple of 4) */
} gi_t;

/* The method's parts, in dependency order (one translation unit: see each part's header). */
#include "qmpc_x_axis_rows.h"
#include "qmpc_x_axis_qr.h"
#include "qmpc_x_axis_dual.h"

/* ------------------------------------------------------------------------ problem data */

static void zero_result(qmpc_p_axis_result_t *out, qmpc_status_t status)
{
    int k;
    for (k = 0; k < QMPC_P_N; ++k) {
        out->jerk[k] = ZERO;
        out->position[k] = ZERO;
        out->velocity[k] = ZERO;
        out->acceleration[k] = ZERO;
    }
    out->iterations = 0;
    out->status = status;
}

/* The inputs the tables are affine in: v0, a0, target - p0 and the limits, with the
 * position limits relative to p0. */
typedef struct {
    qmpc_p_real v0, a0, rt;
    qmpc_p_real lim_lo[4], lim_hi[4];   /* by kind: p - p0, v, a, j */
} inputs_t;

#if !QMPC_X_USE_SSE2
static qmpc_p_real max_abs(qmpc_p_real m, qmpc_p_real v)
{
    const qmpc_p_real a = QMPC_P_FABS(v);
    return a > m ? a : m;
}
#endif

/* d-space bounds (scan order: v, a, j, p rows) from the affine tables. Returns 0 if they
 * are not usable (finite inputs that overflow, e.g. |target| ~ 1e38 in float). */
static int qp_bounds(const inputs_t *in, qmpc_p_real lo[NM], qmpc_p_real hi[NM])
{
    qmpc_p_real llo[NM], lhi[NM];
    int r;
#if !QMPC_X_USE_SSE2
    qmpc_p_real big = ZERO;
    int kind;
#endif
    for (r = 0; r < QMPC_P_N; ++r) {
        llo[r] = in->lim_lo[1];
        lhi[r] = in->lim_hi[1];
        llo[QMPC_P_N + r] = in->lim_lo[2];
        lhi[QMPC_P_N + r] = in->lim_hi[2];
        llo[2 * QMPC_P_N + r] = in->lim_lo[3];
        lhi[2 * QMPC_P_N + r] = in->lim_hi[3];
        llo[3 * QMPC_P_N + r] = in->lim_lo[0];
        lhi[3 * QMPC_P_N + r] = in->lim_hi[0];
    }
#if QMPC_X_USE_SSE2
    {
        /* usable unless a bound is NaN, lo = +INF or hi = -INF (overflow of finite inputs) */
        const vreal v0 = V_SET1(in->v0), a0 = V_SET1(in->a0), rt = V_SET1(in->rt);
        const vreal inf = V_SET1(QMPC_P_INF), minf = V_SET1(-QMPC_P_INF);
        vreal ok = V_CMPLT(minf, inf);
        for (r = 0; r < NM; r += VW) {
            const vreal base = V_ADD(V_ADD(V_MUL(V_LOAD(QMPC_X_BND_ALPHA + r), v0),
                                           V_MUL(V_LOAD(QMPC_X_BND_BETA + r), a0)),
                                     V_MUL(V_LOAD(QMPC_X_BND_GAMMA + r), rt));
            const vreal sc = V_LOAD(QMPC_X_BND_S + r);
            const vreal l = V_ADD(V_MUL(sc, V_LOAD(llo + r)), base);
            const vreal h = V_ADD(V_MUL(sc, V_LOAD(lhi + r)), base);
            V_STORE(lo + r, l);
            V_STORE(hi + r, h);
            ok = V_AND(ok, V_AND(V_CMPLT(l, inf), V_CMPLT(minf, h)));
        }
        return V_ALLSET(ok);
    }
#else
    for (r = 0; r < NM; ++r) {
        const qmpc_p_real base = (QMPC_X_BND_ALPHA[r] * in->v0 + QMPC_X_BND_BETA[r] * in->a0)
                                 + QMPC_X_BND_GAMMA[r] * in->rt;
        lo[r] = QMPC_X_BND_S[r] * llo[r] + base;
        hi[r] = QMPC_X_BND_S[r] * lhi[r] + base;
    }
    /* below QMPC_X_SAFE_INPUT nothing can overflow; above it, check every bound */
    big = max_abs(big, in->v0);
    big = max_abs(big, in->a0);
    big = max_abs(big, in->rt);
    for (kind = 0; kind < 4; ++kind) {
        if (QMPC_P_ISFINITE(in->lim_lo[kind])) {
            big = max_abs(big, in->lim_lo[kind]);
        }
        if (QMPC_P_ISFINITE(in->lim_hi[kind])) {
            big = max_abs(big, in->lim_hi[kind]);
        }
    }
    if (big <= QMPC_X_SAFE_INPUT) {
        return 1;
    }
    for (r = 0; r < NM; ++r) {
        if (QMPC_P_ISNAN(lo[r]) || QMPC_P_ISNAN(hi[r]) || lo[r] == QMPC_P_INF
            || hi[r] == -QMPC_P_INF) {
            return 0;
        }
    }
    return 1;
#endif
}

/* Whether the offsets are within the range this precision resolves (QMPC_X_RANGE_*, per
 * unit of j_max): the target distance and how far p0, v0, a0 lie outside their boxes. Far
 * beyond it the d-space data dwarf the jerk box and rounding, not the problem, decides the
 * answer; such inputs are refused like those that overflow. A zero jerk box has the answer
 * j = 0 at any offset. */
static int resolvable(const inputs_t *in)
{
    const qmpc_p_real j = in->lim_hi[3];
    const qmpc_p_real vp = in->lim_lo[0] > -in->lim_hi[0] ? in->lim_lo[0] : -in->lim_hi[0];
    const qmpc_p_real vv = (in->v0 > ZERO ? in->v0 : -in->v0) - in->lim_hi[1];
    const qmpc_p_real va = in->lim_lo[2] - in->a0 > in->a0 - in->lim_hi[2]
                               ? in->lim_lo[2] - in->a0 : in->a0 - in->lim_hi[2];
    return j == ZERO
           || (QMPC_P_FABS(in->rt) <= QMPC_X_RANGE_TARGET * j && vp <= QMPC_X_RANGE_POSITION * j
               && vv <= QMPC_X_RANGE_VELOCITY * j && va <= QMPC_X_RANGE_ACCELERATION * j);
}

/* Cheap certificate of infeasibility from the rows that involve j_0 only (jerk space). */
static int first_jerk_interval_empty(const inputs_t *in)
{
    qmpc_p_real lo = -QMPC_P_INF, hi = QMPC_P_INF;
    int i;
    for (i = 0; i < QMPC_X_N_U0; ++i) {
        const int kind = QMPC_X_U0_KIND[i];
        const qmpc_p_real base = QMPC_X_U0_V[i] * in->v0 + QMPC_X_U0_A[i] * in->a0;
        const qmpc_p_real l = QMPC_X_U0_SCALE[i] * in->lim_lo[kind] + base;
        const qmpc_p_real h = QMPC_X_U0_SCALE[i] * in->lim_hi[kind] + base;
        lo = l > lo ? l : lo;
        hi = h < hi ? h : hi;
    }
    return lo > hi + QMPC_X_TOL_FEAS * (ONE + QMPC_P_FABS(hi));
}

/* The violation of each state kind that the first step forces (physical units): how far
 * its step-1 row stays outside its box for the best |j_0| <= j_max. A lower bound on the
 * relaxed optimum's violations, exact in jerk space, so phase B after phase 2 never narrows
 * the polytope below it (in d-space the rows of large norm resolve their bound only to
 * TOL_FEAS times that norm, which can leave phase 2's slacks near zero). */
static void forced_violation(const inputs_t *in, qmpc_p_real forced[3])
{
    int i;
    forced[0] = forced[1] = forced[2] = ZERO;
    for (i = 0; i < QMPC_X_N_U0; ++i) {
        const int kind = QMPC_X_U0_KIND[i];
        if (kind < QMPC_X_NS) {
            const qmpc_p_real base = QMPC_X_U0_V[i] * in->v0 + QMPC_X_U0_A[i] * in->a0;
            const qmpc_p_real l = QMPC_X_U0_SCALE[i] * in->lim_lo[kind] + base;
            const qmpc_p_real h = QMPC_X_U0_SCALE[i] * in->lim_hi[kind] + base;
            const qmpc_p_real below = l - in->lim_hi[3], above = in->lim_lo[3] - h;
            const qmpc_p_real v = (below > above ? below : above) / QMPC_X_U0_SCALE[i];
            forced[kind] = v > forced[kind] ? v : forced[kind];
        }
    }
}

/* Jerk from the d-iterate, u = R^-1 d + offset (the structural zeros of R^-1 skipped),
 * clamped to the hard box. 0 if not finite. */
static int jerk_from_iterate(const qmpc_p_real *x, const inputs_t *in, qmpc_p_real j_max,
                             qmpc_p_real jerk[QMPC_P_N])
{
    qmpc_p_real probe = ZERO;                /* x * 0 is 0 unless x is Inf or NaN */
    int k, j;
    QMPC_X_UNROLL
    for (k = 0; k < QMPC_P_N; ++k) {
        qmpc_p_real acc = QMPC_X_RINV[k][k] * x[k];
        QMPC_X_UNROLL
        for (j = k + 1; j < QMPC_P_N; ++j) {
            acc += QMPC_X_RINV[k][j] * x[j];
        }
        acc += (QMPC_X_JV[k] * in->v0 + QMPC_X_JA[k] * in->a0) + QMPC_X_JT[k] * in->rt;
        probe += acc * ZERO;
        acc = acc > j_max ? j_max : acc;
        jerk[k] = acc < -j_max ? -j_max : acc;
    }
    return probe == ZERO;
}

/* Exact ZOH prediction of the returned jerk, relative to p0 (CasADi map). */
static void predict_relative(const qmpc_p_real state[3], qmpc_p_axis_result_t *out)
{
    const qmpc_p_real *arg[2];
    qmpc_p_real *res[3];
    qmpc_p_real w[QMPC_X_MAPS_SZ_W];
    qmpc_p_real x0[3];
    x0[0] = ZERO;
    x0[1] = state[1];
    x0[2] = state[2];
    arg[0] = x0;
    arg[1] = out->jerk;
    res[0] = out->position;
    res[1] = out->velocity;
    res[2] = out->acceleration;
    qmpc_x_predict(arg, res, 0, w, 0);
}

/* Whether the predicted trajectory (relative positions) breaks a row by more than the
 * jerk-space tolerance: the phase-B test, on values the result needs anyway. relax: the
 * physical relaxation of each state kind (position, velocity, acceleration), 0 for the hard
 * problem. */
static int prediction_violates(const qmpc_p_axis_result_t *out, const inputs_t *in,
                               const qmpc_p_real relax[3])
{
    int i, bad = 0;
    for (i = 0; i < QMPC_P_N; ++i) {
        bad |= (out->position[i] < in->lim_lo[0] - (relax[0] + QMPC_X_TOLB_P[i]))
               | (out->position[i] > in->lim_hi[0] + (relax[0] + QMPC_X_TOLB_P[i]));
        bad |= (out->velocity[i] < in->lim_lo[1] - (relax[1] + QMPC_X_TOLB_V[i]))
               | (out->velocity[i] > in->lim_hi[1] + (relax[1] + QMPC_X_TOLB_V[i]));
        bad |= (out->acceleration[i] < in->lim_lo[2] - (relax[2] + QMPC_X_TOLB_A[i]))
               | (out->acceleration[i] > in->lim_hi[2] + (relax[2] + QMPC_X_TOLB_A[i]));
    }
    return bad;
}

/* Phase B: Euclidean projection of the jerk onto the polytope in jerk space, where the rows
 * are well conditioned. In d-space a late acceleration row has norm ~3e5, so float32
 * rounding there is several m/s^2; here it is at rounding level. The cost is flat along the
 * directions this moves (that flatness is the ill-conditioning). relax == 0: the hard
 * polytope (after phase 1); otherwise the state rows widened by phase 2's slacks (physical
 * units per kind), so a relaxed answer holds the violations its slacks pay for and no more.
 * Returns the status of the hard projection (SOLVED or MAX_ITER); a projection that finds
 * its polytope empty (rounding at a tight corner) keeps the phase-A jerk. */
static qmpc_status_t phase_b(gi_t *s, const qmpc_p_real param[QMPC_X_NPARAM],
                             qmpc_p_real j_max, const qmpc_p_real *relax,
                             qmpc_p_real jerk[QMPC_P_N], int *iterations)
{
    qmpc_p_real plo[NM], phi[NM], u0[QMPC_P_N];
    qmpc_p_real w[QMPC_X_MAPS_SZ_W];
    const qmpc_p_real *arg[1];
    qmpc_p_real *res[2];
    qmpc_status_t status;
    int k;
    arg[0] = param;
    res[0] = plo;
    res[1] = phi;
    qmpc_x_jerk_bounds(arg, res, 0, w, 0);
    if (relax != 0) {
        for (k = 0; k < 3 * QMPC_P_N; ++k) {     /* model order: p, v, a rows, then j */
            const qmpc_p_real r = relax[k / QMPC_P_N] * QMPC_X_CB_INV_NORM[k];
            plo[k] -= r;
            phi[k] += r;
        }
    }
    for (k = 0; k < NM; ++k) {
        s->pen[k] = ZERO;
    }
    s->q = 0;
    s->lo = plo;
    s->hi = phi;
    s->n_scan = NM;
    gi_zero_x(s);
    for (k = 0; k < QMPC_P_N; ++k) {
        u0[k] = jerk[k];
        s->x[k] = jerk[k];
    }
    status = gi_run_jerk(s, iterations);
    for (k = 0; k < QMPC_P_N; ++k) {
        const qmpc_p_real jk = status == QMPC_SOLVED ? s->x[k] : u0[k];
        jerk[k] = jk > j_max ? j_max : (jk < -j_max ? -j_max : jk);
    }
    return status == QMPC_MAX_ITER ? QMPC_MAX_ITER : QMPC_SOLVED;
}

/* Whether the warm state holds a set of this instance. */
static int warm_usable(const qmpc_p_axis_warm_t *warm)
{
    return warm != 0 && warm->tag == QMPC_X_WARM_TAG && (warm->phase == 1 || warm->phase == 2)
           && warm->n_active <= QMPC_P_WARM_MAX_ACTIVE;
}

/* phase_a's and solve's answer when a warm attempt is not a verified answer: the caller
 * redoes the solve cold (not a qmpc_status_t; never returned to the user) */
#define QMPC_X_REDO_COLD ((qmpc_status_t)QMPC_STATUS_COUNT)

/* Phase A (phases 1 and 2) from an optional starting set. */
static qmpc_status_t phase_a(gi_t *s, const inputs_t *in, const qmpc_p_real *lo,
                             const qmpc_p_real *hi, const qmpc_p_axis_warm_t *warm,
                             int *iterations, int *phase)
{
    qmpc_status_t status;
    int k;
    const int use_warm = warm_usable(warm);
    s->lo = lo;
    s->hi = hi;
    s->q = 0;
    s->n_scan = (in->lim_lo[0] == -QMPC_P_INF && in->lim_hi[0] == QMPC_P_INF)
                ? 4 * QMPC_X_NB_FREE_POS : NM;
    for (k = 0; k < NM; ++k) {
        s->pen[k] = ZERO;
    }
    gi_zero_x(s);
    *phase = 1;
    if (first_jerk_interval_empty(in)) {
        status = QMPC_INFEASIBLE;
    } else {
        int first_p = -1;
        const int warmed = QMPC_X_WARM_FAST && use_warm && warm->phase == 1;
        const int fast = warmed ? warm_fast_start(s, warm->active, warm->n_active, iterations)
                                : 0;
        if (fast > 0) {
            /* the previous set as equalities is a valid pair: one scan confirms it, or the
             * method continues from it (then it needs the QR factor of that set) */
            first_p = most_violated(s, 0);
            if (first_p < 0) {
                return QMPC_SOLVED;
            }
            {
                short ids[NX];
                qmpc_p_real u[NX];
                const int q = s->q;
                for (k = 0; k < q; ++k) {
                    ids[k] = s->act[k];
                    u[k] = s->u[k];
                    s->pen[ids[k] >> 1] = ZERO;
                }
                s->q = 0;
                gi_factor(s, QMPC_X_SPACE_HARD, ids, q);
                if (s->q == q) {
                    for (k = 0; k < q; ++k) {
                        s->u[k] = u[k];
                    }
                } else {                   /* dependent after all: the full re-form */
                    gi_clear_active(s);
                    gi_reform_hard(s, ids, q, iterations);
                    first_p = -1;
                }
            }
        } else if (warmed && fast == 0) {
            gi_reform_hard(s, warm->active, warm->n_active, iterations);
        }
        /* long horizons (no QMPC_X_WARM_FAST) start cold: re-forming the QR factor of the
         * previous set cost about what the changes it saved cost */
        status = gi_run_hard(s, iterations, first_p);
        if (status != QMPC_SOLVED && (fast > 0 || (warmed && fast == 0))) {
            /* Only an optimum is taken from a warm phase 1; infeasibility and the cap are
             * decided by the cold solve, redone as a whole (qmpc_x_axis_solve_warm): from a
             * re-formed set, rounding in the iterate can make a dependent row look violated
             * in a degenerate problem (e.g. a zero box). */
            return QMPC_X_REDO_COLD;
        }
    }
    if (status == QMPC_INFEASIBLE) {
        short ids[NV] = {0};
        int count = 0;
        *phase = 2;
        if (QMPC_X_WARM_FAST && use_warm && warm->phase == 2) {
            for (k = 0; k < warm->n_active; ++k) {
                ids[count++] = warm->active[k];
            }
        } else {
            for (k = 0; k < s->q; ++k) {
                ids[count++] = s->act[k];
            }
        }
        gi_clear_active(s);
        gi_zero_x(s);
        s->n_scan = NM;     /* relaxed rows: every row, the slacks are not per row */
        gi_reform_relaxed(s, ids, count, iterations);
        if (gi_run_relaxed(s, iterations) == QMPC_MAX_ITER) {
            status = QMPC_MAX_ITER;
        }
    }
    return status;
}

/* One attempt, cold (warm NULL or empty) or from *warm. Returns QMPC_X_REDO_COLD with
 * *spent = its iterations when a warm attempt did not end in a verified answer (out is then
 * unspecified: the caller redoes the solve cold). */
static qmpc_status_t solve(const qmpc_p_real state[3], qmpc_p_real target,
                           const qmpc_p_axis_limits_t *limits, qmpc_p_axis_warm_t *warm,
                           qmpc_p_axis_result_t *out, int *spent)
{
    const int had_set = warm_usable(warm);
    qmpc_p_real lo[NM], hi[NM];
    inputs_t in;
    gi_t s;
    qmpc_status_t status;
    int iterations = 0, phase = 1, k;

    if (out == 0) {
        return QMPC_INVALID_INPUT;
    }
    if (state == 0 || limits == 0 || !qmpc_p_axis_limits_valid(limits) || !QMPC_P_ISFINITE(state[0])
        || !QMPC_P_ISFINITE(state[1]) || !QMPC_P_ISFINITE(state[2]) || !QMPC_P_ISFINITE(target)) {
        zero_result(out, QMPC_INVALID_INPUT);
        if (warm != 0) {
            warm->tag = 0;
        }
        return QMPC_INVALID_INPUT;
    }
    in.v0 = state[1];
    in.a0 = state[2];
    in.rt = target - state[0];
    in.lim_lo[0] = limits->p_min - state[0];
    in.lim_hi[0] = limits->p_max - state[0];
    in.lim_lo[1] = -limits->v_max;
    in.lim_hi[1] = limits->v_max;
    in.lim_lo[2] = limits->a_min;
    in.lim_hi[2] = limits->a_max;
    in.lim_lo[3] = -limits->j_max;
    in.lim_hi[3] = limits->j_max;
    if (!QMPC_P_ISFINITE(in.rt) || !resolvable(&in) || !qp_bounds(&in, lo, hi)) {
        zero_result(out, QMPC_INVALID_INPUT);
        if (warm != 0) {
            warm->tag = 0;
        }
        return QMPC_INVALID_INPUT;
    }

    status = phase_a(&s, &in, lo, hi, warm, &iterations, &phase);
    if (status == QMPC_X_REDO_COLD) {
        *spent = iterations;                 /* out not written yet: the cold solve writes it */
        return status;
    }
    if (warm != 0) {
        /* the set that solved this problem starts the next one */
        if (status == QMPC_MAX_ITER) {
            warm->tag = 0;
        } else {
            warm->tag = QMPC_X_WARM_TAG;
            warm->phase = (signed char)phase;
            warm->n_active = (unsigned char)s.q;
            for (k = 0; k < s.q; ++k) {
                warm->active[k] = s.act[k];
            }
        }
    }
    if (!jerk_from_iterate(s.x, &in, limits->j_max, out->jerk)) {
        zero_result(out, QMPC_MAX_ITER);     /* numerically broken iterate: safe zero jerk */
        status = QMPC_MAX_ITER;
    }
    predict_relative(state, out);
    {
        /* phase B's polytope: hard after phase 1, widened by the slacks after phase 2 */
        qmpc_p_real relax[3] = {ZERO, ZERO, ZERO};
        int check = 0;
        if (status == QMPC_SOLVED) {
            check = !QMPC_X_ROUNDING_SAFE || s.worst * QMPC_X_RATIO_MAX > QMPC_X_TOL_FEAS;
        } else if (status == QMPC_INFEASIBLE) {
            qmpc_p_real forced[3];
            forced_violation(&in, forced);
            for (k = 0; k < QMPC_X_NS; ++k) {
                const qmpc_p_real paid = s.x[NX + k] * QMPC_X_INV_RHO[k];
                relax[k] = paid > forced[k] ? paid : forced[k];
            }
            check = 1;
        }
        if (check && prediction_violates(out, &in, relax)) {
            qmpc_p_real param[QMPC_X_NPARAM];
            qmpc_status_t sb;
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
            sb = phase_b(&s, param, limits->j_max, status == QMPC_SOLVED ? 0 : relax, out->jerk,
                         &iterations);
            /* after phase 1 the projection is the answer; after phase 2 only a repair (a
             * projection that reaches the cap keeps the relaxed optimum, phase_b) */
            status = (status == QMPC_SOLVED && sb == QMPC_MAX_ITER) ? QMPC_MAX_ITER : status;
            predict_relative(state, out);
        }
    }
    {
        qmpc_p_real nan_probe = ZERO;        /* x * 0 is 0 unless x is Inf or NaN */
        for (k = 0; k < QMPC_P_N; ++k) {     /* overflow of finite inputs, e.g. |v0| ~ 1e38 */
            out->position[k] += state[0];
            nan_probe += (out->position[k] * ZERO + out->velocity[k] * ZERO)
                         + out->acceleration[k] * ZERO;
        }
        if (nan_probe != ZERO) {
            zero_result(out, QMPC_INVALID_INPUT);
            if (warm != 0) {
                warm->tag = 0;
            }
            return QMPC_INVALID_INPUT;
        }
    }
    if (had_set && status == QMPC_MAX_ITER) {
        *spent = iterations;                 /* a start that led the method into the cap */
        return QMPC_X_REDO_COLD;
    }
    if (warm != 0 && status == QMPC_MAX_ITER) {
        warm->tag = 0;                       /* also after phase B: nothing verified to keep */
    }
    out->iterations = iterations;
    out->status = status;
    return status;
}

qmpc_status_t qmpc_x_axis_solve(const qmpc_p_real state[3], qmpc_p_real target,
                                const qmpc_p_axis_limits_t *limits, qmpc_p_axis_result_t *out)
{
    int spent = 0;
    return solve(state, target, limits, 0, out, &spent);   /* cold: never QMPC_X_REDO_COLD */
}

qmpc_status_t qmpc_x_axis_solve_warm(const qmpc_p_real state[3], qmpc_p_real target,
                                     const qmpc_p_axis_limits_t *limits,
                                     qmpc_p_axis_warm_t *warm, qmpc_p_axis_result_t *out)
{
    int spent = 0, cold_spent = 0;
    qmpc_status_t status = solve(state, target, limits, warm, out, &spent);
    if (status == QMPC_X_REDO_COLD) {
        /* the cold solve is the reference for all but a verified optimum, so a warm solve
         * is never worse than a cold one; out->iterations counts both attempts (work: at
         * most twice the cap) */
        warm->tag = 0;                       /* empty: exactly the cold path, */
        status = solve(state, target, limits, warm, out, &cold_spent);   /* leaves its set */
        out->iterations += spent;
    }
    return status;
}

void qmpc_x_axis_warm_reset(qmpc_p_axis_warm_t *warm)
{
    if (warm != 0) {
        warm->tag = 0;
        warm->phase = 0;
        warm->n_active = 0;
    }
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
