//! The Newton machinery both solvers share: one Newton loop ([`Solver::newton`]) over a
//! [`NewtonStep`] (the forward solver's equilibrium, the inverse solver's bordered system),
//! its convergence test, and the update applied as a rotation so that iterates stay nearly
//! inextensible (see the module docs of the solver).

use nalgebra::{RealField, Vector2, Vector4};

use crate::config::Config;
use crate::scalar::c;

use super::system::{LoadState, Solver, Work};

/// `(sin φ, cos φ − 1, sin φ − φ)`, by series for the small angles of late Newton steps
/// (cheaper than `sin_cos`, and free of cancellation).
#[inline]
fn rotation_terms<T: RealField + Copy>(phi: T) -> (T, T, T) {
    if phi.abs() < c(0.05) {
        let p2 = phi * phi;
        let cm1 = -p2 * (c::<T>(0.5) - p2 * (c::<T>(1.0 / 24.0) - p2 * c::<T>(1.0 / 720.0)));
        let smx = -phi
            * p2
            * (c::<T>(1.0 / 6.0) - p2 * (c::<T>(1.0 / 120.0) - p2 * c::<T>(1.0 / 5040.0)));
        (phi + smx, cm1, smx)
    } else {
        let (sn, cs) = phi.sin_cos();
        (sn, cs - T::one(), sn - phi)
    }
}

/// The convergence test of the Newton loop: the scaled update falls below `tol`, or, past
/// `sqrt(tol)`, stops shrinking fourfold (rounding noise has been reached).
///
/// With `quadratic` (the accurate formulation's final forward solves only, so the paper's
/// iterations are unchanged), also when the quadratic rate of the last two updates,
/// `s_k ≈ C s_{k−1}²`, predicts the next one `C s_k² = s_k³ / s_{k−1}²` below `tol^{3/2}`:
/// the iterate is then already that close to the solution, and the update that would only
/// confirm it is saved (a warm step's second update lands at ~1e-9, just above the
/// tolerance, the third at ~1e-16). Predicting below `tol` alone was too loose: the
/// accurate tracking test through zero pressure, whose pressures are ill-conditioned in the
/// tip, then missed them by 0.02 Pa.
struct Progress<T> {
    tol: T,
    near: T,
    previous: T,
    /// Whether the quadratic prediction may end the iteration.
    quadratic: bool,
    /// Updates recorded so far (the prediction needs a previous one).
    updates: usize,
}

impl<T: RealField + Copy> Progress<T> {
    fn new(tol: T, quadratic: bool) -> Self {
        Progress {
            tol,
            near: tol.sqrt(),
            previous: T::max_value().unwrap_or(T::one() / tol),
            quadratic,
            updates: 0,
        }
    }

    /// Records an update's size; `true` when that update converged the iteration.
    fn converged(&mut self, step: T) -> bool {
        let mut done = step <= self.tol || (step <= self.near && step * c(4.0) > self.previous);
        if !done && self.quadratic && self.updates > 0 && step <= self.near {
            // Only while the updates shrink fourfold or more (the `near` test above takes
            // the rest), so the rate is Newton's, not noise.
            done = step * c(4.0) <= self.previous
                && step * step * step <= self.tol * self.near * self.previous * self.previous;
        }
        self.previous = step;
        self.updates += 1;
        done
    }
}

/// Why a Newton iteration stopped without converging.
pub(crate) enum Fail {
    /// The matrix of a step could not be factored.
    Singular,
    /// An update was not finite.
    Diverged,
    /// The iteration budget ran out.
    NotConverged,
    /// A corrector left the neighbourhood of its prediction.
    Wandered,
}

/// The linear system of one Newton iteration: [`Solver::newton`] runs the loop, the system
/// assembles, solves and applies each step. The forward solver's is the tangent
/// ([`Equilibrium`]); the inverse solver's borders it with the torque columns and target rows,
/// the torques being unknowns it updates too.
pub(crate) trait NewtonStep<T, const N: usize> {
    /// Assembles and solves the step at `q` and applies it to `q` with [`Solver::rotate`];
    /// returns its size for the convergence test (the scaled infinity norm of the update,
    /// [`Solver::step_norm`], and of any further unknowns). Leaves the tangent's factorisation
    /// in `w`: the loop tests it for stability, a predictor reuses it.
    fn step(
        &mut self,
        solver: &Solver<T, N>,
        q: &mut Config<T, N>,
        w: &mut Work<T, N>,
    ) -> Result<T, Fail>;

