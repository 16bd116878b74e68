//! The robot description: sections, base and gravity, validated on construction.

use nalgebra::{RealField, Vector2, Vector4};

use crate::element;
use crate::error::RobotError;
use crate::formulation::Formulation;
use crate::scalar::c;

/// Most sections a [`Robot`] can have (fixed so that the description needs no heap).
pub const MAX_SECTIONS: usize = 8;
/// Most chambers per section. The signed-pressure model (one regulator per section, a relay
/// choosing the chamber; [signed pressures](crate::model#signed-pressures)) knows one chamber that bends counter-clockwise
/// (coefficient > 0) and optionally one that bends clockwise (coefficient < 0).
pub const MAX_CHAMBERS: usize = 2;

/// Most elements per section (far beyond any useful refinement; keeps node counts from
/// overflowing).
pub const MAX_ELEMENTS: usize = 4096;

/// The default axial stiffness is `EA = DEFAULT_EA_FACTOR · EI / l²`, `l` the element length.
///
/// Why a rule relative to `EI / l²`: the axial term is only a penalty for the inextensible middle
/// layer. Too small a penalty lets the `|r''|` bending term shorten the rod as it curves (a
/// strain of order `EI κ² / EA`); too large a penalty makes few, long cubic elements lock
/// (they cannot bend inextensibly, so stiffness is over-estimated, an effect that grows with
/// `EA l² / EI`). Tying `EA` to `EI / l²` keeps the ratio `EA l² / EI` — the number that
/// controls locking — fixed while refining, so the shortening error falls as `l²`.
/// 700 minimises the worst tip error of the accuracy study (README, `examples/accuracy.rs`)
/// with 8 elements per section: 9.2e-4 of the length over arcs of 90–270° and elastica
/// with `PL²/EI` up to 10. At 200 the 270° arc shortens (4e-3); at 5000 and more the
/// tip-loaded elastica locks (2.4e-3 and worse), and 4-element sections lock much sooner.
pub const DEFAULT_EA_FACTOR: f64 = 700.0;

/// One section of the backbone: a flexible length actuated by a pair of pneumatic torques.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section<T> {
    /// Flexible length, m.
    pub length_m: T,
    /// Number of cubic elements the flexible length is cut into.
    pub elements: usize,
    /// Flexural rigidity, N·m².
    pub ei_n_m2: T,
    /// Axial rigidity (a penalty for the inextensible layer), N. `None` applies
    /// [`DEFAULT_EA_FACTOR`].
    pub ea_n: Option<T>,
    /// Mass per unit of flexible length, kg/m.
    pub linear_density_kg_m: T,
    /// Chamber torque coefficients `S_j` (torque = `S_j · P_j`), m³; the first
    /// `chambers` entries are used.
    pub chamber_coefficients_m3: [T; MAX_CHAMBERS],
    /// How many entries of `chamber_coefficients_m3` are used (1 or 2).
    pub chambers: usize,
    /// Highest pressure any chamber of this section may be given, Pa.
    pub max_pressure_pa: T,
    /// Quadratic chamber terms `Q_j`, m³/kPa: chamber `j` fed with `p` kPa gives
    /// `M = 1000·p·(S_j + Q_j·p + C_j·p²)` N·m (0 for the linear chamber).
    pub chamber_quadratic_m3_per_kpa: [T; MAX_CHAMBERS],
    /// Cubic chamber terms `C_j`, m³/kPa² (see `chamber_quadratic_m3_per_kpa`).
    pub chamber_cubic_m3_per_kpa2: [T; MAX_CHAMBERS],
    /// Length of the rigid plate after the flexible part, m (0: none). It lies along the
    /// unit tangent of the section's last node; the next section (or the tip) starts at its
    /// far end.
    pub plate_length_m: T,
    /// Mass of that plate, kg, its weight acting at the plate's middle.
    pub plate_mass_kg: T,
    /// Growth of the flexural rigidity with pressure, N·m²/kPa:
    /// `EI = ei_n_m2 + ei_per_kpa_n_m2 · |P|`, `P` the section's signed pressure in kPa
    /// (0: constant EI).
    pub ei_per_kpa_n_m2: T,
}

