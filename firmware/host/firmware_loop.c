/* quadmpc host firmware loop: the flight step at a fixed rate, as an autopilot task runs it.
 *
 * One process, C only: it links the generated library (libqmpc.a, instance qmpc_smooth_f32:
 * float32 with the smooth cost, the flight default) and nothing else. Every control period
 * it reads one vehicle state estimate on stdin, runs qmpc_smooth_f32_flight_step() with the
 * guidance state and flight memory it keeps between periods, and writes one command line on
 * stdout. Paired with
 * quadmpc_tools/firmware/host_loop.py (the simulated quadrotor on the other end of the pipes,
 * flown by firmware_sim.closed_loop.fly), this flies the closed loop with no Python controller.
 *
 * usage: firmware_loop [-r] [-d]
 *   -r  real time: start each period on an absolute CLOCK_MONOTONIC deadline, QMPC_F32_DT
 *       (the instance's control period) apart, and count overruns. Default: lock-step, one period per state line
 *       (the simulator is the clock).
 *   -d  decimal output (%.9g, round-trips float32) instead of C99 hex floats (%a, exact).
 *
 * stdin, one command per line (numbers: anything strtod() reads, e.g. %a or %.17g; each is
 * rounded to float once, as the binding's (cffi) double -> float conversion does):
 *   path <kind> <ox> <oy> <oz> <dx> <dy> <dz> <length> <radius> <clockwise> <amplitude>
 *        <wavelength> <closed> <count>            qmpc_f32_path_t (kind: 1 line, 2 circle,
 *                                                  3 sine, 4 polyline)
 *   point <x> <y> <z>                             polyline points, <count> lines after path
 *   vehicle <f_min> <f_max> <omega_max> <g> <v_max_xy> <v_max_z> <horizontal_share>
 *           <p_min[3]> <p_max[3]> <yaw_rate_max> <yaw_accel_max>
 *                                             the airframe: the whole config comes from
 *                                             qmpc_smooth_f32_flight_config_default() (boxes
 *                                             derived on board, the cost's designed leads)
 *   set <field> <value>                           change one config field afterwards, e.g.
 *                                                 "set lookahead 5" (names: CONFIG_FIELDS)
 *   init <x> <y> <z>                              config check, path check, guidance init,
 *                                                 memory reset; replies "ready <qmpc_error_t>"
 *   state <p[3]> <v[3]> <a[3]> <R[3][3] row-major>  one control period (18 numbers)
 *   quit                                          (or end of input)
 * stdout, one line per state line (flushed), floats as %a (or %.9g with -d):
 *   cmd <tick> <status> <error> <mode> <thrust> <w1> <w2> <w3> <jx> <jy> <jz>
 *       <acc_x> <acc_y> <acc_z> <d_x> <d_y> <d_z> <yaw_ref> <vtp_x> <vtp_y> <vtp_z>
 *       <cross_track> <progress> <iterations_x> <iterations_y> <iterations_z> <health>
 * stderr, at the end: ticks, statuses, step time (host clock) median and max, overruns.
 * Exit status: 0, or 1 on a malformed line, a bad path/config or an I/O error (message on
 * stderr); an invalid state is not an error: the step returns QMPC_INVALID_INPUT and the
 * safe hover command, as on the vehicle.
 */
#define _POSIX_C_SOURCE 200112L

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "qmpc.h"

#define MAX_LINE 4096
#define MAX_POINTS 1024
#define MAX_FIELDS 24
#define MAX_TIMED 100000            /* step times kept for the median */

static qmpc_f32_real points[MAX_POINTS][3];
static double step_us[MAX_TIMED];
static char line[MAX_LINE];

