//! CSV files of `ancf track` and `ancf replay`: trajectories (targets) in, pressure sequences
//! in.
//!
//! The format is plain CSV with a header row naming the columns; units are in the names
//! (`x_m`, `payload_kg`, `p1_kpa`). Lines whose first non-blank character is `#` are comments
//! and blank lines are skipped, anywhere. Fields are trimmed; a field may be quoted
//! (`"a, b"`, `""` for a quote) but not span lines. Every row has as many fields as the
//! header. Anything else is an error naming the file and the line
//! (`trajectory.csv:7: y_m: "abc" is not a number`).
//!
//! Hand-parsed rather than with the `csv` crate: the format is this small, and the errors
//! can say exactly which line and column is wrong.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};

/// A parsed CSV file: header and rows, with their line numbers.
#[derive(Clone, Debug)]
pub struct Table {
    /// Where the text came from (a path as given), for messages.
    pub label: String,
    /// 1-based line of the header.
    pub header_line: usize,
    /// Column names, trimmed.
    pub columns: Vec<String>,
    /// Data rows.
    pub rows: Vec<Row>,
}

/// One data row.
#[derive(Clone, Debug)]
pub struct Row {
    /// 1-based line in the file.
    pub line: usize,
    /// Fields, trimmed, as many as the header has columns.
    pub fields: Vec<String>,
}

/// Splits one line into trimmed fields; quotes group commas.
fn split_fields(line: &str) -> std::result::Result<Vec<String>, &'static str> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        // Skip leading blanks of the field.
        while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
            chars.next();
        }
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err("a quoted field is not closed on its line"),
                }
            }
            while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
                chars.next();
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(_) => return Err("text after a closing quote"),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field.trim().to_string());
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some('"') => return Err("a quote inside an unquoted field"),
                    Some(c) => field.push(c),
                }
            }
            fields.push(field.trim().to_string());
        }
    }
}

impl Table {
    /// Parses CSV text; `label` names it in messages.
    pub fn parse(text: &str, label: &str) -> Result<Self> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut header: Option<(usize, Vec<String>)> = None;
        let mut rows = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let fields = split_fields(trimmed).map_err(|e| anyhow!("{label}:{line}: {e}"))?;
            match &header {
                None => {
                    for (k, name) in fields.iter().enumerate() {
                        if name.is_empty() {
                            bail!("{label}:{line}: header column {} has no name", k + 1);
                        }
                        if fields[..k].contains(name) {
                            bail!("{label}:{line}: header: column {name:?} appears twice");
                        }
                    }
                    header = Some((line, fields));
                }
                Some((_, columns)) => {
                    if fields.len() != columns.len() {
                        bail!(
                            "{label}:{line}: {} fields, but the header has {} columns ({})",
                            fields.len(),
                            columns.len(),
                            columns.join(",")
                        );
                    }
                    rows.push(Row { line, fields });
                }
            }
        }
        let Some((header_line, columns)) = header else {
            bail!("{label}: no header line (expected column names such as x_m,y_m)");
        };
        Ok(Table {
            label: label.to_string(),
            header_line,
            columns,
            rows,
        })
    }

    /// Reads and parses a file; its path as given names it in messages.
    pub fn read(path: &Path) -> Result<Self> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {label}"))?;
        Table::parse(&text, &label)
    }

    /// Index of a column, if present.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Index of a column that must be present.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.column(name).ok_or_else(|| {
            anyhow!(
                "{}:{}: header: missing column {name:?} (the header has: {})",
                self.label,
                self.header_line,
                self.columns.join(",")
            )
        })
    }

    /// The number in column `col` of `row`, which must be present and finite.
    pub fn number(&self, row: &Row, col: usize) -> Result<f64> {
        self.optional_number(row, col)?.ok_or_else(|| {
            anyhow!(
                "{}:{}: {}: missing value",
                self.label,
                row.line,
                self.columns[col]
            )
        })
    }

    /// The number in column `col` of `row`: `None` for an empty field, an error when it is
    /// not a finite number.
    pub fn optional_number(&self, row: &Row, col: usize) -> Result<Option<f64>> {
        let text = &row.fields[col];
        if text.is_empty() {
            return Ok(None);
        }
        let name = &self.columns[col];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => bail!(
                "{}:{}: {name}: {text:?} is not a finite number",
                self.label,
                row.line
            ),
            Err(_) => bail!(
                "{}:{}: {name}: {text:?} is not a number",
                self.label,
                row.line
            ),
        }
    }
}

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
const TRAJECTORY_COLUMNS: [&str; 5] = ["x_m", "y_m", "payload_kg", "angle_deg", "angle_rad"];

