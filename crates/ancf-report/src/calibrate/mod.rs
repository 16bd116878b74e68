//! `calibrate`: fit the model's parameters jointly to measured static poses (motion capture)
//! by Levenberg–Marquardt on analytic equilibrium sensitivities, with standard errors,
//! correlations, identifiability warnings and a held-out prediction error.
//!
//! - [`data`]: the CSV columns, markers and their offsets, and the input checks;
//! - [`params`]: the table of parameters (`--fit` groups, names, units, scaling, bounds),
//!   the model extensions (plates, chamber curves, EI(P)) included;
//! - [`evaluate`]: one evaluation (every pose solved, residuals, derivatives), threaded;
//! - [`lm`]: the Levenberg–Marquardt loop (bounds by projection, a step cap), the losses;
//! - [`stats`]: covariance, standard errors, correlations, warnings (the intervals, in log
//!   space for log-fitted parameters, are made here in `ci95`);
//! - [`report`]: the serde report.

pub mod data;
pub mod evaluate;
pub mod lm;
pub mod params;
pub mod report;
pub mod stats;

use std::time::Instant;

use ancf_core::Robot;

use crate::csv::Table;
use crate::error::{Error, ErrorKind, Result};
use data::{poses_from_table, MarkerOffsets, Pose, PoseData};
use evaluate::{PoseEval, Problem};
pub use lm::Loss;
use params::{expand, get, Frame, Param};
use report::{residuals, CalibrationReport, HoldoutReport, LeftOut, ParameterReport, SolverReport};

/// What to calibrate.
#[derive(Clone, Debug)]
pub struct CalibrateRequest<'a> {
    /// The start robot.
    pub robot: Robot<f64>,
    /// Where it came from, for the report.
    pub robot_label: String,
    /// The poses.
    pub table: &'a Table,
    /// The `--fit` groups (`ei`, `chambers`, `density`, `base-angle`, `frame`, `plates`,
    /// `chamber-curves`, `ei-pressure`).
    pub fit: Vec<String>,
    /// Marker offsets by marker name.
    pub markers: MarkerOffsets,
    /// Fraction of rows held out of the fit, 0 < F < 1.
    pub holdout: Option<f64>,
    /// Seed of the held-out choice.
    pub seed: u64,
    /// The loss.
    pub loss: Loss,
    /// Turns off the millimetre-in-metre-column guard.
    pub units_checked: bool,
    /// Threads (`None`: one per core).
    pub threads: Option<usize>,
}

impl<'a> CalibrateRequest<'a> {
    /// A least-squares calibration of `fit` on `table`, nothing held out.
    pub fn new(robot: Robot<f64>, robot_label: &str, table: &'a Table, fit: &[&str]) -> Self {
        CalibrateRequest {
            robot,
            robot_label: robot_label.to_string(),
            table,
            fit: fit.iter().map(|s| s.to_string()).collect(),
            markers: MarkerOffsets::new(),
            holdout: None,
            seed: 0,
            loss: Loss::L2,
            units_checked: false,
            threads: None,
        }
    }
}

/// A calibration: the report and the fitted robot and frame.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The report (the JSON).
    pub report: CalibrationReport,
    /// The fitted robot (the start robot with the fitted parameters).
    pub robot: Robot<f64>,
    /// The fitted mocap frame.
    pub frame: Frame,
    /// Every pose that was solved: line, markers measured and predicted at the fit, held out.
    pub poses: Vec<PosePrediction>,
}

/// One pose's measured and predicted markers (for plots).
#[derive(Clone, Debug, PartialEq)]
pub struct PosePrediction {
    /// Line in the data file.
    pub line: usize,
    /// Whether it was held out of the fit.
    pub held_out: bool,
    /// Per observation: marker index, measured, predicted (mocap frame, m).
    pub markers: Vec<(usize, [f64; 2], [f64; 2])>,
    /// The predicted backbone `(x, y)` in the mocap frame, m: the nodes, and each end
    /// plate's far end after its section's last node.
    pub backbone_m: Vec<[f64; 2]>,
}

