//! The spatial formulation study (crates/ancf-core/docs/spatial-formulation.md): three
//! prototypes — a spatial ANCF cable with a twist coordinate per node (`[r, r', φ]`, 7
//! coordinates), and a geometrically exact Kirchhoff rod parameterised by its strains (as
//! SoRoSim's GVS) with constant strain per element (3 per element) or Legendre polynomials per
//! section (3 per mode) — against the exact spatial rod (`ancf_suite::spatial`) on spatial
//! arm cases at 2/4/8 elements (modes) per section; then the stability of the horizontal arm
//! (the reference's Jacobi test, a sideways push, bisection of the limits, and the inertia of
//! the Legendre prototype's energy Hessian). Writes the figures beside the doc.
//!
//! ```text
//! cargo run --release -p ancf-suite --example spatial_study
//! ```
//!
//! The prototypes are for measuring accuracy per degree of freedom, not speed: dense Newton
//! with finite-difference Hessians (the doc counts what the fixed-size core would spend).

// Dense index loops read as the formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::time::Instant;

use ancf_suite::kirchhoff;
use ancf_suite::spatial::algebra::{
    add, column, cross, dot, from_columns, mat_mul, mat_vec, norm, scale, sub,
};
use ancf_suite::spatial::{
    quat_from_axis_angle, quat_from_matrix, quat_to_matrix, Mat3, Quat, Rod, Section, Vec3,
};

const FIGURES: &str = "crates/ancf-core/docs";

/// `exp([w]ₓ)` by Rodrigues.
fn expm(w: Vec3) -> Mat3 {
    let t = norm(w);
    if t < 1e-300 {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    quat_to_matrix(&quat_from_axis_angle(w, t))
}

/// The smallest rotation taking unit `a` to unit `b`, applied to `v`.
fn transport(a: Vec3, b: Vec3, v: Vec3) -> Vec3 {
    let c = dot(a, b);
    let k = cross(a, b);
    add(
        add(scale(c, v), cross(k, v)),
        scale(dot(k, v) / (1.0 + c), k),
    )
}

/// Gauss–Legendre on [0, 1], 5 points.
const GX: [f64; 5] = [
    0.046_910_077_030_668,
    0.230_765_344_947_158_5,
    0.5,
    0.769_234_655_052_841_5,
    0.953_089_922_969_332,
];
const GW: [f64; 5] = [
    0.118_463_442_528_094_5,
    0.239_314_335_249_683_2,
    0.284_444_444_444_444_4,
    0.239_314_335_249_683_2,
    0.118_463_442_528_094_5,
];

/// One spatial test arm: sections without plates (the prototypes skip plates; the reference
/// has them), chambers as body moments, gravity, payload.
#[derive(Clone)]
struct Case {
    name: &'static str,
    rod: Rod,
}

fn section(l: f64, ei: f64, rho: f64, chambers: [f64; 3]) -> Section {
    let mut s = Section::new(l, ei, ei / 1.5).with_density(rho);
    for (i, tau) in chambers.iter().enumerate() {
        s = s.with_chamber(i as f64 * 2.0 * PI / 3.0, *tau);
    }
    s
}

/// The base frame with tangent `d3` and `d1` as near `up` as possible.
fn frame(d3: Vec3, up: Vec3) -> Quat {
    let d3 = scale(1.0 / norm(d3), d3);
    let d1 = sub(up, scale(dot(up, d3), d3));
    let d1 = scale(1.0 / norm(d1), d1);
    let d2 = cross(d3, d1);
    quat_from_matrix(&from_columns(d1, d2, d3))
}

fn cases() -> Vec<Case> {
    // The paper robot's sections (length, EI) and gravity; weight and chambers are the cases'.
    let paper = kirchhoff::Rod::paper(0.0, [0.0; 2], 0.0);
    let (l, e1, e2) = (
        paper.sections[0].length_m,
        paper.sections[0].ei_n_m2,
        paper.sections[1].ei_n_m2,
    );
    let g = [0.0, 0.0, -paper.gravity_m_s2];
    let down = ([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]);
    let sideways = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    // Two sections of density `rho` (kg/m) and chamber torques `t` (N·m), base frame `(d3, up)`.
    let arm = |rho: f64, t: [[f64; 3]; 2], (d3, up): (Vec3, Vec3)| {
        Rod::new(
            vec![section(l, e1, rho, t[0]), section(l, e2, rho, t[1])],
            frame(d3, up),
        )
    };
    // Chamber torques: 200 kPa × 1.23e-6 m³ ≈ 0.25 N·m (the paper's chambers).
    vec![
        Case {
            name: "weightless S in two planes",
            rod: arm(0.0, [[0.25, 0.0, 0.0], [0.0, 0.0, 0.29]], down),
        },
        Case {
            name: "hanging, 0.6 kg/m, 60 g, two planes",
            rod: arm(0.6, [[0.25, 0.1, 0.0], [0.0, 0.0, 0.29]], down)
                .with_gravity(g)
                .with_payload(0.06),
        },
        Case {
            name: "horizontal, sideways then up, 30 g (gravity twists)",
            rod: arm(0.6, [[0.0, 0.2, 0.0], [0.0, 0.0, 0.29]], sideways)
                .with_gravity(g)
                .with_payload(0.03),
        },
        Case {
            name: "horizontal, 0.6 kg/m, 60 g, three chambers each",
            rod: arm(0.6, [[0.1, 0.25, 0.05], [0.2, 0.0, 0.15]], sideways)
                .with_gravity(g)
                .with_payload(0.06),
        },
    ]
}

// ---------------------------------------------------------------------------------------
// Dense Newton with finite-difference Hessians.

fn lu_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let piv = a[c].clone();
        let bc = b[c];
        for row in a.iter_mut().skip(c + 1).zip(b.iter_mut().skip(c + 1)) {
            let f = row.0[c] / piv[c];
            for (x, y) in row.0[c..].iter_mut().zip(&piv[c..]) {
                *x -= f * y;
            }
            *row.1 -= f * bc;
        }
    }
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c][k] * b[k]).sum();
        b[c] = (b[c] - s) / a[c][c];
    }
    Some(b)
}

