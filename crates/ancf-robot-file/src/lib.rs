//! Robot files: a TOML description of a robot in SI units named in the keys.
//!
//! ```toml
//! gravity_m_s2 = 9.81          # optional, default 9.81
//! # formulation = "accurate"   # optional, default "paper" (the element energy)
//!
//! [base]                       # optional table
//! angle_deg = -90.0            # optional, default -90 (hanging down)
//! offset_m = 0.0               # optional, default 0
//!
//! [[section]]                  # one table per section, base first
//! length_m = 0.1528
//! elements = 4
//! ei_n_m2 = 0.0231
//! # ea_n = 1.2e4               # optional, default DEFAULT_EA_FACTOR · EI / l²
//! linear_density_kg_m = 0.5
//! chamber_coefficients_m3 = [1.23e-6, -1.36e-6]
//! max_pressure_kpa = 200.0
//! # chamber_quadratic_m3_per_kpa = [0.0, 0.0]  # optional: M = 1000·p·(S + Q·p + C·p²)
//! # chamber_cubic_m3_per_kpa2 = [0.0, 0.0]     # optional, default 0
//! # plate_length_m = 0.0      # optional: rigid end plate after the flexible part
//! # plate_mass_kg = 0.0       # optional, its weight at the plate's middle
//! # ei_per_kpa_n_m2 = 0.0     # optional: EI = ei_n_m2 + ei_per_kpa_n_m2 · |P|
//! ```
//!
//! Keys at their defaults are left out of the files the toolkit writes, so a file without the
//! optional keys is written back as it was.
//!
//! **Defaults of the robot as a whole.** `gravity_m_s2` and the `[base]` table are optional
//! on purpose, so that a file can describe the sections alone (as the `[[section]]` snippets
//! of `ancf identify` do): left out, gravity is [`DEFAULT_GRAVITY_M_S2`] (9.81 m/s², along
//! −y), the base angle [`DEFAULT_BASE_ANGLE_DEG`] (−90°, hanging down) and the base offset 0.
//! A robot on a horizontal bench or in orbit must say so (`gravity_m_s2 = 0.0`,
//! `angle_deg = 0.0`); every command's `--base-angle-deg` overrides the file's angle.
//!
//! **Ranges.** Beyond the core's checks (positive lengths, signs of the coefficients), values
//! far outside their physical ranges are refused naming the key and the file: a length of
//! 1e308 m, an EI of 1e-300 N·m², a base angle of 1e6°, non-finite values; and `elements`
//! against the real bound, the solver's [`MAX_NODES`] nodes (`1 + Σ elements`), before any
//! solve.
//!
//! **Spatial files.** `dimensions = 3` makes a spatial robot file (chambers around each
//! section's axis, torsion, a base orientation, a gravity vector): see [`spatial`]. Planar
//! files may say `dimensions = 2` (the default, left out when written) and read exactly as
//! before; [`load`] refuses a spatial file in one line.
//!
//! Unknown keys are refused, so that a typo (`lenght_m`) is an error rather than a silently
//! ignored value. Values are checked by [`ancf_core::Robot::new`], whose errors name the key;
//! errors of [`load`] also name the file.
//! A crate of its own so that every command of the CLI and the Python module read robots the
//! same way.
#![warn(missing_docs)]

mod ranges;
pub mod spatial;

pub use ranges::{
    default_ea_n, EA_FACTOR_RANGE, LINEAR_DENSITY_KG_M_RANGE, MAX_CHAMBER_COEFFICIENT_M3,
    MAX_NODES, MAX_PRESSURE_KPA_RANGE,
};

use std::f64::consts::PI;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

use ancf_core::{
    Base, Formulation, Robot, RobotError, Section, ACCURATE_EA_FACTOR, DEFAULT_EA_FACTOR,
    MAX_CHAMBERS,
};
use serde::{Deserialize, Serialize};

/// Gravity when the file does not give `gravity_m_s2`, m/s².
pub const DEFAULT_GRAVITY_M_S2: f64 = 9.81;
/// Base angle when the file does not give `base.angle_deg`: hanging down, degrees.
pub const DEFAULT_BASE_ANGLE_DEG: f64 = -90.0;

