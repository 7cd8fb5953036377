/* quadmpc: what a flight step aims at: the yaw reference, the shaped MPC target and the
 * per-axis boxes of this step (docs/flight.md, "Target shaping"). */
#include "qmpc_p_flight_internal.h"

/* YAW_PATH needs a horizontal direction at least this long (m) even if yaw_min_distance = 0. */
#define QMPC_P_YAW_MIN_DIR QMPC_P_LIT(1e-3)

static qmpc_p_real clampr(qmpc_p_real x, qmpc_p_real lo, qmpc_p_real hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static qmpc_p_real wrap_pi(qmpc_p_real x)      /* |x| <= 5 pi (checked inputs, steps) */
{
    const qmpc_p_real two_pi = QMPC_P_LIT(2.0) * QMPC_P_PI;
    x = QMPC_P_FMOD(x, two_pi);
    return x > QMPC_P_PI ? x - two_pi : (x <= -QMPC_P_PI ? x + two_pi : x);
}

/* The measured yaw; 0 with the body x axis vertical (no heading). */
static qmpc_p_real measured_yaw(const qmpc_p_flight_state_t *st)
{
    const int level = st->R[0][0] == QMPC_P_LIT(0.0) && st->R[1][0] == QMPC_P_LIT(0.0);
    return level ? QMPC_P_LIT(0.0) : QMPC_P_ATAN2(st->R[1][0], st->R[0][0]);
}

/* The requested yaw. Override > mode. HOLD: the stored request (the measured yaw on the
 * first step after a reset). PATH: the horizontal direction from p0 to the VTP or target, the
 * last request while that is shorter than yaw_min_distance. */
static qmpc_p_real yaw_request(const qmpc_p_flight_config_t *cfg,
                               const qmpc_p_flight_memory_t *mem,
                               const qmpc_p_flight_state_t *st, const qmpc_p_real p0[3],
                               const qmpc_p_real toward[3], const qmpc_p_real *yaw)
{
    qmpc_p_real held = wrap_pi(mem->yaw_goal);  /* a loaded memory may hold up to 4 pi */
    if (yaw != 0) {
        return wrap_pi(*yaw);
    }
    if (!mem->initialized) {
        held = measured_yaw(st);
    }
    if (cfg->yaw_mode == QMPC_P_YAW_PATH) {
        const qmpc_p_real dx = toward[0] - p0[0], dy = toward[1] - p0[1];
        const qmpc_p_real dist = QMPC_P_SQRT(dx * dx + dy * dy);
        if (dist >= cfg->yaw_min_distance && dist > QMPC_P_YAW_MIN_DIR) {
            return QMPC_P_ATAN2(dy, dx);
        }
    }
    return held;
}

/* The yaw reference this step tracks and the one of the next step. Its rate w, |w| <=
 * yaw_rate_max, changes by at most a = yaw_accel_max dt per step. A request that moves by at
 * most yaw_rate_max dt per step (path yaw, a swept override) is followed with its rate r as
 * feed-forward; a larger move is a jump, r = 0, turned to. Relative to the request the
 * reference closes e = wrap(goal - ref) (the short way round): in this step when |e| / dt <= a,
 * farther away at the fastest rate from which braking by a per step still stops in time,
 *     n a with n (n + 1) / 2 a dt = |e|:  w_brake = sqrt(a^2 / 4 + 2 a |e| / dt) - a / 2
 * (written without the cancellation), below |e| / dt exactly when |e| / dt > a: no overshoot.
 * After a reset the reference starts at the measured yaw, at rest, so a request far from the
 * attitude is turned to, never stepped to. The rate limit is capped at 4 pi / dt (more is no
 * limit: |e| <= pi), so every product here stays finite. */
static void shape_yaw(const qmpc_p_flight_config_t *cfg, const qmpc_p_flight_memory_t *mem,
                      const qmpc_p_flight_state_t *st, qmpc_p_flight_plan_t *plan)
{
    const qmpc_p_real dt = QMPC_P_LIT(QMPC_P_DT);
    const qmpc_p_real cap = QMPC_P_LIT(4.0) * QMPC_P_PI / dt;
    const qmpc_p_real w_max = cfg->yaw_rate_max < cap ? cfg->yaw_rate_max : cap;
    const qmpc_p_real a_dt = cfg->yaw_accel_max * dt;
    const qmpc_p_real a = a_dt < w_max ? a_dt : w_max;
    const qmpc_p_real ref = mem->initialized ? wrap_pi(mem->yaw_ref) : measured_yaw(st);
    const qmpc_p_real w_in = mem->initialized ? mem->yaw_rate_ref : QMPC_P_LIT(0.0);
    const qmpc_p_real moved = mem->initialized ? wrap_pi(plan->yaw_goal - wrap_pi(mem->yaw_goal))
                                               : QMPC_P_LIT(0.0);
    const qmpc_p_real r = QMPC_P_FABS(moved) <= w_max * dt ? moved / dt : QMPC_P_LIT(0.0);
    const qmpc_p_real e = wrap_pi(plan->yaw_goal - ref);
    const qmpc_p_real land = QMPC_P_FABS(e) / dt;
    qmpc_p_real rel = land, want, w;
    int shaped = 0;
    if (!(land <= a)) {
        const qmpc_p_real y = QMPC_P_LIT(2.0) * a * land;
        const qmpc_p_real den = QMPC_P_SQRT(QMPC_P_LIT(0.25) * a * a + y) + QMPC_P_LIT(0.5) * a;
        rel = den > QMPC_P_LIT(0.0) ? y / den : QMPC_P_LIT(0.0);   /* 0: a underflows */
        shaped = 1;
    }
    want = r + (e < QMPC_P_LIT(0.0) ? -rel : rel);
    w = clampr(want, w_in - a, w_in + a);
    w = clampr(w, -w_max, w_max);              /* also cuts a loaded rate beyond the limit */
    plan->yaw_ref = ref;
    plan->yaw_rate_ref = w;
    plan->yaw_next = wrap_pi(ref + w * dt);
    plan->yaw_rate_prev = mem->initialized ? mem->yaw_rate_cmd : QMPC_P_LIT(0.0);
    plan->yaw_step_lim = a;
    plan->yaw_shaped = shaped || w != want;
}

/* The point at most D = s (ff_lead_v + damping_lead_v) from p0 toward the VTP (path mode) or
 * the target (target mode). A target that far ahead, moving with the vehicle, is an
 * equilibrium of the shaped law at speed s: j = k_p (-D + (ff_lead_v + damping_lead_v) v) = 0
 * at v = s. s is `speed` (path mode: the guidance's speed plan, at most cruise_speed; target
 * mode: cruise_speed), lowered so that no axis' share s |d_k| / |d| exceeds
 * QMPC_P_CARROT_AXIS_SHARE of its v_max: the speed boxes stay slack (an active one makes the
 * plan alternate its acceleration every step, which a rate loop short of moment authority
 * cannot follow). command.speed_limit stays the speed plan's (before this cap). */
#define QMPC_P_CARROT_AXIS_SHARE QMPC_P_LIT(0.9)   /* the default cruise share of v_max_xy */
static void carrot(const qmpc_p_flight_config_t *cfg, qmpc_p_real speed,
                   const qmpc_p_real p0[3], const qmpc_p_real vtp[3], qmpc_p_real out[3])
{
    qmpc_p_real d[3], n2 = QMPC_P_LIT(0.0), n, s = speed, reach;
    int k;
    for (k = 0; k < 3; ++k) {
        d[k] = vtp[k] - p0[k];
        n2 += d[k] * d[k];
        out[k] = vtp[k];
    }
    n = QMPC_P_SQRT(n2);
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real cap = QMPC_P_CARROT_AXIS_SHARE * cfg->axis[k].v_max;
        if (s * QMPC_P_FABS(d[k]) > cap * n) {
            s = cap * n / QMPC_P_FABS(d[k]);
        }
    }
    reach = s * (cfg->ff_lead_v + cfg->damping_lead_v);
    if (!(reach > QMPC_P_LIT(0.0)) || n <= reach) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        out[k] = p0[k] + d[k] * (reach / n);
    }
}

