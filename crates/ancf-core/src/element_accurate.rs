//! The accurate element energy ([model page](crate::model#the-accurate-formulation)): exact
//! curvature and a reduced-integration axial strain, both measured from a reference
//! configuration, with analytic gradient and Hessian.
//!
//! Same cubic Hermite element as [`crate::element`] (coordinates `e = [r_a, r'_a, r_b, r'_b]`);
//! its elastic energy is
//!
//! `Π_e = ½ EI Σ_g w_g l (κ(ξ_g) − κ_ref,g)² + ½ EA Σ_k v_k l (|r'(ξ_k)| − s_ref,k)²`,
//!
//! `κ = (r' × r'') / |r'|²` (exactly `dθ/dX`), `g` over 3 Gauss points and `k` over the 3
//! Lobatto points `ξ = 0, ½, 1` (weights 1/6, 4/6, 1/6). Two axial constraints per element
//! (the end points are shared) leave the cubic free to bend inextensibly, so a stiff `EA`
//! does not lock. The reference ([`Reference`]) is the actuation: the element's own cubic
//! Hermite interpolant of the arc `κ0 = M / EI` of its section's torque
//! ([`SectionReference`]), straight (`κ_ref = 0`, `s_ref = 1`) without one.
//!
//! Per quadrature point the energy depends on `(u, v) = (r', r'')` only, through a local
//! gradient and 4×4 Hessian; the shape-function derivatives `r' = Σ n_i d_i`,
//! `r'' = Σ m_i d_i` map them to the element's 8 coordinates.

use nalgebra::{Matrix2, RealField, SMatrix, Vector2, Vector4};

use crate::scalar::c;

/// Gauss points of the bending energy (with 2, a third less bending work, the elastica at
/// 4 elements per section rises from 6.8e-4 to 2.5e-3 m, behind Exudyn's 2.2e-3; measured
/// with the reference actuation, whose arcs are exact with any rule).
const NB: usize = 3;
/// Gauss–Legendre abscissae on `[0, 1]`.
const GAUSS_X: [f64; NB] = [0.112_701_665_379_258_3, 0.5, 0.887_298_334_620_741_7];
/// Gauss–Legendre weights on `[0, 1]`.
const GAUSS_W: [f64; NB] = [
    0.277_777_777_777_777_8,
    0.444_444_444_444_444_4,
    0.277_777_777_777_777_8,
];
/// Lobatto abscissae on `[0, 1]` (3 points).
const LOBATTO3_X: [f64; 3] = [0.0, 0.5, 1.0];
/// Lobatto weights on `[0, 1]` (3 points).
const LOBATTO3_W: [f64; 3] = [1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0];

/// What an accurate element keeps: its length and rigidities only. The quadrature tables
/// ([`Expanded`]) are built per section per assembly, with the section's reference (the
/// solver's `Kernels`): stored per element they would grow every solver by 170 B per
/// element, which the f32 Cortex-M4F build's stack budget does not allow.
#[derive(Clone, Copy, Debug)]
pub struct AccurateTables<T> {
    /// Element length `l`, m.
    length: T,
    /// Flexural rigidity, N·m².
    ei: T,
    /// Axial rigidity, N.
    ea: T,
}

impl<T: RealField + Copy> AccurateTables<T> {
    /// An element of length `l`, flexural rigidity `ei` and axial rigidity `ea`.
    pub fn new(l: T, ei: T, ea: T) -> Self {
        AccurateTables { length: l, ei, ea }
    }

    #[inline(always)]
    fn expand(&self, r: &Reference<T>) -> Expanded<T> {
        Expanded::new(self.length, r.ei.unwrap_or(self.ei), self.ea, r)
    }

    /// The quadrature tables of these elements about the reference `r`: built once per
    /// section per assembly (the solver keeps one at a time, so its stack does not grow
    /// with the section count), then shared by the section's elements.
    #[inline]
    pub(crate) fn kernel(&self, r: &Reference<T>) -> Expanded<T> {
        self.expand(r)
    }

