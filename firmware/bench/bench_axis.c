/* bench_axis: timing / instruction-count harness for the generated per-axis solvers.
 *
 * Build (the drop in generated/ holds four instances: qmpc_report_f64, qmpc_report_f32 = the
 * report's cost in double / float; qmpc_smooth_f64, qmpc_smooth_f32 = plus the flight jerk
 * weight):
 *   gcc -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src generated/src/\*.c \
 *       firmware/bench/bench_axis.c -lm
 *
 * Usage:
 *   bench_axis PROBLEMS.bin [--instances LIST] [--mode time|count] [--reps R]
 *              [--batch-reps B] [--warmup W] [--worst K] [--timings FILE] [--solutions FILE]
 *   LIST: comma-separated subset of report_f64,report_f32,smooth_f64,smooth_f32 (default: all
 *   four, in that order). The JSON is keyed by these names.
 *
 * PROBLEMS.bin is written by quadmpc_tools/bench/formats.py write_problems (little-endian):
 *   8 bytes magic "QMPCPRB1", uint32 M, uint32 F (= 10), then M records of F float64:
 *   p0, v0, a0, target, p_min, p_max, v_max, a_min, a_max, j_max  (+-inf allowed for p_min/p_max).
 * The float32 instances (f32, s32) get every field cast to float.
 *
 * --mode time (default), per instance:
 *   1. warm-up: W passes over all problems (records status, iterations, jerk of the last pass);
 *   2. single-solve timing: R passes; each solve is bracketed by its own pair of
 *      clock_gettime(CLOCK_MONOTONIC) calls (the pair's cost is measured and reported as
 *      timer overhead, not subtracted);
 *   3. batch timing: B passes of a plain loop over all problems with one clock read before and
 *      after, giving the mean solve time without timer overhead (wall: CLOCK_MONOTONIC, and
 *      CPU: CLOCK_PROCESS_CPUTIME_ID, which excludes time the process was preempted).
 *   Prints one JSON object on stdout.
 * --mode count: one pass of plain solves, no clock reads (for valgrind --tool=callgrind with
 *   --toggle-collect=qmpc_<instance>_axis_solve: instructions / M = instructions per solve).
 *
 * --timings FILE  (time mode) binary, per selected instance in the order given by --instances:
 *   M float64 single-shot latencies of pass 1 [ns], then M float64 per-problem minima over
 *   the R passes [ns].
 * --solutions FILE  binary, per selected instance in the order given by --instances:
 *   M*N float64 jerk (row-major, float32 widened), M int32 status, M int32 iterations.
 * (Readers: quadmpc_tools/bench/formats.py read_solutions, read_timings.)
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_common.h"
#include "qmpc.h"

#define NFIELDS 10
#define NSTATUS QMPC_STATUS_COUNT
#if QMPC_F64_N != QMPC_F32_N
#error "both precisions must share the horizon"
#endif
#define HORIZON QMPC_F64_N

#define NINST 4
static const char *const g_tags[NINST] = {"report_f64", "report_f32", "smooth_f64", "smooth_f32"};

typedef struct {
    int order[NINST];   /* selected instances (indices into g_tags), in output order */
    int n_inst;
    int count_mode;
    int reps, batch_reps, warmup, worst;
    const char *timings_path, *solutions_path;
} options_t;

static double *g_rec = 0;   /* M x NFIELDS */
static int g_m = 0;
static volatile double g_sink = 0.0;

static int64_t cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + (int64_t)ts.tv_nsec;
}

/* Percentile of sorted data, nearest-rank on (n - 1) * q with linear interpolation. */
static double percentile(const double *sorted, int n, double q)
{
    double pos, frac;
    int lo;
    if (n <= 0) {
        return 0.0;
    }
    pos = q * (double)(n - 1);
    lo = (int)floor(pos);
    if (lo >= n - 1) {
        return sorted[n - 1];
    }
    frac = pos - (double)lo;
    return sorted[lo] + frac * (sorted[lo + 1] - sorted[lo]);
}

