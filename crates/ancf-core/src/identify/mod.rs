//! Parameter identification from bench tests (paper §IV; [model page](crate::model#identification)): the flexural
//! rigidity `EI` of a section from static loading tests, and the chamber coefficients `S_j`
//! from horizontal bending tests.
//!
//! Everything works on slices and fixed-size results, so it runs without a heap like the rest
//! of the core; the CLI (`ancf identify`) reads the CSV files and prints the reports.
//!
//! # Flexural rigidity (paper eq. 35)
//!
//! The rig is a section clamped **horizontally** (base angle 0), loaded by its own weight and a
//! tip mass; the measured quantity is the vertical tip deflection `y` (negative downwards).
//! The forward model is the same ANCF statics the robot uses ([`Solver::solve`](crate::Solver::solve) on a
//! one-section robot), so an `EI` identified with `E` elements is the right one for a robot
//! file with `E` elements per section.
//!
//! The model tip deflection rises monotonically from `−L` (as `EI → 0` the section hangs
//! straight down) to `0` (as `EI → ∞`), so
//! - one test is a root find: the deflection is bracketed starting from the small-deflection
//!   estimate `EI₀ = g (ρ L⁴/8 + m L³/3) / |y|` (large deflections deflect *less* than the
//!   linear theory, so `EI₀` is an upper end), then Brent's method in `ln EI` to a bracket of
//!   1e-12 relative;
//! - several tests are a one-dimensional least-squares problem, `min Σ (y_i(EI) − y_meas,i)²`.
//!   Each residual increases with `EI`, so the minimum lies between the smallest and largest
//!   single-test roots; Gauss–Newton in `ln EI` with a central-difference Jacobian, kept inside
//!   that bracket and with step halving, converges to it.
//!
//! **Which deflections are possible.** Any `y` strictly between `−L` and `0` is the deflection
//! of an inextensible rod for exactly one `EI > 0`. `y ≥ 0` (no load moves the tip up) and
//! `y ≤ −L` (below straight down: the tip would have to be further from the clamp than the
//! rod is long) are refused as [`IdentifyError::ImpossibleDeflection`]. The ANCF model itself
//! is not bounded by `−L`: its axial stiffness is a penalty, by default proportional to `EI`,
//! so as `EI → 0` it stretches and could "reach" below `−L`; the physical bound is applied
//! instead. A `|y|` of 1 or more, above `L`, that would fit once divided by 1000 is reported
//! as suspected millimetres.
//!
//! # Chamber coefficients (paper eqs. 36–37)
//!
//! In a horizontal plane gravity does not act on the bending, and with `EI` known a section
//! under a pressure `P` in one chamber bends at constant curvature: `M = EI θ / L` (θ the
//! total bending angle, counter-clockwise positive). `M = S_j P` is then fitted per chamber by
//! least squares **through the origin** (no pressure, no torque):
//! `S_j = Σ P M / Σ P²`, with the uncentred `R² = 1 − SS_res / Σ M²` (the usual definition
//! without an intercept) and the standard error of the slope `√(SS_res / (n−1) / Σ P²)`.
//! A fit **with an intercept** (ordinary least squares, centred `R²`) is reported beside it as
//! a diagnostic: a large intercept means the chamber needs a threshold pressure before it
//! bends, or that the angle reference was off.
//!
//! Bench data come in the units of their CSV columns (`pressure_kpa`, `angle_deg`), so these
//! functions take them so and check for the classic mix-ups (see
//! [`IdentifyError::SuspectedUnits`]: pascals, megapascals or bar, radians; millimetres and
//! grams for loading tests); the fits themselves are computed in SI. The mix-ups are rules
//! of thumb that real data can trip (a small-bend test of 1–3°), so
//! [`fit_chambers_curve_with`], [`fit_chambers_model_curve_with`] and
//! [`Cantilever::units_checked`] skip them for data whose units the user has checked.
//!
//! ```
//! use ancf_core::identify::{Cantilever, LoadingTest};
//! use ancf_core::DEFAULT_NODE_CAPACITY as N;
//!
//! let rig = Cantilever::new(0.1528, 0.5);                      // L = 0.1528 m, 0.5 kg/m
//! let y = rig.deflection_m::<N>(0.0184, 0.05).unwrap();         // forward: EI, tip mass
//! let fit = rig.fit_ei::<N>(&[LoadingTest { tip_mass_kg: 0.05, deflection_m: y }]).unwrap();
//! assert!((fit.ei_n_m2 / 0.0184 - 1.0).abs() < 1e-9);
//! ```

mod chambers;
mod curve;
mod error;
mod flexural;
mod stats;

pub use chambers::{
    fit_chambers, fit_chambers_curve, fit_chambers_curve_with, fit_chambers_model,
    fit_chambers_model_curve, fit_chambers_model_curve_with, model_torque_for_angle, BendingTest,
    ChamberFit, ChamberFits, SUSPECT_MPA_BELOW_KPA, SUSPECT_PA_ABOVE_KPA, SUSPECT_RAD_BELOW_DEG,
};
pub use error::IdentifyError;
pub use flexural::{
    Cantilever, FlexuralFit, LoadingTest, ROOT_TOLERANCE, STANDARD_GRAVITY_M_S2,
    SUSPECT_GRAMS_ABOVE_SECTION_MASSES,
};
pub use stats::{student_t_975, InterceptFit};
