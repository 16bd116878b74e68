//! `ancf track`: a trajectory of tip targets in, the feedforward pressure sequence out
//! (paper §V-B–D, DESIGN.md §1.4).
//!
//! **Which solution, point by point.** The pressure-to-tip map folds, so a target usually has
//! two solutions; a trajectory must stay on one of them or the robot jumps. So:
//! - the first point (and any point after an unreachable one) is solved *cold*:
//!   [`Solver::inverse`] from the nearest entries of an [`Atlas`] of forward solutions for its
//!   payload; of the stable, forward-consistent solutions it finds, the one with the smallest
//!   largest pressure relative to the limits;
//! - every next point is solved *from the previous solution* ([`Solver::inverse_from`]),
//!   which follows the straight path between the two targets (and payloads) on the
//!   previous point's branch;
//! - if that branch ends on the way ([`InverseError::Fold`]) or needs more than a pressure
//!   limit, the trajectory has left the branch: the point is solved cold again and marked
//!   `branch-jump` (the robot would jump there), never silently;
//! - a point that no solution reaches within the limits is `unreachable: <reason>`, with no
//!   pressures; the next point starts cold.
//!
//! The policy is the core's [`Continuity`] (also behind the Python `Robot.track`, so both
//! answer alike); this command supplies the cold solves, with atlases built lazily, one per
//! payload value, and kept.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ancf_core::{
    Atlas, Continuity, InverseError, InverseSolution, Load, PointStatus as CorePointStatus, Robot,
    Solver, Target, DEFAULT_NODE_CAPACITY,
};
use anyhow::{bail, Context, Result};
use serde::Serialize;

use crate::plot::trajectory::{trajectory_svg, TrajectoryPlot};
use crate::replay::{replay, PressureRow, ReplayRequest};
use crate::robot_file::{self, deg_to_rad, rad_to_deg};
use crate::trajectory_file::{csv_field, AngleUnit, Trajectory};

/// The solver the CLI uses.
pub type CliSolver = Solver<f64, DEFAULT_NODE_CAPACITY>;
/// An inverse solution of [`CliSolver`].
pub type CliInverse = InverseSolution<f64, DEFAULT_NODE_CAPACITY>;

/// Signed pressures per section in each atlas (9 × 9 for two sections, 9³ for three).
pub const ATLAS_PER_SECTION: usize = 9;

/// The robot of `--robot FILE`, or the built-in one; with a label for reports.
pub fn load_robot(path: Option<&Path>) -> Result<(Robot<f64>, String)> {
    Ok(match path {
        Some(p) => (robot_file::load(p)?, p.display().to_string()),
        None => (
            Robot::paper(),
            "built-in paper robot (`ancf robot --print-default`)".to_string(),
        ),
    })
}

/// The robot with `--base-angle-deg` applied.
pub fn robot_with_base(robot: &Robot<f64>, base_angle_deg: Option<f64>) -> Result<Robot<f64>> {
    match base_angle_deg {
        Some(deg) if !deg.is_finite() => bail!("--base-angle-deg must be finite (got {deg})"),
        Some(deg) => Ok(robot.with_base_angle_rad(deg_to_rad(deg))?),
        None => Ok(*robot),
    }
}

/// Refuses a `--payload-kg` that is not a finite, non-negative mass.
pub fn check_payload(payload_kg: f64) -> Result<()> {
    if !(payload_kg.is_finite() && payload_kg >= 0.0) {
        bail!("--payload-kg must be a finite mass, not negative (got {payload_kg})");
    }
    Ok(())
}

/// Writes to stdout without panicking on a closed pipe.
pub fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}

/// A duration in µs.
pub fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// An atlas of the size the robot needs.
enum AnyAtlas {
    Two(Box<Atlas<f64, 81>>),
    Three(Box<Atlas<f64, 729>>),
}

