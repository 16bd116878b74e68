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

use core::fmt;

/// Standard gravity, m/s² (the robot files' default).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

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
/// Most load steps (accepted or not) of one load path.
const MAX_LOAD_STEPS: usize = 2000;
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

/// ODE state: `[θ, m, x, y]` and three variational columns `(u, v)` of `∂(θ, m)`: with
/// respect to the segment's initial `θ`, to its initial `m`, and the Jacobi field of the
/// stability test (module docs).
type State = [f64; 10];

/// Where the first variational column sits in a [`State`].
const COLUMNS: [usize; 3] = [4, 6, 8];

/// One flexible part, with the load factor already applied to gravity.
#[derive(Clone, Copy, Debug)]
struct Flex {
    len: f64,
    ei: f64,
    torque: f64,
    rho: f64,
    /// Gravity times load factor, m/s².
    g: f64,
    /// Mass beyond the end of the flexible part (its plate included), kg.
    w_end: f64,
}

impl Flex {
    /// Right-hand side at local arc length `s` (from the part's start).
    #[inline]
    fn rhs(&self, s: f64, y: &State) -> State {
        let (sn, cs) = y[0].sin_cos();
        let gw = self.g * (self.w_end + self.rho * (self.len - s));
        let gws = gw * sn;
        [
            (y[1] + self.torque) / self.ei,
            gw * cs,
            cs,
            sn,
            y[5] / self.ei,
            -gws * y[4],
            y[7] / self.ei,
            -gws * y[6],
            y[9] / self.ei,
            -gws * y[8],
        ]
    }
}

#[inline]
fn axpy(y: &State, h: f64, k: &State) -> State {
    core::array::from_fn(|i| y[i] + h * k[i])
}

fn rk4_step(f: &Flex, s: f64, y: &State, h: f64) -> State {
    let k1 = f.rhs(s, y);
    let k2 = f.rhs(s + 0.5 * h, &axpy(y, 0.5 * h, &k1));
    let k3 = f.rhs(s + 0.5 * h, &axpy(y, 0.5 * h, &k2));
    let k4 = f.rhs(s + h, &axpy(y, h, &k3));
    core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// One step of Butcher's 7-stage explicit method of order 6 (J. C. Butcher, "On Runge–Kutta
/// processes of high order", J. Austral. Math. Soc. 4, 1964).
fn rk6_step(f: &Flex, s: f64, y: &State, h: f64) -> State {
    let k1 = f.rhs(s, y);
    let k2 = f.rhs(s + h / 3.0, &axpy(y, h / 3.0, &k1));
    let k3 = f.rhs(s + 2.0 * h / 3.0, &axpy(y, 2.0 * h / 3.0, &k2));
    let y4 = core::array::from_fn(|i| y[i] + h * (k1[i] / 12.0 + k2[i] / 3.0 - k3[i] / 12.0));
    let k4 = f.rhs(s + h / 3.0, &y4);
    let y5 = core::array::from_fn(|i| {
        y[i] + h * (-k1[i] / 16.0 + 9.0 / 8.0 * k2[i] - 3.0 / 16.0 * k3[i] - 3.0 / 8.0 * k4[i])
    });
    let k5 = f.rhs(s + h / 2.0, &y5);
    let y6 = core::array::from_fn(|i| {
        y[i] + h * (9.0 / 8.0 * k2[i] - 3.0 / 8.0 * k3[i] - 3.0 / 4.0 * k4[i] + k5[i] / 2.0)
    });
    let k6 = f.rhs(s + h / 2.0, &y6);
    let y7 = core::array::from_fn(|i| {
        y[i] + h
            * (9.0 / 44.0 * k1[i] - 9.0 / 11.0 * k2[i] + 63.0 / 44.0 * k3[i] + 18.0 / 11.0 * k4[i]
                - 16.0 / 11.0 * k6[i])
    });
    let k7 = f.rhs(s + h, &y7);
    core::array::from_fn(|i| {
        y[i] + h
            * (11.0 / 120.0 * (k1[i] + k7[i]) + 27.0 / 40.0 * (k3[i] + k4[i])
                - 4.0 / 15.0 * (k5[i] + k6[i]))
    })
}

/// One step of the 3-stage Gauss–Legendre method; the stage equations are solved by
/// fixed-point iteration, which contracts by about `h κ` per sweep at these step sizes.
fn gl6_step(f: &Flex, s: f64, y: &State, h: f64) -> State {
    let r15 = 15f64.sqrt();
    let c = [0.5 - r15 / 10.0, 0.5, 0.5 + r15 / 10.0];
    let a = [
        [5.0 / 36.0, 2.0 / 9.0 - r15 / 15.0, 5.0 / 36.0 - r15 / 30.0],
        [5.0 / 36.0 + r15 / 24.0, 2.0 / 9.0, 5.0 / 36.0 - r15 / 24.0],
        [5.0 / 36.0 + r15 / 30.0, 2.0 / 9.0 + r15 / 15.0, 5.0 / 36.0],
    ];
    let b = [5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0];
    let k0 = f.rhs(s + 0.5 * h, y);
    let mut k = [k0; 3];
    // Per component: the largest change of a stage derivative over its size.
    let mut worst = f64::INFINITY;
    for _ in 0..100 {
        let mut next = k;
        for (i, n) in next.iter_mut().enumerate() {
            let yi: State = core::array::from_fn(|j| {
                y[j] + h * (a[i][0] * k[0][j] + a[i][1] * k[1][j] + a[i][2] * k[2][j])
            });
            *n = f.rhs(s + c[i] * h, &yi);
        }
        worst = (0..y.len())
            .map(|j| {
                let size = (0..3).map(|i| next[i][j].abs()).fold(0.0, f64::max);
                let change = (0..3)
                    .map(|i| (next[i][j] - k[i][j]).abs())
                    .fold(0.0, f64::max);
                if change == 0.0 {
                    0.0
                } else {
                    change / size
                }
            })
            .fold(0.0, f64::max);
        k = next;
        if worst <= 4.0 * f64::EPSILON {
            break;
        }
    }
    // (Written so that NaN fails too.)
    if worst.is_nan() || worst > 1e-12 {
        // The iteration does not contract (a step far too long): fail the shot.
        return [f64::NAN; 10];
    }
    core::array::from_fn(|j| y[j] + h * (b[0] * k[0][j] + b[1] * k[1][j] + b[2] * k[2][j]))
}

fn step(integrator: Integrator, f: &Flex, s: f64, y: &State, h: f64) -> State {
    match integrator {
        Integrator::Rk6 => rk6_step(f, s, y, h),
        Integrator::Rk4 => rk4_step(f, s, y, h),
        Integrator::GaussLegendre6 => gl6_step(f, s, y, h),
    }
}

/// A stretch of one flexible part integrated from its own initial `(θ, m)` (multiple
/// shooting); the base plate comes before segment 0, a section's plate after its last
/// segment.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    section: usize,
    /// Index of its first step in the section's flexible part.
    first: usize,
    steps: usize,
}

/// Step counts per flexible part and their segments.
#[derive(Clone, Debug, PartialEq)]
struct Grid {
    steps: Vec<usize>,
    segments: Vec<Segment>,
}

impl Grid {
    /// Section `k` cut into `pieces[k]` segments of `per_piece[k]` steps each.
    fn new(pieces: &[usize], per_piece: &[usize]) -> Self {
        let mut segments = Vec::new();
        for (section, (&p, &q)) in pieces.iter().zip(per_piece).enumerate() {
            for i in 0..p {
                segments.push(Segment {
                    section,
                    first: i * q,
                    steps: q,
                });
            }
        }
        let steps = pieces.iter().zip(per_piece).map(|(p, q)| p * q).collect();
        Grid { steps, segments }
    }

