/* quadmpc SIL replay: the few services the replay program needs from its platform.
 *
 * Two implementations:
 *   firmware/arm/startup.c + stack_probe.S  Cortex-M4F under QEMU mps2-an386 (semihosting)
 *   firmware/sil/platform_host.c            the host build (gcc, x86-64): no-ops
 */
#ifndef QMPC_REPLAY_PLATFORM_H
#define QMPC_REPLAY_PLATFORM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Fill the STACK_PROBE_BYTES below the caller's stack pointer with a pattern and return that
 * stack pointer (the ARM version is assembly and pushes nothing, so the value is exactly
 * the caller's SP). Host: returns 0. */
uint32_t replay_stack_paint(void);

/* Bytes of the painted area, counted down from sp_ref, that were overwritten since
 * replay_stack_paint() returned sp_ref (the high-water mark of what ran in between).
 * Host: returns 0. */
uint32_t replay_stack_used(uint32_t sp_ref);

/* Empty, never-inlined functions bracketing one measured library call. The instruction
 * counter (python -m quadmpc_tools.firmware.fwtool icount) counts the instructions executed between
 * their entry points in a QEMU execution trace; it finds them by name in the ELF. */
void replay_mark_begin(void);
void replay_mark_end(void);

/* Measure `call` (one statement): stack high-water mark into *(stack_bytes_ptr).
 * A macro, not a function, so that the library call runs on the caller's own stack pointer
 * - the one replay_stack_paint() saw. */
#define REPLAY_MEASURE(call, stack_bytes_ptr)                 \
    do {                                                      \
        const uint32_t replay_sp_ref_ = replay_stack_paint(); \
        replay_mark_begin();                                  \
        call;                                                 \
        replay_mark_end();                                    \
        *(stack_bytes_ptr) = replay_stack_used(replay_sp_ref_); \
    } while (0)

#ifdef __cplusplus
}
#endif

#endif
