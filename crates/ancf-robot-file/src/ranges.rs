//! Physical ranges of a robot file's values, checked before the core sees them: a value far
//! outside them is a typo or a unit slip (1e6°, a length in mm, 1e-300 N·m²), and the core
//! would otherwise fail later with a message about something else (buckling, node counts).

use crate::{RobotFile, RobotFileError};

/// `value` of `key` within `[lo, hi]` (and finite), else a message naming the key, its unit
/// and the range.
fn within(key: &str, value: f64, lo: f64, hi: f64, why: &str) -> Result<(), String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!(
            "{key} = {value} is outside {lo:e} to {hi:e} ({why})"
        ))
    }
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
        for (i, s) in self.sections.iter().enumerate() {
            let at = |key: &str| format!("section {}: {key}", i + 1);
            within(&at("length_m"), s.length_m, 1e-4, 100.0, "m")?;
            within(&at("ei_n_m2"), s.ei_n_m2, 1e-9, 1e9, "N·m²")?;
            within(
                &at("linear_density_kg_m"),
                s.linear_density_kg_m,
                0.0,
                1e3,
                "kg/m",
            )?;
            within(
                &at("max_pressure_kpa"),
                s.max_pressure_kpa,
                1e-3,
                1e5,
                "kPa",
            )?;
            if let (Some(ea), true) = (s.ea_n, s.elements > 0) {
                // Relative to the core's default 700 EI / l²: far above, the penalty
                // locks the elements; far below, the backbone stretches like rubber.
                let l = s.length_m / s.elements as f64;
                let default = 700.0 * s.ei_n_m2 / (l * l);
                within(
                    &at("ea_n"),
                    ea,
                    default * 1e-3,
                    default * 1e4,
                    "N; 1e-3 to 1e4 times the default 700 EI / l²",
                )?;
            }
            for (j, c) in s.chamber_coefficients_m3.iter().enumerate() {
                within(
                    &at(&format!("chamber_coefficients_m3[{j}]")),
                    c.abs(),
                    0.0,
                    1e-2,
                    "m³ (torque per pressure), sign aside",
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{default_robot_toml, parse_robot};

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
