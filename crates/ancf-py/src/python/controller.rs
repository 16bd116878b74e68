//! `ancf.Controller`: live targets with model-based feedback (`ancf_report::feedback`, the
//! controller of `ancf follow`), for a Python loop between a planner, a mocap system and an
//! `ancf.Rig`.

use std::sync::{Arc, Mutex};

use numpy::PyArray1;
use pyo3::prelude::*;

use ancf_core::Target;
use ancf_report::feedback::{Controller, Correction, DEFAULT_GAIN};
use ancf_report::inverse::target_for;
use ancf_report::{Error, Model, PointStatus};

use super::results::state;
use super::robot::PyRobot;
use super::{points, py_err, value_err, Gain, PayloadKg, TargetAngleRad};

/// The controller and what its last target did.
struct State {
    controller: Controller,
    status: String,
    last: &'static str,
}

/// Follows targets as they come, warm from the last (the tracker of `Robot.track`, so
/// without feedback the pressures are its own), and corrects the command from measured tip
/// positions: each `measured(tip_m)` steps an integral target offset by `gain` × the error
/// and solves again from the current equilibrium (a damped step through the actuation
/// Jacobian), holding the command where the limits would be passed (anti-windup). The
/// gain's stability margin and latency assumptions are in the README ("Live control").
///
/// ``ancf.Controller(robot=None, gain=0.5)``; ``gain=None`` is feedforward only. It does
/// not pickle (TypeError): its offset and last equilibrium are live state of one loop.
#[pyclass(name = "Controller", module = "ancf", frozen)]
pub struct PyController {
    model: Arc<Model>,
    state: Mutex<State>,
}

impl PyController {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

fn label(c: Correction) -> &'static str {
    match c {
        Correction::Applied => "applied",
        Correction::Held => "held",
        Correction::Idle => "idle",
    }
}

fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 2]> {
    let p = points(obj, name);
    match p {
        Ok(v) if v.len() == 1 => Ok(v[0]),
        _ => {
            let v = super::floats(obj, name)?;
            match v[..] {
                [x, y] => Ok([x, y]),
                _ => Err(value_err(format!(
                    "{name}: {} values; give a tip position [x, y] in m",
                    v.len()
                ))),
            }
        }
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (robot=None, gain=Some(Gain(DEFAULT_GAIN))))]
    fn new(robot: Option<&PyRobot>, gain: Option<Gain>) -> PyResult<Self> {
        let gain = gain.map(|g| g.0);
        let model = match robot {
            Some(r) => Arc::clone(&r.model),
            None => Model::new(ancf_core::Robot::paper()).map_err(py_err)?,
        };
        let controller = Controller::new(Arc::clone(&model), gain).map_err(py_err)?;
        Ok(PyController {
            model,
            state: Mutex::new(State {
                controller,
                status: String::new(),
                last: "idle",
            }),
        })
    }

    /// A new target, m (and a tip angle, rad, for three sections): solves it with the
    /// current offset and returns the pressures to command, kPa (S,). An unreachable target
    /// holds the last pressures (`status` says so); with none to hold it raises
    /// UnreachableError.
    #[pyo3(signature = (target_m, payload_kg=PayloadKg(0.0), *, target_angle_rad=None))]
    fn target<'py>(
        &self,
        py: Python<'py>,
        target_m: &Bound<'py, PyAny>,
        payload_kg: PayloadKg,
        target_angle_rad: Option<TargetAngleRad>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (payload_kg, target_angle_rad) = (payload_kg.0, target_angle_rad.map(|a| a.0));
        let [x, y] = point(target_m, "target_m")?;
        ancf_report::input::check_payload(payload_kg, ancf_report::Names::Keys).map_err(py_err)?;
        let t: Target<f64> =
            target_for(self.model.sections(), x, y, target_angle_rad).map_err(py_err)?;
        let out = py.detach(|| {
            let mut st = self.lock();
            let step = st.controller.target(&t, payload_kg);
            st.status = match &step.status {
                PointStatus::Unreachable(_) => {
                    format!("{}; holding the last pressures", step.status.label())
                }
                s => s.label(),
            };
            st.last = "idle";
            match st.controller.command_kpa() {
                Some(p) => Ok(p.to_vec()),
                None => Err(Error::new(
                    ancf_report::ErrorKind::Unreachable,
                    format!("{} (and no earlier pressures to hold)", st.status),
                )),
            }
        });
        Ok(PyArray1::from_vec(py, out.map_err(py_err)?))
    }

    /// A measured tip position, m: one feedback step towards the current target; returns
    /// the pressures to command now, kPa (S,), or None before the first reachable target.
    fn measured<'py>(
        &self,
        py: Python<'py>,
        tip_m: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let tip = point(tip_m, "tip_m")?;
        let out = py.detach(|| {
            let mut st = self.lock();
            let c = st.controller.measured(tip)?;
            st.last = label(c);
            Ok::<_, Error>(st.controller.command_kpa().map(<[f64]>::to_vec))
        });
        Ok(out.map_err(py_err)?.map(|v| PyArray1::from_vec(py, v)))
    }

    /// The pressures to command now, kPa (S,), or None.
    #[getter]
    fn pressures_kpa<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let p = self.lock().controller.command_kpa().map(<[f64]>::to_vec);
        p.map(|v| PyArray1::from_vec(py, v))
    }

    /// The integral offset added to the targets, m (2,).
    #[getter]
    fn offset_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.lock().controller.offset_m().to_vec())
    }

    /// The last target's status: `ok`, `branch-jump` or `unreachable: …; holding the last
    /// pressures` (empty before the first).
    #[getter]
    fn status(&self) -> String {
        self.lock().status.clone()
    }

    /// What the last measurement did: `applied`, `held` (anti-windup at a limit) or `idle`.
    #[getter]
    fn last_correction(&self) -> &'static str {
        self.lock().last
    }

    /// Corrections applied so far.
    #[getter]
    fn corrections(&self) -> usize {
        self.lock().controller.corrections().0
    }

    /// Corrections held back at the limits so far.
    #[getter]
    fn corrections_held(&self) -> usize {
        self.lock().controller.corrections().1
    }

    /// The feedback gain (None: feedforward only).
    #[getter]
    fn gain(&self) -> Option<f64> {
        self.lock().controller.gain()
    }

    /// The robot controlled.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            model: Arc::clone(&self.model),
        }
    }

    /// Refused: a controller is live state (see the class).
    fn __reduce__(&self) -> PyResult<()> {
        Err(state::unpicklable(
            "Controller",
            "it is live state of one control loop (its offset and last equilibrium); make a \
             new ancf.Controller(robot, gain)",
        ))
    }

    fn __repr__(&self) -> String {
        let st = self.lock();
        let (a, h) = st.controller.corrections();
        format!(
            "<ancf.Controller: gain {:?}, {a} corrections, {h} held>",
            st.controller.gain()
        )
    }
}
