//! The pure-Rust layer under the Python module: requests in plain Rust types, answers with
//! typed error kinds. Everything here is testable without an interpreter; `python.rs` only
//! converts arguments and results.
//!
//! A [`Model`] is a validated robot with its solver, built once, plus caches that never
//! change an answer: the inverse atlases (one per payload, deterministic), the tracker that
//! [`Model::track`] reuses (reset before each batch, so only its atlas carries over) and the
//! model of the last other base angle asked for.

use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ancf_core::{
    ActuationError, ActuationJacobian, Atlas, InverseError, InverseSolution, Load, PointStatus,
    Robot, RobotError, Solution, SolveError, Solver, Target, Tracker, DEFAULT_NODE_CAPACITY,
    MAX_SECTIONS,
};

use crate::robot_file::{deg_to_rad, rad_to_deg, RobotFile, RobotFileError};

/// Node capacity of every solver of the module (the CLI's).
pub const N: usize = DEFAULT_NODE_CAPACITY;
/// The solver of the module.
pub type ModelSolver = Solver<f64, N>;
/// A forward solution.
pub type Sol = Solution<f64, N>;
/// An inverse solution.
pub type InvSol = InverseSolution<f64, N>;

/// Signed pressures per section in an atlas: 9 (the CLI's and [`Tracker::new`]'s grid).
pub const ATLAS_PER_SECTION: usize = 9;
/// Atlases kept per model (one per payload value, most recently built last).
const ATLAS_CACHE: usize = 8;

/// Which Python exception an error becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad input: `ValueError`.
    Value,
    /// The solver did not find an equilibrium: `ancf.ConvergenceError`.
    Convergence,
    /// No solution within the pressure limits (or on the branch followed):
    /// `ancf.UnreachableError`.
    Unreachable,
}

/// An error with the Rust message and the exception it maps to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The exception class.
    pub kind: ErrorKind,
    /// The message (the core's, prefixed with what failed).
    pub message: String,
}

impl Error {
    /// A `ValueError`.
    pub fn value(message: impl Into<String>) -> Self {
        Error {
            kind: ErrorKind::Value,
            message: message.into(),
        }
    }

