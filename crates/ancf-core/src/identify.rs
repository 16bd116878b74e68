//! Parameter identification from bench tests (paper §IV, DESIGN.md §1.4): the flexural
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
//! The forward model is the same ANCF statics the robot uses ([`Solver::solve`] on a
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
//! [`IdentifyError::SuspectedUnits`]); the fits themselves are computed in SI.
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

use core::fmt;

use nalgebra::ComplexField;

use crate::error::SolveError;
use crate::load::Load;
use crate::robot::{Base, Robot, Section, MAX_CHAMBERS};
use crate::solver::Solver;

// Float functions through nalgebra's `libm` backend: `core` has no `ln`/`exp`/`sqrt`, and
// whether std's inherent ones are visible depends on the other crates of the build.
fn ln(x: f64) -> f64 {
    ComplexField::ln(x)
}
fn exp(x: f64) -> f64 {
    ComplexField::exp(x)
}
fn sqrt(x: f64) -> f64 {
    ComplexField::sqrt(x)
}

/// Gravity of the bench, m/s² (the same default as robot files).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

/// Pressures above this in a `pressure_kpa` column are taken for pascals: 2 MPa is ten times
/// the working range of soft pneumatic actuators (the paper's: 200 kPa).
pub const SUSPECT_PA_ABOVE_KPA: f64 = 2000.0;

/// When the largest `|angle|` of a bending data set is at most this many "degrees", the
/// column is taken for radians: a test set that can identify `S_j` bends the section by tens
/// of degrees (the readings are good to about 1°), and in radians no bend of a half turn or
/// less exceeds π. A genuine degree data set this small would be too weak to identify
/// anything either.
pub const SUSPECT_RAD_BELOW_DEG: f64 = core::f64::consts::PI;

/// Relative width of the `EI` bracket at which the single-test root find stops.
pub const ROOT_TOLERANCE: f64 = 1e-12;

/// Why identification refused the data or could not finish.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IdentifyError {
    /// Fewer data points than the fit needs.
    TooFewPoints {
        /// The chamber (1 or 2) for bending tests; `None` for loading tests.
        chamber: Option<u32>,
        /// Points given.
        given: usize,
        /// Points needed.
        needed: usize,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Zero-based row (test) index.
        index: usize,
        /// The column.
        field: &'static str,
    },
    /// A rig or model parameter cannot be used.
    InvalidParameter {
        /// The parameter, named as the CLI flag's unit-named key.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A value that is finite but outside what the quantity can be (a negative mass or
    /// pressure).
    InvalidValue {
        /// Zero-based row index.
        index: usize,
        /// The column.
        field: &'static str,
        /// The value.
        value: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A measured deflection that no positive `EI` produces under the test's load.
    ImpossibleDeflection {
        /// Zero-based test index.
        index: usize,
        /// The measured deflection, m.
        deflection_m: f64,
        /// The bound it violates, m (`0` or `−L`).
        bound_m: f64,
        /// Which bound, in words.
        reason: &'static str,
    },
    /// Loading tests whose deflections do not grow with the tip mass: a heavier mass
    /// deflected the section less than a lighter one.
    NonMonotone {
        /// Zero-based index of the lighter test.
        lighter: usize,
        /// Zero-based index of the heavier test.
        heavier: usize,
    },
    /// A chamber number other than 1 or 2.
    UnknownChamber {
        /// Zero-based row index.
        index: usize,
        /// The chamber number given.
        chamber: u32,
    },
    /// The fitted coefficient has the sign the other chamber should have (DESIGN.md §1.3:
    /// chamber 1 bends counter-clockwise, `S_1 > 0`; chamber 2 clockwise, `S_2 < 0`).
    WrongSign {
        /// The chamber (1 or 2).
        chamber: u32,
        /// The fitted coefficient, m³.
        coefficient_m3: f64,
    },
    /// The values of a column look like another unit than the column's name says.
    SuspectedUnits {
        /// Zero-based row index of the first suspicious value, `None` when the whole column
        /// is suspicious.
        index: Option<usize>,
        /// The column.
        field: &'static str,
        /// The suspicious value (for a whole column, its largest magnitude).
        value: f64,
        /// The unit the values look like.
        suspected: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The tests carry no information (no load on the cantilever; no pressure or no bending in
    /// a chamber).
    NoSignal {
        /// What is missing.
        reason: &'static str,
    },
    /// The forward model failed for an `EI` the search needed.
    Solve {
        /// The `EI` tried, N·m².
        ei_n_m2: f64,
        /// The solver's reason.
        error: SolveError,
    },
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IdentifyError::TooFewPoints {
                chamber,
                given,
                needed,
            } => match chamber {
                Some(c) => write!(
                    f,
                    "chamber {c}: {given} bending test(s) given, at least {needed} needed"
                ),
                None => write!(
                    f,
                    "{given} loading test(s) given, at least {needed} needed"
                ),
            },
            IdentifyError::NotFinite { index, field } => {
                write!(f, "row {}: {field} is not a finite number", index + 1)
            }
            IdentifyError::InvalidParameter { field, reason } => write!(f, "{field} {reason}"),
            IdentifyError::InvalidValue {
                index,
                field,
                value,
                reason,
            } => write!(f, "row {}: {field} = {value} {reason}", index + 1),
            IdentifyError::ImpossibleDeflection {
                index,
                deflection_m,
                bound_m,
                reason,
            } => write!(
                f,
                "row {}: deflection_m = {deflection_m} is impossible for any positive EI: {reason} ({bound_m} m)",
                index + 1
            ),
            IdentifyError::NonMonotone { lighter, heavier } => write!(
                f,
                "rows {} and {}: the heavier tip mass deflected the section less than the lighter one; deflections must grow with the mass (check the column order and the signs)",
                lighter + 1,
                heavier + 1
            ),
            IdentifyError::UnknownChamber { index, chamber } => write!(
                f,
                "row {}: chamber {chamber} does not exist; chambers are numbered 1 (bends counter-clockwise) and 2 (clockwise)",
                index + 1
            ),
            IdentifyError::WrongSign {
                chamber,
                coefficient_m3,
            } => write!(
                f,
                "chamber {chamber}: the fitted coefficient {coefficient_m3:.4e} m³ has the wrong sign: chamber {chamber} must bend {} (S_{chamber} {} 0, DESIGN.md §1.3); check the angle signs (counter-clockwise positive) and the chamber numbers",
                if chamber == 1 { "counter-clockwise" } else { "clockwise" },
                if chamber == 1 { ">" } else { "<" },
            ),
            IdentifyError::SuspectedUnits {
                index,
                field,
                value,
                suspected,
                reason,
            } => {
                match index {
                    Some(i) => write!(f, "row {}: {field} = {value} ", i + 1)?,
                    None => write!(f, "{field} (largest magnitude {value}) ")?,
                }
                write!(f, "looks like {suspected}, not the column's unit: {reason}")
            }
            IdentifyError::NoSignal { reason } => write!(f, "nothing to identify: {reason}"),
            IdentifyError::Solve { ei_n_m2, error } => {
                write!(f, "the forward model failed at EI = {ei_n_m2:.6e} N·m²: {error}")
            }
        }
    }
}

impl core::error::Error for IdentifyError {}

/// One static loading test: a tip mass and the measured vertical tip deflection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadingTest {
    /// Mass hung at the tip, kg.
    pub tip_mass_kg: f64,
    /// Measured vertical tip displacement, m, negative downwards.
    pub deflection_m: f64,
}

