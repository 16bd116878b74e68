//! Parameter identification (paper §IV, `ancf_core::identify`): known parameters are
//! recovered from data synthesised with the forward model, noisy data give a confidence
//! figure that covers the truth, and each kind of bad data is a clear, typed error.

use ancf_core::identify::{
    fit_chambers, fit_chambers_model, BendingTest, Cantilever, IdentifyError, LoadingTest,
    SUSPECT_PA_ABOVE_KPA,
};
use ancf_core::{Base, Robot, Section, Solver, DEFAULT_NODE_CAPACITY as N};

/// The paper's section 2 rig with the built-in density.
fn rig() -> Cantilever {
    Cantilever::new(0.1528, 0.5)
}

/// A small reproducible normal generator (SplitMix64 + Box–Muller), so the noisy tests do not
/// depend on a random-number crate.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn synthesise(rig: &Cantilever, ei: f64, masses: &[f64]) -> Vec<LoadingTest> {
    masses
        .iter()
        .map(|&m| LoadingTest {
            tip_mass_kg: m,
            deflection_m: rig.deflection_m::<N>(ei, m).unwrap(),
        })
        .collect()
}

#[test]
fn one_test_recovers_ei() {
    let mut worst = 0.0f64;
    for rig in [
        rig(),
        rig().with_elements(8),
        rig().with_ea_n(5e3),
        Cantilever::new(0.25, 0.2),
    ] {
        for ei in [0.005, 0.0184, 0.0231, 0.1] {
            for m in [0.0, 0.03, 0.05] {
                let t = synthesise(&rig, ei, &[m]);
                let fit = rig.fit_ei::<N>(&t).unwrap();
                let rel = (fit.ei_n_m2 / ei - 1.0).abs();
                worst = worst.max(rel);
                assert!(rel < 1e-6, "{rig:?} EI {ei} m {m}: {fit:?}");
                assert!(fit.rms_residual_m < 1e-12, "{fit:?}");
                assert!(fit.std_error_n_m2.is_none());
            }
        }
    }
    println!("one test: worst relative EI error {worst:.2e}");
}

#[test]
fn several_tests_recover_ei_by_least_squares() {
    let ei = 0.0184;
    let t = synthesise(&rig(), ei, &[0.0, 0.01, 0.02, 0.03, 0.05]);
    let fit = rig().fit_ei::<N>(&t).unwrap();
    let rel = (fit.ei_n_m2 / ei - 1.0).abs();
    println!(
        "five tests: relative EI error {rel:.2e}, {} solves",
        fit.solves
    );
    assert!(rel < 1e-6, "{fit:?}");
    assert!(fit.max_residual_m < 1e-9, "{fit:?}");
    let se = fit.std_error_n_m2.unwrap();
    assert!(se < 1e-8 * ei, "{fit:?}");
}

/// The paper's tests (model page, *The paper robot*): section 2 under 50 g gives about its EI with the
/// built-in 0.5 kg/m; section 1 under 30 g does not (its density would have to be 1.26 kg/m).
#[test]
fn paper_tests_with_the_built_in_density() {
    let s2 = rig()
        .fit_ei::<N>(&[LoadingTest {
            tip_mass_kg: 0.05,
            deflection_m: -0.0447,
        }])
        .unwrap();
    let s1 = rig()
        .fit_ei::<N>(&[LoadingTest {
            tip_mass_kg: 0.03,
            deflection_m: -0.0474,
        }])
        .unwrap();
    println!(
        "paper data, 0.5 kg/m: section 1 EI = {:.5} (paper 0.0231), section 2 EI = {:.5} (paper 0.0184); 1 mm moves them by {:.2e} and {:.2e}",
        s1.ei_n_m2,
        s2.ei_n_m2,
        s1.ei_per_deflection_n_m2_per_m * 1e-3,
        s2.ei_per_deflection_n_m2_per_m * 1e-3
    );
    assert!((s2.ei_n_m2 / 0.0184 - 1.0).abs() < 0.03, "{s2:?}");
    assert!(s1.ei_n_m2 < 0.8 * 0.0231, "{s1:?}");
}

