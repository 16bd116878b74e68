//! The statistics of the fits: least-squares lines through the origin and with an
//! intercept, and Student's t quantile for their confidence intervals. Each fit takes its
//! points as a closure that yields them afresh, since it passes over them more than once.

use crate::scalar::sqrt;

/// A straight-line fit `M = a + b P` (the intercept diagnostic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterceptFit {
    /// Slope, m³.
    pub slope_m3: f64,
    /// Intercept, N·m.
    pub intercept_n_m: f64,
    /// Centred `R²`.
    pub r_squared: f64,
    /// Standard error of the slope, m³ (`n − 2` degrees of freedom); `None` with 2 points.
    pub slope_std_error_m3: Option<f64>,
    /// Standard error of the intercept, N·m; `None` with 2 points.
    pub intercept_std_error_n_m: Option<f64>,
}

/// A least-squares line through the origin, `y = b x`.
pub(super) struct OriginFit {
    /// The slope `b = Σxy / Σx²`.
    pub(super) slope: f64,
    /// Uncentred `R² = 1 − SS_res / Σy²` (0 when every `y` is 0).
    pub(super) r_squared: f64,
    /// Standard error of the slope, `√(SS_res / (n − 1) / Σx²)`.
    pub(super) std_error: f64,
    /// Root mean square of the residuals, `√(SS_res / n)`.
    pub(super) rms_residual: f64,
    /// Points.
    pub(super) n: usize,
}

/// Fits `y = b x` to `points`; `None` when `Σx² = 0` (no slope can be fitted).
pub(super) fn fit_through_origin<I: Iterator<Item = (f64, f64)>>(
    points: impl Fn() -> I,
) -> Option<OriginFit> {
    let (mut n, mut sxx, mut sxy, mut syy) = (0usize, 0.0, 0.0, 0.0);
    for (x, y) in points() {
        n += 1;
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    if sxx == 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let mut ss = 0.0;
    for (x, y) in points() {
        let r = y - b * x;
        ss += r * r;
    }
    let nf = n as f64;
    Some(OriginFit {
        slope: b,
        r_squared: if syy > 0.0 { 1.0 - ss / syy } else { 0.0 },
        std_error: sqrt(ss / (nf - 1.0) / sxx),
        rms_residual: sqrt(ss / nf),
        n,
    })
}

/// Fits `y = a + b x` to `points` by ordinary least squares (centred `R²`; standard errors
/// with `n − 2` degrees of freedom, none for 2 points); `None` when every `x` is the same.
pub(super) fn fit_line<I: Iterator<Item = (f64, f64)>>(
    points: impl Fn() -> I,
) -> Option<InterceptFit> {
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (x, y) in points() {
        n += 1;
        sx += x;
        sy += y;
    }
    let nf = n as f64;
    let (xm, ym) = (sx / nf, sy / nf);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in points() {
        sxx += (x - xm) * (x - xm);
        sxy += (x - xm) * (y - ym);
        syy += (y - ym) * (y - ym);
    }
    // Every x the same (or a NaN from overflowing sums): no slope.
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = ym - b * xm;
    let mut ss = 0.0;
    for (x, y) in points() {
        let r = y - a - b * x;
        ss += r * r;
    }
    let (se_b, se_a) = if n > 2 {
        let s2 = ss / (nf - 2.0);
        (
            Some(sqrt(s2 / sxx)),
            Some(sqrt(s2 * (1.0 / nf + xm * xm / sxx))),
        )
    } else {
        (None, None)
    };
    Some(InterceptFit {
        slope_m3: b,
        intercept_n_m: a,
        r_squared: if syy > 0.0 { 1.0 - ss / syy } else { 1.0 },
        slope_std_error_m3: se_b,
        intercept_std_error_n_m: se_a,
    })
}

/// The 97.5 % quantile of Student's t distribution with `dof` degrees of freedom (the
/// half-width factor of a two-sided 95 % interval): a table to 30, then the Cornish–Fisher
/// expansion (error below 1e-4 there). `dof = 0` gives infinity.
pub fn student_t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010,
        2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860, 2.0796, 2.0739,
        2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
    ];
    match dof {
        0 => f64::INFINITY,
        1..=30 => TABLE[dof - 1],
        _ => {
            let z = 1.959_963_985_f64;
            let v = dof as f64;
            let z3 = z * z * z;
            let z5 = z3 * z * z;
            let z7 = z5 * z * z;
            z + (z3 + z) / (4.0 * v)
                + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
                + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        assert_eq!(student_t_975(1), 12.7062);
        // Cornish–Fisher at 40 and 120 dof against tabulated 2.0211 and 1.9799.
        assert!((student_t_975(40) - 2.0211).abs() < 2e-4);
        assert!((student_t_975(120) - 1.9799).abs() < 1e-4);
    }
}
