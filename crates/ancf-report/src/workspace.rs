//! Monte Carlo workspace analysis over several payloads (`ancf workspace`, Python
//! `Robot.workspace`; paper §V-A, Fig. 9): the `ancf-workspace` sampling per payload, the
//! reductions relative to the first, and the report.
//!
//! Each sample goes to the caller as it is solved (for a CSV, a progress bar, a plot's point
//! cloud or a Python array); the caller can stop the run at any sample.

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_workspace::{
    analyse, reduction_pct, AreaOptions, Estimator, MonteCarlo, Sample, Workspace,
};
use serde::Serialize;

use crate::error::{Error, ErrorKind, Result};
use crate::input::{check_payload, num, Names};
use crate::model::Model;

/// The estimator of a name: `cells` (the default, [`Estimator::PressureCells`]) or `points`.
pub fn parse_estimator(name: &str, names: Names) -> Result<Estimator> {
    match name {
        "cells" => Ok(Estimator::default()),
        "points" => Ok(Estimator::Points),
        other => Err(Error::invalid(format!(
            "{} must be \"cells\" or \"points\" (got {other:?})",
            names.of("estimator")
        ))),
    }
}

/// A workspace analysis on a [`Model`] (whose base angle applies).
#[derive(Clone, Debug)]
pub struct WorkspaceRequest {
    /// Payloads, kg; reductions are relative to the first.
    pub payloads_kg: Vec<f64>,
    /// Samples per payload, seed, threads, warm starts.
    pub monte_carlo: MonteCarlo,
    /// How the samples become an area.
    pub estimator: Estimator,
    /// Grid cell, mm; `None` for the estimator's default.
    pub cell_mm: Option<f64>,
    /// How messages name the inputs.
    pub names: Names,
}

/// What the payloads of one analysis share.
#[derive(Debug)]
pub struct WorkspaceInfo {
    /// The model sampled (base angle applied).
    pub model: Arc<Model>,
    /// Sampling used.
    pub monte_carlo: MonteCarlo,
    /// The estimator.
    pub estimator: Estimator,
    /// Grid cell, m.
    pub cell_m: f64,
}

impl WorkspaceInfo {
    /// The estimator, its resolution and the sampling, in words: the `estimator` of the
    /// report.
    pub fn description(&self) -> String {
        format!(
            "{}; {} samples per payload, seed {}, signed pressures uniform over each section's range (both chambers), {} solves",
            self.estimator.describe(self.cell_m),
            self.monte_carlo.samples,
            self.monte_carlo.seed,
            self.solves()
        )
    }

    /// `warm-started` or `cold`.
    pub fn solves(&self) -> &'static str {
        if self.monte_carlo.warm_start {
            "warm-started"
        } else {
            "cold"
        }
    }
}

/// The workspace of one payload.
#[derive(Clone, Debug)]
pub struct PayloadWorkspace {
    /// The library's result.
    pub workspace: Workspace,
    /// Reduction of the area relative to the first payload, % (0 for it).
    pub reduction_pct: f64,
    /// Wall time of this payload's sampling.
    pub time: Duration,
}

/// Pressure cells per axis below which the `cells` estimator's linearisation is too coarse:
/// 30 per axis (900 samples for two sections) keeps the paper robot's area within 2 % of the
/// converged one (measured: 1.8 % at 1000 samples, 5.7 % at 300, +53 % at 10).
const MIN_PRESSURE_CELLS_PER_AXIS: f64 = 30.0;
/// Reached tips per marked cell below which the `points` estimator misses cells: with
/// Poisson hits a cell of the workspace stays empty with probability e^−λ (14 % at 2).
const MIN_TIPS_PER_CELL: f64 = 2.0;

