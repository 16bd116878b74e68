//! Building blocks for an exp-based fourth-order Magnus link (issue 14): the closed-form
//! `exp` of SO(3) and SE(3), the SO(3) left Jacobian `J(ω)` (the `dexp` of the chain's
//! variations) and its directional derivative, and the two-point Gauss–Legendre Magnus
//! generator of one link of the Kirchhoff chain `R' = R [u]ₓ`, `r' = R e₃`.
//!
//! [`super::solver`]'s chain is made of these links: it uses [`magnus_link`],
//! [`coefficients`] and [`second_coefficients`] (the tangent needs `J`'s second derivative
//! through the position increment `J(Ω_u) Ω_v`). Everything is tested on its own against a
//! fine RK4 integration of the same ODE, the closed-form arc and finite differences; the
//! solver's residual and tangent are checked against finite differences in
//! `tests/spatial.rs`.
//!
//! One link of length `h` with body strain `u(s)` sampled at the Gauss points
//! `s± = h/2 (1 ± 1/√3)` is the SE(3) twist `ξ = (u, e₃)` integrated by the fourth-order Magnus
//! step `Ω = h/2 (ξ₋ + ξ₊) + √3/12 h² [ξ₋, ξ₊]`, with the se(3) bracket
//! `[(u₁, v₁), (u₂, v₂)] = (u₁ × u₂, u₁ × v₂ − u₂ × v₁)`; the link's transform is
//! `exp(Ω)`: rotation `exp([Ω_u]ₓ)`, position increment `J(Ω_u) Ω_v` in the link's start
//! frame. A constant strain (a circular arc or helix) is integrated exactly.
#![cfg_attr(not(test), allow(dead_code))]

use nalgebra::{Matrix3, RealField, Vector3};

use crate::scalar::c;

/// Below this `θ²` the coefficient functions use their Taylor series: the closed forms lose
/// digits to cancellation (`θ − sin θ`, and more so their derivatives) for small angles.
const SERIES_BELOW: f64 = 1.0;
/// Series terms: the first omitted one is below `1/19! < 10⁻¹⁶` at `θ² < 1`.
const SERIES_TERMS: usize = 8;

/// `1/n!`.
#[cfg(test)]
fn inv_factorial(n: usize) -> f64 {
    let mut f = 1.0;
    for k in 2..=n {
        f *= k as f64;
    }
    1.0 / f
}

// Taylor coefficients in `x = θ²` (exact rationals rounded; checked against `1/n!` in the
// tests): `a = Σ (−1)ᵏ xᵏ/(2k+1)!`, `b = Σ (−1)ᵏ xᵏ/(2k+2)!`, `c = Σ (−1)ᵏ xᵏ/(2k+3)!`,
// `b₁ = (a − 2b)/x`, `c₁ = (b − 3c)/x`.
const A_SERIES: [f64; SERIES_TERMS] = [
    1.0,
    -0.16666666666666666,
    0.008333333333333333,
    -0.0001984126984126984,
    2.7557319223985893e-06,
    -2.505210838544172e-08,
    1.6059043836821613e-10,
    -7.647163731819816e-13,
];
const B_SERIES: [f64; SERIES_TERMS] = [
    0.5,
    -0.041666666666666664,
    0.001388888888888889,
    -2.48015873015873e-05,
    2.755731922398589e-07,
    -2.08767569878681e-09,
    1.1470745597729725e-11,
    -4.779477332387385e-14,
];
const C_SERIES: [f64; SERIES_TERMS] = [
    0.16666666666666666,
    -0.008333333333333333,
    0.0001984126984126984,
    -2.7557319223985893e-06,
    2.505210838544172e-08,
    -1.6059043836821613e-10,
    7.647163731819816e-13,
    -2.8114572543455206e-15,
];
const B1_SERIES: [f64; SERIES_TERMS] = [
    -0.08333333333333333,
    0.005555555555555556,
    -0.00014880952380952382,
    2.204585537918871e-06,
    -2.08767569878681e-08,
    1.376489471727567e-10,
    -6.691268265342339e-13,
    2.499073114973796e-15,
];
const C1_SERIES: [f64; SERIES_TERMS] = [
    -0.016666666666666666,
    0.0007936507936507937,
    -1.6534391534391536e-05,
    2.0041686708353376e-07,
    -1.6059043836821615e-09,
    9.17659647818378e-12,
    -3.936040156083729e-14,
    1.3153016394598927e-16,
];

