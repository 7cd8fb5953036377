/* quadmpc: the flight step's types, shared by every cost of one precision.
 *
 *   memory + state -> plan's initial state -> guidance (or a given target) -> shaped target
 *   -> 3 x axis MPC -> first jerk -> thrust f and body rates (w1, w2, w3) -> memory.
 *
 * Frames and units: world frame z up, g_vec = (0, 0, -g); R maps body to world (row-major);
 * yaw psi = atan2(R[1][0], R[0][0]) (0 = body x along world +x, counter-clockwise seen from +z
 * positive); thrust is mass-normalised (m/s^2); rates are body-frame rad/s. The design, its
 * measurements and every default: docs/flight.md.
 */
#ifndef QMPC_P_FLIGHT_TYPES_H
#define QMPC_P_FLIGHT_TYPES_H

#include <stdint.h>

#include "qmpc_p_axis_types.h"
#include "qmpc_p_config.h"
#include "qmpc_p_guidance.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Speed planning along a path (docs/guidance.md, "Speed planning"): the fractions of the
 * horizontal acceleration box (the smaller x/y bound) a curve's lateral acceleration v^2 / r
 * and the braking ahead of it may use. */
#ifndef QMPC_P_SPEED_LATERAL_SHARE
#define QMPC_P_SPEED_LATERAL_SHARE 0.5
#endif
#ifndef QMPC_P_SPEED_BRAKE_SHARE
#define QMPC_P_SPEED_BRAKE_SHARE 0.5
#endif

/* The attitude check of both flight steps (docs/flight.md, "Interface"): R must be a
 * rotation, max_ij |(R^T R - I)_ij| <= QMPC_P_ATTITUDE_TOLERANCE and det(R) > 0, else
 * QMPC_ERR_ATTITUDE. One tolerance for both precisions: honest float32 rotations (from a
 * quaternion normalised in float32, Euler angles, an hour of gyro integration) are within
 * 2e-5, a quaternion logged to 4 decimals within 6e-4; the rates of an R within it are off
 * by at most the tolerance's share (0.1 %). */
#ifndef QMPC_P_ATTITUDE_TOLERANCE
#define QMPC_P_ATTITUDE_TOLERANCE 1.0e-3
#endif
/* The tolerance as the library was built (bindings read it, never a copy). */
extern const double qmpc_p_attitude_tolerance;

/* config->yaw_mode */
typedef enum {
    QMPC_P_YAW_HOLD = 0,   /* hold the yaw measured at the first step after a memory reset */
    QMPC_P_YAW_PATH = 1    /* face the VTP (path) or the target (target mode), horizontally */
} qmpc_p_yaw_mode_t;

