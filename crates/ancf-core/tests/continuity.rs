//! The two-section paper robot across the pressure box (±200 kPa, 9 × 9 pairs) with payloads
//! of 0–100 g, hanging down and horizontal: every solve converges to a stable equilibrium, and
//! it is the one continuous with the unloaded state — checked against an independent,
//! deliberately naive path: 100 small torque steps on the weightless robot, then 100 small
//! steps of gravity (and payload with it), each a plain Newton solve from the previous one.
//! Where that naive path meets a limit point (the robot snaps through), the solver must say
//! so in `snap_throughs` instead of returning a continuous-looking answer.

use ancf_core::{Config, Load, Robot, Solver};

type S = Solver<f64, 17>;

/// The naive reference path. `None` when the path loses stability (a limit point).
fn naive_path(robot: &Robot<f64>, load: &Load<f64>, steps: usize) -> Option<Config<f64, 17>> {
    let weightless = Robot::new(robot.sections(), robot.base(), 0.0).ok()?;
    let s0 = S::new(&weightless).ok()?;
    let mut q = s0.straight();
    let m = load.torques_n_m();
    for i in 1..=steps {
        let f = i as f64 / steps as f64;
        let l = Load::from_torques(&[m[0] * f, m[1] * f]).ok()?;
        let sol = s0.solve_newton_from(&q, &l).ok()?;
        if !sol.stable {
            return None;
        }
        q = sol.config;
    }
    for i in 1..=steps {
        let f = i as f64 / steps as f64;
        let r = Robot::new(robot.sections(), robot.base(), robot.gravity_m_s2() * f).ok()?;
        let sol = S::new(&r).ok()?.solve_newton_from(&q, load).ok()?;
        if !sol.stable {
            return None;
        }
        q = sol.config;
    }
    Some(q)
}

fn sweep(angle_deg: f64) -> (usize, usize) {
    let robot = Robot::<f64>::paper()
        .with_base_angle_rad(angle_deg.to_radians())
        .unwrap();
    let solver = S::new(&robot).unwrap();
    let (mut continuous, mut snapped) = (0, 0);
    for payload in [0.0, 0.03, 0.06, 0.1] {
        for i in 0..9 {
            for j in 0..9 {
                let p = [-200e3 + 50e3 * i as f64, -200e3 + 50e3 * j as f64];
                let load = robot
                    .load_from_pressures_pa(&p)
                    .unwrap()
                    .with_payload_kg(payload);
                let case = format!("α = {angle_deg}°, {p:?} Pa, {payload} kg");
                let sol = solver
                    .solve(&load)
                    .unwrap_or_else(|e| panic!("{case}: {e}"));
                assert!(sol.stable, "{case}: unstable");
                assert!(sol.residual < 1e-8, "{case}: residual {:e}", sol.residual);
                match naive_path(&robot, &load, 100) {
                    Some(q) => {
                        let (a, b) = (sol.config.tip_position_m(), q.tip_position_m());
                        assert!(
                            (a - b).norm() < 1e-7,
                            "{case}: solver tip {a:?}, naive path {b:?}"
                        );
                        assert_eq!(sol.snap_throughs, 0, "{case}: spurious snap");
                        continuous += 1;
                    }
                    None => {
                        assert!(sol.snap_throughs > 0, "{case}: limit point not reported");
                        snapped += 1;
                    }
                }
            }
        }
    }
    (continuous, snapped)
}

#[test]
fn hanging_down_is_continuous_everywhere() {
    let (continuous, snapped) = sweep(-90.0);
    assert_eq!((continuous, snapped), (324, 0));
}

#[test]
fn horizontal_is_continuous_or_reports_the_snap() {
    let (continuous, snapped) = sweep(0.0);
    println!("horizontal: {continuous} continuous, {snapped} snap-throughs");
    assert_eq!(continuous + snapped, 324);
    // The torque-first path only folds with heavy payloads on a strongly curled robot.
    assert!(snapped <= 6, "{snapped} snap-throughs");
}

#[test]
fn other_base_angles_converge_to_stable_equilibria() {
    for angle in [-45.0f64, 45.0, 90.0, 180.0] {
        let robot = Robot::<f64>::paper()
            .with_base_angle_rad(angle.to_radians())
            .unwrap();
        let solver = S::new(&robot).unwrap();
        for payload in [0.0, 0.06, 0.1] {
            for p in [[0.0, 0.0], [200e3, -200e3], [-150e3, 100e3], [200e3, 200e3]] {
                let load = robot
                    .load_from_pressures_pa(&p)
                    .unwrap()
                    .with_payload_kg(payload);
                let sol = solver
                    .solve(&load)
                    .unwrap_or_else(|e| panic!("α = {angle}°, {p:?}, {payload} kg: {e}"));
                assert!(sol.stable && sol.residual < 1e-8);
            }
        }
    }
}

#[test]
fn pointing_up_buckles_under_its_own_weight_plus_payload() {
    // Pointing up with no torque the straight robot is an equilibrium, but with 60 g it is
    // past the buckling load (self-weight alone is close to it, model page, *Self-weight buckling*): the solver
    // must report the snap and land on a stable, bent equilibrium, not on the straight one.
    let robot = Robot::<f64>::paper()
        .with_base_angle_rad(90f64.to_radians())
        .unwrap();
    let solver = S::new(&robot).unwrap();
    let load = Load::from_torques(&[0.0, 0.0])
        .unwrap()
        .with_payload_kg(0.06);
    let sol = solver.solve(&load).unwrap();
    assert!(sol.snap_throughs >= 1 && sol.stable);
    let tip = sol.tip();
    assert!(tip.x_m.abs() > 0.05, "still straight: {tip:?}");
    // The straight configuration is an equilibrium there, but an unstable one.
    let straight = solver.solve_newton_from(&solver.straight(), &load).unwrap();
    assert!(straight.tip().x_m.abs() < 1e-9 && !straight.stable);
}

#[test]
fn warm_starts_follow_a_pressure_sweep_on_one_branch() {
    // 1 kPa steps across the box on the horizontal robot with 30 g: each warm solve must equal
    // the cold solve (the path is continuous here) and take few iterations.
    let robot = Robot::<f64>::paper().with_base_angle_rad(0.0).unwrap();
    let solver = S::new(&robot).unwrap();
    let load = |p1: f64| {
        robot
            .load_from_pressures_pa(&[p1, 50e3])
            .unwrap()
            .with_payload_kg(0.03)
    };
    let mut sol = solver.solve(&load(-200e3)).unwrap();
    let mut p1 = -200e3;
    while p1 < 200e3 {
        p1 += 1e3;
        sol = solver.solve_from(&sol, &load(p1)).unwrap();
        assert!(
            sol.iterations <= 6,
            "{p1} Pa: {} iterations",
            sol.iterations
        );
        if (p1 / 1e3).round() as i64 % 50 == 0 {
            let cold = solver.solve(&load(p1)).unwrap();
            let d = (cold.config.tip_position_m() - sol.config.tip_position_m()).norm();
            assert!(d < 1e-9, "{p1} Pa: warm and cold differ by {d:e} m");
        }
    }
}
