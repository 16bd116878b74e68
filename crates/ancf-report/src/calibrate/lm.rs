//! Levenberg–Marquardt on the poses' residuals, with Marquardt's diagonal scaling (on top of
//! the log / typical-size scaling of the unknowns) and Nielsen's damping update.
//!
//! A step is kept only when every kept pose still solves, without snapping, and the cost
//! falls; a step that makes a pose fail is rejected like one that raises the cost.
//! Parameters with a lower bound (a plate or density fitted from 0) are kept on it by
//! projection: a parameter at its bound whose step points out is held there and the step
//! solved for the others; a step that would cross a bound is cut at it, and its predicted
//! reduction is that of the cut step, `−gᵀs − ½ sᵀA s`. With the
//! Huber loss each observation (a marker's x and y together) is weighted by
//! `min(1, δ/|e|)`, `δ = 2 σ̂`, `σ̂` the median observation error over the Rayleigh median
//! `1.1774` (robust to a swapped marker), re-estimated after each kept step.

use nalgebra::{DMatrix, DVector};

use super::data::Pose;
use super::evaluate::{PoseEval, Problem};
use crate::model::Sol;

/// Which loss the fit minimises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Loss {
    /// Least squares.
    #[default]
    L2,
    /// Huber: quadratic near zero, linear for outliers.
    Huber,
}

/// How the fit ended.
#[derive(Clone, Debug)]
pub struct LmResult {
    /// Final unknowns.
    pub u: Vec<f64>,
    /// The evaluation there (with derivatives).
    pub evals: Vec<PoseEval>,
    /// Steps tried (kept and rejected).
    pub iterations: usize,
    /// Steps kept.
    pub accepted: usize,
    /// Steps rejected because a pose failed or snapped.
    pub failed_steps: usize,
    /// Cost at the start and the end (½ Σ ρ), m².
    pub cost_start: f64,
    /// Final cost, m².
    pub cost: f64,
    /// Whether a convergence test was met (not the iteration cap).
    pub converged: bool,
    /// Huber threshold at the end, m (`None` for least squares).
    pub huber_delta_m: Option<f64>,
}

/// Largest change of any unknown in one step: typical sizes, or a factor `e³` of a log-fitted
/// one. Far from the data (plates started at 0, say) the first Gauss–Newton step can jump
/// dozens of typical sizes into another valley; this keeps steps where the local model
/// still holds.
pub const MAX_STEP: f64 = 3.0;

/// Most LM steps.
pub const MAX_ITERATIONS: usize = 100;

/// Weight of each observation group of each pose.
pub fn weights(evals: &[PoseEval], delta: Option<f64>) -> Vec<Vec<f64>> {
    evals
        .iter()
        .map(|e| {
            e.groups
                .iter()
                .map(|&(s, n)| match delta {
                    None => 1.0,
                    Some(d) => {
                        let norm = e.rows[s..s + n].iter().map(|v| v * v).sum::<f64>().sqrt();
                        if norm <= d {
                            1.0
                        } else {
                            d / norm
                        }
                    }
                })
                .collect()
        })
        .collect()
}

/// ½ Σ ρ(|e|) over the observations.
pub fn cost(evals: &[PoseEval], delta: Option<f64>) -> f64 {
    let mut c = 0.0;
    for e in evals {
        for &(s, n) in &e.groups {
            let sq: f64 = e.rows[s..s + n].iter().map(|v| v * v).sum();
            c += match delta {
                Some(d) if sq.sqrt() > d => d * (sq.sqrt() - 0.5 * d),
                _ => 0.5 * sq,
            };
        }
    }
    c
}

/// The robust scale: median observation norm over the Rayleigh median, and δ = 2 σ̂.
pub fn huber_delta(evals: &[PoseEval]) -> f64 {
    let mut norms: Vec<f64> = evals
        .iter()
        .flat_map(|e| {
            e.groups
                .iter()
                .filter(|g| g.1 == 2)
                .map(|&(s, n)| e.rows[s..s + n].iter().map(|v| v * v).sum::<f64>().sqrt())
        })
        .collect();
    if norms.is_empty() {
        return f64::INFINITY;
    }
    norms.sort_by(f64::total_cmp);
    let median = norms[norms.len() / 2];
    (2.0 * median / 1.1774).max(1e-12)
}

/// `Σ w JᵀJ` and `Σ w Jᵀr`.
pub fn normal_equations(
    evals: &[PoseEval],
    w: &[Vec<f64>],
    p: usize,
) -> (DMatrix<f64>, DVector<f64>) {
    let mut a = DMatrix::zeros(p, p);
    let mut g = DVector::zeros(p);
    for (e, we) in evals.iter().zip(w) {
        for (&(s, n), &wg) in e.groups.iter().zip(we) {
            for row in s..s + n {
                let j = &e.jacobian[row * p..(row + 1) * p];
                for a_ in 0..p {
                    g[a_] += wg * j[a_] * e.rows[row];
                    for b in 0..=a_ {
                        a[(a_, b)] += wg * j[a_] * j[b];
                    }
                }
            }
        }
    }
    for a_ in 0..p {
        for b in 0..a_ {
            a[(b, a_)] = a[(a_, b)];
        }
    }
    (a, g)
}

