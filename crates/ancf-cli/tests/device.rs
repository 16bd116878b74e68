//! `ancf send` and `ancf device` as a user runs them: against the mock board, and through a
//! real pseudo-terminal to the device model (`ancf_hw::serial::VirtualDevice`, which this
//! test process runs and inspects), including Ctrl-C, bad files and a board that stops
//! answering. Every failure must be one `error:` line and exit code 1, in bounded time.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::VirtualDevice;

mod common;
use common::{ancf, stderr, stdout, write_scratch};

fn write(name: &str, text: &str) -> String {
    write_scratch(name, text).display().to_string()
}

fn ok(args: &[&str]) -> String {
    let o = ancf(args);
    assert!(o.status.success(), "{args:?} failed: {}", stderr(&o));
    stdout(&o)
}

/// Fails with exit code 1, one `error:` line on stderr mentioning each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) -> String {
    let o = ancf(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded:\n{}", stdout(&o));
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.ends_with("until Ctrl-C") && !l.contains(": holding "))
        // The note on a hand-written file without the `# ancf track:` line.
        .filter(|l| !l.starts_with("note: "))
        .collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err:?}");
    assert!(lines[0].starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "{args:?}: {err:?} does not mention {n:?}"
        );
    }
    err
}

/// A pressure file as `ancf track` writes it.
fn track_csv(rows: &[(f64, f64, &str)]) -> String {
    let mut s = String::from("# as written by ancf track\nx_m,y_m,payload_kg,p1_kpa,p2_kpa,m1_n_m,m2_n_m,status,iterations\n");
    for (i, (p1, p2, status)) in rows.iter().enumerate() {
        if *status == "ok" {
            s.push_str(&format!("0.1,-0.2,0,{p1},{p2},0.01,0.02,ok,4\n"));
        } else {
            s.push_str(&format!("0.1,-0.2,0,,,,,\"{status}\",0\n"));
        }
        if i == 1 {
            s.push('\n');
        }
    }
    s
}

