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
//! caller as it goes and keeps only the totals. [`PressureFile`] does the same for a file
//! without holding it: it reads the file twice, line by line (checks every row, then
//! replays), so memory does not grow with the number of rows. [`Replayer`] is the replay
//! one row at a time (the predicted path of `ancf track --svg`, computed as it tracks).

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{Load, MAX_SECTIONS};
use serde::Serialize;

use crate::csv::{Row, Table};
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

/// The columns `p1_kpa` … `pN_kpa` of `t` (each required), and the first other
/// `p<k>_kpa` column (`k` = 0 or above N) if there is one, for the caller to refuse in its
/// own words (sections of a planar robot, chambers of a spatial one).
pub(crate) fn numbered_pressure_columns(t: &Table, n: usize) -> Result<(Vec<usize>, Option<&str>)> {
    let mut cols = Vec::with_capacity(n);
    for i in 1..=n {
        cols.push(t.require(&format!("p{i}_kpa"))?);
    }
    let extra = t.columns.iter().find(|c| {
        c.strip_prefix('p')
            .and_then(|r| r.strip_suffix("_kpa"))
            .and_then(|k| k.parse::<usize>().ok())
            .is_some_and(|k| k == 0 || k > n)
    });
    Ok((cols, extra.map(String::as_str)))
}

/// The `p1_kpa` … `pS_kpa` columns of a pressure table; refuses a `p*_kpa` column for a
/// section the robot does not have.
fn pressure_columns(t: &Table, sections: usize) -> Result<Vec<usize>> {
    let (cols, extra) = numbered_pressure_columns(t, sections)?;
    if let Some(extra) = extra {
        return Err(Error::invalid(format!(
            "{}:{}: header: column {extra:?}, but the robot has {} (p1_kpa … p{sections}_kpa)",
            t.label,
            t.header_line,
            crate::csv::count(sections, "section")
        )));
    }
    Ok(cols)
}

/// The columns of a pressure table that replay reads, found once from its header.
#[derive(Clone, Debug)]
pub struct PressureColumns {
    pressures: Vec<usize>,
    payload: Option<usize>,
    target: Option<(usize, usize)>,
    status: Option<usize>,
    /// One-line warnings about the header: columns replay does not use, `x_m` without
    /// `y_m` (or the reverse).
    pub warnings: Vec<String>,
}

/// The columns `ancf track` writes besides the pressures: replay knows them (it uses
/// `payload_kg`, `x_m`, `y_m` and `status`), so they draw no warning.
fn known_column(c: &str) -> bool {
    let numbered = |prefix: &str, suffix: &str| {
        c.strip_prefix(prefix)
            .and_then(|r| r.strip_suffix(suffix))
            .is_some_and(|n| n.parse::<usize>().is_ok())
    };
    matches!(
        c,
        "x_m" | "y_m" | "angle_deg" | "angle_rad" | "payload_kg" | "status" | "iterations"
    ) || numbered("p", "_kpa")
        || numbered("m", "_n_m")
}

/// Whether a `status` value is one `ancf track` writes (or replay's own labels).
fn known_status(v: &str) -> bool {
    let head = v.split(':').next().unwrap_or_default().trim();
    v.is_empty()
        || matches!(
            head,
            "ok" | "branch-jump" | "snap-through" | "unreachable" | "skipped" | "failed"
        )
}

impl PressureColumns {
    /// The columns of `t` for a robot of `sections` sections: exactly `p1_kpa` … `pS_kpa`
    /// among its `p*_kpa` columns.
    pub fn of(t: &Table, sections: usize) -> Result<Self> {
        let pressures = pressure_columns(t, sections)?;
        let at = format!("{}:{}", t.label, t.header_line);
        let mut warnings = Vec::new();
        let unknown: Vec<String> = t
            .columns
            .iter()
            .filter(|c| !known_column(c))
            .map(|c| format!("{c:?}"))
            .collect();
        if !unknown.is_empty() {
            warnings.push(format!(
                "warning: {at}: {} not used by replay (known: p1_kpa … p{sections}_kpa, payload_kg, x_m, y_m, status and the other columns track writes)",
                if unknown.len() == 1 {
                    format!("column {} is", unknown[0])
                } else {
                    format!("columns {} are", unknown.join(", "))
                }
            ));
        }
        let (x, y) = (t.column("x_m"), t.column("y_m"));
        match (x, y) {
            (Some(_), None) => warnings.push(format!(
                "warning: {at}: column \"x_m\" without \"y_m\": the targets are ignored (give both)"
            )),
            (None, Some(_)) => warnings.push(format!(
                "warning: {at}: column \"y_m\" without \"x_m\": the targets are ignored (give both)"
            )),
            _ => {}
        }
        Ok(PressureColumns {
            pressures,
            payload: t.column("payload_kg"),
            target: x.zip(y),
            status: t.column("status"),
            warnings,
        })
    }

