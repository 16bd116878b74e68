//! The device model: the firmware's state machine, in Rust, byte for byte.
//!
//! `firmware/ancf_regulator/ancf_device.cpp` is a line-by-line port of this file (or the other
//! way round): the same receive path, the same request handling, the same per-section
//! switching sequence, the same integer arithmetic and millisecond clock with wrap-around.
//! The session vectors of `docs/protocol-vectors.txt` are checked against both, so the model
//! that the host-side tests exercise with injected faults behaves as the Arduino does.
//!
//! No heap, no std, no clock of its own: the caller passes the time (ms, wrapping `u32`, as
//! Arduino's `millis()`) to [`Device::on_byte`] and [`Device::tick`]. That is what makes the
//! fault tests deterministic and instant (`crate::sim` drives it in virtual time), and what
//! lets the same code run in real time behind a pseudo-terminal (`crate::serial`).
//!
//! Safety rules it implements (docs/protocol.md §4):
//! - every target is clamped to the device's own limit ([`DeviceConfig::max_hpa`]);
//! - at most one valve of a section is open at any moment; changing chamber goes *vent*
//!   (setpoint 0 with the old valve still open, [`DeviceConfig::vent_ms`]) → *switch* (both
//!   valves closed for [`DeviceConfig::deadtime_ms`], then the new one opens and settles for
//!   [`DeviceConfig::settle_ms`] at setpoint 0) → *set pressure*;
//! - no valid frame for the watchdog time (default 500 ms) vents everything and disarms:
//!   SET_PRESSURES is refused until the host handshakes again;
//! - it boots vented and disarmed: setpoints 0, and each chamber in turn is opened to its
//!   (zeroed) regulator for the vent time, since a reset closes every valve and so traps
//!   whatever pressure the chambers held.

use crate::frame::{Frame, FrameDecoder, FrameError, WireFrame};
use crate::message::{
    kind, DeviceInfo, ErrorCode, Faults, MessageError, Phase, Pressures, Reply, Request,
    SectionStatus, Status, MAX_SECTIONS, PROTOCOL_VERSION,
};

/// The firmware version the model reports (the firmware's `ANCF_FW_*` constants).
pub const FIRMWARE_VERSION: [u8; 3] = [1, 0, 0];
/// Shortest link watchdog time a host may ask for, ms.
pub const WATCHDOG_MIN_MS: u16 = 50;
/// Longest link watchdog time a host may ask for, ms.
pub const WATCHDOG_MAX_MS: u16 = 5000;
/// The default link watchdog time, ms.
pub const DEFAULT_WATCHDOG_MS: u16 = 500;

/// The device's fixed parameters (the firmware's compile-time constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceConfig {
    /// Sections (regulators) driven, 1..=8 (the Arduino Nano has two Timer1 outputs: 2).
    pub sections: u8,
    /// The device's own limit, hPa: every target is clamped to ±this.
    pub max_hpa: u16,
    /// Link watchdog time when HELLO asks for 0, ms.
    pub default_watchdog_ms: u16,
    /// Firmware version reported by HELLO.
    pub firmware: [u8; 3],
    /// How long a chamber exhausts through its regulator (setpoint 0, valve open) before its
    /// valve closes, ms.
    pub vent_ms: u16,
    /// Break-before-make time with both valves closed, ms.
    pub deadtime_ms: u16,
    /// Time a valve is given to open, at setpoint 0, before the setpoint is applied, ms.
    pub settle_ms: u16,
}

impl Default for DeviceConfig {
    /// The firmware's defaults: 2 sections, 200 kPa, 500 ms watchdog, 250/30/30 ms.
    fn default() -> Self {
        DeviceConfig {
            sections: 2,
            max_hpa: 2000,
            default_watchdog_ms: DEFAULT_WATCHDOG_MS,
            firmware: FIRMWARE_VERSION,
            vent_ms: 250,
            deadtime_ms: 30,
            settle_ms: 30,
        }
    }
}

