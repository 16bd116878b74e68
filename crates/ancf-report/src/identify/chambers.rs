//! Chamber coefficients S_j from horizontal bending tests (paper eqs. 36–37): with EI and the
//! length known, each bending angle gives a torque, and M = S_j P is fitted per chamber
//! through the origin.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use ancf_core::identify::{
    fit_chambers_curve_with, fit_chambers_model_curve_with, BendingTest, ChamberFits,
};
use serde::Serialize;

use super::{
    check_ea, check_elements, check_snippet, join_num, locate_units, num, row_key, TestSource,
    DEFAULT_DENSITY_KG_M, DEFAULT_ELEMENTS, DEFAULT_MAX_PRESSURE_KPA,
};
use crate::error::{Error, Result};
use crate::input::Names;
use crate::model::N;

/// One bending test; `at` names it in the message of a chamber that is not a whole number
/// (`row 2`, `bending.csv:3`).
pub fn bending_test(
    at: &str,
    chamber: f64,
    pressure_kpa: f64,
    angle_deg: f64,
) -> Result<BendingTest> {
    if !(chamber.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&chamber)) {
        return Err(Error::invalid(format!(
            "{at}: chamber {chamber} is not a chamber number; chambers are numbered 1 and 2"
        )));
    }
    Ok(BendingTest {
        chamber: chamber as u32,
        pressure_kpa,
        angle_deg,
    })
}

/// Bending tests from three columns of the same length: chamber numbers (whole numbers),
/// gauge pressures (kPa) and bending angles (degrees).
pub fn bending_tests(
    chamber: &[f64],
    pressure_kpa: &[f64],
    angle_deg: &[f64],
) -> Result<Vec<BendingTest>> {
    if chamber.len() != pressure_kpa.len() || chamber.len() != angle_deg.len() {
        return Err(Error::invalid(format!(
            "chamber, pressure_kpa and angle_deg must have the same length (got {}, {} and {})",
            chamber.len(),
            pressure_kpa.len(),
            angle_deg.len()
        )));
    }
    chamber
        .iter()
        .zip(pressure_kpa.iter().zip(angle_deg))
        .enumerate()
        .map(|(i, (&c, (&p, &a)))| bending_test(&format!("row {}", i + 1), c, p, a))
        .collect()
}

/// How a bending angle becomes a torque.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum TorqueFrom {
    /// `M = EI θ / L` (paper eq. 37, an exact inextensible arc).
    #[default]
    Arc,
    /// Inverting the forward model of the section itself, so that S suits that model
    /// exactly.
    Model {
        /// Elements of the model.
        elements: usize,
        /// Axial rigidity, N (`None`: the core's rule).
        ea_n: Option<f64>,
    },
}

impl TorqueFrom {
    /// `arc` or `model` (with the model's elements and EA).
    pub fn parse(name: &str, elements: usize, ea_n: Option<f64>, names: Names) -> Result<Self> {
        match name {
            "arc" => Ok(TorqueFrom::Arc),
            "model" => Ok(TorqueFrom::Model { elements, ea_n }),
            other => Err(Error::invalid(format!(
                "{} must be \"arc\" or \"model\", not {other:?}",
                names.of("torque_from")
            ))),
        }
    }
}

/// A chamber identification to run.
#[derive(Clone, Debug)]
pub struct ChambersRequest {
    /// Flexural rigidity of the section, N·m².
    pub ei_n_m2: f64,
    /// Flexible length, m.
    pub length_m: f64,
    /// The tests.
    pub tests: Vec<BendingTest>,
    /// How angles become torques.
    pub torque_from: TorqueFrom,
    /// Their file, for messages.
    pub source: Option<TestSource>,
    /// Degree of the chamber curve `M = 1000·p·(S + Q·p + C·p²)`: 1 (S alone), 2 or 3.
    pub degree: usize,
    /// The columns' units have been checked: skips the unit heuristics (suspected pascals,
    /// megapascals, radians), for real small-bend tests such as 1–3° at 5–15 kPa.
    pub units_checked: bool,
    /// How messages name the inputs (flags or keys).
    pub names: Names,
}

/// A chamber identification and its data.
#[derive(Clone, Debug)]
pub struct Chambers {
    /// The EI used, N·m².
    pub ei_n_m2: f64,
    /// The length used, m.
    pub length_m: f64,
    /// The tests.
    pub tests: Vec<BendingTest>,
    /// The fits, chamber 1 first.
    pub fits: ChamberFits,
    /// Wall time of the fits.
    pub time: Duration,
}

