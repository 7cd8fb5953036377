/* libFuzzer target: path check, NLGL guidance, the vehicle -> config default, the config check,
 * the flight memory and both flight steps (along a path, to a moving target) of every instance
 * of the packaged drop (report and smooth cost, float64 and float32).
 *
 * Build (tests/fuzz/run_fuzz.sh does this):
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *         -Igenerated/include -Igenerated/src generated/src/[*].c tests/fuzz/fuzz_flight.c \
 *         -lm -o fuzz_flight
 * Replay one input with the decoded case printed: QMPC_FUZZ_VERBOSE=1 ./fuzz_flight FILE
 * (The per-instance checks are this file included into itself once per instance, by its
 * name fuzz_flight.c: keep that name.)
 *
 * The fuzz bytes are decoded (never read as a C struct), in this order:
 *  - a path (kind, origin, direction, sizes, up to 24 polyline points), optionally a second
 *    path the guidance sees from step `switch_at` on;
 *  - three axis boxes, g, L, attitude gain, cruise speed and floor, f_min / f_max / omega_max,
 *    up to 16 estimated states (p, v, a, R) and a target position per step;
 *  - (appended; the bytes of an input of the older layout decode as before, zeros here:) the
 *    config source (and two flags: an unphysical repair, a field to break), the vehicle's
 *    horizontal share, the new config fields (speed_margin, rate_lead, pos/vel/acc_blend,
 *    disturbance_gain, damping_lead_v/_a, ff_lead_v/_a, yaw_mode, yaw_gain,
 *    yaw_min_distance), each as "the instance default" (zero byte), a realistic valid value, a
 *    valid edge (0, 1, 1/dt, denormal, FLT_MAX, ...), an invalid edge (NaN, +-Inf, 1 + eps,
 *    1/dt + ulp, -denormal, yaw_mode 2, ...) or any real; and per step a flight memory
 *    (carried from the previous step, memory_reset(), fuzzed incl. NaN/Inf and a bad
 *    `initialized` with the carried (stale) warm starts, carried with one field replaced, or
 *    carried with the warm starts of some axes replaced by raw bytes, this instance's tag with
 *    fuzzed phase / count / ids, another axis' set, or emptied), a yaw override (NULL, finite, +-4 pi
 *    and one ulp beyond, huge, NaN) and the target's v, a, yaw, use_yaw. After the repair one
 *    config field can be set to an invalid edge on purpose, so that every QMPC_ERR_CONFIG_*
 *    code is reached with the fields the check looks at first valid;
 *  - (appended after that, zeros = unprepared as before:) whether the first path is prepared
 *    (qmpc_<p>_path_prepare), and then optionally damaged: one point moved or one arc-table
 *    entry replaced by raw bits (a caller-owned table that no longer describes the points);
 *  - (appended after that, zeros = the instance default:) the yaw limits yaw_rate_max and
 *    yaw_accel_max, decoded as the config fields above; they go to the vehicle too;
 *  - (appended after that, one byte per step, zero = the older meaning:) the memory fields of
 *    the tracking back-off: a fuzzed memory's z_pred (zero: the step's measured R e3; R e3
 *    tilted by 0..20 deg; raw reals; special values) and backoff (1, [0, 1], 0.25, 0, edges
 *    and values just outside [0, 1], NaN, any real); a corrupted memory's one replaced field
 *    (zero: the old field; else z_pred[k] or backoff instead).
 * Reals come from several encodings (realistic scaled integers, log-uniform magnitudes,
 * special values NaN/Inf/denormal/huge, raw bit patterns). Config sources: hand-assembled from
 * the decoded fields (new fields default to the instance's designed values), or
 * qmpc_<x>_flight_config_default() on a vehicle made of the decoded g, thrust and rate limits,
 * speeds and position boxes (then optionally overlaid with decoded fields). The repair flag
 * turns the path, the boxes, the vehicle and every config field into valid ones so the
 * guidance and the solver do real work; other flags leave the guidance uninitialised, change
 * the path under a running guidance state, or pass NULL pointers. Each step runs the path step
 * and the target step, each carrying its own memory (and the path step the guidance state).
 *
 * Properties, per instance and step (abort() on violation):
 *  G1 path_check: NaN/Inf in a used field (other than LINE length = +Inf) or an unknown
 *     kind is rejected; update() on an invalid path returns the path_check code
 *  G2 every return / error code is QMPC_OK or a known qmpc_error_t (qmpc_error_name !=
 *     "unknown")
 *  G3 init()/update() failing -> *g (and *out for update) byte-identical to before (memcmp)
 *  B1 path_prepare: a known code; on an error path->arc stays NULL; on a polyline the check
 *     refuses, the check's code
 *  B2 a prepared, undamaged polyline (at most 24 points: the window bound never binds):
 *     update() returns, writes and leaves in *g exactly what the unprepared path gives
 *     (damaged tables are held to G1-G4 and the flight-step properties like any input)
 *  G4 update() success -> VTP, nearest point, cross-track (>= 0), progress finite, mode in
 *     0..3, progress >= the previous progress (monotonic); jump in NONE/REFUSED/ACCEPTED, and
 *     a REFUSED jump keeps the projection (s, lap) of the previous state
 *  C1 flight_config_check returns exactly the code of the first rule that fails, in the C
 *     check's order: AXIS_LIMITS (a box qmpc_<p>_axis_limits_valid refuses, or an x/y
 *     acceleration box without 0), GRAVITY (finite,
 *     > 0), LOOKAHEAD (finite, in [min size, max coord]), ATTITUDE_GAIN, CRUISE_SPEED,
 *     SPEED_FLOOR in [0, 1], SPEED_MARGIN, THRUST_LIMITS (finite, 0 < f_min < f_max),
 *     RATE_LIMIT (finite, > 0), RATE_LEAD, POS_BLEND, VEL_BLEND, ACC_BLEND (in [0, 1]),
 *     DISTURBANCE_GAIN (in [0, 1/dt] in the instance's precision), DAMPING_LEAD (both finite,
 *     >= 0), FEEDFORWARD_LEAD (both finite), YAW_MODE (0 or 1), YAW_GAIN, YAW_DISTANCE
 *     (finite, >= 0), YAW_RATE_MAX (finite, 0 < yaw_rate_max <= omega_max), YAW_ACCEL_MAX
 *     (finite, > 0); "finite, >= 0" where no range is given; QMPC_OK if none fails
 *  V1 flight_config_default(vehicle): the first failing vehicle rule (GRAVITY, THRUST
 *     0 < f_min < g < f_max, RATE, SPEED, SHARE in (0, 1), POSITION_BOX) is the error, else
 *     NO_DESCENT / NO_CLIMB / NO_ROOM, else the config check's yaw-limit rule on the vehicle's
 *     yaw limits (YAW_RATE_MAX, YAW_ACCEL_MAX) or OK; on error *config byte-identical
 *  V2 flight_config_default success -> the config passes flight_config_check, its boxes are
 *     qmpc_<p>_vehicle_limits(vehicle) and g, f_min, f_max, omega_max, yaw_rate_max,
 *     yaw_accel_max the vehicle's
 *  R1 flight_memory_reset -> every field +0 (z_pred, backoff too), initialized 0, warm starts empty; reset(NULL)
 *     does not crash
 *  F0 a config the check refused: the step is outside its contract, but still returns a
 *     status in range, writes a finite command, and on success a finite memory with
 *     initialized 1; never crashes
 *  F1 status in [0, QMPC_STATUS_COUNT) and == command->status; command->error a known code,
 *     QMPC_OK exactly when the status is not INVALID_INPUT; thrust, yaw_ref, rates, jerk,
 *     acc_cmd and disturbance finite whatever the input
 *  F2 INVALID_INPUT -> (M1) *memory and *guidance byte-identical to before (memcmp), and the
 *     safe command: thrust g (9.81 when g is not finite > 0 or config NULL), zero rates, jerk,
 *     acc_cmd, disturbance, yaw_ref and health
 *  M4 (checked config) the error names the input, in the step's order. Path step: NaN/Inf
 *     state -> STATE; else a bad memory (initialized not 0/1, or initialized and a field
 *     NaN/Inf (z_pred included), |yaw_ref| > 4 pi or backoff outside [0, 1]) -> MEMORY; else a bad yaw override (NaN/Inf, |yaw| > 4 pi)
 *     -> YAW; else a guidance error of update() at the plan's initial position p0 -> that code;
 *     anything else refused -> OVERFLOW only. Target step: STATE, MEMORY, state p beyond the
 *     coordinate range -> POSITION, target p -> TARGET, target v / a NaN/Inf or beyond the
 *     range -> TARGET_MOTION, use_yaw and a bad yaw -> YAW, p0 beyond the range -> POSITION,
 *     else OVERFLOW only
 *  F4 success -> every command field finite (thrust, rates, jerk, acc_cmd, disturbance,
 *     yaw_ref, VTP, initial, axis_target, the three plans); |jerk_k| <= backoff j_max_k; jerk_k ==
 *     plan_k.jerk[0]; axis statuses SOLVED/INFEASIBLE/MAX_ITER and status == the worst; path
 *     step: guidance state and VTP equal to a direct update() at p0; command->initial[k] ==
 *     the documented initial state (p0, v0, a0) (after a reset the measurement, else the
 *     memory's prediction blended toward it, a corrected for the held thrust) and
 *     command->axis_target[k] == the documented shaped target aim + ff_lead_v v_t + ff_lead_a
 *     a_t - damping_lead_v (v0 - v_t) - damping_lead_a (a0 - a_t) (aim = the carrot toward the
 *     VTP / the target, reach s (ff_lead_v + damping_lead_v) with s = command.speed_limit /
 *     cruise_speed lowered until no axis' share s |d_k| / |d| exceeds v_max / (1 +
 *     speed_margin)), bit for bit; plans bit-identical to direct
 *     qmpc_<x>_axis_solve_warm() calls on that problem with command->limits from a copy of
 *     the memory's warm start (emptied if not initialized), which then equals
 *     memory.warm[k] after the step; their status never worse than a direct cold
 *     qmpc_<x>_axis_solve()'s (the same QP: against the cold plan only the solver's
 *     tolerances hold, not bit identity, so the bit-exact oracle is the warm solve)
 *  M3 success -> thrust in [f_min, f_max]; ||(w1, w2)|| <= omega_max (+ rounding); |w3| <=
 *     yaw_rate_max; |w3 - w3_prev| <= min(yaw_accel_max dt, yaw_rate_max) (+ rounding; w3_prev
 *     the memory's yaw_rate_cmd, 0 after a reset; when |w3_prev| <= yaw_rate_max); |yaw_ref|
 *     <= pi (+ rounding) (F6: the actuator clamps)
 *  M2 success -> every memory field finite, initialized == 1; with the estimator on
 *     (disturbance_gain dt > 0; off, d stays 0: D1) d_hat within the bounds |d_x|, |d_y| <=
 *     min(-a_min, a_max) of the axis box (when that box contains 0; else the bound is empty),
 *     g - f_max <= d_z <= g - f_min (tiny relative tolerance); memory.thrust ==
 *     command.thrust, memory.yaw_rate_cmd == w3, command.disturbance == memory.d_hat
 *  D1 success -> command.disturbance bit-identical to the documented estimator:
 *     0 if disturbance_gain dt is not > 0, else clamp(d + k dt (a - f_prev R e3 - g_vec - d)),
 *     or clamp(d) while tracking is lost (K1) (d = f_prev = 0 after a reset)
 *  H1 success -> health has only known bits; AXIS_INFEASIBLE / AXIS_MAX_ITER exactly when an
 *     axis has that status; DISTURBANCE_SATURATED exactly when the estimate reached a bound;
 *     THRUST_SATURATED -> thrust at f_min or f_max; RATES_SATURATED -> ||(w1, w2)|| at
 *     omega_max; PROGRESS_JUMP exactly when the progress advanced by more than
 *     |p0 - last_pos| + L or the guidance reported a jump (vtp.jump) (never in the target step);
 *     RECOVERING exactly when the path step's guidance mode is RECOVERING; path step with
 *     cruise_speed > 0: command.speed_limit in (0, cruise_speed]; SPEED_LIMITED exactly when
 *     the path step's speed_limit is below cruise_speed; target step: speed_limit ==
 *     cruise_speed; TRACKING_LOST (K1)
 *  L1 success -> command.limits: p_min, p_max those of the config, j_max = backoff x the
 *     config's (bit for bit; K1's backoff); 0 <= v_max <= the config's; a_min, a_max the
 *     config's when the disturbance estimate is 0; v_max the config's when cruise_speed is 0
 *     and the target does not move
 *  L2 success -> command.limits[k].v_max (within rounding) the documented direction-aware
 *     bound: toward the VTP (path step) / the shaped target (target step), with the step's
 *     speed s (path: command.speed_limit, the speed plan's; target: cruise_speed),
 *     min(v_max, max((1 + speed_margin) s |d_k| / |d|, speed_floor v_max, |v0_k|)), v_max when
 *     s is 0 or |d| < 1e-6; in the target step at least min((1 + margin) |v_t_k|, v_max)
 *  K1 success -> tracking back-off (docs/flight.md "Tracking failure"): with an initialized
 *     memory, lost = memory.z_pred . R e3 < cos(7.5 deg) (within rounding of it either verdict
 *     is taken); TRACKING_LOST exactly when lost; memory.backoff bit for bit max(0.25, b / 2)
 *     when lost, else min(1, b + 0.75 dt) (b the memory's; 1 after a reset, never lost); while
 *     lost the disturbance estimate is held (D1: d = memory.d_hat, clamped)
 *  K2 success -> memory.z_pred finite and (where its norm is representable) the documented
 *     prediction normalize(R e3 + R (w x e3) dt + R (w x (w x e3)) dt^2 / 2) of the held
 *     rates w, within rounding
 *  Y1 success -> the request left in memory.yaw_goal == the override (mod 2 pi); else YAW_HOLD
 *     (or YAW_PATH while the horizontal distance p0 -> VTP/target is below yaw_min_distance or
 *     at most 1 mm): the memory's yaw_goal (bit-identical), or after a reset the measured yaw
 *     atan2(R10, R00) (0 if both are 0); YAW_PATH beyond that distance: atan2 of the
 *     horizontal direction p0 -> VTP. command.yaw_ref (the shaped reference) is the memory's
 *     yaw_ref wrapped (bit-identical), or after a reset the measured yaw
 *  M5 determinism: the same (memory, guidance, inputs) stepped again from copies into a
 *     command prefilled with other bytes (0x00 instead of 0xFF) gives the same status and a
 *     bit-identical command, memory and guidance, compared field by field (struct padding is
 *     not defined: the guidance copies its VTP and the step its memory from the stack); on the
 *     first step, every 4th, and every step whose memory is not simply carried
 *  M6 the memory (and guidance) of a successful step is carried into the next one: a
 *     sequence of up to 16 steps never gives a non-finite command or memory on success (the
 *     F4 / M2 checks at every step)
 *  F5 NULL memory / guidance / path / config / state (path step) or memory / config / state /
 *     target (target step) -> INVALID_INPUT with QMPC_ERR_NULL, memory and guidance untouched;
 *     NULL command -> INVALID_INPUT, no crash; NULL yaw is "no override";
 *     flight_config_default / flight_config_check with NULL -> QMPC_ERR_NULL
 *  F7 a valid step with moderate values (|p| <= 1e5, |v|, |a|, boxes, thrust and rate limits,
 *     cruise <= 1e4, |R_ij| <= 2; g, gains, leads, speed margin <= 1e3; memory |p_pred| <= 1e5,
 *     other fields <= 1e4; a valid yaw; target |p| <= 1e5, |v|, |a| <= 1e4) is never
 *     INVALID_INPUT (nothing can overflow: a false alarm, or a harness that left a new
 *     config field 0), unless an axis was handed offsets beyond its resolvable range
 *     (qmpc_<x>_resolvable_range x j_max: a small jerk box), which the solver refuses
 *  T1-T3 qmpc_<x>_flight_step_to_target(): T1 the checks F0-F2, M1-M6, F4 (plans toward the
 *     target with v_t, a_t as feed-forward), M3, D1, H1, L1, Y1, F7; T2 the target order of
 *     M4; T3 success -> vtp.vtp and vtp.nearest == target p, cross_track = |target p - p|
 *     (rounding), progress 0, mode TARGET
 *  A1 (both steps) a finite R that is not a rotation -> ATTITUDE, after STATE and before
 *     MEMORY: max |R^T R - I| above QMPC_<P>_ATTITUDE_TOLERANCE or det(R) <= 0, modelled in
 *     double (within the real type's rounding of the tolerance either verdict); F7 counts
 *     only rotations as moderate
 *  E1 path_check_lookahead(path, L): path_check's code when it refuses, else LOOKAHEAD for an
 *     L outside [min size, max coord], else PATH_EXTENT exactly when the box that holds the
 *     path (a line's ends, a circle's centre +- radius, a sine's centre line +- |A| along its
 *     lateral, every polyline point), padded by L, leaves the coordinate range (modelled in
 *     double, within rounding); path_check: a line, circle or sine whose box leaves it is
 *     refused
 *  E2 B2's exception: a prepared polyline checks the extent only on the segments a step reads,
 *     so where the unprepared update refuses PATH_EXTENT the prepared one may succeed
 * Attitudes are rotations from a quaternion, rotations off by up to 2.5 attitude tolerances
 * per entry, rotations times an arbitrary finite scale, or arbitrary (possibly non-finite)
 * matrices.
 *
 * Build options (FUZZ_CFLAGS of run_fuzz.sh):
 *   -DQMPC_FUZZ_MAX_ABS=1e6     fold every finite decoded magnitude (edge tables included)
 *                               below 1e6 (the realistic profile)
 *   -DQMPC_FUZZ_STATS           print outcome counters (errors, successes, memory modes, health
 *                               bits) at exit, e.g. over a corpus with -runs=0
 */
#ifndef FUZZ_FLIGHT_INSTANCE

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"

#define MAX_POINTS 24
#define MAX_STEPS 16
#define PI_D 3.14159265358979323846

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define STR_(x) #x
#define STR(x) STR_(x)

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
static double fold(double x)
{
#ifdef QMPC_FUZZ_MAX_ABS
    if (isfinite(x) && fabs(x) >= (double)(QMPC_FUZZ_MAX_ABS)) {
        x = fmod(x, (double)(QMPC_FUZZ_MAX_ABS));
    }
#endif
    return x;
}

static double rd_real(rd_t *r, double scale) { return fold(rd_real_raw(r, scale)); }

static double rd_realistic(rd_t *r, double scale)
{
    return (double)(int16_t)rd_bytes(r, 2) / 32768.0 * scale;
}

static double rd_unit(rd_t *r) { return (double)(uint16_t)rd_bytes(r, 2) / 65535.0; }

/* ------------------------------------------------------------------ decoded case */

typedef struct {
    int kind, clockwise, count, closed, null_points;
    double origin[3], direction[3], length, radius, amplitude, wavelength;
    double corner_tolerance;
    double points[MAX_POINTS][3];
} path_in_t;

/* The config fields added with the flight memory, decoded one way for all of them. */
enum {
    NF_SPEED_MARGIN, NF_RATE_LEAD, NF_POS_BLEND, NF_VEL_BLEND, NF_ACC_BLEND, NF_DIST_GAIN,
    NF_DAMP_V, NF_DAMP_A, NF_FF_V, NF_FF_A, NF_YAW_GAIN, NF_YAW_DIST,
    NF_YAW_RATE, NF_YAW_ACCEL,   /* decoded last (appended to the input layout) */
    NF_COUNT
};
typedef enum { K_FRACTION, K_NONNEG, K_ANY, K_GAIN, K_POS } kind_t;
static const char *const NF_NAME[NF_COUNT] = {
    "speed_margin", "rate_lead", "pos_blend", "vel_blend", "acc_blend", "disturbance_gain",
    "damping_lead_v", "damping_lead_a", "ff_lead_v", "ff_lead_a", "yaw_gain",
    "yaw_min_distance", "yaw_rate_max", "yaw_accel_max",
};
static const kind_t NF_KIND[NF_COUNT] = {
    K_NONNEG, K_FRACTION, K_FRACTION, K_FRACTION, K_FRACTION, K_GAIN,
    K_NONNEG, K_NONNEG, K_ANY, K_ANY, K_NONNEG, K_NONNEG, K_POS, K_POS,
};
static const double NF_SCALE[NF_COUNT] = {
    0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.1, 0.5, 0.1, 6.0, 4.0, 2.0, 5.0,
};

typedef struct {
    int def;                  /* 1: the instance's value (default config, or its designed one) */
    double v;
} field_in_t;

