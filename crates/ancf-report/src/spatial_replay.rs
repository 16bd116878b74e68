//! Spatial replay (`ancf replay` on a `dimensions = 3` robot file, Python
//! `SpatialRobot.replay`): a sequence of chamber pressures in, the model's tip path out.
//!
//! The input is the pressure CSV `ancf track` writes for a spatial robot, or any CSV with
//! columns `p1_kpa` … `pN_kpa` (one non-negative pressure per chamber, section by section)
//! and optionally `t_s`, `payload_kg` and a reference tip to compare with:
//! `tip_x_m,tip_y_m,tip_z_m` (the tip `track` reached) if the file has them, otherwise
//! `x_m,y_m,z_m` (the targets). Rows whose pressure fields are all empty (points `track`
//! could not reach) are skipped; the arm stays where it was.
//!
//! The rows are solved in order, each warm-started from the last equilibrium solved (the
//! first from rest), as the arm moves through the sequence. The core's spatial solver has a
//! fixed payload, so a row whose payload differs from the row before is solved from rest
//! (and says so: `from_rest`). Each row reports the stability of its equilibrium (the full
//! spatial tangent; a row on an unstable equilibrium has status `unstable`), the planar
//! replay's snap-through report's counterpart.
//!
//! Every row is checked (counts, numbers, `0 ≤ p ≤ p_max` per chamber, payloads) before the
//! first is solved, so a bad file changes nothing; the file is read twice, line by line, so
//! memory does not grow with the rows.

use std::path::Path;
use std::time::{Duration, Instant};

use ancf_core::{SpatialSolution, SpatialSolver};
use serde::Serialize;

use crate::csv::{Row, Table};
use crate::error::{Error, Result};
use crate::input::{check_payload, num, Names};
use crate::micros;
use crate::replay::{pressure_header, visit_source, Source};
use crate::spatial::{quaternion_of, spatial_error, SpatialModel};

/// One row of a spatial pressure sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialPressureRow {
    /// 1-based line in the file (0 for rows not read from a file).
    pub line: usize,
    /// The row's time, s, if the file has a `t_s` column.
    pub t_s: Option<f64>,
    /// One pressure per chamber, kPa; `None` when the row has none (skipped).
    pub pressures_kpa: Option<Vec<f64>>,
    /// The row's payload, kg (`None`: the default).
    pub payload_kg: Option<f64>,
    /// The tip to compare with, m, if the file gives one.
    pub reference_m: Option<[f64; 3]>,
    /// The row's `status` field, if the file has that column.
    pub status: Option<String>,
}

/// The columns compared with the replayed tip.
const TIP_COLUMNS: [&str; 3] = ["tip_x_m", "tip_y_m", "tip_z_m"];
/// The targets, compared when the file has no tips.
const TARGET_COLUMNS: [&str; 3] = ["x_m", "y_m", "z_m"];

/// The columns `ancf track` writes for a spatial robot (and the pointing directions of a
/// three-section track): known, so they draw no warning.
fn known_column(c: &str) -> bool {
    let chamber = c
        .strip_prefix('p')
        .and_then(|r| r.strip_suffix("_kpa"))
        .is_some_and(|n| n.parse::<usize>().is_ok());
    chamber
        || TIP_COLUMNS.contains(&c)
        || TARGET_COLUMNS.contains(&c)
        || matches!(
            c,
            "t_s" | "payload_kg" | "status" | "forward_solves" | "dir_x" | "dir_y" | "dir_z"
        )
}

/// The columns of a spatial pressure table, found once from its header, and the limits
/// its rows are checked against.
#[derive(Clone, Debug)]
pub struct SpatialPressureColumns {
    pressures: Vec<usize>,
    t_s: Option<usize>,
    payload: Option<usize>,
    reference: Option<[usize; 3]>,
    /// The reference columns' names joined (`tip_x_m,tip_y_m,tip_z_m` or `x_m,y_m,z_m`),
    /// if the table has them.
    pub reference_columns: Option<String>,
    status: Option<usize>,
    /// Limit per chamber, kPa, and the chamber's section (1-based).
    limits: Vec<(f64, usize)>,
    /// One-line warnings about the header (unused columns, an incomplete reference).
    pub warnings: Vec<String>,
}

