//! `ancf.WorkspaceResult`, and the sampling of `Robot.workspace` (which hands each sample
//! to Python's arrays and asks for Ctrl-C as it goes).

use std::ops::ControlFlow;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use ancf_report::workspace::{PayloadWorkspace, WorkspaceInfo, WorkspaceRequest};
use ancf_report::Model;
use ancf_workspace::Estimator;

use super::results::state;
use super::robot::PyRobot;
use super::{array, cached, py_err, to_py, value_err};

/// Samples between two questions to Python whether to stop (Ctrl-C).
const INTERRUPT_EVERY: usize = 1024;

/// Every sample's tip (NaN where no stable equilibrium was reached) and pressures, kPa.
#[derive(Default)]
struct Samples {
    tips_m: Vec<f64>,
    pressures_kpa: Vec<f64>,
}

/// Runs the analysis with the GIL released: one result per payload, with its samples when
/// `return_samples`. Ctrl-C stops it with the signal's own error.
pub(super) fn sample_workspace(
    py: Python<'_>,
    model: &Arc<Model>,
    req: &WorkspaceRequest,
    return_samples: bool,
) -> PyResult<Vec<PyWorkspaceResult>> {
    let n = req.payloads_kg.len();
    let (m, sections) = (req.monte_carlo.samples, model.sections());
    let mut samples: Vec<Samples> = (0..n)
        .map(|_| match return_samples {
            true => Samples {
                tips_m: Vec::with_capacity(2 * m),
                pressures_kpa: Vec::with_capacity(sections * m),
            },
            false => Samples::default(),
        })
        .collect();
    let mut seen = vec![0usize; n];
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        model.workspace(req, &mut |k, sample| {
            if return_samples {
                let s = &mut samples[k];
                s.tips_m.extend(sample.tip_m().unwrap_or([f64::NAN; 2]));
                s.pressures_kpa
                    .extend(sample.pressures_pa().iter().map(|v| v / 1e3));
            }
            seen[k] += 1;
            if seen[k] % INTERRUPT_EVERY == 0 {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    interrupt = Some(e);
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        })
    });
    let out = match result {
        Ok(out) => out,
        Err(e) => return Err(interrupt.take().unwrap_or_else(|| py_err(e))),
    };
    Ok(out
        .results
        .into_iter()
        .zip(samples)
        .map(|(r, s)| PyWorkspaceResult {
            info: Arc::clone(&out.info),
            out: r,
            samples: return_samples.then_some(s),
            boundary: PyOnceLock::new(),
            tips: PyOnceLock::new(),
            pressures: PyOnceLock::new(),
        })
        .collect())
}

