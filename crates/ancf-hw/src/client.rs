//! The host side: connect, handshake, set pressures, vent, read status — never hanging.
//!
//! Every request is one frame with a fresh sequence number; the client waits at most
//! [`ClientConfig::reply_timeout`] for the reply carrying that number, resends the *same*
//! frame (same number) up to [`ClientConfig::attempts`] times in all, then gives up with
//! [`ClientError::Timeout`]. Resending is safe because every request is idempotent (setting
//! the same targets twice, venting twice, asking twice). Replies with another number (late
//! answers to an earlier attempt) and corrupted frames are counted and skipped.
//!
//! Safety on this side:
//! - [`Client::set_pressures_kpa`] refuses, before sending anything, a pressure that is not
//!   finite or exceeds the lower of the robot's limit for the section
//!   ([`ClientConfig::section_limits_pa`]) and the device's own limit (from the handshake);
//! - the device's echo of the targets it accepted is compared with what was sent;
//! - dropping the client vents the device (one bounded attempt; errors ignored), so an
//!   early return or a panic in the caller leaves the rig vented; [`Client::close`] does the
//!   same and reports the outcome;
//! - [`Client::hold`] and [`Client::keep_alive`] keep the device's link watchdog fed while
//!   the caller waits; if the host stops, the device vents by itself.

use std::fmt;
use std::time::Duration;

use crate::frame::{FrameDecoder, MAX_WIRE};
use crate::message::{
    kind, DeviceInfo, ErrorCode, Faults, Pressures, Reply, Request, Status, MAX_SECTIONS,
    PROTOCOL_VERSION,
};
use crate::transport::{LinkError, Transport};

/// How the client talks to the device.
#[derive(Clone, Debug, PartialEq)]
pub struct ClientConfig {
    /// How long to wait for each reply before resending.
    pub reply_timeout: Duration,
    /// Attempts per request (1 = no retry). At least 1.
    pub attempts: u32,
    /// Link watchdog time to ask the device for, ms; 0 keeps the device's default (500 ms
    /// in the firmware). The device clamps it to 50..=5000 ms.
    pub watchdog_ms: u16,
    /// The robot's pressure limit per section, Pa (e.g. `Section::max_pressure_pa`); the
    /// device must have exactly this many sections. `None`: the device's limit only.
    pub section_limits_pa: Option<Vec<f64>>,
    /// Vent when the client is dropped without [`Client::close`].
    pub vent_on_drop: bool,
}

impl Default for ClientConfig {
    /// 200 ms per reply, 3 attempts, the device's watchdog, no robot limits, vent on drop.
    fn default() -> Self {
        ClientConfig {
            reply_timeout: Duration::from_millis(200),
            attempts: 3,
            watchdog_ms: 0,
            section_limits_pa: None,
            vent_on_drop: true,
        }
    }
}

/// Where a limit comes from, for messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitSource {
    /// The robot description (`max_pressure_kpa` of the section).
    Robot,
    /// The device's own limit, reported by the handshake.
    Device,
}

