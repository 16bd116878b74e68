//! The PyO3 bindings: argument and array conversion, exceptions and classes. The work is in
//! [`crate::engine`]; every solve (and the workspace sampling) runs with the GIL released.

use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::prelude::*;
use numpy::{AllowTypeChange, PyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2};
use pyo3::create_exception;
use pyo3::exceptions::{PyIndexError, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use ancf_core::identify::{Cantilever, STANDARD_GRAVITY_M_S2};

use crate::engine::{
    self, bending_tests, forward_json, loading_tests, parse_estimator, robot_from_value,
    robot_to_value, target_for, workspace_entry_json, Actuation, ChambersOut, Error, ErrorKind,
    FlexuralOut, ForwardOut, InverseOut, JacobianOut, Model, OwnedTracker, PayloadWorkspace,
    Payloads, Sol, Status, TrackOut, WorkspaceInfo, WorkspaceRequest, DEFAULT_MAX_PRESSURE_KPA,
};
use crate::robot_file::{self, RobotFile};

create_exception!(
    ancf,
    AncfError,
    PyRuntimeError,
    "Base class of the errors of ancf's solvers (a RuntimeError). Bad input raises ValueError."
);
create_exception!(
    ancf,
    ConvergenceError,
    AncfError,
    "The solver found no equilibrium: Newton's method did not converge, the tangent became \
     singular, or the load path met a limit point. The message is the Rust solver's."
);
create_exception!(
    ancf,
    UnreachableError,
    AncfError,
    "No solution within the pressure limits puts the tip at the target (for this payload and \
     base angle), or, from a start, the solution branch ends before the target (a fold)."
);

fn py_err(e: Error) -> PyErr {
    match e.kind {
        ErrorKind::Value => PyValueError::new_err(e.message),
        ErrorKind::Convergence => ConvergenceError::new_err(e.message),
        ErrorKind::Unreachable => UnreachableError::new_err(e.message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(e.message),
    }
}

fn value_err(message: String) -> PyErr {
    PyValueError::new_err(message)
}

// ---------------------------------------------------------------------------------------
// Arguments

/// A 1-D float64 sequence: a list or tuple of numbers, or any array-like numpy converts.
fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    // Fast paths first: lists and tuples of numbers, float64 arrays.
    if let Ok(list) = obj.cast::<PyList>() {
        if let Ok(v) = list
            .iter()
            .map(|x| x.extract::<f64>())
            .collect::<PyResult<Vec<f64>>>()
        {
            return Ok(v);
        }
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        if let Ok(v) = tuple
            .iter()
            .map(|x| x.extract::<f64>())
            .collect::<PyResult<Vec<f64>>>()
        {
            return Ok(v);
        }
    } else if let Ok(array) = obj.cast::<PyArray1<f64>>() {
        if let Ok(v) = array.to_vec() {
            return Ok(v);
        }
    }
    match obj.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() {
        Ok(a) => Ok(a.as_array().to_vec()),
        Err(e) => Err(value_err(format!(
            "{name} must be a 1-D sequence of numbers: {}",
            e.value(obj.py())
        ))),
    }
}

/// An (m, 2) float64 array of points, m.
fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let shape_err = |detail: String| {
        value_err(format!(
            "{name} must be an (m, 2) array of tip positions, m: {detail}"
        ))
    };
    let a = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| shape_err(e.value(obj.py()).to_string()))?;
    let view = a.as_array();
    if view.ncols() != 2 {
        return Err(shape_err(format!("got shape {:?}", view.shape())));
    }
    Ok(view.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// A payload: one number for all points, or one per point.
enum PayloadArg {
    All(f64),
    PerPoint(Vec<f64>),
}

impl<'a, 'py> FromPyObject<'a, 'py> for PayloadArg {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(v) = ob.extract::<f64>() {
            return Ok(PayloadArg::All(v));
        }
        Ok(PayloadArg::PerPoint(floats(&ob.to_owned(), "payload_kg")?))
    }
}

fn exactly_one<'a>(
    pressures_kpa: &'a Option<Vec<f64>>,
    torques_n_m: &'a Option<Vec<f64>>,
) -> PyResult<Actuation<'a>> {
    match (pressures_kpa, torques_n_m) {
        (Some(p), None) => Ok(Actuation::PressuresKpa(p)),
        (None, Some(m)) => Ok(Actuation::TorquesNm(m)),
        _ => Err(value_err(
            "give exactly one of pressures_kpa and torques_n_m".into(),
        )),
    }
}

fn opt_floats(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vec<f64>>> {
    match obj {
        Some(o) if !o.is_none() => floats(o, name).map(Some),
        _ => Ok(None),
    }
}

/// The solution of a `start=` argument, which must come from the same robot.
fn start_solution<'a>(
    start: &'a Option<Bound<'_, PyAny>>,
    model: &Arc<Model>,
) -> PyResult<Option<&'a Sol>> {
    let Some(obj) = start.as_ref().filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let (from, sol) = if let Ok(f) = obj.cast::<PyForwardResult>() {
        let f = f.get();
        (&f.out.model, &f.out.solution)
    } else if let Ok(i) = obj.cast::<PyInverseResult>() {
        let i = i.get();
        (&i.out.model, &i.out.solution.solution)
    } else {
        return Err(value_err(
            "start must be a ForwardResult or an InverseResult".into(),
        ));
    };
    if !Arc::ptr_eq(from, model) && from.robot() != model.robot() {
        return Err(value_err(
            "start was solved for another robot (or another base angle)".into(),
        ));
    }
    Ok(Some(sol))
}

// ---------------------------------------------------------------------------------------
// Arrays and values out

fn array<'py, D: numpy::ndarray::Dimension, I: numpy::ndarray::IntoDimension<Dim = D>>(
    py: Python<'py>,
    dims: I,
    data: &[f64],
) -> Bound<'py, PyArray<f64, D>> {
    // SAFETY: a new array is C-contiguous and not yet shared; it is filled completely
    // (`copy_from_slice` checks the length) before it is returned.
    unsafe {
        let a = PyArray::<f64, D>::new(py, dims, false);
        a.as_slice_mut()
            .expect("a new array is contiguous")
            .copy_from_slice(data);
        a
    }
}

fn cached<'py, T>(
    py: Python<'py>,
    cell: &PyOnceLock<Py<T>>,
    make: impl FnOnce() -> Bound<'py, T>,
) -> Bound<'py, T> {
    cell.get_or_init(py, || make().unbind()).bind(py).clone()
}

fn nodes_flat(sol: &Sol) -> Vec<f64> {
    sol.config
        .nodes()
        .iter()
        .flat_map(|q| [q[0], q[1], q[2], q[3]])
        .collect()
}

