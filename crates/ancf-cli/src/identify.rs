//! `ancf identify flexural | chambers`: section parameters from bench tests (paper §IV).
//!
//! The numerics are [`ancf_core::identify`]; this module reads the CSV files, checks their
//! columns (a column named in another unit, `deflection_mm` or `angle_rad`, is refused with
//! the unit it should have), and reports the fit as text, JSON or a `[[section]]` snippet for
//! a robot file.
//!
//! CSV format: a header line naming the columns (any order, extra columns ignored), then one
//! test per line; blank lines and lines starting with `#` are skipped. Rows in messages are
//! the data rows counted from 1, and the file's line number is given too.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use ancf_core::identify::{
    fit_chambers, fit_chambers_model, student_t_975, BendingTest, Cantilever, ChamberFits,
    FlexuralFit, IdentifyError, LoadingTest,
};
use ancf_core::DEFAULT_NODE_CAPACITY;
use anyhow::{anyhow, bail, Context, Result};
use clap::{ArgGroup, Args, Subcommand};
use serde_json::{json, Value};

/// Chamber coefficients written into a flexural snippet when none are given: the paper's
/// section 1 (a placeholder, marked as such in the snippet).
const PLACEHOLDER_COEFFICIENTS_M3: [f64; 2] = [1.23e-6, -1.36e-6];
/// The paper's pressure limit, kPa (snippet default).
const DEFAULT_MAX_PRESSURE_KPA: f64 = 200.0;
/// The built-in robot's density assumption, kg/m (chambers snippet default).
const DEFAULT_DENSITY_KG_M: f64 = 0.5;

/// `ancf identify`.
#[derive(Args, Debug)]
pub struct IdentifyArgs {
    #[command(subcommand)]
    command: IdentifyCommand,
}

#[derive(Subcommand, Debug)]
enum IdentifyCommand {
    /// EI of a section from static loading tests: clamped horizontally, own weight plus a tip
    /// mass, measured vertical tip deflection (negative downwards).
    Flexural(FlexuralArgs),
    /// Chamber coefficients S_j from horizontal bending tests (M = EI θ / L, linear fit per
    /// chamber through the origin).
    Chambers(ChambersArgs),
}

/// `ancf identify flexural`.
#[derive(Args, Debug)]
#[command(group(ArgGroup::new("data").required(true).args(["tip_mass_kg", "tests"])))]
pub struct FlexuralArgs {
    /// Flexible length of the section, m.
    #[arg(long, value_name = "L")]
    length_m: f64,
    /// Mass per unit length of the section, kg/m.
    #[arg(long, value_name = "RHO")]
    linear_density_kg_m: f64,
    /// Tip mass of a single test, kg (with --deflection-m).
    #[arg(
        long,
        value_name = "M",
        requires = "deflection_m",
        conflicts_with = "tests"
    )]
    tip_mass_kg: Option<f64>,
    /// Measured vertical tip deflection of the single test, m, negative downwards.
    #[arg(
        long,
        value_name = "Y",
        allow_hyphen_values = true,
        requires = "tip_mass_kg"
    )]
    deflection_m: Option<f64>,
    /// Several tests: a CSV with columns tip_mass_kg,deflection_m (least squares over all).
    #[arg(long, value_name = "FILE.csv")]
    tests: Option<PathBuf>,
    /// Elements of the model; use the robot file's count so that the EI suits it.
    #[arg(long, value_name = "N", default_value_t = 4)]
    elements: usize,
    /// Axial rigidity, N (default: the core's rule 700 EI / l², scaled with each EI tried).
    #[arg(long, value_name = "EA")]
    ea_n: Option<f64>,
    /// Chamber coefficients for the --toml snippet, m³ (default: the paper's, marked as a
    /// placeholder).
    #[arg(
        long,
        value_name = "S1,S2",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    chamber_coefficients_m3: Option<Vec<f64>>,
    /// Print only a `[[section]]` snippet for a robot file.
    #[arg(long, conflicts_with = "json")]
    toml: bool,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    json: bool,
}

