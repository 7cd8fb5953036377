/* quadmpc SIL replay: feed recorded inputs to the generated library, write its outputs.
 *
 * The same source is built twice (firmware/Makefile):
 *   - for the Cortex-M4F (arm-none-eabi-gcc, newlib + rdimon semihosting), run under
 *     qemu-system-arm -M mps2-an386; files are opened on the host through semihosting;
 *   - for the host (gcc, x86-64) with the same -O2 -ffp-contract=off;
 * and once more each with sil_libm.c linked in (replay_sil_libm[.elf]): one sinf/cosf/atan2f
 * for both. Axis outputs must be byte-identical between the two platforms; flight outputs
 * are byte-identical when both link the same trigonometric functions, because newlib's and
 * glibc's differ by an ulp on some arguments (docs/firmware.md, section 4;
 * tests/test_firmware.py).
 *
 * usage: replay <inputs> <outputs> [<report>]
 *
 * Input: text, one record per line; blank lines and lines starting with '#' are skipped.
 *   <kind> <w1> <w2> ...   each w is a 32-bit word in hex: float32 bit patterns or integers.
 * Output: one line per input record, in the same order, same word encoding:
 *   <kind> <w1> <w2> ...
 * Report (optional, platform measurements, not part of the comparison): per record
 *   <kind> <index> <status> <iterations> <stack bytes>
 *
 * Record kinds (RECORD_KINDS below); (i) marks an integer word, every other word is a float:
 *   axis    in:  p0 v0 a0 target p_min p_max v_max a_min a_max j_max          (10 words)
 *           out: status(i) iterations(i) jerk[N] position[N] velocity[N] acceleration[N]
 *                (2 + 4N words) from qmpc_report_f32_axis_solve()
 *   flight  in:  (145 + 3 count words, for N = 5) for qmpc_smooth_f32_flight_step(), the
 *                smooth float32 instance (the flight default). W = 3 + QMPC_F32_WARM_MAX_ACTIVE
 *                (11) words per axis warm start, M = 25 + 3 W (58) memory words
 *             0      chain(i): 0 = start from the guidance state and memory in this record,
 *                    1 = continue from what the previous flight record left (firmware)
 *             1..14  path: kind(i) origin[3] direction[3] length radius clockwise(i)
 *                    amplitude wavelength count(i) closed(i)
 *            15..55  config: axis[x,y,z] {p_min p_max v_max a_min a_max j_max} g lookahead
 *                    attitude_gain cruise_speed speed_floor speed_margin f_min f_max
 *                    omega_max rate_lead pos_blend vel_blend acc_blend disturbance_gain
 *                    damping_lead_v damping_lead_a ff_lead_v ff_lead_a yaw_mode(i)
 *                    yaw_gain yaw_min_distance yaw_rate_max yaw_accel_max
 *            56..65  guidance state before the step: s progress last_pos[3] lap(i) magic(i)
 *                    kind(i) segment(i) done(i)
 *            66..    flight memory before the step (M words): p_pred[3] v_pred[3] a_ref[3]
 *                    a_cmd[3] d_hat[3] thrust yaw_ref yaw_rate_ref yaw_goal yaw_rate_cmd
 *                    initialized(i), then warm[x,y,z]
 *                    {tag(i) phase(i) n_active(i) active[QMPC_F32_WARM_MAX_ACTIVE](i)},
 *                    then z_pred[3] backoff
 *           66+M..   vehicle state (18): p[3] v[3] a[3] R[3][3] (row-major)
 *           84+M..   yaw override (2): use(i) yaw (use 0: NULL, the config's yaw mode)
 *           86+M     path corner_tolerance
 *           87+M..   POLYLINE points, count x (x y z)
 *           out: (58 + 3 (2 + 4N) + 10 + M words)
 *             0..2   status(i) (return value) error(i) chain_ok(i)
 *             3..16  thrust body_rates[3] jerk[3] acc_cmd[3] disturbance[3] yaw_ref
 *            17..27  vtp[3] nearest[3] cross_track progress mode(i) command.status(i)
 *                    health(i)
 *            28..39  initial[x,y,z] {p0 v0 a0} axis_target[x,y,z]: the problems solved
 *            40..57  limits[x,y,z] {p_min p_max v_max a_min a_max j_max} the step used
 *            58..    axis[x,y,z]: status(i) iterations(i) jerk[N] position[N] velocity[N]
 *                    acceleration[N]; then the guidance state (10 words) and the flight
 *                    memory (M words) after the step
 *           The config is checked first, as a binding does once (qmpc_f32_flight_config_check);
 *           a refused config gives status INVALID_INPUT, its error, and the zeroed command.
 *           chain_ok is 1 when the guidance state and memory the replay used (carried, for
 *           chain = 1) equal the recorded ones bit for bit; a 0 is also reported on stderr
 *           (exit status stays 0, the comparison of the output files decides).
 *           The command struct starts zeroed, as the Python binding's (cffi) does.
 *   To add a kind, write a replay_fn and add a row to RECORD_KINDS.
 *
 * Exit status: 0 on success, 1 on I/O or format errors (message on stderr).
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"
#include "replay_platform.h"

#define MAX_WORDS 512          /* per record, inputs and outputs */
#define MAX_LINE 8192
/* the flight memory: 21 words, then per axis the warm start tag phase n_active active[] */
#define WARM_WORDS (3 + QMPC_F32_WARM_MAX_ACTIVE)
#define MEMORY_WORDS (25 + 3 * WARM_WORDS)   /* 21 reals, warm starts, z_pred[3] backoff */
#define MEMORY_AT 66           /* flight input word of the memory */
#define STATE_AT (MEMORY_AT + MEMORY_WORDS)
#define FLIGHT_N_FIXED (STATE_AT + 21)   /* flight input words before the polyline points */
#define FLIGHT_MAX_POINTS ((MAX_WORDS - FLIGHT_N_FIXED) / 3)

