//! The exact planar, inextensible, unshearable Kirchhoff rod (the elastica) of several
//! sections with rigid end plates, distributed weight, a tip payload and section torque pairs:
//! the reference that the multi-section ANCF results (plates, robot cases, calibration) are
//! measured against. Nothing here uses the finite-element model.
//!
//! # Model and conventions
//!
//! x right, y up, gravity `g` along −y; angles counter-clockwise from +x. The rod is clamped at
//! the origin with tangent angle `α` (−90° hangs down). Going out from the clamp it is made of
//!
//! 1. a rigid, massless **base plate** of length `offset_m` along `α`;
//! 2. for each section `k = 1..S`: a **flexible part** of length `L_k`, flexural rigidity
//!    `EI_k` and linear density `ρ_k`, followed by a rigid straight **end plate** of length
//!    `d_k ≥ 0` and mass `m_k ≥ 0` (weight at its middle), along the tangent at the end of
//!    the flexible part;
//! 3. the **tip**: the far end of the last plate, carrying the payload mass `m_p`.
//!
//! Section `k` is actuated by a torque pair `M_k` (N·m, positive bends counter-clockwise):
//! the energy contains `−M_k (θ(b_k) − θ(a_k))` with `a_k`, `b_k` the ends of the flexible
//! part, so the weightless rod bends into arcs of curvature `M_k / EI_k`.
//!
//! # Equations
//!
//! With `s` the arc length, `θ(s)` the tangent angle and `W(s)` the mass beyond `s` (payload,
//! plates and flexible parts distal to `s`), the internal force is known in closed form,
//! `n(s) = (0, −g W(s))` (the distal part carries only dead vertical loads). Call
//! `m(s) = EI_k θ' − M_k` inside section `k`'s flexible part (the contact moment with that
//! section's torque pair taken out); it is continuous along the whole rod and `m = 0` at the
//! free tip. Then on each flexible part
//!
//! - `θ' = (m + M_k) / EI_k`,
//! - `m' = g W(s) cos θ` (moment balance `m' + r' × n = 0`),
//! - `x' = cos θ`, `y' = sin θ`,
//!
//! with `θ(0) = α`, `x(0) = y(0) = 0`, `m(0) = m₀` unknown, and `m(tip) = 0`.
//!
//! **Across a rigid plate** of length `d`, mass `m_d` and angle `θ`, with `W_B` the mass beyond
//! its far end: `θ` is unchanged, `(x, y)` jumps by `d (cos θ, sin θ)`, and the plate's moment
//! balance gives `m_far = m_near + g cos θ · d (W_B + m_d / 2)`. The base plate is the same
//! with `m_d = 0` and `W_B` the whole mass.
//!
//! `m₀` is the bending moment at the clamp: the moment the rod exerts on its mount
//! (counter-clockwise positive); the mount holds the rod with `−m₀`. The torque pairs are
//! internal, so the global balance about the clamp is `m₀ = −g Σ mᵢ xᵢ` over every mass of
//! the rod ([`Shape::gravity_moment_about_clamp_n_m`]).
//!
//! # Solution
//!
//! A one-parameter shooting problem `F(m₀) = m(tip) = 0`. The ODE is integrated with
//! Butcher's explicit 7-stage Runge–Kutta method of order 6 (the default), the implicit
//! 3-stage Gauss–Legendre collocation method of order 6, or classical RK4 ([`Integrator`]),
//! together with the variational equations `u' = v / EI`, `v' = −g W sin θ · u` (`u`, `v`
//! the changes of `θ`, `m`), whose plate jump is `v_far = v_near − g sin θ · d (W_B + m_d/2) u`.
//!
//! - **Steps.** Inside section `k` the curvature is at most
//!   `κ_k = (|M_k| + |g| Q_k) / EI_k` with `Q_k = Σ mᵢ (sᵢ − a_k)` the first moment, along
//!   the arc, of the mass beyond the section's start (`|xᵢ − x(s)| ≤ sᵢ − s`); the step `h`
//!   makes `h (κ_k + √(|g| W(a_k) / EI_k)) ≤ 0.05` (RK6; 0.1 Gauss–Legendre, 0.015 RK4), at
//!   least 32 steps per flexible part.
//! - **Multiple shooting.** The linearised equations grow like `exp ∫ √(g W |sin θ| / EI) ds`:
//!   about e³ on the paper robot, but e⁵⁰ on eight soft hanging sections, where no double
//!   `m₀` makes `m(tip)` small. So each flexible part is cut into segments of growth at most
//!   e², with unknowns `m₀` and `(θ, m)` at every later segment start, continuity of
//!   `(θ, m)` and `m(tip) = 0` as equations, and Newton's method on them (Jacobian from the
//!   variational equations, dense LU with partial pivoting).
//!
//! Several equilibria can exist (a buckled rod pointing up, large loads):
//!
//! - [`Rod::solve`] follows the load path: gravity and payload are ramped by a factor `λ`
//!   from 0 (arcs, `m ≡ 0` exactly) to 1 with a secant predictor, a Newton corrector that
//!   must contract, and step halving, keeping only stable equilibria, on a grid of
//!   `h κ ≤ 0.25`; then Newton on the fine grid at `λ = 1`. It returns the branch continuous
//!   with the unloaded rod — the one the ANCF solver reports — or
//!   [`KirchhoffError::LostStability`] where that branch ends (a bifurcation, or a fold where
//!   the rod snaps).
//! - [`Rod::solve_near`] returns the equilibrium nearest a guess for `m₀`: every root lies in
//!   `|m₀| ≤ |g| Q₀` (the first moment about the clamp), which is scanned outward from the
//!   guess on both sides, in steps starting at half the Newton step and doubling up to 1/16
//!   of that bound; the first sign change of `F` is refined by safeguarded Newton to machine
//!   precision, then polished by multiple shooting. Roots closer together than the scan's
//!   step can be passed over: long, soft, heavy rods have so many equilibria that "nearest"
//!   is only the nearest the scan sees.
//!
//! [`Shape::stable`] is the exact stability test (the second variation is positive definite,
//! by the Riccati argument): the Jacobi field with `u(0) = 0`, `v(0) = 1` keeps `u > 0` on
//! `(0, tip]` and ends with `v(tip) > 0`; `v(tip)` changes sign exactly where an eigenvalue
//! of the second variation crosses zero.
//!
//! # Accuracy and cost
//!
//! Measured by this module's tests (release build, this machine, tip positions):
//!
//! | check | difference |
//! |---|---|
//! | RK6 vs Gauss–Legendre, paper robot with plates (hanging and horizontal, 0/30/60 g, ±200 kPa; 30 cases) | 2.7·10⁻¹³ m |
//! | RK6 vs RK4, the same | 1.2·10⁻¹¹ m |
//! | RK6 vs Gauss–Legendre, 200 random robot-like rods (1–3 sections) | 4.2·10⁻¹⁴ m |
//! | tip-loaded elastica [`crate::elastica_tip_load`], `PL²/EI` = 0.5…10 | 3.2·10⁻¹⁴ L |
//! | arcs [`crate::arc_tip`] 30°…360°; chained arcs and plates (closed form, 1001 samples) | 1.6·10⁻¹⁴ m; 3.3·10⁻¹⁵ m |
//! | plate weight vs the same mass as payload at its middle | 4·10⁻¹⁸ m |
//! | one section vs the same cut into three (large deflection) | 4.4·10⁻¹⁵ m |
//! | global moment balance `m₀ + g Σ mᵢ xᵢ`, paper robot | 1.4·10⁻¹⁴ N·m |
//! | small-deflection formulas at `δ = 10⁻⁵ L` (`wL⁴/8EI`, `PL³/3EI`, `Pa²(3L − a)/6EI`) | ≤ 1.0·10⁻¹⁰ relative, the size of the nonlinear terms |
//!
//! Observed orders: RK6 5.98, Gauss–Legendre 6.00, RK4 4.01. A load-path solve of the
//! two-section robot takes about 0.25 ms (17 passes along the rod, most on the coarse grid),
//! a solve near a guess 1 % off about 0.6 ms (14 passes).