static void print_dist_us(const char *name, const double *ns, int n, int trailing_comma)
{
    double *s = (double *)malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    double sum = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        s[i] = ns[i];
        sum += ns[i];
    }
    qsort(s, (size_t)n, sizeof(double), cmp_double);
    printf("    \"%s\": {\"n\": %d, \"mean_us\": %.6f, \"min_us\": %.6f, \"median_us\": %.6f, "
           "\"p90_us\": %.6f, \"p99_us\": %.6f, \"p999_us\": %.6f, \"max_us\": %.6f}%s\n",
           name, n, n ? sum / n * 1e-3 : 0.0, n ? s[0] * 1e-3 : 0.0, percentile(s, n, 0.5) * 1e-3,
           percentile(s, n, 0.9) * 1e-3, percentile(s, n, 0.99) * 1e-3,
           percentile(s, n, 0.999) * 1e-3, n ? s[n - 1] * 1e-3 : 0.0, trailing_comma ? "," : "");
    free(s);
}

/* Per-instance results collected for the report. */
typedef struct {
    double *single_ns;    /* M: pass-1 latencies */
    double *min_ns;       /* M: per-problem minimum over passes */
    double *all_ns;       /* M * reps */
    double batch_total_s, batch_cpu_s;
    double *jerk;         /* M * N */
    int *status, *iters;
} run_t;

static void run_alloc(run_t *r, int m, int reps)
{
    r->single_ns = (double *)calloc((size_t)m, sizeof(double));
    r->min_ns = (double *)calloc((size_t)m, sizeof(double));
    r->all_ns = (double *)calloc((size_t)m * (size_t)reps, sizeof(double));
    r->jerk = (double *)calloc((size_t)m * HORIZON, sizeof(double));
    r->status = (int *)calloc((size_t)m, sizeof(int));
    r->iters = (int *)calloc((size_t)m, sizeof(int));
    if (!r->single_ns || !r->min_ns || !r->all_ns || !r->jerk || !r->status || !r->iters) {
        fprintf(stderr, "bench_axis: out of memory\n");
        exit(2);
    }
}

/* One runner per instance X of precision P (types qmpc_P_*, functions qmpc_X_*); the macro
 * keeps the solve call direct (no function pointer). */