/// A Hessian from central differences of `grad` (step `dh`), symmetrised.
fn fd_hessian(x: &[f64], grad: &dyn Fn(&[f64]) -> Vec<f64>, dh: f64) -> Vec<Vec<f64>> {
    let n = x.len();
    let mut h = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut xp = x.to_vec();
        xp[j] += dh;
        let gp = grad(&xp);
        xp[j] -= 2.0 * dh;
        let gm = grad(&xp);
        for i in 0..n {
            h[i][j] = (gp[i] - gm[i]) / (2.0 * dh);
        }
    }
    for i in 0..n {
        for j in 0..i {
            let m = 0.5 * (h[i][j] + h[j][i]);
            h[i][j] = m;
            h[j][i] = m;
        }
    }
    h
}

/// What a prototype's Newton needs: the energy, its gradient and its Hessian.
struct Objective<'a> {
    energy: &'a dyn Fn(&[f64]) -> f64,
    grad: &'a dyn Fn(&[f64]) -> Vec<f64>,
    hess: &'a dyn Fn(&[f64]) -> Vec<Vec<f64>>,
}

/// [`newton`] with the Hessian by central differences of the gradient (step 10⁻³).
fn newton_fd(
    x: &mut [f64],
    energy: &dyn Fn(&[f64]) -> f64,
    grad: &dyn Fn(&[f64]) -> Vec<f64>,
    gtol: f64,
    max_it: usize,
) -> usize {
    let hess = |x: &[f64]| fd_hessian(x, grad, 1e-3);
    let obj = Objective {
        energy,
        grad,
        hess: &hess,
    };
    newton(x, &obj, gtol, max_it)
}

/// Damped Newton minimising the energy: a Levenberg shift while the step is not a descent
/// direction, backtracking on the energy; stops when the gradient is below `gtol` or stalls.
/// Returns the iterations (`usize::MAX`: failed).
fn newton(x: &mut [f64], f: &Objective<'_>, gtol: f64, max_it: usize) -> usize {
    let n = x.len();
    let gnorm = |g: &[f64]| g.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut g = (f.grad)(x);
    let mut e = (f.energy)(x);
    for it in 1..=max_it {
        if gnorm(&g) < gtol {
            return it - 1;
        }
        let h = (f.hess)(x);
        let diag = (0..n).map(|i| h[i][i].abs()).fold(0.0, f64::max);
        let mut mu = 0.0;
        let dx = loop {
            let mut hm = h.clone();
            for (i, row) in hm.iter_mut().enumerate() {
                row[i] += mu;
            }
            if let Some(dx) = lu_solve(hm, g.iter().map(|v| -v).collect()) {
                if dx.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
                    break dx;
                }
            }
            mu = if mu == 0.0 { 1e-8 * diag } else { 10.0 * mu };
            if mu > 1e6 * diag {
                return usize::MAX;
            }
        };
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + t * d).collect();
            let et = (f.energy)(&trial);
            if et <= e + 1e-13 * e.abs() {
                x.copy_from_slice(&trial);
                e = et;
                g = (f.grad)(x);
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if std::env::var("SPATIAL_DEBUG").is_ok() {
            eprintln!("it {it}: |g| {:.3e} t {t} mu {mu:.1e}", gnorm(&g));
        }
        if !accepted {
            // The energy cannot decrease any more: rounding.
            return it;
        }
    }
    max_it
}

// ---------------------------------------------------------------------------------------
// Prototype 1: GVS, piecewise-constant body strain (κ₁, κ₂, τ) per element.

struct Gvs<'a> {
    rod: &'a Rod,
    per_section: usize,
}

