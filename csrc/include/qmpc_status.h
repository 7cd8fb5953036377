/* quadmpc: the vocabulary every instance of a drop shares, whatever its precision.
 *
 *   qmpc_status_t  what a solve or a flight step achieved (always written to the output);
 *   qmpc_error_t   why an input was refused (QMPC_OK when it was not);
 *   qmpc_guidance_mode_t, qmpc_path_kind_t, QMPC_HEALTH_* flags.
 *
 * A status is an outcome: a SOLVED or INFEASIBLE command is flown. An error names the
 * input that was refused: the call changed no caller state and wrote a safe command.
 */
#ifndef QMPC_STATUS_H
#define QMPC_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    QMPC_SOLVED = 0,        /* optimal for the hard-constrained problem */
    QMPC_INFEASIBLE = 1,    /* hard state bounds cannot all hold: the relaxed (phase-2) optimum
                               is returned; jerk still within +-j_max */
    QMPC_MAX_ITER = 2,      /* iteration cap hit: last iterate's jerk, clamped to +-j_max */
    QMPC_INVALID_INPUT = 3  /* input refused (the error code says which): safe outputs */
} qmpc_status_t;

#define QMPC_STATUS_COUNT 4

typedef enum {
    QMPC_OK = 0,
    QMPC_ERR_NULL = 1,                  /* a required pointer argument is NULL */
    /* paths (qmpc_<p>_path_check) */
    QMPC_ERR_PATH_KIND = 2,             /* unknown path kind */
    QMPC_ERR_PATH_NONFINITE = 3,        /* NaN/Inf in a field (Inf only as a LINE length) */
    QMPC_ERR_PATH_RANGE = 4,            /* |value| > max coordinate or size < min size */
    QMPC_ERR_PATH_DIRECTION = 5,        /* zero direction vector */
    QMPC_ERR_PATH_NOT_HORIZONTAL = 6,   /* SINE direction has a vertical component */
    QMPC_ERR_PATH_LENGTH = 7,           /* length <= 0 */
    QMPC_ERR_PATH_RADIUS = 8,           /* radius <= 0 */
    QMPC_ERR_PATH_WAVELENGTH = 9,       /* wavelength <= 0 */
    QMPC_ERR_PATH_SLOPE = 10,           /* |A| 2 pi / lambda above the sine slope limit */
    QMPC_ERR_PATH_POINTS_NULL = 11,     /* POLYLINE points == NULL */
    QMPC_ERR_PATH_TOO_FEW_POINTS = 12,  /* count < 2 or fewer than 2 distinct points */
    /* guidance and flight-step inputs */
    QMPC_ERR_POSITION = 13,             /* position NaN/Inf or beyond the coordinate range */
    QMPC_ERR_LOOKAHEAD = 14,            /* L not finite or outside [min size, max coordinate] */
    QMPC_ERR_GUIDANCE_STATE = 15,       /* progress state not initialised or not of this path */
    QMPC_ERR_NUMERIC = 16,              /* a non-finite intermediate (never expected) */
    QMPC_ERR_STATE = 17,                /* velocity, acceleration or attitude NaN/Inf */
    QMPC_ERR_TARGET = 18,               /* target NaN/Inf or beyond the coordinate range */
    QMPC_ERR_OVERFLOW = 19,             /* finite inputs so large that the command overflows */
    /* flight configuration (qmpc_<p>_flight_config_check) */
    QMPC_ERR_CONFIG_AXIS_LIMITS = 20,   /* an axis box: NaN, empty, infinite v/a/j bound; x/y a box without 0 */
    QMPC_ERR_CONFIG_GRAVITY = 21,       /* g not finite and > 0 */
    QMPC_ERR_CONFIG_ATTITUDE_GAIN = 22, /* attitude_gain not finite and >= 0 */
    QMPC_ERR_CONFIG_CRUISE_SPEED = 23,  /* cruise_speed not finite and >= 0 */
    QMPC_ERR_CONFIG_SPEED_FLOOR = 24,   /* speed_floor outside [0, 1] */
    QMPC_ERR_CONFIG_THRUST_LIMITS = 25, /* not 0 < f_min < f_max, both finite */
    QMPC_ERR_CONFIG_RATE_LIMIT = 26,    /* omega_max not finite and > 0 */
    QMPC_ERR_CONFIG_RATE_LEAD = 27,     /* rate_lead outside [0, 1] s */
    /* vehicle limits (qmpc_<p>_vehicle_limits) */
    QMPC_ERR_VEHICLE_GRAVITY = 28,      /* g not finite and > 0 */
    QMPC_ERR_VEHICLE_THRUST = 29,       /* not 0 < f_min < g < f_max, all finite */
    QMPC_ERR_VEHICLE_RATE = 30,         /* omega_max not finite and > 0 */
    QMPC_ERR_VEHICLE_SPEED = 31,        /* v_max_xy or v_max_z not finite and > 0 */
    QMPC_ERR_VEHICLE_SHARE = 32,        /* horizontal_share not in (0, 1) */
    QMPC_ERR_VEHICLE_POSITION_BOX = 33, /* a position box NaN or empty */
    QMPC_ERR_VEHICLE_NO_DESCENT = 34,   /* f_min so close to g that, after the safety margin,
                                           the z box allows no downward acceleration */
    QMPC_ERR_VEHICLE_NO_CLIMB = 35,     /* f_max so close to g that no thrust is left over hover */
    QMPC_ERR_VEHICLE_NO_ROOM = 36,      /* another derived bound is empty or not finite in this
                                           precision (e.g. omega_max * f_min overflows) */
    /* flight configuration, carried state (qmpc_<p>_flight_config_check) */
    QMPC_ERR_CONFIG_SPEED_MARGIN = 37,  /* speed_margin not finite and >= 0 */
    QMPC_ERR_CONFIG_POS_BLEND = 38,     /* pos_blend outside [0, 1] */
    QMPC_ERR_CONFIG_VEL_BLEND = 39,     /* vel_blend outside [0, 1] */
    QMPC_ERR_CONFIG_ACC_BLEND = 40,     /* acc_blend outside [0, 1] */
    QMPC_ERR_CONFIG_DISTURBANCE_GAIN = 41, /* disturbance_gain outside [0, 1/dt] 1/s */
    QMPC_ERR_CONFIG_DAMPING_LEAD = 42,  /* damping_lead_v or _a not finite and >= 0 */
    QMPC_ERR_CONFIG_FEEDFORWARD_LEAD = 43, /* ff_lead_v or ff_lead_a not finite */
    QMPC_ERR_CONFIG_YAW_MODE = 44,      /* yaw_mode not a qmpc_<p>_yaw_mode_t */
    QMPC_ERR_CONFIG_YAW_GAIN = 45,      /* yaw_gain not finite and >= 0 */
    QMPC_ERR_CONFIG_YAW_DISTANCE = 46,  /* yaw_min_distance not finite and >= 0 */
    /* flight-step inputs (continued) */
    QMPC_ERR_MEMORY = 47,               /* flight memory: initialized not 0/1, or NaN/Inf */
    QMPC_ERR_YAW = 48,                  /* yaw override NaN/Inf or |yaw| > 4 pi */
    QMPC_ERR_TARGET_MOTION = 49,        /* target velocity/acceleration NaN/Inf or beyond the
                                           coordinate range */
    /* prepared polylines (qmpc_<p>_path_prepare; docs/guidance.md, "Bounded polylines") */
    QMPC_ERR_PATH_ARC = 50,             /* arc table too short, or an entry the guidance reads
                                           disagrees with the points (edited since prepare) */
    QMPC_ERR_PATH_REPEATS = 51,         /* more than <p>_POLY_MAX_REPEATS repeated points
                                           in a row (a window could hold no segment) */
    /* flight configuration, yaw limits (qmpc_<p>_flight_config_check; also returned by
     * qmpc_<x>_flight_config_default for the vehicle's yaw limits) */
    QMPC_ERR_CONFIG_YAW_RATE_MAX = 52,  /* yaw_rate_max not finite, > 0 and <= omega_max */
    QMPC_ERR_CONFIG_YAW_ACCEL_MAX = 53, /* yaw_accel_max not finite and > 0 */
    /* speed planning (docs/guidance.md, "Speed planning") */
    QMPC_ERR_PATH_CORNER_TOLERANCE = 54, /* POLYLINE corner_tolerance NaN/Inf, < 0 or above
                                           the coordinate range */
    QMPC_ERR_SPEED_PLAN = 55,           /* speed-plan limits NaN/Inf or not > 0 */
    /* flight-step inputs (continued) */
    QMPC_ERR_ATTITUDE = 56,             /* R finite but not a rotation: max |R^T R - I| above
                                           QMPC_<P>_ATTITUDE_TOLERANCE, or det(R) <= 0 */
    /* paths (qmpc_<p>_path_check, qmpc_<p>_path_check_lookahead) */
    QMPC_ERR_PATH_EXTENT = 57           /* a point of the path, or one within the lookahead L
                                           of it, beyond the coordinate range */
} qmpc_error_t;

