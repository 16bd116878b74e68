//! Feedforward pressures along a trajectory of tip targets (`ancf track`, Python
//! `Robot.track` and `Tracker.track`; paper §V-B–D; the model page of ancf-core, `docs/model.md`, section *Trajectories*).
//!
//! **Which solution, point by point.** The pressure-to-tip map folds, so a target usually has
//! two solutions; a trajectory must stay on one of them or the robot jumps. So:
//! - the first point (and any point after an unreachable one) is solved *cold*: the
//!   inverse from the nearest entries of an atlas of forward solutions for its payload; of
//!   the stable, forward-consistent solutions it finds, the one with the smallest largest
//!   pressure relative to the limits;
//! - every next point is solved *from the previous solution*, which follows the straight
//!   path between the two targets (and payloads) on the previous point's branch;
//! - if that branch ends on the way (a fold) or needs more than a pressure limit, the
//!   trajectory has left the branch: the point is solved cold again and marked
//!   `branch-jump` (the robot would jump there), never silently;
//! - a point that no solution reaches within the limits is `unreachable: <reason>`, with no
//!   pressures; the next point starts cold.
//!
//! The policy is the core's `Continuity`, stepped by [`Tracker`]. A trajectory file runs as a
//! stream ([`track`]): each row is handed to the caller as it is solved and only the totals
//! are kept; an in-memory batch ([`Tracker::track_batch`]) keeps its rows.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::{InverseError, Target};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::input::{check_payload, Names};
use crate::inverse::target_for;
use crate::micros;
use crate::model::Model;
use crate::status::{reason, PointStatus};
use crate::tracker::{TrackStep, Tracker};
use crate::trajectory::Trajectory;

/// A trajectory file to track.
#[derive(Clone, Debug)]
pub struct TrackRequest {
    /// The model (its base angle applies).
    pub model: Arc<Model>,
    /// Where the robot came from, for the summary.
    pub robot_label: String,
    /// The targets.
    pub trajectory: Trajectory,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
    /// How messages name the inputs.
    pub names: Names,
}

/// One tracked point.
#[derive(Clone, Debug)]
pub struct TrackRow {
    /// 1-based line in the trajectory file (the 0-based index in an in-memory batch).
    pub line: usize,
    /// Target x, m.
    pub x_m: f64,
    /// Target y, m.
    pub y_m: f64,
    /// Target tip angle, rad (three sections).
    pub angle_rad: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// The solve.
    pub step: TrackStep,
}

impl TrackRow {
    /// The row's report: one entry of `points` in `ancf track --json`.
    pub fn report(&self) -> TrackRowReport {
        TrackRowReport {
            line: self.line,
            target_m: [self.x_m, self.y_m],
            target_angle_deg: self.angle_rad.map(f64::to_degrees),
            payload_kg: self.payload_kg,
            pressures_kpa: self.step.pressures_kpa(),
            torques_n_m: self.step.torques_n_m(),
            status: self.step.status.label(),
            note: match &self.step.status {
                PointStatus::BranchJump(why) => Some(reason(why)),
                _ => None,
            },
            iterations: self.step.iterations(),
            solve_us: micros(self.step.solve_time),
        }
    }
}

/// One point of `ancf track --json` (its keys are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackRowReport {
    /// 1-based line in the trajectory file.
    pub line: usize,
    /// Target position, m.
    pub target_m: [f64; 2],
    /// Target tip angle, degrees (three sections only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_angle_deg: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Signed pressures, kPa (`null` when unreachable).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Section torques, N·m (`null` when unreachable).
    pub torques_n_m: Option<Vec<f64>>,
    /// `ok`, `branch-jump` or `unreachable: <reason>`.
    pub status: String,
    /// Why the branch was left, for a `branch-jump`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Newton iterations (`null` when unreachable).
    pub iterations: Option<usize>,
    /// Solve time, µs.
    pub solve_us: f64,
}

