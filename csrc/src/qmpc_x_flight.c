/* quadmpc: the flight step of one cost: checks, the carried state, guidance, the three axis
 * solves and the actuator map (stages: qmpc_p_flight_internal.h). */
#include "qmpc_p_flight_internal.h"
#include "qmpc_x_axis.h"
#include "qmpc_x_flight.h"
#include "qmpc_x_flight_defaults.h"

/* Every output field is defined on every path: a caller that reuses its command struct sees
 * the same bytes as one that passes a fresh zeroed struct (replays compare all of them). */
static const qmpc_p_flight_command_t zero_command;
static const qmpc_p_real zero3[3];
static const qmpc_p_axis_warm_t empty_warm;   /* every byte defined: memories compare bitwise */

qmpc_error_t qmpc_x_flight_config_default(const qmpc_p_vehicle_t *vehicle,
                                          qmpc_p_flight_config_t *config)
{
    qmpc_p_axis_limits_t axis[3];
    qmpc_error_t error;
    int k;
    if (vehicle == 0 || config == 0) {
        return QMPC_ERR_NULL;
    }
    error = qmpc_p_vehicle_limits(vehicle, axis);
    if (error == QMPC_OK) {                    /* the config check's rules: config untouched */
        error = qmpc_p_flight_yaw_limits_check(vehicle->yaw_rate_max, vehicle->yaw_accel_max,
                                               vehicle->omega_max);
    }
    if (error != QMPC_OK) {
        return error;
    }
    for (k = 0; k < 3; ++k) {
        config->axis[k] = axis[k];
    }
    config->g = vehicle->g;
    config->f_min = vehicle->f_min;
    config->f_max = vehicle->f_max;
    config->omega_max = vehicle->omega_max;
    config->lookahead = QMPC_P_LIT(QMPC_X_DEFAULT_LOOKAHEAD);
    config->attitude_gain = QMPC_P_LIT(QMPC_X_DEFAULT_ATTITUDE_GAIN);
    config->cruise_speed = QMPC_P_LIT(QMPC_X_DEFAULT_CRUISE_SHARE) * vehicle->v_max_xy;
    config->speed_floor = QMPC_P_LIT(QMPC_X_DEFAULT_SPEED_FLOOR);
    config->speed_margin = QMPC_P_LIT(QMPC_X_DEFAULT_SPEED_MARGIN);
    config->rate_lead = QMPC_P_LIT(QMPC_X_DEFAULT_RATE_LEAD);
    config->pos_blend = QMPC_P_LIT(QMPC_X_DEFAULT_POS_BLEND);
    config->vel_blend = QMPC_P_LIT(QMPC_X_DEFAULT_VEL_BLEND);
    config->acc_blend = QMPC_P_LIT(QMPC_X_DEFAULT_ACC_BLEND);
    config->disturbance_gain = QMPC_P_LIT(QMPC_X_DEFAULT_DISTURBANCE_GAIN);
    config->damping_lead_v = QMPC_P_LIT(QMPC_X_DEFAULT_DAMPING_LEAD_V);
    config->damping_lead_a = QMPC_P_LIT(QMPC_X_DEFAULT_DAMPING_LEAD_A);
    config->ff_lead_v = QMPC_P_LIT(QMPC_X_DEFAULT_FF_LEAD_V);
    config->ff_lead_a = QMPC_P_LIT(QMPC_X_DEFAULT_FF_LEAD_A);
    config->yaw_mode = QMPC_X_DEFAULT_YAW_MODE;
    config->yaw_gain = QMPC_P_LIT(QMPC_X_DEFAULT_YAW_GAIN);
    config->yaw_min_distance = QMPC_P_LIT(QMPC_X_DEFAULT_YAW_MIN_DISTANCE);
    config->yaw_rate_max = vehicle->yaw_rate_max;
    config->yaw_accel_max = vehicle->yaw_accel_max;
    return QMPC_OK;
}