impl<T: RealField + Copy> Section<T> {
    /// A section with two chambers; `ea_n` is left to the default rule.
    pub fn new(
        length_m: T,
        elements: usize,
        ei_n_m2: T,
        linear_density_kg_m: T,
        chamber_coefficients_m3: [T; 2],
        max_pressure_pa: T,
    ) -> Self {
        Section {
            length_m,
            elements,
            ei_n_m2,
            ea_n: None,
            linear_density_kg_m,
            chamber_coefficients_m3,
            chambers: 2,
            max_pressure_pa,
            chamber_quadratic_m3_per_kpa: [T::zero(); MAX_CHAMBERS],
            chamber_cubic_m3_per_kpa2: [T::zero(); MAX_CHAMBERS],
            plate_length_m: T::zero(),
            plate_mass_kg: T::zero(),
            ei_per_kpa_n_m2: T::zero(),
        }
    }

    /// The same section with a pressure-dependent flexural rigidity,
    /// `EI = ei_n_m2 + ei_per_kpa_n_m2 · |P|` (N·m²/kPa).
    pub fn with_ei_per_kpa_n_m2(mut self, ei_per_kpa_n_m2: T) -> Self {
        self.ei_per_kpa_n_m2 = ei_per_kpa_n_m2;
        self
    }

    /// The same section with a rigid end plate of `length_m` m and `mass_kg` kg.
    pub fn with_plate(mut self, length_m: T, mass_kg: T) -> Self {
        self.plate_length_m = length_m;
        self.plate_mass_kg = mass_kg;
        self
    }

    /// The same section with the nonlinear chamber terms `Q_j` (m³/kPa) and `C_j`
    /// (m³/kPa²), chamber 1 first; missing entries are 0.
    pub fn with_chamber_curve(mut self, quadratic: &[T], cubic: &[T]) -> Self {
        self.chamber_quadratic_m3_per_kpa = [T::zero(); MAX_CHAMBERS];
        self.chamber_cubic_m3_per_kpa2 = [T::zero(); MAX_CHAMBERS];
        for (d, v) in self.chamber_quadratic_m3_per_kpa.iter_mut().zip(quadratic) {
            *d = *v;
        }
        for (d, v) in self.chamber_cubic_m3_per_kpa2.iter_mut().zip(cubic) {
            *d = *v;
        }
        self
    }

    /// Whether any chamber has a nonlinear term.
    pub fn has_chamber_curve(&self) -> bool {
        (0..MAX_CHAMBERS).any(|j| {
            self.chamber_quadratic_m3_per_kpa[j] != T::zero()
                || self.chamber_cubic_m3_per_kpa2[j] != T::zero()
        })
    }

    /// The same section with the chamber coefficients of a list (a robot file's
    /// `chamber_coefficients_m3`), m³: 1 or 2 of them.
    pub fn with_chamber_coefficients_m3(mut self, coefficients: &[T]) -> Result<Self, RobotError> {
        if coefficients.is_empty() || coefficients.len() > MAX_CHAMBERS {
            return Err(RobotError::Invalid {
                section: None,
                field: "chamber_coefficients_m3",
                reason: "must list 1 or 2 coefficients (one regulator feeds one chamber at a time)",
            });
        }
        self.chamber_coefficients_m3 = [T::zero(); MAX_CHAMBERS];
        self.chamber_coefficients_m3[..coefficients.len()].copy_from_slice(coefficients);
        self.chambers = coefficients.len();
        Ok(self)
    }

    /// The same section with another element count.
    pub fn with_elements(mut self, elements: usize) -> Self {
        self.elements = elements;
        self
    }

    /// The same section with an explicit axial rigidity, N.
    pub fn with_ea_n(mut self, ea_n: T) -> Self {
        self.ea_n = Some(ea_n);
        self
    }

    /// Element length `l = L / E`, m.
    pub fn element_length_m(&self) -> T {
        self.length_m / c(self.elements as f64)
    }

    /// The point of the backbone at `xi` ∈ [0, 1] along one of this section's elements, from
    /// its nodes `a` and `b` (`[x, y, x', y']`, as in [`crate::Config::nodes`]), m: the
    /// element's cubic, which is the model's shape between nodes (for drawing the curve
    /// rather than a polyline through the nodes).
    pub fn backbone_point_m(&self, a: &Vector4<T>, b: &Vector4<T>, xi: T) -> Vector2<T> {
        element::position(self.element_length_m(), a, b, xi)
    }

    /// The axial rigidity used by the solver: the given one, or the default rule.
    pub fn ea_resolved_n(&self) -> T {
        match self.ea_n {
            Some(ea) => ea,
            None => {
                let l = self.element_length_m();
                c::<T>(DEFAULT_EA_FACTOR) * self.ei_n_m2 / (l * l)
            }
        }
    }