/// Atlases per payload value, built on first use.
struct Atlases {
    cache: Vec<(f64, AnyAtlas)>,
    builds: usize,
    build_time: Duration,
}

impl Atlases {
    fn new() -> Self {
        Atlases {
            cache: Vec::new(),
            builds: 0,
            build_time: Duration::ZERO,
        }
    }

    /// A cold inverse solve for `target` under `payload_kg`.
    fn inverse(
        &mut self,
        solver: &CliSolver,
        target: &Target<f64>,
        payload_kg: f64,
    ) -> Result<CliInverse, InverseError> {
        let i = match self.cache.iter().position(|(m, _)| *m == payload_kg) {
            Some(i) => i,
            None => {
                let t0 = Instant::now();
                let sections = solver.robot().sections().len();
                let load = Load::from_torques(&vec![0.0; sections])?.with_payload_kg(payload_kg);
                let atlas = match sections {
                    2 => AnyAtlas::Two(Box::new(Atlas::build(solver, &load, ATLAS_PER_SECTION)?)),
                    _ => AnyAtlas::Three(Box::new(Atlas::build(solver, &load, ATLAS_PER_SECTION)?)),
                };
                self.build_time += t0.elapsed();
                self.builds += 1;
                self.cache.push((payload_kg, atlas));
                self.cache.len() - 1
            }
        };
        match &self.cache[i].1 {
            AnyAtlas::Two(a) => solver.inverse(a, target),
            AnyAtlas::Three(a) => solver.inverse(a, target),
        }
    }
}

/// A trajectory to track.
#[derive(Clone, Debug)]
pub struct TrackRequest {
    /// The robot (its base angle may be replaced by `base_angle_deg`).
    pub robot: Robot<f64>,
    /// Where the robot came from, for reports.
    pub robot_label: String,
    /// The targets.
    pub trajectory: Trajectory,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
    /// Replaces the robot's base angle, degrees.
    pub base_angle_deg: Option<f64>,
}

/// What happened at a point.
#[derive(Clone, Debug, PartialEq)]
pub enum PointStatus {
    /// Solved on the branch of the previous point (or cold, for a first point).
    Ok,
    /// The previous point's branch does not reach this target (why: the reason); solved cold
    /// on another branch, so the robot would jump here.
    BranchJump(String),
    /// No solution within the pressure limits (why: the reason); no pressures.
    Unreachable(String),
}

impl PointStatus {
    /// The text of the `status` column: `ok`, `branch-jump` or `unreachable: <reason>`.
    pub fn label(&self) -> String {
        match self {
            PointStatus::Ok => "ok".into(),
            PointStatus::BranchJump(_) => "branch-jump".into(),
            PointStatus::Unreachable(why) => format!("unreachable: {why}"),
        }
    }
}

/// An inverse error as a reason, without the core's own "unreachable: " prefix.
fn reason(e: &InverseError) -> String {
    let text = e.to_string();
    match text.strip_prefix("unreachable: ") {
        Some(rest) => rest.to_string(),
        None => text,
    }
}

/// One solved (or not) trajectory point.
#[derive(Clone, Debug)]
pub struct TrackPoint {
    /// 1-based line in the trajectory file.
    pub line: usize,
    /// Target x, m.
    pub x_m: f64,
    /// Target y, m.
    pub y_m: f64,
    /// Target tip angle, rad (three sections).
    pub angle_rad: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// What happened.
    pub status: PointStatus,
    /// The solution (`None` when unreachable).
    pub solution: Option<CliInverse>,
    /// Solve time of the point (atlas builds excluded).
    pub solve_time: Duration,
}

impl TrackPoint {
    /// Signed pressures, kPa.
    pub fn pressures_kpa(&self) -> Option<Vec<f64>> {
        self.solution
            .as_ref()
            .map(|s| s.pressures_pa().iter().map(|p| p / 1e3).collect())
    }

