//! Monte Carlo workspace analysis (`ancf-workspace`, paper §V-A): reproducible on any
//! thread count, convergent area estimates, the payload trend, and a boundary that holds the
//! samples. Sample counts are modest so that the file runs in a few seconds in release.

use std::num::NonZeroUsize;
use std::ops::ControlFlow::{self, Break, Continue};

use ancf_core::Robot;
use ancf_workspace::{
    analyse, polygon_area_m2, reduction_pct, run, AreaOptions, Estimator, MonteCarlo, Outcome,
    Sample, Workspace, WorkspaceError,
};

fn mc(samples: usize) -> MonteCarlo {
    MonteCarlo {
        samples,
        ..MonteCarlo::default()
    }
}

fn area(robot: &Robot<f64>, payload: f64, samples: usize, opts: AreaOptions) -> Workspace {
    analyse(robot, payload, &mc(samples), &opts, |_| Continue(())).unwrap()
}

fn collect(robot: &Robot<f64>, m: &MonteCarlo) -> Vec<Sample> {
    let mut all = Vec::new();
    run(robot, 0.03, m, |s| {
        all.push(*s);
        Continue(())
    })
    .unwrap();
    all
}

#[test]
fn samples_do_not_depend_on_the_thread_count() {
    let robot = Robot::paper();
    for warm_start in [false, true] {
        let with = |threads| MonteCarlo {
            samples: 700,
            seed: 9,
            threads: NonZeroUsize::new(threads),
            warm_start,
        };
        let one = collect(&robot, &with(1));
        assert_eq!(one.len(), 700);
        assert!(one.iter().enumerate().all(|(i, s)| s.index == i));
        assert_eq!(one, collect(&robot, &with(2)), "warm {warm_start}");
        assert_eq!(one, collect(&robot, &with(3)), "warm {warm_start}");
    }
    // Another seed, other samples.
    let other = collect(
        &robot,
        &MonteCarlo {
            samples: 10,
            seed: 10,
            ..MonteCarlo::default()
        },
    );
    let first = collect(
        &robot,
        &MonteCarlo {
            samples: 10,
            seed: 9,
            ..MonteCarlo::default()
        },
    );
    assert_ne!(other, first);
}

