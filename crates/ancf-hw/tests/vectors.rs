//! The shared test vectors of docs/protocol-vectors.txt against the Rust codec and device
//! model. The firmware's C++ code is checked against the same file by
//! scripts/test-firmware.sh, and the file itself is written by an independent Python
//! implementation (crates/ancf-hw/tools/make_vectors.py), so all three agree byte for byte.

use ancf_hw::device::{Device, DeviceConfig, ResetCause};
use ancf_hw::frame::{self, FrameDecoder};
use ancf_hw::message::{kind, Reply, Request};
use ancf_hw::{cobs, crc};

const VECTORS: &str = include_str!("../../../docs/protocol-vectors.txt");

fn hex(s: &str) -> Vec<u8> {
    if s == "-" {
        return Vec::new();
    }
    assert!(s.len() % 2 == 0, "odd hex {s}");
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap_or_else(|_| panic!("hex {s}")))
        .collect()
}

fn records() -> impl Iterator<Item = (usize, Vec<&'static str>)> {
    VECTORS
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split_whitespace().collect::<Vec<_>>()))
        .filter(|(_, w)| !w.is_empty() && !w[0].starts_with('#'))
}

#[test]
fn crc_vectors() {
    let mut n = 0;
    for (line, w) in records().filter(|(_, w)| w[0] == "crc") {
        let want = u32::from_str_radix(w[2], 16).unwrap();
        assert_eq!(crc::crc32(&hex(w[1])), want, "line {line}");
        n += 1;
    }
    assert!(n >= 5);
}

#[test]
fn cobs_vectors() {
    let mut n = 0;
    for (line, w) in records().filter(|(_, w)| w[0] == "cobs") {
        let (raw, enc) = (hex(w[1]), hex(w[2]));
        let mut out = [0u8; 600];
        let m = cobs::encode(&raw, &mut out).unwrap();
        assert_eq!(&out[..m], &enc[..], "encode, line {line}");
        let m = cobs::decode(&enc, &mut out).unwrap();
        assert_eq!(&out[..m], &raw[..], "decode, line {line}");
        n += 1;
    }
    assert!(n >= 10);
}

#[test]
fn frame_vectors() {
    let mut n = 0;
    for (line, w) in records().filter(|(_, w)| w[0] == "frame") {
        let (name, k, seq) = (
            w[1],
            u8::from_str_radix(w[2], 16).unwrap(),
            w[3].parse::<u8>().unwrap(),
        );
        let (payload, wire) = (hex(w[4]), hex(w[5]));
        let mut out = [0u8; frame::MAX_WIRE];
        let m = frame::encode(k, seq, &payload, &mut out).unwrap();
        assert_eq!(&out[..m], &wire[..], "{name}: encode, line {line}");
        // Streaming decode, as a receiver does.
        let mut d = FrameDecoder::new();
        let got: Vec<_> = wire.iter().filter_map(|&b| d.push(b)).collect();
        assert_eq!(got.len(), 1, "{name}: line {line}");
        let f = got[0].unwrap();
        assert_eq!(
            (f.kind, f.seq, f.payload()),
            (k, seq, &payload[..]),
            "{name}"
        );
        // The typed message re-encodes to the same frame.
        let again = if k & kind::REPLY != 0 {
            Reply::from_frame(&f).unwrap().to_frame(seq)
        } else {
            Request::from_frame(&f).unwrap().to_frame(seq)
        };
        assert_eq!(
            again.to_wire().as_bytes(),
            &wire[..],
            "{name}: typed round trip"
        );
        n += 1;
    }
    assert!(n >= 17);
}

#[test]
fn bad_vectors_are_rejected() {
    let mut n = 0;
    for (line, w) in records().filter(|(_, w)| w[0] == "bad") {
        let mut d = FrameDecoder::new();
        d.push(0);
        let results: Vec<_> = hex(w[2]).iter().filter_map(|&b| d.push(b)).collect();
        assert!(!results.is_empty(), "{}: no verdict, line {line}", w[1]);
        assert!(
            results.iter().all(|r| r.is_err()),
            "{}: accepted, line {line}",
            w[1]
        );
        n += 1;
    }
    assert!(n >= 8);
}

/// Runs the session vectors through the device model, with the semantics stated in the file:
/// `send T`: tick every millisecond before T, feed the bytes at T, tick at T; `expect T`:
/// tick every millisecond up to T. (The device itself steps once per millisecond.)
#[test]
fn session_vectors() {
    let mut sessions = 0;
    let mut device: Option<(&str, Device)> = None;
    let mut last = 0u32;
    for (line, w) in records() {
        match w[0] {
            "session" => {
                let mut d = Device::new(DeviceConfig::default(), 0, ResetCause::PowerOn);
                d.tick(0);
                device = Some((w[1], d));
                last = 0;
            }
            "send" => {
                let (name, d) = device.as_mut().expect("send outside a session");
                let t: u32 = w[1].parse().unwrap();
                for s in last + 1..t {
                    d.tick(s);
                }
                let mut reply = Vec::new();
                for &b in &hex(w[2]) {
                    if let Some(r) = d.on_byte(b, t) {
                        reply.extend_from_slice(r.as_bytes());
                    }
                }
                d.tick(t);
                last = last.max(t);
                assert_eq!(
                    reply,
                    hex(w[3]),
                    "session {name}, line {line}: reply {reply:02x?}"
                );
            }
            "expect" => {
                let (name, d) = device.as_mut().expect("expect outside a session");
                let t: u32 = w[1].parse().unwrap();
                for s in last + 1..=t {
                    d.tick(s);
                }
                last = last.max(t);
                let want = (
                    w[2].parse::<u16>().unwrap(),
                    w[3].parse::<u16>().unwrap(),
                    u16::from_str_radix(w[4], 16).unwrap(),
                    w[5] == "1",
                );
                let got = (d.output_hpa(0), d.output_hpa(1), d.valves(), d.armed());
                assert_eq!(got, want, "session {name}, line {line} (t = {t} ms)");
            }
            "end" => {
                device = None;
                sessions += 1;
            }
            _ => {}
        }
    }
    assert!(sessions >= 9, "only {sessions} sessions");
}

/// The examples printed in docs/protocol.md are vectors of the file (the doc cannot drift).
#[test]
fn protocol_md_examples_are_vectors() {
    let doc = include_str!("../../../docs/protocol.md");
    let wires: Vec<String> = records()
        .filter(|(_, w)| w[0] == "frame")
        .map(|(_, w)| w[5].to_string())
        .collect();
    let mut checked = 0;
    for line in doc.lines() {
        // Trailing runs of at least 8 two-digit hex tokens ending in the delimiter.
        let toks: Vec<&str> = line.split_whitespace().collect();
        let tail: Vec<&str> = toks
            .iter()
            .rev()
            .take_while(|t| t.len() == 2 && t.chars().all(|c| c.is_ascii_hexdigit()))
            .copied()
            .collect();
        if tail.len() >= 8 && tail[0] == "00" {
            let hex: String = tail.iter().rev().copied().collect();
            assert!(
                wires.contains(&hex),
                "docs/protocol.md: {line:?} is not a vector"
            );
            checked += 1;
        }
    }
    assert!(checked >= 9, "only {checked} examples found");
}
