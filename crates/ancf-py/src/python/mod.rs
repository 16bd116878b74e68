//! The PyO3 bindings: argument and array conversion, exceptions and classes, by class:
//! [`robot`] (`Robot`), [`results`] (`ForwardResult`, `InverseResult`,
//! `ActuationJacobian`), [`track`] (`TrackResult`, `Tracker`), [`workspace`]
//! (`WorkspaceResult`), [`identify`] (`identify_flexural`, `identify_chambers` and their
//! results). The work is the `ancf-report` crate, the CLI's own; every solve (and the
//! workspace sampling) runs with the GIL released. `to_dict()` of a result is its report,
//! through [`to_py`].

use numpy::prelude::*;
use numpy::{AllowTypeChange, PyArray, PyArray1, PyArrayLike1, PyArrayLike2};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use ancf_report::forward::Actuation;
use ancf_report::model::{Sol, N};
use ancf_report::{Error, ErrorKind};

mod calibrate;
mod controller;
mod identify;
mod results;
mod rig;
mod robot;
mod spatial;
mod spatial_replay;
mod track;
mod workspace;

create_exception!(
    ancf,
    AncfError,
    PyRuntimeError,
    "Base class of the errors of ancf's solvers (a RuntimeError). Bad input raises ValueError."
);
create_exception!(
    ancf,
    ConvergenceError,
    AncfError,
    "The solver found no equilibrium: Newton's method did not converge, the tangent became \
     singular, or the load path met a limit point. The message is the Rust solver's."
);
create_exception!(
    ancf,
    UnreachableError,
    AncfError,
    "No solution within the pressure limits puts the tip at the target (for this payload and \
     base angle), or, from a start, the solution branch ends before the target (a fold)."
);

/// The exception of an error's kind.
fn py_err(e: Error) -> PyErr {
    match e.kind {
        ErrorKind::NoEquilibrium => ConvergenceError::new_err(e.message),
        ErrorKind::Unreachable => UnreachableError::new_err(e.message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(e.message),
        ErrorKind::Io => PyOSError::new_err(e.message),
        _ => PyValueError::new_err(e.message),
    }
}

fn value_err(message: String) -> PyErr {
    PyValueError::new_err(message)
}

// ---------------------------------------------------------------------------------------
// Arguments

/// The unit an argument's name ends in, for messages (`payload_kg` → "kg").
fn unit_of(name: &str) -> &'static str {
    [
        ("_kpa", "kPa"),
        ("_n_m", "N·m"),
        ("_kg", "kg"),
        ("_mm", "mm"),
        ("_rad", "rad"),
        ("_deg", "degrees"),
        ("_m", "m"),
        ("_s", "s"),
    ]
    .iter()
    // `kpa` itself (Rig.set_pressures) names its unit as `payload_kpa` does.
    .find(|(suffix, _)| name.ends_with(suffix) || name == &suffix[1..])
    .map_or("", |(_, unit)| unit)
}

/// A value for a message: its type and its repr, shortened.
fn describe(ob: &Bound<'_, PyAny>) -> String {
    let ty = ob
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into());
    let repr = ob
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    let repr = if repr.chars().count() > 40 {
        format!("{}…", repr.chars().take(32).collect::<String>())
    } else {
        repr
    };
    format!("{ty} {repr}")
}

/// The ValueError of an argument of the wrong type.
fn wrong_type(ob: &Bound<'_, PyAny>, key: &str, what: &str) -> PyErr {
    value_err(format!("{key} must be {what}, not {}", describe(ob)))
}

