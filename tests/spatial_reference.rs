//! The spatial Kirchhoff rod (`ancf_suite::spatial`) against closed forms and independent
//! references: arcs in arbitrary planes (pure end moment; uniform preferred curvature from
//! chambers), helices (pure moment with `GJ ≠ EI`; Kirchhoff's helix under an axial wrench),
//! torsion, small out-of-plane deflections (straight cantilever `wL⁴/8EI`; a curved
//! cantilever loaded out of its plane, bending and torsion, by Castigliano's theorem), the
//! planar reference rod (`ancf_suite::kirchhoff`), Greenhill's and Euler's columns for the
//! stability test, and RK6 against RK4 and against itself on a finer grid.
//!
//! Run with `cargo test --release --test spatial_reference -- --nocapture` for the numbers.

use ancf_suite::kirchhoff;
use ancf_suite::spatial::algebra::{
    add, column, cross, dot, from_columns, mat_mul, mat_vec, norm, scale, sub,
};
use ancf_suite::spatial::{
    quat_from_axis_angle, quat_from_matrix, quat_to_matrix, Integrator, Mat3, Options, Quat, Rod,
    Section, Shape, Vec3,
};
use ancf_suite::Rng;
use std::f64::consts::PI;

/// Rotation by `angle` about the unit `axis` (Rodrigues).
fn rot(axis: Vec3, angle: f64) -> Mat3 {
    quat_to_matrix(&quat_from_axis_angle(axis, angle))
}
fn mat_dist(a: &Mat3, b: &Mat3) -> f64 {
    (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| (a[i][j] - b[i][j]).abs())
        .fold(0.0, f64::max)
}

fn random_quat(rng: &mut Rng) -> Quat {
    loop {
        let q = [rng.sym(), rng.sym(), rng.sym(), rng.sym()];
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 0.1 && n < 1.0 {
            return q.map(|x| x / n);
        }
    }
}

fn random_unit(rng: &mut Rng) -> Vec3 {
    loop {
        let v = [rng.sym(), rng.sym(), rng.sym()];
        let n = norm(v);
        if n > 0.1 && n < 1.0 {
            return scale(1.0 / n, v);
        }
    }
}

fn solve(rod: &Rod) -> Shape {
    rod.solve().unwrap_or_else(|e| panic!("{e}"))
}

/// Tip position and rotation matrix.
fn tip(shape: &Shape) -> (Vec3, Mat3) {
    (shape.tip.position_m, shape.tip.rotation())
}

/// The worst tip-position and tip-frame errors over a group of closed-form cases.
#[derive(Debug, Default)]
struct TipErrors {
    position_m: f64,
    frame: f64,
}

impl TipErrors {
    /// One case: the computed tip against the exact position and frame.
    fn record(&mut self, shape: &Shape, exact: (Vec3, Mat3)) {
        let (p, r) = tip(shape);
        self.position_m = self.position_m.max(norm(sub(p, exact.0)));
        self.frame = self.frame.max(mat_dist(&r, &exact.1));
    }

    /// Prints the group's errors and holds them to the reference's accuracy (1e-12 m for
    /// the position, 1e-11 for the frame's entries).
    fn check(&self, what: &str) {
        println!(
            "{what}: tip {:.2e} m, frame {:.2e}",
            self.position_m, self.frame
        );
        assert!(
            self.position_m < 1e-12 && self.frame < 1e-11,
            "{what}: {self:?}"
        );
    }
}

/// Default options with this many steps per flexible part.
fn steps(n: usize) -> Options {
    Options {
        steps_per_section: Some(n),
        ..Options::default()
    }
}

/// Flexural rigidity of the paper robot's first section (`kirchhoff::Rod::paper`), N·m².
const EI: f64 = 0.0231;
/// Its flexible length, m.
const L: f64 = 0.1528;