/// Counts and extremes over the points tracked so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackTally {
    /// Points.
    pub points: usize,
    /// Points with status `ok`.
    pub ok: usize,
    /// Points with no solution within the limits.
    pub unreachable: usize,
    /// Points where the trajectory left its branch and was solved cold.
    pub branch_jumps: usize,
    /// Largest |signed pressure| of any point, kPa (`None` if none was solved).
    pub max_abs_pressure_kpa: Option<f64>,
    /// Sum of the solve times, µs (atlas builds excluded).
    pub total_solve_us: f64,
    /// Longest solve of a point, µs.
    pub max_solve_us: f64,
    /// Lines of the unreachable points (the first ranges).
    pub unreachable_lines: LineRanges,
    /// Lines of the branch jumps (the first ranges).
    pub branch_jump_lines: LineRanges,
}

/// Line numbers summarised in constant memory: how many, and the first few ranges of
/// consecutive lines (`12-40, 57, 90-95, …`), for messages about many points.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineRanges {
    /// Lines added.
    pub count: usize,
    /// The first ranges, inclusive.
    pub ranges: Vec<(usize, usize)>,
    /// Whether lines beyond the kept ranges were added.
    pub more: bool,
}

/// Ranges a [`LineRanges`] keeps.
const KEPT_RANGES: usize = 5;

impl LineRanges {
    /// Adds a line (lines come in increasing order).
    pub fn push(&mut self, line: usize) {
        self.count += 1;
        if self.more {
            return;
        }
        if let Some((_, end)) = self.ranges.last_mut() {
            if line == *end + 1 {
                *end = line;
                return;
            }
        }
        if self.ranges.len() < KEPT_RANGES {
            self.ranges.push((line, line));
        } else {
            self.more = true;
        }
    }

    /// Whether no line was added.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

impl std::fmt::Display for LineRanges {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut first = true;
        for &(a, b) in &self.ranges {
            if !first {
                f.write_str(", ")?;
            }
            first = false;
            if a == b {
                write!(f, "{a}")?;
            } else {
                write!(f, "{a}-{b}")?;
            }
        }
        if self.more {
            f.write_str(", …")?;
        }
        Ok(())
    }
}

impl TrackTally {
    /// Counts one more point.
    pub fn add(&mut self, line: usize, step: &TrackStep) {
        self.points += 1;
        match step.status {
            PointStatus::Ok => self.ok += 1,
            PointStatus::Unreachable(_) => {
                self.unreachable += 1;
                self.unreachable_lines.push(line);
            }
            PointStatus::BranchJump(_) => {
                self.branch_jumps += 1;
                self.branch_jump_lines.push(line);
            }
            _ => {}
        }
        if let Some(s) = &step.solution {
            for p in s.pressures_pa() {
                let kpa = (p / 1e3).abs();
                self.max_abs_pressure_kpa =
                    Some(self.max_abs_pressure_kpa.map_or(kpa, |m| m.max(kpa)));
            }
        }
        let us = micros(step.solve_time);
        self.total_solve_us += us;
        self.max_solve_us = self.max_solve_us.max(us);
    }
}

/// Totals of a tracked trajectory: the `summary` of `ancf track --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackSummary {
    /// Points in the trajectory.
    pub points: usize,
    /// Points with status `ok`.
    pub ok: usize,
    /// Points with no solution within the limits.
    pub unreachable: usize,
    /// Points where the trajectory left its branch and was solved cold.
    pub branch_jumps: usize,
    /// Largest |signed pressure| of any point, kPa (`null` if none was solved).
    pub max_abs_pressure_kpa: Option<f64>,
    /// Mean solve time per point, µs (atlas builds excluded).
    pub mean_solve_us: f64,
    /// Longest solve of a point, µs (usually the first, cold one).
    pub max_solve_us: f64,
    /// Wall time of the whole solve, atlas builds included, ms.
    pub total_ms: f64,
    /// Atlases built (one per payload value at a cold point).
    pub atlas_builds: usize,
    /// Time spent building atlases, ms.
    pub atlas_ms: f64,
    /// Payload of points without their own, kg.
    pub payload_kg: f64,
    /// Base angle used, degrees.
    pub base_angle_deg: f64,
    /// The robot.
    pub robot: String,
    /// The trajectory.
    pub trajectory: String,
}

