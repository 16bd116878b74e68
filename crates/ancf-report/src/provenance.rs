//! The first line of a pressure file: which robot, base angle and payload its pressures were
//! computed for, so that `replay` and `send` can refuse a file meant for another setup.
//!
//! `# ancf track: robot=<built-in|file name> robot_sha256=<hex> base_angle_deg=<a>
//! payload_kg=<m>`. The hash is of the parsed robot written canonically (its robot file
//! text, base angle set to 0, so that the robot and the base angle are compared apart).

use ancf_core::Robot;
use ancf_robot_file::RobotFile;

use crate::error::{Error, Result};
use crate::robot::BUILT_IN_ROBOT;
use sha2::{Digest, Sha256};

/// What starts the line.
pub const PREFIX: &str = "# ancf track:";

/// The setup a pressure file was computed for.
#[derive(Clone, Debug, PartialEq)]
pub struct Provenance {
    /// `built-in` or the robot file as given.
    pub robot: String,
    /// SHA-256 of the robot's canonical file text (base angle 0), hex.
    pub robot_sha256: String,
    /// Base angle, degrees.
    pub base_angle_deg: f64,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
}

/// The hash of a robot, independent of its base angle and of how its file was written.
pub fn robot_sha256(robot: &Robot<f64>) -> String {
    let level = robot.with_base_angle_rad(0.0).unwrap_or(*robot);
    let digest = Sha256::digest(RobotFile::from_robot(&level).to_toml_string().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

impl Provenance {
    /// Of `robot` (its base angle applied) loaded as `robot_label`.
    pub fn of(robot_label: &str, robot: &Robot<f64>, payload_kg: f64) -> Self {
        Provenance {
            robot: if robot_label == BUILT_IN_ROBOT {
                "built-in".into()
            } else {
                robot_label.into()
            },
            robot_sha256: robot_sha256(robot),
            base_angle_deg: robot.base().angle_rad.to_degrees(),
            payload_kg,
        }
    }

    /// The line, with its newline.
    pub fn line(&self) -> String {
        format!(
            "{PREFIX} robot={} robot_sha256={} base_angle_deg={} payload_kg={}\n",
            self.robot, self.robot_sha256, self.base_angle_deg, self.payload_kg
        )
    }

    /// The provenance in `line` (the file's first line): `None` if it is not such a line,
    /// an error if it is one but malformed.
    pub fn parse(line: &str, label: &str) -> Option<Result<Self>> {
        let rest = line.trim().strip_prefix(PREFIX)?;
        let bad = |what: &str| {
            Error::invalid(format!(
                "{label}:1: the `{PREFIX}` line {what} (expected robot=… robot_sha256=… base_angle_deg=… payload_kg=…)"
            ))
        };
        // The robot's file name may hold spaces: split at the later keys.
        let parse = || -> Result<Self> {
            let (rest, payload) = rest
                .rsplit_once(" payload_kg=")
                .ok_or_else(|| bad("has no payload_kg"))?;
            let (rest, angle) = rest
                .rsplit_once(" base_angle_deg=")
                .ok_or_else(|| bad("has no base_angle_deg"))?;
            let (robot, hash) = rest
                .rsplit_once(" robot_sha256=")
                .ok_or_else(|| bad("has no robot_sha256"))?;
            let robot = robot
                .trim()
                .strip_prefix("robot=")
                .ok_or_else(|| bad("has no robot"))?;
            let number = |s: &str, key: &str| -> Result<f64> {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(&format!("has a bad {key} ({s:?})")))
            };
            let hash = hash.trim();
            if hash.len() != 64 || !hash.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(bad("has a bad robot_sha256"));
            }
            Ok(Provenance {
                robot: robot.to_string(),
                robot_sha256: hash.to_ascii_lowercase(),
                base_angle_deg: number(angle, "base_angle_deg")?,
                payload_kg: number(payload, "payload_kg")?,
            })
        };
        Some(parse())
    }

    /// How `self` (the file's) differs from `ours` (this run's robot and base angle), if it
    /// does: one sentence for the error.
    pub fn mismatch(&self, ours: &Provenance) -> Option<String> {
        let mut why = Vec::new();
        if self.robot_sha256 != ours.robot_sha256 {
            why.push(format!(
                "robot {} (sha256 {}…), not {} (sha256 {}…)",
                self.robot,
                &self.robot_sha256[..12],
                ours.robot,
                &ours.robot_sha256[..12]
            ));
        }
        // Both are written in shortest round-trip form: equal angles compare exactly; a
        // tolerance absorbs a degree↔radian round trip.
        if (self.base_angle_deg - ours.base_angle_deg).abs() > 1e-9 {
            why.push(format!(
                "base angle {}°, not {}°",
                self.base_angle_deg, ours.base_angle_deg
            ));
        }
        (!why.is_empty()).then(|| why.join(" and "))
    }
}

