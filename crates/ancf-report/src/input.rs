//! Checks of the inputs every command shares, in the words of the front end that asked.
//!
//! A message names the input the user wrote: `--payload-kg` on the command line,
//! `payload_kg` in Python. Requests carry their front end's [`Names`]; the checks are the
//! same.

use crate::error::{Error, Result};

/// How a front end names its inputs in messages.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Names {
    /// Keyword arguments and JSON keys: `payload_kg` (Python).
    #[default]
    Keys,
    /// Command-line flags: `--payload-kg` (the CLI).
    Flags,
}

impl Names {
    /// The name of the input `key` (a key such as `payload_kg`).
    pub fn of(self, key: &str) -> String {
        match self {
            Names::Keys => key.to_string(),
            Names::Flags => format!("--{}", key.replace('_', "-")),
        }
    }
}

/// Heaviest payload, kg: far beyond any soft robot's, and below the masses whose weight
/// overflows the solver's tolerances (1e308 kg was called "buckling").
pub const MAX_PAYLOAD_KG: f64 = 100.0;

/// Refuses a payload that is not a finite, non-negative mass up to [`MAX_PAYLOAD_KG`].
pub fn check_payload(payload_kg: f64, names: Names) -> Result<()> {
    if payload_kg > MAX_PAYLOAD_KG && payload_kg.is_finite() {
        return Err(Error::invalid(format!(
            "{} must be at most {MAX_PAYLOAD_KG} kg (got {})",
            names.of("payload_kg"),
            num(payload_kg)
        )));
    }
    if payload_kg.is_finite() && payload_kg >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(format!(
            "{} must be a finite mass, not negative (got {payload_kg})",
            names.of("payload_kg")
        )))
    }
}

/// Refuses a list input (one value per section) with a NaN or infinite value.
pub fn check_finite(key: &str, values: &[f64], names: Names) -> Result<()> {
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((i, v)) => Err(Error::invalid(format!(
            "{}: section {}: {v} is not a finite number",
            names.of(key),
            i + 1
        ))),
        None => Ok(()),
    }
}

/// A number for a message: shortest round-trip form (enough digits to tell `200.0000001`
/// from `200`), with an exponent when very large or small (never 309 digits).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Signed pressures in kPa checked against the robot before any conversion: finite and
/// within each section's limit, the value printed as given. `Pa` from a huge kPa value would
/// overflow to infinity and be called "not finite"; a limit printed with one decimal would
/// say `200.0` exceeds `200.0`.
pub fn check_pressures_kpa(robot: &ancf_core::Robot<f64>, kpa: &[f64]) -> Result<()> {
    for (i, (&p, s)) in kpa.iter().zip(robot.sections()).enumerate() {
        let section = i + 1;
        if !p.is_finite() {
            return Err(Error::invalid(format!(
                "section {section}: the pressure is not a finite number (got {p} kPa)"
            )));
        }
        let limit_kpa = s.max_pressure_pa / 1e3;
        if p.abs() > limit_kpa {
            return Err(Error::invalid(format!(
                "section {section}: |{} kPa| exceeds the section's limit of {} kPa",
                num(p.abs()),
                num(limit_kpa)
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_have_enough_digits_and_never_309() {
        assert_eq!(num(200.0000001), "200.0000001");
        assert_eq!(num(200.0), "200");
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(-2.5e-9), "-2.5e-9");
        assert_eq!(num(0.0), "0");
    }

    #[test]
    fn names_are_spelled_as_the_front_end_takes_them() {
        assert_eq!(Names::Keys.of("payload_kg"), "payload_kg");
        assert_eq!(Names::Flags.of("base_angle_deg"), "--base-angle-deg");
        let e = check_payload(-0.1, Names::Flags).unwrap_err();
        assert_eq!(
            e.message,
            "--payload-kg must be a finite mass, not negative (got -0.1)"
        );
        let e = check_finite("torques_n_m", &[0.1, f64::INFINITY], Names::Keys).unwrap_err();
        assert_eq!(
            e.message,
            "torques_n_m: section 2: inf is not a finite number"
        );
    }
}
