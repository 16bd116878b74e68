//! The spatial robot description, validated on construction.

use core::fmt;

use nalgebra::{Matrix3, RealField, UnitQuaternion, Vector3};

use crate::scalar::c;

/// Most sections a [`SpatialRobot`] can have (fixed so that the description needs no heap).
pub const MAX_SPATIAL_SECTIONS: usize = 3;
/// Most chambers per spatial section (three- and four-chamber sections).
pub const MAX_SPATIAL_CHAMBERS: usize = 4;
/// Legendre modes per strain component per section (`P₀…P₃`): the formulation study's
/// choice, 3·10⁻⁶ m against the exact rod where 10⁻³ L is 3·10⁻⁴ m.
pub const SPATIAL_MODES: usize = 4;
/// Unknowns per section: `SPATIAL_MODES` coefficients of each of `κ₁, κ₂, τ`.
pub const SPATIAL_DOF_PER_SECTION: usize = 3 * SPATIAL_MODES;
/// Most unknowns of a spatial solve.
pub const MAX_SPATIAL_DOF: usize = MAX_SPATIAL_SECTIONS * SPATIAL_DOF_PER_SECTION;

/// Why a spatial robot, its pressures or a spatial solve was refused. One line each.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SpatialError {
    /// No section, or more than [`MAX_SPATIAL_SECTIONS`].
    SectionCount {
        /// Sections given.
        count: usize,
    },
    /// A section has more than [`MAX_SPATIAL_CHAMBERS`] chambers.
    TooManyChambers {
        /// Section index (0-based).
        section: usize,
    },
    /// A value is not finite or outside its range (`field` names it with its unit).
    Invalid {
        /// Section index (0-based), `None` for robot-wide fields.
        section: Option<usize>,
        /// The field, with its unit.
        field: &'static str,
    },
    /// Two chambers of a section sit at the same angle.
    CoincidentChambers {
        /// Section index (0-based).
        section: usize,
    },
    /// Three or more chambers of a section lie on one line through the axis, so their
    /// torques cannot span the cross-section plane.
    CollinearChambers {
        /// Section index (0-based).
        section: usize,
    },
    /// The pressure slice does not have one value per chamber.
    WrongPressureCount {
        /// Values given.
        given: usize,
        /// Chambers of the robot.
        chambers: usize,
    },
    /// A pressure is negative or not finite (one regulator per chamber: `p ≥ 0` kPa).
    InvalidPressure {
        /// Chamber index over the whole robot (0-based).
        chamber: usize,
    },
    /// Newton's method found no equilibrium along the load path.
    NotConverged,
}

impl fmt::Display for SpatialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpatialError::SectionCount { count } => write!(
                f,
                "the spatial robot has {count} sections; 1 to {MAX_SPATIAL_SECTIONS} are supported"
            ),
            SpatialError::TooManyChambers { section } => write!(
                f,
                "section {}: more than {MAX_SPATIAL_CHAMBERS} chambers",
                section + 1
            ),
            SpatialError::Invalid {
                section: Some(s),
                field,
            } => write!(
                f,
                "section {}: {field} is not finite or out of range",
                s + 1
            ),
            SpatialError::Invalid {
                section: None,
                field,
            } => write!(f, "{field} is not finite or out of range"),
            SpatialError::CoincidentChambers { section } => write!(
                f,
                "section {}: two chambers at the same angle cannot span the bending plane",
                section + 1
            ),
            SpatialError::CollinearChambers { section } => write!(
                f,
                "section {}: the chambers lie on one line and cannot span the bending plane",
                section + 1
            ),
            SpatialError::WrongPressureCount { given, chambers } => write!(
                f,
                "{given} pressures given for a spatial robot with {chambers} chambers"
            ),
            SpatialError::InvalidPressure { chamber } => write!(
                f,
                "chamber {}: the pressure must be a finite number of kPa ≥ 0",
                chamber + 1
            ),
            SpatialError::NotConverged => {
                f.write_str("no spatial equilibrium found along the load path")
            }
        }
    }
}