/// The result of a flexural identification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlexuralFit {
    /// The identified flexural rigidity, N·m².
    pub ei_n_m2: f64,
    /// Root mean square of the deflection residuals (model − measured), m; ~0 for one test.
    pub rms_residual_m: f64,
    /// Largest `|residual|`, m.
    pub max_residual_m: f64,
    /// Standard error of `EI` from the least-squares Jacobian and the residual variance
    /// (`n − 1` degrees of freedom), N·m²; `None` for a single test, which has no residual.
    pub std_error_n_m2: Option<f64>,
    /// How much `EI` moves per metre of error in the deflections, N·m² per m: for one test
    /// `1 / (dy/dEI)`, for several the same for a common offset of all of them. Multiply by
    /// the measurement uncertainty (e.g. 1 mm) for a confidence figure of a single test.
    pub ei_per_deflection_n_m2_per_m: f64,
    /// Tests used.
    pub tests: usize,
    /// Forward solves spent.
    pub solves: usize,
}

impl FlexuralFit {
    /// The 95 % confidence interval of `EI`, N·m² (`EI ± t₀.₉₇₅,ₙ₋₁ · se`), when a standard
    /// error exists.
    pub fn ci95_n_m2(&self) -> Option<(f64, f64)> {
        let se = self.std_error_n_m2?;
        let t = student_t_975(self.tests.saturating_sub(1));
        Some((self.ei_n_m2 - t * se, self.ei_n_m2 + t * se))
    }
}

/// The flexural test rig: a section clamped horizontally, loaded by its own weight and a
/// tip mass, modelled with `elements` ANCF elements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cantilever {
    /// Flexible length, m.
    pub length_m: f64,
    /// Mass per unit length, kg/m.
    pub linear_density_kg_m: f64,
    /// Elements of the model (use the robot file's count, so the `EI` suits it).
    pub elements: usize,
    /// Axial rigidity, N; `None` applies the core's default rule (see
    /// [`crate::DEFAULT_EA_FACTOR`]), which scales with the `EI` tried.
    pub ea_n: Option<f64>,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
}

impl Cantilever {
    /// A rig of the given length and linear density, with the paper's 4 elements, the default
    /// axial rigidity rule and standard gravity.
    pub fn new(length_m: f64, linear_density_kg_m: f64) -> Self {
        Cantilever {
            length_m,
            linear_density_kg_m,
            elements: 4,
            ea_n: None,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
        }
    }

    /// The same rig with another element count.
    pub fn with_elements(mut self, elements: usize) -> Self {
        self.elements = elements;
        self
    }

