/* quadmpc: path geometry shared by the guidance files of one precision (private header).
 *
 * Every path is a curve c(u) over a parameter u: arc length for LINE, CIRCLE and POLYLINE,
 * along-track distance for SINE. A view is the checked path normalised once per call (unit
 * directions, totals); the per-kind files answer point / nearest / exit on it, and the
 * dispatchers in qmpc_p_path.c pick the kind.
 */
#ifndef QMPC_P_GEOMETRY_H
#define QMPC_P_GEOMETRY_H

#include <float.h>
#include <limits.h>
#include <stddef.h>
#include <stdint.h>

#include "qmpc_p_math.h"
#include "qmpc_p_path.h"

#define QMPC_P_G_ZERO QMPC_P_LIT(0.0)
#define QMPC_P_G_ONE QMPC_P_LIT(1.0)
#define QMPC_P_G_HALF QMPC_P_LIT(0.5)
#define QMPC_P_G_TWO_PI (QMPC_P_LIT(2.0) * QMPC_P_PI)
#define QMPC_P_G_MAX QMPC_P_LIT(QMPC_P_GUIDANCE_MAX_COORD)
#define QMPC_P_G_MIN QMPC_P_LIT(QMPC_P_GUIDANCE_MIN_SIZE)
#define QMPC_P_G_MAX_LENGTH QMPC_P_LIT(QMPC_P_GUIDANCE_MAX_LENGTH)
/* vehicle this close to the circle axis (relative to r): all points equidistant */
#define QMPC_P_G_AXIS_EPS QMPC_P_LIT(1.0e-9)
/* relative tolerance for "horizontal" sine direction */
#define QMPC_P_G_HORIZ_EPS QMPC_P_LIT(1.0e-6)
/* sine arc length: panels per quarter wavelength, 8-point Gauss-Legendre each */
#define QMPC_P_G_ARC_PANELS 16
#define QMPC_P_G_GOLDEN QMPC_P_LIT(0.61803398874989484820)
/* machine epsilon of qmpc_p_real */
#define QMPC_P_G_EPS                                                                       \
    ((sizeof(qmpc_p_real) == sizeof(float)) ? (qmpc_p_real)FLT_EPSILON : (qmpc_p_real)DBL_EPSILON)

typedef struct {
    const qmpc_p_path_t *path;
    int kind;
    int closed;
    int infinite;         /* LINE with length +INF */
    qmpc_p_real total;    /* parameter domain length (open) or period (closed); 0 if infinite */
    qmpc_p_real o[3];
    qmpc_p_real d[3];     /* unit direction (LINE, SINE) */
    qmpc_p_real lat[3];   /* SINE lateral unit vector z x d */
    qmpc_p_real r;        /* CIRCLE radius */
    int cw;
    qmpc_p_real amp, lambda, k, slope;
    int nseg;             /* POLYLINE segment count (incl. closing one) */
    const qmpc_p_real *arc; /* POLYLINE: the prepared arc table, or NULL */
    int cap;              /* POLYLINE: most segments one search visits (prepared: the window
                             bound; init and unprepared paths: all of them) */
    int *fault;           /* POLYLINE prepared: where a segment that disagrees with the table
                             is reported (the first qmpc_error_t sticks; 0 = none); points at
                             fault_code, so searches handed a const view can still report */
    int fault_code;
    qmpc_p_real room;     /* POLYLINE prepared: the largest |coordinate| a segment read may
                             have, MAX_COORD less the lookahead (QMPC_ERR_PATH_EXTENT) */
    qmpc_p_real arc_prefix[QMPC_P_G_ARC_PANELS + 1]; /* SINE: arc-length panel prefix sums
                                                        over a quarter wave, once per view */
} qmpc_p_gview_t;

/* ---- small helpers ---------------------------------------------------------------- */

static inline qmpc_p_real r_max(qmpc_p_real a, qmpc_p_real b) { return a > b ? a : b; }
static inline qmpc_p_real r_min(qmpc_p_real a, qmpc_p_real b) { return a < b ? a : b; }

static inline qmpc_p_real r_clamp(qmpc_p_real x, qmpc_p_real lo, qmpc_p_real hi)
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
static inline int r_isnan(qmpc_p_real x)
{
    return !QMPC_P_ISFINITE(x) && !(x > QMPC_P_LIT(0.0)) && !(x < QMPC_P_LIT(0.0));
}

