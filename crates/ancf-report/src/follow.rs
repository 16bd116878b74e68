//! Live control (`ancf follow`): targets as they arrive, each solved and sent at once, with
//! optional model-based feedback from measured tips and a digital twin to try it on.
//!
//! The run loop, per target (line of input):
//! 1. parse it ([`TargetReader`]), solve it ([`Controller::target`]: the tracker of
//!    `ancf track`, warm from the last; an unreachable target holds the last pressures);
//! 2. put the command on the wire ([`Board::send`]), stepping at most
//!    `max_kpa_per_s · Δt` per tick when a ramp limit is set (a branch jump or a far target
//!    is ramped, never a step to full pressure);
//! 3. for the target's period (`1/rate`; none without `--rate-hz` or a twin), tick at the
//!    measurement rate: the twin integrates its lag and measures, a measurement (the twin's
//!    or an external one for this target) corrects the command ([`Controller::measured`]),
//!    and the ramp moves on; without a period the loop ticks only until the ramp is done;
//! 4. hand the row to the caller, who writes it out and flushes.
//!
//! Time is the [`Board`]'s: a real rig waits on the wall clock, the twin's loop runs in
//! virtual time (each target lasts exactly `1/rate`, and nothing waits).
//!
//! The latency of a target is `solve_us` (from the line's arrival in the loop to its
//! pressures: parse and solve) and `send_us` (the ramp step, the client's framing, the write
//! and the board's acknowledgement).

use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_core::MAX_SECTIONS;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::feedback::Controller;
use crate::input::{check_payload, Names};
use crate::inverse::target_for;
use crate::micros;
use crate::model::Model;
use crate::status::PointStatus;
use crate::target_stream::{Measurement, StreamTarget, TargetReader};
use crate::twin::Twin;

/// The regulator board as the loop sees it: pressures out, time.
pub trait Board {
    /// Puts signed pressures (kPa, one per section) on the wire; writes what the board
    /// accepted (its setpoints, kPa) into `accepted`.
    fn send(&mut self, kpa: &[f64], accepted: &mut [f64]) -> Result<()>;
    /// Waits until `t` after the start of the run (returns at once in virtual time); fails
    /// when the run is interrupted or the board has failed.
    fn wait_until(&mut self, t: Duration) -> Result<()>;
    /// Time since the start of the run (virtual time: the sum of the waits).
    fn now(&self) -> Duration;
}

/// Where measured tips come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackSource {
    /// Feedforward only (a twin still measures, for the rows).
    Off,
    /// The twin's measurements.
    Twin,
    /// An external source (a file or FIFO), polled at every tick; the newest measurement
    /// of the current target corrects once per tick.
    External,
}

/// What `ancf follow` runs.
#[derive(Clone, Debug)]
pub struct FollowRequest {
    /// The controller's model.
    pub model: Arc<Model>,
    /// Where the robot came from, for the summary.
    pub robot_label: String,
    /// Where the targets come from, for messages.
    pub input_label: String,
    /// Payload of targets without their own, kg.
    pub payload_kg: f64,
    /// Targets per second: each lasts `1/rate`. `None`: as they come (a twin then uses
    /// [`DEFAULT_TWIN_RATE_HZ`]).
    pub rate_hz: Option<f64>,
    /// Ticks (measurements, corrections, ramp steps) per second within a target.
    pub tick_hz: f64,
    /// Ramp limit on the wire, kPa/s (`None`: the command goes out at once).
    pub max_kpa_per_s: Option<f64>,
    /// Measurements and how they correct.
    pub feedback: FeedbackSource,
    /// Feedback gain (see [`crate::feedback`]).
    pub gain: f64,
    /// How messages name the inputs.
    pub names: Names,
}

/// Target rate of a twin run without `--rate-hz`, Hz.
pub const DEFAULT_TWIN_RATE_HZ: f64 = 10.0;
/// Tick rate while only a ramp is under way (no period, no twin), Hz.
const RAMP_TICK_HZ: f64 = 100.0;

