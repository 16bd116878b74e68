//! The spatial inverse: chamber pressures that put the tip at a 3-D point, and (three
//! sections) also point its tangent along a direction.
//!
//! Two three-chamber sections give six pressures for three tip equations, so the inverse is
//! redundant. The criterion that picks one answer: the least `Σ (pᵢ / p_max,i)²` among the
//! pressures with `0 ≤ pᵢ ≤ p_max,i` (one regulator per chamber, each with its limit) that
//! put the tip on the target. It is smooth (Newton-friendly), uses opposing chambers as
//! little as possible (no co-contraction), and spreads the load over the chambers in
//! proportion to their limits. [`SpatialInverse::solve_pointing`] adds two equations, the
//! tip tangent `d₃` on a unit direction (the roll about it stays free): nine pressures of
//! three three-chamber sections for five equations.
//!
//! # Method
//!
//! Sequential quadratic programming on that problem. At the pressures `p` of a forward
//! equilibrium, with the analytic `J = ∂tip/∂p = J_tip H⁻¹ B`
//! ([`SpatialSolver::tip_pressure_jacobian`]) and `e = target − tip`, the step goes to the
//! solution of the linearised problem in the scaled pressures `x = p / p_max`:
//! minimise `|x|²` subject to `A x = d` (`A = J diag(p_max)`, `d = e + A x₀`) and
//! `0 ≤ x ≤ 1`. Its optimality conditions say `x = clamp(Aᵀλ, 0, 1)` with `λ` the root of
//! the piecewise-linear `A clamp(Aᵀλ, 0, 1) = d`: the gradient of a convex, piecewise
//! quadratic dual with one unknown per equation (at most six), minimised by Newton's method on the pieces (a full step
//! that keeps the set of free chambers is exact, so it ends in finitely many steps; a
//! backtracking line search makes it global). A Tikhonov term `ε |λ|²` (ε at rounding level)
//! keeps the dual solvable when the linearised target is out of reach: the step then goes
//! to the nearest reachable point. That step (the identity step) fixes the active set; the
//! step taken has the curvature of the Lagrangian too (`λᵀ ∂²tip/∂p²`, by a damped BFGS
//! update kept from point to point), so the null-space iteration converges quadratically,
//! not linearly. The step is damped (at most a quarter of each limit) and
//! backtracked on the tip distance, so it stays on the branch of the start. At the fixed
//! point the tip is on the target and the pressures satisfy the KKT conditions of the
//! criterion. A target the arm cannot reach stops where the distance stops decreasing and is
//! reported as [`SpatialInverseError::Unreachable`] with that closest distance (from zero
//! pressure, after a continuation along the straight path from the start's pose has failed
//! too). A cold
//! answer is checked for a lower minimum (a target on a symmetry plane of the chambers
//! keeps an iteration from zero pressure on that plane).
//!
//! # Trajectories
//!
//! [`SpatialInverse::solve`] starts from the previous point's pressures and equilibrium (the
//! forward solver's warm start), so neighbouring targets get neighbouring pressures and the
//! arm stays on its branch; the first solve, or one after [`SpatialInverse::reset`], starts
//! from zero pressure (the criterion's minimum). A refused target changes nothing: the
//! solver is not copied before a solve (too much stack for a microcontroller); its state is
//! restored by solving the previous answer's pressures again.
//!
//! # Cost
//!
//! Trial and restoring solves skip the forward solver's stability check (no tangent at
//! their equilibrium): the restoring corrections use Broyden-updated rows. Each point an
//! iteration keeps gets one checked solve, so every SQP step, the stopping test and the
//! answer (its stability verdict, the next warm start) have the exact sensitivity. A
//! trajectory's first step from the previous answer adds the last point's second-order
//! term when the goal moves evenly.

use core::fmt;

use nalgebra::{RealField, Vector3};

use super::robot::{SpatialError, SpatialRobot};
use super::solver::{SpatialSolution, SpatialSolver, TipPressureJacobian, MAX_SPATIAL_PRESSURES};
use crate::scalar::c;

const P: usize = MAX_SPATIAL_PRESSURES;
/// Most equations of a linearised goal: three of position and two of pointing (six leaves
/// room for a full orientation).
const M: usize = 6;
/// Outer (forward solve) iterations before giving up.
const MAX_ITERATIONS: usize = 100;
/// The probe step of the check of a cold answer for a lower minimum, as a fraction of the
/// limits (the hanging arm's symmetric pair of minima lie 0.16–0.26 apart).
const SADDLE_PROBE: f64 = 0.25;
/// Null-space directions the check probes (each both ways).
const SADDLE_DIRECTIONS: usize = 2;
/// Steps of a continuation (that retries a goal a direct solve could not reach) at its
/// first step length; it may take four times as many.
const CONTINUATION_STEPS: usize = 4;
/// The shortest continuation step, as a fraction of the way.
const CONTINUATION_MIN_STEP: f64 = 1.0 / 64.0;
/// Dual Newton steps of one linearised problem (each piece's step is exact; this bounds
/// the line-search fallback).
const QP_ITERATIONS: usize = 40;

/// Why a spatial inverse was refused. One line each.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SpatialInverseError {
    /// The robot, a pressure or a forward solve was refused.
    Spatial(SpatialError),
    /// The limit slice does not have one value per chamber.
    WrongLimitCount {
        /// Values given.
        given: usize,
        /// Chambers of the robot.
        chambers: usize,
    },
    /// A pressure limit is not finite and positive (kPa).
    InvalidLimit {
        /// Chamber index over the whole robot (0-based).
        chamber: usize,
    },
    /// The target or the tolerance is not finite (m), or the tolerance is not positive.
    InvalidTarget,
    /// No pressures within the limits reach the target (and direction) from this branch.
    Unreachable {
        /// The tip-to-target distance at the closest pose reached, m.
        distance_m: f64,
        /// For a pointing solve, the angle between the tip tangent and the direction at
        /// that pose, rad (`None` for a position-only solve).
        angle_rad: Option<f64>,
    },
    /// The pointing direction is zero or not finite.
    InvalidDirection,
    /// The tangent at an equilibrium on the way is singular (no sensitivity).
    Singular,
}

impl fmt::Display for SpatialInverseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpatialInverseError::Spatial(e) => write!(f, "{e}"),
            SpatialInverseError::WrongLimitCount { given, chambers } => write!(
                f,
                "{given} pressure limits given; the robot has {chambers} chambers"
            ),
            SpatialInverseError::InvalidLimit { chamber } => write!(
                f,
                "chamber {chamber}: the pressure limit must be finite and > 0 kPa"
            ),
            SpatialInverseError::InvalidTarget => {
                write!(f, "the target must be finite (m) and the tolerance finite and > 0 m")
            }
            SpatialInverseError::Unreachable {
                distance_m,
                angle_rad: None,
            } => write!(
                f,
                "target out of reach within the pressure limits: closest tip distance {distance_m:.3e} m"
            ),
            SpatialInverseError::Unreachable {
                distance_m,
                angle_rad: Some(a),
            } => write!(
                f,
                "pose out of reach within the pressure limits: closest tip distance {distance_m:.3e} m, direction off by {:.3e} deg",
                a.to_degrees()
            ),
            SpatialInverseError::InvalidDirection => {
                write!(f, "the pointing direction must be finite and non-zero")
            }
            SpatialInverseError::Singular => {
                write!(f, "singular tangent on the way to the target")
            }
        }
    }
}

impl From<SpatialError> for SpatialInverseError {
    fn from(e: SpatialError) -> Self {
        SpatialInverseError::Spatial(e)
    }
}

/// The answer of a [`SpatialInverse`].
#[derive(Clone, Copy, Debug)]
pub struct SpatialInverseSolution<T: RealField + Copy> {
    pressures: [T; P],
    count: usize,
    /// The forward equilibrium at those pressures (tip, backbone, stability).
    pub equilibrium: SpatialSolution<T>,
    /// Tip-to-target distance, m.
    pub distance_m: T,
    /// For a pointing solve ([`SpatialInverse::solve_pointing`]), the angle between the tip
    /// tangent `d₃` and the direction, rad; `None` for a position-only solve.
    pub direction_error_rad: Option<T>,
    /// The criterion `Σ (pᵢ / p_max,i)²`.
    pub objective: T,
    /// Forward solves taken (outer iterations plus line-search trials).
    pub forward_solves: usize,
    /// Of those, the solves without the stability check (trial and restoring solves: no
    /// tangent at their equilibrium). The answer's own solve is always checked.
    pub unchecked_solves: usize,
}