/// The contents of a robot file, as written (kPa and degrees, not yet validated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// `2` (or absent, and then left out when written): a planar file. Spatial files
    /// (`dimensions = 3`) are [`spatial::SpatialRobotFile`]s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dimensions: Option<u32>,
    /// Gravity along −y, m/s².
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// The element energy, `"paper"` (the default, left out when written) or `"accurate"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formulation: Option<String>,
    /// The base clamp.
    #[serde(default)]
    pub base: BaseFile,
    /// The sections, base first (`[[section]]` tables).
    #[serde(rename = "section", default)]
    pub sections: Vec<SectionFile>,
}

/// The `[base]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Backbone direction at the base, degrees counter-clockwise from +x.
    #[serde(default = "default_base_angle")]
    pub angle_deg: f64,
    /// Length of the rigid end plate before the first section, m.
    #[serde(default)]
    pub offset_m: f64,
}

impl Default for BaseFile {
    fn default() -> Self {
        BaseFile {
            angle_deg: DEFAULT_BASE_ANGLE_DEG,
            offset_m: 0.0,
        }
    }
}

/// One `[[section]]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionFile {
    /// Flexible length, m.
    pub length_m: f64,
    /// Number of cubic elements.
    pub elements: usize,
    /// Flexural rigidity, N·m².
    pub ei_n_m2: f64,
    /// Axial rigidity, N; absent means the core's rule `DEFAULT_EA_FACTOR · EI / l²`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ea_n: Option<f64>,
    /// Mass per unit flexible length, kg/m.
    pub linear_density_kg_m: f64,
    /// Chamber torque coefficients, m³: chamber 1 positive, optional chamber 2 negative.
    pub chamber_coefficients_m3: Vec<f64>,
    /// Pressure limit of the section's chambers, kPa.
    pub max_pressure_kpa: f64,
    /// Quadratic chamber terms `Q_j`, m³/kPa (`M = 1000·p·(S_j + Q_j p + C_j p²)`, `p` in
    /// kPa); empty or absent means 0.
    #[serde(default, skip_serializing_if = "all_zero")]
    pub chamber_quadratic_m3_per_kpa: Vec<f64>,
    /// Cubic chamber terms `C_j`, m³/kPa²; empty or absent means 0.
    #[serde(default, skip_serializing_if = "all_zero")]
    pub chamber_cubic_m3_per_kpa2: Vec<f64>,
    /// Length of the rigid end plate after the flexible part, m (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub plate_length_m: f64,
    /// Mass of that plate, kg (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub plate_mass_kg: f64,
    /// Growth of EI with pressure, N·m²/kPa: `EI = ei_n_m2 + ei_per_kpa_n_m2 · |P|`
    /// (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ei_per_kpa_n_m2: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn all_zero(v: &[f64]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

fn default_gravity() -> f64 {
    DEFAULT_GRAVITY_M_S2
}

fn default_base_angle() -> f64 {
    DEFAULT_BASE_ANGLE_DEG
}

/// Why a robot file could not be used.
#[derive(Debug)]
#[non_exhaustive]
pub enum RobotFileError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not valid TOML or does not fit the format (unknown key, wrong type…).
    Parse {
        /// Where the text came from, if a file.
        path: Option<PathBuf>,
        /// 1-based line and column of the problem, when known.
        position: Option<(usize, usize)>,
        /// The parser's message, on one line.
        message: String,
    },
    /// A section lists more chamber coefficients than the model supports.
    TooManyChambers {
        /// Where the text came from, if a file.
        path: Option<PathBuf>,
        /// 0-based section index.
        section: usize,
        /// Coefficients given.
        given: usize,
    },
    /// A spatial file (or a file's `dimensions`) was refused; the message names the key.
    Invalid {
        /// Where the text came from, if a file.
        path: Option<PathBuf>,
        /// One line naming the key.
        message: String,
    },
    /// The values were refused by the core.
    Robot {
        /// Where the text came from, if a file.
        path: Option<PathBuf>,
        /// The core's reason (names the key).
        source: RobotError,
    },
}