    /// Whether the table has targets (`x_m` and `y_m`).
    pub fn has_target_columns(&self) -> bool {
        self.target.is_some()
    }

    /// One row: all its pressures or none (then it is skipped).
    pub fn row(&self, t: &Table, row: &Row) -> Result<PressureRow> {
        let pressures_kpa = t.all_or_none(row, &self.pressures, "section's")?;
        let payload_kg = t.optional_payload(row, self.payload)?;
        let target_m = match self.target {
            Some((x, y)) => match (t.optional_number(row, x)?, t.optional_number(row, y)?) {
                (Some(x), Some(y)) => Some([x, y]),
                _ => None,
            },
            None => None,
        };
        Ok(PressureRow {
            line: row.line,
            pressures_kpa,
            payload_kg,
            target_m,
            status: self.status.map(|c| row.fields[c].clone()),
        })
    }
}

/// The header a pressure file starts with, for the message of a file without one (`replay`
/// and `send` word it alike).
pub fn pressure_header(sections: usize) -> String {
    (1..=sections.max(1))
        .map(|i| format!("p{i}_kpa"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The message of a table with a header and no rows.
fn no_rows(label: &str) -> Error {
    Error::invalid(format!(
        "{label}: no rows (only a header): nothing to replay"
    ))
}

/// Reads the rows of a pressure table for a robot of `sections` sections (`ancf replay`,
/// `ancf send`).
///
/// The file must have exactly the columns `p1_kpa` … `pS_kpa` among its `p*_kpa` columns.
/// A row has either all its pressures or none (then it is skipped).
pub fn pressure_rows(t: &Table, sections: usize) -> Result<Vec<PressureRow>> {
    let cols = PressureColumns::of(t, sections)?;
    let rows = t
        .rows
        .iter()
        .map(|row| cols.row(t, row))
        .collect::<Result<Vec<_>>>()?;
    if rows.is_empty() {
        return Err(no_rows(&t.label));
    }
    Ok(rows)
}

/// Where a pressure file's text comes from (shared with [`crate::spatial_replay`]).
#[derive(Clone, Debug)]
pub(crate) enum Source {
    /// A file, read line by line (twice).
    File(std::path::PathBuf),
    /// Standard input, held (it cannot be read twice).
    Text(String),
}

/// A pressure file for a model, checked row by row without being held in memory
/// (`ancf replay`).
#[derive(Clone, Debug)]
pub struct PressureFile {
    /// The header (no rows) and the first comment (the `# ancf track:` line).
    pub table: Table,
    columns: PressureColumns,
    source: Source,
    /// Data rows.
    pub rows: usize,
    /// Whether any row has a target.
    pub has_targets: bool,
    /// One-line warnings: the header's ([`PressureColumns::warnings`]) and `status`
    /// values that are not track's (count and first line).
    pub warnings: Vec<String>,
}

impl PressureFile {
    /// Reads and checks every row of `path` (`-`: standard input) for `model`: the numbers,
    /// all pressures or none, the pressure limits, the payloads. Nothing is solved.
    /// `on_header` sees the header (and the first comment) before any row is checked: a
    /// file made for another robot is refused for that, not for its first row.
    pub fn open(
        path: &std::path::Path,
        model: &Model,
        mut on_header: impl FnMut(&Table) -> Result<()>,
    ) -> Result<Self> {
        let example = pressure_header(model.sections());
        let (source, label) = if path.as_os_str() == "-" {
            let (label, text) = crate::csv::read_text(path)?;
            (Source::Text(text), label)
        } else {
            (Source::File(path.to_path_buf()), path.display().to_string())
        };
        let mut columns: Option<PressureColumns> = None;
        let (mut rows, mut has_targets) = (0usize, false);
        let mut bogus: (usize, Option<(usize, String)>) = (0, None);
        let table = visit_source(&source, &label, &example, |t, row| {
            if columns.is_none() {
                on_header(t)?;
                columns = Some(PressureColumns::of(t, model.sections())?);
            }
            let Some(cols) = columns.as_ref() else {
                unreachable!("set above")
            };
            let r = cols.row(t, row)?;
            if let Some(p) = &r.pressures_kpa {
                check_row(model, &label, r.line, p)?;
            }
            if let Some(v) = r.status.as_deref().filter(|v| !known_status(v)) {
                bogus.0 += 1;
                bogus.1.get_or_insert((r.line, v.to_string()));
            }
            rows += 1;
            has_targets |= r.target_m.is_some();
            Ok(())
        })?;
        // A header without rows still gets its header checked (a wrong column first).
        let columns = match columns {
            Some(c) => c,
            None => {
                on_header(&table)?;
                PressureColumns::of(&table, model.sections())?
            }
        };
        if rows == 0 {
            return Err(no_rows(&label));
        }
        let mut warnings = columns.warnings.clone();
        if let (n, Some((line, v))) = bogus {
            warnings.push(format!(
                "warning: {label}:{line}: status {}: not a status track writes (ok, branch-jump, snap-through, unreachable: …){}; replay solves every row with pressures whatever its status",
                crate::csv::compact_text(&v),
                if n > 2 {
                    format!(", and {} more such rows", n - 1)
                } else if n == 2 {
                    ", and 1 more such row".to_string()
                } else {
                    String::new()
                }
            ));
        }
        Ok(PressureFile {
            table,
            columns,
            source,
            rows,
            has_targets,
            warnings,
        })
    }

    /// Where the rows come from, for messages.
    pub fn label(&self) -> &str {
        &self.table.label
    }

    /// Hands every row, in order, to `on_row` (the file is read again, line by line).
    pub fn for_each_row(&self, mut on_row: impl FnMut(&PressureRow) -> Result<()>) -> Result<()> {
        let example = pressure_header(self.columns.pressures.len());
        visit_source(&self.source, &self.table.label, &example, |t, row| {
            on_row(&self.columns.row(t, row)?)
        })?;
        Ok(())
    }
}

/// Visits the rows of a pressure file's source, line by line.
pub(crate) fn visit_source(
    source: &Source,
    label: &str,
    example: &str,
    on_row: impl FnMut(&Table, &Row) -> Result<()>,
) -> Result<Table> {
    match source {
        Source::Text(text) => Table::visit(text, label, example, on_row),
        Source::File(path) => {
            let file = std::fs::File::open(path).map_err(|e| {
                Error::new(
                    crate::error::ErrorKind::Io,
                    format!("cannot read {label}: {e}"),
                )
            })?;
            Table::visit_reader(std::io::BufReader::new(file), label, example, on_row)
        }
    }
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
    /// Whether the row was solved from rest (no earlier row was solved).
    pub from_rest: bool,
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
    /// The row whose equilibrium stretches the backbone most, and that `max_stretch`
    /// (`| |r'| − 1 |`), for the warning beyond [`crate::forward::STRETCH_WARNING`] (not
    /// in the JSON, whose keys are a contract).
    #[serde(skip)]
    pub max_stretch: Option<(usize, f64)>,
}

impl ReplaySummary {
    /// The one-line warning when a row stretches the backbone beyond
    /// [`crate::forward::STRETCH_WARNING`] (as `forward` warns).
    pub fn stretch_warning(&self) -> Option<String> {
        let (line, st) = self.max_stretch?;
        (st > crate::forward::STRETCH_WARNING).then(|| {
            format!(
                "warning: {}:{line}: the backbone stretches by up to {:.1} %: the loads are far outside the nearly inextensible robot the model stands for",
                self.input,
                st * 100.0
            )
        })
    }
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
    max_stretch: Option<(usize, f64)>,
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
        if let Some(s) = &row.solution {
            let st = s.config.max_stretch();
            if self.max_stretch.is_none_or(|(_, m)| st > m) {
                self.max_stretch = Some((row.line, st));
            }
        }
        if let Some(e) = row.error_m() {
            self.errors += 1;
            self.error_sum_m += e;
            self.max_error_m = Some(self.max_error_m.map_or(e, |m| m.max(e)));
        }
    }

    fn summary(&self, model: &Model, robot: &str, input: &str, total: Duration) -> ReplaySummary {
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
            base_angle_deg: model.base_angle_deg(),
            robot: robot.to_string(),
            input: input.to_string(),
            max_stretch: self.max_stretch,
        }
    }
}

/// The load of a row's pressures, or an error naming the row.
fn row_load(model: &Model, label: &str, line: usize, kpa: &[f64]) -> Result<Load<f64>> {
    let s = model.sections();
    if kpa.len() != s {
        return Err(Error::invalid(format!(
            "{label}:{line}: {} for a robot with {}",
            crate::csv::count(kpa.len(), "pressure"),
            crate::csv::count(s, "section")
        )));
    }
    crate::input::check_pressures_kpa(model.robot(), kpa)
        .map_err(|e| e.context(&format!("{label}:{line}")))?;
    let mut pa = [0.0; MAX_SECTIONS];
    for (p, k) in pa.iter_mut().zip(kpa) {
        *p = k * 1e3;
    }
    model
        .robot()
        .load_from_pressures_pa(&pa[..s])
        .map_err(|e| Error::from(e).context(&format!("{label}:{line}")))
}

/// Checks a row's pressures for `model` (count, finite, within the limits) without
/// solving: what [`replay`] checks of every row before the first solve.
pub fn check_row(model: &Model, label: &str, line: usize, kpa: &[f64]) -> Result<()> {
    row_load(model, label, line, kpa).map(|_| ())
}

/// The replay one row at a time: each row from the previous equilibrium (the first from
/// rest), the totals kept. Rows must have been checked ([`check_row`]); one that was not
/// is an error naming it.
#[derive(Debug)]
pub struct Replayer<'a> {
    model: &'a Model,
    label: &'a str,
    payload_kg: f64,
    prev: Option<Sol>,
    tally: ReplayTally,
    busy: Duration,
}

