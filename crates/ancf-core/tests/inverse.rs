//! Inverse statics against independent checks: forward solves of random pressure pairs are
//! solved back (100 %, both base angles, 0/30/60 g) to pressures whose own forward solve hits
//! the target; the actuation Jacobian against finite differences of the forward solve; the
//! three-section pose target; and the errors for what cannot be solved.

mod common;

use ancf_core::{Atlas, InverseError, Load, Robot, Section, Solver, Target};

use common::Rng;

type S = Solver<f64, 17>;

fn payload_load(sections: usize, payload_kg: f64) -> Load<f64> {
    Load::from_torques(&vec![0.0; sections])
        .unwrap()
        .with_payload_kg(payload_kg)
}

#[test]
fn random_forward_tips_are_recovered() {
    let mut rng = Rng::from_state(0x5eed);
    let (mut total, mut recovered) = (0, 0);
    for angle in [-90.0f64, 0.0] {
        let robot = Robot::<f64>::paper()
            .with_base_angle_rad(angle.to_radians())
            .unwrap();
        let solver = S::new(&robot).unwrap();
        for payload in [0.0, 0.03, 0.06] {
            let atlas = Atlas::<f64, 81>::build(&solver, &payload_load(2, payload), 9).unwrap();
            let mut drawn = 0;
            while drawn < 20 {
                let p = [
                    (rng.unit() * 2.0 - 1.0) * 200e3,
                    (rng.unit() * 2.0 - 1.0) * 200e3,
                ];
                let load = robot
                    .load_from_pressures_pa(&p)
                    .unwrap()
                    .with_payload_kg(payload);
                let fwd = solver.solve(&load).unwrap();
                if fwd.snap_throughs > 0 {
                    // Its state depends on the load history; not a feedforward target.
                    continue;
                }
                drawn += 1;
                total += 1;
                let tip = fwd.tip();
                let case = format!("α = {angle}°, {payload} kg, {p:?} Pa → {tip:?}");
                let inv = solver
                    .inverse(&atlas, &Target::position(tip.x_m, tip.y_m))
                    .unwrap_or_else(|e| panic!("{case}: {e}"));
                // Independent check: command the pressures found, from rest.
                let back = robot
                    .load_from_pressures_pa(inv.pressures_pa())
                    .unwrap()
                    .with_payload_kg(payload);
                let hit = solver.solve(&back).unwrap().tip();
                let err = (hit.x_m - tip.x_m).hypot(hit.y_m - tip.y_m);
                assert!(
                    err < 1e-6,
                    "{case}: the inverse's pressures miss by {err:e} m"
                );
                // And it is the smallest-pressure solution found: no other found one is lower.
                let mut all = [inv; 8];
                let n = solver
                    .inverse_all(&atlas, &Target::position(tip.x_m, tip.y_m), &mut all)
                    .unwrap();
                let rel = |s: &ancf_core::InverseSolution<f64, 17>| {
                    s.pressures_pa().iter().fold(0.0f64, |a, p| a.max(p.abs()))
                };
                assert!(all[..n].iter().all(|s| rel(s) >= rel(&inv) - 1e-6));
                recovered += 1;
            }
        }
    }
    assert_eq!(recovered, total);
    assert_eq!(total, 120);
}

