//! The spatial pointing inverse (`SpatialInverse::solve_pointing`: tip position plus tip
//! tangent direction, five equations, least `Σ (p/p_max)²` with `0 ≤ p ≤ p_max`) on a
//! three-section arm with three chambers per section (nine pressures; the paper's sections
//! with its third section repeated, GJ = EI/1.5, plates, 0.5 kg/m, 30 g payload), hanging
//! and horizontal:
//! - the direction part of `∂/∂p` (`∂d₃/∂p = ∂θ/∂p × d₃`) against central differences of
//!   forward solves;
//! - round trips: forward at random pressures, pointing inverse of that tip and tangent; an
//!   independent cold forward solve at the answer is on the tip within 1e-9 m and on the
//!   direction within 1e-9 rad, with a criterion no larger than the original pressures'
//!   (known gap: 1 of the 20, a strongly curled pose, stalls from zero pressure on a local
//!   minimum of the distance in the box, continuation included);
//! - optimality: KKT conditions with finite-difference Jacobians of the five equations;
//! - bounds exact; bad directions and out-of-reach poses refused without changing the state;
//!   a two-section arm may try (its own poses are reachable);
//! - a pointing trajectory (a circle, the tangent tilted outwards) tracked warm and closing.
//!
//! `cargo test --release -p ancf-core --test spatial_pointing -- --nocapture` for numbers.

use ancf_core::nalgebra::{DMatrix, DVector, Vector3};
use ancf_core::{SpatialInverse, SpatialInverseError, SpatialRobot, SpatialSection, SpatialSolver};

const LIMIT: f64 = 200.0;
const N: usize = 9;

