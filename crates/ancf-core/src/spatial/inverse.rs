//! The spatial inverse: chamber pressures that put the tip at a 3-D point.
//!
//! Two three-chamber sections give six pressures for three tip equations, so the inverse is
//! redundant. The criterion that picks one answer: the least `Σ (pᵢ / p_max,i)²` among the
//! pressures with `0 ≤ pᵢ ≤ p_max,i` (one regulator per chamber, each with its limit) that
//! put the tip on the target. It is smooth (Newton-friendly), uses opposing chambers as
//! little as possible (no co-contraction), and spreads the load over the chambers in
//! proportion to their limits.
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
//! quadratic dual in three unknowns, minimised by Newton's method on the pieces (a full step
//! that keeps the set of free chambers is exact, so it ends in finitely many steps; a
//! backtracking line search makes it global). A Tikhonov term `ε |λ|²` (ε at rounding level)
//! keeps the dual solvable when the linearised target is out of reach: the step then goes
//! to the nearest reachable point. The step is damped (at most half of each limit) and
//! backtracked on the tip distance, so it stays on the branch of the start. At the fixed
//! point the tip is on the target and the pressures satisfy the KKT conditions of the
//! criterion. A target the arm cannot reach stops where the distance stops decreasing and is
//! reported as [`SpatialInverseError::Unreachable`] with that closest distance.
//!
//! # Trajectories
//!
//! [`SpatialInverse::solve`] starts from the previous point's pressures and equilibrium (the
//! forward solver's warm start), so neighbouring targets get neighbouring pressures and the
//! arm stays on its branch; the first solve, or one after [`SpatialInverse::reset`], starts
//! from zero pressure (the criterion's minimum). A refused target changes nothing.

use core::fmt;

use nalgebra::{RealField, Vector3};

use super::robot::{SpatialError, SpatialRobot};
use super::solver::{SpatialSolution, SpatialSolver, MAX_SPATIAL_PRESSURES};
use crate::scalar::c;

const P: usize = MAX_SPATIAL_PRESSURES;
/// Outer (forward solve) iterations before giving up.
const MAX_ITERATIONS: usize = 60;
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
    /// No pressures within the limits reach the target from this branch.
    Unreachable {
        /// The closest tip-to-target distance reached, m.
        distance_m: f64,
    },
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
            SpatialInverseError::Unreachable { distance_m } => write!(
                f,
                "target out of reach within the pressure limits: closest tip distance {distance_m:.3e} m"
            ),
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
    /// The criterion `Σ (pᵢ / p_max,i)²`.
    pub objective: T,
    /// Forward solves taken (outer iterations plus line-search trials).
    pub forward_solves: usize,
}

impl<T: RealField + Copy> SpatialInverseSolution<T> {
    /// The pressures, kPa, one per chamber (robot order), each in `[0, p_max]`.
    pub fn pressures_kpa(&self) -> &[T] {
        &self.pressures[..self.count]
    }
}

/// Position inverse and tracker of a spatial arm: see the module documentation.
#[derive(Clone, Debug)]
pub struct SpatialInverse<T: RealField + Copy> {
    solver: SpatialSolver<T>,
    limit: [T; P],
    count: usize,
    last: Option<[T; P]>,
    tolerance_m: T,
}

