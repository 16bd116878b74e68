//! `ancf send` and `ancf device`: the pressure rig from the command line (crate `ancf-hw`).
//!
//! - `ancf send (--port PATH | --mock) PRESSURES.csv [--rate-hz R]` streams a pressure
//!   sequence (the CSV `ancf track` writes) to the regulator board, checking every
//!   acknowledgement, then vents.
//! - `ancf device (--port PATH | --mock) status | vent | set --pressures-kpa=P1,P2`.
//!
//! Safety, on this side (the board has its own clamps and watchdog): every pressure of the
//! file is checked — finite, within the robot's limit (`--robot FILE`, or the built-in
//! robot) and the board's own, the chamber existing — before the first one is sent; a file
//! with rows that `track` could not solve is refused unless `--skip-not-ok`; the rig is
//! vented at the end, on any error, and on Ctrl-C or SIGTERM (which only raise a flag that
//! the loops poll at least every 20 ms; a second Ctrl-C exits at once and leaves the venting
//! to the board's watchdog). `--mock` runs the board's state machine (the device model) in
//! process, in real time, so the whole command can be tried and tested without hardware.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use ancf_core::Robot;
use ancf_hw::client::{Client, ClientConfig, ClientError, Stats};
use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::SerialTransport;
use ancf_hw::sim::{FaultPlan, SimClock, SimLink, SimOptions};
use ancf_hw::transport::Transport;
use ancf_hw::{Pressures, Status};
use ancf_report::csv::Table;
use ancf_report::provenance::{self, Provenance};
use ancf_report::replay::{pressure_header, pressure_rows, PressureRow};
use ancf_report::robot::{load_robot, robot_with_base};
use ancf_report::Names;
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use crate::common::{count, emit, json_line};

/// How to reach the board (shared by `send` and `device`).
#[derive(clap::Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("link").required(true).args(["port", "mock"])))]
pub struct LinkArgs {
    /// Serial port of the regulator board (e.g. /dev/ttyUSB0 or /dev/ttyACM0).
    #[arg(long, value_name = "PATH")]
    pub port: Option<String>,
    /// Talk to the built-in model of the board instead (same protocol and state machine,
    /// real time): try a command without hardware.
    #[arg(long)]
    pub mock: bool,
    /// Baud rate; must match the firmware's ANCF_BAUD.
    #[arg(long, value_name = "B", default_value_t = 115_200)]
    pub baud: u32,
    /// Wait after opening the port, ms: an Arduino Nano resets when its port opens and
    /// starts the sketch after its bootloader (about 1-2 s). 0 for boards that do not reset.
    #[arg(long, value_name = "MS", default_value_t = 2000)]
    pub boot_wait_ms: u64,
    /// Time to wait for each reply before resending the request, ms.
    #[arg(long, value_name = "MS", default_value_t = 200)]
    pub reply_timeout_ms: u64,
    /// Attempts per request before giving up.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub attempts: u32,
    /// Link watchdog time to ask the board for, ms (it vents when no valid frame arrives
    /// for this long); 0 keeps the board's default (500 ms). The board allows 50-5000.
    #[arg(long, value_name = "MS", default_value_t = 0)]
    pub watchdog_ms: u16,
    /// Robot file (TOML) whose per-section pressure limits apply; the built-in robot of the
    /// paper if left out.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Testing: faults for the --mock board, e.g. `hang-at=5`, `cut-at=3`, `mute-at=3`,
    /// `disconnect-at=4` (the n-th write), `drop=0.01`, `corrupt=0.01`, `seed=7`.
    #[arg(long, value_name = "SPEC", hide = true)]
    pub mock_faults: Option<String>,
    /// Channels (regulators) of the --mock board, 1-8; default: the robot's sections, or a
    /// spatial robot's chambers (one regulator each).
    #[arg(long, value_name = "N")]
    pub mock_channels: Option<u8>,
}

