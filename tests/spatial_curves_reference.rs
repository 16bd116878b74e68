//! The core's spatial solver with chamber torque curves and pressure-dependent EI against
//! the exact Kirchhoff rod (`ancf_suite::spatial`, shooting): the rod gets each section's
//! torques `1000·p·(S + Q·p + C·p²)` and stiffness `EI₀ + k·Σp` (GJ by the same factor)
//! computed here from the formulas, so both the core's curve/EI(P) and its equilibrium with
//! gravity, plates and payload are checked. Paper-sized arm, hanging and horizontal.
//! Required: tip error ≤ 10⁻³ of the length (the target).
//!
//! `cargo test --release --test spatial_curves_reference -- --nocapture` for the numbers.

use ancf_core::nalgebra::{Matrix3, Vector3};
use ancf_core::{SpatialRobot, SpatialSection, SpatialSolver};
use ancf_suite::spatial::{quat_to_matrix, Quat, Rod, Section};
use std::f64::consts::PI;

/// Per chamber `(S, Q, C)`, each rising on [0, 200] kPa.
const CURVES: [(f64, f64, f64); 3] = [
    (1.23e-6, -1.5e-9, -1.0e-12),
    (1.3e-6, 2.0e-9, 0.0),
    (1.36e-6, -2.0e-9, 1.0e-11),
];
/// Stiffening, N·m²/kPa.
const K_EI: f64 = 5e-5;
const SECTIONS: [(f64, usize); 2] = [(0.0231, 0), (0.0184, 1)];
const LEN: f64 = 0.1528;
const PLATE: (f64, f64) = (0.011, 0.010);
const PAYLOAD_KG: f64 = 0.03;

fn angle(j: usize) -> f64 {
    2.0 * PI * j as f64 / 3.0
}

fn core(base: Quat, k_ei: f64) -> SpatialSolver<f64> {
    let sections = SECTIONS.map(|(ei, shift)| {
        let mut s = SpatialSection::new(LEN, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(PLATE.0, PLATE.1)
            .with_ei_per_kpa_n_m2(k_ei);
        for j in 0..3 {
            let (a, b, c) = CURVES[(j + shift) % 3];
            s = s.with_chamber_curve(angle(j), a, b, c);
        }
        s
    });
    let robot = SpatialRobot::new(&sections, base)
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(PAYLOAD_KG))
        .unwrap();
    SpatialSolver::new(robot)
}

fn exact(base: Quat, k_ei: f64, p: &[f64; 6]) -> Rod {
    let sections = SECTIONS
        .iter()
        .enumerate()
        .map(|(i, &(ei, shift))| {
            let pi = &p[3 * i..3 * i + 3];
            let ei_p = ei + k_ei * pi.iter().sum::<f64>();
            let mut s = Section::new(LEN, ei_p, ei / 1.5 * ei_p / ei)
                .with_density(0.5)
                .with_plate(PLATE.0, PLATE.1);
            for j in 0..3 {
                let (a, b, c) = CURVES[(j + shift) % 3];
                s = s.with_chamber(
                    angle(j),
                    1000.0 * pi[j] * (a + b * pi[j] + c * pi[j] * pi[j]),
                );
            }
            s
        })
        .collect();
    Rod::new(sections, base)
        .with_gravity([0.0, 0.0, -9.81])
        .with_payload(PAYLOAD_KG)
        .with_base_offset(0.011)
}

#[test]
fn curves_and_ei_of_p_match_the_exact_rod() {
    let h = 0.5f64.sqrt();
    let length = 0.011 + 2.0 * (LEN + PLATE.0);
    let pressures = [
        [200.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [150.0, 0.0, 50.0, 0.0, 100.0, 100.0],
        [0.0, 180.0, 60.0, 120.0, 0.0, 30.0],
        [80.0, 80.0, 80.0, 200.0, 10.0, 0.0],
    ];
    let mut worst = (0.0f64, 0.0f64);
    for (name, base) in [
        ("hanging", [0.0, 1.0, 0.0, 0.0]),
        ("horizontal", [h, 0.0, h, 0.0]),
    ] {
        for k_ei in [0.0, K_EI] {
            let mut solver = core(base, k_ei);
            for p in &pressures {
                let shape = exact(base, k_ei, p).solve().expect("exact rod");
                let sol = solver.solve(p).expect("core");
                let t = shape.tip.position_m;
                let e = (sol.tip.position_m - Vector3::new(t[0], t[1], t[2])).norm();
                let r = quat_to_matrix(&shape.tip.orientation);
                let er = (sol.tip.rotation - Matrix3::from_fn(|i, j| r[i][j]))
                    .abs()
                    .max();
                println!("{name} k = {k_ei:e} {p:?} kPa: tip {e:.2e} m, frame {er:.1e}");
                assert!(e <= 1e-3 * length, "{name} {k_ei} {p:?}: {e}");
                worst = (worst.0.max(e), worst.1.max(er));
            }
        }
    }
    println!(
        "curves and EI(P) against the exact rod: worst tip {:.2e} m ({:.1e} L), frame {:.1e}",
        worst.0,
        worst.0 / length,
        worst.1
    );
}
