//! `SpatialInverse::answer_sensitivity` (the sensitivity the inverse keeps at its answer,
//! read by the track's branch-jump test) is a fresh forward solver's `tip_pressure_jacobian`
//! at the answer's pressures, to 1e-7 relative, along a tracked circle; `None` before a
//! solve and after a reset.

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialInverse, SpatialRobot, SpatialSection, SpatialSolver};

#[test]
fn the_kept_sensitivity_is_a_fresh_solvers() {
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    let robot = SpatialRobot::new(&sections, [0.0, 1.0, 0.0, 0.0])
        .and_then(|r| r.with_payload(0.03))
        .unwrap();
    let straight = SpatialSolver::new(robot)
        .solve(&[0.0; 6])
        .unwrap()
        .tip
        .position_m;
    let mut inv = SpatialInverse::new(robot, &[200.0; 6]).unwrap();
    assert!(inv.answer_sensitivity().is_none());
    for k in 0..=20 {
        let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / 20.0;
        let target = straight + Vector3::new(0.04 * a.cos(), 0.04 * a.sin(), 0.008);
        let sol = inv.solve(target).unwrap();
        let kept = *inv.answer_sensitivity().expect("kept at the answer");
        let mut fresh = SpatialSolver::new(robot);
        fresh.solve(sol.pressures_kpa()).unwrap();
        let want = fresh.tip_pressure_jacobian().unwrap();
        let scale = want
            .position_m_kpa
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        for r in 0..3 {
            for j in 0..6 {
                let d = (kept.position_m_kpa[r][j] - want.position_m_kpa[r][j]).abs();
                assert!(d <= 1e-7 * scale, "point {k}: [{r}][{j}] off by {d:e}");
            }
        }
    }
    inv.reset();
    assert!(inv.answer_sensitivity().is_none());
}
