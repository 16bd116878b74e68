//! The real serial path: the client opens a pseudo-terminal through `serialport`, exactly as
//! it opens `/dev/ttyUSB0`, and talks to the device model running in real time on the other
//! side ([`VirtualDevice`]). Also measures the command round-trip time through the pty.
#![cfg(all(unix, feature = "serial"))]

use std::time::{Duration, Instant};

use ancf_hw::client::{Client, ClientConfig, ClientError};
use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::{SerialTransport, VirtualDevice};
use ancf_hw::transport::LinkError;

fn open(vd: &VirtualDevice) -> SerialTransport {
    SerialTransport::open(vd.path(), 115_200, Duration::ZERO).expect("open the pty by path")
}

#[test]
fn session_over_a_pty() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    assert!(vd.path().starts_with("/dev/"), "{}", vd.path());
    let cfg = ClientConfig {
        section_limits_pa: Some(vec![200e3, 200e3]),
        ..ClientConfig::default()
    };
    let mut c = Client::connect(open(&vd), cfg).unwrap();
    assert_eq!(c.info().sections, 2);
    assert_eq!(c.info().watchdog_ms, 500);
    c.set_pressures_kpa(&[120.0, -80.0]).unwrap();
    // Longer than the boot vent still under way plus a chamber change, kept alive.
    c.hold(Duration::from_millis(700), &|| false).unwrap();
    let s = c.status().unwrap();
    assert_eq!(
        s.sections()
            .iter()
            .map(|x| (x.target_hpa, x.output_hpa))
            .collect::<Vec<_>>(),
        vec![(1200, 1200), (-800, 800)]
    );
    assert_eq!(s.valves, 0b1001);
    {
        let st = vd.state();
        assert_eq!(
            (st.device.output_hpa(0), st.device.output_hpa(1)),
            (1200, 800)
        );
    }
    c.close().unwrap();
    let st = vd.state();
    assert_eq!((st.device.target_hpa(0), st.device.target_hpa(1)), (0, 0));
    assert!(st.device.armed(), "vented by request, not by the watchdog");
    assert!(
        st.recorder.violations.is_empty(),
        "{:?}",
        st.recorder.violations
    );
}

#[test]
fn round_trip_time_through_the_pty() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let mut c = Client::connect(open(&vd), ClientConfig::default()).unwrap();
    let n = 300;
    let t0 = Instant::now();
    for i in 0..n {
        if i % 2 == 0 {
            c.status().unwrap();
        } else {
            let p = (i % 100) as f64;
            c.set_pressures_kpa(&[p, -p]).unwrap();
        }
    }
    let total = t0.elapsed();
    let st = c.stats();
    let median = st.median_round_trip().unwrap();
    let p99 = st.quantile_round_trip(0.99).unwrap();
    eprintln!(
        "pty round trip over {n} requests: median {:.3} ms, p99 {:.3} ms, mean {:.3} ms ({} retries)",
        median.as_secs_f64() * 1e3,
        p99.as_secs_f64() * 1e3,
        total.as_secs_f64() * 1e3 / n as f64,
        st.retries
    );
    // Generous: a loaded CI machine, the device thread polling every millisecond.
    assert!(median < Duration::from_millis(20), "median {median:?}");
    assert_eq!(st.retries, 0);
}

#[test]
fn device_gone_is_reported_not_waited_for() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let cfg = ClientConfig {
        reply_timeout: Duration::from_millis(50),
        attempts: 2,
        vent_on_drop: false,
        ..ClientConfig::default()
    };
    let mut c = Client::connect(open(&vd), cfg).unwrap();
    c.set_pressures_kpa(&[50.0, 50.0]).unwrap();
    drop(vd); // the master side closes: the port hangs up
    let t0 = Instant::now();
    let e = c.status().unwrap_err();
    assert!(
        t0.elapsed() < Duration::from_millis(500),
        "{:?}",
        t0.elapsed()
    );
    assert!(
        matches!(e, ClientError::Link { .. } | ClientError::Timeout { .. }),
        "{e}"
    );
}

#[test]
fn missing_port_is_a_clear_error() {
    let e = SerialTransport::open("/dev/ancf-no-such-port", 115_200, Duration::ZERO).unwrap_err();
    assert!(matches!(e, LinkError::Open { .. }), "{e}");
    assert!(
        e.to_string().contains("cannot open /dev/ancf-no-such-port"),
        "{e}"
    );
}

#[test]
fn watchdog_vents_when_the_host_goes_quiet() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let cfg = ClientConfig {
        watchdog_ms: 100,
        ..ClientConfig::default()
    };
    let mut c = Client::connect(open(&vd), cfg).unwrap();
    assert_eq!(c.info().watchdog_ms, 100);
    c.set_pressures_kpa(&[100.0, 100.0]).unwrap();
    c.hold(Duration::from_millis(650), &|| false).unwrap();
    assert_eq!(vd.state().device.output_hpa(0), 1000);
    // The host stops talking (hung), without venting.
    std::mem::forget(c);
    std::thread::sleep(Duration::from_millis(300));
    let st = vd.state();
    assert!(!st.device.armed());
    let last = st.device.last_valid_ms() as u64;
    let vented = st.recorder.vented_since(last).expect("vented");
    assert!(
        vented <= last + 101,
        "vented {} ms after the last frame",
        vented - last
    );
    assert!(
        st.recorder.violations.is_empty(),
        "{:?}",
        st.recorder.violations
    );
}
