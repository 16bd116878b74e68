//! `ancf.Robot`: a robot file's robot with its model, and the solves on it.

use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::PyArray1;
use pyo3::prelude::*;

use ancf_report::forward::{Forward, ForwardRequest};
use ancf_report::inverse::{target_for, InverseRequest};
use ancf_report::robot::robot_from_value;
use ancf_report::workspace::{parse_estimator, WorkspaceRequest};
use ancf_report::{Model, Names, Tracker};
use ancf_robot_file::{self as robot_file, RobotFile};

use super::results::{start_solution, PyForwardResult, PyInverseResult, PyJacobian};
use super::spatial::PySpatialRobot;
use super::track::{PyTrackResult, PyTracker, TrackArgs};
use super::workspace::sample_workspace;
use super::{
    actuation, array, floats, number_or_floats, opt_floats, py_err, to_py, to_value, value_err,
    BaseAngleDeg, CellMm, PayloadArg, PayloadKg, Samples, Seed, TargetAngleRad, Threads,
};

/// The arguments of a forward solve: pressures, torques, payload, base angle.
type ForwardArgs<'a, 'py> = (
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyAny>>,
    f64,
    Option<f64>,
);

/// A planar multi-section pneumatic soft continuum robot, validated, with its solver.
///
/// Make one with `Robot.paper()` (the paper's two-section arm, hanging down), from a robot
/// file (`Robot.from_toml(path)`, `Robot.from_toml_str(text)`) or from a dict with the same
/// keys (`Robot.from_dict(d)`). Units are in the names: m, kg, N·m, kPa, degrees for the
/// base angle, rad for tip angles. Robots are immutable; `with_base_angle_deg` returns a new
/// one. Every solve releases the GIL.
#[pyclass(name = "Robot", module = "ancf", frozen)]
pub struct PyRobot {
    pub(super) model: Arc<Model>,
}

impl PyRobot {
    fn from_robot(robot: ancf_core::Robot<f64>) -> PyResult<Self> {
        Ok(PyRobot {
            model: Model::new(robot).map_err(py_err)?,
        })
    }

    /// The forward solve of `forward` and `actuation_jacobian` (pressures, torques, payload,
    /// base angle), with the GIL released.
    fn solve_forward(
        &self,
        py: Python<'_>,
        (pressures_kpa, torques_n_m, payload_kg, base_angle_deg): ForwardArgs<'_, '_>,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Forward> {
        let p = opt_floats(pressures_kpa, "pressures_kpa")?;
        let m = opt_floats(torques_n_m, "torques_n_m")?;
        let model = self.model_for(base_angle_deg)?;
        let req = ForwardRequest {
            actuation: actuation(&p, &m, model.sections())?,
            payload_kg,
            start: start_solution(&start, &model)?,
            names: Names::Keys,
        };
        py.detach(|| model.forward(&req)).map_err(py_err)
    }

    fn model_for(&self, base_angle_deg: Option<f64>) -> PyResult<Arc<Model>> {
        self.model
            .rebased(base_angle_deg, Names::Keys)
            .map_err(py_err)
    }
}

#[pymethods]
impl PyRobot {
    /// The robot of the paper: two sections of 0.1528 m flexible length, 4 elements each,
    /// EI = 0.0231 and 0.0184 N·m², 0.5 kg/m (an assumption), 200 kPa, hanging down
    /// (base angle −90°).
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        PyRobot::from_robot(ancf_core::Robot::paper())
    }