typedef struct {
    double lim[3][6];
    double g, lookahead, gain, cruise, floor;
    double f_min, f_max, omega_max;
    int repair;               /* fuzz flag: make every field valid */
    int source;               /* 0 hand-assembled, 1 config_default, 2 default + decoded new
                                 fields, 3 default + decoded old (L, gain, cruise) and new */
    int odd;                  /* repair a hand-assembled config into a valid but unphysical one
                                 (acceleration boxes without 0, f_min >= g or f_max <= g) */
    int brk, brk_sel;         /* 1..15: then set that field (BRK_NAME) to an invalid edge */
    double share;             /* vehicle horizontal_share */
    field_in_t nf[NF_COUNT];
    int yaw_mode_def;
    int32_t yaw_mode;
} config_in_t;

typedef struct {
    double p[3], v[3], a[3], R[3][3];
} state_in_t;

/* memory field index: 0-2 p_pred, 3-5 v_pred, 6-8 a_ref, 9-11 a_cmd, 12 thrust, 13-15 d_hat,
 * 16 yaw_ref, 17 initialized */
#define MEM_NREAL 17
/* the fields added with the tracking back-off (decoded from the end of the input): 0-2 z_pred,
 * 3 backoff */
#define MEM_NNEW 4
enum { MEM_CARRY, MEM_RESET, MEM_FUZZ, MEM_CORRUPT, MEM_WARM };
static const char *const MEM_MODE_NAME[] = {"carried", "reset", "fuzzed", "carried+corrupt",
                                            "carried+warm corrupt"};
/* MEM_WARM: what replaces the warm start of the selected axes */
enum { WARM_RAW, WARM_TAG_IDS, WARM_OTHER_AXIS, WARM_EMPTY };
static const char *const WARM_MODE_NAME[] = {"raw bytes", "tag + fuzzed phase/count/ids",
                                             "another axis' set", "emptied"};
#define WARM_RAW_BYTES 40

typedef struct {
    int mode;
    double f[MEM_NREAL];      /* MEM_FUZZ */
    int32_t initialized;      /* MEM_FUZZ */
    int field;                /* MEM_CORRUPT: 0..MEM_NREAL (MEM_NREAL = initialized) */
    double value;
    int32_t init_value;
    int warm_mode;            /* MEM_WARM */
    int warm_axes;            /* bit k: axis k's warm start is replaced */
    uint8_t warm_raw[3][WARM_RAW_BYTES];
    /* appended with the tracking back-off (a zero byte: the meaning older inputs had) */
    double fnew[MEM_NNEW];    /* MEM_FUZZ: z_pred, backoff (zero byte: R e3 of the step, 1) */
    int new_field;            /* MEM_CORRUPT: 0 the old field above, 1..MEM_NNEW: that new
                                 field replaced by new_value instead */
    double new_value;
} mem_in_t;

typedef struct {
    int set;                  /* 0: NULL (config->yaw_mode) */
    double v;
} yaw_in_t;

typedef struct {
    double v[3], a[3];
    int32_t use_yaw;
    double yaw;
} motion_in_t;

typedef struct {
    path_in_t path, path2;    /* path2: the path seen from step `switch_at` on */
    int switch_at;
    config_in_t cfg;
    int nsteps, init, nulls;
    state_in_t st[MAX_STEPS];
    double target[MAX_STEPS][3];   /* flight_step_to_target(): target p */
    mem_in_t mem[MAX_STEPS];
    yaw_in_t yaw[MAX_STEPS];
    motion_in_t motion[MAX_STEPS];
    int prep, prep_at;        /* polyline prepared: 0 no, 1 yes, 2 then a point edited, 3 then
                                 a table entry replaced by raw bits (entry / point prep_at) */
    uint32_t prep_bits;
    size_t ext_at, used;      /* byte offset of the appended part, bytes read (verbose dump) */
} case_t;

static case_t g_case;

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static double frac01(double x) { return isfinite(x) ? fmod(fabs(x), 1.0) : 0.5; }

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
    p->corner_tolerance = rd_real(r, 1.0);       /* edges: NaN, inf, negative -> error 54 */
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
        p->corner_tolerance = isfinite(p->corner_tolerance) ? fabs(p->corner_tolerance) : 0.1;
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
    if (how % 8 == 5) {                      /* a rotation off by up to 2.5 attitude tolerances
                                                per entry: both sides of the attitude check */
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 3; ++j) {
                R[i][j] += 2.5e-3 * ((double)(int8_t)rd_u8(r) / 128.0);
            }
        }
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

/* Edges of a field's valid range (sel picks one). 1/dt is the float64 instances' in double
 * and the float32 instances' in float; both precisions see every value (converted). */
static double edge_valid(kind_t kind, double scale, unsigned sel)
{
    switch (kind) {
    case K_FRACTION:
        switch (sel % 9) {
        case 0: return 0.0;
        case 1: return -0.0;
        case 2: return 1.0;
        case 3: return 0.5;
        case 4: return 4.9406564584124654e-324;
        case 5: return 1.4e-45;
        case 6: return 1.0 - DBL_EPSILON / 2;
        case 7: return 1.0 - FLT_EPSILON / 2;
        default: return 1e-3;
        }
    case K_NONNEG:
        switch (sel % 9) {
        case 0: return 0.0;
        case 1: return -0.0;
        case 2: return 4.9406564584124654e-324;
        case 3: return 1e-30;
        case 4: return scale;
        case 5: return scale * 1e3;
        case 6: return 1e30;
        case 7: return (double)FLT_MAX;
        default: return DBL_MAX;             /* float: +Inf, invalid */
        }
    case K_POS:
        switch (sel % 7) {
        case 0: return 4.9406564584124654e-324;   /* float: 0, invalid */
        case 1: return 1.4e-45;
        case 2: return 1e-30;
        case 3: return scale;
        case 4: return scale * 1e3;
        case 5: return (double)FLT_MAX;
        default: return 1e30;
        }
    case K_GAIN:
        switch (sel % 8) {
        case 0: return 0.0;
        case 1: return 1.0 / QMPC_F64_DT;
        case 2: return nextafter(1.0 / QMPC_F64_DT, 0.0);
        case 3: return (double)(float)(1.0 / QMPC_F32_DT);
        case 4: return (double)nextafterf((float)(1.0 / QMPC_F32_DT), 0.0f);
        case 5: return 4.9406564584124654e-324;
        case 6: return 1e-44;                /* float: k dt underflows to 0 */
        default: return 1.0;
        }
    default: /* K_ANY */
        switch (sel % 9) {
        case 0: return 0.0;
        case 1: return -0.0;
        case 2: return 1e30;
        case 3: return -1e30;
        case 4: return (double)FLT_MAX;
        case 5: return -(double)FLT_MAX;
        case 6: return -scale;
        case 7: return 1e-300;
        default: return 1e300;               /* float: +Inf, invalid */
        }
    }
}

/* Just outside a field's valid range (some are valid after the conversion to float). */
static double edge_invalid(kind_t kind, unsigned sel)
{
    switch (sel % 8) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return -4.9406564584124654e-324;   /* float: -0, valid */
    case 4: return -1e-9;
    default: break;
    }
    switch (kind) {
    case K_FRACTION:
        return sel % 8 == 5 ? 1.0 + DBL_EPSILON : sel % 8 == 6 ? 1.0 + FLT_EPSILON : 2.0;
    case K_GAIN:
        return sel % 8 == 5 ? nextafter(1.0 / QMPC_F64_DT, INFINITY)
               : sel % 8 == 6 ? (double)nextafterf((float)(1.0 / QMPC_F32_DT), INFINITY)
                              : 13.0;
    case K_NONNEG:
        return sel % 8 == 5 ? -1.0 : sel % 8 == 6 ? -(double)FLT_MAX : -1e300;
    case K_POS:
        return sel % 8 == 5 ? 0.0 : sel % 8 == 6 ? -0.0 : -1.0;
    default:
        return sel % 8 == 5 ? 1e39 : sel % 8 == 6 ? -1e39 : -1e300;  /* float: +-Inf */
    }
}

static void decode_field(rd_t *r, kind_t kind, double scale, field_in_t *f)
{
    const uint8_t s = rd_u8(r);
    f->def = 0;
    f->v = 0.0;
    switch (s % 8) {
    case 3:                                  /* realistic, valid */
        switch (kind) {
        case K_FRACTION: f->v = rd_unit(r); break;
        case K_NONNEG: case K_POS: f->v = (rd_unit(r) + 1e-3) * scale; break;
        case K_GAIN: f->v = rd_unit(r) / QMPC_F64_DT; break;
        default: f->v = rd_realistic(r, scale); break;
        }
        break;
    case 4: f->v = fold(edge_valid(kind, scale, rd_u8(r))); break;
    case 5: f->v = fold(edge_invalid(kind, rd_u8(r))); break;
    case 6: f->v = rd_real(r, scale); break;  /* anything */
    default: f->def = 1; break;
    }
}

static void decode_yaw_mode(rd_t *r, config_in_t *c)
{
    const uint8_t s = rd_u8(r);
    c->yaw_mode_def = 0;
    switch (s % 8) {
    case 3: case 4: c->yaw_mode = (s >> 3) & 1; break;
    case 5: {
        static const int32_t bad[] = {2, -1, 3, INT32_MAX, INT32_MIN, 256};
        c->yaw_mode = bad[rd_u8(r) % 6];
        break;
    }
    case 6: c->yaw_mode = (int32_t)(uint32_t)rd_bytes(r, 4); break;
    default: c->yaw_mode_def = 1; c->yaw_mode = 0; break;
    }
}

/* A yaw (override or target yaw): +-4 pi is the largest valid magnitude. */
static double yaw_edge(unsigned sel)
{
    switch (sel % 14) {
    case 0: return 4.0 * PI_D;
    case 1: return -4.0 * PI_D;
    case 2: return nextafter(4.0 * PI_D, INFINITY);          /* float: 4 pi, valid */
    case 3: return (double)nextafterf(4.0f * (float)PI_D, INFINITY);
    case 4: return -(double)nextafterf(4.0f * (float)PI_D, INFINITY);
    case 5: return PI_D;
    case 6: return -PI_D;
    case 7: return (double)(float)PI_D;
    case 8: return -0.0;
    case 9: return 3.0 * PI_D;
    case 10: return -2.0 * PI_D;
    case 11: return INFINITY;
    case 12: return -INFINITY;
    default: return 1e30;
    }
}

static void decode_yaw(rd_t *r, yaw_in_t *y)
{
    const uint8_t s = rd_u8(r);
    y->set = 1;
    switch (s % 8) {
    case 4: y->v = rd_realistic(r, 4.4 * PI_D); break;     /* about 10 % beyond 4 pi */
    case 5: y->v = fold(yaw_edge(rd_u8(r))); break;
    case 6: y->v = rd_real(r, 20.0); break;
    case 7: y->v = NAN; break;
    default: y->set = 0; y->v = 0.0; break;
    }
}

static double motion_edge(unsigned sel)
{
    switch (sel % 12) {
    case 0: return 1e6;                                    /* the coordinate range: valid */
    case 1: return -1e6;
    case 2: return nextafter(1e6, INFINITY);               /* float: 1e6, valid */
    case 3: return (double)nextafterf(1e6f, INFINITY);
    case 4: return -(double)nextafterf(1e6f, INFINITY);
    case 5: return 2e6;
    case 6: return INFINITY;
    case 7: return -INFINITY;
    case 8: return NAN;
    case 9: return -0.0;
    case 10: return 1e39;                                  /* float: +Inf */
    default: return 4.9406564584124654e-324;
    }
}

static void decode_motion(rd_t *r, motion_in_t *m)
{
    const uint8_t t = rd_u8(r);
    int k;
    memset(m, 0, sizeof *m);
    for (k = 0; k < 3; ++k) {
        switch (t & 3) {
        case 1: m->v[k] = rd_realistic(r, 6.0); m->a[k] = rd_realistic(r, 6.0); break;
        case 2: m->v[k] = rd_real(r, 100.0); m->a[k] = rd_real(r, 100.0); break;
        case 3: {
            const uint8_t e = rd_u8(r);
            m->v[k] = (e & 0x80) ? fold(motion_edge(e)) : rd_realistic(r, 6.0);
            m->a[k] = (e & 0x40) ? fold(motion_edge(e >> 2)) : rd_realistic(r, 6.0);
            break;
        }
        default: break;
        }
    }
    switch ((t >> 2) & 3) {
    case 1: m->use_yaw = 1; break;
    case 2: m->use_yaw = (int32_t)(uint32_t)rd_bytes(r, 4); break;   /* any int, maybe 0 */
    default: m->use_yaw = 0; break;
    }
    if (m->use_yaw) {
        yaw_in_t y;
        decode_yaw(r, &y);
        m->yaw = y.set ? y.v : rd_realistic(r, PI_D);
    }
}

static void decode_memory(rd_t *r, mem_in_t *m, const double p[3])
{
    const uint8_t s = rd_u8(r);
    static const int32_t bad_init[] = {2, -1, INT32_MAX, INT32_MIN, 0x10000, 3, 0, 1};
    int k;
    memset(m, 0, sizeof *m);
    switch (s % 8) {
    case 4: m->mode = MEM_RESET; break;
    case 5: {
        const uint8_t is = rd_u8(r);
        m->mode = MEM_FUZZ;
        m->initialized = is % 8 < 6 ? 1 : is % 8 == 6 ? 0 : bad_init[rd_u8(r) % 8];
        for (k = 0; k < 3; ++k) {
            m->f[k] = p[k] + rd_real(r, 3.0);
            m->f[3 + k] = rd_real(r, 5.0);
            m->f[6 + k] = rd_real(r, 8.0);
            m->f[9 + k] = rd_real(r, 8.0);
            m->f[13 + k] = rd_real(r, 4.0);
        }
        m->f[12] = 9.81 + rd_real(r, 10.0);
        m->f[16] = rd_real(r, 13.0);                       /* half beyond pi, some beyond 4 pi */
        break;
    }
    case 6: {
        const uint8_t fs = rd_u8(r);
        m->mode = MEM_CORRUPT;
        m->field = fs % (MEM_NREAL + 1);
        if (m->field == MEM_NREAL) {
            m->init_value = bad_init[rd_u8(r) % 8];
        } else if (fs & 0x80) {
            m->value = fold(m->field == 16 ? yaw_edge(rd_u8(r)) : SPECIALS[rd_u8(r) % NSPECIAL]);
        } else {
            m->value = rd_real(r, m->field == 16 ? 13.0 : 100.0);
        }
        break;
    }
    case 7: {
        const uint8_t ws = rd_u8(r);
        m->mode = MEM_WARM;
        m->warm_mode = ws % 4;
        m->warm_axes = (ws >> 2) % 8 ? (ws >> 2) % 8 : 7;
        for (k = 0; k < 3; ++k) {
            size_t i;
            for (i = 0; i < WARM_RAW_BYTES; ++i) m->warm_raw[k][i] = rd_u8(r);
        }
        break;
    }
    default: m->mode = MEM_CARRY; break;
    }
}

/* backoff: valid edges and just outside [0, 1] */
static double backoff_value(rd_t *r, unsigned sel)
{
    switch (sel % 8) {
    case 0: return 1.0;
    case 1: return rd_unit(r);
    case 2: return 0.25;
    case 3: return 0.0;
    case 4: return 0.5 * rd_unit(r);
    case 5: {
        static const double bad[] = {NAN, INFINITY, -INFINITY, 1.0 + DBL_EPSILON,
                                     1.0 + FLT_EPSILON, -1e-9, -4.9406564584124654e-324, -0.0,
                                     4.9406564584124654e-324, 1.0 - DBL_EPSILON / 2};
        return bad[rd_u8(r) % 10];   /* the last three: valid (-0, denormal, 1 - eps) */
    }
    case 6: return rd_real(r, 1.0);
    default: return nextafter(1.0, 0.0);
    }
}

/* The memory fields added with the tracking back-off (z_pred, backoff), from the end of the
 * input: a zero byte keeps the older meaning (fuzzed memory: a predicted axis that is the
 * measured one, full box; corrupted memory: the old field). */
static void decode_memory_new(rd_t *r, mem_in_t *m, const double R[3][3])
{
    const uint8_t s = rd_u8(r);
    int k;
    for (k = 0; k < 3; ++k) m->fnew[k] = R[k][2];
    m->fnew[3] = 1.0;
    m->new_field = 0;
    m->new_value = 0.0;
    if (s == 0) return;
    if (m->mode == MEM_FUZZ) {
        switch (s % 4) {
        case 1: {                             /* R e3 tilted by 0..20 deg toward R e1 */
            const double t = tan(rd_unit(r) * 20.0 * PI_D / 180.0);
            double n = 0.0;
            for (k = 0; k < 3; ++k) {
                m->fnew[k] = R[k][2] + t * R[k][0];
                n += m->fnew[k] * m->fnew[k];
            }
            n = sqrt(n);
            if (n > 0 && isfinite(n)) {
                for (k = 0; k < 3; ++k) m->fnew[k] /= n;
            }
            break;
        }
        case 2:
            for (k = 0; k < 3; ++k) m->fnew[k] = rd_real(r, 1.0);
            break;
        case 3:
            for (k = 0; k < 3; ++k) m->fnew[k] = fold(SPECIALS[rd_u8(r) % NSPECIAL]);
            break;
        default: break;                       /* the measured axis */
        }
        m->fnew[3] = fold(backoff_value(r, s >> 2));
    } else if (m->mode == MEM_CORRUPT) {
        m->new_field = 1 + (s - 1) % MEM_NNEW;
        if (m->new_field == MEM_NNEW) {
            m->new_value = fold(backoff_value(r, s >> 2));
        } else if (s & 0x80) {
            m->new_value = fold(SPECIALS[rd_u8(r) % NSPECIAL]);
        } else {
            m->new_value = rd_real(r, 1.0);
        }
    }
}

static void decode_share(rd_t *r, config_in_t *c)
{
    const uint8_t s = rd_u8(r);
    if (s == 0) {
        c->share = 0.5;
    } else if (s % 16 == 15) {
        static const double edge[] = {0.0, 1.0, -0.1, NAN, 1.0 - 1e-16, 1e-300, 1.0 - 1e-7, 1e-7};
        c->share = edge[(s >> 4) % 8];
    } else {
        c->share = (double)s / 256.0;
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
    }
    for (i = 0; i < c->nsteps; ++i) {
        for (k = 0; k < 3; ++k) {
            c->target[i][k] = c->st[i].p[k] + rd_real(&r, 50.0);
        }
    }
    /* ---- appended with the flight memory: zeros = hand-assembled config with the instance's
     * designed values for the new fields, carried memory, no yaw override, still target */
    c->ext_at = r.i;
    c->cfg.repair = (f0 & 8) != 0;
    {
        const uint8_t cs = rd_u8(&r);
        c->cfg.source = cs & 3;
        c->cfg.odd = (cs & 0x0C) == 0x0C;
        c->cfg.brk = cs >> 4;
        c->cfg.brk_sel = c->cfg.brk != 0 ? rd_u8(&r) : 0;
    }
    decode_share(&r, &c->cfg);
    for (k = 0; k < NF_YAW_RATE; ++k) {
        decode_field(&r, NF_KIND[k], NF_SCALE[k], &c->cfg.nf[k]);
    }
    decode_yaw_mode(&r, &c->cfg);
    for (i = 0; i < c->nsteps; ++i) {
        decode_memory(&r, &c->mem[i], c->st[i].p);
        decode_yaw(&r, &c->yaw[i]);
        decode_motion(&r, &c->motion[i]);
    }
    /* appended with bounded polylines: zeros = unprepared, as before */
    c->prep = rd_u8(&r) & 3;
    if (c->prep != 0) {
        c->prep_at = rd_u8(&r) % (MAX_POINTS + 1);
        c->prep_bits = (uint32_t)rd_u8(&r) | (uint32_t)rd_u8(&r) << 8 |
                       (uint32_t)rd_u8(&r) << 16 | (uint32_t)rd_u8(&r) << 24;
    }
    for (k = NF_YAW_RATE; k < NF_COUNT; ++k) {  /* appended with the yaw limits */
        decode_field(&r, NF_KIND[k], NF_SCALE[k], &c->cfg.nf[k]);
    }
    for (i = 0; i < c->nsteps; ++i) {        /* appended with the tracking back-off */
        decode_memory_new(&r, &c->mem[i], c->st[i].R);
    }
    c->used = r.i;
}

/* After the repair, one field can be broken on purpose so that every QMPC_ERR_CONFIG_* code is
 * reached with the fields before it valid (C1). */