/// One followed target.
#[derive(Clone, Debug)]
pub struct FollowRow {
    /// 0-based index of the target.
    pub index: usize,
    /// The target as it arrived.
    pub target: StreamTarget,
    /// Its payload, kg.
    pub payload_kg: f64,
    /// What happened.
    pub status: PointStatus,
    /// The command at the end of the target's period, kPa (`None` when unreachable: the
    /// last pressures were held).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Its section torques, N·m.
    pub torques_n_m: Option<Vec<f64>>,
    /// Newton iterations of the target's solve.
    pub iterations: Option<usize>,
    /// Line in to pressures, µs (parse and solve; atlas builds excluded).
    pub solve_us: f64,
    /// The first write of the target's pressures and its acknowledgement, µs.
    pub send_us: f64,
    /// The last measured tip (the twin's at the end of the period), m.
    pub measured_m: Option<[f64; 2]>,
    /// The twin's true tip at the end of the period, m (not in the output).
    pub true_tip_m: Option<[f64; 2]>,
    /// Sections, and whether to write the measured columns and the angle column.
    layout: Layout,
}

#[derive(Clone, Copy, Debug)]
struct Layout {
    sections: usize,
    measured: bool,
    angle_deg: Option<bool>,
}

impl FollowRow {
    /// The status label: `track`'s, with "; holding the last pressures" when unreachable.
    pub fn status_label(&self) -> String {
        match self.status {
            PointStatus::Unreachable(_) => {
                format!("{}; holding the last pressures", self.status.label())
            }
            _ => self.status.label(),
        }
    }

    /// The column names: `track`'s, then `solve_us,send_us`, then the measured tip.
    pub fn columns(&self) -> Vec<String> {
        let l = self.layout;
        let mut c: Vec<String> = vec!["x_m".into(), "y_m".into()];
        match l.angle_deg {
            Some(true) => c.push("angle_deg".into()),
            Some(false) => c.push("angle_rad".into()),
            None => {}
        }
        c.push("payload_kg".into());
        c.extend((1..=l.sections).map(|i| format!("p{i}_kpa")));
        c.extend((1..=l.sections).map(|i| format!("m{i}_n_m")));
        c.extend(["status", "iterations", "solve_us", "send_us"].map(String::from));
        if l.measured {
            c.extend(["measured_x_m", "measured_y_m"].map(String::from));
        }
        c
    }

    /// The CSV header line (with its newline).
    pub fn csv_header(&self) -> String {
        let mut h = self.columns().join(",");
        h.push('\n');
        h
    }

    /// The CSV line (with its newline); numbers in shortest round-trip form, as `track`.
    pub fn csv_line(&self) -> String {
        let s = self.layout.sections;
        let mut f = vec![self.target.x_m.to_string(), self.target.y_m.to_string()];
        if let (Some(deg), Some(a)) = (self.layout.angle_deg, self.target.angle_rad) {
            f.push(if deg { a.to_degrees() } else { a }.to_string());
        }
        f.push(self.payload_kg.to_string());
        let numbers = |v: &Option<Vec<f64>>| -> Vec<String> {
            v.as_ref().map_or_else(
                || vec![String::new(); s],
                |v| v.iter().map(f64::to_string).collect(),
            )
        };
        f.extend(numbers(&self.pressures_kpa));
        f.extend(numbers(&self.torques_n_m));
        f.push(crate::csv::csv_field(&self.status_label()));
        f.push(self.iterations.map(|i| i.to_string()).unwrap_or_default());
        f.push(format!("{:.1}", self.solve_us));
        f.push(format!("{:.1}", self.send_us));
        if self.layout.measured {
            match self.measured_m {
                Some([x, y]) => f.extend([x.to_string(), y.to_string()]),
                None => f.extend([String::new(), String::new()]),
            }
        }
        let mut o = f.join(",");
        o.push('\n');
        o
    }
}

/// `--json`: one object per line with the CSV's names (empty cells are `null`).
impl Serialize for FollowRow {
    fn serialize<S: Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        let l = self.layout;
        let mut m = ser.serialize_map(None)?;
        m.serialize_entry("x_m", &self.target.x_m)?;
        m.serialize_entry("y_m", &self.target.y_m)?;
        if let (Some(deg), Some(a)) = (l.angle_deg, self.target.angle_rad) {
            let (k, v) = if deg {
                ("angle_deg", a.to_degrees())
            } else {
                ("angle_rad", a)
            };
            m.serialize_entry(k, &v)?;
        }
        m.serialize_entry("payload_kg", &self.payload_kg)?;
        for i in 0..l.sections {
            let p = self.pressures_kpa.as_ref().map(|p| p[i]);
            m.serialize_entry(&format!("p{}_kpa", i + 1), &p)?;
        }
        for i in 0..l.sections {
            let t = self.torques_n_m.as_ref().map(|t| t[i]);
            m.serialize_entry(&format!("m{}_n_m", i + 1), &t)?;
        }
        m.serialize_entry("status", &self.status_label())?;
        m.serialize_entry("iterations", &self.iterations)?;
        m.serialize_entry("solve_us", &self.solve_us)?;
        m.serialize_entry("send_us", &self.send_us)?;
        if l.measured {
            m.serialize_entry("measured_x_m", &self.measured_m.map(|t| t[0]))?;
            m.serialize_entry("measured_y_m", &self.measured_m.map(|t| t[1]))?;
        }
        m.end()
    }
}

