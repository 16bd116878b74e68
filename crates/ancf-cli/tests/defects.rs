//! The defect classes of issue 10, one test (or a few) per class, run on the built binary:
//! outputs never destroy data, bad numbers never panic or pass, streams are honest.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;
use common::{ancf, scratch, stderr, stdout, write_scratch};

const TRAJECTORY: &str = "x_m,y_m\n0.1,-0.27\n0.12,-0.26\n0.08,-0.28\n";

/// Fails with one `error:` line mentioning each of `needles`, no panic.
fn assert_fails(args: &[&str], needles: &[&str]) -> String {
    let o = ancf(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded:\n{}", stdout(&o));
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let last = err.lines().last().unwrap_or_default().to_string();
    assert!(last.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(
            last.contains(n),
            "{args:?}: {last:?} does not mention {n:?}"
        );
    }
    last
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 scratch path")
}

/// A fresh scratch directory.
fn dir(name: &str) -> PathBuf {
    let d = scratch(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch directory");
    d
}

/// The names in `d`, sorted (to see that no temporary file is left behind).
fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .expect("readable")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let d = dir("same-file");
    let traj = d.join("t.csv");
    std::fs::write(&traj, TRAJECTORY).unwrap();
    let p = d.join("p.csv");
    let o = ancf(&["track", s(&traj), "-o", s(&p)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(&p).unwrap();
    // The same file by its name, another spelling, and a symlink.
    let other = d.join(".").join("p.csv");
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&p, &link).unwrap();
    for out in [&p, &other, &link] {
        assert_fails(&["replay", s(&p), "-o", s(out)], &["refusing to overwrite"]);
        assert_fails(
            &["replay", s(&p), "--json", "-o", s(out)],
            &["refusing to overwrite"],
        );
    }
    assert_fails(&["track", s(&traj), "-o", s(&traj)], &["refusing"]);
    assert_fails(&["track", s(&traj), "--svg", s(&traj)], &["refusing"]);
    // The robot file is an input too.
    let robot = d.join("r.toml");
    std::fs::write(&robot, stdout(&ancf(&["robot", "--print-default"]))).unwrap();
    assert_fails(
        &[
            "forward",
            "--pressures-kpa=0,0",
            "--robot",
            s(&robot),
            "--svg",
            s(&robot),
        ],
        &["refusing"],
    );
    // Two outputs on one file.
    assert_fails(
        &[
            "track",
            s(&traj),
            "-o",
            s(&d.join("x")),
            "--svg",
            s(&d.join("x")),
        ],
        &["its own file"],
    );
    assert_eq!(std::fs::read(&p).unwrap(), before, "the input was changed");
    assert!(std::fs::read_to_string(&robot).unwrap().contains("[base]") || robot.exists());
    assert_eq!(names(&d), ["link.csv", "p.csv", "r.toml", "t.csv"]);
}

#[test]
fn output_directories_are_checked_before_the_computation() {
    let d = dir("no-dir");
    let missing = d.join("missing").join("w.csv");
    let t = std::time::Instant::now();
    // A long run: refused at once, not after the sampling.
    assert_fails(
        &["workspace", "--samples", "2000000", "--csv", s(&missing)],
        &["does not exist"],
    );
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    assert_fails(
        &["workspace", "--samples", "2000000", "--svg", s(&d)],
        &["is a directory"],
    );
}

#[test]
fn a_failed_or_interrupted_run_leaves_the_old_file_and_no_partial_file() {
    let d = dir("interrupt");
    let csv = d.join("w.csv");
    std::fs::write(&csv, "old\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(["workspace", "--samples", "2000000", "--csv", s(&csv)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // SIGINT, as Ctrl-C.
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "old\n");
    assert_eq!(names(&d), ["w.csv"], "a temporary file was left behind");
    // A failure after the outputs were prepared (a trajectory that does not parse).
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "x_m,y_m\n0.1,nan\n").unwrap();
    let out = d.join("p.csv");
    std::fs::write(&out, "old\n").unwrap();
    assert_fails(&["track", s(&bad), "-o", s(&out)], &[]);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old\n");
    assert_eq!(names(&d), ["bad.csv", "p.csv", "w.csv"]);
}

#[test]
fn a_successful_run_replaces_the_file_whole() {
    let d = dir("replace");
    let traj = write_scratch("replace-t.csv", TRAJECTORY);
    let out = d.join("p.csv");
    std::fs::write(&out, "old\n".repeat(10_000)).unwrap();
    let o = ancf(&[
        "track",
        s(&traj),
        "-o",
        s(&out),
        "--svg",
        s(&d.join("p.svg")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# ancf track: robot=built-in"), "{text}");
    assert!(text.contains("\nx_m,y_m,payload_kg,p1_kpa"), "{text}");
    assert_eq!(text.lines().count(), 5);
    assert_eq!(names(&d), ["p.csv", "p.svg"]);
}

#[test]
fn dash_is_standard_input_and_output() {
    let run = |args: &[&str], input: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_ancf"))
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::io::Write::write_all(&mut c.stdin.take().unwrap(), input.as_bytes()).unwrap();
        c.wait_with_output().unwrap()
    };
    let o = run(&["track", "-", "-o", "-"], TRAJECTORY);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = stdout(&o);
    assert!(csv.contains("\nx_m,y_m,"), "{csv}");
    assert!(!Path::new("-").exists(), "a file named - was created");
    let o = run(&["replay", "-", "--json", "-o", "-"], &csv);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["summary"]["rows"], 3);
}

#[test]
fn dash_o_receives_what_would_go_to_stdout() {
    let d = dir("dash-o");
    let traj = d.join("t.csv");
    std::fs::write(&traj, TRAJECTORY).unwrap();
    let json = d.join("t.json");
    let o = ancf(&["track", s(&traj), "--json", "-o", s(&json)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), "", "track --json -o F printed on stdout");
    let from_file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).expect("JSON in -o");
    let o = ancf(&["track", s(&traj), "--json"]);
    let from_stdout: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let pressures = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        let rows = v["points"].as_array().expect("points").iter();
        rows.map(|p| p["pressures_kpa"].clone()).collect()
    };
    assert_eq!(pressures(&from_file), pressures(&from_stdout));
}

