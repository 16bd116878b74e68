//! The core's pointing inverse (`ancf_core::SpatialInverse::solve_pointing`: tip position and
//! tip tangent) against the exact spatial Kirchhoff rod (`ancf_suite::spatial`, shooting to
//! machine precision): a three-section arm with three chambers per section (the paper's
//! sections with its third repeated, GJ = EI/1.5, plates, 0.5 kg/m, 30 g payload), hanging,
//! at poses taken from the exact rod's own tips at known pressures and along a pointing
//! circle. The exact rod at the pressures the inverse finds must put its tip on the target
//! to the core's discretisation error, ≤ 10⁻³ of the length, and its tangent on the
//! direction within 10⁻³ rad.
//!
//! `cargo test --release --test spatial_pointing_reference -- --nocapture` for the numbers.

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialInverse, SpatialRobot, SpatialSection};
use ancf_suite::spatial::{Rod, Section};
use std::f64::consts::PI;

const SECTIONS: [(f64, f64); 3] = [(0.0231, 1.3e-6), (0.0184, 1.45e-6), (0.0184, 1.45e-6)];
const LENGTH_M: f64 = 0.1528;
const PLATE: (f64, f64) = (0.011, 0.010);
const BASE_OFFSET_M: f64 = 0.011;
const PAYLOAD_KG: f64 = 0.03;
const HANGING: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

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

/// The exact rod's tip position and tangent at these pressures (kPa, chambers at 0°, 120°,
/// 240° per section, as `with_even_chambers`).
fn exact_pose(p: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let sections = SECTIONS
        .iter()
        .enumerate()
        .map(|(i, &(ei, s))| {
            (0..3).fold(
                Section::new(LENGTH_M, ei, ei / 1.5)
                    .with_density(0.5)
                    .with_plate(PLATE.0, PLATE.1),
                |sec, j| sec.with_chamber(2.0 * PI * j as f64 / 3.0, 1000.0 * p[3 * i + j] * s),
            )
        })
        .collect();
    let shape = Rod::new(sections, HANGING)
        .with_gravity([0.0, 0.0, -9.81])
        .with_payload(PAYLOAD_KG)
        .with_base_offset(BASE_OFFSET_M)
        .solve()
        .expect("exact rod");
    let (t, d) = (shape.tip.position_m, shape.tip.tangent());
    (
        Vector3::new(t[0], t[1], t[2]),
        Vector3::new(d[0], d[1], d[2]),
    )
}

fn length() -> f64 {
    BASE_OFFSET_M + 3.0 * (LENGTH_M + PLATE.0)
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[test]
fn chamber_angles_match_the_core() {
    for s in core().sections() {
        for j in 0..3 {
            assert!((s.chamber[j].angle_rad - 2.0 * PI * j as f64 / 3.0).abs() < 1e-15);
        }
    }
}

#[test]
fn exact_rod_reaches_the_poses_at_the_inverse_pressures() {
    let l = length();
    let (mut worst_tip, mut worst_dir) = (0.0f64, 0.0f64);
    let known = [
        [80.0, 0.0, 20.0, 0.0, 60.0, 0.0, 0.0, 0.0, 50.0],
        [0.0, 120.0, 0.0, 40.0, 0.0, 90.0, 30.0, 0.0, 0.0],
        [150.0, 30.0, 0.0, 0.0, 0.0, 110.0, 0.0, 70.0, 20.0],
        [20.0, 0.0, 100.0, 60.0, 60.0, 0.0, 0.0, 0.0, 0.0],
    ];
    for p0 in known {
        let (target, dir) = exact_pose(&p0);
        let mut inv = SpatialInverse::new(core(), &[200.0; 9]).unwrap();
        let sol = inv.solve_pointing(target, dir).expect("inverse");
        let (r, d) = exact_pose(sol.pressures_kpa());
        let (e, a) = ((r - target).norm(), angle(&d, &dir));
        println!(
            "pose from {p0:?}: inverse {:.3?}, exact tip off by {e:.2e} m ({:.1e} L), tangent by {a:.2e} rad",
            sol.pressures_kpa(),
            e / l
        );
        worst_tip = worst_tip.max(e);
        worst_dir = worst_dir.max(a);
        assert!(e <= 1e-3 * l && a <= 1e-3, "{e} m, {a} rad");
    }
    // A pointing circle tracked warm (3 cm radius, 8 mm above the straight tip, the tangent
    // tilted 15° outwards).
    let (straight, _) = exact_pose(&[0.0; 9]);
    let mut inv = SpatialInverse::new(core(), &[200.0; 9]).unwrap();
    let tilt = 15f64.to_radians();
    for k in 0..12 {
        let a = 0.5 + 2.0 * PI * k as f64 / 12.0;
        let radial = Vector3::new(a.cos(), a.sin(), 0.0);
        let target = straight + Vector3::new(0.0, 0.0, 0.008) + radial * 0.03;
        let dir = radial * tilt.sin() - Vector3::z() * tilt.cos();
        let sol = inv.solve_pointing(target, dir).expect("inverse");
        let (r, d) = exact_pose(sol.pressures_kpa());
        let (e, an) = ((r - target).norm(), angle(&d, &dir));
        worst_tip = worst_tip.max(e);
        worst_dir = worst_dir.max(an);
        assert!(e <= 1e-3 * l && an <= 1e-3, "circle {k}: {e} m, {an} rad");
    }
    println!(
        "worst exact-rod error at the pointing inverse's pressures: tip {worst_tip:.2e} m ({:.1e} L), tangent {worst_dir:.2e} rad",
        worst_tip / l
    );
}