    /// Unknowns of the multiple-shooting system: `m₀`, then `(θ, m)` at each later
    /// segment's start.
    fn unknowns(&self) -> usize {
        2 * self.segments.len() - 1
    }
}

/// What a single shot from the clamp returns.
#[derive(Clone, Copy, Debug)]
struct Shot {
    /// `F(m₀) = m(tip)`, N·m.
    m_tip: f64,
    /// `F'(m₀) = v(tip)` (the Jacobi field, not normalised).
    slope: f64,
}

/// The multiple-shooting residual at some unknowns.
struct Residual {
    /// Continuity defects `(θ, m)` at each later segment's start, then `m(tip)`.
    values: Vec<f64>,
    /// Row-major Jacobian of `values` with respect to the unknowns.
    jacobian: Vec<f64>,
    /// The stability test (module docs) passed.
    stable: bool,
}

/// A validated rod with its mass tables and grids.
struct Problem<'a> {
    rod: &'a Rod,
    integrator: Integrator,
    fine: Grid,
    coarse: Grid,
    /// Mass beyond the end of each flexible part (plate included), kg.
    w_flex_end: Vec<f64>,
    /// Mass beyond each plate's far end, kg.
    w_plate_end: Vec<f64>,
    w_total: f64,
    /// Arc length at the start of each flexible part, m.
    flex_start: Vec<f64>,
    /// Bound on `|m₀|` over all equilibria at full load, N·m.
    moment_bound: f64,
    /// A moment scale for tolerances, N·m.
    moment_scale: f64,
}

impl<'a> Problem<'a> {
    fn new(rod: &'a Rod, options: &Options) -> Result<Self, KirchhoffError> {
        rod.validate()?;
        if options.load_steps == 0 {
            return Err(KirchhoffError::InvalidInput {
                what: "load_steps".into(),
                reason: "must be at least 1",
            });
        }
        let n = rod.sections.len();
        let g = rod.gravity_m_s2.abs();
        // Walking in from the tip: the mass beyond the current point and its first moment
        // about it along the arc, `Q = Σ mᵢ (sᵢ − s)`; `|x(sᵢ) − x(s)| ≤ sᵢ − s` makes
        // `g Q` a bound on the moment of the weights about any point of the rod.
        let mut w_flex_end = vec![0.0; n];
        let mut w_plate_end = vec![0.0; n];
        let mut w_flex_start = vec![0.0; n];
        let mut q_flex_start = vec![0.0; n];
        let (mut w, mut q) = (rod.payload_kg, 0.0);
        for (k, s) in rod.sections.iter().enumerate().rev() {
            w_plate_end[k] = w;
            q += w * s.plate_length_m + 0.5 * s.plate_mass_kg * s.plate_length_m;
            w += s.plate_mass_kg;
            w_flex_end[k] = w;
            let rho_l = s.linear_density_kg_m * s.length_m;
            q += w * s.length_m + 0.5 * rho_l * s.length_m;
            w += rho_l;
            w_flex_start[k] = w;
            q_flex_start[k] = q;
        }
        q += w * rod.base_offset_m;
        let length = rod.length_m();
        let moment_bound = g * q;
        let max_torque = rod
            .sections
            .iter()
            .map(|s| s.torque_n_m.abs())
            .fold(0.0, f64::max);
        let max_ei = rod.sections.iter().map(|s| s.ei_n_m2).fold(0.0, f64::max);
        let moment_scale = moment_bound + max_torque + 1e-6 * max_ei / length;
        let target = match options.integrator {
            Integrator::Rk6 => RK6_STEP_CURVATURE,
            Integrator::Rk4 => RK4_STEP_CURVATURE,
            Integrator::GaussLegendre6 => GL6_STEP_CURVATURE,
        };
        let mut pieces = Vec::with_capacity(n);
        let mut fine = Vec::with_capacity(n);
        let mut coarse = Vec::with_capacity(n);
        let mut flex_start = Vec::with_capacity(n);
        let mut arc = rod.base_offset_m;
        for (k, s) in rod.sections.iter().enumerate() {
            flex_start.push(arc);
            arc += s.length_m + s.plate_length_m;
            // The linearised equations grow at most like exp(∫ √(g W / EI) ds): segments
            // of growth ≤ e² keep each initial-value problem well conditioned.
            let growth = s.length_m * (g * w_flex_start[k] / s.ei_n_m2).sqrt();
            let p = (growth / MAX_SEGMENT_GROWTH).ceil().max(1.0);
            // A bound on the curvature and on the Jacobi field's wave number in the part.
            let kappa = (s.torque_n_m.abs() + g * q_flex_start[k]) / s.ei_n_m2
                + (g * w_flex_start[k] / s.ei_n_m2).sqrt();
            let count = |n: f64| {
                if n.is_finite() {
                    (n.max(1.0) as usize).min(MAX_STEPS)
                } else {
                    MAX_STEPS
                }
            };
            let p = count(p).min(MAX_SEGMENTS);
            let n_fine = match options.steps_per_section {
                Some(n) if !(2..=MAX_STEPS).contains(&n) => {
                    return Err(KirchhoffError::InvalidInput {
                        what: "steps_per_section".into(),
                        reason: "must be between 2 and 2^20",
                    })
                }
                Some(n) => n,
                None => count((s.length_m * kappa / target).ceil()).max(MIN_STEPS),
            };
            let n_coarse = count((s.length_m * kappa / PATH_STEP_CURVATURE).ceil()).max(8);
            let q_fine = n_fine.div_ceil(p);
            pieces.push(p);
            fine.push(q_fine);
            coarse.push(n_coarse.div_ceil(p).min(q_fine));
        }
        Ok(Problem {
            rod,
            integrator: options.integrator,
            fine: Grid::new(&pieces, &fine),
            coarse: Grid::new(&pieces, &coarse),
            w_flex_end,
            w_plate_end,
            w_total: w,
            flex_start,
            moment_bound,
            moment_scale,
        })
    }

    fn weightless(&self) -> bool {
        self.moment_bound == 0.0
    }

    /// The unknowns of the weightless rod (arcs, `m ≡ 0`) on the fine grid.
    fn unloaded(&self) -> Vec<f64> {
        let mut z = Vec::new();
        self.shoot(0.0, 0.0, &self.fine, Some(&mut z));
        z
    }

    fn flex(&self, k: usize, load: f64) -> Flex {
        let s = &self.rod.sections[k];
        Flex {
            len: s.length_m,
            ei: s.ei_n_m2,
            torque: s.torque_n_m,
            rho: s.linear_density_kg_m,
            g: load * self.rod.gravity_m_s2,
            w_end: self.w_flex_end[k],
        }
    }