    /// The same error with `prefix: ` before its message.
    pub fn context(mut self, prefix: &str) -> Self {
        self.message = format!("{prefix}: {}", self.message);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// Input errors of the solver are `ValueError`s; what remains is a solver outcome.
pub fn solve_error_kind(e: &SolveError) -> ErrorKind {
    match e {
        SolveError::TooManyNodes { .. }
        | SolveError::WrongTorqueCount { .. }
        | SolveError::InvalidLoad { .. }
        | SolveError::StartMismatch { .. } => ErrorKind::Value,
        _ => ErrorKind::Convergence,
    }
}

/// Inverse errors: bad targets are `ValueError`s; folds, pressure limits and "no solution"
/// are `UnreachableError`s; solver failures are `ConvergenceError`s.
pub fn inverse_error_kind(e: &InverseError) -> ErrorKind {
    match e {
        InverseError::Unsupported { .. } | InverseError::InvalidTarget => ErrorKind::Value,
        InverseError::Solve(s) => solve_error_kind(s),
        InverseError::Fold { .. } | InverseError::Unreachable { .. } | InverseError::NoSolution => {
            ErrorKind::Unreachable
        }
        _ => ErrorKind::Convergence,
    }
}

impl From<SolveError> for Error {
    fn from(e: SolveError) -> Self {
        Error {
            kind: solve_error_kind(&e),
            message: e.to_string(),
        }
    }
}

impl From<InverseError> for Error {
    fn from(e: InverseError) -> Self {
        Error {
            kind: inverse_error_kind(&e),
            message: e.to_string(),
        }
    }
}

impl From<RobotError> for Error {
    fn from(e: RobotError) -> Self {
        Error::value(e.to_string())
    }
}

impl From<ActuationError> for Error {
    fn from(e: ActuationError) -> Self {
        Error::value(e.to_string())
    }
}

impl From<RobotFileError> for Error {
    fn from(e: RobotFileError) -> Self {
        Error::value(e.to_string())
    }
}

/// A robot described by the robot file's keys (the TOML file as a JSON-like value), with
/// unknown keys refused exactly as in a file.
pub fn robot_from_value(value: serde_json::Value) -> Result<Robot<f64>, Error> {
    let file: RobotFile = serde_json::from_value(value)
        .map_err(|e| Error::value(format!("robot description: {e}")))?;
    Ok(file.to_robot()?)
}

/// The robot file's keys and values of a robot (kPa, degrees), as a JSON-like value.
pub fn robot_to_value(robot: &Robot<f64>) -> serde_json::Value {
    // A RobotFile holds only numbers, strings of keys and lists: serialising cannot fail.
    serde_json::to_value(RobotFile::from_robot(robot)).unwrap_or(serde_json::Value::Null)
}

/// Refuses a payload that is not a finite, non-negative mass.
pub fn check_payload(payload_kg: f64) -> Result<(), Error> {
    if payload_kg.is_finite() && payload_kg >= 0.0 {
        Ok(())
    } else {
        Err(Error::value(format!(
            "payload_kg must be a finite mass, not negative (got {payload_kg})"
        )))
    }
}

fn check_count(what: &str, given: usize, sections: usize) -> Result<(), Error> {
    if given == sections {
        Ok(())
    } else {
        Err(Error::value(format!(
            "{what}: {given} values given for a robot with {sections} sections"
        )))
    }
}

fn check_finite(what: &str, values: &[f64]) -> Result<(), Error> {
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((i, v)) => Err(Error::value(format!(
            "{what}: section {}: {v} is not a finite number",
            i + 1
        ))),
        None => Ok(()),
    }
}

/// An atlas of the size the robot needs.
pub enum AnyAtlas {
    /// Two sections: 9 × 9.
    Two(Box<Atlas<f64, 81>>),
    /// Three sections: 9³.
    Three(Box<Atlas<f64, 729>>),
}

/// The core's trajectory state machine together with the solver it steps with.
pub struct OwnedTracker {
    inner: TrackerKind,
    last: Option<InvSol>,
    solver: Arc<ModelSolver>,
}

enum TrackerKind {
    Two(Box<Tracker<f64, N, 81>>),
    Three(Box<Tracker<f64, N, 729>>),
}

impl OwnedTracker {
    /// A tracker for a 2- or 3-section robot (others have no square inverse problem).
    fn new(solver: Arc<ModelSolver>) -> Result<Self, Error> {
        let inner = match solver.robot().sections().len() {
            2 => TrackerKind::Two(Box::default()),
            3 => TrackerKind::Three(Box::default()),
            s => {
                return Err(Error::value(format!(
                    "tracking needs a 2-section robot (tip positions) or a 3-section one (positions and angles); this one has {s}"
                )))
            }
        };
        Ok(OwnedTracker {
            inner,
            last: None,
            solver,
        })
    }

    /// Forgets the previous point (keeps the atlas, which depends only on the payload).
    pub fn reset(&mut self) {
        match &mut self.inner {
            TrackerKind::Two(t) => t.reset(),
            TrackerKind::Three(t) => t.reset(),
        }
        self.last = None;
    }

    /// The solution of the last point, if it was reached.
    pub fn last(&self) -> Option<&InvSol> {
        self.last.as_ref()
    }

    fn step(&mut self, target: &Target<f64>, payload_kg: f64) -> ancf_core::TrackPoint<f64, N> {
        let p = match &mut self.inner {
            TrackerKind::Two(t) => t.step(&self.solver, target, payload_kg),
            TrackerKind::Three(t) => t.step(&self.solver, target, payload_kg),
        };
        self.last = p.solution;
        p
    }
}

/// A robot, its solver and the caches.
pub struct Model {
    robot: Robot<f64>,
    solver: Arc<ModelSolver>,
    atlases: Mutex<Vec<(f64, Arc<AnyAtlas>)>>,
    tracker: Mutex<Option<OwnedTracker>>,
    rebased: Mutex<Option<Arc<Model>>>,
}

impl fmt::Debug for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Model")
            .field("robot", &self.robot)
            .finish_non_exhaustive()
    }
}

