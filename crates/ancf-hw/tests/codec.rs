//! The codec: round trips for every message, and corruption that is always rejected.
//!
//! "Rejected, never mis-decoded" is checked two ways. Exhaustively, for the errors the CRC
//! is guaranteed to catch: every 1- and 2-bit error of a decoded frame, and every single
//! bit flip of the wire bytes (which COBS may turn into several byte changes, a split frame
//! or a lost delimiter). And by property tests over random frames and random corruption
//! of the wire (bit flips, replaced, lost, inserted and duplicated bytes, truncation):
//! whatever frames the receiver reports must be the original one, intact, or none.

use std::error::Error;

use ancf_hw::cobs::{self, CobsError};
use ancf_hw::crc::crc32;
use ancf_hw::frame::{self, Frame, FrameDecoder, FrameError, MAX_PAYLOAD};
use ancf_hw::message::{
    DeviceInfo, ErrorCode, Faults, MessageError, Phase, Pressures, Reply, Request, SectionStatus,
    Status, MAX_SECTIONS,
};
use proptest::prelude::*;

fn pressures() -> impl Strategy<Value = Pressures> {
    prop::collection::vec(any::<i16>(), 1..=MAX_SECTIONS).prop_map(|v| Pressures::new(&v).unwrap())
}

fn request() -> impl Strategy<Value = Request> {
    prop_oneof![
        (any::<u8>(), any::<u16>()).prop_map(|(version, watchdog_ms)| Request::Hello {
            version,
            watchdog_ms
        }),
        pressures().prop_map(Request::SetPressures),
        Just(Request::VentAll),
        Just(Request::GetStatus),
        Just(Request::Heartbeat),
    ]
}

fn phase() -> impl Strategy<Value = Phase> {
    prop_oneof![
        Just(Phase::Idle),
        Just(Phase::Opening),
        Just(Phase::Active),
        Just(Phase::Venting),
        Just(Phase::Switching),
    ]
}

fn reply() -> impl Strategy<Value = Reply> {
    let info = (
        any::<u8>(),
        any::<[u8; 3]>(),
        any::<u8>(),
        any::<u16>(),
        any::<u16>(),
        any::<u16>(),
    )
        .prop_map(
            |(protocol_version, firmware, sections, max_hpa, watchdog_ms, f)| {
                Reply::Hello(DeviceInfo {
                    protocol_version,
                    firmware,
                    sections,
                    max_hpa,
                    watchdog_ms,
                    faults: Faults(f),
                })
            },
        );
    let section =
        (any::<i16>(), any::<u16>(), phase()).prop_map(|(target_hpa, output_hpa, phase)| {
            SectionStatus {
                target_hpa,
                output_hpa,
                phase,
            }
        });
    let status = (
        any::<bool>(),
        any::<u16>(),
        any::<u16>(),
        any::<u16>(),
        any::<u16>(),
        prop::collection::vec(section, 1..=MAX_SECTIONS),
    )
        .prop_map(|(armed, f, trips, bad, valves, secs)| {
            Reply::Status(Status::new(armed, Faults(f), trips, bad, valves, &secs).unwrap())
        });
    prop_oneof![
        info,
        pressures().prop_map(Reply::SetPressures),
        Just(Reply::Vented),
        status,
        (any::<bool>(), any::<u16>()).prop_map(|(armed, f)| Reply::Heartbeat {
            armed,
            faults: Faults(f)
        }),
        (any::<u8>(), any::<u8>()).prop_map(|(c, detail)| Reply::Error {
            code: ErrorCode(c),
            detail
        }),
    ]
}

fn random_frame() -> impl Strategy<Value = Frame> {
    (
        any::<u8>(),
        any::<u8>(),
        prop::collection::vec(any::<u8>(), 0..=MAX_PAYLOAD),
    )
        .prop_map(|(k, s, p)| Frame::new(k, s, &p).unwrap())
}

/// Everything a receiver that starts clean makes of `bytes`.
fn receive(bytes: &[u8]) -> Vec<Result<Frame, frame::FrameError>> {
    let mut d = FrameDecoder::new();
    d.push(0);
    let mut out: Vec<_> = bytes.iter().filter_map(|&b| d.push(b)).collect();
    // A trailing delimiter flushes a frame whose own delimiter was corrupted away.
    out.extend(d.push(0));
    out
}

