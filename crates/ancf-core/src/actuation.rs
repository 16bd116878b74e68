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
        if p < T::zero() && self.chambers < 2 {
            return Err(ActuationError::NoChamber { section: index });
        }
        Ok(self.torque_of_signed_pressure(p))
    }

    /// The chamber fed by a signed pressure (0 for `P̄ ≥ 0`, 1 below) and its `p = |P̄|`.
    fn chamber_of(&self, p: T) -> (usize, T) {
        if p >= T::zero() {
            (0, p)
        } else {
            (1, -p)
        }
    }

    /// `M(P̄)`, N·m, unchecked: `1000·p·(S + Q·p + C·p²)` with `p` in kPa, i.e.
    /// `S·P + Q·P²/1000 + C·P³/10⁶` in Pa (exactly `S·P` for a linear chamber).
    pub(crate) fn torque_of_signed_pressure(&self, p: T) -> T {
        let (j, pa) = self.chamber_of(p);
        let s = self.chamber_coefficients_m3[j];
        let (q, cu) = (
            self.chamber_quadratic_m3_per_kpa[j],
            self.chamber_cubic_m3_per_kpa2[j],
        );
        if q == T::zero() && cu == T::zero() {
            return s * pa;
        }
        let k = pa / c(1000.0);
        pa * (s + q * k + cu * k * k)
    }

    /// `dM/dP̄`, N·m/Pa (for `P̄ = 0` the slope of chamber 1).
    pub fn torque_slope_n_m_per_pa(&self, p: T) -> T {
        let (j, pa) = self.chamber_of(p);
        let k = pa / c(1000.0);
        let d = self.chamber_coefficients_m3[j]
            + c::<T>(2.0) * self.chamber_quadratic_m3_per_kpa[j] * k
            + c::<T>(3.0) * self.chamber_cubic_m3_per_kpa2[j] * k * k;
        if j == 0 {
            d
        } else {
            -d
        }
    }

    /// `dM/dP̄`, N·m/Pa, at the signed pressure that gives torque `m` (chamber 1 for
    /// `m ≥ 0`; beyond the limit, the slope at the limit): the factor from a Jacobian per N·m
    /// to one per Pa.
    pub fn torque_slope_at_torque_n_m_per_pa(&self, m: T) -> T {
        if m < T::zero() && self.chambers < 2 {
            return self.torque_slope_n_m_per_pa(T::zero());
        }
        let p = match self.signed_pressure_from_torque_pa(0, m) {
            Ok(p) => p,
            Err(_) if m < T::zero() => -self.max_pressure_pa,
            Err(_) => self.max_pressure_pa,
        };
        self.torque_slope_n_m_per_pa(p)
    }

    /// The signed pressure of torque `m`, Pa, unchecked: beyond the limit (torques given
    /// directly) the curve is continued along its slope at the limit.
    pub(crate) fn signed_pressure_of_torque(&self, m: T) -> T {
        let j = if m >= T::zero() || self.chambers < 2 {
            0
        } else {
            1
        };
        let sign = if j == 0 { T::one() } else { -T::one() };
        let s = self.chamber_coefficients_m3[j];
        if !self.has_chamber_curve() {
            return sign * (m / s);
        }
        let limit = self.max_pressure_pa;
        let top = sign * self.torque_of_signed_pressure(sign * limit);
        let a = m.abs();
        if a > top {
            let slope = sign * self.torque_slope_n_m_per_pa(sign * limit);
            return sign * (limit + (a - top) / slope);
        }
        sign * self.chamber_pressure_pa(j, a, limit)
    }

    /// The rigidity added by the pressure of torque `m`, `k·|P|` (N·m², `P` in kPa), and its
    /// derivative with respect to `m` (N·m; one-sided, the `m ≥ 0` side, at `m = 0`).
    pub(crate) fn stiffening_of_torque(&self, m: T) -> (T, T) {
        let k = self.ei_per_kpa_n_m2;
        if k == T::zero() {
            return (T::zero(), T::zero());
        }
        let p = self.signed_pressure_of_torque(m);
        let kpa = c::<T>(1000.0);
        let dp_dm = T::one() / self.torque_slope_n_m_per_pa(p);
        let sign = if p >= T::zero() { T::one() } else { -T::one() };
        (k * p.abs() / kpa, k * sign * dp_dm / kpa)
    }

    /// The pressure `p ∈ [0, hi]`, Pa, at which chamber `j` gives `|M| = target`: a Newton
    /// iteration kept inside a shrinking bracket (bisection when a step leaves it). The
    /// curve is monotone in magnitude (checked when the robot is built), so the root is
    /// unique.
    fn chamber_pressure_pa(&self, j: usize, target: T, hi: T) -> T {
        let sign = if j == 0 { T::one() } else { -T::one() };
        let f = |p: T| sign * self.torque_of_signed_pressure(sign * p) - target;
        let (mut lo, mut hi) = (T::zero(), hi);
        let mut p = target / (sign * self.chamber_coefficients_m3[j]);
        if !(p > lo && p < hi) {
            p = (lo + hi) * c(0.5);
        }
        for _ in 0..200 {
            let v = f(p);
            if v == T::zero() {
                return p;
            }
            if v > T::zero() {
                hi = p;
            } else {
                lo = p;
            }
            let d = sign * sign * self.torque_slope_n_m_per_pa(sign * p);
            let newton = p - v / d;
            let next = if d > T::zero() && newton > lo && newton < hi {
                newton
            } else {
                (lo + hi) * c(0.5)
            };
            if (next - p).abs() <= c::<T>(4.0) * T::default_epsilon() * p.abs().max(T::one()) {
                return next;
            }
            p = next;
        }
        p
    }

    /// Signed pressure `P̄` that produces torque `m`, Pa: chamber 1 for `m ≥ 0`, chamber 2
    /// for `m < 0`. Errs when that exceeds the section's limit.
    pub fn signed_pressure_from_torque_pa(&self, index: usize, m: T) -> Result<T, ActuationError> {
        if !m.is_finite() {
            return Err(ActuationError::NotFinite { section: index });
        }
        let s = self.chamber_coefficients();
        if m < T::zero() && s.len() < 2 {
            return Err(ActuationError::NoChamber { section: index });
        }
        let p = if !self.has_chamber_curve() {
            if m >= T::zero() {
                m / s[0]
            } else {
                // m < 0 and S_2 < 0: the pressure m / S_2 is positive; its sign flag is −.
                -(m / s[1])
            }
        } else {
            let j = if m >= T::zero() { 0 } else { 1 };
            let sign = if j == 0 { T::one() } else { -T::one() };
            let limit = self.max_pressure_pa;
            let top = sign * self.torque_of_signed_pressure(sign * limit);
            if m.abs() > top * (T::one() + c(1e-12)) {
                // Beyond the limit: report the pressure the curve's slope there would need.
                let extra = (m.abs() - top) / (sign * self.torque_slope_n_m_per_pa(sign * limit));
                return Err(ActuationError::AboveLimit {
                    section: index,
                    pressure_pa: f64_of(sign * (limit + extra)),
                    limit_pa: f64_of(limit),
                });
            }
            sign * self.chamber_pressure_pa(j, m.abs().min(top), limit)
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