/// Totals of a run (printed on stderr by the CLI).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FollowSummary {
    /// Targets followed.
    pub targets: usize,
    /// Targets with status `ok`.
    pub ok: usize,
    /// Unreachable targets (the last pressures were held).
    pub unreachable: usize,
    /// Branch jumps.
    pub branch_jumps: usize,
    /// Feedback corrections applied.
    pub corrections: usize,
    /// Corrections held back at the limits (anti-windup).
    pub corrections_held: usize,
    /// Median parse-to-pressures time per target, µs.
    pub median_solve_us: f64,
    /// Median first send per target, µs.
    pub median_send_us: f64,
    /// Writes to the board.
    pub sends: usize,
    /// Largest |signed pressure| put on the wire, kPa.
    pub max_abs_wire_kpa: f64,
    /// Run time (virtual with a twin and no `--rate-hz`), s.
    pub duration_s: f64,
    /// Mean distance of the twin's true tip from the target at the end of each period, m.
    pub twin_mean_error_m: Option<f64>,
    /// The largest of those, m.
    pub twin_max_error_m: Option<f64>,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The state of a run between targets.
struct Run<'a> {
    req: &'a FollowRequest,
    controller: Controller,
    board: &'a mut dyn Board,
    twin: Option<&'a mut Twin>,
    wire: [f64; MAX_SECTIONS],
    accepted: [f64; MAX_SECTIONS],
    measured: Option<[f64; 2]>,
    summary: FollowSummary,
    errors: (f64, usize),
}

impl Run<'_> {
    fn sections(&self) -> usize {
        self.req.model.sections()
    }

    /// Moves the wire towards the command by at most the ramp over `dt_s` and sends it if
    /// it changed (always when `force`). Returns the send's duration.
    fn ramp_and_send(&mut self, dt_s: f64, force: bool) -> Result<Duration> {
        let s = self.sections();
        let Some(cmd) = self.controller.command_kpa() else {
            return Ok(Duration::ZERO);
        };
        let mut next = self.wire;
        for i in 0..s {
            let d = cmd[i] - self.wire[i];
            // Within a step's reach the wire takes the command exactly (bit for bit).
            next[i] = match self.req.max_kpa_per_s {
                Some(r) if d.abs() > r * dt_s => self.wire[i] + r * dt_s * d.signum(),
                _ => cmd[i],
            };
        }
        if !force && next[..s] == self.wire[..s] {
            return Ok(Duration::ZERO);
        }
        let t0 = Instant::now();
        self.board.send(&next[..s], &mut self.accepted[..s])?;
        let took = t0.elapsed();
        self.wire = next;
        self.summary.sends += 1;
        for p in &next[..s] {
            self.summary.max_abs_wire_kpa = self.summary.max_abs_wire_kpa.max(p.abs());
        }
        Ok(took)
    }

    fn ramp_done(&self) -> bool {
        let s = self.sections();
        self.controller
            .command_kpa()
            .is_none_or(|c| c[..s] == self.wire[..s])
    }

    /// One tick of `dt_s` ending at `t`: wait, let the twin move and measure, correct, ramp.
    fn tick(
        &mut self,
        index: usize,
        t: Duration,
        dt_s: f64,
        external: &mut dyn FnMut() -> Result<Option<Measurement>>,
    ) -> Result<()> {
        self.board.wait_until(t)?;
        let s = self.sections();
        if let Some(twin) = self.twin.as_deref_mut() {
            twin.advance(dt_s, &self.accepted[..s])?;
            let m = twin.measure();
            self.measured = Some(m);
            if self.req.feedback == FeedbackSource::Twin {
                self.controller.measured(m)?;
            }
        }
        if self.req.feedback == FeedbackSource::External {
            // A backlog is not several corrections: only the newest of this target counts.
            let mut newest = None;
            while let Some(m) = external()? {
                self.measured = Some(m.tip_m);
                if m.index == index {
                    newest = Some(m.tip_m);
                }
            }
            if let Some(tip) = newest {
                self.controller.measured(tip)?;
            }
        }
        self.ramp_and_send(dt_s, false)?;
        Ok(())
    }

    /// The rest of a target's period (or, without one, until the ramp is done), in ticks.
    fn hold(
        &mut self,
        index: usize,
        t_period: Duration,
        period: Option<f64>,
        external: &mut dyn FnMut() -> Result<Option<Measurement>>,
    ) -> Result<()> {
        match period {
            Some(p) => {
                let n = ticks(p, self.req.tick_hz);
                for k in 1..=n {
                    let t = t_period + Duration::from_secs_f64(p * k as f64 / n as f64);
                    self.tick(index, t, p / n as f64, external)?;
                }
            }
            None => {
                let mut k = 0u32;
                while !self.ramp_done() {
                    k += 1;
                    let t = t_period + Duration::from_secs_f64(k as f64 / RAMP_TICK_HZ);
                    self.tick(index, t, 1.0 / RAMP_TICK_HZ, external)?;
                }
            }
        }
        Ok(())
    }
}

