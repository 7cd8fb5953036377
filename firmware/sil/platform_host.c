/* quadmpc SIL replay: host (x86-64) platform services - nothing to measure here.
 * See firmware/sil/replay_platform.h; the ARM versions live in firmware/arm/. */
#include "replay_platform.h"

uint32_t replay_stack_paint(void)
{
    return 0;
}

uint32_t replay_stack_used(uint32_t sp_ref)
{
    (void)sp_ref;
    return 0;
}

void replay_mark_begin(void)
{
}

void replay_mark_end(void)
{
}
