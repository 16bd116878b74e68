//! `ancf.identify_flexural` and `ancf.identify_chambers` (section parameters from bench
//! tests, as `ancf identify`) and their results.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use ancf_core::identify::{Cantilever, FlexuralFit, LoadingTest, STANDARD_GRAVITY_M_S2};
use ancf_report::csv::count;
use ancf_report::identify::{
    bending_tests, loading_tests, Chambers, ChambersRequest, Flexural, FlexuralRequest, TorqueFrom,
    DEFAULT_MAX_PRESSURE_KPA,
};
use ancf_report::Names;
use serde_json::{json, Value};

use super::results::state;

use super::{
    array, floats, number_or_floats, opt_floats, py_err, to_py, Degree, EaN, EiNM2, Elements,
    GravityMS2, LengthM, LinearDensityKgM, MaxPressureKpa,
};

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

    /// Pickling: the rig, the tests, the model deflections, the fit and the time, every
    /// float as its bit pattern (exact).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let mut v = flexural_state(&self.out);
        v["time"] = state::duration(self.out.time);
        let f = py.get_type::<PyFlexuralResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(text: &str) -> PyResult<Self> {
        let v = state::parse(text)?;
        let rig = v.get("rig").ok_or_else(|| state::bad_state("rig"))?;
        let mut cantilever = Cantilever::new(
            state::float(rig, "length_m")?,
            state::float(rig, "linear_density_kg_m")?,
        )
        .with_elements(state::count(rig, "elements")?)
        .with_units_checked(state::flag(rig, "units_checked")?);
        cantilever.ea_n = state::opt_float(rig, "ea_n")?;
        cantilever.gravity_m_s2 = state::float(rig, "gravity_m_s2")?;
        let masses = state::floats(&v, "tip_mass_kg")?;
        let deflections = state::floats(&v, "deflection_m")?;
        let model_m = state::floats(&v, "model_m")?;
        if masses.len() != deflections.len() || masses.len() != model_m.len() {
            return Err(state::bad_state("the test columns differ in length"));
        }
        let fit = v.get("fit").ok_or_else(|| state::bad_state("fit"))?;
        let fit = FlexuralFit {
            ei_n_m2: state::float(fit, "ei_n_m2")?,
            rms_residual_m: state::float(fit, "rms_residual_m")?,
            max_residual_m: state::float(fit, "max_residual_m")?,
            std_error_n_m2: state::opt_float(fit, "std_error_n_m2")?,
            ei_per_deflection_n_m2_per_m: state::float(fit, "ei_per_deflection_n_m2_per_m")?,
            tests: state::count(fit, "tests")?,
            solves: state::count(fit, "solves")?,
        };
        Ok(PyFlexuralResult {
            out: Flexural {
                rig: cantilever,
                tests: masses
                    .iter()
                    .zip(&deflections)
                    .map(|(&tip_mass_kg, &deflection_m)| LoadingTest {
                        tip_mass_kg,
                        deflection_m,
                    })
                    .collect(),
                model_m,
                fit,
                time: state::duration_of(&v, "time")?,
            },
        })
    }

    /// Equal when the rig, the tests and the fit are, bit for bit (the time aside).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyFlexuralResult>()
            .is_ok_and(|o| flexural_state(&o.get().out) == flexural_state(&self.out))
    }

    fn __repr__(&self) -> String {
        format!(
            "<ancf.FlexuralResult: EI = {:.6e} N·m², {}, residual {:.3e} m>",
            self.out.fit.ei_n_m2,
            count(self.out.fit.tests, "test"),
            self.out.fit.rms_residual_m
        )
    }
}

