//! `SpatialRobot.replay`: chamber pressures per row in, the replayed tips out, through
//! `ancf_report::spatial_replay` (as `ancf replay` on a spatial robot): warm-started row
//! to row, every row checked before the first is solved.

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2};
use pyo3::prelude::*;

use ancf_report::spatial::SpatialModel;
use ancf_report::spatial_replay::{
    spatial_replay, SpatialPressureRow, SpatialReplayRowReport, SpatialReplayStatus,
    SpatialReplaySummary,
};
use ancf_report::{Error, Names};

use super::{array, py_err, to_py, value_err, PayloadArg};

/// The rows of an (m, chambers) array: a row of NaN only is skipped (as the NaN rows of
/// `SpatialRobot.track` are), a row with some NaN is refused.
fn pressure_rows(
    obj: &Bound<'_, PyAny>,
    chambers: usize,
    payload: &PayloadArg,
) -> PyResult<Vec<SpatialPressureRow>> {
    let shape_err = |detail: String| {
        value_err(format!(
            "pressures_kpa must be an (m, {chambers}) array, one pressure per chamber per row, kPa: {detail}"
        ))
    };
    if obj.cast::<pyo3::types::PyString>().is_ok() {
        return Err(shape_err("got a string".into()));
    }
    let a = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| shape_err(e.value(obj.py()).to_string()))?;
    let view = a.as_array();
    if view.ncols() != chambers || view.nrows() == 0 {
        return Err(shape_err(format!("got shape {:?}", view.shape())));
    }
    let payloads: Vec<Option<f64>> = match payload {
        PayloadArg::All(_) => vec![None; view.nrows()],
        PayloadArg::PerPoint(v) if v.len() == view.nrows() => v.iter().map(|m| Some(*m)).collect(),
        PayloadArg::PerPoint(v) => {
            return Err(value_err(format!(
                "payload_kg has {} values for {} rows (give one mass, or one per row)",
                v.len(),
                view.nrows()
            )))
        }
    };
    let mut rows = Vec::with_capacity(view.nrows());
    for (i, (r, m)) in view.rows().into_iter().zip(payloads).enumerate() {
        let p: Vec<f64> = r.iter().copied().collect();
        let nan = p.iter().filter(|v| v.is_nan()).count();
        let pressures_kpa = match nan {
            0 => Some(p),
            n if n == chambers => None,
            _ => {
                return Err(value_err(format!(
                    "pressures_kpa: row {i} has NaN for some chambers only (give every chamber's pressure, or NaN for all to skip the row)"
                )))
            }
        };
        if let Some(m) = m {
            ancf_report::input::check_payload(m, Names::Keys)
                .map_err(|e| py_err(e.context(&format!("row {i}"))))?;
        }
        rows.push(SpatialPressureRow {
            line: 0,
            t_s: None,
            pressures_kpa,
            payload_kg: m,
            reference_m: None,
            status: None,
        });
    }
    Ok(rows)
}

/// Runs `SpatialRobot.replay`.
pub(super) fn replay(
    py: Python<'_>,
    model: &SpatialModel,
    pressures_kpa: &Bound<'_, PyAny>,
    payload_kg: PayloadArg,
) -> PyResult<PySpatialReplayResult> {
    let chambers = model.spec.chamber_limits_kpa().len();
    let rows = pressure_rows(pressures_kpa, chambers, &payload_kg)?;
    let default = match payload_kg {
        PayloadArg::All(m) => m,
        PayloadArg::PerPoint(_) => 0.0,
    };
    let (points, summary) = py
        .detach(|| {
            let mut points = Vec::with_capacity(rows.len());
            let summary = spatial_replay::<Error>(model, &rows, default, Names::Keys, |r| {
                points.push((r.report(), matches!(r.status, SpatialReplayStatus::Ok)));
                Ok(())
            })?;
            Ok::<_, Error>((points, summary))
        })
        .map_err(py_err)?;
    Ok(PySpatialReplayResult { points, summary })
}

/// The answer of `SpatialRobot.replay`: per-row arrays (NaN rows where nothing was solved).
#[pyclass(name = "SpatialReplayResult", module = "ancf", frozen)]
pub struct PySpatialReplayResult {
    /// Each row's report and whether it is ok.
    points: Vec<(SpatialReplayRowReport, bool)>,
    summary: SpatialReplaySummary,
}

impl PySpatialReplayResult {
    fn flat<const W: usize>(
        &self,
        f: impl Fn(&SpatialReplayRowReport) -> Option<[f64; W]>,
    ) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.points.len() * W);
        for (r, _) in &self.points {
            v.extend(f(r).unwrap_or([f64::NAN; W]));
        }
        v
    }
}

#[pymethods]
impl PySpatialReplayResult {
    /// Replayed tip per row, m, shape (m, 3); NaN rows where skipped or failed.
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.flat(|r| r.tip_m);
        array(py, [self.points.len(), 3], &v)
    }

    /// Replayed tip orientation per row, unit quaternion (w, x, y, z), shape (m, 4).
    #[getter]
    fn tip_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.flat(|r| r.tip_quaternion);
        array(py, [self.points.len(), 4], &v)
    }

    /// Whether each row's equilibrium is stable (the full spatial tangent), shape (m,);
    /// False where nothing was solved.
    #[getter]
    fn stable<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self
            .points
            .iter()
            .map(|(r, _)| r.stable.unwrap_or(false))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Status per row: "ok", "unstable: …", "skipped: …" or "failed: …".
    #[getter]
    fn status(&self) -> Vec<String> {
        self.points.iter().map(|(r, _)| r.status.clone()).collect()
    }

    /// Whether each row was solved onto a stable equilibrium, shape (m,).
    #[getter]
    fn ok<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.points.iter().map(|(_, ok)| *ok).collect())
    }

    /// Rows solved onto an unstable equilibrium.
    #[getter]
    fn unstable(&self) -> usize {
        self.summary.unstable
    }

    /// The report as a dict: `points` (rows) and `summary`, the keys of `ancf replay
    /// --json` on a spatial robot.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            points: Vec<&'a SpatialReplayRowReport>,
            summary: &'a SpatialReplaySummary,
        }
        to_py(
            py,
            &Out {
                points: self.points.iter().map(|(r, _)| r).collect(),
                summary: &self.summary,
            },
        )
    }

    fn __len__(&self) -> usize {
        self.points.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "SpatialReplayResult({} rows, {} solved, {} unstable, {} skipped, {} failed)",
            self.summary.rows,
            self.summary.solved,
            self.summary.unstable,
            self.summary.skipped,
            self.summary.failed
        )
    }
}