#[test]
fn status_vent_and_set_on_the_mock() {
    let out = ok(&["device", "--mock", "status"]);
    assert!(out.contains("firmware 1.0.0"), "{out}");
    assert!(
        out.contains("sections: 2, limit 200.0 kPa, watchdog 500 ms"),
        "{out}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&ok(&["device", "--mock", "status", "--json"])).unwrap();
    assert_eq!(j["sections"], 2);
    assert_eq!(j["max_kpa"], 200.0);
    assert_eq!(j["section"].as_array().unwrap().len(), 2);
    assert!(ok(&["device", "--mock", "vent"]).contains("vented"));
    let out = ok(&[
        "device",
        "--mock",
        "set",
        "--pressures-kpa=120,-80",
        "--hold-s",
        "0.3",
    ]);
    assert!(
        out.contains("held for 0.3") && out.contains("vented"),
        "{out}"
    );
}

#[test]
fn set_refuses_bad_pressures_before_connecting() {
    assert_fails(
        &[
            "device",
            "--mock",
            "set",
            "--pressures-kpa=250,0",
            "--hold-s",
            "0",
        ],
        &["section 1", "200 kPa"],
    );
    assert_fails(
        &[
            "device",
            "--mock",
            "set",
            "--pressures-kpa=10",
            "--hold-s",
            "0",
        ],
        &["1 pressures", "2 sections"],
    );
    assert_fails(
        &[
            "device",
            "--mock",
            "set",
            "--pressures-kpa=nan,0",
            "--hold-s",
            "0",
        ],
        &["not a finite"],
    );
    let robot = ok(&["robot", "--print-default"])
        .replace("max_pressure_kpa = 200.0", "max_pressure_kpa = 150.0");
    let robot = write("robot150.toml", &robot);
    assert_fails(
        &[
            "device",
            "--mock",
            "--robot",
            &robot,
            "set",
            "--pressures-kpa=0,-160",
            "--hold-s",
            "0",
        ],
        &["section 2", "150 kPa", "robot150.toml"],
    );
    assert_fails(
        &[
            "device",
            "--mock",
            "set",
            "--pressures-kpa=1,1",
            "--hold-s",
            "-1",
        ],
        &["--hold-s"],
    );
}

#[test]
fn link_errors_are_one_line() {
    assert_fails(
        &["device", "--port", "/dev/ancf-no-such-port", "status"],
        &["cannot open /dev/ancf-no-such-port"],
    );
    // A board that hangs during the session: reported after the bounded retries.
    let t0 = Instant::now();
    let err = assert_fails(
        &[
            "device",
            "--mock",
            "--mock-faults",
            "hang-at=2",
            "--reply-timeout-ms",
            "50",
            "set",
            "--pressures-kpa=50,50",
            "--hold-s",
            "1",
        ],
        &["did not answer SET_PRESSURES", "3 attempts"],
    );
    assert!(err.contains("vent"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    assert_fails(
        &[
            "device",
            "--mock",
            "--mock-faults",
            "disconnect-at=3",
            "set",
            "--pressures-kpa=50,50",
            "--hold-s",
            "1",
        ],
        &["disconnected"],
    );
    assert_fails(
        &[
            "device",
            "--mock",
            "--mock-faults",
            "hang-at=1",
            "--reply-timeout-ms",
            "20",
            "status",
        ],
        &["handshake", "did not answer HELLO"],
    );
    assert_fails(
        &["device", "--mock", "--mock-faults", "bogus=1", "status"],
        &["unknown fault"],
    );
    let o = ancf(&["device", "status"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--port") && stderr(&o).contains("--mock"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn send_streams_a_track_file_to_the_mock() {
    let rows: Vec<(f64, f64, &str)> = (0..20)
        .map(|i| (i as f64 * 9.0 - 90.0, 150.0 - i as f64 * 10.0, "ok"))
        .collect();
    let file = write("ok.csv", &track_csv(&rows));
    let out = ok(&["send", "--mock", &file, "--rate-hz", "100"]);
    assert!(out.starts_with("sent 20 rows of"), "{out}");
    assert!(
        out.contains("every setpoint acknowledged") && out.trim_end().ends_with("vented"),
        "{out}"
    );
    let j: serde_json::Value = serde_json::from_str(&ok(&[
        "send",
        "--mock",
        &file,
        "--rate-hz",
        "200",
        "--json",
    ]))
    .unwrap();
    assert_eq!(
        (
            j["rows"].as_u64(),
            j["sent"].as_u64(),
            j["skipped"].as_u64()
        ),
        (Some(20), Some(20), Some(0))
    );
    assert_eq!(j["vented"], true);
    // 20 rows at 200 Hz: 0.1 s, the last row held for its period too.
    let d = j["duration_s"].as_f64().unwrap();
    assert!((0.095..1.0).contains(&d), "{d}");
    // A lossy link: retries, still every row acknowledged.
    let j: serde_json::Value = serde_json::from_str(&ok(&[
        "send",
        "--mock",
        "--mock-faults",
        "corrupt=0.02,seed=3",
        "--reply-timeout-ms",
        "30",
        "--attempts",
        "6",
        &file,
        "--rate-hz",
        "100",
        "--json",
    ]))
    .unwrap();
    assert_eq!(j["sent"].as_u64(), Some(20));
}

#[test]
fn send_refuses_bad_files_before_sending_anything() {
    let bad = write(
        "unreachable.csv",
        &track_csv(&[
            (10.0, 10.0, "ok"),
            (0.0, 0.0, "unreachable: out of the workspace"),
            (5.0, 5.0, "ok"),
        ]),
    );
    assert_fails(
        &["send", "--mock", &bad],
        &[
            "1 of 3 rows are not ok",
            "line 4",
            "unreachable",
            "--skip-not-ok",
        ],
    );
    let out = ok(&["send", "--mock", &bad, "--skip-not-ok", "--rate-hz", "100"]);
    assert!(
        out.contains("sent 2 rows") && out.contains("1 row not ok skipped"),
        "{out}"
    );
    let high = write(
        "high.csv",
        &track_csv(&[(10.0, 10.0, "ok"), (10.0, -200.5, "ok")]),
    );
    assert_fails(
        &["send", "--mock", &high],
        &["high.csv:4", "section 2", "200 kPa"],
    );
    let nan = write("nan.csv", "p1_kpa,p2_kpa\n1,2\nNaN,3\n");
    assert_fails(
        &["send", "--mock", &nan],
        &["nan.csv:3", "not a finite number"],
    );
    let three = write("three.csv", "p1_kpa,p2_kpa,p3_kpa\n1,2,3\n");
    assert_fails(&["send", "--mock", &three], &["p3_kpa", "2 sections"]);
    let partial = write("partial.csv", "p1_kpa,p2_kpa\n1,\n");
    assert_fails(
        &["send", "--mock", &partial],
        &["partial.csv:2", "missing value"],
    );
    assert_fails(
        &["send", "--mock", "/nonexistent/p.csv"],
        &["/nonexistent/p.csv"],
    );
    let file = write("one.csv", "p1_kpa,p2_kpa\n1,2\n");
    assert_fails(&["send", "--mock", &file, "--rate-hz", "0"], &["--rate-hz"]);
    // A board that stops answering mid-stream: the row is named, the failure is bounded.
    let rows: Vec<(f64, f64, &str)> = (0..30).map(|i| (i as f64, -(i as f64), "ok")).collect();
    let long = write("long.csv", &track_csv(&rows));
    let t0 = Instant::now();
    assert_fails(
        &[
            "send",
            "--mock",
            "--mock-faults",
            "hang-at=10",
            "--reply-timeout-ms",
            "40",
            &long,
            "--rate-hz",
            "100",
        ],
        &[
            "long.csv:",
            "did not answer SET_PRESSURES",
            "vents by itself",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(5));
}

/// The real serial path: the binary opens the pty by path as it would a USB port.
#[test]
fn send_and_status_through_a_pty() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let port = vd.path().to_string();
    let out = ok(&["device", "--port", &port, "--boot-wait-ms", "0", "status"]);
    assert!(
        out.contains(&format!("device: {port} (firmware 1.0.0")),
        "{out}"
    );
    let rows: Vec<(f64, f64, &str)> = (0..15)
        .map(|i| (100.0 - 15.0 * i as f64, -50.0 + 7.0 * i as f64, "ok"))
        .collect();
    let file = write("pty.csv", &track_csv(&rows));
    let out = ok(&[
        "send",
        "--port",
        &port,
        "--boot-wait-ms",
        "0",
        &file,
        "--rate-hz",
        "50",
    ]);
    assert!(
        out.contains("sent 15 rows") && out.contains("vented"),
        "{out}"
    );
    let st = vd.state();
    let accepted: Vec<Vec<i16>> = st
        .recorder
        .accepted
        .iter()
        .map(|(_, p)| p.as_slice().to_vec())
        .collect();
    let want: Vec<Vec<i16>> = rows
        .iter()
        .map(|(a, b, _)| vec![(a * 10.0).round() as i16, (b * 10.0).round() as i16])
        .collect();
    assert_eq!(
        accepted, want,
        "the board accepted exactly the file's rows, in order"
    );
    assert_eq!((st.device.target_hpa(0), st.device.target_hpa(1)), (0, 0));
    assert!(
        st.recorder.violations.is_empty(),
        "{:?}",
        st.recorder.violations
    );
    drop(st);
    // A file refused after the handshake (nothing above the board's limit is sent).
    let high = write("pty-high.csv", "p1_kpa,p2_kpa\n10,10\n300,0\n");
    assert_fails(
        &["send", "--port", &port, "--boot-wait-ms", "0", &high],
        &["pty-high.csv:3", "200 kPa"],
    );
    assert_eq!(vd.state().recorder.accepted.len(), 15, "nothing sent");
}

fn sigint(child: &std::process::Child) {
    let s = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(s.success());
}

fn wait_for(what: &str, timeout: Duration, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn ctrl_c_vents_before_exiting() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let port = vd.path().to_string();
    // `device set` without --hold-s holds until Ctrl-C: the normal way to end it.
    let child = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args([
            "device",
            "--port",
            &port,
            "--boot-wait-ms",
            "0",
            "set",
            "--pressures-kpa=120,-80",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("the pressures", Duration::from_secs(5), || {
        vd.state().device.output_hpa(0) == 1200
    });
    std::thread::sleep(Duration::from_millis(600)); // past a watchdog period: kept alive
    assert_eq!(vd.state().device.output_hpa(0), 1200);
    sigint(&child);
    let t0 = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(
        t0.elapsed() < Duration::from_millis(400),
        "{:?}",
        t0.elapsed()
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("stopped by Ctrl-C") && stdout(&o).contains("vented"),
        "{}",
        stdout(&o)
    );
    let st = vd.state();
    assert_eq!((st.device.target_hpa(0), st.device.target_hpa(1)), (0, 0));
    assert!(
        st.device.armed(),
        "vented by the command, not by the board's watchdog"
    );
    drop(st);

    // During `send`, Ctrl-C aborts the stream (exit 1) after venting.
    let rows: Vec<(f64, f64, &str)> = (0..100).map(|i| (50.0 + i as f64, 0.0, "ok")).collect();
    let file = write("ctrlc.csv", &track_csv(&rows));
    let child = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args([
            "send",
            "--port",
            &port,
            "--boot-wait-ms",
            "0",
            &file,
            "--rate-hz",
            "20",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("streaming", Duration::from_secs(5), || {
        vd.state().recorder.accepted.len() >= 3
    });
    sigint(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        // After the note on the hand-written file's missing `# ancf track:` line.
        err.contains("\nerror: interrupted after") && err.contains("the rig was vented"),
        "{err}"
    );
    let st = vd.state();
    assert_eq!(st.device.target_hpa(0), 0);
    assert!(st.device.armed());
    assert!(
        st.recorder.violations.is_empty(),
        "{:?}",
        st.recorder.violations
    );
}