    /// Reads a TOML robot file (the format of `ancf robot --print-default`; unknown keys are
    /// errors). A spatial file (`dimensions = 3`) gives a `SpatialRobot`. Raises ValueError
    /// for a bad file, OSError if it cannot be read.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
        let dims = robot_file::spatial::file_dimensions(&path).map_err(|e| py_err(e.into()))?;
        if dims == 3 {
            return Ok(Py::new(py, PySpatialRobot::load(py, &path)?)?.into_any());
        }
        let robot = py
            .detach(|| robot_file::load(&path))
            .map_err(|e| py_err(e.into()))?;
        Ok(Py::new(py, PyRobot::from_robot(robot)?)?.into_any())
    }

    /// Parses the TOML text of a robot file (a `SpatialRobot` for `dimensions = 3`).
    #[staticmethod]
    fn from_toml_str(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
        if robot_file::spatial::dimensions_of(text).map_err(|e| py_err(e.into()))? == 3 {
            return Ok(Py::new(py, PySpatialRobot::parse(text)?)?.into_any());
        }
        let robot = robot_file::parse_robot(text).map_err(|e| py_err(e.into()))?;
        Ok(Py::new(py, PyRobot::from_robot(robot)?)?.into_any())
    }

    /// 2: a planar robot (a spatial file gives a `SpatialRobot`, whose `dimensions` is 3).
    #[getter]
    fn dimensions(&self) -> u32 {
        2
    }

    /// A robot from a dict with the robot file's keys: optional `gravity_m_s2`, optional
    /// `base` = {`angle_deg`, `offset_m`}, and `section`: a list of dicts with `length_m`,
    /// `elements`, `ei_n_m2`, optional `ea_n`, `linear_density_kg_m`,
    /// `chamber_coefficients_m3`, `max_pressure_kpa`, optional `chamber_quadratic_m3_per_kpa`,
    /// `chamber_cubic_m3_per_kpa2`, `plate_length_m`, `plate_mass_kg`, `ei_per_kpa_n_m2`;
    /// optional top-level `formulation` (`"paper"`, the default, or `"accurate"`). Unknown
    /// keys raise ValueError.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let value = to_value(d, "robot")?;
        PyRobot::from_robot(robot_from_value(value).map_err(py_err)?)
    }

    /// The robot as a dict with the robot file's keys (`Robot.from_dict` gives it back).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &RobotFile::from_robot(self.model.robot()))
    }

    /// The robot as commented TOML (a robot file; `Robot.from_toml_str` gives it back
    /// exactly).
    fn to_toml(&self) -> String {
        RobotFile::from_robot(self.model.robot()).to_toml_string()
    }

    /// Number of sections.
    #[getter]
    fn sections(&self) -> usize {
        self.model.robot().sections().len()
    }

    /// Nodes of the discretised backbone (1 + Σ elements).
    #[getter]
    fn node_count(&self) -> usize {
        self.model.robot().node_count()
    }

    /// Total flexible length, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.model.robot().length_m()
    }

    /// Base angle, degrees counter-clockwise from +x (−90 hangs down).
    #[getter]
    fn base_angle_deg(&self) -> f64 {
        self.model.base_angle_deg()
    }

    /// Gravity along −y, m/s².
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.model.robot().gravity_m_s2()
    }

    /// Pressure limit of each section, kPa, shape (S,).
    #[getter]
    fn max_pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .model
            .robot()
            .sections()
            .iter()
            .map(|s| s.max_pressure_pa / 1e3)
            .collect();
        array(py, [v.len()], &v)
    }

    /// The same robot with another base angle, degrees (its solver and caches are its own).
    fn with_base_angle_deg(&self, base_angle_deg: BaseAngleDeg) -> PyResult<Self> {
        Ok(PyRobot {
            model: self.model_for(Some(base_angle_deg.0))?,
        })
    }

    /// Forward statics: the equilibrium under signed pressures (kPa, + feeds chamber 1,
    /// − chamber 2) or section torques (N·m, + bends counter-clockwise), one per section,
    /// with `payload_kg` hanging at the tip. `base_angle_deg` replaces the robot's base
    /// angle. `start` (a ForwardResult or InverseResult of this robot) warm-starts the solve
    /// along the load path from it. Raises ValueError for bad input (wrong count, NaN, a
    /// pressure above its limit, negative payload) and ConvergenceError if no equilibrium is
    /// found.
    #[pyo3(
        signature = (pressures_kpa=None, torques_n_m=None, payload_kg=PayloadKg(0.0), base_angle_deg=None, *, start=None),
        text_signature = "($self, pressures_kpa=None, torques_n_m=None, payload_kg=0.0, base_angle_deg=None, *, start=None)"
    )]
    fn forward(
        &self,
        py: Python<'_>,
        pressures_kpa: Option<&Bound<'_, PyAny>>,
        torques_n_m: Option<&Bound<'_, PyAny>>,
        payload_kg: PayloadKg,
        base_angle_deg: Option<BaseAngleDeg>,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyForwardResult> {
        let args = (
            pressures_kpa,
            torques_n_m,
            payload_kg.0,
            base_angle_deg.map(|a| a.0),
        );
        Ok(PyForwardResult::new(self.solve_forward(py, args, start)?))
    }

    /// Inverse statics: signed pressures (kPa) and torques that put the tip at `target_m`
    /// = (x, y), m, with `payload_kg` at the tip. A 3-section robot also takes
    /// `target_angle_rad`. Without `start`: the stable, forward-consistent solution with the
    /// smallest largest pressure relative to the limits (seeded from an atlas of forward
    /// solutions, built once per payload and kept). With `start` (a result of this robot):
    /// the solution continuous with it. Raises UnreachableError when no solution within the
    /// limits exists (or the branch from `start` folds), ValueError for bad input.
    #[pyo3(
        signature = (target_m, payload_kg=PayloadKg(0.0), base_angle_deg=None, *, target_angle_rad=None, start=None),
        text_signature = "($self, target_m, payload_kg=0.0, base_angle_deg=None, *, target_angle_rad=None, start=None)"
    )]
    fn inverse(
        &self,
        py: Python<'_>,
        target_m: &Bound<'_, PyAny>,
        payload_kg: PayloadKg,
        base_angle_deg: Option<BaseAngleDeg>,
        target_angle_rad: Option<TargetAngleRad>,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyInverseResult> {
        let model = self.model_for(base_angle_deg.map(|a| a.0))?;
        let target = one_target(&model, target_m, target_angle_rad.map(|a| a.0))?;
        let req = InverseRequest {
            target,
            payload_kg: payload_kg.0,
            start: start_solution(&start, &model)?,
            names: Names::Keys,
        };
        let out = py.detach(|| model.inverse(&req)).map_err(py_err)?;
        Ok(PyInverseResult::new(out))
    }

    /// Every distinct stable, forward-consistent inverse solution found for the target
    /// (a list, smallest largest relative pressure first; the first is `inverse`'s answer).
    #[pyo3(
        signature = (target_m, payload_kg=PayloadKg(0.0), base_angle_deg=None, *, target_angle_rad=None),
        text_signature = "($self, target_m, payload_kg=0.0, base_angle_deg=None, *, target_angle_rad=None)"
    )]
    fn inverse_all(
        &self,
        py: Python<'_>,
        target_m: &Bound<'_, PyAny>,
        payload_kg: PayloadKg,
        base_angle_deg: Option<BaseAngleDeg>,
        target_angle_rad: Option<TargetAngleRad>,
    ) -> PyResult<Vec<PyInverseResult>> {
        let model = self.model_for(base_angle_deg.map(|a| a.0))?;
        let target = one_target(&model, target_m, target_angle_rad.map(|a| a.0))?;
        let req = InverseRequest {
            target,
            payload_kg: payload_kg.0,
            start: None,
            names: Names::Keys,
        };
        let outs = py.detach(|| model.inverse_all(&req)).map_err(py_err)?;
        Ok(outs.into_iter().map(PyInverseResult::new).collect())
    }

    /// Tracks a trajectory: `targets_m` is an (m, 2) array of tip positions, m; `payload_kg`
    /// one mass or one per point (shape (m,)); a 3-section robot also takes
    /// `target_angles_rad`, shape (m,). Each point is solved from the previous one (on its
    /// branch); the first point, and any after an unreachable one, is solved cold. A point
    /// whose branch folds is solved cold and marked "branch-jump"; one that cannot be
    /// reached is marked "unreachable: <reason>" (its row is NaN): neither raises. The whole
    /// batch runs in Rust with the GIL released, with the same state machine as
    /// `ancf track`. Every call starts afresh; see `tracker()` to continue across calls.
    #[pyo3(
        signature = (targets_m, payload_kg=PayloadArg::All(0.0), base_angle_deg=None, *, target_angles_rad=None),
        text_signature = "($self, targets_m, payload_kg=0.0, base_angle_deg=None, *, target_angles_rad=None)"
    )]
    fn track(
        &self,
        py: Python<'_>,
        targets_m: &Bound<'_, PyAny>,
        payload_kg: PayloadArg,
        base_angle_deg: Option<BaseAngleDeg>,
        target_angles_rad: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrackResult> {
        let model = self.model_for(base_angle_deg.map(|a| a.0))?;
        let args = TrackArgs::new(targets_m, payload_kg, target_angles_rad)?;
        let out = py
            .detach(|| Tracker::new(model)?.track_batch(&args.batch()))
            .map_err(py_err)?;
        Ok(PyTrackResult::new(out))
    }

    /// A Tracker: `track` that continues from the last point of its previous batch (and
    /// keeps its atlas), for streaming a trajectory in pieces.
    #[pyo3(signature = (base_angle_deg=None))]
    fn tracker(&self, base_angle_deg: Option<BaseAngleDeg>) -> PyResult<PyTracker> {
        let model = self.model_for(base_angle_deg.map(|a| a.0))?;
        let tracker = Tracker::new(Arc::clone(&model)).map_err(py_err)?;
        Ok(PyTracker {
            model,
            tracker: Mutex::new(tracker),
        })
    }

    /// The actuation Jacobian (paper eq. 33) at the forward equilibrium of these pressures
    /// (kPa) or torques (N·m): `robot.forward(...).actuation_jacobian()`.
    #[pyo3(
        signature = (pressures_kpa=None, torques_n_m=None, payload_kg=PayloadKg(0.0), base_angle_deg=None),
        text_signature = "($self, pressures_kpa=None, torques_n_m=None, payload_kg=0.0, base_angle_deg=None)"
    )]
    fn actuation_jacobian(
        &self,
        py: Python<'_>,
        pressures_kpa: Option<&Bound<'_, PyAny>>,
        torques_n_m: Option<&Bound<'_, PyAny>>,
        payload_kg: PayloadKg,
        base_angle_deg: Option<BaseAngleDeg>,
    ) -> PyResult<PyJacobian> {
        let args = (
            pressures_kpa,
            torques_n_m,
            payload_kg.0,
            base_angle_deg.map(|a| a.0),
        );
        let f = self.solve_forward(py, args, None)?;
        let out = py
            .detach(|| f.model.actuation_jacobian(&f.solution))
            .map_err(py_err)?;
        Ok(PyJacobian::new(out))
    }

    /// Monte Carlo workspace analysis, as `ancf workspace`: each section's signed pressure is
    /// sampled uniformly over its range (both chambers; `samples` per payload, from `seed`:
    /// the same numbers on any machine and thread count), each sample's equilibrium solved,
    /// and the area and boundary of the reachable tip positions estimated. `payload_kg`: one
    /// mass (returns a WorkspaceResult) or a sequence (returns a list, reductions relative to
    /// the first). `estimator`: "cells" (each sample marks the linearised tip image of its
    /// share of the pressure box; the default) or "points" (the grid cell of each tip).
    /// `cell_mm`: the grid cell, mm (default L/300 for "cells"). `threads`: worker threads
    /// (default all cores). `warm_start`: start each solve from a neighbouring sample
    /// (faster, not the CLI's default). `return_samples`: keep every sample's tip (n, 2) and
    /// pressures (n, S) (memory: 8 (2 + S) bytes per sample). Runs on all cores with the GIL
    /// released; Ctrl-C stops it (KeyboardInterrupt). Raises ValueError for bad input.
    #[pyo3(
        signature = (payload_kg=None, base_angle_deg=None, samples=Samples(20_000), seed=Seed(1), estimator="cells", cell_mm=None, threads=None, *, warm_start=false, return_samples=false),
        text_signature = "($self, payload_kg=0.0, base_angle_deg=None, samples=20000, seed=1, estimator='cells', cell_mm=None, threads=None, *, warm_start=False, return_samples=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn workspace<'py>(
        &self,
        py: Python<'py>,
        payload_kg: Option<&Bound<'py, PyAny>>,
        base_angle_deg: Option<BaseAngleDeg>,
        samples: Samples,
        seed: Seed,
        estimator: &str,
        cell_mm: Option<CellMm>,
        threads: Option<Threads>,
        warm_start: bool,
        return_samples: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (base_angle_deg, samples, seed) = (base_angle_deg.map(|a| a.0), samples.0, seed.0);
        let (cell_mm, threads) = (cell_mm.map(|c| c.0), threads.map(|t| t.0));
        let (payloads_kg, one) = match payload_kg.filter(|o| !o.is_none()) {
            Some(o) => number_or_floats(o, "payload_kg")?,
            None => (vec![0.0], true),
        };
        let model = self.model_for(base_angle_deg)?;
        if samples < 1 {
            return Err(value_err(format!(
                "samples must be at least 1 (got {samples})"
            )));
        }
        let seed = u64::try_from(seed).map_err(|_| {
            value_err(format!(
                "seed must be a whole number from 0 to 2**64 - 1 (got {seed})"
            ))
        })?;
        let threads = match threads {
            None => None,
            Some(t) => Some(
                usize::try_from(t)
                    .ok()
                    .and_then(NonZeroUsize::new)
                    .ok_or_else(|| value_err(format!("threads must be at least 1 (got {t})")))?,
            ),
        };
        let req = WorkspaceRequest {
            payloads_kg,
            monte_carlo: ancf_workspace::MonteCarlo {
                samples: usize::try_from(samples).unwrap_or(usize::MAX),
                seed,
                threads,
                warm_start,
            },
            estimator: parse_estimator(estimator, Names::Keys).map_err(py_err)?,
            cell_mm,
            names: Names::Keys,
        };
        let mut results = sample_workspace(py, &model, &req, return_samples)?;
        if one {
            if let Some(r) = results.pop() {
                return Ok(Bound::new(py, r)?.into_any());
            }
        }
        Ok(results.into_pyobject(py)?.into_any())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyRobot>()
            .is_ok_and(|o| o.get().model.robot() == self.model.robot())
    }

    /// Consistent with `==`: equal robots hash alike.
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let r = self.model.robot();
        let mut h = std::collections::hash_map::DefaultHasher::new();
        // `+ 0.0` maps −0.0 to 0.0, which compare equal; values are finite (validated).
        let mut f = |v: f64| (v + 0.0).to_bits().hash(&mut h);
        f(r.gravity_m_s2());
        f(r.base().angle_rad);
        f(r.base().offset_m);
        for s in r.sections() {
            f(s.length_m);
            f(s.elements as f64);
            f(s.ei_n_m2);
            f(s.ea_n.unwrap_or(f64::NAN));
            f(s.linear_density_kg_m);
            f(s.max_pressure_pa);
            for c in s.chamber_coefficients() {
                f(*c);
            }
        }
        h.finish()
    }

    fn __repr__(&self) -> String {
        let r = self.model.robot();
        format!(
            "<ancf.Robot: {}, {} nodes, {:.4} m, base {}°>",
            ancf_report::csv::count(r.sections().len(), "section"),
            r.node_count(),
            r.length_m(),
            self.model.base_angle_deg()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = py.get_type::<PyRobot>().getattr("from_toml_str")?;
        Ok((f, (self.to_toml(),)))
    }
}

fn one_target(
    model: &Model,
    target_m: &Bound<'_, PyAny>,
    target_angle_rad: Option<f64>,
) -> PyResult<ancf_core::Target<f64>> {
    let t = floats(target_m, "target_m")?;
    if t.len() != 2 {
        return Err(value_err(format!(
            "target_m must hold 2 values (x, y in m), got {}",
            t.len()
        )));
    }
    target_for(model.robot().sections().len(), t[0], t[1], target_angle_rad).map_err(py_err)
}