/* The common checks of both steps; QMPC_OK or the error naming the input. */
static qmpc_error_t check_inputs(const qmpc_p_flight_memory_t *memory,
                                 const qmpc_p_flight_config_t *config,
                                 const qmpc_p_flight_state_t *state)
{
    if (memory == 0 || config == 0 || state == 0) {
        return QMPC_ERR_NULL;
    }
    if (!qmpc_p_flight_state_valid(state)) {
        return QMPC_ERR_STATE;
    }
    if (!qmpc_p_flight_attitude_valid(state->R)) {
        return QMPC_ERR_ATTITUDE;
    }
    if (!qmpc_p_flight_memory_valid(memory)) {
        return QMPC_ERR_MEMORY;
    }
    return QMPC_OK;
}

/* Shape, solve (warm-started from memory->warm), map and commit into *next, which the
 * caller keeps only when the step succeeds. */
static qmpc_status_t plan_and_map(const qmpc_p_flight_config_t *config,
                                  const qmpc_p_flight_memory_t *memory,
                                  const qmpc_p_flight_state_t *state, const qmpc_p_real v_t[3],
                                  const qmpc_p_real a_t[3], const qmpc_p_real *yaw,
                                  int path_mode, qmpc_p_flight_plan_t *plan,
                                  qmpc_p_flight_command_t *command,
                                  qmpc_p_flight_memory_t *next)
{
    qmpc_status_t worst = QMPC_SOLVED;
    int k;
    qmpc_p_flight_shape(config, memory, state, v_t, a_t, yaw, path_mode, plan, command);
    for (k = 0; k < 3; ++k) {
        qmpc_p_real x0[3];
        qmpc_status_t s;
        x0[0] = command->initial[k][0] = plan->p0[k];
        x0[1] = command->initial[k][1] = plan->v0[k];
        x0[2] = command->initial[k][2] = plan->a0[k];
        command->axis_target[k] = plan->target[k];
        /* the warm start travels in *next, so a refused step leaves *memory's untouched */
        next->warm[k] = memory->initialized ? memory->warm[k] : empty_warm;
        s = qmpc_x_axis_solve_warm(x0, plan->target[k], &command->limits[k], &next->warm[k],
                                   &command->axis[k]);
        worst = s > worst ? s : worst;
    }
    if (worst == QMPC_INVALID_INPUT) {         /* finite data the solver cannot represent */
        qmpc_p_flight_refuse(config, QMPC_ERR_OVERFLOW, command);
        return QMPC_INVALID_INPUT;
    }
    if (qmpc_p_flight_map(config, state, worst, plan, command) == QMPC_INVALID_INPUT) {
        return QMPC_INVALID_INPUT;
    }
    if (!qmpc_p_flight_commit(config, state, plan, command, next)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_OVERFLOW, command);
        return QMPC_INVALID_INPUT;
    }
    return worst;
}

