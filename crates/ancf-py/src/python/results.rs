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

    fn __repr__(&self) -> String {
        format!(
            "<ancf.ActuationJacobian: {}>",
            ancf_report::csv::count(self.out.sections, "section")
        )
    }
}
