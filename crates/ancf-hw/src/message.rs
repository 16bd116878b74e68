//! Messages: what the payload of each frame kind means (docs/protocol.md §3).
//!
//! Integers are little-endian. Pressures are **signed hectopascals** (`i16`, 1 hPa =
//! 0.1 kPa): `+P` feeds chamber 1 of the section, `−P` chamber 2 (see the model page of
//! ancf-core, `docs/model.md`, section *Signed pressures*), ±3276.7 kPa of range for
//! regulators of at most 900 kPa, and a resolution finer than the Arduino's setpoint output.
//! Every length is checked exactly on decoding: a payload one byte short or long is an error,
//! never a guess.

use crate::frame::{Frame, MAX_PAYLOAD};

/// Version of this protocol; the HELLO handshake refuses any other.
pub const PROTOCOL_VERSION: u8 = 1;

/// Most sections the protocol can address (the Arduino firmware drives 2).
pub const MAX_SECTIONS: usize = 8;

/// Frame kinds. A reply's kind is its request's kind with the top bit set; `ERROR` answers
/// any request the device refuses.
pub mod kind {
    /// Host → device: version handshake, starts a session (arms the device).
    pub const HELLO: u8 = 0x01;
    /// Host → device: one signed pressure per section.
    pub const SET_PRESSURES: u8 = 0x02;
    /// Host → device: every setpoint to zero.
    pub const VENT_ALL: u8 = 0x03;
    /// Host → device: ask for the status.
    pub const GET_STATUS: u8 = 0x04;
    /// Host → device: keep the link watchdog fed, nothing else.
    pub const HEARTBEAT: u8 = 0x05;
    /// Bit set in the kind of every reply.
    pub const REPLY: u8 = 0x80;
    /// Device → host: the request was refused ([`super::ErrorCode`]).
    pub const ERROR: u8 = 0xFF;
}

/// Why a payload is not a valid message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MessageError {
    /// A kind this side does not know.
    UnknownKind(u8),
    /// The payload has the wrong length for its kind.
    BadLength {
        /// The frame kind.
        kind: u8,
        /// The payload length received.
        got: usize,
    },
    /// A field has a value outside its range (e.g. a phase code).
    BadValue {
        /// The frame kind.
        kind: u8,
    },
}

impl core::fmt::Display for MessageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MessageError::UnknownKind(k) => write!(f, "unknown message kind {k:#04x}"),
            MessageError::BadLength { kind, got } => {
                write!(
                    f,
                    "message {kind:#04x} has a payload of {got} bytes, a wrong length"
                )
            }
            MessageError::BadValue { kind } => {
                write!(f, "message {kind:#04x} has a field out of range")
            }
        }
    }
}

impl core::error::Error for MessageError {}

/// One signed pressure per section, hPa (+ chamber 1, − chamber 2), in a fixed array.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Pressures {
    values: [i16; MAX_SECTIONS],
    len: u8,
}

impl core::fmt::Debug for Pressures {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Pressures{:?}", self.as_slice())
    }
}

impl Pressures {
    /// Pressures for 1 to [`MAX_SECTIONS`] sections; `None` for more (or none).
    pub fn new(hpa: &[i16]) -> Option<Pressures> {
        if hpa.is_empty() || hpa.len() > MAX_SECTIONS {
            return None;
        }
        let mut values = [0; MAX_SECTIONS];
        values[..hpa.len()].copy_from_slice(hpa);
        Some(Pressures {
            values,
            len: hpa.len() as u8,
        })
    }

    /// Zero for each of `sections` sections (clamped to 1..=[`MAX_SECTIONS`]).
    pub fn zero(sections: usize) -> Pressures {
        Pressures {
            values: [0; MAX_SECTIONS],
            len: sections.clamp(1, MAX_SECTIONS) as u8,
        }
    }

    /// The values, hPa.
    pub fn as_slice(&self) -> &[i16] {
        &self.values[..self.len as usize]
    }

    /// Number of sections.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Never true (there is at least one section); for clippy's sake.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn encode(&self, out: &mut [u8]) -> usize {
        for (i, v) in self.as_slice().iter().enumerate() {
            out[2 * i..2 * i + 2].copy_from_slice(&v.to_le_bytes());
        }
        2 * self.len()
    }

    fn decode(kind: u8, p: &[u8]) -> Result<Pressures, MessageError> {
        if p.is_empty() || p.len() % 2 != 0 || p.len() > 2 * MAX_SECTIONS {
            return Err(MessageError::BadLength { kind, got: p.len() });
        }
        let mut values = [0i16; MAX_SECTIONS];
        for (i, c) in p.chunks_exact(2).enumerate() {
            values[i] = i16::from_le_bytes([c[0], c[1]]);
        }
        Ok(Pressures {
            values,
            len: (p.len() / 2) as u8,
        })
    }
}

