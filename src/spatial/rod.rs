//! The rod description: sections, mounting, loads, and their validation.

use super::algebra::{cross, from_columns, quat_from_matrix, Quat, Vec3};
use super::shoot::Problem;
use super::{Options, Shape, SpatialError};

/// One section: a flexible part and the rigid plate after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Length of the flexible part, m.
    pub length_m: f64,
    /// Flexural rigidity (isotropic section), N·m².
    pub ei_n_m2: f64,
    /// Torsional rigidity, N·m².
    pub gj_n_m2: f64,
    /// Mass per unit length, kg/m.
    pub linear_density_kg_m: f64,
    /// Actuation moment in the section's material frame `(d₁, d₂, d₃)`, N·m (module docs):
    /// the preferred curvature is `K⁻¹` times it.
    pub moment_n_m: Vec3,
    /// Length of the rigid plate after the flexible part, m (0: none).
    pub plate_length_m: f64,
    /// Mass of that plate, kg (at its middle).
    pub plate_mass_kg: f64,
}

impl Section {
    /// A weightless, unactuated section without plate.
    pub fn new(length_m: f64, ei_n_m2: f64, gj_n_m2: f64) -> Self {
        Section {
            length_m,
            ei_n_m2,
            gj_n_m2,
            linear_density_kg_m: 0.0,
            moment_n_m: [0.0; 3],
            plate_length_m: 0.0,
            plate_mass_kg: 0.0,
        }
    }

    /// The same section with a linear density, kg/m.
    pub fn with_density(mut self, kg_m: f64) -> Self {
        self.linear_density_kg_m = kg_m;
        self
    }

    /// The same section with this body-frame actuation moment, N·m (replaces any before).
    pub fn with_moment(mut self, n_m: Vec3) -> Self {
        self.moment_n_m = n_m;
        self
    }

    /// The same section with one more chamber at `angle_rad` (from `d₁` towards `d₂`)
    /// producing `torque_n_m` (positive bends away from the chamber): adds
    /// `τ (sin α, −cos α, 0)` to the actuation moment.
    pub fn with_chamber(mut self, angle_rad: f64, torque_n_m: f64) -> Self {
        let (s, c) = angle_rad.sin_cos();
        self.moment_n_m[0] += torque_n_m * s;
        self.moment_n_m[1] -= torque_n_m * c;
        self
    }

    /// The preferred body curvature `û = K⁻¹ M`, 1/m: the constant curvature of the
    /// weightless, unloaded section.
    pub fn preferred_curvature(&self) -> Vec3 {
        [
            self.moment_n_m[0] / self.ei_n_m2,
            self.moment_n_m[1] / self.ei_n_m2,
            self.moment_n_m[2] / self.gj_n_m2,
        ]
    }

    /// The same section with an end plate of this length (m) and mass (kg).
    pub fn with_plate(mut self, length_m: f64, mass_kg: f64) -> Self {
        self.plate_length_m = length_m;
        self.plate_mass_kg = mass_kg;
        self
    }
}

/// The whole rod: sections from the base out, mounting, gravity and tip loads.
#[derive(Clone, Debug, PartialEq)]
pub struct Rod {
    /// Sections from the base to the tip.
    pub sections: Vec<Section>,
    /// Clamp position, m.
    pub base_position_m: Vec3,
    /// Clamp orientation, unit quaternion `[w, x, y, z]` (normalised on use; must not be 0).
    pub base_orientation: Quat,
    /// Length of the rigid, massless base plate, m.
    pub base_offset_m: f64,
    /// Gravitational acceleration vector, m/s².
    pub gravity_m_s2: Vec3,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Dead force applied at the tip, N (global frame).
    pub tip_force_n: Vec3,
    /// Dead moment applied at the tip, N·m (global frame).
    pub tip_moment_n_m: Vec3,
}

impl Rod {
    /// A weightless rod of these sections clamped at the origin with this orientation.
    pub fn new(sections: Vec<Section>, base_orientation: Quat) -> Self {
        Rod {
            sections,
            base_position_m: [0.0; 3],
            base_orientation,
            base_offset_m: 0.0,
            gravity_m_s2: [0.0; 3],
            payload_kg: 0.0,
            tip_force_n: [0.0; 3],
            tip_moment_n_m: [0.0; 3],
        }
    }