/// Pressures or torques, one per section.
#[derive(Clone, Copy, Debug)]
pub enum Actuation<'a> {
    /// Signed pressures, kPa (+ feeds chamber 1, − chamber 2).
    PressuresKpa(&'a [f64]),
    /// Section torques, N·m (positive bends counter-clockwise).
    TorquesNm(&'a [f64]),
}

/// A forward solution and what produced it.
#[derive(Clone)]
pub struct ForwardOut {
    /// The model solved (base angle applied).
    pub model: Arc<Model>,
    /// The equilibrium.
    pub solution: Sol,
    /// The signed pressures, kPa, when given (first `sections` entries).
    pub pressures_kpa: Option<[f64; MAX_SECTIONS]>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Time of the Rust solve alone.
    pub solve_time: Duration,
}

/// An inverse solution and what produced it.
#[derive(Clone)]
pub struct InverseOut {
    /// The model solved (base angle applied).
    pub model: Arc<Model>,
    /// The solution.
    pub solution: InvSol,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Time of the Rust solve alone (atlas builds excluded).
    pub solve_time: Duration,
}

/// What happened at a trajectory point.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Solved, continuous with the previous point (or a first point).
    Ok,
    /// Solved afresh on another branch: the robot would jump here.
    BranchJump,
    /// No solution within the limits (the reason, as the CLI writes it).
    Unreachable(String),
}

impl Status {
    /// The CLI's label: `ok`, `branch-jump` or `unreachable: <reason>`.
    pub fn label(&self) -> String {
        match self {
            Status::Ok => "ok".into(),
            Status::BranchJump => "branch-jump".into(),
            Status::Unreachable(why) => format!("unreachable: {why}"),
        }
    }
}

/// A tracked batch.
pub struct TrackOut {
    /// The model solved.
    pub model: Arc<Model>,
    /// Sections (columns of the pressure and torque rows).
    pub sections: usize,
    /// Targets, `[x, y]` per point, m.
    pub targets_m: Vec<[f64; 2]>,
    /// Target tip angles, rad (three sections).
    pub target_angles_rad: Option<Vec<f64>>,
    /// Payload per point, kg.
    pub payload_kg: Vec<f64>,
    /// What happened, per point.
    pub status: Vec<Status>,
    /// The solutions (`None` where unreachable).
    pub solutions: Vec<Option<InvSol>>,
    /// Solve time per point (an atlas build included where one was needed).
    pub point_times: Vec<Duration>,
    /// Wall time of the batch in Rust (atlas builds included).
    pub time: Duration,
}

/// Payload of a batch: one for all points, or one per point.
#[derive(Clone, Copy, Debug)]
pub enum Payloads<'a> {
    /// The same payload for every point, kg.
    All(f64),
    /// One per point, kg.
    PerPoint(&'a [f64]),
}

/// A target for a robot of `sections` sections: a position (2 sections) or a position and
/// tip angle (3 sections).
pub fn target_for(
    sections: usize,
    x_m: f64,
    y_m: f64,
    angle_rad: Option<f64>,
) -> Result<Target<f64>, Error> {
    if !(x_m.is_finite() && y_m.is_finite()) {
        return Err(Error::value(format!(
            "target_m: ({x_m}, {y_m}) is not a finite position"
        )));
    }
    match (sections, angle_rad) {
        (2, None) => Ok(Target::position(x_m, y_m)),
        (3, Some(a)) if a.is_finite() => Ok(Target::Pose {
            x_m,
            y_m,
            angle_rad: a,
        }),
        (3, Some(a)) => Err(Error::value(format!(
            "target_angle_rad: {a} is not a finite angle"
        ))),
        (2, Some(_)) => Err(Error::value(
            "a 2-section robot takes tip positions only (its tip angle follows): leave out the target angle",
        )),
        (3, None) => Err(Error::value(
            "a 3-section robot takes a tip position and angle: give the target angle (rad)",
        )),
        (s, a) => Err(InverseError::Unsupported {
            sections: s,
            target_dims: if a.is_some() { 3 } else { 2 },
        }
        .into()),
    }
}

impl Model {
    /// Validates the robot against the solver capacity and prepares its solver.
    pub fn new(robot: Robot<f64>) -> Result<Arc<Self>, Error> {
        let solver = ModelSolver::new(&robot)?;
        Ok(Arc::new(Model {
            robot,
            solver: Arc::new(solver),
            atlases: Mutex::new(Vec::new()),
            tracker: Mutex::new(None),
            rebased: Mutex::new(None),
        }))
    }

