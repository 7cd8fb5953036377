/* quadmpc: the flight step's input checks: configuration, state, memory, safe command. */
#include "qmpc_p_flight_internal.h"

int qmpc_p_flight_all_finite(const qmpc_p_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!QMPC_P_ISFINITE(v[i])) {
            return 0;
        }
    }
    return 1;
}

static int finite_nonneg(qmpc_p_real x)
{
    return QMPC_P_ISFINITE(x) && x >= QMPC_P_LIT(0.0);
}

static int fraction(qmpc_p_real x)
{
    return x >= QMPC_P_LIT(0.0) && x <= QMPC_P_LIT(1.0);   /* false for NaN */
}

qmpc_error_t qmpc_p_flight_yaw_limits_check(qmpc_p_real yaw_rate_max, qmpc_p_real yaw_accel_max,
                                            qmpc_p_real omega_max)
{
    /* yaw never gets more rate than roll/pitch: yaw authority is the weaker one */
    if (!(QMPC_P_ISFINITE(yaw_rate_max) && yaw_rate_max > QMPC_P_LIT(0.0)
          && yaw_rate_max <= omega_max)) {
        return QMPC_ERR_CONFIG_YAW_RATE_MAX;
    }
    if (!(QMPC_P_ISFINITE(yaw_accel_max) && yaw_accel_max > QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_YAW_ACCEL_MAX;
    }
    return QMPC_OK;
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
    /* Holding a position needs zero horizontal acceleration; the disturbance bounds and the
     * re-split boxes under a thrust deficit are built around it. */
    for (k = 0; k < 2; ++k) {
        if (!(c->axis[k].a_min <= QMPC_P_LIT(0.0) && c->axis[k].a_max >= QMPC_P_LIT(0.0))) {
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
    if (!finite_nonneg(c->attitude_gain)) {
        return QMPC_ERR_CONFIG_ATTITUDE_GAIN;
    }
    if (!finite_nonneg(c->cruise_speed)) {
        return QMPC_ERR_CONFIG_CRUISE_SPEED;
    }
    if (!fraction(c->speed_floor)) {
        return QMPC_ERR_CONFIG_SPEED_FLOOR;
    }
    if (!finite_nonneg(c->speed_margin)) {
        return QMPC_ERR_CONFIG_SPEED_MARGIN;
    }
    if (!(QMPC_P_ISFINITE(c->f_min) && QMPC_P_ISFINITE(c->f_max) && c->f_min > QMPC_P_LIT(0.0)
          && c->f_max > c->f_min)) {
        return QMPC_ERR_CONFIG_THRUST_LIMITS;
    }
    if (!(QMPC_P_ISFINITE(c->omega_max) && c->omega_max > QMPC_P_LIT(0.0))) {
        return QMPC_ERR_CONFIG_RATE_LIMIT;
    }
    if (!fraction(c->rate_lead)) {
        return QMPC_ERR_CONFIG_RATE_LEAD;
    }
    if (!fraction(c->pos_blend)) {
        return QMPC_ERR_CONFIG_POS_BLEND;
    }
    if (!fraction(c->vel_blend)) {
        return QMPC_ERR_CONFIG_VEL_BLEND;
    }
    if (!fraction(c->acc_blend)) {
        return QMPC_ERR_CONFIG_ACC_BLEND;
    }
    /* k dt <= 1: the estimate moves at most all the way to the new measurement */
    if (!(c->disturbance_gain >= QMPC_P_LIT(0.0)
          && c->disturbance_gain <= QMPC_P_LIT(1.0 / QMPC_P_DT))) {
        return QMPC_ERR_CONFIG_DISTURBANCE_GAIN;
    }
    if (!(finite_nonneg(c->damping_lead_v) && finite_nonneg(c->damping_lead_a))) {
        return QMPC_ERR_CONFIG_DAMPING_LEAD;
    }
    if (!(QMPC_P_ISFINITE(c->ff_lead_v) && QMPC_P_ISFINITE(c->ff_lead_a))) {
        return QMPC_ERR_CONFIG_FEEDFORWARD_LEAD;
    }
    if (c->yaw_mode != QMPC_P_YAW_HOLD && c->yaw_mode != QMPC_P_YAW_PATH) {
        return QMPC_ERR_CONFIG_YAW_MODE;
    }
    if (!finite_nonneg(c->yaw_gain)) {
        return QMPC_ERR_CONFIG_YAW_GAIN;
    }
    if (!finite_nonneg(c->yaw_min_distance)) {
        return QMPC_ERR_CONFIG_YAW_DISTANCE;
    }
    return qmpc_p_flight_yaw_limits_check(c->yaw_rate_max, c->yaw_accel_max, c->omega_max);
}

void qmpc_p_flight_memory_reset(qmpc_p_flight_memory_t *memory)
{
    static const qmpc_p_flight_memory_t zero_memory;
    if (memory != 0) {
        *memory = zero_memory;
    }
}

int qmpc_p_flight_state_valid(const qmpc_p_flight_state_t *st)
{
    return qmpc_p_flight_all_finite(st->p, 3) && qmpc_p_flight_all_finite(st->v, 3)
        && qmpc_p_flight_all_finite(st->a, 3) && qmpc_p_flight_all_finite(&st->R[0][0], 9);
}

const double qmpc_p_attitude_tolerance = QMPC_P_ATTITUDE_TOLERANCE;

int qmpc_p_flight_attitude_valid(const qmpc_p_real R[3][3])
{
    const qmpc_p_real tol = QMPC_P_LIT(QMPC_P_ATTITUDE_TOLERANCE);
    qmpc_p_real det;
    int i, j, k;
    /* R^T R = I within tol, entry by entry (an overflowing product is +-Inf or NaN: refused) */
    for (i = 0; i < 3; ++i) {
        for (j = i; j < 3; ++j) {
            qmpc_p_real m = QMPC_P_LIT(0.0);
            for (k = 0; k < 3; ++k) {
                m += R[k][i] * R[k][j];
            }
            if (i == j) {
                m -= QMPC_P_LIT(1.0);
            }
            if (!(QMPC_P_FABS(m) <= tol)) {
                return 0;
            }
        }
    }
    /* orthonormal within tol: |det| is 1 within 2 tol, so its sign tells a rotation from a
     * reflection */
    det = R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1])
        - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0])
        + R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]);
    return det > QMPC_P_LIT(0.0);
}

