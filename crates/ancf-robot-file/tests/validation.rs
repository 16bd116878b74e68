//! Robot-file validation classes: the element bound is the solver's real node capacity
//! (checked against `Solver::new` itself), every error names the file, absurd and
//! non-finite values of every numeric key are refused naming the key, and the defaults of a
//! file without `gravity_m_s2` and `[base]` are the documented ones.

use std::path::PathBuf;

use ancf_core::{Solver, DEFAULT_NODE_CAPACITY};
use ancf_robot_file::{
    default_robot_toml, load, parse_robot, RobotFile, DEFAULT_BASE_ANGLE_DEG, DEFAULT_GRAVITY_M_S2,
    MAX_NODES,
};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ancf-robot-file-validation-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// The built-in robot's file with its section element counts set.
fn with_elements(counts: &[usize]) -> String {
    let mut f = RobotFile::parse(&default_robot_toml()).unwrap();
    let template = f.sections[0].clone();
    f.sections = counts
        .iter()
        .map(|&n| {
            let mut s = template.clone();
            s.elements = n;
            s
        })
        .collect();
    f.to_toml_string()
}

#[test]
fn the_element_bound_is_the_solvers_node_capacity() {
    assert_eq!(MAX_NODES, DEFAULT_NODE_CAPACITY);
    // At the bound: the file loads and the solver of every command takes it.
    for counts in [&[64][..], &[32, 32], &[60, 2, 2]] {
        let robot = parse_robot(&with_elements(counts)).unwrap();
        assert!(Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot).is_ok());
    }
    // One beyond, and the 1000 (which passed the old 1..4096 check): refused up
    // front, naming the section that crosses the bound, the node count and the capacity.
    for (counts, section, nodes) in [
        (&[65][..], 1, 66),
        (&[32, 33], 2, 66),
        (&[1000], 1, 1001),
        (&[4, 1000], 2, 1005),
    ] {
        let e = parse_robot(&with_elements(counts)).unwrap_err().to_string();
        assert!(
            e.contains(&format!("section {section}: elements = "))
                && e.contains(&format!("{nodes} nodes"))
                && e.contains("room for 65"),
            "{counts:?}: {e}"
        );
    }
    let e = parse_robot(&with_elements(&[0])).unwrap_err().to_string();
    assert!(e.contains("section 1: elements = 0"), "{e}");
}

#[test]
fn every_error_names_the_file() {
    let text = default_robot_toml();
    let cases = [
        // TOML syntax, a wrong type, an unknown key.
        text.replacen("elements = 4", "elements = ", 1),
        text.replacen("elements = 4", "elements = \"four\"", 1),
        format!("{text}lenght_m = 1.0\n"),
        // A range, a core check, too many chambers, the formulation.
        text.replacen("ei_n_m2 = 0.0231", "ei_n_m2 = 1e-300", 1),
        text.replacen("[1.23e-6, -1.36e-6]", "[-1.23e-6, -1.36e-6]", 1),
        text.replacen("[1.23e-6, -1.36e-6]", "[1e-6, -1e-6, 1e-6]", 1),
        format!("formulation = \"exact\"\n{text}"),
        text.replacen("elements = 4", "elements = 100", 1),
    ];
    for (k, t) in cases.iter().enumerate() {
        let path = scratch(&format!("named-{k}.toml"));
        std::fs::write(&path, t).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&path.display().to_string()) && !e.contains('\n'),
            "case {k}: {e}"
        );
    }
    let missing = scratch("no-such-robot.toml");
    let e = load(&missing).unwrap_err().to_string();
    assert!(e.contains("no-such-robot.toml"), "{e}");
}

