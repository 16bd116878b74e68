//! `follow` against independent references: `track` on the same file (bit for bit), and the
//! digital twin's true tip (feedback on a mismatched arm: the figures of the README's
//! "Live control" section; `cargo test --release -p ancf-report --test follow -- --nocapture`
//! prints them).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ancf_report::follow::{follow, FeedbackSource, FollowRequest, FollowRow, MemoryBoard};
use ancf_report::robot::load_robot;
use ancf_report::track::{track, TrackRequest};
use ancf_report::trajectory::Trajectory;
use ancf_report::twin::{Twin, TwinOptions};
use ancf_report::{Error, Model, Names};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn request(model: Arc<Model>, feedback: FeedbackSource) -> FollowRequest {
    FollowRequest {
        model,
        robot_label: "built-in".into(),
        input_label: "-".into(),
        payload_kg: 0.0,
        rate_hz: None,
        tick_hz: 100.0,
        max_kpa_per_s: None,
        feedback,
        gain: 0.5,
        names: Names::Flags,
    }
}

fn run(req: &FollowRequest, text: &str, twin: Option<&mut Twin>) -> (Vec<FollowRow>, MemoryBoard) {
    let mut lines = text
        .lines()
        .map(str::to_string)
        .collect::<Vec<_>>()
        .into_iter();
    let mut board = MemoryBoard::default();
    let mut rows = Vec::new();
    follow(
        req,
        &mut board,
        twin,
        &mut || Ok(lines.next()),
        &mut || Ok(None),
        &mut |r| {
            rows.push(r.clone());
            Ok(())
        },
    )
    .unwrap();
    (rows, board)
}

#[test]
fn follow_gives_tracks_pressures_bit_for_bit() {
    let model = Model::new(ancf_core::Robot::paper()).unwrap();
    for name in ["S", "J", "T", "U", "circle"] {
        let path = root().join(format!("examples/trajectories/{name}.csv"));
        let text = std::fs::read_to_string(&path).unwrap();
        for payload in [0.0, 0.03] {
            let treq = TrackRequest {
                model: Model::new(ancf_core::Robot::paper()).unwrap(),
                robot_label: "built-in".into(),
                trajectory: Trajectory::parse(&text, name).unwrap(),
                payload_kg: payload,
                names: Names::Flags,
            };
            let mut expect = Vec::new();
            track::<Error>(&treq, |row| {
                expect.push(row.step.pressures_kpa().unwrap());
                Ok(())
            })
            .unwrap();
            let req = FollowRequest {
                payload_kg: payload,
                ..request(model.clone(), FeedbackSource::Off)
            };
            let (rows, board) = run(&req, &text, None);
            let got: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| r.pressures_kpa.clone().unwrap())
                .collect();
            assert_eq!(got, expect, "{name} at {payload} kg");
            // And what went on the wire is the same, once per target.
            assert_eq!(board.sent, expect, "{name} at {payload} kg");
        }
    }
}

/// The shipped circle three times over.
fn circle_laps(laps: usize) -> String {
    let text = std::fs::read_to_string(root().join("examples/trajectories/circle.csv")).unwrap();
    let t = Trajectory::parse(&text, "circle").unwrap();
    let mut o = String::from("x_m,y_m\n");
    for _ in 0..laps {
        for p in &t.points {
            o.push_str(&format!("{},{}\n", p.x_m, p.y_m));
        }
    }
    o
}

/// Mean and max tip error over the last lap, mm, against the twin's true tip.
fn last_lap(rows: &[FollowRow], lap: usize) -> (f64, f64) {
    let last = &rows[rows.len() - lap..];
    let e: Vec<f64> = last
        .iter()
        .map(|r| {
            let t = r.true_tip_m.unwrap();
            (t[0] - r.target.x_m).hypot(t[1] - r.target.y_m) * 1e3
        })
        .collect();
    (
        e.iter().sum::<f64>() / e.len() as f64,
        e.iter().cloned().fold(0.0, f64::max),
    )
}

fn twin_run(feedback: bool, noise_mm: f64, tau_s: f64) -> (f64, f64) {
    twin_run_with_gain(feedback, noise_mm, tau_s, 0.5)
}

fn twin_run_with_gain(feedback: bool, noise_mm: f64, tau_s: f64, gain: f64) -> (f64, f64) {
    let model = Model::new(ancf_core::Robot::paper()).unwrap();
    let real = load_robot(Some(&root().join("examples/robots/paper-softer.toml"))).unwrap();
    let mut twin = Twin::new(
        Model::new(real.robot).unwrap(),
        TwinOptions {
            noise_m: noise_mm * 1e-3,
            tau_s,
            seed: 13,
            ..TwinOptions::default()
        },
    )
    .unwrap();
    let fb = if feedback {
        FeedbackSource::Twin
    } else {
        FeedbackSource::Off
    };
    let text = circle_laps(3);
    let req = FollowRequest {
        gain,
        ..request(model, fb)
    };
    let (rows, _) = run(&req, &text, Some(&mut twin));
    assert_eq!(rows.len(), 114);
    assert!(rows
        .iter()
        .all(|r| r.measured_m.is_some() && r.status_label() == "ok"));
    last_lap(&rows, 38)
}

