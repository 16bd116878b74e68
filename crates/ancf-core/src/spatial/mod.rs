//! Spatial arms: a geometrically exact Kirchhoff rod whose body strain `(κ₁, κ₂, τ)` is a
//! Legendre series per section (the formulation study's choice,
//! `docs/spatial-formulation.md`), solved for equilibrium by Newton's method on the
//! generalised forces with an analytic residual and tangent (the energy Hessian, so its
//! Cholesky factorisation is the stability test). Planar robots never come here: the planar
//! solver keeps its results bit for bit.
//!
//! Conventions follow the exact reference (`ancf_suite::spatial`): material frame
//! `(d₁, d₂, d₃) = R (e₁, e₂, e₃)` with `d₃` the tangent; a chamber at angle `α` (from `d₁`
//! towards `d₂`) with torque `τ = 1000 · p · (S + Q p + C p²)` N·m at `p` kPa (linear with
//! `Q = C = 0`) adds the body moment
//! `τ (sin α, −cos α, 0)`, acting on every cross section of its section as the preferred
//! curvature `û = K⁻¹ M`, `K = diag(EI, EI, GJ)`.

mod inverse;
mod magnus;
mod robot;
mod solver;

pub use inverse::{SpatialInverse, SpatialInverseError, SpatialInverseSolution};
pub use robot::{
    Chamber, SpatialError, SpatialRobot, SpatialSection, MAX_SPATIAL_CHAMBERS, MAX_SPATIAL_DOF,
    MAX_SPATIAL_SECTIONS, SPATIAL_DOF_PER_SECTION, SPATIAL_MODES,
};
pub use solver::{SpatialPose, SpatialSolution, SpatialSolver, MAX_SPATIAL_NODES, SPATIAL_LINKS};
pub use solver::{TipPressureJacobian, MAX_SPATIAL_PRESSURES};
