/* bench_daqp: one float64 instance of the drop, cold and warm-started, against DAQP built from
 * its PyPI source distribution (quadmpc_tools/bench/daqp.py), timed side by side in one
 * process on the same problems, the variants interleaved pass by pass.
 *
 * Build (quadmpc_tools/bench/daqp.py does this; INST is the instance without the drop name,
 * e.g. smooth_f64; the drop is named qmpc):
 *   gcc -O2 -std=c99 -ffp-contract=off -DINST=smooth_f64 -IDROP/include -IDROP/src \
 *       -IDAQP/include DROP/src/*.c firmware/bench/bench_daqp.c DAQP/libdaqp.a -lm
 *
 * Usage: bench_daqp PROBLEMS.bin SEQ.bin OUT.bin [--daqp-d FILE] [--daqp-jerk FILE]
 *                   [--passes P] [--variants LIST]
 *   PROBLEMS.bin  the problem file (formats.write_problems: "QMPCPRB1", M, 10, M x 10 f64)
 *   SEQ.bin       "QMPCSEQ1", uint32 M, M int32 warm slots (the axis 0..2 of a closed-loop
 *                 problem, -1: a random problem, solved cold by every variant), M int32
 *                 reset flags (1: the first problem of a sequence, whose state starts empty)
 *   FILE          DAQP's data of the same problems (daqp.write_daqp_data): "QDAQPD1\0",
 *                 uint32 n, m, ms, M, has_f; H (n x n), A ((m - ms) x n) row-major; per
 *                 problem [f (n)] bupper (m) blower (m); +-1e30 for no bound
 *   LIST          comma-separated subset of ours_cold, ours_warm, daqp_d_cold, daqp_d_warm,
 *                 daqp_jerk_cold, daqp_jerk_warm (default: every one with data)
 *
 * Timing: a warm-up pass of every variant, then P passes; in each pass every variant solves
 * every problem in file order, each call between its own clock_gettime(CLOCK_MONOTONIC)
 * pair, then once more as an untimed loop timed as a whole (the mean without the timer).
 * The variants' order rotates from pass to pass. Ours gets the raw inputs (state, target,
 * limits) and computes its QP data inside the timed call; DAQP is set up once per workspace
 * (one per warm slot, H and the rows fixed) and its timed call is (cold only)
 * daqp_deactivate_constraints, then daqp_update_ldp (bounds, and the linear term of the
 * jerk form) and daqp_solve, its data prepared beforehand (untimed, favours DAQP).
 *
 * OUT.bin (quadmpc_tools/bench/daqp.py read_results): "QBDAQP1\0", uint32 M, N, P, nvar;
 * per variant: int32 variant id, P x M float64 single-call times [ns] (pass-major), P
 * float64 untimed-loop means [ns], M x N float64 solutions (ours: jerk; DAQP: its x), M
 * int32 status (ours: qmpc_status_t; DAQP: exitflag), M int32 iterations. stdout: one JSON
 * line (instance, horizon, drop hash, timer overhead, variants).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_common.h"
#include "qmpc.h"
#include "api.h"     /* DAQP */
#include "utils.h"   /* daqp_update_ldp, daqp_deactivate_constraints */

#ifndef INST
#define INST smooth_f64
#endif
#define CAT3_(a, b, c) a##b##c
#define CAT3(a, b, c) CAT3_(a, b, c)
#define OURS(name) CAT3(qmpc_, INST, name)
#define STR_(x) #x
#define STR(x) STR_(x)

typedef qmpc_f64_axis_limits_t limits_t;
typedef qmpc_f64_axis_result_t result_t;
typedef qmpc_f64_axis_warm_t warm_t;
#define HORIZON QMPC_F64_N
#define NSLOT 3
#define NFIELDS 10
#define DAQP_MAX_M 512

enum { V_OURS_COLD, V_OURS_WARM, V_DAQP_D_COLD, V_DAQP_D_WARM, V_DAQP_J_COLD, V_DAQP_J_WARM,
       NVAR };
