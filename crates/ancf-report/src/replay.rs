//! A pressure sequence in, the model's predicted tip path out (`ancf replay`, the predicted
//! path of `ancf track --svg`).
//!
//! The forward model runs over the rows in order: the first row from rest (a cold solve),
//! every next one from the previous equilibrium, as the physical robot moves through the
//! sequence: where the equilibrium is not unique, its history decides. The input is the CSV
//! that `ancf track` writes, or any CSV with columns `p1_kpa` … `pS_kpa` (one per section,
//! signed pressures) and optionally `payload_kg`, `x_m`/`y_m` (targets: the error to them is
//! reported) and `status`. Rows whose pressure fields are all empty (points `track` could not
//! reach) are skipped and reported; the robot then stays where it was.
//!
//! [`replay`] checks every row before it solves the first, then hands each solved row to the
//! caller as it goes and keeps only the totals.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{Load, MAX_SECTIONS};
use serde::Serialize;

use crate::csv::Table;
use crate::error::{Error, Result};
use crate::input::{check_payload, Names};
use crate::micros;
use crate::model::{Model, Sol};
use crate::status::PointStatus;

/// One row of a pressure sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureRow {
    /// 1-based line in the file.
    pub line: usize,
    /// Signed pressures, kPa, one per section; `None` when the row has none (skipped).
    pub pressures_kpa: Option<Vec<f64>>,
    /// The row's payload, kg (`None`: the default).
    pub payload_kg: Option<f64>,
    /// The target the pressures were computed for, m, if the file gives it.
    pub target_m: Option<[f64; 2]>,
    /// The row's `status` field, if the file has that column.
    pub status: Option<String>,
}

/// The `p1_kpa` … `pS_kpa` columns of a pressure table; refuses a `p*_kpa` column for a
/// section the robot does not have.
fn pressure_columns(t: &Table, sections: usize) -> Result<Vec<usize>> {
    let mut cols = Vec::with_capacity(sections);
    for i in 1..=sections {
        cols.push(t.require(&format!("p{i}_kpa"))?);
    }
    if let Some(extra) = t.columns.iter().find(|c| {
        c.strip_prefix('p')
            .and_then(|r| r.strip_suffix("_kpa"))
            .and_then(|n| n.parse::<usize>().ok())
            .is_some_and(|n| n == 0 || n > sections)
    }) {
        return Err(Error::invalid(format!(
            "{}:{}: header: column {extra:?}, but the robot has {sections} sections (p1_kpa … p{sections}_kpa)",
            t.label, t.header_line
        )));
    }
    Ok(cols)
}

/// Reads the rows of a pressure table for a robot of `sections` sections (`ancf replay`,
/// `ancf send`).
///
/// The file must have exactly the columns `p1_kpa` … `pS_kpa` among its `p*_kpa` columns.
/// A row has either all its pressures or none (then it is skipped).
pub fn pressure_rows(t: &Table, sections: usize) -> Result<Vec<PressureRow>> {
    let cols = pressure_columns(t, sections)?;
    let payload = t.column("payload_kg");
    let target = t.column("x_m").zip(t.column("y_m"));
    let status = t.column("status");
    let mut rows = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let mut values = Vec::with_capacity(sections);
        for &c in &cols {
            values.push(t.optional_number(row, c)?);
        }
        let given = values.iter().filter(|v| v.is_some()).count();
        let pressures_kpa = if given == 0 {
            None
        } else if given == sections {
            Some(values.into_iter().flatten().collect())
        } else {
            let missing = cols
                .iter()
                .zip(&values)
                .find(|(_, v)| v.is_none())
                .map(|(c, _)| t.columns[*c].as_str())
                .unwrap_or("a pressure");
            return Err(Error::invalid(format!(
                "{}:{}: {missing}: missing value (give every section's pressure, or none to skip the row)",
                t.label, row.line
            )));
        };
        let payload_kg = t.optional_payload(row, payload)?;
        let target_m = match target {
            Some((x, y)) => match (t.optional_number(row, x)?, t.optional_number(row, y)?) {
                (Some(x), Some(y)) => Some([x, y]),
                _ => None,
            },
            None => None,
        };
        rows.push(PressureRow {
            line: row.line,
            pressures_kpa,
            payload_kg,
            target_m,
            status: status.map(|c| row.fields[c].clone()),
        });
    }
    if rows.is_empty() {
        return Err(Error::invalid(format!(
            "{}: no rows (only a header)",
            t.label
        )));
    }
    Ok(rows)
}

/// A pressure sequence to replay.
#[derive(Clone, Debug)]
pub struct ReplayRequest {
    /// The model (its base angle applies).
    pub model: Arc<Model>,
    /// Where the robot came from, for the summary.
    pub robot_label: String,
    /// Where the rows came from, for messages.
    pub label: String,
    /// The rows, in order.
    pub rows: Vec<PressureRow>,
    /// Payload of rows without their own, kg.
    pub payload_kg: f64,
    /// How messages name the inputs.
    pub names: Names,
}

