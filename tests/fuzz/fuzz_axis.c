/* libFuzzer target: one axis of the jerk MPC, every generated instance (f64, f32, and the
 * jerk-weighted s64, s32 when generated/ has them).
 *
 * Build (tests/fuzz/run_fuzz.sh does this):
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *         -Igenerated/include -Igenerated/src generated/src/[*].c tests/fuzz/fuzz_axis.c -lm \
 *         -o fuzz_axis
 * Replay one input with the decoded case printed: QMPC_FUZZ_VERBOSE=1 ./fuzz_axis FILE
 *
 * The fuzz bytes are decoded (never read as a C struct) into a state (p0, v0, a0), a target
 * and six limits. Every real is drawn by a selector byte from one of several encodings:
 * realistic scaled integers, log-uniform magnitudes, a table of special values (NaN, +-Inf,
 * +-0, denormals, FLT_MAX, 1e300, ...), raw float/double bit patterns, or "a limit plus a few
 * ulps" so states sit exactly on and just outside the box. A flag byte can repair the limits
 * into a consistent box, so most of the time goes into the solver rather than the rejection.
 *
 * Properties checked for each instance (abort() on violation, with a description on stderr):
 *  P1 returned status == out->status, and status in [0, QMPC_STATUS_COUNT)
 *  P2 every output (jerk, position, velocity, acceleration) is finite
 *  P3 |jerk[k]| <= j_max (exactly: the solver clamps) whenever the status is not INVALID_INPUT
 *  P4 NaN/Inf state or target, NaN limit, infinite v/a/j limit, or inconsistent limits
 *     (p_min > p_max, p_min = +Inf, p_max = -Inf, v_max < 0, j_max < 0, a_min > a_max)
 *     -> INVALID_INPUT
 *  P5 INVALID_INPUT -> all outputs exactly 0 and iterations 0
 *  P6 0 <= iterations <= qmpc_<x>_max_iter
 *  P7 valid, moderate data (every |value| <= 1e6) within the instance's resolvable range
 *     (qmpc_<x>_resolvable_range: offsets per unit j_max) is never INVALID_INPUT; offsets
 *     beyond the range always are
 *  P8 deterministic and reentrant: a second solve gives bit-identical output
 *  P9 qmpc_<x>_axis_solve_batch == the single solves (jerk bits, status, iterations)
 *  P10 NULL state / limits -> INVALID_INPUT; NULL out -> INVALID_INPUT, nothing written
 *  P11 qmpc_status_name() of any int is a non-NULL string
 *  P12 warm start: qmpc_<x>_axis_solve_warm from a warm state built from the fuzz bytes (raw
 *     struct bytes; this instance's tag with fuzzed phase, count and ids; another instance's
 *     tag; or the state a real solve left) is never worse than the cold solve (the same
 *     status, or SOLVED < INFEASIBLE < MAX_ITER better: a warm start may prove feasible to the
 *     tolerance a problem the cold one calls infeasible at the tolerance's edge, or finish
 *     where the cold one reaches the cap; INVALID_INPUT exactly when cold), the properties
 *     P2, P3, P5, iterations <= 2 * max_iter + N (both attempts counted), and leaves a state
 *     that is empty after INVALID_INPUT / MAX_ITER and holds <= QMPC_<P>_WARM_MAX_ACTIVE ids otherwise; a second
 *     warm solve from that state gives the same status again
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"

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
    0.0, -0.0, NAN, INFINITY, -INFINITY, 1.0, -1.0, 1e-300, -1e-300, 4.9406564584124654e-324,
    1.17549435e-38, 1.4e-45, (double)FLT_MAX, -(double)FLT_MAX, 3.5e38, -3.5e38, 1e38, -1e38,
    1e300, -1e300, DBL_MAX, -DBL_MAX, 1e6, -1e6, 1e7, 1e20, -1e20, 1e-7, 16777217.0, 0.5,
    9.81, 60.0,
};
#define NSPECIAL ((int)(sizeof SPECIALS / sizeof SPECIALS[0]))

/* One real: selector byte, then the payload of the chosen encoding. `scale` is the typical
 * magnitude of the quantity; `ref` (may be NULL) are values it can be pinned to. */
