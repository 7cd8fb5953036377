/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc: NLGL guidance (template; the generator copies it into generated/). */
/*
 * Implementation notes (rules in docs/guidance.md):
 *  - Every path is a curve c(u) over a parameter u: arc length for LINE,
 *    CIRCLE and POLYLINE, along-track distance for SINE (arc length of the
 *    sine is computed with fixed-panel Gauss-Legendre quadrature).
 *  - update(): nearest point in the window [s, s + W] (W = 3 L + distance
 *    moved since the previous call, at most one lap on closed paths), then
 *    the first outward crossing of the sphere |x - pos| = L after it.
 *  - The new state and the output are built in locals and copied out only on
 *    success, so a failing call leaves *g and *out untouched.
 */
#include <float.h>
#include <limits.h>
#include <stddef.h>

#include "qmpc_s32_guidance.h"

#define QMPC_S32_G_ZERO QMPC_S32_LIT(0.0)
#define QMPC_S32_G_ONE QMPC_S32_LIT(1.0)
#define QMPC_S32_G_HALF QMPC_S32_LIT(0.5)
#define QMPC_S32_G_TWO_PI (QMPC_S32_LIT(2.0) * QMPC_S32_PI)
#define QMPC_S32_G_MAX QMPC_S32_LIT(QMPC_S32_GUIDANCE_MAX_COORD)
#define QMPC_S32_G_MIN QMPC_S32_LIT(QMPC_S32_GUIDANCE_MIN_SIZE)
/* vehicle this close to the circle axis (relative to r): all points equidistant */
#define QMPC_S32_G_AXIS_EPS QMPC_S32_LIT(1.0e-9)
/* relative tolerance for "horizontal" sine direction */
#define QMPC_S32_G_HORIZ_EPS QMPC_S32_LIT(1.0e-6)
/* sine arc length: panels per quarter wavelength, 8-point Gauss-Legendre each */
#define QMPC_S32_G_ARC_PANELS 16
#define QMPC_S32_G_GOLDEN QMPC_S32_LIT(0.61803398874989484820)
/* machine epsilon of qmpc_s32_real */
#define QMPC_S32_G_EPS                                                                       \
    ((sizeof(qmpc_s32_real) == sizeof(float)) ? (qmpc_s32_real)FLT_EPSILON : (qmpc_s32_real)DBL_EPSILON)

/* ------------------------------------------------------------------------ */
/* small helpers                                                            */
/* ------------------------------------------------------------------------ */

static qmpc_s32_real r_max(qmpc_s32_real a, qmpc_s32_real b) { return a > b ? a : b; }
static qmpc_s32_real r_min(qmpc_s32_real a, qmpc_s32_real b) { return a < b ? a : b; }