/* The configured boxes with direction-aware |v| bounds toward `toward` (d = unit vector):
 * (1 + speed_margin) speed |d_k|, at least speed_floor v_max, at most v_max. */
static void speed_bounds(const qmpc_p_flight_config_t *cfg, qmpc_p_real speed,
                         const qmpc_p_real p0[3], const qmpc_p_real v0[3],
                         const qmpc_p_real toward[3], qmpc_p_axis_limits_t lim[3])
{
    qmpc_p_real d[3], n2 = QMPC_P_LIT(0.0), n;
    int k;
    for (k = 0; k < 3; ++k) {
        lim[k] = cfg->axis[k];
        d[k] = toward[k] - p0[k];
        n2 += d[k] * d[k];
    }
    n = QMPC_P_SQRT(n2);
    if (!(speed > QMPC_P_LIT(0.0)) || n < QMPC_P_LIT(1e-6)) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        const qmpc_p_real vmax = cfg->axis[k].v_max;
        const qmpc_p_real floor_v = cfg->speed_floor * vmax;
        qmpc_p_real v = (QMPC_P_LIT(1.0) + cfg->speed_margin) * speed
                        * (QMPC_P_FABS(d[k]) / n);
        v = v < floor_v ? floor_v : v;
        /* never below the speed the plan starts at: a bound the vehicle is already beyond
         * makes every plan relaxed; the carrot (reach speed * lead) does the slowing */
        v = v < QMPC_P_FABS(v0[k]) ? QMPC_P_FABS(v0[k]) : v;
        lim[k].v_max = v > vmax ? vmax : v;
    }
}

