/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* quadmpc: NLGL guidance (template; the generator copies it into generated/). */
/*
 * Non-Linear Guidance Logic (Park, Deyst & How 2007): a sphere of radius L
 * around the vehicle meets the path; the first point ahead of the current
 * progress where the path leaves the sphere is the virtual target point (VTP).
 * Rules: docs/guidance.md.
 *
 * Template conventions: every exported name starts with qmpc_s32_ / QMPC_S32_ and
 * is renamed per precision instance by the code generator. The real type and
 * the math macros come from qmpc_s32_config.h (written by the generator).
 *
 * No allocation, no I/O, no globals: all state lives in caller-owned structs.
 * Every loop is bounded by a compile-time constant or by the polyline point
 * count.
 */
#ifndef QMPC_S32_GUIDANCE_H
#define QMPC_S32_GUIDANCE_H

#include "qmpc_s32_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- tunables (override with -D before including) ---------------------- */

/* Projection window ahead of the previous progress, in units of L; the
 * distance the vehicle moved since the previous call is added on top. */
#ifndef QMPC_S32_GUIDANCE_WINDOW_FACTOR
#define QMPC_S32_GUIDANCE_WINDOW_FACTOR 3.0
#endif
/* Accepted magnitude of coordinates and sizes (m). Keeps every square finite
 * in single precision. */
#ifndef QMPC_S32_GUIDANCE_MAX_COORD
#define QMPC_S32_GUIDANCE_MAX_COORD 1.0e6
#endif
/* Smallest accepted radius / wavelength / line length / polyline length / L (m). */
#ifndef QMPC_S32_GUIDANCE_MIN_SIZE
#define QMPC_S32_GUIDANCE_MIN_SIZE 1.0e-3
#endif
/* Largest accepted sine slope |A| * 2 pi / lambda (arc-length accuracy bound). */
#ifndef QMPC_S32_SINE_MAX_SLOPE
#define QMPC_S32_SINE_MAX_SLOPE 20.0
#endif
/* Sine search grid: samples per wavelength and hard cap per search. */
#ifndef QMPC_S32_SINE_SAMPLES_PER_WAVE
#define QMPC_S32_SINE_SAMPLES_PER_WAVE 64
#endif
#ifndef QMPC_S32_SINE_MAX_SAMPLES
#define QMPC_S32_SINE_MAX_SAMPLES 1024
#endif
/* Sine nearest point: number of sampled local minima refined. */
#ifndef QMPC_S32_SINE_MAX_REFINE
#define QMPC_S32_SINE_MAX_REFINE 8
#endif
/* Sine golden-section / bisection iterations. */
#ifndef QMPC_S32_SINE_ITERS
#define QMPC_S32_SINE_ITERS 48
#endif

/* ---- path description ---------------------------------------------------- */

enum {
    QMPC_S32_PATH_LINE = 1,     /* origin + u * direction, u in [0, length] (length = +INF: ray) */
    QMPC_S32_PATH_CIRCLE = 2,   /* loiter: centre origin, radius, horizontal, closed */
    QMPC_S32_PATH_SINE = 3,     /* origin + u*along + A sin(2 pi u / lambda) * (z x along) */
    QMPC_S32_PATH_POLYLINE = 4  /* points[0..count-1], optionally closed */
};

/* Caller-owned plain data. Fields not used by a kind are ignored (set 0). */
typedef struct {
    int kind;                        /* QMPC_S32_PATH_* */
    qmpc_s32_real origin[3];           /* LINE: start; CIRCLE: centre; SINE: start */
    qmpc_s32_real direction[3];        /* LINE, SINE: direction of travel, any non-zero
                                        length (normalised internally); SINE: horizontal */
    qmpc_s32_real length;              /* LINE: > 0 or +INF (ray); SINE: along-track length > 0 */
    qmpc_s32_real radius;              /* CIRCLE: > 0 */
    int clockwise;                   /* CIRCLE: 0 = counter-clockwise seen from +z, else clockwise */
    qmpc_s32_real amplitude;           /* SINE: A (m), any sign */
    qmpc_s32_real wavelength;          /* SINE: lambda > 0 (m) */
    const qmpc_s32_real (*points)[3];  /* POLYLINE: caller-owned array of count points */
    int count;                       /* POLYLINE: number of points (>= 2, >= 2 distinct) */
    int closed;                      /* POLYLINE: non-zero = closed (last point joins the first) */
} qmpc_s32_path_t;

/* ---- return codes (shared by path check and guidance) -------------------- */

