// The regulator/valve board's state machine: request handling, clamps, the per-section
// chamber-switching sequence, the link watchdog, the boot vent (docs/protocol.md section 4).
//
// A line-by-line port of crates/ancf-hw/src/device.rs (the Rust device model the host-side
// fault tests run against): same states, same integer arithmetic, same millisecond clock
// with wrap-around. Plain C++, no Arduino dependency: the sketch feeds it bytes and millis()
// and copies its outputs to the pins; scripts/test-firmware.sh runs the session vectors of
// docs/protocol-vectors.txt through it on the host.
#ifndef ANCF_DEVICE_H
#define ANCF_DEVICE_H

#include "ancf_protocol.h"

namespace ancf {

const uint16_t WATCHDOG_MIN_MS = 50;
const uint16_t WATCHDOG_MAX_MS = 5000;

struct DeviceConfig {
  uint8_t sections;              // 1..8 (the Nano drives 2)
  uint16_t max_hpa;              // the device's own limit: every target is clamped to +-this
  uint16_t default_watchdog_ms;  // link watchdog when HELLO asks for 0
  uint8_t firmware[3];           // major, minor, patch
  uint16_t vent_ms;              // chamber exhausting through its zeroed regulator
  uint16_t deadtime_ms;          // both valves closed (break before make)
  uint16_t settle_ms;            // a valve opening, at setpoint 0
};

enum Phase { PHASE_IDLE = 0, PHASE_OPENING = 1, PHASE_ACTIVE = 2, PHASE_VENTING = 3, PHASE_SWITCHING = 4 };

enum ResetCause { RESET_POWER_ON, RESET_WATCHDOG, RESET_BROWNOUT };

struct Channel {
  int16_t target;     // signed, clamped, hPa
  uint16_t output;    // regulator setpoint now, hPa
  uint8_t phase;
  uint8_t valve;      // open valve: 0 none, 1 chamber 1, 2 chamber 2
  uint32_t until;     // end of the timed phase, ms
  uint8_t boot_vent;  // chambers still to vent after a reset (bit 0 chamber 1, bit 1 chamber 2)
  bool vent_only;     // the venting valve was opened to vent, not after pressurising
};

class Device {
 public:
  // Out of reset at `now`: setpoints 0, valves closed, disarmed, boot vent pending.
  void begin(const DeviceConfig& cfg, uint32_t now, ResetCause cause);
  // Feeds a received byte; when it completes a valid request, writes the reply frame into
  // `out` (MAX_WIRE bytes) and returns its length, else returns 0.
  size_t on_byte(uint8_t byte, uint32_t now, uint8_t* out);
  // Steps the watchdog and the switching sequences, once per millisecond (repeated calls
  // with the same `now` do nothing).
  void tick(uint32_t now);

  uint8_t sections() const { return cfg_.sections; }
  bool armed() const { return armed_; }
  uint16_t output_hpa(uint8_t i) const { return i < cfg_.sections ? ch_[i].output : 0; }
  int16_t target_hpa(uint8_t i) const { return i < MAX_SECTIONS ? ch_[i].target : 0; }
  uint8_t valve(uint8_t i) const { return i < cfg_.sections ? ch_[i].valve : 0; }
  // Bit 2i: section i chamber 1; bit 2i+1: chamber 2.
  uint16_t valves() const;
  uint16_t faults() const { return faults_; }

 private:
  // Handles a valid request; writes the reply payload, returns its kind.
  uint8_t handle(const Frame& f, uint8_t* payload, size_t* len);
  uint8_t refuse(uint8_t code, uint8_t detail, uint8_t* payload, size_t* len);
  void vent_all();
  void step(Channel& c, uint32_t now);

  DeviceConfig cfg_;
  FrameDecoder rx_;
  Frame frame_;
  bool armed_;
  uint16_t watchdog_ms_;
  uint32_t last_valid_ms_;
  uint16_t faults_;
  uint16_t watchdog_trips_;
  uint16_t bad_frames_;
  bool stepped_;
  uint32_t last_step_;
  Channel ch_[MAX_SECTIONS];
};

}  // namespace ancf

#endif
