//! The core's spatial solver (`ancf_core::SpatialSolver`, Legendre strain, 4 modes per
//! component per section) against the exact spatial Kirchhoff rod (`ancf_suite::spatial`,
//! shooting to machine precision) and the planar reference (`ancf_suite::kirchhoff`): arcs
//! in arbitrary planes from three chambers, gravity out of the plane with torsion, payload,
//! plates, the paper robot horizontal and hanging at several pressures, the horizontal
//! arm's out-of-plane instability, a planar arm in a tilted plane, warm against cold.
//! Required: tip error ≤ 10⁻³ of the length everywhere.
//!
//! Run with `cargo test --release --test spatial_solver -- --nocapture` for the numbers.

use ancf_core::nalgebra::{Matrix3, Vector3};
use ancf_core::{SpatialRobot, SpatialSection, SpatialSolution, SpatialSolver};
use ancf_suite::kirchhoff;
use ancf_suite::spatial::{quat_to_matrix, Quat, Rod, Section, Shape};
use ancf_suite::Rng;
use std::f64::consts::PI;

/// One section of a case: both models are built from it.
#[derive(Clone)]
struct Sec {
    length_m: f64,
    ei: f64,
    gj: f64,
    rho: f64,
    plate: (f64, f64),
    /// (angle rad, coefficient m³, pressure kPa)
    chambers: Vec<(f64, f64, f64)>,
}

#[derive(Clone)]
struct Case {
    name: String,
    sections: Vec<Sec>,
    base: Quat,
    offset_m: f64,
    gravity: [f64; 3],
    payload_kg: f64,
    tip_force_n: [f64; 3],
}

impl Case {
    fn reference(&self) -> Rod {
        let sections = self
            .sections
            .iter()
            .map(|s| {
                s.chambers.iter().fold(
                    Section::new(s.length_m, s.ei, s.gj)
                        .with_density(s.rho)
                        .with_plate(s.plate.0, s.plate.1),
                    |sec, &(a, coef, p)| sec.with_chamber(a, 1000.0 * p * coef),
                )
            })
            .collect();
        Rod::new(sections, self.base)
            .with_gravity(self.gravity)
            .with_payload(self.payload_kg)
            .with_base_offset(self.offset_m)
            .with_tip_wrench(self.tip_force_n, [0.0; 3])
    }

    fn core(&self) -> (SpatialSolver<f64>, Vec<f64>) {
        let sections: Vec<_> = self
            .sections
            .iter()
            .map(|s| {
                s.chambers.iter().fold(
                    SpatialSection::new(s.length_m, s.ei, s.gj)
                        .with_density(s.rho)
                        .with_plate(s.plate.0, s.plate.1),
                    |sec, &(a, coef, _)| sec.with_chamber(a, coef),
                )
            })
            .collect();
        let pressures = self
            .sections
            .iter()
            .flat_map(|s| s.chambers.iter().map(|c| c.2))
            .collect();
        let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
        let robot = SpatialRobot::new(&sections, self.base)
            .and_then(|r| r.with_gravity(v(self.gravity)))
            .and_then(|r| r.with_payload(self.payload_kg))
            .and_then(|r| r.with_base_offset(self.offset_m))
            .and_then(|r| r.with_tip_force(v(self.tip_force_n)))
            .unwrap();
        (SpatialSolver::new(robot), pressures)
    }

    fn length_m(&self) -> f64 {
        self.offset_m
            + self
                .sections
                .iter()
                .map(|s| s.length_m + s.plate.0)
                .sum::<f64>()
    }
}

fn three(s_m3: f64, p: [f64; 3], phase: f64) -> Vec<(f64, f64, f64)> {
    (0..3)
        .map(|j| (phase + 2.0 * PI * j as f64 / 3.0, s_m3, p[j]))
        .collect()
}

fn sec(
    length_m: f64,
    ei: f64,
    gj: f64,
    rho: f64,
    plate: (f64, f64),
    ch: Vec<(f64, f64, f64)>,
) -> Sec {
    Sec {
        length_m,
        ei,
        gj,
        rho,
        plate,
        chambers: ch,
    }
}

fn case(name: &str, sections: Vec<Sec>, base: Quat) -> Case {
    Case {
        name: name.into(),
        sections,
        base,
        offset_m: 0.0,
        gravity: [0.0; 3],
        payload_kg: 0.0,
        tip_force_n: [0.0; 3],
    }
}