#[test]
fn actuation_jacobian_matches_finite_differences() {
    for angle in [-90.0f64, 0.0] {
        let robot = Robot::<f64>::paper()
            .with_base_angle_rad(angle.to_radians())
            .unwrap();
        let solver = S::new(&robot).unwrap();
        let load = robot
            .load_from_pressures_pa(&[80e3, -120e3])
            .unwrap()
            .with_payload_kg(0.03);
        let sol = solver.solve(&load).unwrap();
        let jac = solver.actuation_jacobian(&sol).unwrap();
        let h = 1e-5; // N·m
        for i in 0..2 {
            let shifted = |d: f64| {
                let mut m = [load.torques_n_m()[0], load.torques_n_m()[1]];
                m[i] += d;
                let l = Load::from_torques(&m).unwrap().with_payload_kg(0.03);
                solver.solve_from(&sol, &l).unwrap()
            };
            let (plus, minus) = (shifted(h), shifted(-h));
            let (tp, tm) = (plus.tip(), minus.tip());
            let fd = [
                (tp.x_m - tm.x_m) / (2.0 * h),
                (tp.y_m - tm.y_m) / (2.0 * h),
                (tp.angle_rad - tm.angle_rad) / (2.0 * h),
            ];
            for (r, &b) in fd.iter().enumerate() {
                let a = jac.tip[r][i];
                assert!(
                    (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
                    "α = {angle}°, row {r}, section {i}: analytic {a}, FD {b}"
                );
            }
            for k in 1..solver.node_count() {
                let dq = (plus.config.nodes()[k] - minus.config.nodes()[k]) / (2.0 * h);
                let an = jac.columns[i][k - 1];
                assert!(
                    (an - dq).amax() <= 1e-6 * (1.0 + dq.amax()),
                    "node {k}: {an:?} vs {dq:?}"
                );
            }
        }
    }
}

#[test]
fn three_sections_reach_a_pose() {
    let paper = Robot::<f64>::paper();
    let (s1, s2) = (paper.sections()[0], paper.sections()[1]);
    let robot = Robot::new(&[s1, s2, s2], paper.base(), 9.81).unwrap();
    let solver = S::new(&robot).unwrap();
    let atlas = Atlas::<f64, 729>::build(&solver, &payload_load(3, 0.02), 9).unwrap();
    let mut rng = Rng::from_state(77);
    for _ in 0..8 {
        let p: Vec<f64> = (0..3).map(|_| (rng.unit() * 2.0 - 1.0) * 150e3).collect();
        let load = robot
            .load_from_pressures_pa(&p)
            .unwrap()
            .with_payload_kg(0.02);
        let tip = solver.solve(&load).unwrap().tip();
        let target = Target::Pose {
            x_m: tip.x_m,
            y_m: tip.y_m,
            angle_rad: tip.angle_rad,
        };
        let inv = solver
            .inverse(&atlas, &target)
            .unwrap_or_else(|e| panic!("{p:?} → {tip:?}: {e}"));
        let back = robot
            .load_from_pressures_pa(inv.pressures_pa())
            .unwrap()
            .with_payload_kg(0.02);
        let hit = solver.solve(&back).unwrap().tip();
        assert!((hit.x_m - tip.x_m).hypot(hit.y_m - tip.y_m) < 1e-6);
        assert!((hit.angle_rad - tip.angle_rad).abs() < 1e-6);
    }
}

#[test]
fn what_cannot_be_solved_is_a_clear_error() {
    let robot = Robot::<f64>::paper();
    let solver = S::new(&robot).unwrap();
    let atlas = Atlas::<f64, 81>::build(&solver, &payload_load(2, 0.0), 9).unwrap();
    // Far outside the reach of a 0.31 m arm.
    let far = solver.inverse(&atlas, &Target::position(0.5, 0.5));
    assert!(matches!(far, Err(InverseError::NoSolution)), "{far:?}");
    assert!(far.unwrap_err().to_string().starts_with("unreachable"));
    // A pose target on two sections is not square.
    let pose = Target::Pose {
        x_m: 0.1,
        y_m: -0.25,
        angle_rad: 0.0,
    };
    assert!(matches!(
        solver.inverse(&atlas, &pose),
        Err(InverseError::Unsupported {
            sections: 2,
            target_dims: 3
        })
    ));
    assert!(matches!(
        solver.inverse(&atlas, &Target::position(f64::NAN, 0.0)),
        Err(InverseError::InvalidTarget)
    ));
    // A target that needs more than the limit: the same robot limited to 100 kPa, asked for
    // a tip that 180/180 kPa reaches.
    let full = solver
        .solve(&robot.load_from_pressures_pa(&[180e3, 180e3]).unwrap())
        .unwrap()
        .tip();
    let weak: Vec<Section<f64>> = robot
        .sections()
        .iter()
        .map(|s| Section {
            max_pressure_pa: 100e3,
            ..*s
        })
        .collect();
    let weak = Robot::new(&weak, robot.base(), 9.81).unwrap();
    let ws = S::new(&weak).unwrap();
    let start = ws
        .solve(&weak.load_from_pressures_pa(&[90e3, 90e3]).unwrap())
        .unwrap();
    let err = ws
        .inverse_from(
            &start,
            &Target::position(full.x_m, full.y_m),
            &payload_load(2, 0.0),
        )
        .unwrap_err();
    assert!(matches!(err, InverseError::Unreachable { .. }), "{err:?}");
    assert!(err.to_string().contains("limit"));
}

#[test]
fn a_trajectory_that_leaves_its_branch_is_reported() {
    // Known from an independent implementation: at 30 g a 3 cm circle does not fit on one
    // branch, a 2 cm one does.
    let robot = Robot::<f64>::paper();
    let solver = S::new(&robot).unwrap();
    let load = payload_load(2, 0.03);
    let atlas = Atlas::<f64, 81>::build(&solver, &load, 9).unwrap();
    let circle = |r: f64| -> Result<(), InverseError> {
        let pt = |i: usize| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / 38.0;
            Target::position(0.08 + r * a.cos(), -0.27 + r * a.sin())
        };
        let mut prev = solver.inverse(&atlas, &pt(0))?;
        for i in 1..=38 {
            let next = solver.inverse_from(&prev.solution, &pt(i), &load)?;
            // Continuity: consecutive points 3.3 mm apart change pressures smoothly.
            for (a, b) in next.pressures_pa().iter().zip(prev.pressures_pa()) {
                assert!(
                    (a - b).abs() < 40e3,
                    "pressure jump {a} → {b} Pa at point {i}"
                );
            }
            prev = next;
        }
        Ok(())
    };
    circle(0.02).expect("a 2 cm circle stays on one branch");
    assert!(matches!(circle(0.03), Err(InverseError::Fold { .. })));
}

