//! EI of a section from static loading tests (paper eq. 35): clamped horizontally, own weight
//! plus a tip mass, measured vertical tip deflection.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use ancf_core::identify::{Cantilever, FlexuralFit, LoadingTest};
use serde::Serialize;

use super::{
    check_ea, check_elements, check_snippet, join_num, locate_units, num, row_key, TestSource,
    DEFAULT_MAX_PRESSURE_KPA, PLACEHOLDER_COEFFICIENTS_M3,
};
use crate::error::{Error, Result};
use crate::input::Names;
use crate::model::N;

/// The loading tests of paired columns (the same length).
pub fn loading_tests(tip_mass_kg: &[f64], deflection_m: &[f64]) -> Result<Vec<LoadingTest>> {
    if tip_mass_kg.len() != deflection_m.len() {
        return Err(Error::invalid(format!(
            "tip_mass_kg and deflection_m must have the same length (got {} and {})",
            tip_mass_kg.len(),
            deflection_m.len()
        )));
    }
    Ok(tip_mass_kg
        .iter()
        .zip(deflection_m)
        .map(|(&m, &y)| LoadingTest {
            tip_mass_kg: m,
            deflection_m: y,
        })
        .collect())
}

/// A flexural identification to run.
#[derive(Clone, Debug)]
pub struct FlexuralRequest {
    /// The rig (length, density, model elements, EA, gravity).
    pub rig: Cantilever,
    /// The tests.
    pub tests: Vec<LoadingTest>,
    /// Their file, for messages.
    pub source: Option<TestSource>,
    /// How messages name the inputs (flags or keys).
    pub names: Names,
}

/// A flexural identification and what it is based on.
#[derive(Clone, Debug)]
pub struct Flexural {
    /// The rig.
    pub rig: Cantilever,
    /// The tests.
    pub tests: Vec<LoadingTest>,
    /// The model deflection of each test at the identified EI, m.
    pub model_m: Vec<f64>,
    /// The fit.
    pub fit: FlexuralFit,
    /// Wall time, fit and model deflections.
    pub time: Duration,
}