impl Gvs<'_> {
    fn dofs(&self) -> usize {
        3 * self.per_section * self.rod.sections.len()
    }

    /// `∫₀ˢ exp(t [ξ]ₓ) e₃ dt`.
    fn phi(xi: Vec3, s: f64) -> Vec3 {
        let e3 = [0.0, 0.0, 1.0];
        let k = norm(xi);
        if k * s < 1e-4 {
            let a = cross(xi, e3);
            let b = cross(xi, a);
            let c = cross(xi, b);
            return add(
                add(scale(s, e3), scale(s * s / 2.0, a)),
                add(scale(s.powi(3) / 6.0, b), scale(s.powi(4) / 24.0, c)),
            );
        }
        let a = scale(1.0 / k, xi);
        let along = dot(a, e3);
        let perp = sub(e3, scale(along, a));
        add(
            add(scale(along * s, a), scale((k * s).sin() / k, perp)),
            scale((1.0 - (k * s).cos()) / k, cross(a, e3)),
        )
    }

    /// Load potential `−Σ w·r` (weight per Gauss point, payload, tip force) and the tip.
    fn potential(&self, x: &[f64]) -> (f64, Vec3, Mat3) {
        let rod = self.rod;
        let mut r = rod.base_position_m;
        let mut big_r = quat_to_matrix(&rod.base_orientation);
        let g = rod.gravity_m_s2;
        let mut v = 0.0;
        r = add(r, scale(rod.base_offset_m, column(&big_r, 2)));
        for (k, s) in rod.sections.iter().enumerate() {
            let h = s.length_m / self.per_section as f64;
            for e in 0..self.per_section {
                let i = 3 * (k * self.per_section + e);
                let xi = [x[i], x[i + 1], x[i + 2]];
                for (gx, gw) in GX.iter().zip(GW) {
                    let p = add(r, mat_vec(&big_r, Self::phi(xi, gx * h)));
                    v -= gw * h * s.linear_density_kg_m * dot(g, p);
                }
                r = add(r, mat_vec(&big_r, Self::phi(xi, h)));
                big_r = mat_mul(&big_r, &expm(scale(h, xi)));
            }
        }
        let f = add(rod.tip_force_n, scale(rod.payload_kg, g));
        v -= dot(f, r);
        (v, r, big_r)
    }

    fn energy(&self, x: &[f64]) -> f64 {
        let mut e = self.potential(x).0;
        for (j, v) in x.iter().enumerate() {
            let s = &self.rod.sections[j / (3 * self.per_section)];
            let h = s.length_m / self.per_section as f64;
            let c = j % 3;
            let stiff = if c == 2 { s.gj_n_m2 } else { s.ei_n_m2 };
            let d = v - s.moment_n_m[c] / stiff;
            e += 0.5 * h * stiff * d * d;
        }
        e
    }

    fn grad(&self, x: &[f64]) -> Vec<f64> {
        let rod = self.rod;
        let mut out = vec![0.0; x.len()];
        let d = 1e-4;
        for j in 0..x.len() {
            let k = j / (3 * self.per_section);
            let s = &rod.sections[k];
            let h = s.length_m / self.per_section as f64;
            let c = j % 3;
            let stiff = if c == 2 { s.gj_n_m2 } else { s.ei_n_m2 };
            let u_hat = s.moment_n_m[c] / stiff;
            let mut xp = x.to_vec();
            let mut at = |dx: f64| {
                xp[j] = x[j] + dx;
                self.potential(&xp).0
            };
            // Fourth-order central difference of the load potential.
            let dv = (-at(2.0 * d) + 8.0 * at(d) - 8.0 * at(-d) + at(-2.0 * d)) / (12.0 * d);
            out[j] = h * stiff * (x[j] - u_hat) + dv;
        }
        out
    }

    fn solve(&self) -> (Vec3, usize) {
        // Start from the weightless solution ξ = û.
        let mut x: Vec<f64> = Vec::with_capacity(self.dofs());
        for s in &self.rod.sections {
            for _ in 0..self.per_section {
                x.extend(s.preferred_curvature());
            }
        }
        let it = newton_fd(&mut x, &|x| self.energy(x), &|x| self.grad(x), 1e-11, 60);
        (self.potential(&x).1, it)
    }
}

// ---------------------------------------------------------------------------------------
// Prototype 1b: GVS with a polynomial strain per section (Legendre P₀…P_{n−1} in each of the
// three components), the kinematics integrated with RK4 on (r, R) at `SUBSTEPS` per section
// (a floor of ~10⁻⁸ m, shown by the weightless case) and the weight by Simpson's rule.

const SUBSTEPS: usize = 160;

struct GvsPoly<'a> {
    rod: &'a Rod,
    modes: usize,
    last_tip: std::cell::Cell<Vec3>,
}

fn legendre(n: usize, x: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return 1.0;
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    p1
}