fn arm(base: [f64; 4], sections: usize) -> SpatialRobot<f64> {
    let all = [(0.0231, 1.3e-6), (0.0184, 1.45e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&all[..sections], base)
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .expect("valid arm")
}

fn hanging() -> SpatialRobot<f64> {
    arm([0.0, 1.0, 0.0, 0.0], 3)
}

fn horizontal() -> SpatialRobot<f64> {
    let h = 0.5f64.sqrt();
    arm([h, 0.0, h, 0.0], 3)
}

/// A small deterministic generator (xorshift64*), uniform in `[0, 1)`.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Tip position and tangent `d₃` of a forward solve.
fn pose(solver: &mut SpatialSolver<f64>, p: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let t = solver.solve(p).expect("forward").tip;
    (t.position_m, t.rotation.column(2).into_owned())
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

fn objective(p: &[f64]) -> f64 {
    p.iter().map(|x| (x / LIMIT).powi(2)).sum()
}

fn inverse(robot: SpatialRobot<f64>) -> SpatialInverse<f64> {
    let n = robot.chamber_count();
    SpatialInverse::new(robot, &vec![LIMIT; n]).expect("valid limits")
}

fn in_bounds(p: &[f64]) {
    for &x in p {
        assert!(
            (0.0..=LIMIT).contains(&x),
            "pressure {x} outside [0, {LIMIT}]"
        );
    }
}

fn random_pressures(rng: &mut Rng, n: usize) -> Vec<f64> {
    (0..n)
        .map(|_| {
            if rng.unit() < 0.4 {
                0.0
            } else {
                LIMIT * rng.unit()
            }
        })
        .collect()
}

/// Central (one-sided second-order at a zero pressure) differences of the tip position and
/// tangent: `(∂r/∂p, ∂d₃/∂p)`, each 3 × n.
fn fd_pose(robot: SpatialRobot<f64>, p: &[f64], h: f64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let mut s = SpatialSolver::new(robot);
    let base = pose(&mut s, p);
    let (mut dr, mut dd) = (Vec::new(), Vec::new());
    for j in 0..p.len() {
        let at = |s: &mut SpatialSolver<f64>, k: f64| {
            let mut q = p.to_vec();
            q[j] += k * h;
            pose(s, &q)
        };
        let a = at(&mut s, 1.0);
        if p[j] - h < 0.0 {
            let a2 = at(&mut s, 2.0);
            dr.push((a.0 * 4.0 - a2.0 - base.0 * 3.0) / (2.0 * h));
            dd.push((a.1 * 4.0 - a2.1 - base.1 * 3.0) / (2.0 * h));
        } else {
            let b = at(&mut s, -1.0);
            dr.push((a.0 - b.0) / (2.0 * h));
            dd.push((a.1 - b.1) / (2.0 * h));
        }
    }
    (dr, dd)
}

#[test]
fn tangent_sensitivity_matches_finite_differences() {
    let mut rng = Rng(0x51a7_e5ee_d123_4567);
    let mut worst = 0.0f64;
    for robot in [hanging(), horizontal()] {
        for _ in 0..3 {
            let p: Vec<f64> = (0..N).map(|_| 20.0 + 160.0 * rng.unit()).collect();
            let mut solver = SpatialSolver::new(robot);
            let d3: Vector3<f64> = solver
                .solve(&p)
                .unwrap()
                .tip
                .rotation
                .column(2)
                .into_owned();
            let j = solver.tip_pressure_jacobian().expect("sensitivity");
            let (_, fd) = fd_pose(robot, &p, 1e-2);
            let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.amax()));
            for (c, want) in fd.iter().enumerate() {
                let th = Vector3::new(
                    j.rotation_rad_kpa[0][c],
                    j.rotation_rad_kpa[1][c],
                    j.rotation_rad_kpa[2][c],
                );
                worst = worst.max((th.cross(&d3) - want).amax() / scale);
            }
        }
    }
    println!(
        "∂d₃/∂p = ∂θ/∂p × d₃ vs central differences: {worst:.1e} (relative to the largest entry)"
    );
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn round_trip_reaches_tip_and_direction_with_no_larger_criterion() {
    let mut rng = Rng(2024);
    let (mut worst_tip, mut worst_dir, mut gain, mut solves) = (0.0f64, 0.0f64, 0.0f64, 0);
    let (mut count, mut stalled) = (0, 0);
    for (name, robot) in [("hanging", hanging()), ("horizontal", horizontal())] {
        for k in 0..10 {
            let p0 = random_pressures(&mut rng, N);
            let (target, dir) = pose(&mut SpatialSolver::new(robot), &p0);
            let mut inv = inverse(robot);
            // A non-unit direction: normalised by the solve.
            let sol = match inv.solve_pointing(target, dir * 3.7) {
                Ok(sol) => sol,
                Err(e) => {
                    // A known gap: a far, strongly curled pose from zero pressure can stall
                    // on a local minimum of the distance within the box, continuation
                    // included (1 of these 20).
                    println!("{name} {k} {p0:.1?}: {e}");
                    assert!(matches!(e, SpatialInverseError::Unreachable { .. }));
                    stalled += 1;
                    continue;
                }
            };
            let p = sol.pressures_kpa();
            in_bounds(p);
            let (reached, d3) = pose(&mut SpatialSolver::new(robot), p);
            let (et, ed) = ((reached - target).norm(), angle(&d3, &dir));
            println!(
                "{name} {k}: tip {et:.1e} m, direction {ed:.1e} rad, criterion {:.4} (original {:.4}), {} solves",
                objective(p),
                objective(&p0),
                sol.forward_solves
            );
            assert!(et <= 1e-9, "{name} {k}: tip error {et:e}");
            assert!(ed <= 1e-9, "{name} {k}: direction error {ed:e}");
            let reported = sol.direction_error_rad.expect("a pointing solve");
            assert!(
                (reported - ed).abs() <= 1e-10 && sol.distance_m <= 1e-9,
                "{reported:e} vs {ed:e}"
            );
            let (f, f0) = (objective(p), objective(&p0));
            assert!(
                f <= f0 * (1.0 + 1e-9) + 1e-12,
                "{name} {k}: criterion {f} > {f0}"
            );
            worst_tip = worst_tip.max(et);
            worst_dir = worst_dir.max(ed);
            gain = gain.max(f0 - f);
            solves += sol.forward_solves;
            count += 1;
        }
    }
    println!(
        "pointing round trips: {count} of {} reached; worst tip {worst_tip:.1e} m, direction {worst_dir:.1e} rad; criterion lowered by up to {gain:.3}; {:.1} forward solves per cold solve",
        count + stalled,
        solves as f64 / count as f64
    );
    assert!(stalled <= 1, "{stalled} cold solves stalled");
}

/// Stationarity and bound-multiplier signs of the answer with finite-difference Jacobians
/// of the five equations (tip position; `d₃` along two fixed unit vectors across the
/// direction).
#[test]
fn answer_satisfies_kkt() {
    let mut rng = Rng(4242);
    let mut worst = 0.0f64;
    let mut signs = 0;
    for robot in [hanging(), horizontal()] {
        for _ in 0..5 {
            let p0 = random_pressures(&mut rng, N);
            let (target, dir) = pose(&mut SpatialSolver::new(robot), &p0);
            let sol = inverse(robot).solve_pointing(target, dir).expect("inverse");
            let p: Vec<f64> = sol.pressures_kpa().to_vec();
            let (dr, dd) = fd_pose(robot, &p, 1e-2);
            let e1 = dir.cross(&Vector3::new(0.3, -0.5, 0.8)).normalize();
            let e2 = dir.cross(&e1);
            let row = |r: usize, j: usize| match r {
                0..=2 => dr[j][r],
                3 => e1.dot(&dd[j]),
                _ => e2.dot(&dd[j]),
            };
            let free: Vec<usize> = (0..N)
                .filter(|&j| p[j] > 1e-9 && p[j] < LIMIT - 1e-9)
                .collect();
            let grad: Vec<f64> = p.iter().map(|x| 2.0 * x / (LIMIT * LIMIT)).collect();
            let a = DMatrix::from_fn(free.len(), 5, |u, r| row(r, free[u]));
            let b = DVector::from_iterator(free.len(), free.iter().map(|&j| grad[j]));
            let lam = a
                .clone()
                .svd(true, true)
                .solve(&b, 1e-14)
                .expect("least squares");
            let gscale = grad.iter().fold(1e-3f64, |s, x| s.max(x.abs()));
            let res = (&a * &lam - &b).amax() / gscale;
            worst = worst.max(res);
            assert!(res <= 1e-4, "stationarity {res:e} at {p:.3?}");
            for j in (0..N).filter(|_| free.len() >= 5) {
                let jl: f64 = (0..5).map(|r| row(r, j) * lam[r]).sum();
                if p[j] <= 1e-9 {
                    signs += 1;
                    assert!(
                        grad[j] - jl >= -1e-4 * gscale,
                        "lower multiplier {j} at {p:.3?}"
                    );
                } else if p[j] >= LIMIT - 1e-9 {
                    signs += 1;
                    assert!(jl - grad[j] >= -1e-4 * gscale, "upper multiplier {j}");
                }
            }
        }
    }
    println!("pointing KKT: worst stationarity {worst:.1e} (relative); {signs} bound multipliers of the right sign");
    assert!(signs >= 5, "only {signs} bound multipliers checked");
}

#[test]
fn limits_are_respected_exactly() {
    let robot = hanging();
    // A cap on chamber 0 below the unlimited answer's pressure there: the original pressures
    // (chamber 0 at the cap) reach the pose, so it stays reachable, and the answer sits on
    // the cap exactly.
    let cap = 70.0;
    let p1 = [cap, 0.0, 0.0, 120.0, 0.0, 30.0, 0.0, 60.0, 0.0];
    let (target, dir) = pose(&mut SpatialSolver::new(robot), &p1);
    let free = inverse(robot).solve_pointing(target, dir).expect("inverse");
    let want = free.pressures_kpa()[0];
    assert!(want > cap, "the unlimited answer wants {want} kPa");
    let mut limits = [LIMIT; N];
    limits[0] = cap;
    let sol = SpatialInverse::new(robot, &limits)
        .unwrap()
        .solve_pointing(target, dir)
        .expect("inverse");
    let p = sol.pressures_kpa();
    println!("pointing, limit {cap} kPa on chamber 0 (unlimited answer {want:.3}): {p:.3?}");
    assert_eq!(p[0], cap, "{p:?}");
    assert!(
        p.iter().zip(&limits).all(|(x, l)| (0.0..=*l).contains(x)),
        "{p:?}"
    );
    assert!(sol.objective > free.objective);
    assert!(sol.distance_m <= 1e-9 && sol.direction_error_rad.unwrap() <= 1e-9);
}

#[test]
fn bad_directions_and_unreachable_poses_are_refused_and_change_nothing() {
    let robot = hanging();
    let mut inv = inverse(robot);
    let (start, dir) = pose(
        &mut SpatialSolver::new(robot),
        &[80.0, 0.0, 20.0, 0.0, 60.0, 0.0, 0.0, 0.0, 40.0],
    );
    let first = inv.solve_pointing(start, dir).expect("inverse");
    for bad in [
        Vector3::zeros(),
        Vector3::new(f64::NAN, 0.0, 1.0),
        Vector3::new(f64::INFINITY, 0.0, 0.0),
    ] {
        let e = inv.solve_pointing(start, bad).unwrap_err();
        assert_eq!(e, SpatialInverseError::InvalidDirection);
        assert!(!e.to_string().contains('\n'));
    }
    assert_eq!(
        inv.solve_pointing(Vector3::new(0.0, f64::NAN, 0.0), dir)
            .unwrap_err(),
        SpatialInverseError::InvalidTarget
    );
    // Huge but finite: normalised all the same.
    let big = inv
        .solve_pointing(start, dir * 1e300)
        .expect("a huge direction");
    assert_eq!(big.pressures_kpa(), first.pressures_kpa());
    // The straight arm's tip (its full reach) pointing back up the arm.
    let (straight, down) = pose(&mut SpatialSolver::new(robot), &[0.0; N]);
    match inv.solve_pointing(straight, -down) {
        Err(
            e @ SpatialInverseError::Unreachable {
                distance_m,
                angle_rad: Some(a),
            },
        ) => {
            println!("unreachable pose: {e}");
            assert!(distance_m.is_finite() && a.is_finite() && (distance_m > 1e-3 || a > 1e-3));
            assert!(!e.to_string().contains('\n') && e.to_string().contains("out of reach"));
        }
        other => panic!("{other:?}"),
    }
    // The state is the first point's: solving it again is immediate and identical.
    let again = inv.solve_pointing(start, dir).expect("inverse");
    assert_eq!(again.pressures_kpa(), first.pressures_kpa());
    assert!(again.forward_solves <= 2, "{}", again.forward_solves);
    // A position solve reports no direction error.
    assert_eq!(inv.solve(start).expect("inverse").direction_error_rad, None);
}

/// Two sections (six chambers, five equations) may try: their own poses are reachable.
#[test]
fn two_sections_reach_their_own_poses() {
    let robot = arm([0.0, 1.0, 0.0, 0.0], 2);
    let mut rng = Rng(99);
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..8 {
        let p0 = random_pressures(&mut rng, 6);
        let (target, dir) = pose(&mut SpatialSolver::new(robot), &p0);
        let sol = inverse(robot)
            .solve_pointing(target, dir)
            .unwrap_or_else(|e| panic!("{k} {p0:.1?}: {e}"));
        in_bounds(sol.pressures_kpa());
        let (r, d3) = pose(&mut SpatialSolver::new(robot), sol.pressures_kpa());
        let (et, ed) = ((r - target).norm(), angle(&d3, &dir));
        worst = (worst.0.max(et), worst.1.max(ed));
        assert!(et <= 1e-9 && ed <= 1e-9, "{k}: {et:e} m, {ed:e} rad");
        assert!(objective(sol.pressures_kpa()) <= objective(&p0) * (1.0 + 1e-9) + 1e-12);
    }
    println!(
        "two sections, own poses: worst tip {:.1e} m, direction {:.1e} rad",
        worst.0, worst.1
    );
}

/// A circle (3 cm, 120 points, 8 mm above the straight tip) with the tangent tilted 15°
/// outwards from the vertical, tracked warm: on target at every point, neighbours close,
/// and the loop closes (no branch switch).
#[test]
fn pointing_circle_is_tracked_continuously_and_closes() {
    let robot = hanging();
    let (straight, _) = pose(&mut SpatialSolver::new(robot), &[0.0; N]);
    let centre = straight + Vector3::new(0.0, 0.0, 0.008);
    let n = 120;
    let tilt = 15f64.to_radians();
    let mut inv = inverse(robot);
    let (mut prev, mut first): (Option<Vec<f64>>, Option<Vec<f64>>) = (None, None);
    let (mut jump, mut solves, mut worst) = (0.0f64, 0, (0.0f64, 0.0f64));
    for k in 0..=n {
        let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let radial = Vector3::new(a.cos(), a.sin(), 0.0);
        let target = centre + radial * 0.03;
        let dir = radial * tilt.sin() - Vector3::z() * tilt.cos();
        let sol = inv
            .solve_pointing(target, dir)
            .unwrap_or_else(|e| panic!("point {k}: {e}"));
        let p = sol.pressures_kpa().to_vec();
        in_bounds(&p);
        let (r, d3) = pose(&mut SpatialSolver::new(robot), &p);
        let (et, ed) = ((r - target).norm(), angle(&d3, &dir));
        worst = (worst.0.max(et), worst.1.max(ed));
        assert!(et <= 1e-9 && ed <= 1e-9, "point {k}: {et:e} m, {ed:e} rad");
        if k > 0 {
            solves += sol.forward_solves;
        }
        if let Some(q) = &prev {
            jump = jump.max(
                p.iter()
                    .zip(q)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs())),
            );
        }
        first.get_or_insert_with(|| p.clone());
        prev = Some(p);
    }
    let closure = prev
        .unwrap()
        .iter()
        .zip(first.as_ref().unwrap())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "pointing circle: worst tip {:.1e} m, direction {:.1e} rad; largest neighbour jump {jump:.2} kPa, closure {closure:.1e} kPa, {:.1} forward solves per point",
        worst.0,
        worst.1,
        solves as f64 / n as f64
    );
    assert!(jump <= 15.0, "jump {jump}");
    assert!(closure <= 1e-6, "closure {closure}");
}

