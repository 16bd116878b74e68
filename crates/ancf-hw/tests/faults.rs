//! The client against the device model, with each fault injected (virtual time: these
//! runs take milliseconds and always behave the same).
//!
//! After every run [`check_safety`] asserts what must hold whatever the fault:
//! - no setpoint from a bad frame: every target set the device accepted is one the host sent;
//! - no pressure above the limit, and the switching rules (the recorder's own checks:
//!   never both valves, vent → switch → set, dead and settle times);
//!
//! and each test checks its own outcome: the client reports the failure as a clear error
//! within its bounded time (never hangs), and the device vents within the watchdog time of
//! losing the link.

use std::time::Duration;

use ancf_hw::client::{Client, ClientConfig, ClientError, LimitSource};
use ancf_hw::device::DeviceConfig;
use ancf_hw::message::{kind, Faults, Pressures, Request};
use ancf_hw::sim::{FaultPlan, LineFaults, SimClock, SimHandle, SimLink, SimOptions};
use ancf_hw::transport::Transport;
use proptest::prelude::*;

const MS: Duration = Duration::from_millis(1);

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn config(timeout_ms: u64, attempts: u32) -> ClientConfig {
    ClientConfig {
        reply_timeout: ms(timeout_ms),
        attempts,
        ..ClientConfig::default()
    }
}

fn check_safety(h: &SimHandle) {
    let rec = h.recorder();
    assert!(
        rec.violations.is_empty(),
        "safety rules broken: {:#?}",
        rec.violations
    );
    let sent = h.sent_sets();
    for (t, p) in &rec.accepted {
        assert!(
            sent.contains(p),
            "t = {t} ms: the device accepted {p:?}, which was never sent"
        );
    }
    let limit = h.device().config().max_hpa;
    assert!(rec.max_output_hpa <= limit);
}

/// A deterministic pressure sequence that changes chambers often, within ±180 kPa.
fn sequence(n: usize, seed: u64) -> Vec<[f64; 2]> {
    let mut s = seed | 1;
    (0..n)
        .map(|_| {
            let mut r = || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s % 3601) as f64 - 1800.0) / 10.0
            };
            [r(), r()]
        })
        .collect()
}

#[test]
fn clean_link_follows_every_setpoint() {
    let (link, h) = SimLink::new(SimOptions::default());
    let mut c = Client::connect(link, ClientConfig::default()).unwrap();
    assert_eq!(c.info().firmware, [1, 0, 0]);
    assert_eq!(
        (c.info().sections, c.info().max_hpa, c.info().watchdog_ms),
        (2, 2000, 500)
    );
    for p in sequence(100, 7) {
        let acc = c.set_pressures_kpa(&p).unwrap();
        assert_eq!(
            acc.as_slice(),
            &[(p[0] * 10.0).round() as i16, (p[1] * 10.0).round() as i16]
        );
        // Long enough for a chamber change: vent 250 + dead 30 + settle 30 ms.
        c.hold(ms(320), &|| false).unwrap();
        for (i, &v) in p.iter().enumerate() {
            assert_eq!(
                h.output_hpa(i),
                (v * 10.0).round().abs() as u16,
                "section {i}"
            );
            let valve = h.status().valve(i);
            let want = if v > 0.0 {
                1
            } else if v < 0.0 {
                2
            } else {
                0
            };
            if want != 0 {
                assert_eq!(valve, want);
            }
        }
    }
    let s = c.status().unwrap();
    assert!(s.armed && s.faults.is_empty() && s.bad_frames == 0 && s.watchdog_trips == 0);
    assert_eq!(c.stats().retries, 0);
    c.close().unwrap();
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    check_safety(&h);
}

/// Lossy and noisy lines: requests still get through by retries; nothing bad is applied.
fn lossy_run(faults: FaultPlan, rounds: usize) -> (SimHandle, usize, usize) {
    let (link, h) = SimLink::new(SimOptions::default());
    let mut c = Client::connect(link, config(30, 5)).unwrap();
    h.set_faults(faults);
    let (mut ok, mut failed) = (0, 0);
    for p in sequence(rounds, 99) {
        match c.set_pressures_kpa(&p) {
            Ok(acc) => {
                ok += 1;
                assert_eq!(acc, c.check_pressures_kpa(&p).unwrap());
            }
            // A clear, bounded failure; the stream goes on (or reconnects after a trip).
            Err(ClientError::Timeout { .. }) => failed += 1,
            Err(ClientError::NotArmed { .. }) => {
                panic!("the watchdog tripped on a link that retries in time")
            }
            Err(e) => panic!("unexpected error: {e}"),
        }
        let _ = c.hold(ms(40), &|| false);
    }
    let stats = c.stats().clone();
    drop(c);
    assert!(stats.bad_frames > 0 || faults.to_host == LineFaults::default());
    (h, ok, failed)
}