/// Fault flags (a bit set). Sticky: set when the event happens, cleared by the next HELLO
/// (whose reply still reports them, so that a new session learns how the last one ended).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Faults(pub u16);

impl Faults {
    /// The link watchdog vented everything: no valid frame for the watchdog time.
    pub const WATCHDOG: u16 = 0x0001;
    /// A setpoint above the device's own limit was clamped to it.
    pub const CLAMPED: u16 = 0x0002;
    /// A corrupted frame (COBS, length or CRC) was dropped.
    pub const BAD_FRAME: u16 = 0x0004;
    /// A frame longer than the device's buffer was dropped.
    pub const RX_OVERFLOW: u16 = 0x0008;
    /// A valid frame was refused with an error reply.
    pub const BAD_REQUEST: u16 = 0x0010;
    /// The device was reset by its hardware (MCU) watchdog: the firmware had hung.
    pub const RESET_WATCHDOG: u16 = 0x0020;
    /// The device was reset by a brown-out (supply dip).
    pub const RESET_BROWNOUT: u16 = 0x0040;

    const NAMES: [(u16, &'static str); 7] = [
        (Self::WATCHDOG, "watchdog-vented"),
        (Self::CLAMPED, "clamped"),
        (Self::BAD_FRAME, "bad-frame"),
        (Self::RX_OVERFLOW, "rx-overflow"),
        (Self::BAD_REQUEST, "bad-request"),
        (Self::RESET_WATCHDOG, "reset-by-mcu-watchdog"),
        (Self::RESET_BROWNOUT, "reset-by-brownout"),
    ];

    /// Whether `flag` is set.
    pub fn has(self, flag: u16) -> bool {
        self.0 & flag != 0
    }

    /// No flag set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Names of the set flags (unknown bits are named `bit-N`), for messages.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        const BITS: [&str; 16] = [
            "bit-0", "bit-1", "bit-2", "bit-3", "bit-4", "bit-5", "bit-6", "bit-7", "bit-8",
            "bit-9", "bit-10", "bit-11", "bit-12", "bit-13", "bit-14", "bit-15",
        ];
        (0..16).filter(move |b| self.0 & (1 << b) != 0).map(|b| {
            Self::NAMES
                .iter()
                .find(|(f, _)| *f == 1 << b)
                .map_or(BITS[b], |(_, n)| n)
        })
    }
}

/// Why the device refused a request (the ERROR reply's code).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ErrorCode(pub u8);

impl ErrorCode {
    /// HELLO asked for another protocol version; detail = the device's version.
    pub const UNSUPPORTED_VERSION: ErrorCode = ErrorCode(1);
    /// The kind is not a request the device knows; detail = the kind.
    pub const UNKNOWN_KIND: ErrorCode = ErrorCode(2);
    /// The payload length is wrong; detail = the expected length.
    pub const BAD_LENGTH: ErrorCode = ErrorCode(3);
    /// SET_PRESSURES outside a session: before HELLO, or after the link watchdog (or a
    /// reset) vented the device. The host must handshake again, on purpose.
    pub const NOT_ARMED: ErrorCode = ErrorCode(4);

    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Self::UNSUPPORTED_VERSION => "unsupported protocol version",
            Self::UNKNOWN_KIND => "unknown request",
            Self::BAD_LENGTH => "bad payload length",
            Self::NOT_ARMED => "not armed (no session: watchdog trip or reset since the handshake)",
            _ => "unknown error code",
        }
    }
}

/// The description and the number, e.g. "bad payload length (code 3)".
impl core::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} (code {})", self.describe(), self.0)
    }
}

impl core::error::Error for ErrorCode {}

/// A request from the host.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Request {
    /// Version handshake. Vents, clears the sticky faults and arms the device.
    Hello {
        /// The host's protocol version ([`PROTOCOL_VERSION`]).
        version: u8,
        /// Link watchdog time wanted, ms; 0 takes the device's default. The device clamps
        /// it to its own bounds and reports the value in force.
        watchdog_ms: u16,
    },
    /// One signed pressure per section, hPa.
    SetPressures(Pressures),
    /// Every setpoint to zero (the device stays armed).
    VentAll,
    /// Ask for the status.
    GetStatus,
    /// Feeds the link watchdog.
    Heartbeat,
}

