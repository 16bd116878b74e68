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
    let (rows, _) = run(&request(model, fb), &text, Some(&mut twin));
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
