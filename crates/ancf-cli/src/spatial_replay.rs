//! `ancf replay` on a spatial robot file (`dimensions = 3`): chamber pressures in (the CSV
//! `ancf track` writes for a spatial robot), the replayed tip path out.
//!
//! The replay and its reports are `ancf_report::spatial_replay`; this module adds the CSV
//! of the replayed path, the notes, the summary text and the check of the file's
//! `# ancf track:` line (its robot and payload).

use std::fmt::Write as _;
use std::path::Path;

use ancf_report::csv::csv_field;
use ancf_report::input::{check_payload, num};
use ancf_report::spatial::SpatialModel;
use ancf_report::spatial_replay::{
    spatial_replay_file, spatial_track_origin, SpatialPressureFile, SpatialReplayRow,
    SpatialReplayStatus, SpatialReplaySummary,
};
use ancf_report::Names;
use anyhow::{bail, Result};

use crate::common::{count, progress, Files, JsonRows, Notes, Sink};
use crate::replay::{finish, Beyond, ReplayArgs};

/// The header of the replayed path: `[t_s,]x_m,y_m,z_m,qw,qx,qy,qz`, then
/// `ref_x_m,ref_y_m,ref_z_m,error_mm` when the input has a reference tip, then
/// `status,stable,negative_pivots,iterations`.
fn csv_header(timed: bool, reference: bool) -> String {
    let mut o = String::new();
    if timed {
        o.push_str("t_s,");
    }
    o.push_str("x_m,y_m,z_m,qw,qx,qy,qz");
    if reference {
        o.push_str(",ref_x_m,ref_y_m,ref_z_m,error_mm");
    }
    o.push_str(",status,stable,negative_pivots,iterations\n");
    o
}

/// One row of the replayed path, numbers in full (shortest round-trip form).
fn csv_row(r: &SpatialReplayRow, timed: bool, reference: bool) -> String {
    let rep = r.report();
    let mut f: Vec<String> = Vec::new();
    if timed {
        f.push(rep.t_s.map(|t| t.to_string()).unwrap_or_default());
    }
    match (rep.tip_m, rep.tip_quaternion) {
        (Some(t), Some(q)) => {
            f.extend(t.iter().map(f64::to_string));
            f.extend(q.iter().map(f64::to_string));
        }
        _ => f.extend(std::iter::repeat_n(String::new(), 7)),
    }
    if reference {
        match rep.reference_m {
            Some(t) => f.extend(t.iter().map(f64::to_string)),
            None => f.extend(std::iter::repeat_n(String::new(), 3)),
        }
        f.push(rep.error_mm.map(|e| e.to_string()).unwrap_or_default());
    }
    f.push(csv_field(&rep.status));
    f.push(rep.stable.map(|s| s.to_string()).unwrap_or_default());
    f.push(
        rep.negative_pivots
            .map(|n| n.to_string())
            .unwrap_or_default(),
    );
    f.push(rep.iterations.map(|n| n.to_string()).unwrap_or_default());
    let mut o = f.join(",");
    o.push('\n');
    o
}

/// The stderr line of a row that was skipped, failed or unstable.
fn note(label: &str, r: &SpatialReplayRow) -> Option<String> {
    let what = match &r.status {
        SpatialReplayStatus::Ok => return None,
        SpatialReplayStatus::Unstable(_) => format!(
            "{}: the arm would not stay there (e.g. it tips sideways out of its bending plane)",
            r.status.label()
        ),
        other => other.label(),
    };
    Some(format!("warning: {label}:{}: {what}", r.input.line))
}

/// The human-readable summary.
fn to_text(s: &SpatialReplaySummary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "replay     {}: {}; spatial robot {}; payload {} kg (unless per row)",
        s.input,
        count(s.rows, "row"),
        s.robot,
        num(s.payload_kg)
    );
    let _ = writeln!(
        o,
        "result     {} solved, {} skipped, {} failed, {} unstable",
        s.solved, s.skipped, s.failed, s.unstable
    );
    if let (Some(max), Some(mean), Some(cols)) = (s.max_error_mm, s.mean_error_mm, &s.reference) {
        let _ = writeln!(
            o,
            "error      to the file's {cols}: mean {mean:.3e} mm, max {max:.3e} mm"
        );
    }
    let _ = writeln!(
        o,
        "time       mean {:.1} µs, max {:.1} µs per row; total {:.2} ms",
        s.mean_solve_us, s.max_solve_us, s.total_ms
    );
    o
}