static const char *const BRK_NAME[16] = {
    "none", "attitude_gain", "cruise_speed", "speed_floor", "speed_margin", "thrust limits",
    "omega_max", "rate_lead", "pos_blend", "vel_blend", "acc_blend", "disturbance_gain",
    "damping_lead", "ff_lead", "yaw_mode", "yaw_gain / yaw_min_distance / yaw limits",
};

/* The vehicle flight_config_default() gets: the decoded g, thrust and rate limits, the x and z
 * speed bounds and the position boxes; the repair flag makes it a valid one. */
typedef struct {
    double g, f_min, f_max, omega_max, v_xy, v_z, p_min[3], p_max[3], share;
    double yaw_rate, yaw_accel;   /* < 0: the default (min(the default, omega_max)) */
} vehicle_in_t;

static void make_vehicle(const config_in_t *c, vehicle_in_t *v)
{
    int k;
    v->g = c->g;
    v->f_min = c->f_min;
    v->f_max = c->f_max;
    v->omega_max = c->omega_max;
    v->v_xy = c->lim[0][2];
    v->v_z = c->lim[2][2];
    for (k = 0; k < 3; ++k) {
        v->p_min[k] = c->lim[k][0];
        v->p_max[k] = c->lim[k][1];
    }
    v->share = c->share;
    v->yaw_rate = c->nf[NF_YAW_RATE].def ? -1.0 : c->nf[NF_YAW_RATE].v;
    v->yaw_accel = c->nf[NF_YAW_ACCEL].def ? -1.0 : c->nf[NF_YAW_ACCEL].v;
    if (c->repair) {
        v->g = isfinite(v->g) && v->g > 0 ? clampd(v->g, 0.1, 1e3) : 9.81;
        if (!(isfinite(v->f_min) && v->f_min > 0 && v->f_min < 0.95 * v->g)) {
            v->f_min = v->g * (0.05 + 0.9 * frac01(v->f_min));
        }
        if (!(isfinite(v->f_max) && v->f_max > 1.05 * v->g && v->f_max < 1e3 * v->g)) {
            v->f_max = v->g * (1.1 + 5.0 * frac01(v->f_max));
        }
        v->omega_max = isfinite(v->omega_max) && v->omega_max != 0.0
                           ? clampd(fabs(v->omega_max), 1e-2, 1e4) : 10.0;
        v->v_xy = isfinite(v->v_xy) && v->v_xy != 0.0 ? clampd(fabs(v->v_xy), 1e-2, 1e4) : 10.0;
        v->v_z = isfinite(v->v_z) && v->v_z != 0.0 ? clampd(fabs(v->v_z), 1e-2, 1e4) : 4.0;
        if (!(v->share > 0.0 && v->share < 1.0)) {
            v->share = 0.5;
        }
        v->share = clampd(v->share, 1e-3, 1.0 - 1e-3);
        if (!(isfinite(v->yaw_rate) && v->yaw_rate > 0.0)) v->yaw_rate = -1.0;
        if (!(isfinite(v->yaw_accel) && v->yaw_accel > 0.0)) v->yaw_accel = -1.0;
        if (v->yaw_rate > v->omega_max) v->yaw_rate = v->omega_max;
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
            "closed %d null_points %d corner_tolerance %.17g\n",
            name, p->kind, p->origin[0], p->origin[1], p->origin[2], p->direction[0],
            p->direction[1], p->direction[2], p->length, p->radius, p->clockwise, p->amplitude,
            p->wavelength, p->count, p->closed, p->null_points, p->corner_tolerance);
    for (i = 0; i < p->count && i < MAX_POINTS; ++i) {
        fprintf(stderr, "    pt[%d] = (%.17g, %.17g, %.17g)\n", i, p->points[i][0],
                p->points[i][1], p->points[i][2]);
    }
}

static void dump_case(const case_t *c, int upto)
{
    static const char *const source[] = {"hand-assembled", "config_default",
                                         "config_default + new fields",
                                         "config_default + L/gain/cruise + new fields"};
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
            "  f_min %.17g f_max %.17g omega_max %.17g init %d nulls %d steps %d\n"
            "  config source %d (%s), repair %d (unphysical %d), vehicle share %.17g, "
            "broken field %s (%d)\n",
            c->cfg.g, c->cfg.lookahead, c->cfg.gain, c->cfg.cruise, c->cfg.floor, c->cfg.f_min,
            c->cfg.f_max, c->cfg.omega_max, c->init, c->nulls, c->nsteps, c->cfg.source,
            source[c->cfg.source & 3], c->cfg.repair, c->cfg.odd, c->cfg.share,
            BRK_NAME[c->cfg.brk & 15], c->cfg.brk_sel);
    fprintf(stderr, "  polyline prepared %d (0 no, 1 yes, 2 + a point edited, 3 + a table entry "
            "damaged) at %d bits 0x%08lx\n", c->prep, c->prep_at, (unsigned long)c->prep_bits);
    fprintf(stderr, "  new fields:");
    for (k = 0; k < NF_COUNT; ++k) {
        if (c->cfg.nf[k].def) {
            fprintf(stderr, " %s=default", NF_NAME[k]);
        } else {
            fprintf(stderr, " %s=%.17g", NF_NAME[k], c->cfg.nf[k].v);
        }
    }
    if (c->cfg.yaw_mode_def) {
        fprintf(stderr, " yaw_mode=default\n");
    } else {
        fprintf(stderr, " yaw_mode=%d\n", (int)c->cfg.yaw_mode);
    }
    for (i = 0; i < c->nsteps && i <= upto; ++i) {
        const state_in_t *s = &c->st[i];
        const mem_in_t *m = &c->mem[i];
        const motion_in_t *mo = &c->motion[i];
        fprintf(stderr,
                "  step %d: p (%.17g, %.17g, %.17g) v (%.17g, %.17g, %.17g) a (%.17g, %.17g, "
                "%.17g)\n    R [%.17g %.17g %.17g; %.17g %.17g %.17g; %.17g %.17g %.17g]\n",
                i, s->p[0], s->p[1], s->p[2], s->v[0], s->v[1], s->v[2], s->a[0], s->a[1],
                s->a[2], s->R[0][0], s->R[0][1], s->R[0][2], s->R[1][0], s->R[1][1],
                s->R[1][2], s->R[2][0], s->R[2][1], s->R[2][2]);
        fprintf(stderr, "    target p (%.17g, %.17g, %.17g) v (%.17g, %.17g, %.17g) a (%.17g, "
                "%.17g, %.17g) use_yaw %d yaw %.17g\n", c->target[i][0], c->target[i][1],
                c->target[i][2], mo->v[0], mo->v[1], mo->v[2], mo->a[0], mo->a[1], mo->a[2],
                (int)mo->use_yaw, mo->yaw);
        if (c->yaw[i].set) {
            fprintf(stderr, "    yaw override %.17g\n", c->yaw[i].v);
        } else {
            fprintf(stderr, "    yaw override NULL\n");
        }
        fprintf(stderr, "    memory %s", MEM_MODE_NAME[m->mode]);
        if (m->mode == MEM_FUZZ) {
            fprintf(stderr, ": initialized %d, fields", (int)m->initialized);
            for (k = 0; k < MEM_NREAL; ++k) {
                fprintf(stderr, " %.17g", m->f[k]);
            }
        } else if (m->mode == MEM_WARM) {
            fprintf(stderr, ": axes mask %d := %s", m->warm_axes, WARM_MODE_NAME[m->warm_mode]);
        } else if (m->mode == MEM_CORRUPT) {
            if (m->new_field != 0) {
                fprintf(stderr, ": %s := %.17g", m->new_field == MEM_NNEW ? "backoff" : "z_pred[k]",
                        m->new_value);
                if (m->new_field < MEM_NNEW) fprintf(stderr, " (k = %d)", m->new_field - 1);
            } else if (m->field == MEM_NREAL) {
                fprintf(stderr, ": initialized := %d", (int)m->init_value);
            } else {
                fprintf(stderr, ": field %d := %.17g", m->field, m->value);
            }
        }
        if (m->mode == MEM_FUZZ) {
            fprintf(stderr, "; z_pred (%.17g, %.17g, %.17g) backoff %.17g", m->fnew[0], m->fnew[1],
                    m->fnew[2], m->fnew[3]);
        }
        fprintf(stderr, "\n");
    }
}

static int g_step = -1;
static void (*g_dump_instance)(void);   /* the failing instance's effective inputs */

#define FAIL(...)                                                                            \
    do {                                                                                     \
        fprintf(stderr, "fuzz_flight property violated at step %d: ", g_step);               \
        fprintf(stderr, __VA_ARGS__);                                                        \
        fprintf(stderr, "\n");                                                               \
        dump_case(&g_case, g_step);                                                          \
        if (g_dump_instance != NULL) g_dump_instance();                                      \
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

/* Every value of the step is moderate: nothing can overflow, so INVALID_INPUT would be a false
 * alarm (and a harness that silently fills a new config field with 0 would trip it). */
#define MODERATE(x, m) (fabs((double)(x)) <= (m))

/* M5 (a second step from copies) costs a step: on the first step, every 4th, and whenever the
 * memory is not simply carried */
#define M5_STEP(c, i) ((i) % 4 == 0 || (c)->mem[i].mode != MEM_CARRY)

#define HEALTH_KNOWN                                                                         \
    (QMPC_HEALTH_THRUST_SATURATED | QMPC_HEALTH_RATES_SATURATED | QMPC_HEALTH_AXIS_INFEASIBLE \
     | QMPC_HEALTH_AXIS_MAX_ITER | QMPC_HEALTH_DISTURBANCE_SATURATED | QMPC_HEALTH_PROGRESS_JUMP \
     | QMPC_HEALTH_YAW_LIMITED | QMPC_HEALTH_RECOVERING | QMPC_HEALTH_SPEED_LIMITED \
     | QMPC_HEALTH_TRACKING_LOST)

/* -DQMPC_FUZZ_STATS: outcome counters printed at exit (is the harness doing real work?) */
#ifdef QMPC_FUZZ_STATS
static unsigned long g_stat_outcome[2][QMPC_ERROR_COUNT + 1]; /* [target][error or COUNT: ok] */
static unsigned long g_stat_cfg[2], g_stat_default[2], g_stat_mem_ok[5], g_stat_mem[5];
static unsigned long g_stat_health[10], g_stat_yaw[2], g_stat_cfg_err[QMPC_ERROR_COUNT];
#define STAT(x) (++(x))
static void stats_print(void) __attribute__((destructor));
static void stats_print(void)
{
    int t, e;
    fprintf(stderr, "fuzz_flight stats: configs checked OK %lu refused %lu; default-based %lu "
            "hand %lu\n", g_stat_cfg[1], g_stat_cfg[0], g_stat_default[1], g_stat_default[0]);
    fprintf(stderr, "  config check:");
    for (e = 0; e < QMPC_ERROR_COUNT; ++e) {
        if (g_stat_cfg_err[e]) fprintf(stderr, " %s %lu", qmpc_error_name(e), g_stat_cfg_err[e]);
    }
    fprintf(stderr, "\n");
    for (t = 0; t < 2; ++t) {
        fprintf(stderr, "  %s step: success %lu;", t ? "target" : "path",
                g_stat_outcome[t][QMPC_ERROR_COUNT]);
        for (e = 0; e < QMPC_ERROR_COUNT; ++e) {
            if (g_stat_outcome[t][e])
                fprintf(stderr, " %s %lu", qmpc_error_name(e), g_stat_outcome[t][e]);
        }
        fprintf(stderr, "\n");
    }
    fprintf(stderr, "  memory (checked config, success / steps): carried %lu/%lu reset %lu/%lu "
            "fuzzed %lu/%lu corrupt %lu/%lu; yaw override success %lu, none %lu\n",
            g_stat_mem_ok[0], g_stat_mem[0], g_stat_mem_ok[1], g_stat_mem[1], g_stat_mem_ok[2],
            g_stat_mem[2], g_stat_mem_ok[3], g_stat_mem[3], g_stat_yaw[1], g_stat_yaw[0]);
    fprintf(stderr, "  health bits on success: thrust %lu rates %lu infeasible %lu max_iter %lu "
            "disturbance %lu progress_jump %lu yaw_limited %lu recovering %lu speed_limited %lu "
            "tracking_lost %lu\n", g_stat_health[0], g_stat_health[1], g_stat_health[2],
            g_stat_health[3], g_stat_health[4], g_stat_health[5], g_stat_health[6],
            g_stat_health[7], g_stat_health[8], g_stat_health[9]);
}
#else
#define STAT(x) ((void)0)
#endif

/* ------------------------------------------------------------------ the instances */

#define FUZZ_FLIGHT_INSTANCE 1

#define TAG d
#define PRE qmpc_f64
#define FPRE qmpc_report_f64
#define MPRE QMPC_F64
#define REAL double
#include "fuzz_flight.c"
#undef TAG
#undef PRE
#undef FPRE
#undef MPRE
#undef REAL

#define TAG f
#define PRE qmpc_f32
#define FPRE qmpc_report_f32
#define MPRE QMPC_F32
#define REAL float
#include "fuzz_flight.c"
#undef TAG
#undef PRE
#undef FPRE
#undef MPRE
#undef REAL

#define TAG sd
#define PRE qmpc_f64
#define FPRE qmpc_smooth_f64
#define MPRE QMPC_F64
#define REAL double
#include "fuzz_flight.c"
#undef TAG
#undef PRE
#undef FPRE
#undef MPRE
#undef REAL

#define TAG sf
#define PRE qmpc_f32
#define FPRE qmpc_smooth_f32
#define MPRE QMPC_F32
#define REAL float
#include "fuzz_flight.c"
#undef TAG
#undef PRE
#undef FPRE
#undef MPRE
#undef REAL

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    decode_case(data, size, &g_case);
    if (verbose()) {
        fprintf(stderr, "decoded case (%zu bytes; the appended part starts at byte %zu, %zu "
                "read):\n", size, g_case.ext_at, g_case.used);
        dump_case(&g_case, MAX_STEPS);
    }
    d_run(&g_case);
    f_run(&g_case);
    sd_run(&g_case);
    sf_run(&g_case);
    g_dump_instance = NULL;
    return 0;
}

#else /* FUZZ_FLIGHT_INSTANCE ------------------------------------------------------------
 * One instance: TAG (local prefix), PRE (precision prefix: types, path, guidance, config
 * check, memory reset), FPRE (instance prefix: steps, config default, axis solve), MPRE
 * (macro prefix), REAL. */

#define ID(x) CAT(TAG, x)
#define TY(x) CAT(PRE, x)
#define FN(x) CAT(FPRE, x)
#define MC(x) CAT(MPRE, x)
#define real REAL
#define RL(x) ((real)(x))
#define WHO STR(FPRE)
/* unit roundoff-ish of this precision, and its smallest subnormal */
#define EPS_R (sizeof(real) == sizeof(float) ? (double)FLT_EPSILON : DBL_EPSILON)
#define TINY_R (sizeof(real) == sizeof(float) ? 1.4012984643248171e-45 : 4.9406564584124654e-324)

typedef TY(_flight_config_t) ID(_cfg_t);
typedef TY(_flight_memory_t) ID(_mem_t);
typedef TY(_flight_command_t) ID(_cmd_t);
typedef TY(_flight_state_t) ID(_st_t);
typedef TY(_guidance_t) ID(_gd_t);

/* The plan's start as documented (qmpc_<p>_flight_types.h), replicated in this precision. */
typedef struct {
    real p0[3], v0[3], a0[3], d[3];
    int d_at_bound;
    int lost;          /* tracking lost: z_pred . R e3 below cos(7.5 deg) (memory initialized) */
    int lost_edge;     /* that product within rounding of cos(7.5 deg): either verdict holds */
    real backoff;      /* the jerk-box share of this step */
} ID(_plan_t);

static real ID(_pts)[MAX_POINTS][3];
static real ID(_pts2)[MAX_POINTS][3];
static real ID(_arc)[MAX_POINTS + 1];
static ID(_cfg_t) ID(_ref);               /* flight_config_default of a reference vehicle */
static int ID(_ref_ready);

/* what the failing step saw (printed by FAIL) */
static ID(_cfg_t) ID(_cur_cfg);
static ID(_mem_t) ID(_cur_mem);
static int ID(_cur_yaw_set);
static real ID(_cur_yaw);
static TY(_flight_target_t) ID(_cur_tgt);
static int ID(_cur_cfg_ok);
static int ID(_cur_target_step);
/* the attitude model of the step's state (A1): 1 a rotation, 0 not, -1 within rounding of the
 * tolerance (either verdict) */
static int ID(_cur_att);

static void ID(_dump)(void)
{
    const ID(_cfg_t) *c = &ID(_cur_cfg);
    const ID(_mem_t) *m = &ID(_cur_mem);
    const TY(_flight_target_t) *t = &ID(_cur_tgt);
    int k;
    fprintf(stderr, "  %s effective config (check %s):\n", WHO, ID(_cur_cfg_ok) ? "OK" : "refused");
    for (k = 0; k < 3; ++k) {
        fprintf(stderr, "    axis %d: p[%.9g, %.9g] v %.9g a[%.9g, %.9g] j %.9g\n", k,
                (double)c->axis[k].p_min, (double)c->axis[k].p_max, (double)c->axis[k].v_max,
                (double)c->axis[k].a_min, (double)c->axis[k].a_max, (double)c->axis[k].j_max);
    }
    fprintf(stderr,
            "    g %.9g L %.9g attitude_gain %.9g cruise %.9g floor %.9g margin %.9g\n"
            "    f_min %.9g f_max %.9g omega_max %.9g rate_lead %.9g blends %.9g %.9g %.9g\n"
            "    disturbance_gain %.9g damping_lead %.9g %.9g ff_lead %.9g %.9g\n"
            "    yaw_mode %d yaw_gain %.9g yaw_min_distance %.9g\n",
            (double)c->g, (double)c->lookahead, (double)c->attitude_gain,
            (double)c->cruise_speed, (double)c->speed_floor, (double)c->speed_margin,
            (double)c->f_min, (double)c->f_max, (double)c->omega_max, (double)c->rate_lead,
            (double)c->pos_blend, (double)c->vel_blend, (double)c->acc_blend,
            (double)c->disturbance_gain, (double)c->damping_lead_v, (double)c->damping_lead_a,
            (double)c->ff_lead_v, (double)c->ff_lead_a, (int)c->yaw_mode, (double)c->yaw_gain,
            (double)c->yaw_min_distance);
    fprintf(stderr,
            "    memory in: initialized %d p_pred (%.9g, %.9g, %.9g) v_pred (%.9g, %.9g, %.9g)\n"
            "      a_ref (%.9g, %.9g, %.9g) a_cmd (%.9g, %.9g, %.9g) thrust %.9g\n"
            "      d_hat (%.9g, %.9g, %.9g) yaw_ref %.9g\n"
            "      z_pred (%.9g, %.9g, %.9g) backoff %.9g\n",
            (int)m->initialized, (double)m->p_pred[0], (double)m->p_pred[1],
            (double)m->p_pred[2], (double)m->v_pred[0], (double)m->v_pred[1],
            (double)m->v_pred[2], (double)m->a_ref[0], (double)m->a_ref[1], (double)m->a_ref[2],
            (double)m->a_cmd[0], (double)m->a_cmd[1], (double)m->a_cmd[2], (double)m->thrust,
            (double)m->d_hat[0], (double)m->d_hat[1], (double)m->d_hat[2], (double)m->yaw_ref,
            (double)m->z_pred[0], (double)m->z_pred[1], (double)m->z_pred[2],
            (double)m->backoff);
    if (!ID(_cur_target_step)) {
        if (ID(_cur_yaw_set)) {
            fprintf(stderr, "    path step, yaw override %.9g\n", (double)ID(_cur_yaw));
        } else {
            fprintf(stderr, "    path step, yaw override NULL\n");
        }
        return;
    }
    fprintf(stderr, "    target step: target p (%.9g, %.9g, %.9g) v (%.9g, %.9g, %.9g)\n"
            "      a (%.9g, %.9g, %.9g) use_yaw %d yaw %.9g\n", (double)t->p[0], (double)t->p[1],
            (double)t->p[2], (double)t->v[0], (double)t->v[1], (double)t->v[2], (double)t->a[0],
            (double)t->a[1], (double)t->a[2], (int)t->use_yaw, (double)t->yaw);
}

