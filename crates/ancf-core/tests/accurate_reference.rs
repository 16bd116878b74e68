//! The accurate formulation's actuation as each element's reference configuration (its cubic
//! Hermite interpolant of the arc `κ0 = M / EI`), with nonlinear chambers, pressure-dependent
//! EI and rigid plates: gradient and tangent against central differences of the energy, the
//! actuation Jacobian against central differences of forward solves (off P = 0), weightless
//! arcs with EI(P) exact to rounding (closed form), inverse round trips, and a tracked
//! trajectory whose pressures cross zero.
//!
//! Run with `cargo test --release -p ancf-core --test accurate_reference`.

// The FD loops index node and coordinate as the formulas do.
#![allow(clippy::needless_range_loop)]

mod common;

use std::f64::consts::FRAC_PI_2;

use ancf_core::{
    Atlas, Base, Formulation, Load, PointStatus, Robot, Section, Solver, Target, Tracker,
};

use common::{
    assert_actuation_jacobian_matches_fd, gradient_fd_error, perturbed, tangent_fd_error, Rng,
};

const N: usize = 17;

/// The paper robot, accurate, with softening chambers, EI rising by 30 % at 200 kPa (when
/// `stiffening`) and 2 cm / 10 g plates (when `plates`).
fn robot(angle_rad: f64, stiffening: bool, plates: bool) -> Robot<f64> {
    let p = Robot::<f64>::paper();
    let s: Vec<Section<f64>> = p
        .sections()
        .iter()
        .map(|s| {
            let [s1, s2] = s.chamber_coefficients_m3;
            let mut s = s
                .with_chamber_curve(&[-s1 / 1e3, -s2 / 1e3], &[-s1 / 1e6, -s2 / 1e6])
                .with_ei_per_kpa_n_m2(if stiffening {
                    0.3 * s.ei_n_m2 / 200.0
                } else {
                    0.0
                });
            if plates {
                s = s.with_plate(0.02, 0.01);
            }
            s
        })
        .collect();
    Robot::new(
        &s,
        Base {
            angle_rad,
            offset_m: 0.0,
        },
        9.81,
    )
    .unwrap()
    .with_formulation(Formulation::Accurate)
}

/// The analytic gradient (the reference energy's) and tangent against central differences
/// of the energy, on perturbed actuated configurations, with every feature on and off.
#[test]
fn gradient_and_tangent_match_finite_differences() {
    let mut rng = Rng::new(17);
    for (stiffening, plates) in [(false, false), (true, false), (false, true), (true, true)] {
        let robot = robot(-1.2, stiffening, plates);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let load = robot
            .load_from_pressures_pa(&[150e3, -120e3])
            .unwrap()
            .with_payload_kg(0.02);
        let q = perturbed(&solver.arcs(load.torques_n_m()), &mut rng);
        let (gerr, gs) = gradient_fd_error(&solver, &q, &load);
        assert!(
            gerr <= 1e-6 * gs,
            "{stiffening} {plates}: gradient {gerr:e} of {gs:e}"
        );
        let (kerr, ks) = tangent_fd_error(&solver, &q, &load);
        assert!(
            kerr <= 1e-6 * ks,
            "{stiffening} {plates}: tangent {kerr:e} of {ks:e}"
        );
    }
}

/// The actuation Jacobian (per N·m through `dκ_ref/dφ` and `d|r'|_ref/dφ`, and per Pa
/// through the curve's slope) against central differences of forward solves, hanging and
/// horizontal, away from P = 0 (the kink of the chamber selection and of |P|).
#[test]
fn actuation_jacobian_matches_finite_differences_of_forward_solves() {
    for (stiffening, plates) in [(false, false), (true, false), (true, true)] {
        for angle in [-FRAC_PI_2, 0.0] {
            let robot = robot(angle, stiffening, plates);
            let solver = Solver::<f64, N>::new(&robot).unwrap();
            let what = format!("{stiffening} {plates} angle {angle}");
            assert_actuation_jacobian_matches_fd(&robot, &solver, &what);
        }
    }
}

