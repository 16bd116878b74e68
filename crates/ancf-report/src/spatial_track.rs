//! Spatial inverse and track (`ancf inverse` / `ancf track` on a `dimensions = 3` robot
//! file): tip targets `[x, y, z]` in, one pressure per chamber out, by the core's
//! [`SpatialInverse`] (least `Σ (p/p_max)²` with `0 ≤ p ≤ p_max`).
//!
//! A track solves its points in order, each warm-started from the previous answer (the
//! core keeps the last solved point across an unreachable one), so consecutive pressures
//! are continuous along a continuous trajectory. Rows are handed to a callback as they are
//! solved; only totals are kept. Separate from the planar [`crate::track`], whose keys and
//! output stay exactly as they are.

use std::path::Path;
use std::time::Instant;

use ancf_core::nalgebra::Vector3;
use ancf_core::{
    SpatialInverse, SpatialInverseError, SpatialSolution, TipPressureJacobian,
    MAX_SPATIAL_PRESSURES,
};
use serde::Serialize;

use crate::csv::Table;
use crate::error::{Error, ErrorKind, Result};
use crate::input::{check_payload, num, Names};
use crate::micros;
use crate::spatial::{spatial_error, SpatialModel};

/// The header a spatial trajectory CSV should have (`t_s` optional).
pub const SPATIAL_TRAJECTORY_HEADER: &str = "x_m,y_m,z_m";

/// How many unreachable lines the summary lists.
pub const FIRST_UNREACHABLE: usize = 5;

/// One tip target of a spatial trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpatialTarget {
    /// Line in the input (1-based; 0 for targets not read from a file).
    pub line: usize,
    /// Time of the point, s, if the trajectory has a `t_s` column.
    pub t_s: Option<f64>,
    /// Tip target `[x, y, z]`, m (global frame).
    pub target_m: [f64; 3],
    /// For a pointing target (columns `dir_x, dir_y, dir_z`), the direction of the tip
    /// tangent `d₃`, unitless, normalised; `None`: position only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
}

/// The optional direction columns of a spatial trajectory (all three or none).
pub const SPATIAL_DIRECTION_COLUMNS: [&str; 3] = ["dir_x", "dir_y", "dir_z"];

/// `direction` normalised, or a one-line error naming `what` if it is zero or not finite.
pub fn unit_direction(direction: [f64; 3], what: &str) -> Result<[f64; 3]> {
    let big = direction.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(direction.iter().all(|v| v.is_finite()) && big > 0.0) {
        return Err(Error::invalid(format!(
            "{what}: the direction ({}, {}, {}) must be finite and non-zero (unitless; it is normalised)",
            num(direction[0]),
            num(direction[1]),
            num(direction[2])
        )));
    }
    let d = direction.map(|v| v / big);
    let size = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    Ok(d.map(|v| v / size))
}

/// A spatial trajectory: its label and targets, all checked before any is solved (a bad
/// file changes nothing).
#[derive(Clone, Debug)]
pub struct SpatialTrajectory {
    /// The path as given.
    pub label: String,
    /// Columns not used (neither `x_m, y_m, z_m` nor `t_s`).
    pub ignored_columns: Vec<String>,
    /// The targets, in order.
    pub points: Vec<SpatialTarget>,
}

impl SpatialTrajectory {
    /// Reads a CSV with columns `x_m,y_m,z_m` (m), an optional `t_s` (s) and optional
    /// `dir_x,dir_y,dir_z` (the tip tangent's direction, unitless, normalised; all three or
    /// none).
    pub fn read(path: &Path) -> Result<Self> {
        let table = Table::read_expecting(path, SPATIAL_TRAJECTORY_HEADER)?;
        Self::from_table(&table)
    }