    /// Elastic energy, J, about the reference `r` ([`Reference::straight`] for the
    /// unactuated rod).
    pub fn energy(&self, qa: &Vector4<T>, qb: &Vector4<T>, r: &Reference<T>) -> T {
        self.expand(r).energy(qa, qb)
    }

    /// Gradient and Hessian of the elastic energy, added into `ga`, `gb` and the node blocks
    /// `haa`, `hab`, `hbb` (as [`crate::element::ElementTables::accumulate_elastic`]).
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
        r: &Reference<T>,
    ) {
        self.expand(r)
            .accumulate_elastic(qa, qb, ga, gb, haa, hab, hbb)
    }

    /// Gradient of the elastic energy alone, added into `ga`, `gb`.
    #[inline]
    pub fn accumulate_gradient(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        r: &Reference<T>,
    ) {
        self.expand(r).accumulate_gradient(qa, qb, ga, gb)
    }
}

/// The stress-free state of an accurate element: the curvature `κ_ref` at each Gauss point
/// and the stretch `|r'|_ref` at each Lobatto point its energy is measured from, and the
/// flexural rigidity (when the pressure changes it).
///
/// An actuated section's reference is the element's own cubic Hermite interpolant of the arc
/// of curvature `κ0 = M/EI` (nodes on the arc, unit tangents as slopes), so a pure section
/// torque leaves every element stress-free on the exact arc, at any element count (see the
/// [model page](crate::model#the-accurate-formulation)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<T> {
    /// Flexural rigidity in place of the element's own, N·m² (`None`: the element's).
    pub ei: Option<T>,
    /// `κ_ref` at the 3 Gauss points, 1/m (0 when straight).
    pub curvature: [T; NB],
    /// `|r'|_ref` at the 3 Lobatto points (`None`: 1, the straight rod's).
    pub stretch: Option<[T; 3]>,
}

impl<T: RealField + Copy> Reference<T> {
    /// The straight, unactuated reference (the energy of [`AccurateTables`] without load).
    pub fn straight() -> Self {
        Reference {
            ei: None,
            curvature: [T::zero(); NB],
            stretch: None,
        }
    }
}

/// A section's reference under a torque, with its rate of change in the arc angle per
/// element `φ = κ0 l`, computed once per section per assembly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionReference<T> {
    /// The reference of each of the section's elements.
    pub reference: Reference<T>,
    /// `dκ_ref/dφ` per Gauss point, 1/m.
    dcurvature: [T; NB],
    /// `d|r'|_ref/dφ` per Lobatto point.
    dstretch: [T; 3],
    /// Torque, N·m.
    m: T,
    /// Flexural rigidity in effect, N·m².
    ei: T,
    /// Element length, m.
    l: T,
    /// Axial rigidity, N.
    ea: T,
}

impl<T: RealField + Copy> SectionReference<T> {
    /// The reference of elements `t` under the section torque `m` (N·m) with flexural
    /// rigidity `ei` (N·m²; `stiffened` when it differs from the element's own).
    pub fn new(t: &AccurateTables<T>, m: T, ei: T, stiffened: bool) -> Self {
        let l = t.length;
        let phi = m * l / ei;
        let (k, s, dk, ds) = interpolant(phi);
        let mut r = Reference::straight();
        if stiffened {
            r.ei = Some(ei);
        }
        if m != T::zero() {
            r.curvature = [k[0] / l, k[1] / l, k[2] / l];
            r.stretch = Some(s);
        }
        SectionReference {
            reference: r,
            dcurvature: [dk[0] / l, dk[1] / l, dk[2] / l],
            dstretch: ds,
            m,
            ei,
            l,
            ea: t.ea,
        }
    }