/// `ancf identify chambers`.
#[derive(Args, Debug)]
pub struct ChambersArgs {
    /// Flexural rigidity of the section (e.g. from `ancf identify flexural`), N·m².
    #[arg(long, value_name = "EI")]
    ei_n_m2: f64,
    /// Flexible length of the section, m.
    #[arg(long, value_name = "L")]
    length_m: f64,
    /// The bending tests: a CSV with columns chamber,pressure_kpa,angle_deg (chamber 1 or 2;
    /// gauge pressure; total bending angle, counter-clockwise positive).
    #[arg(long, value_name = "FILE.csv")]
    data: PathBuf,
    /// Linear density for the --toml snippet, kg/m (default 0.5, the built-in assumption).
    #[arg(long, value_name = "RHO")]
    linear_density_kg_m: Option<f64>,
    /// Elements for the --toml snippet (and the model of `--torque-from model`).
    #[arg(long, value_name = "N", default_value_t = 4)]
    elements: usize,
    /// How a bending angle becomes a torque: `arc`, `M = EI θ / L` (paper eq. 37, an exact
    /// inextensible arc), or `model`, inverting the forward model itself (`--elements`,
    /// `--ea-n`), so that S suits that model exactly (they differ by ~3e-4 with 4 elements).
    #[arg(long, value_name = "HOW", default_value = "arc", value_parser = ["arc", "model"])]
    torque_from: String,
    /// Axial rigidity of the model for `--torque-from model`, N (default: the core's rule).
    #[arg(long, value_name = "EA")]
    ea_n: Option<f64>,
    /// Pressure limit for the --toml snippet, kPa.
    #[arg(long, value_name = "P", default_value_t = DEFAULT_MAX_PRESSURE_KPA)]
    max_pressure_kpa: f64,
    /// Print only a `[[section]]` snippet for a robot file.
    #[arg(long, conflicts_with = "json")]
    toml: bool,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    json: bool,
}

/// Runs `ancf identify …`.
pub fn run(args: IdentifyArgs) -> Result<()> {
    match args.command {
        IdentifyCommand::Flexural(a) => run_flexural(a),
        IdentifyCommand::Chambers(a) => run_chambers(a),
    }
}

fn run_flexural(a: FlexuralArgs) -> Result<()> {
    let (tests, source) = match (&a.tests, a.tip_mass_kg, a.deflection_m) {
        (Some(path), _, _) => (read_loading_tests(path)?, Some(path.clone())),
        (None, Some(m), Some(y)) => (
            vec![LoadingTest {
                tip_mass_kg: m,
                deflection_m: y,
            }],
            None,
        ),
        _ => bail!("give --tip-mass-kg with --deflection-m, or --tests FILE.csv"),
    };
    let mut rig = Cantilever::new(a.length_m, a.linear_density_kg_m).with_elements(a.elements);
    rig.ea_n = a.ea_n;
    let report = flexural(&rig, &tests)
        .map_err(|e| locate(e, source.as_deref(), &data_lines(source.as_deref())))?;
    let coefficients = match &a.chamber_coefficients_m3 {
        Some(s) => {
            if s.is_empty() || s.len() > 2 || s.iter().any(|v| !v.is_finite()) {
                bail!("--chamber-coefficients-m3 takes 1 or 2 finite values");
            }
            Some(s.clone())
        }
        None => None,
    };
    let snippet = report.toml_section(coefficients.as_deref());
    if a.toml {
        emit(&snippet)
    } else if a.json {
        let mut v = report.to_json();
        v["toml_section"] = Value::String(snippet);
        emit(&format!("{v}\n"))
    } else {
        emit(&format!("{}\n{snippet}", report.to_text()))
    }
}

fn run_chambers(a: ChambersArgs) -> Result<()> {
    let tests = read_bending_tests(&a.data)?;
    let fitted = if a.torque_from == "model" {
        let mut scratch = tests.clone();
        fit_chambers_model::<DEFAULT_NODE_CAPACITY>(
            a.ei_n_m2,
            a.length_m,
            a.elements,
            a.ea_n,
            &tests,
            &mut scratch,
        )
    } else {
        fit_chambers(a.ei_n_m2, a.length_m, &tests)
    };
    let fits = fitted.map_err(|e| locate(e, Some(&a.data), &data_lines(Some(&a.data))))?;
    let report = ChambersReport {
        ei_n_m2: a.ei_n_m2,
        length_m: a.length_m,
        tests,
        fits,
    };
    if let Some(rho) = a.linear_density_kg_m {
        if !(rho.is_finite() && rho >= 0.0) {
            bail!("--linear-density-kg-m must be finite and not negative (got {rho})");
        }
    }
    let snippet = report.toml_section(a.linear_density_kg_m, a.elements, a.max_pressure_kpa);
    if a.toml {
        emit(&snippet)
    } else if a.json {
        let mut v = report.to_json();
        v["toml_section"] = Value::String(snippet);
        emit(&format!("{v}\n"))
    } else {
        emit(&format!("{}\n{snippet}", report.to_text()))
    }
}