    /// Section torques, N·m.
    pub fn torques_n_m(&self) -> Option<Vec<f64>> {
        self.solution.as_ref().map(|s| s.torques_n_m().to_vec())
    }
}

/// A tracked trajectory.
#[derive(Clone, Debug)]
pub struct TrackResult {
    /// The robot as solved (base angle applied).
    pub robot: Robot<f64>,
    /// Where the robot came from.
    pub robot_label: String,
    /// Where the trajectory came from.
    pub label: String,
    /// The tip-angle column of the trajectory, if any.
    pub angle: Option<AngleUnit>,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
    /// One per target.
    pub points: Vec<TrackPoint>,
    /// Atlases built (one per payload value met at a cold point).
    pub atlas_builds: usize,
    /// Time spent building them.
    pub atlas_time: Duration,
    /// Wall time of the whole solve.
    pub total_time: Duration,
}

/// Solves the trajectory point by point (see the module docs).
pub fn track(req: &TrackRequest) -> Result<TrackResult> {
    check_payload(req.payload_kg)?;
    let robot = robot_with_base(&req.robot, req.base_angle_deg)?;
    let solver = CliSolver::new(&robot)?;
    let sections = robot.sections().len();
    let traj = &req.trajectory;
    match (sections, traj.angle) {
        (2, None) | (3, Some(_)) => {}
        (2, Some(unit)) => bail!(
            "{}:{}: header: column {:?}: a 2-section robot takes tip positions only (its tip angle follows); drop the column",
            traj.label,
            traj.header_line,
            unit.column()
        ),
        (3, None) => bail!(
            "{}:{}: header: missing column \"angle_deg\" (a 3-section robot takes a tip position and angle per point: angle_deg or angle_rad)",
            traj.label,
            traj.header_line
        ),
        (s, angle) => bail!(
            "{}",
            InverseError::Unsupported {
                sections: s,
                target_dims: if angle.is_some() { 3 } else { 2 },
            }
        ),
    }
    let start = Instant::now();
    let mut atlases = Atlases::new();
    let mut continuity = Continuity::default();
    let mut points = Vec::with_capacity(traj.points.len());
    for p in &traj.points {
        let payload_kg = p.payload_kg.unwrap_or(req.payload_kg);
        let target = match p.angle_rad {
            Some(a) => Target::Pose {
                x_m: p.x_m,
                y_m: p.y_m,
                angle_rad: a,
            },
            None => Target::position(p.x_m, p.y_m),
        };
        let t0 = Instant::now();
        let atlas_before = atlases.build_time;
        // The core's policy (continue, else solve afresh and say so); the cold solves go
        // through this command's per-payload atlas cache.
        let point = continuity.step(&solver, &target, payload_kg, |t, load| {
            atlases.inverse(&solver, t, load.payload_kg)
        });
        let status = match &point.status {
            CorePointStatus::Ok => PointStatus::Ok,
            CorePointStatus::BranchJump(why) => PointStatus::BranchJump(reason(why)),
            CorePointStatus::Unreachable(why) => PointStatus::Unreachable(reason(why)),
        };
        let solution = point.solution;
        let solve_time = t0
            .elapsed()
            .saturating_sub(atlases.build_time - atlas_before);
        points.push(TrackPoint {
            line: p.line,
            x_m: p.x_m,
            y_m: p.y_m,
            angle_rad: p.angle_rad,
            payload_kg,
            status,
            solution,
            solve_time,
        });
    }
    Ok(TrackResult {
        robot,
        robot_label: req.robot_label.clone(),
        label: traj.label.clone(),
        angle: traj.angle,
        payload_kg: req.payload_kg,
        points,
        atlas_builds: atlases.builds,
        atlas_time: atlases.build_time,
        total_time: start.elapsed(),
    })
}