/// Chamber coefficients from horizontal bending tests with a known `EI` and length.
pub fn identify_chambers(req: &ChambersRequest) -> Result<Chambers> {
    let t0 = Instant::now();
    let tests = &req.tests;
    let names = req.names;
    super::within(&names.of("ei_n_m2"), req.ei_n_m2, 1e-9, 1e9, "N·m²")?;
    super::within(&names.of("length_m"), req.length_m, 1e-4, 100.0, "m")?;
    let source = req.source.as_ref();
    for (i, t) in tests.iter().enumerate() {
        let row = |key: &str| row_key(source, i, key);
        super::within(&row("pressure_kpa"), t.pressure_kpa, -1e5, 1e5, "kPa")?;
        // An arc of constant curvature turns at most half a turn either way; beyond it
        // the test is in radians ×57 or a typo.
        super::within(&row("angle_deg"), t.angle_deg, -180.0, 180.0, "degrees")?;
    }
    if let TorqueFrom::Model { elements, ea_n } = req.torque_from {
        check_elements(elements, names)?;
        check_ea(ea_n, req.length_m, elements, req.ei_n_m2, names)?;
    }
    let fits = match req.torque_from {
        TorqueFrom::Model { elements, ea_n } => {
            let mut scratch = tests.clone();
            fit_chambers_model_curve_with::<N>(
                req.ei_n_m2,
                req.length_m,
                elements,
                ea_n,
                tests,
                &mut scratch,
                req.degree,
                req.units_checked,
            )
        }
        TorqueFrom::Arc => fit_chambers_curve_with(
            req.ei_n_m2,
            req.length_m,
            tests,
            req.degree,
            req.units_checked,
        ),
    }
    .map_err(|e| locate_units(e, source, req.names))?;
    for f in fits.fits() {
        let (a, b) = f.ci95_m3();
        if ![f.coefficient_m3, f.std_error_m3, a, b]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(Error::invalid(format!(
                "chamber {}: the fit is not finite (S = {} m³): the tests and EI, L are outside what a linear fit can take",
                f.chamber, f.coefficient_m3
            )));
        }
        // Every other number of the report, so that none reaches an output as NaN or inf
        // (angles of 1e-300° with --units-checked underflow the torques to 0/0).
        let [(ql, qh), (cl, ch)] = f.ci95_curve();
        let mut rest = vec![
            f.r_squared,
            f.rms_residual_n_m,
            f.rms_residual_deg,
            f.max_residual_deg,
            f.quadratic_m3_per_kpa,
            f.quadratic_std_error_m3_per_kpa,
            f.cubic_m3_per_kpa2,
            f.cubic_std_error_m3_per_kpa2,
            ql,
            qh,
            cl,
            ch,
        ];
        if let Some(i) = f.with_intercept {
            rest.extend([i.intercept_n_m, i.r_squared, i.slope_m3]);
            rest.extend(i.slope_std_error_m3);
            rest.extend(i.intercept_std_error_n_m);
        }
        if !rest.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid(format!(
                "chamber {}: the fit statistics are not finite (the torques underflow or overflow): the angles, pressures and EI, L are outside what a fit can take",
                f.chamber
            )));
        }
        let torque = f.coefficient_m3.abs() * f.max_pressure_kpa * 1e3;
        if torque < 1e-9 {
            return Err(Error::invalid(format!(
                "chamber {}: the fitted S = {} m³ gives {} N·m of torque at the largest pressure tested, nothing that bends a section (and below what a robot file takes): check the angle unit (degrees) and the pressures",
                f.chamber,
                crate::input::num(f.coefficient_m3),
                crate::input::num(torque)
            )));
        }
        let max_s = ancf_robot_file::MAX_CHAMBER_COEFFICIENT_M3;
        if f.coefficient_m3.abs() > max_s {
            return Err(Error::invalid(format!(
                "chamber {}: the fitted S = {} m³ is beyond what a robot file takes (|S| up to {} m³): check the pressure unit (kPa), the angles and {}",
                f.chamber,
                crate::input::num(f.coefficient_m3),
                crate::input::num(max_s),
                names.of("ei_n_m2")
            )));
        }
    }
    Ok(Chambers {
        ei_n_m2: req.ei_n_m2,
        length_m: req.length_m,
        tests: tests.clone(),
        fits,
        time: t0.elapsed(),
    })
}