/// Why a client operation failed. Each variant's message is one line that says what to do.
#[derive(Debug)]
#[non_exhaustive]
pub enum ClientError {
    /// The link failed (I/O error, disconnect).
    Link {
        /// The request under way.
        request: &'static str,
        /// What happened.
        source: LinkError,
    },
    /// No valid reply after every attempt.
    Timeout {
        /// The request.
        request: &'static str,
        /// Attempts made.
        attempts: u32,
        /// Wait per attempt.
        timeout: Duration,
    },
    /// The device refused the request.
    Refused {
        /// The request.
        request: &'static str,
        /// Why.
        code: ErrorCode,
        /// The code's detail byte.
        detail: u8,
    },
    /// The device is not (or no longer) in a session: its link watchdog vented it, or it
    /// was reset. It is vented; a new [`Client::connect`] is needed, on purpose.
    NotArmed {
        /// The request that found out.
        request: &'static str,
        /// The device's sticky faults at that moment, when known.
        faults: Option<Faults>,
    },
    /// The device speaks another protocol version.
    Version {
        /// The device's version.
        device: u8,
    },
    /// The device drives another number of sections than the robot has.
    SectionCount {
        /// Sections of the device.
        device: u8,
        /// Sections of the robot.
        robot: usize,
    },
    /// The device drives fewer channels (regulators) than the spatial robot has chambers
    /// ([`Client::connect_channels`]); nothing was sent.
    TooFewChannels {
        /// Channels of the device.
        device: u8,
        /// Chambers of the robot (one regulator each).
        chambers: usize,
    },
    /// A different number of pressures than sections.
    WrongCount {
        /// Values given.
        given: usize,
        /// Sections of the device.
        sections: usize,
    },
    /// A pressure is NaN or infinite.
    NotFinite {
        /// Zero-based section.
        section: usize,
    },
    /// A pressure exceeds a limit; nothing was sent.
    AboveLimit {
        /// Zero-based section.
        section: usize,
        /// The pressure asked for, kPa (signed).
        pressure_kpa: f64,
        /// The limit, kPa.
        limit_kpa: f64,
        /// Whose limit.
        source: LimitSource,
    },
    /// The device answered something the protocol does not allow here.
    Protocol {
        /// The request.
        request: &'static str,
        /// What was wrong.
        detail: String,
    },
}

impl fmt::Display for ClientError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClientError::Link { request, source } => write!(f, "{request}: {source}"),
            ClientError::Timeout {
                request,
                attempts,
                timeout,
            } => write!(
                f,
                "the device did not answer {request} ({attempts} attempts, {} ms each): \
                 check the port, the baud rate and that the firmware runs",
                timeout.as_millis()
            ),
            ClientError::Refused {
                request,
                code,
                detail,
            } => write!(
                f,
                "the device refused {request}: {} (code {}, detail {detail})",
                code.describe(),
                code.0
            ),
            ClientError::NotArmed { request, faults } => {
                write!(
                    f,
                    "{request}: the device is no longer in a session and has vented \
                     (its link watchdog tripped or it was reset)"
                )?;
                if let Some(fl) = faults.filter(|fl| !fl.is_empty()) {
                    write!(f, "; faults: {}", fl.names().collect::<Vec<_>>().join(", "))?;
                }
                write!(f, "; reconnect to start a new session")
            }
            ClientError::Version { device } => write!(
                f,
                "the device speaks protocol version {device}, this host version {PROTOCOL_VERSION}: \
                 update the firmware or the host"
            ),
            ClientError::SectionCount { device, robot } => write!(
                f,
                "the device drives {device} sections but the robot has {robot}"
            ),
            ClientError::TooFewChannels { device, chambers } => write!(
                f,
                "the device drives {device} channels but the robot has {chambers} chambers (one regulator each); nothing was sent"
            ),
            ClientError::WrongCount { given, sections } => write!(
                f,
                "{given} pressures given for a device with {sections} sections"
            ),
            ClientError::NotFinite { section } => write!(
                f,
                "section {}: the pressure is not a finite number",
                section + 1
            ),
            ClientError::AboveLimit {
                section,
                pressure_kpa,
                limit_kpa,
                source,
            } => write!(
                f,
                "section {}: |{pressure_kpa:.1} kPa| exceeds the {} limit of {limit_kpa:.1} kPa; nothing was sent",
                section + 1,
                match source {
                    LimitSource::Robot => "robot's",
                    LimitSource::Device => "device's",
                }
            ),
            ClientError::Protocol { request, detail } => {
                write!(f, "protocol error in {request}: {detail}")
            }
        }
    }
}