static double rd_real_raw(rd_t *r, double scale, const double *ref, int nref)
{
    const uint8_t sel = rd_u8(r);
    switch (sel % 10) {
    case 0: case 1: case 2:     /* realistic: int16 scaled to [-scale, scale] */
        return (double)(int16_t)rd_bytes(r, 2) / 32768.0 * scale;
    case 3: {                   /* log-uniform magnitude 1e-12 .. 1e12 times sign */
        const double m = (double)(int16_t)rd_bytes(r, 2) / 32768.0;
        const int e = (int)(rd_u8(r) % 25) - 12;
        return m * pow(10.0, e);
    }
    case 4:
        return SPECIALS[rd_u8(r) % NSPECIAL];
    case 5: {                   /* raw double bits */
        double x;
        uint64_t b = rd_bytes(r, 8);
        memcpy(&x, &b, sizeof x);
        return x;
    }
    case 6: {                   /* raw float bits */
        float x;
        uint32_t b = (uint32_t)rd_bytes(r, 4);
        memcpy(&x, &b, sizeof x);
        return (double)x;
    }
    case 7:                     /* small exact multiples: ties, zeros, equal bounds */
        return (double)(int8_t)rd_u8(r) * scale / 64.0;
    case 8:                     /* pinned to a reference value, moved by a few ulps */
        if (ref != NULL && nref > 0) {
            double x = ref[rd_u8(r) % nref];
            int steps = (int)(int8_t)rd_u8(r) % 5;
            const int neg = (sel / 10) & 1;
            if (neg) {
                x = -x;
            }
            while (steps > 0) {
                x = nextafter(x, INFINITY);
                --steps;
            }
            while (steps < 0) {
                x = nextafter(x, -INFINITY);
                ++steps;
            }
            return x;
        }
        return 0.0;
    default:                    /* uniform in [-4 scale, 4 scale] with fine resolution */
        return ((double)(uint32_t)rd_bytes(r, 4) / 4294967295.0 - 0.5) * 8.0 * scale;
    }
}

/* Campaign profile: -DQMPC_FUZZ_MAX_ABS=1e6 folds every finite magnitude into (-MAX_ABS, MAX_ABS)
 * (NaN and Inf are kept), so the fuzzer explores the realistic domain only. */
static double rd_real(rd_t *r, double scale, const double *ref, int nref)
{
    double x = rd_real_raw(r, scale, ref, nref);
#ifdef QMPC_FUZZ_MAX_ABS
    if (isfinite(x) && fabs(x) >= (double)(QMPC_FUZZ_MAX_ABS)) {
        x = fmod(x, (double)(QMPC_FUZZ_MAX_ABS));
    }
#endif
    return x;
}

/* ------------------------------------------------------------------ checks */

#define FAIL(...)                                                                            \
    do {                                                                                     \
        fprintf(stderr, "fuzz_axis property violated: " __VA_ARGS__);                        \
        fprintf(stderr, "\n");                                                               \
        dump_case();                                                                         \
        abort();                                                                             \
    } while (0)

static double g_in[10];   /* current case (double values) for the failure report */

static void dump_case(void)
{
    fprintf(stderr,
            "  state %.17g %.17g %.17g target %.17g\n"
            "  limits p[%.17g, %.17g] v %.17g a[%.17g, %.17g] j %.17g\n",
            g_in[0], g_in[1], g_in[2], g_in[3], g_in[4], g_in[5], g_in[6], g_in[7], g_in[8],
            g_in[9]);
}

static int verbose(void)
{
    static int v = -1;
    if (v < 0) {
        const char *e = getenv("QMPC_FUZZ_VERBOSE");
        v = e != NULL && e[0] != '\0' && e[0] != '0';
    }
    return v;
}