typedef union {
    float f;
    uint32_t u;
} word_t;

/* One measured library call: outputs appended to out[*n_out], report fields filled. */
typedef struct {
    int status;
    int iterations;
    uint32_t stack_bytes;
} replay_probe_t;

typedef int (*replay_fn)(const word_t *in, int n_in, word_t *out, int *n_out,
                         replay_probe_t *probe);

typedef struct {
    const char *name;
    int n_in;                  /* words expected after the kind (the minimum if variable) */
    int variable;              /* non-zero: the replay_fn checks the exact length itself */
    replay_fn fn;
} replay_kind_t;

static void put_float(word_t *out, int *n, float v)
{
    out[*n].f = v;
    *n += 1;
}

static void put_int(word_t *out, int *n, int v)
{
    out[*n].u = (uint32_t)v;
    *n += 1;
}

/* ---- axis: one qmpc_report_f32_axis_solve ------------------------------------------------------ */
static int replay_axis(const word_t *in, int n_in, word_t *out, int *n_out,
                       replay_probe_t *probe)
{
    float state[3];
    float target;
    qmpc_f32_axis_limits_t limits;
    qmpc_f32_axis_result_t res;
    qmpc_status_t status = QMPC_INVALID_INPUT;
    int k;

    (void)n_in;
    state[0] = in[0].f;
    state[1] = in[1].f;
    state[2] = in[2].f;
    target = in[3].f;
    limits.p_min = in[4].f;
    limits.p_max = in[5].f;
    limits.v_max = in[6].f;
    limits.a_min = in[7].f;
    limits.a_max = in[8].f;
    limits.j_max = in[9].f;
    memset(&res, 0xff, sizeof res);       /* the solver must write every output field */

    REPLAY_MEASURE(status = qmpc_report_f32_axis_solve(state, target, &limits, &res),
                   &probe->stack_bytes);

    if ((int)status != (int)res.status) {
        fprintf(stderr, "replay: axis: returned status %d != out->status %d\n", (int)status,
                (int)res.status);
        return -1;
    }
    probe->status = (int)res.status;
    probe->iterations = res.iterations;
    put_int(out, n_out, (int)res.status);
    put_int(out, n_out, res.iterations);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n_out, res.jerk[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n_out, res.position[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n_out, res.velocity[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n_out, res.acceleration[k]);
    return 0;
}

/* ---- flight: one qmpc_smooth_f32_flight_step (guidance + 3 axis solves + thrust/rates) ----
 * The smooth float32 instance is the flight default (quadmpc.Controller). The guidance
 * state is carried from record to record exactly as the firmware keeps it between control
 * periods; the recorded state is used only to start a sequence (chain = 0) and, for
 * chain = 1, to check the carried one (chain_ok). */
static qmpc_f32_guidance_t flight_carried;
static qmpc_f32_flight_memory_t memory_carried;
static int flight_have_carried = 0;
static long flight_chain_mismatches = 0;
static qmpc_f32_real flight_points[FLIGHT_MAX_POINTS][3];
static qmpc_f32_real flight_arc[FLIGHT_MAX_POINTS + 1];   /* prepared polylines, as Python */

static void get_guidance(const word_t *w, qmpc_f32_guidance_t *g)
{
    memset(g, 0, sizeof *g);
    g->s = w[0].f;
    g->progress = w[1].f;
    g->last_pos[0] = w[2].f;
    g->last_pos[1] = w[3].f;
    g->last_pos[2] = w[4].f;
    g->lap = (int32_t)w[5].u;
    g->magic = (int32_t)w[6].u;
    g->kind = (int32_t)w[7].u;
    g->segment = (int32_t)w[8].u;
    g->done = (int32_t)w[9].u;
}

static void put_guidance(word_t *out, int *n, const qmpc_f32_guidance_t *g)
{
    put_float(out, n, g->s);
    put_float(out, n, g->progress);
    put_float(out, n, g->last_pos[0]);
    put_float(out, n, g->last_pos[1]);
    put_float(out, n, g->last_pos[2]);
    put_int(out, n, (int)g->lap);
    put_int(out, n, (int)g->magic);
    put_int(out, n, (int)g->kind);
    put_int(out, n, (int)g->segment);
    put_int(out, n, (int)g->done);
}

/* Bit-for-bit equality of the 10 recorded words (struct padding is not compared). */
static int guidance_equal(const qmpc_f32_guidance_t *a, const qmpc_f32_guidance_t *b)
{
    word_t wa[10], wb[10];
    int na = 0, nb = 0, k;
    put_guidance(wa, &na, a);
    put_guidance(wb, &nb, b);
    for (k = 0; k < 10; ++k) {
        if (wa[k].u != wb[k].u) {
            return 0;
        }
    }
    return 1;
}

static void get_memory(const word_t *w, qmpc_f32_flight_memory_t *m)
{
    int k;
    memset(m, 0, sizeof *m);
    for (k = 0; k < 3; ++k) {
        m->p_pred[k] = w[k].f;
        m->v_pred[k] = w[3 + k].f;
        m->a_ref[k] = w[6 + k].f;
        m->a_cmd[k] = w[9 + k].f;
        m->d_hat[k] = w[12 + k].f;
    }
    m->thrust = w[15].f;
    m->yaw_ref = w[16].f;
    m->yaw_rate_ref = w[17].f;
    m->yaw_goal = w[18].f;
    m->yaw_rate_cmd = w[19].f;
    m->initialized = (int32_t)w[20].u;
    for (k = 0; k < 3; ++k) {
        const word_t *ww = &w[21 + WARM_WORDS * k];
        int i;
        m->warm[k].tag = (unsigned int)ww[0].u;
        m->warm[k].phase = (signed char)(int32_t)ww[1].u;
        m->warm[k].n_active = (unsigned char)ww[2].u;
        for (i = 0; i < QMPC_F32_WARM_MAX_ACTIVE; ++i) {
            m->warm[k].active[i] = (short)(int32_t)ww[3 + i].u;
        }
    }
    for (k = 0; k < 3; ++k) {
        m->z_pred[k] = w[21 + 3 * WARM_WORDS + k].f;
    }
    m->backoff = w[24 + 3 * WARM_WORDS].f;
}

static void put_memory(word_t *out, int *n, const qmpc_f32_flight_memory_t *m)
{
    int k;
    for (k = 0; k < 3; ++k) put_float(out, n, m->p_pred[k]);
    for (k = 0; k < 3; ++k) put_float(out, n, m->v_pred[k]);
    for (k = 0; k < 3; ++k) put_float(out, n, m->a_ref[k]);
    for (k = 0; k < 3; ++k) put_float(out, n, m->a_cmd[k]);
    for (k = 0; k < 3; ++k) put_float(out, n, m->d_hat[k]);
    put_float(out, n, m->thrust);
    put_float(out, n, m->yaw_ref);
    put_float(out, n, m->yaw_rate_ref);
    put_float(out, n, m->yaw_goal);
    put_float(out, n, m->yaw_rate_cmd);
    put_int(out, n, (int)m->initialized);
    for (k = 0; k < 3; ++k) {
        int i;
        put_int(out, n, (int)m->warm[k].tag);
        put_int(out, n, m->warm[k].phase);
        put_int(out, n, m->warm[k].n_active);
        for (i = 0; i < QMPC_F32_WARM_MAX_ACTIVE; ++i) put_int(out, n, m->warm[k].active[i]);
    }
    for (k = 0; k < 3; ++k) put_float(out, n, m->z_pred[k]);
    put_float(out, n, m->backoff);
}

static int memory_equal(const qmpc_f32_flight_memory_t *a, const qmpc_f32_flight_memory_t *b)
{
    word_t wa[MEMORY_WORDS], wb[MEMORY_WORDS];
    int na = 0, nb = 0, k;
    put_memory(wa, &na, a);
    put_memory(wb, &nb, b);
    for (k = 0; k < MEMORY_WORDS; ++k) {
        if (wa[k].u != wb[k].u) {
            return 0;
        }
    }
    return 1;
}

static void put_axis_result(word_t *out, int *n, const qmpc_f32_axis_result_t *r)
{
    int k;
    put_int(out, n, (int)r->status);
    put_int(out, n, r->iterations);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n, r->jerk[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n, r->position[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n, r->velocity[k]);
    for (k = 0; k < QMPC_F32_N; ++k) put_float(out, n, r->acceleration[k]);
}

static int replay_flight(const word_t *in, int n_in, word_t *out, int *n_out,
                         replay_probe_t *probe)
{
    qmpc_f32_path_t path;
    qmpc_f32_flight_config_t cfg;
    qmpc_f32_guidance_t recorded, guidance;
    qmpc_f32_flight_memory_t recorded_memory, memory;
    qmpc_f32_flight_state_t st;
    qmpc_f32_real yaw;
    const qmpc_f32_real *yaw_override;
    qmpc_f32_flight_command_t cmd;
    qmpc_status_t status = QMPC_INVALID_INPUT;
    qmpc_error_t config_error;
    const uint32_t chain = in[0].u;
    int count, k, i, chain_ok = 1;

    count = (int)(int32_t)in[13].u;
    if (count < 0 || count > FLIGHT_MAX_POINTS || n_in != FLIGHT_N_FIXED + 3 * count) {
        fprintf(stderr, "replay: flight: count %d needs %d words, got %d\n", count,
                FLIGHT_N_FIXED + 3 * count, n_in);
        return -1;
    }
    if (chain > 1u || (chain == 1u && !flight_have_carried)) {
        fprintf(stderr, "replay: flight: chain %lu without a previous flight record\n",
                (unsigned long)chain);
        return -1;
    }
    memset(&path, 0, sizeof path);
    path.kind = (int)(int32_t)in[1].u;
    for (k = 0; k < 3; ++k) {
        path.origin[k] = in[2 + k].f;
        path.direction[k] = in[5 + k].f;
    }
    path.length = in[8].f;
    path.radius = in[9].f;
    path.clockwise = (int)(int32_t)in[10].u;
    path.amplitude = in[11].f;
    path.wavelength = in[12].f;
    path.count = count;
    path.closed = (int)(int32_t)in[14].u;
    path.corner_tolerance = in[STATE_AT + 20].f;
    for (i = 0; i < count; ++i) {
        for (k = 0; k < 3; ++k) {
            flight_points[i][k] = in[FLIGHT_N_FIXED + 3 * i + k].f;
        }
    }
    path.points = count > 0 ? (const qmpc_f32_real(*)[3])flight_points : 0;
    if (path.kind == QMPC_PATH_POLYLINE) {
        /* the Controller prepares its polylines; a path prepare refuses stays unprepared and
         * the step reports it, as the recording did */
        (void)qmpc_f32_path_prepare(&path, flight_arc, FLIGHT_MAX_POINTS + 1);
    }

    memset(&cfg, 0, sizeof cfg);
    for (k = 0; k < 3; ++k) {
        const word_t *a = &in[15 + 6 * k];
        cfg.axis[k].p_min = a[0].f;
        cfg.axis[k].p_max = a[1].f;
        cfg.axis[k].v_max = a[2].f;
        cfg.axis[k].a_min = a[3].f;
        cfg.axis[k].a_max = a[4].f;
        cfg.axis[k].j_max = a[5].f;
    }
    cfg.g = in[33].f;
    cfg.lookahead = in[34].f;
    cfg.attitude_gain = in[35].f;
    cfg.cruise_speed = in[36].f;
    cfg.speed_floor = in[37].f;
    cfg.speed_margin = in[38].f;
    cfg.f_min = in[39].f;
    cfg.f_max = in[40].f;
    cfg.omega_max = in[41].f;
    cfg.rate_lead = in[42].f;
    cfg.pos_blend = in[43].f;
    cfg.vel_blend = in[44].f;
    cfg.acc_blend = in[45].f;
    cfg.disturbance_gain = in[46].f;
    cfg.damping_lead_v = in[47].f;
    cfg.damping_lead_a = in[48].f;
    cfg.ff_lead_v = in[49].f;
    cfg.ff_lead_a = in[50].f;
    cfg.yaw_mode = (int32_t)in[51].u;
    cfg.yaw_gain = in[52].f;
    cfg.yaw_min_distance = in[53].f;
    cfg.yaw_rate_max = in[54].f;
    cfg.yaw_accel_max = in[55].f;

    get_guidance(&in[56], &recorded);
    get_memory(&in[MEMORY_AT], &recorded_memory);
    for (k = 0; k < 3; ++k) {
        st.p[k] = in[STATE_AT + k].f;
        st.v[k] = in[STATE_AT + 3 + k].f;
        st.a[k] = in[STATE_AT + 6 + k].f;
        for (i = 0; i < 3; ++i) {
            st.R[k][i] = in[STATE_AT + 9 + 3 * k + i].f;
        }
    }
    yaw = in[STATE_AT + 19].f;
    yaw_override = in[STATE_AT + 18].u != 0u ? &yaw : 0;

    if (chain == 1u) {
        guidance = flight_carried;                 /* what the firmware holds */
        memory = memory_carried;
        chain_ok = guidance_equal(&guidance, &recorded) && memory_equal(&memory, &recorded_memory);
        if (!chain_ok) {
            flight_chain_mismatches += 1;
        }
    } else {
        guidance = recorded;
        memory = recorded_memory;
    }
    memset(&cmd, 0, sizeof cmd);

    config_error = qmpc_f32_flight_config_check(&cfg);
    if (config_error == QMPC_OK) {
        REPLAY_MEASURE(status = qmpc_smooth_f32_flight_step(&memory, &guidance, &path, &cfg,
                                                            &st, yaw_override, &cmd),
                       &probe->stack_bytes);
    } else {
        cmd.status = QMPC_INVALID_INPUT;
        cmd.error = config_error;
    }

    flight_carried = guidance;
    memory_carried = memory;
    flight_have_carried = 1;
    probe->status = (int)status;
    probe->iterations = cmd.axis[0].iterations + cmd.axis[1].iterations + cmd.axis[2].iterations;

    put_int(out, n_out, (int)status);
    put_int(out, n_out, (int)cmd.error);
    put_int(out, n_out, chain_ok);
    put_float(out, n_out, cmd.thrust);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.body_rates[k]);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.jerk[k]);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.acc_cmd[k]);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.disturbance[k]);
    put_float(out, n_out, cmd.yaw_ref);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.vtp.vtp[k]);
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.vtp.nearest[k]);
    put_float(out, n_out, cmd.vtp.cross_track);
    put_float(out, n_out, cmd.vtp.progress);
    put_int(out, n_out, cmd.vtp.mode);
    put_int(out, n_out, (int)cmd.status);
    put_int(out, n_out, (int)cmd.health);
    for (k = 0; k < 3; ++k) {
        for (i = 0; i < 3; ++i) put_float(out, n_out, cmd.initial[k][i]);
    }
    for (k = 0; k < 3; ++k) put_float(out, n_out, cmd.axis_target[k]);
    for (k = 0; k < 3; ++k) {
        const qmpc_f32_axis_limits_t *l = &cmd.limits[k];
        put_float(out, n_out, l->p_min);
        put_float(out, n_out, l->p_max);
        put_float(out, n_out, l->v_max);
        put_float(out, n_out, l->a_min);
        put_float(out, n_out, l->a_max);
        put_float(out, n_out, l->j_max);
    }
    for (k = 0; k < 3; ++k) put_axis_result(out, n_out, &cmd.axis[k]);
    put_guidance(out, n_out, &guidance);
    put_memory(out, n_out, &memory);
    return 0;
}