/// The input's tip-angle column, for the layout.
fn angle_layout(reader: &TargetReader, t: &StreamTarget) -> Option<bool> {
    t.angle_rad?;
    Some(
        reader
            .angle_in_degrees()
            .unwrap_or(reader.is_json() != Some(true)),
    )
}

/// Refuses a request (or twin) that cannot run, before anything is sent.
fn check_request(req: &FollowRequest, twin: Option<&Twin>) -> Result<()> {
    check_payload(req.payload_kg, req.names)?;
    let s = req.model.sections();
    if let Some(r) = req.rate_hz {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(format!(
                "--rate-hz {r}: give a positive rate"
            )));
        }
    }
    if !(req.tick_hz.is_finite() && req.tick_hz > 0.0) {
        return Err(Error::invalid(format!(
            "--twin-measure-hz {}: give a positive rate",
            req.tick_hz
        )));
    }
    if let Some(r) = req.max_kpa_per_s {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(format!(
                "--max-kpa-per-s {r}: give a positive ramp limit"
            )));
        }
    }
    if let Some(t) = twin {
        if t.sections() != s {
            return Err(Error::invalid(format!(
                "--twin: the twin has {} sections, the robot {s}",
                t.sections()
            )));
        }
    }
    if req.feedback == FeedbackSource::Twin && twin.is_none() {
        return Err(Error::invalid("--feedback twin needs --twin REAL.toml"));
    }
    if req.feedback == FeedbackSource::External && req.rate_hz.is_none() {
        return Err(Error::invalid(
            "--feedback from a file needs --rate-hz (the loop corrects while each target lasts)",
        ));
    }
    Ok(())
}