#[test]
fn arcs_in_arbitrary_planes_under_a_pure_end_moment() {
    // m ≡ M (no forces): with M ⊥ d₃(0) and an isotropic section d₃ turns about M at rate
    // κ = |M|/EI, a circular arc of radius 1/κ in the plane normal to M, and the whole frame
    // turns rigidly: R(L) = Rot(M̂, κL) R(0).
    let mut rng = Rng::new(14);
    let mut worst = TipErrors::default();
    for deg in [30.0f64, 90.0, 180.0, 270.0, 360.0] {
        for _ in 0..4 {
            let q = random_quat(&mut rng);
            let r0 = quat_to_matrix(&q);
            let d3 = column(&r0, 2);
            let phi = rng.range(0.0, 2.0 * PI);
            let e = add(
                scale(phi.cos(), column(&r0, 0)),
                scale(phi.sin(), column(&r0, 1)),
            );
            let kappa = deg.to_radians() / L;
            let m = scale(EI * kappa, e);
            let rod = Rod::new(vec![Section::new(L, EI, EI / 1.5)], q)
                .with_base_position([0.1, -0.2, 0.3])
                .with_tip_wrench([0.0; 3], m);
            let shape = solve(&rod);
            let kl = kappa * L;
            let exact = add(
                [0.1, -0.2, 0.3],
                scale(
                    1.0 / kappa,
                    add(scale(kl.sin(), d3), scale(1.0 - kl.cos(), cross(e, d3))),
                ),
            );
            worst.record(&shape, (exact, mat_mul(&rot(e, kl), &r0)));
        }
    }
    worst.check("arcs, pure moment");
}

/// The closed form of a rod with constant body curvature `u` from the clamp at the origin
/// with frame `r0`: `R(s) = R₀ exp(s [u]ₓ)`, and `r(L) = R₀ ∫₀ᴸ exp(s [u]ₓ) e₃ ds`
/// (Rodrigues' formula integrated).
fn constant_curvature(r0: &Mat3, u: Vec3, l: f64) -> (Vec3, Mat3) {
    let k = norm(u);
    let a = scale(1.0 / k, u);
    let e3 = [0.0, 0.0, 1.0];
    let along = dot(a, e3);
    let perp = sub(e3, scale(along, a));
    let local = add(
        add(scale(along * l, a), scale((k * l).sin() / k, perp)),
        scale((1.0 - (k * l).cos()) / k, cross(a, e3)),
    );
    (mat_vec(r0, local), mat_mul(r0, &rot(a, k * l)))
}

#[test]
fn preferred_curvature_from_chambers_gives_arcs_and_helices() {
    // Weightless, unloaded: u ≡ û = K⁻¹ M exactly (m ≡ 0), any number of sections.
    let mut rng = Rng::new(3);
    let mut worst = TipErrors::default();
    for case in 0..12 {
        let q = random_quat(&mut rng);
        let gj = EI / 1.5;
        // Three chambers 120° apart with random non-negative torques; half the cases add a
        // twisting moment (a helix instead of an arc).
        let mut s = Section::new(L, EI, gj);
        for i in 0..3 {
            s = s.with_chamber(
                rng.range(0.0, 0.1) + i as f64 * 2.0 * PI / 3.0,
                rng.range(0.0, 0.3),
            );
        }
        if case % 2 == 1 {
            s.moment_n_m[2] = rng.range(-0.1, 0.1);
        }
        let m = s.moment_n_m;
        let u = [m[0] / EI, m[1] / EI, m[2] / gj];
        let shape = solve(&Rod::new(vec![s], q));
        worst.record(&shape, constant_curvature(&quat_to_matrix(&q), u, L));
    }
    worst.check("preferred curvature");
}