static const replay_kind_t RECORD_KINDS[] = {
    {"axis", 10, 0, replay_axis},
    {"flight", FLIGHT_N_FIXED, 1, replay_flight},
};

#define N_KINDS ((int)(sizeof RECORD_KINDS / sizeof RECORD_KINDS[0]))

static const replay_kind_t *find_kind(const char *name)
{
    int i;
    for (i = 0; i < N_KINDS; ++i) {
        if (strcmp(RECORD_KINDS[i].name, name) == 0) {
            return &RECORD_KINDS[i];
        }
    }
    return 0;
}

/* Parse the rest of the line strtok() is on as hex words (at most max); returns the count,
 * or -1 on a malformed token. */
static int parse_words(word_t *w, int max)
{
    int n = 0;
    char *tok = strtok(0, " \t\r\n");
    while (tok != 0) {
        char *end = 0;
        unsigned long v;
        if (n == max || strlen(tok) > 8) {
            return -1;
        }
        v = strtoul(tok, &end, 16);
        if (end == tok || *end != '\0') {
            return -1;
        }
        w[n++].u = (uint32_t)v;
        tok = strtok(0, " \t\r\n");
    }
    return n;
}

static char line[MAX_LINE];
static word_t in_words[MAX_WORDS + 1];
static word_t out_words[MAX_WORDS];