/// Why the device (re)started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetCause {
    /// Power-up or the reset button.
    PowerOn,
    /// The MCU's hardware watchdog: the firmware had hung.
    Watchdog,
    /// A supply brown-out.
    Brownout,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Channel {
    /// Signed target, hPa, already clamped.
    target: i16,
    /// Regulator setpoint now, hPa.
    output: u16,
    phase: Phase,
    /// The open valve: 0 none, 1 chamber 1, 2 chamber 2.
    valve: u8,
    /// When the current timed phase ends, ms.
    until: u32,
    /// Chambers still to vent after a reset (bit 0 chamber 1, bit 1 chamber 2); a chamber
    /// leaves the set when its valve opens for any reason (from then on the sequence vents
    /// it whenever it stops being used).
    boot_vent: u8,
    /// The venting valve was opened to vent (at boot), not after pressurising: it may not
    /// have settled yet, so going back to this chamber must wait for the settle time.
    vent_only: bool,
}

/// The chamber a signed target needs: 1 for `+`, 2 for `−`, 0 for zero.
fn chamber_of(target: i16) -> u8 {
    if target > 0 {
        1
    } else if target < 0 {
        2
    } else {
        0
    }
}

/// `now` is at or past `until`, with wrap-around (valid for spans under 24 days).
fn reached(now: u32, until: u32) -> bool {
    (now.wrapping_sub(until) as i32) >= 0
}

/// The regulator/valve board's state machine.
#[derive(Clone)]
pub struct Device {
    cfg: DeviceConfig,
    rx: FrameDecoder,
    armed: bool,
    watchdog_ms: u16,
    last_valid_ms: u32,
    faults: u16,
    watchdog_trips: u16,
    bad_frames: u16,
    /// The millisecond last stepped by [`Device::tick`], if any.
    stepped: Option<u32>,
    ch: [Channel; MAX_SECTIONS],
}