    /// The same rig with an explicit axial rigidity, N.
    pub fn with_ea_n(mut self, ea_n: f64) -> Self {
        self.ea_n = Some(ea_n);
        self
    }

    fn check(&self) -> Result<(), IdentifyError> {
        let bad = |field, reason| Err(IdentifyError::InvalidParameter { field, reason });
        if !(self.length_m.is_finite() && self.length_m > 0.0) {
            return bad("length_m", "must be a positive, finite length");
        }
        if !(self.linear_density_kg_m.is_finite() && self.linear_density_kg_m >= 0.0) {
            return bad("linear_density_kg_m", "must be finite and not negative");
        }
        if self.elements == 0 {
            return bad("elements", "must be at least 1");
        }
        if let Some(ea) = self.ea_n {
            if !(ea.is_finite() && ea > 0.0) {
                return bad("ea_n", "must be positive and finite");
            }
        }
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 > 0.0) {
            return bad("gravity_m_s2", "must be positive and finite");
        }
        Ok(())
    }

    /// The one-section robot of the rig at a given `EI`.
    fn robot(&self, ei_n_m2: f64) -> Result<Robot<f64>, IdentifyError> {
        // The chambers are unused (no pressure); any valid pair will do.
        let mut s = Section::new(
            self.length_m,
            self.elements,
            ei_n_m2,
            self.linear_density_kg_m,
            [1.0, -1.0],
            1.0,
        );
        s.ea_n = self.ea_n;
        let base = Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        };
        Robot::new(&[s], base, self.gravity_m_s2).map_err(|_| IdentifyError::InvalidParameter {
            field: "ei_n_m2",
            reason: "must be positive and finite",
        })
    }

    /// The model's vertical tip deflection (m, negative downwards) for `EI` and a tip mass:
    /// a cold [`Solver::solve`] with `N` nodes of capacity.
    pub fn deflection_m<const N: usize>(
        &self,
        ei_n_m2: f64,
        tip_mass_kg: f64,
    ) -> Result<f64, IdentifyError> {
        self.check()?;
        if !(ei_n_m2.is_finite() && ei_n_m2 > 0.0) {
            return Err(IdentifyError::InvalidParameter {
                field: "ei_n_m2",
                reason: "must be positive and finite",
            });
        }
        if !(tip_mass_kg.is_finite() && tip_mass_kg >= 0.0) {
            return Err(IdentifyError::InvalidParameter {
                field: "tip_mass_kg",
                reason: "must be finite and not negative",
            });
        }
        self.solve::<N>(ei_n_m2, tip_mass_kg)
    }

    fn solve<const N: usize>(&self, ei: f64, mass: f64) -> Result<f64, IdentifyError> {
        let fail = |error| IdentifyError::Solve { ei_n_m2: ei, error };
        let robot = self.robot(ei)?;
        let solver = Solver::<f64, N>::new(&robot).map_err(fail)?;
        let load = Load::from_torques(&[0.0])
            .map_err(fail)?
            .with_payload_kg(mass);
        let sol = solver.solve(&load).map_err(fail)?;
        if !sol.stable {
            return Err(fail(SolveError::LimitPoint {
                load_fraction: 1.0,
                stage: "gravity and payload",
            }));
        }
        Ok(sol.tip().y_m)
    }

    /// Checks one test against the rig: finite, non-negative mass, a deflection strictly
    /// between `−L` and `0` (see the module docs).
    fn check_test(&self, index: usize, t: &LoadingTest) -> Result<(), IdentifyError> {
        if !t.tip_mass_kg.is_finite() {
            return Err(IdentifyError::NotFinite {
                index,
                field: "tip_mass_kg",
            });
        }
        if !t.deflection_m.is_finite() {
            return Err(IdentifyError::NotFinite {
                index,
                field: "deflection_m",
            });
        }
        if t.tip_mass_kg < 0.0 {
            return Err(IdentifyError::InvalidValue {
                index,
                field: "tip_mass_kg",
                value: t.tip_mass_kg,
                reason: "is negative",
            });
        }
        if self.linear_density_kg_m == 0.0 && t.tip_mass_kg == 0.0 {
            return Err(IdentifyError::NoSignal {
                reason: "a weightless section without a tip mass does not deflect",
            });
        }
        let y = t.deflection_m;
        let l = self.length_m;
        // Millimetres: beyond the length, at least 1 (a real deflection in mm; below 1 m a
        // value beyond the length is more likely a wrong reading in metres), and a plausible
        // deflection once divided by 1000.
        if y.abs() >= l && y.abs() >= 1.0 && y.abs() * 1e-3 < l {
            return Err(IdentifyError::SuspectedUnits {
                index: Some(index),
                field: "deflection_m",
                value: y,
                suspected: "millimetres",
                reason: "a tip cannot move further than the section is long; give metres",
            });
        }
        if y >= 0.0 {
            return Err(IdentifyError::ImpossibleDeflection {
                index,
                deflection_m: y,
                bound_m: 0.0,
                reason: "gravity deflects the tip downwards, so the deflection must be negative (below the clamp)",
            });
        }
        if y <= -l {
            return Err(IdentifyError::ImpossibleDeflection {
                index,
                deflection_m: y,
                bound_m: -l,
                reason: "even with EI → 0 the section only hangs straight down, so the deflection must be above minus the length",
            });
        }
        Ok(())
    }

    /// `EI` from one or more loading tests: the root of the model deflection for one test,
    /// least squares over several (see the module docs). `N` is the solver's node capacity.
    pub fn fit_ei<const N: usize>(
        &self,
        tests: &[LoadingTest],
    ) -> Result<FlexuralFit, IdentifyError> {
        self.check()?;
        if tests.is_empty() {
            return Err(IdentifyError::TooFewPoints {
                chamber: None,
                given: 0,
                needed: 1,
            });
        }
        for (i, t) in tests.iter().enumerate() {
            self.check_test(i, t)?;
        }
        // Deflections must grow with the mass (distinct masses only: repeats may scatter).
        for (i, a) in tests.iter().enumerate() {
            for (j, b) in tests.iter().enumerate() {
                if b.tip_mass_kg > a.tip_mass_kg && b.deflection_m > a.deflection_m {
                    return Err(IdentifyError::NonMonotone {
                        lighter: i,
                        heavier: j,
                    });
                }
            }
        }
        let mut solves = 0;
        // Single-test roots bracket the least-squares minimum.
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut sum = 0.0;
        for (i, t) in tests.iter().enumerate() {
            let u = self.root::<N>(i, t, &mut solves)?;
            lo = lo.min(u);
            hi = hi.max(u);
            sum += u;
        }
        let mut u = if tests.len() == 1 {
            lo
        } else {
            self.least_squares::<N>(tests, lo, hi, sum / tests.len() as f64, &mut solves)?
        };
        if !(u >= lo && u <= hi) {
            u = lo;
        }
        // Residuals and the Jacobian dy/du (u = ln EI) at the answer.
        let ei = exp(u);
        let (mut ss, mut max, mut jj, mut js) = (0.0, 0.0f64, 0.0, 0.0);
        for t in tests {
            let (y, j) = self.value_and_slope::<N>(u, t.tip_mass_kg, &mut solves)?;
            let r = y - t.deflection_m;
            ss += r * r;
            max = max.max(r.abs());
            jj += j * j;
            js += j;
        }
        let n = tests.len();
        let std_error_n_m2 = if n >= 2 && jj > 0.0 {
            Some(ei * sqrt(ss / (n - 1) as f64 / jj))
        } else {
            None
        };
        // A common offset δ of all deflections moves u by δ Σj / Σj².
        let ei_per = if jj > 0.0 {
            ei * js / jj
        } else {
            f64::INFINITY
        };
        Ok(FlexuralFit {
            ei_n_m2: ei,
            rms_residual_m: sqrt(ss / n as f64),
            max_residual_m: max,
            std_error_n_m2,
            ei_per_deflection_n_m2_per_m: ei_per.abs(),
            tests: n,
            solves,
        })
    }

    fn y_at<const N: usize>(
        &self,
        u: f64,
        mass: f64,
        solves: &mut usize,
    ) -> Result<f64, IdentifyError> {
        *solves += 1;
        self.solve::<N>(exp(u), mass)
    }

    /// Model deflection and `dy/d(ln EI)` by a central difference.
    fn value_and_slope<const N: usize>(
        &self,
        u: f64,
        mass: f64,
        solves: &mut usize,
    ) -> Result<(f64, f64), IdentifyError> {
        // The solver converges far below 1e-12 of the length, so a step of 1e-5 leaves a
        // truncation error of ~1e-10 and a rounding error of ~1e-7 relative: plenty for
        // Gauss–Newton and for a standard error.
        const H: f64 = 1e-5;
        let y = self.y_at::<N>(u, mass, solves)?;
        let yp = self.y_at::<N>(u + H, mass, solves)?;
        let ym = self.y_at::<N>(u - H, mass, solves)?;
        Ok((y, (yp - ym) / (2.0 * H)))
    }

    /// `ln EI` at which the model deflection equals test `index`'s.
    fn root<const N: usize>(
        &self,
        index: usize,
        t: &LoadingTest,
        solves: &mut usize,
    ) -> Result<f64, IdentifyError> {
        let l = self.length_m;
        let g = self.gravity_m_s2;
        let w =
            g * (self.linear_density_kg_m * l * l * l * l / 8.0 + t.tip_mass_kg * l * l * l / 3.0);
        let u0 = ln(w / -t.deflection_m);
        let f = |u: f64, solves: &mut usize| -> Result<f64, IdentifyError> {
            Ok(self.y_at::<N>(u, t.tip_mass_kg, solves)? - t.deflection_m)
        };
        let step = ln(4.0);
        // Upper end: f ≥ 0 (the model deflects no more than measured).
        let mut hi = u0;
        let mut f_hi = f(hi, solves)?;
        let mut k = 0;
        while f_hi < 0.0 {
            k += 1;
            if k > 40 {
                return Err(IdentifyError::NoSignal {
                    reason: "the model deflects more than measured even for a very stiff section",
                });
            }
            hi += step;
            f_hi = f(hi, solves)?;
        }
        // Lower end: f ≤ 0. Softer and softer, down to a millionth of the linear estimate.
        let mut lo = hi - step;
        let f_lo;
        loop {
            match f(lo, solves) {
                Ok(v) if v <= 0.0 => {
                    f_lo = v;
                    break;
                }
                Ok(_) if lo > u0 - ln(1e6) => lo -= step,
                Ok(_) | Err(_) => {
                    return Err(IdentifyError::ImpossibleDeflection {
                        index,
                        deflection_m: t.deflection_m,
                        bound_m: -l,
                        reason: "deeper than the model reaches before its solver gives up (nearly hanging straight down)",
                    })
                }
            }
        }
        if f_hi == 0.0 {
            return Ok(hi);
        }
        if f_lo == 0.0 {
            return Ok(lo);
        }
        brent(lo, f_lo, hi, f_hi, ROOT_TOLERANCE, |u| f(u, solves))
    }

    /// Gauss–Newton on `Σ r_i(u)²`, `u = ln EI`, kept inside `[lo, hi]`.
    fn least_squares<const N: usize>(
        &self,
        tests: &[LoadingTest],
        lo: f64,
        hi: f64,
        start: f64,
        solves: &mut usize,
    ) -> Result<f64, IdentifyError> {
        if hi - lo <= ROOT_TOLERANCE {
            return Ok(0.5 * (lo + hi));
        }
        let objective = |u: f64, solves: &mut usize| -> Result<f64, IdentifyError> {
            let mut s = 0.0;
            for t in tests {
                let r = self.y_at::<N>(u, t.tip_mass_kg, solves)? - t.deflection_m;
                s += r * r;
            }
            Ok(s)
        };
        let mut u = start;
        let mut s_u = objective(u, solves)?;
        for _ in 0..60 {
            let (mut rj, mut jj) = (0.0, 0.0);
            for t in tests {
                let (y, j) = self.value_and_slope::<N>(u, t.tip_mass_kg, solves)?;
                rj += (y - t.deflection_m) * j;
                jj += j * j;
            }
            if jj <= 0.0 {
                break;
            }
            let step = -rj / jj;
            let mut next = (u + step).clamp(lo, hi);
            let mut s_next = objective(next, solves)?;
            let mut halvings = 0;
            while s_next > s_u && halvings < 30 {
                next = 0.5 * (u + next);
                s_next = objective(next, solves)?;
                halvings += 1;
            }
            let moved = (next - u).abs();
            if s_next <= s_u {
                u = next;
                s_u = s_next;
            }
            if moved <= ROOT_TOLERANCE || halvings >= 30 {
                break;
            }
        }
        Ok(u)
    }
}

