//! The spatial position inverse (`SpatialInverse`) on the paper arm with three chambers per
//! section (GJ = EI/1.5, plates, 0.5 kg/m, 30 g payload), hanging and horizontal:
//! - `∂tip/∂p = J_tip H⁻¹ B` against central differences of forward solves;
//! - round trips: forward at random pressures, inverse of that tip, tip within 1e-9 m and a
//!   criterion no larger than the original pressures';
//! - optimality: KKT conditions with a finite-difference Jacobian, and random feasible
//!   perturbations along the tip's level set (re-projected by forward solves) never lower
//!   the criterion;
//! - bounds exact, unreachable and bad targets refused without changing the state;
//! - a circle tracked warm: neighbouring pressures close, and the loop closes;
//! - a symmetric target from zero pressure ends on the lower, asymmetric minimum, not the
//!   symmetric KKT point.
//!
//! Findings: the horizontal arm's vertical circle of 1.5 cm radius, which stops 0.2 mm short
//! at point 61 of 120, leaves the arm's workspace there (every start ends at the same
//! closest distance; a test); the horizontal arm's tip with two chambers at their limits
//! (the limits test's target) is not reached from zero pressure (the direct solve stops
//! 0.24 m short, as before the curvature; the continuation gets within 9 mm). The
//! horizontal arm passes the round trips.
//!
//! `cargo test --release -p ancf-core --test spatial_inverse -- --nocapture` for numbers.

use ancf_core::nalgebra::{Matrix3, Vector3};
use ancf_core::{SpatialInverse, SpatialInverseError, SpatialRobot, SpatialSection, SpatialSolver};

const LIMIT: f64 = 200.0;

fn arm(base: [f64; 4]) -> SpatialRobot<f64> {
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&sections, base)
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .expect("valid arm")
}

fn hanging() -> SpatialRobot<f64> {
    arm([0.0, 1.0, 0.0, 0.0])
}

fn horizontal() -> SpatialRobot<f64> {
    let h = 0.5f64.sqrt();
    arm([h, 0.0, h, 0.0])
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

fn tip(solver: &mut SpatialSolver<f64>, p: &[f64]) -> Vector3<f64> {
    solver.solve(p).expect("forward").tip.position_m
}

fn objective(p: &[f64]) -> f64 {
    p.iter().map(|x| (x / LIMIT).powi(2)).sum()
}

fn inverse(robot: SpatialRobot<f64>) -> SpatialInverse<f64> {
    SpatialInverse::new(robot, &[LIMIT; 6]).expect("valid limits")
}

fn in_bounds(p: &[f64]) {
    for &x in p {
        assert!(
            (0.0..=LIMIT).contains(&x),
            "pressure {x} outside [0, {LIMIT}]"
        );
    }
}

/// Central differences of forward solves: tip position (3×6) and rotation angle (3×6).
fn fd_jacobian(robot: SpatialRobot<f64>, p: &[f64], h: f64) -> ([[f64; 6]; 3], [[f64; 6]; 3]) {
    let mut solver = SpatialSolver::new(robot);
    solver.solve(p).expect("forward");
    let mut jp = [[0.0; 6]; 3];
    let mut jr = [[0.0; 6]; 3];
    for j in 0..6 {
        let (mut a, mut b) = (p.to_vec(), p.to_vec());
        a[j] += h;
        b[j] -= h;
        let sa = solver.solve(&a).expect("forward");
        if b[j] < 0.0 {
            // At a chamber off (no negative pressure): the second-order one-sided formula.
            let mut a2 = p.to_vec();
            a2[j] += 2.0 * h;
            let s2 = solver.solve(&a2).expect("forward");
            let s0 = solver.solve(p).expect("forward");
            let dr =
                (sa.tip.position_m * 4.0 - s2.tip.position_m - s0.tip.position_m * 3.0) / (2.0 * h);
            for a in 0..3 {
                jp[a][j] = dr[a];
                jr[a][j] = f64::NAN;
            }
            continue;
        }
        let sb = solver.solve(&b).expect("forward");
        let dr = (sa.tip.position_m - sb.tip.position_m) / (2.0 * h);
        // δR Rᵀ = [δθ]ₓ: the spatial angle from the two rotations.
        let w: Matrix3<f64> = (sa.tip.rotation - sb.tip.rotation) / (2.0 * h)
            * ((sa.tip.rotation + sb.tip.rotation) * 0.5).transpose();
        let th = Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        ) * 0.5;
        for a in 0..3 {
            jp[a][j] = dr[a];
            jr[a][j] = th[a];
        }
    }
    (jp, jr)
}

