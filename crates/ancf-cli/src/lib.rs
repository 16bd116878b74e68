//! The library behind the `ancf` command line tool.
//!
//! The binary (`src/main.rs`) only parses arguments and dispatches. The commands' requests,
//! runs and JSON reports are the `ancf-report` crate, shared with the Python module; each
//! module here adds a command's flags, text output, plots and files:
//! [`forward`], [`inverse`] (planar; spatial in [`spatial_track`]), [`track`], [`replay`], [`workspace`], [`identify`], [`calibrate`],
//! [`device`] (`send`, `device`: the pressure rig) and [`follow`] (live control: targets
//! streamed in, solved warm and sent as they arrive, with optional model-based feedback from
//! measured tips and a digital twin of a different arm to try it on without hardware; the
//! loop, controller and twin are `ancf_report::{follow, feedback, twin}`). [`common`] holds
//! what they share (the robot options, output written as it is computed), [`plot`] the SVG
//! drawings.
#![warn(missing_docs)]

pub mod calibrate;
pub mod common;
pub mod device;
pub mod follow;
pub mod forward;
pub mod identify;
pub mod inverse;
pub mod output;
pub mod plot;
pub mod replay;
pub mod spatial_replay;
pub mod spatial_send;
pub mod spatial_track;
/// Robot files (the `ancf-robot-file` crate, shared with the Python module).
pub use ancf_robot_file as robot_file;
pub mod track;
pub mod workspace;

/// Collapses an error chain printed with `{:#}` to one line (for `error: …` on stderr).
pub fn one_line_error(e: &anyhow::Error) -> String {
    format!("{e:#}")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// A command-line usage error as one `error: …` line with exit code 2 (clap's own form adds
/// a usage block and a tip); `--help` and `--version` print as usual.
pub fn usage_error(e: clap::Error) -> std::process::ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit()
    }
    // The message is the text before clap's usage block and tip, on one line.
    let text = e.to_string();
    let message: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    eprintln!("error: {message} (see --help)");
    std::process::ExitCode::from(2)
}
