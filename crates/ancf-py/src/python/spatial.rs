//! `ancf.SpatialRobot`: a spatial robot file's robot (`dimensions = 3`) and its forward
//! solve; what `Robot.from_toml` returns for such a file.

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use ancf_report::spatial::{SpatialForward, SpatialForwardRequest, SpatialModel};
use ancf_report::Names;
use ancf_robot_file::spatial::parse_spatial_robot;

use super::{array, floats, py_err, to_py, PayloadKg};

/// A spatial multi-section robot (sections with three or more chambers bending in 3-D and
/// twisting), validated. `Robot.from_toml` / `Robot.from_toml_str` return one for a robot
/// file with `dimensions = 3`. Units are in the names: m, kg, kPa. Immutable.
#[pyclass(name = "SpatialRobot", module = "ancf", frozen)]
pub struct PySpatialRobot {
    model: SpatialModel,
}

impl PySpatialRobot {
    /// The robot of a spatial file.
    pub(super) fn load(py: Python<'_>, path: &Path) -> PyResult<Self> {
        let model = py.detach(|| SpatialModel::load(path)).map_err(py_err)?;
        Ok(PySpatialRobot { model })
    }

    /// The robot of a spatial file's text.
    pub(super) fn parse(text: &str) -> PyResult<Self> {
        let spec = parse_spatial_robot(text).map_err(|e| py_err(e.into()))?;
        Ok(PySpatialRobot {
            model: SpatialModel {
                spec,
                label: "robot file".into(),
            },
        })
    }
}

#[pymethods]
impl PySpatialRobot {
    /// Reads a spatial robot file (`dimensions = 3`). Raises ValueError for a bad file,
    /// OSError if it cannot be read.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        PySpatialRobot::load(py, &path)
    }

    /// Always 3.
    #[getter]
    fn dimensions(&self) -> u32 {
        3
    }

    /// Number of sections.
    #[getter]
    fn sections(&self) -> usize {
        self.model.spec.robot.sections().len()
    }

    /// Chambers over all sections (the length of `pressures_kpa`).
    #[getter]
    fn chambers(&self) -> usize {
        self.model.spec.robot.chamber_count()
    }

    /// Total length from the clamp to the tip, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.model.spec.robot.length_m()
    }

    /// Pressure limit of each chamber, kPa, shape (chambers,).
    #[getter]
    fn max_pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.model.spec.chamber_limits_kpa();
        array(py, [v.len()], &v)
    }

    /// Forward statics: the equilibrium under one pressure per chamber, section by section
    /// (kPa, each ≥ 0 and at most its section's limit), with `payload_kg` at the tip.
    /// Raises ValueError for bad input and ConvergenceError if no equilibrium is found.
    #[pyo3(
        signature = (pressures_kpa, payload_kg=PayloadKg(0.0)),
        text_signature = "($self, pressures_kpa, payload_kg=0.0)"
    )]
    fn forward(
        &self,
        py: Python<'_>,
        pressures_kpa: &Bound<'_, PyAny>,
        payload_kg: PayloadKg,
    ) -> PyResult<PySpatialForwardResult> {
        let p = floats(pressures_kpa, "pressures_kpa")?;
        let req = SpatialForwardRequest {
            pressures_kpa: &p,
            payload_kg: payload_kg.0,
            names: Names::Keys,
        };
        let out = py.detach(|| self.model.forward(&req)).map_err(py_err)?;
        Ok(PySpatialForwardResult { out })
    }

    fn __repr__(&self) -> String {
        format!(
            "SpatialRobot({} sections, {} chambers, {:.4} m)",
            self.sections(),
            self.chambers(),
            self.length_m()
        )
    }
}

/// The equilibrium of a spatial forward solve (float64 arrays).
#[pyclass(name = "SpatialForwardResult", module = "ancf", frozen)]
pub struct PySpatialForwardResult {
    out: SpatialForward,
}

#[pymethods]
impl PySpatialForwardResult {
    /// Tip position (x, y, z), m, shape (3,).
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [3], &self.out.tip_m())
    }

    /// Tip orientation as a unit quaternion (w, x, y, z), w ≥ 0, shape (4,).
    #[getter]
    fn tip_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [4], &self.out.report().tip_quaternion)
    }

    /// Tip rotation matrix, shape (3, 3); its columns are d₁, d₂, d₃ (the tangent).
    #[getter]
    fn tip_rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let r = self.out.report().tip_rotation;
        let flat: Vec<f64> = r.iter().flatten().copied().collect();
        array(py, [3, 3], &flat)
    }

    /// Backbone points (x, y, z), m, from the clamp to the tip, shape (n, 3).
    #[getter]
    fn backbone_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let b = self.out.backbone_m();
        let flat: Vec<f64> = b.iter().flatten().copied().collect();
        array(py, [b.len(), 3], &flat)
    }

    /// The pressures given, kPa, shape (chambers,).
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [self.out.pressures_kpa.len()], &self.out.pressures_kpa)
    }

    /// Payload at the tip, kg.
    #[getter]
    fn payload_kg(&self) -> f64 {
        self.out.payload_kg
    }

    /// Whether the full spatial tangent is positive definite.
    #[getter]
    fn stable(&self) -> bool {
        self.out.solution.stable
    }

    /// Unstable modes (negative pivots of the tangent).
    #[getter]
    fn negative_pivots(&self) -> usize {
        self.out.solution.negative_pivots
    }

    /// Newton iterations, all load steps.
    #[getter]
    fn iterations(&self) -> usize {
        self.out.solution.iterations
    }

    /// Largest generalised force left, N·m.
    #[getter]
    fn residual_n_m(&self) -> f64 {
        self.out.solution.residual_n_m
    }

    /// The report as a dict (the keys of `ancf forward --json` on a spatial robot).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.report())
    }

    fn __repr__(&self) -> String {
        let t = self.out.tip_m();
        format!(
            "SpatialForwardResult(tip_m=[{:.6}, {:.6}, {:.6}], stable={})",
            t[0],
            t[1],
            t[2],
            if self.out.solution.stable {
                "True"
            } else {
                "False"
            },
        )
    }
}
