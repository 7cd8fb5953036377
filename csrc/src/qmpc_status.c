/* quadmpc: names of the shared statuses, errors and guidance modes. */
#include "qmpc_status.h"

const char *qmpc_status_name(int status)
{
    switch (status) {
    case QMPC_SOLVED: return "solved";
    case QMPC_INFEASIBLE: return "infeasible";
    case QMPC_MAX_ITER: return "max_iter";
    case QMPC_INVALID_INPUT: return "invalid_input";
    default: return "unknown";
    }
}

const char *qmpc_error_name(int error)
{
    switch (error) {
    case QMPC_OK: return "OK";
    case QMPC_ERR_NULL: return "NULL";
    case QMPC_ERR_PATH_KIND: return "PATH_KIND";
    case QMPC_ERR_PATH_NONFINITE: return "PATH_NONFINITE";
    case QMPC_ERR_PATH_RANGE: return "PATH_RANGE";
    case QMPC_ERR_PATH_DIRECTION: return "PATH_DIRECTION";
    case QMPC_ERR_PATH_NOT_HORIZONTAL: return "PATH_NOT_HORIZONTAL";
    case QMPC_ERR_PATH_LENGTH: return "PATH_LENGTH";
    case QMPC_ERR_PATH_RADIUS: return "PATH_RADIUS";
    case QMPC_ERR_PATH_WAVELENGTH: return "PATH_WAVELENGTH";
    case QMPC_ERR_PATH_SLOPE: return "PATH_SLOPE";
    case QMPC_ERR_PATH_POINTS_NULL: return "PATH_POINTS_NULL";
    case QMPC_ERR_PATH_TOO_FEW_POINTS: return "PATH_TOO_FEW_POINTS";
    case QMPC_ERR_POSITION: return "POSITION";
    case QMPC_ERR_LOOKAHEAD: return "LOOKAHEAD";
    case QMPC_ERR_GUIDANCE_STATE: return "GUIDANCE_STATE";
    case QMPC_ERR_NUMERIC: return "NUMERIC";
    case QMPC_ERR_STATE: return "STATE";
    case QMPC_ERR_TARGET: return "TARGET";
    case QMPC_ERR_OVERFLOW: return "OVERFLOW";
    case QMPC_ERR_CONFIG_AXIS_LIMITS: return "CONFIG_AXIS_LIMITS";
    case QMPC_ERR_CONFIG_GRAVITY: return "CONFIG_GRAVITY";
    case QMPC_ERR_CONFIG_ATTITUDE_GAIN: return "CONFIG_ATTITUDE_GAIN";
    case QMPC_ERR_CONFIG_CRUISE_SPEED: return "CONFIG_CRUISE_SPEED";
    case QMPC_ERR_CONFIG_SPEED_FLOOR: return "CONFIG_SPEED_FLOOR";
    case QMPC_ERR_CONFIG_THRUST_LIMITS: return "CONFIG_THRUST_LIMITS";
    case QMPC_ERR_CONFIG_RATE_LIMIT: return "CONFIG_RATE_LIMIT";
    case QMPC_ERR_CONFIG_RATE_LEAD: return "CONFIG_RATE_LEAD";
    case QMPC_ERR_VEHICLE_GRAVITY: return "VEHICLE_GRAVITY";
    case QMPC_ERR_VEHICLE_THRUST: return "VEHICLE_THRUST";
    case QMPC_ERR_VEHICLE_RATE: return "VEHICLE_RATE";
    case QMPC_ERR_VEHICLE_SPEED: return "VEHICLE_SPEED";
    case QMPC_ERR_VEHICLE_SHARE: return "VEHICLE_SHARE";
    case QMPC_ERR_VEHICLE_POSITION_BOX: return "VEHICLE_POSITION_BOX";
    case QMPC_ERR_VEHICLE_NO_DESCENT: return "VEHICLE_NO_DESCENT";
    case QMPC_ERR_VEHICLE_NO_CLIMB: return "VEHICLE_NO_CLIMB";
    case QMPC_ERR_VEHICLE_NO_ROOM: return "VEHICLE_NO_ROOM";
    case QMPC_ERR_CONFIG_SPEED_MARGIN: return "CONFIG_SPEED_MARGIN";
    case QMPC_ERR_CONFIG_POS_BLEND: return "CONFIG_POS_BLEND";
    case QMPC_ERR_CONFIG_VEL_BLEND: return "CONFIG_VEL_BLEND";
    case QMPC_ERR_CONFIG_ACC_BLEND: return "CONFIG_ACC_BLEND";
    case QMPC_ERR_CONFIG_DISTURBANCE_GAIN: return "CONFIG_DISTURBANCE_GAIN";
    case QMPC_ERR_CONFIG_DAMPING_LEAD: return "CONFIG_DAMPING_LEAD";
    case QMPC_ERR_CONFIG_FEEDFORWARD_LEAD: return "CONFIG_FEEDFORWARD_LEAD";
    case QMPC_ERR_CONFIG_YAW_MODE: return "CONFIG_YAW_MODE";
    case QMPC_ERR_CONFIG_YAW_GAIN: return "CONFIG_YAW_GAIN";
    case QMPC_ERR_CONFIG_YAW_DISTANCE: return "CONFIG_YAW_DISTANCE";
    case QMPC_ERR_MEMORY: return "MEMORY";
    case QMPC_ERR_YAW: return "YAW";
    case QMPC_ERR_TARGET_MOTION: return "TARGET_MOTION";
    case QMPC_ERR_PATH_ARC: return "PATH_ARC";
    case QMPC_ERR_PATH_REPEATS: return "PATH_REPEATS";
    case QMPC_ERR_CONFIG_YAW_RATE_MAX: return "CONFIG_YAW_RATE_MAX";
    case QMPC_ERR_CONFIG_YAW_ACCEL_MAX: return "CONFIG_YAW_ACCEL_MAX";
    case QMPC_ERR_PATH_CORNER_TOLERANCE: return "PATH_CORNER_TOLERANCE";
    case QMPC_ERR_SPEED_PLAN: return "SPEED_PLAN";
    case QMPC_ERR_ATTITUDE: return "ATTITUDE";
    case QMPC_ERR_PATH_EXTENT: return "PATH_EXTENT";
    default: return "unknown";
    }
}

const char *qmpc_guidance_mode_name(int mode)
{
    switch (mode) {
    case QMPC_GUIDANCE_INTERSECT: return "intersect";
    case QMPC_GUIDANCE_RECOVERING: return "recovering";
    case QMPC_GUIDANCE_END: return "end";
    case QMPC_GUIDANCE_ENCLOSED: return "enclosed";
    case QMPC_GUIDANCE_TARGET: return "target";
    default: return "unknown";
    }
}