static void ID(_make_path)(const path_in_t *in, TY(_path_t) *p, real (*pts)[3])
{
    int i, k;
    memset(p, 0, sizeof *p);
    p->kind = in->kind;
    for (k = 0; k < 3; ++k) {
        p->origin[k] = (real)in->origin[k];
        p->direction[k] = (real)in->direction[k];
    }
    p->length = (real)in->length;
    p->radius = (real)in->radius;
    p->clockwise = in->clockwise;
    p->amplitude = (real)in->amplitude;
    p->wavelength = (real)in->wavelength;
    for (i = 0; i < MAX_POINTS; ++i) {
        for (k = 0; k < 3; ++k) {
            pts[i][k] = (real)in->points[i][k];
        }
    }
    p->points = in->null_points ? NULL : (const real(*)[3])pts;
    /* never let the C read past the array: count beyond MAX_POINTS is capped */
    p->count = in->count > MAX_POINTS ? MAX_POINTS : in->count;
    p->closed = in->closed;
    p->corner_tolerance = (real)in->corner_tolerance;
}

static int ID(_same_guidance)(const ID(_gd_t) *a, const ID(_gd_t) *b)
{
    return memcmp(&a->s, &b->s, sizeof a->s) == 0
           && memcmp(&a->progress, &b->progress, sizeof a->progress) == 0
           && memcmp(a->last_pos, b->last_pos, sizeof a->last_pos) == 0
           && a->lap == b->lap && a->magic == b->magic && a->kind == b->kind
           && a->segment == b->segment && a->done == b->done;
}

static int ID(_same_vtp)(const TY(_vtp_t) *a, const TY(_vtp_t) *b)
{
    return memcmp(a->vtp, b->vtp, sizeof a->vtp) == 0
           && memcmp(a->nearest, b->nearest, sizeof a->nearest) == 0
           && memcmp(&a->cross_track, &b->cross_track, sizeof a->cross_track) == 0
           && memcmp(&a->progress, &b->progress, sizeof a->progress) == 0
           && a->mode == b->mode;
}

static int ID(_same_warm)(const TY(_axis_warm_t) *a, const TY(_axis_warm_t) *b)
{
    return a->tag == b->tag && a->phase == b->phase && a->n_active == b->n_active
           && memcmp(a->active, b->active, sizeof a->active) == 0;
}

/* field by field (the struct may have padding a step need not define) */
static int ID(_same_memory)(const ID(_mem_t) *a, const ID(_mem_t) *b)
{
    return memcmp(a->p_pred, b->p_pred, sizeof a->p_pred) == 0
           && memcmp(a->v_pred, b->v_pred, sizeof a->v_pred) == 0
           && memcmp(a->a_ref, b->a_ref, sizeof a->a_ref) == 0
           && memcmp(a->a_cmd, b->a_cmd, sizeof a->a_cmd) == 0
           && memcmp(&a->thrust, &b->thrust, sizeof a->thrust) == 0
           && memcmp(a->d_hat, b->d_hat, sizeof a->d_hat) == 0
           && memcmp(&a->yaw_ref, &b->yaw_ref, sizeof a->yaw_ref) == 0
           && memcmp(&a->yaw_rate_ref, &b->yaw_rate_ref, sizeof a->yaw_rate_ref) == 0
           && memcmp(&a->yaw_goal, &b->yaw_goal, sizeof a->yaw_goal) == 0
           && memcmp(&a->yaw_rate_cmd, &b->yaw_rate_cmd, sizeof a->yaw_rate_cmd) == 0
           && memcmp(a->z_pred, b->z_pred, sizeof a->z_pred) == 0
           && memcmp(&a->backoff, &b->backoff, sizeof a->backoff) == 0
           && a->initialized == b->initialized && ID(_same_warm)(&a->warm[0], &b->warm[0])
           && ID(_same_warm)(&a->warm[1], &b->warm[1])
           && ID(_same_warm)(&a->warm[2], &b->warm[2]);
}

/* field by field: the guidance copies its VTP with the struct's padding (indeterminate) */
static int ID(_same_command)(const ID(_cmd_t) *a, const ID(_cmd_t) *b)
{
    int k;
    if (memcmp(&a->thrust, &b->thrust, sizeof a->thrust) != 0
        || memcmp(a->body_rates, b->body_rates, sizeof a->body_rates) != 0
        || memcmp(a->jerk, b->jerk, sizeof a->jerk) != 0
        || memcmp(a->acc_cmd, b->acc_cmd, sizeof a->acc_cmd) != 0
        || memcmp(a->disturbance, b->disturbance, sizeof a->disturbance) != 0
        || memcmp(&a->yaw_ref, &b->yaw_ref, sizeof a->yaw_ref) != 0
        || memcmp(a->initial, b->initial, sizeof a->initial) != 0
        || memcmp(a->axis_target, b->axis_target, sizeof a->axis_target) != 0
        || !ID(_same_vtp)(&a->vtp, &b->vtp) || a->status != b->status || a->error != b->error
        || a->health != b->health)
        return 0;
    for (k = 0; k < 3; ++k) {
        const TY(_axis_limits_t) *la = &a->limits[k], *lb = &b->limits[k];
        const TY(_axis_result_t) *xa = &a->axis[k], *xb = &b->axis[k];
        if (memcmp(&la->p_min, &lb->p_min, sizeof la->p_min) != 0
            || memcmp(&la->p_max, &lb->p_max, sizeof la->p_max) != 0
            || memcmp(&la->v_max, &lb->v_max, sizeof la->v_max) != 0
            || memcmp(&la->a_min, &lb->a_min, sizeof la->a_min) != 0
            || memcmp(&la->a_max, &lb->a_max, sizeof la->a_max) != 0
            || memcmp(&la->j_max, &lb->j_max, sizeof la->j_max) != 0
            || memcmp(xa->jerk, xb->jerk, sizeof xa->jerk) != 0
            || memcmp(xa->position, xb->position, sizeof xa->position) != 0
            || memcmp(xa->velocity, xb->velocity, sizeof xa->velocity) != 0
            || memcmp(xa->acceleration, xb->acceleration, sizeof xa->acceleration) != 0
            || xa->iterations != xb->iterations || xa->status != xb->status)
            return 0;
    }
    return 1;
}

static real *ID(_mem_field)(ID(_mem_t) *m, int i)
{
    if (i < 3) return &m->p_pred[i];
    if (i < 6) return &m->v_pred[i - 3];
    if (i < 9) return &m->a_ref[i - 6];
    if (i < 12) return &m->a_cmd[i - 9];
    if (i == 12) return &m->thrust;
    if (i < 16) return &m->d_hat[i - 13];
    return &m->yaw_ref;
}

/* the fields added with the tracking back-off: 0-2 z_pred, 3 backoff */
static real *ID(_mem_new_field)(ID(_mem_t) *m, int j)
{
    return j < 3 ? &m->z_pred[j] : &m->backoff;
}

static int ID(_yaw_valid)(real y)
{
    return fabs((double)y) <= (double)(RL(4.0) * RL(PI_D));   /* false for NaN */
}

/* the step's wrap of a held yaw into (-pi, pi], in this precision's own arithmetic */
static real ID(_wrap)(real x)
{
    const real two_pi = RL(2.0) * RL(PI_D);
    x = sizeof(real) == sizeof(float) ? (real)fmodf((float)x, (float)two_pi)
                                      : (real)fmod((double)x, (double)two_pi);
    return x > RL(PI_D) ? x - two_pi : (x <= -RL(PI_D) ? x + two_pi : x);
}

static int ID(_in_range)(const real v[3])
{
    int k;
    for (k = 0; k < 3; ++k) {
        if (!(fabs((double)v[k]) <= (double)RL(MC(_GUIDANCE_MAX_COORD)))) return 0;
    }
    return 1;
}

/* A1's model of the attitude check, in double on the real-type values: max |R^T R - I| against
 * QMPC_<P>_ATTITUDE_TOLERANCE with a band of the real type's rounding of the sums; det's sign
 * (certain once orthonormal within the tolerance). 1 rotation, 0 refused, -1 either. */
static int ID(_attitude_model)(const ID(_st_t) *st)
{
    const double tol = (double)RL(MC(_ATTITUDE_TOLERANCE));
    const double eps = sizeof(real) == sizeof(float) ? (double)FLT_EPSILON : DBL_EPSILON;
    double e = 0.0, band = 0.0, det;
    int i, j, k;
    for (i = 0; i < 3; ++i) {
        for (j = i; j < 3; ++j) {
            double m = 0.0, mag = 0.0;
            for (k = 0; k < 3; ++k) {
                m += (double)st->R[k][i] * (double)st->R[k][j];
                mag += fabs((double)st->R[k][i] * (double)st->R[k][j]);
            }
            if (i == j) m -= 1.0;
            if (!(fabs(m) <= e)) e = fabs(m);       /* NaN / overflow: huge */
            if (8.0 * eps * (1.0 + mag) > band) band = 8.0 * eps * (1.0 + mag);
        }
    }
    if (!(e <= tol + band)) return 0;
    det = (double)st->R[0][0] * ((double)st->R[1][1] * st->R[2][2] - (double)st->R[1][2] * st->R[2][1])
        - (double)st->R[0][1] * ((double)st->R[1][0] * st->R[2][2] - (double)st->R[1][2] * st->R[2][0])
        + (double)st->R[0][2] * ((double)st->R[1][0] * st->R[2][1] - (double)st->R[1][1] * st->R[2][0]);
    if (!(det > 0.0)) return 0;
    return e < tol - band ? 1 : -1;
}

/* E1's model of the extent rule (docs/guidance.md, "Accepted sizes"), in double on the path's
 * real-type fields: the largest |coordinate| of the box that holds the path (line: both ends,
 * a ray its start; circle: centre +- radius in x, y; sine: centre line start to end +- |A| along
 * its lateral; polyline: every point). A path check_fields accepted. */
static double ID(_extent_model)(const TY(_path_t) *p)
{
    double hi = 0.0, lo[3], up[3];
    int i, k;
    switch (p->kind) {
    case QMPC_PATH_LINE: {
        double n = 0.0;
        for (k = 0; k < 3; ++k) n += (double)p->direction[k] * (double)p->direction[k];
        n = sqrt(n);
        for (k = 0; k < 3; ++k) {
            const double o = (double)p->origin[k];
            const double e = isfinite((double)p->length)
                             ? o + (double)p->length * ((double)p->direction[k] / n) : o;
            lo[k] = o < e ? o : e;
            up[k] = o < e ? e : o;
        }
        break;
    }
    case QMPC_PATH_CIRCLE:
        for (k = 0; k < 3; ++k) {
            const double r = k < 2 ? (double)p->radius : 0.0;
            lo[k] = (double)p->origin[k] - r;
            up[k] = (double)p->origin[k] + r;
        }
        break;
    case QMPC_PATH_SINE: {
        const double n = hypot((double)p->direction[0], (double)p->direction[1]);
        const double al[3] = {(double)p->direction[0] / n, (double)p->direction[1] / n, 0.0};
        const double lat[3] = {-al[1], al[0], 0.0};
        for (k = 0; k < 3; ++k) {
            const double o = (double)p->origin[k], e = o + (double)p->length * al[k];
            const double w = fabs((double)p->amplitude) * fabs(lat[k]);
            lo[k] = (o < e ? o : e) - w;
            up[k] = (o < e ? e : o) + w;
        }
        break;
    }
    default:
        for (k = 0; k < 3; ++k) lo[k] = up[k] = 0.0;
        for (i = 0; i < p->count; ++i) {
            for (k = 0; k < 3; ++k) {
                const double x = (double)p->points[i][k];
                if (x < lo[k] || i == 0) lo[k] = x;
                if (x > up[k] || i == 0) up[k] = x;
            }
        }
        break;
    }
    for (k = 0; k < 3; ++k) {
        if (fabs(lo[k]) > hi) hi = fabs(lo[k]);
        if (fabs(up[k]) > hi) hi = fabs(up[k]);
    }
    return hi;
}

static int ID(_mem_finite)(const ID(_mem_t) *m)
{
    int i;
    for (i = 0; i < MEM_NREAL; ++i) {
        if (!isfinite(*ID(_mem_field)((ID(_mem_t) *)m, i))) return 0;
    }
    for (i = 0; i < MEM_NNEW; ++i) {
        if (!isfinite(*ID(_mem_new_field)((ID(_mem_t) *)m, i))) return 0;
    }
    return 1;
}

/* the documented memory contract: initialized 0 (rest ignored), or 1 and every field finite
 * with |yaw_ref|, |yaw_goal| <= 4 pi, z_pred finite and backoff in [0, 1] */
static int ID(_mem_valid)(const ID(_mem_t) *m)
{
    if (m->initialized == 0) return 1;
    return m->initialized == 1 && ID(_mem_finite)(m) && ID(_yaw_valid)(m->yaw_ref)
           && isfinite(m->yaw_rate_ref) && ID(_yaw_valid)(m->yaw_goal) && isfinite(m->yaw_rate_cmd)
           && m->backoff >= RL(0.0) && m->backoff <= RL(1.0);
}

static int ID(_mem_moderate)(const ID(_mem_t) *m)
{
    int i;
    if (m->initialized == 0) return 1;
    for (i = 0; i < MEM_NREAL; ++i) {
        if (!MODERATE(*ID(_mem_field)((ID(_mem_t) *)m, i), i < 3 ? 1e5 : 1e4)) return 0;
    }
    for (i = 0; i < MEM_NNEW; ++i) {
        if (!MODERATE(*ID(_mem_new_field)((ID(_mem_t) *)m, i), 1e4)) return 0;
    }
    return 1;
}

/* F7's exception: an axis of the refused step was handed a problem beyond the instance's
 * resolvable range (qmpc_<x>_resolvable_range, offsets per unit j_max; the solver refuses it
 * by contract, so moderate values with a small jerk box can be refused). The refused command
 * still reports the problems the axes were given. */
static int ID(_beyond_range)(const ID(_cmd_t) *cmd)
{
    int k, i;
    for (k = 0; k < 3; ++k) {
        const TY(_axis_limits_t) *l = &cmd->limits[k];
        const double j = (double)l->j_max, p0 = (double)cmd->initial[k][0];
        const double v0 = (double)cmd->initial[k][1], a0 = (double)cmd->initial[k][2];
        double off[4];
        if (cmd->axis[k].status != QMPC_INVALID_INPUT || !(j > 0.0)) continue;
        off[0] = fabs((double)cmd->axis_target[k] - p0);
        off[1] = fmax(fmax((double)l->p_min - p0, p0 - (double)l->p_max), 0.0);
        off[2] = fmax(fabs(v0) - (double)l->v_max, 0.0);
        off[3] = fmax(fmax((double)l->a_min - a0, a0 - (double)l->a_max), 0.0);
        for (i = 0; i < 4; ++i) {
            /* 1e-6: the solver compares in its own precision */
            if (off[i] > FN(_resolvable_range)[i] * j * (1.0 - 1e-6)) return 1;
        }
    }
    return 0;
}

static int ID(_fnn)(real x) { return isfinite(x) && x >= RL(0.0); }
static int ID(_frac)(real x) { return x >= RL(0.0) && x <= RL(1.0); }
static real ID(_gain_max)(void) { return RL(1.0 / MC(_DT)); }

static real *ID(_nf)(ID(_cfg_t) *c, int k)
{
    switch (k) {
    case NF_SPEED_MARGIN: return &c->speed_margin;
    case NF_RATE_LEAD: return &c->rate_lead;
    case NF_POS_BLEND: return &c->pos_blend;
    case NF_VEL_BLEND: return &c->vel_blend;
    case NF_ACC_BLEND: return &c->acc_blend;
    case NF_DIST_GAIN: return &c->disturbance_gain;
    case NF_DAMP_V: return &c->damping_lead_v;
    case NF_DAMP_A: return &c->damping_lead_a;
    case NF_FF_V: return &c->ff_lead_v;
    case NF_FF_A: return &c->ff_lead_a;
    case NF_YAW_GAIN: return &c->yaw_gain;
    case NF_YAW_RATE: return &c->yaw_rate_max;
    case NF_YAW_ACCEL: return &c->yaw_accel_max;
    default: return &c->yaw_min_distance;
    }
}

static int ID(_nf_valid)(kind_t kind, real x)
{
    switch (kind) {
    case K_FRACTION: return ID(_frac)(x);
    case K_NONNEG: return ID(_fnn)(x);
    case K_GAIN: return x >= RL(0.0) && x <= ID(_gain_max)();
    case K_POS: return isfinite(x) && x > RL(0.0);
    default: return isfinite(x);
    }
}

/* the yaw-limit rules (C1, and V1 on the vehicle's yaw limits) */
static qmpc_error_t ID(_yaw_rule)(real rate, real accel, real omega_max)
{
    if (!(isfinite(rate) && rate > RL(0.0) && rate <= omega_max))
        return QMPC_ERR_CONFIG_YAW_RATE_MAX;
    if (!(isfinite(accel) && accel > RL(0.0))) return QMPC_ERR_CONFIG_YAW_ACCEL_MAX;
    return QMPC_OK;
}

/* C1: the contract of flight_config_check, rule by rule in its order */
static qmpc_error_t ID(_config_rule)(const ID(_cfg_t) *c)
{
    int k;
    for (k = 0; k < 3; ++k) {
        double ld[6];
        ld[0] = (double)c->axis[k].p_min; ld[1] = (double)c->axis[k].p_max;
        ld[2] = (double)c->axis[k].v_max; ld[3] = (double)c->axis[k].a_min;
        ld[4] = (double)c->axis[k].a_max; ld[5] = (double)c->axis[k].j_max;
        if (!lim_valid(ld)) return QMPC_ERR_CONFIG_AXIS_LIMITS;
    }
    for (k = 0; k < 2; ++k) {
        if (!(c->axis[k].a_min <= RL(0.0) && c->axis[k].a_max >= RL(0.0)))
            return QMPC_ERR_CONFIG_AXIS_LIMITS;
    }
    if (!(isfinite(c->g) && c->g > RL(0.0))) return QMPC_ERR_CONFIG_GRAVITY;
    if (!(isfinite(c->lookahead) && c->lookahead >= RL(MC(_GUIDANCE_MIN_SIZE))
          && c->lookahead <= RL(MC(_GUIDANCE_MAX_COORD))))
        return QMPC_ERR_LOOKAHEAD;
    if (!ID(_fnn)(c->attitude_gain)) return QMPC_ERR_CONFIG_ATTITUDE_GAIN;
    if (!ID(_fnn)(c->cruise_speed)) return QMPC_ERR_CONFIG_CRUISE_SPEED;
    if (!ID(_frac)(c->speed_floor)) return QMPC_ERR_CONFIG_SPEED_FLOOR;
    if (!ID(_fnn)(c->speed_margin)) return QMPC_ERR_CONFIG_SPEED_MARGIN;
    if (!(isfinite(c->f_min) && isfinite(c->f_max) && c->f_min > RL(0.0) && c->f_max > c->f_min))
        return QMPC_ERR_CONFIG_THRUST_LIMITS;
    if (!(isfinite(c->omega_max) && c->omega_max > RL(0.0))) return QMPC_ERR_CONFIG_RATE_LIMIT;
    if (!ID(_frac)(c->rate_lead)) return QMPC_ERR_CONFIG_RATE_LEAD;
    if (!ID(_frac)(c->pos_blend)) return QMPC_ERR_CONFIG_POS_BLEND;
    if (!ID(_frac)(c->vel_blend)) return QMPC_ERR_CONFIG_VEL_BLEND;
    if (!ID(_frac)(c->acc_blend)) return QMPC_ERR_CONFIG_ACC_BLEND;
    if (!(c->disturbance_gain >= RL(0.0) && c->disturbance_gain <= ID(_gain_max)()))
        return QMPC_ERR_CONFIG_DISTURBANCE_GAIN;
    if (!(ID(_fnn)(c->damping_lead_v) && ID(_fnn)(c->damping_lead_a)))
        return QMPC_ERR_CONFIG_DAMPING_LEAD;
    if (!(isfinite(c->ff_lead_v) && isfinite(c->ff_lead_a)))
        return QMPC_ERR_CONFIG_FEEDFORWARD_LEAD;
    if (c->yaw_mode != 0 && c->yaw_mode != 1) return QMPC_ERR_CONFIG_YAW_MODE;
    if (!ID(_fnn)(c->yaw_gain)) return QMPC_ERR_CONFIG_YAW_GAIN;
    if (!ID(_fnn)(c->yaw_min_distance)) return QMPC_ERR_CONFIG_YAW_DISTANCE;
    return ID(_yaw_rule)(c->yaw_rate_max, c->yaw_accel_max, c->omega_max);
}

