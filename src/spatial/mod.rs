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

use core::fmt;

/// A vector, global or body frame as the field says.
pub type Vec3 = [f64; 3];
/// A unit quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];
/// A rotation matrix, row-major: column `j` is the material axis `d_{j+1}`.
pub type Mat3 = [[f64; 3]; 3];

/// `h κ` the automatic step count aims at (Butcher's order-6 method).
const RK6_STEP_CURVATURE: f64 = 5e-2;
/// The same for RK4.
const RK4_STEP_CURVATURE: f64 = 1.5e-2;
/// Fewest steps per flexible part.
const MIN_STEPS: usize = 32;
/// Most steps per flexible part: bounds time for absurd inputs.
const MAX_STEPS: usize = 1 << 18;
/// Newton stops when the scaled correction is below this...
const NEWTON_TOLERANCE: f64 = 1e-14;
/// ...or when it stops shrinking below this (rounding noise).
const NEWTON_NOISE: f64 = 1e-10;
/// Most Newton iterations per solve.
const NEWTON_ITERATIONS: usize = 60;
/// Most load steps (accepted or not) of one load path.
const MAX_LOAD_STEPS: usize = 2000;

/// One section: a flexible part and the rigid plate after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Length of the flexible part, m.
    pub length_m: f64,
    /// Flexural rigidity (isotropic section), N·m².
    pub ei_n_m2: f64,
    /// Torsional rigidity, N·m².
    pub gj_n_m2: f64,
    /// Mass per unit length, kg/m.
    pub linear_density_kg_m: f64,
    /// Actuation moment in the section's material frame `(d₁, d₂, d₃)`, N·m (module docs):
    /// the preferred curvature is `K⁻¹` times it.
    pub moment_n_m: Vec3,
    /// Length of the rigid plate after the flexible part, m (0: none).
    pub plate_length_m: f64,
    /// Mass of that plate, kg (at its middle).
    pub plate_mass_kg: f64,
}

impl Section {
    /// A weightless, unactuated section without plate.
    pub fn new(length_m: f64, ei_n_m2: f64, gj_n_m2: f64) -> Self {
        Section {
            length_m,
            ei_n_m2,
            gj_n_m2,
            linear_density_kg_m: 0.0,
            moment_n_m: [0.0; 3],
            plate_length_m: 0.0,
            plate_mass_kg: 0.0,
        }
    }

    /// The same section with a linear density, kg/m.
    pub fn with_density(mut self, kg_m: f64) -> Self {
        self.linear_density_kg_m = kg_m;
        self
    }

    /// The same section with this body-frame actuation moment, N·m (replaces any before).
    pub fn with_moment(mut self, n_m: Vec3) -> Self {
        self.moment_n_m = n_m;
        self
    }

    /// The same section with one more chamber at `angle_rad` (from `d₁` towards `d₂`)
    /// producing `torque_n_m` (positive bends away from the chamber): adds
    /// `τ (sin α, −cos α, 0)` to the actuation moment.
    pub fn with_chamber(mut self, angle_rad: f64, torque_n_m: f64) -> Self {
        let (s, c) = angle_rad.sin_cos();
        self.moment_n_m[0] += torque_n_m * s;
        self.moment_n_m[1] -= torque_n_m * c;
        self
    }

    /// The same section with an end plate of this length (m) and mass (kg).
    pub fn with_plate(mut self, length_m: f64, mass_kg: f64) -> Self {
        self.plate_length_m = length_m;
        self.plate_mass_kg = mass_kg;
        self
    }
}

/// The whole rod: sections from the base out, mounting, gravity and tip loads.
#[derive(Clone, Debug, PartialEq)]
pub struct Rod {
    /// Sections from the base to the tip.
    pub sections: Vec<Section>,
    /// Clamp position, m.
    pub base_position_m: Vec3,
    /// Clamp orientation, unit quaternion `[w, x, y, z]` (normalised on use; must not be 0).
    pub base_orientation: Quat,
    /// Length of the rigid, massless base plate, m.
    pub base_offset_m: f64,
    /// Gravitational acceleration vector, m/s².
    pub gravity_m_s2: Vec3,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Dead force applied at the tip, N (global frame).
    pub tip_force_n: Vec3,
    /// Dead moment applied at the tip, N·m (global frame).
    pub tip_moment_n_m: Vec3,
}

impl Rod {
    /// A weightless rod of these sections clamped at the origin with this orientation.
    pub fn new(sections: Vec<Section>, base_orientation: Quat) -> Self {
        Rod {
            sections,
            base_position_m: [0.0; 3],
            base_orientation,
            base_offset_m: 0.0,
            gravity_m_s2: [0.0; 3],
            payload_kg: 0.0,
            tip_force_n: [0.0; 3],
            tip_moment_n_m: [0.0; 3],
        }
    }

