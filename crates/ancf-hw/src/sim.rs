//! The device model behind a simulated serial link, with fault injection.
//!
//! [`SimLink`] is a [`Transport`] whose far end is a [`Device`]. Between the two sits a line
//! that can drop, corrupt (flip one bit), delay and insert bytes in either direction, and a
//! schedule of worse faults keyed to the host's n-th write: the firmware hangs (outputs
//! frozen until the MCU's hardware watchdog resets it, if enabled), the line to the device is
//! cut (the device hears nothing more: its link watchdog must vent), the line to the host is
//! cut (the device works but its replies vanish), or the port disconnects (every call
//! fails, as an unplugged USB adapter).
//!
//! Time is either **virtual** — the client's waits advance a clock, the device is stepped
//! millisecond by millisecond in between, so a test of a 500 ms watchdog takes
//! microseconds and always behaves the same — or **real** (the CLI's `--mock`). In both,
//! the device is stepped every millisecond of link time, whenever the link is used, so its
//! watchdog and switching timers see exactly the same times as on hardware.
//!
//! A [`Recorder`] watches the device's outputs every millisecond and checks the safety
//! rules independently of the device's code: never both valves of a section open, a valve
//! opens only after the other has been closed for the dead time, a setpoint is applied only
//! through a valve open for the settle time, a valve closes only after its chamber was vented
//! for the vent time, and no setpoint ever exceeds the limit. [`SimHandle`] lets a test
//! look at all of it, and at the device, while the client owns the link.
//!
//! Link and handle share their state behind a mutex, so both are `Send`: a client on the
//! real clock can run in another thread (as [`crate::rig::Rig`]'s heartbeat does) while a
//! test watches the device through the handle. The handle's views are snapshots (copies),
//! so a test can hold one and still call the handle.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::device::{Device, DeviceConfig, ResetCause};
use crate::frame::FrameDecoder;
use crate::message::{Pressures, Reply, Request, Status, MAX_SECTIONS};
use crate::transport::{LinkError, Transport};

/// Faults of one direction of the line, applied byte by byte.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineFaults {
    /// Probability that a byte is lost.
    pub drop_rate: f64,
    /// Probability that a byte has one bit flipped.
    pub corrupt_rate: f64,
    /// Probability that a random byte is inserted before a byte.
    pub insert_rate: f64,
    /// Delay of every byte.
    pub latency: Duration,
    /// Extra random delay per byte, up to this (bytes stay in order).
    pub jitter: Duration,
}

/// What goes wrong, and when (write counts are the host's writes, 1-based).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultPlan {
    /// Host → device.
    pub to_device: LineFaults,
    /// Device → host.
    pub to_host: LineFaults,
    /// The firmware hangs when this write arrives: it neither reads nor answers, and its
    /// outputs freeze until the MCU's watchdog resets it ([`SimOptions::mcu_watchdog_ms`]).
    pub hang_at_write: Option<u32>,
    /// From this write on, nothing reaches the device (a cut line, a host that died
    /// silently): the device's link watchdog must vent.
    pub cut_at_write: Option<u32>,
    /// From this write on, nothing reaches the host: the device works, its replies vanish.
    pub mute_at_write: Option<u32>,
    /// This write and every later call fail with [`LinkError::Disconnected`].
    pub disconnect_at_write: Option<u32>,
    /// Seed of the fault generator (runs are reproducible).
    pub seed: u64,
}

/// Why a fault spec (`hang-at=5,drop=0.01`) was refused: one line naming the item.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaultSpecError(pub String);

impl std::fmt::Display for FaultSpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FaultSpecError {}

impl std::str::FromStr for FaultPlan {
    type Err = FaultSpecError;

