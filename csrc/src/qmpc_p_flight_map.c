/* quadmpc: from the three axis plans to the actuator command: thrust, body rates, clamps, the
 * yaw rate within its own limits and health flags (docs/flight.md, "Thrust and rates"). */
#include "qmpc_p_flight_internal.h"

#define QMPC_P_HALF_DT QMPC_P_LIT(0.5 * QMPC_P_DT)
/* Floor on R22 (cos roll * cos pitch) in the yaw-rate map: beyond ~84 degrees of tilt the
 * yaw rate is not worth the roll/pitch it costs. */
#define QMPC_P_YAW_MIN_R22 QMPC_P_LIT(0.1)

/* Angle into (-pi, pi]. Inputs are finite and bounded (|x| < 8 pi here). */
static qmpc_p_real wrap_angle(qmpc_p_real x)
{
    const qmpc_p_real two_pi = QMPC_P_LIT(2.0) * QMPC_P_PI;
    x = QMPC_P_FMOD(x, two_pi);
    if (x > QMPC_P_PI) {
        x -= two_pi;
    } else if (x <= -QMPC_P_PI) {
        x += two_pi;
    }
    return x;
}

/* Over the step the vehicle holds the thrust magnitude and turns the thrust axis at the held
 * rates. With T0 = a0 - d - g_vec (the thrust vector the plan needs now) and j the first jerk:
 *   f     = |T0 + j dt/2|        the mid-step magnitude: the exact velocity change along the
 *                                axis (the along-axis part of the ramp is held);
 *   z_d   = T0 / |T0|            where the thrust axis must START the step (the mid-step
 *                                direction would ramp 1 + k_att dt/2 too fast);
 *   dz/dt = (j - (j.z_d) z_d) / f               the across-axis ramp (differential flatness)
 *         + attitude_gain (z_d - (z_d.z_b) z_b)  turns the measured axis z_b toward z_d.
 * Body rates from d(R e3)/dt = R (w x e3) = R (w2, -w1, 0), with the full R: correct at any
 * yaw (w3 does not move z_b). zdot gets dz/dt (world); tm the mid-step thrust vector. */
static qmpc_p_real thrust_and_rates(const qmpc_p_flight_state_t *st, qmpc_p_real g,
                                    qmpc_p_real attitude_gain, const qmpc_p_real a0[3],
                                    const qmpc_p_real j[3], const qmpc_p_real d[3],
                                    qmpc_p_real rates[2], qmpc_p_real zdot[3],
                                    qmpc_p_real tm[3])
{
    qmpc_p_real t0[3], zd[3], b[3];
    qmpc_p_real f, n0, jz = QMPC_P_LIT(0.0), dz = QMPC_P_LIT(0.0);
    int k, i;
    for (k = 0; k < 3; ++k) {
        t0[k] = a0[k] - d[k] + (k == 2 ? g : QMPC_P_LIT(0.0));
        tm[k] = t0[k] + j[k] * QMPC_P_HALF_DT;
    }
    f = QMPC_P_SQRT(tm[0] * tm[0] + tm[1] * tm[1] + tm[2] * tm[2]);
    n0 = QMPC_P_SQRT(t0[0] * t0[0] + t0[1] * t0[1] + t0[2] * t0[2]);
    if (f < QMPC_P_LIT(1e-3)) {                /* free fall requested: no thrust axis */
        f = QMPC_P_LIT(1e-3);
        tm[0] = QMPC_P_LIT(0.0);
        tm[1] = QMPC_P_LIT(0.0);
        tm[2] = f;
    }
    if (n0 < QMPC_P_LIT(1e-3)) {
        t0[0] = QMPC_P_LIT(0.0);
        t0[1] = QMPC_P_LIT(0.0);
        t0[2] = n0 = QMPC_P_LIT(1e-3);
    }
    for (k = 0; k < 3; ++k) {
        zd[k] = t0[k] / n0;
        jz += j[k] * zd[k];
        dz += zd[k] * st->R[k][2];
    }
    for (k = 0; k < 3; ++k) {
        zdot[k] = (j[k] - jz * zd[k]) / f + attitude_gain * (zd[k] - dz * st->R[k][2]);
    }
    for (i = 0; i < 2; ++i) {                  /* b = R^T zdot, body frame */
        b[i] = st->R[0][i] * zdot[0] + st->R[1][i] * zdot[1] + st->R[2][i] * zdot[2];
    }
    rates[0] = -b[1];
    rates[1] = b[0];
    return f;
}

/* Yaw-error feedback, rad/s: yaw_gain e while that can be braked within the acceleration
 * limit A (|e| <= A / k^2), beyond it sqrt(2 A |e| - A^2 / k^2), the rate from which braking at
 * A stops at the reference (continuous with its slope at the joint). A large error (w3 cut
 * during an aggressive roll/pitch manoeuvre, a disturbance) is then closed without overshoot
 * under the slew limit; near the reference the law is linear, the pole 1 - yaw_gain dt. */
