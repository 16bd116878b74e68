//! The two-section paper robot with rigid end plates (11 mm base plate, 11 mm / 10 g plates
//! between the sections and at the tip, 0.6 kg/m) against the exact Kirchhoff rod with the
//! same plates (`ancf_suite::kirchhoff`, ~1e-13 m): hanging and horizontal, 0/30/60 g,
//! ±200 kPa. The solver must converge to it: 16 elements per section closer than 8, both
//! within the formulation's discretisation error.
//!
//! Run with `cargo test --release --test plates_kirchhoff -- --nocapture` for the table.

use ancf_core::{Base, Load, Robot, Section, Solver};
use ancf_suite::kirchhoff::{self, Rod};

const PLATE_M: f64 = 0.011;
const PLATE_KG: f64 = 0.010;

fn robot(base_rad: f64, elements: usize) -> Robot<f64> {
    let paper = Robot::<f64>::paper();
    let s: Vec<Section<f64>> = paper
        .sections()
        .iter()
        .map(|s| {
            let mut s = s.with_elements(elements).with_plate(PLATE_M, PLATE_KG);
            s.linear_density_kg_m = 0.6;
            s
        })
        .collect();
    let base = Base {
        angle_rad: base_rad,
        offset_m: PLATE_M,
    };
    Robot::new(&s, base, 9.81).unwrap()
}

fn tip_error(base_rad: f64, p_kpa: [f64; 2], payload_kg: f64, elements: usize) -> f64 {
    let r = robot(base_rad, elements);
    let load = r
        .load_from_pressures_pa(&[p_kpa[0] * 1e3, p_kpa[1] * 1e3])
        .unwrap()
        .with_payload_kg(payload_kg);
    let exact = exact_tip(&r, &load, base_rad);
    let sol = Solver::<f64, 65>::new(&r).unwrap().solve(&load).unwrap();
    let t = sol.tip();
    (t.x_m - exact.0).hypot(t.y_m - exact.1)
}

fn exact_tip(r: &Robot<f64>, load: &Load<f64>, base_rad: f64) -> (f64, f64) {
    let sections = r
        .sections()
        .iter()
        .zip(load.torques_n_m())
        .map(|(s, m)| {
            kirchhoff::Section::new(s.length_m, s.ei_n_m2)
                .with_density(s.linear_density_kg_m)
                .with_torque(*m)
                .with_plate(s.plate_length_m, s.plate_mass_kg)
        })
        .collect();
    let shape = Rod::new(sections, base_rad)
        .with_base_offset(PLATE_M)
        .with_gravity(9.81)
        .with_payload(load.payload_kg)
        .solve()
        .unwrap();
    (shape.tip.x_m, shape.tip.y_m)
}

#[test]
fn plated_robot_converges_to_the_exact_rod() {
    let (mut worst8, mut worst16) = (0.0f64, 0.0f64);
    let mut cases = 0;
    for base_deg in [-90.0f64, 0.0] {
        for grams in [0.0, 30.0, 60.0] {
            for p in [
                [200.0, 200.0],
                [200.0, -200.0],
                [-200.0, 0.0],
                [0.0, 0.0],
                [100.0, 100.0],
            ] {
                let b = base_deg.to_radians();
                let e8 = tip_error(b, p, grams * 1e-3, 8);
                let e16 = tip_error(b, p, grams * 1e-3, 16);
                println!(
                    "{base_deg:>4}°, {grams:>2} g, {p:?} kPa: 8 el {e8:.2e} m, 16 el {e16:.2e} m"
                );
                assert!(e16 < e8 || e16 < 1e-6, "no convergence: {e8:e} → {e16:e}");
                worst8 = worst8.max(e8);
                worst16 = worst16.max(e16);
                cases += 1;
            }
        }
    }
    println!("{cases} cases: worst 8 el {worst8:.2e} m, 16 el {worst16:.2e} m");
    // The paper formulation's error on the robot group without plates is of these orders
    // (README accuracy table); the plates are rigid, so they must add nothing to it.
    assert!(worst8 < 1e-4, "8 elements: {worst8:e}");
    assert!(worst16 < 4e-5, "16 elements: {worst16:e}");
}

/// The plates matter far more than the discretisation: at (100, 100) kPa, 30 g, hanging, the
/// exact tip moves by more than 10 mm when the plates are added, and the model follows it.
#[test]
fn plates_move_the_tip_far_more_than_the_discretisation_error() {
    let b = -std::f64::consts::FRAC_PI_2;
    let plated = robot(b, 16);
    let load = plated
        .load_from_pressures_pa(&[100e3, 100e3])
        .unwrap()
        .with_payload_kg(0.03);
    let with = exact_tip(&plated, &load, b);
    let bare: Vec<Section<f64>> = plated
        .sections()
        .iter()
        .map(|s| s.with_plate(0.0, 0.0))
        .collect();
    let bare = Robot::new(&bare, plated.base(), 9.81).unwrap();
    let without = Solver::<f64, 65>::new(&bare)
        .unwrap()
        .solve(&load)
        .unwrap()
        .tip();
    let moved = (with.0 - without.x_m).hypot(with.1 - without.y_m);
    assert!(moved > 0.01, "plates moved the tip by only {moved} m");
    assert!(tip_error(b, [100.0, 100.0], 0.03, 16) < 0.01 * moved);
}
