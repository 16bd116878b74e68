//! Small helpers for writing float-generic code.

use nalgebra::RealField;

/// Converts an `f64` literal to the working float type.
#[inline(always)]
pub(crate) fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}
