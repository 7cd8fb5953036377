/* quadmpc: flash/RAM cost of qmpc_report_f32_axis_solve (default) or, with -DFOOTPRINT_FLIGHT,
 * of qmpc_smooth_f32_flight_step (guidance + 3 axis solves + thrust/body rates, the flight
 * default) in a linked Cortex-M4F image.
 *
 * Linked twice with -ffunction-sections -fdata-sections -Wl,--gc-sections against
 * libqmpc.a, libm and libc (no start files, no semihosting): once as is, once with
 * -DFOOTPRINT_BASELINE (the same program without the call). The difference of
 * arm-none-eabi-size between the two images is what the call adds to a firmware,
 * including what it pulls from libm/libc (fwtool size). Never run.
 */
#include <stdint.h>

#include "qmpc.h"

extern uint32_t _estack;
void Reset_Handler(void);

volatile float fp_in[10];
volatile float fp_out;
volatile int fp_status;

#ifdef FOOTPRINT_FLIGHT
volatile float fp_words[58];
qmpc_f32_guidance_t fp_guidance;   /* external: kept in both images */

void Reset_Handler(void)
{
    qmpc_f32_path_t path;
    qmpc_f32_flight_config_t cfg;
    qmpc_f32_flight_state_t st;
    qmpc_f32_flight_command_t cmd;
    int k, i;
    path.kind = (int)fp_words[0];
    for (k = 0; k < 3; ++k) {
        path.origin[k] = fp_words[1 + k];
        path.direction[k] = fp_words[4 + k];
        cfg.axis[k].p_min = fp_words[7 + 6 * k];
        cfg.axis[k].p_max = fp_words[8 + 6 * k];
        cfg.axis[k].v_max = fp_words[9 + 6 * k];
        cfg.axis[k].a_min = fp_words[10 + 6 * k];
        cfg.axis[k].a_max = fp_words[11 + 6 * k];
        cfg.axis[k].j_max = fp_words[12 + 6 * k];
        st.p[k] = fp_words[25 + k];
        st.v[k] = fp_words[28 + k];
        st.a[k] = fp_words[31 + k];
        for (i = 0; i < 3; ++i) {
            st.R[k][i] = fp_words[34 + 3 * k + i];
        }
    }
    path.length = fp_words[43];
    path.radius = fp_words[44];
    path.clockwise = (int)fp_words[45];
    path.amplitude = fp_words[46];
    path.wavelength = fp_words[47];
    path.points = 0;
    path.count = 0;
    path.closed = (int)fp_words[48];
    cfg.g = fp_words[49];
    cfg.lookahead = fp_words[50];
    cfg.attitude_gain = fp_words[51];
    cfg.cruise_speed = fp_words[52];
    cfg.speed_floor = fp_words[53];
    cfg.f_min = fp_words[54];
    cfg.f_max = fp_words[55];
    cfg.omega_max = fp_words[56];
    cfg.rate_lead = fp_words[57];
#ifdef FOOTPRINT_BASELINE
    cmd.thrust = path.origin[0] + path.direction[1] + path.length + path.radius + path.amplitude
                 + path.wavelength + cfg.g + cfg.lookahead + cfg.attitude_gain
                 + cfg.cruise_speed + cfg.speed_floor + cfg.f_min + cfg.f_max + cfg.omega_max
                 + cfg.rate_lead
                 + cfg.axis[0].p_min + cfg.axis[1].v_max
                 + cfg.axis[2].j_max + st.p[0] + st.v[1] + st.a[2] + st.R[2][2]
                 + (float)(path.kind + path.clockwise + path.closed) + fp_guidance.s;
    cmd.status = QMPC_SOLVED;
#else
    (void)qmpc_f32_guidance_init(&fp_guidance, &path, st.p);
    (void)qmpc_smooth_f32_flight_step(&fp_guidance, &path, &cfg, &st, &cmd);
#endif
    fp_out = cmd.thrust;
    fp_status = (int)cmd.status;
    for (;;) {
    }
}
#else
void Reset_Handler(void)
{
    float state[3];
    qmpc_f32_axis_limits_t limits;
    qmpc_f32_axis_result_t res;
    state[0] = fp_in[0];
    state[1] = fp_in[1];
    state[2] = fp_in[2];
    limits.p_min = fp_in[4];
    limits.p_max = fp_in[5];
    limits.v_max = fp_in[6];
    limits.a_min = fp_in[7];
    limits.a_max = fp_in[8];
    limits.j_max = fp_in[9];
#ifdef FOOTPRINT_BASELINE
    res.jerk[0] = state[0] + state[1] + state[2] + fp_in[3] + limits.p_min + limits.p_max
                  + limits.v_max + limits.a_min + limits.a_max + limits.j_max;
    res.status = QMPC_SOLVED;
#else
    (void)qmpc_report_f32_axis_solve(state, fp_in[3], &limits, &res);
#endif
    fp_out = res.jerk[0];
    fp_status = (int)res.status;
    for (;;) {
    }
}
#endif

__attribute__((section(".isr_vector"), used))
static void (*const vector_table[2])(void) = {(void (*)(void))(&_estack), Reset_Handler};