    /// The robot.
    pub fn robot(&self) -> &Robot<f64> {
        &self.robot
    }

    /// The solver.
    pub fn solver(&self) -> &ModelSolver {
        &self.solver
    }

    /// Base angle, degrees.
    pub fn base_angle_deg(&self) -> f64 {
        rad_to_deg(self.robot.base().angle_rad)
    }

    /// The model with another base angle (degrees; `None`: this one). The last one built is
    /// kept, so repeated calls with the same angle cost nothing.
    pub fn rebased(self: &Arc<Self>, base_angle_deg: Option<f64>) -> Result<Arc<Self>, Error> {
        let Some(deg) = base_angle_deg else {
            return Ok(Arc::clone(self));
        };
        if !deg.is_finite() {
            return Err(Error::value(format!(
                "base_angle_deg must be finite (got {deg})"
            )));
        }
        let rad = deg_to_rad(deg);
        if rad == self.robot.base().angle_rad {
            return Ok(Arc::clone(self));
        }
        let mut slot = self.rebased.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(m) = slot.as_ref() {
            if m.robot.base().angle_rad == rad {
                return Ok(Arc::clone(m));
            }
        }
        let m = Model::new(self.robot.with_base_angle_rad(rad)?)?;
        *slot = Some(Arc::clone(&m));
        Ok(m)
    }

    /// Forward statics (cold, or warm from `start`).
    pub fn forward(
        self: &Arc<Self>,
        actuation: Actuation<'_>,
        payload_kg: f64,
        start: Option<&Sol>,
    ) -> Result<ForwardOut, Error> {
        check_payload(payload_kg)?;
        let robot = &self.robot;
        let s = robot.sections().len();
        let (load, pressures_kpa) = match actuation {
            Actuation::PressuresKpa(p) => {
                check_count("pressures_kpa", p.len(), s)?;
                let mut pa = [0.0; MAX_SECTIONS];
                let mut kpa = [0.0; MAX_SECTIONS];
                for i in 0..s {
                    pa[i] = p[i] * 1e3;
                    kpa[i] = p[i];
                }
                let load = robot
                    .load_from_pressures_pa(&pa[..s])
                    .map_err(|e| Error::from(e).context("pressures_kpa"))?;
                (load, Some(kpa))
            }
            Actuation::TorquesNm(m) => {
                check_count("torques_n_m", m.len(), s)?;
                check_finite("torques_n_m", m)?;
                (Load::from_torques(m)?, None)
            }
        };
        let load = load.with_payload_kg(payload_kg);
        let t0 = Instant::now();
        let result = match start {
            None => self.solver.solve(&load),
            Some(st) => self.solver.solve_from(st, &load),
        };
        let solve_time = t0.elapsed();
        let solution = result.map_err(|e| Error::from(e).context("forward solve failed"))?;
        Ok(ForwardOut {
            model: Arc::clone(self),
            solution,
            pressures_kpa,
            payload_kg,
            solve_time,
        })
    }

    /// The atlas for `payload_kg`, built on first use and kept.
    fn atlas(&self, payload_kg: f64) -> Result<Arc<AnyAtlas>, Error> {
        {
            let cache = self.atlases.lock().unwrap_or_else(|p| p.into_inner());
            if let Some((_, a)) = cache.iter().find(|(m, _)| *m == payload_kg) {
                return Ok(Arc::clone(a));
            }
        }
        // Built outside the lock (milliseconds); a concurrent build of the same atlas gives
        // the same entries.
        let s = self.robot.sections().len();
        let load = Load::from_torques(&[0.0; MAX_SECTIONS][..s])?.with_payload_kg(payload_kg);
        let atlas = Arc::new(match s {
            2 => AnyAtlas::Two(Box::new(Atlas::build(
                &*self.solver,
                &load,
                ATLAS_PER_SECTION,
            )?)),
            _ => AnyAtlas::Three(Box::new(Atlas::build(
                &*self.solver,
                &load,
                ATLAS_PER_SECTION,
            )?)),
        });
        let mut cache = self.atlases.lock().unwrap_or_else(|p| p.into_inner());
        if cache.len() >= ATLAS_CACHE {
            cache.remove(0);
        }
        cache.push((payload_kg, Arc::clone(&atlas)));
        Ok(atlas)
    }

