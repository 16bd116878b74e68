//! The solver's tuning.

use nalgebra::RealField;

use crate::formulation::Formulation;
use crate::scalar::c;

/// Tuning of the Newton iterations; the defaults suit `f64` and `f32`, and
/// [`SolverOptions::for_formulation`] (what [`Solver::new`](crate::Solver::new) sets) adapts
/// them to the robot's formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions<T> {
    /// Convergence: the largest Newton update, positions divided by the robot length, falls
    /// below this.
    pub tolerance: T,
    /// Most Newton iterations of one corrector or of a plain Newton solve.
    pub max_iterations: usize,
    /// Most iterations of a whole solve, all stages together.
    pub max_total_iterations: usize,
    /// Largest corrector travel (scaled like `tolerance`) accepted for a continuation step;
    /// a larger one suggests Newton jumped to another branch and the step is halved.
    pub max_corrector_travel: T,
    /// Smallest continuation step before a limit point is declared.
    pub min_step: T,
    /// Convergence tolerance at intermediate points of a load path (they only guide the
    /// path; the end point is solved to `tolerance`).
    pub path_tolerance: T,
    /// Most Newton iterations of one continuation corrector (a slow corrector means the
    /// step was too long).
    pub corrector_iterations: usize,
    /// Largest node rotation a continuation predictor may take in one step, rad.
    pub max_predicted_rotation: T,
    /// At a limit point of the load path (the stable branch folds back or bifurcates), let
    /// the robot snap: descend the energy to the stable equilibrium it falls into and go on
    /// along the path, counting it in [`Solution::snap_throughs`](crate::Solution::snap_throughs).
    /// When `false`, a limit point is the error
    /// [`SolveError::LimitPoint`](crate::SolveError::LimitPoint).
    pub snap_through: bool,
}

impl<T: RealField + Copy> Default for SolverOptions<T> {
    fn default() -> Self {
        let eps = T::default_epsilon();
        SolverOptions {
            // Well above the rounding floor of either float; Newton's quadratic convergence
            // makes the last update far smaller than the error it leaves.
            tolerance: if eps < c(1e-10) { c(1e-9) } else { c(2e-5) },
            max_iterations: 25,
            max_total_iterations: 400,
            max_corrector_travel: c(0.15),
            min_step: c(1.0 / 1024.0),
            path_tolerance: c(1e-4),
            corrector_iterations: 8,
            max_predicted_rotation: c(0.6),
            snap_through: true,
        }
    }
}

impl<T: RealField + Copy> SolverOptions<T> {
    /// The defaults for a robot solved with `formulation`: [`SolverOptions::default`] for the
    /// paper's; for the accurate formulation, longer load-path steps (a predicted node
    /// rotation of up to 1 rad, a corrector travel of up to 0.6). Its correctors, with each
    /// chord turned by its own rotation, converge from much further than the paper's; the
    /// paper's bounds made a third of their steps fail and halve. Measured on the paper robot
    /// (hanging and horizontal, 7 × 7 pressures −200…200 kPa, 0/30/60 g, 294 cold solves at
    /// 4 elements per section): 3939 → 2900 Newton iterations, every tip the same to 1e-9 m,
    /// no snap-through; the benchmark loads 12, 12, 15 → 9, 8, 10.
    pub fn for_formulation(formulation: Formulation) -> Self {
        let d = Self::default();
        match formulation {
            Formulation::Paper => d,
            Formulation::Accurate => SolverOptions {
                max_predicted_rotation: c(1.0),
                max_corrector_travel: c(0.6),
                ..d
            },
        }
    }
}