/// A flexural identification and what it is based on.
#[derive(Clone, Debug)]
pub struct FlexuralReport {
    /// The rig.
    pub rig: Cantilever,
    /// The tests.
    pub tests: Vec<LoadingTest>,
    /// The model deflection of each test at the identified EI, m.
    pub model_m: Vec<f64>,
    /// The fit.
    pub fit: FlexuralFit,
}

/// Identifies EI and evaluates the model at it for each test.
pub fn flexural(rig: &Cantilever, tests: &[LoadingTest]) -> Result<FlexuralReport, IdentifyError> {
    let fit = rig.fit_ei::<DEFAULT_NODE_CAPACITY>(tests)?;
    let model_m = tests
        .iter()
        .map(|t| rig.deflection_m::<DEFAULT_NODE_CAPACITY>(fit.ei_n_m2, t.tip_mass_kg))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(FlexuralReport {
        rig: *rig,
        tests: tests.to_vec(),
        model_m,
        fit,
    })
}

impl FlexuralReport {
    /// `EI` change per 1 mm of deflection error, N·m².
    pub fn ei_per_mm_n_m2(&self) -> f64 {
        self.fit.ei_per_deflection_n_m2_per_m * 1e-3
    }

    /// The JSON report: `ei_n_m2`, `residual_m` (RMS) and the details.
    pub fn to_json(&self) -> Value {
        let f = &self.fit;
        let rows: Vec<Value> = self
            .tests
            .iter()
            .zip(&self.model_m)
            .map(|(t, m)| {
                json!({
                    "tip_mass_kg": t.tip_mass_kg,
                    "deflection_m": t.deflection_m,
                    "model_deflection_m": m,
                    "residual_m": m - t.deflection_m,
                })
            })
            .collect();
        json!({
            "ei_n_m2": f.ei_n_m2,
            "residual_m": f.rms_residual_m,
            "max_residual_m": f.max_residual_m,
            "std_error_n_m2": f.std_error_n_m2,
            "ci95_n_m2": f.ci95_n_m2().map(|(a, b)| vec![a, b]),
            "ei_per_mm_n_m2": self.ei_per_mm_n_m2(),
            "tests": rows,
            "length_m": self.rig.length_m,
            "linear_density_kg_m": self.rig.linear_density_kg_m,
            "elements": self.rig.elements,
            "ea_n": self.rig.ea_n,
            "gravity_m_s2": self.rig.gravity_m_s2,
            "solves": f.solves,
        })
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let f = &self.fit;
        let r = &self.rig;
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "rig        cantilever clamped horizontally: L = {} m, {} kg/m, {} elements, EA {}",
                r.length_m,
                r.linear_density_kg_m,
                r.elements,
                match r.ea_n {
                    Some(ea) => format!("{ea} N"),
                    None => "700 EI/l² (default rule)".into(),
                }
            )?;
            let how = if f.tests == 1 {
                "root of the model deflection (Brent in ln EI, 1e-12)"
            } else {
                "least squares over the tests (Gauss-Newton in ln EI)"
            };
            writeln!(o, "method     {how}, {} forward solves", f.solves)?;
            writeln!(o, "EI         {:.6e} N·m²", f.ei_n_m2)?;
            let per_mm = self.ei_per_mm_n_m2();
            match (f.std_error_n_m2, f.ci95_n_m2()) {
                (Some(se), Some((lo, hi))) => {
                    writeln!(
                        o,
                        "           standard error {se:.3e} N·m² ({:.2} %), 95 % interval [{lo:.6e}, {hi:.6e}] (t = {:.3}, {} dof)",
                        100.0 * se / f.ei_n_m2,
                        student_t_975(f.tests - 1),
                        f.tests - 1
                    )?;
                }
                _ => writeln!(
                    o,
                    "           one test, no residual to judge it by: 1 mm of deflection error moves EI by {per_mm:.3e} N·m² ({:.2} %)",
                    100.0 * per_mm / f.ei_n_m2
                )?,
            }
            writeln!(
                o,
                "residual   RMS {:.3e} m, largest {:.3e} m (model - measured)",
                f.rms_residual_m, f.max_residual_m
            )?;
            writeln!(
                o,
                "  {:>4}  {:>12}  {:>14}  {:>14}  {:>12}",
                "test", "tip mass [g]", "measured [mm]", "model [mm]", "resid. [mm]"
            )?;
            for (i, (t, m)) in self.tests.iter().zip(&self.model_m).enumerate() {
                writeln!(
                    o,
                    "  {:>4}  {:>12.3}  {:>14.4}  {:>14.4}  {:>12.4}",
                    i + 1,
                    t.tip_mass_kg * 1e3,
                    t.deflection_m * 1e3,
                    m * 1e3,
                    (m - t.deflection_m) * 1e3
                )?;
            }
            Ok(())
        })();
        o
    }

    /// A `[[section]]` table for a robot file with the identified EI; chamber coefficients
    /// from `coefficients` or the paper's as a marked placeholder.
    pub fn toml_section(&self, coefficients: Option<&[f64]>) -> String {
        let f = &self.fit;
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "# From `ancf identify flexural`: {} loading test(s), {} elements, EI = {:.6e} N·m²{}.",
                f.tests,
                self.rig.elements,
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
        o
    }
}

