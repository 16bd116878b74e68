//! The measured poses: the CSV columns, the markers and their offsets, and the checks that
//! turn a wrong file into a one-line error naming the line.
//!
//! Columns: `p1_kpa..pS_kpa` (signed), optional `payload_kg` and `base_angle_deg`, and marker
//! positions as `<marker>_x_m,<marker>_y_m` pairs for `tip` and `s1..s{S-1}` (the end of
//! section k), optional `tip_angle_deg`. An empty marker cell is a lost marker: its residual
//! is skipped. Any other column is named once in a warning.

use std::collections::BTreeMap;
use std::path::Path;

use ancf_core::Robot;
use ancf_robot_file::deg_to_rad;
use serde::Deserialize;

use crate::csv::{Row, Table};
use crate::error::{Error, ErrorKind, Result};

/// Where a marker sits on the backbone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attachment {
    /// The tip (the end of the last section; with a plate there, its distal face).
    Tip,
    /// The end of section `k` (1-based, `k < S`), where section `k + 1` starts: with an end
    /// plate, the plate's distal face.
    SectionEnd(usize),
}

/// A marker: its name, where it is attached and its offset in the local frame there.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// `tip`, `s1`, …
    pub name: String,
    /// Where it is attached.
    pub attachment: Attachment,
    /// Offset along the backbone tangent, m.
    pub tangent_m: f64,
    /// Offset along the normal (the tangent turned +90°), m.
    pub normal_m: f64,
}

/// One marker position of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Index into [`PoseData::markers`].
    pub marker: usize,
    /// Measured position in the mocap frame, m.
    pub xy_m: [f64; 2],
}

/// One static pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// 1-based line in the file.
    pub line: usize,
    /// Signed pressures, Pa.
    pub pressures_pa: Vec<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// The pose's own base angle, rad (`None`: the robot's).
    pub base_angle_rad: Option<f64>,
    /// The markers seen.
    pub observations: Vec<Observation>,
    /// Measured tip direction in the mocap frame, rad.
    pub tip_angle_rad: Option<f64>,
}

/// The poses of a data file.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseData {
    /// Where they came from.
    pub label: String,
    /// The markers with a column pair, in column order of the table of markers.
    pub markers: Vec<Marker>,
    /// The poses, in file order.
    pub poses: Vec<Pose>,
    /// Columns not used, in file order.
    pub unused_columns: Vec<String>,
}

/// Marker offsets of a `--markers` TOML file: one table per marker.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MarkerOffset {
    /// Along the tangent, m.
    #[serde(default)]
    pub tangent_m: f64,
    /// Along the normal, m.
    #[serde(default)]
    pub normal_m: f64,
}

/// Marker offsets by marker name.
pub type MarkerOffsets = BTreeMap<String, MarkerOffset>;

/// Parses a markers file (`[tip]` / `tangent_m = 0.0` / `normal_m = 0.012`, …).
pub fn parse_marker_offsets(text: &str, label: &str) -> Result<MarkerOffsets> {
    let m: MarkerOffsets = toml::from_str(text).map_err(|e| {
        Error::invalid(format!(
            "{label}: {}",
            e.message().lines().next().unwrap_or("not a markers file")
        ))
    })?;
    for (name, o) in &m {
        if !(o.tangent_m.is_finite() && o.normal_m.is_finite()) {
            return Err(Error::invalid(format!(
                "{label}: {name}: offsets must be finite"
            )));
        }
    }
    Ok(m)
}

/// Reads a markers file.
pub fn read_marker_offsets(path: &Path) -> Result<MarkerOffsets> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::new(ErrorKind::Io, format!("cannot read {label}: {e}")))?;
    parse_marker_offsets(&text, &label)
}

/// Largest plausible distance of a marker from the mocap origin for a robot of length `l`,
/// m: beyond it, the column most likely holds millimetres.
fn plausible_m(l: f64) -> f64 {
    5.0 + 10.0 * l
}

