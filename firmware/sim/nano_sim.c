/* Runs the firmware ELF on a simulated ATmega328P (simavr) at 16 MHz, in real time, with
 * UART0 on a pseudo-terminal, and logs the board's outputs. For the end-to-end test of
 * scripts/test-firmware.sh: the real firmware, the real host client, a pty between them.
 *
 *   nano_sim FIRMWARE.elf SECONDS
 *
 * stdout, one line each, flushed:
 *   pty /dev/pts/N                     the port to open (simavr also links /tmp/simavr-uart0)
 *   out T_MS D9 D10 VALVES             on every change: Timer1 counts driving D9 and D10
 *                                      (0 = pin held low), valves open as a bit set (bit 2i:
 *                                      section i+1 chamber 1, bit 2i+1 chamber 2; relays
 *                                      active low on D4..D7, as in ancf_config.h)
 *   t T_MS                             every 100 ms of simulated time (to relate it to the wall clock)
 *   end T_MS
 * Needs libsimavr-dev and libsimavrparts1 (Debian): gcc -I/usr/include/simavr nano_sim.c -lsimavr -lsimavrparts -lelf -lpthread -lutil
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "parts/uart_pty.h"
#include "sim_avr.h"
#include "sim_elf.h"

/* ATmega328P data-space addresses. */
#define PINB_ 0x23
#define PORTB_ 0x25
#define DDRD_ 0x2A
#define PORTD_ 0x2B
#define TCCR1A_ 0x80
#define OCR1AL_ 0x88
#define OCR1AH_ 0x89
#define OCR1BL_ 0x8A
#define OCR1BH_ 0x8B

static volatile sig_atomic_t stop = 0;
static void on_signal(int s) {
  (void)s;
  stop = 1;
}

static double wall_ms(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s FIRMWARE.elf SECONDS\n", argv[0]);
    return 2;
  }
  double seconds = atof(argv[2]);
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(argv[1], &fw) != 0) {
    fprintf(stderr, "cannot read %s\n", argv[1]);
    return 1;
  }
  strcpy(fw.mmcu, "atmega328p");
  fw.frequency = 16000000;
  avr_t* avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) return 1;
  avr_init(avr);
  avr_load_firmware(avr, &fw);
  avr->log = 0;

  static uart_pty_t pty;
  uart_pty_init(avr, &pty);
  uart_pty_connect(&pty, '0');
  printf("pty %s\n", pty.pty.slavename);
  fflush(stdout);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);

  const avr_cycle_count_t per_ms = avr->frequency / 1000;
  double start = wall_ms();
  long last_d9 = -1, last_d10 = -1, last_valves = -1;
  avr_cycle_count_t next_check = per_ms;
  while (!stop) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "simavr: cpu stopped (%d)\n", state);
      break;
    }
    if (avr->cycle < next_check) continue;
    next_check += per_ms;
    double sim_ms = (double)avr->cycle / per_ms;
    uint8_t tccr1a = avr->data[TCCR1A_];
    long d9 = (tccr1a & 0x80) ? (avr->data[OCR1AL_] | (avr->data[OCR1AH_] << 8)) + 1 : 0;
    long d10 = (tccr1a & 0x20) ? (avr->data[OCR1BL_] | (avr->data[OCR1BH_] << 8)) + 1 : 0;
    uint8_t ddr = avr->data[DDRD_], port = avr->data[PORTD_];
    long valves = 0;
    for (int k = 0; k < 4; k++) {
      int pin = 4 + k;
      if ((ddr & (1 << pin)) && !(port & (1 << pin))) valves |= 1 << k;
    }
    if (d9 != last_d9 || d10 != last_d10 || valves != last_valves) {
      printf("out %.0f %ld %ld %lx\n", sim_ms, d9, d10, valves);
      fflush(stdout);
      last_d9 = d9;
      last_d10 = d10;
      last_valves = valves;
    }
    if ((avr->cycle / per_ms) % 100 == 0) {
      printf("t %.0f\n", sim_ms);
      fflush(stdout);
    }
    if (sim_ms >= seconds * 1e3) break;
    /* Real time: never run ahead of the wall clock. */
    double ahead = sim_ms - (wall_ms() - start);
    if (ahead > 1.0) {
      if (ahead > 100.0) ahead = 100.0;
      struct timespec ts = {0, (long)(ahead * 1e6)};
      nanosleep(&ts, 0);
    }
  }
  printf("end %.0f\n", (double)avr->cycle / per_ms);
  fflush(stdout);
  /* Not uart_pty_stop(): it joins a thread blocked in select(); the OS closes the pty. */
  _exit(0);
}
