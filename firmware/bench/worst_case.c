/* Dense search for the worst-case iteration count of the generated axis solvers over the
 * supported parameter box (docs/worst-case.md): random sampling plus a greedy local search
 * from the worst samples. Prints one JSON object keyed by instance (report_f64, report_f32,
 * smooth_f64, smooth_f32). Usage: worst_case [samples] [seed].
 *
 * Build: gcc -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src \
 *            generated/src/\*.c firmware/bench/worst_case.c -lm -o worst_case */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"

#define NPAR 10   /* p0 v0 a0 target p_min p_max v_max a_min a_max j_max */
#define NINST 4

static const char *const NAMES[NINST] = {"report_f64", "report_f32", "smooth_f64", "smooth_f32"};

typedef struct { double lo, hi; } range_t;

/* The supported box. Relative quantities (p0, target, bounds) are sampled relative to 0. */
static const range_t BOX[NPAR] = {
    {-100, 100},   /* p0 */
    {-2, 2},       /* v0 in units of v_max */
    {-1.5, 1.5},   /* a0 in units of the acceleration box half-width, around its centre */
    {-200, 200},   /* target */
    {1, 100},      /* p0 - p_min (or +INF when sampled >= 90) */
    {1, 100},      /* p_max - p0 (or +INF when sampled >= 90) */
    {0.5, 20},     /* v_max */
    {1, 15},       /* -a_min */
    {1, 15},       /* a_max */
    {1, 200},      /* j_max */
};

static unsigned long long rng_state;
static double uniform01(void)
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* Map unit-cube coordinates to a problem. */
static void decode(const double u[NPAR], double st[3], double *tgt, double lim[6])
{
    double x[NPAR];
    int i;
    for (i = 0; i < NPAR; ++i) {
        x[i] = BOX[i].lo + (BOX[i].hi - BOX[i].lo) * u[i];
    }
    lim[2] = x[6];
    lim[3] = -x[7];
    lim[4] = x[8];
    lim[5] = x[9];
    st[0] = x[0];
    st[1] = x[1] * lim[2];
    st[2] = 0.5 * (lim[3] + lim[4]) + x[2] * 0.5 * (lim[4] - lim[3]);
    *tgt = x[3];
    lim[0] = x[4] >= 90 ? -INFINITY : x[0] - x[4];
    lim[1] = x[5] >= 90 ? INFINITY : x[0] + x[5];
}

/* A double as JSON: %.17g, with infinite position limits as Infinity / -Infinity (what
 * Python's json module reads; %g would print "inf"). */
static void print_num(const char *sep, double x)
{
    if (isinf(x)) {
        printf("%s%sInfinity", sep, x < 0 ? "-" : "");
    } else {
        printf("%s%.17g", sep, x);
    }
}

static int max_iter_of(int inst)
{
    switch (inst) {
    case 0: return qmpc_report_f64_max_iter;
    case 1: return qmpc_report_f32_max_iter;
    case 2: return qmpc_smooth_f64_max_iter;
    default: return qmpc_smooth_f32_max_iter;
    }
}

/* One solve of instance `inst` (index into NAMES); float32 instances get every value cast. */
static int solve(int inst, const double st[3], double tgt, const double lim[6], int *status)
{
    if (inst == 0 || inst == 2) {
        const qmpc_f64_axis_limits_t l = {lim[0], lim[1], lim[2], lim[3], lim[4], lim[5]};
        qmpc_f64_axis_result_t r;
        *status = inst == 0 ? (int)qmpc_report_f64_axis_solve(st, tgt, &l, &r)
                            : (int)qmpc_smooth_f64_axis_solve(st, tgt, &l, &r);
        return r.iterations;
    } else {
        const float s32[3] = {(float)st[0], (float)st[1], (float)st[2]};
        const qmpc_f32_axis_limits_t l = {(float)lim[0], (float)lim[1], (float)lim[2],
                                          (float)lim[3], (float)lim[4], (float)lim[5]};
        qmpc_f32_axis_result_t r;
        *status = inst == 1 ? (int)qmpc_report_f32_axis_solve(s32, (float)tgt, &l, &r)
                            : (int)qmpc_smooth_f32_axis_solve(s32, (float)tgt, &l, &r);
        return r.iterations;
    }
}

