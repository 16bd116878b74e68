//! `ancf identify flexural | chambers`: section parameters from bench tests (paper §IV).
//!
//! The fits, their JSON reports and the `[[section]]` snippets are `ancf_report::identify`
//! (over [`ancf_core::identify`]), which also reads the CSV files and checks their columns
//! (a column named in another unit, `deflection_mm` or `angle_rad`, is refused with the unit
//! it should have); this module adds the flags and the text reports.
//!
//! CSV format: a header line naming the columns (any order, extra columns ignored), then one
//! test per line; blank lines and lines starting with `#` are skipped. A message about a test
//! names the file and its line.

use std::fmt::Write as _;
use std::path::PathBuf;

use ancf_core::identify::{student_t_975, Cantilever, LoadingTest};
use ancf_report::csv::{count, Table};
use ancf_report::identify::{
    identify_chambers, identify_flexural, read_bending_tests, read_loading_tests, Chambers,
    ChambersRequest, Flexural, FlexuralRequest, TorqueFrom, DEFAULT_ELEMENTS,
    DEFAULT_MAX_PRESSURE_KPA,
};
use ancf_report::Names;
use anyhow::{bail, Result};
use clap::{ArgGroup, Args, Subcommand};

use crate::common::{emit, json_line, trim};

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
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    length_m: f64,
    /// Mass per unit length of the section, kg/m.
    #[arg(long, value_name = "RHO", allow_hyphen_values = true)]
    linear_density_kg_m: f64,
    /// Tip mass of a single test, kg (with --deflection-m).
    #[arg(
        long,
        value_name = "M",
        allow_hyphen_values = true,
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
    #[arg(long, value_name = "N", default_value_t = DEFAULT_ELEMENTS, allow_hyphen_values = true)]
    elements: usize,
    /// Axial rigidity, N (default: the core's rule 700 EI / l², scaled with each EI tried).
    #[arg(long, value_name = "EA", allow_hyphen_values = true)]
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
    /// The units have been checked: skip the unit heuristics for all columns (suspected
    /// deflections in millimetres, tip masses in grams), e.g. for real small-bend tests.
    #[arg(long)]
    units_checked: bool,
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
    #[arg(long, value_name = "EI", allow_hyphen_values = true)]
    ei_n_m2: f64,
    /// Flexible length of the section, m.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    length_m: f64,
    /// The bending tests: a CSV with columns chamber,pressure_kpa,angle_deg (chamber 1 or 2;
    /// gauge pressure; total bending angle, counter-clockwise positive).
    #[arg(long, value_name = "FILE.csv")]
    data: PathBuf,
    /// Linear density for the --toml snippet, kg/m (default 0.5, the built-in assumption).
    #[arg(long, value_name = "RHO", allow_hyphen_values = true)]
    linear_density_kg_m: Option<f64>,
    /// Elements for the --toml snippet (and the model of `--torque-from model`).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_ELEMENTS, allow_hyphen_values = true)]
    elements: usize,
    /// How a bending angle becomes a torque: `arc`, `M = EI θ / L` (paper eq. 37, an exact
    /// inextensible arc), or `model`, inverting the forward model itself (`--elements`,
    /// `--ea-n`), so that S suits that model exactly (they differ by ~3e-4 with 4 elements).
    #[arg(long, value_name = "HOW", default_value = "arc", value_parser = ["arc", "model"])]
    torque_from: String,
    /// Axial rigidity of the model for `--torque-from model`, N (default: the core's rule).
    #[arg(long, value_name = "EA", allow_hyphen_values = true)]
    ea_n: Option<f64>,
    /// Pressure limit for the --toml snippet, kPa.
    #[arg(
        long,
        value_name = "P",
        default_value_t = DEFAULT_MAX_PRESSURE_KPA,
        allow_hyphen_values = true
    )]
    max_pressure_kpa: f64,
    /// Degree of the chamber curve M = 1000·p·(S + Q·p + C·p²), p in kPa: 1 fits S
    /// (chamber_coefficients_m3), 2 adds Q (chamber_quadratic_m3_per_kpa), 3 adds C
    /// (chamber_cubic_m3_per_kpa2).
    #[arg(long, value_name = "D", default_value_t = 1, allow_hyphen_values = true, value_parser = clap::value_parser!(u8).range(1..=3))]
    degree: u8,
    /// The units have been checked: skip the unit heuristics for all columns (suspected
    /// pressures in pascals or megapascals, angles in radians), e.g. for real small-bend tests.
    #[arg(long)]
    units_checked: bool,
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
        (Some(path), _, _) => {
            let (tests, source) =
                read_loading_tests(&Table::read_expecting(path, "tip_mass_kg,deflection_m")?)?;
            (tests, Some(source))
        }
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
    rig.units_checked = a.units_checked;
    let fit = identify_flexural(&FlexuralRequest {
        rig,
        tests,
        source,
        names: Names::Flags,
    })?;
    let snippet = fit.toml_section(a.chamber_coefficients_m3.as_deref(), Names::Flags)?;
    if a.toml {
        emit(&snippet)
    } else if a.json {
        emit(&json_line(&fit.report(snippet))?)
    } else {
        emit(&format!("{}\n{snippet}", flexural_text(&fit)))
    }
}

