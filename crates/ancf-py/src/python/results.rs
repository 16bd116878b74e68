//! The results of single solves: `ForwardResult`, `InverseResult`, `ActuationJacobian`.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use ancf_report::forward::Forward;
use ancf_report::inverse::Inverse;
use ancf_report::jacobian::Jacobian;
use ancf_report::model::Sol;
use ancf_report::Model;

use super::{array, cached, nodes_flat, py_err, to_py, value_err};

/// Pickling of the results: the state is JSON text with every float as its bit pattern, so
/// a round trip gives the same values bit for bit (and the same robot, through its robot
/// file, which `Robot.from_toml_str` reads back exactly).
pub(super) mod state {
    use std::sync::Arc;
    use std::time::Duration;

    use ancf_core::nalgebra::Vector4;
    use ancf_core::{Config, Load, Solution};
    use ancf_report::model::Sol;
    use ancf_report::Model;
    use ancf_robot_file::{self as robot_file, RobotFile};
    use pyo3::PyResult;
    use serde_json::{json, Value};

    use super::super::{py_err, value_err};

    fn bad(what: &str) -> pyo3::PyErr {
        value_err(format!("cannot restore a pickled ancf result: {what}"))
    }

    pub(in super::super) fn bits(v: &[f64]) -> Value {
        v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>().into()
    }

