/* bench_flight: timing / instruction-count harness for the generated C flight step
 * (qmpc_<instance>_flight_step: NLGL guidance + 3 axis solves + thrust/body-rate map).
 *
 * Build:
 *   gcc -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src generated/src/\*.c \
 *       firmware/bench/bench_flight.c -lm
 *
 * Usage:
 *   bench_flight FLIGHTS.bin [--instances LIST] [--mode time|count] [--reps R] [--warmup W]
 *                [--timings FILE] [--outputs FILE]
 *   LIST: comma-separated subset of smooth_f32,smooth_f64,report_f32,report_f64 (default
 *   smooth_f32,smooth_f64). The JSON is keyed by these names.
 *   count mode: [--count-top K] [--count-stride S]  (defaults 20, 10)
 *
 * FLIGHTS.bin is written by quadmpc_tools/bench/formats.py write_flights (little-endian): the
 * inputs of every flight-step call of recorded closed-loop flights (docs/benchmark.md):
 *   8 bytes magic "QMPCFLT6", uint32 flight count F, uint32 0; then per flight:
 *   int32 kind, clockwise, count, closed, steps, 0
 *   float64 origin[3], direction[3], length, radius, amplitude, wavelength, corner_tolerance
 *   float64 points[count][3]                                     (polyline vertices)
 *   float64 axis limits[3][6] (p_min, p_max, v_max, a_min, a_max, j_max), then the 23
 *           scalars of the config in CONFIG_SCALARS order (yaw_mode as a float64)
 *   float64 initial position[3]                                  (qmpc_<p>_guidance_init)
 *   float64 state[steps][18]: p[3], v[3], a[3], R[3][3] row-major (what the controller saw)
 * The float32 instances get every field cast to float (as the Python Controller does). Each
 * flight's path is checked once with qmpc_<p>_path_check() (a polyline is then prepared with
 * qmpc_<p>_path_prepare(), as the Controller does) and its config once with
 * qmpc_<p>_flight_config_check() (the step trusts a checked config); a flight that fails
 * either is skipped and counted in path_errors / config_errors.
 *
 * Replay: the flight step is stateful through the guidance progress and the flight memory, so
 * each pass starts with qmpc_<p>_guidance_init() at the initial position and
 * qmpc_<p>_flight_memory_reset(), then feeds the recorded states in order; every pass
 * computes the same commands.
 *
 * --mode time (default), per instance: W warm-up passes (the last one records the outputs),
 *   then R timed passes; each flight_step call is bracketed by its own pair of
 *   clock_gettime(CLOCK_MONOTONIC) calls (the pair's cost is reported, not subtracted).
 * --mode count: no clock reads; for valgrind --tool=callgrind
 *   --toggle-collect=bench_measured_step_<instance> --dump-after=bench_dump_point (one instance
 *   per run). Pass 1 calls every step through bench_measured_step_<instance>() (a noinline tail
 *   call of qmpc_<instance>_flight_step) and calls bench_dump_point() after each flight: one
 *   dump per flight,
 *   i.e. the exact instruction total of each flight's steps. Pass 2 replays all flights again
 *   but calls only the selected steps through the wrapper, with bench_dump_point() after each:
 *   one dump per selected step. Selected: the --count-top K steps with the most solver
 *   iterations (sum over the axes, from pass 1) and every --count-stride S-th step. The JSON
 *   lists the selected global step indices in dump order.
 *
 * --timings FILE  (time mode) per selected instance, in order: S float64 latencies of the first
 *   timed pass [ns], then S float64 per-step minima over the R passes [ns] (S = all steps of
 *   all flights, in file order).
 * --outputs FILE  per selected instance: S records of 14 float64: thrust, body_rates[3],
 *   jerk[3], vtp[3], status, iterations (sum over the three axes), error (qmpc_error_t),
 *   health (QMPC_HEALTH_* bits).
 * (Readers: quadmpc_tools/bench/formats.py read_flight_outputs, read_timings.)
 * Prints one JSON object on stdout: per instance path_errors, config_errors, status_counts,
 * error_steps (steps whose command reports an error) and health_counts (steps per health bit).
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

#define NSTATE 18
#define NOUT 14
#define NINST 4
#define NSTATUS QMPC_STATUS_COUNT
#define NHEALTH 6   /* QMPC_HEALTH_* bits reported */
#if QMPC_F64_N != QMPC_F32_N
#error "both precisions must share the horizon"
#endif
#define NSCALAR 23
#define NCFG (18 + NSCALAR)   /* axis-limit values + scalars of the flight config */

