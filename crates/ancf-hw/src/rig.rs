//! A live rig: one [`Client`] shared by the caller and a heartbeat thread, so that the
//! board stays armed however slowly the caller (a Python script, a planner) calls.
//!
//! [`Rig::open`] handshakes, then starts a thread that sends a heartbeat whenever nothing
//! was sent for [`Client::keep_alive_period`] (a quarter of the board's link watchdog).
//! Every method takes `&self` and is safe to call from any thread; calls and heartbeats are
//! serialised by one mutex, and there is no second protocol implementation: every frame is
//! the client's.
//!
//! Safety:
//! - [`Rig::set_pressures_kpa`] refuses, on the host and before anything is sent, a count
//!   that is not the board's, a pressure that is not finite or above the lower of the
//!   robot's limit ([`ClientConfig::section_limits_pa`]) and the board's
//!   ([`RigError::Rejected`]; the rig carries on);
//! - any other failure — no answer after every attempt, a lost link, a board that left the
//!   session, a wrong reply — puts the rig in a **failed** state: the heartbeat thread tries
//!   to vent once and stops, and every later call returns the same [`RigError::Failed`];
//! - [`Rig::close`] vents, stops the heartbeat thread and joins it; dropping the rig does the
//!   same. If the host dies, the heartbeats stop and the board's watchdog vents.
//!
//! **Detection time.** With `P` = [`Client::keep_alive_period`], `T` =
//! [`ClientConfig::reply_timeout`] and `A` = [`ClientConfig::attempts`], a board that stops
//! answering is detected, even with no call under way, at most `P + A·T` after the last
//! frame it answered ([`Rig::detection_bound`]; 125 + 3 × 200 = 725 ms with the defaults
//! and a 500 ms watchdog), plus the thread's wake-up latency (about a millisecond). A call
//! made after that returns the error at once; a call made earlier returns it within `A·T`
//! of its start (or when the heartbeat under way gives up, whichever is first).
//!
//! The heartbeat runs on the wall clock: use a transport on real time (a serial port, a
//! [`SimLink`] with [`SimClock::Real`], as [`Rig::mock`] builds), not virtual time.
//!
//! ```
//! use ancf_hw::client::ClientConfig;
//! use ancf_hw::rig::Rig;
//! use ancf_hw::sim::SimOptions;
//!
//! let (rig, board) = Rig::mock(SimOptions::default(), ClientConfig::default()).unwrap();
//! rig.set_pressures_kpa(&[120.0, -80.0]).unwrap();
//! std::thread::sleep(std::time::Duration::from_millis(700)); // longer than the watchdog
//! assert!(rig.status().unwrap().armed);                       // the heartbeat fed it
//! rig.close().unwrap();                                       // vents
//! assert_eq!(board.target_hpa(0), 0);
//! ```

use std::fmt;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::client::{Client, ClientConfig, ClientError, LimitSource, Stats};
use crate::message::{DeviceInfo, Pressures, Status};
use crate::sim::{SimClock, SimHandle, SimLink, SimOptions};
use crate::transport::Transport;

/// Why a rig call failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum RigError {
    /// The handshake failed (wrong port, baud rate, firmware or section count).
    Connect(ClientError),
    /// The heartbeat thread could not be started; nothing was left armed.
    Spawn(std::io::Error),
    /// Refused on the host before anything was sent (count, not finite, above a limit); the
    /// rig carries on.
    Rejected(ClientError),
    /// The board stopped answering or misbehaved. The rig tried to vent and is failed: every
    /// later call returns this same error; open a new rig, on purpose, to go on.
    Failed(Arc<ClientError>),
    /// The rig was closed.
    Closed,
}

impl fmt::Display for RigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RigError::Connect(e) => write!(f, "handshake: {e}"),
            RigError::Spawn(e) => write!(f, "cannot start the heartbeat thread: {e}"),
            RigError::Rejected(e) => e.fmt(f),
            RigError::Failed(e) => write!(f, "the rig has failed: {e}"),
            RigError::Closed => write!(f, "the rig is closed"),
        }
    }
}

impl std::error::Error for RigError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RigError::Connect(e) | RigError::Rejected(e) => Some(e),
            RigError::Failed(e) => Some(&**e),
            RigError::Spawn(e) => Some(e),
            RigError::Closed => None,
        }
    }
}

