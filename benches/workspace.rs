//! Workspace throughput: forward solves per second of the Monte Carlo on the paper robot
//! (hanging down, 30 g), cold solves (the default) and warm starts along a Hilbert order, on
//! one thread and on all cores. Criterion reports time per batch of `BATCH` samples and,
//! through `Throughput::Elements`, samples (= forward solves) per second.
//! `cargo bench --bench workspace`.
//!
//! Medians on the 2-core development machine (BATCH = 2048, quiet machine): cold 33 k
//! solves/s on one thread, 66 k/s on two; warm 67 k/s and 82 k/s. The Jacobian each sample
//! also gets (for the area estimator) costs about 3 µs of a cold solve's 30–50 µs.

use std::num::NonZeroUsize;
use std::ops::ControlFlow;

use ancf_core::Robot;
use ancf_workspace::{run, MonteCarlo};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// Samples per measured run: 8 chunks per core on 2 cores, so thread start-up and the tail
/// of the last chunk weigh little.
const BATCH: usize = 2048;

fn workspace(c: &mut Criterion) {
    let robot = Robot::<f64>::paper();
    let cores = std::thread::available_parallelism().map_or(1, NonZeroUsize::get);
    let mut group = c.benchmark_group("workspace");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.sample_size(10);
    for (label, warm) in [("cold", false), ("warm", true)] {
        for threads in [1, cores] {
            let mc = MonteCarlo {
                samples: BATCH,
                seed: 1,
                threads: NonZeroUsize::new(threads),
                warm_start: warm,
            };
            let id = BenchmarkId::new(label, format!("{threads} threads"));
            group.bench_with_input(id, &mc, |b, mc| {
                b.iter(|| {
                    let stats = run(&robot, 0.03, mc, |_| ControlFlow::Continue(())).expect("runs");
                    assert_eq!(stats.samples, BATCH);
                    stats
                })
            });
            if threads == cores && cores == 1 {
                break;
            }
        }
    }
    group.finish();
}

criterion_group!(benches, workspace);
criterion_main!(benches);