/// Numeric arguments whose wrong type (`payload_kg="0.1"`) is a ValueError naming the
/// argument and its unit, as documented: pyo3's own conversion raises TypeError.
macro_rules! number_args {
    ($($(#[$doc:meta])* $name:ident($ty:ty): $key:literal, $what:literal;)*) => {$(
        $(#[$doc])*
        #[derive(Clone, Copy, Debug)]
        pub(super) struct $name(pub(super) $ty);

        impl<'a, 'py> FromPyObject<'a, 'py> for $name {
            type Error = PyErr;

            fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                let ob = ob.to_owned();
                if ob.cast::<PyString>().is_ok() {
                    return Err(wrong_type(&ob, $key, $what));
                }
                ob.extract::<$ty>()
                    .map($name)
                    .map_err(|_| wrong_type(&ob, $key, $what))
            }
        }
    )*};
}

number_args! {
    /// `payload_kg`: one mass, kg.
    PayloadKg(f64): "payload_kg", "a number (a mass in kg)";
    /// `base_angle_deg`, degrees.
    BaseAngleDeg(f64): "base_angle_deg", "a number (an angle in degrees)";
    /// `target_angle_rad`, rad.
    TargetAngleRad(f64): "target_angle_rad", "a number (an angle in rad)";
    /// `cell_mm`, mm.
    CellMm(f64): "cell_mm", "a number (a cell size in mm)";
    /// `samples`, a count.
    Samples(i64): "samples", "a whole number (of samples)";
    /// `seed`.
    Seed(i128): "seed", "a whole number";
    /// `threads`, a count.
    Threads(i64): "threads", "a whole number (of threads)";
}

number_args! {
    /// `length_m`, m (identify).
    LengthM(f64): "length_m", "a number (a length in m)";
    /// `linear_density_kg_m`, kg/m (identify).
    LinearDensityKgM(f64): "linear_density_kg_m", "a number (a mass per length in kg/m)";
    /// `ea_n`, N (identify).
    EaN(f64): "ea_n", "a number (an axial rigidity in N)";
    /// `ei_n_m2`, N·m² (identify).
    EiNM2(f64): "ei_n_m2", "a number (a flexural rigidity in N·m²)";
    /// `gravity_m_s2`, m/s² (identify).
    GravityMS2(f64): "gravity_m_s2", "a number (an acceleration in m/s²)";
    /// `max_pressure_kpa`, kPa (identify).
    MaxPressureKpa(f64): "max_pressure_kpa", "a number (a pressure in kPa)";
    /// `elements`, a count (identify).
    Elements(i64): "elements", "a whole number (of elements)";
    /// `degree` of a chamber curve (identify).
    Degree(i64): "degree", "a whole number (a curve degree: 1, 2 or 3)";
    /// `holdout`, a fraction of the rows (calibrate).
    Holdout(f64): "holdout", "a number (a fraction of the rows, 0 to 1, no unit)";
    /// `gain` of the feedback, per step (Controller).
    Gain(f64): "gain", "a number (a feedback gain per step, no unit)";
    /// `baud`, bit/s (Rig).
    Baud(i64): "baud", "a whole number (a rate in bit/s)";
    /// `watchdog_ms`, ms (Rig).
    WatchdogMs(i64): "watchdog_ms", "a whole number (a time in ms)";
    /// `boot_wait_ms`, ms (Rig).
    BootWaitMs(i64): "boot_wait_ms", "a whole number (a time in ms)";
    /// `reply_timeout_ms`, ms (Rig).
    ReplyTimeoutMs(i64): "reply_timeout_ms", "a whole number (a time in ms)";
}

/// A 1-D float64 sequence: a list or tuple of numbers, or any array-like numpy converts.
fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    // Fast paths first: lists and tuples of numbers, float64 arrays.
    if let Ok(list) = obj.cast::<PyList>() {
        if let Ok(v) = list
            .iter()
            .map(|x| x.extract::<f64>())
            .collect::<PyResult<Vec<f64>>>()
        {
            return Ok(v);
        }
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        if let Ok(v) = tuple
            .iter()
            .map(|x| x.extract::<f64>())
            .collect::<PyResult<Vec<f64>>>()
        {
            return Ok(v);
        }
    } else if let Ok(array) = obj.cast::<PyArray1<f64>>() {
        if let Ok(v) = array.to_vec() {
            return Ok(v);
        }
    }
    let unit = match unit_of(name) {
        "" => String::new(),
        u => format!(" ({u})"),
    };
    // numpy would read a string as a number: refuse it as any other non-number.
    if obj.cast::<PyString>().is_ok() {
        return Err(value_err(format!(
            "{name} must be a 1-D sequence of numbers{unit}, not {}",
            describe(obj)
        )));
    }
    match obj.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() {
        Ok(a) => Ok(a.as_array().to_vec()),
        Err(e) => Err(value_err(format!(
            "{name} must be a 1-D sequence of numbers{unit}: {}",
            e.value(obj.py())
        ))),
    }
}

