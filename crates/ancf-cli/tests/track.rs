//! `ancf track` and `ancf replay` as a user runs them: the shipped trajectories solve on one
//! branch at 0 g and 30 g and their pressures reproduce the targets through the forward model
//! (cold, point by point, and warm, as a sequence); bad files give one-line errors naming the
//! line; unreachable targets and branch jumps are reported, never hidden.

use std::path::{Path, PathBuf};
use std::process::Output;

use ancf_core::{Robot, Solver, DEFAULT_NODE_CAPACITY};
use ancf_report::csv::Table;

mod common;
use common::{ancf, scratch, stderr, stdout, write_scratch};

/// Tip tolerance of the round trips, m.
const ROUND_TRIP_M: f64 = 1e-6;
const SHIPPED: [&str; 5] = ["S", "J", "T", "U", "circle"];
const PAYLOADS: [f64; 2] = [0.0, 0.03];

fn write(name: &str, text: &str) -> PathBuf {
    write_scratch(name, text)
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/trajectories")
        .join(format!("{name}.csv"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_str(&stdout(o)).unwrap_or_else(|e| panic!("not JSON ({e}): {}", stdout(o)))
}

/// Fails with one `error:` line on stderr that mentions each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) {
    let o = ancf(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded:\n{}", stdout(&o));
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err:?}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} does not mention {n:?}");
    }
}

/// A parsed CSV written by the binary.
fn table(path: &Path) -> Table {
    Table::read(path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()))
}

fn field<'a>(t: &'a Table, row: usize, col: &str) -> &'a str {
    let c = t.column(col).unwrap_or_else(|| panic!("no column {col}"));
    &t.rows[row].fields[c]
}

fn num(t: &Table, row: usize, col: &str) -> f64 {
    field(t, row, col)
        .parse()
        .unwrap_or_else(|_| panic!("{col} of row {row}: {:?}", field(t, row, col)))
}

/// Cold forward solves (from rest, through the library) of every row's pressures give its
/// target.
fn assert_cold_round_trip(robot: &Robot<f64>, t: &Table, what: &str) {
    let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(robot).unwrap();
    let sections = robot.sections().len();
    for row in 0..t.rows.len() {
        let pa: Vec<f64> = (1..=sections)
            .map(|i| num(t, row, &format!("p{i}_kpa")) * 1e3)
            .collect();
        let load = robot
            .load_from_pressures_pa(&pa)
            .unwrap()
            .with_payload_kg(num(t, row, "payload_kg"));
        let sol = solver.solve(&load).unwrap();
        let tip = sol.tip();
        let err = (tip.x_m - num(t, row, "x_m")).hypot(tip.y_m - num(t, row, "y_m"));
        assert!(
            err < ROUND_TRIP_M && sol.stable && sol.snap_throughs == 0,
            "{what}: row {row}: cold forward solve misses the target by {err:e} m"
        );
    }
}

/// `replay` of a pressure file reproduces its targets (warm-started sequence).
fn assert_replay_round_trip(pressures: &Path, what: &str, extra: &[&str]) {
    let mut args = vec!["replay", s(pressures), "--json"];
    args.extend_from_slice(extra);
    let o = ancf(&args);
    assert!(o.status.success(), "{what}: replay: {}", stderr(&o));
    let v = json(&o);
    let points = v["points"].as_array().unwrap();
    assert!(!points.is_empty());
    for p in points {
        assert_eq!(p["status"], "ok", "{what}: {p}");
        let err_m = p["error_mm"].as_f64().unwrap() / 1e3;
        assert!(
            err_m < ROUND_TRIP_M,
            "{what}: replay misses line {} by {err_m:e} m",
            p["line"]
        );
    }
    assert_eq!(v["summary"]["snap_throughs"], 0, "{what}");
}

