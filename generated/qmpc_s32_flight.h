/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc: the flight step that runs on the autopilot (template; the generator copies it
 * into generated/ once per instance).
 *
 *   NLGL guidance -> VTP -> 3 x axis MPC -> first jerk -> thrust f and body rates w.
 *
 * Pure function over explicit, caller-owned structs (only the guidance progress is state).
 */
#ifndef QMPC_S32_FLIGHT_H
#define QMPC_S32_FLIGHT_H

#include "qmpc_status.h"
#include "qmpc_s32_axis.h"
#include "qmpc_s32_config.h"
#include "qmpc_s32_guidance.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    qmpc_s32_axis_limits_t axis[3];  /* x, y, z boxes (e.g. from the Vehicle derivation) */
    qmpc_s32_real g;                 /* gravity, m/s^2 (> 0) */
    qmpc_s32_real lookahead;         /* NLGL sphere radius L, m (> 0) */
    qmpc_s32_real attitude_gain;     /* 1/s: thrust-axis error correction added to the rates */
    /* Direction-aware speed: each axis' |v| bound becomes cruise_speed * |d_k| (d = unit vector
     * to the VTP), at least speed_floor * axis v_max and at most the axis v_max. Decoupled
     * boxes otherwise saturate every axis at once and fly 45-degree chords. 0 disables. */
    qmpc_s32_real cruise_speed;      /* m/s, >= 0 */
    qmpc_s32_real speed_floor;       /* fraction in [0, 1] */
    /* Actuator limits the command is kept inside (0 < f_min < f_max, omega_max > 0). The axis
     * boxes keep the plan inside them; these clamps catch what the measured state adds
     * (e.g. a tilted vehicle at minimum thrust). Each clamp is reported in the command. */
    qmpc_s32_real f_min, f_max;      /* mass-normalised thrust, m/s^2 */
    qmpc_s32_real omega_max;         /* rad/s, on ||(w1, w2)|| */
    /* Rate lead, s in [0, 1]: the held body rates move toward the next planned step's rates by
     * rate_lead / dt. It compensates the zero-order hold of rates over a step and a
     * first-order rate loop of about that time constant. 0 turns it off; the Controller
     * default of 0.02 s was chosen in the campaign (README "Closed loop"). */
    qmpc_s32_real rate_lead;
} qmpc_s32_flight_config_t;

typedef struct {
    qmpc_s32_real p[3], v[3], a[3];  /* estimated position, velocity, acceleration (world, z up) */
    qmpc_s32_real R[3][3];           /* estimated attitude, body -> world (row-major) */
} qmpc_s32_flight_state_t;

typedef struct {
    qmpc_s32_real thrust;            /* mass-normalised collective thrust f = ||a_c - g_vec|| */
    qmpc_s32_real body_rates[3];     /* w1, w2 (roll, pitch, body frame); w3 = 0: yaw held */
    qmpc_s32_real jerk[3];           /* first planned jerk of each axis */
    qmpc_s32_real acc_cmd[3];        /* acceleration the thrust realises (mid-step of the plan) */
    qmpc_s32_vtp_t vtp;              /* guidance output (target, cross-track, progress, mode) */
    qmpc_s32_axis_result_t axis[3];  /* full plans */
    qmpc_status_t status;          /* worst axis status (INVALID_INPUT > MAX_ITER > INFEASIBLE) */
    int guidance_code;             /* 0, or the negative qmpc_s32_guidance_update() code */
    int thrust_clamped;            /* 1 if thrust was clamped into [f_min, f_max] */
    int rates_clamped;             /* 1 if (w1, w2) was scaled down to omega_max */
} qmpc_s32_flight_command_t;

/* One control step. On invalid input (NaN/Inf state, bad config, guidance error, or finite
 * values so large that the command overflows) returns QMPC_INVALID_INPUT, leaves *guidance
 * untouched and writes a safe command: thrust g (9.81 if g is invalid), zero rates and jerk,
 * acc_cmd 0. The caller decides what hover means on its airframe. */
qmpc_status_t qmpc_s32_flight_step(qmpc_s32_guidance_t *guidance, const qmpc_s32_path_t *path,
                                 const qmpc_s32_flight_config_t *config,
                                 const qmpc_s32_flight_state_t *state,
                                 qmpc_s32_flight_command_t *command);

/* vtp.mode of qmpc_s32_flight_step_to_target() (no guidance: an externally given target). */
#define QMPC_S32_GUIDANCE_TARGET 4

/* The same step toward an externally given target point that may move every call ("the
 * desired end state evolves over time"): no path, no guidance state. vtp.vtp = target,
 * vtp.cross_track = distance to it. Invalid input as for qmpc_s32_flight_step(), and also a
 * target or position component beyond QMPC_S32_GUIDANCE_MAX_COORD. */
qmpc_status_t qmpc_s32_flight_step_to_target(const qmpc_s32_flight_config_t *config,
                                           const qmpc_s32_flight_state_t *state,
                                           const qmpc_s32_real target[3],
                                           qmpc_s32_flight_command_t *command);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_S32_FLIGHT_H */