/// Cold solves are the reference; warm starts along the Hilbert order land on the same
/// equilibria on the hanging robot (no bistability there).
#[test]
fn warm_starts_agree_with_cold_solves_hanging_down() {
    let robot = Robot::paper();
    let cold = collect(&robot, &mc(1000));
    let warm = collect(
        &robot,
        &MonteCarlo {
            warm_start: true,
            ..mc(1000)
        },
    );
    let differ = cold
        .iter()
        .zip(&warm)
        .filter(|(a, b)| match (a.tip_m(), b.tip_m()) {
            (Some(p), Some(q)) => (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-7,
            _ => true,
        })
        .count();
    println!("warm vs cold, 1000 samples hanging down: {differ} differ by more than 0.1 µm");
    assert_eq!(differ, 0);
}

#[test]
fn a_callback_can_stop_the_run() {
    let robot = Robot::paper();
    let mut seen = 0;
    let stats = run(&robot, 0.0, &mc(5000), |_| {
        seen += 1;
        if seen == 300 {
            Break(())
        } else {
            Continue(())
        }
    })
    .unwrap();
    assert_eq!((seen, stats.samples), (300, 300));
}

/// The default estimator converges as samples and resolution grow, and the plain point grid
/// (a second, independent estimator) converges to the same area from below.
#[test]
fn area_converges_as_samples_and_resolution_grow() {
    let robot = Robot::paper();
    let cells = |n: usize, h: f64| {
        area(
            &robot,
            0.0,
            n,
            AreaOptions {
                estimator: Estimator::default(),
                cell_m: Some(h),
            },
        )
        .area
        .area_m2
    };
    // Samples ×4 and cell ÷√2 per step.
    let a = [
        cells(2500, 2e-3),
        cells(10_000, 1.41e-3),
        cells(40_000, 1e-3),
    ];
    let d1 = (a[1] / a[0] - 1.0).abs();
    let d2 = (a[2] / a[1] - 1.0).abs();
    println!(
        "pressure cells: {:.2} / {:.2} / {:.2} cm², changes {:.3} % then {:.3} %",
        a[0] * 1e4,
        a[1] * 1e4,
        a[2] * 1e4,
        100.0 * d1,
        100.0 * d2
    );
    assert!(d2 < 0.005, "{a:?}");
    assert!(d1 < 0.01, "{a:?}");
    // The point grid with its default cell (0.2 L / N^(1/3)) rises towards it.
    let points = |n| {
        area(
            &robot,
            0.0,
            n,
            AreaOptions {
                estimator: Estimator::Points,
                cell_m: None,
            },
        )
        .area
        .area_m2
    };
    let p = [points(2500), points(10_000), points(40_000)];
    let gaps: Vec<f64> = p.iter().map(|v| (v / a[2] - 1.0).abs()).collect();
    println!(
        "point grid: {:.2} / {:.2} / {:.2} cm², gaps to the cells estimate {:.1} / {:.1} / {:.1} %",
        p[0] * 1e4,
        p[1] * 1e4,
        p[2] * 1e4,
        100.0 * gaps[0],
        100.0 * gaps[1],
        100.0 * gaps[2]
    );
    assert!(gaps[0] > gaps[1] && gaps[1] > gaps[2], "{p:?} vs {}", a[2]);
    assert!(gaps[2] < 0.02, "{p:?} vs {}", a[2]);
}

/// At a fixed cell the point grid can only grow with more samples: the first N samples of a
/// larger run are the same samples.
#[test]
fn point_grid_is_monotone_in_the_sample_count() {
    let robot = Robot::paper();
    let opts = AreaOptions {
        estimator: Estimator::Points,
        cell_m: Some(2e-3),
    };
    let mut last = 0.0;
    for n in [500, 1000, 2000, 4000] {
        let a = area(&robot, 0.0, n, opts).area.area_m2;
        assert!(a >= last, "{n}: {a} < {last}");
        last = a;
    }
}

#[test]
fn more_payload_less_area_hanging_down() {
    let robot = Robot::paper();
    let payloads = [0.0, 0.015, 0.03, 0.045, 0.06];
    let areas: Vec<f64> = payloads
        .iter()
        .map(|&m| area(&robot, m, 5000, AreaOptions::default()).area.area_m2)
        .collect();
    let text: Vec<String> = payloads
        .iter()
        .zip(&areas)
        .map(|(m, a)| {
            format!(
                "{} g: {:.1} cm² ({:.1} %)",
                m * 1e3,
                a * 1e4,
                -reduction_pct(areas[0], *a)
            )
        })
        .collect();
    println!("hanging down, 5000 samples: {}", text.join(", "));
    assert!(areas.windows(2).all(|w| w[1] < w[0]), "{areas:?}");
}

/// The boundary is the outline of the counted cells: its area matches theirs (it is the
/// largest patch, traced through edge midpoints) and it holds the reached tips.
#[test]
fn boundary_holds_the_samples() {
    let robot = Robot::paper();
    let mut tips = Vec::new();
    let w = analyse(&robot, 0.03, &mc(3000), &AreaOptions::default(), |s| {
        if let Some(t) = s.tip_m() {
            tips.push(t);
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    let b = &w.area.boundary_m;
    let poly = polygon_area_m2(b);
    assert!(poly > 0.0, "counter-clockwise");
    assert!(
        (poly / w.area.area_m2 - 1.0).abs() < 0.02,
        "{poly} vs {}",
        w.area.area_m2
    );
    let inside = tips.iter().filter(|p| contains(b, **p)).count();
    println!(
        "boundary: {} vertices, {inside}/{} reached tips inside",
        b.len(),
        tips.len()
    );
    assert!(inside as f64 >= 0.99 * tips.len() as f64);
    assert_eq!(w.stats.failed, 0);
    assert_eq!(w.off_grid, 0);
    assert!(matches!(
        run(&robot, 0.0, &mc(1), |_| Continue(())).map(|s| s.reached),
        Ok(1)
    ));
}

fn contains(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

#[test]
fn setup_errors_are_typed() {
    let robot = Robot::paper();
    let e = analyse(&robot, -0.01, &mc(10), &AreaOptions::default(), |_| {
        Continue(())
    })
    .unwrap_err();
    assert!(matches!(e, WorkspaceError::InvalidPayload { .. }), "{e}");
    let e = run(&robot, 0.0, &mc(0), |_| Continue(())).unwrap_err();
    assert_eq!(e, WorkspaceError::NoSamples);
    let e = analyse(
        &robot,
        0.0,
        &mc(10),
        &AreaOptions {
            cell_m: Some(0.0),
            ..AreaOptions::default()
        },
        |_| Continue(()),
    )
    .unwrap_err();
    assert!(matches!(e, WorkspaceError::InvalidCell { .. }), "{e}");
    // Every sample reports its pressures within the limits.
    run(&robot, 0.0, &mc(200), |s| {
        assert!(s.pressures_pa().iter().all(|p| p.abs() <= 200e3));
        assert!(!matches!(s.outcome, Outcome::Failed(_)));
        Continue(())
    })
    .unwrap();
}
