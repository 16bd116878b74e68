//! Independent reference solutions that the tests in `tests/` and the accuracy study in
//! `examples/accuracy.rs` compare the ANCF solver against.
//!
//! Nothing here uses the finite-element model: these are closed forms and a high-accuracy
//! shooting solution of the exact (inextensible) elastica.
#![warn(missing_docs)]

pub mod accuracy;
pub mod json;
pub mod kirchhoff;
pub mod mocap;
pub mod spatial;
pub mod study;

/// xorshift64: the reference tests' tiny deterministic generator (the core's own tests carry
/// the same one in `crates/ancf-core/tests/common`, since a published crate cannot reach this
/// one).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from any seed (scrambled, never the all-zero state).
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// A generator starting from exactly this (non-zero) state.
    pub fn from_state(state: u64) -> Self {
        Rng(state.max(1))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in [−1, 1).
    pub fn sym(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A point of the plane, m.
pub type Point = (f64, f64);

/// Tip of a weightless, inextensible rod of length `l` clamped at the origin along +x, bent by
/// a pure end moment into a circular arc turning by `angle_rad` (counter-clockwise positive).
pub fn arc_tip(l: f64, angle_rad: f64) -> Point {
    if angle_rad.abs() < 1e-12 {
        return (l, 0.0);
    }
    let r = l / angle_rad;
    (r * angle_rad.sin(), r * (1.0 - angle_rad.cos()))
}

/// Tip deflection of a cantilever under a uniform load `w` (N/m), small-deflection theory:
/// `w L⁴ / (8 EI)`.
pub fn uniform_load_deflection(w: f64, l: f64, ei: f64) -> f64 {
    w * l.powi(4) / (8.0 * ei)
}

/// Tip deflection of a cantilever under a tip load `p` (N), small-deflection theory:
/// `P L³ / (3 EI)`.
pub fn tip_load_deflection(p: f64, l: f64, ei: f64) -> f64 {
    p * l.powi(3) / (3.0 * ei)
}

/// The exact large-deflection elastica of a weightless, inextensible cantilever clamped
/// horizontally at the origin (along +x) with a downward tip load, for the load parameter
/// `k = P L² / EI`. Returns the tip `(x, y)` for unit length (multiply by `L`) and the tip
/// angle, rad.
///
/// With `θ(s)` the tangent angle, equilibrium of the part beyond `s` gives
/// `EI θ'' = P cos θ`, `θ(0) = 0`, `θ'(L) = 0`. It is solved by shooting on `θ'(0)` with a
/// 4th-order Runge–Kutta integration of 20 000 steps and bisection to machine precision; the
/// first root next to zero is the primary (stable) branch.
pub fn elastica_tip_load(k: f64) -> (f64, f64, f64) {
    let end = |kappa0: f64| integrate(k, kappa0, 20_000);
    // θ'(0) lies in [−k, 0] (the moment at the clamp is at most P·L).
    let n = 400;
    let mut lo = 0.0;
    let mut f_lo = end(0.0).3;
    let mut hi = f64::NAN;
    for i in 1..=n {
        let kappa = -k * i as f64 / n as f64;
        let f = end(kappa).3;
        if f.signum() != f_lo.signum() {
            hi = kappa;
            break;
        }
        lo = kappa;
        f_lo = f;
    }
    assert!(hi.is_finite(), "no elastica root bracketed for k = {k}");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        let f = end(mid).3;
        if f.signum() == f_lo.signum() {
            lo = mid;
            f_lo = f;
        } else {
            hi = mid;
        }
    }
    let (x, y, th, _) = end(0.5 * (lo + hi));
    (x, y, th)
}

/// Integrates `θ'' = k cos θ`, `x' = cos θ`, `y' = sin θ` over unit length from
/// `θ = 0, θ' = kappa0`; returns `(x, y, θ, θ')` at the end.
fn integrate(k: f64, kappa0: f64, steps: usize) -> (f64, f64, f64, f64) {
    let h = 1.0 / steps as f64;
    let f = |s: [f64; 4]| [s[1], k * s[0].cos(), s[0].cos(), s[0].sin()];
    // State order: θ, θ', x, y.
    let mut s = [0.0, kappa0, 0.0, 0.0];
    for _ in 0..steps {
        let k1 = f(s);
        let k2 = f(add(s, k1, 0.5 * h));
        let k3 = f(add(s, k2, 0.5 * h));
        let k4 = f(add(s, k3, h));
        for i in 0..4 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    (s[2], s[3], s[0], s[1])
}

fn add(s: [f64; 4], d: [f64; 4], h: f64) -> [f64; 4] {
    [
        s[0] + h * d[0],
        s[1] + h * d[1],
        s[2] + h * d[2],
        s[3] + h * d[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastica_small_load_matches_linear_theory() {
        // k = 1e-4: deflection k/3 (unit length), the nonlinear correction is O(k³).
        let (x, y, _) = elastica_tip_load(1e-4);
        assert!((y + 1e-4 / 3.0).abs() < 1e-10, "{y}");
        assert!((x - 1.0).abs() < 1e-8);
    }

    #[test]
    fn elastica_matches_published_values() {
        // Mattiasson (1981), Int. J. Numer. Meth. Eng. 17, Table 1: horizontal (u) and
        // vertical (v) tip displacements over L of the tip-loaded elastica.
        for (k, u, v) in [
            (1.0, 0.05643, 0.30172),
            (2.0, 0.16064, 0.49346),
            (5.0, 0.38763, 0.71379),
            (10.0, 0.55500, 0.81061),
        ] {
            let (x, y, _) = elastica_tip_load(k);
            assert!((1.0 - x - u).abs() < 1e-5, "k = {k}: u = {}", 1.0 - x);
            assert!((-y - v).abs() < 1e-5, "k = {k}: v = {}", -y);
        }
    }

    #[test]
    fn arc_closes_at_full_turn() {
        let (x, y) = arc_tip(1.0, 2.0 * std::f64::consts::PI);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
    }
}