int qmpc_p_flight_memory_valid(const qmpc_p_flight_memory_t *m)
{
    if (m->initialized == 0) {
        return 1;                  /* the step ignores the other fields */
    }
    return m->initialized == 1 && qmpc_p_flight_all_finite(m->p_pred, 3)
        && qmpc_p_flight_all_finite(m->v_pred, 3) && qmpc_p_flight_all_finite(m->a_ref, 3)
        && qmpc_p_flight_all_finite(m->a_cmd, 3) && qmpc_p_flight_all_finite(m->d_hat, 3)
        && QMPC_P_ISFINITE(m->thrust) && qmpc_p_flight_yaw_valid(m->yaw_ref)
        && QMPC_P_ISFINITE(m->yaw_rate_ref) && qmpc_p_flight_yaw_valid(m->yaw_goal)
        && QMPC_P_ISFINITE(m->yaw_rate_cmd)
        && qmpc_p_flight_all_finite(m->z_pred, 3)
        && m->backoff >= QMPC_P_LIT(0.0) && m->backoff <= QMPC_P_LIT(1.0);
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

int qmpc_p_flight_yaw_valid(qmpc_p_real yaw)
{
    return QMPC_P_FABS(yaw) <= QMPC_P_LIT(4.0) * QMPC_P_PI;   /* false for NaN */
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
        cmd->disturbance[k] = QMPC_P_LIT(0.0);
    }
    cmd->yaw_ref = QMPC_P_LIT(0.0);
    cmd->health = 0u;
    cmd->status = QMPC_INVALID_INPUT;
    cmd->error = error;
}