/* The scalars of qmpc_<p>_flight_config_t in file order (formats.py FLIGHT_CONFIG_FIELDS). */
#define CONFIG_SCALARS(X)                                                                      \
    X(0, g) X(1, lookahead) X(2, attitude_gain) X(3, cruise_speed) X(4, speed_floor)           \
    X(5, speed_margin) X(6, f_min) X(7, f_max) X(8, omega_max) X(9, rate_lead)                 \
    X(10, pos_blend) X(11, vel_blend) X(12, acc_blend) X(13, disturbance_gain)                 \
    X(14, damping_lead_v) X(15, damping_lead_a) X(16, ff_lead_v) X(17, ff_lead_a)              \
    X(19, yaw_gain) X(20, yaw_min_distance) X(21, yaw_rate_max) X(22, yaw_accel_max)
#define YAW_MODE_INDEX 18

typedef struct {
    int32_t kind, clockwise, count, closed, steps;
    double origin[3], direction[3], length, radius, amplitude, wavelength, corner_tolerance;
    double *points;        /* count x 3 */
    double limits[18], scalars[NSCALAR];
    double init_pos[3];
    double *state;         /* steps x NSTATE */
} flight_t;

typedef struct {
    int order[NINST], n_inst;
    int count_mode, reps, warmup, count_top, count_stride;
    const char *timings_path, *outputs_path;
} options_t;

typedef struct {
    double *single_ns, *min_ns, *out;
    int status_counts[NSTATUS + 1];
    int health_counts[NHEALTH];
    int path_errors, config_errors, error_steps;
    double wall_s;
} run_t;

static const char *const g_tags[NINST] = {"smooth_f32", "smooth_f64", "report_f32", "report_f64"};
static const uint32_t g_health_bits[NHEALTH] = {
    QMPC_HEALTH_THRUST_SATURATED, QMPC_HEALTH_RATES_SATURATED, QMPC_HEALTH_AXIS_INFEASIBLE,
    QMPC_HEALTH_AXIS_MAX_ITER, QMPC_HEALTH_DISTURBANCE_SATURATED, QMPC_HEALTH_PROGRESS_JUMP};
static const char *const g_health_names[NHEALTH] = {
    "thrust_saturated", "rates_saturated", "axis_infeasible", "axis_max_iter",
    "disturbance_saturated", "progress_jump"};
static flight_t *g_fl = 0;
static int g_nfl = 0, g_steps = 0;
static volatile double g_sink = 0.0;
static unsigned char *g_selected = 0;   /* count mode, pass 2: step goes through the wrapper */
static volatile int g_dumps = 0;

/* count mode: the only function callgrind collects in (--toggle-collect) and the dump points.
 * TAG is the instance (functions qmpc_TAG_*), P its precision (types qmpc_P_*). */
#define DEFINE_WRAPPER(TAG, P)                                                                 \
    __attribute__((noinline)) qmpc_status_t bench_measured_step_##TAG(                         \
        qmpc_##P##_flight_memory_t *m, qmpc_##P##_guidance_t *g, const qmpc_##P##_path_t *p,   \
        const qmpc_##P##_flight_config_t *c, const qmpc_##P##_flight_state_t *s,               \
        qmpc_##P##_flight_command_t *cmd)                                                      \
    {                                                                                          \
        return qmpc_##TAG##_flight_step(m, g, p, c, s, 0, cmd);                                \
    }