impl fmt::Display for RobotFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotFileError::Io { path, source } => {
                write!(f, "cannot read robot file {}: {source}", path.display())
            }
            RobotFileError::Parse {
                path,
                position,
                message,
            } => {
                if let Some(p) = path {
                    write!(f, "{}", p.display())?;
                } else {
                    write!(f, "robot file")?;
                }
                if let Some((line, col)) = position {
                    write!(f, ":{line}:{col}")?;
                }
                write!(f, ": {message}")
            }
            RobotFileError::TooManyChambers {
                path,
                section,
                given,
            } => {
                if let Some(p) = path {
                    write!(f, "{}: ", p.display())?;
                }
                write!(
                    f,
                    "section {}: chamber_coefficients_m3 lists {given} coefficients; at most {MAX_CHAMBERS} are supported",
                    section + 1
                )
            }
            RobotFileError::Invalid { path, message } => match path {
                Some(p) => write!(f, "{}: {message}", p.display()),
                None => write!(f, "{message}"),
            },
            RobotFileError::Robot { path, source } => match path {
                Some(p) => write!(f, "{}: {source}", p.display()),
                None => write!(f, "{source}"),
            },
        }
    }
}

/// The causes are part of the `Display` text (so that one line says it all), hence no
/// `source()`: printing the chain would repeat them.
impl std::error::Error for RobotFileError {}

impl RobotFile {
    /// Parses the TOML text of a robot file (no validation beyond the format).
    pub fn parse(text: &str) -> Result<Self, RobotFileError> {
        parse_toml(text).map_err(|e| match spatial::dimensions_of(text) {
            // A spatial file read where only planar robots are: say so, not "unknown key".
            Ok(3) => RobotFileError::Invalid {
                path: None,
                message: "this is a spatial robot file (dimensions = 3); this command reads planar robots only (forward, inverse, track, replay, send and device read spatial ones)".into(),
            },
            Err(d) => d,
            Ok(_) => e,
        })
    }

    /// The file of a robot (Pa → kPa, rad → deg).
    pub fn from_robot(robot: &Robot<f64>) -> Self {
        let b = robot.base();
        RobotFile {
            dimensions: None,
            gravity_m_s2: robot.gravity_m_s2(),
            formulation: match robot.formulation() {
                Formulation::Paper => None,
                f => Some(f.name().to_string()),
            },
            base: BaseFile {
                angle_deg: rad_to_deg(b.angle_rad),
                offset_m: b.offset_m,
            },
            sections: robot
                .sections()
                .iter()
                .map(|s| SectionFile {
                    length_m: s.length_m,
                    elements: s.elements,
                    ei_n_m2: s.ei_n_m2,
                    ea_n: s.ea_n,
                    linear_density_kg_m: s.linear_density_kg_m,
                    chamber_coefficients_m3: s.chamber_coefficients().to_vec(),
                    max_pressure_kpa: s.max_pressure_pa / 1e3,
                    chamber_quadratic_m3_per_kpa: curve_terms(
                        &s.chamber_quadratic_m3_per_kpa[..s.chambers],
                    ),
                    chamber_cubic_m3_per_kpa2: curve_terms(
                        &s.chamber_cubic_m3_per_kpa2[..s.chambers],
                    ),
                    plate_length_m: s.plate_length_m,
                    plate_mass_kg: s.plate_mass_kg,
                    ei_per_kpa_n_m2: s.ei_per_kpa_n_m2,
                })
                .collect(),
        }
    }

