//! Issue 10, replay and output: replay's silent inputs (unused columns, half targets, bogus
//! status values, stretch), its wording on empty files and first rows, compact echoes of
//! absurd fields, the exact base node in the JSON, and the end plates in `forward`'s text.

mod common;
use common::{ancf, stderr, stdout, write_scratch};

/// Runs `ancf replay` on `text` and returns (success, stderr).
fn replay(name: &str, text: &str, extra: &[&str]) -> (bool, String) {
    let p = write_scratch(name, text);
    let mut args = vec!["replay", p.to_str().expect("UTF-8 path")];
    args.extend_from_slice(extra);
    let o = ancf(&args);
    (o.status.success(), stderr(&o))
}

fn warnings(err: &str) -> Vec<&str> {
    err.lines().filter(|l| l.starts_with("warning: ")).collect()
}

#[test]
fn replay_warns_once_for_columns_it_does_not_use() {
    let (ok, err) = replay(
        "dr-unknown.csv",
        "p1_kpa,p2_kpa,foo_kpa,bar\n100,0,1,2\n120,0,1,2\n",
        &[],
    );
    assert!(ok, "{err}");
    let w = warnings(&err);
    assert_eq!(w.len(), 1, "{err}");
    assert!(w[0].contains("dr-unknown.csv:1") && w[0].contains("\"foo_kpa\", \"bar\""));
    // What track writes draws no warning.
    let o = ancf(&[
        "track",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/trajectories/circle.csv"
        ),
        "--payload-kg",
        "0.03",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (ok, err) = replay("dr-track.csv", &stdout(&o), &["--payload-kg", "0.03"]);
    assert!(ok, "{err}");
    assert!(warnings(&err).is_empty(), "{err}");
}

#[test]
fn replay_warns_about_half_a_target() {
    for (col, other) in [("x_m", "y_m"), ("y_m", "x_m")] {
        let (ok, err) = replay(
            &format!("dr-half-{col}.csv"),
            &format!("p1_kpa,p2_kpa,{col}\n100,0,0.1\n"),
            &[],
        );
        assert!(ok, "{err}");
        let w = warnings(&err);
        assert_eq!(w.len(), 1, "{err}");
        assert!(
            w[0].contains(&format!("\"{col}\" without \"{other}\"")),
            "{err}"
        );
    }
}

#[test]
fn replay_warns_once_about_status_values_track_does_not_write() {
    let (ok, err) = replay(
        "dr-status.csv",
        "p1_kpa,p2_kpa,status\n100,0,ok\n110,0,bogus\n120,0,nonsense\n,,unreachable: far\n",
        &[],
    );
    assert!(ok, "{err}");
    let w: Vec<&str> = warnings(&err)
        .into_iter()
        .filter(|l| l.contains(": status "))
        .collect();
    assert_eq!(w.len(), 1, "{err}");
    assert!(
        w[0].contains("dr-status.csv:3")
            && w[0].contains("\"bogus\"")
            && w[0].contains("1 more such row;"),
        "{err}"
    );
}

#[test]
fn replay_warns_about_stretch_as_forward_does() {
    // A heavy payload at full pressure stretches the backbone beyond 1 % (forward warns).
    let f = ancf(&["forward", "--pressures-kpa=200,200", "--payload-kg", "50"]);
    let fe = stderr(&f);
    assert!(fe.contains("stretches by up to"), "forward: {fe}");
    let (ok, err) = replay(
        "dr-stretch.csv",
        "p1_kpa,p2_kpa,payload_kg\n10,0,0\n200,200,50\n",
        &[],
    );
    assert!(ok, "{err}");
    let w: Vec<&str> = warnings(&err)
        .into_iter()
        .filter(|l| l.contains("stretches"))
        .collect();
    assert_eq!(w.len(), 1, "{err}");
    assert!(w[0].contains("dr-stretch.csv:3"), "{err}");
    // Within the model: no such warning.
    let (_, err) = replay("dr-nostretch.csv", "p1_kpa,p2_kpa\n10,0\n", &[]);
    assert!(!err.contains("stretches"), "{err}");
}

#[test]
fn an_empty_pressure_file_asks_for_pressure_columns() {
    let (ok, err) = replay("dr-empty.csv", "", &[]);
    assert!(!ok);
    let last = err.lines().last().unwrap_or_default();
    assert!(last.contains("p1_kpa,p2_kpa"), "{err}");
    assert!(!last.contains("x_m"), "{err}");
    let (ok, err) = replay("dr-header.csv", "p1_kpa,p2_kpa\n", &[]);
    assert!(!ok);
    assert!(err.contains("no rows"), "{err}");
}

#[test]
fn a_first_row_is_not_told_about_a_previous_row() {
    // Upright with a payload the rest shape buckles: the first row snaps from rest.
    let (ok, err) = replay(
        "dr-first.csv",
        "p1_kpa,p2_kpa\n0,0\n",
        &["--base-angle-deg", "90", "--payload-kg", "0.05"],
    );
    assert!(ok, "{err}");
    assert!(err.contains("dr-first.csv:2: snap-through"), "{err}");
    assert!(!err.contains("previous row"), "{err}");
    assert!(err.contains("from rest"), "{err}");
}

#[test]
fn absurd_fields_are_not_echoed_whole() {
    let long = "9".repeat(400);
    let (ok, err) = replay(
        "dr-long.csv",
        &format!("p1_kpa,p2_kpa\n1e999{long},0\n"),
        &[],
    );
    assert!(!ok);
    let last = err.lines().last().unwrap_or_default();
    assert!(last.len() < 200, "{last}");
    assert!(last.contains("characters"), "{last}");
    // --max-error-mm with an absurd value: a compact number.
    let (ok, err) = replay(
        "dr-max.csv",
        "p1_kpa,p2_kpa\n1,0\n",
        &["--max-error-mm", "-1e308"],
    );
    assert!(!ok);
    assert!(err.contains("-1e308"), "{err}");
}

#[test]
fn the_base_node_is_exact_in_the_json() {
    let o = ancf(&["forward", "--pressures-kpa=120,-80", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    // Hanging down from the origin: exactly (0, 0) with tangent (0, -1).
    assert!(out.contains("\"nodes\":[[0.0,0.0,0.0,-1.0],"), "{out}");
    let o = ancf(&[
        "forward",
        "--pressures-kpa=0,0",
        "--base-angle-deg",
        "180",
        "--json",
    ]);
    assert!(
        stdout(&o).contains("\"nodes\":[[0.0,0.0,-1.0,0.0],"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn forward_prints_the_end_plates_of_a_robot_that_has_them() {
    let robot = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/robots/paper-with-plates.toml"
    );
    let o = ancf(&["forward", "--pressures-kpa=120,-80", "--robot", robot]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("section ") && l.contains('→'))
        .collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0].starts_with("plates     section 1: "), "{text}");
    // Each line: start → end in mm. The plate lengths are the file's (22.2 and 11.1 mm),
    // and section 2's plate ends at the tip the text reports.
    let numbers = |l: &str| -> Vec<f64> {
        l.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
            .filter_map(|t| t.parse::<f64>().ok())
            .collect()
    };
    for (line, plate_mm) in lines.iter().zip([22.2, 11.1]) {
        let n = numbers(line);
        let v = &n[n.len() - 4..];
        let len = (v[2] - v[0]).hypot(v[3] - v[1]);
        assert!((len - plate_mm).abs() < 0.01, "{line}: {len}");
    }
    let tip_x = text
        .lines()
        .find(|l| l.starts_with("tip "))
        .map(numbers)
        .unwrap();
    let end = numbers(lines[1]);
    assert!((end[end.len() - 2] - tip_x[1]).abs() < 1e-3, "{text}");
    // Without plates: no such line.
    let o = ancf(&["forward", "--pressures-kpa=120,-80"]);
    assert!(!stdout(&o).contains("plates"));
}

#[test]
fn counts_are_singular_at_one_and_huge_targets_are_compact() {
    let p = write_scratch("dr-far.csv", "x_m,y_m\n1e308,5\n");
    let o = ancf(&["track", p.to_str().expect("UTF-8 path")]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("target (1e308, 5) m"), "{err}");
    assert!(err.lines().all(|l| l.len() < 300), "{err}");
    assert!(err.contains("1 of 1 point unreachable"), "{err}");
    let o = ancf(&["forward", "--torques-n-m=0.1"]);
    assert!(
        stderr(&o).contains("1 torque given for a robot with 2 sections"),
        "{}",
        stderr(&o)
    );
    let (ok, err) = replay("dr-fields.csv", "p1_kpa,p2_kpa\n1\n", &[]);
    assert!(!ok);
    assert!(
        err.contains("1 field, but the header has 2 columns"),
        "{err}"
    );
}

#[test]
fn a_huge_cell_size_is_not_echoed_in_309_digits() {
    for v in ["1e308", "-1e308"] {
        let o = ancf(&["workspace", "--samples", "10", &format!("--cell-mm={v}")]);
        assert!(!o.status.success());
        let err = stderr(&o);
        assert!(
            err.contains(v) && err.lines().all(|l| l.len() < 200),
            "{err}"
        );
    }
}
