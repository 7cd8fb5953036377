/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc: flight step (template; see qmpc_s64_flight.h). */
#include "qmpc_s64_flight.h"

/* Every output field is defined on every path: a caller that reuses its command struct sees
 * the same bytes as one that passes a fresh zeroed struct (replays compare all of them). */
static const qmpc_s64_flight_command_t zero_command = {0};

static int all_finite(const qmpc_s64_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!QMPC_S64_ISFINITE(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* Hover thrust, zero rates and jerk, acc_cmd = 0: defined for any input, never NaN/Inf. */
static void safe_command(qmpc_s64_real g, qmpc_s64_flight_command_t *cmd)
{
    int k;
    cmd->thrust = (QMPC_S64_ISFINITE(g) && g > QMPC_S64_LIT(0.0)) ? g : QMPC_S64_LIT(9.81);
    for (k = 0; k < 3; ++k) {
        cmd->body_rates[k] = QMPC_S64_LIT(0.0);
        cmd->jerk[k] = QMPC_S64_LIT(0.0);
        cmd->acc_cmd[k] = QMPC_S64_LIT(0.0);
    }
    cmd->thrust_clamped = 0;
    cmd->rates_clamped = 0;
    cmd->status = QMPC_INVALID_INPUT;
}

/* Thrust and body rates that realise acceleration a_c and jerk j (differential flatness,
 * yaw held): f = ||a_c - g_vec||, z_d = (a_c - g_vec)/f, the thrust axis must turn at
 * dz/dt = (j - (j.z_d) z_d)/f; a proportional term turns the measured axis z_b toward z_d. */
static qmpc_s64_real thrust_and_rates(const qmpc_s64_flight_state_t *st, qmpc_s64_real g,
                                    qmpc_s64_real attitude_gain, const qmpc_s64_real a_c[3],
                                    const qmpc_s64_real j[3], qmpc_s64_real rates[3])
{
    qmpc_s64_real t[3], zd[3], zb[3], zdot[3], b[3];
    qmpc_s64_real f, jz = QMPC_S64_LIT(0.0), dz = QMPC_S64_LIT(0.0);
    int k, i;
    t[0] = a_c[0];
    t[1] = a_c[1];
    t[2] = a_c[2] + g;
    f = QMPC_S64_SQRT(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    if (f < QMPC_S64_LIT(1e-3)) {                /* free fall requested: no thrust axis */
        f = QMPC_S64_LIT(1e-3);
        t[2] = f;
    }
    for (k = 0; k < 3; ++k) {
        zd[k] = t[k] / f;
        zb[k] = st->R[k][2];
        jz += j[k] * zd[k];
        dz += zd[k] * zb[k];
    }
    for (k = 0; k < 3; ++k) {
        zdot[k] = (j[k] - jz * zd[k]) / f + attitude_gain * (zd[k] - dz * zb[k]);
    }
    for (i = 0; i < 3; ++i) {                  /* b = R^T zdot, body frame */
        b[i] = st->R[0][i] * zdot[0] + st->R[1][i] * zdot[1] + st->R[2][i] * zdot[2];
    }
    /* d(R e3)/dt = R (w x e3) = R (w2, -w1, 0) */
    rates[0] = -b[1];
    rates[1] = b[0];
    rates[2] = QMPC_S64_LIT(0.0);
    return f;
}

/* Keep the command inside the actuator limits, reporting each clamp. */
static void clamp_command(const qmpc_s64_flight_config_t *cfg, qmpc_s64_flight_command_t *cmd)
{
    const qmpc_s64_real f = cmd->thrust;
    cmd->thrust_clamped = f < cfg->f_min || f > cfg->f_max;
    cmd->thrust = f < cfg->f_min ? cfg->f_min : (f > cfg->f_max ? cfg->f_max : f);
    {
        const qmpc_s64_real w0 = QMPC_S64_FABS(cmd->body_rates[0]);
        const qmpc_s64_real w1 = QMPC_S64_FABS(cmd->body_rates[1]);
        const qmpc_s64_real big = w0 > w1 ? w0 : w1;    /* scaled norm: no under/overflow */
        const qmpc_s64_real w = big > QMPC_S64_LIT(0.0)
            ? big * QMPC_S64_SQRT((w0 / big) * (w0 / big) + (w1 / big) * (w1 / big))
            : QMPC_S64_LIT(0.0);
        cmd->rates_clamped = w > cfg->omega_max;
        if (cmd->rates_clamped) {              /* keep the direction, cut the magnitude; */
            /* divide first: omega_max / w can be subnormal (huge w) and lose precision */
            cmd->body_rates[0] = (cmd->body_rates[0] / w) * cfg->omega_max;
            cmd->body_rates[1] = (cmd->body_rates[1] / w) * cfg->omega_max;
        }
    }
}

/* Per-axis limits of this step: the configured boxes with direction-aware |v| bounds. */
static void step_limits(const qmpc_s64_flight_config_t *cfg, const qmpc_s64_real pos[3],
                        const qmpc_s64_real vtp[3], qmpc_s64_axis_limits_t lim[3])
{
    qmpc_s64_real d[3], n2 = QMPC_S64_LIT(0.0), n;
    int k;
    for (k = 0; k < 3; ++k) {
        lim[k] = cfg->axis[k];
        d[k] = vtp[k] - pos[k];
        n2 += d[k] * d[k];
    }
    n = QMPC_S64_SQRT(n2);
    if (!(cfg->cruise_speed > QMPC_S64_LIT(0.0)) || n < QMPC_S64_LIT(1e-6)) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_s64_real vmax = cfg->axis[k].v_max;
        qmpc_s64_real v = cfg->cruise_speed * QMPC_S64_FABS(d[k]) / n;
        if (!QMPC_S64_ISFINITE(vmax)) {
            continue;                          /* invalid box: the axis solve rejects it */
        }
        const qmpc_s64_real floor_v = cfg->speed_floor * vmax;
        v = v < floor_v ? floor_v : v;
        lim[k].v_max = v > vmax ? vmax : v;
    }
}

static int inputs_valid(const qmpc_s64_flight_config_t *config, const qmpc_s64_flight_state_t *state)
{
    return config != 0 && state != 0 && all_finite(state->p, 3) && all_finite(state->v, 3)
        && all_finite(state->a, 3) && all_finite(&state->R[0][0], 9) && QMPC_S64_ISFINITE(config->g)
        && config->g > QMPC_S64_LIT(0.0) && QMPC_S64_ISFINITE(config->attitude_gain)
        && config->attitude_gain >= QMPC_S64_LIT(0.0) && QMPC_S64_ISFINITE(config->cruise_speed)
        && config->cruise_speed >= QMPC_S64_LIT(0.0) && config->speed_floor >= QMPC_S64_LIT(0.0)
        && config->speed_floor <= QMPC_S64_LIT(1.0) && QMPC_S64_ISFINITE(config->f_min)
        && QMPC_S64_ISFINITE(config->f_max) && config->f_min > QMPC_S64_LIT(0.0)
        && config->f_max > config->f_min && QMPC_S64_ISFINITE(config->omega_max)
        && config->omega_max > QMPC_S64_LIT(0.0) && QMPC_S64_ISFINITE(config->rate_lead)
        && config->rate_lead >= QMPC_S64_LIT(0.0) && config->rate_lead <= QMPC_S64_LIT(1.0);
}

/* The three axis solves toward command->vtp.vtp and the thrust/rate map. */
static qmpc_status_t plan_and_map(const qmpc_s64_flight_config_t *config,
                                  const qmpc_s64_flight_state_t *state,
                                  qmpc_s64_flight_command_t *command)
{
    qmpc_s64_axis_limits_t lim[3];
    qmpc_s64_real a_c[3], j[3];
    qmpc_status_t worst = QMPC_SOLVED;
    int k;
    step_limits(config, state->p, command->vtp.vtp, lim);
    for (k = 0; k < 3; ++k) {
        qmpc_s64_real x0[3];
        qmpc_status_t s;
        x0[0] = state->p[k];
        x0[1] = state->v[k];
        x0[2] = state->a[k];
        s = qmpc_s64_axis_solve(x0, command->vtp.vtp[k], &lim[k], &command->axis[k]);
        worst = s > worst ? s : worst;
        j[k] = command->axis[k].jerk[0];
        a_c[k] = state->a[k] + j[k] * QMPC_S64_LIT(0.5 * QMPC_S64_DT);
    }
    if (worst == QMPC_INVALID_INPUT) {
        safe_command(config->g, command);
        return QMPC_INVALID_INPUT;
    }
    for (k = 0; k < 3; ++k) {
        command->jerk[k] = j[k];
        command->acc_cmd[k] = a_c[k];
    }
    command->thrust = thrust_and_rates(state, config->g, config->attitude_gain, a_c, j,
                                       command->body_rates);
#if QMPC_S64_N > 1
    if (config->rate_lead > QMPC_S64_LIT(0.0)) {    /* rates the next planned step needs */
        qmpc_s64_real a1[3], j1[3], next_rates[3];
        for (k = 0; k < 3; ++k) {
            j1[k] = command->axis[k].jerk[1];
            a1[k] = command->axis[k].acceleration[0] + j1[k] * QMPC_S64_LIT(0.5 * QMPC_S64_DT);
        }
        (void)thrust_and_rates(state, config->g, QMPC_S64_LIT(0.0), a1, j1, next_rates);
        for (k = 0; k < 2; ++k) {
            command->body_rates[k] += config->rate_lead / QMPC_S64_LIT(QMPC_S64_DT)
                                      * (next_rates[k] - command->body_rates[k]);
        }
    }
#endif
    clamp_command(config, command);
    if (!QMPC_S64_ISFINITE(command->thrust) || !all_finite(command->body_rates, 3)
        || !all_finite(command->acc_cmd, 3)) {
        safe_command(config->g, command);   /* finite inputs that overflow (|a|, g) */
        return QMPC_INVALID_INPUT;
    }
    command->status = worst;
    return worst;
}

qmpc_status_t qmpc_s64_flight_step(qmpc_s64_guidance_t *guidance, const qmpc_s64_path_t *path,
                                 const qmpc_s64_flight_config_t *config,
                                 const qmpc_s64_flight_state_t *state,
                                 qmpc_s64_flight_command_t *command)
{
    qmpc_s64_guidance_t next;
    qmpc_status_t status;

    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    if (guidance == 0 || path == 0 || !inputs_valid(config, state)) {
        safe_command(config != 0 ? config->g : QMPC_S64_LIT(9.81), command);
        return QMPC_INVALID_INPUT;
    }
    next = *guidance;                          /* commit progress only on success */
    command->guidance_code = qmpc_s64_guidance_update(&next, path, state->p, config->lookahead,
                                                    &command->vtp);
    if (command->guidance_code != 0) {
        safe_command(config->g, command);
        return QMPC_INVALID_INPUT;
    }
    status = plan_and_map(config, state, command);
    if (status != QMPC_INVALID_INPUT) {
        *guidance = next;
    }
    return status;
}

/* The guidance's coordinate range also bounds a given target, so distances stay finite. */
static int within_range(const qmpc_s64_real v[3])
{
    int k;
    for (k = 0; k < 3; ++k) {
        if (!(QMPC_S64_FABS(v[k]) <= QMPC_S64_LIT(QMPC_S64_GUIDANCE_MAX_COORD))) {
            return 0;
        }
    }
    return 1;
}

qmpc_status_t qmpc_s64_flight_step_to_target(const qmpc_s64_flight_config_t *config,
                                           const qmpc_s64_flight_state_t *state,
                                           const qmpc_s64_real target[3],
                                           qmpc_s64_flight_command_t *command)
{
    int k;
    qmpc_s64_real d2 = QMPC_S64_LIT(0.0);
    if (command == 0) {
        return QMPC_INVALID_INPUT;
    }
    *command = zero_command;
    if (target == 0 || !inputs_valid(config, state) || !all_finite(target, 3)
        || !within_range(target) || !within_range(state->p)) {
        safe_command(config != 0 ? config->g : QMPC_S64_LIT(9.81), command);
        return QMPC_INVALID_INPUT;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_s64_real dk = target[k] - state->p[k];
        command->vtp.vtp[k] = target[k];
        command->vtp.nearest[k] = target[k];
        d2 += dk * dk;
    }
    command->vtp.cross_track = QMPC_S64_SQRT(d2);   /* distance to the target */
    command->vtp.progress = QMPC_S64_LIT(0.0);
    command->vtp.mode = QMPC_S64_GUIDANCE_TARGET;
    return plan_and_map(config, state, command);
}
