//! The parameters a calibration can fit: one table, one entry per parameter kind.
//!
//! An entry says how `--fit NAME` expands into scalar parameters (one per section, per
//! chamber, …), each with its robot-file name and unit, how to read and write it on a
//! [`Robot`] (or on the mocap [`Frame`]) and how it is scaled for the solver: quantities that
//! must stay positive (or negative, a clockwise chamber) and start away from zero are fitted
//! as `log |θ|`, so no step can flip their sign; signed ones plainly, in units of a typical
//! size. The model extensions (end plates, chamber curves, pressure-dependent EI) are more
//! entries of the same table; until this model has them they are refused by name.

use ancf_core::Robot;
use serde::Serialize;

use crate::error::{Error, Result};

/// The mocap frame against the robot's base frame: a robot point `p` is seen by the mocap
/// at `R(angle) p + (x, y)`. Reported, applied to the predictions, never written to a robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Frame {
    /// Offset along the mocap x axis, m.
    pub x_m: f64,
    /// Offset along the mocap y axis, m.
    pub y_m: f64,
    /// Rotation, degrees counter-clockwise.
    pub angle_deg: f64,
}

/// What one scalar parameter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// Flexural rigidity of a section (0-based), N·m².
    Ei(usize),
    /// Linear density of a section, kg/m.
    Density(usize),
    /// Chamber coefficient `j` of section `i`, m³.
    Chamber(usize, usize),
    /// The robot's base angle, rad.
    BaseAngle,
    /// Mocap frame x offset, m.
    FrameX,
    /// Mocap frame y offset, m.
    FrameY,
    /// Mocap frame rotation, rad.
    FrameAngle,
}

impl Target {
    /// Whether the equilibrium depends on it (the frame only moves the predictions).
    pub fn moves_robot(self) -> bool {
        !matches!(self, Target::FrameX | Target::FrameY | Target::FrameAngle)
    }

    /// Whether the residual is affine in it, so a difference quotient of the residual is
    /// exact for any step (see `ancf_core`'s sensitivity notes).
    pub fn affine(self) -> bool {
        !matches!(self, Target::BaseAngle)
    }
}

/// How a parameter is mapped to the solver's unknown `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scaling {
    /// `θ = sign · exp(u)`.
    Log {
        /// +1 or −1.
        sign: f64,
    },
    /// `θ = start + scale · u`.
    Plain {
        /// The value at `u = 0`.
        start: f64,
        /// A typical size of a change, in the parameter's SI unit.
        scale: f64,
    },
}

/// One scalar parameter of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Robot-file path (`section1.ei_n_m2`, `section2.chamber_coefficients_m3[1]`,
    /// `base.angle_deg`) or `frame.x_m`.
    pub name: String,
    /// Unit of reported values.
    pub unit: &'static str,
    /// What it is.
    pub target: Target,
    /// How it is scaled.
    pub scaling: Scaling,
}

/// The parameters a group expands to on a robot.
type Expand = fn(&Robot<f64>) -> Vec<Target>;

/// A group `--fit` names: a name and the parameters it expands to on a robot.
struct Group {
    name: &'static str,
    expand: Option<Expand>,
}

/// Every group, in the order parameters are listed. `expand: None` is a parameter of the
/// model extensions that this model does not have yet.
const GROUPS: &[Group] = &[
    Group {
        name: "ei",
        expand: Some(|r| (0..r.sections().len()).map(Target::Ei).collect()),
    },
    Group {
        name: "chambers",
        expand: Some(|r| {
            let mut v = Vec::new();
            for (i, s) in r.sections().iter().enumerate() {
                for j in 0..s.chamber_coefficients().len() {
                    v.push(Target::Chamber(i, j));
                }
            }
            v
        }),
    },
    Group {
        name: "density",
        expand: Some(|r| (0..r.sections().len()).map(Target::Density).collect()),
    },
    Group {
        name: "base-angle",
        expand: Some(|_| vec![Target::BaseAngle]),
    },
    Group {
        name: "frame",
        expand: Some(|_| vec![Target::FrameX, Target::FrameY, Target::FrameAngle]),
    },
    Group {
        name: "plates",
        expand: None,
    },
    Group {
        name: "chamber-curves",
        expand: None,
    },
    Group {
        name: "ei-pressure",
        expand: None,
    },
];

/// The names `--fit` takes.
pub fn group_names() -> Vec<&'static str> {
    GROUPS.iter().map(|g| g.name).collect()
}

/// The parameters of a `--fit` list on `robot`, in the table's order.
pub fn expand(fit: &[String], robot: &Robot<f64>) -> Result<Vec<Param>> {
    if fit.is_empty() {
        return Err(Error::invalid(format!(
            "fit: name at least one parameter group ({})",
            group_names().join(", ")
        )));
    }
    let mut chosen = vec![false; GROUPS.len()];
    for name in fit {
        let name = name.trim();
        let Some(k) = GROUPS.iter().position(|g| g.name == name) else {
            return Err(Error::invalid(format!(
                "fit: unknown parameter group {name:?} (known: {})",
                group_names().join(", ")
            )));
        };
        if GROUPS[k].expand.is_none() {
            return Err(Error::invalid(format!(
                "fit: {name}: this model does not have {name} yet (it comes with the model extensions of end plates, chamber curves and EI(P))"
            )));
        }
        chosen[k] = true;
    }
    let mut out = Vec::new();
    for (g, _) in GROUPS.iter().zip(&chosen).filter(|(_, c)| **c) {
        let Some(expand) = g.expand else { continue };
        for t in expand(robot) {
            out.push(param(t, robot));
        }
    }
    Ok(out)
}