    /// The targets of a parsed table.
    pub fn from_table(table: &Table) -> Result<Self> {
        let cols = [
            table.require("x_m")?,
            table.require("y_m")?,
            table.require("z_m")?,
        ];
        let t_col = table.column("t_s");
        let dir_cols = SPATIAL_DIRECTION_COLUMNS.map(|c| table.column(c));
        let dir_cols = match dir_cols {
            [Some(a), Some(b), Some(c)] => Some([a, b, c]),
            [None, None, None] => None,
            _ => {
                return Err(Error::invalid(format!(
                "{}: the direction columns dir_x, dir_y, dir_z go together: give all three or none",
                table.label
            )))
            }
        };
        let mut points = Vec::with_capacity(table.rows.len());
        let mut last_t: Option<f64> = None;
        for row in &table.rows {
            let target_m = [
                table.number(row, cols[0])?,
                table.number(row, cols[1])?,
                table.number(row, cols[2])?,
            ];
            let t_s = match t_col {
                Some(c) => table.optional_number(row, c)?,
                None => None,
            };
            if let (Some(t), Some(prev)) = (t_s, last_t) {
                if t < prev {
                    return Err(Error::invalid(format!(
                        "{}:{}: t_s: {} s is before the previous point's {} s (times must not decrease)",
                        table.label,
                        row.line,
                        num(t),
                        num(prev)
                    )));
                }
            }
            last_t = t_s.or(last_t);
            let direction = match dir_cols {
                Some(c) => Some(unit_direction(
                    [
                        table.number(row, c[0])?,
                        table.number(row, c[1])?,
                        table.number(row, c[2])?,
                    ],
                    &format!("{}:{}: dir_x, dir_y, dir_z", table.label, row.line),
                )?),
                None => None,
            };
            points.push(SpatialTarget {
                line: row.line,
                t_s,
                target_m,
                direction,
            });
        }
        if points.is_empty() {
            return Err(Error::invalid(format!(
                "{}: no points (expected rows under the header {SPATIAL_TRAJECTORY_HEADER})",
                table.label
            )));
        }
        let ignored_columns = table
            .columns
            .iter()
            .filter(|c| {
                !matches!(
                    c.as_str(),
                    "x_m" | "y_m" | "z_m" | "t_s" | "dir_x" | "dir_y" | "dir_z"
                )
            })
            .cloned()
            .collect();
        Ok(SpatialTrajectory {
            label: table.label.clone(),
            ignored_columns,
            points,
        })
    }
}

/// What became of one target.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpatialStatus {
    /// Reached within the tolerance.
    Ok,
    /// No pressures within the limits reach it (from this branch).
    Unreachable,
    /// The solve failed on the way (singular tangent, no equilibrium).
    Failed,
    /// Reached, but not continuously from the previous point reached: the pressures or the
    /// backbone changed far more than the target's step explains (see [`JUMP_RATIO`]), so
    /// the arm would jump here. The pressures are given; `reason` says which test fired.
    BranchJump,
}

impl SpatialStatus {
    /// The label of the status column.
    pub fn label(&self) -> &'static str {
        match self {
            SpatialStatus::Ok => "ok",
            SpatialStatus::Unreachable => "unreachable",
            SpatialStatus::Failed => "failed",
            SpatialStatus::BranchJump => "branch-jump",
        }
    }
}

/// One solved (or refused) target: the row of `ancf track` on a spatial robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpatialTrackRow {
    /// The target.
    #[serde(flatten)]
    pub target: SpatialTarget,
    /// Whether it was reached (`ok` or `branch-jump`), and continuously.
    pub status: SpatialStatus,
    /// One pressure per chamber, section by section, kPa (each in `[0, p_max]`); `None`
    /// when not reached.
    pub pressures_kpa: Option<Vec<f64>>,
    /// The tip at those pressures, m; `None` when not reached.
    pub tip_m: Option<[f64; 3]>,
    /// Tip-to-target distance, m (for an unreachable point, the closest reached).
    pub distance_m: Option<f64>,
    /// For a pointing target, the tip tangent `d₃` reached (unitless); `None` otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tip_direction: Option<[f64; 3]>,
    /// For a pointing target, the angle between the tip tangent and the direction, degrees
    /// (for an unreachable point, at the closest pose reached).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction_error_deg: Option<f64>,
    /// Why the point was not reached, or why it is a branch jump (one line); `None` when ok.
    pub reason: Option<String>,
    /// Forward solves taken.
    pub forward_solves: usize,
    /// Solve time, µs.
    pub solve_us: f64,
}