fn run_chambers(a: ChambersArgs) -> Result<()> {
    let (tests, source) = read_bending_tests(&Table::read_expecting(
        &a.data,
        "chamber,pressure_kpa,angle_deg",
    )?)?;
    let torque_from = TorqueFrom::parse(&a.torque_from, a.elements, a.ea_n, Names::Flags)?;
    let fit = identify_chambers(&ChambersRequest {
        ei_n_m2: a.ei_n_m2,
        length_m: a.length_m,
        tests,
        torque_from,
        source: Some(source),
        degree: usize::from(a.degree),
        units_checked: a.units_checked,
        names: Names::Flags,
    })?;
    let snippet = fit.toml_section(
        a.linear_density_kg_m,
        a.elements,
        a.max_pressure_kpa,
        Names::Flags,
    )?;
    if a.toml {
        emit(&snippet)
    } else if a.json {
        emit(&json_line(&fit.report(snippet))?)
    } else {
        emit(&format!("{}\n{snippet}", chambers_text(&fit)))
    }
}

/// The human-readable report.
fn flexural_text(fit: &Flexural) -> String {
    let f = &fit.fit;
    let r = &fit.rig;
    let mut o = String::new();
    let _ = (|| -> std::fmt::Result {
        writeln!(
            o,
            "rig        cantilever clamped horizontally: L = {} mm, {} kg/m, {}, EA {}",
            trim(r.length_m * 1e3, 3),
            r.linear_density_kg_m,
            count(r.elements, "element"),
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
        writeln!(o, "method     {how}, {}", count(f.solves, "forward solve"))?;
        writeln!(o, "EI         {:.6e} N·m²", f.ei_n_m2)?;
        let per_mm = fit.ei_per_mm_n_m2();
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
            "residual   RMS {:.3e} mm, largest {:.3e} mm (model - measured)",
            f.rms_residual_m * 1e3,
            f.max_residual_m * 1e3
        )?;
        writeln!(
            o,
            "  {:>4}  {:>12}  {:>14}  {:>14}  {:>12}",
            "test", "tip mass [g]", "measured [mm]", "model [mm]", "resid. [mm]"
        )?;
        // A residual that rounds to zero is printed 0.0000, not -0.0000.
        let unsigned_zero = |v: f64| if (v * 1e4).round() == 0.0 { 0.0 } else { v };
        for (i, (t, m)) in fit.tests.iter().zip(&fit.model_m).enumerate() {
            writeln!(
                o,
                "  {:>4}  {:>12.3}  {:>14.4}  {:>14.4}  {:>12.4}",
                i + 1,
                t.tip_mass_kg * 1e3,
                t.deflection_m * 1e3,
                m * 1e3,
                unsigned_zero((m - t.deflection_m) * 1e3)
            )?;
        }
        Ok(())
    })();
    o
}

/// The human-readable report.
fn chambers_text(fit: &Chambers) -> String {
    let mut o = String::new();
    let _ = (|| -> std::fmt::Result {
        let curve = match fit.fits.degree() {
            1 => "M = S_j P",
            2 => "M = 1000·p·(S_j + Q_j·p) (p in kPa)",
            _ => "M = 1000·p·(S_j + Q_j·p + C_j·p²) (p in kPa)",
        };
        writeln!(
            o,
            "model      M = EI θ / L (constant curvature, paper eq. 37) with EI = {} N·m², L = {} m; {curve} fitted through the origin",
            fit.ei_n_m2, fit.length_m
        )?;
        for f in fit.fits.fits() {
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
            if f.degree > 1 {
                let [(ql, qh), (cl, ch)] = f.ci95_curve();
                writeln!(
                    o,
                    "           chamber_quadratic_m3_per_kpa Q = {:+.6e} ± {:.2e}, 95 % interval [{ql:+.6e}, {qh:+.6e}]",
                    f.quadratic_m3_per_kpa, f.quadratic_std_error_m3_per_kpa
                )?;
                if f.degree > 2 {
                    writeln!(
                        o,
                        "           chamber_cubic_m3_per_kpa2 C = {:+.6e} ± {:.2e}, 95 % interval [{cl:+.6e}, {ch:+.6e}]",
                        f.cubic_m3_per_kpa2, f.cubic_std_error_m3_per_kpa2
                    )?;
                }
            }
            if let Some(i) = f.with_intercept {
                writeln!(
                    o,
                    "           with intercept (diagnostic): S = {:+.6e} m³, M0 = {:+.3e} N·m ({:+.2}° of bend), R² = {:.6}",
                    i.slope_m3,
                    i.intercept_n_m,
                    (i.intercept_n_m * fit.length_m / fit.ei_n_m2).to_degrees(),
                    i.r_squared
                )?;
            }
        }
        writeln!(
            o,
            "  {:>7}  {:>14}  {:>11}  {:>11}  {:>11}",
            "chamber", "pressure [kPa]", "angle [°]", "fitted [°]", "resid. [°]"
        )?;
        for (t, fitted) in fit.tests.iter().zip(fit.fitted_angles_deg()) {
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