int main(int argc, char **argv)
{
    FILE *fin, *fout, *frep = 0;
    long lineno = 0, index = 0;
    int rc = 0;

    if (argc < 3) {
        fprintf(stderr, "usage: %s <inputs> <outputs> [<report>]\n", argc > 0 ? argv[0] : "replay");
        return 1;
    }
    fin = fopen(argv[1], "r");
    if (fin == 0) {
        fprintf(stderr, "replay: cannot open %s\n", argv[1]);
        return 1;
    }
    fout = fopen(argv[2], "w");
    if (fout == 0) {
        fprintf(stderr, "replay: cannot create %s\n", argv[2]);
        fclose(fin);
        return 1;
    }
    if (argc > 3 && (frep = fopen(argv[3], "w")) == 0) {
        fprintf(stderr, "replay: cannot create %s\n", argv[3]);
        rc = 1;
    }
    /* Calibration window for the instruction counter: the bracket with no call inside. */
    {
        uint32_t dummy = 0;
        REPLAY_MEASURE((void)0, &dummy);
        (void)dummy;
    }
    while (rc == 0 && fgets(line, sizeof line, fin) != 0) {
        char *kind_name;
        const replay_kind_t *kind;
        replay_probe_t probe;
        int n_in, n_out = 0, k;

        lineno += 1;
        if (strchr(line, '\n') == 0 && !feof(fin)) {
            fprintf(stderr, "replay: %s:%ld: line too long\n", argv[1], lineno);
            rc = 1;
            break;
        }
        kind_name = strtok(line, " \t\r\n");
        if (kind_name == 0 || kind_name[0] == '#') {
            continue;
        }
        kind = find_kind(kind_name);
        if (kind == 0) {
            fprintf(stderr, "replay: %s:%ld: unknown record kind '%s'\n", argv[1], lineno, kind_name);
            rc = 1;
            break;
        }
        n_in = parse_words(in_words, MAX_WORDS + 1);   /* continues strtok after the kind */
        if (n_in < 0 || (kind->variable ? n_in < kind->n_in : n_in != kind->n_in)) {
            fprintf(stderr, "replay: %s:%ld: '%s' needs %s%d hex words, got %d\n", argv[1],
                    lineno, kind->name, kind->variable ? "at least " : "", kind->n_in, n_in);
            rc = 1;
            break;
        }
        memset(&probe, 0, sizeof probe);
        if (kind->fn(in_words, n_in, out_words, &n_out, &probe) != 0) {
            fprintf(stderr, "replay: %s:%ld: '%s' failed\n", argv[1], lineno, kind->name);
            rc = 1;
            break;
        }
        fputs(kind->name, fout);
        for (k = 0; k < n_out; ++k) {
            fprintf(fout, " %08" PRIx32, out_words[k].u);
        }
        fputc('\n', fout);
        if (frep != 0) {
            fprintf(frep, "%s %ld %d %d %" PRIu32 "\n", kind->name, index, probe.status,
                    probe.iterations, probe.stack_bytes);
        }
        index += 1;
    }
    if (ferror(fin)) {
        fprintf(stderr, "replay: read error on %s\n", argv[1]);
        rc = 1;
    }
    fclose(fin);
    if (fclose(fout) != 0) {
        fprintf(stderr, "replay: write error on %s\n", argv[2]);
        rc = 1;
    }
    if (frep != 0 && fclose(frep) != 0) {
        rc = 1;
    }
    if (rc == 0) {
        printf("replay: %ld records\n", index);
    }
    if (flight_chain_mismatches != 0) {
        fprintf(stderr, "replay: %ld flight records: the carried guidance state or memory "
                "differs from the recorded one (chain_ok = 0)\n", flight_chain_mismatches);
    }
    return rc;
}