/// Totals of a spatial track (the `summary` of `--json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpatialTrackSummary {
    /// Always 3.
    pub dimensions: u32,
    /// The trajectory file.
    pub trajectory: String,
    /// The robot file.
    pub robot: String,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Points.
    pub points: usize,
    /// Points reached continuously (status `ok`).
    pub ok: usize,
    /// Points out of reach.
    pub unreachable: usize,
    /// Points whose solve failed.
    pub failed: usize,
    /// Input lines of the first few points not reached.
    pub first_not_ok_lines: Vec<usize>,
    /// Points reached, but by a jump from the previous point (status `branch-jump`).
    pub branch_jumps: usize,
    /// Input lines of the first few branch jumps.
    pub first_branch_jump_lines: Vec<usize>,
    /// Largest pressure commanded, kPa (`None` if no point was reached; branch jumps count).
    pub max_pressure_kpa: Option<f64>,
    /// Largest tip-to-target distance of the points reached, m.
    pub max_distance_m: Option<f64>,
    /// Mean solve time per point, µs.
    pub mean_solve_us: f64,
    /// Largest solve time of a point, µs.
    pub max_solve_us: f64,
}

/// A spatial inverse or track.
#[derive(Clone, Debug)]
pub struct SpatialTrackRequest<'a> {
    /// The robot.
    pub model: &'a SpatialModel,
    /// The targets.
    pub points: &'a [SpatialTarget],
    /// The trajectory's label (for the summary).
    pub trajectory: String,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// How messages name the inputs.
    pub names: Names,
}

/// The core's inverse for this robot and payload, with the file's pressure limits.
fn inverse_for(model: &SpatialModel, payload_kg: f64, names: Names) -> Result<SpatialInverse<f64>> {
    check_payload(payload_kg, names)?;
    let robot = model
        .spec
        .robot
        .with_payload(payload_kg)
        .map_err(spatial_error)?;
    SpatialInverse::new(robot, &model.spec.chamber_limits_kpa())
        .map_err(|e| Error::invalid(e.to_string()))
}

/// Solves one target on `inv` into a row. Pressures above a limit are never reported
/// as reached (the core bounds them; this is checked again, since they are commanded).
fn solve_row(
    inv: &mut SpatialInverse<f64>,
    target: SpatialTarget,
) -> Result<(SpatialTrackRow, Option<Reached>)> {
    let [x, y, z] = target.target_m;
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return Err(Error::invalid(format!(
            "target_m: ({}, {}, {}) m is not finite",
            num(x),
            num(y),
            num(z)
        )));
    }
    let start = Instant::now();
    let result = match target.direction {
        Some([a, b, c]) => inv.solve_pointing(Vector3::new(x, y, z), Vector3::new(a, b, c)),
        None => inv.solve(Vector3::new(x, y, z)),
    };
    let solve_us = micros(start.elapsed());
    let mut row = SpatialTrackRow {
        target,
        status: SpatialStatus::Ok,
        pressures_kpa: None,
        tip_m: None,
        distance_m: None,
        tip_direction: None,
        direction_error_deg: None,
        reason: None,
        forward_solves: 0,
        solve_us,
    };
    let mut reached = None;
    match result {
        Ok(sol) => {
            let p = sol.pressures_kpa();
            let within = p
                .iter()
                .zip(inv.limits_kpa())
                .all(|(v, max)| v.is_finite() && *v >= 0.0 && v <= max);
            let t = sol.equilibrium.tip.position_m;
            let tip = [t.x, t.y, t.z];
            if !within || !tip.iter().all(|v| v.is_finite()) {
                inv.reset();
                row.status = SpatialStatus::Failed;
                row.reason = Some("the solve left the pressure limits".into());
            } else {
                row.pressures_kpa = Some(p.iter().map(|v| v + 0.0).collect());
                row.tip_m = Some(tip);
                row.distance_m = Some(sol.distance_m);
                row.forward_solves = sol.forward_solves;
                if let Some(a) = sol.direction_error_rad {
                    let d = sol.equilibrium.tip.rotation.column(2);
                    row.tip_direction = Some([d.x, d.y, d.z]);
                    row.direction_error_deg = Some(a.to_degrees());
                }
                // The answer's sensitivity, for the next point's continuity test (the
                // inverse's solver is at the answer, checked).
                reached = Some(Reached {
                    target,
                    pressures_kpa: p.to_vec(),
                    equilibrium: sol.equilibrium,
                    sensitivity: inv
                        .answer_sensitivity()
                        .copied()
                        .or_else(|| inv.solver().tip_pressure_jacobian()),
                });
            }
        }
        Err(
            e @ SpatialInverseError::Unreachable {
                distance_m,
                angle_rad,
            },
        ) => {
            row.status = SpatialStatus::Unreachable;
            row.distance_m = distance_m.is_finite().then_some(distance_m);
            row.direction_error_deg = angle_rad.filter(|a| a.is_finite()).map(f64::to_degrees);
            row.reason = Some(e.to_string());
        }
        Err(e @ (SpatialInverseError::InvalidTarget | SpatialInverseError::InvalidDirection)) => {
            return Err(Error::invalid(e.to_string()))
        }
        Err(e) => {
            row.status = SpatialStatus::Failed;
            row.reason = Some(e.to_string());
        }
    }
    Ok((row, reached))
}