/// Arguments of `ancf send`.
#[derive(clap::Args, Debug)]
pub struct SendArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub link: LinkArgs,
    /// Pressure sequence: the CSV `ancf track` writes, or any CSV with columns p1_kpa..pS_kpa
    /// (signed kPa: + chamber 1, - chamber 2) and optionally status; for a spatial robot
    /// (--robot with dimensions = 3) p1_kpa..pN_kpa, one per chamber and board channel, ≥ 0.
    #[arg(value_name = "PRESSURES.csv")]
    pub pressures: PathBuf,
    /// Rows per second.
    #[arg(long, value_name = "R", default_value_t = 10.0)]
    pub rate_hz: f64,
    /// Skip rows whose status is not `ok` (the pressures of the row before stay on) instead
    /// of refusing the file.
    #[arg(long)]
    pub skip_not_ok: bool,
    /// Print one JSON object instead of the summary line.
    #[arg(long)]
    pub json: bool,
    /// Base angle of the rig, degrees counter-clockwise from +x (default: the robot's);
    /// checked against the file's `# ancf track:` line.
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub base_angle_deg: Option<f64>,
    /// Send a file computed for another robot or base angle (its `# ancf track:` line)
    /// anyway.
    #[arg(long)]
    pub allow_mismatch: bool,
}

/// Arguments of `ancf device`.
#[derive(clap::Args, Debug)]
pub struct DeviceArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub link: LinkArgs,
    #[command(subcommand)]
    #[allow(missing_docs)]
    pub action: DeviceAction,
}

/// What `ancf device` does.
#[derive(clap::Subcommand, Debug)]
pub enum DeviceAction {
    /// Handshake (which vents the board) and print its status: firmware, limits, faults.
    Status {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Set every setpoint to zero.
    Vent,
    /// Set pressures and hold them (keeping the board's watchdog fed) for --hold-s seconds
    /// or until Ctrl-C, then vent.
    Set {
        /// Signed pressure per section, kPa (+ feeds chamber 1, - chamber 2), e.g. 100,-50;
        /// for a spatial robot one pressure ≥ 0 per chamber.
        #[arg(
            long,
            value_name = "P1,P2,...",
            value_delimiter = ',',
            allow_hyphen_values = true,
            num_args = 1,
            required = true
        )]
        pressures_kpa: Vec<f64>,
        /// How long to hold, s; until Ctrl-C if left out.
        #[arg(long, value_name = "S", allow_hyphen_values = true)]
        hold_s: Option<f64>,
    },
}

/// Ctrl-C or SIGTERM was received (set by the handler installed by [`install_interrupt`]).
pub fn interrupted() -> bool {
    interrupt_flag().load(Ordering::Relaxed)
}

fn interrupt_flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Makes Ctrl-C and SIGTERM raise the interrupt flag instead of killing the process, so
/// that the rig is vented first; a second one (flag already raised) exits at once.
pub fn install_interrupt() -> Result<()> {
    static DONE: OnceLock<()> = OnceLock::new();
    if DONE.get().is_some() {
        return Ok(());
    }
    let flag = interrupt_flag().clone();
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 1, flag.clone())
            .and_then(|_| signal_hook::flag::register(sig, flag.clone()))
            .context("cannot install the Ctrl-C handler")?;
    }
    let _ = DONE.set(());
    Ok(())
}

/// Parses `--mock-faults` (`key=value` pairs separated by commas; `FaultPlan`'s syntax).
fn parse_faults(spec: &str) -> Result<FaultPlan> {
    spec.parse().map_err(|e| anyhow!("--mock-faults: {e}"))
}

/// The robot, where it came from, and its limits per section (Pa).
struct RobotLimits {
    robot: Robot<f64>,
    label: String,
}

impl RobotLimits {
    fn load(link: &LinkArgs) -> Result<Self> {
        let loaded = load_robot(link.robot.as_deref())?;
        Ok(RobotLimits {
            robot: loaded.robot,
            label: loaded.label,
        })
    }

    fn limits_pa(&self) -> Vec<f64> {
        self.robot
            .sections()
            .iter()
            .map(|s| s.max_pressure_pa)
            .collect()
    }

