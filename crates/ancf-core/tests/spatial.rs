//! The spatial solver's residual and tangent against central finite differences (the
//! residual of the energy, the tangent of the residual), the tangent's symmetry, input
//! validation, and the stability flag on a column loaded past Greenhill's limit.

#![allow(clippy::needless_range_loop)]

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialError, SpatialRobot, SpatialSection, SpatialSolver, MAX_SPATIAL_DOF};

/// Two three-chamber sections with plates, payload and gravity out of every plane, a
/// tilted base: every term of the model is active.
fn general() -> SpatialRobot<f64> {
    let s1 = SpatialSection::new(0.1528, 0.0231, 0.0231 / 1.5)
        .with_density(0.5)
        .with_plate(0.011, 0.010)
        .with_even_chambers(3, 1.3e-6);
    let s2 = SpatialSection::new(0.1528, 0.0184, 0.0184 / 1.5)
        .with_density(0.5)
        .with_plate(0.011, 0.010)
        .with_chamber(0.4, 1.4e-6)
        .with_chamber(2.5, 1.5e-6)
        .with_chamber(4.4, 1.2e-6);
    let h = (0.5f64).sqrt();
    SpatialRobot::new(&[s1, s2], [h, 0.3, h, 0.1])
        .unwrap()
        .with_base_offset(0.011)
        .unwrap()
        .with_gravity(Vector3::new(1.0, -3.0, -9.0))
        .unwrap()
        .with_payload(0.03)
        .unwrap()
        .with_tip_force(Vector3::new(0.05, 0.1, -0.02))
        .unwrap()
}

/// A strain away from any equilibrium, every coefficient non-zero.
fn strain(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 3.0 * ((i as f64) * 1.7 + 0.3).sin())
        .collect()
}

const P: [f64; 6] = [150.0, 20.0, 0.0, 80.0, 200.0, 10.0];

/// Three sections: the third's rows see two earlier sections' columns (moved rigidly through
/// it and filled by symmetry in the tangent).
fn three_sections() -> SpatialRobot<f64> {
    let g = general();
    let s3 = SpatialSection::new(0.12, 0.015, 0.011)
        .with_density(0.4)
        .with_plate(0.008, 0.006)
        .with_chamber(0.2, 1.1e-6)
        .with_chamber(2.3, 1.0e-6)
        .with_chamber(4.1, 1.2e-6);
    let sections = [g.sections()[0], g.sections()[1], s3];
    let h = (0.5f64).sqrt();
    SpatialRobot::new(&sections, [h, 0.3, h, 0.1])
        .unwrap()
        .with_base_offset(0.011)
        .unwrap()
        .with_gravity(Vector3::new(1.0, -3.0, -9.0))
        .unwrap()
        .with_payload(0.03)
        .unwrap()
        .with_tip_force(Vector3::new(0.05, 0.1, -0.02))
        .unwrap()
}

const P3: [f64; 9] = [150.0, 20.0, 0.0, 80.0, 200.0, 10.0, 30.0, 0.0, 120.0];

#[test]
fn residual_is_the_energy_gradient() {
    gradient_check(&SpatialSolver::new(general()), &P);
}

#[test]
fn three_sections_residual_is_the_energy_gradient() {
    gradient_check(&SpatialSolver::new(three_sections()), &P3);
}

#[test]
fn tangent_is_the_residual_derivative_and_symmetric() {
    tangent_check(&SpatialSolver::new(general()), &P);
}

#[test]
fn three_sections_tangent_is_the_residual_derivative_and_symmetric() {
    tangent_check(&SpatialSolver::new(three_sections()), &P3);
}

/// The residual against central differences of the energy.
fn gradient_check(solver: &SpatialSolver<f64>, pressures: &[f64]) {
    let n = solver.robot().dof();
    let q = strain(n);
    let mut g = vec![0.0; n];
    solver.residual(pressures, &q, &mut g, None).unwrap();
    let mut worst = 0.0f64;
    let scale = g.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for j in 0..n {
        let d = 1e-5;
        let mut qp = q.clone();
        qp[j] += d;
        let mut qm = q.clone();
        qm[j] -= d;
        let fd = (solver.energy(pressures, &qp).unwrap() - solver.energy(pressures, &qm).unwrap())
            / (2.0 * d);
        worst = worst.max((fd - g[j]).abs());
    }
    println!("{n} unknowns, gradient vs FD of the energy: {worst:.2e} of {scale:.2e}");
    assert!(worst < 1e-7 * scale, "{worst} {scale}");
}