impl SpatialPressureColumns {
    /// The columns of `t` for `model`: exactly `p1_kpa` … `pN_kpa` among its `p*_kpa`
    /// columns, N the robot's chambers.
    pub fn of(t: &Table, model: &SpatialModel) -> Result<Self> {
        let limits_kpa = model.spec.chamber_limits_kpa();
        let chambers = limits_kpa.len();
        let (pressures, extra) = crate::replay::numbered_pressure_columns(t, chambers)?;
        if let Some(extra) = extra {
            return Err(Error::invalid(format!(
                "{}:{}: header: column {extra:?}, but the spatial robot has {} (p1_kpa … p{chambers}_kpa, one per chamber, section by section)",
                t.label,
                t.header_line,
                crate::csv::count(chambers, "chamber")
            )));
        }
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
                "warning: {at}: {} not used by a spatial replay (known: p1_kpa … p{chambers}_kpa, t_s, payload_kg, tip_x_m,tip_y_m,tip_z_m or x_m,y_m,z_m, status and the other columns track writes)",
                if unknown.len() == 1 {
                    format!("column {} is", unknown[0])
                } else {
                    format!("columns {} are", unknown.join(", "))
                }
            ));
        }
        let find = |names: [&str; 3]| -> (Option<[usize; 3]>, usize) {
            let cols = names.map(|n| t.column(n));
            let given = cols.iter().flatten().count();
            match cols {
                [Some(x), Some(y), Some(z)] => (Some([x, y, z]), given),
                _ => (None, given),
            }
        };
        let (tips, tips_given) = find(TIP_COLUMNS);
        let (targets, targets_given) = find(TARGET_COLUMNS);
        for (names, given) in [(TIP_COLUMNS, tips_given), (TARGET_COLUMNS, targets_given)] {
            if given > 0 && given < 3 {
                warnings.push(format!(
                    "warning: {at}: only some of the columns {} are given: they are not compared (give all three)",
                    names.join(",")
                ));
            }
        }
        let (reference, reference_columns) = match (tips, targets) {
            (Some(c), _) => (Some(c), Some(TIP_COLUMNS.join(","))),
            (None, Some(c)) => (Some(c), Some(TARGET_COLUMNS.join(","))),
            (None, None) => (None, None),
        };
        let mut limits = Vec::with_capacity(chambers);
        for (i, s) in model.spec.robot.sections().iter().enumerate() {
            for _ in 0..s.chambers {
                limits.push((limits_kpa[limits.len()], i + 1));
            }
        }
        Ok(SpatialPressureColumns {
            pressures,
            t_s: t.column("t_s"),
            payload: t.column("payload_kg"),
            reference,
            reference_columns,
            status: t.column("status"),
            limits,
            warnings,
        })
    }

    /// Whether the table has a reference tip to compare with.
    pub fn has_reference(&self) -> bool {
        self.reference.is_some()
    }

    /// Whether the table has a `t_s` column.
    pub fn timed(&self) -> bool {
        self.t_s.is_some()
    }

    /// One row, checked: all its pressures or none (then it is skipped), each in
    /// `[0, p_max]` of its chamber; a payload that is a mass.
    pub fn row(&self, t: &Table, row: &Row) -> Result<SpatialPressureRow> {
        let pressures_kpa = t.all_or_none(row, &self.pressures, "chamber's")?;
        if let Some(p) = &pressures_kpa {
            for (j, (v, (max, section))) in p.iter().zip(&self.limits).enumerate() {
                let col = &t.columns[self.pressures[j]];
                if *v < 0.0 {
                    return Err(Error::invalid(format!(
                        "{}:{}: {col}: {} kPa is negative; a spatial robot's pressures are ≥ 0 (one regulator per chamber)",
                        t.label,
                        row.line,
                        num(*v)
                    )));
                }
                if v > max {
                    return Err(Error::invalid(format!(
                        "{}:{}: {col}: {} kPa is above the limit of chamber {} (section {section}'s max_pressure_kpa {})",
                        t.label,
                        row.line,
                        num(*v),
                        j + 1,
                        num(*max)
                    )));
                }
            }
        }
        let payload_kg = t.optional_payload(row, self.payload)?;
        if let Some(m) = payload_kg {
            check_payload(m, Names::Keys)
                .map_err(|e| e.context(&format!("{}:{}", t.label, row.line)))?;
        }
        let reference_m = match self.reference {
            Some([x, y, z]) => match (
                t.optional_number(row, x)?,
                t.optional_number(row, y)?,
                t.optional_number(row, z)?,
            ) {
                (Some(x), Some(y), Some(z)) => Some([x, y, z]),
                _ => None,
            },
            None => None,
        };
        let t_s = match self.t_s {
            Some(c) => t.optional_number(row, c)?,
            None => None,
        };
        Ok(SpatialPressureRow {
            line: row.line,
            t_s,
            pressures_kpa,
            payload_kg,
            reference_m,
            status: self.status.map(|c| row.fields[c].clone()),
        })
    }
}