    /// The coefficients of the gradient's change when the torque changes by `dm` and the
    /// flexural rigidity by `dei` (`φ = M l / EI`, so `δφ = l (δM EI − M δEI) / EI²`).
    pub fn derivative(&self, dm: T, dei: T) -> ReferenceDerivative<T> {
        let dphi = self.l * (dm * self.ei - self.m * dei) / (self.ei * self.ei);
        let mut d = ReferenceDerivative {
            a: [T::zero(); NB],
            b: [T::zero(); NB],
            c: [T::zero(); 3],
        };
        for g in 0..NB {
            let wl = c::<T>(GAUSS_W[g]) * self.l;
            d.a[g] = dei * wl;
            d.b[g] =
                -(dei * self.reference.curvature[g] + self.ei * self.dcurvature[g] * dphi) * wl;
        }
        for k in 0..3 {
            d.c[k] = -self.ea * c::<T>(LOBATTO3_W[k]) * self.l * self.dstretch[k] * dphi;
        }
        d
    }
}

/// The cubic Hermite interpolant of a unit-length arc turning by `φ` (nodes on the arc, unit
/// tangents as slopes): its curvature at the Gauss points, `|r'|` at the Lobatto points, and
/// their derivatives in `φ`. Scaled to an element of length `l`, the curvatures divide by `l`.
#[allow(clippy::type_complexity)]
fn interpolant<T: RealField + Copy>(phi: T) -> ([T; NB], [T; 3], [T; NB], [T; 3]) {
    let (sn, cs) = phi.sin_cos();
    let h = phi * c(0.5);
    let p2 = phi * phi;
    // Chord components sin φ / φ, (1 − cos φ)/φ and their φ-derivatives, by series near 0.
    let (sx, sy, dsx, dsy) = if phi.abs() < c(1e-3) {
        (
            T::one() - p2 / c(6.0) + p2 * p2 / c(120.0),
            phi * (c::<T>(0.5) - p2 / c(24.0)),
            phi * (-T::one() / c(3.0) + p2 / c(30.0)),
            c::<T>(0.5) - p2 / c(8.0) + p2 * p2 / c(144.0),
        )
    } else {
        let sx = sn / phi;
        let sy = h.sin() * h.sin() * c(2.0) / phi;
        (sx, sy, (cs - sx) / phi, (sn - sy) / phi)
    };
    let one = T::one();
    // Unit-length element: r_a = 0, r'_a = (1, 0), r_b = (sx, sy), r'_b = (cos φ, sin φ).
    let ta = Vector2::new(one, T::zero());
    let rb = Vector2::new(sx, sy);
    let tb = Vector2::new(cs, sn);
    let drb = Vector2::new(dsx, dsy);
    let dtb = Vector2::new(-sn, cs);
    let at = |s: &[T; 4]| ta * s[1] + rb * s[2] + tb * s[3];
    let dat = |s: &[T; 4]| drb * s[2] + dtb * s[3];
    let (mut k, mut dk) = ([T::zero(); NB], [T::zero(); NB]);
    for g in 0..NB {
        let x: T = c(GAUSS_X[g]);
        let (n, m) = (n_at(x, one), m_at(x, one));
        let (u, v, du, dv) = (at(&n), at(&m), dat(&n), dat(&m));
        let s = u.norm_squared();
        k[g] = cross(&u, &v) / s;
        dk[g] = (cross(&du, &v) + cross(&u, &dv)) / s - k[g] * c(2.0) * u.dot(&du) / s;
    }
    let (mut st, mut dst) = ([T::zero(); 3], [T::zero(); 3]);
    for g in 0..3 {
        let n = n_at(c(LOBATTO3_X[g]), one);
        let (u, du) = (at(&n), dat(&n));
        st[g] = u.norm();
        dst[g] = u.dot(&du) / st[g];
    }
    (k, st, dk, dst)
}