/* Target mode: each axis' speed bound admits (1 + speed_margin) |v_t| (at most v_max), so a
 * feed-forward velocity is never cut by the direction-aware bound. */
static void feedforward_speed(const qmpc_p_flight_config_t *cfg, const qmpc_p_real v_t[3],
                              qmpc_p_axis_limits_t lim[3])
{
    int k;
    for (k = 0; k < 3; ++k) {
        qmpc_p_real v = (QMPC_P_LIT(1.0) + cfg->speed_margin) * QMPC_P_FABS(v_t[k]);
        v = v > cfg->axis[k].v_max ? cfg->axis[k].v_max : v;
        lim[k].v_max = v > lim[k].v_max ? v : lim[k].v_max;
    }
}

/* The plan is in net acceleration (what the vehicle does); the thrust realises a - d. So the
 * thrust boxes become net boxes shifted by d. Under a thrust deficit (d_z < 0) the hover
 * thrust T_h = g - d_z exceeds g: the budget left above hover, f_max^2 - T_h^2, is re-split
 * with the configured boxes' horizontal share s = 2 a_h^2 / (f_max^2 - g^2):
 *     2 a_h'^2 = s (f_max^2 - T_h^2),  T_top^2 = T_h^2 + (1 - s)(f_max^2 - T_h^2),
 * a_h' capped at the configured a_h. With d = 0 the boxes are the configured ones. */