/// What the first line of a spatial `ancf track` CSV says: the robot (as given to track)
/// and the payload, kg. `None` if the line is not one.
pub fn spatial_track_origin(first_comment: &str) -> Option<(String, f64)> {
    let rest = first_comment
        .trim()
        .strip_prefix(crate::provenance::PREFIX)?
        .trim_start()
        .strip_prefix("spatial robot ")?;
    let (robot, after) = rest.rsplit_once(", payload ")?;
    let (mass, _) = after.split_once(" kg")?;
    let m = mass.trim().parse::<f64>().ok().filter(|m| m.is_finite())?;
    Some((robot.to_string(), m))
}

/// A spatial pressure file for a model, checked row by row without being held in memory.
#[derive(Clone, Debug)]
pub struct SpatialPressureFile {
    /// The header (no rows) and the first comment (the `# ancf track:` line).
    pub table: Table,
    /// Its columns.
    pub columns: SpatialPressureColumns,
    source: Source,
    /// Data rows.
    pub rows: usize,
    /// Whether any row has a reference tip.
    pub has_reference: bool,
}

impl SpatialPressureFile {
    /// Reads and checks every row of `path` (`-`: standard input) for `model`; nothing is
    /// solved. `on_header` sees the header (and the first comment) before any row is
    /// checked.
    pub fn open(
        path: &Path,
        model: &SpatialModel,
        mut on_header: impl FnMut(&Table) -> Result<()>,
    ) -> Result<Self> {
        let chambers = model.spec.chamber_limits_kpa().len();
        let example = pressure_header(chambers);
        let (source, label) = if path.as_os_str() == "-" {
            let (label, text) = crate::csv::read_text(path)?;
            (Source::Text(text), label)
        } else {
            (Source::File(path.to_path_buf()), path.display().to_string())
        };
        let mut columns: Option<SpatialPressureColumns> = None;
        let (mut rows, mut has_reference) = (0usize, false);
        let table = visit_source(&source, &label, &example, |t, row| {
            if columns.is_none() {
                on_header(t)?;
                columns = Some(SpatialPressureColumns::of(t, model)?);
            }
            let Some(cols) = columns.as_ref() else {
                unreachable!("set above")
            };
            let r = cols.row(t, row)?;
            rows += 1;
            has_reference |= r.reference_m.is_some();
            Ok(())
        })?;
        let columns = match columns {
            Some(c) => c,
            None => {
                on_header(&table)?;
                SpatialPressureColumns::of(&table, model)?
            }
        };
        if rows == 0 {
            return Err(Error::invalid(format!(
                "{label}: no rows (only a header): nothing to replay"
            )));
        }
        Ok(SpatialPressureFile {
            table,
            columns,
            source,
            rows,
            has_reference,
        })
    }

