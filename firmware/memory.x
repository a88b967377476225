/* QEMU's mps2-an386 (Arm's MPS2 with the AN386 image: a Cortex-M4F at
   25 MHz): 4 MB of SSRAM at 0x00000000 holds the code, 4 MB at 0x20000000
   the data. The firmware takes 64 KB of the latter, the RAM of a small
   Cortex-M4F (an STM32F4 has 128 to 192 KB): the stack is what .data and
   .bss leave of it. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 64K
}