    /// The robot's own checks (finite, limit, chamber), with `what` in front of the error.
    fn check(&self, kpa: &[f64], what: &str) -> Result<()> {
        if kpa.len() == self.robot.sections().len() {
            ancf_report::input::check_pressures_kpa(&self.robot, kpa)
                .map_err(|e| anyhow!("{what}{e} ({})", self.label))?;
        }
        let pa: Vec<f64> = kpa.iter().map(|p| p * 1e3).collect();
        self.robot
            .load_from_pressures_pa(&pa)
            .map(|_| ())
            .map_err(|e| anyhow!("{what}{e} ({})", self.label))
    }
}

/// Longest `--hold-s`, s (a year): beyond it a time is a typo, and far beyond it does not
/// fit a `Duration`.
const MAX_HOLD_S: f64 = 365.0 * 86_400.0;
/// Slowest `--rate-hz`: one row a minute.
pub(crate) const MIN_RATE_HZ: f64 = 1.0 / 60.0;
/// Longest `--boot-wait-ms` and `--reply-timeout-ms`, ms.
const MAX_WAIT_MS: u64 = 60_000;
/// Most `--attempts`.
const MAX_ATTEMPTS: u32 = 100;
/// The link watchdog times the board accepts, ms (0 keeps its default).
const WATCHDOG_MS: std::ops::RangeInclusive<u16> = 50..=5000;

/// Range checks of the link's numbers, before anything is opened.
pub(crate) fn check_link(link: &LinkArgs) -> Result<()> {
    if !(1..=MAX_ATTEMPTS).contains(&link.attempts) {
        bail!(
            "--attempts must be 1 to {MAX_ATTEMPTS} (got {})",
            link.attempts
        );
    }
    if !(1..=MAX_WAIT_MS).contains(&link.reply_timeout_ms) {
        bail!(
            "--reply-timeout-ms must be 1 to {MAX_WAIT_MS} ms (got {})",
            link.reply_timeout_ms
        );
    }
    if link.boot_wait_ms > MAX_WAIT_MS {
        bail!(
            "--boot-wait-ms must be 0 to {MAX_WAIT_MS} ms (got {})",
            link.boot_wait_ms
        );
    }
    if link.watchdog_ms != 0 && !WATCHDOG_MS.contains(&link.watchdog_ms) {
        // The board would clamp it: a shorter watchdog than asked for is not one to
        // accept silently.
        bail!(
            "--watchdog-ms must be 0 (the board's default, 500 ms) or {} to {} ms, the range the board accepts (got {})",
            WATCHDOG_MS.start(),
            WATCHDOG_MS.end(),
            link.watchdog_ms
        );
    }
    Ok(())
}

/// A client that, if a panic unwinds past it (pressure may be applied), vents the rig and
/// says so on stderr; ordinary ends go through [`PanicVent::into_inner`].
pub(crate) struct PanicVent(pub(crate) Option<Client<Box<dyn Transport>>>);

impl PanicVent {
    pub(crate) fn client(&mut self) -> Result<&mut Client<Box<dyn Transport>>> {
        self.0.as_mut().context("the link is closed")
    }

    pub(crate) fn into_inner(mut self) -> Result<Client<Box<dyn Transport>>> {
        self.0.take().context("the link is closed")
    }
}

impl Drop for PanicVent {
    fn drop(&mut self) {
        if let Some(client) = self.0.take() {
            if std::thread::panicking() {
                eprintln!("error: internal error (above); {}", vent_note(client));
            }
            // Otherwise the client's own drop vents.
        }
    }
}