    /// Parses `key=value` items separated by commas, as the CLI's `--mock-faults` and
    /// Python's `Rig.mock(faults=…)` take them: `hang-at`, `cut-at`, `mute-at`,
    /// `disconnect-at` (the n-th host write), `drop`, `corrupt` (per-byte probabilities,
    /// both directions), `seed`. An empty spec is no fault.
    fn from_str(spec: &str) -> Result<FaultPlan, FaultSpecError> {
        let mut plan = FaultPlan::default();
        let mut line = LineFaults::default();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let bad = |what: &str| FaultSpecError(format!("fault {item:?}: {what}"));
            let (k, v) = item.split_once('=').ok_or_else(|| bad("not key=value"))?;
            let n = || v.parse::<u32>().map_err(|_| bad("not a count"));
            let r = || {
                v.parse::<f64>()
                    .ok()
                    .filter(|r| (0.0..=1.0).contains(r))
                    .ok_or_else(|| bad("not a probability"))
            };
            match k {
                "hang-at" => plan.hang_at_write = Some(n()?),
                "cut-at" => plan.cut_at_write = Some(n()?),
                "mute-at" => plan.mute_at_write = Some(n()?),
                "disconnect-at" => plan.disconnect_at_write = Some(n()?),
                "drop" => line.drop_rate = r()?,
                "corrupt" => line.corrupt_rate = r()?,
                "seed" => plan.seed = n()? as u64,
                _ => return Err(bad(
                    "unknown fault (hang-at, cut-at, mute-at, disconnect-at, drop, corrupt, seed)",
                )),
            }
        }
        plan.to_device = line;
        plan.to_host = line;
        Ok(plan)
    }
}

/// Which clock the link runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SimClock {
    /// Waits advance a virtual clock: instant and deterministic (tests).
    #[default]
    Virtual,
    /// The real monotonic clock (a mock device for the CLI).
    Real,
}

/// How to build a simulated link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// The device's fixed parameters.
    pub device: DeviceConfig,
    /// Faults to inject.
    pub faults: FaultPlan,
    /// Virtual or real time.
    pub clock: SimClock,
    /// The device's `millis()` at the start (to test wrap-around).
    pub start_ms: u32,
    /// The MCU's hardware watchdog: resets a hung firmware after this long (the firmware
    /// uses 250 ms); `None` = no hardware watchdog.
    pub mcu_watchdog_ms: Option<u32>,
    /// A limit (hPa) that the [`Recorder`] holds every output to, besides the device's own
    /// (e.g. the robot's, to check the host side).
    pub check_limit_hpa: Option<u16>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            device: DeviceConfig::default(),
            faults: FaultPlan::default(),
            clock: SimClock::Virtual,
            start_ms: 0,
            mcu_watchdog_ms: Some(250),
            check_limit_hpa: None,
        }
    }
}

/// One change of a section's outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputChange {
    /// Link time, ms since the start.
    pub t_ms: u64,
    /// Zero-based section.
    pub section: usize,
    /// The regulator setpoint, hPa.
    pub output_hpa: u16,
    /// The section's valves: bit 0 chamber 1, bit 1 chamber 2.
    pub valves: u8,
}

#[derive(Clone, Copy, Debug, Default)]
struct Watch {
    valves: u8,
    output: u16,
    ever_opened: bool,
    closed_at: u64,
    opened_at: u64,
    zero_at: u64,
    pressurized: bool,
}

/// Watches a device's outputs millisecond by millisecond and checks the safety rules.
#[derive(Clone, Debug)]
pub struct Recorder {
    cfg: DeviceConfig,
    limit_hpa: u16,
    watch: [Watch; MAX_SECTIONS],
    /// Every change of a section's setpoint or valves.
    pub outputs: Vec<OutputChange>,
    /// Every SET_PRESSURES the device accepted (read from its own replies), with the time.
    pub accepted: Vec<(u64, Pressures)>,
    /// Every valid request the device answered: time and reply kind.
    pub replies: Vec<(u64, u8)>,
    /// Times of device resets (MCU watchdog).
    pub resets: Vec<u64>,
    /// Broken safety rules, described (empty if all is well).
    pub violations: Vec<String>,
    /// Highest setpoint seen, hPa.
    pub max_output_hpa: u16,
}

impl Recorder {
    /// A recorder for a device with `cfg`, holding outputs to `limit_hpa` too (if lower).
    pub fn new(cfg: DeviceConfig, limit_hpa: Option<u16>) -> Recorder {
        Recorder {
            cfg,
            limit_hpa: limit_hpa.map_or(cfg.max_hpa, |l| l.min(cfg.max_hpa)),
            watch: [Watch::default(); MAX_SECTIONS],
            outputs: Vec::new(),
            accepted: Vec::new(),
            replies: Vec::new(),
            resets: Vec::new(),
            violations: Vec::new(),
            max_output_hpa: 0,
        }
    }

