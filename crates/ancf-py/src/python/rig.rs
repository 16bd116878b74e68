//! `ancf.Rig`: the pressure rig live from Python, over `ancf_hw::rig::Rig` (the same client
//! and protocol as `ancf send`; no second implementation).
//!
//! The heartbeat is a Rust thread that never takes the GIL, so the board stays armed while
//! Python sleeps, computes or holds the GIL; every call that does I/O releases the GIL. The
//! robot's limits (the built-in robot's if none is given) are checked on the host before
//! anything is sent, as in `ancf send`: the robot's own check (finite, within its limit, the
//! chamber existing), then the client's (also the board's own limit).
//!
//! Errors: bad input (a pressure above a limit, the wrong count) raises `ValueError` and the
//! rig carries on; a board that stops answering, a failed handshake or a closed rig raise
//! `ancf.RigError` (a subclass of `ancf.AncfError`), and a failed rig stays failed.

use std::time::Duration;

use numpy::{IntoPyArray, PyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyType;

use ancf_hw::client::ClientConfig;
use ancf_hw::device::DeviceConfig;
use ancf_hw::message::{DeviceInfo, Status};
use ancf_hw::rig::{Rig, RigError as HwRigError};
use ancf_hw::serial::SerialTransport;
use ancf_hw::sim::{FaultPlan, SimClock, SimHandle, SimLink, SimOptions};
use ancf_hw::transport::Transport;

use super::robot::PyRobot;
use super::{AncfError, Baud, BootWaitMs, ReplyTimeoutMs, WatchdogMs};
use crate::robot_file;

create_exception!(
    ancf,
    RigError,
    AncfError,
    "The rig failed: the handshake did not succeed, the board stopped answering (the rig then \
     tried to vent and stays failed: every later call raises this), or the rig is closed."
);

type Link = Box<dyn Transport + Send>;

fn rig_err(e: HwRigError) -> PyErr {
    match e {
        HwRigError::Rejected(e) => PyValueError::new_err(e.to_string()),
        e => RigError::new_err(e.to_string()),
    }
}

/// The robot argument: an `ancf.Robot` (its limits and chambers) or the built-in robot.
fn core_robot(robot: Option<&Bound<'_, PyAny>>) -> PyResult<(ancf_core::Robot<f64>, String)> {
    let Some(robot) = robot.filter(|r| !r.is_none()) else {
        return Ok((
            ancf_core::Robot::paper(),
            "built-in paper robot".to_string(),
        ));
    };
    if robot.cast::<PyRobot>().is_err() {
        return Err(PyTypeError::new_err("robot must be an ancf.Robot or None"));
    }
    // Through the robot file, which Robot.to_toml_str gives back exactly.
    let text: String = robot.call_method0("to_toml")?.extract()?;
    let robot = robot_file::parse_robot(&text).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((robot, "robot".to_string()))
}

/// What the board reported in the handshake, and the limits the host enforces.
#[pyclass(name = "RigInfo", module = "ancf", frozen)]
pub struct PyRigInfo {
    info: DeviceInfo,
    limits_kpa: Vec<f64>,
    link: String,
}

#[pymethods]
impl PyRigInfo {
    /// Firmware version, "major.minor.patch".
    #[getter]
    fn firmware(&self) -> String {
        let [a, b, c] = self.info.firmware;
        format!("{a}.{b}.{c}")
    }

    /// Protocol version the board speaks.
    #[getter]
    fn protocol_version(&self) -> u8 {
        self.info.protocol_version
    }

    /// Sections (regulators) the board drives.
    #[getter]
    fn sections(&self) -> u8 {
        self.info.sections
    }

    /// The board's own pressure limit, kPa (it clamps every setpoint to it).
    #[getter]
    fn max_kpa(&self) -> f64 {
        self.info.max_hpa as f64 / 10.0
    }

    /// The link watchdog time in force, ms: the board vents when no valid frame arrives
    /// for this long.
    #[getter]
    fn watchdog_ms(&self) -> u16 {
        self.info.watchdog_ms
    }

    /// The limit the host enforces per section, kPa: the lower of the robot's and the
    /// board's, shape (S,).
    #[getter]
    fn limits_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.limits_kpa.clone().into_pyarray(py)
    }

    /// What the link leads to (the port, or "simulated device").
    #[getter]
    fn link(&self) -> &str {
        &self.link
    }

    /// The board's sticky faults from before this session, by name (the handshake reports
    /// and clears them): e.g. "watchdog-vented" after a host that died without venting.
    #[getter]
    fn faults_before(&self) -> Vec<&'static str> {
        self.info.faults.names().collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "RigInfo(firmware='{}', sections={}, max_kpa={}, watchdog_ms={}, link='{}')",
            self.firmware(),
            self.info.sections,
            self.max_kpa(),
            self.info.watchdog_ms,
            self.link
        )
    }
}