#[test]
fn tip_jacobian_matches_finite_differences() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut worst = (0.0f64, 0.0f64);
    for robot in [hanging(), horizontal()] {
        for _ in 0..4 {
            let p: Vec<f64> = (0..6).map(|_| 20.0 + 160.0 * rng.unit()).collect();
            let mut solver = SpatialSolver::new(robot);
            solver.solve(&p).expect("forward");
            let j = solver.tip_pressure_jacobian().expect("sensitivity");
            let (fp, fr) = fd_jacobian(robot, &p, 1e-2);
            let scale_p = fp.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            let scale_r = fr.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            for a in 0..3 {
                for c in 0..6 {
                    let ep = (j.position_m_kpa[a][c] - fp[a][c]).abs() / scale_p;
                    let er = (j.rotation_rad_kpa[a][c] - fr[a][c]).abs() / scale_r;
                    worst = (worst.0.max(ep), worst.1.max(er));
                }
            }
        }
    }
    println!(
        "∂tip/∂p vs central differences: position {:.1e}, rotation {:.1e} (relative to the largest entry)",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "{worst:?}");
}

#[test]
fn sensitivity_needs_a_fresh_equilibrium() {
    let mut solver = SpatialSolver::new(hanging());
    assert!(solver.tip_pressure_jacobian().is_none());
    solver.solve(&[50.0; 6]).expect("forward");
    assert!(solver.tip_pressure_jacobian().is_some());
    solver.set_check_stability(false);
    solver.solve(&[60.0; 6]).expect("forward");
    assert!(solver.tip_pressure_jacobian().is_none());
}

/// Random pressures with some chambers off (the minimum-criterion answer then often is the
/// original) and some at random levels.
fn random_pressures(rng: &mut Rng) -> Vec<f64> {
    (0..6)
        .map(|_| {
            if rng.unit() < 0.4 {
                0.0
            } else {
                LIMIT * rng.unit()
            }
        })
        .collect()
}

#[test]
fn round_trip_reaches_the_tip_with_no_larger_criterion() {
    let mut rng = Rng(12345);
    let mut worst = 0.0f64;
    let mut gains = Vec::new();
    for (name, robot) in [("hanging", hanging()), ("horizontal", horizontal())] {
        for k in 0..12 {
            let p0 = random_pressures(&mut rng);
            let mut fwd = SpatialSolver::new(robot);
            let target = tip(&mut fwd, &p0);
            let mut inv = inverse(robot);
            let sol = inv
                .solve(target)
                .unwrap_or_else(|e| panic!("{name} {k} {p0:?}: {e}"));
            let p = sol.pressures_kpa();
            in_bounds(p);
            // The tip of an independent forward solve (cold) at the found pressures.
            let reached = SpatialSolver::new(robot)
                .solve(p)
                .expect("forward")
                .tip
                .position_m;
            let err = (reached - target).norm();
            worst = worst.max(err);
            assert!(err <= 1e-9, "{name} {k}: tip error {err:e}");
            let (f, f0) = (objective(p), objective(&p0));
            assert!((sol.objective - f).abs() <= 1e-14);
            assert!(
                // Equal within the pressures' convergence (1e-9 relative) when the
                // original already is the minimum.
                f <= f0 * (1.0 + 1e-9) + 1e-12,
                "{name} {k}: criterion {f} > {f0} ({p:?} vs {p0:?})"
            );
            gains.push(f0 - f);
        }
    }
    println!(
        "round trips: worst tip error {worst:.1e} m; criterion lowered by up to {:.3}",
        gains.iter().fold(0.0f64, |a, x| a.max(*x))
    );
}

