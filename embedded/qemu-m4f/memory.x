/* QEMU's mps2-an386 (Cortex-M4F, AN386 FPGA image), memory map from QEMU hw/arm/mps2.c and
 * `info mtree` of qemu-system-arm 7.2:
 *   0x0000_0000 .. 0x003f_ffff  ZBT SSRAM1, 4 MiB  (QEMU loads the ELF here; vector table at 0)
 *   0x2000_0000 .. 0x203f_ffff  ZBT SSRAM2&3, 4 MiB
 * Both are plain RAM in QEMU. A real Cortex-M4F part has far less RAM: the binary reports its
 * stack high-water mark and scripts/test-embedded.sh prints `size` of the ELF. The stack
 * (cortex-m-rt: from the top of RAM down, no heap, almost no statics) peaks at ~28 KB for the
 * planar checks and ~75 KB for the spatial inverse: a part with 128 KiB of RAM fits both. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