impl PayloadWorkspace {
    /// Why the area cannot be trusted (too few samples for the estimator and cell size), if
    /// it cannot.
    pub fn untrusted(&self, sections: usize) -> Option<String> {
        let w = &self.workspace;
        let n = w.stats.samples as f64;
        match w.estimator {
            Estimator::PressureCells { .. } => {
                let per_axis = n.powf(1.0 / sections.max(1) as f64);
                (per_axis < MIN_PRESSURE_CELLS_PER_AXIS).then(|| {
                    let need = MIN_PRESSURE_CELLS_PER_AXIS.powi(sections as i32).ceil();
                    format!(
                        "too few samples for the cells estimator: {} samples give {per_axis:.1} pressure cells per axis; use at least {need} samples for an area within a few %",
                        w.stats.samples
                    )
                })
            }
            Estimator::Points => {
                let cells = w.area.area_m2 / (w.area.cell_m * w.area.cell_m);
                let per_cell = w.stats.reached as f64 / cells.max(1.0);
                (per_cell < MIN_TIPS_PER_CELL).then(|| {
                    format!(
                        "too few samples for the points estimator at {:.3} mm cells: {per_cell:.2} reached tips per marked cell (at least {MIN_TIPS_PER_CELL} needed), so the area is underestimated; use more samples or a larger --cell-mm",
                        w.area.cell_m * 1e3
                    )
                })
            }
        }
    }

    /// The payload's entry in the report (`WorkspaceResult.to_dict()`).
    pub fn report(&self, sections: usize) -> PayloadReport {
        let w = &self.workspace;
        let untrusted = self.untrusted(sections);
        PayloadReport {
            payload_kg: w.payload_kg,
            area_m2: w.area.area_m2,
            reduction_pct: self.reduction_pct,
            samples: w.stats.samples,
            failed: w.stats.failed,
            snapped: w.stats.snapped,
            trusted: untrusted.is_none(),
            untrusted_because: untrusted,
            boundary_m: w.area.boundary_m.clone(),
        }
    }
}

/// A workspace analysis: one result per payload, in request order.
#[derive(Clone, Debug)]
pub struct WorkspaceOut {
    /// What the payloads share.
    pub info: Arc<WorkspaceInfo>,
    /// Per payload.
    pub results: Vec<PayloadWorkspace>,
    /// Wall time of the whole analysis.
    pub time: Duration,
}

impl WorkspaceOut {
    /// Worker threads used (of the last payload; the numbers do not depend on it).
    pub fn threads(&self) -> usize {
        self.results.last().map_or(1, |r| r.workspace.stats.threads)
    }

    /// The report: the JSON object of `ancf workspace --json`.
    pub fn report(&self) -> WorkspaceReport {
        WorkspaceReport {
            results: self
                .results
                .iter()
                .map(|r| r.report(self.info.model.sections()))
                .collect(),
            estimator: self.info.description(),
        }
    }
}

/// One payload in the report (its keys are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PayloadReport {
    /// kg
    pub payload_kg: f64,
    /// m²
    pub area_m2: f64,
    /// % relative to the first payload (0 for it).
    pub reduction_pct: f64,
    /// Samples solved.
    pub samples: usize,
    /// Samples that reached no stable equilibrium.
    pub failed: usize,
    /// Samples whose equilibrium was reached by snapping through (buckling) to another
    /// branch.
    pub snapped: usize,
    /// Whether the area can be trusted: enough samples for the estimator and cell size.
    pub trusted: bool,
    /// Why not, when it cannot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub untrusted_because: Option<String>,
    /// Boundary polygon, counter-clockwise, m.
    pub boundary_m: Vec<[f64; 2]>,
}

/// The report of `ancf workspace --json` (its keys are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkspaceReport {
    /// One entry per payload.
    pub results: Vec<PayloadReport>,
    /// The area estimator and its resolution, in words.
    pub estimator: String,
}

/// Most samples per payload: 10⁸ (about half an hour on two cores).
pub const MAX_SAMPLES: usize = 100_000_000;

/// Most worker threads: far beyond any host's cores (each thread holds a solver).
pub const MAX_THREADS: usize = 1024;

