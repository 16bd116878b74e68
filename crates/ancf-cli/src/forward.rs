//! `ancf forward`: pressures or torques (plus payload and base angle) in, equilibrium out.
//!
//! Kept free of clap so that the same request can come from other front ends (a script, the
//! Python module) and be tested without spawning the binary.

use std::fmt::Write as _;

use ancf_core::{Robot, Solution, Solver, DEFAULT_NODE_CAPACITY};
use anyhow::{bail, Context, Result};
use serde::Serialize;

use crate::robot_file::{deg_to_rad, rad_to_deg};

/// What drives the sections.
#[derive(Clone, Debug, PartialEq)]
pub enum Actuation {
    /// Signed pressures per section, kPa (`+` feeds chamber 1, `−` chamber 2).
    PressuresKpa(Vec<f64>),
    /// Section torques, N·m (positive bends counter-clockwise).
    TorquesNm(Vec<f64>),
}

/// One forward problem.
#[derive(Clone, Debug)]
pub struct ForwardRequest {
    /// The robot.
    pub robot: Robot<f64>,
    /// Where the robot came from (`built-in` or a path), for the report.
    pub robot_label: String,
    /// Pressures or torques.
    pub actuation: Actuation,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Replaces the robot's base angle, degrees.
    pub base_angle_deg: Option<f64>,
}

/// The solver used by the CLI: room for [`DEFAULT_NODE_CAPACITY`] nodes.
pub type CliSolution = Solution<f64, DEFAULT_NODE_CAPACITY>;

/// A solved forward problem.
#[derive(Clone, Debug)]
pub struct ForwardResult {
    /// The robot as solved (with the base angle applied).
    pub robot: Robot<f64>,
    /// Where the robot came from.
    pub robot_label: String,
    /// The signed pressures, kPa, if the request gave pressures.
    pub pressures_kpa: Option<Vec<f64>>,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// The equilibrium.
    pub solution: CliSolution,
}

/// Checks the request, builds the load and solves.
///
/// Input errors come back with the core's one-line messages (which name the section and
/// the limit); a solver failure is prefixed with "forward solve failed".
pub fn solve(req: &ForwardRequest) -> Result<ForwardResult> {
    if !(req.payload_kg.is_finite() && req.payload_kg >= 0.0) {
        bail!(
            "--payload-kg must be a finite mass, not negative (got {})",
            req.payload_kg
        );
    }
    let mut robot = req.robot;
    if let Some(deg) = req.base_angle_deg {
        if !deg.is_finite() {
            bail!("--base-angle-deg must be finite (got {deg})");
        }
        robot = robot.with_base_angle_rad(deg_to_rad(deg))?;
    }
    let (load, pressures_kpa) = match &req.actuation {
        Actuation::PressuresKpa(p) => {
            check_finite("--pressures-kpa", p)?;
            let pa: Vec<f64> = p.iter().map(|v| v * 1e3).collect();
            (robot.load_from_pressures_pa(&pa)?, Some(p.clone()))
        }
        Actuation::TorquesNm(m) => {
            check_finite("--torques-n-m", m)?;
            let sections = robot.sections().len();
            if m.len() != sections {
                bail!(
                    "{} torques given for a robot with {sections} sections",
                    m.len()
                );
            }
            (ancf_core::Load::from_torques(m)?, None)
        }
    };
    let load = load.with_payload_kg(req.payload_kg);
    let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot)?;
    let solution = solver.solve(&load).context("forward solve failed")?;
    Ok(ForwardResult {
        robot,
        robot_label: req.robot_label.clone(),
        pressures_kpa,
        payload_kg: req.payload_kg,
        solution,
    })
}

fn check_finite(flag: &str, values: &[f64]) -> Result<()> {
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        bail!("{flag}: section {}: {v} is not a finite number", i + 1);
    }
    Ok(())
}

/// Tip pose in the JSON report.
#[derive(Clone, Debug, Serialize)]
pub struct TipJson {
    /// m
    pub x_m: f64,
    /// m
    pub y_m: f64,
    /// rad, in (−π, π]
    pub angle_rad: f64,
}

/// Above this `max_stretch` the report warns: the loads stretch the backbone far beyond the
/// nearly inextensible layer the model stands for.
pub const STRETCH_WARNING: f64 = 1e-2;

