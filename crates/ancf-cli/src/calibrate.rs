//! `ancf calibrate`: fit the model to measured static poses (motion capture).
//!
//! The fit, its statistics and the JSON report are `ancf_report::calibrate`; this module adds
//! the flags, the text report, the fitted robot file (`--robot-out`, through the robot-file
//! writer, keys at their defaults left out) and the SVG of measured vs predicted markers.

use std::fmt::Write as _;
use std::num::NonZeroUsize;
use std::path::PathBuf;

use ancf_report::calibrate::data::read_marker_offsets;
use ancf_report::calibrate::report::{CalibrationReport, Residuals};
use ancf_report::calibrate::{calibrate, CalibrateRequest, Calibration, Loss};
use ancf_report::csv::Table;
use ancf_robot_file::RobotFile;
use anyhow::Result;
use clap::Args;

use crate::common::{commit_all, emit, json_line, trim, Files, RobotArgs};
use crate::plot::calibration::calibration_svg;

/// The header a poses file should start with, for the message of a file without.
const POSES_HEADER: &str = "p1_kpa,p2_kpa,payload_kg,tip_x_m,tip_y_m";

/// `ancf calibrate`.
#[derive(Args, Debug)]
#[command(next_display_order = 1)]
pub struct CalibrateArgs {
    /// Measured poses (CSV): p1_kpa..pS_kpa, optional payload_kg and base_angle_deg, marker
    /// pairs tip_x_m,tip_y_m and s1_x_m,s1_y_m.. (an empty cell is a lost marker), optional
    /// tip_angle_deg.
    #[arg(long, value_name = "POSES.csv")]
    data: PathBuf,
    #[command(flatten)]
    robot: RobotArgs,
    /// Parameters to fit, comma separated: ei, chambers, density, base-angle, frame,
    /// plates (plate_length_m, plate_mass_kg), chamber-curves (the quadratic chamber terms,
    /// and the cubic ones where the start robot has them), ei-pressure (ei_per_kpa_n_m2); the
    /// others stay at the start robot's values.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        num_args = 1,
        required = true
    )]
    fit: Vec<String>,
    /// Marker offsets (TOML, one table per marker: tangent_m, normal_m in the local frame of
    /// its attachment point); default zero.
    #[arg(long, value_name = "MARKERS.toml")]
    markers: Option<PathBuf>,
    /// Fraction of the rows held out of the fit, chosen by --seed; their prediction error is
    /// reported separately.
    #[arg(long, value_name = "F")]
    holdout: Option<f64>,
    /// Seed of the held-out choice.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
    /// Loss: l2 (least squares) or huber (down-weights outliers such as a swapped marker).
    #[arg(long, value_name = "LOSS", default_value = "l2", value_parser = ["l2", "huber"])]
    loss: String,
    /// The units are as the column names say: turns off the millimetres-in-metres guard.
    #[arg(long)]
    units_checked: bool,
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, value_name = "T")]
    threads: Option<NonZeroUsize>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Write the fitted robot as a robot file (the frame is not part of it).
    #[arg(long, value_name = "OUT.toml")]
    robot_out: Option<PathBuf>,
    /// Draw measured vs predicted marker positions, the worst residuals marked.
    #[arg(long, value_name = "OUT.svg")]
    svg: Option<PathBuf>,
}

/// Runs `ancf calibrate`.
pub fn run(args: CalibrateArgs) -> Result<()> {
    let loaded = args.robot.load()?;
    // Every output is checked (not an input, writable) before the fit runs.
    let mut files = Files::new([
        args.robot.robot.as_deref(),
        Some(args.data.as_path()),
        args.markers.as_deref(),
    ]);
    let mut robot_out = match &args.robot_out {
        Some(p) => Some(files.output(p, "robot file")?),
        None => None,
    };
    let mut svg_out = match &args.svg {
        Some(p) => Some(files.output(p, "SVG file")?),
        None => None,
    };
    let model = args.robot.model(&loaded)?;
    let table = Table::read_expecting(&args.data, POSES_HEADER)?;
    let markers = match &args.markers {
        Some(p) => read_marker_offsets(p)?,
        None => Default::default(),
    };
    let mut request = CalibrateRequest::new(*model.robot(), &loaded.label, &table, &[]);
    request.fit = args.fit.clone();
    request.markers = markers;
    request.holdout = args.holdout;
    request.seed = args.seed;
    request.loss = if args.loss == "huber" {
        Loss::Huber
    } else {
        Loss::L2
    };
    request.units_checked = args.units_checked;
    request.threads = args.threads.map(NonZeroUsize::get);
    let c = calibrate(&request)?;
    for w in &c.report.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(out) = robot_out.as_mut() {
        out.write_str(&robot_file_text(&c))?;
    }
    if let Some(out) = svg_out.as_mut() {
        out.write_str(&calibration_svg(&c)?)?;
    }
    if args.json {
        emit(&json_line(&c.report)?)?;
    } else {
        emit(&text(&c.report))?;
    }
    commit_all([robot_out, svg_out])
}