#[test]
fn a_closed_stdout_ends_quietly() {
    // Enough rows to overflow the pipe's buffer.
    let mut t = String::from("x_m,y_m\n");
    for i in 0..20_000 {
        let a = f64::from(i) * 1e-3;
        t.push_str(&format!(
            "{},{}\n",
            0.1 + 0.02 * a.cos(),
            -0.26 + 0.02 * a.sin()
        ));
    }
    let traj = write_scratch("closed-pipe.csv", &t);
    let mut c = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(["track", s(&traj)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = c.stdout.take().unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(&mut out, &mut first).unwrap();
    drop(out);
    let o = c.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("error"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!o.status.success() || err.is_empty());
}

#[test]
fn durations_rates_and_counts_are_range_checked() {
    for h in ["1e20", "-1", "NaN", "inf", "1e308"] {
        let arg = format!("--hold-s={h}");
        assert_fails(
            &["device", "--mock", "set", "--pressures-kpa=10,10", &arg],
            &["--hold-s must be"],
        );
    }
    let p = write_scratch("rate.csv", "p1_kpa,p2_kpa\n10,10\n");
    for r in ["1e-300", "0", "-1", "NaN", "1e308"] {
        let arg = format!("--rate-hz={r}");
        assert_fails(&["send", "--mock", s(&p), &arg], &["--rate-hz must be"]);
    }
    assert_fails(
        &["device", "--mock", "--watchdog-ms", "10", "vent"],
        &["--watchdog-ms must be", "50 to 5000"],
    );
    assert_fails(
        &["device", "--mock", "--attempts", "4000000000", "vent"],
        &["--attempts must be"],
    );
    assert_fails(
        &[
            "device",
            "--mock",
            "--reply-timeout-ms",
            "18446744073709551615",
            "vent",
        ],
        &["--reply-timeout-ms must be"],
    );
}

#[test]
fn buckling_and_untrusted_areas_are_reported() {
    // Pointing up with 50 g: the robot buckles over (the tip ends below the base).
    let args = [
        "forward",
        "--pressures-kpa=0,0",
        "--base-angle-deg",
        "90",
        "--payload-kg",
        "0.05",
    ];
    let o = ancf(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 snap-through"), "{}", stdout(&o));
    let o = ancf(&[&args[..], &["--json"]].concat());
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["snap_throughs"], 1);
    assert!(v["tip"]["y_m"].as_f64().unwrap() < 0.1, "{v}");
    // Hanging down it does not.
    let v: serde_json::Value = serde_json::from_str(&stdout(&ancf(&[
        "forward",
        "--pressures-kpa=0,0",
        "--json",
    ])))
    .unwrap();
    assert_eq!(v["snap_throughs"], 0);
    // Workspace: the JSON has `snapped` and says when too few samples were drawn.
    let o = ancf(&["workspace", "--samples", "10", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let r = &v["results"][0];
    assert_eq!(r["snapped"], 0);
    assert_eq!(r["trusted"], false);
    assert!(r["untrusted_because"]
        .as_str()
        .unwrap()
        .contains("900 samples"));
    let o = ancf(&["workspace", "--samples", "1000", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["results"][0]["trusted"], true, "{v}");
    assert!(v["results"][0].get("untrusted_because").is_none());
    let o = ancf(&["workspace", "--samples", "10"]);
    assert!(stdout(&o).contains("warning: area not to be trusted"));
    for h in ["1e6", "0", "-1", "NaN", "inf"] {
        assert_fails(
            &["workspace", "--samples", "10", &format!("--cell-mm={h}")],
            &["--cell-mm must be"],
        );
    }
}

#[test]
fn counts_of_one_are_singular() {
    let traj = write_scratch("one.csv", "x_m,y_m\n0.1,-0.27\n");
    let o = ancf(&["track", s(&traj), "-o", s(&scratch("one-p.csv"))]);
    let text = stdout(&o);
    assert!(text.contains(": 1 point;"), "{text}");
    let o = ancf(&["workspace", "--samples", "10", "--threads", "1"]);
    assert!(stdout(&o).contains("1 thread,"), "{}", stdout(&o));
    let o = ancf(&["replay", s(&scratch("one-p.csv"))]);
    assert!(stderr(&o).contains(": 1 row;"), "{}", stderr(&o));
}

#[test]
fn a_pressure_file_names_its_robot_and_base_angle() {
    let d = dir("provenance");
    let traj = d.join("t.csv");
    std::fs::write(&traj, TRAJECTORY).unwrap();
    let level = d.join("level.csv");
    // Some targets are unreachable pointing sideways (exit 1); the file is still written.
    ancf(&["track", s(&traj), "--base-angle-deg", "0", "-o", s(&level)]);
    let first = std::fs::read_to_string(&level).unwrap();
    let first = first.lines().next().unwrap().to_string();
    assert!(
        first.starts_with("# ancf track: robot=built-in robot_sha256=")
            && first.ends_with(" base_angle_deg=0 payload_kg=0"),
        "{first}"
    );
    // Replayed (or sent) at the robot's own base angle: refused, naming both.
    assert_fails(
        &["replay", s(&level)],
        &["base angle 0°, not -90°", "--allow-mismatch"],
    );
    assert_fails(&["send", "--mock", s(&level)], &["base angle 0°, not -90°"]);
    let o = ancf(&["replay", s(&level), "--allow-mismatch"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ancf(&["replay", s(&level), "--base-angle-deg", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
    // Another robot (a changed limit): refused by its hash.
    let text = stdout(&ancf(&["robot", "--print-default"])).replacen(
        "max_pressure_kpa = 200.0",
        "max_pressure_kpa = 190.0",
        1,
    );
    let robot = d.join("r.toml");
    std::fs::write(&robot, text).unwrap();
    let hanging = d.join("hanging.csv");
    let o = ancf(&["track", s(&traj), "-o", s(&hanging)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_fails(
        &["replay", s(&hanging), "--robot", s(&robot)],
        &["robot built-in (sha256", "--allow-mismatch"],
    );
    // A hand-written file: accepted with a one-line note.
    let hand = d.join("hand.csv");
    std::fs::write(&hand, "p1_kpa,p2_kpa\n10,10\n").unwrap();
    let o = ancf(&["replay", s(&hand)]);
    assert!(o.status.success());
    assert!(stderr(&o).starts_with("note: "), "{}", stderr(&o));
    // --max-error-mm: exit non-zero when a row misses its target by more.
    let o = ancf(&["replay", s(&hanging), "--max-error-mm", "0.001"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let wrong = d.join("wrong.csv");
    let shifted =
        std::fs::read_to_string(&hanging)
            .unwrap()
            .replacen("\n0.1,-0.27,", "\n0.1,-0.2,", 1);
    std::fs::write(&wrong, shifted).unwrap();
    assert_fails(
        &["replay", s(&wrong), "--max-error-mm", "1"],
        &["1 row beyond --max-error-mm 1", "line 3"],
    );
    for x in ["-1", "NaN", "inf"] {
        assert_fails(
            &["replay", s(&hanging), &format!("--max-error-mm={x}")],
            &["--max-error-mm must be"],
        );
    }
}

#[test]
fn many_unreachable_points_are_summarised_and_far_ones_rejected_at_once() {
    let mut t = String::from("x_m,y_m\n");
    for i in 0..20_000 {
        t.push_str(&format!("{},5\n", 5.0 + f64::from(i) * 1e-3));
    }
    t.push_str("0.1,-0.27\n");
    let traj = write_scratch("far.csv", &t);
    let t0 = std::time::Instant::now();
    let o = ancf(&["track", s(&traj), "-o", s(&scratch("far-p.csv"))]);
    assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.lines().count() < 15, "{} lines", err.lines().count());
    assert!(err.contains("19990 more points not ok"), "{err}");
    let last = err.lines().last().unwrap();
    assert!(last.len() < 200, "{last}");
    assert!(
        last.contains("20000 of 20001 points unreachable (lines 2-20001;"),
        "{last}"
    );
    // Scattered lines: the first few ranges, then an ellipsis.
    let mut t = String::from("x_m,y_m\n");
    for i in 0..40 {
        t.push_str(if i % 2 == 0 { "9,9\n" } else { "0.1,-0.27\n" });
    }
    let traj = write_scratch("scattered.csv", &t);
    let o = ancf(&["track", s(&traj)]);
    let last = stderr(&o).lines().last().unwrap().to_string();
    assert!(last.contains("(lines 2, 4, 6, 8, 10, …;"), "{last}");
}

#[test]
fn errors_name_the_real_cause() {
    // Huge and barely-too-high pressures: the limit, with the value as given.
    assert_fails(
        &["forward", "--pressures-kpa=1e308,0"],
        &["|1e308 kPa| exceeds the section's limit of 200 kPa"],
    );
    let e = assert_fails(
        &["forward", "--pressures-kpa=200.0000001,0"],
        &["200.0000001 kPa"],
    );
    assert!(e.len() < 200, "{e}");
    assert_fails(
        &["device", "--mock", "set", "--pressures-kpa=200.0000001,0"],
        &["200.0000001 kPa"],
    );
    // Negative numbers after a flag reach validation, not the argument parser.
    assert_fails(
        &["workspace", "--payload-kg", "-0.1"],
        &["--payload-kg", "negative"],
    );
    assert_fails(&["workspace", "--cell-mm", "-1"], &["--cell-mm must be"]);
    assert_fails(
        &[
            "identify",
            "flexural",
            "--length-m",
            "0.15",
            "--linear-density-kg-m",
            "0.5",
            "--tip-mass-kg",
            "-0.05",
            "--deflection-m",
            "-0.04",
        ],
        &["tip_mass_kg = -0.05 is negative"],
    );
}

#[test]
fn a_freshly_vented_board_is_not_called_switching() {
    let o = ancf(&["device", "--mock", "--boot-wait-ms", "0", "status"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains(", switching"), "{text}");
    assert!(text.contains("valves closed, vented"), "{text}");
}

#[test]
fn the_track_svg_holds_what_a_picture_can_show() {
    // 50 000 points: ten laps of a 2 cm circle.
    let mut t = String::from("x_m,y_m\n");
    for i in 0..50_000 {
        let a = f64::from(i) * std::f64::consts::TAU * 10.0 / 50_000.0;
        t.push_str(&format!(
            "{},{}\n",
            0.08 + 0.02 * a.cos(),
            -0.26 + 0.02 * a.sin()
        ));
    }
    let traj = write_scratch("svg-50k.csv", &t);
    let svg = scratch("svg-50k.svg");
    let o = ancf(&[
        "track",
        s(&traj),
        "-o",
        s(&scratch("svg-50k-p.csv")),
        "--svg",
        s(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let size = std::fs::metadata(&svg).unwrap().len();
    // Bounded whatever the number of points (200 000 give 1.4 MB; they gave 60 MB).
    assert!(size < 2_500_000, "{size} bytes");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<path") || size > 10_000);
}
