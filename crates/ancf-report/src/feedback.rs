//! Live targets with model-based feedback: the controller of `ancf follow` and of Python's
//! `ancf.Controller`.
//!
//! **Feedforward.** Each new target is solved by the report layer's [`Tracker`] (the core's
//! continuity policy, warm from the previous solution), the same code as `ancf track`, so
//! without feedback the pressures are `track`'s bit for bit.
//!
//! **Feedback.** The controller keeps an *offset* `o` in target space and commands the
//! inverse of `target + o`. At each measured tip `y` it takes the error `e = target − y` and
//! steps `o ← o + g·e`: integral action whose increment is fed to the inverse, warm from the
//! current equilibrium, so the pressure change is, to first order, the damped step
//! `Δp = g·J⁻¹·e` through the actuation Jacobian `J` there (the inverse's Newton iteration
//! also takes the rest of the nonlinearity). The offset carries over from target to target,
//! so a steady model error is learnt once, not per target.
//!
//! **Anti-windup.** If `target + o + g·e` needs a pressure above a limit (or leaves the
//! branch), the step is not taken: the offset and the command stay. If a new target with
//! the offset is out of reach, the offset is dropped and the target is solved alone; if
//! that is out of reach too, the last pressures are held (the arm stays where it is, so the
//! next target continues from there).
//!
//! **Gain and stability.** Let `m` be how much more the real arm moves than the model says
//! (the eigenvalues of `J_real·J_model⁻¹`; 1 for a perfect model). With a correction at
//! every measurement and the measurement taken one interval `Δt` after it, the error obeys
//! `e ← (1 − g·m)·e` when the regulators are instant, stable for `0 < g·m < 2`; through a
//! first-order regulator lag `a = e^(−Δt/τ)` the characteristic polynomial is
//! `z² − (1 + a − g·m(1 − a))z + a`, stable for `g·m < 2(1 + a)/(1 − a)` (the lag *widens*
//! the margin: each step sees only part of the last); a measurement one interval late
//! (latency Δt) gives `z² − z + g·m`, stable for `g·m < 1`. The default `g = 0.5` therefore
//! tolerates a real arm up to 4× as responsive as its model with fresh measurements, 2× with
//! one interval of latency, and converges fastest (deadbeat) for `m = 2`. The assumed
//! latency: a measurement is of the arm under the command sent before it, and the host
//! applies the correction within microseconds (`solve_us`), far inside the mocap interval.

use std::sync::Arc;

use ancf_core::{Load, Target, MAX_SECTIONS};

use crate::error::{Error, Result};
use crate::model::{InvSol, Model};
use crate::tracker::{TrackStep, Tracker};

/// The default feedback gain (module docs).
pub const DEFAULT_GAIN: f64 = 0.5;

/// What a measurement did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Correction {
    /// The command was corrected.
    Applied,
    /// The correction would need a pressure above a limit or leave the branch: the command
    /// and the integral stayed (anti-windup).
    Held,
    /// No reachable target to correct towards (none yet, or the last was unreachable), or
    /// feedback is off.
    Idle,
}

/// The current target.
#[derive(Clone, Copy, Debug)]
struct Current {
    target: Target<f64>,
    payload_kg: f64,
    reachable: bool,
}

/// Feedforward with optional feedback on one model (module docs).
#[derive(Debug)]
pub struct Controller {
    tracker: Tracker,
    gain: Option<f64>,
    offset_m: [f64; 2],
    current: Option<Current>,
    command_kpa: Option<[f64; MAX_SECTIONS]>,
    corrections: usize,
    held: usize,
}

fn shifted(t: &Target<f64>, o: [f64; 2]) -> Target<f64> {
    match *t {
        Target::Position { x_m, y_m } => Target::position(x_m + o[0], y_m + o[1]),
        Target::Pose {
            x_m,
            y_m,
            angle_rad,
        } => Target::Pose {
            x_m: x_m + o[0],
            y_m: y_m + o[1],
            angle_rad,
        },
    }
}

fn position(t: &Target<f64>) -> [f64; 2] {
    match *t {
        Target::Position { x_m, y_m } | Target::Pose { x_m, y_m, .. } => [x_m, y_m],
    }
}

impl Controller {
    /// A controller; `gain` `None` is feedforward only, else a gain in (0, 2).
    pub fn new(model: Arc<Model>, gain: Option<f64>) -> Result<Self> {
        if let Some(g) = gain {
            if !(g.is_finite() && g > 0.0 && g < 2.0) {
                return Err(Error::invalid(format!(
                    "feedback gain {g}: give a gain between 0 and 2 (stable only below 2 for a perfect model; 0.5 is the default)"
                )));
            }
        }
        Ok(Controller {
            tracker: Tracker::new(model)?,
            gain,
            offset_m: [0.0; 2],
            current: None,
            command_kpa: None,
            corrections: 0,
            held: 0,
        })
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        self.tracker.model()
    }

    /// The feedback gain (`None`: feedforward only).
    pub fn gain(&self) -> Option<f64> {
        self.gain
    }

    /// The integral offset added to the targets, m.
    pub fn offset_m(&self) -> [f64; 2] {
        self.offset_m
    }

