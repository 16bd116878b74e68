//! Single precision: the paper robot solved in `f32` agrees with the `f64` solve, cold and
//! warm-started.
//!
//! Run with `cargo test --release --test float32`.

use std::f64::consts::FRAC_PI_2;

use ancf_core::{Robot, Solution, Solver};

/// Largest tip distance between the f32 and the f64 solution, m.
const TIP_TOL_M: f64 = 1e-4;

const PRESSURES_KPA: [f64; 3] = [-200.0, 0.0, 200.0];
const PAYLOADS_KG: [f64; 2] = [0.0, 0.03];
const BASE_ANGLES: [(f64, &str); 2] = [(-FRAC_PI_2, "hanging down"), (0.0, "horizontal")];

fn solvers(angle: f64) -> (Robot<f32>, Solver<f32, 17>, Robot<f64>, Solver<f64, 17>) {
    let r32 = Robot::<f32>::paper()
        .with_base_angle_rad(angle as f32)
        .unwrap();
    let r64 = Robot::<f64>::paper().with_base_angle_rad(angle).unwrap();
    let s32 = Solver::<f32, 17>::new(&r32).unwrap();
    let s64 = Solver::<f64, 17>::new(&r64).unwrap();
    (r32, s32, r64, s64)
}

fn tip_distance(a: &Solution<f32, 17>, b: &Solution<f64, 17>) -> f64 {
    let (ta, tb) = (a.tip(), b.tip());
    (ta.x_m as f64 - tb.x_m).hypot(ta.y_m as f64 - tb.y_m)
}