/// Weightless, the equilibrium under pressures is the chain of arcs of curvature
/// `M(P) / EI(P)` (closed form) to rounding, at any element count, with EI(P) and plates.
#[test]
fn weightless_arcs_with_ei_of_p_are_exact() {
    for n in [1, 2, 4] {
        let r = robot(-FRAC_PI_2, true, true);
        let secs: Vec<Section<f64>> = r.sections().to_vec();
        let r = Robot::new(&secs, r.base(), 0.0)
            .unwrap()
            .with_formulation(Formulation::Accurate)
            .with_elements_per_section(n)
            .unwrap();
        let solver = Solver::<f64, N>::new(&r).unwrap();
        let p = [160e3, -110e3];
        let load = r.load_from_pressures_pa(&p).unwrap();
        let sol = solver.solve(&load).unwrap();
        let (mut theta, mut x, mut y) = (-FRAC_PI_2, 0.0f64, 0.0f64);
        for (i, s) in r.sections().iter().enumerate() {
            let ei = s.ei_n_m2 + s.ei_per_kpa_n_m2 * p[i].abs() / 1e3;
            let k = load.torques_n_m()[i] / ei;
            let t1 = theta + k * s.length_m;
            x += (t1.sin() - theta.sin()) / k;
            y -= (t1.cos() - theta.cos()) / k;
            theta = t1;
            x += s.plate_length_m * theta.cos();
            y += s.plate_length_m * theta.sin();
        }
        let tip = sol.tip();
        let e = (tip.x_m - x).hypot(tip.y_m - y);
        assert!(sol.stable && e < 1e-12, "{n} el: tip error {e:e} m");
    }
}

/// Inverse round trips with the softening chambers, EI(P) and plates: forward at known
/// pressures, the inverse of that tip has those pressures among its solutions.
#[test]
fn inverse_round_trip_with_curves_ei_of_p_and_plates() {
    for (angle, plates) in [(-FRAC_PI_2, false), (0.0, false), (-FRAC_PI_2, true)] {
        let robot = robot(angle, true, plates);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let atlas = Atlas::<f64, 512>::build(&solver, &Load::from_torques(&[0.0, 0.0]).unwrap(), 9)
            .unwrap();
        for p in [[100e3, 100e3], [180e3, -60e3], [-90e3, 170e3]] {
            let tip = solver
                .solve(&robot.load_from_pressures_pa(&p).unwrap())
                .unwrap()
                .tip();
            let t = Target::position(tip.x_m, tip.y_m);
            let first = solver.inverse(&atlas, &t).unwrap();
            let mut out = [first; ancf_core::INVERSE_SEEDS];
            let k = solver.inverse_all(&atlas, &t, &mut out).unwrap();
            let best = out[..k]
                .iter()
                .map(|s| {
                    let g = s.solution.tip();
                    assert!((g.x_m - tip.x_m).abs() < 1e-9 && (g.y_m - tip.y_m).abs() < 1e-9);
                    s.pressures_pa()
                        .iter()
                        .zip(&p)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-3,
                "angle {angle}, plates {plates}, {p:?}: nearest {best} Pa away"
            );
        }
    }
}

/// A tracked trajectory whose section-1 pressure crosses zero (the kink of the chamber
/// selection and of EI(P)), with curves, EI(P) and plates: the tips of forward solves along
/// the sweep, tracked point by point, give back the sweep's pressures.
#[test]
fn tracking_through_zero_pressure_with_ei_of_p() {
    for angle in [-FRAC_PI_2, 0.0] {
        let robot = robot(angle, true, true);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let atlas =
            Atlas::<f64, 81>::build(&solver, &Load::from_torques(&[0.0, 0.0]).unwrap(), 9).unwrap();
        for p2 in [150e3, -80e3] {
            let sweep = |s: f64| [120e3 - 240e3 * s, p2];
            let tip_at = |p: [f64; 2]| {
                let t = solver
                    .solve(&robot.load_from_pressures_pa(&p).unwrap())
                    .unwrap()
                    .tip();
                Target::position(t.x_m, t.y_m)
            };
            let t = tip_at(sweep(0.0));
            let first = solver.inverse(&atlas, &t).unwrap();
            let mut out = [first; ancf_core::INVERSE_SEEDS];
            let n = solver.inverse_all(&atlas, &t, &mut out).unwrap();
            let start = out[..n]
                .iter()
                .find(|s| (s.pressures_pa()[0] - sweep(0.0)[0]).abs() < 1.0)
                .expect("the sweep's own solution is found");
            let mut tracker = Tracker::<f64, N, 81>::new();
            tracker.continue_from(*start);
            let steps = 25;
            for k in 1..=steps {
                let p = sweep(k as f64 / steps as f64);
                let pt = tracker.step(&solver, &tip_at(p), 0.0);
                let at = format!("angle {angle}, p2 {p2}, point {k}");
                assert!(
                    matches!(pt.status, PointStatus::Ok),
                    "{at}: {:?}",
                    pt.status
                );
                let got = pt.solution.unwrap();
                for (a, b) in got.pressures_pa().iter().zip(&p) {
                    assert!((a - b).abs() < 1e-2, "{at}: {a} vs {b}");
                }
            }
        }
    }
}
