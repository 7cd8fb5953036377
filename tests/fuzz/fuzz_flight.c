/* libFuzzer target: path check, NLGL guidance, the config check and the flight step of every
 * instance of the packaged drop (report and smooth cost, float64 and float32).
 *
 * Build (tests/fuzz/run_fuzz.sh does this):
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *         -Igenerated/include -Igenerated/src generated/src/[*].c tests/fuzz/fuzz_flight.c \
 *         -lm -o fuzz_flight
 * Replay one input with the decoded case printed: QMPC_FUZZ_VERBOSE=1 ./fuzz_flight FILE
 *
 * The fuzz bytes are decoded into a path (kind, origin, direction, sizes, up to 24 polyline
 * points), a flight configuration (three axis boxes, g, L, attitude gain, cruise speed and
 * floor, actuator limits f_min / f_max / omega_max) and a sequence of
 * up to 16 estimated states (p, v, a, R). Reals come from several encodings (realistic
 * scaled integers, log-uniform magnitudes, special values NaN/Inf/denormal/huge, raw bit
 * patterns); flag bits can repair the path and the configuration into valid ones so the
 * guidance and the solver do real work, leave the guidance uninitialised, change the path
 * under a running guidance state, or pass NULL pointers.
 *
 * Properties, per instance and step (abort() on violation):
 *  G1 path_check: NaN/Inf in a used field (other than LINE length = +Inf) or an unknown
 *     kind is rejected; update() on an invalid path returns the path_check code
 *  G2 every return code is QMPC_OK or a known qmpc_error_t (qmpc_error_name != "unknown")
 *  G3 init()/update() failing -> *g (and *out for update) byte-identical to before (memcmp)
 *  G4 update() success -> VTP, nearest point, cross-track (>= 0), progress finite, mode in
 *     0..3, progress >= the previous progress (monotonic)
 *  F1 flight status in [0, QMPC_STATUS_COUNT) and == command->status
 *  F2 flight INVALID_INPUT -> *guidance byte-identical to before (memcmp); safe command:
 *     finite positive thrust, zero rates and jerk, finite acc_cmd
 *  C1 flight_config_check accepts exactly the configs of the contract (finite g > 0, L in the
 *     guidance range, gains, speeds and actuator limits in range, valid axis boxes)
 *  F0 a config the check refused: the step is outside its contract, but still writes a
 *     finite command with a status in range and never crashes
 *  F3 (checked config) NaN/Inf state, or a guidance error -> INVALID_INPUT with
 *     command->error = QMPC_ERR_STATE, or the update() code
 *  F4 flight success -> every command field finite (thrust, rates, jerk, acc_cmd, VTP,
 *     the three plans), |jerk_k| <= j_max_k, jerk_k == plan_k.jerk[0], rate w3 == 0,
 *     status == worst axis status, guidance state and VTP equal to a direct update(),
 *     plans bit-identical to direct qmpc_<x>_axis_solve() calls with the VTP as target
 *     (when the direction-aware speed scaling is off)
 *  F5 NULL guidance / path / config / state -> INVALID_INPUT (error NULL); NULL command -> no
 *     crash
 *  F6 flight success -> thrust in [f_min, f_max], ||(w1, w2)|| <= omega_max (actuator clamps)
 *  F7 a valid step with moderate values (|p| <= 1e5, |v|, |a|, boxes <= 1e4, |R_ij| <= 2,
 *     g, gain <= 1e3) is never INVALID_INPUT (nothing can overflow: a false alarm, or a
 *     harness that left a new config field 0)
 *  T1-T3 the same checks for qmpc_<x>_flight_step_to_target() (moving target), see below
 * Attitudes are rotations from a quaternion, rotations times an arbitrary finite scale, or
 * arbitrary (possibly non-finite) matrices.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"

#define MAX_POINTS 24
#define MAX_STEPS 16

/* ------------------------------------------------------------------ byte decoding */

typedef struct {
    const uint8_t *d;
    size_t n, i;
} rd_t;

static uint8_t rd_u8(rd_t *r) { return r->i < r->n ? r->d[r->i++] : 0; }

static uint64_t rd_bytes(rd_t *r, int k)
{
    uint64_t v = 0;
    int b;
    for (b = 0; b < k; ++b) {
        v |= (uint64_t)rd_u8(r) << (8 * b);
    }
    return v;
}

static const double SPECIALS[] = {
    0.0, -0.0, NAN, INFINITY, -INFINITY, 1.0, -1.0, 1e-300, 4.9406564584124654e-324,
    1.4e-45, (double)FLT_MAX, -(double)FLT_MAX, 3.5e38, 1e38, -1e38, 1e300, -1e300,
    1e6, -1e6, 1000000.1, 1e-3, 0.00099999, 1e7, 20.0, 1e-9, 9.81, 0.5,
};
#define NSPECIAL ((int)(sizeof SPECIALS / sizeof SPECIALS[0]))

static double rd_real_raw(rd_t *r, double scale)
{
    const uint8_t sel = rd_u8(r);
    switch (sel % 10) {
    case 0: case 1: case 2: case 3:   /* realistic */
        return (double)(int16_t)rd_bytes(r, 2) / 32768.0 * scale;
    case 4: {                         /* log-uniform 1e-12 .. 1e12 */
        const double m = (double)(int16_t)rd_bytes(r, 2) / 32768.0;
        return m * pow(10.0, (int)(rd_u8(r) % 25) - 12);
    }
    case 5:
        return SPECIALS[rd_u8(r) % NSPECIAL];
    case 6: {
        double x;
        uint64_t b = rd_bytes(r, 8);
        memcpy(&x, &b, sizeof x);
        return x;
    }
    case 7: {
        float x;
        uint32_t b = (uint32_t)rd_bytes(r, 4);
        memcpy(&x, &b, sizeof x);
        return (double)x;
    }
    case 8:
        return (double)(int8_t)rd_u8(r) * scale / 32.0;
    default:
        return 0.0;
    }
}

/* Campaign profile: -DQMPC_FUZZ_MAX_ABS=1e6 folds every finite magnitude into (-MAX_ABS, MAX_ABS)
 * (NaN and Inf are kept), so the fuzzer explores the realistic domain only. */
static double rd_real(rd_t *r, double scale)
{
    double x = rd_real_raw(r, scale);
#ifdef QMPC_FUZZ_MAX_ABS
    if (isfinite(x) && fabs(x) >= (double)(QMPC_FUZZ_MAX_ABS)) {
        x = fmod(x, (double)(QMPC_FUZZ_MAX_ABS));
    }
#endif
    return x;
}

/* ------------------------------------------------------------------ decoded case */

