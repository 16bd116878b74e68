//! `ancf send` with a spatial robot (one regulator per chamber): through a real
//! pseudo-terminal to the board's model with 8 channels (what the board accepted is the
//! file's rows, rounded to 0.1 kPa, the unused channels at zero) and with 2 (refused in one
//! line naming both counts, nothing accepted), on the `--mock` board, and the refusals of
//! bad pressures before anything is sent.

use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::VirtualDevice;

mod common;
use common::{ancf, scratch, stderr, stdout, write_scratch};

fn robot() -> String {
    common::example("robots/spatial-three-chamber.toml")
}

const HEAD: &str = "p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa\n";

/// The rows of a hand-written spatial pressure file.
fn rows() -> Vec<[f64; 6]> {
    (0..12)
        .map(|i| {
            let a = i as f64;
            [10.0 * a, 0.0, 5.5 + a, 0.0, 150.0 - 4.0 * a, 0.04 * a]
        })
        .collect()
}

fn file(name: &str) -> String {
    let mut text = String::from(HEAD);
    for r in rows() {
        let f: Vec<String> = r.iter().map(f64::to_string).collect();
        text.push_str(&f.join(","));
        text.push('\n');
    }
    write_scratch(name, &text).display().to_string()
}

/// Fails with exit code 1 and one `error:` line mentioning each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) {
    let o = ancf(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("note: ")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
}

fn board(channels: u8, max_hpa: u16) -> VirtualDevice {
    VirtualDevice::spawn(DeviceConfig {
        sections: channels,
        max_hpa,
        ..DeviceConfig::default()
    })
    .unwrap()
}

