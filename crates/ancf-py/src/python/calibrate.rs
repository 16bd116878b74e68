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

use super::results::state;
use super::robot::PyRobot;
use super::{array, floats, py_err, to_py, value_err, Holdout, Seed, Threads};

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

    /// Pickling: the fitted robot (its robot file, exact), the frame, the predictions and
    /// the whole report, every float as its bit pattern.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = py
            .get_type::<PyCalibrationResult>()
            .getattr("_from_state")?;
        Ok((f, (pickle::calibration(&self.out).to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        let out = pickle::calibration_of(&state::parse(text)?)?;
        let value = serde_json::to_value(&out.report)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(PyCalibrationResult { out, value })
    }

    /// Equal when the fitted robot, frame, predictions and report are, bit for bit (the
    /// report's wall time aside).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        let key = |c: &Calibration| {
            let mut v = pickle::calibration(c);
            v["report"]["solver"]["time_ms"] = serde_json::Value::Null;
            v
        };
        other
            .cast::<PyCalibrationResult>()
            .is_ok_and(|o| key(&o.get().out) == key(&self.out))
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
    signature = (robot, data, fit, *, markers=None, holdout=None, seed=Seed(1), loss="l2", units_checked=false, threads=None),
    text_signature = "(robot, data, fit, *, markers=None, holdout=None, seed=1, loss='l2', units_checked=False, threads=None)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn calibrate(
    py: Python<'_>,
    robot: &PyRobot,
    data: &Bound<'_, PyAny>,
    fit: &Bound<'_, PyAny>,
    markers: Option<&Bound<'_, PyAny>>,
    holdout: Option<Holdout>,
    seed: Seed,
    loss: &str,
    units_checked: bool,
    threads: Option<Threads>,
) -> PyResult<PyCalibrationResult> {
    let holdout = holdout.map(|h| h.0);
    let seed = u64::try_from(seed.0)
        .map_err(|_| value_err(format!("seed must be in 0..=2^64 - 1 (got {})", seed.0)))?;
    let threads = match threads {
        None => None,
        Some(Threads(n)) if n >= 1 => Some(usize::try_from(n).unwrap_or(usize::MAX)),
        Some(Threads(n)) => return Err(value_err(format!("threads must be at least 1 (got {n})"))),
    };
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

/// The pickled state of a calibration: JSON with every float as its bit pattern.
mod pickle {
    use ancf_report::calibrate::params::Frame;
    use ancf_report::calibrate::report::{
        CalibrationReport, HoldoutReport, LeftOut, MarkerResiduals, ParameterReport, Residuals,
        SolverReport, WorstRow,
    };
    use ancf_report::calibrate::{Calibration, Loss, PosePrediction};
    use ancf_robot_file::{self as robot_file, RobotFile};
    use pyo3::PyResult;
    use serde_json::{json, Value};

    use super::super::py_err;
    use super::state::{
        bad_state, bits, count, flag, float, floats, opt_bits, opt_float, static_text, string,
    };

    /// A pose's observation: marker index, measured, predicted (m).
    type Observation = (usize, [f64; 2], [f64; 2]);

    fn list<'a>(v: &'a Value, key: &str) -> PyResult<&'a Vec<Value>> {
        v.get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| bad_state(key))
    }

    fn counts(v: &Value, key: &str) -> PyResult<Vec<usize>> {
        list(v, key)?
            .iter()
            .map(|x| {
                x.as_u64()
                    .and_then(|n| usize::try_from(n).ok())
                    .ok_or_else(|| bad_state(key))
            })
            .collect()
    }

    fn strings(v: &Value, key: &str) -> PyResult<Vec<String>> {
        list(v, key)?
            .iter()
            .map(|x| x.as_str().map(str::to_owned).ok_or_else(|| bad_state(key)))
            .collect()
    }

    fn pair(v: &Value, key: &str) -> PyResult<[f64; 2]> {
        match floats(v, key)?[..] {
            [a, b] => Ok([a, b]),
            _ => Err(bad_state(key)),
        }
    }

    fn frame(f: &Frame) -> Value {
        bits(&[f.x_m, f.y_m, f.angle_deg])
    }

    fn frame_of(v: &Value, key: &str) -> PyResult<Frame> {
        match floats(v, key)?[..] {
            [x_m, y_m, angle_deg] => Ok(Frame {
                x_m,
                y_m,
                angle_deg,
            }),
            _ => Err(bad_state(key)),
        }
    }

    fn residuals(r: &Residuals) -> Value {
        let markers: Vec<Value> = r
            .markers
            .iter()
            .map(|m| {
                json!({
                    "marker": m.marker,
                    "count": m.count,
                    "rms_m": m.rms_m.to_bits(),
                    "max_m": m.max_m.to_bits(),
                    "worst_lines": m.worst.iter().map(|w| w.line).collect::<Vec<_>>(),
                    "worst_m": bits(&m.worst.iter().map(|w| w.residual_m).collect::<Vec<_>>()),
                })
            })
            .collect();
        json!({
            "poses": r.poses,
            "rms_m": r.rms_m.to_bits(),
            "max_m": r.max_m.to_bits(),
            "markers": markers,
        })
    }

    fn residuals_of(v: &Value, key: &str) -> PyResult<Residuals> {
        let v = v.get(key).ok_or_else(|| bad_state(key))?;
        let markers = list(v, "markers")?
            .iter()
            .map(|m| {
                let lines = counts(m, "worst_lines")?;
                let worst = floats(m, "worst_m")?;
                if lines.len() != worst.len() {
                    return Err(bad_state("worst"));
                }
                Ok(MarkerResiduals {
                    marker: string(m, "marker")?,
                    count: count(m, "count")?,
                    rms_m: float(m, "rms_m")?,
                    max_m: float(m, "max_m")?,
                    worst: lines
                        .into_iter()
                        .zip(worst)
                        .map(|(line, residual_m)| WorstRow { line, residual_m })
                        .collect(),
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Residuals {
            poses: count(v, "poses")?,
            rms_m: float(v, "rms_m")?,
            max_m: float(v, "max_m")?,
            markers,
        })
    }

    fn report(r: &CalibrationReport) -> Value {
        let parameters: Vec<Value> = r
            .parameters
            .iter()
            .map(|p| {
                json!({
                    "name": p.name,
                    "unit": p.unit,
                    "start": p.start.to_bits(),
                    "value": p.value.to_bits(),
                    "std_error": opt_bits(p.std_error),
                    "ci95": p.ci95.map_or(Value::Null, |c| bits(&c)),
                })
            })
            .collect();
        let s = &r.solver;
        json!({
            "data": r.data,
            "robot": r.robot,
            "fit": r.fit,
            "loss": matches!(r.loss, Loss::Huber),
            "rows": r.rows,
            "fitted_poses": r.fitted_poses,
            "parameters": parameters,
            "frame": frame(&r.frame),
            "correlation": r.correlation.iter().map(|row| bits(row)).collect::<Vec<_>>(),
            "condition_number": r.condition_number.to_bits(),
            "residual_std_m": r.residual_std_m.to_bits(),
            "dof": r.dof,
            "warnings": r.warnings,
            "start_residuals": residuals(&r.start_residuals),
            "residuals": residuals(&r.residuals),
            "holdout": r.holdout.as_ref().map_or(Value::Null, |h| json!({
                "lines": h.lines,
                "fitted": residuals(&h.fitted),
                "start": residuals(&h.start),
            })),
            "left_out_lines": r.left_out.iter().map(|l| l.line).collect::<Vec<_>>(),
            "left_out_reasons": r.left_out.iter().map(|l| l.reason.as_str()).collect::<Vec<_>>(),
            "unused_columns": r.unused_columns,
            "solver": {
                "iterations": s.iterations,
                "accepted": s.accepted,
                "failed_steps": s.failed_steps,
                "converged": s.converged,
                "cost_start_m2": s.cost_start_m2.to_bits(),
                "cost_m2": s.cost_m2.to_bits(),
                "huber_delta_m": opt_bits(s.huber_delta_m),
                "threads": s.threads,
                "time_ms": s.time_ms.to_bits(),
            },
        })
    }

    fn report_of(v: &Value) -> PyResult<CalibrationReport> {
        let parameters = list(v, "parameters")?
            .iter()
            .map(|p| {
                Ok(ParameterReport {
                    name: string(p, "name")?,
                    unit: static_text(&string(p, "unit")?),
                    start: float(p, "start")?,
                    value: float(p, "value")?,
                    std_error: opt_float(p, "std_error")?,
                    ci95: match p.get("ci95") {
                        Some(Value::Null) => None,
                        _ => Some(pair(p, "ci95")?),
                    },
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let correlation = list(v, "correlation")?
            .iter()
            .map(|row| floats(&json!({ "row": row }), "row"))
            .collect::<PyResult<Vec<_>>>()?;
        let holdout = match v.get("holdout") {
            Some(Value::Null) => None,
            Some(h) => Some(HoldoutReport {
                lines: counts(h, "lines")?,
                fitted: residuals_of(h, "fitted")?,
                start: residuals_of(h, "start")?,
            }),
            None => return Err(bad_state("holdout")),
        };
        let lines = counts(v, "left_out_lines")?;
        let reasons = strings(v, "left_out_reasons")?;
        if lines.len() != reasons.len() {
            return Err(bad_state("left_out"));
        }
        let s = v.get("solver").ok_or_else(|| bad_state("solver"))?;
        Ok(CalibrationReport {
            data: string(v, "data")?,
            robot: string(v, "robot")?,
            fit: strings(v, "fit")?,
            loss: if flag(v, "loss")? {
                Loss::Huber
            } else {
                Loss::L2
            },
            rows: count(v, "rows")?,
            fitted_poses: count(v, "fitted_poses")?,
            parameters,
            frame: frame_of(v, "frame")?,
            correlation,
            condition_number: float(v, "condition_number")?,
            residual_std_m: float(v, "residual_std_m")?,
            dof: count(v, "dof")?,
            warnings: strings(v, "warnings")?,
            start_residuals: residuals_of(v, "start_residuals")?,
            residuals: residuals_of(v, "residuals")?,
            holdout,
            left_out: lines
                .into_iter()
                .zip(reasons)
                .map(|(line, reason)| LeftOut { line, reason })
                .collect(),
            unused_columns: strings(v, "unused_columns")?,
            solver: SolverReport {
                iterations: count(s, "iterations")?,
                accepted: count(s, "accepted")?,
                failed_steps: count(s, "failed_steps")?,
                converged: flag(s, "converged")?,
                cost_start_m2: float(s, "cost_start_m2")?,
                cost_m2: float(s, "cost_m2")?,
                huber_delta_m: opt_float(s, "huber_delta_m")?,
                threads: count(s, "threads")?,
                time_ms: float(s, "time_ms")?,
            },
        })
    }

    /// The state of a calibration.
    pub(super) fn calibration(c: &Calibration) -> Value {
        let poses: Vec<Value> = c
            .poses
            .iter()
            .map(|p| {
                let flat = |f: fn(&Observation) -> [f64; 2]| {
                    bits(&p.markers.iter().flat_map(f).collect::<Vec<_>>())
                };
                json!({
                    "line": p.line,
                    "held_out": p.held_out,
                    "markers": p.markers.iter().map(|m| m.0).collect::<Vec<_>>(),
                    "measured": flat(|m| m.1),
                    "predicted": flat(|m| m.2),
                    "backbone_m": bits(&p.backbone_m.iter().flatten().copied().collect::<Vec<_>>()),
                })
            })
            .collect();
        json!({
            "robot": RobotFile::from_robot(&c.robot).to_toml_string(),
            "frame": frame(&c.frame),
            "poses": poses,
            "report": report(&c.report),
        })
    }

    /// The calibration of [`calibration`].
    pub(super) fn calibration_of(v: &Value) -> PyResult<Calibration> {
        let toml = string(v, "robot")?;
        let robot = robot_file::parse_robot(&toml).map_err(|e| py_err(e.into()))?;
        let pairs = |p: &Value, key: &str| -> PyResult<Vec<[f64; 2]>> {
            let f = floats(p, key)?;
            if f.len() % 2 != 0 {
                return Err(bad_state(key));
            }
            Ok(f.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
        };
        let poses = list(v, "poses")?
            .iter()
            .map(|p| {
                let markers = counts(p, "markers")?;
                let measured = pairs(p, "measured")?;
                let predicted = pairs(p, "predicted")?;
                if markers.len() != measured.len() || markers.len() != predicted.len() {
                    return Err(bad_state("markers"));
                }
                Ok(PosePrediction {
                    line: count(p, "line")?,
                    held_out: flag(p, "held_out")?,
                    markers: markers
                        .into_iter()
                        .zip(measured.into_iter().zip(predicted))
                        .map(|(m, (a, b))| (m, a, b))
                        .collect(),
                    backbone_m: pairs(p, "backbone_m")?,
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Calibration {
            report: report_of(v.get("report").ok_or_else(|| bad_state("report"))?)?,
            robot,
            frame: frame_of(v, "frame")?,
            poses,
        })
    }
}