/// Opens the link (the port, or a mock board of `channels` channels unless
/// `--mock-channels` says otherwise) without handshaking.
pub(crate) fn open_transport(
    link: &LinkArgs,
    channels: usize,
) -> Result<(Box<dyn Transport>, String)> {
    check_link(link)?;
    let channels = match link.mock_channels {
        Some(n) if (1..=ancf_hw::MAX_SECTIONS as u8).contains(&n) => n,
        Some(n) => bail!(
            "--mock-channels must be 1 to {} (the protocol's channels; got {n})",
            ancf_hw::MAX_SECTIONS
        ),
        None => channels.clamp(1, ancf_hw::MAX_SECTIONS) as u8,
    };
    let opened: (Box<dyn Transport>, String) = match (&link.port, link.mock) {
        (Some(port), false) => {
            let t =
                SerialTransport::open(port, link.baud, Duration::from_millis(link.boot_wait_ms))?;
            (Box::new(t), port.clone())
        }
        (None, true) => {
            let faults = match &link.mock_faults {
                Some(spec) => parse_faults(spec)?,
                None => FaultPlan::default(),
            };
            let device = DeviceConfig {
                sections: channels,
                ..DeviceConfig::default()
            };
            let (t, _handle) = SimLink::new(SimOptions {
                device,
                faults,
                clock: SimClock::Real,
                ..SimOptions::default()
            });
            (Box::new(t), "the mock board".to_string())
        }
        // clap's ArgGroup guarantees exactly one.
        _ => bail!("give exactly one of --port and --mock"),
    };
    Ok(opened)
}

/// The client's settings from the flags, with these per-section limits.
pub(crate) fn client_config(link: &LinkArgs, section_limits_pa: Option<Vec<f64>>) -> ClientConfig {
    ClientConfig {
        reply_timeout: Duration::from_millis(link.reply_timeout_ms),
        attempts: link.attempts,
        watchdog_ms: link.watchdog_ms,
        section_limits_pa,
        vent_on_drop: true,
    }
}

/// Opens the link and handshakes; the client has the robot's limits.
fn connect(link: &LinkArgs, robot: &RobotLimits) -> Result<(Client<Box<dyn Transport>>, String)> {
    let (transport, label) = open_transport(link, robot.robot.sections().len())?;
    let config = client_config(link, Some(robot.limits_pa()));
    let client =
        Client::connect(transport, config).with_context(|| format!("{label}: handshake"))?;
    Ok((client, label))
}

/// Vents and ends the session; says how that went, for the last message.
pub(crate) fn vent_note(client: Client<Box<dyn Transport>>) -> String {
    let watchdog = client.info().watchdog_ms;
    match client.close() {
        Ok(()) => "the rig was vented".into(),
        Err(e) => format!(
            "the vent was not acknowledged ({e}); the board vents by itself {watchdog} ms after its last valid frame"
        ),
    }
}

/// One row to send.
pub(crate) struct Planned {
    pub(crate) line: usize,
    pub(crate) pressures: Pressures,
}

/// What `ancf send` reports.
#[derive(Clone, Debug, Serialize)]
pub struct SendReport {
    /// The file.
    pub file: String,
    /// Where the rows went.
    pub target: String,
    /// Rows in the file.
    pub rows: usize,
    /// Rows sent and acknowledged.
    pub sent: usize,
    /// Rows skipped (status not `ok`, with `--skip-not-ok`).
    pub skipped: usize,
    /// Rows sent later than one period after their time.
    pub late: usize,
    /// Rows per second asked for.
    pub rate_hz: f64,
    /// Time from the first row to the vent, s.
    pub duration_s: f64,
    /// Frames resent after a timeout.
    pub retries: u64,
    /// Median round trip of the requests, ms.
    pub round_trip_median_ms: Option<f64>,
    /// Longest round trip, ms.
    pub round_trip_max_ms: Option<f64>,
    /// The vent at the end was acknowledged.
    pub vented: bool,
}

pub(crate) fn ms(d: Option<Duration>) -> Option<f64> {
    d.map(|d| d.as_secs_f64() * 1e3)
}

/// A row of the file that will be sent: its line and signed pressures, kPa.
struct KpaRow {
    line: usize,
    kpa: Vec<f64>,
}