/// With 1 mm of measurement noise on six tests, the 95 % interval from the least-squares
/// Jacobian covers the true EI about 95 % of the time.
#[test]
fn noisy_deflections_give_a_covering_interval() {
    let ei = 0.0184;
    let masses = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05];
    let exact = synthesise(&rig(), ei, &masses);
    let mut rng = Normal(42);
    let (trials, mut covered) = (40, 0);
    let (mut err, mut se_sum) = (0.0, 0.0);
    for _ in 0..trials {
        let noisy: Vec<LoadingTest> = exact
            .iter()
            .map(|t| LoadingTest {
                deflection_m: t.deflection_m + 1e-3 * rng.sample(),
                ..*t
            })
            .collect();
        let fit = rig().fit_ei::<N>(&noisy).unwrap();
        let (lo, hi) = fit.ci95_n_m2().unwrap();
        if lo <= ei && ei <= hi {
            covered += 1;
        }
        err += (fit.ei_n_m2 / ei - 1.0).abs();
        se_sum += fit.std_error_n_m2.unwrap() / ei;
    }
    println!(
        "1 mm noise, 6 tests: mean |error| {:.2} %, mean standard error {:.2} %, 95 % interval covered the truth {covered}/{trials}",
        100.0 * err / trials as f64,
        100.0 * se_sum / trials as f64
    );
    assert!(covered >= 34, "{covered}/{trials}");
}

/// One test has no residual; its confidence figure is the sensitivity: 1 mm of error moves EI
/// by `ei_per_deflection · 1 mm`, to first order.
#[test]
fn one_noisy_test_moves_ei_by_its_sensitivity() {
    let ei = 0.0231;
    let t = synthesise(&rig(), ei, &[0.03])[0];
    let exact = rig().fit_ei::<N>(&[t]).unwrap();
    let per_mm = exact.ei_per_deflection_n_m2_per_m * 1e-3;
    for noise in [-1e-3, 1e-3] {
        let fit = rig()
            .fit_ei::<N>(&[LoadingTest {
                deflection_m: t.deflection_m + noise,
                ..t
            }])
            .unwrap();
        let moved = (fit.ei_n_m2 - ei).abs();
        println!(
            "one test, {:+} mm: EI moved {:.3e} ({:.2} %), sensitivity says {per_mm:.3e}",
            noise * 1e3,
            moved,
            100.0 * moved / ei
        );
        assert!((moved / per_mm - 1.0).abs() < 0.1, "{moved} vs {per_mm}");
    }
}

fn angle_deg(s: f64, p_kpa: f64, ei: f64, l: f64) -> f64 {
    (s * p_kpa * 1e3 * l / ei).to_degrees()
}

fn bending(s: [f64; 2], ei: f64, l: f64, pressures: &[f64]) -> Vec<BendingTest> {
    let mut t = Vec::new();
    for (c, &sj) in [1u32, 2].iter().zip(&s) {
        for &p in pressures {
            t.push(BendingTest {
                chamber: *c,
                pressure_kpa: p,
                angle_deg: angle_deg(sj, p, ei, l),
            });
        }
    }
    t
}

#[test]
fn chamber_coefficients_are_recovered() {
    let (ei, l) = (0.0231, 0.1528);
    let s = [1.23e-6, -1.36e-6];
    let t = bending(s, ei, l, &[20.0, 50.0, 100.0, 150.0, 200.0]);
    let fits = fit_chambers(ei, l, &t).unwrap();
    for (f, &sj) in fits.fits().iter().zip(&s) {
        assert!((f.coefficient_m3 / sj - 1.0).abs() < 1e-9, "{f:?}");
        assert!(f.r_squared > 1.0 - 1e-12, "{f:?}");
        let i = f.with_intercept.unwrap();
        assert!((i.slope_m3 / sj - 1.0).abs() < 1e-9 && i.intercept_n_m.abs() < 1e-12);
    }
}