impl Device {
    /// A device just out of reset at `now_ms`: vented, valves closed, disarmed. A
    /// configuration out of range is brought into range (1..=8 sections, limit ≤ 32767 hPa).
    pub fn new(mut cfg: DeviceConfig, now_ms: u32, cause: ResetCause) -> Device {
        cfg.sections = cfg.sections.clamp(1, MAX_SECTIONS as u8);
        cfg.max_hpa = cfg.max_hpa.min(i16::MAX as u16);
        cfg.default_watchdog_ms = cfg
            .default_watchdog_ms
            .clamp(WATCHDOG_MIN_MS, WATCHDOG_MAX_MS);
        let faults = match cause {
            ResetCause::PowerOn => 0,
            ResetCause::Watchdog => Faults::RESET_WATCHDOG,
            ResetCause::Brownout => Faults::RESET_BROWNOUT,
        };
        Device {
            cfg,
            rx: FrameDecoder::new(),
            armed: false,
            watchdog_ms: cfg.default_watchdog_ms,
            last_valid_ms: now_ms,
            faults,
            watchdog_trips: 0,
            bad_frames: 0,
            stepped: None,
            // A reset has just closed every valve: wait the dead time, then vent each
            // chamber through its regulator, which is at zero.
            ch: [Channel {
                target: 0,
                output: 0,
                phase: Phase::Switching,
                valve: 0,
                until: now_ms.wrapping_add(cfg.deadtime_ms as u32),
                boot_vent: 0b11,
                vent_only: false,
            }; MAX_SECTIONS],
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &DeviceConfig {
        &self.cfg
    }

    /// Feeds one received byte at `now_ms`; returns the reply to send when it completed a
    /// valid request frame.
    pub fn on_byte(&mut self, byte: u8, now_ms: u32) -> Option<WireFrame> {
        match self.rx.push(byte)? {
            Err(e) => {
                self.bad_frames = self.bad_frames.saturating_add(1);
                self.faults |= if e == FrameError::TooLong {
                    Faults::RX_OVERFLOW
                } else {
                    Faults::BAD_FRAME
                };
                None
            }
            // A reply (ours, echoed by a loop-back, or another device's) is not a request:
            // answering it could start an endless exchange. Ignored, and it does not feed
            // the watchdog: only the host does.
            Ok(f) if f.kind & kind::REPLY != 0 => None,
            Ok(f) => {
                self.last_valid_ms = now_ms;
                let reply = self.handle(&f);
                Some(reply.to_frame(f.seq).to_wire())
            }
        }
    }

    /// Acts on one valid request frame and returns the reply.
    pub fn handle(&mut self, f: &Frame) -> Reply {
        let n = self.cfg.sections as usize;
        let req = match Request::from_frame(f) {
            Ok(r) => r,
            Err(MessageError::UnknownKind(k)) => return self.refuse(ErrorCode::UNKNOWN_KIND, k),
            Err(_) => {
                let expected = match f.kind {
                    kind::HELLO => 3,
                    kind::SET_PRESSURES => 2 * n as u8,
                    _ => 0,
                };
                return self.refuse(ErrorCode::BAD_LENGTH, expected);
            }
        };
        match req {
            Request::Hello {
                version,
                watchdog_ms,
            } => {
                if version != PROTOCOL_VERSION {
                    return self.refuse(ErrorCode::UNSUPPORTED_VERSION, PROTOCOL_VERSION);
                }
                // A new session never inherits the last one's pressures.
                self.vent_all();
                self.watchdog_ms = if watchdog_ms == 0 {
                    self.cfg.default_watchdog_ms
                } else {
                    watchdog_ms.clamp(WATCHDOG_MIN_MS, WATCHDOG_MAX_MS)
                };
                let info = DeviceInfo {
                    protocol_version: PROTOCOL_VERSION,
                    firmware: self.cfg.firmware,
                    sections: self.cfg.sections,
                    max_hpa: self.cfg.max_hpa,
                    watchdog_ms: self.watchdog_ms,
                    faults: Faults(self.faults),
                };
                self.faults = 0;
                self.armed = true;
                Reply::Hello(info)
            }
            Request::SetPressures(p) => {
                if p.len() != n {
                    return self.refuse(ErrorCode::BAD_LENGTH, 2 * n as u8);
                }
                if !self.armed {
                    return self.refuse(ErrorCode::NOT_ARMED, 0);
                }
                let max = self.cfg.max_hpa as i16;
                let mut accepted = [0i16; MAX_SECTIONS];
                for (i, &v) in p.as_slice().iter().enumerate() {
                    let t = if v > max {
                        self.faults |= Faults::CLAMPED;
                        max
                    } else if v < -max {
                        self.faults |= Faults::CLAMPED;
                        -max
                    } else {
                        v
                    };
                    self.ch[i].target = t;
                    accepted[i] = t;
                }
                Reply::SetPressures(Pressures::new(&accepted[..n]).unwrap_or(p))
            }
            Request::VentAll => {
                self.vent_all();
                Reply::Vented
            }
            Request::GetStatus => Reply::Status(self.status()),
            Request::Heartbeat => Reply::Heartbeat {
                armed: self.armed,
                faults: Faults(self.faults),
            },
        }
    }

    fn refuse(&mut self, code: ErrorCode, detail: u8) -> Reply {
        self.faults |= Faults::BAD_REQUEST;
        Reply::Error { code, detail }
    }

    fn vent_all(&mut self) {
        for c in &mut self.ch {
            c.target = 0;
        }
    }

    /// Advances the watchdog and every section's switching sequence to `now_ms`.
    ///
    /// It steps once per millisecond: a second call with the same `now_ms` does nothing, so
    /// the firmware, which calls it on every pass of its loop (many per millisecond), and the
    /// model, stepped once per millisecond, go through exactly the same states. A request
    /// handled after the step of its millisecond takes effect at the next one.
    pub fn tick(&mut self, now_ms: u32) {
        if self.stepped == Some(now_ms) {
            return;
        }
        self.stepped = Some(now_ms);
        if self.armed && now_ms.wrapping_sub(self.last_valid_ms) >= self.watchdog_ms as u32 {
            self.armed = false;
            self.faults |= Faults::WATCHDOG;
            self.watchdog_trips = self.watchdog_trips.saturating_add(1);
            self.vent_all();
        }
        let cfg = self.cfg;
        for c in &mut self.ch[..cfg.sections as usize] {
            step(c, now_ms, &cfg);
        }
    }

    /// In a session (SET_PRESSURES accepted).
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The link watchdog time in force, ms.
    pub fn watchdog_ms(&self) -> u16 {
        self.watchdog_ms
    }

    /// When the last valid request frame arrived, ms.
    pub fn last_valid_ms(&self) -> u32 {
        self.last_valid_ms
    }

    /// Sticky faults since the last HELLO.
    pub fn faults(&self) -> Faults {
        Faults(self.faults)
    }

    /// Regulator setpoint of section `i`, hPa (0 past the section count).
    pub fn output_hpa(&self, i: usize) -> u16 {
        if i < self.cfg.sections as usize {
            self.ch[i].output
        } else {
            0
        }
    }

    /// Signed target of section `i`, hPa.
    pub fn target_hpa(&self, i: usize) -> i16 {
        self.ch.get(i).map_or(0, |c| c.target)
    }

    /// The valve outputs: bit `2i` = section `i` chamber 1, bit `2i+1` = chamber 2.
    pub fn valves(&self) -> u16 {
        let mut v = 0u16;
        for (i, c) in self.ch[..self.cfg.sections as usize].iter().enumerate() {
            if c.valve != 0 {
                v |= 1 << (2 * i + (c.valve as usize - 1));
            }
        }
        v
    }

    /// The status, as GET_STATUS reports it.
    pub fn status(&self) -> Status {
        let n = self.cfg.sections as usize;
        let mut secs = [SectionStatus {
            target_hpa: 0,
            output_hpa: 0,
            phase: Phase::Idle,
        }; MAX_SECTIONS];
        for (s, c) in secs.iter_mut().zip(&self.ch[..n]) {
            *s = SectionStatus {
                target_hpa: c.target,
                output_hpa: c.output,
                phase: c.phase,
            };
        }
        // n is 1..=8 by construction.
        Status::new(
            self.armed,
            Faults(self.faults),
            self.watchdog_trips,
            self.bad_frames,
            self.valves(),
            &secs[..n],
        )
        .unwrap_or_else(|| unreachable!())
    }
}

/// One section's switching sequence (docs/protocol.md §4). The only place where valves and
/// setpoints change.
fn step(c: &mut Channel, now: u32, cfg: &DeviceConfig) {
    let want = chamber_of(c.target);
    let magnitude = c.target.unsigned_abs();
    match c.phase {
        Phase::Idle => {
            c.output = 0;
            c.valve = 0;
            if want != 0 {
                // Idle is reached only after a full break-before-make time (or at boot),
                // so the valve may open at once; the setpoint waits for it to settle.
                c.valve = want;
                c.boot_vent &= !want;
                c.phase = Phase::Opening;
                c.until = now.wrapping_add(cfg.settle_ms as u32);
            } else if c.boot_vent != 0 {
                // After a reset: open one chamber at a time to the zeroed regulator.
                let chamber = if c.boot_vent & 1 != 0 { 1 } else { 2 };
                c.boot_vent &= !(1 << (chamber - 1));
                c.valve = chamber;
                c.phase = Phase::Venting;
                c.vent_only = true;
                c.until = now.wrapping_add(cfg.vent_ms as u32);
            }
        }
        Phase::Opening => {
            c.output = 0;
            if want != c.valve {
                // The setpoint was 0 all along: nothing to vent, close at once.
                c.valve = 0;
                c.phase = Phase::Switching;
                c.until = now.wrapping_add(cfg.deadtime_ms as u32);
            } else if reached(now, c.until) {
                c.phase = Phase::Active;
                c.output = magnitude;
            }
        }
        Phase::Active => {
            if want == c.valve {
                c.output = magnitude;
            } else {
                c.output = 0;
                c.phase = Phase::Venting;
                c.vent_only = false;
                c.until = now.wrapping_add(cfg.vent_ms as u32);
            }
        }
        Phase::Venting => {
            if want == c.valve && c.vent_only {
                // The valve opened only to vent, `vent_ms - (until - now)` ago: treat it as
                // opening, so that the setpoint still waits for the settle time.
                c.phase = Phase::Opening;
                c.until = c
                    .until
                    .wrapping_sub(cfg.vent_ms as u32)
                    .wrapping_add(cfg.settle_ms as u32);
            } else if want == c.valve {
                // Same chamber again while it exhausts: its valve is still open.
                c.phase = Phase::Active;
                c.output = magnitude;
            } else if reached(now, c.until) {
                c.valve = 0;
                c.phase = Phase::Switching;
                c.until = now.wrapping_add(cfg.deadtime_ms as u32);
            }
        }
        Phase::Switching => {
            if reached(now, c.until) {
                if want == 0 {
                    c.phase = Phase::Idle;
                } else {
                    c.valve = want;
                    c.boot_vent &= !want;
                    c.phase = Phase::Opening;
                    c.until = now.wrapping_add(cfg.settle_ms as u32);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn send(d: &mut Device, req: Request, seq: u8, now: u32) -> Reply {
        let w = req.to_frame(seq).to_wire();
        let mut out = None;
        for &b in w.as_bytes() {
            if let Some(r) = d.on_byte(b, now) {
                out = Some(r);
            }
        }
        let w = out.expect("a reply");
        let f = crate::frame::decode(&w.as_bytes()[..w.as_bytes().len() - 1]).unwrap();
        assert_eq!(f.seq, seq);
        Reply::from_frame(&f).unwrap()
    }

    fn hello(d: &mut Device, now: u32) {
        let r = send(
            d,
            Request::Hello {
                version: PROTOCOL_VERSION,
                watchdog_ms: 0,
            },
            1,
            now,
        );
        assert!(matches!(r, Reply::Hello(_)), "{r:?}");
    }

    fn set(d: &mut Device, p: &[i16], now: u32) -> Reply {
        send(d, Request::SetPressures(Pressures::new(p).unwrap()), 2, now)
    }

    #[test]
    fn boots_vented_and_refuses_set_before_hello() {
        let mut d = Device::new(DeviceConfig::default(), 0, ResetCause::PowerOn);
        d.tick(0);
        assert_eq!((d.output_hpa(0), d.output_hpa(1), d.valves()), (0, 0, 0));
        assert!(!d.armed());
        let r = set(&mut d, &[100, 100], 1);
        assert_eq!(
            r,
            Reply::Error {
                code: ErrorCode::NOT_ARMED,
                detail: 0
            }
        );
        assert_eq!(d.target_hpa(0), 0);
    }

    /// A device ticked through its boot vent, and the time it is done.
    fn booted(start: u32) -> (Device, u32) {
        let mut d = Device::new(DeviceConfig::default(), start, ResetCause::PowerOn);
        let mut t = start;
        for _ in 0..=1000 {
            d.tick(t);
            t = t.wrapping_add(1);
        }
        assert_eq!(d.valves(), 0);
        (d, t)
    }

    #[test]
    fn boot_vents_each_chamber_in_turn() {
        let cfg = DeviceConfig::default();
        let mut d = Device::new(cfg, 0, ResetCause::PowerOn);
        let mut seen = [false; 4];
        let mut both = false;
        for t in 0..1000 {
            d.tick(t);
            assert_eq!((d.output_hpa(0), d.output_hpa(1)), (0, 0));
            let v = d.valves();
            both |= v & 0b11 == 0b11;
            for (bit, s) in seen.iter_mut().enumerate() {
                *s |= v & (1 << bit) != 0;
            }
        }
        assert_eq!(seen, [true; 4], "every chamber vented");
        assert!(!both);
        assert_eq!(d.valves(), 0);
    }

    #[test]
    fn chamber_change_sequence() {
        let cfg = DeviceConfig::default();
        let (mut d, t) = booted(0);
        hello(&mut d, t);
        set(&mut d, &[1000, 0], t);
        d.tick(t);
        // The valve opens first, the setpoint follows after settle_ms.
        assert_eq!((d.valves(), d.output_hpa(0)), (0b01, 0));
        d.tick(t + cfg.settle_ms as u32 - 1);
        assert_eq!(d.output_hpa(0), 0);
        d.tick(t + cfg.settle_ms as u32);
        assert_eq!(d.output_hpa(0), 1000);
        // Now to chamber 2: vent with valve 1 open, close, wait, open valve 2, settle, set.
        let t0 = t + 100;
        set(&mut d, &[-500, 0], t0);
        d.tick(t0);
        assert_eq!((d.valves(), d.output_hpa(0)), (0b01, 0));
        let t1 = t0 + cfg.vent_ms as u32;
        d.tick(t1 - 1);
        assert_eq!(d.valves(), 0b01);
        d.tick(t1);
        assert_eq!(d.valves(), 0);
        let t2 = t1 + cfg.deadtime_ms as u32;
        d.tick(t2 - 1);
        assert_eq!(d.valves(), 0);
        d.tick(t2);
        assert_eq!((d.valves(), d.output_hpa(0)), (0b10, 0));
        d.tick(t2 + cfg.settle_ms as u32);
        assert_eq!((d.valves(), d.output_hpa(0)), (0b10, 500));
    }

    #[test]
    fn clamps_and_watchdog() {
        let (mut d, t) = booted(5);
        hello(&mut d, t);
        let r = set(&mut d, &[i16::MAX, i16::MIN], t);
        assert_eq!(
            r,
            Reply::SetPressures(Pressures::new(&[2000, -2000]).unwrap())
        );
        assert!(d.faults().has(Faults::CLAMPED));
        for dt in 0..=600 {
            d.tick(t + dt);
            assert!(d.output_hpa(0) <= 2000 && d.output_hpa(1) <= 2000);
            if dt == 499 {
                assert_eq!(d.output_hpa(0), 2000);
            }
        }
        // No frame since t: the watchdog tripped at t + 500 and vented.
        assert!(!d.armed());
        assert_eq!((d.target_hpa(0), d.target_hpa(1)), (0, 0));
        assert_eq!((d.output_hpa(0), d.output_hpa(1)), (0, 0));
        assert_eq!(d.status().watchdog_trips, 1);
    }

    #[test]
    fn time_wraps() {
        let (mut d, start) = booted(u32::MAX - 1020);
        hello(&mut d, start);
        set(&mut d, &[300, -300], start);
        let mut t = start;
        for _ in 0..100 {
            t = t.wrapping_add(1);
            d.tick(t);
        }
        assert!(t < start, "wrapped");
        assert_eq!((d.output_hpa(0), d.output_hpa(1)), (300, 300));
        assert_eq!(d.valves(), 0b1001);
        assert!(d.armed());
    }

    #[test]
    fn ignores_replies() {
        let mut d = Device::new(DeviceConfig::default(), 0, ResetCause::PowerOn);
        let w = Reply::Vented.to_frame(3).to_wire();
        assert!(w.as_bytes().iter().all(|&b| d.on_byte(b, 0).is_none()));
    }
}