#[test]
fn the_tracker_flags_jumps_and_unreachable_points() {
    use ancf_core::{PointStatus, Tracker};
    let robot = Robot::<f64>::paper();
    let solver = S::new(&robot).unwrap();
    let circle = |r: f64, i: usize| {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 38.0;
        Target::position(0.08 + r * a.cos(), -0.27 + r * a.sin())
    };
    let mut small = Tracker::<f64, 17, 81>::new();
    for i in 0..=38 {
        let p = small.step(&solver, &circle(0.02, i), 0.03);
        assert_eq!(p.status, PointStatus::Ok, "2 cm circle, point {i}");
    }
    let mut large = Tracker::<f64, 17, 81>::new();
    let statuses: Vec<PointStatus> = (0..=38)
        .map(|i| large.step(&solver, &circle(0.03, i), 0.03).status)
        .collect();
    // Its lowest part is beyond the reach at 30 g (no forward tip within 8 mm of the lowest
    // point on an 81 × 81 pressure grid): the tracker must say so, not return pressures.
    let flagged = statuses.iter().filter(|s| **s != PointStatus::Ok).count();
    assert!(flagged >= 1, "{statuses:?}");
    // An unreachable point in the middle: reported, and the next point starts afresh.
    let mut t = Tracker::<f64, 17, 81>::new();
    assert_eq!(
        t.step(&solver, &circle(0.02, 0), 0.0).status,
        PointStatus::Ok
    );
    let far = t.step(&solver, &Target::position(0.5, 0.5), 0.0);
    assert!(matches!(far.status, PointStatus::Unreachable(_)) && far.solution.is_none());
    let back = t.step(&solver, &circle(0.02, 1), 0.0);
    assert_eq!(back.status, PointStatus::Ok);
    // Changing the payload mid-way is a load step on the same branch.
    let heavier = t.step(&solver, &circle(0.02, 2), 0.03);
    assert_eq!(heavier.status, PointStatus::Ok);
    assert!((heavier.solution.unwrap().solution.load.payload_kg - 0.03).abs() < 1e-15);
}
