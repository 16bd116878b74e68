//! `ancf replay`: a pressure sequence in, the model's predicted tip path out.
//!
//! The forward model runs over the rows in order: the first row from rest (a cold
//! [`Solver::solve`]), every next one from the previous equilibrium
//! ([`Solver::solve_from`]), as the physical robot moves through the sequence: where the
//! equilibrium is not unique, its history decides. The input is the CSV that `ancf track`
//! writes, or any CSV with columns `p1_kpa` … `pS_kpa` (one per section, signed pressures)
//! and optionally `payload_kg`, `x_m`/`y_m` (targets: the error to them is reported) and
//! `status`. Rows whose pressure fields are all empty (points `track` could not reach) are
//! skipped and reported; the robot then stays where it was.
//!
//! Kept free of I/O except in [`run`], so that `track --svg` reuses [`replay`].

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use ancf_core::{Robot, Solver, DEFAULT_NODE_CAPACITY};
use anyhow::{bail, Context, Result};
use serde::Serialize;

use crate::forward::CliSolution;
use crate::robot_file::rad_to_deg;
use crate::track::{emit, load_robot, micros};
use crate::trajectory_file::{csv_field, Table};

/// One row of a pressure sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureRow {
    /// 1-based line in the file.
    pub line: usize,
    /// Signed pressures, kPa, one per section; `None` when the row has none (skipped).
    pub pressures_kpa: Option<Vec<f64>>,
    /// The row's payload, kg (`None`: the default).
    pub payload_kg: Option<f64>,
    /// The target the pressures were computed for, m, if the file gives it.
    pub target_m: Option<[f64; 2]>,
    /// The row's `status` field, if the file has that column.
    pub status: Option<String>,
}

/// Reads the rows of a pressure table for a robot of `sections` sections.
///
/// The file must have exactly the columns `p1_kpa` … `pS_kpa` among its `p*_kpa` columns.
/// A row has either all its pressures or none (then it is skipped).
pub fn pressure_rows(t: &Table, sections: usize) -> Result<Vec<PressureRow>> {
    let mut cols = Vec::with_capacity(sections);
    for i in 1..=sections {
        cols.push(t.require(&format!("p{i}_kpa"))?);
    }
    if let Some(extra) = t.columns.iter().find(|c| {
        c.strip_prefix('p')
            .and_then(|r| r.strip_suffix("_kpa"))
            .and_then(|n| n.parse::<usize>().ok())
            .is_some_and(|n| n == 0 || n > sections)
    }) {
        bail!(
            "{}:{}: header: column {extra:?}, but the robot has {sections} sections (p1_kpa … p{sections}_kpa)",
            t.label,
            t.header_line
        );
    }
    let payload = t.column("payload_kg");
    let target = t.column("x_m").zip(t.column("y_m"));
    let status = t.column("status");
    let mut rows = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let mut values = Vec::with_capacity(sections);
        for &c in &cols {
            values.push(t.optional_number(row, c)?);
        }
        let given = values.iter().filter(|v| v.is_some()).count();
        let pressures_kpa = if given == 0 {
            None
        } else if given == sections {
            Some(values.into_iter().flatten().collect())
        } else {
            let missing = cols
                .iter()
                .zip(&values)
                .find(|(_, v)| v.is_none())
                .map(|(c, _)| t.columns[*c].as_str())
                .unwrap_or("a pressure");
            bail!(
                "{}:{}: {missing}: missing value (give every section's pressure, or none to skip the row)",
                t.label,
                row.line
            );
        };
        let payload_kg = match payload {
            Some(c) => t.optional_number(row, c)?,
            None => None,
        };
        if let Some(m) = payload_kg {
            if m < 0.0 {
                bail!(
                    "{}:{}: payload_kg: {m} is negative (a mass hangs at the tip)",
                    t.label,
                    row.line
                );
            }
        }
        let target_m = match target {
            Some((x, y)) => match (t.optional_number(row, x)?, t.optional_number(row, y)?) {
                (Some(x), Some(y)) => Some([x, y]),
                _ => None,
            },
            None => None,
        };
        rows.push(PressureRow {
            line: row.line,
            pressures_kpa,
            payload_kg,
            target_m,
            status: status.map(|c| row.fields[c].clone()),
        });
    }
    if rows.is_empty() {
        bail!("{}: no rows (only a header)", t.label);
    }
    Ok(rows)
}

/// A replay to run.
#[derive(Clone, Debug)]
pub struct ReplayRequest {
    /// The robot (its base angle may be replaced by `base_angle_deg`).
    pub robot: Robot<f64>,
    /// Where the robot came from, for the report.
    pub robot_label: String,
    /// Where the rows came from, for messages.
    pub label: String,
    /// The rows, in order.
    pub rows: Vec<PressureRow>,
    /// Payload of rows without their own, kg.
    pub payload_kg: f64,
    /// Replaces the robot's base angle, degrees.
    pub base_angle_deg: Option<f64>,
}

