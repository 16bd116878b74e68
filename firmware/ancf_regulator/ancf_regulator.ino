// ancf regulator/valve board: an Arduino Nano between the host (USB serial, the protocol of
// docs/protocol.md) and, per section, one SMC ITV1050 electro-pneumatic regulator (analog
// setpoint from Timer1 PWM) and two solenoid valves on relays (which chamber gets the
// pressure). The protocol and the state machine are in ancf_protocol.cpp and
// ancf_device.cpp (host-tested); this file only wires them to the pins:
// - outputs safe first: relays released and setpoint pins low before anything else;
// - the link watchdog and the clamps live in the device code; the MCU's hardware watchdog
//   (250 ms) resets a hung firmware, which then boots vented and reports the reset;
// - outputs are applied setpoint-decreases first, then valves, then setpoint-increases, so
//   that even within one pass no valve moves under a rising pressure.
#include <avr/io.h>
#include <avr/wdt.h>

#include "ancf_config.h"
#include "ancf_device.h"

static const uint8_t SECTIONS = 2;  // Timer1 has two PWM channels
static const uint16_t PWM_STEPS = 4096;  // 12 bits: 16 MHz / 4096 = 3.9 kHz

// ---- Setpoint scaling, all at compile time --------------------------------------------
static constexpr double COUNTS_PER_KPA =
    PWM_STEPS * ANCF_ITV_INPUT_FULL_SCALE_V / (ANCF_ITV_FULL_SCALE_KPA * ANCF_DRIVE_GAIN * ANCF_VCC_V);
static_assert(ANCF_MAX_KPA <= ANCF_ITV_FULL_SCALE_KPA, "ANCF_MAX_KPA is above the regulator's range");
static_assert((ANCF_MAX_KPA * ANCF_TRIM_GAIN_1 + ANCF_TRIM_OFFSET_KPA_1) * COUNTS_PER_KPA <= PWM_STEPS,
              "section 1: ANCF_MAX_KPA needs more than the PWM's full scale (raise ANCF_DRIVE_GAIN)");
static_assert((ANCF_MAX_KPA * ANCF_TRIM_GAIN_2 + ANCF_TRIM_OFFSET_KPA_2) * COUNTS_PER_KPA <= PWM_STEPS,
              "section 2: ANCF_MAX_KPA needs more than the PWM's full scale (raise ANCF_DRIVE_GAIN)");
// Q16 fixed point: counts = (hPa * K + O) / 65536 (no float code in the firmware).
static constexpr int32_t Q16 = 65536;
static const int32_t K_HPA[SECTIONS] = {
    (int32_t)(COUNTS_PER_KPA / 10.0 * ANCF_TRIM_GAIN_1 * Q16 + 0.5),
    (int32_t)(COUNTS_PER_KPA / 10.0 * ANCF_TRIM_GAIN_2 * Q16 + 0.5)};
static const int32_t O_Q16[SECTIONS] = {
    (int32_t)(ANCF_TRIM_OFFSET_KPA_1 * COUNTS_PER_KPA * Q16),
    (int32_t)(ANCF_TRIM_OFFSET_KPA_2 * COUNTS_PER_KPA * Q16)};

static uint16_t counts_of(uint16_t hpa, uint8_t s) {
  if (hpa == 0) return 0;  // vent: exactly 0 V, whatever the trim offset
  int32_t c = ((int32_t)hpa * K_HPA[s] + O_Q16[s] + Q16 / 2) >> 16;
  if (c < 0) return 0;
  if (c > (int32_t)PWM_STEPS) return PWM_STEPS;
  return (uint16_t)c;
}

// ---- Pins ----------------------------------------------------------------------------------
static const uint8_t VALVE_PIN[SECTIONS][2] = {{ANCF_PIN_S1_CHAMBER1, ANCF_PIN_S1_CHAMBER2},
                                               {ANCF_PIN_S2_CHAMBER1, ANCF_PIN_S2_CHAMBER2}};

static void valve_write(uint8_t pin, bool open) {
  digitalWrite(pin, (open != (ANCF_RELAY_ACTIVE_LOW != 0)) ? HIGH : LOW);
}

// Fast PWM with TOP = ICR1 (mode 14). A count of 0 disconnects the pin from the timer and
// drives it low: fast PWM would still emit a one-clock spike per period at OCR1x = 0.
static void pwm_write(uint8_t s, uint16_t counts) {
  if (s == 0) {
    if (counts == 0) {
      TCCR1A &= (uint8_t)~_BV(COM1A1);
      PORTB &= (uint8_t)~_BV(PB1);
    } else {
      OCR1A = counts - 1;
      TCCR1A |= _BV(COM1A1);
    }
  } else {
    if (counts == 0) {
      TCCR1A &= (uint8_t)~_BV(COM1B1);
      PORTB &= (uint8_t)~_BV(PB2);
    } else {
      OCR1B = counts - 1;
      TCCR1A |= _BV(COM1B1);
    }
  }
}

