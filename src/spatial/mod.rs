//! The exact spatial, inextensible, unshearable Kirchhoff rod of several sections with
//! bending stiffness `EI` (isotropic section), torsional stiffness `GJ`, rigid end plates,
//! distributed weight, a tip payload, a tip force and moment, and per-section actuation as a
//! preferred curvature: the reference the spatial formulations are measured against.
//! Nothing here uses the finite-element model, and nothing here is used by the planar
//! reference ([`crate::kirchhoff`]), which stays as it is.
//!
//! # Model and conventions
//!
//! Any right-handed global frame; gravity is a vector `g` (m/s², e.g. `(0, 0, −9.81)` with z
//! up). Each cross section carries an orthonormal **material frame** `(d₁, d₂, d₃) = R (e₁,
//! e₂, e₃)`, `R ∈ SO(3)`, with `d₃` the unit tangent. The rod is clamped at `base_position_m`
//! with `R(0) = R(q₀)`, `q₀` the unit quaternion `base_orientation` (`[w, x, y, z]`, active
//! rotation from the global axes to the base's material frame). Going out from the clamp:
//!
//! 1. a rigid, massless **base plate** of length `base_offset_m` along `d₃`;
//! 2. for each section `k`: a **flexible part** (length `L_k`, `EI_k`, `GJ_k`, density
//!    `ρ_k`) followed by a rigid straight **end plate** (length `d_k`, mass `m_k` at its
//!    middle) along the tangent at the end of the flexible part;
//! 3. the **tip**: the far end of the last plate, carrying the payload `m_p` and the applied
//!    tip force `F` and moment `M_tip` (global frame, dead loads).
//!
//! **Actuation.** Section `k` carries a body-frame actuation moment `M_k = (M₁, M₂, M₃)`
//! (components along `d₁, d₂, d₃` of that cross section), acting on *every* cross section
//! of the flexible part as a preferred curvature: with `K = diag(EI, EI, GJ)` and the body
//! curvature `u` (`R' = R [u]ₓ`), the internal moment is
//!
//! `m = R K (u − û)`, `û = K⁻¹ M_k`.
//!
//! The weightless, unloaded section therefore bends with the constant body curvature
//! `M_k / EI` — the planar torque-pair model's arcs. A **chamber** at angle `α` (measured in
//! the cross section from `d₁` towards `d₂`, so its direction is `c(α) = cos α d₁ + sin α d₂`)
//! with torque `τ` (N·m) contributes `τ (sin α, −cos α, 0)` = `τ c(α) × d₃`: for `τ > 0` the
//! section bends **away from the chamber** (the pressurised side lengthens; the tangent turns
//! towards `−c(α)`), and a negative `τ` bends it towards the chamber. A section's moment is
//! the vector sum of its chambers' ([`Section::with_chamber`]).
//!
//! The planar reference is the special case `d₁ = e_z` (out of the plane), `g ∥ −e_y`,
//! `M_k = (M, 0, 0)`: a positive planar torque (counter-clockwise) is a chamber at `α = 90°`
//! ([`Rod::planar`]).
//!
//! # Equations
//!
//! With `n` the internal force and `m` the internal moment (global frame, exerted by the
//! distal part on the proximal one), on each flexible part
//!
//! - `r' = d₃`, `q' = ½ q ⊗ (0, u)`, `u = û + K⁻¹ Rᵀ m`,
//! - `n' = −ρ g`, `m' = n × d₃`,
//!
//! with `r(0)`, `q(0)` given, `n(0)`, `m(0)` unknown (the six numbers the shooting solves for)
//! and `n(tip) = F + m_p g`, `m(tip) = M_tip`. Across a rigid plate (length `d`, mass `m_d`)
//! `q` is unchanged, `r` jumps by `d d₃`, `n_far = n_near − m_d g`,
//! `m_far = m_near − d d₃ × n_far − (d/2) d₃ × m_d g`.
//!
//! # Solution
//!
//! The state `(r, q, n, m)` (13 numbers) is integrated with Butcher's 7-stage explicit
//! Runge–Kutta method of order 6 (default) or classical RK4 ([`Integrator`]) with a fixed step
//! per flexible part (`h κ ≤ 0.05` for RK6, `0.015` for RK4, `κ` a bound on the curvature and
//! on the Jacobi fields' wave number, at least 32 steps), together with the forward
//! variational equations of the six unknowns (the exact Jacobian of the shooting map): with
//! `η` the global rotation vector of a variation of `R` (`δR = [η]ₓ R`) and
//! `B = R K⁻¹ Rᵀ`,
//!
//! `η' = B (δm − η × m)`, `δn' = 0`, `δm' = n × (η × d₃) + δn × d₃`.
//!
//! Newton's method (dense LU, backtracking) on the six tip residuals runs along a **load
//! path**: gravity, payload and tip force are scaled by `λ` from 0 — where the exact solution
//! is `n ≡ 0`, `m ≡ M_tip` — to 1, with a secant predictor and step halving. Unlike the
//! planar reference, the path does not stop at a bifurcation: a planar robot stays exactly
//! planar on its symmetric branch even where that branch has become unstable out of its
//! plane, and the stability of the result is reported instead.
//!
//! **Stability** ([`Shape::stable`], Jacobi's condition): the Jacobi fields with the free
//! end's natural boundary condition, `η(tip) = I`, `δm(tip) = 0`, `δn ≡ 0` (dead loads), are
//! integrated back to the clamp; the equilibrium is stable (the second variation of the
//! energy is positive definite) while `det η(s)` stays positive on `[0, tip)`, and a zero of
//! `det η` at the clamp is an equilibrium with a neutral mode (a bifurcation or a fold).
//! The sign test sees simple crossings — the generic case, and the planar arm's, whose
//! in-plane and out-of-plane modes differ; a symmetry-forced double crossing (a straight
//! isotropic column buckling in two planes at once) makes `det η` touch zero without a
//! change of sign and is missed (`jacobi_det` then shows the near-zero value).
//! This presumes conservative loads (gravity, payload, tip force; no tip moment — a dead
//! moment on a spatial rod is not conservative).
//! [`Shape::tip_jacobian_det`], `det ∂m(tip)/∂m(0)` (the shooting Jacobian's moment block),
//! vanishes at the same neutral equilibria, a second view of the same event.
//!
//! The tests in `tests/spatial_reference.rs` check it against closed forms (arcs in any
//! plane, Kirchhoff's helices, torsion, small out-of-plane deflections), against the planar
//! reference, and RK6 against RK4 and against itself on a finer grid.
//!
//! **Layout.** [`algebra`]: the 3-vector, matrix and quaternion helpers (public, also used by
//! the tests and the formulation study); `rod.rs`: the description and its validation;
//! `options.rs`, `shape.rs`: options, errors and results; `integrate.rs`: the ODE and its
//! variational equations; `shoot.rs`: the shooting residual, Newton's method and the load
//! path; `stability.rs`: Jacobi's test. The explicit Runge–Kutta steps and the load-path
//! controller are the planar reference's (`kirchhoff::rk`, `kirchhoff::load_path`).

pub mod algebra;
mod integrate;
mod options;
mod rod;
mod shape;
mod shoot;
mod stability;
#[cfg(test)]
mod tests;

pub use algebra::{quat_from_axis_angle, quat_from_matrix, quat_to_matrix, Mat3, Quat, Vec3};
pub use options::{Integrator, Options, SpatialError};
pub use rod::{Rod, Section};
pub use shape::{Sample, Shape};
