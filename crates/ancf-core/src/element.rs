//! The planar cubic Hermite cable element ([shape functions](crate::model#node-coordinates-and-shape-functions) and [energy](crate::model#energy-and-equilibrium) of the model page): energy, gradient and Hessian,
//! all analytic.
//!
//! An element joins nodes `a` and `b`; its coordinates are `e = [r_a, r'_a, r_b, r'_b]`
//! (8 numbers, two nodes of `[x, y, x', y']`). With `ξ = X / l`,
//! `r(X) = s1 r_a + s2 r'_a + s3 r_b + s4 r'_b`, `s1 = 1 − 3ξ² + 2ξ³`,
//! `s2 = l (ξ − 2ξ² + ξ³)`, `s3 = 3ξ² − 2ξ³`, `s4 = l (ξ³ − ξ²)`.
//!
//! Its energy is `½∫ EA ε² + EI |r''|² dX + ∫ w y dX` with Green strain
//! `ε = ½ (r'·r' − 1)` and `w = ρ g` the weight per length. Bending is quadratic in `e`
//! (a constant matrix), gravity linear, and the axial term quartic: 5-point Gauss quadrature
//! integrates `ε²` (degree 8 in ξ) exactly.

#[cfg(feature = "kernels")]
use nalgebra::SVector;
use nalgebra::{RealField, SMatrix, Vector2, Vector4};

use crate::element_accurate::{AccurateTables, Expanded, Reference};
use crate::formulation::Formulation;
use crate::scalar::c;

/// Gauss–Legendre abscissae on `[0, 1]` (5 points).
const GAUSS_X: [f64; 5] = [
    0.046_910_077_030_668,
    0.230_765_344_947_158_5,
    0.5,
    0.769_234_655_052_841_5,
    0.953_089_922_969_332,
];
/// Gauss–Legendre weights on `[0, 1]` (5 points), summing to 1.
const GAUSS_W: [f64; 5] = [
    0.118_463_442_528_094_5,
    0.239_314_335_249_683_2,
    0.284_444_444_444_444_4,
    0.239_314_335_249_683_2,
    0.118_463_442_528_094_5,
];

/// Index of the pair `(i, j)` of shape indices in a packed symmetric 4×4 matrix.
const PAIR: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]];

/// The material and geometry one element needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementParams<T> {
    /// Reference length `l`, m.
    pub length_m: T,
    /// Flexural rigidity, N·m².
    pub ei_n_m2: T,
    /// Axial rigidity, N.
    pub ea_n: T,
    /// Weight per length `ρ g`, N/m (acting along −y).
    pub weight_n_m: T,
}

/// Precomputed, configuration-independent element data: what one Newton iteration reuses.
#[derive(Clone, Copy, Debug)]
pub struct ElementTables<T> {
    /// Bending matrix per shape index (multiply by the 2×2 identity for the 8×8 matrix).
    bend: [[T; 4]; 4],
    /// `∂ r'/∂ d_i` at each Gauss point, times nothing (the shape derivatives).
    dshape: [[T; 4]; 5],
    /// `EA · w_g · l` per Gauss point.
    axial_weight: [T; 5],
    /// `EA · w_g · l · n_i n_j` per Gauss point, upper triangle packed as [`PAIR`].
    pairs: [[T; 10]; 5],
    /// Gravity energy gradient on the `y` coordinate of each shape index.
    gravity: [T; 4],
    /// Reference length, m (only [`ElementTables::length_m`] reads it).
    #[cfg(feature = "kernels")]
    length: T,
    /// The accurate formulation's elastic energy, which then replaces the paper's.
    accurate: Option<AccurateTables<T>>,
}

impl<T: RealField + Copy> ElementTables<T> {
    /// Builds the tables for an element of `formulation` (`ea_n` as given: the default rule
    /// is the caller's, [`crate::Section::ea_for_n`]).
    pub fn new_for(p: &ElementParams<T>, formulation: Formulation) -> Self {
        let mut t = Self::new(p);
        if formulation == Formulation::Accurate {
            t.accurate = Some(AccurateTables::new(p.length_m, p.ei_n_m2, p.ea_n));
        }
        t
    }

