//! `ancf.identify_flexural` and `ancf.identify_chambers` (section parameters from bench
//! tests, as `ancf identify`) and their results.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use ancf_core::identify::{Cantilever, STANDARD_GRAVITY_M_S2};
use ancf_report::identify::{
    bending_tests, loading_tests, Chambers, ChambersRequest, Flexural, FlexuralRequest, TorqueFrom,
    DEFAULT_MAX_PRESSURE_KPA,
};
use ancf_report::Names;

use super::{array, floats, number_or_floats, opt_floats, py_err, to_py};

/// EI from static loading tests (`ancf.identify_flexural`).
#[pyclass(name = "FlexuralResult", module = "ancf", frozen)]
pub struct PyFlexuralResult {
    out: Flexural,
}

#[pymethods]
impl PyFlexuralResult {
    /// The identified flexural rigidity, N·m².
    #[getter]
    fn ei_n_m2(&self) -> f64 {
        self.out.fit.ei_n_m2
    }

    /// Root mean square of the deflection residuals (model − measured), m; ~0 for one test.
    #[getter]
    fn residual_m(&self) -> f64 {
        self.out.fit.rms_residual_m
    }

    /// Largest |deflection residual|, m.
    #[getter]
    fn max_residual_m(&self) -> f64 {
        self.out.fit.max_residual_m
    }

    /// Standard error of EI, N·m² (from the residuals, n − 1 degrees of freedom); None for
    /// a single test.
    #[getter]
    fn std_error_n_m2(&self) -> Option<f64> {
        self.out.fit.std_error_n_m2
    }

    /// The 95 % confidence interval of EI, (low, high) N·m² (Student's t, n − 1 degrees of
    /// freedom); None for a single test.
    #[getter]
    fn ci95_n_m2(&self) -> Option<(f64, f64)> {
        self.out.fit.ci95_n_m2()
    }

    /// How much EI moves for 1 mm of error common to all deflections, N·m²: the confidence
    /// figure of a single test (multiply by its uncertainty in mm).
    #[getter]
    fn ei_per_mm_n_m2(&self) -> f64 {
        self.out.ei_per_mm_n_m2()
    }

    /// Tests used.
    #[getter]
    fn n_tests(&self) -> usize {
        self.out.fit.tests
    }

    /// Tip mass of each test, kg, shape (n,).
    #[getter]
    fn tip_mass_kg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.tip_mass_kg).collect();
        array(py, [v.len()], &v)
    }

    /// Measured deflection of each test, m (negative downwards), shape (n,).
    #[getter]
    fn deflection_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.deflection_m).collect();
        array(py, [v.len()], &v)
    }

    /// The model's deflection of each test at the identified EI, m, shape (n,).
    #[getter]
    fn model_deflection_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, [self.out.model_m.len()], &self.out.model_m)
    }

    /// Residual of each test, model − measured, m, shape (n,).
    #[getter]
    fn residuals_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.out.residuals_m();
        array(py, [v.len()], &v)
    }

    /// Flexible length of the rig, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.out.rig.length_m
    }

    /// Linear density of the section, kg/m.
    #[getter]
    fn linear_density_kg_m(&self) -> f64 {
        self.out.rig.linear_density_kg_m
    }

    /// ANCF elements of the model.
    #[getter]
    fn elements(&self) -> usize {
        self.out.rig.elements
    }

    /// Axial rigidity given, N; None for the core's default rule (700 EI / l²).
    #[getter]
    fn ea_n(&self) -> Option<f64> {
        self.out.rig.ea_n
    }

    /// Gravity of the bench, m/s².
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.out.rig.gravity_m_s2
    }

    /// Forward solves spent.
    #[getter]
    fn solves(&self) -> usize {
        self.out.fit.solves
    }

    /// Wall time of the identification in Rust, s.
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.out.time.as_secs_f64()
    }

    /// The keys and values of `ancf identify flexural --json` (its `toml_section` with the
    /// placeholder chamber coefficients, as the CLI writes it without
    /// `--chamber-coefficients-m3`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let snippet = self.out.toml_section(None, Names::Keys).map_err(py_err)?;
        to_py(py, &self.out.report(snippet))
    }

    /// A `[[section]]` table for a robot file with the identified EI (`ancf identify
    /// flexural --toml`): `chamber_coefficients_m3` (1 or 2 values, m³), or the paper's,
    /// marked as a placeholder.
    #[pyo3(signature = (chamber_coefficients_m3=None))]
    fn toml_section(&self, chamber_coefficients_m3: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let s = opt_floats(chamber_coefficients_m3, "chamber_coefficients_m3")?;
        self.out
            .toml_section(s.as_deref(), Names::Keys)
            .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "<ancf.FlexuralResult: EI = {:.6e} N·m², {} test(s), residual {:.3e} m>",
            self.out.fit.ei_n_m2, self.out.fit.tests, self.out.fit.rms_residual_m
        )
    }
}