/// The rows to send (the file's `ok` rows, each checked against the robot) and how many
/// were skipped; refuses a file with rows that are not ok unless `skip_not_ok`.
fn plan_rows(
    rows: &[PressureRow],
    label: &str,
    skip_not_ok: bool,
    robot: &RobotLimits,
) -> Result<(Vec<KpaRow>, usize)> {
    let not_ok: Vec<&PressureRow> = rows
        .iter()
        .filter(|r| r.pressures_kpa.is_none() || r.status.as_deref().is_some_and(|s| s != "ok"))
        .collect();
    if !not_ok.is_empty() && !skip_not_ok {
        let first = not_ok[0];
        // Not ok: a status other than `ok`, or (without a status column) no pressures.
        let why = match &first.status {
            Some(s) => format!("status {s:?}"),
            None => "no pressures".to_string(),
        };
        bail!(
            "{label}: {} of {} rows are not ok (first: line {}, {why}); refusing to stream it \
             (--skip-not-ok skips them, holding the pressures before)",
            not_ok.len(),
            rows.len(),
            first.line
        );
    }
    let mut out = Vec::new();
    for r in rows {
        let ok = r.status.as_deref().is_none_or(|s| s == "ok");
        if let (Some(p), true) = (&r.pressures_kpa, ok) {
            robot.check(p, &format!("{label}:{}: ", r.line))?;
            out.push(KpaRow {
                line: r.line,
                kpa: p.clone(),
            });
        }
    }
    if out.is_empty() {
        bail!("{label}: no row to send (every row is not ok)");
    }
    let skipped = rows.len() - out.len();
    Ok((out, skipped))
}

/// Runs `ancf send`.
pub fn run_send(args: SendArgs) -> Result<()> {
    if !(args.rate_hz.is_finite() && (MIN_RATE_HZ..=1000.0).contains(&args.rate_hz)) {
        bail!(
            "--rate-hz must be {MIN_RATE_HZ:.6} (one row a minute) to 1000 rows per second (got {})",
            args.rate_hz
        );
    }
    check_link(&args.link)?;
    if let Some(path) = args.link.robot.clone() {
        if ancf_robot_file::spatial::file_dimensions(&path)? == 3 {
            return crate::spatial_send::run_send(args, &path);
        }
    }
    let robot = RobotLimits::load(&args.link)?;
    // A file without a header is asked for the pressure columns, as replay asks.
    let table = Table::read_expecting(
        &args.pressures,
        &pressure_header(robot.robot.sections().len()),
    )?;
    if table.rows.is_empty() {
        bail!("{}: no rows (only a header): nothing to send", table.label);
    }
    let rig = robot_with_base(&robot.robot, args.base_angle_deg, Names::Flags)?;
    let ours = Provenance::of(&robot.label, &rig, 0.0);
    // Said once the file is known to be sendable (an error stays one line).
    let note = provenance::check(&table, &ours, args.allow_mismatch, "--allow-mismatch")?;
    let rows = pressure_rows(&table, robot.robot.sections().len())?;
    let (rows_kpa, skipped) = plan_rows(&rows, &table.label, args.skip_not_ok, &robot)?;
    install_interrupt()?;
    let (client, target) = connect(&args.link, &robot)?;
    let mut guard = PanicVent(Some(client));
    let client = guard.client()?;
    // The board's own limit is known only now: check every row against it too, still before
    // the first is sent.
    let mut planned = Vec::with_capacity(rows_kpa.len());
    for r in &rows_kpa {
        let pressures = client
            .check_pressures_kpa(&r.kpa)
            .map_err(|e| anyhow!("{}:{}: {e}", table.label, r.line))?;
        planned.push(Planned {
            line: r.line,
            pressures,
        });
    }
    if let Some(note) = note {
        eprintln!("{note}");
    }
    let counts = (rows.len(), skipped);
    stream_and_report(guard, &planned, &args, &table.label, target, counts)
}

/// Streams the planned rows (every one checked), vents, and prints the report: the end of
/// `ancf send` for planar and spatial robots alike. `counts` is the file's rows and the
/// rows skipped.
pub(crate) fn stream_and_report(
    mut guard: PanicVent,
    planned: &[Planned],
    args: &SendArgs,
    label: &str,
    target: String,
    (rows, skipped): (usize, usize),
) -> Result<()> {
    let client = guard.client()?;
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let bar = progress(planned.len());
    let t0 = client.now();
    let (sent, late, failure) = stream(client, planned, (t0, period), label, &bar);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let duration = client.now().saturating_sub(t0);
    let stats: Stats = client.stats().clone();
    let watchdog = client.info().watchdog_ms;
    let vent = guard.into_inner()?.close();
    if let Some(f) = failure {
        let how = match vent {
            Ok(()) => "the rig was vented".to_string(),
            Err(_) => format!("the vent was not acknowledged; the board vents by itself {watchdog} ms after its last valid frame"),
        };
        bail!("{f}; {how}");
    }
    vent.map_err(|e| anyhow!("{target}: every row was sent, but the vent at the end failed: {e}"))?;
    let report = SendReport {
        file: label.to_string(),
        target,
        rows,
        sent,
        skipped,
        late,
        rate_hz: args.rate_hz,
        duration_s: duration.as_secs_f64(),
        retries: stats.retries,
        round_trip_median_ms: ms(stats.median_round_trip()),
        round_trip_max_ms: ms(stats.quantile_round_trip(1.0)),
        vented: true,
    };
    if args.json {
        emit(&json_line(&report)?)
    } else {
        emit(&send_text(&report))
    }
}

