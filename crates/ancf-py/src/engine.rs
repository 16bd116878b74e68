//! The pure-Rust layer under the Python module: requests in plain Rust types, answers with
//! typed error kinds. Everything here is testable without an interpreter; `python.rs` only
//! converts arguments and results.
//!
//! A [`Model`] is a validated robot with its solver, built once, plus caches that never
//! change an answer: the inverse atlases (one per payload, deterministic), the tracker that
//! [`Model::track`] reuses (reset before each batch, so only its atlas carries over) and the
//! model of the last other base angle asked for.
//!
//! The design tools are here too: [`Model::workspace`] (the `ancf-workspace` Monte Carlo,
//! as `ancf workspace` runs it) and [`identify_flexural`] / [`identify_chambers`]
//! (`ancf_core::identify`, as `ancf identify` runs it), with the CLI's JSON objects.

use std::fmt::{self, Write as _};
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ancf_core::{
    ActuationError, ActuationJacobian, Atlas, InverseError, InverseSolution, Load, PointStatus,
    Robot, RobotError, Solution, SolveError, Solver, Target, Tracker, DEFAULT_NODE_CAPACITY,
    MAX_SECTIONS,
};

use ancf_core::identify::{
    fit_chambers, fit_chambers_model, BendingTest, Cantilever, ChamberFits, FlexuralFit,
    IdentifyError, LoadingTest,
};
use ancf_workspace::{
    analyse, reduction_pct, AreaOptions, Estimator, MonteCarlo, Workspace, WorkspaceError,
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
    /// The caller asked to stop (Python: Ctrl-C): `KeyboardInterrupt`.
    Interrupted,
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
        let mut out = [first.solution; ancf_core::INVERSE_SEEDS];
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
    o.insert("max_stretch".into(), sol.config.max_stretch().into());
    serde_json::Value::Object(o)
}

// ---------------------------------------------------------------------------------------
// Workspace (the `ancf-workspace` library, as `ancf workspace` runs it)

/// Samples between two questions to the caller whether to stop (Python: Ctrl-C).
pub const INTERRUPT_EVERY: usize = 1024;

/// The estimator of a name: `cells` (the default, [`Estimator::PressureCells`]) or `points`.
pub fn parse_estimator(name: &str) -> Result<Estimator, Error> {
    match name {
        "cells" => Ok(Estimator::default()),
        "points" => Ok(Estimator::Points),
        other => Err(Error::value(format!(
            "estimator must be \"cells\" or \"points\" (got {other:?})"
        ))),
    }
}

impl From<WorkspaceError> for Error {
    fn from(e: WorkspaceError) -> Self {
        match e {
            WorkspaceError::Solver(s) => s.into(),
            other => Error::value(other.to_string()),
        }
    }
}

/// A workspace analysis: the options of `ancf workspace`.
#[derive(Clone, Debug)]
pub struct WorkspaceRequest {
    /// Payloads, kg; reductions are relative to the first.
    pub payloads_kg: Vec<f64>,
    /// Samples per payload, seed, threads, warm starts.
    pub monte_carlo: MonteCarlo,
    /// How the samples become an area.
    pub estimator: Estimator,
    /// Grid cell, mm; `None` for the estimator's default.
    pub cell_mm: Option<f64>,
    /// Keep every sample's tip and pressures.
    pub return_samples: bool,
}

/// What the payloads of one analysis share.
#[derive(Debug)]
pub struct WorkspaceInfo {
    /// The model sampled (base angle applied).
    pub model: Arc<Model>,
    /// Sampling used.
    pub monte_carlo: MonteCarlo,
    /// The estimator.
    pub estimator: Estimator,
    /// Grid cell, m.
    pub cell_m: f64,
}

impl WorkspaceInfo {
    /// The `estimator` line of `ancf workspace --json`.
    pub fn description(&self) -> String {
        format!(
            "{}; {} samples per payload, seed {}, signed pressures uniform over each section's range (both chambers), {} solves",
            self.estimator.describe(self.cell_m),
            self.monte_carlo.samples,
            self.monte_carlo.seed,
            if self.monte_carlo.warm_start {
                "warm-started"
            } else {
                "cold"
            }
        )
    }
}