/// The state of a flexural identification without its time, floats as bit patterns.
fn flexural_state(out: &Flexural) -> Value {
    let (r, f) = (&out.rig, &out.fit);
    let masses: Vec<f64> = out.tests.iter().map(|t| t.tip_mass_kg).collect();
    let deflections: Vec<f64> = out.tests.iter().map(|t| t.deflection_m).collect();
    json!({
        "rig": {
            "length_m": r.length_m.to_bits(),
            "linear_density_kg_m": r.linear_density_kg_m.to_bits(),
            "elements": r.elements,
            "ea_n": state::opt_bits(r.ea_n),
            "gravity_m_s2": r.gravity_m_s2.to_bits(),
            "units_checked": r.units_checked,
        },
        "tip_mass_kg": state::bits(&masses),
        "deflection_m": state::bits(&deflections),
        "model_m": state::bits(&out.model_m),
        "fit": {
            "ei_n_m2": f.ei_n_m2.to_bits(),
            "rms_residual_m": f.rms_residual_m.to_bits(),
            "max_residual_m": f.max_residual_m.to_bits(),
            "std_error_n_m2": state::opt_bits(f.std_error_n_m2),
            "ei_per_deflection_n_m2_per_m": f.ei_per_deflection_n_m2_per_m.to_bits(),
            "tests": f.tests,
            "solves": f.solves,
        },
    })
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
    signature = (length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=Elements(4), ea_n=None, *, gravity_m_s2=GravityMS2(STANDARD_GRAVITY_M_S2), units_checked=false),
    text_signature = "(length_m, linear_density_kg_m, tip_mass_kg, deflection_m, elements=4, ea_n=None, *, gravity_m_s2=9.81, units_checked=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn identify_flexural(
    py: Python<'_>,
    length_m: LengthM,
    linear_density_kg_m: LinearDensityKgM,
    tip_mass_kg: &Bound<'_, PyAny>,
    deflection_m: &Bound<'_, PyAny>,
    elements: Elements,
    ea_n: Option<EaN>,
    gravity_m_s2: GravityMS2,
    units_checked: bool,
) -> PyResult<PyFlexuralResult> {
    let (length_m, linear_density_kg_m, elements) = (length_m.0, linear_density_kg_m.0, elements.0);
    let (ea_n, gravity_m_s2) = (ea_n.map(|e| e.0), gravity_m_s2.0);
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
    /// What it was computed from: the fits are not constructible outside the core, so a
    /// pickle holds the request and is restored by running it again (deterministic: the
    /// same fits bit for bit), with the original time.
    req: ChambersRequest,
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
        signature = (linear_density_kg_m=None, elements=Elements(4), max_pressure_kpa=MaxPressureKpa(DEFAULT_MAX_PRESSURE_KPA)),
        text_signature = "($self, linear_density_kg_m=None, elements=4, max_pressure_kpa=200.0)"
    )]
    fn toml_section(
        &self,
        linear_density_kg_m: Option<LinearDensityKgM>,
        elements: Elements,
        max_pressure_kpa: MaxPressureKpa,
    ) -> PyResult<String> {
        self.out
            .toml_section(
                linear_density_kg_m.map(|d| d.0),
                usize::try_from(elements.0).unwrap_or(0),
                max_pressure_kpa.0,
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
            "<ancf.ChambersResult: S = [{}] m³, {}>",
            s.join(", "),
            count(self.out.tests.len(), "test")
        )
    }

    /// Pickling: the request (EI, length, tests, torque rule, degree, units check) and the
    /// time, every float as its bit pattern; restoring runs the fit again, which gives the
    /// same result bit for bit.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let mut v = chambers_state(&self.req);
        v["time"] = state::duration(self.out.time);
        let f = py.get_type::<PyChambersResult>().getattr("_from_state")?;
        Ok((f, (v.to_string(),)))
    }

    /// The result of a pickled state (`__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, text: &str) -> PyResult<Self> {
        let v = state::parse(text)?;
        let c = state::floats(&v, "chamber")?;
        let p = state::floats(&v, "pressure_kpa")?;
        let a = state::floats(&v, "angle_deg")?;
        let tests = bending_tests(&c, &p, &a).map_err(py_err)?;
        let torque_from = match v.get("torque_from") {
            Some(Value::String(s)) if s == "arc" => TorqueFrom::Arc,
            Some(m @ Value::Object(_)) => TorqueFrom::Model {
                elements: state::count(m, "elements")?,
                ea_n: state::opt_float(m, "ea_n")?,
            },
            _ => return Err(state::bad_state("torque_from")),
        };
        let req = ChambersRequest {
            ei_n_m2: state::float(&v, "ei_n_m2")?,
            length_m: state::float(&v, "length_m")?,
            tests,
            torque_from,
            source: None,
            degree: state::count(&v, "degree")?,
            units_checked: state::flag(&v, "units_checked")?,
            names: Names::Keys,
        };
        let mut out = py
            .detach(|| ancf_report::identify::identify_chambers(&req))
            .map_err(py_err)?;
        out.time = state::duration_of(&v, "time")?;
        Ok(PyChambersResult { out, req })
    }

    /// Equal when computed from the same request, bit for bit (the time aside): the fits
    /// follow from it.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyChambersResult>()
            .is_ok_and(|o| chambers_state(&o.get().req) == chambers_state(&self.req))
    }
}

