/* quadmpc: vehicle limits -> per-axis boxes (docs/vehicle-limits.md). With t = a - g_vec the
 * mass-normalised thrust vector and F = f_max minus the margin:
 *   z box      a_min_z = f_min - g  <=  a_z  <=  a_max_z
 *   x, y       |a_x|, |a_y| <= a_h,   2 a_h^2 = s (F^2 - g^2),
 *              (a_max_z + g)^2 = g^2 + (1 - s)(F^2 - g^2)   (s = horizontal_share)
 *   jerk       |j| <= omega_max * f_min / JERK_RATE_GAIN (the exact worst case). */
#include "qmpc_p_math.h"
#include "qmpc_p_vehicle.h"

/* (sqrt(3) + sqrt(2)) / 2, attained at t = f_min (-(sqrt(1.5) - 1), -(sqrt(1.5) - 1), 1),
 * j = j_max (1, 1, 1) */
#define JERK_RATE_GAIN 1.5731321849709863
const double qmpc_p_vehicle_jerk_rate_gain = JERK_RATE_GAIN;
/* 1e-9 in double (the Python Vehicle's figure), 1e-6 in float (~8 ulp) */
#define MARGIN (sizeof(qmpc_p_real) == sizeof(float) ? 1e-6 : 1e-9)
const double qmpc_p_vehicle_margin = MARGIN;
/* 45 deg/s and 60 deg/s^2: PX4's MPC_YAWRAUTO_MAX and MPC_YAWRAUTO_ACC, which limit the yaw
 * setpoint "to avoid large control output and mixer saturation" */
const double qmpc_p_vehicle_yaw_rate_default = 0.78539816339744831;
const double qmpc_p_vehicle_yaw_accel_default = 1.0471975511965976;

static int positive(qmpc_p_real x)
{
    return QMPC_P_ISFINITE(x) && x > QMPC_P_LIT(0.0);
}

static qmpc_error_t check(const qmpc_p_vehicle_t *v)
{
    int k;
    if (!positive(v->g)) {
        return QMPC_ERR_VEHICLE_GRAVITY;
    }
    if (!(positive(v->f_min) && QMPC_P_ISFINITE(v->f_max) && v->f_min < v->g && v->g < v->f_max)) {
        return QMPC_ERR_VEHICLE_THRUST;
    }
    if (!positive(v->omega_max)) {
        return QMPC_ERR_VEHICLE_RATE;
    }
    if (!(positive(v->v_max_xy) && positive(v->v_max_z))) {
        return QMPC_ERR_VEHICLE_SPEED;
    }
    if (!(v->horizontal_share > QMPC_P_LIT(0.0) && v->horizontal_share < QMPC_P_LIT(1.0))) {
        return QMPC_ERR_VEHICLE_SHARE;
    }
    for (k = 0; k < 3; ++k) {
        if (QMPC_P_ISNAN(v->p_min[k]) || QMPC_P_ISNAN(v->p_max[k]) || !(v->p_min[k] <= v->p_max[k])
            || v->p_min[k] == QMPC_P_INF || v->p_max[k] == -QMPC_P_INF) {
            return QMPC_ERR_VEHICLE_POSITION_BOX;
        }
    }
    return QMPC_OK;
}

qmpc_error_t qmpc_p_vehicle_limits(const qmpc_p_vehicle_t *v, qmpc_p_axis_limits_t limits[3])
{
    qmpc_p_real delta, f_hi, f_lo, excess, a_min_z, a_h, z_excess, a_max_z, j_max, top;
    qmpc_error_t err;
    int k;
    if (v == 0 || limits == 0) {
        return QMPC_ERR_NULL;
    }
    if ((err = check(v)) != QMPC_OK) {
        return err;
    }
    delta = QMPC_P_LIT(MARGIN) * v->f_max;          /* absolute thrust margin */
    f_hi = v->f_max - delta;
    f_lo = v->f_min + delta;
    excess = (f_hi - v->g) * (f_hi + v->g);        /* F^2 - g^2: thrust^2 left after hover */
    a_min_z = f_lo - v->g;
    a_h = QMPC_P_SQRT(v->horizontal_share * excess / QMPC_P_LIT(2.0));
    z_excess = (QMPC_P_LIT(1.0) - v->horizontal_share) * excess;
    /* sqrt(g^2 + x) - g without cancellation */
    a_max_z = z_excess / (QMPC_P_SQRT(v->g * v->g + z_excess) + v->g);
    j_max = v->omega_max * v->f_min / QMPC_P_LIT(JERK_RATE_GAIN) * (QMPC_P_LIT(1.0) - QMPC_P_LIT(MARGIN));
    top = QMPC_P_SQRT(QMPC_P_LIT(2.0) * a_h * a_h + (a_max_z + v->g) * (a_max_z + v->g));
    if (!(a_min_z < QMPC_P_LIT(0.0))) {
        return QMPC_ERR_VEHICLE_NO_DESCENT;
    }
    if (!(excess > QMPC_P_LIT(0.0))) {
        return QMPC_ERR_VEHICLE_NO_CLIMB;
    }
    if (!(a_h > QMPC_P_LIT(0.0) && a_max_z > QMPC_P_LIT(0.0) && QMPC_P_ISFINITE(j_max)
          && j_max > QMPC_P_LIT(0.0) && a_min_z + v->g >= v->f_min && top <= v->f_max)) {
        return QMPC_ERR_VEHICLE_NO_ROOM;            /* incl. the guarantee in this precision */
    }
    for (k = 0; k < 3; ++k) {
        limits[k].p_min = v->p_min[k];
        limits[k].p_max = v->p_max[k];
        limits[k].v_max = k < 2 ? v->v_max_xy : v->v_max_z;
        limits[k].a_min = k < 2 ? -a_h : a_min_z;
        limits[k].a_max = k < 2 ? a_h : a_max_z;
        limits[k].j_max = j_max;
    }
    return QMPC_OK;
}
