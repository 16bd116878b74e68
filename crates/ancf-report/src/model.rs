//! A [`Model`]: a validated robot with its solver, built once, plus caches that never change
//! an answer: the inverse atlases (one per payload, deterministic) and the model of the last
//! other base angle asked for. Every command runs on one.

use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ancf_core::{
    Atlas, InverseError, InverseSolution, Load, Robot, Solution, Solver, Target,
    DEFAULT_NODE_CAPACITY, MAX_SECTIONS,
};
use ancf_robot_file::rad_to_deg;

use crate::error::Result;
use crate::input::Names;
use crate::robot::robot_with_base;

/// Node capacity of every solver of the front ends.
pub const N: usize = DEFAULT_NODE_CAPACITY;
/// The solver of a model.
pub type ModelSolver = Solver<f64, N>;
/// A forward solution of a model.
pub type Sol = Solution<f64, N>;
/// An inverse solution of a model.
pub type InvSol = InverseSolution<f64, N>;

/// Signed pressures per section in an atlas (9 × 9 for two sections, 9³ for three): the
/// grid of the core's `Tracker::new`, so both give the same cold solutions.
pub const ATLAS_PER_SECTION: usize = 9;
/// Atlases kept per model (one per payload value; the oldest goes first).
const ATLAS_CACHE: usize = 8;

/// An atlas of the size the robot needs.
pub enum AnyAtlas {
    /// Two sections: 9 × 9.
    Two(Box<Atlas<f64, 81>>),
    /// Three sections: 9³.
    Three(Box<Atlas<f64, 729>>),
}

impl AnyAtlas {
    /// A cold inverse solve from the atlas's seeds ([`Solver::inverse`]).
    pub fn inverse(
        &self,
        solver: &ModelSolver,
        target: &Target<f64>,
    ) -> Result<InvSol, InverseError> {
        match self {
            AnyAtlas::Two(a) => solver.inverse(a, target),
            AnyAtlas::Three(a) => solver.inverse(a, target),
        }
    }

    /// Every distinct solution the seeds find, into `out` ([`Solver::inverse_all`]).
    pub fn inverse_all(
        &self,
        solver: &ModelSolver,
        target: &Target<f64>,
        out: &mut [InvSol],
    ) -> Result<usize, InverseError> {
        match self {
            AnyAtlas::Two(a) => solver.inverse_all(a, target, out),
            AnyAtlas::Three(a) => solver.inverse_all(a, target, out),
        }
    }
}

/// A robot, its solver and the caches.
pub struct Model {
    robot: Robot<f64>,
    solver: ModelSolver,
    atlases: Mutex<Vec<(f64, Arc<AnyAtlas>)>>,
    rebased: Mutex<Option<Arc<Model>>>,
}

impl fmt::Debug for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Model")
            .field("robot", &self.robot)
            .finish_non_exhaustive()
    }
}

impl Model {
    /// Validates the robot against the solver capacity and prepares its solver.
    pub fn new(robot: Robot<f64>) -> Result<Arc<Self>> {
        let solver = ModelSolver::new(&robot)?;
        Ok(Arc::new(Model {
            robot,
            solver,
            atlases: Mutex::new(Vec::new()),
            rebased: Mutex::new(None),
        }))
    }

    /// The robot.
    pub fn robot(&self) -> &Robot<f64> {
        &self.robot
    }

    /// The solver.
    pub fn solver(&self) -> &ModelSolver {
        &self.solver
    }

    /// Sections of the robot.
    pub fn sections(&self) -> usize {
        self.robot.sections().len()
    }