/* V1: the vehicle rules flight_config_default checks first, in order (QMPC_OK: all hold) */
static qmpc_error_t ID(_vehicle_rule)(const TY(_vehicle_t) *v)
{
    int k;
    if (!(isfinite(v->g) && v->g > RL(0.0))) return QMPC_ERR_VEHICLE_GRAVITY;
    if (!(isfinite(v->f_min) && v->f_min > RL(0.0) && isfinite(v->f_max) && v->f_min < v->g
          && v->g < v->f_max))
        return QMPC_ERR_VEHICLE_THRUST;
    if (!(isfinite(v->omega_max) && v->omega_max > RL(0.0))) return QMPC_ERR_VEHICLE_RATE;
    if (!(isfinite(v->v_max_xy) && v->v_max_xy > RL(0.0) && isfinite(v->v_max_z)
          && v->v_max_z > RL(0.0)))
        return QMPC_ERR_VEHICLE_SPEED;
    if (!(v->horizontal_share > RL(0.0) && v->horizontal_share < RL(1.0)))
        return QMPC_ERR_VEHICLE_SHARE;
    for (k = 0; k < 3; ++k) {
        if (isnan(v->p_min[k]) || isnan(v->p_max[k]) || !(v->p_min[k] <= v->p_max[k])
            || (isinf(v->p_min[k]) && v->p_min[k] > 0) || (isinf(v->p_max[k]) && v->p_max[k] < 0))
            return QMPC_ERR_VEHICLE_POSITION_BOX;
    }
    return QMPC_OK;
}

static void ID(_init_ref)(void)
{
    TY(_vehicle_t) v;
    int k;
    if (ID(_ref_ready)) return;
    memset(&v, 0, sizeof v);
    v.f_min = RL(2.0);
    v.f_max = RL(30.0);
    v.omega_max = RL(10.0);
    v.g = RL(9.81);
    v.v_max_xy = RL(10.0);
    v.v_max_z = RL(4.0);
    for (k = 0; k < 3; ++k) {
        v.p_min[k] = -(real)INFINITY;
        v.p_max[k] = (real)INFINITY;
    }
    v.horizontal_share = RL(0.5);
    v.yaw_rate_max = RL(0.78539816339744831);
    v.yaw_accel_max = RL(1.0471975511965976);
    if (FN(_flight_config_default)(&v, &ID(_ref)) != QMPC_OK
        || TY(_flight_config_check)(&ID(_ref)) != QMPC_OK)
        FAIL("[V2] %s: flight_config_default refused the reference vehicle", WHO);
    ID(_ref_ready) = 1;
}

static void ID(_break_field)(ID(_cfg_t) *cfg, int brk, int sel)
{
    static const int32_t bad_mode[] = {2, -1, 3, INT32_MAX, INT32_MIN, 256};
    const unsigned u = (unsigned)sel;
    switch (brk) {
    case 1: cfg->attitude_gain = (real)edge_invalid(K_NONNEG, u); break;
    case 2: cfg->cruise_speed = (real)edge_invalid(K_NONNEG, u); break;
    case 3: cfg->speed_floor = (real)edge_invalid(K_FRACTION, u); break;
    case 4: cfg->speed_margin = (real)edge_invalid(K_NONNEG, u); break;
    case 5:
        switch (u % 6) {
        case 0: cfg->f_max = cfg->f_min; break;
        case 1: cfg->f_min = RL(0.0); break;
        case 2: cfg->f_min = RL(-1.0); break;
        case 3: cfg->f_max = (real)NAN; break;
        case 4: cfg->f_min = (real)INFINITY; break;
        default: cfg->f_max = (real)INFINITY; break;
        }
        break;
    case 6: cfg->omega_max = u % 2 ? RL(0.0) : (real)edge_invalid(K_NONNEG, u / 2); break;
    case 7: cfg->rate_lead = (real)edge_invalid(K_FRACTION, u); break;
    case 8: cfg->pos_blend = (real)edge_invalid(K_FRACTION, u); break;
    case 9: cfg->vel_blend = (real)edge_invalid(K_FRACTION, u); break;
    case 10: cfg->acc_blend = (real)edge_invalid(K_FRACTION, u); break;
    case 11: cfg->disturbance_gain = (real)edge_invalid(K_GAIN, u); break;
    case 12:
        if (u % 2) cfg->damping_lead_a = (real)edge_invalid(K_NONNEG, u / 2);
        else cfg->damping_lead_v = (real)edge_invalid(K_NONNEG, u / 2);
        break;
    case 13:
        if (u % 2) cfg->ff_lead_a = (real)edge_invalid(K_ANY, u / 2);
        else cfg->ff_lead_v = (real)edge_invalid(K_ANY, u / 2);
        break;
    case 14: cfg->yaw_mode = bad_mode[u % 6]; break;
    case 15:
        switch (u % 4) {
        case 0: cfg->yaw_gain = (real)edge_invalid(K_NONNEG, u / 4); break;
        case 1: cfg->yaw_min_distance = (real)edge_invalid(K_NONNEG, u / 4); break;
        case 2:                              /* just above omega_max, or not positive finite */
            cfg->yaw_rate_max = u / 4 % 2 ? cfg->omega_max * RL(1.5)
                                          : (real)edge_invalid(K_POS, u / 8);
            break;
        default: cfg->yaw_accel_max = (real)edge_invalid(K_POS, u / 4); break;
        }
        break;
    default: break;
    }
}

/* The config of this case (V1, V2 on the way). */
static void ID(_build_config)(const case_t *c, ID(_cfg_t) *cfg)
{
    const config_in_t *ci = &c->cfg;
    ID(_cfg_t) base = ID(_ref);
    int k, from_default = 0;
    if (ci->source != 0) {
        vehicle_in_t vi;
        TY(_vehicle_t) veh;
        ID(_cfg_t) dc, before;
        qmpc_error_t err, rule;
        make_vehicle(ci, &vi);
        memset(&veh, 0, sizeof veh);
        veh.g = (real)vi.g;
        veh.f_min = (real)vi.f_min;
        veh.f_max = (real)vi.f_max;
        veh.omega_max = (real)vi.omega_max;
        veh.v_max_xy = (real)vi.v_xy;
        veh.v_max_z = (real)vi.v_z;
        for (k = 0; k < 3; ++k) {
            veh.p_min[k] = (real)vi.p_min[k];
            veh.p_max[k] = (real)vi.p_max[k];
        }
        veh.horizontal_share = (real)vi.share;
        veh.yaw_rate_max = vi.yaw_rate >= 0.0 ? (real)vi.yaw_rate
                           : ((real)vi.omega_max < RL(0.78539816339744831) ? (real)vi.omega_max
                                                                           : RL(0.78539816339744831));
        veh.yaw_accel_max = vi.yaw_accel >= 0.0 ? (real)vi.yaw_accel : RL(1.0471975511965976);
        memset(&dc, 0x5A, sizeof dc);
        before = dc;
        err = FN(_flight_config_default)(&veh, &dc);
        rule = ID(_vehicle_rule)(&veh);
        if (rule == QMPC_OK && err != QMPC_ERR_VEHICLE_NO_DESCENT
            && err != QMPC_ERR_VEHICLE_NO_CLIMB && err != QMPC_ERR_VEHICLE_NO_ROOM)
            rule = ID(_yaw_rule)(veh.yaw_rate_max, veh.yaw_accel_max, veh.omega_max);
        if (!known_code((int)err))
            FAIL("[V1] %s: flight_config_default returned unknown code %d", WHO, (int)err);
        if (rule != QMPC_OK && err != rule)
            FAIL("[V1] %s: flight_config_default error differs from the vehicle rules\n"
                 "    %d (%s), rules %d (%s)", WHO, (int)err, qmpc_error_name((int)err), (int)rule,
                 qmpc_error_name((int)rule));
        if (rule == QMPC_OK && err != QMPC_OK && err != QMPC_ERR_VEHICLE_NO_DESCENT
            && err != QMPC_ERR_VEHICLE_NO_CLIMB && err != QMPC_ERR_VEHICLE_NO_ROOM)
            FAIL("[V1] %s: flight_config_default refused a vehicle that passes the rules with %d "
                 "(%s)", WHO, (int)err, qmpc_error_name((int)err));
        if (err != QMPC_OK && memcmp(&dc, &before, sizeof dc) != 0)
            FAIL("[V1] %s: flight_config_default failed (%d) but wrote the config", WHO, (int)err);
        if (err == QMPC_OK) {
            TY(_axis_limits_t) lim[3];
            qmpc_error_t chk = TY(_flight_config_check)(&dc);
            if (chk != QMPC_OK)
                FAIL("[V2] %s: flight_config_default made a config the check refuses: %d (%s)", WHO,
                     (int)chk, qmpc_error_name((int)chk));
            if (TY(_vehicle_limits)(&veh, lim) != QMPC_OK)
                FAIL("[V2] %s: vehicle_limits refused a vehicle flight_config_default took", WHO);
            for (k = 0; k < 3; ++k) {
                if (memcmp(&lim[k], &dc.axis[k], sizeof lim[k]) != 0)
                    FAIL("[V2] %s: flight_config_default axis %d box differs from vehicle_limits",
                         WHO, k);
            }
            if (memcmp(&dc.g, &veh.g, sizeof dc.g) != 0
                || memcmp(&dc.f_min, &veh.f_min, sizeof dc.g) != 0
                || memcmp(&dc.f_max, &veh.f_max, sizeof dc.g) != 0
                || memcmp(&dc.omega_max, &veh.omega_max, sizeof dc.g) != 0
                || memcmp(&dc.yaw_rate_max, &veh.yaw_rate_max, sizeof dc.g) != 0
                || memcmp(&dc.yaw_accel_max, &veh.yaw_accel_max, sizeof dc.g) != 0)
                FAIL("[V2] %s: flight_config_default did not copy g / thrust / rate / yaw limits",
                     WHO);
            from_default = 1;
            STAT(g_stat_default[1]);
            *cfg = dc;
            base = dc;
        }
    }
    if (from_default) {
        if (ci->source == 3) {
            cfg->lookahead = (real)ci->lookahead;
            cfg->attitude_gain = (real)ci->gain;
            cfg->cruise_speed = (real)ci->cruise;
            cfg->speed_floor = (real)ci->floor;
        }
    } else {
        STAT(g_stat_default[0]);
        *cfg = ID(_ref);                     /* the new fields: this cost's designed values */
        for (k = 0; k < 3; ++k) {
            cfg->axis[k].p_min = (real)ci->lim[k][0];
            cfg->axis[k].p_max = (real)ci->lim[k][1];
            cfg->axis[k].v_max = (real)ci->lim[k][2];
            cfg->axis[k].a_min = (real)ci->lim[k][3];
            cfg->axis[k].a_max = (real)ci->lim[k][4];
            cfg->axis[k].j_max = (real)ci->lim[k][5];
        }
        cfg->g = (real)ci->g;
        cfg->lookahead = (real)ci->lookahead;
        cfg->attitude_gain = (real)ci->gain;
        cfg->cruise_speed = (real)ci->cruise;
        cfg->speed_floor = (real)ci->floor;
        cfg->f_min = (real)ci->f_min;
        cfg->f_max = (real)ci->f_max;
        cfg->omega_max = (real)ci->omega_max;
        if (ci->repair && !ci->odd) {        /* a vehicle: hover inside the thrust range, every
                                                acceleration box contains 0 */
            for (k = 0; k < 3; ++k) {
                if (cfg->axis[k].a_min > 0) cfg->axis[k].a_min = -cfg->axis[k].a_min;
                if (cfg->axis[k].a_max < 0) cfg->axis[k].a_max = -cfg->axis[k].a_max;
            }
            if (!(cfg->f_min < cfg->g)) cfg->f_min = cfg->g * RL(0.5);
            if (!(cfg->f_max > cfg->g)) cfg->f_max = cfg->g * RL(1.5) + cfg->f_max;
        }
    }
    if (!(from_default && ci->source == 1)) {
        for (k = 0; k < NF_COUNT; ++k) {
            if (!ci->nf[k].def) *ID(_nf)(cfg, k) = (real)ci->nf[k].v;
        }
        if (!ci->yaw_mode_def) cfg->yaw_mode = ci->yaw_mode;
    }
    if (ci->repair) {
        for (k = 0; k < NF_COUNT; ++k) {
            if (!ID(_nf_valid)(NF_KIND[k], *ID(_nf)(cfg, k))) *ID(_nf)(cfg, k) = *ID(_nf)(&base, k);
        }
        if (cfg->yaw_mode != 0 && cfg->yaw_mode != 1) cfg->yaw_mode = base.yaw_mode;
        if (isfinite(cfg->omega_max) && cfg->omega_max > RL(0.0)
            && !(cfg->yaw_rate_max <= cfg->omega_max))
            cfg->yaw_rate_max = cfg->omega_max;
    }
    ID(_break_field)(cfg, ci->brk, ci->brk_sel);
}

/* docs/flight.md "Tracking failure": with an initialized memory and z_pred != 0, tracking is
 * lost when the angle between the measured thrust axis R e3 and the memory's predicted one
 * z_pred exceeds 7.5 deg (z_pred . R e3 < |z_pred| cos 7.5 deg); the back-off b then halves (floor 0.25), else it climbs by
 * 0.75 per second (cap 1). After a reset b is 1 and nothing is lost. */
static void ID(_tracking)(const ID(_mem_t) *mem, const ID(_st_t) *st, int force,
                          ID(_plan_t) *pl)
{
    const double c_lim = cos(7.5 * PI_D / 180.0);
    real c = RL(0.0), n2 = RL(0.0);
    double lim;
    int k;
    pl->lost = 0;
    pl->lost_edge = 0;
    pl->backoff = RL(1.0);
    if (!mem->initialized) return;
    for (k = 0; k < 3; ++k) {
        c += mem->z_pred[k] * st->R[k][2];
        n2 += mem->z_pred[k] * mem->z_pred[k];
    }
    /* z_pred = 0 is no prediction (no check); a non-unit one is compared by its angle */
    lim = c_lim * sqrt((double)n2);
    pl->lost = n2 > RL(0.0) && (double)c < lim;
    /* the constant in the step's precision (and its decimal spelling) may round the other way:
     * then the step's verdict (its TRACKING_LOST flag) is taken, force = 0 / 1 */
    pl->lost_edge = n2 > RL(0.0)
                    && !(fabs((double)c - lim) > 4.0 * EPS_R * (1.0 + sqrt((double)n2)));
    if (pl->lost_edge && force >= 0) pl->lost = force;
    if (pl->lost) {
        pl->backoff = RL(0.5) * mem->backoff;
        if (pl->backoff < RL(0.25)) pl->backoff = RL(0.25);
    } else {
        pl->backoff = mem->backoff + RL(0.75) * RL(MC(_DT));
        if (pl->backoff > RL(1.0)) pl->backoff = RL(1.0);
    }
}

/* Stages 1-2 as documented: the disturbance estimate (held while tracking is lost) and the
 * plan's initial state. */
static void ID(_begin)(const ID(_cfg_t) *cfg, const ID(_mem_t) *mem, const ID(_st_t) *st,
                       int force, ID(_plan_t) *pl)
{
    const real gain = cfg->disturbance_gain * RL(MC(_DT));
    real lo[3], hi[3], along = RL(0.0);
    int k;
    ID(_tracking)(mem, st, force, pl);
    pl->d_at_bound = 0;
    for (k = 0; k < 2; ++k) {
        const real box = -cfg->axis[k].a_min < cfg->axis[k].a_max ? -cfg->axis[k].a_min
                                                                   : cfg->axis[k].a_max;
        lo[k] = -box;
        hi[k] = box;
    }
    lo[2] = cfg->g - cfg->f_max;
    hi[2] = cfg->g - cfg->f_min;
    for (k = 0; k < 3; ++k) {
        real d = RL(0.0);
        if (gain > RL(0.0)) {
            if (mem->initialized && pl->lost) {
                d = mem->d_hat[k];           /* held: the rotors did not follow */
            } else if (mem->initialized) {
                const real model = mem->thrust * st->R[k][2] - (k == 2 ? cfg->g : RL(0.0));
                d = mem->d_hat[k] + gain * (st->a[k] - model - mem->d_hat[k]);
            }
            if (d <= lo[k] || d >= hi[k]) {
                pl->d_at_bound = 1;
                d = d < lo[k] ? lo[k] : (d > hi[k] ? hi[k] : d);
            }
        }
        pl->d[k] = d;
    }
    if (!mem->initialized) {
        for (k = 0; k < 3; ++k) {
            pl->p0[k] = st->p[k];
            pl->v0[k] = st->v[k];
            pl->a0[k] = st->a[k];
        }
        return;
    }
    for (k = 0; k < 3; ++k) {
        along += st->R[k][2] * (mem->a_ref[k] - mem->a_cmd[k]);
    }
    for (k = 0; k < 3; ++k) {
        const real a_meas = st->a[k] + along * st->R[k][2];
        pl->p0[k] = mem->p_pred[k] + cfg->pos_blend * (st->p[k] - mem->p_pred[k]);
        pl->v0[k] = mem->v_pred[k] + cfg->vel_blend * (st->v[k] - mem->v_pred[k]);
        pl->a0[k] = mem->a_ref[k] + cfg->acc_blend * (a_meas - mem->a_ref[k]);
    }
}

/* The documented shaped MPC target: aim = the carrot toward the VTP (path mode) or the target
 * (target mode), at most D = s (ff_lead_v + damping_lead_v) from p0, s = `speed` (the speed
 * plan's in path mode, cruise_speed in target mode) lowered until no axis' share
 * s |d_k| / |d| exceeds 0.9 of its v_max. */
static void ID(_shape)(const ID(_cfg_t) *cfg, const ID(_plan_t) *pl, const real vtp[3],
                       const real v_t[3], const real a_t[3], real speed, real target[3])
{
    real aim[3], d[3], n2 = RL(0.0), n, s = speed, reach;
    int k;
    for (k = 0; k < 3; ++k) {
        aim[k] = vtp[k];
        d[k] = vtp[k] - pl->p0[k];
        n2 += d[k] * d[k];
    }
    n = (real)sqrt((double)n2);     /* == sqrtf for float (correctly rounded both) */
    for (k = 0; k < 3; ++k) {       /* share s |d_k| / n above cap: s = cap n / |d_k| */
        const real cap = RL(0.9) * cfg->axis[k].v_max;
        const real dk = (real)fabs((double)d[k]);
        if (s * dk > cap * n) s = cap * n / dk;
    }
    reach = s * (cfg->ff_lead_v + cfg->damping_lead_v);
    if (reach > RL(0.0) && !(n <= reach)) {
        for (k = 0; k < 3; ++k) {
            aim[k] = pl->p0[k] + d[k] * (reach / n);
        }
    }
    for (k = 0; k < 3; ++k) {
        target[k] = aim[k] + cfg->ff_lead_v * v_t[k] + cfg->ff_lead_a * a_t[k]
                    - cfg->damping_lead_v * (pl->v0[k] - v_t[k])
                    - cfg->damping_lead_a * (pl->a0[k] - a_t[k]);
    }
}

/* ||(w1, w2)|| <= omega_max: a few roundings of the rescale, and a subnormal omega_max keeps
 * only absolute precision */
static int ID(_rates_in_range)(const ID(_cfg_t) *cfg, const real w[3])
{
    const double n = hypot((double)w[0], (double)w[1]);
    return n <= (double)cfg->omega_max * (1.0 + 8.0 * EPS_R) + 4.0 * TINY_R;
}

