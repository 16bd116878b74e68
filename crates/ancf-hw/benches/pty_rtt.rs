//! Round-trip time of a command through a pseudo-terminal: the client and `serialport` on
//! one side, the device model in real time ([`VirtualDevice`]) on the other.
//!
//!     cargo bench -p ancf-hw --bench pty_rtt            # 2000 requests of each kind
//!     cargo bench -p ancf-hw --bench pty_rtt -- 10000   # or as many as given
//!
//! This is the host's share of the latency (syscalls, the tty layer, thread wake-ups, the
//! codec). On the rig, add the wire time of the frames at the baud rate (a SET_PRESSURES
//! exchange is 27 bytes: 2.3 ms at 115200 Bd, 8N1) and the USB adapter's latency (1–16 ms
//! for FTDI/CH340 chips, set by their latency timer).

use std::time::{Duration, Instant};

use ancf_hw::client::{Client, ClientConfig};
use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::{SerialTransport, VirtualDevice};

fn report(what: &str, mut us: Vec<u32>) {
    us.sort_unstable();
    let q = |f: f64| us[((us.len() - 1) as f64 * f).round() as usize] as f64 / 1e3;
    println!(
        "{what:<14} n = {:>6}  median {:>7.3} ms  p90 {:>7.3} ms  p99 {:>7.3} ms  max {:>7.3} ms",
        us.len(),
        q(0.5),
        q(0.9),
        q(0.99),
        q(1.0)
    );
}

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(2000);
    let vd = VirtualDevice::spawn(DeviceConfig::default()).expect("a pseudo-terminal pair");
    let port = SerialTransport::open(vd.path(), 115_200, Duration::ZERO).expect("open the pty");
    let mut c = Client::connect(port, ClientConfig::default()).expect("handshake");
    for (what, set) in [
        ("GET_STATUS", false),
        ("SET_PRESSURES", true),
        ("HEARTBEAT", false),
    ] {
        let before = c.stats().round_trips_us.len();
        let t0 = Instant::now();
        for i in 0..n {
            if set {
                let p = (i % 200) as f64 - 100.0;
                c.set_pressures_kpa(&[p, -p]).expect("set");
            } else if what == "HEARTBEAT" {
                c.heartbeat().expect("heartbeat");
            } else {
                c.status().expect("status");
            }
        }
        let elapsed = t0.elapsed();
        report(what, c.stats().round_trips_us[before..].to_vec());
        println!(
            "{:<14} {:.0} requests/s through the pty",
            "",
            n as f64 / elapsed.as_secs_f64()
        );
    }
    println!(
        "retries: {}, stale replies: {}",
        c.stats().retries,
        c.stats().stale_replies
    );
    c.close().expect("vent");
}