/// What happened at a row.
#[derive(Clone, Debug, PartialEq)]
pub enum ReplayStatus {
    /// Solved, continuous with the previous row.
    Ok,
    /// Solved, but on the way from the previous row the equilibrium reached a limit point
    /// and the robot snapped to another one (this many times): the tip jumps.
    SnapThrough(usize),
    /// No pressures in the row (the input status says why): skipped, the robot stays.
    Skipped(String),
    /// The forward solve failed (the next row starts from rest).
    Failed(String),
}

impl ReplayStatus {
    /// The text in the `status` column.
    pub fn label(&self) -> String {
        match self {
            ReplayStatus::Ok => "ok".into(),
            ReplayStatus::SnapThrough(_) => "snap-through".into(),
            ReplayStatus::Skipped(why) if why.is_empty() => "skipped: no pressures".into(),
            ReplayStatus::Skipped(why) => format!("skipped: {why}"),
            ReplayStatus::Failed(why) => format!("failed: {why}"),
        }
    }
}

/// One replayed row.
#[derive(Clone, Debug)]
pub struct ReplayPoint {
    /// 1-based line in the input.
    pub line: usize,
    /// The row's target, m, if given.
    pub target_m: Option<[f64; 2]>,
    /// Payload used, kg.
    pub payload_kg: f64,
    /// The equilibrium, unless skipped or failed.
    pub solution: Option<CliSolution>,
    /// What happened.
    pub status: ReplayStatus,
    /// Time of the forward solve.
    pub solve_time: Duration,
}

impl ReplayPoint {
    /// Distance from the predicted tip to the target, m.
    pub fn error_m(&self) -> Option<f64> {
        let (s, t) = (self.solution.as_ref()?, self.target_m?);
        let tip = s.tip();
        Some((tip.x_m - t[0]).hypot(tip.y_m - t[1]))
    }
}

/// A replayed sequence.
#[derive(Clone, Debug)]
pub struct ReplayResult {
    /// The robot as solved (base angle applied).
    pub robot: Robot<f64>,
    /// Where the robot came from.
    pub robot_label: String,
    /// Where the rows came from.
    pub label: String,
    /// One per input row.
    pub points: Vec<ReplayPoint>,
    /// Wall time of all solves.
    pub total_time: Duration,
}

/// Runs the forward model over the rows (see the module docs).
///
/// Pressures beyond a section's limit, a negative payload or a bad base angle are errors
/// naming the row; a failed solve is reported in the row's status.
pub fn replay(req: &ReplayRequest) -> Result<ReplayResult> {
    let robot = crate::track::robot_with_base(&req.robot, req.base_angle_deg)?;
    crate::track::check_payload(req.payload_kg)?;
    let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot)?;
    let sections = robot.sections().len();
    let start = Instant::now();
    let mut prev: Option<CliSolution> = None;
    let mut points = Vec::with_capacity(req.rows.len());
    for row in &req.rows {
        let payload_kg = row.payload_kg.unwrap_or(req.payload_kg);
        let Some(p) = &row.pressures_kpa else {
            points.push(ReplayPoint {
                line: row.line,
                target_m: row.target_m,
                payload_kg,
                solution: None,
                status: ReplayStatus::Skipped(row.status.clone().unwrap_or_default()),
                solve_time: Duration::ZERO,
            });
            continue;
        };
        if p.len() != sections {
            bail!(
                "{}:{}: {} pressures for a robot with {sections} sections",
                req.label,
                row.line,
                p.len()
            );
        }
        let pa: Vec<f64> = p.iter().map(|v| v * 1e3).collect();
        let load = robot
            .load_from_pressures_pa(&pa)
            .with_context(|| format!("{}:{}", req.label, row.line))?
            .with_payload_kg(payload_kg);
        let t0 = Instant::now();
        let result = match &prev {
            Some(s) => solver.solve_from(s, &load),
            None => solver.solve(&load),
        };
        let solve_time = t0.elapsed();
        let (solution, status) = match result {
            Ok(s) if s.snap_throughs > 0 => (Some(s), ReplayStatus::SnapThrough(s.snap_throughs)),
            Ok(s) => (Some(s), ReplayStatus::Ok),
            Err(e) => (None, ReplayStatus::Failed(e.to_string())),
        };
        prev = solution;
        points.push(ReplayPoint {
            line: row.line,
            target_m: row.target_m,
            payload_kg,
            solution,
            status,
            solve_time,
        });
    }
    Ok(ReplayResult {
        robot,
        robot_label: req.robot_label.clone(),
        label: req.label.clone(),
        points,
        total_time: start.elapsed(),
    })
}

