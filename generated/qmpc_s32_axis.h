/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc: one decoupled axis of the jerk MPC (template; the generator copies it into
 * generated/ once per instance, renaming the qmpc_s32_ prefix).
 *
 *   minimise   sum_{i=1..N} w_p (target - p_i)^2 + w_v v_i^2 + w_a a_i^2 + w_j j_{i-1}^2
 *   subject to exact ZOH triple-integrator dynamics from (p0, v0, a0), and for i = 1..N:
 *              p_min <= p_i <= p_max, |v_i| <= v_max, a_min <= a_i <= a_max, |j_{i-1}| <= j_max
 */
#ifndef QMPC_S32_AXIS_H
#define QMPC_S32_AXIS_H

#include "qmpc_status.h"
#include "qmpc_s32_config.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    qmpc_s32_real p_min, p_max;   /* position box (may be -INF / +INF) */
    qmpc_s32_real v_max;          /* |v| <= v_max, finite, >= 0 */
    qmpc_s32_real a_min, a_max;   /* finite, a_min <= a_max */
    qmpc_s32_real j_max;          /* |j| <= j_max, finite, >= 0; never relaxed */
} qmpc_s32_axis_limits_t;

typedef struct {
    qmpc_s32_real jerk[QMPC_S32_N];          /* planned jerk j_0..j_{N-1}; apply jerk[0] */
    qmpc_s32_real position[QMPC_S32_N];      /* predicted p_1..p_N under the returned jerk */
    qmpc_s32_real velocity[QMPC_S32_N];
    qmpc_s32_real acceleration[QMPC_S32_N];
    int iterations;                      /* active-set changes, both phases */
    qmpc_status_t status;
} qmpc_s32_axis_result_t;

/* Solve one axis. state = {p0, v0, a0}. Never writes NaN/Inf into *out; returns out->status.
 * Reentrant: all work arrays are on the stack and sized at code generation. */
qmpc_status_t qmpc_s32_axis_solve(const qmpc_s32_real state[3], qmpc_s32_real target,
                                const qmpc_s32_axis_limits_t *limits, qmpc_s32_axis_result_t *out);

/* Solve m independent problems with shared limits (benchmarks, Monte Carlo).
 * jerk is m x N row-major; status and iterations have m entries. */
void qmpc_s32_axis_solve_batch(int m, const qmpc_s32_real *states, const qmpc_s32_real *targets,
                             const qmpc_s32_axis_limits_t *limits, qmpc_s32_real *jerk,
                             int *status, int *iterations);

/* Code-generation facts of this instance. */
extern const int qmpc_s32_horizon;
extern const double qmpc_s32_dt;
extern const double qmpc_s32_weights[4];   /* position, velocity, acceleration, jerk */
extern const int qmpc_s32_max_iter;
extern const int qmpc_s32_real_bytes;      /* sizeof(qmpc_s32_real) */

#ifdef __cplusplus
}
#endif

#endif /* QMPC_S32_AXIS_H */