/// The tangent against central differences of the residual, and its symmetry.
fn tangent_check(solver: &SpatialSolver<f64>, pressures: &[f64]) {
    let n = solver.robot().dof();
    let q = strain(n);
    let mut g = vec![0.0; n];
    let mut h = vec![[0.0; MAX_SPATIAL_DOF]; n];
    solver
        .residual(pressures, &q, &mut g, Some(&mut h))
        .unwrap();
    let scale = h
        .iter()
        .flat_map(|r| r[..n].iter())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    let mut worst = 0.0f64;
    for j in 0..n {
        let d = 1e-6;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[j] += d;
        qm[j] -= d;
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        solver.residual(pressures, &qp, &mut gp, None).unwrap();
        solver.residual(pressures, &qm, &mut gm, None).unwrap();
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * d);
            worst = worst.max((fd - h[i][j]).abs());
        }
    }
    let mut asym = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            asym = asym.max((h[i][j] - h[j][i]).abs());
        }
    }
    // The blocks below the diagonal blocks are copied from above (the Hessian's symmetry):
    // the finite differences check them, the asymmetry only the diagonal blocks.
    println!("{n} unknowns, tangent vs FD: {worst:.2e}, asymmetry {asym:.2e}, of {scale:.2e}");
    assert!(worst < 1e-6 * scale, "{worst} {scale}");
    assert!(asym < 1e-11 * scale, "{asym} {scale}");
}

#[test]
fn bad_input_is_refused_with_one_line() {
    let s = SpatialSection::new(0.15, 0.02, 0.013);
    let e = SpatialRobot::new(
        &[s.with_chamber(1.0, 1e-6).with_chamber(1.0, 2e-6)],
        [1.0, 0.0, 0.0, 0.0],
    )
    .unwrap_err();
    assert_eq!(e, SpatialError::CoincidentChambers { section: 0 });
    assert!(!e.to_string().contains('\n'));
    let e = SpatialRobot::new(
        &[s.with_chamber(0.0, 1e-6)
            .with_chamber(core::f64::consts::PI, 1e-6)
            .with_chamber(2.0 * core::f64::consts::PI + 1e-9 + 0.0, 1e-6)],
        [1.0, 0.0, 0.0, 0.0],
    )
    .unwrap_err();
    assert!(matches!(
        e,
        SpatialError::CoincidentChambers { .. } | SpatialError::CollinearChambers { .. }
    ));
    for bad in [
        SpatialSection::new(0.15, 0.0, 0.013),
        SpatialSection::new(0.15, 0.02, -1.0),
        SpatialSection::new(f64::NAN, 0.02, 0.013),
        SpatialSection::new(0.15, 0.02, 0.013).with_density(f64::INFINITY),
        SpatialSection::new(0.15, 0.02, 0.013).with_chamber(0.0, -1e-6),
    ] {
        let e = SpatialRobot::new(&[bad], [1.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, SpatialError::Invalid { .. }), "{e}");
    }
    assert!(SpatialRobot::new(&[s], [0.0; 4]).is_err());
    assert!(SpatialRobot::<f64>::new(&[], [1.0, 0.0, 0.0, 0.0]).is_err());
    let robot = SpatialRobot::new(&[s.with_even_chambers(3, 1e-6)], [1.0, 0.0, 0.0, 0.0]).unwrap();
    let mut solver = SpatialSolver::new(robot);
    assert_eq!(
        solver.solve(&[10.0, -1.0, 0.0]).unwrap_err(),
        SpatialError::InvalidPressure { chamber: 1 }
    );
    assert_eq!(
        solver.solve(&[10.0, f64::NAN, 0.0]).unwrap_err(),
        SpatialError::InvalidPressure { chamber: 1 }
    );
    assert!(matches!(
        solver.solve(&[10.0]).unwrap_err(),
        SpatialError::WrongPressureCount {
            given: 1,
            chambers: 3
        }
    ));
    // Refusals change nothing: the next solve is the cold one.
    let a = solver.solve(&[10.0, 0.0, 0.0]).unwrap();
    assert!(a.tip.position_m.iter().all(|x| x.is_finite()));
}