typedef struct {
    int kind, clockwise, count, closed, null_points;
    double origin[3], direction[3], length, radius, amplitude, wavelength;
    double points[MAX_POINTS][3];
} path_in_t;

typedef struct {
    double lim[3][6];
    double g, lookahead, gain, cruise, floor;
    double f_min, f_max, omega_max;
} config_in_t;

typedef struct {
    double p[3], v[3], a[3], R[3][3];
} state_in_t;

typedef struct {
    path_in_t path, path2;    /* path2: the path seen from step `switch_at` on */
    int switch_at;
    config_in_t cfg;
    int nsteps, init, nulls;
    state_in_t st[MAX_STEPS];
    double target[MAX_STEPS][3];   /* flight_step_to_target(): offsets from p, decoded last */
} case_t;

static case_t g_case;

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static void repair_size(double *x, double typical)
{
    if (!isfinite(*x)) {
        *x = typical;
    }
    *x = fabs(*x);
    if (*x < 1e-2) {
        *x = typical;
    }
    *x = clampd(*x, 1e-2, 5e3);
}

static void decode_path(rd_t *r, path_in_t *p, int repair)
{
    const uint8_t ks = rd_u8(r);
    int k, i;
    memset(p, 0, sizeof *p);
    switch (ks % 8) {
    case 0: case 1: case 2: case 3: p->kind = 1 + ks % 4; break;
    case 4: p->kind = QMPC_PATH_LINE; break;
    case 5: p->kind = QMPC_PATH_POLYLINE; break;
    case 6: p->kind = (int)(ks / 8) % 7 - 1; break;              /* -1 .. 5 */
    default: p->kind = (int)(int32_t)rd_bytes(r, 4); break;
    }
    for (k = 0; k < 3; ++k) {
        p->origin[k] = rd_real(r, 50.0);
    }
    for (k = 0; k < 3; ++k) {
        p->direction[k] = rd_real(r, 1.0);
    }
    p->length = (ks % 8 == 4) ? INFINITY : rd_real(r, 200.0);
    p->radius = rd_real(r, 60.0);
    p->clockwise = (int)(int8_t)rd_u8(r);
    p->amplitude = rd_real(r, 8.0);
    p->wavelength = rd_real(r, 60.0);
    {
        const uint8_t c = rd_u8(r);
        p->count = (c & 0x80) ? (int)(int8_t)c : (int)(c % (MAX_POINTS + 1));
        p->closed = (int)(int8_t)rd_u8(r);
        p->null_points = (c & 0x40) != 0 && (c & 0x80) == 0 && (c % 7 == 0);
    }
    for (i = 0; i < MAX_POINTS && i < p->count; ++i) {
        const uint8_t how = rd_u8(r);
        for (k = 0; k < 3; ++k) {
            if (i > 0 && (how & 3) == 0) {
                p->points[i][k] = p->points[i - 1][k];                /* duplicate */
            } else if (i > 0 && (how & 3) == 1) {
                p->points[i][k] = p->points[i - 1][k] + rd_real(r, 20.0);
            } else {
                p->points[i][k] = rd_real(r, 80.0);
            }
        }
    }
    if (repair) {
        if (p->kind < 1 || p->kind > 4) {
            p->kind = 1 + ((unsigned)p->kind % 4u);
        }
        for (k = 0; k < 3; ++k) {
            p->origin[k] = isfinite(p->origin[k]) ? clampd(p->origin[k], -1e4, 1e4) : 0.0;
            p->direction[k] = isfinite(p->direction[k]) ? clampd(p->direction[k], -1e3, 1e3) : 0.0;
        }
        if (p->kind == QMPC_PATH_SINE) {
            p->direction[2] = 0.0;
        }
        if (p->direction[0] == 0.0 && p->direction[1] == 0.0 && p->direction[2] == 0.0) {
            p->direction[0] = 1.0;
        }
        if (!(isinf(p->length) && p->length > 0 && p->kind == QMPC_PATH_LINE)) {
            repair_size(&p->length, 100.0);
        }
        repair_size(&p->radius, 30.0);
        repair_size(&p->wavelength, 40.0);
        p->amplitude = isfinite(p->amplitude) ? clampd(p->amplitude, -1e3, 1e3) : 2.0;
        if (fabs(p->amplitude) * 2.0 * 3.14159265358979 / p->wavelength > 19.0) {
            p->amplitude = p->amplitude > 0 ? 3.0 * p->wavelength : -3.0 * p->wavelength;
        }
        if (p->count < 2) {
            p->count = 2;
        }
        p->null_points = 0;
        for (i = 0; i < p->count; ++i) {
            for (k = 0; k < 3; ++k) {
                p->points[i][k] = isfinite(p->points[i][k]) ? clampd(p->points[i][k], -1e4, 1e4)
                                                            : 0.0;
            }
        }
        p->points[p->count - 1][0] += 7.0;    /* at least two distinct points */
    }
}

static void decode_limits(rd_t *r, double l[6], int repair)
{
    l[0] = rd_real(r, 500.0);
    l[1] = rd_real(r, 500.0);
    l[2] = rd_real(r, 6.0);
    l[3] = rd_real(r, 9.0);
    l[4] = rd_real(r, 9.0);
    l[5] = rd_real(r, 60.0);
    if (repair) {
        int k;
        double t;
        for (k = 2; k < 6; ++k) {
            if (!isfinite(l[k])) {
                l[k] = 5.0;
            }
        }
        if (isnan(l[0])) l[0] = -INFINITY;
        if (isnan(l[1])) l[1] = INFINITY;
        if (l[0] > l[1]) { t = l[0]; l[0] = l[1]; l[1] = t; }
        if (l[3] > l[4]) { t = l[3]; l[3] = l[4]; l[4] = t; }
        if (l[0] == INFINITY) l[0] = -INFINITY;
        if (l[1] == -INFINITY) l[1] = INFINITY;
        l[2] = fabs(l[2]);
        l[5] = fabs(l[5]);
        if ((repair & 2) != 0) {   /* the usual case: no position box */
            l[0] = -INFINITY;
            l[1] = INFINITY;
        }
    }
}