/// A JSON-like Python value (dict, list, number, str, bool, None) as a serde value.
fn to_value(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.cast::<PyInt>().is_ok() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(i.into());
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(u.into());
        }
        return Err(value_err(format!("{at}: integer out of range")));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let v = f.value();
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| value_err(format!("{at}: {v} is not a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_err(format!("{at}: keys must be strings, got {k:?}")))?;
            let inner = to_value(&v, &format!("{at}.{key}"))?;
            map.insert(key, inner);
        }
        return Ok(Value::Object(map));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(to_value(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars, and anything else that knows its plain form.
    if obj.hasattr("tolist")? {
        return to_value(&obj.call_method0("tolist")?, at);
    }
    // Other mappings (e.g. types.MappingProxyType) and floats (e.g. fractions).
    if let Ok(d) = obj.call_method0("items").and_then(|items| {
        let d = PyDict::new(obj.py());
        for kv in items.try_iter()? {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = kv?.extract()?;
            d.set_item(k, v)?;
        }
        Ok(d)
    }) {
        return to_value(d.as_any(), at);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return to_value(PyFloat::new(obj.py(), v).as_any(), at);
    }
    Err(value_err(format!(
        "{at}: unsupported value {} of type {}",
        obj.repr()?,
        obj.get_type().name()?
    )))
}

/// A serde value as plain Python objects.
fn from_value<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| from_value(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, from_value(py, x)?)?;
            }
            d.into_any()
        }
    })
}

// ---------------------------------------------------------------------------------------
// Robot

/// A planar multi-section pneumatic soft continuum robot, validated, with its solver.
///
/// Make one with `Robot.paper()` (the paper's two-section arm, hanging down), from a robot
/// file (`Robot.from_toml(path)`, `Robot.from_toml_str(text)`) or from a dict with the same
/// keys (`Robot.from_dict(d)`). Units are in the names: m, kg, N·m, kPa, degrees for the
/// base angle, rad for tip angles. Robots are immutable; `with_base_angle_deg` returns a new
/// one. Every solve releases the GIL.
#[pyclass(name = "Robot", module = "ancf", frozen)]
pub struct PyRobot {
    model: Arc<Model>,
}

impl PyRobot {
    fn from_robot(robot: ancf_core::Robot<f64>) -> PyResult<Self> {
        Ok(PyRobot {
            model: Model::new(robot).map_err(py_err)?,
        })
    }

    fn model_for(&self, base_angle_deg: Option<f64>) -> PyResult<Arc<Model>> {
        self.model.rebased(base_angle_deg).map_err(py_err)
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
    /// errors). Raises ValueError for a bad file, OSError if it cannot be read.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let robot = py.detach(|| robot_file::load(&path));
        match robot {
            Ok(r) => PyRobot::from_robot(r),
            Err(e @ robot_file::RobotFileError::Io { .. }) => {
                Err(pyo3::exceptions::PyOSError::new_err(e.to_string()))
            }
            Err(e) => Err(py_err(e.into())),
        }
    }

    /// Parses the TOML text of a robot file.
    #[staticmethod]
    fn from_toml_str(text: &str) -> PyResult<Self> {
        let robot = robot_file::parse_robot(text).map_err(|e| py_err(e.into()))?;
        PyRobot::from_robot(robot)
    }

    /// A robot from a dict with the robot file's keys: optional `gravity_m_s2`, optional
    /// `base` = {`angle_deg`, `offset_m`}, and `section`: a list of dicts with `length_m`,
    /// `elements`, `ei_n_m2`, optional `ea_n`, `linear_density_kg_m`,
    /// `chamber_coefficients_m3`, `max_pressure_kpa`. Unknown keys raise ValueError.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let value = to_value(d, "robot")?;
        PyRobot::from_robot(robot_from_value(value).map_err(py_err)?)
    }

    /// The robot as a dict with the robot file's keys (`Robot.from_dict` gives it back).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &robot_to_value(self.model.robot()))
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
    fn with_base_angle_deg(&self, base_angle_deg: f64) -> PyResult<Self> {
        Ok(PyRobot {
            model: self.model_for(Some(base_angle_deg))?,
        })
    }

    /// Forward statics: the equilibrium under signed pressures (kPa, + feeds chamber 1,
    /// − chamber 2) or section torques (N·m, + bends counter-clockwise), one per section,
    /// with `payload_kg` hanging at the tip. `base_angle_deg` replaces the robot's base
    /// angle. `start` (a ForwardResult or InverseResult of this robot) warm-starts the solve
    /// along the load path from it. Raises ValueError for bad input (wrong count, NaN, a
    /// pressure above its limit, negative payload) and ConvergenceError if no equilibrium is
    /// found.
    #[pyo3(signature = (pressures_kpa=None, torques_n_m=None, payload_kg=0.0, base_angle_deg=None, *, start=None))]
    fn forward(
        &self,
        py: Python<'_>,
        pressures_kpa: Option<&Bound<'_, PyAny>>,
        torques_n_m: Option<&Bound<'_, PyAny>>,
        payload_kg: f64,
        base_angle_deg: Option<f64>,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyForwardResult> {
        let p = opt_floats(pressures_kpa, "pressures_kpa")?;
        let m = opt_floats(torques_n_m, "torques_n_m")?;
        let actuation = exactly_one(&p, &m)?;
        let model = self.model_for(base_angle_deg)?;
        let start = start_solution(&start, &model)?;
        let out = py
            .detach(|| model.forward(actuation, payload_kg, start))
            .map_err(py_err)?;
        Ok(PyForwardResult::new(out))
    }

    /// Inverse statics: signed pressures (kPa) and torques that put the tip at `target_m`
    /// = (x, y), m, with `payload_kg` at the tip. A 3-section robot also takes
    /// `target_angle_rad`. Without `start`: the stable, forward-consistent solution with the
    /// smallest largest pressure relative to the limits (seeded from an atlas of forward
    /// solutions, built once per payload and kept). With `start` (a result of this robot):
    /// the solution continuous with it. Raises UnreachableError when no solution within the
    /// limits exists (or the branch from `start` folds), ValueError for bad input.
    #[pyo3(signature = (target_m, payload_kg=0.0, base_angle_deg=None, *, target_angle_rad=None, start=None))]
    fn inverse(
        &self,
        py: Python<'_>,
        target_m: &Bound<'_, PyAny>,
        payload_kg: f64,
        base_angle_deg: Option<f64>,
        target_angle_rad: Option<f64>,
        start: Option<Bound<'_, PyAny>>,
    ) -> PyResult<PyInverseResult> {
        let model = self.model_for(base_angle_deg)?;
        let target = one_target(&model, target_m, target_angle_rad)?;
        let start = start_solution(&start, &model)?;
        let out = py
            .detach(|| model.inverse(&target, payload_kg, start))
            .map_err(py_err)?;
        Ok(PyInverseResult::new(out))
    }

    /// Every distinct stable, forward-consistent inverse solution found for the target
    /// (a list, smallest largest relative pressure first; the first is `inverse`'s answer).
    #[pyo3(signature = (target_m, payload_kg=0.0, base_angle_deg=None, *, target_angle_rad=None))]
    fn inverse_all(
        &self,
        py: Python<'_>,
        target_m: &Bound<'_, PyAny>,
        payload_kg: f64,
        base_angle_deg: Option<f64>,
        target_angle_rad: Option<f64>,
    ) -> PyResult<Vec<PyInverseResult>> {
        let model = self.model_for(base_angle_deg)?;
        let target = one_target(&model, target_m, target_angle_rad)?;
        let outs = py
            .detach(|| model.inverse_all(&target, payload_kg))
            .map_err(py_err)?;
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
        base_angle_deg: Option<f64>,
        target_angles_rad: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrackResult> {
        let model = self.model_for(base_angle_deg)?;
        let args = TrackArgs::new(targets_m, payload_kg, target_angles_rad)?;
        let out = py
            .detach(|| model.track(&args.targets, args.angles.as_deref(), args.payloads()))
            .map_err(py_err)?;
        Ok(PyTrackResult::new(out))
    }

    /// A Tracker: `track` that continues from the last point of its previous batch (and
    /// keeps its atlas), for streaming a trajectory in pieces.
    #[pyo3(signature = (base_angle_deg=None))]
    fn tracker(&self, base_angle_deg: Option<f64>) -> PyResult<PyTracker> {
        let model = self.model_for(base_angle_deg)?;
        let tracker = model.tracker().map_err(py_err)?;
        Ok(PyTracker {
            model,
            tracker: Mutex::new(tracker),
        })
    }

    /// The actuation Jacobian (paper eq. 33) at the forward equilibrium of these pressures
    /// (kPa) or torques (N·m): `robot.forward(...).actuation_jacobian()`.
    #[pyo3(signature = (pressures_kpa=None, torques_n_m=None, payload_kg=0.0, base_angle_deg=None))]
    fn actuation_jacobian(
        &self,
        py: Python<'_>,
        pressures_kpa: Option<&Bound<'_, PyAny>>,
        torques_n_m: Option<&Bound<'_, PyAny>>,
        payload_kg: f64,
        base_angle_deg: Option<f64>,
    ) -> PyResult<PyJacobian> {
        let p = opt_floats(pressures_kpa, "pressures_kpa")?;
        let m = opt_floats(torques_n_m, "torques_n_m")?;
        let actuation = exactly_one(&p, &m)?;
        let model = self.model_for(base_angle_deg)?;
        let out = py
            .detach(|| {
                let f = model.forward(actuation, payload_kg, None)?;
                model.actuation_jacobian(&f.solution)
            })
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
        signature = (payload_kg=None, base_angle_deg=None, samples=20_000, seed=1, estimator="cells", cell_mm=None, threads=None, *, warm_start=false, return_samples=false),
        text_signature = "($self, payload_kg=0.0, base_angle_deg=None, samples=20000, seed=1, estimator='cells', cell_mm=None, threads=None, *, warm_start=False, return_samples=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn workspace<'py>(
        &self,
        py: Python<'py>,
        payload_kg: Option<&Bound<'py, PyAny>>,
        base_angle_deg: Option<f64>,
        samples: i64,
        seed: i128,
        estimator: &str,
        cell_mm: Option<f64>,
        threads: Option<i64>,
        warm_start: bool,
        return_samples: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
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
            estimator: parse_estimator(estimator).map_err(py_err)?,
            cell_mm,
            return_samples,
        };
        // Ctrl-C: the sampling asks every few samples; the signal's own error is raised.
        let mut interrupt: Option<PyErr> = None;
        let result = py.detach(|| {
            model.workspace(&req, &mut || {
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => false,
                    Err(e) => {
                        interrupt = Some(e);
                        true
                    }
                })
            })
        });
        let out = match result {
            Ok(out) => out,
            Err(e) => return Err(interrupt.take().unwrap_or_else(|| py_err(e))),
        };
        let mut results: Vec<PyWorkspaceResult> = out
            .results
            .into_iter()
            .map(|r| PyWorkspaceResult::new(Arc::clone(&out.info), r))
            .collect();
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
            "<ancf.Robot: {} sections, {} nodes, {:.4} m, base {}°>",
            r.sections().len(),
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

