//! The flexural rigidity `EI` of a section from static loading tests of a horizontal
//! cantilever (paper eq. 35; see the module docs of `identify`).

use crate::error::SolveError;
use crate::load::Load;
use crate::robot::{Base, Robot, Section};
use crate::scalar::{exp, ln, sqrt};
use crate::solver::Solver;

use super::error::IdentifyError;
use super::stats::student_t_975;

/// Gravity of the bench, m/s² (the same default as robot files).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

/// Relative width of the `EI` bracket at which the single-test root find stops.
pub const ROOT_TOLERANCE: f64 = 1e-12;

/// A tip mass of at least 1 "kg" and more than this many times the section's own mass
/// (`ρ L`) is taken for grams: identification tests load a soft section with tens of grams
/// (the paper: 30 and 50 g on sections of about 76 g), and at twenty times its own weight
/// the tip hangs almost straight down, where the deflection says little about `EI`.
pub const SUSPECT_GRAMS_ABOVE_SECTION_MASSES: f64 = 20.0;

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
    /// The 95 % confidence interval of `EI`, N·m², when a standard error exists: on the
    /// log scale the fit works in (`EI · exp(± t₀.₉₇₅,ₙ₋₁ · se / EI)`, `se / EI` being the
    /// standard error of `ln EI`), so it is never negative, as `EI ± t · se` was for few,
    /// noisy tests.
    pub fn ci95_n_m2(&self) -> Option<(f64, f64)> {
        let se = self.std_error_n_m2?;
        let t = student_t_975(self.tests.saturating_sub(1));
        let f = exp(t * se / self.ei_n_m2);
        Some((self.ei_n_m2 / f, self.ei_n_m2 * f))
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
    /// The tests' units have been checked: skips the unit heuristics (deflections in
    /// millimetres, tip masses in grams), keeping every other check.
    pub units_checked: bool,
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
            units_checked: false,
        }
    }

    /// The same rig with the unit heuristics skipped (`true`) or applied.
    pub fn with_units_checked(mut self, units_checked: bool) -> Self {
        self.units_checked = units_checked;
        self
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
    /// a cold [`Solver::solve`](crate::Solver::solve) with `N` nodes of capacity.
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
        let section_kg = self.linear_density_kg_m * l;
        if !self.units_checked
            && t.tip_mass_kg >= 1.0
            && t.tip_mass_kg > SUSPECT_GRAMS_ABOVE_SECTION_MASSES * section_kg
        {
            return Err(IdentifyError::SuspectedUnits {
                index: Some(index),
                field: "tip_mass_kg",
                value: t.tip_mass_kg,
                suspected: "grams",
                reason: "it is at least 1 and over 20 times the section's own mass (linear density × length); give kilograms",
            });
        }
        if !self.units_checked && y.abs() >= l && y.abs() >= 1.0 && y.abs() * 1e-3 < l {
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::ComplexField;

    #[test]
    fn the_interval_is_on_the_log_scale_and_never_negative() {
        // Few noisy tests: a standard error of 60 % of EI, 2 degrees of freedom.
        let fit = FlexuralFit {
            ei_n_m2: 0.02,
            rms_residual_m: 0.0,
            max_residual_m: 0.0,
            std_error_n_m2: Some(0.012),
            ei_per_deflection_n_m2_per_m: 0.0,
            tests: 3,
            solves: 0,
        };
        let (lo, hi) = fit.ci95_n_m2().unwrap();
        // t(0.975, 2) = 4.302653: EI ± t·se would start at -0.0316.
        let f = (4.302_652_729_911_275_f64 * 0.6).exp();
        assert!(lo > 0.0);
        // (The tabulated t is within 1e-5 of the exact quantile used here.)
        assert!((lo * f / 0.02 - 1.0).abs() < 1e-4, "{lo}");
        assert!((hi / f / 0.02 - 1.0).abs() < 1e-4, "{hi}");
        // Symmetric in ln EI.
        assert!((lo * hi - 0.02 * 0.02).abs() < 1e-15);
    }

    #[test]
    fn brent_finds_a_cubic_root() {
        let r: Result<f64, ()> = brent(0.0, -2.0, 2.0, 6.0, 1e-14, |x| Ok(x * x * x - 2.0));
        assert!((r.unwrap() - ComplexField::cbrt(2.0f64)).abs() < 1e-13);
    }
}