#[test]
fn a_chamber_bends_its_section_away_from_itself() {
    // The documented sign convention: a chamber at α (from d₁ towards d₂) with τ > 0 turns
    // the tangent towards −c(α), c(α) = cos α d₁ + sin α d₂, by the angle τL/EI.
    for deg in [0.0f64, 90.0, 135.0, 250.0] {
        let a = deg.to_radians();
        let tau = 0.1;
        let s = Section::new(L, EI, EI / 1.5).with_chamber(a, tau);
        let shape = solve(&Rod::new(vec![s], [1.0, 0.0, 0.0, 0.0]));
        let t = shape.tip.tangent();
        let c = [a.cos(), a.sin(), 0.0];
        let angle = tau * L / EI;
        assert!((dot(t, c) + angle.sin()).abs() < 1e-12, "{deg}°: {t:?}");
        assert!((t[2] - angle.cos()).abs() < 1e-12);
    }
    // Three equal chambers 120° apart cancel: the section stays straight.
    let mut s = Section::new(L, EI, EI / 1.5);
    for i in 0..3 {
        s = s.with_chamber(0.3 + i as f64 * 2.0 * PI / 3.0, 0.2);
    }
    let shape = solve(&Rod::new(vec![s], [1.0, 0.0, 0.0, 0.0]));
    assert!(norm(sub(shape.tip.position_m, [0.0, 0.0, L])) < 1e-15);
}

#[test]
fn helix_under_a_pure_moment_with_torsion_softer_than_bending() {
    // m ≡ M, isotropic section: ω = B M = M/EI + (1/GJ − 1/EI)(M·d₃) d₃, so d₃' = (M/EI) × d₃:
    // the tangent precesses about M at Ω = |M|/EI (a helix with axis M), M·d₃ stays constant,
    // and R(s) = Rot(M̂, Ωs) R₀ Rot(e₃, c s) with c = (1/GJ − 1/EI) M·d₃(0).
    let mut rng = Rng::new(99);
    let mut worst = TipErrors::default();
    for _ in 0..8 {
        let q = random_quat(&mut rng);
        let r0 = quat_to_matrix(&q);
        let gj = EI / rng.range(1.2, 3.0);
        let mhat = random_unit(&mut rng);
        let omega = rng.range(2.0, 30.0);
        let m = scale(EI * omega, mhat);
        let rod = Rod::new(vec![Section::new(L, EI, gj)], q).with_tip_wrench([0.0; 3], m);
        let shape = solve(&rod);
        let d3 = column(&r0, 2);
        let along = dot(mhat, d3);
        let perp = sub(d3, scale(along, mhat));
        let w = omega * L;
        let exact = add(
            add(scale(along * L, mhat), scale(w.sin() / omega, perp)),
            scale((1.0 - w.cos()) / omega, cross(mhat, perp)),
        );
        let c = (1.0 / gj - 1.0 / EI) * dot(m, d3);
        let r_exact = mat_mul(&mat_mul(&rot(mhat, w), &r0), &rot([0.0, 0.0, 1.0], c * L));
        worst.record(&shape, (exact, r_exact));
    }
    worst.check("helix, pure moment");
}

/// Kirchhoff's helix under an axial wrench (Love, *A Treatise on the Mathematical Theory of
/// Elasticity*, 4th ed., §§270–271; Antman, *Nonlinear Problems of Elasticity*, 2nd ed.,
/// §8.7). A uniform helix whose material frame turns rigidly about the axis `e_z` at the rate
/// `Ω` (Darboux vector `ω = Ω e_z`), tangent at the constant angle `β` to the axis
/// (curvature `Ω sin β`, torsion `Ω cos β`, radius `a = sin β / Ω`, twist `u₃ = Ω cos β`),
/// has `m = R K Rᵀ ω = EI Ω e_z + (GJ − EI) u₃ d₃`, hence
/// `m' = (GJ − EI) u₃ ω × d₃`, which balances `m' = n × d₃` with the axial force
/// `n = F e_z`, `F = (GJ − EI) Ω² cos β`. The wrench about the helix axis is that force and
/// the axial moment `Ω (EI sin² β + GJ cos² β) e_z`; at the rod's free end the internal
/// moment is `m(L)` above. With `GJ ≠ EI` the force is not zero, so the case exercises the
/// force–moment coupling.
#[test]
fn kirchhoff_helix_under_an_axial_wrench() {
    let mut worst = TipErrors::default();
    for (gj_ratio, omega, beta_deg, l) in [
        (1.0 / 1.5, 8.0, 50.0, 0.4),
        (1.0 / 1.5, 15.0, 70.0, 0.3),
        (1.0 / 3.0, 5.0, 30.0, 0.5),
        (1.3, 10.0, 80.0, 0.3),
    ] {
        let gj = EI * gj_ratio;
        let b = f64::to_radians(beta_deg);
        let d3_0 = [0.0, b.sin(), b.cos()];
        let d1 = [1.0, 0.0, 0.0];
        let d2 = cross(d3_0, d1);
        let r0 = from_columns(d1, d2, d3_0);
        let ez = [0.0, 0.0, 1.0];
        let r_exact = mat_mul(&rot(ez, omega * l), &r0);
        let d3_l = column(&r_exact, 2);
        let u3 = omega * b.cos();
        let force = scale((gj - EI) * omega * u3, ez);
        let moment = add(scale(EI * omega, ez), scale((gj - EI) * u3, d3_l));
        let q = quat_from_matrix(&r0);
        let rod = Rod::new(vec![Section::new(l, EI, gj)], q).with_tip_wrench(force, moment);
        let a = b.sin() / omega;
        let phi = omega * l;
        let exact = [a * (phi.cos() - 1.0), a * phi.sin(), l * b.cos()];
        worst.record(&solve(&rod), (exact, r_exact));
    }
    worst.check("Kirchhoff helix");
}