#[test]
fn eight_channels_get_the_rows_and_zeros_beyond_the_chambers() {
    let vd = board(8, 2000);
    let port = vd.path().to_string();
    let f = file("spatial-send-8.csv");
    let o = ancf(&[
        "send",
        "--port",
        &port,
        "--boot-wait-ms",
        "0",
        "--robot",
        &robot(),
        &f,
        "--rate-hz",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("sent 12 rows"), "{}", stdout(&o));
    let st = vd.state();
    let accepted: Vec<Vec<i16>> = st
        .recorder
        .accepted
        .iter()
        .map(|(_, p)| p.as_slice().to_vec())
        .collect();
    let want: Vec<Vec<i16>> = rows()
        .iter()
        .map(|r| {
            let mut v: Vec<i16> = r.iter().map(|p| (p * 10.0).round() as i16).collect();
            v.extend([0, 0]);
            v
        })
        .collect();
    assert_eq!(
        accepted, want,
        "the board accepted exactly the file's rows, in order"
    );
    assert!((0..8).all(|i| st.device.target_hpa(i) == 0), "vented");
    assert!(
        st.recorder.violations.is_empty(),
        "{:?}",
        st.recorder.violations
    );
}

#[test]
fn two_channels_are_refused_and_nothing_is_accepted() {
    let vd = board(2, 2000);
    let port = vd.path().to_string();
    let f = file("spatial-send-2.csv");
    assert_fails(
        &[
            "send",
            "--port",
            &port,
            "--boot-wait-ms",
            "0",
            "--robot",
            &robot(),
            &f,
        ],
        &["drives 2 channels", "6 chambers", "nothing was sent"],
    );
    let st = vd.state();
    assert!(st.recorder.accepted.is_empty(), "nothing accepted");
    assert!((0..2).all(|i| st.device.target_hpa(i) == 0));
}

#[test]
fn the_boards_lower_limit_is_checked_before_the_first_row() {
    // A board limited to 100 kPa: row 2 has chamber 5 at 146 kPa (the robot allows 200).
    let vd = board(6, 1000);
    let port = vd.path().to_string();
    let f = file("spatial-send-limit.csv");
    assert_fails(
        &[
            "send",
            "--port",
            &port,
            "--boot-wait-ms",
            "0",
            "--robot",
            &robot(),
            &f,
        ],
        &[":2: chamber 5 (channel 5): 150 kPa exceeds the board's limit of 100.0 kPa"],
    );
    assert!(vd.state().recorder.accepted.is_empty());
}

#[test]
fn the_mock_board_with_8_and_2_channels() {
    let f = file("spatial-send-mock.csv");
    for channels in ["6", "8"] {
        let o = ancf(&[
            "send",
            "--mock",
            "--mock-channels",
            channels,
            "--robot",
            &robot(),
            &f,
            "--rate-hz",
            "200",
            "--json",
        ]);
        assert!(o.status.success(), "{channels}: {}", stderr(&o));
        let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(
            (j["sent"].as_u64(), j["vented"].as_bool()),
            (Some(12), Some(true))
        );
    }
    assert_fails(
        &[
            "send",
            "--mock",
            "--mock-channels",
            "2",
            "--robot",
            &robot(),
            &f,
        ],
        &["the mock board: the device drives 2 channels but the robot has 6 chambers"],
    );
    assert_fails(
        &[
            "send",
            "--mock",
            "--mock-channels",
            "9",
            "--robot",
            &robot(),
            &f,
        ],
        &["--mock-channels must be 1 to 8"],
    );
}

#[test]
fn bad_pressures_are_refused_before_connecting() {
    let bad = |name: &str, row: &str| {
        write_scratch(name, &format!("{HEAD}10,0,0,0,0,0\n{row}\n"))
            .display()
            .to_string()
    };
    // A port that does not exist: the file is refused before it would be opened.
    let port = scratch("no-such-port").display().to_string();
    let r = robot();
    for (name, row, want) in [
        ("neg", "10,0,-1,0,0,0", ":3: p3_kpa: -1 kPa is negative"),
        (
            "high",
            "10,0,0,0,0,201",
            ":3: p6_kpa: 201 kPa is above the limit of chamber 6",
        ),
        (
            "nan",
            "10,0,0,inf,0,0",
            ":3: p4_kpa: \"inf\" is not a finite number",
        ),
        ("miss", "10,0,0,,0,0", ":3: p4_kpa: missing value"),
    ] {
        let f = bad(&format!("spatial-send-{name}.csv"), row);
        assert_fails(&["send", "--port", &port, "--robot", &r, &f], &[want]);
    }
    // Rows track could not reach: refused unless skipped.
    let f = write_scratch(
        "spatial-send-unreachable.csv",
        &format!("{HEAD}10,0,0,0,0,0\n,,,,,\n"),
    )
    .display()
    .to_string();
    assert_fails(
        &["send", "--port", &port, "--robot", &r, &f],
        &["1 of 2 rows are not ok (first: line 3, no pressures)"],
    );
    let o = ancf(&[
        "send",
        "--mock",
        "--robot",
        &r,
        &f,
        "--skip-not-ok",
        "--rate-hz",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("sent 1 row") && stdout(&o).contains("1 row not ok skipped"));
    // A planar track's file, and a planar flag.
    let planar = write_scratch(
        "spatial-send-planar.csv",
        &format!(
            "# ancf track: robot=built-in robot_sha256={} base_angle_deg=-90 payload_kg=0\n{HEAD}1,0,0,0,0,0\n",
            "0".repeat(64)
        ),
    )
    .display()
    .to_string();
    assert_fails(
        &["send", "--port", &port, "--robot", &r, &planar],
        &["computed by ancf track for a planar robot"],
    );
    assert_fails(
        &[
            "send",
            "--port",
            &port,
            "--robot",
            &r,
            &f,
            "--base-angle-deg",
            "0",
        ],
        &["--base-angle-deg is for planar robots"],
    );
}

#[test]
fn device_set_and_status_with_a_spatial_robot() {
    let vd = board(8, 2000);
    let port = vd.path().to_string();
    let r = robot();
    let link = [
        "--port",
        port.as_str(),
        "--boot-wait-ms",
        "0",
        "--robot",
        r.as_str(),
    ];
    let mut args = vec!["device"];
    args.extend_from_slice(&link);
    args.extend(["set", "--pressures-kpa=10,0,20.5,0,0,30", "--hold-s", "0.2"]);
    let o = ancf(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("held for"), "{}", stdout(&o));
    {
        let st = vd.state();
        let accepted: Vec<Vec<i16>> = st
            .recorder
            .accepted
            .iter()
            .map(|(_, p)| p.as_slice().to_vec())
            .collect();
        assert_eq!(accepted, [vec![100, 0, 205, 0, 0, 300, 0, 0]]);
        assert!((0..8).all(|i| st.device.target_hpa(i) == 0), "vented");
    }
    let mut args = vec!["device"];
    args.extend_from_slice(&link);
    args.push("status");
    let o = ancf(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("sections: 8"), "{}", stdout(&o));
    // Refused before connecting: a negative pressure, a wrong count.
    for (p, want) in [
        ("--pressures-kpa=10,0,-1,0,0,0", "chamber 3 has -1 kPa"),
        (
            "--pressures-kpa=10,0",
            "2 values given for a spatial robot with 6 chambers",
        ),
    ] {
        let mut args = vec!["device"];
        args.extend_from_slice(&link);
        args.extend(["set", p, "--hold-s", "0"]);
        assert_fails(&args, &[want]);
    }
    assert_eq!(
        vd.state().recorder.accepted.len(),
        1,
        "nothing more was set"
    );
    // Too few channels: refused after the handshake, nothing set.
    let small = board(2, 2000);
    let port = small.path().to_string();
    assert_fails(
        &[
            "device",
            "--port",
            &port,
            "--boot-wait-ms",
            "0",
            "--robot",
            &r,
            "set",
            "--pressures-kpa=10,0,0,0,0,0",
            "--hold-s",
            "0",
        ],
        &["drives 2 channels", "6 chambers"],
    );
    assert!(small.state().recorder.accepted.is_empty());
}