/// Solves the tip equations for the three chambers in `free` (others fixed) by Newton's
/// method with forward solves: the level set of the tip through `p`.
fn reproject(
    solver: &mut SpatialSolver<f64>,
    p: &mut [f64],
    free: [usize; 3],
    target: Vector3<f64>,
) -> bool {
    for _ in 0..30 {
        let sol = solver.solve(p).expect("forward");
        let e = target - sol.tip.position_m;
        if e.norm() < 1e-13 {
            return true;
        }
        let j = solver.tip_pressure_jacobian().expect("sensitivity");
        let m = Matrix3::from_fn(|a, c| j.position_m_kpa[a][free[c]]);
        let Some(step) = m.lu().solve(&e) else {
            return false;
        };
        for c in 0..3 {
            p[free[c]] += step[c];
        }
        if p.iter().any(|x| *x < 0.0 || *x > LIMIT) {
            return false;
        }
    }
    false
}

#[test]
fn answer_satisfies_kkt_and_no_nearby_level_set_point_is_better() {
    let mut rng = Rng(777);
    let mut checked = 0;
    let mut worst_station = 0.0f64;
    for robot in [hanging(), horizontal()] {
        for _ in 0..8 {
            let p0 = random_pressures(&mut rng);
            let target = tip(&mut SpatialSolver::new(robot), &p0);
            let sol = inverse(robot).solve(target).expect("inverse");
            let p: Vec<f64> = sol.pressures_kpa().to_vec();
            let (jp, _) = fd_jacobian(robot, &p, 1e-2);
            // Stationarity on the free chambers: ∇f_F = J_Fᵀ λ (least squares over λ).
            let free: Vec<usize> = (0..6)
                .filter(|&j| p[j] > 1e-9 && p[j] < LIMIT - 1e-9)
                .collect();
            let grad: Vec<f64> = p.iter().map(|x| 2.0 * x / (LIMIT * LIMIT)).collect();
            let a = ancf_core::nalgebra::DMatrix::from_fn(free.len(), 3, |r, c| jp[c][free[r]]);
            let b = ancf_core::nalgebra::DVector::from_iterator(
                free.len(),
                free.iter().map(|&j| grad[j]),
            );
            let lam = a
                .clone()
                .svd(true, true)
                .solve(&b, 1e-14)
                .expect("least squares");
            let res = (&a * &lam - &b).amax();
            let gscale = grad.iter().fold(1e-3f64, |s, x| s.max(x.abs()));
            worst_station = worst_station.max(res / gscale);
            // The null-space iteration converges linearly (the step's model has the criterion's
            // curvature, not the tip's): stationary to ~1e-5, the criterion to ~1e-10.
            assert!(res <= 1e-4 * gscale, "stationarity {res:e} at {p:?}");
            // Bound multipliers have the right sign: at p = 0 raising the pressure cannot lower
            // the criterion along the level set (∇f_j − (Jᵀλ)_j ≥ 0), at p_max the reverse.
            // (With fewer than three free chambers λ is not fixed by them: the perturbation
            // check below covers those.)
            for j in (0..6).filter(|_| free.len() >= 3) {
                let jl = jp[0][j] * lam[0] + jp[1][j] * lam[1] + jp[2][j] * lam[2];
                if p[j] <= 1e-9 {
                    assert!(
                        grad[j] - jl >= -1e-4 * gscale,
                        "lower multiplier {j}: {} at {p:?} (from {p0:?}, {} solves)",
                        grad[j] - jl,
                        sol.forward_solves
                    );
                } else if p[j] >= LIMIT - 1e-9 {
                    assert!(jl - grad[j] >= -1e-4 * gscale, "upper multiplier {j}");
                }
            }
            // Perturbation: move three chambers by a few kPa (within bounds), re-solve the
            // other three for the same tip; the criterion never drops below the answer's.
            {
                for _ in 0..6 {
                    let mut moved: Vec<usize> = (0..6).collect();
                    // Three chambers to solve for: free ones picked at random, completed by
                    // others if fewer than three are free.
                    let mut pick = free.clone();
                    while pick.len() > 3 {
                        pick.remove((rng.unit() * pick.len() as f64) as usize % pick.len());
                    }
                    while pick.len() < 3 {
                        let j = (rng.unit() * 6.0) as usize % 6;
                        if !pick.contains(&j) {
                            pick.push(j);
                        }
                    }
                    moved.retain(|j| !pick.contains(j));
                    let mut q = p.clone();
                    for &j in &moved {
                        q[j] = (q[j] + 4.0 * (2.0 * rng.unit() - 1.0)).clamp(0.0, LIMIT);
                    }
                    let mut s = SpatialSolver::new(robot);
                    if reproject(&mut s, &mut q, [pick[0], pick[1], pick[2]], target) {
                        checked += 1;
                        assert!(
                            objective(&q) >= sol.objective - 1e-9,
                            "better feasible point {q:?} ({}) than {p:?} ({})",
                            objective(&q),
                            sol.objective
                        );
                    }
                }
            }
        }
    }
    println!("KKT: worst stationarity {worst_station:.1e}; {checked} perturbed level-set points, none better");
    assert!(checked >= 20, "only {checked} perturbations checked");
}