/// A chamber identification and its data.
#[derive(Clone, Debug)]
pub struct ChambersReport {
    /// The EI used, N·m².
    pub ei_n_m2: f64,
    /// The length used, m.
    pub length_m: f64,
    /// The tests.
    pub tests: Vec<BendingTest>,
    /// The fits.
    pub fits: ChamberFits,
}

impl ChambersReport {
    /// The JSON report: `chamber_coefficients_m3`, `r_squared` and the details, one entry per
    /// chamber (chamber 1 first).
    pub fn to_json(&self) -> Value {
        let fits = self.fits.fits();
        let residuals: Vec<Value> = self
            .tests
            .iter()
            .map(|t| {
                let f = fits.iter().find(|f| f.chamber == t.chamber);
                let fitted = f.map_or(f64::NAN, |f| f.angle_deg_at(t.pressure_kpa));
                json!({
                    "chamber": t.chamber,
                    "pressure_kpa": t.pressure_kpa,
                    "angle_deg": t.angle_deg,
                    "fitted_angle_deg": fitted,
                    "residual_deg": t.angle_deg - fitted,
                })
            })
            .collect();
        json!({
            "chamber_coefficients_m3": fits.iter().map(|f| f.coefficient_m3).collect::<Vec<_>>(),
            "r_squared": fits.iter().map(|f| f.r_squared).collect::<Vec<_>>(),
            "std_error_m3": fits.iter().map(|f| f.std_error_m3).collect::<Vec<_>>(),
            "ci95_m3": fits.iter().map(|f| { let (a, b) = f.ci95_m3(); vec![a, b] }).collect::<Vec<_>>(),
            "points": fits.iter().map(|f| f.points).collect::<Vec<_>>(),
            "rms_residual_deg": fits.iter().map(|f| f.rms_residual_deg).collect::<Vec<_>>(),
            "max_residual_deg": fits.iter().map(|f| f.max_residual_deg).collect::<Vec<_>>(),
            "rms_residual_n_m": fits.iter().map(|f| f.rms_residual_n_m).collect::<Vec<_>>(),
            "with_intercept": fits.iter().map(|f| match f.with_intercept {
                Some(i) => json!({
                    "slope_m3": i.slope_m3,
                    "intercept_n_m": i.intercept_n_m,
                    "r_squared": i.r_squared,
                    "slope_std_error_m3": i.slope_std_error_m3,
                    "intercept_std_error_n_m": i.intercept_std_error_n_m,
                }),
                None => Value::Null,
            }).collect::<Vec<_>>(),
            "residuals": residuals,
            "ei_n_m2": self.ei_n_m2,
            "length_m": self.length_m,
        })
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            writeln!(
                o,
                "model      M = EI θ / L (constant curvature, paper eq. 37) with EI = {} N·m², L = {} m; M = S_j P fitted through the origin",
                self.ei_n_m2, self.length_m
            )?;
            for f in self.fits.fits() {
                let (lo, hi) = f.ci95_m3();
                writeln!(
                    o,
                    "chamber {}  S = {:+.6e} m³ ± {:.2e} (standard error, {:.2} %), 95 % interval [{lo:+.6e}, {hi:+.6e}]",
                    f.chamber,
                    f.coefficient_m3,
                    f.std_error_m3,
                    100.0 * f.std_error_m3 / f.coefficient_m3.abs()
                )?;
                writeln!(
                    o,
                    "           R² = {:.6} (uncentred), {} tests up to {} kPa, angle residuals RMS {:.3}°, largest {:.3}°",
                    f.r_squared, f.points, f.max_pressure_kpa, f.rms_residual_deg, f.max_residual_deg
                )?;
                if let Some(i) = f.with_intercept {
                    writeln!(
                        o,
                        "           with intercept (diagnostic): S = {:+.6e} m³, M0 = {:+.3e} N·m ({:+.2}° of bend), R² = {:.6}",
                        i.slope_m3,
                        i.intercept_n_m,
                        (i.intercept_n_m * self.length_m / self.ei_n_m2).to_degrees(),
                        i.r_squared
                    )?;
                }
            }
            writeln!(
                o,
                "  {:>7}  {:>14}  {:>11}  {:>11}  {:>11}",
                "chamber", "pressure [kPa]", "angle [°]", "fitted [°]", "resid. [°]"
            )?;
            for t in &self.tests {
                let f = self.fits.fits().iter().find(|f| f.chamber == t.chamber);
                let fitted = f.map_or(f64::NAN, |f| f.angle_deg_at(t.pressure_kpa));
                writeln!(
                    o,
                    "  {:>7}  {:>14.2}  {:>11.3}  {:>11.3}  {:>11.3}",
                    t.chamber,
                    t.pressure_kpa,
                    t.angle_deg,
                    fitted,
                    t.angle_deg - fitted
                )?;
            }
            Ok(())
        })();
        o
    }

    /// A `[[section]]` table for a robot file with the identified coefficients.
    pub fn toml_section(
        &self,
        density: Option<f64>,
        elements: usize,
        max_pressure_kpa: f64,
    ) -> String {
        let mut o = String::new();
        let _ = (|| -> std::fmt::Result {
            let fits = self.fits.fits();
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
            let s: Vec<f64> = fits.iter().map(|f| f.coefficient_m3).collect();
            writeln!(o, "chamber_coefficients_m3 = [{}]", join_num(&s))?;
            writeln!(o, "max_pressure_kpa = {}", num(max_pressure_kpa))?;
            Ok(())
        })();
        o
    }
}

