/* quadmpc: the flight step's types, shared by every cost of one precision.
 *
 *   NLGL guidance -> VTP -> 3 x axis MPC -> first jerk -> thrust f and body rates w.
 *
 * Frames and units: world frame z up, g_vec = (0, 0, -g); R maps body to world; a is the
 * world-frame acceleration (what an accelerometer gives: specific force rotated to world,
 * plus g_vec); thrust is mass-normalised (m/s^2); rates are body-frame rad/s.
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

typedef struct {
    qmpc_p_axis_limits_t axis[3];  /* x, y, z boxes (e.g. from the Vehicle derivation) */
    qmpc_p_real g;                 /* gravity, m/s^2 (> 0) */
    qmpc_p_real lookahead;         /* NLGL sphere radius L, m */
    qmpc_p_real attitude_gain;     /* 1/s: thrust-axis error correction added to the rates */
    /* Direction-aware speed: each axis' |v| bound becomes cruise_speed * |d_k| (d = unit vector
     * to the VTP), at least speed_floor * axis v_max and at most the axis v_max. Decoupled
     * boxes otherwise saturate every axis at once and fly 45-degree chords. 0 disables. */
    qmpc_p_real cruise_speed;      /* m/s, >= 0 */
    qmpc_p_real speed_floor;       /* fraction in [0, 1] */
    /* Actuator limits the command is kept inside (0 < f_min < f_max, omega_max > 0). The axis
     * boxes keep the plan inside them; these clamps catch what the measured state adds
     * (e.g. a tilted vehicle at minimum thrust). Each clamp is reported in the command. */
    qmpc_p_real f_min, f_max;      /* mass-normalised thrust, m/s^2 */
    qmpc_p_real omega_max;         /* rad/s, on ||(w1, w2)|| */
    /* Rate lead, s in [0, 1]: the held body rates move toward the next planned step's rates by
     * rate_lead / dt. It compensates the zero-order hold of rates over a step and a
     * first-order rate loop of about that time constant. 0 turns it off. */
    qmpc_p_real rate_lead;
} qmpc_p_flight_config_t;

typedef struct {
    qmpc_p_real p[3], v[3], a[3];  /* estimated position, velocity, acceleration (world, z up) */
    qmpc_p_real R[3][3];           /* estimated attitude, body -> world (row-major) */
} qmpc_p_flight_state_t;

typedef struct {
    qmpc_p_real thrust;            /* mass-normalised collective thrust f = ||a_c - g_vec|| */
    qmpc_p_real body_rates[3];     /* w1, w2 (roll, pitch, body frame); w3 = 0: yaw rate zero */
    qmpc_p_real jerk[3];           /* first planned jerk of each axis */
    qmpc_p_real acc_cmd[3];        /* acceleration the thrust realises (mid-step of the plan) */
    qmpc_p_vtp_t vtp;              /* guidance output (target, cross-track, progress, mode) */
    qmpc_p_axis_limits_t limits[3];  /* the per-axis boxes this step solved with */
    qmpc_p_axis_result_t axis[3];  /* full plans */
    qmpc_status_t status;          /* worst axis status (INVALID_INPUT > MAX_ITER > INFEASIBLE) */
    qmpc_error_t error;            /* QMPC_OK, or why the input was refused */
    uint32_t health;               /* QMPC_HEALTH_* flags */
} qmpc_p_flight_command_t;

/* QMPC_OK, or the QMPC_ERR_CONFIG_* naming the first bad field (or QMPC_ERR_LOOKAHEAD).
 * Call it once when the configuration is set: the flight step trusts a checked config. */
qmpc_error_t qmpc_p_flight_config_check(const qmpc_p_flight_config_t *config);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_FLIGHT_TYPES_H */