enum {
    QMPC_S32_OK = 0,
    QMPC_S32_ERR_NULL = -1,                    /* NULL argument pointer */
    QMPC_S32_PATH_ERR_KIND = -2,               /* unknown path kind */
    QMPC_S32_PATH_ERR_NONFINITE = -3,          /* NaN/Inf in a field (Inf only allowed as LINE length) */
    QMPC_S32_PATH_ERR_RANGE = -4,              /* |value| > MAX_COORD or size < MIN_SIZE */
    QMPC_S32_PATH_ERR_DIRECTION = -5,          /* zero direction vector */
    QMPC_S32_PATH_ERR_NOT_HORIZONTAL = -6,     /* SINE direction has a vertical component */
    QMPC_S32_PATH_ERR_LENGTH = -7,             /* length <= 0 */
    QMPC_S32_PATH_ERR_RADIUS = -8,             /* radius <= 0 */
    QMPC_S32_PATH_ERR_WAVELENGTH = -9,         /* wavelength <= 0 */
    QMPC_S32_PATH_ERR_SLOPE = -10,             /* |A| 2 pi / lambda > QMPC_S32_SINE_MAX_SLOPE */
    QMPC_S32_PATH_ERR_POINTS_NULL = -11,       /* POLYLINE points == NULL */
    QMPC_S32_PATH_ERR_TOO_FEW_POINTS = -12,    /* count < 2 or fewer than 2 distinct points */
    QMPC_S32_GUIDANCE_ERR_POSITION = -13,      /* position NaN/Inf or out of range */
    QMPC_S32_GUIDANCE_ERR_LOOKAHEAD = -14,     /* L not finite or outside [MIN_SIZE, MAX_COORD] */
    QMPC_S32_GUIDANCE_ERR_STATE = -15,         /* state not initialised or does not match the path */
    QMPC_S32_GUIDANCE_ERR_NUMERIC = -16        /* non-finite intermediate (never expected) */
};

int qmpc_s32_path_check(const qmpc_s32_path_t *path);
const char *qmpc_s32_path_error_name(int code);

/* ---- guidance ------------------------------------------------------------- */

enum {
    QMPC_S32_GUIDANCE_INTERSECT = 0,        /* VTP = first outward crossing of the sphere ahead */
    QMPC_S32_GUIDANCE_NO_INTERSECTION = 1,  /* nearest point farther than L: VTP = nearest point */
    QMPC_S32_GUIDANCE_END = 2,              /* open path: crossing would lie past the end, or end
                                             reached: VTP = end point (hover) */
    QMPC_S32_GUIDANCE_ENCLOSED = 3          /* closed path lies inside the sphere for a whole lap:
                                             VTP = first farthest path point ahead */
};

#define QMPC_S32_GUIDANCE_MAGIC 0x514D5047L

/* Progress state, caller-owned; written only by init/update on success. */
typedef struct {
    qmpc_s32_real s;            /* in-lap parameter of the last projection: arc length
                                 (LINE, CIRCLE, POLYLINE) or along-track u (SINE) */
    qmpc_s32_real progress;     /* last reported progress (arc length incl. laps) */
    qmpc_s32_real last_pos[3];  /* vehicle position at the previous call */
    long lap;                 /* completed laps (closed paths), 0 on open paths */
    long magic;               /* QMPC_S32_GUIDANCE_MAGIC once initialised */
    int kind;                 /* path kind at init */
    int segment;              /* POLYLINE: segment index of the projection, else -1 */
    int done;                 /* 1 once the projection reached the end of an open path */
} qmpc_s32_guidance_t;

typedef struct {
    qmpc_s32_real vtp[3];        /* virtual target point */
    qmpc_s32_real nearest[3];    /* nearest path point used for cross-track */
    qmpc_s32_real cross_track;   /* distance vehicle -> nearest path point (m) */
    qmpc_s32_real progress;      /* arc length from the path start (monotonic, counts laps) */
    int mode;                  /* QMPC_S32_GUIDANCE_* */
} qmpc_s32_vtp_t;

/* progress = projection of pos on the whole path (global nearest point). */
int qmpc_s32_guidance_init(qmpc_s32_guidance_t *g, const qmpc_s32_path_t *path,
                         const qmpc_s32_real pos[3]);
/* On a negative return *g and *out are left untouched. */
int qmpc_s32_guidance_update(qmpc_s32_guidance_t *g, const qmpc_s32_path_t *path,
                           const qmpc_s32_real pos[3], qmpc_s32_real L, qmpc_s32_vtp_t *out);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_S32_GUIDANCE_H */
