//! Inverse statics (Python `Robot.inverse`, `Robot.inverse_all`, `ancf inverse` on a planar
//! robot): signed pressures that put the tip at a target, cold from the model's atlas or
//! warm from a previous equilibrium. [`Inverse::report`] is the JSON of `ancf inverse` and
//! Python's `InverseResult.to_dict()`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{InverseError, Load, Target, MAX_SECTIONS};
use serde::Serialize;

use crate::error::{Error, ErrorKind, Result};
use crate::forward::report_nodes;
use crate::input::{check_payload, Names};
use crate::model::{InvSol, Model, Sol};

/// A target for a robot of `sections` sections: a position (2 sections) or a position and
/// tip angle (3 sections).
pub fn target_for(
    sections: usize,
    x_m: f64,
    y_m: f64,
    angle_rad: Option<f64>,
) -> Result<Target<f64>> {
    if !(x_m.is_finite() && y_m.is_finite()) {
        return Err(Error::invalid(format!(
            "target_m: ({}, {}) is not a finite position",
            crate::input::num(x_m),
            crate::input::num(y_m)
        )));
    }
    match (sections, angle_rad) {
        (2, None) => Ok(Target::position(x_m, y_m)),
        (3, Some(a)) if a.is_finite() => Ok(Target::Pose {
            x_m,
            y_m,
            angle_rad: a,
        }),
        (3, Some(a)) => Err(Error::invalid(format!(
            "target_angle_rad: {a} is not a finite angle"
        ))),
        (2, Some(_)) => Err(Error::invalid(
            "a 2-section robot takes tip positions only (its tip angle follows): leave out the target angle",
        )),
        (3, None) => Err(Error::invalid(
            "a 3-section robot takes a tip position and angle: give the target angle (rad)",
        )),
        (s, a) => Err(InverseError::Unsupported {
            sections: s,
            target_dims: if a.is_some() { 3 } else { 2 },
        }
        .into()),
    }
}

/// One inverse problem on a [`Model`] (whose base angle applies).
#[derive(Clone, Copy, Debug)]
pub struct InverseRequest<'a> {
    /// Where the tip should be.
    pub target: Target<f64>,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Follow the solution branch from this equilibrium of the same model (`None`: cold,
    /// from the atlas: the stable, forward-consistent solution with the smallest largest
    /// pressure relative to the limits).
    pub start: Option<&'a Sol>,
    /// How messages name the inputs.
    pub names: Names,
}

/// An inverse solution and what produced it.
#[derive(Clone, Debug)]
pub struct Inverse {
    /// The model solved (base angle applied).
    pub model: Arc<Model>,
    /// The solution.
    pub solution: InvSol,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Time of the solve alone (atlas builds excluded).
    pub solve_time: Duration,
}

impl Inverse {
    /// The report: `ancf inverse --json` on a planar robot and `InverseResult.to_dict()`,
    /// keyed as the Python result's attributes.
    pub fn report(&self) -> InverseReport {
        let s = &self.solution.solution;
        let tip = s.tip();
        InverseReport {
            dimensions: 2,
            pressures_kpa: self
                .solution
                .pressures_pa()
                .iter()
                .map(|p| p / 1e3 + 0.0)
                .collect(),
            torques_n_m: self.solution.torques_n_m().to_vec(),
            tip_m: [tip.x_m, tip.y_m],
            tip_angle_rad: tip.angle_rad,
            nodes: report_nodes(&self.model, s),
            payload_kg: self.payload_kg,
            base_angle_deg: self.model.base_angle_deg(),
            iterations: s.iterations,
            residual: s.residual,
            stable: s.stable,
            solve_time_s: self.solve_time.as_secs_f64(),
        }
    }
}

/// The report of a planar inverse solve (its keys are a contract: the attributes of
/// Python's `InverseResult`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InverseReport {
    /// Always 2 (tells it from a spatial inverse's row, which has 3).
    pub dimensions: u32,
    /// Signed pressures, kPa (+ chamber 1, − chamber 2), one per section.
    pub pressures_kpa: Vec<f64>,
    /// Section torques, N·m.
    pub torques_n_m: Vec<f64>,
    /// Tip position reached `[x, y]`, m.
    pub tip_m: [f64; 2],
    /// Tip direction, rad, in (−π, π].
    pub tip_angle_rad: f64,
    /// `[x, y, x', y']` per node, base first (m, m, 1, 1).
    pub nodes: Vec<[f64; 4]>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// Newton iterations (of the last solve).
    pub iterations: usize,
    /// Infinity norm of the energy gradient at the free nodes.
    pub residual: f64,
    /// Whether the equilibrium is stable.
    pub stable: bool,
    /// Time of the solve alone, s (atlas builds excluded).
    pub solve_time_s: f64,
}

/// An inverse error: the core's message ("unreachable: …" says it all), prefixed with
/// "inverse solve failed" for solver failures.
fn inverse_failure(e: InverseError) -> Error {
    let e = Error::from(e);
    match e.kind {
        ErrorKind::NoEquilibrium => e.context("inverse solve failed"),
        _ => e,
    }
}

/// Two inverse solutions of one robot are the same when no node is farther apart than this
/// fraction of the robot's length (30 µm on the paper robot): far below any physical
/// difference between branches (centimetres), far above the solver's spread at a singular
/// tip Jacobian (about 1 µm).
pub const SAME_SHAPE_REL: f64 = 1e-4;

