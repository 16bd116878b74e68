//! Writes `examples/data/poses.csv`: 48 static poses (4 × 4 signed pressure pairs at 0, 30
//! and 60 g) of the exact Kirchhoff rod `ancf_suite::mocap::TrueArm::unlike_paper()`, with
//! 0.3 mm of Gaussian noise on the section-joint and tip markers (seed 12), and a `frame`
//! column as a mocap export has. Try it with
//! `ancf calibrate --data examples/data/poses.csv --fit ei,chambers,density --holdout 0.25`.
//!
//! `cargo run --release --example calibration_data [-- OUT.csv]`

use ancf_suite::mocap::{pose_grid, poses_csv, TrueArm};

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/data/poses.csv".into());
    let arm = TrueArm::unlike_paper();
    let poses: Vec<_> = pose_grid(&[0.0, 0.03, 0.06])
        .iter()
        .map(|(p, m)| match arm.pose(p, *m) {
            Ok(pose) => pose,
            Err(e) => {
                eprintln!("error: the exact rod at {p:?} kPa, {m} kg: {e}");
                std::process::exit(1);
            }
        })
        .collect();
    let text = format!(
        "# 48 poses of the exact Kirchhoff rod (ancf_suite::mocap::TrueArm::unlike_paper), 0.3 mm noise;\n# written by examples/calibration_data.rs\n{}",
        poses_csv(&poses, 0.3e-3, 12)
    );
    if let Err(e) = std::fs::write(&out, text) {
        eprintln!("error: cannot write {out}: {e}");
        std::process::exit(1);
    }
    println!("wrote {out}: {} poses", poses.len());
}
