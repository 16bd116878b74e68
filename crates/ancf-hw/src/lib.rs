//! # ancf-hw
//!
//! The pressure rig of the paper (§V-B): an Arduino Nano drives one SMC ITV1050
//! electro-pneumatic regulator per section through an analog setpoint, and two solenoid
//! valves per regulator that choose which chamber of the section gets the pressure. This
//! crate speaks to that board over USB serial, safely.
//!
//! - [`cobs`], [`crc`], [`frame`], [`message`]: the protocol of `docs/protocol.md` —
//!   COBS framing that resynchronises after garbage, CRC-32, sequence numbers echoed by the
//!   replies, a version handshake. `no_std`, no heap: the same code could run on the device.
//! - [`device`]: the firmware's state machine as a model (`no_std` too), with the same
//!   clamps, chamber-switching sequence and link watchdog as `firmware/`.
//! - [`client`] (feature `std`): connect, handshake, set pressures, vent, status, with
//!   timeouts and bounded retries over a [`transport::Transport`]; vents when dropped.
//! - [`rig`] (feature `std`): a live, thread-safe rig over the client, its watchdog fed
//!   by a heartbeat thread however slowly the caller calls; fails, vents and stays failed
//!   when the board stops answering, within a documented time; vents on close and drop.
//! - [`sim`] (feature `std`): the device model behind a simulated link with fault
//!   injection (dropped, corrupted, delayed and inserted bytes, a device that hangs, a cut
//!   line, a disconnect), in virtual or real time.
//! - [`serial`] (feature `serial`): the real transport through `serialport` (no libudev),
//!   and a virtual device on a pseudo-terminal for testing the real serial path.
//!
//! ```
//! use ancf_hw::client::{Client, ClientConfig};
//! use ancf_hw::sim::{SimLink, SimOptions};
//!
//! let (link, handle) = SimLink::new(SimOptions::default());   // virtual time, no faults
//! let mut client = Client::connect(link, ClientConfig::default()).unwrap();
//! assert_eq!(client.info().sections, 2);
//! client.set_pressures_kpa(&[120.0, -80.0]).unwrap();           // + chamber 1, - chamber 2
//! client.hold(std::time::Duration::from_millis(400), &|| false).unwrap();
//! assert_eq!(handle.output_hpa(0), 1200);
//! drop(client);                                                 // vents
//! assert_eq!(handle.target_hpa(0), 0);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cobs;
pub mod crc;
pub mod device;
pub mod frame;
pub mod message;

#[cfg(feature = "std")]
pub mod client;
#[cfg(feature = "std")]
pub mod rig;
#[cfg(feature = "serial")]
pub mod serial;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod transport;

pub use device::{Device, DeviceConfig, ResetCause};
pub use frame::{Frame, FrameDecoder, FrameError, WireFrame};
pub use message::{
    DeviceInfo, ErrorCode, Faults, Phase, Pressures, Reply, Request, SectionStatus, Status,
    MAX_SECTIONS, PROTOCOL_VERSION,
};

/// The README's example compiles (it needs hardware to run).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
