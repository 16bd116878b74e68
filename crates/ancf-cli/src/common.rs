//! What the commands share: the robot options, output that is written as it is computed,
//! and number formatting for the text reports.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use ancf_report::robot::{load_robot, robot_with_base, LoadedRobot};
use ancf_report::{Model, Names};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub use crate::output::{commit_all, Files, Output};

/// The robot of a command: `--robot FILE` (or the built-in one) and `--base-angle-deg`.
///
/// Flattened into each command after its `--payload-kg`, where the help lists the base
/// angle; `--robot` is listed first (display order 0, the commands start theirs at 1).
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// Robot file (TOML); the built-in robot of the paper if left out.
    #[arg(long, value_name = "FILE", display_order = 0)]
    pub robot: Option<PathBuf>,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub base_angle_deg: Option<f64>,
}

impl RobotArgs {
    /// The robot file, or the built-in robot, with its label.
    pub fn load(&self) -> Result<LoadedRobot> {
        Ok(load_robot(self.robot.as_deref())?)
    }

    /// The model of `robot` with `--base-angle-deg` applied.
    pub fn model(&self, robot: &LoadedRobot) -> Result<Arc<Model>> {
        let robot = robot_with_base(&robot.robot, self.base_angle_deg, Names::Flags)?;
        Ok(Model::new(robot)?)
    }
}

/// Writes to stdout without panicking on a closed pipe.
pub fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}

/// Where a report is written as it is computed: an [`Output`] (standard output, or a file
/// prepared before the computation and renamed into place only when the command commits
/// it), with a head (a CSV header) written before the first row.
pub struct Sink {
    out: Output,
    head: Option<String>,
}

impl Sink {
    /// Rows into `out`.
    pub fn new(out: Output) -> Self {
        Sink { out, head: None }
    }

    /// The same sink, writing `head` (a CSV header) before its first row.
    #[must_use]
    pub fn with_head(mut self, head: String) -> Self {
        self.head = Some(head);
        self
    }

    /// Appends `text`.
    pub fn write(&mut self, text: &str) -> Result<()> {
        if let Some(head) = self.head.take() {
            self.out.write_str(&head)?;
        }
        self.out.write_str(text)
    }

    /// Writes out what is buffered (the head alone if there were no rows); the output is
    /// returned to be committed with the command's others.
    pub fn finish(mut self) -> Result<Output> {
        if let Some(head) = self.head.take() {
            self.out.write_str(&head)?;
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

/// A JSON object `{"<rows>":[row,row,…],"summary":{…}}` written row by row: byte for byte
/// what serialising the whole object at once gives.
pub struct JsonRows {
    sink: Sink,
    rows: usize,
}

impl JsonRows {
    /// The object with its list of rows under `key` (written with the first row).
    pub fn start(sink: Sink, key: &str) -> Result<Self> {
        let head = format!("{{{}:[", serde_json::to_string(key)?);
        Ok(JsonRows {
            sink: sink.with_head(head),
            rows: 0,
        })
    }

    /// Appends a row.
    pub fn row(&mut self, row: &impl serde::Serialize) -> Result<()> {
        let text = serde_json::to_string(row)?;
        if self.rows > 0 {
            self.sink.write(",")?;
        }
        self.rows += 1;
        self.sink.write(&text)
    }

    /// Ends the list, writes the summary and a newline; returns the output to commit.
    pub fn finish(mut self, summary: &impl serde::Serialize) -> Result<Output> {
        let text = serde_json::to_string(summary)?;
        self.sink.write(&format!("],\"summary\":{text}}}\n"))?;
        self.sink.finish()
    }
}

/// One JSON object and a newline.
pub fn json_line(value: &impl serde::Serialize) -> Result<String> {
    let mut text = serde_json::to_string(value)?;
    text.push('\n');
    Ok(text)
}

/// A progress bar of `total` `unit`s on stderr, only when stderr is a terminal and not
/// `quiet` (never in a pipe, a log or a test).
pub fn progress(total: u64, label: &str, unit: &str, quiet: bool) -> Option<ProgressBar> {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let template = format!("{label} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{per_sec}}, eta {{eta}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}

/// Notes printed one by one before the rest are only counted: thousands of warning lines
/// hide the one that matters.
pub const NOTES_SHOWN: usize = 10;

/// Per-row warnings on stderr: the first [`NOTES_SHOWN`] in full, then only counted.
#[derive(Default)]
pub struct Notes {
    seen: usize,
}

impl Notes {
    /// Prints `note` unless enough were.
    pub fn add(&mut self, note: &str) {
        self.seen += 1;
        if self.seen <= NOTES_SHOWN {
            eprintln!("{note}");
        }
    }

    /// The line that says how many were not printed, if any were not.
    pub fn rest(&self, what: &str) -> Option<String> {
        (self.seen > NOTES_SHOWN).then(|| {
            format!(
                "warning: {} more {what} not listed one by one ({} in all)",
                self.seen - NOTES_SHOWN,
                self.seen
            )
        })
    }
}

/// `n` and the noun, plural unless `n` is 1: "1 point", "2 points", "0 rows".
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Values joined with ", " at a fixed number of decimals.
pub fn join(values: &[f64], decimals: usize) -> String {
    values
        .iter()
        .map(|v| format!("{v:.decimals$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A number with at most `decimals` decimals, trailing zeros removed (`0.03`, `-90`; never
/// `-0`).
pub fn trim(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_singular_at_one() {
        assert_eq!(count(1, "point"), "1 point");
        assert_eq!(count(0, "row"), "0 rows");
        assert_eq!(count(2, "section"), "2 sections");
    }

    #[test]
    fn trim_formats() {
        assert_eq!(trim(-90.0, 1), "-90");
        assert_eq!(trim(0.03, 3), "0.03");
        assert_eq!(trim(-0.0, 3), "0");
        assert_eq!(trim(12.5, 3), "12.5");
        assert_eq!(trim(30.0, 0), "30");
    }

    #[test]
    fn streamed_json_is_the_whole_objects() {
        #[derive(serde::Serialize)]
        struct Whole {
            points: Vec<[u8; 2]>,
            summary: [u8; 1],
        }
        let dir = std::env::temp_dir().join(format!("ancf-json-rows-{}", std::process::id()));
        for points in [vec![], vec![[1, 2]], vec![[1, 2], [3, 4]]] {
            let out = Files::new([]).output(&dir, "JSON file").unwrap();
            let mut j = JsonRows::start(Sink::new(out), "points").unwrap();
            for p in &points {
                j.row(p).unwrap();
            }
            j.finish(&[9u8]).unwrap().commit().unwrap();
            let whole = json_line(&Whole {
                points,
                summary: [9],
            })
            .unwrap();
            assert_eq!(std::fs::read_to_string(&dir).unwrap(), whole);
        }
        let _ = std::fs::remove_file(&dir);
    }
}