typedef struct {
    qmpc_p_axis_limits_t axis[3];  /* x, y, z boxes (e.g. from qmpc_p_vehicle_limits) */
    qmpc_p_real g;                 /* gravity, m/s^2 (> 0) */
    qmpc_p_real lookahead;         /* NLGL sphere radius L, m */
    qmpc_p_real attitude_gain;     /* 1/s (>= 0): turns the measured thrust axis toward the
                                      planned one at the start of the step */
    /* Cruise along a path (0 disables both parts):
     * - carrot: in path mode the MPC aims at the point at most D = cruise_speed (ff_lead_v +
     *   damping_lead_v) from p0 toward the VTP. The unconstrained law settles at exactly
     *   cruise_speed behind such a point, so no speed bound is active in cruise (an active
     *   bound makes the plan alternate its acceleration and turns v noise into jerk with gain
     *   2/dt^2);
     * - direction-aware speed bounds: each axis' |v| bound is (1 + speed_margin) cruise_speed
     *   |d_k| (d = unit vector to the VTP), at least speed_floor * axis v_max and at most the
     *   axis v_max. Decoupled boxes otherwise saturate every axis at once (45-degree chords). */
    qmpc_p_real cruise_speed;      /* m/s, >= 0 (below the axis v_max, so the box stays slack) */
    qmpc_p_real speed_floor;       /* fraction in [0, 1] */
    qmpc_p_real speed_margin;      /* fraction >= 0 */
    /* Actuator limits the command is kept inside (0 < f_min < f_max, omega_max > 0). The axis
     * boxes keep the plan inside them; the clamps catch what the measured state adds. */
    qmpc_p_real f_min, f_max;      /* mass-normalised thrust, m/s^2 */
    qmpc_p_real omega_max;         /* rad/s, on ||(w1, w2)|| */
    /* Rate lead, s in [0, 1]: the held (w1, w2) move toward the next planned step's rates by
     * rate_lead / dt (a first-order rate loop of about that time constant). 0 = off. */
    qmpc_p_real rate_lead;
    /* ---- state carried across steps (qmpc_p_flight_memory_t) ---------------------------
     * The plan's initial state is the last step's prediction moved toward the measurement by
     * these fractions in [0, 1] (1 = measured, 0 = predicted):
     *   p0 = p_pred + pos_blend (p - p_pred),  v0 = v_pred + vel_blend (v - v_pred),
     *   a0 = a_ref + acc_blend (a' - a_ref)    (a' = a corrected for the thrust magnitude the
     *                                           last step held). The guidance sees p0. */
    qmpc_p_real pos_blend, vel_blend, acc_blend;
    /* Disturbance estimator bandwidth, 1/s in [0, 1/dt]: each step d <- d + k dt (a - f_prev
     * R e3 - g_vec - d), then clamped (anti-windup): |d_x|, |d_y| <= the x/y acceleration box,
     * g - f_max <= d_z <= g - f_min. 0 disables it (d stays 0). */
    qmpc_p_real disturbance_gain;
    /* MPC target shaping, per axis (s, s^2):
     *   target' = aim + ff_lead_v v_t + ff_lead_a a_t - damping_lead_v (v0 - v_t)
     *                 - damping_lead_a (a0 - a_t).
     * Feed-forward leads k_v/k_p, k_a/k_p of the cost make a target moving at (v_t, a_t) an
     * equilibrium (no steady lag); the damping leads (>= 0) add the damping a short
     * position-only horizon lacks. Both are designed per cost at codegen (config_default). */
    qmpc_p_real damping_lead_v, damping_lead_a;
    qmpc_p_real ff_lead_v, ff_lead_a;
    int32_t yaw_mode;              /* qmpc_p_yaw_mode_t */
    qmpc_p_real yaw_gain;          /* 1/s (>= 0): yaw-rate command = yaw_gain * yaw error */
    qmpc_p_real yaw_min_distance;  /* m (>= 0): YAW_PATH keeps the last requested yaw while the
                                      horizontal distance to the VTP/target is below this */
    /* Yaw limits of their own (docs/flight.md, "Yaw limits"): the yaw reference moves toward
     * the requested yaw (override, path or held) the short way round at no more than these,
     * and the yaw-rate command w3, its kinematic term included, is cut to them last, after
     * (w1, w2) are final: roll and pitch are never scaled for yaw. */
    qmpc_p_real yaw_rate_max;      /* rad/s, 0 < yaw_rate_max <= omega_max: |w3| and the
                                      reference's rate */
    qmpc_p_real yaw_accel_max;     /* rad/s^2 (> 0): how fast w3 and the reference's rate may
                                      change, |dw3| <= yaw_accel_max dt per step */
} qmpc_p_flight_config_t;

typedef struct {
    qmpc_p_real p[3], v[3];        /* estimated position (m) and velocity (m/s), world, z up */
    /* Acceleration as an accelerometer gives it: R * specific force + g_vec (world frame,
     * m/s^2; 0 at hover), averaged over the last control period (the IMU's samples since the
     * previous step, not one raw sample: docs/flight.md, "Interface"). Not a finite
     * difference of v (noisy and a step late). */
    qmpc_p_real a[3];
    qmpc_p_real R[3][3];           /* estimated attitude, body -> world (row-major) */
} qmpc_p_flight_state_t;

/* State carried across steps, caller-owned. qmpc_p_flight_memory_reset() before the first
 * step (and after any pause in stepping); a step writes it only when it succeeds.
 * warm: each axis solver's warm start (qmpc_p_axis_types.h), the active set its last solve
 * ended with. A hint the solver verifies, never trusts: it is not part of the memory check
 * (a stale or corrupted one costs time, never a refusal or a different status), it is
 * ignored while initialized is 0, and emptying it (qmpc_<x>_axis_warm_reset, or all zero)
 * makes the next step solve cold. */
