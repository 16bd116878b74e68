//! `ancf follow`: live control. Targets arrive on stdin or a file/FIFO (CSV with a header as
//! trajectory files, or JSON lines), each is solved warm from the last and sent to the rig at
//! once, and one line per target goes to stdout, flushed.
//!
//! The loop, the feedback controller and the digital twin are `ancf_report::follow`,
//! `ancf_report::feedback` and `ancf_report::twin`; this module adds the flags, the rig
//! (an `ancf_hw::rig::Rig`, whose heartbeat thread keeps the board armed while `follow`
//! waits for input), the reader threads and the summary on stderr.
//!
//! Safety: every pressure is within the robot's limit (the inverse refuses more, and the
//! rig refuses it again on the host); `--max-kpa-per-s` ramps the wire (default
//! [`PORT_RAMP_KPA_PER_S`] on a real port); the rig is vented at the end of input, on Ctrl-C
//! or SIGTERM (polled every 20 ms, also while waiting for input), on a board error and on a
//! closed stdout (a broken pipe).

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ancf_hw::client::ClientConfig;
use ancf_hw::device::DeviceConfig;
use ancf_hw::rig::{Rig, RigError};
use ancf_hw::serial::SerialTransport;
use ancf_hw::sim::{FaultPlan, SimHandle, SimOptions};
use ancf_hw::transport::Transport;
use ancf_report::feedback::DEFAULT_GAIN;
use ancf_report::follow::{follow, Board, FeedbackSource, FollowRequest, FollowRow, FollowSummary};
use ancf_report::robot::{load_robot, robot_with_base};
use ancf_report::target_stream::{parse_measurement, Measurement};
use ancf_report::twin::{Twin, TwinOptions};
use ancf_report::{Error, ErrorKind, Model, Names};
use anyhow::{anyhow, bail, Context, Result};

use crate::common::json_line;
use crate::device::{install_interrupt, interrupted, LinkArgs};

/// Ramp limit on a real port unless `--max-kpa-per-s` says otherwise, kPa/s: full scale
/// (200 kPa) in one second.
pub const PORT_RAMP_KPA_PER_S: f64 = 200.0;

/// Arguments of `ancf follow`.
#[derive(clap::Args, Debug)]
pub struct FollowArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub link: LinkArgs,
    /// Targets: `-` for standard input, or a file or FIFO. CSV with a header x_m,y_m
    /// (optional payload_kg, angle_deg or angle_rad), or JSON lines {"x_m":…,"y_m":…}.
    #[arg(value_name = "TARGETS")]
    pub targets: String,
    /// Payload of targets without a payload_kg value, kg.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub payload_kg: f64,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub base_angle_deg: Option<f64>,
    /// Targets per second: each target lasts 1/R s in real time. Without it targets are
    /// followed as they come (with --twin: 10 Hz in virtual time, no waiting).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub rate_hz: Option<f64>,
    /// Ramp limit on the pressures sent, kPa/s (default 200 with --port, none with --mock).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub max_kpa_per_s: Option<f64>,
    /// JSON lines (the CSV's names as keys) instead of CSV.
    #[arg(long)]
    pub json: bool,
    /// Measured tips to correct with: `twin`, or a file/FIFO of CSV index,x_m,y_m or JSON
    /// lines {"index":…,"x_m":…,"y_m":…} (0-based target index; needs --rate-hz).
    #[arg(long, value_name = "SOURCE")]
    pub feedback: Option<String>,
    /// Feedback gain per measurement, between 0 and 2 (README, "Live control").
    #[arg(long, value_name = "G", default_value_t = DEFAULT_GAIN, allow_hyphen_values = true)]
    pub feedback_gain: f64,
    /// A digital twin (needs --mock): this robot file is the "real" arm the mock board's
    /// pressures drive; every row carries its measured tip.
    #[arg(long, value_name = "REAL.toml")]
    pub twin: Option<PathBuf>,
    /// Payload the twin carries that the model does not know, kg.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub twin_payload_kg: f64,
    /// The twin's regulator time constant, s (an SMC ITV1050 is about 0.1).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub twin_tau_s: f64,
    /// Standard deviation of the twin's mocap noise on x and on y, mm.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub twin_noise_mm: f64,
    /// Seed of the twin's noise.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub twin_seed: u64,
    /// The twin's chamber-switch dead time, ms: when a section's pressure changes sign, its
    /// chamber pressure is held at 0 this long while the valves switch (0: instantaneous).
    #[arg(
        long,
        value_name = "MS",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub twin_switch_ms: f64,
    /// Measurements (and feedback corrections) per second within a target.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 100.0,
        allow_hyphen_values = true
    )]
    pub twin_measure_hz: f64,
}