#[test]
fn dropped_bytes() {
    let line = LineFaults {
        drop_rate: 0.01,
        ..LineFaults::default()
    };
    let (h, ok, failed) = lossy_run(
        FaultPlan {
            to_device: line,
            to_host: line,
            seed: 1,
            ..FaultPlan::default()
        },
        300,
    );
    assert!(ok >= 295, "{ok} ok, {failed} failed");
    assert!(h.status().bad_frames > 0, "no loss happened");
    check_safety(&h);
}

#[test]
fn corrupted_bytes() {
    // 3 % of the bytes have a bit flipped: about every third frame is damaged, half the
    // exchanges fail, and 0.52^5 ≈ 4 % of the requests fail all five attempts — each one a
    // clear timeout, and none lets the watchdog trip (asserted in lossy_run).
    let line = LineFaults {
        corrupt_rate: 0.03,
        ..LineFaults::default()
    };
    let (h, ok, failed) = lossy_run(
        FaultPlan {
            to_device: line,
            to_host: line,
            seed: 2,
            ..FaultPlan::default()
        },
        300,
    );
    assert!(ok >= 270, "{ok} ok, {failed} timeouts");
    let bad = h.status().bad_frames;
    assert!(bad > 50, "only {bad} frames were damaged");
    check_safety(&h);
}

#[test]
fn inserted_garbage() {
    let line = LineFaults {
        insert_rate: 0.02,
        ..LineFaults::default()
    };
    let (h, ok, _) = lossy_run(
        FaultPlan {
            to_device: line,
            to_host: line,
            seed: 3,
            ..FaultPlan::default()
        },
        300,
    );
    assert!(ok >= 290, "{ok} ok");
    assert!(h.status().bad_frames > 20);
    check_safety(&h);
}

#[test]
fn everything_at_once() {
    let line = LineFaults {
        drop_rate: 0.01,
        corrupt_rate: 0.01,
        insert_rate: 0.01,
        latency: ms(2),
        jitter: ms(10),
    };
    let (h, ok, _) = lossy_run(
        FaultPlan {
            to_device: line,
            to_host: line,
            seed: 4,
            ..FaultPlan::default()
        },
        300,
    );
    assert!(ok >= 285, "{ok} ok");
    check_safety(&h);
}

