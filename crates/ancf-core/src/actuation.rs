//! Pneumatic actuation ([signed pressures](crate::model#signed-pressures)): chamber pressures ↔ section torques.
//!
//! One regulator per section feeds one chamber at a time. The **signed pressure** `P̄` of a
//! section is `+P` when chamber 1 (coefficient `S_1 > 0`) is fed and `−P` when chamber 2
//! (`S_2 < 0`) is, so the torque is `M = S_1 P̄` for `P̄ ≥ 0` and `M = −S_2 P̄` for `P̄ < 0`.

use nalgebra::RealField;

use crate::error::ActuationError;
use crate::load::Load;
use crate::robot::{Robot, Section, MAX_SECTIONS};
use crate::scalar::c;

fn f64_of<T: RealField + Copy>(v: T) -> f64 {
    nalgebra::try_convert(v).unwrap_or(f64::NAN)
}

impl<T: RealField + Copy> Section<T> {
    /// Torque of a signed pressure `P̄`, N·m, checked against the limit and the chambers.
    pub fn torque_from_signed_pressure_pa(&self, index: usize, p: T) -> Result<T, ActuationError> {
        if !p.is_finite() {
            return Err(ActuationError::NotFinite { section: index });
        }
        if p.abs() > self.max_pressure_pa {
            return Err(ActuationError::AboveLimit {
                section: index,
                pressure_pa: f64_of(p),
                limit_pa: f64_of(self.max_pressure_pa),
            });
        }
        let s = self.chamber_coefficients();
        if p >= T::zero() {
            Ok(s[0] * p)
        } else if s.len() > 1 {
            Ok(-s[1] * p)
        } else {
            Err(ActuationError::NoChamber { section: index })
        }
    }

    /// Signed pressure `P̄` that produces torque `m`, Pa: chamber 1 for `m ≥ 0`, chamber 2
    /// for `m < 0`. Errs when that exceeds the section's limit.
    pub fn signed_pressure_from_torque_pa(&self, index: usize, m: T) -> Result<T, ActuationError> {
        if !m.is_finite() {
            return Err(ActuationError::NotFinite { section: index });
        }
        let s = self.chamber_coefficients();
        let p = if m >= T::zero() {
            m / s[0]
        } else if s.len() > 1 {
            // m < 0 and S_2 < 0: the pressure m / S_2 is positive; its sign flag is −.
            -(m / s[1])
        } else {
            return Err(ActuationError::NoChamber { section: index });
        };
        // Round-off at exactly the limit must not turn a reachable torque into an error.
        if p.abs() > self.max_pressure_pa * (T::one() + c(1e-12)) {
            return Err(ActuationError::AboveLimit {
                section: index,
                pressure_pa: f64_of(p),
                limit_pa: f64_of(self.max_pressure_pa),
            });
        }
        Ok(p)
    }
}

impl<T: RealField + Copy> Robot<T> {
    /// Section torques of signed pressures (Pa, one per section), as a [`Load`] with no payload.
    ///
    /// ```
    /// use ancf_core::Robot;
    /// let robot = Robot::<f64>::paper();
    /// let load = robot.load_from_pressures_pa(&[100e3, -100e3]).unwrap();
    /// assert!((load.torques_n_m()[0] - 0.123).abs() < 1e-12);
    /// assert!((load.torques_n_m()[1] + 0.151).abs() < 1e-12);
    /// assert!(robot.load_from_pressures_pa(&[250e3, 0.0]).is_err());
    /// ```
    pub fn load_from_pressures_pa(&self, pressures_pa: &[T]) -> Result<Load<T>, ActuationError> {
        let mut m = [T::zero(); MAX_SECTIONS];
        let secs = self.sections();
        if pressures_pa.len() != secs.len() {
            return Err(ActuationError::WrongCount {
                given: pressures_pa.len(),
                sections: secs.len(),
            });
        }
        for (i, (s, p)) in secs.iter().zip(pressures_pa).enumerate() {
            m[i] = s.torque_from_signed_pressure_pa(i, *p)?;
        }
        Load::from_torques(&m[..secs.len()]).map_err(|_| ActuationError::WrongCount {
            given: pressures_pa.len(),
            sections: secs.len(),
        })
    }

    /// Signed pressures (Pa) that produce the given section torques, written into `out`.
    pub fn pressures_from_torques_pa(
        &self,
        torques_n_m: &[T],
        out: &mut [T],
    ) -> Result<(), ActuationError> {
        let secs = self.sections();
        if torques_n_m.len() != secs.len() || out.len() < secs.len() {
            return Err(ActuationError::WrongCount {
                given: torques_n_m.len(),
                sections: secs.len(),
            });
        }
        for (i, (s, m)) in secs.iter().zip(torques_n_m).enumerate() {
            out[i] = s.signed_pressure_from_torque_pa(i, *m)?;
        }
        Ok(())
    }
}