/// The workspace of one payload.
#[derive(Clone, Debug)]
pub struct PayloadWorkspace {
    /// The library's result.
    pub workspace: Workspace,
    /// Reduction of the area relative to the first payload, % (0 for it).
    pub reduction_pct: f64,
    /// Every sample's tip, m, row-major (n, 2), NaN where no stable equilibrium was reached
    /// (when samples were asked for).
    pub tips_m: Option<Vec<f64>>,
    /// Every sample's signed pressures, kPa, row-major (n, S) (when samples were asked for).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Wall time of this payload's sampling.
    pub time: Duration,
}

/// A workspace analysis: one result per payload, in request order.
#[derive(Clone, Debug)]
pub struct WorkspaceOut {
    /// What the payloads share.
    pub info: Arc<WorkspaceInfo>,
    /// Per payload.
    pub results: Vec<PayloadWorkspace>,
}

impl Model {
    /// Samples the workspace for each payload (the same numbers as `ancf workspace`).
    /// `stop` is asked every [`INTERRUPT_EVERY`] samples whether to give up; if it says yes
    /// the analysis ends with an [`ErrorKind::Interrupted`] error.
    pub fn workspace(
        self: &Arc<Self>,
        req: &WorkspaceRequest,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<WorkspaceOut, Error> {
        if req.payloads_kg.is_empty() {
            return Err(Error::value("payload_kg: give at least one payload"));
        }
        let many = req.payloads_kg.len() > 1;
        for (i, &m) in req.payloads_kg.iter().enumerate() {
            check_payload(m).map_err(|e| {
                if many {
                    e.context(&format!("payload {i}"))
                } else {
                    e
                }
            })?;
        }
        let mc = req.monte_carlo;
        if mc.samples == 0 {
            return Err(Error::value("samples must be at least 1"));
        }
        let cell_m = match req.cell_mm {
            Some(h) if !(h.is_finite() && h > 0.0) => {
                return Err(Error::value(format!(
                    "cell_mm must be a positive size (got {h})"
                )))
            }
            Some(h) => h * 1e-3,
            None => req.estimator.default_cell_m(&self.robot, mc.samples),
        };
        let area = AreaOptions {
            estimator: req.estimator,
            cell_m: Some(cell_m),
        };
        let s = self.robot.sections().len();
        let mut results: Vec<PayloadWorkspace> = Vec::with_capacity(req.payloads_kg.len());
        for &payload in &req.payloads_kg {
            let t0 = Instant::now();
            let (mut tips, mut pressures) = if req.return_samples {
                (
                    Some(Vec::with_capacity(2 * mc.samples)),
                    Some(Vec::with_capacity(s * mc.samples)),
                )
            } else {
                (None, None)
            };
            let mut seen = 0usize;
            let mut stopped = false;
            let w = analyse(&self.robot, payload, &mc, &area, |sample| {
                if let Some(t) = tips.as_mut() {
                    t.extend(sample.tip_m().unwrap_or([f64::NAN; 2]));
                }
                if let Some(p) = pressures.as_mut() {
                    p.extend(sample.pressures_pa().iter().map(|v| v / 1e3));
                }
                seen += 1;
                if seen % INTERRUPT_EVERY == 0 && stop() {
                    stopped = true;
                    return ControlFlow::Break(());
                }
                ControlFlow::Continue(())
            })?;
            if stopped {
                return Err(Error {
                    kind: ErrorKind::Interrupted,
                    message: format!(
                        "workspace sampling interrupted after {seen} of {} samples",
                        mc.samples
                    ),
                });
            }
            let reduction = match results.first() {
                None => 0.0,
                Some(r) => reduction_pct(r.workspace.area.area_m2, w.area.area_m2),
            };
            results.push(PayloadWorkspace {
                workspace: w,
                reduction_pct: reduction,
                tips_m: tips,
                pressures_kpa: pressures,
                time: t0.elapsed(),
            });
        }
        Ok(WorkspaceOut {
            info: Arc::new(WorkspaceInfo {
                model: Arc::clone(self),
                monte_carlo: mc,
                estimator: req.estimator,
                cell_m,
            }),
            results,
        })
    }
}

/// One entry of `results` in `ancf workspace --json` (same keys and values).
pub fn workspace_entry_json(p: &PayloadWorkspace) -> serde_json::Value {
    let w = &p.workspace;
    serde_json::json!({
        "payload_kg": w.payload_kg,
        "area_m2": w.area.area_m2,
        "reduction_pct": p.reduction_pct,
        "samples": w.stats.samples,
        "failed": w.stats.failed,
        "boundary_m": w.area.boundary_m,
    })
}

/// The whole object of `ancf workspace --json`.
pub fn workspace_json(out: &WorkspaceOut) -> serde_json::Value {
    serde_json::json!({
        "results": out.results.iter().map(workspace_entry_json).collect::<Vec<_>>(),
        "estimator": out.info.description(),
    })
}

// ---------------------------------------------------------------------------------------
// Identification (`ancf_core::identify`, as `ancf identify` runs it)

/// Chamber coefficients of a flexural snippet when none are given: the paper's section 1
/// (marked as a placeholder, as the CLI does).
const PLACEHOLDER_COEFFICIENTS_M3: [f64; 2] = [1.23e-6, -1.36e-6];
/// The snippets' default pressure limit, kPa (the paper's).
pub const DEFAULT_MAX_PRESSURE_KPA: f64 = 200.0;
/// The chambers snippet's default linear density, kg/m (the built-in robot's assumption).
const DEFAULT_DENSITY_KG_M: f64 = 0.5;

/// Bad data are `ValueError`s; a forward-model failure is a `ConvergenceError` (unless the
/// rig has more nodes than the solver: a `ValueError`).
impl From<IdentifyError> for Error {
    fn from(e: IdentifyError) -> Self {
        Error {
            kind: match e {
                // A robot too large for the solver is bad input; the rest are solver outcomes.
                IdentifyError::Solve { error, .. } => solve_error_kind(&error),
                _ => ErrorKind::Value,
            },
            message: e.to_string(),
        }
    }
}

/// Shortest round-trip float, valid TOML (the CLI's snippet format).
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn join_num(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}

/// A flexural identification and what it is based on.
#[derive(Clone, Debug)]
pub struct FlexuralOut {
    /// The rig.
    pub rig: Cantilever,
    /// The tests.
    pub tests: Vec<LoadingTest>,
    /// The model deflection of each test at the identified EI, m.
    pub model_m: Vec<f64>,
    /// The fit.
    pub fit: FlexuralFit,
    /// Wall time, fit and model deflections.
    pub time: Duration,
}

/// The loading tests of paired columns (the same length).
pub fn loading_tests(tip_mass_kg: &[f64], deflection_m: &[f64]) -> Result<Vec<LoadingTest>, Error> {
    if tip_mass_kg.len() != deflection_m.len() {
        return Err(Error::value(format!(
            "tip_mass_kg and deflection_m must have the same length (got {} and {})",
            tip_mass_kg.len(),
            deflection_m.len()
        )));
    }
    Ok(tip_mass_kg
        .iter()
        .zip(deflection_m)
        .map(|(&m, &y)| LoadingTest {
            tip_mass_kg: m,
            deflection_m: y,
        })
        .collect())
}

/// `EI` from loading tests (one: a root find; several: least squares), and the model
/// deflection of each test at it: `ancf identify flexural`.
pub fn identify_flexural(rig: &Cantilever, tests: &[LoadingTest]) -> Result<FlexuralOut, Error> {
    let t0 = Instant::now();
    let fit = rig.fit_ei::<N>(tests)?;
    let model_m = tests
        .iter()
        .map(|t| rig.deflection_m::<N>(fit.ei_n_m2, t.tip_mass_kg))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(FlexuralOut {
        rig: *rig,
        tests: tests.to_vec(),
        model_m,
        fit,
        time: t0.elapsed(),
    })
}

impl FlexuralOut {
    /// `EI` change per 1 mm of deflection error, N·m².
    pub fn ei_per_mm_n_m2(&self) -> f64 {
        self.fit.ei_per_deflection_n_m2_per_m * 1e-3
    }

