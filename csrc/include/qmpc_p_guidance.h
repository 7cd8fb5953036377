/* quadmpc: NLGL guidance (Park, Deyst & How 2007) over a qmpc_p_path_t.
 *
 * A sphere of radius L around the vehicle meets the path; the first point ahead of the current
 * progress where the path leaves the sphere is the virtual target point (VTP). Farther than L
 * from the path (mode RECOVERING) the VTP is the path point cross_track - L ahead of the
 * nearest point: back toward the path and forward along it. Rules:
 * docs/guidance.md. No allocation, no I/O, no globals: the progress lives in a caller-owned
 * qmpc_p_guidance_t. Every loop is bounded by a compile-time constant, or by the polyline
 * point count on an unprepared polyline (qmpc_p_path_prepare: then by
 * QMPC_P_POLY_WINDOW_SEGMENTS per search, whatever the count).
 */
#ifndef QMPC_P_GUIDANCE_H
#define QMPC_P_GUIDANCE_H

#include <stdint.h>

#include "qmpc_p_config.h"
#include "qmpc_p_path.h"
#include "qmpc_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QMPC_P_GUIDANCE_MAGIC ((int32_t)0x514D5047)

/* Progress state, caller-owned; written only by init/update on success. Fixed-width fields
 * so the layout is the same on the host and on a 32-bit MCU (replays compare it). */
typedef struct {
    qmpc_p_real s;            /* in-lap parameter of the last projection: arc length
                                 (LINE, CIRCLE, POLYLINE) or along-track u (SINE) */
    qmpc_p_real progress;     /* last reported progress (arc length incl. laps) */
    qmpc_p_real last_pos[3];  /* vehicle position at the previous call */
    int32_t lap;              /* completed laps (closed paths), 0 on open paths */
    int32_t magic;            /* QMPC_P_GUIDANCE_MAGIC once initialised */
    int32_t kind;             /* path kind at init */
    int32_t segment;          /* POLYLINE: segment index of the projection, else -1 */
    int32_t done;             /* 1 once the projection reached the end of an open path */
} qmpc_p_guidance_t;

/* Progress jumps (vtp.jump). A jump is a projection that advances by more than the vehicle
 * moved plus L, or by more than L when the vehicle moved more than L since the previous call
 * (a position glitch). It is accepted only when the previous position also lies nearer to the
 * new projection than to the held one (two samples agree); otherwise progress is held for
 * this call and the VTP is taken from the held projection. Rules: docs/guidance.md. */
#define QMPC_P_GUIDANCE_JUMP_NONE 0
#define QMPC_P_GUIDANCE_JUMP_REFUSED 1   /* detected, progress held (a single glitched sample) */
#define QMPC_P_GUIDANCE_JUMP_ACCEPTED 2  /* detected and confirmed by the previous position */

typedef struct {
    qmpc_p_real vtp[3];        /* virtual target point */
    qmpc_p_real nearest[3];    /* nearest path point used for cross-track */
    qmpc_p_real cross_track;   /* distance vehicle -> nearest path point (m) */
    qmpc_p_real progress;      /* arc length from the path start (monotonic, counts laps) */
    int mode;                  /* qmpc_guidance_mode_t */
    int jump;                  /* QMPC_P_GUIDANCE_JUMP_*: a progress jump this call */
    qmpc_p_real lookahead;     /* sphere radius this call used (m): L, shortened near a
                                  polyline corner that needs it (docs/guidance.md) */
} qmpc_p_vtp_t;

/* Speed planning along the path (docs/guidance.md, "Speed planning"); every field > 0. */
typedef struct {
    qmpc_p_real cruise;        /* m/s: the most the path is flown at */
    qmpc_p_real lead;          /* s: the carrot's reach per m/s (the speed a sphere of radius
                                  L can pull is L / lead) */
    qmpc_p_real a_lat;         /* m/s^2: lateral acceleration allowed in a curve */
    qmpc_p_real a_brake;       /* m/s^2: deceleration planned ahead of a curve */
    qmpc_p_real j_max;         /* m/s^3: jerk that builds a_brake (adds cruise a_brake / j_max
                                  to every braking distance) */
} qmpc_p_speed_plan_t;

/* Polyline corners: at most this many segments are read per scan (bounded, like the window
 * of a prepared path); a scan cut short brakes as if the path stopped where it was cut. */
#ifndef QMPC_P_CORNER_SCAN_SEGMENTS
#define QMPC_P_CORNER_SCAN_SEGMENTS 256
#endif

/* progress = projection of pos on the whole path (global nearest point). */
qmpc_error_t qmpc_p_guidance_init(qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                                  const qmpc_p_real pos[3]);
/* On an error *g and *out are left untouched. */
qmpc_error_t qmpc_p_guidance_update(qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                                    const qmpc_p_real pos[3], qmpc_p_real L, qmpc_p_vtp_t *out);

/* The speed to fly at the guidance's progress (m/s, in (0, plan->cruise]): cruise, limited
 * by the lookahead (L / lead), the curvature ahead (circle radius, sine peak curvature,
 * polyline corners and sampled curves: v^2 / r <= a_lat, braking at a_brake toward each) and
 * the corner tolerance. Call after qmpc_p_guidance_update with the same path and L. Errors:
 * as update, QMPC_ERR_SPEED_PLAN for a plan field NaN/Inf or not > 0; *speed untouched. A
 * prepared polyline segment the scan reads that disagrees with its table gives the crawl
 * speed sqrt(a_lat min_size), not an error (the update refuses it once it reads it). */
qmpc_error_t qmpc_p_guidance_speed(const qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                                   qmpc_p_real L, const qmpc_p_speed_plan_t *plan,
                                   qmpc_p_real *speed);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_P_GUIDANCE_H */
