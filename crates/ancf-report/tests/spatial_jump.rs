//! Branch jumps of the spatial track (`ancf_report::spatial_track::continuity`):
//! - the known jump — the horizontal arm's vertical 1.5 cm circle, point 35, where the
//!   branch it follows from the cold start ends — is reported, and it is a real
//!   discontinuity: fresh cold forward solves at the two neighbouring answers put both tips
//!   on their targets 0.8 mm apart with backbones centimetres apart, and a re-track of the
//!   step in 64 sub-steps still changes a pressure by tens of kPa in one sub-step;
//! - smooth tracks report none: the shipped circle, the hanging arm's 4 cm circle, the
//!   horizontal arm's 5 mm circle and a three-section pointing circle.
//!
//! `cargo test --release -p ancf-report --test spatial_jump -- --nocapture` for numbers.

use ancf_core::nalgebra::Vector3;
use ancf_core::SpatialSolver;
use ancf_report::spatial::SpatialModel;
use ancf_report::spatial_track::{
    spatial_track, SpatialStatus, SpatialTarget, SpatialTrackRequest, SpatialTrackRow,
    SpatialTrackSummary, SpatialTrajectory,
};
use ancf_report::{Error, Names};
use ancf_robot_file::spatial::parse_spatial_robot;

/// The core tests' arm (`crates/ancf-core/tests/spatial_inverse.rs`): plates, base offset,
/// GJ = EI/1.5 (the file's default), with `sections` sections and this base quaternion.
fn arm(quaternion: [f64; 4], sections: usize) -> SpatialModel {
    let mut text = format!(
        "dimensions = 3\ngravity_m_s2 = [0.0, 0.0, -9.81]\n[base]\norientation_quaternion = [{}, {}, {}, {}]\noffset_m = 0.011\n",
        quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    );
    for (ei, s) in [(0.0231, 1.3e-6), (0.0184, 1.45e-6), (0.0184, 1.45e-6)]
        .iter()
        .take(sections)
    {
        text.push_str(&format!(
            "[[section]]\nlength_m = 0.1528\nei_n_m2 = {ei}\nlinear_density_kg_m = 0.5\nmax_pressure_kpa = 200.0\nplate_length_m = 0.011\nplate_mass_kg = 0.010\n"
        ));
        for a in [0.0, 120.0, 240.0] {
            text.push_str(&format!(
                "[[section.chamber]]\nangle_deg = {a}\ncoefficient_m3 = {s}\n"
            ));
        }
    }
    SpatialModel {
        spec: parse_spatial_robot(&text).expect("valid robot"),
        label: "test arm".into(),
    }
}

fn horizontal() -> SpatialModel {
    let h = 0.5f64.sqrt();
    arm([h, 0.0, h, 0.0], 2)
}

fn hanging(sections: usize) -> SpatialModel {
    arm([0.0, 1.0, 0.0, 0.0], sections)
}

const PAYLOAD: f64 = 0.03;

fn solver(model: &SpatialModel, payload_kg: f64) -> SpatialSolver<f64> {
    SpatialSolver::new(model.spec.robot.with_payload(payload_kg).unwrap())
}

fn points(targets: &[[f64; 3]], directions: Option<&[[f64; 3]]>) -> Vec<SpatialTarget> {
    targets
        .iter()
        .enumerate()
        .map(|(i, t)| SpatialTarget {
            line: i,
            t_s: None,
            target_m: *t,
            direction: directions.map(|d| d[i]),
        })
        .collect()
}

fn track(
    model: &SpatialModel,
    pts: &[SpatialTarget],
    payload_kg: f64,
) -> (Vec<SpatialTrackRow>, SpatialTrackSummary) {
    let req = SpatialTrackRequest {
        model,
        points: pts,
        trajectory: "test".into(),
        payload_kg,
        names: Names::Keys,
    };
    let mut rows = Vec::new();
    let s = spatial_track::<Error>(&req, |r| {
        rows.push(r.clone());
        Ok(())
    })
    .unwrap();
    (rows, s)
}