/// One chamber: where it sits and how much torque it makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chamber<T> {
    /// Angle around the section axis, rad, from `d₁` towards `d₂`. A chamber at `α` with
    /// torque `τ > 0` adds the body moment `τ (sin α, −cos α, 0)`: the section bends away
    /// from it (the convention of `ancf_suite::spatial`).
    pub angle_rad: T,
    /// Torque coefficient `S`, m³: `τ = 1000 · p · (S + Q p + C p²)` N·m at `p` kPa.
    pub coefficient_m3: T,
    /// Quadratic term `Q` of the torque curve, m³/kPa (0: linear chamber).
    pub quadratic_m3_per_kpa: T,
    /// Cubic term `C` of the torque curve, m³/kPa² (0: linear chamber).
    pub cubic_m3_per_kpa2: T,
}

impl<T: RealField + Copy> Chamber<T> {
    /// The torque `1000 · p · (S + Q p + C p²)` at `p` kPa, N·m (the planar model's curve,
    /// `docs/model.md`, "Chamber curves"). With `Q = C = 0` it is `1000 · p · S` bit for
    /// bit: `S + p (Q + C p)` is then exactly `S`.
    pub fn torque_n_m(&self, p_kpa: T) -> T {
        let k = self.coefficient_m3
            + p_kpa * (self.quadratic_m3_per_kpa + self.cubic_m3_per_kpa2 * p_kpa);
        c::<T>(1000.0) * p_kpa * k
    }

    /// The torque's slope `dτ/dp = 1000 · (S + 2 Q p + 3 C p²)` at `p` kPa, N·m/kPa: what
    /// the pressure sensitivities use (exactly `1000 · S` for a linear chamber).
    pub fn slope_n_m_per_kpa(&self, p_kpa: T) -> T {
        let k = self.coefficient_m3
            + p_kpa
                * (c::<T>(2.0) * self.quadratic_m3_per_kpa
                    + c::<T>(3.0) * self.cubic_m3_per_kpa2 * p_kpa);
        c::<T>(1000.0) * k
    }

    /// Whether the torque grows on `[0, max_kpa]`: the slope `S + 2Qp + 3Cp²` (a
    /// quadratic in `p`) is positive at both ends and at its vertex when that lies inside,
    /// which is where a quadratic takes its least value. Pressure limits belong to the
    /// robot file, not to the core, so the file's reader calls this; a falling curve would
    /// make the pressure of a torque ambiguous and the inverse's sensitivities change sign.
    pub fn grows_on(&self, max_kpa: T) -> bool {
        let (s, q, cu) = (
            self.coefficient_m3,
            self.quadratic_m3_per_kpa,
            self.cubic_m3_per_kpa2,
        );
        let slope = |p: T| s + c::<T>(2.0) * q * p + c::<T>(3.0) * cu * p * p;
        let mut ok = slope(T::zero()) > T::zero() && slope(max_kpa) > T::zero();
        if cu != T::zero() {
            let v = -q / (c::<T>(3.0) * cu);
            if v > T::zero() && v < max_kpa {
                ok = ok && slope(v) > T::zero();
            }
        }
        ok
    }
}

/// One spatial section: a flexible length and the rigid plate after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialSection<T> {
    /// Flexible length, m.
    pub length_m: T,
    /// Bending stiffness (isotropic cross section), N·m².
    pub ei_n_m2: T,
    /// Torsional stiffness, N·m² (no paper value; `EI / 1.5` suits near-incompressible
    /// silicone).
    pub gj_n_m2: T,
    /// Mass per unit of flexible length, kg/m.
    pub linear_density_kg_m: T,
    /// Length of the rigid end plate along the last tangent, m (0: none).
    pub plate_length_m: T,
    /// Mass of that plate, kg, acting at its middle.
    pub plate_mass_kg: T,
    /// The chambers; the first `chambers` entries are used.
    pub chamber: [Chamber<T>; MAX_SPATIAL_CHAMBERS],
    /// How many entries of `chamber` are used (0 to [`MAX_SPATIAL_CHAMBERS`]).
    pub chambers: usize,
    /// Growth of the stiffness with pressure `k`, N·m²/kPa (0: constant):
    /// `EI(P) = ei_n_m2 + k · Σⱼ pⱼ` over the section's chambers, and `GJ` scaled by the
    /// same factor `EI(P) / ei_n_m2` ([`SpatialRobot::stiffness`]).
    pub ei_per_kpa_n_m2: T,
}