#[test]
fn torsion_of_a_straight_rod() {
    // A pure twisting moment M_t d₃: the rod stays straight and the frame turns about d₃ by
    // M_t L / GJ.
    let mut rng = Rng::new(5);
    for _ in 0..6 {
        let q = random_quat(&mut rng);
        let r0 = quat_to_matrix(&q);
        let gj = EI / rng.range(1.0, 3.0);
        let mt = rng.range(-0.2, 0.2);
        let rod = Rod::new(vec![Section::new(L, EI, gj)], q)
            .with_tip_wrench([0.0; 3], scale(mt, column(&r0, 2)));
        let (p, r) = tip(&solve(&rod));
        assert!(norm(sub(p, scale(L, column(&r0, 2)))) < 1e-15);
        let r_exact = mat_mul(&r0, &rot([0.0, 0.0, 1.0], mt * L / gj));
        assert!(mat_dist(&r, &r_exact) < 1e-12, "{}", mat_dist(&r, &r_exact));
    }
}

#[test]
fn straight_cantilever_sags_by_wl4_over_8ei_in_any_roll() {
    // Horizontal along a random horizontal direction, rolled by a random angle about its
    // axis, gravity −z: δ = w L⁴ / 8EI at δ ≈ 10⁻⁵ L (nonlinear terms ~10⁻¹⁰ relative).
    let mut rng = Rng::new(7);
    for _ in 0..4 {
        let heading = rng.range(0.0, 2.0 * PI);
        let roll = rng.range(0.0, 2.0 * PI);
        let d3 = [heading.cos(), heading.sin(), 0.0];
        let ez = [0.0, 0.0, 1.0];
        let r0 = mat_mul(&from_columns(ez, cross(d3, ez), d3), &rot(ez, roll));
        let q = quat_from_matrix(&r0);
        let g = 9.81;
        let rho = 8.0 * EI * 1e-5 * L / (g * L.powi(4));
        let rod = Rod::new(vec![Section::new(L, EI, EI / 1.5).with_density(rho)], q)
            .with_gravity([0.0, 0.0, -g]);
        let p = solve(&rod).tip.position_m;
        let exact = ancf_suite::uniform_load_deflection(rho * g, L, EI);
        let rel = (-p[2] - exact).abs() / exact;
        assert!(rel < 1e-8, "{rel}");
        // No sideways motion.
        assert!(dot(p, [-d3[1], d3[0], 0.0]).abs() < 1e-15, "{p:?}");
    }
}