typedef struct {
    qmpc_p_real p_pred[3];         /* m: predicted position at this step (actuation model) */
    qmpc_p_real v_pred[3];         /* m/s: predicted velocity at this step */
    qmpc_p_real a_ref[3];          /* m/s^2: the plan's acceleration state at this boundary
                                      (last plan's a_1, after the clamps' back-calculation) */
    qmpc_p_real a_cmd[3];          /* m/s^2: net acceleration the last command held */
    qmpc_p_real thrust;            /* m/s^2: last commanded thrust (after the clamp) */
    qmpc_p_real d_hat[3];          /* m/s^2: disturbance estimate (bounded) */
    qmpc_p_real yaw_ref;           /* rad in (-pi, pi]: the shaped yaw reference the next step
                                      tracks */
    qmpc_p_real yaw_rate_ref;      /* rad/s: the rate it moved at to get there */
    qmpc_p_real yaw_goal;          /* rad in (-pi, pi]: the requested yaw the reference moves
                                      toward (YAW_HOLD holds it) */
    qmpc_p_real yaw_rate_cmd;      /* rad/s: the last command's w3 (where its slew starts) */
    int32_t initialized;           /* 0 after reset: the next step seeds from the state */
    qmpc_p_axis_warm_t warm[3];    /* x, y, z solver warm starts (verified, never trusted) */
    qmpc_p_real z_pred[3];         /* predicted thrust axis R e3 at this step (unit, world) */
    qmpc_p_real backoff;           /* in [0, 1]: the share of the jerk box the plan may use
                                      (lowered while the rate loop does not follow) */
} qmpc_p_flight_memory_t;

/* Target of a step to a given target: position, feed-forward velocity and acceleration
 * (0 if unknown), and an optional yaw that overrides config->yaw_mode. */
typedef struct {
    qmpc_p_real p[3];              /* m, world */
    qmpc_p_real v[3];              /* m/s, world */
    qmpc_p_real a[3];              /* m/s^2, world */
    qmpc_p_real yaw;               /* rad, used when use_yaw != 0 */
    int32_t use_yaw;
} qmpc_p_flight_target_t;

typedef struct {
    qmpc_p_real thrust;            /* mass-normalised collective thrust, m/s^2 */
    qmpc_p_real body_rates[3];     /* w1, w2, w3, body frame, rad/s (w3: the yaw rate) */
    qmpc_p_real jerk[3];           /* first planned jerk of each axis */
    qmpc_p_real acc_cmd[3];        /* net acceleration the command holds (mid-step of the plan) */
    qmpc_p_real disturbance[3];    /* disturbance estimate this command compensates, m/s^2 */
    qmpc_p_real yaw_ref;           /* the shaped yaw reference this step tracked, rad */
    qmpc_p_vtp_t vtp;              /* guidance output (target, cross-track, progress, mode) */
    qmpc_p_real initial[3][3];     /* the problems each axis solved: its (p0, v0, a0), */
    qmpc_p_real axis_target[3];    /* its shaped MPC target */
    qmpc_p_axis_limits_t limits[3];  /* and its box */
    qmpc_p_axis_result_t axis[3];  /* full plans */
    qmpc_status_t status;          /* worst axis status (INVALID_INPUT > MAX_ITER > INFEASIBLE) */
    qmpc_error_t error;            /* QMPC_OK, or why the input was refused */
    uint32_t health;               /* QMPC_HEALTH_* flags */
    qmpc_p_real speed_limit;       /* m/s: the speed the carrot and the speed bounds used
                                      (path mode: the guidance's speed plan; else
                                      cruise_speed) */
} qmpc_p_flight_command_t;

/* QMPC_OK, or the QMPC_ERR_CONFIG_* naming the first bad field (or QMPC_ERR_LOOKAHEAD).
 * Call it once when the configuration is set: the flight step trusts a checked config. */
qmpc_error_t qmpc_p_flight_config_check(const qmpc_p_flight_config_t *config);

/* Forget the carried state: the next step seeds its prediction from the measured state and
 * holds the yaw it measures (YAW_HOLD). NULL is ignored. */
void qmpc_p_flight_memory_reset(qmpc_p_flight_memory_t *memory);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_FLIGHT_TYPES_H */