    /// Where the rows come from, for messages.
    pub fn label(&self) -> &str {
        &self.table.label
    }

    /// Hands every row, in order, to `on_row` (the file is read again, line by line).
    pub fn for_each_row(
        &self,
        mut on_row: impl FnMut(&SpatialPressureRow) -> Result<()>,
    ) -> Result<()> {
        let example = pressure_header(self.columns.pressures.len());
        visit_source(&self.source, &self.table.label, &example, |t, row| {
            on_row(&self.columns.row(t, row)?)
        })?;
        Ok(())
    }
}

/// What became of one replayed row.
#[derive(Clone, Debug, PartialEq)]
pub enum SpatialReplayStatus {
    /// Solved; the equilibrium is stable.
    Ok,
    /// Solved, but the equilibrium is unstable: this many unstable modes (the arm would
    /// move off it, e.g. tip sideways).
    Unstable(usize),
    /// No pressures (the row's status, if any).
    Skipped(String),
    /// No equilibrium found (why).
    Failed(String),
}

impl SpatialReplayStatus {
    /// The status column: `ok`, `unstable: N unstable modes`, `skipped: …`, `failed: …`.
    pub fn label(&self) -> String {
        match self {
            SpatialReplayStatus::Ok => "ok".into(),
            SpatialReplayStatus::Unstable(n) => format!(
                "unstable: {} (the full spatial tangent is not positive definite)",
                crate::csv::count(*n, "unstable mode")
            ),
            SpatialReplayStatus::Skipped(s) if s.is_empty() => "skipped: no pressures".into(),
            SpatialReplayStatus::Skipped(s) => format!("skipped: {s}"),
            SpatialReplayStatus::Failed(why) => format!("failed: {why}"),
        }
    }
}

/// One replayed row.
#[derive(Clone, Debug)]
pub struct SpatialReplayRow {
    /// The row as read.
    pub input: SpatialPressureRow,
    /// Payload used, kg.
    pub payload_kg: f64,
    /// The equilibrium, unless skipped or failed.
    pub solution: Option<SpatialSolution<f64>>,
    /// What happened.
    pub status: SpatialReplayStatus,
    /// Time of the forward solve.
    pub solve_time: Duration,
    /// Whether the row was solved from rest (the first solved, or a new payload).
    pub from_rest: bool,
}

impl SpatialReplayRow {
    /// The replayed tip, m.
    pub fn tip_m(&self) -> Option<[f64; 3]> {
        let t = self.solution.as_ref()?.tip.position_m;
        Some([t.x, t.y, t.z])
    }

    /// Distance from the replayed tip to the row's reference, m.
    pub fn error_m(&self) -> Option<f64> {
        let (t, r) = (self.tip_m()?, self.input.reference_m?);
        Some(((t[0] - r[0]).powi(2) + (t[1] - r[1]).powi(2) + (t[2] - r[2]).powi(2)).sqrt())
    }

    /// The row's report: one entry of `points` in `ancf replay --json`.
    pub fn report(&self) -> SpatialReplayRowReport {
        let s = self.solution.as_ref();
        SpatialReplayRowReport {
            line: self.input.line,
            t_s: self.input.t_s,
            pressures_kpa: self.input.pressures_kpa.clone(),
            payload_kg: self.payload_kg,
            tip_m: self.tip_m(),
            tip_quaternion: s.map(|s| quaternion_of(&s.tip.rotation)),
            reference_m: self.input.reference_m,
            error_mm: self.error_m().map(|e| e * 1e3),
            status: self.status.label(),
            stable: s.map(|s| s.stable),
            negative_pivots: s.map(|s| s.negative_pivots),
            iterations: s.map(|s| s.iterations),
            residual_n_m: s.map(|s| s.residual_n_m),
        }
    }
}

