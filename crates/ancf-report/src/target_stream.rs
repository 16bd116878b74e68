//! Targets that arrive one line at a time (`ancf follow`): CSV with a header, as trajectory
//! files, or JSON lines, and the measurements of an external feedback source.
//!
//! The format is decided by the first line that is neither blank nor a `#` comment: a first
//! character `{` means JSON lines (`{"x_m": …, "y_m": …}`, optionally `payload_kg`,
//! `angle_deg` or `angle_rad`), anything else is the CSV header (`x_m,y_m`, optional
//! `payload_kg`, `angle_deg`/`angle_rad`, as [`crate::trajectory`]). Each later line is one
//! target, parsed as soon as it arrives; a malformed one is an error naming its line.

use serde::Deserialize;

use crate::error::{Error, Result};

/// One target as it arrived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamTarget {
    /// 1-based line in the input.
    pub line: usize,
    /// Target x, m.
    pub x_m: f64,
    /// Target y, m.
    pub y_m: f64,
    /// Target tip angle, rad (three sections).
    pub angle_rad: Option<f64>,
    /// Payload of this target, kg (`None`: the default).
    pub payload_kg: Option<f64>,
}

/// The columns of a CSV stream.
#[derive(Clone, Debug)]
struct Columns {
    count: usize,
    x: usize,
    y: usize,
    payload: Option<usize>,
    angle: Option<(usize, bool)>,
}

#[derive(Clone, Debug)]
enum Format {
    Csv(Columns),
    Json,
}

/// A JSON target line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonTarget {
    x_m: f64,
    y_m: f64,
    #[serde(default)]
    payload_kg: Option<f64>,
    #[serde(default)]
    angle_deg: Option<f64>,
    #[serde(default)]
    angle_rad: Option<f64>,
}

/// Parses a stream of targets line by line.
#[derive(Clone, Debug)]
pub struct TargetReader {
    label: String,
    line: usize,
    format: Option<Format>,
}

fn number(label: &str, line: usize, name: &str, field: &str) -> Result<f64> {
    let v: f64 = field.parse().map_err(|_| {
        Error::invalid(if field.is_empty() {
            format!("{label}:{line}: {name}: missing value")
        } else {
            format!("{label}:{line}: {name}: {field:?} is not a number")
        })
    })?;
    if !v.is_finite() {
        return Err(Error::invalid(format!(
            "{label}:{line}: {name}: {field:?} is not a finite number"
        )));
    }
    Ok(v)
}

fn check_payload(label: &str, line: usize, p: Option<f64>) -> Result<Option<f64>> {
    match p {
        Some(v) if !(v.is_finite() && v >= 0.0) => Err(Error::invalid(format!(
            "{label}:{line}: payload_kg: {v} is not a mass of 0 kg or more"
        ))),
        _ => Ok(p),
    }
}

impl TargetReader {
    /// A reader; `label` names the input in messages (`-` is standard input).
    pub fn new(label: &str) -> Self {
        TargetReader {
            label: label.to_string(),
            line: 0,
            format: None,
        }
    }

    /// Whether the stream is JSON lines (`None` before its first line).
    pub fn is_json(&self) -> Option<bool> {
        self.format.as_ref().map(|f| matches!(f, Format::Json))
    }

    /// The tip-angle column of a CSV stream, if any (`Some(true)`: degrees).
    pub fn angle_in_degrees(&self) -> Option<bool> {
        match &self.format {
            Some(Format::Csv(c)) => c.angle.map(|(_, deg)| deg),
            _ => None,
        }
    }

    /// Takes the next line: a target, or `None` for a header, comment or blank line.
    pub fn line(&mut self, raw: &str) -> Result<Option<StreamTarget>> {
        self.line += 1;
        let (label, line) = (self.label.as_str(), self.line);
        let text = raw.trim().trim_start_matches('\u{feff}');
        if text.is_empty() || text.starts_with('#') {
            return Ok(None);
        }
        match &self.format {
            None if text.starts_with('{') => {
                self.format = Some(Format::Json);
                self.json(text).map(Some)
            }
            None => {
                self.format = Some(Format::Csv(header(label, line, text)?));
                Ok(None)
            }
            Some(Format::Json) => self.json(text).map(Some),
            Some(Format::Csv(c)) => {
                let fields: Vec<&str> = text.split(',').map(str::trim).collect();
                if fields.len() != c.count {
                    return Err(Error::invalid(format!(
                        "{label}:{line}: {} fields, but the header has {} columns",
                        fields.len(),
                        c.count
                    )));
                }
                let payload = match c.payload {
                    Some(i) if !fields[i].is_empty() => {
                        Some(number(label, line, "payload_kg", fields[i])?)
                    }
                    _ => None,
                };
                let angle_rad = match c.angle {
                    Some((i, true)) => {
                        Some(number(label, line, "angle_deg", fields[i])?.to_radians())
                    }
                    Some((i, false)) => Some(number(label, line, "angle_rad", fields[i])?),
                    None => None,
                };
                Ok(Some(StreamTarget {
                    line,
                    x_m: number(label, line, "x_m", fields[c.x])?,
                    y_m: number(label, line, "y_m", fields[c.y])?,
                    angle_rad,
                    payload_kg: check_payload(label, line, payload)?,
                }))
            }
        }
    }

