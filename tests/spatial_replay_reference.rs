//! The spatial replay of the report layer (`ancf_report::spatial_replay`, what `ancf replay`
//! and Python's `SpatialRobot.replay` run) on the shipped example robot against the exact
//! spatial Kirchhoff rod (`ancf_suite::spatial`): a pressure sequence with payload changes,
//! warm-started row to row, must put every tip where the exact rod at the row's pressures
//! and payload puts it, to the core's discretisation error (≤ 10⁻³ of the length), and the
//! warm start must change nothing (each tip = the cold forward solve's, to 1e-9 m).
//!
//! `cargo test --release --test spatial_replay_reference -- --nocapture` for the numbers.

use std::f64::consts::PI;
use std::path::Path;

use ancf_report::spatial::{SpatialForwardRequest, SpatialModel};
use ancf_report::spatial_replay::{spatial_replay, SpatialPressureRow, SpatialReplayStatus};
use ancf_report::{Error, Names};
use ancf_suite::spatial::{Rod, Section};

/// The example file's sections: (EI N·m², chamber coefficient m³), 0.1528 m each, GJ =
/// EI/1.5, 0.5 kg/m, no plates, hanging (quaternion [0, 1, 0, 0]), chambers at 0°, 120°,
/// 240°.
const SECTIONS: [(f64, f64); 2] = [(0.0231, 1.23e-6), (0.0184, 1.44e-6)];
const LENGTH_M: f64 = 0.1528;

fn exact_tip(p: &[f64], payload_kg: f64) -> [f64; 3] {
    let sections = SECTIONS
        .iter()
        .enumerate()
        .map(|(i, &(ei, s))| {
            (0..3).fold(
                Section::new(LENGTH_M, ei, ei / 1.5).with_density(0.5),
                |sec, j| sec.with_chamber(2.0 * PI * j as f64 / 3.0, 1000.0 * p[3 * i + j] * s),
            )
        })
        .collect();
    Rod::new(sections, [0.0, 1.0, 0.0, 0.0])
        .with_gravity([0.0, 0.0, -9.81])
        .with_payload(payload_kg)
        .solve()
        .expect("exact rod")
        .tip
        .position_m
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn replayed_tips_are_the_exact_rods() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = SpatialModel::load(&root.join("examples/robots/spatial-three-chamber.toml"))
        .expect("example robot");
    // A sweep of the bending direction at growing pressure, a skipped row, and a payload
    // added half way (the replay restarts from rest for it).
    let mut rows: Vec<SpatialPressureRow> = (0..24)
        .map(|k| {
            let a = k as f64 / 24.0 * 2.0 * PI;
            let p = |phase: f64, amp: f64| (amp * (a - phase).cos()).max(0.0);
            let pressures = vec![
                p(0.0, 120.0),
                p(2.0 * PI / 3.0, 120.0),
                p(4.0 * PI / 3.0, 120.0),
                p(PI, 60.0 + 4.0 * k as f64),
                p(PI + 2.0 * PI / 3.0, 60.0 + 4.0 * k as f64),
                p(PI + 4.0 * PI / 3.0, 60.0 + 4.0 * k as f64),
            ];
            SpatialPressureRow {
                line: k + 1,
                t_s: Some(0.1 * k as f64),
                pressures_kpa: Some(pressures),
                payload_kg: Some(if k < 12 { 0.0 } else { 0.03 }),
                reference_m: None,
                status: None,
            }
        })
        .collect();
    rows[7].pressures_kpa = None;
    let l = 2.0 * LENGTH_M;
    let (mut worst_exact, mut worst_cold) = (0.0f64, 0.0f64);
    let mut from_rest = Vec::new();
    let summary = spatial_replay::<Error>(&model, &rows, 0.0, Names::Keys, |r| {
        let Some(p) = r.input.pressures_kpa.as_deref() else {
            assert!(matches!(r.status, SpatialReplayStatus::Skipped(_)));
            return Ok(());
        };
        assert_eq!(r.status, SpatialReplayStatus::Ok, "row {}", r.input.line);
        if r.from_rest {
            from_rest.push(r.input.line);
        }
        let tip = r.tip_m().expect("solved");
        worst_exact = worst_exact.max(dist(tip, exact_tip(p, r.payload_kg)));
        let cold = model.forward(&SpatialForwardRequest {
            pressures_kpa: p,
            payload_kg: r.payload_kg,
            names: Names::Keys,
        })?;
        worst_cold = worst_cold.max(dist(tip, cold.tip_m()));
        Ok(())
    })
    .expect("replay");
    println!(
        "spatial replay: {} rows ({} solved, {} skipped); warm vs cold worst {worst_cold:.2e} m; exact rod worst {worst_exact:.2e} m ({:.1e} L); mean {:.1} µs a row",
        summary.rows,
        summary.solved,
        summary.skipped,
        worst_exact / l,
        summary.mean_solve_us
    );
    assert_eq!((summary.rows, summary.solved, summary.skipped), (24, 23, 1));
    assert_eq!(
        from_rest,
        [1, 13],
        "from rest: the first row and the new payload"
    );
    assert!(worst_cold < 1e-9, "{worst_cold}");
    assert!(worst_exact <= 1e-3 * l, "{worst_exact}");
}
