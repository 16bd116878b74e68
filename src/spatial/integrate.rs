//! The ODE of the rod with its variational equations, and the fixed-step integrators (the
//! planar reference's explicit Runge–Kutta steps, [`crate::kirchhoff::rk`]).

use super::algebra::{
    add, column, cross, dot, mat_t_vec, mat_vec, quat_to_matrix, scale, sub, Mat3, Vec3,
};
use super::Integrator;
use crate::kirchhoff::rk::{rk4, rk6};

/// State of a forward shot: `r (0..3), q (3..7), n (7..10), m (10..13)`, then six variational
/// columns `(η, δn, δm)` of 9 numbers each, for the unknowns `n(0)` and `m(0)`.
pub(super) const FWD: usize = 13 + 6 * 9;
/// State of the backward stability shot: the 13 of the equilibrium, then three Jacobi
/// columns `(η, δm)` of 6 numbers each.
pub(super) const BWD: usize = 13 + 3 * 6;

/// One flexible part with the load factor applied to gravity.
#[derive(Clone, Copy, Debug)]
pub(super) struct Flex {
    pub(super) len: f64,
    pub(super) ei: f64,
    pub(super) gj: f64,
    /// Preferred body curvature, 1/m.
    pub(super) u_hat: Vec3,
    /// Distributed weight per length `ρ g λ`, N/m.
    pub(super) f: Vec3,
}

#[inline]
pub(super) fn v3(y: &[f64], i: usize) -> Vec3 {
    [y[i], y[i + 1], y[i + 2]]
}

#[inline]
pub(super) fn put(y: &mut [f64], i: usize, v: Vec3) {
    y[i..i + 3].copy_from_slice(&v);
}

impl Flex {
    /// `B v = R K⁻¹ Rᵀ v`.
    fn compliance(&self, r: &Mat3, v: Vec3) -> Vec3 {
        let b = mat_t_vec(r, v);
        mat_vec(r, [b[0] / self.ei, b[1] / self.ei, b[2] / self.gj])
    }

    /// The equilibrium part of the right-hand side, writing `y'[0..13]`; returns `R`.
    fn rhs_base(&self, y: &[f64], d: &mut [f64]) -> Mat3 {
        let q = [y[3], y[4], y[5], y[6]];
        let r = quat_to_matrix(&q);
        let m = v3(y, 10);
        let n = v3(y, 7);
        let mb = mat_t_vec(&r, m);
        let u = [
            self.u_hat[0] + mb[0] / self.ei,
            self.u_hat[1] + mb[1] / self.ei,
            self.u_hat[2] + mb[2] / self.gj,
        ];
        let d3 = column(&r, 2);
        put(d, 0, d3);
        // q' = ½ q ⊗ (0, u).
        let v = [q[1], q[2], q[3]];
        let vu = cross(v, u);
        d[3] = -0.5 * dot(v, u);
        d[4] = 0.5 * (q[0] * u[0] + vu[0]);
        d[5] = 0.5 * (q[0] * u[1] + vu[1]);
        d[6] = 0.5 * (q[0] * u[2] + vu[2]);
        put(d, 7, scale(-1.0, self.f));
        put(d, 10, cross(n, d3));
        r
    }

    pub(super) fn rhs_fwd(&self, y: &[f64; FWD]) -> [f64; FWD] {
        let mut d = [0.0; FWD];
        let r = self.rhs_base(y, &mut d);
        let d3 = column(&r, 2);
        let m = v3(y, 10);
        let n = v3(y, 7);
        for c in 0..6 {
            let o = 13 + 9 * c;
            let eta = v3(y, o);
            let dn = v3(y, o + 3);
            let dm = v3(y, o + 6);
            put(&mut d, o, self.compliance(&r, sub(dm, cross(eta, m))));
            put(&mut d, o + 6, add(cross(n, cross(eta, d3)), cross(dn, d3)));
        }
        d
    }

    pub(super) fn rhs_bwd(&self, y: &[f64; BWD]) -> [f64; BWD] {
        let mut d = [0.0; BWD];
        let r = self.rhs_base(y, &mut d);
        let d3 = column(&r, 2);
        let m = v3(y, 10);
        let n = v3(y, 7);
        for c in 0..3 {
            let o = 13 + 6 * c;
            let eta = v3(y, o);
            let dm = v3(y, o + 3);
            put(&mut d, o, self.compliance(&r, sub(dm, cross(eta, m))));
            put(&mut d, o + 3, cross(n, cross(eta, d3)));
        }
        d
    }
}

pub(super) fn step<const N: usize>(
    integrator: Integrator,
    f: &impl Fn(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    match integrator {
        // The right-hand side does not depend on `s` explicitly (the distributed load is
        // uniform per part).
        Integrator::Rk6 => rk6(|_, y| f(y), 0.0, y, h),
        Integrator::Rk4 => rk4(|_, y| f(y), 0.0, y, h),
    }
}