/* F0 / F1 / F2: what every call must write, whatever the inputs. */
static void ID(_check_any)(const char *who, const ID(_cfg_t) *cfg, const ID(_cmd_t) *cmd,
                           qmpc_status_t fs)
{
    int k;
    if (!(fs >= 0 && fs < QMPC_STATUS_COUNT)) FAIL("[F1] %s: status %d", who, (int)fs);
    if (cmd->status != fs)
        FAIL("[F1] %s: returned %d, command->status %d", who, (int)fs, (int)cmd->status);
    if (!known_code((int)cmd->error) || strcmp(qmpc_error_name((int)cmd->error), "unknown") == 0)
        FAIL("[F1] %s: unknown error code %d", who, (int)cmd->error);
    if ((fs == QMPC_INVALID_INPUT) != (cmd->error != QMPC_OK))
        FAIL("[F1] %s: status %d with error %d", who, (int)fs, (int)cmd->error);
    if (!isfinite(cmd->thrust) || !isfinite(cmd->yaw_ref))
        FAIL("[F1] %s: thrust or yaw_ref NaN/Inf\n"
             "    thrust %g yaw_ref %g (status %d)", who, (double)cmd->thrust,
             (double)cmd->yaw_ref, (int)fs);
    for (k = 0; k < 3; ++k) {
        if (!isfinite(cmd->body_rates[k]) || !isfinite(cmd->jerk[k]) || !isfinite(cmd->acc_cmd[k])
            || !isfinite(cmd->disturbance[k]))
            FAIL("[F1] %s: command NaN/Inf\n"
                 "    status %d: rate %g jerk %g acc %g disturbance %g", who, (int)fs,
                 (double)cmd->body_rates[k], (double)cmd->jerk[k], (double)cmd->acc_cmd[k],
                 (double)cmd->disturbance[k]);
    }
    if (fs == QMPC_INVALID_INPUT) {          /* F2: the safe command */
        const real g = cfg != NULL ? cfg->g : RL(9.81);
        const real hover = (isfinite(g) && g > RL(0.0)) ? g : RL(9.81);
        if (memcmp(&cmd->thrust, &hover, sizeof hover) != 0)
            FAIL("[F2] %s: safe command thrust is not g\n"
                 "    thrust %.9g, expected %.9g", who, (double)cmd->thrust, (double)hover);
        for (k = 0; k < 3; ++k) {
            if (cmd->body_rates[k] != 0 || cmd->jerk[k] != 0 || cmd->acc_cmd[k] != 0
                || cmd->disturbance[k] != 0)
                FAIL("[F2] %s: safe command with non-zero rate/jerk/acc_cmd/disturbance", who);
        }
        if (cmd->yaw_ref != 0 || cmd->health != 0)
            FAIL("[F2] %s: safe command with yaw_ref %g health 0x%x", who, (double)cmd->yaw_ref,
                 (unsigned)cmd->health);
    } else if ((cmd->health & ~(uint32_t)HEALTH_KNOWN) != 0) {
        FAIL("[H1] %s: unknown health bits 0x%x", who, (unsigned)cmd->health);
    }
}

/* Every check of a successful step with a checked config (path_mode: the path step). */
static void ID(_check_success)(const char *who, const ID(_cfg_t) *cfg, const ID(_st_t) *st,
                               const ID(_mem_t) *m_in, const ID(_mem_t) *m_out,
                               const ID(_cmd_t) *cmd, qmpc_status_t fs, const ID(_plan_t) *pl,
                               const real v_t[3], const real a_t[3], int path_mode,
                               const real *yaw)
{
    qmpc_status_t worst = QMPC_SOLVED;
    int k, n, infeasible = 0, max_iter = 0, d_zero = 1;
    real target[3];
    /* F4: finite, plans */
    for (k = 0; k < 3; ++k) {
        if (!isfinite(cmd->vtp.vtp[k]) || !isfinite(cmd->vtp.nearest[k]))
            FAIL("[F4] %s: success with a non-finite VTP", who);
    }
    if (!isfinite(cmd->vtp.cross_track) || !isfinite(cmd->vtp.progress))
        FAIL("[F4] %s: success with cross-track %g progress %g", who, (double)cmd->vtp.cross_track,
             (double)cmd->vtp.progress);
    for (k = 0; k < 3; ++k) {
        const TY(_axis_result_t) *ax = &cmd->axis[k];
        if (!isfinite(cmd->initial[k][0]) || !isfinite(cmd->initial[k][1])
            || !isfinite(cmd->initial[k][2]) || !isfinite(cmd->axis_target[k]))
            FAIL("[F4] %s: success with a non-finite reported problem on axis %d", who, k);
        if (!(fabs((double)cmd->jerk[k]) <= (double)(cfg->axis[k].j_max * pl->backoff)))
            FAIL("[F4] %s: |jerk| > backoff j_max\n"
                 "    |jerk[%d]| = %.9g, j_max %.9g, backoff %.9g", who, k,
                 fabs((double)cmd->jerk[k]), (double)cfg->axis[k].j_max, (double)pl->backoff);
        if (memcmp(&cmd->jerk[k], &ax->jerk[0], sizeof(real)) != 0)
            FAIL("[F4] %s: command jerk[%d] != plan jerk[0]", who, k);
        if (ax->status == QMPC_INVALID_INPUT || ax->status < 0 || ax->status >= QMPC_STATUS_COUNT)
            FAIL("[F4] %s: axis %d status %d in a successful step", who, k, (int)ax->status);
        worst = ax->status > worst ? ax->status : worst;
        infeasible |= ax->status == QMPC_INFEASIBLE;
        max_iter |= ax->status == QMPC_MAX_ITER;
        for (n = 0; n < MC(_N); ++n) {
            if (!isfinite(ax->jerk[n]) || !isfinite(ax->position[n]) || !isfinite(ax->velocity[n])
                || !isfinite(ax->acceleration[n]))
                FAIL("[F4] %s: axis %d plan non-finite at %d", who, k, n);
        }
    }
    if (worst != fs) FAIL("[F4] %s: status is not the worst axis status\n"
                          "    status %d, worst axis %d", who, (int)fs, (int)worst);
    /* M3: actuator limits, yaw reference range */
    if (!(cmd->thrust >= cfg->f_min && cmd->thrust <= cfg->f_max))
        FAIL("[M3] %s: thrust outside [f_min, f_max]\n"
             "    thrust %.9g, [%.9g, %.9g]", who, (double)cmd->thrust, (double)cfg->f_min,
             (double)cfg->f_max);
    if (!ID(_rates_in_range)(cfg, cmd->body_rates))
        FAIL("[M3] %s: ||(w1, w2)|| above omega_max\n"
             "    rates (%.9g, %.9g), omega_max %.9g", who, (double)cmd->body_rates[0],
             (double)cmd->body_rates[1], (double)cfg->omega_max);
    if (!(fabs((double)cmd->body_rates[2]) <= (double)cfg->yaw_rate_max))
        FAIL("[M3] %s: |w3| above yaw_rate_max\n"
             "    w3 %.9g, yaw_rate_max %.9g", who, (double)cmd->body_rates[2],
             (double)cfg->yaw_rate_max);
    {
        const real prev = m_in->initialized ? m_in->yaw_rate_cmd : RL(0.0);
        const real a_dt = cfg->yaw_accel_max * RL(MC(_DT));
        const double a = (double)(a_dt < cfg->yaw_rate_max ? a_dt : cfg->yaw_rate_max);
        if (fabs((double)prev) <= (double)cfg->yaw_rate_max
            && !(fabs((double)cmd->body_rates[2] - (double)prev)
                 <= a * (1.0 + 8.0 * EPS_R) + 8.0 * EPS_R * fabs((double)prev) + 4.0 * TINY_R))
            FAIL("[M3] %s: w3 changed by more than yaw_accel_max dt\n"
                 "    w3 %.9g, previous %.9g, limit %.9g", who, (double)cmd->body_rates[2],
                 (double)prev, a);
    }
    if (!(fabs((double)cmd->yaw_ref) <= PI_D * (1.0 + 4.0 * EPS_R))
       )
        FAIL("[M3] %s: yaw_ref outside [-pi, pi]\n"
             "    yaw_ref %.17g (memory in: initialized %d yaw_ref %.17g)", who,
             (double)cmd->yaw_ref, (int)m_in->initialized, (double)m_in->yaw_ref);
    /* M2: the memory left behind */
    if (m_out->initialized != 1)
        FAIL("[M2] %s: success left memory.initialized = %d", who, (int)m_out->initialized);
    if (!ID(_mem_finite)(m_out)) FAIL("[M2] %s: success left a non-finite memory field", who);
    if (memcmp(&m_out->thrust, &cmd->thrust, sizeof(real)) != 0)
        FAIL("[M2] %s: memory.thrust %.9g != command.thrust %.9g", who, (double)m_out->thrust,
             (double)cmd->thrust);
    if (memcmp(&m_out->yaw_rate_cmd, &cmd->body_rates[2], sizeof(real)) != 0)
        FAIL("[M2] %s: memory.yaw_rate_cmd %.9g != command w3 %.9g", who,
             (double)m_out->yaw_rate_cmd, (double)cmd->body_rates[2]);
    if (memcmp(m_out->d_hat, cmd->disturbance, sizeof m_out->d_hat) != 0)
        FAIL("[M2] %s: command.disturbance != memory.d_hat", who);
    if (cfg->disturbance_gain * RL(MC(_DT)) > RL(0.0)) {   /* else disabled: d stays 0 (D1) */
        const double tol = 4.0 * EPS_R;
        for (k = 0; k < 2; ++k) {
            const double box = fmin(-(double)cfg->axis[k].a_min, (double)cfg->axis[k].a_max);
            if (box >= 0.0 && !(fabs((double)m_out->d_hat[k]) <= box * (1.0 + tol)))
                FAIL("[M2] %s: |d_hat[x/y]| beyond the acceleration box\n"
                     "    |d_hat[%d]| = %.9g, box %.9g", who, k, fabs((double)m_out->d_hat[k]),
                     box);
        }
        {
            const double g = (double)cfg->g, fmin_ = (double)cfg->f_min,
                         fmax_ = (double)cfg->f_max, d = (double)m_out->d_hat[2];
            if (!(d >= g - fmax_ - tol * (fabs(g) + fabs(fmax_))
                  && d <= g - fmin_ + tol * (fabs(g) + fabs(fmin_))))
                FAIL("[M2] %s: d_hat[2] outside [g - f_max, g - f_min]\n"
                     "    d_hat[2] = %.9g, [%.9g, %.9g]", who, d, g - fmax_, g - fmin_);
        }
    }
    /* D1: the documented estimator */
    if (memcmp(cmd->disturbance, pl->d, sizeof pl->d) != 0)
        FAIL("[D1] %s: disturbance differs from the documented estimate\n"
             "    (%.9g, %.9g, %.9g), documented (%.9g, %.9g, %.9g)", who,
             (double)cmd->disturbance[0], (double)cmd->disturbance[1], (double)cmd->disturbance[2],
             (double)pl->d[0], (double)pl->d[1], (double)pl->d[2]);
    /* H1: health flags */
    if (((cmd->health & QMPC_HEALTH_AXIS_INFEASIBLE) != 0) != infeasible
        || ((cmd->health & QMPC_HEALTH_AXIS_MAX_ITER) != 0) != max_iter)
        FAIL("[H1] %s: AXIS_INFEASIBLE / AXIS_MAX_ITER flags differ from the axis statuses\n"
             "    health 0x%x, axis statuses %d %d %d", who, (unsigned)cmd->health,
             (int)cmd->axis[0].status, (int)cmd->axis[1].status, (int)cmd->axis[2].status);
    if (((cmd->health & QMPC_HEALTH_DISTURBANCE_SATURATED) != 0) != pl->d_at_bound)
        FAIL("[H1] %s: DISTURBANCE_SATURATED flag differs from the estimate\n"
             "    health 0x%x, at a bound %d", who, (unsigned)cmd->health, pl->d_at_bound);
    if ((cmd->health & QMPC_HEALTH_THRUST_SATURATED) != 0 && cmd->thrust != cfg->f_min
        && cmd->thrust != cfg->f_max)
        FAIL("[H1] %s: THRUST_SATURATED with thrust %.9g inside (f_min, f_max)", who,
             (double)cmd->thrust);
    if ((cmd->health & QMPC_HEALTH_RATES_SATURATED) != 0
        && !(hypot((double)cmd->body_rates[0], (double)cmd->body_rates[1])
             >= (double)cfg->omega_max * (1.0 - 8.0 * EPS_R) - 4.0 * TINY_R))
        FAIL("[H1] %s: RATES_SATURATED with rates (%.9g, %.9g, %.9g) inside omega_max %.9g", who,
             (double)cmd->body_rates[0], (double)cmd->body_rates[1], (double)cmd->body_rates[2],
             (double)cfg->omega_max);
    if (!path_mode && (cmd->health & QMPC_HEALTH_PROGRESS_JUMP) != 0)
        FAIL("[H1] %s: PROGRESS_JUMP in the target step", who);
    if (((cmd->health & QMPC_HEALTH_RECOVERING) != 0)
        != (path_mode && cmd->vtp.mode == QMPC_GUIDANCE_RECOVERING))
        FAIL("[H1] %s: RECOVERING flag 0x%x with guidance mode %d", who, (unsigned)cmd->health,
             cmd->vtp.mode);
    /* K1: tracking back-off (docs/flight.md "Tracking failure") */
    if (((cmd->health & QMPC_HEALTH_TRACKING_LOST) != 0) != pl->lost)
        FAIL("[K1] %s: TRACKING_LOST flag 0x%x, documented %d\n"
             "    z_pred (%.9g, %.9g, %.9g), R e3 (%.9g, %.9g, %.9g), initialized %d", who,
             (unsigned)cmd->health, pl->lost, (double)m_in->z_pred[0], (double)m_in->z_pred[1],
             (double)m_in->z_pred[2], (double)st->R[0][2], (double)st->R[1][2],
             (double)st->R[2][2], (int)m_in->initialized);
    if (memcmp(&m_out->backoff, &pl->backoff, sizeof(real)) != 0)
        FAIL("[K1] %s: memory.backoff %.9g, documented %.9g (in %.9g, lost %d, initialized %d)",
             who, (double)m_out->backoff, (double)pl->backoff, (double)m_in->backoff, pl->lost,
             (int)m_in->initialized);
    /* K2: the next step's predicted thrust axis, R e3 + z' dt + z'' dt^2 / 2 with the held
     * rates (z' = R (w x e3), z'' = R (w x (w x e3))), normalised; within rounding, where its
     * norm is representable in this precision */
    {
        const double dt = (double)RL(MC(_DT)), w1 = (double)cmd->body_rates[0],
                     w2 = (double)cmd->body_rates[1], w3 = (double)cmd->body_rates[2];
        double z[3], mag[3], nz = 0.0, top = 0.0;
        for (k = 0; k < 3; ++k) {
            const double r0 = (double)st->R[k][0], r1 = (double)st->R[k][1],
                         r2 = (double)st->R[k][2];
            const double z1 = r0 * w2 - r1 * w1;
            const double z2 = r0 * w1 * w3 + r1 * w2 * w3 - r2 * (w1 * w1 + w2 * w2);
            z[k] = r2 + z1 * dt + z2 * dt * dt / 2.0;
            mag[k] = fabs(r2) + (fabs(r0 * w2) + fabs(r1 * w1)) * dt
                     + (fabs(r0 * w1 * w3) + fabs(r1 * w2 * w3) + fabs(r2) * (w1 * w1 + w2 * w2))
                           * dt * dt / 2.0;
            nz += z[k] * z[k];
            top = fmax(top, mag[k]);
        }
        nz = sqrt(nz);
        for (k = 0; k < 3; ++k) {
            if (!isfinite(m_out->z_pred[k]))
                FAIL("[K2] %s: memory.z_pred[%d] = %g", who, k, (double)m_out->z_pred[k]);
        }
        if (nz >= 1e-10 && nz <= 1e10 && top <= 1e10) {
            for (k = 0; k < 3; ++k) {
                const double want = z[k] / nz;
                if (!(fabs((double)m_out->z_pred[k] - want) <= 32.0 * EPS_R * top / nz + 1e-300))
                    FAIL("[K2] %s: memory.z_pred[%d] %.9g, documented %.9g (norm %.9g)", who, k,
                         (double)m_out->z_pred[k], want, nz);
            }
        }
    }
    /* the speed plan: in (0, cruise] in path mode and flagged when below cruise; cruise in
     * target mode */
    if (!path_mode && memcmp(&cmd->speed_limit, &cfg->cruise_speed, sizeof(real)) != 0)
        FAIL("[H1] %s: target mode speed_limit %g, cruise %g", who, (double)cmd->speed_limit,
             (double)cfg->cruise_speed);
    if (path_mode && cfg->cruise_speed > 0
        && !(isfinite((double)cmd->speed_limit) && cmd->speed_limit > 0
             && cmd->speed_limit <= cfg->cruise_speed))
        FAIL("[H1] %s: speed_limit %g outside (0, cruise %g]", who, (double)cmd->speed_limit,
             (double)cfg->cruise_speed);
    if (((cmd->health & QMPC_HEALTH_SPEED_LIMITED) != 0)
        != (path_mode && cmd->speed_limit < cfg->cruise_speed))
        FAIL("[H1] %s: SPEED_LIMITED flag 0x%x with speed_limit %g, cruise %g", who,
             (unsigned)cmd->health, (double)cmd->speed_limit, (double)cfg->cruise_speed);
    /* L1: the boxes this step solved with */
    for (k = 0; k < 3; ++k) d_zero = d_zero && pl->d[k] == 0;
    for (k = 0; k < 3; ++k) {
        const TY(_axis_limits_t) *l = &cmd->limits[k], *c = &cfg->axis[k];
        const real jb = c->j_max * pl->backoff;
        if (memcmp(&l->p_min, &c->p_min, sizeof(real)) != 0
            || memcmp(&l->p_max, &c->p_max, sizeof(real)) != 0)
            FAIL("[L1] %s: limits[%d] position box differs from the config", who, k);
        if (memcmp(&l->j_max, &jb, sizeof(real)) != 0)
            FAIL("[L1] %s: limits[%d].j_max %.9g, documented backoff %.9g x j_max %.9g", who, k,
                 (double)l->j_max, (double)pl->backoff, (double)c->j_max);
        if (!(l->v_max >= 0 && l->v_max <= c->v_max))
            FAIL("[L1] %s: limits[%d].v_max %.9g outside [0, %.9g]", who, k, (double)l->v_max,
                 (double)c->v_max);
        if (d_zero && !(l->a_min == c->a_min && l->a_max == c->a_max))
            FAIL("[L1] %s: limits[%d] a [%.9g, %.9g] with d = 0, config [%.9g, %.9g]", who, k,
                 (double)l->a_min, (double)l->a_max, (double)c->a_min, (double)c->a_max);
        if (!(cfg->cruise_speed > 0) && v_t[0] == 0 && v_t[1] == 0 && v_t[2] == 0
            && l->v_max != c->v_max)
            FAIL("[L1] %s: limits[%d].v_max %.9g with cruise off, config %.9g", who, k,
                 (double)l->v_max, (double)c->v_max);
    }
    /* F4: the plans are direct solves of the documented problem */
    ID(_shape)(cfg, pl, cmd->vtp.vtp, v_t, a_t, path_mode ? cmd->speed_limit : cfg->cruise_speed,
               target);
    /* L2: the direction-aware speed bounds (docs/flight.md §2 step 6): toward the VTP (path
     * mode) or the shaped target (target mode), with the speed s of the step (path: the speed
     * plan's command.speed_limit, target: cruise_speed), v_k = (1 + margin) s |d_k| / |d|, at
     * least speed_floor v_max and the axis speed |v0_k| the plan starts at, at most v_max; none
     * when s is 0 or |d| < 1e-6; target mode: each also admits min((1 + margin) |v_t|, v_max) */
    {
        const real s = path_mode ? cmd->speed_limit : cfg->cruise_speed;
        const real *toward = path_mode ? cmd->vtp.vtp : target;
        real dd[3], nn2 = RL(0.0), nn;
        for (k = 0; k < 3; ++k) {
            dd[k] = toward[k] - pl->p0[k];
            nn2 += dd[k] * dd[k];
        }
        nn = (real)sqrt((double)nn2);
        for (k = 0; k < 3; ++k) {
            const real vmax = cfg->axis[k].v_max;
            real want = vmax;
            if (s > RL(0.0) && !(nn < RL(1e-6))) {
                const real v0a = (real)fabs((double)pl->v0[k]);
                want = (RL(1.0) + cfg->speed_margin) * s * ((real)fabs((double)dd[k]) / nn);
                if (want < cfg->speed_floor * vmax) want = cfg->speed_floor * vmax;
                if (want < v0a) want = v0a;
                if (want > vmax) want = vmax;
            }
            if (!path_mode) {
                real vf = (RL(1.0) + cfg->speed_margin) * (real)fabs((double)v_t[k]);
                if (vf > vmax) vf = vmax;
                if (vf > want) want = vf;
            }
            if (!(fabs((double)cmd->limits[k].v_max - (double)want)
                  <= 8.0 * EPS_R * fabs((double)want) + 4.0 * TINY_R))
                FAIL("[L2] %s: limits[%d].v_max %.9g, documented %.9g\n"
                     "    speed %.9g, |d_k| / |d| = %.9g / %.9g, |v0_k| %.9g, v_max %.9g, "
                     "floor %.9g", who, k, (double)cmd->limits[k].v_max, (double)want, (double)s,
                     fabs((double)dd[k]), (double)nn, fabs((double)pl->v0[k]), (double)vmax,
                     (double)cfg->speed_floor);
        }
    }
    for (k = 0; k < 3; ++k) {
        TY(_axis_result_t) direct;
        const TY(_axis_result_t) *ax = &cmd->axis[k];
        real x0[3];
        qmpc_status_t s;
        x0[0] = pl->p0[k];
        x0[1] = pl->v0[k];
        x0[2] = pl->a0[k];
        if (memcmp(cmd->initial[k], x0, sizeof x0) != 0
            || memcmp(&cmd->axis_target[k], &target[k], sizeof(real)) != 0)
            FAIL("[F4] %s: reported initial state / axis target differ from the documented ones\n"
                 "    axis %d: (%.9g, %.9g, %.9g) -> %.9g, documented (%.9g, %.9g, %.9g) -> %.9g",
                 who, k, (double)cmd->initial[k][0], (double)cmd->initial[k][1],
                 (double)cmd->initial[k][2], (double)cmd->axis_target[k], (double)x0[0],
                 (double)x0[1], (double)x0[2], (double)target[k]);
        /* the same warm solve from the memory's warm start (empty when not initialized): bit
         * for bit, and it leaves the memory's new warm start; a direct cold solve agrees
         * within the solver tolerances only (the same QP, another path to it), so against it
         * the status may only be better (as fuzz_axis P12) */
        {
            TY(_axis_result_t) cold;
            TY(_axis_warm_t) w = m_in->warm[k];
            qmpc_status_t sc;
            if (!m_in->initialized) memset(&w, 0, sizeof w);   /* as the step: all zero */
            memset(&cold, 0, sizeof cold);
            sc = FN(_axis_solve)(x0, target[k], &cmd->limits[k], &cold);
            memset(&direct, 0, sizeof direct);
            s = FN(_axis_solve_warm)(x0, target[k], &cmd->limits[k], &w, &direct);
            if ((int)s > (int)sc || sc == QMPC_INVALID_INPUT)
                FAIL("[F4] %s: axis %d warm status %d worse than the cold solve's %d", who, k,
                     (int)s, (int)sc);
            if (!ID(_same_warm)(&w, &m_out->warm[k]))
                FAIL("[F4] %s: memory.warm[%d] is not the warm start the solve left", who, k);
        }
        if (s != ax->status || memcmp(direct.jerk, ax->jerk, sizeof direct.jerk) != 0
            || memcmp(direct.position, ax->position, sizeof direct.position) != 0
            || memcmp(direct.velocity, ax->velocity, sizeof direct.velocity) != 0
            || memcmp(direct.acceleration, ax->acceleration, sizeof direct.acceleration) != 0
            || direct.iterations != ax->iterations)
            FAIL("[F4] %s: a plan differs from a direct axis solve\n"
                 "    axis %d from (%.9g, %.9g, %.9g) to %.9g (status %d / %d, jerk0 %.9g / %.9g)",
                 who, k, (double)x0[0], (double)x0[1], (double)x0[2], (double)target[k],
                 (int)ax->status, (int)s, (double)ax->jerk[0], (double)direct.jerk[0]);
    }
    /* Y1: the yaw reference */
    {
        const double tol = 16.0 * EPS_R * 4.0 * PI_D;
        const real held_start = (st->R[0][0] == 0 && st->R[1][0] == 0)
                                    ? RL(0.0) : (real)atan2((double)st->R[1][0],
                                                            (double)st->R[0][0]);
        double want;
        int held = 1;
        if (yaw != NULL) {
            want = (double)*yaw;
            held = 0;
        } else {
            const real held_uninit = (st->R[0][0] == 0 && st->R[1][0] == 0)
                                         ? RL(0.0) : (real)atan2((double)st->R[1][0],
                                                                 (double)st->R[0][0]);
            want = m_in->initialized ? (double)ID(_wrap)(m_in->yaw_goal) : (double)held_uninit;
            if (cfg->yaw_mode == 1) {
                const real dx = cmd->vtp.vtp[0] - pl->p0[0], dy = cmd->vtp.vtp[1] - pl->p0[1];
                const real dist = (real)sqrt((double)(dx * dx + dy * dy));
                if (dist >= cfg->yaw_min_distance && dist > RL(1e-3)) {
                    want = atan2((double)dy, (double)dx);
                    held = 0;
                }
            }
        }
        if (held && m_in->initialized) {
            const real w = ID(_wrap)(m_in->yaw_goal);
            if (memcmp(&m_out->yaw_goal, &w, sizeof(real)) != 0)
                FAIL("[Y1] %s: yaw_goal is not the held memory.yaw_goal (wrapped)\n"
                     "    %.17g, held %.17g", who, (double)m_out->yaw_goal,
                     (double)m_in->yaw_goal);
        } else if (!(fabs(remainder((double)m_out->yaw_goal - want, 2.0 * PI_D)) <= tol)) {
            FAIL("[Y1] %s: yaw_goal differs from the documented request\n"
                 "    %.17g, expected %.17g (mod 2 pi; %s)", who, (double)m_out->yaw_goal, want,
                 yaw != NULL ? "override" : held ? "held" : "toward the VTP/target");
        }
        if (m_in->initialized) {
            const real w = ID(_wrap)(m_in->yaw_ref);
            if (memcmp(&cmd->yaw_ref, &w, sizeof(real)) != 0)
                FAIL("[Y1] %s: yaw_ref is not memory.yaw_ref (wrapped)\n"
                     "    %.17g, memory %.17g", who, (double)cmd->yaw_ref, (double)m_in->yaw_ref);
        } else if (!(fabs(remainder((double)cmd->yaw_ref - (double)held_start, 2.0 * PI_D))
                     <= tol)) {
            FAIL("[Y1] %s: yaw_ref after a reset is not the measured yaw\n"
                 "    %.17g, measured %.17g", who, (double)cmd->yaw_ref, (double)held_start);
        }
    }
}

