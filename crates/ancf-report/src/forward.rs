//! Forward statics (`ancf forward`, Python `Robot.forward`): pressures or torques, a payload
//! and the model's base angle in; the equilibrium out, and its report.
//!
//! The run allocates nothing: the request borrows its values and the outcome holds fixed
//! arrays, so a warm-started solve from Python costs the solve alone. The report (with
//! vectors) is built only when asked for.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{ActuationError, Load, MAX_SECTIONS};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::input::{check_finite, check_payload, Names};
use crate::model::{Model, Sol};

/// Above this `max_stretch` a report warns: the loads stretch the backbone far beyond the
/// nearly inextensible layer the model stands for.
pub const STRETCH_WARNING: f64 = 1e-2;

/// What drives the sections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Actuation<'a> {
    /// Signed pressures per section, kPa (`+` feeds chamber 1, `−` chamber 2).
    PressuresKpa(&'a [f64]),
    /// Section torques, N·m (positive bends counter-clockwise).
    TorquesNm(&'a [f64]),
}

/// One forward problem on a [`Model`] (whose base angle applies).
#[derive(Clone, Copy, Debug)]
pub struct ForwardRequest<'a> {
    /// Pressures or torques, one per section.
    pub actuation: Actuation<'a>,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Solve along the load path from this equilibrium of the same model instead of from
    /// rest.
    pub start: Option<&'a Sol>,
    /// How messages name the inputs.
    pub names: Names,
}

impl<'a> ForwardRequest<'a> {
    /// A cold solve without payload.
    pub fn new(actuation: Actuation<'a>, names: Names) -> Self {
        ForwardRequest {
            actuation,
            payload_kg: 0.0,
            start: None,
            names,
        }
    }

    /// The same request with a payload, kg.
    #[must_use]
    pub fn with_payload_kg(mut self, payload_kg: f64) -> Self {
        self.payload_kg = payload_kg;
        self
    }
}

/// A solved forward problem.
#[derive(Clone, Debug)]
pub struct Forward {
    /// The model solved (base angle applied).
    pub model: Arc<Model>,
    /// The equilibrium.
    pub solution: Sol,
    /// The signed pressures, kPa, when the request gave pressures (first `sections`
    /// entries).
    pressures_kpa: Option<[f64; MAX_SECTIONS]>,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Time of the solve alone.
    pub solve_time: Duration,
}

impl Model {
    /// Checks the request, builds the load and solves.
    ///
    /// Input errors come back with the core's one-line messages (which name the section and
    /// the limit); a solver failure is prefixed with "forward solve failed".
    pub fn forward(self: &Arc<Self>, req: &ForwardRequest<'_>) -> Result<Forward> {
        check_payload(req.payload_kg, req.names)?;
        let s = self.sections();
        let (load, pressures_kpa) = match req.actuation {
            Actuation::PressuresKpa(p) => {
                if p.len() != s {
                    return Err(ActuationError::WrongCount {
                        given: p.len(),
                        sections: s,
                    }
                    .into());
                }
                crate::input::check_pressures_kpa(self.robot(), p)?;
                let mut pa = [0.0; MAX_SECTIONS];
                let mut kpa = [0.0; MAX_SECTIONS];
                for i in 0..s {
                    pa[i] = p[i] * 1e3;
                    kpa[i] = p[i];
                }
                (self.robot().load_from_pressures_pa(&pa[..s])?, Some(kpa))
            }
            Actuation::TorquesNm(m) => {
                check_finite("torques_n_m", m, req.names)?;
                if m.len() != s {
                    return Err(Error::invalid(format!(
                        "{} given for a robot with {}",
                        crate::csv::count(m.len(), "torque"),
                        crate::csv::count(s, "section")
                    )));
                }
                (Load::from_torques(m)?, None)
            }
        };
        let load = load.with_payload_kg(req.payload_kg);
        let t0 = Instant::now();
        let result = match req.start {
            None => self.solver().solve(&load),
            Some(start) => self.solver().solve_from(start, &load),
        };
        let solve_time = t0.elapsed();
        let solution = result.map_err(|e| Error::from(e).context("forward solve failed"))?;
        Ok(Forward {
            model: Arc::clone(self),
            solution,
            pressures_kpa,
            payload_kg: req.payload_kg,
            solve_time,
        })
    }
}

