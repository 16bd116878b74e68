//! Frames: `kind, seq, payload, CRC-32`, COBS-encoded, ended by `0x00`.
//!
//! ```text
//! decoded frame:  kind(1) seq(1) payload(0..=64) crc32_le(4)     CRC over kind, seq, payload
//! on the wire:    COBS(decoded frame) 0x00
//! ```
//!
//! [`FrameDecoder`] takes the byte stream one byte at a time, as the firmware does, with a
//! fixed buffer: no heap, no length field to trust. Everything that is not a whole, correctly
//! checksummed frame is reported as an error and dropped; the next `0x00` starts afresh.

use crate::cobs::{self, CobsError};
use crate::crc;

/// Most payload bytes in one frame (a status reply for 8 sections needs 50).
pub const MAX_PAYLOAD: usize = 64;
/// Bytes of a decoded frame besides the payload: kind, seq and the CRC.
pub const OVERHEAD: usize = 2 + 4;
/// Most bytes of a decoded frame.
pub const MAX_FRAME: usize = MAX_PAYLOAD + OVERHEAD;
/// Most bytes of an encoded frame without its delimiter.
pub const MAX_ENCODED: usize = cobs::max_encoded_len(MAX_FRAME);
/// Most bytes one frame occupies on the wire, delimiter included.
pub const MAX_WIRE: usize = MAX_ENCODED + 1;
/// The frame delimiter.
pub const DELIMITER: u8 = 0x00;

/// Why a frame was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FrameError {
    /// The COBS layer is malformed (bytes lost or changed on the wire).
    Cobs(CobsError),
    /// Fewer bytes than a frame's header and CRC.
    TooShort,
    /// More bytes than the largest frame: the decoder skipped to the next delimiter.
    TooLong,
    /// The CRC does not match: the frame was corrupted.
    Crc,
    /// (Encoding) the payload exceeds [`MAX_PAYLOAD`] or the output buffer is too small.
    NoRoom,
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FrameError::Cobs(_) => write!(f, "malformed COBS framing"),
            FrameError::TooShort => write!(f, "frame too short"),
            FrameError::TooLong => write!(f, "frame too long"),
            FrameError::Crc => write!(f, "CRC mismatch"),
            FrameError::NoRoom => write!(f, "frame does not fit"),
        }
    }
}

impl core::error::Error for FrameError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            FrameError::Cobs(e) => Some(e),
            _ => None,
        }
    }
}

/// One checksum-verified frame: its kind, sequence number and payload.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Message kind (see [`crate::message::kind`]).
    pub kind: u8,
    /// Sequence number: chosen by the host, echoed by the device's reply.
    pub seq: u8,
    payload: [u8; MAX_PAYLOAD],
    len: u8,
}

impl core::fmt::Debug for Frame {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "Frame {{ kind: {:#04x}, seq: {}, payload: {:02x?} }}",
            self.kind,
            self.seq,
            self.payload()
        )
    }
}

impl Frame {
    /// A frame; `None` if the payload is longer than [`MAX_PAYLOAD`].
    pub fn new(kind: u8, seq: u8, payload: &[u8]) -> Option<Frame> {
        if payload.len() > MAX_PAYLOAD {
            return None;
        }
        let mut p = [0u8; MAX_PAYLOAD];
        p[..payload.len()].copy_from_slice(payload);
        Some(Frame {
            kind,
            seq,
            payload: p,
            len: payload.len() as u8,
        })
    }

    /// The payload bytes.
    pub fn payload(&self) -> &[u8] {
        &self.payload[..self.len as usize]
    }

    /// Encodes the frame for the wire (COBS and the trailing delimiter) into `out`;
    /// returns the number of bytes written.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, FrameError> {
        encode(self.kind, self.seq, self.payload(), out)
    }

    /// The encoded frame in a fixed buffer.
    pub fn to_wire(&self) -> WireFrame {
        let mut w = WireFrame {
            buf: [0; MAX_WIRE],
            len: 0,
        };
        // Cannot fail: the payload fits by construction and the buffer is MAX_WIRE long.
        w.len = self.encode(&mut w.buf).unwrap_or(0) as u8;
        w
    }
}

/// An encoded frame, delimiter included, in a fixed buffer (no heap).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct WireFrame {
    buf: [u8; MAX_WIRE],
    len: u8,
}

impl WireFrame {
    /// The bytes to send.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len as usize]
    }
}

impl core::fmt::Debug for WireFrame {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "WireFrame({:02x?})", self.as_bytes())
    }
}

