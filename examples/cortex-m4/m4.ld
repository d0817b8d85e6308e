/* Flash at 0x0800_0000 and SRAM at 0x2000_0000, as on an STM32F4: code and constants in flash,
   data in SRAM (the emulator maps both; nothing here depends on a particular part). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
ENTRY(_start)
SECTIONS
{
  .text : { *(.text._start) *(.text .text.*) } > FLASH
  .rodata : { *(.rodata .rodata.*) } > FLASH
  .data : { *(.data .data.*) } > RAM AT > FLASH
  .bss (NOLOAD) : { *(.bss .bss.*) *(COMMON) } > RAM
  /DISCARD/ : { *(.ARM.exidx .ARM.exidx.*) }
}