    /// Inverse statics: cold (the atlas seeds, smallest largest relative pressure), or warm
    /// from `start` (the solution continuous with it).
    pub fn inverse(
        self: &Arc<Self>,
        target: &Target<f64>,
        payload_kg: f64,
        start: Option<&Sol>,
    ) -> Result<InverseOut, Error> {
        check_payload(payload_kg)?;
        let s = self.robot.sections().len();
        let (result, solve_time) = match start {
            Some(st) => {
                let load =
                    Load::from_torques(&[0.0; MAX_SECTIONS][..s])?.with_payload_kg(payload_kg);
                let t0 = Instant::now();
                let r = self.solver.inverse_from(st, target, &load);
                (r, t0.elapsed())
            }
            None => {
                let atlas = self.atlas(payload_kg)?;
                let t0 = Instant::now();
                let r = match &*atlas {
                    AnyAtlas::Two(a) => self.solver.inverse(a, target),
                    AnyAtlas::Three(a) => self.solver.inverse(a, target),
                };
                (r, t0.elapsed())
            }
        };
        let solution = result.map_err(inverse_failure)?;
        Ok(InverseOut {
            model: Arc::clone(self),
            solution,
            payload_kg,
            solve_time,
        })
    }

    /// Every distinct stable, forward-consistent solution the atlas seeds find, smallest
    /// largest relative pressure first.
    pub fn inverse_all(
        self: &Arc<Self>,
        target: &Target<f64>,
        payload_kg: f64,
    ) -> Result<Vec<InverseOut>, Error> {
        // The core fills a caller's buffer of solutions, and a solution can only be made by
        // the solver: the best one (a cold inverse) serves as the buffer's filler.
        let first = self.inverse(target, payload_kg, None)?;
        let atlas = self.atlas(payload_kg)?;
        let mut out = [first.solution; ancf_core::inverse::SEEDS];
        let t0 = Instant::now();
        let found = match &*atlas {
            AnyAtlas::Two(a) => self.solver.inverse_all(a, target, &mut out),
            AnyAtlas::Three(a) => self.solver.inverse_all(a, target, &mut out),
        }
        .map_err(inverse_failure)?;
        let solve_time = t0.elapsed();
        Ok(out[..found]
            .iter()
            .map(|sol| InverseOut {
                model: Arc::clone(self),
                solution: *sol,
                payload_kg,
                solve_time,
            })
            .collect())
    }

    /// A fresh tracker of this model (the core's state machine).
    pub fn tracker(&self) -> Result<OwnedTracker, Error> {
        OwnedTracker::new(Arc::clone(&self.solver))
    }

    /// Tracks a trajectory from scratch (the first point cold): the same answers as a new
    /// [`Tracker`], which is what the CLI's `ancf track` runs. The model's tracker is reused
    /// (reset first) so that its atlas is not rebuilt for every batch.
    pub fn track(
        self: &Arc<Self>,
        targets_m: &[[f64; 2]],
        target_angles_rad: Option<&[f64]>,
        payloads: Payloads<'_>,
    ) -> Result<TrackOut, Error> {
        let cached = match self.tracker.try_lock() {
            Ok(mut slot) => slot.take(),
            // Another thread is tracking with it: use a fresh one.
            Err(_) => None,
        };
        let mut tracker = match cached {
            Some(t) => t,
            None => self.tracker()?,
        };
        tracker.reset();
        let result = self.track_with(&mut tracker, targets_m, target_angles_rad, payloads);
        if let Ok(mut slot) = self.tracker.try_lock() {
            *slot = Some(tracker);
        }
        result
    }