/// A progress bar of `rows` rows on stderr when it is a terminal.
pub(crate) fn progress(rows: usize) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::with_draw_target(Some(rows as u64), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("send [{bar:40}] {pos}/{len} rows, {per_sec}, eta {eta}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    })
}

/// Sends the rows at their times (row `k` at `t0 + k × period`, the last held for its period
/// too): rows sent, rows late, and why it stopped early, if it did.
pub(crate) fn stream(
    client: &mut Client<Box<dyn Transport>>,
    planned: &[Planned],
    (t0, period): (Duration, Duration),
    label: &str,
    bar: &Option<ProgressBar>,
) -> (usize, usize, Option<String>) {
    let mut late = 0;
    let mut sent = 0;
    let interrupted_after =
        |sent: usize| format!("interrupted after {sent} of {} rows", planned.len());
    let mut failure: Option<String> = None;
    for (k, row) in planned.iter().enumerate() {
        let due = t0 + period.mul_f64(k as f64);
        match client.wait_until(due, &interrupted) {
            Ok(true) => {}
            Ok(false) => {
                failure = Some(interrupted_after(sent));
                break;
            }
            Err(e) => {
                failure = Some(format!("{label}: before line {}: {e}", row.line));
                break;
            }
        }
        if client.now() > due + period {
            late += 1;
        }
        if let Err(e) = client.set_pressures_hpa(row.pressures) {
            failure = Some(format!("{label}:{}: {e}", row.line));
            break;
        }
        sent += 1;
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if failure.is_none() {
        // The last row gets its period too.
        let end = t0 + period.mul_f64(planned.len() as f64);
        match client.wait_until(end, &interrupted) {
            Ok(true) => {}
            Ok(false) => failure = Some(interrupted_after(sent)),
            Err(e) => failure = Some(format!("{label}: holding the last row: {e}")),
        }
    }
    (sent, late, failure)
}

pub(crate) fn send_text(r: &SendReport) -> String {
    let mut s = format!(
        "sent {} of {} to {} at {} Hz in {:.2} s: every setpoint acknowledged",
        count(r.sent, "row"),
        r.file,
        r.target,
        r.rate_hz,
        r.duration_s
    );
    if r.retries > 0 {
        let _ = write!(s, " ({} resent)", r.retries);
    }
    if let (Some(med), Some(max)) = (r.round_trip_median_ms, r.round_trip_max_ms) {
        let _ = write!(s, ", round trip median {med:.2} ms, max {max:.2} ms");
    }
    if r.skipped > 0 {
        let _ = write!(s, "; {} not ok skipped", count(r.skipped, "row"));
    }
    if r.late > 0 {
        let _ = write!(
            s,
            "; {} late (the link is slower than --rate-hz)",
            count(r.late, "row")
        );
    }
    s.push_str("; vented\n");
    s
}

/// `ancf device status` as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct StatusJson {
    /// The port, or the mock board.
    pub device: String,
    /// major.minor.patch
    pub firmware: String,
    /// Protocol version.
    pub protocol: u8,
    /// Sections driven.
    pub sections: u8,
    /// The board's own limit, kPa.
    pub max_kpa: f64,
    /// Link watchdog, ms.
    pub watchdog_ms: u16,
    /// Faults reported by the handshake (how the previous session ended).
    pub faults_before: Vec<String>,
    /// Faults since the handshake.
    pub faults: Vec<String>,
    /// Link watchdog trips since power-up.
    pub watchdog_trips: u16,
    /// Corrupted frames dropped since power-up.
    pub bad_frames: u16,
    /// One per section.
    pub section: Vec<SectionJson>,
}

/// One section of [`StatusJson`].
#[derive(Clone, Debug, Serialize)]
pub struct SectionJson {
    /// Signed target, kPa.
    pub target_kpa: f64,
    /// Regulator setpoint, kPa.
    pub output_kpa: f64,
    /// Open valve: 0 none, 1 chamber 1, 2 chamber 2.
    pub valve: u8,
    /// Switching phase.
    pub phase: String,
}

fn names(f: ancf_hw::Faults) -> Vec<String> {
    f.names().map(String::from).collect()
}

fn status_json(device: &str, info: &ancf_hw::DeviceInfo, s: &Status) -> StatusJson {
    StatusJson {
        device: device.to_string(),
        firmware: format!(
            "{}.{}.{}",
            info.firmware[0], info.firmware[1], info.firmware[2]
        ),
        protocol: info.protocol_version,
        sections: info.sections,
        max_kpa: info.max_hpa as f64 / 10.0,
        watchdog_ms: info.watchdog_ms,
        faults_before: names(info.faults),
        faults: names(s.faults),
        watchdog_trips: s.watchdog_trips,
        bad_frames: s.bad_frames,
        section: s
            .sections()
            .iter()
            .enumerate()
            .map(|(i, x)| SectionJson {
                target_kpa: x.target_hpa as f64 / 10.0,
                output_kpa: x.output_hpa as f64 / 10.0,
                valve: s.valve(i),
                phase: x.phase.name().to_string(),
            })
            .collect(),
    }
}

fn status_text(j: &StatusJson) -> String {
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "device: {} (firmware {}, protocol {})",
        j.device, j.firmware, j.protocol
    );
    let _ = writeln!(
        s,
        "sections: {}, limit {:.1} kPa, watchdog {} ms",
        j.sections, j.max_kpa, j.watchdog_ms
    );
    let _ = writeln!(s, "faults before this session: {}", list(&j.faults_before));
    let _ = writeln!(s, "faults now: {}", list(&j.faults));
    let _ = writeln!(
        s,
        "since power-up: {} watchdog trips, {} bad frames",
        j.watchdog_trips, j.bad_frames
    );
    for (i, x) in j.section.iter().enumerate() {
        let valve = match x.valve {
            0 => "closed",
            1 => "chamber 1 open",
            2 => "chamber 2 open",
            _ => "both open (fault)",
        };
        let _ = writeln!(
            s,
            "section {}: target {:+.1} kPa, output {:.1} kPa, valves {valve}, {}",
            i + 1,
            x.target_kpa,
            x.output_kpa,
            phase_words(&x.phase, x.target_kpa)
        );
    }
    s
}