    /// Integrates segment `j` of `grid` from `y` (at the clamp for `j = 0`, else at the
    /// segment's start), applying the base plate before segment 0 and the section's plate
    /// after its last segment; records the nodes after `y` into `record` when given. Returns
    /// the end state and whether the Jacobi field's `u` stayed positive.
    fn run(
        &self,
        grid: &Grid,
        j: usize,
        load: f64,
        mut y: State,
        mut record: Option<&mut Vec<Sample>>,
    ) -> (State, bool) {
        let seg = grid.segments[j];
        let k = seg.section;
        let f = self.flex(k, load);
        let n = grid.steps[k];
        let h = f.len / n as f64;
        let push = |r: &mut Vec<Sample>, arc: f64, y: &State| {
            r.push(Sample {
                arc_length_m: arc,
                x_m: y[2],
                y_m: y[3],
                angle_rad: y[0],
                moment_n_m: y[1],
            })
        };
        if j == 0 {
            // Massless base plate carrying everything: u = 0 along it, so no column jumps.
            let d = self.rod.base_offset_m;
            let (sn, cs) = y[0].sin_cos();
            y[1] += f.g * cs * d * self.w_total;
            y[2] += d * cs;
            y[3] += d * sn;
            if let Some(r) = record.as_deref_mut() {
                if d > 0.0 {
                    push(r, d, &y);
                }
            }
        }
        let mut u_positive = true;
        let s0 = self.flex_start[k];
        for i in seg.first..seg.first + seg.steps {
            y = step(self.integrator, &f, i as f64 * h, &y, h);
            u_positive &= y[8] > 0.0;
            if let Some(r) = record.as_deref_mut() {
                push(r, s0 + (i + 1) as f64 * h, &y);
            }
        }
        if seg.first + seg.steps == n {
            let s = &self.rod.sections[k];
            let d = s.plate_length_m;
            let (sn, cs) = y[0].sin_cos();
            let lever = f.g * d * (self.w_plate_end[k] + 0.5 * s.plate_mass_kg);
            y[1] += lever * cs;
            for c in COLUMNS {
                y[c + 1] -= lever * sn * y[c];
            }
            y[2] += d * cs;
            y[3] += d * sn;
            if let Some(r) = record {
                push(r, s0 + f.len + d, &y);
            }
        }
        (y, u_positive)
    }

    /// Single shooting from the clamp with `m(0) = m0`; writes the unknowns of the
    /// multiple-shooting system along this trajectory into `unknowns` when given.
    fn shoot(&self, m0: f64, load: f64, grid: &Grid, mut unknowns: Option<&mut Vec<f64>>) -> Shot {
        #[cfg(test)]
        tests::SHOTS.with(|c| c.set(c.get() + 1));
        let mut y: State = [0.0; 10];
        y[0] = self.rod.base_angle_rad;
        y[1] = m0;
        y[9] = 1.0;
        if let Some(z) = unknowns.as_deref_mut() {
            z.clear();
            z.push(m0);
        }
        for j in 0..grid.segments.len() {
            if j > 0 {
                if let Some(z) = unknowns.as_deref_mut() {
                    z.extend([y[0], y[1]]);
                }
            }
            y = self.run(grid, j, load, y, None).0;
        }
        Shot {
            m_tip: y[1],
            slope: y[9],
        }
    }

    /// The segment start state for the unknowns `z`, with the Jacobi field `jacobi`
    /// scaled to unit size (only its sign pattern matters) and positions `(x, y)`.
    fn start(&self, z: &[f64], j: usize, jacobi: (f64, f64), position: (f64, f64)) -> State {
        let (theta, m) = if j == 0 {
            (self.rod.base_angle_rad, z[0])
        } else {
            (z[2 * j - 1], z[2 * j])
        };
        let size = jacobi.0.hypot(jacobi.1);
        [
            theta,
            m,
            position.0,
            position.1,
            1.0,
            0.0,
            0.0,
            1.0,
            jacobi.0 / size,
            jacobi.1 / size,
        ]
    }

    /// The multiple-shooting residual and Jacobian at `z`.
    fn residual(&self, z: &[f64], load: f64, grid: &Grid) -> Residual {
        #[cfg(test)]
        tests::SHOTS.with(|c| c.set(c.get() + 1));
        let n = grid.unknowns();
        let last = grid.segments.len() - 1;
        let mut values = vec![0.0; n];
        let mut jacobian = vec![0.0; n * n];
        let mut jacobi = (0.0, 1.0);
        let mut stable = true;
        for j in 0..=last {
            let (e, positive) = self.run(grid, j, load, self.start(z, j, jacobi, (0.0, 0.0)), None);
            stable &= positive;
            jacobi = (e[8], e[9]);
            // Rows 2j, 2j + 1: the end (θ, m) of segment j minus the next start.
            let rows: &[(usize, usize)] = if j < last {
                &[(2 * j, 0), (2 * j + 1, 1)]
            } else {
                &[(2 * j, 1)]
            };
            for &(row, what) in rows {
                values[row] = e[what] - if j < last { z[2 * j + 1 + what] } else { 0.0 };
                let at = |col: usize| row * n + col;
                // Columns: ∂/∂θ_j at e[4 + what], ∂/∂m_j at e[6 + what] (θ_0 is fixed).
                if j == 0 {
                    jacobian[at(0)] = e[6 + what];
                } else {
                    jacobian[at(2 * j - 1)] = e[4 + what];
                    jacobian[at(2 * j)] = e[6 + what];
                }
                if j < last {
                    jacobian[at(2 * j + 1 + what)] = -1.0;
                }
            }
        }
        Residual {
            values,
            jacobian,
            stable: stable && jacobi.1 > 0.0,
        }
    }

    /// Scaled size of a change of the unknowns: radians for angles, the moment scale for
    /// moments.
    fn size(&self, dz: &[f64]) -> f64 {
        dz.iter()
            .enumerate()
            .map(|(i, d)| {
                if i % 2 == 1 {
                    d.abs()
                } else {
                    d.abs() / self.moment_scale
                }
            })
            .fold(0.0, f64::max)
    }

    /// Newton's method on the multiple-shooting system from `z`; fails unless the
    /// corrections contract (so it stays on the branch it starts next to). Returns the root
    /// and whether it is stable.
    fn newton(&self, mut z: Vec<f64>, load: f64, grid: &Grid) -> Option<(Vec<f64>, bool)> {
        let mut last = f64::INFINITY;
        for _ in 0..30 {
            let r = self.residual(&z, load, grid);
            if r.values.iter().any(|v| !v.is_finite()) {
                return None;
            }
            let mut dz: Vec<f64> = r.values.iter().map(|v| -v).collect();
            let mut a = r.jacobian;
            if !solve_dense(&mut a, &mut dz) {
                return None;
            }
            let size = self.size(&dz);
            for (zi, d) in z.iter_mut().zip(&dz) {
                *zi += d;
            }
            // Converged: the correction is at rounding level (the residual's rounding keeps
            // it from shrinking further), or below 1e-13 of the scales, where the shot
            // before it tells the stability as well as one at the root would.
            if size <= NEWTON_TOLERANCE || (size >= 0.5 * last && last <= NEWTON_NOISE) {
                return Some((z, r.stable));
            }
            if size >= 0.5 * last {
                return None;
            }
            last = size;
        }
        None
    }

    /// The load path from the weightless arcs (`m₀ = 0`) to full load on the coarse grid,
    /// then Newton on the fine grid; returns the fine grid's unknowns.
    fn follow_load_path(&self, load_steps: usize) -> Result<Vec<f64>, KirchhoffError> {
        let min_step = 1e-6;
        let mut lam = 0.0;
        let mut z = Vec::new();
        self.shoot(0.0, 0.0, &self.coarse, Some(&mut z));
        let mut previous: Option<(f64, Vec<f64>)> = None;
        let mut dl = 1.0 / load_steps as f64;
        for _ in 0..MAX_LOAD_STEPS {
            if lam >= 1.0 {
                break;
            }
            let target = (lam + dl).min(1.0);
            let predicted = match &previous {
                Some((lp, zp)) => {
                    let t = (target - lam) / (lam - lp);
                    z.iter().zip(zp).map(|(a, b)| a + (a - b) * t).collect()
                }
                None => z.clone(),
            };
            match self.newton(predicted, target, &self.coarse) {
                Some((root, true)) => {
                    previous = Some((lam, std::mem::replace(&mut z, root)));
                    lam = target;
                    dl *= 2.0;
                }
                _ => {
                    dl *= 0.5;
                    if dl < min_step {
                        // Steps this short fail past a loss of stability (the root found
                        // is unstable) and at a fold (no root nearby: the rod snaps).
                        return Err(KirchhoffError::LostStability { load_fraction: lam });
                    }
                }
            }
        }
        if lam < 1.0 {
            return Err(KirchhoffError::NotConverged {
                what: "the load path (too many load steps)",
            });
        }
        if self.coarse == self.fine {
            return Ok(z);
        }
        // Same segments on both grids: the unknowns carry over.
        match self.newton(z, 1.0, &self.fine) {
            Some((root, _)) => Ok(root),
            None => Err(KirchhoffError::NotConverged {
                what: "Newton's method on the fine grid",
            }),
        }
    }