/// Refuses an empty or negative payload list, a sample count of zero and a bad cell size;
/// the cell size, m.
fn check(model: &Model, req: &WorkspaceRequest) -> Result<f64> {
    let names = req.names;
    if req.payloads_kg.is_empty() {
        return Err(Error::invalid(format!(
            "{}: give at least one payload",
            names.of("payload_kg")
        )));
    }
    let many = req.payloads_kg.len() > 1;
    for (i, &m) in req.payloads_kg.iter().enumerate() {
        check_payload(m, names).map_err(|e| {
            if many {
                e.context(&format!("payload {i}"))
            } else {
                e
            }
        })?;
    }
    let samples = req.monte_carlo.samples;
    if samples == 0 {
        return Err(Error::invalid(format!(
            "{} must be at least 1",
            names.of("samples")
        )));
    }
    if samples > MAX_SAMPLES {
        return Err(Error::invalid(format!(
            "{} must be at most {MAX_SAMPLES} (hours of sampling per payload; got {samples})",
            names.of("samples")
        )));
    }
    if let Some(t) = req.monte_carlo.threads {
        if t.get() > MAX_THREADS {
            return Err(Error::invalid(format!(
                "{} must be at most {MAX_THREADS} (got {t})",
                names.of("threads")
            )));
        }
    }
    match req.cell_mm {
        Some(h) if !(h.is_finite() && h > 0.0) => Err(Error::invalid(format!(
            "{} must be a positive size (got {})",
            names.of("cell_mm"),
            num(h)
        ))),
        Some(h) if h * 1e-3 < 1e-4 * model.robot().length_m() => Err(Error::invalid(format!(
            "{}: the cell size {} mm must be positive, finite and not below 1e-4 of the robot's length ({} mm)",
            names.of("cell_mm"),
            num(h),
            num(1e-4 * model.robot().length_m() * 1e3)
        ))),
        Some(h) => {
            // The coarsest default (points at one sample): a coarser grid only measures
            // the grid.
            let max_m = Estimator::Points.default_cell_m(model.robot(), 1);
            if h * 1e-3 > max_m {
                return Err(Error::invalid(format!(
                    "{} must be at most {:.3} mm (a fifth of the robot's reach); {} mm cells cannot resolve the workspace",
                    names.of("cell_mm"),
                    max_m * 1e3,
                    num(h)
                )));
            }
            Ok(h * 1e-3)
        }
        None => Ok(req.estimator.default_cell_m(model.robot(), samples)),
    }
}