/// What a change of the reference does to the elastic gradient (the coefficients of
/// [`AccurateTables::accumulate_reference_derivative`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceDerivative<T> {
    /// Per Gauss point, the factor of `κ_g ∇κ_g` (`δEI · w_g l`).
    pub a: [T; NB],
    /// Per Gauss point, the factor of `∇κ_g` (`−δ(EI κ_ref,g) w_g l`).
    pub b: [T; NB],
    /// Per Lobatto point, the factor of `∇|r'_k|` (`−EA v_k l δ|r'|_ref,k`).
    pub c: [T; 3],
}

/// The quadrature tables of an accurate element.
pub(crate) struct Expanded<T> {
    /// `∂r'/∂d_i` at the Gauss points.
    bend_n: [[T; 4]; NB],
    /// `∂r''/∂d_i` at the Gauss points.
    bend_m: [[T; 4]; NB],
    /// `EI · w_g · l` per Gauss point.
    bend_w: [T; NB],
    /// `∂r'/∂d_i` at the Lobatto points.
    axial_n: [[T; 4]; 3],
    /// `EA · v_k · l` per Lobatto point.
    axial_w: [T; 3],
    /// `κ_ref` per Gauss point.
    kref: [T; NB],
    /// `|r'|_ref` per Lobatto point.
    sref: [T; 3],
}

/// `r'` shape derivatives at `x` (times `d_i`), element length `l`.
fn n_at<T: RealField + Copy>(x: T, l: T) -> [T; 4] {
    let six: T = c(6.0);
    [
        six * (x * x - x) / l,
        T::one() - c::<T>(4.0) * x + c::<T>(3.0) * x * x,
        six * (x - x * x) / l,
        c::<T>(3.0) * x * x - c::<T>(2.0) * x,
    ]
}

/// `r''` shape derivatives at `x`.
fn m_at<T: RealField + Copy>(x: T, l: T) -> [T; 4] {
    let six: T = c(6.0);
    let two: T = c(2.0);
    [
        six * (two * x - T::one()) / (l * l),
        (six * x - c::<T>(4.0)) / l,
        six * (T::one() - two * x) / (l * l),
        (six * x - two) / l,
    ]
}

#[inline(always)]
fn combine<T: RealField + Copy>(s: &[T; 4], e: &[T; 8]) -> Vector2<T> {
    Vector2::new(
        s[0] * e[0] + s[1] * e[2] + s[2] * e[4] + s[3] * e[6],
        s[0] * e[1] + s[1] * e[3] + s[2] * e[5] + s[3] * e[7],
    )
}

/// `a × b` (the z component).
#[inline(always)]
fn cross<T: RealField + Copy>(a: &Vector2<T>, b: &Vector2<T>) -> T {
    a.x * b.y - a.y * b.x
}

impl<T: RealField + Copy> Expanded<T> {
    /// Tables of an element of length `l`, flexural rigidity `ei` and axial rigidity `ea`.
    #[inline(always)]
    fn new(l: T, ei: T, ea: T, r: &Reference<T>) -> Self {
        let mut t = Expanded {
            bend_n: [[T::zero(); 4]; NB],
            bend_m: [[T::zero(); 4]; NB],
            bend_w: [T::zero(); NB],
            axial_n: [[T::zero(); 4]; 3],
            axial_w: [T::zero(); 3],
            kref: r.curvature,
            sref: r.stretch.unwrap_or([T::one(); 3]),
        };
        for g in 0..NB {
            let x: T = c(GAUSS_X[g]);
            t.bend_n[g] = n_at(x, l);
            t.bend_m[g] = m_at(x, l);
            t.bend_w[g] = ei * c::<T>(GAUSS_W[g]) * l;
        }
        for g in 0..3 {
            t.axial_n[g] = n_at(c(LOBATTO3_X[g]), l);
            t.axial_w[g] = ea * c::<T>(LOBATTO3_W[g]) * l;
        }
        t
    }