/// Totals of a replay.
#[derive(Clone, Debug, Serialize)]
pub struct ReplaySummary {
    /// Rows in the input.
    pub rows: usize,
    /// Rows solved.
    pub solved: usize,
    /// Rows without pressures.
    pub skipped: usize,
    /// Rows whose solve failed.
    pub failed: usize,
    /// Rows reached by snapping through.
    pub snap_throughs: usize,
    /// Largest distance from a predicted tip to its target, mm (`null` without targets).
    pub max_error_mm: Option<f64>,
    /// Mean distance to the targets, mm.
    pub mean_error_mm: Option<f64>,
    /// Mean forward-solve time per solved row, µs.
    pub mean_solve_us: f64,
    /// Longest forward solve, µs.
    pub max_solve_us: f64,
    /// Wall time of all solves, ms.
    pub total_ms: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// The robot.
    pub robot: String,
    /// The input.
    pub input: String,
}

/// One row of `replay --json`.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayPointJson {
    /// 1-based line in the input.
    pub line: usize,
    /// Predicted tip position, m (`null` if not solved).
    pub tip_m: Option<[f64; 2]>,
    /// Predicted tip angle, rad.
    pub angle_rad: Option<f64>,
    /// The row's target, m, if given.
    pub target_m: Option<[f64; 2]>,
    /// Distance to the target, mm.
    pub error_mm: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// `ok`, `snap-through`, `skipped: …` or `failed: …`.
    pub status: String,
    /// Newton iterations.
    pub iterations: Option<usize>,
}

/// The JSON report of `ancf replay --json`.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayJson {
    /// One per input row.
    pub points: Vec<ReplayPointJson>,
    /// Totals.
    pub summary: ReplaySummary,
}

impl ReplayResult {
    /// Whether any row has a target.
    fn has_targets(&self) -> bool {
        self.points.iter().any(|p| p.target_m.is_some())
    }

    /// Totals.
    pub fn summary(&self) -> ReplaySummary {
        let solved: Vec<&ReplayPoint> = self
            .points
            .iter()
            .filter(|p| p.solution.is_some())
            .collect();
        let errors: Vec<f64> = self.points.iter().filter_map(|p| p.error_m()).collect();
        let times: Vec<f64> = solved.iter().map(|p| micros(p.solve_time)).collect();
        ReplaySummary {
            rows: self.points.len(),
            solved: solved.len(),
            skipped: self
                .points
                .iter()
                .filter(|p| matches!(p.status, ReplayStatus::Skipped(_)))
                .count(),
            failed: self
                .points
                .iter()
                .filter(|p| matches!(p.status, ReplayStatus::Failed(_)))
                .count(),
            snap_throughs: self
                .points
                .iter()
                .filter(|p| matches!(p.status, ReplayStatus::SnapThrough(_)))
                .count(),
            max_error_mm: errors.iter().copied().reduce(f64::max).map(|e| e * 1e3),
            mean_error_mm: (!errors.is_empty())
                .then(|| errors.iter().sum::<f64>() / errors.len() as f64 * 1e3),
            mean_solve_us: if times.is_empty() {
                0.0
            } else {
                times.iter().sum::<f64>() / times.len() as f64
            },
            max_solve_us: times.iter().copied().fold(0.0, f64::max),
            total_ms: self.total_time.as_secs_f64() * 1e3,
            base_angle_deg: rad_to_deg(self.robot.base().angle_rad),
            robot: self.robot_label.clone(),
            input: self.label.clone(),
        }
    }

    /// The predicted path as CSV: `x_m,y_m,angle_rad` per row, then
    /// `target_x_m,target_y_m,error_mm` when the input has targets, then `status,iterations`.
    pub fn to_csv(&self) -> String {
        let targets = self.has_targets();
        let mut o = String::from("x_m,y_m,angle_rad");
        if targets {
            o.push_str(",target_x_m,target_y_m,error_mm");
        }
        o.push_str(",status,iterations\n");
        for p in &self.points {
            let mut f: Vec<String> = match &p.solution {
                Some(s) => {
                    let t = s.tip();
                    vec![
                        t.x_m.to_string(),
                        t.y_m.to_string(),
                        t.angle_rad.to_string(),
                    ]
                }
                None => vec![String::new(); 3],
            };
            if targets {
                match p.target_m {
                    Some(t) => f.extend([t[0].to_string(), t[1].to_string()]),
                    None => f.extend([String::new(), String::new()]),
                }
                f.push(
                    p.error_m()
                        .map(|e| (e * 1e3).to_string())
                        .unwrap_or_default(),
                );
            }
            f.push(csv_field(&p.status.label()));
            f.push(
                p.solution
                    .as_ref()
                    .map(|s| s.iterations.to_string())
                    .unwrap_or_default(),
            );
            o.push_str(&f.join(","));
            o.push('\n');
        }
        o
    }