/// The board's status, as it reported it.
#[pyclass(name = "RigStatus", module = "ancf", frozen)]
pub struct PyRigStatus {
    status: Status,
}

#[pymethods]
impl PyRigStatus {
    /// The signed targets the board holds, kPa (+ chamber 1, − chamber 2), shape (S,).
    #[getter]
    fn targets_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .status
            .sections()
            .iter()
            .map(|s| s.target_hpa as f64 / 10.0)
            .collect();
        v.into_pyarray(py)
    }

    /// The regulator setpoints now, kPa (unsigned; they follow the targets through the
    /// chamber-switching sequence), shape (S,).
    #[getter]
    fn outputs_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .status
            .sections()
            .iter()
            .map(|s| s.output_hpa as f64 / 10.0)
            .collect();
        v.into_pyarray(py)
    }

    /// In a session: the board accepts pressures (false after its watchdog tripped or a
    /// reset).
    #[getter]
    fn armed(&self) -> bool {
        self.status.armed
    }

    /// Every target is zero.
    #[getter]
    fn vented(&self) -> bool {
        self.status.sections().iter().all(|s| s.target_hpa == 0)
    }

    /// Link watchdog trips since the board powered up.
    #[getter]
    fn watchdog_trips(&self) -> u16 {
        self.status.watchdog_trips
    }

    /// Corrupted frames the board dropped since power-up.
    #[getter]
    fn bad_frames(&self) -> u16 {
        self.status.bad_frames
    }

    /// The board's sticky faults since the handshake, by name.
    #[getter]
    fn faults(&self) -> Vec<&'static str> {
        self.status.faults.names().collect()
    }

    fn __repr__(&self) -> String {
        let t: Vec<f64> = self
            .status
            .sections()
            .iter()
            .map(|s| s.target_hpa as f64 / 10.0)
            .collect();
        format!(
            "RigStatus(targets_kpa={t:?}, armed={}, vented={}, watchdog_trips={})",
            if self.status.armed { "True" } else { "False" },
            if self.vented() { "True" } else { "False" },
            self.status.watchdog_trips
        )
    }
}

/// The regulator board, live: `Rig.open(port)` or `Rig.mock()`, then `set_pressures`,
/// `vent`, `status`, `close` (or a `with` block, which vents and closes).
///
/// A Rust thread sends a heartbeat whenever nothing was sent for a quarter of the board's
/// watchdog time, so the board stays armed however slowly Python calls. A board that stops
/// answering is detected within `detection_bound_s` (heartbeat period + reply timeout ×
/// attempts: 0.725 s with a 500 ms watchdog) even with no call under way; the rig then
/// tries to vent, and every later call raises `RigError`. Closing, leaving the `with`
/// block (also on an exception or Ctrl-C) and garbage collection vent; if the process
/// dies, the heartbeats stop and the board's watchdog vents.
#[pyclass(name = "Rig", module = "ancf", frozen)]
pub struct PyRig {
    rig: Rig<Link>,
    robot: ancf_core::Robot<f64>,
    label: String,
    info: Py<PyRigInfo>,
    /// The simulated board itself, for `Rig.mock` (read directly, not over the link).
    board: Option<SimHandle>,
}

impl PyRig {
    fn start(
        py: Python<'_>,
        link: Link,
        robot: ancf_core::Robot<f64>,
        label: String,
        watchdog_ms: u16,
        reply_timeout: Duration,
        board: Option<SimHandle>,
    ) -> PyResult<PyRig> {
        let config = ClientConfig {
            watchdog_ms,
            reply_timeout,
            section_limits_pa: Some(robot.sections().iter().map(|s| s.max_pressure_pa).collect()),
            ..ClientConfig::default()
        };
        let rig = py.detach(|| Rig::open(link, config)).map_err(rig_err)?;
        let n = rig.info().sections as usize;
        let info = PyRigInfo {
            info: *rig.info(),
            limits_kpa: (0..n)
                .filter_map(|i| rig.limit_kpa(i).map(|l| l.0))
                .collect(),
            link: rig.describe().to_string(),
        };
        Ok(PyRig {
            rig,
            robot,
            label,
            info: Py::new(py, info)?,
            board,
        })
    }
}

