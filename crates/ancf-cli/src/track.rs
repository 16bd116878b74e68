//! `ancf track`: a trajectory of tip targets in, the feedforward pressure sequence out.
//!
//! The tracking and its reports are `ancf_report::track` (which explains which solution is
//! chosen, point by point); this module adds the flags, the pressure CSV, the notes and
//! summary text and the SVG. Rows are written as they are solved.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ancf_report::csv::csv_field;
use ancf_report::input::num;
use ancf_report::provenance::Provenance;
use ancf_report::replay::PressureRow;
use ancf_report::status::reason;
use ancf_report::track::{track, TrackRequest, TrackRow, TrackSummary};
use ancf_report::trajectory::{AngleUnit, Trajectory};
use ancf_report::{Names, PointStatus};
use anyhow::{bail, Result};

use crate::common::{
    commit_all, count, emit, join, progress, Files, JsonRows, Notes, RobotArgs, Sink,
};
use crate::plot::trajectory::Sketch;

/// Arguments of `ancf track`.
#[derive(clap::Args, Debug)]
#[command(next_display_order = 1)]
pub struct TrackArgs {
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub robot: RobotArgs,
    /// Write the pressure CSV (or, with --json, the JSON) to this file instead of standard
    /// output (`-`: standard output).
    #[arg(short = 'o', long = "output", value_name = "PRESSURES.csv")]
    pub output: Option<PathBuf>,
    /// Print one JSON object (points and summary) instead of the CSV.
    #[arg(long)]
    pub json: bool,
    /// Also draw the targets, the predicted tip path and a few backbone shapes into this SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// No progress bar (there is none anyway when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Exit 0 even if some points are unreachable (their rows have no pressures).
    #[arg(long)]
    pub allow_unreachable: bool,
    /// Exit 0 even if the trajectory leaves its solution branch (such points are solved cold
    /// and marked branch-jump: the robot would jump there; spatial robots: points reached by
    /// a jump from the previous one).
    #[arg(long)]
    pub allow_branch_jumps: bool,
}

/// Backbone shapes in `track --svg`.
const SVG_SHAPES: usize = 5;

/// The header of the pressure CSV (after the `# ancf track:` line):
/// `x_m,y_m[,angle],payload_kg,p1_kpa..pS_kpa,m1_n_m..mS_n_m,status,iterations` (the angle
/// column, as in the input, only for pose targets).
fn csv_header(sections: usize, angle: Option<AngleUnit>) -> String {
    let mut cols: Vec<String> = vec!["x_m".into(), "y_m".into()];
    if let Some(unit) = angle {
        cols.push(unit.column().into());
    }
    cols.push("payload_kg".into());
    cols.extend((1..=sections).map(|i| format!("p{i}_kpa")));
    cols.extend((1..=sections).map(|i| format!("m{i}_n_m")));
    cols.extend(["status".into(), "iterations".into()]);
    let mut o = cols.join(",");
    o.push('\n');
    o
}

/// One row of the pressure CSV. Numbers are written in full (shortest round-trip form), so
/// replaying them reproduces the solution.
fn csv_row(row: &TrackRow, sections: usize, angle: Option<AngleUnit>) -> String {
    let mut f = vec![row.x_m.to_string(), row.y_m.to_string()];
    if let (Some(unit), Some(a)) = (angle, row.angle_rad) {
        f.push(unit.from_rad(a).to_string());
    }
    f.push(row.payload_kg.to_string());
    let numbers = |v: Option<Vec<f64>>| -> Vec<String> {
        v.map_or_else(
            || vec![String::new(); sections],
            |v| v.iter().map(f64::to_string).collect(),
        )
    };
    f.extend(numbers(row.step.pressures_kpa()));
    f.extend(numbers(row.step.torques_n_m()));
    f.push(csv_field(&row.step.status.label()));
    f.push(
        row.step
            .iterations()
            .map(|i| i.to_string())
            .unwrap_or_default(),
    );
    let mut o = f.join(",");
    o.push('\n');
    o
}

/// The stderr line of a point that is not `ok`.
fn note(label: &str, row: &TrackRow) -> Option<String> {
    let at = format!(
        "{label}:{}: target ({}, {}) m",
        row.line,
        num(row.x_m),
        num(row.y_m)
    );
    match &row.step.status {
        PointStatus::BranchJump(why) => Some(format!(
            "warning: {at}: branch jump: from the previous point, {}; solved cold on another branch (pressures {} kPa), so the robot would jump here",
            reason(why),
            join(&row.step.pressures_kpa().unwrap_or_default(), 1)
        )),
        PointStatus::Unreachable(why) => Some(format!(
            "warning: {at}: unreachable: {}",
            reason(why)
        )),
        _ => None,
    }
}

/// The human-readable summary.
fn to_text(s: &TrackSummary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "track      {}: {}; robot {}; payload {} kg (unless per point); base {}°",
        s.trajectory,
        count(s.points, "point"),
        s.robot,
        s.payload_kg,
        s.base_angle_deg
    );
    let _ = writeln!(
        o,
        "result     {} ok, {}, {} unreachable",
        s.ok,
        count(s.branch_jumps, "branch jump"),
        s.unreachable
    );
    if let Some(p) = s.max_abs_pressure_kpa {
        let _ = writeln!(o, "pressure   max |P| = {p:.1} kPa");
    }
    let _ = writeln!(
        o,
        "time       mean {:.1} µs, max {:.1} µs per point; total {:.1} ms incl. {} ({:.1} ms)",
        s.mean_solve_us,
        s.max_solve_us,
        s.total_ms,
        count(s.atlas_builds, "atlas build"),
        s.atlas_ms
    );
    o
}