/// The arguments of a batch, copied out of Python before the GIL is released.
struct TrackArgs {
    targets: Vec<[f64; 2]>,
    angles: Option<Vec<f64>>,
    payload: PayloadArg,
}

impl TrackArgs {
    fn new(
        targets_m: &Bound<'_, PyAny>,
        payload: PayloadArg,
        target_angles_rad: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Ok(TrackArgs {
            targets: points(targets_m, "targets_m")?,
            angles: opt_floats(target_angles_rad, "target_angles_rad")?,
            payload,
        })
    }

    fn payloads(&self) -> Payloads<'_> {
        match &self.payload {
            PayloadArg::All(p) => Payloads::All(*p),
            PayloadArg::PerPoint(v) => Payloads::PerPoint(v),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Results

/// The equilibrium of a forward solve. Arrays are float64; each is made on first access.
#[pyclass(name = "ForwardResult", module = "ancf", frozen)]
pub struct PyForwardResult {
    out: ForwardOut,
    tip: PyOnceLock<Py<PyArray1<f64>>>,
    nodes: PyOnceLock<Py<PyArray2<f64>>>,
    torques: PyOnceLock<Py<PyArray1<f64>>>,
    pressures: PyOnceLock<Py<PyArray1<f64>>>,
}

impl PyForwardResult {
    fn new(out: ForwardOut) -> Self {
        PyForwardResult {
            out,
            tip: PyOnceLock::new(),
            nodes: PyOnceLock::new(),
            torques: PyOnceLock::new(),
            pressures: PyOnceLock::new(),
        }
    }
}

#[pymethods]
impl PyForwardResult {
    /// Tip position (x, y), m, shape (2,).
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.tip, || {
            let t = self.out.solution.tip();
            array(py, [2], &[t.x_m, t.y_m])
        })
    }

    /// Tip direction atan2(y', x'), rad, in (−π, π].
    #[getter]
    fn tip_angle_rad(&self) -> f64 {
        self.out.solution.tip().angle_rad
    }

    /// Node coordinates [x, y, x', y'] (m, m, 1, 1), base first, shape (n, 4).
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.nodes, || {
            let flat = nodes_flat(&self.out.solution);
            array(py, [flat.len() / 4, 4], &flat)
        })
    }

    /// Section torques, N·m, shape (S,).
    #[getter]
    fn torques_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.torques, || {
            let m = self.out.solution.torques_n_m();
            array(py, [m.len()], m)
        })
    }

    /// The signed pressures given, kPa, shape (S,); None when torques were given.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let s = self.out.model.robot().sections().len();
        self.out
            .pressures_kpa
            .map(|p| cached(py, &self.pressures, || array(py, [s], &p[..s])))
    }

    /// Payload at the tip, kg.
    #[getter]
    fn payload_kg(&self) -> f64 {
        self.out.payload_kg
    }

    /// Base angle used, degrees.
    #[getter]
    fn base_angle_deg(&self) -> f64 {
        self.out.model.base_angle_deg()
    }

    /// Newton iterations, all stages.
    #[getter]
    fn iterations(&self) -> usize {
        self.out.solution.iterations
    }

    /// Infinity norm of the energy gradient at the free nodes, N or N·m.
    #[getter]
    fn residual(&self) -> f64 {
        self.out.solution.residual
    }

    /// Whether the equilibrium is stable (positive definite tangent).
    #[getter]
    fn stable(&self) -> bool {
        self.out.solution.stable
    }

    /// How many times the load path snapped through a limit point (0: continuous).
    #[getter]
    fn snap_throughs(&self) -> usize {
        self.out.solution.snap_throughs
    }

    /// Time of the Rust solve alone, s (the call's overhead is the rest).
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.solve_time.as_secs_f64()
    }

    /// The same keys and values as `ancf forward --json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &forward_json(&self.out))
    }

    /// The actuation Jacobian at this equilibrium.
    fn actuation_jacobian(&self, py: Python<'_>) -> PyResult<PyJacobian> {
        let out = py
            .detach(|| self.out.model.actuation_jacobian(&self.out.solution))
            .map_err(py_err)?;
        Ok(PyJacobian::new(out))
    }

    fn __repr__(&self) -> String {
        let t = self.out.solution.tip();
        format!(
            "<ancf.ForwardResult: tip ({:.6}, {:.6}) m, {:.6} rad, {} iterations>",
            t.x_m, t.y_m, t.angle_rad, self.out.solution.iterations
        )
    }
}

