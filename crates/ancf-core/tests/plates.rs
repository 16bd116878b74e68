//! Rigid end plates ([end plates](ancf_core::model#end-plates)): the analytic gradient and
//! tangent against finite differences of the energy, the rigid lever in closed form, a stiff
//! section as a rigid link, a plate's weight as a point load at its middle, zero-length plates
//! as today's shared node, and the inverse round trip to the tip plate's far end.
//!
//! (The exact multi-section Kirchhoff rod with plates is compared in the root package's
//! `tests/plates_kirchhoff.rs`.)
//!
//! Run with `cargo test --release -p ancf-core --test plates`.

// The FD loops index node and coordinate as the formulas do.
#![allow(clippy::needless_range_loop)]

mod common;

use std::f64::consts::FRAC_PI_2;

use ancf_core::{Atlas, Base, Load, Robot, Section, Solver, Target};

use common::{dense, gradient_fd_error, perturbed, tangent_fd_error, Rng};

const N: usize = 17;

/// The paper robot with 11 mm / 10 g plates between and at the tip and an 11 mm base plate.
fn plated(angle_rad: f64, plate_kg: f64) -> Robot<f64> {
    let p = Robot::<f64>::paper();
    let s: Vec<Section<f64>> = p
        .sections()
        .iter()
        .map(|s| s.with_plate(0.011, plate_kg))
        .collect();
    let base = Base {
        angle_rad,
        offset_m: 0.011,
    };
    Robot::new(&s, base, 9.81).unwrap()
}

/// Gradient vs central differences of the energy, tangent vs central differences of the
/// gradient (dense, so the band structure is checked too), on perturbed configurations of
/// plated robots: stiff (paper) and so soft that the plate and load terms dominate.
#[test]
fn gradient_and_tangent_match_finite_differences() {
    let mut rng = Rng::new(11);
    let soft: Vec<Section<f64>> = plated(-1.2, 0.03)
        .sections()
        .iter()
        .map(|s| {
            let mut s = s.with_ea_n(0.02).with_plate(0.03, 0.05);
            s.ei_n_m2 = 2e-5;
            s
        })
        .collect();
    let soft = Robot::new(
        &soft,
        Base {
            angle_rad: -1.2,
            offset_m: 0.01,
        },
        9.81,
    )
    .unwrap();
    let load = Load::from_torques(&[0.12, -0.09])
        .unwrap()
        .with_payload_kg(0.03)
        .with_tip_force_n(0.15, -0.05);
    for (name, robot) in [
        ("plated, hanging", plated(-FRAC_PI_2, 0.01)),
        ("plated, horizontal", plated(0.0, 0.03)),
        ("soft with heavy plates", soft),
    ] {
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        for trial in 0..3 {
            let q = perturbed(&solver.arcs(load.torques_n_m()), &mut rng);
            let (gerr, gscale) = gradient_fd_error(&solver, &q, &load);
            assert!(
                gerr <= 1e-6 * gscale,
                "{name} {trial}: gradient {gerr:e} of {gscale:e}"
            );
            let (kerr, kscale) = tangent_fd_error(&solver, &q, &load);
            assert!(
                kerr <= 1e-6 * kscale,
                "{name} {trial}: tangent {kerr:e} of {kscale:e}"
            );
            let kd = dense(&solver.tangent(&q, &load));
            assert!((&kd - kd.transpose()).amax() <= 1e-12 * kscale);
        }
    }
}

/// A weightless horizontal cantilever with a tip plate (length d, mass m_d) and a payload P,
/// in small deflection: the plate is a rigid lever, so the flexible end carries the shear
/// `F = g (P + m_d)` and the moment `M = g d (P + m_d/2)`; beam theory gives the flexible
/// end's deflection and slope, and the tip is `d` further along the slope.
#[test]
fn plate_on_a_weightless_section_is_a_rigid_lever() {
    let (l, ei, d, md, p, g) = (0.15, 5.0, 0.04, 0.002, 0.001, 9.81);
    let s = Section::new(l, 8, ei, 0.0, [1e-6, -1e-6], 1e5).with_plate(d, md);
    let robot = Robot::new(
        &[s],
        Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        },
        g,
    )
    .unwrap();
    let solver = Solver::<f64, N>::new(&robot).unwrap();
    let sol = solver
        .solve(&Load::from_torques(&[0.0]).unwrap().with_payload_kg(p))
        .unwrap();
    let (f, m) = (g * (p + md), g * d * (p + 0.5 * md));
    let ye = -f * l.powi(3) / (3.0 * ei) - m * l * l / (2.0 * ei);
    let th = -f * l * l / (2.0 * ei) - m * l / ei;
    let (tx, ty) = (l + d * th.cos(), ye + d * th.sin());
    let tip = sol.tip();
    // Geometric nonlinearity of order θ² ≈ 1e-6 of the deflection.
    assert!(
        (tip.y_m - ty).abs() < 1e-5 * ty.abs(),
        "{} vs {ty}",
        tip.y_m
    );
    assert!((tip.x_m - tx).abs() < 1e-6, "{} vs {tx}", tip.x_m);
    assert!((tip.angle_rad - th).abs() < 1e-5 * th.abs());
}