static qmpc_s32_real r_clamp(qmpc_s32_real x, qmpc_s32_real lo, qmpc_s32_real hi)
{
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/* NaN test without == on reals (-Wfloat-equal clean) */
static int r_isnan(qmpc_s32_real x)
{
    return !QMPC_S32_ISFINITE(x) && !(x > QMPC_S32_LIT(0.0)) && !(x < QMPC_S32_LIT(0.0));
}

static qmpc_s32_real v_dot(const qmpc_s32_real a[3], const qmpc_s32_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static qmpc_s32_real v_dist2(const qmpc_s32_real a[3], const qmpc_s32_real b[3])
{
    qmpc_s32_real dx = a[0] - b[0];
    qmpc_s32_real dy = a[1] - b[1];
    qmpc_s32_real dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

static void v_copy(const qmpc_s32_real a[3], qmpc_s32_real out[3])
{
    out[0] = a[0];
    out[1] = a[1];
    out[2] = a[2];
}

static int v_finite(const qmpc_s32_real a[3])
{
    return QMPC_S32_ISFINITE(a[0]) && QMPC_S32_ISFINITE(a[1]) && QMPC_S32_ISFINITE(a[2]);
}

static int v_in_range(const qmpc_s32_real a[3])
{
    return QMPC_S32_FABS(a[0]) <= QMPC_S32_G_MAX && QMPC_S32_FABS(a[1]) <= QMPC_S32_G_MAX &&
           QMPC_S32_FABS(a[2]) <= QMPC_S32_G_MAX;
}

/* |a| without underflow/overflow of the squares */
static qmpc_s32_real v_norm_scaled(const qmpc_s32_real a[3])
{
    qmpc_s32_real m = r_max(QMPC_S32_FABS(a[0]), r_max(QMPC_S32_FABS(a[1]), QMPC_S32_FABS(a[2])));
    qmpc_s32_real x, y, z;
    if (!(m > QMPC_S32_G_ZERO)) {
        return QMPC_S32_G_ZERO;
    }
    x = a[0] / m;
    y = a[1] / m;
    z = a[2] / m;
    return m * QMPC_S32_SQRT(x * x + y * y + z * z);
}

/* ------------------------------------------------------------------------ */
/* path check                                                               */
/* ------------------------------------------------------------------------ */

static int check_point(const qmpc_s32_real a[3])
{
    if (!v_finite(a)) {
        return QMPC_S32_PATH_ERR_NONFINITE;
    }
    if (!v_in_range(a)) {
        return QMPC_S32_PATH_ERR_RANGE;
    }
    return QMPC_S32_OK;
}

/* positive size: NaN -> NONFINITE, <= 0 -> err_nonpos, +Inf -> ok if allow_inf */
static int check_size(qmpc_s32_real x, int allow_inf, int err_nonpos)
{
    if (r_isnan(x)) {
        return QMPC_S32_PATH_ERR_NONFINITE;
    }
    if (!(x > QMPC_S32_G_ZERO)) {
        return err_nonpos;
    }
    if (!QMPC_S32_ISFINITE(x)) {
        return allow_inf ? QMPC_S32_OK : QMPC_S32_PATH_ERR_NONFINITE;
    }
    if (x < QMPC_S32_G_MIN || x > QMPC_S32_G_MAX) {
        return QMPC_S32_PATH_ERR_RANGE;
    }
    return QMPC_S32_OK;
}

static int check_direction(const qmpc_s32_real d[3], int horizontal)
{
    int rc = check_point(d);
    if (rc != QMPC_S32_OK) {
        return rc;
    }
    if (horizontal) {
        qmpc_s32_real mh = r_max(QMPC_S32_FABS(d[0]), QMPC_S32_FABS(d[1]));
        if (!(mh > QMPC_S32_G_ZERO)) {
            return (QMPC_S32_FABS(d[2]) > QMPC_S32_G_ZERO) ? QMPC_S32_PATH_ERR_NOT_HORIZONTAL
                                                      : QMPC_S32_PATH_ERR_DIRECTION;
        }
        if (QMPC_S32_FABS(d[2]) > QMPC_S32_G_HORIZ_EPS * mh) {
            return QMPC_S32_PATH_ERR_NOT_HORIZONTAL;
        }
        return QMPC_S32_OK;
    }
    if (!(v_norm_scaled(d) > QMPC_S32_G_ZERO)) {
        return QMPC_S32_PATH_ERR_DIRECTION;
    }
    return QMPC_S32_OK;
}

static int seg_is_zero(const qmpc_s32_real a[3], const qmpc_s32_real b[3])
{
    /* exact equality: such a segment has zero length and is skipped */
    return !(a[0] < b[0] || a[0] > b[0] || a[1] < b[1] || a[1] > b[1] || a[2] < b[2] ||
             a[2] > b[2]);
}

static const qmpc_s32_real *poly_seg_end(const qmpc_s32_path_t *path, int i)
{
    return path->points[(i + 1 < path->count) ? i + 1 : 0];
}

static int check_polyline(const qmpc_s32_path_t *path)
{
    int i, nseg, nonzero = 0;
    qmpc_s32_real total = QMPC_S32_G_ZERO;
    if (path->count < 2) {
        return QMPC_S32_PATH_ERR_TOO_FEW_POINTS;
    }
    if (path->points == NULL) {
        return QMPC_S32_PATH_ERR_POINTS_NULL;
    }
    for (i = 0; i < path->count; ++i) {
        int rc = check_point(path->points[i]);
        if (rc != QMPC_S32_OK) {
            return rc;
        }
    }
    nseg = path->closed ? path->count : path->count - 1;
    for (i = 0; i < nseg; ++i) {
        const qmpc_s32_real *a = path->points[i];
        const qmpc_s32_real *b = poly_seg_end(path, i);
        qmpc_s32_real d[3];
        if (seg_is_zero(a, b)) {
            continue;
        }
        d[0] = b[0] - a[0];
        d[1] = b[1] - a[1];
        d[2] = b[2] - a[2];
        total += v_norm_scaled(d);
        ++nonzero;
    }
    if (nonzero == 0) {
        return QMPC_S32_PATH_ERR_TOO_FEW_POINTS;
    }
    if (total < QMPC_S32_G_MIN) {
        return QMPC_S32_PATH_ERR_RANGE;
    }
    return QMPC_S32_OK;
}

int qmpc_s32_path_check(const qmpc_s32_path_t *path)
{
    int rc;
    if (path == NULL) {
        return QMPC_S32_ERR_NULL;
    }
    switch (path->kind) {
    case QMPC_S32_PATH_LINE:
        if ((rc = check_point(path->origin)) != QMPC_S32_OK) {
            return rc;
        }
        if ((rc = check_direction(path->direction, 0)) != QMPC_S32_OK) {
            return rc;
        }
        return check_size(path->length, 1, QMPC_S32_PATH_ERR_LENGTH);
    case QMPC_S32_PATH_CIRCLE:
        if ((rc = check_point(path->origin)) != QMPC_S32_OK) {
            return rc;
        }
        return check_size(path->radius, 0, QMPC_S32_PATH_ERR_RADIUS);
    case QMPC_S32_PATH_SINE:
        if ((rc = check_point(path->origin)) != QMPC_S32_OK) {
            return rc;
        }
        if ((rc = check_direction(path->direction, 1)) != QMPC_S32_OK) {
            return rc;
        }
        if (!QMPC_S32_ISFINITE(path->amplitude)) {
            return QMPC_S32_PATH_ERR_NONFINITE;
        }
        if (QMPC_S32_FABS(path->amplitude) > QMPC_S32_G_MAX) {
            return QMPC_S32_PATH_ERR_RANGE;
        }
        if ((rc = check_size(path->wavelength, 0, QMPC_S32_PATH_ERR_WAVELENGTH)) != QMPC_S32_OK) {
            return rc;
        }
        if ((rc = check_size(path->length, 0, QMPC_S32_PATH_ERR_LENGTH)) != QMPC_S32_OK) {
            return rc;
        }
        if (QMPC_S32_FABS(path->amplitude) * QMPC_S32_G_TWO_PI >
            QMPC_S32_LIT(QMPC_S32_SINE_MAX_SLOPE) * path->wavelength) {
            return QMPC_S32_PATH_ERR_SLOPE;
        }
        return QMPC_S32_OK;
    case QMPC_S32_PATH_POLYLINE:
        return check_polyline(path);
    default:
        return QMPC_S32_PATH_ERR_KIND;
    }
}

const char *qmpc_s32_path_error_name(int code)
{
    switch (code) {
    case QMPC_S32_OK: return "OK";
    case QMPC_S32_ERR_NULL: return "ERR_NULL";
    case QMPC_S32_PATH_ERR_KIND: return "PATH_ERR_KIND";
    case QMPC_S32_PATH_ERR_NONFINITE: return "PATH_ERR_NONFINITE";
    case QMPC_S32_PATH_ERR_RANGE: return "PATH_ERR_RANGE";
    case QMPC_S32_PATH_ERR_DIRECTION: return "PATH_ERR_DIRECTION";
    case QMPC_S32_PATH_ERR_NOT_HORIZONTAL: return "PATH_ERR_NOT_HORIZONTAL";
    case QMPC_S32_PATH_ERR_LENGTH: return "PATH_ERR_LENGTH";
    case QMPC_S32_PATH_ERR_RADIUS: return "PATH_ERR_RADIUS";
    case QMPC_S32_PATH_ERR_WAVELENGTH: return "PATH_ERR_WAVELENGTH";
    case QMPC_S32_PATH_ERR_SLOPE: return "PATH_ERR_SLOPE";
    case QMPC_S32_PATH_ERR_POINTS_NULL: return "PATH_ERR_POINTS_NULL";
    case QMPC_S32_PATH_ERR_TOO_FEW_POINTS: return "PATH_ERR_TOO_FEW_POINTS";
    case QMPC_S32_GUIDANCE_ERR_POSITION: return "GUIDANCE_ERR_POSITION";
    case QMPC_S32_GUIDANCE_ERR_LOOKAHEAD: return "GUIDANCE_ERR_LOOKAHEAD";
    case QMPC_S32_GUIDANCE_ERR_STATE: return "GUIDANCE_ERR_STATE";
    case QMPC_S32_GUIDANCE_ERR_NUMERIC: return "GUIDANCE_ERR_NUMERIC";
    default: return "UNKNOWN";
    }
}

/* ------------------------------------------------------------------------ */
/* normalised view of a checked path                                        */
/* ------------------------------------------------------------------------ */

typedef struct {
    const qmpc_s32_path_t *path;
    int kind;
    int closed;
    int infinite;         /* LINE with length +INF */
    qmpc_s32_real total;    /* parameter domain length (open) or period (closed); 0 if infinite */
    qmpc_s32_real o[3];
    qmpc_s32_real d[3];     /* unit direction (LINE, SINE) */
    qmpc_s32_real lat[3];   /* SINE lateral unit vector z x d */
    qmpc_s32_real r;        /* CIRCLE radius */
    int cw;
    qmpc_s32_real amp, lambda, k, slope;
    int nseg;             /* POLYLINE segment count (incl. closing one) */
} qmpc_s32_gview_t;

static qmpc_s32_real poly_seg(const qmpc_s32_gview_t *v, int i, const qmpc_s32_real **a,
                            const qmpc_s32_real **b)
{
    qmpc_s32_real d[3];
    *a = v->path->points[i];
    *b = poly_seg_end(v->path, i);
    if (seg_is_zero(*a, *b)) {
        return QMPC_S32_G_ZERO;
    }
    d[0] = (*b)[0] - (*a)[0];
    d[1] = (*b)[1] - (*a)[1];
    d[2] = (*b)[2] - (*a)[2];
    return v_norm_scaled(d);
}

static void make_view(const qmpc_s32_path_t *p, qmpc_s32_gview_t *v)
{
    int i;
    v->path = p;
    v->kind = p->kind;
    v->closed = 0;
    v->infinite = 0;
    v->total = QMPC_S32_G_ZERO;
    v_copy(p->origin, v->o);
    for (i = 0; i < 3; ++i) {
        v->d[i] = QMPC_S32_G_ZERO;
        v->lat[i] = QMPC_S32_G_ZERO;
    }
    v->r = QMPC_S32_G_ZERO;
    v->cw = 0;
    v->amp = QMPC_S32_G_ZERO;
    v->lambda = QMPC_S32_G_ONE;
    v->k = QMPC_S32_G_ZERO;
    v->slope = QMPC_S32_G_ZERO;
    v->nseg = 0;
    switch (p->kind) {
    case QMPC_S32_PATH_LINE: {
        qmpc_s32_real n = v_norm_scaled(p->direction);
        for (i = 0; i < 3; ++i) {
            v->d[i] = p->direction[i] / n;
        }
        v->infinite = !QMPC_S32_ISFINITE(p->length);
        v->total = v->infinite ? QMPC_S32_G_ZERO : p->length;
        break;
    }
    case QMPC_S32_PATH_CIRCLE:
        v->r = p->radius;
        v->cw = p->clockwise != 0;
        v->closed = 1;
        v->total = QMPC_S32_G_TWO_PI * p->radius;
        break;
    case QMPC_S32_PATH_SINE: {
        qmpc_s32_real h[3];
        qmpc_s32_real n;
        h[0] = p->direction[0];
        h[1] = p->direction[1];
        h[2] = QMPC_S32_G_ZERO;
        n = v_norm_scaled(h);
        v->d[0] = h[0] / n;
        v->d[1] = h[1] / n;
        v->lat[0] = -v->d[1];
        v->lat[1] = v->d[0];
        v->amp = p->amplitude;
        v->lambda = p->wavelength;
        v->k = QMPC_S32_G_TWO_PI / p->wavelength;
        v->slope = QMPC_S32_FABS(p->amplitude) * v->k;
        v->total = p->length;
        break;
    }
    default: { /* POLYLINE */
        const qmpc_s32_real *a;
        const qmpc_s32_real *b;
        v->closed = p->closed != 0;
        v->nseg = v->closed ? p->count : p->count - 1;
        for (i = 0; i < v->nseg; ++i) {
            v->total += poly_seg(v, i, &a, &b);
        }
        break;
    }
    }
}

/* ------------------------------------------------------------------------ */
/* LINE                                                                     */
/* ------------------------------------------------------------------------ */

static qmpc_s32_real line_along(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3])
{
    qmpc_s32_real w[3];
    w[0] = p[0] - v->o[0];
    w[1] = p[1] - v->o[1];
    w[2] = p[2] - v->o[2];
    return v_dot(w, v->d);
}

static void line_point(const qmpc_s32_gview_t *v, qmpc_s32_real u, qmpc_s32_real out[3])
{
    out[0] = v->o[0] + u * v->d[0];
    out[1] = v->o[1] + u * v->d[1];
    out[2] = v->o[2] + u * v->d[2];
}

static int line_exit(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real L,
                     qmpc_s32_real u0, qmpc_s32_real *u_exit)
{
    qmpc_s32_real xa = line_along(v, p);
    qmpc_s32_real foot[3];
    qmpc_s32_real disc, u;
    line_point(v, xa, foot);
    disc = L * L - v_dist2(foot, p);
    if (disc < QMPC_S32_G_ZERO) {
        disc = QMPC_S32_G_ZERO;
    }
    u = r_max(xa + QMPC_S32_SQRT(disc), u0);
    if (!v->infinite && u > v->total) {
        return 0;
    }
    *u_exit = u;
    return 1;
}

/* ------------------------------------------------------------------------ */
/* CIRCLE (parameter = arc length in the direction of travel from angle 0)  */
/* ------------------------------------------------------------------------ */

static void circle_point(const qmpc_s32_gview_t *v, qmpc_s32_real u, qmpc_s32_real out[3])
{
    qmpc_s32_real th = u / v->r;
    if (v->cw) {
        th = -th;
    }
    out[0] = v->o[0] + v->r * QMPC_S32_COS(th);
    out[1] = v->o[1] + v->r * QMPC_S32_SIN(th);
    out[2] = v->o[2];
}

/* horizontal distance to the axis, travel angle of the vehicle in [0, 2 pi), height */
static void circle_polar(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real *rho,
                         qmpc_s32_real *phi, qmpc_s32_real *dz)
{
    qmpc_s32_real dx = p[0] - v->o[0];
    qmpc_s32_real dy = p[1] - v->o[1];
    qmpc_s32_real a = QMPC_S32_ATAN2(dy, dx);
    if (v->cw) {
        a = -a;
    }
    if (a < QMPC_S32_G_ZERO) {
        a += QMPC_S32_G_TWO_PI;
    }
    if (a >= QMPC_S32_G_TWO_PI) {
        a -= QMPC_S32_G_TWO_PI;
    }
    *rho = QMPC_S32_SQRT(dx * dx + dy * dy);
    *phi = a;
    *dz = p[2] - v->o[2];
}

/* wrap to [-pi, pi) */
static qmpc_s32_real wrap_pi(qmpc_s32_real x)
{
    qmpc_s32_real y = QMPC_S32_FMOD(x + QMPC_S32_PI, QMPC_S32_G_TWO_PI);
    if (y < QMPC_S32_G_ZERO) {
        y += QMPC_S32_G_TWO_PI;
    }
    return y - QMPC_S32_PI;
}

static qmpc_s32_real circle_nearest(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3],
                                  qmpc_s32_real a, qmpc_s32_real b)
{
    qmpc_s32_real rho, phi, dz, s1, pa[3], pb[3];
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_S32_G_AXIS_EPS * v->r) {
        return a; /* on the axis: every point is nearest; do not advance */
    }
    s1 = v->r * phi;
    if (s1 < a) {
        s1 += v->total;
    }
    if (s1 <= b) {
        return s1;
    }
    circle_point(v, a, pa);
    circle_point(v, b, pb);
    return (v_dist2(pb, p) < v_dist2(pa, p)) ? b : a;
}