    /// Validates and converts to a core robot (kPa → Pa, deg → rad).
    pub fn to_robot(&self) -> Result<Robot<f64>, RobotFileError> {
        if let Some(d) = self.dimensions.filter(|d| *d != 2) {
            return Err(RobotFileError::Invalid {
                path: None,
                message: format!("dimensions = {d}: a planar file (its sections have elements and chamber_coefficients_m3) has dimensions = 2; a spatial one (3) gives [[section.chamber]] tables"),
            });
        }
        self.check_ranges()?;
        let mut sections = Vec::with_capacity(self.sections.len());
        for (i, s) in self.sections.iter().enumerate() {
            let given = s.chamber_coefficients_m3.len();
            if given > MAX_CHAMBERS {
                return Err(RobotFileError::TooManyChambers {
                    path: None,
                    section: i,
                    given,
                });
            }
            let mut coefficients = [0.0; MAX_CHAMBERS];
            coefficients[..given].copy_from_slice(&s.chamber_coefficients_m3);
            for (field, terms) in [
                (
                    "chamber_quadratic_m3_per_kpa",
                    &s.chamber_quadratic_m3_per_kpa,
                ),
                ("chamber_cubic_m3_per_kpa2", &s.chamber_cubic_m3_per_kpa2),
            ] {
                if terms.len() > given.max(1) {
                    return Err(RobotFileError::Robot {
                        path: None,
                        source: RobotError::Invalid {
                            section: Some(i),
                            field,
                            reason: "lists more entries than chamber_coefficients_m3",
                        },
                    });
                }
            }
            let mut section = Section::new(
                s.length_m,
                s.elements,
                s.ei_n_m2,
                s.linear_density_kg_m,
                coefficients,
                s.max_pressure_kpa * 1e3,
            )
            .with_plate(s.plate_length_m, s.plate_mass_kg)
            .with_chamber_curve(
                &s.chamber_quadratic_m3_per_kpa,
                &s.chamber_cubic_m3_per_kpa2,
            )
            .with_ei_per_kpa_n_m2(s.ei_per_kpa_n_m2);
            section.ea_n = s.ea_n;
            // 0 coefficients is refused by the core with a message naming the key.
            section.chambers = given;
            sections.push(section);
        }
        let base = Base {
            angle_rad: deg_to_rad(self.base.angle_deg),
            offset_m: self.base.offset_m,
        };
        let formulation = match self.formulation.as_deref() {
            None => Formulation::Paper,
            Some(name) => Formulation::from_name(name).ok_or(RobotFileError::Robot {
                path: None,
                source: RobotError::Invalid {
                    section: None,
                    field: "formulation",
                    reason: "must be \"paper\" (the default) or \"accurate\"",
                },
            })?,
        };
        Robot::new(&sections, base, self.gravity_m_s2)
            .map(|r| r.with_formulation(formulation))
            .map_err(|source| RobotFileError::Robot { path: None, source })
    }

    /// The file as commented TOML: every key with its unit, and the resolved default `ea_n`
    /// where the key is left out. Parsing the text gives back `self` exactly (floats are
    /// written in Rust's shortest round-trip form).
    pub fn to_toml_string(&self) -> String {
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_toml(&mut out);
        out
    }