    /// Adds `Σ_g (a_g κ_g + b_g) ∇κ_g + Σ_k c_k ∇|r'_k|` into `ga`, `gb`: the derivative of
    /// the elastic gradient along a change of the reference (see
    /// [`SectionReference::derivative`]; any kernel of the section will do, only its shape
    /// derivatives are read), with `a`, `b` per Gauss point and `c` per Lobatto
    /// point.
    pub(crate) fn accumulate_reference_derivative(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        d: &ReferenceDerivative<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
    ) {
        let t = self;
        let e = coords(qa, qb);
        let two: T = c(2.0);
        let mut g = [Vector2::zeros(); 4];
        for gp in 0..NB {
            let (n, m) = (&t.bend_n[gp], &t.bend_m[gp]);
            let u = combine(n, &e);
            let v = combine(m, &e);
            let s = u.norm_squared();
            let cr = cross(&u, &v);
            let k = cr / s;
            let f = d.a[gp] * k + d.b[gp];
            let gu = (Vector2::new(v.y, -v.x) / s - u * (two * cr / (s * s))) * f;
            let gv = Vector2::new(-u.y, u.x) * (f / s);
            for j in 0..4 {
                g[j] += gu * n[j] + gv * m[j];
            }
        }
        for gp in 0..3 {
            let na = &t.axial_n[gp];
            let ua = combine(na, &e);
            let ag = ua * (d.c[gp] / ua.norm());
            for j in 0..4 {
                g[j] += ag * na[j];
            }
        }
        for a in 0..2 {
            ga[2 * a] += g[a].x;
            ga[2 * a + 1] += g[a].y;
            gb[2 * a] += g[a + 2].x;
            gb[2 * a + 1] += g[a + 2].y;
        }
    }

    /// Elastic energy, J.
    pub(crate) fn energy(&self, qa: &Vector4<T>, qb: &Vector4<T>) -> T {
        let e = coords(qa, qb);
        let half: T = c(0.5);
        let mut out = T::zero();
        for g in 0..NB {
            let u = combine(&self.bend_n[g], &e);
            let v = combine(&self.bend_m[g], &e);
            let k = cross(&u, &v) / u.norm_squared() - self.kref[g];
            out += half * self.bend_w[g] * k * k;
        }
        for g in 0..3 {
            let eps = combine(&self.axial_n[g], &e).norm() - self.sref[g];
            out += half * self.axial_w[g] * eps * eps;
        }
        out
    }

    /// Local gradient and Hessian (in `u`) of `½ w (|u| − s)²`.
    #[inline(always)]
    fn axial(w: T, u: &Vector2<T>, s: T) -> (Vector2<T>, Matrix2<T>) {
        let len = u.norm();
        let t = u / len;
        let eps = len - s;
        let tt = t * t.transpose();
        (
            t * (w * eps),
            (tt + (Matrix2::identity() - tt) * (eps / len)) * w,
        )
    }