impl<'a> Replayer<'a> {
    /// A replay on `model`; rows without a payload get `payload_kg`.
    pub fn new(model: &'a Model, label: &'a str, payload_kg: f64, names: Names) -> Result<Self> {
        check_payload(payload_kg, names)?;
        Ok(Replayer {
            model,
            label,
            payload_kg,
            prev: None,
            tally: ReplayTally::default(),
            busy: Duration::ZERO,
        })
    }

    /// Solves one row (from the previous row's equilibrium).
    pub fn step(&mut self, row: &PressureRow) -> Result<ReplayRow> {
        let payload_kg = row.payload_kg.unwrap_or(self.payload_kg);
        let from_rest = self.prev.is_none();
        let t0 = Instant::now();
        let (solution, status) = match &row.pressures_kpa {
            None => (
                None,
                PointStatus::Skipped(row.status.clone().unwrap_or_default()),
            ),
            Some(p) => {
                let load =
                    row_load(self.model, self.label, row.line, p)?.with_payload_kg(payload_kg);
                let result = match &self.prev {
                    Some(s) => self.model.solver().solve_from(s, &load),
                    None => self.model.solver().solve(&load),
                };
                let solved = match result {
                    Ok(s) if s.snap_throughs > 0 => {
                        (Some(s), PointStatus::SnapThrough(s.snap_throughs))
                    }
                    Ok(s) => (Some(s), PointStatus::Ok),
                    Err(e) => (None, PointStatus::Failed(e)),
                };
                self.prev = solved.0;
                solved
            }
        };
        let solve_time = if row.pressures_kpa.is_some() {
            t0.elapsed()
        } else {
            Duration::ZERO
        };
        self.busy += solve_time;
        let out = ReplayRow {
            line: row.line,
            target_m: row.target_m,
            payload_kg,
            solution,
            status,
            solve_time,
            from_rest,
        };
        self.tally.add(&out);
        Ok(out)
    }

