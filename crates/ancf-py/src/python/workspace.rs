//! `ancf.WorkspaceResult`, and the sampling of `Robot.workspace` (which hands each sample
//! to Python's arrays and asks for Ctrl-C as it goes).

use std::ops::ControlFlow;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use ancf_report::workspace::{PayloadWorkspace, WorkspaceInfo, WorkspaceRequest};
use ancf_report::Model;

use super::robot::PyRobot;
use super::{array, cached, py_err, to_py};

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
