// SPDX-License-Identifier: MIT
// Reset handler and vector table for QEMU's mps2-an386 (benchmarks/mcu/qemu/mps2_an386.ld),
// used only by the optional semihosting run (POISE_MCU_QEMU). The reset handler enables the
// FPU and hands over to newlib's crt0 (rdimon.specs), which zeroes .bss, sets up the stack
// and the semihosting I/O, runs the constructors, calls main and exits through semihosting
// with main's return value.

#include <cstdint>
#include <cstdlib>

extern "C" {
void _start();  // newlib's crt0 entry (rdimon-crt0.o)
[[noreturn]] void poise_reset_handler() noexcept;
[[noreturn]] void poise_fault_handler() noexcept;
}

// Initial stack pointer, reset handler, then every other exception to the fault handler
// (the linker sets the Thumb bit of the handler addresses).
asm(".pushsection .vectors, \"a\", %progbits\n"
    "  .word poise_stack_top\n"
    "  .word poise_reset_handler\n"
    "  .rept 14\n"
    "  .word poise_fault_handler\n"
    "  .endr\n"
    ".popsection\n");

extern "C" [[noreturn]] void poise_reset_handler() noexcept {
  // CPACR: full access to CP10 and CP11 (the FPU) before the first floating-point instruction.
  volatile std::uint32_t& cpacr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  cpacr = cpacr | (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");
  _start();
  for (;;) {
  }
}

extern "C" [[noreturn]] void poise_fault_handler() noexcept { std::_Exit(70); }
