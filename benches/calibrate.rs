//! `calibrate`: a full fit of 48 poses × 2 markers (the section joint and the tip) of the
//! exact Kirchhoff rod with 0.3 mm noise, 6 parameters (`ei,chambers`), from the paper's
//! robot with the true densities; on all cores and on one. Prints the LM steps once.

use ancf_core::Robot;
use ancf_report::calibrate::{calibrate, CalibrateRequest};
use ancf_report::csv::Table;
use ancf_suite::mocap::{pose_grid, poses_csv, TrueArm};
use criterion::{criterion_group, criterion_main, Criterion};

fn start() -> Robot<f64> {
    let mut s = Robot::<f64>::paper().sections().to_vec();
    s[0].linear_density_kg_m = 0.40;
    s[1].linear_density_kg_m = 0.62;
    Robot::new(&s, Robot::<f64>::paper().base(), 9.81).expect("valid robot")
}

fn bench(c: &mut Criterion) {
    let arm = TrueArm::unlike_paper();
    let poses: Vec<_> = pose_grid(&[0.0, 0.03, 0.06])
        .iter()
        .map(|(p, m)| arm.pose(p, *m).expect("the exact rod solves"))
        .collect();
    let table = Table::parse(&poses_csv(&poses, 0.3e-3, 12), "bench.csv").expect("valid CSV");
    for threads in [None, Some(1)] {
        let mut request = CalibrateRequest::new(start(), "paper", &table, &["ei", "chambers"]);
        request.threads = threads;
        let r = calibrate(&request).expect("the fit runs");
        println!(
            "calibrate 48 poses x 2 markers, 6 parameters, threads {}: {} LM steps ({} kept), RMS {:.3} mm",
            r.report.solver.threads,
            r.report.solver.iterations,
            r.report.solver.accepted,
            r.report.residuals.rms_m * 1e3
        );
        let name = match threads {
            None => "calibrate/48x2/6 params/all cores",
            Some(_) => "calibrate/48x2/6 params/1 thread",
        };
        c.bench_function(name, |b| {
            b.iter(|| calibrate(&request).expect("the fit runs"))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