/// Refusals of [`Client::check_pressures_kpa`]: nothing went on the wire, the board is fine.
fn host_side(e: &ClientError) -> bool {
    matches!(
        e,
        ClientError::WrongCount { .. }
            | ClientError::NotFinite { .. }
            | ClientError::AboveLimit { .. }
    )
}

struct Inner<T: Transport> {
    /// `None` once closed or handed to the failure vent.
    client: Option<Client<T>>,
    failure: Option<Arc<ClientError>>,
    stop: bool,
}

struct Shared<T: Transport> {
    inner: Mutex<Inner<T>>,
    /// Wakes the heartbeat thread early: on close, and on a failure a call found.
    wake: Condvar,
}

impl<T: Transport> Shared<T> {
    fn lock(&self) -> MutexGuard<'_, Inner<T>> {
        // A panic in a caller's closure cannot leave the client half-updated in a way that
        // matters more than losing the vent: carry on with it.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A live session with the board, its watchdog fed by a heartbeat thread.
pub struct Rig<T: Transport + Send + 'static> {
    shared: Arc<Shared<T>>,
    thread: Mutex<Option<JoinHandle<()>>>,
    info: DeviceInfo,
    limits_kpa: Vec<(f64, LimitSource)>,
    period: Duration,
    bound: Duration,
    describe: String,
}

impl<T: Transport + Send + 'static> fmt::Debug for Rig<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Rig")
            .field("link", &self.describe)
            .field("info", &self.info)
            .field("failed", &self.is_failed())
            .finish()
    }
}