/// An inverse solution: signed pressures, torques and the equilibrium they give.
#[pyclass(name = "InverseResult", module = "ancf", frozen)]
pub struct PyInverseResult {
    out: InverseOut,
    pressures: PyOnceLock<Py<PyArray1<f64>>>,
    torques: PyOnceLock<Py<PyArray1<f64>>>,
    nodes: PyOnceLock<Py<PyArray2<f64>>>,
    tip: PyOnceLock<Py<PyArray1<f64>>>,
}

impl PyInverseResult {
    fn new(out: InverseOut) -> Self {
        PyInverseResult {
            out,
            pressures: PyOnceLock::new(),
            torques: PyOnceLock::new(),
            nodes: PyOnceLock::new(),
            tip: PyOnceLock::new(),
        }
    }
}

#[pymethods]
impl PyInverseResult {
    /// Signed pressures, kPa (+ chamber 1, − chamber 2), shape (S,).
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.pressures, || {
            let p: Vec<f64> = self
                .out
                .solution
                .pressures_pa()
                .iter()
                .map(|p| p / 1e3)
                .collect();
            array(py, [p.len()], &p)
        })
    }

    /// Section torques, N·m, shape (S,).
    #[getter]
    fn torques_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.torques, || {
            let m = self.out.solution.torques_n_m();
            array(py, [m.len()], m)
        })
    }

    /// Node coordinates [x, y, x', y'] (m, m, 1, 1), base first, shape (n, 4).
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.nodes, || {
            let flat = nodes_flat(&self.out.solution.solution);
            array(py, [flat.len() / 4, 4], &flat)
        })
    }

    /// Tip position reached (x, y), m, shape (2,).
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.tip, || {
            let t = self.out.solution.solution.tip();
            array(py, [2], &[t.x_m, t.y_m])
        })
    }

    /// Tip direction, rad, in (−π, π].
    #[getter]
    fn tip_angle_rad(&self) -> f64 {
        self.out.solution.solution.tip().angle_rad
    }

    /// Payload at the tip, kg.
    #[getter]
    fn payload_kg(&self) -> f64 {
        self.out.payload_kg
    }

    /// Base angle used, degrees.
    #[getter]
    fn base_angle_deg(&self) -> f64 {
        self.out.model.base_angle_deg()
    }

    /// Newton iterations (of the last solve).
    #[getter]
    fn iterations(&self) -> usize {
        self.out.solution.solution.iterations
    }

    /// Infinity norm of the energy gradient at the free nodes.
    #[getter]
    fn residual(&self) -> f64 {
        self.out.solution.solution.residual
    }

    /// Whether the equilibrium is stable.
    #[getter]
    fn stable(&self) -> bool {
        self.out.solution.solution.stable
    }

    /// Time of the Rust solve alone, s (atlas builds excluded).
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.solve_time.as_secs_f64()
    }

    /// The actuation Jacobian at this equilibrium.
    fn actuation_jacobian(&self, py: Python<'_>) -> PyResult<PyJacobian> {
        let out = py
            .detach(|| {
                self.out
                    .model
                    .actuation_jacobian(&self.out.solution.solution)
            })
            .map_err(py_err)?;
        Ok(PyJacobian::new(out))
    }

    fn __repr__(&self) -> String {
        let p: Vec<String> = self
            .out
            .solution
            .pressures_pa()
            .iter()
            .map(|p| format!("{:.3}", p / 1e3))
            .collect();
        let t = self.out.solution.solution.tip();
        format!(
            "<ancf.InverseResult: pressures [{}] kPa, tip ({:.6}, {:.6}) m>",
            p.join(", "),
            t.x_m,
            t.y_m
        )
    }
}

/// A tracked trajectory: per-point pressures, torques, tips and status, as arrays.
#[pyclass(name = "TrackResult", module = "ancf", frozen)]
pub struct PyTrackResult {
    out: TrackOut,
    pressures: PyOnceLock<Py<PyArray2<f64>>>,
    torques: PyOnceLock<Py<PyArray2<f64>>>,
    tips: PyOnceLock<Py<PyArray2<f64>>>,
    tip_angles: PyOnceLock<Py<PyArray1<f64>>>,
    targets: PyOnceLock<Py<PyArray2<f64>>>,
    payloads: PyOnceLock<Py<PyArray1<f64>>>,
    iterations: PyOnceLock<Py<PyArray1<i64>>>,
    reachable: PyOnceLock<Py<PyArray1<bool>>>,
}

impl PyTrackResult {
    fn new(out: TrackOut) -> Self {
        PyTrackResult {
            out,
            pressures: PyOnceLock::new(),
            torques: PyOnceLock::new(),
            tips: PyOnceLock::new(),
            tip_angles: PyOnceLock::new(),
            targets: PyOnceLock::new(),
            payloads: PyOnceLock::new(),
            iterations: PyOnceLock::new(),
            reachable: PyOnceLock::new(),
        }
    }

    fn rows(&self, f: impl Fn(&crate::engine::InvSol) -> Vec<f64>, width: usize) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.out.solutions.len() * width);
        for s in &self.out.solutions {
            match s {
                Some(s) => v.extend(f(s)),
                None => v.extend(std::iter::repeat_n(f64::NAN, width)),
            }
        }
        v
    }
}