fn random_quat(rng: &mut Rng) -> Quat {
    loop {
        let q = [rng.sym(), rng.sym(), rng.sym(), rng.sym()];
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 0.1 && n < 1.0 {
            return q.map(|x| x / n);
        }
    }
}

/// The base frame with tangent `d₃ = t` and `d₁ = e_z` (t horizontal).
fn base_with_tangent(t: [f64; 3], d1: [f64; 3]) -> Quat {
    let d2 = [
        t[1] * d1[2] - t[2] * d1[1],
        t[2] * d1[0] - t[0] * d1[2],
        t[0] * d1[1] - t[1] * d1[0],
    ];
    let m = [
        [d1[0], d2[0], t[0]],
        [d1[1], d2[1], t[1]],
        [d1[2], d2[2], t[2]],
    ];
    ancf_suite::spatial::quat_from_matrix(&m)
}

/// Tip position error (m) and frame error (largest entry) of the core against the reference.
fn compare(shape: &Shape, sol: &SpatialSolution<f64>) -> (f64, f64) {
    let t = shape.tip.position_m;
    let p = sol.tip.position_m;
    let e = ((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2) + (p.z - t[2]).powi(2)).sqrt();
    let r = quat_to_matrix(&shape.tip.orientation);
    let rm = Matrix3::from_fn(|i, j| r[i][j]);
    (e, (sol.tip.rotation - rm).abs().max())
}

/// Solves a case both ways and checks the tip against 10⁻³ L; returns the errors.
fn check(c: &Case) -> (f64, f64, bool, bool) {
    let shape = c
        .reference()
        .solve()
        .unwrap_or_else(|e| panic!("{}: {e}", c.name));
    let (mut solver, p) = c.core();
    let sol = solver
        .solve(&p)
        .unwrap_or_else(|e| panic!("{}: {e}", c.name));
    let (e, er) = compare(&shape, &sol);
    println!(
        "{:<58} tip {:.2e} m ({:.1e} L), frame {:.1e}, stable {}/{} ({} neg), {} it",
        c.name,
        e,
        e / c.length_m(),
        er,
        sol.stable,
        shape.stable,
        sol.negative_pivots,
        sol.iterations
    );
    assert!(e <= 1e-3 * c.length_m(), "{}: {e}", c.name);
    assert!(sol.residual_n_m < 1e-9, "{}: {}", c.name, sol.residual_n_m);
    (e, er, sol.stable, shape.stable)
}

/// The paper robot with plates (sections 0.1528 m, EI 0.0231 / 0.0184 N·m², 0.5 kg/m,
/// 11 mm / 10 g plates, 11 mm base plate) with a chamber at 90° (S⁺) and one at 270° (|S⁻|)
/// per section, in the plane z = 0 (`d₁ = e_z`, tangent at `base_deg` in the plane,
/// gravity −y): the spatial image of the planar paper robot, signed pressure `p` going to
/// the 90° chamber if positive and the 270° one if negative.
fn paper(base_deg: f64, p_kpa: [f64; 2], payload_kg: f64, gj_over_ei: f64) -> Case {
    let s = [[1.23e-6, 1.36e-6], [1.44e-6, 1.51e-6]];
    let ei = [0.0231, 0.0184];
    let sections = (0..2)
        .map(|k| {
            let p = p_kpa[k];
            sec(
                0.1528,
                ei[k],
                gj_over_ei * ei[k],
                0.5,
                (0.011, 0.010),
                vec![
                    (PI / 2.0, s[k][0], p.max(0.0)),
                    (1.5 * PI, s[k][1], (-p).max(0.0)),
                ],
            )
        })
        .collect();
    let a = base_deg.to_radians();
    Case {
        offset_m: 0.011,
        gravity: [0.0, -9.81, 0.0],
        payload_kg,
        ..case(
            &format!(
                "paper {base_deg}°, {p_kpa:?} kPa, {} g, GJ = {gj_over_ei:.2} EI",
                payload_kg * 1e3
            ),
            sections,
            base_with_tangent([a.cos(), a.sin(), 0.0], [0.0, 0.0, 1.0]),
        )
    }
}

