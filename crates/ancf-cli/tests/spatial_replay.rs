//! `ancf replay` on spatial robot files: a spatial `ancf track` output replayed reproduces
//! its tips; every replayed tip is the independent cold `ancf forward` at the row's
//! pressures; per-row payloads, skipped rows, the stability report (the arm that tips
//! sideways), `--max-error-mm`, and one-line refusals that write nothing.

mod common;
use common::{ancf, json, scratch, stderr, stdout, vec3, write_scratch};

fn robot() -> String {
    common::example("robots/spatial-three-chamber.toml")
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// `ancf forward --json` (cold, from rest) at these pressures and payload: the tip.
fn forward_tip(robot: &str, p: &[f64], payload_kg: f64) -> [f64; 3] {
    let list = p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let v = json(&[
        "forward",
        "--robot",
        robot,
        &format!("--pressures-kpa={list}"),
        &format!("--payload-kg={payload_kg}"),
        "--json",
    ]);
    vec3(&v["tip_m"])
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn a_track_replayed_reproduces_its_tips() {
    let tracked = scratch("spatial-replay-track.csv");
    let o = ancf(&[
        "track",
        &common::example("trajectories/spatial-circle.csv"),
        "--robot",
        &robot(),
        "--payload-kg=0.01",
        "-o",
        tracked.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&[
        "replay",
        tracked.to_str().unwrap(),
        "--robot",
        &robot(),
        "--payload-kg=0.01",
        "--max-error-mm=1e-5",
        "--json",
    ]);
    let s = &v["summary"];
    assert_eq!(s["dimensions"], 3);
    assert_eq!(
        (s["rows"].as_u64(), s["solved"].as_u64()),
        (Some(37), Some(37))
    );
    assert_eq!(s["unstable"], 0);
    assert_eq!(s["reference"], "tip_x_m,tip_y_m,tip_z_m");
    // The solver's tolerance: well under 1e-8 m from the tips track reached.
    assert!(s["max_error_mm"].as_f64().unwrap() < 1e-5, "{s}");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 37);
    // Independent of the warm start: the cold forward command at the same pressures.
    for k in [0, 9, 18, 36] {
        let row = &points[k];
        assert_eq!(row["status"], "ok");
        assert_eq!(row["stable"], true);
        let p = floats(&row["pressures_kpa"]);
        assert_eq!(p.len(), 6);
        let cold = forward_tip(&robot(), &p, 0.01);
        let tip = vec3(&row["tip_m"]);
        assert!(
            dist(cold, tip) < 1e-9,
            "row {k}: {tip:?} vs forward {cold:?}"
        );
        assert!(dist(tip, vec3(&row["reference_m"])) < 1e-8);
        let t = row["t_s"].as_f64().unwrap();
        assert!((t - 0.2 * k as f64).abs() < 1e-12, "row {k}: t_s {t}");
    }
    // The CSV: times, the replayed pose, the reference and the error, then the status.
    let out = scratch("spatial-replay-path.csv");
    let o = ancf(&[
        "replay",
        tracked.to_str().unwrap(),
        "--robot",
        &robot(),
        "--payload-kg=0.01",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("37 solved, 0 skipped, 0 failed, 0 unstable"));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,x_m,y_m,z_m,qw,qx,qy,qz,ref_x_m,ref_y_m,ref_z_m,error_mm,status,stable,negative_pivots,iterations"
    );
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 16);
        assert_eq!((f[12], f[13], f[14]), ("ok", "true", "0"), "row {k}");
        let tip = [1, 2, 3].map(|i| f[i].parse::<f64>().unwrap());
        let q = [4, 5, 6, 7].map(|i| f[i].parse::<f64>().unwrap());
        assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(
            // serde_json's float parsing may miss the last bit.
            dist(tip, vec3(&points[k]["tip_m"])) < 1e-15,
            "CSV = JSON, row {k}"
        );
    }
}