/// The workspace of one payload (`Robot.workspace`): reachable area and boundary, sample
/// counts, and every sample's tip and pressures when they were asked for.
#[pyclass(name = "WorkspaceResult", module = "ancf", frozen)]
pub struct PyWorkspaceResult {
    info: Arc<WorkspaceInfo>,
    out: PayloadWorkspace,
    samples: Option<Samples>,
    boundary: PyOnceLock<Py<PyArray2<f64>>>,
    tips: PyOnceLock<Py<PyArray2<f64>>>,
    pressures: PyOnceLock<Py<PyArray2<f64>>>,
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
        let t = &self.samples.as_ref()?.tips_m;
        Some(cached(py, &self.tips, || array(py, [t.len() / 2, 2], t)))
    }

    /// Every sample's signed pressures, kPa (+ chamber 1, − chamber 2), shape (n, S), in
    /// sample order. None unless `return_samples=True`.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let p = &self.samples.as_ref()?.pressures_kpa;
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
    /// "area_m2", "reduction_pct", "samples", "failed", "snapped", "trusted",
    /// "untrusted_because" (only when not trusted), "boundary_m"}. The whole object is
    /// `{"results": [r.to_dict() for r in results], "estimator": results[0].estimator}`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.report(self.info.model.sections()))
    }

    /// Pickling: the state (robot, sampling, estimate, samples if kept), exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        use serde_json::json;
        let (info, w) = (&self.info, &self.out.workspace);
        let estimator = |e: &Estimator| match e {
            Estimator::PressureCells { inflation } => json!({"cells": inflation.to_bits()}),
            Estimator::Points => json!("points"),
        };
        let mc = &info.monte_carlo;
        let s = &w.stats;
        let a = &w.area;
        let boundary: Vec<f64> = a.boundary_m.iter().flatten().copied().collect();
        let v = json!({
            "robot": ancf_robot_file::RobotFile::from_robot(info.model.robot()).to_toml_string(),
            "monte_carlo": [mc.samples, mc.seed, mc.threads.map(|t| t.get()), mc.warm_start],
            "info_estimator": estimator(&info.estimator),
            "info_cell_m": info.cell_m.to_bits(),
            "payload_kg": w.payload_kg.to_bits(),
            "stats": [s.samples, s.reached, s.failed, s.unstable, s.snapped, s.iterations, s.threads],
            "area_m2": a.area_m2.to_bits(),
            "boundary_m": state::bits(&boundary),
            "cells": [a.occupied_cells, a.filled_cells, a.patches],
            "cell_m": a.cell_m.to_bits(),
            "estimator": estimator(&w.estimator),
            "off_grid": w.off_grid,
            "reduction_pct": self.out.reduction_pct.to_bits(),
            "time": state::duration(self.out.time),
            "samples": self.samples.as_ref().map(|x| json!({
                "tips_m": state::bits(&x.tips_m),
                "pressures_kpa": state::bits(&x.pressures_kpa),
            })),
        });
        let f = py.get_type::<PyWorkspaceResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        use serde_json::Value;
        let bad =
            |what: &str| value_err(format!("cannot restore a pickled WorkspaceResult: {what}"));
        let v = state::parse(text)?;
        let toml = v
            .get("robot")
            .and_then(Value::as_str)
            .ok_or_else(|| bad("robot"))?;
        let robot = ancf_robot_file::parse_robot(toml).map_err(|e| py_err(e.into()))?;
        let model = Model::new(robot).map_err(py_err)?;
        let uints = |key: &str, n: usize| -> PyResult<Vec<u64>> {
            let a = v
                .get(key)
                .and_then(Value::as_array)
                .ok_or_else(|| bad(key))?;
            let u: Option<Vec<u64>> = a.iter().take(n).map(Value::as_u64).collect();
            u.filter(|u| u.len() == n).ok_or_else(|| bad(key))
        };
        let size = |x: u64| usize::try_from(x).map_err(|_| bad("a count"));
        let estimator = |key: &str| -> PyResult<Estimator> {
            match v.get(key) {
                Some(Value::String(s)) if s == "points" => Ok(Estimator::Points),
                Some(Value::Object(o)) => o
                    .get("cells")
                    .and_then(Value::as_u64)
                    .map(|b| Estimator::PressureCells {
                        inflation: f64::from_bits(b),
                    })
                    .ok_or_else(|| bad(key)),
                _ => Err(bad(key)),
            }
        };
        let mc = v
            .get("monte_carlo")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("monte_carlo"))?;
        let monte_carlo = ancf_workspace::MonteCarlo {
            samples: size(
                mc.first()
                    .and_then(Value::as_u64)
                    .ok_or_else(|| bad("samples"))?,
            )?,
            seed: mc
                .get(1)
                .and_then(Value::as_u64)
                .ok_or_else(|| bad("seed"))?,
            threads: match mc.get(2) {
                Some(Value::Null) => None,
                Some(t) => Some(
                    t.as_u64()
                        .and_then(|t| usize::try_from(t).ok())
                        .and_then(std::num::NonZeroUsize::new)
                        .ok_or_else(|| bad("threads"))?,
                ),
                None => return Err(bad("threads")),
            },
            warm_start: mc
                .get(3)
                .and_then(Value::as_bool)
                .ok_or_else(|| bad("warm_start"))?,
        };
        let info = WorkspaceInfo {
            model,
            monte_carlo,
            estimator: estimator("info_estimator")?,
            cell_m: state::float(&v, "info_cell_m")?,
        };
        let st = uints("stats", 7)?;
        let cells = uints("cells", 3)?;
        let boundary = state::floats(&v, "boundary_m")?;
        if boundary.len() % 2 != 0 {
            return Err(bad("boundary_m"));
        }
        let workspace = ancf_workspace::Workspace {
            payload_kg: state::float(&v, "payload_kg")?,
            stats: ancf_workspace::RunStats {
                samples: size(st[0])?,
                reached: size(st[1])?,
                failed: size(st[2])?,
                unstable: size(st[3])?,
                snapped: size(st[4])?,
                iterations: st[5],
                threads: size(st[6])?,
            },
            area: ancf_workspace::AreaEstimate {
                area_m2: state::float(&v, "area_m2")?,
                boundary_m: boundary.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
                occupied_cells: size(cells[0])?,
                filled_cells: size(cells[1])?,
                patches: size(cells[2])?,
                cell_m: state::float(&v, "cell_m")?,
            },
            estimator: estimator("estimator")?,
            off_grid: state::count(&v, "off_grid")?,
        };
        let samples = match v.get("samples") {
            Some(Value::Null) | None => None,
            Some(s) => Some(Samples {
                tips_m: state::floats(s, "tips_m")?,
                pressures_kpa: state::floats(s, "pressures_kpa")?,
            }),
        };
        Ok(PyWorkspaceResult {
            info: Arc::new(info),
            out: PayloadWorkspace {
                workspace,
                reduction_pct: state::float(&v, "reduction_pct")?,
                time: state::duration_of(&v, "time")?,
            },
            samples,
            boundary: PyOnceLock::new(),
            tips: PyOnceLock::new(),
            pressures: PyOnceLock::new(),
        })
    }

    fn __repr__(&self) -> String {
        let w = &self.out.workspace;
        format!(
            "<ancf.WorkspaceResult: {} kg, {:.2} cm², {}, {} failed>",
            w.payload_kg,
            w.area.area_m2 * 1e4,
            ancf_report::csv::count(w.stats.samples, "sample"),
            w.stats.failed
        )
    }
}