/// Brent's root finder on `[a, b]` with `f(a) f(b) < 0`, to a bracket of `tol` (absolute, in
/// the variable; with `u = ln EI` that is relative in `EI`).
fn brent<E>(
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<f64, E> {
    if fa.abs() < fb.abs() {
        core::mem::swap(&mut a, &mut b);
        core::mem::swap(&mut fa, &mut fb);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb == 0.0 {
            return Ok(b);
        }
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol1 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation or secant.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = d;
            }
        } else {
            d = m;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 {
            d
        } else if m > 0.0 {
            tol1
        } else {
            -tol1
        };
        fb = f(b)?;
    }
    Ok(b)
}

/// One horizontal bending test: a pressure in one chamber and the total bending angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BendingTest {
    /// The chamber fed (1 or 2).
    pub chamber: u32,
    /// The chamber's gauge pressure, kPa (not signed: the chamber says the direction).
    pub pressure_kpa: f64,
    /// The total bending angle of the section, degrees, counter-clockwise positive.
    pub angle_deg: f64,
}

/// A straight-line fit `M = a + b P` (the intercept diagnostic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterceptFit {
    /// Slope, m³.
    pub slope_m3: f64,
    /// Intercept, N·m.
    pub intercept_n_m: f64,
    /// Centred `R²`.
    pub r_squared: f64,
    /// Standard error of the slope, m³ (`n − 2` degrees of freedom); `None` with 2 points.
    pub slope_std_error_m3: Option<f64>,
    /// Standard error of the intercept, N·m; `None` with 2 points.
    pub intercept_std_error_n_m: Option<f64>,
}