/// A seeded splitmix64 stream (the held-out choice).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// Which of `n` rows are held out: `round(F n)` of them (at least one), chosen by the seed.
pub fn holdout_rows(n: usize, fraction: f64, seed: u64) -> Result<Vec<bool>> {
    if !(fraction.is_finite() && fraction > 0.0 && fraction < 1.0) {
        return Err(Error::invalid(format!(
            "holdout: {fraction} must be a fraction between 0 and 1 (e.g. 0.25)"
        )));
    }
    let k = ((fraction * n as f64).round() as usize).clamp(1, n.saturating_sub(1).max(1));
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix(seed);
    for i in 0..k.min(n) {
        let j = i + (rng.next() % (n - i) as u64) as usize;
        idx.swap(i, j);
    }
    let mut out = vec![false; n];
    for &i in &idx[..k.min(n)] {
        out[i] = true;
    }
    Ok(out)
}

fn evaluate_alone(
    problem: &Problem<'_>,
    u: &[f64],
    pose: &Pose,
) -> std::result::Result<PoseEval, String> {
    match problem.evaluate(u, &[pose], &[None], false) {
        Ok(mut e) => Ok(e.remove(0)),
        Err((_, reason)) => Err(reason),
    }
}

/// The poses split by the start pass: fitted, held out, left out, with their evaluations
/// at the start parameters.
struct Split<'p> {
    left_out: Vec<LeftOut>,
    train: Vec<&'p Pose>,
    test: Vec<&'p Pose>,
    start_train: Vec<PoseEval>,
    start_test: Vec<PoseEval>,
}

/// Every pose once at the start parameters: the ones that fail or snap are left out.
fn start_pass<'p>(
    problem: &Problem<'_>,
    u0: &[f64],
    poses: &'p [Pose],
    held: &[bool],
) -> Split<'p> {
    let mut s = Split {
        left_out: Vec::new(),
        train: Vec::new(),
        test: Vec::new(),
        start_train: Vec::new(),
        start_test: Vec::new(),
    };
    for (pose, &h) in poses.iter().zip(held) {
        match evaluate_alone(problem, u0, pose) {
            Ok(e) if h => {
                s.test.push(pose);
                s.start_test.push(e);
            }
            Ok(e) => {
                s.train.push(pose);
                s.start_train.push(e);
            }
            Err(reason) => s.left_out.push(LeftOut {
                line: pose.line,
                reason: format!("with the start parameters: {reason}"),
            }),
        }
    }
    s
}

