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
///
/// An error names the key it is about (`section[1].length_m`) and says what was expected in
/// plain words (a number, a whole number, a list, a dict), not in Rust's type names.
pub fn robot_from_value(value: serde_json::Value) -> Result<Robot<f64>> {
    // serde reads a list as a struct's fields in order (`base = [1, 2]` would be an angle
    // and an offset): the tables of a description must be dicts.
    let kind = |v: &serde_json::Value| match v {
        serde_json::Value::Array(_) => "a list",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Null => "None",
        serde_json::Value::Object(_) => "a dict",
    };
    let not_dict = |at: String, v: &serde_json::Value| {
        Error::invalid(format!(
            "robot description: {at}: expected a dict, got {}",
            kind(v)
        ))
    };
    if !value.is_object() {
        return Err(Error::invalid(format!(
            "robot description: expected a dict, got {}",
            kind(&value)
        )));
    }
    if let Some(b) = value.get("base").filter(|b| !b.is_object()) {
        return Err(not_dict("base".into(), b));
    }
    if let Some(serde_json::Value::Array(sections)) = value.get("section") {
        if let Some((i, s)) = sections.iter().enumerate().find(|(_, s)| !s.is_object()) {
            return Err(not_dict(format!("section[{i}]"), s));
        }
    }
    let file: RobotFile = serde_path_to_error::deserialize(value).map_err(|e| {
        let msg = plain_words(&e.inner().to_string());
        let path = e.path().to_string();
        Error::invalid(if path == "." || path.is_empty() {
            format!("robot description: {msg}")
        } else {
            format!("robot description: {path}: {msg}")
        })
    })?;
    Ok(file.to_robot()?)
}

/// A serde message in the words of a robot description: keys rather than fields, lists and
/// dicts rather than sequences, maps and structs, numbers rather than `f64`.
fn plain_words(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    for (i, word) in msg.split(' ').enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let (core, tail) = match word.find([',', ';']) {
            Some(k) => word.split_at(k),
            None => (word, ""),
        };
        let plain = match core {
            "f64" | "f32" => "a number",
            "usize" | "u8" | "u16" | "u32" | "u64" | "u128" => "a whole number (0 or more)",
            "isize" | "i8" | "i16" | "i32" | "i64" | "i128" => "a whole number",
            "field" => "key",
            "fields" => "keys",
            "sequence" => "list",
            "map" => "dict",
            "floating" => "floating-point",
            other => other,
        };
        out.push_str(plain);
        out.push_str(tail);
    }
    // `struct SectionFile` (a Rust type name) is a dict of the description.
    let mut s = out.replace("floating-point point", "number");
    while let Some(k) = s.find("struct ") {
        let end = s[k + 7..]
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .map_or(s.len(), |e| k + 7 + e);
        s.replace_range(k..end, "dict");
    }
    s.replace("expected dict", "expected a dict")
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
    fn description_errors_name_the_key_in_plain_words() {
        let v = robot_to_value(&Robot::paper());
        let e = |f: &dyn Fn(&mut serde_json::Value)| {
            let mut bad = v.clone();
            f(&mut bad);
            robot_from_value(bad).unwrap_err().message
        };
        let m = e(&|b| b["section"][1]["length_m"] = "0.1".into());
        assert!(
            m.contains("section[1].length_m") && m.contains("expected a number"),
            "{m}"
        );
        let m = e(&|b| b["section"][0]["elements"] = 2.5.into());
        assert!(
            m.contains("section[0].elements") && m.contains("a whole number"),
            "{m}"
        );
        let m = e(&|b| {
            b["section"][0].as_object_mut().unwrap().remove("elements");
        });
        assert!(
            m.contains("section[0]") && m.contains("missing key `elements`"),
            "{m}"
        );
        let m = e(&|b| b["section"] = serde_json::json!({"a": 1}));
        assert!(m.contains("section") && m.contains("list"), "{m}");
        let m = e(&|b| b["base"] = serde_json::json!([1, 2]));
        assert!(m.contains("base") && m.contains("a dict"), "{m}");
        for m in [
            e(&|b| b["section"][1]["length_m"] = "0.1".into()),
            e(&|b| b["section"][0]["elements"] = (-1).into()),
            e(&|b| b["base"] = serde_json::json!([1, 2])),
            e(&|b| b["gravity_m_s2"] = serde_json::json!({})),
        ] {
            for rust in ["f64", "usize", "u32", "struct", "sequence", "File", "field"] {
                assert!(!m.contains(rust), "{m:?} says {rust:?}");
            }
        }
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