/// The coefficients of `exp` and `J` at `θ² = x`: `a = sin θ / θ`, `b = (1 − cos θ)/θ²`,
/// `c = (θ − sin θ)/θ³`, and of their derivatives `b₁ = b'(θ)/θ = (a − 2b)/θ²`,
/// `c₁ = c'(θ)/θ = (b − 3c)/θ²`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients<T> {
    /// `sin θ / θ`.
    pub a: T,
    /// `(1 − cos θ) / θ²`.
    pub b: T,
    /// `(θ − sin θ) / θ³`.
    pub c: T,
    /// `b'(θ) / θ`.
    pub b1: T,
    /// `c'(θ) / θ`.
    pub c1: T,
}

/// `Σ tableₖ xᵏ` by Horner.
#[inline(always)]
fn series<T: RealField + Copy>(table: &[f64; SERIES_TERMS], x: T) -> T {
    let mut acc = T::zero();
    for &t in table.iter().rev() {
        acc = acc * x + c::<T>(t);
    }
    acc
}

/// [`Coefficients`] of the rotation vector `w` (inlined: a caller that reads only `a, b, c`
/// does not pay for the derivatives).
#[inline(always)]
pub(crate) fn coefficients<T: RealField + Copy>(w: &Vector3<T>) -> Coefficients<T> {
    let x = w.norm_squared();
    if x < c::<T>(SERIES_BELOW) {
        Coefficients {
            a: series(&A_SERIES, x),
            b: series(&B_SERIES, x),
            c: series(&C_SERIES, x),
            b1: series(&B1_SERIES, x),
            c1: series(&C1_SERIES, x),
        }
    } else {
        let t = x.sqrt();
        let half = (t * c::<T>(0.5)).sin();
        let a = t.sin() / t;
        // 1 − cos θ = 2 sin²(θ/2), without cancellation.
        let b = c::<T>(2.0) * half * half / x;
        let cc = (T::one() - a) / x;
        Coefficients {
            a,
            b,
            c: cc,
            b1: (a - c::<T>(2.0) * b) / x,
            c1: (b - c::<T>(3.0) * cc) / x,
        }
    }
}

/// `b₂ = b₁'(θ)/θ = (a₁ − 4b₁)/θ²` (with `a₁ = a'(θ)/θ = (cos θ − a)/θ²`) and
/// `c₂ = c₁'(θ)/θ = (b₁ − 5c₁)/θ²` of the second derivative of `J`.
pub(crate) fn second_coefficients<T: RealField + Copy>(
    w: &Vector3<T>,
    k: &Coefficients<T>,
) -> (T, T) {
    let x = w.norm_squared();
    if x < c::<T>(SERIES_BELOW) {
        // d/dθ / θ = 2 d/dx of a series in x.
        let (mut b2, mut c2) = (T::zero(), T::zero());
        for j in (1..SERIES_TERMS).rev() {
            let m = c::<T>(2.0 * j as f64);
            b2 = b2 * x + m * c::<T>(B1_SERIES[j]);
            c2 = c2 * x + m * c::<T>(C1_SERIES[j]);
        }
        (b2, c2)
    } else {
        let a1 = (x.sqrt().cos() - k.a) / x;
        (
            (a1 - c::<T>(4.0) * k.b1) / x,
            (k.b1 - c::<T>(5.0) * k.c1) / x,
        )
    }
}

/// `exp([w]ₓ) = I + a [w]ₓ + b [w]ₓ²` (Rodrigues).
pub(crate) fn exp_so3<T: RealField + Copy>(w: &Vector3<T>) -> Matrix3<T> {
    let k = coefficients(w);
    let p = w.cross_matrix();
    Matrix3::identity() + p * k.a + p * p * k.b
}

