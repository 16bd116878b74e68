//! `ancf workspace`: Monte Carlo workspace analysis (paper §V-A, Fig. 9).
//!
//! The sampling and the area estimator are the `ancf_workspace` library; this module adds the
//! command line: several payloads in one call, a progress bar (only when stderr is a
//! terminal), the CSV of samples (streamed, in sample order), the JSON and text reports, and
//! an SVG in the manner of the paper's Fig. 9 (sample cloud, boundary and unactuated shape per
//! payload).

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::num::NonZeroUsize;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use ancf_core::{Load, Robot, Solver, DEFAULT_NODE_CAPACITY};
use ancf_workspace::{
    analyse, reduction_pct, AreaOptions, Estimator, MonteCarlo, Outcome, Workspace,
};
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;
use serde::Serialize;

use crate::plot::{
    display_size, draw_err, draw_metre_axes, font, px, sample_backbone, trim_number, Bounds, S,
};
use crate::robot_file::{self, deg_to_rad, rad_to_deg};

/// At most this many sample points per payload are drawn in the SVG (every k-th reached
/// sample): enough to show the cloud's density, small enough for a browser.
pub const SVG_POINTS_PER_PAYLOAD: usize = 3000;

/// `ancf workspace`.
#[derive(Args, Debug)]
pub struct WorkspaceArgs {
    /// Robot file (TOML); the built-in robot of the paper if left out.
    #[arg(long, value_name = "FILE")]
    robot: Option<PathBuf>,
    /// Payloads at the tip, kg, comma separated; reductions are relative to the first.
    #[arg(
        long,
        value_name = "M[,M2,...]",
        value_delimiter = ',',
        num_args = 1,
        default_value = "0"
    )]
    payload_kg: Vec<f64>,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    base_angle_deg: Option<f64>,
    /// Pressure samples per payload.
    #[arg(long, value_name = "N", default_value_t = 20_000)]
    samples: usize,
    /// Seed of the pressure samples (the result is identical for a given seed on any machine).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Area estimator: `cells` marks the linearised tip image of each sample's pressure cell
    /// (converges at any grid size), `points` the grid cell of each tip (plain Monte Carlo).
    #[arg(long, value_name = "E", default_value = "cells", value_parser = ["cells", "points"])]
    estimator: String,
    /// Cell size of the area grid, mm (default: L/300 = 1.02 mm for the paper robot with
    /// `cells`; 0.2 L / N^(1/3) = 2.25 mm at 20000 samples with `points`).
    #[arg(long, value_name = "H")]
    cell_mm: Option<f64>,
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, value_name = "T")]
    threads: Option<NonZeroUsize>,
    /// Warm-start each solve from a neighbouring sample (faster; see the library docs for why
    /// it is not the default).
    #[arg(long)]
    warm_start: bool,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    json: bool,
    /// Write every sample (payload, pressures, tip, status) to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Draw the sample clouds, boundaries and unactuated shapes into this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

/// One workspace analysis request (free of clap, for other front ends and tests).
#[derive(Clone, Debug)]
pub struct WorkspaceRequest {
    /// The robot (with the base angle already applied).
    pub robot: Robot<f64>,
    /// Where the robot came from.
    pub robot_label: String,
    /// Payloads, kg; the first is the reference of the reductions.
    pub payloads_kg: Vec<f64>,
    /// Sampling.
    pub monte_carlo: MonteCarlo,
    /// Estimator and grid cell.
    pub area: AreaOptions,
    /// Keep every k-th reached sample per payload for a plot (`None`: keep none).
    pub keep_points: Option<usize>,
}

/// The analysis of one payload.
#[derive(Clone, Debug)]
pub struct PayloadResult {
    /// The library's result.
    pub workspace: Workspace,
    /// Reduction of the area relative to the first payload, %.
    pub reduction_pct: f64,
    /// Reached tips kept for a plot, m.
    pub points: Vec<[f64; 2]>,
    /// The unactuated backbone under this payload, one polyline per section, m (empty if that
    /// solve failed).
    pub unactuated: Vec<Vec<(f64, f64)>>,
}

