/* quadmpc: path descriptions followed by the NLGL guidance (rules: docs/guidance.md).
 *
 * A path is caller-owned plain data; qmpc_p_path_check() validates it once and the guidance
 * checks it again on every call (it is cheap, and a path may be edited between calls).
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
} qmpc_p_path_t;

/* QMPC_OK, or the qmpc_error_t naming the first bad field. */
qmpc_error_t qmpc_p_path_check(const qmpc_p_path_t *path);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_PATH_H */
