/* poly_window: cost of one guidance update on a long polyline, prepared or not
 * (docs/guidance.md, "Bounded polylines"; tests/test_bounded_polyline.py).
 *
 * Build:
 *   gcc -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src generated/src/\*.c \
 *       firmware/bench/poly_window.c -lm
 *
 * Usage: poly_window f32|f64 COUNT SPACING WIGGLE L UPDATES PREPARED
 *   The path is a zig-zag of COUNT points SPACING m apart along x, alternating WIGGLE m in y,
 *   at z = 2 (open). The vehicle starts 0.1 m beside point 0 and moves 0.3 L toward the VTP
 *   per update (a kinematic stand-in for the flight step). PREPARED = 1 prepares the path
 *   (qmpc_<p>_path_prepare) first, 0 leaves it unprepared (checked on every update, O(COUNT)).
 *   Prints one line: "progress <final> vtp_sum <sum of every VTP coordinate> error <first
 *   error or 0>" (a checksum, so two runs can be compared bit for bit as text with %.17g).
 *
 * For instruction counts run it under valgrind --tool=callgrind
 * --toggle-collect=qmpc_<p>_guidance_update: the total is then UPDATES updates' worth, without
 * the path construction, the prepare or the init (which are O(COUNT), once).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc_f32_guidance.h"
#include "qmpc_f64_guidance.h"

#define MAX_POINTS 1000000

static float pts32[MAX_POINTS][3];
static double pts64[MAX_POINTS][3];
static float arc32[MAX_POINTS + 1];
static double arc64[MAX_POINTS + 1];

#define DEFINE_FLY(P, REAL, PTS, ARC)                                                          \
    static int fly_##P(int count, double spacing, double wiggle, double L, int updates,         \
                       int prepared)                                                           \
    {                                                                                          \
        qmpc_##P##_path_t path;                                                                \
        qmpc_##P##_guidance_t g;                                                               \
        qmpc_##P##_vtp_t out;                                                                  \
        REAL pos[3];                                                                           \
        double vtp_sum = 0.0, progress = 0.0;                                                  \
        int i, k, err = 0;                                                                     \
        for (i = 0; i < count; ++i) {                                                          \
            PTS[i][0] = (REAL)(spacing * i);                                                   \
            PTS[i][1] = (REAL)((i % 2) ? wiggle : 0.0);                                        \
            PTS[i][2] = (REAL)2.0;                                                             \
        }                                                                                      \
        memset(&path, 0, sizeof path);                                                         \
        path.kind = QMPC_PATH_POLYLINE;                                                        \
        path.points = (const REAL(*)[3])PTS;                                                   \
        path.count = count;                                                                    \
        if (prepared) {                                                                        \
            err = qmpc_##P##_path_prepare(&path, ARC, count + 1);                              \
        } else {                                                                               \
            err = qmpc_##P##_path_check(&path);                                                \
        }                                                                                      \
        pos[0] = (REAL)0.0;                                                                    \
        pos[1] = (REAL)0.1;                                                                    \
        pos[2] = (REAL)2.0;                                                                    \
        if (err == 0) {                                                                        \
            err = qmpc_##P##_guidance_init(&g, &path, pos);                                    \
        }                                                                                      \
        for (k = 0; k < updates && err == 0; ++k) {                                            \
            err = qmpc_##P##_guidance_update(&g, &path, pos, (REAL)L, &out);                   \
            if (err != 0) {                                                                    \
                break;                                                                         \
            }                                                                                  \
            for (i = 0; i < 3; ++i) {                                                          \
                vtp_sum += (double)out.vtp[i];                                                 \
                pos[i] = (REAL)(pos[i] + (REAL)0.3 * (out.vtp[i] - pos[i]));                   \
            }                                                                                  \
            progress = (double)out.progress;                                                   \
        }                                                                                      \
        printf("progress %.17g vtp_sum %.17g error %d\n", progress, vtp_sum, err);             \
        return err;                                                                            \
    }

DEFINE_FLY(f32, float, pts32, arc32)
DEFINE_FLY(f64, double, pts64, arc64)

int main(int argc, char **argv)
{
    int count, updates, prepared;
    double spacing, wiggle, L;
    if (argc != 8) {
        fprintf(stderr, "usage: poly_window f32|f64 COUNT SPACING WIGGLE L UPDATES PREPARED\n");
        return 2;
    }
    count = atoi(argv[2]);
    spacing = atof(argv[3]);
    wiggle = atof(argv[4]);
    L = atof(argv[5]);
    updates = atoi(argv[6]);
    prepared = atoi(argv[7]);
    if (count < 2 || count > MAX_POINTS || updates < 0) {
        fprintf(stderr, "poly_window: COUNT in [2, %d], UPDATES >= 0\n", MAX_POINTS);
        return 2;
    }
    if (strcmp(argv[1], "f32") == 0) {
        return fly_f32(count, spacing, wiggle, L, updates, prepared) ? 1 : 0;
    }
    if (strcmp(argv[1], "f64") == 0) {
        return fly_f64(count, spacing, wiggle, L, updates, prepared) ? 1 : 0;
    }
    fprintf(stderr, "poly_window: precision f32 or f64\n");
    return 2;
}