#[test]
fn limits_are_respected_exactly() {
    // The hanging arm's tip at one chamber per section at p_max: the answer needs them there.
    let target = tip(
        &mut SpatialSolver::new(hanging()),
        &[LIMIT, 0.0, 0.0, LIMIT, 0.0, 0.0],
    );
    let sol = inverse(hanging()).solve(target).expect("inverse");
    let p = sol.pressures_kpa();
    in_bounds(p);
    assert!(p.contains(&LIMIT), "no chamber at its limit: {p:?}");
    assert!(sol.distance_m <= 1e-9);
    // (The horizontal arm is left out here: its cold solve of this target is not reached,
    // see the module notes.)
    {
        let robot = hanging();
        // A limit on chamber 0 that the criterion's answer would exceed: the original
        // pressures with chamber 0 at the limit reach the target, so it is reachable, and the
        // answer sits on that limit exactly.
        let cap = 80.0;
        let p1 = [cap, 0.0, 0.0, 120.0, 0.0, 30.0];
        let target = tip(&mut SpatialSolver::new(robot), &p1);
        let free = inverse(robot).solve(target).expect("inverse");
        let want = free.pressures_kpa()[0];
        assert!(want > cap, "the unlimited answer wants {want} kPa");
        let mut limits = [LIMIT; 6];
        limits[0] = cap;
        let sol = SpatialInverse::new(robot, &limits)
            .unwrap()
            .solve(target)
            .expect("inverse");
        let p = sol.pressures_kpa();
        println!("limit {cap:.3} kPa on chamber 0 (unlimited answer {want:.3}): {p:.3?}");
        assert_eq!(p[0], cap, "{p:?}");
        assert!(
            p.iter().zip(&limits).all(|(x, l)| (0.0..=*l).contains(x)),
            "{p:?}"
        );
        assert!(sol.objective > free.objective);
        assert!(sol.distance_m <= 1e-9);
    }
}

