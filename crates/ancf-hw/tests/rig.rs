//! The live rig against the board model on the wall clock: round trips, the heartbeat
//! thread keeping the watchdog fed while the caller sleeps, a board that stops answering
//! detected within the documented bound, venting on close and drop, host-side limits.
//! These run in real time (about 2 s in all, in parallel).

use std::time::{Duration, Instant};

use ancf_hw::client::{ClientConfig, ClientError, LimitSource};
use ancf_hw::message::Faults;
use ancf_hw::rig::{Rig, RigError};
use ancf_hw::sim::{FaultPlan, SimHandle, SimLink, SimOptions};
use ancf_hw::transport::Transport;

/// Scheduling slack on a loaded machine (the bound itself is 725 ms with the defaults).
const SLACK: Duration = Duration::from_millis(150);

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn mock() -> (Rig<SimLink>, SimHandle) {
    Rig::mock(SimOptions::default(), ClientConfig::default()).expect("mock rig")
}

fn all_vented(h: &SimHandle) -> bool {
    (0..2).all(|i| h.target_hpa(i) == 0 && h.output_hpa(i) == 0)
}

fn assert_safe(h: &SimHandle) {
    let rec = h.recorder();
    assert!(rec.violations.is_empty(), "{:#?}", rec.violations);
}

#[test]
fn rigs_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Rig<SimLink>>();
    check::<Rig<Box<dyn Transport + Send>>>();
    check::<SimHandle>();
}

#[test]
fn set_status_vent_round_trips() {
    let (rig, h) = mock();
    assert_eq!(rig.info().sections, 2);
    assert_eq!(rig.info().watchdog_ms, 500);
    assert_eq!(rig.keep_alive_period(), ms(125));
    assert_eq!(rig.detection_bound(), ms(725));
    let accepted = rig.set_pressures_kpa(&[120.0, -80.0]).unwrap();
    assert_eq!(accepted.as_slice(), &[1200, -800]);
    let s = rig.status().unwrap();
    assert!(s.armed);
    let targets: Vec<i16> = s.sections().iter().map(|x| x.target_hpa).collect();
    assert_eq!(targets, [1200, -800]);
    // The chamber-switching sequence takes a few hundred ms on the board.
    std::thread::sleep(ms(400));
    assert_eq!((h.output_hpa(0), h.output_hpa(1)), (1200, 800));
    rig.vent().unwrap();
    let s = rig.status().unwrap();
    assert!(s.armed, "venting keeps the session");
    assert!(s.sections().iter().all(|x| x.target_hpa == 0));
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    rig.close().unwrap();
    assert_safe(&h);
}

#[test]
fn heartbeat_keeps_the_watchdog_fed_while_the_caller_sleeps() {
    let (rig, h) = mock();
    rig.set_pressures_kpa(&[100.0, 50.0]).unwrap();
    for _ in 0..2 {
        // Four watchdog times without a call.
        std::thread::sleep(ms(2000));
        let s = rig.status().unwrap();
        assert!(s.armed, "the watchdog tripped");
        assert_eq!(s.watchdog_trips, 0);
        assert!(!s.faults.has(Faults::WATCHDOG));
        assert_eq!(h.target_hpa(0), 1000);
    }
    let stats = rig.stats().unwrap();
    // 4 s at one heartbeat per 125 ms, and no retry.
    assert!(stats.requests >= 28, "{} requests", stats.requests);
    assert_eq!(stats.retries, 0);
    rig.close().unwrap();
    assert_safe(&h);
}

/// Pressurises, lets `plan` strike at the next write, and returns how long the rig took to
/// notice with no call under way (from the moment the fault was armed, which is no earlier
/// than the board's last answer).
fn strike(plan: impl Fn(u32) -> FaultPlan) -> (Rig<SimLink>, SimHandle, Duration) {
    let (rig, h) = mock();
    rig.set_pressures_kpa(&[150.0, -120.0]).unwrap();
    std::thread::sleep(ms(300));
    h.set_faults(plan(h.writes() + 1));
    let t0 = Instant::now();
    while !rig.is_failed() && t0.elapsed() < ms(3000) {
        std::thread::sleep(ms(1));
    }
    let took = t0.elapsed();
    assert!(rig.is_failed(), "not detected in 3 s");
    assert!(
        took <= rig.detection_bound() + SLACK,
        "detected after {took:?}, bound {:?}",
        rig.detection_bound()
    );
    eprintln!("detected after {took:?}");
    // Every later call returns the failure at once.
    let t = Instant::now();
    assert!(matches!(rig.status(), Err(RigError::Failed(_))));
    assert!(matches!(
        rig.set_pressures_kpa(&[0.0, 0.0]),
        Err(RigError::Failed(_))
    ));
    assert!(t.elapsed() < ms(20), "{:?}", t.elapsed());
    (rig, h, took)
}

#[test]
fn hung_board_is_detected_and_its_mcu_watchdog_resets_it_vented() {
    let (rig, h, _) = strike(|w| FaultPlan {
        hang_at_write: Some(w),
        ..FaultPlan::default()
    });
    // The MCU watchdog resets the hung firmware after 250 ms: a retried heartbeat then
    // meets a rebooted board, out of session (sooner than the last timeout would).
    let e = rig.failure().unwrap();
    assert!(
        matches!(
            *e,
            ClientError::Timeout { .. } | ClientError::NotArmed { .. }
        ),
        "{e}"
    );
    assert!(matches!(rig.close(), Err(RigError::Failed(_))));
    std::thread::sleep(ms(300));
    assert_eq!(h.recorder().resets.len(), 1);
    assert!(h.status().faults.has(Faults::RESET_WATCHDOG));
    assert!(all_vented(&h));
    assert_safe(&h);
}