    fn write_toml(&self, o: &mut String) -> fmt::Result {
        writeln!(o, "# Gravity along -y, m/s².")?;
        writeln!(o, "gravity_m_s2 = {}", num(self.gravity_m_s2))?;
        if let Some(f) = &self.formulation {
            writeln!(
                o,
                "# Element energy: \"paper\" (the default) or \"accurate\" (exact curvature)."
            )?;
            writeln!(o, "formulation = {f:?}")?;
        }
        writeln!(o)?;
        writeln!(o, "[base]")?;
        writeln!(
            o,
            "# Backbone direction at the base, degrees counter-clockwise from +x"
        )?;
        writeln!(o, "# (-90 hangs down, 0 is horizontal, 90 points up).")?;
        writeln!(o, "angle_deg = {}", num(self.base.angle_deg))?;
        writeln!(
            o,
            "# Length of the rigid end plate before the first section, m."
        )?;
        writeln!(o, "offset_m = {}", num(self.base.offset_m))?;
        for (i, s) in self.sections.iter().enumerate() {
            writeln!(o)?;
            writeln!(o, "# Section {} ({}).", i + 1, ordinal_place(i))?;
            writeln!(o, "[[section]]")?;
            writeln!(o, "# Flexible length (without end plates), m.")?;
            writeln!(o, "length_m = {}", num(s.length_m))?;
            writeln!(o, "# Number of cubic ANCF elements the length is cut into.")?;
            writeln!(o, "elements = {}", s.elements)?;
            writeln!(o, "# Flexural rigidity EI, N·m².")?;
            writeln!(o, "ei_n_m2 = {}", num(s.ei_n_m2))?;
            writeln!(
                o,
                "# Axial rigidity EA, N: a penalty keeping the middle layer inextensible."
            )?;
            let factor = match self.formulation.as_deref() {
                Some("accurate") => ACCURATE_EA_FACTOR,
                _ => DEFAULT_EA_FACTOR,
            };
            match s.ea_n {
                Some(ea) => writeln!(o, "ea_n = {}", num(ea))?,
                None => {
                    writeln!(
                        o,
                        "# Left out: the default rule EA = {factor} · EI / l², l = length_m / elements,"
                    )?;
                    let l = s.length_m / s.elements.max(1) as f64;
                    writeln!(
                        o,
                        "# which keeps EA l²/EI (what controls locking) fixed under refinement; here"
                    )?;
                    writeln!(o, "# ea_n = {:.1}", factor * s.ei_n_m2 / (l * l))?;
                }
            }
            writeln!(o, "# Mass per unit flexible length, kg/m.")?;
            writeln!(o, "linear_density_kg_m = {}", num(s.linear_density_kg_m))?;
            writeln!(
                o,
                "# Torque per pressure S_j of each chamber, m³ (M = S_j P_j): chamber 1 > 0 bends"
            )?;
            writeln!(
                o,
                "# counter-clockwise, the optional chamber 2 < 0 bends clockwise."
            )?;
            let coefficients: Vec<String> =
                s.chamber_coefficients_m3.iter().map(|v| num(*v)).collect();
            writeln!(o, "chamber_coefficients_m3 = [{}]", coefficients.join(", "))?;
            writeln!(o, "# Highest pressure either chamber may be given, kPa.")?;
            writeln!(o, "max_pressure_kpa = {}", num(s.max_pressure_kpa))?;
            s.write_optional_toml(o)?;
        }
        Ok(())
    }
}

impl SectionFile {
    /// The optional keys, only those away from their defaults.
    fn write_optional_toml(&self, o: &mut String) -> fmt::Result {
        let list = |v: &[f64]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
        let (q, c) = (
            &self.chamber_quadratic_m3_per_kpa,
            &self.chamber_cubic_m3_per_kpa2,
        );
        if self.ei_per_kpa_n_m2 != 0.0 {
            writeln!(
                o,
                "# Growth of EI with pressure, N·m²/kPa: EI = ei_n_m2 + ei_per_kpa_n_m2 · |P|."
            )?;
            writeln!(o, "ei_per_kpa_n_m2 = {}", num(self.ei_per_kpa_n_m2))?;
        }
        if !all_zero(q) || !all_zero(c) {
            writeln!(
                o,
                "# Nonlinear chambers: fed with p kPa, chamber j gives M = 1000·p·(S_j + Q_j·p + C_j·p²) N·m."
            )?;
        }
        if !all_zero(q) {
            writeln!(o, "chamber_quadratic_m3_per_kpa = [{}]", list(q))?;
        }
        if !all_zero(c) {
            writeln!(o, "chamber_cubic_m3_per_kpa2 = [{}]", list(c))?;
        }
        if self.plate_length_m != 0.0 || self.plate_mass_kg != 0.0 {
            writeln!(
                o,
                "# Rigid end plate after the flexible part (along its end tangent), m and kg."
            )?;
        }
        if self.plate_length_m != 0.0 {
            writeln!(o, "plate_length_m = {}", num(self.plate_length_m))?;
        }
        if self.plate_mass_kg != 0.0 {
            writeln!(o, "plate_mass_kg = {}", num(self.plate_mass_kg))?;
        }
        Ok(())
    }
}

/// Curve terms as a file lists them: none when all are 0.
fn curve_terms(v: &[f64]) -> Vec<f64> {
    if all_zero(v) {
        Vec::new()
    } else {
        v.to_vec()
    }
}

