//! `ancf inverse` and `ancf track` on a spatial robot file (`dimensions = 3`): tip targets
//! `[x, y, z]` in, one pressure per chamber out.
//!
//! The solves and reports are `ancf_report::spatial_track`; this module adds the flags, the
//! pressure CSV and the text. Outputs go through the same atomic helpers as the planar
//! track (a file appears only when everything was computed).

use std::fmt::Write as _;
use std::path::Path;

use ancf_report::csv::csv_field;
use ancf_report::input::num;
use ancf_report::spatial::SpatialModel;
use ancf_report::spatial_track::{
    spatial_track, SpatialStatus, SpatialTrackRequest, SpatialTrackRow, SpatialTrackSummary,
    SpatialTrajectory,
};
use ancf_report::Names;
use anyhow::{bail, Result};

use crate::common::{
    commit_all, count, emit, join, json_line, progress, Files, JsonRows, Notes, RobotArgs, Sink,
};
use crate::plot::spatial_track::{svg_title, SpatialSketch};
use crate::track::TrackArgs;

/// Arguments of `ancf inverse`.
#[derive(clap::Args, Debug)]
#[command(next_display_order = 1)]
pub struct InverseArgs {
    /// Tip target, m: x,y,z for a spatial robot (global frame), e.g.
    /// --target-m=0.05,0,-0.28; x,y for a planar one, e.g. --target-m=0.05,-0.28.
    #[arg(
        long = "target-m",
        value_name = "X,Y[,Z]",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1,
        required = true
    )]
    pub target_m: Vec<f64>,
    /// Direction of the tip tangent dx,dy,dz (unitless, normalised), e.g. --direction=0,0,-1:
    /// the pointing inverse (position and direction; for three-section arms).
    #[arg(
        long,
        value_name = "DX,DY,DZ",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pub direction: Option<Vec<f64>>,
    /// Mass hanging at the tip, kg.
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
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Planar 3-section robots: the tip angle to reach too, rad.
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub target_angle_rad: Option<f64>,
    /// Planar robots: every distinct stable solution (smallest largest relative pressure
    /// first), not only the first.
    #[arg(long)]
    pub all: bool,
}

/// Runs `ancf inverse` (spatial robots): the least-pressure chamber pressures that put the
/// tip at the target, as text or JSON.
pub fn run_inverse(args: InverseArgs) -> Result<()> {
    let Some(path) = args.robot.robot.clone() else {
        return crate::inverse::run_planar(args);
    };
    if ancf_robot_file::spatial::file_dimensions(&path)? != 3 {
        return crate::inverse::run_planar(args);
    }
    if args.target_angle_rad.is_some() || args.all {
        bail!("--target-angle-rad and --all are for planar robots; a spatial inverse gives the least-pressure solution of an x,y,z target");
    }
    if args.robot.base_angle_deg.is_some() {
        bail!("--base-angle-deg is for planar robots; a spatial robot's base orientation is its file's [base] orientation_quaternion or orientation_zyx_deg");
    }
    let target: [f64; 3] = match args.target_m.as_slice() {
        [x, y, z] => [*x, *y, *z],
        v => bail!(
            "--target-m: {} values given; a spatial target is x,y,z in m (this robot has dimensions = 3)",
            v.len()
        ),
    };
    if !target.iter().all(|v| v.is_finite()) {
        bail!("--target-m: the target must be finite, m");
    }
    let direction: Option<[f64; 3]> = match args.direction.as_deref() {
        None => None,
        Some([x, y, z]) => Some([*x, *y, *z]),
        Some(v) => bail!(
            "--direction: {} values given; a direction is dx,dy,dz (unitless)",
            v.len()
        ),
    };
    let model = SpatialModel::load(&path)?;
    let row = model.inverse_pointing(target, direction, args.payload_kg, Names::Flags)?;
    if args.json {
        return emit(&json_line(&row)?);
    }
    let p = row.pressures_kpa.clone().unwrap_or_default();
    // No "-0.000000" for a coordinate that is zero to the printed digits.
    let tip = row
        .tip_m
        .unwrap_or_default()
        .map(|v| if v.abs() < 5e-7 { 0.0 } else { v });
    let mut o = String::new();
    let _ = writeln!(
        o,
        "robot      {}: spatial, {} chambers; payload {} kg",
        model.label,
        p.len(),
        num(args.payload_kg)
    );
    let _ = writeln!(
        o,
        "target     ({}, {}, {}) m",
        num(target[0]),
        num(target[1]),
        num(target[2])
    );
    let _ = writeln!(o, "pressures  {} kPa", join(&p, 3));
    let _ = writeln!(
        o,
        "tip        ({:.6}, {:.6}, {:.6}) m, {:.2e} m from the target",
        tip[0],
        tip[1],
        tip[2],
        row.distance_m.unwrap_or(0.0)
    );
    if let (Some(d), Some(t), Some(e)) = (
        row.target.direction,
        row.tip_direction,
        row.direction_error_deg,
    ) {
        let _ = writeln!(
            o,
            "direction  ({:.6}, {:.6}, {:.6}) wanted, tip tangent ({:.6}, {:.6}, {:.6}), {e:.2e} deg off",
            d[0], d[1], d[2], t[0], t[1], t[2]
        );
    }
    let _ = writeln!(
        o,
        "solve      {} in {:.1} µs",
        count(row.forward_solves, "forward solve"),
        row.solve_us
    );
    emit(&o)
}