/// The frame `wire` occurs intact in `bytes`: its body at the start or right after a
/// delimiter, and followed by a delimiter or the end (where [`receive`] flushes). That is
/// the one case in which a receiver may, and must, report it.
fn contains_intact(bytes: &[u8], wire: &[u8]) -> bool {
    let body = &wire[..wire.len() - 1];
    (0..bytes.len()).any(|i| {
        (i == 0 || bytes[i - 1] == 0)
            && bytes[i..].starts_with(body)
            && bytes.get(i + body.len()).is_none_or(|&b| b == 0)
    })
}

#[derive(Clone, Debug)]
enum Damage {
    FlipBit(usize, u8),
    Replace(usize, u8),
    Delete(usize),
    Insert(usize, u8),
    Duplicate(usize),
    Truncate(usize),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Damage::FlipBit(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Damage::Replace(i, v)),
        any::<usize>().prop_map(Damage::Delete),
        (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Damage::Insert(i, v)),
        any::<usize>().prop_map(Damage::Duplicate),
        any::<usize>().prop_map(Damage::Truncate),
    ]
}

fn apply(bytes: &mut Vec<u8>, d: &Damage) {
    if bytes.is_empty() {
        return;
    }
    let at = |i: usize, n: usize| i % n;
    match *d {
        Damage::FlipBit(i, b) => {
            let i = at(i, bytes.len());
            bytes[i] ^= 1 << b
        }
        Damage::Replace(i, v) => {
            let i = at(i, bytes.len());
            bytes[i] = v
        }
        Damage::Delete(i) => {
            let i = at(i, bytes.len());
            bytes.remove(i);
        }
        Damage::Insert(i, v) => {
            let i = at(i, bytes.len() + 1);
            bytes.insert(i, v)
        }
        Damage::Duplicate(i) => {
            let i = at(i, bytes.len());
            let v = bytes[i];
            bytes.insert(i, v)
        }
        Damage::Truncate(i) => {
            let i = at(i, bytes.len());
            bytes.truncate(i)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn every_request_round_trips(req in request(), seq in any::<u8>()) {
        let wire = req.to_frame(seq).to_wire();
        let got = receive(wire.as_bytes());
        prop_assert_eq!(got.len(), 1);
        let f = got[0].unwrap();
        prop_assert_eq!(f.seq, seq);
        prop_assert_eq!(Request::from_frame(&f).unwrap(), req);
    }

    #[test]
    fn every_reply_round_trips(rep in reply(), seq in any::<u8>()) {
        let wire = rep.to_frame(seq).to_wire();
        let got = receive(wire.as_bytes());
        prop_assert_eq!(got.len(), 1);
        let f = got[0].unwrap();
        prop_assert_eq!(f.seq, seq);
        prop_assert_eq!(Reply::from_frame(&f).unwrap(), rep);
    }

    #[test]
    fn random_frames_round_trip(f in random_frame()) {
        let wire = f.to_wire();
        let b = wire.as_bytes();
        prop_assert!(b.len() <= frame::MAX_WIRE);
        prop_assert_eq!(b[b.len() - 1], 0);
        prop_assert!(b[..b.len() - 1].iter().all(|&x| x != 0), "a zero inside a frame");
        prop_assert_eq!(receive(b), vec![Ok(f)]);
    }

    /// Random corruption of random frames: nothing but the original, intact, ever comes out.
    #[test]
    fn corrupted_frames_are_rejected(f in random_frame(), damages in prop::collection::vec(damage(), 1..6)) {
        let wire = f.to_wire();
        let original = wire.as_bytes();
        let mut bytes = original.to_vec();
        for d in &damages {
            apply(&mut bytes, d);
        }
        prop_assume!(bytes != original);
        for got in receive(&bytes).into_iter().flatten() {
            prop_assert_eq!(got, f, "mis-decoded a corrupted frame");
            prop_assert!(contains_intact(&bytes, original), "accepted a damaged frame");
        }
    }

    /// A stream of frames with corruption here and there: every frame that comes out is one
    /// that was sent, and the receiver is back in step after each damaged frame.
    #[test]
    fn streams_resynchronise(
        frames in prop::collection::vec(random_frame(), 1..12),
        hits in prop::collection::vec((any::<usize>(), damage()), 0..4),
    ) {
        let mut wires: Vec<Vec<u8>> = frames.iter().map(|f| f.to_wire().as_bytes().to_vec()).collect();
        let mut damaged = vec![false; wires.len()];
        for (i, d) in &hits {
            let i = i % wires.len();
            let before = wires[i].clone();
            apply(&mut wires[i], d);
            damaged[i] |= wires[i] != before;
        }
        let stream: Vec<u8> = wires.iter().flat_map(|w| std::iter::once(0).chain(w.iter().copied())).collect();
        let got: Vec<Frame> = receive(&stream).into_iter().filter_map(Result::ok).collect();
        for g in &got {
            prop_assert!(frames.contains(g), "a frame nobody sent: {:?}", g);
        }
        // Undamaged frames whose neighbours kept their delimiters all arrive.
        for (i, f) in frames.iter().enumerate() {
            let prev_ok = i == 0 || wires[i - 1].last() == Some(&0);
            if !damaged[i] && prev_ok {
                prop_assert!(got.contains(f), "lost an intact frame {i}");
            }
        }
    }
}

fn sample_frames() -> Vec<Frame> {
    let mut v = vec![
        Request::Hello {
            version: 1,
            watchdog_ms: 0,
        }
        .to_frame(1),
        Request::SetPressures(Pressures::new(&[1000, -500]).unwrap()).to_frame(2),
        Request::SetPressures(Pressures::new(&[0, 0]).unwrap()).to_frame(0),
        Request::Heartbeat.to_frame(255),
        Reply::SetPressures(Pressures::new(&[2000, -2000]).unwrap()).to_frame(9),
    ];
    let secs = [SectionStatus {
        target_hpa: -800,
        output_hpa: 0,
        phase: Phase::Venting,
    }; 8];
    v.push(Reply::Status(Status::new(true, Faults(3), 1, 2, 0b1001, &secs).unwrap()).to_frame(4));
    v
}

/// Every single bit flip anywhere on the wire (code bytes, data, CRC, delimiter) is caught.
#[test]
fn every_single_wire_bit_flip_is_rejected() {
    let mut cases = 0;
    for f in sample_frames() {
        let wire = f.to_wire();
        let original = wire.as_bytes();
        for i in 0..original.len() {
            for bit in 0..8 {
                let mut b = original.to_vec();
                b[i] ^= 1 << bit;
                for r in receive(&b) {
                    assert!(
                        r.is_err(),
                        "{f:?}: flip of byte {i} bit {bit} accepted as {r:?}"
                    );
                }
                cases += 1;
            }
        }
    }
    assert!(cases > 500);
}

/// Every single lost byte, inserted byte and pair of wire bit flips (two frames, all pairs).
#[test]
fn every_lost_inserted_byte_and_wire_bit_pair_is_rejected() {
    for f in sample_frames() {
        let w = f.to_wire();
        let original = w.as_bytes();
        for i in 0..original.len() {
            let mut lost = original.to_vec();
            lost.remove(i);
            // Losing the delimiter only delays the frame to the next delimiter.
            for g in receive(&lost).into_iter().flatten() {
                assert!(g == f && i == original.len() - 1, "{f:?}: byte {i} lost");
            }
            for v in [0x00u8, 0x01, 0x55, 0xFF] {
                let mut ins = original.to_vec();
                ins.insert(i, v);
                // An inserted delimiter right before the frame leaves it intact.
                for g in receive(&ins).into_iter().flatten() {
                    assert!(
                        g == f && contains_intact(&ins, original),
                        "{f:?}: insert at {i}"
                    );
                }
            }
        }
    }
    for f in &sample_frames()[..2] {
        let w = f.to_wire();
        let original = w.as_bytes();
        let bits = original.len() * 8;
        for a in 0..bits {
            for b in a + 1..bits {
                let mut x = original.to_vec();
                x[a / 8] ^= 1 << (a % 8);
                x[b / 8] ^= 1 << (b % 8);
                assert!(
                    receive(&x).iter().all(|r| r.is_err()),
                    "{f:?}: bits {a}, {b}"
                );
            }
        }
    }
}

/// The CRC's guarantee on the decoded frame: all 1-, 2- and 3-bit errors are detected
/// (CRC-32 has a Hamming distance of at least 4 at these lengths); the 3-bit case is sampled.
#[test]
fn crc_detects_all_small_bit_errors_of_decoded_frames() {
    for f in sample_frames() {
        let mut raw = vec![f.kind, f.seq];
        raw.extend_from_slice(f.payload());
        let c = crc32(&raw);
        raw.extend_from_slice(&c.to_le_bytes());
        let n = raw.len() * 8;
        let check = |flips: &[usize]| {
            let mut x = raw.clone();
            for &k in flips {
                x[k / 8] ^= 1 << (k % 8);
            }
            let body = x.len() - 4;
            let got = u32::from_le_bytes(x[body..].try_into().unwrap());
            assert_ne!(crc32(&x[..body]), got, "{f:?}: undetected flips {flips:?}");
        };
        for a in 0..n {
            check(&[a]);
            for b in a + 1..n {
                check(&[a, b]);
            }
        }
        let mut s = 0x1234_5678_9abc_def0u64;
        for _ in 0..20_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let (a, b, c) = (
                (s % n as u64) as usize,
                ((s >> 20) % n as u64) as usize,
                ((s >> 40) % n as u64) as usize,
            );
            if a != b && b != c && a != c {
                check(&[a, b, c]);
            }
        }
    }
}

#[test]
fn strict_lengths() {
    // A payload one byte short or long is refused, for every kind.
    for req in [
        Request::Hello {
            version: 1,
            watchdog_ms: 0,
        },
        Request::VentAll,
        Request::GetStatus,
        Request::Heartbeat,
    ] {
        let f = req.to_frame(1);
        let mut long = f.payload().to_vec();
        long.push(0);
        assert!(Request::decode(f.kind, &long).is_err(), "{req:?} + 1");
        if !f.payload().is_empty() {
            assert!(
                Request::decode(f.kind, &f.payload()[1..]).is_err(),
                "{req:?} - 1"
            );
        }
    }
    assert!(Request::decode(0x02, &[]).is_err());
    assert!(Request::decode(0x02, &[1, 2, 3]).is_err());
    assert!(Request::decode(0x02, &[0; 18]).is_err());
    assert!(
        Reply::decode(0x84, &[0; 10]).is_err(),
        "status with 0 sections"
    );
    let secs = [SectionStatus {
        target_hpa: 0,
        output_hpa: 0,
        phase: Phase::Idle,
    }; 2];
    let mut p = [0u8; MAX_PAYLOAD];
    let n =
        Reply::Status(Status::new(true, Faults(0), 0, 0, 0, &secs).unwrap()).encode_payload(&mut p);
    assert!(Reply::decode(0x84, &p[..n]).is_ok());
    assert!(Reply::decode(0x84, &p[..n - 1]).is_err());
    p[n - 1] = 9; // phase out of range
    assert!(Reply::decode(0x84, &p[..n]).is_err());
    p[0] = 2; // armed must be 0 or 1
    assert!(Reply::decode(0x84, &p[..n]).is_err());
}

#[test]
fn codec_errors_are_errors_with_messages() {
    // Each no_std error is a core::error::Error with a one-line message; a frame's COBS
    // error is its source.
    let cobs_errors = [
        CobsError::BufferTooSmall,
        CobsError::ZeroInFrame,
        CobsError::Truncated,
    ];
    for e in cobs_errors {
        let framed = FrameError::Cobs(e);
        let source = framed.source().expect("a COBS error is the source");
        assert_eq!(source.to_string(), e.to_string());
        assert!(!e.to_string().is_empty() && !e.to_string().contains('\n'));
    }
    assert_eq!(
        cobs::decode(&[0x03, 0x11], &mut [0u8; 4])
            .unwrap_err()
            .to_string(),
        "a COBS code byte points past the end of the frame"
    );
    assert!(FrameError::Crc.source().is_none());
    let errors: [&dyn Error; 4] = [
        &FrameError::TooLong,
        &MessageError::UnknownKind(0x42),
        &ErrorCode::BAD_LENGTH,
        &ErrorCode(9),
    ];
    let messages: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    assert_eq!(
        messages,
        [
            "frame too long",
            "unknown message kind 0x42",
            "bad payload length (code 3)",
            "unknown error code (code 9)"
        ]
    );
}
