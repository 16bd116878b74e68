//! The chamber coefficients `S_j` of a section from horizontal bending tests (paper eqs.
//! 36–37; see the module docs of `identify`).

use crate::error::SolveError;
use crate::load::Load;
use crate::robot::{Base, Robot, Section, MAX_CHAMBERS};
use crate::solver::Solver;

use super::curve::{curve_torque, fit_curve, grows_in_magnitude};
use super::error::IdentifyError;
use super::stats::{fit_line, fit_through_origin, student_t_975, InterceptFit};

/// Pressures above this in a `pressure_kpa` column are taken for pascals: 2 MPa is ten times
/// the working range of soft pneumatic actuators (the paper's: 200 kPa).
pub const SUSPECT_PA_ABOVE_KPA: f64 = 2000.0;

/// When the largest `|angle|` of a bending data set is at most this many "degrees", the
/// column is taken for radians: a test set that can identify `S_j` bends the section by tens
/// of degrees (the readings are good to about 1°), and in radians no bend of a half turn or
/// less exceeds π. A genuine degree data set this small would be too weak to identify
/// anything either.
pub const SUSPECT_RAD_BELOW_DEG: f64 = core::f64::consts::PI;

/// When every pressure of a bending data set is at most this many "kPa" while the section
/// bends by more than [`SUSPECT_RAD_BELOW_DEG`] degrees, the column is taken for megapascals
/// (or bar): soft pneumatic chambers bend by degrees only at tens of kPa (the paper's: about
/// 0.3°/kPa), and 2 MPa is already the top of [`SUSPECT_PA_ABOVE_KPA`]'s range.
pub const SUSPECT_MPA_BELOW_KPA: f64 = 2.0;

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
    /// Degree of the fitted curve `M = 1000·p·(S + Q·p + C·p²)`: 1 (S alone), 2 or 3.
    pub degree: usize,
    /// `Q_j`, m³/kPa (a robot file's `chamber_quadratic_m3_per_kpa`; 0 below degree 2).
    pub quadratic_m3_per_kpa: f64,
    /// Standard error of `Q_j`, m³/kPa.
    pub quadratic_std_error_m3_per_kpa: f64,
    /// `C_j`, m³/kPa² (a robot file's `chamber_cubic_m3_per_kpa2`; 0 below degree 3).
    pub cubic_m3_per_kpa2: f64,
    /// Standard error of `C_j`, m³/kPa².
    pub cubic_std_error_m3_per_kpa2: f64,
    ei_over_l: f64,
}

impl ChamberFit {
    /// The 95 % confidence interval of `S_j`, m³ (`n − degree` degrees of freedom).
    pub fn ci95_m3(&self) -> (f64, f64) {
        let h = self.t975() * self.std_error_m3;
        (self.coefficient_m3 - h, self.coefficient_m3 + h)
    }

    /// The 95 % confidence intervals of `Q_j` (m³/kPa) and `C_j` (m³/kPa²).
    pub fn ci95_curve(&self) -> [(f64, f64); 2] {
        let t = self.t975();
        let (q, sq) = (
            self.quadratic_m3_per_kpa,
            self.quadratic_std_error_m3_per_kpa,
        );
        let (c, sc) = (self.cubic_m3_per_kpa2, self.cubic_std_error_m3_per_kpa2);
        [(q - t * sq, q + t * sq), (c - t * sc, c + t * sc)]
    }

    fn t975(&self) -> f64 {
        student_t_975(self.points.saturating_sub(self.degree.max(1)))
    }

    /// The bending angle the fit predicts at a pressure, degrees.
    pub fn angle_deg_at(&self, pressure_kpa: f64) -> f64 {
        if self.degree <= 1 {
            return (self.coefficient_m3 * pressure_kpa * 1e3 / self.ei_over_l).to_degrees();
        }
        (curve_torque(&self.curve(), pressure_kpa) / self.ei_over_l).to_degrees()
    }