/// The bending angles of the ANCF model itself (horizontal plane, no gravity, 4 elements)
/// differ from the constant-curvature `θ = M L / EI` of eq. 37 by its discretisation error,
/// which bounds how well eq. 37 recovers the model's own S from them.
#[test]
fn chamber_fit_on_ancf_angles_is_within_the_discretisation_error() {
    let (ei, l) = (0.0231, 0.1528);
    let s = [1.23e-6, -1.36e-6];
    let section = Section::new(l, 4, ei, 0.5, s, 200e3);
    let base = Base {
        angle_rad: 0.0,
        offset_m: 0.0,
    };
    let robot = Robot::new(&[section], base, 0.0).unwrap();
    let solver = Solver::<f64, N>::new(&robot).unwrap();
    let mut tests = Vec::new();
    for (chamber, sign) in [(1u32, 1.0), (2, -1.0)] {
        for p in [50.0, 100.0, 150.0, 200.0] {
            let load = robot.load_from_pressures_pa(&[sign * p * 1e3]).unwrap();
            let theta = solver.solve(&load).unwrap().tip().angle_rad;
            tests.push(BendingTest {
                chamber,
                pressure_kpa: p,
                angle_deg: theta.to_degrees(),
            });
        }
    }
    let fits = fit_chambers(ei, l, &tests).unwrap();
    for (f, &sj) in fits.fits().iter().zip(&s) {
        let rel = f.coefficient_m3 / sj - 1.0;
        println!(
            "ANCF angles, chamber {}: S relative error {rel:.2e}",
            f.chamber
        );
        assert!(rel.abs() < 1e-3, "{f:?}");
    }
    // Against the model itself (torques from inverting the same forward model), the same
    // data give S back to 1e-6 relative and better.
    let mut scratch = tests.clone();
    let fits = fit_chambers_model::<N>(ei, l, 4, None, &tests, &mut scratch).unwrap();
    for (f, &sj) in fits.fits().iter().zip(&s) {
        let rel = f.coefficient_m3 / sj - 1.0;
        println!(
            "model torques, chamber {}: S relative error {rel:.2e}",
            f.chamber
        );
        assert!(rel.abs() < 1e-6, "{f:?}");
    }
}

#[test]
fn noisy_angles_give_a_covering_interval() {
    let (ei, l) = (0.0231, 0.1528);
    let s = [1.23e-6, -1.36e-6];
    let exact = bending(
        s,
        ei,
        l,
        &[20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0],
    );
    let mut rng = Normal(7);
    let (trials, mut covered, mut total) = (40, 0, 0);
    let mut err = 0.0;
    for _ in 0..trials {
        let noisy: Vec<BendingTest> = exact
            .iter()
            .map(|t| BendingTest {
                angle_deg: t.angle_deg + rng.sample(),
                ..*t
            })
            .collect();
        let fits = fit_chambers(ei, l, &noisy).unwrap();
        for (f, &sj) in fits.fits().iter().zip(&s) {
            let (lo, hi) = f.ci95_m3();
            total += 1;
            if lo <= sj && sj <= hi {
                covered += 1;
            }
            err += (f.coefficient_m3 / sj - 1.0).abs();
        }
    }
    println!(
        "1° noise, 8 tests per chamber: mean |error| {:.3} %, 95 % interval covered {covered}/{total}",
        100.0 * err / total as f64
    );
    assert!(covered >= 68, "{covered}/{total}");
}

fn one_line(e: &IdentifyError) -> String {
    let s = e.to_string();
    assert!(!s.contains('\n'), "{s}");
    s
}

#[test]
fn bad_loading_data_is_refused_clearly() {
    let r = rig();
    let t = |m: f64, y: f64| LoadingTest {
        tip_mass_kg: m,
        deflection_m: y,
    };
    let e = r.fit_ei::<N>(&[]).unwrap_err();
    assert!(
        matches!(e, IdentifyError::TooFewPoints { given: 0, .. }),
        "{e}"
    );
    let e = r.fit_ei::<N>(&[t(0.03, f64::NAN)]).unwrap_err();
    assert!(
        one_line(&e).contains("deflection_m is not a finite number"),
        "{e}"
    );
    let e = r.fit_ei::<N>(&[t(0.03, 0.01)]).unwrap_err();
    assert!(
        matches!(e, IdentifyError::ImpossibleDeflection { bound_m, .. } if bound_m == 0.0),
        "{e}"
    );
    assert!(one_line(&e).contains("must be negative"), "{e}");
    let e = r.fit_ei::<N>(&[t(0.03, -0.16)]).unwrap_err();
    assert!(
        matches!(e, IdentifyError::ImpossibleDeflection { bound_m, .. } if bound_m == -0.1528),
        "{e}"
    );
    assert!(one_line(&e).contains("hangs straight down"), "{e}");
    let e = r.fit_ei::<N>(&[t(0.03, -47.4)]).unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::SuspectedUnits {
                suspected: "millimetres",
                ..
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("millimetres"), "{e}");
    let e = r.fit_ei::<N>(&[t(-0.03, -0.04)]).unwrap_err();
    assert!(one_line(&e).contains("negative"), "{e}");
    // Heavier mass, smaller deflection.
    let e = r
        .fit_ei::<N>(&[t(0.01, -0.04), t(0.05, -0.02)])
        .unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::NonMonotone {
                lighter: 0,
                heavier: 1
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("heavier"), "{e}");
    // Nothing loads a weightless rod.
    let e = Cantilever::new(0.15, 0.0)
        .fit_ei::<N>(&[t(0.0, -0.01)])
        .unwrap_err();
    assert!(matches!(e, IdentifyError::NoSignal { .. }), "{e}");
    let e = Cantilever::new(-1.0, 0.5)
        .fit_ei::<N>(&[t(0.03, -0.01)])
        .unwrap_err();
    assert!(one_line(&e).contains("length_m"), "{e}");
}