impl Trajectory {
    /// Parses a trajectory: columns `x_m`, `y_m`, optional `payload_kg` (an empty field
    /// means the default payload) and optional `angle_deg` or `angle_rad` (the tip angle, for
    /// three-section robots).
    pub fn parse(text: &str, label: &str) -> Result<Self> {
        Trajectory::from_table(&Table::parse(text, label)?)
    }

    /// Reads and parses a trajectory file.
    pub fn read(path: &Path) -> Result<Self> {
        Trajectory::from_table(&Table::read(path)?)
    }

    /// The trajectory in a parsed table.
    pub fn from_table(t: &Table) -> Result<Self> {
        let x = t.require("x_m")?;
        let y = t.require("y_m")?;
        let payload = t.column("payload_kg");
        let angle = match (t.column("angle_deg"), t.column("angle_rad")) {
            (Some(_), Some(_)) => bail!(
                "{}:{}: header: give the tip angle once, as angle_deg or angle_rad, not both",
                t.label,
                t.header_line
            ),
            (Some(c), None) => Some((c, AngleUnit::Degrees)),
            (None, Some(c)) => Some((c, AngleUnit::Radians)),
            (None, None) => None,
        };
        let mut points = Vec::with_capacity(t.rows.len());
        for row in &t.rows {
            let payload_kg = match payload {
                Some(c) => t.optional_number(row, c)?,
                None => None,
            };
            if let Some(m) = payload_kg {
                if m < 0.0 {
                    bail!(
                        "{}:{}: payload_kg: {m} is negative (a mass hangs at the tip)",
                        t.label,
                        row.line
                    );
                }
            }
            let angle_rad = match angle {
                Some((c, unit)) => {
                    let v = t.number(row, c)?;
                    Some(match unit {
                        AngleUnit::Degrees => v.to_radians(),
                        AngleUnit::Radians => v,
                    })
                }
                None => None,
            };
            points.push(TrajectoryPoint {
                line: row.line,
                x_m: t.number(row, x)?,
                y_m: t.number(row, y)?,
                angle_rad,
                payload_kg,
            });
        }
        if points.is_empty() {
            bail!("{}: no points (only a header)", t.label);
        }
        Ok(Trajectory {
            label: t.label.clone(),
            header_line: t.header_line,
            points,
            angle: angle.map(|(_, u)| u),
            ignored_columns: t
                .columns
                .iter()
                .filter(|c| !TRAJECTORY_COLUMNS.contains(&c.as_str()))
                .cloned()
                .collect(),
        })
    }
}

/// Quotes a CSV field when it holds a comma, a quote or leading/trailing blanks.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) || text.trim() != text {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_split_and_quote() {
        assert_eq!(split_fields("a, b ,c").unwrap(), ["a", "b", "c"]);
        assert_eq!(split_fields("1,,3").unwrap(), ["1", "", "3"]);
        assert_eq!(
            split_fields(r#"1, "x, ""y""" ,2"#).unwrap(),
            ["1", r#"x, "y""#, "2"]
        );
        assert!(split_fields(r#"1,"open"#).is_err());
        assert!(split_fields(r#"1,"a"b"#).is_err());
        let q = csv_field("unreachable: a, b");
        assert_eq!(split_fields(&q).unwrap(), ["unreachable: a, b"]);
    }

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
        let e = |text: &str| format!("{:#}", Trajectory::parse(text, "t.csv").unwrap_err());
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