impl<T: RealField + Copy> SpatialInverseSolution<T> {
    /// The pressures, kPa, one per chamber (robot order), each in `[0, p_max]`.
    pub fn pressures_kpa(&self) -> &[T] {
        &self.pressures[..self.count]
    }
}

/// What a solve aims at: the tip position and, for a pointing solve, the unit direction of
/// the tip tangent.
#[derive(Clone, Copy, Debug)]
struct Goal<T: RealField + Copy> {
    target: Vector3<T>,
    direction: Option<Vector3<T>>,
}

/// A linearised goal: the rows `A`, the residual `e`, the row count and the basis of the
/// direction rows.
type Linearised<T> = ([[T; P]; M], [T; M], usize, [Vector3<T>; 2]);

/// How far an equilibrium's tip is from a [`Goal`].
#[derive(Clone, Copy, Debug)]
struct Miss<T: RealField + Copy> {
    /// `target − tip`, m.
    position: Vector3<T>,
    /// The angle from the tip tangent to the direction, rad (0 without one).
    angle: T,
    /// The rotation vector (perpendicular to `d₃`) that turns `d₃` onto the direction.
    rotation: Vector3<T>,
    /// `√(|position|² + (2L angle)²)` with `L` the arm's length, m: one number for the
    /// merit and the tolerance.
    dist: T,
}

/// Position (and pointing) inverse and tracker of a spatial arm: see the module
/// documentation.
#[derive(Clone, Debug)]
pub struct SpatialInverse<T: RealField + Copy> {
    solver: SpatialSolver<T>,
    limit: [T; P],
    count: usize,
    /// The previous answer's pressures and equilibrium (the solver's state is at it).
    last: Option<([T; P], SpatialSolution<T>)>,
    tolerance_m: T,
    /// The arm's length, m.
    reach_m: T,
    /// Twice the arm's length, m: the lever that turns a direction error into metres (so
    /// the default tolerance, `0.1 √ε L`, holds the direction to `0.05 √ε` rad, 7.5·10⁻¹⁰
    /// in `f64`, as tight as the position relative to the length).
    lever_m: T,
    /// Quasi-Newton estimate of the Hessian of the Lagrangian in the scaled pressures
    /// (`2I` for the criterion alone), kept from point to point along a trajectory.
    hess: [[T; P]; P],
    /// The solver's `tip_pressure_jacobian` at its current state, once asked for (cleared
    /// by every solve): the stopping test's sensitivity is also the next point's start.
    sensitivity: Option<TipPressureJacobian<T>>,
    /// The previous answer's goal as `(target, 2L direction)`, m.
    goal_last: Option<[T; 6]>,
    /// The second-order term of the last warm point: its goal's step from the point before,
    /// and its answer less its first (linearised) step, in the scaled pressures.
    drift: Option<([T; 6], [T; P], bool)>,
    /// The first SQP step of the last run from a previous answer (before the drift).
    first_step: Option<[T; P]>,
}

impl<T: RealField + Copy> SpatialInverse<T> {
    /// An inverse for this robot with a pressure limit per chamber (kPa, finite, > 0). The
    /// tip tolerance defaults to `0.1 √ε` of the arm's length (5·10⁻¹⁰ m for the paper
    /// arm in `f64`).
    pub fn new(robot: SpatialRobot<T>, limits_kpa: &[T]) -> Result<Self, SpatialInverseError> {
        let count = robot.chamber_count();
        if limits_kpa.len() != count {
            return Err(SpatialInverseError::WrongLimitCount {
                given: limits_kpa.len(),
                chambers: count,
            });
        }
        let mut limit = [T::one(); P];
        for (j, &l) in limits_kpa.iter().enumerate() {
            if !(l.is_finite() && l > T::zero()) {
                return Err(SpatialInverseError::InvalidLimit { chamber: j });
            }
            limit[j] = l;
        }
        let reach_m = robot.length_m();
        let tolerance_m = reach_m * T::default_epsilon().sqrt() * c(1e-1);
        Ok(SpatialInverse {
            solver: SpatialSolver::new(robot),
            limit,
            count,
            last: None,
            tolerance_m,
            reach_m,
            lever_m: reach_m * c(2.0),
            hess: identity2(),
            sensitivity: None,
            goal_last: None,
            drift: None,
            first_step: None,
        })
    }

    /// The tip tolerance, m (finite, > 0). A pointing solve counts a direction error `α`
    /// as `2 L α` (`L` the arm's length) in it.
    pub fn with_tolerance(mut self, m: T) -> Result<Self, SpatialInverseError> {
        if !(m.is_finite() && m > T::zero()) {
            return Err(SpatialInverseError::InvalidTarget);
        }
        self.tolerance_m = m;
        Ok(self)
    }

    /// The pressure limits, kPa.
    pub fn limits_kpa(&self) -> &[T] {
        &self.limit[..self.count]
    }

    /// The forward solver (its robot, its last equilibrium's sensitivity).
    pub fn solver(&self) -> &SpatialSolver<T> {
        &self.solver
    }

    // ----- sjump (issue 14, a track's branch jumps): a read-only accessor, nothing else. -----
    /// The tip's sensitivity at the last answer, as kept for the next point's start (`None`
    /// before a solve, or when the next solve starts from zero pressure): the same as
    /// `solver().tip_pressure_jacobian()` right after a solve, without computing it again.
    pub fn answer_sensitivity(&self) -> Option<&TipPressureJacobian<T>> {
        self.last.as_ref().and(self.sensitivity.as_ref())
    }
    // ----- end sjump -----

    /// Forgets the previous point: the next solve starts from zero pressure, cold.
    pub fn reset(&mut self) {
        self.last = None;
        self.goal_last = None;
        self.drift = None;
        self.hess = identity2();
        self.reset_solver();
    }

    /// The criterion `Σ (pᵢ / p_max,i)²` of these pressures.
    pub fn objective(&self, pressures_kpa: &[T]) -> T {
        pressures_kpa
            .iter()
            .zip(&self.limit)
            .fold(T::zero(), |a, (p, l)| a + (*p / *l) * (*p / *l))
    }

    /// Pressures that put the tip at `target_m` (global frame, m) with the least criterion,
    /// from the previous point's pressures and equilibrium. On any error the previous point
    /// is kept (a refused target changes nothing).
    pub fn solve(
        &mut self,
        target_m: Vector3<T>,
    ) -> Result<SpatialInverseSolution<T>, SpatialInverseError> {
        if !target_m.iter().all(|x| x.is_finite()) {
            return Err(SpatialInverseError::InvalidTarget);
        }
        self.kept(Goal {
            target: target_m,
            direction: None,
        })
    }

    /// Pressures that put the tip at `target_m` (global frame, m) with its tangent `d₃` along
    /// `direction` (any finite non-zero vector; normalised) with the least criterion: five
    /// equations (the roll about the direction stays free), so a three-section,
    /// three-chamber arm has four pressures to spare. Same start, bounds and contract as
    /// [`solve`](Self::solve); an arm with fewer chambers may try, the pose may just be out
    /// of reach ([`SpatialInverseError::Unreachable`] with the closest distance and angle).
    pub fn solve_pointing(
        &mut self,
        target_m: Vector3<T>,
        direction: Vector3<T>,
    ) -> Result<SpatialInverseSolution<T>, SpatialInverseError> {
        if !target_m.iter().all(|x| x.is_finite()) {
            return Err(SpatialInverseError::InvalidTarget);
        }
        // Scaled by its largest entry first, so huge finite vectors normalise too.
        let big = direction.iter().fold(T::zero(), |m, x| m.max(x.abs()));
        if !(direction.iter().all(|x| x.is_finite()) && big > T::zero()) {
            return Err(SpatialInverseError::InvalidDirection);
        }
        let u = direction / big;
        self.kept(Goal {
            target: target_m,
            direction: Some(u / u.norm()),
        })
    }