mod integrate;
pub(crate) mod load_path;
pub(crate) mod rk;
mod shooting;
#[cfg(test)]
mod tests;

use core::fmt;

use integrate::{step, Flex};
use shooting::Problem;

/// Standard gravity, m/s² (the robot files' default).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;
/// The paper robot's end plates, m: about (175 − 152.8) mm / 2 per section face ([`Rod::paper`]).
pub const PAPER_PLATE_LENGTH_M: f64 = 0.011;
/// The mass of one of those plates, kg.
pub const PAPER_PLATE_MASS_KG: f64 = 0.010;

/// `h κ` the automatic step count aims at: RK4's global error scales as `(h κ)⁴`.
const RK4_STEP_CURVATURE: f64 = 1.5e-2;
/// The same for Butcher's explicit order-6 method.
const RK6_STEP_CURVATURE: f64 = 5e-2;
/// The same for the order-6 Gauss–Legendre method.
const GL6_STEP_CURVATURE: f64 = 0.1;
/// Fewest steps per flexible part (automatic rule).
const MIN_STEPS: usize = 32;
/// Most steps per flexible part: a bound on memory and time for absurd inputs.
const MAX_STEPS: usize = 1 << 20;
/// Largest growth exponent `∫ √(g W / EI) ds` of one multiple-shooting segment.
const MAX_SEGMENT_GROWTH: f64 = 2.0;
/// Most segments per flexible part.
const MAX_SEGMENTS: usize = 32;
/// Newton stops when the scaled correction (rad; moment / moment scale) is below this...
const NEWTON_TOLERANCE: f64 = 1e-13;
/// ...or when it stops shrinking below this (rounding noise).
const NEWTON_NOISE: f64 = 1e-10;
/// `h κ` of the load path's grid: it only has to stay on the branch, the final Newton solve
/// at full load is on the fine grid.
const PATH_STEP_CURVATURE: f64 = 0.25;