    /// Tracks a trajectory with `tracker`, continuing from its previous point.
    pub fn track_with(
        self: &Arc<Self>,
        tracker: &mut OwnedTracker,
        targets_m: &[[f64; 2]],
        target_angles_rad: Option<&[f64]>,
        payloads: Payloads<'_>,
    ) -> Result<TrackOut, Error> {
        if !Arc::ptr_eq(&tracker.solver, &self.solver) {
            return Err(Error::value("the tracker belongs to another robot"));
        }
        let m = targets_m.len();
        let s = self.robot.sections().len();
        if let Some(a) = target_angles_rad {
            if a.len() != m {
                return Err(Error::value(format!(
                    "target_angles_rad: {} angles for {m} targets",
                    a.len()
                )));
            }
        }
        let payload_at = |i: usize| match payloads {
            Payloads::All(p) => p,
            Payloads::PerPoint(p) => p[i],
        };
        match payloads {
            Payloads::All(p) => check_payload(p)?,
            Payloads::PerPoint(p) => {
                if p.len() != m {
                    return Err(Error::value(format!(
                        "payload_kg: {} payloads for {m} targets",
                        p.len()
                    )));
                }
                for (i, v) in p.iter().enumerate() {
                    check_payload(*v).map_err(|e| e.context(&format!("point {i}")))?;
                }
            }
        }
        // Every target is checked before the first is solved.
        let mut targets = Vec::with_capacity(m);
        for (i, t) in targets_m.iter().enumerate() {
            let angle = target_angles_rad.map(|a| a[i]);
            targets.push(
                target_for(s, t[0], t[1], angle).map_err(|e| e.context(&format!("point {i}")))?,
            );
        }
        let mut out = TrackOut {
            model: Arc::clone(self),
            sections: s,
            targets_m: targets_m.to_vec(),
            target_angles_rad: target_angles_rad.map(<[f64]>::to_vec),
            payload_kg: (0..m).map(payload_at).collect(),
            status: Vec::with_capacity(m),
            solutions: Vec::with_capacity(m),
            point_times: Vec::with_capacity(m),
            time: Duration::ZERO,
        };
        let t0 = Instant::now();
        for (i, target) in targets.iter().enumerate() {
            let ti = Instant::now();
            let p = tracker.step(target, payload_at(i));
            out.point_times.push(ti.elapsed());
            out.status.push(match p.status {
                PointStatus::Ok => Status::Ok,
                PointStatus::BranchJump(_) => Status::BranchJump,
                PointStatus::Unreachable(e) => Status::Unreachable(reason(&e)),
            });
            out.solutions.push(p.solution);
        }
        out.time = t0.elapsed();
        Ok(out)
    }
}

/// An inverse error: the core's message ("unreachable: …" says it all), prefixed with
/// "inverse solve failed" for solver failures.
fn inverse_failure(e: InverseError) -> Error {
    let e = Error::from(e);
    match e.kind {
        ErrorKind::Convergence => e.context("inverse solve failed"),
        _ => e,
    }
}

/// An inverse error as the CLI's reason, without the core's own "unreachable: " prefix.
pub fn reason(e: &InverseError) -> String {
    let text = e.to_string();
    match text.strip_prefix("unreachable: ") {
        Some(rest) => rest.to_string(),
        None => text,
    }
}

/// The actuation Jacobian (paper eq. 33) in arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct JacobianOut {
    /// Sections (columns).
    pub sections: usize,
    /// Nodes (base included, its rows zero).
    pub nodes: usize,
    /// Tip x, y (m) and angle (rad) per N·m of each section's torque: row-major (3, S).
    pub tip_per_n_m: Vec<f64>,
    /// The same per kPa of each section's signed pressure (the chamber its torque's sign
    /// selects; chamber 1 at zero torque): row-major (3, S).
    pub tip_per_kpa: Vec<f64>,
    /// `∂q_k/∂M_i`: row-major (n, 4, S).
    pub nodes_per_n_m: Vec<f64>,
}

