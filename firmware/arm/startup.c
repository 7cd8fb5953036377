/* quadmpc SIL: bare-metal start-up for QEMU mps2-an386 (Cortex-M4F) with semihosting.
 *
 * Vector table at 0x0 (mps2_an386.ld), reset handler that
 *   1. enables the FPU (CPACR CP10/CP11 full access) before any floating-point code runs,
 *   2. copies .data from flash and zeroes .bss,
 *   3. opens the semihosting stdio handles (newlib rdimon: initialise_monitor_handles),
 *   4. fetches the command line over semihosting (SYS_GET_CMDLINE) into argc/argv,
 *   5. calls main() and reports its return value to QEMU (SYS_EXIT_EXTENDED), so
 *      qemu-system-arm exits with main's status.
 * Any fault prints a message on the semihosting console and exits with status 120.
 */
#include <stdint.h>
#include <stdio.h>

int main(int argc, char **argv);
void initialise_monitor_handles(void);   /* newlib librdimon */
void Reset_Handler(void);

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)

#define SYS_WRITE0 0x04
#define SYS_GET_CMDLINE 0x15
#define SYS_EXIT_EXTENDED 0x20
#define ADP_STOPPED_APPLICATION_EXIT 0x20026

#define FAULT_EXIT_STATUS 120
#define MAX_ARGS 8

static int semihost(int op, void *arg)
{
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void semihost_exit(int status)
{
    uint32_t block[2];
    block[0] = ADP_STOPPED_APPLICATION_EXIT;
    block[1] = (uint32_t)status;
    for (;;) {
        semihost(SYS_EXIT_EXTENDED, block);
    }
}

static char cmdline[512];
static char *argv_buf[MAX_ARGS + 1];

/* Split the semihosting command line (QEMU: the -kernel path, then -append's words, or the
 * -semihosting-config arg=... list) on blanks. */
static int get_args(void)
{
    struct {
        char *buf;
        int len;
    } block;
    int argc = 0;
    char *p = cmdline;
    block.buf = cmdline;
    block.len = (int)sizeof cmdline - 1;
    if (semihost(SYS_GET_CMDLINE, &block) != 0) {
        return 0;
    }
    cmdline[block.len < 0 ? 0 : block.len] = '\0';
    while (*p != '\0' && argc < MAX_ARGS) {
        while (*p == ' ' || *p == '\t') {
            *p++ = '\0';
        }
        if (*p == '\0') {
            break;
        }
        argv_buf[argc++] = p;
        while (*p != '\0' && *p != ' ' && *p != '\t') {
            ++p;
        }
    }
    argv_buf[argc] = 0;
    return argc;
}

void Reset_Handler(void)
{
    const uint32_t *src = &_sidata;
    uint32_t *dst;
    int rc;

    SCB_CPACR |= (0xFu << 20);           /* CP10, CP11: full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    /* Linker-script symbols delimit the sections; compare them as addresses. */
    for (dst = &_sdata; (uintptr_t)dst < (uintptr_t)&_edata;) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; (uintptr_t)dst < (uintptr_t)&_ebss;) {
        *dst++ = 0;
    }
    initialise_monitor_handles();
    {
        const int argc = get_args();
        rc = main(argc, argv_buf);
    }
    fflush(0);
    semihost_exit(rc);
}

static void Fault_Handler(void)
{
    semihost(SYS_WRITE0, (void *)"quadmpc SIL: CPU fault (HardFault/MemManage/BusFault/UsageFault/NMI)\n");
    semihost_exit(FAULT_EXIT_STATUS);
}

/* Cortex-M4 system exceptions; the replay uses no peripheral interrupts. */
__attribute__((section(".isr_vector"), used))
static void (*const vector_table[16])(void) = {
    (void (*)(void))(&_estack),  /* initial SP */
    Reset_Handler,
    Fault_Handler,               /* NMI */
    Fault_Handler,               /* HardFault */
    Fault_Handler,               /* MemManage */
    Fault_Handler,               /* BusFault */
    Fault_Handler,               /* UsageFault */
    0, 0, 0, 0,
    Fault_Handler,               /* SVCall */
    Fault_Handler,               /* DebugMonitor */
    0,
    Fault_Handler,               /* PendSV */
    Fault_Handler,               /* SysTick */
};
