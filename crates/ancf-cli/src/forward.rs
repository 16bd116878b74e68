//! `ancf forward`: pressures or torques (plus payload and base angle) in, equilibrium out.
//!
//! The solve and the JSON report are `ancf_report::forward`; this module adds the flags, the
//! text report and the SVG.

use std::fmt::Write as _;
use std::path::PathBuf;

use ancf_report::forward::{Actuation, Forward, ForwardRequest, STRETCH_WARNING};
use ancf_report::input::check_payload;
use ancf_report::spatial::{SpatialForward, SpatialForwardRequest, SpatialModel};
use ancf_report::Names;
use anyhow::{bail, Result};
use clap::{ArgGroup, Args};

use crate::common::{count, emit, join, json_line, trim, Files, RobotArgs};
use crate::plot;

/// Arguments of `ancf forward`.
#[derive(Args, Debug)]
#[command(
    next_display_order = 1,
    group(ArgGroup::new("actuation").required(true).args(["pressures_kpa", "torques_n_m"]))
)]
pub struct ForwardArgs {
    /// Signed pressure per section, kPa (+ feeds chamber 1, - chamber 2), e.g. -100,50.
    #[arg(
        long,
        value_name = "P1,P2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pub pressures_kpa: Option<Vec<f64>>,
    /// Torque per section, N·m (positive bends counter-clockwise), e.g. 0.1,-0.05.
    #[arg(
        long = "torques-n-m",
        value_name = "M1,M2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pub torques_n_m: Option<Vec<f64>>,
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
    /// Also draw the backbone into this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// Runs `ancf forward`: the text report (or the JSON) on stdout, a warning on stderr when
/// the backbone stretches beyond the model's assumption.
pub fn run(args: ForwardArgs) -> Result<()> {
    if let Some(path) = args.robot.robot.clone() {
        if ancf_robot_file::spatial::file_dimensions(&path)? == 3 {
            return run_spatial(args, &path);
        }
    }
    let robot = args.robot.load()?;
    check_payload(args.payload_kg, Names::Flags)?;
    let mut files = Files::new([args.robot.robot.as_deref()]);
    let svg_out = match &args.svg {
        Some(p) => Some(files.output(p, "SVG file")?),
        None => None,
    };
    let model = args.robot.model(&robot)?;
    let actuation = match (&args.pressures_kpa, &args.torques_n_m) {
        (Some(p), None) => Actuation::PressuresKpa(p),
        (None, Some(m)) => Actuation::TorquesNm(m),
        // clap's ArgGroup guarantees exactly one.
        _ => bail!("give exactly one of --pressures-kpa and --torques-n-m"),
    };
    let request = ForwardRequest::new(actuation, Names::Flags).with_payload_kg(args.payload_kg);
    let result = model.forward(&request)?;
    if let Some(mut out) = svg_out {
        let svg = plot::backbone::backbone_svg(&plot::backbone::BackbonePlot {
            robot: result.model.robot(),
            nodes: result.solution.config.nodes(),
            payload_kg: result.payload_kg,
            title: &title(&result),
        })?;
        out.write_str(&svg)?;
        out.commit()?;
    }
    let stretch = result.max_stretch();
    if stretch > STRETCH_WARNING {
        eprintln!(
            "warning: the backbone stretches by up to {:.1} %: the loads are far outside the nearly inextensible robot the model stands for",
            stretch * 100.0
        );
    }
    if args.json {
        emit(&json_line(&result.report())?)
    } else {
        emit(&to_text(&result, &robot.label))
    }
}

/// `ancf forward` on a spatial robot file (`dimensions = 3`): one pressure per chamber.
fn run_spatial(args: ForwardArgs, path: &std::path::Path) -> Result<()> {
    if args.torques_n_m.is_some() {
        bail!("--torques-n-m is for planar robots; a spatial robot takes --pressures-kpa, one value ≥ 0 per chamber, section by section");
    }
    if args.robot.base_angle_deg.is_some() {
        bail!("--base-angle-deg is for planar robots; a spatial robot's base orientation is its file's [base] orientation_quaternion or orientation_zyx_deg");
    }
    let model = SpatialModel::load(path)?;
    let mut files = Files::new([Some(path)]);
    let svg_out = match &args.svg {
        Some(p) => Some(files.output(p, "SVG file")?),
        None => None,
    };
    let pressures = args.pressures_kpa.as_deref().unwrap_or_default();
    let request = SpatialForwardRequest {
        pressures_kpa: pressures,
        payload_kg: args.payload_kg,
        names: Names::Flags,
    };
    let result = model.forward(&request)?;
    if let Some(mut out) = svg_out {
        let title = format!(
            "ancf forward: P = {} kPa, payload {} kg",
            join(&result.pressures_kpa, 1),
            trim(result.payload_kg, 3)
        );
        out.write_str(&plot::spatial::spatial_svg(
            &spatial_sections(&result),
            result.tip_m(),
            &title,
        ))?;
        out.commit()?;
    }
    if args.json {
        emit(&json_line(&result.report())?)
    } else {
        emit(&spatial_text(&result, &model.label))
    }
}

/// The backbone cut into sections, each starting where the previous one ends (the clamp
/// and the base plate with the first): the solver records `SPATIAL_LINKS` link ends per
/// section, and the plate's end when the plate has a length.
fn spatial_sections(f: &SpatialForward) -> Vec<Vec<[f64; 3]>> {
    let pts = f.backbone_m();
    let mut out = Vec::new();
    let mut start = 0;
    let mut end = 1;
    for s in f.robot.sections() {
        end += ancf_core::SPATIAL_LINKS + usize::from(s.plate_length_m > 0.0);
        let end_c = end.min(pts.len() - 1);
        out.push(pts[start.min(end_c)..=end_c].to_vec());
        start = end_c;
    }
    out
}

/// The human-readable report of a spatial forward solve.
pub fn spatial_text(f: &SpatialForward, robot_label: &str) -> String {
    let s = &f.solution;
    let r = f.report();
    let mut o = String::new();
    // Writing to a String cannot fail.
    let _ = (|| -> std::fmt::Result {
        let chambers: Vec<String> = f
            .robot
            .sections()
            .iter()
            .map(|s| s.chambers.to_string())
            .collect();
        writeln!(
            o,
            "robot      {robot_label}: spatial, {} ({} chambers), {:.4} m long",
            count(f.robot.sections().len(), "section"),
            chambers.join("+"),
            f.robot.length_m()
        )?;
        writeln!(
            o,
            "pressures  {} kPa (one per chamber, section by section)",
            join(&f.pressures_kpa, 1)
        )?;
        writeln!(o, "payload    {} kg", trim(f.payload_kg, 4))?;
        let t = r.tip_m;
        writeln!(o, "tip        x = {:+.6} m ({:+.3} mm)", t[0], t[0] * 1e3)?;
        writeln!(o, "           y = {:+.6} m ({:+.3} mm)", t[1], t[1] * 1e3)?;
        writeln!(o, "           z = {:+.6} m ({:+.3} mm)", t[2], t[2] * 1e3)?;
        let q = r.tip_quaternion;
        writeln!(
            o,
            "tip frame  quaternion [w, x, y, z] = [{:+.6}, {:+.6}, {:+.6}, {:+.6}]",
            q[0], q[1], q[2], q[3]
        )?;
        let d3 = [0, 1, 2].map(|i| r.tip_rotation[i][2]);
        writeln!(
            o,
            "           tangent d3 = [{:+.6}, {:+.6}, {:+.6}]",
            d3[0], d3[1], d3[2]
        )?;
        writeln!(
            o,
            "solve      {} Newton iterations, residual {:.2e} N·m, {}",
            s.iterations,
            s.residual_n_m,
            if s.stable {
                "stable".to_string()
            } else {
                format!(
                    "NOT stable ({} unstable mode{})",
                    s.negative_pivots,
                    if s.negative_pivots == 1 { "" } else { "s" }
                )
            }
        )?;
        writeln!(o, "backbone   (clamp first)")?;
        writeln!(
            o,
            "  {:>3}  {:>10}  {:>10}  {:>10}",
            "k", "x [m]", "y [m]", "z [m]"
        )?;
        for (k, p) in r.backbone_m.iter().enumerate() {
            writeln!(
                o,
                "  {:>3}  {:>10.6}  {:>10.6}  {:>10.6}",
                k,
                p[0] + 0.0,
                p[1] + 0.0,
                p[2] + 0.0
            )?;
        }
        Ok(())
    })();
    o
}

/// A title for plots: what was applied.
pub fn title(f: &Forward) -> String {
    let what = match f.pressures_kpa() {
        Some(p) => format!("P = {} kPa", join(p, 1)),
        None => format!("M = {} N·m", join(f.solution.torques_n_m(), 4)),
    };
    format!(
        "ancf forward: {what}, payload {} kg, base {}°",
        trim(f.payload_kg, 3),
        trim(f.model.base_angle_deg(), 1)
    )
}

/// The human-readable report.
pub fn to_text(f: &Forward, robot_label: &str) -> String {
    let s = &f.solution;
    let robot = f.model.robot();
    let tip = s.tip();
    let mut o = String::new();
    // Writing to a String cannot fail.
    let _ = (|| -> std::fmt::Result {
        writeln!(
            o,
            "robot      {robot_label}: {}, {} nodes, {:.4} m flexible length",
            count(robot.sections().len(), "section"),
            robot.node_count(),
            robot.length_m()
        )?;
        if robot.formulation() != ancf_core::Formulation::Paper {
            writeln!(o, "formulation {}", robot.formulation().name())?;
        }
        writeln!(
            o,
            "base       angle {}°, offset {} m",
            trim(f.model.base_angle_deg(), 3),
            trim(robot.base().offset_m, 4)
        )?;
        if let Some(p) = f.pressures_kpa() {
            writeln!(
                o,
                "pressures  {} kPa (signed: + chamber 1, - chamber 2)",
                join(p, 1)
            )?;
        }
        writeln!(o, "torques    {} N·m", join(s.torques_n_m(), 6))?;
        writeln!(o, "payload    {} kg", trim(f.payload_kg, 4))?;
        writeln!(
            o,
            "tip        x = {:+.6} m ({:+.3} mm)",
            tip.x_m,
            tip.x_m * 1e3
        )?;
        writeln!(
            o,
            "           y = {:+.6} m ({:+.3} mm)",
            tip.y_m,
            tip.y_m * 1e3
        )?;
        writeln!(
            o,
            "           angle = {:+.6} rad ({:+.3}°)",
            tip.angle_rad,
            tip.angle_rad.to_degrees()
        )?;
        // End plates, only for robots that have them (the others' output is unchanged).
        if robot.sections().iter().any(|sec| sec.plate_length_m > 0.0) {
            for (i, [a, b]) in f.plates_m().iter().enumerate() {
                writeln!(
                    o,
                    "{:<11}section {}: ({:+.3}, {:+.3}) mm → ({:+.3}, {:+.3}) mm",
                    if i == 0 { "plates" } else { "" },
                    i + 1,
                    a[0] * 1e3,
                    a[1] * 1e3,
                    b[0] * 1e3,
                    b[1] * 1e3
                )?;
            }
        }
        writeln!(
            o,
            "solve      {} Newton iterations, residual {:.2e}, {}",
            s.iterations,
            s.residual,
            if s.stable { "stable" } else { "NOT stable" }
        )?;
        if s.snap_throughs > 0 {
            writeln!(
                o,
                "           reached after {} snap-through{}: the loads buckle the robot onto another equilibrium branch",
                s.snap_throughs,
                if s.snap_throughs == 1 { "" } else { "s" }
            )?;
        }
        writeln!(
            o,
            "stretch    max | |r'| - 1 | = {:.2e}{}",
            f.max_stretch(),
            if f.max_stretch() > STRETCH_WARNING {
                "  (beyond the nearly inextensible backbone the model stands for)"
            } else {
                ""
            }
        )?;
        writeln!(o, "nodes      (base first; x', y' = tangent dr/dX)")?;
        writeln!(
            o,
            "  {:>3}  {:>10}  {:>10}  {:>9}  {:>9}  {:>9}",
            "k", "x [m]", "y [m]", "x'", "y'", "θ [°]"
        )?;
        for (k, q) in s.config.nodes().iter().enumerate() {
            writeln!(
                o,
                "  {:>3}  {:>10.6}  {:>10.6}  {:>9.6}  {:>9.6}  {:>9.3}",
                k,
                // `+ 0.0` turns -0.0 into 0.0, which reads better.
                q[0] + 0.0,
                q[1] + 0.0,
                q[2] + 0.0,
                q[3] + 0.0,
                q[3].atan2(q[2]).to_degrees()
            )?;
        }
        Ok(())
    })();
    o
}