/// The fit of one chamber.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChamberFit {
    /// The chamber (1 or 2).
    pub chamber: u32,
    /// Tests of this chamber.
    pub points: usize,
    /// `S_j` through the origin, m³.
    pub coefficient_m3: f64,
    /// Standard error of `S_j`, m³ (`n − 1` degrees of freedom).
    pub std_error_m3: f64,
    /// Uncentred `R²` of the fit through the origin.
    pub r_squared: f64,
    /// Root mean square of the torque residuals, N·m.
    pub rms_residual_n_m: f64,
    /// Root mean square of the angle residuals (measured − fitted), degrees.
    pub rms_residual_deg: f64,
    /// Largest `|angle residual|`, degrees.
    pub max_residual_deg: f64,
    /// Highest pressure tested, kPa.
    pub max_pressure_kpa: f64,
    /// The fit with an intercept; `None` when all pressures of the chamber are equal.
    pub with_intercept: Option<InterceptFit>,
    ei_over_l: f64,
}

impl ChamberFit {
    /// The 95 % confidence interval of `S_j`, m³.
    pub fn ci95_m3(&self) -> (f64, f64) {
        let h = student_t_975(self.points.saturating_sub(1)) * self.std_error_m3;
        (self.coefficient_m3 - h, self.coefficient_m3 + h)
    }