/// A tracked trajectory file: its summary and what the exit status depends on.
#[derive(Clone, Debug)]
pub struct Tracked {
    /// The totals.
    pub summary: TrackSummary,
    /// Lines of the unreachable points.
    pub unreachable_lines: LineRanges,
    /// Lines of the branch jumps.
    pub branch_jump_lines: LineRanges,
}

impl Tracked {
    /// Why the run should fail: unreachable points and branch jumps, unless allowed.
    pub fn failure(&self, allow_unreachable: bool, allow_branch_jumps: bool) -> Option<String> {
        let n = self.summary.points;
        let lines = |l: &LineRanges| {
            let word = if l.ranges.len() == 1 && l.ranges[0].0 == l.ranges[0].1 {
                "line"
            } else {
                "lines"
            };
            format!("{word} {l}")
        };
        let mut parts = Vec::new();
        let unreachable = &self.unreachable_lines;
        if !allow_unreachable && !unreachable.is_empty() {
            parts.push(format!(
                "{} of {} unreachable ({}; --allow-unreachable accepts them)",
                unreachable.count,
                crate::csv::count(n, "point"),
                lines(unreachable)
            ));
        }
        let jumps = &self.branch_jump_lines;
        if !allow_branch_jumps && !jumps.is_empty() {
            parts.push(format!(
                "{} of {} need a branch jump ({}; --allow-branch-jumps accepts them)",
                jumps.count,
                crate::csv::count(n, "point"),
                lines(jumps)
            ));
        }
        (!parts.is_empty()).then(|| format!("{}: {}", self.summary.trajectory, parts.join("; ")))
    }
}

/// Refuses a trajectory whose targets do not suit the robot: positions for two sections,
/// positions and angles for three.
fn check_targets(sections: usize, traj: &Trajectory) -> Result<()> {
    match (sections, traj.angle) {
        (2, None) | (3, Some(_)) => Ok(()),
        (2, Some(unit)) => Err(Error::invalid(format!(
            "{}:{}: header: column {:?}: a 2-section robot takes tip positions only (its tip angle follows); drop the column",
            traj.label,
            traj.header_line,
            unit.column()
        ))),
        (3, None) => Err(Error::invalid(format!(
            "{}:{}: header: missing column \"angle_deg\" (a 3-section robot takes a tip position and angle per point: angle_deg or angle_rad)",
            traj.label, traj.header_line
        ))),
        (s, angle) => Err(Error::invalid(
            InverseError::Unsupported {
                sections: s,
                target_dims: if angle.is_some() { 3 } else { 2 },
            }
            .to_string(),
        )),
    }
}

/// Tracks a trajectory file point by point (see the module docs), handing each row to
/// `on_row` as it is solved; a failed point is a row status, not an error. Errors are bad
/// input (before the first row) and those of `on_row`, which stop the run.
pub fn track<E: From<Error>>(
    req: &TrackRequest,
    mut on_row: impl FnMut(&TrackRow) -> Result<(), E>,
) -> Result<Tracked, E> {
    check_payload(req.payload_kg, req.names)?;
    let traj = &req.trajectory;
    check_targets(req.model.sections(), traj)?;
    let mut tracker = Tracker::new(Arc::clone(&req.model))?;
    let mut tally = TrackTally::default();
    let mut busy = Duration::ZERO;
    for p in &traj.points {
        let payload_kg = p.payload_kg.unwrap_or(req.payload_kg);
        let target = match p.angle_rad {
            Some(a) => Target::Pose {
                x_m: p.x_m,
                y_m: p.y_m,
                angle_rad: a,
            },
            None => Target::position(p.x_m, p.y_m),
        };
        let t0 = Instant::now();
        let step = tracker.step(&target, payload_kg);
        busy += t0.elapsed();
        tally.add(p.line, &step);
        on_row(&TrackRow {
            line: p.line,
            x_m: p.x_m,
            y_m: p.y_m,
            angle_rad: p.angle_rad,
            payload_kg,
            step,
        })?;
    }
    let summary = TrackSummary {
        points: tally.points,
        ok: tally.ok,
        unreachable: tally.unreachable,
        branch_jumps: tally.branch_jumps,
        max_abs_pressure_kpa: tally.max_abs_pressure_kpa,
        mean_solve_us: tally.total_solve_us / tally.points.max(1) as f64,
        max_solve_us: tally.max_solve_us,
        total_ms: busy.as_secs_f64() * 1e3,
        atlas_builds: tracker.atlas_builds(),
        atlas_ms: tracker.atlas_time().as_secs_f64() * 1e3,
        payload_kg: req.payload_kg,
        base_angle_deg: req.model.base_angle_deg(),
        robot: req.robot_label.clone(),
        trajectory: traj.label.clone(),
    };
    Ok(Tracked {
        summary,
        unreachable_lines: tally.unreachable_lines,
        branch_jump_lines: tally.branch_jump_lines,
    })
}

