//! `ancf.SpatialRobot`: a spatial robot file's robot (`dimensions = 3`), its forward solve,
//! and its inverse and track (`ancf_report::spatial_track`, as `ancf inverse` / `ancf track`);
//! what `Robot.from_toml` returns for such a file.

use std::path::{Path, PathBuf};

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2};
use pyo3::prelude::*;

use ancf_report::spatial::{SpatialForward, SpatialForwardRequest, SpatialModel};
use ancf_report::spatial_track::{
    spatial_track, unit_direction, SpatialStatus, SpatialTarget, SpatialTrackRequest,
    SpatialTrackRow, SpatialTrackSummary,
};
use ancf_report::{Error, Names};
use ancf_robot_file::spatial::parse_spatial_robot;

use super::{array, floats, py_err, to_py, value_err, PayloadKg};

/// An (m, 3) float64 array of tip targets, m (finite).
fn points3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 3]>> {
    let what = if name == "directions" {
        "tip directions (x, y, z), unitless"
    } else {
        "tip positions (x, y, z), m"
    };
    let shape_err = |detail: String| {
        value_err(format!(
            "{name} must be an (m, 3) array of {what}: {detail}"
        ))
    };
    if obj.cast::<pyo3::types::PyString>().is_ok() {
        return Err(shape_err("got a string".into()));
    }
    let a = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| shape_err(e.value(obj.py()).to_string()))?;
    let view = a.as_array();
    if view.ncols() != 3 || view.nrows() == 0 {
        return Err(shape_err(format!("got shape {:?}", view.shape())));
    }
    let pts: Vec<[f64; 3]> = view
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(shape_err(format!("row {i} is not finite")));
    }
    Ok(pts)
}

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

    /// Inverse statics of one target: the pressures (one per chamber, kPa, each in
    /// `[0, max]`) with the least `Σ (p/p_max)²` that put the tip at `target_m` (x, y, z in
    /// m), solved from zero pressure; with `direction` (3 numbers, unitless, normalised)
    /// also the tip tangent along it (the pointing inverse: five equations, for a
    /// three-section arm). Raises ValueError for bad input, UnreachableError if no
    /// pressures within the limits reach it, ConvergenceError if the solve fails.
    #[pyo3(
        signature = (target_m, payload_kg=PayloadKg(0.0), direction=None),
        text_signature = "($self, target_m, payload_kg=0.0, direction=None)"
    )]
    fn inverse(
        &self,
        py: Python<'_>,
        target_m: &Bound<'_, PyAny>,
        payload_kg: PayloadKg,
        direction: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PySpatialInverseResult> {
        let t = floats(target_m, "target_m")?;
        let target: [f64; 3] = match t.as_slice() {
            [x, y, z] if t.iter().all(|v| v.is_finite()) => [*x, *y, *z],
            [_, _, _] => return Err(value_err("target_m must be finite (x, y, z in m)".into())),
            _ => {
                return Err(value_err(format!(
                    "target_m must be 3 numbers (x, y, z in m), got {}",
                    t.len()
                )))
            }
        };
        let direction = match direction {
            Some(d) => match floats(d, "direction")?.as_slice() {
                [x, y, z] => Some([*x, *y, *z]),
                v => {
                    return Err(value_err(format!(
                        "direction must be 3 numbers (unitless), got {}",
                        v.len()
                    )))
                }
            },
            None => None,
        };
        let row = py
            .detach(|| {
                self.model
                    .inverse_pointing(target, direction, payload_kg.0, Names::Keys)
            })
            .map_err(py_err)?;
        Ok(PySpatialInverseResult { row })
    }

    /// Tracks tip targets `targets_m` (shape (m, 3), m) in order, each point warm-started
    /// from the last one reached; with `directions` (shape (m, 3), unitless, normalised) the
    /// tip tangent of each point too. Unreachable points are NaN rows with their status,
    /// and a point reached by a jump from the previous one is "branch-jump" (with its
    /// pressures), not errors. Raises ValueError for bad input.
    #[pyo3(
        signature = (targets_m, payload_kg=PayloadKg(0.0), directions=None),
        text_signature = "($self, targets_m, payload_kg=0.0, directions=None)"
    )]
    fn track(
        &self,
        py: Python<'_>,
        targets_m: &Bound<'_, PyAny>,
        payload_kg: PayloadKg,
        directions: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PySpatialTrackResult> {
        let targets = points3(targets_m, "targets_m")?;
        let directions = match directions {
            Some(d) => {
                let d = points3(d, "directions")?;
                if d.len() != targets.len() {
                    return Err(value_err(format!(
                        "directions has {} rows; targets_m has {}",
                        d.len(),
                        targets.len()
                    )));
                }
                let mut unit = Vec::with_capacity(d.len());
                for (i, v) in d.into_iter().enumerate() {
                    unit.push(Some(
                        unit_direction(v, &format!("directions[{i}]")).map_err(py_err)?,
                    ));
                }
                unit
            }
            None => vec![None; targets.len()],
        };
        let pointing = directions.iter().any(Option::is_some);
        let points: Vec<SpatialTarget> = targets
            .into_iter()
            .zip(directions)
            .enumerate()
            // Row i is "line" i + 2 of the same targets written as a CSV with a header, as
            // Python's calibrate numbers its poses, so `to_dict()`'s line lists (first points
            // not reached, first branch jumps) equal the CLI's for that file.
            .map(|(i, (target_m, direction))| SpatialTarget {
                line: i + 2,
                t_s: None,
                target_m,
                direction,
            })
            .collect();
        let chambers = self.model.spec.chamber_limits_kpa().len();
        let (rows, summary) = py
            .detach(|| {
                let req = SpatialTrackRequest {
                    model: &self.model,
                    points: &points,
                    trajectory: "targets_m".into(),
                    payload_kg: payload_kg.0,
                    names: Names::Keys,
                };
                let mut rows = Vec::with_capacity(points.len());
                let summary = spatial_track::<Error>(&req, |r| {
                    rows.push(r.clone());
                    Ok(())
                })?;
                Ok::<_, Error>((rows, summary))
            })
            .map_err(py_err)?;
        Ok(PySpatialTrackResult {
            rows,
            summary,
            chambers,
            pointing,
        })
    }

    /// Replays chamber pressures `pressures_kpa` (shape (m, chambers), kPa, each in
    /// `[0, max]`; a row of NaN only, as `track` gives where not reached, is skipped) in
    /// order, each row warm-started from the last equilibrium (as `ancf replay`);
    /// `payload_kg` one mass or one per row. Every row is checked before the first is
    /// solved: raises ValueError for bad input; a row without equilibrium is a status.
    #[pyo3(
        signature = (pressures_kpa, payload_kg=super::PayloadArg::All(0.0)),
        text_signature = "($self, pressures_kpa, payload_kg=0.0)"
    )]
    fn replay(
        &self,
        py: Python<'_>,
        pressures_kpa: &Bound<'_, PyAny>,
        payload_kg: super::PayloadArg,
    ) -> PyResult<super::spatial_replay::PySpatialReplayResult> {
        super::spatial_replay::replay(py, &self.model, pressures_kpa, payload_kg)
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

/// The answer of `SpatialRobot.inverse`.
#[pyclass(name = "SpatialInverseResult", module = "ancf", frozen)]
pub struct PySpatialInverseResult {
    row: SpatialTrackRow,
}

#[pymethods]
impl PySpatialInverseResult {
    /// One pressure per chamber, section by section, kPa, shape (chambers,).
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = self.row.pressures_kpa.clone().unwrap_or_default();
        array(py, [p.len()], &p)
    }

    /// Tip reached, m, shape (3,).
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [3], &self.row.tip_m.unwrap_or_default())
    }

    /// The target, m, shape (3,).
    #[getter]
    fn target_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [3], &self.row.target.target_m)
    }

    /// Tip-to-target distance, m.
    #[getter]
    fn distance_m(&self) -> f64 {
        self.row.distance_m.unwrap_or(0.0)
    }

    /// Forward solves taken.
    #[getter]
    fn forward_solves(&self) -> usize {
        self.row.forward_solves
    }

    /// The tip tangent reached (unitless, shape (3,)), or None without a direction.
    #[getter]
    fn tip_direction<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.row.tip_direction.map(|d| array(py, [3], &d))
    }

    /// Angle between the tip tangent and the direction, degrees, or None without one.
    #[getter]
    fn direction_error_deg(&self) -> Option<f64> {
        self.row.direction_error_deg
    }

    /// The report as a dict (the keys of `ancf inverse --json` on a spatial robot).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.row)
    }

    fn __repr__(&self) -> String {
        let p = self.row.pressures_kpa.clone().unwrap_or_default();
        let p: Vec<String> = p.iter().map(|v| format!("{v:.3}")).collect();
        format!("SpatialInverseResult(pressures_kpa=[{}])", p.join(", "))
    }
}