/* The memory a step gets (R1 for a reset). */
static void ID(_memory_input)(const mem_in_t *mi, const ID(_mem_t) *chain, ID(_mem_t) *m)
{
    int i;
    switch (mi->mode) {
    case MEM_RESET:
        memset(m, 0xA5, sizeof *m);
        TY(_flight_memory_reset)(m);
        for (i = 0; i < MEM_NREAL; ++i) {
            const real x = *ID(_mem_field)(m, i);
            if (!(x == 0 && !signbit(x)))
                FAIL("[R1] %s: flight_memory_reset left field %d = %g", WHO, i, (double)x);
        }
        for (i = 0; i < MEM_NNEW; ++i) {
            const real x = *ID(_mem_new_field)(m, i);
            if (!(x == 0 && !signbit(x)))
                FAIL("[R1] %s: flight_memory_reset left %s = %g", WHO,
                     i < 3 ? "z_pred[k]" : "backoff", (double)x);
        }
        if (m->initialized != 0) FAIL("[R1] %s: flight_memory_reset left initialized %d", WHO,
                                      (int)m->initialized);
        for (i = 0; i < 3; ++i) {
            if (m->warm[i].tag != 0 || m->warm[i].phase != 0 || m->warm[i].n_active != 0)
                FAIL("[R1] %s: flight_memory_reset left warm[%d] tag %u phase %d count %d", WHO,
                     i, m->warm[i].tag, (int)m->warm[i].phase, (int)m->warm[i].n_active);
        }
        break;
    case MEM_FUZZ:
        memset(m, 0, sizeof *m);
        for (i = 0; i < MEM_NREAL; ++i) *ID(_mem_field)(m, i) = (real)mi->f[i];
        for (i = 0; i < MEM_NNEW; ++i) *ID(_mem_new_field)(m, i) = (real)mi->fnew[i];
        m->initialized = mi->initialized;
        for (i = 0; i < 3; ++i) m->warm[i] = chain->warm[i];   /* stale: never a refusal */
        break;
    case MEM_WARM:
        *m = *chain;
        for (i = 0; i < 3; ++i) {
            TY(_axis_warm_t) *w = &m->warm[i];
            const uint8_t *raw = mi->warm_raw[i];
            size_t b;
            if (!(mi->warm_axes >> i & 1)) continue;
            switch (mi->warm_mode) {
            case WARM_RAW:
                for (b = 0; b < sizeof *w; ++b) ((uint8_t *)w)[b] = raw[b % WARM_RAW_BYTES];
                break;
            case WARM_TAG_IDS:              /* the chain's tag (if any) with fuzzed contents */
                w->phase = (signed char)(raw[0] % 4);
                w->n_active = raw[1] % 16 == 15 ? raw[2] : (unsigned char)(raw[1] % 16);
                for (b = 0; b < sizeof w->active / sizeof w->active[0]; ++b)
                    w->active[b] = (short)((int)raw[3 + b % (WARM_RAW_BYTES - 3)]
                                           % (8 * MC(_N) + 8) - 4);   /* ids 0..8N-1, some out */
                break;
            case WARM_OTHER_AXIS: *w = chain->warm[(i + 1) % 3]; break;
            default: FN(_axis_warm_reset)(w); break;
            }
        }
        break;
    case MEM_CORRUPT:
        *m = *chain;
        if (mi->new_field != 0) {
            *ID(_mem_new_field)(m, mi->new_field - 1) = (real)mi->new_value;
        } else if (mi->field == MEM_NREAL) {
            m->initialized = mi->init_value;
        } else {
            *ID(_mem_field)(m, mi->field) = (real)mi->value;
        }
        break;
    default:
        *m = *chain;
        break;
    }
}

/* The path step of one step: F0-F2, M1-M6, F4, F7, H1 (progress jump). */
static void ID(_path_step)(const case_t *c, int i, const ID(_cfg_t) *cfg, int cfg_ok,
                           int cfg_moderate, const TY(_path_t) *pp, ID(_gd_t) *g,
                           ID(_mem_t) *chain, const ID(_st_t) *st, int state_ok, int state_moderate)
{
    static const char who[] = WHO " path step";
    ID(_mem_t) m, mf, m2;
    ID(_gd_t) gf, g2, gu0;
    ID(_cmd_t) cmd, cmd2;
    ID(_plan_t) pl;
    TY(_vtp_t) out0;
    real yv;
    const real *yp = NULL;
    qmpc_status_t fs, fs2;
    int mem_ok, yaw_ok, urc0 = -1;
    qmpc_error_t expect = QMPC_OK;
    ID(_memory_input)(&c->mem[i], chain, &m);
    if (c->yaw[i].set) {
        yv = (real)c->yaw[i].v;
        yp = &yv;
    }
    ID(_cur_mem) = m;
    ID(_cur_target_step) = 0;
    ID(_cur_yaw_set) = yp != NULL;
    ID(_cur_yaw) = yp != NULL ? *yp : RL(0.0);
    mem_ok = ID(_mem_valid)(&m);
    yaw_ok = yp == NULL || ID(_yaw_valid)(*yp);
    memset(&pl, 0, sizeof pl);
    memset(&out0, 0, sizeof out0);
    gu0 = *g;
    if (!state_ok) {
        expect = QMPC_ERR_STATE;
    } else if (ID(_cur_att) == 0) {
        expect = QMPC_ERR_ATTITUDE;
    } else if (!mem_ok) {
        expect = QMPC_ERR_MEMORY;
    } else if (!yaw_ok) {
        expect = QMPC_ERR_YAW;
    } else {
        ID(_begin)(cfg, &m, st, -1, &pl);
        urc0 = TY(_guidance_update)(&gu0, pp, pl.p0, cfg->lookahead, &out0);
        if (!known_code(urc0)) FAIL("[G2] %s: update at p0 returned unknown code %d", who, urc0);
        expect = (qmpc_error_t)urc0;
    }
    /* the step, and again from copies into a command with other bytes (M5) */
    mf = m;
    gf = *g;
    memset(&cmd, 0xFF, sizeof cmd);          /* all-ones bytes: NaN reals */
    fs = FN(_flight_step)(&mf, &gf, pp, cfg, st, yp, &cmd);
    if (M5_STEP(c, i)) {
        m2 = m;
        g2 = *g;
        memset(&cmd2, 0x00, sizeof cmd2);
        fs2 = FN(_flight_step)(&m2, &g2, pp, cfg, st, yp, &cmd2);
        if (fs2 != fs || !ID(_same_command)(&cmd, &cmd2))
            FAIL("[M5] %s: not deterministic: status or command differ\n    status %d / %d", who,
                 (int)fs, (int)fs2);
        if (!ID(_same_memory)(&mf, &m2) || !ID(_same_guidance)(&gf, &g2))
            FAIL("[M5] %s: not deterministic: memory or guidance differ between two runs", who);
    }
    ID(_check_any)(who, cfg, &cmd, fs);
    if (fs == QMPC_INVALID_INPUT) {          /* M1 */
        if (memcmp(&mf, &m, sizeof m) != 0)
            FAIL("[M1] %s: INVALID_INPUT (error %d) but the memory changed", who, (int)cmd.error);
        if (memcmp(&gf, g, sizeof gf) != 0)
            FAIL("[M1] %s: INVALID_INPUT (error %d) but the guidance state changed", who,
                 (int)cmd.error);
    }
    if (!cfg_ok) {                           /* F0: finite is all that is promised */
        if (fs != QMPC_INVALID_INPUT && (mf.initialized != 1 || !ID(_mem_finite)(&mf)))
            FAIL("[F0] %s: unchecked config: success with a non-finite memory (initialized %d)",
                 who, (int)mf.initialized);
        *g = gf;
        *chain = mf;
        return;
    }
    if (state_ok && ID(_cur_att) < 0 && fs == QMPC_INVALID_INPUT
        && cmd.error == QMPC_ERR_ATTITUDE) {  /* A1: at the tolerance, within rounding */
        return;
    }
    /* M4 */
    if (expect != QMPC_OK) {
        if (fs != QMPC_INVALID_INPUT || cmd.error != expect)
            FAIL("[M4] %s: the error does not name the bad input\n"
                 "    expected INVALID_INPUT with error %d (%s), got status %d error %d (%s) "
                 "(state ok %d, memory ok %d, yaw ok %d)", who, (int)expect,
                 qmpc_error_name((int)expect), (int)fs, (int)cmd.error,
                 qmpc_error_name((int)cmd.error), state_ok, mem_ok, yaw_ok);
    } else if (fs == QMPC_INVALID_INPUT) {
        if (cmd.error != QMPC_ERR_OVERFLOW)
            FAIL("[M4] %s: refused a valid step with an error other than OVERFLOW\n"
                 "    error %d (%s)", who, (int)cmd.error, qmpc_error_name((int)cmd.error));
        if (cfg_moderate && state_moderate && ID(_mem_moderate)(&m) && !ID(_beyond_range)(&cmd))
            FAIL("[F7] %s: moderate valid step gave INVALID_INPUT (OVERFLOW)", who);
    }
#ifdef QMPC_FUZZ_STATS
    STAT(g_stat_outcome[0][fs == QMPC_INVALID_INPUT ? (int)cmd.error : QMPC_ERROR_COUNT]);
    STAT(g_stat_mem[c->mem[i].mode]);
    if (fs != QMPC_INVALID_INPUT) {
        int b;
        STAT(g_stat_mem_ok[c->mem[i].mode]);
        STAT(g_stat_yaw[yp != NULL]);
        for (b = 0; b < 10; ++b) {
            if (cmd.health & (1u << b)) STAT(g_stat_health[b]);
        }
    }
#endif
    if (fs != QMPC_INVALID_INPUT) {
        static const real zero3[3] = {0, 0, 0};
        real moved2 = RL(0.0);
        int jump, k;
        if (expect != QMPC_OK) FAIL("[M4] %s: success although error %d was due", who, (int)expect);
        if (!ID(_same_guidance)(&gf, &gu0))
            FAIL("[F4] %s: guidance state differs from a direct update() at p0", who);
        if (!ID(_same_vtp)(&cmd.vtp, &out0))
            FAIL("[F4] %s: VTP differs from a direct update() at p0", who);
        if (pl.lost_edge)
            ID(_begin)(cfg, &m, st, (cmd.health & QMPC_HEALTH_TRACKING_LOST) != 0, &pl);
        ID(_check_success)(who, cfg, st, &m, &mf, &cmd, fs, &pl, zero3, zero3, 1, yp);
        for (k = 0; k < 3; ++k) {
            const real dk = pl.p0[k] - g->last_pos[k];
            moved2 += dk * dk;
        }
        jump = gu0.progress - g->progress > (real)sqrt((double)moved2) + cfg->lookahead
               || out0.jump != MC(_GUIDANCE_JUMP_NONE);
        if (((cmd.health & QMPC_HEALTH_PROGRESS_JUMP) != 0) != jump)
            FAIL("[H1] %s: PROGRESS_JUMP flag differs from the documented rule\n"
                 "    health 0x%x, progress %.9g -> %.9g (moved %.9g, L %.9g)", who,
                 (unsigned)cmd.health, (double)g->progress, (double)gu0.progress,
                 sqrt((double)moved2), (double)cfg->lookahead);
    }
    *g = gf;
    *chain = mf;
}

/* The target step of one step: T1-T3. */
static void ID(_target_step)(const case_t *c, int i, const ID(_cfg_t) *cfg, int cfg_ok,
                             int cfg_moderate, ID(_mem_t) *chain, const ID(_st_t) *st,
                             int state_ok, int state_moderate)
{
    static const char who[] = WHO " target step";
    const motion_in_t *mo = &c->motion[i];
    TY(_flight_target_t) tgt;
    ID(_mem_t) m, mf, m2;
    ID(_cmd_t) cmd, cmd2;
    ID(_plan_t) pl;
    qmpc_status_t fs, fs2;
    qmpc_error_t expect = QMPC_OK;
    int k, mem_ok, moderate;
    memset(&tgt, 0, sizeof tgt);
    for (k = 0; k < 3; ++k) {
        tgt.p[k] = (real)c->target[i][k];
        tgt.v[k] = (real)mo->v[k];
        tgt.a[k] = (real)mo->a[k];
    }
    tgt.use_yaw = mo->use_yaw;
    tgt.yaw = (real)mo->yaw;
    ID(_memory_input)(&c->mem[i], chain, &m);
    ID(_cur_mem) = m;
    ID(_cur_tgt) = tgt;
    ID(_cur_target_step) = 1;
    ID(_cur_yaw_set) = 0;
    mem_ok = ID(_mem_valid)(&m);
    memset(&pl, 0, sizeof pl);
    if (!state_ok) {
        expect = QMPC_ERR_STATE;
    } else if (ID(_cur_att) == 0) {
        expect = QMPC_ERR_ATTITUDE;
    } else if (!mem_ok) {
        expect = QMPC_ERR_MEMORY;
    } else if (!ID(_in_range)(st->p)) {
        expect = QMPC_ERR_POSITION;
    } else if (!ID(_in_range)(tgt.p)) {
        expect = QMPC_ERR_TARGET;
    } else if (!(ID(_in_range)(tgt.v) && ID(_in_range)(tgt.a))) {
        expect = QMPC_ERR_TARGET_MOTION;
    } else if (tgt.use_yaw && !ID(_yaw_valid)(tgt.yaw)) {
        expect = QMPC_ERR_YAW;
    } else {
        ID(_begin)(cfg, &m, st, -1, &pl);
        if (!ID(_in_range)(pl.p0)) expect = QMPC_ERR_POSITION;
    }
    moderate = cfg_moderate && state_moderate && ID(_mem_moderate)(&m);
    for (k = 0; k < 3; ++k) {
        moderate = moderate && MODERATE(tgt.p[k], 1e5) && MODERATE(tgt.v[k], 1e4)
                   && MODERATE(tgt.a[k], 1e4);
    }
    mf = m;
    memset(&cmd, 0xFF, sizeof cmd);
    fs = FN(_flight_step_to_target)(&mf, cfg, st, &tgt, &cmd);
    if (M5_STEP(c, i)) {
        m2 = m;
        memset(&cmd2, 0x00, sizeof cmd2);
        fs2 = FN(_flight_step_to_target)(&m2, cfg, st, &tgt, &cmd2);
        if (fs2 != fs || !ID(_same_command)(&cmd, &cmd2) || !ID(_same_memory)(&mf, &m2))
            FAIL("[M5] %s: not deterministic: status, command or memory differ\n"
                 "    status %d / %d", who, (int)fs, (int)fs2);
    }
    ID(_check_any)(who, cfg, &cmd, fs);
    if (fs == QMPC_INVALID_INPUT && memcmp(&mf, &m, sizeof m) != 0)
        FAIL("[M1] %s: INVALID_INPUT (error %d) but the memory changed", who, (int)cmd.error);
    if (!cfg_ok) {
        if (fs != QMPC_INVALID_INPUT && (mf.initialized != 1 || !ID(_mem_finite)(&mf)))
            FAIL("[F0] %s: unchecked config: success with a non-finite memory (initialized %d)",
                 who, (int)mf.initialized);
        *chain = mf;
        return;
    }
    if (state_ok && ID(_cur_att) < 0 && fs == QMPC_INVALID_INPUT
        && cmd.error == QMPC_ERR_ATTITUDE) {  /* A1: at the tolerance, within rounding */
        return;
    }
    if (expect != QMPC_OK) {
        if (fs != QMPC_INVALID_INPUT || cmd.error != expect)
            FAIL("[M4] %s: the error does not name the bad input\n    expected INVALID_INPUT with "
                 "error %d (%s), got status %d error %d (%s)",
                 who, (int)expect, qmpc_error_name((int)expect), (int)fs, (int)cmd.error,
                 qmpc_error_name((int)cmd.error));
    } else if (fs == QMPC_INVALID_INPUT) {
        if (cmd.error != QMPC_ERR_OVERFLOW)
            FAIL("[M4] %s: refused a valid step with an error other than OVERFLOW\n"
                 "    error %d (%s)", who, (int)cmd.error, qmpc_error_name((int)cmd.error));
        if (moderate && !ID(_beyond_range)(&cmd))   /* F7 */
            FAIL("[F7] %s: moderate valid step gave INVALID_INPUT (OVERFLOW)", who);
    }
#ifdef QMPC_FUZZ_STATS
    STAT(g_stat_outcome[1][fs == QMPC_INVALID_INPUT ? (int)cmd.error : QMPC_ERROR_COUNT]);
#endif
    if (fs != QMPC_INVALID_INPUT) {
        double d2 = 0.0;
        if (expect != QMPC_OK) FAIL("[M4] %s: success although error %d was due", who, (int)expect);
        for (k = 0; k < 3; ++k) {
            const double dk = (double)tgt.p[k] - (double)st->p[k];
            d2 += dk * dk;
            if (memcmp(&cmd.vtp.vtp[k], &tgt.p[k], sizeof(real)) != 0
                || memcmp(&cmd.vtp.nearest[k], &tgt.p[k], sizeof(real)) != 0)
                FAIL("[T3] %s: vtp[%d] / nearest[%d] != target p", who, k, k);
        }
        if (cmd.vtp.mode != QMPC_GUIDANCE_TARGET || cmd.vtp.progress != 0
            || !(fabs((double)cmd.vtp.cross_track - sqrt(d2))
                 <= 8.0 * EPS_R * sqrt(d2) + 2.0 * sqrt(TINY_R)))   /* squares underflow */
            FAIL("[T3] %s: target VTP mode / progress / cross-track\n"
                 "    mode %d progress %g cross-track %.9g, distance %.9g", who, cmd.vtp.mode,
                 (double)cmd.vtp.progress, (double)cmd.vtp.cross_track, sqrt(d2));
        if (pl.lost_edge)
            ID(_begin)(cfg, &m, st, (cmd.health & QMPC_HEALTH_TRACKING_LOST) != 0, &pl);
        ID(_check_success)(who, cfg, st, &m, &mf, &cmd, fs, &pl, tgt.v, tgt.a, 0,
                           tgt.use_yaw ? &tgt.yaw : NULL);
    }
    *chain = mf;
}

