/* Host driver for the sanitizer test: random, boundary and invalid problems through both
 * precisions of the report-cost instance; exits non-zero if any output is non-finite or out of the jerk box. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "qmpc.h"

static double uniform(unsigned *seed, double lo, double hi)
{
    *seed = *seed * 1103515245u + 12345u;
    return lo + (hi - lo) * ((*seed >> 8) & 0xFFFFFF) / (double)0xFFFFFF;
}

#define CHECK_RESULT(res, jmax)                                                         \
    do {                                                                                \
        int k_;                                                                         \
        for (k_ = 0; k_ < QMPC_F64_N; ++k_) {                                           \
            if (!isfinite((res).jerk[k_]) || !isfinite((res).position[k_])              \
                || !isfinite((res).velocity[k_]) || !isfinite((res).acceleration[k_])   \
                || fabs((double)(res).jerk[k_]) > (jmax) * (1 + 1e-6)) {                \
                fprintf(stderr, "bad output at case %d: st %.17g %.17g %.17g tgt %.17g lim %.17g %.17g %.17g %.17g %.17g %.17g jerk[%d]=%.17g status %d\n", i, st[0], st[1], st[2], tgt, lim[0], lim[1], lim[2], lim[3], lim[4], lim[5], k_, (double)(res).jerk[k_], (int)(res).status); \
                return 1;                                                               \
            }                                                                           \
        }                                                                               \
    } while (0)

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 20000;
    int i, counts[2][QMPC_STATUS_COUNT] = {{0}};
    unsigned seed = 12345u;
    const double specials[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, 0.0};
    for (i = 0; i < n; ++i) {
        double st[3], tgt, lim[6];
        qmpc_f64_axis_limits_t l64;
        qmpc_f32_axis_limits_t l32;
        qmpc_f64_axis_result_t r64;
        qmpc_f32_axis_result_t r32;
        float st32[3];
        lim[0] = uniform(&seed, -20, -1);
        lim[1] = uniform(&seed, 1, 20);
        lim[2] = uniform(&seed, 0, 6);
        lim[3] = uniform(&seed, -9, 0);
        lim[4] = uniform(&seed, 0, 9);
        lim[5] = uniform(&seed, 0, 80);
        st[0] = uniform(&seed, -25, 25);
        st[1] = uniform(&seed, -10, 10);
        st[2] = uniform(&seed, -12, 12);
        tgt = uniform(&seed, -60, 60);
        if (i % 10 == 0) {   /* poison one input */
            int which = (int)uniform(&seed, 0, 9.99);
            double v = specials[(int)uniform(&seed, 0, 5.99)];
            if (which < 3) st[which] = v; else if (which == 3) tgt = v; else lim[which - 4] = v;
        }
        l64.p_min = lim[0]; l64.p_max = lim[1]; l64.v_max = lim[2];
        l64.a_min = lim[3]; l64.a_max = lim[4]; l64.j_max = lim[5];
        l32.p_min = (float)lim[0]; l32.p_max = (float)lim[1]; l32.v_max = (float)lim[2];
        l32.a_min = (float)lim[3]; l32.a_max = (float)lim[4]; l32.j_max = (float)lim[5];
        st32[0] = (float)st[0]; st32[1] = (float)st[1]; st32[2] = (float)st[2];
        counts[0][qmpc_report_f64_axis_solve(st, tgt, &l64, &r64)]++;
        counts[1][qmpc_report_f32_axis_solve(st32, (float)tgt, &l32, &r32)]++;
        CHECK_RESULT(r64, (isfinite(lim[5]) && lim[5] > 0) ? lim[5] : 0.0);
        CHECK_RESULT(r32, (isfinite(lim[5]) && lim[5] > 0) ? lim[5] : 0.0);
    }
    for (i = 0; i < QMPC_STATUS_COUNT; ++i) {
        printf("%s f64=%d f32=%d\n", qmpc_status_name(i), counts[0][i], counts[1][i]);
    }
    return 0;
}
