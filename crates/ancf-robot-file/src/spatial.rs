//! Spatial robot files (`dimensions = 3`): sections with three or more chambers around the
//! axis, torsion, a base orientation and a gravity vector.
//!
//! ```toml
//! dimensions = 3                          # required for a spatial file (default 2: planar)
//! gravity_m_s2 = [0.0, 0.0, -9.81]        # optional vector, default [0, 0, -9.81]
//!
//! [base]                                  # optional table
//! orientation_quaternion = [0.0, 1.0, 0.0, 0.0]  # [w, x, y, z], default: hanging down
//! # orientation_zyx_deg = [0.0, 0.0, 180.0]      # or z-y-x angles (one of the two)
//! offset_m = 0.0                          # optional rigid base plate along the tangent
//!
//! [[section]]
//! length_m = 0.1528
//! ei_n_m2 = 0.0231
//! # gj_n_m2 = 0.0154                      # optional, default EI / 1.5
//! linear_density_kg_m = 0.5
//! max_pressure_kpa = 200.0
//! # ei_per_kpa_n_m2 = 0.0                 # optional: EI = ei_n_m2 + k·Σp (kPa, its chambers)
//! # plate_length_m = 0.0 / plate_mass_kg = 0.0   # optional end plate
//! [[section.chamber]]
//! angle_deg = 0.0                         # around the axis, from d₁ towards d₂
//! coefficient_m3 = 1.23e-6                # torque 1000·p·S N·m at p kPa
//! # quadratic_m3_per_kpa = 0.0            # optional: torque 1000·p·(S + Q·p + C·p²)
//! # cubic_m3_per_kpa2 = 0.0               # optional, default 0
//! ```
//!
//! **Frames.** The base orientation is the active rotation from the global axes to the
//! clamp's material frame `(d₁, d₂, d₃)`, `d₃` the backbone tangent. The default
//! `[0, 1, 0, 0]` (180° about x) hangs the arm down: `d₁ = +x`, `d₂ = −y`, `d₃ = −z`.
//! `orientation_zyx_deg = [z, y, x]` is the same rotation as `Rz(z)·Ry(y)·Rx(x)`.
//! `angle_deg` is measured around `d₃` from `d₁` towards `d₂` of the section's own frame;
//! a chamber bends its section *away* from itself (towards `−(cos α d₁ + sin α d₂)`).
//!
//! **Gravity** is a vector here (global frame, m/s²), since a spatial arm's base may point
//! anywhere; the default `[0, 0, −9.81]` is "down is −z".
//!
//! **Torsion.** `gj_n_m2` has no paper value; left out it is `EI / 1.5`: `GJ = EI/(1 + ν)`
//! for a round isotropic section, and silicone is nearly incompressible (`ν ≈ 0.5`).
//!
//! **Torque curves.** A chamber's torque is `1000·p·(S + Q·p + C·p²)` N·m at `p` kPa, the
//! planar chambers' curve (`docs/model.md`, "Chamber curves"): `coefficient_m3 = S`,
//! `quadratic_m3_per_kpa = Q`, `cubic_m3_per_kpa2 = C` (default 0: linear, the same numbers
//! bit for bit). The torque must grow on `[0, max_pressure_kpa]` (slope `S + 2Qp + 3Cp² > 0`
//! at both ends and at the vertex), checked here since the limits are the file's; `Q` and `C`
//! times `max_pressure_kpa` and its square are at most 10⁻² m³, as in planar files.
//!
//! **EI(P).** `ei_per_kpa_n_m2 = k` (default 0) stiffens a section as it inflates:
//! `EI = ei_n_m2 + k·Σⱼ pⱼ` over the section's chambers (kPa), and `GJ` by the same factor
//! `EI / ei_n_m2` (the ratio `1/(1 + ν)` kept; no torsion data say otherwise). The sum is
//! smooth in every pressure and, for a planar section (one chamber pressurised at a time),
//! the planar `k·|P|`. EI must stay > 0 with all chambers at `max_pressure_kpa` (checked here).

use std::f64::consts::PI;
use std::fmt::{self, Write as _};
use std::path::Path;

use ancf_core::nalgebra::Vector3;
use ancf_core::{
    Chamber, SpatialRobot, SpatialSection, MAX_SPATIAL_CHAMBERS, MAX_SPATIAL_SECTIONS,
};
use serde::{Deserialize, Serialize};

use crate::ranges::MAX_CHAMBER_COEFFICIENT_M3;
use crate::{num, RobotFileError};