/// Small vertical deflection at the tip of a horizontal circular-arc cantilever (radius ρ,
/// opening Φ, curving in the horizontal plane) under its own weight `w` per length, by
/// Castigliano's theorem (linear theory, bending about the in-plane normal and torsion):
/// `δ = ∫ (M_b M_b¹ / EI + T T¹ / GJ) ds`, with `M¹` the moments of a unit vertical tip force.
/// The moments come from nested 20-point Gauss–Legendre quadrature (smooth integrands).
fn curved_cantilever_deflection(rho: f64, phi_end: f64, w: f64, ei: f64, gj: f64) -> f64 {
    let (x, wt) = gauss20();
    let p = |phi: f64| [rho * phi.sin(), rho * (1.0 - phi.cos()), 0.0];
    let ez = [0.0, 0.0, 1.0];
    let quad = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        (0..20).map(|i| wt[i] * f(m + h * x[i])).sum::<f64>() * h
    };
    let integrand = |phi: f64| {
        let t = [phi.cos(), phi.sin(), 0.0];
        let nrm = [-phi.sin(), phi.cos(), 0.0];
        // Moment about p(φ) of the weight beyond (w per length along −z) and of the unit
        // vertical tip force.
        let mw = |k: usize| {
            quad(phi, phi_end, &|psi| {
                cross(sub(p(psi), p(phi)), scale(-w, ez))[k] * rho
            })
        };
        let mw = [mw(0), mw(1), mw(2)];
        let m1 = cross(sub(p(phi_end), p(phi)), ez);
        (dot(mw, nrm) * dot(m1, nrm) / ei + dot(mw, t) * dot(m1, t) / gj) * rho
    };
    let n = 8;
    (0..n)
        .map(|i| {
            let a = phi_end * i as f64 / n as f64;
            let b = phi_end * (i + 1) as f64 / n as f64;
            quad(a, b, &integrand)
        })
        .sum()
}

fn gauss20() -> ([f64; 20], [f64; 20]) {
    // Nodes and weights by Newton on the Legendre polynomial (Golub–Welsch free).
    let n = 20;
    let mut x = [0.0; 20];
    let mut w = [0.0; 20];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                let (mut p0, mut p1) = (1.0, z);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
                w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
                break;
            }
        }
        x[i] = z;
    }
    (x, w)
}

#[test]
fn curved_cantilever_loaded_out_of_its_plane_bends_and_twists() {
    // A section pre-curved by a chamber into a horizontal arc (d₁ = e_z, bending about d₁),
    // sagging under its own weight: out-of-plane bending and torsion together. Castigliano
    // (linear) against the exact rod at δ ≈ 10⁻⁵ L.
    for (deg, gj_ratio) in [(90.0f64, 1.0 / 1.5), (180.0, 1.0 / 1.5), (60.0, 1.0 / 4.0)] {
        let phi_end = deg.to_radians();
        let rho_c = L / phi_end;
        let gj = EI * gj_ratio;
        let g = 9.81;
        let unit = curved_cantilever_deflection(rho_c, phi_end, 1.0, EI, gj);
        let w = 1e-5 * L / unit.abs();
        let exact = w * unit;
        // d₁ = e_z, d₂ = −e_y, d₃ = e_x; body moment (EI κ, 0, 0) curves towards +y.
        let r0: Mat3 = [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]];
        let q = quat_from_matrix(&r0);
        let s = Section::new(L, EI, gj)
            .with_density(w / g)
            .with_moment([EI / rho_c, 0.0, 0.0]);
        let shape = solve(&Rod::new(vec![s], q).with_gravity([0.0, 0.0, -g]));
        let p = shape.tip.position_m;
        let rel = (p[2] - exact).abs() / exact.abs();
        println!("curved cantilever {deg}°, GJ = EI/{:.1}: δ = {:.6e} m, exact {:.6e} m, relative {:.1e}", 1.0 / gj_ratio, p[2], exact, rel);
        assert!(exact < 0.0 && rel < 1e-8, "{rel}");
        // The arc itself is unchanged to first order.
        let arc = [rho_c * phi_end.sin(), rho_c * (1.0 - phi_end.cos())];
        assert!((p[0] - arc[0]).hypot(p[1] - arc[1]) < 1e-8 * L);
    }
}