static void disturbance_boxes(const qmpc_p_flight_config_t *cfg, const qmpc_p_real d[3],
                              qmpc_p_axis_limits_t lim[3])
{
    const qmpc_p_real g = cfg->g, fmax2 = cfg->f_max * cfg->f_max;
    const qmpc_p_real t_hover = g - d[2];
    int k;
    if (d[2] < QMPC_P_LIT(0.0) && fmax2 > g * g) {
        const qmpc_p_real top0 = cfg->axis[2].a_max + g;      /* configured thrust top */
        const qmpc_p_real spare = t_hover < cfg->f_max ? fmax2 - t_hover * t_hover
                                                       : QMPC_P_LIT(0.0);
        const qmpc_p_real a_h = cfg->axis[0].a_max < -cfg->axis[0].a_min
                                ? cfg->axis[0].a_max : -cfg->axis[0].a_min;
        const qmpc_p_real share = clampr(QMPC_P_LIT(2.0) * a_h * a_h / (fmax2 - g * g),
                                         QMPC_P_LIT(0.0), QMPC_P_LIT(1.0));
        const qmpc_p_real top = QMPC_P_SQRT(t_hover * t_hover
                                            + (QMPC_P_LIT(1.0) - share) * spare);
        const qmpc_p_real a_h_new = QMPC_P_SQRT(QMPC_P_LIT(0.5) * share * spare);
        for (k = 0; k < 2; ++k) {
            const qmpc_p_real a_k = cfg->axis[k].a_max < -cfg->axis[k].a_min
                                    ? cfg->axis[k].a_max : -cfg->axis[k].a_min;
            const qmpc_p_real a = a_h_new < a_k ? a_h_new : a_k;
            lim[k].a_min = -a;
            lim[k].a_max = a;
        }
        lim[2].a_max = (top > top0 ? top : top0) - g;
    }
    for (k = 0; k < 3; ++k) {
        lim[k].a_min += d[k];
        lim[k].a_max += d[k];
    }
}

void qmpc_p_flight_shape(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_memory_t *memory,
                         const qmpc_p_flight_state_t *state, const qmpc_p_real v_t[3],
                         const qmpc_p_real a_t[3], const qmpc_p_real *yaw, int path_mode,
                         qmpc_p_flight_plan_t *plan, qmpc_p_flight_command_t *command)
{
    const qmpc_p_real *vtp = command->vtp.vtp;
    qmpc_p_real aim[3];
    int k;
    plan->yaw_goal = yaw_request(config, memory, state, plan->p0, vtp, yaw);
    shape_yaw(config, memory, state, plan);
    carrot(config, plan->speed, plan->p0, vtp, aim);
    /* target' = aim + ff_v v_t + ff_a a_t - lead_v (v0 - v_t) - lead_a (a0 - a_t) */
    for (k = 0; k < 3; ++k) {
        plan->target[k] = aim[k] + config->ff_lead_v * v_t[k] + config->ff_lead_a * a_t[k]
                          - config->damping_lead_v * (plan->v0[k] - v_t[k])
                          - config->damping_lead_a * (plan->a0[k] - a_t[k]);
    }
    speed_bounds(config, plan->speed, plan->p0, plan->v0, path_mode ? vtp : plan->target,
                 command->limits);
    feedforward_speed(config, v_t, command->limits);
    disturbance_boxes(config, plan->d, command->limits);
    for (k = 0; k < 3; ++k) {
        command->limits[k].j_max *= plan->backoff;
    }
}

void qmpc_p_flight_speed_plan(const qmpc_p_flight_config_t *config, qmpc_p_speed_plan_t *plan)
{
    qmpc_p_real a_h = config->axis[0].a_max, j = config->axis[0].j_max;
    const qmpc_p_real lead = config->ff_lead_v + config->damping_lead_v;
    int k;
    for (k = 0; k < 2; ++k) {
        a_h = config->axis[k].a_max < a_h ? config->axis[k].a_max : a_h;
        a_h = -config->axis[k].a_min < a_h ? -config->axis[k].a_min : a_h;
        j = config->axis[k].j_max < j ? config->axis[k].j_max : j;
    }
    /* clamped so that any checked config gives a plan the guidance accepts (a box holding
     * only 0, leads of 1e30 s) */
    a_h = clampr(a_h, QMPC_P_LIT(1e-6), QMPC_P_LIT(1e12));
    j = clampr(j, QMPC_P_LIT(1e-6), QMPC_P_LIT(1e15));
    plan->cruise = config->cruise_speed;
    plan->lead = clampr(lead, QMPC_P_LIT(QMPC_P_DT), QMPC_P_LIT(1e3));
    plan->a_lat = QMPC_P_LIT(QMPC_P_SPEED_LATERAL_SHARE) * a_h;
    plan->a_brake = QMPC_P_LIT(QMPC_P_SPEED_BRAKE_SHARE) * a_h;
    plan->j_max = j;
}
