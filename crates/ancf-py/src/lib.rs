//! The Python module `ancf` (`import ancf`): a thin PyO3 layer over `ancf-core` and
//! `ancf-workspace`, built into a wheel by maturin (`crates/ancf-py/pyproject.toml`).
//!
//! Two layers:
//! - [`engine`]: plain Rust, always built: requests in Rust types, typed error kinds, the
//!   caches (solver, atlases, tracker). `cargo test --workspace` tests it without Python.
//! - `python` (feature `python`, which only maturin turns on): argument and array
//!   conversion, exceptions, classes and docstrings.
//!
//! Robot files are read and written by the `ancf-robot-file` crate, the CLI's own, so both
//! front ends accept exactly the same keys, with the same messages.
#![warn(missing_docs)]

pub mod engine;

pub use ancf_robot_file as robot_file;

#[cfg(feature = "python")]
mod python;
#[cfg(feature = "python")]
mod rig;