impl SpatialModel {
    /// The pressures that put the tip at one target, solved cold. An unreachable target is
    /// an error of kind [`ErrorKind::Unreachable`] with the closest distance.
    pub fn inverse(
        &self,
        target_m: [f64; 3],
        payload_kg: f64,
        names: Names,
    ) -> Result<SpatialTrackRow> {
        self.inverse_pointing(target_m, None, payload_kg, names)
    }

    /// [`inverse`](Self::inverse) with, optionally, the direction of the tip tangent
    /// (unitless, normalised; zero or non-finite is refused): the core's pointing inverse.
    pub fn inverse_pointing(
        &self,
        target_m: [f64; 3],
        direction: Option<[f64; 3]>,
        payload_kg: f64,
        names: Names,
    ) -> Result<SpatialTrackRow> {
        let direction = direction
            .map(|d| unit_direction(d, &names.of("direction")))
            .transpose()?;
        let mut inv = inverse_for(self, payload_kg, names)?;
        let (row, _) = solve_row(
            &mut inv,
            SpatialTarget {
                line: 0,
                t_s: None,
                target_m,
                direction,
            },
        )?;
        match row.status {
            SpatialStatus::Ok => Ok(row),
            SpatialStatus::Unreachable => Err(Error::new(
                ErrorKind::Unreachable,
                row.reason.unwrap_or_default(),
            )),
            SpatialStatus::Failed => Err(Error::new(
                ErrorKind::NoEquilibrium,
                row.reason.unwrap_or_default(),
            )),
            // A single cold solve has no previous point to jump from.
            SpatialStatus::BranchJump => Ok(row),
        }
    }
}

/// Tracks the targets in order, warm-started point to point; each row goes to `on_row` as
/// it is solved. Unreachable points are rows (status), not errors; the next point starts
/// from the last one reached. A point reached by a jump from the last one reached (see
/// [`continuity`]) is a `branch-jump` row, with its pressures.
pub fn spatial_track<E: From<Error>>(
    req: &SpatialTrackRequest<'_>,
    mut on_row: impl FnMut(&SpatialTrackRow) -> std::result::Result<(), E>,
) -> std::result::Result<SpatialTrackSummary, E> {
    let mut inv = inverse_for(req.model, req.payload_kg, req.names)?;
    let limits = inv.limits_kpa().to_vec();
    let length_m = inv.solver().robot().length_m();
    let mut s = SpatialTrackSummary {
        dimensions: 3,
        trajectory: req.trajectory.clone(),
        robot: req.model.label.clone(),
        payload_kg: req.payload_kg,
        points: 0,
        ok: 0,
        unreachable: 0,
        failed: 0,
        first_not_ok_lines: Vec::new(),
        branch_jumps: 0,
        first_branch_jump_lines: Vec::new(),
        max_pressure_kpa: None,
        max_distance_m: None,
        mean_solve_us: 0.0,
        max_solve_us: 0.0,
    };
    let mut total_us = 0.0;
    // The last point reached: the arm is there when the next one is commanded.
    let mut last: Option<Reached> = None;
    for &target in req.points {
        let (mut row, reached) = solve_row(&mut inv, target)?;
        if let (Some(prev), Some(now)) = (&last, &reached) {
            if let Some(why) = continuity(prev, now, &limits, length_m).jump() {
                row.status = SpatialStatus::BranchJump;
                row.reason = Some(why);
            }
        }
        if reached.is_some() {
            last = reached;
        }
        s.points += 1;
        total_us += row.solve_us;
        s.max_solve_us = s.max_solve_us.max(row.solve_us);
        match row.status {
            SpatialStatus::Ok | SpatialStatus::BranchJump => {
                if row.status == SpatialStatus::Ok {
                    s.ok += 1;
                } else {
                    s.branch_jumps += 1;
                    if s.first_branch_jump_lines.len() < FIRST_UNREACHABLE {
                        s.first_branch_jump_lines.push(row.target.line);
                    }
                }
                let pmax = row
                    .pressures_kpa
                    .as_deref()
                    .unwrap_or_default()
                    .iter()
                    .fold(0.0f64, |a, v| a.max(*v));
                s.max_pressure_kpa = Some(s.max_pressure_kpa.map_or(pmax, |m| m.max(pmax)));
                if let Some(d) = row.distance_m {
                    s.max_distance_m = Some(s.max_distance_m.map_or(d, |m| m.max(d)));
                }
            }
            SpatialStatus::Unreachable => s.unreachable += 1,
            SpatialStatus::Failed => s.failed += 1,
        }
        let reached_any = matches!(row.status, SpatialStatus::Ok | SpatialStatus::BranchJump);
        if !reached_any && s.first_not_ok_lines.len() < FIRST_UNREACHABLE {
            s.first_not_ok_lines.push(row.target.line);
        }
        on_row(&row)?;
    }
    s.mean_solve_us = total_us / s.points.max(1) as f64;
    Ok(s)
}

