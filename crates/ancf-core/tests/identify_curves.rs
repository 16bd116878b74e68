//! `identify chambers --degree 2|3`: a known chamber curve `M = 1000·p·(S + Q·p + C·p²)`
//! comes back from noise-free synthetic bending tests, with either torque method (the exact
//! arc `M = EI θ / L`, or the forward model's own bend); degree 1 is today's fit; bad
//! degrees and curves that do not grow are clear errors.
//!
//! Run with `cargo test --release -p ancf-core --test identify_curves`.

use ancf_core::identify::{
    fit_chambers, fit_chambers_curve, fit_chambers_model_curve, BendingTest, IdentifyError,
};
use ancf_core::{Base, Load, Robot, Section, Solver};

const EI: f64 = 0.0231;
const L: f64 = 0.1528;
/// `[S, Q, C]` per chamber: a softening chamber 1 and a stiffening chamber 2.
const CURVES: [[f64; 3]; 2] = [[1.23e-6, -1.5e-9, -1.0e-12], [-1.36e-6, -2.0e-9, 1.0e-11]];

fn torque(k: &[f64; 3], p: f64) -> f64 {
    1000.0 * p * (k[0] + k[1] * p + k[2] * p * p)
}

fn arc_tests(curves: &[[f64; 3]; 2]) -> Vec<BendingTest> {
    let mut t = Vec::new();
    for (j, k) in curves.iter().enumerate() {
        for p in [20.0, 50.0, 80.0, 110.0, 140.0, 170.0, 200.0] {
            t.push(BendingTest {
                chamber: j as u32 + 1,
                pressure_kpa: p,
                angle_deg: (torque(k, p) * L / EI).to_degrees(),
            });
        }
    }
    t
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn a_known_cubic_comes_back_exactly_from_arc_torques() {
    let fits = fit_chambers_curve(EI, L, &arc_tests(&CURVES), 3).unwrap();
    assert_eq!(fits.degree(), 3);
    for (f, k) in fits.fits().iter().zip(&CURVES) {
        assert!(
            close(f.coefficient_m3, k[0], 1e-9),
            "{} vs {}",
            f.coefficient_m3,
            k[0]
        );
        assert!(
            close(f.quadratic_m3_per_kpa, k[1], 1e-7),
            "{} vs {}",
            f.quadratic_m3_per_kpa,
            k[1]
        );
        assert!(
            close(f.cubic_m3_per_kpa2, k[2], 1e-6),
            "{} vs {}",
            f.cubic_m3_per_kpa2,
            k[2]
        );
        assert!(f.rms_residual_deg < 1e-9 && f.max_residual_deg < 1e-9);
        assert!(f.r_squared > 1.0 - 1e-15);
        assert!(f.std_error_m3 < 1e-9 * f.coefficient_m3.abs());
        let (lo, hi) = f.ci95_m3();
        assert!(lo <= f.coefficient_m3 && f.coefficient_m3 <= hi);
    }
}

#[test]
fn a_quadratic_comes_back_at_degree_2_and_degree_1_is_todays_fit() {
    let quad = [[1.23e-6, -1.5e-9, 0.0], [-1.36e-6, -2.0e-9, 0.0]];
    let tests = arc_tests(&quad);
    let fits = fit_chambers_curve(EI, L, &tests, 2).unwrap();
    for (f, k) in fits.fits().iter().zip(&quad) {
        assert!(close(f.coefficient_m3, k[0], 1e-10) && close(f.quadratic_m3_per_kpa, k[1], 1e-8));
        assert_eq!(f.cubic_m3_per_kpa2, 0.0);
    }
    // Degree 1 through the new entry point is the old function, bit for bit.
    assert_eq!(
        fit_chambers_curve(EI, L, &tests, 1).unwrap(),
        fit_chambers(EI, L, &tests).unwrap()
    );
    // A linear fit of curved data has large residuals the curve does not.
    let lin = fit_chambers(EI, L, &tests).unwrap();
    assert!(lin.fits()[0].rms_residual_deg > 1.0);
}

/// Angles from the forward model (a weightless section of 4 elements bent by the curve's
/// torques): `--torque-from model` gives the curve back exactly.
#[test]
fn a_known_cubic_comes_back_from_the_forward_model() {
    let sec = Section::new(L, 4, EI, 0.0, [1.0, -1.0], 1.0);
    let robot = Robot::new(
        &[sec],
        Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        },
        0.0,
    )
    .unwrap();
    let solver = Solver::<f64, 9>::new(&robot).unwrap();
    let mut tests = arc_tests(&CURVES);
    for t in tests.iter_mut() {
        let m = torque(&CURVES[t.chamber as usize - 1], t.pressure_kpa);
        let sol = solver.solve(&Load::from_torques(&[m]).unwrap()).unwrap();
        t.angle_deg = sol.tip().angle_rad.to_degrees();
    }
    let mut scratch = tests.clone();
    let fits = fit_chambers_model_curve::<9>(EI, L, 4, None, &tests, &mut scratch, 3).unwrap();
    for (f, k) in fits.fits().iter().zip(&CURVES) {
        assert!(
            close(f.coefficient_m3, k[0], 1e-8),
            "{} vs {}",
            f.coefficient_m3,
            k[0]
        );
        assert!(close(f.quadratic_m3_per_kpa, k[1], 1e-6));
        assert!(close(f.cubic_m3_per_kpa2, k[2], 1e-5));
    }
    // The arc method on the same data is off by the model's discretisation (≈1e-4).
    let arc = fit_chambers_curve(EI, L, &tests, 3).unwrap();
    assert!(!close(arc.fits()[0].coefficient_m3, CURVES[0][0], 1e-8));
}

#[test]
fn bad_degrees_and_falling_curves_are_errors() {
    let tests = arc_tests(&CURVES);
    for d in [0, 4] {
        assert!(matches!(
            fit_chambers_curve(EI, L, &tests, d),
            Err(IdentifyError::InvalidParameter {
                field: "degree",
                ..
            })
        ));
    }
    // Three tests per chamber cannot fit a cubic with a residual.
    let few: Vec<BendingTest> = tests
        .iter()
        .filter(|t| t.pressure_kpa <= 80.0)
        .copied()
        .collect();
    assert!(matches!(
        fit_chambers_curve(EI, L, &few, 3),
        Err(IdentifyError::TooFewPoints { needed: 4, .. })
    ));
    // A chamber whose torque peaks inside the range tested.
    let peak = [[1.23e-6, -6e-9, 0.0], [-1.36e-6, -2.0e-9, 0.0]];
    let e = fit_chambers_curve(EI, L, &arc_tests(&peak), 2).unwrap_err();
    assert!(e.to_string().contains("degree"), "{e}");
}
