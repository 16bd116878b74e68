//! Inverse statics of the paper robot (4 elements per section, hanging down, 30 g): one
//! warm-started trajectory point (the previous point 1 mm away; target ≤ 20 µs, the paper's
//! MATLAB: 912 µs), and a cold single target through the atlas seeds (8 nearest of 9 × 9,
//! each continued to the target and checked by a forward solve). The same with the accurate
//! formulation (`inverse/accurate`). `cargo bench --bench inverse`.

use std::hint::black_box;

use ancf_core::{Atlas, Formulation, Load, Robot, Solver, Target, DEFAULT_NODE_CAPACITY};
use criterion::{criterion_group, criterion_main, Criterion};

fn inverse(c: &mut Criterion) {
    bench_robot(c, "inverse", Robot::<f64>::paper());
    let accurate = Robot::<f64>::paper().with_formulation(Formulation::Accurate);
    bench_robot(c, "inverse/accurate", accurate);
}

fn bench_robot(c: &mut Criterion, name: &str, robot: Robot<f64>) {
    let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot).expect("fits");
    let load = Load::from_torques(&[0.0, 0.0])
        .expect("two sections")
        .with_payload_kg(0.03);
    let atlas = Atlas::<f64, 81>::build(&solver, &load, 9).expect("atlas");
    let a = Target::position(0.08, -0.27);
    let b = Target::position(0.081, -0.27);
    let start = solver.inverse(&atlas, &a).expect("reachable");
    let mut group = c.benchmark_group(name);
    group.bench_function("warm trajectory point (1 mm step)", |bench| {
        bench.iter(|| {
            solver
                .inverse_from(black_box(&start.solution), black_box(&b), &load)
                .expect("continuous")
        })
    });
    group.bench_function("cold single target (atlas seeds)", |bench| {
        bench.iter(|| solver.inverse(&atlas, black_box(&b)).expect("reachable"))
    });
    group.bench_function("atlas build (9 x 9 forward solves)", |bench| {
        bench.iter(|| Atlas::<f64, 81>::build(&solver, black_box(&load), 9).expect("atlas"))
    });
    group.finish();
}

criterion_group!(benches, inverse);
criterion_main!(benches);