static const char *const VNAME[NVAR] = {"ours_cold", "ours_warm", "daqp_d_cold", "daqp_d_warm",
                                        "daqp_jerk_cold", "daqp_jerk_warm"};

static int g_m;
static double *g_state, *g_target;
static limits_t *g_lim;
static int32_t *g_slot, *g_reset;
static volatile double g_sink;

static void *xmalloc(size_t n)
{
    void *p = calloc(1, n ? n : 1);
    if (!p) {
        fprintf(stderr, "bench_daqp: out of memory\n");
        exit(2);
    }
    return p;
}

static unsigned char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf;
    long n;
    if (!f) {
        fprintf(stderr, "bench_daqp: cannot open %s\n", path);
        exit(2);
    }
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (unsigned char *)xmalloc((size_t)n);
    if (n < 0 || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        fprintf(stderr, "bench_daqp: short read %s\n", path);
        exit(2);
    }
    fclose(f);
    *len = (size_t)n;
    return buf;
}

static void load_problems(const char *path, const char *seq_path)
{
    size_t len, slen;
    unsigned char *b = read_file(path, &len), *s;
    uint32_t m, f;
    int i;
    if (len < 16 || memcmp(b, "QMPCPRB1", 8) != 0) {
        fprintf(stderr, "bench_daqp: %s is not a problem file\n", path);
        exit(2);
    }
    memcpy(&m, b + 8, 4);
    memcpy(&f, b + 12, 4);
    if (f != NFIELDS || len != 16 + (size_t)m * NFIELDS * 8) {
        fprintf(stderr, "bench_daqp: bad problem file %s\n", path);
        exit(2);
    }
    g_m = (int)m;
    g_state = (double *)xmalloc(sizeof(double) * 3 * m);
    g_target = (double *)xmalloc(sizeof(double) * m);
    g_lim = (limits_t *)xmalloc(sizeof(limits_t) * m);
    for (i = 0; i < g_m; ++i) {
        double x[NFIELDS];
        memcpy(x, b + 16 + (size_t)i * NFIELDS * 8, sizeof(x));
        memcpy(g_state + 3 * i, x, 3 * sizeof(double));
        g_target[i] = x[3];
        g_lim[i].p_min = x[4];
        g_lim[i].p_max = x[5];
        g_lim[i].v_max = x[6];
        g_lim[i].a_min = x[7];
        g_lim[i].a_max = x[8];
        g_lim[i].j_max = x[9];
    }
    free(b);
    s = read_file(seq_path, &slen);
    if (slen != 12 + (size_t)g_m * 8 || memcmp(s, "QMPCSEQ1", 8) != 0) {
        fprintf(stderr, "bench_daqp: bad sequence file %s\n", seq_path);
        exit(2);
    }
    memcpy(&m, s + 8, 4);
    if ((int)m != g_m) {
        fprintf(stderr, "bench_daqp: sequence file has %u problems, not %d\n", m, g_m);
        exit(2);
    }
    g_slot = (int32_t *)xmalloc(4 * (size_t)g_m);
    g_reset = (int32_t *)xmalloc(4 * (size_t)g_m);
    memcpy(g_slot, s + 12, 4 * (size_t)g_m);
    memcpy(g_reset, s + 12 + 4 * (size_t)g_m, 4 * (size_t)g_m);
    free(s);
}

/* ------------------------------------------------------------------ DAQP data and state */
typedef struct {
    int present, n, m, ms, has_f;
    double *H, *A, *per;     /* per problem: [f (n)] bupper (m) blower (m) */
    DAQPProblem qp[NSLOT + 1];
    DAQPWorkspace work[NSLOT + 1];
    DAQPSettings settings[NSLOT + 1];
    double x[HORIZON], lam[DAQP_MAX_M];
} daqp_set_t;
static daqp_set_t g_dq[2];   /* 0: d form, 1: jerk form */

static size_t per_len(const daqp_set_t *d)
{
    return (size_t)(d->has_f ? d->n : 0) + 2 * (size_t)d->m;
}

