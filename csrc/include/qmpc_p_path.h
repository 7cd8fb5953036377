/* quadmpc: path descriptions followed by the NLGL guidance (rules: docs/guidance.md).
 *
 * A path is caller-owned plain data; qmpc_p_path_check() validates it once and the guidance
 * checks it again on every call (it is cheap, and a path may be edited between calls). A
 * POLYLINE is checked point by point, O(count), unless it was prepared: then a step reads
 * only the segments near the progress and checks those (bounded polylines).
 */
#ifndef QMPC_P_PATH_H
#define QMPC_P_PATH_H

#include "qmpc_p_config.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- tunables (override with -D when building the library) ------------- */

/* Projection window ahead of the previous progress, in units of L; the distance the vehicle
 * moved since the previous call is added on top. */
#ifndef QMPC_P_GUIDANCE_WINDOW_FACTOR
#define QMPC_P_GUIDANCE_WINDOW_FACTOR 3.0
#endif
/* Accepted sizes, per precision (docs/guidance.md, "Accepted sizes"). Every accepted
 * combination keeps the guidance sound in the real type: the spacing of the reals below
 * MAX_COORD (coordinates) and below MAX_LENGTH (the path parameter) is at least 64 times
 * smaller than the smallest accepted L (MIN_SIZE), so the VTP lies L ahead to within L/64
 * and progress advances. float32: |x| <= 1e4 m, sizes and L >= 0.25 m, a circle lap or a
 * polyline <= 65536 m; float64: |x| <= 1e6 m, >= 1e-3 m, <= 1e8 m. */
#define QMPC_P_GUIDANCE_IS_F32 (sizeof(qmpc_p_real) == sizeof(float))
/* Accepted magnitude of coordinates and sizes (m); also the largest L. */
#ifndef QMPC_P_GUIDANCE_MAX_COORD
#define QMPC_P_GUIDANCE_MAX_COORD (QMPC_P_GUIDANCE_IS_F32 ? 1.0e4 : 1.0e6)
#endif
/* Smallest accepted radius / wavelength / line length / polyline length / L (m). */
#ifndef QMPC_P_GUIDANCE_MIN_SIZE
#define QMPC_P_GUIDANCE_MIN_SIZE (QMPC_P_GUIDANCE_IS_F32 ? 0.25 : 1.0e-3)
#endif
/* Largest accepted path parameter domain (m): a circle's circumference, a polyline's total
 * length (its progress is arc length summed over the segments). */
#ifndef QMPC_P_GUIDANCE_MAX_LENGTH
#define QMPC_P_GUIDANCE_MAX_LENGTH (QMPC_P_GUIDANCE_IS_F32 ? 65536.0 : 1.0e8)
#endif
/* Largest accepted sine slope |A| * 2 pi / lambda (arc-length accuracy bound). */
#ifndef QMPC_P_SINE_MAX_SLOPE
#define QMPC_P_SINE_MAX_SLOPE 20.0
#endif
/* Sine search grid: samples per wavelength and hard cap per search. */
#ifndef QMPC_P_SINE_SAMPLES_PER_WAVE
#define QMPC_P_SINE_SAMPLES_PER_WAVE 64
#endif
#ifndef QMPC_P_SINE_MAX_SAMPLES
#define QMPC_P_SINE_MAX_SAMPLES 1024
#endif
/* Sine nearest point: number of sampled local minima refined. */
#ifndef QMPC_P_SINE_MAX_REFINE
#define QMPC_P_SINE_MAX_REFINE 8
#endif
/* Sine golden-section / bisection iterations. */
#ifndef QMPC_P_SINE_ITERS
#define QMPC_P_SINE_ITERS 48
#endif

/* Prepared polylines: the most segments one search of a step visits (the window ahead of the
 * progress, the exit of the sphere, the enclosed-path scan), and the most repeated points in
 * a row qmpc_p_path_prepare() accepts (so that a window always holds a segment). */
