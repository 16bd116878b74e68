//! # ancf-core
//!
//! Statics of planar, multi-section pneumatic soft continuum robots with variable curvature,
//! by the absolute nodal coordinate formulation (ANCF): cubic Hermite cable elements, a
//! Newton solver on the block-tridiagonal tangent, and the pressure ↔ torque mapping.
//!
//! `#![no_std]`, no `alloc`: every buffer is a fixed-size array whose node capacity `N` is a
//! const generic, while the actual node count comes from the robot at run time. Generic over
//! the float type (`f64` on hosts, `f32` on single-precision FPUs).
//!
//! ```
//! use ancf_core::{Robot, Solver};
//!
//! let robot = Robot::<f64>::paper();                  // the paper's two-section arm
//! let solver = Solver::<f64, 33>::new(&robot).unwrap(); // room for 33 nodes
//! let load = robot
//!     .load_from_pressures_pa(&[120e3, -80e3])           // signed pressures, Pa
//!     .unwrap()
//!     .with_payload_kg(0.03);
//! let sol = solver.solve(&load).unwrap();
//! let tip = sol.tip();
//! assert!(sol.stable && tip.y_m < 0.0);
//!
//! // A 1 kPa step, warm-started from the previous equilibrium.
//! let next = robot.load_from_pressures_pa(&[121e3, -80e3]).unwrap().with_payload_kg(0.03);
//! let sol2 = solver.solve_from(&sol, &next).unwrap();
//! assert!(sol2.iterations < sol.iterations);
//! ```
//!
//! Units are SI throughout: m, N, N·m, Pa, kg, rad.
#![no_std]
#![warn(missing_docs)]
// Small fixed-size kernels index several arrays with the same loop variable, as the
// formulas are written; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod actuation;
pub mod config;
pub mod element;
pub mod inverse;
pub mod load;
pub mod robot;
mod scalar;
pub mod solver;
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

/// Node capacity that suits hosts: up to 64 elements in all.
pub const DEFAULT_NODE_CAPACITY: usize = 65;