impl<T: RealField + Copy> SpatialInverse<T> {
    /// An inverse for this robot with a pressure limit per chamber (kPa, finite, > 0). The
    /// tip tolerance defaults to `10⁻² √ε` of the arm's length (5·10⁻¹¹ m for the paper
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
        let tolerance_m = robot.length_m() * T::default_epsilon().sqrt() * c(1e-2);
        Ok(SpatialInverse {
            solver: SpatialSolver::new(robot),
            limit,
            count,
            last: None,
            tolerance_m,
        })
    }

    /// The tip tolerance, m (finite, > 0).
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

    /// Forgets the previous point: the next solve starts from zero pressure, cold.
    pub fn reset(&mut self) {
        self.last = None;
        self.solver.reset();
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
        let saved = self.solver.clone();
        let result = self.run(target_m);
        match result {
            Ok(sol) => {
                self.last = Some(sol.pressures);
                Ok(sol)
            }
            Err(e) => {
                self.solver = saved;
                Err(e)
            }
        }
    }

    fn run(
        &mut self,
        target: Vector3<T>,
    ) -> Result<SpatialInverseSolution<T>, SpatialInverseError> {
        let n = self.count;
        let tol = self.tolerance_m;
        let step_tol = T::default_epsilon().sqrt() * c(1e-1);
        let reg = {
            let l = self.solver.robot().length_m();
            l * l * T::default_epsilon() * c(10.0)
        };
        let mut p = self.last.unwrap_or([T::zero(); P]);
        let mut eq = self.solver.solve(&p[..n])?;
        let mut solves = 1;
        let mut dist = (target - eq.tip.position_m).norm();
        for _ in 0..MAX_ITERATIONS {
            let jac = self
                .solver
                .tip_pressure_jacobian()
                .ok_or(SpatialInverseError::Singular)?;
            let e = target - eq.tip.position_m;
            let mut a = [[T::zero(); P]; 3];
            let mut d = [e.x, e.y, e.z];
            for (r, row) in a.iter_mut().enumerate() {
                for j in 0..n {
                    row[j] = jac.position_m_kpa[r][j] * self.limit[j];
                    d[r] += row[j] * (p[j] / self.limit[j]);
                }
            }
            let x = box_min_norm(&a, &d, n, reg);
            let mut delta = [T::zero(); P];
            let mut smax = T::zero();
            for j in 0..n {
                delta[j] = x[j] * self.limit[j] - p[j];
                smax = smax.max((delta[j] / self.limit[j]).abs());
            }
            if smax <= step_tol {
                if dist <= tol {
                    return Ok(self.answer(p, eq, dist, solves));
                }
                return Err(self.unreachable(dist));
            }
            // Damped: at most half of each limit per step, so the path stays on its branch.
            let mut alpha = T::one().min(c::<T>(0.5) / smax);
            let mut accepted = false;
            for _ in 0..20 {
                let mut trial = [T::zero(); P];
                for j in 0..n {
                    trial[j] = (p[j] + delta[j] * alpha).max(T::zero()).min(self.limit[j]);
                }
                solves += 1;
                if let Ok(next) = self.solver.solve(&trial[..n]) {
                    let d1 = (target - next.tip.position_m).norm();
                    // Closer, or already within a few tolerances (then the step only lowers
                    // the criterion).
                    if d1 <= dist * (T::one() - alpha * c(1e-4)) || d1 <= tol * c(4.0) {
                        p = trial;
                        eq = next;
                        dist = d1;
                        accepted = true;
                        break;
                    }
                }
                alpha *= c(0.5);
            }
            if !accepted {
                // Restore the equilibrium at `p` (the trials moved the solver's state).
                eq = self.solver.solve(&p[..n])?;
                solves += 1;
                if dist <= tol {
                    return Ok(self.answer(p, eq, dist, solves));
                }
                return Err(self.unreachable(dist));
            }
        }
        if dist <= tol {
            return Ok(self.answer(p, eq, dist, solves));
        }
        Err(self.unreachable(dist))
    }

    fn unreachable(&self, dist: T) -> SpatialInverseError {
        SpatialInverseError::Unreachable {
            distance_m: dist.to_subset().unwrap_or(f64::NAN),
        }
    }

    fn answer(
        &self,
        p: [T; P],
        eq: SpatialSolution<T>,
        dist: T,
        solves: usize,
    ) -> SpatialInverseSolution<T> {
        SpatialInverseSolution {
            pressures: p,
            count: self.count,
            equilibrium: eq,
            distance_m: dist,
            objective: self.objective(&p[..self.count]),
            forward_solves: solves,
        }
    }
}

/// `ψ(z) = ∫ clamp(z, 0, 1)`: the dual's pieces.
fn psi<T: RealField + Copy>(z: T) -> T {
    let half = c::<T>(0.5);
    if z <= T::zero() {
        T::zero()
    } else if z < T::one() {
        z * z * half
    } else {
        z - half
    }
}

