//! Input-validation defect classes of `ancf identify`, robot files and the design flags, on
//! the built binary: each bad input is one `error:` line naming the input and the cause, with
//! a non-zero exit, never a non-finite number in an output; each unit heuristic can be
//! overruled with `--units-checked`, whose fit is checked against the closed form
//! `S = EI θ / (L P)`.

use std::path::PathBuf;

mod common;
use common::{ancf, stderr, stdout, write_scratch};

const EI: &str = "0.0231";
const L: &str = "0.1528";

/// Fails with exit code 1 and one `error:` line on stderr mentioning each of `needles`.
fn assert_fails(args: &[&str], needles: &[&str]) -> String {
    let o = ancf(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}{}", stdout(&o));
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err:?}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} does not mention {n:?}");
    }
    assert!(o.stdout.is_empty(), "{args:?} printed {}", stdout(&o));
    err
}

/// Succeeds; its standard output.
fn run_ok(args: &[&str]) -> String {
    let o = ancf(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

fn s(p: &std::path::Path) -> &str {
    p.to_str().expect("UTF-8 scratch path")
}

/// A bending table of `(chamber, kPa, degrees)` rows.
fn bending(name: &str, rows: &[(u32, f64, f64)]) -> PathBuf {
    let mut t = String::from("chamber,pressure_kpa,angle_deg\n");
    for (c, p, a) in rows {
        t.push_str(&format!("{c},{p},{a}\n"));
    }
    write_scratch(name, &t)
}

/// Arc-method angles of a chamber coefficient: θ = S P L / EI, degrees.
fn arc_deg(s_m3: f64, p_kpa: f64) -> f64 {
    (s_m3 * p_kpa * 1e3 * 0.1528 / 0.0231).to_degrees()
}

fn chambers<'a>(data: &'a std::path::Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "identify",
        "chambers",
        "--ei-n-m2",
        EI,
        "--length-m",
        L,
        "--data",
        s(data),
    ];
    v.extend_from_slice(extra);
    v
}

/// Real small-bend tests (1–3° at 5–15 kPa) are refused as radians, with the way out named;
/// with `--units-checked` they are fitted and S is the closed form.
#[test]
fn small_bends_need_units_checked_and_then_fit_exactly() {
    // 1° at 5 kPa, 3° at 15 kPa.
    let s1 = 5.2e-7;
    let rows: Vec<(u32, f64, f64)> = [5.0, 10.0, 15.0]
        .iter()
        .flat_map(|&p| [(1, p, arc_deg(s1, p)), (2, p, -arc_deg(s1, p))])
        .collect();
    assert!(rows.iter().all(|r| r.2.abs() < 3.2 && r.2.abs() > 0.9));
    let data = bending("small-bends.csv", &rows);
    assert_fails(
        &chambers(&data, &[]),
        &["small-bends.csv", "radians", "--units-checked"],
    );
    for how in ["arc", "model"] {
        let out = run_ok(&chambers(
            &data,
            &["--units-checked", "--json", "--torque-from", how],
        ));
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        let got = j["chamber_coefficients_m3"][0].as_f64().unwrap();
        // The arc method inverts its own formula exactly; the 4-element model bends within
        // 3e-4 of the arc (the help text's figure).
        let tol = if how == "arc" { 1e-12 } else { 3e-4 };
        assert!((got / s1 - 1.0).abs() < tol, "{how}: {got}");
        let s2 = j["chamber_coefficients_m3"][1].as_f64().unwrap();
        assert!((s2 / -s1 - 1.0).abs() < tol, "{how}: {s2}");
    }
}

/// With the heuristics skipped, numbers that underflow the fit (angles of 1e-300°) are still
/// an error, never NaN or `null` in the JSON.
#[test]
fn units_checked_never_lets_a_non_finite_number_out() {
    let data = bending(
        "underflow.csv",
        &[
            (1, 50.0, 1e-300),
            (1, 100.0, 2e-300),
            (2, 50.0, -1e-300),
            (2, 100.0, -2e-300),
        ],
    );
    for out in ["--json", "--toml"] {
        let e = assert_fails(
            &chambers(&data, &["--units-checked", out]),
            &["chamber 1", "nothing that bends a section"],
        );
        assert!(!e.contains("NaN") && !e.contains("inf"), "{e}");
    }
}