#[pymethods]
impl PyTrackResult {
    /// Signed pressures per point, kPa, shape (m, S); NaN rows where unreachable.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.pressures, || {
            let s = self.out.sections;
            let v = self.rows(|x| x.pressures_pa().iter().map(|p| p / 1e3).collect(), s);
            array(py, [self.out.solutions.len(), s], &v)
        })
    }

    /// Section torques per point, N·m, shape (m, S); NaN rows where unreachable.
    #[getter]
    fn torques_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.torques, || {
            let s = self.out.sections;
            let v = self.rows(|x| x.torques_n_m().to_vec(), s);
            array(py, [self.out.solutions.len(), s], &v)
        })
    }

    /// Tip position reached per point, m, shape (m, 2); NaN rows where unreachable.
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.tips, || {
            let v = self.rows(
                |x| {
                    let t = x.solution.tip();
                    vec![t.x_m, t.y_m]
                },
                2,
            );
            array(py, [self.out.solutions.len(), 2], &v)
        })
    }

    /// Tip direction reached per point, rad, shape (m,); NaN where unreachable.
    #[getter]
    fn tip_angle_rad<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.tip_angles, || {
            let v = self.rows(|x| vec![x.solution.tip().angle_rad], 1);
            array(py, [v.len()], &v)
        })
    }

    /// The targets, m, shape (m, 2).
    #[getter]
    fn targets_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.targets, || {
            let v: Vec<f64> = self.out.targets_m.iter().flatten().copied().collect();
            array(py, [self.out.targets_m.len(), 2], &v)
        })
    }

    /// The target tip angles, rad, shape (m,), for a 3-section robot; else None.
    #[getter]
    fn target_angles_rad<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.out
            .target_angles_rad
            .as_ref()
            .map(|a| array(py, [a.len()], a))
    }

    /// Payload per point, kg, shape (m,).
    #[getter]
    fn payload_kg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.payloads, || {
            array(py, [self.out.payload_kg.len()], &self.out.payload_kg)
        })
    }

    /// Newton iterations per point, int64, shape (m,); −1 where unreachable.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        cached(py, &self.iterations, || {
            let v: Vec<i64> = self
                .out
                .solutions
                .iter()
                .map(|s| s.map_or(-1, |s| s.solution.iterations as i64))
                .collect();
            PyArray1::from_vec(py, v)
        })
    }

    /// Per point: "ok", "branch-jump" (solved afresh on another branch: the robot would
    /// jump) or "unreachable: <reason>", as in `ancf track`.
    #[getter]
    fn status(&self) -> Vec<String> {
        self.out.status.iter().map(Status::label).collect()
    }

    /// Whether each point was reached, bool, shape (m,).
    #[getter]
    fn reachable<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        cached(py, &self.reachable, || {
            let v: Vec<bool> = self.out.solutions.iter().map(Option::is_some).collect();
            PyArray1::from_vec(py, v)
        })
    }

    /// Solve time per point in Rust, s, shape (m,) (an atlas build included where the
    /// point needed one).
    #[getter]
    fn solve_times_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .out
            .point_times
            .iter()
            .map(|d| d.as_secs_f64())
            .collect();
        array(py, [v.len()], &v)
    }

    /// Wall time of the batch in Rust, s (atlas builds included).
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.time.as_secs_f64()
    }

    /// The solution of point `i` (an InverseResult), or None if it was unreachable.
    fn solution(&self, i: isize) -> PyResult<Option<PyInverseResult>> {
        let m = self.out.solutions.len() as isize;
        let j = if i < 0 { i + m } else { i };
        if !(0..m).contains(&j) {
            return Err(PyIndexError::new_err(format!(
                "point {i} of a {m}-point trajectory"
            )));
        }
        let j = j as usize;
        Ok(self.out.solutions[j].map(|s| {
            PyInverseResult::new(InverseOut {
                model: Arc::clone(&self.out.model),
                solution: s,
                payload_kg: self.out.payload_kg[j],
                solve_time: self.out.point_times[j],
            })
        }))
    }

    /// Counts: {"points", "ok", "branch_jumps", "unreachable"} and the largest |pressure|,
    /// kPa (None if no point was reached), as in the `summary` of `ancf track --json`.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let count = |f: fn(&Status) -> bool| self.out.status.iter().filter(|s| f(s)).count();
        d.set_item("points", self.out.status.len())?;
        d.set_item("ok", count(|s| matches!(s, Status::Ok)))?;
        d.set_item("branch_jumps", count(|s| matches!(s, Status::BranchJump)))?;
        d.set_item(
            "unreachable",
            count(|s| matches!(s, Status::Unreachable(_))),
        )?;
        let max = self
            .out
            .solutions
            .iter()
            .flatten()
            .flat_map(|s| {
                s.pressures_pa()
                    .iter()
                    .map(|p| (p / 1e3).abs())
                    .collect::<Vec<_>>()
            })
            .reduce(f64::max);
        d.set_item("max_abs_pressure_kpa", max)?;
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.out.solutions.len()
    }

    fn __repr__(&self) -> String {
        let ok = self.out.status.iter().filter(|s| **s == Status::Ok).count();
        format!(
            "<ancf.TrackResult: {} points, {} ok, {:.3} ms>",
            self.out.status.len(),
            ok,
            self.out.time.as_secs_f64() * 1e3
        )
    }
}

/// The actuation Jacobian J_M = −K⁻¹ ∂R/∂M at an equilibrium (paper eq. 33).
#[pyclass(name = "ActuationJacobian", module = "ancf", frozen)]
pub struct PyJacobian {
    out: JacobianOut,
    tip: PyOnceLock<Py<PyArray2<f64>>>,
    tip_kpa: PyOnceLock<Py<PyArray2<f64>>>,
    nodes: PyOnceLock<Py<PyArray3<f64>>>,
}

impl PyJacobian {
    fn new(out: JacobianOut) -> Self {
        PyJacobian {
            out,
            tip: PyOnceLock::new(),
            tip_kpa: PyOnceLock::new(),
            nodes: PyOnceLock::new(),
        }
    }
}

#[pymethods]
impl PyJacobian {
    /// Tip x, y (m) and angle (rad) per N·m of each section's torque, shape (3, S).
    #[getter]
    fn tip_per_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.tip, || {
            array(py, [3, self.out.sections], &self.out.tip_per_n_m)
        })
    }

    /// Tip x, y (m) and angle (rad) per kPa of each section's signed pressure, shape (3, S)
    /// (through the chamber the torque's sign selects; chamber 1 at zero torque).
    #[getter]
    fn tip_per_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.tip_kpa, || {
            array(py, [3, self.out.sections], &self.out.tip_per_kpa)
        })
    }

    /// ∂q_k/∂M_i: node coordinates [x, y, x', y'] per N·m of each section's torque,
    /// shape (n, 4, S) (the clamped base node's rows are zero).
    #[getter]
    fn nodes_per_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        cached(py, &self.nodes, || {
            array(
                py,
                [self.out.nodes, 4, self.out.sections],
                &self.out.nodes_per_n_m,
            )
        })
    }

    fn __repr__(&self) -> String {
        format!("<ancf.ActuationJacobian: {} sections>", self.out.sections)
    }
}

/// A trajectory tracker that keeps its state between batches: each `track` call continues
/// from the last point of the previous one (on its branch) and reuses its atlas. Made by
/// `Robot.tracker()`. Thread-safe (calls are serialised).
#[pyclass(name = "Tracker", module = "ancf", frozen)]
pub struct PyTracker {
    model: Arc<Model>,
    tracker: Mutex<OwnedTracker>,
}