impl Model {
    /// Samples the workspace for each payload, in order. Each sample goes to
    /// `on_sample(payload index, sample)`; `Break` ends the analysis with an
    /// [`ErrorKind::Interrupted`] error.
    pub fn workspace(
        self: &Arc<Self>,
        req: &WorkspaceRequest,
        on_sample: &mut dyn FnMut(usize, &Sample) -> ControlFlow<()>,
    ) -> Result<WorkspaceOut> {
        let cell_m = check(self, req)?;
        let mc = req.monte_carlo;
        let area = AreaOptions {
            estimator: req.estimator,
            cell_m: Some(cell_m),
        };
        let start = Instant::now();
        let mut results: Vec<PayloadWorkspace> = Vec::with_capacity(req.payloads_kg.len());
        for (k, &payload) in req.payloads_kg.iter().enumerate() {
            let t0 = Instant::now();
            let mut seen = 0usize;
            let mut stopped = false;
            let w = analyse(self.robot(), payload, &mc, &area, |sample| {
                seen += 1;
                let flow = on_sample(k, sample);
                stopped |= flow.is_break();
                flow
            })?;
            if stopped {
                return Err(Error::new(
                    ErrorKind::Interrupted,
                    format!(
                        "workspace sampling interrupted after {seen} of {} samples",
                        mc.samples
                    ),
                ));
            }
            let reduction = match results.first() {
                None => 0.0,
                Some(r) => reduction_pct(r.workspace.area.area_m2, w.area.area_m2),
            };
            results.push(PayloadWorkspace {
                workspace: w,
                reduction_pct: reduction,
                time: t0.elapsed(),
            });
        }
        Ok(WorkspaceOut {
            info: Arc::new(WorkspaceInfo {
                model: Arc::clone(self),
                monte_carlo: mc,
                estimator: req.estimator,
                cell_m,
            }),
            results,
            time: start.elapsed(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::Robot;

    fn small_request(payloads_kg: Vec<f64>) -> WorkspaceRequest {
        WorkspaceRequest {
            payloads_kg,
            monte_carlo: MonteCarlo {
                samples: 300,
                ..MonteCarlo::default()
            },
            estimator: Estimator::default(),
            cell_mm: None,
            names: Names::Keys,
        }
    }

    #[test]
    fn the_workspace_is_the_librarys_with_reductions() {
        let m = Model::new(Robot::paper()).unwrap();
        let req = small_request(vec![0.0, 0.03]);
        let mut counted = [0usize; 2];
        let out = m
            .workspace(&req, &mut |k, _| {
                counted[k] += 1;
                ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!(counted, [300, 300]);
        let (a, b) = (&out.results[0], &out.results[1]);
        assert_eq!(a.reduction_pct, 0.0);
        assert_eq!(
            b.reduction_pct,
            reduction_pct(a.workspace.area.area_m2, b.workspace.area.area_m2)
        );
        let area = AreaOptions {
            estimator: Estimator::default(),
            cell_m: Some(out.info.cell_m),
        };
        let lib = analyse(m.robot(), 0.03, &req.monte_carlo, &area, |_| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(lib.area, b.workspace.area);
        let r = out.report();
        assert_eq!(r.results[1].samples, 300);
        // 300 samples are 17 pressure cells per axis: flagged.
        assert!(!r.results[0].trusted);
        assert!(r.results[0]
            .untrusted_because
            .as_deref()
            .unwrap()
            .contains("900 samples"));
        assert!(r.estimator.ends_with("300 samples per payload, seed 1, signed pressures uniform over each section's range (both chambers), cold solves"));
    }

    #[test]
    fn workspace_errors_and_interrupts() {
        let m = Model::new(Robot::paper()).unwrap();
        let run = |req: WorkspaceRequest| {
            m.workspace(&req, &mut |_, _| ControlFlow::Continue(()))
                .unwrap_err()
        };
        assert_eq!(run(small_request(vec![])).kind, ErrorKind::InvalidInput);
        let e = run(small_request(vec![0.0, -1.0]));
        assert!(e.message.starts_with("payload 1: payload_kg"), "{e}");
        let mut req = small_request(vec![0.0]);
        req.monte_carlo.samples = 0;
        assert!(run(req).message.contains("samples must be at least 1"));
        let mut req = small_request(vec![0.0]);
        req.cell_mm = Some(-1.0);
        req.names = Names::Flags;
        assert!(run(req)
            .message
            .contains("--cell-mm must be a positive size"));
        let mut req = small_request(vec![0.0]);
        req.cell_mm = Some(1e-6);
        assert!(run(req).message.contains("cell size"));
        let mut req = small_request(vec![0.0]);
        req.cell_mm = Some(1e6);
        req.names = Names::Flags;
        assert!(run(req)
            .message
            .contains("--cell-mm must be at most 61.120 mm"));
        assert_eq!(
            parse_estimator("points", Names::Keys).unwrap(),
            Estimator::Points
        );
        assert!(parse_estimator("grid", Names::Keys).is_err());
        let mut seen = 0;
        let e = m
            .workspace(&small_request(vec![0.0]), &mut |_, _| {
                seen += 1;
                if seen == 10 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap_err();
        assert_eq!(e.kind, ErrorKind::Interrupted);
        assert!(e.message.contains("after 10 of 300"), "{e}");
    }
}