/// The poses of a table for `robot`, with the markers' offsets. With `units_checked` the
/// millimetre guard is off.
pub fn poses_from_table(
    table: &Table,
    robot: &Robot<f64>,
    offsets: &MarkerOffsets,
    units_checked: bool,
) -> Result<PoseData> {
    let s = robot.sections().len();
    let label = &table.label;
    let mut used = vec![false; table.columns.len()];
    let mut take = |name: &str| {
        let c = table.column(name);
        if let Some(k) = c {
            used[k] = true;
        }
        c
    };
    let mut pressure_cols = Vec::with_capacity(s);
    for i in 1..=s {
        pressure_cols.push(take(&format!("p{i}_kpa")));
    }
    let payload = take("payload_kg");
    let base = take("base_angle_deg");
    let tip_angle = take("tip_angle_deg");
    let (markers, marker_cols) = marker_columns(table, s, offsets, &mut take)?;
    for (i, c) in pressure_cols.iter().enumerate() {
        if c.is_none() {
            table.require(&format!("p{}_kpa", i + 1))?;
        }
    }
    let pressure_cols: Vec<usize> = pressure_cols.into_iter().flatten().collect();
    let limit = plausible_m(robot.length_m());
    let mut poses = Vec::with_capacity(table.rows.len());
    for row in &table.rows {
        let at = |what: String| Error::invalid(format!("{label}:{}: {what}", row.line));
        let mut pressures_pa = Vec::with_capacity(s);
        for &c in &pressure_cols {
            pressures_pa.push(table.number(row, c)? * 1e3);
        }
        let payload_kg = table.optional_payload(row, payload)?.unwrap_or(0.0);
        if !units_checked && payload_kg > 20.0 {
            return Err(at(format!(
                "payload_kg: {payload_kg} kg is far beyond what a soft arm carries: grams in a kilogram column? (or --units-checked)"
            )));
        }
        let base_angle_rad = match base {
            Some(c) => table.optional_number(row, c)?.map(deg_to_rad),
            None => None,
        };
        let mut observations = Vec::new();
        for (m, &(cx, cy)) in marker_cols.iter().enumerate() {
            let point = marker_point(table, row, cx, cy)?;
            if let Some(xy_m) = point {
                for (v, c) in xy_m.iter().zip([cx, cy]) {
                    if !units_checked && v.abs() > limit {
                        return Err(at(format!(
                            "{}: {v} m is {:.1} m from the mocap origin, far beyond a {:.3} m robot: millimetres in a metre column? (give metres, or --units-checked)",
                            table.columns[c],
                            v.abs(),
                            robot.length_m()
                        )));
                    }
                }
                observations.push(Observation { marker: m, xy_m });
            }
        }
        let tip_angle_rad = match tip_angle {
            Some(c) => table.optional_number(row, c)?.map(deg_to_rad),
            None => None,
        };
        if observations.is_empty() && tip_angle_rad.is_none() {
            return Err(at("no marker seen (every marker cell is empty)".into()));
        }
        poses.push(Pose {
            line: row.line,
            pressures_pa,
            payload_kg,
            base_angle_rad,
            observations,
            tip_angle_rad,
        });
    }
    let unused_columns = table
        .columns
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(c, _)| c.clone())
        .collect();
    Ok(PoseData {
        label: label.clone(),
        markers,
        poses,
        unused_columns,
    })
}

/// The markers of a table and the x and y columns of each.
type MarkerColumns = (Vec<Marker>, Vec<(usize, usize)>);

