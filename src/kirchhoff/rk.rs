//! The explicit Runge–Kutta steps both exact references integrate with (this planar one and
//! [`crate::spatial`]): one step of `y' = f(s, y)` on a fixed-size state.

#[inline]
fn axpy<const N: usize>(y: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    core::array::from_fn(|i| y[i] + h * k[i])
}

/// One step of the classical explicit Runge–Kutta method of order 4.
#[inline]
pub(crate) fn rk4<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    s: f64,
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = f(s, y);
    let k2 = f(s + 0.5 * h, &axpy(y, 0.5 * h, &k1));
    let k3 = f(s + 0.5 * h, &axpy(y, 0.5 * h, &k2));
    let k4 = f(s + h, &axpy(y, h, &k3));
    core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// One step of Butcher's 7-stage explicit method of order 6 (J. C. Butcher, "On Runge–Kutta
/// processes of high order", J. Austral. Math. Soc. 4, 1964).
#[inline]
pub(crate) fn rk6<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    s: f64,
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = f(s, y);
    let k2 = f(s + h / 3.0, &axpy(y, h / 3.0, &k1));
    let k3 = f(s + 2.0 * h / 3.0, &axpy(y, 2.0 * h / 3.0, &k2));
    let y4 = core::array::from_fn(|i| y[i] + h * (k1[i] / 12.0 + k2[i] / 3.0 - k3[i] / 12.0));
    let k4 = f(s + h / 3.0, &y4);
    let y5 = core::array::from_fn(|i| {
        y[i] + h * (-k1[i] / 16.0 + 9.0 / 8.0 * k2[i] - 3.0 / 16.0 * k3[i] - 3.0 / 8.0 * k4[i])
    });
    let k5 = f(s + h / 2.0, &y5);
    let y6 = core::array::from_fn(|i| {
        y[i] + h * (9.0 / 8.0 * k2[i] - 3.0 / 8.0 * k3[i] - 3.0 / 4.0 * k4[i] + k5[i] / 2.0)
    });
    let k6 = f(s + h / 2.0, &y6);
    let y7 = core::array::from_fn(|i| {
        y[i] + h
            * (9.0 / 44.0 * k1[i] - 9.0 / 11.0 * k2[i] + 63.0 / 44.0 * k3[i] + 18.0 / 11.0 * k4[i]
                - 16.0 / 11.0 * k6[i])
    });
    let k7 = f(s + h, &y7);
    core::array::from_fn(|i| {
        y[i] + h
            * (11.0 / 120.0 * (k1[i] + k7[i]) + 27.0 / 40.0 * (k3[i] + k4[i])
                - 4.0 / 15.0 * (k5[i] + k6[i]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    type Rhs<'a> = &'a dyn Fn(f64, &[f64; 2]) -> [f64; 2];
    type Step = fn(Rhs<'_>, f64, &[f64; 2], f64) -> [f64; 2];

    /// Error at `s = 1` on `n` steps of the non-autonomous `y₀' = cos s` and `y₁' = y₁` from
    /// `(0, 1)` against the exact `(sin 1, e)`.
    fn error(step: Step, n: usize) -> f64 {
        let f = |s: f64, y: &[f64; 2]| [s.cos(), y[1]];
        let h = 1.0 / n as f64;
        let mut y = [0.0, 1.0];
        for i in 0..n {
            y = step(&f, i as f64 * h, &y, h);
        }
        (y[0] - 1f64.sin()).abs().max((y[1] - 1f64.exp()).abs())
    }

    #[test]
    fn steps_converge_at_their_orders() {
        let cases: [(&str, Step, usize, f64); 2] = [
            ("RK4", |f, s, y, h| rk4(f, s, y, h), 16, 4.0),
            ("RK6", |f, s, y, h| rk6(f, s, y, h), 8, 6.0),
        ];
        for (name, step, n, order) in cases {
            let observed = (error(step, n) / error(step, 2 * n)).log2();
            assert!((observed - order).abs() < 0.2, "{name}: order {observed}");
        }
    }
}
