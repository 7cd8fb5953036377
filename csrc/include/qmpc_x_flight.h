/* quadmpc: the flight step of one cost (types: qmpc_p_flight_types.h).
 *
 * A pure function over explicit, caller-owned structs. Two of them carry state across steps
 * and are written only when a step succeeds: the guidance progress (qmpc_p_guidance_t) and
 * the flight memory (qmpc_p_flight_memory_t: prediction, planned acceleration, disturbance
 * estimate, last thrust, yaw reference, the axis solvers' warm starts). No heap, no I/O,
 * bounded time.
 */
#ifndef QMPC_X_FLIGHT_H
#define QMPC_X_FLIGHT_H

#include "qmpc_p_flight_types.h"
#include "qmpc_p_vehicle.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A configuration that flies: the vehicle's boxes (qmpc_p_vehicle_limits), g, actuator and
 * yaw limits, cruise at 0.9 v_max_xy, and this cost's defaults, with its damping and
 * feed-forward leads designed at codegen (docs/flight.md). Returns QMPC_OK, or the
 * QMPC_ERR_VEHICLE_* naming the bad vehicle field, or QMPC_ERR_CONFIG_YAW_RATE_MAX /
 * _YAW_ACCEL_MAX for a vehicle yaw limit the config check would refuse (config untouched).
 * Change fields afterwards as needed, then qmpc_p_flight_config_check(). */
qmpc_error_t qmpc_x_flight_config_default(const qmpc_p_vehicle_t *vehicle,
                                          qmpc_p_flight_config_t *config);

/* One control step along a path. config must have passed qmpc_p_flight_config_check().
 * yaw: NULL = config->yaw_mode, else the yaw (rad) to fly this step. On invalid input
 * (NaN/Inf state or memory, guidance error, or finite values so large that the command
 * overflows) returns QMPC_INVALID_INPUT with command->error naming the input, leaves
 * *memory and *guidance untouched and writes a safe command: thrust g, zero rates and jerk,
 * acc_cmd 0. The caller decides what hover means on its airframe. */
qmpc_status_t qmpc_x_flight_step(qmpc_p_flight_memory_t *memory, qmpc_p_guidance_t *guidance,
                                 const qmpc_p_path_t *path,
                                 const qmpc_p_flight_config_t *config,
                                 const qmpc_p_flight_state_t *state, const qmpc_p_real *yaw,
                                 qmpc_p_flight_command_t *command);

/* The same step toward an externally given target that may move every call ("the desired end
 * state evolves over time"): no path, no guidance state; target->v and target->a are
 * feed-forward. vtp.vtp = target->p, vtp.cross_track = distance to it, vtp.mode =
 * QMPC_GUIDANCE_TARGET. Invalid input as for qmpc_x_flight_step(), and also a target or
 * position beyond the guidance coordinate range. */
qmpc_status_t qmpc_x_flight_step_to_target(qmpc_p_flight_memory_t *memory,
                                           const qmpc_p_flight_config_t *config,
                                           const qmpc_p_flight_state_t *state,
                                           const qmpc_p_flight_target_t *target,
                                           qmpc_p_flight_command_t *command);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_X_FLIGHT_H */