#[test]
fn bad_bending_data_is_refused_clearly() {
    let (ei, l) = (0.0231, 0.1528);
    let good = bending([1.23e-6, -1.36e-6], ei, l, &[50.0, 100.0]);
    let with = |k: usize, f: &dyn Fn(&mut BendingTest)| {
        let mut t = good.clone();
        f(&mut t[k]);
        fit_chambers(ei, l, &t).unwrap_err()
    };
    let e = fit_chambers(ei, l, &good[..1]).unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::TooFewPoints {
                chamber: Some(1),
                given: 1,
                needed: 2
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("chamber 1"), "{e}");
    let e = fit_chambers(ei, l, &good[..3]).unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::TooFewPoints {
                chamber: Some(2),
                ..
            }
        ),
        "{e}"
    );
    let e = with(2, &|t| t.chamber = 3);
    assert!(
        matches!(
            e,
            IdentifyError::UnknownChamber {
                index: 2,
                chamber: 3
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("chamber 3 does not exist"), "{e}");
    let e = with(1, &|t| t.pressure_kpa = 1.5 * SUSPECT_PA_ABOVE_KPA);
    assert!(
        matches!(
            e,
            IdentifyError::SuspectedUnits {
                suspected: "pascals",
                index: Some(1),
                ..
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("pascals"), "{e}");
    let e = with(0, &|t| t.pressure_kpa = -50.0);
    assert!(one_line(&e).contains("gauge pressure"), "{e}");
    let e = with(0, &|t| t.angle_deg = f64::INFINITY);
    assert!(
        matches!(
            e,
            IdentifyError::NotFinite {
                index: 0,
                field: "angle_deg"
            }
        ),
        "{e}"
    );
    // Radians in the degree column.
    let rad: Vec<BendingTest> = good
        .iter()
        .map(|t| BendingTest {
            angle_deg: t.angle_deg.to_radians(),
            ..*t
        })
        .collect();
    let e = fit_chambers(ei, l, &rad).unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::SuspectedUnits {
                suspected: "radians",
                index: None,
                ..
            }
        ),
        "{e}"
    );
    assert!(one_line(&e).contains("radians"), "{e}");
    // Chamber 1 bending clockwise contradicts the signed-pressure convention (model page, *Signed pressures*).
    let flipped: Vec<BendingTest> = good
        .iter()
        .map(|t| BendingTest {
            angle_deg: -t.angle_deg,
            ..*t
        })
        .collect();
    let e = fit_chambers(ei, l, &flipped).unwrap_err();
    assert!(
        matches!(e, IdentifyError::WrongSign { chamber: 1, .. }),
        "{e}"
    );
    assert!(one_line(&e).contains("wrong sign"), "{e}");
    let zero: Vec<BendingTest> = good
        .iter()
        .map(|t| BendingTest {
            angle_deg: 0.0,
            ..*t
        })
        .collect();
    let e = fit_chambers(ei, l, &zero).unwrap_err();
    assert!(matches!(e, IdentifyError::NoSignal { .. }), "{e}");
    let e = fit_chambers(-1.0, l, &good).unwrap_err();
    assert!(one_line(&e).contains("ei_n_m2"), "{e}");
}