/// A section whose flexible part is very stiff is a rigid link: the tip of a two-section
/// robot with a stiff first section lies on the straight line from the base through the
/// first plate, at the second section's exact small-deflection answer.
#[test]
fn very_stiff_section_is_a_rigid_link() {
    let stiff = Section::new(0.1, 4, 1e6, 0.5, [1e-6, -1e-6], 1e5).with_plate(0.02, 0.01);
    let robot = Robot::new(
        &[stiff],
        Base {
            angle_rad: 0.3,
            offset_m: 0.01,
        },
        9.81,
    )
    .unwrap();
    let sol = Solver::<f64, N>::new(&robot)
        .unwrap()
        .solve(&Load::from_torques(&[0.0]).unwrap().with_payload_kg(0.05))
        .unwrap();
    let r = 0.01 + 0.1 + 0.02;
    let tip = sol.tip();
    assert!((tip.x_m - r * 0.3f64.cos()).abs() < 1e-8, "{}", tip.x_m);
    assert!((tip.y_m - r * 0.3f64.sin()).abs() < 1e-8, "{}", tip.y_m);
    let plate = robot.plate_m(sol.config.nodes(), 0).unwrap();
    assert!((plate[1].x - tip.x_m).abs() < 1e-15 && (plate[1].y - tip.y_m).abs() < 1e-15);
}

/// A tip plate of length d and mass m loads the flexible part exactly as a massless plate of
/// length d/2 carrying m as the payload: the nodes agree at any deflection.
#[test]
fn plate_weight_is_a_point_load_at_its_middle() {
    for angle in [0.0, -1.0, 0.7] {
        let sec = |d: f64, m: f64| {
            let p = Robot::<f64>::paper();
            let s: Vec<Section<f64>> = p
                .sections()
                .iter()
                .enumerate()
                .map(|(i, s)| if i == 1 { s.with_plate(d, m) } else { *s })
                .collect();
            Robot::new(
                &s,
                Base {
                    angle_rad: angle,
                    offset_m: 0.0,
                },
                9.81,
            )
            .unwrap()
        };
        let a = Solver::<f64, N>::new(&sec(0.03, 0.04)).unwrap();
        let b = Solver::<f64, N>::new(&sec(0.015, 0.0)).unwrap();
        let load = Load::from_torques(&[0.1, -0.05]).unwrap();
        let sa = a.solve(&load).unwrap();
        let sb = b.solve(&load.with_payload_kg(0.04)).unwrap();
        for (x, y) in sa.config.nodes().iter().zip(sb.config.nodes()) {
            assert!((x - y).amax() < 1e-9, "angle {angle}: {x} vs {y}");
        }
    }
}

/// Zero-length plates (with or without mass) change nothing but where their weight acts:
/// massless ones are today's shared node bit for bit; a massive zero-length tip plate is a
/// payload.
#[test]
fn zero_length_plates_are_the_shared_node() {
    let paper = Robot::<f64>::paper();
    let zero: Vec<Section<f64>> = paper
        .sections()
        .iter()
        .map(|s| s.with_plate(0.0, 0.0))
        .collect();
    let zero = Robot::new(&zero, paper.base(), 9.81).unwrap();
    let load = paper
        .load_from_pressures_pa(&[120e3, -80e3])
        .unwrap()
        .with_payload_kg(0.03);
    let a = Solver::<f64, N>::new(&paper).unwrap().solve(&load).unwrap();
    let b = Solver::<f64, N>::new(&zero).unwrap().solve(&load).unwrap();
    assert_eq!(a, b);
    let heavy: Vec<Section<f64>> = paper
        .sections()
        .iter()
        .enumerate()
        .map(|(i, s)| if i == 1 { s.with_plate(0.0, 0.03) } else { *s })
        .collect();
    let heavy = Robot::new(&heavy, paper.base(), 9.81).unwrap();
    let c = Solver::<f64, N>::new(&heavy)
        .unwrap()
        .solve(&load.with_payload_kg(0.0))
        .unwrap();
    assert!((a.tip().x_m - c.tip().x_m).abs() < 1e-9 && (a.tip().y_m - c.tip().y_m).abs() < 1e-9);
}

/// The inverse reaches a target at the tip plate's far end: forward at known pressures, the
/// inverse of that tip gives back the pressures.
#[test]
fn inverse_round_trip_through_plates() {
    for angle in [-FRAC_PI_2, 0.0] {
        let robot = plated(angle, 0.01);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let atlas = Atlas::<f64, 512>::build(&solver, &Load::from_torques(&[0.0, 0.0]).unwrap(), 9)
            .unwrap();
        for p in [[100e3, 100e3], [150e3, -60e3], [-90e3, 170e3]] {
            let fwd = solver
                .solve(&robot.load_from_pressures_pa(&p).unwrap())
                .unwrap();
            let tip = fwd.tip();
            // A position has several pressure solutions: the known one must be among them.
            let first = solver
                .inverse(&atlas, &Target::position(tip.x_m, tip.y_m))
                .unwrap();
            let mut out = [first; ancf_core::INVERSE_SEEDS];
            let k = solver
                .inverse_all(&atlas, &Target::position(tip.x_m, tip.y_m), &mut out)
                .unwrap();
            let mut best = f64::INFINITY;
            for inv in &out[..k] {
                let got = inv.solution.tip();
                assert!((got.x_m - tip.x_m).abs() < 1e-9 && (got.y_m - tip.y_m).abs() < 1e-9);
                let e = inv
                    .pressures_pa()
                    .iter()
                    .zip(&p)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                best = best.min(e);
            }
            assert!(
                best < 1e-3,
                "angle {angle}, {p:?}: nearest solution {best} Pa away"
            );
        }
    }
}