/// An (m, 2) float64 array of points, m.
fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let shape_err = |detail: String| {
        value_err(format!(
            "{name} must be an (m, 2) array of tip positions, m: {detail}"
        ))
    };
    let a = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| shape_err(e.value(obj.py()).to_string()))?;
    let view = a.as_array();
    if view.ncols() != 2 {
        return Err(shape_err(format!("got shape {:?}", view.shape())));
    }
    Ok(view.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// A payload: one number for all points, or one per point.
enum PayloadArg {
    All(f64),
    PerPoint(Vec<f64>),
}

impl<'a, 'py> FromPyObject<'a, 'py> for PayloadArg {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let ob = ob.to_owned();
        if ob.cast::<PyString>().is_ok() {
            return Err(wrong_type(
                &ob,
                "payload_kg",
                "a number or a 1-D sequence of numbers (masses in kg)",
            ));
        }
        if let Ok(v) = ob.extract::<f64>() {
            return Ok(PayloadArg::All(v));
        }
        Ok(PayloadArg::PerPoint(floats(&ob, "payload_kg")?))
    }
}

/// The actuation of `pressures_kpa` or `torques_n_m` (exactly one), one value per section.
fn actuation<'a>(
    pressures_kpa: &'a Option<Vec<f64>>,
    torques_n_m: &'a Option<Vec<f64>>,
    sections: usize,
) -> PyResult<Actuation<'a>> {
    let (what, values, a) = match (pressures_kpa, torques_n_m) {
        (Some(p), None) => ("pressures_kpa", p, Actuation::PressuresKpa(p)),
        (None, Some(m)) => ("torques_n_m", m, Actuation::TorquesNm(m)),
        _ => {
            return Err(value_err(
                "give exactly one of pressures_kpa and torques_n_m".into(),
            ))
        }
    };
    if values.len() != sections {
        return Err(value_err(format!(
            "{what}: {} given for a robot with {}",
            ancf_report::csv::count(values.len(), "value"),
            ancf_report::csv::count(sections, "section")
        )));
    }
    Ok(a)
}

fn opt_floats(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vec<f64>>> {
    match obj {
        Some(o) if !o.is_none() => floats(o, name).map(Some),
        _ => Ok(None),
    }
}

/// A number (one value) or a 1-D sequence of numbers: the values, and whether it was one
/// number.
fn number_or_floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    let scalar = obj.cast::<PyFloat>().is_ok()
        || obj.cast::<PyInt>().is_ok()
        || obj
            .getattr("ndim")
            .ok()
            .and_then(|n| n.extract::<usize>().ok())
            == Some(0);
    if scalar {
        let v = obj.extract::<f64>().map_err(|e| {
            value_err(format!(
                "{name} must be a number or a 1-D sequence of numbers: {}",
                e.value(obj.py())
            ))
        })?;
        return Ok((vec![v], true));
    }
    Ok((floats(obj, name)?, false))
}

// ---------------------------------------------------------------------------------------
// Arrays and values out

