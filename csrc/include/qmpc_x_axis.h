/* quadmpc: the generated solver of one cost for one decoupled axis (types: qmpc_p_axis_types.h). */
#ifndef QMPC_X_AXIS_H
#define QMPC_X_AXIS_H

#include "qmpc_p_axis_types.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Solve one axis. state = {p0, v0, a0}. Never writes NaN/Inf into *out; returns out->status.
 * Reentrant: all work arrays are on the stack and sized at code generation. */
qmpc_status_t qmpc_x_axis_solve(const qmpc_p_real state[3], qmpc_p_real target,
                                const qmpc_p_axis_limits_t *limits, qmpc_p_axis_result_t *out);

/* Solve m independent problems with shared limits (benchmarks, Monte Carlo).
 * jerk is m x N row-major; status and iterations have m entries. */
void qmpc_x_axis_solve_batch(int m, const qmpc_p_real *states, const qmpc_p_real *targets,
                             const qmpc_p_axis_limits_t *limits, qmpc_p_real *jerk,
                             int *status, int *iterations);

/* Code-generation facts of this instance (the cost's weights after the precision's
 * regularisation, and the iteration cap). */
extern const int qmpc_x_horizon;
extern const double qmpc_x_dt;
extern const double qmpc_x_weights[4];   /* position, velocity, acceleration, jerk */
extern const int qmpc_x_max_iter;

#ifdef __cplusplus
}
#endif

#endif /* QMPC_X_AXIS_H */