qmpc_status_t qmpc_x_flight_step(qmpc_p_flight_memory_t *memory, qmpc_p_guidance_t *guidance,
                                 const qmpc_p_path_t *path,
                                 const qmpc_p_flight_config_t *config,
                                 const qmpc_p_flight_state_t *state, const qmpc_p_real *yaw,
                                 qmpc_p_flight_command_t *command)
{
    qmpc_p_guidance_t next_guidance;
    qmpc_p_flight_memory_t next_memory;
    qmpc_p_flight_plan_t plan;
    qmpc_p_real moved2 = QMPC_P_LIT(0.0);
    qmpc_status_t status;
    qmpc_error_t error;
    int k;

    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    error = (guidance == 0 || path == 0) ? QMPC_ERR_NULL : check_inputs(memory, config, state);
    if (error == QMPC_OK && yaw != 0 && !qmpc_p_flight_yaw_valid(*yaw)) {
        error = QMPC_ERR_YAW;
    }
    if (error != QMPC_OK) {
        qmpc_p_flight_refuse(config, error, command);
        return QMPC_INVALID_INPUT;
    }
    qmpc_p_flight_begin(config, memory, state, &plan);
    next_guidance = *guidance;                 /* commit progress only on success */
    error = qmpc_p_guidance_update(&next_guidance, path, plan.p0, config->lookahead,
                                   &command->vtp);
    if (error != QMPC_OK) {
        qmpc_p_flight_refuse(config, error, command);
        return QMPC_INVALID_INPUT;
    }
    plan.speed = config->cruise_speed;
    if (config->cruise_speed > QMPC_P_LIT(0.0)) {  /* the speed the path allows here */
        qmpc_p_speed_plan_t sp;
        qmpc_p_flight_speed_plan(config, &sp);
        error = qmpc_p_guidance_speed(&next_guidance, path, config->lookahead, &sp,
                                      &plan.speed);
        if (error != QMPC_OK) {
            qmpc_p_flight_refuse(config, error, command);
            return QMPC_INVALID_INPUT;
        }
    }
    status = plan_and_map(config, memory, state, zero3, zero3, yaw, 1, &plan, command,
                          &next_memory);
    if (status == QMPC_INVALID_INPUT) {
        return status;
    }
    /* a jump: progress advanced by more than the vehicle moved plus L, or the guidance saw one
     * (refused: progress held for this sample; accepted: two samples agreed) */
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real dk = plan.p0[k] - guidance->last_pos[k];
        moved2 += dk * dk;
    }
    if (next_guidance.progress - guidance->progress > QMPC_P_SQRT(moved2) + config->lookahead
        || command->vtp.jump != QMPC_P_GUIDANCE_JUMP_NONE) {     /* or a jump the guidance held */
        command->health |= QMPC_HEALTH_PROGRESS_JUMP;
    }
    if (command->vtp.mode == QMPC_GUIDANCE_RECOVERING) {     /* beyond L: heading back */
        command->health |= QMPC_HEALTH_RECOVERING;
    }
    if (plan.speed < config->cruise_speed) {                 /* the path's speed plan */
        command->health |= QMPC_HEALTH_SPEED_LIMITED;
    }
    command->speed_limit = plan.speed;
    *guidance = next_guidance;
    *memory = next_memory;
    return status;
}

qmpc_status_t qmpc_x_flight_step_to_target(qmpc_p_flight_memory_t *memory,
                                           const qmpc_p_flight_config_t *config,
                                           const qmpc_p_flight_state_t *state,
                                           const qmpc_p_flight_target_t *target,
                                           qmpc_p_flight_command_t *command)
{
    qmpc_p_flight_memory_t next_memory;
    qmpc_p_flight_plan_t plan;
    qmpc_p_real d2 = QMPC_P_LIT(0.0);
    qmpc_status_t status;
    qmpc_error_t error;
    int k;
    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    error = target == 0 ? QMPC_ERR_NULL : check_inputs(memory, config, state);
    if (error == QMPC_OK && !qmpc_p_flight_within_range(state->p)) {
        error = QMPC_ERR_POSITION;
    } else if (error == QMPC_OK && !qmpc_p_flight_within_range(target->p)) {   /* NaN too */
        error = QMPC_ERR_TARGET;
    } else if (error == QMPC_OK && !(qmpc_p_flight_within_range(target->v)
                                     && qmpc_p_flight_within_range(target->a))) {
        error = QMPC_ERR_TARGET_MOTION;
    } else if (error == QMPC_OK && target->use_yaw && !qmpc_p_flight_yaw_valid(target->yaw)) {
        error = QMPC_ERR_YAW;
    }
    if (error != QMPC_OK) {
        qmpc_p_flight_refuse(config, error, command);
        return QMPC_INVALID_INPUT;
    }
    qmpc_p_flight_begin(config, memory, state, &plan);
    if (!qmpc_p_flight_within_range(plan.p0)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_POSITION, command);
        return QMPC_INVALID_INPUT;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real dk = target->p[k] - state->p[k];
        command->vtp.vtp[k] = target->p[k];
        command->vtp.nearest[k] = target->p[k];
        d2 += dk * dk;
    }
    command->vtp.cross_track = QMPC_P_SQRT(d2);   /* distance to the target */
    command->vtp.progress = QMPC_P_LIT(0.0);
    command->vtp.mode = QMPC_GUIDANCE_TARGET;
    command->vtp.lookahead = config->lookahead;
    plan.speed = config->cruise_speed;
    status = plan_and_map(config, memory, state, target->v, target->a,
                          target->use_yaw ? &target->yaw : 0, 0, &plan, command, &next_memory);
    if (status != QMPC_INVALID_INPUT) {
        command->speed_limit = plan.speed;
        *memory = next_memory;
    }
    return status;
}