    /// The axial rigidity the solver uses with `formulation`: the given one, or that
    /// formulation's default rule ([`Formulation::ea_factor`]).
    pub fn ea_for_n(&self, formulation: Formulation) -> T {
        match (self.ea_n, formulation) {
            (None, Formulation::Accurate) => {
                let l = self.element_length_m();
                c::<T>(formulation.ea_factor()) * self.ei_n_m2 / (l * l)
            }
            _ => self.ea_resolved_n(),
        }
    }

    /// The chamber coefficients in use, m³.
    pub fn chamber_coefficients(&self) -> &[T] {
        &self.chamber_coefficients_m3[..self.chambers.min(MAX_CHAMBERS)]
    }

    fn validate(&self, index: usize) -> Result<(), RobotError> {
        let bad = |field, reason| {
            Err(RobotError::Invalid {
                section: Some(index),
                field,
                reason,
            })
        };
        if !positive(self.length_m) {
            return bad("length_m", "must be a positive, finite length");
        }
        if self.elements == 0 || self.elements > MAX_ELEMENTS {
            return bad("elements", "must be between 1 and 4096");
        }
        if !positive(self.ei_n_m2) {
            return bad("ei_n_m2", "must be positive and finite");
        }
        if let Some(ea) = self.ea_n {
            if !positive(ea) {
                return bad("ea_n", "must be positive and finite");
            }
        }
        if !(self.linear_density_kg_m.is_finite() && self.linear_density_kg_m >= T::zero()) {
            return bad("linear_density_kg_m", "must be finite and not negative");
        }
        if self.chambers == 0 || self.chambers > MAX_CHAMBERS {
            return bad(
                "chamber_coefficients_m3",
                "must list 1 or 2 coefficients (one regulator feeds one chamber at a time)",
            );
        }
        let s = self.chamber_coefficients();
        if !s.iter().all(|v| v.is_finite()) {
            return bad("chamber_coefficients_m3", "must be finite");
        }
        if s[0] <= T::zero() {
            return bad(
                "chamber_coefficients_m3",
                "chamber 1 must have a positive coefficient (it bends counter-clockwise)",
            );
        }
        if s.len() == 2 && s[1] >= T::zero() {
            return bad(
                "chamber_coefficients_m3",
                "chamber 2 must have a negative coefficient (it bends clockwise)",
            );
        }
        if !positive(self.max_pressure_pa) {
            return bad("max_pressure_kpa", "must be positive and finite");
        }
        if !(self.plate_length_m.is_finite() && self.plate_length_m >= T::zero()) {
            return bad("plate_length_m", "must be finite and not negative");
        }
        if !(self.plate_mass_kg.is_finite() && self.plate_mass_kg >= T::zero()) {
            return bad("plate_mass_kg", "must be finite and not negative");
        }
        if !self.ei_per_kpa_n_m2.is_finite() {
            return bad("ei_per_kpa_n_m2", "must be finite");
        }
        if !positive(self.ei_n_m2 + self.ei_per_kpa_n_m2 * self.max_pressure_pa / c(1000.0)) {
            return bad(
                "ei_per_kpa_n_m2",
                "makes EI = ei_n_m2 + ei_per_kpa_n_m2 · |P| non-positive within max_pressure_kpa",
            );
        }
        self.validate_chamber_curve()
            .map_err(|(field, reason)| RobotError::Invalid {
                section: Some(index),
                field,
                reason,
            })
    }

    /// Each chamber's torque must grow in magnitude on `[0, max_pressure_kpa]`, so that the
    /// pressure of a torque is unique (the inverse's root find relies on it).
    fn validate_chamber_curve(&self) -> Result<(), (&'static str, &'static str)> {
        let (q, cu) = (
            &self.chamber_quadratic_m3_per_kpa,
            &self.chamber_cubic_m3_per_kpa2,
        );
        if !q.iter().chain(cu.iter()).all(|v| v.is_finite()) {
            return Err(("chamber_quadratic_m3_per_kpa", "must be finite"));
        }
        let used = self.chambers.min(MAX_CHAMBERS);
        if q[used..]
            .iter()
            .chain(cu[used..].iter())
            .any(|v| *v != T::zero())
        {
            return Err((
                "chamber_quadratic_m3_per_kpa",
                "lists more chambers than chamber_coefficients_m3",
            ));
        }
        let pmax = self.max_pressure_pa / c(1000.0);
        for j in 0..used {
            let s = self.chamber_coefficients_m3[j];
            // dM/dp ∝ S + 2Q p + 3C p²: the same sign as S at both ends and at the vertex.
            let slope = |p: T| (s + c::<T>(2.0) * q[j] * p + c::<T>(3.0) * cu[j] * p * p) * s;
            let mut ok = slope(pmax) > T::zero();
            if cu[j] != T::zero() {
                let v = -q[j] / (c::<T>(3.0) * cu[j]);
                if v > T::zero() && v < pmax {
                    ok = ok && slope(v) > T::zero();
                }
            }
            if !ok {
                let field = if cu[j] != T::zero() {
                    "chamber_cubic_m3_per_kpa2"
                } else {
                    "chamber_quadratic_m3_per_kpa"
                };
                return Err((
                    field,
                    "makes a chamber torque that does not grow in magnitude on [0, max_pressure_kpa]",
                ));
            }
        }
        Ok(())
    }
}

