//! The result: an equilibrium and its backbone samples.

use super::algebra::{column, quat_to_matrix, Mat3, Quat, Vec3};

/// One point of the backbone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Arc length from the clamp, plates included, m.
    pub arc_length_m: f64,
    /// Position, m.
    pub position_m: Vec3,
    /// Orientation, unit quaternion `[w, x, y, z]`.
    pub orientation: Quat,
    /// Internal force, N (global).
    pub force_n: Vec3,
    /// Internal moment, N·m (global).
    pub moment_n_m: Vec3,
}

impl Sample {
    /// The material frame as a rotation matrix (columns `d₁, d₂, d₃`).
    pub fn rotation(&self) -> Mat3 {
        quat_to_matrix(&self.orientation)
    }

    /// The unit tangent `d₃`.
    pub fn tangent(&self) -> Vec3 {
        column(&self.rotation(), 2)
    }
}

/// An equilibrium of a [`Rod`](super::Rod).
#[derive(Clone, Debug)]
pub struct Shape {
    /// The tip (far end of the last plate).
    pub tip: Sample,
    /// Force at the clamp `n(0)`, N (the rod's force on its mount).
    pub base_force_n: Vec3,
    /// Moment at the clamp `m(0)`, N·m.
    pub base_moment_n_m: Vec3,
    /// Largest tip residual left by the shooting, scaled (force / force scale, moment /
    /// moment scale; 0 up to rounding).
    pub residual: f64,
    /// Jacobi's condition holds: the second variation is positive definite (module docs;
    /// simple crossings only).
    pub stable: bool,
    /// `det η` at the clamp of the backward Jacobi fields (1 at the tip; stable while
    /// positive along the whole rod).
    pub jacobi_det: f64,
    /// `det ∂m(tip)/∂m(0)` of the shooting Jacobian (moments scaled alike, so the scale
    /// cancels): zero at a neutral equilibrium, like `jacobi_det`.
    pub tip_jacobian_det: f64,
    /// Newton iterations spent along the whole load path.
    pub newton_iterations: usize,
    pub(super) samples: Vec<Sample>,
}

impl Shape {
    /// The backbone at the integrator's nodes, from the clamp to the tip.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }
}