    /// A sound bound on the tip's distance from the base mount with `payload_kg` at the tip,
    /// m: base offset + flexible length × (1 + the largest stretch) + the rigid plates (and
    /// their masses in the weight). Pressures only bend
    /// (pure moments), so the axial force anywhere is at most the weight of the robot and
    /// the payload, and the stretch at most that over the smallest axial rigidity; ten
    /// times that, and never less than the 10 % the workspace grid allows, keeps the bound
    /// safe against the penalty's coupling with bending.
    pub fn reach_bound_m(&self, payload_kg: f64) -> f64 {
        let r = &self.robot;
        let mass: f64 = r
            .sections()
            .iter()
            .map(|s| s.linear_density_kg_m * s.length_m + s.plate_mass_kg)
            .sum();
        let weight = r.gravity_m_s2().abs() * (mass + payload_kg.max(0.0));
        let ea = r
            .sections()
            .iter()
            .map(|s| s.ea_resolved_n().min(s.ea_for_n(r.formulation())))
            .fold(f64::INFINITY, f64::min);
        let stretch = (10.0 * weight / ea).max(0.1);
        // Plates are rigid: only the flexible length stretches.
        let plates: f64 = r.sections().iter().map(|s| s.plate_length_m).sum();
        r.base().offset_m.abs() + r.length_m() * (1.0 + stretch) + plates
    }

    /// Base angle, degrees.
    pub fn base_angle_deg(&self) -> f64 {
        rad_to_deg(self.robot.base().angle_rad)
    }

    /// The model with another base angle (degrees; `None`: this one). The last one built is
    /// kept, so repeated calls with the same angle cost nothing.
    pub fn rebased(
        self: &Arc<Self>,
        base_angle_deg: Option<f64>,
        names: Names,
    ) -> Result<Arc<Self>> {
        let robot = robot_with_base(&self.robot, base_angle_deg, names)?;
        if robot.base().angle_rad == self.robot.base().angle_rad {
            return Ok(Arc::clone(self));
        }
        let mut slot = self.rebased.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(m) = slot.as_ref() {
            if m.robot.base().angle_rad == robot.base().angle_rad {
                return Ok(Arc::clone(m));
            }
        }
        let m = Model::new(robot)?;
        *slot = Some(Arc::clone(&m));
        Ok(m)
    }

    /// The atlas for `payload_kg`, built on first use and kept; with the time of the build
    /// when this call made it.
    pub fn atlas(
        &self,
        payload_kg: f64,
    ) -> Result<(Arc<AnyAtlas>, Option<Duration>), InverseError> {
        {
            let cache = self.atlases.lock().unwrap_or_else(|p| p.into_inner());
            if let Some((_, a)) = cache.iter().find(|(m, _)| *m == payload_kg) {
                return Ok((Arc::clone(a), None));
            }
        }
        // Built outside the lock (milliseconds); a concurrent build of the same atlas gives
        // the same entries.
        let t0 = Instant::now();
        let s = self.sections();
        let load = Load::from_torques(&[0.0; MAX_SECTIONS][..s])?.with_payload_kg(payload_kg);
        let atlas = Arc::new(match s {
            2 => AnyAtlas::Two(Box::new(Atlas::build(
                &self.solver,
                &load,
                ATLAS_PER_SECTION,
            )?)),
            _ => AnyAtlas::Three(Box::new(Atlas::build(
                &self.solver,
                &load,
                ATLAS_PER_SECTION,
            )?)),
        });
        let built = t0.elapsed();
        let mut cache = self.atlases.lock().unwrap_or_else(|p| p.into_inner());
        if cache.len() >= ATLAS_CACHE {
            cache.remove(0);
        }
        cache.push((payload_kg, Arc::clone(&atlas)));
        Ok((atlas, Some(built)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    #[test]
    fn rebased_models_are_cached_and_exact() {
        let m = Model::new(Robot::paper()).unwrap();
        assert!(Arc::ptr_eq(
            &m.rebased(Some(-90.0), Names::Keys).unwrap(),
            &m
        ));
        let h = m.rebased(Some(0.0), Names::Keys).unwrap();
        assert!(Arc::ptr_eq(&h, &m.rebased(Some(0.0), Names::Keys).unwrap()));
        assert_eq!(h.robot().base().angle_rad, 0.0);
        assert_eq!(
            m.rebased(Some(f64::NAN), Names::Keys).unwrap_err().kind,
            ErrorKind::InvalidInput
        );
    }

    #[test]
    fn atlases_are_built_once_per_payload() {
        let m = Model::new(Robot::paper()).unwrap();
        let (a, built) = m.atlas(0.03).unwrap();
        assert!(built.is_some());
        let (b, again) = m.atlas(0.03).unwrap();
        assert!(again.is_none() && Arc::ptr_eq(&a, &b));
    }
}
