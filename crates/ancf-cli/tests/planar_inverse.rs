//! `ancf inverse` on planar robots: round trips through the independent forward command
//! (targets made by `ancf forward` at known pressures; the inverse's pressures put
//! `ancf forward`'s tip back on the target, and `--all` finds the pressures that made it),
//! the JSON keys of Python's `InverseResult`, and one-line refusals naming the dimensions.

mod common;
use common::{ancf, example, json, stderr, stdout};

/// `ancf forward --json` at these pressures: the tip `(x, y, angle)`.
fn forward_tip(extra: &[&str], p: &[f64]) -> [f64; 3] {
    let list = p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let flag = format!("--pressures-kpa={list}");
    let mut args = vec!["forward", flag.as_str(), "--json"];
    args.extend_from_slice(extra);
    let v = json(&args);
    let t = &v["tip"];
    [
        t["x_m"].as_f64().unwrap(),
        t["y_m"].as_f64().unwrap(),
        t["angle_rad"].as_f64().unwrap(),
    ]
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn round_trip_through_forward_two_sections() {
    // Payload and a tilted base, as the rig may be; pressures well inside the limits.
    let setup = ["--payload-kg", "0.02", "--base-angle-deg", "-60"];
    for p in [[80.0, -60.0], [-40.0, 120.0], [150.0, 30.0]] {
        let t = forward_tip(&setup, &p);
        let target = format!("--target-m={},{}", t[0], t[1]);
        let mut args = vec!["inverse", target.as_str(), "--json"];
        args.extend_from_slice(&setup);
        let v = json(&args);
        assert_eq!(v["dimensions"], 2);
        assert_eq!(v["base_angle_deg"], -60.0);
        assert_eq!(v["payload_kg"], 0.02);
        assert_eq!(v["stable"], true);
        let q = floats(&v["pressures_kpa"]);
        assert_eq!(q.len(), 2);
        assert!(q.iter().all(|x| x.abs() <= 200.0), "{q:?}");
        let reported = floats(&v["tip_m"]);
        assert!((reported[0] - t[0]).hypot(reported[1] - t[1]) < 1e-9);
        // Independent: the forward command, from rest, at the inverse's pressures.
        let again = forward_tip(&setup, &q);
        assert!(
            (again[0] - t[0]).hypot(again[1] - t[1]) < 1e-7,
            "{p:?}: forward at {q:?} gives {again:?}, target {t:?}"
        );
        // The pressures that made the target are among all the solutions.
        args.push("--all");
        let all = json(&args);
        let sols = all["solutions"].as_array().unwrap();
        assert!(!sols.is_empty());
        assert_eq!(
            floats(&sols[0]["pressures_kpa"]),
            q,
            "the first is the default"
        );
        let found = sols.iter().any(|s| {
            let r = floats(&s["pressures_kpa"]);
            (r[0] - p[0]).abs() < 1e-3 && (r[1] - p[1]).abs() < 1e-3
        });
        assert!(found, "{p:?} not among {sols:?}");
    }
}

#[test]
fn three_sections_take_the_tip_angle_too() {
    let robot = example("robots/three-section.toml");
    let setup = ["--robot", robot.as_str()];
    let p = [50.0, -40.0, 30.0];
    let t = forward_tip(&setup, &p);
    let target = format!("--target-m={},{}", t[0], t[1]);
    let angle = format!("--target-angle-rad={}", t[2]);
    let v = json(&["inverse", "--robot", &robot, &target, &angle, "--json"]);
    let q = floats(&v["pressures_kpa"]);
    assert_eq!(q.len(), 3);
    let again = forward_tip(&setup, &q);
    assert!(
        (again[0] - t[0]).hypot(again[1] - t[1]) < 1e-7,
        "{again:?} vs {t:?}"
    );
    assert!((again[2] - t[2]).abs() < 1e-6, "{again:?} vs {t:?}");
    // The text report says what was solved.
    let o = ancf(&["inverse", "--robot", &robot, &target, &angle]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("planar, 3 sections"), "{text}");
    assert!(
        text.contains("kPa (signed: + chamber 1, - chamber 2)"),
        "{text}"
    );
}

#[test]
fn json_keys_are_the_python_results() {
    let v = json(&["inverse", "--target-m=0.05,-0.28", "--json"]);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = [
        "dimensions",
        "pressures_kpa",
        "torques_n_m",
        "tip_m",
        "tip_angle_rad",
        "nodes",
        "payload_kg",
        "base_angle_deg",
        "iterations",
        "residual",
        "stable",
        "solve_time_s",
    ];
    want.sort_unstable();
    assert_eq!(keys, want);
    // The base node is the clamp, exactly (hanging down).
    assert_eq!(floats(&v["nodes"][0]), [0.0, 0.0, 0.0, -1.0]);
}

#[test]
fn refusals_are_one_line_and_name_the_dimensions() {
    let spatial = example("robots/spatial-three-chamber.toml");
    let three = example("robots/three-section.toml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["inverse", "--target-m=0.05,-0.28,0"],
            "3 values given; this robot is planar (dimensions = 2): its target is x,y in m",
        ),
        (
            vec!["inverse", "--robot", &spatial, "--target-m=0.05,-0.28"],
            "2 values given; a spatial target is x,y,z in m (this robot has dimensions = 3)",
        ),
        (
            vec!["inverse", "--target-m=0.05"],
            "1 values given; this robot is planar (dimensions = 2)",
        ),
        (
            vec!["inverse", "--target-m=0.05,nan"],
            "--target-m: the target must be finite",
        ),
        (
            vec!["inverse", "--target-m=0.05,-0.28", "--target-angle-rad=0.1"],
            "a 2-section robot takes tip positions only",
        ),
        (
            vec!["inverse", "--robot", &three, "--target-m=0.05,-0.4"],
            "give --target-angle-rad",
        ),
        (
            vec!["inverse", "--target-m=0.05,-0.28", "--payload-kg=-1"],
            "payload",
        ),
        (vec!["inverse", "--target-m=0.5,0.5"], "unreachable"),
        (
            vec![
                "inverse",
                "--robot",
                &spatial,
                "--target-m=0.01,0,-0.29",
                "--all",
            ],
            "--all are for planar robots",
        ),
    ];
    for (args, want) in cases {
        let o = ancf(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(stdout(&o).is_empty(), "{args:?}");
    }
}