/// Totals of a tracked trajectory (the `summary` of `track --json`).
#[derive(Clone, Debug, Serialize)]
pub struct TrackSummary {
    /// Points in the trajectory.
    pub points: usize,
    /// Points with status `ok`.
    pub ok: usize,
    /// Points with no solution within the limits.
    pub unreachable: usize,
    /// Points where the trajectory left its branch and was solved cold.
    pub branch_jumps: usize,
    /// Largest |signed pressure| of any point, kPa (`null` if none was solved).
    pub max_abs_pressure_kpa: Option<f64>,
    /// Mean solve time per point, µs (atlas builds excluded).
    pub mean_solve_us: f64,
    /// Longest solve of a point, µs (usually the first, cold one).
    pub max_solve_us: f64,
    /// Wall time of the whole solve, atlas builds included, ms.
    pub total_ms: f64,
    /// Atlases built (one per payload value at a cold point).
    pub atlas_builds: usize,
    /// Time spent building atlases, ms.
    pub atlas_ms: f64,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// The robot.
    pub robot: String,
    /// The trajectory.
    pub trajectory: String,
}

/// One point of `track --json`.
#[derive(Clone, Debug, Serialize)]
pub struct TrackPointJson {
    /// 1-based line in the trajectory file.
    pub line: usize,
    /// Target position, m.
    pub target_m: [f64; 2],
    /// Target tip angle, degrees (three sections only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_angle_deg: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Signed pressures, kPa (`null` when unreachable).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Section torques, N·m (`null` when unreachable).
    pub torques_n_m: Option<Vec<f64>>,
    /// `ok`, `branch-jump` or `unreachable: <reason>`.
    pub status: String,
    /// Why the branch was left, for a `branch-jump`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Newton iterations (`null` when unreachable).
    pub iterations: Option<usize>,
    /// Solve time, µs.
    pub solve_us: f64,
}

/// The JSON report of `ancf track --json` (its keys are a contract).
#[derive(Clone, Debug, Serialize)]
pub struct TrackJson {
    /// One per target.
    pub points: Vec<TrackPointJson>,
    /// Totals.
    pub summary: TrackSummary,
}

impl TrackResult {
    /// Totals.
    pub fn summary(&self) -> TrackSummary {
        let count =
            |f: fn(&PointStatus) -> bool| self.points.iter().filter(|p| f(&p.status)).count();
        let times: Vec<f64> = self.points.iter().map(|p| micros(p.solve_time)).collect();
        TrackSummary {
            points: self.points.len(),
            ok: count(|s| matches!(s, PointStatus::Ok)),
            unreachable: count(|s| matches!(s, PointStatus::Unreachable(_))),
            branch_jumps: count(|s| matches!(s, PointStatus::BranchJump(_))),
            max_abs_pressure_kpa: self
                .points
                .iter()
                .filter_map(|p| p.pressures_kpa())
                .flatten()
                .map(f64::abs)
                .reduce(f64::max),
            mean_solve_us: times.iter().sum::<f64>() / times.len().max(1) as f64,
            max_solve_us: times.iter().copied().fold(0.0, f64::max),
            total_ms: self.total_time.as_secs_f64() * 1e3,
            atlas_builds: self.atlas_builds,
            atlas_ms: self.atlas_time.as_secs_f64() * 1e3,
            payload_kg: self.payload_kg,
            base_angle_deg: rad_to_deg(self.robot.base().angle_rad),
            robot: self.robot_label.clone(),
            trajectory: self.label.clone(),
        }
    }