/// The rig as the loop's board: real or virtual time.
struct RigBoard<T: Transport + Send + 'static> {
    rig: Arc<Rig<T>>,
    start: Instant,
    virtual_now: Option<Duration>,
    kpa: Vec<f64>,
}

fn rig_error(e: ancf_hw::rig::RigError) -> Error {
    Error::new(ErrorKind::Io, format!("rig: {e}"))
}

fn interrupted_error() -> Error {
    Error::new(ErrorKind::Interrupted, "interrupted (Ctrl-C or SIGTERM)")
}

impl<T: Transport + Send + 'static> Board for RigBoard<T> {
    fn send(&mut self, kpa: &[f64], accepted: &mut [f64]) -> ancf_report::Result<()> {
        // The hPa the board works in: what it accepts is what it will put out.
        self.kpa.clear();
        self.kpa
            .extend(kpa.iter().map(|p| (p * 10.0).round() / 10.0));
        let got = self.rig.set_pressures_kpa(&self.kpa).map_err(rig_error)?;
        for (a, hpa) in accepted.iter_mut().zip(got.as_slice()) {
            *a = f64::from(*hpa) / 10.0;
        }
        Ok(())
    }

    fn wait_until(&mut self, t: Duration) -> ancf_report::Result<()> {
        if let Some(now) = self.virtual_now.as_mut() {
            *now = (*now).max(t);
            return if interrupted() {
                Err(interrupted_error())
            } else {
                Ok(())
            };
        }
        loop {
            if interrupted() {
                return Err(interrupted_error());
            }
            if let Some(e) = self.rig.failure() {
                return Err(Error::new(ErrorKind::Io, format!("rig: {e}")));
            }
            let now = self.start.elapsed();
            if now >= t {
                return Ok(());
            }
            std::thread::sleep((t - now).min(Duration::from_millis(20)));
        }
    }

    fn now(&self) -> Duration {
        self.virtual_now.unwrap_or_else(|| self.start.elapsed())
    }
}

/// Lines of `source` (`-`: stdin) read on a thread, so that waiting for input never blocks
/// the checks for Ctrl-C and a failed rig.
fn line_reader(source: &str) -> Result<Receiver<std::io::Result<String>>> {
    let input: Box<dyn Read + Send> = if source == "-" {
        Box::new(std::io::stdin())
    } else {
        let path = PathBuf::from(source);
        // A FIFO blocks here until its writer opens it: open on the thread.
        Box::new(LazyFile(path, None))
    };
    let (tx, rx) = mpsc::sync_channel(1024);
    std::thread::Builder::new()
        .name("ancf-follow-input".into())
        .spawn(move || {
            for line in BufReader::new(input).lines() {
                let stop = line.is_err();
                if tx.send(line).is_err() || stop {
                    return;
                }
            }
        })
        .context("cannot start the input thread")?;
    Ok(rx)
}

/// A file opened on first read (a FIFO's open blocks until a writer comes).
struct LazyFile(PathBuf, Option<std::fs::File>);

impl Read for LazyFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.1.is_none() {
            let f = std::fs::File::open(&self.0).map_err(|e| {
                std::io::Error::new(e.kind(), format!("cannot open {}: {e}", self.0.display()))
            })?;
            self.1 = Some(f);
        }
        self.1.as_mut().map_or(Ok(0), |f| f.read(buf))
    }
}

/// The next input line; `None` at the end of input. Polls Ctrl-C and the rig every 20 ms.
fn next_line<T: Transport + Send + 'static>(
    rx: &Receiver<std::io::Result<String>>,
    rig: &Rig<T>,
    label: &str,
) -> ancf_report::Result<Option<String>> {
    loop {
        if interrupted() {
            return Err(interrupted_error());
        }
        if let Some(e) = rig.failure() {
            return Err(Error::new(ErrorKind::Io, format!("rig: {e}")));
        }
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(Ok(line)) => return Ok(Some(line)),
            Ok(Err(e)) => {
                return Err(Error::new(ErrorKind::Io, format!("{label}: {e}")));
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return Ok(None),
        }
    }
}

