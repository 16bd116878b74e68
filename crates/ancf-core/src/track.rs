//! Trajectory tracking: the inverse model applied point after point, keeping each solution
//! continuous with the previous one (paper §V-D), and saying so when it cannot.
//!
//! The CLI's `ancf track` (with its own atlas cache, through [`Continuity`]) and the Python
//! `Robot.track` (through [`Tracker`]) both run this policy, so they give the same answers.

use nalgebra::RealField;

use crate::error::InverseError;
use crate::inverse::{Atlas, InverseSolution, Target};
use crate::load::Load;
use crate::robot::MAX_SECTIONS;
use crate::solver::Solver;

/// What happened at one trajectory point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointStatus {
    /// Solved, continuous with the previous point (or the first point, or the first after an
    /// unreachable one).
    Ok,
    /// The previous point's branch folds before this target (or leaves the pressure limits;
    /// the error says which): the point was solved afresh on another branch, so the robot
    /// would jump here. The pressures are given.
    BranchJump(InverseError),
    /// No pressures within the limits put the tip there.
    Unreachable(InverseError),
}

/// One solved (or not) trajectory point.
#[derive(Clone, Copy, Debug)]
pub struct TrackPoint<T, const N: usize> {
    /// What happened.
    pub status: PointStatus,
    /// The solution, unless unreachable.
    pub solution: Option<InverseSolution<T, N>>,
}

/// The point-by-point policy without any atlas: keeps the previous solution, continues from
/// it, and decides each point's [`PointStatus`]; how a point is solved afresh ("cold") is
/// the caller's, so a front end can keep its own atlas cache. [`Tracker`] pairs it with one.
#[derive(Clone, Copy, Debug)]
pub struct Continuity<T, const N: usize> {
    previous: Option<InverseSolution<T, N>>,
}

impl<T: RealField + Copy, const N: usize> Default for Continuity<T, N> {
    fn default() -> Self {
        Continuity { previous: None }
    }
}

impl<T: RealField + Copy, const N: usize> Continuity<T, N> {
    /// Forgets the previous point: the next one is solved afresh.
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// Makes `solution` the previous point: the next one continues from it.
    pub fn continue_from(&mut self, solution: InverseSolution<T, N>) {
        self.previous = Some(solution);
    }

    /// The previous point's solution, if it had one.
    pub fn previous(&self) -> Option<&InverseSolution<T, N>> {
        self.previous.as_ref()
    }

    /// Solves the next point with the given payload: from the previous solution if there is
    /// one, otherwise (or when that fails) by `cold(target, load)`, which must solve the point
    /// afresh (e.g. [`Solver::inverse`] on an atlas for `load`'s payload).
    pub fn step(
        &mut self,
        solver: &Solver<T, N>,
        target: &Target<T>,
        payload_kg: T,
        cold: impl FnOnce(&Target<T>, &Load<T>) -> Result<InverseSolution<T, N>, InverseError>,
    ) -> TrackPoint<T, N> {
        let sections = solver.robot().sections().len();
        let zeros = [T::zero(); MAX_SECTIONS];
        let load = match Load::from_torques(&zeros[..sections]) {
            Ok(l) => l.with_payload_kg(payload_kg),
            Err(e) => return unreachable_point(e.into()),
        };
        let continued = self
            .previous
            .as_ref()
            .map(|prev| solver.inverse_from(&prev.solution, target, &load));
        let (status, result) = match continued {
            Some(Ok(sol)) => (PointStatus::Ok, Ok(sol)),
            // The continuous solution ends (a fold) or leaves the pressure limits: solve
            // afresh; if that succeeds the robot has to jump, and if it fails the point is
            // unreachable.
            Some(Err(why)) => (PointStatus::BranchJump(why), cold(target, &load)),
            None => (PointStatus::Ok, cold(target, &load)),
        };
        match result {
            Ok(sol) => {
                self.previous = Some(sol);
                TrackPoint {
                    status,
                    solution: Some(sol),
                }
            }
            Err(e) => {
                self.previous = None;
                unreachable_point(e)
            }
        }
    }
}

/// Solves a trajectory point by point: [`Continuity`] with the atlas of the current payload
/// (rebuilt when a cold solve needs another payload); `A` is the atlas capacity (81 for two
/// sections on a 9 × 9 grid, 729 for three). It owns no solver: pass the same one to every
/// [`Tracker::step`].
pub struct Tracker<T, const N: usize, const A: usize> {
    continuity: Continuity<T, N>,
    atlas: Option<(T, Atlas<T, A>)>,
    grid: usize,
    atlas_builds: usize,
}

impl<T: RealField + Copy, const N: usize, const A: usize> Default for Tracker<T, N, A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: RealField + Copy, const N: usize, const A: usize> Tracker<T, N, A> {
    /// A tracker with an atlas grid of 9 pressures per section.
    pub fn new() -> Self {
        Tracker {
            continuity: Continuity::default(),
            atlas: None,
            grid: 9,
            atlas_builds: 0,
        }
    }

    /// Forgets the previous point: the next one is solved afresh.
    pub fn reset(&mut self) {
        self.continuity.reset();
    }

    /// Makes `solution` the previous point: the next one continues from it.
    pub fn continue_from(&mut self, solution: InverseSolution<T, N>) {
        self.continuity.continue_from(solution);
    }

    /// The previous point's solution, if it had one.
    pub fn previous(&self) -> Option<&InverseSolution<T, N>> {
        self.continuity.previous()
    }

    /// How many atlases were built so far (one per payload change that needed a fresh solve).
    pub fn atlas_builds(&self) -> usize {
        self.atlas_builds
    }

    /// Solves the next point of the trajectory with the given payload.
    pub fn step(
        &mut self,
        solver: &Solver<T, N>,
        target: &Target<T>,
        payload_kg: T,
    ) -> TrackPoint<T, N> {
        let (atlas, builds, grid) = (&mut self.atlas, &mut self.atlas_builds, self.grid);
        self.continuity.step(solver, target, payload_kg, |t, load| {
            let stale = match atlas {
                Some((p, _)) => *p != load.payload_kg,
                None => true,
            };
            if stale {
                *atlas = Some((load.payload_kg, Atlas::build(solver, load, grid)?));
                *builds += 1;
            }
            match atlas {
                Some((_, a)) => solver.inverse(a, t),
                None => Err(InverseError::NoSolution),
            }
        })
    }
}

fn unreachable_point<T, const N: usize>(e: InverseError) -> TrackPoint<T, N> {
    TrackPoint {
        status: PointStatus::Unreachable(e),
        solution: None,
    }
}
