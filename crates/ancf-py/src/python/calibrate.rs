//! `ancf.calibrate` (fit the model to measured static poses, as `ancf calibrate`) and its
//! `CalibrationResult`: the JSON report's fields as attributes, `to_dict()`, and the fitted
//! robot as `.robot`.

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use ancf_report::calibrate::data::{
    parse_marker_offsets, read_marker_offsets, MarkerOffset, MarkerOffsets,
};
use ancf_report::calibrate::{calibrate as run_calibrate, CalibrateRequest, Calibration, Loss};
use ancf_report::csv::{Row, Table};
use ancf_report::Model;
use ancf_robot_file::RobotFile;

use super::robot::PyRobot;
use super::{array, floats, py_err, to_py, value_err};

/// The result of `ancf.calibrate`: every field of `ancf calibrate --json` as an attribute
/// (`parameters`, `frame`, `correlation`, `condition_number`, `warnings`, `residuals`,
/// `holdout`, `left_out`, …; `to_dict()` is the JSON), and the fitted robot as `robot`
/// (the start robot's description is `robot_label`).
#[pyclass(name = "CalibrationResult", module = "ancf", frozen)]
pub struct PyCalibrationResult {
    out: Calibration,
    value: serde_json::Value,
}

impl PyCalibrationResult {
    fn field<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.value[key])
    }
}

#[pymethods]
impl PyCalibrationResult {
    /// The fitted robot (the start robot with the fitted parameters; the frame is not part
    /// of it).
    #[getter]
    fn robot(&self) -> PyResult<PyRobot> {
        Ok(PyRobot {
            model: Model::new(self.out.robot).map_err(py_err)?,
        })
    }

    /// Where the start robot came from.
    #[getter]
    fn robot_label(&self) -> String {
        self.out.report.robot.clone()
    }

    /// The data's label (a path, or "data" for a dict).
    #[getter]
    fn data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "data")
    }

    /// The parameter groups fitted.
    #[getter]
    fn fit<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "fit")
    }

    /// "l2" or "huber".
    #[getter]
    fn loss<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "loss")
    }

    /// Rows of the data.
    #[getter]
    fn rows(&self) -> usize {
        self.out.report.rows
    }

    /// Poses fitted (not held out, not left out).
    #[getter]
    fn fitted_poses(&self) -> usize {
        self.out.report.fitted_poses
    }

    /// One dict per parameter: name (robot-file path, e.g. "section1.ei_n_m2", or
    /// "frame.x_m"), unit, start, value, std_error and ci95 ([low, high]; None where the
    /// data do not determine it; for a parameter fitted as a logarithm the log-space
    /// interval mapped back, so asymmetric), in the parameter's unit.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "parameters")
    }

    /// The mocap frame: {"x_m", "y_m", "angle_deg"} (zero unless "frame" is fitted).
    #[getter]
    fn frame<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "frame")
    }

    /// The correlation matrix of the parameters, shape (p, p) (NaN where undetermined).
    #[getter]
    fn correlation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = &self.out.report.correlation;
        let flat: Vec<f64> = c.iter().flatten().copied().collect();
        array(py, [c.len(), c.len()], &flat)
    }

    /// Condition number of the correlation matrix.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.out.report.condition_number
    }

    /// Residual standard deviation per coordinate, m.
    #[getter]
    fn residual_std_m(&self) -> f64 {
        self.out.report.residual_std_m
    }

    /// Degrees of freedom of the fit.
    #[getter]
    fn dof(&self) -> usize {
        self.out.report.dof
    }

    /// Plain-words warnings (parameters the data cannot tell apart, unused columns).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.out.report.warnings.clone()
    }

    /// Residuals of the fitted poses with the start parameters (as `residuals`).
    #[getter]
    fn start_residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "start_residuals")
    }

    /// Residuals of the fitted poses: {"poses", "rms_m", "max_m", "markers": [{"marker",
    /// "count", "rms_m", "max_m", "worst": [{"line", "residual_m"}]}]}.
    #[getter]
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "residuals")
    }

    /// The held-out poses ({"lines", "fitted", "start"}), or None without `holdout`.
    #[getter]
    fn holdout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "holdout")
    }

    /// Poses left out: [{"line", "reason"}].
    #[getter]
    fn left_out<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "left_out")
    }

    /// Columns of the data not used.
    #[getter]
    fn unused_columns(&self) -> Vec<String> {
        self.out.report.unused_columns.clone()
    }

    /// How the solver went: {"iterations", "accepted", "failed_steps", "converged", …}.
    #[getter]
    fn solver<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "solver")
    }

    /// The fitted robot as a robot file (TOML, keys at their defaults left out), as
    /// `ancf calibrate --robot-out` writes it without its header.
    fn robot_toml(&self) -> String {
        RobotFile::from_robot(&self.out.robot).to_toml_string()
    }

    /// The keys and values of `ancf calibrate --json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.report)
    }

    fn __repr__(&self) -> String {
        let r = &self.out.report;
        format!(
            "<ancf.CalibrationResult: {} parameters, {} poses fitted, RMS {:.3} mm (start {:.3} mm)>",
            r.parameters.len(),
            r.fitted_poses,
            r.residuals.rms_m * 1e3,
            r.start_residuals.rms_m * 1e3
        )
    }
}

