use super::*;
use crate::{arc_tip, elastica_tip_load, tip_load_deflection, uniform_load_deflection};
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

thread_local! {
    /// Shots fired on this thread (cost accounting).
    pub(super) static SHOTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn shots() -> usize {
    SHOTS.with(|c| c.get())
}

/// The paper robot ([`Rod::paper`]); without `plates`, its end and base plates removed.
fn paper(base_deg: f64, p_kpa: [f64; 2], payload_kg: f64, plates: bool) -> Rod {
    let mut rod = Rod::paper(base_deg, p_kpa, payload_kg);
    if !plates {
        rod.base_offset_m = 0.0;
        for s in &mut rod.sections {
            s.plate_length_m = 0.0;
            s.plate_mass_kg = 0.0;
        }
    }
    rod
}

/// Hanging and horizontal, 0/30/60 g, pressures up to ±200 kPa, with plates.
fn paper_cases() -> Vec<Rod> {
    let mut out = Vec::new();
    for base in [-90.0, 0.0] {
        for payload in [0.0, 0.03, 0.06] {
            for p in [
                [200.0, 200.0],
                [-200.0, 200.0],
                [200.0, -200.0],
                [-200.0, -200.0],
                [100.0, 0.0],
            ] {
                out.push(paper(base, p, payload, true));
            }
        }
    }
    out
}

fn dist(a: Pose, b: Pose) -> f64 {
    (a.x_m - b.x_m).hypot(a.y_m - b.y_m)
}

fn weightless(sections: Vec<Section>, base_rad: f64) -> Rod {
    Rod::new(sections, base_rad).with_gravity(0.0)
}

#[test]
fn reduces_to_the_tip_loaded_elastica() {
    let mut worst = 0.0f64;
    for k in [0.5, 1.0, 2.0, 5.0, 10.0] {
        let rod = Rod::new(vec![Section::new(1.0, 1.0)], 0.0).with_payload(k / 9.81);
        let shape = rod.solve().expect("solves");
        let (x, y, th) = elastica_tip_load(k);
        let e = (shape.tip.x_m - x)
            .abs()
            .max((shape.tip.y_m - y).abs())
            .max((shape.tip.angle_rad - th).abs());
        worst = worst.max(e);
        assert!(shape.stable);
    }
    println!("tip-loaded elastica: worst difference {worst:.2e} (unit length)");
    assert!(worst < 1e-12, "{worst:.3e}");
}

#[test]
fn reduces_to_circular_arcs() {
    let (l, ei) = (0.175, 0.02);
    let mut worst = 0.0f64;
    for deg in [30.0f64, 90.0, 180.0, 270.0, 360.0, -135.0] {
        let th = deg.to_radians();
        let rod = weightless(vec![Section::new(l, ei).with_torque(ei * th / l)], 0.0);
        let shape = rod.solve().expect("solves");
        let (x, y) = arc_tip(l, th);
        worst = worst
            .max((shape.tip.x_m - x).hypot(shape.tip.y_m - y))
            .max((shape.tip.angle_rad - th).abs());
        assert_eq!(shape.base_moment_n_m, 0.0);
    }
    println!("arcs: worst difference {worst:.2e} m");
    assert!(worst < 1e-12, "{worst:.3e}");
}

/// Weightless sections under torques are arcs of curvature `M/EI` joined by straight
/// plates: the exact shape in closed form, at the markers and at any arc length.
#[test]
fn chained_arcs_and_plates_in_closed_form() {
    let base = 30f64.to_radians();
    let offset = 0.02;
    let spec = [
        (0.15, 0.0231, 0.3, 0.011),
        (0.12, 0.0184, -0.25, 0.0),
        (0.10, 0.05, 0.4, 0.02),
    ];
    let sections = spec
        .iter()
        .map(|&(l, ei, m, d)| Section::new(l, ei).with_torque(m).with_plate(d, 0.0))
        .collect();
    let rod = weightless(sections, base).with_base_offset(offset);
    let shape = rod.solve().expect("solves");
    // Closed form at arc length s.
    let exact = |s: f64| {
        let (mut x, mut y, mut th) = (0.0, 0.0, base);
        let mut left = s;
        let straight = |x: &mut f64, y: &mut f64, th: f64, d: f64, left: &mut f64| {
            let t = left.min(d);
            *x += t * th.cos();
            *y += t * th.sin();
            *left -= t;
        };
        straight(&mut x, &mut y, th, offset, &mut left);
        for &(l, ei, m, d) in &spec {
            let t = left.min(l);
            let k = m / ei;
            x += ((th + k * t).sin() - th.sin()) / k;
            y += (th.cos() - (th + k * t).cos()) / k;
            th += k * t;
            left -= t;
            straight(&mut x, &mut y, th, d, &mut left);
        }
        Pose {
            x_m: x,
            y_m: y,
            angle_rad: th,
        }
    };
    let mut worst = 0.0f64;
    let mut check = |a: Pose, b: Pose| {
        worst = worst.max(dist(a, b)).max((a.angle_rad - b.angle_rad).abs());
    };
    let mut s = offset;
    for (k, &(l, _, _, d)) in spec.iter().enumerate() {
        check(shape.sections[k].start, exact(s));
        check(shape.sections[k].flexible_end, exact(s + l));
        check(shape.sections[k].plate_end, exact(s + l + d));
        s += l + d;
    }
    check(shape.tip, exact(s));
    assert!((rod.length_m() - s).abs() < 1e-15);
    for i in 0..=1000 {
        let si = rod.length_m() * i as f64 / 1000.0;
        let p = shape.sample(si).expect("on the rod");
        check(
            Pose {
                x_m: p.x_m,
                y_m: p.y_m,
                angle_rad: p.angle_rad,
            },
            exact(si),
        );
        assert_eq!(p.moment_n_m, 0.0);
    }
    assert!(shape.sample(-1e-9).is_none() && shape.sample(s + 1e-9).is_none());
    println!("chained arcs and plates: worst difference {worst:.2e}");
    assert!(worst < 1e-12, "{worst:.3e}");
}

/// A plate's weight acts at its middle: a plate of length d and mass m at the tip equals
/// a massless plate of length d/2 carrying m as the payload, at any deflection.
#[test]
fn plate_weight_is_a_point_load_at_its_middle() {
    let (d, m) = (0.04, 0.08);
    let mut worst = 0.0f64;
    for base_deg in [0.0, -60.0, 45.0] {
        let s = Section::new(0.2, 0.02).with_density(0.4).with_torque(0.03);
        let a = Rod::new(vec![s.with_plate(d, m)], f64::to_radians(base_deg));
        let b =
            Rod::new(vec![s.with_plate(0.5 * d, 0.0)], f64::to_radians(base_deg)).with_payload(m);
        let (sa, sb) = (a.solve().expect("solves"), b.solve().expect("solves"));
        let fa = sa.sections[0].flexible_end;
        let fb = sb.sections[0].flexible_end;
        let far = Pose {
            x_m: sb.tip.x_m + 0.5 * d * fb.angle_rad.cos(),
            y_m: sb.tip.y_m + 0.5 * d * fb.angle_rad.sin(),
            angle_rad: fb.angle_rad,
        };
        worst = worst
            .max(dist(fa, fb))
            .max((fa.angle_rad - fb.angle_rad).abs())
            .max(dist(sa.tip, far))
            .max((sa.base_moment_n_m - sb.base_moment_n_m).abs());
    }
    println!("plate weight vs point load at its middle: worst difference {worst:.2e}");
    assert!(worst < 1e-13, "{worst:.3e}");
}

/// Small deflection of a weightless, unactuated section carrying a plate (length d, mass
/// m_d) and a payload P: the plate is a rigid lever, so the flexible end carries the shear
/// `F = g (m_d + P)` and the moment `C = g d (m_d / 2 + P)`, and the tip drops by
/// `F L³/3EI + C L²/2EI + d (F L²/2EI + C L/EI)`.
#[test]
fn plate_is_a_rigid_lever() {
    let (l, ei, d, md, p): (f64, f64, f64, f64, f64) = (0.15, 0.02, 0.03, 2e-5, 1e-5);
    let g = STANDARD_GRAVITY_M_S2;
    let rod = Rod::new(vec![Section::new(l, ei).with_plate(d, md)], 0.0).with_payload(p);
    let shape = rod.solve().expect("solves");
    let (f, c) = (g * (md + p), g * d * (0.5 * md + p));
    let slope = f * l * l / (2.0 * ei) + c * l / ei;
    let drop = f * l.powi(3) / (3.0 * ei) + c * l * l / (2.0 * ei) + d * slope;
    let rel = (-shape.tip.y_m / drop - 1.0).abs();
    let slope_rel = (-shape.tip.angle_rad / slope - 1.0).abs();
    // The base moment of the lever: every weight times its lever arm.
    let lever = -g * (md * (l + 0.5 * d) + p * (l + d));
    let moment_rel = (shape.base_moment_n_m / lever - 1.0).abs();
    println!(
        "rigid lever: drop {drop:.3e} m, relative errors: drop {rel:.1e}, slope \
         {slope_rel:.1e}, base moment {moment_rel:.1e}"
    );
    // Nonlinear corrections are O(slope²) ≈ 1e-8 of the linear figures.
    assert!(rel < 1e-7 && slope_rel < 1e-7 && moment_rel < 1e-7);

    // A very stiff flexible part is a rigid link: straight, with the lever's moment.
    let stiff = Rod::new(
        vec![Section::new(l, 1e9).with_density(0.5).with_plate(d, 0.01)],
        0.0,
    )
    .with_payload(0.05);
    let shape = stiff.solve().expect("solves");
    let lever = -g * (0.5 * l * l * 0.5 + 0.01 * (l + 0.5 * d) + 0.05 * (l + d));
    assert!((shape.tip.x_m - (l + d)).abs() < 1e-12);
    assert!(shape.tip.y_m.abs() < 1e-9);
    assert!((shape.base_moment_n_m / lever - 1.0).abs() < 1e-8);
}

/// A zero-length plate of mass m is a point load at its place: a cantilever of length
/// L loaded at distance a sags at the tip by `P a² (3L − a) / 6EI` (small deflection).
#[test]
fn point_load_inside_the_span() {
    let (l, a, ei): (f64, f64, f64) = (0.3, 0.12, 0.02);
    let g = STANDARD_GRAVITY_M_S2;
    let p = 1e-5 * l * 6.0 * ei / (a * a * (3.0 * l - a)); // tip drop 1e-5 L
    let rod = Rod::new(
        vec![
            Section::new(a, ei).with_plate(0.0, p / g),
            Section::new(l - a, ei),
        ],
        0.0,
    );
    let shape = rod.solve().expect("solves");
    let exact = p * a * a * (3.0 * l - a) / (6.0 * ei);
    let rel = (-shape.tip.y_m / exact - 1.0).abs();
    println!("point load at a: relative error {rel:.1e}");
    assert!(rel < 1e-8, "{rel:.3e}");
}

#[test]
fn small_deflection_cantilevers_and_splitting_into_sections() {
    let (l, ei): (f64, f64) = (0.25, 0.03);
    let g = STANDARD_GRAVITY_M_S2;
    // Own weight, tip drop 1e-5 L.
    let w = 1e-5 * l * 8.0 * ei / l.powi(4);
    let rod = Rod::new(vec![Section::new(l, ei).with_density(w / g)], 0.0);
    let y = rod.solve().expect("solves").tip.y_m;
    let rel_w = (-y / uniform_load_deflection(w, l, ei) - 1.0).abs();
    // Tip load, tip drop 1e-5 L.
    let p = 1e-5 * l * 3.0 * ei / l.powi(3);
    let rod = Rod::new(vec![Section::new(l, ei)], 0.0).with_payload(p / g);
    let y = rod.solve().expect("solves").tip.y_m;
    let rel_p = (-y / tip_load_deflection(p, l, ei) - 1.0).abs();
    println!("wL⁴/8EI: relative error {rel_w:.1e}; PL³/3EI: {rel_p:.1e}");
    assert!(rel_w < 1e-8 && rel_p < 1e-8, "{rel_w:.3e} {rel_p:.3e}");

    // Large deflection: one section and the same cut into three agree exactly.
    let rho = 3.0 * ei / (g * l.powi(3)); // w L³ / EI = 3
    let payload = 2.0 * ei / (g * l * l); // P L² / EI = 2
    let one = Rod::new(vec![Section::new(l, ei).with_density(rho)], -0.3)
        .with_payload(payload)
        .solve()
        .expect("solves");
    let three = Rod::new(vec![Section::new(l / 3.0, ei).with_density(rho); 3], -0.3)
        .with_payload(payload)
        .solve()
        .expect("solves");
    let e = dist(one.tip, three.tip).max((one.tip.angle_rad - three.tip.angle_rad).abs());
    println!(
        "one section vs three: {e:.2e} (tip drop {:.3} m)",
        -one.tip.y_m
    );
    assert!(e < 1e-12, "{e:.3e}");
}

/// The independent check: the default explicit order-6 method against the implicit
/// Gauss–Legendre collocation (order 6) and classical RK4 (order 4), each with its own
/// step rule, on the paper robot with plates.
#[test]
fn three_integrators_agree_on_the_paper_robot() {
    let with = |integrator| Options {
        integrator,
        ..Options::default()
    };
    let mut worst = [0.0f64; 2];
    for rod in paper_cases() {
        let a = rod.solve().expect("solves");
        for (i, other) in [Integrator::GaussLegendre6, Integrator::Rk4]
            .into_iter()
            .enumerate()
        {
            let b = rod.solve_with(&with(other)).expect("solves");
            let mut e = dist(a.tip, b.tip).max((a.tip.angle_rad - b.tip.angle_rad).abs());
            for (sa, sb) in a.sections.iter().zip(&b.sections) {
                e = e.max(dist(sa.flexible_end, sb.flexible_end));
                e = e.max(dist(sa.plate_end, sb.plate_end));
            }
            assert!(a.stable && b.stable);
            worst[i] = worst[i].max(e);
        }
    }
    println!(
        "paper robot, worst difference: RK6 vs Gauss-Legendre {:.2e}, RK6 vs RK4 {:.2e}",
        worst[0], worst[1]
    );
    assert!(worst[0] <= 1e-10 && worst[1] <= 1e-10, "{worst:?}");
}

/// Each integrator converges at its order towards the same shape (so the agreement above
/// is not a shared error).
#[test]
fn integrators_converge_at_their_orders() {
    let rod = paper(0.0, [-200.0, 200.0], 0.06, true);
    let with = |integrator, n| {
        rod.solve_with(&Options {
            integrator,
            steps_per_section: Some(n),
            ..Options::default()
        })
        .expect("solves")
        .tip
    };
    let reference = with(Integrator::GaussLegendre6, 1000);
    let order = |integrator, n| {
        let e1 = dist(with(integrator, n), reference);
        let e2 = dist(with(integrator, 2 * n), reference);
        (e1, (e1 / e2).log2())
    };
    let (e6, p6) = order(Integrator::Rk6, 16);
    let (e_gl, p_gl) = order(Integrator::GaussLegendre6, 16);
    let (e4, p4) = order(Integrator::Rk4, 32);
    println!(
        "observed order: RK6 {p6:.2} (16 steps: {e6:.1e} m), Gauss-Legendre {p_gl:.2} \
         (16 steps: {e_gl:.1e} m), RK4 {p4:.2} (32 steps: {e4:.1e} m)"
    );
    assert!((p6 - 6.0).abs() < 0.3 && (p_gl - 6.0).abs() < 0.3 && (p4 - 4.0).abs() < 0.2);
}

/// Equilibrium as a whole: the clamp moment equals the moment of all weights about the
/// clamp (the torque pairs are internal), computed from the shape by quadrature.
#[test]
fn global_moment_balance() {
    let mut worst = 0.0f64;
    for rod in paper_cases() {
        let shape = rod.solve().expect("solves");
        let e = (shape.base_moment_n_m - shape.gravity_moment_about_clamp_n_m()).abs();
        worst = worst.max(e);
        assert!(shape.tip_moment_residual_n_m.abs() < 1e-14);
    }
    println!("global moment balance: worst difference {worst:.2e} N·m");
    assert!(worst < 1e-12, "{worst:.3e}");
}

/// An upright rod past its buckling load has three equilibria: the load path's (bent the
/// way the torque bends it), its mirror image, and the unstable near-straight one.
#[test]
fn several_equilibria_of_an_upright_rod() {
    let k = 2.0 * PI * PI / 4.0; // P L²/EI: twice the Euler load of a clamped column
    let rod = Rod::new(vec![Section::new(1.0, 1.0).with_torque(0.01)], FRAC_PI_2)
        .with_payload(k / STANDARD_GRAVITY_M_S2);
    let path = rod.solve().expect("solves");
    assert!(path.stable && path.tip.x_m < -0.3, "{:?}", path.tip);
    let mirror = rod.solve_near(-path.base_moment_n_m).expect("solves");
    assert!(mirror.stable && mirror.tip.x_m > 0.3, "{:?}", mirror.tip);
    let straight = rod.solve_near(0.0).expect("solves");
    assert!(
        !straight.stable && straight.tip.x_m.abs() < 0.05,
        "{:?}",
        straight.tip
    );
    let near = rod.solve_near(0.9 * path.base_moment_n_m).expect("solves");
    assert!((near.base_moment_n_m - path.base_moment_n_m).abs() < 1e-13);
    for s in [&path, &mirror, &straight] {
        let e = (s.base_moment_n_m - s.gravity_moment_about_clamp_n_m()).abs();
        assert!(e < 1e-12 && s.tip_moment_residual_n_m.abs() < 1e-14);
    }

    // Without the torque the straight branch loses stability at the Euler load.
    let perfect =
        Rod::new(vec![Section::new(1.0, 1.0)], FRAC_PI_2).with_payload(k / STANDARD_GRAVITY_M_S2);
    match perfect.solve() {
        Err(KirchhoffError::LostStability { load_fraction }) => {
            println!("perfect column: stability lost at λ = {load_fraction:.7} (Euler: 0.5)");
            assert!((load_fraction - 0.5).abs() < 1e-5, "{load_fraction}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn sampling_between_nodes() {
    let rod = paper(0.0, [200.0, -200.0], 0.03, true);
    let shape = rod.solve().expect("solves");
    for node in shape.samples() {
        let p = shape.sample(node.arc_length_m).expect("on the rod");
        assert!((p.x_m - node.x_m).hypot(p.y_m - node.y_m) < 1e-15);
    }
    // A partial step against a solve whose nodes fall on the sampled points.
    let n = shape.flex[0].steps;
    let fine = rod
        .solve_with(&Options {
            steps_per_section: Some(3 * n),
            ..Options::default()
        })
        .expect("solves");
    let mut worst = 0.0f64;
    for node in fine.samples() {
        let p = shape.sample(node.arc_length_m).expect("on the rod");
        worst = worst
            .max((p.x_m - node.x_m).hypot(p.y_m - node.y_m))
            .max((p.angle_rad - node.angle_rad).abs());
    }
    println!("sampling between nodes: {worst:.2e}");
    assert!(worst < 1e-11, "{worst:.3e}");
}

#[test]
fn bad_input_is_an_error() {
    let good = Section::new(0.1, 0.02);
    let cases = [
        Rod::new(vec![], 0.0),
        Rod::new(vec![Section::new(-0.1, 0.02)], 0.0),
        Rod::new(vec![Section::new(0.1, 0.0)], 0.0),
        Rod::new(vec![good.with_density(f64::NAN)], 0.0),
        Rod::new(vec![good.with_plate(-0.01, 0.0)], 0.0),
        Rod::new(vec![good.with_plate(0.01, -1.0)], 0.0),
        Rod::new(vec![good.with_torque(f64::INFINITY)], 0.0),
        Rod::new(vec![good], f64::NAN),
        Rod::new(vec![good], 0.0).with_payload(-1.0),
        Rod::new(vec![good], 0.0).with_base_offset(-1.0),
    ];
    for rod in cases {
        let e = rod.solve().expect_err("rejected");
        assert!(matches!(e, KirchhoffError::InvalidInput { .. }), "{e}");
        assert!(!e.to_string().is_empty());
    }
    let opts = Options {
        steps_per_section: Some(1),
        ..Options::default()
    };
    assert!(Rod::new(vec![good], 0.0).solve_with(&opts).is_err());
    assert!(Rod::new(vec![good], 0.0).solve_near(f64::NAN).is_err());
}

fn random_rod(rng: &mut crate::Rng, sections: usize, soft: bool) -> Rod {
    let (l_max, ei_min, rho_max) = if soft {
        (0.5, 0.005, 1.5)
    } else {
        (0.25, 0.01, 1.0)
    };
    let sections = (0..sections)
        .map(|_| {
            Section::new(rng.range(0.05, l_max), rng.range(ei_min, 0.1))
                .with_density(rng.range(0.0, rho_max))
                .with_torque(0.4 * rng.sym())
                .with_plate(rng.range(0.0, 0.03), rng.range(0.0, 0.05))
        })
        .collect();
    Rod::new(sections, PI * rng.sym())
        .with_payload(rng.range(0.0, if soft { 0.2 } else { 0.1 }))
        .with_base_offset(rng.range(0.0, 0.02))
}

/// Random robot-like rods (1–3 sections of 5–25 cm, EI 0.01–0.1 N·m², up to 1 kg/m,
/// plates, torques up to 0.4 N·m, any base angle): every load path ends at full load or
/// reports a loss of stability; every answer is an equilibrium (moment balance), agrees
/// with the other integrator, and is what `solve_near` returns from a guess 3 % off.
#[test]
fn random_robot_like_rods() {
    let mut rng = crate::Rng::new(7);
    let gl = Options {
        integrator: Integrator::GaussLegendre6,
        ..Options::default()
    };
    let (mut solved, mut worst_gl, mut worst_balance) = (0, 0.0f64, 0.0f64);
    for _ in 0..200 {
        let n = 1 + rng.below(3);
        let rod = random_rod(&mut rng, n, false);
        let a = match rod.solve() {
            Ok(a) => a,
            Err(KirchhoffError::LostStability { .. }) => continue,
            Err(e) => panic!("{e}: {rod:?}"),
        };
        solved += 1;
        let b = rod.solve_with(&gl).expect("the other integrator solves");
        worst_gl = worst_gl.max(dist(a.tip, b.tip));
        let balance = a.base_moment_n_m - a.gravity_moment_about_clamp_n_m();
        worst_balance = worst_balance.max(balance.abs());
        let near = rod.solve_near(0.97 * a.base_moment_n_m).expect("solves");
        assert!((near.base_moment_n_m - a.base_moment_n_m).abs() < 1e-12);
    }
    println!(
        "random robot-like rods: {solved}/200 solved, Gauss-Legendre {worst_gl:.1e} m, \
         balance {worst_balance:.1e} N·m"
    );
    assert!(solved >= 190 && worst_gl < 1e-10 && worst_balance < 1e-12);
}

/// Long, soft, heavy rods (up to 8 sections, 2 m, EI down to 0.005 N·m², ropes more
/// than robots) have many equilibria, some with base moments within 1e-9 N·m of each
/// other; the answers must still be equilibria (or errors), and the other integrator,
/// started from the same multiple-shooting unknowns, must find the same shape.
#[test]
fn floppy_rods_give_equilibria_or_errors() {
    let mut rng = crate::Rng::new(11);
    let gl = Options {
        integrator: Integrator::GaussLegendre6,
        ..Options::default()
    };
    let (mut solved, mut worst_gl, mut worst_balance) = (0, 0.0f64, 0.0f64);
    for _ in 0..20 {
        let n = 1 + rng.below(8);
        let rod = random_rod(&mut rng, n, true);
        let (p, q) = (
            Problem::new(&rod, &Options::default()).expect("valid"),
            Problem::new(&rod, &gl).expect("valid"),
        );
        assert_eq!(p.fine.segments.len(), q.fine.segments.len());
        for z in [p.follow_load_path(4), p.nearest_root(0.5 * rng.sym())] {
            let Ok(z) = z else { continue };
            let a = p.finish(&z, 1.0).expect("an equilibrium");
            solved += 1;
            let balance = a.base_moment_n_m - a.gravity_moment_about_clamp_n_m();
            worst_balance = worst_balance.max(balance.abs());
            let (z, _) = q.newton(z, 1.0, &q.fine).expect("converges");
            let b = q.finish(&z, 1.0).expect("an equilibrium");
            worst_gl = worst_gl.max(dist(a.tip, b.tip));
        }
    }
    println!(
        "floppy rods: {solved}/40 solved, Gauss-Legendre {worst_gl:.1e} m, balance \
         {worst_balance:.1e} N·m"
    );
    assert!(worst_gl < 1e-10 && worst_balance < 1e-12);
}

/// Eight soft, heavy sections hanging: the linearised equations grow by e^40 along the
/// rod, far beyond what single shooting resolves; multiple shooting does.
#[test]
fn long_soft_hanging_chain() {
    let sections = (0..8)
        .map(|k| {
            Section::new(0.175, 0.005)
                .with_density(0.8)
                .with_torque(if k % 2 == 0 { 0.05 } else { -0.03 })
                .with_plate(0.011, 0.01)
        })
        .collect();
    let rod = Rod::new(sections, -FRAC_PI_2).with_payload(0.1);
    let p = Problem::new(&rod, &Options::default()).expect("valid");
    let growth: f64 = rod
        .sections
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let w = p.w_flex_end[k] + s.linear_density_kg_m * s.length_m;
            s.length_m * (9.81 * w / s.ei_n_m2).sqrt()
        })
        .sum();
    let a = rod.solve().expect("solves");
    let b = rod
        .solve_with(&Options {
            integrator: Integrator::GaussLegendre6,
            ..Options::default()
        })
        .expect("solves");
    let e = dist(a.tip, b.tip);
    let balance = (a.base_moment_n_m - a.gravity_moment_about_clamp_n_m()).abs();
    println!(
        "hanging chain: growth exponent ≤ {growth:.0}, {} segments, tip ({:.4}, {:.4}), \
         Gauss-Legendre {e:.1e} m, balance {balance:.1e} N·m, stable {}",
        p.fine.segments.len(),
        a.tip.x_m,
        a.tip.y_m,
        a.stable
    );
    assert!(growth > 30.0 && a.stable && e < 1e-10 && balance < 1e-12);
}

/// Cost per solve on the paper robot (printed; bounded loosely against regressions).
#[test]
fn cost_per_solve() {
    let cases = paper_cases();
    let n = cases.len() as f64;
    SHOTS.with(|c| c.set(0));
    let t = Instant::now();
    let roots: Vec<f64> = cases
        .iter()
        .map(|r| r.solve().expect("solves").base_moment_n_m)
        .collect();
    let path_ms = t.elapsed().as_secs_f64() * 1e3 / n;
    let path_shots = shots() as f64 / n;
    SHOTS.with(|c| c.set(0));
    let t = Instant::now();
    for (rod, m) in cases.iter().zip(&roots) {
        rod.solve_near(m * 1.01).expect("solves");
    }
    let near_ms = t.elapsed().as_secs_f64() * 1e3 / n;
    let near_shots = shots() as f64 / n;
    println!(
        "load path: {path_ms:.3} ms, {path_shots:.1} shots per solve; near a 1 % guess: \
         {near_ms:.3} ms, {near_shots:.1} shots"
    );
    assert!(path_ms < 20.0 && near_ms < 20.0);
}