impl GvsPoly<'_> {
    fn dofs(&self) -> usize {
        3 * self.modes * self.rod.sections.len()
    }

    fn strain(&self, x: &[f64], k: usize, t: f64) -> Vec3 {
        let base = 3 * self.modes * k;
        let mut u = [0.0; 3];
        for m in 0..self.modes {
            let p = legendre(m, 2.0 * t - 1.0);
            for (c, uc) in u.iter_mut().enumerate() {
                *uc += x[base + 3 * m + c] * p;
            }
        }
        u
    }

    fn energy(&self, x: &[f64]) -> f64 {
        let rod = self.rod;
        let g = rod.gravity_m_s2;
        let mut r = rod.base_position_m;
        let mut big_r = quat_to_matrix(&rod.base_orientation);
        r = add(r, scale(rod.base_offset_m, column(&big_r, 2)));
        let mut e = 0.0;
        for (k, s) in rod.sections.iter().enumerate() {
            let l = s.length_m;
            let u_hat = s.preferred_curvature();
            // Elastic energy by 5-point Gauss on each of 8 pieces (the integrand is a
            // polynomial of degree ≤ 14).
            for piece in 0..8 {
                for (gx, gw) in GX.iter().zip(GW) {
                    let t = (piece as f64 + gx) / 8.0;
                    let d = sub(self.strain(x, k, t), u_hat);
                    e += gw * l / 8.0
                        * 0.5
                        * (s.ei_n_m2 * (d[0] * d[0] + d[1] * d[1]) + s.gj_n_m2 * d[2] * d[2]);
                }
            }
            let h = l / SUBSTEPS as f64;
            let rhs = |rr: &Mat3, t: f64| -> (Vec3, Mat3) {
                let u = self.strain(x, k, t);
                let w = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
                (column(rr, 2), mat_mul(rr, &w))
            };
            let axpy = |a: &Mat3, h: f64, b: &Mat3| -> Mat3 {
                core::array::from_fn(|i| core::array::from_fn(|j| a[i][j] + h * b[i][j]))
            };
            let mut weight = -s.linear_density_kg_m * dot(g, r) * h / 3.0;
            for i in 0..SUBSTEPS {
                let t0 = i as f64 / SUBSTEPS as f64;
                let dt = 1.0 / SUBSTEPS as f64;
                let (k1r, k1) = rhs(&big_r, t0);
                let (k2r, k2) = rhs(&axpy(&big_r, 0.5 * h, &k1), t0 + 0.5 * dt);
                let (k3r, k3) = rhs(&axpy(&big_r, 0.5 * h, &k2), t0 + 0.5 * dt);
                let (k4r, k4) = rhs(&axpy(&big_r, h, &k3), t0 + dt);
                r = add(
                    r,
                    scale(h / 6.0, add(add(k1r, scale(2.0, add(k2r, k3r))), k4r)),
                );
                big_r = core::array::from_fn(|a| {
                    core::array::from_fn(|b| {
                        big_r[a][b] + h / 6.0 * (k1[a][b] + 2.0 * (k2[a][b] + k3[a][b]) + k4[a][b])
                    })
                });
                let wgt = if i + 1 == SUBSTEPS {
                    1.0
                } else if i % 2 == 0 {
                    4.0
                } else {
                    2.0
                };
                weight -= s.linear_density_kg_m * dot(g, r) * wgt * h / 3.0;
            }
            e += weight;
            // The end plate: a rigid offset along the tangent, its weight at its middle.
            if s.plate_length_m > 0.0 || s.plate_mass_kg > 0.0 {
                let d3 = column(&big_r, 2);
                let middle = add(r, scale(0.5 * s.plate_length_m, d3));
                e -= s.plate_mass_kg * dot(g, middle);
                r = add(r, scale(s.plate_length_m, d3));
            }
        }
        let f = add(rod.tip_force_n, scale(rod.payload_kg, g));
        self.last_tip.set(r);
        e - dot(f, r)
    }

    fn solve(&self) -> (Vec3, usize) {
        let (tip, it, _) = self.solve_full();
        (tip, it)
    }

    /// The gradient of the energy by fourth-order central differences.
    fn grad(&self, x: &[f64]) -> Vec<f64> {
        let d = 1e-4;
        (0..x.len())
            .map(|j| {
                let mut xp = x.to_vec();
                let mut at = |dx: f64| {
                    xp[j] = x[j] + dx;
                    self.energy(&xp)
                };
                (-at(2.0 * d) + 8.0 * at(d) - 8.0 * at(-d) + at(-2.0 * d)) / (12.0 * d)
            })
            .collect()
    }

    /// Tip, Newton iterations and the converged strain coefficients.
    fn solve_full(&self) -> (Vec3, usize, Vec<f64>) {
        let mut x = vec![0.0; self.dofs()];
        for (k, s) in self.rod.sections.iter().enumerate() {
            let base = 3 * self.modes * k;
            x[base..base + 3].copy_from_slice(&s.preferred_curvature());
        }
        let it = newton_fd(&mut x, &|x| self.energy(x), &|x| self.grad(x), 1e-10, 40);
        self.energy(&x);
        (self.last_tip.get(), it, x)
    }
}

// ---------------------------------------------------------------------------------------
// Prototype 2: the spatial ANCF cable (cubic Hermite in r, nodes [r, r']) with a twist
// angle φ per node (linear in the element), `EA = 700 EI / l²` as the planar core.
// Material frame: node reference frames are the smallest rotations of fixed frames (taken
// from the starting guess) onto the current node tangents; inside an element the reference
// frame is the smallest rotation of its first node's; `d₁ = cos φ d₁ʳ + sin φ d₂ʳ`.

struct Ancf<'a> {
    rod: &'a Rod,
    per_section: usize,
    /// Per node: fixed tangent and reference d₁ the node's reference frame is transported
    /// from.
    anchors: Vec<(Vec3, Vec3)>,
}

/// One element's data.
#[derive(Clone, Copy)]
struct El {
    l: f64,
    ei: f64,
    gj: f64,
    ea: f64,
    u_hat: Vec3,
    w: Vec3,
}