#[test]
fn a_column_past_greenhills_limit_is_reported_unstable() {
    // Greenhill: an upright clamped column buckles under its own weight at
    // ρ g L³ / EI = 7.837347. A touch of sideways load picks nothing; the symmetric
    // (straight) branch is what Newton finds from the straight start.
    let l: f64 = 0.3;
    let ei = 0.02;
    for (factor, stable) in [(0.9, true), (1.1, false)] {
        let rho = factor * 7.837347 * ei / (9.81 * l.powi(3));
        let s = SpatialSection::new(l, ei, ei / 1.5)
            .with_density(rho)
            .with_even_chambers(3, 1e-6);
        let robot = SpatialRobot::new(&[s], [1.0, 0.0, 0.0, 0.0])
            .unwrap()
            .with_gravity(Vector3::new(0.0, 0.0, -9.81))
            .unwrap();
        let sol = SpatialSolver::new(robot).solve(&[0.0, 0.0, 0.0]).unwrap();
        println!(
            "Greenhill × {factor}: stable {}, negative pivots {}",
            sol.stable, sol.negative_pivots
        );
        assert_eq!(sol.stable, stable);
        // The isotropic column buckles in two planes at once.
        assert_eq!(sol.negative_pivots, if stable { 0 } else { 2 });
        assert!((sol.tip.position_m.z - l).abs() < 1e-12);
    }
}

#[test]
fn f32_solves_agree_with_f64() {
    // The generic solver in single precision (the Cortex-M4F build): same equilibrium to
    // f32's resolution, same stability verdict.
    let build = |gj_ratio: f64| {
        let s64 = |ei: f64, s: f64| {
            SpatialSection::new(0.1528, ei, ei * gj_ratio)
                .with_density(0.5)
                .with_plate(0.011, 0.010)
                .with_even_chambers(3, s)
        };
        let s32 = |ei: f64, s: f64| {
            SpatialSection::new(0.1528f32, ei as f32, (ei * gj_ratio) as f32)
                .with_density(0.5)
                .with_plate(0.011, 0.010)
                .with_even_chambers(3, s as f32)
        };
        let h = 0.5f64.sqrt();
        let r64 = SpatialRobot::new(
            &[s64(0.0231, 1.3e-6), s64(0.0184, 1.45e-6)],
            [h, 0.0, h, 0.0],
        )
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .unwrap();
        let h = h as f32;
        let r32 = SpatialRobot::new(
            &[s32(0.0231, 1.3e-6), s32(0.0184, 1.45e-6)],
            [h, 0.0, h, 0.0],
        )
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .unwrap();
        (SpatialSolver::new(r64), SpatialSolver::new(r32))
    };
    let (mut a, mut b) = build(1.0 / 1.5);
    let p64 = [100.0, 20.0, 0.0, 0.0, 60.0, 120.0];
    let p32 = p64.map(|x| x as f32);
    let x = a.solve(&p64).unwrap();
    let y = b.solve(&p32).unwrap();
    let d = (0..3)
        .map(|i| (x.tip.position_m[i] - y.tip.position_m[i] as f64).abs())
        .fold(0.0, f64::max);
    println!(
        "f32 against f64: tip {d:.2e} m, {} iterations",
        y.iterations
    );
    assert!(d < 1e-5, "{d}");
    assert_eq!(x.stable, y.stable);
    // A warm f32 step.
    let y2 = b.solve(&[101.0f32, 20.0, 0.0, 0.0, 60.0, 120.0]).unwrap();
    assert!(y2.tip.position_m.iter().all(|v| v.is_finite()));
}

#[test]
#[ignore = "timing, not a check: cargo test --release --test spatial -- --ignored --nocapture"]
fn evaluation_cost() {
    let solver = SpatialSolver::new(general());
    let n = solver.robot().dof();
    let q = strain(n);
    let mut g = vec![0.0; n];
    let mut h = vec![[0.0; MAX_SPATIAL_DOF]; n];
    let reps: usize = std::env::var("SPATIAL_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let t = std::time::Instant::now();
    for _ in 0..reps {
        solver.residual(&P, &q, &mut g, None).unwrap();
    }
    let r = t.elapsed().as_secs_f64() / reps as f64;
    let t = std::time::Instant::now();
    for _ in 0..reps {
        solver.residual(&P, &q, &mut g, Some(&mut h)).unwrap();
    }
    let th = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "residual {:.1} µs, residual + tangent {:.1} µs",
        r * 1e6,
        th * 1e6
    );
}

