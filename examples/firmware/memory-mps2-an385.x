/* MPS2 AN385 and AN386 (Cortex-M3 and Cortex-M4F; QEMU machines `mps2-an385` and
   `mps2-an386`, one memory map): 4 MB of SSRAM at 0 for code and 4 MB at 0x20000000 for
   data. The firmware is held to the micro:bit's budget anyway (run.sh). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