/// Live control runs for hours: the curvature estimate and the predictor carried from point
/// to point drifted over a thousand laps of the bench's pointing circle until a point stalled
/// 1.5 mm short (point 138 825 before the retry with both started afresh). 1 200 laps, every
/// point reached, and the last lap checked by independent forward solves (about 10 s).
#[test]
fn pointing_circle_survives_a_thousand_laps() {
    let robot = hanging();
    let (straight, _) = pose(&mut SpatialSolver::new(robot), &[0.0; N]);
    let centre = straight + Vector3::new(0.0, 0.0, 0.008);
    let n = 120;
    let laps = 1200;
    let tilt = 15f64.to_radians();
    let goal = |k: usize| {
        let a = 0.5 + 2.0 * std::f64::consts::PI * (k % n) as f64 / n as f64;
        let radial = Vector3::new(a.cos(), a.sin(), 0.0);
        (
            centre + radial * 0.03,
            radial * tilt.sin() - Vector3::z() * tilt.cos(),
        )
    };
    let mut inv = inverse(robot);
    let mut fresh = SpatialSolver::new(robot);
    for k in 0..=n * laps {
        let (target, dir) = goal(k);
        let sol = inv
            .solve_pointing(target, dir)
            .unwrap_or_else(|e| panic!("point {k} (lap {}): {e}", k / n));
        if k >= n * (laps - 1) {
            let p = sol.pressures_kpa();
            in_bounds(p);
            fresh.reset();
            let (r, d3) = pose(&mut fresh, p);
            let (et, ed) = ((r - target).norm(), angle(&d3, &dir));
            assert!(et <= 1e-9 && ed <= 1e-9, "point {k}: {et:e} m, {ed:e} rad");
        }
    }
}

#[test]
fn single_precision_pointing() {
    let sections = [(0.0231f32, 1.3e-6f32), (0.0184, 1.45e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528f32, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    let robot = SpatialRobot::new(&sections, [0.0f32, 1.0, 0.0, 0.0])
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .unwrap();
    let p0 = [100.0f32, 0.0, 30.0, 0.0, 80.0, 50.0, 0.0, 40.0, 0.0];
    let tip = SpatialSolver::new(robot).solve(&p0).unwrap().tip;
    let dir: Vector3<f32> = tip.rotation.column(2).into_owned();
    let sol = SpatialInverse::new(robot, &[200.0f32; 9])
        .unwrap()
        .solve_pointing(tip.position_m, dir)
        .expect("f32 pointing inverse");
    // The default tolerance, 0.1 √ε L = 1.7e-5 m in f32 (a direction error counts as 2L α).
    assert!(sol.distance_m <= 2e-5, "{}", sol.distance_m);
    assert!(sol.direction_error_rad.unwrap() <= 1e-4);
    assert!(sol
        .pressures_kpa()
        .iter()
        .all(|&x| (0.0..=200.0).contains(&x)));
}