/* Independent statement of the documented input contract (docs/api.md, qmpc_<x>_axis.h). */
#define DEFINE_CONTRACT(tag, real)                                                          \
    static int tag##_limits_valid(const real l[6])                                          \
    {                                                                                       \
        int k;                                                                              \
        for (k = 0; k < 6; ++k) {                                                           \
            if (isnan(l[k])) {                                                              \
                return 0;                                                                   \
            }                                                                               \
        }                                                                                   \
        if (isinf(l[0]) && l[0] > 0) return 0;                                              \
        if (isinf(l[1]) && l[1] < 0) return 0;                                              \
        if (!(l[0] <= l[1])) return 0;                                                      \
        for (k = 2; k < 6; ++k) {                                                           \
            if (!isfinite(l[k])) return 0;                                                  \
        }                                                                                   \
        return l[2] >= 0 && l[5] >= 0 && l[3] <= l[4];                                      \
    }

DEFINE_CONTRACT(d, double)
DEFINE_CONTRACT(f, float)
DEFINE_CONTRACT(sd, double)
DEFINE_CONTRACT(sf, float)

/* How much of the resolvable range the offsets use (> 1: the solver refuses), from the
 * instance's values in double: the contract of qmpc_<x>_resolvable_range. */
#define DEFINE_RANGE_USE(real)                                                              \
    static double range_use_##real(const real st[3], real tgt, const real lim[6],           \
                                   const double range[4])                                   \
    {                                                                                       \
        const double j = (double)lim[5];                                                    \
        double off[4], use = 0.0;                                                           \
        int k;                                                                              \
        if (j == 0.0) return 0.0;                                                           \
        off[0] = fabs((double)tgt - (double)st[0]);                                         \
        off[1] = fmax(fmax((double)lim[0] - (double)st[0], (double)st[0] - (double)lim[1]), 0.0); \
        off[2] = fmax(fabs((double)st[1]) - (double)lim[2], 0.0);                           \
        off[3] = fmax(fmax((double)lim[3] - (double)st[2], (double)st[2] - (double)lim[4]), 0.0); \
        for (k = 0; k < 4; ++k) use = fmax(use, off[k] / (range[k] * j));                   \
        return use;                                                                         \
    }
DEFINE_RANGE_USE(double)
DEFINE_RANGE_USE(float)

