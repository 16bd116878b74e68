//! `ancf send` for a spatial robot file (`dimensions = 3`): one regulator per chamber, the
//! chambers on the board's channels `1..=N` (section by section), the channels beyond them
//! held at zero.
//!
//! Everything is checked before the first row is sent: each pressure finite, `≥ 0` and
//! within its chamber's limit (the file's row and column named), the file's
//! `# ancf track:` line, and — after the handshake — that the board drives at least as
//! many channels as the robot has chambers (both counts named) and its own limit. A board
//! with fewer channels is vented and nothing is sent: never a partial command.

use std::path::Path;

use ancf_hw::client::{Client, ClientError};
use ancf_report::csv::Table;
use ancf_report::replay::pressure_header;
use ancf_report::spatial::SpatialModel;
use ancf_report::spatial_replay::{SpatialPressureColumns, SpatialPressureRow};
use anyhow::{anyhow, bail, Result};

use crate::device::{
    client_config, device_action, install_interrupt, open_transport, stream_and_report, DeviceArgs,
    PanicVent, Planned, SendArgs,
};
use crate::spatial_replay::check_origin;

/// Runs `ancf send` with a spatial robot.
pub fn run_send(args: SendArgs, path: &Path) -> Result<()> {
    if args.base_angle_deg.is_some() {
        bail!("--base-angle-deg is for planar robots; a spatial robot's base orientation is its file's [base] orientation_quaternion or orientation_zyx_deg");
    }
    let model = SpatialModel::load(path)?;
    let limits_kpa = model.spec.chamber_limits_kpa();
    let chambers = limits_kpa.len();
    let table = Table::read_expecting(&args.pressures, &pressure_header(chambers))?;
    if table.rows.is_empty() {
        bail!("{}: no rows (only a header): nothing to send", table.label);
    }
    let note = check_origin(&table, &model, None, args.allow_mismatch)?;
    let columns = SpatialPressureColumns::of(&table, &model)?;
    let rows = table
        .rows
        .iter()
        .map(|r| columns.row(&table, r))
        .collect::<ancf_report::Result<Vec<SpatialPressureRow>>>()?;
    let ok = |r: &SpatialPressureRow| r.status.as_deref().is_none_or(|s| s == "ok");
    let not_ok: Vec<&SpatialPressureRow> = rows
        .iter()
        .filter(|r| r.pressures_kpa.is_none() || !ok(r))
        .collect();
    if let (Some(first), false) = (not_ok.first(), args.skip_not_ok) {
        let why = match &first.status {
            Some(s) => format!("status {s:?}"),
            None => "no pressures".to_string(),
        };
        bail!(
            "{}: {} of {} rows are not ok (first: line {}, {why}); refusing to stream it \
             (--skip-not-ok skips them, holding the pressures before)",
            table.label,
            not_ok.len(),
            rows.len(),
            first.line
        );
    }
    let to_send: Vec<(usize, &Vec<f64>)> = rows
        .iter()
        .filter(|r| ok(r))
        .filter_map(|r| r.pressures_kpa.as_ref().map(|p| (r.line, p)))
        .collect();
    if to_send.is_empty() {
        bail!("{}: no row to send (every row is not ok)", table.label);
    }
    let skipped = rows.len() - to_send.len();
    install_interrupt()?;
    let (transport, target) = open_transport(&args.link, chambers)?;
    let limits_pa: Vec<f64> = limits_kpa.iter().map(|k| k * 1e3).collect();
    let client = Client::connect_channels(transport, client_config(&args.link, None), &limits_pa)
        .map_err(|e| match e {
        ClientError::TooFewChannels { .. } => anyhow!("{target}: {e}"),
        e => anyhow!("{target}: handshake: {e}"),
    })?;
    let mut guard = PanicVent(Some(client));
    let client = guard.client()?;
    let channels = client.info().sections as usize;
    // The board's own limit is known only now: every row is checked against it too, still
    // before the first is sent. Channels beyond the chambers stay at zero.
    let mut planned = Vec::with_capacity(to_send.len());
    for (line, kpa) in &to_send {
        let mut all = (*kpa).clone();
        all.resize(channels, 0.0);
        let pressures = client.check_pressures_kpa(&all).map_err(|e| {
            let e = match e {
                ClientError::AboveLimit {
                    section, limit_kpa, ..
                } => format!(
                    "chamber {} (channel {}): {} kPa exceeds the board's limit of {limit_kpa:.1} kPa; nothing was sent",
                    section + 1,
                    section + 1,
                    all[section]
                ),
                e => e.to_string(),
            };
            anyhow!("{}:{line}: {e}", table.label)
        })?;
        planned.push(Planned {
            line: *line,
            pressures,
        });
    }
    if let Some(note) = note {
        eprintln!("{note}");
    }
    stream_and_report(
        guard,
        &planned,
        &args,
        &table.label,
        target,
        (rows.len(), skipped),
    )
}

/// Runs `ancf device` with a spatial robot: the board must drive at least the robot's
/// chambers (else it is vented and refused before anything is set); `set` takes one
/// pressure `≥ 0` per chamber, each within its limit, the channels beyond held at zero.
pub fn run_device(args: DeviceArgs, path: &Path) -> Result<()> {
    let model = SpatialModel::load(path)?;
    let limits_pa: Vec<f64> = model
        .spec
        .chamber_limits_kpa()
        .iter()
        .map(|k| k * 1e3)
        .collect();
    let connect = || {
        let (transport, target) = open_transport(&args.link, limits_pa.len())?;
        let client =
            Client::connect_channels(transport, client_config(&args.link, None), &limits_pa)
                .map_err(|e| match e {
                    ClientError::TooFewChannels { .. } => anyhow!("{target}: {e}"),
                    e => anyhow!("{target}: handshake: {e}"),
                })?;
        Ok((client, target))
    };
    let check = |p: &[f64]| {
        ancf_report::spatial_replay::check_pressures(&model, p, ancf_report::Names::Flags)
            .map_err(|e| anyhow!("{e}"))
    };
    device_action(args.action, connect, check)
}