#[test]
fn arcs_in_arbitrary_planes_from_three_chambers() {
    let mut rng = Rng::new(5);
    let mut worst = 0.0f64;
    for i in 0..6 {
        let p1 = [rng.unit() * 200.0, rng.unit() * 200.0, 0.0];
        let p2 = [0.0, rng.unit() * 200.0, rng.unit() * 200.0];
        let c = case(
            &format!("weightless arcs {i}, random base"),
            vec![
                sec(0.15, 0.02, 0.013, 0.0, (0.0, 0.0), three(1.3e-6, p1, 0.2)),
                sec(0.15, 0.018, 0.012, 0.0, (0.0, 0.0), three(1.4e-6, p2, -0.7)),
            ],
            random_quat(&mut rng),
        );
        worst = worst.max(check(&c).0);
    }
    println!("arcs: worst tip {worst:.2e} m");
}

#[test]
fn gravity_out_of_the_plane_twists_the_arm() {
    // Horizontal arm, section 1 bent sideways, section 2 up: gravity loads it in torsion.
    for (grams, gj) in [
        (0.0, 1.0 / 1.5),
        (30.0, 1.0 / 1.5),
        (30.0, 1.0),
        (60.0, 1.0 / 3.0),
    ] {
        let c = Case {
            gravity: [0.0, 0.0, -9.81],
            payload_kg: grams * 1e-3,
            ..case(
                &format!("horizontal, sideways + up, {grams} g, GJ = {gj:.2} EI"),
                vec![
                    sec(
                        0.1528,
                        0.0231,
                        gj * 0.0231,
                        0.5,
                        (0.0, 0.0),
                        three(1.3e-6, [150.0, 0.0, 0.0], 0.0),
                    ),
                    sec(
                        0.1528,
                        0.0184,
                        gj * 0.0184,
                        0.5,
                        (0.0, 0.0),
                        three(1.4e-6, [0.0, 0.0, 120.0], PI / 2.0),
                    ),
                ],
                base_with_tangent([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            )
        };
        check(&c);
    }
}

#[test]
fn hanging_with_payload_plates_and_a_tip_force() {
    let mut rng = Rng::new(9);
    for i in 0..4 {
        let c = Case {
            gravity: [0.0, 0.0, -9.81],
            payload_kg: 0.06,
            offset_m: 0.011,
            tip_force_n: [0.05 * rng.sym(), 0.05 * rng.sym(), 0.0],
            ..case(
                &format!("hanging, plates, 60 g, tip force, case {i}"),
                vec![
                    sec(
                        0.1528,
                        0.0231,
                        0.0154,
                        0.6,
                        (0.011, 0.010),
                        three(1.23e-6, [200.0 * rng.unit(), 0.0, 200.0 * rng.unit()], 0.3),
                    ),
                    sec(
                        0.1528,
                        0.0184,
                        0.0123,
                        0.6,
                        (0.011, 0.010),
                        three(1.44e-6, [0.0, 200.0 * rng.unit(), 200.0 * rng.unit()], 1.1),
                    ),
                ],
                base_with_tangent([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]),
            )
        };
        check(&c);
    }
}

#[test]
fn the_paper_robot_horizontal_and_hanging() {
    let mut worst = 0.0f64;
    for base in [0.0, -90.0] {
        for p in [
            [200.0, 200.0],
            [-200.0, 200.0],
            [100.0, 0.0],
            [-200.0, -200.0],
            [0.0, 0.0],
        ] {
            for grams in [0.0, 30.0] {
                let c = paper(base, p, grams * 1e-3, 1.0);
                worst = worst.max(check(&c).0 / c.length_m());
            }
        }
    }
    println!("paper robot: worst tip {worst:.2e} L");
}

#[test]
fn the_horizontal_arm_at_60_g_and_200_kpa_tips_sideways_at_soft_torsion() {
    let (_, _, stable, exact) = check(&paper(0.0, [200.0, 200.0], 0.06, 1.0 / 1.5));
    assert!(!exact && !stable);
    let (_, _, stable, exact) = check(&paper(0.0, [200.0, 200.0], 0.06, 1.0));
    assert!(exact && stable);
    // The reference's verdicts over a grid of arms are the solver's.
    for p in [[200.0, 0.0], [-200.0, -200.0], [200.0, -200.0]] {
        for grams in [0.0, 60.0] {
            for ratio in [1.0 / 3.0, 1.0] {
                let (_, _, stable, exact) = check(&paper(0.0, p, grams * 1e-3, ratio));
                assert_eq!(stable, exact, "{p:?} {grams} g {ratio}");
            }
        }
    }
}

#[test]
fn a_planar_arm_in_a_tilted_plane_matches_the_planar_reference() {
    // The planar reference in the plane z = 0, and the same arm in a plane tilted by a
    // random rotation (gravity rotated with it): the core's tip, rotated back, against it.
    let mut rng = Rng::new(3);
    for (base, p, grams) in [
        (0.0f64, [200.0f64, 200.0], 30.0f64),
        (-90.0, [-200.0, 200.0], 60.0),
        (30.0, [100.0, -150.0], 0.0),
    ] {
        let chambers = [[1.23e-6, -1.36e-6], [1.44e-6, -1.51e-6]];
        let ei = [0.0231, 0.0184];
        let planar = kirchhoff::Rod::new(
            (0..2)
                .map(|k| {
                    let s = if p[k] >= 0.0 {
                        chambers[k][0]
                    } else {
                        chambers[k][1]
                    };
                    kirchhoff::Section::new(0.1528, ei[k])
                        .with_density(0.5)
                        .with_torque(s * p[k].abs() * 1e3)
                        .with_plate(0.011, 0.010)
                })
                .collect(),
            f64::to_radians(base),
        )
        .with_payload(grams * 1e-3)
        .with_base_offset(0.011);
        let exact = planar.solve().unwrap();
        let c = paper(base, p, grams * 1e-3, 1.0 / 1.5);
        let q = random_quat(&mut rng);
        let big = quat_to_matrix(&q);
        let big = Matrix3::from_fn(|i, j| big[i][j]);
        let r0 = quat_to_matrix(&c.base);
        let r0 = big * Matrix3::from_fn(|i, j| r0[i][j]);
        let mut r0a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r0a[i][j] = r0[(i, j)];
            }
        }
        let g = big * Vector3::new(0.0, -9.81, 0.0);
        let tilted = Case {
            base: ancf_suite::spatial::quat_from_matrix(&r0a),
            gravity: [g.x, g.y, g.z],
            ..c.clone()
        };
        let (mut solver, pr) = tilted.core();
        let sol = solver.solve(&pr).unwrap();
        let back = big.transpose() * sol.tip.position_m;
        let e = (back.x - exact.tip.x_m)
            .hypot(back.y - exact.tip.y_m)
            .hypot(back.z);
        println!("planar {base}° {p:?} kPa {grams} g in a tilted plane: tip {e:.2e} m");
        assert!(e <= 1e-3 * c.length_m(), "{e}");
    }
}

