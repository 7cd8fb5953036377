/* quadmpc: the state a flight step carries to the next (docs/flight.md, "Carried state"):
 * the disturbance estimate, the plan's initial state, and the memory a step leaves behind. */
#include "qmpc_p_flight_internal.h"

#define QMPC_P_STEP QMPC_P_LIT(QMPC_P_DT)

static qmpc_p_real clampr(qmpc_p_real x, qmpc_p_real lo, qmpc_p_real hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* Stage 1, the disturbance estimate. The last command held thrust f_prev along the measured
 * thrust axis R e3, so the accelerometer should read f_prev R e3 + g_vec; what it reads
 * beyond that is the disturbance (thrust scale, drag, wind, payload):
 *     d <- clamp(d + k dt (a_meas - f_prev R e3 - g_vec - d)),
 * a first-order estimate of bandwidth k. It uses the thrust really commanded (after the
 * clamp), so it estimates the true d while the thrust is saturated; the bounds are the
 * vehicle's (|d_x|, |d_y| within the x/y acceleration box, hover thrust g - d_z within
 * [f_min, f_max]), so it cannot wind up. */
static void estimate_disturbance(const qmpc_p_flight_config_t *cfg,
                                 const qmpc_p_flight_memory_t *mem,
                                 const qmpc_p_flight_state_t *st, qmpc_p_flight_plan_t *plan)
{
    const qmpc_p_real gain = cfg->disturbance_gain * QMPC_P_STEP;
    qmpc_p_real lo[3], hi[3];
    int k;
    plan->d_at_bound = 0;
    if (!(gain > QMPC_P_LIT(0.0))) {
        for (k = 0; k < 3; ++k) {
            plan->d[k] = QMPC_P_LIT(0.0);
        }
        return;
    }
    for (k = 0; k < 2; ++k) {
        const qmpc_p_real box = -cfg->axis[k].a_min < cfg->axis[k].a_max
                                ? -cfg->axis[k].a_min : cfg->axis[k].a_max;
        lo[k] = -box;
        hi[k] = box;
    }
    lo[2] = cfg->g - cfg->f_max;
    hi[2] = cfg->g - cfg->f_min;
    for (k = 0; k < 3; ++k) {
        qmpc_p_real d = QMPC_P_LIT(0.0);
        if (mem->initialized && plan->tracking_lost) {
            d = mem->d_hat[k];      /* the rotors did not deliver the model's thrust: hold */
        } else if (mem->initialized) {
            const qmpc_p_real model = mem->thrust * st->R[k][2] - (k == 2 ? cfg->g : QMPC_P_LIT(0.0));
            d = mem->d_hat[k] + gain * (st->a[k] - model - mem->d_hat[k]);
        }
        if (d <= lo[k] || d >= hi[k]) {
            plan->d_at_bound = 1;
            d = clampr(d, lo[k], hi[k]);
        }
        plan->d[k] = d;
    }
}

/* Stage 2, the plan's initial state: x0 = x_pred + blend (x_meas - x_pred) per component.
 * For the acceleration: the MPC's model ramps it over a step (a + j t) while the vehicle holds
 * the thrust magnitude and turns the thrust axis; at a step boundary the accelerometer reads
 * the ramp's value across the axis but the held mid-step value along it. a' = a_meas +
 * z z^T (a_ref - a_cmd) (z = measured thrust axis) puts the held part back on the ramp before
 * blending. The first step after a reset uses the measurement as it is. */
static void initial_state(const qmpc_p_flight_config_t *cfg, const qmpc_p_flight_memory_t *mem,
                          const qmpc_p_flight_state_t *st, qmpc_p_flight_plan_t *plan)
{
    qmpc_p_real along = QMPC_P_LIT(0.0);
    int k;
    if (!mem->initialized) {
        for (k = 0; k < 3; ++k) {
            plan->p0[k] = st->p[k];
            plan->v0[k] = st->v[k];
            plan->a0[k] = st->a[k];
        }
        return;
    }
    for (k = 0; k < 3; ++k) {
        along += st->R[k][2] * (mem->a_ref[k] - mem->a_cmd[k]);
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real a_meas = st->a[k] + along * st->R[k][2];
        plan->p0[k] = mem->p_pred[k] + cfg->pos_blend * (st->p[k] - mem->p_pred[k]);
        plan->v0[k] = mem->v_pred[k] + cfg->vel_blend * (st->v[k] - mem->v_pred[k]);
        plan->a0[k] = mem->a_ref[k] + cfg->acc_blend * (a_meas - mem->a_ref[k]);
    }
}

