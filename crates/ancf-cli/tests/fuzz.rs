//! Hostile input for every command: each numeric flag set to 0, negative, huge, NaN, inf,
//! 1e308, empty and junk (every combination, deterministic), and malformed CSV and TOML files
//! (proptest). Whatever comes in, the binary must not panic, and either exit 0 with finite
//! output or exit non-zero with one `error:` line.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

mod common;
use common::{scratch, write_scratch};

/// Longest a hostile run may take before it counts as a hang.
const TIMEOUT: Duration = Duration::from_secs(30);

/// Hostile values for a flag.
const HOSTILE: [&str; 14] = [
    "0",
    "-1",
    "-0",
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "-inf",
    "",
    "1e-320",
    "18446744073709551616",
    "abc",
    "1,2,3",
    "0x10",
];

fn examples(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .to_string_lossy()
        .into_owned()
}

/// Runs the binary with a deadline; `(exit code, stdout, stderr)`.
fn run(args: &[String]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the ancf binary runs");
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out.read_to_end(&mut s);
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = err.read_to_end(&mut s);
        s
    });
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} hung for {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let out = String::from_utf8_lossy(&reader.join().expect("stdout reader")).into_owned();
    let err = String::from_utf8_lossy(&err_reader.join().expect("stderr reader")).into_owned();
    (status.code(), out, err)
}

/// A token of the output that is not a finite number.
fn non_finite(text: &str) -> Option<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+'))
        .map(|t| t.trim_start_matches(['-', '+']))
        .find(|t| matches!(*t, "NaN" | "nan" | "inf" | "Infinity" | "infinity"))
        .map(str::to_string)
}

/// The contract: no panic; exit 0 with finite output (stdout and any file written), or a
/// non-zero exit whose stderr ends in one `error:` line.
fn check(args: &[String], files: &[&Path]) {
    let (code, out, err) = run(args);
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{args:?} panicked: {err}"
    );
    match code {
        Some(0) => {
            if let Some(t) = non_finite(&out) {
                panic!("{args:?}: exit 0 with {t:?} in the output:\n{out}");
            }
            for f in files {
                if let Ok(text) = std::fs::read_to_string(f) {
                    if let Some(t) = non_finite(&text) {
                        panic!("{args:?}: {t:?} in {}", f.display());
                    }
                }
            }
        }
        Some(_) => {
            let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
            assert_eq!(errors.len(), 1, "{args:?}: not one error line: {err}");
            assert!(
                err.trim_end().lines().last() == Some(errors[0]),
                "{args:?}: the error is not the last line: {err}"
            );
        }
        None => panic!("{args:?}: killed by a signal: {err}"),
    }
}

/// A command and the flags to make hostile, each with the arguments it is given.
struct Case {
    base: Vec<String>,
    flags: Vec<&'static str>,
}

fn case(base: &[&str], flags: &[&'static str]) -> Case {
    Case {
        base: base.iter().map(|s| s.to_string()).collect(),
        flags: flags.to_vec(),
    }
}

fn cases(traj: &str, pressures: &str, bending: &str, loading: &str) -> Vec<Case> {
    vec![
        case(
            &["forward", "--pressures-kpa=10,10"],
            &["--payload-kg", "--base-angle-deg"],
        ),
        case(&["forward"], &["--pressures-kpa", "--torques-n-m"]),
        case(
            &["track", traj, "--allow-unreachable", "--allow-branch-jumps"],
            &["--payload-kg", "--base-angle-deg"],
        ),
        case(
            &["replay", pressures, "--allow-mismatch"],
            &["--payload-kg", "--base-angle-deg", "--max-error-mm"],
        ),
        case(
            &["workspace", "--samples", "50", "--threads", "1"],
            &["--payload-kg", "--cell-mm", "--base-angle-deg", "--seed"],
        ),
        case(
            &["workspace", "--threads", "1", "--payload-kg", "0.01"],
            &["--samples", "--threads"],
        ),
        case(
            &[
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
            ],
            &[
                "--length-m",
                "--linear-density-kg-m",
                "--tip-mass-kg",
                "--deflection-m",
                "--ea-n",
                "--elements",
            ],
        ),
        case(
            &[
                "identify",
                "flexural",
                "--length-m",
                "0.1528",
                "--linear-density-kg-m",
                "0.5",
                "--tests",
                loading,
            ],
            &["--chamber-coefficients-m3"],
        ),
        case(
            &[
                "identify",
                "chambers",
                "--ei-n-m2",
                "0.0184",
                "--length-m",
                "0.1528",
                "--data",
                bending,
            ],
            &[
                "--ei-n-m2",
                "--length-m",
                "--linear-density-kg-m",
                "--max-pressure-kpa",
                "--elements",
            ],
        ),
        case(
            &[
                "device",
                "--mock",
                "set",
                "--pressures-kpa=1,1",
                "--hold-s",
                "0",
            ],
            &["--hold-s", "--pressures-kpa"],
        ),
        case(
            &["device", "--mock", "--boot-wait-ms", "0", "vent"],
            &[
                "--watchdog-ms",
                "--attempts",
                "--reply-timeout-ms",
                "--baud",
            ],
        ),
        case(
            &[
                "send",
                "--mock",
                pressures,
                "--allow-mismatch",
                "--rate-hz",
                "200",
            ],
            &["--rate-hz", "--base-angle-deg"],
        ),
    ]
}

#[test]
fn every_flag_with_every_hostile_value() {
    let traj = examples("examples/trajectories/S.csv");
    let pressures = examples("tests/golden/data/S-pressures.csv");
    let bending = examples("tests/golden/data/bending.csv");
    let loading = examples("tests/golden/data/loading.csv");
    let mut runs = 0;
    for c in cases(&traj, &pressures, &bending, &loading) {
        for flag in &c.flags {
            for v in HOSTILE {
                let mut args = c.base.clone();
                // A later value of the same flag replaces the earlier one for clap only
                // when the flag is not already given: drop the base's own.
                if let Some(i) = args.iter().position(|a| a == flag) {
                    args.drain(i..=i + 1);
                }
                args.retain(|a| !a.starts_with(&format!("{flag}=")));
                args.push(format!("{flag}={v}"));
                check(&args, &[]);
                runs += 1;
            }
        }
    }
    assert!(runs >= 490, "{runs}");
}

/// A CSV line of hostile fields.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("\"".to_string()),
        Just("abc".to_string()),
        Just("ok".to_string()),
        (-300.0..300.0f64).prop_map(|v| v.to_string()),
        (-0.4..0.4f64).prop_map(|v| v.to_string()),
        "[ -~]{0,8}",
    ]
}