    /// The totals so far.
    pub fn summary(&self, robot_label: &str, input: &str) -> ReplaySummary {
        self.tally
            .summary(self.model, robot_label, input, self.busy)
    }
}

/// Runs the forward model over the rows (see the module docs), handing each row to `on_row`
/// as it is solved. Pressures beyond a section's limit or a bad payload are errors naming
/// the row, found before the first solve; a failed solve is the row's status.
pub fn replay<E: From<Error>>(
    req: &ReplayRequest,
    mut on_row: impl FnMut(&ReplayRow) -> Result<(), E>,
) -> Result<ReplaySummary, E> {
    let model = &req.model;
    let mut r = Replayer::new(model, &req.label, req.payload_kg, req.names)?;
    for row in &req.rows {
        if let Some(p) = &row.pressures_kpa {
            check_row(model, &req.label, row.line, p)?;
        }
    }
    for row in &req.rows {
        on_row(&r.step(row)?)?;
    }
    Ok(r.summary(&req.robot_label, &req.label))
}

/// [`replay`] of a [`PressureFile`], read again row by row: memory does not grow with the
/// rows (the file was checked when opened).
pub fn replay_file<E: From<Error>>(
    file: &PressureFile,
    model: &Model,
    robot_label: &str,
    payload_kg: f64,
    names: Names,
    mut on_row: impl FnMut(&ReplayRow) -> Result<(), E>,
) -> Result<ReplaySummary, E> {
    let mut r = Replayer::new(model, file.label(), payload_kg, names)?;
    // The caller's error is kept aside: the row visitor speaks the crate's error.
    let mut theirs: Option<E> = None;
    let walked = file.for_each_row(|row| {
        let out = r.step(row)?;
        match on_row(&out) {
            Ok(()) => Ok(()),
            Err(e) => {
                theirs = Some(e);
                Err(Error::invalid("stopped by the caller"))
            }
        }
    });
    if let Some(e) = theirs {
        return Err(e);
    }
    walked?;
    Ok(r.summary(robot_label, file.label()))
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