#[test]
fn shipped_trajectories_solve_on_one_branch_and_round_trip() {
    let robot = Robot::<f64>::paper();
    for name in SHIPPED {
        let traj = shipped(name);
        let text = std::fs::read_to_string(&traj).unwrap();
        assert!(text.starts_with("# "), "{name}: no comment header");
        assert!(text.contains("0 g and 30 g"), "{name}: payloads not stated");
        let targets = Table::read(&traj).unwrap();
        assert_eq!(targets.rows.len(), 38, "{name}: the paper's 38 points");
        for m in PAYLOADS {
            let what = format!("{name}.csv at {} g", m * 1e3);
            let out = scratch(&format!("{name}-{m}.csv"));
            let o = ancf(&[
                "track",
                s(&traj),
                "--payload-kg",
                &m.to_string(),
                "-o",
                s(&out),
            ]);
            assert!(o.status.success(), "{what}: {}", stderr(&o));
            assert_eq!(stderr(&o), "", "{what}: no warnings expected");
            assert!(stdout(&o).contains("38 ok, 0 branch jumps, 0 unreachable"));
            let t = table(&out);
            assert_eq!(t.rows.len(), 38);
            for row in 0..t.rows.len() {
                assert_eq!(field(&t, row, "status"), "ok", "{what}: row {row}");
                assert_eq!(num(&t, row, "payload_kg"), m);
                // The targets are echoed exactly.
                assert_eq!(num(&t, row, "x_m"), num(&targets, row, "x_m"));
                assert_eq!(num(&t, row, "y_m"), num(&targets, row, "y_m"));
            }
            assert_cold_round_trip(&robot, &t, &what);
            assert_replay_round_trip(&out, &what, &[]);
        }
    }
}

#[test]
fn shipped_closed_paths_are_closed_and_uniform() {
    let t = Table::read(&shipped("circle")).unwrap();
    let n = t.rows.len();
    assert_eq!(num(&t, 0, "x_m"), num(&t, n - 1, "x_m"));
    assert_eq!(num(&t, 0, "y_m"), num(&t, n - 1, "y_m"));
    for name in SHIPPED {
        let t = Table::read(&shipped(name)).unwrap();
        let steps: Vec<f64> = (1..t.rows.len())
            .map(|i| {
                (num(&t, i, "x_m") - num(&t, i - 1, "x_m"))
                    .hypot(num(&t, i, "y_m") - num(&t, i - 1, "y_m"))
            })
            .collect();
        let longest = steps.iter().copied().fold(0.0, f64::max);
        // Uniform along the stroke: no step is longer than the arc-length spacing (chords
        // at corners and reversals are shorter), and most are that long.
        let close = steps.iter().filter(|d| **d > 0.97 * longest).count();
        assert!(close * 10 >= steps.len() * 8, "{name}: {steps:?}");
    }
}