/// The title of the SVG.
fn svg_title(s: &TrackSummary) -> String {
    let name = Path::new(&s.trajectory)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| s.trajectory.clone());
    format!(
        "ancf track {name}: {}, payload {} kg, max |P| {:.0} kPa, {}, {} unreachable",
        count(s.points, "point"),
        s.payload_kg,
        s.max_abs_pressure_kpa.unwrap_or(0.0),
        count(s.branch_jumps, "branch jump"),
        s.unreachable
    )
}

/// Runs `ancf track`: the CSV (or the JSON with `--json`) goes to `-o` or stdout; a note
/// per branch jump or unreachable point, and the summary when the CSV goes to stdout, go to
/// stderr (the summary goes to stdout when the CSV goes to a file). Fails (after writing everything) on unreachable points and branch jumps
/// unless they are allowed.
pub fn run(args: TrackArgs) -> Result<()> {
    if let Some(path) = args.robot.robot.clone() {
        if ancf_robot_file::spatial::file_dimensions(&path)? == 3 {
            return crate::spatial_track::run_track(args, &path);
        }
    }
    let robot = args.robot.load()?;
    ancf_report::input::check_payload(args.payload_kg, Names::Flags)?;
    let mut files = Files::new([Some(args.trajectory.as_path()), args.robot.robot.as_deref()]);
    let what = if args.json {
        "JSON report"
    } else {
        "pressure CSV"
    };
    let main = files.output_or_stdout(args.output.as_deref(), what)?;
    let svg_out = match &args.svg {
        Some(p) => Some(files.output(p, "SVG file")?),
        None => None,
    };
    let trajectory = Trajectory::read(&args.trajectory)?;
    for c in &trajectory.ignored_columns {
        eprintln!(
            "warning: {}:{}: column {c:?} is not used by track (known: x_m, y_m, payload_kg, angle_deg, angle_rad)",
            trajectory.label, trajectory.header_line
        );
    }
    let model = args.robot.model(&robot)?;
    let (sections, angle, label) = (model.sections(), trajectory.angle, trajectory.label.clone());
    // The first line of the CSV: what the pressures are for (checked by replay and send).
    let provenance = Provenance::of(&robot.label, model.robot(), args.payload_kg);
    let req = TrackRequest {
        model,
        robot_label: robot.label,
        trajectory,
        payload_kg: args.payload_kg,
        names: Names::Flags,
    };
    // `-o` receives exactly what would go to standard output: the CSV, or the JSON.
    let (mut csv, mut json) = match args.json {
        true => (None, Some(JsonRows::start(Sink::new(main), "points")?)),
        false => (
            Some(Sink::new(main).with_head(format!(
                "{}{}",
                provenance.line(),
                csv_header(sections, angle)
            ))),
            None,
        ),
    };
    let mut sketch = match &args.svg {
        Some(_) => Some(Sketch::new(
            &req.model,
            &label,
            args.payload_kg,
            req.trajectory.points.iter().map(|p| (p.x_m, p.y_m)),
            SVG_SHAPES,
        )?),
        None => None,
    };
    let mut notes = Notes::default();
    let bar = progress(
        req.trajectory.points.len() as u64,
        "track",
        "points",
        args.quiet,
    );
    let done = track::<anyhow::Error>(&req, |row| {
        if let Some(b) = &bar {
            b.inc(1);
        }
        if let Some(n) = note(&label, row) {
            notes.add(&n);
        }
        if let Some(c) = csv.as_mut() {
            c.write(&csv_row(row, sections, angle))?;
        }
        if let Some(j) = json.as_mut() {
            j.row(&row.report())?;
        }
        if let Some(s) = sketch.as_mut() {
            s.add(row.x_m, row.y_m, &row.step.status, &pressure_row(row))?;
        }
        Ok(())
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(rest) = notes.rest("points not ok") {
        let mut lines = Vec::new();
        if !done.unreachable_lines.is_empty() {
            lines.push(format!("unreachable: lines {}", done.unreachable_lines));
        }
        if !done.branch_jump_lines.is_empty() {
            lines.push(format!("branch jumps: lines {}", done.branch_jump_lines));
        }
        eprintln!("{rest}: {}", lines.join("; "));
    }
    let summary = &done.summary;
    let main = match (csv, json) {
        (Some(c), _) => c.finish()?,
        (None, Some(j)) => j.finish(summary)?,
        (None, None) => unreachable!("track writes the CSV or the JSON"),
    };
    let svg_out = match (svg_out, sketch) {
        (Some(mut out), Some(sketch)) => {
            let svg = sketch.svg(&svg_title(summary))?;
            out.write_str(&svg)?;
            Some(out)
        }
        _ => None,
    };
    // All outputs renamed into place together, after everything was computed.
    commit_all([Some(main), svg_out])?;
    if !args.json {
        match &args.output {
            Some(p) if !crate::output::is_dash(p) => emit(&to_text(summary))?,
            _ => eprint!("{}", to_text(summary)),
        }
    }
    match done.failure(args.allow_unreachable, args.allow_branch_jumps) {
        Some(why) => bail!("{why}"),
        None => Ok(()),
    }
}

/// The row as the robot would be driven: its pressures (none where unreachable) and
/// payload, for the replay that predicts the tip path of the SVG.
fn pressure_row(row: &TrackRow) -> PressureRow {
    PressureRow {
        line: row.line,
        pressures_kpa: row.step.pressures_kpa(),
        payload_kg: Some(row.payload_kg),
        target_m: None,
        status: None,
    }
}