    /// Whether the accurate formulation's quadratic-rate test may end this iteration (see
    /// `Progress`): the forward equilibrium's only; the inverse's bordered steps, with their
    /// torque unknowns, keep the plain test (not measured with it).
    fn quadratic_test(&self) -> bool {
        false
    }
}

/// Equilibrium at a fixed load: `K Δq = R`, applied as `q − Δq` (rotated).
pub(super) struct Equilibrium<'a, T> {
    /// The load.
    pub(super) load: &'a LoadState<T>,
}

impl<T: RealField + Copy, const N: usize> NewtonStep<T, N> for Equilibrium<'_, T> {
    fn step(
        &mut self,
        solver: &Solver<T, N>,
        q: &mut Config<T, N>,
        w: &mut Work<T, N>,
    ) -> Result<T, Fail> {
        let m = solver.nodes - 1;
        solver.assemble(q, self.load, w);
        if !w.k.factor_into(&mut w.f) {
            return Err(Fail::Singular);
        }
        w.f.solve_in_place(&mut w.r[..m]);
        let step = solver.step_norm(&w.r[..m]);
        *q = solver.rotate(q, &w.r[..m], -T::one());
        Ok(step)
    }

    fn quadratic_test(&self) -> bool {
        true
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Newton iterations of `system` from `q`: at most `max_iter` (and the solve's budget of
    /// `total`), until the update falls below `tol`; with an `anchor` (a prediction and a
    /// bound), stops as soon as the iterate travels further than that from it. `Ok(stable)`
    /// on convergence.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn newton<S: NewtonStep<T, N>>(
        &self,
        system: &mut S,
        q: &mut Config<T, N>,
        w: &mut Work<T, N>,
        total: &mut usize,
        max_iter: usize,
        tol: T,
        anchor: Option<(&Config<T, N>, T)>,
    ) -> Result<bool, Fail> {
        // The quadratic prediction only at the final tolerance: with the loose one of a load
        // path's intermediate points it would leave them too far from the path (measured:
        // cold solves of the bench loads took up to twice the iterations).
        let quadratic =
            self.by_reference() && tol <= self.options.tolerance && system.quadratic_test();
        let mut progress = Progress::new(tol, quadratic);
        w.factored = false;
        for _ in 0..max_iter {
            if *total >= self.options.max_total_iterations {
                return Err(Fail::NotConverged);
            }
            *total += 1;
            let step = system.step(self, q, w)?;
            if !step.is_finite() {
                return Err(Fail::Diverged);
            }
            if progress.converged(step) {
                w.factored = true;
                return Ok(w.f.is_positive_definite());
            }
            if self.wandered(q, anchor) {
                return Err(Fail::Wandered);
            }
        }
        Err(Fail::NotConverged)
    }

    /// Whether a corrector has left the prediction's neighbourhood (`anchor`, bound): it is
    /// heading for another branch (or nowhere), so stop now rather than after max_iter.
    fn wandered(&self, q: &Config<T, N>, anchor: Option<(&Config<T, N>, T)>) -> bool {
        match anchor {
            Some((a, bound)) => self.travel(q, a) > bound,
            None => false,
        }
    }

    /// Scaled infinity norm of an update: positions over the robot length, gradients as
    /// they are.
    pub(crate) fn step_norm(&self, dq: &[Vector4<T>]) -> T {
        let inv_len = T::one() / self.length;
        let mut norm = T::zero();
        for d in dq.iter() {
            norm = norm
                .max(d[0].abs() * inv_len)
                .max(d[1].abs() * inv_len)
                .max(d[2].abs())
                .max(d[3].abs());
        }
        if norm.is_finite() {
            norm
        } else {
            T::max_value().unwrap_or(norm)
        }
    }

    /// The predictor's configuration: `q + s·dq` to first order, with the rotations it
    /// implies carried out exactly instead of linearly. A plain linear step stretches the rod
    /// at second order in the rotation (`|r'|` grows like `1 + φ²/2`), and the large `EA`
    /// then sends Newton wandering; rotating node gradients and element chords keeps the
    /// prediction nearly inextensible.
    pub(crate) fn rotate(&self, q: &Config<T, N>, dq: &[Vector4<T>], s: T) -> Config<T, N> {
        let mut out = *q;
        let mut prev_rot = T::zero();
        let mut carried = Vector2::zeros();
        // The accurate formulation turns each chord by its own rotation (the paper's path,
        // by the mean of its end rotations, is kept bit for bit).
        let exact_chords = self.by_reference();
        let mut prev_d = Vector2::zeros();
        for k in 1..self.nodes {
            let v = q.q[k];
            let d = dq[k - 1] * s;
            let (xp, yp) = (v[2], v[3]);
            let r2 = xp * xp + yp * yp;
            // Rotation and relative stretch of the node gradient, to first order.
            let rot = (xp * d[3] - yp * d[2]) / r2;
            let stretch = T::one() + (xp * d[2] + yp * d[3]) / r2;
            let (sr, cr1, _) = rotation_terms(rot);
            let cr = T::one() + cr1;
            let g = Vector2::new(cr * xp - sr * yp, sr * xp + cr * yp) * stretch;
            let chord = Vector2::new(v[0] - q.q[k - 1][0], v[1] - q.q[k - 1][1]);
            let perp = Vector2::new(-chord.y, chord.x);
            if exact_chords {
                // The chord turns by its own linearised rotation `ψ = c × Δc / |c|²` and
                // stretches by `σ = c · Δc / |c|²`: `(1 + σ) R(ψ) c`, the part beyond `Δc`
                // carried on. Its length then changes only by `σ` (the mean end rotation
                // of the other branch stretches it by `(ψ² − φ²)/2`, which the accurate
                // formulation's stiff `EA = 3000 EI/l²` turns into a force that misleads the
                // next tangent: cold solves of the bench loads 56 → 39 iterations).
                let dc = Vector2::new(d[0] - prev_d.x, d[1] - prev_d.y);
                let c2 = chord.norm_squared();
                let psi = (chord.x * dc.y - chord.y * dc.x) / c2;
                let sigma = (chord.x * dc.x + chord.y * dc.y) / c2;
                let (sp, cp1, spx) = rotation_terms(psi);
                carried += chord * cp1 + perp * spx + (chord * cp1 + perp * sp) * sigma;
                prev_d = Vector2::new(d[0], d[1]);
            } else {
                // The element chord turns by the mean of its end rotations; add the part of
                // that rotation beyond its linearisation.
                let phi = (prev_rot + rot) * c(0.5);
                let (_, cp1, spx) = rotation_terms(phi);
                carried += chord * cp1 + perp * spx;
            }
            out.q[k] = Vector4::new(v[0] + d[0] + carried.x, v[1] + d[1] + carried.y, g.x, g.y);
            prev_rot = rot;
        }
        out
    }

    /// Largest node rotation rate `|dθ/dλ|` of a tangent, rad per unit load step.
    pub(crate) fn rotation_rate(&self, q: &Config<T, N>, dq: &[Vector4<T>]) -> T {
        let mut rate = T::zero();
        for k in 1..self.nodes {
            let v = q.q[k];
            let d = dq[k - 1];
            let r2 = v[2] * v[2] + v[3] * v[3];
            rate = rate.max(((v[2] * d[3] - v[3] * d[2]) / r2).abs());
        }
        rate
    }

    /// Scaled infinity norm of `a − b` over the free nodes, like [`Solver::step_norm`].
    pub(super) fn travel(&self, a: &Config<T, N>, b: &Config<T, N>) -> T {
        let inv_len = T::one() / self.length;
        let mut norm = T::zero();
        for k in 1..self.nodes {
            let d = a.q[k] - b.q[k];
            norm = norm
                .max(d[0].abs() * inv_len)
                .max(d[1].abs() * inv_len)
                .max(d[2].abs())
                .max(d[3].abs());
        }
        norm
    }
}
