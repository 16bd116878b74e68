//! `ancf calibrate` end to end: text and JSON, the fitted robot file (loadable, keys at
//! defaults left out, EI as fitted), the SVG, the warnings and the one-line errors.

use std::process::Command;

fn ancf(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("ancf runs")
}

#[test]
fn calibrate_writes_report_robot_and_svg() {
    let dir = std::env::temp_dir().join(format!("ancf-calibrate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("fit.toml");
    let svg = dir.join("fit.svg");
    let out = ancf(&[
        "calibrate",
        "--data",
        "examples/data/poses.csv",
        "--fit",
        "ei,chambers,density",
        "--holdout",
        "0.25",
        "--json",
        "--robot-out",
        toml.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("columns not used: frame").count(),
        1,
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let params = v["parameters"].as_array().unwrap();
    assert_eq!(params.len(), 8);
    assert_eq!(params[0]["name"], "section1.ei_n_m2");
    assert_eq!(params[0]["unit"], "N·m²");
    assert!(params[0]["ci95"].as_array().unwrap().len() == 2);
    assert!(v["holdout"]["fitted"]["rms_m"].as_f64().unwrap() < 1e-3);
    // The exact rod of examples/calibration_data.rs has EI = 0.0290 and 0.0150 N·m².
    let ei = params[0]["value"].as_f64().unwrap();
    assert!((ei - 0.029).abs() < 0.001, "{ei}");
    let text = std::fs::read_to_string(&toml).unwrap();
    let robot = ancf_robot_file::parse_robot(&text).unwrap();
    assert_eq!(robot.sections()[0].ei_n_m2, ei);
    assert!(
        !text.lines().any(|l| l.starts_with("ea_n")),
        "default EA written:\n{text}"
    );
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg") && drawing.contains("worst 5 residuals"));
    // Text report.
    let out = ancf(&[
        "calibrate",
        "--data",
        "examples/data/poses.csv",
        "--fit",
        "ei,chambers",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("section2.chamber_coefficients_m3[1] [m³]"),
        "{text}"
    );
    assert!(
        text.contains("residuals") && text.contains("worst line"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn calibrate_errors_are_one_line() {
    let dir = std::env::temp_dir().join(format!("ancf-calibrate-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mm = dir.join("mm.csv");
    std::fs::write(
        &mm,
        "p1_kpa,p2_kpa,tip_x_m,tip_y_m\n0,0,0.0,-0.3\n10,0,0.05,-290\n",
    )
    .unwrap();
    for (args, want) in [
        (
            vec!["--data", mm.to_str().unwrap(), "--fit", "ei"],
            "mm.csv:3: tip_y_m",
        ),
        (
            vec!["--data", "examples/data/poses.csv", "--fit", "ei,stiffness"],
            "unknown parameter group \"stiffness\"",
        ),
        (
            vec![
                "--data",
                "examples/data/poses.csv",
                "--fit",
                "ei",
                "--holdout",
                "2",
            ],
            "holdout",
        ),
    ] {
        let mut a = vec!["calibrate"];
        a.extend(args);
        let out = ancf(&a);
        assert!(!out.status.success());
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.starts_with("error: ") && e.contains(want), "{e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(out.stdout.is_empty());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn calibrate_writes_the_extension_keys_it_fitted() {
    let dir = std::env::temp_dir().join(format!("ancf-calibrate-ext-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("fit.toml");
    let out = ancf(&[
        "calibrate",
        "--robot",
        "examples/robots/paper-with-plates.toml",
        "--data",
        "examples/data/poses.csv",
        "--fit",
        "ei,chambers,plates,chamber-curves,ei-pressure",
        "--json",
        "--robot-out",
        toml.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = std::fs::read_to_string(&toml).unwrap();
    let robot = ancf_robot_file::parse_robot(&text).unwrap();
    let mut seen = 0;
    for p in v["parameters"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let value = p["value"].as_f64().unwrap();
        let (section, key) = name.split_once('.').unwrap();
        let s = &robot.sections()[section["section".len()..].parse::<usize>().unwrap() - 1];
        let (key, j) = match key.split_once('[') {
            Some((k, j)) => (k, j.trim_end_matches(']').parse::<usize>().unwrap()),
            None => (key, 0),
        };
        // The written robot holds every fitted value (to the last digit or so: the TOML
        // writer and reader round a 2e-17 kg plate by one unit in the last place).
        let written = match key {
            "plate_length_m" => s.plate_length_m,
            "plate_mass_kg" => s.plate_mass_kg,
            "chamber_quadratic_m3_per_kpa" => s.chamber_quadratic_m3_per_kpa[j],
            "ei_per_kpa_n_m2" => s.ei_per_kpa_n_m2,
            "ei_n_m2" => s.ei_n_m2,
            "chamber_coefficients_m3" => s.chamber_coefficients_m3[j],
            other => panic!("unexpected parameter {other}"),
        };
        assert!(
            (written - value).abs() <= 4.0 * f64::EPSILON * value.abs(),
            "{name}: {written:e} written, {value:e} fitted"
        );
        if value != 0.0 {
            assert!(text.contains(&format!("{key} =")), "{key} missing:\n{text}");
            seen += 1;
        }
    }
    assert!(seen >= 10, "{seen}");
    // A fit without the extensions writes none of their keys (they are at their defaults).
    let out = ancf(&[
        "calibrate",
        "--data",
        "examples/data/poses.csv",
        "--fit",
        "ei",
        "--robot-out",
        toml.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&toml).unwrap();
    for key in ["plate_length_m", "chamber_quadratic", "ei_per_kpa"] {
        assert!(
            !text.lines().any(|l| l.starts_with(key)),
            "{key} written:\n{text}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