/// One section: a flexible part and the rigid plate after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Length of the flexible part, m.
    pub length_m: f64,
    /// Flexural rigidity of the flexible part, N·m².
    pub ei_n_m2: f64,
    /// Mass per unit length of the flexible part, kg/m.
    pub linear_density_kg_m: f64,
    /// Torque pair actuating the section, N·m (positive bends counter-clockwise).
    pub torque_n_m: f64,
    /// Length of the rigid plate after the flexible part, m (0: none).
    pub plate_length_m: f64,
    /// Mass of that plate, kg (its weight acts at its middle).
    pub plate_mass_kg: f64,
}

impl Section {
    /// A weightless, unactuated section without plate.
    pub fn new(length_m: f64, ei_n_m2: f64) -> Self {
        Section {
            length_m,
            ei_n_m2,
            linear_density_kg_m: 0.0,
            torque_n_m: 0.0,
            plate_length_m: 0.0,
            plate_mass_kg: 0.0,
        }
    }

    /// The same section with a linear density, kg/m.
    pub fn with_density(mut self, kg_m: f64) -> Self {
        self.linear_density_kg_m = kg_m;
        self
    }

    /// The same section with a torque pair, N·m.
    pub fn with_torque(mut self, n_m: f64) -> Self {
        self.torque_n_m = n_m;
        self
    }

    /// The same section with an end plate of this length (m) and mass (kg).
    pub fn with_plate(mut self, length_m: f64, mass_kg: f64) -> Self {
        self.plate_length_m = length_m;
        self.plate_mass_kg = mass_kg;
        self
    }
}

/// The whole rod: sections from the base out, mounting, gravity and payload.
#[derive(Clone, Debug, PartialEq)]
pub struct Rod {
    /// Sections from the base to the tip.
    pub sections: Vec<Section>,
    /// Tangent angle at the clamp, rad (−π/2 hangs down).
    pub base_angle_rad: f64,
    /// Length of the rigid, massless base plate before the first section, m.
    pub base_offset_m: f64,
    /// Gravitational acceleration along −y, m/s².
    pub gravity_m_s2: f64,
    /// Mass hanging at the tip, kg.
    pub payload_kg: f64,
}

impl Rod {
    /// A rod of these sections clamped at `base_angle_rad`, no base plate, standard gravity,
    /// no payload.
    pub fn new(sections: Vec<Section>, base_angle_rad: f64) -> Self {
        Rod {
            sections,
            base_angle_rad,
            base_offset_m: 0.0,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            payload_kg: 0.0,
        }
    }

    /// The same rod with a base plate of this length, m.
    pub fn with_base_offset(mut self, m: f64) -> Self {
        self.base_offset_m = m;
        self
    }

    /// The same rod under this gravity, m/s² (0: weightless).
    pub fn with_gravity(mut self, m_s2: f64) -> Self {
        self.gravity_m_s2 = m_s2;
        self
    }

    /// The same rod with a payload at the tip, kg.
    pub fn with_payload(mut self, kg: f64) -> Self {
        self.payload_kg = kg;
        self
    }