    /// The root of `F` nearest `guess` (module docs), to machine precision by single
    /// shooting, then polished by multiple shooting; returns the unknowns.
    fn nearest_root(&self, guess: f64) -> Result<Vec<f64>, KirchhoffError> {
        let b = self.moment_bound;
        let eval = |m: f64| self.shoot(m, 1.0, &self.fine, None);
        let x0 = guess.clamp(-b, b);
        let first = eval(x0);
        let f0 = first.m_tip;
        let m0 = if f0 == 0.0 {
            x0
        } else {
            // Start the scan at half the Newton step: then the first doublings bracket the
            // root Newton points to, and any root nearer the guess on either side is seen
            // first.
            let newton = (f0 / first.slope).abs();
            let floor = b * (2f64).powi(-30);
            let mut offset = if newton.is_finite() {
                (0.5 * newton).clamp(floor, b / 16.0)
            } else {
                floor
            };
            // Outward scan, both sides at once; the first side to see a sign change wins.
            // `ends[0]` is the upper end reached so far, `ends[1]` the lower one.
            let mut ends = [(x0, f0); 2];
            let mut bracket = None;
            while bracket.is_none() && (ends[0].0 < b || ends[1].0 > -b) {
                let mut found: [Option<(f64, f64, f64, f64)>; 2] = [None, None];
                for (side, dir) in [1.0, -1.0].into_iter().enumerate() {
                    let (p, fp) = ends[side];
                    let x = (x0 + dir * offset).clamp(-b, b);
                    if x == p {
                        continue;
                    }
                    let fx = eval(x).m_tip;
                    if fx.signum() != fp.signum() || fx == 0.0 {
                        found[side] = Some((p, fp, x, fx));
                    }
                    ends[side] = (x, fx);
                }
                let distance = |c: &(f64, f64, f64, f64)| {
                    let (p, fp, x, fx) = *c;
                    let root = if fx == fp {
                        x
                    } else {
                        p - fp * (x - p) / (fx - fp)
                    };
                    (root - x0).abs()
                };
                bracket = match found {
                    [Some(u), Some(d)] => Some(if distance(&u) <= distance(&d) { u } else { d }),
                    [Some(u), None] => Some(u),
                    [None, d] => d,
                };
                offset = if offset < b / 16.0 {
                    2.0 * offset
                } else {
                    offset + b / 16.0
                };
            }
            let (p, fp, x, fx) = bracket.ok_or(KirchhoffError::NoEquilibrium)?;
            if fx == 0.0 {
                x
            } else {
                self.refine(p, fp, x, fx)?
            }
        };
        let mut z = Vec::new();
        self.shoot(m0, 1.0, &self.fine, Some(&mut z));
        if z.len() == 1 {
            return Ok(z);
        }
        self.newton(z, 1.0, &self.fine)
            .map(|(z, _)| z)
            .ok_or(KirchhoffError::NotConverged {
                what: "the multiple-shooting polish",
            })
    }

