//! The parameters a calibration can fit: one table, one entry per parameter kind.
//!
//! An entry says how `--fit NAME` expands into scalar parameters (one per section, per
//! chamber, …), each with its robot-file name and unit, how to read and write it on a
//! [`Robot`] (or on the mocap [`Frame`]) and how it is scaled for the solver: quantities that
//! must stay positive (or negative, a clockwise chamber) and start away from zero are fitted
//! as `log |θ|`, so no step can flip their sign; signed ones plainly, in units of a typical
//! size. The model extensions are entries of the same table:
//!
//! - `plates`: each section's `plate_length_m` and `plate_mass_kg`, in log space when they
//!   start positive; at a zero start (most robot files: no plate) plainly from 0 in units of
//!   5 % of the section's length (10 % of its flexible mass, 10 g without density), with the
//!   lower bound 0 kept by projecting each step onto it (a plate cannot be shorter than
//!   nothing, and `log 0` has no start);
//! - `chamber-curves`: each chamber's quadratic term `Q_j` (m³/kPa), and its cubic `C_j`
//!   (m³/kPa²) where the start robot's curve is cubic, plainly (they change sign: softening
//!   or stiffening), in units of 10 % of `S_j / p_max` (`S_j / p_max²`); a step to a curve
//!   that is no longer monotone on `[0, max_pressure_kpa]` is refused by the robot's own
//!   check and rejected like a failed solve;
//! - `ei-pressure`: each section's `ei_per_kpa_n_m2`, plainly in units of 10 % of
//!   `EI / p_max`; a step that makes `EI + k·p_max` non-positive is refused the same way.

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
    /// Length of section `i`'s end plate, m.
    PlateLength(usize),
    /// Mass of section `i`'s end plate, kg.
    PlateMass(usize),
    /// Quadratic chamber term `Q_j` of section `i`, m³/kPa.
    ChamberQuadratic(usize, usize),
    /// Cubic chamber term `C_j` of section `i`, m³/kPa².
    ChamberCubic(usize, usize),
    /// Growth of section `i`'s EI with pressure, N·m²/kPa.
    EiPressure(usize),
}

impl Target {
    /// Whether the equilibrium depends on it (the frame only moves the predictions).
    pub fn moves_robot(self) -> bool {
        !matches!(self, Target::FrameX | Target::FrameY | Target::FrameAngle)
    }

