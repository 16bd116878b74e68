//! Section parameters from bench tests (`ancf identify flexural | chambers`, Python
//! `identify_flexural`, `identify_chambers`; paper §IV): the fits of `ancf_core::identify`,
//! their reports and the `[[section]]` snippets for a robot file.
//!
//! Tests come as columns (Python) or as a CSV table ([`read_loading_tests`],
//! [`read_bending_tests`]); an error about a test names its row, and with a table, the file
//! and line.

use ancf_core::identify::IdentifyError;

use crate::error::{Error, Result};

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
            crate::input::num(lo),
            crate::input::num(hi)
        )))
    }
}
