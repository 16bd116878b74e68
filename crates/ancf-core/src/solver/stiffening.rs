//! Pressure-dependent flexural rigidity ([EI(P)](crate::model#pressure-dependent-ei)):
//! `EI = ei_n_m2 + k·|P|` per section. The rise `ΔEI = k·|P|` adds `½ ΔEI ∫|r''|² dX` to each
//! of the section's elements: the cubic element's bending matrix (per unit EI) times `ΔEI`.
//! `P` is the section's pressure of its torque (the chamber curve inverted), so the unknowns
//! stay the torques and a column `∂R/∂M` gains `dΔEI/dM · ∂R/∂EI`. `ΔEI` is a load of the
//! assembly's load state, linear like the torques, so load paths interpolate it.

use nalgebra::{Matrix4, RealField, Vector4};

use crate::config::Config;
use crate::robot::MAX_SECTIONS;
use crate::scalar::c;
use crate::tridiag::BlockTridiag;

use super::plates::{far_end, pull_back};
use super::system::{LoadState, Solver};

/// The bending matrix of a cubic Hermite element of length `l` per unit EI (shape indices
/// `r_a, r'_a, r_b, r'_b`; times the 2×2 identity per coordinate).
fn unit_bending<T: RealField + Copy>(l: T) -> [[T; 4]; 4] {
    let k = T::one() / (l * l * l);
    let (a, b, d, e) = (
        c::<T>(12.0) * k,
        c::<T>(6.0) * k * l,
        c::<T>(4.0) * k * l * l,
        c::<T>(2.0) * k * l * l,
    );
    [[a, b, -a, b], [b, d, -b, e], [-a, -b, a, -b], [b, e, -b, d]]
}

/// `ΔEI·B e` on the two nodes of an element and the blocks of `ΔEI·B ⊗ I₂`.
fn bending<T: RealField + Copy>(
    dei: T,
    l: T,
    qa: &Vector4<T>,
    qb: &Vector4<T>,
) -> (Vector4<T>, Vector4<T>, [Matrix4<T>; 3]) {
    let b = unit_bending(l);
    let e = [qa[0], qa[1], qa[2], qa[3], qb[0], qb[1], qb[2], qb[3]];
    let mut g = [T::zero(); 8];
    let mut h = [[T::zero(); 8]; 8];
    for i in 0..4 {
        for j in 0..4 {
            let v = dei * b[i][j];
            g[2 * i] += v * e[2 * j];
            g[2 * i + 1] += v * e[2 * j + 1];
            h[2 * i][2 * j] = v;
            h[2 * i + 1][2 * j + 1] = v;
        }
    }
    let block = |r: usize, s: usize| Matrix4::from_fn(|i, j| h[r + i][s + j]);
    (
        Vector4::new(g[0], g[1], g[2], g[3]),
        Vector4::new(g[4], g[5], g[6], g[7]),
        [block(0, 0), block(0, 4), block(4, 4)],
    )
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// `ΔEI` per section for these torques, N·m².
    pub(crate) fn stiffening(&self, torques: &[T; MAX_SECTIONS]) -> [T; MAX_SECTIONS] {
        let mut out = [T::zero(); MAX_SECTIONS];
        if self.has_stiffening {
            for (i, s) in self.robot.sections().iter().enumerate() {
                out[i] = s.stiffening_of_torque(torques[i]).0;
            }
        }
        out
    }

    /// `st` with other torques (and the rigidity their pressures give).
    pub(crate) fn retorque(&self, st: &LoadState<T>, torques: [T; MAX_SECTIONS]) -> LoadState<T> {
        let mut out = st.with_torques(torques);
        out.stiffening = self.stiffening(&torques);
        out
    }

    /// The load state whose load gradient is the column `∂R/∂M_i` at these torques: a unit
    /// torque and the rise of EI per unit torque.
    pub(crate) fn torque_column(&self, i: usize, torques: &[T; MAX_SECTIONS]) -> LoadState<T> {
        let mut st = LoadState::unit_torque(i);
        if self.has_stiffening {
            st.stiffening[i] = self.robot.sections()[i].stiffening_of_torque(torques[i]).1;
        }
        st
    }

    /// Adds the gradient of the stiffening energy into `out` (entry 0 is node `first`) and,
    /// with `hess`, its Hessian (free-node indexing, `first` = 1).
    pub(crate) fn stiffening_gradient(
        &self,
        q: &Config<T, N>,
        st: &LoadState<T>,
        first: usize,
        out: &mut [Vector4<T>],
        mut hess: Option<&mut BlockTridiag<T, N>>,
    ) {
        for (i, s) in self.robot.sections().iter().enumerate() {
            let dei = st.stiffening[i];
            if dei == T::zero() {
                continue;
            }
            let l = s.element_length_m();
            let (a, b) = self.section_nodes[i];
            for el in a..b {
                let d = self.plate_before(el);
                let qa = &q.q[el];
                let qm = if d != T::zero() { far_end(qa, d) } else { *qa };
                let (gm, gb, [haa, hab, hbb]) = bending(dei, l, &qm, &q.q[el + 1]);
                let (ga, haa, hab) = if d != T::zero() {
                    pull_back(qa, d, &gm, &haa, &hab)
                } else {
                    (gm, haa, hab)
                };
                if let Some(j) = el.checked_sub(first) {
                    out[j] += ga;
                }
                if let Some(j) = (el + 1).checked_sub(first) {
                    out[j] += gb;
                }
                if let Some(k) = hess.as_deref_mut() {
                    // Free-node indexing: node n is entry n − 1; the base node is fixed.
                    if el >= 1 {
                        k.diag[el - 1] += haa;
                        k.upper[el - 1] += hab;
                    }
                    k.diag[el] += hbb;
                }
            }
        }
    }

    /// The stiffening energy `Σ ½ ΔEI eᵀ(B ⊗ I)e`, J.
    pub(crate) fn stiffening_energy(&self, q: &Config<T, N>, st: &LoadState<T>) -> T {
        let mut e = T::zero();
        for (i, s) in self.robot.sections().iter().enumerate() {
            let dei = st.stiffening[i];
            if dei == T::zero() {
                continue;
            }
            let l = s.element_length_m();
            let (a, b) = self.section_nodes[i];
            for el in a..b {
                let d = self.plate_before(el);
                let qa = if d != T::zero() {
                    far_end(&q.q[el], d)
                } else {
                    q.q[el]
                };
                let (ga, gb, _) = bending(dei, l, &qa, &q.q[el + 1]);
                // The energy is quadratic: ½ eᵀ(∂E/∂e).
                e += (ga.dot(&qa) + gb.dot(&q.q[el + 1])) * c(0.5);
            }
        }
        e
    }
}
