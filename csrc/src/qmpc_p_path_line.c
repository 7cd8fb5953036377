/* quadmpc: LINE paths (parameter = arc length from the origin). */
#include "qmpc_p_geometry.h"

qmpc_p_real qmpc_p_line_along(const qmpc_p_gview_t *v, const qmpc_p_real p[3])
{
    qmpc_p_real w[3];
    w[0] = p[0] - v->o[0];
    w[1] = p[1] - v->o[1];
    w[2] = p[2] - v->o[2];
    return v_dot(w, v->d);
}

void qmpc_p_line_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3])
{
    out[0] = v->o[0] + u * v->d[0];
    out[1] = v->o[1] + u * v->d[1];
    out[2] = v->o[2] + u * v->d[2];
}

int qmpc_p_line_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L,
                     qmpc_p_real u0, qmpc_p_real *u_exit)
{
    qmpc_p_real xa = qmpc_p_line_along(v, p);
    qmpc_p_real foot[3];
    qmpc_p_real disc, u;
    qmpc_p_line_point(v, xa, foot);
    disc = L * L - v_dist2(foot, p);
    if (disc < QMPC_P_G_ZERO) {
        disc = QMPC_P_G_ZERO;
    }
    u = r_max(xa + QMPC_P_SQRT(disc), u0);
    if (!v->infinite && u > v->total) {
        return 0;
    }
    *u_exit = u;
    return 1;
}