impl Chambers {
    /// The fitted bending angle of each test, degrees (NaN for a chamber without a fit).
    pub fn fitted_angles_deg(&self) -> Vec<f64> {
        self.tests
            .iter()
            .map(|t| {
                self.fits
                    .fits()
                    .iter()
                    .find(|f| f.chamber == t.chamber)
                    .map_or(f64::NAN, |f| f.angle_deg_at(t.pressure_kpa))
            })
            .collect()
    }

    /// The diagnostic fit with an intercept of each chamber (`None` where all pressures of
    /// the chamber are equal).
    pub fn with_intercept(&self) -> Vec<Option<InterceptReport>> {
        self.fits
            .fits()
            .iter()
            .map(|f| {
                f.with_intercept.map(|i| InterceptReport {
                    intercept_n_m: i.intercept_n_m,
                    intercept_std_error_n_m: i.intercept_std_error_n_m,
                    r_squared: i.r_squared,
                    slope_m3: i.slope_m3,
                    slope_std_error_m3: i.slope_std_error_m3,
                })
            })
            .collect()
    }

    /// The report, with `toml_section` as its snippet.
    pub fn report(&self, toml_section: String) -> ChambersReport {
        let fits = self.fits.fits();
        let per_fit = |f: fn(&ancf_core::identify::ChamberFit) -> f64| -> Vec<f64> {
            fits.iter().map(f).collect()
        };
        let curve = |f: fn(&ancf_core::identify::ChamberFit) -> f64, least: usize| {
            (self.fits.degree() >= least).then(|| per_fit(f))
        };
        let ci = |k: usize, least: usize| {
            (self.fits.degree() >= least).then(|| {
                fits.iter()
                    .map(|f| {
                        let (a, b) = f.ci95_curve()[k];
                        [a, b]
                    })
                    .collect()
            })
        };
        ChambersReport {
            chamber_coefficients_m3: per_fit(|f| f.coefficient_m3),
            chamber_cubic_m3_per_kpa2: curve(|f| f.cubic_m3_per_kpa2, 3),
            chamber_cubic_std_error_m3_per_kpa2: curve(|f| f.cubic_std_error_m3_per_kpa2, 3),
            chamber_quadratic_m3_per_kpa: curve(|f| f.quadratic_m3_per_kpa, 2),
            chamber_quadratic_std_error_m3_per_kpa: curve(|f| f.quadratic_std_error_m3_per_kpa, 2),
            ci95_cubic_m3_per_kpa2: ci(1, 3),
            ci95_quadratic_m3_per_kpa: ci(0, 2),
            degree: (self.fits.degree() > 1).then(|| self.fits.degree()),
            ci95_m3: fits
                .iter()
                .map(|f| {
                    let (a, b) = f.ci95_m3();
                    [a, b]
                })
                .collect(),
            ei_n_m2: self.ei_n_m2,
            length_m: self.length_m,
            max_residual_deg: per_fit(|f| f.max_residual_deg),
            points: fits.iter().map(|f| f.points).collect(),
            r_squared: per_fit(|f| f.r_squared),
            residuals: self
                .tests
                .iter()
                .zip(self.fitted_angles_deg())
                .map(|(t, fitted)| BendingTestReport {
                    angle_deg: t.angle_deg,
                    chamber: t.chamber,
                    fitted_angle_deg: fitted,
                    pressure_kpa: t.pressure_kpa,
                    residual_deg: t.angle_deg - fitted,
                })
                .collect(),
            rms_residual_deg: per_fit(|f| f.rms_residual_deg),
            rms_residual_n_m: per_fit(|f| f.rms_residual_n_m),
            std_error_m3: per_fit(|f| f.std_error_m3),
            toml_section,
            with_intercept: self.with_intercept(),
        }
    }