#[test]
fn payload_per_row_skipped_rows_and_targets() {
    // Hand-written: a payload column, a row track could not reach, targets only.
    let file = write_scratch(
        "spatial-replay-rows.csv",
        "p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa,payload_kg,x_m,y_m,z_m,status\n\
         100,0,0,0,50,0,0,0,0,-0.3,ok\n\
         ,,,,,,0,0.2,0,0,unreachable: far\n\
         100,0,0,0,50,0,0.03,0,0,-0.3,ok\n\
         0,120,0,40,0,0,0.03,0,0,-0.3,ok\n",
    );
    let v = json(&[
        "replay",
        file.to_str().unwrap(),
        "--robot",
        &robot(),
        "--json",
    ]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts[1]["status"], "skipped: unreachable: far");
    assert!(pts[1]["tip_m"].is_null());
    assert_eq!(v["summary"]["skipped"], 1);
    assert_eq!(v["summary"]["reference"], "x_m,y_m,z_m");
    for (k, payload) in [(0, 0.0), (2, 0.03), (3, 0.03)] {
        let p = floats(&pts[k]["pressures_kpa"]);
        assert_eq!(pts[k]["payload_kg"], payload);
        let cold = forward_tip(&robot(), &p, payload);
        assert!(dist(cold, vec3(&pts[k]["tip_m"])) < 1e-9, "row {k}");
        let e = pts[k]["error_mm"].as_f64().unwrap();
        assert!(
            (e - dist(cold, [0.0, 0.0, -0.3]) * 1e3).abs() < 1e-6,
            "row {k}"
        );
    }
    // The targets are far from these tips: --max-error-mm fails after writing the path.
    let out = scratch("spatial-replay-beyond.csv");
    let o = ancf(&[
        "replay",
        file.to_str().unwrap(),
        "--robot",
        &robot(),
        "--max-error-mm=1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.lines()
            .last()
            .unwrap()
            .contains("3 rows beyond --max-error-mm 1 (first: line 2"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 5);
}

#[test]
fn the_arm_that_tips_sideways_is_reported_unstable() {
    let text = std::fs::read_to_string(robot()).unwrap().replace(
        "orientation_quaternion = [0.0, 1.0, 0.0, 0.0]",
        "orientation_zyx_deg = [0.0, 90.0, 0.0]",
    );
    let horizontal = write_scratch("spatial-replay-horizontal.toml", &text);
    let file = write_scratch(
        "spatial-replay-horizontal.csv",
        "p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa\n50,0,0,50,0,0\n200,0,0,200,0,0\n",
    );
    let o = ancf(&[
        "replay",
        file.to_str().unwrap(),
        "--robot",
        horizontal.to_str().unwrap(),
        "--payload-kg=0.06",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts[0]["status"], "ok");
    assert!(
        pts[1]["status"]
            .as_str()
            .unwrap()
            .starts_with("unstable: 1 unstable mode"),
        "{}",
        pts[1]
    );
    assert_eq!(
        (pts[1]["stable"].clone(), pts[1]["negative_pivots"].clone()),
        (false.into(), 1.into())
    );
    assert_eq!(v["summary"]["unstable"], 1);
    assert_eq!(v["summary"]["first_not_ok_lines"], serde_json::json!([3]));
    assert!(
        stderr(&o).contains(":3: unstable: 1 unstable mode"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_files_are_refused_in_one_line_and_nothing_is_written() {
    let head = "p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa\n";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "negative",
            format!("{head}10,0,0,0,0,0\n10,0,-5,0,0,0\n"),
            ":3: p3_kpa: -5 kPa is negative",
        ),
        (
            "above",
            format!("{head}10,0,0,0,0,0\n10,0,0,0,250,0\n"),
            ":3: p5_kpa: 250 kPa is above the limit of chamber 5 (section 2's max_pressure_kpa 200)",
        ),
        (
            "missing",
            format!("{head}10,0,,0,0,0\n"),
            ":2: p3_kpa: missing value",
        ),
        (
            "nan",
            format!("{head}10,0,nan,0,0,0\n"),
            ":2: p3_kpa: \"nan\" is not a finite number",
        ),
        (
            "extra",
            "p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa,p7_kpa\n1,1,1,1,1,1,1\n".to_string(),
            "column \"p7_kpa\", but the spatial robot has 6 chambers",
        ),
        (
            "few",
            "p1_kpa,p2_kpa\n1,1\n".to_string(),
            "missing column \"p3_kpa\"",
        ),
        (
            "payload",
            format!("# ancf track: spatial robot spatial-three-chamber.toml, payload 0.02 kg, pressures one per chamber, section by section\n{head}10,0,0,0,0,0\n"),
            "was computed for payload 0.02 kg, not 0 kg (--payload-kg)",
        ),
        (
            "planar",
            format!("# ancf track: robot=built-in robot_sha256={} base_angle_deg=-90 payload_kg=0\n{head}10,0,0,0,0,0\n", "0".repeat(64)),
            "computed by ancf track for a planar robot",
        ),
        ("empty", head.to_string(), "no rows"),
    ];
    let out = scratch("spatial-replay-refused.csv");
    for (name, text, want) in cases {
        let _ = std::fs::remove_file(&out);
        let file = write_scratch(&format!("spatial-replay-{name}.csv"), &text);
        let o = ancf(&[
            "replay",
            file.to_str().unwrap(),
            "--robot",
            &robot(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{name}: {err}"
        );
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
    let file = write_scratch("spatial-replay-ok.csv", &format!("{head}10,0,0,0,0,0\n"));
    let o = ancf(&[
        "replay",
        file.to_str().unwrap(),
        "--robot",
        &robot(),
        "--base-angle-deg=0",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--base-angle-deg is for planar robots"));
}