/// What the device reports in its HELLO reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// The device's protocol version.
    pub protocol_version: u8,
    /// Firmware version, major.minor.patch.
    pub firmware: [u8; 3],
    /// Sections (regulators) the device drives.
    pub sections: u8,
    /// The device's own pressure limit, hPa; it clamps every setpoint to it.
    pub max_hpa: u16,
    /// The link watchdog time now in force, ms.
    pub watchdog_ms: u16,
    /// The sticky faults from before this handshake (then cleared).
    pub faults: Faults,
}

/// Where a section's chamber-switching sequence stands (docs/protocol.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Phase {
    /// Both valves closed, setpoint zero.
    Idle = 0,
    /// A valve just opened, setpoint still zero until the valve has settled.
    Opening = 1,
    /// One valve open, setpoint applied.
    Active = 2,
    /// Setpoint zero, the valve still open: the chamber exhausts through the regulator.
    Venting = 3,
    /// Both valves closed for the break-before-make time before the other one opens.
    Switching = 4,
}

impl Phase {
    fn from_u8(v: u8) -> Option<Phase> {
        Some(match v {
            0 => Phase::Idle,
            1 => Phase::Opening,
            2 => Phase::Active,
            3 => Phase::Venting,
            4 => Phase::Switching,
            _ => return None,
        })
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Opening => "opening",
            Phase::Active => "active",
            Phase::Venting => "venting",
            Phase::Switching => "switching",
        }
    }
}

/// One section in a status reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SectionStatus {
    /// The signed target, hPa (after the device's clamp).
    pub target_hpa: i16,
    /// The regulator's setpoint at this moment, hPa (not signed: the valves tell which
    /// chamber it feeds).
    pub output_hpa: u16,
    /// Where the switching sequence stands.
    pub phase: Phase,
}

/// The device's status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status {
    /// In a session (SET_PRESSURES accepted).
    pub armed: bool,
    /// Sticky faults since the last HELLO.
    pub faults: Faults,
    /// Link watchdog trips since power-up (saturating).
    pub watchdog_trips: u16,
    /// Corrupted frames dropped since power-up (saturating).
    pub bad_frames: u16,
    /// Valve outputs: bit `2i` = section `i` chamber 1, bit `2i+1` = chamber 2.
    pub valves: u16,
    sections: [SectionStatus; MAX_SECTIONS],
    count: u8,
}

impl Status {
    /// A status; `None` if `sections` is empty or longer than [`MAX_SECTIONS`].
    pub fn new(
        armed: bool,
        faults: Faults,
        watchdog_trips: u16,
        bad_frames: u16,
        valves: u16,
        sections: &[SectionStatus],
    ) -> Option<Status> {
        if sections.is_empty() || sections.len() > MAX_SECTIONS {
            return None;
        }
        let blank = SectionStatus {
            target_hpa: 0,
            output_hpa: 0,
            phase: Phase::Idle,
        };
        let mut all = [blank; MAX_SECTIONS];
        all[..sections.len()].copy_from_slice(sections);
        Some(Status {
            armed,
            faults,
            watchdog_trips,
            bad_frames,
            valves,
            sections: all,
            count: sections.len() as u8,
        })
    }

    /// The sections.
    pub fn sections(&self) -> &[SectionStatus] {
        &self.sections[..self.count as usize]
    }

    /// Which valve of section `i` is open: 0 none, 1 chamber 1, 2 chamber 2, 3 both
    /// (never, by the device's design).
    pub fn valve(&self, i: usize) -> u8 {
        ((self.valves >> (2 * i)) & 0b11) as u8
    }
}

/// A reply from the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reply {
    /// Answer to HELLO.
    Hello(DeviceInfo),
    /// Answer to SET_PRESSURES: the targets accepted (after the device's clamp).
    SetPressures(Pressures),
    /// Answer to VENT_ALL.
    Vented,
    /// Answer to GET_STATUS.
    Status(Status),
    /// Answer to HEARTBEAT.
    Heartbeat {
        /// In a session.
        armed: bool,
        /// Sticky faults since the last HELLO.
        faults: Faults,
    },
    /// The request was refused.
    Error {
        /// Why.
        code: ErrorCode,
        /// A code-specific detail byte.
        detail: u8,
    },
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