impl std::error::Error for ClientError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ClientError::Link { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Counters of one client's exchanges.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    /// Requests completed with a valid reply.
    pub requests: u64,
    /// Frames resent after a timeout.
    pub retries: u64,
    /// Valid replies with another sequence number (late answers), skipped.
    pub stale_replies: u64,
    /// Corrupted frames received, skipped.
    pub bad_frames: u64,
    /// Round-trip time of each completed request, µs (last write to its reply), at most
    /// the first million.
    pub round_trips_us: Vec<u32>,
}

impl Stats {
    /// The median round trip, if any request completed.
    pub fn median_round_trip(&self) -> Option<Duration> {
        self.quantile_round_trip(0.5)
    }

    /// The `q`-quantile (0..=1, nearest rank) of the round trips.
    pub fn quantile_round_trip(&self, q: f64) -> Option<Duration> {
        if self.round_trips_us.is_empty() {
            return None;
        }
        let mut v = self.round_trips_us.clone();
        v.sort_unstable();
        let i = ((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        Some(Duration::from_micros(v[i] as u64))
    }
}

const MAX_RTT_SAMPLES: usize = 1_000_000;

/// A session with one device.
pub struct Client<T: Transport> {
    link: T,
    config: ClientConfig,
    info: DeviceInfo,
    decoder: FrameDecoder,
    seq: u8,
    stats: Stats,
    last_tx: Duration,
    closed: bool,
}

impl<T: Transport> fmt::Debug for Client<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Client")
            .field("link", &self.link.describe())
            .field("info", &self.info)
            .field("seq", &self.seq)
            .finish()
    }
}

impl<T: Transport> Client<T> {
    /// Handshakes with the device on `link`: checks the protocol version and, if the config
    /// gives robot limits, the section count. The device vents and arms on the handshake.
    pub fn connect(mut link: T, mut config: ClientConfig) -> Result<Client<T>, ClientError> {
        config.attempts = config.attempts.max(1);
        link.discard_input().map_err(|source| ClientError::Link {
            request: "HELLO",
            source,
        })?;
        let mut client = Client {
            link,
            config,
            info: DeviceInfo {
                protocol_version: 0,
                firmware: [0; 3],
                sections: 0,
                max_hpa: 0,
                watchdog_ms: 0,
                faults: Faults(0),
            },
            decoder: FrameDecoder::new(),
            seq: 0,
            stats: Stats::default(),
            last_tx: Duration::ZERO,
            // Nothing to vent until the device accepted the handshake.
            closed: true,
        };
        let hello = Request::Hello {
            version: PROTOCOL_VERSION,
            watchdog_ms: client.config.watchdog_ms,
        };
        let info = match client.transact(&hello) {
            Ok(Reply::Hello(info)) => info,
            Err(ClientError::Refused {
                code: ErrorCode::UNSUPPORTED_VERSION,
                detail,
                ..
            }) => return Err(ClientError::Version { device: detail }),
            Err(e) => return Err(e),
            Ok(other) => return Err(unexpected("HELLO", &other)),
        };
        if info.protocol_version != PROTOCOL_VERSION {
            return Err(ClientError::Version {
                device: info.protocol_version,
            });
        }
        if info.sections == 0 || info.sections as usize > MAX_SECTIONS {
            return Err(ClientError::Protocol {
                request: "HELLO",
                detail: format!("the device reports {} sections", info.sections),
            });
        }
        client.info = info;
        client.closed = false;
        if let Some(limits) = &client.config.section_limits_pa {
            if limits.len() != info.sections as usize {
                return Err(ClientError::SectionCount {
                    device: info.sections,
                    robot: limits.len(),
                });
            }
        }
        Ok(client)
    }