/// The header of the spatial pressure CSV (after the `# ancf track:` line); a pointing
/// track (directions given) adds `tip_dir_x,tip_dir_y,tip_dir_z,direction_error_deg`.
fn csv_header(chambers: usize, timed: bool, pointing: bool) -> String {
    let mut cols: Vec<String> = Vec::new();
    if timed {
        cols.push("t_s".into());
    }
    cols.extend(["x_m".into(), "y_m".into(), "z_m".into()]);
    cols.extend((1..=chambers).map(|i| format!("p{i}_kpa")));
    cols.extend(["tip_x_m".into(), "tip_y_m".into(), "tip_z_m".into()]);
    if pointing {
        cols.extend(
            ["tip_dir_x", "tip_dir_y", "tip_dir_z", "direction_error_deg"].map(String::from),
        );
    }
    cols.extend(["status".into(), "forward_solves".into()]);
    let mut o = cols.join(",");
    o.push('\n');
    o
}

/// One row of the spatial pressure CSV, numbers in full (shortest round-trip form).
fn csv_row(row: &SpatialTrackRow, chambers: usize, timed: bool, pointing: bool) -> String {
    let mut f: Vec<String> = Vec::new();
    if timed {
        f.push(row.target.t_s.map(|t| t.to_string()).unwrap_or_default());
    }
    f.extend(row.target.target_m.iter().map(f64::to_string));
    match &row.pressures_kpa {
        Some(p) => f.extend(p.iter().map(f64::to_string)),
        None => f.extend(std::iter::repeat_n(String::new(), chambers)),
    }
    match &row.tip_m {
        Some(t) => f.extend(t.iter().map(f64::to_string)),
        None => f.extend(std::iter::repeat_n(String::new(), 3)),
    }
    if pointing {
        match (&row.tip_direction, row.direction_error_deg, &row.tip_m) {
            (Some(d), Some(e), Some(_)) => {
                f.extend(d.iter().map(f64::to_string));
                f.push(e.to_string());
            }
            _ => f.extend(std::iter::repeat_n(String::new(), 4)),
        }
    }
    f.push(csv_field(row.status.label()));
    f.push(row.forward_solves.to_string());
    let mut o = f.join(",");
    o.push('\n');
    o
}

/// The human-readable summary.
fn to_text(s: &SpatialTrackSummary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "track      {}: {}; spatial robot {}; payload {} kg",
        s.trajectory,
        count(s.points, "point"),
        s.robot,
        s.payload_kg
    );
    // Branch jumps only when there are some: the line of a continuous track stays as it was.
    let jumps = match s.branch_jumps {
        0 => String::new(),
        n => format!("{}, ", count(n, "branch jump")),
    };
    let _ = writeln!(
        o,
        "result     {} ok, {jumps}{} unreachable, {} failed",
        s.ok, s.unreachable, s.failed
    );
    if let Some(p) = s.max_pressure_kpa {
        let _ = writeln!(o, "pressure   max P = {p:.1} kPa");
    }
    let _ = writeln!(
        o,
        "time       mean {:.1} µs, max {:.1} µs per point",
        s.mean_solve_us, s.max_solve_us
    );
    o
}

