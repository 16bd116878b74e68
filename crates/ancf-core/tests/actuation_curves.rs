//! Nonlinear chambers (`M = 1000·p·(S + Q·p + C·p²)`) and pressure-dependent EI
//! (`EI = ei_n_m2 + k·|P|`): zero terms reproduce today's results bit for bit; the curve and
//! its inverse against the formula; weightless arcs of curvature `M / EI(P)` in closed form;
//! gradient and tangent against finite differences of the energy; the actuation Jacobian
//! against finite differences of forward solves (off P = 0, where both models have a kink);
//! inverse round trips, and a tracked trajectory whose pressures cross zero.
//!
//! Run with `cargo test --release -p ancf-core --test actuation_curves`.

// The FD loops index node and coordinate as the formulas do.
#![allow(clippy::needless_range_loop)]

mod common;

use ancf_core::{
    ActuationError, Atlas, Base, Load, PointStatus, Robot, Section, Solver, Target, Tracker,
};

use common::{
    assert_actuation_jacobian_matches_fd, gradient_fd_error, perturbed, tangent_fd_error, Rng,
};

const N: usize = 17;

/// The paper robot with softening chambers (the torque per kPa falls by a quarter over the
/// range, the slope to half) and EI rising with pressure (by 30 % at 200 kPa).
fn nonlinear(angle_rad: f64) -> Robot<f64> {
    let p = Robot::<f64>::paper();
    let s: Vec<Section<f64>> = p
        .sections()
        .iter()
        .map(|s| {
            let [s1, s2] = s.chamber_coefficients_m3;
            s.with_chamber_curve(&[-s1 / 1e3, -s2 / 1e3], &[-s1 / 1e6, -s2 / 1e6])
                .with_ei_per_kpa_n_m2(0.3 * s.ei_n_m2 / 200.0)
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
}

#[test]
fn zero_nonlinear_terms_are_todays_model_bit_for_bit() {
    let paper = Robot::<f64>::paper();
    let zero: Vec<Section<f64>> = paper
        .sections()
        .iter()
        .map(|s| {
            s.with_chamber_curve(&[0.0, 0.0], &[0.0, 0.0])
                .with_ei_per_kpa_n_m2(0.0)
        })
        .collect();
    let zero = Robot::new(&zero, paper.base(), 9.81).unwrap();
    let (a, b) = (
        Solver::<f64, N>::new(&paper).unwrap(),
        Solver::<f64, N>::new(&zero).unwrap(),
    );
    for p in [[120e3, -80e3], [-200e3, 200e3], [0.0, 50e3]] {
        let (la, lb) = (
            paper
                .load_from_pressures_pa(&p)
                .unwrap()
                .with_payload_kg(0.03),
            zero.load_from_pressures_pa(&p)
                .unwrap()
                .with_payload_kg(0.03),
        );
        assert_eq!(la, lb);
        let (sa, sb) = (a.solve(&la).unwrap(), b.solve(&lb).unwrap());
        assert_eq!(sa, sb);
        assert_eq!(
            a.actuation_jacobian(&sa).unwrap().tip,
            b.actuation_jacobian(&sb).unwrap().tip
        );
        let mut pa = [0.0; 2];
        zero.pressures_from_torques_pa(sb.torques_n_m(), &mut pa)
            .unwrap();
        let mut pb = [0.0; 2];
        paper
            .pressures_from_torques_pa(sa.torques_n_m(), &mut pb)
            .unwrap();
        assert_eq!(pa, pb);
    }
}

#[test]
fn chamber_curve_and_its_inverse_follow_the_formula() {
    let r = nonlinear(0.0);
    let s = r.sections()[0];
    let (s1, q1, c1) = (
        s.chamber_coefficients_m3[0],
        s.chamber_quadratic_m3_per_kpa[0],
        s.chamber_cubic_m3_per_kpa2[0],
    );
    let (s2, q2, c2) = (
        s.chamber_coefficients_m3[1],
        s.chamber_quadratic_m3_per_kpa[1],
        s.chamber_cubic_m3_per_kpa2[1],
    );
    for kpa in [-200.0f64, -137.5, -1e-3, 0.0, 3.0, 99.0, 200.0] {
        let p: f64 = kpa.abs();
        let m = if kpa >= 0.0 {
            1000.0 * p * (s1 + q1 * p + c1 * p * p)
        } else {
            1000.0 * p * (s2 + q2 * p + c2 * p * p)
        };
        let got = s.torque_from_signed_pressure_pa(0, kpa * 1e3).unwrap();
        assert!(
            (got - m).abs() <= 1e-15 * m.abs().max(1e-3),
            "{kpa}: {got} vs {m}"
        );
        let back = s.signed_pressure_from_torque_pa(0, m).unwrap();
        assert!((back - kpa * 1e3).abs() < 1e-9 * 1e3, "{kpa}: {back}");
        // The slope against a central difference.
        if kpa.abs() > 1.0 && kpa.abs() < 200.0 {
            let h = 1.0;
            let fd = (s.torque_from_signed_pressure_pa(0, kpa * 1e3 + h).unwrap()
                - s.torque_from_signed_pressure_pa(0, kpa * 1e3 - h).unwrap())
                / (2.0 * h);
            let d = s.torque_slope_n_m_per_pa(kpa * 1e3);
            assert!((fd - d).abs() < 1e-9 * d.abs(), "{kpa}: {fd} vs {d}");
        }
    }
    let top = s.torque_from_signed_pressure_pa(0, 200e3).unwrap();
    assert!(matches!(
        s.signed_pressure_from_torque_pa(0, top * 1.01),
        Err(ActuationError::AboveLimit { .. })
    ));
}

/// Weightless and torque-driven, every section is an arc of curvature `M / EI(P)`: the
/// closed-form tip of the chain of arcs, with `P` from the chamber curve.
#[test]
fn weightless_arcs_bend_with_the_pressure_dependent_ei() {
    let r = nonlinear(-1.0);
    let weightless = Robot::new(r.sections(), r.base(), 0.0).unwrap();
    let solver =
        Solver::<f64, 65>::new(&weightless.with_elements_per_section(16).unwrap()).unwrap();
    for p in [[150e3, -90e3], [-60e3, 200e3]] {
        let load = weightless.load_from_pressures_pa(&p).unwrap();
        let sol = solver.solve(&load).unwrap();
        let (mut x, mut y, mut th) = (0.0f64, 0.0f64, -1.0f64);
        for (i, s) in weightless.sections().iter().enumerate() {
            let ei = s.ei_n_m2 + s.ei_per_kpa_n_m2 * p[i].abs() / 1e3;
            let k = load.torques_n_m()[i] / ei;
            let th1 = th + k * s.length_m;
            x += (th1.sin() - th.sin()) / k;
            y -= (th1.cos() - th.cos()) / k;
            th = th1;
        }
        let tip = sol.tip();
        let e = (tip.x_m - x).hypot(tip.y_m - y);
        assert!(e < 2e-5, "{p:?}: tip off the exact arcs by {e:e} m");
        // Without EI(P) the tip is far away: the rise matters.
        let k0 = Robot::new(
            &weightless
                .sections()
                .iter()
                .map(|s| s.with_ei_per_kpa_n_m2(0.0))
                .collect::<Vec<_>>(),
            weightless.base(),
            0.0,
        )
        .unwrap();
        let s0 = Solver::<f64, 65>::new(&k0.with_elements_per_section(16).unwrap())
            .unwrap()
            .solve(&load)
            .unwrap()
            .tip();
        assert!((s0.x_m - x).hypot(s0.y_m - y) > 100.0 * e);
    }
}

/// With EI(P) (and plates, whose map the stiffening goes through), the analytic gradient and
/// tangent against central differences on perturbed configurations.
#[test]
fn gradient_and_tangent_with_ei_of_p_match_finite_differences() {
    let mut rng = Rng::new(5);
    let base = nonlinear(-1.2);
    let plated: Vec<Section<f64>> = base
        .sections()
        .iter()
        .map(|s| s.with_plate(0.02, 0.01))
        .collect();
    let plated = Robot::new(&plated, base.base(), 9.81).unwrap();
    for robot in [base, plated] {
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let load = robot
            .load_from_pressures_pa(&[150e3, -120e3])
            .unwrap()
            .with_payload_kg(0.02);
        let q = perturbed(&solver.arcs(load.torques_n_m()), &mut rng);
        let (gerr, gs) = gradient_fd_error(&solver, &q, &load);
        assert!(gerr <= 1e-6 * gs, "gradient {gerr:e} of {gs:e}");
        let (kerr, ks) = tangent_fd_error(&solver, &q, &load);
        assert!(kerr <= 1e-6 * ks, "tangent {kerr:e} of {ks:e}");
    }
}

/// The actuation Jacobian (per N·m, and per Pa through the curve's slope) against central
/// differences of forward solves, away from P = 0 (the kink of the chamber selection and of
/// |P|).
#[test]
fn actuation_jacobian_matches_finite_differences_of_forward_solves() {
    for angle in [-std::f64::consts::FRAC_PI_2, 0.0] {
        let robot = nonlinear(angle);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        assert_actuation_jacobian_matches_fd(&robot, &solver, &format!("angle {angle}"));
    }
}

/// Inverse round trips with the softening chambers, with and without EI(P): forward at known pressures,
/// the inverse of that tip has those pressures among its solutions.
#[test]
fn inverse_round_trip_with_curves_and_ei_of_p() {
    let curve_only = |angle: f64| {
        let r = nonlinear(angle);
        let s: Vec<Section<f64>> = r
            .sections()
            .iter()
            .map(|s| s.with_ei_per_kpa_n_m2(0.0))
            .collect();
        Robot::new(&s, r.base(), 9.81).unwrap()
    };
    let down = -std::f64::consts::FRAC_PI_2;
    for (angle, robot) in [
        (down, nonlinear(down)),
        (0.0, nonlinear(0.0)),
        (down, curve_only(down)),
        (0.0, curve_only(0.0)),
    ] {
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
            assert!(best < 1e-3, "angle {angle}, {p:?}: nearest {best} Pa away");
        }
    }
}

/// Trajectories whose pressures cross zero (as the shipped S does): section 1 sweeps from
/// +120 to −120 kPa while section 2 holds; the tips of those forward solves, tracked point
/// by point, give back the sweep's pressures without a branch jump. (Through a sign change
/// of section 2 the position map of a two-section arm folds, for any EI, near where
/// section 2 is straight, so that sweep is not a round trip.)
#[test]
fn tracking_through_zero_pressure_with_ei_of_p() {
    for angle in [-std::f64::consts::FRAC_PI_2, 0.0] {
        let robot = nonlinear(angle);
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
            // Start on the sweep's branch: of the first tip's solutions, the one at its
            // pressures.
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
