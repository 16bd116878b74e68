//! Issue 10, the last leftovers: `send` on an empty pressure file speaks of the pressure
//! columns (as replay does), and the text outputs count in proper singular and plural and
//! give one quantity in one unit (identify's residuals in mm beside its mm table).

mod common;
use common::{ancf, example, stderr, stdout, write_scratch};

#[test]
fn send_asks_an_empty_pressure_file_for_the_pressure_columns() {
    let empty = write_scratch("dm-send-empty.csv", "");
    let o = ancf(&["send", "--mock", empty.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("p1_kpa,p2_kpa"), "{err}");
    assert!(!err.contains("x_m"), "{err}");
    // A header alone: nothing to send (not "to replay").
    let header = write_scratch("dm-send-header.csv", "p1_kpa,p2_kpa\n");
    let o = ancf(&["send", "--mock", header.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("no rows") && err.contains("nothing to send"),
        "{err}"
    );
    assert!(!err.contains("replay"), "{err}");
}

/// The `resid. [mm]` column of identify flexural's table.
fn residual_column_mm(text: &str) -> Vec<f64> {
    let mut lines = text.lines().skip_while(|l| !l.contains("resid. [mm]"));
    lines.next().expect("the table header");
    lines
        .take_while(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().last().unwrap().parse().unwrap())
        .collect()
}

/// The number before `unit` after `key` on the line starting with `line`.
fn number_after(text: &str, line: &str, key: &str, unit: &str) -> f64 {
    let l = text.lines().find(|l| l.starts_with(line)).expect(line);
    let rest = &l[l.find(key).expect(key) + key.len()..];
    let end = rest.find(unit).expect(unit);
    rest[..end].trim().parse().expect("a number")
}

#[test]
fn identify_flexural_counts_tests_and_gives_lengths_in_mm() {
    let o = ancf(&[
        "identify",
        "flexural",
        "--length-m",
        "0.1528",
        "--linear-density-kg-m",
        "0.5",
        "--tests",
        &example("data/loading.csv"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains("(s)"), "{text}");
    assert!(text.contains("3 loading tests"), "{text}");
    // One unit for lengths: the residual line in mm agrees with the table's mm column
    // (its RMS and largest magnitude, to the table's 4 decimals).
    let column = residual_column_mm(&text);
    assert_eq!(column.len(), 3, "{text}");
    let rms = (column.iter().map(|r| r * r).sum::<f64>() / 3.0).sqrt();
    let max = column.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let printed_rms = number_after(&text, "residual", "RMS", "mm");
    let printed_max = number_after(&text, "residual", "largest", "mm");
    assert!(
        (printed_rms - rms).abs() < 1e-3,
        "{printed_rms} vs {rms}\n{text}"
    );
    assert!(
        (printed_max - max).abs() < 1e-3,
        "{printed_max} vs {max}\n{text}"
    );
    // The rig's length too: 0.1528 m is 152.8 mm.
    assert_eq!(number_after(&text, "rig", "L =", "mm"), 152.8, "{text}");
    for line in text.lines().take_while(|l| !l.starts_with('#')) {
        assert!(!line.contains(" m,") && !line.contains(" m "), "{line}");
    }
}

#[test]
fn identify_flexural_says_one_test_and_one_element() {
    let o = ancf(&[
        "identify",
        "flexural",
        "--length-m",
        "0.1528",
        "--linear-density-kg-m",
        "0.5",
        "--tip-mass-kg",
        "0.05",
        "--deflection-m",
        "-0.0447",
        "--elements",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains("(s)"), "{text}");
    assert!(text.contains(": 1 loading test, 1 element, EI"), "{text}");
    assert!(text.contains(", 1 element, EA"), "{text}");
    assert!(!text.contains("1 elements"), "{text}");
    // The one test's residual rounds to zero: printed without a sign.
    let column = residual_column_mm(&text);
    assert_eq!(column, [0.0], "{text}");
    assert!(!text.contains("-0.0000"), "{text}");
}

#[test]
fn track_counts_its_atlas_builds() {
    let o = ancf(&["track", &example("trajectories/circle.csv")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(!err.contains("(s)"), "{err}");
    let time = err
        .lines()
        .find(|l| l.starts_with("time"))
        .expect("a time line");
    assert!(
        time.contains(" 1 atlas build (") || time.contains(" atlas builds ("),
        "{time}"
    );
}

#[test]
fn follow_counts_safety_violations() {
    let o = ancf(&["follow", "--mock", &example("trajectories/circle.csv")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(!err.contains("(s)"), "{err}");
    assert!(err.contains("0 safety violations"), "{err}");
    // One target: singular.
    let one = write_scratch("dm-follow-one.csv", "x_m,y_m\n0.08,-0.27\n");
    let o = ancf(&["follow", "--mock", one.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains(": 1 target, "), "{err}");
    assert!(!err.contains("1 targets") && !err.contains("(s)"), "{err}");
}

#[test]
fn calibrate_counts_threads_parameters_and_poses() {
    let o = ancf(&[
        "calibrate",
        "--data",
        &example("data/poses.csv"),
        "--fit",
        "base-angle",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains("(s)"), "{text}");
    assert!(text.contains("on 1 thread\n"), "{text}");
    assert!(text.contains("fit base-angle (1 parameter)"), "{text}");
}

#[test]
fn too_few_tests_are_counted_in_singular_and_plural() {
    let one = write_scratch(
        "dm-bending-one.csv",
        "chamber,pressure_kpa,angle_deg\n1,50,20\n",
    );
    let o = ancf(&[
        "identify",
        "chambers",
        "--ei-n-m2",
        "0.0231",
        "--length-m",
        "0.1528",
        "--data",
        one.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("chamber 1: 1 bending test given"), "{err}");
    let empty = write_scratch("dm-loading-empty.csv", "tip_mass_kg,deflection_m\n");
    let o = ancf(&[
        "identify",
        "flexural",
        "--length-m",
        "0.1528",
        "--linear-density-kg-m",
        "0.5",
        "--tests",
        empty.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("0 loading tests given"), "{err}");
    assert!(!err.contains("(s)"), "{err}");
}
