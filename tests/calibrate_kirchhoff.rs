//! `calibrate` on poses of a *different* model than the one fitted: the exact inextensible
//! Kirchhoff rod with gravity, payload and section torques, with parameters unlike the
//! paper's and 0.3 mm of mocap noise on the markers. The held-out tip prediction is checked
//! against the noise-free exact tips: with linear chambers; with softening chambers, where
//! the linear fit leaves a visible error that `chamber-curves` removes; and with end plates,
//! fitted with `plates` from a start without any.

use ancf_core::{Robot, Solver};
use ancf_report::calibrate::{calibrate, CalibrateRequest, Calibration};
use ancf_report::csv::Table;
use ancf_suite::mocap::{pose_grid, poses_csv, TrueArm, TruePose};

type S = Solver<f64, 65>;

/// RMS distance between a robot's predicted tips and the exact ones, m.
fn tip_rms(robot: &Robot<f64>, poses: &[&TruePose]) -> f64 {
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

/// The paper's robot with 8 elements per section: every fit's start.
fn start() -> Robot<f64> {
    Robot::paper().with_elements_per_section(8).unwrap()
}

/// Fits `fit` from the paper's parameters to the 48 poses of `arm` (0.3 mm noise, a quarter
/// held out): the calibration and the held-out tip RMS against the exact tips, fitted and
/// with the start parameters.
fn held_out(arm: &TrueArm, fit: &[&str]) -> (Calibration, f64, f64) {
    let poses: Vec<_> = pose_grid(&[0.0, 0.03, 0.06])
        .iter()
        .map(|(p, m)| arm.pose(p, *m).unwrap())
        .collect();
    let text = poses_csv(&poses, 0.3e-3, 12);
    let table = Table::parse(&text, "kirchhoff.csv").unwrap();
    let mut request = CalibrateRequest::new(start(), "paper, 8 elements", &table, fit);
    request.holdout = Some(0.25);
    request.seed = 3;
    let c = calibrate(&request).unwrap();
    let h = c.report.holdout.as_ref().unwrap();
    // Rows are lines 2.. in file order.
    let held: Vec<_> = h.lines.iter().map(|l| &poses[l - 2]).collect();
    assert_eq!(held.len(), 12);
    assert!(c.report.left_out.is_empty(), "{:?}", c.report.left_out);
    let fitted = tip_rms(&c.robot, &held);
    let before = tip_rms(&start(), &held);
    println!(
        "{fit:?}: held-out tip RMS vs exact: {:.3} mm fitted, {:.3} mm with the paper's parameters; {} LM steps, {:.1} ms",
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
    (c, fitted, before)
}

#[test]
fn held_out_tips_of_the_exact_rod_are_predicted_within_half_a_millimetre() {
    let (_, fitted, before) = held_out(&TrueArm::unlike_paper(), &["ei", "chambers", "density"]);
    assert!(fitted <= 0.5e-3, "fitted {fitted}");
    assert!(before >= 3e-3, "start {before}");
}

#[test]
fn softening_chambers_need_the_chamber_curves() {
    // Each chamber gives 15 % less torque at 180 kPa than its linear part: linear chambers
    // fitted to it leave a visible error, the quadratic terms remove it.
    let arm = TrueArm::unlike_paper_softening(0.15);
    let (_, linear, before) = held_out(&arm, &["ei", "chambers", "density"]);
    let (c, curves, _) = held_out(&arm, &["ei", "chambers", "density", "chamber-curves"]);
    assert!(curves <= 0.5e-3, "with chamber-curves {curves}");
    assert!(
        linear >= 1e-3 && linear >= 3.0 * curves,
        "linear {linear}, curves {curves}"
    );
    assert!(before >= 3e-3, "start {before}");
    // The fitted curves soften, as the truth's (Q of the opposite sign of S).
    for p in &c.report.parameters {
        if let Some(j) = p
            .name
            .strip_prefix("section1.chamber_quadratic_m3_per_kpa[")
        {
            let s = if j.starts_with('0') { 1.0 } else { -1.0 };
            assert!(p.value * s < 0.0, "{p:?}");
        }
    }
}

#[test]
fn end_plates_are_fitted_from_none() {
    // The true arm has end plates (22 mm / 35 g, 15 mm / 20 g), the start has none.
    let arm = TrueArm::unlike_paper_with_plates();
    let (_, without, _) = held_out(&arm, &["ei", "chambers", "density"]);
    let (c, with, before) = held_out(&arm, &["ei", "chambers", "density", "plates"]);
    assert!(with <= 0.5e-3, "with plates {with}");
    assert!(without >= 3.0 * with, "without {without}, with {with}");
    assert!(before >= 3e-3, "start {before}");
    let length = |name: &str| {
        c.report
            .parameters
            .iter()
            .find(|p| p.name == name)
            .unwrap()
            .value
    };
    for (name, want) in [
        ("section1.plate_length_m", 0.022),
        ("section2.plate_length_m", 0.015),
    ] {
        assert!(
            (length(name) - want).abs() < 3e-3,
            "{name}: {}",
            length(name)
        );
    }
}