/// Gravity of a spatial file without `gravity_m_s2`, m/s²: down is −z.
pub const DEFAULT_SPATIAL_GRAVITY_M_S2: [f64; 3] = [0.0, 0.0, -9.81];
/// Base orientation of a spatial file without one: 180° about x, hanging down along −z.
pub const DEFAULT_ORIENTATION_QUATERNION: [f64; 4] = [0.0, 1.0, 0.0, 0.0];
/// `GJ = EI / GJ_DIVISOR` when `gj_n_m2` is left out: `1 + ν` with `ν ≈ 0.5` (silicone).
pub const GJ_DIVISOR: f64 = 1.5;
/// How far a given quaternion's norm may be from 1 (it is then normalised): enough for
/// values rounded to four digits (`0.7071`), not for a typo.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// The `dimensions` of a robot file's text: 2 (planar, also when the key is absent) or 3.
/// Text that is not TOML counts as planar, so that the planar parser reports it.
pub fn dimensions_of(text: &str) -> Result<u32, RobotFileError> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return Ok(2);
    };
    match table.get("dimensions") {
        None => Ok(2),
        Some(toml::Value::Integer(2)) => Ok(2),
        Some(toml::Value::Integer(3)) => Ok(3),
        Some(v) => Err(invalid(format!("dimensions must be 2 or 3 (got {v})"))),
    }
}

fn invalid(message: String) -> RobotFileError {
    RobotFileError::Invalid {
        path: None,
        message,
    }
}

/// The contents of a spatial robot file, as written (kPa and degrees, not yet validated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialRobotFile {
    /// Always 3.
    pub dimensions: u32,
    /// Gravity vector, m/s² (global frame).
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
    /// The base clamp.
    #[serde(default)]
    pub base: SpatialBaseFile,
    /// The sections, base first.
    #[serde(rename = "section", default)]
    pub sections: Vec<SpatialSectionFile>,
}

fn default_gravity() -> [f64; 3] {
    DEFAULT_SPATIAL_GRAVITY_M_S2
}

/// The `[base]` table of a spatial file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialBaseFile {
    /// Unit quaternion `[w, x, y, z]` from the global axes to the base frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_quaternion: Option<[f64; 4]>,
    /// The same rotation as z-y-x angles `[z, y, x]`, degrees (`Rz·Ry·Rx`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_zyx_deg: Option<[f64; 3]>,
    /// Rigid, massless base plate along the base tangent, m.
    #[serde(default)]
    pub offset_m: f64,
}

/// One `[[section]]` table of a spatial file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialSectionFile {
    /// Flexible length, m.
    pub length_m: f64,
    /// Bending stiffness (isotropic), N·m².
    pub ei_n_m2: f64,
    /// Torsional stiffness, N·m²; absent means `EI / 1.5`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gj_n_m2: Option<f64>,
    /// Mass per unit flexible length, kg/m.
    pub linear_density_kg_m: f64,
    /// Pressure limit of each of the section's chambers, kPa.
    pub max_pressure_kpa: f64,
    /// Growth of the stiffness with pressure, N·m²/kPa:
    /// `EI = ei_n_m2 + ei_per_kpa_n_m2 · Σⱼ pⱼ` over the section's chambers, `GJ` by the
    /// same factor.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ei_per_kpa_n_m2: f64,
    /// Rigid end plate after the flexible part, m.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub plate_length_m: f64,
    /// Mass of that plate, kg.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub plate_mass_kg: f64,
    /// The chambers (`[[section.chamber]]` tables).
    #[serde(rename = "chamber", default)]
    pub chambers: Vec<ChamberFile>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// One `[[section.chamber]]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChamberFile {
    /// Angle around the section axis from `d₁` towards `d₂`, degrees.
    pub angle_deg: f64,
    /// Torque coefficient, m³ (`1000·p·S` N·m at `p` kPa), > 0.
    pub coefficient_m3: f64,
    /// Quadratic term `Q` of the torque curve `1000·p·(S + Q·p + C·p²)`, m³/kPa.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub quadratic_m3_per_kpa: f64,
    /// Cubic term `C` of that curve, m³/kPa².
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cubic_m3_per_kpa2: f64,
}

/// A validated spatial robot with what the core does not hold: the pressure limits.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialRobotSpec {
    /// The core robot (weightless payload; the payload is a request's).
    pub robot: SpatialRobot<f64>,
    /// Pressure limit of each section's chambers, kPa.
    pub max_pressure_kpa: Vec<f64>,
}