/// Flexural rigidity EI of a section from static loading tests (paper eq. 35), as
/// `ancf identify flexural`: the section clamped horizontally, loaded by its own weight
/// (`linear_density_kg_m`, kg/m) and a tip mass (`tip_mass_kg`, kg), with the measured
/// vertical tip deflection (`deflection_m`, m, negative downwards). One test (two numbers):
/// the EI whose model deflection equals it; several (equal-length sequences): least squares
/// over all, with a standard error and a 95 % interval. The model is the robot's own ANCF
/// statics with `elements` elements (use the robot file's count) and axial rigidity `ea_n`
/// (N; None: the default rule). Raises ValueError for bad data (no tests, a deflection no EI
/// gives, suspected millimetres or grams, deflections not growing with the mass) with the
/// Rust message; ``units_checked=True`` skips the unit heuristics (millimetres, grams) for
/// data whose units are right (the CLI's ``--units-checked``). The GIL is released.
#[pyfunction]
#[pyo3(
    signature = (length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=4, ea_n=None, *, gravity_m_s2=STANDARD_GRAVITY_M_S2, units_checked=false),
    text_signature = "(length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=4, ea_n=None, *, gravity_m_s2=9.81, units_checked=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn identify_flexural(
    py: Python<'_>,
    length_m: f64,
    linear_density_kg_m: f64,
    tip_mass_kg: &Bound<'_, PyAny>,
    deflection_m: &Bound<'_, PyAny>,
    elements: i64,
    ea_n: Option<f64>,
    gravity_m_s2: f64,
    units_checked: bool,
) -> PyResult<PyFlexuralResult> {
    let (masses, _) = number_or_floats(tip_mass_kg, "tip_mass_kg")?;
    let (deflections, _) = number_or_floats(deflection_m, "deflection_m")?;
    let tests = loading_tests(&masses, &deflections).map_err(py_err)?;
    // A negative count becomes 0, which the core refuses ("elements must be at least 1").
    let mut rig = Cantilever::new(length_m, linear_density_kg_m)
        .with_elements(usize::try_from(elements).unwrap_or(0))
        .with_units_checked(units_checked);
    rig.ea_n = ea_n;
    rig.gravity_m_s2 = gravity_m_s2;
    let out = py
        .detach(|| {
            ancf_report::identify::identify_flexural(&FlexuralRequest {
                rig,
                tests,
                source: None,
                names: Names::Keys,
            })
        })
        .map_err(py_err)?;
    Ok(PyFlexuralResult { out })
}

/// Chamber coefficients S_j from horizontal bending tests (`ancf.identify_chambers`).
#[pyclass(name = "ChambersResult", module = "ancf", frozen)]
pub struct PyChambersResult {
    out: Chambers,
}

impl PyChambersResult {
    fn per_fit<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&ancf_core::identify::ChamberFit) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.fits.fits().iter().map(f).collect();
        array(py, [v.len()], &v)
    }
}