/// Checks a pressure file's first line against this run's setup: an error on a mismatch
/// unless `allow_mismatch` (named `allow_flag` in the message); a one-line note for a file
/// without the line (hand-written or older), or for an allowed mismatch.
pub fn check(
    table: &crate::csv::Table,
    ours: &Provenance,
    allow_mismatch: bool,
    allow_flag: &str,
) -> Result<Option<String>> {
    let label = &table.label;
    let Some(theirs) = table
        .first_comment
        .as_deref()
        .and_then(|l| Provenance::parse(l, label))
    else {
        return Ok(Some(format!(
            "note: {label} has no `{PREFIX}` line, so whether its pressures were computed for this robot and base angle cannot be checked"
        )));
    };
    let theirs = theirs.map_err(|e| {
        // A spatial track's line (no hash): say which robot it is for.
        match table
            .first_comment
            .as_deref()
            .and_then(crate::spatial_replay::spatial_track_origin)
        {
            Some((robot, _)) => Error::invalid(format!(
                "{label} was computed by ancf track for the spatial robot {robot}: give that robot file (dimensions = 3) as --robot"
            )),
            None => e,
        }
    })?;
    match theirs.mismatch(ours) {
        None => Ok(None),
        Some(why) if allow_mismatch => Ok(Some(format!(
            "warning: {label} was computed for {why} ({allow_flag})"
        ))),
        Some(why) => Err(Error::invalid(format!(
            "{label} was computed for {why}: give the robot and base angle it was computed for, or {allow_flag} to use it anyway"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_round_trips_and_mismatches_are_named() {
        let paper = Robot::paper();
        let p = Provenance::of(BUILT_IN_ROBOT, &paper, 0.03);
        assert!(p
            .line()
            .starts_with("# ancf track: robot=built-in robot_sha256="));
        let back = Provenance::parse(&p.line(), "f").unwrap().unwrap();
        assert_eq!(back, p);
        assert_eq!(p.mismatch(&back), None);
        // The hash does not depend on the base angle, the angle is compared apart.
        let level = paper.with_base_angle_rad(0.0).unwrap();
        let q = Provenance::of("my robot.toml", &level, 0.0);
        assert_eq!(q.robot_sha256, p.robot_sha256);
        let back = Provenance::parse(&q.line(), "f").unwrap().unwrap();
        assert_eq!(back.robot, "my robot.toml");
        assert_eq!(p.mismatch(&q).unwrap(), "base angle -90°, not 0°");
        let other = paper.with_base_angle_rad(0.3).unwrap();
        assert_eq!(robot_sha256(&other), p.robot_sha256);
        // Another robot: another hash (an independent change: one section's limit).
        let text = ancf_robot_file::default_robot_toml().replacen(
            "max_pressure_kpa = 200.0",
            "max_pressure_kpa = 150.0",
            1,
        );
        let changed = ancf_robot_file::parse_robot(&text).unwrap();
        assert_ne!(changed, paper);
        assert_ne!(robot_sha256(&changed), p.robot_sha256);
        assert!(Provenance::parse("# a comment", "f").is_none());
        let e = Provenance::parse("# ancf track: robot=x", "f")
            .unwrap()
            .unwrap_err();
        assert!(e.message.contains("f:1:"), "{e}");
    }
}
