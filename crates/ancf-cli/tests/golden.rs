//! Golden outputs: every command on the shipped examples, byte for byte.
//!
//! The files in `tests/golden/cli/` were recorded from the CLI *before* the report layer
//! refactor (issue "one request/report layer"), so this test proves a refactor changes no
//! output: text, CSV, JSON, SVG, standard error and exit codes. Timing is masked on both
//! sides (JSON keys ending in `_s`, `_us`, `_ms`; a number followed by ` s`, ` ms` or ` µs`
//! in text), and so is the scratch directory.
//!
//! A deliberate change of output re-records them:
//! `ANCF_GOLDEN_RECORD=1 cargo test --release -p ancf-cli --test golden`, and the diff of
//! `tests/golden/cli/` is then part of the change, to be read like code.

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One recorded run: a name, the arguments, and output files it writes (relative to a
/// scratch directory that `$OUT` in the arguments stands for).
struct Case {
    name: &'static str,
    args: &'static [&'static str],
    files: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        name: "robot-print-default",
        args: &["robot", "--print-default"],
        files: &[],
    },
    Case {
        name: "forward-text",
        args: &["forward", "--pressures-kpa=120,-80", "--payload-kg", "0.03"],
        files: &[],
    },
    Case {
        name: "forward-json-svg",
        args: &[
            "forward",
            "--pressures-kpa=120,-80",
            "--payload-kg",
            "0.03",
            "--json",
            "--svg",
            "$OUT/shape.svg",
        ],
        files: &["shape.svg"],
    },
    Case {
        name: "forward-torques-horizontal",
        args: &[
            "forward",
            "--torques-n-m=0.1,-0.05",
            "--base-angle-deg",
            "0",
            "--payload-kg",
            "0.02",
        ],
        files: &[],
    },
    Case {
        name: "forward-torques-horizontal-json",
        args: &[
            "forward",
            "--torques-n-m=0.1,-0.05",
            "--base-angle-deg",
            "0",
            "--payload-kg",
            "0.02",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "forward-three-section",
        args: &[
            "forward",
            "--robot",
            "examples/robots/three-section.toml",
            "--pressures-kpa=50,-50,100",
            "--json",
            "--svg",
            "$OUT/three.svg",
        ],
        files: &["three.svg"],
    },
    // Spatial robots (issue 14): text (6 decimals) and SVG (0.01 px) rather than JSON's
    // full digits, so that a faster spatial solver agreeing to 1e-9 m keeps them.
    Case {
        name: "forward-spatial-text-svg",
        args: &[
            "forward",
            "--robot",
            "examples/robots/spatial-three-chamber.toml",
            "--pressures-kpa=0,100,100,0,0,150",
            "--payload-kg",
            "0.02",
            "--svg",
            "$OUT/spatial.svg",
        ],
        files: &["spatial.svg"],
    },
    Case {
        name: "forward-spatial-negative-pressure",
        args: &[
            "forward",
            "--robot",
            "examples/robots/spatial-three-chamber.toml",
            "--pressures-kpa=-10,0,0,0,0,0",
        ],
        files: &[],
    },
    // Spatial track (issue 14 item 5): the summary (pressure to 0.1 kPa) and a refusal; the
    // full-digit pressure CSV is checked against `ancf forward` in tests/spatial_track.rs
    // instead, so that a faster spatial solver agreeing to 1e-9 m keeps these.
    Case {
        name: "track-spatial-circle-file",
        args: &[
            "track",
            "examples/trajectories/spatial-circle.csv",
            "--robot",
            "examples/robots/spatial-three-chamber.toml",
            "-o",
            "$OUT/spatial-circle-pressures.csv",
        ],
        files: &[],
    },
    Case {
        name: "track-spatial-circle-base-angle-refused",
        args: &[
            "track",
            "examples/trajectories/spatial-circle.csv",
            "--robot",
            "examples/robots/spatial-three-chamber.toml",
            "--base-angle-deg",
            "0",
        ],
        files: &[],
    },
    // Planar inverse (issue 14, the spatial arm through the toolkit: `ancf inverse` reads
    // planar robots too) and the refusal of a target of the wrong size.
    Case {
        name: "inverse-planar-text",
        args: &["inverse", "--target-m=0.05,-0.28", "--payload-kg", "0.03"],
        files: &[],
    },
    Case {
        name: "inverse-planar-three-section-all-json",
        args: &[
            "inverse",
            "--robot",
            "examples/robots/three-section.toml",
            "--target-m=0.0184,-0.455",
            "--target-angle-rad=-1.405",
            "--all",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "inverse-spatial-two-values-refused",
        args: &[
            "inverse",
            "--robot",
            "examples/robots/spatial-three-chamber.toml",
            "--target-m=0.05,-0.28",
        ],
        files: &[],
    },
    Case {
        name: "forward-paper-with-plates",
        args: &[
            "forward",
            "--robot",
            "examples/robots/paper-with-plates.toml",
            "--pressures-kpa=100,-60",
            "--payload-kg",
            "0.03",
            "--json",
            "--svg",
            "$OUT/plates.svg",
        ],
        files: &["plates.svg"],
    },
    Case {
        name: "forward-buckled-up",
        args: &[
            "forward",
            "--pressures-kpa=0,0",
            "--base-angle-deg",
            "90",
            "--payload-kg",
            "0.05",
        ],
        files: &[],
    },
    Case {
        name: "forward-over-limit",
        args: &["forward", "--pressures-kpa=250,0"],
        files: &[],
    },
    Case {
        name: "track-S",
        args: &["track", "examples/trajectories/S.csv"],
        files: &[],
    },
    Case {
        name: "track-J-file",
        args: &[
            "track",
            "examples/trajectories/J.csv",
            "-o",
            "$OUT/J-pressures.csv",
        ],
        files: &["J-pressures.csv"],
    },
    Case {
        name: "track-T-30g",
        args: &[
            "track",
            "examples/trajectories/T.csv",
            "--payload-kg",
            "0.03",
        ],
        files: &[],
    },
    Case {
        name: "track-U-json",
        args: &["track", "examples/trajectories/U.csv", "--json"],
        files: &[],
    },
    Case {
        name: "track-circle-30g-json-svg",
        args: &[
            "track",
            "examples/trajectories/circle.csv",
            "--payload-kg",
            "0.03",
            "--json",
            "--svg",
            "$OUT/circle.svg",
        ],
        files: &["circle.svg"],
    },
    Case {
        name: "track-S-horizontal-unreachable",
        args: &[
            "track",
            "examples/trajectories/S.csv",
            "--base-angle-deg",
            "0",
            "--allow-unreachable",
            "--allow-branch-jumps",
        ],
        files: &[],
    },
    Case {
        name: "replay-S",
        args: &["replay", "tests/golden/data/S-pressures.csv"],
        files: &[],
    },
    Case {
        name: "replay-S-30g-file",
        args: &[
            "replay",
            "tests/golden/data/S-pressures.csv",
            "--payload-kg",
            "0.03",
            "-o",
            "$OUT/replay.csv",
        ],
        files: &["replay.csv"],
    },
    Case {
        name: "replay-S-json-file",
        args: &[
            "replay",
            "tests/golden/data/S-pressures.csv",
            "--json",
            "-o",
            "$OUT/replay.json",
        ],
        files: &["replay.json"],
    },
    Case {
        name: "workspace-text",
        args: &[
            "workspace",
            "--payload-kg",
            "0,0.03",
            "--samples",
            "1500",
            "--threads",
            "2",
        ],
        files: &[],
    },
    Case {
        name: "workspace-json-csv-svg",
        args: &[
            "workspace",
            "--payload-kg",
            "0,0.06",
            "--samples",
            "400",
            "--threads",
            "2",
            "--json",
            "--csv",
            "$OUT/samples.csv",
            "--svg",
            "$OUT/workspace.svg",
        ],
        files: &["samples.csv", "workspace.svg"],
    },
    Case {
        name: "workspace-points-horizontal",
        args: &[
            "workspace",
            "--payload-kg",
            "0.03",
            "--samples",
            "800",
            "--base-angle-deg",
            "0",
            "--estimator",
            "points",
            "--threads",
            "1",
        ],
        files: &[],
    },
    Case {
        name: "identify-flexural-one",
        args: &[
            "identify",
            "flexural",
            "--length-m",
            "0.1528",
            "--linear-density-kg-m",
            "0.5",
            "--tip-mass-kg",
            "0.05",
            "--deflection-m=-0.0447",
        ],
        files: &[],
    },
    Case {
        name: "identify-flexural-tests-json",
        args: &[
            "identify",
            "flexural",
            "--length-m",
            "0.1528",
            "--linear-density-kg-m",
            "0.5",
            "--tests",
            "tests/golden/data/loading.csv",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "identify-flexural-toml",
        args: &[
            "identify",
            "flexural",
            "--length-m",
            "0.1528",
            "--linear-density-kg-m",
            "0.5",
            "--tests",
            "tests/golden/data/loading.csv",
            "--toml",
        ],
        files: &[],
    },
    Case {
        name: "identify-chambers-arc",
        args: &[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0184",
            "--length-m",
            "0.1528",
            "--data",
            "tests/golden/data/bending.csv",
        ],
        files: &[],
    },
    Case {
        name: "identify-chambers-model-json",
        args: &[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0184",
            "--length-m",
            "0.1528",
            "--data",
            "tests/golden/data/bending.csv",
            "--torque-from",
            "model",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "identify-chambers-cubic",
        args: &[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0184",
            "--length-m",
            "0.1528",
            "--data",
            "tests/golden/data/bending.csv",
            "--degree",
            "3",
        ],
        files: &[],
    },
    Case {
        name: "identify-chambers-quadratic-model-json",
        args: &[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0184",
            "--length-m",
            "0.1528",
            "--data",
            "tests/golden/data/bending.csv",
            "--torque-from",
            "model",
            "--degree",
            "2",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "identify-chambers-toml",
        args: &[
            "identify",
            "chambers",
            "--ei-n-m2",
            "0.0184",
            "--length-m",
            "0.1528",
            "--data",
            "tests/golden/data/bending.csv",
            "--toml",
        ],
        files: &[],
    },
    Case {
        name: "send-mock",
        args: &[
            "send",
            "--mock",
            "tests/golden/data/S-pressures.csv",
            "--rate-hz",
            "200",
        ],
        files: &[],
    },
    Case {
        name: "send-mock-json",
        args: &[
            "send",
            "--mock",
            "tests/golden/data/S-pressures.csv",
            "--rate-hz",
            "400",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "device-mock-status",
        args: &["device", "--mock", "status"],
        files: &[],
    },
];

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_dir() -> PathBuf {
    repo_root().join("tests/golden/cli")
}

/// Whether `s` is a number as the CLI prints one (`12`, `-0.5`, `1.2e-3`).
fn is_number(s: &str) -> bool {
    !s.is_empty() && s.parse::<f64>().is_ok() && s.chars().any(|c| c.is_ascii_digit())
}

/// Masks timing: in JSON the value of every key ending in `_s`, `_us` or `_ms`; in text
/// every number followed by the unit ` s`, ` ms` or ` µs`.
fn mask_timing(text: &str) -> String {
    let masked_json = mask_json_timing(&drop_late_rows(text));
    let mut out = String::with_capacity(masked_json.len());
    for (i, line) in masked_json.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&mask_text_timing(line));
    }
    out
}

/// Removes `send`'s "; N rows late (…)" clause, which depends on the machine's load.
fn drop_late_rows(text: &str) -> String {
    const CLAUSE: &str = " rows late (the link is slower than --rate-hz)";
    let mut out = text.to_string();
    while let Some(end) = out.find(CLAUSE) {
        let start = out[..end].rfind("; ").unwrap_or(end);
        out.replace_range(start..end + CLAUSE.len(), "");
    }
    out
}

fn mask_json_timing(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("\":") {
        let (head, tail) = rest.split_at(i);
        let key_start = head.rfind('"').map_or(0, |k| k + 1);
        let key = &head[key_start..];
        out.push_str(head);
        out.push_str("\":");
        let tail = &tail[2..];
        // `late` counts the rows `send` could not stream on time: it depends on the load of
        // the machine, not on the code.
        let timing =
            key.ends_with("_s") || key.ends_with("_us") || key.ends_with("_ms") || key == "late";
        if timing {
            let end = tail
                .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
                .unwrap_or(tail.len());
            if end > 0 && is_number(&tail[..end]) {
                out.push('#');
                rest = &tail[end..];
                continue;
            }
        }
        rest = tail;
    }
    out.push_str(rest);
    out
}

fn mask_text_timing(line: &str) -> String {
    let tokens: Vec<&str> = line.split(' ').collect();
    let mut out: Vec<String> = Vec::with_capacity(tokens.len());
    for (i, t) in tokens.iter().enumerate() {
        let unit = tokens
            .get(i + 1)
            .map(|u| u.trim_end_matches([',', ';', ')', '.', ':']));
        let lead = t.len() - t.trim_start_matches(['(', '[']).len();
        let (prefix, num) = t.split_at(lead);
        if matches!(unit, Some("s" | "ms" | "µs")) && is_number(num) {
            out.push(format!("{prefix}#"));
        } else {
            out.push((*t).to_string());
        }
    }
    out.join(" ")
}

/// Runs one case and renders everything it produced as one text.
fn render(case: &Case) -> String {
    let out_dir = common::scratch(&format!("golden-{}", case.name));
    let _ = std::fs::remove_dir_all(&out_dir);
    std::fs::create_dir_all(&out_dir).expect("scratch dir");
    let out_str = out_dir.to_str().expect("UTF-8 scratch path");
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| a.replace("$OUT", out_str))
        .collect();
    let o = Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(&args)
        .current_dir(repo_root())
        .output()
        .expect("the ancf binary runs");
    let clean = |s: &str| mask_timing(&s.replace(out_str, "$OUT"));
    let mut r = String::new();
    let _ = writeln!(r, "$ ancf {}", case.args.join(" "));
    let _ = writeln!(r, "--- exit {}", o.status.code().unwrap_or(-1));
    let _ = writeln!(r, "--- stdout");
    r.push_str(&clean(&String::from_utf8_lossy(&o.stdout)));
    let _ = writeln!(r, "\n--- stderr");
    r.push_str(&clean(&String::from_utf8_lossy(&o.stderr)));
    for f in case.files {
        let _ = writeln!(r, "\n--- file {f}");
        match std::fs::read_to_string(out_dir.join(f)) {
            Ok(text) => r.push_str(&clean(&text)),
            Err(e) => {
                let _ = write!(r, "(not written: {})", e.kind());
            }
        }
    }
    r.push('\n');
    let _ = std::fs::remove_dir_all(&out_dir);
    r
}

#[test]
fn masking_hides_timing_and_nothing_else() {
    assert_eq!(
        mask_timing(r#"{"solve_time_s":1.5e-5,"iterations":7,"solve_us":12.5,"x_m":0.1}"#),
        r##"{"solve_time_s":#,"iterations":7,"solve_us":#,"x_m":0.1}"##
    );
    assert_eq!(
        mask_timing("time       mean 35.1 µs, max 773.3 µs per point; total 3.6 ms incl. 1 atlas build(s) (2.2 ms)"),
        "time       mean # µs, max # µs per point; total # ms incl. 1 atlas build(s) (# ms)"
    );
    assert_eq!(
        mask_timing("sampling   2000 samples per payload, seed 1, 2 threads, cold solves, 0.10 s"),
        "sampling   2000 samples per payload, seed 1, 2 threads, cold solves, # s"
    );
    assert_eq!(
        mask_timing("tip 0.5 m, 3 sections"),
        "tip 0.5 m, 3 sections"
    );
}

#[test]
fn every_command_on_the_shipped_examples_matches_its_recording() {
    let record = std::env::var_os("ANCF_GOLDEN_RECORD").is_some();
    let dir = golden_dir();
    if record {
        std::fs::create_dir_all(&dir).expect("golden dir");
    }
    let mut differ = Vec::new();
    for case in CASES {
        let got = render(case);
        let path = dir.join(format!("{}.txt", case.name));
        if record {
            std::fs::write(&path, &got).expect("golden file written");
            continue;
        }
        let want = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!("{}: {e} (record with ANCF_GOLDEN_RECORD=1)", path.display())
        });
        if got != want {
            let line = got
                .lines()
                .zip(want.lines())
                .position(|(g, w)| g != w)
                .unwrap_or_else(|| got.lines().count().min(want.lines().count()));
            let show = |s: &str| {
                s.lines()
                    .nth(line)
                    .unwrap_or("(end)")
                    .chars()
                    .take(300)
                    .collect::<String>()
            };
            differ.push(format!(
                "{}: first difference at line {}:\n  recorded: {}\n  now:      {}",
                case.name,
                line + 1,
                show(&want),
                show(&got)
            ));
        }
    }
    assert!(differ.is_empty(), "outputs changed:\n{}", differ.join("\n"));
}