static void load_daqp(daqp_set_t *d, const char *path)
{
    size_t len, off;
    unsigned char *b = read_file(path, &len);
    uint32_t hdr[5];
    int k;
    if (len < 28 || memcmp(b, "QDAQPD1", 8) != 0) {
        fprintf(stderr, "bench_daqp: %s is not a DAQP data file\n", path);
        exit(2);
    }
    memcpy(hdr, b + 8, sizeof(hdr));
    off = 8 + sizeof(hdr);
    d->n = (int)hdr[0];
    d->m = (int)hdr[1];
    d->ms = (int)hdr[2];
    d->has_f = (int)hdr[4];
    if ((int)hdr[3] != g_m || d->n != HORIZON || d->m > DAQP_MAX_M || d->ms > d->m) {
        fprintf(stderr, "bench_daqp: %s does not match the problems or the instance\n", path);
        exit(2);
    }
    if (len != off + 8 * ((size_t)d->n * d->n + (size_t)(d->m - d->ms) * d->n
                          + per_len(d) * (size_t)g_m)) {
        fprintf(stderr, "bench_daqp: %s has the wrong size\n", path);
        exit(2);
    }
    d->H = (double *)xmalloc(8 * (size_t)d->n * d->n);
    d->A = (double *)xmalloc(8 * (size_t)(d->m - d->ms) * d->n + 8);
    d->per = (double *)xmalloc(8 * per_len(d) * (size_t)g_m);
    memcpy(d->H, b + off, 8 * (size_t)d->n * d->n);
    off += 8 * (size_t)d->n * d->n;
    memcpy(d->A, b + off, 8 * (size_t)(d->m - d->ms) * d->n);
    off += 8 * (size_t)(d->m - d->ms) * d->n;
    memcpy(d->per, b + off, 8 * per_len(d) * (size_t)g_m);
    free(b);
    for (k = 0; k <= NSLOT; ++k) {
        DAQPProblem *qp = &d->qp[k];
        DAQPWorkspace *w = &d->work[k];
        int flag;
        memset(qp, 0, sizeof(*qp));
        memset(w, 0, sizeof(*w));
        qp->n = d->n;
        qp->m = d->m;
        qp->ms = d->ms;
        qp->H = d->H;
        qp->A = d->A;
        qp->f = d->has_f ? d->per : NULL;
        qp->bupper = d->per + (d->has_f ? d->n : 0);
        qp->blower = qp->bupper + d->m;
        qp->sense = NULL;
        daqp_default_settings(&d->settings[k]);
        /* at the default 1e-6 its answers violate rows by up to 0.5 at N >= 10 (issue 13) */
        d->settings[k].primal_tol = 1e-12;
        w->settings = &d->settings[k];
        flag = setup_daqp(qp, w, NULL);
        if (flag < 0) {
            fprintf(stderr, "bench_daqp: setup_daqp failed (%d) for %s\n", flag, path);
            exit(2);
        }
    }
    d->present = 1;
}

/* One DAQP solve of problem i on workspace k (cold: working set emptied first). */
static int daqp_one(daqp_set_t *d, int k, int i, int cold, int *iters)
{
    DAQPProblem *qp = &d->qp[k];
    DAQPResult res;
    double *p = d->per + per_len(d) * (size_t)i;
    int mask = DAQP_UPDATE_d;
    if (d->has_f) {
        qp->f = p;
        mask |= DAQP_UPDATE_v;
    }
    qp->bupper = p + (d->has_f ? d->n : 0);
    qp->blower = qp->bupper + d->m;
    if (cold) {
        daqp_deactivate_constraints(&d->work[k]);
    }
    daqp_update_ldp(mask, &d->work[k], qp);
    res.x = d->x;
    res.lam = d->lam;
    daqp_solve(&res, &d->work[k]);
    *iters = res.iter;
    return res.exitflag;
}