/// The answer of `SpatialRobot.track`: per-point arrays (NaN rows where not reached).
#[pyclass(name = "SpatialTrackResult", module = "ancf", frozen)]
pub struct PySpatialTrackResult {
    rows: Vec<SpatialTrackRow>,
    summary: SpatialTrackSummary,
    chambers: usize,
    /// Whether the track had directions.
    pointing: bool,
}

impl PySpatialTrackResult {
    fn flat(&self, width: usize, f: impl Fn(&SpatialTrackRow) -> Option<Vec<f64>>) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.rows.len() * width);
        for r in &self.rows {
            match f(r) {
                Some(x) => v.extend(x),
                None => v.extend(std::iter::repeat_n(f64::NAN, width)),
            }
        }
        v
    }
}

#[pymethods]
impl PySpatialTrackResult {
    /// Pressures per point, kPa, shape (m, chambers); NaN rows where not reached.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.flat(self.chambers, |r| r.pressures_kpa.clone());
        array(py, [self.rows.len(), self.chambers], &v)
    }

    /// Tip reached per point, m, shape (m, 3); NaN rows where not reached.
    #[getter]
    fn tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.flat(3, |r| r.tip_m.map(|t| t.to_vec()));
        array(py, [self.rows.len(), 3], &v)
    }

    /// Tip tangent reached per point (unitless, shape (m, 3); NaN rows where not reached),
    /// or None for a track without directions.
    #[getter]
    fn tip_directions<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let v = self.flat(3, |r| r.tip_direction.map(|t| t.to_vec()));
        self.pointing.then(|| array(py, [self.rows.len(), 3], &v))
    }

    /// Direction error per point, degrees (NaN where not reached), or None for a track
    /// without directions.
    #[getter]
    fn direction_error_deg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let v: Vec<f64> = self
            .rows
            .iter()
            .map(|r| match r.status {
                SpatialStatus::Ok | SpatialStatus::BranchJump => {
                    r.direction_error_deg.unwrap_or(f64::NAN)
                }
                _ => f64::NAN,
            })
            .collect();
        self.pointing.then(|| array(py, [self.rows.len()], &v))
    }

    /// The targets, m, shape (m, 3).
    #[getter]
    fn targets_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.flat(3, |r| Some(r.target.target_m.to_vec()));
        array(py, [self.rows.len(), 3], &v)
    }

    /// Status per point: "ok", "branch-jump" (reached, but by a jump from the previous point
    /// reached), "unreachable" or "failed".
    #[getter]
    fn status(&self) -> Vec<&'static str> {
        self.rows.iter().map(|r| r.status.label()).collect()
    }

    /// Whether each point was reached (branch jumps too: they have pressures), shape (m,).
    #[getter]
    fn reachable<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self
            .rows
            .iter()
            .map(|r| matches!(r.status, SpatialStatus::Ok | SpatialStatus::BranchJump))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Points reached by a jump from the previous point reached (status "branch-jump").
    #[getter]
    fn branch_jumps(&self) -> usize {
        self.summary.branch_jumps
    }

    /// Why each point is not "ok" (one line: unreachable, failed or branch jump), None where
    /// it is.
    #[getter]
    fn reasons(&self) -> Vec<Option<String>> {
        self.rows.iter().map(|r| r.reason.clone()).collect()
    }

    /// Tip-to-target distance per point, m (for an unreachable point the closest reached;
    /// NaN where unknown), shape (m,).
    #[getter]
    fn distance_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.flat(1, |r| r.distance_m.map(|d| vec![d]));
        array(py, [self.rows.len()], &v)
    }

    /// Points not reached.
    #[getter]
    fn unreachable(&self) -> usize {
        self.summary.unreachable + self.summary.failed
    }

    /// The report as a dict: `points` (rows) and `summary`, the keys of
    /// `ancf track --json` on a spatial robot.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            points: &'a [SpatialTrackRow],
            summary: &'a SpatialTrackSummary,
        }
        to_py(
            py,
            &Out {
                points: &self.rows,
                summary: &self.summary,
            },
        )
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "SpatialTrackResult({} points, {} ok, {} branch jumps, {} not reached)",
            self.rows.len(),
            self.summary.ok,
            self.summary.branch_jumps,
            self.unreachable()
        )
    }
}