#[test]
fn planar_cases_agree_with_the_planar_reference() {
    let mut worst = 0.0f64;
    let mut count = 0;
    let mut rng = Rng::new(11);
    for base in [-90.0, 0.0, 30.0] {
        for payload in [0.0, 0.03, 0.06] {
            for p in [
                [200.0, 200.0],
                [-200.0, 200.0],
                [200.0, -200.0],
                [-200.0, -200.0],
                [100.0, 0.0],
            ] {
                let planar = kirchhoff::Rod::paper(base, p, payload);
                let Ok(exact) = planar.solve() else { continue };
                let rod = Rod::planar(&planar, 1.0 / 1.5);
                let shape = solve(&rod);
                let t = shape.tip.position_m;
                let e = (t[0] - exact.tip.x_m)
                    .hypot(t[1] - exact.tip.y_m)
                    .hypot(t[2]);
                let tangent = shape.tip.tangent();
                let angle = tangent[1].atan2(tangent[0]);
                let de = (angle - exact.tip.angle_rad).sin().abs();
                worst = worst.max(e).max(de * 0.1);
                // Same equilibrium seen from a random rotated frame: everything rotates.
                let q = random_quat(&mut rng);
                let big_r = quat_to_matrix(&q);
                let r0 = mat_mul(&big_r, &quat_to_matrix(&rod.base_orientation));
                let mut turned = rod.clone().with_gravity(mat_vec(&big_r, rod.gravity_m_s2));
                turned.base_orientation = quat_from_matrix(&r0);
                let t2 = solve(&turned).tip.position_m;
                worst = worst.max(norm(sub(t2, mat_vec(&big_r, t))));
                // The planar rod's stability agrees with the spatial one's in-plane part
                // only; out of plane the spatial test may flag more, never less.
                assert!(exact.stable || !shape.stable);
                count += 1;
            }
        }
    }
    println!("planar paper robot, {count} cases: tip difference {worst:.2e} m");
    assert!(count >= 30 && worst < 1e-9, "{worst}");
}

#[test]
fn greenhill_and_euler_columns_are_neutral_exactly_at_their_critical_loads() {
    // A straight column clamped pointing up stays straight for any load (the symmetric
    // branch). Its neutral equilibria — a zero of the Jacobi determinant (and of the shooting
    // Jacobian's) — must sit at Greenhill's self-weight limit ρgL³/EI = 7.837347 (Greenhill
    // 1881) and Euler's tip load PL²/EI = π²/4. For an isotropic column both bending planes
    // buckle at once, so the determinant touches zero without changing sign (a double root:
    // the reason `Shape::stable` documents that it sees simple crossings only); the test
    // checks the zero itself.
    let up = [1.0, 0.0, 0.0, 0.0];
    let self_weight = |rho: f64| {
        solve(
            &Rod::new(
                vec![Section::new(1.0, 1.0, 1.0 / 1.5).with_density(rho)],
                up,
            )
            .with_gravity([0.0, 0.0, -1.0]),
        )
    };
    let tip = |p: f64| {
        solve(
            &Rod::new(vec![Section::new(1.0, 1.0, 1.0 / 1.5)], up)
                .with_tip_wrench([0.0, 0.0, -p], [0.0; 3]),
        )
    };
    let d0 = self_weight(0.0).jacobi_det;
    for (name, critical, shape) in [
        ("Greenhill", 7.837347, &self_weight as &dyn Fn(f64) -> Shape),
        ("Euler", PI * PI / 4.0, &tip as &dyn Fn(f64) -> Shape),
    ] {
        let at = |x: f64| shape(x).jacobi_det / d0;
        let (below, on, above) = (at(0.99 * critical), at(critical), at(1.01 * critical));
        let tip_det = shape(critical).tip_jacobian_det / self_weight(0.0).tip_jacobian_det;
        println!("{name}: det η(0) at 0.99/1/1.01 × critical: {below:.2e} {on:.2e} {above:.2e}; shooting Jacobian {tip_det:.2e}");
        assert!(on.abs() < 1e-10 && tip_det.abs() < 1e-10, "{on} {tip_det}");
        assert!(below > 1e-6 && above > 1e-6, "{below} {above}");
    }
    // Hanging down is stable at any load.
    let hanging = Rod::new(
        vec![Section::new(1.0, 1.0, 1.0 / 1.5).with_density(50.0)],
        [0.0, 1.0, 0.0, 0.0],
    )
    .with_gravity([0.0, 0.0, -1.0]);
    assert!(solve(&hanging).stable);
}