impl Forward {
    /// A result from its parts, as an earlier one gave them (a pickled Python
    /// `ForwardResult` restored).
    pub fn from_parts(
        model: Arc<Model>,
        solution: Sol,
        pressures_kpa: Option<&[f64]>,
        payload_kg: f64,
        solve_time: Duration,
    ) -> Self {
        let pressures_kpa = pressures_kpa.map(|p| {
            let mut a = [0.0; MAX_SECTIONS];
            for (d, s) in a.iter_mut().zip(p) {
                *d = *s;
            }
            a
        });
        Forward {
            model,
            solution,
            pressures_kpa,
            payload_kg,
            solve_time,
        }
    }

    /// The signed pressures, kPa, if the request gave pressures.
    pub fn pressures_kpa(&self) -> Option<&[f64]> {
        let s = self.model.sections();
        self.pressures_kpa.as_ref().map(|p| &p[..s])
    }

    /// Largest `| |r'| − 1 |` over the nodes (1).
    pub fn max_stretch(&self) -> f64 {
        self.solution.config.max_stretch()
    }

    /// Each section's end plate as `[[x_start, y_start], [x_end, y_end]]`, m, base first
    /// (zero-length plates included: one point at the section's end).
    pub fn plates_m(&self) -> Vec<[[f64; 2]; 2]> {
        let nodes = self.solution.config.nodes();
        (0..self.model.sections())
            .filter_map(|i| self.model.robot().plate_m(nodes, i))
            .map(|[a, b]| [[a.x, a.y], [b.x, b.y]])
            .collect()
    }

    /// The report: the JSON object of `ancf forward --json`.
    pub fn report(&self) -> ForwardReport {
        let s = &self.solution;
        let tip = s.tip();
        ForwardReport {
            tip: TipReport {
                x_m: tip.x_m,
                y_m: tip.y_m,
                angle_rad: tip.angle_rad,
            },
            nodes: report_nodes(&self.model, s),
            plates_m: self.plates_m(),
            torques_n_m: s.torques_n_m().to_vec(),
            pressures_kpa: self.pressures_kpa().map(<[f64]>::to_vec),
            payload_kg: self.payload_kg,
            base_angle_deg: self.model.base_angle_deg(),
            iterations: s.iterations,
            residual: s.residual,
            stable: s.stable,
            snap_throughs: s.snap_throughs,
            max_stretch: self.max_stretch(),
        }
    }
}

/// The exact base node `[x, y, x', y']` of a model: the clamped node sits at
/// `offset · (cos α, sin α)` with tangent `(cos α, sin α)`. For base angles that are whole
/// multiples of 90° the cosine and sine are written exactly (the solver's `cos(−π/2)` is
/// 6.1e-17), and no coordinate is a negative zero.
pub fn base_node(model: &Model) -> [f64; 4] {
    let deg = model.base_angle_deg();
    let quarter = deg / 90.0;
    let (sa, ca) = if quarter == quarter.round() && quarter.abs() < 1e15 {
        // rem_euclid of an integer-valued float is exact.
        match quarter.rem_euclid(4.0) as u8 {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        model.robot().base().angle_rad.sin_cos()
    };
    let r = model.robot().base().offset_m;
    // `+ 0.0` turns -0.0 into 0.0.
    [r * ca + 0.0, r * sa + 0.0, ca + 0.0, sa + 0.0]
}

/// The nodes of a solution as reports give them: base first, the base node exact
/// ([`base_node`]), the others as solved.
pub fn report_nodes(model: &Model, sol: &Sol) -> Vec<[f64; 4]> {
    let mut nodes: Vec<[f64; 4]> = sol
        .config
        .nodes()
        .iter()
        .map(|q| [q[0], q[1], q[2], q[3]])
        .collect();
    if let Some(first) = nodes.first_mut() {
        *first = base_node(model);
    }
    nodes
}

/// Tip pose in a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TipReport {
    /// m
    pub x_m: f64,
    /// m
    pub y_m: f64,
    /// rad, in (−π, π]
    pub angle_rad: f64,
}

