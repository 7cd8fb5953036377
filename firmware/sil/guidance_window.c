/* guidance_window: one float32 guidance update on a prepared polyline, measured on the target
 * (docs/guidance.md, "Bounded polylines"; `make -C firmware icount-guidance`).
 *
 * Usage: guidance_window PARAMS [OUTPUT]
 *   PARAMS: a text file "COUNT SPACING WIGGLE L UPDATES": a zig-zag of COUNT points SPACING m
 *   apart along x, alternating WIGGLE m in y, at z = 2 (open), prepared with
 *   qmpc_f32_path_prepare. A kinematic vehicle starts 0.1 m beside point 0 and moves 0.3 of
 *   the way to the VTP per update (as firmware/bench/poly_window.c on the host).
 *   OUTPUT (optional): one line "progress <p> vtp_sum <s> error <e>" (%.9g).
 * Each of the UPDATES updates runs inside REPLAY_MEASURE, after the empty calibration window,
 * so `fwtool icount --entry qmpc_f32_guidance_update` reports instructions per update; the
 * path construction, the prepare and guidance_init run outside the windows.
 * The dense case (SPACING 0.0005, L 0.25: the exit lies 500 segments ahead) reaches the window
 * bound in every search: the worst update of the default build, whatever the path.
 */
#include <stdio.h>
#include <string.h>

#include "qmpc_f32_guidance.h"
#include "replay_platform.h"

#define MAX_POINTS 40000

static float points[MAX_POINTS][3];
static float arc[MAX_POINTS + 1];

int main(int argc, char **argv)
{
    qmpc_f32_path_t path;
    qmpc_f32_guidance_t g;
    qmpc_f32_vtp_t out;
    float pos[3];
    double spacing, wiggle, L, vtp_sum = 0.0, progress = 0.0;
    int count, updates, i, k, err;
    uint32_t stack = 0;
    FILE *f;
    if (argc < 2 || (f = fopen(argv[1], "r")) == 0) {
        fprintf(stderr, "usage: guidance_window PARAMS [OUTPUT]\n");
        return 2;
    }
    k = fscanf(f, "%d %lf %lf %lf %d", &count, &spacing, &wiggle, &L, &updates);
    fclose(f);
    if (k != 5 || count < 2 || count > MAX_POINTS || updates < 0) {
        fprintf(stderr, "guidance_window: PARAMS needs COUNT (2..%d) SPACING WIGGLE L UPDATES\n",
                MAX_POINTS);
        return 2;
    }
    for (i = 0; i < count; ++i) {
        points[i][0] = (float)(spacing * i);
        points[i][1] = (float)((i % 2) ? wiggle : 0.0);
        points[i][2] = 2.0f;
    }
    memset(&path, 0, sizeof path);
    path.kind = QMPC_PATH_POLYLINE;
    path.points = (const float(*)[3])points;
    path.count = count;
    pos[0] = 0.0f;
    pos[1] = 0.1f;
    pos[2] = 2.0f;
    /* calibration window: the bracket with no call inside */
    REPLAY_MEASURE((void)0, &stack);
    err = qmpc_f32_path_prepare(&path, arc, count + 1);
    if (err == 0) {
        err = qmpc_f32_guidance_init(&g, &path, pos);
    }
    for (k = 0; k < updates && err == 0; ++k) {
        REPLAY_MEASURE(err = qmpc_f32_guidance_update(&g, &path, pos, (float)L, &out), &stack);
        if (err != 0) {
            break;
        }
        for (i = 0; i < 3; ++i) {
            vtp_sum += (double)out.vtp[i];
            pos[i] = pos[i] + 0.3f * (out.vtp[i] - pos[i]);
        }
        progress = (double)out.progress;
    }
    if (argc > 2 && (f = fopen(argv[2], "w")) != 0) {
        fprintf(f, "progress %.9g vtp_sum %.9g error %d\n", progress, vtp_sum, err);
        fclose(f);
    }
    return err == 0 ? 0 : 1;
}
