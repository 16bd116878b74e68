//! `ancf replay`: a pressure sequence in, the model's predicted tip path out.
//!
//! The replay and its reports are `ancf_report::replay`; this module adds the flags, the
//! CSV of the predicted path, the notes and the summary text. Rows are written as they are
//! solved.

use std::fmt::Write as _;
use std::path::PathBuf;

use ancf_report::csv::csv_field;
use ancf_report::input::{check_payload, num};
use ancf_report::provenance::{self, Provenance};
use ancf_report::replay::{replay_file, PressureFile, ReplayRow, ReplaySummary};
use ancf_report::{Names, PointStatus};
use anyhow::{bail, Result};

use crate::common::{count, emit, progress, Files, JsonRows, Notes, RobotArgs, Sink};

/// Arguments of `ancf replay`.
#[derive(clap::Args, Debug)]
#[command(
    next_display_order = 1,
    mut_arg("base_angle_deg", |a| a.help(
        "Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down). Use the one the pressures were computed for"
    ))
)]
pub struct ReplayArgs {
    /// Pressure sequence: the CSV `ancf track` writes, or any CSV with columns
    /// p1_kpa..pS_kpa (optional payload_kg, x_m,y_m targets, status); for a spatial robot
    /// p1_kpa..pN_kpa, one per chamber (optional t_s, payload_kg, tip_x_m,tip_y_m,tip_z_m
    /// or x_m,y_m,z_m to compare with).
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub robot: RobotArgs,
    /// Print one JSON object instead of the CSV.
    #[arg(long)]
    pub json: bool,
    /// Replay a file computed for another robot or base angle (its `# ancf track:` line)
    /// anyway.
    #[arg(long)]
    pub allow_mismatch: bool,
    /// Fail (after writing everything) when a row's error to its target exceeds this, mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub max_error_mm: Option<f64>,
    /// No progress bar (there is none anyway when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Write the CSV (or, with --json, the JSON) to this file instead of standard output
    /// (`-`: standard output).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The header of the predicted path: `x_m,y_m,angle_rad`, then
/// `target_x_m,target_y_m,error_mm` when the input has targets, then `status,iterations`.
fn csv_header(targets: bool) -> String {
    let mut o = String::from("x_m,y_m,angle_rad");
    if targets {
        o.push_str(",target_x_m,target_y_m,error_mm");
    }
    o.push_str(",status,iterations\n");
    o
}

/// One row of the predicted path.
fn csv_row(p: &ReplayRow, targets: bool) -> String {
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
    let mut o = f.join(",");
    o.push('\n');
    o
}

/// The stderr line of a row that was skipped, failed or snapped.
fn note(label: &str, p: &ReplayRow) -> Option<String> {
    let what = match &p.status {
        PointStatus::Ok => return None,
        PointStatus::SnapThrough(n) if p.from_rest => format!(
            "snap-through: on the way from rest to these pressures the robot snaps ({n}×) onto another equilibrium branch"
        ),
        PointStatus::SnapThrough(n) => format!(
            "snap-through: from the previous row's equilibrium the robot snaps ({n}×) to another one, so the tip jumps"
        ),
        other => other.label(),
    };
    Some(format!("warning: {label}:{}: {what}", p.line))
}

/// The human-readable summary.
fn to_text(s: &ReplaySummary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "replay     {}: {}; robot {}; base {}°",
        s.input,
        count(s.rows, "row"),
        s.robot,
        s.base_angle_deg
    );
    let _ = writeln!(
        o,
        "result     {} solved, {} skipped, {} failed, {}",
        s.solved,
        s.skipped,
        s.failed,
        count(s.snap_throughs, "snap-through")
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

/// Runs `ancf replay`: the report goes to `-o` or stdout; notes and, when the report goes to
/// stdout as CSV, the summary go to stderr.
pub fn run(args: ReplayArgs) -> Result<()> {
    if let Some(path) = args.robot.robot.clone() {
        if ancf_robot_file::spatial::file_dimensions(&path)? == 3 {
            return crate::spatial_replay::run(args, &path);
        }
    }
    let robot = args.robot.load()?;
    let mut files = Files::new([Some(args.pressures.as_path()), args.robot.robot.as_deref()]);
    let what = if args.json { "JSON report" } else { "CSV" };
    let sink = Sink::new(files.output_or_stdout(args.output.as_deref(), what)?);
    check_payload(args.payload_kg, Names::Flags)?;
    let mut beyond = Beyond::new(args.max_error_mm)?;
    let model = args.robot.model(&robot)?;
    let ours = Provenance::of(&robot.label, model.robot(), args.payload_kg);
    let mut origin = None;
    // Checked row by row, not held: the file is read again for the replay.
    let file = PressureFile::open(&args.pressures, &model, |t| {
        origin = provenance::check(t, &ours, args.allow_mismatch, "--allow-mismatch")?;
        Ok(())
    })?;
    for w in &file.warnings {
        eprintln!("{w}");
    }
    let label = file.label().to_string();
    let targets = file.has_targets;
    let (mut csv, mut json) = if args.json {
        (None, Some(JsonRows::start(sink, "points")?))
    } else {
        (Some(sink.with_head(csv_header(targets))), None)
    };
    let mut notes = Notes::default();
    let bar = progress(file.rows as u64, "replay", "rows", args.quiet);
    let summary = replay_file::<anyhow::Error>(
        &file,
        &model,
        &robot.label,
        args.payload_kg,
        Names::Flags,
        |row| {
            if let Some(b) = &bar {
                b.inc(1);
            }
            if let Some(n) = note(&label, row) {
                notes.add(&n);
            }
            beyond.see(row.line, row.error_m());
            match (csv.as_mut(), json.as_mut()) {
                (Some(c), _) => c.write(&csv_row(row, targets)),
                (None, Some(j)) => j.row(&row.report()),
                (None, None) => Ok(()),
            }
        },
    )?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(rest) = notes.rest("rows skipped, failed or snapped") {
        eprintln!("{rest}");
    }
    if let Some(w) = summary.stretch_warning() {
        eprintln!("{w}");
    }
    // Said once the file was replayed (an error stays one line).
    if let Some(origin) = origin {
        eprintln!("{origin}");
    }
    finish(&args, (csv, json), &summary, &to_text(&summary))?;
    beyond.check(&label)
}

/// Rows beyond `--max-error-mm` (checked to be a distance): how many, and the first's line
/// and error, mm. Shared by the planar and the spatial replay.
pub(crate) struct Beyond {
    max_mm: Option<f64>,
    count: usize,
    first: Option<(usize, f64)>,
}

impl Beyond {
    /// Counts rows beyond `max_mm` (none if `None`); refuses a limit that is not a distance.
    pub(crate) fn new(max_mm: Option<f64>) -> Result<Self> {
        if let Some(x) = max_mm {
            if !(x.is_finite() && x >= 0.0) {
                bail!(
                    "--max-error-mm must be a finite, non-negative distance (got {})",
                    num(x)
                );
            }
        }
        Ok(Beyond {
            max_mm,
            count: 0,
            first: None,
        })
    }

    /// One replayed row: its input line and its tip's error against the file's, m.
    pub(crate) fn see(&mut self, line: usize, error_m: Option<f64>) {
        if let (Some(max), Some(e)) = (self.max_mm, error_m) {
            if e * 1e3 > max {
                self.count += 1;
                self.first.get_or_insert((line, e * 1e3));
            }
        }
    }

    /// The command's error if any row was beyond the limit (after the output is written).
    pub(crate) fn check(&self, label: &str) -> Result<()> {
        if let (Some(max), Some((line, e))) = (self.max_mm, self.first) {
            bail!(
                "{label}: {} beyond --max-error-mm {} (first: line {line}, {e:.3e} mm)",
                count(self.count, "row"),
                num(max)
            );
        }
        Ok(())
    }
}

/// Writes a replay's CSV or JSON report (committed into place), then its text summary
/// unless `--json` (to stdout when the report went to a file, else to stderr).
pub(crate) fn finish(
    args: &ReplayArgs,
    (csv, json): (Option<Sink>, Option<JsonRows>),
    summary: &impl serde::Serialize,
    text: &str,
) -> Result<()> {
    let out = match (csv, json) {
        (Some(c), _) => c.finish()?,
        (None, Some(j)) => j.finish(summary)?,
        (None, None) => unreachable!("replay writes the CSV or the JSON"),
    };
    out.commit()?;
    if !args.json {
        match &args.output {
            Some(p) if !crate::output::is_dash(p) => emit(text)?,
            _ => eprint!("{text}"),
        }
    }
    Ok(())
}