impl SpatialRobotSpec {
    /// Pressure limit of each chamber over the whole robot, kPa, in pressure order.
    pub fn chamber_limits_kpa(&self) -> Vec<f64> {
        self.robot
            .sections()
            .iter()
            .zip(&self.max_pressure_kpa)
            .flat_map(|(s, m)| std::iter::repeat_n(*m, s.chambers))
            .collect()
    }
}

/// Keys of planar sections that mean nothing (or something else) in a spatial one.
const PLANAR_SECTION_KEYS: [&str; 5] = [
    "elements",
    "ea_n",
    "chamber_coefficients_m3",
    "chamber_quadratic_m3_per_kpa",
    "chamber_cubic_m3_per_kpa2",
];

impl SpatialRobotFile {
    /// Parses the TOML text of a spatial robot file (format only, plus the keys of the
    /// other kind of file, named).
    pub fn parse(text: &str) -> Result<Self, RobotFileError> {
        let table: toml::Table = match text.parse() {
            Ok(t) => t,
            // Not TOML: the parser's message with its position.
            Err(_) => return crate::parse_toml(text),
        };
        if let Some(toml::Value::Array(sections)) = table.get("section") {
            for (i, s) in sections.iter().enumerate() {
                let Some(s) = s.as_table() else { continue };
                for key in PLANAR_SECTION_KEYS {
                    if s.contains_key(key) {
                        return Err(invalid(format!(
                            "section {}: {key} is a key of planar files; a spatial file (dimensions = 3) gives each chamber as a [[section.chamber]] table with angle_deg and coefficient_m3",
                            i + 1
                        )));
                    }
                }
            }
        }
        if let Some(toml::Value::Table(b)) = table.get("base") {
            if b.contains_key("angle_deg") {
                return Err(invalid(
                    "[base] angle_deg is a key of planar files; a spatial file gives orientation_quaternion = [w, x, y, z] or orientation_zyx_deg = [z, y, x]".into(),
                ));
            }
        }
        if let Some(v) = table.get("gravity_m_s2") {
            if !v.is_array() {
                return Err(invalid(
                    "gravity_m_s2 of a spatial file is a vector [gx, gy, gz] in m/s² (e.g. [0.0, 0.0, -9.81])".into(),
                ));
            }
        }
        if table.contains_key("formulation") {
            return Err(invalid(
                "formulation is a key of planar files (the spatial model has one formulation)"
                    .into(),
            ));
        }
        crate::parse_toml(text)
    }

