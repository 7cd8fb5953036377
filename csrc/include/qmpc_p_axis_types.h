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
    int iterations;                      /* active-set changes, both phases */
    qmpc_status_t status;
} qmpc_p_axis_result_t;

/* 1 if the box is one the solver accepts (the rules above), else 0. */
int qmpc_p_axis_limits_valid(const qmpc_p_axis_limits_t *limits);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_AXIS_TYPES_H */