impl Ancf<'_> {
    fn nodes(&self) -> usize {
        self.per_section * self.rod.sections.len() + 1
    }

    fn elements(&self) -> Vec<El> {
        let mut v = Vec::new();
        for s in &self.rod.sections {
            let l = s.length_m / self.per_section as f64;
            for _ in 0..self.per_section {
                v.push(El {
                    l,
                    ei: s.ei_n_m2,
                    gj: s.gj_n_m2,
                    ea: 700.0 * s.ei_n_m2 / (l * l),
                    u_hat: s.preferred_curvature(),
                    w: scale(s.linear_density_kg_m, self.rod.gravity_m_s2),
                });
            }
        }
        v
    }

    /// Node reference frame `(d₁ʳ, d₂ʳ)` for the current tangent.
    fn node_frame(&self, i: usize, t: Vec3) -> (Vec3, Vec3) {
        let (a, d1) = self.anchors[i];
        let d1 = transport(a, t, d1);
        (d1, cross(t, d1))
    }

    /// Energy of element `e` from its 14 coordinates `[r_a, r'_a, φ_a, r_b, r'_b, φ_b]`.
    fn element_energy(&self, e: usize, el: &El, q: &[f64]) -> f64 {
        let v = |i: usize| [q[i], q[i + 1], q[i + 2]];
        let (ra, ta, pa, rb, tb, pb) = (v(0), v(3), q[6], v(7), v(10), q[13]);
        let l = el.l;
        let ua = scale(1.0 / norm(ta), ta);
        let ub = scale(1.0 / norm(tb), tb);
        let (fa1, _) = self.node_frame(e, ua);
        let (fb1, fb2) = self.node_frame(e + 1, ub);
        // Reference twist between the nodes: node a's frame transported to b against b's.
        let moved = transport(ua, ub, fa1);
        let psi = dot(moved, fb2).atan2(dot(moved, fb1));
        let dphi = pb - psi - pa;
        let mut energy = 0.0;
        for (x, w) in GX.iter().zip(GW) {
            let x = *x;
            let s1 = 1.0 - 3.0 * x * x + 2.0 * x.powi(3);
            let s2 = l * (x - 2.0 * x * x + x.powi(3));
            let s3 = 3.0 * x * x - 2.0 * x.powi(3);
            let s4 = l * (x.powi(3) - x * x);
            let d1 = (-6.0 * x + 6.0 * x * x) / l;
            let d2 = 1.0 - 4.0 * x + 3.0 * x * x;
            let d3 = (6.0 * x - 6.0 * x * x) / l;
            let d4 = 3.0 * x * x - 2.0 * x;
            let dd1 = (-6.0 + 12.0 * x) / (l * l);
            let dd2 = (-4.0 + 6.0 * x) / l;
            let dd3 = (6.0 - 12.0 * x) / (l * l);
            let dd4 = (6.0 * x - 2.0) / l;
            let comb = |a: f64, b: f64, c: f64, d: f64| {
                add(
                    add(scale(a, ra), scale(b, ta)),
                    add(scale(c, rb), scale(d, tb)),
                )
            };
            let r = comb(s1, s2, s3, s4);
            let rp = comb(d1, d2, d3, d4);
            let rpp = comb(dd1, dd2, dd3, dd4);
            let stretch = norm(rp);
            let t = scale(1.0 / stretch, rp);
            // dt/ds with s the arc length.
            let tp = scale(1.0 / (stretch * stretch), sub(rpp, scale(dot(t, rpp), t)));
            let kappa = cross(t, tp);
            let phi = pa + x * dphi;
            let r1 = transport(ua, t, fa1);
            let r2 = cross(t, r1);
            let m1 = add(scale(phi.cos(), r1), scale(phi.sin(), r2));
            let m2 = cross(t, m1);
            // Twist `r₁'·r₂` of the transported frame along s (smallest rotation from ua;
            // checked against a finite difference of `transport`).
            let ref_twist = -dot(cross(ua, t), tp) / (1.0 + dot(ua, t));
            let u = [
                dot(kappa, m1),
                dot(kappa, m2),
                dphi / (l * stretch) + ref_twist,
            ];
            let eps = 0.5 * (stretch * stretch - 1.0);
            let du = sub(u, el.u_hat);
            let bend = 0.5 * el.ei * (du[0] * du[0] + du[1] * du[1]) + 0.5 * el.gj * du[2] * du[2];
            energy += w * l * (bend * stretch + 0.5 * el.ea * eps * eps - dot(el.w, r));
        }
        energy
    }

    /// Free coordinates: nodes 1.. (node 0 is clamped): 7 per node.
    fn full(&self, x: &[f64]) -> Vec<f64> {
        let rod = self.rod;
        let r0 = quat_to_matrix(&rod.base_orientation);
        let mut q = Vec::with_capacity(7 * self.nodes());
        q.extend(add(
            rod.base_position_m,
            scale(rod.base_offset_m, column(&r0, 2)),
        ));
        q.extend(column(&r0, 2));
        q.push(0.0);
        q.extend_from_slice(x);
        q
    }

    fn energy(&self, x: &[f64]) -> f64 {
        let q = self.full(x);
        let mut e = 0.0;
        for (i, el) in self.elements().iter().enumerate() {
            e += self.element_energy(i, el, &q[7 * i..7 * i + 14]);
        }
        let f = add(
            self.rod.tip_force_n,
            scale(self.rod.payload_kg, self.rod.gravity_m_s2),
        );
        let n = q.len() - 7;
        e - dot(f, [q[n], q[n + 1], q[n + 2]])
    }

    fn grad(&self, x: &[f64]) -> Vec<f64> {
        let q = self.full(x);
        let els = self.elements();
        let mut g = vec![0.0; q.len()];
        let d = 1e-5;
        for (e, el) in els.iter().enumerate() {
            let mut loc: Vec<f64> = q[7 * e..7 * e + 14].to_vec();
            for j in 0..14 {
                let base = loc[j];
                let mut at = |dx: f64| {
                    loc[j] = base + dx;
                    let v = self.element_energy(e, el, &loc);
                    loc[j] = base;
                    v
                };
                let dv = (-at(2.0 * d) + 8.0 * at(d) - 8.0 * at(-d) + at(-2.0 * d)) / (12.0 * d);
                g[7 * e + j] += dv;
            }
        }
        // Tip loads.
        let f = add(
            self.rod.tip_force_n,
            scale(self.rod.payload_kg, self.rod.gravity_m_s2),
        );
        let n = q.len() - 7;
        for i in 0..3 {
            g[n + i] -= f[i];
        }
        g[7..].to_vec()
    }

    /// The element-by-element FD Hessian (banded: the Hessian of each element's gradient).
    fn hessian(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let q = self.full(x);
        let els = self.elements();
        let n = q.len();
        let mut h = vec![vec![0.0; n]; n];
        let (d, dh) = (1e-5, 1e-4);
        let elem_grad = |e: usize, el: &El, loc: &mut Vec<f64>| -> [f64; 14] {
            core::array::from_fn(|j| {
                let base = loc[j];
                let mut at = |dx: f64| {
                    loc[j] = base + dx;
                    let v = self.element_energy(e, el, loc);
                    loc[j] = base;
                    v
                };
                (-at(2.0 * d) + 8.0 * at(d) - 8.0 * at(-d) + at(-2.0 * d)) / (12.0 * d)
            })
        };
        for (e, el) in els.iter().enumerate() {
            let mut loc: Vec<f64> = q[7 * e..7 * e + 14].to_vec();
            for j in 0..14 {
                let base = loc[j];
                loc[j] = base + dh;
                let gp = elem_grad(e, el, &mut loc);
                loc[j] = base - dh;
                let gm = elem_grad(e, el, &mut loc);
                loc[j] = base;
                for i in 0..14 {
                    h[7 * e + i][7 * e + j] += (gp[i] - gm[i]) / (2.0 * dh);
                }
            }
        }
        let mut out: Vec<Vec<f64>> = h[7..].iter().map(|r| r[7..].to_vec()).collect();
        for i in 0..out.len() {
            for j in 0..i {
                let m = 0.5 * (out[i][j] + out[j][i]);
                out[i][j] = m;
                out[j][i] = m;
            }
        }
        out
    }
}