    /// The base orientation as a unit quaternion `[w, x, y, z]` (the default when neither
    /// key is given).
    pub fn orientation(&self) -> Result<[f64; 4], RobotFileError> {
        let q = match (
            self.base.orientation_quaternion,
            self.base.orientation_zyx_deg,
        ) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "[base] gives both orientation_quaternion and orientation_zyx_deg; give one"
                        .into(),
                ))
            }
            (Some(q), None) => {
                let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !n.is_finite() || (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                    return Err(invalid(format!(
                        "[base] orientation_quaternion must be a unit quaternion [w, x, y, z] (its norm is {})",
                        num(n)
                    )));
                }
                q.map(|x| x / n)
            }
            (None, Some(a)) => {
                if a.iter().any(|x| !x.is_finite() || x.abs() > 360.0) {
                    return Err(invalid(
                        "[base] orientation_zyx_deg: each angle must be a finite number of degrees in [-360, 360]".into(),
                    ));
                }
                zyx_deg_to_quaternion(a)
            }
            (None, None) => DEFAULT_ORIENTATION_QUATERNION,
        };
        Ok(q)
    }

    /// Validates and converts to a core robot (degrees → rad).
    pub fn to_robot(&self) -> Result<SpatialRobotSpec, RobotFileError> {
        if self.dimensions != 3 {
            return Err(invalid(format!(
                "dimensions must be 3 for a spatial file (got {})",
                self.dimensions
            )));
        }
        let n = self.sections.len();
        if n == 0 || n > MAX_SPATIAL_SECTIONS {
            return Err(invalid(format!(
                "a spatial robot has 1 to {MAX_SPATIAL_SECTIONS} [[section]] tables (got {n})"
            )));
        }
        let mut sections = Vec::with_capacity(n);
        for (i, s) in self.sections.iter().enumerate() {
            let bad = |key: &str, what: &str| invalid(format!("section {}: {key} {what}", i + 1));
            let range = |key: &str, v: f64, lo: f64, hi: f64| {
                if v.is_finite() && v >= lo && v <= hi {
                    Ok(())
                } else {
                    Err(bad(
                        key,
                        &format!("must be in [{lo:e}, {hi:e}] (got {})", num(v)),
                    ))
                }
            };
            range("length_m", s.length_m, 1e-4, 100.0)?;
            range("ei_n_m2", s.ei_n_m2, 1e-9, 1e6)?;
            let gj = s.gj_n_m2.unwrap_or(s.ei_n_m2 / GJ_DIVISOR);
            range("gj_n_m2", gj, 1e-9, 1e6)?;
            range("linear_density_kg_m", s.linear_density_kg_m, 0.0, 1e3)?;
            range("max_pressure_kpa", s.max_pressure_kpa, 1e-3, 1e5)?;
            range("plate_length_m", s.plate_length_m, 0.0, 100.0)?;
            range("plate_mass_kg", s.plate_mass_kg, 0.0, 1e3)?;
            let c = &s.chambers;
            if c.is_empty() {
                return Err(bad("chamber", "is missing: give each chamber as a [[section.chamber]] table with angle_deg and coefficient_m3"));
            }
            if c.len() > MAX_SPATIAL_CHAMBERS {
                return Err(bad(
                    "chamber",
                    &format!(
                        "lists {} chambers; at most {MAX_SPATIAL_CHAMBERS} are supported",
                        c.len()
                    ),
                ));
            }
            for (j, ch) in c.iter().enumerate() {
                let key = |k: &str| format!("chamber {}: {k}", j + 1);
                range(&key("angle_deg"), ch.angle_deg, -360.0, 360.0)?;
                range(&key("coefficient_m3"), ch.coefficient_m3, 1e-12, 1e-2).and_then(|()| {
                    if ch.coefficient_m3 > 0.0 {
                        Ok(())
                    } else {
                        Err(bad(&key("coefficient_m3"), "must be > 0"))
                    }
                })?;
                // The curve terms' share of the torque per pressure at the limit is bounded
                // like S itself (the planar files' rule).
                let p = s.max_pressure_kpa;
                let bound = MAX_CHAMBER_COEFFICIENT_M3;
                range(
                    &key("quadratic_m3_per_kpa"),
                    ch.quadratic_m3_per_kpa,
                    -bound / p,
                    bound / p,
                )?;
                range(
                    &key("cubic_m3_per_kpa2"),
                    ch.cubic_m3_per_kpa2,
                    -bound / (p * p),
                    bound / (p * p),
                )?;
                if !chamber_of(ch).grows_on(p) {
                    let k = if ch.cubic_m3_per_kpa2 != 0.0 {
                        "cubic_m3_per_kpa2"
                    } else {
                        "quadratic_m3_per_kpa"
                    };
                    return Err(bad(
                        &key(k),
                        &format!(
                            "makes a torque that does not grow on [0, max_pressure_kpa = {}] kPa (the slope S + 2Q·p + 3C·p² must stay > 0)",
                            num(p)
                        ),
                    ));
                }
            }
            check_span(c).map_err(|what| bad("chamber angle_deg", &what))?;
            // EI(P) within the planar files' range, and positive at every pressure up to the
            // limits: its least value is with all chambers at the limit when k < 0.
            let k = s.ei_per_kpa_n_m2;
            let k_max = 1e9 / s.max_pressure_kpa;
            range("ei_per_kpa_n_m2", k, -k_max, k_max)?;
            let least = s.ei_n_m2 + k.min(0.0) * c.len() as f64 * s.max_pressure_kpa;
            if least <= 0.0 {
                return Err(bad(
                    "ei_per_kpa_n_m2",
                    &format!(
                        "makes EI = {} N·m² ≤ 0 with all {} chambers at max_pressure_kpa; EI must stay > 0",
                        num(least),
                        c.len()
                    ),
                ));
            }
            let mut sec = SpatialSection::new(s.length_m, s.ei_n_m2, gj)
                .with_density(s.linear_density_kg_m)
                .with_plate(s.plate_length_m, s.plate_mass_kg)
                .with_ei_per_kpa_n_m2(s.ei_per_kpa_n_m2);
            for ch in c {
                let k = chamber_of(ch);
                sec = sec.with_chamber_curve(
                    k.angle_rad,
                    k.coefficient_m3,
                    k.quadratic_m3_per_kpa,
                    k.cubic_m3_per_kpa2,
                );
            }
            sections.push(sec);
        }
        let g = self.gravity_m_s2;
        if g.iter().any(|x| !x.is_finite() || x.abs() > 1e3) {
            return Err(invalid(
                "gravity_m_s2: each component must be a finite number of m/s² in [-1000, 1000]"
                    .into(),
            ));
        }
        let o = self.base.offset_m;
        if !o.is_finite() || !(0.0..=100.0).contains(&o) {
            return Err(invalid(format!(
                "[base] offset_m must be in [0, 100] m (got {})",
                num(o)
            )));
        }
        let core = |e: ancf_core::SpatialError| invalid(e.to_string());
        let robot = SpatialRobot::new(&sections, self.orientation()?)
            .and_then(|r| r.with_gravity(Vector3::from(g)))
            .and_then(|r| r.with_base_offset(o))
            .map_err(core)?;
        Ok(SpatialRobotSpec {
            robot,
            max_pressure_kpa: self.sections.iter().map(|s| s.max_pressure_kpa).collect(),
        })
    }

    /// The file as commented TOML; parsing it gives back `self` exactly.
    pub fn to_toml_string(&self) -> String {
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_toml(&mut out);
        out
    }

    fn write_toml(&self, o: &mut String) -> fmt::Result {
        writeln!(o, "# A spatial robot: sections bend in 3-D and twist.")?;
        writeln!(o, "dimensions = 3")?;
        writeln!(o, "# Gravity vector (global frame), m/s².")?;
        let g = self.gravity_m_s2;
        writeln!(
            o,
            "gravity_m_s2 = [{}, {}, {}]",
            num(g[0]),
            num(g[1]),
            num(g[2])
        )?;
        writeln!(o, "\n[base]")?;
        writeln!(
            o,
            "# Rotation from the global axes to the base frame (d1, d2, d3 = tangent)."
        )?;
        if let Some(q) = self.base.orientation_quaternion {
            writeln!(
                o,
                "orientation_quaternion = [{}, {}, {}, {}]",
                num(q[0]),
                num(q[1]),
                num(q[2]),
                num(q[3])
            )?;
        }
        if let Some(a) = self.base.orientation_zyx_deg {
            writeln!(
                o,
                "orientation_zyx_deg = [{}, {}, {}]",
                num(a[0]),
                num(a[1]),
                num(a[2])
            )?;
        }
        writeln!(o, "# Rigid base plate along the base tangent, m.")?;
        writeln!(o, "offset_m = {}", num(self.base.offset_m))?;
        for (i, s) in self.sections.iter().enumerate() {
            writeln!(o, "\n# Section {}.", i + 1)?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "# Flexible length, m.\nlength_m = {}", num(s.length_m))?;
            writeln!(
                o,
                "# Bending stiffness EI, N·m².\nei_n_m2 = {}",
                num(s.ei_n_m2)
            )?;
            match s.gj_n_m2 {
                Some(gj) => writeln!(o, "# Torsional stiffness GJ, N·m².\ngj_n_m2 = {}", num(gj))?,
                None => writeln!(
                    o,
                    "# Torsional stiffness GJ, N·m²: left out, EI / 1.5 (silicone, ν ≈ 0.5); here\n# gj_n_m2 = {}",
                    num(s.ei_n_m2 / GJ_DIVISOR)
                )?,
            }
            writeln!(
                o,
                "# Mass per unit flexible length, kg/m.\nlinear_density_kg_m = {}",
                num(s.linear_density_kg_m)
            )?;
            writeln!(
                o,
                "# Highest pressure of each chamber, kPa.\nmax_pressure_kpa = {}",
                num(s.max_pressure_kpa)
            )?;
            if s.ei_per_kpa_n_m2 != 0.0 {
                writeln!(
                    o,
                    "# Growth of EI with pressure, N·m²/kPa: EI = ei_n_m2 + ei_per_kpa_n_m2 · (sum of\n# the section's pressures, kPa); GJ by the same factor.\nei_per_kpa_n_m2 = {}",
                    num(s.ei_per_kpa_n_m2)
                )?;
            }
            if s.plate_length_m != 0.0 {
                writeln!(
                    o,
                    "# End plate length, m.\nplate_length_m = {}",
                    num(s.plate_length_m)
                )?;
            }
            if s.plate_mass_kg != 0.0 {
                writeln!(
                    o,
                    "# End plate mass, kg.\nplate_mass_kg = {}",
                    num(s.plate_mass_kg)
                )?;
            }
            for ch in &s.chambers {
                writeln!(o, "[[section.chamber]]")?;
                writeln!(
                    o,
                    "# From d1 towards d2, degrees; the section bends away from the chamber."
                )?;
                writeln!(o, "angle_deg = {}", num(ch.angle_deg))?;
                writeln!(
                    o,
                    "# Torque 1000·p·S N·m at p kPa, m³.\ncoefficient_m3 = {}",
                    num(ch.coefficient_m3)
                )?;
                if ch.quadratic_m3_per_kpa != 0.0 || ch.cubic_m3_per_kpa2 != 0.0 {
                    writeln!(
                        o,
                        "# Torque curve 1000·p·(S + Q·p + C·p²): Q m³/kPa, C m³/kPa²."
                    )?;
                }
                if ch.quadratic_m3_per_kpa != 0.0 {
                    writeln!(o, "quadratic_m3_per_kpa = {}", num(ch.quadratic_m3_per_kpa))?;
                }
                if ch.cubic_m3_per_kpa2 != 0.0 {
                    writeln!(o, "cubic_m3_per_kpa2 = {}", num(ch.cubic_m3_per_kpa2))?;
                }
            }
        }
        Ok(())
    }
}