    /// The spatial image of a planar rod of [`crate::kirchhoff`]: the plane is z = 0, the
    /// tangent at the clamp is `(cos α, sin α, 0)`, `d₁ = e_z` (so a planar torque `M` is the
    /// body moment `(M, 0, 0)`, a chamber at 90°), gravity along `−e_y`.
    pub fn planar(planar: &crate::kirchhoff::Rod, gj_over_ei: f64) -> Self {
        let sections = planar
            .sections
            .iter()
            .map(|s| {
                Section::new(s.length_m, s.ei_n_m2, gj_over_ei * s.ei_n_m2)
                    .with_density(s.linear_density_kg_m)
                    .with_moment([s.torque_n_m, 0.0, 0.0])
                    .with_plate(s.plate_length_m, s.plate_mass_kg)
            })
            .collect();
        let a = planar.base_angle_rad;
        let d1 = [0.0, 0.0, 1.0];
        let d3 = [a.cos(), a.sin(), 0.0];
        let d2 = cross(d3, d1);
        Rod {
            base_offset_m: planar.base_offset_m,
            gravity_m_s2: [0.0, -planar.gravity_m_s2, 0.0],
            payload_kg: planar.payload_kg,
            ..Rod::new(sections, quat_from_matrix(&from_columns(d1, d2, d3)))
        }
    }

    /// The same rod under this gravity vector, m/s².
    pub fn with_gravity(mut self, m_s2: Vec3) -> Self {
        self.gravity_m_s2 = m_s2;
        self
    }

    /// The same rod with a payload at the tip, kg.
    pub fn with_payload(mut self, kg: f64) -> Self {
        self.payload_kg = kg;
        self
    }

    /// The same rod with a base plate of this length, m.
    pub fn with_base_offset(mut self, m: f64) -> Self {
        self.base_offset_m = m;
        self
    }

    /// The same rod clamped at this position, m.
    pub fn with_base_position(mut self, m: Vec3) -> Self {
        self.base_position_m = m;
        self
    }

    /// The same rod with a dead tip force (N) and moment (N·m), global frame.
    pub fn with_tip_wrench(mut self, force_n: Vec3, moment_n_m: Vec3) -> Self {
        self.tip_force_n = force_n;
        self.tip_moment_n_m = moment_n_m;
        self
    }

    /// Total arc length, plates included, m.
    pub fn length_m(&self) -> f64 {
        self.base_offset_m
            + self
                .sections
                .iter()
                .map(|s| s.length_m + s.plate_length_m)
                .sum::<f64>()
    }

    /// The equilibrium continuous with the weightless rod (load path), default options.
    pub fn solve(&self) -> Result<Shape, SpatialError> {
        self.solve_with(&Options::default())
    }

    /// [`Rod::solve`] with explicit options.
    pub fn solve_with(&self, options: &Options) -> Result<Shape, SpatialError> {
        let p = Problem::new(self, options)?;
        let z = p.follow_load_path(options.load_steps)?;
        p.finish(&z)
    }

    fn validate(&self) -> Result<(), SpatialError> {
        let bad = |what: String, reason| Err(SpatialError::InvalidInput { what, reason });
        if self.sections.is_empty() {
            return bad("sections".into(), "at least one section is needed");
        }
        for (i, s) in self.sections.iter().enumerate() {
            let k = i + 1;
            for (v, name) in [
                (s.length_m, "length_m"),
                (s.ei_n_m2, "ei_n_m2"),
                (s.gj_n_m2, "gj_n_m2"),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("section {k} {name}"), "must be finite and positive");
                }
            }
            for (v, name) in [
                (s.linear_density_kg_m, "linear_density_kg_m"),
                (s.plate_length_m, "plate_length_m"),
                (s.plate_mass_kg, "plate_mass_kg"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(
                        format!("section {k} {name}"),
                        "must be finite and not negative",
                    );
                }
            }
            if !s.moment_n_m.iter().all(|v| v.is_finite()) {
                return bad(format!("section {k} moment_n_m"), "must be finite");
            }
        }
        for (v, name) in [
            (&self.base_position_m[..], "base_position_m"),
            (&self.gravity_m_s2[..], "gravity_m_s2"),
            (&self.tip_force_n[..], "tip_force_n"),
            (&self.tip_moment_n_m[..], "tip_moment_n_m"),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return bad(name.into(), "must be finite");
            }
        }
        let q = self.base_orientation;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 1e-12) {
            return bad(
                "base_orientation".into(),
                "must be a finite, non-zero quaternion",
            );
        }
        for (v, name) in [
            (self.base_offset_m, "base_offset_m"),
            (self.payload_kg, "payload_kg"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name.into(), "must be finite and not negative");
            }
        }
        Ok(())
    }
}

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