DEFINE_WRAPPER(smooth_f32, f32)
DEFINE_WRAPPER(smooth_f64, f64)
DEFINE_WRAPPER(report_f32, f32)
DEFINE_WRAPPER(report_f64, f64)

__attribute__((noinline)) void bench_dump_point(void)
{
    g_dumps += 1;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) {
        fprintf(stderr, "bench_flight: out of memory\n");
        exit(2);
    }
    return p;
}

static void read_exact(FILE *f, void *dst, size_t size, size_t n, const char *path)
{
    if (fread(dst, size, n, f) != n) {
        fprintf(stderr, "bench_flight: %s: truncated\n", path);
        exit(2);
    }
}

static void load(const char *path)
{
    FILE *f = fopen(path, "rb");
    char magic[8];
    uint32_t hdr[2];
    int i;
    if (!f) {
        perror(path);
        exit(2);
    }
    if (fread(magic, 1, 8, f) != 8 || memcmp(magic, "QMPCFLT6", 8) != 0
        || fread(hdr, sizeof(uint32_t), 2, f) != 2) {
        fprintf(stderr, "bench_flight: %s is not a quadmpc flight file\n", path);
        exit(2);
    }
    g_nfl = (int)hdr[0];
    g_fl = (flight_t *)xmalloc(sizeof(flight_t) * (size_t)g_nfl);
    for (i = 0; i < g_nfl; ++i) {
        flight_t *fl = &g_fl[i];
        int32_t h[6];
        double geo[11], cfg[NCFG];
        read_exact(f, h, sizeof(int32_t), 6, path);
        fl->kind = h[0];
        fl->clockwise = h[1];
        fl->count = h[2];
        fl->closed = h[3];
        fl->steps = h[4];
        if (fl->count < 0 || fl->steps < 0) {
            fprintf(stderr, "bench_flight: %s: bad flight header\n", path);
            exit(2);
        }
        read_exact(f, geo, sizeof(double), 11, path);
        memcpy(fl->origin, geo, sizeof fl->origin);
        memcpy(fl->direction, geo + 3, sizeof fl->direction);
        fl->length = geo[6];
        fl->radius = geo[7];
        fl->amplitude = geo[8];
        fl->wavelength = geo[9];
        fl->corner_tolerance = geo[10];
        fl->points = (double *)xmalloc(sizeof(double) * 3 * (size_t)fl->count);
        read_exact(f, fl->points, sizeof(double), 3 * (size_t)fl->count, path);
        read_exact(f, cfg, sizeof(double), NCFG, path);
        memcpy(fl->limits, cfg, sizeof fl->limits);
        memcpy(fl->scalars, cfg + 18, sizeof fl->scalars);
        read_exact(f, fl->init_pos, sizeof(double), 3, path);
        fl->state = (double *)xmalloc(sizeof(double) * NSTATE * (size_t)fl->steps);
        read_exact(f, fl->state, sizeof(double), NSTATE * (size_t)fl->steps, path);
        g_steps += fl->steps;
    }
    fclose(f);
}

#define SET_SCALAR(i, name) cfg.name = (real)fl->scalars[i];