static int iterations(int inst, const double u[NPAR], int *status)
{
    double st[3], tgt, lim[6];
    decode(u, st, &tgt, lim);
    return solve(inst, st, tgt, lim, status);
}

/* `worst_case solve INSTANCE p0 v0 a0 target p_min p_max v_max a_min a_max j_max`: one solve
 * (for instruction counting with callgrind --toggle-collect=qmpc_<instance>_axis_solve). */
static int solve_once(int argc, char **argv)
{
    double x[NPAR];
    int inst, i, status = 0, it;
    if (argc != 13) {
        fprintf(stderr, "usage: worst_case solve report_f64|report_f32|smooth_f64|smooth_f32 "
                        "p0 v0 a0 target p_min p_max v_max a_min a_max j_max\n");
        return 2;
    }
    for (inst = 0; inst < NINST && strcmp(argv[2], NAMES[inst]) != 0; ++inst) {
    }
    if (inst == NINST) {
        fprintf(stderr, "unknown instance %s\n", argv[2]);
        return 2;
    }
    for (i = 0; i < NPAR; ++i) {
        x[i] = strtod(argv[3 + i], 0);
    }
    it = solve(inst, x, x[3], x + 4, &status);
    printf("{\"instance\": \"%s\", \"status\": %d, \"iterations\": %d}\n", NAMES[inst], status,
           it);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "solve") == 0) {
        return solve_once(argc, argv);
    }
    long samples = argc > 1 ? atol(argv[1]) : 1000000;
    unsigned long long seed = argc > 2 ? strtoull(argv[2], 0, 10) : 1;
    int inst, cap = max_iter_of(0);
    for (inst = 1; inst < NINST; ++inst) {
        cap = max_iter_of(inst) > cap ? max_iter_of(inst) : cap;
    }
    printf("{\"samples\": %ld, \"seed\": %llu, \"max_iter_cap\": %d, \"instances\": {", samples,
           seed, cap);
    for (inst = 0; inst < NINST; ++inst) {
        double best_u[NPAR], u[NPAR], cand[NPAR];
        long hist[256] = {0}, n_cap = 0, s;
        int best = -1, status, i, k, round;
        double sum = 0;
        rng_state = seed * 2654435761ULL + (unsigned long long)inst;
        for (s = 0; s < samples; ++s) {
            int it;
            for (i = 0; i < NPAR; ++i) {
                u[i] = uniform01();
            }
            it = iterations(inst, u, &status);
            sum += it;
            hist[it < 255 ? it : 255]++;
            n_cap += status == QMPC_MAX_ITER;
            if (it > best) {
                best = it;
                memcpy(best_u, u, sizeof u);
            }
        }
        /* greedy local search around the worst sample: shrinking random perturbations */
        for (round = 0; round < 20000; ++round) {
            const double scale = 0.2 * pow(0.9995, round);
            int it;
            for (k = 0; k < NPAR; ++k) {
                double v = best_u[k] + scale * (2 * uniform01() - 1);
                cand[k] = v < 0 ? 0 : (v > 1 ? 1 : v);
            }
            it = iterations(inst, cand, &status);
            if (it >= best) {
                best = it;
                memcpy(best_u, cand, sizeof cand);
            }
        }
        {
            double st[3], tgt, lim[6];
            decode(best_u, st, &tgt, lim);
            printf("%s\"%s\": {\"max_iter_cap\": %d, \"mean\": %.4f, \"worst\": %d, "
                   "\"at_cap_in_sampling\": %ld, \"worst_problem\": {\"state\": [",
                   inst ? ", " : "", NAMES[inst], max_iter_of(inst), sum / (double)samples, best,
                   n_cap);
            for (i = 0; i < 3; ++i) {
                print_num(i ? ", " : "", st[i]);
            }
            print_num("], \"target\": ", tgt);
            printf(", \"limits\": [");
            for (i = 0; i < 6; ++i) {
                print_num(i ? ", " : "", lim[i]);
            }
            printf("]}, \"histogram\": [");
            for (i = 0; i <= best && i < 256; ++i) {
                printf("%s%ld", i ? ", " : "", hist[i]);
            }
            printf("]}");
        }
    }
    printf("}}\n");
    return 0;
}
