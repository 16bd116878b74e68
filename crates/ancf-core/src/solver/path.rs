//! Path following: the predictor–corrector continuation of an equilibrium along a load path,
//! the step-size control it shares with the inverse solver ([`PathStep`]), and the
//! pseudo-transient descent that lets the robot snap through at a limit point.

use nalgebra::{RealField, Vector4};

use crate::config::Config;
use crate::error::SolveError;
use crate::scalar::c;

use super::newton::Equilibrium;
use super::options::SolverOptions;
use super::system::{LoadState, Solver, Work};

/// Step-size control of a path parameter λ from 0 to 1 (loads for the forward solve, target
/// and payload for the inverse): the predictor's step is capped so that no node is predicted
/// to turn more than `max_predicted_rotation`, doubled after a quick corrector and halved
/// after a failed one, down to `min_step` (a limit point).
pub(crate) struct PathStep<T> {
    /// Where the path has got to, 0–1.
    pub(crate) lambda: T,
    /// The next step.
    h: T,
}

impl<T: RealField + Copy> PathStep<T> {
    /// At the start of the path, trying the whole of it first.
    pub(crate) fn new() -> Self {
        PathStep {
            lambda: T::zero(),
            h: T::one(),
        }
    }

    /// Whether the end of the path is reached.
    pub(crate) fn done(&self) -> bool {
        self.lambda >= T::one()
    }

    /// The next λ to try, given the predicted rotation rate (rad per unit λ).
    pub(crate) fn propose(&mut self, rate: T, opts: &SolverOptions<T>) -> T {
        if rate * self.h > opts.max_predicted_rotation {
            self.h = (opts.max_predicted_rotation / rate).max(opts.min_step);
        }
        (self.lambda + self.h).min(T::one())
    }

    /// The corrector's tolerance at `target`: loose on the way (the points only guide the
    /// path), tight at the end.
    pub(crate) fn tolerance(target: T, opts: &SolverOptions<T>) -> T {
        if target < T::one() {
            opts.path_tolerance
        } else {
            opts.tolerance
        }
    }

    /// The step to `target` was kept; a corrector of at most 4 iterations doubles the next.
    pub(crate) fn accept(&mut self, target: T, iterations: usize) {
        self.lambda = target;
        if iterations <= 4 {
            self.h = (self.h * c(2.0)).min(T::one());
        }
    }

    /// The step failed: halve it. `false` when it fell below `min_step`: a limit point at
    /// `lambda`.
    pub(crate) fn reject(&mut self, opts: &SolverOptions<T>) -> bool {
        self.h *= c(0.5);
        self.h >= opts.min_step
    }

    /// Goes on from `lambda` (past a snap) with a small step.
    fn resume(&mut self, lambda: T) {
        self.lambda = lambda;
        self.h = c(1.0 / 16.0);
    }
}

/// How a load path ended.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PathEnd {
    /// Whether the end point is a stable equilibrium.
    pub(crate) stable: bool,
    /// Snap-throughs on the way.
    pub(crate) snaps: usize,
}