/// The payload of an in-memory batch: one for all points, or one per point.
#[derive(Clone, Copy, Debug)]
pub enum Payloads<'a> {
    /// The same payload for every point, kg.
    All(f64),
    /// One per point, kg.
    PerPoint(&'a [f64]),
}

/// An in-memory batch of targets (Python's `Robot.track`, `Tracker.track`).
#[derive(Clone, Copy, Debug)]
pub struct TrackBatch<'a> {
    /// Target positions `[x, y]`, m.
    pub targets_m: &'a [[f64; 2]],
    /// Target tip angles, rad (three sections), one per target.
    pub target_angles_rad: Option<&'a [f64]>,
    /// Payloads, kg.
    pub payloads: Payloads<'a>,
}

/// A tracked batch: every row, in order.
#[derive(Clone, Debug)]
pub struct TrackBatchOut {
    /// The model tracked.
    pub model: Arc<Model>,
    /// One per target (`line` is the index).
    pub rows: Vec<TrackRow>,
    /// Whether the batch gave target angles.
    pub with_angles: bool,
    /// Wall time of the batch (atlas builds included).
    pub time: Duration,
}

impl Tracker {
    /// Tracks a batch, continuing from the previous point (if any). Every target and payload
    /// is checked before the first is solved.
    pub fn track_batch(&mut self, batch: &TrackBatch<'_>) -> Result<TrackBatchOut> {
        let m = batch.targets_m.len();
        let s = self.model().sections();
        if let Some(a) = batch.target_angles_rad {
            if a.len() != m {
                return Err(Error::invalid(format!(
                    "target_angles_rad: {} for {}",
                    crate::csv::count(a.len(), "angle"),
                    crate::csv::count(m, "target")
                )));
            }
        }
        match batch.payloads {
            Payloads::All(p) => check_payload(p, Names::Keys)?,
            Payloads::PerPoint(p) => {
                if p.len() != m {
                    return Err(Error::invalid(format!(
                        "payload_kg: {} for {}",
                        crate::csv::count(p.len(), "payload"),
                        crate::csv::count(m, "target")
                    )));
                }
                for (i, v) in p.iter().enumerate() {
                    check_payload(*v, Names::Keys).map_err(|e| e.context(&format!("point {i}")))?;
                }
            }
        }
        let payload_at = |i: usize| match batch.payloads {
            Payloads::All(p) => p,
            Payloads::PerPoint(p) => p[i],
        };
        let mut targets = Vec::with_capacity(m);
        for (i, t) in batch.targets_m.iter().enumerate() {
            let angle = batch.target_angles_rad.map(|a| a[i]);
            targets.push(
                target_for(s, t[0], t[1], angle).map_err(|e| e.context(&format!("point {i}")))?,
            );
        }
        let t0 = Instant::now();
        let mut rows = Vec::with_capacity(m);
        for (i, target) in targets.iter().enumerate() {
            let payload_kg = payload_at(i);
            rows.push(TrackRow {
                line: i,
                x_m: batch.targets_m[i][0],
                y_m: batch.targets_m[i][1],
                angle_rad: batch.target_angles_rad.map(|a| a[i]),
                payload_kg,
                step: self.step(target, payload_kg),
            });
        }
        Ok(TrackBatchOut {
            model: Arc::clone(self.model()),
            rows,
            with_angles: batch.target_angles_rad.is_some(),
            time: t0.elapsed(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inverse::InverseRequest;
    use crate::model::InvSol;
    use ancf_core::Robot;

    fn paper() -> Arc<Model> {
        Model::new(Robot::paper()).unwrap()
    }

    fn circle(i: usize) -> [f64; 2] {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 38.0;
        [0.08 + 0.02 * a.cos(), -0.27 + 0.02 * a.sin()]
    }

    fn batch(targets: &[[f64; 2]], payload_kg: f64) -> TrackBatch<'_> {
        TrackBatch {
            targets_m: targets,
            target_angles_rad: None,
            payloads: Payloads::All(payload_kg),
        }
    }

    #[test]
    fn the_batch_equals_point_by_point_inverses() {
        let m = paper();
        let targets: Vec<[f64; 2]> = (0..=12).map(circle).collect();
        let out = Tracker::new(Arc::clone(&m))
            .unwrap()
            .track_batch(&batch(&targets, 0.03))
            .unwrap();
        assert!(out.rows.iter().all(|r| r.step.status == PointStatus::Ok));
        let mut prev: Option<InvSol> = None;
        for (row, t) in out.rows.iter().zip(&targets) {
            let one = m
                .inverse(&InverseRequest {
                    target: Target::position(t[0], t[1]),
                    payload_kg: 0.03,
                    start: prev.as_ref().map(|p| &p.solution),
                    names: Names::Keys,
                })
                .unwrap();
            let b = row.step.solution.unwrap();
            assert_eq!(
                one.solution.pressures_pa(),
                b.pressures_pa(),
                "point {}",
                row.line
            );
            assert_eq!(one.solution.solution.config, b.solution.config);
            prev = Some(one.solution);
        }
    }

    #[test]
    fn unreachable_points_are_reported_not_raised() {
        let targets = [circle(0), [0.5, 0.5], circle(1)];
        let out = Tracker::new(paper())
            .unwrap()
            .track_batch(&batch(&targets, 0.0))
            .unwrap();
        let status: Vec<&PointStatus> = out.rows.iter().map(|r| &r.step.status).collect();
        assert_eq!(status[0], &PointStatus::Ok);
        assert!(matches!(status[1], PointStatus::Unreachable(_)));
        assert!(status[1].label().starts_with("unreachable: "));
        assert!(!status[1].label().starts_with("unreachable: unreachable"));
        assert!(out.rows[1].step.solution.is_none());
        assert_eq!(status[2], &PointStatus::Ok);
    }

    #[test]
    fn a_trajectory_streams_its_rows_and_tallies_them() {
        let mut text = String::from("x_m,y_m\n");
        for i in 0..6 {
            let [x, y] = circle(i);
            text.push_str(&format!("{x},{y}\n"));
        }
        text.push_str("0.5,0.5\n");
        let req = TrackRequest {
            model: paper(),
            robot_label: "built-in".into(),
            trajectory: Trajectory::parse(&text, "t.csv").unwrap(),
            payload_kg: 0.03,
            names: Names::Flags,
        };
        let mut lines = Vec::new();
        let done = track::<Error>(&req, |row| {
            lines.push(row.report().line);
            Ok(())
        })
        .unwrap();
        assert_eq!(lines, [2, 3, 4, 5, 6, 7, 8]);
        let s = &done.summary;
        assert_eq!(
            (s.points, s.ok, s.unreachable, s.atlas_builds),
            (7, 6, 1, 1)
        );
        assert!(done
            .failure(false, false)
            .unwrap()
            .starts_with("t.csv: 1 of 7 points unreachable (line 8;"));
        assert!(done.failure(true, false).is_none());
        let three = Robot::new(
            &[Robot::paper().sections()[0]; 3],
            Robot::paper().base(),
            9.81,
        )
        .unwrap();
        let req = TrackRequest {
            model: Model::new(three).unwrap(),
            ..req
        };
        let e = track::<Error>(&req, |_| Ok(())).unwrap_err();
        assert!(e.message.contains("missing column \"angle_deg\""), "{e}");
    }
}