impl<T: RealField + Copy> SpatialSection<T> {
    /// A section without plate, weight or chambers.
    pub fn new(length_m: T, ei_n_m2: T, gj_n_m2: T) -> Self {
        let zero = T::zero();
        SpatialSection {
            length_m,
            ei_n_m2,
            gj_n_m2,
            linear_density_kg_m: zero,
            plate_length_m: zero,
            plate_mass_kg: zero,
            chamber: [Chamber {
                angle_rad: zero,
                coefficient_m3: zero,
                quadratic_m3_per_kpa: zero,
                cubic_m3_per_kpa2: zero,
            }; MAX_SPATIAL_CHAMBERS],
            chambers: 0,
            ei_per_kpa_n_m2: zero,
        }
    }

    /// The same section stiffening with pressure: `EI(P) = ei_n_m2 + k · Σⱼ pⱼ` (N·m²/kPa,
    /// the sum over this section's chambers, kPa) and `GJ` by the same factor.
    pub fn with_ei_per_kpa_n_m2(mut self, k_n_m2_per_kpa: T) -> Self {
        self.ei_per_kpa_n_m2 = k_n_m2_per_kpa;
        self
    }

    /// The same section with this density, kg/m.
    pub fn with_density(mut self, kg_m: T) -> Self {
        self.linear_density_kg_m = kg_m;
        self
    }

    /// The same section with an end plate (length m, mass kg).
    pub fn with_plate(mut self, length_m: T, mass_kg: T) -> Self {
        self.plate_length_m = length_m;
        self.plate_mass_kg = mass_kg;
        self
    }

    /// The same section with one more chamber (angle rad, coefficient m³); chambers past
    /// [`MAX_SPATIAL_CHAMBERS`] are counted and refused by [`SpatialRobot::new`].
    pub fn with_chamber(self, angle_rad: T, coefficient_m3: T) -> Self {
        let zero = T::zero();
        self.with_chamber_curve(angle_rad, coefficient_m3, zero, zero)
    }

    /// The same section with one more chamber whose torque follows the curve
    /// `1000 · p · (S + Q p + C p²)` N·m at `p` kPa (angle rad, `S` m³, `Q` m³/kPa, `C`
    /// m³/kPa²). The terms must be finite ([`SpatialRobot::new`]); that the curve grows up
    /// to the pressure limit is for the caller who knows the limit ([`Chamber::grows_on`]).
    pub fn with_chamber_curve(
        mut self,
        angle_rad: T,
        s_m3: T,
        q_m3_per_kpa: T,
        c_m3_per_kpa2: T,
    ) -> Self {
        if self.chambers < MAX_SPATIAL_CHAMBERS {
            self.chamber[self.chambers] = Chamber {
                angle_rad,
                coefficient_m3: s_m3,
                quadratic_m3_per_kpa: q_m3_per_kpa,
                cubic_m3_per_kpa2: c_m3_per_kpa2,
            };
        }
        self.chambers += 1;
        self
    }

    /// `n` chambers evenly spaced from angle 0, each with coefficient `s_m3`.
    pub fn with_even_chambers(mut self, n: usize, s_m3: T) -> Self {
        for j in 0..n {
            let a = T::two_pi() * c::<T>(j as f64) / c::<T>(n as f64);
            self = self.with_chamber(a, s_m3);
        }
        self
    }
}