/// The left Jacobian `J(w) = I + b [w]ₓ + c [w]ₓ² = ∫₀¹ exp(t [w]ₓ) dt`:
/// `exp([w + δw]ₓ) = exp([J(w) δw]ₓ) exp([w]ₓ)` to first order, and `exp([w]ₓ) = I +
/// [w]ₓ J(w)`. Its transpose `J(−w)` is the right (body-frame) Jacobian.
pub(crate) fn left_jacobian<T: RealField + Copy>(w: &Vector3<T>) -> Matrix3<T> {
    let k = coefficients(w);
    let p = w.cross_matrix();
    Matrix3::identity() + p * k.b + p * p * k.c
}

/// The derivative of [`left_jacobian`] at `w` in the direction `v`:
/// `b₁ (w·v) [w]ₓ + b [v]ₓ + c₁ (w·v) [w]ₓ² + c ([v]ₓ[w]ₓ + [w]ₓ[v]ₓ)`.
pub(crate) fn left_jacobian_derivative<T: RealField + Copy>(
    w: &Vector3<T>,
    v: &Vector3<T>,
) -> Matrix3<T> {
    let k = coefficients(w);
    let (p, q) = (w.cross_matrix(), v.cross_matrix());
    let wv = w.dot(v);
    p * (k.b1 * wv) + q * k.b + p * p * (k.c1 * wv) + (q * p + p * q) * k.c
}

/// The second derivative of [`left_jacobian`] at `w` in the directions `v` and `z` (the
/// tangent of a chain whose residual uses [`left_jacobian_derivative`]).
pub(crate) fn left_jacobian_second_derivative<T: RealField + Copy>(
    w: &Vector3<T>,
    v: &Vector3<T>,
    z: &Vector3<T>,
) -> Matrix3<T> {
    let k = coefficients(w);
    let (b2, c2) = second_coefficients(w, &k);
    let (p, q, r) = (w.cross_matrix(), v.cross_matrix(), z.cross_matrix());
    let (wv, wz, zv) = (w.dot(v), w.dot(z), z.dot(v));
    let pp = p * p;
    p * (b2 * wz * wv + k.b1 * zv)
        + r * (k.b1 * wv)
        + q * (k.b1 * wz)
        + pp * (c2 * wz * wv + k.c1 * zv)
        + (r * p + p * r) * (k.c1 * wv)
        + (q * p + p * q) * (k.c1 * wz)
        + (q * r + r * q) * k.c
}

/// The SE(3) exponential of the twist `(ω, v)`: rotation `exp([ω]ₓ)` and translation
/// `J(ω) v`.
pub(crate) fn exp_se3<T: RealField + Copy>(
    omega: &Vector3<T>,
    v: &Vector3<T>,
) -> (Matrix3<T>, Vector3<T>) {
    let k = coefficients(omega);
    let p = omega.cross_matrix();
    let pp = p * p;
    let rot = Matrix3::identity() + p * k.a + pp * k.b;
    let jac = Matrix3::identity() + p * k.b + pp * k.c;
    (rot, jac * v)
}