/// `EI` from loading tests (one: a root find; several: least squares), and the model
/// deflection of each test at it.
pub fn identify_flexural(req: &FlexuralRequest) -> Result<Flexural> {
    let t0 = Instant::now();
    let rig = &req.rig;
    let names = req.names;
    super::within(&names.of("length_m"), rig.length_m, 1e-4, 100.0, "m")?;
    super::within(
        &names.of("linear_density_kg_m"),
        rig.linear_density_kg_m,
        0.0,
        1e3,
        "kg/m",
    )?;
    // The robot file's range (only Python sets it; the CLI's bench is on Earth).
    super::within(
        &names.of("gravity_m_s2"),
        rig.gravity_m_s2,
        0.0,
        100.0,
        "m/s², 9.81 on Earth",
    )?;
    check_elements(rig.elements, names)?;
    // The fit tries EIs up to the range of a robot file's: an EA that is absurd at both ends
    // of it is refused before the search, a sound one checked again at the answer.
    if let Some(ea) = rig.ea_n {
        let small = ancf_robot_file::default_ea_n(rig.length_m, rig.elements, 1e-9);
        let (lo, hi) = ancf_robot_file::EA_FACTOR_RANGE;
        super::within(
            &names.of("ea_n"),
            ea,
            small * lo,
            small * 1e18 * hi,
            "N; 1e-3 to 1e4 times the default 700 EI / l² for EI within 1e-9 to 1e9 N·m²",
        )?;
    }
    for (i, t) in req.tests.iter().enumerate() {
        // (A deflection beyond the length is the core's to refuse: it says why.)
        let key = row_key(req.source.as_ref(), i, "tip_mass_kg");
        super::within(&key, t.tip_mass_kg, 0.0, 100.0, "kg")?;
    }
    let at = |e| locate_units(e, req.source.as_ref(), req.names);
    let fit = rig.fit_ei::<N>(&req.tests).map_err(at)?;
    let ci = fit.ci95_n_m2().map_or([0.0; 2], |(a, b)| [a, b]);
    let numbers = [fit.ei_n_m2, fit.std_error_n_m2.unwrap_or(0.0), ci[0], ci[1]];
    if !numbers.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(format!(
            "the fit is not finite (EI = {} N·m²): the tests are outside what the model can fit",
            fit.ei_n_m2
        )));
    }
    if !(1e-9..=1e9).contains(&fit.ei_n_m2) {
        return Err(Error::invalid(format!(
            "the fitted EI = {} N·m² is outside 1e-9 to 1e9 N·m² (what a robot file takes): check the deflections (m, negative downwards) and the tip masses (kg)",
            crate::input::num(fit.ei_n_m2)
        )));
    }
    check_ea(rig.ea_n, rig.length_m, rig.elements, fit.ei_n_m2, names)?;
    let model_m = req
        .tests
        .iter()
        .map(|t| rig.deflection_m::<N>(fit.ei_n_m2, t.tip_mass_kg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(at)?;
    Ok(Flexural {
        rig: *rig,
        tests: req.tests.clone(),
        model_m,
        fit,
        time: t0.elapsed(),
    })
}

impl Flexural {
    /// `EI` change per 1 mm of deflection error, N·m².
    pub fn ei_per_mm_n_m2(&self) -> f64 {
        self.fit.ei_per_deflection_n_m2_per_m * 1e-3
    }

    /// Residual of each test, model − measured, m.
    pub fn residuals_m(&self) -> Vec<f64> {
        self.tests
            .iter()
            .zip(&self.model_m)
            .map(|(t, m)| m - t.deflection_m)
            .collect()
    }

    /// The report, with `toml_section` as its snippet.
    pub fn report(&self, toml_section: String) -> FlexuralReport {
        let f = &self.fit;
        FlexuralReport {
            ci95_n_m2: f.ci95_n_m2().map(|(a, b)| [a, b]),
            ea_n: self.rig.ea_n,
            ei_n_m2: f.ei_n_m2,
            ei_per_mm_n_m2: self.ei_per_mm_n_m2(),
            elements: self.rig.elements,
            gravity_m_s2: self.rig.gravity_m_s2,
            length_m: self.rig.length_m,
            linear_density_kg_m: self.rig.linear_density_kg_m,
            max_residual_m: f.max_residual_m,
            residual_m: f.rms_residual_m,
            solves: f.solves,
            std_error_n_m2: f.std_error_n_m2,
            tests: self
                .tests
                .iter()
                .zip(&self.model_m)
                .map(|(t, m)| LoadingTestReport {
                    deflection_m: t.deflection_m,
                    model_deflection_m: *m,
                    residual_m: m - t.deflection_m,
                    tip_mass_kg: t.tip_mass_kg,
                })
                .collect(),
            toml_section,
        }
    }

    /// A `[[section]]` table for a robot file with the identified EI; chamber coefficients
    /// from `coefficients` (1 or 2, m³) or the paper's as a marked placeholder.
    pub fn toml_section(&self, coefficients: Option<&[f64]>, names: Names) -> Result<String> {
        if let Some(s) = coefficients {
            if s.is_empty() || s.len() > 2 || s.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(format!(
                    "{} takes 1 or 2 finite values",
                    names.of("chamber_coefficients_m3")
                )));
            }
        }
        let f = &self.fit;
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "# From `ancf identify flexural`: {}, {}, EI = {:.6e} N·m²{}.",
                crate::csv::count(f.tests, "loading test"),
                crate::csv::count(self.rig.elements, "element"),
                f.ei_n_m2,
                match f.std_error_n_m2 {
                    Some(se) => format!(" ± {se:.2e} (standard error)"),
                    None => String::new(),
                }
            )?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "length_m = {}", num(self.rig.length_m))?;
            writeln!(o, "elements = {}", self.rig.elements)?;
            writeln!(o, "ei_n_m2 = {}", num(f.ei_n_m2))?;
            if let Some(ea) = self.rig.ea_n {
                writeln!(o, "ea_n = {}", num(ea))?;
            }
            writeln!(
                o,
                "linear_density_kg_m = {}",
                num(self.rig.linear_density_kg_m)
            )?;
            let s = match coefficients {
                Some(s) => s.to_vec(),
                None => {
                    writeln!(
                        o,
                        "# Placeholder (the paper's section 1): replace with `ancf identify chambers`."
                    )?;
                    PLACEHOLDER_COEFFICIENTS_M3.to_vec()
                }
            };
            writeln!(o, "chamber_coefficients_m3 = [{}]", join_num(&s))?;
            writeln!(o, "max_pressure_kpa = {}", num(DEFAULT_MAX_PRESSURE_KPA))?;
            Ok(())
        })();
        check_snippet(&o).map_err(|e| match coefficients {
            Some(_) => Error::invalid(format!(
                "{} (check {})",
                e.message,
                names.of("chamber_coefficients_m3")
            )),
            None => e,
        })?;
        Ok(o)
    }
}