    /// The object of `ancf identify flexural --json` (same keys and values, `toml_section`
    /// with the placeholder chamber coefficients).
    pub fn to_json(&self) -> serde_json::Value {
        let f = &self.fit;
        let rows: Vec<serde_json::Value> = self
            .tests
            .iter()
            .zip(&self.model_m)
            .map(|(t, m)| {
                serde_json::json!({
                    "tip_mass_kg": t.tip_mass_kg,
                    "deflection_m": t.deflection_m,
                    "model_deflection_m": m,
                    "residual_m": m - t.deflection_m,
                })
            })
            .collect();
        serde_json::json!({
            "ei_n_m2": f.ei_n_m2,
            "residual_m": f.rms_residual_m,
            "max_residual_m": f.max_residual_m,
            "std_error_n_m2": f.std_error_n_m2,
            "ci95_n_m2": f.ci95_n_m2().map(|(a, b)| vec![a, b]),
            "ei_per_mm_n_m2": self.ei_per_mm_n_m2(),
            "tests": rows,
            "length_m": self.rig.length_m,
            "linear_density_kg_m": self.rig.linear_density_kg_m,
            "elements": self.rig.elements,
            "ea_n": self.rig.ea_n,
            "gravity_m_s2": self.rig.gravity_m_s2,
            "solves": f.solves,
            "toml_section": self.toml_section(None).unwrap_or_default(),
        })
    }