    /// Handshakes for a spatial robot, one regulator per chamber: the device must drive at
    /// least `chamber_limits_pa.len()` channels (protocol sections), else
    /// [`ClientError::TooFewChannels`] (the device is vented; no pressure was sent). The
    /// chambers are channels `1..=N` with these limits, Pa; the device's channels beyond
    /// them get a limit of 0, so only zero (vented) can be commanded there and every
    /// command is a whole one. `config.section_limits_pa` is replaced.
    pub fn connect_channels(
        link: T,
        mut config: ClientConfig,
        chamber_limits_pa: &[f64],
    ) -> Result<Client<T>, ClientError> {
        config.section_limits_pa = None;
        let mut client = Client::connect(link, config)?;
        let channels = client.info.sections as usize;
        if chamber_limits_pa.is_empty() || channels < chamber_limits_pa.len() {
            let device = client.info.sections;
            // Vents, acknowledged or not (then the device's watchdog vents it).
            let _ = client.close();
            return Err(ClientError::TooFewChannels {
                device,
                chambers: chamber_limits_pa.len(),
            });
        }
        let mut limits = chamber_limits_pa.to_vec();
        limits.resize(channels, 0.0);
        client.config.section_limits_pa = Some(limits);
        Ok(client)
    }

    /// What the device reported in the handshake.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The configuration in use.
    pub fn config(&self) -> &ClientConfig {
        &self.config
    }

    /// Counters so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The link (for inspection).
    pub fn link(&self) -> &T {
        &self.link
    }

    /// The link's time.
    pub fn now(&self) -> Duration {
        self.link.now()
    }

    /// The effective limit of section `i`, kPa, and whose it is: the lower of the robot's
    /// and the device's.
    pub fn limit_kpa(&self, i: usize) -> (f64, LimitSource) {
        let device = self.info.max_hpa as f64 / 10.0;
        match self
            .config
            .section_limits_pa
            .as_ref()
            .and_then(|l| l.get(i))
        {
            Some(&robot_pa) if robot_pa / 1e3 <= device => (robot_pa / 1e3, LimitSource::Robot),
            _ => (device, LimitSource::Device),
        }
    }

    /// Checks signed pressures (kPa, one per section) against the count, finiteness and the
    /// limits, and converts them to the wire's hPa — what [`Client::set_pressures_kpa`]
    /// would send, without sending. Use it to validate a whole sequence up front.
    pub fn check_pressures_kpa(&self, kpa: &[f64]) -> Result<Pressures, ClientError> {
        let n = self.info.sections as usize;
        if kpa.len() != n {
            return Err(ClientError::WrongCount {
                given: kpa.len(),
                sections: n,
            });
        }
        let mut hpa = [0i16; MAX_SECTIONS];
        for (i, &p) in kpa.iter().enumerate() {
            if !p.is_finite() {
                return Err(ClientError::NotFinite { section: i });
            }
            let (limit, source) = self.limit_kpa(i);
            if p.abs() > limit {
                return Err(ClientError::AboveLimit {
                    section: i,
                    pressure_kpa: p,
                    limit_kpa: limit,
                    source,
                });
            }
            // Rounding to 0.1 kPa must not step over the limit (199.96 under a limit of
            // 199.97 would round to 200.0): cap at the largest multiple of 0.1 kPa within it.
            let cap = (limit * 10.0 + 1e-9).floor();
            let q = (p * 10.0).round().clamp(-cap, cap);
            hpa[i] = q as i16;
        }
        Ok(Pressures::new(&hpa[..n]).unwrap_or_else(|| unreachable!()))
    }

    /// Sets every section's signed pressure, kPa (+ chamber 1, − chamber 2), after
    /// [`Client::check_pressures_kpa`]. Returns the targets the device accepted (hPa).
    pub fn set_pressures_kpa(&mut self, kpa: &[f64]) -> Result<Pressures, ClientError> {
        let p = self.check_pressures_kpa(kpa)?;
        self.set_pressures_hpa(p)
    }

