#![doc = include_str!("../README.md")]
#![no_std]
#![warn(missing_docs)]
// Small fixed-size kernels index several arrays with the same loop variable, as the
// formulas are written; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod actuation;
pub mod config;
pub mod element;
pub mod identify;
pub mod inverse;
pub mod load;
pub mod robot;
mod scalar;
pub mod solver;
pub mod track;
pub mod tridiag;

/// The linear-algebra crate of the public API (`Vector4` nodes, `Vector2` tip forces), so
/// callers need not depend on the same version themselves.
pub use nalgebra;

pub use actuation::ActuationError;
pub use config::Config;
pub use inverse::{ActuationJacobian, Atlas, InverseError, InverseSolution, Target};
pub use load::Load;
pub use robot::{Base, Robot, RobotError, Section, DEFAULT_EA_FACTOR, MAX_CHAMBERS, MAX_SECTIONS};
pub use solver::{Solution, SolveError, Solver, SolverOptions, Tip};
pub use track::{Continuity, PointStatus, TrackPoint, Tracker};

/// Node capacity that suits hosts: up to 64 elements in all.
pub const DEFAULT_NODE_CAPACITY: usize = 65;