    /// The bending angle the fit predicts at a pressure, degrees.
    pub fn angle_deg_at(&self, pressure_kpa: f64) -> f64 {
        (self.coefficient_m3 * pressure_kpa * 1e3 / self.ei_over_l).to_degrees()
    }
}

/// The fits of a section's chambers: chamber 1, then chamber 2 if it was tested.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChamberFits {
    fits: [ChamberFit; MAX_CHAMBERS],
    count: usize,
}

impl ChamberFits {
    /// The fits, chamber 1 first.
    pub fn fits(&self) -> &[ChamberFit] {
        &self.fits[..self.count]
    }

    /// The coefficients `S_j`, m³, chamber 1 first (a robot file's `chamber_coefficients_m3`).
    pub fn coefficients_m3(&self) -> [f64; MAX_CHAMBERS] {
        let mut s = [0.0; MAX_CHAMBERS];
        for (v, f) in s.iter_mut().zip(self.fits()) {
            *v = f.coefficient_m3;
        }
        s
    }
}

/// Chamber coefficients from horizontal bending tests of a section with known `EI` and
/// flexible length `L` (see the module docs). Chamber 1 must be tested; chamber 2 is optional
/// (single-chamber sections); each tested chamber needs at least 2 tests.
///
/// ```
/// use ancf_core::identify::{fit_chambers, BendingTest};
/// let (ei, l) = (0.0231, 0.1528);
/// let angle = |s: f64, p_kpa: f64| (s * p_kpa * 1e3 * l / ei).to_degrees();
/// let tests = [
///     BendingTest { chamber: 1, pressure_kpa: 50.0, angle_deg: angle(1.23e-6, 50.0) },
///     BendingTest { chamber: 1, pressure_kpa: 100.0, angle_deg: angle(1.23e-6, 100.0) },
///     BendingTest { chamber: 2, pressure_kpa: 50.0, angle_deg: angle(-1.36e-6, 50.0) },
///     BendingTest { chamber: 2, pressure_kpa: 100.0, angle_deg: angle(-1.36e-6, 100.0) },
/// ];
/// let fits = fit_chambers(ei, l, &tests).unwrap();
/// let s = fits.coefficients_m3();
/// assert!((s[0] / 1.23e-6 - 1.0).abs() < 1e-12 && (s[1] / -1.36e-6 - 1.0).abs() < 1e-12);
/// ```
pub fn fit_chambers(
    ei_n_m2: f64,
    length_m: f64,
    tests: &[BendingTest],
) -> Result<ChamberFits, IdentifyError> {
    if !(ei_n_m2.is_finite() && ei_n_m2 > 0.0) {
        return Err(IdentifyError::InvalidParameter {
            field: "ei_n_m2",
            reason: "must be positive and finite",
        });
    }
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(IdentifyError::InvalidParameter {
            field: "length_m",
            reason: "must be a positive, finite length",
        });
    }
    let mut largest_angle = 0.0f64;
    for (i, t) in tests.iter().enumerate() {
        if !(t.chamber == 1 || t.chamber == 2) {
            return Err(IdentifyError::UnknownChamber {
                index: i,
                chamber: t.chamber,
            });
        }
        if !t.pressure_kpa.is_finite() {
            return Err(IdentifyError::NotFinite {
                index: i,
                field: "pressure_kpa",
            });
        }
        if !t.angle_deg.is_finite() {
            return Err(IdentifyError::NotFinite {
                index: i,
                field: "angle_deg",
            });
        }
        if t.pressure_kpa < 0.0 {
            return Err(IdentifyError::InvalidValue {
                index: i,
                field: "pressure_kpa",
                value: t.pressure_kpa,
                reason: "is negative: give the chamber's gauge pressure (not signed); the chamber column says which way it bends",
            });
        }
        if t.pressure_kpa > SUSPECT_PA_ABOVE_KPA {
            return Err(IdentifyError::SuspectedUnits {
                index: Some(i),
                field: "pressure_kpa",
                value: t.pressure_kpa,
                suspected: "pascals",
                reason: "it is above 2000 kPa, ten times the range of soft pneumatic actuators; give kilopascals",
            });
        }
        largest_angle = largest_angle.max(t.angle_deg.abs());
    }
    if !tests.is_empty() && largest_angle == 0.0 {
        return Err(IdentifyError::NoSignal {
            reason: "every bending angle is zero",
        });
    }
    if largest_angle > 0.0 && largest_angle <= SUSPECT_RAD_BELOW_DEG {
        return Err(IdentifyError::SuspectedUnits {
            index: None,
            field: "angle_deg",
            value: largest_angle,
            suspected: "radians",
            reason: "no bend exceeds π (3.1416); bending tests in degrees bend by tens of degrees; give degrees",
        });
    }
    let ei_over_l = ei_n_m2 / length_m;
    let mut fits = [empty_fit(ei_over_l); MAX_CHAMBERS];
    let mut count = 0;
    for chamber in 1..=MAX_CHAMBERS as u32 {
        let n = tests.iter().filter(|t| t.chamber == chamber).count();
        if n == 0 && chamber > 1 {
            break;
        }
        if n < 2 {
            return Err(IdentifyError::TooFewPoints {
                chamber: Some(chamber),
                given: n,
                needed: 2,
            });
        }
        let fit = fit_one(chamber, ei_over_l, tests)?;
        let wrong = if chamber == 1 {
            fit.coefficient_m3 <= 0.0
        } else {
            fit.coefficient_m3 >= 0.0
        };
        if wrong {
            return Err(IdentifyError::WrongSign {
                chamber,
                coefficient_m3: fit.coefficient_m3,
            });
        }
        fits[count] = fit;
        count += 1;
    }
    Ok(ChamberFits { fits, count })
}