/* One instance: solve, check P1-P8, P10; returns the status. */
#define DEFINE_CHECK(tag, tpfx, pfx, real, NN)                                                    \
    static int check_##tag(const real st[3], real tgt, const real lim[6], int nulls)        \
    {                                                                                       \
        tpfx##_axis_limits_t L;                                                              \
        tpfx##_axis_result_t out, again;                                                     \
        qmpc_status_t s;                                                                    \
        int k, valid, finite_in, moderate;                                                  \
        for (k = 0; k < 3; ++k) g_in[k] = (double)st[k];                                    \
        g_in[3] = (double)tgt;                                                              \
        for (k = 0; k < 6; ++k) g_in[4 + k] = (double)lim[k];                               \
        if (verbose()) { fprintf(stderr, #tag " case:\n"); dump_case(); }                 \
        L.p_min = lim[0]; L.p_max = lim[1]; L.v_max = lim[2];                               \
        L.a_min = lim[3]; L.a_max = lim[4]; L.j_max = lim[5];                               \
        memset(&out, 0xA5, sizeof out);                                                     \
        s = pfx##_axis_solve(st, tgt, &L, &out);                                            \
        if (!(s >= 0 && s < QMPC_STATUS_COUNT)) FAIL(#tag ": status %d out of range", (int)s); \
        if (out.status != s) FAIL(#tag ": returned %d but out->status %d", (int)s, (int)out.status); \
        for (k = 0; k < NN; ++k) {                                                          \
            if (!isfinite(out.jerk[k]) || !isfinite(out.position[k])                        \
                || !isfinite(out.velocity[k]) || !isfinite(out.acceleration[k]))            \
                FAIL(#tag ": non-finite output at k=%d (jerk %g p %g v %g a %g), status %d", \
                     k, (double)out.jerk[k], (double)out.position[k],                       \
                     (double)out.velocity[k], (double)out.acceleration[k], (int)s);         \
        }                                                                                   \
        valid = tag##_limits_valid(lim);                                                    \
        finite_in = isfinite(st[0]) && isfinite(st[1]) && isfinite(st[2]) && isfinite(tgt); \
        if ((!valid || !finite_in) && s != QMPC_INVALID_INPUT)                              \
            FAIL(#tag ": invalid input (limits valid %d, state/target finite %d) gave status %d", \
                 valid, finite_in, (int)s);                                                 \
        if (s == QMPC_INVALID_INPUT) {                                                      \
            for (k = 0; k < NN; ++k) {                                                      \
                if (out.jerk[k] != 0 || out.position[k] != 0 || out.velocity[k] != 0        \
                    || out.acceleration[k] != 0)                                            \
                    FAIL(#tag ": INVALID_INPUT with non-zero output at k=%d", k);           \
            }                                                                               \
            if (out.iterations != 0) FAIL(#tag ": INVALID_INPUT with iterations %d", out.iterations); \
        } else {                                                                            \
            for (k = 0; k < NN; ++k) {                                                      \
                if (!(fabs((double)out.jerk[k]) <= (double)lim[5]))                         \
                    FAIL(#tag ": |jerk[%d]| = %.9g > j_max = %.9g, status %d", k,           \
                         fabs((double)out.jerk[k]), (double)lim[5], (int)s);                \
            }                                                                               \
        }                                                                                   \
        if (out.iterations < 0 || out.iterations > pfx##_max_iter)                          \
            FAIL(#tag ": iterations %d outside [0, %d]", out.iterations, pfx##_max_iter);   \
        moderate = valid && finite_in;                                                      \
        for (k = 0; k < 3; ++k) moderate = moderate && fabs((double)st[k]) <= 1e6;          \
        moderate = moderate && fabs((double)tgt) <= 1e6;                                    \
        for (k = 0; k < 6; ++k) moderate = moderate && fabs((double)lim[k]) <= 1e6;         \
        if (moderate) {                                                                     \
            const double use = range_use_##real(st, tgt, lim, pfx##_resolvable_range);      \
            if (use < 1.0 - 1e-5 && s == QMPC_INVALID_INPUT)                                \
                FAIL(#tag ": moderate valid data within the range (%.6g) gave INVALID_INPUT", use); \
            if (use > 1.0 + 1e-5 && s != QMPC_INVALID_INPUT)                                \
                FAIL(#tag ": offsets beyond the resolvable range (%.6g) gave status %d", use, (int)s); \
        }                                                                                   \
        memset(&again, 0x5A, sizeof again);                                                 \
        if (pfx##_axis_solve(st, tgt, &L, &again) != s                                      \
            || memcmp(out.jerk, again.jerk, sizeof out.jerk) != 0                           \
            || memcmp(out.position, again.position, sizeof out.position) != 0               \
            || memcmp(out.velocity, again.velocity, sizeof out.velocity) != 0               \
            || memcmp(out.acceleration, again.acceleration, sizeof out.acceleration) != 0   \
            || out.iterations != again.iterations)                                          \
            FAIL(#tag ": second solve differs (not deterministic)");                        \
        if (nulls) {                                                                        \
            tpfx##_axis_result_t z;                                                          \
            memset(&z, 0x77, sizeof z);                                                     \
            if (pfx##_axis_solve(NULL, tgt, &L, &z) != QMPC_INVALID_INPUT                   \
                || z.status != QMPC_INVALID_INPUT)                                          \
                FAIL(#tag ": NULL state not rejected");                                     \
            memset(&z, 0x77, sizeof z);                                                     \
            if (pfx##_axis_solve(st, tgt, NULL, &z) != QMPC_INVALID_INPUT                   \
                || z.status != QMPC_INVALID_INPUT)                                          \
                FAIL(#tag ": NULL limits not rejected");                                    \
            if (pfx##_axis_solve(st, tgt, &L, NULL) != QMPC_INVALID_INPUT)                  \
                FAIL(#tag ": NULL out not rejected");                                       \
        }                                                                                   \
        return (int)s;                                                                      \
    }

DEFINE_CHECK(d, qmpc_f64, qmpc_report_f64, double, QMPC_F64_N)
DEFINE_CHECK(f, qmpc_f32, qmpc_report_f32, float, QMPC_F32_N)
DEFINE_CHECK(sd, qmpc_f64, qmpc_smooth_f64, double, QMPC_F64_N)
DEFINE_CHECK(sf, qmpc_f32, qmpc_smooth_f32, float, QMPC_F32_N)

/* P9: batch of m rows (the first row is the checked case) equals single solves. */
#define DEFINE_BATCH(tag, tpfx, pfx, real, NN)                                                    \
    static void batch_##tag(int m, const real *states, const real *tg, const real lim[6])   \
    {                                                                                       \
        tpfx##_axis_limits_t L;                                                              \
        real jerk[4 * NN];                                                                  \
        int status[4], iters[4], i;                                                         \
        L.p_min = lim[0]; L.p_max = lim[1]; L.v_max = lim[2];                               \
        L.a_min = lim[3]; L.a_max = lim[4]; L.j_max = lim[5];                               \
        pfx##_axis_solve_batch(m, states, tg, &L, jerk, status, iters);                     \
        for (i = 0; i < m; ++i) {                                                           \
            tpfx##_axis_result_t one;                                                        \
            const qmpc_status_t s = pfx##_axis_solve(states + 3 * i, tg[i], &L, &one);      \
            if ((int)s != status[i] || one.iterations != iters[i]                           \
                || memcmp(one.jerk, jerk + NN * i, sizeof one.jerk) != 0)                   \
                FAIL(#tag ": batch row %d differs from the single solve", i);               \
        }                                                                                   \
    }

DEFINE_BATCH(d, qmpc_f64, qmpc_report_f64, double, QMPC_F64_N)
DEFINE_BATCH(f, qmpc_f32, qmpc_report_f32, float, QMPC_F32_N)
DEFINE_BATCH(sd, qmpc_f64, qmpc_smooth_f64, double, QMPC_F64_N)
DEFINE_BATCH(sf, qmpc_f32, qmpc_smooth_f32, float, QMPC_F32_N)

/* P12: warm start from a state made of fuzz bytes (see the header); cold = the checked
 * cold status of this case. `mode` picks how the state is built. */
#define DEFINE_WARM(nm, tpfx, pfx, real, NN, other)                                          \
    static void warm_##nm(rd_t *r, const real st[3], real tgt, const real lim[6], int cold, \
                           const real st2[3], real tgt2)                                    \
    {                                                                                       \
        tpfx##_axis_limits_t L;                                                              \
        tpfx##_axis_warm_t w, probe;                                                         \
        tpfx##_axis_result_t out;                                                            \
        qmpc_status_t s;                                                                    \
        unsigned char *raw = (unsigned char *)&w;                                           \
        const uint8_t mode = rd_u8(r);                                                      \
        int pass, k;                                                                        \
        L.p_min = lim[0]; L.p_max = lim[1]; L.v_max = lim[2];                               \
        L.a_min = lim[3]; L.a_max = lim[4]; L.j_max = lim[5];                               \
        memset(&w, 0, sizeof w);                                                            \
        /* a real state of this instance (tag) from another problem, and of another one */  \
        pfx##_axis_warm_reset(&probe);                                                      \
        pfx##_axis_solve_warm(st2, tgt2, &L, &probe, &out);                                 \
        switch (mode % 5) {                                                                 \
        case 0:                                     /* raw bytes */                         \
            for (k = 0; k < (int)sizeof w; ++k) raw[k] = rd_u8(r);                          \
            break;                                                                          \
        case 1:                                     /* the tag, fuzzed contents */          \
        case 2:                                                                             \
            w.tag = probe.tag != 0 ? probe.tag : 1u;                                        \
            w.phase = (signed char)(mode % 5 == 1 ? 1 + (rd_u8(r) & 1) : (int8_t)rd_u8(r)); \
            w.n_active = rd_u8(r);                                                          \
            if (mode % 5 == 1) w.n_active %= (unsigned char)(QMPC_##tpfx##_WARM_MAX_ACTIVE + 1); \
            for (k = 0; k < QMPC_##tpfx##_WARM_MAX_ACTIVE; ++k)                             \
                w.active[k] = (short)(mode & 0x80 ? (int16_t)rd_bytes(r, 2)                 \
                                                  : (int)(rd_u8(r) % (8 * NN + 8)) - 4);    \
            break;                                                                          \
        case 3:                                     /* another problem's state */           \
            w = probe;                                                                      \
            break;                                                                          \
        default: {                                  /* another instance's state */          \
            other##_axis_warm_reset(&w);                                                    \
            other##_axis_solve_warm(st2, tgt2, &L, &w, &out);                               \
            break;                                                                          \
        }                                                                                   \
        }                                                                                   \
        for (pass = 0; pass < 2; ++pass) {                                                  \
            memset(&out, 0xA5, sizeof out);                                                 \
            s = pfx##_axis_solve_warm(st, tgt, &L, &w, &out);                               \
            if (out.status != s || ((s == QMPC_INVALID_INPUT) != (cold == QMPC_INVALID_INPUT)) \
                || (int)s > cold)                                                           \
                FAIL(#nm ": warm solve (mode %d, pass %d) status %d, cold %d", mode % 5, pass, \
                     (int)s, cold);                                                         \
            for (k = 0; k < NN; ++k) {                                                      \
                if (!isfinite(out.jerk[k]) || !isfinite(out.position[k])                    \
                    || !isfinite(out.velocity[k]) || !isfinite(out.acceleration[k]))        \
                    FAIL(#nm ": warm solve: non-finite output at k=%d", k);                \
                if (s == QMPC_INVALID_INPUT ? out.jerk[k] != 0                              \
                                            : !(fabs((double)out.jerk[k]) <= (double)lim[5])) \
                    FAIL(#nm ": warm solve: jerk[%d] = %.9g, status %d", k,                \
                         (double)out.jerk[k], (int)s);                                      \
            }                                                                               \
            /* both attempts; the warm one may add the drops of its set (<= N) to the cap */ \
            if (out.iterations < 0 || out.iterations > 2 * pfx##_max_iter + NN)             \
                FAIL(#nm ": warm solve: iterations %d", out.iterations);                   \
            if ((s == QMPC_INVALID_INPUT || s == QMPC_MAX_ITER) ? w.tag != 0                \
                    : (w.tag == 0 || w.n_active > QMPC_##tpfx##_WARM_MAX_ACTIVE))           \
                FAIL(#nm ": warm state after status %d: tag %u, %d ids", (int)s, w.tag,     \
                     (int)w.n_active);                                                      \
        }                                                                                   \
        pfx##_axis_warm_reset(NULL);                /* NULL is ignored */                   \
    }

#define QMPC_qmpc_f64_WARM_MAX_ACTIVE QMPC_F64_WARM_MAX_ACTIVE
#define QMPC_qmpc_f32_WARM_MAX_ACTIVE QMPC_F32_WARM_MAX_ACTIVE
DEFINE_WARM(d, qmpc_f64, qmpc_report_f64, double, QMPC_F64_N, qmpc_smooth_f64)
DEFINE_WARM(f, qmpc_f32, qmpc_report_f32, float, QMPC_F32_N, qmpc_smooth_f32)
DEFINE_WARM(sd, qmpc_f64, qmpc_smooth_f64, double, QMPC_F64_N, qmpc_report_f64)
DEFINE_WARM(sf, qmpc_f32, qmpc_smooth_f32, float, QMPC_F32_N, qmpc_report_f32)

/* ------------------------------------------------------------------ entry point */

static void decode_case(rd_t *r, int repair, double st[3], double *tgt, double lim[6])
{
    double ref[8];
    int k;
    lim[0] = rd_real(r, 20.0, NULL, 0);
    lim[1] = rd_real(r, 20.0, NULL, 0);
    lim[2] = rd_real(r, 6.0, NULL, 0);
    lim[3] = rd_real(r, 9.0, NULL, 0);
    lim[4] = rd_real(r, 9.0, NULL, 0);
    lim[5] = rd_real(r, 60.0, NULL, 0);
    if (repair) {  /* make a consistent box out of whatever came (keeps NaN/Inf if present) */
        double t;
        if (lim[0] > lim[1]) { t = lim[0]; lim[0] = lim[1]; lim[1] = t; }
        if (lim[3] > lim[4]) { t = lim[3]; lim[3] = lim[4]; lim[4] = t; }
        lim[2] = fabs(lim[2]);
        lim[5] = fabs(lim[5]);
        if (repair & 2) {   /* infinite position box */
            if (repair & 4) lim[0] = -INFINITY; else lim[1] = INFINITY;
        }
    }
    ref[0] = lim[0]; ref[1] = lim[1]; ref[2] = lim[2]; ref[3] = -lim[2];
    ref[4] = lim[3]; ref[5] = lim[4]; ref[6] = 0.0; ref[7] = lim[5];
    for (k = 0; k < 3; ++k) {
        static const double scale[3] = {25.0, 8.0, 12.0};
        st[k] = rd_real(r, scale[k], ref, 8);
    }
    *tgt = rd_real(r, 60.0, ref, 8);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    rd_t r;
    const uint8_t flags = size > 0 ? data[0] : 0;
    double st[4][3], tg[4], lim[6];
    float st32[4][3], tg32[4], lim32[6];
    int k, i, m;

    r.d = data;
    r.n = size;
    r.i = 1;
    decode_case(&r, (flags & 1) ? (flags >> 1) & 7 : 0, st[0], &tg[0], lim);
    /* up to 3 more rows for the batch check, sharing the limits */
    m = 1 + (int)((flags >> 4) & 3);
    for (i = 1; i < m; ++i) {
        double ref[3] = {lim[0], lim[2], lim[4]};
        for (k = 0; k < 3; ++k) {
            st[i][k] = rd_real(&r, 10.0, ref, 3);
        }
        tg[i] = rd_real(&r, 30.0, ref, 3);
    }
    for (i = 0; i < m; ++i) {
        for (k = 0; k < 3; ++k) {
            st32[i][k] = (float)st[i][k];
        }
        tg32[i] = (float)tg[i];
    }
    for (k = 0; k < 6; ++k) {
        lim32[k] = (float)lim[k];
    }

    for (i = 0; i < m; ++i) {
        const int nulls = i == 0 && (flags & 0x40) != 0;
        const int j = (i + 1) % m;        /* the warm states come from another row's problem */
        const int cd = check_d(st[i], tg[i], lim, nulls);
        const int cf = check_f(st32[i], tg32[i], lim32, nulls);
        const int csd = check_sd(st[i], tg[i], lim, nulls);
        const int csf = check_sf(st32[i], tg32[i], lim32, nulls);
        warm_d(&r, st[i], tg[i], lim, cd, st[j], tg[j]);
        warm_f(&r, st32[i], tg32[i], lim32, cf, st32[j], tg32[j]);
        warm_sd(&r, st[i], tg[i], lim, csd, st[j], tg[j]);
        warm_sf(&r, st32[i], tg32[i], lim32, csf, st32[j], tg32[j]);
    }
    if (m > 1) {
        batch_d(m, &st[0][0], tg, lim);
        batch_f(m, &st32[0][0], tg32, lim32);
        batch_sd(m, &st[0][0], tg, lim);
        batch_sf(m, &st32[0][0], tg32, lim32);
    }
    if (flags & 0x80) {
        const int code = (int)(int32_t)rd_bytes(&r, 4);
        if (qmpc_status_name(code) == NULL) {
            FAIL("qmpc_status_name(%d) is NULL", code);
        }
    }
    return 0;
}
