//! The Python module `ancf` (`import ancf`): PyO3 bindings over the `ancf-report` crate (the
//! commands the CLI runs, with the same requests and reports), built into a wheel by maturin
//! (`crates/ancf-py/pyproject.toml`).
//!
//! The bindings (feature `python`, which only maturin turns on) convert arguments, arrays and
//! exceptions; everything else is `ancf-report`, tested by `cargo test --workspace` without
//! Python. Robot files are read and written by the `ancf-robot-file` crate, the CLI's own,
//! so both front ends accept exactly the same keys, with the same messages.
#![warn(missing_docs)]

pub use ancf_report as report;
pub use ancf_robot_file as robot_file;

#[cfg(feature = "python")]
mod python;