#define QMPC_P_TRACK_COS QMPC_P_LIT(0.99144486137381)   /* cos(7.5 deg) */
#define QMPC_P_BACKOFF_MIN QMPC_P_LIT(0.25)
#define QMPC_P_BACKOFF_RECOVER QMPC_P_LIT(1.0)          /* s from the floor to 1 */
static void tracking(const qmpc_p_flight_memory_t *mem, const qmpc_p_flight_state_t *st,
                     qmpc_p_flight_plan_t *plan)
{
    qmpc_p_real c = QMPC_P_LIT(0.0), n2 = QMPC_P_LIT(0.0);
    int k;
    plan->tracking_lost = 0;
    plan->backoff = QMPC_P_LIT(1.0);
    if (!mem->initialized) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        c += mem->z_pred[k] * st->R[k][2];
        n2 += mem->z_pred[k] * mem->z_pred[k];
    }
    /* z_pred = 0: no prediction (a loaded memory without one); a step writes a unit vector.
     * c is compared against |z_pred| cos(bound), so a loaded z_pred need not be unit. */
    if (n2 > QMPC_P_LIT(0.0) && c < QMPC_P_TRACK_COS * QMPC_P_SQRT(n2)) {
        plan->tracking_lost = 1;
        plan->backoff = QMPC_P_LIT(0.5) * mem->backoff;
        plan->backoff = plan->backoff < QMPC_P_BACKOFF_MIN ? QMPC_P_BACKOFF_MIN : plan->backoff;
    } else {
        plan->backoff = mem->backoff + (QMPC_P_LIT(1.0) - QMPC_P_BACKOFF_MIN) * QMPC_P_STEP
                                       / QMPC_P_BACKOFF_RECOVER;
        plan->backoff = plan->backoff > QMPC_P_LIT(1.0) ? QMPC_P_LIT(1.0) : plan->backoff;
    }
}

void qmpc_p_flight_begin(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_memory_t *memory,
                         const qmpc_p_flight_state_t *state, qmpc_p_flight_plan_t *plan)
{
    tracking(memory, state, plan);
    estimate_disturbance(config, memory, state, plan);
    initial_state(config, memory, state, plan);
}

/* Where the command really takes the vehicle in one step, from the plan's (p0, v0), the
 * measured attitude R, the held thrust f and the held body rates w (after every clamp), with
 * the disturbance estimate d. The thrust axis z(t) = R exp([w] t) e3 to second order in the
 * rotation:
 *     z(t) = z_b + z1 t + z2 t^2/2,  z1 = R (w x e3) = R (w2, -w1, 0),
 *                                    z2 = R (w x (w x e3)) = R (w1 w3, w2 w3, -(w1^2 + w2^2)),
 *     v_pred = v0 + (f z_b + g_vec + d) dt + f z1 dt^2/2 + f z2 dt^3/6,
 *     p_pred = p0 + v0 dt + (f z_b + g_vec + d) dt^2/2 + f z1 dt^3/6 + f z2 dt^4/24.
 * (First order only dips z by 13 cm on an aggressive 6 rad/s turn; second order by 2.4 cm.)
 * The blends correct what it still misses (rate-loop lag, unestimated disturbance). */