impl Model {
    /// The actuation Jacobian at an equilibrium of this model.
    pub fn actuation_jacobian(&self, solution: &Sol) -> Result<JacobianOut, Error> {
        let jac: Box<ActuationJacobian<f64, N>> = Box::new(
            self.solver
                .actuation_jacobian(solution)
                .map_err(|e| Error::from(e).context("actuation Jacobian"))?,
        );
        let s = jac.sections;
        let n = self.solver.node_count();
        let mut tip_per_n_m = vec![0.0; 3 * s];
        let mut tip_per_kpa = vec![0.0; 3 * s];
        let torques = solution.torques_n_m();
        for i in 0..s {
            let sec = &self.robot.sections()[i];
            let c = sec.chamber_coefficients();
            let dm_dp_pa = if torques[i] >= 0.0 || c.len() < 2 {
                c[0]
            } else {
                -c[1]
            };
            for r in 0..3 {
                tip_per_n_m[r * s + i] = jac.tip[r][i];
                tip_per_kpa[r * s + i] = jac.tip[r][i] * dm_dp_pa * 1e3;
            }
        }
        let mut nodes_per_n_m = vec![0.0; n * 4 * s];
        for k in 1..n {
            for c in 0..4 {
                for i in 0..s {
                    nodes_per_n_m[(k * 4 + c) * s + i] = jac.columns[i][k - 1][c];
                }
            }
        }
        Ok(JacobianOut {
            sections: s,
            nodes: n,
            tip_per_n_m,
            tip_per_kpa,
            nodes_per_n_m,
        })
    }
}