#ifndef QMPC_P_POLY_WINDOW_SEGMENTS
#define QMPC_P_POLY_WINDOW_SEGMENTS 256
#endif
#ifndef QMPC_P_POLY_MAX_REPEATS
#define QMPC_P_POLY_MAX_REPEATS 16
#endif

/* The accepted ranges as the library was built (bindings read these, never a copy). */
extern const double qmpc_p_guidance_max_coord;   /* m */
extern const double qmpc_p_guidance_min_size;    /* m */
extern const double qmpc_p_guidance_max_length;  /* m */
extern const double qmpc_p_sine_max_slope;

/* Fields not used by a kind are ignored (set them 0). kind is a qmpc_path_kind_t. */
typedef struct {
    int kind;                        /* QMPC_PATH_LINE, _CIRCLE, _SINE, _POLYLINE */
    qmpc_p_real origin[3];           /* LINE: start; CIRCLE: centre; SINE: start */
    qmpc_p_real direction[3];        /* LINE, SINE: direction of travel, any non-zero
                                        length (normalised internally); SINE: horizontal */
    qmpc_p_real length;              /* LINE: > 0 or +INF (ray); SINE: along-track length > 0 */
    qmpc_p_real radius;              /* CIRCLE: > 0 */
    int clockwise;                   /* CIRCLE: 0 = counter-clockwise seen from +z, else clockwise */
    qmpc_p_real amplitude;           /* SINE: A (m), any sign */
    qmpc_p_real wavelength;          /* SINE: lambda > 0 (m) */
    const qmpc_p_real (*points)[3];  /* POLYLINE: caller-owned array of count points */
    int count;                       /* POLYLINE: number of points (>= 2, >= 2 distinct) */
    int closed;                      /* POLYLINE: non-zero = closed (last point joins the first) */
    const qmpc_p_real *arc;          /* POLYLINE: NULL, or the caller-owned arc-length table
                                        qmpc_p_path_prepare() filled (do not write it) */
    qmpc_p_real corner_tolerance;    /* POLYLINE: m, >= 0: pass within it of each corner,
                                        shrinking the sphere and slowing as needed; 0 = plain
                                        NLGL corners (quadmpc.paths.Polyline: 0.1) */
} qmpc_p_path_t;

/* QMPC_OK, or the qmpc_error_t naming the first bad field. A prepared polyline: O(1) (the
 * table's ends); the guidance checks each segment it reads against the table. */
qmpc_error_t qmpc_p_path_check(const qmpc_p_path_t *path);

/* The check the guidance applies with its lookahead L (docs/guidance.md, "Accepted sizes"):
 * qmpc_p_path_check()'s code, else QMPC_ERR_LOOKAHEAD (L not finite or outside
 * [min size, max coord]), else QMPC_ERR_PATH_EXTENT when a point within L of the path lies
 * beyond the coordinate range (a line's ends, a circle's centre +- radius, a sine's box, every
 * polyline point, each padded by L). Reads every polyline point, prepared or not: call it
 * once before flying (a step on a prepared polyline checks only the segments it reads). */
qmpc_error_t qmpc_p_path_check_lookahead(const qmpc_p_path_t *path, qmpc_p_real L);

/* Bounded polylines: checks a POLYLINE point by point (as qmpc_p_path_check() without a
 * table), fills arc[0 .. nseg] with the arc length at the start of each segment (nseg = count,
 * or count - 1 when open) and sets path->arc = arc. From then on a guidance step costs the
 * same on 10 or 10^6 points: it finds the progress by bisection and visits at most
 * QMPC_P_POLY_WINDOW_SEGMENTS segments per search (docs/guidance.md, "Bounded polylines").
 * arc_count: entries available (>= nseg + 1, else QMPC_ERR_PATH_ARC). Edit points -> prepare
 * again (a step that reads an edited segment refuses it: QMPC_ERR_PATH_ARC). On an error
 * nothing is written. O(count), once. */
qmpc_error_t qmpc_p_path_prepare(qmpc_p_path_t *path, qmpc_p_real *arc, int arc_count);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_PATH_H */