    pub(in super::super) fn floats(v: &Value, key: &str) -> PyResult<Vec<f64>> {
        v.get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| bad(key))?
            .iter()
            .map(|x| x.as_u64().map(f64::from_bits).ok_or_else(|| bad(key)))
            .collect()
    }

    pub(in super::super) fn float(v: &Value, key: &str) -> PyResult<f64> {
        v.get(key)
            .and_then(Value::as_u64)
            .map(f64::from_bits)
            .ok_or_else(|| bad(key))
    }

    pub(in super::super) fn count(v: &Value, key: &str) -> PyResult<usize> {
        v.get(key)
            .and_then(Value::as_u64)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| bad(key))
    }

    /// An optional float: its bit pattern, or null.
    pub(in super::super) fn opt_bits(x: Option<f64>) -> Value {
        x.map_or(Value::Null, |x| x.to_bits().into())
    }

    /// The optional float of [`opt_bits`] (a missing key is refused, as null is `None`).
    pub(in super::super) fn opt_float(v: &Value, key: &str) -> PyResult<Option<f64>> {
        match v.get(key) {
            Some(Value::Null) => Ok(None),
            Some(_) => float(v, key).map(Some),
            None => Err(bad(key)),
        }
    }

    /// A boolean.
    pub(in super::super) fn flag(v: &Value, key: &str) -> PyResult<bool> {
        v.get(key).and_then(Value::as_bool).ok_or_else(|| bad(key))
    }

    /// A text.
    pub(in super::super) fn string(v: &Value, key: &str) -> PyResult<String> {
        v.get(key)
            .and_then(Value::as_str)
            .map(str::to_owned)
            .ok_or_else(|| bad(key))
    }

    /// The TypeError of pickling an object with live state (`class`, e.g. "Tracker"; `why`
    /// it cannot be restored elsewhere, and what to pickle instead).
    pub(in super::super) fn unpicklable(class: &str, why: &str) -> pyo3::PyErr {
        pyo3::exceptions::PyTypeError::new_err(format!("cannot pickle ancf.{class}: {why}"))
    }

    /// The ValueError of a state that cannot be restored (`what`: the key or the reason).
    pub(in super::super) fn bad_state(what: &str) -> pyo3::PyErr {
        bad(what)
    }

    pub(in super::super) fn duration(d: Duration) -> Value {
        json!([d.as_secs(), d.subsec_nanos()])
    }

    pub(in super::super) fn duration_of(v: &Value, key: &str) -> PyResult<Duration> {
        let a = v
            .get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| bad(key))?;
        match (
            a.first().and_then(Value::as_u64),
            a.get(1).and_then(Value::as_u64),
        ) {
            (Some(s), Some(n)) if n < 1_000_000_000 => Ok(Duration::new(s, n as u32)),
            _ => Err(bad(key)),
        }
    }

    /// The model (its robot file) and an equilibrium of it.
    pub(super) fn solution(model: &Model, sol: &Sol) -> Value {
        let mut v = equilibrium(sol);
        v["robot"] = RobotFile::from_robot(model.robot()).to_toml_string().into();
        v
    }

    /// An equilibrium alone.
    pub(in super::super) fn equilibrium(sol: &Sol) -> Value {
        let nodes: Vec<f64> = sol
            .config
            .nodes()
            .iter()
            .flat_map(|q| [q[0], q[1], q[2], q[3]])
            .collect();
        json!({
            "nodes": bits(&nodes),
            "torques_n_m": bits(sol.load.torques_n_m()),
            "payload_kg": sol.load.payload_kg.to_bits(),
            "tip_force_n": bits(&[sol.load.tip_force_n.x, sol.load.tip_force_n.y]),
            "iterations": sol.iterations,
            "residual": sol.residual.to_bits(),
            "stable": sol.stable,
            "snap_throughs": sol.snap_throughs,
        })
    }

    pub(in super::super) fn parse(text: &str) -> PyResult<Value> {
        serde_json::from_str(text).map_err(|e| bad(&e.to_string()))
    }

    /// The model and equilibrium of [`solution`].
    pub(super) fn solution_of(v: &Value) -> PyResult<(Arc<Model>, Sol)> {
        Ok((model_of(v)?, equilibrium_of(v)?))
    }

    /// The model of the robot file under `robot`.
    pub(in super::super) fn model_of(v: &Value) -> PyResult<Arc<Model>> {
        let toml = v
            .get("robot")
            .and_then(Value::as_str)
            .ok_or_else(|| bad("robot"))?;
        let robot = robot_file::parse_robot(toml).map_err(|e| py_err(e.into()))?;
        Model::new(robot).map_err(py_err)
    }

    /// The equilibrium of [`equilibrium`].
    pub(in super::super) fn equilibrium_of(v: &Value) -> PyResult<Sol> {
        let flat = floats(v, "nodes")?;
        let nodes: Vec<Vector4<f64>> = flat
            .chunks_exact(4)
            .map(|c| Vector4::new(c[0], c[1], c[2], c[3]))
            .collect();
        let config = Config::from_nodes(&nodes).ok_or_else(|| bad("nodes"))?;
        let force = floats(v, "tip_force_n")?;
        let [fx, fy] = force[..] else {
            return Err(bad("tip_force_n"));
        };
        let load = Load::from_torques(&floats(v, "torques_n_m")?)
            .map_err(|_| bad("torques_n_m"))?
            .with_payload_kg(float(v, "payload_kg")?)
            .with_tip_force_n(fx, fy);
        let sol = Solution {
            config,
            load,
            iterations: count(v, "iterations")?,
            residual: float(v, "residual")?,
            stable: v
                .get("stable")
                .and_then(Value::as_bool)
                .ok_or_else(|| bad("stable"))?,
            snap_throughs: count(v, "snap_throughs")?,
        };
        Ok(sol)
    }

    /// A text of a restored report that is a `&'static str` in Rust (a unit): [`intern`].
    pub(in super::super) fn static_text(s: &str) -> &'static str {
        intern(s)
    }

    /// A text of the core's errors (a stage or field name) as the `&'static str` they hold:
    /// each distinct text is allocated once and kept (the core has a handful).
    fn intern(s: &str) -> &'static str {
        static SEEN: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
        let mut seen = SEEN.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(k) = seen.iter().find(|k| **k == s) {
            return k;
        }
        let k: &'static str = Box::leak(s.to_owned().into_boxed_str());
        seen.push(k);
        k
    }

    fn text<'a>(v: &'a Value, key: &str) -> PyResult<&'a str> {
        v.get(key).and_then(Value::as_str).ok_or_else(|| bad(key))
    }

    /// A solver error.
    pub(in super::super) fn solve_error(e: &ancf_core::SolveError) -> PyResult<Value> {
        use ancf_core::SolveError as E;
        Ok(match *e {
            E::TooManyNodes { nodes, capacity } => {
                json!({"kind": "too-many-nodes", "a": nodes, "b": capacity})
            }
            E::WrongTorqueCount { given, sections } => {
                json!({"kind": "wrong-torque-count", "a": given, "b": sections})
            }
            E::InvalidLoad { field, reason } => {
                json!({"kind": "invalid-load", "field": field, "reason": reason})
            }
            E::StartMismatch { given, nodes } => {
                json!({"kind": "start-mismatch", "a": given, "b": nodes})
            }
            E::Singular => json!({"kind": "singular"}),
            E::NotConverged {
                iterations,
                residual,
            } => json!({"kind": "not-converged", "a": iterations, "x": residual.to_bits()}),
            E::LimitPoint {
                load_fraction,
                stage,
            } => json!({"kind": "limit-point", "x": load_fraction.to_bits(), "stage": stage}),
            _ => return Err(bad("a solver error this version cannot save")),
        })
    }

    /// The solver error of [`solve_error`].
    pub(in super::super) fn solve_error_of(v: &Value) -> PyResult<ancf_core::SolveError> {
        use ancf_core::SolveError as E;
        let (a, b) = (|| count(v, "a"), || count(v, "b"));
        Ok(match text(v, "kind")? {
            "too-many-nodes" => E::TooManyNodes {
                nodes: a()?,
                capacity: b()?,
            },
            "wrong-torque-count" => E::WrongTorqueCount {
                given: a()?,
                sections: b()?,
            },
            "invalid-load" => E::InvalidLoad {
                field: intern(text(v, "field")?),
                reason: intern(text(v, "reason")?),
            },
            "start-mismatch" => E::StartMismatch {
                given: a()?,
                nodes: b()?,
            },
            "singular" => E::Singular,
            "not-converged" => E::NotConverged {
                iterations: a()?,
                residual: float(v, "x")?,
            },
            "limit-point" => E::LimitPoint {
                load_fraction: float(v, "x")?,
                stage: intern(text(v, "stage")?),
            },
            _ => return Err(bad("kind")),
        })
    }

    /// An inverse error.
    pub(in super::super) fn inverse_error(e: &ancf_core::InverseError) -> PyResult<Value> {
        use ancf_core::InverseError as E;
        Ok(match e {
            E::Unsupported {
                sections,
                target_dims,
            } => json!({"kind": "unsupported", "a": sections, "b": target_dims}),
            E::InvalidTarget => json!({"kind": "invalid-target"}),
            E::Solve(s) => json!({"kind": "solve", "error": solve_error(s)?}),
            E::Fold { target_fraction } => {
                json!({"kind": "fold", "x": target_fraction.to_bits()})
            }
            E::Unreachable {
                section,
                pressure_pa,
                limit_pa,
            } => json!({
                "kind": "unreachable",
                "a": section,
                "x": pressure_pa.to_bits(),
                "y": limit_pa.to_bits()
            }),
            E::NoSolution => json!({"kind": "no-solution"}),
            _ => return Err(bad("an inverse error this version cannot save")),
        })
    }

    /// The inverse error of [`inverse_error`].
    pub(in super::super) fn inverse_error_of(v: &Value) -> PyResult<ancf_core::InverseError> {
        use ancf_core::InverseError as E;
        Ok(match text(v, "kind")? {
            "unsupported" => E::Unsupported {
                sections: count(v, "a")?,
                target_dims: count(v, "b")?,
            },
            "invalid-target" => E::InvalidTarget,
            "solve" => E::Solve(solve_error_of(v.get("error").ok_or_else(|| bad("error"))?)?),
            "fold" => E::Fold {
                target_fraction: float(v, "x")?,
            },
            "unreachable" => E::Unreachable {
                section: count(v, "a")?,
                pressure_pa: float(v, "x")?,
                limit_pa: float(v, "y")?,
            },
            "no-solution" => E::NoSolution,
            _ => return Err(bad("kind")),
        })
    }

    /// A point's status.
    pub(in super::super) fn status(s: &ancf_report::PointStatus) -> PyResult<Value> {
        use ancf_report::PointStatus as P;
        Ok(match s {
            P::Ok => json!({"kind": "ok"}),
            P::BranchJump(e) => json!({"kind": "branch-jump", "error": inverse_error(e)?}),
            P::Unreachable(e) => json!({"kind": "unreachable", "error": inverse_error(e)?}),
            P::SnapThrough(n) => json!({"kind": "snap-through", "a": n}),
            P::Skipped(why) => json!({"kind": "skipped", "why": why}),
            P::Failed(e) => json!({"kind": "failed", "error": solve_error(e)?}),
        })
    }

    /// The status of [`status`].
    pub(in super::super) fn status_of(v: &Value) -> PyResult<ancf_report::PointStatus> {
        use ancf_report::PointStatus as P;
        let error = || v.get("error").ok_or_else(|| bad("error"));
        Ok(match text(v, "kind")? {
            "ok" => P::Ok,
            "branch-jump" => P::BranchJump(inverse_error_of(error()?)?),
            "unreachable" => P::Unreachable(inverse_error_of(error()?)?),
            "snap-through" => P::SnapThrough(count(v, "a")?),
            "skipped" => P::Skipped(text(v, "why")?.to_string()),
            "failed" => P::Failed(solve_error_of(error()?)?),
            _ => return Err(bad("kind")),
        })
    }
}