fn expect_len(kind: u8, p: &[u8], n: usize) -> Result<(), MessageError> {
    if p.len() == n {
        Ok(())
    } else {
        Err(MessageError::BadLength { kind, got: p.len() })
    }
}

impl Request {
    /// The frame kind.
    pub fn kind(&self) -> u8 {
        match self {
            Request::Hello { .. } => kind::HELLO,
            Request::SetPressures(_) => kind::SET_PRESSURES,
            Request::VentAll => kind::VENT_ALL,
            Request::GetStatus => kind::GET_STATUS,
            Request::Heartbeat => kind::HEARTBEAT,
        }
    }

    /// A short name for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Request::Hello { .. } => "HELLO",
            Request::SetPressures(_) => "SET_PRESSURES",
            Request::VentAll => "VENT_ALL",
            Request::GetStatus => "GET_STATUS",
            Request::Heartbeat => "HEARTBEAT",
        }
    }

    /// Writes the payload into `out` and returns its length.
    pub fn encode_payload(&self, out: &mut [u8; MAX_PAYLOAD]) -> usize {
        match self {
            Request::Hello {
                version,
                watchdog_ms,
            } => {
                out[0] = *version;
                out[1..3].copy_from_slice(&watchdog_ms.to_le_bytes());
                3
            }
            Request::SetPressures(p) => p.encode(out),
            Request::VentAll | Request::GetStatus | Request::Heartbeat => 0,
        }
    }

    /// The request as a frame with sequence number `seq`.
    pub fn to_frame(&self, seq: u8) -> Frame {
        let mut p = [0u8; MAX_PAYLOAD];
        let n = self.encode_payload(&mut p);
        // Request payloads are at most 16 bytes.
        Frame::new(self.kind(), seq, &p[..n]).unwrap_or_else(|| unreachable!())
    }

    /// Parses a request frame's kind and payload.
    pub fn decode(kind: u8, p: &[u8]) -> Result<Request, MessageError> {
        match kind {
            kind::HELLO => {
                expect_len(kind, p, 3)?;
                Ok(Request::Hello {
                    version: p[0],
                    watchdog_ms: u16_at(p, 1),
                })
            }
            kind::SET_PRESSURES => Ok(Request::SetPressures(Pressures::decode(kind, p)?)),
            kind::VENT_ALL => expect_len(kind, p, 0).map(|()| Request::VentAll),
            kind::GET_STATUS => expect_len(kind, p, 0).map(|()| Request::GetStatus),
            kind::HEARTBEAT => expect_len(kind, p, 0).map(|()| Request::Heartbeat),
            k => Err(MessageError::UnknownKind(k)),
        }
    }

    /// Parses a request frame.
    pub fn from_frame(f: &Frame) -> Result<Request, MessageError> {
        Request::decode(f.kind, f.payload())
    }
}

/// Bytes of a status payload before the per-section records.
pub const STATUS_HEADER: usize = 10;
/// Bytes of one section in a status payload.
pub const STATUS_SECTION: usize = 5;

impl Reply {
    /// The frame kind.
    pub fn kind(&self) -> u8 {
        match self {
            Reply::Hello(_) => kind::HELLO | kind::REPLY,
            Reply::SetPressures(_) => kind::SET_PRESSURES | kind::REPLY,
            Reply::Vented => kind::VENT_ALL | kind::REPLY,
            Reply::Status(_) => kind::GET_STATUS | kind::REPLY,
            Reply::Heartbeat { .. } => kind::HEARTBEAT | kind::REPLY,
            Reply::Error { .. } => kind::ERROR,
        }
    }

    /// Writes the payload into `out` and returns its length.
    pub fn encode_payload(&self, out: &mut [u8; MAX_PAYLOAD]) -> usize {
        match self {
            Reply::Hello(i) => {
                out[0] = i.protocol_version;
                out[1..4].copy_from_slice(&i.firmware);
                out[4] = i.sections;
                out[5..7].copy_from_slice(&i.max_hpa.to_le_bytes());
                out[7..9].copy_from_slice(&i.watchdog_ms.to_le_bytes());
                out[9..11].copy_from_slice(&i.faults.0.to_le_bytes());
                11
            }
            Reply::SetPressures(p) => p.encode(out),
            Reply::Vented => 0,
            Reply::Status(s) => {
                out[0] = s.armed as u8;
                out[1..3].copy_from_slice(&s.faults.0.to_le_bytes());
                out[3..5].copy_from_slice(&s.watchdog_trips.to_le_bytes());
                out[5..7].copy_from_slice(&s.bad_frames.to_le_bytes());
                out[7..9].copy_from_slice(&s.valves.to_le_bytes());
                out[9] = s.count;
                let mut at = STATUS_HEADER;
                for sec in s.sections() {
                    out[at..at + 2].copy_from_slice(&sec.target_hpa.to_le_bytes());
                    out[at + 2..at + 4].copy_from_slice(&sec.output_hpa.to_le_bytes());
                    out[at + 4] = sec.phase as u8;
                    at += STATUS_SECTION;
                }
                at
            }
            Reply::Heartbeat { armed, faults } => {
                out[0] = *armed as u8;
                out[1..3].copy_from_slice(&faults.0.to_le_bytes());
                3
            }
            Reply::Error { code, detail } => {
                out[0] = code.0;
                out[1] = *detail;
                2
            }
        }
    }

