/* SPDX-License-Identifier: MIT
 * QEMU's mps2-an386 (Cortex-M4 with FPU): the whole program in the 4 MB SSRAM at 0x0, where
 * the core reads its vector table at reset. Only for the optional semihosting run of
 * benchmarks/mcu (POISE_MCU_QEMU); the measured ELF uses the toolchain's default script.
 * The names with underscores are the ones newlib's crt0 and libgloss expect. */
ENTRY(poise_reset_handler)

MEMORY
{
  ram (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
}

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > ram

  .text :
  {
    *(.text .text.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > ram

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > ram
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > ram

  .preinit_array :
  {
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array))
    PROVIDE_HIDDEN(__preinit_array_end = .);
  } > ram
  .init_array :
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > ram
  .fini_array :
  {
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    PROVIDE_HIDDEN(__fini_array_end = .);
  } > ram

  /* Loaded in place (RAM), so no copy from flash is needed. */
  .data : { *(.data .data.*) . = ALIGN(8); } > ram

  .bss (NOLOAD) :
  {
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > ram

  end = .;
  PROVIDE(_end = .);
  PROVIDE(__end__ = .);
  /* The stack grows down from the end of the SSRAM; the heap (unused) starts at `end`. */
  __stack = ORIGIN(ram) + LENGTH(ram);
  poise_stack_top = __stack;
}