    /// Notes a reset at `t_ms`: every output dropped at once (relays released, PWM pins
    /// high-impedance). Not a rule broken by the firmware; the chambers it sealed are vented
    /// by the boot sequence.
    pub fn on_reset(&mut self, t_ms: u64) {
        self.resets.push(t_ms);
        for (i, w) in self.watch[..self.cfg.sections as usize]
            .iter_mut()
            .enumerate()
        {
            if w.valves != 0 {
                w.closed_at = t_ms;
            }
            if w.valves != 0 || w.output != 0 {
                self.outputs.push(OutputChange {
                    t_ms,
                    section: i,
                    output_hpa: 0,
                    valves: 0,
                });
            }
            w.valves = 0;
            w.output = 0;
        }
    }

    /// Notes a reply the device sent at `t_ms` (before any line fault).
    pub fn on_reply(&mut self, t_ms: u64, wire: &[u8]) {
        let mut d = FrameDecoder::new();
        for &b in wire {
            if let Some(Ok(f)) = d.push(b) {
                self.replies.push((t_ms, f.kind));
                if let Ok(Reply::SetPressures(p)) = Reply::from_frame(&f) {
                    self.accepted.push((t_ms, p));
                }
            }
        }
    }

    /// Checks the device's outputs at `t_ms` against those of the previous millisecond.
    pub fn observe(&mut self, t_ms: u64, dev: &Device) {
        let valves = dev.valves();
        for i in 0..self.cfg.sections as usize {
            let v = ((valves >> (2 * i)) & 0b11) as u8;
            let o = dev.output_hpa(i);
            let w = self.watch[i];
            let mut bad = |what: String| {
                self.violations
                    .push(format!("t = {t_ms} ms, section {}: {what}", i + 1))
            };
            if v == 0b11 {
                bad("both valves open".into());
            }
            if w.valves != 0 && v != 0 && v != w.valves {
                bad("changed chamber without closing both valves first".into());
            }
            let mut next = w;
            if w.valves == 0 && v != 0 {
                if w.ever_opened && t_ms - w.closed_at < self.cfg.deadtime_ms as u64 {
                    bad(format!(
                        "valve opened {} ms after the other closed (dead time {} ms)",
                        t_ms - w.closed_at,
                        self.cfg.deadtime_ms
                    ));
                }
                next.ever_opened = true;
                next.opened_at = t_ms;
                next.pressurized = false;
            }
            if w.valves != 0 && v == 0 {
                if o != 0 || w.output != 0 {
                    bad("valve closed under pressure".into());
                } else if w.pressurized && t_ms - w.zero_at < self.cfg.vent_ms as u64 {
                    bad(format!(
                        "valve closed {} ms after venting began (vent time {} ms)",
                        t_ms - w.zero_at,
                        self.cfg.vent_ms
                    ));
                }
                next.closed_at = t_ms;
            }
            if o > 0 {
                if v == 0 {
                    bad(format!("setpoint {o} hPa with no valve open"));
                } else if t_ms - next.opened_at < self.cfg.settle_ms as u64 {
                    bad(format!(
                        "setpoint applied {} ms after the valve opened (settle {} ms)",
                        t_ms - next.opened_at,
                        self.cfg.settle_ms
                    ));
                }
                if o > self.limit_hpa {
                    bad(format!(
                        "setpoint {o} hPa above the limit {} hPa",
                        self.limit_hpa
                    ));
                }
                next.pressurized = true;
            } else if w.output > 0 {
                next.zero_at = t_ms;
            }
            self.max_output_hpa = self.max_output_hpa.max(o);
            if v != w.valves || o != w.output {
                self.outputs.push(OutputChange {
                    t_ms,
                    section: i,
                    output_hpa: o,
                    valves: v,
                });
            }
            next.valves = v;
            next.output = o;
            self.watch[i] = next;
        }
    }

