//! What every CLI test file needs: run the built binary, read its output, write scratch files.
// Each test binary uses its own subset.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the built `ancf` binary with `args`.
pub fn ancf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ancf"))
        .args(args)
        .output()
        .expect("the ancf binary runs")
}

/// Its standard output.
pub fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

/// Its standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("stderr is UTF-8")
}

/// A fresh path in Cargo's scratch directory, distinct per test binary and process.
pub fn scratch(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ))
}

/// Writes `text` to a scratch file and returns its path.
pub fn write_scratch(name: &str, text: &str) -> PathBuf {
    let p = scratch(name);
    std::fs::write(&p, text).expect("scratch file written");
    p
}

/// A file under the repository's `examples/` folder (`robots/paper.toml`, …).
pub fn example(path: &str) -> String {
    format!("{}/../../examples/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs `ancf` with `args`, which must succeed and print one JSON object, and parses it.
pub fn json(args: &[&str]) -> serde_json::Value {
    let o = ancf(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("--json prints one JSON object")
}

/// A JSON array of three numbers as `[x, y, z]`.
pub fn vec3(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    [0, 1, 2].map(|i| a[i].as_f64().unwrap())
}
