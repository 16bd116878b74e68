//! The commands of ancf, once for every front end.
//!
//! The `ancf` CLI and the Python module run the same commands on the same core. This crate
//! holds what they share, so that it exists once: for each command the **request** (plain
//! Rust values, with the front end's [`Names`] for its messages), the **run** on the core,
//! and the **report**: a `#[derive(Serialize)]` value that *is* the CLI's `--json` output and
//! the Python result's `to_dict()`. Front ends keep only argument parsing, text, plots, files
//! and arrays.
//!
//! | command | request | run | report |
//! |---|---|---|---|
//! | forward | [`forward::ForwardRequest`] | [`Model::forward`] | [`forward::ForwardReport`] |
//! | inverse | [`inverse::InverseRequest`] | [`Model::inverse`], [`Model::inverse_all`] | [`inverse::InverseReport`] |
//! | track | [`track::TrackRequest`], [`track::TrackBatch`] | [`track::track`] (rows streamed), [`Tracker::track_batch`] | [`track::TrackRowReport`] per row, [`track::TrackSummary`] |
//! | replay | [`replay::ReplayRequest`] | [`replay::replay`] (rows streamed) | [`replay::ReplayRowReport`] per row, [`replay::ReplaySummary`] |
//! | workspace | [`workspace::WorkspaceRequest`] | [`Model::workspace`] (samples streamed) | [`workspace::WorkspaceReport`] |
//! | identify flexural | [`identify::FlexuralRequest`] | [`identify::identify_flexural`] | [`identify::FlexuralReport`] |
//! | identify chambers | [`identify::ChambersRequest`] | [`identify::identify_chambers`] | [`identify::ChambersReport`] |
//! | follow | [`follow::FollowRequest`] | [`follow::follow`] (rows streamed; [`feedback::Controller`], [`twin::Twin`]) | [`follow::FollowRow`] per row, [`follow::FollowSummary`] |
//! | spatial inverse, track | [`spatial_track::SpatialTrackRequest`] | [`spatial::SpatialModel::inverse`], [`spatial_track::spatial_track`] (rows streamed) | [`spatial_track::SpatialTrackRow`] per row, [`spatial_track::SpatialTrackSummary`] |
//! | spatial replay | [`spatial_replay::SpatialPressureFile`] | [`spatial_replay::spatial_replay_file`] (rows streamed; [`spatial_replay::SpatialReplayer`]) | [`spatial_replay::SpatialReplayRowReport`] per row, [`spatial_replay::SpatialReplaySummary`] |
//! | calibrate | [`calibrate::CalibrateRequest`] | [`calibrate::calibrate`] | [`calibrate::report::CalibrationReport`] |
//!
//! Commands over many points hand each row to a callback as it is computed and keep only
//! their totals, so a front end writes output as it goes and memory stays constant in the
//! number of points. Every failure is one [`Error`] with an [`ErrorKind`] (bad input, no
//! equilibrium, unreachable, interrupted, I/O) and a one-line message; what happened at one
//! point of many is a [`PointStatus`], not an error.
//!
//! A [`Model`] (a validated robot, its solver and its atlas cache) is what commands run on;
//! [`robot::load_robot`] reads one from a robot file, [`csv::Table`] every CSV input.
//!
//! ```
//! use ancf_report::forward::{Actuation, ForwardRequest};
//! use ancf_report::{Model, Names};
//!
//! let model = Model::new(ancf_core::Robot::paper())?;
//! let request = ForwardRequest::new(Actuation::PressuresKpa(&[120.0, -80.0]), Names::Keys)
//!     .with_payload_kg(0.03);
//! let report = model.forward(&request)?.report();
//! let json = serde_json::to_string(&report).expect("a report serialises");
//! assert!(json.starts_with(r#"{"tip":{"x_m":"#));
//! assert!(json.contains(r#""pressures_kpa":[120.0,-80.0],"payload_kg":0.03"#));
//! # Ok::<(), ancf_report::Error>(())
//! ```
#![warn(missing_docs)]

pub mod calibrate;
pub mod csv;
pub mod error;
pub mod feedback;
pub mod follow;
pub mod forward;
pub mod identify;
pub mod input;
pub mod inverse;
pub mod jacobian;
pub mod model;
pub mod provenance;
pub mod replay;
pub mod robot;
pub mod spatial;
pub mod spatial_replay;
pub mod spatial_track;
pub mod status;
pub mod target_stream;
pub mod track;
pub mod tracker;
pub mod trajectory;
pub mod twin;
pub mod workspace;

pub use error::{Error, ErrorKind, Result};
pub use input::Names;
pub use model::Model;
pub use status::PointStatus;
pub use tracker::Tracker;

/// A duration in µs, as the reports give times.
pub fn micros(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e6
}