#[test]
fn f32_cold_solves_match_f64() {
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for (angle, name) in BASE_ANGLES {
        let (r32, s32, r64, s64) = solvers(angle);
        for p1 in PRESSURES_KPA {
            for p2 in PRESSURES_KPA {
                for m in PAYLOADS_KG {
                    let case = format!("{name}, ({p1}, {p2}) kPa, {m} kg");
                    let l64 = r64
                        .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
                        .unwrap()
                        .with_payload_kg(m);
                    let l32 = r32
                        .load_from_pressures_pa(&[p1 as f32 * 1e3, p2 as f32 * 1e3])
                        .unwrap()
                        .with_payload_kg(m as f32);
                    let want = s64
                        .solve(&l64)
                        .unwrap_or_else(|e| panic!("f64 {case}: {e}"));
                    match s32.solve(&l32) {
                        Err(e) => failures.push(format!("{case}: f32 did not solve: {e}")),
                        Ok(got) => {
                            let d = tip_distance(&got, &want);
                            worst = worst.max(d);
                            if d > TIP_TOL_M
                                || !got.stable
                                || got.snap_throughs != want.snap_throughs
                            {
                                failures.push(format!(
                                    "{case}: tip f32 ({}, {}) vs f64 ({}, {}): {d:.3e} m; \
                                     stable {}, snaps {} vs {}, residual {:e}, {} iterations",
                                    got.tip().x_m,
                                    got.tip().y_m,
                                    want.tip().x_m,
                                    want.tip().y_m,
                                    got.stable,
                                    got.snap_throughs,
                                    want.snap_throughs,
                                    got.residual,
                                    got.iterations
                                ));
                            }
                            // f32 reports a residual at its own rounding level, not garbage.
                            let scale = 2.0 * 0.1528 * 0.5 * 9.81 + m * 9.81;
                            if !(got.residual.is_finite() && (got.residual as f64) < 3e-2 * scale) {
                                failures.push(format!("{case}: f32 residual {}", got.residual));
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of 36 f32 cases failed (worst passing tip distance {worst:.3e} m):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A pressure ramp warm-started point by point in f32 follows the f64 equilibria.
#[test]
fn f32_warm_start_follows_f64() {
    let mut failures = Vec::new();
    for (angle, name) in BASE_ANGLES {
        let (r32, s32, r64, s64) = solvers(angle);
        for m in PAYLOADS_KG {
            let load32 = |p1: f64, p2: f64| {
                r32.load_from_pressures_pa(&[p1 as f32 * 1e3, p2 as f32 * 1e3])
                    .unwrap()
                    .with_payload_kg(m as f32)
            };
            let load64 = |p1: f64, p2: f64| {
                r64.load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
                    .unwrap()
                    .with_payload_kg(m)
            };
            let mut prev = s32.solve(&load32(0.0, 0.0)).unwrap();
            let mut cold_iterations = 0;
            let mut warm_iterations = 0;
            // 0 → (200, −200) kPa in 10 kPa steps, then across to (−200, 200) in 20 kPa ones.
            let path: Vec<(f64, f64)> = (1..=20)
                .map(|k| (10.0 * k as f64, -10.0 * k as f64))
                .chain((1..=20).map(|k| (200.0 - 20.0 * k as f64, -200.0 + 20.0 * k as f64)))
                .collect();
            for (p1, p2) in path {
                let case = format!("{name}, {m} kg, warm start to ({p1}, {p2}) kPa");
                let want = s64.solve(&load64(p1, p2)).unwrap();
                let next = match s32.solve_from(&prev, &load32(p1, p2)) {
                    Ok(s) => s,
                    Err(e) => {
                        failures.push(format!("{case}: {e}"));
                        break;
                    }
                };
                let d = tip_distance(&next, &want);
                if d > TIP_TOL_M || !next.stable {
                    failures.push(format!(
                        "{case}: tip differs from f64 by {d:.3e} m (stable {})",
                        next.stable
                    ));
                }
                warm_iterations += next.iterations;
                cold_iterations += s32.solve(&load32(p1, p2)).map_or(0, |s| s.iterations);
                prev = next;
            }
            assert!(
                warm_iterations < cold_iterations,
                "{name}, {m} kg: warm starts took {warm_iterations} iterations, \
                 cold solves {cold_iterations}"
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn f32_inverse_recovers_f64_targets() {
    use ancf_core::{Atlas, Load, Target};
    // The atlas-seeded inverse in f32: its forward-consistency check must allow for f32
    // rounding (micrometres), and the pressures it finds must match the f64 ones.
    let r32 = Robot::<f32>::paper();
    let s32 = Solver::<f32, 17>::new(&r32).unwrap();
    let r64 = Robot::<f64>::paper();
    let s64 = Solver::<f64, 17>::new(&r64).unwrap();
    let base = Load::<f32>::from_torques(&[0.0, 0.0])
        .unwrap()
        .with_payload_kg(0.03);
    let atlas = Atlas::<f32, 81>::build(&s32, &base, 9).unwrap();
    let base64 = Load::<f64>::from_torques(&[0.0, 0.0])
        .unwrap()
        .with_payload_kg(0.03);
    let atlas64 = Atlas::<f64, 81>::build(&s64, &base64, 9).unwrap();
    for p in [[60e3, 180e3], [120e3, -80e3], [-150e3, 100e3]] {
        let tip = s64
            .solve(
                &r64.load_from_pressures_pa(&p)
                    .unwrap()
                    .with_payload_kg(0.03),
            )
            .unwrap()
            .tip();
        let inv = s32
            .inverse(&atlas, &Target::position(tip.x_m as f32, tip.y_m as f32))
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
        // The same choice as in f64 (a target has 2–3 solutions; both pick the one with the
        // smallest pressures), to f32 accuracy.
        let inv64 = s64
            .inverse(&atlas64, &Target::position(tip.x_m, tip.y_m))
            .unwrap();
        for (a, b) in inv.pressures_pa().iter().zip(inv64.pressures_pa()) {
            assert!(
                (*a as f64 - b).abs() < 100.0,
                "{p:?}: f32 {a} Pa, f64 {b} Pa"
            );
        }
        // And the f32 pressures, commanded in f64, hit the target.
        let p32: Vec<f64> = inv.pressures_pa().iter().map(|v| *v as f64).collect();
        let hit = s64
            .solve(
                &r64.load_from_pressures_pa(&p32)
                    .unwrap()
                    .with_payload_kg(0.03),
            )
            .unwrap()
            .tip();
        assert!((hit.x_m - tip.x_m).hypot(hit.y_m - tip.y_m) < 1e-4, "{p:?}");
    }
}