/// A general spatial case: two sections of three chambers each, plates, weight, payload,
/// a base pointing sideways and a little up.
fn general_rod() -> Rod {
    let mk = |ei: f64, t: [f64; 3]| {
        let mut s = Section::new(L, ei, ei / 1.5)
            .with_density(0.6)
            .with_plate(0.011, 0.010);
        for (i, tau) in t.iter().enumerate() {
            s = s.with_chamber(i as f64 * 2.0 * PI / 3.0, *tau);
        }
        s
    };
    let q = quat_from_axis_angle([0.3, 1.0, 0.2], 1.3);
    Rod::new(
        vec![mk(0.0231, [0.25, 0.0, 0.1]), mk(0.0184, [0.0, 0.28, 0.05])],
        q,
    )
    .with_base_offset(0.011)
    .with_gravity([0.0, 0.0, -9.81])
    .with_payload(0.04)
}

#[test]
fn rk6_agrees_with_rk4_and_converges_at_order_six() {
    let rod = general_rod();
    let base = solve(&rod);
    let rk4 = rod
        .solve_with(&Options {
            integrator: Integrator::Rk4,
            ..Options::default()
        })
        .unwrap();
    let d = norm(sub(base.tip.position_m, rk4.tip.position_m));
    let at = |n: usize| rod.solve_with(&steps(n)).unwrap().tip.position_m;
    let (a, b, c) = (at(16), at(32), at(64));
    let order = (norm(sub(a, b)) / norm(sub(b, c))).log2();
    println!(
        "general rod: tip {:?}, RK6 vs RK4 {d:.2e} m, RK6 16/32/64 steps: order {order:.2}, \
         default vs 64 steps {:.2e} m, residual {:.1e}, stable {}",
        base.tip.position_m,
        norm(sub(base.tip.position_m, c)),
        base.residual,
        base.stable
    );
    assert!(d < 1e-10, "{d}");
    assert!((5.5..6.6).contains(&order), "{order}");
    // The out-of-plane case really is spatial and moves off any vertical plane.
    assert!(base.tip.position_m.iter().all(|v| v.abs() > 1e-3));
    // Force balance at the clamp: the total weight.
    let w: f64 = 2.0 * (0.6 * L + 0.010) + 0.04;
    assert!(norm(sub(base.base_force_n, [0.0, 0.0, -9.81 * w])) < 1e-12);
}