/// A warm solve starts from the stored residual (shifted by the change of the chamber
/// forces) and, at an unchanged equilibrium, reuses the tangent factorised there: both must
/// give what a cold solve gives, including the stability verdict at the solution — checked
/// on the Greenhill column past its limit (two negative pivots, Greenhill's closed form) and
/// on the general arm (a fresh solver's cold solve as the independent answer).
#[test]
fn warm_shortcuts_agree_with_cold_solves() {
    let l: f64 = 0.3;
    let ei = 0.02;
    let rho = 1.1 * 7.837347 * ei / (9.81 * l.powi(3));
    let s = SpatialSection::new(l, ei, ei / 1.5)
        .with_density(rho)
        .with_even_chambers(3, 1e-6);
    let column = SpatialRobot::new(&[s], [1.0, 0.0, 0.0, 0.0])
        .unwrap()
        .with_gravity(Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    let mut solver = SpatialSolver::new(column);
    let first = solver.solve(&[0.0, 0.0, 0.0]).unwrap();
    let again = solver.solve(&[0.0, 0.0, 0.0]).unwrap();
    assert_eq!(again.iterations, 0);
    assert!(again.stability_at_solution);
    assert_eq!((again.stable, again.negative_pivots), (false, 2));
    assert_eq!(first.coefficients(), again.coefficients());

    let mut solver = SpatialSolver::new(general());
    let mut worst = 0.0f64;
    let steps: [[f64; 6]; 4] = [
        P,
        [151.0, 20.0, 0.0, 80.0, 200.0, 10.0],
        [151.0, 20.0, 0.0, 80.0, 200.0, 10.0],
        [120.0, 0.0, 40.0, 100.0, 180.0, 0.0],
    ];
    for p in steps {
        let warm = solver.solve(&p).unwrap();
        let cold = SpatialSolver::new(general()).solve(&p).unwrap();
        assert!(warm.stability_at_solution);
        assert_eq!(
            (warm.stable, warm.negative_pivots),
            (cold.stable, cold.negative_pivots)
        );
        assert!(warm.residual_n_m < 1e-9, "{}", warm.residual_n_m);
        for (a, b) in warm.coefficients().iter().zip(cold.coefficients()) {
            worst = worst.max((a - b).abs());
        }
        let d = (warm.tip.position_m - cold.tip.position_m).norm();
        assert!(d < 1e-10, "{p:?}: {d}");
    }
    println!("warm vs cold: coefficients within {worst:.1e} 1/m");
    assert!(worst < 1e-8);
}

/// The bench's arm (`benches/spatial.rs`): the paper's sections, three chambers each.
fn bench_arm(base: [f64; 4]) -> SpatialRobot<f64> {
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&sections, base)
        .unwrap()
        .with_base_offset(0.011)
        .unwrap()
        .with_gravity(Vector3::new(0.0, 0.0, -9.81))
        .unwrap()
        .with_payload(0.03)
        .unwrap()
}

/// Per-solve cost of the bench's cases, for timing and instruction counts:
/// `SPATIAL_REPS=N SPATIAL_CASE=cold|warm|kept|same cargo test --release -p ancf-core --test spatial
/// solve_cost -- --ignored --nocapture` (under `valgrind --tool=callgrind`, the difference of
/// two `SPATIAL_REPS` divided by their difference is the instructions per solve).
#[test]
#[ignore]
fn solve_cost() {
    let reps: usize = std::env::var("SPATIAL_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let case = std::env::var("SPATIAL_CASE").unwrap_or_else(|_| "cold".into());
    let h = 0.5f64.sqrt();
    let cases = [
        ([0.0, 1.0, 0.0, 0.0], [150.0, 0.0, 50.0, 0.0, 100.0, 100.0]),
        ([h, 0.0, h, 0.0], [100.0, 20.0, 0.0, 0.0, 60.0, 120.0]),
    ];
    for (base, p) in cases {
        let mut solver = SpatialSolver::new(bench_arm(base));
        let mut next = p;
        next[0] += 1.0;
        // `kept`: as the bench, the stability check off from the first (cold) solve on.
        solver.set_check_stability(case != "kept");
        solver.solve(&p).unwrap();
        let t = std::time::Instant::now();
        let mut it = 0;
        for _ in 0..reps {
            if case == "cold" {
                it = solver.solve_cold(&p).unwrap().iterations;
            } else if case == "same" {
                it = solver.solve(&p).unwrap().iterations;
                solver.solve(&p).unwrap();
            } else {
                // One warm 1 kPa step per solve (there and back).
                it = solver.solve(&next).unwrap().iterations;
                it += solver.solve(&p).unwrap().iterations;
            }
        }
        let per =
            t.elapsed().as_secs_f64() / (reps as f64 * if case == "cold" { 1.0 } else { 2.0 });
        println!("{case}: {:.1} µs per solve, {it} iterations", per * 1e6);
    }
}
