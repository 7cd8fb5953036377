/* Dense search for the worst-case iteration count of the generated axis solvers over the
 * supported parameter box (docs/worst-case.md): random sampling plus a greedy local search
 * from the worst samples. Prints one JSON object. Usage: worst_case [samples] [seed]. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"

#define NPAR 10   /* p0 v0 a0 target p_min p_max v_max a_min a_max j_max */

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

static int iterations(int inst, const double u[NPAR], int *status)
{
    double st[3], tgt, lim[6];
    decode(u, st, &tgt, lim);
    if (inst == 0 || inst == 2) {
        qmpc_f64_axis_limits_t l = {lim[0], lim[1], lim[2], lim[3], lim[4], lim[5]};
        qmpc_f64_axis_result_t r;
        if (inst == 0) {
            *status = (int)qmpc_f64_axis_solve(st, tgt, &l, &r);
        } else {
            *status = (int)qmpc_s64_axis_solve(st, tgt, (const qmpc_s64_axis_limits_t *)&l,
                                               (qmpc_s64_axis_result_t *)&r);
        }
        return r.iterations;
    } else {
        float s32[3] = {(float)st[0], (float)st[1], (float)st[2]};
        qmpc_f32_axis_limits_t l = {(float)lim[0], (float)lim[1], (float)lim[2], (float)lim[3],
                                    (float)lim[4], (float)lim[5]};
        qmpc_f32_axis_result_t r;
        if (inst == 1) {
            *status = (int)qmpc_f32_axis_solve(s32, (float)tgt, &l, &r);
        } else {
            *status = (int)qmpc_s32_axis_solve(s32, (float)tgt, (const qmpc_s32_axis_limits_t *)&l,
                                               (qmpc_s32_axis_result_t *)&r);
        }
        return r.iterations;
    }
}

/* `worst_case solve INSTANCE p0 v0 a0 target p_min p_max v_max a_min a_max j_max`: one solve
 * (for instruction counting with callgrind --toggle-collect=qmpc_*_axis_solve). */
static int solve_once(int argc, char **argv)
{
    const char *names[4] = {"f64", "f32", "s64", "s32"};
    double x[NPAR], st[3], u[NPAR];
    int inst, i, status = 0, it = 0;
    if (argc != 13) {
        fprintf(stderr, "usage: worst_case solve f64|f32|s64|s32 p0 v0 a0 target p_min p_max "
                        "v_max a_min a_max j_max\n");
        return 2;
    }
    for (inst = 0; inst < 4 && strcmp(argv[2], names[inst]) != 0; ++inst) {
    }
    if (inst == 4) {
        fprintf(stderr, "unknown instance %s\n", argv[2]);
        return 2;
    }
    for (i = 0; i < NPAR; ++i) {
        x[i] = strtod(argv[3 + i], 0);
    }
    st[0] = x[0];
    st[1] = x[1];
    st[2] = x[2];
    (void)st;
    (void)u;
    if (inst == 0 || inst == 2) {
        qmpc_f64_axis_limits_t l = {x[4], x[5], x[6], x[7], x[8], x[9]};
        qmpc_f64_axis_result_t r;
        status = inst == 0 ? (int)qmpc_f64_axis_solve(x, x[3], &l, &r)
                           : (int)qmpc_s64_axis_solve(x, x[3], (const qmpc_s64_axis_limits_t *)&l,
                                                      (qmpc_s64_axis_result_t *)&r);
        it = r.iterations;
    } else {
        float s32[3] = {(float)x[0], (float)x[1], (float)x[2]};
        qmpc_f32_axis_limits_t l = {(float)x[4], (float)x[5], (float)x[6], (float)x[7],
                                    (float)x[8], (float)x[9]};
        qmpc_f32_axis_result_t r;
        status = inst == 1 ? (int)qmpc_f32_axis_solve(s32, (float)x[3], &l, &r)
                           : (int)qmpc_s32_axis_solve(s32, (float)x[3],
                                                      (const qmpc_s32_axis_limits_t *)&l,
                                                      (qmpc_s32_axis_result_t *)&r);
        it = r.iterations;
    }
    printf("{\"instance\": \"%s\", \"status\": %d, \"iterations\": %d}\n", names[inst], status, it);
    return 0;
}

int main(int argc, char **argv)
{
    const char *names[4] = {"f64", "f32", "s64", "s32"};
    if (argc > 1 && strcmp(argv[1], "solve") == 0) {
        return solve_once(argc, argv);
    }
    long samples = argc > 1 ? atol(argv[1]) : 1000000;
    unsigned long long seed = argc > 2 ? strtoull(argv[2], 0, 10) : 1;
    int inst;
    printf("{\"samples\": %ld, \"seed\": %llu, \"max_iter_cap\": %d, \"instances\": {", samples,
           seed, qmpc_f64_max_iter);
    for (inst = 0; inst < 4; ++inst) {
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
            printf("%s\"%s\": {\"mean\": %.4f, \"worst\": %d, \"at_cap_in_sampling\": %ld, "
                   "\"worst_problem\": {\"state\": [%.17g, %.17g, %.17g], \"target\": %.17g, "
                   "\"limits\": [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g]}, \"histogram\": [",
                   inst ? ", " : "", names[inst], sum / (double)samples, best, n_cap, st[0], st[1],
                   st[2], tgt, lim[0], lim[1], lim[2], lim[3], lim[4], lim[5]);
            for (i = 0; i <= best && i < 256; ++i) {
                printf("%s%ld", i ? ", " : "", hist[i]);
            }
            printf("]}");
        }
    }
    printf("}}\n");
    return 0;
}