    /// The spatial image of a planar rod of [`crate::kirchhoff`]: the plane is z = 0, the
    /// tangent at the clamp is `(cos α, sin α, 0)`, `d₁ = e_z` (so a planar torque `M` is the
    /// body moment `(M, 0, 0)`, a chamber at 90°), gravity along `−e_y`.
    pub fn planar(planar: &crate::kirchhoff::Rod, gj_over_ei: f64) -> Self {
        let sections = planar
            .sections
            .iter()
            .map(|s| {
                Section::new(s.length_m, s.ei_n_m2, gj_over_ei * s.ei_n_m2)
                    .with_density(s.linear_density_kg_m)
                    .with_moment([s.torque_n_m, 0.0, 0.0])
                    .with_plate(s.plate_length_m, s.plate_mass_kg)
            })
            .collect();
        let a = planar.base_angle_rad;
        let d1 = [0.0, 0.0, 1.0];
        let d3 = [a.cos(), a.sin(), 0.0];
        let d2 = cross(d3, d1);
        Rod {
            base_offset_m: planar.base_offset_m,
            gravity_m_s2: [0.0, -planar.gravity_m_s2, 0.0],
            payload_kg: planar.payload_kg,
            ..Rod::new(sections, quat_from_matrix(&from_columns(d1, d2, d3)))
        }
    }

    /// The same rod under this gravity vector, m/s².
    pub fn with_gravity(mut self, m_s2: Vec3) -> Self {
        self.gravity_m_s2 = m_s2;
        self
    }

    /// The same rod with a payload at the tip, kg.
    pub fn with_payload(mut self, kg: f64) -> Self {
        self.payload_kg = kg;
        self
    }

    /// The same rod with a base plate of this length, m.
    pub fn with_base_offset(mut self, m: f64) -> Self {
        self.base_offset_m = m;
        self
    }

    /// The same rod clamped at this position, m.
    pub fn with_base_position(mut self, m: Vec3) -> Self {
        self.base_position_m = m;
        self
    }

    /// The same rod with a dead tip force (N) and moment (N·m), global frame.
    pub fn with_tip_wrench(mut self, force_n: Vec3, moment_n_m: Vec3) -> Self {
        self.tip_force_n = force_n;
        self.tip_moment_n_m = moment_n_m;
        self
    }

    /// Total arc length, plates included, m.
    pub fn length_m(&self) -> f64 {
        self.base_offset_m
            + self
                .sections
                .iter()
                .map(|s| s.length_m + s.plate_length_m)
                .sum::<f64>()
    }

    /// The equilibrium continuous with the weightless rod (load path), default options.
    pub fn solve(&self) -> Result<Shape, SpatialError> {
        self.solve_with(&Options::default())
    }

    /// [`Rod::solve`] with explicit options.
    pub fn solve_with(&self, options: &Options) -> Result<Shape, SpatialError> {
        let p = Problem::new(self, options)?;
        let z = p.follow_load_path(options.load_steps)?;
        p.finish(&z)
    }

    pub(super) fn validate(&self) -> Result<(), SpatialError> {
        let bad = |what: String, reason| Err(SpatialError::InvalidInput { what, reason });
        if self.sections.is_empty() {
            return bad("sections".into(), "at least one section is needed");
        }
        for (i, s) in self.sections.iter().enumerate() {
            let k = i + 1;
            for (v, name) in [
                (s.length_m, "length_m"),
                (s.ei_n_m2, "ei_n_m2"),
                (s.gj_n_m2, "gj_n_m2"),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("section {k} {name}"), "must be finite and positive");
                }
            }
            for (v, name) in [
                (s.linear_density_kg_m, "linear_density_kg_m"),
                (s.plate_length_m, "plate_length_m"),
                (s.plate_mass_kg, "plate_mass_kg"),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(
                        format!("section {k} {name}"),
                        "must be finite and not negative",
                    );
                }
            }
            if !s.moment_n_m.iter().all(|v| v.is_finite()) {
                return bad(format!("section {k} moment_n_m"), "must be finite");
            }
        }
        for (v, name) in [
            (&self.base_position_m[..], "base_position_m"),
            (&self.gravity_m_s2[..], "gravity_m_s2"),
            (&self.tip_force_n[..], "tip_force_n"),
            (&self.tip_moment_n_m[..], "tip_moment_n_m"),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return bad(name.into(), "must be finite");
            }
        }
        let q = self.base_orientation;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 1e-12) {
            return bad(
                "base_orientation".into(),
                "must be a finite, non-zero quaternion",
            );
        }
        for (v, name) in [
            (self.base_offset_m, "base_offset_m"),
            (self.payload_kg, "payload_kg"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name.into(), "must be finite and not negative");
            }
        }
        Ok(())
    }
}