    /// The pressure sequence as CSV, one row per point:
    /// `x_m,y_m[,angle],payload_kg,p1_kpa..pS_kpa,m1_n_m..mS_n_m,status,iterations`
    /// (the angle column, as in the input, only for pose targets). Numbers are written in
    /// full (shortest round-trip form), so replaying them reproduces the solution.
    pub fn to_csv(&self) -> String {
        let s = self.robot.sections().len();
        let mut cols: Vec<String> = vec!["x_m".into(), "y_m".into()];
        if let Some(unit) = self.angle {
            cols.push(unit.column().into());
        }
        cols.push("payload_kg".into());
        cols.extend((1..=s).map(|i| format!("p{i}_kpa")));
        cols.extend((1..=s).map(|i| format!("m{i}_n_m")));
        cols.extend(["status".into(), "iterations".into()]);
        let mut o = cols.join(",");
        o.push('\n');
        for p in &self.points {
            let mut f = vec![p.x_m.to_string(), p.y_m.to_string()];
            if let (Some(unit), Some(a)) = (self.angle, p.angle_rad) {
                f.push(match unit {
                    AngleUnit::Degrees => a.to_degrees().to_string(),
                    AngleUnit::Radians => a.to_string(),
                });
            }
            f.push(p.payload_kg.to_string());
            let empty = || vec![String::new(); s];
            f.extend(
                p.pressures_kpa()
                    .map(|v| v.iter().map(f64::to_string).collect())
                    .unwrap_or_else(empty),
            );
            f.extend(
                p.torques_n_m()
                    .map(|v| v.iter().map(f64::to_string).collect())
                    .unwrap_or_else(empty),
            );
            f.push(csv_field(&p.status.label()));
            f.push(
                p.solution
                    .as_ref()
                    .map(|s| s.solution.iterations.to_string())
                    .unwrap_or_default(),
            );
            o.push_str(&f.join(","));
            o.push('\n');
        }
        o
    }

    /// The JSON report.
    pub fn to_json(&self) -> TrackJson {
        TrackJson {
            points: self
                .points
                .iter()
                .map(|p| TrackPointJson {
                    line: p.line,
                    target_m: [p.x_m, p.y_m],
                    target_angle_deg: p.angle_rad.map(f64::to_degrees),
                    payload_kg: p.payload_kg,
                    pressures_kpa: p.pressures_kpa(),
                    torques_n_m: p.torques_n_m(),
                    status: p.status.label(),
                    note: match &p.status {
                        PointStatus::BranchJump(why) => Some(why.clone()),
                        _ => None,
                    },
                    iterations: p.solution.as_ref().map(|s| s.solution.iterations),
                    solve_us: micros(p.solve_time),
                })
                .collect(),
            summary: self.summary(),
        }
    }

    /// One stderr line per point that is not `ok`.
    pub fn notes(&self) -> Vec<String> {
        self.points
            .iter()
            .filter_map(|p| {
                let at = format!(
                    "{}:{}: target ({}, {}) m",
                    self.label, p.line, p.x_m, p.y_m
                );
                match &p.status {
                    PointStatus::Ok => None,
                    PointStatus::BranchJump(why) => Some(format!(
                        "warning: {at}: branch jump: from the previous point, {why}; solved cold on another branch (pressures {} kPa), so the robot would jump here",
                        join(&p.pressures_kpa().unwrap_or_default(), 1)
                    )),
                    PointStatus::Unreachable(why) => {
                        Some(format!("warning: {at}: unreachable: {why}"))
                    }
                }
            })
            .collect()
    }

    /// The human-readable summary.
    pub fn to_text(&self) -> String {
        let s = self.summary();
        let mut o = String::new();
        let _ = writeln!(
            o,
            "track      {}: {} points; robot {}; payload {} kg (unless per point); base {}°",
            self.label, s.points, self.robot_label, s.payload_kg, s.base_angle_deg
        );
        let _ = writeln!(
            o,
            "result     {} ok, {} branch jumps, {} unreachable",
            s.ok, s.branch_jumps, s.unreachable
        );
        if let Some(p) = s.max_abs_pressure_kpa {
            let _ = writeln!(o, "pressure   max |P| = {p:.1} kPa");
        }
        let _ = writeln!(
            o,
            "time       mean {:.1} µs, max {:.1} µs per point; total {:.1} ms incl. {} atlas build(s) ({:.1} ms)",
            s.mean_solve_us, s.max_solve_us, s.total_ms, s.atlas_builds, s.atlas_ms
        );
        o
    }