#[test]
fn cut_line_is_detected_and_the_board_watchdog_vents() {
    let (rig, h, _) = strike(|w| FaultPlan {
        cut_at_write: Some(w),
        ..FaultPlan::default()
    });
    drop(rig);
    std::thread::sleep(ms(600));
    let s = h.status();
    assert!(!s.armed);
    assert_eq!(s.watchdog_trips, 1);
    assert!(all_vented(&h));
    assert_safe(&h);
}

#[test]
fn muted_board_is_detected_and_the_failure_vent_reaches_it() {
    let (rig, h, _) = strike(|w| FaultPlan {
        mute_at_write: Some(w),
        ..FaultPlan::default()
    });
    // The vent the heartbeat thread sends after the failure reaches the board (only its
    // replies are lost); closing waits for that thread.
    assert!(rig.close().is_err());
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    assert_eq!(
        h.status().watchdog_trips,
        0,
        "vented by the host, not the watchdog"
    );
    std::thread::sleep(ms(400));
    assert!(all_vented(&h));
    assert_safe(&h);
}

#[test]
fn a_call_under_way_when_the_board_dies_fails_within_the_attempts() {
    let (rig, h) = mock();
    rig.set_pressures_kpa(&[100.0, 0.0]).unwrap();
    h.set_faults(FaultPlan {
        hang_at_write: Some(h.writes() + 1),
        ..FaultPlan::default()
    });
    let t0 = Instant::now();
    let r = rig.set_pressures_kpa(&[110.0, 0.0]);
    let took = t0.elapsed();
    assert!(matches!(r, Err(RigError::Failed(_))), "{r:?}");
    // 3 × 200 ms, or the heartbeat that got there first.
    assert!(took <= ms(600) + SLACK, "{took:?}");
}

#[test]
fn close_vents_stops_the_heartbeat_and_later_calls_fail() {
    let (rig, h) = mock();
    rig.set_pressures_kpa(&[150.0, -150.0]).unwrap();
    std::thread::sleep(ms(400));
    rig.close().unwrap();
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    let writes = h.writes();
    std::thread::sleep(ms(400));
    assert_eq!(h.writes(), writes, "the heartbeat thread stopped");
    assert!(all_vented(&h));
    assert!(matches!(rig.status(), Err(RigError::Closed)));
    assert!(matches!(rig.vent(), Err(RigError::Closed)));
    rig.close().unwrap();
    assert_safe(&h);
}

#[test]
fn drop_vents() {
    let (rig, h) = mock();
    rig.set_pressures_kpa(&[150.0, -150.0]).unwrap();
    std::thread::sleep(ms(400));
    assert_eq!(h.output_hpa(0), 1500);
    drop(rig);
    assert_eq!((h.target_hpa(0), h.target_hpa(1)), (0, 0));
    std::thread::sleep(ms(400));
    assert!(all_vented(&h));
    assert_eq!(h.status().watchdog_trips, 0, "vented by the host");
    assert_safe(&h);
}

#[test]
fn above_the_limit_is_refused_on_the_host_and_nothing_is_sent() {
    let config = ClientConfig {
        section_limits_pa: Some(vec![100e3, 180e3]),
        ..ClientConfig::default()
    };
    let (rig, h) = Rig::mock(SimOptions::default(), config).unwrap();
    assert_eq!(rig.limit_kpa(0), Some((100.0, LimitSource::Robot)));
    assert_eq!(rig.limit_kpa(1), Some((180.0, LimitSource::Robot)));
    assert_eq!(rig.limit_kpa(2), None);
    let sent = h.sent_sets().len();
    for bad in [[100.5, 0.0], [0.0, -180.1], [f64::NAN, 0.0]] {
        let e = rig.set_pressures_kpa(&bad).unwrap_err();
        assert!(matches!(e, RigError::Rejected(_)), "{e}");
    }
    let e = rig.set_pressures_kpa(&[1.0]).unwrap_err();
    assert!(matches!(
        e,
        RigError::Rejected(ClientError::WrongCount { .. })
    ));
    assert!(e.to_string().contains("1 pressures given"), "{e}");
    assert_eq!(h.sent_sets().len(), sent, "a refused set went on the wire");
    assert!(
        !rig.is_failed(),
        "a host-side refusal does not fail the rig"
    );
    rig.set_pressures_kpa(&[100.0, -180.0]).unwrap();
    assert_eq!(h.sent_sets().len(), sent + 1);
    rig.close().unwrap();
    assert_safe(&h);
}

#[test]
fn a_board_that_never_answers_fails_the_handshake() {
    let opts = SimOptions {
        faults: FaultPlan {
            hang_at_write: Some(1),
            ..FaultPlan::default()
        },
        ..SimOptions::default()
    };
    let config = ClientConfig {
        reply_timeout: ms(50),
        ..ClientConfig::default()
    };
    let e = Rig::mock(opts, config).unwrap_err();
    assert!(
        matches!(e, RigError::Connect(ClientError::Timeout { .. })),
        "{e}"
    );
}

#[test]
fn fault_specs_parse_as_the_cli_takes_them() {
    let p: FaultPlan = "hang-at=5, drop=0.01,seed=7".parse().unwrap();
    assert_eq!(p.hang_at_write, Some(5));
    assert_eq!(p.to_device.drop_rate, 0.01);
    assert_eq!(p.to_host.drop_rate, 0.01);
    assert_eq!(p.seed, 7);
    assert_eq!("".parse::<FaultPlan>().unwrap(), FaultPlan::default());
    for bad in ["hang-at", "hang-at=x", "drop=2", "melt=1"] {
        assert!(bad.parse::<FaultPlan>().is_err(), "{bad}");
    }
}