#[pymethods]
impl PyTracker {
    /// Tracks the next points: as `Robot.track`, but the first point is solved from the
    /// last point of the previous batch, if that was reached.
    #[pyo3(
        signature = (targets_m, payload_kg=PayloadArg::All(0.0), *, target_angles_rad=None),
        text_signature = "($self, targets_m, payload_kg=0.0, *, target_angles_rad=None)"
    )]
    fn track(
        &self,
        py: Python<'_>,
        targets_m: &Bound<'_, PyAny>,
        payload_kg: PayloadArg,
        target_angles_rad: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrackResult> {
        let args = TrackArgs::new(targets_m, payload_kg, target_angles_rad)?;
        let out = py
            .detach(|| {
                let mut t = self.tracker.lock().unwrap_or_else(|p| p.into_inner());
                self.model.track_with(
                    &mut t,
                    &args.targets,
                    args.angles.as_deref(),
                    args.payloads(),
                )
            })
            .map_err(py_err)?;
        Ok(PyTrackResult::new(out))
    }

    /// Forgets the previous point: the next one is solved cold.
    fn reset(&self, py: Python<'_>) {
        py.detach(|| {
            self.tracker
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .reset()
        });
    }

    /// The solution of the last point tracked (an InverseResult), or None.
    #[getter]
    fn last(&self, py: Python<'_>) -> Option<PyInverseResult> {
        let last = py.detach(|| {
            self.tracker
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .last()
                .copied()
        });
        // The payload of the last point is the one its load holds.
        last.map(|s| {
            PyInverseResult::new(InverseOut {
                model: Arc::clone(&self.model),
                payload_kg: s.solution.load.payload_kg,
                solution: s,
                solve_time: std::time::Duration::ZERO,
            })
        })
    }

    /// The robot tracked.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            model: Arc::clone(&self.model),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Workspace

/// The workspace of one payload (`Robot.workspace`): reachable area and boundary, sample
/// counts, and every sample's tip and pressures when they were asked for.
#[pyclass(name = "WorkspaceResult", module = "ancf", frozen)]
pub struct PyWorkspaceResult {
    info: Arc<WorkspaceInfo>,
    out: PayloadWorkspace,
    boundary: PyOnceLock<Py<PyArray2<f64>>>,
    tips: PyOnceLock<Py<PyArray2<f64>>>,
    pressures: PyOnceLock<Py<PyArray2<f64>>>,
}

impl PyWorkspaceResult {
    fn new(info: Arc<WorkspaceInfo>, out: PayloadWorkspace) -> Self {
        PyWorkspaceResult {
            info,
            out,
            boundary: PyOnceLock::new(),
            tips: PyOnceLock::new(),
            pressures: PyOnceLock::new(),
        }
    }
}

#[pymethods]
impl PyWorkspaceResult {
    /// Payload at the tip, kg.
    #[getter]
    fn payload_kg(&self) -> f64 {
        self.out.workspace.payload_kg
    }

    /// Reachable area, m² (marked plus enclosed grid cells; see `estimator`).
    #[getter]
    fn area_m2(&self) -> f64 {
        self.out.workspace.area.area_m2
    }

    /// Reduction of the area relative to the first payload of the call, % (0 for it).
    #[getter]
    fn reduction_pct(&self) -> f64 {
        self.out.reduction_pct
    }

    /// Samples solved.
    #[getter]
    fn samples(&self) -> usize {
        self.out.workspace.stats.samples
    }

    /// Samples that reached no stable equilibrium (solver failures and unstable ones).
    #[getter]
    fn failed(&self) -> usize {
        self.out.workspace.stats.failed
    }

    /// Samples that reached a stable equilibrium.
    #[getter]
    fn reached(&self) -> usize {
        self.out.workspace.stats.reached
    }

    /// Of `failed`, the samples whose equilibrium was unstable.
    #[getter]
    fn unstable(&self) -> usize {
        self.out.workspace.stats.unstable
    }

    /// Of `reached`, the samples whose load path snapped through a limit point.
    #[getter]
    fn snapped(&self) -> usize {
        self.out.workspace.stats.snapped
    }

    /// Newton iterations, all samples.
    #[getter]
    fn iterations(&self) -> u64 {
        self.out.workspace.stats.iterations
    }

    /// Worker threads used (the numbers do not depend on it).
    #[getter]
    fn threads(&self) -> usize {
        self.out.workspace.stats.threads
    }

    /// Seed of the pressure samples.
    #[getter]
    fn seed(&self) -> u64 {
        self.info.monte_carlo.seed
    }

    /// Base angle used, degrees.
    #[getter]
    fn base_angle_deg(&self) -> f64 {
        self.info.model.base_angle_deg()
    }

    /// The robot sampled (base angle applied).
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            model: Arc::clone(&self.info.model),
        }
    }

    /// Grid cell of the area estimate, m.
    #[getter]
    fn cell_m(&self) -> f64 {
        self.info.cell_m
    }

    /// Grid cells marked by the samples.
    #[getter]
    fn occupied_cells(&self) -> usize {
        self.out.workspace.area.occupied_cells
    }

    /// Empty grid cells counted because the marked ones enclose them.
    #[getter]
    fn filled_cells(&self) -> usize {
        self.out.workspace.area.filled_cells
    }

    /// Edge-connected patches of counted cells (1 for a connected workspace).
    #[getter]
    fn patches(&self) -> usize {
        self.out.workspace.area.patches
    }

    /// Reached tips that fell off the grid (not counted; none for a sound model).
    #[getter]
    fn off_grid(&self) -> usize {
        self.out.workspace.off_grid
    }

    /// The area estimator, its resolution and the sampling, in words: the `estimator` of
    /// `ancf workspace --json`.
    #[getter]
    fn estimator(&self) -> String {
        self.info.description()
    }

    /// Outer boundary of the largest patch, counter-clockwise, m, shape (k, 2) (closed
    /// implicitly: the last vertex joins the first; (0, 2) if nothing was reached).
    #[getter]
    fn boundary_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.boundary, || {
            let b = &self.out.workspace.area.boundary_m;
            let flat: Vec<f64> = b.iter().flatten().copied().collect();
            array(py, [b.len(), 2], &flat)
        })
    }

    /// Every sample's tip (x, y), m, shape (n, 2), in sample order; NaN rows where no
    /// stable equilibrium was reached. None unless `return_samples=True`.
    #[getter]
    fn tips_m<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let t = self.out.tips_m.as_ref()?;
        Some(cached(py, &self.tips, || array(py, [t.len() / 2, 2], t)))
    }

    /// Every sample's signed pressures, kPa (+ chamber 1, − chamber 2), shape (n, S), in
    /// sample order. None unless `return_samples=True`.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let p = self.out.pressures_kpa.as_ref()?;
        let s = self.info.model.robot().sections().len();
        Some(cached(py, &self.pressures, || {
            array(py, [p.len() / s, s], p)
        }))
    }

    /// Wall time of this payload's sampling and area estimate, s.
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.time.as_secs_f64()
    }

    /// The entry of this payload in `results` of `ancf workspace --json`: {"payload_kg",
    /// "area_m2", "reduction_pct", "samples", "failed", "boundary_m"}. The whole object is
    /// `{"results": [r.to_dict() for r in results], "estimator": results[0].estimator}`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &workspace_entry_json(&self.out))
    }

    fn __repr__(&self) -> String {
        let w = &self.out.workspace;
        format!(
            "<ancf.WorkspaceResult: {} kg, {:.2} cm², {} samples, {} failed>",
            w.payload_kg,
            w.area.area_m2 * 1e4,
            w.stats.samples,
            w.stats.failed
        )
    }
}

// ---------------------------------------------------------------------------------------
// Identification

/// A number (one value) or a 1-D sequence of numbers: the values, and whether it was one
/// number.
fn number_or_floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    let scalar = obj.cast::<PyFloat>().is_ok()
        || obj.cast::<PyInt>().is_ok()
        || obj
            .getattr("ndim")
            .ok()
            .and_then(|n| n.extract::<usize>().ok())
            == Some(0);
    if scalar {
        let v = obj.extract::<f64>().map_err(|e| {
            value_err(format!(
                "{name} must be a number or a 1-D sequence of numbers: {}",
                e.value(obj.py())
            ))
        })?;
        return Ok((vec![v], true));
    }
    Ok((floats(obj, name)?, false))
}

/// EI from static loading tests (`ancf.identify_flexural`).
#[pyclass(name = "FlexuralResult", module = "ancf", frozen)]
pub struct PyFlexuralResult {
    out: FlexuralOut,
}