    /// A `[[section]]` table for a robot file with the identified coefficients: `density`
    /// kg/m (`None`: the built-in 0.5, marked as assumed), `elements`, the pressure limit in
    /// kPa.
    pub fn toml_section(
        &self,
        density: Option<f64>,
        elements: usize,
        max_pressure_kpa: f64,
        names: Names,
    ) -> Result<String> {
        if let Some(rho) = density {
            if !(rho.is_finite() && rho >= 0.0) {
                return Err(Error::invalid(format!(
                    "{} must be finite and not negative (got {rho})",
                    names.of("linear_density_kg_m")
                )));
            }
        }
        if elements == 0 {
            return Err(Error::invalid(format!(
                "{} must be at least 1",
                names.of("elements")
            )));
        }
        check_elements(elements, names)?;
        if !(max_pressure_kpa.is_finite() && max_pressure_kpa > 0.0) {
            return Err(Error::invalid(format!(
                "{} must be positive and finite (got {max_pressure_kpa})",
                names.of("max_pressure_kpa")
            )));
        }
        let (lo, hi) = ancf_robot_file::MAX_PRESSURE_KPA_RANGE;
        super::within(
            &names.of("max_pressure_kpa"),
            max_pressure_kpa,
            lo,
            hi,
            "kPa",
        )?;
        if let Some(rho) = density {
            let (lo, hi) = ancf_robot_file::LINEAR_DENSITY_KG_M_RANGE;
            super::within(&names.of("linear_density_kg_m"), rho, lo, hi, "kg/m")?;
        }
        let o = self.write_toml_section(density, elements, max_pressure_kpa);
        check_snippet(&o)?;
        Ok(o)
    }

    /// The snippet's text, unchecked.
    fn write_toml_section(
        &self,
        density: Option<f64>,
        elements: usize,
        max_pressure_kpa: f64,
    ) -> String {
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "# From `ancf identify chambers`: {} bending tests, EI = {} N·m².",
                self.tests.len(),
                num(self.ei_n_m2)
            )?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "length_m = {}", num(self.length_m))?;
            writeln!(o, "elements = {elements}")?;
            writeln!(o, "ei_n_m2 = {}", num(self.ei_n_m2))?;
            match density {
                Some(rho) => writeln!(o, "linear_density_kg_m = {}", num(rho))?,
                None => {
                    writeln!(
                        o,
                        "# Assumed (not identified here; the built-in robot's 0.5 kg/m): weigh the section."
                    )?;
                    writeln!(o, "linear_density_kg_m = {}", num(DEFAULT_DENSITY_KG_M))?;
                }
            }
            let s: Vec<f64> = self.fits.fits().iter().map(|f| f.coefficient_m3).collect();
            writeln!(o, "chamber_coefficients_m3 = [{}]", join_num(&s))?;
            writeln!(o, "max_pressure_kpa = {}", num(max_pressure_kpa))?;
            let d = self.fits.degree();
            if d > 1 {
                let n = self.fits.fits().len();
                let q = &self.fits.quadratic_m3_per_kpa()[..n];
                writeln!(o, "chamber_quadratic_m3_per_kpa = [{}]", join_num(q))?;
            }
            if d > 2 {
                let n = self.fits.fits().len();
                let c = &self.fits.cubic_m3_per_kpa2()[..n];
                writeln!(o, "chamber_cubic_m3_per_kpa2 = [{}]", join_num(c))?;
            }
            Ok(())
        })();
        o
    }

    /// The snippet with the defaults (the built-in density, [`DEFAULT_ELEMENTS`], the
    /// paper's pressure limit), as a report without options carries it (not checked against
    /// the robot-file rules, which a curve fitted below the default limit may not meet there:
    /// [`Chambers::toml_section`] with the real limit is).
    pub fn default_toml_section(&self) -> String {
        self.write_toml_section(None, DEFAULT_ELEMENTS, DEFAULT_MAX_PRESSURE_KPA)
    }
}

