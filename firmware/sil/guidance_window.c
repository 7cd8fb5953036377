/* guidance_window: the cost of one guidance update on a long polyline, prepared or not, on the
 * host (callgrind) and on the target (QEMU trace). docs/guidance.md, "Bounded polylines";
 * tests/test_bounded_polyline.py; `make -C firmware icount-guidance`.
 *
 * Build, host (both precisions):
 *   gcc -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src -Ifirmware/sil \
 *       generated/src/\*.c firmware/sil/guidance_window.c firmware/sil/platform_host.c -lm
 * Target: firmware/Makefile ($(ARM_DIR)/guidance_window.elf, float32 only).
 *
 * Usage: guidance_window PARAMS [OUTPUT]
 *   PARAMS: a text file "COUNT SPACING WIGGLE L UPDATES [PREPARED [PRECISION]]": a zig-zag of
 *   COUNT points SPACING m apart along x, alternating WIGGLE m in y, at z = 2 (open);
 *   PREPARED 1 (default) prepares it with qmpc_<p>_path_prepare, 0 leaves it unprepared
 *   (checked and searched O(COUNT) on every update); PRECISION f32 (default) or f64 (host).
 *   A kinematic vehicle starts 0.1 m beside point 0 and moves 0.3 of the way to the VTP per
 *   update. Prints (and writes to OUTPUT, if given) one line "progress <p> vtp_sum <sum of
 *   every VTP coordinate> error <first error or 0>" (%.17g: two runs compare bit for bit).
 * Each update runs inside REPLAY_MEASURE, after the empty calibration window, so `fwtool icount
 * --entry qmpc_f32_guidance_update` counts per update; on the host, valgrind --tool=callgrind
 * --toggle-collect=qmpc_<p>_guidance_update does. The path construction, the prepare and
 * guidance_init run outside both (they are O(COUNT), once). The dense case (SPACING 0.0005,
 * L 0.25: the exit lies 500 segments ahead) reaches the window bound in every search: the
 * worst update of the default build, whatever the path.
 */
#include <stdio.h>
#include <string.h>

#include "qmpc_f32_guidance.h"
#include "replay_platform.h"

#if !defined(QMPC_WITH_F64) || QMPC_WITH_F64
#define GUIDANCE_WINDOW_F64 1
#include "qmpc_f64_guidance.h"
#else
#define GUIDANCE_WINDOW_F64 0
#endif

/* the target's RAM (4 MiB on mps2-an386) holds 40,000 float32 points and their table */
#ifndef GUIDANCE_WINDOW_MAX_POINTS
#ifdef __arm__
#define GUIDANCE_WINDOW_MAX_POINTS 40000
#else
#define GUIDANCE_WINDOW_MAX_POINTS 1000000
#endif
#endif

typedef struct {
    int count, updates, prepared;
    double spacing, wiggle, L;
} params_t;

#define DEFINE_FLY(P, REAL)                                                                    \
    static REAL P##_points[GUIDANCE_WINDOW_MAX_POINTS][3];                                     \
    static REAL P##_arc[GUIDANCE_WINDOW_MAX_POINTS + 1];                                       \
    static int fly_##P(const params_t *c, FILE *out)                                           \
    {                                                                                          \
        qmpc_##P##_path_t path;                                                                \
        qmpc_##P##_guidance_t g;                                                               \
        qmpc_##P##_vtp_t vtp;                                                                  \
        REAL pos[3];                                                                           \
        double vtp_sum = 0.0, progress = 0.0;                                                  \
        uint32_t stack = 0;                                                                    \
        int i, k, err;                                                                         \
        for (i = 0; i < c->count; ++i) {                                                       \
            P##_points[i][0] = (REAL)(c->spacing * i);                                         \
            P##_points[i][1] = (REAL)((i % 2) ? c->wiggle : 0.0);                              \
            P##_points[i][2] = (REAL)2.0;                                                      \
        }                                                                                      \
        memset(&path, 0, sizeof path);                                                         \
        path.kind = QMPC_PATH_POLYLINE;                                                        \
        path.points = (const REAL(*)[3])P##_points;                                            \
        path.count = c->count;                                                                 \
        pos[0] = (REAL)0.0;                                                                    \
        pos[1] = (REAL)0.1;                                                                    \
        pos[2] = (REAL)2.0;                                                                    \
        REPLAY_MEASURE((void)0, &stack);   /* calibration window: nothing inside */            \
        err = c->prepared ? qmpc_##P##_path_prepare(&path, P##_arc, c->count + 1)              \
                          : qmpc_##P##_path_check(&path);                                      \
        if (err == 0) {                                                                        \
            err = qmpc_##P##_guidance_init(&g, &path, pos);                                    \
        }                                                                                      \
        for (k = 0; k < c->updates && err == 0; ++k) {                                         \
            REPLAY_MEASURE(err = qmpc_##P##_guidance_update(&g, &path, pos, (REAL)c->L, &vtp), \
                           &stack);                                                            \
            if (err != 0) {                                                                    \
                break;                                                                         \
            }                                                                                  \
            for (i = 0; i < 3; ++i) {                                                          \
                vtp_sum += (double)vtp.vtp[i];                                                 \
                pos[i] = (REAL)(pos[i] + (REAL)0.3 * (vtp.vtp[i] - pos[i]));                   \
            }                                                                                  \
            progress = (double)vtp.progress;                                                   \
        }                                                                                      \
        printf("progress %.17g vtp_sum %.17g error %d\n", progress, vtp_sum, err);             \
        if (out != 0) {                                                                        \
            fprintf(out, "progress %.17g vtp_sum %.17g error %d\n", progress, vtp_sum, err);   \
        }                                                                                      \
        return err;                                                                            \
    }

DEFINE_FLY(f32, float)
#if GUIDANCE_WINDOW_F64
DEFINE_FLY(f64, double)
#endif

int main(int argc, char **argv)
{
    params_t c;
    char prec[8] = "f32";
    FILE *f, *out = 0;
    int n, err;
    if (argc < 2 || (f = fopen(argv[1], "r")) == 0) {
        fprintf(stderr, "usage: guidance_window PARAMS [OUTPUT]\n");
        return 2;
    }
    c.prepared = 1;
    n = fscanf(f, "%d %lf %lf %lf %d %d %7s", &c.count, &c.spacing, &c.wiggle, &c.L, &c.updates,
               &c.prepared, prec);
    fclose(f);
    if (n < 5 || c.count < 2 || c.count > GUIDANCE_WINDOW_MAX_POINTS || c.updates < 0) {
        fprintf(stderr, "guidance_window: PARAMS needs COUNT (2..%d) SPACING WIGGLE L UPDATES "
                "[PREPARED [f32|f64]]\n", GUIDANCE_WINDOW_MAX_POINTS);
        return 2;
    }
    if (argc > 2 && (out = fopen(argv[2], "w")) == 0) {
        fprintf(stderr, "guidance_window: cannot create %s\n", argv[2]);
        return 2;
    }
    if (strcmp(prec, "f32") == 0) {
        err = fly_f32(&c, out);
#if GUIDANCE_WINDOW_F64
    } else if (strcmp(prec, "f64") == 0) {
        err = fly_f64(&c, out);
#endif
    } else {
        fprintf(stderr, "guidance_window: precision f32%s, got %s\n",
                GUIDANCE_WINDOW_F64 ? " or f64" : " (this build)", prec);
        if (out != 0) {
            fclose(out);
        }
        return 2;
    }
    if (out != 0) {
        fclose(out);
    }
    return err == 0 ? 0 : 1;
}