fn empty_fit(ei_over_l: f64) -> ChamberFit {
    ChamberFit {
        chamber: 0,
        points: 0,
        coefficient_m3: 0.0,
        std_error_m3: 0.0,
        r_squared: 0.0,
        rms_residual_n_m: 0.0,
        rms_residual_deg: 0.0,
        max_residual_deg: 0.0,
        max_pressure_kpa: 0.0,
        with_intercept: None,
        ei_over_l,
    }
}

fn fit_one(
    chamber: u32,
    ei_over_l: f64,
    tests: &[BendingTest],
) -> Result<ChamberFit, IdentifyError> {
    // (P in Pa, M in N·m) of this chamber's tests.
    let points = || {
        tests
            .iter()
            .filter(move |t| t.chamber == chamber)
            .map(move |t| (t.pressure_kpa * 1e3, ei_over_l * t.angle_deg.to_radians()))
    };
    let (mut n, mut spp, mut spm, mut smm, mut sp, mut sm) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut p_max = 0.0f64;
    for (p, m) in points() {
        n += 1;
        spp += p * p;
        spm += p * m;
        smm += m * m;
        sp += p;
        sm += m;
        p_max = p_max.max(p);
    }
    if spp == 0.0 {
        return Err(IdentifyError::NoSignal {
            reason: "a chamber was only tested at zero pressure",
        });
    }
    let s = spm / spp;
    let (mut ss, mut max_deg) = (0.0, 0.0f64);
    for (p, m) in points() {
        let r = m - s * p;
        ss += r * r;
        max_deg = max_deg.max((r / ei_over_l).to_degrees().abs());
    }
    let nf = n as f64;
    let r_squared = if smm > 0.0 { 1.0 - ss / smm } else { 0.0 };
    let std_error_m3 = sqrt(ss / (nf - 1.0) / spp);
    let rms_n_m = sqrt(ss / nf);
    // With an intercept.
    let (pm, mm) = (sp / nf, sm / nf);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (p, m) in points() {
        sxx += (p - pm) * (p - pm);
        sxy += (p - pm) * (m - mm);
        syy += (m - mm) * (m - mm);
    }
    let with_intercept = if sxx > 0.0 {
        let b = sxy / sxx;
        let a = mm - b * pm;
        let mut ss2 = 0.0;
        for (p, m) in points() {
            let r = m - a - b * p;
            ss2 += r * r;
        }
        let (se_b, se_a) = if n > 2 {
            let s2 = ss2 / (nf - 2.0);
            (
                Some(sqrt(s2 / sxx)),
                Some(sqrt(s2 * (1.0 / nf + pm * pm / sxx))),
            )
        } else {
            (None, None)
        };
        Some(InterceptFit {
            slope_m3: b,
            intercept_n_m: a,
            r_squared: if syy > 0.0 { 1.0 - ss2 / syy } else { 1.0 },
            slope_std_error_m3: se_b,
            intercept_std_error_n_m: se_a,
        })
    } else {
        None
    };
    Ok(ChamberFit {
        chamber,
        points: n,
        coefficient_m3: s,
        std_error_m3,
        r_squared,
        rms_residual_n_m: rms_n_m,
        rms_residual_deg: (rms_n_m / ei_over_l).to_degrees(),
        max_residual_deg: max_deg,
        max_pressure_kpa: p_max / 1e3,
        with_intercept,
        ei_over_l,
    })
}

