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

/*
 * Exit angle alpha from the law of cosines, cos(alpha) = c0 = (rho^2 + r^2 + dz^2 - L^2) /
 * (2 r rho). c0 itself is never formed: for L << r, L^2 falls below the rounding step of r^2
 * (float32: r >= ~2e4 for L = 5) and c0 rounds to 1, which put the VTP on the vehicle. Instead
 * w = 1 - c0 = (L^2 - (rho - r)^2 - dz^2) / (2 r rho) is computed from the small differences,
 * and alpha = atan2(sqrt(w (2 - w)), 1 - w), since sin^2 = 1 - c0^2 = w (2 - w).
 */
int qmpc_p_circle_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L,
                       qmpc_p_real u0, qmpc_p_real *u_exit)
{
    qmpc_p_real rho, phi, dz, e, w, alpha, delta, dphi;
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_P_G_AXIS_EPS * v->r) {
        return 0; /* constant distance <= L: whole circle inside */
    }
    e = QMPC_P_FABS(rho - v->r);
    w = ((L - e) * (L + e) - dz * dz) / (QMPC_P_LIT(2.0) * v->r * rho);
    if (w >= QMPC_P_LIT(2.0)) {
        return 0; /* c0 <= -1: the whole circle lies inside the sphere */
    }
    if (!(w > QMPC_P_G_ZERO)) {
        w = QMPC_P_G_ZERO; /* c0 >= 1 (rounding at cross-track = L): the nearest point */
    }
    alpha = QMPC_P_ATAN2(QMPC_P_SQRT(w * (QMPC_P_LIT(2.0) - w)), QMPC_P_G_ONE - w);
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