    /// A `[[section]]` table for a robot file with the identified EI (the CLI's
    /// `--toml`); chamber coefficients from `coefficients` (1 or 2, m³) or the paper's as a
    /// marked placeholder.
    pub fn toml_section(&self, coefficients: Option<&[f64]>) -> Result<String, Error> {
        if let Some(s) = coefficients {
            if s.is_empty() || s.len() > 2 || s.iter().any(|v| !v.is_finite()) {
                return Err(Error::value(
                    "chamber_coefficients_m3 takes 1 or 2 finite values",
                ));
            }
        }
        let f = &self.fit;
        let mut o = String::new();
        let _ = (|| -> fmt::Result {
            writeln!(
                o,
                "# From `ancf identify flexural`: {} loading test(s), {} elements, EI = {:.6e} N·m²{}.",
                f.tests,
                self.rig.elements,
                f.ei_n_m2,
                match f.std_error_n_m2 {
                    Some(se) => format!(" ± {se:.2e} (standard error)"),
                    None => String::new(),
                }
            )?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "length_m = {}", num(self.rig.length_m))?;
            writeln!(o, "elements = {}", self.rig.elements)?;
            writeln!(o, "ei_n_m2 = {}", num(f.ei_n_m2))?;
            if let Some(ea) = self.rig.ea_n {
                writeln!(o, "ea_n = {}", num(ea))?;
            }
            writeln!(
                o,
                "linear_density_kg_m = {}",
                num(self.rig.linear_density_kg_m)
            )?;
            let s = match coefficients {
                Some(s) => s.to_vec(),
                None => {
                    writeln!(
                        o,
                        "# Placeholder (the paper's section 1): replace with `ancf identify chambers`."
                    )?;
                    PLACEHOLDER_COEFFICIENTS_M3.to_vec()
                }
            };
            writeln!(o, "chamber_coefficients_m3 = [{}]", join_num(&s))?;
            writeln!(o, "max_pressure_kpa = {}", num(DEFAULT_MAX_PRESSURE_KPA))?;
            Ok(())
        })();
        Ok(o)
    }
}

