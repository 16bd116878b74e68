//! The tracker of every front end: the core's point-by-point policy ([`Continuity`]) with
//! the cold solves from its [`Model`]'s atlas cache, one step per target.
//!
//! `ancf track` (a trajectory file), Python's `Robot.track` and `Tracker` (in-memory
//! batches) and, later, targets streamed to a rig all step one of these, so they give the
//! same answers point for point.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{Continuity, InverseError, PointStatus as CorePointStatus, Target};

use crate::error::{Error, Result};
use crate::model::{InvSol, Model, N};
use crate::status::PointStatus;

/// One tracked point.
#[derive(Clone, Debug)]
pub struct TrackStep {
    /// What happened.
    pub status: PointStatus,
    /// The solution (`None` when unreachable).
    pub solution: Option<InvSol>,
    /// Time of the solve, atlas builds excluded.
    pub solve_time: Duration,
    /// Time spent building an atlas for this point (zero unless it needed a new one).
    pub atlas_time: Duration,
}

impl TrackStep {
    /// Signed pressures, kPa, one per section (`None` when unreachable).
    pub fn pressures_kpa(&self) -> Option<Vec<f64>> {
        self.solution
            .as_ref()
            .map(|s| s.pressures_pa().iter().map(|p| p / 1e3).collect())
    }

    /// Section torques, N·m (`None` when unreachable).
    pub fn torques_n_m(&self) -> Option<Vec<f64>> {
        self.solution.as_ref().map(|s| s.torques_n_m().to_vec())
    }

    /// Newton iterations of the solve (`None` when unreachable).
    pub fn iterations(&self) -> Option<usize> {
        self.solution.as_ref().map(|s| s.solution.iterations)
    }
}

/// A trajectory in progress on one model: the previous point's solution and the atlas
/// builds so far.
#[derive(Debug)]
pub struct Tracker {
    model: Arc<Model>,
    continuity: Continuity<f64, N>,
    atlas_builds: usize,
    atlas_time: Duration,
}

impl Tracker {
    /// A tracker for a 2-section robot (tip positions) or a 3-section one (positions and
    /// angles); no other robot has a square inverse problem.
    pub fn new(model: Arc<Model>) -> Result<Self> {
        let s = model.sections();
        if !(s == 2 || s == 3) {
            return Err(Error::invalid(format!(
                "tracking needs a 2-section robot (tip positions) or a 3-section one (positions and angles); this one has {s}"
            )));
        }
        Ok(Tracker {
            model,
            continuity: Continuity::default(),
            atlas_builds: 0,
            atlas_time: Duration::ZERO,
        })
    }

    /// The model tracked.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Forgets the previous point: the next one is solved cold.
    pub fn reset(&mut self) {
        self.continuity.reset();
    }

    /// Makes `solution` the previous point: the next one continues from it (live control:
    /// the arm is where the last command put it).
    pub fn continue_from(&mut self, solution: InvSol) {
        self.continuity.continue_from(solution);
    }

    /// The solution of the previous point, if it was reached.
    pub fn previous(&self) -> Option<&InvSol> {
        self.continuity.previous()
    }

    /// Atlases this tracker had built (one per payload value met at a cold point; none for
    /// a payload the model already had one for).
    pub fn atlas_builds(&self) -> usize {
        self.atlas_builds
    }

    /// Time spent building them.
    pub fn atlas_time(&self) -> Duration {
        self.atlas_time
    }

    /// Solves the next point: from the previous solution on its branch; cold (from the
    /// payload's atlas) for a first point, after an unreachable one, or when the branch
    /// ends, which is then a `branch-jump`.
    pub fn step(&mut self, target: &Target<f64>, payload_kg: f64) -> TrackStep {
        let t0 = Instant::now();
        let (x, y) = match *target {
            Target::Position { x_m, y_m } | Target::Pose { x_m, y_m, .. } => (x_m, y_m),
        };
        if x.hypot(y) > self.model.reach_bound_m(payload_kg) {
            // Beyond any tip the robot could have: unreachable at once, with no solve; the
            // next point starts cold, as after any unreachable one.
            self.continuity.reset();
            return TrackStep {
                status: PointStatus::Unreachable(InverseError::NoSolution),
                solution: None,
                solve_time: t0.elapsed(),
                atlas_time: Duration::ZERO,
            };
        }
        let mut built: Option<Duration> = None;
        let model = &self.model;
        let point = self
            .continuity
            .step(model.solver(), target, payload_kg, |t, load| {
                let (atlas, build) = model.atlas(load.payload_kg)?;
                built = build;
                atlas.inverse(model.solver(), t)
            });
        if let Some(d) = built {
            self.atlas_builds += 1;
            self.atlas_time += d;
        }
        let atlas_time = built.unwrap_or_default();
        TrackStep {
            status: match point.status {
                CorePointStatus::Ok => PointStatus::Ok,
                CorePointStatus::BranchJump(why) => PointStatus::BranchJump(why),
                CorePointStatus::Unreachable(why) => PointStatus::Unreachable(why),
            },
            solution: point.solution,
            solve_time: t0.elapsed().saturating_sub(atlas_time),
            atlas_time,
        }
    }
}
