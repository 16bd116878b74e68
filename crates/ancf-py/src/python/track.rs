//! `ancf.TrackResult` and `ancf.Tracker`: trajectories tracked in batches, as arrays.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use ancf_report::inverse::Inverse;
use ancf_report::model::InvSol;
use ancf_report::track::{Payloads, TrackBatch, TrackBatchOut, TrackRow, TrackTally};
use ancf_report::tracker::TrackStep;
use ancf_report::{Model, PointStatus, Tracker};

use super::results::{state, PyInverseResult};
use super::robot::PyRobot;
use super::{array, cached, opt_floats, points, py_err, PayloadArg};

/// The arguments of a batch, copied out of Python before the GIL is released.
pub(super) struct TrackArgs {
    targets: Vec<[f64; 2]>,
    angles: Option<Vec<f64>>,
    payload: PayloadArg,
}

impl TrackArgs {
    pub(super) fn new(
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

    pub(super) fn batch(&self) -> TrackBatch<'_> {
        TrackBatch {
            targets_m: &self.targets,
            target_angles_rad: self.angles.as_deref(),
            payloads: match &self.payload {
                PayloadArg::All(p) => Payloads::All(*p),
                PayloadArg::PerPoint(v) => Payloads::PerPoint(v),
            },
        }
    }
}

/// A tracked trajectory: per-point pressures, torques, tips and status, as arrays.
#[pyclass(name = "TrackResult", module = "ancf", frozen)]
pub struct PyTrackResult {
    out: TrackBatchOut,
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
    pub(super) fn new(out: TrackBatchOut) -> Self {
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

    /// `f` of each point's solution, `width` values per point (NaN where unreachable).
    fn rows(&self, f: impl Fn(&InvSol) -> Vec<f64>, width: usize) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.len() * width);
        for r in &self.out.rows {
            match &r.step.solution {
                Some(s) => v.extend(f(s)),
                None => v.extend(std::iter::repeat_n(f64::NAN, width)),
            }
        }
        v
    }

    fn len(&self) -> usize {
        self.out.rows.len()
    }

    /// `f` of each row.
    fn column<T>(&self, f: impl Fn(&TrackRow) -> T) -> Vec<T> {
        self.out.rows.iter().map(f).collect()
    }

    /// Time of a point's solve, an atlas build included where it needed one.
    fn point_time(r: &TrackRow) -> Duration {
        r.step.solve_time + r.step.atlas_time
    }
}