/// A chamber identification and its data.
#[derive(Clone, Debug)]
pub struct ChambersOut {
    /// The EI used, N·m².
    pub ei_n_m2: f64,
    /// The length used, m.
    pub length_m: f64,
    /// The tests.
    pub tests: Vec<BendingTest>,
    /// The fits, chamber 1 first.
    pub fits: ChamberFits,
}

/// Bending tests from three columns of the same length: chamber numbers (whole numbers,
/// checked as the CLI reads its CSV), gauge pressures (kPa) and bending angles (degrees).
pub fn bending_tests(
    chamber: &[f64],
    pressure_kpa: &[f64],
    angle_deg: &[f64],
) -> Result<Vec<BendingTest>, Error> {
    if chamber.len() != pressure_kpa.len() || chamber.len() != angle_deg.len() {
        return Err(Error::value(format!(
            "chamber, pressure_kpa and angle_deg must have the same length (got {}, {} and {})",
            chamber.len(),
            pressure_kpa.len(),
            angle_deg.len()
        )));
    }
    chamber
        .iter()
        .zip(pressure_kpa.iter().zip(angle_deg))
        .enumerate()
        .map(|(i, (&c, (&p, &a)))| {
            if !(c.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&c)) {
                return Err(Error::value(format!(
                    "row {}: chamber {c} is not a chamber number; chambers are numbered 1 and 2",
                    i + 1
                )));
            }
            Ok(BendingTest {
                chamber: c as u32,
                pressure_kpa: p,
                angle_deg: a,
            })
        })
        .collect()
}

/// Chamber coefficients from horizontal bending tests with a known `EI` (N·m²) and length
/// (m): `ancf identify chambers`.
///
/// `model` = `Some((elements, ea_n))` takes each torque from the forward model of that
/// section instead of `M = EI θ / L` (the CLI's `--torque-from model`).
pub fn identify_chambers(
    ei_n_m2: f64,
    length_m: f64,
    tests: &[BendingTest],
    model: Option<(usize, Option<f64>)>,
) -> Result<ChambersOut, Error> {
    let fits = match model {
        Some((elements, ea_n)) => {
            let mut scratch = tests.to_vec();
            fit_chambers_model::<N>(ei_n_m2, length_m, elements, ea_n, tests, &mut scratch)?
        }
        None => fit_chambers(ei_n_m2, length_m, tests)?,
    };
    Ok(ChambersOut {
        ei_n_m2,
        length_m,
        tests: tests.to_vec(),
        fits,
    })
}

impl ChambersOut {
    /// The fitted bending angle of each test, degrees (NaN for a chamber without a fit).
    pub fn fitted_angles_deg(&self) -> Vec<f64> {
        self.tests
            .iter()
            .map(|t| {
                self.fits
                    .fits()
                    .iter()
                    .find(|f| f.chamber == t.chamber)
                    .map_or(f64::NAN, |f| f.angle_deg_at(t.pressure_kpa))
            })
            .collect()
    }

