//! The design tools as a user runs them: `ancf workspace` and `ancf identify flexural |
//! chambers` — JSON contracts, files written, snippets that load as robot files, and one
//! clear error line for bad input.

use std::path::PathBuf;

mod common;
use common::{ancf, json, scratch, stderr, stdout, write_scratch};

fn write(name: &str, text: &str) -> String {
    write_scratch(name, text).display().to_string()
}

/// Fails with exit code 1, one `error:` line on stderr mentioning each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) {
    let o = ancf(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded:\n{}", stdout(&o));
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err:?}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} does not mention {n:?}");
    }
}

#[test]
fn workspace_json_has_the_contract_keys() {
    let v = json(&[
        "workspace",
        "--payload-kg",
        "0,0.06",
        "--samples",
        "1500",
        "--json",
    ]);
    let top: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(top, ["estimator", "results"], "{v}");
    assert!(v["estimator"].as_str().unwrap().contains("mm cells"));
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    for (k, e) in r.iter().enumerate() {
        let keys: Vec<&String> = e.as_object().unwrap().keys().collect();
        assert_eq!(
            keys,
            [
                "area_m2",
                "boundary_m",
                "failed",
                "payload_kg",
                "reduction_pct",
                "samples",
                "snapped",
                "trusted"
            ],
            "{e}"
        );
        assert_eq!(e["samples"], 1500);
        assert_eq!(e["failed"], 0);
        let b = e["boundary_m"].as_array().unwrap();
        assert!(b.len() > 20 && b[0].as_array().unwrap().len() == 2);
        assert_eq!(e["payload_kg"], [0.0, 0.06][k]);
    }
    assert_eq!(r[0]["reduction_pct"], 0.0);
    let (a0, a1) = (
        r[0]["area_m2"].as_f64().unwrap(),
        r[1]["area_m2"].as_f64().unwrap(),
    );
    assert!(a1 < a0 && a0 > 0.02 && a0 < 0.06, "{a0} {a1}");
    let red = r[1]["reduction_pct"].as_f64().unwrap();
    assert!((red - 100.0 * (1.0 - a1 / a0)).abs() < 1e-9);
}