    /// Runs a solve; keeps its answer as the next start, or restores the solver on error.
    fn kept(&mut self, goal: Goal<T>) -> Result<SpatialInverseSolution<T>, SpatialInverseError> {
        let (hess, last) = (self.hess, self.last);
        self.first_step = None;
        let mut result = self.run(&goal);
        let mut first = self.first_step.take();
        if let (Ok(sol), None) = (&result, last) {
            // From zero pressure a symmetric goal keeps the iteration on the symmetry: the
            // answer may be a saddle of the criterion on the goal's level set.
            result = Ok(self.second_order(&goal, *sol));
        }
        if let (Err(SpatialInverseError::Unreachable { .. }), Some(_)) = (&result, last) {
            // A tracked point missed: retry once from the same answer with the curvature and
            // the predictor started afresh. Both are carried from point to point, and over a
            // long run (a thousand laps of the pointing circle) they drift far enough to
            // stall a point the fresh iteration reaches.
            self.restore_state(hess, last);
            if self.last.is_some() {
                self.hess = identity2();
                self.drift = None;
                self.first_step = None;
                result = self.run(&goal);
                first = self.first_step.take();
                // Should it fail as well, the error below restores the old state, curvature
                // included.
            }
        }
        if let (Err(SpatialInverseError::Unreachable { .. }), None) = (&result, last) {
            // Continuation, from zero pressure only: the goal approached in steps from the
            // start's pose, each solve warm from the last (a far goal can stall where the
            // linearised goal has no solution in the box, from a start the path avoids). A
            // tracker's next point is close to its start, and should not jump branches.
            self.restore_state(hess, last);
            if let Some(sol) = self.continuation(&goal) {
                result = Ok(sol);
            }
        }
        match result {
            Ok(sol) => {
                // The solver is at the answer (its sensitivity starts the next solve), or, if
                // it could not be put back there, the next solve starts from zero pressure.
                self.last = self.sensitivity().map(|_| (sol.pressures, sol.equilibrium));
                let g = self.goal_vector(&goal);
                self.drift = match (first, self.goal_last, last) {
                    (Some(xl), Some(g0), Some(_)) => {
                        let mut step = [T::zero(); 6];
                        for (k, s) in step.iter_mut().enumerate() {
                            *s = g[k] - g0[k];
                        }
                        let mut off = [T::zero(); P];
                        for j in 0..self.count {
                            off[j] = sol.pressures[j] / self.limit[j] - xl[j];
                        }
                        // Smooth: the term changed little from the last point's (scaled to
                        // this step), so it can predict the next one.
                        let smooth = self.drift.is_some_and(|(step0, off0, _)| {
                            let (s2, s02) = (norm2(&step), norm2(&step0));
                            let scale = if s02 > T::zero() { s2 / s02 } else { T::zero() };
                            let (mut e2, mut o2) = (T::zero(), T::zero());
                            for j in 0..self.count {
                                let e = off[j] - off0[j] * scale;
                                e2 += e * e;
                                o2 += off[j] * off[j];
                            }
                            e2 <= o2 * c(0.25)
                        });
                        Some((step, off, smooth))
                    }
                    _ => None,
                };
                self.goal_last = Some(g);
                Ok(sol)
            }
            Err(e) => {
                self.restore_state(hess, last);
                Err(e)
            }
        }
    }

    /// Puts the inverse back at a previous point (`W` and the last answer) after a solve
    /// that failed. The solver is not copied before a solve (it is most of the inverse's
    /// size: 19 KB in `f32`, too much stack for a microcontroller); instead its state is
    /// restored by solving the previous answer's pressures again, warm from where the failed
    /// solve left it, or else cold, and checked to give the same tip within the tolerance.
    /// Should both miss (another branch), the next solve starts from zero pressure.
    fn restore_state(&mut self, hess: [[T; P]; P], last: Option<([T; P], SpatialSolution<T>)>) {
        self.hess = hess;
        self.last = last;
        let Some((p, eq)) = last else {
            self.reset_solver();
            return;
        };
        if self.put_solver_at(&p, &eq).is_none() {
            self.reset_solver();
            self.last = None;
        }
    }

    /// Solves `p` again (warm from wherever the solver is, else cold) and returns the
    /// equilibrium if its tip is `eq`'s within the tolerance (the same branch); `None`, with
    /// the solver in some other state, if neither is.
    fn put_solver_at(&mut self, p: &[T; P], eq: &SpatialSolution<T>) -> Option<SpatialSolution<T>> {
        let n = self.count;
        let tol = self.tolerance_m;
        let same = |s: &SpatialSolution<T>| (s.tip.position_m - eq.tip.position_m).norm() <= tol;
        match self.forward(&p[..n]) {
            Ok(s) if same(&s) => return Some(s),
            _ => {}
        }
        match self.forward_cold(&p[..n]) {
            Ok(s) if same(&s) => Some(s),
            _ => None,
        }
    }

