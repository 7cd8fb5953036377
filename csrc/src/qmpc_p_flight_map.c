/* quadmpc: the flight step's cost-independent parts: configuration check, per-step limits,
 * and the map from the three axis plans to thrust and body rates. */
#include "qmpc_p_flight_internal.h"

static int all_finite(const qmpc_p_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!QMPC_P_ISFINITE(v[i])) {
            return 0;
        }
    }
    return 1;
}

qmpc_error_t qmpc_p_flight_config_check(const qmpc_p_flight_config_t *c)
{
    const qmpc_p_real max_coord = QMPC_P_LIT(QMPC_P_GUIDANCE_MAX_COORD);
    int k;
    if (c == 0) {
        return QMPC_ERR_NULL;
    }
    for (k = 0; k < 3; ++k) {
        if (!qmpc_p_axis_limits_valid(&c->axis[k])) {
            return QMPC_ERR_CONFIG_AXIS_LIMITS;
        }
    }
    if (!(QMPC_P_ISFINITE(c->g) && c->g > QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_GRAVITY;
    }
    if (!(QMPC_P_ISFINITE(c->lookahead) && c->lookahead >= QMPC_P_LIT(QMPC_P_GUIDANCE_MIN_SIZE)
          && c->lookahead <= max_coord)) {
        return QMPC_ERR_LOOKAHEAD;
    }
    if (!(QMPC_P_ISFINITE(c->attitude_gain) && c->attitude_gain >= QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_ATTITUDE_GAIN;
    }
    if (!(QMPC_P_ISFINITE(c->cruise_speed) && c->cruise_speed >= QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_CRUISE_SPEED;
    }
    if (!(c->speed_floor >= QMPC_P_LIT(0.0) && c->speed_floor <= QMPC_P_LIT(1.0))) {
        return QMPC_ERR_CONFIG_SPEED_FLOOR;
    }
    if (!(QMPC_P_ISFINITE(c->f_min) && QMPC_P_ISFINITE(c->f_max) && c->f_min > QMPC_P_LIT(0.0)
          && c->f_max > c->f_min)) {
        return QMPC_ERR_CONFIG_THRUST_LIMITS;
    }
    if (!(QMPC_P_ISFINITE(c->omega_max) && c->omega_max > QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_RATE_LIMIT;
    }
    if (!(c->rate_lead >= QMPC_P_LIT(0.0) && c->rate_lead <= QMPC_P_LIT(1.0))) {
        return QMPC_ERR_CONFIG_RATE_LEAD;
    }
    return QMPC_OK;
}

int qmpc_p_flight_state_valid(const qmpc_p_flight_state_t *st)
{
    return all_finite(st->p, 3) && all_finite(st->v, 3) && all_finite(st->a, 3)
        && all_finite(&st->R[0][0], 9);
}

int qmpc_p_flight_within_range(const qmpc_p_real v[3])
{
    int k;
    for (k = 0; k < 3; ++k) {
        if (!(QMPC_P_FABS(v[k]) <= QMPC_P_LIT(QMPC_P_GUIDANCE_MAX_COORD))) {
            return 0;
        }
    }
    return 1;
}

/* Defined for any input, never NaN/Inf; the rest of the command is already zeroed. */
void qmpc_p_flight_refuse(const qmpc_p_flight_config_t *config, qmpc_error_t error,
                          qmpc_p_flight_command_t *cmd)
{
    const qmpc_p_real g = config != 0 ? config->g : QMPC_P_LIT(9.81);
    int k;
    cmd->thrust = (QMPC_P_ISFINITE(g) && g > QMPC_P_LIT(0.0)) ? g : QMPC_P_LIT(9.81);
    for (k = 0; k < 3; ++k) {
        cmd->body_rates[k] = QMPC_P_LIT(0.0);
        cmd->jerk[k] = QMPC_P_LIT(0.0);
        cmd->acc_cmd[k] = QMPC_P_LIT(0.0);
    }
    cmd->health = 0u;
    cmd->status = QMPC_INVALID_INPUT;
    cmd->error = error;
}

/* Thrust and body rates that realise acceleration a_c and jerk j (differential flatness,
 * zero yaw rate): f = ||a_c - g_vec||, z_d = (a_c - g_vec)/f, the thrust axis must turn at
 * dz/dt = (j - (j.z_d) z_d)/f; a proportional term turns the measured axis z_b toward z_d. */
static qmpc_p_real thrust_and_rates(const qmpc_p_flight_state_t *st, qmpc_p_real g,
                                    qmpc_p_real attitude_gain, const qmpc_p_real a_c[3],
                                    const qmpc_p_real j[3], qmpc_p_real rates[3])
{
    qmpc_p_real t[3], zd[3], zb[3], zdot[3], b[3];
    qmpc_p_real f, jz = QMPC_P_LIT(0.0), dz = QMPC_P_LIT(0.0);
    int k, i;
    t[0] = a_c[0];
    t[1] = a_c[1];
    t[2] = a_c[2] + g;
    f = QMPC_P_SQRT(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    if (f < QMPC_P_LIT(1e-3)) {                /* free fall requested: no thrust axis */
        f = QMPC_P_LIT(1e-3);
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
    rates[2] = QMPC_P_LIT(0.0);
    return f;
}

/* Keep the command inside the actuator limits, reporting each clamp. */
static void clamp_command(const qmpc_p_flight_config_t *cfg, qmpc_p_flight_command_t *cmd)
{
    const qmpc_p_real f = cmd->thrust;
    const qmpc_p_real w0 = QMPC_P_FABS(cmd->body_rates[0]);
    const qmpc_p_real w1 = QMPC_P_FABS(cmd->body_rates[1]);
    const qmpc_p_real big = w0 > w1 ? w0 : w1;    /* scaled norm: no under/overflow */
    const qmpc_p_real w = big > QMPC_P_LIT(0.0)
        ? big * QMPC_P_SQRT((w0 / big) * (w0 / big) + (w1 / big) * (w1 / big))
        : QMPC_P_LIT(0.0);
    if (f < cfg->f_min || f > cfg->f_max) {
        cmd->health |= QMPC_HEALTH_THRUST_SATURATED;
    }
    cmd->thrust = f < cfg->f_min ? cfg->f_min : (f > cfg->f_max ? cfg->f_max : f);
    if (w > cfg->omega_max) {                  /* keep the direction, cut the magnitude; */
        cmd->health |= QMPC_HEALTH_RATES_SATURATED;
        /* divide first: omega_max / w can be subnormal (huge w) and lose precision */
        cmd->body_rates[0] = (cmd->body_rates[0] / w) * cfg->omega_max;
        cmd->body_rates[1] = (cmd->body_rates[1] / w) * cfg->omega_max;
    }
}

void qmpc_p_flight_step_limits(const qmpc_p_flight_config_t *cfg,
                               const qmpc_p_flight_state_t *state,
                               qmpc_p_flight_command_t *command)
{
    qmpc_p_real d[3], n2 = QMPC_P_LIT(0.0), n;
    int k;
    for (k = 0; k < 3; ++k) {
        command->limits[k] = cfg->axis[k];
        d[k] = command->vtp.vtp[k] - state->p[k];
        n2 += d[k] * d[k];
    }
    n = QMPC_P_SQRT(n2);
    if (!(cfg->cruise_speed > QMPC_P_LIT(0.0)) || n < QMPC_P_LIT(1e-6)) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real vmax = cfg->axis[k].v_max;
        const qmpc_p_real floor_v = cfg->speed_floor * vmax;
        qmpc_p_real v = cfg->cruise_speed * QMPC_P_FABS(d[k]) / n;
        v = v < floor_v ? floor_v : v;
        command->limits[k].v_max = v > vmax ? vmax : v;
    }
}

qmpc_status_t qmpc_p_flight_map(const qmpc_p_flight_config_t *config,
                                const qmpc_p_flight_state_t *state, qmpc_status_t worst,
                                qmpc_p_flight_command_t *command)
{
    int k;
    for (k = 0; k < 3; ++k) {
        command->jerk[k] = command->axis[k].jerk[0];
        command->acc_cmd[k] = state->a[k] + command->jerk[k] * QMPC_P_LIT(0.5 * QMPC_P_DT);
        if (command->axis[k].status == QMPC_INFEASIBLE) {
            command->health |= QMPC_HEALTH_AXIS_INFEASIBLE;
        } else if (command->axis[k].status == QMPC_MAX_ITER) {
            command->health |= QMPC_HEALTH_AXIS_MAX_ITER;
        }
    }
    command->thrust = thrust_and_rates(state, config->g, config->attitude_gain, command->acc_cmd,
                                       command->jerk, command->body_rates);
#if QMPC_P_N > 1
    if (config->rate_lead > QMPC_P_LIT(0.0)) {    /* rates the next planned step needs */
        qmpc_p_real a1[3], j1[3], next_rates[3];
        for (k = 0; k < 3; ++k) {
            j1[k] = command->axis[k].jerk[1];
            a1[k] = command->axis[k].acceleration[0] + j1[k] * QMPC_P_LIT(0.5 * QMPC_P_DT);
        }
        (void)thrust_and_rates(state, config->g, QMPC_P_LIT(0.0), a1, j1, next_rates);
        for (k = 0; k < 2; ++k) {
            command->body_rates[k] += config->rate_lead / QMPC_P_LIT(QMPC_P_DT)
                                      * (next_rates[k] - command->body_rates[k]);
        }
    }
#endif
    clamp_command(config, command);
    if (!QMPC_P_ISFINITE(command->thrust) || !all_finite(command->body_rates, 3)
        || !all_finite(command->acc_cmd, 3)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_OVERFLOW, command);   /* e.g. huge |a| or g */
        return QMPC_INVALID_INPUT;
    }
    command->status = worst;
    command->error = QMPC_OK;
    return worst;
}
