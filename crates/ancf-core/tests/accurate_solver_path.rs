//! The accurate formulation's faster solver path (chords turned by their own rotation, the
//! quadratic-rate convergence test, longer load-path steps: `SolverOptions::for_formulation`)
//! against a cautious one: the same equilibria, to within the tolerance.
//!
//! Run with `cargo test --release --test accurate_solver_path`.

use std::f64::consts::FRAC_PI_2;

use ancf_core::{Formulation, Load, Robot, Solver, SolverOptions};

const N: usize = 17;

fn robot(angle: f64) -> Robot<f64> {
    Robot::<f64>::paper()
        .with_formulation(Formulation::Accurate)
        .with_base_angle_rad(angle)
        .unwrap()
}

fn load(r: &Robot<f64>, p: [f64; 2], kg: f64) -> Load<f64> {
    r.load_from_pressures_pa(&p).unwrap().with_payload_kg(kg)
}

/// Cold solves over pressures and payloads, hanging and horizontal: the accurate defaults
/// against short load-path steps with the paper's plain convergence test's accuracy (the
/// cautious path, a predicted rotation of at most 0.15 rad and a corrector travel of 0.05,
/// tolerance 1e-12): tips within 1e-9 m, both stable, no snap-through on either.
#[test]
fn cold_solves_match_a_cautious_path() {
    for angle in [-FRAC_PI_2, 0.0] {
        let r = robot(angle);
        let fast = Solver::<f64, N>::new(&r).unwrap();
        assert_eq!(
            fast.options,
            SolverOptions::for_formulation(Formulation::Accurate)
        );
        let mut slow = Solver::<f64, N>::new(&r).unwrap();
        slow.options = SolverOptions {
            max_predicted_rotation: 0.15,
            max_corrector_travel: 0.05,
            tolerance: 1e-12,
            max_total_iterations: 2000,
            ..SolverOptions::default()
        };
        for i in 0..5 {
            for j in 0..5 {
                for kg in [0.0, 0.06] {
                    let p = [-200e3 + 100e3 * i as f64, -200e3 + 100e3 * j as f64];
                    let l = load(&r, p, kg);
                    let a = fast.solve(&l).unwrap();
                    let b = slow.solve(&l).unwrap();
                    let (ta, tb) = (a.tip(), b.tip());
                    let d = (ta.x_m - tb.x_m).abs().max((ta.y_m - tb.y_m).abs());
                    assert!(
                        d < 1e-9,
                        "angle {angle}, {p:?} Pa, {kg} kg: tips {d} m apart"
                    );
                    assert!(a.stable && b.stable && a.snap_throughs == 0 && b.snap_throughs == 0);
                    assert!(a.residual < 1e-6, "{p:?}: residual {}", a.residual);
                }
            }
        }
    }
}

/// Warm steps (where the quadratic-rate test ends the iteration an update early) land where
/// a cold solve at the same load does, to 1e-9 m.
#[test]
fn warm_steps_match_cold_solves() {
    for angle in [-FRAC_PI_2, 0.0] {
        let r = robot(angle);
        let s = Solver::<f64, N>::new(&r).unwrap();
        for (p1, p2, kg) in [
            (100e3, -50e3, 0.03),
            (-150e3, 100e3, 0.0),
            (200e3, 200e3, 0.06),
        ] {
            let mut prev = s.solve(&load(&r, [p1, p2], kg)).unwrap();
            for k in 1..=5 {
                let l = load(&r, [p1 - 1e3 * k as f64, p2], kg);
                let warm = s.solve_from(&prev, &l).unwrap();
                let cold = s.solve(&l).unwrap();
                let (a, b) = (warm.tip(), cold.tip());
                let d = (a.x_m - b.x_m).abs().max((a.y_m - b.y_m).abs());
                assert!(
                    d < 1e-9,
                    "angle {angle}, step {k}: warm and cold {d} m apart"
                );
                prev = warm;
            }
        }
    }
}