/// Checks the file's `# ancf track:` line against this run's robot and (for a replay)
/// payload: an error on a mismatch unless `--allow-mismatch`; a note for a file without
/// the line. A planar track's line is refused.
pub(crate) fn check_origin(
    t: &ancf_report::csv::Table,
    model: &SpatialModel,
    payload_kg: Option<f64>,
    allow: bool,
) -> Result<Option<String>> {
    let label = &t.label;
    let Some(line) = t.first_comment.as_deref() else {
        return Ok(Some(format!(
            "note: {label} has no `# ancf track:` line, so whether its pressures were computed for this robot and payload cannot be checked"
        )));
    };
    let Some((robot, mass)) = spatial_track_origin(line) else {
        if ancf_report::provenance::Provenance::parse(line, label).is_some() {
            bail!("{label} was computed by ancf track for a planar robot; {} is spatial (dimensions = 3)", model.label);
        }
        return Ok(Some(format!(
            "note: {label} has no `# ancf track:` line, so whether its pressures were computed for this robot and payload cannot be checked"
        )));
    };
    // Robots are compared by file name (track records the path as given).
    let name = |p: &str| {
        Path::new(p)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| p.to_string())
    };
    let mut why = Vec::new();
    if name(&robot) != name(&model.label) {
        why.push(format!("robot {robot}, not {}", model.label));
    }
    let per_row = t.column("payload_kg").is_some();
    if let Some(payload_kg) = payload_kg.filter(|m| !per_row && m.to_bits() != mass.to_bits()) {
        why.push(format!(
            "payload {} kg, not {} kg (--payload-kg)",
            num(mass),
            num(payload_kg)
        ));
    }
    if why.is_empty() {
        return Ok(None);
    }
    let why = why.join(" and ");
    if allow {
        Ok(Some(format!(
            "warning: {label} was computed for {why} (--allow-mismatch)"
        )))
    } else {
        let what = if payload_kg.is_some() {
            "the robot and payload"
        } else {
            "the robot"
        };
        bail!("{label} was computed for {why}: give {what} it was computed for, or --allow-mismatch to use it anyway")
    }
}

/// `ancf replay` on a spatial robot file.
pub fn run(args: ReplayArgs, path: &Path) -> Result<()> {
    if args.robot.base_angle_deg.is_some() {
        bail!("--base-angle-deg is for planar robots; a spatial robot's base orientation is its file's [base] orientation_quaternion or orientation_zyx_deg");
    }
    let model = SpatialModel::load(path)?;
    let mut files = Files::new([Some(args.pressures.as_path()), Some(path)]);
    let what = if args.json { "JSON report" } else { "CSV" };
    let sink = Sink::new(files.output_or_stdout(args.output.as_deref(), what)?);
    check_payload(args.payload_kg, Names::Flags)?;
    let mut beyond = Beyond::new(args.max_error_mm)?;
    let mut origin = None;
    let file = SpatialPressureFile::open(&args.pressures, &model, |t| {
        origin = check_origin(t, &model, Some(args.payload_kg), args.allow_mismatch)
            .map_err(|e| ancf_report::Error::invalid(crate::one_line_error(&e)))?;
        Ok(())
    })?;
    for w in &file.columns.warnings {
        eprintln!("{w}");
    }
    let label = file.label().to_string();
    let (timed, reference) = (file.columns.timed(), file.columns.has_reference());
    let (mut csv, mut json) = if args.json {
        (None, Some(JsonRows::start(sink, "points")?))
    } else {
        (Some(sink.with_head(csv_header(timed, reference))), None)
    };
    let mut notes = Notes::default();
    let bar = progress(file.rows as u64, "replay", "rows", args.quiet);
    let summary = spatial_replay_file::<anyhow::Error>(
        &file,
        &model,
        args.payload_kg,
        Names::Flags,
        |row| {
            if let Some(b) = &bar {
                b.inc(1);
            }
            if let Some(n) = note(&label, row) {
                notes.add(&n);
            }
            beyond.see(row.input.line, row.error_m());
            match (csv.as_mut(), json.as_mut()) {
                (Some(c), _) => c.write(&csv_row(row, timed, reference)),
                (None, Some(j)) => j.row(&row.report()),
                (None, None) => Ok(()),
            }
        },
    )?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(rest) = notes.rest("rows skipped, failed or unstable") {
        eprintln!("{rest}");
    }
    if let Some(origin) = origin {
        eprintln!("{origin}");
    }
    finish(&args, (csv, json), &summary, &to_text(&summary))?;
    beyond.check(&label)
}
