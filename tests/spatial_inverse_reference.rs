//! The core's spatial inverse (`ancf_core::SpatialInverse`) against the exact spatial
//! Kirchhoff rod (`ancf_suite::spatial`, shooting to machine precision): the paper arm with
//! three chambers per section (GJ = EI/1.5, plates, 0.5 kg/m, 30 g payload), hanging, at
//! targets taken from the exact rod's own tips at known pressures and along a circle. The
//! exact rod at the pressures the inverse finds must put its tip on the target to the core's
//! discretisation error: ≤ 10⁻³ of the length.
//!
//! `cargo test --release --test spatial_inverse_reference -- --nocapture` for the numbers.

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialInverse, SpatialRobot, SpatialSection};
use ancf_suite::spatial::{Rod, Section};
use std::f64::consts::PI;

const SECTIONS: [(f64, f64); 2] = [(0.0231, 1.3e-6), (0.0184, 1.45e-6)];
const LENGTH_M: f64 = 0.1528;
const PLATE: (f64, f64) = (0.011, 0.010);
const BASE_OFFSET_M: f64 = 0.011;
const PAYLOAD_KG: f64 = 0.03;
const HANGING: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

fn angle(j: usize) -> f64 {
    2.0 * PI * j as f64 / 3.0
}

fn core() -> SpatialRobot<f64> {
    let sections = SECTIONS.map(|(ei, s)| {
        SpatialSection::new(LENGTH_M, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(PLATE.0, PLATE.1)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&sections, HANGING)
        .and_then(|r| r.with_base_offset(BASE_OFFSET_M))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(PAYLOAD_KG))
        .expect("valid arm")
}

/// The exact rod's tip at these pressures (kPa, chambers at 0°, 120°, 240° per section, as
/// `with_even_chambers`).
fn exact_tip(p: &[f64]) -> Vector3<f64> {
    let sections = SECTIONS
        .iter()
        .enumerate()
        .map(|(i, &(ei, s))| {
            (0..3).fold(
                Section::new(LENGTH_M, ei, ei / 1.5)
                    .with_density(0.5)
                    .with_plate(PLATE.0, PLATE.1),
                |sec, j| sec.with_chamber(angle(j), 1000.0 * p[3 * i + j] * s),
            )
        })
        .collect();
    let shape = Rod::new(sections, HANGING)
        .with_gravity([0.0, 0.0, -9.81])
        .with_payload(PAYLOAD_KG)
        .with_base_offset(BASE_OFFSET_M)
        .solve()
        .expect("exact rod");
    let t = shape.tip.position_m;
    Vector3::new(t[0], t[1], t[2])
}

fn length() -> f64 {
    BASE_OFFSET_M + 2.0 * (LENGTH_M + PLATE.0)
}

#[test]
fn chamber_angles_match_the_core() {
    let robot = core();
    for (i, s) in robot.sections().iter().enumerate() {
        for j in 0..3 {
            assert!((s.chamber[j].angle_rad - angle(j)).abs() < 1e-15, "{i} {j}");
        }
    }
}

#[test]
fn exact_rod_reaches_the_targets_at_the_inverse_pressures() {
    let l = length();
    let mut worst = 0.0f64;
    // Targets: the exact rod's tips at known pressures (reachable by the exact model).
    let known = [
        [80.0, 0.0, 20.0, 0.0, 60.0, 0.0],
        [0.0, 120.0, 0.0, 40.0, 0.0, 90.0],
        [150.0, 30.0, 0.0, 0.0, 0.0, 110.0],
        [20.0, 0.0, 100.0, 60.0, 60.0, 0.0],
    ];
    for p0 in known {
        let target = exact_tip(&p0);
        let mut inv = SpatialInverse::new(core(), &[200.0; 6]).unwrap();
        let sol = inv.solve(target).expect("inverse");
        let e = (exact_tip(sol.pressures_kpa()) - target).norm();
        println!(
            "target from {p0:?}: inverse {:.3?}, exact tip off by {e:.2e} m ({:.1e} L)",
            sol.pressures_kpa(),
            e / l
        );
        worst = worst.max(e);
        assert!(e <= 1e-3 * l, "{e}");
    }
    // A circle tracked warm (4 cm radius, 8 mm above the straight tip).
    let straight = exact_tip(&[0.0; 6]);
    let mut inv = SpatialInverse::new(core(), &[200.0; 6]).unwrap();
    for k in 0..12 {
        let a = 0.5 + 2.0 * PI * k as f64 / 12.0;
        let target = straight + Vector3::new(0.04 * a.cos(), 0.04 * a.sin(), 0.008);
        let sol = inv.solve(target).expect("inverse");
        let e = (exact_tip(sol.pressures_kpa()) - target).norm();
        worst = worst.max(e);
        assert!(e <= 1e-3 * l, "circle {k}: {e}");
    }
    println!(
        "worst exact-rod tip error at the inverse's pressures: {worst:.2e} m ({:.1e} L)",
        worst / l
    );
}