/// The ANCF prototype started from the exact shape sampled at its nodes.
fn ancf_solve(rod: &Rod, per_section: usize, exact: &ancf_suite::spatial::Shape) -> (Vec3, usize) {
    // Node arc lengths (no plates in these cases).
    let mut node_s = vec![rod.base_offset_m];
    for s in &rod.sections {
        let start = *node_s.last().unwrap();
        for e in 1..=per_section {
            node_s.push(start + s.length_m * e as f64 / per_section as f64);
        }
    }
    let samples = exact.samples();
    let at = |s: f64| {
        samples
            .iter()
            .min_by(|a, b| {
                (a.arc_length_m - s)
                    .abs()
                    .total_cmp(&(b.arc_length_m - s).abs())
            })
            .copied()
            .unwrap()
    };
    let mut anchors = Vec::new();
    let mut x = Vec::new();
    for (i, s) in node_s.iter().enumerate() {
        let p = at(*s);
        assert!(
            (p.arc_length_m - s).abs() < 1e-12,
            "node not on the reference grid"
        );
        let r = p.rotation();
        anchors.push((column(&r, 2), column(&r, 0)));
        if i > 0 {
            x.extend(p.position_m);
            x.extend(column(&r, 2));
            x.push(0.0);
        }
    }
    let a = Ancf {
        rod,
        per_section,
        anchors,
    };
    let energy = |x: &[f64]| a.energy(x);
    let grad = |x: &[f64]| a.grad(x);
    let hess = |x: &[f64]| a.hessian(x);
    let obj = Objective {
        energy: &energy,
        grad: &grad,
        hess: &hess,
    };
    let it = newton(&mut x, &obj, 1e-10, 300);
    let n = x.len();
    ([x[n - 7], x[n - 6], x[n - 5]], it)
}

// ---------------------------------------------------------------------------------------
// Figures.

/// A line through these points (pixels), 1.5 px wide.
fn svg_polyline(s: &mut String, pixels: &[(f64, f64)], color: &str) {
    let line: Vec<String> = pixels
        .iter()
        .map(|p| format!("{:.1},{:.1}", p.0, p.1))
        .collect();
    let _ = writeln!(
        s,
        "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"/>",
        line.join(" ")
    );
}

/// A dot of radius 3 px at this point (pixels).
fn svg_dot(s: &mut String, p: (f64, f64), color: &str) {
    let _ = writeln!(
        s,
        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{color}\"/>",
        p.0, p.1
    );
}

/// A named curve of (x, y) points in one colour.
type Series = (String, &'static str, Vec<(f64, f64)>);

fn svg_loglog(path: &str, title: &str, series: &[Series], xlabel: &str, ylabel: &str) {
    let (w, h, m) = (640.0, 420.0, 60.0);
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.2.iter().copied()).collect();
    let lx = |v: f64| v.log10();
    let (x0, x1) = (
        all.iter()
            .map(|p| lx(p.0))
            .fold(f64::INFINITY, f64::min)
            .floor(),
        all.iter()
            .map(|p| lx(p.0))
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil(),
    );
    let (y0, y1) = (
        all.iter()
            .map(|p| lx(p.1))
            .fold(f64::INFINITY, f64::min)
            .floor(),
        all.iter()
            .map(|p| lx(p.1))
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil(),
    );
    let px = |v: f64| m + (lx(v) - x0) / (x1 - x0) * (w - 2.0 * m);
    let py = |v: f64| h - m - (lx(v) - y0) / (y1 - y0) * (h - 2.0 * m);
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{title}</text>\n",
        w / 2.0
    );
    let _ = writeln!(
        s,
        "<rect x=\"{m}\" y=\"{m}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
        w - 2.0 * m,
        h - 2.0 * m
    );
    for e in (x0 as i32)..=(x1 as i32) {
        let x = px(10f64.powi(e));
        let _ = writeln!(s, "<line x1=\"{x}\" y1=\"{m}\" x2=\"{x}\" y2=\"{}\" stroke=\"#ddd\"/><text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">1e{e}</text>", h - m, h - m + 16.0);
    }
    for e in (y0 as i32)..=(y1 as i32) {
        let y = py(10f64.powi(e));
        let _ = writeln!(s, "<line x1=\"{m}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">1e{e}</text>", w - m, m - 4.0, y + 4.0);
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{xlabel}</text>",
        w / 2.0,
        h - 14.0
    );
    let _ = writeln!(s, "<text x=\"14\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {})\">{ylabel}</text>", h / 2.0, h / 2.0);
    for (i, (name, color, pts)) in series.iter().enumerate() {
        let pixels: Vec<(f64, f64)> = pts.iter().map(|p| (px(p.0), py(p.1))).collect();
        svg_polyline(&mut s, &pixels, color);
        for p in pixels {
            svg_dot(&mut s, p, color);
        }
        if !name.is_empty() {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" fill=\"{color}\">{name}</text>",
                w - m - 230.0,
                h - m - 50.0 + 15.0 * i as f64
            );
        }
    }
    s.push_str("</svg>\n");
    std::fs::write(path, s).expect("write figure");
}