/// A header: known and unknown columns in any order, sometimes repeated or missing.
fn header() -> impl Strategy<Value = Vec<String>> {
    let col = prop_oneof![
        Just("x_m"),
        Just("y_m"),
        Just("payload_kg"),
        Just("p1_kpa"),
        Just("p2_kpa"),
        Just("status"),
        Just("angle_deg"),
        Just("chamber"),
        Just("pressure_kpa"),
        Just("tip_mass_kg"),
        Just("deflection_m"),
        Just("junk"),
    ];
    proptest::collection::vec(col.prop_map(str::to_string), 0..6)
}

fn csv() -> impl Strategy<Value = String> {
    (
        header(),
        proptest::collection::vec(proptest::collection::vec(field(), 0..6), 0..6),
        any::<bool>(),
    )
        .prop_map(|(h, rows, provenance)| {
            let mut s = String::new();
            if provenance {
                s.push_str(
                    "# ancf track: robot=built-in robot_sha256=zz base_angle_deg=x payload_kg=0\n",
                );
            }
            s.push_str(&h.join(","));
            s.push('\n');
            for r in rows {
                s.push_str(&r.join(","));
                s.push('\n');
            }
            s
        })
}

/// A robot file: the default one with a few values replaced by hostile ones, or lines cut.
fn toml_text(default: String) -> impl Strategy<Value = String> {
    let keys = [
        "gravity_m_s2",
        "angle_deg",
        "offset_m",
        "length_m",
        "elements",
        "ei_n_m2",
        "linear_density_kg_m",
        "max_pressure_kpa",
        "ea_n",
    ];
    (
        proptest::collection::vec((0..keys.len(), field()), 0..4),
        0usize..80,
        any::<bool>(),
    )
        .prop_map(move |(edits, cut, truncate)| {
            let mut lines: Vec<String> = default.lines().map(str::to_string).collect();
            for (k, v) in edits {
                if let Some(l) = lines
                    .iter_mut()
                    .find(|l| l.starts_with(&format!("{} =", keys[k])))
                {
                    *l = format!("{} = {v}", keys[k]);
                }
            }
            if truncate && cut < lines.len() {
                lines.truncate(cut);
            }
            lines.join("\n")
        })
}

fn default_robot() -> String {
    let (code, out, _) = run(&["robot".into(), "--print-default".into()]);
    assert_eq!(code, Some(0));
    out
}

fn file(name: &str, text: &str) -> PathBuf {
    write_scratch(name, text)
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn malformed_csv_files(text in csv()) {
        let p = file("fuzz.csv", &text);
        let out = scratch("fuzz-out.csv");
        let _ = std::fs::remove_file(&out);
        check(&["track".into(), s(&p), "-o".into(), s(&out), "--allow-unreachable".into(), "--allow-branch-jumps".into()], &[&out]);
        check(&["replay".into(), s(&p), "--allow-mismatch".into()], &[]);
        check(&["identify".into(), "chambers".into(), "--ei-n-m2".into(), "0.0184".into(), "--length-m".into(), "0.1528".into(), "--data".into(), s(&p)], &[]);
        check(&["identify".into(), "flexural".into(), "--length-m".into(), "0.1528".into(), "--linear-density-kg-m".into(), "0.5".into(), "--tests".into(), s(&p)], &[]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn malformed_robot_files(text in toml_text(default_robot())) {
        let p = file("fuzz.toml", &text);
        check(&["forward".into(), "--pressures-kpa=50,-20".into(), "--robot".into(), s(&p)], &[]);
        check(&["workspace".into(), "--samples".into(), "20".into(), "--threads".into(), "1".into(), "--robot".into(), s(&p)], &[]);
    }
}