    /// Safeguarded Newton on a sign-changing bracket `[p, x]` of single shooting.
    fn refine(&self, p: f64, fp: f64, x: f64, fx: f64) -> Result<f64, KirchhoffError> {
        let (mut neg, mut pos) = if fp < 0.0 { (p, x) } else { (x, p) };
        let tiny = 1e-300 + f64::EPSILON * 1e-6 * self.moment_bound;
        // Start from the secant estimate.
        let mut m = p - fp * (x - p) / (fx - fp);
        let mut last_step = (x - p).abs();
        for _ in 0..200 {
            let shot = self.shoot(m, 1.0, &self.fine, None);
            let f = shot.m_tip;
            if f == 0.0 {
                return Ok(m);
            }
            if f < 0.0 {
                neg = m;
            } else {
                pos = m;
            }
            let (lo, hi) = if neg < pos { (neg, pos) } else { (pos, neg) };
            // (An overflowing slope, on absurdly long soft rods, leaves bisection.)
            let newton = if shot.slope.is_finite() && shot.slope != 0.0 {
                m - f / shot.slope
            } else {
                f64::NAN
            };
            let next = if newton > lo && newton < hi && (newton - m).abs() < 0.5 * last_step {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let dm = (next - m).abs();
            last_step = dm.max(f64::MIN_POSITIVE);
            m = next;
            if dm <= 2.0 * f64::EPSILON * m.abs() + tiny || hi - lo <= tiny {
                return Ok(m);
            }
        }
        Err(KirchhoffError::NotConverged {
            what: "the bracketed root search",
        })
    }

    /// Records the shape at the unknowns `z`.
    fn finish(&self, z: &[f64], load: f64) -> Result<Shape, KirchhoffError> {
        let grid = &self.fine;
        let total: usize = grid.steps.iter().sum::<usize>() + grid.steps.len() + 2;
        let mut samples = Vec::with_capacity(total);
        samples.push(Sample {
            arc_length_m: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            angle_rad: self.rod.base_angle_rad,
            moment_n_m: z[0],
        });
        let last = grid.segments.len() - 1;
        let (mut jacobi, mut position) = ((0.0, 1.0), (0.0, 0.0));
        let (mut stable, mut defect, mut residual) = (true, 0.0f64, 0.0);
        for j in 0..=last {
            let y0 = self.start(z, j, jacobi, position);
            let (e, positive) = self.run(grid, j, load, y0, Some(&mut samples));
            stable &= positive;
            jacobi = (e[8], e[9]);
            position = (e[2], e[3]);
            if j < last {
                defect = defect
                    .max((e[0] - z[2 * j + 1]).abs())
                    .max((e[1] - z[2 * j + 2]).abs() / self.moment_scale);
            } else {
                residual = e[1];
            }
        }
        stable &= jacobi.1 > 0.0;
        let reached = defect <= 1e-9 && residual.abs() <= 1e-9 * self.moment_scale;
        if !reached {
            return Err(KirchhoffError::NotConverged {
                what: "the shooting (equilibrium not reached)",
            });
        }
        let mut flex = Vec::with_capacity(grid.steps.len());
        let mut sections = Vec::with_capacity(grid.steps.len());
        let pose = |s: &Sample| Pose {
            x_m: s.x_m,
            y_m: s.y_m,
            angle_rad: s.angle_rad,
        };
        let mut first = if self.rod.base_offset_m > 0.0 { 1 } else { 0 };
        for (k, &n) in grid.steps.iter().enumerate() {
            let start = &samples[first];
            flex.push(FlexRecord {
                part: self.flex(k, load),
                w_plate_end: self.w_plate_end[k],
                s0: start.arc_length_m,
                steps: n,
                first,
            });
            sections.push(SectionPoses {
                start: pose(start),
                flexible_end: pose(&samples[first + n]),
                plate_end: pose(&samples[first + n + 1]),
            });
            first += n + 1;
        }
        let tip = sections
            .last()
            .map(|s| s.plate_end)
            .ok_or(KirchhoffError::InvalidInput {
                what: "sections".into(),
                reason: "at least one section is needed",
            })?;
        Ok(Shape {
            tip,
            sections,
            base_moment_n_m: z[0],
            tip_moment_residual_n_m: residual,
            stable,
            rod: self.rod.clone(),
            flex,
            samples,
            integrator: self.integrator,
        })
    }
}

/// Solves `a x = b` in place (`a` row-major `n × n`, `b` becomes `x`) by Gaussian
/// elimination with partial pivoting; `false` if `a` is singular. Partial pivoting, not
/// the block recursion of the shooting chain, is what keeps multiple shooting well
/// conditioned.
fn solve_dense(a: &mut [f64], b: &mut [f64]) -> bool {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .unwrap_or(c);
        if a[p * n + c] == 0.0 || !a[p * n + c].is_finite() {
            return false;
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            b.swap(p, c);
        }
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            if f != 0.0 {
                for k in c..n {
                    a[r * n + k] -= f * a[c * n + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut s = b[c];
        for k in c + 1..n {
            s -= a[c * n + k] * b[k];
        }
        b[c] = s / a[c * n + c];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{arc_tip, elastica_tip_load, tip_load_deflection, uniform_load_deflection};
    use std::f64::consts::{FRAC_PI_2, PI};
    use std::time::Instant;

    thread_local! {
        /// Shots fired on this thread (cost accounting).
        pub(super) static SHOTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    fn shots() -> usize {
        SHOTS.with(|c| c.get())
    }

    /// The paper robot: sections 0.1528 m, EI 0.0231 / 0.0184 N·m², 0.5 kg/m; a signed
    /// pressure (kPa) feeds one chamber, `M = S · P`; with `plates`, 11 mm / 10 g end plates
    /// and an 11 mm base plate ((175 − 152.8) mm / 2 per face).
    fn paper(base_deg: f64, p_kpa: [f64; 2], payload_kg: f64, plates: bool) -> Rod {
        let chambers = [[1.23e-6, -1.36e-6], [1.44e-6, -1.51e-6]];
        let ei = [0.0231, 0.0184];
        let sections = (0..2)
            .map(|k| {
                let p = p_kpa[k];
                let s_m3 = if p >= 0.0 {
                    chambers[k][0]
                } else {
                    chambers[k][1]
                };
                let s = Section::new(0.1528, ei[k])
                    .with_density(0.5)
                    .with_torque(s_m3 * p.abs() * 1e3);
                if plates {
                    s.with_plate(0.011, 0.010)
                } else {
                    s
                }
            })
            .collect();
        let rod = Rod::new(sections, base_deg.to_radians()).with_payload(payload_kg);
        if plates {
            rod.with_base_offset(0.011)
        } else {
            rod
        }
    }

    /// Hanging and horizontal, 0/30/60 g, pressures up to ±200 kPa, with plates.
    fn paper_cases() -> Vec<Rod> {
        let mut out = Vec::new();
        for base in [-90.0, 0.0] {
            for payload in [0.0, 0.03, 0.06] {
                for p in [
                    [200.0, 200.0],
                    [-200.0, 200.0],
                    [200.0, -200.0],
                    [-200.0, -200.0],
                    [100.0, 0.0],
                ] {
                    out.push(paper(base, p, payload, true));
                }
            }
        }
        out
    }

    fn dist(a: Pose, b: Pose) -> f64 {
        (a.x_m - b.x_m).hypot(a.y_m - b.y_m)
    }

    fn weightless(sections: Vec<Section>, base_rad: f64) -> Rod {
        Rod::new(sections, base_rad).with_gravity(0.0)
    }

    #[test]
    fn reduces_to_the_tip_loaded_elastica() {
        let mut worst = 0.0f64;
        for k in [0.5, 1.0, 2.0, 5.0, 10.0] {
            let rod = Rod::new(vec![Section::new(1.0, 1.0)], 0.0).with_payload(k / 9.81);
            let shape = rod.solve().expect("solves");
            let (x, y, th) = elastica_tip_load(k);
            let e = (shape.tip.x_m - x)
                .abs()
                .max((shape.tip.y_m - y).abs())
                .max((shape.tip.angle_rad - th).abs());
            worst = worst.max(e);
            assert!(shape.stable);
        }
        println!("tip-loaded elastica: worst difference {worst:.2e} (unit length)");
        assert!(worst < 1e-12, "{worst:.3e}");
    }

    #[test]
    fn reduces_to_circular_arcs() {
        let (l, ei) = (0.175, 0.02);
        let mut worst = 0.0f64;
        for deg in [30.0f64, 90.0, 180.0, 270.0, 360.0, -135.0] {
            let th = deg.to_radians();
            let rod = weightless(vec![Section::new(l, ei).with_torque(ei * th / l)], 0.0);
            let shape = rod.solve().expect("solves");
            let (x, y) = arc_tip(l, th);
            worst = worst
                .max((shape.tip.x_m - x).hypot(shape.tip.y_m - y))
                .max((shape.tip.angle_rad - th).abs());
            assert_eq!(shape.base_moment_n_m, 0.0);
        }
        println!("arcs: worst difference {worst:.2e} m");
        assert!(worst < 1e-12, "{worst:.3e}");
    }

    /// Weightless sections under torques are arcs of curvature `M/EI` joined by straight
    /// plates: the exact shape in closed form, at the markers and at any arc length.
    #[test]
    fn chained_arcs_and_plates_in_closed_form() {
        let base = 30f64.to_radians();
        let offset = 0.02;
        let spec = [
            (0.15, 0.0231, 0.3, 0.011),
            (0.12, 0.0184, -0.25, 0.0),
            (0.10, 0.05, 0.4, 0.02),
        ];
        let sections = spec
            .iter()
            .map(|&(l, ei, m, d)| Section::new(l, ei).with_torque(m).with_plate(d, 0.0))
            .collect();
        let rod = weightless(sections, base).with_base_offset(offset);
        let shape = rod.solve().expect("solves");
        // Closed form at arc length s.
        let exact = |s: f64| {
            let (mut x, mut y, mut th) = (0.0, 0.0, base);
            let mut left = s;
            let straight = |x: &mut f64, y: &mut f64, th: f64, d: f64, left: &mut f64| {
                let t = left.min(d);
                *x += t * th.cos();
                *y += t * th.sin();
                *left -= t;
            };
            straight(&mut x, &mut y, th, offset, &mut left);
            for &(l, ei, m, d) in &spec {
                let t = left.min(l);
                let k = m / ei;
                x += ((th + k * t).sin() - th.sin()) / k;
                y += (th.cos() - (th + k * t).cos()) / k;
                th += k * t;
                left -= t;
                straight(&mut x, &mut y, th, d, &mut left);
            }
            Pose {
                x_m: x,
                y_m: y,
                angle_rad: th,
            }
        };
        let mut worst = 0.0f64;
        let mut check = |a: Pose, b: Pose| {
            worst = worst.max(dist(a, b)).max((a.angle_rad - b.angle_rad).abs());
        };
        let mut s = offset;
        for (k, &(l, _, _, d)) in spec.iter().enumerate() {
            check(shape.sections[k].start, exact(s));
            check(shape.sections[k].flexible_end, exact(s + l));
            check(shape.sections[k].plate_end, exact(s + l + d));
            s += l + d;
        }
        check(shape.tip, exact(s));
        assert!((rod.length_m() - s).abs() < 1e-15);
        for i in 0..=1000 {
            let si = rod.length_m() * i as f64 / 1000.0;
            let p = shape.sample(si).expect("on the rod");
            check(
                Pose {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    angle_rad: p.angle_rad,
                },
                exact(si),
            );
            assert_eq!(p.moment_n_m, 0.0);
        }
        assert!(shape.sample(-1e-9).is_none() && shape.sample(s + 1e-9).is_none());
        println!("chained arcs and plates: worst difference {worst:.2e}");
        assert!(worst < 1e-12, "{worst:.3e}");
    }

    /// A plate's weight acts at its middle: a plate of length d and mass m at the tip equals
    /// a massless plate of length d/2 carrying m as the payload, at any deflection.
    #[test]
    fn plate_weight_is_a_point_load_at_its_middle() {
        let (d, m) = (0.04, 0.08);
        let mut worst = 0.0f64;
        for base_deg in [0.0, -60.0, 45.0] {
            let s = Section::new(0.2, 0.02).with_density(0.4).with_torque(0.03);
            let a = Rod::new(vec![s.with_plate(d, m)], f64::to_radians(base_deg));
            let b = Rod::new(vec![s.with_plate(0.5 * d, 0.0)], f64::to_radians(base_deg))
                .with_payload(m);
            let (sa, sb) = (a.solve().expect("solves"), b.solve().expect("solves"));
            let fa = sa.sections[0].flexible_end;
            let fb = sb.sections[0].flexible_end;
            let far = Pose {
                x_m: sb.tip.x_m + 0.5 * d * fb.angle_rad.cos(),
                y_m: sb.tip.y_m + 0.5 * d * fb.angle_rad.sin(),
                angle_rad: fb.angle_rad,
            };
            worst = worst
                .max(dist(fa, fb))
                .max((fa.angle_rad - fb.angle_rad).abs())
                .max(dist(sa.tip, far))
                .max((sa.base_moment_n_m - sb.base_moment_n_m).abs());
        }
        println!("plate weight vs point load at its middle: worst difference {worst:.2e}");
        assert!(worst < 1e-13, "{worst:.3e}");
    }

    /// Small deflection of a weightless, unactuated section carrying a plate (length d, mass
    /// m_d) and a payload P: the plate is a rigid lever, so the flexible end carries the shear
    /// `F = g (m_d + P)` and the moment `C = g d (m_d / 2 + P)`, and the tip drops by
    /// `F L³/3EI + C L²/2EI + d (F L²/2EI + C L/EI)`.
    #[test]
    fn plate_is_a_rigid_lever() {
        let (l, ei, d, md, p): (f64, f64, f64, f64, f64) = (0.15, 0.02, 0.03, 2e-5, 1e-5);
        let g = STANDARD_GRAVITY_M_S2;
        let rod = Rod::new(vec![Section::new(l, ei).with_plate(d, md)], 0.0).with_payload(p);
        let shape = rod.solve().expect("solves");
        let (f, c) = (g * (md + p), g * d * (0.5 * md + p));
        let slope = f * l * l / (2.0 * ei) + c * l / ei;
        let drop = f * l.powi(3) / (3.0 * ei) + c * l * l / (2.0 * ei) + d * slope;
        let rel = (-shape.tip.y_m / drop - 1.0).abs();
        let slope_rel = (-shape.tip.angle_rad / slope - 1.0).abs();
        // The base moment of the lever: every weight times its lever arm.
        let lever = -g * (md * (l + 0.5 * d) + p * (l + d));
        let moment_rel = (shape.base_moment_n_m / lever - 1.0).abs();
        println!(
            "rigid lever: drop {drop:.3e} m, relative errors: drop {rel:.1e}, slope \
             {slope_rel:.1e}, base moment {moment_rel:.1e}"
        );
        // Nonlinear corrections are O(slope²) ≈ 1e-8 of the linear figures.
        assert!(rel < 1e-7 && slope_rel < 1e-7 && moment_rel < 1e-7);

        // A very stiff flexible part is a rigid link: straight, with the lever's moment.
        let stiff = Rod::new(
            vec![Section::new(l, 1e9).with_density(0.5).with_plate(d, 0.01)],
            0.0,
        )
        .with_payload(0.05);
        let shape = stiff.solve().expect("solves");
        let lever = -g * (0.5 * l * l * 0.5 + 0.01 * (l + 0.5 * d) + 0.05 * (l + d));
        assert!((shape.tip.x_m - (l + d)).abs() < 1e-12);
        assert!(shape.tip.y_m.abs() < 1e-9);
        assert!((shape.base_moment_n_m / lever - 1.0).abs() < 1e-8);
    }

    /// A zero-length plate of mass m is a point load at its place: a cantilever of length
    /// L loaded at distance a sags at the tip by `P a² (3L − a) / 6EI` (small deflection).
    #[test]
    fn point_load_inside_the_span() {
        let (l, a, ei): (f64, f64, f64) = (0.3, 0.12, 0.02);
        let g = STANDARD_GRAVITY_M_S2;
        let p = 1e-5 * l * 6.0 * ei / (a * a * (3.0 * l - a)); // tip drop 1e-5 L
        let rod = Rod::new(
            vec![
                Section::new(a, ei).with_plate(0.0, p / g),
                Section::new(l - a, ei),
            ],
            0.0,
        );
        let shape = rod.solve().expect("solves");
        let exact = p * a * a * (3.0 * l - a) / (6.0 * ei);
        let rel = (-shape.tip.y_m / exact - 1.0).abs();
        println!("point load at a: relative error {rel:.1e}");
        assert!(rel < 1e-8, "{rel:.3e}");
    }

    #[test]
    fn small_deflection_cantilevers_and_splitting_into_sections() {
        let (l, ei): (f64, f64) = (0.25, 0.03);
        let g = STANDARD_GRAVITY_M_S2;
        // Own weight, tip drop 1e-5 L.
        let w = 1e-5 * l * 8.0 * ei / l.powi(4);
        let rod = Rod::new(vec![Section::new(l, ei).with_density(w / g)], 0.0);
        let y = rod.solve().expect("solves").tip.y_m;
        let rel_w = (-y / uniform_load_deflection(w, l, ei) - 1.0).abs();
        // Tip load, tip drop 1e-5 L.
        let p = 1e-5 * l * 3.0 * ei / l.powi(3);
        let rod = Rod::new(vec![Section::new(l, ei)], 0.0).with_payload(p / g);
        let y = rod.solve().expect("solves").tip.y_m;
        let rel_p = (-y / tip_load_deflection(p, l, ei) - 1.0).abs();
        println!("wL⁴/8EI: relative error {rel_w:.1e}; PL³/3EI: {rel_p:.1e}");
        assert!(rel_w < 1e-8 && rel_p < 1e-8, "{rel_w:.3e} {rel_p:.3e}");

        // Large deflection: one section and the same cut into three agree exactly.
        let rho = 3.0 * ei / (g * l.powi(3)); // w L³ / EI = 3
        let payload = 2.0 * ei / (g * l * l); // P L² / EI = 2
        let one = Rod::new(vec![Section::new(l, ei).with_density(rho)], -0.3)
            .with_payload(payload)
            .solve()
            .expect("solves");
        let three = Rod::new(vec![Section::new(l / 3.0, ei).with_density(rho); 3], -0.3)
            .with_payload(payload)
            .solve()
            .expect("solves");
        let e = dist(one.tip, three.tip).max((one.tip.angle_rad - three.tip.angle_rad).abs());
        println!(
            "one section vs three: {e:.2e} (tip drop {:.3} m)",
            -one.tip.y_m
        );
        assert!(e < 1e-12, "{e:.3e}");
    }

    /// The independent check: the default explicit order-6 method against the implicit
    /// Gauss–Legendre collocation (order 6) and classical RK4 (order 4), each with its own
    /// step rule, on the paper robot with plates.
    #[test]
    fn three_integrators_agree_on_the_paper_robot() {
        let with = |integrator| Options {
            integrator,
            ..Options::default()
        };
        let mut worst = [0.0f64; 2];
        for rod in paper_cases() {
            let a = rod.solve().expect("solves");
            for (i, other) in [Integrator::GaussLegendre6, Integrator::Rk4]
                .into_iter()
                .enumerate()
            {
                let b = rod.solve_with(&with(other)).expect("solves");
                let mut e = dist(a.tip, b.tip).max((a.tip.angle_rad - b.tip.angle_rad).abs());
                for (sa, sb) in a.sections.iter().zip(&b.sections) {
                    e = e.max(dist(sa.flexible_end, sb.flexible_end));
                    e = e.max(dist(sa.plate_end, sb.plate_end));
                }
                assert!(a.stable && b.stable);
                worst[i] = worst[i].max(e);
            }
        }
        println!(
            "paper robot, worst difference: RK6 vs Gauss-Legendre {:.2e}, RK6 vs RK4 {:.2e}",
            worst[0], worst[1]
        );
        assert!(worst[0] <= 1e-10 && worst[1] <= 1e-10, "{worst:?}");
    }

    /// Each integrator converges at its order towards the same shape (so the agreement above
    /// is not a shared error).
    #[test]
    fn integrators_converge_at_their_orders() {
        let rod = paper(0.0, [-200.0, 200.0], 0.06, true);
        let with = |integrator, n| {
            rod.solve_with(&Options {
                integrator,
                steps_per_section: Some(n),
                ..Options::default()
            })
            .expect("solves")
            .tip
        };
        let reference = with(Integrator::GaussLegendre6, 1000);
        let order = |integrator, n| {
            let e1 = dist(with(integrator, n), reference);
            let e2 = dist(with(integrator, 2 * n), reference);
            (e1, (e1 / e2).log2())
        };
        let (e6, p6) = order(Integrator::Rk6, 16);
        let (e_gl, p_gl) = order(Integrator::GaussLegendre6, 16);
        let (e4, p4) = order(Integrator::Rk4, 32);
        println!(
            "observed order: RK6 {p6:.2} (16 steps: {e6:.1e} m), Gauss-Legendre {p_gl:.2} \
             (16 steps: {e_gl:.1e} m), RK4 {p4:.2} (32 steps: {e4:.1e} m)"
        );
        assert!((p6 - 6.0).abs() < 0.3 && (p_gl - 6.0).abs() < 0.3 && (p4 - 4.0).abs() < 0.2);
    }

    /// Equilibrium as a whole: the clamp moment equals the moment of all weights about the
    /// clamp (the torque pairs are internal), computed from the shape by quadrature.
    #[test]
    fn global_moment_balance() {
        let mut worst = 0.0f64;
        for rod in paper_cases() {
            let shape = rod.solve().expect("solves");
            let e = (shape.base_moment_n_m - shape.gravity_moment_about_clamp_n_m()).abs();
            worst = worst.max(e);
            assert!(shape.tip_moment_residual_n_m.abs() < 1e-14);
        }
        println!("global moment balance: worst difference {worst:.2e} N·m");
        assert!(worst < 1e-12, "{worst:.3e}");
    }

    /// An upright rod past its buckling load has three equilibria: the load path's (bent the
    /// way the torque bends it), its mirror image, and the unstable near-straight one.
    #[test]
    fn several_equilibria_of_an_upright_rod() {
        let k = 2.0 * PI * PI / 4.0; // P L²/EI: twice the Euler load of a clamped column
        let rod = Rod::new(vec![Section::new(1.0, 1.0).with_torque(0.01)], FRAC_PI_2)
            .with_payload(k / STANDARD_GRAVITY_M_S2);
        let path = rod.solve().expect("solves");
        assert!(path.stable && path.tip.x_m < -0.3, "{:?}", path.tip);
        let mirror = rod.solve_near(-path.base_moment_n_m).expect("solves");
        assert!(mirror.stable && mirror.tip.x_m > 0.3, "{:?}", mirror.tip);
        let straight = rod.solve_near(0.0).expect("solves");
        assert!(
            !straight.stable && straight.tip.x_m.abs() < 0.05,
            "{:?}",
            straight.tip
        );
        let near = rod.solve_near(0.9 * path.base_moment_n_m).expect("solves");
        assert!((near.base_moment_n_m - path.base_moment_n_m).abs() < 1e-13);
        for s in [&path, &mirror, &straight] {
            let e = (s.base_moment_n_m - s.gravity_moment_about_clamp_n_m()).abs();
            assert!(e < 1e-12 && s.tip_moment_residual_n_m.abs() < 1e-14);
        }

        // Without the torque the straight branch loses stability at the Euler load.
        let perfect = Rod::new(vec![Section::new(1.0, 1.0)], FRAC_PI_2)
            .with_payload(k / STANDARD_GRAVITY_M_S2);
        match perfect.solve() {
            Err(KirchhoffError::LostStability { load_fraction }) => {
                println!("perfect column: stability lost at λ = {load_fraction:.7} (Euler: 0.5)");
                assert!((load_fraction - 0.5).abs() < 1e-5, "{load_fraction}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn sampling_between_nodes() {
        let rod = paper(0.0, [200.0, -200.0], 0.03, true);
        let shape = rod.solve().expect("solves");
        for node in shape.samples() {
            let p = shape.sample(node.arc_length_m).expect("on the rod");
            assert!((p.x_m - node.x_m).hypot(p.y_m - node.y_m) < 1e-15);
        }
        // A partial step against a solve whose nodes fall on the sampled points.
        let n = shape.flex[0].steps;
        let fine = rod
            .solve_with(&Options {
                steps_per_section: Some(3 * n),
                ..Options::default()
            })
            .expect("solves");
        let mut worst = 0.0f64;
        for node in fine.samples() {
            let p = shape.sample(node.arc_length_m).expect("on the rod");
            worst = worst
                .max((p.x_m - node.x_m).hypot(p.y_m - node.y_m))
                .max((p.angle_rad - node.angle_rad).abs());
        }
        println!("sampling between nodes: {worst:.2e}");
        assert!(worst < 1e-11, "{worst:.3e}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let good = Section::new(0.1, 0.02);
        let cases = [
            Rod::new(vec![], 0.0),
            Rod::new(vec![Section::new(-0.1, 0.02)], 0.0),
            Rod::new(vec![Section::new(0.1, 0.0)], 0.0),
            Rod::new(vec![good.with_density(f64::NAN)], 0.0),
            Rod::new(vec![good.with_plate(-0.01, 0.0)], 0.0),
            Rod::new(vec![good.with_plate(0.01, -1.0)], 0.0),
            Rod::new(vec![good.with_torque(f64::INFINITY)], 0.0),
            Rod::new(vec![good], f64::NAN),
            Rod::new(vec![good], 0.0).with_payload(-1.0),
            Rod::new(vec![good], 0.0).with_base_offset(-1.0),
        ];
        for rod in cases {
            let e = rod.solve().expect_err("rejected");
            assert!(matches!(e, KirchhoffError::InvalidInput { .. }), "{e}");
            assert!(!e.to_string().is_empty());
        }
        let opts = Options {
            steps_per_section: Some(1),
            ..Options::default()
        };
        assert!(Rod::new(vec![good], 0.0).solve_with(&opts).is_err());
        assert!(Rod::new(vec![good], 0.0).solve_near(f64::NAN).is_err());
    }

    fn random_rod(rng: &mut crate::Rng, sections: usize, soft: bool) -> Rod {
        let (l_max, ei_min, rho_max) = if soft {
            (0.5, 0.005, 1.5)
        } else {
            (0.25, 0.01, 1.0)
        };
        let sections = (0..sections)
            .map(|_| {
                Section::new(rng.range(0.05, l_max), rng.range(ei_min, 0.1))
                    .with_density(rng.range(0.0, rho_max))
                    .with_torque(0.4 * rng.sym())
                    .with_plate(rng.range(0.0, 0.03), rng.range(0.0, 0.05))
            })
            .collect();
        Rod::new(sections, PI * rng.sym())
            .with_payload(rng.range(0.0, if soft { 0.2 } else { 0.1 }))
            .with_base_offset(rng.range(0.0, 0.02))
    }

    /// Random robot-like rods (1–3 sections of 5–25 cm, EI 0.01–0.1 N·m², up to 1 kg/m,
    /// plates, torques up to 0.4 N·m, any base angle): every load path ends at full load or
    /// reports a loss of stability; every answer is an equilibrium (moment balance), agrees
    /// with the other integrator, and is what `solve_near` returns from a guess 3 % off.
    #[test]
    fn random_robot_like_rods() {
        let mut rng = crate::Rng::new(7);
        let gl = Options {
            integrator: Integrator::GaussLegendre6,
            ..Options::default()
        };
        let (mut solved, mut worst_gl, mut worst_balance) = (0, 0.0f64, 0.0f64);
        for _ in 0..200 {
            let n = 1 + rng.below(3);
            let rod = random_rod(&mut rng, n, false);
            let a = match rod.solve() {
                Ok(a) => a,
                Err(KirchhoffError::LostStability { .. }) => continue,
                Err(e) => panic!("{e}: {rod:?}"),
            };
            solved += 1;
            let b = rod.solve_with(&gl).expect("the other integrator solves");
            worst_gl = worst_gl.max(dist(a.tip, b.tip));
            let balance = a.base_moment_n_m - a.gravity_moment_about_clamp_n_m();
            worst_balance = worst_balance.max(balance.abs());
            let near = rod.solve_near(0.97 * a.base_moment_n_m).expect("solves");
            assert!((near.base_moment_n_m - a.base_moment_n_m).abs() < 1e-12);
        }
        println!(
            "random robot-like rods: {solved}/200 solved, Gauss-Legendre {worst_gl:.1e} m, \
             balance {worst_balance:.1e} N·m"
        );
        assert!(solved >= 190 && worst_gl < 1e-10 && worst_balance < 1e-12);
    }

    /// Long, soft, heavy rods (up to 8 sections, 2 m, EI down to 0.005 N·m², ropes more
    /// than robots) have many equilibria, some with base moments within 1e-9 N·m of each
    /// other; the answers must still be equilibria (or errors), and the other integrator,
    /// started from the same multiple-shooting unknowns, must find the same shape.
    #[test]
    fn floppy_rods_give_equilibria_or_errors() {
        let mut rng = crate::Rng::new(11);
        let gl = Options {
            integrator: Integrator::GaussLegendre6,
            ..Options::default()
        };
        let (mut solved, mut worst_gl, mut worst_balance) = (0, 0.0f64, 0.0f64);
        for _ in 0..20 {
            let n = 1 + rng.below(8);
            let rod = random_rod(&mut rng, n, true);
            let (p, q) = (
                Problem::new(&rod, &Options::default()).expect("valid"),
                Problem::new(&rod, &gl).expect("valid"),
            );
            assert_eq!(p.fine.segments.len(), q.fine.segments.len());
            for z in [p.follow_load_path(4), p.nearest_root(0.5 * rng.sym())] {
                let Ok(z) = z else { continue };
                let a = p.finish(&z, 1.0).expect("an equilibrium");
                solved += 1;
                let balance = a.base_moment_n_m - a.gravity_moment_about_clamp_n_m();
                worst_balance = worst_balance.max(balance.abs());
                let (z, _) = q.newton(z, 1.0, &q.fine).expect("converges");
                let b = q.finish(&z, 1.0).expect("an equilibrium");
                worst_gl = worst_gl.max(dist(a.tip, b.tip));
            }
        }
        println!(
            "floppy rods: {solved}/40 solved, Gauss-Legendre {worst_gl:.1e} m, balance \
             {worst_balance:.1e} N·m"
        );
        assert!(worst_gl < 1e-10 && worst_balance < 1e-12);
    }

    /// Eight soft, heavy sections hanging: the linearised equations grow by e^40 along the
    /// rod, far beyond what single shooting resolves; multiple shooting does.
    #[test]
    fn long_soft_hanging_chain() {
        let sections = (0..8)
            .map(|k| {
                Section::new(0.175, 0.005)
                    .with_density(0.8)
                    .with_torque(if k % 2 == 0 { 0.05 } else { -0.03 })
                    .with_plate(0.011, 0.01)
            })
            .collect();
        let rod = Rod::new(sections, -FRAC_PI_2).with_payload(0.1);
        let p = Problem::new(&rod, &Options::default()).expect("valid");
        let growth: f64 = rod
            .sections
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let w = p.w_flex_end[k] + s.linear_density_kg_m * s.length_m;
                s.length_m * (9.81 * w / s.ei_n_m2).sqrt()
            })
            .sum();
        let a = rod.solve().expect("solves");
        let b = rod
            .solve_with(&Options {
                integrator: Integrator::GaussLegendre6,
                ..Options::default()
            })
            .expect("solves");
        let e = dist(a.tip, b.tip);
        let balance = (a.base_moment_n_m - a.gravity_moment_about_clamp_n_m()).abs();
        println!(
            "hanging chain: growth exponent ≤ {growth:.0}, {} segments, tip ({:.4}, {:.4}), \
             Gauss-Legendre {e:.1e} m, balance {balance:.1e} N·m, stable {}",
            p.fine.segments.len(),
            a.tip.x_m,
            a.tip.y_m,
            a.stable
        );
        assert!(growth > 30.0 && a.stable && e < 1e-10 && balance < 1e-12);
    }

    /// Cost per solve on the paper robot (printed; bounded loosely against regressions).
    #[test]
    fn cost_per_solve() {
        let cases = paper_cases();
        let n = cases.len() as f64;
        SHOTS.with(|c| c.set(0));
        let t = Instant::now();
        let roots: Vec<f64> = cases
            .iter()
            .map(|r| r.solve().expect("solves").base_moment_n_m)
            .collect();
        let path_ms = t.elapsed().as_secs_f64() * 1e3 / n;
        let path_shots = shots() as f64 / n;
        SHOTS.with(|c| c.set(0));
        let t = Instant::now();
        for (rod, m) in cases.iter().zip(&roots) {
            rod.solve_near(m * 1.01).expect("solves");
        }
        let near_ms = t.elapsed().as_secs_f64() * 1e3 / n;
        let near_shots = shots() as f64 / n;
        println!(
            "load path: {path_ms:.3} ms, {path_shots:.1} shots per solve; near a 1 % guess: \
             {near_ms:.3} ms, {near_shots:.1} shots"
        );
        assert!(path_ms < 20.0 && near_ms < 20.0);
    }
}