    /// Builds the tables for an element of the paper formulation.
    pub fn new(p: &ElementParams<T>) -> Self {
        let l = p.length_m;
        let k = p.ei_n_m2 / (l * l * l);
        let (a, b, d, e) = (
            c::<T>(12.0) * k,
            c::<T>(6.0) * k * l,
            c::<T>(4.0) * k * l * l,
            c::<T>(2.0) * k * l * l,
        );
        let bend = [[a, b, -a, b], [b, d, -b, e], [-a, -b, a, -b], [b, e, -b, d]];
        let mut dshape = [[T::zero(); 4]; 5];
        let mut axial_weight = [T::zero(); 5];
        for g in 0..5 {
            let x: T = c(GAUSS_X[g]);
            let six: T = c(6.0);
            dshape[g] = [
                six * (x * x - x) / l,
                T::one() - c::<T>(4.0) * x + c::<T>(3.0) * x * x,
                six * (x - x * x) / l,
                c::<T>(3.0) * x * x - c::<T>(2.0) * x,
            ];
            axial_weight[g] = p.ea_n * c::<T>(GAUSS_W[g]) * l;
        }
        let mut pairs = [[T::zero(); 10]; 5];
        for g in 0..5 {
            for i in 0..4 {
                for j in i..4 {
                    pairs[g][PAIR[i][j]] = axial_weight[g] * dshape[g][i] * dshape[g][j];
                }
            }
        }
        let w = p.weight_n_m * l;
        let gravity = [w * c(0.5), w * l / c(12.0), w * c(0.5), -w * l / c(12.0)];
        ElementTables {
            bend,
            dshape,
            axial_weight,
            pairs,
            gravity,
            #[cfg(feature = "kernels")]
            length: l,
            accurate: None,
        }
    }

    /// The accurate formulation's tables, if the element is of it.
    pub(crate) fn accurate(&self) -> Option<&AccurateTables<T>> {
        self.accurate.as_ref()
    }

    /// Element energy, J (`gravity_scale` multiplies the weight; 1 for the real robot).
    #[cfg(feature = "kernels")]
    pub fn energy(&self, qa: &Vector4<T>, qb: &Vector4<T>, gravity_scale: T) -> T {
        self.energy_about(qa, qb, gravity_scale, None)
    }

    /// Element energy, J, an accurate element's with the section's kernel `k` (its
    /// reference; `None`: straight), which the paper's element ignores.
    pub(crate) fn energy_about(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        gravity_scale: T,
        k: Option<&Expanded<T>>,
    ) -> T {
        let d = split(qa, qb);
        let half: T = c(0.5);
        let mut e = T::zero();
        if let Some(a) = &self.accurate {
            for i in 0..4 {
                e += gravity_scale * self.gravity[i] * d[i].y;
            }
            return e + match k {
                Some(k) => k.energy(qa, qb),
                None => a.energy(qa, qb, &Reference::straight()),
            };
        }
        for i in 0..4 {
            for j in 0..4 {
                e += half * self.bend[i][j] * d[i].dot(&d[j]);
            }
            e += gravity_scale * self.gravity[i] * d[i].y;
        }
        for g in 0..5 {
            let rp = slope(&self.dshape[g], &d);
            let eps = half * (rp.dot(&rp) - T::one());
            e += half * self.axial_weight[g] * eps * eps;
        }
        e
    }

    /// Reference length of the element, m.
    #[cfg(feature = "kernels")]
    pub fn length_m(&self) -> T {
        self.length
    }

    /// Gradient of the element's weight energy on the `y` coordinate of each shape index
    /// (`r_a`, `r'_a`, `r_b`, `r'_b`): constant, since gravity is a dead load.
    pub fn gravity_gradient(&self) -> &[T; 4] {
        &self.gravity
    }

    /// Gradient of the elastic energy with respect to `[qa, qb]`, added into `ga`, `gb`, and
    /// its Hessian, added into the node blocks `haa`, `hab`, `hbb` (`hba = habᵀ`).
    #[cfg(feature = "kernels")]
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn accumulate_elastic(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        haa: &mut SMatrix<T, 4, 4>,
        hab: &mut SMatrix<T, 4, 4>,
        hbb: &mut SMatrix<T, 4, 4>,
    ) {
        self.accumulate_elastic_about(qa, qb, ga, gb, haa, hab, hbb, None)
    }

