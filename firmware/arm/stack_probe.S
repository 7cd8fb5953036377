/* quadmpc SIL: stack painting and instruction-count markers (see replay_platform.h).
 *
 * replay_stack_paint is assembly so that it pushes nothing: the SP it returns is exactly the
 * caller's SP, the one the measured library call then starts from.
 */
    .syntax unified
    .cpu cortex-m4
    .thumb

    .equ STACK_PROBE_BYTES, 16384
    .equ STACK_PATTERN, 0xC5A5C3E1      /* as a float about -5304.5, as a pointer odd */

    .text

/* uint32_t replay_stack_paint(void): fill [sp - STACK_PROBE_BYTES, sp) with the pattern. */
    .global replay_stack_paint
    .type replay_stack_paint, %function
    .thumb_func
replay_stack_paint:
    mov     r0, sp
    ldr     r1, =STACK_PROBE_BYTES
    subs    r1, r0, r1
    ldr     r2, =STACK_PATTERN
    mov     r3, r0
1:  str     r2, [r3, #-4]!
    cmp     r3, r1
    bhi     1b
    bx      lr
    .size replay_stack_paint, . - replay_stack_paint

/* uint32_t replay_stack_used(uint32_t sp_ref): sp_ref minus the lowest overwritten address. */
    .global replay_stack_used
    .type replay_stack_used, %function
    .thumb_func
replay_stack_used:
    ldr     r1, =STACK_PROBE_BYTES
    subs    r1, r0, r1
    ldr     r2, =STACK_PATTERN
2:  cmp     r1, r0
    bhs     3f
    ldr     r3, [r1]
    cmp     r3, r2
    bne     3f
    adds    r1, r1, #4
    b       2b
3:  subs    r0, r0, r1
    bx      lr
    .size replay_stack_used, . - replay_stack_used

/* Instruction-count window markers: one instruction each, never inlined. */
    .global replay_mark_begin
    .type replay_mark_begin, %function
    .thumb_func
replay_mark_begin:
    bx      lr
    .size replay_mark_begin, . - replay_mark_begin

    .global replay_mark_end
    .type replay_mark_end, %function
    .thumb_func
replay_mark_end:
    bx      lr
    .size replay_mark_end, . - replay_mark_end

    .ltorg