#[pymethods]
impl PyTrackResult {
    /// Signed pressures per point, kPa, shape (m, S); NaN rows where unreachable.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.pressures, || {
            let s = self.out.model.sections();
            let v = self.rows(|x| x.pressures_pa().iter().map(|p| p / 1e3).collect(), s);
            array(py, [self.len(), s], &v)
        })
    }

    /// Section torques per point, N·m, shape (m, S); NaN rows where unreachable.
    #[getter]
    fn torques_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        cached(py, &self.torques, || {
            let s = self.out.model.sections();
            let v = self.rows(|x| x.torques_n_m().to_vec(), s);
            array(py, [self.len(), s], &v)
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
            array(py, [self.len(), 2], &v)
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
            let v: Vec<f64> = self.column(|r| [r.x_m, r.y_m]).concat();
            array(py, [self.len(), 2], &v)
        })
    }

    /// The target tip angles, rad, shape (m,), for a 3-section robot; else None.
    #[getter]
    fn target_angles_rad<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.out.with_angles.then(|| {
            let a = self.column(|r| r.angle_rad.unwrap_or(f64::NAN));
            array(py, [a.len()], &a)
        })
    }

    /// Payload per point, kg, shape (m,).
    #[getter]
    fn payload_kg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        cached(py, &self.payloads, || {
            let v = self.column(|r| r.payload_kg);
            array(py, [v.len()], &v)
        })
    }

    /// Newton iterations per point, int64, shape (m,); −1 where unreachable.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        cached(py, &self.iterations, || {
            let v = self.column(|r| r.step.iterations().map_or(-1, |i| i as i64));
            PyArray1::from_vec(py, v)
        })
    }

    /// Per point: "ok", "branch-jump" (solved afresh on another branch: the robot would
    /// jump) or "unreachable: <reason>", as in `ancf track`.
    #[getter]
    fn status(&self) -> Vec<String> {
        self.column(|r| r.step.status.label())
    }

    /// Whether each point was reached, bool, shape (m,).
    #[getter]
    fn reachable<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        cached(py, &self.reachable, || {
            let v = self.column(|r| r.step.solution.is_some());
            PyArray1::from_vec(py, v)
        })
    }

    /// Solve time per point in Rust, s, shape (m,) (an atlas build included where the
    /// point needed one).
    #[getter]
    fn solve_times_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.column(|r| PyTrackResult::point_time(r).as_secs_f64());
        array(py, [v.len()], &v)
    }

    /// Wall time of the batch in Rust, s (atlas builds included).
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.time.as_secs_f64()
    }

    /// The solution of point `i` (an InverseResult), or None if it was unreachable.
    fn solution(&self, i: isize) -> PyResult<Option<PyInverseResult>> {
        let m = self.len() as isize;
        let j = if i < 0 { i + m } else { i };
        if !(0..m).contains(&j) {
            return Err(PyIndexError::new_err(format!(
                "point {i} of a {m}-point trajectory"
            )));
        }
        let j = j as usize;
        let r = &self.out.rows[j];
        Ok(r.step.solution.map(|s| {
            PyInverseResult::new(Inverse {
                model: Arc::clone(&self.out.model),
                solution: s,
                payload_kg: r.payload_kg,
                solve_time: PyTrackResult::point_time(r),
            })
        }))
    }

    /// Counts: {"points", "ok", "branch_jumps", "unreachable"} and the largest |pressure|,
    /// kPa (None if no point was reached), as in the `summary` of `ancf track --json`.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut tally = TrackTally::default();
        for r in &self.out.rows {
            tally.add(r.line, &r.step);
        }
        let d = PyDict::new(py);
        d.set_item("points", tally.points)?;
        d.set_item("ok", tally.ok)?;
        d.set_item("branch_jumps", tally.branch_jumps)?;
        d.set_item("unreachable", tally.unreachable)?;
        d.set_item("max_abs_pressure_kpa", tally.max_abs_pressure_kpa)?;
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.len()
    }

    /// Pickling: the state (robot, every row with its status and solution, times), exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        use serde_json::json;
        let rows = self
            .out
            .rows
            .iter()
            .map(|r| {
                let sol = match &r.step.solution {
                    Some(s) => {
                        let mut v = state::equilibrium(&s.solution);
                        v["pressures_pa"] = state::bits(s.pressures_pa());
                        v
                    }
                    None => serde_json::Value::Null,
                };
                Ok(json!({
                    "line": r.line,
                    "x_m": r.x_m.to_bits(),
                    "y_m": r.y_m.to_bits(),
                    "angle_rad": r.angle_rad.map(f64::to_bits),
                    "payload_kg": r.payload_kg.to_bits(),
                    "status": state::status(&r.step.status)?,
                    "solution": sol,
                    "solve_time": state::duration(r.step.solve_time),
                    "atlas_time": state::duration(r.step.atlas_time),
                }))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let v = json!({
            "robot": ancf_robot_file::RobotFile::from_robot(self.out.model.robot()).to_toml_string(),
            "rows": rows,
            "with_angles": self.out.with_angles,
            "time": state::duration(self.out.time),
        });
        let f = py.get_type::<PyTrackResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        use serde_json::Value;
        let bad =
            |what: &str| super::value_err(format!("cannot restore a pickled TrackResult: {what}"));
        let v = state::parse(text)?;
        let model = state::model_of(&v)?;
        let rows = v
            .get("rows")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("rows"))?
            .iter()
            .map(|r| {
                let solution = match r.get("solution") {
                    Some(Value::Null) | None => None,
                    Some(s) => Some(ancf_core::InverseSolution::from_parts(
                        state::equilibrium_of(s)?,
                        &state::floats(s, "pressures_pa")?,
                    )),
                };
                let angle_rad = match r.get("angle_rad") {
                    Some(Value::Null) | None => None,
                    Some(_) => Some(state::float(r, "angle_rad")?),
                };
                let status = r.get("status").ok_or_else(|| bad("status"))?;
                Ok(TrackRow {
                    line: state::count(r, "line")?,
                    x_m: state::float(r, "x_m")?,
                    y_m: state::float(r, "y_m")?,
                    angle_rad,
                    payload_kg: state::float(r, "payload_kg")?,
                    step: TrackStep {
                        status: state::status_of(status)?,
                        solution,
                        solve_time: state::duration_of(r, "solve_time")?,
                        atlas_time: state::duration_of(r, "atlas_time")?,
                    },
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let with_angles = v
            .get("with_angles")
            .and_then(Value::as_bool)
            .ok_or_else(|| bad("with_angles"))?;
        Ok(PyTrackResult::new(TrackBatchOut {
            model,
            rows,
            with_angles,
            time: state::duration_of(&v, "time")?,
        }))
    }

    fn __repr__(&self) -> String {
        let ok = self
            .out
            .rows
            .iter()
            .filter(|r| r.step.status == PointStatus::Ok)
            .count();
        format!(
            "<ancf.TrackResult: {}, {ok} ok, {:.3} ms>",
            ancf_report::csv::count(self.len(), "point"),
            self.out.time.as_secs_f64() * 1e3
        )
    }
}

/// A trajectory tracker that keeps its state between batches: each `track` call continues
/// from the last point of the previous one (on its branch) and reuses its atlas. Made by
/// `Robot.tracker()`. Thread-safe (calls are serialised). It does not pickle (TypeError):
/// it is live state (the last equilibrium it warms from, the atlas it grew), which a copy
/// could not share; pickle its `TrackResult`s and make a new tracker from the robot.
#[pyclass(name = "Tracker", module = "ancf", frozen)]
pub struct PyTracker {
    pub(super) model: Arc<Model>,
    pub(super) tracker: Mutex<Tracker>,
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
                t.track_batch(&args.batch())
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
                .previous()
                .copied()
        });
        // The payload of the last point is the one its load holds.
        last.map(|s| {
            PyInverseResult::new(Inverse {
                model: Arc::clone(&self.model),
                payload_kg: s.solution.load.payload_kg,
                solution: s,
                solve_time: Duration::ZERO,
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

    /// Refused: a tracker is live state (see the class).
    fn __reduce__(&self) -> PyResult<()> {
        Err(state::unpicklable(
            "Tracker",
            "it is live state (the last equilibrium it warms from and its atlas); pickle its \
             TrackResults, and make a new tracker with Robot.tracker()",
        ))
    }
}