#define DEFINE_RUNNER(TAG, P)                                                                 \
    static void run_##TAG(const options_t *o, run_t *r)                                      \
    {                                                                                         \
        typedef qmpc_##P##_real REAL;                                                         \
        const int m = g_m;                                                                    \
        REAL *st = (REAL *)malloc(sizeof(REAL) * 3 * (size_t)m);                              \
        REAL *tg = (REAL *)malloc(sizeof(REAL) * (size_t)m);                                  \
        qmpc_##P##_axis_limits_t *lim =                                                       \
            (qmpc_##P##_axis_limits_t *)malloc(sizeof(*lim) * (size_t)m);                     \
        qmpc_##P##_axis_result_t res;                                                         \
        int i, k, rep;                                                                        \
        double acc = 0.0;                                                                     \
        if (!st || !tg || !lim) {                                                             \
            fprintf(stderr, "bench_axis: out of memory\n");                                   \
            exit(2);                                                                          \
        }                                                                                     \
        for (i = 0; i < m; ++i) {                                                             \
            const double *x = g_rec + (size_t)NFIELDS * i;                                    \
            st[3 * i] = (REAL)x[0];                                                           \
            st[3 * i + 1] = (REAL)x[1];                                                       \
            st[3 * i + 2] = (REAL)x[2];                                                       \
            tg[i] = (REAL)x[3];                                                               \
            lim[i].p_min = (REAL)x[4];                                                        \
            lim[i].p_max = (REAL)x[5];                                                        \
            lim[i].v_max = (REAL)x[6];                                                        \
            lim[i].a_min = (REAL)x[7];                                                        \
            lim[i].a_max = (REAL)x[8];                                                        \
            lim[i].j_max = (REAL)x[9];                                                        \
        }                                                                                     \
        if (o->count_mode) {                                                                  \
            for (i = 0; i < m; ++i) {                                                         \
                r->status[i] = (int)qmpc_##TAG##_axis_solve(st + 3 * i, tg[i], lim + i, &res); \
                r->iters[i] = res.iterations;                                                 \
                for (k = 0; k < HORIZON; ++k) {                                               \
                    r->jerk[(size_t)HORIZON * i + k] = (double)res.jerk[k];                   \
                }                                                                             \
            }                                                                                 \
        } else {                                                                              \
            for (rep = 0; rep < (o->warmup > 0 ? o->warmup : 1); ++rep) {                     \
                for (i = 0; i < m; ++i) {                                                     \
                    r->status[i] = (int)qmpc_##TAG##_axis_solve(st + 3 * i, tg[i], lim + i, &res); \
                    r->iters[i] = res.iterations;                                             \
                    for (k = 0; k < HORIZON; ++k) {                                           \
                        r->jerk[(size_t)HORIZON * i + k] = (double)res.jerk[k];               \
                    }                                                                         \
                }                                                                             \
            }                                                                                 \
            for (rep = 0; rep < o->reps; ++rep) {                                             \
                for (i = 0; i < m; ++i) {                                                     \
                    int64_t t0, t1;                                                           \
                    double dt;                                                                \
                    t0 = now_ns();                                                            \
                    qmpc_##TAG##_axis_solve(st + 3 * i, tg[i], lim + i, &res);                \
                    t1 = now_ns();                                                            \
                    dt = (double)(t1 - t0);                                                   \
                    acc += (double)res.jerk[0];                                               \
                    r->all_ns[(size_t)rep * m + i] = dt;                                      \
                    if (rep == 0) {                                                           \
                        r->single_ns[i] = dt;                                                 \
                        r->min_ns[i] = dt;                                                    \
                    } else if (dt < r->min_ns[i]) {                                           \
                        r->min_ns[i] = dt;                                                    \
                    }                                                                         \
                }                                                                             \
            }                                                                                 \
            {                                                                                 \
                const int64_t b0 = now_ns(), c0 = cpu_ns();                                   \
                for (rep = 0; rep < o->batch_reps; ++rep) {                                   \
                    for (i = 0; i < m; ++i) {                                                 \
                        qmpc_##TAG##_axis_solve(st + 3 * i, tg[i], lim + i, &res);            \
                        acc += (double)res.jerk[0];                                           \
                    }                                                                         \
                }                                                                             \
                r->batch_total_s = (double)(now_ns() - b0) * 1e-9;                            \
                r->batch_cpu_s = (double)(cpu_ns() - c0) * 1e-9;                              \
            }                                                                                 \
        }                                                                                     \
        g_sink += acc;                                                                        \
        free(st);                                                                             \
        free(tg);                                                                             \
        free(lim);                                                                            \
    }

DEFINE_RUNNER(report_f64, f64)
DEFINE_RUNNER(report_f32, f32)
DEFINE_RUNNER(smooth_f64, f64)
DEFINE_RUNNER(smooth_f32, f32)

static void run_instance(int which, const options_t *o, run_t *r)
{
    switch (which) {
    case 0: run_report_f64(o, r); break;
    case 1: run_report_f32(o, r); break;
    case 2: run_smooth_f64(o, r); break;
    default: run_smooth_f32(o, r); break;
    }
}

static void print_precision(const char *tag, const char *real, int max_iter, const options_t *o,
                            const run_t *r, int trailing_comma)
{
    const int m = g_m;
    int counts[NSTATUS + 1] = {0};
    int *hist = (int *)calloc((size_t)max_iter + 2, sizeof(int));
    int i, k, it_max = 0;
    long it_sum = 0;
    double *tmp = (double *)malloc(sizeof(double) * (size_t)(m > 0 ? m : 1));
    int *order = (int *)malloc(sizeof(int) * (size_t)(m > 0 ? m : 1));
    for (i = 0; i < m; ++i) {
        const int s = (r->status[i] >= 0 && r->status[i] < NSTATUS) ? r->status[i] : NSTATUS;
        const int it = r->iters[i];
        counts[s] += 1;
        hist[it < 0 ? 0 : (it > max_iter ? max_iter + 1 : it)] += 1;
        it_sum += it;
        if (it > it_max) {
            it_max = it;
        }
        tmp[i] = (double)it;
    }
    qsort(tmp, (size_t)m, sizeof(double), cmp_double);
    printf("  \"%s\": {\n    \"real\": \"%s\",\n    \"max_iter_cap\": %d,\n", tag, real, max_iter);
    printf("    \"status_counts\": {");
    for (i = 0; i <= NSTATUS; ++i) {
        printf("\"%s\": %d%s", i < NSTATUS ? qmpc_status_name(i) : "other", counts[i],
               i < NSTATUS ? ", " : "");
    }
    printf("},\n");
    printf("    \"iterations\": {\"mean\": %.4f, \"median\": %.1f, \"p99\": %.1f, \"p999\": %.1f, "
           "\"max\": %d, \"histogram\": [",
           m ? (double)it_sum / m : 0.0, percentile(tmp, m, 0.5), percentile(tmp, m, 0.99),
           percentile(tmp, m, 0.999), it_max);
    for (i = 0; i <= max_iter + 1; ++i) {
        printf("%d%s", hist[i], i <= max_iter ? ", " : "");
    }
    printf("],\n      \"worst\": [");
    /* top-K by iterations (stable: lowest index first among ties) */
    for (i = 0; i < m; ++i) {
        order[i] = i;
    }
    for (k = 0; k < o->worst && k < m; ++k) {
        int best = k, j;
        for (j = k + 1; j < m; ++j) {
            if (r->iters[order[j]] > r->iters[order[best]]
                || (r->iters[order[j]] == r->iters[order[best]] && order[j] < order[best])) {
                best = j;
            }
        }
        { const int t = order[k]; order[k] = order[best]; order[best] = t; }
        printf("%s{\"index\": %d, \"iterations\": %d, \"status\": %d}", k ? ", " : "", order[k],
               r->iters[order[k]], r->status[order[k]]);
    }
    printf("]},\n");
    if (!o->count_mode) {
        print_dist_us("single", r->single_ns, m, 1);
        print_dist_us("single_all_passes", r->all_ns, m * o->reps, 1);
        print_dist_us("per_problem_min", r->min_ns, m, 1);
        printf("    \"batch\": {\"passes\": %d, \"total_s\": %.6f, \"mean_us\": %.6f, "
               "\"cpu_s\": %.6f, \"mean_cpu_us\": %.6f},\n",
               o->batch_reps, r->batch_total_s,
               (m && o->batch_reps) ? r->batch_total_s * 1e6 / ((double)m * o->batch_reps) : 0.0,
               r->batch_cpu_s,
               (m && o->batch_reps) ? r->batch_cpu_s * 1e6 / ((double)m * o->batch_reps) : 0.0);
        /* slowest problems by per-problem minimum (interference removed) */
        for (i = 0; i < m; ++i) {
            order[i] = i;
        }
        printf("    \"slowest\": [");
        for (k = 0; k < o->worst && k < m; ++k) {
            int best = k, j;
            for (j = k + 1; j < m; ++j) {
                if (r->min_ns[order[j]] > r->min_ns[order[best]]) {
                    best = j;
                }
            }
            { const int t = order[k]; order[k] = order[best]; order[best] = t; }
            printf("%s{\"index\": %d, \"min_us\": %.4f, \"iterations\": %d, \"status\": %d}",
                   k ? ", " : "", order[k], r->min_ns[order[k]] * 1e-3, r->iters[order[k]],
                   r->status[order[k]]);
        }
        printf("],\n");
    }
    printf("    \"n\": %d\n  }%s\n", m, trailing_comma ? "," : "");
    free(hist);
    free(tmp);
    free(order);
}

static void write_binaries(const options_t *o, const run_t *runs)
{
    const int m = g_m;
    const int nr = o->n_inst;
    int j;
    if (o->timings_path && !o->count_mode) {
        FILE *f = fopen(o->timings_path, "wb");
        if (!f) {
            perror(o->timings_path);
            exit(2);
        }
        for (j = 0; j < nr; ++j) {
            fwrite(runs[j].single_ns, sizeof(double), (size_t)m, f);
            fwrite(runs[j].min_ns, sizeof(double), (size_t)m, f);
        }
        fclose(f);
    }
    if (o->solutions_path) {
        FILE *f = fopen(o->solutions_path, "wb");
        if (!f) {
            perror(o->solutions_path);
            exit(2);
        }
        for (j = 0; j < nr; ++j) {
            int i;
            fwrite(runs[j].jerk, sizeof(double), (size_t)m * HORIZON, f);
            for (i = 0; i < m; ++i) {
                const int32_t s = (int32_t)runs[j].status[i];
                fwrite(&s, sizeof s, 1, f);
            }
            for (i = 0; i < m; ++i) {
                const int32_t s = (int32_t)runs[j].iters[i];
                fwrite(&s, sizeof s, 1, f);
            }
        }
        fclose(f);
    }
}

static void load(const char *path)
{
    FILE *f = fopen(path, "rb");
    char magic[8];
    uint32_t hdr[2];
    size_t n;
    if (!f) {
        perror(path);
        exit(2);
    }
    if (fread(magic, 1, 8, f) != 8 || memcmp(magic, "QMPCPRB1", 8) != 0
        || fread(hdr, sizeof(uint32_t), 2, f) != 2 || hdr[1] != NFIELDS) {
        fprintf(stderr, "bench_axis: %s is not a quadmpc problem file\n", path);
        exit(2);
    }
    g_m = (int)hdr[0];
    n = (size_t)g_m * NFIELDS;
    g_rec = (double *)malloc(sizeof(double) * (n ? n : 1));
    if (!g_rec || fread(g_rec, sizeof(double), n, f) != n) {
        fprintf(stderr, "bench_axis: %s: truncated (expected %d records)\n", path, g_m);
        exit(2);
    }
    fclose(f);
}

static int parse_instances(const char *list, options_t *o)
{
    o->n_inst = parse_tag_list(list, g_tags, NINST, o->order);
    return o->n_inst > 0;
}

int main(int argc, char **argv)
{
    static const char *const reals[NINST] = {"double", "float", "double", "float"};
    options_t o;
    run_t runs[NINST];
    const char *path = 0;
    double ov_med = 0.0, ov_min = 0.0, ov_res = 0.0;
    int i, caps[NINST];
    caps[0] = qmpc_report_f64_max_iter;
    caps[1] = qmpc_report_f32_max_iter;
    caps[2] = qmpc_smooth_f64_max_iter;
    caps[3] = qmpc_smooth_f32_max_iter;
    if (qmpc_report_f64_horizon != HORIZON || qmpc_report_f32_horizon != HORIZON
        || qmpc_smooth_f64_horizon != HORIZON || qmpc_smooth_f32_horizon != HORIZON) {
        fprintf(stderr, "bench_axis: the instances' horizons differ from QMPC_F64_N\n");
        return 2;
    }
    memset(&o, 0, sizeof o);
    memset(runs, 0, sizeof runs);
    parse_instances("report_f64,report_f32,smooth_f64,smooth_f32", &o);
    o.reps = 3;
    o.batch_reps = 3;
    o.warmup = 1;
    o.worst = 10;
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : 0;
        if (strcmp(a, "--instances") == 0 && v) {
            if (!parse_instances(v, &o)) {
                fprintf(stderr, "bench_axis: --instances: comma-separated subset of "
                                "report_f64,report_f32,smooth_f64,smooth_f32, got %s\n", v);
                return 2;
            }
            ++i;
        } else if (strcmp(a, "--mode") == 0 && v) {
            o.count_mode = strcmp(v, "count") == 0;
            if (!o.count_mode && strcmp(v, "time") != 0) {
                fprintf(stderr, "bench_axis: --mode time|count\n");
                return 2;
            }
            ++i;
        } else if (strcmp(a, "--reps") == 0 && v) {
            o.reps = parse_int("bench_axis", v, a);
            ++i;
        } else if (strcmp(a, "--batch-reps") == 0 && v) {
            o.batch_reps = parse_int("bench_axis", v, a);
            ++i;
        } else if (strcmp(a, "--warmup") == 0 && v) {
            o.warmup = parse_int("bench_axis", v, a);
            ++i;
        } else if (strcmp(a, "--worst") == 0 && v) {
            o.worst = parse_int("bench_axis", v, a);
            ++i;
        } else if (strcmp(a, "--timings") == 0 && v) {
            o.timings_path = v;
            ++i;
        } else if (strcmp(a, "--solutions") == 0 && v) {
            o.solutions_path = v;
            ++i;
        } else if (a[0] != '-' && !path) {
            path = a;
        } else {
            fprintf(stderr, "usage: %s PROBLEMS.bin [--instances report_f64,report_f32,"
                            "smooth_f64,smooth_f32] "
                            "[--mode time|count] [--reps R] [--batch-reps B] [--warmup W] "
                            "[--worst K] [--timings FILE] [--solutions FILE]\n", argv[0]);
            return 2;
        }
    }
    if (!path) {
        fprintf(stderr, "bench_axis: missing PROBLEMS.bin\n");
        return 2;
    }
    if (o.reps < 1) {
        o.reps = 1;
    }
    load(path);
    for (i = 0; i < o.n_inst; ++i) {
        run_alloc(&runs[i], g_m, o.reps);
    }
    if (!o.count_mode) {
        timer_overhead(&ov_med, &ov_min, &ov_res);
    }
    for (i = 0; i < o.n_inst; ++i) {
        run_instance(o.order[i], &o, &runs[i]);
    }
    printf("{\n  \"harness\": \"bench_axis\",\n  \"mode\": \"%s\",\n  \"problems\": %d,\n"
           "  \"horizon\": %d,\n  \"dt\": %.17g,\n  \"drop_version\": \"%s\",\n"
           "  \"drop_content_hash\": \"%s\",\n", o.count_mode ? "count" : "time", g_m, HORIZON,
           qmpc_report_f64_dt, qmpc_version_string, qmpc_content_hash);
#ifdef __VERSION__
    printf("  \"compiler\": \"%s\",\n", __VERSION__);
#endif
#ifdef __OPTIMIZE__
    printf("  \"optimized\": true,\n");
#endif
    if (!o.count_mode) {
        printf("  \"passes\": {\"warmup\": %d, \"single\": %d, \"batch\": %d},\n", o.warmup, o.reps,
               o.batch_reps);
        printf("  \"timer\": {\"clock\": \"CLOCK_MONOTONIC\", \"resolution_ns\": %.1f, "
               "\"overhead_median_ns\": %.1f, \"overhead_min_ns\": %.1f},\n", ov_res, ov_med, ov_min);
    }
    for (i = 0; i < o.n_inst; ++i) {
        const int k = o.order[i];
        print_precision(g_tags[k], reals[k], caps[k], &o, &runs[i], i + 1 < o.n_inst);
    }
    printf("}\n");
    write_binaries(&o, runs);
    fflush(stdout);
    return g_sink == 12345.6789 ? 1 : 0;   /* keeps the accumulator observable */
}
