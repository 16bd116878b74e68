//! Physical ranges of a robot file's values, checked before the core sees them: a value far
//! outside them is a typo or a unit slip (1e6°, a length in mm, 1e-300 N·m²), and the core
//! would otherwise fail later with a message about something else (buckling, node counts).

use ancf_core::DEFAULT_NODE_CAPACITY;

use crate::{RobotFile, RobotFileError};

/// Nodes a robot file's robot may have: the node capacity of the solver every command and
/// the Python module use (`ancf_core::DEFAULT_NODE_CAPACITY`), `1 + Σ elements`.
pub const MAX_NODES: usize = DEFAULT_NODE_CAPACITY;

/// The range of `max_pressure_kpa`, kPa: a millipascal-scale limit or one above 100 MPa is a
/// unit slip.
pub const MAX_PRESSURE_KPA_RANGE: (f64, f64) = (1e-3, 1e5);
/// The range of `linear_density_kg_m`, kg/m.
pub const LINEAR_DENSITY_KG_M_RANGE: (f64, f64) = (0.0, 1e3);
/// The range of `ea_n` relative to the core's default `700 EI / l²`: far above, the penalty
/// locks the elements; far below, the backbone stretches like rubber.
pub const EA_FACTOR_RANGE: (f64, f64) = (1e-3, 1e4);
/// The largest chamber torque per pressure, m³ (`|S_j|`, and the curve terms' share of it at
/// the pressure limit).
pub const MAX_CHAMBER_COEFFICIENT_M3: f64 = 1e-2;

/// A value for a message: plain decimals in the usual range, else exponent form (never 309
/// digits).
pub(crate) fn show(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `value` of `key` within `[lo, hi]` (and finite), else a message naming the key, its unit
/// and the range.
fn within(key: &str, value: f64, lo: f64, hi: f64, why: &str) -> Result<(), String> {
    if !value.is_finite() {
        Err(format!("{key} = {value} is not a finite number ({why})"))
    } else if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!(
            "{key} = {} is outside {} to {} ({why})",
            show(value),
            show(lo),
            show(hi)
        ))
    }
}

/// The default axial rigidity `700 EI / l²` of a section, N (`l` its element length).
pub fn default_ea_n(length_m: f64, elements: usize, ei_n_m2: f64) -> f64 {
    let l = length_m / elements.max(1) as f64;
    ancf_core::DEFAULT_EA_FACTOR * ei_n_m2 / (l * l)
}

impl RobotFile {
    /// Refuses values outside their physical ranges.
    pub(crate) fn check_ranges(&self) -> Result<(), RobotFileError> {
        self.ranges().map_err(|message| RobotFileError::Parse {
            path: None,
            position: None,
            message,
        })
    }