#[test]
fn csv_goes_to_stdout_and_the_summary_to_stderr() {
    let o = ancf(&["track", s(&shipped("T"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    // After the `# ancf track:` line.
    assert!(
        out.starts_with("# ancf track: ")
            && out.contains("\nx_m,y_m,payload_kg,p1_kpa,p2_kpa,m1_n_m,m2_n_m,status,iterations\n"),
        "{out}"
    );
    assert_eq!(out.lines().count(), 40);
    assert!(stderr(&o).contains("38 ok, 0 branch jumps, 0 unreachable"));
    assert!(stderr(&o).contains("max |P|"));
}

#[test]
fn json_has_the_documented_keys() {
    let o = ancf(&["track", s(&shipped("S")), "--payload-kg", "0.03", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 38);
    for p in points {
        for k in [
            "target_m",
            "pressures_kpa",
            "torques_n_m",
            "status",
            "iterations",
        ] {
            assert!(p.get(k).is_some(), "missing {k}: {p}");
        }
        assert_eq!(p["target_m"].as_array().unwrap().len(), 2);
        assert_eq!(p["pressures_kpa"].as_array().unwrap().len(), 2);
        assert_eq!(p["torques_n_m"].as_array().unwrap().len(), 2);
        assert_eq!(p["status"], "ok");
        assert!(p["iterations"].as_u64().unwrap() > 0);
    }
    let sm = &v["summary"];
    for k in [
        "points",
        "unreachable",
        "branch_jumps",
        "max_abs_pressure_kpa",
        "mean_solve_us",
        "max_solve_us",
        "total_ms",
    ] {
        assert!(sm.get(k).is_some(), "summary misses {k}: {sm}");
    }
    assert_eq!(sm["points"], 38);
    assert_eq!(sm["unreachable"], 0);
    assert_eq!(sm["branch_jumps"], 0);
    let max_p = sm["max_abs_pressure_kpa"].as_f64().unwrap();
    assert!(max_p > 0.0 && max_p <= 200.0);
    let (mean, max) = (
        sm["mean_solve_us"].as_f64().unwrap(),
        sm["max_solve_us"].as_f64().unwrap(),
    );
    assert!(mean > 0.0 && mean <= max);
}

#[test]
fn malformed_trajectories_name_the_line() {
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "x_m,y_m\n0.05,-0.27\n# fine\n\n0.05,-0.27\n0.05,-0.27\n0.05,abc\n",
            "nan.csv",
            &[":7: y_m: \"abc\" is not a number"],
        ),
        (
            "x_m,y_m\n0.05,NaN\n",
            "nan2.csv",
            &[":2: y_m", "not a finite number"],
        ),
        (
            "x_m,z\n0.05,-0.27\n",
            "col.csv",
            &[":1: header: missing column \"y_m\""],
        ),
        (
            "x_m,y_m\n0.05,-0.27,3\n",
            "extra.csv",
            &[":2: 3 fields", "2 columns"],
        ),
        ("x_m,y_m\n0.05\n", "short.csv", &[":2: 1 field, but"]),
        (
            "# c\nx_m,y_m,payload_kg\n0.05,-0.27,-0.01\n",
            "neg.csv",
            &[":3: payload_kg", "negative"],
        ),
        ("x_m,y_m\n", "empty.csv", &["no points"]),
        (
            "x_m,y_m\n0.05,\n",
            "missing.csv",
            &[":2: y_m: missing value"],
        ),
        (
            "x_m,y_m,angle_deg\n0.05,-0.27,-90\n",
            "angle.csv",
            &[":1:", "angle_deg", "2-section robot"],
        ),
    ];
    for (text, name, needles) in cases {
        let p = write(name, text);
        let mut all: Vec<&str> = vec![s(&p)];
        all.extend_from_slice(needles);
        assert_fails(&["track", s(&p)], &all);
    }
    assert_fails(
        &["track", s(&scratch("does-not-exist.csv"))],
        &["cannot read", "does-not-exist.csv"],
    );
    assert_fails(
        &["track", s(&shipped("T")), "--payload-kg", "-1"],
        &["--payload-kg"],
    );
}

#[test]
fn unreachable_targets_are_listed_and_can_be_allowed() {
    let p = write(
        "unreachable.csv",
        "x_m,y_m\n0.08,-0.27\n0.5,0.5\n0.081,-0.27\n",
    );
    let o = ancf(&["track", s(&p)]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains(":3: target (0.5, 0.5) m: unreachable"),
        "{err}"
    );
    assert!(err.lines().last().unwrap().starts_with("error: "), "{err}");
    assert!(err.contains("1 of 3 points unreachable (line 3;"), "{err}");
    assert!(err.contains("--allow-unreachable"), "{err}");

    let out = scratch("unreachable-out.csv");
    let o = ancf(&["track", s(&p), "--allow-unreachable", "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = table(&out);
    assert_eq!(t.rows.len(), 3);
    assert_eq!(field(&t, 0, "status"), "ok");
    assert!(field(&t, 1, "status").starts_with("unreachable: "));
    for col in ["p1_kpa", "p2_kpa", "m1_n_m", "m2_n_m", "iterations"] {
        assert_eq!(field(&t, 1, col), "", "{col}");
    }
    // The point after starts cold again and is fine.
    assert_eq!(field(&t, 2, "status"), "ok");

    let o = ancf(&["track", s(&p), "--allow-unreachable", "--json"]);
    assert!(o.status.success());
    let v = json(&o);
    assert!(v["points"][1]["pressures_kpa"].is_null());
    assert!(v["points"][1]["torques_n_m"].is_null());
    assert_eq!(v["summary"]["unreachable"], 1);

    // replay skips the row, says so, and goes on.
    let o = ancf(&["replay", s(&out), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        // Line 4: after the `# ancf track:` line and the header.
        stderr(&o).contains(":4: skipped: unreachable"),
        "{}",
        stderr(&o)
    );
    let v = json(&o);
    assert!(v["points"][1]["tip_m"].is_null());
    assert_eq!(v["points"][2]["status"], "ok");
    assert_eq!(v["summary"]["skipped"], 1);
}

/// A 3 cm circle at (0.08, −0.27) m does not fit at 30 g: its lower arc is below the
/// workspace's edge (y ≈ −0.2925 m at x = 0.08 m), where the branch folds. That must fail
/// loudly, with nothing solved off the branch in silence.
#[test]
fn a_circle_too_large_at_30_g_is_not_tracked_silently() {
    let mut text = String::from("# 3 cm circle\nx_m,y_m\n");
    for k in 0..38 {
        let a = 2.0 * std::f64::consts::PI * k as f64 / 37.0;
        text.push_str(&format!(
            "{},{}\n",
            0.08 + 0.03 * a.cos(),
            -0.27 + 0.03 * a.sin()
        ));
    }
    let p = write("circle3.csv", &text);
    let out = scratch("circle3-out.csv");
    let o = ancf(&["track", s(&p), "--payload-kg", "0.03", "-o", s(&out)]);
    assert!(!o.status.success(), "the 3 cm circle tracked at 30 g");
    let err = stderr(&o);
    assert!(err.contains("unreachable"), "{err}");
    let t = table(&out);
    let mut bad = 0;
    for row in 0..t.rows.len() {
        let status = field(&t, row, "status");
        if status != "ok" {
            bad += 1;
            // Every point that is not ok is named on stderr (by its line in the input,
            // after the comment and the header).
            let line = row + 3;
            assert!(
                err.contains(&format!("circle3.csv:{line}: ")),
                "{line}: {err}"
            );
        }
    }
    assert!(bad > 0);
    // With --allow-unreachable it passes: the rest of the circle is on one branch.
    let o = ancf(&[
        "track",
        s(&p),
        "--payload-kg",
        "0.03",
        "--allow-unreachable",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&o)["summary"]["branch_jumps"], 0);
}

/// Going up at x = 0.04 m at 30 g, the branch the first point picks needs more than 200 kPa
/// at y = −0.25 m, where another branch still reaches: a branch jump, reported.
#[test]
fn branch_jumps_are_reported_and_can_be_allowed() {
    let mut text = String::from("x_m,y_m\n");
    for i in 0..11 {
        text.push_str(&format!("0.04,{:.4}\n", -0.30 + 0.005 * i as f64));
    }
    let p = write("jump.csv", &text);
    let o = ancf(&["track", s(&p), "--payload-kg", "0.03"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("jump.csv:12: target (0.04, -0.25) m: branch jump"),
        "{err}"
    );
    assert!(err.contains("--allow-branch-jumps"), "{err}");

    let out = scratch("jump-out.csv");
    let o = ancf(&[
        "track",
        s(&p),
        "--payload-kg",
        "0.03",
        "--allow-branch-jumps",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("branch jump"));
    let t = table(&out);
    let last = t.rows.len() - 1;
    assert_eq!(field(&t, last, "status"), "branch-jump");
    assert!(field(&t, last, "p1_kpa").parse::<f64>().is_ok());
    // Before the jump section 1 bends one way, after it the other.
    assert!(num(&t, last - 1, "p1_kpa") * num(&t, last, "p1_kpa") < 0.0);
    assert_cold_round_trip(&Robot::paper(), &t, "branch jump");

    let o = ancf(&[
        "track",
        s(&p),
        "--payload-kg",
        "0.03",
        "--allow-branch-jumps",
        "--json",
    ]);
    let v = json(&o);
    assert_eq!(v["summary"]["branch_jumps"], 1);
    assert_eq!(v["points"][10]["status"], "branch-jump");
    assert!(v["points"][10]["note"]
        .as_str()
        .unwrap()
        .contains("200.0 kPa"));
}

#[test]
fn per_point_payload_changes_along_the_path() {
    // The T, its second half carrying 30 g (picked up at the middle of the bar).
    let src = Table::read(&shipped("T")).unwrap();
    let mut text = String::from("x_m,y_m,payload_kg\n");
    for r in 0..src.rows.len() {
        let m = if r < 19 { "" } else { "0.03" };
        text.push_str(&format!(
            "{},{},{m}\n",
            field(&src, r, "x_m"),
            field(&src, r, "y_m")
        ));
    }
    let p = write("payload.csv", &text);
    let out = scratch("payload-out.csv");
    // `-o` receives what would go to stdout: the CSV here, the JSON with --json.
    let o = ancf(&["track", s(&p), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ancf(&["track", s(&p), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["summary"]["branch_jumps"], 0);
    let t = table(&out);
    assert_eq!(num(&t, 0, "payload_kg"), 0.0);
    assert_eq!(num(&t, 37, "payload_kg"), 0.03);
    assert_cold_round_trip(&Robot::paper(), &t, "payload change");
    assert_replay_round_trip(&out, "payload change", &[]);
}

#[test]
fn replay_reports_the_path_and_refuses_bad_pressures() {
    let out = scratch("replay-T.csv");
    let o = ancf(&["track", s(&shipped("T")), "-o", s(&out)]);
    assert!(o.status.success());
    // CSV on stdout, summary on stderr.
    let o = ancf(&["replay", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.starts_with("x_m,y_m,angle_rad,target_x_m,target_y_m,error_mm,status,iterations\n")
    );
    assert_eq!(text.lines().count(), 39);
    assert!(stderr(&o).contains("38 solved"));

    // Any CSV with p1_kpa, p2_kpa; no targets.
    let plain = write("plain.csv", "p1_kpa,p2_kpa\n100,-50\n101,-50\n");
    let o = ancf(&["replay", s(&plain), "--payload-kg", "0.03"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("x_m,y_m,angle_rad,status,iterations\n"));

    let over = write("over.csv", "p1_kpa,p2_kpa\n100,-50\n250,-50\n");
    assert_fails(
        &["replay", s(&over)],
        &["over.csv:3", "section 1", "250 kPa", "200 kPa"],
    );
    let missing = write("missing-p.csv", "p1_kpa\n100\n");
    assert_fails(
        &["replay", s(&missing)],
        &["missing-p.csv:1", "missing column \"p2_kpa\""],
    );
    let half = write("half.csv", "p1_kpa,p2_kpa\n100,\n");
    assert_fails(&["replay", s(&half)], &["half.csv:2", "p2_kpa"]);
    let three = write("three.csv", "p1_kpa,p2_kpa,p3_kpa\n1,2,3\n");
    assert_fails(
        &["replay", s(&three)],
        &["three.csv:1", "p3_kpa", "2 sections"],
    );
}

#[test]
fn svg_is_written() {
    let svg = scratch("T.svg");
    let o = ancf(&["track", s(&shipped("T")), "--json", "--svg", s(&svg)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for needle in ["targets", "predicted tip", "section 1", "base plate"] {
        assert!(text.contains(needle), "SVG lacks {needle:?}");
    }
}

/// A three-section robot takes a tip pose per point (`angle_deg`).
#[test]
fn three_sections_track_poses() {
    let o = ancf(&["robot", "--print-default"]);
    let mut robot_text = stdout(&o);
    let second = robot_text.find("# Section 2").unwrap();
    let third = robot_text[second..].replace("# Section 2 (next outward).", "# Section 3.");
    robot_text.push('\n');
    robot_text.push_str(&third);
    let robot_path = write("three.toml", &robot_text);
    let robot = ancf_cli::robot_file::load(&robot_path).unwrap();
    assert_eq!(robot.sections().len(), 3);
    // Targets reached by known pressures.
    let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot).unwrap();
    let mut text = String::from("x_m,y_m,angle_deg\n");
    for k in 0..5 {
        let p = [50e3 + 5e3 * k as f64, 50e3, -50e3 + 4e3 * k as f64];
        let tip = solver
            .solve(&robot.load_from_pressures_pa(&p).unwrap())
            .unwrap()
            .tip();
        text.push_str(&format!(
            "{},{},{}\n",
            tip.x_m,
            tip.y_m,
            tip.angle_rad.to_degrees()
        ));
    }
    let traj = write("three.csv", &text);
    let out = scratch("three-out.csv");
    let o = ancf(&["track", "--robot", s(&robot_path), s(&traj), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = table(&out);
    assert!(t.column("angle_deg").is_some() && t.column("p3_kpa").is_some());
    assert_cold_round_trip(&robot, &t, "three sections");
    for row in 0..t.rows.len() {
        let pa: Vec<f64> = (1..=3)
            .map(|i| num(&t, row, &format!("p{i}_kpa")) * 1e3)
            .collect();
        let tip = solver
            .solve(&robot.load_from_pressures_pa(&pa).unwrap())
            .unwrap()
            .tip();
        let want = num(&t, row, "angle_deg").to_radians();
        assert!((tip.angle_rad - want).abs() < 1e-6, "row {row}");
    }
    assert_replay_round_trip(&out, "three sections", &["--robot", s(&robot_path)]);
    // Without the angle column a 3-section trajectory is refused.
    assert_fails(
        &["track", "--robot", s(&robot_path), s(&shipped("T"))],
        &["T.csv", "missing column \"angle_deg\""],
    );
}