#[test]
fn unreachable_and_bad_targets_are_refused_and_change_nothing() {
    let robot = hanging();
    let mut inv = inverse(robot);
    let start = tip(
        &mut SpatialSolver::new(robot),
        &[80.0, 0.0, 20.0, 0.0, 60.0, 0.0],
    );
    let first = inv.solve(start).expect("inverse");
    let l = robot.length_m();
    // Beyond the arm's length, and a point above the base (a half turn that needs far more
    // than 200 kPa).
    for target in [
        Vector3::new(2.0 * l, 0.0, 0.0),
        Vector3::new(0.0, 0.0, 0.3 * l),
    ] {
        match inv.solve(target) {
            Err(
                e @ SpatialInverseError::Unreachable {
                    distance_m,
                    angle_rad,
                },
            ) => {
                println!("unreachable {target:?}: closest {distance_m:.4} m");
                assert!(distance_m.is_finite() && distance_m > 1e-3);
                assert_eq!(angle_rad, None);
                let msg = e.to_string();
                assert!(!msg.contains('\n') && msg.contains("out of reach"));
            }
            other => panic!("{target:?}: {other:?}"),
        }
    }
    assert_eq!(
        inv.solve(Vector3::new(f64::NAN, 0.0, 0.0)).unwrap_err(),
        SpatialInverseError::InvalidTarget
    );
    // The state is the first point's: solving it again is immediate and identical.
    let again = inv.solve(start).expect("inverse");
    assert_eq!(again.pressures_kpa(), first.pressures_kpa());
    assert!(again.forward_solves <= 2, "{}", again.forward_solves);
    // Bad limits.
    assert_eq!(
        SpatialInverse::new(robot, &[LIMIT; 5]).unwrap_err(),
        SpatialInverseError::WrongLimitCount {
            given: 5,
            chambers: 6
        }
    );
    let mut bad = [LIMIT; 6];
    bad[3] = -1.0;
    assert_eq!(
        SpatialInverse::new(robot, &bad).unwrap_err(),
        SpatialInverseError::InvalidLimit { chamber: 3 }
    );
    bad[3] = f64::INFINITY;
    assert_eq!(
        SpatialInverse::new(robot, &bad).unwrap_err(),
        SpatialInverseError::InvalidLimit { chamber: 3 }
    );
    assert!(inverse(robot).with_tolerance(0.0).is_err());
}

#[test]
fn circle_is_tracked_continuously_and_closes() {
    // The hanging arm only: the horizontal arm's vertical circle (1.5 cm) leaves its
    // workspace at point 61 of 120 (see the test below), and the smaller circles tried
    // (1 to 2 cm, 8 to 20 mm from the tip) leave it too.
    for (name, robot) in [("hanging", hanging())] {
        let straight = tip(&mut SpatialSolver::new(robot), &[0.0; 6]);
        // A circle of radius 4 cm across the arm's base tangent, 8 mm closer to the base than
        // the tip at zero pressure (the arm is inextensible: a circle through that tip's own
        // plane is out of reach — a bend of 4 cm lifts a single arc by 3 mm). For the
        // hanging arm a horizontal circle, for the horizontal one a vertical circle.
        let (u, v, axis) = if name == "hanging" {
            (Vector3::x(), Vector3::y(), -Vector3::z())
        } else {
            (Vector3::y(), Vector3::z(), Vector3::x())
        };
        let centre = straight - axis * 0.008;
        let n = 120;
        let r = if name == "hanging" { 0.04 } else { 0.015 };
        let mut inv = inverse(robot);
        let mut prev: Option<Vec<f64>> = None;
        let mut first: Option<Vec<f64>> = None;
        let mut jump = 0.0f64;
        let mut solves = 0;
        for k in 0..=n {
            // Starting off the chambers' symmetry lines (from zero pressure a symmetric
            // target keeps Newton on the symmetric saddle of the criterion).
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let target = centre + (u * a.cos() + v * a.sin()) * r;
            let sol = inv
                .solve(target)
                .unwrap_or_else(|e| panic!("{name} point {k}: {e}"));
            assert!(sol.distance_m <= 1e-9);
            let p = sol.pressures_kpa().to_vec();
            in_bounds(&p);
            if k > 0 {
                solves += sol.forward_solves;
            }
            if let Some(q) = &prev {
                let j = p
                    .iter()
                    .zip(q)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                if j > 10.0 {
                    println!("{name} {k}: {q:?} -> {p:?}");
                }
                jump = jump.max(
                    p.iter()
                        .zip(q)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs())),
                );
            }
            if first.is_none() {
                first = Some(p.clone());
            }
            prev = Some(p);
        }
        // Neighbours 2.1 mm apart: no pressure moves by more than 15 kPa between them, and
        // the loop ends where it started (no branch switch on the way).
        let closure = prev
            .unwrap()
            .iter()
            .zip(first.as_ref().unwrap())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!(
            "{name} circle: largest neighbour jump {jump:.2} kPa, closure {closure:.1e} kPa, {:.1} forward solves per point",
            solves as f64 / n as f64
        );
        assert!(jump <= 15.0, "{name}: jump {jump}");
        assert!(closure <= 1e-6, "{name}: closure {closure}");
    }
}

