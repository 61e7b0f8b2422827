/*
 * mps2-an386.ld - link test programs for QEMU's "mps2-an386" board
 * (ARM MPS2 with the AN386 FPGA image: Cortex-M4F), semihosting via
 * newlib's rdimon (--specs=nano.specs --specs=rdimon.specs).
 *
 * QEMU's memory map for AN385/AN386 (hw/arm/mps2.c):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB   (0x00400000: mirror)
 *   0x01000000 .. 0x01003fff  block RAM, 16 KiB   (three mirrors above it)
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB (0x20400000: mirror)
 *   0x21000000 .. 0x21ffffff  PSRAM, 16 MiB       (the machine's "RAM")
 * All of them are plain RAM under QEMU; the vector table is read at 0x0.
 *
 * Layout chosen here:
 *   CODE  = SSRAM1: vector table, .text, .rodata, initialisers of .data.
 *   RAM   = PSRAM:  .data, .bss, then the heap growing up from `end`,
 *                   the stack growing down from the top (0x22000000).
 * Why everything writable is in PSRAM: newlib's rdimon crt0 asks the
 * debugger (QEMU) for SYS_HEAPINFO and sets SP to the stack base it gets,
 * which QEMU takes from its largest RAM region (PSRAM); rdimon's _sbrk
 * grows the heap from `end` up to SP.  With .bss in PSRAM too the heap is
 * one contiguous block (about 16 MiB minus .data/.bss/stack) and never
 * runs into a mirror alias of SSRAM2&3.
 */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x21000000, LENGTH = 16M
}

/* Room kept free for the stack below the top of RAM (only checked at link
 * time: data + bss must leave this much). */
__stack_size = DEFINED(__stack_size) ? __stack_size : 1M;

ENTRY(Reset_Handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text.Reset_Handler)
    *(.text*)

    KEEP(*(.init))
    KEEP(*(.fini))

    *crtbegin.o(.ctors)
    *crtbegin?.o(.ctors)
    *(EXCLUDE_FILE(*crtend?.o *crtend.o) .ctors)
    *(SORT(.ctors.*))
    *(.ctors)
    *crtbegin.o(.dtors)
    *crtbegin?.o(.dtors)
    *(EXCLUDE_FILE(*crtend?.o *crtend.o) .dtors)
    *(SORT(.dtors.*))
    *(.dtors)

    *(.rodata*)
    KEEP(*(.eh_frame*))
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE

  __exidx_start = .;
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE
  __exidx_end = .;

  . = ALIGN(4);
  __etext = .;

  /* .data lives in RAM, its initial values in CODE; Reset_Handler copies. */
  .data : AT (__etext)
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(vtable)
    *(.data*)

    . = ALIGN(4);
    PROVIDE_HIDDEN (__preinit_array_start = .);
    KEEP(*(.preinit_array))
    PROVIDE_HIDDEN (__preinit_array_end = .);

    . = ALIGN(4);
    PROVIDE_HIDDEN (__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    PROVIDE_HIDDEN (__init_array_end = .);

    . = ALIGN(4);
    PROVIDE_HIDDEN (__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    PROVIDE_HIDDEN (__fini_array_end = .);

    KEEP(*(.jcr*))
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM
  __data_load__ = LOADADDR(.data);

  /* Zeroed by newlib's crt0 (__bss_start__ .. __bss_end__). */
  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > RAM

  /* Heap: from here up to the stack (rdimon _sbrk). */
  . = ALIGN(8);
  __end__ = .;
  PROVIDE(end = .);
  PROVIDE(_end = .);

  __StackTop = ORIGIN(RAM) + LENGTH(RAM);
  __StackLimit = __StackTop - __stack_size;
  PROVIDE(__stack = __StackTop);

  ASSERT(__end__ <= __StackLimit, "mps2-an386: .data + .bss leave no room for the stack")
  ASSERT(__etext + SIZEOF(.data) <= ORIGIN(CODE) + LENGTH(CODE), "mps2-an386: code does not fit in SSRAM1")

  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}