/// The whole report.
#[derive(Clone, Debug)]
pub struct WorkspaceReport {
    /// The robot as analysed.
    pub robot: Robot<f64>,
    /// Where it came from.
    pub robot_label: String,
    /// Sampling used.
    pub monte_carlo: MonteCarlo,
    /// Threads used.
    pub threads: usize,
    /// Cell size, m.
    pub cell_m: f64,
    /// The estimator.
    pub estimator: Estimator,
    /// One result per payload, in request order.
    pub results: Vec<PayloadResult>,
    /// Wall time, s.
    pub seconds: f64,
}

/// The JSON report (its keys are a contract).
#[derive(Clone, Debug, Serialize)]
pub struct WorkspaceJson {
    /// One entry per payload.
    pub results: Vec<PayloadJson>,
    /// The area estimator and its resolution, in words.
    pub estimator: String,
}

/// One payload in the JSON report.
#[derive(Clone, Debug, Serialize)]
pub struct PayloadJson {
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
    /// Boundary polygon, counter-clockwise, m.
    pub boundary_m: Vec<[f64; 2]>,
}

/// What `analyse_request` tells the caller as it goes (for a progress bar).
pub trait Progress {
    /// One more sample of payload `k` (0-based) is done.
    fn sample(&mut self, payload: usize);
}

impl Progress for () {
    fn sample(&mut self, _payload: usize) {}
}

impl Progress for ProgressBar {
    fn sample(&mut self, _payload: usize) {
        self.inc(1);
    }
}