static inline qmpc_p_real v_dot(const qmpc_p_real a[3], const qmpc_p_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline qmpc_p_real v_dist2(const qmpc_p_real a[3], const qmpc_p_real b[3])
{
    qmpc_p_real dx = a[0] - b[0];
    qmpc_p_real dy = a[1] - b[1];
    qmpc_p_real dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

static inline void v_copy(const qmpc_p_real a[3], qmpc_p_real out[3])
{
    out[0] = a[0];
    out[1] = a[1];
    out[2] = a[2];
}

static inline int v_finite(const qmpc_p_real a[3])
{
    return QMPC_P_ISFINITE(a[0]) && QMPC_P_ISFINITE(a[1]) && QMPC_P_ISFINITE(a[2]);
}

static inline int v_in_range(const qmpc_p_real a[3])
{
    return QMPC_P_FABS(a[0]) <= QMPC_P_G_MAX && QMPC_P_FABS(a[1]) <= QMPC_P_G_MAX &&
           QMPC_P_FABS(a[2]) <= QMPC_P_G_MAX;
}

/* every |a_k| <= room (false for NaN) */
static inline int v_within(const qmpc_p_real a[3], qmpc_p_real room)
{
    return QMPC_P_FABS(a[0]) <= room && QMPC_P_FABS(a[1]) <= room && QMPC_P_FABS(a[2]) <= room;
}

/* |a| without underflow/overflow of the squares */
static inline qmpc_p_real v_norm_scaled(const qmpc_p_real a[3])
{
    qmpc_p_real m = r_max(QMPC_P_FABS(a[0]), r_max(QMPC_P_FABS(a[1]), QMPC_P_FABS(a[2])));
    qmpc_p_real x, y, z;
    if (!(m > QMPC_P_G_ZERO)) {
        return QMPC_P_G_ZERO;
    }
    x = a[0] / m;
    y = a[1] / m;
    z = a[2] / m;
    return m * QMPC_P_SQRT(x * x + y * y + z * z);
}

static inline int seg_is_zero(const qmpc_p_real a[3], const qmpc_p_real b[3])
{
    /* exact equality: such a segment has zero length and is skipped */
    return !(a[0] < b[0] || a[0] > b[0] || a[1] < b[1] || a[1] > b[1] || a[2] < b[2] ||
             a[2] > b[2]);
}

static inline const qmpc_p_real *poly_seg_end(const qmpc_p_path_t *path, int i)
{
    return path->points[(i + 1 < path->count) ? i + 1 : 0];
}

/* ---- per kind (qmpc_p_path_<kind>.c) ----------------------------------------------- */

qmpc_p_real qmpc_p_line_along(const qmpc_p_gview_t *v, const qmpc_p_real p[3]);
void qmpc_p_line_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3]);
int qmpc_p_line_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L, qmpc_p_real u0, qmpc_p_real *u_exit);

void qmpc_p_circle_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3]);
qmpc_p_real qmpc_p_circle_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a, qmpc_p_real b);
int qmpc_p_circle_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L, qmpc_p_real u0, qmpc_p_real *u_exit);
qmpc_p_real qmpc_p_circle_farthest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real u0);

void qmpc_p_sine_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3]);
void qmpc_p_sine_frame(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real q[3]);
qmpc_p_real qmpc_p_sine_nearest(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real a, qmpc_p_real b);
int qmpc_p_sine_exit(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real L, qmpc_p_real u0, qmpc_p_real *u_exit);
qmpc_p_real qmpc_p_sine_arc(const qmpc_p_gview_t *v, qmpc_p_real u);
void qmpc_p_sine_arc_prepare(qmpc_p_gview_t *v);   /* v->arc_prefix, once per view */

void qmpc_p_poly_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3], int *seg);
qmpc_p_real qmpc_p_poly_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a, qmpc_p_real b);
int qmpc_p_poly_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L, qmpc_p_real u0, qmpc_p_real *u_exit);
qmpc_p_real qmpc_p_poly_farthest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real u0);
qmpc_p_real qmpc_p_poly_seg(const qmpc_p_gview_t *v, int i, const qmpc_p_real **a, const qmpc_p_real **b);
/* first segment of a search from parameter u, and the arc length at its start: 0, 0 without a
 * table; with one, the first segment ending at or after u (bisection, O(log count)) */
int qmpc_p_poly_start(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real *cum);

/* ---- view and dispatch (qmpc_p_path.c) ---------------------------------------------- */

void qmpc_p_make_view(const qmpc_p_path_t *p, qmpc_p_gview_t *v);
/* The extent rule of qmpc_p_path_check_lookahead alone, for a checked path and a valid L
 * (O(1) on a prepared polyline: set view.room = MAX_COORD - L, its segments are checked as
 * they are read). QMPC_OK or QMPC_ERR_PATH_EXTENT. */
qmpc_error_t qmpc_p_path_reach(const qmpc_p_path_t *path, qmpc_p_real L);
void qmpc_p_path_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3], int *seg);
void qmpc_p_path_end_point(const qmpc_p_gview_t *v, qmpc_p_real out[3]);
qmpc_p_real qmpc_p_path_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a, qmpc_p_real b);
int qmpc_p_path_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L, qmpc_p_real u0, qmpc_p_real *u_exit);
qmpc_p_real qmpc_p_path_arc(const qmpc_p_gview_t *v, qmpc_p_real u);

#endif /* QMPC_P_GEOMETRY_H */