static void rotation(rd_t *r, double R[3][3])
{
    const uint8_t how = rd_u8(r);
    int i, j;
    if (how % 8 == 7) {                      /* arbitrary (possibly non-finite) matrix */
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 3; ++j) {
                R[i][j] = rd_real(r, 1.0);
            }
        }
        return;
    }
    {
        double q[4], n = 0.0;
        for (i = 0; i < 4; ++i) {
            q[i] = (double)(int16_t)rd_bytes(r, 2) / 32768.0;
            n += q[i] * q[i];
        }
        if (how % 8 == 0 || n < 1e-6) {
            q[0] = 1.0; q[1] = q[2] = q[3] = 0.0;
            n = 1.0;
        }
        n = sqrt(n);
        for (i = 0; i < 4; ++i) {
            q[i] /= n;
        }
        R[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
        R[0][1] = 2 * (q[1] * q[2] - q[0] * q[3]);
        R[0][2] = 2 * (q[1] * q[3] + q[0] * q[2]);
        R[1][0] = 2 * (q[1] * q[2] + q[0] * q[3]);
        R[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
        R[1][2] = 2 * (q[2] * q[3] - q[0] * q[1]);
        R[2][0] = 2 * (q[1] * q[3] - q[0] * q[2]);
        R[2][1] = 2 * (q[2] * q[3] + q[0] * q[1]);
        R[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
    }
    if (how % 8 == 6) {                      /* a rotation times a finite (maybe absurd) scale */
        const double scale = rd_real(r, 2.0);
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 3; ++j) {
                R[i][j] *= scale;
            }
        }
    }
}

static void decode_case(const uint8_t *data, size_t size, case_t *c)
{
    rd_t r;
    uint8_t f0, f1;
    int k, i;
    double base[3];
    r.d = data;
    r.n = size;
    r.i = 0;
    f0 = rd_u8(&r);
    f1 = rd_u8(&r);
    memset(c, 0, sizeof *c);
    decode_path(&r, &c->path, f0 & 1);
    c->path2 = c->path;
    c->switch_at = MAX_STEPS + 1;
    if (f0 & 2) {                             /* the path changes under the guidance */
        decode_path(&r, &c->path2, f0 & 4);
        c->switch_at = rd_u8(&r) % (MAX_STEPS + 1);
    }
    for (k = 0; k < 3; ++k) {
        decode_limits(&r, c->cfg.lim[k], (f0 & 8) ? 1 + ((f1 >> k) & 2) : 0);
    }
    c->cfg.g = rd_real(&r, 12.0);
    c->cfg.lookahead = rd_real(&r, 10.0);
    c->cfg.gain = rd_real(&r, 6.0);
    if (f1 & 0x80) {                          /* direction-aware speed enabled */
        c->cfg.cruise = rd_real(&r, 4.0);
        c->cfg.floor = rd_real(&r, 1.0);
    }
    c->cfg.f_min = rd_real(&r, 10.0);
    c->cfg.f_max = rd_real(&r, 30.0);
    c->cfg.omega_max = rd_real(&r, 30.0);
    if (f0 & 8) {
        c->cfg.f_min = isfinite(c->cfg.f_min) && c->cfg.f_min != 0.0 ? fabs(c->cfg.f_min) : 5.0;
        c->cfg.f_max = isfinite(c->cfg.f_max) ? c->cfg.f_min + 1e-3 + fabs(c->cfg.f_max) : 20.0;
        c->cfg.omega_max = isfinite(c->cfg.omega_max) && c->cfg.omega_max != 0.0
                               ? fabs(c->cfg.omega_max) : 20.0;
        c->cfg.cruise = isfinite(c->cfg.cruise) ? fabs(c->cfg.cruise) : 0.0;
        c->cfg.floor = isfinite(c->cfg.floor) ? clampd(fabs(c->cfg.floor), 0.0, 1.0) : 0.1;
        c->cfg.g = isfinite(c->cfg.g) && c->cfg.g != 0.0 ? fabs(c->cfg.g) : 9.81;
        c->cfg.lookahead = isfinite(c->cfg.lookahead) ? clampd(fabs(c->cfg.lookahead), 0.05, 1e4)
                                                      : 5.0;
        c->cfg.gain = isfinite(c->cfg.gain) ? fabs(c->cfg.gain) : 4.0;
    }
    c->init = (f0 & 0x10) == 0;
    c->nulls = (f0 & 0x20) != 0;
    c->nsteps = 1 + (f1 % MAX_STEPS);
    if (c->path.kind == QMPC_PATH_POLYLINE && c->path.count > 0) {
        for (k = 0; k < 3; ++k) base[k] = c->path.points[0][k];
    } else {
        for (k = 0; k < 3; ++k) base[k] = c->path.origin[k];
    }
    for (i = 0; i < c->nsteps; ++i) {
        state_in_t *s = &c->st[i];
        const uint8_t how = rd_u8(&r);
        for (k = 0; k < 3; ++k) {
            const double prev = i == 0 ? base[k] : c->st[i - 1].p[k];
            s->p[k] = (how & 1) ? rd_real(&r, 1e3) : prev + rd_real(&r, 4.0);
            s->v[k] = rd_real(&r, 5.0);
            s->a[k] = rd_real(&r, 8.0);
        }
        rotation(&r, s->R);
        (void)(how);
    }
    for (i = 0; i < c->nsteps; ++i) {
        for (k = 0; k < 3; ++k) {
            c->target[i][k] = c->st[i].p[k] + rd_real(&r, 50.0);
        }
    }
}

/* ------------------------------------------------------------------ reporting */

static int verbose(void)
{
    static int v = -1;
    if (v < 0) {
        const char *e = getenv("QMPC_FUZZ_VERBOSE");
        v = e != NULL && e[0] != '\0' && e[0] != '0';
    }
    return v;
}

static void dump_path(const char *name, const path_in_t *p)
{
    int i;
    fprintf(stderr,
            "  %s: kind %d origin (%.17g, %.17g, %.17g) direction (%.17g, %.17g, %.17g)\n"
            "    length %.17g radius %.17g cw %d amplitude %.17g wavelength %.17g count %d "
            "closed %d null_points %d\n",
            name, p->kind, p->origin[0], p->origin[1], p->origin[2], p->direction[0],
            p->direction[1], p->direction[2], p->length, p->radius, p->clockwise, p->amplitude,
            p->wavelength, p->count, p->closed, p->null_points);
    for (i = 0; i < p->count && i < MAX_POINTS; ++i) {
        fprintf(stderr, "    pt[%d] = (%.17g, %.17g, %.17g)\n", i, p->points[i][0],
                p->points[i][1], p->points[i][2]);
    }
}