/// The solution of a `start=` argument, which must come from the same robot.
pub(super) fn start_solution<'a>(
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

/// The equilibrium of a forward solve. Arrays are float64; each is made on first access.
#[pyclass(name = "ForwardResult", module = "ancf", frozen)]
pub struct PyForwardResult {
    pub(super) out: Forward,
    tip: PyOnceLock<Py<PyArray1<f64>>>,
    nodes: PyOnceLock<Py<PyArray2<f64>>>,
    torques: PyOnceLock<Py<PyArray1<f64>>>,
    pressures: PyOnceLock<Py<PyArray1<f64>>>,
}

impl PyForwardResult {
    pub(super) fn new(out: Forward) -> Self {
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
            let flat = nodes_flat(&self.out.model, &self.out.solution);
            array(py, [flat.len() / 4, 4], &flat)
        })
    }

    /// Each section's end plate, m: shape (sections, 2, 2), `[[x_start, y_start],
    /// [x_end, y_end]]` per section (zero-length plates included).
    #[getter]
    fn plates_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let plates = self.out.plates_m();
        let flat: Vec<f64> = plates.iter().flatten().flatten().copied().collect();
        array(py, [plates.len(), 2, 2], &flat)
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
        self.out
            .pressures_kpa()
            .map(|p| cached(py, &self.pressures, || array(py, [p.len()], p)))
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
        to_py(py, &self.out.report())
    }

    /// The actuation Jacobian at this equilibrium.
    fn actuation_jacobian(&self, py: Python<'_>) -> PyResult<PyJacobian> {
        let out = py
            .detach(|| self.out.model.actuation_jacobian(&self.out.solution))
            .map_err(py_err)?;
        Ok(PyJacobian::new(out))
    }

    /// Pickling: the state (robot, equilibrium, pressures, payload, time), exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let mut v = state::solution(&self.out.model, &self.out.solution);
        v["pressures_kpa"] = self
            .out
            .pressures_kpa()
            .map_or(serde_json::Value::Null, state::bits);
        v["result_payload_kg"] = self.out.payload_kg.to_bits().into();
        v["solve_time"] = state::duration(self.out.solve_time);
        let f = py.get_type::<PyForwardResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        let v = state::parse(text)?;
        let (model, sol) = state::solution_of(&v)?;
        let pressures = match v.get("pressures_kpa") {
            Some(serde_json::Value::Null) | None => None,
            Some(_) => Some(state::floats(&v, "pressures_kpa")?),
        };
        Ok(PyForwardResult::new(Forward::from_parts(
            model,
            sol,
            pressures.as_deref(),
            state::float(&v, "result_payload_kg")?,
            state::duration_of(&v, "solve_time")?,
        )))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyForwardResult>().is_ok_and(|o| {
            let o = &o.get().out;
            o.model.robot() == self.out.model.robot()
                && o.solution == self.out.solution
                && o.pressures_kpa() == self.out.pressures_kpa()
                && o.payload_kg.to_bits() == self.out.payload_kg.to_bits()
        })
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
    pub(super) out: Inverse,
    pressures: PyOnceLock<Py<PyArray1<f64>>>,
    torques: PyOnceLock<Py<PyArray1<f64>>>,
    nodes: PyOnceLock<Py<PyArray2<f64>>>,
    tip: PyOnceLock<Py<PyArray1<f64>>>,
}