#[pymethods]
impl PyFlexuralResult {
    /// The identified flexural rigidity, N·m².
    #[getter]
    fn ei_n_m2(&self) -> f64 {
        self.out.fit.ei_n_m2
    }

    /// Root mean square of the deflection residuals (model − measured), m; ~0 for one test.
    #[getter]
    fn residual_m(&self) -> f64 {
        self.out.fit.rms_residual_m
    }

    /// Largest |deflection residual|, m.
    #[getter]
    fn max_residual_m(&self) -> f64 {
        self.out.fit.max_residual_m
    }

    /// Standard error of EI, N·m² (from the residuals, n − 1 degrees of freedom); None for
    /// a single test.
    #[getter]
    fn std_error_n_m2(&self) -> Option<f64> {
        self.out.fit.std_error_n_m2
    }

    /// The 95 % confidence interval of EI, (low, high) N·m² (Student's t, n − 1 degrees of
    /// freedom); None for a single test.
    #[getter]
    fn ci95_n_m2(&self) -> Option<(f64, f64)> {
        self.out.fit.ci95_n_m2()
    }

    /// How much EI moves for 1 mm of error common to all deflections, N·m²: the confidence
    /// figure of a single test (multiply by its uncertainty in mm).
    #[getter]
    fn ei_per_mm_n_m2(&self) -> f64 {
        self.out.ei_per_mm_n_m2()
    }

    /// Tests used.
    #[getter]
    fn n_tests(&self) -> usize {
        self.out.fit.tests
    }

    /// Tip mass of each test, kg, shape (n,).
    #[getter]
    fn tip_mass_kg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.tip_mass_kg).collect();
        array(py, [v.len()], &v)
    }

    /// Measured deflection of each test, m (negative downwards), shape (n,).
    #[getter]
    fn deflection_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.deflection_m).collect();
        array(py, [v.len()], &v)
    }

    /// The model's deflection of each test at the identified EI, m, shape (n,).
    #[getter]
    fn model_deflection_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [self.out.model_m.len()], &self.out.model_m)
    }

    /// Residual of each test, model − measured, m, shape (n,).
    #[getter]
    fn residuals_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .out
            .tests
            .iter()
            .zip(&self.out.model_m)
            .map(|(t, m)| m - t.deflection_m)
            .collect();
        array(py, [v.len()], &v)
    }

    /// Flexible length of the rig, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.out.rig.length_m
    }

    /// Linear density of the section, kg/m.
    #[getter]
    fn linear_density_kg_m(&self) -> f64 {
        self.out.rig.linear_density_kg_m
    }

    /// ANCF elements of the model.
    #[getter]
    fn elements(&self) -> usize {
        self.out.rig.elements
    }

    /// Axial rigidity given, N; None for the core's default rule (700 EI / l²).
    #[getter]
    fn ea_n(&self) -> Option<f64> {
        self.out.rig.ea_n
    }

    /// Gravity of the bench, m/s².
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.out.rig.gravity_m_s2
    }

    /// Forward solves spent.
    #[getter]
    fn solves(&self) -> usize {
        self.out.fit.solves
    }

    /// Wall time of the identification in Rust, s.
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.time.as_secs_f64()
    }

    /// The keys and values of `ancf identify flexural --json` (its `toml_section` with the
    /// placeholder chamber coefficients, as the CLI writes it without
    /// `--chamber-coefficients-m3`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &self.out.to_json())
    }

    /// A `[[section]]` table for a robot file with the identified EI (`ancf identify
    /// flexural --toml`): `chamber_coefficients_m3` (1 or 2 values, m³), or the paper's,
    /// marked as a placeholder.
    #[pyo3(signature = (chamber_coefficients_m3=None))]
    fn toml_section(&self, chamber_coefficients_m3: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let s = opt_floats(chamber_coefficients_m3, "chamber_coefficients_m3")?;
        self.out.toml_section(s.as_deref()).map_err(py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "<ancf.FlexuralResult: EI = {:.6e} N·m², {} test(s), residual {:.3e} m>",
            self.out.fit.ei_n_m2, self.out.fit.tests, self.out.fit.rms_residual_m
        )
    }
}

/// Flexural rigidity EI of a section from static loading tests (paper eq. 35), as
/// `ancf identify flexural`: the section clamped horizontally, loaded by its own weight
/// (`linear_density_kg_m`, kg/m) and a tip mass (`tip_mass_kg`, kg), with the measured
/// vertical tip deflection (`deflection_m`, m, negative downwards). One test (two numbers):
/// the EI whose model deflection equals it; several (equal-length sequences): least squares
/// over all, with a standard error and a 95 % interval. The model is the robot's own ANCF
/// statics with `elements` elements (use the robot file's count) and axial rigidity `ea_n`
/// (N; None: the default rule). Raises ValueError for bad data (no tests, a deflection no EI
/// gives, suspected millimetres, deflections not growing with the mass) with the Rust
/// message; the GIL is released.
#[pyfunction]
#[pyo3(
    signature = (length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=4, ea_n=None, *, gravity_m_s2=STANDARD_GRAVITY_M_S2),
    text_signature = "(length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=4, ea_n=None, *, gravity_m_s2=9.81)"
)]
#[allow(clippy::too_many_arguments)]
fn identify_flexural(
    py: Python<'_>,
    length_m: f64,
    linear_density_kg_m: f64,
    tip_mass_kg: &Bound<'_, PyAny>,
    deflection_m: &Bound<'_, PyAny>,
    elements: i64,
    ea_n: Option<f64>,
    gravity_m_s2: f64,
) -> PyResult<PyFlexuralResult> {
    let (masses, _) = number_or_floats(tip_mass_kg, "tip_mass_kg")?;
    let (deflections, _) = number_or_floats(deflection_m, "deflection_m")?;
    let tests = loading_tests(&masses, &deflections).map_err(py_err)?;
    // A negative count becomes 0, which the core refuses ("elements must be at least 1").
    let mut rig = Cantilever::new(length_m, linear_density_kg_m)
        .with_elements(usize::try_from(elements).unwrap_or(0));
    rig.ea_n = ea_n;
    rig.gravity_m_s2 = gravity_m_s2;
    let out = py
        .detach(|| engine::identify_flexural(&rig, &tests))
        .map_err(py_err)?;
    Ok(PyFlexuralResult { out })
}

/// Chamber coefficients S_j from horizontal bending tests (`ancf.identify_chambers`).
#[pyclass(name = "ChambersResult", module = "ancf", frozen)]
pub struct PyChambersResult {
    out: ChambersOut,
}

impl PyChambersResult {
    fn per_fit<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&ancf_core::identify::ChamberFit) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.fits.fits().iter().map(f).collect();
        array(py, [v.len()], &v)
    }
}

