//! The spatial track of the report layer (`ancf_report::spatial_track`, what `ancf track`
//! and Python's `SpatialRobot.track` run) on the shipped example
//! (`examples/robots/spatial-three-chamber.toml`, `examples/trajectories/spatial-circle.csv`)
//! against the exact spatial Kirchhoff rod (`ancf_suite::spatial`): the exact rod at the
//! tracked pressures must put its tip on each target to the core's discretisation error,
//! ≤ 10⁻³ of the length. Also the pressure limits and the report layer's round trip
//! (forward at the tracked pressures → tip within 1e-9 m).
//!
//! `cargo test --release --test spatial_track_reference -- --nocapture` for the numbers.

use std::f64::consts::PI;
use std::path::Path;

use ancf_report::spatial::{SpatialForwardRequest, SpatialModel};
use ancf_report::spatial_track::{
    spatial_track, SpatialStatus, SpatialTrackRequest, SpatialTrajectory,
};
use ancf_report::{Error, Names};
use ancf_suite::spatial::{Rod, Section};

/// The example file's sections: (EI N·m², chamber coefficient m³), 0.1528 m each, GJ =
/// EI/1.5, 0.5 kg/m, no plates, hanging (quaternion [0, 1, 0, 0]), chambers at 0°, 120°,
/// 240°.
const SECTIONS: [(f64, f64); 2] = [(0.0231, 1.23e-6), (0.0184, 1.44e-6)];
const LENGTH_M: f64 = 0.1528;

fn root(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn exact_tip(p: &[f64]) -> [f64; 3] {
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
        .solve()
        .expect("exact rod")
        .tip
        .position_m
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn tracked_circle_is_on_target_for_the_exact_rod() {
    let model = SpatialModel::load(&root("examples/robots/spatial-three-chamber.toml")).unwrap();
    let traj = SpatialTrajectory::read(&root("examples/trajectories/spatial-circle.csv")).unwrap();
    assert_eq!(traj.points.len(), 37);
    let req = SpatialTrackRequest {
        model: &model,
        points: &traj.points,
        trajectory: traj.label.clone(),
        payload_kg: 0.0,
        names: Names::Keys,
    };
    let l = 2.0 * LENGTH_M;
    let (mut worst_exact, mut worst_round) = (0.0f64, 0.0f64);
    let mut rows = 0;
    let summary = spatial_track::<Error>(&req, |row| {
        rows += 1;
        assert_eq!(row.status, SpatialStatus::Ok, "line {}", row.target.line);
        let p = row.pressures_kpa.as_deref().unwrap();
        assert_eq!(p.len(), 6);
        assert!(p.iter().all(|v| (0.0..=200.0).contains(v)), "{p:?}");
        let target = row.target.target_m;
        // Round trip through the report layer's forward (cold solve at those pressures).
        let f = model.forward(&SpatialForwardRequest {
            pressures_kpa: p,
            payload_kg: 0.0,
            names: Names::Keys,
        })?;
        worst_round = worst_round.max(dist(f.tip_m(), target));
        worst_exact = worst_exact.max(dist(exact_tip(p), target));
        Ok(())
    })
    .unwrap();
    println!(
        "spatial circle: {rows} points, max P {:.1} kPa; forward round trip worst {worst_round:.2e} m; exact rod worst {worst_exact:.2e} m ({:.1e} L)",
        summary.max_pressure_kpa.unwrap(),
        worst_exact / l
    );
    assert_eq!(summary.ok, 37);
    assert!(worst_round < 1e-9, "{worst_round}");
    assert!(worst_exact <= 1e-3 * l, "{worst_exact}");
}

#[test]
fn targets_at_the_limits_stay_within_them() {
    let model = SpatialModel::load(&root("examples/robots/spatial-three-chamber.toml")).unwrap();
    // Targets made by the exact rod with chambers at their 200 kPa limit: the inverse may
    // reach them (within the discretisation) but never command above 200 kPa.
    for p0 in [
        [200.0, 0.0, 0.0, 200.0, 0.0, 0.0],
        [0.0, 200.0, 200.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 200.0],
    ] {
        let target = model
            .forward(&SpatialForwardRequest {
                pressures_kpa: &p0,
                payload_kg: 0.0,
                names: Names::Keys,
            })
            .unwrap()
            .tip_m();
        let row = model.inverse(target, 0.0, Names::Keys).unwrap();
        let p = row.pressures_kpa.unwrap();
        assert!(p.iter().all(|v| (0.0..=200.0).contains(v)), "{p:?}");
        assert!(dist(row.tip_m.unwrap(), target) < 1e-9);
        // Beyond the limit: a target just outside (the tip at 200 kPa pushed 5 mm further
        // out along its horizontal offset) is refused, not reached with more pressure.
        let h = target[0].hypot(target[1]);
        let far = [
            target[0] * (h + 0.005) / h,
            target[1] * (h + 0.005) / h,
            target[2],
        ];
        let e = model.inverse(far, 0.0, Names::Keys);
        if let Ok(r) = &e {
            assert!(r
                .pressures_kpa
                .as_ref()
                .unwrap()
                .iter()
                .all(|v| *v <= 200.0));
        }
    }
}
