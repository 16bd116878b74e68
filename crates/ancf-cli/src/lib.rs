//! The library behind the `ancf` command line tool.
//!
//! The binary (`src/main.rs`) only parses arguments and dispatches; the commands live here
//! so that they can be tested directly and reused by later commands (track, workspace) and
//! front ends (Python): [`robot_file`] reads and writes robot files, [`forward`] solves one
//! forward problem and reports it, [`plot`] draws a backbone as SVG.
#![warn(missing_docs)]

pub mod device;
pub mod forward;
pub mod identify;
pub mod plot;
pub mod replay;
/// Robot files (the `ancf-robot-file` crate, shared with the Python module).
pub use ancf_robot_file as robot_file;
pub mod track;
pub mod trajectory_file;
pub mod workspace;

/// Collapses an error chain printed with `{:#}` to one line (for `error: …` on stderr).
pub fn one_line_error(e: &anyhow::Error) -> String {
    format!("{e:#}")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}
