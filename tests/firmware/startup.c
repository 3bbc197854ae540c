/*
 * Minimal Cortex-M startup for the on-target self-tests (QEMU mps2-an385 / mps2-an386).
 *
 * The vector table holds the initial stack pointer and the reset handler; every fault
 * reports itself and exits through semihosting, so a crash fails the run at once instead
 * of hanging until the timeout. The reset handler enables the FPU (when the build uses
 * one), copies .data from its load address, zeroes .bss, opens newlib's semihosting
 * stdio (librdimon) and exits with main's status.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_top[];

extern void initialise_monitor_handles(void);
int main(void);

/* semihosting calls: r0 = operation, r1 = argument block; bkpt 0xAB traps to the host */
static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

/* SYS_EXIT_EXTENDED carries the exit status to QEMU's own exit code (plain SYS_EXIT
 * would report every normal stop as 0) */
static void exit_with(uint32_t status)
{
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, status};
    for (;;) {
        semihost(SYS_EXIT_EXTENDED, block);
    }
}

/* Referenced by newlib's exit() once stdio is flushed: leave through semihosting. */
void _exit(int status)
{
    exit_with((uint32_t)status);
}

static void fault(void)
{
    semihost(SYS_WRITE0, "FAIL: processor fault (HardFault, MemManage, BusFault or UsageFault)\n");
    exit_with(134);
}

void reset_handler(void)
{
#if defined(__ARM_FP)
    /* CPACR: full access to coprocessors 10 and 11 (the FPU) before any FP instruction */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    uint32_t *src = __data_load;
    uint32_t *dst = __data_start;
    while (dst < __data_end) {
        *dst++ = *src++;
    }
    for (dst = __bss_start; dst < __bss_end; ++dst) {
        *dst = 0;
    }
    initialise_monitor_handles();
    exit(main());
}

/* initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault */
__attribute__((section(".vectors"), used)) static const void *const vectors[7] = {
    __stack_top, (const void *)reset_handler, (const void *)fault, (const void *)fault,
    (const void *)fault, (const void *)fault, (const void *)fault,
};
