//! `ancf inverse` and `ancf track` on spatial robot files: round trips through the
//! independent forward command (`ancf forward --json` at the reported pressures puts the tip
//! on the target), the pressure limits, unreachable rows, and the refusals.

mod common;
use common::{ancf, json, scratch, stderr, stdout, vec3, write_scratch};

fn example() -> String {
    common::example("robots/spatial-three-chamber.toml")
}

fn circle() -> String {
    common::example("trajectories/spatial-circle.csv")
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The tip of `ancf forward` at these pressures (the independent forward path).
fn forward_tip(p: &[f64]) -> [f64; 3] {
    let list = p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let v = json(&[
        "forward",
        "--robot",
        &example(),
        &format!("--pressures-kpa={list}"),
        "--json",
    ]);
    vec3(&v["tip_m"])
}

fn target_flag(t: [f64; 3]) -> String {
    format!("--target-m={},{},{}", t[0], t[1], t[2])
}

#[test]
fn inverse_round_trip_through_forward() {
    // Targets made by the forward command at known pressures (two at the 200 kPa limit).
    for p in [
        [60.0, 0.0, 20.0, 0.0, 80.0, 0.0],
        [0.0, 150.0, 0.0, 40.0, 0.0, 90.0],
        [200.0, 0.0, 0.0, 200.0, 0.0, 0.0],
    ] {
        let target = forward_tip(&p);
        let v = json(&[
            "inverse",
            "--robot",
            &example(),
            &target_flag(target),
            "--json",
        ]);
        assert_eq!(v["status"], "ok");
        let q: Vec<f64> = v["pressures_kpa"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(q.len(), 6);
        for x in &q {
            assert!(
                (0.0..=200.0).contains(x),
                "pressure {x} kPa outside [0, 200]"
            );
        }
        let reported = vec3(&v["tip_m"]);
        assert!(dist(reported, target) < 1e-9, "{reported:?} vs {target:?}");
        // Independent: the forward command at the inverse's pressures.
        let again = forward_tip(&q);
        assert!(dist(again, target) < 1e-9, "{again:?} vs {target:?}");
        // Least pressure: never more criterion than the pressures that made the target.
        let crit = |v: &[f64]| v.iter().map(|x| (x / 200.0) * (x / 200.0)).sum::<f64>();
        assert!(crit(&q) <= crit(&p) + 1e-9, "{q:?} vs {p:?}");
    }
}

#[test]
fn track_circle_on_target_within_limits() {
    let out = scratch("spatial-circle-pressures.csv");
    let _ = std::fs::remove_file(&out);
    let o = ancf(&[
        "track",
        &circle(),
        "--robot",
        &example(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("37 ok, 0 unreachable, 0 failed"));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("# ancf track: spatial robot"));
    assert_eq!(
        lines.next().unwrap(),
        "t_s,x_m,y_m,z_m,p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa,tip_x_m,tip_y_m,tip_z_m,status,forward_solves"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f[13], "ok");
            f[..13].iter().map(|x| x.parse().unwrap()).collect()
        })
        .collect();
    assert_eq!(rows.len(), 37);
    // The lap closes: the last target is the first one, so are the pressures (least
    // pressure, not a saddle of the criterion).
    for (j, (a, b)) in rows[0][4..10].iter().zip(&rows[36][4..10]).enumerate() {
        assert!((a - b).abs() < 1e-6, "chamber {}", j + 1);
    }
    for (i, r) in rows.iter().enumerate() {
        let target = [r[1], r[2], r[3]];
        // The input circle itself (radius 0.04 m at z = -0.29 m).
        assert!(((r[1].hypot(r[2])) - 0.04).abs() < 1e-6 && r[3] == -0.29);
        for p in &r[4..10] {
            assert!((0.0..=200.0).contains(p), "row {i}: {p} kPa");
        }
        assert!(dist([r[10], r[11], r[12]], target) < 1e-9);
        // Continuity (the warm start): 10° of the circle moves no chamber by 15 kPa.
        if i > 0 {
            let step = (4..10).fold(0.0f64, |m, j| m.max((r[j] - rows[i - 1][j]).abs()));
            assert!(step < 15.0, "row {i}: {step} kPa step");
        }
        // Every fourth row through the independent forward command.
        if i % 4 == 0 {
            assert!(dist(forward_tip(&r[4..10]), target) < 1e-9, "row {i}");
        }
    }
}

#[test]
fn unreachable_rows_are_reported_and_fail_unless_allowed() {
    let traj = write_scratch(
        "spatial-unreachable.csv",
        "x_m,y_m,z_m\n0.02,0,-0.295\n0.3,0,0\n0.021,0,-0.295\n",
    );
    let o = ancf(&["track", traj.to_str().unwrap(), "--robot", &example()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains(":3: target (0.3, 0, 0) m: unreachable"),
        "{err}"
    );
    assert!(
        err.lines()
            .last()
            .unwrap()
            .contains("1 point of 3 not reached (lines 3)"),
        "{err}"
    );
    let csv = stdout(&o);
    let rows: Vec<&str> = csv.lines().skip(2).collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[1].ends_with(",,,,,,,,,unreachable,0"), "{}", rows[1]);
    assert!(
        rows[2].contains(",ok,"),
        "the point after is solved: {}",
        rows[2]
    );

    let v = json(&[
        "track",
        traj.to_str().unwrap(),
        "--robot",
        &example(),
        "--json",
        "--allow-unreachable",
    ]);
    assert_eq!(v["summary"]["unreachable"], 1);
    assert_eq!(v["summary"]["ok"], 2);
    assert_eq!(v["summary"]["first_not_ok_lines"][0], 3);
    assert!(v["points"][1]["pressures_kpa"].is_null());
    assert!(v["points"][1]["distance_m"].as_f64().unwrap() > 0.01);
}

#[test]
fn refusals_are_one_line_and_write_nothing() {
    let out = scratch("spatial-refused.csv");
    let _ = std::fs::remove_file(&out);
    let bad_traj = write_scratch("spatial-bad.csv", "x_m,y_m\n0.02,0\n");
    let nan_traj = write_scratch("spatial-nan.csv", "x_m,y_m,z_m\n0.02,0,nan\n");
    let circle = circle();
    let example = example();
    let outs = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "track",
                &circle,
                "--robot",
                &example,
                "--base-angle-deg=-90",
                "-o",
                outs,
            ],
            "--base-angle-deg is for planar robots",
        ),
        (
            vec![
                "track",
                bad_traj.to_str().unwrap(),
                "--robot",
                &example,
                "-o",
                outs,
            ],
            "missing column \"z_m\"",
        ),
        (
            vec![
                "track",
                nan_traj.to_str().unwrap(),
                "--robot",
                &example,
                "-o",
                outs,
            ],
            "z_m: \"nan\" is not a finite number",
        ),
        (
            vec![
                "track",
                &circle,
                "--robot",
                &example,
                "--payload-kg=-1",
                "-o",
                outs,
            ],
            "payload",
        ),
        (
            vec!["inverse", "--robot", &example, "--target-m=0.01,0"],
            "--target-m: 2 values given; a spatial target is x,y,z in m",
        ),
        (
            vec!["inverse", "--robot", &example, "--target-m=0.01,0,inf"],
            "--target-m: the target must be finite, m",
        ),
        (
            vec!["inverse", "--target-m=0.01,0,-0.29"],
            "this robot is planar (dimensions = 2): its target is x,y in m",
        ),
    ];
    for (args, want) in cases {
        let o = ancf(&args);
        assert!(!o.status.success(), "{args:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let o = ancf(&["inverse", "--robot", &example, "--target-m=0.3,0,0"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("out of reach"), "{}", stderr(&o));
}

/// The three-section example and `ancf forward --json`'s tip and tangent (`tip_rotation`'s
/// third column) at these pressures.
fn forward_pose3(p: &[f64]) -> ([f64; 3], [f64; 3]) {
    let list = p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let v = json(&[
        "forward",
        "--robot",
        &common::example("robots/spatial-three-section.toml"),
        &format!("--pressures-kpa={list}"),
        "--json",
    ]);
    let r = &v["tip_rotation"];
    let d3 = [0, 1, 2].map(|i| r[i][2].as_f64().unwrap());
    (vec3(&v["tip_m"]), d3)
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    (c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
        .sqrt()
        .atan2(dot)
        .to_degrees()
}

#[test]
fn pointing_inverse_round_trip_through_forward() {
    let robot = common::example("robots/spatial-three-section.toml");
    for p in [
        [60.0, 0.0, 20.0, 0.0, 80.0, 0.0, 0.0, 0.0, 40.0],
        [0.0, 120.0, 0.0, 40.0, 0.0, 90.0, 30.0, 0.0, 0.0],
    ] {
        let (target, dir) = forward_pose3(&p);
        // Any length: the direction is normalised.
        let flag = format!(
            "--direction={},{},{}",
            2.0 * dir[0],
            2.0 * dir[1],
            2.0 * dir[2]
        );
        let v = json(&[
            "inverse",
            "--robot",
            &robot,
            &target_flag(target),
            &flag,
            "--json",
        ]);
        assert_eq!(v["status"], "ok");
        let q: Vec<f64> = v["pressures_kpa"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(q.len(), 9);
        assert!(q.iter().all(|x| (0.0..=200.0).contains(x)), "{q:?}");
        assert!(v["direction_error_deg"].as_f64().unwrap() < 1e-7);
        let reported = vec3(&v["tip_direction"]);
        assert!(angle_deg(reported, dir) < 1e-7, "{reported:?} vs {dir:?}");
        // Independent: the forward command at the inverse's pressures.
        let (tip, d3) = forward_pose3(&q);
        assert!(dist(tip, target) < 1e-9, "{tip:?} vs {target:?}");
        assert!(angle_deg(d3, dir) < 1e-7, "{d3:?} vs {dir:?}");
    }
    // A position-only inverse has no direction keys.
    let (target, _) = forward_pose3(&[50.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let v = json(&["inverse", "--robot", &robot, &target_flag(target), "--json"]);
    assert!(v.get("tip_direction").is_none() && v.get("direction").is_none());
}

#[test]
fn pointing_track_csv_has_the_direction_columns() {
    let robot = common::example("robots/spatial-three-section.toml");
    let poses: Vec<([f64; 3], [f64; 3])> = (0..4)
        .map(|k| {
            forward_pose3(&[
                20.0 + 10.0 * k as f64,
                0.0,
                0.0,
                0.0,
                30.0,
                0.0,
                0.0,
                0.0,
                25.0,
            ])
        })
        .collect();
    let mut text = String::from("x_m,y_m,z_m,dir_x,dir_y,dir_z\n");
    for (t, d) in &poses {
        text += &format!("{},{},{},{},{},{}\n", t[0], t[1], t[2], d[0], d[1], d[2]);
    }
    let traj = write_scratch("pointing.csv", &text);
    let out = scratch("pointing-pressures.csv");
    let o = ancf(&[
        "track",
        traj.to_str().unwrap(),
        "--robot",
        &robot,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for name in ["tip_dir_x", "tip_dir_y", "tip_dir_z", "direction_error_deg"] {
        col(name);
    }
    let mut rows = 0;
    for (line, (t, d)) in lines.zip(&poses) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |name: &str| f[col(name)].parse::<f64>().unwrap();
        let p: Vec<f64> = (1..=9).map(|i| num(&format!("p{i}_kpa"))).collect();
        let tip_dir = [num("tip_dir_x"), num("tip_dir_y"), num("tip_dir_z")];
        assert!(angle_deg(tip_dir, *d) < 1e-7 && num("direction_error_deg") < 1e-7);
        let (tip, d3) = forward_pose3(&p);
        assert!(dist(tip, *t) < 1e-9 && angle_deg(d3, *d) < 1e-7, "{line}");
        rows += 1;
    }
    assert_eq!(rows, 4);
    // Two of the three direction columns, and a zero direction: one-line errors.
    for (name, text, want) in [
        (
            "pointing-two.csv",
            "x_m,y_m,z_m,dir_x,dir_y\n0,0,-0.45,0,0\n",
            "dir_x, dir_y, dir_z go together",
        ),
        (
            "pointing-zero.csv",
            "x_m,y_m,z_m,dir_x,dir_y,dir_z\n0,0,-0.45,0,0,0\n",
            "must be finite and non-zero",
        ),
    ] {
        let traj = write_scratch(name, text);
        let o = ancf(&["track", traj.to_str().unwrap(), "--robot", &robot]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(want) && e.trim().lines().count() == 1, "{e}");
    }
    let o = ancf(&[
        "inverse",
        "--robot",
        &robot,
        "--target-m=0,0,-0.45",
        "--direction=0,0,0",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--direction"),
        "{}",
        stderr(&o)
    );
    let _ = stdout(&o);
}
