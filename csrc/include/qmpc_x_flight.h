/* quadmpc: the flight step of one cost (types: qmpc_p_flight_types.h).
 *
 * A pure function over explicit, caller-owned structs: the guidance progress is the only
 * state, and it is committed only when the step succeeds.
 */
#ifndef QMPC_X_FLIGHT_H
#define QMPC_X_FLIGHT_H

#include "qmpc_p_flight_types.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One control step. config must have passed qmpc_p_flight_config_check(). On invalid input
 * (NaN/Inf state, guidance error, or finite values so large that the command overflows)
 * returns QMPC_INVALID_INPUT with command->error naming the input, leaves *guidance untouched
 * and writes a safe command: thrust g, zero rates and jerk, acc_cmd 0. The caller decides
 * what hover means on its airframe. */
qmpc_status_t qmpc_x_flight_step(qmpc_p_guidance_t *guidance, const qmpc_p_path_t *path,
                                 const qmpc_p_flight_config_t *config,
                                 const qmpc_p_flight_state_t *state,
                                 qmpc_p_flight_command_t *command);

/* The same step toward an externally given target point that may move every call ("the
 * desired end state evolves over time"): no path, no guidance state. vtp.vtp = target,
 * vtp.cross_track = distance to it, vtp.mode = QMPC_GUIDANCE_TARGET. Invalid input as for
 * qmpc_x_flight_step(), and also a target or position beyond the guidance coordinate range. */
qmpc_status_t qmpc_x_flight_step_to_target(const qmpc_p_flight_config_t *config,
                                           const qmpc_p_flight_state_t *state,
                                           const qmpc_p_real target[3],
                                           qmpc_p_flight_command_t *command);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_X_FLIGHT_H */
