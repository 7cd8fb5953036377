/* quadmpc: the per-axis problem and answer types, shared by every cost of one precision.
 *
 *   minimise   sum_{i=1..N} w_p (target - p_i)^2 + w_v v_i^2 + w_a a_i^2 + w_j j_{i-1}^2
 *   subject to exact ZOH triple-integrator dynamics from (p0, v0, a0), and for i = 1..N:
 *              p_min <= p_i <= p_max, |v_i| <= v_max, a_min <= a_i <= a_max, |j_{i-1}| <= j_max
 */
#ifndef QMPC_P_AXIS_TYPES_H
#define QMPC_P_AXIS_TYPES_H

#include "qmpc_p_config.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    qmpc_p_real p_min, p_max;   /* position box (may be -INF / +INF) */
    qmpc_p_real v_max;          /* |v| <= v_max, finite, >= 0 */
    qmpc_p_real a_min, a_max;   /* finite, a_min <= a_max */
    qmpc_p_real j_max;          /* |j| <= j_max, finite, >= 0; never relaxed */
} qmpc_p_axis_limits_t;

typedef struct {
    qmpc_p_real jerk[QMPC_P_N];          /* planned jerk j_0..j_{N-1}; apply jerk[0] */
    qmpc_p_real position[QMPC_P_N];      /* predicted p_1..p_N under the returned jerk */
    qmpc_p_real velocity[QMPC_P_N];
    qmpc_p_real acceleration[QMPC_P_N];
    int iterations;                      /* active-set changes, all phases (and a warm
                                            attempt redone cold) */
    qmpc_status_t status;
} qmpc_p_axis_result_t;

/* Optional warm start, caller-owned and carried from one solve of an axis to the next (one
 * per axis): the active set the previous solve ended with. It never holds a factorization:
 * every warm solve re-forms it from the instance's constant tables and verifies the result
 * with the same optimality tests as a cold solve, so no content can make a solve wrong,
 * only slower. A state of another instance (tag), or with out-of-range, repeated or
 * dependent constraints, is ignored or repaired entry by entry. All zero (static storage,
 * memset, or the instance's axis_warm_reset) is the empty state: the solve starts cold. */
#define QMPC_P_WARM_MAX_ACTIVE (QMPC_P_N + 3)   /* N + one slack per state kind */
typedef struct {
    unsigned int tag;                    /* the instance's table tag while it holds a set, else 0 */
    signed char phase;                   /* 1: hard problem, 2: relaxed (infeasible), 0: empty */
    unsigned char n_active;              /* <= QMPC_P_WARM_MAX_ACTIVE */
    short active[QMPC_P_N + 3];          /* constraint ids: 2 * scan row + side (0 lo, 1 hi) */
} qmpc_p_axis_warm_t;

/* 1 if the box is one the solver accepts (the rules above), else 0. */
int qmpc_p_axis_limits_valid(const qmpc_p_axis_limits_t *limits);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_AXIS_TYPES_H */