    /// The object of `ancf identify chambers --json` (same keys and values, `toml_section`
    /// with the CLI's defaults).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::{json, Value};
        let fits = self.fits.fits();
        let residuals: Vec<Value> = self
            .tests
            .iter()
            .zip(self.fitted_angles_deg())
            .map(|(t, fitted)| {
                json!({
                    "chamber": t.chamber,
                    "pressure_kpa": t.pressure_kpa,
                    "angle_deg": t.angle_deg,
                    "fitted_angle_deg": fitted,
                    "residual_deg": t.angle_deg - fitted,
                })
            })
            .collect();
        json!({
            "chamber_coefficients_m3": fits.iter().map(|f| f.coefficient_m3).collect::<Vec<_>>(),
            "r_squared": fits.iter().map(|f| f.r_squared).collect::<Vec<_>>(),
            "std_error_m3": fits.iter().map(|f| f.std_error_m3).collect::<Vec<_>>(),
            "ci95_m3": fits.iter().map(|f| { let (a, b) = f.ci95_m3(); vec![a, b] }).collect::<Vec<_>>(),
            "points": fits.iter().map(|f| f.points).collect::<Vec<_>>(),
            "rms_residual_deg": fits.iter().map(|f| f.rms_residual_deg).collect::<Vec<_>>(),
            "max_residual_deg": fits.iter().map(|f| f.max_residual_deg).collect::<Vec<_>>(),
            "rms_residual_n_m": fits.iter().map(|f| f.rms_residual_n_m).collect::<Vec<_>>(),
            "with_intercept": fits.iter().map(|f| match f.with_intercept {
                Some(i) => json!({
                    "slope_m3": i.slope_m3,
                    "intercept_n_m": i.intercept_n_m,
                    "r_squared": i.r_squared,
                    "slope_std_error_m3": i.slope_std_error_m3,
                    "intercept_std_error_n_m": i.intercept_std_error_n_m,
                }),
                None => Value::Null,
            }).collect::<Vec<_>>(),
            "residuals": residuals,
            "ei_n_m2": self.ei_n_m2,
            "length_m": self.length_m,
            "toml_section": self
                .toml_section(None, 4, DEFAULT_MAX_PRESSURE_KPA)
                .unwrap_or_default(),
        })
    }

    /// A `[[section]]` table for a robot file with the identified coefficients (the CLI's
    /// `--toml`): `density` kg/m (`None`: the built-in 0.5, marked as assumed), `elements`,
    /// the pressure limit in kPa.
    pub fn toml_section(
        &self,
        density: Option<f64>,
        elements: usize,
        max_pressure_kpa: f64,
    ) -> Result<String, Error> {
        if let Some(rho) = density {
            if !(rho.is_finite() && rho >= 0.0) {
                return Err(Error::value(format!(
                    "linear_density_kg_m must be finite and not negative (got {rho})"
                )));
            }
        }
        if elements == 0 {
            return Err(Error::value("elements must be at least 1"));
        }
        if !(max_pressure_kpa.is_finite() && max_pressure_kpa > 0.0) {
            return Err(Error::value(format!(
                "max_pressure_kpa must be positive and finite (got {max_pressure_kpa})"
            )));
        }
        let mut o = String::new();
        let _ = (|| -> fmt::Result {
            let fits = self.fits.fits();
            writeln!(
                o,
                "# From `ancf identify chambers`: {} bending tests, EI = {} N·m².",
                self.tests.len(),
                num(self.ei_n_m2)
            )?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "length_m = {}", num(self.length_m))?;
            writeln!(o, "elements = {elements}")?;
            writeln!(o, "ei_n_m2 = {}", num(self.ei_n_m2))?;
            match density {
                Some(rho) => writeln!(o, "linear_density_kg_m = {}", num(rho))?,
                None => {
                    writeln!(
                        o,
                        "# Assumed (not identified here; the built-in robot's 0.5 kg/m): weigh the section."
                    )?;
                    writeln!(o, "linear_density_kg_m = {}", num(DEFAULT_DENSITY_KG_M))?;
                }
            }
            let s: Vec<f64> = fits.iter().map(|f| f.coefficient_m3).collect();
            writeln!(o, "chamber_coefficients_m3 = [{}]", join_num(&s))?;
            writeln!(o, "max_pressure_kpa = {}", num(max_pressure_kpa))?;
            Ok(())
        })();
        Ok(o)
    }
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

    fn small_request(payloads_kg: Vec<f64>) -> WorkspaceRequest {
        WorkspaceRequest {
            payloads_kg,
            monte_carlo: MonteCarlo {
                samples: 300,
                ..MonteCarlo::default()
            },
            estimator: Estimator::default(),
            cell_mm: None,
            return_samples: false,
        }
    }

    #[test]
    fn the_workspace_is_the_librarys_with_reductions_and_samples() {
        let m = paper();
        let mut req = small_request(vec![0.0, 0.03]);
        req.return_samples = true;
        let out = m.workspace(&req, &mut || false).unwrap();
        assert_eq!(out.results.len(), 2);
        let (a, b) = (&out.results[0], &out.results[1]);
        assert_eq!(a.reduction_pct, 0.0);
        assert_eq!(
            b.reduction_pct,
            reduction_pct(a.workspace.area.area_m2, b.workspace.area.area_m2)
        );
        assert!(b.workspace.area.area_m2 < a.workspace.area.area_m2);
        // The library alone gives the same area.
        let area = AreaOptions {
            estimator: Estimator::default(),
            cell_m: Some(out.info.cell_m),
        };
        let lib = analyse(m.robot(), 0.03, &req.monte_carlo, &area, |_| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(lib.area, b.workspace.area);
        let tips = a.tips_m.as_ref().unwrap();
        let p = a.pressures_kpa.as_ref().unwrap();
        assert_eq!((tips.len(), p.len()), (600, 600));
        let reached = tips.chunks(2).filter(|t| !t[0].is_nan()).count();
        assert_eq!(reached, a.workspace.stats.reached);
        assert!(p.iter().all(|v| v.abs() <= 200.0));
        let j = workspace_json(&out);
        assert_eq!(j["results"][1]["samples"], 300);
        assert!(j["estimator"]
            .as_str()
            .unwrap()
            .ends_with("300 samples per payload, seed 1, signed pressures uniform over each section's range (both chambers), cold solves"));
        // No samples unless asked for.
        let out = m
            .workspace(&small_request(vec![0.0]), &mut || false)
            .unwrap();
        assert!(out.results[0].tips_m.is_none() && out.results[0].pressures_kpa.is_none());
    }

    #[test]
    fn workspace_errors_and_interrupts() {
        let m = paper();
        let kind = |req: WorkspaceRequest| m.workspace(&req, &mut || false).unwrap_err();
        let e = kind(small_request(vec![]));
        assert_eq!(e.kind, ErrorKind::Value);
        let e = kind(small_request(vec![0.0, -1.0]));
        assert!(e.message.starts_with("payload 1: payload_kg"), "{e}");
        let mut req = small_request(vec![0.0]);
        req.monte_carlo.samples = 0;
        assert!(kind(req).message.contains("samples must be at least 1"));
        let mut req = small_request(vec![0.0]);
        req.cell_mm = Some(-1.0);
        assert!(kind(req)
            .message
            .contains("cell_mm must be a positive size"));
        let mut req = small_request(vec![0.0]);
        req.cell_mm = Some(1e-6);
        assert!(kind(req).message.contains("cell size"));
        assert_eq!(parse_estimator("points").unwrap(), Estimator::Points);
        assert!(parse_estimator("grid").is_err());
        let mut req = small_request(vec![0.0]);
        req.monte_carlo.samples = 3 * INTERRUPT_EVERY;
        let mut asked = 0;
        let e = m
            .workspace(&req, &mut || {
                asked += 1;
                true
            })
            .unwrap_err();
        assert_eq!((e.kind, asked), (ErrorKind::Interrupted, 1));
    }

    /// A one-section robot clamped horizontally: the flexural rig as a robot.
    fn cantilever_robot(ei: f64, elements: usize, gravity: f64) -> Robot<f64> {
        let s = ancf_core::Section::new(0.1528, elements, ei, 0.5, [1.23e-6, -1.36e-6], 200e3);
        let base = ancf_core::Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        };
        Robot::new(&[s], base, gravity).unwrap()
    }

    #[test]
    fn flexural_identification_recovers_the_ei_of_a_forward_solve() {
        let m = Model::new(cantilever_robot(0.0184, 5, 9.81)).unwrap();
        let masses = [0.02, 0.05];
        let ys: Vec<f64> = masses
            .iter()
            .map(|&kg| {
                m.forward(Actuation::TorquesNm(&[0.0]), kg, None)
                    .unwrap()
                    .solution
                    .tip()
                    .y_m
            })
            .collect();
        let rig = Cantilever::new(0.1528, 0.5).with_elements(5);
        let one = identify_flexural(&rig, &loading_tests(&masses[..1], &ys[..1]).unwrap()).unwrap();
        assert!(
            (one.fit.ei_n_m2 / 0.0184 - 1.0).abs() < 1e-9,
            "{}",
            one.fit.ei_n_m2
        );
        assert!(one.fit.std_error_n_m2.is_none());
        let both = identify_flexural(&rig, &loading_tests(&masses, &ys).unwrap()).unwrap();
        assert!((both.fit.ei_n_m2 / 0.0184 - 1.0).abs() < 1e-9);
        let j = both.to_json();
        assert_eq!(j["tests"].as_array().unwrap().len(), 2);
        assert!(j["ci95_n_m2"].is_array() && j["std_error_n_m2"].is_number());
        assert!(j["toml_section"]
            .as_str()
            .unwrap()
            .contains("# Placeholder"));
        let t = both.toml_section(Some(&[1.2e-6])).unwrap();
        assert!(t.contains("chamber_coefficients_m3 = [1.2e-6]\n") && !t.contains("Placeholder"));
        assert!(both.toml_section(Some(&[])).is_err());
        assert!(loading_tests(&[0.1], &[]).is_err());
        let e = identify_flexural(&rig, &loading_tests(&[0.05], &[0.01]).unwrap()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Value);
        assert!(e.message.contains("impossible"), "{e}");
    }

    #[test]
    fn chamber_identification_recovers_the_coefficients_of_forward_solves() {
        // Gravity off (a horizontal plane): the tip angle is the bending angle.
        let ei = 0.0231;
        let m = Model::new(cantilever_robot(ei, 8, 0.0)).unwrap();
        let (mut c, mut p, mut a) = (Vec::new(), Vec::new(), Vec::new());
        for kpa in [50.0, 100.0, 150.0, -50.0, -100.0, -150.0] {
            let f = m
                .forward(Actuation::PressuresKpa(&[kpa]), 0.0, None)
                .unwrap();
            c.push(if kpa > 0.0 { 1.0 } else { 2.0 });
            p.push(f64::abs(kpa));
            a.push(rad_to_deg(f.solution.tip().angle_rad));
        }
        let tests = bending_tests(&c, &p, &a).unwrap();
        let out = identify_chambers(ei, 0.1528, &tests, None).unwrap();
        let s = out.fits.coefficients_m3();
        // M = EI θ / L is the continuum's constant curvature; 8 ANCF elements under a pure
        // moment bend within 5e-5 of it (2e-4 with 4, 1.3e-5 with 16).
        assert!((s[0] / 1.23e-6 - 1.0).abs() < 1e-4, "{s:?}");
        assert!((s[1] / -1.36e-6 - 1.0).abs() < 1e-4, "{s:?}");
        // Against the same model (8 elements here), S comes back exactly.
        let elements = m.robot().sections()[0].elements;
        let exact = identify_chambers(ei, 0.1528, &tests, Some((elements, None))).unwrap();
        let s = exact.fits.coefficients_m3();
        assert!((s[0] / 1.23e-6 - 1.0).abs() < 1e-9, "{s:?}");
        assert!((s[1] / -1.36e-6 - 1.0).abs() < 1e-9, "{s:?}");
        let j = out.to_json();
        assert_eq!(j["chamber_coefficients_m3"].as_array().unwrap().len(), 2);
        assert_eq!(j["residuals"].as_array().unwrap().len(), 6);
        assert!(out.toml_section(Some(-1.0), 4, 200.0).is_err());
        let e = bending_tests(&[1.5], &[1.0], &[10.0]).unwrap_err();
        assert!(e.message.starts_with("row 1: chamber 1.5"), "{e}");
        assert!(bending_tests(&[1.0], &[1.0, 2.0], &[10.0]).is_err());
        let e = identify_chambers(
            ei,
            0.1528,
            &bending_tests(&[1.0], &[50.0], &[20.0]).unwrap(),
            None,
        )
        .unwrap_err();
        assert!(e.message.contains("at least 2 needed"), "{e}");
    }
}