static qmpc_p_real yaw_feedback(qmpc_p_real k, qmpc_p_real accel, qmpc_p_real e)
{
    const qmpc_p_real k2 = k * k;
    const qmpc_p_real mag = QMPC_P_FABS(e);
    qmpc_p_real knee, s;
    if (!(k2 > QMPC_P_LIT(0.0))) {
        return k * e;                          /* k = 0, or k^2 underflows: linear */
    }
    knee = accel / k2;                         /* may be +inf: linear */
    if (mag <= knee) {
        return k * e;
    }
    s = QMPC_P_SQRT(QMPC_P_LIT(2.0) * accel * mag - accel * knee);
    return e < QMPC_P_LIT(0.0) ? -s : s;
}

/* Yaw-rate command. psi_dot = w_ref + feedback(wrap(yaw_ref - psi)) (w_ref: the rate the
 * shaped reference moves at over this step, as feed-forward). ZYX kinematics, psi_dot =
 * (sin(phi) w2 + cos(phi) w3) / cos(theta), solved for w3 with the roll/pitch rates fixed:
 *     w3 = (cos^2(theta) psi_dot - R21 w2) / R22,  cos^2(theta) = R00^2 + R10^2,
 * evaluated at the mid-step attitude R (I + [w]x dt/2) (w = (w1, w2, 0)): roll and pitch
 * change during the step, and the start-of-step attitude let the heading drift by ~4 degrees
 * during an aggressive capture at a non-zero yaw. The error itself is the measured one. */
static qmpc_p_real yaw_rate(const qmpc_p_flight_config_t *cfg, const qmpc_p_flight_state_t *st,
                            const qmpc_p_flight_plan_t *plan, qmpc_p_real w1, qmpc_p_real w2)
{
    const qmpc_p_real h = QMPC_P_HALF_DT;
    const qmpc_p_real yaw_ref = plan->yaw_ref;
    const qmpc_p_real c2 = st->R[0][0] * st->R[0][0] + st->R[1][0] * st->R[1][0];
    const qmpc_p_real psi = c2 > QMPC_P_LIT(0.0) ? QMPC_P_ATAN2(st->R[1][0], st->R[0][0])
                                                 : yaw_ref;   /* body x vertical */
    const qmpc_p_real accel = plan->yaw_step_lim / QMPC_P_LIT(QMPC_P_DT);
    const qmpc_p_real psi_dot = plan->yaw_rate_ref
                                + yaw_feedback(cfg->yaw_gain, accel, wrap_angle(yaw_ref - psi));
    const qmpc_p_real m00 = st->R[0][0] - h * w2 * st->R[0][2];
    const qmpc_p_real m10 = st->R[1][0] - h * w2 * st->R[1][2];
    const qmpc_p_real m21 = st->R[2][1] + h * w1 * st->R[2][2];
    const qmpc_p_real m22 = st->R[2][2] + h * (w2 * st->R[2][0] - w1 * st->R[2][1]);
    const qmpc_p_real r22 = m22 < QMPC_P_YAW_MIN_R22 ? QMPC_P_YAW_MIN_R22 : m22;
    return ((m00 * m00 + m10 * m10) * psi_dot - m21 * w2) / r22;
}

/* Keep the command inside the actuator limits, reporting each clamp; returns the factor
 * (w1, w2) was scaled by (1 if not). */
static qmpc_p_real clamp_command(const qmpc_p_flight_config_t *cfg, qmpc_p_flight_command_t *cmd)
{
    const qmpc_p_real f = cmd->thrust;
    const qmpc_p_real w0 = QMPC_P_FABS(cmd->body_rates[0]);
    const qmpc_p_real w1 = QMPC_P_FABS(cmd->body_rates[1]);
    const qmpc_p_real big = w0 > w1 ? w0 : w1;    /* scaled norm: no under/overflow */
    const qmpc_p_real w = big > QMPC_P_LIT(0.0)
        ? big * QMPC_P_SQRT((w0 / big) * (w0 / big) + (w1 / big) * (w1 / big))
        : QMPC_P_LIT(0.0);
    qmpc_p_real scale = QMPC_P_LIT(1.0);
    if (f < cfg->f_min || f > cfg->f_max) {
        cmd->health |= QMPC_HEALTH_THRUST_SATURATED;
    }
    cmd->thrust = f < cfg->f_min ? cfg->f_min : (f > cfg->f_max ? cfg->f_max : f);
    if (w > cfg->omega_max) {                  /* keep the direction, cut the magnitude; */
        cmd->health |= QMPC_HEALTH_RATES_SATURATED;
        /* divide first: omega_max / w can be subnormal (huge w) and lose precision */
        cmd->body_rates[0] = (cmd->body_rates[0] / w) * cfg->omega_max;
        cmd->body_rates[1] = (cmd->body_rates[1] / w) * cfg->omega_max;
        scale = cfg->omega_max / w;
    }
    return scale;
}