    /// Gradient and Hessian of the elastic energy, added into `ga`, `gb` and the node blocks
    /// `haa`, `hab`, `hbb` (as [`crate::element::ElementTables::accumulate_elastic`]).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn accumulate_elastic(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        haa: &mut SMatrix<T, 4, 4>,
        hab: &mut SMatrix<T, 4, 4>,
        hbb: &mut SMatrix<T, 4, 4>,
    ) {
        let e = coords(qa, qb);
        let mut g = [T::zero(); 8];
        // Upper triangle (row ≤ column) of the element Hessian.
        let mut h = [[T::zero(); 8]; 8];
        for gp in 0..NB {
            let (n, m) = (&self.bend_n[gp], &self.bend_m[gp]);
            let u = combine(n, &e);
            let v = combine(m, &e);
            bend_point(self.bend_w[gp], self.kref[gp], &u, &v, n, m, &mut g, &mut h);
        }
        // The end Lobatto points see one nodal slope each (`r'(0) = r'_a`, `r'(1) = r'_b`):
        // a 2×2 block on its diagonal.
        for (gp, o) in [(0, 2), (2, 6)] {
            let u = Vector2::new(e[o], e[o + 1]);
            let (ag, ah) = Self::axial(self.axial_w[gp], &u, self.sref[gp]);
            g[o] += ag[0];
            g[o + 1] += ag[1];
            h[o][o] += ah[(0, 0)];
            h[o][o + 1] += ah[(0, 1)];
            h[o + 1][o + 1] += ah[(1, 1)];
        }
        let na = &self.axial_n[1];
        let (ag, ah) = Self::axial(self.axial_w[1], &combine(na, &e), self.sref[1]);
        for j in 0..4 {
            for b in 0..2 {
                let col = 2 * j + b;
                g[col] += ag[b] * na[j];
                let (c0, c1) = (ah[(0, b)] * na[j], ah[(1, b)] * na[j]);
                for i in 0..j {
                    h[2 * i][col] += c0 * na[i];
                    h[2 * i + 1][col] += c1 * na[i];
                }
                h[2 * j][col] += c0 * na[j];
                if b == 1 {
                    h[2 * j + 1][col] += c1 * na[j];
                }
            }
        }
        scatter(&g, &h, ga, gb, haa, hab, hbb);
    }

    /// Gradient of the elastic energy alone, added into `ga`, `gb`.
    #[inline]
    pub(crate) fn accumulate_gradient(
        &self,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
    ) {
        let e = coords(qa, qb);
        let two: T = c(2.0);
        let mut g = [Vector2::zeros(); 4];
        for gp in 0..NB {
            let (n, m) = (&self.bend_n[gp], &self.bend_m[gp]);
            let u = combine(n, &e);
            let v = combine(m, &e);
            let s = u.norm_squared();
            let cr = cross(&u, &v);
            let wk = self.bend_w[gp] * (cr / s - self.kref[gp]);
            let gu = (Vector2::new(v.y, -v.x) / s - u * (two * cr / (s * s))) * wk;
            let gv = Vector2::new(-u.y, u.x) * (wk / s);
            for j in 0..4 {
                g[j] += gu * n[j] + gv * m[j];
            }
        }
        for gp in 0..3 {
            let na = &self.axial_n[gp];
            let ua = combine(na, &e);
            let len = ua.norm();
            let ag = ua * (self.axial_w[gp] * (len - self.sref[gp]) / len);
            for j in 0..4 {
                g[j] += ag * na[j];
            }
        }
        for a in 0..2 {
            ga[2 * a] += g[a].x;
            ga[2 * a + 1] += g[a].y;
            gb[2 * a] += g[a + 2].x;
            gb[2 * a + 1] += g[a + 2].y;
        }
    }
}