/* ------------------------------------------------------------------ one pass of a variant */
typedef struct {
    int enabled;
    double *t;          /* passes x M single-call times [ns] */
    double *loop_ns;    /* per pass: mean of the untimed loop [ns] */
    double *x;          /* M x N */
    int32_t *status, *iters;
} var_t;
static var_t g_var[NVAR];
static warm_t g_warm[NSLOT];

static void run_var(int v, int pass, int timed)
{
    var_t *V = &g_var[v];
    const int warm_variant = v == V_OURS_WARM || v == V_DAQP_D_WARM || v == V_DAQP_J_WARM;
    daqp_set_t *dq = &g_dq[(v == V_DAQP_J_COLD || v == V_DAQP_J_WARM) ? 1 : 0];
    double *t = timed ? V->t + (size_t)pass * g_m : 0;
    const int64_t b0 = now_ns();
    result_t res;
    int i, k, it = 0;
    for (k = 0; k < NSLOT; ++k) {
        OURS(_axis_warm_reset)(&g_warm[k]);
    }
    for (i = 0; i < g_m; ++i) {
        int64_t t0 = 0;
        int st = 0;
        const int slot = warm_variant ? g_slot[i] : -1;
        if (slot >= 0 && g_reset[i] && v == V_OURS_WARM) {
            OURS(_axis_warm_reset)(&g_warm[slot]);
        }
        if (timed) {
            t0 = now_ns();
        }
        switch (v) {
        case V_OURS_COLD:
            st = (int)OURS(_axis_solve)(g_state + 3 * i, g_target[i], g_lim + i, &res);
            it = res.iterations;
            break;
        case V_OURS_WARM:
            st = (int)OURS(_axis_solve_warm)(g_state + 3 * i, g_target[i], g_lim + i,
                                              slot >= 0 ? &g_warm[slot] : 0, &res);
            it = res.iterations;
            break;
        default:
            st = daqp_one(dq, slot >= 0 ? slot : NSLOT, i, slot < 0 || g_reset[i], &it);
            break;
        }
        if (timed) {
            t[i] = (double)(now_ns() - t0);
        }
        g_sink += v <= V_OURS_WARM ? res.jerk[0] : dq->x[0];
        if (pass == 0 && timed) {
            for (k = 0; k < HORIZON; ++k) {
                V->x[(size_t)i * HORIZON + k] = v <= V_OURS_WARM ? res.jerk[k] : dq->x[k];
            }
            V->status[i] = st;
            V->iters[i] = it;
        }
    }
    if (!timed) {
        V->loop_ns[pass] = (double)(now_ns() - b0) / g_m;
    }
}

static void write_results(const char *path, int passes)
{
    FILE *f = fopen(path, "wb");
    uint32_t hdr[4];
    int v, nvar = 0;
    if (!f) {
        fprintf(stderr, "bench_daqp: cannot write %s\n", path);
        exit(2);
    }
    for (v = 0; v < NVAR; ++v) {
        nvar += g_var[v].enabled;
    }
    hdr[0] = (uint32_t)g_m;
    hdr[1] = HORIZON;
    hdr[2] = (uint32_t)passes;
    hdr[3] = (uint32_t)nvar;
    fwrite("QBDAQP1", 1, 8, f);
    fwrite(hdr, 4, 4, f);
    for (v = 0; v < NVAR; ++v) {
        const var_t *V = &g_var[v];
        const int32_t id = v;
        if (!V->enabled) {
            continue;
        }
        fwrite(&id, 4, 1, f);
        fwrite(V->t, sizeof(double), (size_t)passes * g_m, f);
        fwrite(V->loop_ns, sizeof(double), (size_t)passes, f);
        fwrite(V->x, sizeof(double), (size_t)g_m * HORIZON, f);
        fwrite(V->status, 4, (size_t)g_m, f);
        fwrite(V->iters, 4, (size_t)g_m, f);
    }
    if (fclose(f) != 0) {
        fprintf(stderr, "bench_daqp: cannot write %s\n", path);
        exit(2);
    }
}