    /// Sets already converted pressures, hPa; they are checked against the limits too.
    pub fn set_pressures_hpa(&mut self, p: Pressures) -> Result<Pressures, ClientError> {
        let kpa: Vec<f64> = p.as_slice().iter().map(|&v| v as f64 / 10.0).collect();
        let checked = self.check_pressures_kpa(&kpa)?;
        match self.transact(&Request::SetPressures(checked))? {
            Reply::SetPressures(accepted) if accepted == checked => Ok(accepted),
            Reply::SetPressures(accepted) => {
                // The device changed what we sent: its limit and ours disagree. Do not go on.
                let _ = self.transact(&Request::VentAll);
                Err(ClientError::Protocol {
                    request: "SET_PRESSURES",
                    detail: format!(
                        "the device accepted {:?} hPa instead of {:?} hPa; vented",
                        accepted.as_slice(),
                        checked.as_slice()
                    ),
                })
            }
            other => Err(unexpected("SET_PRESSURES", &other)),
        }
    }

    /// Sets every setpoint to zero (the session goes on).
    pub fn vent(&mut self) -> Result<(), ClientError> {
        match self.transact(&Request::VentAll)? {
            Reply::Vented => Ok(()),
            other => Err(unexpected("VENT_ALL", &other)),
        }
    }

    /// The device's status.
    pub fn status(&mut self) -> Result<Status, ClientError> {
        match self.transact(&Request::GetStatus)? {
            Reply::Status(s) => {
                if s.sections().len() != self.info.sections as usize {
                    return Err(ClientError::Protocol {
                        request: "GET_STATUS",
                        detail: format!(
                            "the status lists {} sections, the handshake {}",
                            s.sections().len(),
                            self.info.sections
                        ),
                    });
                }
                Ok(s)
            }
            other => Err(unexpected("GET_STATUS", &other)),
        }
    }

    /// Feeds the device's watchdog; fails with [`ClientError::NotArmed`] if the device has
    /// left the session (tripped or reset). Returns the sticky faults.
    pub fn heartbeat(&mut self) -> Result<Faults, ClientError> {
        match self.transact(&Request::Heartbeat)? {
            Reply::Heartbeat {
                armed: true,
                faults,
            } => Ok(faults),
            Reply::Heartbeat {
                armed: false,
                faults,
            } => Err(ClientError::NotArmed {
                request: "HEARTBEAT",
                faults: Some(faults),
            }),
            other => Err(unexpected("HEARTBEAT", &other)),
        }
    }

    /// How often [`Client::keep_alive`] sends a heartbeat: a quarter of the watchdog time,
    /// so that even a heartbeat that needs every retry lands in time.
    pub fn keep_alive_period(&self) -> Duration {
        Duration::from_millis((self.info.watchdog_ms as u64 / 4).max(10))
    }

    /// When [`Client::keep_alive`] will next send a heartbeat (link time): one
    /// [`Client::keep_alive_period`] after the last frame sent. A thread that feeds the
    /// watchdog sleeps until then instead of polling.
    pub fn keep_alive_due(&self) -> Duration {
        self.last_tx + self.keep_alive_period()
    }

    /// Sends a heartbeat if nothing was sent for [`Client::keep_alive_period`].
    pub fn keep_alive(&mut self) -> Result<(), ClientError> {
        if self.link.now().saturating_sub(self.last_tx) >= self.keep_alive_period() {
            self.heartbeat()?;
        }
        Ok(())
    }

    /// Waits until the link's time reaches `deadline`, keeping the watchdog fed; returns
    /// `Ok(false)` early if `stop()` becomes true (polled at least every 20 ms).
    pub fn wait_until(
        &mut self,
        deadline: Duration,
        stop: &dyn Fn() -> bool,
    ) -> Result<bool, ClientError> {
        loop {
            if stop() {
                return Ok(false);
            }
            self.keep_alive()?;
            let now = self.link.now();
            if now >= deadline {
                return Ok(true);
            }
            let next_beat = self.last_tx + self.keep_alive_period();
            let wake = deadline
                .min(next_beat.max(now))
                .min(now + Duration::from_millis(20));
            self.link
                .sleep(wake.saturating_sub(now).max(Duration::from_micros(100)));
        }
    }