/// The markers with a column pair in the table (`s1..s{S-1}`, then `tip`), with their
/// offsets, and their x and y columns.
fn marker_columns(
    table: &Table,
    s: usize,
    offsets: &MarkerOffsets,
    take: &mut impl FnMut(&str) -> Option<usize>,
) -> Result<MarkerColumns> {
    let label = &table.label;
    let mut markers = Vec::new();
    let mut marker_cols = Vec::new();
    let names = (1..s)
        .map(|k| (format!("s{k}"), Attachment::SectionEnd(k)))
        .chain([("tip".to_string(), Attachment::Tip)]);
    for (name, attachment) in names {
        let x = take(&format!("{name}_x_m"));
        let y = take(&format!("{name}_y_m"));
        match (x, y) {
            (Some(x), Some(y)) => {
                let o = offsets.get(&name).copied().unwrap_or_default();
                markers.push(Marker {
                    name,
                    attachment,
                    tangent_m: o.tangent_m,
                    normal_m: o.normal_m,
                });
                marker_cols.push((x, y));
            }
            (None, None) => {}
            _ => {
                return Err(Error::invalid(format!(
                    "{label}:{}: header: marker {name} needs both {name}_x_m and {name}_y_m",
                    table.header_line
                )))
            }
        }
    }
    if let Some(k) = offsets
        .keys()
        .find(|k| !markers.iter().any(|m| &m.name == *k))
    {
        return Err(Error::invalid(format!(
            "markers: {k:?} has an offset but no columns {k}_x_m,{k}_y_m in {label}"
        )));
    }
    if markers.is_empty() {
        return Err(Error::invalid(format!(
            "{label}:{}: header: no marker columns (expected tip_x_m,tip_y_m and/or s1_x_m,s1_y_m, …)",
            table.header_line
        )));
    }
    Ok((markers, marker_cols))
}

/// A marker's position, `None` when lost (both cells empty); one empty cell is an error.
fn marker_point(table: &Table, row: &Row, cx: usize, cy: usize) -> Result<Option<[f64; 2]>> {
    match (
        table.optional_number(row, cx)?,
        table.optional_number(row, cy)?,
    ) {
        (Some(x), Some(y)) => Ok(Some([x, y])),
        (None, None) => Ok(None),
        _ => Err(Error::invalid(format!(
            "{}:{}: {} and {} must both be given or both be empty (a lost marker)",
            table.label, row.line, table.columns[cx], table.columns[cy]
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(text: &str) -> Result<PoseData> {
        let t = Table::parse(text, "poses.csv")?;
        poses_from_table(&t, &Robot::paper(), &MarkerOffsets::new(), false)
    }

    #[test]
    fn columns_markers_and_lost_cells() {
        let d = data("frame,p1_kpa,p2_kpa,payload_kg,s1_x_m,s1_y_m,tip_x_m,tip_y_m\n7,10,-20,0.01,0.0,-0.15,,\n8,0,0,,0.01,-0.15,0.02,-0.3\n").unwrap();
        assert_eq!(d.unused_columns, vec!["frame".to_string()]);
        assert_eq!(d.markers.len(), 2);
        assert_eq!(d.poses[0].observations.len(), 1);
        assert_eq!(d.poses[0].pressures_pa, vec![10e3, -20e3]);
        assert_eq!(d.poses[1].observations.len(), 2);
        assert_eq!(d.poses[1].line, 3);
    }

    #[test]
    fn wrong_files_are_one_line_errors_naming_the_line() {
        let mm =
            data("p1_kpa,p2_kpa,tip_x_m,tip_y_m\n0,0,0.0,-0.3\n0,0,0.05,-290.0\n").unwrap_err();
        assert!(mm.message.starts_with("poses.csv:3: tip_y_m"), "{mm}");
        assert!(mm.message.contains("millimetres"));
        let nan = data("p1_kpa,p2_kpa,tip_x_m,tip_y_m\n0,0,NaN,-0.3\n").unwrap_err();
        assert!(nan.message.starts_with("poses.csv:2: tip_x_m"), "{nan}");
        let half = data("p1_kpa,p2_kpa,tip_x_m,tip_y_m\n0,0,0.1,\n").unwrap_err();
        assert!(half.message.contains("both"), "{half}");
        let none = data("p1_kpa,p2_kpa,tip_x_m,tip_y_m\n0,0,,\n").unwrap_err();
        assert!(none.message.contains("no marker"), "{none}");
        let nop = data("p1_kpa,tip_x_m,tip_y_m\n0,0.1,0.1\n").unwrap_err();
        assert!(nop.message.contains("p2_kpa"), "{nop}");
        for e in [mm, nan, half, none, nop] {
            assert!(!e.message.contains('\n'));
        }
    }
}