/// How the backbone is clamped: the base plate's direction and its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Base<T> {
    /// Direction of the backbone at the base, rad, counter-clockwise from +x
    /// (−π/2 hangs down, 0 is horizontal, +π/2 points up).
    pub angle_rad: T,
    /// Length of the rigid end plate before the first flexible section, m (the first node
    /// sits at `offset_m · (cos α, sin α)`).
    pub offset_m: T,
}

/// A validated planar multi-section robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot<T> {
    sections: [Section<T>; MAX_SECTIONS],
    count: usize,
    base: Base<T>,
    gravity_m_s2: T,
    formulation: Formulation,
}

impl<T: RealField + Copy> Robot<T> {
    /// Validates and builds a robot from its sections (base first), base clamp and gravity
    /// (m/s², acting along −y).
    ///
    /// ```
    /// use ancf_core::{Base, Robot, Section};
    /// let s = Section::new(0.15, 8, 0.02, 0.5, [1.2e-6, -1.3e-6], 200e3);
    /// let base = Base { angle_rad: -core::f64::consts::FRAC_PI_2, offset_m: 0.0 };
    /// let robot = Robot::new(&[s, s], base, 9.81).unwrap();
    /// assert_eq!(robot.sections().len(), 2);
    /// assert!(Robot::new(&[s.with_elements(0)], base, 9.81).is_err());
    /// ```
    pub fn new(
        sections: &[Section<T>],
        base: Base<T>,
        gravity_m_s2: T,
    ) -> Result<Self, RobotError> {
        if sections.is_empty() {
            return Err(RobotError::NoSections);
        }
        if sections.len() > MAX_SECTIONS {
            return Err(RobotError::TooManySections {
                count: sections.len(),
                max: MAX_SECTIONS,
            });
        }
        for (i, s) in sections.iter().enumerate() {
            s.validate(i)?;
        }
        let global = |field, reason| {
            Err(RobotError::Invalid {
                section: None,
                field,
                reason,
            })
        };
        if !base.angle_rad.is_finite() {
            return global("base.angle_deg", "must be finite");
        }
        if !(base.offset_m.is_finite() && base.offset_m >= T::zero()) {
            return global("base.offset_m", "must be finite and not negative");
        }
        if !(gravity_m_s2.is_finite() && gravity_m_s2 >= T::zero()) {
            return global("gravity_m_s2", "must be finite and not negative");
        }
        let mut all = [sections[0]; MAX_SECTIONS];
        all[..sections.len()].copy_from_slice(sections);
        Ok(Robot {
            sections: all,
            count: sections.len(),
            base,
            gravity_m_s2,
            formulation: Formulation::Paper,
        })
    }