/// The damped Gauss–Newton step `(A + λD) s = −g`, with the parameters that sit on their
/// lower bound and would step out of it held fixed (`None`: not positive definite).
fn bounded_step(
    a: &DMatrix<f64>,
    g: &DVector<f64>,
    lambda: f64,
    max_diag: f64,
    u: &[f64],
    lower: &[f64],
) -> Option<DVector<f64>> {
    let p = g.len();
    let mut held = vec![false; p];
    loop {
        let mut m = a.clone();
        let mut rhs = -g;
        for i in 0..p {
            m[(i, i)] += lambda * a[(i, i)].max(1e-12 * max_diag).max(1e-300);
            if held[i] {
                for k in 0..p {
                    m[(i, k)] = 0.0;
                    m[(k, i)] = 0.0;
                }
                m[(i, i)] = 1.0;
                rhs[i] = 0.0;
            }
        }
        let step = m.cholesky()?.solve(&rhs);
        let mut more = false;
        for i in 0..p {
            if !held[i] && u[i] <= lower[i] && step[i] < 0.0 {
                held[i] = true;
                more = true;
            }
        }
        if !more {
            return Some(step);
        }
    }
}

/// Runs LM from `u0` on `poses`; `start` is their equilibrium at `u0` (the warm starts).
pub fn fit(
    problem: &Problem<'_>,
    poses: &[&Pose],
    u0: Vec<f64>,
    loss: Loss,
) -> Result<LmResult, (usize, String)> {
    let p = problem.params.len();
    let lower: Vec<f64> = problem.params.iter().map(|p| p.lower_unknown()).collect();
    let mut u = u0;
    let none: Vec<Option<Sol>> = vec![None; poses.len()];
    let mut evals = problem.evaluate(&u, poses, &none, true)?;
    let mut delta = match loss {
        Loss::L2 => None,
        Loss::Huber => Some(huber_delta(&evals)),
    };
    let cost_start = cost(&evals, delta);
    let mut c = cost_start;
    let mut w = weights(&evals, delta);
    let (mut a, mut g) = normal_equations(&evals, &w, p);
    let max_diag = (0..p).map(|i| a[(i, i)]).fold(0.0, f64::max);
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let (mut iterations, mut accepted, mut failed_steps) = (0, 0, 0);
    let mut converged = false;
    while iterations < MAX_ITERATIONS {
        if c <= 1e-30 || g.amax() <= 1e-30 {
            converged = true;
            break;
        }
        iterations += 1;
        let Some(mut step) = bounded_step(&a, &g, lambda, max_diag, &u, &lower) else {
            lambda *= nu;
            nu *= 2.0;
            continue;
        };
        if step.amax() <= 1e-11 * (1.0 + u.iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
            converged = true;
            break;
        }
        // A trust region in the scaled unknowns: no step moves a parameter by more than
        // MAX_STEP typical sizes (a factor e^MAX_STEP in log space).
        let mut cut = step.amax() > MAX_STEP;
        if cut {
            step *= MAX_STEP / step.amax();
        }
        let trial: Vec<f64> = u
            .iter()
            .zip(step.iter())
            .zip(&lower)
            .map(|((a, b), lo)| {
                if a + b < *lo {
                    cut = true;
                    *lo
                } else {
                    a + b
                }
            })
            .collect();
        let step = if cut {
            DVector::from_iterator(p, trial.iter().zip(&u).map(|(t, u)| t - u))
        } else {
            step
        };
        let prev: Vec<Option<Sol>> = evals.iter().map(|e| Some(e.sol)).collect();
        let next = match problem.evaluate(&trial, poses, &prev, true) {
            Ok(e) => e,
            Err(_) => {
                failed_steps += 1;
                lambda *= nu;
                nu *= 2.0;
                continue;
            }
        };
        let c_new = cost(&next, delta);
        // Predicted reduction of the local quadratic model, ½ δᵀ(λ D δ − g).
        let mut predicted: f64 = 0.0;
        if cut
            || step
                .iter()
                .zip(&u)
                .zip(&lower)
                .any(|((s, u), lo)| *s == 0.0 && u <= lo)
        {
            predicted = -g.dot(&step) - 0.5 * step.dot(&(&a * &step));
        } else {
            for i in 0..p {
                let d = lambda * a[(i, i)].max(1e-12 * max_diag).max(1e-300);
                predicted += 0.5 * step[i] * (d * step[i] - g[i]);
            }
        }
        let rho = (c - c_new) / predicted.max(1e-300);
        if c_new < c && rho > 0.0 {
            let small = c - c_new <= 1e-14 * c;
            u = trial;
            evals = next;
            accepted += 1;
            lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
            if let Some(d) = delta.as_mut() {
                *d = huber_delta(&evals);
            }
            c = cost(&evals, delta);
            w = weights(&evals, delta);
            (a, g) = normal_equations(&evals, &w, p);
            if small {
                converged = true;
                break;
            }
        } else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e16 {
                converged = true;
                break;
            }
        }
    }
    Ok(LmResult {
        u,
        evals,
        iterations,
        accepted,
        failed_steps,
        cost_start,
        cost: c,
        converged,
        huber_delta_m: delta,
    })
}