fn main() {
    let _ = std::fs::create_dir_all(FIGURES);
    let colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
    let mut series = Vec::new();
    println!("## Accuracy per degree of freedom (tip error against the exact rod, m)\n");
    println!("| case | n per section | dof (GVS) | GVS constant/element | GVS polynomial/section | Newton | dof (ANCF) | ANCF+twist | Newton |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (ci, case) in cases().iter().enumerate() {
        let exact = case
            .rod
            .solve_with(&ancf_suite::spatial::Options {
                steps_per_section: Some(512),
                ..Default::default()
            })
            .expect("reference");
        let tip = exact.tip.position_m;
        let mut gvs_pts = Vec::new();
        let mut ancf_pts = Vec::new();
        let mut poly_pts = Vec::new();
        for n in [2usize, 4, 8] {
            let g = Gvs {
                rod: &case.rod,
                per_section: n,
            };
            let (gt, git) = g.solve();
            let ge = norm(sub(gt, tip));
            let (at, ait) = ancf_solve(&case.rod, n, &exact);
            let ae = norm(sub(at, tip));
            let gd = g.dofs();
            let ad = 7 * n * case.rod.sections.len();
            let gp = GvsPoly {
                rod: &case.rod,
                modes: n,
                last_tip: std::cell::Cell::new([0.0; 3]),
            };
            let (pt, pit) = gp.solve();
            let pe = norm(sub(pt, tip));
            println!("| {} | {n} | {gd} | {ge:.2e} | {pe:.2e} | {git} / {pit} | {ad} | {ae:.2e} | {ait} |", case.name);
            gvs_pts.push((gd as f64, ge.max(1e-16)));
            ancf_pts.push((ad as f64, ae.max(1e-16)));
            poly_pts.push((gd as f64, pe.max(1e-16)));
        }
        // Colour by formulation; the legend once (the cases are the table's rows).
        let label = |name: &str| {
            if ci == 0 {
                name.to_string()
            } else {
                String::new()
            }
        };
        series.push((
            label("GVS, constant strain per element"),
            colors[0],
            gvs_pts,
        ));
        series.push((label("ANCF cable + twist coordinate"), colors[1], ancf_pts));
        series.push((
            label("GVS, Legendre strain per section"),
            colors[2],
            poly_pts,
        ));
    }
    svg_loglog(
        &format!("{FIGURES}/spatial-accuracy.svg"),
        "Tip error against the exact spatial rod, four arm cases (2/4/8 per section)",
        &series,
        "degrees of freedom",
        "tip error, m",
    );

    // The stability case: the paper robot horizontal, 60 g, 200 kPa per section.
    println!("\n## Stability of the horizontal paper arm (GJ = EI / 1.5 unless stated)\n");
    println!("| pressures kPa | payload g | GJ/EI | planar stable | spatial stable | det η(0) | tip (x, y) m | tip z after 1 mN sideways | ");
    println!("|---|---|---|---|---|---|---|---|");
    for p in [
        [200.0, 200.0],
        [200.0, 0.0],
        [-200.0, -200.0],
        [200.0, -200.0],
    ]
    .iter()
    {
        for grams in [0.0, 30.0, 60.0] {
            for ratio in [1.0 / 1.5, 1.0, 1.0 / 3.0] {
                let planar = kirchhoff::Rod::paper(0.0, *p, grams * 1e-3);
                let planar_shape = planar.solve();
                let planar_stable = planar_shape.as_ref().map(|s| s.stable);
                let rod = Rod::planar(&planar, ratio);
                let Ok(s) = rod.solve() else {
                    println!("| {p:?} | {grams} | {ratio:.2} | {planar_stable:?} | failed | | | |");
                    continue;
                };
                // Out-of-plane perturbation: 1 mN sideways at the tip.
                let pert = rod.clone().with_tip_wrench([0.0, 0.0, 1e-3], [0.0; 3]);
                let dz = pert
                    .solve()
                    .map(|s| s.tip.position_m[2])
                    .unwrap_or(f64::NAN);
                println!(
                    "| {p:?} | {grams} | {ratio:.2} | {} | {} | {:.3e} | ({:.4}, {:.4}) | {dz:.3e} |",
                    planar_stable.map(|b| b.to_string()).unwrap_or_else(|e| e.to_string()),
                    s.stable,
                    s.jacobi_det,
                    s.tip.position_m[0],
                    s.tip.position_m[1]
                );
            }
        }
    }
    // det η(0) against payload for the 200/200 kPa arm at GJ = EI/1.5, and GJ scan.
    let mut curve = Vec::new();
    for i in 0..=30 {
        let grams = 2.0 * i as f64;
        let rod = Rod::planar(
            &kirchhoff::Rod::paper(0.0, [200.0, 200.0], grams * 1e-3),
            1.0 / 1.5,
        );
        if let Ok(s) = rod.solve() {
            curve.push((grams, s.jacobi_det, s.stable));
        }
    }
    println!("\n200/200 kPa, horizontal, GJ = EI/1.5: payload g, det η(0), stable");
    for c in &curve {
        println!("{:.0} {:.4e} {}", c.0, c.1, c.2);
    }
    svg_det(&format!("{FIGURES}/spatial-stability.svg"), &curve);
    let bisect = |mut lo: f64, mut hi: f64, stable_at: &dyn Fn(f64) -> bool| {
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if stable_at(mid) == stable_at(lo) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let stable = |grams: f64, ratio: f64| {
        Rod::planar(
            &kirchhoff::Rod::paper(0.0, [200.0, 200.0], grams * 1e-3),
            ratio,
        )
        .solve()
        .map(|s| s.stable)
        .unwrap_or(false)
    };
    println!(
        "200/200 kPa horizontal: critical payload at GJ = EI/1.5: {:.3} g; critical GJ/EI at 60 g: {:.4}; at 0 g: {:.4}",
        bisect(0.0, 4.0, &|g| stable(g, 1.0 / 1.5)),
        bisect(0.5, 1.0, &|r| stable(60.0, r)),
        bisect(0.3, 1.0, &|r| stable(0.0, r)),
    );
    // A third, independent view: the same arm in the Legendre-strain prototype (6 modes per
    // section, plates included), whose Newton matrix is the energy Hessian. The number of its
    // negative eigenvalues is the number of negative pivots of LDLᵀ (Sylvester's law of
    // inertia).
    println!("\n200/200 kPa, 60 g, horizontal: the Legendre-strain prototype's energy Hessian");
    for ratio in [1.0 / 1.5, 1.0] {
        let rod = Rod::planar(&kirchhoff::Rod::paper(0.0, [200.0, 200.0], 0.06), ratio);
        let exact = rod.solve().expect("reference");
        let gp = GvsPoly {
            rod: &rod,
            modes: 6,
            last_tip: std::cell::Cell::new([0.0; 3]),
        };
        let (tip, _, x) = gp.solve_full();
        let h = fd_hessian(&x, &|x| gp.grad(x), 1e-3);
        let (negative, smallest) = inertia(h);
        println!(
            "GJ/EI = {ratio:.3}: tip differs from the reference by {:.2e} m; negative eigenvalues {negative}; smallest |pivot| {smallest:.2e}; reference stable {}",
            norm(sub(tip, exact.tip.position_m)),
            exact.stable
        );
    }
    let t0 = Instant::now();
    let rod = Rod::planar(&kirchhoff::Rod::paper(0.0, [200.0, 200.0], 0.06), 1.0 / 1.5);
    let reps = 20;
    for _ in 0..reps {
        let _ = rod.solve();
    }
    println!(
        "\nreference solve (paper robot with plates, load path + stability): {:.2} ms",
        t0.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
}

/// The number of negative pivots of `LDLᵀ` without pivoting (the negative eigenvalues, when
/// no pivot vanishes) and the smallest pivot's size.
fn inertia(mut a: Vec<Vec<f64>>) -> (usize, f64) {
    let n = a.len();
    let mut negative = 0;
    let mut smallest = f64::INFINITY;
    for k in 0..n {
        let d = a[k][k];
        smallest = smallest.min(d.abs());
        if d < 0.0 {
            negative += 1;
        }
        for i in k + 1..n {
            let f = a[i][k] / d;
            for j in k + 1..n {
                a[i][j] -= f * a[k][j];
            }
        }
    }
    (negative, smallest)
}

fn svg_det(path: &str, curve: &[(f64, f64, bool)]) {
    let (w, h, m) = (640.0, 360.0, 60.0);
    let ymax = curve
        .iter()
        .map(|c| c.1.abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    let xmax = curve.iter().map(|c| c.0).fold(0.0, f64::max).max(1.0);
    let px = |x: f64| m + x / xmax * (w - 2.0 * m);
    let py = |y: f64| h / 2.0 - y / ymax * (h / 2.0 - m);
    let mut s = String::new();
    let _ = writeln!(s, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\"><rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(s, "<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">Horizontal paper arm, 200/200 kPa, GJ = EI/1.5: Jacobi determinant at the clamp</text>", w / 2.0);
    let _ = writeln!(s, "<rect x=\"{m}\" y=\"{m}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/><line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#888\"/>", w - 2.0 * m, h - 2.0 * m, h / 2.0, w - m, h / 2.0);
    let pixels: Vec<(f64, f64)> = curve.iter().map(|c| (px(c.0), py(c.1))).collect();
    svg_polyline(&mut s, &pixels, "#1f77b4");
    for (p, c) in pixels.into_iter().zip(curve) {
        svg_dot(&mut s, p, if c.2 { "#2ca02c" } else { "#d62728" });
    }
    for g in [0.0, 20.0, 40.0, 60.0] {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{g}</text>",
            px(g),
            h - m + 16.0
        );
    }
    let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">payload, g (green: stable, red: unstable out of plane)</text>", w / 2.0, h - 14.0);
    let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{ymax:.2e}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">0</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.2e}</text>", m - 4.0, m + 4.0, m - 4.0, h / 2.0 + 4.0, m - 4.0, h - m + 4.0, -ymax);
    s.push_str("</svg>\n");
    std::fs::write(path, s).expect("write figure");
}