    /// The robot of the paper ([the paper robot](crate::model#the-paper-robot)): two sections of 0.1528 m flexible length,
    /// 4 elements each (as the paper), hanging down, 200 kPa limit.
    ///
    /// The paper gives no linear density. We take **0.5 kg/m for both sections**:
    /// - the cross-section (two fibre-reinforced silicone tubes of outer radius 9 mm around
    ///   6 mm chambers, plus the flat encapsulation and the middle layer) holds roughly
    ///   3–4 cm² of silicone at about 1.1 g/cm³, i.e. 0.4–0.5 kg/m;
    /// - fitting the paper's own identification tests with this model gives 0.47 kg/m for
    ///   section 2 (−44.7 mm under 50 g at EI = 0.0184), consistent with the geometry;
    /// - the same fit for section 1 (−47.4 mm under 30 g at EI = 0.0231) gives 1.26 kg/m,
    ///   more than a solid silicone block of the section's 36 × 18 mm envelope (≈0.7 kg/m),
    ///   so that figure cannot be a density and is not used.
    ///
    /// Change it per section with a robot file (`linear_density_kg_m`).
    pub fn paper() -> Self {
        let s1 = Section::new(
            c(0.1528),
            4,
            c(0.0231),
            c(0.5),
            [c(1.23e-6), c(-1.36e-6)],
            c(200e3),
        );
        let s2 = Section::new(
            c(0.1528),
            4,
            c(0.0184),
            c(0.5),
            [c(1.44e-6), c(-1.51e-6)],
            c(200e3),
        );
        let base = Base {
            angle_rad: -T::frac_pi_2(),
            offset_m: T::zero(),
        };
        // The values above are valid by construction.
        match Robot::new(&[s1, s2], base, c(9.81)) {
            Ok(r) => r,
            Err(_) => unreachable!("the paper robot is valid"),
        }
    }

    /// The sections, base first.
    pub fn sections(&self) -> &[Section<T>] {
        &self.sections[..self.count]
    }

    /// The base clamp.
    pub fn base(&self) -> Base<T> {
        self.base
    }

    /// Gravity, m/s², along −y.
    pub fn gravity_m_s2(&self) -> T {
        self.gravity_m_s2
    }

    /// Total flexible length, m.
    pub fn length_m(&self) -> T {
        self.sections()
            .iter()
            .fold(T::zero(), |acc, s| acc + s.length_m)
    }

    /// Section `section`'s end plate as `[start, far end]`, m, on the nodes of a
    /// configuration (`[x, y, x', y']`, base first, as [`crate::Config::nodes`]): from the
    /// section's last node along its unit tangent. A zero-length plate is one point; `None`
    /// when the section or its node is missing.
    pub fn plate_m(&self, nodes: &[Vector4<T>], section: usize) -> Option<[Vector2<T>; 2]> {
        let s = self.sections().get(section)?;
        let last: usize = self.sections()[..=section].iter().map(|s| s.elements).sum();
        let q = nodes.get(last)?;
        let end = crate::solver::far_end(q, s.plate_length_m);
        Some([Vector2::new(q[0], q[1]), Vector2::new(end[0], end[1])])
    }

    /// The first node of element `element` (counted from the base over all sections) as its
    /// cubic sees it: node `element` itself, or, for a section's first element after a plate,
    /// the plate's far end with the same slope. For drawing the backbone with
    /// [`Section::backbone_point_m`].
    pub fn element_start_node(&self, nodes: &[Vector4<T>], element: usize) -> Option<Vector4<T>> {
        let q = nodes.get(element)?;
        let mut first = 0;
        for (i, s) in self.sections().iter().enumerate() {
            if first == element && i > 0 {
                let d = self.sections()[i - 1].plate_length_m;
                return Some(crate::solver::far_end(q, d));
            }
            first += s.elements;
        }
        Some(*q)
    }

    /// Longest distance from the base plate's end to the tip, m: the flexible lengths and
    /// the end plates (the flexible length alone without plates).
    pub fn reach_m(&self) -> T {
        self.sections()
            .iter()
            .fold(T::zero(), |acc, s| acc + s.length_m + s.plate_length_m)
    }

    /// Number of nodes of the discretised backbone (`1 + Σ elements`).
    pub fn node_count(&self) -> usize {
        1 + self.sections().iter().map(|s| s.elements).sum::<usize>()
    }

    /// The same robot with another base angle, rad.
    pub fn with_base_angle_rad(mut self, angle_rad: T) -> Result<Self, RobotError> {
        if !angle_rad.is_finite() {
            return Err(RobotError::Invalid {
                section: None,
                field: "base.angle_deg",
                reason: "must be finite",
            });
        }
        self.base.angle_rad = angle_rad;
        Ok(self)
    }

    /// The element energy it is solved with ([`Formulation::Paper`] unless set).
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// The same robot solved with another element energy.
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// The same robot with every section cut into `elements` elements.
    pub fn with_elements_per_section(mut self, elements: usize) -> Result<Self, RobotError> {
        for (i, s) in self.sections[..self.count].iter_mut().enumerate() {
            s.elements = elements;
            s.validate(i)?;
        }
        Ok(self)
    }
}

fn positive<T: RealField + Copy>(v: T) -> bool {
    v.is_finite() && v > T::zero()
}