static void dump_case(const case_t *c, int upto)
{
    int i, k;
    dump_path("path", &c->path);
    if (c->switch_at <= MAX_STEPS) {
        fprintf(stderr, "  path switches at step %d to:\n", c->switch_at);
        dump_path("path2", &c->path2);
    }
    for (k = 0; k < 3; ++k) {
        fprintf(stderr, "  axis %d: p[%.17g, %.17g] v %.17g a[%.17g, %.17g] j %.17g\n", k,
                c->cfg.lim[k][0], c->cfg.lim[k][1], c->cfg.lim[k][2], c->cfg.lim[k][3],
                c->cfg.lim[k][4], c->cfg.lim[k][5]);
    }
    fprintf(stderr,
            "  g %.17g L %.17g gain %.17g cruise %.17g floor %.17g\n"
            "  f_min %.17g f_max %.17g omega_max %.17g init %d nulls %d steps %d\n",
            c->cfg.g, c->cfg.lookahead, c->cfg.gain, c->cfg.cruise, c->cfg.floor, c->cfg.f_min,
            c->cfg.f_max, c->cfg.omega_max, c->init, c->nulls, c->nsteps);
    for (i = 0; i < c->nsteps && i <= upto; ++i) {
        const state_in_t *s = &c->st[i];
        fprintf(stderr,
                "  step %d: p (%.17g, %.17g, %.17g) v (%.17g, %.17g, %.17g) a (%.17g, %.17g, "
                "%.17g)\n    R [%.17g %.17g %.17g; %.17g %.17g %.17g; %.17g %.17g %.17g]\n",
                i, s->p[0], s->p[1], s->p[2], s->v[0], s->v[1], s->v[2], s->a[0], s->a[1],
                s->a[2], s->R[0][0], s->R[0][1], s->R[0][2], s->R[1][0], s->R[1][1],
                s->R[1][2], s->R[2][0], s->R[2][1], s->R[2][2]);
        fprintf(stderr, "    target (%.17g, %.17g, %.17g)\n", c->target[i][0], c->target[i][1],
                c->target[i][2]);
    }
}

static int g_step = -1;

#define FAIL(...)                                                                            \
    do {                                                                                     \
        fprintf(stderr, "fuzz_flight property violated at step %d: ", g_step);               \
        fprintf(stderr, __VA_ARGS__);                                                        \
        fprintf(stderr, "\n");                                                               \
        dump_case(&g_case, g_step);                                                          \
        abort();                                                                             \
    } while (0)

/* ------------------------------------------------------------------ independent contract */

static int used_fields_finite(const path_in_t *p)
{
    int k, i;
    switch (p->kind) {
    case 1:
        for (k = 0; k < 3; ++k) {
            if (!isfinite(p->origin[k]) || !isfinite(p->direction[k])) return 0;
        }
        return !isnan(p->length) && !(isinf(p->length) && p->length < 0);
    case 2:
        for (k = 0; k < 3; ++k) {
            if (!isfinite(p->origin[k])) return 0;
        }
        return isfinite(p->radius);
    case 3:
        for (k = 0; k < 3; ++k) {
            if (!isfinite(p->origin[k]) || !isfinite(p->direction[k])) return 0;
        }
        return isfinite(p->length) && isfinite(p->amplitude) && isfinite(p->wavelength);
    case 4:
        for (i = 0; i < p->count && i < MAX_POINTS; ++i) {
            for (k = 0; k < 3; ++k) {
                if (!isfinite(p->points[i][k])) return 0;
            }
        }
        return 1;
    default:
        return 1;
    }
}

static int lim_valid(const double l[6])
{
    int k;
    for (k = 0; k < 6; ++k) {
        if (isnan(l[k])) return 0;
    }
    if ((isinf(l[0]) && l[0] > 0) || (isinf(l[1]) && l[1] < 0) || !(l[0] <= l[1])) return 0;
    for (k = 2; k < 6; ++k) {
        if (!isfinite(l[k])) return 0;
    }
    return l[2] >= 0 && l[5] >= 0 && l[3] <= l[4];
}

static int known_code(int rc) { return rc >= 0 && rc < QMPC_ERROR_COUNT; }

/* ------------------------------------------------------------------ one instance */

/* Direction-aware speed fields of the flight config (cruise_speed, speed_floor). Build with
 * -DQMPC_FUZZ_NO_CRUISE against a generated/ that predates them. */
#ifdef QMPC_FUZZ_NO_CRUISE
#define SET_CRUISE(dst, c, real) ((void)0)
#define CRUISE_OK(cfg) 1
#define CRUISE_OFF(cfg) 1
#else
#define SET_CRUISE(dst, c, real)                                                             \
    do {                                                                                     \
        (dst).cruise_speed = (real)(c)->cfg.cruise;                                          \
        (dst).speed_floor = (real)(c)->cfg.floor;                                            \
    } while (0)
#define CRUISE_OK(cfg)                                                                       \
    (isfinite((cfg).cruise_speed) && (cfg).cruise_speed >= 0 && (cfg).speed_floor >= 0          \
     && (cfg).speed_floor <= 1)
/* with the feature off the plans must equal direct solves on the configured boxes */
#define CRUISE_OFF(cfg) (!((cfg).cruise_speed > 0))
#endif

/* Actuator limits of the flight config (f_min, f_max, omega_max; the command is clamped into
 * them). Build with -DQMPC_FUZZ_NO_ACTUATOR_LIMITS against a generated/ that predates them. */
#ifdef QMPC_FUZZ_NO_ACTUATOR_LIMITS
#define SET_ACTUATOR(dst, c, real) ((void)0)
#define ACTUATOR_OK(cfg) 1
#define THRUST_IN_RANGE(cfg, f) 1
#define RATES_IN_RANGE(cfg, w) 1
#else
#define SET_ACTUATOR(dst, c, real)                                                           \
    do {                                                                                     \
        (dst).f_min = (real)(c)->cfg.f_min;                                                  \
        (dst).f_max = (real)(c)->cfg.f_max;                                                  \
        (dst).omega_max = (real)(c)->cfg.omega_max;                                          \
    } while (0)
#define ACTUATOR_OK(cfg)                                                                     \
    (isfinite((cfg).f_min) && isfinite((cfg).f_max) && (cfg).f_min > 0                      \
     && (cfg).f_max > (cfg).f_min && isfinite((cfg).omega_max) && (cfg).omega_max > 0)
/* The thrust clamp is exact. The rate rescale may round up by a few ulps, and its norm is
 * computed from squares that underflow in float32 below ~1e-19 rad/s (then nothing is
 * rescaled): 1e-12 rad/s of absolute slack keeps that physically meaningless case out (the
 * fuzzer found it with omega_max = 3.3e-33: rates 1.3e-30 were left unscaled). */
#define THRUST_IN_RANGE(cfg, f) ((f) >= (cfg).f_min && (f) <= (cfg).f_max)
#define RATES_IN_RANGE(cfg, w)                                                               \
    (sqrt((double)(w)[0] * (double)(w)[0] + (double)(w)[1] * (double)(w)[1])                \
     <= (double)(cfg).omega_max * (1.0 + 1e-5) + 1e-12)
#endif

/* Every value of the step is moderate: nothing can overflow, so INVALID_INPUT would be a false
 * alarm (and a harness that silently fills a new config field with 0 would trip it). */
#define MODERATE(x, m) (fabs((double)(x)) <= (m))