/// The fitted robot as a robot file, with a header saying where it came from.
pub fn robot_file_text(c: &Calibration) -> String {
    let r = &c.report;
    let mut out = format!(
        "# Calibrated by `ancf calibrate` from {} ({} fitted; fit {}),\n# starting from {}.\n",
        r.data,
        ancf_report::csv::count(r.fitted_poses, "pose"),
        r.fit.join(","),
        r.robot
    );
    if r.fit.iter().any(|f| f == "frame") {
        let f = &r.frame;
        let _ = writeln!(
            out,
            "# The mocap frame (not part of the robot): x {} m, y {} m, rotation {} deg.",
            f.x_m, f.y_m, f.angle_deg
        );
    }
    out.push('\n');
    out.push_str(&RobotFile::from_robot(&c.robot).to_toml_string());
    out
}

fn mm(v: f64) -> String {
    trim(v * 1e3, 3)
}

fn residual_lines(o: &mut String, head: &str, r: &Residuals, start: Option<&Residuals>) {
    let _ = write!(
        o,
        "{head:<11}{}: RMS {} mm",
        ancf_report::csv::count(r.poses, "pose"),
        mm(r.rms_m)
    );
    if let Some(s) = start {
        let _ = write!(o, " (start {} mm)", mm(s.rms_m));
    }
    let _ = writeln!(o, ", max {} mm", mm(r.max_m));
    for m in &r.markers {
        let worst: Vec<String> = m
            .worst
            .iter()
            .take(3)
            .map(|w| format!("line {}: {}", w.line, mm(w.residual_m)))
            .collect();
        let _ = writeln!(
            o,
            "  {:<9}{} seen: RMS {} mm, max {} mm (worst {})",
            m.marker,
            m.count,
            mm(m.rms_m),
            mm(m.max_m),
            worst.join(", ")
        );
    }
}

/// The text report.
pub fn text(r: &CalibrationReport) -> String {
    let mut o = String::new();
    let held = r.holdout.as_ref().map_or(0, |h| h.lines.len());
    let _ = writeln!(
        o,
        "calibrate  {}: {}, {} fitted, {} held out, {} left out; robot {}",
        r.data,
        ancf_report::csv::count(r.rows, "row"),
        r.fitted_poses,
        held,
        r.left_out.len(),
        r.robot
    );
    let s = &r.solver;
    let _ = writeln!(
        o,
        "solver     fit {} ({}), loss {}: {} LM steps ({} kept, {} rejected for a failing pose), {}; {} ms on {}",
        r.fit.join(","),
        ancf_report::csv::count(r.parameters.len(), "parameter"),
        if matches!(r.loss, Loss::Huber) { "huber" } else { "l2" },
        s.iterations,
        s.accepted,
        s.failed_steps,
        if s.converged { "converged" } else { "NOT converged (iteration cap)" },
        trim(s.time_ms, 1),
        ancf_report::csv::count(s.threads, "thread")
    );
    let _ = writeln!(
        o,
        "{:<40} {:>13} {:>13} {:>11}  95 % interval",
        "parameter", "start", "value", "std error"
    );
    for p in &r.parameters {
        let name = format!("{} [{}]", p.name, p.unit);
        let (se, ci) = match (p.std_error, p.ci95) {
            (Some(se), Some([lo, hi])) => (format!("{se:.4e}"), format!("[{lo:.6e}, {hi:.6e}]")),
            _ => ("—".into(), "not determined".into()),
        };
        let _ = writeln!(
            o,
            "{name:<40} {:>13.6e} {:>13.6e} {se:>11}  {ci}",
            p.start, p.value
        );
    }
    residual_lines(&mut o, "residuals", &r.residuals, Some(&r.start_residuals));
    let _ = writeln!(
        o,
        "           σ = {} mm per coordinate ({} of freedom); correlation condition number {:.3e}",
        mm(r.residual_std_m),
        ancf_report::csv::count(r.dof, "degree"),
        r.condition_number
    );
    if let Some(h) = &r.holdout {
        residual_lines(&mut o, "held out", &h.fitted, Some(&h.start));
    }
    for l in &r.left_out {
        let _ = writeln!(o, "left out   line {}: {}", l.line, l.reason);
    }
    o
}