/// The state of a chamber identification's request, floats as bit patterns.
fn chambers_state(req: &ChambersRequest) -> Value {
    let column = |f: fn(&ancf_core::identify::BendingTest) -> f64| {
        state::bits(&req.tests.iter().map(f).collect::<Vec<f64>>())
    };
    json!({
        "ei_n_m2": req.ei_n_m2.to_bits(),
        "length_m": req.length_m.to_bits(),
        "chamber": column(|t| f64::from(t.chamber)),
        "pressure_kpa": column(|t| t.pressure_kpa),
        "angle_deg": column(|t| t.angle_deg),
        "torque_from": match req.torque_from {
            TorqueFrom::Arc => json!("arc"),
            TorqueFrom::Model { elements, ea_n } => {
                json!({"elements": elements, "ea_n": state::opt_bits(ea_n)})
            }
        },
        "degree": req.degree,
        "units_checked": req.units_checked,
    })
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
    signature = (ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from="arc", elements=Elements(4), ea_n=None, degree=Degree(1), units_checked=false),
    text_signature = "(ei_n_m2, length_m, chamber, pressure_kpa, angle_deg, *, torque_from='arc', elements=4, ea_n=None, degree=1, units_checked=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(super) fn identify_chambers(
    ei_n_m2: EiNM2,
    length_m: LengthM,
    chamber: &Bound<'_, PyAny>,
    pressure_kpa: &Bound<'_, PyAny>,
    angle_deg: &Bound<'_, PyAny>,
    torque_from: &str,
    elements: Elements,
    ea_n: Option<EaN>,
    degree: Degree,
    units_checked: bool,
) -> PyResult<PyChambersResult> {
    let (ei_n_m2, length_m, ea_n) = (ei_n_m2.0, length_m.0, ea_n.map(|e| e.0));
    // Negative counts become 0, which the report refuses with its own message.
    let elements = usize::try_from(elements.0).unwrap_or(0);
    let degree = usize::try_from(degree.0).unwrap_or(0);
    let c = floats(chamber, "chamber")?;
    let p = floats(pressure_kpa, "pressure_kpa")?;
    let a = floats(angle_deg, "angle_deg")?;
    let tests = bending_tests(&c, &p, &a).map_err(py_err)?;
    let torque_from =
        TorqueFrom::parse(torque_from, elements, ea_n, Names::Keys).map_err(py_err)?;
    let req = ChambersRequest {
        ei_n_m2,
        length_m,
        tests,
        torque_from,
        source: None,
        degree,
        units_checked,
        names: Names::Keys,
    };
    let out = ancf_report::identify::identify_chambers(&req).map_err(py_err)?;
    Ok(PyChambersResult { out, req })
}