#[test]
fn workspace_csv_and_svg_are_written_and_reproducible() {
    let (csv1, csv2, svg) = (scratch("ws1.csv"), scratch("ws2.csv"), scratch("ws.svg"));
    let args = |csv: &PathBuf, threads: &str| {
        let o = ancf(&[
            "workspace",
            "--payload-kg",
            "0,0.03",
            "--samples",
            "600",
            "--seed",
            "5",
            "--threads",
            threads,
            "--csv",
            csv.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        // Not a terminal: no progress bar on stderr.
        assert!(stderr(&o).is_empty(), "{}", stderr(&o));
        stdout(&o)
    };
    let text = args(&csv1, "1");
    assert!(
        text.contains("area [cm²]") && text.contains("estimator"),
        "{text}"
    );
    args(&csv2, "2");
    let a = std::fs::read_to_string(&csv1).unwrap();
    assert_eq!(a, std::fs::read_to_string(&csv2).unwrap());
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(
        lines[0],
        "payload_kg,sample,p1_kpa,p2_kpa,tip_x_m,tip_y_m,status"
    );
    assert_eq!(lines.len(), 1 + 2 * 600);
    assert!(lines[1].starts_with("0,0,") && lines[1].ends_with(",reached"));
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(
        s.starts_with("<svg") && s.contains("30 g: area"),
        "{}",
        &s[..200]
    );
}

#[test]
fn workspace_bad_input_is_one_line() {
    assert_fails(
        &["workspace", "--payload-kg", "0,-0.1", "--samples", "10"],
        &["--payload-kg", "-0.1"],
    );
    assert_fails(&["workspace", "--samples", "0"], &["--samples"]);
    assert_fails(
        &["workspace", "--samples", "10", "--cell-mm", "0"],
        &["--cell-mm"],
    );
    assert_fails(
        &["workspace", "--robot", "/nonexistent/robot.toml"],
        &["robot.toml"],
    );
}

/// One section clamped horizontally, as the flexural rig: `ancf forward` synthesises the
/// deflection, `ancf identify flexural` gets EI back.
#[test]
fn flexural_recovers_the_ei_of_a_forward_solve() {
    let ei = 0.0184;
    let robot = write(
        "rig.toml",
        &format!(
            "[base]\nangle_deg = 0.0\n[[section]]\nlength_m = 0.1528\nelements = 4\nei_n_m2 = {ei}\n\
             linear_density_kg_m = 0.5\nchamber_coefficients_m3 = [1e-6]\nmax_pressure_kpa = 200\n"
        ),
    );
    let f = json(&[
        "forward",
        "--robot",
        &robot,
        "--torques-n-m",
        "0",
        "--payload-kg",
        "0.05",
        "--json",
    ]);
    let y = f["tip"]["y_m"].as_f64().unwrap();
    let v = json(&[
        "identify",
        "flexural",
        "--length-m",
        "0.1528",
        "--linear-density-kg-m",
        "0.5",
        "--tip-mass-kg",
        "0.05",
        &format!("--deflection-m={y}"),
        "--json",
    ]);
    let got = v["ei_n_m2"].as_f64().unwrap();
    assert!((got / ei - 1.0).abs() < 1e-6, "{got} vs {ei}");
    assert!(v["residual_m"].as_f64().unwrap() < 1e-12);
    assert!(v["ei_per_mm_n_m2"].as_f64().unwrap() > 0.0);
    assert!(v["std_error_n_m2"].is_null());
}

#[test]
fn flexural_from_a_csv_reports_a_confidence_interval_and_a_loadable_snippet() {
    let csv = write(
        "loading.csv",
        "# section 2, three masses\ntip_mass_kg,deflection_m\n0.01,-0.0205\n0.03,-0.0325\n\n0.05,-0.0418\n",
    );
    let args = [
        "identify",
        "flexural",
        "--length-m",
        "0.1528",
        "--linear-density-kg-m",
        "0.5",
        "--tests",
        &csv,
    ];
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&with_json);
    let ei = v["ei_n_m2"].as_f64().unwrap();
    let ci = v["ci95_n_m2"].as_array().unwrap();
    let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
    assert!(lo < ei && ei < hi, "{v}");
    assert_eq!(v["tests"].as_array().unwrap().len(), 3);
    assert!(v["residual_m"].as_f64().unwrap() > 0.0);
    // The snippet is a valid robot file (one section) that forward solves.
    let mut with_toml = args.to_vec();
    with_toml.push("--toml");
    let o = ancf(&with_toml);
    assert!(o.status.success(), "{}", stderr(&o));
    let snippet = stdout(&o);
    assert!(
        snippet.starts_with("# From `ancf identify flexural`"),
        "{snippet}"
    );
    let file = write("snippet.toml", &snippet);
    let f = json(&[
        "forward",
        "--robot",
        &file,
        "--pressures-kpa",
        "100",
        "--json",
    ]);
    assert!(f["stable"].as_bool().unwrap());
}

#[test]
fn chambers_fit_gives_signed_coefficients() {
    let (ei, l) = (0.0231f64, 0.1528f64);
    let mut text = String::from("chamber,pressure_kpa,angle_deg\n");
    for (c, s) in [(1, 1.23e-6), (2, -1.36e-6)] {
        for p in [40.0, 80.0, 120.0, 160.0] {
            let theta = (s * p * 1e3 * l / ei).to_degrees();
            text.push_str(&format!("{c},{p},{theta}\n"));
        }
    }
    let csv = write("bending.csv", &text);
    let v = json(&[
        "identify",
        "chambers",
        "--ei-n-m2",
        "0.0231",
        "--length-m",
        "0.1528",
        "--data",
        &csv,
        "--json",
    ]);
    let s = v["chamber_coefficients_m3"].as_array().unwrap();
    let (s1, s2) = (s[0].as_f64().unwrap(), s[1].as_f64().unwrap());
    assert!((s1 / 1.23e-6 - 1.0).abs() < 1e-6 && (s2 / -1.36e-6 - 1.0).abs() < 1e-6);
    let r2 = v["r_squared"].as_array().unwrap();
    assert!(r2.iter().all(|r| r.as_f64().unwrap() > 0.999999));
    assert!(v["toml_section"].as_str().unwrap().contains("[[section]]"));
    // The snippet loads.
    let o = ancf(&[
        "identify",
        "chambers",
        "--ei-n-m2",
        "0.0231",
        "--length-m",
        "0.1528",
        "--data",
        &csv,
        "--toml",
        "--linear-density-kg-m",
        "0.45",
    ]);
    let file = write("chambers.toml", &stdout(&o));
    let f = json(&[
        "forward",
        "--robot",
        &file,
        "--pressures-kpa=-150",
        "--json",
    ]);
    assert!(f["tip"]["angle_rad"].as_f64().unwrap().is_finite());
}

#[test]
fn identify_bad_data_is_one_line() {
    let flex = |extra: &[&str]| {
        let mut a = vec![
            "identify",
            "flexural",
            "--length-m",
            "0.1528",
            "--linear-density-kg-m",
            "0.5",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |args: Vec<String>, needles: &[&str]| {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_fails(&refs, needles);
    };
    run(
        flex(&["--tip-mass-kg", "0.03", "--deflection-m=0.01"]),
        &["must be negative"],
    );
    run(
        flex(&["--tip-mass-kg", "0.03", "--deflection-m=-0.2"]),
        &["impossible", "-0.1528"],
    );
    run(
        flex(&["--tip-mass-kg", "0.03", "--deflection-m=-47.4"]),
        &["millimetres"],
    );
    let mm = write("mm.csv", "tip_mass_kg,deflection_mm\n0.03,-47.4\n");
    run(
        flex(&["--tests", &mm]),
        &["deflection_mm", "convert it to m"],
    );
    let non_mono = write(
        "nonmono.csv",
        "tip_mass_kg,deflection_m\n0.01,-0.02\n0.05,-0.01\n",
    );
    run(
        flex(&["--tests", &non_mono]),
        &["nonmono.csv:3", "heavier tip mass"],
    );
    let empty = write("empty.csv", "tip_mass_kg,deflection_m\n");
    run(flex(&["--tests", &empty]), &["0 loading tests given"]);
    let garbage = write("garbage.csv", "tip_mass_kg,deflection_m\n0.03,abc\n");
    run(
        flex(&["--tests", &garbage]),
        &["garbage.csv:2", "not a number"],
    );

    let chambers = |file: &str| {
        vec![
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0231",
            "--length-m",
            "0.1528",
            "--data",
            file,
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let few = write("few.csv", "chamber,pressure_kpa,angle_deg\n1,100,45\n");
    run(chambers(&few), &["chamber 1", "at least 2"]);
    let c3 = write(
        "c3.csv",
        "chamber,pressure_kpa,angle_deg\n1,50,22\n1,100,45\n3,100,-45\n",
    );
    run(chambers(&c3), &["c3.csv:4", "chamber 3"]);
    let pa = write(
        "pa.csv",
        "chamber,pressure_kpa,angle_deg\n1,50000,22\n1,100000,45\n",
    );
    run(chambers(&pa), &["pascals"]);
    let rad = write(
        "rad.csv",
        "chamber,pressure_kpa,angle_deg\n1,50,0.39\n1,100,0.79\n",
    );
    run(chambers(&rad), &["radians"]);
    let sign = write(
        "sign.csv",
        "chamber,pressure_kpa,angle_deg\n1,50,-22\n1,100,-45\n",
    );
    run(chambers(&sign), &["wrong sign", "counter-clockwise"]);
    let rad_col = write("radcol.csv", "chamber,pressure_kpa,angle_rad\n1,50,0.4\n");
    run(chambers(&rad_col), &["angle_rad", "convert it to deg"]);
}

#[test]
fn chambers_against_the_model_itself_recover_s_exactly() {
    use ancf_core::{Base, Robot, Section, Solver};
    // Bending angles synthesised with the forward model (weightless, horizontal, 4 elements):
    // `--torque-from model` gives S back to 1e-6 relative; the arc formula only to ~3e-4.
    let (ei, l, s) = (0.0231, 0.1528, [1.23e-6, -1.36e-6]);
    let section = Section::new(l, 4, ei, 0.0, s, 200e3);
    let base = Base {
        angle_rad: 0.0,
        offset_m: 0.0,
    };
    let robot = Robot::new(&[section], base, 0.0).unwrap();
    let solver = Solver::<f64, 9>::new(&robot).unwrap();
    let mut csv = String::from("chamber,pressure_kpa,angle_deg\n");
    for (chamber, sign) in [(1, 1.0), (2, -1.0)] {
        for p in [50.0, 100.0, 150.0, 200.0] {
            let load = robot.load_from_pressures_pa(&[sign * p * 1e3]).unwrap();
            let theta = solver.solve(&load).unwrap().tip().angle_rad.to_degrees();
            csv.push_str(&format!("{chamber},{p},{theta:.17}\n"));
        }
    }
    let data = write("model-bending.csv", &csv);
    let coefficients = |how: &str| -> Vec<f64> {
        let o = ancf(&[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0231",
            "--length-m",
            "0.1528",
            "--data",
            &data,
            "--torque-from",
            how,
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["chamber_coefficients_m3"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for (got, want) in coefficients("model").iter().zip(s) {
        assert!((got / want - 1.0).abs() < 1e-6, "model: {got} vs {want}");
    }
    let arc = coefficients("arc");
    assert!(
        (arc[0] / s[0] - 1.0).abs() > 1e-5,
        "the arc formula should differ: {arc:?}"
    );
}