/// The torque that bends a weightless section of the forward model to `angle_rad` at its tip
/// (horizontal bending tests: gravity acts out of the bending plane). `M = EI θ / L` is the
/// exact answer for an inextensible continuum; the ANCF model (finite elements, the `EA`
/// penalty) bends slightly differently (≈1e-4 relative with 4 elements), so identifying
/// against the model itself needs this inverse. Newton on `θ(M)` with the arc slope `L/EI`,
/// warm-started, to 1e-13 rad.
pub fn model_torque_for_angle<const N: usize>(
    length_m: f64,
    elements: usize,
    ei_n_m2: f64,
    ea_n: Option<f64>,
    angle_rad: f64,
) -> Result<f64, IdentifyError> {
    let mut sec = Section::new(length_m, elements, ei_n_m2, 0.0, [1.0, -1.0], 1.0);
    sec.ea_n = ea_n;
    let base = Base {
        angle_rad: 0.0,
        offset_m: 0.0,
    };
    let invalid = |field, reason| IdentifyError::InvalidParameter { field, reason };
    if !(angle_rad.is_finite() && angle_rad.abs() < core::f64::consts::PI) {
        return Err(invalid("angle_deg", "must be finite and within ±180°"));
    }
    let robot = Robot::new(&[sec], base, 0.0).map_err(|_| {
        invalid(
            "length_m, elements, ei_n_m2 or ea_n",
            "are not a valid section",
        )
    })?;
    let solver =
        Solver::<f64, N>::new(&robot).map_err(|error| IdentifyError::Solve { ei_n_m2, error })?;
    let slope = length_m / ei_n_m2;
    let fail = |error| IdentifyError::Solve { ei_n_m2, error };
    let mut m = angle_rad / slope;
    let load = Load::from_torques(&[m]).map_err(fail)?;
    let mut sol = solver.solve(&load).map_err(fail)?;
    for _ in 0..50 {
        let miss = sol.tip().angle_rad - angle_rad;
        if miss.abs() <= 1e-13 {
            return Ok(m);
        }
        m -= miss / slope;
        let load = Load::from_torques(&[m]).map_err(fail)?;
        sol = solver.solve_from(&sol, &load).map_err(fail)?;
    }
    Err(fail(SolveError::NotConverged {
        iterations: 50,
        residual: f64::NAN,
    }))
}

/// [`fit_chambers`] with each test's torque from the forward model
/// ([`model_torque_for_angle`]) instead of `M = EI θ / L`: data synthesised with the same
/// model (`elements`, `ea_n`) are identified back exactly. The fit reports angles through
/// `L/EI` as before.
pub fn fit_chambers_model<const N: usize>(
    ei_n_m2: f64,
    length_m: f64,
    elements: usize,
    ea_n: Option<f64>,
    tests: &[BendingTest],
    scratch: &mut [BendingTest],
) -> Result<ChamberFits, IdentifyError> {
    if scratch.len() < tests.len() {
        return Err(IdentifyError::InvalidParameter {
            field: "scratch",
            reason: "needs one entry per test",
        });
    }
    // Checks the data (units, chambers, signs) on the measured angles first.
    fit_chambers(ei_n_m2, length_m, tests)?;
    for (out, t) in scratch.iter_mut().zip(tests) {
        let m = model_torque_for_angle::<N>(
            length_m,
            elements,
            ei_n_m2,
            ea_n,
            t.angle_deg.to_radians(),
        )?;
        // The angle an exact arc would show under that torque: the arc formula then gives m.
        *out = BendingTest {
            angle_deg: (m * length_m / ei_n_m2).to_degrees(),
            ..*t
        };
    }
    fit_chambers(ei_n_m2, length_m, &scratch[..tests.len()])
}

/// The 97.5 % quantile of Student's t distribution with `dof` degrees of freedom (the
/// half-width factor of a two-sided 95 % interval): a table to 30, then the Cornish–Fisher
/// expansion (error below 1e-4 there). `dof = 0` gives infinity.
pub fn student_t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010,
        2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860, 2.0796, 2.0739,
        2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
    ];
    match dof {
        0 => f64::INFINITY,
        1..=30 => TABLE[dof - 1],
        _ => {
            let z = 1.959_963_985_f64;
            let v = dof as f64;
            let z3 = z * z * z;
            let z5 = z3 * z * z;
            let z7 = z5 * z * z;
            z + (z3 + z) / (4.0 * v)
                + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
                + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        assert_eq!(student_t_975(1), 12.7062);
        // Cornish–Fisher at 40 and 120 dof against tabulated 2.0211 and 1.9799.
        assert!((student_t_975(40) - 2.0211).abs() < 2e-4);
        assert!((student_t_975(120) - 1.9799).abs() < 1e-4);
    }

    #[test]
    fn brent_finds_a_cubic_root() {
        let r: Result<f64, ()> = brent(0.0, -2.0, 2.0, 6.0, 1e-14, |x| Ok(x * x * x - 2.0));
        assert!((r.unwrap() - ComplexField::cbrt(2.0f64)).abs() < 1e-13);
    }
}