/// The report of a flexural identification (`ancf identify flexural --json`,
/// `FlexuralResult.to_dict()`; its keys are a contract, in alphabetical order as they have
/// always been written).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlexuralReport {
    /// 95 % confidence interval of EI, N·m² (`null` for one test).
    pub ci95_n_m2: Option<[f64; 2]>,
    /// Axial rigidity given, N (`null`: the core's rule).
    pub ea_n: Option<f64>,
    /// The identified flexural rigidity, N·m².
    pub ei_n_m2: f64,
    /// EI change per 1 mm of deflection error, N·m².
    pub ei_per_mm_n_m2: f64,
    /// Elements of the model.
    pub elements: usize,
    /// Gravity of the bench, m/s².
    pub gravity_m_s2: f64,
    /// Flexible length, m.
    pub length_m: f64,
    /// Linear density, kg/m.
    pub linear_density_kg_m: f64,
    /// Largest |deflection residual|, m.
    pub max_residual_m: f64,
    /// RMS of the deflection residuals, m.
    pub residual_m: f64,
    /// Forward solves spent.
    pub solves: usize,
    /// Standard error of EI, N·m² (`null` for one test).
    pub std_error_n_m2: Option<f64>,
    /// Per test.
    pub tests: Vec<LoadingTestReport>,
    /// The `[[section]]` snippet.
    pub toml_section: String,
}

/// One test in a flexural report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoadingTestReport {
    /// Measured deflection, m.
    pub deflection_m: f64,
    /// The model's deflection at the identified EI, m.
    pub model_deflection_m: f64,
    /// Model − measured, m.
    pub residual_m: f64,
    /// Tip mass, kg.
    pub tip_mass_kg: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::forward::{Actuation, ForwardRequest};
    use crate::model::Model;
    use ancf_core::{Base, Robot, Section};

    #[test]
    fn flexural_identification_recovers_the_ei_of_a_forward_solve() {
        let s = Section::new(0.1528, 5, 0.0184, 0.5, [1.23e-6, -1.36e-6], 200e3);
        let base = Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        };
        let m = Model::new(Robot::new(&[s], base, 9.81).unwrap()).unwrap();
        let masses = [0.02, 0.05];
        let ys: Vec<f64> = masses
            .iter()
            .map(|&kg| {
                let req = ForwardRequest::new(Actuation::TorquesNm(&[0.0]), Names::Keys)
                    .with_payload_kg(kg);
                m.forward(&req).unwrap().solution.tip().y_m
            })
            .collect();
        let rig = Cantilever::new(0.1528, 0.5).with_elements(5);
        let req = |n: usize| FlexuralRequest {
            rig,
            tests: loading_tests(&masses[..n], &ys[..n]).unwrap(),
            source: None,
            names: Names::Keys,
        };
        let one = identify_flexural(&req(1)).unwrap();
        assert!(
            (one.fit.ei_n_m2 / 0.0184 - 1.0).abs() < 1e-9,
            "{}",
            one.fit.ei_n_m2
        );
        assert!(one.fit.std_error_n_m2.is_none());
        let both = identify_flexural(&req(2)).unwrap();
        assert!((both.fit.ei_n_m2 / 0.0184 - 1.0).abs() < 1e-9);
        let toml = both.toml_section(None, Names::Keys).unwrap();
        assert!(toml.contains("# Placeholder"));
        let j = both.report(toml);
        assert_eq!(j.tests.len(), 2);
        assert!(j.ci95_n_m2.is_some() && j.std_error_n_m2.is_some());
        let t = both.toml_section(Some(&[1.2e-6]), Names::Keys).unwrap();
        assert!(t.contains("chamber_coefficients_m3 = [1.2e-6]\n") && !t.contains("Placeholder"));
        let e = both.toml_section(Some(&[]), Names::Flags).unwrap_err();
        assert_eq!(
            e.message,
            "--chamber-coefficients-m3 takes 1 or 2 finite values"
        );
        assert!(loading_tests(&[0.1], &[]).is_err());
        let bad = FlexuralRequest {
            rig,
            tests: loading_tests(&[0.05], &[0.01]).unwrap(),
            source: Some(TestSource {
                label: "t.csv".into(),
                lines: vec![3],
            }),
            names: Names::Keys,
        };
        let e = identify_flexural(&bad).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidInput);
        assert!(
            e.message.starts_with("t.csv:3: ") && e.message.contains("impossible"),
            "{e}"
        );
    }
}
