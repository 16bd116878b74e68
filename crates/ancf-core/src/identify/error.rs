//! Why identification refused its data.

use core::fmt;

use crate::error::SolveError;

/// Why identification refused the data or could not finish.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IdentifyError {
    /// Fewer data points than the fit needs.
    TooFewPoints {
        /// The chamber (1 or 2) for bending tests; `None` for loading tests.
        chamber: Option<u32>,
        /// Points given.
        given: usize,
        /// Points needed.
        needed: usize,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Zero-based row (test) index.
        index: usize,
        /// The column.
        field: &'static str,
    },
    /// A rig or model parameter cannot be used.
    InvalidParameter {
        /// The parameter, named as the CLI flag's unit-named key.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A value that is finite but outside what the quantity can be (a negative mass or
    /// pressure).
    InvalidValue {
        /// Zero-based row index.
        index: usize,
        /// The column.
        field: &'static str,
        /// The value.
        value: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A measured deflection that no positive `EI` produces under the test's load.
    ImpossibleDeflection {
        /// Zero-based test index.
        index: usize,
        /// The measured deflection, m.
        deflection_m: f64,
        /// The bound it violates, m (`0` or `−L`).
        bound_m: f64,
        /// Which bound, in words.
        reason: &'static str,
    },
    /// Loading tests whose deflections do not grow with the tip mass: a heavier mass
    /// deflected the section less than a lighter one.
    NonMonotone {
        /// Zero-based index of the lighter test.
        lighter: usize,
        /// Zero-based index of the heavier test.
        heavier: usize,
    },
    /// A chamber number other than 1 or 2.
    UnknownChamber {
        /// Zero-based row index.
        index: usize,
        /// The chamber number given.
        chamber: u32,
    },
    /// The fitted coefficient has the sign the other chamber should have ([signed pressures](crate::model#signed-pressures):
    /// chamber 1 bends counter-clockwise, `S_1 > 0`; chamber 2 clockwise, `S_2 < 0`).
    WrongSign {
        /// The chamber (1 or 2).
        chamber: u32,
        /// The fitted coefficient, m³.
        coefficient_m3: f64,
    },
    /// The values of a column look like another unit than the column's name says.
    SuspectedUnits {
        /// Zero-based row index of the first suspicious value, `None` when the whole column
        /// is suspicious.
        index: Option<usize>,
        /// The column.
        field: &'static str,
        /// The suspicious value (for a whole column, its largest magnitude).
        value: f64,
        /// The unit the values look like.
        suspected: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The tests carry no information (no load on the cantilever; no pressure or no bending in
    /// a chamber).
    NoSignal {
        /// What is missing.
        reason: &'static str,
    },
    /// The forward model failed for an `EI` the search needed.
    Solve {
        /// The `EI` tried, N·m².
        ei_n_m2: f64,
        /// The solver's reason.
        error: SolveError,
    },
}

/// A value for a message: as given in the usual range, with an exponent when very large or
/// small (a deflection of 1e308 is not 309 digits).
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IdentifyError::TooFewPoints {
                chamber,
                given,
                needed,
            } => {
                // "1 test", "0 tests": singular and plural without an allocator.
                let s = if given == 1 { "" } else { "s" };
                match chamber {
                    Some(c) => write!(
                        f,
                        "chamber {c}: {given} bending test{s} given, at least {needed} needed"
                    ),
                    None => write!(f, "{given} loading test{s} given, at least {needed} needed"),
                }
            }
            IdentifyError::NotFinite { index, field } => {
                write!(f, "row {}: {field} is not a finite number", index + 1)
            }
            IdentifyError::InvalidParameter { field, reason } => write!(f, "{field} {reason}"),
            IdentifyError::InvalidValue {
                index,
                field,
                value,
                reason,
            } => write!(f, "row {}: {field} = {} {reason}", index + 1, Num(value)),
            IdentifyError::ImpossibleDeflection {
                index,
                deflection_m,
                bound_m,
                reason,
            } => write!(
                f,
                "row {}: deflection_m = {} is impossible for any positive EI: {reason} ({} m)",
                index + 1,
                Num(deflection_m),
                Num(bound_m)
            ),
            IdentifyError::NonMonotone { lighter, heavier } => write!(
                f,
                "rows {} and {}: the heavier tip mass deflected the section less than the lighter one; deflections must grow with the mass (check the column order and the signs)",
                lighter + 1,
                heavier + 1
            ),
            IdentifyError::UnknownChamber { index, chamber } => write!(
                f,
                "row {}: chamber {chamber} does not exist; chambers are numbered 1 (bends counter-clockwise) and 2 (clockwise)",
                index + 1
            ),
            IdentifyError::WrongSign {
                chamber,
                coefficient_m3,
            } => write!(
                f,
                "chamber {chamber}: the fitted coefficient {coefficient_m3:.4e} m³ has the wrong sign: chamber {chamber} must bend {} (S_{chamber} {} 0); check the angle signs (counter-clockwise positive) and the chamber numbers",
                if chamber == 1 { "counter-clockwise" } else { "clockwise" },
                if chamber == 1 { ">" } else { "<" },
            ),
            IdentifyError::SuspectedUnits {
                index,
                field,
                value,
                suspected,
                reason,
            } => {
                match index {
                    Some(i) => write!(f, "row {}: {field} = {} ", i + 1, Num(value))?,
                    None => write!(f, "{field} (largest magnitude {}) ", Num(value))?,
                }
                write!(f, "looks like {suspected}, not the column's unit: {reason}")
            }
            IdentifyError::NoSignal { reason } => write!(f, "nothing to identify: {reason}"),
            IdentifyError::Solve { ei_n_m2, error } => {
                write!(f, "the forward model failed at EI = {ei_n_m2:.6e} N·m²: {error}")
            }
        }
    }
}

impl core::error::Error for IdentifyError {}
