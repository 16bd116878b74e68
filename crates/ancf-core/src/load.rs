//! What acts on the robot besides its own weight: section torques and a payload at the tip.

use nalgebra::{RealField, Vector2};

use crate::error::SolveError;
use crate::robot::MAX_SECTIONS;

/// Section torques and tip loads for one solve.
///
/// Build it from torques with [`Load::from_torques`] or from signed pressures with
/// [`crate::Robot::load_from_pressures_pa`]; add a payload with [`Load::with_payload_kg`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load<T> {
    torques_n_m: [T; MAX_SECTIONS],
    count: usize,
    /// Mass hanging at the tip, kg (its weight `m g` acts along −y).
    pub payload_kg: T,
    /// Any further force on the tip, N.
    pub tip_force_n: Vector2<T>,
}

impl<T: RealField + Copy> Load<T> {
    /// Torques `M_i` per section, N·m (positive bends counter-clockwise), no payload.
    pub fn from_torques(torques_n_m: &[T]) -> Result<Self, SolveError> {
        if torques_n_m.len() > MAX_SECTIONS {
            return Err(SolveError::WrongTorqueCount {
                given: torques_n_m.len(),
                sections: MAX_SECTIONS,
            });
        }
        let mut t = [T::zero(); MAX_SECTIONS];
        t[..torques_n_m.len()].copy_from_slice(torques_n_m);
        Ok(Load {
            torques_n_m: t,
            count: torques_n_m.len(),
            payload_kg: T::zero(),
            tip_force_n: Vector2::zeros(),
        })
    }

    /// The same load with a payload mass, kg.
    pub fn with_payload_kg(mut self, payload_kg: T) -> Self {
        self.payload_kg = payload_kg;
        self
    }

    /// The same load with an extra tip force, N.
    pub fn with_tip_force_n(mut self, fx: T, fy: T) -> Self {
        self.tip_force_n = Vector2::new(fx, fy);
        self
    }

    /// The section torques, N·m.
    pub fn torques_n_m(&self) -> &[T] {
        &self.torques_n_m[..self.count]
    }

    pub(crate) fn validate(&self, sections: usize) -> Result<(), SolveError> {
        if self.count != sections {
            return Err(SolveError::WrongTorqueCount {
                given: self.count,
                sections,
            });
        }
        if !self.torques_n_m().iter().all(|m| m.is_finite()) {
            return Err(SolveError::InvalidLoad {
                field: "torques_n_m",
                reason: "must be finite",
            });
        }
        if !(self.payload_kg.is_finite() && self.payload_kg >= T::zero()) {
            return Err(SolveError::InvalidLoad {
                field: "payload_kg",
                reason: "must be finite and not negative",
            });
        }
        if !(self.tip_force_n.x.is_finite() && self.tip_force_n.y.is_finite()) {
            return Err(SolveError::InvalidLoad {
                field: "tip_force_n",
                reason: "must be finite",
            });
        }
        Ok(())
    }
}