/// The least `|x|²` with `A x = d` and `0 ≤ x ≤ 1` (`A` three rows, `n ≤` [`P`] columns),
/// through its dual: `x = clamp(Aᵀλ, 0, 1)` where `λ` minimises the convex
/// `φ(λ) = Σ ψ((Aᵀλ)ᵢ) − dᵀλ + ½ ε |λ|²`. When `A x = d` has no solution in the box, `ε`
/// makes the answer the box point nearest to it in `|A x − d|` (to `O(ε)`).
fn box_min_norm<T: RealField + Copy>(a: &[[T; P]; 3], d: &[T; 3], n: usize, reg: T) -> [T; P] {
    let zero = T::zero();
    let z_of = |lam: &[T; 3]| {
        let mut z = [zero; P];
        for (j, zj) in z.iter_mut().enumerate().take(n) {
            *zj = a[0][j] * lam[0] + a[1][j] * lam[1] + a[2][j] * lam[2];
        }
        z
    };
    let phi = |lam: &[T; 3]| {
        let z = z_of(lam);
        let mut f = zero;
        for zj in &z[..n] {
            f += psi(*zj);
        }
        for r in 0..3 {
            f += lam[r] * (reg * lam[r] * c(0.5) - d[r]);
        }
        f
    };
    let free_of = |z: &[T; P]| {
        let mut m = 0u32;
        for (j, zj) in z.iter().enumerate().take(n) {
            if *zj > zero && *zj < T::one() {
                m |= 1 << j;
            }
        }
        m
    };
    let mut lam = [zero; 3];
    let mut z = z_of(&lam);
    for _ in 0..QP_ITERATIONS {
        let free = free_of(&z);
        // Gradient A clamp(z) − d + ε λ and Hessian A_F A_Fᵀ + ε I of the current piece.
        let mut g = [zero; 3];
        let mut h = [[zero; 3]; 3];
        for r in 0..3 {
            g[r] = reg * lam[r] - d[r];
            h[r][r] = reg;
        }
        for j in 0..n {
            let x = z[j].max(zero).min(T::one());
            for r in 0..3 {
                g[r] += a[r][j] * x;
            }
            if free & (1 << j) != 0 {
                for r in 0..3 {
                    for s in 0..3 {
                        h[r][s] += a[r][j] * a[s][j];
                    }
                }
            }
        }
        let Some(step) = solve3(&h, &g) else { break };
        let slope = -(g[0] * step[0] + g[1] * step[1] + g[2] * step[2]);
        if !(slope < zero) {
            break;
        }
        let f0 = phi(&lam);
        let mut t = T::one();
        let mut moved = false;
        for _ in 0..40 {
            let trial = [
                lam[0] - step[0] * t,
                lam[1] - step[1] * t,
                lam[2] - step[2] * t,
            ];
            if phi(&trial) <= f0 + slope * t * c(1e-4) {
                lam = trial;
                moved = true;
                break;
            }
            t *= c(0.5);
        }
        if !moved {
            break;
        }
        z = z_of(&lam);
        // A full step that keeps the free set is the exact minimiser of this piece, hence of
        // the convex dual.
        if t == T::one() && free_of(&z) == free {
            break;
        }
    }
    let mut x = [zero; P];
    for j in 0..n {
        x[j] = z[j].max(zero).min(T::one());
    }
    x
}

/// `H⁻¹ g` for a symmetric positive definite 3×3 `H` (Cholesky); `None` if it is not.
fn solve3<T: RealField + Copy>(h: &[[T; 3]; 3], g: &[T; 3]) -> Option<[T; 3]> {
    let mut l = [[T::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut s = h[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(s > T::zero()) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [T::zero(); 3];
    for i in 0..3 {
        let mut s = g[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    for i in (0..3).rev() {
        let mut s = y[i];
        for k in i + 1..3 {
            s -= l[k][i] * y[k];
        }
        y[i] = s / l[i][i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}
