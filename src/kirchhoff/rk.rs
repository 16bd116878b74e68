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