/// A section's phase for people: "switching" on a board that was just vented (a reset or a
/// handshake) is its dead time before the boot vent, not a chamber change under way.
fn phase_words(phase: &str, target_kpa: f64) -> String {
    match (phase, target_kpa == 0.0) {
        ("switching", true) => {
            "vented (both valves closed for the dead time, then each chamber exhausts once)".into()
        }
        ("switching", false) => "switching chambers (both valves closed for the dead time)".into(),
        ("venting", _) => "venting (the chamber exhausts through its regulator)".into(),
        ("opening", _) => "opening (the setpoint waits for the valve to settle)".into(),
        (other, _) => other.into(),
    }
}

/// Runs `ancf device`.
pub fn run_device(args: DeviceArgs) -> Result<()> {
    if let Some(path) = args.link.robot.clone() {
        if ancf_robot_file::spatial::file_dimensions(&path)? == 3 {
            return crate::spatial_send::run_device(args, &path);
        }
    }
    let robot = RobotLimits::load(&args.link)?;
    device_action(
        args.action,
        || connect(&args.link, &robot),
        |p| robot.check(p, "--pressures-kpa: "),
    )
}

/// Runs an `ancf device` action on the client `connect` makes; `check` refuses pressures
/// for `set` before connecting. `set`'s pressures are padded with zeros to the board's
/// channels (a spatial robot's chambers on a board with more channels; a planar client
/// has exactly as many).
pub(crate) fn device_action(
    action: DeviceAction,
    connect: impl Fn() -> Result<(Client<Box<dyn Transport>>, String)>,
    check: impl Fn(&[f64]) -> Result<()>,
) -> Result<()> {
    match action {
        DeviceAction::Status { json } => {
            let (mut client, target) = connect()?;
            let status = client
                .status()
                .with_context(|| format!("{target}: status"))?;
            let j = status_json(&target, client.info(), &status);
            client.close().with_context(|| format!("{target}: vent"))?;
            if json {
                let mut t = serde_json::to_string(&j)?;
                t.push('\n');
                emit(&t)
            } else {
                emit(&status_text(&j))
            }
        }
        DeviceAction::Vent => {
            let (client, target) = connect()?;
            client.close().with_context(|| format!("{target}: vent"))?;
            emit(&format!("{target}: vented\n"))
        }
        DeviceAction::Set {
            pressures_kpa,
            hold_s,
        } => {
            let until = match hold_s {
                Some(h) if h.is_finite() && (0.0..=MAX_HOLD_S).contains(&h) => {
                    Duration::from_secs_f64(h)
                }
                Some(h) => bail!(
                    "--hold-s must be 0 to {MAX_HOLD_S} s (a year; leave it out to hold until Ctrl-C) (got {h})"
                ),
                None => Duration::MAX,
            };
            check(&pressures_kpa)?;
            install_interrupt()?;
            let (client, target) = connect()?;
            let mut guard = PanicVent(Some(client));
            let client = guard.client()?;
            let mut command = pressures_kpa.clone();
            command.resize(command.len().max(client.info().sections as usize), 0.0);
            let t0 = client.now();
            let held = client
                .set_pressures_kpa(&command)
                .map_err(|e| held_error(e, "set"))
                .and_then(|_| {
                    eprintln!(
                        "{target}: holding {} kPa{}",
                        pressures_kpa
                            .iter()
                            .map(|p| format!("{p:+.1}"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        if hold_s.is_none() {
                            " until Ctrl-C"
                        } else {
                            ""
                        }
                    );
                    client
                        .wait_until(t0.saturating_add(until), &interrupted)
                        .map_err(|e| held_error(e, "hold"))
                });
            let t = client.now().saturating_sub(t0).as_secs_f64();
            let note = vent_note(guard.into_inner()?);
            match held {
                Ok(true) => emit(&format!("{target}: held for {t:.2} s; {note}\n")),
                Ok(false) => emit(&format!(
                    "{target}: stopped by Ctrl-C after {t:.2} s; {note}\n"
                )),
                Err(e) => Err(anyhow!("{target}: {e}; {note}")),
            }
        }
    }
}

fn held_error(e: ClientError, what: &str) -> anyhow::Error {
    anyhow!("{what}: {e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_after_pressure_was_applied_vents() {
        let (link, handle) = SimLink::new(SimOptions {
            device: DeviceConfig {
                sections: 2,
                ..DeviceConfig::default()
            },
            ..SimOptions::default()
        });
        let config = ClientConfig {
            reply_timeout: Duration::from_millis(200),
            attempts: 3,
            watchdog_ms: 0,
            section_limits_pa: None,
            vent_on_drop: false,
        };
        let transport: Box<dyn Transport> = Box::new(link);
        let client = Client::connect(transport, config).expect("handshake");
        let h = handle.clone();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let mut guard = PanicVent(Some(client));
            let c = guard.client().expect("open");
            c.set_pressures_kpa(&[50.0, -30.0]).expect("set");
            assert_eq!(h.target_hpa(0), 500);
            panic!("a bug after the pressures were applied");
        }));
        assert!(r.is_err());
        // The client does not vent on drop here: the guard did.
        assert_eq!(handle.target_hpa(0), 0);
        assert_eq!(handle.target_hpa(1), 0);
    }
}