fn arr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The horizontal arm's vertical circle: 1.5 cm, 8 mm closer to the base than the straight
/// tip, 120 points (the core test's).
fn vertical_circle(model: &SpatialModel) -> Vec<[f64; 3]> {
    let straight = solver(model, PAYLOAD)
        .solve(&[0.0; 6])
        .unwrap()
        .tip
        .position_m;
    let centre = straight - Vector3::x() * 0.008;
    (0..=120)
        .map(|k| {
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / 120.0;
            arr(centre + (Vector3::y() * a.cos() + Vector3::z() * a.sin()) * 0.015)
        })
        .collect()
}

fn max_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn backbone_gap(s: &mut SpatialSolver<f64>, p: &[f64], q: &[f64]) -> (f64, [f64; 3], [f64; 3]) {
    let a = s.solve_cold(p).unwrap();
    let b = s.solve_cold(q).unwrap();
    let gap = a
        .backbone()
        .iter()
        .zip(b.backbone())
        .fold(0.0f64, |m, (x, y)| {
            m.max((x.position_m - y.position_m).norm())
        });
    (gap, arr(a.tip.position_m), arr(b.tip.position_m))
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn the_horizontal_arms_known_jump_is_reported_and_real() {
    let model = horizontal();
    let targets = vertical_circle(&model);
    let (rows, s) = track(&model, &points(&targets, None), PAYLOAD);
    let jumps: Vec<usize> = rows
        .iter()
        .filter(|r| r.status == SpatialStatus::BranchJump)
        .map(|r| r.target.line)
        .collect();
    println!("branch jumps at {jumps:?}: {:?}", rows[35].reason);
    assert_eq!(jumps, [35]);
    assert_eq!(s.branch_jumps, 1);
    assert_eq!(s.first_branch_jump_lines, [35]);
    assert_eq!(s.ok + s.branch_jumps + s.unreachable + s.failed, s.points);
    assert!(rows[35]
        .reason
        .as_deref()
        .unwrap()
        .contains("as much as its sensitivity predicts"));
    // The jump's row is reached: pressures and tip given, within the limits.
    let (p34, p35) = (
        rows[34].pressures_kpa.clone().unwrap(),
        rows[35].pressures_kpa.clone().unwrap(),
    );
    assert!(p35.iter().all(|p| (0.0..=200.0).contains(p)));
    // Independent: fresh cold forward solves at the two answers' pressures. Both tips are on
    // their targets, 0.79 mm apart; the backbones are far more apart than that.
    let step = dist(targets[34], targets[35]);
    let mut fresh = solver(&model, PAYLOAD);
    let (gap, t34, t35) = backbone_gap(&mut fresh, &p34, &p35);
    println!(
        "point 34 -> 35: target step {:.2} mm, pressures change by {:.1} kPa, backbones {:.1} mm apart",
        step * 1e3,
        max_change(&p34, &p35),
        gap * 1e3
    );
    assert!(dist(t34, targets[34]) < 1e-8 && dist(t35, targets[35]) < 1e-8);
    assert!(gap > 20.0 * step, "gap {gap} for a step {step}");
    assert!(max_change(&p34, &p35) > 50.0);
    // Independent: the same step re-tracked in 64 sub-steps (from the same point 34) still
    // changes some pressure by more than 50 kPa in a single sub-step (a continuous branch
    // would change by about 79/64 kPa): the two answers are not connected.
    let mut fine: Vec<[f64; 3]> = targets[..=34].to_vec();
    for k in 1..=64 {
        let f = k as f64 / 64.0;
        fine.push([0, 1, 2].map(|i| targets[34][i] + f * (targets[35][i] - targets[34][i])));
    }
    let (fine_rows, _) = track(&model, &points(&fine, None), PAYLOAD);
    let p: Vec<Vec<f64>> = fine_rows[34..]
        .iter()
        .map(|r| r.pressures_kpa.clone().expect("every sub-step is reached"))
        .collect();
    assert_eq!(p[0], p34);
    let largest = p
        .windows(2)
        .map(|w| max_change(&w[0], &w[1]))
        .fold(0.0f64, f64::max);
    let flagged = fine_rows[35..]
        .iter()
        .filter(|r| r.status == SpatialStatus::BranchJump)
        .count();
    println!(
        "re-tracked in 64 sub-steps: largest sub-step change {largest:.1} kPa, {flagged} flagged"
    );
    assert!(largest > 50.0, "largest sub-step change {largest}");
    assert_eq!(flagged, 1);
}

fn assert_smooth(name: &str, rows: &[SpatialTrackRow], s: &SpatialTrackSummary) {
    let mut worst = 0.0f64;
    for w in rows.windows(2) {
        if let (Some(a), Some(b)) = (&w[0].pressures_kpa, &w[1].pressures_kpa) {
            worst = worst.max(max_change(a, b));
        }
    }
    println!(
        "{name}: {} points, {} ok, largest neighbour change {worst:.2} kPa",
        s.points, s.ok
    );
    assert_eq!(s.branch_jumps, 0, "{name}: {:?}", s.first_branch_jump_lines);
    assert_eq!(s.ok, s.points, "{name}");
    // Independent of the criterion: neighbours are close.
    assert!(worst <= 15.0, "{name}: {worst} kPa");
}

#[test]
fn smooth_tracks_report_no_jump() {
    // The shipped circle on the shipped robot.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model =
        SpatialModel::load(format!("{root}/examples/robots/spatial-three-chamber.toml").as_ref())
            .unwrap();
    let traj = SpatialTrajectory::read(
        format!("{root}/examples/trajectories/spatial-circle.csv").as_ref(),
    )
    .unwrap();
    let (rows, s) = track(&model, &traj.points, 0.0);
    assert_smooth("spatial-circle.csv", &rows, &s);

    // The hanging arm's 4 cm circle.
    let model = hanging(2);
    let straight = solver(&model, PAYLOAD)
        .solve(&[0.0; 6])
        .unwrap()
        .tip
        .position_m;
    let centre = straight + Vector3::z() * 0.008;
    let t: Vec<[f64; 3]> = (0..=120)
        .map(|k| {
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / 120.0;
            arr(centre + (Vector3::x() * a.cos() + Vector3::y() * a.sin()) * 0.04)
        })
        .collect();
    let (rows, s) = track(&model, &points(&t, None), PAYLOAD);
    assert_smooth("hanging 4 cm circle", &rows, &s);

    // The horizontal arm's 5 mm circle around its tip at 50/30/0 | 50/30/0 kPa.
    let model = horizontal();
    let eq = solver(&model, PAYLOAD)
        .solve(&[50.0, 30.0, 0.0, 50.0, 30.0, 0.0])
        .unwrap();
    let c = eq.tip.position_m;
    let tangent: Vector3<f64> = eq.tip.rotation.column(2).into_owned();
    let u = tangent.cross(&Vector3::z()).normalize();
    let v = tangent.cross(&u);
    let t: Vec<[f64; 3]> = (0..=120)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 120.0;
            arr(c + (u * a.cos() + v * a.sin()) * 0.005)
        })
        .collect();
    let (rows, s) = track(&model, &points(&t, None), PAYLOAD);
    assert_smooth("horizontal 5 mm circle", &rows, &s);

    // The three-section pointing circle (3 cm, the tangent tilted 15° outwards).
    let model = hanging(3);
    let straight = solver(&model, PAYLOAD)
        .solve(&[0.0; 9])
        .unwrap()
        .tip
        .position_m;
    let centre = straight + Vector3::z() * 0.008;
    let tilt = 15f64.to_radians();
    let (mut t, mut d) = (Vec::new(), Vec::new());
    for k in 0..=120 {
        let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / 120.0;
        let radial = Vector3::new(a.cos(), a.sin(), 0.0);
        t.push(arr(centre + radial * 0.03));
        d.push(arr(radial * tilt.sin() - Vector3::z() * tilt.cos()));
    }
    let (rows, s) = track(&model, &points(&t, Some(&d)), PAYLOAD);
    assert_smooth("pointing circle", &rows, &s);
}