    /// `[S, Q, C]`, m³, m³/kPa, m³/kPa².
    fn curve(&self) -> [f64; 3] {
        [
            self.coefficient_m3,
            self.quadratic_m3_per_kpa,
            self.cubic_m3_per_kpa2,
        ]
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

    /// The quadratic terms `Q_j`, m³/kPa, chamber 1 first.
    pub fn quadratic_m3_per_kpa(&self) -> [f64; MAX_CHAMBERS] {
        let mut s = [0.0; MAX_CHAMBERS];
        for (v, f) in s.iter_mut().zip(self.fits()) {
            *v = f.quadratic_m3_per_kpa;
        }
        s
    }

    /// The cubic terms `C_j`, m³/kPa², chamber 1 first.
    pub fn cubic_m3_per_kpa2(&self) -> [f64; MAX_CHAMBERS] {
        let mut s = [0.0; MAX_CHAMBERS];
        for (v, f) in s.iter_mut().zip(self.fits()) {
            *v = f.cubic_m3_per_kpa2;
        }
        s
    }

    /// The degree of the curves (1: linear chambers).
    pub fn degree(&self) -> usize {
        self.fits().first().map_or(1, |f| f.degree)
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
    fit_chambers_curve(ei_n_m2, length_m, tests, 1)
}

/// [`fit_chambers`] with a curve of `degree` 1, 2 or 3 per chamber,
/// `M = 1000·p·(S + Q·p + C·p²)` (`p` in kPa), fitted through the origin; each tested chamber
/// needs `degree + 1` tests, and the fitted torque must grow in magnitude over the pressures
/// tested (as a robot file requires).
pub fn fit_chambers_curve(
    ei_n_m2: f64,
    length_m: f64,
    tests: &[BendingTest],
    degree: usize,
) -> Result<ChamberFits, IdentifyError> {
    fit_chambers_curve_with(ei_n_m2, length_m, tests, degree, false)
}

/// [`fit_chambers_curve`], with `units_checked` skipping the unit heuristics (suspected
/// pascals, megapascals and radians: [`SUSPECT_PA_ABOVE_KPA`], [`SUSPECT_MPA_BELOW_KPA`],
/// [`SUSPECT_RAD_BELOW_DEG`]) for data the user has checked, such as real small-bend tests
/// of 1–3° at 5–15 kPa. Every other check stays.
pub fn fit_chambers_curve_with(
    ei_n_m2: f64,
    length_m: f64,
    tests: &[BendingTest],
    degree: usize,
    units_checked: bool,
) -> Result<ChamberFits, IdentifyError> {
    if !(1..=3).contains(&degree) {
        return Err(IdentifyError::InvalidParameter {
            field: "degree",
            reason: "must be 1, 2 or 3",
        });
    }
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
    let (mut largest_angle, mut largest_pressure) = (0.0f64, 0.0f64);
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
        if !units_checked && t.pressure_kpa > SUSPECT_PA_ABOVE_KPA {
            return Err(IdentifyError::SuspectedUnits {
                index: Some(i),
                field: "pressure_kpa",
                value: t.pressure_kpa,
                suspected: "pascals",
                reason: "it is above 2000 kPa, ten times the range of soft pneumatic actuators; give kilopascals",
            });
        }
        largest_angle = largest_angle.max(t.angle_deg.abs());
        largest_pressure = largest_pressure.max(t.pressure_kpa);
    }
    if !tests.is_empty() && largest_angle == 0.0 {
        return Err(IdentifyError::NoSignal {
            reason: "every bending angle is zero",
        });
    }
    if !units_checked && largest_angle > 0.0 && largest_angle <= SUSPECT_RAD_BELOW_DEG {
        return Err(IdentifyError::SuspectedUnits {
            index: None,
            field: "angle_deg",
            value: largest_angle,
            suspected: "radians",
            reason: "no bend exceeds π (3.1416); bending tests in degrees bend by tens of degrees; give degrees",
        });
    }
    if !units_checked
        && largest_pressure > 0.0
        && largest_pressure <= SUSPECT_MPA_BELOW_KPA
        && largest_angle > SUSPECT_RAD_BELOW_DEG
    {
        return Err(IdentifyError::SuspectedUnits {
            index: None,
            field: "pressure_kpa",
            value: largest_pressure,
            suspected: "megapascals or bar",
            reason: "no pressure exceeds 2 kPa, yet the section bends by more than π degrees; soft pneumatic chambers need tens of kPa for that; give kilopascals (1 MPa = 1000 kPa, 1 bar = 100 kPa)",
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
        if n < degree + 1 {
            return Err(IdentifyError::TooFewPoints {
                chamber: Some(chamber),
                given: n,
                needed: degree + 1,
            });
        }
        let mut fit = fit_one(chamber, ei_over_l, tests)?;
        if degree > 1 {
            fit_curve_of(&mut fit, tests, degree)?;
        }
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
        degree: 1,
        quadratic_m3_per_kpa: 0.0,
        quadratic_std_error_m3_per_kpa: 0.0,
        cubic_m3_per_kpa2: 0.0,
        cubic_std_error_m3_per_kpa2: 0.0,
        ei_over_l,
    }
}

/// Replaces the linear fit of `fit` by a curve of `degree` (2 or 3): coefficients, their
/// errors, and the residual statistics of the curve.
fn fit_curve_of(
    fit: &mut ChamberFit,
    tests: &[BendingTest],
    degree: usize,
) -> Result<(), IdentifyError> {
    let (chamber, ei_over_l) = (fit.chamber, fit.ei_over_l);
    let points = || {
        tests
            .iter()
            .filter(move |t| t.chamber == chamber)
            .map(move |t| (t.pressure_kpa, ei_over_l * t.angle_deg.to_radians()))
    };
    let curve = fit_curve(points, degree).ok_or(IdentifyError::NoSignal {
        reason: "a chamber has fewer distinct non-zero pressures than the curve has terms",
    })?;
    let sign = if chamber == 1 { 1.0 } else { -1.0 };
    if !grows_in_magnitude(&curve.coefficients, fit.max_pressure_kpa, sign) {
        return Err(IdentifyError::InvalidParameter {
            field: "degree",
            reason: "gives a fitted chamber torque that does not grow with the pressure over the pressures tested; use a lower degree or more tests",
        });
    }
    let [s, q, c] = curve.coefficients;
    let [ss, sq, sc] = curve.std_errors;
    fit.degree = degree;
    fit.coefficient_m3 = s;
    fit.std_error_m3 = ss;
    fit.quadratic_m3_per_kpa = q;
    fit.quadratic_std_error_m3_per_kpa = sq;
    fit.cubic_m3_per_kpa2 = c;
    fit.cubic_std_error_m3_per_kpa2 = sc;
    fit.r_squared = curve.r_squared;
    fit.rms_residual_n_m = curve.rms_residual;
    fit.rms_residual_deg = (curve.rms_residual / ei_over_l).to_degrees();
    fit.points = curve.n;
    let mut max_deg = 0.0f64;
    for (p, m) in points() {
        let r = m - curve_torque(&curve.coefficients, p);
        max_deg = max_deg.max((r / ei_over_l).to_degrees().abs());
    }
    fit.max_residual_deg = max_deg;
    Ok(())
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
    let fit = fit_through_origin(points).ok_or(IdentifyError::NoSignal {
        reason: "a chamber was only tested at zero pressure",
    })?;
    let (mut p_max, mut max_deg) = (0.0f64, 0.0f64);
    for (p, m) in points() {
        p_max = p_max.max(p);
        let r = m - fit.slope * p;
        max_deg = max_deg.max((r / ei_over_l).to_degrees().abs());
    }
    Ok(ChamberFit {
        chamber,
        points: fit.n,
        coefficient_m3: fit.slope,
        std_error_m3: fit.std_error,
        r_squared: fit.r_squared,
        rms_residual_n_m: fit.rms_residual,
        rms_residual_deg: (fit.rms_residual / ei_over_l).to_degrees(),
        max_residual_deg: max_deg,
        max_pressure_kpa: p_max / 1e3,
        with_intercept: fit_line(points),
        degree: 1,
        quadratic_m3_per_kpa: 0.0,
        quadratic_std_error_m3_per_kpa: 0.0,
        cubic_m3_per_kpa2: 0.0,
        cubic_std_error_m3_per_kpa2: 0.0,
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
    fit_chambers_model_curve::<N>(ei_n_m2, length_m, elements, ea_n, tests, scratch, 1)
}

/// [`fit_chambers_model`] with curves of `degree` 1, 2 or 3 ([`fit_chambers_curve`]).
pub fn fit_chambers_model_curve<const N: usize>(
    ei_n_m2: f64,
    length_m: f64,
    elements: usize,
    ea_n: Option<f64>,
    tests: &[BendingTest],
    scratch: &mut [BendingTest],
    degree: usize,
) -> Result<ChamberFits, IdentifyError> {
    fit_chambers_model_curve_with::<N>(
        ei_n_m2, length_m, elements, ea_n, tests, scratch, degree, false,
    )
}

/// [`fit_chambers_model_curve`], with `units_checked` skipping the unit heuristics as in
/// [`fit_chambers_curve_with`].
#[allow(clippy::too_many_arguments)]
pub fn fit_chambers_model_curve_with<const N: usize>(
    ei_n_m2: f64,
    length_m: f64,
    elements: usize,
    ea_n: Option<f64>,
    tests: &[BendingTest],
    scratch: &mut [BendingTest],
    degree: usize,
    units_checked: bool,
) -> Result<ChamberFits, IdentifyError> {
    if scratch.len() < tests.len() {
        return Err(IdentifyError::InvalidParameter {
            field: "scratch",
            reason: "needs one entry per test",
        });
    }
    // Checks the data (units, chambers, signs) on the measured angles first.
    fit_chambers_curve_with(ei_n_m2, length_m, tests, degree, units_checked)?;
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
    fit_chambers_curve_with(
        ei_n_m2,
        length_m,
        &scratch[..tests.len()],
        degree,
        units_checked,
    )
}