#[test]
fn feedback_on_the_twin_meets_half_a_millimetre() {
    println!("| run | τ | noise | 3rd-lap mean | 3rd-lap max |");
    println!("|---|---|---|---|---|");
    for tau in [0.0, 0.1] {
        for (fb, noise) in [(false, 0.0), (true, 0.0), (false, 0.2), (true, 0.2)] {
            let (mean, max) = twin_run(fb, noise, tau);
            let what = if fb { "feedback" } else { "feedforward" };
            println!("| {what} | {tau} s | {noise} mm | {mean:.3} mm | {max:.3} mm |");
            if fb && tau == 0.0 {
                // The target: instant regulators, with and without mocap noise.
                assert!(mean <= 0.5, "{what} τ {tau} noise {noise}: {mean} mm");
            } else if fb {
                // Through the regulators' lag the arm trails moving targets; feedback still
                // removes most of the model error.
                assert!(mean < 2.0, "{what} τ {tau} noise {noise}: {mean} mm");
            } else {
                assert!(mean > 5.0, "the mismatch should show: {mean} mm");
            }
        }
    }
}

#[test]
fn the_ramp_limits_every_step_on_the_wire() {
    // A far first target from the vented arm, then a jump across the workspace.
    let model = Model::new(ancf_core::Robot::paper()).unwrap();
    let req = FollowRequest {
        max_kpa_per_s: Some(150.0),
        rate_hz: Some(1.0),
        tick_hz: 50.0,
        ..request(model, FeedbackSource::Off)
    };
    // The jump takes more than a period: the ramp goes on into the next one.
    let text = "x_m,y_m\n0.08,-0.27\n-0.08,-0.27\n-0.08,-0.27\n";
    let (rows, board) = run(&req, text, None);
    let mut last = vec![0.0, 0.0];
    for p in &board.sent {
        for (a, b) in p.iter().zip(&last) {
            // 150 kPa/s at 50 ticks/s: 3 kPa a tick.
            assert!((a - b).abs() <= 3.0 + 1e-9, "{p:?} after {last:?}");
        }
        last = p.clone();
    }
    assert!(board.sent.len() > 50, "{}", board.sent.len());
    // The wire reached the first command within its second.
    let p0 = rows[0].pressures_kpa.clone().unwrap();
    assert!(board.sent.contains(&p0), "{p0:?}");
    assert_eq!(
        board.sent.last().unwrap(),
        rows[2].pressures_kpa.as_ref().unwrap()
    );
}

#[test]
fn external_measurements_correct_their_own_target_only() {
    assert!(external_run(0) < 0.5e-3);
    // Measurements labelled with another target are shown but do not correct.
    assert!(external_run(1000) > 5e-3);
}

/// Mean error of the measured tip over the second of two laps, with the "mocap" labelling
/// its measurements `shift` targets off.
fn external_run(shift: usize) -> f64 {
    // The "mocap" is a twin read through the external path; measurements of another index
    // are shown but do not correct.
    let model = Model::new(ancf_core::Robot::paper()).unwrap();
    let real = load_robot(Some(&root().join("examples/robots/paper-softer.toml"))).unwrap();
    let mut mocap = Twin::new(Model::new(real.robot).unwrap(), TwinOptions::default()).unwrap();
    let req = FollowRequest {
        rate_hz: Some(10.0),
        ..request(model, FeedbackSource::External)
    };
    let text = circle_laps(2);
    let mut lines = text
        .lines()
        .map(str::to_string)
        .collect::<Vec<_>>()
        .into_iter();
    let mut board = MemoryBoard::default();
    let mut rows: Vec<FollowRow> = Vec::new();
    let index = std::cell::Cell::new(0usize);
    let sent = std::cell::RefCell::new(vec![0.0; 2]);
    let mut recording = RecordingBoard {
        inner: &mut board,
        last: &sent,
    };
    let mut external = || {
        mocap.advance(0.01, &sent.borrow()).unwrap();
        Ok(Some(ancf_report::target_stream::Measurement {
            index: index.get() + shift,
            tip_m: mocap.true_tip_m(),
        }))
    };
    let mut once = true;
    let mut external = move || {
        // One measurement per tick.
        once = !once;
        if once {
            Ok(None)
        } else {
            external()
        }
    };
    follow(
        &req,
        &mut recording,
        None,
        &mut || Ok(lines.next()),
        &mut external,
        &mut |r| {
            index.set(r.index + 1);
            rows.push(r.clone());
            Ok(())
        },
    )
    .unwrap();
    let e: Vec<f64> = rows[38..]
        .iter()
        .map(|r| {
            let m = r.measured_m.unwrap();
            (m[0] - r.target.x_m).hypot(m[1] - r.target.y_m)
        })
        .collect();
    e.iter().sum::<f64>() / e.len() as f64
}

/// Passes sends on and keeps the last one for the external "mocap".
struct RecordingBoard<'a> {
    inner: &'a mut MemoryBoard,
    last: &'a std::cell::RefCell<Vec<f64>>,
}