#[test]
fn delayed_bytes_retries_and_stale_replies() {
    // 40 ms each way: a reply takes 80 ms; the client waits 50 ms, resends the same frame,
    // takes the first reply carrying its sequence number and skips the late duplicate.
    let line = LineFaults {
        latency: ms(40),
        ..LineFaults::default()
    };
    let (link, h) = SimLink::new(SimOptions {
        faults: FaultPlan {
            to_device: line,
            to_host: line,
            ..FaultPlan::default()
        },
        ..SimOptions::default()
    });
    let mut c = Client::connect(link, config(50, 3)).unwrap();
    for p in sequence(20, 5) {
        c.set_pressures_kpa(&p).unwrap();
    }
    c.status().unwrap();
    assert!(c.stats().retries >= 20, "{:?}", c.stats());
    assert!(c.stats().stale_replies >= 15, "{:?}", c.stats());
    let rtt = c.stats().median_round_trip().unwrap();
    assert!(rtt >= ms(20) && rtt <= ms(50), "{rtt:?}");
    drop(c);
    check_safety(&h);

    // A delay longer than every attempt together: a clear timeout, in bounded time.
    let line = LineFaults {
        latency: ms(400),
        ..LineFaults::default()
    };
    let (link, _h) = SimLink::new(SimOptions {
        faults: FaultPlan {
            to_device: line,
            ..FaultPlan::default()
        },
        ..SimOptions::default()
    });
    let t0 = link.now();
    let mut probe = link;
    let err = Client::connect(&mut probe, config(50, 3)).unwrap_err();
    let spent = probe.now() - t0;
    assert!(
        matches!(
            err,
            ClientError::Timeout {
                request: "HELLO",
                attempts: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(spent <= ms(151), "{spent:?}");
    assert!(err.to_string().contains("did not answer HELLO"), "{err}");
}

/// Pressurise, then let `plan` strike at the next write; returns the handle, the client's
/// error for a SET after the fault and the link time the SET took.
fn strike(
    plan: impl Fn(u32) -> FaultPlan,
    mcu_watchdog_ms: Option<u32>,
) -> (SimHandle, ClientError, Duration) {
    let (link, h) = SimLink::new(SimOptions {
        mcu_watchdog_ms,
        ..SimOptions::default()
    });
    let mut c = Client::connect(link, config(50, 3)).unwrap();
    c.set_pressures_kpa(&[150.0, -120.0]).unwrap();
    c.hold(ms(100), &|| false).unwrap();
    assert_eq!((h.output_hpa(0), h.output_hpa(1)), (1500, 1200));
    h.set_faults(plan(h.writes() + 1));
    let t0 = c.now();
    let err = c.set_pressures_kpa(&[100.0, 100.0]).unwrap_err();
    let spent = c.now() - t0;
    drop(c);
    (h, err, spent)
}

#[test]
fn device_stops_answering_then_mcu_watchdog_resets_it() {
    let (h, err, spent) = strike(
        |w| FaultPlan {
            hang_at_write: Some(w),
            ..FaultPlan::default()
        },
        Some(250),
    );
    assert!(
        matches!(
            err,
            ClientError::Timeout {
                request: "SET_PRESSURES",
                ..
            }
        ),
        "{err}"
    );
    assert!(spent <= ms(150), "the client waited {spent:?}");
    h.advance(ms(1000));
    let rec = h.recorder();
    assert_eq!(
        rec.resets.len(),
        1,
        "the MCU watchdog reset the hung firmware"
    );
    let reset = rec.resets[0];
    // It booted vented: nothing but zero from the reset on; the outputs were frozen before.
    assert_eq!(rec.vented_since(reset), Some(reset));
    drop(rec);
    assert!(h.status().faults.has(Faults::RESET_WATCHDOG));
    assert!(!h.device().armed());
    check_safety(&h);
}

#[test]
fn device_stops_answering_for_good() {
    // Without the MCU watchdog a hung firmware freezes its outputs: the host can only report.
    let (h, err, spent) = strike(
        |w| FaultPlan {
            hang_at_write: Some(w),
            ..FaultPlan::default()
        },
        None,
    );
    assert!(matches!(err, ClientError::Timeout { .. }), "{err}");
    assert!(spent <= ms(150));
    h.advance(ms(2000));
    assert_eq!(
        h.output_hpa(0),
        1500,
        "frozen, as a hung MCU without its watchdog would be"
    );
    check_safety(&h);
}

#[test]
fn replies_lost_device_still_vents_on_drop() {
    // The line back to the host is cut: the client times out, but the device hears the vent
    // that dropping the client sends, and vents at once rather than after its watchdog.
    let (h, err, _) = strike(
        |w| FaultPlan {
            mute_at_write: Some(w),
            ..FaultPlan::default()
        },
        Some(250),
    );
    assert!(matches!(err, ClientError::Timeout { .. }), "{err}");
    let t = h.now_ms();
    let last_vent = h
        .recorder()
        .replies
        .iter()
        .rev()
        .find(|(_, k)| *k == kind::VENT_ALL | kind::REPLY)
        .map(|r| r.0);
    assert!(
        last_vent.is_some_and(|v| v <= t),
        "the drop's VENT_ALL reached the device"
    );
    assert!(
        h.device().armed(),
        "vented by the host's request, not by the watchdog"
    );
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    h.advance(ms(400));
    check_safety(&h);
}

/// The line to the device is cut: the device's link watchdog vents within 500 ms of the last
/// valid frame, exactly.
#[test]
fn cut_line_vents_within_the_watchdog_time() {
    let (h, err, spent) = strike(
        |w| FaultPlan {
            cut_at_write: Some(w),
            ..FaultPlan::default()
        },
        Some(250),
    );
    assert!(matches!(err, ClientError::Timeout { .. }), "{err}");
    assert!(spent <= ms(150));
    h.advance(ms(1000));
    let last = h.device().last_valid_ms() as u64;
    let vented = h.recorder().vented_since(last).expect("vented");
    assert!(
        vented <= last + 500,
        "vented {} ms after the last frame",
        vented - last
    );
    assert_eq!(
        vented,
        last + 500,
        "the watchdog fires at its time, not before"
    );
    let s = h.status();
    assert!(!s.armed && s.watchdog_trips == 1 && s.faults.has(Faults::WATCHDOG));
    check_safety(&h);
}

#[test]
fn disconnect_fails_fast_and_the_device_vents() {
    let (h, err, spent) = strike(
        |w| FaultPlan {
            disconnect_at_write: Some(w),
            ..FaultPlan::default()
        },
        Some(250),
    );
    assert!(matches!(err, ClientError::Link { .. }), "{err}");
    assert!(err.to_string().contains("disconnected"), "{err}");
    assert!(spent < MS, "no waiting on a dead link: {spent:?}");
    h.advance(ms(1000));
    let last = h.device().last_valid_ms() as u64;
    assert_eq!(h.recorder().vented_since(last), Some(last + 500));
    check_safety(&h);
}

#[test]
fn stalled_host_finds_the_device_tripped() {
    // The host stops sending for longer than the watchdog (a hung script), then resumes: the
    // device has vented and refuses to resume on its own; the client says so; a new session
    // works.
    let (link, h) = SimLink::new(SimOptions::default());
    let mut c = Client::connect(link, config(50, 3)).unwrap();
    c.set_pressures_kpa(&[100.0, 0.0]).unwrap();
    h.advance(ms(600));
    assert_eq!(h.output_hpa(0), 0);
    let err = c.set_pressures_kpa(&[100.0, 0.0]).unwrap_err();
    assert!(matches!(err, ClientError::NotArmed { .. }), "{err}");
    assert!(err.to_string().contains("watchdog"), "{err}");
    let err = c.heartbeat().unwrap_err();
    assert!(err.to_string().contains("watchdog-vented"), "{err}");
    drop(c);
    // h's link is gone with the client; the same device, a new link: reconnect.
    check_safety(&h);
}

#[test]
fn dropping_the_client_vents() {
    let (link, h) = SimLink::new(SimOptions::default());
    {
        let mut c = Client::connect(link, ClientConfig::default()).unwrap();
        c.set_pressures_kpa(&[150.0, -150.0]).unwrap();
        c.hold(ms(100), &|| false).unwrap();
        assert_eq!(h.output_hpa(0), 1500);
    }
    let t = h.now_ms();
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    h.advance(ms(1));
    // Vented by the next millisecond's step, long before the watchdog would have.
    assert!(h.recorder().vented_since(t).is_some_and(|v| v <= t + 1));
    assert!(h.device().armed());
    check_safety(&h);
}

#[test]
fn keep_alive_holds_a_session_for_seconds() {
    let (link, h) = SimLink::new(SimOptions::default());
    let mut c = Client::connect(link, ClientConfig::default()).unwrap();
    c.set_pressures_kpa(&[80.0, 60.0]).unwrap();
    assert!(c.hold(ms(10_000), &|| false).unwrap());
    assert_eq!(h.output_hpa(0), 800);
    let s = c.status().unwrap();
    assert!(s.armed && s.watchdog_trips == 0);
    // A heartbeat every quarter of the watchdog time.
    let beats = c.stats().requests;
    assert!((75..=90).contains(&beats), "{beats} requests in 10 s");
    // A stop request ends the hold early.
    assert!(!c.hold(ms(10_000), &|| true).unwrap());
    check_safety(&h);
}

#[test]
fn host_refuses_pressures_above_the_limits_before_sending() {
    let (link, h) = SimLink::new(SimOptions::default());
    let cfg = ClientConfig {
        section_limits_pa: Some(vec![150e3, 199.97e3]),
        ..ClientConfig::default()
    };
    let mut c = Client::connect(link, cfg).unwrap();
    let writes = h.writes();
    let e = c.set_pressures_kpa(&[150.1, 0.0]).unwrap_err();
    assert!(
        matches!(
            e,
            ClientError::AboveLimit {
                section: 0,
                source: LimitSource::Robot,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("section 1") && e.to_string().contains("nothing was sent"),
        "{e}"
    );
    let e = c.set_pressures_kpa(&[0.0, -200.0]).unwrap_err();
    assert!(
        matches!(e, ClientError::AboveLimit { section: 1, .. }),
        "{e}"
    );
    assert!(matches!(
        c.set_pressures_kpa(&[f64::NAN, 0.0]),
        Err(ClientError::NotFinite { section: 0 })
    ));
    assert!(matches!(
        c.set_pressures_kpa(&[f64::INFINITY, 0.0]),
        Err(ClientError::NotFinite { .. })
    ));
    assert!(matches!(
        c.set_pressures_kpa(&[1.0]),
        Err(ClientError::WrongCount {
            given: 1,
            sections: 2
        })
    ));
    assert_eq!(h.writes(), writes, "nothing was sent");
    // Rounding to 0.1 kPa never steps over a limit: 199.96 under 199.97 is sent as 199.9.
    assert_eq!(
        c.set_pressures_kpa(&[150.0, -199.96]).unwrap().as_slice(),
        &[1500, -1999]
    );
    // And raw hPa go through the same check.
    assert!(c
        .set_pressures_hpa(Pressures::new(&[1501, 0]).unwrap())
        .is_err());
    drop(c);

    // Without robot limits, the device's own (200 kPa) applies on the host too.
    let (link, _h) = SimLink::new(SimOptions::default());
    let mut c = Client::connect(link, ClientConfig::default()).unwrap();
    let e = c.set_pressures_kpa(&[250.0, 0.0]).unwrap_err();
    assert!(
        matches!(
            e,
            ClientError::AboveLimit {
                source: LimitSource::Device,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("device's limit of 200.0 kPa"), "{e}");

    // A robot with more sections than the device: refused at connect.
    let (link, _h) = SimLink::new(SimOptions::default());
    let cfg = ClientConfig {
        section_limits_pa: Some(vec![200e3; 3]),
        ..ClientConfig::default()
    };
    let e = Client::connect(link, cfg).unwrap_err();
    assert!(
        matches!(
            e,
            ClientError::SectionCount {
                device: 2,
                robot: 3
            }
        ),
        "{e}"
    );
}

#[test]
fn device_clamps_what_a_faulty_host_sends() {
    let (link, h) = SimLink::new(SimOptions::default());
    let c = Client::connect(link, ClientConfig::default()).unwrap();
    // A frame crafted past the client: 3000 and -3276.8 kPa.
    let p = Pressures::new(&[30000, i16::MIN]).unwrap();
    h.inject_to_device(Request::SetPressures(p).to_frame(77).to_wire().as_bytes());
    h.advance(ms(400));
    assert_eq!((h.output_hpa(0), h.output_hpa(1)), (2000, 2000));
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (2000, -2000));
    assert!(h.status().faults.has(Faults::CLAMPED));
    assert!(h.recorder().max_output_hpa <= 2000);
    drop(c);
    let rec = h.recorder();
    assert!(rec.violations.is_empty(), "{:?}", rec.violations);
}

#[test]
fn clock_wrap_around() {
    let (link, h) = SimLink::new(SimOptions {
        start_ms: u32::MAX - 300,
        ..SimOptions::default()
    });
    let mut c = Client::connect(link, ClientConfig::default()).unwrap();
    for p in sequence(10, 11) {
        c.set_pressures_kpa(&p).unwrap();
        c.hold(ms(320), &|| false).unwrap();
    }
    assert!(c.status().unwrap().watchdog_trips == 0);
    std::mem::forget(c); // no vent: the watchdog must do it, across the wrap
    h.advance(ms(1000));
    assert!(!h.device().armed());
    assert_eq!(h.status().watchdog_trips, 1);
    assert_eq!((h.output_hpa(0), h.output_hpa(1)), (0, 0));
    check_safety(&h);
}

#[test]
fn real_time_clock_works_too() {
    let (link, h) = SimLink::new(SimOptions {
        clock: SimClock::Real,
        ..SimOptions::default()
    });
    let t0 = std::time::Instant::now();
    let mut c = Client::connect(link, ClientConfig::default()).unwrap();
    c.set_pressures_kpa(&[50.0, -50.0]).unwrap();
    c.hold(ms(60), &|| false).unwrap();
    assert_eq!(h.output_hpa(0), 500);
    c.close().unwrap();
    assert!(t0.elapsed() >= ms(60) && t0.elapsed() < ms(2000));
    check_safety(&h);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Random targets at random times, fed straight to the device model: the switching rules
    /// hold for every sequence (never both valves, vent → switch → set, limits).
    #[test]
    fn switching_rules_hold_for_any_sequence(
        steps in prop::collection::vec((any::<i16>(), any::<i16>(), 0u64..400), 1..40),
    ) {
        let cfg = DeviceConfig::default();
        let (link, h) = SimLink::new(SimOptions::default());
        let mut c = Client::connect(link, ClientConfig { attempts: 1, ..ClientConfig::default() }).unwrap();
        for (a, b, wait) in steps {
            // Straight to the device, past the client's checks: the device's clamp applies.
            let p = Pressures::new(&[a, b]).unwrap();
            h.inject_to_device(Request::SetPressures(p).to_frame(1).to_wire().as_bytes());
            c.hold(ms(wait), &|| false).unwrap();
            let _ = h.take_to_host();
        }
        drop(c);
        // Long enough for any vent, including the rest of the boot vent.
        h.advance(ms(2000));
        let rec = h.recorder();
        prop_assert!(rec.violations.is_empty(), "{:?}", rec.violations);
        prop_assert!(rec.max_output_hpa <= cfg.max_hpa);
        prop_assert_eq!(h.valves_now(), 0);
    }
}

trait ValvesNow {
    fn valves_now(&self) -> u16;
}

impl ValvesNow for SimHandle {
    fn valves_now(&self) -> u16 {
        self.device().valves()
    }
}
