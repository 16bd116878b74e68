//! Section parameters from bench tests (`ancf identify flexural | chambers`, Python
//! `identify_flexural`, `identify_chambers`; paper §IV): the fits of `ancf_core::identify`,
//! their reports and the `[[section]]` snippets for a robot file.
//!
//! Tests come as columns (Python) or as a CSV table ([`read_loading_tests`],
//! [`read_bending_tests`]); an error about a test names its row, and with a table, the file
//! and line.

use ancf_core::identify::IdentifyError;

use crate::error::{Error, Result};
use crate::input::Names;

mod chambers;
mod flexural;
mod tables;

pub use chambers::{
    bending_test, bending_tests, identify_chambers, BendingTestReport, Chambers, ChambersReport,
    ChambersRequest, InterceptReport, TorqueFrom,
};
pub use flexural::{
    identify_flexural, loading_tests, Flexural, FlexuralReport, FlexuralRequest, LoadingTestReport,
};
pub use tables::{read_bending_tests, read_loading_tests};

/// Chamber coefficients written into a flexural snippet when none are given: the paper's
/// section 1 (a placeholder, marked as such in the snippet).
pub const PLACEHOLDER_COEFFICIENTS_M3: [f64; 2] = [1.23e-6, -1.36e-6];
/// The snippets' default pressure limit, kPa (the paper's).
pub const DEFAULT_MAX_PRESSURE_KPA: f64 = 200.0;
/// The chambers snippet's default linear density, kg/m (the built-in robot's assumption).
pub const DEFAULT_DENSITY_KG_M: f64 = 0.5;
/// Elements of the identification model and of the snippets by default.
pub const DEFAULT_ELEMENTS: usize = 4;

/// Where tests came from, for messages: a file and the line of each test (data row).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TestSource {
    /// The file, as given.
    pub label: String,
    /// 1-based line of each test, in order.
    pub lines: Vec<usize>,
}

/// The test an identification error refers to, 0-based.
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

/// The core's message, with the file and the line of the test it names.
fn locate(e: IdentifyError, source: Option<&TestSource>) -> Error {
    let line = error_row(&e).and_then(|r| source.and_then(|s| s.lines.get(r).copied()));
    let error = Error::from(e);
    match (source, line) {
        (Some(s), Some(l)) => error.context(&format!("{}:{l}", s.label)),
        (Some(s), None) => error.context(&s.label),
        (None, _) => error,
    }
}

/// [`locate`], and a suspected-units refusal also says how to overrule it when the units
/// are right after all (`--units-checked`, Python `units_checked=True`).
fn locate_units(e: IdentifyError, source: Option<&TestSource>, names: Names) -> Error {
    let suspected = matches!(e, IdentifyError::SuspectedUnits { .. });
    let mut error = locate(e, source);
    if suspected {
        let how = match names {
            Names::Flags => names.of("units_checked"),
            Names::Keys => "units_checked=True".to_string(),
        };
        error.message = format!("{} (if the units are right, pass {how})", error.message);
    }
    error
}

/// The name of column `key` of test `index` (0-based) in a message: `file:line: row N: key`
/// with a file, else `row N: key`, as the fits' own messages are located.
fn row_key(source: Option<&TestSource>, index: usize, key: &str) -> String {
    let row = format!("row {}: {key}", index + 1);
    match source.and_then(|s| s.lines.get(index).map(|l| (s, l))) {
        Some((s, l)) => format!("{}:{l}: {row}", s.label),
        None => match source {
            Some(s) => format!("{}: {row}", s.label),
            None => row,
        },
    }
}

/// Elements of a one-section identification model (and of its snippet): at least 1 and at
/// most the solver's node capacity allows, checked before any solve.
fn check_elements(elements: usize, names: Names) -> Result<()> {
    let max = ancf_robot_file::MAX_NODES - 1;
    if elements > max {
        return Err(Error::invalid(format!(
            "{} = {elements} is outside 1 to {max}: the solver has room for {} nodes",
            names.of("elements"),
            ancf_robot_file::MAX_NODES
        )));
    }
    Ok(())
}

/// An explicit axial rigidity within the robot file's range around the default rule
/// `700 EI / l²` at `ei_n_m2` (N), so that a snippet with it loads; a non-finite or
/// non-positive one is left to the core's message.
fn check_ea(
    ea_n: Option<f64>,
    length_m: f64,
    elements: usize,
    ei_n_m2: f64,
    names: Names,
) -> Result<()> {
    let Some(ea) = ea_n else { return Ok(()) };
    if !(ea.is_finite() && ea > 0.0) {
        return Err(Error::invalid(format!(
            "{} must be positive and finite (got {})",
            names.of("ea_n"),
            crate::input::num(ea)
        )));
    }
    let default = ancf_robot_file::default_ea_n(length_m, elements, ei_n_m2);
    let (lo, hi) = ancf_robot_file::EA_FACTOR_RANGE;
    within(
        &names.of("ea_n"),
        ea,
        default * lo,
        default * hi,
        &format!(
            "N; 1e-3 to 1e4 times the default 700 EI / l² = {} N at EI = {} N·m²",
            short(default),
            short(ei_n_m2)
        ),
    )
}

/// A snippet is only handed out if it loads as a robot file (with the defaults of a file
/// without `gravity_m_s2` and `[base]`).
fn check_snippet(snippet: &str) -> Result<()> {
    ancf_robot_file::parse_robot(snippet)
        .map(|_| ())
        .map_err(|e| {
            let e = e.to_string();
            Error::invalid(format!(
                "the [[section]] snippet would not load as a robot file: {}",
                e.strip_prefix("robot file: ").unwrap_or(&e)
            ))
        })
}

/// A computed bound for a message, to 4 significant digits.
fn short(v: f64) -> String {
    crate::input::num(format!("{v:.3e}").parse().unwrap_or(v))
}

/// Shortest round-trip float, valid TOML.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn join_num(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}
/// `value` of `key` finite and within `[lo, hi]`, else a message naming the key, its unit
/// and the range: checked before a fit, so that an absurd input is named rather than a
/// non-finite result printed or a later step blamed.
///
/// Non-finite values, and zero or negative ones of a positive quantity (`lo >= 0`), are
/// left to the fits' own checks, which already name them.
fn within(key: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    let theirs = !value.is_finite() || (lo >= 0.0 && value <= 0.0);
    if theirs || (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(format!(
            "{key} = {} is outside {} to {} ({unit})",
            crate::input::num(value),
            short(lo),
            short(hi)
        )))
    }
}
