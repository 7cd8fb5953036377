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

/* ------------------------------------------------------------------------ constraint rows */

#define G_AT(row, k) (QMPC_X_G_ROW[(row)][(k)])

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

/* ------------------------------------------------------------------------ factorization */

static qmpc_p_real hypot2(qmpc_p_real a, qmpc_p_real b)
{
    const qmpc_p_real fa = QMPC_P_FABS(a), fb = QMPC_P_FABS(b);
    const qmpc_p_real big = fa > fb ? fa : fb;
    const qmpc_p_real small = fa > fb ? fb : fa;
    qmpc_p_real t;
    if (big == ZERO) {
        return ZERO;
    }
    t = small / big;
    return big * QMPC_P_SQRT(ONE + t * t);
}

/* One classical Gram-Schmidt pass against the q active columns: c = Q^T z, z -= Q c,
 * d1 (+)= c. The q dot products are independent of each other. */
INLINE void gs_pass(const gi_t *s, int nv, qmpc_p_real d1[NV], qmpc_p_real z[NV], int first)
{
    const int q = s->q;
    qmpc_p_real c[NV];
    int i, j;
    for (j = 0; j < q; ++j) {
        const qmpc_p_real *qj = s->Q[j];
        qmpc_p_real acc = qj[0] * z[0];
        QMPC_X_UNROLL
        for (i = 1; i < nv; ++i) {
            acc += qj[i] * z[i];
        }
        c[j] = acc;
        d1[j] = first ? acc : d1[j] + acc;
    }
    for (j = 0; j < q; ++j) {
        const qmpc_p_real *qj = s->Q[j];
        const qmpc_p_real cj = c[j];
        QMPC_X_UNROLL
        for (i = 0; i < nv; ++i) {
            z[i] -= cj * qj[i];
        }
    }
}

/* For the normal n (|n|^2 = nn): d1 = Q^T n and z = n - Q d1, the part of n outside the
 * active span, which is the primal step direction; returns |z|^2. Classical Gram-Schmidt,
 * repeated once when the first pass cancels too much of |n|^2 (|z|^2 * QMPC_X_REORTH <= nn;
 * "twice is enough"). */
INLINE qmpc_p_real direction(const gi_t *s, int nv, const qmpc_p_real n[NV], qmpc_p_real nn,
                             qmpc_p_real d1[NV], qmpc_p_real z[NV])
{
    qmpc_p_real zz;
    int i;
    QMPC_X_UNROLL
    for (i = 0; i < nv; ++i) {
        z[i] = n[i];
    }
    if (s->q == 0) {
        return nn;
    }
    gs_pass(s, nv, d1, z, 1);
    zz = z[0] * z[0];
    QMPC_X_UNROLL
    for (i = 1; i < nv; ++i) {
        zz += z[i] * z[i];
    }
    if (!(zz * QMPC_X_REORTH > nn)) {
        gs_pass(s, nv, d1, z, 0);
        zz = z[0] * z[0];
        QMPC_X_UNROLL
        for (i = 1; i < nv; ++i) {
            zz += z[i] * z[i];
        }
    }
    return zz;
}

/* r = R^-1 d1 (back substitution over the q active columns). */
INLINE void back_solve(const gi_t *s, const qmpc_p_real d1[NV], qmpc_p_real r[NV])
{
    int k, i;
    for (k = s->q - 1; k >= 0; --k) {
        qmpc_p_real acc = d1[k];
        for (i = k + 1; i < s->q; ++i) {
            acc -= s->R[i][k] * r[i];
        }
        r[k] = acc / s->R[k][k];
    }
}

/* Append the constraint whose d1 and residual z (|z|^2 = zz > 0) are given. */
INLINE void append(gi_t *s, int nv, int id, const qmpc_p_real d1[NV], const qmpc_p_real z[NV],
                   qmpc_p_real zz)
{
    const int q = s->q;
    const qmpc_p_real zn = QMPC_P_SQRT(zz);
    const qmpc_p_real inv = ONE / zn;
    int i;
    QMPC_X_UNROLL
    for (i = 0; i < nv; ++i) {
        s->Q[q][i] = z[i] * inv;
    }
    for (i = 0; i < q; ++i) {
        s->R[q][i] = d1[i];
    }
    s->R[q][q] = zn;
    s->act[q] = (short)id;
    s->pen[id >> 1] = -QMPC_P_INF;
    s->q = q + 1;
}

/* Remove the active constraint at position k; Givens rotations restore R to triangular
 * form (rows k.. of R, columns k.. of Q). The multiplier of the one being added moves down. */
INLINE void drop(gi_t *s, int nv, int k)
{
    const int q = s->q;
    int col, i, cc;
    s->pen[s->act[k] >> 1] = ZERO;
    for (col = k; col < q - 1; ++col) {
        s->act[col] = s->act[col + 1];
        s->u[col] = s->u[col + 1];
        for (i = 0; i <= col + 1; ++i) {
            s->R[col][i] = s->R[col + 1][i];
        }
    }
    s->u[q - 1] = s->u[q];
    for (col = k; col < q - 1; ++col) {
        const qmpc_p_real a = s->R[col][col], b = s->R[col][col + 1];
        const qmpc_p_real h = hypot2(a, b);
        if (h != ZERO) {
            const qmpc_p_real c = a / h, sn = b / h;
            qmpc_p_real *qa = s->Q[col], *qb = s->Q[col + 1];
            s->R[col][col] = h;
            s->R[col][col + 1] = ZERO;
            for (cc = col + 1; cc < q - 1; ++cc) {
                const qmpc_p_real ra = s->R[cc][col], rb = s->R[cc][col + 1];
                s->R[cc][col] = c * ra + sn * rb;
                s->R[cc][col + 1] = -sn * ra + c * rb;
            }
            QMPC_X_UNROLL
            for (i = 0; i < nv; ++i) {
                const qmpc_p_real ja = qa[i], jb = qb[i];
                qa[i] = c * ja + sn * jb;
                qb[i] = -sn * ja + c * jb;
            }
        }
    }
    s->q = q - 1;
}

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