/// The largest distance between corresponding nodes of two solutions, m.
fn shape_distance_m(a: &InvSol, b: &InvSol) -> f64 {
    a.solution
        .config
        .nodes()
        .iter()
        .zip(b.solution.config.nodes())
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

impl Model {
    /// Inverse statics: cold (the atlas seeds) or warm (from the request's start).
    pub fn inverse(self: &Arc<Self>, req: &InverseRequest<'_>) -> Result<Inverse> {
        check_payload(req.payload_kg, req.names)?;
        let (result, solve_time) = match req.start {
            Some(start) => {
                let load = Load::from_torques(&[0.0; MAX_SECTIONS][..self.sections()])?
                    .with_payload_kg(req.payload_kg);
                let t0 = Instant::now();
                let r = self.solver().inverse_from(start, &req.target, &load);
                (r, t0.elapsed())
            }
            None => {
                let (atlas, _) = self.atlas(req.payload_kg)?;
                let t0 = Instant::now();
                let r = atlas.inverse(self.solver(), &req.target);
                (r, t0.elapsed())
            }
        };
        Ok(Inverse {
            model: Arc::clone(self),
            solution: result.map_err(inverse_failure)?,
            payload_kg: req.payload_kg,
            solve_time,
        })
    }

    /// Every distinct stable, forward-consistent solution the atlas seeds find, smallest
    /// largest relative pressure first (the request's start is not used).
    ///
    /// Distinct means distinct shapes: solutions whose every node lies within
    /// [`SAME_SHAPE_REL`] × the robot's length of an earlier one's are the same solution
    /// (the earlier, lower-pressure one is kept). The core compares torques, which at a
    /// singular tip Jacobian (the rest tip) differ between seeds by a few Pa of pressure
    /// while the shapes agree to a micrometre.
    pub fn inverse_all(self: &Arc<Self>, req: &InverseRequest<'_>) -> Result<Vec<Inverse>> {
        // The core fills a caller's buffer of solutions, and a solution can only be made by
        // the solver: the best one (a cold inverse) serves as the buffer's filler.
        let first = self.inverse(&InverseRequest {
            start: None,
            ..*req
        })?;
        let (atlas, _) = self.atlas(req.payload_kg)?;
        let mut out = [first.solution; ancf_core::INVERSE_SEEDS];
        let t0 = Instant::now();
        let found = atlas
            .inverse_all(self.solver(), &req.target, &mut out)
            .map_err(inverse_failure)?;
        let solve_time = t0.elapsed();
        let tol_m = SAME_SHAPE_REL * self.robot().length_m();
        let mut kept: Vec<&InvSol> = Vec::with_capacity(found);
        for sol in &out[..found] {
            if !kept.iter().any(|k| shape_distance_m(k, sol) <= tol_m) {
                kept.push(sol);
            }
        }
        Ok(kept
            .into_iter()
            .map(|sol| Inverse {
                model: Arc::clone(self),
                solution: *sol,
                payload_kg: req.payload_kg,
                solve_time,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::Robot;

    #[test]
    fn unreachable_and_bad_targets() {
        let m = Model::new(Robot::paper()).unwrap();
        let req = InverseRequest {
            target: Target::position(0.5, 0.5),
            payload_kg: 0.0,
            start: None,
            names: Names::Keys,
        };
        let e = m.inverse(&req).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Unreachable, "{e}");
        assert_eq!(
            target_for(2, 0.1, 0.1, Some(0.0)).unwrap_err().kind,
            ErrorKind::InvalidInput
        );
        assert_eq!(
            target_for(2, f64::NAN, 0.1, None).unwrap_err().kind,
            ErrorKind::InvalidInput
        );
        assert_eq!(
            target_for(4, 0.1, 0.1, None).unwrap_err().kind,
            ErrorKind::InvalidInput
        );
    }

    #[test]
    fn all_solutions_start_with_the_cold_one() {
        let m = Model::new(Robot::paper()).unwrap();
        let req = InverseRequest {
            target: Target::position(0.05, -0.28),
            payload_kg: 0.03,
            start: None,
            names: Names::Keys,
        };
        let one = m.inverse(&req).unwrap();
        let all = m.inverse_all(&req).unwrap();
        assert_eq!(all[0].solution.pressures_pa(), one.solution.pressures_pa());
    }

    #[test]
    fn the_rest_tip_has_one_solution_not_six_near_copies() {
        let m = Model::new(Robot::paper()).unwrap();
        let rest = m
            .solver()
            .solve(&Load::from_torques(&[0.0, 0.0]).unwrap())
            .unwrap();
        let t = rest.tip();
        let req = InverseRequest {
            target: Target::position(t.x_m, t.y_m),
            payload_kg: 0.0,
            start: None,
            names: Names::Keys,
        };
        let all = m.inverse_all(&req).unwrap();
        assert_eq!(
            all.len(),
            1,
            "{:?}",
            all.iter()
                .map(|a| a.solution.pressures_pa().to_vec())
                .collect::<Vec<_>>()
        );
        // The one kept is the rest shape (within the tolerance) at near-zero pressure.
        assert!(all[0]
            .solution
            .pressures_pa()
            .iter()
            .all(|p| p.abs() < 100.0));
        for (p, q) in all[0]
            .solution
            .solution
            .config
            .nodes()
            .iter()
            .zip(rest.config.nodes())
        {
            assert!((p[0] - q[0]).hypot(p[1] - q[1]) < SAME_SHAPE_REL * m.robot().length_m());
        }
        // Away from the singularity distinct branches stay distinct: the paper robot has
        // two shapes (S and C) for a target beside the rest tip.
        let req = InverseRequest {
            target: Target::position(0.05, -0.28),
            ..req
        };
        let all = m.inverse_all(&req).unwrap();
        for (i, a) in all.iter().enumerate() {
            for b in &all[..i] {
                assert!(shape_distance_m(&a.solution, &b.solution) > 1e-3);
            }
        }
    }
}