/// A point reached: what the continuity test of the next one needs.
#[derive(Clone, Debug)]
pub struct Reached {
    /// Its target.
    pub target: SpatialTarget,
    /// Its pressures, kPa.
    pub pressures_kpa: Vec<f64>,
    /// Its equilibrium (tip, backbone).
    pub equilibrium: SpatialSolution<f64>,
    /// `∂tip/∂p` at it (`None` if the solver had none: the pressure test is then skipped).
    pub sensitivity: Option<TipPressureJacobian<f64>>,
}

/// The pressure test: a point is a branch jump when its pressures (scaled by the limits,
/// 2-norm) changed more than this many times the first-order prediction for the target's
/// step. Measured: at most 4.3 on the smooth tracks (the shipped circle 1.8, the hanging
/// 4 cm circle 2.5, the pointing circle 1.7, the horizontal arm's vertical circle 4.3 just
/// before its branch ends), 90 at that known jump.
pub const JUMP_RATIO: f64 = 10.0;
/// …and some chamber changed by at least this fraction of its limit (so that no
/// rounding-level change of a repeated target counts).
pub const JUMP_FLOOR: f64 = 0.05;
/// The shape test (a snap): the backbone's largest node displacement over the tip's step
/// (`|Δr_tip| + L |Δd₃|`, `L` the arm's length). Measured: at most 5.2 on the smooth tracks
/// (the horizontal arm next to its workspace's edge; 1.0–1.1 elsewhere), 69 at the known
/// jump.
pub const SNAP_RATIO: f64 = 10.0;
/// …and the largest node moved at least this fraction of the arm's length.
pub const SNAP_FLOOR: f64 = 0.01;

/// The continuity measures from one point reached to the next (see [`continuity`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continuity {
    /// Largest pressure change, kPa, and its chamber (0-based).
    pub max_change_kpa: (f64, usize),
    /// Largest pressure change as a fraction of that chamber's limit.
    pub max_change_fraction: f64,
    /// `|Δx| / |δ|`: the scaled pressures' change over the first-order prediction `δ` for
    /// the target's step (`None` without a sensitivity, or when no step within the bounds
    /// is predicted).
    pub pressure_ratio: Option<f64>,
    /// Largest backbone node displacement, m.
    pub backbone_m: f64,
    /// The tip's step `|Δr_tip| + L |Δd₃|`, m.
    pub tip_step_m: f64,
    /// The arm's length, m.
    pub length_m: f64,
}

impl Continuity {
    /// `backbone_m / tip_step_m` (infinite for a backbone that moved with the tip still).
    pub fn snap_ratio(&self) -> f64 {
        if self.tip_step_m > 0.0 {
            self.backbone_m / self.tip_step_m
        } else if self.backbone_m > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    }

    /// Why this step is a branch jump (one line), or `None` when it is continuous.
    pub fn jump(&self) -> Option<String> {
        let (dp, chamber) = self.max_change_kpa;
        if let Some(r) = self.pressure_ratio {
            if r > JUMP_RATIO && self.max_change_fraction >= JUMP_FLOOR {
                return Some(format!(
                    "from the previous point reached, the pressures changed {r:.0}× as much as its sensitivity predicts for the target's step (chamber {} by {dp:.1} kPa); the arm would jump here",
                    chamber + 1
                ));
            }
        }
        let snap = self.snap_ratio();
        if snap > SNAP_RATIO && self.backbone_m >= SNAP_FLOOR * self.length_m {
            return Some(format!(
                "from the previous point reached, the backbone moved {:.1} mm for a {:.2} mm step of the tip (chamber {} by {dp:.1} kPa); the arm would jump here",
                self.backbone_m * 1e3,
                self.tip_step_m * 1e3,
                chamber + 1
            ));
        }
        None
    }
}