    /// The JSON report.
    pub fn to_json(&self) -> ReplayJson {
        ReplayJson {
            points: self
                .points
                .iter()
                .map(|p| {
                    let tip = p.solution.as_ref().map(|s| s.tip());
                    ReplayPointJson {
                        line: p.line,
                        tip_m: tip.map(|t| [t.x_m, t.y_m]),
                        angle_rad: tip.map(|t| t.angle_rad),
                        target_m: p.target_m,
                        error_mm: p.error_m().map(|e| e * 1e3),
                        payload_kg: p.payload_kg,
                        status: p.status.label(),
                        iterations: p.solution.as_ref().map(|s| s.iterations),
                    }
                })
                .collect(),
            summary: self.summary(),
        }
    }

    /// Notes for stderr: rows skipped, failed or snapped.
    pub fn notes(&self) -> Vec<String> {
        self.points
            .iter()
            .filter(|p| !matches!(p.status, ReplayStatus::Ok))
            .map(|p| {
                let what = match &p.status {
                    ReplayStatus::SnapThrough(n) => format!(
                        "snap-through: from the previous row's equilibrium the robot snaps ({n}×) to another one, so the tip jumps"
                    ),
                    other => other.label(),
                };
                format!("warning: {}:{}: {what}", self.label, p.line)
            })
            .collect()
    }

    /// The human-readable summary.
    pub fn to_text(&self) -> String {
        let s = self.summary();
        let mut o = String::new();
        let _ = writeln!(
            o,
            "replay     {}: {} rows; robot {}; base {}°",
            self.label, s.rows, self.robot_label, s.base_angle_deg
        );
        let _ = writeln!(
            o,
            "result     {} solved, {} skipped, {} failed, {} snap-throughs",
            s.solved, s.skipped, s.failed, s.snap_throughs
        );
        if let (Some(max), Some(mean)) = (s.max_error_mm, s.mean_error_mm) {
            let _ = writeln!(
                o,
                "error      to the targets: mean {mean:.3e} mm, max {max:.3e} mm"
            );
        }
        let _ = writeln!(
            o,
            "time       mean {:.1} µs, max {:.1} µs per row; total {:.2} ms",
            s.mean_solve_us, s.max_solve_us, s.total_ms
        );
        o
    }
}

/// Arguments of `ancf replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// Robot file (TOML); the built-in robot of the paper if left out.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Pressure sequence: the CSV `ancf track` writes, or any CSV with columns
    /// p1_kpa..pS_kpa (optional payload_kg, x_m,y_m targets, status).
    #[arg(value_name = "PRESSURES.csv")]
    pub pressures: PathBuf,
    /// Payload of rows without a payload_kg value, kg.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub payload_kg: f64,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    /// Use the one the pressures were computed for.
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub base_angle_deg: Option<f64>,
    /// Print one JSON object instead of the CSV.
    #[arg(long)]
    pub json: bool,
    /// Write the CSV (or, with --json, the JSON) to this file instead of standard output.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `ancf replay`: the report goes to `-o` or stdout; notes and, when the report goes to
/// stdout as CSV, the summary go to stderr.
pub fn run(args: ReplayArgs) -> Result<()> {
    let (robot, robot_label) = load_robot(args.robot.as_deref())?;
    let table = Table::read(&args.pressures)?;
    let sections = crate::track::robot_with_base(&robot, args.base_angle_deg)?
        .sections()
        .len();
    let rows = pressure_rows(&table, sections)?;
    let result = replay(&ReplayRequest {
        robot,
        robot_label,
        label: table.label.clone(),
        rows,
        payload_kg: args.payload_kg,
        base_angle_deg: args.base_angle_deg,
    })?;
    for n in result.notes() {
        eprintln!("{n}");
    }
    let report = if args.json {
        let mut t = serde_json::to_string(&result.to_json())?;
        t.push('\n');
        t
    } else {
        result.to_csv()
    };
    match &args.output {
        Some(path) => {
            std::fs::write(path, report)
                .with_context(|| format!("cannot write {}", path.display()))?;
            if !args.json {
                emit(&result.to_text())?;
            }
        }
        None => {
            if !args.json {
                eprint!("{}", result.to_text());
            }
            emit(&report)?;
        }
    }
    Ok(())
}