/// Writes one row and flushes it; a closed stdout is an error (which vents).
fn write_line(text: &str) -> ancf_report::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!("cannot write to standard output: {e}"),
            )
        })
}

/// Runs `ancf follow`.
pub fn run(args: FollowArgs) -> Result<()> {
    let loaded = load_robot(args.link.robot.as_deref())?;
    let robot = robot_with_base(&loaded.robot, args.base_angle_deg, Names::Flags)?;
    let model = Model::new(robot)?;
    let s = model.sections();
    let feedback = match args.feedback.as_deref() {
        None => FeedbackSource::Off,
        Some("twin") => FeedbackSource::Twin,
        Some(_) => FeedbackSource::External,
    };
    let mut twin = match &args.twin {
        Some(path) => {
            if !args.link.mock {
                bail!("--twin needs --mock: the twin is driven by the mock board's pressures");
            }
            let real = load_robot(Some(path))?;
            let real = robot_with_base(&real.robot, args.base_angle_deg, Names::Flags)?;
            Some(Twin::new(
                Model::new(real)?,
                TwinOptions {
                    payload_kg: args.twin_payload_kg,
                    tau_s: args.twin_tau_s,
                    noise_m: args.twin_noise_mm * 1e-3,
                    seed: args.twin_seed,
                    switch_s: args.twin_switch_ms * 1e-3,
                },
            )?)
        }
        None => None,
    };
    let max_kpa_per_s = match (args.max_kpa_per_s, args.link.port.is_some()) {
        (Some(r), _) => Some(r),
        (None, true) => Some(PORT_RAMP_KPA_PER_S),
        (None, false) => None,
    };
    let req = FollowRequest {
        model: model.clone(),
        robot_label: loaded.label.clone(),
        input_label: args.targets.clone(),
        payload_kg: args.payload_kg,
        rate_hz: args.rate_hz,
        tick_hz: args.twin_measure_hz,
        max_kpa_per_s,
        feedback,
        gain: args.feedback_gain,
        names: Names::Flags,
    };
    let limits: Vec<f64> = model
        .robot()
        .sections()
        .iter()
        .map(|x| x.max_pressure_pa)
        .collect();
    let link = &args.link;
    if link.attempts == 0 || link.reply_timeout_ms == 0 {
        bail!("--attempts and --reply-timeout-ms must be positive");
    }
    let config = ClientConfig {
        reply_timeout: Duration::from_millis(link.reply_timeout_ms),
        attempts: link.attempts,
        watchdog_ms: link.watchdog_ms,
        section_limits_pa: Some(limits),
        vent_on_drop: true,
    };
    install_interrupt()?;
    let virtual_time = twin.is_some() && args.rate_hz.is_none();
    if let Some(port) = &link.port {
        let t = SerialTransport::open(port, link.baud, Duration::from_millis(link.boot_wait_ms))?;
        let rig = Rig::open(t, config).map_err(|e| anyhow!("{port}: {e}"))?;
        drive(&args, &req, rig, None, twin.as_mut(), virtual_time)
    } else {
        let faults = match &link.mock_faults {
            Some(spec) => spec.parse().map_err(|e| anyhow!("--mock-faults: {e}"))?,
            None => FaultPlan::default(),
        };
        let opts = SimOptions {
            device: DeviceConfig {
                sections: s as u8,
                ..DeviceConfig::default()
            },
            faults,
            ..SimOptions::default()
        };
        let (rig, handle) = Rig::mock(opts, config).map_err(|e| anyhow!("the mock board: {e}"))?;
        drive(&args, &req, rig, Some(handle), twin.as_mut(), virtual_time)
    }
}

