//! A trajectory file: tip targets in order, the input of `ancf track`.
//!
//! Columns `x_m`, `y_m`, optional `payload_kg` (an empty field means the default payload) and
//! optional `angle_deg` or `angle_rad` (the tip angle, for three-section robots); the format
//! is the one of [`crate::csv`].

use std::path::Path;

use crate::csv::{read_text, Row, Table, TRAJECTORY_HEADER};
use crate::error::{Error, Result};

/// One target of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// 1-based line in the file.
    pub line: usize,
    /// Target x, m.
    pub x_m: f64,
    /// Target y, m.
    pub y_m: f64,
    /// Target tip angle, rad (the `angle_deg` or `angle_rad` column; 3-section robots).
    pub angle_rad: Option<f64>,
    /// Payload of this point, kg (the `payload_kg` column; `None`: the default).
    pub payload_kg: Option<f64>,
}

/// Which column gave the tip angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    /// `angle_deg`
    Degrees,
    /// `angle_rad`
    Radians,
}

impl AngleUnit {
    /// The column name.
    pub fn column(self) -> &'static str {
        match self {
            AngleUnit::Degrees => "angle_deg",
            AngleUnit::Radians => "angle_rad",
        }
    }

    /// An angle in radians in this column's unit.
    pub fn from_rad(self, angle_rad: f64) -> f64 {
        match self {
            AngleUnit::Degrees => angle_rad.to_degrees(),
            AngleUnit::Radians => angle_rad,
        }
    }
}

/// A trajectory file: targets in order.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Where it came from, for messages.
    pub label: String,
    /// 1-based line of the header.
    pub header_line: usize,
    /// The targets.
    pub points: Vec<TrajectoryPoint>,
    /// The tip-angle column, if the file has one.
    pub angle: Option<AngleUnit>,
    /// Columns that `track` does not use (they are ignored; the caller may warn).
    pub ignored_columns: Vec<String>,
}

/// Columns of a trajectory file that `track` reads.
pub const TRAJECTORY_COLUMNS: [&str; 5] = ["x_m", "y_m", "payload_kg", "angle_deg", "angle_rad"];

impl Trajectory {
    /// Parses a trajectory, row by row (no table of the whole file is kept: a million
    /// points take their 48 bytes each and no more).
    pub fn parse(text: &str, label: &str) -> Result<Self> {
        let mut columns: Option<Columns> = None;
        let mut points = Vec::new();
        let header = Table::visit(text, label, TRAJECTORY_HEADER, |t, row| {
            let c = match &columns {
                Some(c) => c,
                None => columns.insert(Columns::of(t)?),
            };
            points.push(c.point(t, row)?);
            Ok(())
        })?;
        let columns = match columns {
            Some(c) => c,
            None => Columns::of(&header)?,
        };
        Trajectory::new(&header, &columns, points)
    }

    /// Reads and parses a trajectory file (`-`: standard input).
    pub fn read(path: &Path) -> Result<Self> {
        let (label, text) = read_text(path)?;
        Trajectory::parse(&text, &label)
    }

    /// The trajectory in a parsed table.
    pub fn from_table(t: &Table) -> Result<Self> {
        let columns = Columns::of(t)?;
        let points = t
            .rows
            .iter()
            .map(|row| columns.point(t, row))
            .collect::<Result<Vec<_>>>()?;
        Trajectory::new(t, &columns, points)
    }

    fn new(t: &Table, columns: &Columns, points: Vec<TrajectoryPoint>) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::invalid(format!(
                "{}: no points (only a header)",
                t.label
            )));
        }
        Ok(Trajectory {
            label: t.label.clone(),
            header_line: t.header_line,
            points,
            angle: columns.angle.map(|(_, u)| u),
            ignored_columns: t
                .columns
                .iter()
                .filter(|c| !TRAJECTORY_COLUMNS.contains(&c.as_str()))
                .cloned()
                .collect(),
        })
    }
}

/// Where a trajectory's columns are.
struct Columns {
    x: usize,
    y: usize,
    payload: Option<usize>,
    angle: Option<(usize, AngleUnit)>,
}

impl Columns {
    fn of(t: &Table) -> Result<Self> {
        let x = t.require("x_m")?;
        let y = t.require("y_m")?;
        let payload = t.column("payload_kg");
        let angle = match (t.column("angle_deg"), t.column("angle_rad")) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(format!(
                    "{}:{}: header: give the tip angle once, as angle_deg or angle_rad, not both",
                    t.label, t.header_line
                )))
            }
            (Some(c), None) => Some((c, AngleUnit::Degrees)),
            (None, Some(c)) => Some((c, AngleUnit::Radians)),
            (None, None) => None,
        };
        Ok(Columns {
            x,
            y,
            payload,
            angle,
        })
    }

    fn point(&self, t: &Table, row: &Row) -> Result<TrajectoryPoint> {
        let payload_kg = t.optional_payload(row, self.payload)?;
        let angle_rad = match self.angle {
            Some((c, unit)) => {
                let v = t.number(row, c)?;
                Some(match unit {
                    AngleUnit::Degrees => v.to_radians(),
                    AngleUnit::Radians => v,
                })
            }
            None => None,
        };
        Ok(TrajectoryPoint {
            line: row.line,
            x_m: t.number(row, self.x)?,
            y_m: t.number(row, self.y)?,
            angle_rad,
            payload_kg,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_parses_with_comments() {
        let t = Trajectory::parse(
            "# a comment\n\nx_m, y_m, payload_kg\n0.1,-0.2,\n  # more\n0.11,-0.21,0.03\n",
            "t.csv",
        )
        .unwrap();
        assert_eq!(t.points.len(), 2);
        assert_eq!(t.points[0].line, 4);
        assert_eq!(t.points[0].payload_kg, None);
        assert_eq!(t.points[1].payload_kg, Some(0.03));
        assert_eq!(t.points[1].line, 6);
    }

    #[test]
    fn errors_name_the_line() {
        let e = |text: &str| Trajectory::parse(text, "t.csv").unwrap_err().message;
        assert_eq!(
            e("x_m,y_m\n0.1,-0.2\n0.1,abc\n"),
            r#"t.csv:3: y_m: "abc" is not a number"#
        );
        assert!(e("x_m,y_m\n0.1,NaN\n").contains("t.csv:2: y_m: \"NaN\" is not a finite"));
        assert!(e("x_m\n0.1\n").contains("t.csv:1: header: missing column \"y_m\""));
        assert!(e("x_m,y_m\n0.1,0.2,0.3\n").contains("t.csv:2: 3 fields"));
        assert!(e("x_m,y_m,payload_kg\n0.1,0.2,-1\n").contains("t.csv:2: payload_kg"));
        assert!(e("x_m,y_m\n").contains("no points"));
        assert!(e("# nothing\n").contains("no header"));
        assert!(e("x_m,y_m\n0.1,\n").contains("t.csv:2: y_m: missing value"));
    }
}
