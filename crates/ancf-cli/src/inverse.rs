//! `ancf inverse` on a planar robot (no `--robot`, or a `dimensions = 2` file): the signed
//! pressures that put the tip at `--target-m=x,y` (and, for three sections, at
//! `--target-angle-rad`).
//!
//! The solve and its report are `ancf_report::inverse`, the same as Python's
//! `Robot.inverse` / `Robot.inverse_all`: cold from the atlas, the stable, forward-consistent
//! solution with the smallest largest pressure relative to the limits; `--all` lists every
//! distinct one. The JSON is `InverseResult.to_dict()`. Spatial robots are
//! [`crate::spatial_track::run_inverse`].

use std::fmt::Write as _;

use ancf_report::input::{check_payload, num};
use ancf_report::inverse::{target_for, Inverse, InverseReport, InverseRequest};
use ancf_report::Names;
use anyhow::{bail, Result};
use serde::Serialize;

use crate::common::{count, emit, join, json_line, trim};
use crate::spatial_track::InverseArgs;

/// `ancf inverse --all --json`: every solution, best first.
#[derive(Serialize)]
struct AllReport {
    /// The solutions (each as `ancf inverse --json` gives one).
    solutions: Vec<InverseReport>,
}

/// Runs `ancf inverse` on a planar robot.
pub fn run_planar(args: InverseArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let sections = robot.robot.sections().len();
    let [x, y] = match args.target_m.as_slice() {
        [x, y] => [*x, *y],
        v => bail!(
            "--target-m: {} values given; this robot is planar (dimensions = 2): its target is x,y in m{}",
            v.len(),
            if v.len() == 3 {
                " (x,y,z targets are for spatial robot files, dimensions = 3)"
            } else {
                ""
            }
        ),
    };
    if !(x.is_finite() && y.is_finite()) {
        bail!("--target-m: the target must be finite, m");
    }
    match (sections, args.target_angle_rad) {
        (3, None) => bail!(
            "--target-angle-rad: a 3-section robot takes a tip position and angle: give --target-angle-rad A"
        ),
        (2, Some(_)) => bail!(
            "--target-angle-rad: a 2-section robot takes tip positions only (its tip angle follows): leave it out"
        ),
        (_, Some(a)) if !a.is_finite() => bail!("--target-angle-rad: the angle must be finite, rad"),
        _ => {}
    }
    check_payload(args.payload_kg, Names::Flags)?;
    let model = args.robot.model(&robot)?;
    let target = target_for(sections, x, y, args.target_angle_rad)?;
    let req = InverseRequest {
        target,
        payload_kg: args.payload_kg,
        start: None,
        names: Names::Flags,
    };
    let solutions: Vec<Inverse> = if args.all {
        model.inverse_all(&req)?
    } else {
        vec![model.inverse(&req)?]
    };
    if args.json {
        return match args.all {
            true => emit(&json_line(&AllReport {
                solutions: solutions.iter().map(Inverse::report).collect(),
            })?),
            false => emit(&json_line(&solutions[0].report())?),
        };
    }
    let mut o = String::new();
    let _ = writeln!(
        o,
        "robot      {}: planar, {}; payload {} kg; base {}°",
        robot.label,
        count(sections, "section"),
        num(args.payload_kg),
        trim(model.base_angle_deg(), 3)
    );
    let _ = match args.target_angle_rad {
        Some(a) => writeln!(
            o,
            "target     ({}, {}) m, angle {} rad",
            num(x),
            num(y),
            num(a)
        ),
        None => writeln!(o, "target     ({}, {}) m", num(x), num(y)),
    };
    if args.all {
        let _ = writeln!(
            o,
            "solutions  {} (smallest largest pressure relative to the limits first)",
            solutions.len()
        );
    }
    for (k, s) in solutions.iter().enumerate() {
        if args.all {
            let _ = writeln!(o, "solution {}", k + 1);
        }
        o.push_str(&solution_text(s, [x, y]));
    }
    emit(&o)
}

/// One solution's lines.
fn solution_text(s: &Inverse, target: [f64; 2]) -> String {
    let r = s.report();
    let mut o = String::new();
    let _ = writeln!(
        o,
        "pressures  {} kPa (signed: + chamber 1, - chamber 2)",
        join(&r.pressures_kpa, 3)
    );
    let _ = writeln!(o, "torques    {} N·m", join(&r.torques_n_m, 6));
    let [tx, ty] = r.tip_m.map(|v| if v.abs() < 5e-7 { 0.0 } else { v });
    let _ = writeln!(
        o,
        "tip        ({tx:.6}, {ty:.6}) m, angle {:+.6} rad, {:.2e} m from the target",
        r.tip_angle_rad,
        (r.tip_m[0] - target[0]).hypot(r.tip_m[1] - target[1])
    );
    let _ = writeln!(
        o,
        "solve      {} Newton iterations, residual {:.2e}, {}, in {:.1} µs",
        r.iterations,
        r.residual,
        if r.stable { "stable" } else { "NOT stable" },
        r.solve_time_s * 1e6
    );
    o
}
