//! The spatial position inverse (`SpatialInverse`, minimum `Σ (p/p_max)²`) on the paper arm
//! with three chambers per section (2 sections, 24 unknowns, GJ = EI/1.5, plates, 0.5 kg/m,
//! 30 g payload), hanging: a warm trajectory point (the next of 120 points on a 4 cm circle,
//! 2.1 mm apart, starting from the previous point's pressures and equilibrium), and a cold
//! solve from zero pressure. Target (issue 14): warm point ≤ 50 µs. Also the pointing
//! inverse (`solve_pointing`, tip position and tangent) of a three-section arm (the paper's
//! sections with the third repeated): a warm point of a 3 cm circle with the tangent tilted
//! 15° outwards (120 points), and a cold solve.
//! `cargo bench --bench spatial_inverse`.

use std::hint::black_box;

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialInverse, SpatialRobot, SpatialSection, SpatialSolver};
use criterion::{criterion_group, criterion_main, Criterion};

fn arm() -> SpatialRobot<f64> {
    arm_of(2)
}

fn arm_of(count: usize) -> SpatialRobot<f64> {
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&sections[..count], [0.0, 1.0, 0.0, 0.0])
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .expect("valid arm")
}

fn bench(c: &mut Criterion) {
    let robot = arm();
    let straight = SpatialSolver::new(robot)
        .solve(&[0.0; 6])
        .expect("forward")
        .tip
        .position_m;
    let n = 120;
    let circle: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            straight + Vector3::new(0.04 * a.cos(), 0.04 * a.sin(), 0.008)
        })
        .collect();
    let mut group = c.benchmark_group("spatial inverse");
    // Warm: each iteration solves the next point of the circle (cycling), so the start is
    // always the neighbouring point's answer, as in tracking.
    let mut inv = SpatialInverse::new(robot, &[200.0; 6]).expect("limits");
    inv.solve(circle[0]).expect("first point");
    let mut k = 0;
    group.bench_function("warm trajectory point (4 cm circle, 120 points)", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            inv.solve(black_box(circle[k])).expect("tracks")
        })
    });
    let mut inv = SpatialInverse::new(robot, &[200.0; 6]).expect("limits");
    group.bench_function("cold, from zero pressure", |b| {
        b.iter(|| {
            inv.reset();
            inv.solve(black_box(circle[30])).expect("converges")
        })
    });
    let robot = arm_of(3);
    let straight = SpatialSolver::new(robot)
        .solve(&[0.0; 9])
        .expect("forward")
        .tip
        .position_m;
    let tilt = 15f64.to_radians();
    let poses: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
        .map(|k| {
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let radial = Vector3::new(a.cos(), a.sin(), 0.0);
            (
                straight + Vector3::new(0.0, 0.0, 0.008) + radial * 0.03,
                radial * tilt.sin() - Vector3::z() * tilt.cos(),
            )
        })
        .collect();
    let mut inv = SpatialInverse::new(robot, &[200.0; 9]).expect("limits");
    inv.solve_pointing(poses[0].0, poses[0].1)
        .expect("first point");
    let mut k = 0;
    group.bench_function(
        "pointing, three sections: warm point (3 cm circle, 120 points)",
        |b| {
            b.iter(|| {
                k = (k + 1) % n;
                inv.solve_pointing(black_box(poses[k].0), black_box(poses[k].1))
                    .expect("tracks")
            })
        },
    );
    let mut inv = SpatialInverse::new(robot, &[200.0; 9]).expect("limits");
    group.bench_function("pointing, three sections: cold", |b| {
        b.iter(|| {
            inv.reset();
            inv.solve_pointing(black_box(poses[30].0), black_box(poses[30].1))
                .expect("converges")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