/* One runner per instance (direct calls, no function pointers in the timed loop). */
#define DEFINE_FLIGHT(TAG, P)                                                                  \
    static void run_##TAG(const options_t *o, run_t *r)                                       \
    {                                                                                          \
        typedef qmpc_##P##_real real;                                                          \
        int f, base = 0, i, k, rep;                                                            \
        double acc = 0.0;                                                                      \
        const int64_t w0 = now_ns();                                                           \
        for (f = 0; f < g_nfl; ++f) {                                                          \
            const flight_t *fl = &g_fl[f];                                                     \
            qmpc_##P##_path_t path;                                                            \
            qmpc_##P##_flight_config_t cfg;                                                    \
            qmpc_##P##_guidance_t guid;                                                        \
            qmpc_##P##_flight_memory_t mem;                                                    \
            qmpc_##P##_flight_command_t cmd;                                                   \
            qmpc_##P##_flight_state_t *st = (qmpc_##P##_flight_state_t *)xmalloc(            \
                sizeof(*st) * (size_t)fl->steps);                                              \
            real(*pts)[3] = (real(*)[3])xmalloc(sizeof(real) * 3 * (size_t)fl->count);         \
            real *arc = 0;                                                                     \
            real init[3];                                                                      \
            const int passes = o->count_mode ? 1 : (o->warmup > 0 ? o->warmup : 1) + o->reps;  \
            const int pass2 = o->count_mode == 2;                                              \
            int path_ok, config_ok;                                                            \
            memset(&path, 0, sizeof path);                                                     \
            memset(&cfg, 0, sizeof cfg);                                                       \
            path.kind = fl->kind;                                                              \
            for (k = 0; k < 3; ++k) {                                                          \
                path.origin[k] = (real)fl->origin[k];                                          \
                path.direction[k] = (real)fl->direction[k];                                    \
                init[k] = (real)fl->init_pos[k];                                               \
            }                                                                                  \
            path.length = (real)fl->length;                                                    \
            path.radius = (real)fl->radius;                                                    \
            path.clockwise = fl->clockwise;                                                    \
            path.amplitude = (real)fl->amplitude;                                              \
            path.wavelength = (real)fl->wavelength;                                            \
            path.corner_tolerance = (real)fl->corner_tolerance;                                \
            for (i = 0; i < fl->count; ++i) {                                                  \
                for (k = 0; k < 3; ++k) {                                                      \
                    pts[i][k] = (real)fl->points[3 * i + k];                                   \
                }                                                                              \
            }                                                                                  \
            path.points = fl->count ? (const real(*)[3])pts : 0;                               \
            path.count = fl->count;                                                            \
            path.closed = fl->closed;                                                          \
            for (k = 0; k < 3; ++k) {                                                          \
                const double *l = fl->limits + 6 * k;                                          \
                cfg.axis[k].p_min = (real)l[0];                                                \
                cfg.axis[k].p_max = (real)l[1];                                                \
                cfg.axis[k].v_max = (real)l[2];                                                \
                cfg.axis[k].a_min = (real)l[3];                                                \
                cfg.axis[k].a_max = (real)l[4];                                                \
                cfg.axis[k].j_max = (real)l[5];                                                \
            }                                                                                  \
            CONFIG_SCALARS(SET_SCALAR)                                                         \
            cfg.yaw_mode = (int32_t)fl->scalars[YAW_MODE_INDEX];                               \
            for (i = 0; i < fl->steps; ++i) {                                                  \
                const double *x = fl->state + (size_t)NSTATE * i;                              \
                for (k = 0; k < 3; ++k) {                                                      \
                    st[i].p[k] = (real)x[k];                                                   \
                    st[i].v[k] = (real)x[3 + k];                                               \
                    st[i].a[k] = (real)x[6 + k];                                               \
                    st[i].R[k][0] = (real)x[9 + 3 * k];                                        \
                    st[i].R[k][1] = (real)x[10 + 3 * k];                                       \
                    st[i].R[k][2] = (real)x[11 + 3 * k];                                       \
                }                                                                              \
            }                                                                                  \
            path_ok = qmpc_##P##_path_check(&path) == QMPC_OK;                                 \
            if (path_ok && path.kind == QMPC_PATH_POLYLINE) {  /* as the Controller does */    \
                arc = (real *)xmalloc(sizeof(real) * ((size_t)fl->count + 1));                 \
                path_ok = qmpc_##P##_path_prepare(&path, arc, fl->count + 1) == QMPC_OK;       \
            }                                                                                  \
            config_ok = qmpc_##P##_flight_config_check(&cfg) == QMPC_OK; /* once per flight */ \
            if (!path_ok || !config_ok) {                                                      \
                r->path_errors += !path_ok;                                                    \
                r->config_errors += !config_ok;                                                \
                base += fl->steps;                                                             \
                free(st);                                                                      \
                free(pts);                                                                     \
                free(arc);                                                                     \
                continue;                                                                      \
            }                                                                                  \
            for (rep = 0; rep < passes; ++rep) {                                               \
                const int timed = !o->count_mode && rep >= passes - o->reps;                   \
                const int first_timed = timed && rep == passes - o->reps;                      \
                const int record = o->count_mode || rep == passes - o->reps - 1;               \
                qmpc_##P##_guidance_init(&guid, &path, init);                                  \
                qmpc_##P##_flight_memory_reset(&mem);                                          \
                for (i = 0; i < fl->steps; ++i) {                                              \
                    qmpc_status_t s;                                                           \
                    if (o->count_mode) {                                                       \
                        if (!pass2 || g_selected[base + i]) {                                  \
                            s = bench_measured_step_##TAG(&mem, &guid, &path, &cfg, &st[i], \
                                                          &cmd);                               \
                            if (pass2) {                                                       \
                                bench_dump_point();                                            \
                            }                                                                  \
                        } else {                                                               \
                            s = qmpc_##TAG##_flight_step(&mem, &guid, &path, &cfg, &st[i], 0, &cmd);    \
                        }                                                                      \
                    } else if (timed) {                                                        \
                        int64_t t0, t1;                                                        \
                        double dt;                                                             \
                        t0 = now_ns();                                                         \
                        s = qmpc_##TAG##_flight_step(&mem, &guid, &path, &cfg, &st[i], 0, &cmd);         \
                        t1 = now_ns();                                                         \
                        dt = (double)(t1 - t0);                                                \
                        if (first_timed) {                                                     \
                            r->single_ns[base + i] = dt;                                       \
                            r->min_ns[base + i] = dt;                                          \
                        } else if (dt < r->min_ns[base + i]) {                                 \
                            r->min_ns[base + i] = dt;                                          \
                        }                                                                      \
                    } else {                                                                   \
                        s = qmpc_##TAG##_flight_step(&mem, &guid, &path, &cfg, &st[i], 0, &cmd);         \
                    }                                                                          \
                    acc += (double)cmd.thrust;                                                 \
                    if (record && !pass2) {                                                    \
                        double *y = r->out + (size_t)NOUT * (base + i);                        \
                        y[0] = (double)cmd.thrust;                                             \
                        for (k = 0; k < 3; ++k) {                                              \
                            y[1 + k] = (double)cmd.body_rates[k];                              \
                            y[4 + k] = (double)cmd.jerk[k];                                    \
                            y[7 + k] = (double)cmd.vtp.vtp[k];                                 \
                        }                                                                      \
                        y[10] = (double)s;                                                     \
                        y[11] = (double)(cmd.axis[0].iterations + cmd.axis[1].iterations       \
                                         + cmd.axis[2].iterations);                            \
                        y[12] = (double)cmd.error;                                             \
                        y[13] = (double)cmd.health;                                            \
                        r->status_counts[((int)s >= 0 && (int)s < NSTATUS) ? (int)s : NSTATUS] \
                            += 1;                                                              \
                        r->error_steps += cmd.error != QMPC_OK;                                \
                        for (k = 0; k < NHEALTH; ++k) {                                        \
                            r->health_counts[k] += (cmd.health & g_health_bits[k]) != 0;       \
                        }                                                                      \
                    }                                                                          \
                }                                                                              \
            }                                                                                  \
            if (o->count_mode == 1) {                                                          \
                bench_dump_point();                                                            \
            }                                                                                  \
            base += fl->steps;                                                                 \
            free(st);                                                                          \
            free(pts);                                                                         \
            free(arc);                                                                         \
        }                                                                                      \
        r->wall_s = (double)(now_ns() - w0) * 1e-9;                                            \
        g_sink += acc;                                                                         \
    }