#[pymethods]
impl PyRig {
    /// Opens the board on serial port `port` at `baud` (the firmware's ANCF_BAUD), waits
    /// `boot_wait_ms` (2 s: an Arduino's bootloader after the reset that opening the port
    /// causes; 0 for a board that does not reset), handshakes (which vents and arms the
    /// board) asking for a link watchdog of `watchdog_ms` (50-5000; 0 keeps the board's
    /// default), and starts the heartbeat. Each request waits `reply_timeout_ms` for its
    /// reply (3 attempts; the CLI's `--reply-timeout-ms`), which sets `detection_bound_s`.
    /// `robot` (an `ancf.Robot`; the built-in robot if None) gives the limits checked on
    /// the host and must have as many sections as the board.
    #[staticmethod]
    #[pyo3(signature = (port, robot=None, baud=Baud(115_200), watchdog_ms=WatchdogMs(500), boot_wait_ms=BootWaitMs(2000), reply_timeout_ms=ReplyTimeoutMs(200)))]
    fn open(
        py: Python<'_>,
        port: &str,
        robot: Option<&Bound<'_, PyAny>>,
        baud: Baud,
        watchdog_ms: WatchdogMs,
        boot_wait_ms: BootWaitMs,
        reply_timeout_ms: ReplyTimeoutMs,
    ) -> PyResult<PyRig> {
        let (watchdog_ms, boot_wait_ms, reply_timeout_ms) =
            (watchdog_ms.0, boot_wait_ms.0, reply_timeout_ms.0);
        let baud = u32::try_from(baud.0)
            .ok()
            .filter(|&b| b > 0)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "baud must be a positive rate in bit/s (got {})",
                    baud.0
                ))
            })?;
        if watchdog_ms != 0 && !(50..=5000).contains(&watchdog_ms) {
            return Err(PyValueError::new_err(format!(
                "watchdog_ms must be 0 or in 50..=5000 (got {watchdog_ms})"
            )));
        }
        if !(0..=60_000).contains(&boot_wait_ms) {
            return Err(PyValueError::new_err(format!(
                "boot_wait_ms must be in 0..=60000 (got {boot_wait_ms})"
            )));
        }
        if !(10..=10_000).contains(&reply_timeout_ms) {
            return Err(PyValueError::new_err(format!(
                "reply_timeout_ms must be in 10..=10000 (got {reply_timeout_ms})"
            )));
        }
        let (robot, label) = core_robot(robot)?;
        // In range (checked above): the casts are exact.
        let (watchdog_ms, boot_wait_ms, reply_timeout_ms) = (
            watchdog_ms as u16,
            boot_wait_ms as u64,
            reply_timeout_ms as u64,
        );
        let boot_wait = Duration::from_millis(boot_wait_ms);
        let link = py
            .detach(|| SerialTransport::open(port, baud, boot_wait))
            .map_err(|e| RigError::new_err(e.to_string()))?;
        let reply_timeout = Duration::from_millis(reply_timeout_ms);
        PyRig::start(
            py,
            Box::new(link),
            robot,
            label,
            watchdog_ms,
            reply_timeout,
            None,
        )
    }

    /// The built-in model of the board (the firmware's state machine) on the wall clock,
    /// with as many sections as the robot: a missing heartbeat really trips its 500 ms
    /// watchdog. Testing hook: `faults` injects faults as `ancf device --mock-faults` does,
    /// e.g. "hang-at=5" (the board hangs at the host's 5th write; its MCU watchdog resets
    /// it 250 ms later), "cut-at=3", "mute-at=3", "disconnect-at=4", "drop=0.01".
    #[staticmethod]
    #[pyo3(signature = (robot=None, faults=None))]
    fn mock(
        py: Python<'_>,
        robot: Option<&Bound<'_, PyAny>>,
        faults: Option<&str>,
    ) -> PyResult<PyRig> {
        let (robot, label) = core_robot(robot)?;
        let faults: FaultPlan = faults
            .unwrap_or("")
            .parse()
            .map_err(|e: ancf_hw::sim::FaultSpecError| PyValueError::new_err(e.to_string()))?;
        let (link, board) = SimLink::new(SimOptions {
            device: DeviceConfig {
                sections: robot.sections().len() as u8,
                ..DeviceConfig::default()
            },
            faults,
            clock: SimClock::Real,
            ..SimOptions::default()
        });
        let reply_timeout = ClientConfig::default().reply_timeout;
        PyRig::start(
            py,
            Box::new(link),
            robot,
            label,
            0,
            reply_timeout,
            Some(board),
        )
    }

    /// Testing hook for `Rig.mock`: the simulated board's status read on the board itself,
    /// not over the link, so that it also works after `close()`, a failure or Ctrl-C (what
    /// the board really holds, not what the host believes). RigError for a real port.
    fn mock_board_status(&self) -> PyResult<PyRigStatus> {
        match &self.board {
            Some(board) => Ok(PyRigStatus {
                status: board.status(),
            }),
            None => Err(RigError::new_err(
                "mock_board_status is only for Rig.mock (a real board answers status())",
            )),
        }
    }

    /// What the board reported in the handshake (a `RigInfo`: `firmware`, `sections`,
    /// `max_kpa`, `watchdog_ms`, `limits_kpa`, `link`).
    #[getter]
    fn info(&self, py: Python<'_>) -> Py<PyRigInfo> {
        self.info.clone_ref(py)
    }

    /// The longest time, s, from the board's last answer to the rig knowing it has failed,
    /// with no call under way (heartbeat period + reply timeout × attempts).
    #[getter]
    fn detection_bound_s(&self) -> f64 {
        self.rig.detection_bound().as_secs_f64()
    }

    /// How often the heartbeat thread feeds the watchdog when nothing else is sent, s.
    #[getter]
    fn heartbeat_period_s(&self) -> f64 {
        self.rig.keep_alive_period().as_secs_f64()
    }

    /// The rig has failed (no I/O): the next call raises RigError.
    #[getter]
    fn failed(&self) -> bool {
        self.rig.is_failed()
    }

    /// Sets each section's signed pressure, kPa (+ chamber 1, − chamber 2), after checking
    /// them on the host against the robot and the board (ValueError, nothing sent). Returns
    /// the targets the board accepted, kPa (0.1 kPa steps).
    fn set_pressures<'py>(
        &self,
        py: Python<'py>,
        kpa: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let kpa = super::floats(kpa, "kpa")?;
        let pa: Vec<f64> = kpa.iter().map(|p| p * 1e3).collect();
        self.robot.load_from_pressures_pa(&pa).map_err(|e| {
            PyValueError::new_err(format!("{e} ({}); nothing was sent", self.label))
        })?;
        let accepted = py
            .detach(|| self.rig.set_pressures_kpa(&kpa))
            .map_err(rig_err)?;
        let v: Vec<f64> = accepted
            .as_slice()
            .iter()
            .map(|&h| h as f64 / 10.0)
            .collect();
        Ok(v.into_pyarray(py))
    }

    /// Sets every setpoint to zero; the session and the heartbeat go on.
    fn vent(&self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.rig.vent()).map_err(rig_err)
    }

    /// The board's status (a `RigStatus`: `targets_kpa`, `outputs_kpa`, `armed`, `vented`,
    /// `watchdog_trips`, `bad_frames`, `faults`), over the link.
    fn status(&self, py: Python<'_>) -> PyResult<PyRigStatus> {
        let status = py.detach(|| self.rig.status()).map_err(rig_err)?;
        Ok(PyRigStatus { status })
    }

    /// Vents, stops the heartbeat and ends the session. Raises RigError if the rig had
    /// failed or the vent was not acknowledged (the board then vents by itself one
    /// watchdog time later). Closing twice is fine.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.rig.close()).map_err(rig_err)
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// Vents and closes; an error closing is raised only if the block raised nothing.
    #[pyo3(signature = (exc_type, _exc, _tb))]
    fn __exit__(
        &self,
        py: Python<'_>,
        exc_type: Option<&Bound<'_, PyType>>,
        _exc: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let closed = self.close(py);
        if exc_type.is_none() {
            closed?;
        }
        Ok(false)
    }

    /// Refused: a rig is an open session with a board.
    fn __reduce__(&self) -> PyResult<()> {
        Err(super::results::state::unpicklable(
            "Rig",
            "it is an open session with a board (a link and its heartbeat thread); open a new \
             one with Rig.open or Rig.mock",
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Rig(link='{}', sections={}, failed={})",
            self.rig.describe(),
            self.rig.info().sections,
            if self.rig.is_failed() {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// Adds `Rig`, `RigInfo`, `RigStatus` and `RigError` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RigError", py.get_type::<RigError>())?;
    m.add_class::<PyRig>()?;
    m.add_class::<PyRigInfo>()?;
    m.add_class::<PyRigStatus>()?;
    Ok(())
}