/// Reads, parses and validates a robot file.
pub fn load(path: &Path) -> Result<Robot<f64>, RobotFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_robot(&text).map_err(|e| with_path(e, path))
}

/// The error with the file's name.
pub(crate) fn with_path(e: RobotFileError, path: &Path) -> RobotFileError {
    let path = Some(path.to_owned());
    match e {
        RobotFileError::Parse {
            position, message, ..
        } => RobotFileError::Parse {
            path,
            position,
            message,
        },
        RobotFileError::Robot { source, .. } => RobotFileError::Robot { path, source },
        RobotFileError::Invalid { message, .. } => RobotFileError::Invalid { path, message },
        RobotFileError::TooManyChambers { section, given, .. } => RobotFileError::TooManyChambers {
            path,
            section,
            given,
        },
        other => other,
    }
}

/// TOML text into a file struct, the parser's errors on one line naming the key.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, RobotFileError> {
    toml::from_str(text).map_err(|e| {
        let start = e.span().map(|s| s.start);
        let message = plain(e.message());
        RobotFileError::Parse {
            path: None,
            position: start.map(|s| line_col(text, s)),
            // A wrong value (`elements = -4`) is named by its key, which the TOML
            // parser's message leaves out.
            message: match start.and_then(|s| key_at(text, s)) {
                Some(key) if !message.contains(&key) => format!("{key}: {message}"),
                _ => message,
            },
        }
    })
}

/// Parses and validates the TOML text of a robot file.
pub fn parse_robot(text: &str) -> Result<Robot<f64>, RobotFileError> {
    RobotFile::parse(text)?.to_robot()
}

/// The built-in robot (`Robot::paper()`) as a commented robot file, with the reasoning
/// behind its assumed linear density.
pub fn default_robot_toml() -> String {
    let mut out = String::from(DEFAULT_HEADER);
    out.push_str(&RobotFile::from_robot(&Robot::paper()).to_toml_string());
    out
}

const DEFAULT_HEADER: &str = "\
# The built-in robot of ancf: the two-section pneumatic arm of the paper
# \"Kinematic Modeling and Control of Variable Curvature Soft Continuum Robots\".
# Each section: 0.1528 m of flexible length (4 x 3.82 cm; 0.175 m with its end
# plates), two chambers fed one at a time, 200 kPa at most; hanging down.
#
# linear_density_kg_m is an assumption: the paper gives no density. 0.5 kg/m for
# both sections, because
# - the cross-section (two fibre-reinforced silicone tubes of outer radius 9 mm
#   around 6 mm chambers, plus the flat encapsulation and the middle layer) holds
#   roughly 3-4 cm² of silicone at about 1.1 g/cm³, i.e. 0.4-0.5 kg/m;
# - fitting the paper's identification test of section 2 (-44.7 mm under 50 g at
#   EI = 0.0184) with this model gives 0.47 kg/m, consistent with the geometry;
# - the same fit for section 1 (-47.4 mm under 30 g at EI = 0.0231) gives
#   1.26 kg/m, more than a solid silicone block of the section's 36 x 18 mm
#   envelope (about 0.7 kg/m), so that figure cannot be a density and is not used.
# Change it per section below if you know better.
#
# Units are in the key names. Use this file with `ancf forward --robot FILE`.
# gravity_m_s2 and the [base] table may be left out: they then default to
# 9.81 m/s² and angle_deg = -90 (hanging down), offset_m = 0.

";

fn ordinal_place(i: usize) -> &'static str {
    if i == 0 {
        "at the base"
    } else {
        "next outward"
    }
}

/// Rust's shortest round-trip float form, made valid TOML (`1e-6` and `2.0` both are).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else if v.is_nan() {
        "nan".into()
    } else if v > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// Degrees to radians, exact for multiples of 90° (`-90` gives exactly `-π/2`, as the core).
pub fn deg_to_rad(deg: f64) -> f64 {
    deg / 180.0 * PI
}