/// Most snap-throughs along one load path.
const MAX_SNAPS: usize = 4;
/// Target size of one pseudo-time step while snapping (scaled like the tolerance).
const DESCENT_STEP: f64 = 0.05;
/// Most iterations of one energy descent.
const DESCENT_ITERATIONS: usize = 150;

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Predictor–corrector continuation along the load path from `from` (where `q` is in
    /// equilibrium) to `to`, snapping through limit points unless the options forbid it.
    pub(super) fn follow(
        &self,
        q: &mut Config<T, N>,
        from: &LoadState<T>,
        to: &LoadState<T>,
        w: &mut Work<T, N>,
        total: &mut usize,
        stage: &'static str,
    ) -> Result<PathEnd, SolveError> {
        let m = self.nodes - 1;
        let opts = self.options;
        let delta = to.minus_state(from);
        let mut path = PathStep::new();
        let mut tangent: [Vector4<T>; N] = [Vector4::zeros(); N];
        let mut have_tangent = false;
        let mut rate = T::zero();
        let mut stable = true;
        let mut snaps = 0;
        while !path.done() {
            let lambda = path.lambda;
            if *total >= opts.max_total_iterations {
                return Err(SolveError::NotConverged {
                    iterations: *total,
                    residual: self.residual_norm_f64(q, &from.lerp(to, lambda), w),
                });
            }
            if !have_tangent {
                // Predictor: dq/dλ = −K⁻¹ ∂R/∂λ, and ∂R/∂λ is the load gradient of the load
                // difference (the residual is affine in the loads). The last corrector's
                // factorisation is the tangent here, to within its tolerance.
                if !w.factored {
                    *total += 1;
                    self.assemble(q, &from.lerp(to, lambda), w);
                    if !w.k.factor_into(&mut w.f) {
                        return Err(SolveError::Singular);
                    }
                }
                for t in tangent.iter_mut().take(m) {
                    *t = Vector4::zeros();
                }
                self.load_derivative(q, &from.lerp(to, lambda), &delta, 1, &mut tangent);
                w.f.solve_in_place(&mut tangent[..m]);
                rate = self.rotation_rate(q, &tangent[..m]);
                have_tangent = true;
            }
            let target = path.propose(rate, &opts);
            let mut trial = self.rotate(q, &tangent[..m], lambda - target);
            let predicted = trial;
            let before = *total;
            let tol = PathStep::tolerance(target, &opts);
            let outcome = self.newton(
                &mut Equilibrium {
                    load: &from.lerp(to, target),
                },
                &mut trial,
                w,
                total,
                opts.corrector_iterations,
                tol,
                Some((&predicted, opts.max_corrector_travel)),
            );
            let accepted = match outcome {
                Ok(st) => {
                    stable = st;
                    st && self.travel(&trial, &predicted) <= opts.max_corrector_travel
                }
                Err(_) => false,
            };
            if accepted {
                *q = trial;
                path.accept(target, *total - before);
                have_tangent = false;
            } else if !path.reject(&opts) {
                let limit = SolveError::LimitPoint {
                    load_fraction: nalgebra::try_convert(lambda).unwrap_or(f64::NAN),
                    stage,
                };
                if !opts.snap_through || snaps >= MAX_SNAPS {
                    return Err(limit);
                }
                // Just past the limit point the branch is gone: let the robot fall into
                // the stable equilibrium below it, then go on along the path.
                let past = (lambda + opts.min_step * c(4.0)).min(T::one());
                let mut fallen = *q;
                if !self.descend(&mut fallen, &from.lerp(to, past), w, total) {
                    return Err(limit);
                }
                *q = fallen;
                path.resume(past);
                snaps += 1;
                stable = true;
                have_tangent = false;
            }
        }
        Ok(PathEnd { stable, snaps })
    }

    /// Pseudo-transient continuation to a stable equilibrium at a fixed load: implicit
    /// gradient-flow steps `(K + s·M) Δ = −R` with a diagonal metric `M` and a shift `s` (the
    /// inverse time step) set by the size of the last step: steps of about `DESCENT_STEP`
    /// while the robot falls, and the shift shrinks to zero (plain Newton) as it settles. The
    /// shift keeps every step's matrix positive definite, so it cannot settle on
    /// a saddle; treating the stiff axial term implicitly is what lets it cross the narrow
    /// valley a large `EA` makes, where energy line searches crawl. `true` on convergence to a
    /// stable point.
    fn descend(
        &self,
        q: &mut Config<T, N>,
        st: &LoadState<T>,
        w: &mut Work<T, N>,
        total: &mut usize,
    ) -> bool {
        let m = self.nodes - 1;
        // Stiffness scale: the softest section's EI / L, N·m per rad; positions weigh 1/L².
        let mut mu = T::max_value().unwrap_or(T::one());
        for sct in self.robot.sections() {
            mu = mu.min(sct.ei_n_m2 / sct.length_m);
        }
        let pos_metric = mu / (self.length * self.length);
        let mut shift = T::one();
        let mut previous: Option<T> = None;
        w.factored = false;
        // Tip the robot 1e-4 rad counter-clockwise (more towards the tip) before it falls:
        // harmless where the fall has a direction, and the tie-break where it has none (a
        // perfectly symmetric robot buckling under its own weight).
        let mut tilt: [Vector4<T>; N] = [Vector4::zeros(); N];
        for (k, d) in tilt.iter_mut().enumerate().take(m) {
            let v = q.q[k + 1];
            let a: T = c(1e-4 * ((k + 1) as f64) / (m as f64));
            *d = Vector4::new(T::zero(), T::zero(), -v[3] * a, v[2] * a);
        }
        *q = self.rotate(q, &tilt[..m], T::one());
        for _ in 0..DESCENT_ITERATIONS {
            if *total >= self.options.max_total_iterations {
                return false;
            }
            *total += 1;
            self.assemble(q, st, w);
            // Time-step control by the size of the last step: steps of about `DESCENT_STEP`
            // while the robot falls, growing (shift → 0, plain Newton) as it settles. (The
            // residual is no guide here: it grows while the robot rolls off the saddle.)
            if let Some(p) = previous {
                shift *= (p / c(DESCENT_STEP)).max(c(0.25)).min(c(4.0));
            }
            if shift < c(1e-8) {
                shift = T::zero();
            }
            let mut applied = T::zero();
            loop {
                if shift > applied {
                    let add = shift - applied;
                    for j in 0..m {
                        let d = &mut w.k.diag[j];
                        d[(0, 0)] += add * pos_metric;
                        d[(1, 1)] += add * pos_metric;
                        d[(2, 2)] += add * mu;
                        d[(3, 3)] += add * mu;
                    }
                    applied = shift;
                }
                if w.k.factor_into(&mut w.f) && w.f.is_positive_definite() {
                    break;
                }
                shift = if shift == T::zero() {
                    c(1e-6)
                } else {
                    shift * c(4.0)
                };
                if shift > c(1e8) {
                    return false;
                }
            }
            w.f.solve_in_place(&mut w.r[..m]);
            let step = self.step_norm(&w.r[..m]);
            if !step.is_finite() {
                return false;
            }
            if step > c::<T>(4.0 * DESCENT_STEP) {
                // Too long for a time step (the shifted tangent is nearly singular): take
                // a shorter one instead.
                shift = (shift * c(4.0)).max(c(1e-4));
                previous = None;
                continue;
            }
            *q = self.rotate(q, &w.r[..m], -T::one());
            previous = Some(step);
            if step <= self.options.tolerance {
                // Converged; confirm with the unshifted tangent that it is a minimum.
                *total += 1;
                self.assemble(q, st, w);
                let stable = w.k.factor_into(&mut w.f) && w.f.is_positive_definite();
                w.factored = stable;
                return stable;
            }
        }
        false
    }
}