// ---- Reset cause ---------------------------------------------------------------------------
// Optiboot (the current Nano bootloader) clears MCUSR and leaves its value in r2: keep it
// before the C runtime starts. Without a bootloader MCUSR itself still holds it.
uint8_t ancf_reset_flags __attribute__((section(".noinit")));
void ancf_save_reset_flags(void) __attribute__((naked, used, section(".init0")));
void ancf_save_reset_flags(void) { __asm__ __volatile__("sts %0, r2\n" : "=m"(ancf_reset_flags) :); }

static ancf::Device device;
static uint8_t tx[ancf::MAX_WIRE];
static uint16_t shown_counts[SECTIONS];
static uint8_t shown_valve[SECTIONS];

static void apply_outputs() {
  uint16_t want[SECTIONS];
  for (uint8_t s = 0; s < SECTIONS; s++) {
    want[s] = counts_of(device.output_hpa(s), s);
    if (want[s] < shown_counts[s]) {  // 1. pressure down
      pwm_write(s, want[s]);
      shown_counts[s] = want[s];
    }
  }
  for (uint8_t s = 0; s < SECTIONS; s++) {  // 2. valves: close before open
    uint8_t v = device.valve(s);
    if (v != shown_valve[s]) {
      valve_write(VALVE_PIN[s][0], false);
      valve_write(VALVE_PIN[s][1], false);
      if (v != 0) valve_write(VALVE_PIN[s][v - 1], true);
      shown_valve[s] = v;
    }
  }
  for (uint8_t s = 0; s < SECTIONS; s++) {
    if (want[s] > shown_counts[s]) {  // 3. pressure up
      pwm_write(s, want[s]);
      shown_counts[s] = want[s];
    }
  }
  digitalWrite(ANCF_PIN_LED, device.armed() ? HIGH : LOW);
}

void setup() {
  uint8_t flags = MCUSR;
  MCUSR = 0;
  wdt_disable();
  if (flags == 0) flags = ancf_reset_flags;

  // Safe outputs before anything else: the level is set before the pin becomes an output,
  // so a relay never clicks on at boot.
  for (uint8_t s = 0; s < SECTIONS; s++) {
    for (uint8_t k = 0; k < 2; k++) {
      valve_write(VALVE_PIN[s][k], false);
      pinMode(VALVE_PIN[s][k], OUTPUT);
    }
    shown_valve[s] = 0;
    shown_counts[s] = 0;
  }
  digitalWrite(9, LOW);
  digitalWrite(10, LOW);
  pinMode(9, OUTPUT);
  pinMode(10, OUTPUT);
  TCCR1A = _BV(WGM11);
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS10);
  ICR1 = PWM_STEPS - 1;
  pinMode(ANCF_PIN_LED, OUTPUT);

  Serial.begin(ANCF_BAUD);

  ancf::ResetCause cause = ancf::RESET_POWER_ON;
  if (!(flags & _BV(PORF))) {
    if (flags & _BV(WDRF)) {
      cause = ancf::RESET_WATCHDOG;
    } else if (flags & _BV(BORF)) {
      cause = ancf::RESET_BROWNOUT;
    }
  }
  ancf::DeviceConfig cfg;
  cfg.sections = SECTIONS;
  cfg.max_hpa = (uint16_t)(ANCF_MAX_KPA * 10);
  cfg.default_watchdog_ms = ANCF_WATCHDOG_MS;
  cfg.firmware[0] = ANCF_FW_MAJOR;
  cfg.firmware[1] = ANCF_FW_MINOR;
  cfg.firmware[2] = ANCF_FW_PATCH;
  cfg.vent_ms = ANCF_VENT_MS;
  cfg.deadtime_ms = ANCF_DEADTIME_MS;
  cfg.settle_ms = ANCF_SETTLE_MS;
  device.begin(cfg, millis(), cause);

#if ANCF_MCU_WATCHDOG
  // The MCU's own watchdog: if loop() stops running, the board resets and boots vented.
  wdt_enable(WDTO_250MS);
#endif
}

void loop() {
  wdt_reset();
  const uint32_t now = millis();
  // Only the bytes already there: the loop keeps its pace whatever the host sends.
  for (int n = Serial.available(); n > 0; n--) {
    size_t len = device.on_byte((uint8_t)Serial.read(), now, tx);
    if (len) Serial.write(tx, len);
  }
  device.tick(now);
  apply_outputs();
}
