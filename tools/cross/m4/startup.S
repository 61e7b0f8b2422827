/*
 * startup.S - vector table and reset handler for QEMU "mps2-an386"
 * (Cortex-M4F), used only to run the test programs under qemu-system-arm
 * with newlib's rdimon semihosting start-up (--specs=rdimon.specs).
 *
 * Reset_Handler: enable the FPU (CPACR: CP10 and CP11 full access) before
 * any floating-point instruction can run, copy .data's initial values from
 * CODE to RAM, then jump to newlib's _start (rdimon-crt0: SYS_HEAPINFO, SP,
 * zero .bss, initialise_monitor_handles, constructors, main, exit).
 *
 * Faults (HardFault, MemManage, BusFault, UsageFault, NMI, stray IRQs)
 * print the exception number and the stacked PC over semihosting and stop
 * QEMU with SYS_EXIT(ADP_Stopped_RunTimeErrorUnknown) -> exit status 1,
 * so a crashing test fails at once instead of hanging until the timeout.
 */
    .syntax unified
    .cpu cortex-m4
    .fpu fpv4-sp-d16
    .thumb

    .section .isr_vector, "a", %progbits
    .align 2
    .global __isr_vector
__isr_vector:
    .word __StackTop            /* 0: initial MSP */
    .word Reset_Handler         /* 1: reset */
    .word Fault_Handler         /* 2: NMI */
    .word Fault_Handler         /* 3: HardFault */
    .word Fault_Handler         /* 4: MemManage */
    .word Fault_Handler         /* 5: BusFault */
    .word Fault_Handler         /* 6: UsageFault */
    .word 0, 0, 0, 0            /* 7-10: reserved */
    .word Fault_Handler         /* 11: SVCall */
    .word Fault_Handler         /* 12: DebugMonitor */
    .word 0                     /* 13: reserved */
    .word Fault_Handler         /* 14: PendSV */
    .word Fault_Handler         /* 15: SysTick */
    .rept 32                    /* 16-47: external IRQs (AN386: 32) */
    .word Fault_Handler
    .endr
    .size __isr_vector, . - __isr_vector

    .section .text.Reset_Handler, "ax", %progbits
    .align 2
    .global Reset_Handler
    .thumb_func
    .type Reset_Handler, %function
Reset_Handler:
    /* CPACR (0xE000ED88) |= 0xF << 20: CP10, CP11 full access. */
    ldr     r0, =0xE000ED88
    ldr     r1, [r0]
    orr     r1, r1, #(0xF << 20)
    str     r1, [r0]
    dsb
    isb

    /* Copy .data initialisers (word aligned by the linker script). */
    ldr     r0, =__data_load__
    ldr     r1, =__data_start__
    ldr     r2, =__data_end__
1:  cmp     r1, r2
    bhs     2f
    ldr     r3, [r0], #4
    str     r3, [r1], #4
    b       1b
2:
    /* newlib rdimon crt0: sets SP, clears .bss, runs main, exits. */
    b       _start
    .pool
    .size Reset_Handler, . - Reset_Handler

    .section .text.Fault_Handler, "ax", %progbits
    .align 2
    .global Fault_Handler
    .thumb_func
    .type Fault_Handler, %function
Fault_Handler:
    tst     lr, #4
    ite     eq
    mrseq   r4, msp
    mrsne   r4, psp
    ldr     r5, [r4, #24]       /* stacked PC */
    mrs     r6, ipsr            /* exception number */
    ldr     r0, =__StackTop     /* a known good stack for the report */
    mov     sp, r0

    movs    r0, #0x04           /* SYS_WRITE0 */
    ldr     r1, =fault_msg_exc
    bkpt    0xab
    mov     r0, r6
    bl      fault_put_hex
    movs    r0, #0x04
    ldr     r1, =fault_msg_pc
    bkpt    0xab
    mov     r0, r5
    bl      fault_put_hex
    movs    r0, #0x04
    ldr     r1, =fault_msg_end
    bkpt    0xab

    movs    r0, #0x18           /* SYS_EXIT */
    ldr     r1, =0x20023        /* ADP_Stopped_RunTimeErrorUnknown */
    bkpt    0xab
3:  b       3b
    .pool
    .size Fault_Handler, . - Fault_Handler

/* fault_put_hex(r0): eight hex digits over SYS_WRITEC. */
    .thumb_func
    .type fault_put_hex, %function
fault_put_hex:
    push    {r4, r5, r6, lr}
    mov     r4, r0
    movs    r5, #28
4:  lsr     r6, r4, r5
    and     r6, r6, #0xf
    cmp     r6, #10
    ite     lo
    addlo   r6, r6, #0x30       /* '0' */
    addhs   r6, r6, #0x57       /* 'a' - 10 */
    sub     sp, sp, #8
    strb    r6, [sp]
    movs    r0, #0x03           /* SYS_WRITEC */
    mov     r1, sp
    bkpt    0xab
    add     sp, sp, #8
    subs    r5, r5, #4
    bpl     4b
    pop     {r4, r5, r6, pc}
    .size fault_put_hex, . - fault_put_hex

    .section .rodata.fault_msg, "a", %progbits
fault_msg_exc:
    .asciz "\n*** Cortex-M4F fault: exception 0x"
fault_msg_pc:
    .asciz ", stacked PC 0x"
fault_msg_end:
    .asciz " (test aborted)\n"