/// One bending Gauss point: the gradient and Hessian of `½ w (κ − κ_r)²` added into the
/// element's `g`, `h` (upper triangle). With `p = Bᵀ∇κ` (`B` the map `e ↦ (r', r'')`), the
/// Hessian is `w p pᵀ + w (κ − κ_r) Bᵀ∇²κ B`, and `∇²κ` has no `v v` block, so each entry is
/// `w p_r p_c + n_i c_n + m_i c_m` with two column factors: a third fewer products than
/// mapping the full 4×4 local Hessian (kept out of line: inlining it into the element loop
/// makes much slower code).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn bend_point<T: RealField + Copy>(
    w: T,
    kr: T,
    u: &Vector2<T>,
    v: &Vector2<T>,
    n: &[T; 4],
    m: &[T; 4],
    g: &mut [T; 8],
    h: &mut [[T; 8]; 8],
) {
    let two: T = c(2.0);
    let inv = T::one() / u.norm_squared();
    let k = cross(u, v) * inv;
    // ∇κ = (cu/s − 2κ u/s, cv/s), cu = (v_y, −v_x), cv = (−u_y, u_x).
    let (cu0, cu1) = (v.y, -v.x);
    let (cv0, cv1) = (-u.y, u.x);
    let gu = [(cu0 - two * k * u.x) * inv, (cu1 - two * k * u.y) * inv];
    let gv = [cv0 * inv, cv1 * inv];
    let wk = w * (k - kr);
    let inv2 = inv * inv;
    // wk κ_uu = wk (−2/s² (cu uᵀ + u cuᵀ) − 2κ/s I + 8κ/s² u uᵀ), symmetric.
    let (a8, a2) = (c::<T>(8.0) * k * inv2, two * inv2);
    let uu00 = wk * (-a2 * (two * cu0 * u.x) + a8 * u.x * u.x - two * k * inv);
    let uu01 = wk * (-a2 * (cu0 * u.y + u.x * cu1) + a8 * u.x * u.y);
    let uu11 = wk * (-a2 * (two * cu1 * u.y) + a8 * u.y * u.y - two * k * inv);
    let luu = [[uu00, uu01], [uu01, uu11]];
    // wk κ_uv = wk (A/s − 2/s² u cvᵀ), A = [[0, 1], [−1, 0]].
    let luv = [
        [wk * (-a2 * u.x * cv0), wk * (inv - a2 * u.x * cv1)],
        [wk * (-inv - a2 * u.y * cv0), wk * (-a2 * u.y * cv1)],
    ];
    let mut p = [T::zero(); 8];
    for j in 0..4 {
        p[2 * j] = n[j] * gu[0] + m[j] * gv[0];
        p[2 * j + 1] = n[j] * gu[1] + m[j] * gv[1];
    }
    for (gc, pc) in g.iter_mut().zip(p.iter()) {
        *gc += wk * *pc;
    }
    for j in 0..4 {
        for b in 0..2 {
            let col = 2 * j + b;
            let wp = w * p[col];
            // Entry (2i + a, col) = wp p_{2i+a} + n_i cn[a] + m_i cm[a].
            let cn = [
                n[j] * luu[0][b] + m[j] * luv[0][b],
                n[j] * luu[1][b] + m[j] * luv[1][b],
            ];
            let cm = [n[j] * luv[b][0], n[j] * luv[b][1]];
            for i in 0..j {
                h[2 * i][col] += wp * p[2 * i] + n[i] * cn[0] + m[i] * cm[0];
                h[2 * i + 1][col] += wp * p[2 * i + 1] + n[i] * cn[1] + m[i] * cm[1];
            }
            h[2 * j][col] += wp * p[2 * j] + n[j] * cn[0] + m[j] * cm[0];
            if b == 1 {
                h[2 * j + 1][col] += wp * p[2 * j + 1] + n[j] * cn[1] + m[j] * cm[1];
            }
        }
    }
}

#[inline(always)]
fn coords<T: RealField + Copy>(qa: &Vector4<T>, qb: &Vector4<T>) -> [T; 8] {
    [qa[0], qa[1], qa[2], qa[3], qb[0], qb[1], qb[2], qb[3]]
}

/// Adds the element gradient and the upper triangle of its Hessian into the node blocks.
#[inline(always)]
fn scatter<T: RealField + Copy>(
    g: &[T; 8],
    h: &[[T; 8]; 8],
    ga: &mut Vector4<T>,
    gb: &mut Vector4<T>,
    haa: &mut SMatrix<T, 4, 4>,
    hab: &mut SMatrix<T, 4, 4>,
    hbb: &mut SMatrix<T, 4, 4>,
) {
    for r in 0..4 {
        ga[r] += g[r];
        gb[r] += g[r + 4];
        for c in 0..4 {
            hab[(r, c)] += h[r][c + 4];
        }
        haa[(r, r)] += h[r][r];
        hbb[(r, r)] += h[r + 4][r + 4];
        for c in r + 1..4 {
            let (a, b) = (h[r][c], h[r + 4][c + 4]);
            haa[(r, c)] += a;
            haa[(c, r)] += a;
            hbb[(r, c)] += b;
            hbb[(c, r)] += b;
        }
    }
}
