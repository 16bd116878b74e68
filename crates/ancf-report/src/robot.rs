//! Where a robot comes from: a robot file or the built-in one (with a label for reports), a
//! dict-like value with the robot file's keys, and the base angle a command replaces.

use std::path::Path;

use ancf_core::Robot;
use ancf_robot_file::{self as robot_file, deg_to_rad, RobotFile};

use crate::error::{Error, Result};
use crate::input::Names;

/// The label of the built-in robot in reports.
pub const BUILT_IN_ROBOT: &str = "built-in paper robot (`ancf robot --print-default`)";

/// A robot and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedRobot {
    /// The robot, as the file describes it.
    pub robot: Robot<f64>,
    /// The path as given, or [`BUILT_IN_ROBOT`].
    pub label: String,
}

/// The robot of a robot file, or the built-in robot of the paper without one.
pub fn load_robot(path: Option<&Path>) -> Result<LoadedRobot> {
    Ok(match path {
        Some(p) => LoadedRobot {
            robot: robot_file::load(p)?,
            label: p.display().to_string(),
        },
        None => LoadedRobot {
            robot: Robot::paper(),
            label: BUILT_IN_ROBOT.to_string(),
        },
    })
}

/// The robot with its base angle replaced (degrees), or as it is without one.
pub fn robot_with_base(
    robot: &Robot<f64>,
    base_angle_deg: Option<f64>,
    names: Names,
) -> Result<Robot<f64>> {
    match base_angle_deg {
        Some(deg) if !deg.is_finite() => Err(Error::invalid(format!(
            "{} must be finite (got {deg})",
            names.of("base_angle_deg")
        ))),
        // The robot file's range: beyond a turn either way the angle is a typo or radians
        // ×57 (and 1e308° has no meaningful sine).
        Some(deg) if deg.abs() > 360.0 => Err(Error::invalid(format!(
            "{} = {} is outside -360 to 360 (degrees, one turn either way)",
            names.of("base_angle_deg"),
            crate::input::num(deg)
        ))),
        Some(deg) => Ok(robot.with_base_angle_rad(deg_to_rad(deg))?),
        None => Ok(*robot),
    }
}

/// A robot described by the robot file's keys (the TOML file as a JSON-like value), with
/// unknown keys refused exactly as in a file.
pub fn robot_from_value(value: serde_json::Value) -> Result<Robot<f64>> {
    let file: RobotFile = match serde_json::from_value(value.clone()) {
        Ok(file) => file,
        // serde_json names no key: the same value read as a file's text does.
        Err(e) => {
            let message = match RobotFile::from_serializable(&value) {
                Some(Err(named)) => named.to_string(),
                _ => e.to_string(),
            };
            let message = message.strip_prefix("robot file: ").unwrap_or(&message);
            return Err(Error::invalid(format!("robot description: {message}")));
        }
    };
    Ok(file.to_robot()?)
}

/// The robot file's keys and values of a robot (kPa, degrees), as a JSON-like value.
pub fn robot_to_value(robot: &Robot<f64>) -> serde_json::Value {
    // A RobotFile holds only numbers, strings of keys and lists: serialising cannot fail.
    serde_json::to_value(RobotFile::from_robot(robot)).unwrap_or(serde_json::Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    #[test]
    fn robot_values_round_trip_and_refuse_unknown_keys() {
        let v = robot_to_value(&Robot::paper());
        assert_eq!(robot_from_value(v.clone()).unwrap(), Robot::paper());
        let mut bad = v.clone();
        bad["section"][0]["lenght_m"] = 0.1.into();
        let e = robot_from_value(bad).unwrap_err();
        assert!(e.message.contains("lenght_m"), "{e}");
        let mut bad = v;
        bad["section"][1]["ei_n_m2"] = (-1.0).into();
        let e = robot_from_value(bad).unwrap_err();
        assert!(
            e.message.contains("section 2") && e.message.contains("ei_n_m2"),
            "{e}"
        );
    }

    #[test]
    fn the_formulation_is_part_of_the_description() {
        let accurate = Robot::paper().with_formulation(ancf_core::Formulation::Accurate);
        let v = robot_to_value(&accurate);
        assert_eq!(v["formulation"], "accurate");
        assert_eq!(robot_from_value(v.clone()).unwrap(), accurate);
        assert!(robot_to_value(&Robot::paper()).get("formulation").is_none());
        let mut bad = v;
        bad["formulation"] = "exact".into();
        let e = robot_from_value(bad).unwrap_err();
        assert!(e.message.contains("formulation"), "{e}");
    }

    #[test]
    fn files_and_base_angles() {
        let built_in = load_robot(None).unwrap();
        assert_eq!(
            (built_in.robot, built_in.label.as_str()),
            (Robot::paper(), BUILT_IN_ROBOT)
        );
        let e = load_robot(Some(Path::new("/nonexistent/robot.toml"))).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
        let e = robot_with_base(&Robot::paper(), Some(f64::NAN), Names::Flags).unwrap_err();
        assert_eq!(e.message, "--base-angle-deg must be finite (got NaN)");
        let level = robot_with_base(&Robot::paper(), Some(0.0), Names::Keys).unwrap();
        assert_eq!(level.base().angle_rad, 0.0);
    }
}