    /// The first time at or after `t_ms` from which every setpoint has stayed zero, if they
    /// are all zero at the end of the record.
    pub fn vented_since(&self, t_ms: u64) -> Option<u64> {
        let n = self.cfg.sections as usize;
        let mut out = [0u16; MAX_SECTIONS];
        let mut changes = self.outputs.iter().peekable();
        while let Some(c) = changes.next_if(|c| c.t_ms <= t_ms) {
            out[c.section] = c.output_hpa;
        }
        let mut since = out[..n].iter().all(|&o| o == 0).then_some(t_ms);
        for c in changes {
            out[c.section] = c.output_hpa;
            if out[..n].iter().all(|&o| o == 0) {
                since = since.or(Some(c.t_ms));
            } else {
                since = None;
            }
        }
        since
    }
}

/// A tiny deterministic generator (xorshift64*), so that fault runs are reproducible
/// without a dependency.
#[derive(Clone, Copy, Debug)]
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.unit() < p
    }
}

struct Line {
    queue: VecDeque<(u64, u8)>,
    last_at_us: u64,
}

impl Line {
    fn new() -> Line {
        Line {
            queue: VecDeque::new(),
            last_at_us: 0,
        }
    }

    fn send(&mut self, bytes: &[u8], now_us: u64, f: &LineFaults, rng: &mut Rng) {
        for &b in bytes {
            if rng.chance(f.insert_rate) {
                let g = rng.next() as u8;
                self.push(g, now_us, f, rng);
            }
            if rng.chance(f.drop_rate) {
                continue;
            }
            let b = if rng.chance(f.corrupt_rate) {
                b ^ (1 << (rng.next() % 8))
            } else {
                b
            };
            self.push(b, now_us, f, rng);
        }
    }

    fn push(&mut self, b: u8, now_us: u64, f: &LineFaults, rng: &mut Rng) {
        let jitter = f.jitter.as_micros() as u64;
        let extra = if jitter > 0 {
            rng.next() % (jitter + 1)
        } else {
            0
        };
        let at = (now_us + f.latency.as_micros() as u64 + extra).max(self.last_at_us);
        self.last_at_us = at;
        self.queue.push_back((at, b));
    }
}

struct SimState {
    opts: SimOptions,
    device: Device,
    virtual_us: u64,
    real_start: Instant,
    /// Link time up to which the device has been stepped, ms.
    stepped_ms: u64,
    to_device: Line,
    to_host: Line,
    rng: Rng,
    writes: u32,
    hung_since: Option<u64>,
    cut: bool,
    muted: bool,
    disconnected: bool,
    host_decoder: FrameDecoder,
    sent_sets: Vec<Pressures>,
    rec: Recorder,
}

impl SimState {
    fn now_us(&self) -> u64 {
        match self.opts.clock {
            SimClock::Virtual => self.virtual_us,
            SimClock::Real => self.real_start.elapsed().as_micros() as u64,
        }
    }

    fn device_ms(&self, t_ms: u64) -> u32 {
        self.opts.start_ms.wrapping_add(t_ms as u32)
    }

    /// Steps the device through every millisecond up to now.
    fn advance(&mut self) {
        let target = self.now_us() / 1000;
        while self.stepped_ms < target {
            self.stepped_ms += 1;
            self.step(self.stepped_ms);
        }
    }

    fn step(&mut self, t: u64) {
        let due = t * 1000;
        let now = self.device_ms(t);
        if let Some(since) = self.hung_since {
            // A hung firmware reads nothing (the UART overruns) and changes no output.
            while self
                .to_device
                .queue
                .front()
                .is_some_and(|&(at, _)| at <= due)
            {
                self.to_device.queue.pop_front();
            }
            match self.opts.mcu_watchdog_ms {
                Some(w) if t >= since + w as u64 => {
                    self.hung_since = None;
                    self.device = Device::new(self.opts.device, now, ResetCause::Watchdog);
                    self.rec.on_reset(t);
                }
                _ => {
                    self.rec.observe(t, &self.device);
                    return;
                }
            }
        }
        while self
            .to_device
            .queue
            .front()
            .is_some_and(|&(at, _)| at <= due)
        {
            let Some((_, b)) = self.to_device.queue.pop_front() else {
                break;
            };
            if let Some(reply) = self.device.on_byte(b, now) {
                self.rec.on_reply(t, reply.as_bytes());
                if !self.muted {
                    let f = self.opts.faults.to_host;
                    self.to_host.send(reply.as_bytes(), due, &f, &mut self.rng);
                }
            }
        }
        self.device.tick(now);
        self.rec.observe(t, &self.device);
    }