    /// Holds the current setpoints for `d`, keeping the watchdog fed; `Ok(false)` if
    /// `stop()` cut it short.
    pub fn hold(&mut self, d: Duration, stop: &dyn Fn() -> bool) -> Result<bool, ClientError> {
        let deadline = self.link.now() + d;
        self.wait_until(deadline, stop)
    }

    /// Vents and ends the session, reporting whether the vent was acknowledged. (Dropping
    /// the client vents too, but cannot report.)
    pub fn close(mut self) -> Result<(), ClientError> {
        let r = self.vent();
        self.closed = true;
        r
    }

    /// One request: send, wait for the reply with the same sequence number, resend on
    /// timeout, give up after the configured attempts.
    fn transact(&mut self, req: &Request) -> Result<Reply, ClientError> {
        let name = req.name();
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        // A leading delimiter ends whatever partial frame the device may hold.
        let frame = req.to_frame(seq).to_wire();
        let mut wire = [0u8; MAX_WIRE + 1];
        let n = frame.as_bytes().len();
        wire[1..=n].copy_from_slice(frame.as_bytes());
        let wire = &wire[..=n];
        let timeout = self.config.reply_timeout;
        let mut buf = [0u8; 256];
        for attempt in 0..self.config.attempts {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            self.link
                .write_all(wire)
                .map_err(|source| ClientError::Link {
                    request: name,
                    source,
                })?;
            let sent = self.link.now();
            self.last_tx = sent;
            let deadline = sent + timeout;
            loop {
                let now = self.link.now();
                if now >= deadline {
                    break;
                }
                let got = self.link.read(&mut buf, deadline - now).map_err(|source| {
                    ClientError::Link {
                        request: name,
                        source,
                    }
                })?;
                let mut answer = None;
                for &b in &buf[..got] {
                    match self.decoder.push(b) {
                        None => {}
                        Some(Err(_)) => self.stats.bad_frames += 1,
                        // Our own request echoed (a loop-back): not a reply.
                        Some(Ok(f)) if f.kind & kind::REPLY == 0 => {}
                        Some(Ok(f)) if f.seq != seq || answer.is_some() => {
                            self.stats.stale_replies += 1
                        }
                        Some(Ok(f)) => answer = Some(f),
                    }
                }
                if let Some(f) = answer {
                    let rtt = self.link.now().saturating_sub(sent);
                    self.stats.requests += 1;
                    if self.stats.round_trips_us.len() < MAX_RTT_SAMPLES {
                        self.stats
                            .round_trips_us
                            .push(rtt.as_micros().min(u32::MAX as u128) as u32);
                    }
                    let reply = Reply::from_frame(&f).map_err(|e| ClientError::Protocol {
                        request: name,
                        detail: e.to_string(),
                    })?;
                    return match reply {
                        Reply::Error {
                            code: ErrorCode::NOT_ARMED,
                            ..
                        } => Err(ClientError::NotArmed {
                            request: name,
                            faults: None,
                        }),
                        Reply::Error { code, detail } => Err(ClientError::Refused {
                            request: name,
                            code,
                            detail,
                        }),
                        r if r.kind() == req.kind() | kind::REPLY => Ok(r),
                        r => Err(unexpected(name, &r)),
                    };
                }
            }
        }
        Err(ClientError::Timeout {
            request: name,
            attempts: self.config.attempts,
            timeout,
        })
    }
}

fn unexpected(request: &'static str, reply: &Reply) -> ClientError {
    ClientError::Protocol {
        request,
        detail: format!("unexpected reply {:#04x}", reply.kind()),
    }
}

impl<T: Transport> Drop for Client<T> {
    fn drop(&mut self) {
        if !self.closed && self.config.vent_on_drop {
            self.closed = true;
            let _ = self.transact(&Request::VentAll);
        }
    }
}