    /// The paper robot ([`ancf_core::Robot::paper`]'s section lengths, `EI`, linear
    /// densities, chamber coefficients and gravity) with its end plates
    /// ([`PAPER_PLATE_LENGTH_M`], [`PAPER_PLATE_MASS_KG`]) and a base plate of the same
    /// length, clamped at `base_deg` degrees, with a tip payload (kg). A signed pressure per
    /// section (kPa) feeds one chamber: the first for `P ≥ 0`, the second otherwise, so the
    /// torque is `M = S · |P|` with that chamber's signed coefficient `S`.
    pub fn paper(base_deg: f64, p_kpa: [f64; 2], payload_kg: f64) -> Self {
        let robot = ancf_core::Robot::<f64>::paper();
        let sections = robot
            .sections()
            .iter()
            .zip(p_kpa)
            .map(|(s, p)| {
                let [pos, neg] = [s.chamber_coefficients_m3[0], s.chamber_coefficients_m3[1]];
                let s_m3 = if p >= 0.0 { pos } else { neg };
                Section::new(s.length_m, s.ei_n_m2)
                    .with_density(s.linear_density_kg_m)
                    .with_torque(s_m3 * p.abs() * 1e3)
                    .with_plate(PAPER_PLATE_LENGTH_M, PAPER_PLATE_MASS_KG)
            })
            .collect();
        Rod::new(sections, base_deg.to_radians())
            .with_gravity(robot.gravity_m_s2())
            .with_payload(payload_kg)
            .with_base_offset(PAPER_PLATE_LENGTH_M)
    }

    /// Total arc length from the clamp to the tip, plates included, m.
    pub fn length_m(&self) -> f64 {
        self.base_offset_m
            + self
                .sections
                .iter()
                .map(|s| s.length_m + s.plate_length_m)
                .sum::<f64>()
    }

    /// Total mass, payload included, kg.
    pub fn mass_kg(&self) -> f64 {
        self.payload_kg
            + self
                .sections
                .iter()
                .map(|s| s.linear_density_kg_m * s.length_m + s.plate_mass_kg)
                .sum::<f64>()
    }

    /// The equilibrium continuous with the unloaded rod (load path), default options.
    pub fn solve(&self) -> Result<Shape, KirchhoffError> {
        self.solve_with(&Options::default())
    }

    /// The equilibrium whose clamp moment is nearest `base_moment_guess_n_m` (N·m; clamped
    /// to the range every equilibrium lies in), default options.
    pub fn solve_near(&self, base_moment_guess_n_m: f64) -> Result<Shape, KirchhoffError> {
        self.solve_near_with(base_moment_guess_n_m, &Options::default())
    }

    /// [`Rod::solve`] with explicit options.
    pub fn solve_with(&self, options: &Options) -> Result<Shape, KirchhoffError> {
        let p = Problem::new(self, options)?;
        let z = if p.weightless() {
            p.unloaded()
        } else {
            p.follow_load_path(options.load_steps)?
        };
        p.finish(&z, 1.0)
    }

    /// [`Rod::solve_near`] with explicit options.
    pub fn solve_near_with(
        &self,
        base_moment_guess_n_m: f64,
        options: &Options,
    ) -> Result<Shape, KirchhoffError> {
        if !base_moment_guess_n_m.is_finite() {
            return Err(KirchhoffError::InvalidInput {
                what: "base moment guess".into(),
                reason: "must be finite",
            });
        }
        let p = Problem::new(self, options)?;
        let z = if p.weightless() {
            p.unloaded()
        } else {
            p.nearest_root(base_moment_guess_n_m)?
        };
        p.finish(&z, 1.0)
    }