#[test]
fn warm_solves_agree_with_cold_ones() {
    let c = paper(0.0, [200.0, 200.0], 0.03, 1.0 / 1.5);
    let (mut solver, _) = c.core();
    let mut warm_iters = 0;
    for step in 0..=20 {
        let p = 10.0 * step as f64;
        let pr = [p, 0.0, 200.0 - p, 0.0];
        let warm = solver.solve(&pr).unwrap();
        let cold = c.core().0.solve_cold(&pr).unwrap();
        let d = (warm.tip.position_m - cold.tip.position_m).norm();
        assert!(d < 1e-10, "{p}: {d}");
        if step > 0 {
            warm_iters = warm_iters.max(warm.iterations);
        }
    }
    // Newton and chord steps together: a warm solve never needs the load path.
    println!("warm path, 10 kPa steps: at most {warm_iters} Newton/chord steps");
    assert!(warm_iters <= 8);
}

#[test]
fn warm_solves_with_the_kept_tangent_agree_with_cold_ones() {
    // Without the tangent at each new point, the equilibrium is the same; only the stability
    // report is the kept tangent's (and says so).
    let c = paper(-90.0, [150.0, 0.0], 0.03, 1.0 / 1.5);
    let (mut solver, _) = c.core();
    solver.set_check_stability(false);
    for step in 0..=10 {
        let p = 15.0 * step as f64;
        let pr = [p, 0.0, 150.0 - p, 0.0];
        let warm = solver.solve(&pr).unwrap();
        let cold = c.core().0.solve_cold(&pr).unwrap();
        let d = (warm.tip.position_m - cold.tip.position_m).norm();
        assert!(d < 1e-10, "{p}: {d}");
        assert!(warm.residual_n_m < 1e-9, "{}", warm.residual_n_m);
        assert!(!warm.stability_at_solution && cold.stability_at_solution);
        assert_eq!(warm.stable, cold.stable);
    }
}