/* F5: NULL arguments */
static void ID(_nulls)(const ID(_cfg_t) *cfg, const TY(_path_t) *path, ID(_gd_t) *g)
{
    ID(_st_t) st;
    ID(_cmd_t) cmd;
    ID(_mem_t) m, mb;
    ID(_gd_t) gb;
    ID(_cfg_t) dc;
    TY(_flight_target_t) tgt;
    TY(_vtp_t) out;
    TY(_vehicle_t) veh;
    real pos0[3] = {0, 0, 0};
    memset(&st, 0, sizeof st);
    st.R[0][0] = st.R[1][1] = st.R[2][2] = RL(1.0);
    memset(&tgt, 0, sizeof tgt);
    memset(&veh, 0, sizeof veh);
    TY(_flight_memory_reset)(&m);
    TY(_flight_memory_reset)(NULL);
    mb = m;
    gb = *g;
    if (TY(_path_check)(NULL) != QMPC_ERR_NULL) FAIL("[F5] %s: path_check(NULL)", WHO);
    if (TY(_flight_config_check)(NULL) != QMPC_ERR_NULL) FAIL("[F5] %s: flight_config_check(NULL)",
                                                              WHO);
    if (FN(_flight_config_default)(NULL, &dc) != QMPC_ERR_NULL
        || FN(_flight_config_default)(&veh, NULL) != QMPC_ERR_NULL)
        FAIL("[F5] %s: flight_config_default accepted NULL", WHO);
    if (TY(_guidance_init)(NULL, path, pos0) != QMPC_ERR_NULL
        || TY(_guidance_init)(g, NULL, pos0) != QMPC_ERR_NULL
        || TY(_guidance_update)(g, path, NULL, cfg->lookahead, &out) != QMPC_ERR_NULL
        || TY(_guidance_update)(g, path, pos0, cfg->lookahead, NULL) != QMPC_ERR_NULL)
        FAIL("[F5] %s: guidance accepted a NULL argument", WHO);
#define NULL_STEP(call, cfgp)                                                                \
    do {                                                                                     \
        memset(&cmd, 0xFF, sizeof cmd);                                                      \
        if ((call) != QMPC_INVALID_INPUT || cmd.error != QMPC_ERR_NULL                       \
            || memcmp(&m, &mb, sizeof m) != 0 || memcmp(g, &gb, sizeof gb) != 0)             \
            FAIL("[F5] %s: %s accepted a NULL argument or changed the memory/guidance", WHO,  \
                 #call);                                                                    \
        ID(_check_any)(WHO " NULL argument", cfgp, &cmd, QMPC_INVALID_INPUT);                \
    } while (0)
    NULL_STEP(FN(_flight_step)(NULL, g, path, cfg, &st, NULL, &cmd), cfg);
    NULL_STEP(FN(_flight_step)(&m, NULL, path, cfg, &st, NULL, &cmd), cfg);
    NULL_STEP(FN(_flight_step)(&m, g, NULL, cfg, &st, NULL, &cmd), cfg);
    NULL_STEP(FN(_flight_step)(&m, g, path, NULL, &st, NULL, &cmd), NULL);
    NULL_STEP(FN(_flight_step)(&m, g, path, cfg, NULL, NULL, &cmd), cfg);
    NULL_STEP(FN(_flight_step_to_target)(NULL, cfg, &st, &tgt, &cmd), cfg);
    NULL_STEP(FN(_flight_step_to_target)(&m, NULL, &st, &tgt, &cmd), NULL);
    NULL_STEP(FN(_flight_step_to_target)(&m, cfg, NULL, &tgt, &cmd), cfg);
    NULL_STEP(FN(_flight_step_to_target)(&m, cfg, &st, NULL, &cmd), cfg);
#undef NULL_STEP
    if (FN(_flight_step)(&m, g, path, cfg, &st, NULL, NULL) != QMPC_INVALID_INPUT
        || FN(_flight_step_to_target)(&m, cfg, &st, &tgt, NULL) != QMPC_INVALID_INPUT
        || memcmp(&m, &mb, sizeof m) != 0 || memcmp(g, &gb, sizeof gb) != 0)
        FAIL("[F5] %s: a step with a NULL command did not return INVALID_INPUT, or changed state",
             WHO);
}

static void ID(_run)(const case_t *c)
{
    TY(_path_t) path, path2, plain;
    ID(_cfg_t) cfg;
    ID(_gd_t) g;
    ID(_mem_t) mem, tmem;
    real pos0[3];
    int rc, i, k, chk, chk2, cfg_moderate, cfg_ok, prep_ok;
    qmpc_error_t cfg_err, rule;
    g_dump_instance = ID(_dump);
    g_step = -1;
    ID(_init_ref)();
    memset(&ID(_cur_tgt), 0, sizeof ID(_cur_tgt));
    TY(_flight_memory_reset)(&ID(_cur_mem));
    ID(_cur_yaw_set) = 0;
    ID(_cur_target_step) = 0;
    ID(_make_path)(&c->path, &path, ID(_pts));
    ID(_make_path)(&c->path2, &path2, ID(_pts2));
    plain = path;
    prep_ok = 0;
    if (c->prep != 0) {                      /* B1: prepare refuses by name and writes no arc */
        const int prc = TY(_path_prepare)(&path, ID(_arc), MAX_POINTS + 1);
        const int pchk0 = TY(_path_check)(&plain);
        if (!known_code(prc)) FAIL("[B1] %s: path_prepare returned unknown code %d", WHO, prc);
        if (prc != 0 && path.arc != NULL)
            FAIL("[B1] %s: path_prepare failed (%d) but set the table", WHO, prc);
        if (path.kind == QMPC_PATH_POLYLINE && pchk0 != 0 && prc != pchk0)
            FAIL("[B1] %s: prepare %d on a path the check refuses with %d", WHO, prc, pchk0);
        prep_ok = prc == 0;
        if (prep_ok && c->prep == 2 && path.count > 0) {   /* a point edited after prepare */
            const int at = c->prep_at % path.count;
            ID(_pts)[at][c->prep_bits % 3] += (real)((int)(c->prep_bits >> 8 & 0xFF) - 128) / 64;
        } else if (prep_ok && c->prep == 3) {                /* a table entry damaged */
            const int at = c->prep_at % (path.count + 1);
            if (sizeof(real) == 4) {
                float f;
                memcpy(&f, &c->prep_bits, 4);
                ID(_arc)[at] = (real)f;
            } else {
                double d = (double)(int32_t)c->prep_bits / 65536.0;
                ID(_arc)[at] = (real)d;
            }
        }
    }
    chk = TY(_path_check)(&path);
    chk2 = TY(_path_check)(&path2);
    if (!known_code(chk) || !known_code(chk2))
        FAIL("[G2] %s: path_check returned unknown code %d / %d", WHO, chk, chk2);
    if (strcmp(qmpc_error_name(chk), "unknown") == 0)
        FAIL("[G2] %s: qmpc_error_name(%d) is unknown", WHO, chk);
    if (chk == 0 && !used_fields_finite(&c->path))
        FAIL("[G1] %s: path with a NaN/Inf field accepted", WHO);
    if (chk == 0 && (c->path.kind < 1 || c->path.kind > 4))
        FAIL("[G1] %s: path kind %d accepted", WHO, c->path.kind);
    ID(_build_config)(c, &cfg);
    ID(_cur_cfg) = cfg;
    cfg_err = TY(_flight_config_check)(&cfg);
    cfg_ok = cfg_err == QMPC_OK;
    {   /* E1: path_check_lookahead: the check's code, else LOOKAHEAD, else the extent rule */
        const int pchk = TY(_path_check)(&plain);
        const int lrc = TY(_path_check_lookahead)(&plain, cfg.lookahead);
        const double L = (double)cfg.lookahead, top = (double)RL(MC(_GUIDANCE_MAX_COORD));
        const double eps = sizeof(real) == sizeof(float) ? (double)FLT_EPSILON : DBL_EPSILON;
        if (!known_code(lrc)) FAIL("[E1] %s: path_check_lookahead returned unknown code %d", WHO, lrc);
        if (pchk != 0 && lrc != pchk)
            FAIL("[E1] %s: path_check_lookahead %d on a path the check refuses with %d", WHO, lrc,
                 pchk);
        if (pchk == 0 && !(isfinite(L) && L >= (double)RL(MC(_GUIDANCE_MIN_SIZE)) && L <= top)
            && lrc != QMPC_ERR_LOOKAHEAD)
            FAIL("[E1] %s: path_check_lookahead %d with L = %g", WHO, lrc, L);
        if (pchk == 0 && (lrc == QMPC_OK || lrc == QMPC_ERR_PATH_EXTENT)) {
            const double ext = ID(_extent_model)(&plain);
            const double band = 16.0 * eps * (ext + L + top);
            if (lrc == QMPC_OK && ext + L > top + band)
                FAIL("[E1] %s: path reaching %.9g m (+ L %.9g) accepted (range %g)", WHO, ext, L,
                     top);
            if (lrc == QMPC_ERR_PATH_EXTENT && ext + L < top - band)
                FAIL("[E1] %s: path reaching %.9g m (+ L %.9g) refused (range %g)", WHO, ext, L,
                     top);
        }
        if (pchk == 0 && path.kind != QMPC_PATH_POLYLINE) {   /* pad 0: the check itself */
            const double ext = ID(_extent_model)(&plain);
            if (ext > top + 16.0 * eps * (ext + top))
                FAIL("[E1] %s: path_check accepted a path reaching %.9g m", WHO, ext);
        }
    }
    ID(_cur_cfg_ok) = cfg_ok;
    STAT(g_stat_cfg[cfg_ok]);
    STAT(g_stat_cfg_err[cfg_err]);
    rule = ID(_config_rule)(&cfg);
    if (rule != cfg_err)                     /* C1 */
        FAIL("[C1] %s: flight_config_check differs from the contract\n"
             "    check %d (%s), contract %d (%s)", WHO, (int)cfg_err,
             qmpc_error_name((int)cfg_err), (int)rule, qmpc_error_name((int)rule));
    cfg_moderate = MODERATE(cfg.g, 1e3) && MODERATE(cfg.attitude_gain, 1e3)
                   && MODERATE(cfg.cruise_speed, 1e4) && MODERATE(cfg.speed_margin, 1e3)
                   && MODERATE(cfg.f_min, 1e4) && MODERATE(cfg.f_max, 1e4)
                   && MODERATE(cfg.omega_max, 1e4) && MODERATE(cfg.damping_lead_v, 1e3)
                   && MODERATE(cfg.damping_lead_a, 1e3) && MODERATE(cfg.ff_lead_v, 1e3)
                   && MODERATE(cfg.ff_lead_a, 1e3) && MODERATE(cfg.yaw_gain, 1e3);
    for (k = 0; k < 3; ++k) {
        cfg_moderate = cfg_moderate && MODERATE(cfg.axis[k].v_max, 1e4)
                       && MODERATE(cfg.axis[k].a_min, 1e4) && MODERATE(cfg.axis[k].a_max, 1e4)
                       && MODERATE(cfg.axis[k].j_max, 1e4)
                       && (isinf(cfg.axis[k].p_min) || MODERATE(cfg.axis[k].p_min, 1e5))
                       && (isinf(cfg.axis[k].p_max) || MODERATE(cfg.axis[k].p_max, 1e5));
    }
    memset(&g, 0, sizeof g);
    for (k = 0; k < 3; ++k) pos0[k] = (real)c->st[0].p[k];
    if (c->init) {
        ID(_gd_t) before;
        memset(&g, 0x3C, sizeof g);
        before = g;
        rc = TY(_guidance_init)(&g, &path, pos0);
        if (!known_code(rc)) FAIL("[G2] %s: init returned unknown code %d", WHO, rc);
        if (chk != 0 && rc != chk)
            FAIL("[G1] %s: init on an invalid path returned %d, path_check %d", WHO, rc, chk);
        if (rc != 0 && memcmp(&g, &before, sizeof g) != 0)
            FAIL("[G3] %s: init failed (%d) but changed the guidance state", WHO, rc);
        if (rc != 0) memset(&g, 0, sizeof g);
    }
    if (c->nulls) ID(_nulls)(&cfg, &path, &g);
    TY(_flight_memory_reset)(&mem);
    TY(_flight_memory_reset)(&tmem);
    for (i = 0; i < c->nsteps; ++i) {
        const state_in_t *s = &c->st[i];
        const TY(_path_t) *pp = i >= c->switch_at ? &path2 : &path;
        const int pchk = i >= c->switch_at ? chk2 : chk;
        ID(_st_t) st;
        ID(_gd_t) before = g, gu = g;
        TY(_vtp_t) out, out_before;
        int urc, state_ok = 1, state_moderate = 1, j;
        g_step = i;
        for (k = 0; k < 3; ++k) {
            st.p[k] = (real)s->p[k];
            st.v[k] = (real)s->v[k];
            st.a[k] = (real)s->a[k];
            for (j = 0; j < 3; ++j) st.R[k][j] = (real)s->R[k][j];
        }
        for (k = 0; k < 3; ++k) {
            state_ok = state_ok && isfinite(st.p[k]) && isfinite(st.v[k]) && isfinite(st.a[k]);
            state_moderate = state_moderate && MODERATE(st.p[k], 1e5) && MODERATE(st.v[k], 1e4)
                             && MODERATE(st.a[k], 1e4);
            for (j = 0; j < 3; ++j) {
                state_ok = state_ok && isfinite(st.R[k][j]);
                state_moderate = state_moderate && MODERATE(st.R[k][j], 2.0);
            }
        }
        ID(_cur_att) = state_ok ? ID(_attitude_model)(&st) : 1;
        state_moderate = state_moderate && ID(_cur_att) == 1;
        /* --- guidance alone, at the measured position (G2-G4) */
        memset(&out, 0xC3, sizeof out);
        out_before = out;
        urc = TY(_guidance_update)(&gu, pp, st.p, cfg.lookahead, &out);
        if (!known_code(urc)) FAIL("[G2] %s: update returned unknown code %d", WHO, urc);
        if (prep_ok && c->prep == 1 && pp == &path) {
            /* B2: at most 24 points never reach the window bound, so the prepared guidance
             * answers what the unprepared one does, bit for bit */
            ID(_gd_t) gp = before;
            TY(_vtp_t) op;
            int prc;
            memset(&op, 0xC3, sizeof op);
            prc = TY(_guidance_update)(&gp, &plain, st.p, cfg.lookahead, &op);
            /* E2: the unprepared check refuses a point within L of the range's edge at once,
             * the prepared path when a step reads its segment */
            if (!(prc == QMPC_ERR_PATH_EXTENT && (urc == QMPC_OK || urc == QMPC_ERR_PATH_EXTENT))
                && (prc != urc || memcmp(&gp, &gu, sizeof gp) != 0
                    || memcmp(&op, &out, sizeof op) != 0))
                FAIL("[B2] %s: prepared update (%d) differs from the unprepared one (%d)", WHO,
                     urc, prc);
        }
        if (pchk != 0 && urc != pchk)
            FAIL("[G1] %s: update on an invalid path returned %d, path_check %d", WHO, urc, pchk);
        if (urc != 0) {
            if (memcmp(&gu, &before, sizeof gu) != 0)
                FAIL("[G3] %s: update failed (%d) but changed the guidance state", WHO, urc);
            if (memcmp(&out, &out_before, sizeof out) != 0)
                FAIL("[G3] %s: update failed (%d) but wrote the output", WHO, urc);
        } else {
            for (k = 0; k < 3; ++k) {
                if (!isfinite(out.vtp[k]) || !isfinite(out.nearest[k]))
                    FAIL("[G4] %s: update OK with non-finite VTP / nearest point", WHO);
            }
            if (!isfinite(out.cross_track) || !(out.cross_track >= 0) || !isfinite(out.progress))
                FAIL("[G4] %s: update OK with cross-track %g progress %g", WHO,
                     (double)out.cross_track, (double)out.progress);
            if (out.mode < 0 || out.mode > 3) FAIL("[G4] %s: update mode %d", WHO, out.mode);
            if (out.progress < before.progress)
                FAIL("[G4] %s: progress went back from %.9g to %.9g", WHO, (double)before.progress,
                     (double)out.progress);
            if (out.progress != gu.progress)
                FAIL("[G4] %s: reported progress differs from the stored progress", WHO);
            if (out.jump != MC(_GUIDANCE_JUMP_NONE) && out.jump != MC(_GUIDANCE_JUMP_REFUSED)
                && out.jump != MC(_GUIDANCE_JUMP_ACCEPTED))
                FAIL("[G4] %s: update jump %d", WHO, out.jump);
            if (out.jump == MC(_GUIDANCE_JUMP_REFUSED)
                && (memcmp(&gu.s, &before.s, sizeof gu.s) != 0 || gu.lap != before.lap))
                FAIL("[G4] %s: a refused jump moved the projection (s %.9g -> %.9g, lap %d -> %d)",
                     WHO, (double)before.s, (double)gu.s, (int)before.lap, (int)gu.lap);
        }
        /* --- the two flight steps */
        ID(_path_step)(c, i, &cfg, cfg_ok, cfg_moderate, pp, &g, &mem, &st, state_ok,
                       state_moderate);
        ID(_target_step)(c, i, &cfg, cfg_ok, cfg_moderate, &tmem, &st, state_ok, state_moderate);
    }
}

#undef ID
#undef TY
#undef FN
#undef MC
#undef real
#undef RL
#undef WHO
#undef EPS_R
#undef TINY_R

#endif /* FUZZ_FLIGHT_INSTANCE */
