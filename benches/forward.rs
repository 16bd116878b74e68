//! Forward statics of the paper robot (4 elements per section, hanging down): a cold solve
//! from the straight configuration at three pressure pairs, and a warm-started solve after a
//! 1 kPa step. Targets on a 2-core machine: ≤ 50 µs cold, ≤ 10 µs warm (the paper's MATLAB:
//! 994 µs). The same with the accurate formulation (`forward/accurate, …`), which should cost
//! at most 1.5 times the paper's. `cargo bench --bench forward`.

use std::hint::black_box;

use ancf_core::{Formulation, Robot, Solver, DEFAULT_NODE_CAPACITY};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

const PAIRS_KPA: [(f64, f64, f64); 3] = [
    (100.0, -50.0, 0.03),
    (-150.0, 100.0, 0.0),
    (200.0, 200.0, 0.06),
];

fn bench_capacity<const N: usize>(c: &mut Criterion, label: &str) {
    bench_robot::<N>(c, label, Robot::<f64>::paper());
}

fn bench_robot<const N: usize>(c: &mut Criterion, label: &str, robot: Robot<f64>) {
    let solver = Solver::<f64, N>::new(&robot).expect("paper robot fits");
    let mut group = c.benchmark_group(format!("forward/{label}"));
    for (p1, p2, m) in PAIRS_KPA {
        let id = format!("{p1}/{p2} kPa, {} g", m * 1e3);
        let load = robot
            .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
            .expect("in range")
            .with_payload_kg(m);
        group.bench_with_input(BenchmarkId::new("cold", &id), &load, |b, load| {
            b.iter(|| solver.solve(black_box(load)).expect("converges"))
        });
        let start = solver.solve(&load).expect("converges");
        let next = robot
            .load_from_pressures_pa(&[(p1 - 1.0) * 1e3, p2 * 1e3])
            .expect("in range")
            .with_payload_kg(m);
        group.bench_with_input(BenchmarkId::new("warm 1 kPa", &id), &next, |b, next| {
            b.iter(|| {
                solver
                    .solve_from(black_box(&start), black_box(next))
                    .expect("converges")
            })
        });
    }
    group.finish();
}

fn forward(c: &mut Criterion) {
    bench_capacity::<DEFAULT_NODE_CAPACITY>(c, "capacity 65");
    bench_capacity::<9>(c, "capacity 9");
    let accurate = Robot::<f64>::paper().with_formulation(Formulation::Accurate);
    bench_robot::<DEFAULT_NODE_CAPACITY>(c, "accurate, capacity 65", accurate);
}

criterion_group!(benches, forward);
criterion_main!(benches);