static int circle_exit(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real L,
                       qmpc_s32_real u0, qmpc_s32_real *u_exit)
{
    qmpc_s32_real rho, phi, dz, c0, alpha, delta, dphi;
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_S32_G_AXIS_EPS * v->r) {
        return 0; /* constant distance <= L: whole circle inside */
    }
    c0 = (rho * rho + v->r * v->r + dz * dz - L * L) / (QMPC_S32_LIT(2.0) * v->r * rho);
    if (c0 <= -QMPC_S32_G_ONE) {
        return 0;
    }
    if (c0 > QMPC_S32_G_ONE) {
        c0 = QMPC_S32_G_ONE;
    }
    alpha = QMPC_S32_ATAN2(QMPC_S32_SQRT(r_max(QMPC_S32_G_ZERO, QMPC_S32_G_ONE - c0 * c0)), c0);
    delta = wrap_pi(u0 / v->r - phi);
    dphi = alpha - delta;
    if (dphi < QMPC_S32_G_ZERO) {
        dphi = QMPC_S32_G_ZERO;
    }
    *u_exit = u0 + v->r * dphi;
    return 1;
}

static qmpc_s32_real circle_farthest(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3],
                                   qmpc_s32_real u0)
{
    qmpc_s32_real rho, phi, dz, dphi;
    circle_polar(v, p, &rho, &phi, &dz);
    if (rho <= QMPC_S32_G_AXIS_EPS * v->r) {
        return u0;
    }
    dphi = QMPC_S32_PI - wrap_pi(u0 / v->r - phi);
    if (dphi >= QMPC_S32_G_TWO_PI) {
        dphi -= QMPC_S32_G_TWO_PI;
    }
    if (dphi < QMPC_S32_G_ZERO) {
        dphi = QMPC_S32_G_ZERO;
    }
    return u0 + v->r * dphi;
}