    /// [`ElementTables::accumulate_elastic`] with an accurate element's section kernel `k`
    /// (its reference; `None`: straight), which the paper's element ignores.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn accumulate_elastic_about(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        haa: &mut SMatrix<T, 4, 4>,
        hab: &mut SMatrix<T, 4, 4>,
        hbb: &mut SMatrix<T, 4, 4>,
        k: Option<&Expanded<T>>,
    ) {
        if let Some(a) = &self.accurate {
            return match k {
                Some(k) => k.accumulate_elastic(qa, qb, ga, gb, haa, hab, hbb),
                None => a.accumulate_elastic(qa, qb, ga, gb, haa, hab, hbb, &Reference::straight()),
            };
        }
        let e = [qa[0], qa[1], qa[2], qa[3], qb[0], qb[1], qb[2], qb[3]];
        let half: T = c(0.5);
        // Since u_g = n_g ⊗ r'_g, the Hessian is
        //   (B + Σ_g ε_g P_g) ⊗ I₂ + Σ_g P_g ⊗ (r'_g r'_gᵀ),   P_g = EA w_g l n_g n_gᵀ,
        // so four symmetric 4×4 scalar sums (10 entries each) carry all of it.
        // Per packed pair k: [Σ ε P, Σ r'x² P, Σ r'x r'y P, Σ r'y² P] (kept together so the
        // four sums vectorise).
        let mut acc = [[T::zero(); 4]; 10];
        let mut gx = [T::zero(); 4];
        let mut gy = [T::zero(); 4];
        for gp in 0..5 {
            let n = &self.dshape[gp];
            let p = &self.pairs[gp];
            let rx = n[0] * e[0] + n[1] * e[2] + n[2] * e[4] + n[3] * e[6];
            let ry = n[0] * e[1] + n[1] * e[3] + n[2] * e[5] + n[3] * e[7];
            let eps = half * (rx * rx + ry * ry - T::one());
            let f = self.axial_weight[gp] * eps;
            let (fx, fy) = (f * rx, f * ry);
            for i in 0..4 {
                gx[i] += fx * n[i];
                gy[i] += fy * n[i];
            }
            let coef = [eps, rx * rx, rx * ry, ry * ry];
            for k in 0..10 {
                for t in 0..4 {
                    acc[k][t] += p[k] * coef[t];
                }
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                let b = self.bend[i][j];
                gx[i] += b * e[2 * j];
                gy[i] += b * e[2 * j + 1];
            }
        }
        // Scatter the 2×2 blocks (i, j) of shape indices; i, j < 2 are node a.
        let mut h = [[T::zero(); 8]; 8];
        for i in 0..4 {
            for j in 0..4 {
                let a = &acc[PAIR[i][j]];
                let diag = self.bend[i][j] + a[0];
                h[2 * i][2 * j] = diag + a[1];
                h[2 * i][2 * j + 1] = a[2];
                h[2 * i + 1][2 * j] = a[2];
                h[2 * i + 1][2 * j + 1] = diag + a[3];
            }
        }
        for a in 0..2 {
            ga[2 * a] += gx[a];
            ga[2 * a + 1] += gy[a];
            gb[2 * a] += gx[a + 2];
            gb[2 * a + 1] += gy[a + 2];
        }
        for a in 0..4 {
            for b in 0..4 {
                haa[(a, b)] += h[a][b];
                hab[(a, b)] += h[a][b + 4];
                hbb[(a, b)] += h[a + 4][b + 4];
            }
        }
    }

    /// Gradient of the elastic energy alone (no Hessian), added into `ga`, `gb`.
    #[cfg(feature = "kernels")]
    #[inline]
    pub fn accumulate_gradient(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
    ) {
        self.accumulate_gradient_about(qa, qb, ga, gb, None)
    }

    /// [`ElementTables::accumulate_gradient`] with an accurate element's section kernel `k`
    /// (its reference; `None`: straight), which the paper's element ignores.
    #[inline]
    pub(crate) fn accumulate_gradient_about(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        k: Option<&Expanded<T>>,
    ) {
        if let Some(a) = &self.accurate {
            return match k {
                Some(k) => k.accumulate_gradient(qa, qb, ga, gb),
                None => a.accumulate_gradient(qa, qb, ga, gb, &Reference::straight()),
            };
        }
        let e = [qa[0], qa[1], qa[2], qa[3], qb[0], qb[1], qb[2], qb[3]];
        let half: T = c(0.5);
        let mut gx = [T::zero(); 4];
        let mut gy = [T::zero(); 4];
        for gp in 0..5 {
            let n = &self.dshape[gp];
            let rx = n[0] * e[0] + n[1] * e[2] + n[2] * e[4] + n[3] * e[6];
            let ry = n[0] * e[1] + n[1] * e[3] + n[2] * e[5] + n[3] * e[7];
            let f = self.axial_weight[gp] * half * (rx * rx + ry * ry - T::one());
            for i in 0..4 {
                gx[i] += f * n[i] * rx;
                gy[i] += f * n[i] * ry;
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                let b = self.bend[i][j];
                gx[i] += b * e[2 * j];
                gy[i] += b * e[2 * j + 1];
            }
        }
        for a in 0..2 {
            ga[2 * a] += gx[a];
            ga[2 * a + 1] += gy[a];
            gb[2 * a] += gx[a + 2];
            gb[2 * a + 1] += gy[a + 2];
        }
    }

    /// The element gradient as one 8-vector (for tests and tools; the solver uses
    /// [`ElementTables::accumulate_elastic`]).
    #[cfg(feature = "kernels")]
    pub fn gradient(&self, qa: &Vector4<T>, qb: &Vector4<T>, gravity_scale: T) -> SVector<T, 8> {
        self.gradient_hessian(qa, qb, gravity_scale).0
    }

    /// The element gradient and Hessian as an 8-vector and a symmetric 8×8 matrix.
    #[cfg(feature = "kernels")]
    pub fn gradient_hessian(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        gravity_scale: T,
    ) -> (SVector<T, 8>, SMatrix<T, 8, 8>) {
        let (mut ga, mut gb) = (Vector4::zeros(), Vector4::zeros());
        let (mut haa, mut hab, mut hbb) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
        self.accumulate_elastic(qa, qb, &mut ga, &mut gb, &mut haa, &mut hab, &mut hbb);
        for i in 0..2 {
            ga[2 * i + 1] += gravity_scale * self.gravity[i];
            gb[2 * i + 1] += gravity_scale * self.gravity[i + 2];
        }
        let mut g = SVector::<T, 8>::zeros();
        g.fixed_rows_mut::<4>(0).copy_from(&ga);
        g.fixed_rows_mut::<4>(4).copy_from(&gb);
        let mut h = SMatrix::<T, 8, 8>::zeros();
        h.fixed_view_mut::<4, 4>(0, 0).copy_from(&haa);
        h.fixed_view_mut::<4, 4>(0, 4).copy_from(&hab);
        h.fixed_view_mut::<4, 4>(4, 0).copy_from(&hab.transpose());
        h.fixed_view_mut::<4, 4>(4, 4).copy_from(&hbb);
        (g, h)
    }
}