#define QMPC_ERROR_COUNT 58

/* What the guidance used as the virtual target point (VTP) of a step. */
typedef enum {
    QMPC_GUIDANCE_INTERSECT = 0,        /* first outward crossing of the sphere ahead */
    QMPC_GUIDANCE_RECOVERING = 1,       /* nearest point farther than L (off the path): VTP =
                                           the path point cross_track - L ahead of the nearest
                                           point (docs/guidance.md, rule 4) */
    QMPC_GUIDANCE_END = 2,              /* open path: end reached, or the crossing would lie past
                                           it: VTP = end point (hover) */
    QMPC_GUIDANCE_ENCLOSED = 3,         /* a closed path inside the sphere for a whole lap: VTP =
                                           first farthest path point ahead */
    QMPC_GUIDANCE_TARGET = 4            /* no path: an externally given target */
} qmpc_guidance_mode_t;

#define QMPC_GUIDANCE_MODE_COUNT 5

typedef enum {
    QMPC_PATH_LINE = 1,     /* origin + u * direction, u in [0, length] (length = +INF: ray) */
    QMPC_PATH_CIRCLE = 2,   /* loiter: centre origin, radius, horizontal, closed */
    QMPC_PATH_SINE = 3,     /* origin + u*along + A sin(2 pi u / lambda) * (z x along) */
    QMPC_PATH_POLYLINE = 4  /* points[0..count-1], optionally closed */
} qmpc_path_kind_t;

