//! How to solve, and why a solve fails.

use core::fmt;

/// Which integrator runs along the flexible parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Butcher's explicit 7-stage Runge–Kutta method of order 6 (the default).
    #[default]
    Rk6,
    /// Classical explicit Runge–Kutta, order 4 (the second, independent integrator).
    Rk4,
}

/// How to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The integrator.
    pub integrator: Integrator,
    /// Steps per flexible part; `None` derives them from a curvature bound (module docs).
    pub steps_per_section: Option<usize>,
    /// The load path's first step is `1 / load_steps` of the load (doubling after each
    /// accepted step, halving after each rejected one, down to 10⁻⁶).
    pub load_steps: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            integrator: Integrator::Rk6,
            steps_per_section: None,
            load_steps: 4,
        }
    }
}

/// Why no equilibrium was returned.
#[derive(Clone, Debug, PartialEq)]
pub enum SpatialError {
    /// A rod or option value is out of range.
    InvalidInput {
        /// Which value.
        what: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Newton's method or the load path did not converge.
    NotConverged {
        /// The last load factor solved, 0…1.
        load_fraction: f64,
    },
}

impl fmt::Display for SpatialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpatialError::InvalidInput { what, reason } => write!(f, "{what} {reason}"),
            SpatialError::NotConverged { load_fraction } => write!(
                f,
                "the spatial rod did not converge beyond {load_fraction:.6} of the load"
            ),
        }
    }
}

impl std::error::Error for SpatialError {}
