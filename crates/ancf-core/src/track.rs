//! Trajectory tracking: the inverse model applied point after point, keeping each solution
//! continuous with the previous one (paper §V-D), and saying so when it cannot.
//!
//! The CLI's `ancf track` and the Python `Robot.track` both run this state machine, so they
//! give the same answers.

use nalgebra::RealField;

use crate::inverse::{Atlas, InverseError, InverseSolution, Target};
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

/// Solves a trajectory point by point. Holds the previous solution and the atlas of the
/// current payload (rebuilt when the payload changes); `A` is the atlas capacity (81 for two
/// sections on a 9 × 9 grid, 729 for three). It owns no solver: pass the same one to every
/// [`Tracker::step`].
pub struct Tracker<T, const N: usize, const A: usize> {
    atlas: Option<(T, Atlas<T, A>)>,
    previous: Option<InverseSolution<T, N>>,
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
            atlas: None,
            previous: None,
            grid: 9,
            atlas_builds: 0,
        }
    }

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
            Some(Err(why)) => (
                PointStatus::BranchJump(why),
                self.cold(solver, target, &load),
            ),
            None => (PointStatus::Ok, self.cold(solver, target, &load)),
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

    fn cold(
        &mut self,
        solver: &Solver<T, N>,
        target: &Target<T>,
        load: &Load<T>,
    ) -> Result<InverseSolution<T, N>, InverseError> {
        let payload = load.payload_kg;
        let stale = match &self.atlas {
            Some((p, _)) => *p != payload,
            None => true,
        };
        if stale {
            self.atlas = Some((payload, Atlas::build(solver, load, self.grid)?));
            self.atlas_builds += 1;
        }
        match &self.atlas {
            Some((_, atlas)) => solver.inverse(atlas, target),
            None => Err(InverseError::NoSolution),
        }
    }
}

fn unreachable_point<T, const N: usize>(e: InverseError) -> TrackPoint<T, N> {
    TrackPoint {
        status: PointStatus::Unreachable(e),
        solution: None,
    }
}
