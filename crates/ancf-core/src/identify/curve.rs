//! Nonlinear chamber curves from bending tests: `M = 1000·p·(S + Q·p + C·p²)` (`p` in kPa)
//! fitted through the origin by least squares, for `--degree 2` (S, Q) or `3` (S, Q, C).
//!
//! The normal equations of the (at most three) basis columns `1000·p^k`, each scaled by its
//! value at the largest pressure tested so that they are of order one, are solved by
//! Cholesky; noise-free data of a curve of that degree come back to rounding. The standard
//! errors are `√(σ² (XᵀX)⁻¹_kk)` with `σ² = SS_res / (n − degree)`.

use nalgebra::{Matrix3, Vector3};

use crate::scalar::sqrt;

/// A least-squares polynomial through the origin in the torque `M` over the pressure `p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct CurveFit {
    /// `[S, Q, C]` (m³, m³/kPa, m³/kPa²); the terms beyond the degree are 0.
    pub(super) coefficients: [f64; 3],
    /// Their standard errors (0 beyond the degree).
    pub(super) std_errors: [f64; 3],
    /// Uncentred `R² = 1 − SS_res / Σ M²`.
    pub(super) r_squared: f64,
    /// `√(SS_res / n)`, N·m.
    pub(super) rms_residual: f64,
    /// Points.
    pub(super) n: usize,
}

/// The torque of a curve `[S, Q, C]` at `p` kPa, N·m.
pub(super) fn curve_torque(k: &[f64; 3], p_kpa: f64) -> f64 {
    1000.0 * p_kpa * (k[0] + k[1] * p_kpa + k[2] * p_kpa * p_kpa)
}

/// Whether `sign · dM/dp > 0` on `[0, p_max]` (the robot file's monotone check).
pub(super) fn grows_in_magnitude(k: &[f64; 3], p_max: f64, sign: f64) -> bool {
    let slope = |p: f64| sign * (k[0] + 2.0 * k[1] * p + 3.0 * k[2] * p * p);
    let mut ok = slope(0.0) > 0.0 && slope(p_max) > 0.0;
    if k[2] != 0.0 {
        let v = -k[1] / (3.0 * k[2]);
        if v > 0.0 && v < p_max {
            ok = ok && slope(v) > 0.0;
        }
    }
    ok
}

/// Fits `M = 1000·p·(S + Q p + C p²)` of `degree` 2 or 3 to `(p_kpa, M)` points; `None`
/// when the normal equations are singular (fewer distinct non-zero pressures than terms).
pub(super) fn fit_curve<I: Iterator<Item = (f64, f64)>>(
    points: impl Fn() -> I,
    degree: usize,
) -> Option<CurveFit> {
    let d = degree.clamp(1, 3);
    let p_max = points().fold(0.0f64, |m, (p, _)| m.max(p.abs()));
    if p_max == 0.0 {
        return None;
    }
    let basis = |p: f64| {
        let x = p / p_max;
        let mut z = [x, x * x, x * x * x];
        for v in z.iter_mut().skip(d) {
            *v = 0.0;
        }
        Vector3::new(z[0], z[1], z[2])
    };
    let (mut a, mut b, mut syy, mut n) = (Matrix3::<f64>::zeros(), Vector3::zeros(), 0.0, 0usize);
    for (p, m) in points() {
        let z = basis(p);
        a += z * z.transpose();
        b += z * m;
        syy += m * m;
        n += 1;
    }
    for k in d..3 {
        a[(k, k)] = 1.0;
    }
    let chol = a.cholesky()?;
    let w = chol.solve(&b);
    let inv = chol.inverse();
    // M = Σ w_k (p/p_max)^k = 1000 p Σ c_k p^(k−1): c_k = w_k / (1000 p_max^k).
    let mut coefficients = [0.0; 3];
    let mut scale = [0.0; 3];
    let mut pk = p_max;
    for k in 0..d {
        scale[k] = 1000.0 * pk;
        coefficients[k] = w[k] / scale[k];
        pk *= p_max;
    }
    let mut ss = 0.0;
    for (p, m) in points() {
        let r = m - curve_torque(&coefficients, p);
        ss += r * r;
    }
    let dof = n.saturating_sub(d).max(1) as f64;
    let sigma2 = ss / dof;
    let mut std_errors = [0.0; 3];
    for k in 0..d {
        std_errors[k] = sqrt(sigma2 * inv[(k, k)]) / scale[k];
    }
    let finite = coefficients
        .iter()
        .chain(&std_errors)
        .all(|v| v.is_finite());
    finite.then_some(CurveFit {
        coefficients,
        std_errors,
        r_squared: if syy > 0.0 { 1.0 - ss / syy } else { 0.0 },
        rms_residual: sqrt(ss / n as f64),
        n,
    })
}