DEFINE_FLIGHT(smooth_f32, f32)
DEFINE_FLIGHT(smooth_f64, f64)
DEFINE_FLIGHT(report_f32, f32)
DEFINE_FLIGHT(report_f64, f64)

static void run_instance(int which, const options_t *o, run_t *r)
{
    switch (which) {
    case 0: run_smooth_f32(o, r); break;
    case 1: run_smooth_f64(o, r); break;
    case 2: run_report_f32(o, r); break;
    default: run_report_f64(o, r); break;
    }
}

static int parse_instances(const char *list, options_t *o)
{
    o->n_inst = parse_tag_list(list, g_tags, NINST, o->order);
    return o->n_inst > 0;
}

int main(int argc, char **argv)
{
    options_t o;
    run_t runs[NINST];
    const char *path = 0;
    double ov_med = 0.0, ov_min = 0.0;
    int i, j;
    FILE *f;
    memset(&o, 0, sizeof o);
    memset(runs, 0, sizeof runs);
    parse_instances("smooth_f32,smooth_f64", &o);
    o.reps = 5;
    o.warmup = 1;
    o.count_top = 20;
    o.count_stride = 10;
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : 0;
        if (strcmp(a, "--instances") == 0 && v) {
            if (!parse_instances(v, &o)) {
                fprintf(stderr, "bench_flight: --instances: comma-separated subset of "
                                "smooth_f32,smooth_f64,report_f32,report_f64, got %s\n", v);
                return 2;
            }
            ++i;
        } else if (strcmp(a, "--mode") == 0 && v) {
            o.count_mode = strcmp(v, "count") == 0 ? 1 : 0;
            if (!o.count_mode && strcmp(v, "time") != 0) {
                fprintf(stderr, "bench_flight: --mode time|count\n");
                return 2;
            }
            ++i;
        } else if (strcmp(a, "--reps") == 0 && v) {
            o.reps = parse_int("bench_flight", v, a);
            ++i;
        } else if (strcmp(a, "--warmup") == 0 && v) {
            o.warmup = parse_int("bench_flight", v, a);
            ++i;
        } else if (strcmp(a, "--count-top") == 0 && v) {
            o.count_top = parse_int("bench_flight", v, a);
            ++i;
        } else if (strcmp(a, "--count-stride") == 0 && v) {
            o.count_stride = parse_int("bench_flight", v, a);
            ++i;
        } else if (strcmp(a, "--timings") == 0 && v) {
            o.timings_path = v;
            ++i;
        } else if (strcmp(a, "--outputs") == 0 && v) {
            o.outputs_path = v;
            ++i;
        } else if (a[0] != '-' && !path) {
            path = a;
        } else {
            fprintf(stderr, "usage: %s FLIGHTS.bin [--instances smooth_f32,smooth_f64,"
                            "report_f32,report_f64] "
                            "[--mode time|count] [--reps R] [--warmup W] [--count-top K] "
                            "[--count-stride S] [--timings FILE] [--outputs FILE]\n", argv[0]);
            return 2;
        }
    }
    if (!path) {
        fprintf(stderr, "bench_flight: missing FLIGHTS.bin\n");
        return 2;
    }
    if (o.reps < 1) {
        o.reps = 1;
    }
    if (o.count_mode && o.n_inst != 1) {
        fprintf(stderr, "bench_flight: --mode count needs exactly one instance\n");
        return 2;
    }
    load(path);
    for (i = 0; i < o.n_inst; ++i) {
        runs[i].single_ns = (double *)xmalloc(sizeof(double) * (size_t)g_steps);
        runs[i].min_ns = (double *)xmalloc(sizeof(double) * (size_t)g_steps);
        runs[i].out = (double *)xmalloc(sizeof(double) * NOUT * (size_t)g_steps);
        memset(runs[i].single_ns, 0, sizeof(double) * (size_t)g_steps);
        memset(runs[i].min_ns, 0, sizeof(double) * (size_t)g_steps);
        memset(runs[i].out, 0, sizeof(double) * NOUT * (size_t)g_steps);
    }
    if (!o.count_mode) {
        timer_overhead(&ov_med, &ov_min, NULL);
    }
    g_selected = (unsigned char *)xmalloc((size_t)g_steps);
    memset(g_selected, 0, (size_t)g_steps);
    for (i = 0; i < o.n_inst; ++i) {
        run_instance(o.order[i], &o, &runs[i]);
    }
    printf("{\n  \"harness\": \"bench_flight\",\n  \"mode\": \"%s\",\n  \"flights\": %d,\n"
           "  \"steps\": %d,\n  \"horizon\": %d,\n  \"drop_content_hash\": \"%s\",\n",
           o.count_mode ? "count" : "time", g_nfl, g_steps, QMPC_F64_N, qmpc_content_hash);
    if (o.count_mode) {
        /* pass 2: the top-K steps by iterations and every S-th step, one dump each */
        options_t o2 = o;
        const double *y = runs[0].out;
        int k, n_sel = 0, first = 1;
        for (k = 0; k < o.count_top && k < g_steps; ++k) {
            int best = -1;
            for (i = 0; i < g_steps; ++i) {
                if (!g_selected[i] && (best < 0 || y[(size_t)NOUT * i + 11] > y[(size_t)NOUT * best + 11])) {
                    best = i;
                }
            }
            g_selected[best] = 1;
        }
        for (i = 0; o.count_stride > 0 && i < g_steps; i += o.count_stride) {
            g_selected[i] = 1;
        }
        printf("  \"flight_dumps\": %d,\n  \"selected_steps\": [", g_nfl);
        for (i = 0; i < g_steps; ++i) {
            if (g_selected[i]) {
                printf("%s%d", first ? "" : ", ", i);
                first = 0;
                n_sel += 1;
            }
        }
        printf("],\n  \"selected_count\": %d,\n", n_sel);
        o2.count_mode = 2;
        run_instance(o.order[0], &o2, &runs[0]);
        printf("  \"dump_points\": %d,\n", g_dumps);
    }
