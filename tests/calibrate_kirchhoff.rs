//! `calibrate` on poses of a *different* model than the one fitted: the exact inextensible
//! Kirchhoff rod with gravity, payload and section torques, with parameters unlike the
//! paper's and 0.3 mm of mocap noise on the markers. The held-out tip prediction is checked
//! against the noise-free exact tips. (The softening-chamber variant needs the
//! `chamber-curves` parameters of the model extensions and is not here yet.)

use ancf_core::{Robot, Solver};
use ancf_report::calibrate::{calibrate, CalibrateRequest};
use ancf_report::csv::Table;
use ancf_suite::mocap::{pose_grid, poses_csv, TrueArm};

type S = Solver<f64, 65>;

/// RMS distance between a robot's predicted tips and the exact ones, m.
fn tip_rms(robot: &Robot<f64>, poses: &[&ancf_suite::mocap::TruePose]) -> f64 {
    let solver = S::new(robot).unwrap();
    let mut ss = 0.0;
    for p in poses {
        let pa: Vec<f64> = p.pressures_kpa.iter().map(|v| v * 1e3).collect();
        let load = robot
            .load_from_pressures_pa(&pa)
            .unwrap()
            .with_payload_kg(p.payload_kg);
        let tip = solver.solve(&load).unwrap().tip();
        let exact = p.markers_m.last().unwrap();
        ss += (tip.x_m - exact[0]).powi(2) + (tip.y_m - exact[1]).powi(2);
    }
    (ss / poses.len() as f64).sqrt()
}

#[test]
fn held_out_tips_of_the_exact_rod_are_predicted_within_half_a_millimetre() {
    let arm = TrueArm::unlike_paper();
    let poses: Vec<_> = pose_grid(&[0.0, 0.03, 0.06])
        .iter()
        .map(|(p, m)| arm.pose(p, *m).unwrap())
        .collect();
    let text = poses_csv(&poses, 0.3e-3, 12);
    let table = Table::parse(&text, "kirchhoff.csv").unwrap();
    let start = Robot::paper().with_elements_per_section(8).unwrap();
    let mut request = CalibrateRequest::new(
        start,
        "paper, 8 elements",
        &table,
        &["ei", "chambers", "density"],
    );
    request.holdout = Some(0.25);
    request.seed = 3;
    let c = calibrate(&request).unwrap();
    let h = c.report.holdout.as_ref().unwrap();
    // Rows are lines 2.. in file order.
    let held: Vec<_> = h.lines.iter().map(|l| &poses[l - 2]).collect();
    assert_eq!(held.len(), 12);
    let fitted = tip_rms(&c.robot, &held);
    let before = tip_rms(&start, &held);
    println!(
        "held-out tip RMS vs exact: {:.3} mm fitted, {:.3} mm with the paper's parameters; {} LM steps, {:.1} ms",
        fitted * 1e3,
        before * 1e3,
        c.report.solver.iterations,
        c.report.solver.time_ms
    );
    for p in &c.report.parameters {
        println!(
            "  {} = {:.5e} ± {:.2e} (start {:.4e})",
            p.name,
            p.value,
            p.std_error.unwrap_or(f64::NAN),
            p.start
        );
    }
    assert!(fitted <= 0.5e-3, "fitted {fitted}");
    assert!(before >= 3e-3, "start {before}");
}