/* ------------------------------------------------------------------------ */
/* SINE (parameter u = along-track distance)                                */
/* ------------------------------------------------------------------------ */

static qmpc_s32_real sine_lat(const qmpc_s32_gview_t *v, qmpc_s32_real u)
{
    /* reduce before scaling so large u keeps full phase accuracy */
    qmpc_s32_real ph = QMPC_S32_G_TWO_PI * (QMPC_S32_FMOD(u, v->lambda) / v->lambda);
    return v->amp * QMPC_S32_SIN(ph);
}

static void sine_point(const qmpc_s32_gview_t *v, qmpc_s32_real u, qmpc_s32_real out[3])
{
    qmpc_s32_real y = sine_lat(v, u);
    out[0] = v->o[0] + u * v->d[0] + y * v->lat[0];
    out[1] = v->o[1] + u * v->d[1] + y * v->lat[1];
    out[2] = v->o[2];
}

/* vehicle in the (along, lateral, up) frame of the sine */
static void sine_frame(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real q[3])
{
    qmpc_s32_real w[3];
    w[0] = p[0] - v->o[0];
    w[1] = p[1] - v->o[1];
    w[2] = p[2] - v->o[2];
    q[0] = v_dot(w, v->d);
    q[1] = v_dot(w, v->lat);
    q[2] = w[2];
}

/* squared distance vehicle -> c(u) */
static qmpc_s32_real sine_f(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real u)
{
    qmpc_s32_real da = q[0] - u;
    qmpc_s32_real dl = q[1] - sine_lat(v, u);
    return da * da + dl * dl + q[2] * q[2];
}

/* half derivative of sine_f: (u - q_a) - (q_l - A sin ph) A k cos ph */
static qmpc_s32_real sine_df(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real u)
{
    qmpc_s32_real ph = QMPC_S32_G_TWO_PI * (QMPC_S32_FMOD(u, v->lambda) / v->lambda);
    qmpc_s32_real dl = q[1] - v->amp * QMPC_S32_SIN(ph);
    return (u - q[0]) - dl * v->amp * v->k * QMPC_S32_COS(ph);
}

static int sine_sample_count(qmpc_s32_real span, qmpc_s32_real h0, int nmin)
{
    qmpc_s32_real n = QMPC_S32_FLOOR(span / h0) + QMPC_S32_G_ONE;
    if (!(n >= (qmpc_s32_real)nmin)) {
        return nmin;
    }
    if (n > (qmpc_s32_real)QMPC_S32_SINE_MAX_SAMPLES) {
        return QMPC_S32_SINE_MAX_SAMPLES;
    }
    return (int)n;
}

/* golden-section minimisation of sign * sine_f on [lo, hi] (sign = +1 min, -1 max),
 * fixed iterations; returns the abscissa, *fout = sine_f there */