/* Health flags of a flight command (bit set = the condition held on this step). */
#define QMPC_HEALTH_THRUST_SATURATED 0x1u   /* thrust clamped into [f_min, f_max] */
#define QMPC_HEALTH_RATES_SATURATED 0x2u    /* ||(w1, w2)|| cut to omega_max */
#define QMPC_HEALTH_AXIS_INFEASIBLE 0x4u    /* an axis flew its relaxed (INFEASIBLE) plan */
#define QMPC_HEALTH_AXIS_MAX_ITER 0x8u      /* an axis hit the iteration cap */
#define QMPC_HEALTH_DISTURBANCE_SATURATED 0x10u /* a disturbance component sits at its bound:
                                               the vehicle cannot compensate more */
#define QMPC_HEALTH_PROGRESS_JUMP 0x20u     /* guidance progress advanced by more than the
                                               vehicle moved plus L (another branch of the
                                               path came closer: check the path), or the
                                               guidance held a jump (vtp.jump, a glitch?) */
#define QMPC_HEALTH_YAW_LIMITED 0x40u       /* yaw within its own limits: w3 was cut to
                                               yaw_rate_max or by the yaw_accel_max slew, or
                                               the reference could not reach the requested yaw
                                               in this step (it moves at its limits) */
#define QMPC_HEALTH_RECOVERING 0x80u        /* guidance mode RECOVERING: the vehicle is farther
                                               than L from the path and heads back and forward;
                                               the first step without it is the re-capture */
#define QMPC_HEALTH_SPEED_LIMITED 0x100u    /* path mode flew below cruise_speed: the curvature
                                               ahead, a corner's tolerance or the lookahead
                                               limits the speed (docs/guidance.md) */

#define QMPC_HEALTH_TRACKING_LOST 0x200u    /* the measured thrust axis R e3 is more than the
                                               tracking bound from the one the last command
                                               predicted: the disturbance estimate is held
                                               and the jerk box backed off */

/* Static strings: "solved", ...; "OK", "PATH_KIND", ...; "intersect", ...; "unknown". */
const char *qmpc_status_name(int status);
const char *qmpc_error_name(int error);
const char *qmpc_guidance_mode_name(int mode);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_STATUS_H */