impl PyInverseResult {
    pub(super) fn new(out: Inverse) -> Self {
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
            let flat = nodes_flat(&self.out.model, &self.out.solution.solution);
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

    /// The report as a dict (the keys of `ancf inverse --json` on a planar robot: this
    /// result's attributes).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.report())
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

    /// Pickling: the state (robot, equilibrium, pressures, payload, time), exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let s = &self.out.solution;
        let mut v = state::solution(&self.out.model, &s.solution);
        v["pressures_pa"] = state::bits(s.pressures_pa());
        v["result_payload_kg"] = self.out.payload_kg.to_bits().into();
        v["solve_time"] = state::duration(self.out.solve_time);
        let f = py.get_type::<PyInverseResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        let v = state::parse(text)?;
        let (model, sol) = state::solution_of(&v)?;
        let pressures = state::floats(&v, "pressures_pa")?;
        Ok(PyInverseResult::new(Inverse {
            model,
            solution: ancf_core::InverseSolution::from_parts(sol, &pressures),
            payload_kg: state::float(&v, "result_payload_kg")?,
            solve_time: state::duration_of(&v, "solve_time")?,
        }))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyInverseResult>().is_ok_and(|o| {
            let o = &o.get().out;
            o.model.robot() == self.out.model.robot()
                && o.solution == self.out.solution
                && o.payload_kg.to_bits() == self.out.payload_kg.to_bits()
        })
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

/// The actuation Jacobian J_M = −K⁻¹ ∂R/∂M at an equilibrium (paper eq. 33).
#[pyclass(name = "ActuationJacobian", module = "ancf", frozen)]
pub struct PyJacobian {
    out: Jacobian,
    tip: PyOnceLock<Py<PyArray2<f64>>>,
    tip_kpa: PyOnceLock<Py<PyArray2<f64>>>,
    nodes: PyOnceLock<Py<PyArray3<f64>>>,
}

impl PyJacobian {
    pub(super) fn new(out: Jacobian) -> Self {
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

    /// Pickling: the state (sizes and the three arrays), exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let j = &self.out;
        let v = serde_json::json!({
            "sections": j.sections,
            "nodes": j.nodes,
            "tip_per_n_m": state::bits(&j.tip_per_n_m),
            "tip_per_kpa": state::bits(&j.tip_per_kpa),
            "nodes_per_n_m": state::bits(&j.nodes_per_n_m),
        });
        let f = py.get_type::<PyJacobian>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The Jacobian of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        let v = state::parse(text)?;
        let (sections, nodes) = (state::count(&v, "sections")?, state::count(&v, "nodes")?);
        let j = Jacobian {
            sections,
            nodes,
            tip_per_n_m: state::floats(&v, "tip_per_n_m")?,
            tip_per_kpa: state::floats(&v, "tip_per_kpa")?,
            nodes_per_n_m: state::floats(&v, "nodes_per_n_m")?,
        };
        if j.tip_per_n_m.len() != 3 * sections
            || j.tip_per_kpa.len() != 3 * sections
            || j.nodes_per_n_m.len() != 4 * nodes * sections
        {
            return Err(value_err(
                "cannot restore a pickled ActuationJacobian: array sizes do not match".into(),
            ));
        }
        Ok(PyJacobian::new(j))
    }

    fn __repr__(&self) -> String {
        format!(
            "<ancf.ActuationJacobian: {}>",
            ancf_report::csv::count(self.out.sections, "section")
        )
    }
}