impl<T: Transport + Send + 'static> Rig<T> {
    /// Handshakes with the board on `link` (which vents and arms it) and starts the
    /// heartbeat thread.
    pub fn open(link: T, config: ClientConfig) -> Result<Rig<T>, RigError> {
        let describe = link.describe();
        let client = Client::connect(link, config).map_err(RigError::Connect)?;
        let info = *client.info();
        let limits_kpa = (0..info.sections as usize)
            .map(|i| client.limit_kpa(i))
            .collect();
        let period = client.keep_alive_period();
        let cfg = client.config();
        let bound = period + cfg.reply_timeout * cfg.attempts;
        let shared = Arc::new(Shared {
            inner: Mutex::new(Inner {
                client: Some(client),
                failure: None,
                stop: false,
            }),
            wake: Condvar::new(),
        });
        let beat = shared.clone();
        let thread = std::thread::Builder::new()
            .name("ancf-rig-heartbeat".into())
            .spawn(move || heartbeat(&beat));
        let thread = match thread {
            Ok(t) => t,
            // Dropping the client (the only other reference is gone with the closure) vents.
            Err(e) => return Err(RigError::Spawn(e)),
        };
        Ok(Rig {
            shared,
            thread: Mutex::new(Some(thread)),
            info,
            limits_kpa,
            period,
            bound,
            describe,
        })
    }

    /// What the board reported in the handshake: firmware, sections, its own limit, the
    /// watchdog time in force.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The limit the host enforces on section `i`, kPa, and whose it is (the lower of the
    /// robot's and the board's); `None` past the last section.
    pub fn limit_kpa(&self, i: usize) -> Option<(f64, LimitSource)> {
        self.limits_kpa.get(i).copied()
    }

    /// How often the heartbeat thread feeds the watchdog when nothing else is sent.
    pub fn keep_alive_period(&self) -> Duration {
        self.period
    }

    /// The longest time from the board's last answer to the rig knowing it has failed,
    /// without any call: heartbeat period + reply timeout × attempts (module docs).
    pub fn detection_bound(&self) -> Duration {
        self.bound
    }

    /// What the link leads to (`/dev/ttyUSB0`, `simulated device`).
    pub fn describe(&self) -> &str {
        &self.describe
    }

    /// The failure, once the rig has failed.
    pub fn failure(&self) -> Option<Arc<ClientError>> {
        self.shared.lock().failure.clone()
    }

    /// The rig has failed (cheap: no I/O).
    pub fn is_failed(&self) -> bool {
        self.shared.lock().failure.is_some()
    }

    /// Sets every section's signed pressure, kPa (+ chamber 1, − chamber 2); returns the
    /// targets the board accepted, hPa. Checked on the host first (module docs).
    pub fn set_pressures_kpa(&self, kpa: &[f64]) -> Result<Pressures, RigError> {
        self.call(|c| c.set_pressures_kpa(kpa))
    }

    /// Sets every setpoint to zero; the session (and the heartbeat) go on.
    pub fn vent(&self) -> Result<(), RigError> {
        self.call(|c| c.vent())
    }

    /// The board's status, over the link.
    pub fn status(&self) -> Result<Status, RigError> {
        self.call(|c| c.status())
    }

    /// The client's counters so far (requests, retries, round trips), heartbeats included.
    pub fn stats(&self) -> Result<Stats, RigError> {
        self.call(|c| Ok(c.stats().clone()))
    }

    /// Vents, stops the heartbeat thread and joins it. Returns the failure if the rig had
    /// failed (a vent was still tried), or the vent's error (the board then vents by
    /// itself, one watchdog time after the last frame it heard). Closing twice is fine.
    pub fn close(&self) -> Result<(), RigError> {
        let client = {
            let mut g = self.shared.lock();
            g.stop = true;
            g.client.take()
        };
        self.shared.wake.notify_all();
        let thread = self.thread.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(t) = thread {
            // The thread never panics by design; if it did, venting below still happens.
            let _ = t.join();
        }
        let failure = self.shared.lock().failure.clone();
        match (client, failure) {
            (Some(c), Some(e)) => {
                let _ = c.close();
                Err(RigError::Failed(e))
            }
            (Some(c), None) => c.close().map_err(|e| {
                let e = Arc::new(e);
                self.shared.lock().failure = Some(e.clone());
                RigError::Failed(e)
            }),
            (None, Some(e)) => Err(RigError::Failed(e)),
            (None, None) => Ok(()),
        }
    }

    /// Runs `op` on the client unless the rig is failed or closed; a failure other than a
    /// host-side refusal fails the rig and wakes the thread to vent.
    fn call<R>(
        &self,
        op: impl FnOnce(&mut Client<T>) -> Result<R, ClientError>,
    ) -> Result<R, RigError> {
        let mut g = self.shared.lock();
        if let Some(e) = &g.failure {
            return Err(RigError::Failed(e.clone()));
        }
        let Some(client) = g.client.as_mut() else {
            return Err(RigError::Closed);
        };
        match op(client) {
            Ok(r) => Ok(r),
            Err(e) if host_side(&e) => Err(RigError::Rejected(e)),
            Err(e) => {
                let e = Arc::new(e);
                g.failure = Some(e.clone());
                drop(g);
                self.shared.wake.notify_all();
                Err(RigError::Failed(e))
            }
        }
    }
}

impl Rig<SimLink> {
    /// A rig on the board model running on the wall clock (`opts.clock` is forced to
    /// [`SimClock::Real`]), so that a missing heartbeat really trips its watchdog; the
    /// handle shows the model's outputs and safety record.
    pub fn mock(
        mut opts: SimOptions,
        config: ClientConfig,
    ) -> Result<(Rig<SimLink>, SimHandle), RigError> {
        opts.clock = SimClock::Real;
        let (link, handle) = SimLink::new(opts);
        Ok((Rig::open(link, config)?, handle))
    }
}

impl<T: Transport + Send + 'static> Drop for Rig<T> {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// The heartbeat thread: feeds the watchdog when nothing was sent for a period; on a
/// failure (its own or a call's), vents once outside the lock and ends.
fn heartbeat<T: Transport>(shared: &Shared<T>) {
    let mut g = shared.lock();
    loop {
        if g.stop {
            return;
        }
        if g.failure.is_some() {
            // Take the client so that calls return the failure at once instead of waiting
            // for this vent.
            let client = g.client.take();
            drop(g);
            if let Some(c) = client {
                let _ = c.close();
            }
            return;
        }
        let Some(c) = g.client.as_mut() else {
            return;
        };
        let now = c.now();
        let due = c.keep_alive_due();
        if now >= due {
            if let Err(e) = c.heartbeat() {
                g.failure = Some(Arc::new(e));
            }
            continue;
        }
        g = shared
            .wake
            .wait_timeout(g, due - now)
            .unwrap_or_else(|p| p.into_inner())
            .0;
    }
}