impl ReplayRequest {
    /// Whether any row has a target (then the rows report the error to it).
    pub fn has_targets(&self) -> bool {
        self.rows.iter().any(|r| r.target_m.is_some())
    }
}

/// One replayed row.
#[derive(Clone, Debug)]
pub struct ReplayRow {
    /// 1-based line in the input.
    pub line: usize,
    /// The row's target, m, if given.
    pub target_m: Option<[f64; 2]>,
    /// Payload used, kg.
    pub payload_kg: f64,
    /// The equilibrium, unless skipped or failed.
    pub solution: Option<Sol>,
    /// What happened.
    pub status: PointStatus,
    /// Time of the forward solve.
    pub solve_time: Duration,
}

impl ReplayRow {
    /// Distance from the predicted tip to the target, m.
    pub fn error_m(&self) -> Option<f64> {
        let (s, t) = (self.solution.as_ref()?, self.target_m?);
        let tip = s.tip();
        Some((tip.x_m - t[0]).hypot(tip.y_m - t[1]))
    }

    /// The row's report: one entry of `points` in `ancf replay --json`.
    pub fn report(&self) -> ReplayRowReport {
        let tip = self.solution.as_ref().map(|s| s.tip());
        ReplayRowReport {
            line: self.line,
            tip_m: tip.map(|t| [t.x_m, t.y_m]),
            angle_rad: tip.map(|t| t.angle_rad),
            target_m: self.target_m,
            error_mm: self.error_m().map(|e| e * 1e3),
            payload_kg: self.payload_kg,
            status: self.status.label(),
            iterations: self.solution.as_ref().map(|s| s.iterations),
        }
    }
}

/// One row of `ancf replay --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayRowReport {
    /// 1-based line in the input.
    pub line: usize,
    /// Predicted tip position, m (`null` if not solved).
    pub tip_m: Option<[f64; 2]>,
    /// Predicted tip angle, rad.
    pub angle_rad: Option<f64>,
    /// The row's target, m, if given.
    pub target_m: Option<[f64; 2]>,
    /// Distance to the target, mm.
    pub error_mm: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// `ok`, `snap-through`, `skipped: …` or `failed: …`.
    pub status: String,
    /// Newton iterations.
    pub iterations: Option<usize>,
}

/// Totals of a replay: the `summary` of `ancf replay --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// Rows in the input.
    pub rows: usize,
    /// Rows solved.
    pub solved: usize,
    /// Rows without pressures.
    pub skipped: usize,
    /// Rows whose solve failed.
    pub failed: usize,
    /// Rows reached by snapping through.
    pub snap_throughs: usize,
    /// Largest distance from a predicted tip to its target, mm (`null` without targets).
    pub max_error_mm: Option<f64>,
    /// Mean distance to the targets, mm.
    pub mean_error_mm: Option<f64>,
    /// Mean forward-solve time per solved row, µs.
    pub mean_solve_us: f64,
    /// Longest forward solve, µs.
    pub max_solve_us: f64,
    /// Wall time of all solves, ms.
    pub total_ms: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// The robot.
    pub robot: String,
    /// The input.
    pub input: String,
}

/// Counts and sums over the rows replayed so far.
#[derive(Clone, Debug, Default)]
struct ReplayTally {
    rows: usize,
    solved: usize,
    skipped: usize,
    failed: usize,
    snap_throughs: usize,
    errors: usize,
    error_sum_m: f64,
    max_error_m: Option<f64>,
    solve_us_sum: f64,
    max_solve_us: f64,
}

impl ReplayTally {
    fn add(&mut self, row: &ReplayRow) {
        self.rows += 1;
        match row.status {
            PointStatus::Skipped(_) => self.skipped += 1,
            PointStatus::Failed(_) => self.failed += 1,
            PointStatus::SnapThrough(_) => self.snap_throughs += 1,
            _ => {}
        }
        if row.solution.is_some() {
            self.solved += 1;
            let us = micros(row.solve_time);
            self.solve_us_sum += us;
            self.max_solve_us = self.max_solve_us.max(us);
        }
        if let Some(e) = row.error_m() {
            self.errors += 1;
            self.error_sum_m += e;
            self.max_error_m = Some(self.max_error_m.map_or(e, |m| m.max(e)));
        }
    }

    fn summary(&self, req: &ReplayRequest, total: Duration) -> ReplaySummary {
        ReplaySummary {
            rows: self.rows,
            solved: self.solved,
            skipped: self.skipped,
            failed: self.failed,
            snap_throughs: self.snap_throughs,
            max_error_mm: self.max_error_m.map(|e| e * 1e3),
            mean_error_mm: (self.errors > 0).then(|| self.error_sum_m / self.errors as f64 * 1e3),
            mean_solve_us: if self.solved == 0 {
                0.0
            } else {
                self.solve_us_sum / self.solved as f64
            },
            max_solve_us: self.max_solve_us,
            total_ms: total.as_secs_f64() * 1e3,
            base_angle_deg: req.model.base_angle_deg(),
            robot: req.robot_label.clone(),
            input: req.label.clone(),
        }
    }
}