/* qmpc_<x>_flight_step_to_target() (moving-target mode), when the generated API has it.
 *  T1 status in range and == command->status; T2 NaN/Inf state, target or bad config, or an
 *  invalid box -> INVALID_INPUT with the safe command; T3 otherwise every command field
 *  finite, |jerk_k| <= j_max_k, vtp = target, mode = TARGET, w3 = 0. */
#define DEFINE_TARGET_CHECK(tag, pfx, fpfx, PFX, real)                                             \
    static void tag##_target_check(const pfx##_flight_config_t *cfg,                         \
                                   const pfx##_flight_state_t *st, const double tgt_in[3],   \
                                   int cfg_ok, int state_ok, int nulls)                       \
    {                                                                                        \
        pfx##_flight_command_t cmd;                                                          \
        real tgt[3];                                                                         \
        qmpc_status_t fs;                                                                    \
        int k, tgt_ok = 1;                                                                   \
        for (k = 0; k < 3; ++k) {                                                            \
            tgt[k] = (real)tgt_in[k];                                                        \
            tgt_ok = tgt_ok && isfinite(tgt[k]);                                             \
        }                                                                                    \
        memset(&cmd, 0xFF, sizeof cmd);                                                      \
        fs = fpfx##_flight_step_to_target(cfg, st, tgt, &cmd);                                \
        if (!(fs >= 0 && fs < QMPC_STATUS_COUNT) || cmd.status != fs)                        \
            FAIL(#tag ": to_target status %d / command->status %d", (int)fs, (int)cmd.status); \
        if (!isfinite(cmd.thrust) || (cfg_ok && !(cmd.thrust > 0)))                          \
            FAIL(#tag ": to_target thrust %g (status %d)", (double)cmd.thrust, (int)fs);     \
        for (k = 0; k < 3; ++k) {                                                            \
            if (!isfinite(cmd.body_rates[k]) || !isfinite(cmd.jerk[k]) || !isfinite(cmd.acc_cmd[k])) \
                FAIL(#tag ": to_target command NaN/Inf (status %d)", (int)fs);               \
        }                                                                                    \
        if (!cfg_ok) {            /* F0: outside the contract, finite is all that is promised */ \
            return;                                                                          \
        }                                                                                    \
        if ((!state_ok || !tgt_ok) && fs != QMPC_INVALID_INPUT)                              \
            FAIL(#tag ": to_target invalid input (state %d, target %d) gave status %d",       \
                 state_ok, tgt_ok, (int)fs);                                                 \
        if (fs == QMPC_INVALID_INPUT) {                                                      \
            for (k = 0; k < 3; ++k) {                                                        \
                if (cmd.body_rates[k] != 0 || cmd.jerk[k] != 0)                              \
                    FAIL(#tag ": to_target safe command with non-zero rate/jerk");           \
            }                                                                                \
        } else {                                                                             \
            if (!THRUST_IN_RANGE(*cfg, cmd.thrust) || !RATES_IN_RANGE(*cfg, cmd.body_rates)) \
                FAIL(#tag ": to_target thrust %.9g / rates (%.9g, %.9g) outside the actuator " \
                     "limits", (double)cmd.thrust, (double)cmd.body_rates[0],                \
                     (double)cmd.body_rates[1]);                                             \
            if (cmd.vtp.mode != QMPC_GUIDANCE_TARGET || !isfinite(cmd.vtp.cross_track)      \
                || !(cmd.vtp.cross_track >= 0) || cmd.body_rates[2] != 0)                    \
                FAIL(#tag ": to_target mode %d cross-track %g", cmd.vtp.mode,                \
                     (double)cmd.vtp.cross_track);                                           \
            for (k = 0; k < 3; ++k) {                                                        \
                int n;                                                                       \
                if (memcmp(&cmd.vtp.vtp[k], &tgt[k], sizeof(real)) != 0)                     \
                    FAIL(#tag ": to_target vtp[%d] != target", k);                           \
                if (!(fabs((double)cmd.jerk[k]) <= (double)cfg->axis[k].j_max))              \
                    FAIL(#tag ": to_target |jerk[%d]| = %.9g > j_max %.9g", k,               \
                         fabs((double)cmd.jerk[k]), (double)cfg->axis[k].j_max);             \
                for (n = 0; n < PFX##_N; ++n) {                                              \
                    if (!isfinite(cmd.axis[k].jerk[n]) || !isfinite(cmd.axis[k].position[n])) \
                        FAIL(#tag ": to_target plan %d non-finite", k);                      \
                }                                                                            \
            }                                                                                \
        }                                                                                    \
        if (nulls) {                                                                         \
            if (fpfx##_flight_step_to_target(NULL, st, tgt, &cmd) != QMPC_INVALID_INPUT       \
                || fpfx##_flight_step_to_target(cfg, NULL, tgt, &cmd) != QMPC_INVALID_INPUT   \
                || fpfx##_flight_step_to_target(cfg, st, NULL, &cmd) != QMPC_INVALID_INPUT    \
                || fpfx##_flight_step_to_target(cfg, st, tgt, NULL) != QMPC_INVALID_INPUT)    \
                FAIL(#tag ": to_target accepted a NULL argument");                           \
        }                                                                                    \
    }

#define DEFINE_INSTANCE(tag, pfx, fpfx, PFX, real)                                           \
    DEFINE_TARGET_CHECK(tag, pfx, fpfx, PFX, real)                                                 \
                                                                                             \
    static real tag##_pts[MAX_POINTS][3];                                                    \
    static real tag##_pts2[MAX_POINTS][3];                                                   \
                                                                                             \
    static void tag##_make_path(const path_in_t *in, pfx##_path_t *p, real (*pts)[3])        \
    {                                                                                        \
        int i, k;                                                                            \
        memset(p, 0, sizeof *p);                                                             \
        p->kind = in->kind;                                                                  \
        for (k = 0; k < 3; ++k) {                                                            \
            p->origin[k] = (real)in->origin[k];                                              \
            p->direction[k] = (real)in->direction[k];                                        \
        }                                                                                    \
        p->length = (real)in->length;                                                        \
        p->radius = (real)in->radius;                                                        \
        p->clockwise = in->clockwise;                                                        \
        p->amplitude = (real)in->amplitude;                                                  \
        p->wavelength = (real)in->wavelength;                                                \
        for (i = 0; i < MAX_POINTS; ++i) {                                                   \
            for (k = 0; k < 3; ++k) {                                                        \
                pts[i][k] = (real)in->points[i][k];                                          \
            }                                                                                \
        }                                                                                    \
        p->points = in->null_points ? NULL : (const real(*)[3])pts;                          \
        /* never let the C read past the array: count beyond MAX_POINTS is capped */         \
        p->count = in->count > MAX_POINTS ? MAX_POINTS : in->count;                          \
        p->closed = in->closed;                                                              \
    }                                                                                        \
                                                                                             \
    static int tag##_same_guidance(const pfx##_guidance_t *a, const pfx##_guidance_t *b)     \
    {                                                                                        \
        return memcmp(&a->s, &b->s, sizeof a->s) == 0                                        \
               && memcmp(&a->progress, &b->progress, sizeof a->progress) == 0                \
               && memcmp(a->last_pos, b->last_pos, sizeof a->last_pos) == 0                  \
               && a->lap == b->lap && a->magic == b->magic && a->kind == b->kind             \
               && a->segment == b->segment && a->done == b->done;                            \
    }                                                                                        \
                                                                                             \
    static int tag##_same_vtp(const pfx##_vtp_t *a, const pfx##_vtp_t *b)                    \
    {                                                                                        \
        return memcmp(a->vtp, b->vtp, sizeof a->vtp) == 0                                    \
               && memcmp(a->nearest, b->nearest, sizeof a->nearest) == 0                     \
               && memcmp(&a->cross_track, &b->cross_track, sizeof a->cross_track) == 0       \
               && memcmp(&a->progress, &b->progress, sizeof a->progress) == 0                \
               && a->mode == b->mode;                                                        \
    }                                                                                        \
                                                                                             \
    static void tag##_run(const case_t *c)                                                   \
    {                                                                                        \
        pfx##_path_t path, path2;                                                            \
        pfx##_flight_config_t cfg;                                                           \
        pfx##_guidance_t g;                                                                  \
        real pos0[3];                                                                        \
        int rc, i, k, chk, chk2, cfg_moderate, cfg_ok;                                       \
        qmpc_error_t cfg_err;                                                                \
        tag##_make_path(&c->path, &path, tag##_pts);                                         \
        tag##_make_path(&c->path2, &path2, tag##_pts2);                                      \
        chk = pfx##_path_check(&path);                                                       \
        chk2 = pfx##_path_check(&path2);                                                     \
        if (!known_code(chk) || !known_code(chk2))                                           \
            FAIL(#tag ": path_check returned unknown code %d / %d", chk, chk2);              \
        if (strcmp(qmpc_error_name(chk), "unknown") == 0)                                    \
            FAIL(#tag ": qmpc_error_name(%d) is unknown", chk);                              \
        if (chk == 0 && !used_fields_finite(&c->path))                                       \
            FAIL(#tag ": path with a NaN/Inf field accepted");                               \
        if (chk == 0 && (c->path.kind < 1 || c->path.kind > 4))                              \
            FAIL(#tag ": path kind %d accepted", c->path.kind);                              \
        memset(&cfg, 0, sizeof cfg);                                                         \
        for (k = 0; k < 3; ++k) {                                                            \
            cfg.axis[k].p_min = (real)c->cfg.lim[k][0];                                      \
            cfg.axis[k].p_max = (real)c->cfg.lim[k][1];                                      \
            cfg.axis[k].v_max = (real)c->cfg.lim[k][2];                                      \
            cfg.axis[k].a_min = (real)c->cfg.lim[k][3];                                      \
            cfg.axis[k].a_max = (real)c->cfg.lim[k][4];                                      \
            cfg.axis[k].j_max = (real)c->cfg.lim[k][5];                                      \
        }                                                                                    \
        cfg.g = (real)c->cfg.g;                                                              \
        cfg.lookahead = (real)c->cfg.lookahead;                                              \
        cfg.attitude_gain = (real)c->cfg.gain;                                               \
        SET_CRUISE(cfg, c, real);                                                            \
        SET_ACTUATOR(cfg, c, real);                                                          \
        cfg_moderate = 1;                                                                    \
        for (k = 0; k < 3; ++k) {                                                            \
            cfg_moderate = cfg_moderate && MODERATE(cfg.axis[k].v_max, 1e4)                  \
                           && MODERATE(cfg.axis[k].a_min, 1e4) && MODERATE(cfg.axis[k].a_max, 1e4) \
                           && MODERATE(cfg.axis[k].j_max, 1e4)                               \
                           && (isinf(cfg.axis[k].p_min) || MODERATE(cfg.axis[k].p_min, 1e5)) \
                           && (isinf(cfg.axis[k].p_max) || MODERATE(cfg.axis[k].p_max, 1e5)); \
        }                                                                                    \
        cfg_err = pfx##_flight_config_check(&cfg);                                           \
        cfg_ok = cfg_err == QMPC_OK;                                                         \
        {                                                                                    \
            int rule = isfinite(cfg.g) && cfg.g > 0 && isfinite(cfg.attitude_gain)           \
                       && cfg.attitude_gain >= 0 && CRUISE_OK(cfg) && ACTUATOR_OK(cfg)       \
                       && isfinite(cfg.lookahead)                                            \
                       && (double)cfg.lookahead >= pfx##_guidance_min_size                   \
                       && (double)cfg.lookahead <= pfx##_guidance_max_coord                  \
                       && cfg.rate_lead >= 0 && cfg.rate_lead <= 1;                          \
            for (k = 0; k < 3; ++k) {                                                        \
                double ld[6];                                                                \
                ld[0] = (double)cfg.axis[k].p_min; ld[1] = (double)cfg.axis[k].p_max;        \
                ld[2] = (double)cfg.axis[k].v_max; ld[3] = (double)cfg.axis[k].a_min;        \
                ld[4] = (double)cfg.axis[k].a_max; ld[5] = (double)cfg.axis[k].j_max;        \
                rule = rule && lim_valid(ld);                                                \
            }                                                                                \
            if (rule != cfg_ok)                                                              \
                FAIL(#tag ": flight_config_check gave %d (%s), the contract says %s", (int)cfg_err, \
                     qmpc_error_name((int)cfg_err), rule ? "valid" : "invalid");             \
        }                                                                                    \
        memset(&g, 0, sizeof g);                                                             \
        for (k = 0; k < 3; ++k) pos0[k] = (real)c->st[0].p[k];                               \
        g_step = -1;                                                                         \
        if (c->init) {                                                                       \
            pfx##_guidance_t before;                                                         \
            memset(&g, 0x3C, sizeof g);                                                      \
            before = g;                                                                      \
            rc = pfx##_guidance_init(&g, &path, pos0);                                       \
            if (!known_code(rc)) FAIL(#tag ": init returned unknown code %d", rc);           \
            if (chk != 0 && rc != chk)                                                       \
                FAIL(#tag ": init on an invalid path returned %d, path_check %d", rc, chk);  \
            if (rc != 0 && memcmp(&g, &before, sizeof g) != 0)                               \
                FAIL(#tag ": init failed (%d) but changed the guidance state", rc);          \
            if (rc != 0) memset(&g, 0, sizeof g);                                            \
        }                                                                                    \
        if (c->nulls) {                                                                      \
            pfx##_flight_state_t st;                                                         \
            pfx##_flight_command_t cmd;                                                      \
            pfx##_vtp_t out;                                                                 \
            memset(&st, 0, sizeof st);                                                       \
            st.R[0][0] = st.R[1][1] = st.R[2][2] = (real)1;                                  \
            if (pfx##_path_check(NULL) != QMPC_ERR_NULL) FAIL(#tag ": path_check(NULL)");     \
            if (pfx##_flight_config_check(NULL) != QMPC_ERR_NULL)                            \
                FAIL(#tag ": flight_config_check(NULL)");                                    \
            if (pfx##_guidance_init(NULL, &path, pos0) != QMPC_ERR_NULL                      \
                || pfx##_guidance_init(&g, NULL, pos0) != QMPC_ERR_NULL                      \
                || pfx##_guidance_update(&g, &path, NULL, cfg.lookahead, &out) != QMPC_ERR_NULL \
                || pfx##_guidance_update(&g, &path, pos0, cfg.lookahead, NULL) != QMPC_ERR_NULL) \
                FAIL(#tag ": guidance accepted a NULL argument");                            \
            if (fpfx##_flight_step(NULL, &path, &cfg, &st, &cmd) != QMPC_INVALID_INPUT        \
                || fpfx##_flight_step(&g, NULL, &cfg, &st, &cmd) != QMPC_INVALID_INPUT        \
                || fpfx##_flight_step(&g, &path, NULL, &st, &cmd) != QMPC_INVALID_INPUT       \
                || fpfx##_flight_step(&g, &path, &cfg, NULL, &cmd) != QMPC_INVALID_INPUT      \
                || fpfx##_flight_step(&g, &path, &cfg, &st, NULL) != QMPC_INVALID_INPUT)      \
                FAIL(#tag ": flight_step accepted a NULL argument");                         \
        }                                                                                    \
        for (i = 0; i < c->nsteps; ++i) {                                                    \
            const state_in_t *s = &c->st[i];                                                 \
            const pfx##_path_t *pp = i >= c->switch_at ? &path2 : &path;                     \
            const int pchk = i >= c->switch_at ? chk2 : chk;                                 \
            pfx##_flight_state_t st;                                                         \
            pfx##_flight_command_t cmd;                                                      \
            pfx##_guidance_t before = g, gu = g, gf = g;                                     \
            pfx##_vtp_t out, out_before;                                                     \
            qmpc_status_t fs, worst = QMPC_SOLVED;                                           \
            int urc, state_ok = 1, j, moderate;                                              \
            g_step = i;                                                                      \
            for (k = 0; k < 3; ++k) {                                                        \
                st.p[k] = (real)s->p[k];                                                     \
                st.v[k] = (real)s->v[k];                                                     \
                st.a[k] = (real)s->a[k];                                                     \
                for (j = 0; j < 3; ++j) st.R[k][j] = (real)s->R[k][j];                       \
            }                                                                                \
            /* --- guidance alone */                                                         \
            memset(&out, 0xC3, sizeof out);                                                  \
            out_before = out;                                                                \
            urc = pfx##_guidance_update(&gu, pp, st.p, cfg.lookahead, &out);                 \
            if (!known_code(urc)) FAIL(#tag ": update returned unknown code %d", urc);       \
            if (pchk != 0 && urc != pchk)                                                    \
                FAIL(#tag ": update on an invalid path returned %d, path_check %d", urc, pchk); \
            if (urc != 0) {                                                                  \
                if (memcmp(&gu, &before, sizeof gu) != 0)                                    \
                    FAIL(#tag ": update failed (%d) but changed the guidance state", urc);   \
                if (memcmp(&out, &out_before, sizeof out) != 0)                              \
                    FAIL(#tag ": update failed (%d) but wrote the output", urc);             \
            } else {                                                                         \
                for (k = 0; k < 3; ++k) {                                                    \
                    if (!isfinite(out.vtp[k]) || !isfinite(out.nearest[k]))                  \
                        FAIL(#tag ": update OK with non-finite VTP / nearest point");         \
                }                                                                            \
                if (!isfinite(out.cross_track) || !(out.cross_track >= 0)                    \
                    || !isfinite(out.progress))                                              \
                    FAIL(#tag ": update OK with cross-track %g progress %g",                 \
                         (double)out.cross_track, (double)out.progress);                     \
                if (out.mode < 0 || out.mode > 3) FAIL(#tag ": update mode %d", out.mode);   \
                if (out.progress < before.progress)                                          \
                    FAIL(#tag ": progress went back from %.9g to %.9g",                      \
                         (double)before.progress, (double)out.progress);                     \
                if (out.progress != gu.progress)                                             \
                    FAIL(#tag ": reported progress differs from the stored progress");       \
            }                                                                                \
            /* --- flight step */                                                           \
            memset(&cmd, 0xFF, sizeof cmd);          /* all-ones bytes: NaN reals */         \
            fs = fpfx##_flight_step(&gf, pp, &cfg, &st, &cmd);                                \
            if (!(fs >= 0 && fs < QMPC_STATUS_COUNT)) FAIL(#tag ": flight status %d", (int)fs); \
            if (cmd.status != fs)                                                            \
                FAIL(#tag ": flight returned %d, command->status %d", (int)fs, (int)cmd.status); \
            for (k = 0; k < 3; ++k) {                                                        \
                state_ok = state_ok && isfinite(st.p[k]) && isfinite(st.v[k])                \
                           && isfinite(st.a[k]);                                             \
                for (j = 0; j < 3; ++j) state_ok = state_ok && isfinite(st.R[k][j]);         \
            }                                                                                \
            moderate = cfg_ok && state_ok && urc == 0 && MODERATE(cfg.g, 1e3)                \
                       && MODERATE(cfg.attitude_gain, 1e3) && cfg_moderate;                  \
            for (k = 0; k < 3; ++k) {                                                        \
                moderate = moderate && MODERATE(st.p[k], 1e5) && MODERATE(st.v[k], 1e4)      \
                           && MODERATE(st.a[k], 1e4);                                        \
                for (j = 0; j < 3; ++j) moderate = moderate && MODERATE(st.R[k][j], 2.0);    \
            }                                                                                \
            if (moderate && fs == QMPC_INVALID_INPUT)                                        \
                FAIL(#tag ": moderate valid step gave INVALID_INPUT");                       \
            if (!isfinite(cmd.thrust) || (cfg_ok && !(cmd.thrust > 0)))                      \
                FAIL(#tag ": thrust %g (status %d)", (double)cmd.thrust, (int)fs);           \
            for (k = 0; k < 3; ++k) {                                                        \
                if (!isfinite(cmd.body_rates[k]) || !isfinite(cmd.jerk[k])                   \
                    || !isfinite(cmd.acc_cmd[k]))                                            \
                    FAIL(#tag ": command NaN/Inf (status %d): rate %g jerk %g acc %g", (int)fs, \
                         (double)cmd.body_rates[k], (double)cmd.jerk[k], (double)cmd.acc_cmd[k]); \
            }                                                                                \
            if (fs == QMPC_INVALID_INPUT && memcmp(&gf, &before, sizeof gf) != 0)            \
                FAIL(#tag ": flight INVALID_INPUT but the guidance state changed");          \
            if (!cfg_ok) {      /* F0: outside the contract; finite is all that is promised */ \
                tag##_target_check(&cfg, &st, c->target[i], cfg_ok, state_ok, 0);             \
                g = gf;                                                                      \
                continue;                                                                    \
            }                                                                                \
            if (!state_ok && cmd.error != QMPC_ERR_STATE)                                    \
                FAIL(#tag ": invalid state but error %d", (int)cmd.error);                   \
            if (state_ok && urc != 0 && (int)cmd.error != urc)                               \
                FAIL(#tag ": flight error %d, update() gave %d", (int)cmd.error, urc);       \
            if ((!state_ok || urc != 0) && fs != QMPC_INVALID_INPUT)                         \
                FAIL(#tag ": invalid input (state ok %d, guidance %d) gave status %d", state_ok, \
                     urc, (int)fs);                                                          \
            if (fs == QMPC_INVALID_INPUT && state_ok && urc == 0 && cmd.error != QMPC_ERR_OVERFLOW) \
                FAIL(#tag ": refused a valid step with error %d", (int)cmd.error);           \
            if (fs != QMPC_INVALID_INPUT && cmd.error != QMPC_OK)                            \
                FAIL(#tag ": status %d with error %d", (int)fs, (int)cmd.error);             \
            if (fs == QMPC_INVALID_INPUT) {                                                  \
                if (memcmp(&gf, &before, sizeof gf) != 0)                                    \
                    FAIL(#tag ": flight INVALID_INPUT but the guidance state changed");      \
                for (k = 0; k < 3; ++k) {                                                    \
                    if (cmd.body_rates[k] != 0 || cmd.jerk[k] != 0)                          \
                        FAIL(#tag ": safe command with non-zero rate/jerk");                 \
                }                                                                            \
            } else {                                                                         \
                if (urc != 0)                                                                \
                    FAIL(#tag ": flight succeeded although update() gave %d", urc);          \
                if (!tag##_same_guidance(&gf, &gu))                                          \
                    FAIL(#tag ": flight guidance state differs from a direct update()");     \
                if (!tag##_same_vtp(&cmd.vtp, &out))                                         \
                    FAIL(#tag ": flight VTP differs from a direct update()");                \
                if (cmd.body_rates[2] != 0) FAIL(#tag ": yaw rate %g", (double)cmd.body_rates[2]); \
                if (!THRUST_IN_RANGE(cfg, cmd.thrust))                                       \
                    FAIL(#tag ": thrust %.9g outside the actuator range", (double)cmd.thrust); \
                if (!RATES_IN_RANGE(cfg, cmd.body_rates))                                    \
                    FAIL(#tag ": body rates (%.9g, %.9g) above omega_max",                   \
                         (double)cmd.body_rates[0], (double)cmd.body_rates[1]);              \
                for (k = 0; k < 3; ++k) {                                                    \
                    pfx##_axis_result_t direct;                                              \
                    real x0[3];                                                              \
                    int n;                                                                   \
                    const pfx##_axis_result_t *ax = &cmd.axis[k];                            \
                    x0[0] = st.p[k]; x0[1] = st.v[k]; x0[2] = st.a[k];                       \
                    if (!(fabs((double)cmd.jerk[k]) <= (double)cfg.axis[k].j_max))           \
                        FAIL(#tag ": |jerk[%d]| = %.9g > j_max %.9g", k,                     \
                             fabs((double)cmd.jerk[k]), (double)cfg.axis[k].j_max);          \
                    if (memcmp(&cmd.jerk[k], &ax->jerk[0], sizeof(real)) != 0)               \
                        FAIL(#tag ": command jerk[%d] != plan jerk[0]", k);                  \
                    if (ax->status == QMPC_INVALID_INPUT || ax->status < 0                   \
                        || ax->status >= QMPC_STATUS_COUNT)                                  \
                        FAIL(#tag ": axis %d status %d in a successful step", k, (int)ax->status); \
                    worst = ax->status > worst ? ax->status : worst;                         \
                    for (n = 0; n < PFX##_N; ++n) {                                          \
                        if (!isfinite(ax->jerk[n]) || !isfinite(ax->position[n])             \
                            || !isfinite(ax->velocity[n]) || !isfinite(ax->acceleration[n])) \
                            FAIL(#tag ": axis %d plan non-finite at %d", k, n);              \
                    }                                                                        \
                    memset(&direct, 0, sizeof direct);                                       \
                    if (CRUISE_OFF(cfg)                                                      \
                        && (fpfx##_axis_solve(x0, out.vtp[k], &cfg.axis[k], &direct) != ax->status \
                            || memcmp(direct.jerk, ax->jerk, sizeof direct.jerk) != 0        \
                            || memcmp(direct.position, ax->position, sizeof direct.position) != 0 \
                            || direct.iterations != ax->iterations))                         \
                        FAIL(#tag ": axis %d plan differs from a direct axis solve", k);     \
                }                                                                            \
                if (worst != fs) FAIL(#tag ": status %d but worst axis %d", (int)fs, (int)worst); \
            }                                                                                \
            tag##_target_check(&cfg, &st, c->target[i], cfg_ok, state_ok, c->nulls && i == 0); \
            g = gf;                                                                          \
        }                                                                                    \
    }

DEFINE_INSTANCE(d, qmpc_f64, qmpc_report_f64, QMPC_F64, double)
DEFINE_INSTANCE(f, qmpc_f32, qmpc_report_f32, QMPC_F32, float)
DEFINE_INSTANCE(sd, qmpc_f64, qmpc_smooth_f64, QMPC_F64, double)
DEFINE_INSTANCE(sf, qmpc_f32, qmpc_smooth_f32, QMPC_F32, float)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode_case(data, size, &g_case);
    if (verbose()) {
        fprintf(stderr, "decoded case:\n");
        dump_case(&g_case, MAX_STEPS);
    }
    d_run(&g_case);
    f_run(&g_case);
    sd_run(&g_case);
    sf_run(&g_case);
    return 0;
}