static qmpc_s32_real sine_golden(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real lo,
                               qmpc_s32_real hi, qmpc_s32_real sign, qmpc_s32_real *fout)
{
    qmpc_s32_real x1 = hi - QMPC_S32_G_GOLDEN * (hi - lo);
    qmpc_s32_real x2 = lo + QMPC_S32_G_GOLDEN * (hi - lo);
    qmpc_s32_real f1 = sign * sine_f(v, q, x1);
    qmpc_s32_real f2 = sign * sine_f(v, q, x2);
    int it;
    for (it = 0; it < QMPC_S32_SINE_ITERS; ++it) {
        if (f1 <= f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - QMPC_S32_G_GOLDEN * (hi - lo);
            f1 = sign * sine_f(v, q, x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + QMPC_S32_G_GOLDEN * (hi - lo);
            f2 = sign * sine_f(v, q, x2);
        }
    }
    if (f1 <= f2) {
        *fout = sign * f1;
        return x1;
    }
    *fout = sign * f2;
    return x2;
}

static void consider(qmpc_s32_real u, qmpc_s32_real f, qmpc_s32_real *bu, qmpc_s32_real *bf)
{
    if (f < *bf || (!(f > *bf) && u < *bu)) {
        *bu = u;
        *bf = f;
    }
}

/*
 * Nearest point on [a, b] (0 <= a <= b <= length). Interior minima satisfy
 * |u - q_a| <= min(sqrt(f(clamp(q_a))), |A| k (|q_l| + |A|)), so only that
 * interval is sampled (step lambda/64, at most QMPC_S32_SINE_MAX_SAMPLES);
 * the QMPC_S32_SINE_MAX_REFINE lowest sampled local minima within the sampling
 * error bound of the best are refined by bisection on f' = 0 over +-1 step
 * (golden section on f if f' does not change sign there); a, b and the
 * clamped foot point are candidates too.
 */
static qmpc_s32_real sine_nearest(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real a,
                                qmpc_s32_real b)
{
    qmpc_s32_real uc = r_clamp(q[0], a, b);
    qmpc_s32_real bu = uc;
    qmpc_s32_real bf = sine_f(v, q, uc);
    qmpc_s32_real r1, r2, rad, lo, hi;
    consider(a, sine_f(v, q, a), &bu, &bf);
    consider(b, sine_f(v, q, b), &bu, &bf);
    r1 = QMPC_S32_SQRT(sine_f(v, q, uc));
    r2 = v->slope * (QMPC_S32_FABS(q[1]) + QMPC_S32_FABS(v->amp));
    rad = r_min(r1, r2);
    lo = r_max(a, q[0] - rad);
    hi = r_min(b, q[0] + rad);
    if (hi > lo) {
        qmpc_s32_real cf[QMPC_S32_SINE_MAX_REFINE];
        int cj[QMPC_S32_SINE_MAX_REFINE];
        int nc = 0, n, j, m;
        qmpc_s32_real h, fprev, fcur, fnext, margin;
        n = sine_sample_count(hi - lo, v->lambda / QMPC_S32_LIT(QMPC_S32_SINE_SAMPLES_PER_WAVE), 2);
        h = (hi - lo) / (qmpc_s32_real)n;
        fprev = QMPC_S32_G_ZERO;
        fcur = sine_f(v, q, lo);
        for (j = 0; j <= n; ++j) {
            int is_min;
            fnext = (j < n) ? sine_f(v, q, (j + 1 == n) ? hi : lo + (qmpc_s32_real)(j + 1) * h)
                            : QMPC_S32_G_ZERO;
            is_min = (j == 0 || fcur <= fprev) && (j == n || fcur <= fnext);
            if (is_min && (nc < QMPC_S32_SINE_MAX_REFINE || fcur < cf[nc - 1])) {
                /* insertion into the sorted list of the lowest local minima */
                int pos = (nc < QMPC_S32_SINE_MAX_REFINE) ? nc : QMPC_S32_SINE_MAX_REFINE - 1;
                while (pos > 0 && cf[pos - 1] > fcur) {
                    cf[pos] = cf[pos - 1];
                    cj[pos] = cj[pos - 1];
                    --pos;
                }
                cf[pos] = fcur;
                cj[pos] = j;
                if (nc < QMPC_S32_SINE_MAX_REFINE) {
                    ++nc;
                }
            }
            fprev = fcur;
            fcur = fnext;
        }
        /* sampled value of a true minimum exceeds it by at most max|f''|/2 (h/2)^2;
         * margin uses 4x that */
        margin = (QMPC_S32_G_ONE + v->slope * v->slope +
                  (QMPC_S32_FABS(q[1]) + QMPC_S32_FABS(v->amp)) * QMPC_S32_FABS(v->amp) * v->k * v->k) *
                 h * h;
        for (m = 0; m < nc; ++m) {
            qmpc_s32_real ul, ur, ug, fg, uj;
            if (cf[m] > cf[0] + margin) {
                break;
            }
            uj = (cj[m] == n) ? hi : lo + (qmpc_s32_real)cj[m] * h;
            consider(uj, cf[m], &bu, &bf);
            ul = r_max(lo, uj - h);
            ur = r_min(hi, uj + h);
            if (sine_df(v, q, ul) < QMPC_S32_G_ZERO && sine_df(v, q, ur) > QMPC_S32_G_ZERO) {
                /* bracketed stationary point: bisection on f' is accurate to
                 * rounding (minimising f itself only resolves sqrt(eps)) */
                int it;
                for (it = 0; it < QMPC_S32_SINE_ITERS; ++it) {
                    qmpc_s32_real mid = QMPC_S32_G_HALF * (ul + ur);
                    if (sine_df(v, q, mid) > QMPC_S32_G_ZERO) {
                        ur = mid;
                    } else {
                        ul = mid;
                    }
                }
                ug = QMPC_S32_G_HALF * (ul + ur);
                fg = sine_f(v, q, ug);
            } else {
                ug = sine_golden(v, q, ul, ur, QMPC_S32_G_ONE, &fg);
            }
            consider(ug, fg, &bu, &bf);
        }
    }
    return bu;
}

/* bisection of the crossing f = L^2 in [lo, hi] with f(lo) <= L^2 < f(hi) */
static qmpc_s32_real sine_bisect(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real L2,
                               qmpc_s32_real lo, qmpc_s32_real hi)
{
    int it;
    for (it = 0; it < QMPC_S32_SINE_ITERS; ++it) {
        qmpc_s32_real mid = QMPC_S32_G_HALF * (lo + hi);
        if (sine_f(v, q, mid) > L2) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return QMPC_S32_G_HALF * (lo + hi);
}

/*
 * First outward crossing after u0 (f(u0) <= L^2): the path is outside the
 * sphere for u > q_a + L, so [u0, min(length, q_a + 1.01 L)] is sampled with
 * step h = min(lambda/64, L/8) (at most QMPC_S32_SINE_MAX_SAMPLES) and the first
 * bracket is bisected QMPC_S32_SINE_ITERS times. Between two inside samples the
 * distance is at most (d0 + d1 + V h) / 2 with V = max |c'| = sqrt(1 + slope^2);
 * when that bound reaches L, the step is searched for a brief excursion with
 * a golden-section maximisation (at most QMPC_S32_SINE_MAX_REFINE per call).
 * Returns 0 when the path ends inside the sphere.
 */
static int sine_exit(const qmpc_s32_gview_t *v, const qmpc_s32_real q[3], qmpc_s32_real L,
                     qmpc_s32_real u0, qmpc_s32_real *u_exit)
{
    qmpc_s32_real L2 = L * L;
    qmpc_s32_real hi = q[0] + QMPC_S32_LIT(1.01) * L;
    qmpc_s32_real speed = QMPC_S32_SQRT(QMPC_S32_G_ONE + v->slope * v->slope);
    int path_end = 0;
    int n, j, nref = 0;
    qmpc_s32_real h, ulo, dlo;
    if (hi >= v->total) {
        hi = v->total;
        path_end = 1;
    }
    if (!(hi > u0)) {
        if (path_end) {
            return 0;
        }
        *u_exit = u0;
        return 1;
    }
    n = sine_sample_count(hi - u0,
                          r_min(v->lambda / QMPC_S32_LIT(QMPC_S32_SINE_SAMPLES_PER_WAVE),
                                L * QMPC_S32_LIT(0.125)),
                          1);
    h = (hi - u0) / (qmpc_s32_real)n;
    ulo = u0;
    dlo = QMPC_S32_SQRT(sine_f(v, q, u0));
    for (j = 1; j <= n; ++j) {
        qmpc_s32_real uj = (j == n) ? hi : u0 + (qmpc_s32_real)j * h;
        qmpc_s32_real fj = sine_f(v, q, uj);
        qmpc_s32_real dj;
        if (fj > L2) {
            *u_exit = sine_bisect(v, q, L2, ulo, uj);
            return 1;
        }
        dj = QMPC_S32_SQRT(fj);
        if (nref < QMPC_S32_SINE_MAX_REFINE && QMPC_S32_G_HALF * (dlo + dj + speed * (uj - ulo)) > L) {
            qmpc_s32_real fm;
            qmpc_s32_real um = sine_golden(v, q, ulo, uj, -QMPC_S32_G_ONE, &fm);
            ++nref;
            if (fm > L2) {
                *u_exit = sine_bisect(v, q, L2, ulo, um);
                return 1;
            }
        }
        ulo = uj;
        dlo = dj;
    }
    if (path_end) {
        return 0;
    }
    *u_exit = hi; /* unreachable in exact arithmetic: f(q_a + 1.01 L) > L^2 */
    return 1;
}

static qmpc_s32_real sine_g(const qmpc_s32_gview_t *v, qmpc_s32_real t)
{
    qmpc_s32_real c = v->slope * QMPC_S32_COS(v->k * t);
    return QMPC_S32_SQRT(QMPC_S32_G_ONE + c * c);
}

/* 8-point Gauss-Legendre of the arc-length integrand on [lo, hi] */
static qmpc_s32_real sine_gl(const qmpc_s32_gview_t *v, qmpc_s32_real lo, qmpc_s32_real hi)
{
    static const qmpc_s32_real x[4] = {
        QMPC_S32_LIT(0.18343464249564980), QMPC_S32_LIT(0.52553240991632899),
        QMPC_S32_LIT(0.79666647741362674), QMPC_S32_LIT(0.96028985649753623)};
    static const qmpc_s32_real w[4] = {
        QMPC_S32_LIT(0.36268378337836198), QMPC_S32_LIT(0.31370664587788727),
        QMPC_S32_LIT(0.22238103445337448), QMPC_S32_LIT(0.10122853629037626)};
    qmpc_s32_real half = QMPC_S32_G_HALF * (hi - lo);
    qmpc_s32_real mid = QMPC_S32_G_HALF * (hi + lo);
    qmpc_s32_real acc = QMPC_S32_G_ZERO;
    int i;
    for (i = 0; i < 4; ++i) {
        acc += w[i] * (sine_g(v, mid - half * x[i]) + sine_g(v, mid + half * x[i]));
    }
    return half * acc;
}

/* integral of the arc-length integrand over [0, r], 0 <= r <= lambda/4 */
static qmpc_s32_real sine_quarter(const qmpc_s32_gview_t *v, qmpc_s32_real r)
{
    qmpc_s32_real q = QMPC_S32_LIT(0.25) * v->lambda;
    qmpc_s32_real w = q / (qmpc_s32_real)QMPC_S32_G_ARC_PANELS;
    qmpc_s32_real nf = QMPC_S32_FLOOR(r / w);
    qmpc_s32_real acc = QMPC_S32_G_ZERO;
    int full, j;
    if (!(nf > QMPC_S32_G_ZERO)) {
        nf = QMPC_S32_G_ZERO;
    }
    if (nf > (qmpc_s32_real)QMPC_S32_G_ARC_PANELS) {
        nf = (qmpc_s32_real)QMPC_S32_G_ARC_PANELS;
    }
    full = (int)nf;
    for (j = 0; j < full; ++j) {
        acc += sine_gl(v, (qmpc_s32_real)j * w, (qmpc_s32_real)(j + 1) * w);
    }
    if (full < QMPC_S32_G_ARC_PANELS && r > (qmpc_s32_real)full * w) {
        acc += sine_gl(v, (qmpc_s32_real)full * w, r);
    }
    return acc;
}

/* arc length from u = 0 to u (quarter-wave symmetry of the integrand) */
static qmpc_s32_real sine_arc(const qmpc_s32_gview_t *v, qmpc_s32_real u)
{
    qmpc_s32_real q = QMPC_S32_LIT(0.25) * v->lambda;
    qmpc_s32_real r, m, sq, part;
    if (!(u > QMPC_S32_G_ZERO)) {
        return QMPC_S32_G_ZERO;
    }
    r = QMPC_S32_FMOD(u, q);
    m = QMPC_S32_FLOOR((u - r) / q + QMPC_S32_G_HALF);
    sq = sine_quarter(v, q);
    if (QMPC_S32_FMOD(m, QMPC_S32_LIT(2.0)) < QMPC_S32_G_HALF) {
        part = sine_quarter(v, r);
    } else {
        part = sq - sine_quarter(v, q - r);
    }
    return m * sq + part;
}

/* ------------------------------------------------------------------------ */
/* POLYLINE (parameter = arc length, zero-length segments skipped)          */
/* ------------------------------------------------------------------------ */

static void poly_point(const qmpc_s32_gview_t *v, qmpc_s32_real u, qmpc_s32_real out[3], int *seg)
{
    qmpc_s32_real cum = QMPC_S32_G_ZERO;
    int i, last = 0;
    const qmpc_s32_real *a;
    const qmpc_s32_real *b;
    const qmpc_s32_real *end = v->path->points[0];
    if (v->closed && u >= v->total) {
        u -= v->total;
    }
    for (i = 0; i < v->nseg; ++i) {
        qmpc_s32_real len = poly_seg(v, i, &a, &b);
        qmpc_s32_real t;
        if (!(len > QMPC_S32_G_ZERO)) {
            continue;
        }
        if (u <= cum + len) {
            t = r_clamp(u - cum, QMPC_S32_G_ZERO, len) / len;
            out[0] = a[0] + t * (b[0] - a[0]);
            out[1] = a[1] + t * (b[1] - a[1]);
            out[2] = a[2] + t * (b[2] - a[2]);
            *seg = i;
            return;
        }
        cum += len;
        last = i;
        end = b;
    }
    v_copy(end, out);
    *seg = last;
}

/* nearest point with parameter in [a, b] (0 <= a <= b <= total) */
static void poly_nearest_range(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real a,
                               qmpc_s32_real b, qmpc_s32_real *bu, qmpc_s32_real *bd2)
{
    qmpc_s32_real cum = QMPC_S32_G_ZERO;
    int i, found = 0;
    const qmpc_s32_real *pa;
    const qmpc_s32_real *pb;
    *bu = a;
    *bd2 = QMPC_S32_G_ZERO;
    for (i = 0; i < v->nseg; ++i) {
        qmpc_s32_real len = poly_seg(v, i, &pa, &pb);
        qmpc_s32_real c0, c1, t, d[3], x[3], w[3], d2;
        if (!(len > QMPC_S32_G_ZERO)) {
            continue;
        }
        c0 = cum;
        c1 = cum + len;
        cum = c1;
        if (c1 < a) {
            continue;
        }
        if (c0 > b) {
            break;
        }
        d[0] = (pb[0] - pa[0]) / len;
        d[1] = (pb[1] - pa[1]) / len;
        d[2] = (pb[2] - pa[2]) / len;
        w[0] = p[0] - pa[0];
        w[1] = p[1] - pa[1];
        w[2] = p[2] - pa[2];
        t = r_clamp(v_dot(w, d), r_max(a - c0, QMPC_S32_G_ZERO), r_min(b - c0, len));
        x[0] = pa[0] + t * d[0];
        x[1] = pa[1] + t * d[1];
        x[2] = pa[2] + t * d[2];
        d2 = v_dist2(x, p);
        if (!found || d2 < *bd2) {
            found = 1;
            *bd2 = d2;
            *bu = r_clamp(c0 + t, a, b);
        }
    }
    if (!found) {
        qmpc_s32_real x[3];
        int seg;
        poly_point(v, a, x, &seg);
        *bd2 = v_dist2(x, p);
    }
}

static qmpc_s32_real poly_nearest(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real a,
                                qmpc_s32_real b)
{
    qmpc_s32_real u1, d1, u2, d2;
    if (!v->closed || b <= v->total) {
        poly_nearest_range(v, p, a, r_min(b, v->total), &u1, &d1);
        return u1;
    }
    poly_nearest_range(v, p, a, v->total, &u1, &d1);
    poly_nearest_range(v, p, QMPC_S32_G_ZERO, b - v->total, &u2, &d2);
    return (d2 < d1) ? u2 + v->total : u1;
}

/*
 * Larger root of |a + t d - p| = L on one segment (the only outward crossing,
 * the squared distance being convex along the segment).
 */
static qmpc_s32_real seg_exit_t(const qmpc_s32_real a[3], const qmpc_s32_real b[3], qmpc_s32_real len,
                              const qmpc_s32_real p[3], qmpc_s32_real L)
{
    qmpc_s32_real d[3], w[3], bq, cq, disc, sq;
    d[0] = (b[0] - a[0]) / len;
    d[1] = (b[1] - a[1]) / len;
    d[2] = (b[2] - a[2]) / len;
    w[0] = a[0] - p[0];
    w[1] = a[1] - p[1];
    w[2] = a[2] - p[2];
    bq = v_dot(d, w);
    cq = v_dot(w, w) - L * L;
    disc = bq * bq - cq;
    if (disc < QMPC_S32_G_ZERO) {
        disc = QMPC_S32_G_ZERO;
    }
    sq = QMPC_S32_SQRT(disc);
    if (bq <= QMPC_S32_G_ZERO) {
        return sq - bq;
    }
    return -cq / (bq + sq);
}

/*
 * Walk forward from u0 (inside the sphere). Each segment starts inside, so the
 * first segment whose exit root lies before its end holds the crossing.
 * Closed paths: second pass over [0, u0] of the next lap. 0 = none found.
 */
static int poly_exit(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real L,
                     qmpc_s32_real u0, qmpc_s32_real *u_exit)
{
    int pass, i;
    int npass = v->closed ? 2 : 1;
    for (pass = 0; pass < npass; ++pass) {
        qmpc_s32_real cum = QMPC_S32_G_ZERO;
        for (i = 0; i < v->nseg; ++i) {
            const qmpc_s32_real *a;
            const qmpc_s32_real *b;
            qmpc_s32_real len = poly_seg(v, i, &a, &b);
            qmpc_s32_real c0, t0, t1, tp;
            if (!(len > QMPC_S32_G_ZERO)) {
                continue;
            }
            c0 = cum;
            cum += len;
            if (pass == 0) {
                if (cum < u0) {
                    continue;
                }
                t0 = r_max(u0 - c0, QMPC_S32_G_ZERO);
                t1 = len;
            } else {
                if (c0 > u0) {
                    break;
                }
                t0 = QMPC_S32_G_ZERO;
                t1 = r_min(len, u0 - c0);
            }
            tp = seg_exit_t(a, b, len, p, L);
            if (tp <= t1) {
                *u_exit = (pass == 1 ? v->total : QMPC_S32_G_ZERO) + c0 + r_max(tp, t0);
                return 1;
            }
        }
    }
    return 0;
}

/* first farthest point in the lap ahead of u0 (vertices and u0 are candidates) */
static qmpc_s32_real poly_farthest(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real u0)
{
    qmpc_s32_real x[3];
    qmpc_s32_real bu = u0, bd2;
    int seg, pass, i;
    poly_point(v, u0, x, &seg);
    bd2 = v_dist2(x, p);
    for (pass = 0; pass < 2; ++pass) {
        qmpc_s32_real cum = QMPC_S32_G_ZERO;
        for (i = 0; i < v->nseg; ++i) {
            const qmpc_s32_real *a;
            const qmpc_s32_real *b;
            qmpc_s32_real len = poly_seg(v, i, &a, &b);
            qmpc_s32_real d2;
            if (!(len > QMPC_S32_G_ZERO)) {
                continue;
            }
            cum += len;
            if (pass == 0 && !(cum > u0)) {
                continue;
            }
            if (pass == 1 && cum > u0) {
                break;
            }
            d2 = v_dist2(b, p);
            if (d2 > bd2) {
                bd2 = d2;
                bu = (pass == 1 ? v->total : QMPC_S32_G_ZERO) + cum;
            }
        }
    }
    return bu;
}

/* ------------------------------------------------------------------------ */
/* kind dispatch                                                            */
/* ------------------------------------------------------------------------ */

static void path_point(const qmpc_s32_gview_t *v, qmpc_s32_real u, qmpc_s32_real out[3], int *seg)
{
    *seg = -1;
    switch (v->kind) {
    case QMPC_S32_PATH_LINE: line_point(v, u, out); break;
    case QMPC_S32_PATH_CIRCLE: circle_point(v, u, out); break;
    case QMPC_S32_PATH_SINE: sine_point(v, u, out); break;
    default: poly_point(v, u, out, seg); break;
    }
}

static void path_end_point(const qmpc_s32_gview_t *v, qmpc_s32_real out[3])
{
    int seg;
    path_point(v, v->total, out, &seg);
}

/* nearest point with parameter in [a, b] */
static qmpc_s32_real path_nearest(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real a,
                                qmpc_s32_real b)
{
    switch (v->kind) {
    case QMPC_S32_PATH_LINE: return r_clamp(line_along(v, p), a, b);
    case QMPC_S32_PATH_CIRCLE: return circle_nearest(v, p, a, b);
    case QMPC_S32_PATH_SINE: {
        qmpc_s32_real q[3];
        sine_frame(v, p, q);
        return sine_nearest(v, q, a, b);
    }
    default: return poly_nearest(v, p, a, b);
    }
}

static int path_exit(const qmpc_s32_gview_t *v, const qmpc_s32_real p[3], qmpc_s32_real L,
                     qmpc_s32_real u0, qmpc_s32_real *u_exit)
{
    switch (v->kind) {
    case QMPC_S32_PATH_LINE: return line_exit(v, p, L, u0, u_exit);
    case QMPC_S32_PATH_CIRCLE: return circle_exit(v, p, L, u0, u_exit);
    case QMPC_S32_PATH_SINE: {
        qmpc_s32_real q[3];
        sine_frame(v, p, q);
        return sine_exit(v, q, L, u0, u_exit);
    }
    default: return poly_exit(v, p, L, u0, u_exit);
    }
}

static qmpc_s32_real path_arc(const qmpc_s32_gview_t *v, qmpc_s32_real u)
{
    return (v->kind == QMPC_S32_PATH_SINE) ? sine_arc(v, u) : u;
}

/* ------------------------------------------------------------------------ */
/* guidance                                                                 */
/* ------------------------------------------------------------------------ */

/* open finite path: a projection within 64 ulps of the end counts as the end */
static qmpc_s32_real snap_end(const qmpc_s32_gview_t *v, qmpc_s32_real u)
{
    if (!v->closed && !v->infinite &&
        v->total - u <= QMPC_S32_LIT(64.0) * QMPC_S32_G_EPS * r_max(QMPC_S32_G_ONE, v->total)) {
        return v->total;
    }
    return u;
}

static int check_position(const qmpc_s32_real pos[3])
{
    if (!v_finite(pos) || !v_in_range(pos)) {
        return QMPC_S32_GUIDANCE_ERR_POSITION;
    }
    return QMPC_S32_OK;
}

static int state_ok(const qmpc_s32_guidance_t *g, const qmpc_s32_gview_t *v)
{
    if (g->magic != QMPC_S32_GUIDANCE_MAGIC || g->kind != v->kind) {
        return 0;
    }
    if (!QMPC_S32_ISFINITE(g->s) || g->s < QMPC_S32_G_ZERO || !QMPC_S32_ISFINITE(g->progress) ||
        g->progress < QMPC_S32_G_ZERO || !v_finite(g->last_pos) || g->lap < 0 ||
        (g->done != 0 && g->done != 1)) {
        return 0;
    }
    if (v->closed) {
        return g->s < v->total && g->done == 0;
    }
    if (g->lap != 0) {
        return 0;
    }
    return v->infinite ? (g->done == 0) : (g->s <= v->total);
}

int qmpc_s32_guidance_init(qmpc_s32_guidance_t *g, const qmpc_s32_path_t *path,
                         const qmpc_s32_real pos[3])
{
    qmpc_s32_gview_t v;
    qmpc_s32_guidance_t ng;
    qmpc_s32_real u, x[3];
    int rc, seg;
    if (g == NULL || path == NULL || pos == NULL) {
        return QMPC_S32_ERR_NULL;
    }
    if ((rc = qmpc_s32_path_check(path)) != QMPC_S32_OK) {
        return rc;
    }
    if ((rc = check_position(pos)) != QMPC_S32_OK) {
        return rc;
    }
    make_view(path, &v);
    if (v.infinite) {
        u = r_max(line_along(&v, pos), QMPC_S32_G_ZERO);
    } else {
        u = snap_end(&v, path_nearest(&v, pos, QMPC_S32_G_ZERO, v.total));
    }
    if (v.closed && u >= v.total) {
        u = QMPC_S32_G_ZERO;
    }
    path_point(&v, u, x, &seg);
    ng.s = u;
    ng.lap = 0;
    ng.progress = path_arc(&v, u);
    v_copy(pos, ng.last_pos);
    ng.kind = v.kind;
    ng.segment = seg;
    ng.done = (!v.closed && !v.infinite && u >= v.total) ? 1 : 0;
    ng.magic = QMPC_S32_GUIDANCE_MAGIC;
    if (!QMPC_S32_ISFINITE(ng.s) || !QMPC_S32_ISFINITE(ng.progress) || !v_finite(x)) {
        return QMPC_S32_GUIDANCE_ERR_NUMERIC;
    }
    *g = ng;
    return QMPC_S32_OK;
}

int qmpc_s32_guidance_update(qmpc_s32_guidance_t *g, const qmpc_s32_path_t *path,
                           const qmpc_s32_real pos[3], qmpc_s32_real L, qmpc_s32_vtp_t *out)
{
    qmpc_s32_gview_t v;
    qmpc_s32_guidance_t ng;
    qmpc_s32_vtp_t res;
    qmpc_s32_real win, a, b, u, ue, progress;
    int rc, seg, vseg;
    if (g == NULL || path == NULL || pos == NULL || out == NULL) {
        return QMPC_S32_ERR_NULL;
    }
    if ((rc = qmpc_s32_path_check(path)) != QMPC_S32_OK) {
        return rc;
    }
    if ((rc = check_position(pos)) != QMPC_S32_OK) {
        return rc;
    }
    if (!QMPC_S32_ISFINITE(L) || !(L >= QMPC_S32_G_MIN) || L > QMPC_S32_G_MAX) {
        return QMPC_S32_GUIDANCE_ERR_LOOKAHEAD;
    }
    make_view(path, &v);
    if (!state_ok(g, &v)) {
        return QMPC_S32_GUIDANCE_ERR_STATE;
    }
    ng = *g;

    /* 1. bounded forward projection */
    win = QMPC_S32_LIT(QMPC_S32_GUIDANCE_WINDOW_FACTOR) * L + QMPC_S32_SQRT(v_dist2(pos, g->last_pos));
    a = g->s;
    if (v.closed) {
        b = a + r_min(win, v.total);
    } else if (v.infinite) {
        b = a + win;
    } else {
        b = r_min(a + win, v.total);
    }
    u = snap_end(&v, r_clamp(path_nearest(&v, pos, a, b), a, b));
    if (v.closed && u >= v.total) {
        if (ng.lap == LONG_MAX) {
            return QMPC_S32_GUIDANCE_ERR_NUMERIC;
        }
        u -= v.total;
        if (!(u >= QMPC_S32_G_ZERO) || u >= v.total) {
            u = QMPC_S32_G_ZERO;
        }
        ng.lap += 1;
    }
    ng.s = u;
    path_point(&v, u, res.nearest, &seg);
    res.cross_track = QMPC_S32_SQRT(v_dist2(pos, res.nearest));
    if (!v.closed && !v.infinite && u >= v.total) {
        ng.done = 1;
    }

    /* 2. virtual target point */
    if (ng.done) {
        res.mode = QMPC_S32_GUIDANCE_END;
        path_end_point(&v, res.vtp);
    } else if (res.cross_track > L) {
        res.mode = QMPC_S32_GUIDANCE_NO_INTERSECTION;
        v_copy(res.nearest, res.vtp);
    } else if (path_exit(&v, pos, L, u, &ue)) {
        res.mode = QMPC_S32_GUIDANCE_INTERSECT;
        path_point(&v, ue, res.vtp, &vseg);
    } else if (v.closed) {
        res.mode = QMPC_S32_GUIDANCE_ENCLOSED;
        ue = (v.kind == QMPC_S32_PATH_CIRCLE) ? circle_farthest(&v, pos, u)
                                            : poly_farthest(&v, pos, u);
        path_point(&v, ue, res.vtp, &vseg);
    } else {
        res.mode = QMPC_S32_GUIDANCE_END;
        path_end_point(&v, res.vtp);
    }

    /* 3. progress (monotonic by construction; the max guards rounding) */
    progress = path_arc(&v, u);
    if (v.closed) {
        progress += (qmpc_s32_real)ng.lap * v.total;
    }
    progress = r_max(progress, g->progress);
    res.progress = progress;
    ng.progress = progress;
    ng.segment = seg;
    v_copy(pos, ng.last_pos);

    if (!v_finite(res.vtp) || !v_finite(res.nearest) || !QMPC_S32_ISFINITE(res.cross_track) ||
        !QMPC_S32_ISFINITE(res.progress) || !QMPC_S32_ISFINITE(ng.s)) {
        return QMPC_S32_GUIDANCE_ERR_NUMERIC;
    }
    *g = ng;
    *out = res;
    return QMPC_S32_OK;
}