    fn ranges(&self) -> Result<(), String> {
        within(
            "gravity_m_s2",
            self.gravity_m_s2,
            0.0,
            100.0,
            "m/s², 9.81 on Earth",
        )?;
        within(
            "[base] angle_deg",
            self.base.angle_deg,
            -360.0,
            360.0,
            "degrees, one turn either way",
        )?;
        within("[base] offset_m", self.base.offset_m, 0.0, 100.0, "m")?;
        let nodes = 1 + self.sections.iter().map(|s| s.elements).sum::<usize>();
        let mut so_far = 1;
        for (i, s) in self.sections.iter().enumerate() {
            let at = |key: &str| format!("section {}: {key}", i + 1);
            so_far += s.elements;
            // The real bound is the solver's node count (checked here, before any solve);
            // the section that crosses it is named.
            if s.elements == 0 || (nodes > MAX_NODES && so_far > MAX_NODES) {
                return Err(format!(
                    "{} = {}: the robot needs {nodes} nodes but the solver has room for {MAX_NODES} (1 + the elements of all sections); use 1 to {} elements in all sections together",
                    at("elements"),
                    s.elements,
                    MAX_NODES - 1
                ));
            }
            within(&at("length_m"), s.length_m, 1e-4, 100.0, "m")?;
            within(&at("ei_n_m2"), s.ei_n_m2, 1e-9, 1e9, "N·m²")?;
            let (lo, hi) = LINEAR_DENSITY_KG_M_RANGE;
            within(
                &at("linear_density_kg_m"),
                s.linear_density_kg_m,
                lo,
                hi,
                "kg/m",
            )?;
            let (lo, hi) = MAX_PRESSURE_KPA_RANGE;
            within(&at("max_pressure_kpa"), s.max_pressure_kpa, lo, hi, "kPa")?;
            if let Some(ea) = s.ea_n {
                let default = default_ea_n(s.length_m, s.elements, s.ei_n_m2);
                within(
                    &at("ea_n"),
                    ea,
                    default * EA_FACTOR_RANGE.0,
                    default * EA_FACTOR_RANGE.1,
                    "N; 1e-3 to 1e4 times the default 700 EI / l²",
                )?;
            }
            let max_s = MAX_CHAMBER_COEFFICIENT_M3;
            for (j, c) in s.chamber_coefficients_m3.iter().enumerate() {
                let key = at(&format!("chamber_coefficients_m3[{j}]"));
                within(&key, *c, -max_s, max_s, "m³, torque per pressure")?;
                // A coefficient whose torque at the limit is below 1e-9 N·m bends nothing:
                // a unit slip (or a placeholder), and inverse solves would need infinite
                // pressures.
                if c.abs() * s.max_pressure_kpa * 1e3 < 1e-9 {
                    return Err(format!(
                        "{key} = {} is too small: at max_pressure_kpa it gives {} N·m of torque, nothing that bends a section (m³, torque per pressure)",
                        show(*c),
                        show(c.abs() * s.max_pressure_kpa * 1e3)
                    ));
                }
            }
            // The curve terms' share of the torque per pressure at the limit is bounded like
            // S itself (their shape, a torque growing with pressure, is the core's check).
            let p = s.max_pressure_kpa;
            for (name, terms, power) in [
                (
                    "chamber_quadratic_m3_per_kpa",
                    &s.chamber_quadratic_m3_per_kpa,
                    1,
                ),
                ("chamber_cubic_m3_per_kpa2", &s.chamber_cubic_m3_per_kpa2, 2),
            ] {
                let unit = if power == 1 { "m³/kPa" } else { "m³/kPa²" };
                for (j, q) in terms.iter().enumerate() {
                    let bound = max_s / p.powi(power);
                    within(
                        &at(&format!("{name}[{j}]")),
                        *q,
                        -bound,
                        bound,
                        &format!("{unit}; times max_pressure_kpa^{power} at most 1e-2 m³"),
                    )?;
                }
            }
            within(&at("plate_length_m"), s.plate_length_m, 0.0, 100.0, "m")?;
            within(&at("plate_mass_kg"), s.plate_mass_kg, 0.0, 100.0, "kg")?;
            // EI may grow (or shrink, down to the core's positive-EI check) with pressure by
            // at most the range of EI itself over the pressure range.
            let k_max = 1e9 / p;
            within(
                &at("ei_per_kpa_n_m2"),
                s.ei_per_kpa_n_m2,
                -k_max,
                k_max,
                "N·m²/kPa; times max_pressure_kpa at most 1e9 N·m²",
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{default_robot_toml, parse_robot};

    #[test]
    fn show_never_prints_hundreds_of_digits() {
        assert_eq!(super::show(1e308), "1e308");
        assert_eq!(super::show(-90.0), "-90");
        assert_eq!(super::show(1e-300), "1e-300");
    }

    #[test]
    fn absurd_values_are_refused_naming_the_key() {
        let text = default_robot_toml();
        assert!(parse_robot(&text).is_ok());
        for (from, to, key) in [
            ("angle_deg = -90.0", "angle_deg = 1000000.0", "angle_deg"),
            (
                "gravity_m_s2 = 9.81",
                "gravity_m_s2 = 1e300",
                "gravity_m_s2",
            ),
            ("ei_n_m2 = 0.0231", "ei_n_m2 = 1e-300", "section 1: ei_n_m2"),
            (
                "length_m = 0.1528",
                "length_m = 1e308",
                "section 1: length_m",
            ),
            ("# ea_n = 11081.1", "ea_n = 1e15", "section 1: ea_n"),
        ] {
            assert!(text.contains(from), "{from}");
            let e = parse_robot(&text.replacen(from, to, 1))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key) && e.contains("outside"), "{e}");
        }
    }
}