/// The report of a chamber identification (`ancf identify chambers --json`,
/// `ChambersResult.to_dict()`): one entry per chamber fitted, chamber 1 first, in the lists.
/// Its keys are a contract, in alphabetical order as they have always been written.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChambersReport {
    /// S_j through the origin, m³.
    pub chamber_coefficients_m3: Vec<f64>,
    /// C_j, m³/kPa² (degree 3 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chamber_cubic_m3_per_kpa2: Option<Vec<f64>>,
    /// Standard error of each C_j, m³/kPa² (degree 3 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chamber_cubic_std_error_m3_per_kpa2: Option<Vec<f64>>,
    /// Q_j, m³/kPa (degree 2 and 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chamber_quadratic_m3_per_kpa: Option<Vec<f64>>,
    /// Standard error of each Q_j, m³/kPa (degree 2 and 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chamber_quadratic_std_error_m3_per_kpa: Option<Vec<f64>>,
    /// 95 % confidence interval of each C_j, m³/kPa² (degree 3 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ci95_cubic_m3_per_kpa2: Option<Vec<[f64; 2]>>,
    /// 95 % confidence interval of each S_j, m³.
    pub ci95_m3: Vec<[f64; 2]>,
    /// 95 % confidence interval of each Q_j, m³/kPa (degree 2 and 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ci95_quadratic_m3_per_kpa: Option<Vec<[f64; 2]>>,
    /// Degree of the chamber curves, when above 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub degree: Option<usize>,
    /// The EI used, N·m².
    pub ei_n_m2: f64,
    /// The length used, m.
    pub length_m: f64,
    /// Largest |angle residual| per chamber, degrees.
    pub max_residual_deg: Vec<f64>,
    /// Tests per chamber.
    pub points: Vec<usize>,
    /// Uncentred R² per chamber.
    pub r_squared: Vec<f64>,
    /// Per test.
    pub residuals: Vec<BendingTestReport>,
    /// RMS of the angle residuals per chamber, degrees.
    pub rms_residual_deg: Vec<f64>,
    /// RMS of the torque residuals per chamber, N·m.
    pub rms_residual_n_m: Vec<f64>,
    /// Standard error of each S_j, m³.
    pub std_error_m3: Vec<f64>,
    /// The `[[section]]` snippet.
    pub toml_section: String,
    /// The diagnostic fit with an intercept per chamber (`null` where all pressures are
    /// equal).
    pub with_intercept: Vec<Option<InterceptReport>>,
}

/// One test in a chambers report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BendingTestReport {
    /// Measured bending angle, degrees.
    pub angle_deg: f64,
    /// Chamber, 1 or 2.
    pub chamber: u32,
    /// Fitted bending angle, degrees (`null` for a chamber without a fit).
    pub fitted_angle_deg: f64,
    /// Gauge pressure, kPa.
    pub pressure_kpa: f64,
    /// Measured − fitted, degrees.
    pub residual_deg: f64,
}

