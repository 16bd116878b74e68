//! Runs the built `ancf` binary as a user would: output formats, the robot file round trip,
//! and one clear error line (never a panic) for each kind of bad input.

use std::path::PathBuf;

mod common;
use common::{ancf, json, scratch, stderr, stdout, write_scratch};

fn write_robot(name: &str, text: &str) -> PathBuf {
    write_scratch(name, text)
}

fn default_robot_text() -> String {
    let o = ancf(&["robot", "--print-default"]);
    assert!(o.status.success(), "{}", stderr(&o));
    stdout(&o)
}

/// Fails with exit code 1, one `error:` line on stderr mentioning each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) {
    let o = ancf(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded:\n{}", stdout(&o));
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(!err.contains("backtrace"), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err:?}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} does not mention {n:?}");
    }
}

#[test]
fn json_has_the_contract_keys() {
    let v = json(&[
        "forward",
        "--pressures-kpa=120,-80",
        "--payload-kg",
        "0.03",
        "--json",
    ]);
    for k in [
        "tip",
        "nodes",
        "torques_n_m",
        "iterations",
        "residual",
        "pressures_kpa",
        "payload_kg",
        "base_angle_deg",
        "stable",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    for k in ["x_m", "y_m", "angle_rad"] {
        assert!(v["tip"][k].is_f64(), "tip.{k}: {v}");
    }
    let nodes = v["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 9);
    assert!(nodes.iter().all(|n| n.as_array().unwrap().len() == 4));
    // The tip is the last node.
    assert_eq!(nodes[8][0], v["tip"]["x_m"]);
    assert_eq!(nodes[8][1], v["tip"]["y_m"]);
    assert_eq!(v["pressures_kpa"], serde_json::json!([120.0, -80.0]));
    assert_eq!(v["payload_kg"], 0.03);
    assert_eq!(v["base_angle_deg"], -90.0);
    assert_eq!(v["stable"], true);
    // Chamber 1 of section 1: 1.23e-6 m³ × 120 kPa; chamber 2 of section 2: 1.51e-6 × 80 kPa.
    let m = v["torques_n_m"].as_array().unwrap();
    assert!((m[0].as_f64().unwrap() - 0.1476).abs() < 1e-12);
    assert!((m[1].as_f64().unwrap() + 0.1208).abs() < 1e-12);
}

#[test]
fn unactuated_robot_hangs_straight_down() {
    let v = json(&["forward", "--pressures-kpa=0,0", "--json"]);
    let (x, y) = (
        v["tip"]["x_m"].as_f64().unwrap(),
        v["tip"]["y_m"].as_f64().unwrap(),
    );
    assert!(x.abs() < 1e-9, "x = {x}");
    // 0.3056 m of flexible length; its weight stretches the axial penalty by a few µm only.
    assert!(y < -0.29 && y > -0.3056 * 1.001, "y = {y}");
    assert!((v["tip"]["angle_rad"].as_f64().unwrap() + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert!(v.get("pressures_kpa").is_some());
}

#[test]
fn torques_give_no_pressures_and_match_pressures() {
    let a = json(&["forward", "--pressures-kpa=100,-50", "--json"]);
    let b = json(&["forward", "--torques-n-m=0.123,-0.0755", "--json"]);
    assert!(b.get("pressures_kpa").is_none());
    let ax = a["tip"]["x_m"].as_f64().unwrap();
    let bx = b["tip"]["x_m"].as_f64().unwrap();
    assert!((ax - bx).abs() < 1e-9, "{ax} vs {bx}");
}

#[test]
fn negative_values_parse_both_ways() {
    let a = ancf(&["forward", "--pressures-kpa=-100,50", "--json"]);
    let b = ancf(&["forward", "--pressures-kpa", "-100,50", "--json"]);
    let c = ancf(&[
        "forward",
        "--torques-n-m",
        "-0.05,0.02",
        "--base-angle-deg",
        "-45",
    ]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(b.status.success(), "{}", stderr(&b));
    assert!(c.status.success(), "{}", stderr(&c));
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn base_angle_overrides_the_robot() {
    let v = json(&[
        "forward",
        "--pressures-kpa=0,0",
        "--base-angle-deg",
        "0",
        "--json",
    ]);
    assert_eq!(v["base_angle_deg"], 0.0);
    // Horizontal: it sags under its weight, reaching less than its length along x.
    let (x, y) = (
        v["tip"]["x_m"].as_f64().unwrap(),
        v["tip"]["y_m"].as_f64().unwrap(),
    );
    assert!(x > 0.1 && x < 0.3056 && y < 0.0, "({x}, {y})");
}

#[test]
fn human_report_has_the_essentials() {
    let o = ancf(&["forward", "--pressures-kpa=-100,50", "--payload-kg=0.03"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "tip",
        " mm)",
        " rad (",
        "iterations",
        "residual",
        "stable",
        "kPa",
        "N·m",
    ] {
        assert!(text.contains(needle), "missing {needle:?}:\n{text}");
    }
    // The node table: a header and 9 rows.
    assert!(
        text.lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .count()
            >= 9
    );
}

#[test]
fn printed_default_robot_gives_identical_results() {
    let path = write_robot("default.toml", &default_robot_text());
    let p = path.to_str().unwrap();
    for args in [
        vec![
            "forward",
            "--pressures-kpa=150,-60",
            "--payload-kg",
            "0.05",
            "--json",
        ],
        vec![
            "forward",
            "--torques-n-m=-0.1,0.1",
            "--base-angle-deg",
            "0",
            "--json",
        ],
    ] {
        let without = ancf(&args);
        let mut with_args = args.clone();
        with_args.extend(["--robot", p]);
        let with = ancf(&with_args);
        assert!(with.status.success(), "{}", stderr(&with));
        assert_eq!(stdout(&without), stdout(&with));
    }
}

#[test]
fn robot_file_defaults_apply() {
    // Only sections: gravity 9.81, hanging down, no end plate.
    let path = write_robot(
        "minimal.toml",
        "[[section]]\nlength_m = 0.2\nelements = 5\nei_n_m2 = 0.02\nlinear_density_kg_m = 0.4\n\
         chamber_coefficients_m3 = [1.2e-6, -1.3e-6]\nmax_pressure_kpa = 150\n",
    );
    let v = json(&[
        "forward",
        "--robot",
        path.to_str().unwrap(),
        "--pressures-kpa=0",
        "--json",
    ]);
    assert_eq!(v["nodes"].as_array().unwrap().len(), 6);
    assert_eq!(v["base_angle_deg"], -90.0);
    assert!(v["tip"]["x_m"].as_f64().unwrap().abs() < 1e-9);
}

#[test]
fn svg_is_written() {
    let path = scratch("plot.svg");
    let _ = std::fs::remove_file(&path);
    let o = ancf(&[
        "forward",
        "--pressures-kpa=120,-80",
        "--payload-kg=0.03",
        "--svg",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{}",
        &svg[..80]
    );
    assert!(svg.contains("x [m]") && svg.contains("y [m]") && svg.contains("payload 30 g"));
    assert!(svg.trim_end().ends_with("</svg>"));
}

#[test]
fn bad_pressures_are_refused() {
    assert_fails(
        &["forward", "--pressures-kpa=250,0"],
        &["section 1", "250 kPa", "200 kPa"],
    );
    assert_fails(
        &["forward", "--pressures-kpa", "0,-201"],
        &["section 2", "201 kPa"],
    );
    assert_fails(
        &["forward", "--pressures-kpa=1,2,3"],
        &["3 pressures", "2 sections"],
    );
    assert_fails(
        &["forward", "--pressures-kpa=nan,0"],
        &["section 1", "finite"],
    );
    assert_fails(
        &["forward", "--pressures-kpa=0,inf"],
        &["section 2", "finite"],
    );
    assert_fails(
        &["forward", "--torques-n-m=0.1"],
        &["1 torque given", "2 sections"],
    );
    assert_fails(&["forward", "--torques-n-m=0.1,NaN"], &["finite"]);
}

#[test]
fn bad_payload_and_angle_are_refused() {
    assert_fails(
        &["forward", "--pressures-kpa=0,0", "--payload-kg", "-0.1"],
        &["--payload-kg", "-0.1"],
    );
    assert_fails(
        &["forward", "--pressures-kpa=0,0", "--payload-kg=nan"],
        &["--payload-kg"],
    );
    assert_fails(
        &["forward", "--pressures-kpa=0,0", "--base-angle-deg=inf"],
        &["--base-angle-deg"],
    );
}

#[test]
fn bad_robot_files_are_refused() {
    let default = default_robot_text();

    assert_fails(
        &[
            "forward",
            "--robot",
            "/nonexistent/robot.toml",
            "--pressures-kpa=0,0",
        ],
        &["cannot read robot file", "/nonexistent/robot.toml"],
    );
    // The cause is told once, not once per link of the error chain.
    let o = ancf(&[
        "forward",
        "--robot",
        "/nonexistent/robot.toml",
        "--pressures-kpa=0,0",
    ]);
    assert_eq!(stderr(&o).matches("os error").count(), 1, "{}", stderr(&o));

    let malformed = write_robot("malformed.toml", "gravity_m_s2 = = 9.81\n");
    assert_fails(
        &[
            "forward",
            "--robot",
            malformed.to_str().unwrap(),
            "--pressures-kpa=0,0",
        ],
        &["malformed.toml:1:"],
    );

    let unknown = write_robot(
        "unknown.toml",
        &default.replacen("ei_n_m2 = 0.0231", "ei_n_m2 = 0.0231\ncolour = \"red\"", 1),
    );
    assert_fails(
        &[
            "forward",
            "--robot",
            unknown.to_str().unwrap(),
            "--pressures-kpa=0,0",
        ],
        &["unknown field", "colour"],
    );

    let invalid = write_robot(
        "invalid.toml",
        &default.replacen("ei_n_m2 = 0.0184", "ei_n_m2 = -0.0184", 1),
    );
    assert_fails(
        &[
            "forward",
            "--robot",
            invalid.to_str().unwrap(),
            "--pressures-kpa=0,0",
        ],
        &["section 2", "ei_n_m2"],
    );

    let chambers = write_robot(
        "chambers.toml",
        &default.replacen("[1.23e-6, -1.36e-6]", "[1.23e-6, -1.36e-6, 1e-6]", 1),
    );
    assert_fails(
        &[
            "forward",
            "--robot",
            chambers.to_str().unwrap(),
            "--pressures-kpa=0,0",
        ],
        &["section 1", "chamber_coefficients_m3"],
    );

    // 2 × 40 elements = 81 nodes, more than the CLI solver's 65.
    let many = write_robot(
        "many.toml",
        &default.replace("elements = 4", "elements = 40"),
    );
    assert_fails(
        &[
            "forward",
            "--robot",
            many.to_str().unwrap(),
            "--pressures-kpa=0,0",
        ],
        &["81 nodes", "65"],
    );
}

#[test]
fn solver_failure_is_one_line() {
    // Torques that would coil each section around itself a million times.
    assert_fails(
        &["forward", "--torques-n-m=1e6,1e6"],
        &["forward solve failed"],
    );
}

#[test]
fn exactly_one_actuation_is_required() {
    let none = ancf(&["forward", "--json"]);
    assert!(!none.status.success());
    let both = ancf(&["forward", "--pressures-kpa=0,0", "--torques-n-m=0,0"]);
    assert!(!both.status.success());
    assert!(!stderr(&both).contains("panicked"));
}

#[test]
fn shipped_robot_files_load_and_solve() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots");
    // paper.toml is `ancf robot --print-default`: the same JSON as the built-in robot.
    let paper = format!("{dir}/paper.toml");
    let built_in = ancf(&["forward", "--pressures-kpa=80,-40", "--json"]);
    let from_file = ancf(&[
        "forward",
        "--robot",
        &paper,
        "--pressures-kpa=80,-40",
        "--json",
    ]);
    assert!(built_in.status.success() && from_file.status.success());
    assert_eq!(stdout(&built_in), stdout(&from_file));
    let printed = ancf(&["robot", "--print-default"]);
    assert_eq!(stdout(&printed), std::fs::read_to_string(&paper).unwrap());
    // three-section.toml: three sections, solved and stable.
    let three = format!("{dir}/three-section.toml");
    let o = ancf(&[
        "forward",
        "--robot",
        &three,
        "--pressures-kpa=50,-50,100",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["torques_n_m"].as_array().unwrap().len(), 3);
    assert_eq!(v["stable"], serde_json::Value::Bool(true));
}