/// The JSON report of `ancf forward --json` (its keys are a contract).
#[derive(Clone, Debug, Serialize)]
pub struct ForwardJson {
    /// Tip pose.
    pub tip: TipJson,
    /// `[x, y, x', y']` per node, base first (m, m, 1, 1).
    pub nodes: Vec<[f64; 4]>,
    /// Section torques, N·m.
    pub torques_n_m: Vec<f64>,
    /// Signed pressures, kPa, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pressures_kpa: Option<Vec<f64>>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// Newton iterations, all stages.
    pub iterations: usize,
    /// Infinity norm of the energy gradient at the free nodes.
    pub residual: f64,
    /// Whether the equilibrium is stable (positive definite tangent).
    pub stable: bool,
    /// Largest `| |r'| − 1 |` over the nodes (1): the model assumes a nearly inextensible
    /// backbone, so values beyond 1e-2 flag loads outside it.
    pub max_stretch: f64,
}

impl ForwardResult {
    /// The JSON report.
    pub fn to_json(&self) -> ForwardJson {
        let s = &self.solution;
        let tip = s.tip();
        ForwardJson {
            tip: TipJson {
                x_m: tip.x_m,
                y_m: tip.y_m,
                angle_rad: tip.angle_rad,
            },
            nodes: s
                .config
                .nodes()
                .iter()
                .map(|q| [q[0], q[1], q[2], q[3]])
                .collect(),
            torques_n_m: s.torques_n_m().to_vec(),
            pressures_kpa: self.pressures_kpa.clone(),
            payload_kg: self.payload_kg,
            base_angle_deg: rad_to_deg(self.robot.base().angle_rad),
            iterations: s.iterations,
            residual: s.residual,
            stable: s.stable,
            max_stretch: s.config.max_stretch(),
        }
    }

    /// A title for plots: what was applied.
    pub fn title(&self) -> String {
        let what = match &self.pressures_kpa {
            Some(p) => format!("P = {} kPa", join(p, 1)),
            None => format!("M = {} N·m", join(self.solution.torques_n_m(), 4)),
        };
        format!(
            "ancf forward: {what}, payload {} kg, base {}°",
            trim(self.payload_kg, 3),
            trim(rad_to_deg(self.robot.base().angle_rad), 1)
        )
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let s = &self.solution;
        let tip = s.tip();
        let base = self.robot.base();
        let mut o = String::new();
        // Writing to a String cannot fail.
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "robot      {}: {} sections, {} nodes, {:.4} m flexible length",
                self.robot_label,
                self.robot.sections().len(),
                self.robot.node_count(),
                self.robot.length_m()
            )?;
            writeln!(
                o,
                "base       angle {}°, offset {} m",
                trim(rad_to_deg(base.angle_rad), 3),
                trim(base.offset_m, 4)
            )?;
            if let Some(p) = &self.pressures_kpa {
                writeln!(
                    o,
                    "pressures  {} kPa (signed: + chamber 1, - chamber 2)",
                    join(p, 1)
                )?;
            }
            writeln!(o, "torques    {} N·m", join(s.torques_n_m(), 6))?;
            writeln!(o, "payload    {} kg", trim(self.payload_kg, 4))?;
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
            writeln!(
                o,
                "solve      {} Newton iterations, residual {:.2e}, {}",
                s.iterations,
                s.residual,
                if s.stable { "stable" } else { "NOT stable" }
            )?;
            writeln!(
                o,
                "stretch    max | |r'| - 1 | = {:.2e}{}",
                s.config.max_stretch(),
                if s.config.max_stretch() > STRETCH_WARNING {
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
}

/// Values joined with ", " at a fixed number of decimals.
fn join(values: &[f64], decimals: usize) -> String {
    values
        .iter()
        .map(|v| format!("{v:.decimals$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A number with at most `decimals` decimals, trailing zeros removed (`0.03`, `-90`).
fn trim(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(actuation: Actuation) -> ForwardRequest {
        ForwardRequest {
            robot: Robot::paper(),
            robot_label: "built-in".into(),
            actuation,
            payload_kg: 0.0,
            base_angle_deg: None,
        }
    }

    #[test]
    fn pressures_and_equivalent_torques_agree() {
        let a = solve(&request(Actuation::PressuresKpa(vec![100.0, -50.0]))).unwrap();
        let m = a.solution.torques_n_m().to_vec();
        let b = solve(&request(Actuation::TorquesNm(m))).unwrap();
        assert_eq!(a.solution.tip(), b.solution.tip());
    }

    #[test]
    fn trim_formats() {
        assert_eq!(trim(-90.0, 1), "-90");
        assert_eq!(trim(0.03, 3), "0.03");
        assert_eq!(trim(-0.0, 3), "0");
    }
}
