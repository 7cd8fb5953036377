/* quadmpc: flash/RAM cost of qmpc_f32_axis_solve in a linked Cortex-M4F image.
 *
 * Linked twice with -ffunction-sections -fdata-sections -Wl,--gc-sections against
 * libqmpc.a, libm and libc (no start files, no semihosting): once as is, once with
 * -DFOOTPRINT_BASELINE (the same program without the solve). The difference of
 * arm-none-eabi-size between the two images is what the solver adds to a firmware,
 * including what it pulls from libm/libc (fwtool.py size). Never run.
 */
#include <stdint.h>

#include "qmpc.h"

extern uint32_t _estack;
void Reset_Handler(void);

volatile float fp_in[10];
volatile float fp_out;
volatile int fp_status;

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
    (void)qmpc_f32_axis_solve(state, fp_in[3], &limits, &res);
#endif
    fp_out = res.jerk[0];
    fp_status = (int)res.status;
    for (;;) {
    }
}

__attribute__((section(".isr_vector"), used))
static void (*const vector_table[2])(void) = {(void (*)(void))(&_estack), Reset_Handler};