/// Encodes a frame for the wire into `out`: COBS of `kind, seq, payload, crc32_le`, then
/// the `0x00` delimiter. Returns the number of bytes written.
pub fn encode(kind: u8, seq: u8, payload: &[u8], out: &mut [u8]) -> Result<usize, FrameError> {
    if payload.len() > MAX_PAYLOAD {
        return Err(FrameError::NoRoom);
    }
    let mut raw = [0u8; MAX_FRAME];
    raw[0] = kind;
    raw[1] = seq;
    raw[2..2 + payload.len()].copy_from_slice(payload);
    let n = 2 + payload.len();
    let c = crc::crc32(&raw[..n]);
    raw[n..n + 4].copy_from_slice(&c.to_le_bytes());
    let m = cobs::encode(&raw[..n + 4], out).map_err(|_| FrameError::NoRoom)?;
    if m >= out.len() {
        return Err(FrameError::NoRoom);
    }
    out[m] = DELIMITER;
    Ok(m + 1)
}

/// Decodes one encoded frame given without its delimiter, checking the CRC.
pub fn decode(encoded: &[u8]) -> Result<Frame, FrameError> {
    if encoded.len() > MAX_ENCODED {
        return Err(FrameError::TooLong);
    }
    let mut raw = [0u8; MAX_FRAME];
    let n = cobs::decode(encoded, &mut raw).map_err(|e| match e {
        CobsError::BufferTooSmall => FrameError::TooLong,
        e => FrameError::Cobs(e),
    })?;
    if n < OVERHEAD {
        return Err(FrameError::TooShort);
    }
    let body = n - 4;
    let want = u32::from_le_bytes([raw[body], raw[body + 1], raw[body + 2], raw[body + 3]]);
    if crc::crc32(&raw[..body]) != want {
        return Err(FrameError::Crc);
    }
    // body - 2 <= MAX_PAYLOAD because n <= MAX_FRAME.
    Frame::new(raw[0], raw[1], &raw[2..body]).ok_or(FrameError::TooLong)
}

/// Reassembles frames from a byte stream, one byte at a time, in a fixed buffer.
///
/// Bytes accumulate until a `0x00`; then the frame is decoded and checked. A frame that
/// outgrows the buffer is dropped whole (its tail is skipped up to the next delimiter), so a
/// missing delimiter costs one frame, never the stream. Empty frames (two delimiters in a
/// row, as a sender may use to flush the line) are ignored silently.
#[derive(Clone)]
pub struct FrameDecoder {
    buf: [u8; MAX_ENCODED],
    len: usize,
    overflow: bool,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        FrameDecoder {
            buf: [0; MAX_ENCODED],
            len: 0,
            overflow: false,
        }
    }

    /// Forgets any partial frame.
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Feeds one byte; at a delimiter returns the frame that ended (or why it was refused).
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, FrameError>> {
        if byte != DELIMITER {
            if self.len < self.buf.len() {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let result = if self.overflow {
            Some(Err(FrameError::TooLong))
        } else if self.len == 0 {
            None
        } else {
            Some(decode(&self.buf[..self.len]))
        };
        self.reset();
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_resync() {
        let mut wire = [0u8; MAX_WIRE];
        let n = encode(0x02, 7, &[0xD0, 0x07, 0x00, 0x00], &mut wire).unwrap();
        assert_eq!(wire[n - 1], 0);
        assert!(wire[..n - 1].iter().all(|&b| b != 0));
        let mut d = FrameDecoder::new();
        // Garbage, a stray delimiter, garbage again, then the frame after the leading
        // delimiter that senders put before every frame for exactly this case.
        let mut got = None;
        let mut errors = 0;
        for &b in [0x55, 0xAA, 0x00, 0x13, 0x00].iter().chain(&wire[..n]) {
            match d.push(b) {
                Some(Ok(f)) => got = Some(f),
                Some(Err(_)) => errors += 1,
                None => {}
            }
        }
        let f = got.expect("frame after garbage");
        assert_eq!(
            (f.kind, f.seq, f.payload()),
            (0x02, 7, &[0xD0, 0x07, 0, 0][..])
        );
        assert_eq!(errors, 2, "each run of garbage is one bad frame");
    }

    #[test]
    fn overflow_drops_one_frame_only() {
        let mut d = FrameDecoder::new();
        for _ in 0..500 {
            assert!(d.push(0x42).is_none());
        }
        assert_eq!(d.push(0), Some(Err(FrameError::TooLong)));
        let f = Frame::new(0x05, 1, &[]).unwrap().to_wire();
        let mut out = None;
        for &b in f.as_bytes() {
            if let Some(r) = d.push(b) {
                out = Some(r);
            }
        }
        assert_eq!(out, Some(Ok(Frame::new(0x05, 1, &[]).unwrap())));
    }

    #[test]
    fn payload_limits() {
        assert!(Frame::new(1, 1, &[0; MAX_PAYLOAD]).is_some());
        assert!(Frame::new(1, 1, &[0; MAX_PAYLOAD + 1]).is_none());
        let w = Frame::new(1, 1, &[0xFF; MAX_PAYLOAD]).unwrap().to_wire();
        assert!(w.as_bytes().len() <= MAX_WIRE);
        assert_eq!(decode(&[0x01]), Err(FrameError::TooShort));
    }
}