#[pymethods]
impl PyChambersResult {
    /// S_j through the origin, m³, one per chamber fitted (chamber 1 first), shape (k,):
    /// a robot file's `chamber_coefficients_m3`.
    #[getter]
    fn chamber_coefficients_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.coefficient_m3)
    }

    /// Q_j, m³/kPa, shape (k,): a robot file's `chamber_quadratic_m3_per_kpa` (0 below
    /// ``degree=2``).
    #[getter]
    fn chamber_quadratic_m3_per_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.quadratic_m3_per_kpa)
    }

    /// C_j, m³/kPa², shape (k,): a robot file's `chamber_cubic_m3_per_kpa2` (0 below
    /// ``degree=3``).
    #[getter]
    fn chamber_cubic_m3_per_kpa2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.cubic_m3_per_kpa2)
    }

    /// Degree of the fitted chamber curves (1: S alone).
    #[getter]
    fn degree(&self) -> usize {
        self.out.fits.degree()
    }

    /// The chambers fitted, int64, shape (k,): [1] or [1, 2].
    #[getter]
    fn chambers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| i64::from(f.chamber))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Uncentred R² of each fit through the origin, shape (k,).
    #[getter]
    fn r_squared<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.r_squared)
    }

    /// Standard error of each S_j, m³ (n − 1 degrees of freedom), shape (k,).
    #[getter]
    fn std_error_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.std_error_m3)
    }

    /// 95 % confidence interval of each S_j, m³, shape (k, 2) (low, high).
    #[getter]
    fn ci95_m3<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let fits = self.out.fits.fits();
        let v: Vec<f64> = fits
            .iter()
            .flat_map(|f| {
                let (a, b) = f.ci95_m3();
                [a, b]
            })
            .collect();
        array(py, [fits.len(), 2], &v)
    }

    /// Tests of each chamber, int64, shape (k,).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| f.points as i64)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// RMS of the angle residuals of each chamber, degrees, shape (k,).
    #[getter]
    fn rms_residual_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.rms_residual_deg)
    }

    /// Largest |angle residual| of each chamber, degrees, shape (k,).
    #[getter]
    fn max_residual_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.max_residual_deg)
    }

    /// RMS of the torque residuals of each chamber, N·m, shape (k,).
    #[getter]
    fn rms_residual_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| f.rms_residual_n_m)
    }

    /// The intercept of the diagnostic fit M = M0 + S P of each chamber, N·m, shape (k,);
    /// NaN where all pressures of a chamber are equal. A large one means a threshold
    /// pressure or an angle reference that was off.
    #[getter]
    fn intercept_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_fit(py, |f| {
            f.with_intercept.map_or(f64::NAN, |i| i.intercept_n_m)
        })
    }

    /// The diagnostic fit with an intercept per chamber, as in the CLI's JSON: a dict
    /// {"slope_m3", "intercept_n_m", "r_squared" (centred), "slope_std_error_m3",
    /// "intercept_std_error_n_m" (None with 2 points)}, or None where all pressures of the
    /// chamber are equal.
    #[getter]
    fn with_intercept<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.with_intercept())
    }

    /// The chamber of each test, int64, shape (n,).
    #[getter]
    fn chamber<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .out
            .tests
            .iter()
            .map(|t| i64::from(t.chamber))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// The gauge pressure of each test, kPa, shape (n,).
    #[getter]
    fn pressure_kpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.pressure_kpa).collect();
        array(py, [v.len()], &v)
    }

    /// The measured bending angle of each test, degrees, shape (n,).
    #[getter]
    fn angle_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.out.tests.iter().map(|t| t.angle_deg).collect();
        array(py, [v.len()], &v)
    }

    /// The fitted bending angle of each test, degrees, shape (n,).
    #[getter]
    fn fitted_angle_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.out.fitted_angles_deg();
        array(py, [v.len()], &v)
    }

    /// Residual of each test, measured − fitted angle, degrees, shape (n,).
    #[getter]
    fn residuals_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .out
            .tests
            .iter()
            .zip(self.out.fitted_angles_deg())
            .map(|(t, f)| t.angle_deg - f)
            .collect();
        array(py, [v.len()], &v)
    }

    /// The EI used, N·m².
    #[getter]
    fn ei_n_m2(&self) -> f64 {
        self.out.ei_n_m2
    }

    /// The flexible length used, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.out.length_m
    }

    /// The keys and values of `ancf identify chambers --json` (its `toml_section` with the
    /// CLI's defaults).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.out.report(self.out.default_toml_section()))
    }

    /// A `[[section]]` table for a robot file with the identified coefficients (`ancf
    /// identify chambers --toml`): `linear_density_kg_m` (kg/m; None: the built-in 0.5,
    /// marked as assumed), `elements`, `max_pressure_kpa` (kPa).
    #[pyo3(
        signature = (linear_density_kg_m=None, elements=4, max_pressure_kpa=DEFAULT_MAX_PRESSURE_KPA),
        text_signature = "($self, linear_density_kg_m=None, elements=4, max_pressure_kpa=200.0)"
    )]
    fn toml_section(
        &self,
        linear_density_kg_m: Option<f64>,
        elements: i64,
        max_pressure_kpa: f64,
    ) -> PyResult<String> {
        self.out
            .toml_section(
                linear_density_kg_m,
                usize::try_from(elements).unwrap_or(0),
                max_pressure_kpa,
                Names::Keys,
            )
            .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        let s: Vec<String> = self
            .out
            .fits
            .fits()
            .iter()
            .map(|f| format!("{:+.4e}", f.coefficient_m3))
            .collect();
        format!(
            "<ancf.ChambersResult: S = [{}] m³, {} tests>",
            s.join(", "),
            self.out.tests.len()
        )
    }
}

