//! Small helpers for writing float-generic code, and `f64` functions without `std`.

use nalgebra::{ComplexField, RealField};

/// Converts an `f64` literal to the working float type.
#[inline(always)]
pub(crate) fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

// Float functions through nalgebra's `libm` backend: `core` has no `ln`/`exp`/`sqrt`, and
// whether std's inherent ones are visible depends on the other crates of the build.

/// Natural logarithm.
pub(crate) fn ln(x: f64) -> f64 {
    ComplexField::ln(x)
}

/// Exponential.
pub(crate) fn exp(x: f64) -> f64 {
    ComplexField::exp(x)
}

/// Square root.
pub(crate) fn sqrt(x: f64) -> f64 {
    ComplexField::sqrt(x)
}
