/* quadmpc: CIRCLE paths (parameter = arc length in the direction of travel
 * from angle 0). */
#include "qmpc_p_geometry.h"

void qmpc_p_circle_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3])
{
    qmpc_p_real th = u / v->r;
    if (v->cw) {
        th = -th;
    }
    out[0] = v->o[0] + v->r * QMPC_P_COS(th);
    out[1] = v->o[1] + v->r * QMPC_P_SIN(th);
    out[2] = v->o[2];
}

/* horizontal distance to the axis, travel angle of the vehicle in [0, 2 pi), height */
static void circle_polar(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real *rho,
                         qmpc_p_real *phi, qmpc_p_real *dz)
{
    qmpc_p_real dx = p[0] - v->o[0];
    qmpc_p_real dy = p[1] - v->o[1];
    qmpc_p_real a = QMPC_P_ATAN2(dy, dx);
    if (v->cw) {
        a = -a;
    }
    if (a < QMPC_P_G_ZERO) {
        a += QMPC_P_G_TWO_PI;
    }
    if (a >= QMPC_P_G_TWO_PI) {
        a -= QMPC_P_G_TWO_PI;
    }
    *rho = QMPC_P_SQRT(dx * dx + dy * dy);
    *phi = a;
    *dz = p[2] - v->o[2];
}

/* wrap to [-pi, pi) */
static qmpc_p_real wrap_pi(qmpc_p_real x)
{
    qmpc_p_real y = QMPC_P_FMOD(x + QMPC_P_PI, QMPC_P_G_TWO_PI);
    if (y < QMPC_P_G_ZERO) {
        y += QMPC_P_G_TWO_PI;
    }
    return y - QMPC_P_PI;
}

qmpc_p_real qmpc_p_circle_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3],
                                  qmpc_p_real a, qmpc_p_real b)
{
    qmpc_p_real rho, phi, dz, s1, pa[3], pb[3];
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_P_G_AXIS_EPS * v->r) {
        return a; /* on the axis: every point is nearest; do not advance */
    }
    s1 = v->r * phi;
    if (s1 < a) {
        s1 += v->total;
    }
    if (s1 <= b) {
        return s1;
    }
    qmpc_p_circle_point(v, a, pa);
    qmpc_p_circle_point(v, b, pb);
    return (v_dist2(pb, p) < v_dist2(pa, p)) ? b : a;
}

int qmpc_p_circle_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L,
                       qmpc_p_real u0, qmpc_p_real *u_exit)
{
    qmpc_p_real rho, phi, dz, c0, alpha, delta, dphi;
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_P_G_AXIS_EPS * v->r) {
        return 0; /* constant distance <= L: whole circle inside */
    }
    c0 = (rho * rho + v->r * v->r + dz * dz - L * L) / (QMPC_P_LIT(2.0) * v->r * rho);
    if (c0 <= -QMPC_P_G_ONE) {
        return 0;
    }
    if (c0 > QMPC_P_G_ONE) {
        c0 = QMPC_P_G_ONE;
    }
    alpha = QMPC_P_ATAN2(QMPC_P_SQRT(r_max(QMPC_P_G_ZERO, QMPC_P_G_ONE - c0 * c0)), c0);
    delta = wrap_pi(u0 / v->r - phi);
    dphi = alpha - delta;
    if (dphi < QMPC_P_G_ZERO) {
        dphi = QMPC_P_G_ZERO;
    }
    *u_exit = u0 + v->r * dphi;
    return 1;
}

qmpc_p_real qmpc_p_circle_farthest(const qmpc_p_gview_t *v, const qmpc_p_real p[3],
                                   qmpc_p_real u0)
{
    qmpc_p_real rho, phi, dz, dphi;
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_P_G_AXIS_EPS * v->r) {
        return u0;
    }
    dphi = QMPC_P_PI - wrap_pi(u0 / v->r - phi);
    if (dphi >= QMPC_P_G_TWO_PI) {
        dphi -= QMPC_P_G_TWO_PI;
    }
    if (dphi < QMPC_P_G_ZERO) {
        dphi = QMPC_P_G_ZERO;
    }
    return u0 + v->r * dphi;
}