#[pymethods]
impl PyChambersResult {
    /// S_j through the origin, m³, one per chamber fitted (chamber 1 first), shape (k,):
    /// a robot file's `chamber_coefficients_m3`.
    #[getter]
    fn chamber_coefficients_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.coefficient_m3)
    }

    /// The chambers fitted, int64, shape (k,): [1] or [1, 2].
    #[getter]
    fn chambers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| i64::from(f.chamber))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Uncentred R² of each fit through the origin, shape (k,).
    #[getter]
    fn r_squared<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.r_squared)
    }

    /// Standard error of each S_j, m³ (n − 1 degrees of freedom), shape (k,).
    #[getter]
    fn std_error_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.std_error_m3)
    }

    /// 95 % confidence interval of each S_j, m³, shape (k, 2) (low, high).
    #[getter]
    fn ci95_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let fits = self.out.fits.fits();
        let v: Vec<f64> = fits
            .iter()
            .flat_map(|f| {
                let (a, b) = f.ci95_m3();
                [a, b]
            })
            .collect();
        array(py, [fits.len(), 2], &v)
    }

    /// Tests of each chamber, int64, shape (k,).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| f.points as i64)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// RMS of the angle residuals of each chamber, degrees, shape (k,).
    #[getter]
    fn rms_residual_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.rms_residual_deg)
    }

    /// Largest |angle residual| of each chamber, degrees, shape (k,).
    #[getter]
    fn max_residual_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.max_residual_deg)
    }

    /// RMS of the torque residuals of each chamber, N·m, shape (k,).
    #[getter]
    fn rms_residual_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.rms_residual_n_m)
    }

    /// The intercept of the diagnostic fit M = M0 + S P of each chamber, N·m, shape (k,);
    /// NaN where all pressures of a chamber are equal. A large one means a threshold
    /// pressure or an angle reference that was off.
    #[getter]
    fn intercept_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| {
            f.with_intercept.map_or(f64::NAN, |i| i.intercept_n_m)
        })
    }

    /// The diagnostic fit with an intercept per chamber, as in the CLI's JSON: a dict
    /// {"slope_m3", "intercept_n_m", "r_squared" (centred), "slope_std_error_m3",
    /// "intercept_std_error_n_m" (None with 2 points)}, or None where all pressures of the
    /// chamber are equal.
    #[getter]
    fn with_intercept<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &self.out.to_json()["with_intercept"])
    }

    /// The chamber of each test, int64, shape (n,).
    #[getter]
    fn chamber<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .tests
            .iter()
            .map(|t| i64::from(t.chamber))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// The gauge pressure of each test, kPa, shape (n,).
    #[getter]
    fn pressure_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.pressure_kpa).collect();
        array(py, [v.len()], &v)
    }

    /// The measured bending angle of each test, degrees, shape (n,).
    #[getter]
    fn angle_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.angle_deg).collect();
        array(py, [v.len()], &v)
    }

    /// The fitted bending angle of each test, degrees, shape (n,).
    #[getter]
    fn fitted_angle_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.out.fitted_angles_deg();
        array(py, [v.len()], &v)
    }

    /// Residual of each test, measured − fitted angle, degrees, shape (n,).
    #[getter]
    fn residuals_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .out
            .tests
            .iter()
            .zip(self.out.fitted_angles_deg())
            .map(|(t, f)| t.angle_deg - f)
            .collect();
        array(py, [v.len()], &v)
    }

    /// The EI used, N·m².
    #[getter]
    fn ei_n_m2(&self) -> f64 {
        self.out.ei_n_m2
    }

    /// The flexible length used, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.out.length_m
    }

    /// The keys and values of `ancf identify chambers --json` (its `toml_section` with the
    /// CLI's defaults).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_value(py, &self.out.to_json())
    }

    /// A `[[section]]` table for a robot file with the identified coefficients (`ancf
    /// identify chambers --toml`): `linear_density_kg_m` (kg/m; None: the built-in 0.5,
    /// marked as assumed), `elements`, `max_pressure_kpa` (kPa).
    #[pyo3(
        signature = (linear_density_kg_m=None, elements=4, max_pressure_kpa=DEFAULT_MAX_PRESSURE_KPA),
        text_signature = "($self, linear_density_kg_m=None, elements=4, max_pressure_kpa=200.0)"
    )]
    fn toml_section(
        &self,
        linear_density_kg_m: Option<f64>,
        elements: i64,
        max_pressure_kpa: f64,
    ) -> PyResult<String> {
        self.out
            .toml_section(
                linear_density_kg_m,
                usize::try_from(elements).unwrap_or(0),
                max_pressure_kpa,
            )
            .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        let s: Vec<String> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| format!("{:+.4e}", f.coefficient_m3))
            .collect();
        format!(
            "<ancf.ChambersResult: S = [{}] m³, {} tests>",
            s.join(", "),
            self.out.tests.len()
        )
    }
}

/// Chamber coefficients S_j from horizontal bending tests (paper eqs. 36–37), as
/// `ancf identify chambers`: with EI (N·m², e.g. from `identify_flexural`) and the flexible
/// length (m) known, each test's bending angle θ gives the torque M = EI θ / L, and
/// M = S_j P is fitted per chamber through the origin. `chamber` (1 or 2), `pressure_kpa`
/// (gauge pressure, kPa, not signed) and `angle_deg` (total bending angle, degrees,
/// counter-clockwise positive) are equal-length sequences, one entry per test. Chamber 1
/// needs at least 2 tests; chamber 2 is optional (0 or at least 2). Raises ValueError for
/// bad data (too few tests, a coefficient of the wrong sign, suspected pascals or radians)
/// with the Rust message. ``torque_from="model"`` takes each torque from the forward model
/// of the section (``elements``, ``ea_n`` in N) instead of M = EI θ / L, so that S suits
/// that model exactly (the CLI's ``--torque-from model``).
#[pyfunction]
#[pyo3(
    signature = (ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from="arc", elements=4, ea_n=None),
    text_signature = "(ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from='arc', elements=4, ea_n=None)"
)]
#[allow(clippy::too_many_arguments)]
fn identify_chambers(
    ei_n_m2: f64,
    length_m: f64,
    chamber: &Bound<'_, PyAny>,
    pressure_kpa: &Bound<'_, PyAny>,
    angle_deg: &Bound<'_, PyAny>,
    torque_from: &str,
    elements: usize,
    ea_n: Option<f64>,
) -> PyResult<PyChambersResult> {
    let c = floats(chamber, "chamber")?;
    let p = floats(pressure_kpa, "pressure_kpa")?;
    let a = floats(angle_deg, "angle_deg")?;
    let tests = bending_tests(&c, &p, &a).map_err(py_err)?;
    let model = match torque_from {
        "arc" => None,
        "model" => Some((elements, ea_n)),
        other => {
            return Err(PyValueError::new_err(format!(
                "torque_from must be \"arc\" or \"model\", not {other:?}"
            )))
        }
    };
    let out = engine::identify_chambers(ei_n_m2, length_m, &tests, model).map_err(py_err)?;
    Ok(PyChambersResult { out })
}

/// `import ancf`: the native part (`ancf._ancf`); `ancf/__init__.py` re-exports it.
#[pymodule]
fn _ancf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("NODE_CAPACITY", crate::engine::N)?;
    m.add("AncfError", py.get_type::<AncfError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add_class::<PyRobot>()?;
    m.add_class::<PyForwardResult>()?;
    m.add_class::<PyInverseResult>()?;
    m.add_class::<PyTrackResult>()?;
    m.add_class::<PyJacobian>()?;
    m.add_class::<PyTracker>()?;
    m.add_class::<PyWorkspaceResult>()?;
    m.add_class::<PyFlexuralResult>()?;
    m.add_class::<PyChambersResult>()?;
    m.add_function(wrap_pyfunction!(identify_flexural, m)?)?;
    m.add_function(wrap_pyfunction!(identify_chambers, m)?)?;
    crate::rig::register(m)?;
    Ok(())
}