#[test]
fn a_bad_value_in_toml_names_its_key() {
    let e = parse_robot(&default_robot_toml().replacen("elements = 4", "elements = -4", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("elements: ") && e.contains("-4"), "{e}");
}

/// Every numeric key, set to values no robot has: huge, tiny where a positive quantity is
/// needed, negative where impossible, NaN and ±inf. Each is refused naming the key.
#[test]
fn absurd_values_of_every_key_are_refused_naming_it() {
    let text = default_robot_toml();
    // (line as printed, key in the message, bad values)
    let keys: &[(&str, &str, &[&str])] = &[
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2",
            &["1e308", "-9.81", "nan", "inf"],
        ),
        (
            "angle_deg = -90.0",
            "[base] angle_deg",
            &["1e6", "-1e6", "361", "nan", "-inf"],
        ),
        (
            "offset_m = 0.0",
            "[base] offset_m",
            &["1e308", "-0.01", "nan"],
        ),
        (
            "length_m = 0.1528",
            "section 1: length_m",
            &["1e308", "1e-300", "-0.1", "nan", "inf"],
        ),
        (
            "ei_n_m2 = 0.0231",
            "section 1: ei_n_m2",
            &["1e308", "1e-300", "-1", "nan"],
        ),
        (
            "# ea_n = 11081.1",
            "section 1: ea_n",
            &["1e308", "1e-300", "-1", "nan"],
        ),
        (
            "linear_density_kg_m = 0.5",
            "section 1: linear_density_kg_m",
            &["1e308", "-0.5", "nan"],
        ),
        (
            "max_pressure_kpa = 200.0",
            "section 1: max_pressure_kpa",
            &["1e308", "1e-300", "-200", "nan", "inf"],
        ),
    ];
    for (line, key, values) in keys {
        let (name, _) = line.trim_start_matches("# ").split_once(" = ").unwrap();
        assert!(text.contains(line), "{line}");
        for v in *values {
            let bad = text.replacen(line, &format!("{name} = {v}"), 1);
            let e = parse_robot(&bad).unwrap_err().to_string();
            assert!(e.contains(key) && !e.contains('\n'), "{key} = {v}: {e}");
            assert!(e.len() < 250, "{e}");
        }
    }
    // The optional keys (appended to section 1) and the chamber coefficients.
    let optional: &[(&str, &str, &[&str])] = &[
        (
            "plate_length_m",
            "section 1: plate_length_m",
            &["1e308", "-0.01", "nan"],
        ),
        (
            "plate_mass_kg",
            "section 1: plate_mass_kg",
            &["1e308", "-1", "inf"],
        ),
        (
            "ei_per_kpa_n_m2",
            "section 1: ei_per_kpa_n_m2",
            &["1e308", "-1e308", "nan"],
        ),
        (
            "chamber_quadratic_m3_per_kpa",
            "chamber_quadratic_m3_per_kpa",
            &["[1e300, 0.0]", "[nan, 0.0]"],
        ),
        (
            "chamber_cubic_m3_per_kpa2",
            "chamber_cubic_m3_per_kpa2",
            &["[1e300, 0.0]", "[-inf, 0.0]"],
        ),
        (
            "chamber_coefficients_m3",
            "chamber_coefficients_m3",
            &["[1e300, -1.36e-6]", "[1e-300, -1.36e-6]", "[nan, -1.36e-6]"],
        ),
    ];
    let first = "max_pressure_kpa = 200.0\n";
    for (name, key, values) in optional {
        for v in *values {
            let bad = if *name == "chamber_coefficients_m3" {
                text.replacen("[1.23e-6, -1.36e-6]", &v[..], 1)
            } else {
                text.replacen(first, &format!("{first}{name} = {v}\n"), 1)
            };
            let e = parse_robot(&bad).unwrap_err().to_string();
            assert!(e.contains(key) && !e.contains('\n'), "{name} = {v}: {e}");
        }
    }
    // Values at the edges of the ranges still load (the ranges refuse slips, not designs).
    for (from, to) in [
        ("angle_deg = -90.0", "angle_deg = 360.0"),
        ("gravity_m_s2 = 9.81", "gravity_m_s2 = 0.0"),
        (
            "max_pressure_kpa = 200.0\n",
            "max_pressure_kpa = 200.0\nplate_length_m = 0.011\nplate_mass_kg = 0.02\n",
        ),
        ("ei_n_m2 = 0.0231", "ei_n_m2 = 1e-9"),
    ] {
        assert!(text.contains(from));
        parse_robot(&text.replacen(from, to, 1)).unwrap_or_else(|e| panic!("{to}: {e}"));
    }
}

#[test]
fn missing_gravity_and_base_take_the_documented_defaults() {
    let sections_only = "[[section]]\nlength_m = 0.1528\nelements = 4\nei_n_m2 = 0.0231\n\
        linear_density_kg_m = 0.5\nchamber_coefficients_m3 = [1.23e-6, -1.36e-6]\n\
        max_pressure_kpa = 200.0\n";
    let r = parse_robot(sections_only).unwrap();
    assert_eq!(r.gravity_m_s2(), 9.81);
    assert_eq!(DEFAULT_GRAVITY_M_S2, 9.81);
    assert_eq!(DEFAULT_BASE_ANGLE_DEG, -90.0);
    assert_eq!(r.base().angle_rad, -std::f64::consts::FRAC_PI_2);
    assert_eq!(r.base().offset_m, 0.0);
    // `ancf robot --print-default` says so.
    let printed = default_robot_toml();
    assert!(
        printed.contains("gravity_m_s2 and the [base] table may be left out")
            && printed.contains("9.81 m/s² and angle_deg = -90 (hanging down), offset_m = 0"),
        "{printed}"
    );
}

/// A description given as another serde value (Python's `Robot.from_dict`) names the key of
/// a wrong value, with its section, and speaks of numbers rather than Rust types.
#[test]
fn a_serialised_description_names_the_key_of_a_wrong_value() {
    let mut v: toml::Value = toml::from_str(&default_robot_toml()).unwrap();
    v["section"][1]["length_m"] = toml::Value::String("long".into());
    let e = RobotFile::from_serializable(&v)
        .expect("has a TOML form")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("section 2: length_m: invalid type") && e.contains("expected a number"),
        "{e}"
    );
    assert!(!e.contains("f64") && !e.contains(":1:"), "{e}");
    let mut v: toml::Value = toml::from_str(&default_robot_toml()).unwrap();
    v["base"]["angle_deg"] = toml::Value::Boolean(true);
    let e = RobotFile::from_serializable(&v)
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(e.contains("[base] angle_deg: invalid type"), "{e}");
    // A valid one reads back as the file does.
    let v: toml::Value = toml::from_str(&default_robot_toml()).unwrap();
    let f = RobotFile::from_serializable(&v).unwrap().unwrap();
    assert_eq!(f, RobotFile::parse(&default_robot_toml()).unwrap());
}