int main(int argc, char **argv)
{
    const char *dq_path[2] = {0, 0}, *vlist = 0;
    int order[NVAR], nlist = 0, passes = 3, a, v, p, j;
    double ov_med, ov_min;
    if (argc < 4) {
        fprintf(stderr, "usage: bench_daqp PROBLEMS.bin SEQ.bin OUT.bin [--daqp-d F] "
                        "[--daqp-jerk F] [--passes P] [--variants LIST]\n");
        return 2;
    }
    for (a = 4; a < argc; ++a) {
        if (!strcmp(argv[a], "--daqp-d") && a + 1 < argc) {
            dq_path[0] = argv[++a];
        } else if (!strcmp(argv[a], "--daqp-jerk") && a + 1 < argc) {
            dq_path[1] = argv[++a];
        } else if (!strcmp(argv[a], "--passes") && a + 1 < argc) {
            passes = parse_int("bench_daqp", argv[++a], "--passes");
        } else if (!strcmp(argv[a], "--variants") && a + 1 < argc) {
            vlist = argv[++a];
        } else {
            fprintf(stderr, "bench_daqp: unknown argument %s\n", argv[a]);
            return 2;
        }
    }
    passes = passes < 1 ? 1 : passes;
    if (OURS(_horizon) != HORIZON) {
        fprintf(stderr, "bench_daqp: instance horizon %d != QMPC_F64_N\n", OURS(_horizon));
        return 2;
    }
    load_problems(argv[1], argv[2]);
    for (a = 0; a < 2; ++a) {
        if (dq_path[a]) {
            load_daqp(&g_dq[a], dq_path[a]);
        }
    }
    if (vlist && (nlist = parse_tag_list(vlist, VNAME, NVAR, order)) == 0) {
        fprintf(stderr, "bench_daqp: bad --variants %s\n", vlist);
        return 2;
    }
    for (v = 0; v < NVAR; ++v) {
        int on = (v != V_DAQP_D_COLD && v != V_DAQP_D_WARM) || g_dq[0].present;
        on = on && ((v != V_DAQP_J_COLD && v != V_DAQP_J_WARM) || g_dq[1].present);
        if (on && vlist) {
            int hit = 0;
            for (j = 0; j < nlist; ++j) {
                hit |= order[j] == v;
            }
            on = hit;
        }
        g_var[v].enabled = on;
        if (on) {
            g_var[v].t = (double *)xmalloc(sizeof(double) * (size_t)passes * g_m);
            g_var[v].loop_ns = (double *)xmalloc(sizeof(double) * (size_t)passes);
            g_var[v].x = (double *)xmalloc(sizeof(double) * (size_t)g_m * HORIZON);
            g_var[v].status = (int32_t *)xmalloc(4 * (size_t)g_m);
            g_var[v].iters = (int32_t *)xmalloc(4 * (size_t)g_m);
        }
    }
    for (v = 0; v < NVAR; ++v) {                   /* warm-up */
        if (g_var[v].enabled) {
            run_var(v, 0, 0);
        }
    }
    for (p = 0; p < passes; ++p) {
        for (j = 0; j < NVAR; ++j) {
            v = (j + p) % NVAR;                    /* rotate the order */
            if (g_var[v].enabled) {
                run_var(v, p, 1);
                run_var(v, p, 0);
            }
        }
    }
    write_results(argv[3], passes);
    timer_overhead(&ov_med, &ov_min, 0);
    printf("{\"instance\": \"%s\", \"horizon\": %d, \"dt\": %.17g, \"problems\": %d, "
           "\"passes\": %d, \"timer_overhead_ns\": %.1f, \"drop_content_hash\": \"%s\", "
           "\"variants\": [", STR(INST), HORIZON, OURS(_dt), g_m, passes, ov_med,
           qmpc_content_hash);
    for (v = 0, j = 0; v < NVAR; ++v) {
        if (g_var[v].enabled) {
            printf("%s\"%s\"", j++ ? ", " : "", VNAME[v]);
        }
    }
    printf("]}\n");
    return g_sink == 12345.678 ? 1 : 0;
}