/// The fourth-order Magnus generator `(Ω_u, Ω_v)` of one link of length `h` whose strain is
/// `u₋`, `u₊` at its Gauss points `h/2 (1 ∓ 1/√3)`; the tangent is `e₃` throughout (an
/// inextensible, unsheared rod).
pub(crate) fn magnus_link<T: RealField + Copy>(
    u_minus: &Vector3<T>,
    u_plus: &Vector3<T>,
    h: T,
) -> (Vector3<T>, Vector3<T>) {
    let half = h * c::<T>(0.5);
    // √3 / 12.
    let k = h * h * c::<T>(0.144_337_567_297_406_43);
    let e3 = Vector3::z();
    let omega_u = (u_minus + u_plus) * half + u_minus.cross(u_plus) * k;
    let omega_v = e3 * h + (u_minus - u_plus).cross(&e3) * k;
    (omega_u, omega_v)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;

    type V = Vector3<f64>;
    type M = Matrix3<f64>;

    /// The matrix exponential by its power series (independent of Rodrigues).
    fn exp_series(w: &V) -> M {
        let p = w.cross_matrix();
        let mut term = M::identity();
        let mut sum = M::identity();
        for k in 1..60 {
            term = term * p / k as f64;
            sum += term;
        }
        sum
    }

    /// `∫₀¹ exp(t[w]ₓ) dt` by the series `Σ [w]ₓᵏ/(k+1)!`.
    fn jac_series(w: &V) -> M {
        let p = w.cross_matrix();
        let mut term = M::identity();
        let mut sum = M::identity();
        for k in 1..60 {
            term = term * p / (k + 1) as f64;
            sum += term;
        }
        sum
    }

    const VECTORS: [[f64; 3]; 6] = [
        [0.0, 0.0, 0.0],
        [1e-9, -2e-9, 3e-9],
        [0.01, 0.02, -0.03],
        [0.3, -0.5, 0.7],
        [0.6, 0.5, 0.4],
        [1.5, -2.0, 0.5],
    ];

    #[test]
    fn exp_and_jacobian_match_power_series_on_both_sides_of_the_series_switch() {
        for w in VECTORS.iter().map(|v| V::new(v[0], v[1], v[2])) {
            let e = (exp_so3(&w) - exp_series(&w)).amax();
            let j = (left_jacobian(&w) - jac_series(&w)).amax();
            assert!(e < 1e-14 && j < 1e-14, "w = {w:?}: exp {e:e}, J {j:e}");
            let r = exp_so3(&w);
            assert!((r.transpose() * r - M::identity()).amax() < 1e-14);
            // exp = I + [w]ₓ J.
            assert!((r - M::identity() - w.cross_matrix() * left_jacobian(&w)).amax() < 1e-14);
        }
    }

    #[test]
    fn series_tables_are_the_factorial_series() {
        for k in 0..SERIES_TERMS {
            let sg = if k % 2 == 0 { 1.0 } else { -1.0 };
            let f = inv_factorial;
            let want = [
                sg * f(2 * k + 1),
                sg * f(2 * k + 2),
                sg * f(2 * k + 3),
                -sg * (f(2 * k + 3) - 2.0 * f(2 * k + 4)),
                -sg * (f(2 * k + 4) - 3.0 * f(2 * k + 5)),
            ];
            let got = [
                A_SERIES[k],
                B_SERIES[k],
                C_SERIES[k],
                B1_SERIES[k],
                C1_SERIES[k],
            ];
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() <= 1e-15 * w.abs(), "k = {k}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn left_jacobian_is_the_derivative_of_exp_by_finite_differences() {
        let h = 1e-6;
        for w in VECTORS.iter().map(|v| V::new(v[0], v[1], v[2])) {
            let jac = left_jacobian(&w);
            for i in 0..3 {
                let mut d = V::zeros();
                d[i] = h;
                // (exp(w + d) − exp(w − d)) exp(w)ᵀ / 2h = [J eᵢ]ₓ.
                let fd =
                    (exp_so3(&(w + d)) - exp_so3(&(w - d))) * exp_so3(&w).transpose() / (2.0 * h);
                let want = jac.column(i).into_owned().cross_matrix();
                assert!((fd - want).amax() < 1e-8, "w = {w:?}, i = {i}");
            }
        }
    }

    #[test]
    fn jacobian_derivative_matches_finite_differences_of_the_jacobian() {
        let h = 1e-6;
        let v = V::new(0.3, -0.7, 0.2);
        for w in VECTORS.iter().map(|v| V::new(v[0], v[1], v[2])) {
            let fd = (left_jacobian(&(w + v * h)) - left_jacobian(&(w - v * h))) / (2.0 * h);
            let err = (left_jacobian_derivative(&w, &v) - fd).amax();
            assert!(err < 1e-8, "w = {w:?}: {err:e}");
        }
        // The second derivative against differences of the first.
        let z = V::new(-0.4, 0.1, 0.9);
        for w in VECTORS.iter().map(|v| V::new(v[0], v[1], v[2])) {
            let fd = (left_jacobian_derivative(&(w + z * h), &v)
                - left_jacobian_derivative(&(w - z * h), &v))
                / (2.0 * h);
            let err = (left_jacobian_second_derivative(&w, &v, &z) - fd).amax();
            assert!(err < 1e-8, "w = {w:?}: second {err:e}");
        }
        // Either side of the series switch agrees with the closed form to rounding.
        let below = V::new(0.0, 0.0, 0.999_999_99);
        let above = V::new(0.0, 0.0, 1.000_000_01);
        let (kb, ka) = (coefficients(&below), coefficients(&above));
        for (x, y) in [
            (kb.a, ka.a),
            (kb.b, ka.b),
            (kb.c, ka.c),
            (kb.b1, ka.b1),
            (kb.c1, ka.c1),
            (
                second_coefficients(&below, &kb).0,
                second_coefficients(&above, &ka).0,
            ),
            (
                second_coefficients(&below, &kb).1,
                second_coefficients(&above, &ka).1,
            ),
        ] {
            assert!((x - y).abs() < 1e-7, "{x} vs {y}");
        }
    }

    /// `(R, r)` of the rod `R' = R[u]ₓ`, `r' = R e₃` over `[0, L]` by RK4 with `n` steps.
    fn rk4(u: &dyn Fn(f64) -> V, l: f64, n: usize) -> (M, V) {
        let f = |s: f64, rot: &M| -> (M, V) { (rot * u(s).cross_matrix(), rot * V::z()) };
        let (mut rot, mut r) = (M::identity(), V::zeros());
        let h = l / n as f64;
        for i in 0..n {
            let s = i as f64 * h;
            let (k1, l1) = f(s, &rot);
            let (k2, l2) = f(s + h / 2.0, &(rot + k1 * (h / 2.0)));
            let (k3, l3) = f(s + h / 2.0, &(rot + k2 * (h / 2.0)));
            let (k4, l4) = f(s + h, &(rot + k3 * h));
            rot += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            r += (l1 + l2 * 2.0 + l3 * 2.0 + l4) * (h / 6.0);
        }
        (rot, r)
    }

    /// The same rod by `n` Magnus links.
    fn magnus(u: &dyn Fn(f64) -> V, l: f64, n: usize) -> (M, V) {
        let (mut rot, mut r) = (M::identity(), V::zeros());
        let h = l / n as f64;
        let g = 0.5 / 3f64.sqrt();
        for i in 0..n {
            let s = i as f64 * h;
            let (wu, wv) = magnus_link(&u(s + h * (0.5 - g)), &u(s + h * (0.5 + g)), h);
            let (dr, dp) = exp_se3(&wu, &wv);
            r += rot * dp;
            rot *= dr;
        }
        (rot, r)
    }

    #[test]
    fn constant_strain_is_exact_on_an_arc_and_a_helix() {
        // 5 rad (286°, not closing on itself) in 4 links against the circle
        // `r = ((cos φ − 1)/κ, sin φ/κ)` in the `e₂, e₃` plane, `φ = κ s`.
        let (l, phi) = (0.3, 5.0);
        let k = phi / l;
        let u = |_: f64| V::new(k, 0.0, 0.0);
        let (rot, r) = magnus(&u, l, 4);
        let want = V::new(0.0, (phi.cos() - 1.0) / k, phi.sin() / k);
        assert!((r - want).norm() < 1e-15, "{r:?} vs {want:?}");
        assert!((rot - exp_series(&V::new(phi, 0.0, 0.0))).amax() < 1e-14);
        // A helix (constant strain (κ, 0, τ)) in 3 links against RK4.
        let (kappa, tau) = (10.0, 4.0);
        let u = |_: f64| V::new(kappa, 0.0, tau);
        let (rot, r) = magnus(&u, l, 3);
        let (rot_ref, r_ref) = rk4(&u, l, 4000);
        assert!((r - r_ref).norm() < 1e-13 && (rot - rot_ref).amax() < 1e-12);
    }

    #[test]
    fn polynomial_strain_converges_at_fourth_order_to_the_rk4_reference() {
        // A cubic strain like the solver's Legendre series, bending ~2 turns in 3-D.
        let l = 0.25;
        let u = |s: f64| {
            let x = 2.0 * s / l - 1.0;
            V::new(
                20.0 + 8.0 * x - 6.0 * x * x,
                -10.0 + 5.0 * x * x * x,
                3.0 - 4.0 * x,
            )
        };
        let (rot_ref, r_ref) = rk4(&u, l, 20_000);
        let err = |n: usize| {
            let (rot, r) = magnus(&u, l, n);
            (r - r_ref).norm() + l * (rot - rot_ref).amax()
        };
        let (e8, e16, e32) = (err(8), err(16), err(32));
        // Halving the link divides the error by ~16.
        for (a, b) in [(e8, e16), (e16, e32)] {
            let ratio = a / b;
            assert!(
                (12.0..20.0).contains(&ratio),
                "ratio {ratio} ({a:e} → {b:e})"
            );
        }
        // 16 links (the size the solver would use) are well inside 1e-3 L.
        assert!(e16 < 1e-4 * l, "{e16:e}");
        // Against today's chain (8 links of Yoshida's triple jump of Cayley steps, 48 joint
        // rotations): 16 exps are more accurate.
        let e_cayley = {
            let (rot, r) = cayley_chain(&u, l, 8, false);
            (r - r_ref).norm() + l * (rot - rot_ref).amax()
        };
        std::println!("magnus 8/16/32: {e8:e} {e16:e} {e32:e}; cayley-yoshida 8: {e_cayley:e}");
        assert!(e16 < e_cayley, "{e16:e} vs {e_cayley:e}");
    }

    #[test]
    fn magnus_beats_exp_joints_beats_cayley_joints_at_equal_links() {
        let l = 0.25;
        let k = 5.0 / l;
        let arc = |_: f64| V::new(k, 0.0, 0.0);
        let poly = |s: f64| {
            let x = 2.0 * s / l - 1.0;
            V::new(
                20.0 + 8.0 * x - 6.0 * x * x,
                -10.0 + 5.0 * x * x * x,
                3.0 - 4.0 * x,
            )
        };
        for (name, u) in [("arc", &arc as &dyn Fn(f64) -> V), ("poly", &poly)] {
            let (rr, pr) = rk4(u, l, 20_000);
            for n in [4, 8, 16] {
                let e = |(rot, r): (M, V)| (r - pr).norm() / l + (rot - rr).amax();
                let (cay, ex, mag) = (
                    e(cayley_chain(u, l, n, false)),
                    e(cayley_chain(u, l, n, true)),
                    e(magnus(u, l, n)),
                );
                std::println!("{name} n={n}: cayley {cay:e} exp-joints {ex:e} magnus {mag:e}");
                // At equal links: exp joints beat Cayley joints, and Magnus beats both.
                assert!(mag < ex && ex < cay, "{name} n={n}");
            }
        }
    }

    /// The solver's present chain: `n` links, each Yoshida's triple jump of the Cayley
    /// half-turn / straight / half-turn step.
    fn cayley_chain(u: &dyn Fn(f64) -> V, l: f64, n: usize, use_exp: bool) -> (M, V) {
        let cay = |p: &V| {
            let h = p.cross_matrix();
            M::identity() + (h + h * h * 0.5) * (4.0 / (4.0 + p.norm_squared()))
        };
        let g1 = 1.0 / (2.0 - 2f64.powf(1.0 / 3.0));
        let g2 = 1.0 - 2.0 * g1;
        let (mut rot, mut r) = (M::identity(), V::zeros());
        let h = l / n as f64;
        for i in 0..n {
            let mut s = i as f64 * h;
            for len in [g1 * h, g2 * h, g1 * h] {
                let psi = u(s + len / 2.0) * (len / 2.0);
                let turn = if use_exp { exp_so3(&psi) } else { cay(&psi) };
                rot *= turn;
                r += rot * V::z() * len;
                rot *= turn;
                s += len;
            }
        }
        (rot, r)
    }
}