/// Runs the loop on an open rig, then vents and closes it whatever happened.
fn drive<T: Transport + Send + 'static>(
    args: &FollowArgs,
    req: &FollowRequest,
    rig: Rig<T>,
    mock: Option<SimHandle>,
    twin: Option<&mut Twin>,
    virtual_time: bool,
) -> Result<()> {
    let lines = line_reader(&args.targets)?;
    let measurements = match req.feedback {
        FeedbackSource::External => Some(line_reader(args.feedback.as_deref().unwrap_or("-"))?),
        _ => None,
    };
    let source = args.feedback.clone().unwrap_or_default();
    let mut m_line = 0;
    let mut board = RigBoard {
        rig: Arc::new(rig),
        start: Instant::now(),
        virtual_now: virtual_time.then_some(Duration::ZERO),
        kpa: Vec::with_capacity(req.model.sections()),
    };
    let mut header = false;
    let probe = Arc::clone(&board.rig);
    let label = args.targets.clone();
    let mut next = || next_line(&lines, &probe, &label);
    let mut external = || -> ancf_report::Result<Option<Measurement>> {
        let Some(rx) = measurements.as_ref() else {
            return Ok(None);
        };
        loop {
            match rx.try_recv() {
                Ok(Ok(text)) => {
                    m_line += 1;
                    if let Some(m) = parse_measurement(&text, &source, m_line)? {
                        return Ok(Some(m));
                    }
                }
                Ok(Err(e)) => return Err(Error::new(ErrorKind::Io, format!("{source}: {e}"))),
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return Ok(None),
            }
        }
    };
    let json = args.json;
    let mut on_row = |row: &FollowRow| -> ancf_report::Result<()> {
        if json {
            let text = json_line(row).map_err(|e| Error::new(ErrorKind::Io, e.to_string()))?;
            write_line(&text)
        } else {
            if !header {
                header = true;
                write_line(&row.csv_header())?;
            }
            write_line(&row.csv_line())
        }
    };
    let outcome = follow(req, &mut board, twin, &mut next, &mut external, &mut on_row);
    let closed = board.rig.close();
    let watchdog = board.rig.info().watchdog_ms;
    let vent = match &closed {
        Ok(()) => "the rig was vented".to_string(),
        // The failure is the run's error already: do not say it twice.
        Err(RigError::Failed(_)) => format!(
            "the rig tried to vent; the board vents by itself {watchdog} ms after its last valid frame"
        ),
        Err(e) => format!(
            "the vent was not acknowledged ({e}); the board vents by itself {watchdog} ms after its last valid frame"
        ),
    };
    let board_note = mock.map(|h| {
        let rec = h.recorder();
        let zero = (0..req.model.sections()).all(|i| h.target_hpa(i) == 0);
        format!(
            "mock board: {} after the run, {}, highest setpoint {:.1} kPa",
            if zero {
                "every setpoint 0"
            } else {
                "NOT vented"
            },
            ancf_report::csv::count(rec.violations.len(), "safety violation"),
            f64::from(rec.max_output_hpa) / 10.0
        )
    });
    match outcome {
        Ok(summary) => {
            eprint!(
                "{}",
                summary_text(&summary, &args.targets, &vent, board_note.as_deref())
            );
            Ok(())
        }
        Err(e) => {
            if let Some(n) = board_note {
                eprintln!("{n}");
            }
            Err(anyhow!("{e}; {vent}"))
        }
    }
}

/// The summary on stderr.
fn summary_text(s: &FollowSummary, input: &str, vent: &str, board: Option<&str>) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "follow     {input}: {}, {} ok, {}, {} unreachable; {}, max |P| on the wire {:.1} kPa; {:.2} s",
        ancf_report::csv::count(s.targets, "target"),
        s.ok,
        ancf_report::csv::count(s.branch_jumps, "branch jump"),
        s.unreachable,
        ancf_report::csv::count(s.sends, "send"),
        s.max_abs_wire_kpa,
        s.duration_s
    );
    let _ = writeln!(
        o,
        "latency    median {:.1} µs target in to pressures, {:.1} µs send and acknowledgement",
        s.median_solve_us, s.median_send_us
    );
    if s.corrections + s.corrections_held > 0 {
        let _ = writeln!(
            o,
            "feedback   {}, {} held at the limits",
            ancf_report::csv::count(s.corrections, "correction"),
            s.corrections_held
        );
    }
    if let (Some(m), Some(x)) = (s.twin_mean_error_m, s.twin_max_error_m) {
        let _ = writeln!(
            o,
            "twin       true tip to target: mean {:.3} mm, max {:.3} mm (end of each period)",
            m * 1e3,
            x * 1e3
        );
    }
    let _ = writeln!(o, "rig        {vent}");
    if let Some(b) = board {
        let _ = writeln!(o, "{b}");
    }
    o
}