fn array<'py, D: numpy::ndarray::Dimension, I: numpy::ndarray::IntoDimension<Dim = D>>(
    py: Python<'py>,
    dims: I,
    data: &[f64],
) -> Bound<'py, PyArray<f64, D>> {
    // SAFETY: a new array is C-contiguous and not yet shared; it is filled completely
    // (`copy_from_slice` checks the length) before it is returned.
    unsafe {
        let a = PyArray::<f64, D>::new(py, dims, false);
        a.as_slice_mut()
            .expect("a new array is contiguous")
            .copy_from_slice(data);
        a
    }
}

fn cached<'py, T>(
    py: Python<'py>,
    cell: &PyOnceLock<Py<T>>,
    make: impl FnOnce() -> Bound<'py, T>,
) -> Bound<'py, T> {
    cell.get_or_init(py, || make().unbind()).bind(py).clone()
}

/// The nodes as `to_dict()` gives them (the base node exact), flattened row by row.
fn nodes_flat(model: &ancf_report::Model, sol: &Sol) -> Vec<f64> {
    ancf_report::forward::report_nodes(model, sol)
        .into_iter()
        .flatten()
        .collect()
}

/// A JSON-like Python value (dict, list, number, str, bool, None) as a serde value.
fn to_value(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.cast::<PyInt>().is_ok() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(i.into());
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(u.into());
        }
        return Err(value_err(format!("{at}: integer out of range")));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let v = f.value();
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| value_err(format!("{at}: {v} is not a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_err(format!("{at}: keys must be strings, got {k:?}")))?;
            let inner = to_value(&v, &format!("{at}.{key}"))?;
            map.insert(key, inner);
        }
        return Ok(Value::Object(map));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(to_value(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars, and anything else that knows its plain form.
    if obj.hasattr("tolist")? {
        return to_value(&obj.call_method0("tolist")?, at);
    }
    // Other mappings (e.g. types.MappingProxyType) and floats (e.g. fractions).
    if let Ok(d) = obj.call_method0("items").and_then(|items| {
        let d = PyDict::new(obj.py());
        for kv in items.try_iter()? {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = kv?.extract()?;
            d.set_item(k, v)?;
        }
        Ok(d)
    }) {
        return to_value(d.as_any(), at);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return to_value(PyFloat::new(obj.py(), v).as_any(), at);
    }
    Err(value_err(format!(
        "{at}: unsupported value {} of type {}",
        obj.repr()?,
        obj.get_type().name()?
    )))
}

/// A report as plain Python objects: the one converter of every `to_dict()`. Through a
/// `serde_json::Value`, so keys come sorted, JSON integers become ints and floats floats
/// (NaN, which JSON has not, becomes None).
fn to_py<'py>(py: Python<'py>, report: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(report).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    from_value(py, &value)
}

/// A serde value as plain Python objects.
fn from_value<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| from_value(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, from_value(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// `import ancf`: the native part (`ancf._ancf`); `ancf/__init__.py` re-exports it.
#[pymodule]
fn _ancf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("NODE_CAPACITY", N)?;
    m.add("AncfError", py.get_type::<AncfError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<results::PyForwardResult>()?;
    m.add_class::<spatial::PySpatialRobot>()?;
    m.add_class::<spatial::PySpatialForwardResult>()?;
    m.add_class::<spatial::PySpatialInverseResult>()?;
    m.add_class::<spatial::PySpatialTrackResult>()?;
    m.add_class::<spatial_replay::PySpatialReplayResult>()?;
    m.add_class::<results::PyInverseResult>()?;
    m.add_class::<track::PyTrackResult>()?;
    m.add_class::<results::PyJacobian>()?;
    m.add_class::<track::PyTracker>()?;
    m.add_class::<workspace::PyWorkspaceResult>()?;
    m.add_class::<identify::PyFlexuralResult>()?;
    m.add_class::<identify::PyChambersResult>()?;
    m.add_function(wrap_pyfunction!(identify::identify_flexural, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify_chambers, m)?)?;
    m.add_class::<calibrate::PyCalibrationResult>()?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    rig::register(m)?;
    m.add_class::<controller::PyController>()?;
    Ok(())
}