/// The JSON object of `ancf forward --json` for a forward solution (same keys and values).
pub fn forward_json(f: &ForwardOut) -> serde_json::Value {
    let sol = &f.solution;
    let tip = sol.tip();
    let s = f.model.robot.sections().len();
    let mut o = serde_json::Map::new();
    o.insert(
        "tip".into(),
        serde_json::json!({"x_m": tip.x_m, "y_m": tip.y_m, "angle_rad": tip.angle_rad}),
    );
    o.insert(
        "nodes".into(),
        sol.config
            .nodes()
            .iter()
            .map(|q| serde_json::json!([q[0], q[1], q[2], q[3]]))
            .collect(),
    );
    o.insert("torques_n_m".into(), sol.torques_n_m().to_vec().into());
    if let Some(p) = &f.pressures_kpa {
        o.insert("pressures_kpa".into(), p[..s].to_vec().into());
    }
    o.insert("payload_kg".into(), f.payload_kg.into());
    o.insert("base_angle_deg".into(), f.model.base_angle_deg().into());
    o.insert("iterations".into(), sol.iterations.into());
    o.insert("residual".into(), sol.residual.into());
    o.insert("stable".into(), sol.stable.into());
    serde_json::Value::Object(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Arc<Model> {
        Model::new(Robot::paper()).unwrap()
    }

    fn circle(i: usize) -> [f64; 2] {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 38.0;
        [0.08 + 0.02 * a.cos(), -0.27 + 0.02 * a.sin()]
    }

    #[test]
    fn errors_map_to_the_documented_exceptions() {
        let m = paper();
        let e = |r: Result<ForwardOut, Error>| r.err().unwrap().kind;
        assert_eq!(
            e(m.forward(Actuation::PressuresKpa(&[250.0, 0.0]), 0.0, None)),
            ErrorKind::Value
        );
        assert_eq!(
            e(m.forward(Actuation::PressuresKpa(&[f64::NAN, 0.0]), 0.0, None)),
            ErrorKind::Value
        );
        assert_eq!(
            e(m.forward(Actuation::PressuresKpa(&[1.0]), 0.0, None)),
            ErrorKind::Value
        );
        assert_eq!(
            e(m.forward(Actuation::TorquesNm(&[0.1, f64::INFINITY]), 0.0, None)),
            ErrorKind::Value
        );
        assert_eq!(
            e(m.forward(Actuation::PressuresKpa(&[1.0, 1.0]), -1.0, None)),
            ErrorKind::Value
        );
        let far = Target::position(0.5, 0.5);
        let err = m.inverse(&far, 0.0, None).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Unreachable, "{err}");
        assert_eq!(
            inverse_error_kind(&InverseError::Solve(SolveError::Singular)),
            ErrorKind::Convergence
        );
        assert_eq!(
            solve_error_kind(&SolveError::NotConverged {
                iterations: 1,
                residual: 1.0
            }),
            ErrorKind::Convergence
        );
        assert_eq!(
            target_for(2, 0.1, 0.1, Some(0.0)).unwrap_err().kind,
            ErrorKind::Value
        );
        assert_eq!(
            target_for(2, f64::NAN, 0.1, None).unwrap_err().kind,
            ErrorKind::Value
        );
    }

    #[test]
    fn the_batch_equals_point_by_point_inverses() {
        let m = paper();
        let targets: Vec<[f64; 2]> = (0..=12).map(circle).collect();
        let batch = m.track(&targets, None, Payloads::All(0.03)).unwrap();
        assert!(batch.status.iter().all(|s| *s == Status::Ok));
        let mut prev: Option<InvSol> = None;
        for (i, t) in targets.iter().enumerate() {
            let target = Target::position(t[0], t[1]);
            let one = m
                .inverse(&target, 0.03, prev.as_ref().map(|p| &p.solution))
                .unwrap();
            let b = batch.solutions[i].unwrap();
            assert_eq!(one.solution.pressures_pa(), b.pressures_pa(), "point {i}");
            assert_eq!(one.solution.solution.config, b.solution.config);
            prev = Some(one.solution);
        }
        // A second batch (the tracker reused and reset) gives the same answers.
        let again = m.track(&targets, None, Payloads::All(0.03)).unwrap();
        for (a, b) in again.solutions.iter().zip(&batch.solutions) {
            assert_eq!(a.unwrap().pressures_pa(), b.unwrap().pressures_pa());
        }
    }

    #[test]
    fn unreachable_points_are_reported_not_raised() {
        let m = paper();
        let targets = [circle(0), [0.5, 0.5], circle(1)];
        let out = m.track(&targets, None, Payloads::All(0.0)).unwrap();
        assert_eq!(out.status[0], Status::Ok);
        assert!(matches!(out.status[1], Status::Unreachable(_)));
        assert!(out.status[1].label().starts_with("unreachable: "));
        assert!(!out.status[1]
            .label()
            .starts_with("unreachable: unreachable"));
        assert!(out.solutions[1].is_none());
        assert_eq!(out.status[2], Status::Ok);
    }

    #[test]
    fn robot_values_round_trip_and_refuse_unknown_keys() {
        let v = robot_to_value(&Robot::paper());
        assert_eq!(robot_from_value(v.clone()).unwrap(), Robot::paper());
        let mut bad = v.clone();
        bad["section"][0]["lenght_m"] = 0.1.into();
        let e = robot_from_value(bad).unwrap_err();
        assert!(e.message.contains("lenght_m"), "{e}");
        let mut bad = v;
        bad["section"][1]["ei_n_m2"] = (-1.0).into();
        let e = robot_from_value(bad).unwrap_err();
        assert!(
            e.message.contains("section 2") && e.message.contains("ei_n_m2"),
            "{e}"
        );
    }

    #[test]
    fn rebased_models_are_cached_and_exact() {
        let m = paper();
        assert!(Arc::ptr_eq(&m.rebased(Some(-90.0)).unwrap(), &m));
        let h = m.rebased(Some(0.0)).unwrap();
        assert!(Arc::ptr_eq(&h, &m.rebased(Some(0.0)).unwrap()));
        assert_eq!(h.robot().base().angle_rad, 0.0);
        assert_eq!(
            m.rebased(Some(f64::NAN)).unwrap_err().kind,
            ErrorKind::Value
        );
    }

    #[test]
    fn the_jacobian_matches_a_finite_difference() {
        let m = paper();
        let f = |m1: f64| {
            m.forward(Actuation::TorquesNm(&[m1, -0.05]), 0.03, None)
                .unwrap()
        };
        let base = f(0.1);
        let j = m.actuation_jacobian(&base.solution).unwrap();
        let h = 1e-6;
        let (a, b) = (f(0.1 + h).solution.tip(), f(0.1 - h).solution.tip());
        let fd_x = (a.x_m - b.x_m) / (2.0 * h);
        assert!(
            (j.tip_per_n_m[0] - fd_x).abs() < 1e-5 * fd_x.abs().max(1.0),
            "{} {fd_x}",
            j.tip_per_n_m[0]
        );
        assert_eq!(j.nodes_per_n_m.len(), 9 * 4 * 2);
        assert!(j.nodes_per_n_m[..8].iter().all(|v| *v == 0.0));
        // Section 1 at positive torque: chamber 1, 1.23e-6 m³ = 1.23e-3 N·m per kPa.
        assert!((j.tip_per_kpa[0] - j.tip_per_n_m[0] * 1.23e-3).abs() < 1e-15);
    }
}