/// One row of `ancf replay --json` on a spatial robot (its keys are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpatialReplayRowReport {
    /// 1-based line in the input (0 for rows not from a file).
    pub line: usize,
    /// The row's time, s, if given.
    pub t_s: Option<f64>,
    /// The row's pressures, kPa, one per chamber (`null` if skipped).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Payload used, kg.
    pub payload_kg: f64,
    /// Replayed tip `[x, y, z]`, m (`null` if not solved).
    pub tip_m: Option<[f64; 3]>,
    /// Replayed tip orientation, unit quaternion `[w, x, y, z]`.
    pub tip_quaternion: Option<[f64; 4]>,
    /// The file's tip (or target) the replay is compared with, m.
    pub reference_m: Option<[f64; 3]>,
    /// Distance from the replayed tip to the reference, mm.
    pub error_mm: Option<f64>,
    /// `ok`, `unstable: …`, `skipped: …` or `failed: …`.
    pub status: String,
    /// Whether the full spatial tangent is positive definite.
    pub stable: Option<bool>,
    /// Unstable modes (negative pivots of the tangent).
    pub negative_pivots: Option<usize>,
    /// Newton iterations.
    pub iterations: Option<usize>,
    /// Largest generalised force left, N·m.
    pub residual_n_m: Option<f64>,
}

/// Totals of a spatial replay: the `summary` of `ancf replay --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpatialReplaySummary {
    /// Always 3.
    pub dimensions: u32,
    /// Rows in the input.
    pub rows: usize,
    /// Rows solved.
    pub solved: usize,
    /// Rows without pressures.
    pub skipped: usize,
    /// Rows whose solve failed.
    pub failed: usize,
    /// Rows solved onto an unstable equilibrium.
    pub unstable: usize,
    /// Input lines of the first few rows not ok (unstable, failed).
    pub first_not_ok_lines: Vec<usize>,
    /// The columns compared with (`tip_x_m,tip_y_m,tip_z_m` or `x_m,y_m,z_m`), if any.
    pub reference: Option<String>,
    /// Largest distance from a replayed tip to its reference, mm.
    pub max_error_mm: Option<f64>,
    /// Mean distance to the references, mm.
    pub mean_error_mm: Option<f64>,
    /// Mean forward-solve time per solved row, µs.
    pub mean_solve_us: f64,
    /// Longest forward solve, µs.
    pub max_solve_us: f64,
    /// Wall time of all solves, ms.
    pub total_ms: f64,
    /// Payload of rows without their own, kg.
    pub payload_kg: f64,
    /// The robot.
    pub robot: String,
    /// The input.
    pub input: String,
}

/// The replay one row at a time: each row from the last equilibrium solved at the same
/// payload (the first from rest). Rows must have been checked
/// ([`SpatialPressureColumns::row`]).
#[derive(Debug)]
pub struct SpatialReplayer<'a> {
    model: &'a SpatialModel,
    payload_kg: f64,
    /// The solver of the current payload, and whether it has solved a row.
    solver: Option<(f64, SpatialSolver<f64>, bool)>,
    s: SpatialReplaySummary,
    errors: usize,
    error_sum_m: f64,
    busy: Duration,
}

/// How many not-ok lines the summary lists.
const FIRST_NOT_OK: usize = 5;

impl<'a> SpatialReplayer<'a> {
    /// A replay on `model`; rows without a payload get `payload_kg`.
    pub fn new(
        model: &'a SpatialModel,
        input: &str,
        reference: Option<String>,
        payload_kg: f64,
        names: Names,
    ) -> Result<Self> {
        check_payload(payload_kg, names)?;
        Ok(SpatialReplayer {
            model,
            payload_kg,
            solver: None,
            s: SpatialReplaySummary {
                dimensions: 3,
                rows: 0,
                solved: 0,
                skipped: 0,
                failed: 0,
                unstable: 0,
                first_not_ok_lines: Vec::new(),
                reference,
                max_error_mm: None,
                mean_error_mm: None,
                mean_solve_us: 0.0,
                max_solve_us: 0.0,
                total_ms: 0.0,
                payload_kg,
                robot: model.label.clone(),
                input: input.to_string(),
            },
            errors: 0,
            error_sum_m: 0.0,
            busy: Duration::ZERO,
        })
    }

