/* qemu's mps2-an500 (Cortex-M7): 4 MB SSRAM at 0x00000000 for code and read-only data (where the
 * vector table must be), 4 MB SSRAM at 0x20000000 for data, bss and the stack. */
MEMORY
{
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rw) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(ResetHandler)
SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text*)
    *(.rodata*)
    . = ALIGN(8);
    __init_array_start = .;
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  . = ALIGN(8);
  __data_load = .;
  .data : AT(__data_load)
  {
    __data_start = .;
    *(.data*)
    . = ALIGN(8);
    __data_end = .;
  } > DATA
  .bss (NOLOAD) :
  {
    __bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > DATA
  __stack_top = ORIGIN(DATA) + LENGTH(DATA);
}