    fn validate(&self) -> Result<(), KirchhoffError> {
        let bad = |what: String, reason| Err(KirchhoffError::InvalidInput { what, reason });
        if self.sections.is_empty() {
            return bad("sections".into(), "at least one section is needed");
        }
        for (i, s) in self.sections.iter().enumerate() {
            let k = i + 1;
            if !(s.length_m.is_finite() && s.length_m > 0.0) {
                return bad(
                    format!("section {k} length_m"),
                    "must be finite and positive",
                );
            }
            if !(s.ei_n_m2.is_finite() && s.ei_n_m2 > 0.0) {
                return bad(
                    format!("section {k} ei_n_m2"),
                    "must be finite and positive",
                );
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
            if !s.torque_n_m.is_finite() {
                return bad(format!("section {k} torque_n_m"), "must be finite");
            }
        }
        if !self.base_angle_rad.is_finite() {
            return bad("base_angle_rad".into(), "must be finite");
        }
        if !self.gravity_m_s2.is_finite() {
            return bad("gravity_m_s2".into(), "must be finite");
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
    /// Classical explicit Runge–Kutta, order 4 (a check of a different order).
    Rk4,
    /// Implicit 3-stage Gauss–Legendre collocation, order 6 (the independent check).
    GaussLegendre6,
}

/// How to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The integrator.
    pub integrator: Integrator,
    /// Steps per flexible part (rounded up to a multiple of its shooting segments, which
    /// is 1 unless it is long, soft and heavy); `None` derives them from a curvature bound
    /// (module docs).
    pub steps_per_section: Option<usize>,
    /// The load path's first step is `1 / load_steps` of the load; the step doubles after
    /// each accepted one and halves after each rejected one, down to 10⁻⁶.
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
pub enum KirchhoffError {
    /// A rod or option value is out of range.
    InvalidInput {
        /// Which value.
        what: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// No sign change of the tip moment was found over the whole range of clamp moments.
    NoEquilibrium,
    /// An iteration did not converge.
    NotConverged {
        /// Which one.
        what: &'static str,
    },
    /// The branch continuous with the unloaded rod stops being stable (a fold or a
    /// bifurcation) before full load.
    LostStability {
        /// The last load factor `λ` (gravity and payload scaled by it) solved stably.
        load_fraction: f64,
    },
}

impl fmt::Display for KirchhoffError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KirchhoffError::InvalidInput { what, reason } => write!(f, "{what} {reason}"),
            KirchhoffError::NoEquilibrium => {
                write!(f, "no equilibrium found: the tip moment never changes sign")
            }
            KirchhoffError::NotConverged { what } => write!(f, "{what} did not converge"),
            KirchhoffError::LostStability { load_fraction } => write!(
                f,
                "the equilibrium branch of the unloaded rod loses stability after {:.6} of \
                 the load",
                load_fraction
            ),
        }
    }
}

impl std::error::Error for KirchhoffError {}

/// Position and tangent angle of one point of the rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Tangent angle, rad, counter-clockwise from +x (continuous, not wrapped).
    pub angle_rad: f64,
}

/// The marked points of one section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionPoses {
    /// Start of the flexible part (the previous plate's far end, or the base plate's).
    pub start: Pose,
    /// End of the flexible part (the plate's near face).
    pub flexible_end: Pose,
    /// Far end of the plate (the distal face: calibration's marker `s_k`, or the tip).
    pub plate_end: Pose,
}

/// One point of the backbone with its bending moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Arc length from the clamp, plates included, m.
    pub arc_length_m: f64,
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Tangent angle, rad.
    pub angle_rad: f64,
    /// The continuous bending moment `m` (module docs), N·m.
    pub moment_n_m: f64,
}

/// An equilibrium of a [`Rod`].
#[derive(Clone, Debug)]
pub struct Shape {
    /// The far end of the last plate.
    pub tip: Pose,
    /// Per section, from the base out.
    pub sections: Vec<SectionPoses>,
    /// Bending moment at the clamp `m₀`, N·m (the rod's moment on its mount).
    pub base_moment_n_m: f64,
    /// `m(tip)` left by the shooting, N·m (0 up to rounding).
    pub tip_moment_residual_n_m: f64,
    /// Whether the equilibrium is stable (second variation positive definite).
    pub stable: bool,
    rod: Rod,
    flex: Vec<FlexRecord>,
    samples: Vec<Sample>,
    integrator: Integrator,
}

#[derive(Clone, Copy, Debug)]
struct FlexRecord {
    part: Flex,
    /// Mass beyond the far end of the section's plate, kg.
    w_plate_end: f64,
    /// Arc length at the start of the flexible part, m.
    s0: f64,
    steps: usize,
    /// Index of its first node in `samples`.
    first: usize,
}

impl Shape {
    /// The rod this is an equilibrium of.
    pub fn rod(&self) -> &Rod {
        &self.rod
    }