    /// The check of a cold answer (the solver's state at it) for a lower minimum nearby:
    /// from zero pressure a goal on a symmetry plane of the chambers keeps the iteration on
    /// it, where the answer can be a saddle or a worse local minimum of the criterion on the
    /// goal's level set (0.180 against 0.153 on the hanging arm's 4 cm circle at 0°). The
    /// SQP restarts from probes a step of [`SADDLE_PROBE`] of the limits either way along
    /// the null space of the free chambers' rows (the level set's tangent), and the first
    /// lower answer is taken. The state is left at the answer returned.
    fn second_order(
        &mut self,
        goal: &Goal<T>,
        sol: SpatialInverseSolution<T>,
    ) -> SpatialInverseSolution<T> {
        let n = self.count;
        let zero = T::zero();
        let Some(jac) = self.sensitivity() else {
            return sol;
        };
        let miss = self.miss(goal, &sol.equilibrium);
        let (a, _, m) = self.linearise(goal, &miss, &sol.equilibrium, &jac);
        let band = T::default_epsilon().sqrt();
        let mut x = [zero; P];
        let mut free = [false; P];
        let mut nf = 0;
        for j in 0..n {
            x[j] = sol.pressures[j] / self.limit[j];
            if x[j] > band && x[j] < T::one() - band {
                free[j] = true;
                nf += 1;
            }
        }
        if nf <= m {
            return sol;
        }
        // Orthonormal rows of A_F first, then the free unit vectors less their projections:
        // what is left spans the null space.
        let mut q = [[zero; P]; P];
        let mut count = 0;
        let candidates = (0..m)
            .map(|r| (Some(r), 0))
            .chain((0..n).map(|j| (None, j)));
        for (row, j) in candidates {
            let mut v = [zero; P];
            match row {
                Some(r) => {
                    for k in 0..n {
                        if free[k] {
                            v[k] = a[r][k];
                        }
                    }
                }
                None if free[j] => v[j] = T::one(),
                None => continue,
            }
            let size0 = v.iter().fold(zero, |s, x| s + *x * *x).sqrt();
            for b in &q[..count] {
                let dot = (0..n).fold(zero, |s, k| s + v[k] * b[k]);
                for k in 0..n {
                    v[k] -= dot * b[k];
                }
            }
            let size = v.iter().fold(zero, |s, x| s + *x * *x).sqrt();
            if size > size0 * c(1e-6) && count < P {
                for k in 0..n {
                    v[k] /= size;
                }
                q[count] = v;
                count += 1;
            }
        }
        let f_star = sol.objective;
        let mut solves = sol.forward_solves;
        let mut unchecked = sol.unchecked_solves;
        let mut best = sol;
        let hess = self.hess;
        // At most [`SADDLE_DIRECTIONS`] directions, both ways; the first lower answer ends it.
        let dirs = m.min(count)..count.min(m + SADDLE_DIRECTIONS);
        'probes: for v in &q[dirs] {
            for sign in [T::one(), -T::one()] {
                let mut probe = [zero; P];
                for j in 0..n {
                    probe[j] = ((x[j] + v[j] * sign * c(SADDLE_PROBE))
                        .max(zero)
                        .min(T::one()))
                        * self.limit[j];
                }
                solves += 1;
                let Ok(eq) = self.forward(&probe[..n]) else {
                    continue;
                };
                // The SQP from the probe: a lower answer means the first was a saddle or a
                // worse local minimum.
                self.last = Some((probe, eq));
                self.hess = identity2();
                if let Ok(lower) = self.run(goal) {
                    solves += lower.forward_solves;
                    unchecked += lower.unchecked_solves;
                    if lower.objective < best.objective - (T::one() + f_star) * c(1e-9) {
                        best = lower;
                        break 'probes;
                    }
                }
            }
        }
        if best.objective >= sol.objective {
            best = sol;
            self.hess = hess;
        }
        // The probes moved the solver's state: back to the answer (the next solve starts
        // there; the caller checks that it did).
        solves += 1;
        match self.put_solver_at(&best.pressures, &best.equilibrium) {
            Some(eq) => best.equilibrium = eq,
            None => self.reset_solver(),
        }
        best.forward_solves = solves;
        best.unchecked_solves = unchecked;
        best
    }

    /// The goal reached along the straight path from the start's pose (position;
    /// direction normalised) in steps of at first a quarter of the way, halved after a step
    /// that fails (down to [`CONTINUATION_MIN_STEP`]) and grown by half after one that
    /// succeeds, each solved warm from the last; `None` if it stalls. Forward solves of all
    /// steps are counted.
    fn continuation(&mut self, goal: &Goal<T>) -> Option<SpatialInverseSolution<T>> {
        let n = self.count;
        let (mut solves, mut unchecked) = (0, 0);
        let start = match self.last {
            Some((_, eq)) => eq,
            None => {
                solves += 1;
                let eq = self.forward(&[T::zero(); P][..n]).ok()?;
                self.last = Some(([T::zero(); P], eq));
                eq
            }
        };
        let r0 = start.tip.position_m;
        let d0: Vector3<T> = start.tip.rotation.column(2).into_owned();
        let (mut t, mut dt) = (T::zero(), c::<T>(0.25));
        let mut trials = 0;
        while trials < 4 * CONTINUATION_STEPS {
            trials += 1;
            let next = (t + dt).min(T::one());
            let last_step = next >= T::one();
            let direction = goal.direction.map(|u| {
                let v = d0 + (u - d0) * next;
                let size = v.norm();
                // Through the opposite direction the path has no midpoint: go straight.
                if last_step || size <= c(1e-3) {
                    u
                } else {
                    v / size
                }
            });
            let step = Goal {
                target: if last_step {
                    goal.target
                } else {
                    r0 + (goal.target - r0) * next
                },
                direction,
            };
            let (hess, last) = (self.hess, self.last);
            match self.run(&step) {
                Ok(mut sol) => {
                    solves += sol.forward_solves;
                    unchecked += sol.unchecked_solves;
                    if last_step {
                        sol.forward_solves = solves;
                        sol.unchecked_solves = unchecked;
                        return Some(sol);
                    }
                    self.last = Some((sol.pressures, sol.equilibrium));
                    t = next;
                    dt *= c(1.5);
                }
                Err(_) => {
                    self.restore_state(hess, last);
                    dt *= c(0.5);
                    if dt < c(CONTINUATION_MIN_STEP) {
                        return None;
                    }
                }
            }
        }
        None
    }

    /// A goal as one vector, m: the target and `2L` times the direction (zero without one).
    fn goal_vector(&self, goal: &Goal<T>) -> [T; 6] {
        let u = goal.direction.unwrap_or_else(Vector3::zeros) * self.lever_m;
        let t = goal.target;
        [t.x, t.y, t.z, u.x, u.y, u.z]
    }

    /// The second-order predictor of a trajectory point: the first SQP step `x` from the
    /// previous answer is exact to first order in the goal's step; the last point's answer
    /// less its own first step is the second-order term (half the second derivative along
    /// the path times the step squared), which changes only to third order from point to
    /// point when the goal moves evenly. It is added, scaled by the squared ratio of the
    /// steps, when this step is within a quarter of the last one (an even path), and the
    /// result kept in the box; otherwise `x` is left as it is.
    fn predict(&self, goal: &Goal<T>, x: &mut [T; P]) {
        let (Some((step0, off, true)), Some(g0)) = (self.drift, self.goal_last) else {
            return;
        };
        let g = self.goal_vector(goal);
        let (mut s2, mut s02, mut e2) = (T::zero(), T::zero(), T::zero());
        for k in 0..6 {
            let s = g[k] - g0[k];
            s2 += s * s;
            s02 += step0[k] * step0[k];
            e2 += (s - step0[k]) * (s - step0[k]);
        }
        if !(s02 > T::zero() && e2 <= s02 * c(1.0 / 16.0)) {
            return;
        }
        let scale = s2 / s02;
        for j in 0..self.count {
            x[j] = (x[j] + off[j] * scale).max(T::zero()).min(T::one());
        }
    }

    /// The tip's miss of `goal` at `eq`.
    fn miss(&self, goal: &Goal<T>, eq: &SpatialSolution<T>) -> Miss<T> {
        let position = goal.target - eq.tip.position_m;
        let zero = T::zero();
        let (angle, rotation) = match goal.direction {
            None => (zero, Vector3::zeros()),
            Some(u) => {
                let d3: Vector3<T> = eq.tip.rotation.column(2).into_owned();
                let axis = d3.cross(&u);
                let (s, cs) = (axis.norm(), d3.dot(&u));
                let angle = s.atan2(cs);
                let rotation = if s > T::default_epsilon() * c(1e-3) {
                    axis * (angle / s)
                } else if cs >= zero {
                    Vector3::zeros()
                } else {
                    // Exactly opposite: any axis across d₃ turns it by π.
                    perpendicular(&d3) * angle
                };
                (angle, rotation)
            }
        };
        let lever = self.lever_m * angle;
        Miss {
            position,
            angle,
            rotation,
            dist: (position.norm_squared() + lever * lever).sqrt(),
        }
    }

    /// The linearised goal at `eq` in the scaled pressures: `A δx = e` with `A` the tip's
    /// rows (m per unit of `p/p_max`) and, for a pointing solve, two rows of `2L ∂θ/∂p`
    /// across `d₃` along `b₁, b₂` (the roll about it is free); returns `(A, e, rows)`.
    fn linearise(
        &self,
        goal: &Goal<T>,
        miss: &Miss<T>,
        eq: &SpatialSolution<T>,
        jac: &TipPressureJacobian<T>,
    ) -> ([[T; P]; M], [T; M], usize) {
        let (a, e, m, _) = self.linearise_in(goal, miss, eq, jac);
        (a, e, m)
    }

    /// [`linearise`](Self::linearise), also returning the basis `b₁, b₂` of the direction
    /// rows.
    fn linearise_in(
        &self,
        goal: &Goal<T>,
        miss: &Miss<T>,
        eq: &SpatialSolution<T>,
        jac: &TipPressureJacobian<T>,
    ) -> Linearised<T> {
        let n = self.count;
        let mut a = [[T::zero(); P]; M];
        let mut e = [T::zero(); M];
        for r in 0..3 {
            for j in 0..n {
                a[r][j] = jac.position_m_kpa[r][j] * self.limit[j];
            }
            e[r] = miss.position[r];
        }
        if goal.direction.is_none() {
            return (a, e, 3, [Vector3::zeros(); 2]);
        }
        let d3: Vector3<T> = eq.tip.rotation.column(2).into_owned();
        let size = miss.rotation.norm();
        let b1 = if size > T::zero() {
            miss.rotation / size
        } else {
            perpendicular(&d3)
        };
        let b2 = d3.cross(&b1);
        let l = self.lever_m;
        for (k, b) in [b1, b2].iter().enumerate() {
            for j in 0..n {
                let dt = Vector3::new(
                    jac.rotation_rad_kpa[0][j],
                    jac.rotation_rad_kpa[1][j],
                    jac.rotation_rad_kpa[2][j],
                );
                a[3 + k][j] = l * b.dot(&dt) * self.limit[j];
            }
            e[3 + k] = l * b.dot(&miss.rotation);
        }
        (a, e, 5, [b1, b2])
    }

    /// Damped BFGS update (Powell) of the Lagrangian's Hessian `W` (scaled pressures) from
    /// the step `x_p → x₁`: `y = ∇ₓL(x₁, ν) − ∇ₓL(x_p, ν)` with `∇ₓL = 2x − Aᵀν`, `ν = 2λ`
    /// the identity step's multiplier at `x₁`, and both gradients of the same functions: the
    /// tip position and, for pointing, `wₖ · d₃` with `wₖ = bₖ × d₃(x₁)` (whose gradient at
    /// `x₁` is the direction row `bₖ · ∂θ/∂p`). The multiplier-weighted curvature of the tip
    /// equations is what makes the SQP's null-space iteration quadratic rather than linear.
    #[allow(clippy::too_many_arguments)]
    fn update_curvature(
        &mut self,
        xp: &[T; P],
        jp: &TipPressureJacobian<T>,
        d3p: &Vector3<T>,
        x1: &[T; P],
        a1: &[[T; P]; M],
        m: usize,
        basis: &[Vector3<T>; 2],
        d3: &Vector3<T>,
        lam: &[T; M],
    ) {
        let n = self.count;
        let zero = T::zero();
        let mut st = [zero; P];
        let mut big = zero;
        for j in 0..n {
            st[j] = x1[j] - xp[j];
            big = big.max(st[j].abs());
        }
        if big <= T::default_epsilon().sqrt() * c(1e-2) {
            return;
        }
        let mut a0 = [[zero; P]; M];
        for r in 0..3 {
            for j in 0..n {
                a0[r][j] = jp.position_m_kpa[r][j] * self.limit[j];
            }
        }
        for k in 0..m.saturating_sub(3) {
            let wk = basis[k].cross(d3);
            let row = d3p.cross(&wk) * self.lever_m;
            for j in 0..n {
                a0[3 + k][j] = (row.x * jp.rotation_rad_kpa[0][j]
                    + row.y * jp.rotation_rad_kpa[1][j]
                    + row.z * jp.rotation_rad_kpa[2][j])
                    * self.limit[j];
            }
        }
        let two = c::<T>(2.0);
        let mut y = [zero; P];
        for j in 0..n {
            let mut v = two * st[j];
            for r in 0..m {
                v -= two * lam[r] * (a1[r][j] - a0[r][j]);
            }
            y[j] = v;
        }
        let w = &mut self.hess;
        let mut ws = [zero; P];
        for i in 0..n {
            for j in 0..n {
                ws[i] += w[i][j] * st[j];
            }
        }
        let sws = (0..n).fold(zero, |a, i| a + st[i] * ws[i]);
        let mut sy = (0..n).fold(zero, |a, i| a + st[i] * y[i]);
        if !(sws.is_finite() && sy.is_finite()) || sws <= zero {
            return;
        }
        // Powell's damping keeps W positive definite: y is pulled towards W s when the
        // curvature along s is small or negative.
        if sy < c::<T>(0.2) * sws {
            let th = c::<T>(0.8) * sws / (sws - sy);
            for i in 0..n {
                y[i] = th * y[i] + (T::one() - th) * ws[i];
            }
            sy = (0..n).fold(zero, |a, i| a + st[i] * y[i]);
        }
        if !sy.is_finite() || sy <= zero {
            return;
        }
        for i in 0..n {
            for j in 0..n {
                w[i][j] += y[i] * y[j] / sy - ws[i] * ws[j] / sws;
            }
        }
    }

    fn run(&mut self, goal: &Goal<T>) -> Result<SpatialInverseSolution<T>, SpatialInverseError> {
        let n = self.count;
        let tol = self.tolerance_m;
        let step_tol = T::default_epsilon().sqrt() * c(1e-1);
        let reg = {
            let l = self.reach_m;
            l * l * T::default_epsilon() * c(10.0)
        };
        let lim = self.limit;
        let scaled = |p: &[T; P]| {
            let mut x = [T::zero(); P];
            for j in 0..n {
                x[j] = p[j] / lim[j];
            }
            x
        };
        let sq = |x: &[T; P]| x[..n].iter().fold(T::zero(), |a, v| a + *v * *v);
        // From the previous answer (the solver's state is still its equilibrium: no solve),
        // or from zero pressure.
        let (mut p, mut eq, mut solves) = match self.last {
            Some((p, eq)) => (p, eq, 0),
            None => ([T::zero(); P], self.forward(&[T::zero(); P][..n])?, 1),
        };
        // Trial and restoring solves skip the stability check (no tangent at their
        // equilibrium, about half a warm solve); `exact` says whether the solver's state is a
        // checked solve at `p`, whose factorised tangent gives the exact sensitivity.
        let mut exact = true;
        let mut unchecked = 0;
        let mut from_last = self.last.is_some();
        let mut dist = self.miss(goal, &eq).dist;
        // The previous iterate's scaled pressures, sensitivity and tangent (for `W`).
        let mut prev: Option<([T; P], TipPressureJacobian<T>, Vector3<T>)> = None;
        // Penalty of the exact merit `|x|² + μ |target − tip|`: 1.5 times the multiplier's
        // size (of `|x|²`, so `2|λ|`) at each step, so the SQP step descends it. Set afresh
        // each step: one far, out-of-reach linearisation (huge `λ`) would otherwise leave a
        // merit that only sees the distance (the Maratos effect near the solution).
        for _ in 0..MAX_ITERATIONS {
            if !exact {
                // The tangent at `p`: the same pressures again, checked (the solver stays at
                // its equilibrium and only adds the tangent pass).
                eq = self.forward(&p[..n])?;
                solves += 1;
                exact = true;
            }
            let jac = self.sensitivity().ok_or(SpatialInverseError::Singular)?;
            let x0 = scaled(&p);
            let miss = self.miss(goal, &eq);
            let (a, e, m, basis) = self.linearise_in(goal, &miss, &eq, &jac);
            // d = e + A x₀: the linearised goal `A x = d`.
            let mut d = e;
            for r in 0..m {
                for j in 0..n {
                    d[r] += a[r][j] * x0[j];
                }
            }
            // The step without curvature: its active set and multiplier.
            let (xi, lam) = box_min_norm(&a, &d, m, &[T::zero(); P], n, reg);
            let d3: Vector3<T> = eq.tip.rotation.column(2).into_owned();
            if let Some((xp, jp, d3p)) = prev.take() {
                self.update_curvature(&xp, &jp, &d3p, &x0, &a, m, &basis, &d3, &lam);
            }
            // The step with it, on that active set (the identity step if it fails).
            let mut x = curved_step(&self.hess, &a, &d, m, &x0, &xi, n, reg).unwrap_or(xi);
            if from_last {
                // The first step from the previous answer: the trajectory's predictor.
                from_last = false;
                self.first_step = Some(x);
                self.predict(goal, &mut x);
            }
            let (mut smax, mut smax_i) = (T::zero(), T::zero());
            for j in 0..n {
                smax = smax.max((x[j] - x0[j]).abs());
                smax_i = smax_i.max((xi[j] - x0[j]).abs());
            }
            // Converged (first-order measures, from the identity step): no step, or on the
            // target with at most `√ε / 100` (1.5·10⁻¹⁰ in `f64`) of the criterion left to
            // gain on the linearised goal, i.e. pressures within ~10⁻⁵ of their limits of
            // the optimum; a regulator resolves far less.
            let pred0 = (sq(&x0) - sq(&xi)).max(T::zero());
            // The step with curvature is the Newton step to the optimum: when it is below
            // `step_tol` too, the iterate is converged (the identity step's measure sees the
            // Lagrangian's curvature across the level set as an error it is not).
            if smax_i <= step_tol
                || (dist <= tol && smax <= step_tol)
                || (dist <= tol
                    && pred0 <= T::default_epsilon().sqrt() * c(1e-2) * (T::one() + sq(&x0)))
            {
                if dist <= tol {
                    return Ok(self.polish(goal, p, eq, (solves, unchecked)));
                }
                return Err(self.unreachable(goal, &eq));
            }
            let lam_norm = lam[..m].iter().fold(T::zero(), |s, v| s + *v * *v).sqrt();
            let mu = lam_norm * c(3.0);
            let f0 = sq(&x0);
            let merit0 = f0 + mu * dist;
            // Directional derivative of the merit along the step: ∇f·δ − μ |e|.
            let mut slope = -mu * dist;
            for j in 0..n {
                slope += c::<T>(2.0) * x0[j] * (x[j] - x0[j]);
            }
            let slope = slope.min(T::zero());
            // The criterion's predicted decrease and the restoration radius.
            let pred = (f0 - sq(&x)).max(T::zero());
            let near = self.reach_m * c(1e-2);
            // Damped: at most a quarter of each limit per step, so the path stays on its
            // branch (a tracker's neighbouring point must not jump to another minimum).
            let mut alpha = T::one().min(c::<T>(0.25) / smax);
            let mut accepted = false;
            let mut k = 0;
            while k < 24 {
                k += 1;
                let mut xt = [T::zero(); P];
                for j in 0..n {
                    xt[j] = x0[j] + (x[j] - x0[j]) * alpha;
                }
                let mut trial = [T::zero(); P];
                for j in 0..n {
                    trial[j] = (xt[j] * lim[j]).max(T::zero()).min(lim[j]);
                }
                solves += 1;
                unchecked += 1;
                let Ok(next) = self.unchecked_solve(&trial) else {
                    alpha *= c(0.5);
                    continue;
                };
                exact = false;
                let mut cand = (trial, next, self.miss(goal, &next).dist);
                // Near the target, restore the trial onto it first (feasible SQP): then the
                // criterion alone decides, with no Maratos effect from the tip's curvature.
                // Its Newton corrections use `p`'s sensitivity, updated by Broyden's rule
                // along the trial step and each correction (no tangent per correction).
                if dist <= near {
                    let mut chord = jac;
                    self.secant(&mut chord, &p, &eq, &cand.0, &cand.1);
                    self.restore(goal, &mut cand, (&mut solves, &mut unchecked), reg, chord);
                }
                let fc = sq(&scaled(&cand.0));
                // Once on the target, only a lower criterion on the target counts (the merit's
                // `μ |e|` would let the criterion wander within `μ · tol`).
                let ok = if dist <= tol {
                    cand.2 <= tol && fc < f0 - pred * alpha * c(1e-4)
                } else {
                    fc + mu * cand.2 <= merit0 + slope * alpha * c(1e-4)
                        || (cand.2 <= tol && fc < f0 - pred * alpha * c(1e-4))
                };
                if ok {
                    let start = (p, eq);
                    (p, eq, dist) = cand;
                    accepted = true;
                    prev = Some((x0, jac, d3));
                    if dist > tol && dist <= near {
                        let mut chord = jac;
                        self.secant(&mut chord, &start.0, &start.1, &p, &eq);
                        let mut cand = (p, eq, dist);
                        self.restore(goal, &mut cand, (&mut solves, &mut unchecked), reg, chord);
                        (p, eq, dist) = cand;
                    }
                    break;
                }
                alpha *= c(0.5);
            }
            if !accepted {
                // Restore the equilibrium at `p` (the trials moved the solver's state).
                eq = self.forward(&p[..n])?;
                solves += 1;
                if dist <= tol {
                    return Ok(self.polish(goal, p, eq, (solves, unchecked)));
                }
                return Err(self.unreachable(goal, &eq));
            }
        }
        if !exact {
            eq = self.forward(&p[..n])?;
            solves += 1;
        }
        if dist <= tol {
            return Ok(self.polish(goal, p, eq, (solves, unchecked)));
        }
        Err(self.unreachable(goal, &eq))
    }

    /// Newton corrections with the least change (`min |Δx|` subject to the linearised goal,
    /// in the box) that put the tip of `cand` (pressures, equilibrium, distance) on the
    /// goal; each must halve the distance. The rows are `jac`, a sensitivity near `cand`
    /// updated by Broyden's rule after each correction ([`secant`](Self::secant)), and the
    /// forward solves skip the stability check: the restoration is Newton's method on the
    /// tip equations only, which converges with approximate rows, and the caller takes the
    /// tangent once at the point it keeps. Counts `(all, unchecked)` solves. Leaves the
    /// solver at `cand`.
    fn restore(
        &mut self,
        goal: &Goal<T>,
        cand: &mut ([T; P], SpatialSolution<T>, T),
        solves: (&mut usize, &mut usize),
        reg: T,
        mut jac: TipPressureJacobian<T>,
    ) {
        let n = self.count;
        let lim = self.limit;
        let (solves, unchecked) = solves;
        let mut moved = false;
        let mut exact = false;
        for _ in 0..10 {
            if cand.2 <= self.tolerance_m {
                return;
            }
            let mut xc = [T::zero(); P];
            for j in 0..n {
                xc[j] = cand.0[j] / lim[j];
            }
            let miss = self.miss(goal, &cand.1);
            let (a, mut d, m) = self.linearise(goal, &miss, &cand.1, &jac);
            for r in 0..m {
                for j in 0..n {
                    d[r] += a[r][j] * xc[j];
                }
            }
            let (xs, _) = box_min_norm(&a, &d, m, &xc, n, reg);
            let mut q = [T::zero(); P];
            for j in 0..n {
                q[j] = (xs[j] * lim[j]).max(T::zero()).min(lim[j]);
            }
            *solves += 1;
            *unchecked += 1;
            moved = true;
            let halved = match self.unchecked_solve(&q) {
                Ok(next) => {
                    let d1 = self.miss(goal, &next).dist;
                    let ok = d1 < cand.2 * c(0.5);
                    if ok {
                        self.secant(&mut jac, &cand.0, &cand.1, &q, &next);
                        *cand = (q, next, d1);
                        moved = false;
                    }
                    ok
                }
                _ => false,
            };
            if !halved {
                if exact {
                    break;
                }
                // The updated rows were not good enough: once, the exact sensitivity at the
                // candidate (a checked solve there), as every correction had before.
                *solves += 1;
                moved = false;
                let Ok(next) = self.forward(&cand.0[..n]) else {
                    break;
                };
                cand.1 = next;
                let Some(j) = self.sensitivity() else {
                    break;
                };
                jac = j;
                exact = true;
            }
        }
        if moved {
            // The solver's state must be the candidate's (the caller takes its tangent).
            *solves += 1;
            *unchecked += 1;
            if let Ok(next) = self.unchecked_solve(&cand.0) {
                cand.1 = next;
            }
        }
    }

    /// Broyden's ("good") update of the sensitivity `jac` by the secant from `(p0, e0)` to
    /// `(p1, e1)` (pressures and their equilibria): the least change, in the scaled
    /// pressures, that maps the step to the tip's change in position and rotation (the
    /// rotation vector of `R₁ R₀ᵀ`). Along the trial step it takes up most of the curvature
    /// the restoring corrections meet.
    fn secant(
        &self,
        jac: &mut TipPressureJacobian<T>,
        p0: &[T; P],
        e0: &SpatialSolution<T>,
        p1: &[T; P],
        e1: &SpatialSolution<T>,
    ) {
        let n = self.count;
        let zero = T::zero();
        let mut s = [zero; P];
        let mut ss = zero;
        for j in 0..n {
            s[j] = (p1[j] - p0[j]) / self.limit[j];
            ss += s[j] * s[j];
        }
        if !(ss.is_finite() && ss > zero) {
            return;
        }
        let dr = e1.tip.position_m - e0.tip.position_m;
        let rel = e1.tip.rotation * e0.tip.rotation.transpose();
        let v = Vector3::new(
            rel[(2, 1)] - rel[(1, 2)],
            rel[(0, 2)] - rel[(2, 0)],
            rel[(1, 0)] - rel[(0, 1)],
        ) * c::<T>(0.5);
        let sn = v.norm();
        let cs = (rel.trace() - T::one()) * c::<T>(0.5);
        let dt = if sn > zero {
            v * (sn.atan2(cs) / sn)
        } else {
            v
        };
        let mut out = *jac;
        for a in 0..3 {
            let (mut jr, mut jt) = (zero, zero);
            for j in 0..n {
                jr += jac.position_m_kpa[a][j] * (p1[j] - p0[j]);
                jt += jac.rotation_rad_kpa[a][j] * (p1[j] - p0[j]);
            }
            let (er, et) = ((dr[a] - jr) / ss, (dt[a] - jt) / ss);
            for j in 0..n {
                let w = s[j] / self.limit[j];
                out.position_m_kpa[a][j] += er * w;
                out.rotation_rad_kpa[a][j] += et * w;
            }
        }
        let finite = (0..3).all(|a| {
            (0..n).all(|j| {
                out.position_m_kpa[a][j].is_finite() && out.rotation_rad_kpa[a][j].is_finite()
            })
        });
        if finite {
            *jac = out;
        }
    }

    /// The solver's [`SpatialSolver::tip_pressure_jacobian`] at its current state, computed
    /// once per state.
    fn sensitivity(&mut self) -> Option<TipPressureJacobian<T>> {
        if self.sensitivity.is_none() {
            self.sensitivity = self.solver.tip_pressure_jacobian();
        }
        self.sensitivity
    }

    /// A forward solve (checked, warm): it moves the solver's state.
    fn forward(&mut self, p: &[T]) -> Result<SpatialSolution<T>, SpatialError> {
        self.sensitivity = None;
        self.solver.solve(p)
    }

    /// A cold forward solve.
    fn forward_cold(&mut self, p: &[T]) -> Result<SpatialSolution<T>, SpatialError> {
        self.sensitivity = None;
        self.solver.solve_cold(p)
    }

    /// Forgets the solver's state.
    fn reset_solver(&mut self) {
        self.sensitivity = None;
        self.solver.reset();
    }

    /// A forward solve without the stability check (trial and restoring solves): the
    /// solver's check is on again afterwards, so every other solve, and the answer's, is
    /// checked.
    fn unchecked_solve(&mut self, p: &[T; P]) -> Result<SpatialSolution<T>, SpatialError> {
        self.solver.set_check_stability(false);
        let out = self.forward(&p[..self.count]);
        self.solver.set_check_stability(true);
        out
    }

    /// The answer, with pressures within rounding of a bound (`√ε / 10` of the limit) put
    /// on it exactly when the tip stays within the tolerance: the damped iterates approach
    /// active bounds without landing on them.
    fn polish(
        &mut self,
        goal: &Goal<T>,
        p: [T; P],
        eq: SpatialSolution<T>,
        (solves, unchecked): (usize, usize),
    ) -> SpatialInverseSolution<T> {
        let n = self.count;
        let band = T::default_epsilon().sqrt() * c(1e-1);
        let mut snapped = p;
        for j in 0..n {
            if snapped[j] <= self.limit[j] * band {
                snapped[j] = T::zero();
            } else if snapped[j] >= self.limit[j] * (T::one() - band) {
                snapped[j] = self.limit[j];
            }
        }
        if snapped[..n] != p[..n] {
            if let Ok(next) = self.forward(&snapped[..n]) {
                if self.miss(goal, &next).dist <= self.tolerance_m {
                    return self.answer(goal, snapped, next, (solves + 1, unchecked));
                }
            }
            // Keep the solver's state at the answer (the next solve warm-starts there).
            if let Ok(back) = self.forward(&p[..n]) {
                return self.answer(goal, p, back, (solves + 2, unchecked));
            }
        }
        self.answer(goal, p, eq, (solves, unchecked))
    }

    fn unreachable(&self, goal: &Goal<T>, eq: &SpatialSolution<T>) -> SpatialInverseError {
        let miss = self.miss(goal, eq);
        SpatialInverseError::Unreachable {
            distance_m: miss.position.norm().to_subset().unwrap_or(f64::NAN),
            angle_rad: goal
                .direction
                .map(|_| miss.angle.to_subset().unwrap_or(f64::NAN)),
        }
    }

    fn answer(
        &self,
        goal: &Goal<T>,
        p: [T; P],
        eq: SpatialSolution<T>,
        (solves, unchecked): (usize, usize),
    ) -> SpatialInverseSolution<T> {
        let miss = self.miss(goal, &eq);
        SpatialInverseSolution {
            pressures: p,
            count: self.count,
            equilibrium: eq,
            distance_m: miss.position.norm(),
            direction_error_rad: goal.direction.map(|_| miss.angle),
            objective: self.objective(&p[..self.count]),
            forward_solves: solves,
            unchecked_solves: unchecked,
        }
    }
}