    /// The solver for `payload_kg` (a new one, cold, when the payload changes).
    fn solver_for(&mut self, payload_kg: f64) -> Result<&mut (f64, SpatialSolver<f64>, bool)> {
        let same = self
            .solver
            .as_ref()
            .is_some_and(|(m, _, _)| m.to_bits() == payload_kg.to_bits());
        if !same {
            let robot = self
                .model
                .spec
                .robot
                .with_payload(payload_kg)
                .map_err(spatial_error)?;
            self.solver = Some((payload_kg, SpatialSolver::new(robot), false));
        }
        Ok(self.solver.get_or_insert_with(|| unreachable!("set above")))
    }

    /// Solves one row (from the last equilibrium solved at its payload).
    pub fn step(&mut self, row: &SpatialPressureRow) -> Result<SpatialReplayRow> {
        let payload_kg = row.payload_kg.unwrap_or(self.payload_kg);
        let (solution, status, from_rest, solve_time) = match &row.pressures_kpa {
            None => (
                None,
                SpatialReplayStatus::Skipped(row.status.clone().unwrap_or_default()),
                false,
                Duration::ZERO,
            ),
            Some(p) => {
                let (_, solver, used) = self.solver_for(payload_kg)?;
                let from_rest = !*used;
                let t0 = Instant::now();
                let result = solver.solve(p);
                let dt = t0.elapsed();
                match result {
                    Ok(s) if s.tip.position_m.iter().all(|v| v.is_finite()) => {
                        *used = true;
                        let status = if s.stable {
                            SpatialReplayStatus::Ok
                        } else {
                            SpatialReplayStatus::Unstable(s.negative_pivots)
                        };
                        (Some(s), status, from_rest, dt)
                    }
                    Ok(_) => {
                        solver.reset();
                        *used = false;
                        (
                            None,
                            SpatialReplayStatus::Failed("the solve left finite numbers".into()),
                            from_rest,
                            dt,
                        )
                    }
                    Err(e) => (
                        None,
                        SpatialReplayStatus::Failed(e.to_string()),
                        from_rest,
                        dt,
                    ),
                }
            }
        };
        let out = SpatialReplayRow {
            input: row.clone(),
            payload_kg,
            solution,
            status,
            solve_time,
            from_rest,
        };
        self.tally(&out);
        Ok(out)
    }

    fn tally(&mut self, row: &SpatialReplayRow) {
        let s = &mut self.s;
        s.rows += 1;
        match &row.status {
            SpatialReplayStatus::Ok => {}
            SpatialReplayStatus::Unstable(_) => s.unstable += 1,
            SpatialReplayStatus::Skipped(_) => s.skipped += 1,
            SpatialReplayStatus::Failed(_) => s.failed += 1,
        }
        if matches!(
            row.status,
            SpatialReplayStatus::Unstable(_) | SpatialReplayStatus::Failed(_)
        ) && s.first_not_ok_lines.len() < FIRST_NOT_OK
        {
            s.first_not_ok_lines.push(row.input.line);
        }
        if row.input.pressures_kpa.is_some() {
            self.busy += row.solve_time;
            let us = micros(row.solve_time);
            s.max_solve_us = s.max_solve_us.max(us);
        }
        if row.solution.is_some() {
            s.solved += 1;
        }
        if let Some(e) = row.error_m() {
            self.errors += 1;
            self.error_sum_m += e;
            s.max_error_mm = Some(s.max_error_mm.map_or(e * 1e3, |m| m.max(e * 1e3)));
        }
    }