/// Analyses every payload of `req`; each sample also goes to `csv` (header first) when given.
pub fn analyse_request(
    req: &WorkspaceRequest,
    mut csv: Option<&mut dyn Write>,
    progress: &mut dyn Progress,
) -> Result<WorkspaceReport> {
    if req.payloads_kg.is_empty() {
        bail!("--payload-kg needs at least one payload");
    }
    for &m in &req.payloads_kg {
        if !(m.is_finite() && m >= 0.0) {
            bail!("--payload-kg: {m} must be a finite mass, not negative");
        }
    }
    if req.monte_carlo.samples == 0 {
        bail!("--samples must be at least 1");
    }
    let cell_m = req.area.cell_m.unwrap_or_else(|| {
        req.area
            .estimator
            .default_cell_m(&req.robot, req.monte_carlo.samples)
    });
    let area = AreaOptions {
        cell_m: Some(cell_m),
        ..req.area
    };
    let sections = req.robot.sections().len();
    if let Some(w) = csv.as_deref_mut() {
        let mut header = String::from("payload_kg,sample");
        for i in 1..=sections {
            let _ = write!(header, ",p{i}_kpa");
        }
        header.push_str(",tip_x_m,tip_y_m,status\n");
        w.write_all(header.as_bytes())
            .context("cannot write the CSV file")?;
    }
    let start = std::time::Instant::now();
    let mut results = Vec::with_capacity(req.payloads_kg.len());
    let mut threads = 1;
    let mut reference = None;
    for (k, &payload) in req.payloads_kg.iter().enumerate() {
        let mut points = Vec::new();
        let mut reached = 0usize;
        let mut io_error: Option<std::io::Error> = None;
        let mut line = String::new();
        let w = analyse(&req.robot, payload, &req.monte_carlo, &area, |s| {
            progress.sample(k);
            if let Some(tip) = s.tip_m() {
                if let Some(every) = req.keep_points {
                    if reached % every == 0 {
                        points.push(tip);
                    }
                }
                reached += 1;
            }
            if let Some(out) = csv.as_deref_mut() {
                line.clear();
                let _ = write!(line, "{payload},{}", s.index);
                for p in s.pressures_pa() {
                    let _ = write!(line, ",{}", p / 1e3);
                }
                let (tip, status) = match s.outcome {
                    Outcome::Reached { tip_m, .. } => (Some(tip_m), "reached"),
                    Outcome::Unstable { tip_m } => (Some(tip_m), "unstable"),
                    Outcome::Failed(_) => (None, "failed"),
                };
                match tip {
                    Some(t) => {
                        let _ = writeln!(line, ",{},{},{status}", t[0], t[1]);
                    }
                    None => {
                        let _ = writeln!(line, ",,,{status}");
                    }
                }
                if let Err(e) = out.write_all(line.as_bytes()) {
                    io_error = Some(e);
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        })
        .map_err(|e| anyhow!("{e}"))?;
        if let Some(e) = io_error {
            return Err(anyhow!(e).context("cannot write the CSV file"));
        }
        threads = w.stats.threads;
        let area = w.area.area_m2;
        let reference_area = *reference.get_or_insert(area);
        results.push(PayloadResult {
            reduction_pct: if k == 0 {
                0.0
            } else {
                reduction_pct(reference_area, area)
            },
            points,
            unactuated: unactuated(&req.robot, payload),
            workspace: w,
        });
    }
    Ok(WorkspaceReport {
        robot: req.robot,
        robot_label: req.robot_label.clone(),
        monte_carlo: req.monte_carlo,
        threads,
        cell_m,
        estimator: req.area.estimator,
        results,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The unactuated backbone under a payload (empty if the solve fails).
fn unactuated(robot: &Robot<f64>, payload_kg: f64) -> Vec<Vec<(f64, f64)>> {
    let Ok(solver) = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(robot) else {
        return Vec::new();
    };
    let zeros = vec![0.0; robot.sections().len()];
    let Ok(load) = Load::from_torques(&zeros) else {
        return Vec::new();
    };
    match solver.solve(&load.with_payload_kg(payload_kg)) {
        Ok(sol) => sample_backbone(robot, sol.config.nodes()),
        Err(_) => Vec::new(),
    }
}

impl WorkspaceReport {
    /// The estimator line.
    pub fn estimator(&self) -> String {
        format!(
            "{}; {} samples per payload, seed {}, signed pressures uniform over each section's range (both chambers), {} solves",
            self.estimator.describe(self.cell_m),
            self.monte_carlo.samples,
            self.monte_carlo.seed,
            if self.monte_carlo.warm_start {
                "warm-started"
            } else {
                "cold"
            }
        )
    }

    /// The JSON report.
    pub fn to_json(&self) -> WorkspaceJson {
        WorkspaceJson {
            results: self
                .results
                .iter()
                .map(|r| PayloadJson {
                    payload_kg: r.workspace.payload_kg,
                    area_m2: r.workspace.area.area_m2,
                    reduction_pct: r.reduction_pct,
                    samples: r.workspace.stats.samples,
                    failed: r.workspace.stats.failed,
                    boundary_m: r.workspace.area.boundary_m.clone(),
                })
                .collect(),
            estimator: self.estimator(),
        }
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "robot      {}: {} sections, {:.4} m flexible length, base {}°",
                self.robot_label,
                self.robot.sections().len(),
                self.robot.length_m(),
                trim_number(rad_to_deg(self.robot.base().angle_rad))
            )?;
            writeln!(
                o,
                "sampling   {} samples per payload, seed {}, {} threads, {} solves, {:.2} s",
                self.monte_carlo.samples,
                self.monte_carlo.seed,
                self.threads,
                if self.monte_carlo.warm_start {
                    "warm-started"
                } else {
                    "cold"
                },
                self.seconds
            )?;
            writeln!(o, "estimator  {}", self.estimator.describe(self.cell_m))?;
            writeln!(
                o,
                "  {:>12}  {:>12}  {:>10}  {:>8}  {:>7}  {:>8}  {:>9}",
                "payload [g]",
                "area [cm²]",
                "reduction",
                "samples",
                "failed",
                "snapped",
                "boundary"
            )?;
            for r in &self.results {
                let w = &r.workspace;
                writeln!(
                    o,
                    "  {:>12}  {:>12.2}  {:>10}  {:>8}  {:>7}  {:>8}  {:>9}",
                    trim_number(w.payload_kg * 1e3),
                    w.area.area_m2 * 1e4,
                    if std::ptr::eq(r, &self.results[0]) {
                        "-".to_string()
                    } else {
                        format!("{:.1} %", r.reduction_pct)
                    },
                    w.stats.samples,
                    w.stats.failed,
                    w.stats.snapped,
                    format!("{} pts", w.area.boundary_m.len())
                )?;
                if w.off_grid > 0 {
                    writeln!(
                        o,
                        "  warning: {} tips fell outside the grid (beyond 1.1 x the robot's reach) and are not counted",
                        w.off_grid
                    )?;
                }
            }
            if self.robot == Robot::paper() && self.results.len() > 1 {
                writeln!(
                    o,
                    "paper      Fig. 9, hanging down: -37.5 % at 30 g, -63.8 % at 60 g (why ours differ: the ancf-workspace crate docs)"
                )?;
            }
            Ok(())
        })();
        o
    }
}

/// Runs `ancf workspace`.
pub fn run(args: WorkspaceArgs) -> Result<()> {
    let (robot, robot_label) = match &args.robot {
        Some(path) => (robot_file::load(path)?, path.display().to_string()),
        None => (
            Robot::paper(),
            "built-in paper robot (`ancf robot --print-default`)".to_string(),
        ),
    };
    let robot = match args.base_angle_deg {
        Some(deg) if !deg.is_finite() => bail!("--base-angle-deg must be finite (got {deg})"),
        Some(deg) => robot.with_base_angle_rad(deg_to_rad(deg))?,
        None => robot,
    };
    let cell_m = match args.cell_mm {
        Some(h) if !(h.is_finite() && h > 0.0) => {
            bail!("--cell-mm must be a positive size (got {h})")
        }
        Some(h) => Some(h * 1e-3),
        None => None,
    };
    let req = WorkspaceRequest {
        robot,
        robot_label,
        payloads_kg: args.payload_kg.clone(),
        monte_carlo: MonteCarlo {
            samples: args.samples,
            seed: args.seed,
            threads: args.threads,
            warm_start: args.warm_start,
        },
        area: AreaOptions {
            estimator: if args.estimator == "points" {
                Estimator::Points
            } else {
                Estimator::default()
            },
            cell_m,
        },
        keep_points: args
            .svg
            .as_ref()
            .map(|_| args.samples.div_ceil(SVG_POINTS_PER_PAYLOAD).max(1)),
    };
    let mut csv = match &args.csv {
        Some(p) => {
            Some(BufWriter::new(File::create(p).with_context(|| {
                format!("cannot create CSV file {}", p.display())
            })?))
        }
        None => None,
    };
    let report = if std::io::stderr().is_terminal() {
        let total = (args.samples as u64).saturating_mul(args.payload_kg.len() as u64);
        let mut bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "workspace [{bar:40}] {pos}/{len} samples, {per_sec}, eta {eta}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        let r = analyse_request(&req, csv.as_mut().map(|w| w as &mut dyn Write), &mut bar);
        bar.finish_and_clear();
        r?
    } else {
        analyse_request(&req, csv.as_mut().map(|w| w as &mut dyn Write), &mut ())?
    };
    if let (Some(mut w), Some(p)) = (csv, &args.csv) {
        w.flush()
            .with_context(|| format!("cannot write CSV file {}", p.display()))?;
    }
    if let Some(path) = &args.svg {
        write_svg(&report, path)?;
    }
    let text = if args.json {
        let mut s = serde_json::to_string(&report.to_json())?;
        s.push('\n');
        s
    } else {
        report.to_text()
    };
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}

/// Payload colours (matplotlib's "tab10" blue, orange, green, red, purple…), cycled.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The paper's Fig. 9 for our model: per payload the sample cloud, the boundary polygon and
/// the unactuated shape, on equal axes in metres.
pub fn workspace_svg(report: &WorkspaceReport) -> Result<String> {
    let length = report.robot.length_m();
    let mut all: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    for r in &report.results {
        all.extend(r.workspace.area.boundary_m.iter().map(|p| (p[0], p[1])));
        all.extend(r.points.iter().map(|p| (p[0], p[1])));
        all.extend(r.unactuated.iter().flatten().copied());
    }
    let pad = 0.08 * length;
    let (width, height) = (900u32, 900u32);
    let (margin, x_labels, y_labels, legend_h) = (px(16), px(50), px(70), px(26));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let title = format!(
            "ancf workspace: base {}°, {} samples per payload (seed {})",
            trim_number(rad_to_deg(report.robot.base().angle_rad)),
            report.monte_carlo.samples,
            report.monte_carlo.seed
        );
        let area = root.titled(&title, font(20)).map_err(draw_err)?;
        let (aw, ah) = area.dim_in_pixel();
        let legend_rows = report.results.len() as u32;
        let pw = f64::from(aw.saturating_sub(2 * margin + y_labels).max(10));
        let ph = f64::from(
            ah.saturating_sub(2 * margin + x_labels + legend_rows * legend_h)
                .max(10),
        );
        let r = Bounds::of(all.iter().copied()).equal_aspect(pad, pw, ph);
        let (plot_area, legend_area) =
            area.split_vertically(ah.saturating_sub(legend_rows * legend_h + margin));
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(margin)
            .x_label_area_size(x_labels)
            .y_label_area_size(y_labels)
            .build_cartesian_2d(r.x0..r.x1, r.y0..r.y1)
            .map_err(draw_err)?;
        draw_metre_axes(&mut chart, &r)?;
        // Clouds first (heaviest payload last would hide the others: draw in reverse so the
        // reference cloud, usually the largest, is at the back).
        for (k, r) in report.results.iter().enumerate().rev() {
            let c = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(
                    r.points
                        .iter()
                        .map(|p| Circle::new((p[0], p[1]), px(1), c.mix(0.35).filled())),
                )
                .map_err(draw_err)?;
        }
        for (k, r) in report.results.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let b = &r.workspace.area.boundary_m;
            if !b.is_empty() {
                let mut closed: Vec<(f64, f64)> = b.iter().map(|p| (p[0], p[1])).collect();
                closed.push(closed[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        closed,
                        c.stroke_width(px(2)),
                    )))
                    .map_err(draw_err)?;
            }
            for section in &r.unactuated {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        section.clone(),
                        c.mix(0.9).stroke_width(px(4)),
                    )))
                    .map_err(draw_err)?;
            }
            if let Some(tip) = r.unactuated.last().and_then(|s| s.last()) {
                chart
                    .draw_series(std::iter::once(Circle::new(*tip, px(5), c.filled())))
                    .map_err(draw_err)?;
            }
        }
        // The base plate at the origin, across the base direction.
        let (sa, ca) = report.robot.base().angle_rad.sin_cos();
        let half = 0.08 * length;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-sa * half, ca * half), (sa * half, -ca * half)],
                BLACK.stroke_width(px(5)),
            )))
            .map_err(draw_err)?;
        // Legend: one row per payload.
        for (k, r) in report.results.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let w = &r.workspace;
            let y = (k as u32 * legend_h + legend_h / 2) as i32;
            let x = (margin + y_labels) as i32;
            let text = format!(
                "{} g: area {:.1} cm²{}; {} samples, {} failed; cloud, boundary, unactuated shape",
                trim_number(w.payload_kg * 1e3),
                w.area.area_m2 * 1e4,
                if k == 0 {
                    String::new()
                } else {
                    format!(" ({:+.1} %)", -r.reduction_pct)
                },
                w.stats.samples,
                w.stats.failed
            );
            legend_area
                .draw(&PathElement::new(
                    vec![(x, y), (x + px(30) as i32, y)],
                    c.stroke_width(px(4)),
                ))
                .map_err(draw_err)?;
            legend_area
                .draw(&Text::new(
                    text,
                    (x + px(40) as i32, y - px(8) as i32),
                    font(14),
                ))
                .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
}

/// Writes an SVG of `report` (helper for tests and scripts).
pub fn write_svg(report: &WorkspaceReport, path: &Path) -> Result<()> {
    std::fs::write(path, workspace_svg(report)?)
        .with_context(|| format!("cannot write SVG file {}", path.display()))
}