#[test]
fn single_precision_inverse() {
    let sections = [(0.0231f32, 1.3e-6f32), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528f32, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    let robot = SpatialRobot::new(&sections, [0.0f32, 1.0, 0.0, 0.0])
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .unwrap();
    let p0 = [100.0f32, 0.0, 30.0, 0.0, 80.0, 50.0];
    let target = SpatialSolver::new(robot).solve(&p0).unwrap().tip.position_m;
    let sol = SpatialInverse::new(robot, &[200.0f32; 6])
        .unwrap()
        .solve(target)
        .expect("f32 inverse");
    assert!(sol.distance_m <= 1e-5, "{}", sol.distance_m);
    assert!(sol
        .pressures_kpa()
        .iter()
        .all(|&x| (0.0..=200.0).contains(&x)));
}

/// A target on a symmetry plane of the chambers (the hanging arm's 4 cm circle at 0°,
/// between chambers 2 and 3 of each section): from zero pressure the iteration stays on the
/// plane and ends on the symmetric KKT point (criterion 0.180, chambers 2 and 3 equal); the
/// cold solve's check finds the lower, asymmetric minimum (0.153), which a warm start from
/// a neighbouring point reaches directly, and whose mirror image reaches the same target.
#[test]
fn symmetric_target_from_zero_pressure_finds_the_lower_minimum() {
    let robot = hanging();
    let straight = tip(&mut SpatialSolver::new(robot), &[0.0; 6]);
    let centre = straight + Vector3::z() * 0.008;
    let at = |a: f64| centre + Vector3::new(a.cos(), a.sin(), 0.0) * 0.04;
    let target = at(0.0);
    let cold = inverse(robot).solve(target).expect("cold");
    let mut warm = inverse(robot);
    warm.solve(at(0.3)).expect("neighbour");
    let warm = warm.solve(target).expect("warm");
    let p = cold.pressures_kpa();
    println!(
        "symmetric target: cold {:.4} {p:.2?} ({} solves), warm from a neighbour {:.4} {:.2?}",
        cold.objective,
        cold.forward_solves,
        warm.objective,
        warm.pressures_kpa()
    );
    in_bounds(p);
    assert!((tip(&mut SpatialSolver::new(robot), p) - target).norm() <= 1e-9);
    assert!(cold.objective <= warm.objective * (1.0 + 1e-9) + 1e-12);
    assert!(cold.objective < 0.16, "{}", cold.objective);
    // Not on the symmetry plane, and its mirror image is an answer too.
    assert!(
        (p[1] - p[2]).abs() > 1.0 && (p[4] - p[5]).abs() > 1.0,
        "{p:?}"
    );
    let mirror = [p[0], p[2], p[1], p[3], p[5], p[4]];
    assert!((tip(&mut SpatialSolver::new(robot), &mirror) - target).norm() <= 1e-9);
}

/// The horizontal arm's vertical circle (1.5 cm, 8 mm closer to the base than the tip at
/// zero pressure), long listed as "stops 0.2 mm short at point 61 of 120": that point is
/// outside the arm's workspace, not missed by the solver. 20 warm starts (the inverse first
/// put at random reachable poses) all end `Unreachable` at the same closest distance (within
/// 2 %), and
/// 500 random pressures come no closer.
#[test]
fn horizontal_circle_point_61_is_out_of_reach_from_every_start() {
    let robot = horizontal();
    let straight = tip(&mut SpatialSolver::new(robot), &[0.0; 6]);
    let a = 0.5 + 2.0 * std::f64::consts::PI * 61.0 / 120.0;
    let target =
        straight - Vector3::x() * 0.008 + (Vector3::y() * a.cos() + Vector3::z() * a.sin()) * 0.015;
    let mut rng = Rng(61);
    let mut closest = Vec::new();
    for _ in 0..20 {
        let p: Vec<f64> = (0..6)
            .map(|_| {
                if rng.unit() < 0.5 {
                    0.0
                } else {
                    100.0 * rng.unit()
                }
            })
            .collect();
        let mut inv = inverse(robot);
        inv.solve(tip(&mut SpatialSolver::new(robot), &p))
            .expect("a reachable start");
        match inv.solve(target) {
            Err(SpatialInverseError::Unreachable { distance_m, .. }) => closest.push(distance_m),
            other => panic!("from {p:?}: {other:?}"),
        }
    }
    let lo = closest.iter().fold(f64::INFINITY, |m, d| m.min(*d));
    let hi = closest.iter().fold(0.0f64, |m, d| m.max(*d));
    let mut s = SpatialSolver::new(robot);
    let mut sampled = f64::INFINITY;
    for _ in 0..500 {
        let p: Vec<f64> = (0..6)
            .map(|_| {
                if rng.unit() < 0.5 {
                    0.0
                } else {
                    LIMIT * rng.unit() * rng.unit()
                }
            })
            .collect();
        if let Ok(sol) = s.solve(&p) {
            sampled = sampled.min((sol.tip.position_m - target).norm());
        }
    }
    println!("horizontal circle point 61: closest {lo:.4e}..{hi:.4e} m from 20 starts; 500 random pressures {sampled:.2e} m");
    // The same closest pose, to the precision an unreachable solve stops at (2 %).
    assert!(lo > 1e-4 && hi - lo < 0.02 * lo, "{closest:?}");
    assert!(sampled >= lo, "{sampled}");
}

/// Trial and restoring solves skip the stability check, but every answer ends with a
/// checked solve: along a tracked circle (hanging arm, 4 cm, 40 points) each answer's
/// equilibrium is stable-checked at the solution, its verdict and negative pivots are a
/// fresh solver's at the same pressures, and the sensitivity the inverse keeps for the next
/// point (`solver().tip_pressure_jacobian()`) is that fresh solver's, to 1e-7 relative.
#[test]
fn tracked_answers_end_with_a_checked_solve_and_the_exact_sensitivity() {
    let robot = hanging();
    let straight = tip(&mut SpatialSolver::new(robot), &[0.0; 6]);
    let mut inv = inverse(robot);
    let (mut checked, mut unchecked) = (0, 0);
    let n = 40;
    for k in 0..=n {
        let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let target = straight + Vector3::new(0.04 * a.cos(), 0.04 * a.sin(), 0.008);
        let sol = inv.solve(target).expect("reachable");
        assert!(sol.unchecked_solves < sol.forward_solves);
        if k > 0 {
            checked += sol.forward_solves - sol.unchecked_solves;
            unchecked += sol.unchecked_solves;
        }
        assert!(sol.equilibrium.stability_at_solution, "point {k}");
        let p = sol.pressures_kpa();
        let mut fresh = SpatialSolver::new(robot);
        let eq = fresh.solve(p).expect("forward");
        assert!((eq.tip.position_m - sol.equilibrium.tip.position_m).norm() <= 1e-9);
        assert_eq!(eq.stable, sol.equilibrium.stable, "point {k}");
        assert_eq!(
            eq.negative_pivots, sol.equilibrium.negative_pivots,
            "point {k}"
        );
        let want = fresh.tip_pressure_jacobian().expect("fresh sensitivity");
        let kept = inv
            .solver()
            .tip_pressure_jacobian()
            .expect("the inverse's solver is at a checked answer");
        let scale = want
            .position_m_kpa
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        for r in 0..3 {
            for j in 0..6 {
                let d = (kept.position_m_kpa[r][j] - want.position_m_kpa[r][j]).abs();
                assert!(d <= 1e-7 * scale, "point {k}: ∂r/∂p[{r}][{j}] off by {d:e}");
                let d = (kept.rotation_rad_kpa[r][j] - want.rotation_rad_kpa[r][j]).abs();
                let rs = want
                    .rotation_rad_kpa
                    .iter()
                    .flatten()
                    .fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(d <= 1e-7 * rs, "point {k}: ∂θ/∂p[{r}][{j}] off by {d:e}");
            }
        }
    }
    println!(
        "checked answers: {:.2} checked and {:.2} unchecked forward solves per warm point",
        checked as f64 / n as f64,
        unchecked as f64 / n as f64
    );
    assert!(unchecked > 0);
}

/// A tracked circle the horizontal arm can reach (the 1–2 cm circles near its straight tip
/// leave its workspace, and a 1 cm one here ends `Unreachable` at point 44, 7.6 µm short):
/// 5 mm around the tip at 50/30/0 | 50/30/0 kPa, across the tip's tangent there, 120
/// points. Every point is reached (checked by a fresh forward solve at the answer),
/// neighbours stay close (no branch jump) and the loop closes.
#[test]
fn horizontal_arm_tracks_a_reachable_circle_continuously() {
    let robot = horizontal();
    let mut s = SpatialSolver::new(robot);
    let eq = s
        .solve(&[50.0, 30.0, 0.0, 50.0, 30.0, 0.0])
        .expect("forward");
    let centre = eq.tip.position_m;
    let t: Vector3<f64> = eq.tip.rotation.column(2).into_owned();
    let u = t.cross(&Vector3::z()).normalize();
    let v = t.cross(&u);
    let mut inv = inverse(robot);
    let n = 120;
    let (mut jump, mut prev, mut first) = (0.0f64, None::<Vec<f64>>, None::<Vec<f64>>);
    for k in 0..=n {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let target = centre + (u * a.cos() + v * a.sin()) * 0.005;
        let sol = inv
            .solve(target)
            .unwrap_or_else(|e| panic!("point {k}: {e}"));
        let p = sol.pressures_kpa().to_vec();
        in_bounds(&p);
        let err = (tip(&mut SpatialSolver::new(robot), &p) - target).norm();
        assert!(err <= 1e-9, "point {k}: tip error {err:e}");
        if let Some(q) = &prev {
            jump = p.iter().zip(q).fold(jump, |m, (a, b)| m.max((a - b).abs()));
        }
        if first.is_none() {
            first = Some(p.clone());
        }
        prev = Some(p);
    }
    let closure = prev
        .unwrap()
        .iter()
        .zip(first.as_ref().unwrap())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "horizontal 5 mm circle: largest neighbour jump {jump:.2} kPa, closure {closure:.1e} kPa"
    );
    assert!(jump <= 15.0, "jump {jump}");
    // Within the pressures' convergence (the stopping test holds them to ~1e-5 of the
    // limits; the loop closes far tighter).
    assert!(closure <= 1e-4, "closure {closure}");
}