/// One chamber, or two opposite ones (a planar section), or three or more whose
/// non-negative pressures reach every bending direction (no gap of 180° or more between
/// neighbouring angles). Coincident angles are refused first.
fn check_span(c: &[ChamberFile]) -> Result<(), String> {
    let mut a: Vec<f64> = c.iter().map(|ch| ch.angle_deg.rem_euclid(360.0)).collect();
    a.sort_by(f64::total_cmp);
    let tol = 1e-6;
    for w in 0..a.len() {
        let next = if w + 1 < a.len() {
            a[w + 1]
        } else {
            a[0] + 360.0
        };
        let gap = next - a[w];
        if a.len() > 1 && (gap < tol || gap > 360.0 - tol) {
            return Err(
                "has two chambers at the same angle: they cannot span the bending plane".into(),
            );
        }
        if a.len() == 2 && (gap - 180.0).abs() > tol {
            return Err("has two chambers that are not opposite (180° apart): two chambers make a planar section; a spatial one needs 3 chambers spanning the plane".into());
        }
        if a.len() >= 3 && gap >= 180.0 - tol {
            return Err(format!(
                "leaves a gap of {}° between neighbouring chambers: with pressures ≥ 0, chambers spanning the plane need every gap below 180°",
                num(gap)
            ));
        }
    }
    Ok(())
}

