// See ancf_device.h. Keep in step with crates/ancf-hw/src/device.rs.
#include "ancf_device.h"

namespace ancf {

static void put16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}

static uint16_t get16(const uint8_t* p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }

static void sat_inc(uint16_t* v) {
  if (*v != 0xFFFF) (*v)++;
}

// The chamber a signed target needs: 1 for +, 2 for -, 0 for zero.
static uint8_t chamber_of(int16_t t) { return t > 0 ? 1 : (t < 0 ? 2 : 0); }

// `now` is at or past `until`, with wrap-around.
static bool reached(uint32_t now, uint32_t until) { return (int32_t)(now - until) >= 0; }

static uint16_t clamp16(uint16_t v, uint16_t lo, uint16_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

void Device::begin(const DeviceConfig& cfg, uint32_t now, ResetCause cause) {
  cfg_ = cfg;
  if (cfg_.sections < 1) cfg_.sections = 1;
  if (cfg_.sections > MAX_SECTIONS) cfg_.sections = MAX_SECTIONS;
  if (cfg_.max_hpa > 32767) cfg_.max_hpa = 32767;
  cfg_.default_watchdog_ms = clamp16(cfg_.default_watchdog_ms, WATCHDOG_MIN_MS, WATCHDOG_MAX_MS);
  rx_.reset();
  armed_ = false;
  watchdog_ms_ = cfg_.default_watchdog_ms;
  last_valid_ms_ = now;
  faults_ = cause == RESET_WATCHDOG ? FAULT_RESET_WATCHDOG
            : cause == RESET_BROWNOUT ? FAULT_RESET_BROWNOUT
                                      : 0;
  watchdog_trips_ = 0;
  bad_frames_ = 0;
  stepped_ = false;
  last_step_ = 0;
  // A reset has just closed every valve: wait the dead time, then vent each chamber through
  // its regulator, which is at zero.
  for (uint8_t i = 0; i < MAX_SECTIONS; i++) {
    Channel& c = ch_[i];
    c.target = 0;
    c.output = 0;
    c.phase = PHASE_SWITCHING;
    c.valve = 0;
    c.until = now + cfg_.deadtime_ms;
    c.boot_vent = 0x03;
    c.vent_only = false;
  }
}

uint16_t Device::valves() const {
  uint16_t v = 0;
  for (uint8_t i = 0; i < cfg_.sections; i++) {
    if (ch_[i].valve != 0) v |= (uint16_t)1 << (2 * i + (ch_[i].valve - 1));
  }
  return v;
}

size_t Device::on_byte(uint8_t byte, uint32_t now, uint8_t* out) {
  FrameResult r = rx_.push(byte, &frame_);
  if (r == FRAME_NONE) return 0;
  if (r == FRAME_TOO_LONG || r == FRAME_BAD) {
    sat_inc(&bad_frames_);
    faults_ |= r == FRAME_TOO_LONG ? FAULT_RX_OVERFLOW : FAULT_BAD_FRAME;
    return 0;
  }
  // A reply (ours echoed by a loop-back, or another device's) is not a request: answering it
  // could start an endless exchange. Ignored; it does not feed the watchdog either.
  if (frame_.kind & KIND_REPLY) return 0;
  last_valid_ms_ = now;
  uint8_t payload[MAX_PAYLOAD];
  size_t len = 0;
  uint8_t kind = handle(frame_, payload, &len);
  return frame_encode(kind, frame_.seq, payload, len, out);
}

uint8_t Device::refuse(uint8_t code, uint8_t detail, uint8_t* payload, size_t* len) {
  faults_ |= FAULT_BAD_REQUEST;
  payload[0] = code;
  payload[1] = detail;
  *len = 2;
  return KIND_ERROR;
}

void Device::vent_all() {
  for (uint8_t i = 0; i < MAX_SECTIONS; i++) ch_[i].target = 0;
}

uint8_t Device::handle(const Frame& f, uint8_t* p, size_t* len) {
  const uint8_t n = cfg_.sections;
  *len = 0;
  switch (f.kind) {
    case KIND_HELLO: {
      if (f.len != 3) return refuse(ERR_BAD_LENGTH, 3, p, len);
      if (f.payload[0] != PROTOCOL_VERSION) return refuse(ERR_UNSUPPORTED_VERSION, PROTOCOL_VERSION, p, len);
      // A new session never inherits the last one's pressures.
      vent_all();
      uint16_t want = get16(f.payload + 1);
      watchdog_ms_ = want == 0 ? cfg_.default_watchdog_ms : clamp16(want, WATCHDOG_MIN_MS, WATCHDOG_MAX_MS);
      p[0] = PROTOCOL_VERSION;
      p[1] = cfg_.firmware[0];
      p[2] = cfg_.firmware[1];
      p[3] = cfg_.firmware[2];
      p[4] = n;
      put16(p + 5, cfg_.max_hpa);
      put16(p + 7, watchdog_ms_);
      put16(p + 9, faults_);
      *len = 11;
      faults_ = 0;
      armed_ = true;
      return KIND_HELLO | KIND_REPLY;
    }
    case KIND_SET_PRESSURES: {
      if (f.len != 2 * n) return refuse(ERR_BAD_LENGTH, (uint8_t)(2 * n), p, len);
      if (!armed_) return refuse(ERR_NOT_ARMED, 0, p, len);
      const int16_t max = (int16_t)cfg_.max_hpa;
      for (uint8_t i = 0; i < n; i++) {
        int16_t v = (int16_t)get16(f.payload + 2 * i);
        int16_t t = v;
        if (v > max) {
          faults_ |= FAULT_CLAMPED;
          t = max;
        } else if (v < -max) {
          faults_ |= FAULT_CLAMPED;
          t = (int16_t)-max;
        }
        ch_[i].target = t;
        put16(p + 2 * i, (uint16_t)t);
      }
      *len = 2 * n;
      return KIND_SET_PRESSURES | KIND_REPLY;
    }
    case KIND_VENT_ALL:
      if (f.len != 0) return refuse(ERR_BAD_LENGTH, 0, p, len);
      vent_all();
      return KIND_VENT_ALL | KIND_REPLY;
    case KIND_GET_STATUS: {
      if (f.len != 0) return refuse(ERR_BAD_LENGTH, 0, p, len);
      p[0] = armed_ ? 1 : 0;
      put16(p + 1, faults_);
      put16(p + 3, watchdog_trips_);
      put16(p + 5, bad_frames_);
      put16(p + 7, valves());
      p[9] = n;
      size_t at = 10;
      for (uint8_t i = 0; i < n; i++) {
        put16(p + at, (uint16_t)ch_[i].target);
        put16(p + at + 2, ch_[i].output);
        p[at + 4] = ch_[i].phase;
        at += 5;
      }
      *len = at;
      return KIND_GET_STATUS | KIND_REPLY;
    }
    case KIND_HEARTBEAT:
      if (f.len != 0) return refuse(ERR_BAD_LENGTH, 0, p, len);
      p[0] = armed_ ? 1 : 0;
      put16(p + 1, faults_);
      *len = 3;
      return KIND_HEARTBEAT | KIND_REPLY;
    default:
      return refuse(ERR_UNKNOWN_KIND, f.kind, p, len);
  }
}

void Device::tick(uint32_t now) {
  if (stepped_ && now == last_step_) return;
  stepped_ = true;
  last_step_ = now;
  if (armed_ && (uint32_t)(now - last_valid_ms_) >= watchdog_ms_) {
    armed_ = false;
    faults_ |= FAULT_WATCHDOG;
    sat_inc(&watchdog_trips_);
    vent_all();
  }
  for (uint8_t i = 0; i < cfg_.sections; i++) step(ch_[i], now);
}

// One section's switching sequence: the only place where valves and setpoints change.
void Device::step(Channel& c, uint32_t now) {
  const uint8_t want = chamber_of(c.target);
  const uint16_t magnitude = c.target < 0 ? (uint16_t)(-(int32_t)c.target) : (uint16_t)c.target;
  switch (c.phase) {
    case PHASE_IDLE:
      c.output = 0;
      c.valve = 0;
      if (want != 0) {
        // Idle comes only after a full dead time (or the boot one): open at once; the
        // setpoint waits for the valve to settle.
        c.valve = want;
        c.boot_vent &= (uint8_t)~want;
        c.phase = PHASE_OPENING;
        c.until = now + cfg_.settle_ms;
      } else if (c.boot_vent != 0) {
        // After a reset: open one chamber at a time to the zeroed regulator.
        uint8_t chamber = (c.boot_vent & 1) ? 1 : 2;
        c.boot_vent &= (uint8_t)~chamber;
        c.valve = chamber;
        c.phase = PHASE_VENTING;
        c.vent_only = true;
        c.until = now + cfg_.vent_ms;
      }
      break;
    case PHASE_OPENING:
      c.output = 0;
      if (want != c.valve) {
        // The setpoint was 0 all along: nothing to vent, close at once.
        c.valve = 0;
        c.phase = PHASE_SWITCHING;
        c.until = now + cfg_.deadtime_ms;
      } else if (reached(now, c.until)) {
        c.phase = PHASE_ACTIVE;
        c.output = magnitude;
      }
      break;
    case PHASE_ACTIVE:
      if (want == c.valve) {
        c.output = magnitude;
      } else {
        c.output = 0;
        c.phase = PHASE_VENTING;
        c.vent_only = false;
        c.until = now + cfg_.vent_ms;
      }
      break;
    case PHASE_VENTING:
      if (want == c.valve && c.vent_only) {
        // Opened only to vent: treat it as opening, so the setpoint still waits to settle.
        c.phase = PHASE_OPENING;
        c.until = c.until - cfg_.vent_ms + cfg_.settle_ms;
      } else if (want == c.valve) {
        // Same chamber again while it exhausts: its valve is still open.
        c.phase = PHASE_ACTIVE;
        c.output = magnitude;
      } else if (reached(now, c.until)) {
        c.valve = 0;
        c.phase = PHASE_SWITCHING;
        c.until = now + cfg_.deadtime_ms;
      }
      break;
    case PHASE_SWITCHING:
      if (reached(now, c.until)) {
        if (want == 0) {
          c.phase = PHASE_IDLE;
        } else {
          c.valve = want;
          c.boot_vent &= (uint8_t)~want;
          c.phase = PHASE_OPENING;
          c.until = now + cfg_.settle_ms;
        }
      }
      break;
  }
}

}  // namespace ancf