/// A dict of equal-length columns as the CSV table it stands for: rows numbered as the
/// lines of that file (header on line 1), NaN and None as empty cells (lost markers).
fn dict_table(d: &Bound<'_, PyDict>) -> PyResult<Table> {
    let mut columns = Vec::new();
    let mut values: Vec<Vec<Option<f64>>> = Vec::new();
    for (k, v) in d.iter() {
        let name: String = k
            .extract()
            .map_err(|_| value_err("data: column names must be strings".into()))?;
        let col: Vec<Option<f64>> = if let Ok(items) = v.extract::<Vec<Option<f64>>>() {
            items
        } else {
            floats(&v, &format!("data[{name:?}]"))?
                .into_iter()
                .map(Some)
                .collect()
        };
        columns.push(name);
        values.push(col);
    }
    let n = values.first().map_or(0, Vec::len);
    if let Some((k, c)) = columns.iter().zip(&values).find(|(_, c)| c.len() != n) {
        return Err(value_err(format!(
            "data: column {k:?} has {} values, {:?} has {n}",
            c.len(),
            columns[0]
        )));
    }
    let rows = (0..n)
        .map(|i| Row {
            line: i + 2,
            fields: values
                .iter()
                .map(|c| match c[i] {
                    Some(v) if !v.is_nan() => format!("{v:?}"),
                    _ => String::new(),
                })
                .collect(),
        })
        .collect();
    Ok(Table {
        label: "data".into(),
        header_line: 1,
        columns,
        rows,
        first_comment: None,
    })
}

fn marker_offsets(markers: Option<&Bound<'_, PyAny>>) -> PyResult<MarkerOffsets> {
    let Some(m) = markers.filter(|m| !m.is_none()) else {
        return Ok(MarkerOffsets::new());
    };
    if let Ok(d) = m.cast::<PyDict>() {
        let mut out = MarkerOffsets::new();
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| value_err("markers: marker names must be strings".into()))?;
            let get = |key: &str| -> PyResult<f64> {
                match v.get_item(key) {
                    Ok(x) if !x.is_none() => x.extract::<f64>().map_err(|_| {
                        value_err(format!("markers[{name:?}][{key:?}] must be a number, m"))
                    }),
                    _ => Ok(0.0),
                }
            };
            out.insert(
                name.clone(),
                MarkerOffset {
                    tangent_m: get("tangent_m")?,
                    normal_m: get("normal_m")?,
                },
            );
        }
        // The same checks as a markers file.
        let text: String = out
            .iter()
            .map(|(k, o)| {
                format!(
                    "[{k}]\ntangent_m = {:?}\nnormal_m = {:?}\n",
                    o.tangent_m, o.normal_m
                )
            })
            .collect();
        return parse_marker_offsets(&text, "markers").map_err(py_err);
    }
    let path: std::path::PathBuf = m
        .extract()
        .map_err(|_| value_err("markers must be a dict {marker: {tangent_m, normal_m}} or a path to a markers TOML file".into()))?;
    read_marker_offsets(&path).map_err(py_err)
}

/// Fits the model's parameters to measured static poses (motion capture), as
/// `ancf calibrate`. `data` is a CSV path or a dict of equal-length columns with the CSV's
/// names (`p1_kpa`.., `payload_kg`, `base_angle_deg`, `tip_x_m`, `tip_y_m`, `s1_x_m`, …;
/// NaN or None is a lost marker). `fit` lists parameter groups ("ei", "chambers",
/// "density", "base-angle", "frame", "plates", "chamber-curves", "ei-pressure"; or one
/// comma-separated string). `markers` gives
/// marker offsets, m ({"tip": {"tangent_m": 0.0, "normal_m": 0.012}} or a TOML path),
/// `holdout` a fraction of rows kept out of the fit (chosen by `seed`), `loss` "l2" or
/// "huber". Raises ValueError for bad data (the message names the line), ConvergenceError
/// when no fit can be run.
#[pyfunction]
#[pyo3(
    signature = (robot, data, fit, *, markers=None, holdout=None, seed=1, loss="l2", units_checked=false, threads=None),
    text_signature = "(robot, data, fit, *, markers=None, holdout=None, seed=1, loss='l2', units_checked=False, threads=None)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn calibrate(
    py: Python<'_>,
    robot: &PyRobot,
    data: &Bound<'_, PyAny>,
    fit: &Bound<'_, PyAny>,
    markers: Option<&Bound<'_, PyAny>>,
    holdout: Option<f64>,
    seed: u64,
    loss: &str,
    units_checked: bool,
    threads: Option<usize>,
) -> PyResult<PyCalibrationResult> {
    let table = if let Ok(d) = data.cast::<PyDict>() {
        dict_table(d)?
    } else {
        let path: std::path::PathBuf = data.extract().map_err(|_| {
            value_err("data must be a path to a poses CSV or a dict of columns".into())
        })?;
        Table::read_expecting(&path, "p1_kpa,p2_kpa,payload_kg,tip_x_m,tip_y_m").map_err(py_err)?
    };
    let fit: Vec<String> = if let Ok(s) = fit.cast::<PyString>() {
        s.to_str()?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect()
    } else {
        fit.extract().map_err(|_| {
            value_err("fit must be a list of parameter groups, e.g. [\"ei\", \"chambers\"]".into())
        })?
    };
    let loss = match loss {
        "l2" => Loss::L2,
        "huber" => Loss::Huber,
        other => {
            return Err(value_err(format!(
                "loss must be \"l2\" or \"huber\", not {other:?}"
            )))
        }
    };
    if threads == Some(0) {
        return Err(value_err("threads must be at least 1".into()));
    }
    let mut request = CalibrateRequest::new(*robot.model.robot(), "Robot", &table, &[]);
    request.fit = fit;
    request.markers = marker_offsets(markers)?;
    request.holdout = holdout;
    request.seed = seed;
    request.loss = loss;
    request.units_checked = units_checked;
    request.threads = threads;
    let out = py.detach(|| run_calibrate(&request)).map_err(py_err)?;
    let value = serde_json::to_value(&out.report)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(PyCalibrationResult { out, value })
}