/// Pressures in MPa (0.05 for 50 kPa) with bends of tens of degrees are refused naming the
/// likely unit; `--units-checked` accepts them.
#[test]
fn megapascal_pressures_are_refused_naming_the_unit() {
    let rows: Vec<(u32, f64, f64)> = [0.05, 0.1, 0.15]
        .iter()
        .flat_map(|&p| {
            [
                (1, p, arc_deg(1.23e-6, p * 1e3)),
                (2, p, arc_deg(-1.36e-6, p * 1e3)),
            ]
        })
        .collect();
    let data = bending("mpa.csv", &rows);
    assert_fails(
        &chambers(&data, &[]),
        &["mpa.csv", "pressure_kpa", "megapascals", "--units-checked"],
    );
    // As given, the fit is 1000× the real S (and within what a robot file takes).
    let out = run_ok(&chambers(&data, &["--units-checked", "--json"]));
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let got = j["chamber_coefficients_m3"][0].as_f64().unwrap();
    assert!((got / 1.23e-3 - 1.0).abs() < 1e-9, "{got}");
    // The same tests in kPa pass without the flag.
    let kpa: Vec<(u32, f64, f64)> = rows.iter().map(|&(c, p, a)| (c, p * 1e3, a)).collect();
    run_ok(&chambers(&bending("kpa.csv", &kpa), &[]));
}

/// Angles beyond ±180° and 1e308 are refused by both methods naming the file, line and
/// column; nothing non-finite reaches any output (text, JSON, TOML).
#[test]
fn absurd_angles_are_refused_by_both_methods_with_file_and_line() {
    for (name, bad) in [("half-turn.csv", 200.0), ("huge-angle.csv", 1e308)] {
        let data = bending(
            name,
            &[
                (1, 50.0, 10.0),
                (1, 100.0, bad),
                (2, 50.0, -10.0),
                (2, 100.0, -20.0),
            ],
        );
        for how in ["arc", "model"] {
            for out in [&[][..], &["--json"][..], &["--toml"][..]] {
                let mut extra = vec!["--torque-from", how];
                extra.extend_from_slice(out);
                assert_fails(
                    &chambers(&data, &extra),
                    &[&format!("{name}:3"), "angle_deg", "outside -180 to 180"],
                );
            }
        }
    }
}

/// A fit the robot file could not take (|S| > 1e-2 m³: pressures in Pa-per-kPa confusion
/// with `--units-checked`) is an error, not a snippet that fails to load later.
#[test]
fn a_coefficient_no_robot_file_takes_is_refused() {
    let rows: Vec<(u32, f64, f64)> = [0.001, 0.002]
        .iter()
        .flat_map(|&p| [(1, p, 20.0 * p / 0.002), (2, p, -20.0 * p / 0.002)])
        .collect();
    let data = bending("tiny-p.csv", &rows);
    assert_fails(
        &chambers(&data, &["--units-checked"]),
        &["chamber 1", "beyond what a robot file takes", "--ei-n-m2"],
    );
}

/// The snippet flags of `identify chambers` are checked against what a robot file takes,
/// naming the flag: a snippet that is printed always loads.
#[test]
fn chambers_snippet_flags_are_range_checked() {
    let data = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/data/bending.csv"
    ));
    for (extra, needles) in [
        (
            &["--elements", "1000"][..],
            &["--elements = 1000", "room for 65 nodes"][..],
        ),
        (
            &["--elements", "1000", "--torque-from", "model"],
            &["--elements = 1000", "room for 65 nodes"],
        ),
        (
            &["--max-pressure-kpa", "1e308"],
            &["--max-pressure-kpa", "outside"],
        ),
        (
            &["--max-pressure-kpa", "1e-300"],
            &["--max-pressure-kpa", "outside"],
        ),
        (
            &["--linear-density-kg-m", "1e308"],
            &["--linear-density-kg-m", "outside"],
        ),
        (
            &["--ea-n", "1e308", "--torque-from", "model"],
            &["--ea-n = 1e308", "default 700 EI / l²"],
        ),
        (
            &["--ea-n", "1e-300", "--torque-from", "model"],
            &["--ea-n = 1e-300", "outside"],
        ),
        (
            &["--ea-n", "-5", "--torque-from", "model"],
            &["--ea-n must be positive"],
        ),
        (&["--degree", "-1"], &["--degree"]),
    ] {
        let o = ancf(&chambers(&data, extra));
        let err = stderr(&o);
        assert!(!o.status.success(), "{extra:?} passed");
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{extra:?}: {err}");
        }
    }
    // The largest element count the solver takes is accepted and its snippet loads.
    let snippet = run_ok(&chambers(&data, &["--elements", "64", "--toml"]));
    let robot = write_scratch("snippet-64.toml", &snippet);
    run_ok(&["forward", "--robot", s(&robot), "--pressures-kpa=50"]);
}

