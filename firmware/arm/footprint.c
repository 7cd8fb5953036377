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
volatile float fp_words[43];
/* external: kept in both images (the caller owns them; the config would come from
 * qmpc_smooth_f32_flight_config_default() once at start-up) */
qmpc_f32_guidance_t fp_guidance;
qmpc_f32_flight_memory_t fp_memory;
qmpc_f32_flight_config_t fp_config;

void Reset_Handler(void)
{
    qmpc_f32_path_t path;
    qmpc_f32_flight_state_t st;
    qmpc_f32_flight_command_t cmd;
    int k, i;
    path.kind = (int)fp_words[0];
    for (k = 0; k < 3; ++k) {
        path.origin[k] = fp_words[1 + k];
        path.direction[k] = fp_words[4 + k];
        st.p[k] = fp_words[7 + k];
        st.v[k] = fp_words[10 + k];
        st.a[k] = fp_words[13 + k];
        for (i = 0; i < 3; ++i) {
            st.R[k][i] = fp_words[16 + 3 * k + i];
        }
    }
    path.length = fp_words[25];
    path.radius = fp_words[26];
    path.clockwise = (int)fp_words[27];
    path.amplitude = fp_words[28];
    path.wavelength = fp_words[29];
    path.points = 0;
    path.count = 0;
    path.closed = (int)fp_words[30];
#ifdef FOOTPRINT_BASELINE
    cmd.thrust = path.origin[0] + path.direction[1] + path.length + path.radius + path.amplitude
                 + path.wavelength + fp_config.g + fp_memory.thrust + st.p[0] + st.v[1]
                 + st.a[2] + st.R[2][2] + (float)(path.kind + path.clockwise + path.closed)
                 + fp_guidance.s;
    cmd.status = QMPC_SOLVED;
#else
    (void)qmpc_f32_guidance_init(&fp_guidance, &path, st.p);
    qmpc_f32_flight_memory_reset(&fp_memory);
    (void)qmpc_smooth_f32_flight_step(&fp_memory, &fp_guidance, &path, &fp_config, &st, 0,
                                      &cmd);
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