/// The core's chamber of a file's (degrees → rad).
fn chamber_of(ch: &ChamberFile) -> Chamber<f64> {
    SpatialSection::new(1.0, 1.0, 1.0)
        .with_chamber_curve(
            deg_to_rad(ch.angle_deg),
            ch.coefficient_m3,
            ch.quadratic_m3_per_kpa,
            ch.cubic_m3_per_kpa2,
        )
        .chamber[0]
}

/// `Rz(z)·Ry(y)·Rx(x)` as a unit quaternion `[w, x, y, z]` (angles in degrees).
pub fn zyx_deg_to_quaternion([z, y, x]: [f64; 3]) -> [f64; 4] {
    let h = |d: f64| deg_to_rad(d) / 2.0;
    let (sz, cz) = h(z).sin_cos();
    let (sy, cy) = h(y).sin_cos();
    let (sx, cx) = h(x).sin_cos();
    [
        cz * cy * cx + sz * sy * sx,
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
    ]
}

fn deg_to_rad(d: f64) -> f64 {
    d / 180.0 * PI
}

/// Parses and validates the text of a spatial robot file.
pub fn parse_spatial_robot(text: &str) -> Result<SpatialRobotSpec, RobotFileError> {
    SpatialRobotFile::parse(text)?.to_robot()
}

/// Reads a spatial robot file; errors name the file.
pub fn load_spatial(path: &Path) -> Result<SpatialRobotSpec, RobotFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_spatial_robot(&text).map_err(|e| crate::with_path(e, path))
}

/// The `dimensions` of a robot file (2 when the key is absent); errors name the file.
pub fn file_dimensions(path: &Path) -> Result<u32, RobotFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    dimensions_of(&text).map_err(|e| crate::with_path(e, path))
}