    fn json(&self, text: &str) -> Result<StreamTarget> {
        let (label, line) = (self.label.as_str(), self.line);
        let t: JsonTarget = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("{label}:{line}: {e}")))?;
        let angle_rad = match (t.angle_deg, t.angle_rad) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(format!(
                    "{label}:{line}: give the tip angle once, as angle_deg or angle_rad"
                )))
            }
            (Some(d), None) => Some(d.to_radians()),
            (None, r) => r,
        };
        for (name, v) in [
            ("x_m", Some(t.x_m)),
            ("y_m", Some(t.y_m)),
            ("angle_rad", angle_rad),
        ] {
            if v.is_some_and(|v| !v.is_finite()) {
                return Err(Error::invalid(format!(
                    "{label}:{line}: {name} is not a finite number"
                )));
            }
        }
        Ok(StreamTarget {
            line,
            x_m: t.x_m,
            y_m: t.y_m,
            angle_rad,
            payload_kg: check_payload(label, line, t.payload_kg)?,
        })
    }
}

fn header(label: &str, line: usize, text: &str) -> Result<Columns> {
    let names: Vec<&str> = text.split(',').map(str::trim).collect();
    let find = |n: &str| names.iter().position(|c| *c == n);
    let need = |n: &str| {
        find(n).ok_or_else(|| {
            Error::invalid(format!(
                "{label}:{line}: header: missing column {n:?} (give a CSV header such as x_m,y_m, or JSON lines starting with '{{')"
            ))
        })
    };
    let angle = match (find("angle_deg"), find("angle_rad")) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(format!(
            "{label}:{line}: header: give the tip angle once, as angle_deg or angle_rad, not both"
        )))
        }
        (Some(i), None) => Some((i, true)),
        (None, Some(i)) => Some((i, false)),
        (None, None) => None,
    };
    Ok(Columns {
        count: names.len(),
        x: need("x_m")?,
        y: need("y_m")?,
        payload: find("payload_kg"),
        angle,
    })
}

/// One measured tip position from an external source, for the target of 0-based `index`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// 0-based index of the target it was measured under.
    pub index: usize,
    /// Measured tip, m.
    pub tip_m: [f64; 2],
}

/// A measurement line: CSV `index,x_m,y_m` (a header line naming them is skipped) or JSON
/// `{"index":…,"x_m":…,"y_m":…}`; `None` for a header, comment or blank line.
pub fn parse_measurement(raw: &str, label: &str, line: usize) -> Result<Option<Measurement>> {
    let text = raw.trim();
    if text.is_empty() || text.starts_with('#') {
        return Ok(None);
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Json {
        index: usize,
        x_m: f64,
        y_m: f64,
    }
    let (index, x, y) = if text.starts_with('{') {
        let j: Json = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("{label}:{line}: {e}")))?;
        (j.index, j.x_m, j.y_m)
    } else {
        let f: Vec<&str> = text.split(',').map(str::trim).collect();
        if f == ["index", "x_m", "y_m"] {
            return Ok(None);
        }
        if f.len() != 3 {
            return Err(Error::invalid(format!(
                "{label}:{line}: {} fields; a measurement is index,x_m,y_m",
                f.len()
            )));
        }
        let index = f[0].parse().map_err(|_| {
            Error::invalid(format!(
                "{label}:{line}: index: {:?} is not a target index",
                f[0]
            ))
        })?;
        (
            index,
            number(label, line, "x_m", f[1])?,
            number(label, line, "y_m", f[2])?,
        )
    };
    if !(x.is_finite() && y.is_finite()) {
        return Err(Error::invalid(format!(
            "{label}:{line}: the measured tip is not finite"
        )));
    }
    Ok(Some(Measurement {
        index,
        tip_m: [x, y],
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_json_streams_parse_line_by_line() {
        let mut r = TargetReader::new("-");
        assert_eq!(r.line("# c").unwrap(), None);
        assert_eq!(r.line("y_m, x_m, payload_kg").unwrap(), None);
        let t = r.line("-0.27, 0.08,").unwrap().unwrap();
        assert_eq!((t.line, t.x_m, t.y_m, t.payload_kg), (3, 0.08, -0.27, None));
        let t = r.line("-0.27,0.08,0.03").unwrap().unwrap();
        assert_eq!(t.payload_kg, Some(0.03));
        let e = |r: &mut TargetReader, s: &str| r.line(s).unwrap_err().message;
        assert_eq!(
            e(&mut r, "-0.27,abc,0"),
            r#"-:5: x_m: "abc" is not a number"#
        );
        assert!(e(&mut r, "1,2").contains("-:6: 2 fields"));
        assert!(e(&mut r, "1,2,-1").contains("payload_kg"));
        let mut j = TargetReader::new("in");
        let t = j
            .line(r#"{"x_m":0.08,"y_m":-0.27,"angle_deg":90}"#)
            .unwrap()
            .unwrap();
        assert_eq!(t.angle_rad, Some(90f64.to_radians()));
        assert_eq!(j.is_json(), Some(true));
        assert!(e(&mut j, r#"{"x_m":0.08}"#).contains("in:2: missing field `y_m`"));
        assert!(e(&mut j, r#"{"x_m":0.08,"y_m":1,"z":1}"#).contains("unknown field"));
        assert!(e(&mut TargetReader::new("f"), "x,y").contains("missing column \"x_m\""));
    }

    #[test]
    fn measurements_parse() {
        let m = |s: &str| parse_measurement(s, "fb", 1);
        assert_eq!(m("index,x_m,y_m").unwrap(), None);
        assert_eq!(
            m("3, 0.1, -0.2").unwrap(),
            Some(Measurement {
                index: 3,
                tip_m: [0.1, -0.2]
            })
        );
        assert_eq!(
            m(r#"{"index":2,"x_m":0.1,"y_m":-0.2}"#)
                .unwrap()
                .unwrap()
                .index,
            2
        );
        assert!(m("-1,0,0").is_err());
        assert!(m("1,0").is_err());
    }
}