/// `|v|²`.
fn norm2<T: RealField + Copy, const K: usize>(v: &[T; K]) -> T {
    v.iter().fold(T::zero(), |a, x| a + *x * *x)
}

/// `2I`: the criterion's Hessian in the scaled pressures.
fn identity2<T: RealField + Copy>() -> [[T; P]; P] {
    let mut w = [[T::zero(); P]; P];
    for (i, row) in w.iter_mut().enumerate() {
        row[i] = c(2.0);
    }
    w
}

/// The SQP step with curvature: the least `2x₀ᵀδ + ½ δᵀWδ` subject to `A (x₀ + δ) = d`,
/// with the chambers that the identity step `x_b` puts on a bound held there and the
/// others free (the KKT system of the free set through its Schur complement
/// `A_F W_FF⁻¹ A_Fᵀ`, `m × m`). A free chamber that leaves the box is held on the bound it
/// crosses and the system solved again. `None` with fewer free chambers than equations or
/// a singular system.
#[allow(clippy::too_many_arguments)]
fn curved_step<T: RealField + Copy>(
    w: &[[T; P]; P],
    a: &[[T; P]; M],
    d: &[T; M],
    m: usize,
    x0: &[T; P],
    xb: &[T; P],
    n: usize,
    reg: T,
) -> Option<[T; P]> {
    let zero = T::zero();
    let one = T::one();
    let mut held = [false; P];
    let mut x = *x0;
    for j in 0..n {
        if xb[j] <= zero || xb[j] >= one {
            held[j] = true;
            x[j] = xb[j].max(zero).min(one);
        }
    }
    for _ in 0..=n {
        let mut f = [0usize; P];
        let mut nf = 0;
        for j in 0..n {
            if !held[j] {
                f[nf] = j;
                nf += 1;
            }
        }
        if nf < m {
            return None;
        }
        // Free chambers start at x₀: residual r = d − A x and gradient g_F = 2x₀ + W_FB δ_B.
        let mut xs = x;
        for &j in &f[..nf] {
            xs[j] = x0[j];
        }
        let mut r = *d;
        for (rr, row) in r.iter_mut().zip(a).take(m) {
            for j in 0..n {
                *rr -= row[j] * xs[j];
            }
        }
        let mut wff = [[zero; P]; P];
        let mut g = [zero; P];
        for (u, &i) in f[..nf].iter().enumerate() {
            for (v, &j) in f[..nf].iter().enumerate() {
                wff[u][v] = w[i][j];
            }
            let mut gi = c::<T>(2.0) * x0[i];
            for j in 0..n {
                if held[j] {
                    gi += w[i][j] * (xs[j] - x0[j]);
                }
            }
            g[u] = gi;
        }
        let l = cholesky(&wff, nf)?;
        let z = cholesky_solve(&l, &g, nf)?;
        let mut yc = [[zero; P]; M];
        for r_ in 0..m {
            let mut col = [zero; P];
            for (u, &j) in f[..nf].iter().enumerate() {
                col[u] = a[r_][j];
            }
            yc[r_] = cholesky_solve(&l, &col, nf)?;
        }
        let mut s = [[zero; M]; M];
        let mut rhs = [zero; M];
        for r1 in 0..m {
            s[r1][r1] = reg;
            rhs[r1] = r[r1];
            for (u, &j) in f[..nf].iter().enumerate() {
                rhs[r1] += a[r1][j] * z[u];
                for r2 in 0..m {
                    s[r1][r2] += a[r1][j] * yc[r2][u];
                }
            }
        }
        let nu = solve_spd(&s, &rhs, m)?;
        let mut out = false;
        for (u, &j) in f[..nf].iter().enumerate() {
            let mut dj = -z[u];
            for r_ in 0..m {
                dj += yc[r_][u] * nu[r_];
            }
            let v = x0[j] + dj;
            if !v.is_finite() {
                return None;
            }
            if v < zero || v > one {
                held[j] = true;
                x[j] = v.max(zero).min(one);
                out = true;
            } else {
                xs[j] = v;
            }
        }
        if !out {
            return Some(xs);
        }
    }
    None
}