/* The config fields "set" may change (the real-valued tunables; yaw_mode is set as 0/1). */
#define CONFIG_FIELD(name) {#name, offsetof(qmpc_f32_flight_config_t, name)}
static const struct {
    const char *name;
    size_t offset;
} CONFIG_FIELDS[] = {
    CONFIG_FIELD(g), CONFIG_FIELD(lookahead), CONFIG_FIELD(attitude_gain),
    CONFIG_FIELD(cruise_speed), CONFIG_FIELD(speed_floor), CONFIG_FIELD(speed_margin),
    CONFIG_FIELD(f_min), CONFIG_FIELD(f_max), CONFIG_FIELD(omega_max), CONFIG_FIELD(rate_lead),
    CONFIG_FIELD(pos_blend), CONFIG_FIELD(vel_blend), CONFIG_FIELD(acc_blend),
    CONFIG_FIELD(disturbance_gain), CONFIG_FIELD(damping_lead_v), CONFIG_FIELD(damping_lead_a),
    CONFIG_FIELD(ff_lead_v), CONFIG_FIELD(ff_lead_a), CONFIG_FIELD(yaw_gain),
    CONFIG_FIELD(yaw_min_distance), CONFIG_FIELD(yaw_rate_max), CONFIG_FIELD(yaw_accel_max),
};

/* "set <field> <value>": 0 on success. */
static int set_field(qmpc_f32_flight_config_t *cfg, char *rest)
{
    char *name = strtok(rest, " \t\r\n");
    char *value = strtok(0, " \t\r\n");
    char *end = 0;
    double d;
    size_t i;
    if (name == 0 || value == 0 || strtok(0, " \t\r\n") != 0) {
        return -1;
    }
    d = strtod(value, &end);
    if (end == value || *end != '\0') {
        return -1;
    }
    if (strcmp(name, "yaw_mode") == 0) {
        cfg->yaw_mode = (int32_t)d;
        return 0;
    }
    for (i = 0; i < sizeof CONFIG_FIELDS / sizeof CONFIG_FIELDS[0]; ++i) {
        if (strcmp(name, CONFIG_FIELDS[i].name) == 0) {
            *(qmpc_f32_real *)(void *)((char *)cfg + CONFIG_FIELDS[i].offset) = (float)d;
            return 0;
        }
    }
    return -1;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void add_period(struct timespec *t)
{
    const long period_ns = (long)(QMPC_F32_DT * 1e9 + 0.5);
    t->tv_nsec += period_ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec += 1;
    }
}

/* Split the words after the command into floats; returns the count or -1 if malformed. */
static int parse_numbers(char *rest, float *v, int max)
{
    int n = 0;
    char *tok = strtok(rest, " \t\r\n");
    while (tok != 0) {
        char *end = 0;
        double d;
        if (n == max) {
            return -1;
        }
        d = strtod(tok, &end);
        if (end == tok || *end != '\0') {
            return -1;
        }
        v[n++] = (float)d;
        tok = strtok(0, " \t\r\n");
    }
    return n;
}