/// Chamber coefficients S_j from horizontal bending tests (paper eqs. 36–37), as
/// `ancf identify chambers`: with EI (N·m², e.g. from `identify_flexural`) and the flexible
/// length (m) known, each test's bending angle θ gives the torque M = EI θ / L, and
/// M = S_j P is fitted per chamber through the origin. `chamber` (1 or 2), `pressure_kpa`
/// (gauge pressure, kPa, not signed) and `angle_deg` (total bending angle, degrees,
/// counter-clockwise positive) are equal-length sequences, one entry per test. Chamber 1
/// needs at least 2 tests; chamber 2 is optional (0 or at least 2). Raises ValueError for
/// bad data (too few tests, a coefficient of the wrong sign, suspected pascals, megapascals
/// or radians) with the Rust message; ``units_checked=True`` skips the unit heuristics for
/// data whose units are right, such as real small-bend tests of 1–3° at 5–15 kPa (the CLI's
/// ``--units-checked``). ``torque_from="model"`` takes each torque from the forward model
/// of the section (``elements``, ``ea_n`` in N) instead of M = EI θ / L, so that S suits
/// that model exactly (the CLI's ``--torque-from model``). ``degree`` 2 or 3 fits the
/// curve M = 1000·p·(S + Q·p + C·p²) (p in kPa; the CLI's ``--degree``): ``to_dict()`` then
/// adds ``chamber_quadratic_m3_per_kpa`` (and ``chamber_cubic_m3_per_kpa2``) with their
/// standard errors and 95 % intervals.
#[pyfunction]
#[pyo3(
    signature = (ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from="arc", elements=4, ea_n=None, degree=1, units_checked=false),
    text_signature = "(ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from='arc', elements=4, ea_n=None, degree=1, units_checked=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn identify_chambers(
    ei_n_m2: f64,
    length_m: f64,
    chamber: &Bound<'_, PyAny>,
    pressure_kpa: &Bound<'_, PyAny>,
    angle_deg: &Bound<'_, PyAny>,
    torque_from: &str,
    elements: usize,
    ea_n: Option<f64>,
    degree: usize,
    units_checked: bool,
) -> PyResult<PyChambersResult> {
    let c = floats(chamber, "chamber")?;
    let p = floats(pressure_kpa, "pressure_kpa")?;
    let a = floats(angle_deg, "angle_deg")?;
    let tests = bending_tests(&c, &p, &a).map_err(py_err)?;
    let torque_from =
        TorqueFrom::parse(torque_from, elements, ea_n, Names::Keys).map_err(py_err)?;
    let out = ancf_report::identify::identify_chambers(&ChambersRequest {
        ei_n_m2,
        length_m,
        tests,
        torque_from,
        source: None,
        degree,
        units_checked,
        names: Names::Keys,
    })
    .map_err(py_err)?;
    Ok(PyChambersResult { out })
}
