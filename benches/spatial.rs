//! Forward statics of a spatial arm with the core's spatial solver (Legendre strain, 2
//! sections × 4 modes per strain component, 24 unknowns): the paper robot's sections with
//! three chambers each (GJ = EI/1.5, plates, 0.5 kg/m), hanging and horizontal. A cold solve
//! (load path from the weightless shape) and a warm one after a 1 kPa step on one chamber.
//! The warm cases time two solves (there and back). Targets (issue 14): cold ≤ 100 µs,
//! warm ≤ 20 µs per solve; with the Magnus chain 50–58 µs cold and 12.8–13.0 µs per warm solve
//! (docs/spatial-formulation.md, "Implementation status"). `cargo bench --bench spatial`.

use std::hint::black_box;

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialRobot, SpatialSection, SpatialSolver};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn arm(base: [f64; 4], payload_kg: f64) -> SpatialRobot<f64> {
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    SpatialRobot::new(&sections, base)
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(payload_kg))
        .expect("valid arm")
}

fn bench(c: &mut Criterion) {
    let h = 0.5f64.sqrt();
    // Hanging: d₃ = −e_z (a half turn about e_x); horizontal: d₃ = e_x (a quarter turn about e_y).
    let cases = [
        (
            "hanging",
            [0.0, 1.0, 0.0, 0.0],
            [150.0, 0.0, 50.0, 0.0, 100.0, 100.0],
            0.03,
        ),
        (
            "horizontal",
            [h, 0.0, h, 0.0],
            [100.0, 20.0, 0.0, 0.0, 60.0, 120.0],
            0.03,
        ),
    ];
    let mut group = c.benchmark_group("spatial forward");
    for (name, base, p, payload) in cases {
        let robot = arm(base, payload);
        let mut solver = SpatialSolver::new(robot);
        group.bench_with_input(BenchmarkId::new("cold", name), &p, |b, p| {
            b.iter(|| solver.solve_cold(black_box(p)).expect("converges"))
        });
        let mut next = p;
        next[0] += 1.0;
        let mut solver = SpatialSolver::new(robot);
        group.bench_with_input(BenchmarkId::new("warm 1 kPa", name), &next, |b, next| {
            b.iter(|| {
                solver.solve(&p).expect("converges");
                solver.solve(black_box(next)).expect("converges")
            })
        });
        // Stability from the tangent the chord steps reused (no tangent at the new point).
        let mut solver = SpatialSolver::new(robot);
        solver.set_check_stability(false);
        group.bench_with_input(
            BenchmarkId::new("warm 1 kPa, kept tangent", name),
            &next,
            |b, next| {
                b.iter(|| {
                    solver.solve(&p).expect("converges");
                    solver.solve(black_box(next)).expect("converges")
                })
            },
        );
        let mut solver = SpatialSolver::new(robot);
        solver.solve(&p).expect("converges");
        group.bench_function(BenchmarkId::new("warm, same point", name), |b| {
            b.iter(|| solver.solve(black_box(&p)).expect("converges"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