/// The load of a row's pressures, or an error naming the row.
fn row_load(model: &Model, req: &ReplayRequest, line: usize, kpa: &[f64]) -> Result<Load<f64>> {
    let s = model.sections();
    if kpa.len() != s {
        return Err(Error::invalid(format!(
            "{}:{line}: {} pressures for a robot with {s} sections",
            req.label,
            kpa.len()
        )));
    }
    crate::input::check_pressures_kpa(model.robot(), kpa)
        .map_err(|e| e.context(&format!("{}:{line}", req.label)))?;
    let mut pa = [0.0; MAX_SECTIONS];
    for (p, k) in pa.iter_mut().zip(kpa) {
        *p = k * 1e3;
    }
    model
        .robot()
        .load_from_pressures_pa(&pa[..s])
        .map_err(|e| Error::from(e).context(&format!("{}:{line}", req.label)))
}

/// Runs the forward model over the rows (see the module docs), handing each row to `on_row`
/// as it is solved. Pressures beyond a section's limit or a bad payload are errors naming
/// the row, found before the first solve; a failed solve is the row's status.
pub fn replay<E: From<Error>>(
    req: &ReplayRequest,
    mut on_row: impl FnMut(&ReplayRow) -> Result<(), E>,
) -> Result<ReplaySummary, E> {
    check_payload(req.payload_kg, req.names)?;
    let model = &req.model;
    for row in &req.rows {
        if let Some(p) = &row.pressures_kpa {
            row_load(model, req, row.line, p)?;
        }
    }
    let mut tally = ReplayTally::default();
    let mut busy = Duration::ZERO;
    let mut prev: Option<Sol> = None;
    for row in &req.rows {
        let payload_kg = row.payload_kg.unwrap_or(req.payload_kg);
        let t0 = Instant::now();
        let (solution, status) = match &row.pressures_kpa {
            None => (
                None,
                PointStatus::Skipped(row.status.clone().unwrap_or_default()),
            ),
            Some(p) => {
                let load = row_load(model, req, row.line, p)?.with_payload_kg(payload_kg);
                let result = match &prev {
                    Some(s) => model.solver().solve_from(s, &load),
                    None => model.solver().solve(&load),
                };
                let solved = match result {
                    Ok(s) if s.snap_throughs > 0 => {
                        (Some(s), PointStatus::SnapThrough(s.snap_throughs))
                    }
                    Ok(s) => (Some(s), PointStatus::Ok),
                    Err(e) => (None, PointStatus::Failed(e)),
                };
                prev = solved.0;
                solved
            }
        };
        let solve_time = if row.pressures_kpa.is_some() {
            t0.elapsed()
        } else {
            Duration::ZERO
        };
        busy += solve_time;
        let out = ReplayRow {
            line: row.line,
            target_m: row.target_m,
            payload_kg,
            solution,
            status,
            solve_time,
        };
        tally.add(&out);
        on_row(&out)?;
    }
    Ok(tally.summary(req, busy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::Robot;

    fn request(text: &str) -> Result<ReplayRequest> {
        let t = Table::parse(text, "p.csv")?;
        Ok(ReplayRequest {
            model: Model::new(Robot::paper())?,
            robot_label: "built-in".into(),
            label: t.label.clone(),
            rows: pressure_rows(&t, 2)?,
            payload_kg: 0.0,
            names: Names::Flags,
        })
    }

    #[test]
    fn rows_are_solved_in_order_and_skipped_without_pressures() {
        let req = request("p1_kpa,p2_kpa,x_m,y_m,status\n100,-50,0.1,-0.2,ok\n,,0.1,-0.2,unreachable: far\n120,-50,,,ok\n").unwrap();
        assert!(req.has_targets());
        let mut labels = Vec::new();
        let s = replay::<Error>(&req, |r| {
            labels.push(r.report().status);
            Ok(())
        })
        .unwrap();
        assert_eq!(labels, ["ok", "skipped: unreachable: far", "ok"]);
        assert_eq!((s.rows, s.solved, s.skipped, s.failed), (3, 2, 1, 0));
        assert!(s.max_error_mm.is_some() && s.max_error_mm == s.mean_error_mm);
    }

    #[test]
    fn bad_rows_are_refused_before_the_first_solve() {
        let e = |text: &str| request(text).unwrap_err().message;
        assert!(e("p1_kpa,p2_kpa\n100,\n").contains("p.csv:2: p2_kpa: missing value"));
        assert!(e("p1_kpa,p2_kpa,p3_kpa\n1,2,3\n").contains("column \"p3_kpa\""));
        assert!(e("p1_kpa\n1\n").contains("missing column \"p2_kpa\""));
        let req = request("p1_kpa,p2_kpa\n100,0\n250,0\n").unwrap();
        let mut solved = 0;
        let err = replay::<Error>(&req, |_| {
            solved += 1;
            Ok(())
        })
        .unwrap_err();
        assert_eq!(solved, 0);
        assert!(
            err.message.starts_with("p.csv:3: section 1: |250 kPa|"),
            "{err}"
        );
    }
}