/// The diagnostic fit M = M0 + S P of one chamber.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InterceptReport {
    /// M0, N·m.
    pub intercept_n_m: f64,
    /// Standard error of M0, N·m (`null` with 2 points).
    pub intercept_std_error_n_m: Option<f64>,
    /// Centred R².
    pub r_squared: f64,
    /// S, m³.
    pub slope_m3: f64,
    /// Standard error of S, m³ (`null` with 2 points).
    pub slope_std_error_m3: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forward::{Actuation, ForwardRequest};
    use crate::model::Model;
    use ancf_core::{Base, Robot, Section};
    use ancf_robot_file::rad_to_deg;

    #[test]
    fn chamber_identification_recovers_the_coefficients_of_forward_solves() {
        // Gravity off (a horizontal plane): the tip angle is the bending angle.
        let ei = 0.0231;
        let s = Section::new(0.1528, 8, ei, 0.5, [1.23e-6, -1.36e-6], 200e3);
        let base = Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        };
        let m = Model::new(Robot::new(&[s], base, 0.0).unwrap()).unwrap();
        let (mut c, mut p, mut a) = (Vec::new(), Vec::new(), Vec::new());
        for kpa in [50.0, 100.0, 150.0, -50.0, -100.0, -150.0] {
            let f = m
                .forward(&ForwardRequest::new(
                    Actuation::PressuresKpa(&[kpa]),
                    Names::Keys,
                ))
                .unwrap();
            c.push(if kpa > 0.0 { 1.0 } else { 2.0 });
            p.push(f64::abs(kpa));
            a.push(rad_to_deg(f.solution.tip().angle_rad));
        }
        let req = |torque_from| ChambersRequest {
            ei_n_m2: ei,
            length_m: 0.1528,
            tests: bending_tests(&c, &p, &a).unwrap(),
            torque_from,
            source: None,
            degree: 1,
            units_checked: false,
            names: Names::Keys,
        };
        let out = identify_chambers(&req(TorqueFrom::Arc)).unwrap();
        let s = out.fits.coefficients_m3();
        // M = EI θ / L is the continuum's constant curvature; 8 ANCF elements under a pure
        // moment bend within 5e-5 of it (2e-4 with 4, 1.3e-5 with 16).
        assert!((s[0] / 1.23e-6 - 1.0).abs() < 1e-4, "{s:?}");
        assert!((s[1] / -1.36e-6 - 1.0).abs() < 1e-4, "{s:?}");
        // Against the same model (8 elements here), S comes back exactly.
        let model = TorqueFrom::parse("model", 8, None, Names::Keys).unwrap();
        let exact = identify_chambers(&req(model)).unwrap();
        let s = exact.fits.coefficients_m3();
        assert!((s[0] / 1.23e-6 - 1.0).abs() < 1e-9, "{s:?}");
        assert!((s[1] / -1.36e-6 - 1.0).abs() < 1e-9, "{s:?}");
        let j = out.report(out.default_toml_section());
        assert_eq!(j.chamber_coefficients_m3.len(), 2);
        assert_eq!(j.residuals.len(), 6);
        assert!(out.toml_section(Some(-1.0), 4, 200.0, Names::Keys).is_err());
        let e = out.toml_section(None, 0, 200.0, Names::Flags).unwrap_err();
        assert_eq!(e.message, "--elements must be at least 1");
        let e = bending_tests(&[1.5], &[1.0], &[10.0]).unwrap_err();
        assert!(e.message.starts_with("row 1: chamber 1.5"), "{e}");
        assert!(bending_tests(&[1.0], &[1.0, 2.0], &[10.0]).is_err());
        assert!(TorqueFrom::parse("fem", 4, None, Names::Keys).is_err());
        let few = ChambersRequest {
            tests: bending_tests(&[1.0], &[50.0], &[20.0]).unwrap(),
            ..req(TorqueFrom::Arc)
        };
        let e = identify_chambers(&few).unwrap_err();
        assert!(e.message.contains("at least 2 needed"), "{e}");
    }

    /// Forward solves of a section with cubic chambers, identified at degree 3 against the
    /// same model: the curve comes back, under the robot file's key names, in the report
    /// and its snippet; at degree 1 the curve keys are absent.
    #[test]
    fn a_cubic_chamber_curve_round_trips_through_forward_and_identify() {
        let (ei, q, cu) = (0.0231, [-1.5e-9, -2e-9], [-1e-12, 1e-11]);
        let s = Section::new(0.1528, 8, ei, 0.5, [1.23e-6, -1.36e-6], 200e3)
            .with_chamber_curve(&q, &cu);
        let base = Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        };
        let m = Model::new(Robot::new(&[s], base, 0.0).unwrap()).unwrap();
        let (mut c, mut p, mut a) = (Vec::new(), Vec::new(), Vec::new());
        for kpa in [40.0, 80.0, 120.0, 160.0, 200.0] {
            for sign in [1.0, -1.0] {
                let f = m
                    .forward(&ForwardRequest::new(
                        Actuation::PressuresKpa(&[sign * kpa]),
                        Names::Keys,
                    ))
                    .unwrap();
                c.push(if sign > 0.0 { 1.0 } else { 2.0 });
                p.push(kpa);
                a.push(rad_to_deg(f.solution.tip().angle_rad));
            }
        }
        let req = |degree| ChambersRequest {
            ei_n_m2: ei,
            length_m: 0.1528,
            tests: bending_tests(&c, &p, &a).unwrap(),
            torque_from: TorqueFrom::parse("model", 8, None, Names::Keys).unwrap(),
            source: None,
            degree,
            units_checked: false,
            names: Names::Keys,
        };
        let out = identify_chambers(&req(3)).unwrap();
        let r = out.report(out.default_toml_section());
        let got_q = r.chamber_quadratic_m3_per_kpa.clone().unwrap();
        let got_c = r.chamber_cubic_m3_per_kpa2.clone().unwrap();
        for j in 0..2 {
            assert!((got_q[j] / q[j] - 1.0).abs() < 1e-6, "{got_q:?}");
            assert!((got_c[j] / cu[j] - 1.0).abs() < 1e-5, "{got_c:?}");
        }
        assert_eq!(r.degree, Some(3));
        assert!(r.toml_section.contains("chamber_quadratic_m3_per_kpa = ["));
        assert!(r.toml_section.contains("chamber_cubic_m3_per_kpa2 = ["));
        let lin = identify_chambers(&req(1)).unwrap();
        let r1 = lin.report(lin.default_toml_section());
        assert!(r1.chamber_quadratic_m3_per_kpa.is_none() && r1.degree.is_none());
        assert!(!r1.toml_section.contains("quadratic"));
    }
}
