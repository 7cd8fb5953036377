/* quadmpc: the generated solver of one cost for one decoupled axis (types: qmpc_p_axis_types.h). */
#ifndef QMPC_X_AXIS_H
#define QMPC_X_AXIS_H

#include "qmpc_p_axis_types.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Solve one axis. state = {p0, v0, a0}. Never writes NaN/Inf into *out; returns out->status:
 * QMPC_INVALID_INPUT for non-finite or invalid inputs, finite ones that overflow, and offsets
 * beyond qmpc_x_resolvable_range (then all outputs are 0).
 * Reentrant: all work arrays are on the stack and sized at code generation. */
qmpc_status_t qmpc_x_axis_solve(const qmpc_p_real state[3], qmpc_p_real target,
                                const qmpc_p_axis_limits_t *limits, qmpc_p_axis_result_t *out);

/* qmpc_x_axis_solve, warm-started from *warm and leaving this solve's active set in it.
 * warm may be NULL: then exactly qmpc_x_axis_solve. Same outputs and statuses; the answer
 * agrees with the cold solve within the solver tolerances (it is the same QP; the path to
 * it may differ). Only an optimum is taken from a warm attempt: one that ends infeasible or
 * at the cap is redone cold, so the status is never worse than the cold solve's and
 * out->iterations counts both attempts. A solve that returns QMPC_INVALID_INPUT or
 * QMPC_MAX_ITER empties *warm. Work: at most the fast-path check plus twice the iteration
 * cap, see docs/worst-case.md. */
qmpc_status_t qmpc_x_axis_solve_warm(const qmpc_p_real state[3], qmpc_p_real target,
                                     const qmpc_p_axis_limits_t *limits,
                                     qmpc_p_axis_warm_t *warm, qmpc_p_axis_result_t *out);

/* Empty a warm-start state (the next warm solve starts cold); NULL is ignored. Call it when
 * the sequence of problems is interrupted (a pause, a new flight, changed limits are fine). */
void qmpc_x_axis_warm_reset(qmpc_p_axis_warm_t *warm);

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
/* The resolvable range, per unit of j_max: target distance |target - p0|, and how far p0,
 * v0, a0 may lie outside their boxes. A solve whose offsets exceed range[k] * j_max returns
 * QMPC_INVALID_INPUT (the precision cannot resolve the jerk box against them; see
 * docs/worst-case.md). A zero jerk box accepts any offset. */
extern const double qmpc_x_resolvable_range[4];   /* target, position, velocity, acceleration */

#ifdef __cplusplus
}
#endif

#endif /* QMPC_X_AXIS_H */