/// Shortest round-trip float, valid TOML.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn join_num(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}

/// The data row an identification error refers to, 0-based.
fn error_row(e: &IdentifyError) -> Option<usize> {
    match *e {
        IdentifyError::NotFinite { index, .. }
        | IdentifyError::InvalidValue { index, .. }
        | IdentifyError::ImpossibleDeflection { index, .. }
        | IdentifyError::UnknownChamber { index, .. } => Some(index),
        IdentifyError::SuspectedUnits { index, .. } => index,
        IdentifyError::NonMonotone { heavier, .. } => Some(heavier),
        _ => None,
    }
}

/// The core's message, with the file and the line of the row it names.
fn locate(e: IdentifyError, path: Option<&Path>, lines: &[usize]) -> anyhow::Error {
    let line = error_row(&e).and_then(|r| lines.get(r).copied());
    match (path, line) {
        (Some(p), Some(l)) => anyhow!("{}:{l}: {e}", p.display()),
        (Some(p), None) => anyhow!("{}: {e}", p.display()),
        (None, _) => anyhow!("{e}"),
    }
}

/// Line numbers of the data rows of a CSV (re-read for messages only).
fn data_lines(path: Option<&Path>) -> Vec<usize> {
    let Some(p) = path else { return Vec::new() };
    let Ok(text) = std::fs::read_to_string(p) else {
        return Vec::new();
    };
    let mut lines = Vec::new();
    let mut header = false;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if !header {
            header = true;
            continue;
        }
        lines.push(i + 1);
    }
    lines
}

