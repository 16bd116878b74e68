//! The calibration report: the `--json` output and Python's `CalibrationResult`.

use serde::Serialize;

use super::data::{Marker, Pose};
use super::evaluate::PoseEval;
use super::lm::Loss;
use super::params::Frame;

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterReport {
    /// Robot-file path (`section1.ei_n_m2`) or `frame.x_m`.
    pub name: String,
    /// Unit of `start`, `value`, `std_error` and `ci95`.
    pub unit: &'static str,
    /// Start value.
    pub start: f64,
    /// Fitted value.
    pub value: f64,
    /// Standard error (null: not determined by the data), linearised at the fit.
    pub std_error: Option<f64>,
    /// 95 % interval `[low, high]` (null: not determined): for a parameter fitted in log
    /// space the interval of its logarithm mapped back (asymmetric, never crossing zero),
    /// else `value ± t · std_error`.
    pub ci95: Option<[f64; 2]>,
}

/// A row's residual at one marker.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WorstRow {
    /// Line in the data file.
    pub line: usize,
    /// Distance between prediction and measurement, m.
    pub residual_m: f64,
}

/// Residuals at one marker.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerResiduals {
    /// `tip`, `s1`, …
    pub marker: String,
    /// Poses where it was seen.
    pub count: usize,
    /// Root mean square distance, m.
    pub rms_m: f64,
    /// Largest distance, m.
    pub max_m: f64,
    /// The worst rows, worst first (at most 5).
    pub worst: Vec<WorstRow>,
}

/// Residuals of a set of poses.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Residuals {
    /// Poses.
    pub poses: usize,
    /// RMS distance over every marker seen, m.
    pub rms_m: f64,
    /// Largest distance, m.
    pub max_m: f64,
    /// Per marker.
    pub markers: Vec<MarkerResiduals>,
}

/// The held-out poses: the prediction error a user can trust.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HoldoutReport {
    /// Their lines in the data file.
    pub lines: Vec<usize>,
    /// With the fitted parameters.
    pub fitted: Residuals,
    /// With the start parameters.
    pub start: Residuals,
}

/// A pose left out of the fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeftOut {
    /// Line in the data file.
    pub line: usize,
    /// Why.
    pub reason: String,
}

/// How the solver went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolverReport {
    /// Levenberg–Marquardt steps tried.
    pub iterations: usize,
    /// Steps kept.
    pub accepted: usize,
    /// Steps rejected because a pose failed or snapped.
    pub failed_steps: usize,
    /// Whether it converged (not stopped by the iteration cap).
    pub converged: bool,
    /// Cost at the start, ½ Σ ρ, m².
    pub cost_start_m2: f64,
    /// Cost at the end, m².
    pub cost_m2: f64,
    /// Huber threshold at the end, m (null for least squares).
    pub huber_delta_m: Option<f64>,
    /// Threads the poses were solved on.
    pub threads: usize,
    /// Wall time of the whole calibration, ms.
    pub time_ms: f64,
}

/// The report of `ancf calibrate`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// The data file.
    pub data: String,
    /// The start robot.
    pub robot: String,
    /// The `--fit` groups.
    pub fit: Vec<String>,
    /// The loss.
    pub loss: Loss,
    /// Rows in the file.
    pub rows: usize,
    /// Poses fitted.
    pub fitted_poses: usize,
    /// The fitted parameters.
    pub parameters: Vec<ParameterReport>,
    /// The mocap frame (fitted with `frame`, else zero).
    pub frame: Frame,
    /// Correlation matrix of the parameters, in their order (null: undetermined).
    pub correlation: Vec<Vec<f64>>,
    /// Its condition number.
    pub condition_number: f64,
    /// Residual standard deviation per coordinate, m.
    pub residual_std_m: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Plain-words warnings (identifiability, unused columns).
    pub warnings: Vec<String>,
    /// Residuals of the fitted poses at the start.
    pub start_residuals: Residuals,
    /// Residuals of the fitted poses at the fit.
    pub residuals: Residuals,
    /// The held-out poses (with `--holdout`).
    pub holdout: Option<HoldoutReport>,
    /// Poses left out.
    pub left_out: Vec<LeftOut>,
    /// Columns not used.
    pub unused_columns: Vec<String>,
    /// The solver.
    pub solver: SolverReport,
}

/// Distances per observation of a set of evaluated poses.
pub fn residuals(poses: &[&Pose], evals: &[PoseEval], markers: &[Marker]) -> Residuals {
    let mut per: Vec<Vec<WorstRow>> = vec![Vec::new(); markers.len()];
    for (pose, e) in poses.iter().zip(evals) {
        for (o, &(s, n)) in pose.observations.iter().zip(&e.groups) {
            let d = e.rows[s..s + n].iter().map(|v| v * v).sum::<f64>().sqrt();
            per[o.marker].push(WorstRow {
                line: pose.line,
                residual_m: d,
            });
        }
    }
    let (mut sum, mut count, mut max) = (0.0, 0usize, 0.0f64);
    let markers = per
        .into_iter()
        .zip(markers)
        .map(|(mut rows, m)| {
            let ss: f64 = rows.iter().map(|r| r.residual_m * r.residual_m).sum();
            sum += ss;
            count += rows.len();
            rows.sort_by(|a, b| b.residual_m.total_cmp(&a.residual_m));
            let mx = rows.first().map_or(0.0, |r| r.residual_m);
            max = max.max(mx);
            MarkerResiduals {
                marker: m.name.clone(),
                count: rows.len(),
                rms_m: if rows.is_empty() {
                    0.0
                } else {
                    (ss / rows.len() as f64).sqrt()
                },
                max_m: mx,
                worst: rows.into_iter().take(5).collect(),
            }
        })
        .collect();
    Residuals {
        poses: poses.len(),
        rms_m: if count == 0 {
            0.0
        } else {
            (sum / count as f64).sqrt()
        },
        max_m: max,
        markers,
    }
}
