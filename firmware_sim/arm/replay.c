/* quadmpc SIL replay: feed recorded inputs to the generated library, write its outputs.
 *
 * The same source is built twice (firmware_sim/arm/Makefile):
 *   - for the Cortex-M4F (arm-none-eabi-gcc, newlib + rdimon semihosting), run under
 *     qemu-system-arm -M mps2-an386; files are opened on the host through semihosting;
 *   - for the host (gcc, x86-64) with the same -O2 -ffp-contract=off.
 * Both output files must be byte-identical (tests/test_firmware.py).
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
 * Record kinds (RECORD_KINDS below):
 *   axis  in:  p0 v0 a0 target p_min p_max v_max a_min a_max j_max            (10 floats)
 *         out: status iterations jerk[N] position[N] velocity[N] acceleration[N]
 *              (2 integers, 4N floats) from qmpc_f32_axis_solve()
 *   To add a kind (e.g. the flight step), write a replay_fn and add a row: see HOOK below.
 *
 * Exit status: 0 on success, 1 on I/O or format errors (message on stderr).
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmpc.h"
#include "replay_platform.h"

#define MAX_WORDS 256          /* per record, inputs and outputs */
#define MAX_LINE 4096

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

typedef int (*replay_fn)(const word_t *in, word_t *out, int *n_out, replay_probe_t *probe);

typedef struct {
    const char *name;
    int n_in;                  /* words expected after the kind */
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

/* ---- axis: one qmpc_f32_axis_solve ------------------------------------------------------ */
static int replay_axis(const word_t *in, word_t *out, int *n_out, replay_probe_t *probe)
{
    float state[3];
    float target;
    qmpc_f32_axis_limits_t limits;
    qmpc_f32_axis_result_t res;
    qmpc_status_t status = QMPC_INVALID_INPUT;
    int k;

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

    REPLAY_MEASURE(status = qmpc_f32_axis_solve(state, target, &limits, &res), &probe->stack_bytes);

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

/* ---- HOOK: flight step ------------------------------------------------------------------
 * When generated/qmpc_f32_flight.{c,h} exist (guidance + 3 axis solves + thrust/body-rate
 * map), add its replay here:
 *   1. write `static int replay_flight(const word_t *in, word_t *out, int *n_out,
 *      replay_probe_t *probe)` that unpacks the flight step's input struct(s) from in[],
 *      calls it inside REPLAY_MEASURE(...), and appends every output field with
 *      put_float/put_int (fixed order, documented in the header comment above);
 *   2. add {"flight", <number of input words>, replay_flight} to RECORD_KINDS;
 *   3. emit "flight ..." records from firmware_sim/host/record_inputs.py.
 * qmpc.mk / CMakeLists.txt already compile every generated qmpc_f32_*.c, so no build
 * change is needed; raise MAX_WORDS if a record needs more than 256 words.
 * -------------------------------------------------------------------------------------- */

static const replay_kind_t RECORD_KINDS[] = {
    {"axis", 10, replay_axis},
    /* {"flight", QMPC_REPLAY_FLIGHT_N_IN, replay_flight},   <- HOOK: flight step */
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
        if (n_in != kind->n_in) {
            fprintf(stderr, "replay: %s:%ld: '%s' needs %d hex words, got %d\n", argv[1], lineno,
                    kind->name, kind->n_in, n_in);
            rc = 1;
            break;
        }
        memset(&probe, 0, sizeof probe);
        if (kind->fn(in_words, out_words, &n_out, &probe) != 0) {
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
    return rc;
}