/// The quantities a column may be given as, with the unit the format wants and others a
/// user might write: a column in another unit is refused by name (mixed units).
const UNIT_ALTERNATIVES: [(&str, &str, &[&str]); 5] = [
    ("tip_mass", "kg", &["g", "mg", "lb"]),
    ("deflection", "m", &["mm", "cm", "um", "in"]),
    ("pressure", "kpa", &["pa", "mpa", "bar", "mbar", "psi"]),
    ("angle", "deg", &["rad", "mrad"]),
    ("chamber", "", &[]),
];

/// Reads the numeric columns `wanted` of a CSV: one vector per data row, in `wanted` order.
fn read_csv(path: &Path, wanted: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut rows = Vec::new();
    let mut columns: Option<Vec<usize>> = None;
    let mut width = 0;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t.split(',').map(str::trim).collect();
        let Some(cols) = &columns else {
            let names: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
            let mut idx = Vec::new();
            for w in wanted {
                match names.iter().position(|n| n == w) {
                    Some(k) => idx.push(k),
                    None => bail!("{}", missing_column(path, w, &names)),
                }
            }
            width = fields.len();
            columns = Some(idx);
            continue;
        };
        if fields.len() != width {
            bail!(
                "{}:{}: {} fields, but the header has {width}",
                path.display(),
                i + 1,
                fields.len()
            );
        }
        let mut row = Vec::with_capacity(wanted.len());
        for (w, &k) in wanted.iter().zip(cols) {
            let v: f64 = fields[k].parse().map_err(|_| {
                anyhow!(
                    "{}:{}: {w} = {:?} is not a number",
                    path.display(),
                    i + 1,
                    fields[k]
                )
            })?;
            row.push(v);
        }
        rows.push(row);
    }
    if columns.is_none() {
        bail!(
            "{}: empty file: expected a header line {}",
            path.display(),
            wanted.join(",")
        );
    }
    Ok(rows)
}

fn missing_column(path: &Path, wanted: &str, names: &[String]) -> String {
    for (stem, unit, others) in UNIT_ALTERNATIVES {
        let expected = if unit.is_empty() {
            stem.to_string()
        } else {
            format!("{stem}_{unit}")
        };
        if expected != wanted {
            continue;
        }
        for o in others {
            let alt = format!("{stem}_{o}");
            if names.contains(&alt) {
                return format!(
                    "{}: column {alt} is in other units than the format's {wanted}: convert it to {unit} (mixed units are refused rather than guessed)",
                    path.display()
                );
            }
        }
    }
    format!(
        "{}: no column {wanted} in the header (found: {})",
        path.display(),
        names.join(",")
    )
}

/// Reads loading tests: columns `tip_mass_kg,deflection_m`.
pub fn read_loading_tests(path: &Path) -> Result<Vec<LoadingTest>> {
    Ok(read_csv(path, &["tip_mass_kg", "deflection_m"])?
        .into_iter()
        .map(|r| LoadingTest {
            tip_mass_kg: r[0],
            deflection_m: r[1],
        })
        .collect())
}

/// Reads bending tests: columns `chamber,pressure_kpa,angle_deg`.
pub fn read_bending_tests(path: &Path) -> Result<Vec<BendingTest>> {
    let rows = read_csv(path, &["chamber", "pressure_kpa", "angle_deg"])?;
    let lines = data_lines(Some(path));
    rows.into_iter()
        .enumerate()
        .map(|(i, r)| {
            let c = r[0];
            if !(c.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&c)) {
                bail!(
                    "{}:{}: chamber {c} is not a chamber number; chambers are numbered 1 and 2",
                    path.display(),
                    lines.get(i).copied().unwrap_or(0)
                );
            }
            Ok(BendingTest {
                chamber: c as u32,
                pressure_kpa: r[1],
                angle_deg: r[2],
            })
        })
        .collect()
}

fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}