    /// Whether the residual is affine in it, so a difference quotient of the residual is
    /// exact for any step (see `ancf_core`'s sensitivity notes). The plate mass enters as a
    /// weight (affine); the chamber curve terms as torques `P (S + Q p + C p²)` at the
    /// pose's fixed pressure (affine); `ei_per_kpa_n_m2` as `EI + k |P|` (affine). The plate
    /// length moves where the next section starts and where the weights act: not affine.
    pub fn affine(self) -> bool {
        !matches!(self, Target::BaseAngle | Target::PlateLength(_))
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
    /// Lowest SI value (`-∞`: none): steps are projected onto it (plain scaling only; a
    /// log-scaled value cannot reach its bound 0).
    pub lower: f64,
}

/// The parameters a group expands to on a robot.
type Expand = fn(&Robot<f64>) -> Vec<Target>;

/// A group `--fit` names: a name and the parameters it expands to on a robot.
struct Group {
    name: &'static str,
    expand: Expand,
}

/// Every group, in the order parameters are listed.
const GROUPS: &[Group] = &[
    Group {
        name: "ei",
        expand: |r| (0..r.sections().len()).map(Target::Ei).collect(),
    },
    Group {
        name: "chambers",
        expand: |r| {
            let mut v = Vec::new();
            for (i, s) in r.sections().iter().enumerate() {
                for j in 0..s.chamber_coefficients().len() {
                    v.push(Target::Chamber(i, j));
                }
            }
            v
        },
    },
    Group {
        name: "density",
        expand: |r| (0..r.sections().len()).map(Target::Density).collect(),
    },
    Group {
        name: "base-angle",
        expand: |_| vec![Target::BaseAngle],
    },
    Group {
        name: "frame",
        expand: |_| vec![Target::FrameX, Target::FrameY, Target::FrameAngle],
    },
    Group {
        name: "plates",
        expand: |r| {
            (0..r.sections().len())
                .flat_map(|i| [Target::PlateLength(i), Target::PlateMass(i)])
                .collect()
        },
    },
    Group {
        name: "chamber-curves",
        expand: |r| {
            let mut v = Vec::new();
            for (i, s) in r.sections().iter().enumerate() {
                for j in 0..s.chamber_coefficients().len() {
                    v.push(Target::ChamberQuadratic(i, j));
                    // The cubic only where the start curve is cubic: a quadratic curve has
                    // one free term per chamber, as the bench test identifies it.
                    if s.chamber_cubic_m3_per_kpa2[j] != 0.0 {
                        v.push(Target::ChamberCubic(i, j));
                    }
                }
            }
            v
        },
    },
    Group {
        name: "ei-pressure",
        expand: |r| (0..r.sections().len()).map(Target::EiPressure).collect(),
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
        chosen[k] = true;
    }
    let mut out = Vec::new();
    for (g, _) in GROUPS.iter().zip(&chosen).filter(|(_, c)| **c) {
        for t in (g.expand)(robot) {
            out.push(param(t, robot));
        }
    }
    Ok(out)
}

fn param(target: Target, robot: &Robot<f64>) -> Param {
    let v = get(target, robot, &Frame::default());
    let length = robot.length_m();
    let sections = robot.sections();
    let pmax_kpa = |i: usize| sections[i].max_pressure_pa / 1e3;
    let mut lower = f64::NEG_INFINITY;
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
        // A zero start density cannot be fitted in log space: plainly, with its bound 0.
        Target::Density(i) => {
            lower = 0.0;
            (
                format!("section{}.linear_density_kg_m", i + 1),
                "kg/m",
                Scaling::Plain {
                    start: 0.0,
                    scale: 0.1,
                },
            )
        }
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
        Target::PlateLength(i) => {
            let name = format!("section{}.plate_length_m", i + 1);
            if v > 0.0 {
                (name, "m", Scaling::Log { sign: 1.0 })
            } else {
                lower = 0.0;
                let scale = 0.05 * sections[i].length_m;
                (name, "m", Scaling::Plain { start: 0.0, scale })
            }
        }
        Target::PlateMass(i) => {
            let name = format!("section{}.plate_mass_kg", i + 1);
            if v > 0.0 {
                (name, "kg", Scaling::Log { sign: 1.0 })
            } else {
                lower = 0.0;
                let flexible = sections[i].linear_density_kg_m * sections[i].length_m;
                let scale = if flexible > 0.0 { 0.1 * flexible } else { 0.01 };
                (name, "kg", Scaling::Plain { start: 0.0, scale })
            }
        }
        Target::ChamberQuadratic(i, j) => (
            format!("section{}.chamber_quadratic_m3_per_kpa[{j}]", i + 1),
            "m³/kPa",
            Scaling::Plain {
                start: v,
                scale: 0.1 * sections[i].chamber_coefficients_m3[j].abs() / pmax_kpa(i),
            },
        ),
        Target::ChamberCubic(i, j) => (
            format!("section{}.chamber_cubic_m3_per_kpa2[{j}]", i + 1),
            "m³/kPa²",
            Scaling::Plain {
                start: v,
                scale: 0.1 * sections[i].chamber_coefficients_m3[j].abs() / pmax_kpa(i).powi(2),
            },
        ),
        Target::EiPressure(i) => (
            format!("section{}.ei_per_kpa_n_m2", i + 1),
            "N·m²/kPa",
            Scaling::Plain {
                start: v,
                scale: 0.1 * sections[i].ei_n_m2 / pmax_kpa(i),
            },
        ),
    };
    Param {
        name,
        unit,
        target,
        scaling,
        lower,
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

    /// The lowest unknown `u` (`-∞`: none).
    pub fn lower_unknown(&self) -> f64 {
        match self.scaling {
            Scaling::Plain { .. } if self.lower.is_finite() => self.unknown(self.lower),
            _ => f64::NEG_INFINITY,
        }
    }

    /// The step of the difference quotient of the residual in this parameter at SI value
    /// `v`: 1 % of the value (or of a typical change at zero) where the residual is affine
    /// (any step is exact, this one keeps rounding small); `1e-5` rad for the base angle
    /// (second order: truncation ~1e-10) and `1e-6` of the section's length for a plate
    /// (the residual curves strongly in it, through the axial penalty of the element after
    /// the plate: `1e-5` leaves 1e-6 relative, `1e-6` about 1e-8).
    pub fn difference_step(&self, v: f64, robot: &Robot<f64>) -> f64 {
        match self.target {
            Target::BaseAngle => 1e-5,
            Target::PlateLength(i) => 1e-6 * robot.sections()[i].length_m,
            _ => {
                let typical = match self.scaling {
                    Scaling::Plain { scale, .. } => scale.abs(),
                    Scaling::Log { .. } => v.abs(),
                };
                0.01 * if v != 0.0 { v.abs() } else { typical }.max(1e-300)
            }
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
        Target::PlateLength(i) => s[i].plate_length_m,
        Target::PlateMass(i) => s[i].plate_mass_kg,
        Target::ChamberQuadratic(i, j) => s[i].chamber_quadratic_m3_per_kpa[j],
        Target::ChamberCubic(i, j) => s[i].chamber_cubic_m3_per_kpa2[j],
        Target::EiPressure(i) => s[i].ei_per_kpa_n_m2,
    }
}

/// The robot and frame with the parameters set to SI `values`; an invalid robot (a step
/// to a chamber curve that is not monotone, an EI(P) that reaches zero) is an error.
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
            Target::PlateLength(i) => sections[i].plate_length_m = v,
            Target::PlateMass(i) => sections[i].plate_mass_kg = v,
            Target::ChamberQuadratic(i, j) => sections[i].chamber_quadratic_m3_per_kpa[j] = v,
            Target::ChamberCubic(i, j) => sections[i].chamber_cubic_m3_per_kpa2[j] = v,
            Target::EiPressure(i) => sections[i].ei_per_kpa_n_m2 = v,
        }
    }
    let robot = Robot::new(&sections, base, robot.gravity_m_s2())?;
    Ok((robot, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_robot_file() {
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
        let x = fit(&["plates", "chamber-curves", "ei-pressure"]).unwrap();
        let names: Vec<_> = x.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "section1.plate_length_m",
                "section1.plate_mass_kg",
                "section2.plate_length_m",
                "section2.plate_mass_kg",
                "section1.chamber_quadratic_m3_per_kpa[0]",
                "section1.chamber_quadratic_m3_per_kpa[1]",
                "section2.chamber_quadratic_m3_per_kpa[0]",
                "section2.chamber_quadratic_m3_per_kpa[1]",
                "section1.ei_per_kpa_n_m2",
                "section2.ei_per_kpa_n_m2",
            ]
        );
        // The paper has no plates: plainly from 0, bounded below by 0.
        assert_eq!(x[0].lower, 0.0);
        assert_eq!(x[0].lower_unknown(), 0.0);
        assert!(matches!(x[0].scaling, Scaling::Plain { start, .. } if start == 0.0));
        // A robot with plates and a cubic curve: plates in log space, the cubic listed.
        let s: Vec<_> = r
            .sections()
            .iter()
            .map(|s| {
                s.with_plate(0.02, 0.05)
                    .with_chamber_curve(&[-1e-9, 1e-9], &[1e-12, 0.0])
            })
            .collect();
        let rc = Robot::new(&s, r.base(), r.gravity_m_s2()).unwrap();
        let y = expand(&["plates".into(), "chamber-curves".into()], &rc).unwrap();
        assert_eq!(y[0].scaling, Scaling::Log { sign: 1.0 });
        assert_eq!(y[0].lower_unknown(), f64::NEG_INFINITY);
        assert_eq!(y[5].name, "section1.chamber_cubic_m3_per_kpa2[0]");
        assert_eq!(y.len(), 4 + 6);
        assert_eq!(y[8].name, "section2.chamber_cubic_m3_per_kpa2[0]");
        for q in &y {
            let v = get(q.target, &rc, &Frame::default());
            assert!((q.value(q.unknown(v)) - v).abs() <= 1e-15 * v.abs());
        }
        assert!(fit(&["eii"]).unwrap_err().message.contains("unknown"));
        for q in &p {
            let v = get(q.target, &r, &Frame::default());
            assert!((q.value(q.unknown(v)) - v).abs() <= 1e-15 * v.abs());
        }
    }
}