/// The report of a forward solve (`ancf forward --json`, `ForwardResult.to_dict()`; its keys
/// are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ForwardReport {
    /// Tip pose.
    pub tip: TipReport,
    /// `[x, y, x', y']` per node, base first (m, m, 1, 1).
    pub nodes: Vec<[f64; 4]>,
    /// Each section's end plate `[[x_start, y_start], [x_end, y_end]]`, m, base first (one
    /// entry per section, zero-length plates included).
    pub plates_m: Vec<[[f64; 2]; 2]>,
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
    /// Snap-throughs on the way from the rest shape: the loads buckle the robot onto
    /// another equilibrium branch (the equilibrium may still be stable).
    pub snap_throughs: usize,
    /// Largest `| |r'| − 1 |` over the nodes (1): the model assumes a nearly inextensible
    /// backbone, so values beyond [`STRETCH_WARNING`] flag loads outside it.
    pub max_stretch: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use ancf_core::Robot;

    fn paper() -> Arc<Model> {
        Model::new(Robot::paper()).unwrap()
    }

    #[test]
    fn pressures_and_equivalent_torques_agree() {
        let m = paper();
        let p = [100.0, -50.0];
        let a = m
            .forward(&ForwardRequest::new(
                Actuation::PressuresKpa(&p),
                Names::Keys,
            ))
            .unwrap();
        let torques = a.solution.torques_n_m().to_vec();
        let b = m
            .forward(&ForwardRequest::new(
                Actuation::TorquesNm(&torques),
                Names::Keys,
            ))
            .unwrap();
        assert_eq!(a.solution.tip(), b.solution.tip());
        assert_eq!(a.report().pressures_kpa, Some(p.to_vec()));
        assert_eq!(b.report().pressures_kpa, None);
    }

    #[test]
    fn the_base_node_is_written_exactly() {
        let m = paper();
        let f = m
            .forward(&ForwardRequest::new(
                Actuation::PressuresKpa(&[120.0, -80.0]),
                Names::Keys,
            ))
            .unwrap();
        let n = f.report().nodes;
        // Hanging down from the origin: (0, 0) pointing along −y, with no -0.0 and no
        // 6.1e-17 (the solver's cos(−π/2)).
        assert_eq!(n[0], [0.0, 0.0, 0.0, -1.0]);
        assert!(n[0].iter().all(|v| !(v.is_sign_negative() && *v == 0.0)));
        let solved = f.solution.config.nodes()[0];
        for k in 0..4 {
            assert!((n[0][k] - solved[k]).abs() < 1e-15);
        }
        // Other angles and an offset: the closed form.
        for (deg, offset) in [
            (0.0, 0.02),
            (90.0, 0.01),
            (180.0, 0.0),
            (-270.0, 0.03),
            (30.0, 0.02),
        ] {
            let paper = Robot::paper();
            let base = ancf_core::Base {
                angle_rad: f64::to_radians(deg),
                offset_m: offset,
            };
            let robot = Robot::new(paper.sections(), base, paper.gravity_m_s2()).unwrap();
            let m = Model::new(robot).unwrap();
            let b = base_node(&m);
            let a = f64::to_radians(deg);
            let want = [offset * a.cos(), offset * a.sin(), a.cos(), a.sin()];
            for k in 0..4 {
                assert!((b[k] - want[k]).abs() < 1e-15, "{deg}°: {b:?} vs {want:?}");
                assert!(!(b[k] == 0.0 && b[k].is_sign_negative()));
            }
        }
    }

    #[test]
    fn bad_input_is_invalid_input() {
        let m = paper();
        let kind = |a: Actuation<'_>, payload: f64| {
            let req = ForwardRequest::new(a, Names::Flags).with_payload_kg(payload);
            m.forward(&req).unwrap_err()
        };
        let e = kind(Actuation::PressuresKpa(&[250.0, 0.0]), 0.0);
        assert_eq!(
            (e.kind, e.message.as_str()),
            (
                ErrorKind::InvalidInput,
                "section 1: |250 kPa| exceeds the section's limit of 200 kPa"
            )
        );
        let e = kind(Actuation::PressuresKpa(&[f64::NAN, 0.0]), 0.0);
        assert!(e
            .message
            .contains("section 1: the pressure is not a finite number"));
        let e = kind(Actuation::PressuresKpa(&[1.0, 2.0, 3.0]), 0.0);
        assert_eq!(e.message, "3 pressures given for a robot with 2 sections");
        let e = kind(Actuation::TorquesNm(&[0.1]), 0.0);
        assert_eq!(e.message, "1 torque given for a robot with 2 sections");
        let e = kind(Actuation::TorquesNm(&[0.1, f64::NAN]), 0.0);
        assert_eq!(
            e.message,
            "--torques-n-m: section 2: NaN is not a finite number"
        );
        let e = kind(Actuation::PressuresKpa(&[1.0, 1.0]), -1.0);
        assert!(e.message.starts_with("--payload-kg must be a finite mass"));
        let e = kind(Actuation::TorquesNm(&[1e6, 1e6]), 0.0);
        assert_eq!(e.kind, ErrorKind::NoEquilibrium);
        assert!(e.message.starts_with("forward solve failed: "), "{e}");
    }
}