    /// The backbone at the integrator's nodes: the clamp, every step of every flexible part
    /// and every plate's far end, in order of arc length.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The backbone at arc length `s_m` from the clamp (plates included), as accurate as the
    /// nodes (one partial integrator step from the node before); `None` outside the rod.
    pub fn sample(&self, s_m: f64) -> Option<Sample> {
        let total = self.samples.last()?.arc_length_m;
        if !(0.0..=total).contains(&s_m) {
            return None;
        }
        let along = |a: &Sample, ds: f64| Sample {
            arc_length_m: s_m,
            x_m: a.x_m + ds * a.angle_rad.cos(),
            y_m: a.y_m + ds * a.angle_rad.sin(),
            angle_rad: a.angle_rad,
            moment_n_m: f64::NAN,
        };
        // The base plate: massless, so the moment varies linearly along it.
        let base = |a: &Sample, b: &Sample| {
            let ds = s_m - a.arc_length_m;
            let t = if b.arc_length_m > a.arc_length_m {
                ds / (b.arc_length_m - a.arc_length_m)
            } else {
                0.0
            };
            Sample {
                moment_n_m: a.moment_n_m + t * (b.moment_n_m - a.moment_n_m),
                ..along(a, ds)
            }
        };
        // A section's plate: `m' = g W cos θ`, with the plate's weight at its middle.
        let plate = |a: &Sample, f: &FlexRecord, d: f64, mass: f64| {
            let t = s_m - a.arc_length_m;
            let g_cos = f.part.g * a.angle_rad.cos();
            let near = t.min(0.5 * d);
            let far = (t - 0.5 * d).max(0.0);
            Sample {
                moment_n_m: a.moment_n_m
                    + g_cos * ((f.w_plate_end + mass) * near + f.w_plate_end * far),
                ..along(a, t)
            }
        };
        let first_flex = self.flex.first()?;
        if s_m <= first_flex.s0 {
            return Some(base(&self.samples[0], &self.samples[first_flex.first]));
        }
        for (k, f) in self.flex.iter().enumerate() {
            let end = f.s0 + f.part.len;
            if s_m <= end {
                let h = f.part.len / f.steps as f64;
                let i = (((s_m - f.s0) / h) as usize).min(f.steps - 1);
                let node = &self.samples[f.first + i];
                let mut y0 = [0.0; 10];
                y0[..4].copy_from_slice(&[node.angle_rad, node.moment_n_m, node.x_m, node.y_m]);
                let y = step(
                    self.integrator,
                    &f.part,
                    i as f64 * h,
                    &y0,
                    s_m - node.arc_length_m,
                );
                return Some(Sample {
                    arc_length_m: s_m,
                    x_m: y[2],
                    y_m: y[3],
                    angle_rad: y[0],
                    moment_n_m: y[1],
                });
            }
            let near = &self.samples[f.first + f.steps];
            let s = &self.rod.sections[k];
            if s_m <= end + s.plate_length_m {
                return Some(plate(near, f, s.plate_length_m, s.plate_mass_kg));
            }
        }
        self.samples.last().copied()
    }

    /// `−g Σ mᵢ xᵢ` over every mass of the rod (3-point Gauss–Legendre quadrature on each
    /// step of the flexible parts, through [`Shape::sample`]; plates at their middles, the
    /// payload at the tip), N·m: the moment of the weights about the clamp, which
    /// equilibrium makes equal to [`Shape::base_moment_n_m`].
    pub fn gravity_moment_about_clamp_n_m(&self) -> f64 {
        let r = (0.6f64).sqrt() / 2.0;
        let gauss = [
            (0.5 - r, 5.0 / 18.0),
            (0.5, 4.0 / 9.0),
            (0.5 + r, 5.0 / 18.0),
        ];
        let mut first_moment = self.rod.payload_kg * self.tip.x_m;
        for (k, f) in self.flex.iter().enumerate() {
            let n = f.steps;
            let h = f.part.len / n as f64;
            let mut sum = 0.0;
            for i in 0..n {
                for (t, w) in gauss {
                    let s = f.s0 + (i as f64 + t) * h;
                    sum += w * self.sample(s).map_or(f64::NAN, |p| p.x_m);
                }
            }
            first_moment += f.part.rho * h * sum;
            let s = &self.rod.sections[k];
            let near = &self.samples[f.first + n];
            let middle = near.x_m + 0.5 * s.plate_length_m * near.angle_rad.cos();
            first_moment += s.plate_mass_kg * middle;
        }
        -self.rod.gravity_m_s2 * first_moment
    }
}