#[test]
fn moment_balance_about_the_clamp() {
    // m(0) equals the moment of every weight about the clamp (trapezoid-free: the samples
    // are the RK6 nodes, Simpson on each pair of steps).
    let rod = general_rod();
    let shape = rod.solve_with(&steps(200)).unwrap();
    let s = shape.samples();
    let g = rod.gravity_m_s2;
    let mut moment = cross(shape.tip.position_m, scale(rod.payload_kg, g));
    // Flexible parts: consecutive samples with the same spacing are one part's nodes.
    let mut k = 0;
    let mut i = 0;
    let starts: Vec<f64> = {
        let mut v = Vec::new();
        let mut a = rod.base_offset_m;
        for sec in &rod.sections {
            v.push(a);
            a += sec.length_m + sec.plate_length_m;
        }
        v
    };
    while k < rod.sections.len() {
        let sec = &rod.sections[k];
        while (s[i].arc_length_m - starts[k]).abs() > 1e-12 {
            i += 1;
        }
        let first = i;
        while (s[i].arc_length_m - (starts[k] + sec.length_m)).abs() > 1e-12 {
            i += 1;
        }
        let last = i;
        let n = last - first;
        assert!(n % 2 == 0);
        let h = sec.length_m / n as f64;
        for j in 0..=n {
            let wgt = if j == 0 || j == n {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let r = s[first + j].position_m;
            moment = add(
                moment,
                cross(r, scale(wgt * h / 3.0 * sec.linear_density_kg_m, g)),
            );
        }
        let mid = add(
            s[last].position_m,
            scale(0.5 * sec.plate_length_m, s[last].tangent()),
        );
        moment = add(moment, cross(mid, scale(sec.plate_mass_kg, g)));
        k += 1;
    }
    // The internal moment at the clamp is the moment of the distal loads about it.
    let d = norm(sub(shape.base_moment_n_m, moment));
    println!("moment balance: {d:.2e} N·m of {:.3e}", norm(moment));
    assert!(d < 1e-9 * norm(moment), "{d}");
}

#[test]
fn bad_input_is_a_one_line_error() {
    let good = general_rod();
    let mut cases: Vec<Rod> = Vec::new();
    let mut r = good.clone();
    r.sections[0].gj_n_m2 = 0.0;
    cases.push(r);
    let mut r = good.clone();
    r.sections[1].ei_n_m2 = f64::NAN;
    cases.push(r);
    let mut r = good.clone();
    r.base_orientation = [0.0; 4];
    cases.push(r);
    let mut r = good.clone();
    r.payload_kg = -1.0;
    cases.push(r);
    let mut r = good.clone();
    r.sections[0].moment_n_m[2] = f64::INFINITY;
    cases.push(r);
    let mut r = good.clone();
    r.sections.clear();
    cases.push(r);
    for r in cases {
        let e = r.solve().unwrap_err().to_string();
        assert!(!e.contains('\n') && !e.is_empty(), "{e}");
    }
    assert!(good.solve_with(&steps(1)).is_err());
}

#[test]
fn the_horizontal_paper_arm_tips_sideways_at_60_g_and_200_kpa() {
    // The stability case: stable in its plane (planar reference), unstable out of it
    // at GJ = EI/1.5. Independent certificate: along the symmetric branch a small sideways
    // tip force f gives the displacement H⁻¹f, and fᵀH⁻¹f < 0 proves that the energy's
    // Hessian H is not positive definite — whatever Jacobi's test says. At GJ = EI the arm is
    // stable and yields along the force.
    let planar = kirchhoff::Rod::paper(0.0, [200.0, 200.0], 0.06);
    assert!(planar.solve().unwrap().stable);
    let sideways = |ratio: f64| {
        let rod = Rod::planar(&planar, ratio);
        let shape = solve(&rod);
        let push = |n: f64| {
            solve(&rod.clone().with_tip_wrench([0.0, 0.0, n], [0.0; 3]))
                .tip
                .position_m[2]
        };
        let (dz, half) = (push(1e-3), push(0.5e-3));
        // Linear in the force: the equilibrium next to the symmetric one, `H⁻¹f`.
        assert!((half / dz - 0.5).abs() < 0.02, "{half} {dz}");
        (shape.stable, shape.jacobi_det, dz)
    };
    let (stable, det, dz) = sideways(1.0 / 1.5);
    println!(
        "GJ = EI/1.5: stable {stable}, det η(0) {det:.3e}, 1 mN sideways moves the tip {dz:.3e} m"
    );
    assert!(!stable && det < 0.0 && dz < 0.0);
    let (stable, det, dz) = sideways(1.0);
    println!(
        "GJ = EI: stable {stable}, det η(0) {det:.3e}, 1 mN sideways moves the tip {dz:.3e} m"
    );
    assert!(stable && det > 0.0 && dz > 0.0);
    // Over a grid of arms, a negative sideways compliance never comes with `stable`.
    for p in [
        [200.0, 200.0],
        [200.0, 0.0],
        [-200.0, -200.0],
        [200.0, -200.0],
    ] {
        for grams in [0.0, 30.0, 60.0] {
            for ratio in [1.0 / 3.0, 1.0 / 1.5, 1.0] {
                let rod = Rod::planar(&kirchhoff::Rod::paper(0.0, p, grams * 1e-3), ratio);
                let shape = solve(&rod);
                let dz = solve(&rod.with_tip_wrench([0.0, 0.0, 1e-3], [0.0; 3]))
                    .tip
                    .position_m[2];
                assert!(dz > 0.0 || !shape.stable, "{p:?} {grams} g {ratio}: {dz}");
            }
        }
    }
}