/// How continuous the step from `prev` to `now` is (both reached; `limits_kpa` one per
/// chamber, `length_m` the arm's).
///
/// The pressure test compares the change with the first-order prediction from `prev`'s
/// sensitivity: the least scaled change `δ` (`x = p / p_max`) with `A δ = Δg` for the
/// goal's step `Δg` (the tip target's, and for a pointing target the direction's, as the
/// inverse's rows `2L b·(∂θ/∂p × d₃)`), chambers that would leave `[0, 1]` held on their
/// bound. Along a branch the change is `δ` plus a second-order term; a jump to another
/// answer is of order one whatever the step. The shape test catches the equilibrium
/// jumping with pressures that barely change (a snap).
pub fn continuity(prev: &Reached, now: &Reached, limits_kpa: &[f64], length_m: f64) -> Continuity {
    let n = now.pressures_kpa.len().min(prev.pressures_kpa.len());
    let mut max_change_kpa = (0.0f64, 0usize);
    let mut max_change_fraction = 0.0f64;
    let mut dx = [0.0; MAX_SPATIAL_PRESSURES];
    for j in 0..n {
        let d = now.pressures_kpa[j] - prev.pressures_kpa[j];
        dx[j] = d / limits_kpa[j];
        if d.abs() > max_change_kpa.0 {
            max_change_kpa = (d.abs(), j);
        }
        max_change_fraction = max_change_fraction.max(dx[j].abs());
    }
    let (t0, t1) = (&prev.equilibrium.tip, &now.equilibrium.tip);
    let turn = (t1.rotation.column(2) - t0.rotation.column(2)).norm();
    let tip_step_m = (t1.position_m - t0.position_m).norm() + length_m * turn;
    let backbone_m = prev
        .equilibrium
        .backbone()
        .iter()
        .zip(now.equilibrium.backbone())
        .fold(0.0f64, |m, (a, b)| {
            m.max((a.position_m - b.position_m).norm())
        });
    let pressure_ratio = prev
        .sensitivity
        .as_ref()
        .and_then(|jac| predicted_step(prev, jac, &now.target, limits_kpa, length_m, n))
        .and_then(|pred| {
            let size = pred[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            let change = dx[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            (size > 0.0).then(|| change / size)
        })
        .filter(|r| r.is_finite());
    Continuity {
        max_change_kpa,
        max_change_fraction,
        pressure_ratio,
        backbone_m,
        tip_step_m,
        length_m,
    }
}

/// Most goal rows: three of position, two of pointing.
const ROWS: usize = 5;

/// The first-order least scaled pressure step for the goal's step from `prev` to `target`
/// (see [`continuity`]); `None` if the held chambers leave too few to make it.
fn predicted_step(
    prev: &Reached,
    jac: &TipPressureJacobian<f64>,
    target: &SpatialTarget,
    limits: &[f64],
    length_m: f64,
    n: usize,
) -> Option<[f64; MAX_SPATIAL_PRESSURES]> {
    let mut rows = [[0.0; MAX_SPATIAL_PRESSURES]; ROWS];
    let mut rhs = [0.0; ROWS];
    for a in 0..3 {
        for j in 0..n {
            rows[a][j] = jac.position_m_kpa[a][j] * limits[j];
        }
        rhs[a] = target.target_m[a] - prev.target.target_m[a];
    }
    let mut m = 3;
    if let (Some(d0), Some(d1)) = (prev.target.direction, target.direction) {
        // The direction rows across the previous tip tangent, with the inverse's lever 2L.
        let d3: Vector3<f64> = prev.equilibrium.tip.rotation.column(2).into_owned();
        let helper = if d3.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let b1 = helper.cross(&d3).normalize();
        let b2 = d3.cross(&b1);
        let dd = Vector3::from(d1) - Vector3::from(d0);
        let lever = 2.0 * length_m;
        for b in [b1, b2] {
            let w = d3.cross(&b);
            for j in 0..n {
                let g = (0..3)
                    .map(|a| jac.rotation_rad_kpa[a][j] * w[a])
                    .sum::<f64>();
                rows[m][j] = lever * limits[j] * g;
            }
            rhs[m] = lever * b.dot(&dd);
            m += 1;
        }
    }
    let x0: Vec<f64> = (0..n).map(|j| prev.pressures_kpa[j] / limits[j]).collect();
    let mut held = [false; MAX_SPATIAL_PRESSURES];
    for _ in 0..=n {
        let mut delta = [0.0; MAX_SPATIAL_PRESSURES];
        let mut r = rhs;
        for j in (0..n).filter(|&j| held[j]) {
            // Held on the bound it would leave through.
            delta[j] = if x0[j] < 0.5 { -x0[j] } else { 1.0 - x0[j] };
            for i in 0..m {
                r[i] -= rows[i][j] * delta[j];
            }
        }
        // δ_F = A_Fᵀ (A_F A_Fᵀ)⁻¹ r.
        let mut g = [[0.0; ROWS]; ROWS];
        for i in 0..m {
            for k in 0..m {
                g[i][k] = (0..n)
                    .filter(|&j| !held[j])
                    .map(|j| rows[i][j] * rows[k][j])
                    .sum();
            }
        }
        let lam = solve_small(&mut g, &mut r, m)?;
        for j in (0..n).filter(|&j| !held[j]) {
            delta[j] = (0..m).map(|i| rows[i][j] * lam[i]).sum();
        }
        let mut changed = false;
        for j in 0..n {
            let x = x0[j] + delta[j];
            if !held[j] && !(-1e-12..=1.0 + 1e-12).contains(&x) {
                held[j] = true;
                changed = true;
            }
        }
        if !changed {
            return delta[..n].iter().all(|v| v.is_finite()).then_some(delta);
        }
    }
    None
}

/// Solves the `m × m` system `g λ = r` by elimination with partial pivoting; `None` if it
/// is singular to rounding.
#[allow(clippy::needless_range_loop)] // indices of a small matrix read clearer
fn solve_small(g: &mut [[f64; ROWS]; ROWS], r: &mut [f64; ROWS], m: usize) -> Option<[f64; ROWS]> {
    let scale = (0..m).fold(0.0f64, |s, i| s.max(g[i][i].abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..m {
        let piv = (c..m).max_by(|&a, &b| g[a][c].abs().total_cmp(&g[b][c].abs()))?;
        if g[piv][c].abs() <= 1e-13 * scale {
            return None;
        }
        g.swap(c, piv);
        r.swap(c, piv);
        for i in c + 1..m {
            let f = g[i][c] / g[c][c];
            for k in c..m {
                g[i][k] -= f * g[c][k];
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = [0.0; ROWS];
    for c in (0..m).rev() {
        let s: f64 = (c + 1..m).map(|k| g[c][k] * x[k]).sum();
        x[c] = (r[c] - s) / g[c][c];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SpatialTrajectory> {
        SpatialTrajectory::from_table(&Table::parse_expecting(
            text,
            "t.csv",
            SPATIAL_TRAJECTORY_HEADER,
        )?)
    }

    #[test]
    fn trajectory_columns_times_and_refusals() {
        let t = parse("# c\nz_m,x_m,y_m,t_s,note\n-0.29,0.01,0.02,0.5,a\n-0.28,0.03,0.04,,b\n")
            .unwrap();
        assert_eq!(t.ignored_columns, vec!["note".to_string()]);
        assert_eq!(t.points.len(), 2);
        assert_eq!(t.points[0].target_m, [0.01, 0.02, -0.29]);
        assert_eq!(t.points[0].t_s, Some(0.5));
        assert_eq!((t.points[1].t_s, t.points[1].line), (None, 4));
        let e = parse("x_m,y_m\n0,0\n").unwrap_err();
        assert!(
            e.message.contains("missing column \"z_m\""),
            "{}",
            e.message
        );
        let e = parse("x_m,y_m,z_m,t_s\n0,0,0,1\n0,0,0,0.5\n").unwrap_err();
        assert!(
            e.message.contains("t.csv:3: t_s: 0.5 s is before"),
            "{}",
            e.message
        );
        let e = parse("x_m,y_m,z_m\n").unwrap_err();
        assert!(e.message.contains("no points"), "{}", e.message);
        let e = parse("x_m,y_m,z_m\n0,0,inf\n").unwrap_err();
        assert!(e.message.contains("z_m"), "{}", e.message);
    }
}
