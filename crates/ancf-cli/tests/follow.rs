//! `ancf follow` as a user runs it: against `ancf track`'s output for the same files, through
//! a pipe one target at a time, and on a board model behind a real pseudo-terminal
//! (`ancf_hw::serial::VirtualDevice`, which this process inspects): heartbeats while waiting,
//! and a vent on end of input, a broken pipe, SIGTERM and bad input.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ancf_hw::device::DeviceConfig;
use ancf_hw::serial::VirtualDevice;

mod common;
use common::{ancf, stderr, stdout, write_scratch};

const TRAJECTORIES: [&str; 5] = ["S", "J", "T", "U", "circle"];

fn trajectory(name: &str) -> String {
    format!(
        "{}/../../examples/trajectories/{name}.csv",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn twin_robot() -> String {
    format!(
        "{}/../../examples/robots/paper-softer.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The `p` columns of a CSV with a header, as text (bit for bit); `#` lines (track's
/// provenance line) are not data.
fn p_columns(csv: &str) -> Vec<Vec<String>> {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with('p') && header[i].ends_with("_kpa"))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            cols.iter().map(|&i| f[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn follow_sends_what_track_computes_bit_for_bit() {
    for name in TRAJECTORIES {
        for payload in ["0", "0.03"] {
            let t = ancf(&["track", &trajectory(name), "--payload-kg", payload]);
            assert!(t.status.success(), "{}", stderr(&t));
            let f = ancf(&[
                "follow",
                "--mock",
                &trajectory(name),
                "--payload-kg",
                payload,
            ]);
            assert!(f.status.success(), "{}", stderr(&f));
            let (track, follow) = (stdout(&t), stdout(&f));
            assert_eq!(p_columns(&follow), p_columns(&track), "{name} {payload}");
            // track's columns first, then solve_us,send_us.
            let th = track.lines().find(|l| !l.starts_with('#')).unwrap();
            assert_eq!(
                follow.lines().next().unwrap(),
                format!("{th},solve_us,send_us")
            );
            assert!(stderr(&f).contains("mock board: every setpoint 0 after the run"));
        }
    }
}

/// A running `follow` with its pipes, answers read on a thread (so a missing flush times
/// out instead of hanging the test).
struct Live {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: mpsc::Receiver<String>,
}

fn spawn(args: &[&str]) -> Live {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .arg("follow")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdin = child.stdin.take();
    let out: ChildStdout = child.stdout.take().unwrap();
    let (tx, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for l in BufReader::new(out).lines() {
            let Ok(l) = l else { return };
            if tx.send(l).is_err() {
                return;
            }
        }
    });
    Live {
        child,
        stdin,
        lines,
    }
}

impl Live {
    fn send(&mut self, line: &str) {
        let s = self.stdin.as_mut().unwrap();
        writeln!(s, "{line}").unwrap();
        s.flush().unwrap();
    }

    fn answer(&self) -> String {
        self.lines
            .recv_timeout(Duration::from_secs(10))
            .expect("an answer line within 10 s (flushed per target)")
    }

    fn finish(mut self) -> (bool, String) {
        drop(self.stdin.take());
        let o = self.child.wait_with_output().unwrap();
        (o.status.success(), String::from_utf8(o.stderr).unwrap())
    }
}

fn targets(name: &str) -> Vec<String> {
    std::fs::read_to_string(trajectory(name))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(String::from)
        .collect()
}

#[test]
fn one_line_out_per_line_in_through_a_pipe() {
    let lines = targets("S");
    let mut live = spawn(&["--mock", "-"]);
    live.send(&lines[0]); // the header: no answer yet
    let mut rows = Vec::new();
    for (i, l) in lines[1..].iter().enumerate() {
        live.send(l);
        let a = live.answer();
        if i == 0 {
            assert!(a.starts_with("x_m,y_m,payload_kg,p1_kpa"), "{a}");
            rows.push(live.answer());
        } else {
            rows.push(a);
        }
        let x_in: f64 = l.split(',').next().unwrap().parse().unwrap();
        let x_out: f64 = rows
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(x_in, x_out, "the answer is for the target just sent");
    }
    assert!(
        live.lines.try_recv().is_err(),
        "nothing more than one line per target"
    );
    let (ok, err) = live.finish();
    assert!(ok, "{err}");
    assert_eq!(rows.len(), 38);
    assert!(err.contains("every setpoint 0 after the run"), "{err}");

    // JSON lines in, JSON lines out with the CSV's names.
    let mut live = spawn(&["--mock", "--json", "-"]);
    live.send(r#"{"x_m":0.08,"y_m":-0.27}"#);
    let line = live.answer();
    let v: serde_json::Value = serde_json::from_str(&line).unwrap();
    // In the CSV's order (serde_json's map sorts, so read the order off the text).
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_by_key(|k| line.find(&format!("\"{k}\":")).unwrap());
    assert_eq!(
        keys,
        [
            "x_m",
            "y_m",
            "payload_kg",
            "p1_kpa",
            "p2_kpa",
            "m1_n_m",
            "m2_n_m",
            "status",
            "iterations",
            "solve_us",
            "send_us"
        ]
    );
    // An unreachable target holds the last pressures and says so.
    live.send(r#"{"x_m":0.5,"y_m":0.5}"#);
    let v: serde_json::Value = serde_json::from_str(&live.answer()).unwrap();
    let status = v["status"].as_str().unwrap();
    assert!(
        status.starts_with("unreachable: ") && status.ends_with("; holding the last pressures"),
        "{status}"
    );
    assert!(v["p1_kpa"].is_null());
    let (ok, err) = live.finish();
    assert!(ok, "{err}");
}

#[test]
fn a_broken_pipe_vents() {
    let lines = targets("circle");
    let mut live = spawn(&["--mock", "-"]);
    live.send(&lines[0]);
    live.send(&lines[1]);
    let _header = live.answer();
    let _row = live.answer();
    // Close our end of stdout: the next row cannot be written.
    let Live {
        mut child,
        mut stdin,
        lines: rx,
    } = live;
    drop(rx);
    drop(child.stdout.take());
    std::thread::sleep(Duration::from_millis(100));
    for l in &lines[2..6] {
        let s = stdin.as_mut().unwrap();
        if writeln!(s, "{l}").and_then(|()| s.flush()).is_err() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(!o.status.success());
    assert!(err.contains("cannot write to standard output"), "{err}");
    assert!(
        err.contains("the rig was vented") && err.contains("every setpoint 0"),
        "{err}"
    );
}

#[test]
fn bad_input_is_one_line_and_vents() {
    let f = write_scratch("bad.csv", "x_m,y_m\n0.08,-0.27\n0.08,abc\n0.08,-0.26\n");
    let o = ancf(&["follow", "--mock", f.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains(r#"bad.csv:3: y_m: "abc" is not a number"#),
        "{err}"
    );
    assert!(
        err.contains("the rig was vented") && err.contains("every setpoint 0"),
        "{err}"
    );
    assert_eq!(
        stdout(&o).lines().count(),
        2,
        "the header and the one good row"
    );
    for (args, needle) in [
        (
            vec!["--port", "/dev/null", "--twin", "x.toml"],
            "--twin needs --mock",
        ),
        (
            vec!["--mock", "--feedback", "twin"],
            "--feedback twin needs --twin",
        ),
        (vec!["--mock", "--rate-hz", "0"], "--rate-hz 0"),
        (
            vec!["--mock", "--max-kpa-per-s", "-1"],
            "--max-kpa-per-s -1",
        ),
        (vec!["--mock", "--feedback", "fb.csv"], "needs --rate-hz"),
    ] {
        let mut a = vec!["follow"];
        a.extend(args);
        a.push(f.to_str().unwrap());
        let o = ancf(&a);
        assert!(!o.status.success());
        let err = stderr(&o);
        assert!(err.contains(needle), "{a:?}: {err}");
        assert_eq!(
            err.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn the_twin_closes_the_loop_in_virtual_time() {
    let mut text = String::from("x_m,y_m\n");
    for _ in 0..3 {
        for l in &targets("circle")[1..] {
            text.push_str(l);
            text.push('\n');
        }
    }
    let f = write_scratch("circle3.csv", &text);
    let twin_robot = twin_robot();
    let run = |extra: &[&str]| {
        let mut a = vec!["follow", "--mock", "--twin", &twin_robot[..]];
        a.extend(extra);
        a.push(f.to_str().unwrap());
        let t0 = Instant::now();
        let o = ancf(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        (stdout(&o), stderr(&o), t0.elapsed())
    };
    let (ff, ff_err, took) = run(&[]);
    assert!(
        took < Duration::from_secs(5),
        "virtual time: 11.4 s of targets in {took:?}"
    );
    assert!(ff_err.contains("11.40 s"), "{ff_err}");
    let (fb, fb_err, _) = run(&["--feedback", "twin"]);
    let header = "x_m,y_m,payload_kg,p1_kpa,p2_kpa,m1_n_m,m2_n_m,status,iterations,solve_us,send_us,measured_x_m,measured_y_m";
    assert_eq!(ff.lines().next().unwrap(), header);
    assert_eq!(fb.lines().count(), 115);
    // The measured tip against the target, last lap: feedforward misses, feedback hits.
    let err = |csv: &str| -> f64 {
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1 + 76)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                [0, 1, 11, 12]
                    .iter()
                    .map(|&i| f[i].parse().unwrap())
                    .collect()
            })
            .collect();
        rows.iter()
            .map(|r| (r[0] - r[2]).hypot(r[1] - r[3]))
            .sum::<f64>()
            / rows.len() as f64
    };
    assert!(err(&ff) > 0.01, "{}", err(&ff));
    assert!(err(&fb) < 0.5e-3, "{}", err(&fb));
    assert!(
        fb_err.contains("feedback   ") && fb_err.contains("0 held"),
        "{fb_err}"
    );
    // The chamber-switch dead time: 0 is the default, bit for bit; 100 ms (section 1 changes
    // chamber twice a lap) costs accuracy; a negative one is refused in one line.
    // (Every column but the timings.)
    let untimed = |csv: &str| -> Vec<String> {
        csv.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.drain(9..11);
                f.join(",")
            })
            .collect()
    };
    let (sw0, _, _) = run(&["--feedback", "twin", "--twin-switch-ms", "0"]);
    assert!(
        untimed(&sw0) == untimed(&fb),
        "a zero dead time changed the run"
    );
    let (sw, _, _) = run(&["--feedback", "twin", "--twin-switch-ms", "100"]);
    assert_eq!(sw.lines().count(), 115);
    assert!(err(&sw) > err(&fb), "{} <= {}", err(&sw), err(&fb));
    let mut a = vec!["follow", "--mock", "--twin", &twin_robot[..]];
    a.extend(["--twin-switch-ms", "-5", f.to_str().unwrap()]);
    let o = ancf(&a);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--twin-switch-ms: -5 ms"), "{e}");
    assert_eq!(
        e.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{e}"
    );
}

#[test]
fn on_a_port_heartbeats_keep_it_armed_and_sigterm_vents() {
    let vd = VirtualDevice::spawn(DeviceConfig::default()).unwrap();
    let port = vd.path().to_string();
    let mut live = spawn(&["--port", &port, "--boot-wait-ms", "0", "-"]);
    live.send("x_m,y_m");
    live.send("0.08,-0.27");
    let _header = live.answer();
    let row = live.answer();
    // The default ramp (200 kPa/s) took the wire there, not one step.
    let p1: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
    let accepted = vd.state().recorder.accepted.clone();
    assert!(
        accepted.len() > 3,
        "ramped over several sends: {}",
        accepted.len()
    );
    let first = accepted[0].1;
    assert!(
        f64::from(first.as_slice()[0].unsigned_abs()) / 10.0 <= 2.1,
        "{first:?}"
    );
    assert!((f64::from(vd.state().device.target_hpa(0)) / 10.0 - p1).abs() <= 0.05);
    // Waiting for input, past the board's 500 ms watchdog: still armed.
    std::thread::sleep(Duration::from_millis(900));
    assert!(vd.state().device.armed());
    assert!(vd.state().device.target_hpa(0) != 0);
    let s = Command::new("kill")
        .args(["-TERM", &live.child.id().to_string()])
        .status()
        .unwrap();
    assert!(s.success());
    let t0 = Instant::now();
    // Input stays open: the signal alone must end the run.
    while live.child.try_wait().unwrap().is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(2),
            "SIGTERM ends the run"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let (ok, err) = live.finish();
    assert!(!ok && err.contains("interrupted"), "{err}");
    assert!(err.contains("the rig was vented"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(2));
    let st = vd.state();
    assert_eq!((st.device.target_hpa(0), st.device.target_hpa(1)), (0, 0));
    assert!(
        st.device.armed(),
        "vented by the command, not by the watchdog"
    );
}

#[test]
fn a_board_that_stops_answering_ends_the_run() {
    // The mock board hangs at its 6th write (the handshake is the first): the run stops
    // with one error line within the retry bound, and the board's own watchdog is the
    // last resort (the vent cannot be acknowledged by a hung board).
    let t0 = Instant::now();
    let o = ancf(&[
        "follow",
        "--mock",
        "--mock-faults",
        "hang-at=6",
        "--reply-timeout-ms",
        "50",
        &trajectory("S"),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{err}"
    );
    assert!(err.contains("rig:") && err.contains("vent"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    assert!(stdout(&o).lines().count() < 8, "stopped at the failure");
}

#[test]
fn measurements_from_a_file_correct_and_show() {
    // A "mocap" file: the measurements of target 0 say the tip is 2 mm right of it, so the
    // feedback moves the command; rows carry the last measurement.
    let mut fb = String::from("index,x_m,y_m\n");
    for _ in 0..5 {
        fb.push_str("0,0.082,-0.27\n");
    }
    fb.push_str(r#"{"index":1,"x_m":0.0801,"y_m":-0.2699}"#);
    fb.push('\n');
    let fb = write_scratch("mocap.csv", &fb);
    let t = write_scratch("two.csv", "x_m,y_m\n0.08,-0.27\n0.08,-0.27\n");
    let args = [
        "--mock",
        "--rate-hz",
        "20",
        "--feedback",
        fb.to_str().unwrap(),
    ];
    let mut a = vec!["follow"];
    a.extend(args);
    a.push(t.to_str().unwrap());
    let o = ancf(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let rows: Vec<Vec<&str>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][11], "0.0801", "the last measurement shown: {out}");
    // Read at once, the backlog is one correction, not five.
    assert!(
        stderr(&o).contains("feedback   1 correction,"),
        "{}",
        stderr(&o)
    );
    // The corrected command differs from the feedforward one.
    let ff = ancf(&["follow", "--mock", t.to_str().unwrap()]);
    let ff_p1 = stdout(&ff)
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .to_string();
    assert_ne!(rows[0][3], ff_p1);
    // A malformed measurement is an error naming its line, and the rig is vented.
    let bad = write_scratch("mocap-bad.csv", "0,0.08\n");
    let o = ancf(&[
        "follow",
        "--mock",
        "--rate-hz",
        "20",
        "--feedback",
        bad.to_str().unwrap(),
        t.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("mocap-bad.csv:1: 2 fields"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("the rig was vented"), "{}", stderr(&o));
}

#[test]
fn targets_from_a_fifo_one_at_a_time() {
    let fifo = common::scratch("targets.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let live = spawn(&["--mock", "--json", fifo.to_str().unwrap()]);
    // Opening for writing blocks until follow opens it for reading.
    let mut w = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
    for (i, x) in [0.08, 0.081, 0.082].iter().enumerate() {
        writeln!(w, r#"{{"x_m":{x},"y_m":-0.27}}"#).unwrap();
        w.flush().unwrap();
        let v: serde_json::Value = serde_json::from_str(&live.answer()).unwrap();
        assert_eq!(v["x_m"].as_f64(), Some(*x), "answer {i}");
        assert_eq!(v["status"], "ok");
    }
    drop(w); // end of input
    let (ok, err) = live.finish();
    assert!(ok, "{err}");
    assert!(
        err.contains("3 targets") && err.contains("every setpoint 0"),
        "{err}"
    );
    let _ = std::fs::remove_file(&fifo);
}
