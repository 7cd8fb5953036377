/* quadmpc: the flight step of one cost: guidance, the three axis solves, the thrust map. */
#include "qmpc_p_flight_internal.h"
#include "qmpc_x_axis.h"
#include "qmpc_x_flight.h"

/* Every output field is defined on every path: a caller that reuses its command struct sees
 * the same bytes as one that passes a fresh zeroed struct (replays compare all of them). */
static const qmpc_p_flight_command_t zero_command;

/* The three axis solves toward command->vtp.vtp, then the thrust/rate map. */
static qmpc_status_t plan_and_map(const qmpc_p_flight_config_t *config,
                                  const qmpc_p_flight_state_t *state,
                                  qmpc_p_flight_command_t *command)
{
    qmpc_status_t worst = QMPC_SOLVED;
    int k;
    qmpc_p_flight_step_limits(config, state, command);
    for (k = 0; k < 3; ++k) {
        qmpc_p_real x0[3];
        qmpc_status_t s;
        x0[0] = state->p[k];
        x0[1] = state->v[k];
        x0[2] = state->a[k];
        s = qmpc_x_axis_solve(x0, command->vtp.vtp[k], &command->limits[k], &command->axis[k]);
        worst = s > worst ? s : worst;
    }
    if (worst == QMPC_INVALID_INPUT) {         /* finite data the solver cannot represent */
        qmpc_p_flight_refuse(config, QMPC_ERR_OVERFLOW, command);
        return QMPC_INVALID_INPUT;
    }
    return qmpc_p_flight_map(config, state, worst, command);
}

qmpc_status_t qmpc_x_flight_step(qmpc_p_guidance_t *guidance, const qmpc_p_path_t *path,
                                 const qmpc_p_flight_config_t *config,
                                 const qmpc_p_flight_state_t *state,
                                 qmpc_p_flight_command_t *command)
{
    qmpc_p_guidance_t next;
    qmpc_status_t status;
    qmpc_error_t error;

    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    if (guidance == 0 || path == 0 || config == 0 || state == 0) {
        qmpc_p_flight_refuse(config, QMPC_ERR_NULL, command);
        return QMPC_INVALID_INPUT;
    }
    if (!qmpc_p_flight_state_valid(state)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_STATE, command);
        return QMPC_INVALID_INPUT;
    }
    next = *guidance;                          /* commit progress only on success */
    error = qmpc_p_guidance_update(&next, path, state->p, config->lookahead, &command->vtp);
    if (error != QMPC_OK) {
        qmpc_p_flight_refuse(config, error, command);
        return QMPC_INVALID_INPUT;
    }
    status = plan_and_map(config, state, command);
    if (status != QMPC_INVALID_INPUT) {
        *guidance = next;
    }
    return status;
}

qmpc_status_t qmpc_x_flight_step_to_target(const qmpc_p_flight_config_t *config,
                                           const qmpc_p_flight_state_t *state,
                                           const qmpc_p_real target[3],
                                           qmpc_p_flight_command_t *command)
{
    qmpc_p_real d2 = QMPC_P_LIT(0.0);
    int k;
    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    if (config == 0 || state == 0 || target == 0) {
        qmpc_p_flight_refuse(config, QMPC_ERR_NULL, command);
        return QMPC_INVALID_INPUT;
    }
    if (!qmpc_p_flight_state_valid(state)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_STATE, command);
        return QMPC_INVALID_INPUT;
    }
    if (!qmpc_p_flight_within_range(state->p)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_POSITION, command);
        return QMPC_INVALID_INPUT;
    }
    if (!qmpc_p_flight_within_range(target)) {   /* also NaN/Inf */
        qmpc_p_flight_refuse(config, QMPC_ERR_TARGET, command);
        return QMPC_INVALID_INPUT;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real dk = target[k] - state->p[k];
        command->vtp.vtp[k] = target[k];
        command->vtp.nearest[k] = target[k];
        d2 += dk * dk;
    }
    command->vtp.cross_track = QMPC_P_SQRT(d2);   /* distance to the target */
    command->vtp.progress = QMPC_P_LIT(0.0);
    command->vtp.mode = QMPC_GUIDANCE_TARGET;
    return plan_and_map(config, state, command);
}
