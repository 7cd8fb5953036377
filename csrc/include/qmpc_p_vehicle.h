/* quadmpc: vehicle limits -> the per-axis boxes of the MPC (report Sec. II.B, eqs. 5-11;
 * derivation and proofs: docs/vehicle-limits.md). Firmware calls this instead of hard-coding
 * numbers computed elsewhere; the Python Vehicle calls the float64 one.
 *
 * Any acceleration inside the three boxes has f_min <= |a - g_vec| <= f_max, and any jerk
 * inside the jerk boxes, at any such acceleration, gives ||(w1, w2)|| <= omega_max. Every
 * derived bound is shrunk by a relative safety margin so the guarantees survive rounding.
 */
#ifndef QMPC_P_VEHICLE_H
#define QMPC_P_VEHICLE_H

#include "qmpc_p_axis_types.h"
#include "qmpc_p_config.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    qmpc_p_real f_min, f_max;         /* mass-normalised thrust limits, m/s^2: 0 < f_min < g < f_max */
    qmpc_p_real omega_max;            /* limit on ||(w1, w2)||, rad/s */
    qmpc_p_real g;                    /* gravity, m/s^2; g_vec = (0, 0, -g) */
    qmpc_p_real v_max_xy, v_max_z;    /* |v_x|, |v_y| <= v_max_xy; |v_z| <= v_max_z, m/s */
    qmpc_p_real p_min[3], p_max[3];   /* position box per axis, m (+-INF: unbounded) */
    qmpc_p_real horizontal_share;     /* in (0, 1): the share of the thrust budget above
                                         hover given to the horizontal axes */
    /* Yaw limits (copied into the flight config; docs/flight.md, "Yaw limits"). Yaw authority
     * (rotor drag torque) is much weaker than roll/pitch authority, so yaw gets limits of its
     * own: the defaults below are PX4's auto-mode ones, a conservative start for an airframe
     * whose yaw authority is not measured. */
    qmpc_p_real yaw_rate_max;         /* rad/s, 0 < yaw_rate_max <= omega_max (default: the
                                         smaller of qmpc_p_vehicle_yaw_rate_default and
                                         omega_max) */
    qmpc_p_real yaw_accel_max;        /* rad/s^2, > 0 (default qmpc_p_vehicle_yaw_accel_default) */
} qmpc_p_vehicle_t;

/* sup of |j x t| / |t|^2 * f_min / j_max over the unit jerk cube, t_z >= f_min */
extern const double qmpc_p_vehicle_jerk_rate_gain;
/* relative shrink of every derived bound (rounding of this precision) */
extern const double qmpc_p_vehicle_margin;
/* default yaw limits: 45 deg/s (PX4 MPC_YAWRAUTO_MAX) and 60 deg/s^2 (MPC_YAWRAUTO_ACC), rad */
extern const double qmpc_p_vehicle_yaw_rate_default;
extern const double qmpc_p_vehicle_yaw_accel_default;

/* limits[0..2] = x, y, z boxes; QMPC_OK, or the QMPC_ERR_VEHICLE_* naming the bad field
 * (limits untouched). */
qmpc_error_t qmpc_p_vehicle_limits(const qmpc_p_vehicle_t *vehicle,
                                   qmpc_p_axis_limits_t limits[3]);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_VEHICLE_H */