/// Runs a calibration.
pub fn calibrate(request: &CalibrateRequest<'_>) -> Result<Calibration> {
    let started = Instant::now();
    let robot = request.robot;
    let params = expand(&request.fit, &robot)?;
    let data: PoseData = poses_from_table(
        request.table,
        &robot,
        &request.markers,
        request.units_checked,
    )?;
    let label = &data.label;
    if data.poses.is_empty() {
        return Err(Error::invalid(format!(
            "{label}: no poses (the file has a header only)"
        )));
    }
    let threads = request
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let problem = Problem {
        robot,
        frame: Frame::default(),
        params: &params,
        markers: &data.markers,
        threads,
    };
    let u0: Vec<f64> = params
        .iter()
        .map(|p| p.unknown(get(p.target, &robot, &Frame::default())))
        .collect();
    let held = match request.holdout {
        Some(f) => holdout_rows(data.poses.len(), f, request.seed)?,
        None => vec![false; data.poses.len()],
    };
    let split = start_pass(&problem, &u0, &data.poses, &held);
    let Split {
        mut left_out,
        train,
        test,
        start_train,
        start_test,
    } = split;
    let rows = enough_rows(label, &train, &start_train, params.len())?;
    let fitted = lm::fit(&problem, &train, u0.clone(), request.loss).map_err(|(i, reason)| {
        Error::new(
            ErrorKind::NoEquilibrium,
            format!("{label}:{}: {reason}", train.get(i).map_or(0, |p| p.line)),
        )
    })?;
    let values: Vec<f64> = params
        .iter()
        .zip(&fitted.u)
        .map(|(p, &u)| p.value(u))
        .collect();
    let (robot_fit, frame_fit) = params::apply(&params, &values, &robot, &Frame::default())?;
    let st = fit_stats(&fitted, &params, rows, request.loss);
    let parameters = parameter_reports(&params, &u0, &fitted.u, &values, &st);
    let mut warnings = st.warnings.clone();
    if !data.unused_columns.is_empty() {
        warnings.push(format!(
            "{label}: columns not used: {}",
            data.unused_columns.join(", ")
        ));
    }
    let holdout = holdout_report(
        &problem,
        &fitted.u,
        &test,
        &start_test,
        &data,
        &mut left_out,
    );
    let mut poses = predictions(&robot_fit, &train, &fitted.evals, &frame_fit, false);
    if let Some((evals, h)) = &holdout {
        let kept: Vec<&Pose> = test
            .iter()
            .copied()
            .filter(|p| h.lines.contains(&p.line))
            .collect();
        poses.extend(predictions(&robot_fit, &kept, evals, &frame_fit, true));
    }
    left_out.sort_by_key(|l| l.line);
    let report = CalibrationReport {
        data: label.clone(),
        robot: request.robot_label.clone(),
        fit: request.fit.clone(),
        loss: request.loss,
        rows: data.poses.len(),
        fitted_poses: train.len(),
        parameters,
        frame: frame_fit,
        correlation: st.correlation.clone(),
        condition_number: st.condition_number,
        residual_std_m: st.sigma_m,
        dof: st.dof,
        warnings,
        start_residuals: residuals(&train, &start_train, &data.markers),
        residuals: residuals(&train, &fitted.evals, &data.markers),
        holdout: holdout.map(|(_, h)| h),
        left_out,
        unused_columns: data.unused_columns.clone(),
        solver: SolverReport {
            iterations: fitted.iterations,
            accepted: fitted.accepted,
            failed_steps: fitted.failed_steps,
            converged: fitted.converged,
            cost_start_m2: fitted.cost_start,
            cost_m2: fitted.cost,
            huber_delta_m: fitted.huber_delta_m,
            threads,
            time_ms: started.elapsed().as_secs_f64() * 1e3,
        },
    };
    Ok(Calibration {
        report,
        robot: robot_fit,
        frame: frame_fit,
        poses,
    })
}

/// The residual rows of the poses to fit, refused when they cannot determine `p` parameters.
fn enough_rows(label: &str, train: &[&Pose], evals: &[PoseEval], p: usize) -> Result<usize> {
    let rows: usize = evals.iter().map(|e| e.rows.len()).sum();
    if rows <= p {
        return Err(Error::invalid(format!(
            "{label}: too few rows: {} to fit give {} for {}; at least {} are needed",
            crate::csv::count(train.len(), "pose"),
            crate::csv::count(rows, "residual"),
            crate::csv::count(p, "parameter"),
            p + 1
        )));
    }
    Ok(rows)
}

/// The statistics at the fit: the (Huber-weighted) normal matrix and sum of squares.
fn fit_stats(fitted: &lm::LmResult, params: &[Param], rows: usize, loss: Loss) -> stats::Stats {
    let w = lm::weights(&fitted.evals, fitted.huber_delta_m);
    let (a, _) = lm::normal_equations(&fitted.evals, &w, params.len());
    let share = match loss {
        Loss::Huber => weighted_share(&fitted.evals, &w),
        Loss::L2 => 1.0,
    };
    let ssr = 2.0 * lm::cost(&fitted.evals, None) * share;
    let dtheta: Vec<f64> = params
        .iter()
        .zip(&fitted.u)
        .map(|(p, &u)| p.derivative(u))
        .collect();
    stats::stats(&a, &dtheta, ssr, rows, params)
}

