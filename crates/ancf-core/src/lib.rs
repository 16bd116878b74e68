#![doc = include_str!("../README.md")]
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Small fixed-size kernels index several arrays with the same loop variable, as the
// formulas are written; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

// Every item is re-exported below, at one path; the modules themselves are private, except
// `identify` (a sub-API of its own) and, with the feature `kernels`, the element and
// block-tridiagonal kernels the tests check one by one.
mod actuation;
mod config;
#[cfg(feature = "kernels")]
pub mod element;
#[cfg(not(feature = "kernels"))]
mod element;
mod element_accurate;
mod error;
mod formulation;
pub mod identify;
mod inverse;
mod load;
mod robot;
mod scalar;
mod sensitivity;
mod solver;
mod spatial;
mod track;
#[cfg(feature = "kernels")]
pub mod tridiag;
#[cfg(not(feature = "kernels"))]
mod tridiag;

pub mod model {
    #![doc = include_str!("../docs/model.md")]
}

/// The linear-algebra crate of the public API (`Vector4` nodes, `Vector2` tip forces), so
/// callers need not depend on the same version themselves.
pub use nalgebra;

pub use config::Config;
pub use error::{ActuationError, ErrorKind, InverseError, RobotError, SolveError};
pub use formulation::{Formulation, ACCURATE_EA_FACTOR};
pub use inverse::{ActuationJacobian, Atlas, AtlasEntry, InverseSolution, Target, INVERSE_SEEDS};
pub use load::Load;
pub use robot::{
    Base, Robot, Section, DEFAULT_EA_FACTOR, MAX_CHAMBERS, MAX_ELEMENTS, MAX_SECTIONS,
};
pub use sensitivity::EquilibriumTangent;
pub use solver::{Solution, Solver, SolverOptions, Tip};
pub use spatial::{
    Chamber, SpatialError, SpatialPose, SpatialRobot, SpatialSection, SpatialSolution,
    SpatialSolver, MAX_SPATIAL_CHAMBERS, MAX_SPATIAL_DOF, MAX_SPATIAL_NODES, MAX_SPATIAL_SECTIONS,
    SPATIAL_DOF_PER_SECTION, SPATIAL_LINKS, SPATIAL_MODES,
};
pub use spatial::{
    SpatialInverse, SpatialInverseError, SpatialInverseSolution, TipPressureJacobian,
    MAX_SPATIAL_PRESSURES,
};
pub use track::{Continuity, PointStatus, TrackPoint, Tracker};

/// Node capacity that suits hosts: up to 64 elements in all.
pub const DEFAULT_NODE_CAPACITY: usize = 65;