#ifdef __VERSION__
    printf("  \"compiler\": \"%s\",\n", __VERSION__);
#endif
    if (!o.count_mode) {
        printf("  \"passes\": {\"warmup\": %d, \"timed\": %d},\n", o.warmup, o.reps);
        printf("  \"timer\": {\"clock\": \"CLOCK_MONOTONIC\", \"overhead_median_ns\": %.1f, "
               "\"overhead_min_ns\": %.1f},\n", ov_med, ov_min);
    }
    printf("  \"instances\": {");
    for (i = 0; i < o.n_inst; ++i) {
        printf("%s\n    \"%s\": {\"path_errors\": %d, \"config_errors\": %d, \"wall_s\": %.6f, "
               "\"error_steps\": %d, \"status_counts\": {", i ? "," : "", g_tags[o.order[i]],
               runs[i].path_errors, runs[i].config_errors, runs[i].wall_s, runs[i].error_steps);
        for (j = 0; j <= NSTATUS; ++j) {
            printf("\"%s\": %d%s", j < NSTATUS ? qmpc_status_name(j) : "other",
                   runs[i].status_counts[j], j < NSTATUS ? ", " : "");
        }
        printf("}, \"health_counts\": {");
        for (j = 0; j < NHEALTH; ++j) {
            printf("\"%s\": %d%s", g_health_names[j], runs[i].health_counts[j],
                   j + 1 < NHEALTH ? ", " : "");
        }
        printf("}}");
    }
    printf("\n  }\n}\n");
    if (o.timings_path && !o.count_mode) {
        f = fopen(o.timings_path, "wb");
        if (!f) {
            perror(o.timings_path);
            return 2;
        }
        for (i = 0; i < o.n_inst; ++i) {
            fwrite(runs[i].single_ns, sizeof(double), (size_t)g_steps, f);
            fwrite(runs[i].min_ns, sizeof(double), (size_t)g_steps, f);
        }
        fclose(f);
    }
    if (o.outputs_path) {
        f = fopen(o.outputs_path, "wb");
        if (!f) {
            perror(o.outputs_path);
            return 2;
        }
        for (i = 0; i < o.n_inst; ++i) {
            fwrite(runs[i].out, sizeof(double), NOUT * (size_t)g_steps, f);
        }
        fclose(f);
    }
    fflush(stdout);
    return g_sink == 12345.6789 ? 1 : 0;   /* keeps the accumulator observable */
}