    /// Why the run should fail: unreachable points and branch jumps, unless allowed.
    pub fn failure(&self, allow_unreachable: bool, allow_branch_jumps: bool) -> Option<String> {
        let lines = |f: fn(&PointStatus) -> bool| -> Vec<String> {
            self.points
                .iter()
                .filter(|p| f(&p.status))
                .map(|p| p.line.to_string())
                .collect()
        };
        let mut parts = Vec::new();
        let n = self.points.len();
        let unreachable = lines(|s| matches!(s, PointStatus::Unreachable(_)));
        if !allow_unreachable && !unreachable.is_empty() {
            parts.push(format!(
                "{} of {n} points unreachable (line {}; --allow-unreachable accepts them)",
                unreachable.len(),
                unreachable.join(", ")
            ));
        }
        let jumps = lines(|s| matches!(s, PointStatus::BranchJump(_)));
        if !allow_branch_jumps && !jumps.is_empty() {
            parts.push(format!(
                "{} of {n} points need a branch jump (line {}; --allow-branch-jumps accepts them)",
                jumps.len(),
                jumps.join(", ")
            ));
        }
        (!parts.is_empty()).then(|| format!("{}: {}", self.label, parts.join("; ")))
    }

    /// The replay of the computed pressures (forward solves warm-started along the
    /// sequence), as the robot would move.
    pub fn replay(&self) -> Result<crate::replay::ReplayResult> {
        let rows = self
            .points
            .iter()
            .map(|p| PressureRow {
                line: p.line,
                pressures_kpa: p.pressures_kpa(),
                payload_kg: Some(p.payload_kg),
                target_m: Some([p.x_m, p.y_m]),
                status: Some(p.status.label()),
            })
            .collect();
        replay(&ReplayRequest {
            robot: self.robot,
            robot_label: self.robot_label.clone(),
            label: self.label.clone(),
            rows,
            payload_kg: self.payload_kg,
            base_angle_deg: None,
        })
    }

    /// The SVG drawing: targets, the model-predicted tip path (a replay of the pressures)
    /// and `shapes` backbone shapes evenly spaced along the trajectory.
    pub fn to_svg(&self, shapes: usize) -> Result<String> {
        let rep = self.replay()?;
        let solved: Vec<&crate::replay::ReplayPoint> =
            rep.points.iter().filter(|p| p.solution.is_some()).collect();
        let mut picked: Vec<usize> = Vec::new();
        if !solved.is_empty() && shapes > 0 {
            let k = shapes.min(solved.len());
            for j in 0..k {
                let i = if k == 1 {
                    0
                } else {
                    j * (solved.len() - 1) / (k - 1)
                };
                if !picked.contains(&i) {
                    picked.push(i);
                }
            }
        }
        let shape_nodes: Vec<_> = picked
            .iter()
            .filter_map(|&i| solved[i].solution.map(|s| s.config.nodes().to_vec()))
            .collect();
        let predicted: Vec<Option<(f64, f64)>> = rep
            .points
            .iter()
            .map(|p| p.solution.map(|s| (s.tip().x_m, s.tip().y_m)))
            .collect();
        let targets: Vec<(f64, f64)> = self.points.iter().map(|p| (p.x_m, p.y_m)).collect();
        let unreachable: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| matches!(p.status, PointStatus::Unreachable(_)))
            .map(|p| (p.x_m, p.y_m))
            .collect();
        let jumps: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| matches!(p.status, PointStatus::BranchJump(_)))
            .map(|p| (p.x_m, p.y_m))
            .collect();
        let s = self.summary();
        let name = Path::new(&self.label)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.label.clone());
        let title = format!(
            "ancf track {name}: {} points, payload {} kg, max |P| {:.0} kPa, {} branch jumps, {} unreachable",
            s.points,
            s.payload_kg,
            s.max_abs_pressure_kpa.unwrap_or(0.0),
            s.branch_jumps,
            s.unreachable
        );
        trajectory_svg(&TrajectoryPlot {
            robot: &self.robot,
            targets: &targets,
            predicted: &predicted,
            unreachable: &unreachable,
            branch_jumps: &jumps,
            shapes: &shape_nodes,
            title: &title,
        })
    }
}