    /// The pressures to command now, kPa (`None` before the first reachable target).
    pub fn command_kpa(&self) -> Option<&[f64]> {
        let s = self.model().sections();
        self.command_kpa.as_ref().map(|p| &p[..s])
    }

    /// Corrections applied and held back so far.
    pub fn corrections(&self) -> (usize, usize) {
        (self.corrections, self.held)
    }

    /// The tracker (its atlas builds).
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    fn commit(&mut self, sol: &InvSol) {
        let mut p = [0.0; MAX_SECTIONS];
        for (o, pa) in p.iter_mut().zip(sol.pressures_pa()) {
            *o = pa / 1e3;
        }
        self.command_kpa = Some(p);
    }

    /// A new target: solved with the current offset (module docs); an unreachable target
    /// holds the last command. The step's solution is the one commanded.
    pub fn target(&mut self, target: &Target<f64>, payload_kg: f64) -> TrackStep {
        let before = self.tracker.previous().copied();
        let mut step = self
            .tracker
            .step(&shifted(target, self.offset_m), payload_kg);
        if step.solution.is_none() && self.offset_m != [0.0; 2] {
            // Anti-windup: the offset asks too much here; the feedforward alone may not.
            if let Some(p) = before {
                self.tracker.continue_from(p);
            }
            self.offset_m = [0.0; 2];
            let again = self.tracker.step(target, payload_kg);
            step = TrackStep {
                solve_time: step.solve_time + again.solve_time,
                atlas_time: step.atlas_time + again.atlas_time,
                ..again
            };
        }
        match &step.solution {
            Some(sol) => self.commit(&sol.clone()),
            None => {
                // The arm holds the last pressures, so the next target continues from there.
                if let Some(p) = before {
                    self.tracker.continue_from(p);
                }
            }
        }
        self.current = Some(Current {
            target: *target,
            payload_kg,
            reachable: step.solution.is_some(),
        });
        step
    }

    /// A measured tip position, m: one integral step towards the current target.
    pub fn measured(&mut self, tip_m: [f64; 2]) -> Result<Correction> {
        if !(tip_m[0].is_finite() && tip_m[1].is_finite()) {
            return Err(Error::invalid(format!(
                "measured tip ({}, {}) m is not finite",
                tip_m[0], tip_m[1]
            )));
        }
        let (Some(g), Some(cur)) = (self.gain, self.current) else {
            return Ok(Correction::Idle);
        };
        let Some(prev) = self.tracker.previous().copied() else {
            return Ok(Correction::Idle);
        };
        if !cur.reachable {
            return Ok(Correction::Idle);
        }
        let goal = position(&cur.target);
        let offset = [
            self.offset_m[0] + g * (goal[0] - tip_m[0]),
            self.offset_m[1] + g * (goal[1] - tip_m[1]),
        ];
        let s = self.model().sections();
        let load = Load::from_torques(&[0.0; MAX_SECTIONS][..s])
            .map_err(|e| Error::invalid(e.to_string()))?
            .with_payload_kg(cur.payload_kg);
        let solver = self.model().solver();
        match solver.inverse_from(&prev.solution, &shifted(&cur.target, offset), &load) {
            Ok(sol) => {
                self.commit(&sol);
                self.tracker.continue_from(sol);
                self.offset_m = offset;
                self.corrections += 1;
                Ok(Correction::Applied)
            }
            Err(_) => {
                self.held += 1;
                Ok(Correction::Held)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::Robot;

    #[test]
    fn feedback_removes_a_constant_measurement_bias() {
        // The "real" arm is the model shifted by 2 mm: the offset must learn -2 mm.
        let model = Model::new(Robot::paper()).unwrap();
        let mut c = Controller::new(model.clone(), Some(0.5)).unwrap();
        let t = Target::position(0.08, -0.27);
        c.target(&t, 0.0);
        for _ in 0..40 {
            let p = c.command_kpa().unwrap().to_vec();
            let f = model
                .forward(&crate::forward::ForwardRequest::new(
                    crate::forward::Actuation::PressuresKpa(&p),
                    crate::input::Names::Keys,
                ))
                .unwrap();
            let tip = f.solution.tip();
            assert_eq!(
                c.measured([tip.x_m + 0.002, tip.y_m]).unwrap(),
                Correction::Applied
            );
        }
        let o = c.offset_m();
        assert!((o[0] + 0.002).abs() < 1e-9 && o[1].abs() < 1e-9, "{o:?}");
        assert!(Controller::new(model, Some(2.5)).is_err());
    }

    #[test]
    fn a_correction_past_the_limits_is_held() {
        let model = Model::new(Robot::paper()).unwrap();
        let mut c = Controller::new(model, Some(1.0)).unwrap();
        c.target(&Target::position(0.08, -0.27), 0.0);
        let before = c.command_kpa().unwrap().to_vec();
        // A measurement 1 m off would need an offset far out of reach.
        assert_eq!(c.measured([1.08, -0.27]).unwrap(), Correction::Held);
        assert_eq!(c.command_kpa().unwrap(), &before[..]);
        assert_eq!(c.offset_m(), [0.0, 0.0]);
        assert!(c.measured([f64::NAN, 0.0]).is_err());
    }
}