/// `Σ w e² / Σ e²`: turns the plain sum of squares into the weighted one of the Huber fit.
fn weighted_share(evals: &[PoseEval], w: &[Vec<f64>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (e, we) in evals.iter().zip(w) {
        for (&(s, n), &wg) in e.groups.iter().zip(we) {
            let sq: f64 = e.rows[s..s + n].iter().map(|v| v * v).sum();
            num += wg * sq;
            den += sq;
        }
    }
    if den > 0.0 {
        num / den
    } else {
        1.0
    }
}

/// The 95 % interval of a parameter at unknown `u` (SI value `v`, standard error `se`),
/// reported unit: for a log-fitted one the interval of `u` mapped back,
/// `sign · exp(u ± t se_u)` with `se_u = se / |dθ/du|` — asymmetric, never crossing zero, as
/// the covariance is a quadratic model in `u`, not in θ; for a plain one `v ± t se`. `None`
/// when a bound is not finite (an interval wider than `f64` holds).
fn ci95(p: &Param, u: f64, v: f64, se: f64, t: f64) -> Option<[f64; 2]> {
    let ci = match p.scaling {
        params::Scaling::Log { .. } => {
            let su = se / p.derivative(u).abs();
            let (a, b) = (p.value(u - t * su), p.value(u + t * su));
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            [p.reported(lo), p.reported(hi)]
        }
        params::Scaling::Plain { .. } => [p.reported(v - t * se), p.reported(v + t * se)],
    };
    ci.iter().all(|b| b.is_finite()).then_some(ci)
}

fn parameter_reports(
    params: &[Param],
    u0: &[f64],
    u: &[f64],
    values: &[f64],
    st: &stats::Stats,
) -> Vec<ParameterReport> {
    params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let v = values[i];
            let se = st.std_error[i];
            ParameterReport {
                name: p.name.clone(),
                unit: p.unit,
                start: p.reported(p.value(u0[i])),
                value: p.reported(v),
                std_error: se.map(|s| p.reported(s)),
                ci95: se.and_then(|s| ci95(p, u[i], v, s, st.t95)),
            }
        })
        .collect()
}

fn holdout_report(
    problem: &Problem<'_>,
    u: &[f64],
    test: &[&Pose],
    start_test: &[PoseEval],
    data: &PoseData,
    left_out: &mut Vec<LeftOut>,
) -> Option<(Vec<PoseEval>, HoldoutReport)> {
    if test.is_empty() {
        return None;
    }
    let (mut kept, mut evals, mut starts) = (Vec::new(), Vec::new(), Vec::new());
    for (pose, s) in test.iter().zip(start_test) {
        match evaluate_alone(problem, u, pose) {
            Ok(e) => {
                kept.push(*pose);
                evals.push(e);
                starts.push(s.clone());
            }
            Err(reason) => left_out.push(LeftOut {
                line: pose.line,
                reason: format!("held out, with the fitted parameters: {reason}"),
            }),
        }
    }
    let report = HoldoutReport {
        lines: kept.iter().map(|p| p.line).collect(),
        fitted: residuals(&kept, &evals, &data.markers),
        start: residuals(&kept, &starts, &data.markers),
    };
    Some((evals, report))
}

fn predictions(
    robot: &Robot<f64>,
    poses: &[&Pose],
    evals: &[PoseEval],
    frame: &Frame,
    held_out: bool,
) -> Vec<PosePrediction> {
    let (s, c) = frame.angle_deg.to_radians().sin_cos();
    let to_mocap = |x: f64, y: f64| [c * x - s * y + frame.x_m, s * x + c * y + frame.y_m];
    poses
        .iter()
        .zip(evals)
        .map(|(p, e)| {
            // The nodes, with each end plate's far end after its section's last node.
            let nodes = e.sol.config.nodes();
            let mut backbone_m = vec![to_mocap(nodes[0][0], nodes[0][1])];
            let mut last = 0;
            for (k, sec) in robot.sections().iter().enumerate() {
                for n in &nodes[last + 1..=last + sec.elements] {
                    backbone_m.push(to_mocap(n[0], n[1]));
                }
                last += sec.elements;
                if sec.plate_length_m > 0.0 {
                    if let Some([_, far]) = robot.plate_m(nodes, k) {
                        backbone_m.push(to_mocap(far.x, far.y));
                    }
                }
            }
            PosePrediction {
                line: p.line,
                held_out,
                markers: p
                    .observations
                    .iter()
                    .zip(&e.predicted)
                    .map(|(o, pr)| (o.marker, o.xy_m, *pr))
                    .collect(),
                backbone_m,
            }
        })
        .collect()
}