    /// The totals so far.
    pub fn summary(&self) -> SpatialReplaySummary {
        let mut s = self.s.clone();
        let solves = s.solved + s.failed;
        s.mean_solve_us = if solves == 0 {
            0.0
        } else {
            micros(self.busy) / solves as f64
        };
        s.total_ms = self.busy.as_secs_f64() * 1e3;
        s.mean_error_mm = (self.errors > 0).then(|| self.error_sum_m / self.errors as f64 * 1e3);
        s
    }
}

/// Replays rows already in memory (Python's `SpatialRobot.replay`): every row is checked
/// ([`check_pressures`]) before the first is solved; each row goes to `on_row` as it is
/// solved.
pub fn spatial_replay<E: From<Error>>(
    model: &SpatialModel,
    rows: &[SpatialPressureRow],
    payload_kg: f64,
    names: Names,
    mut on_row: impl FnMut(&SpatialReplayRow) -> std::result::Result<(), E>,
) -> std::result::Result<SpatialReplaySummary, E> {
    let mut r = SpatialReplayer::new(model, "pressures_kpa", None, payload_kg, names)?;
    for (i, row) in rows.iter().enumerate() {
        if let Some(p) = &row.pressures_kpa {
            check_pressures(model, p, names).map_err(|e| e.context(&format!("row {i}")))?;
        }
    }
    for row in rows {
        on_row(&r.step(row)?)?;
    }
    Ok(r.summary())
}

/// Checks one row of chamber pressures for `model`: the count, finite, `0 ≤ p ≤ p_max`.
pub fn check_pressures(model: &SpatialModel, p: &[f64], names: Names) -> Result<()> {
    let limits = model.spec.chamber_limits_kpa();
    let key = names.of("pressures_kpa");
    if p.len() != limits.len() {
        return Err(Error::invalid(format!(
            "{key}: {} values given for a spatial robot with {} (one per chamber, section by section)",
            p.len(),
            crate::csv::count(limits.len(), "chamber")
        )));
    }
    for (j, (v, max)) in p.iter().zip(&limits).enumerate() {
        if !v.is_finite() || *v < 0.0 {
            return Err(Error::invalid(format!(
                "{key}: chamber {} has {} kPa; a spatial robot's pressures are finite and ≥ 0 (one regulator per chamber)",
                j + 1,
                num(*v)
            )));
        }
        if v > max {
            return Err(Error::invalid(format!(
                "{key}: chamber {} has {} kPa, above its section's max_pressure_kpa {}",
                j + 1,
                num(*v),
                num(*max)
            )));
        }
    }
    Ok(())
}

/// Replays a [`SpatialPressureFile`], read again row by row (it was checked when opened).
pub fn spatial_replay_file<E: From<Error>>(
    file: &SpatialPressureFile,
    model: &SpatialModel,
    payload_kg: f64,
    names: Names,
    mut on_row: impl FnMut(&SpatialReplayRow) -> std::result::Result<(), E>,
) -> std::result::Result<SpatialReplaySummary, E> {
    let mut r = SpatialReplayer::new(
        model,
        file.label(),
        file.columns.reference_columns.clone(),
        payload_kg,
        names,
    )?;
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
    Ok(r.summary())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_track_line_is_read_back() {
        assert_eq!(
            spatial_track_origin("# ancf track: spatial robot a, b.toml, payload 0.02 kg, pressures one per chamber, section by section"),
            Some(("a, b.toml".to_string(), 0.02))
        );
        assert_eq!(
            spatial_track_origin("# ancf track: robot=x robot_sha256=y"),
            None
        );
        assert_eq!(spatial_track_origin("# hand-written"), None);
    }

    #[test]
    fn statuses_read_as_words() {
        assert_eq!(SpatialReplayStatus::Ok.label(), "ok");
        assert!(SpatialReplayStatus::Unstable(1)
            .label()
            .starts_with("unstable: 1 unstable mode "));
        assert_eq!(
            SpatialReplayStatus::Skipped("unreachable: far".into()).label(),
            "skipped: unreachable: far"
        );
    }
}