/// A unit vector across `v` (a unit vector): `v` crossed with the axis it is least along.
fn perpendicular<T: RealField + Copy>(v: &Vector3<T>) -> Vector3<T> {
    let (ax, ay, az) = (v.x.abs(), v.y.abs(), v.z.abs());
    let e = if ax <= ay && ax <= az {
        Vector3::x()
    } else if ay <= az {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let w = v.cross(&e);
    w / w.norm()
}

/// The least `|x − x_c|²` with `A x = d` and `0 ≤ x ≤ 1` (`A` its first `m ≤` [`M`] rows,
/// `n ≤` [`P`] columns) and its multiplier `λ`, through the dual: `x = clamp(x_c + Aᵀλ, 0,
/// 1)` where `λ` minimises the convex, piecewise quadratic
/// `φ(λ) = Σ ψ((x_c + Aᵀλ)ᵢ) − dᵀλ + ½ ε |λ|²` (`ψ' = clamp`) — `m` unknowns however many
/// chambers. Newton's method on the pieces with an exact line search (`φ'` along a line is
/// piecewise linear: its root is found between the sorted breakpoints), so a step that stays
/// in its piece is the exact minimiser. When `A x = d` has no solution in the box, `ε` makes
/// the answer the box point nearest to it in `|A x − d|` (to `O(ε)`).
fn box_min_norm<T: RealField + Copy>(
    a: &[[T; P]; M],
    d: &[T; M],
    m: usize,
    xc: &[T; P],
    n: usize,
    reg: T,
) -> ([T; P], [T; M]) {
    let zero = T::zero();
    let one = T::one();
    let clamp = |z: T| z.max(zero).min(one);
    let z_of = |lam: &[T; M]| {
        let mut z = [zero; P];
        for (j, zj) in z.iter_mut().enumerate().take(n) {
            let mut v = xc[j];
            for r in 0..m {
                v += a[r][j] * lam[r];
            }
            *zj = v;
        }
        z
    };
    let free_of = |z: &[T; P]| {
        let mut f = 0u32;
        for (j, zj) in z.iter().enumerate().take(n) {
            // Closed: at a kink either side's curvature is a valid generalised Hessian, and
            // counting the chamber keeps the Newton matrix from collapsing to `ε I`.
            if *zj >= zero && *zj <= one {
                f |= 1 << j;
            }
        }
        f
    };
    // Start from the unbounded answer, `λ = (A Aᵀ + ε I)⁻¹ (d − A x_c)`: the solution
    // whenever no bound is active.
    let mut h = [[zero; M]; M];
    for (r, row) in h.iter_mut().enumerate().take(m) {
        row[r] = reg;
        for (s, v) in row.iter_mut().enumerate().take(m) {
            for j in 0..n {
                *v += a[r][j] * a[s][j];
            }
        }
    }
    let mut dc = *d;
    for (r, v) in dc.iter_mut().enumerate().take(m) {
        for j in 0..n {
            *v -= a[r][j] * xc[j];
        }
    }
    let mut lam = solve_spd(&h, &dc, m).unwrap_or([zero; M]);
    let mut z = z_of(&lam);
    for _ in 0..QP_ITERATIONS {
        let free = free_of(&z);
        // Gradient A clamp(z) − d + ε λ and Hessian A_F A_Fᵀ + ε I of the current piece.
        let mut g = [zero; M];
        let mut h = [[zero; M]; M];
        for r in 0..m {
            g[r] = reg * lam[r] - d[r];
            h[r][r] = reg;
        }
        for j in 0..n {
            let x = clamp(z[j]);
            for r in 0..m {
                g[r] += a[r][j] * x;
            }
            if free & (1 << j) != 0 {
                for r in 0..m {
                    for s in 0..m {
                        h[r][s] += a[r][j] * a[s][j];
                    }
                }
            }
        }
        let Some(s) = solve_spd(&h, &g, m) else { break };
        // Along λ(t) = λ − t s: z_j(t) = z_j − t w_j and −φ'(t) = D(t), nonincreasing.
        let mut w = [zero; P];
        for (j, wj) in w.iter_mut().enumerate().take(n) {
            let mut v = zero;
            for r in 0..m {
                v += a[r][j] * s[r];
            }
            *wj = v;
        }
        let (mut sd, mut sl, mut ss) = (zero, zero, zero);
        for r in 0..m {
            sd += s[r] * d[r];
            sl += s[r] * lam[r];
            ss += s[r] * s[r];
        }
        let dd = |t: T| {
            let mut acc = reg * (sl - t * ss) - sd;
            for j in 0..n {
                acc += w[j] * clamp(z[j] - t * w[j]);
            }
            acc
        };
        let d0 = dd(zero);
        if !d0.is_finite() || d0 <= zero {
            break;
        }
        // Breakpoints t > 0 where a chamber meets a bound, sorted.
        let mut bp = [zero; 2 * P];
        let mut nb = 0;
        for j in 0..n {
            if w[j] != zero {
                for bound in [zero, one] {
                    let t = (z[j] - bound) / w[j];
                    if t > zero && t.is_finite() {
                        bp[nb] = t;
                        nb += 1;
                    }
                }
            }
        }
        for i in 1..nb {
            let mut k = i;
            while k > 0 && bp[k - 1] > bp[k] {
                bp.swap(k - 1, k);
                k -= 1;
            }
        }
        let (mut t0, mut d_prev) = (zero, d0);
        let mut t = None;
        for &tk in &bp[..nb] {
            let dk = dd(tk);
            if dk <= zero {
                t = Some(t0 + (tk - t0) * d_prev / (d_prev - dk));
                break;
            }
            (t0, d_prev) = (tk, dk);
        }
        let t = match t {
            Some(t) => t,
            None => {
                // Past the last breakpoint D is linear: its slope from one more point.
                let t1 = t0 + one;
                let slope = d_prev - dd(t1);
                if !slope.is_finite() || slope <= zero {
                    break;
                }
                t0 + d_prev / slope
            }
        };
        if !t.is_finite() {
            break;
        }
        let old = lam;
        for r in 0..m {
            lam[r] -= s[r] * t;
        }
        z = z_of(&lam);
        // A full step that keeps the free set is the exact minimiser of this piece, hence of
        // the convex dual; a step that no longer moves λ ends the iteration too.
        let moved = (0..m).fold(zero, |mv, r| mv.max((lam[r] - old[r]).abs()));
        let size = (0..m).fold(zero, |mv, r| mv.max(lam[r].abs()));
        if (free_of(&z) == free && (t - one).abs() <= c(1e-9))
            || moved <= size * T::default_epsilon()
        {
            break;
        }
    }
    let mut x = [zero; P];
    for j in 0..n {
        x[j] = clamp(z[j]);
    }
    (x, lam)
}

/// The Cholesky factor of the leading `m × m` block of a symmetric positive definite `H`;
/// `None` if it is not.
fn cholesky<T: RealField + Copy, const K: usize>(h: &[[T; K]; K], m: usize) -> Option<[[T; K]; K]> {
    let mut l = [[T::zero(); K]; K];
    for i in 0..m {
        for j in 0..=i {
            let mut s = h[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if !s.is_finite() || s <= T::zero() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// `H⁻¹ g` from the factor `L` of [`cholesky`].
fn cholesky_solve<T: RealField + Copy, const K: usize>(
    l: &[[T; K]; K],
    g: &[T; K],
    m: usize,
) -> Option<[T; K]> {
    let mut y = [T::zero(); K];
    for i in 0..m {
        let mut s = g[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    for i in (0..m).rev() {
        let mut s = y[i];
        for k in i + 1..m {
            s -= l[k][i] * y[k];
        }
        y[i] = s / l[i][i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// `H⁻¹ g` for the leading `m × m` block of a symmetric positive definite `H`; `None` if
/// it is not.
fn solve_spd<T: RealField + Copy, const K: usize>(
    h: &[[T; K]; K],
    g: &[T; K],
    m: usize,
) -> Option<[T; K]> {
    cholesky(h, m).and_then(|l| cholesky_solve(&l, g, m))
}