/* Yaw within its own limits, last, once (w1, w2) are final (roll and pitch keep priority and
 * are never scaled for yaw): w3 moves from the last command by at most yaw_accel_max dt (the
 * weak yaw authority is asked for no torque step it cannot give, which on a mixer without
 * priorities would clip the rotors roll and pitch need) and stays within +-yaw_rate_max. The
 * cut costs heading during an aggressive manoeuvre, never the path; the feedback closes it. */
static void clamp_yaw_rate(const qmpc_p_flight_config_t *cfg, const qmpc_p_flight_plan_t *plan,
                           qmpc_p_flight_command_t *cmd)
{
    const qmpc_p_real want = cmd->body_rates[2];
    const qmpc_p_real lo = plan->yaw_rate_prev - plan->yaw_step_lim;
    const qmpc_p_real hi = plan->yaw_rate_prev + plan->yaw_step_lim;
    qmpc_p_real w = want < lo ? lo : (want > hi ? hi : want);
    w = w < -cfg->yaw_rate_max ? -cfg->yaw_rate_max : (w > cfg->yaw_rate_max ? cfg->yaw_rate_max
                                                                               : w);
    if (w != want || plan->yaw_shaped) {
        cmd->health |= QMPC_HEALTH_YAW_LIMITED;
    }
    cmd->body_rates[2] = w;                    /* NaN stays NaN: refused as an overflow */
}

qmpc_status_t qmpc_p_flight_map(const qmpc_p_flight_config_t *config,
                                const qmpc_p_flight_state_t *state, qmpc_status_t worst,
                                qmpc_p_flight_plan_t *plan, qmpc_p_flight_command_t *command)
{
    qmpc_p_real tm[3];
    int k;
    for (k = 0; k < 3; ++k) {
        command->jerk[k] = command->axis[k].jerk[0];
        command->disturbance[k] = plan->d[k];
        if (command->axis[k].status == QMPC_INFEASIBLE) {
            command->health |= QMPC_HEALTH_AXIS_INFEASIBLE;
        } else if (command->axis[k].status == QMPC_MAX_ITER) {
            command->health |= QMPC_HEALTH_AXIS_MAX_ITER;
        }
    }
    if (plan->d_at_bound) {
        command->health |= QMPC_HEALTH_DISTURBANCE_SATURATED;
    }
    if (plan->tracking_lost) {
        command->health |= QMPC_HEALTH_TRACKING_LOST;
    }
    plan->f_planned = thrust_and_rates(state, config->g, config->attitude_gain, plan->a0,
                                       command->jerk, plan->d, command->body_rates, plan->zdot,
                                       tm);
    command->thrust = plan->f_planned;
#if QMPC_P_N > 1
    if (config->rate_lead > QMPC_P_LIT(0.0)) {    /* rates the next planned step needs */
        qmpc_p_real a1[3], j1[3], next_rates[2], unused[3], unused_tm[3];
        for (k = 0; k < 3; ++k) {
            j1[k] = command->axis[k].jerk[1];
            a1[k] = command->axis[k].acceleration[0];
        }
        (void)thrust_and_rates(state, config->g, QMPC_P_LIT(0.0), a1, j1, plan->d, next_rates,
                               unused, unused_tm);
        for (k = 0; k < 2; ++k) {
            command->body_rates[k] += config->rate_lead / QMPC_P_LIT(QMPC_P_DT)
                                      * (next_rates[k] - command->body_rates[k]);
        }
    }
#endif
    plan->rate_scale = clamp_command(config, command);
    command->body_rates[2] = yaw_rate(config, state, plan, command->body_rates[0],
                                      command->body_rates[1]);
    clamp_yaw_rate(config, plan, command);
    command->yaw_ref = plan->yaw_ref;
    for (k = 0; k < 3; ++k) {                  /* what the (clamped) thrust holds */
        command->acc_cmd[k] = plan->a0[k] + command->jerk[k] * QMPC_P_HALF_DT
                              + (command->thrust - plan->f_planned) * tm[k] / plan->f_planned;
    }
    if (!QMPC_P_ISFINITE(command->thrust) || !QMPC_P_ISFINITE(plan->f_planned)
        || !qmpc_p_flight_all_finite(command->body_rates, 3)
        || !qmpc_p_flight_all_finite(command->acc_cmd, 3)) {
        qmpc_p_flight_refuse(config, QMPC_ERR_OVERFLOW, command);   /* e.g. huge |a| or g */
        return QMPC_INVALID_INPUT;
    }
    command->status = worst;
    command->error = QMPC_OK;
    return worst;
}