fn param(target: Target, robot: &Robot<f64>) -> Param {
    let v = get(target, robot, &Frame::default());
    let length = robot.length_m();
    let (name, unit, scaling) = match target {
        Target::Ei(i) => (
            format!("section{}.ei_n_m2", i + 1),
            "N·m²",
            Scaling::Log { sign: 1.0 },
        ),
        Target::Density(i) if v > 0.0 => (
            format!("section{}.linear_density_kg_m", i + 1),
            "kg/m",
            Scaling::Log { sign: 1.0 },
        ),
        // A zero start density cannot be fitted in log space: plainly, bounded by nothing
        // but the robot's own check (a negative density is refused as a failed step).
        Target::Density(i) => (
            format!("section{}.linear_density_kg_m", i + 1),
            "kg/m",
            Scaling::Plain {
                start: 0.0,
                scale: 0.1,
            },
        ),
        Target::Chamber(i, j) => (
            format!("section{}.chamber_coefficients_m3[{j}]", i + 1),
            "m³",
            Scaling::Log { sign: v.signum() },
        ),
        Target::BaseAngle => (
            "base.angle_deg".to_string(),
            "deg",
            Scaling::Plain {
                start: v,
                scale: 0.05,
            },
        ),
        Target::FrameX => (
            "frame.x_m".to_string(),
            "m",
            Scaling::Plain {
                start: 0.0,
                scale: 0.05 * length,
            },
        ),
        Target::FrameY => (
            "frame.y_m".to_string(),
            "m",
            Scaling::Plain {
                start: 0.0,
                scale: 0.05 * length,
            },
        ),
        Target::FrameAngle => (
            "frame.angle_deg".to_string(),
            "deg",
            Scaling::Plain {
                start: 0.0,
                scale: 0.05,
            },
        ),
    };
    Param {
        name,
        unit,
        target,
        scaling,
    }
}

impl Param {
    /// The SI value at the solver's unknown `u`.
    pub fn value(&self, u: f64) -> f64 {
        match self.scaling {
            Scaling::Log { sign } => sign * u.exp(),
            Scaling::Plain { start, scale } => start + scale * u,
        }
    }

    /// `dθ/du` at `u`.
    pub fn derivative(&self, u: f64) -> f64 {
        match self.scaling {
            Scaling::Log { sign } => sign * u.exp(),
            Scaling::Plain { scale, .. } => scale,
        }
    }

    /// The unknown `u` of an SI value.
    pub fn unknown(&self, value: f64) -> f64 {
        match self.scaling {
            Scaling::Log { sign } => (sign * value).ln(),
            Scaling::Plain { start, scale } => (value - start) / scale,
        }
    }

    /// An SI value in the reported unit (degrees for angles).
    pub fn reported(&self, si: f64) -> f64 {
        match self.target {
            Target::BaseAngle | Target::FrameAngle => si.to_degrees(),
            _ => si,
        }
    }
}

/// The SI value of a parameter on a robot and frame (frame angle in rad).
pub fn get(target: Target, robot: &Robot<f64>, frame: &Frame) -> f64 {
    let s = robot.sections();
    match target {
        Target::Ei(i) => s[i].ei_n_m2,
        Target::Density(i) => s[i].linear_density_kg_m,
        Target::Chamber(i, j) => s[i].chamber_coefficients_m3[j],
        Target::BaseAngle => robot.base().angle_rad,
        Target::FrameX => frame.x_m,
        Target::FrameY => frame.y_m,
        Target::FrameAngle => frame.angle_deg.to_radians(),
    }
}

/// The robot and frame with the parameters set to SI `values`; an invalid robot (a step
/// to a negative density) is an error.
pub fn apply(
    params: &[Param],
    values: &[f64],
    robot: &Robot<f64>,
    frame: &Frame,
) -> Result<(Robot<f64>, Frame)> {
    let mut sections: Vec<_> = robot.sections().to_vec();
    let mut base = robot.base();
    let mut f = *frame;
    for (p, &v) in params.iter().zip(values) {
        match p.target {
            Target::Ei(i) => sections[i].ei_n_m2 = v,
            Target::Density(i) => sections[i].linear_density_kg_m = v,
            Target::Chamber(i, j) => sections[i].chamber_coefficients_m3[j] = v,
            Target::BaseAngle => base.angle_rad = v,
            Target::FrameX => f.x_m = v,
            Target::FrameY => f.y_m = v,
            Target::FrameAngle => f.angle_deg = v.to_degrees(),
        }
    }
    let robot = Robot::new(&sections, base, robot.gravity_m_s2())?;
    Ok((robot, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_robot_file_and_extensions_are_refused() {
        let r = Robot::paper();
        let fit = |v: &[&str]| expand(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>(), &r);
        let p = fit(&["chambers", "ei"]).unwrap();
        let names: Vec<_> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names[0], "section1.ei_n_m2");
        assert_eq!(names[3], "section1.chamber_coefficients_m3[1]");
        assert_eq!(names[5], "section2.chamber_coefficients_m3[1]");
        assert_eq!(p[3].scaling, Scaling::Log { sign: -1.0 });
        let f = fit(&["frame"]).unwrap();
        assert_eq!(f[0].name, "frame.x_m");
        for name in ["plates", "chamber-curves", "ei-pressure"] {
            let e = fit(&[name]).unwrap_err();
            assert!(e.message.contains("does not have"), "{e}");
            assert!(!e.message.contains('\n'));
        }
        assert!(fit(&["eii"]).unwrap_err().message.contains("unknown"));
        for q in &p {
            let v = get(q.target, &r, &Frame::default());
            assert!((q.value(q.unknown(v)) - v).abs() <= 1e-15 * v.abs());
        }
    }
}