impl ancf_report::follow::Board for RecordingBoard<'_> {
    fn send(&mut self, kpa: &[f64], accepted: &mut [f64]) -> ancf_report::Result<()> {
        self.inner.send(kpa, accepted)?;
        *self.last.borrow_mut() = accepted.to_vec();
        Ok(())
    }
    fn wait_until(&mut self, t: std::time::Duration) -> ancf_report::Result<()> {
        self.inner.wait_until(t)
    }
    fn now(&self) -> std::time::Duration {
        self.inner.now()
    }
}

#[test]
fn the_stability_bound_is_real() {
    // On this twin the largest responsiveness ratio m is between 1.33 and 2: g = 1 (g·m < 2)
    // converges, g = 1.5 (g·m > 2) does not, as the feedback module's docs predict.
    assert!(twin_run_with_gain(true, 0.0, 0.0, 1.0).0 < 0.5);
    let unstable = twin_run_with_gain(true, 0.0, 0.0, 1.5);
    assert!(unstable.0 > 5.0, "{unstable:?}");
}

/// `name` (a shipped trajectory) `laps` times over.
fn laps_of(name: &str, laps: usize) -> String {
    let path = root().join(format!("examples/trajectories/{name}.csv"));
    let t = Trajectory::parse(&std::fs::read_to_string(path).unwrap(), name).unwrap();
    let mut o = String::from("x_m,y_m\n");
    for _ in 0..laps {
        for p in &t.points {
            o.push_str(&format!("{},{}\n", p.x_m, p.y_m));
        }
    }
    o
}

/// Sign changes of any section's pressure on the wire (zeros skipped: they switch nothing).
fn sign_changes(sent: &[Vec<f64>]) -> usize {
    let mut last = [0.0f64; 8];
    let mut n = 0;
    for p in sent {
        for (l, &v) in last.iter_mut().zip(p) {
            if v != 0.0 {
                if *l != 0.0 && (v > 0.0) != (*l > 0.0) {
                    n += 1;
                }
                *l = v;
            }
        }
    }
    n
}

/// Three laps of `name` on the softer twin with a chamber-switch dead time: the rows, and
/// the sign changes the twin saw on the wire.
fn switch_run(name: &str, feedback: bool, switch_s: f64, tau_s: f64) -> (Vec<FollowRow>, usize) {
    let model = Model::new(ancf_core::Robot::paper()).unwrap();
    let real = load_robot(Some(&root().join("examples/robots/paper-softer.toml"))).unwrap();
    let mut twin = Twin::new(
        Model::new(real.robot).unwrap(),
        TwinOptions {
            tau_s,
            switch_s,
            seed: 13,
            ..TwinOptions::default()
        },
    )
    .unwrap();
    let fb = if feedback {
        FeedbackSource::Twin
    } else {
        FeedbackSource::Off
    };
    let (rows, board) = run(&request(model, fb), &laps_of(name, 3), Some(&mut twin));
    assert_eq!(rows.len(), 114);
    (rows, sign_changes(&board.sent))
}

#[test]
fn the_chamber_switch_dead_time_costs_only_where_a_sign_changes() {
    println!(
        "| trajectory | τ | switch | sign changes (3 laps) | run | 3rd-lap mean | 3rd-lap max |"
    );
    println!("|---|---|---|---|---|---|---|");
    for name in ["circle", "S"] {
        for tau in [0.0, 0.1] {
            for fb in [false, true] {
                let what = if fb { "feedback" } else { "feedforward" };
                let (base, changes0) = switch_run(name, fb, 0.0, tau);
                let (mean0, max0) = last_lap(&base, 38);
                println!("| {name} | {tau} s | 0 ms | {changes0} | {what} | {mean0:.3} mm | {max0:.3} mm |");
                for switch_ms in [50.0, 100.0, 300.0] {
                    let (rows, changes) = switch_run(name, fb, switch_ms * 1e-3, tau);
                    let (mean, max) = last_lap(&rows, 38);
                    println!("| {name} | {tau} s | {switch_ms} ms | {changes} | {what} | {mean:.3} mm | {max:.3} mm |");
                    let tips = |r: &[FollowRow]| -> Vec<[f64; 2]> {
                        r.iter().map(|r| r.true_tip_m.unwrap()).collect()
                    };
                    if changes0 == 0 {
                        // No valve ever switches: the dead time changes nothing, bit for bit.
                        assert_eq!(changes, 0);
                        assert_eq!(tips(&rows), tips(&base), "{name} {what} {switch_ms} ms");
                    } else {
                        // A section vented for the dead time drops the arm: the worst target
                        // of the lap is further off than without it.
                        assert_ne!(tips(&rows), tips(&base));
                        assert!(max > max0, "{name} {what} {switch_ms} ms: {max} <= {max0}");
                    }
                }
            }
        }
    }
    // The circle crosses zero (section 1 changes chamber twice a lap), the S does not (its
    // results above are the same with any dead time).
    assert_eq!(switch_run("circle", false, 0.0, 0.0).1, 6);
    assert_eq!(switch_run("S", true, 0.0, 0.0).1, 0);
}