/// An equilibrium of a [`Rod`].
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
    samples: Vec<Sample>,
}

impl Shape {
    /// The backbone at the integrator's nodes, from the clamp to the tip.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }
}

// ---------------------------------------------------------------------------------------
// Small vector algebra.

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(k: f64, a: Vec3) -> Vec3 {
    [k * a[0], k * a[1], k * a[2]]
}

fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

fn column(r: &Mat3, j: usize) -> Vec3 {
    [r[0][j], r[1][j], r[2][j]]
}

fn from_columns(a: Vec3, b: Vec3, c: Vec3) -> Mat3 {
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

fn mat_vec(r: &Mat3, v: Vec3) -> Vec3 {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

fn mat_t_vec(r: &Mat3, v: Vec3) -> Vec3 {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

fn det3(a: &Mat3) -> f64 {
    dot(a[0], cross(a[1], a[2]))
}

/// The rotation matrix of a quaternion (normalised first).
pub fn quat_to_matrix(q: &Quat) -> Mat3 {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// A unit quaternion of a rotation matrix (Shepperd's method, `w ≥ 0`).
pub fn quat_from_matrix(r: &Mat3) -> Quat {
    let t = r[0][0] + r[1][1] + r[2][2];
    let q = if t > r[0][0].max(r[1][1]).max(r[2][2]) {
        let s = 2.0 * (1.0 + t).sqrt();
        [
            0.25 * s,
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
        ]
    } else if r[0][0] >= r[1][1] && r[0][0] >= r[2][2] {
        let s = 2.0 * (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt();
        [
            (r[2][1] - r[1][2]) / s,
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
        ]
    } else if r[1][1] >= r[2][2] {
        let s = 2.0 * (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt();
        [
            (r[0][2] - r[2][0]) / s,
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt();
        [
            (r[1][0] - r[0][1]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
        ]
    };
    if q[0] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

/// The quaternion of a rotation by `angle_rad` about the (normalised) `axis`.
pub fn quat_from_axis_angle(axis: Vec3, angle_rad: f64) -> Quat {
    let a = scale(1.0 / norm(axis), axis);
    let (s, c) = (0.5 * angle_rad).sin_cos();
    [c, s * a[0], s * a[1], s * a[2]]
}

// ---------------------------------------------------------------------------------------
// Integration.

/// State of a forward shot: `r (0..3), q (3..7), n (7..10), m (10..13)`, then six variational
/// columns `(η, δn, δm)` of 9 numbers each, for the unknowns `n(0)` and `m(0)`.
const FWD: usize = 13 + 6 * 9;
/// State of the backward stability shot: the 13 of the equilibrium, then three Jacobi
/// columns `(η, δm)` of 6 numbers each.
const BWD: usize = 13 + 3 * 6;

/// One flexible part with the load factor applied to gravity.
#[derive(Clone, Copy, Debug)]
struct Flex {
    len: f64,
    ei: f64,
    gj: f64,
    /// Preferred body curvature, 1/m.
    u_hat: Vec3,
    /// Distributed weight per length `ρ g λ`, N/m.
    f: Vec3,
}

fn v3(y: &[f64], i: usize) -> Vec3 {
    [y[i], y[i + 1], y[i + 2]]
}

fn put(y: &mut [f64], i: usize, v: Vec3) {
    y[i..i + 3].copy_from_slice(&v);
}

impl Flex {
    /// `B v = R K⁻¹ Rᵀ v`.
    fn compliance(&self, r: &Mat3, v: Vec3) -> Vec3 {
        let b = mat_t_vec(r, v);
        mat_vec(r, [b[0] / self.ei, b[1] / self.ei, b[2] / self.gj])
    }

    /// The equilibrium part of the right-hand side, writing `y'[0..13]`; returns `R`.
    fn rhs_base(&self, y: &[f64], d: &mut [f64]) -> Mat3 {
        let q = [y[3], y[4], y[5], y[6]];
        let r = quat_to_matrix(&q);
        let m = v3(y, 10);
        let n = v3(y, 7);
        let mb = mat_t_vec(&r, m);
        let u = [
            self.u_hat[0] + mb[0] / self.ei,
            self.u_hat[1] + mb[1] / self.ei,
            self.u_hat[2] + mb[2] / self.gj,
        ];
        let d3 = column(&r, 2);
        put(d, 0, d3);
        // q' = ½ q ⊗ (0, u).
        let v = [q[1], q[2], q[3]];
        let vu = cross(v, u);
        d[3] = -0.5 * dot(v, u);
        d[4] = 0.5 * (q[0] * u[0] + vu[0]);
        d[5] = 0.5 * (q[0] * u[1] + vu[1]);
        d[6] = 0.5 * (q[0] * u[2] + vu[2]);
        put(d, 7, scale(-1.0, self.f));
        put(d, 10, cross(n, d3));
        r
    }

    fn rhs_fwd(&self, y: &[f64; FWD]) -> [f64; FWD] {
        let mut d = [0.0; FWD];
        let r = self.rhs_base(y, &mut d);
        let d3 = column(&r, 2);
        let m = v3(y, 10);
        let n = v3(y, 7);
        for c in 0..6 {
            let o = 13 + 9 * c;
            let eta = v3(y, o);
            let dn = v3(y, o + 3);
            let dm = v3(y, o + 6);
            put(&mut d, o, self.compliance(&r, sub(dm, cross(eta, m))));
            put(&mut d, o + 6, add(cross(n, cross(eta, d3)), cross(dn, d3)));
        }
        d
    }

    fn rhs_bwd(&self, y: &[f64; BWD]) -> [f64; BWD] {
        let mut d = [0.0; BWD];
        let r = self.rhs_base(y, &mut d);
        let d3 = column(&r, 2);
        let m = v3(y, 10);
        let n = v3(y, 7);
        for c in 0..3 {
            let o = 13 + 6 * c;
            let eta = v3(y, o);
            let dm = v3(y, o + 3);
            put(&mut d, o, self.compliance(&r, sub(dm, cross(eta, m))));
            put(&mut d, o + 3, cross(n, cross(eta, d3)));
        }
        d
    }
}

fn axpy<const N: usize>(y: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    core::array::from_fn(|i| y[i] + h * k[i])
}

fn rk4<const N: usize>(f: &impl Fn(&[f64; N]) -> [f64; N], y: &[f64; N], h: f64) -> [f64; N] {
    let k1 = f(y);
    let k2 = f(&axpy(y, 0.5 * h, &k1));
    let k3 = f(&axpy(y, 0.5 * h, &k2));
    let k4 = f(&axpy(y, h, &k3));
    core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// Butcher's 7-stage explicit method of order 6 (J. C. Butcher, J. Austral. Math. Soc. 4,
/// 1964), the planar reference's default as well. The right-hand side does not depend on
/// `s` explicitly (the distributed load is uniform per part).
fn rk6<const N: usize>(f: &impl Fn(&[f64; N]) -> [f64; N], y: &[f64; N], h: f64) -> [f64; N] {
    let k1 = f(y);
    let k2 = f(&axpy(y, h / 3.0, &k1));
    let k3 = f(&axpy(y, 2.0 * h / 3.0, &k2));
    let k4 = f(&core::array::from_fn(|i| {
        y[i] + h * (k1[i] / 12.0 + k2[i] / 3.0 - k3[i] / 12.0)
    }));
    let k5 = f(&core::array::from_fn(|i| {
        y[i] + h * (-k1[i] / 16.0 + 9.0 / 8.0 * k2[i] - 3.0 / 16.0 * k3[i] - 3.0 / 8.0 * k4[i])
    }));
    let k6 = f(&core::array::from_fn(|i| {
        y[i] + h * (9.0 / 8.0 * k2[i] - 3.0 / 8.0 * k3[i] - 3.0 / 4.0 * k4[i] + k5[i] / 2.0)
    }));
    let k7 = f(&core::array::from_fn(|i| {
        y[i] + h
            * (9.0 / 44.0 * k1[i] - 9.0 / 11.0 * k2[i] + 63.0 / 44.0 * k3[i] + 18.0 / 11.0 * k4[i]
                - 16.0 / 11.0 * k6[i])
    }));
    core::array::from_fn(|i| {
        y[i] + h
            * (11.0 / 120.0 * (k1[i] + k7[i]) + 27.0 / 40.0 * (k3[i] + k4[i])
                - 4.0 / 15.0 * (k5[i] + k6[i]))
    })
}

fn step<const N: usize>(
    integrator: Integrator,
    f: &impl Fn(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    match integrator {
        Integrator::Rk6 => rk6(f, y, h),
        Integrator::Rk4 => rk4(f, y, h),
    }
}

// ---------------------------------------------------------------------------------------
// The shooting problem.

struct Problem<'a> {
    rod: &'a Rod,
    integrator: Integrator,
    steps: Vec<usize>,
    /// Total mass, payload included, kg.
    w_total: f64,
    force_scale: f64,
    moment_scale: f64,
}

/// Unknowns: `n(0)` then `m(0)`.
type Unknowns = [f64; 6];

struct Shot {
    residual: [f64; 6],
    jacobian: [[f64; 6]; 6],
}

impl<'a> Problem<'a> {
    fn new(rod: &'a Rod, options: &Options) -> Result<Self, SpatialError> {
        rod.validate()?;
        if options.load_steps == 0 {
            return Err(SpatialError::InvalidInput {
                what: "load_steps".into(),
                reason: "must be at least 1",
            });
        }
        let g = norm(rod.gravity_m_s2);
        let f_tip = norm(rod.tip_force_n);
        let m_tip = norm(rod.tip_moment_n_m);
        let n = rod.sections.len();
        // Walking in from the tip: mass beyond, its first moment along the arc and the arc
        // length to the tip bound every moment of the loads about any point of the rod.
        let mut w_start = vec![0.0; n];
        let mut q_start = vec![0.0; n];
        let mut arc_start = vec![0.0; n];
        let (mut w, mut q, mut arc) = (rod.payload_kg, 0.0, 0.0);
        for (k, s) in rod.sections.iter().enumerate().rev() {
            q += w * s.plate_length_m + 0.5 * s.plate_mass_kg * s.plate_length_m;
            w += s.plate_mass_kg;
            let rho_l = s.linear_density_kg_m * s.length_m;
            q += w * s.length_m + 0.5 * rho_l * s.length_m;
            w += rho_l;
            arc += s.length_m + s.plate_length_m;
            w_start[k] = w;
            q_start[k] = q;
            arc_start[k] = arc;
        }
        let length = rod.length_m();
        let max_ei = rod.sections.iter().map(|s| s.ei_n_m2).fold(0.0, f64::max);
        let max_act = rod
            .sections
            .iter()
            .map(|s| norm(s.moment_n_m))
            .fold(0.0, f64::max);
        let force_scale = g * w + f_tip + 1e-6 * max_ei / (length * length);
        let moment_scale = g * (q + w * rod.base_offset_m)
            + f_tip * length
            + m_tip
            + max_act
            + 1e-6 * max_ei / length;
        let target = match options.integrator {
            Integrator::Rk6 => RK6_STEP_CURVATURE,
            Integrator::Rk4 => RK4_STEP_CURVATURE,
        };
        let mut steps = Vec::with_capacity(n);
        for (k, s) in rod.sections.iter().enumerate() {
            let stiff = s.ei_n_m2.min(s.gj_n_m2);
            let kappa = (norm(s.moment_n_m) + m_tip + f_tip * arc_start[k] + g * q_start[k])
                / stiff
                + ((g * w_start[k] + f_tip) / stiff).sqrt();
            let count = match options.steps_per_section {
                Some(c) if !(2..=MAX_STEPS).contains(&c) => {
                    return Err(SpatialError::InvalidInput {
                        what: "steps_per_section".into(),
                        reason: "must be between 2 and 2^18",
                    })
                }
                Some(c) => c,
                None => {
                    let c = (s.length_m * kappa / target).ceil();
                    if c.is_finite() {
                        (c as usize).clamp(MIN_STEPS, MAX_STEPS)
                    } else {
                        MAX_STEPS
                    }
                }
            };
            steps.push(count);
        }
        Ok(Problem {
            rod,
            integrator: options.integrator,
            steps,
            w_total: w,
            force_scale,
            moment_scale,
        })
    }

    fn flex(&self, k: usize, load: f64) -> Flex {
        let s = &self.rod.sections[k];
        Flex {
            len: s.length_m,
            ei: s.ei_n_m2,
            gj: s.gj_n_m2,
            u_hat: [
                s.moment_n_m[0] / s.ei_n_m2,
                s.moment_n_m[1] / s.ei_n_m2,
                s.moment_n_m[2] / s.gj_n_m2,
            ],
            f: scale(load * s.linear_density_kg_m, self.rod.gravity_m_s2),
        }
    }

    fn g(&self, load: f64) -> Vec3 {
        scale(load, self.rod.gravity_m_s2)
    }

    /// The tip force the shooting must meet at load factor `load`.
    fn tip_force(&self, load: f64) -> Vec3 {
        scale(
            load,
            add(
                self.rod.tip_force_n,
                scale(self.rod.payload_kg, self.rod.gravity_m_s2),
            ),
        )
    }

    /// A rigid plate of length `d` and mass `mass` crossed outwards, with its variational
    /// columns.
    fn plate_fwd(&self, y: &mut [f64; FWD], d: f64, mass: f64, load: f64) {
        let r = quat_to_matrix(&[y[3], y[4], y[5], y[6]]);
        let d3 = column(&r, 2);
        let wg = scale(mass, self.g(load));
        let r_far = add(v3(y, 0), scale(d, d3));
        put(y, 0, r_far);
        let n_far = sub(v3(y, 7), wg);
        put(y, 7, n_far);
        let m_far = sub(
            sub(v3(y, 10), scale(d, cross(d3, n_far))),
            scale(0.5 * d, cross(d3, wg)),
        );
        put(y, 10, m_far);
        {
            for c in 0..6 {
                let o = 13 + 9 * c;
                let dd3 = cross(v3(y, o), d3);
                let dn = v3(y, o + 3);
                let dm = sub(
                    sub(
                        v3(y, o + 6),
                        scale(d, add(cross(dd3, n_far), cross(d3, dn))),
                    ),
                    scale(0.5 * d, cross(dd3, wg)),
                );
                put(y, o + 6, dm);
            }
        }
    }

    /// One shot from the clamp; with `samples`, records the nodes.
    fn shoot(&self, z: &Unknowns, load: f64, samples: Option<&mut Vec<Sample>>) -> Shot {
        self.shoot_state(z, load, samples).0
    }

    /// [`Problem::shoot`], also returning the whole state at the tip.
    fn shoot_state(
        &self,
        z: &Unknowns,
        load: f64,
        mut samples: Option<&mut Vec<Sample>>,
    ) -> (Shot, [f64; FWD]) {
        let rod = self.rod;
        let mut y = [0.0; FWD];
        put(&mut y, 0, rod.base_position_m);
        let q0 = rod.base_orientation;
        let qn = q0.iter().map(|x| x * x).sum::<f64>().sqrt();
        y[3..7].copy_from_slice(&[q0[0] / qn, q0[1] / qn, q0[2] / qn, q0[3] / qn]);
        y[7..13].copy_from_slice(z);
        for c in 0..6 {
            // Column c: unit change of unknown c (δn for c < 3, δm otherwise).
            y[13 + 9 * c + 3 + c] = 1.0;
        }
        let mut arc = 0.0;
        let record = |y: &[f64; FWD], arc: f64, out: &mut Option<&mut Vec<Sample>>| {
            if let Some(v) = out.as_deref_mut() {
                v.push(sample_of(y, arc));
            }
        };
        record(&y, arc, &mut samples);
        if rod.base_offset_m > 0.0 {
            self.plate_fwd(&mut y, rod.base_offset_m, 0.0, load);
            arc += rod.base_offset_m;
            record(&y, arc, &mut samples);
        }
        for (k, s) in rod.sections.iter().enumerate() {
            let f = self.flex(k, load);
            let n = self.steps[k];
            let h = f.len / n as f64;
            let rhs = |y: &[f64; FWD]| f.rhs_fwd(y);
            for i in 0..n {
                y = step(self.integrator, &rhs, &y, h);
                record(&y, arc + (i + 1) as f64 * h, &mut samples);
            }
            arc += s.length_m;
            if s.plate_length_m > 0.0 || s.plate_mass_kg > 0.0 {
                self.plate_fwd(&mut y, s.plate_length_m, s.plate_mass_kg, load);
                arc += s.plate_length_m;
                record(&y, arc, &mut samples);
            }
        }
        let ft = self.tip_force(load);
        let mt = rod.tip_moment_n_m;
        let mut residual = [0.0; 6];
        for i in 0..3 {
            residual[i] = (y[7 + i] - ft[i]) / self.force_scale;
            residual[3 + i] = (y[10 + i] - mt[i]) / self.moment_scale;
        }
        let mut jacobian = [[0.0; 6]; 6];
        for (c, col_scale) in (0..6).map(|c| {
            (
                c,
                if c < 3 {
                    self.force_scale
                } else {
                    self.moment_scale
                },
            )
        }) {
            let o = 13 + 9 * c;
            for i in 0..3 {
                jacobian[i][c] = y[o + 3 + i] * col_scale / self.force_scale;
                jacobian[3 + i][c] = y[o + 6 + i] * col_scale / self.moment_scale;
            }
        }
        (Shot { residual, jacobian }, y)
    }

    /// Newton's method from `z` at load factor `load`; returns the unknowns and iterations.
    fn newton(&self, z: &Unknowns, load: f64) -> Option<(Unknowns, usize)> {
        let scales = [
            self.force_scale,
            self.force_scale,
            self.force_scale,
            self.moment_scale,
            self.moment_scale,
            self.moment_scale,
        ];
        // Scaled unknowns.
        let mut x: [f64; 6] = core::array::from_fn(|i| z[i] / scales[i]);
        let unscale = |x: &[f64; 6]| -> Unknowns { core::array::from_fn(|i| x[i] * scales[i]) };
        let mut shot = self.shoot(&unscale(&x), load, None);
        let mut fnorm = inf_norm(&shot.residual);
        let mut last_dx = f64::INFINITY;
        for it in 1..=NEWTON_ITERATIONS {
            if !fnorm.is_finite() {
                return None;
            }
            let mut rhs = shot.residual.map(|v| -v);
            if !solve6(&mut shot.jacobian, &mut rhs) {
                return None;
            }
            let dx = inf_norm(&rhs);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let trial: [f64; 6] = core::array::from_fn(|i| x[i] + t * rhs[i]);
                let s = self.shoot(&unscale(&trial), load, None);
                let n = inf_norm(&s.residual);
                if n.is_finite() && (n < fnorm || n <= 1e-15 || dx < NEWTON_NOISE) {
                    x = trial;
                    shot = s;
                    fnorm = n;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                return None;
            }
            if dx < NEWTON_TOLERANCE || (dx < NEWTON_NOISE && dx >= 0.5 * last_dx) {
                return Some((unscale(&x), it));
            }
            last_dx = dx;
        }
        None
    }

    fn follow_load_path(&self, load_steps: usize) -> Result<(Unknowns, usize), SpatialError> {
        let mt = self.rod.tip_moment_n_m;
        // Weightless: n ≡ 0, m ≡ M_tip exactly.
        let mut z: Unknowns = [0.0, 0.0, 0.0, mt[0], mt[1], mt[2]];
        let (z0, mut iterations) = self
            .newton(&z, 0.0)
            .ok_or(SpatialError::NotConverged { load_fraction: 0.0 })?;
        z = z0;
        if self.w_total == 0.0 && norm(self.rod.tip_force_n) == 0.0 {
            return Ok((z, iterations));
        }
        let mut lambda = 0.0;
        let mut prev: Option<(f64, Unknowns)> = None;
        let mut dl = 1.0 / load_steps as f64;
        for _ in 0..MAX_LOAD_STEPS {
            let next = (lambda + dl).min(1.0);
            let guess: Unknowns = match prev {
                Some((l0, z0)) => {
                    let t = (next - lambda) / (lambda - l0);
                    core::array::from_fn(|i| z[i] + t * (z[i] - z0[i]))
                }
                None => z,
            };
            match self.newton(&guess, next) {
                Some((zn, it)) => {
                    iterations += it;
                    prev = Some((lambda, z));
                    z = zn;
                    lambda = next;
                    if lambda >= 1.0 {
                        return Ok((z, iterations));
                    }
                    dl *= 2.0;
                }
                None => {
                    dl *= 0.5;
                    if dl < 1e-6 {
                        break;
                    }
                }
            }
        }
        Err(SpatialError::NotConverged {
            load_fraction: lambda,
        })
    }

    /// Jacobi's condition along the solution (module docs): integrates the equilibrium and
    /// the three Jacobi columns back from the tip; returns `(stable, det η(0))`.
    fn jacobi(&self, tip: &[f64; FWD]) -> (bool, f64) {
        let rod = self.rod;
        let mut y = [0.0; BWD];
        y[..13].copy_from_slice(&tip[..13]);
        for c in 0..3 {
            y[13 + 6 * c + c] = 1.0;
        }
        let eta = |y: &[f64; BWD]| -> Mat3 {
            let c = |j: usize| v3(y, 13 + 6 * j);
            from_columns(c(0), c(1), c(2))
        };
        let mut stable = true;
        let plate_back = |y: &mut [f64; BWD], d: f64, mass: f64| {
            let r = quat_to_matrix(&[y[3], y[4], y[5], y[6]]);
            let d3 = column(&r, 2);
            let wg = scale(mass, rod.gravity_m_s2);
            let n_far = v3(y, 7);
            let r_near = sub(v3(y, 0), scale(d, d3));
            put(y, 0, r_near);
            put(y, 7, add(n_far, wg));
            let m_near = add(
                add(v3(y, 10), scale(d, cross(d3, n_far))),
                scale(0.5 * d, cross(d3, wg)),
            );
            put(y, 10, m_near);
            for c in 0..3 {
                let o = 13 + 6 * c;
                let dd3 = cross(v3(y, o), d3);
                let dm = add(
                    add(v3(y, o + 3), scale(d, cross(dd3, n_far))),
                    scale(0.5 * d, cross(dd3, wg)),
                );
                put(y, o + 3, dm);
            }
        };
        for (k, s) in rod.sections.iter().enumerate().rev() {
            if s.plate_length_m > 0.0 || s.plate_mass_kg > 0.0 {
                plate_back(&mut y, s.plate_length_m, s.plate_mass_kg);
            }
            let f = self.flex(k, 1.0);
            let n = self.steps[k];
            let h = f.len / n as f64;
            let rhs = |y: &[f64; BWD]| f.rhs_bwd(y);
            for _ in 0..n {
                y = step(self.integrator, &rhs, &y, -h);
                // NaN fails too.
                if det3(&eta(&y)).partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
                    stable = false;
                }
            }
        }
        if rod.base_offset_m > 0.0 {
            plate_back(&mut y, rod.base_offset_m, 0.0);
        }
        let det = det3(&eta(&y));
        (stable && det > 0.0, det)
    }

    fn finish(&self, z: &(Unknowns, usize)) -> Result<Shape, SpatialError> {
        let (z, iterations) = z;
        let mut samples = Vec::new();
        let (shot, tip_state) = self.shoot_state(z, 1.0, Some(&mut samples));
        let (stable, jacobi_det) = self.jacobi(&tip_state);
        let jmm: Mat3 =
            core::array::from_fn(|i| core::array::from_fn(|j| shot.jacobian[3 + i][3 + j]));
        let residual = inf_norm(&shot.residual);
        let tip = *samples.last().expect("at least the clamp is sampled");
        if !samples.iter().all(|s| {
            s.position_m
                .iter()
                .chain(&s.orientation)
                .chain(&s.force_n)
                .chain(&s.moment_n_m)
                .all(|v| v.is_finite())
        }) {
            return Err(SpatialError::NotConverged { load_fraction: 1.0 });
        }
        Ok(Shape {
            tip,
            base_force_n: [z[0], z[1], z[2]],
            base_moment_n_m: [z[3], z[4], z[5]],
            residual,
            stable,
            jacobi_det,
            tip_jacobian_det: det3(&jmm),
            newton_iterations: *iterations,
            samples,
        })
    }
}

fn sample_of(y: &[f64], arc: f64) -> Sample {
    let q = [y[3], y[4], y[5], y[6]];
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    Sample {
        arc_length_m: arc,
        position_m: v3(y, 0),
        orientation: [q[0] / n, q[1] / n, q[2] / n, q[3] / n],
        force_n: v3(y, 7),
        moment_n_m: v3(y, 10),
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0,
        |a: f64, x| if x.is_nan() { f64::NAN } else { a.max(x.abs()) },
    )
}

/// Solves `a x = b` in place (`b` becomes `x`) by LU with partial pivoting; `false` if
/// singular.
fn solve6(a: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> bool {
    for col in 0..6 {
        let p = (col..6)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[p][col].abs().partial_cmp(&1e-300) != Some(core::cmp::Ordering::Greater) {
            return false;
        }
        a.swap(col, p);
        b.swap(col, p);
        let pivot = a[col];
        for row in col + 1..6 {
            let f = a[row][col] / pivot[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    for col in (0..6).rev() {
        let mut s = b[col];
        for k in col + 1..6 {
            s -= a[col][k] * b[k];
        }
        b[col] = s / a[col][col];
    }
    b.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The variational columns against central differences of the shooting residual, on a
    /// loaded two-section rod with plates and a base plate.
    #[test]
    fn shooting_jacobian_matches_finite_differences() {
        let mk = |ei: f64, m: Vec3| {
            Section::new(0.15, ei, ei / 1.5)
                .with_density(0.6)
                .with_moment(m)
                .with_plate(0.011, 0.01)
        };
        let rod = Rod::new(
            vec![mk(0.023, [0.2, -0.1, 0.02]), mk(0.018, [-0.05, 0.25, 0.0])],
            quat_from_axis_angle([0.2, 1.0, -0.4], 1.1),
        )
        .with_base_offset(0.011)
        .with_gravity([0.0, 0.0, -9.81])
        .with_payload(0.05)
        .with_tip_wrench([0.1, -0.2, 0.05], [0.01, 0.0, -0.02]);
        let p = Problem::new(&rod, &Options::default()).unwrap();
        let z: Unknowns = [0.3, -0.1, 1.2, 0.05, -0.08, 0.02];
        let shot = p.shoot(&z, 1.0, None);
        let scales = [
            p.force_scale,
            p.force_scale,
            p.force_scale,
            p.moment_scale,
            p.moment_scale,
            p.moment_scale,
        ];
        let mut worst = 0.0f64;
        for c in 0..6 {
            let h = 1e-6 * scales[c];
            let mut zp = z;
            zp[c] += h;
            let fp = p.shoot(&zp, 1.0, None).residual;
            zp[c] -= 2.0 * h;
            let fm = p.shoot(&zp, 1.0, None).residual;
            for i in 0..6 {
                // The Jacobian is with respect to the scaled unknowns.
                let fd = (fp[i] - fm[i]) / (2.0 * h) * scales[c];
                worst = worst.max((fd - shot.jacobian[i][c]).abs());
            }
        }
        assert!(worst < 1e-7, "{worst}");
    }

    #[test]
    fn quaternions_round_trip_through_matrices() {
        for (axis, angle) in [
            ([1.0, 0.0, 0.0], 0.3),
            ([0.3, -1.0, 2.0], 2.9),
            ([0.0, 0.0, 1.0], core::f64::consts::PI),
            ([1.0, 1.0, 0.0], 3.1),
        ] {
            let q = quat_from_axis_angle(axis, angle);
            let back = quat_from_matrix(&quat_to_matrix(&q));
            let sign = if back[0] * q[0] + back[1] * q[1] + back[2] * q[2] + back[3] * q[3] < 0.0 {
                -1.0
            } else {
                1.0
            };
            for i in 0..4 {
                assert!((sign * back[i] - q[i]).abs() < 1e-14, "{q:?} {back:?}");
            }
        }
    }
}