    fn note_host_frames(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if let Some(Ok(f)) = self.host_decoder.push(b) {
                if let Ok(Request::SetPressures(p)) = Request::from_frame(&f) {
                    self.sent_sets.push(p);
                }
            }
        }
    }
}

/// Locks the shared state. A panic while it was held (a failed assertion in a test that
/// held it) leaves the state as consistent as the panicking step left it: carry on.
fn lock(state: &Mutex<SimState>) -> MutexGuard<'_, SimState> {
    state
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The host's end of a simulated link (a [`Transport`]).
pub struct SimLink {
    state: Arc<Mutex<SimState>>,
}

/// A test's view of a simulated link: time, the device, the recorder.
#[derive(Clone)]
pub struct SimHandle {
    state: Arc<Mutex<SimState>>,
}

impl std::fmt::Debug for SimLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimLink").finish_non_exhaustive()
    }
}

impl std::fmt::Debug for SimHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = lock(&self.state);
        f.debug_struct("SimHandle")
            .field("clock", &s.opts.clock)
            .field("stepped_ms", &s.stepped_ms)
            .field("writes", &s.writes)
            .finish_non_exhaustive()
    }
}

impl SimLink {
    /// A link to a freshly powered-up device, and a handle on it.
    pub fn new(opts: SimOptions) -> (SimLink, SimHandle) {
        let mut device = Device::new(opts.device, opts.start_ms, ResetCause::PowerOn);
        let mut rec = Recorder::new(*device.config(), opts.check_limit_hpa);
        device.tick(opts.start_ms);
        rec.observe(0, &device);
        let state = SimState {
            opts,
            device,
            virtual_us: 0,
            real_start: Instant::now(),
            stepped_ms: 0,
            to_device: Line::new(),
            to_host: Line::new(),
            rng: Rng(opts.faults.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1),
            writes: 0,
            hung_since: None,
            cut: false,
            muted: false,
            disconnected: false,
            host_decoder: FrameDecoder::new(),
            sent_sets: Vec::new(),
            rec,
        };
        let state = Arc::new(Mutex::new(state));
        (
            SimLink {
                state: state.clone(),
            },
            SimHandle { state },
        )
    }
}

impl Transport for SimLink {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let mut s = lock(&self.state);
        s.advance();
        if s.disconnected {
            return Err(LinkError::Disconnected("simulated disconnect".into()));
        }
        s.writes += 1;
        let w = Some(s.writes);
        let plan = s.opts.faults;
        if w == plan.disconnect_at_write {
            s.disconnected = true;
            return Err(LinkError::Disconnected("simulated disconnect".into()));
        }
        if w == plan.hang_at_write {
            s.hung_since = Some(s.stepped_ms);
        }
        if w == plan.cut_at_write {
            s.cut = true;
        }
        if w == plan.mute_at_write {
            s.muted = true;
        }
        s.note_host_frames(bytes);
        if !s.cut {
            let now = s.now_us();
            let SimState { to_device, rng, .. } = &mut *s;
            to_device.send(bytes, now, &plan.to_device, rng);
        }
        Ok(())
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        let deadline = lock(&self.state).now_us() + timeout.as_micros() as u64;
        loop {
            let mut s = lock(&self.state);
            s.advance();
            if s.disconnected {
                return Err(LinkError::Disconnected("simulated disconnect".into()));
            }
            let now = s.now_us();
            let mut n = 0;
            while n < buf.len() && s.to_host.queue.front().is_some_and(|&(at, _)| at <= now) {
                if let Some((_, b)) = s.to_host.queue.pop_front() {
                    buf[n] = b;
                    n += 1;
                }
            }
            if n > 0 || now >= deadline {
                return Ok(n);
            }
            // Next thing that can happen: the next millisecond step or the next byte.
            let next_ms = (now / 1000 + 1) * 1000;
            let next_byte = s.to_host.queue.front().map_or(u64::MAX, |&(at, _)| at);
            let wake = deadline.min(next_ms).min(next_byte);
            match s.opts.clock {
                SimClock::Virtual => s.virtual_us = wake.max(now + 1),
                SimClock::Real => {
                    drop(s);
                    std::thread::sleep(Duration::from_micros((wake - now).clamp(50, 1000)));
                }
            }
        }
    }

    fn now(&self) -> Duration {
        Duration::from_micros(lock(&self.state).now_us())
    }

    fn sleep(&mut self, d: Duration) {
        let clock = lock(&self.state).opts.clock;
        match clock {
            SimClock::Virtual => {
                let mut s = lock(&self.state);
                s.virtual_us += d.as_micros() as u64;
                s.advance();
            }
            SimClock::Real => {
                std::thread::sleep(d);
                lock(&self.state).advance();
            }
        }
    }

    fn discard_input(&mut self) -> Result<(), LinkError> {
        let mut s = lock(&self.state);
        s.advance();
        let now = s.now_us();
        while s.to_host.queue.front().is_some_and(|&(at, _)| at <= now) {
            s.to_host.queue.pop_front();
        }
        Ok(())
    }

    fn describe(&self) -> String {
        "simulated device".into()
    }
}