fn flexural(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "identify",
        "flexural",
        "--length-m",
        L,
        "--linear-density-kg-m",
        "0.5",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// `identify flexural`: tip masses in grams and deflections in millimetres are refused with
/// the way out named; `--units-checked` takes them as given (a 50 kg mass, a deflection the
/// physics then refuses); the other flags are range-checked naming the flag.
#[test]
fn flexural_units_and_flags() {
    let grams = flexural(&["--tip-mass-kg", "50", "--deflection-m", "-0.04"]);
    assert_fails(
        &refs(&grams),
        &["tip_mass_kg = 50", "grams", "--units-checked"],
    );
    let mut checked = grams.clone();
    checked.push("--units-checked".into());
    let out = run_ok(&refs(&checked));
    assert!(out.contains("EI "), "{out}");
    let mm = flexural(&["--tip-mass-kg", "0.05", "--deflection-m", "-40"]);
    assert_fails(&refs(&mm), &["millimetres", "--units-checked"]);
    let mut checked = mm.clone();
    checked.push("--units-checked".into());
    assert_fails(&refs(&checked), &["deflection_m = -40 is impossible"]);
    // From a file: the row's file and line.
    let t = write_scratch(
        "grams.csv",
        "tip_mass_kg,deflection_m\n# grams by mistake\n20,-0.02\n50,-0.04\n",
    );
    assert_fails(
        &refs(&flexural(&["--tests", s(&t)])),
        &["grams.csv:3", "grams"],
    );
    for (extra, needles) in [
        (
            &["--elements", "1000"][..],
            &["--elements = 1000", "65 nodes"][..],
        ),
        (&["--ea-n", "1e308"], &["--ea-n = 1e308", "outside"]),
        (&["--ea-n", "1e-300"], &["--ea-n = 1e-300", "outside"]),
        (&["--ea-n", "1"], &["--ea-n = 1 ", "at EI ="]),
        (
            &["--chamber-coefficients-m3", "1e300"],
            &[
                "chamber_coefficients_m3[0] = 1e300",
                "--chamber-coefficients-m3",
            ],
        ),
        (
            &["--chamber-coefficients-m3=-1e-6"],
            &["positive", "--chamber-coefficients-m3"],
        ),
    ] {
        let mut a = flexural(&["--tip-mass-kg", "0.05", "--deflection-m", "-0.04"]);
        a.extend(extra.iter().map(|s| s.to_string()));
        assert_fails(&refs(&a), needles);
    }
    let mut long = flexural(&["--tip-mass-kg", "0.05", "--deflection-m", "-0.04"]);
    long[3] = "1e308".into();
    assert_fails(&refs(&long), &["--length-m = 1e308", "outside"]);
    // A huge deflection is named in a short line (not 309 digits), with and without the
    // heuristics.
    for extra in [&[][..], &["--units-checked"]] {
        let mut a = flexural(&["--tip-mass-kg", "0.05", "--deflection-m", "-1e308"]);
        a.extend(extra.iter().map(|s| s.to_string()));
        let e = assert_fails(&refs(&a), &["deflection_m = -1e308"]);
        assert!(e.len() < 250, "{e}");
    }
    // A deflection too small to measure: the EI it implies is named, not a snippet error.
    assert_fails(
        &refs(&flexural(&[
            "--tip-mass-kg",
            "0.05",
            "--deflection-m",
            "-1e-300",
        ])),
        &["the fitted EI", "outside 1e-9 to 1e9"],
    );
}

/// Robot files: every numeric key's absurd values (huge, tiny, negative, non-finite) are one
/// line naming the key and the file; `elements` against the solver's node capacity.
#[test]
fn robot_file_values_name_key_and_file() {
    let default = run_ok(&["robot", "--print-default"]);
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "elements = 4",
            "elements = 1000",
            &["section 1: elements = 1000", "1005 nodes", "room for 65"],
        ),
        ("elements = 4", "elements = -4", &["elements", ":37:"]),
        (
            "angle_deg = -90.0",
            "angle_deg = 1e6",
            &["[base] angle_deg = 1e6", "outside -360 to 360"],
        ),
        (
            "angle_deg = -90.0",
            "angle_deg = nan",
            &["[base] angle_deg", "not a finite number"],
        ),
        (
            "angle_deg = -90.0",
            "angle_deg = -inf",
            &["[base] angle_deg", "not a finite number"],
        ),
        (
            "chamber_coefficients_m3 = [1.23e-6",
            "chamber_coefficients_m3 = [1e-300",
            &["chamber_coefficients_m3[0] = 1e-300", "too small"],
        ),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nplate_length_m = 1e308\n",
            &["section 1: plate_length_m = 1e308"],
        ),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nplate_mass_kg = 1e308\n",
            &["section 1: plate_mass_kg = 1e308"],
        ),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nei_per_kpa_n_m2 = 1e308\n",
            &["section 1: ei_per_kpa_n_m2 = 1e308"],
        ),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nchamber_quadratic_m3_per_kpa = [1e300]\n",
            &["chamber_quadratic_m3_per_kpa[0] = 1e300"],
        ),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nchamber_cubic_m3_per_kpa2 = [-1e300]\n",
            &["chamber_cubic_m3_per_kpa2[0] = -1e300"],
        ),
        (
            "max_pressure_kpa = 200.0",
            "max_pressure_kpa = 1e-300",
            &["section 1: max_pressure_kpa = 1e-300"],
        ),
        (
            "linear_density_kg_m = 0.5",
            "linear_density_kg_m = -0.5",
            &["section 1: linear_density_kg_m = -0.5"],
        ),
        (
            "chamber_coefficients_m3 = [1.23e-6, -1.36e-6]",
            "chamber_coefficients_m3 = [1e-6, -1e-6, 1e-6]",
            &["section 1: chamber_coefficients_m3 lists 3"],
        ),
    ];
    for (k, (from, to, needles)) in cases.iter().enumerate() {
        assert!(default.contains(from), "{from}");
        let name = format!("bad-robot-{k}.toml");
        let path = write_scratch(&name, &default.replacen(from, to, 1));
        let mut n = needles.to_vec();
        n.push(&name);
        let err = assert_fails(
            &["forward", "--robot", s(&path), "--pressures-kpa=10,0"],
            &n,
        );
        assert!(err.len() < 300, "{err}");
    }
    // The defaults a file without gravity and [base] takes are documented where users look.
    assert!(
        default.contains("9.81 m/s² and angle_deg = -90"),
        "{default}"
    );
}

/// The same classes in the other commands' flags: the base angle of every command, the
/// workspace's cell size (no 309-digit numbers), threads and seed.
#[test]
fn design_flag_siblings() {
    for angle in ["1e6", "1e308", "720"] {
        for cmd in [
            &["forward", "--pressures-kpa=0,0"][..],
            &["workspace", "--samples", "10"],
        ] {
            let mut a = cmd.to_vec();
            a.extend(["--base-angle-deg", angle]);
            assert_fails(&a, &["--base-angle-deg", "outside -360 to 360"]);
        }
    }
    for (cell, needle) in [("1e-300", "1e-300 mm"), ("1e308", "1e308 mm")] {
        let e = assert_fails(
            &["workspace", "--samples", "10", "--cell-mm", cell],
            &["--cell-mm", needle],
        );
        assert!(e.len() < 200, "{e}");
    }
    assert_fails(
        &["workspace", "--samples", "10", "--threads", "100000"],
        &["--threads must be at most 1024"],
    );
    let o = ancf(&["workspace", "--samples", "10", "--seed", "-1"]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("--seed"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}
