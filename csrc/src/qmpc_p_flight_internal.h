/* quadmpc: the flight step's cost-independent parts, for the per-cost step files (private). */
#ifndef QMPC_P_FLIGHT_INTERNAL_H
#define QMPC_P_FLIGHT_INTERNAL_H

#include "qmpc_p_flight_types.h"
#include "qmpc_p_math.h"

/* The state estimate is finite (position range is the guidance's business). */
int qmpc_p_flight_state_valid(const qmpc_p_flight_state_t *state);

/* |v_k| within the guidance coordinate range, so target distances stay finite. */
int qmpc_p_flight_within_range(const qmpc_p_real v[3]);

/* Hover thrust g, zero rates, jerk and acc_cmd; status INVALID_INPUT with the given error. */
void qmpc_p_flight_refuse(const qmpc_p_flight_config_t *config, qmpc_error_t error,
                          qmpc_p_flight_command_t *command);

/* Per-axis boxes of this step: the configured ones with direction-aware |v| bounds toward
 * command->vtp.vtp, written to command->limits. */
void qmpc_p_flight_step_limits(const qmpc_p_flight_config_t *config,
                               const qmpc_p_flight_state_t *state,
                               qmpc_p_flight_command_t *command);

/* Thrust and rates from the three plans in command->axis (worst status given), clamps and
 * health flags; refuses with QMPC_ERR_OVERFLOW if the command is not finite. */
qmpc_status_t qmpc_p_flight_map(const qmpc_p_flight_config_t *config,
                                const qmpc_p_flight_state_t *state, qmpc_status_t worst,
                                qmpc_p_flight_command_t *command);

#endif /* QMPC_P_FLIGHT_INTERNAL_H */