/// Values joined with ", " at a fixed number of decimals.
fn join(values: &[f64], decimals: usize) -> String {
    values
        .iter()
        .map(|v| format!("{v:.decimals$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Arguments of `ancf track`.
#[derive(clap::Args, Debug)]
pub struct TrackArgs {
    /// Robot file (TOML); the built-in robot of the paper if left out.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Trajectory: CSV with a header x_m,y_m (optional payload_kg per point; angle_deg or
    /// angle_rad for 3-section robots); # comments and blank lines are skipped.
    #[arg(value_name = "TRAJECTORY.csv")]
    pub trajectory: PathBuf,
    /// Payload of points without a payload_kg value, kg.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub payload_kg: f64,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub base_angle_deg: Option<f64>,
    /// Write the pressure CSV to this file instead of standard output.
    #[arg(short = 'o', long = "output", value_name = "PRESSURES.csv")]
    pub output: Option<PathBuf>,
    /// Print one JSON object (points and summary) on standard output instead of the CSV.
    #[arg(long)]
    pub json: bool,
    /// Also draw the targets, the predicted tip path and a few backbone shapes into this SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Exit 0 even if some points are unreachable (their rows have no pressures).
    #[arg(long)]
    pub allow_unreachable: bool,
    /// Exit 0 even if the trajectory leaves its solution branch (such points are solved cold
    /// and marked branch-jump: the robot would jump there).
    #[arg(long)]
    pub allow_branch_jumps: bool,
}

/// Backbone shapes in `track --svg`.
const SVG_SHAPES: usize = 5;

/// Runs `ancf track`: the CSV goes to `-o` or stdout (or JSON to stdout with `--json`); a
/// note per branch jump or unreachable point, and the summary when the CSV goes to stdout,
/// go to stderr. Fails (after writing everything) on unreachable points and branch jumps
/// unless they are allowed.
pub fn run(args: TrackArgs) -> Result<()> {
    let (robot, robot_label) = load_robot(args.robot.as_deref())?;
    check_payload(args.payload_kg)?;
    let trajectory = Trajectory::read(&args.trajectory)?;
    for c in &trajectory.ignored_columns {
        eprintln!(
            "warning: {}:{}: column {c:?} is not used by track (known: x_m, y_m, payload_kg, angle_deg, angle_rad)",
            trajectory.label, trajectory.header_line
        );
    }
    let result = track(&TrackRequest {
        robot,
        robot_label,
        trajectory,
        payload_kg: args.payload_kg,
        base_angle_deg: args.base_angle_deg,
    })?;
    for n in result.notes() {
        eprintln!("{n}");
    }
    if let Some(path) = &args.svg {
        let svg = result.to_svg(SVG_SHAPES)?;
        std::fs::write(path, svg)
            .with_context(|| format!("cannot write SVG file {}", path.display()))?;
    }
    if let Some(path) = &args.output {
        std::fs::write(path, result.to_csv())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.json {
        let mut text = serde_json::to_string(&result.to_json())?;
        text.push('\n');
        emit(&text)?;
    } else if args.output.is_some() {
        emit(&result.to_text())?;
    } else {
        eprint!("{}", result.to_text());
        emit(&result.to_csv())?;
    }
    match result.failure(args.allow_unreachable, args.allow_branch_jumps) {
        Some(why) => bail!("{why}"),
        None => Ok(()),
    }
}
