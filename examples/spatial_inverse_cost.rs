//! The cost harness of the spatial inverse (what the spatial doc's instruction counts
//! measure): the bench's warm trajectory points (the paper arm, three chambers per section,
//! hanging, a 4 cm circle of 120 points) and its cold solve, with the forward solves per
//! point (all, and those without the stability check); `pointing` runs the bench's
//! three-section pointing circle instead. With `--repeat N` runs N warm points after the first (for callgrind:
//! `valgrind --tool=callgrind target/release/examples/spatial_inverse_cost --repeat 120`,
//! the setup measured with `--repeat 0` and subtracted); `cold` runs N cold solves instead.
//!
//! ```text
//! cargo run --release --example spatial_inverse_cost
//! ```

use std::hint::black_box;

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialInverse, SpatialRobot, SpatialSection, SpatialSolver};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .map(|i| {
            args[i + 1]
                .parse::<usize>()
                .expect("--repeat takes a count")
        })
        .unwrap_or(120);
    let cold = args.iter().any(|a| a == "cold");
    let pointing = args.iter().any(|a| a == "pointing");
    let count = if pointing { 3 } else { 2 };
    let sections = [(0.0231, 1.3e-6), (0.0184, 1.45e-6), (0.0184, 1.45e-6)].map(|(ei, s)| {
        SpatialSection::new(0.1528, ei, ei / 1.5)
            .with_density(0.5)
            .with_plate(0.011, 0.010)
            .with_even_chambers(3, s)
    });
    let robot = SpatialRobot::new(&sections[..count], [0.0, 1.0, 0.0, 0.0])
        .and_then(|r| r.with_base_offset(0.011))
        .and_then(|r| r.with_gravity(Vector3::new(0.0, 0.0, -9.81)))
        .and_then(|r| r.with_payload(0.03))
        .expect("valid arm");
    let straight = SpatialSolver::new(robot)
        .solve(&[0.0; 9][..3 * count])
        .expect("forward")
        .tip
        .position_m;
    let n = 120;
    // The bench's goals: the 4 cm circle, or (`pointing`, three sections) the 3 cm circle
    // with the tangent tilted 15° outwards.
    let tilt = 15f64.to_radians();
    let circle: Vec<(Vector3<f64>, Option<Vector3<f64>>)> = (0..n)
        .map(|k| {
            let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            if pointing {
                let radial = Vector3::new(a.cos(), a.sin(), 0.0);
                (
                    straight + Vector3::new(0.0, 0.0, 0.008) + radial * 0.03,
                    Some(radial * tilt.sin() - Vector3::z() * tilt.cos()),
                )
            } else {
                (
                    straight + Vector3::new(0.04 * a.cos(), 0.04 * a.sin(), 0.008),
                    None,
                )
            }
        })
        .collect();
    let mut inv = SpatialInverse::new(robot, &[200.0; 9][..3 * count]).expect("limits");
    let goal = |inv: &mut SpatialInverse<f64>, k: usize| match circle[k] {
        (t, Some(d)) => inv.solve_pointing(black_box(t), black_box(d)),
        (t, None) => inv.solve(black_box(t)),
    };
    let (mut solves, mut unchecked) = (0, 0);
    let mut tally = |sol: ancf_core::SpatialInverseSolution<f64>| {
        solves += sol.forward_solves;
        unchecked += sol.unchecked_solves;
    };
    if cold {
        for _ in 0..repeat {
            inv.reset();
            tally(goal(&mut inv, 30).expect("converges"));
        }
    } else {
        goal(&mut inv, 0).expect("first point");
        for k in 1..=repeat {
            tally(goal(&mut inv, k % n).expect("tracks"));
        }
    }
    let per = |s: usize| s as f64 / repeat.max(1) as f64;
    println!(
        "{} {repeat} solves: {:.2} forward solves each, {:.2} of them unchecked",
        if cold { "cold" } else { "warm" },
        per(solves),
        per(unchecked)
    );
}