/// Radians to degrees, the inverse of [`deg_to_rad`] (exact for multiples of π/2).
pub fn rad_to_deg(rad: f64) -> f64 {
    rad / PI * 180.0
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The key of the `key = value` line that holds byte `offset`, when the offset is in its
/// value, as the range checks name it: `section 2: length_m`, `[base] angle_deg`,
/// `gravity_m_s2`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let (key, _) = before[start..].split_once('=')?;
    let key = key.trim().trim_matches('"');
    if key.is_empty() || key.starts_with('#') {
        return None;
    }
    // The table the line is in: the last header above it.
    let header = before[..start]
        .lines()
        .map(str::trim)
        .rfind(|l| l.starts_with('['));
    Some(match header {
        Some("[[section]]") => {
            let n = before[..start]
                .lines()
                .filter(|l| l.trim() == "[[section]]")
                .count();
            format!("section {n}: {key}")
        }
        Some(h) => format!("{h} {key}"),
        None => key.to_string(),
    })
}

/// The parser's message in the file's words: no Rust type names.
fn plain(message: &str) -> String {
    one_line(message)
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number, not negative")
        .replace("expected a sequence", "expected a list")
}

impl RobotFile {
    /// A robot description given as another serde value (a Python dict as JSON), with the
    /// errors of a file: the wrong value named by its key (`section 2: length_m: invalid
    /// type: …`), which the value's own deserialiser does not do. `None` when the value has
    /// no TOML form (a null).
    pub fn from_serializable<T: Serialize>(value: &T) -> Option<Result<Self, RobotFileError>> {
        let text = toml::to_string(value).ok()?;
        Some(Self::parse(&text).map_err(|e| match e {
            // Lines of a text the user never saw mean nothing.
            RobotFileError::Parse { path, message, .. } => RobotFileError::Parse {
                path,
                position: None,
                message,
            },
            other => other,
        }))
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips() {
        let text = default_robot_toml();
        assert_eq!(parse_robot(&text).unwrap(), Robot::<f64>::paper());
    }

    #[test]
    fn degrees_are_exact_for_right_angles() {
        assert_eq!(deg_to_rad(-90.0), -std::f64::consts::FRAC_PI_2);
        assert_eq!(rad_to_deg(-std::f64::consts::FRAC_PI_2), -90.0);
    }

    #[test]
    fn unknown_key_is_refused_with_position() {
        let mut text = default_robot_toml();
        text.push_str("lenght_m = 3.0\n");
        let e = RobotFile::parse(&text).unwrap_err().to_string();
        assert!(e.contains("lenght_m"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn defaults_apply() {
        let f = RobotFile::parse(
            "[[section]]\nlength_m = 0.1\nelements = 2\nei_n_m2 = 0.02\n\
             linear_density_kg_m = 0.5\nchamber_coefficients_m3 = [1e-6]\nmax_pressure_kpa = 100\n",
        );
        // An integer where a float is expected is accepted by TOML-to-f64 deserialisation.
        let f = f.unwrap();
        assert_eq!(f.gravity_m_s2, 9.81);
        assert_eq!(f.base, BaseFile::default());
        let r = f.to_robot().unwrap();
        assert_eq!(r.sections()[0].chambers, 1);
        assert_eq!(r.sections()[0].max_pressure_pa, 100e3);
    }

    #[test]
    fn formulation_round_trips_and_is_left_out_at_its_default() {
        let text = default_robot_toml();
        assert!(!text.contains("formulation"), "{text}");
        let accurate = Robot::<f64>::paper().with_formulation(Formulation::Accurate);
        let file = RobotFile::from_robot(&accurate);
        assert_eq!(file.formulation.as_deref(), Some("accurate"));
        let text = file.to_toml_string();
        assert!(text.contains("formulation = \"accurate\""), "{text}");
        assert!(text.contains("EA = 3000"), "{text}");
        assert_eq!(parse_robot(&text).unwrap(), accurate);
        let paper = text.replace("\"accurate\"", "\"paper\"");
        assert_eq!(parse_robot(&paper).unwrap(), Robot::<f64>::paper());
    }

    #[test]
    fn unknown_formulation_is_one_line_naming_key_and_file() {
        let dir = std::env::temp_dir().join(format!("ancf-formulation-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("robot.toml");
        let text = format!("formulation = \"exact\"\n{}", default_robot_toml());
        std::fs::write(&path, text).unwrap();
        let e = load(&path).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(
            e,
            format!(
                "{}: formulation must be \"paper\" (the default) or \"accurate\"",
                path.display()
            )
        );
    }

    #[test]
    fn core_errors_name_the_key() {
        let mut f = RobotFile::from_robot(&Robot::paper());
        f.sections[1].ei_n_m2 = -1.0;
        let e = f.to_robot().unwrap_err().to_string();
        assert!(e.contains("section 2") && e.contains("ei_n_m2"), "{e}");
        f.sections[1].ei_n_m2 = 0.01;
        f.sections[0].chamber_coefficients_m3 = vec![1e-6, -1e-6, 1e-6];
        let e = f.to_robot().unwrap_err().to_string();
        assert!(e.contains("chamber_coefficients_m3"), "{e}");
    }

    #[test]
    fn plates_and_chamber_curves_round_trip_and_defaults_are_left_out() {
        let paper = RobotFile::from_robot(&Robot::paper());
        assert!(!paper.to_toml_string().contains("plate_"));
        assert!(!paper.to_toml_string().contains("quadratic"));
        let mut f = paper.clone();
        f.sections[0].plate_length_m = 0.011;
        f.sections[1].plate_mass_kg = 0.01;
        f.sections[1].chamber_quadratic_m3_per_kpa = vec![-1e-9, 1e-9];
        f.sections[1].chamber_cubic_m3_per_kpa2 = vec![1e-12, 0.0];
        f.sections[0].ei_per_kpa_n_m2 = 3e-5;
        let text = f.to_toml_string();
        let back = RobotFile::parse(&text).unwrap();
        assert_eq!(back, f);
        let robot = back.to_robot().unwrap();
        assert_eq!(robot.sections()[0].plate_length_m, 0.011);
        assert_eq!(robot.sections()[1].chamber_cubic_m3_per_kpa2, [1e-12, 0.0]);
        assert_eq!(RobotFile::from_robot(&robot), f);
    }

    #[test]
    fn bad_plates_and_curves_name_the_key_and_the_file() {
        let dir = std::env::temp_dir().join(format!("ancf-robot-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        type Edit = fn(&mut SectionFile);
        let cases: [(&str, Edit); 6] = [
            // EI = 0.0231 − 2e-4 · 200 < 0 at the limit.
            ("ei_per_kpa_n_m2", |s| s.ei_per_kpa_n_m2 = -2e-4),
            ("plate_length_m", |s| s.plate_length_m = -0.01),
            ("plate_mass_kg", |s| s.plate_mass_kg = -1.0),
            // 1000·p·(1.23e-6 − 1e-8·p): the slope changes sign at 61.5 kPa.
            ("chamber_quadratic_m3_per_kpa", |s| {
                s.chamber_quadratic_m3_per_kpa = vec![-1e-8, 0.0]
            }),
            // S + 2Qp + 3Cp² < 0 in the middle of the range, positive at both ends.
            ("chamber_cubic_m3_per_kpa2", |s| {
                s.chamber_quadratic_m3_per_kpa = vec![-3e-8, 0.0];
                s.chamber_cubic_m3_per_kpa2 = vec![1e-10, 0.0];
            }),
            ("chamber_cubic_m3_per_kpa2", |s| {
                s.chamber_cubic_m3_per_kpa2 = vec![0.0, 0.0, 1.0]
            }),
        ];
        for (k, (key, edit)) in cases.iter().enumerate() {
            let mut f = RobotFile::from_robot(&Robot::paper());
            edit(&mut f.sections[0]);
            let path = dir.join(format!("bad{k}.toml"));
            std::fs::write(&path, f.to_toml_string()).unwrap();
            let e = load(&path).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("section 1"), "{key}: {e}");
            assert!(
                e.contains(&format!("bad{k}.toml")) && !e.contains('\n'),
                "{e}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