impl SimHandle {
    /// Lets `d` of link time pass (virtual: instantly; real: sleeps), stepping the device.
    pub fn advance(&self, d: Duration) {
        let clock = lock(&self.state).opts.clock;
        match clock {
            SimClock::Virtual => lock(&self.state).virtual_us += d.as_micros() as u64,
            SimClock::Real => std::thread::sleep(d),
        }
        lock(&self.state).advance();
    }

    /// Link time, ms since the start.
    pub fn now_ms(&self) -> u64 {
        self.synced().stepped_ms
    }

    /// The state, with the device stepped up to now.
    fn synced(&self) -> MutexGuard<'_, SimState> {
        let mut s = lock(&self.state);
        s.advance();
        s
    }

    /// A copy of the device, stepped up to now (a copy, so that holding it never blocks
    /// the link).
    pub fn device(&self) -> Device {
        self.synced().device.clone()
    }

    /// A copy of the recorder, stepped up to now.
    pub fn recorder(&self) -> Recorder {
        self.synced().rec.clone()
    }

    /// Regulator setpoint of section `i` now, hPa.
    pub fn output_hpa(&self, i: usize) -> u16 {
        self.synced().device.output_hpa(i)
    }

    /// Target of section `i` now, hPa.
    pub fn target_hpa(&self, i: usize) -> i16 {
        self.synced().device.target_hpa(i)
    }

    /// The device's status now (read directly, not over the link).
    pub fn status(&self) -> Status {
        self.synced().device.status()
    }

    /// Every SET_PRESSURES the host sent (decoded before the line's faults).
    pub fn sent_sets(&self) -> Vec<Pressures> {
        lock(&self.state).sent_sets.clone()
    }

    /// The host's writes so far.
    pub fn writes(&self) -> u32 {
        lock(&self.state).writes
    }

    /// Replaces the fault plan (e.g. to start corrupting after the handshake). Write counts
    /// keep counting from the start of the link.
    pub fn set_faults(&self, faults: FaultPlan) {
        lock(&self.state).opts.faults = faults;
    }

    /// Puts raw bytes on the line to the device, bypassing the client (crafted frames).
    pub fn inject_to_device(&self, bytes: &[u8]) {
        let mut s = lock(&self.state);
        s.advance();
        let now = s.now_us();
        let SimState { to_device, rng, .. } = &mut *s;
        to_device.send(bytes, now, &LineFaults::default(), rng);
    }

    /// Takes the bytes waiting for the host (e.g. replies to injected frames).
    pub fn take_to_host(&self) -> Vec<u8> {
        let mut s = lock(&self.state);
        s.advance();
        s.to_host.queue.drain(..).map(|(_, b)| b).collect()
    }
}
