//! `ancf workspace`: Monte Carlo workspace analysis (paper §V-A, Fig. 9).
//!
//! The sampling, the area estimator and the report are `ancf_report::workspace` (over the
//! `ancf_workspace` library); this module adds the flags, a progress bar (only when stderr is
//! a terminal, not with `--quiet`), the CSV of samples (streamed, in sample order), the text report and the SVG.

use std::fmt::Write as _;
use std::num::NonZeroUsize;
use std::ops::ControlFlow;
use std::path::PathBuf;

use ancf_core::Robot;
use ancf_report::workspace::{WorkspaceOut, WorkspaceRequest};
use ancf_report::Names;
use ancf_workspace::{Estimator, MonteCarlo, Outcome, Sample};
use anyhow::Result;
use clap::Args;

use crate::common::{commit_all, count, emit, json_line, progress, trim, Files, RobotArgs, Sink};
use crate::plot::workspace::{workspace_svg, SVG_POINTS_PER_PAYLOAD};

/// `ancf workspace`.
#[derive(Args, Debug)]
#[command(next_display_order = 1)]
pub struct WorkspaceArgs {
    /// Payloads at the tip, kg, comma separated; reductions are relative to the first.
    #[arg(
        long,
        value_name = "M[,M2,...]",
        value_delimiter = ',',
        num_args = 1,
        default_value = "0",
        allow_hyphen_values = true
    )]
    payload_kg: Vec<f64>,
    #[command(flatten)]
    robot: RobotArgs,
    /// Pressure samples per payload.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 20_000,
        allow_hyphen_values = true
    )]
    samples: usize,
    /// Seed of the pressure samples (the result is identical for a given seed on any machine).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1,
        allow_hyphen_values = true
    )]
    seed: u64,
    /// Area estimator: `cells` marks the linearised tip image of each sample's pressure cell
    /// (converges at any grid size), `points` the grid cell of each tip (plain Monte Carlo).
    #[arg(long, value_name = "E", default_value = "cells", value_parser = ["cells", "points"])]
    estimator: String,
    /// Cell size of the area grid, mm (default: L/300 = 1.02 mm for the paper robot with
    /// `cells`; 0.2 L / N^(1/3) = 2.25 mm at 20000 samples with `points`).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    cell_mm: Option<f64>,
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Warm-start each solve from a neighbouring sample (faster; see the library docs for why
    /// it is not the default).
    #[arg(long)]
    warm_start: bool,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    json: bool,
    /// No progress bar (there is none anyway when stderr is not a terminal).
    #[arg(long)]
    quiet: bool,
    /// Write every sample (payload, pressures, tip, status) to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Draw the sample clouds, boundaries and unactuated shapes into this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

/// The header of the samples CSV.
fn csv_header(sections: usize) -> String {
    let mut header = String::from("payload_kg,sample");
    for i in 1..=sections {
        let _ = write!(header, ",p{i}_kpa");
    }
    header.push_str(",tip_x_m,tip_y_m,status\n");
    header
}

/// One sample in the CSV.
fn csv_line(line: &mut String, payload_kg: f64, s: &Sample) {
    line.clear();
    let _ = write!(line, "{payload_kg},{}", s.index);
    for p in s.pressures_pa() {
        let _ = write!(line, ",{}", p / 1e3);
    }
    let (tip, status) = match s.outcome {
        Outcome::Reached { tip_m, .. } => (Some(tip_m), "reached"),
        Outcome::Unstable { tip_m } => (Some(tip_m), "unstable"),
        Outcome::Failed(_) => (None, "failed"),
    };
    let _ = match tip {
        Some(t) => writeln!(line, ",{},{},{status}", t[0], t[1]),
        None => writeln!(line, ",,,{status}"),
    };
}

/// Runs `ancf workspace`.
pub fn run(args: WorkspaceArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let mut files = Files::new([args.robot.robot.as_deref()]);
    let csv_out = match &args.csv {
        Some(p) => Some(files.output(p, "CSV file")?),
        None => None,
    };
    let svg_out = match &args.svg {
        Some(p) => Some(files.output(p, "SVG file")?),
        None => None,
    };
    let model = args.robot.model(&robot)?;
    let req = WorkspaceRequest {
        payloads_kg: args.payload_kg.clone(),
        monte_carlo: MonteCarlo {
            samples: args.samples,
            seed: args.seed,
            threads: args.threads,
            warm_start: args.warm_start,
        },
        estimator: if args.estimator == "points" {
            Estimator::Points
        } else {
            Estimator::default()
        },
        cell_mm: args.cell_mm,
        names: Names::Flags,
    };
    // Every k-th reached sample per payload is kept for the SVG's clouds.
    let keep_every = args
        .svg
        .as_ref()
        .map(|_| args.samples.div_ceil(SVG_POINTS_PER_PAYLOAD).max(1));
    let mut kept: Vec<Vec<[f64; 2]>> = vec![Vec::new(); req.payloads_kg.len()];
    let mut reached = vec![0usize; req.payloads_kg.len()];
    let mut csv = csv_out.map(|o| Sink::new(o).with_head(csv_header(model.sections())));
    let mut csv_error: Option<anyhow::Error> = None;
    let mut line = String::new();
    let total = (args.samples as u64).saturating_mul(args.payload_kg.len() as u64);
    let bar = progress(total, "workspace", "samples", args.quiet);
    let result = model.workspace(&req, &mut |k, s| {
        if let Some(b) = &bar {
            b.inc(1);
        }
        if let Some(tip) = s.tip_m() {
            if keep_every.is_some_and(|every| reached[k] % every == 0) {
                kept[k].push(tip);
            }
            reached[k] += 1;
        }
        if let Some(out) = csv.as_mut() {
            csv_line(&mut line, req.payloads_kg[k], s);
            if let Err(e) = out.write(&line) {
                csv_error = Some(e);
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = csv_error {
        return Err(e);
    }
    let out = result?;
    let csv_out = csv.map(Sink::finish).transpose()?;
    let svg_out = match svg_out {
        Some(mut o) => {
            o.write_str(&workspace_svg(&out, &kept)?)?;
            Some(o)
        }
        None => None,
    };
    // Renamed into place together, only once everything was computed.
    commit_all([csv_out, svg_out])?;
    let text = if args.json {
        json_line(&out.report())?
    } else {
        to_text(&out, &robot.label)
    };
    emit(&text)
}

/// The human-readable report.
fn to_text(out: &WorkspaceOut, robot_label: &str) -> String {
    let info = &out.info;
    let robot = info.model.robot();
    let mc = &info.monte_carlo;
    let mut o = String::new();
    let _ = (|| -> std::fmt::Result {
        writeln!(
            o,
            "robot      {robot_label}: {}, {:.4} m flexible length, base {}°",
            count(robot.sections().len(), "section"),
            robot.length_m(),
            trim(info.model.base_angle_deg(), 3)
        )?;
        writeln!(
            o,
            "sampling   {} per payload, seed {}, {}, {} solves, {:.2} s",
            count(mc.samples, "sample"),
            mc.seed,
            count(out.threads(), "thread"),
            info.solves(),
            out.time.as_secs_f64()
        )?;
        writeln!(o, "estimator  {}", info.estimator.describe(info.cell_m))?;
        writeln!(
            o,
            "  {:>12}  {:>12}  {:>10}  {:>8}  {:>7}  {:>8}  {:>9}",
            "payload [g]", "area [cm²]", "reduction", "samples", "failed", "snapped", "boundary"
        )?;
        for (k, r) in out.results.iter().enumerate() {
            let w = &r.workspace;
            writeln!(
                o,
                "  {:>12}  {:>12.2}  {:>10}  {:>8}  {:>7}  {:>8}  {:>9}",
                trim(w.payload_kg * 1e3, 3),
                w.area.area_m2 * 1e4,
                if k == 0 {
                    "-".to_string()
                } else {
                    format!("{:.1} %", r.reduction_pct)
                },
                w.stats.samples,
                w.stats.failed,
                w.stats.snapped,
                format!("{} pts", w.area.boundary_m.len())
            )?;
            if let Some(why) = r.untrusted(info.model.sections()) {
                writeln!(o, "  warning: area not to be trusted: {why}")?;
            }
            if w.off_grid > 0 {
                writeln!(
                    o,
                    "  warning: {} outside the grid (beyond 1.1 x the robot's reach), not counted",
                    count(w.off_grid, "tip")
                )?;
            }
        }
        if *robot == Robot::paper() && out.results.len() > 1 {
            writeln!(
                o,
                "paper      Fig. 9, hanging down: -37.5 % at 30 g, -63.8 % at 60 g (why ours differ: the ancf-workspace crate docs)"
            )?;
        }
        Ok(())
    })();
    o
}