static int as_int(float x)
{
    return (int)x;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void put(float x, int decimal)
{
    if (decimal) {
        printf(" %.9g", (double)x);
    } else {
        printf(" %a", (double)x);
    }
}

int main(int argc, char **argv)
{
    qmpc_f32_path_t path;
    qmpc_f32_flight_config_t cfg;
    qmpc_f32_guidance_t guidance;
    qmpc_f32_flight_memory_t memory;
    int realtime = 0, decimal = 0, have_path = 0, ready = 0, have_vehicle = 0, points_due = 0;
    long tick = 0, lineno = 0, overruns = 0, status_count[4] = {0, 0, 0, 0};
    double worst_us = 0.0;
    struct timespec deadline;
    int i;

    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-r") == 0) {
            realtime = 1;
        } else if (strcmp(argv[i], "-d") == 0) {
            decimal = 1;
        } else {
            fprintf(stderr, "usage: %s [-r] [-d]  (protocol: see firmware_loop.c)\n", argv[0]);
            return 1;
        }
    }
    memset(&path, 0, sizeof path);
    memset(&cfg, 0, sizeof cfg);
    memset(&guidance, 0, sizeof guidance);
    clock_gettime(CLOCK_MONOTONIC, &deadline);

    while (fgets(line, sizeof line, stdin) != 0) {
        float v[MAX_FIELDS];
        char *cmd, *rest;
        int n;
        lineno += 1;
        if (strchr(line, '\n') == 0 && !feof(stdin)) {
            fprintf(stderr, "firmware_loop: line %ld too long\n", lineno);
            return 1;
        }
        cmd = strtok(line, " \t\r\n");
        if (cmd == 0 || cmd[0] == '#') {
            continue;
        }
        rest = strtok(0, "");
        if (strcmp(cmd, "set") == 0) {
            if (!have_vehicle || rest == 0 || set_field(&cfg, rest) != 0) {
                fprintf(stderr, "firmware_loop: line %ld: bad set line (a config field and a "
                        "number, after the vehicle line)\n", lineno);
                return 1;
            }
            ready = 0;
            continue;
        }
        n = rest != 0 ? parse_numbers(rest, v, MAX_FIELDS) : 0;
        if (n < 0) {
            fprintf(stderr, "firmware_loop: line %ld: malformed numbers after '%s'\n", lineno, cmd);
            return 1;
        }
        if (points_due > 0 && strcmp(cmd, "point") != 0) {
            fprintf(stderr, "firmware_loop: line %ld: %d polyline points still expected\n",
                    lineno, points_due);
            return 1;
        }
        if (strcmp(cmd, "quit") == 0) {
            break;
        } else if (strcmp(cmd, "path") == 0 && n == 14) {
            int count = as_int(v[13]);
            if (count < 0 || count > MAX_POINTS) {
                fprintf(stderr, "firmware_loop: line %ld: %d points (max %d)\n", lineno, count,
                        MAX_POINTS);
                return 1;
            }
            path.kind = as_int(v[0]);
            for (i = 0; i < 3; ++i) {
                path.origin[i] = v[1 + i];
                path.direction[i] = v[4 + i];
            }
            path.length = v[7];
            path.radius = v[8];
            path.clockwise = as_int(v[9]);
            path.amplitude = v[10];
            path.wavelength = v[11];
            path.closed = as_int(v[12]);
            path.count = count;
            path.points = count > 0 ? (const qmpc_f32_real(*)[3])points : 0;
            points_due = count;
            have_path = 1;
            ready = 0;
        } else if (strcmp(cmd, "point") == 0 && n == 3 && points_due > 0) {
            const int k = path.count - points_due;
            points[k][0] = v[0];
            points[k][1] = v[1];
            points[k][2] = v[2];
            points_due -= 1;
        } else if (strcmp(cmd, "vehicle") == 0 && n == 15) {
            qmpc_f32_vehicle_t veh;
            qmpc_error_t code;
            veh.f_min = v[0];
            veh.f_max = v[1];
            veh.omega_max = v[2];
            veh.g = v[3];
            veh.v_max_xy = v[4];
            veh.v_max_z = v[5];
            veh.horizontal_share = v[6];
            for (i = 0; i < 3; ++i) {
                veh.p_min[i] = v[7 + i];
                veh.p_max[i] = v[10 + i];
            }
            veh.yaw_rate_max = v[13];
            veh.yaw_accel_max = v[14];
            code = qmpc_smooth_f32_flight_config_default(&veh, &cfg);
            if (code != QMPC_OK) {
                fprintf(stderr, "firmware_loop: line %ld: vehicle refused: %s\n", lineno,
                        qmpc_error_name((int)code));
                return 1;
            }
            have_vehicle = 1;
            ready = 0;
        } else if (strcmp(cmd, "init") == 0 && n == 3) {
            qmpc_error_t code;
            if (!have_path || !have_vehicle) {
                fprintf(stderr, "firmware_loop: line %ld: init before path and vehicle\n",
                        lineno);
                return 1;
            }
            code = qmpc_f32_flight_config_check(&cfg);
            if (code == QMPC_OK) {
                code = qmpc_f32_path_check(&path);
            }
            if (code == QMPC_OK) {
                code = qmpc_f32_guidance_init(&guidance, &path, v);
            }
            qmpc_f32_flight_memory_reset(&memory);
            printf("ready %d\n", (int)code);
            fflush(stdout);
            if (code != QMPC_OK) {
                fprintf(stderr, "firmware_loop: %s\n", qmpc_error_name((int)code));
                return 1;
            }
            ready = 1;
            clock_gettime(CLOCK_MONOTONIC, &deadline);
        } else if (strcmp(cmd, "state") == 0 && n == 18 && ready) {
            qmpc_f32_flight_state_t st;
            qmpc_f32_flight_command_t out;
            qmpc_status_t status;
            double t0, us;
            int k;
            if (realtime) {               /* start of this period: sleep to its deadline */
                struct timespec now;
                add_period(&deadline);
                clock_gettime(CLOCK_MONOTONIC, &now);
                if (now.tv_sec > deadline.tv_sec
                    || (now.tv_sec == deadline.tv_sec && now.tv_nsec > deadline.tv_nsec)) {
                    overruns += 1;           /* the last period (step + I/O) ran long */
                } else {
                    (void)clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, 0);
                }
            }
            for (k = 0; k < 3; ++k) {
                st.p[k] = v[k];
                st.v[k] = v[3 + k];
                st.a[k] = v[6 + k];
                st.R[k][0] = v[9 + 3 * k];
                st.R[k][1] = v[10 + 3 * k];
                st.R[k][2] = v[11 + 3 * k];
            }
            memset(&out, 0, sizeof out);
            t0 = now_s();
            status = qmpc_smooth_f32_flight_step(&memory, &guidance, &path, &cfg, &st, 0, &out);
            us = (now_s() - t0) * 1e6;
            if (tick < MAX_TIMED) {
                step_us[tick] = us;
            }
            worst_us = us > worst_us ? us : worst_us;
            if ((int)status >= 0 && (int)status < 4) {
                status_count[(int)status] += 1;
            }
            printf("cmd %ld %d %d %d", tick, (int)status, (int)out.error, out.vtp.mode);
            put(out.thrust, decimal);
            for (k = 0; k < 3; ++k) put(out.body_rates[k], decimal);
            for (k = 0; k < 3; ++k) put(out.jerk[k], decimal);
            for (k = 0; k < 3; ++k) put(out.acc_cmd[k], decimal);
            for (k = 0; k < 3; ++k) put(out.disturbance[k], decimal);
            put(out.yaw_ref, decimal);
            for (k = 0; k < 3; ++k) put(out.vtp.vtp[k], decimal);
            put(out.vtp.cross_track, decimal);
            put(out.vtp.progress, decimal);
            printf(" %d %d %d %u\n", out.axis[0].iterations, out.axis[1].iterations,
                   out.axis[2].iterations, (unsigned)out.health);
            if (fflush(stdout) != 0) {
                fprintf(stderr, "firmware_loop: write error\n");
                return 1;
            }
            tick += 1;
        } else {
            fprintf(stderr, "firmware_loop: line %ld: bad '%s' line (%d numbers%s)\n", lineno,
                    cmd, n, (strcmp(cmd, "state") == 0 && !ready) ? ", before init" : "");
            return 1;
        }
    }
    if (ferror(stdin)) {
        fprintf(stderr, "firmware_loop: read error\n");
        return 1;
    }
    if (tick > 0) {
        const long m = tick < MAX_TIMED ? tick : MAX_TIMED;
        qsort(step_us, (size_t)m, sizeof step_us[0], cmp_double);
        fprintf(stderr, "firmware_loop: %ld ticks at %.3g s (%s): solved %ld, infeasible %ld, "
                "max_iter %ld, invalid %ld; step time median %.1f us, max %.1f us (host)",
                tick, QMPC_F32_DT, realtime ? "real time" : "lock-step", status_count[0],
                status_count[1], status_count[2], status_count[3], step_us[m / 2], worst_us);
        if (realtime) {
            fprintf(stderr, "; %ld overruns", overruns);
        }
        fputc('\n', stderr);
    }
    return 0;
}