static void predict_state(const qmpc_p_flight_state_t *st, const qmpc_p_flight_command_t *cmd,
                          const qmpc_p_flight_plan_t *plan, qmpc_p_real g,
                          qmpc_p_flight_memory_t *mem)
{
    const qmpc_p_real dt = QMPC_P_STEP;
    const qmpc_p_real dt2 = QMPC_P_LIT(0.5 * QMPC_P_DT * QMPC_P_DT);
    const qmpc_p_real dt3 = QMPC_P_LIT(QMPC_P_DT * QMPC_P_DT * QMPC_P_DT / 6.0);
    const qmpc_p_real dt4 = QMPC_P_LIT(QMPC_P_DT * QMPC_P_DT * QMPC_P_DT * QMPC_P_DT / 24.0);
    const qmpc_p_real f = cmd->thrust;
    const qmpc_p_real w1 = cmd->body_rates[0], w2 = cmd->body_rates[1], w3 = cmd->body_rates[2];
    const qmpc_p_real b2[3] = {w1 * w3, w2 * w3, -(w1 * w1 + w2 * w2)};
    qmpc_p_real zn = QMPC_P_LIT(0.0);
    int k;
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real z1 = st->R[k][0] * w2 - st->R[k][1] * w1;
        const qmpc_p_real z2 = st->R[k][0] * b2[0] + st->R[k][1] * b2[1] + st->R[k][2] * b2[2];
        const qmpc_p_real a_start = f * st->R[k][2] + plan->d[k] - (k == 2 ? g : QMPC_P_LIT(0.0));
        mem->z_pred[k] = st->R[k][2] + z1 * dt + z2 * dt2;   /* the thrust axis it predicts */
        zn += mem->z_pred[k] * mem->z_pred[k];
        mem->v_pred[k] = plan->v0[k] + a_start * dt + f * z1 * dt2 + f * z2 * dt3;
        mem->p_pred[k] = plan->p0[k] + plan->v0[k] * dt + a_start * dt2 + f * z1 * dt3
                         + f * z2 * dt4;
    }
    zn = QMPC_P_SQRT(zn);
    for (k = 0; k < 3; ++k) {   /* 0 when the measured axis and the rates give none (a
                                   vanishing R): no prediction, the next step skips the check */
        mem->z_pred[k] = zn > QMPC_P_LIT(0.0) ? mem->z_pred[k] / zn : QMPC_P_LIT(0.0);
    }
}

/* The plan's own state for the next step (the MPC model ramps the acceleration, so this is a
 * model state, not the accelerometer's value): a_ref = the plan's a_1 (= a0 + j dt), a_cmd =
 * the value the command holds, both moved by what the clamps took away (back-calculation:
 * the plan never assumes acceleration the vehicle was not given). The thrust clamp removes
 * c = acc_cmd - (a0 + j dt/2) (the map already applied it to acc_cmd), the rate clamp
 * (scale - 1) f dz/dt dt of the ramp. */
int qmpc_p_flight_commit(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_state_t *state, const qmpc_p_flight_plan_t *plan,
                         const qmpc_p_flight_command_t *cmd, qmpc_p_flight_memory_t *next)
{
    int k;
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real c = cmd->acc_cmd[k]
                              - (plan->a0[k] + cmd->jerk[k] * QMPC_P_LIT(0.5 * QMPC_P_DT));
        const qmpc_p_real r = (plan->rate_scale - QMPC_P_LIT(1.0)) * plan->f_planned
                              * plan->zdot[k];
        next->a_ref[k] = cmd->axis[k].acceleration[0] + c + r * QMPC_P_STEP;
        next->a_cmd[k] = cmd->acc_cmd[k];
        next->d_hat[k] = plan->d[k];
    }
    next->thrust = cmd->thrust;
    next->yaw_ref = plan->yaw_next;
    next->yaw_rate_ref = plan->yaw_rate_ref;
    next->yaw_goal = plan->yaw_goal;
    next->yaw_rate_cmd = cmd->body_rates[2];
    next->backoff = plan->backoff;
    next->initialized = 1;
    predict_state(state, cmd, plan, config->g, next);
    return qmpc_p_flight_all_finite(next->a_ref, 3) && qmpc_p_flight_all_finite(next->p_pred, 3)
        && qmpc_p_flight_all_finite(next->v_pred, 3) && qmpc_p_flight_all_finite(next->z_pred, 3);
}