    /// The reply as a frame with sequence number `seq`.
    pub fn to_frame(&self, seq: u8) -> Frame {
        let mut p = [0u8; MAX_PAYLOAD];
        let n = self.encode_payload(&mut p);
        // Reply payloads are at most STATUS_HEADER + 8 * STATUS_SECTION = 50 bytes.
        Frame::new(self.kind(), seq, &p[..n]).unwrap_or_else(|| unreachable!())
    }

    /// Parses a reply frame's kind and payload.
    pub fn decode(kind: u8, p: &[u8]) -> Result<Reply, MessageError> {
        const HELLO_R: u8 = kind::HELLO | kind::REPLY;
        const SET_R: u8 = kind::SET_PRESSURES | kind::REPLY;
        const VENT_R: u8 = kind::VENT_ALL | kind::REPLY;
        const STATUS_R: u8 = kind::GET_STATUS | kind::REPLY;
        const HEART_R: u8 = kind::HEARTBEAT | kind::REPLY;
        let flag = |v: u8| match v {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(MessageError::BadValue { kind }),
        };
        match kind {
            HELLO_R => {
                expect_len(kind, p, 11)?;
                Ok(Reply::Hello(DeviceInfo {
                    protocol_version: p[0],
                    firmware: [p[1], p[2], p[3]],
                    sections: p[4],
                    max_hpa: u16_at(p, 5),
                    watchdog_ms: u16_at(p, 7),
                    faults: Faults(u16_at(p, 9)),
                }))
            }
            SET_R => Ok(Reply::SetPressures(Pressures::decode(kind, p)?)),
            VENT_R => expect_len(kind, p, 0).map(|()| Reply::Vented),
            STATUS_R => {
                if p.len() < STATUS_HEADER {
                    return Err(MessageError::BadLength { kind, got: p.len() });
                }
                let n = p[9] as usize;
                if n == 0 || n > MAX_SECTIONS {
                    return Err(MessageError::BadValue { kind });
                }
                expect_len(kind, p, STATUS_HEADER + STATUS_SECTION * n)?;
                let blank = SectionStatus {
                    target_hpa: 0,
                    output_hpa: 0,
                    phase: Phase::Idle,
                };
                let mut secs = [blank; MAX_SECTIONS];
                for (i, s) in secs[..n].iter_mut().enumerate() {
                    let at = STATUS_HEADER + STATUS_SECTION * i;
                    *s = SectionStatus {
                        target_hpa: u16_at(p, at) as i16,
                        output_hpa: u16_at(p, at + 2),
                        phase: Phase::from_u8(p[at + 4]).ok_or(MessageError::BadValue { kind })?,
                    };
                }
                Ok(Reply::Status(Status {
                    armed: flag(p[0])?,
                    faults: Faults(u16_at(p, 1)),
                    watchdog_trips: u16_at(p, 3),
                    bad_frames: u16_at(p, 5),
                    valves: u16_at(p, 7),
                    sections: secs,
                    count: n as u8,
                }))
            }
            HEART_R => {
                expect_len(kind, p, 3)?;
                Ok(Reply::Heartbeat {
                    armed: flag(p[0])?,
                    faults: Faults(u16_at(p, 1)),
                })
            }
            kind::ERROR => {
                expect_len(kind, p, 2)?;
                Ok(Reply::Error {
                    code: ErrorCode(p[0]),
                    detail: p[1],
                })
            }
            k => Err(MessageError::UnknownKind(k)),
        }
    }

    /// Parses a reply frame.
    pub fn from_frame(f: &Frame) -> Result<Reply, MessageError> {
        Reply::decode(f.kind, f.payload())
    }
}