/// A spatial arm: sections from the base to the tip, the clamp's pose, gravity and payload.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialRobot<T: RealField + Copy> {
    pub(crate) sections: [SpatialSection<T>; MAX_SPATIAL_SECTIONS],
    pub(crate) section_count: usize,
    pub(crate) base_position_m: Vector3<T>,
    pub(crate) base_rotation: Matrix3<T>,
    pub(crate) base_orientation: [T; 4],
    pub(crate) base_offset_m: T,
    pub(crate) gravity_m_s2: Vector3<T>,
    pub(crate) payload_kg: T,
    pub(crate) tip_force_n: Vector3<T>,
}

fn finite<T: RealField + Copy>(x: T) -> bool {
    x.is_finite()
}

impl<T: RealField + Copy> SpatialRobot<T> {
    /// Validates and builds a robot: weightless, clamped at the origin with orientation
    /// `base_orientation` (unit quaternion `[w, x, y, z]`, the active rotation from the
    /// global axes to the base's material frame `(d₁, d₂, d₃)`, `d₃` the tangent; normalised
    /// here, must not be 0).
    pub fn new(
        sections: &[SpatialSection<T>],
        base_orientation: [T; 4],
    ) -> Result<Self, SpatialError> {
        let count = sections.len();
        if count == 0 || count > MAX_SPATIAL_SECTIONS {
            return Err(SpatialError::SectionCount { count });
        }
        let tol: T = c(1e-6);
        for (i, s) in sections.iter().enumerate() {
            let bad = |field| {
                Err(SpatialError::Invalid {
                    section: Some(i),
                    field,
                })
            };
            if !finite(s.length_m) || s.length_m <= T::zero() {
                return bad("length_m");
            }
            if !finite(s.ei_n_m2) || s.ei_n_m2 <= T::zero() {
                return bad("ei_n_m2");
            }
            if !finite(s.gj_n_m2) || s.gj_n_m2 <= T::zero() {
                return bad("gj_n_m2");
            }
            if !finite(s.linear_density_kg_m) || s.linear_density_kg_m < T::zero() {
                return bad("linear_density_kg_m");
            }
            if !finite(s.plate_length_m) || s.plate_length_m < T::zero() {
                return bad("plate_length_m");
            }
            if !finite(s.plate_mass_kg) || s.plate_mass_kg < T::zero() {
                return bad("plate_mass_kg");
            }
            if !finite(s.ei_per_kpa_n_m2) {
                return bad("ei_per_kpa_n_m2");
            }
            if s.chambers > MAX_SPATIAL_CHAMBERS {
                return Err(SpatialError::TooManyChambers { section: i });
            }
            let ch = &s.chamber[..s.chambers];
            for j in ch {
                if !finite(j.angle_rad) {
                    return bad("chamber angle_rad");
                }
                if !finite(j.coefficient_m3) || j.coefficient_m3 <= T::zero() {
                    return bad("chamber coefficient_m3");
                }
                if !finite(j.quadratic_m3_per_kpa) {
                    return bad("chamber quadratic_m3_per_kpa");
                }
                if !finite(j.cubic_m3_per_kpa2) {
                    return bad("chamber cubic_m3_per_kpa2");
                }
            }
            for a in 0..ch.len() {
                for b in a + 1..ch.len() {
                    let d = ch[a].angle_rad - ch[b].angle_rad;
                    if d.sin().abs() < tol && d.cos() > T::zero() {
                        return Err(SpatialError::CoincidentChambers { section: i });
                    }
                }
            }
            // Two opposite chambers are a planar section (allowed); three or more on one line
            // duplicate a direction and cannot reach the plane's other half.
            if ch.len() >= 3
                && ch
                    .iter()
                    .all(|j| (j.angle_rad - ch[0].angle_rad).sin().abs() < tol)
            {
                return Err(SpatialError::CollinearChambers { section: i });
            }
        }
        let q = base_orientation;
        let norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        if !q.iter().all(|x| finite(*x)) || !finite(norm2) || norm2 <= c(1e-12) {
            return Err(SpatialError::Invalid {
                section: None,
                field: "base_orientation (unit quaternion)",
            });
        }
        let n = norm2.sqrt();
        let qn = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
        let unit =
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(qn[0], qn[1], qn[2], qn[3]));
        let mut all = [SpatialSection::new(T::one(), T::one(), T::one()); MAX_SPATIAL_SECTIONS];
        all[..count].copy_from_slice(sections);
        Ok(SpatialRobot {
            sections: all,
            section_count: count,
            base_position_m: Vector3::zeros(),
            base_rotation: unit.to_rotation_matrix().into_inner(),
            base_orientation: qn,
            base_offset_m: T::zero(),
            gravity_m_s2: Vector3::zeros(),
            payload_kg: T::zero(),
            tip_force_n: Vector3::zeros(),
        })
    }

    fn check_vec(v: Vector3<T>, field: &'static str) -> Result<(), SpatialError> {
        if v.iter().all(|x| finite(*x)) {
            Ok(())
        } else {
            Err(SpatialError::Invalid {
                section: None,
                field,
            })
        }
    }

    /// The same robot clamped at this position, m.
    pub fn with_base_position(mut self, m: Vector3<T>) -> Result<Self, SpatialError> {
        Self::check_vec(m, "base_position_m")?;
        self.base_position_m = m;
        Ok(self)
    }

    /// The same robot with a rigid, massless base plate of this length along `d₃`, m.
    pub fn with_base_offset(mut self, m: T) -> Result<Self, SpatialError> {
        if !finite(m) || m < T::zero() {
            return Err(SpatialError::Invalid {
                section: None,
                field: "base_offset_m",
            });
        }
        self.base_offset_m = m;
        Ok(self)
    }

    /// The same robot under this gravity vector, m/s².
    pub fn with_gravity(mut self, m_s2: Vector3<T>) -> Result<Self, SpatialError> {
        Self::check_vec(m_s2, "gravity_m_s2")?;
        self.gravity_m_s2 = m_s2;
        Ok(self)
    }

    /// The same robot with this mass at the tip, kg.
    pub fn with_payload(mut self, kg: T) -> Result<Self, SpatialError> {
        if !finite(kg) || kg < T::zero() {
            return Err(SpatialError::Invalid {
                section: None,
                field: "payload_kg",
            });
        }
        self.payload_kg = kg;
        Ok(self)
    }

    /// The same robot with a dead force at the tip, N (global frame).
    pub fn with_tip_force(mut self, n: Vector3<T>) -> Result<Self, SpatialError> {
        Self::check_vec(n, "tip_force_n")?;
        self.tip_force_n = n;
        Ok(self)
    }

    /// The sections, base first.
    pub fn sections(&self) -> &[SpatialSection<T>] {
        &self.sections[..self.section_count]
    }

    /// The normalised base orientation, `[w, x, y, z]`.
    pub fn base_orientation(&self) -> [T; 4] {
        self.base_orientation
    }

    /// Chambers over all sections (the length of a pressure slice).
    pub fn chamber_count(&self) -> usize {
        self.sections().iter().map(|s| s.chambers).sum()
    }

    /// Unknowns of the solve (12 per section).
    pub fn dof(&self) -> usize {
        self.section_count * SPATIAL_DOF_PER_SECTION
    }

    /// Total length from the clamp to the tip (base plate, flexible parts, plates), m.
    pub fn length_m(&self) -> T {
        self.sections()
            .iter()
            .fold(self.base_offset_m, |a, s| a + s.length_m + s.plate_length_m)
    }

    /// Each section's body-frame actuation moment `Σ τ(p) (sin α, −cos α, 0)`, N·m, with
    /// each chamber's torque curve `τ(p) = 1000 p (S + Q p + C p²)`, after checking the
    /// pressures (kPa, one per chamber, finite, ≥ 0). The moment is constant along the
    /// section and independent of the strain, so the solver's warm first residual (the
    /// stored one plus the change of these forces) holds for curves too.
    pub fn moments(
        &self,
        pressures_kpa: &[T],
    ) -> Result<[Vector3<T>; MAX_SPATIAL_SECTIONS], SpatialError> {
        let chambers = self.chamber_count();
        if pressures_kpa.len() != chambers {
            return Err(SpatialError::WrongPressureCount {
                given: pressures_kpa.len(),
                chambers,
            });
        }
        if let Some(j) = pressures_kpa
            .iter()
            .position(|p| !finite(*p) || *p < T::zero())
        {
            return Err(SpatialError::InvalidPressure { chamber: j });
        }
        let mut out = [Vector3::zeros(); MAX_SPATIAL_SECTIONS];
        let mut k = 0;
        for (i, s) in self.sections().iter().enumerate() {
            for ch in &s.chamber[..s.chambers] {
                let tau = ch.torque_n_m(pressures_kpa[k]);
                if !finite(tau) {
                    // A pressure so large that its torque overflows: nothing non-finite
                    // may reach the solver.
                    return Err(SpatialError::InvalidPressure { chamber: k });
                }
                out[i] += Vector3::new(ch.angle_rad.sin(), -ch.angle_rad.cos(), T::zero()) * tau;
                k += 1;
            }
        }
        Ok(out)
    }
    /// Whether any section's stiffness depends on the pressures (`ei_per_kpa_n_m2 ≠ 0`).
    pub fn has_pressure_stiffness(&self) -> bool {
        self.sections()
            .iter()
            .any(|s| s.ei_per_kpa_n_m2 != T::zero())
    }

    /// Each section's stiffness `(EI, EI, GJ)` at these pressures (kPa, one per chamber,
    /// checked by [`SpatialRobot::moments`] first), N·m²: `EI(P) = ei_n_m2 + k Σⱼ pⱼ` over
    /// the section's chambers, `GJ(P) = gj_n_m2 · EI(P) / ei_n_m2`.
    ///
    /// Why this definition: the sum is smooth in every pressure (the inverse's Newton steps
    /// need derivatives; the planar `k |P̄|` has a kink at 0) and is the planar rule for a
    /// planar section, which has one chamber pressurised at a time. `GJ` follows `EI` so that
    /// the ratio `GJ/EI = 1/(1 + ν)` of an isotropic section (the default `EI / 1.5`) holds
    /// at every pressure: there are no torsion data that would say otherwise. With `k = 0`
    /// the values are `ei_n_m2`, `gj_n_m2` bit for bit. A stiffness that is not positive
    /// and finite at these pressures is refused (`ei_per_kpa_n_m2` of that section).
    pub fn stiffness(
        &self,
        pressures_kpa: &[T],
    ) -> Result<[Vector3<T>; MAX_SPATIAL_SECTIONS], SpatialError> {
        self.moments(pressures_kpa)?;
        self.stiffness_at(pressures_kpa)
    }

    /// [`SpatialRobot::stiffness`] at pressures already checked by `moments`.
    pub(crate) fn stiffness_at(
        &self,
        pressures_kpa: &[T],
    ) -> Result<[Vector3<T>; MAX_SPATIAL_SECTIONS], SpatialError> {
        let mut out = [Vector3::zeros(); MAX_SPATIAL_SECTIONS];
        let mut k = 0;
        for (i, s) in self.sections().iter().enumerate() {
            let sum = pressures_kpa[k..k + s.chambers]
                .iter()
                .fold(T::zero(), |a, p| a + *p);
            k += s.chambers;
            let rise = s.ei_per_kpa_n_m2 * sum;
            let ei = s.ei_n_m2 + rise;
            let gj = s.gj_n_m2 + s.gj_n_m2 / s.ei_n_m2 * rise;
            if !(finite(ei) && finite(gj) && ei > T::zero() && gj > T::zero()) {
                return Err(SpatialError::Invalid {
                    section: Some(i),
                    field: "ei_per_kpa_n_m2 (EI at these pressures)",
                });
            }
            out[i] = Vector3::new(ei, ei, gj);
        }
        Ok(out)
    }
}