/// Runs `ancf follow` (module docs): reads lines from `next_line` until it returns `None`
/// (end of input), sends through `board`, lets `twin` (if any) follow the board's
/// setpoints, takes external measurements from `external` (`None`: none waiting), and hands
/// each row to `on_row`.
/// Any error stops the run; the caller vents (it owns the board).
pub fn follow(
    req: &FollowRequest,
    board: &mut dyn Board,
    twin: Option<&mut Twin>,
    next_line: &mut dyn FnMut() -> Result<Option<String>>,
    external: &mut dyn FnMut() -> Result<Option<Measurement>>,
    on_row: &mut dyn FnMut(&FollowRow) -> Result<()>,
) -> Result<FollowSummary> {
    check_request(req, twin.as_deref())?;
    let s = req.model.sections();
    let gain = (req.feedback != FeedbackSource::Off).then_some(req.gain);
    let period = match (req.rate_hz, twin.is_some()) {
        (Some(r), _) => Some(1.0 / r),
        (None, true) => Some(1.0 / DEFAULT_TWIN_RATE_HZ),
        (None, false) => None,
    };
    let measured_cols = twin.is_some() || req.feedback != FeedbackSource::Off;
    let mut run = Run {
        req,
        controller: Controller::new(Arc::clone(&req.model), gain)?,
        board,
        twin,
        wire: [0.0; MAX_SECTIONS],
        accepted: [0.0; MAX_SECTIONS],
        measured: None,
        summary: FollowSummary::default(),
        errors: (0.0, 0),
    };
    let mut reader = TargetReader::new(&req.input_label);
    let (mut solve_us, mut send_us) = (Vec::new(), Vec::new());
    let mut index = 0;
    let start = run.board.now();
    let mut max_error: Option<f64> = None;
    while let Some(line) = next_line()? {
        let t_in = Instant::now();
        let Some(target) = reader.line(&line)? else {
            continue;
        };
        let payload_kg = target.payload_kg.unwrap_or(req.payload_kg);
        let core_target = target_for(s, target.x_m, target.y_m, target.angle_rad)
            .map_err(|e| e.context(&format!("{}:{}", req.input_label, target.line)))?;
        let step = run.controller.target(&core_target, payload_kg);
        let t_period = run.board.now();
        let first_dt = period.map_or(1.0 / RAMP_TICK_HZ, |p| p / ticks(p, req.tick_hz) as f64);
        let solved = t_in.elapsed().saturating_sub(step.atlas_time);
        let sent = run.ramp_and_send(first_dt, true)?;
        solve_us.push(micros(solved));
        send_us.push(micros(sent));
        run.hold(index, t_period, period, external)?;
        tally(&mut run.summary, &step.status);
        let true_tip = run.twin.as_ref().map(|t| t.true_tip_m());
        if let (Some(tip), Some(_)) = (true_tip, step.solution.as_ref()) {
            let e = (tip[0] - target.x_m).hypot(tip[1] - target.y_m);
            run.errors.0 += e;
            run.errors.1 += 1;
            max_error = Some(max_error.map_or(e, |m: f64| m.max(e)));
        }
        let reached = step.solution.is_some();
        let current = run.controller.tracker().previous();
        let row = FollowRow {
            index,
            target,
            payload_kg,
            pressures_kpa: reached
                .then(|| run.controller.command_kpa().map(<[f64]>::to_vec))
                .flatten(),
            torques_n_m: reached
                .then(|| current.map(|c| c.torques_n_m().to_vec()))
                .flatten(),
            iterations: step.iterations(),
            status: step.status,
            solve_us: micros(solved),
            send_us: micros(sent),
            measured_m: run.measured,
            true_tip_m: true_tip,
            layout: Layout {
                sections: s,
                measured: measured_cols,
                angle_deg: angle_layout(&reader, &target),
            },
        };
        on_row(&row)?;
        index += 1;
    }
    let mut summary = run.summary;
    let (c, h) = run.controller.corrections();
    summary.corrections = c;
    summary.corrections_held = h;
    summary.median_solve_us = median(&mut solve_us);
    summary.median_send_us = median(&mut send_us);
    summary.duration_s = run.board.now().saturating_sub(start).as_secs_f64();
    if run.errors.1 > 0 {
        summary.twin_mean_error_m = Some(run.errors.0 / run.errors.1 as f64);
        summary.twin_max_error_m = max_error;
    }
    Ok(summary)
}

/// Ticks in a period of `p` s at `hz` (at least one).
fn ticks(p: f64, hz: f64) -> u32 {
    ((p * hz).round() as u32).max(1)
}

fn tally(s: &mut FollowSummary, status: &PointStatus) {
    s.targets += 1;
    match status {
        PointStatus::Ok => s.ok += 1,
        PointStatus::Unreachable(_) => s.unreachable += 1,
        PointStatus::BranchJump(_) => s.branch_jumps += 1,
        _ => {}
    }
}

/// A board in memory on a virtual clock (tests, and the twin without hardware): keeps every
/// command, quantised to the rig's 0.1 kPa as the board accepts it.
#[derive(Debug, Default)]
pub struct MemoryBoard {
    /// Every send, kPa.
    pub sent: Vec<Vec<f64>>,
    now: Duration,
}

impl Board for MemoryBoard {
    fn send(&mut self, kpa: &[f64], accepted: &mut [f64]) -> Result<()> {
        for (a, p) in accepted.iter_mut().zip(kpa) {
            *a = (p * 10.0).round() / 10.0;
        }
        self.sent.push(kpa.to_vec());
        Ok(())
    }

    fn wait_until(&mut self, t: Duration) -> Result<()> {
        self.now = self.now.max(t);
        Ok(())
    }

    fn now(&self) -> Duration {
        self.now
    }
}