#[inline(always)]
fn split<T: RealField + Copy>(qa: &Vector4<T>, qb: &Vector4<T>) -> [Vector2<T>; 4] {
    [
        Vector2::new(qa[0], qa[1]),
        Vector2::new(qa[2], qa[3]),
        Vector2::new(qb[0], qb[1]),
        Vector2::new(qb[2], qb[3]),
    ]
}

#[inline(always)]
fn slope<T: RealField + Copy>(n: &[T; 4], d: &[Vector2<T>; 4]) -> Vector2<T> {
    d[0] * n[0] + d[1] * n[1] + d[2] * n[2] + d[3] * n[3]
}

/// The position `r(ξ)` inside an element at `ξ ∈ [0, 1]` (for drawing and sampling).
pub fn position<T: RealField + Copy>(
    length_m: T,
    qa: &Vector4<T>,
    qb: &Vector4<T>,
    xi: T,
) -> Vector2<T> {
    let d = split(qa, qb);
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let two: T = c(2.0);
    let three: T = c(3.0);
    let s1 = T::one() - three * x2 + two * x3;
    let s2 = length_m * (xi - two * x2 + x3);
    let s3 = three * x2 - two * x3;
    let s4 = length_m * (x3 - x2);
    d[0] * s1 + d[1] * s2 + d[2] * s3 + d[3] * s4
}