/// `ancf track` on a spatial robot file.
pub fn run_track(args: TrackArgs, path: &Path) -> Result<()> {
    if args.robot.base_angle_deg.is_some() {
        bail!("--base-angle-deg is for planar robots; a spatial robot's base orientation is its file's [base] orientation_quaternion or orientation_zyx_deg");
    }
    let model = SpatialModel::load(path)?;
    let mut files = Files::new([Some(args.trajectory.as_path()), Some(path)]);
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
    let trajectory = SpatialTrajectory::read(&args.trajectory)?;
    for c in &trajectory.ignored_columns {
        eprintln!(
            "warning: {}: column {c:?} is not used by a spatial track (known: x_m, y_m, z_m, t_s, dir_x, dir_y, dir_z)",
            trajectory.label
        );
    }
    let chambers = model.spec.chamber_limits_kpa().len();
    let timed = trajectory.points.iter().any(|p| p.t_s.is_some());
    let pointing = trajectory.points.iter().any(|p| p.direction.is_some());
    let req = SpatialTrackRequest {
        model: &model,
        points: &trajectory.points,
        trajectory: trajectory.label.clone(),
        payload_kg: args.payload_kg,
        names: Names::Flags,
    };
    let head = format!(
        "# ancf track: spatial robot {}, payload {} kg, pressures one per chamber, section by section\n{}",
        model.label,
        num(args.payload_kg),
        csv_header(chambers, timed, pointing)
    );
    let (mut csv, mut json) = match args.json {
        true => (None, Some(JsonRows::start(Sink::new(main), "points")?)),
        false => (Some(Sink::new(main).with_head(head)), None),
    };
    let mut sketch = args
        .svg
        .as_ref()
        .map(|_| SpatialSketch::new(trajectory.points.iter().map(|p| p.target_m)));
    let mut notes = Notes::default();
    let bar = progress(
        trajectory.points.len() as u64,
        "track",
        "points",
        args.quiet,
    );
    let label = trajectory.label.clone();
    let summary = spatial_track::<anyhow::Error>(&req, |row| {
        if let Some(b) = &bar {
            b.inc(1);
        }
        let [x, y, z] = row.target.target_m;
        let at = format!(
            "warning: {label}:{}: target ({}, {}, {}) m",
            row.target.line,
            num(x),
            num(y),
            num(z)
        );
        match row.status {
            SpatialStatus::Ok => {}
            // The planar wording: what happened, and the pressures the arm would jump to.
            SpatialStatus::BranchJump => notes.add(&format!(
                "{at}: branch jump: {} (pressures {} kPa)",
                row.reason.as_deref().unwrap_or(""),
                join(row.pressures_kpa.as_deref().unwrap_or_default(), 1)
            )),
            _ => notes.add(&format!(
                "{at}: {}: {}",
                row.status.label(),
                row.reason.as_deref().unwrap_or("")
            )),
        }
        if let Some(c) = csv.as_mut() {
            c.write(&csv_row(row, chambers, timed, pointing))?;
        }
        if let Some(j) = json.as_mut() {
            j.row(row)?;
        }
        if let Some(s) = sketch.as_mut() {
            s.add(
                row.target.target_m,
                row.tip_m,
                row.status == SpatialStatus::BranchJump,
            );
        }
        Ok(())
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(rest) = notes.rest("points not ok") {
        match summary.first_branch_jump_lines.as_slice() {
            [] => eprintln!("{rest}"),
            l => eprintln!(
                "{rest}: branch jumps: lines {}{}",
                l.iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                if summary.branch_jumps > l.len() {
                    ", …"
                } else {
                    ""
                }
            ),
        }
    }
    let main = match (csv, json) {
        (Some(c), _) => c.finish()?,
        (None, Some(j)) => j.finish(&summary)?,
        (None, None) => unreachable!("track writes the CSV or the JSON"),
    };
    let svg_out = match (svg_out, sketch) {
        (Some(mut out), Some(sketch)) => {
            out.write_str(&sketch.svg(&svg_title(&summary)))?;
            Some(out)
        }
        _ => None,
    };
    commit_all([Some(main), svg_out])?;
    if !args.json {
        match &args.output {
            Some(p) if !crate::output::is_dash(p) => emit(&to_text(&summary))?,
            _ => eprint!("{}", to_text(&summary)),
        }
    }
    let lines = |l: &[usize]| {
        l.iter()
            .map(|l| l.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut parts = Vec::new();
    let not_ok = summary.unreachable + summary.failed;
    if not_ok > 0 && !args.allow_unreachable {
        parts.push(format!(
            "{} of {} not reached (lines {}); --allow-unreachable to accept",
            count(not_ok, "point"),
            summary.points,
            lines(&summary.first_not_ok_lines)
        ));
    }
    if summary.branch_jumps > 0 && !args.allow_branch_jumps {
        let word = if summary.branch_jumps == 1 {
            "line"
        } else {
            "lines"
        };
        let more = if summary.branch_jumps > summary.first_branch_jump_lines.len() {
            ", …"
        } else {
            ""
        };
        parts.push(format!(
            "{} of {} need a branch jump ({word} {}{more}; --allow-branch-jumps accepts them)",
            summary.branch_jumps,
            count(summary.points, "point"),
            lines(&summary.first_branch_jump_lines)
        ));
    }
    if !parts.is_empty() {
        bail!("{}", parts.join("; "));
    }
    Ok(())
}
