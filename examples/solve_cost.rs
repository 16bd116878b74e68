//! The cost harness of the formulations (what the README's instruction counts measure):
//! the forward bench's three loads on the paper robot (4 elements per section, hanging), cold
//! and warm after a 1 kPa step, and the inverse bench's warm trajectory point (1 mm step),
//! for the paper and the accurate formulation. Prints the Newton iterations per solve; with
//! `--repeat N` runs each solve N times (for callgrind:
//! `valgrind --tool=callgrind target/release/examples/solve_cost --repeat 100 accurate cold`,
//! the setup measured with `--repeat 0` and subtracted; `cold`, `warm` or `inverse`).
//! `grid` prints the tip and iterations of 294 cold solves (hanging and horizontal, 7 × 7
//! pressures, 0/30/60 g), to compare solver settings.
//!
//! ```text
//! cargo run --release -p ancf-suite --example solve_cost
//! ```

use std::hint::black_box;

use ancf_core::{Atlas, Formulation, Load, Robot, Solver, Target, DEFAULT_NODE_CAPACITY};

/// The forward bench's loads: pressures, kPa, and payload, kg.
const PAIRS_KPA: [(f64, f64, f64); 3] = [
    (100.0, -50.0, 0.03),
    (-150.0, 100.0, 0.0),
    (200.0, 200.0, 0.06),
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeat = args.iter().position(|a| a == "--repeat").map(|i| {
        args[i + 1]
            .parse::<usize>()
            .expect("--repeat takes a count")
    });
    let only_formulation = args.iter().find(|a| *a == "paper" || *a == "accurate");
    let only_kind = args
        .iter()
        .find(|a| *a == "cold" || *a == "warm" || *a == "inverse");
    for (name, f) in [
        ("paper", Formulation::Paper),
        ("accurate", Formulation::Accurate),
    ] {
        if only_formulation.is_some_and(|o| o != name) {
            continue;
        }
        let robot = Robot::<f64>::paper().with_formulation(f);
        let solver = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&robot).expect("fits");
        if args.iter().any(|a| a == "grid") {
            // Hanging and horizontal, 7 × 7 pressures −200…200 kPa, 0/30/60 g: tips and
            // iterations of every cold solve (to compare solver settings).
            let mut total = 0;
            for angle in [-std::f64::consts::FRAC_PI_2, 0.0] {
                let r = robot.with_base_angle_rad(angle).expect("angle");
                let s = Solver::<f64, DEFAULT_NODE_CAPACITY>::new(&r).expect("fits");
                for i in 0..7 {
                    for j in 0..7 {
                        for m in [0.0, 0.03, 0.06] {
                            let p = [
                                -200e3 + 400e3 * i as f64 / 6.0,
                                -200e3 + 400e3 * j as f64 / 6.0,
                            ];
                            let load = r
                                .load_from_pressures_pa(&p)
                                .expect("in range")
                                .with_payload_kg(m);
                            match s.solve(&load) {
                                Ok(sol) => {
                                    total += sol.iterations;
                                    let t = sol.tip();
                                    println!(
                                        "{angle} {p:?} {m}: {:.9} {:.9} {} snaps {}",
                                        t.x_m, t.y_m, sol.iterations, sol.snap_throughs
                                    );
                                }
                                Err(e) => println!("{angle} {p:?} {m}: {e}"),
                            }
                        }
                    }
                }
            }
            println!("total iterations {total}");
            continue;
        }
        if only_kind.is_some_and(|k| k == "inverse") {
            // The inverse bench's warm trajectory point.
            let load = Load::from_torques(&[0.0, 0.0])
                .expect("two sections")
                .with_payload_kg(0.03);
            let atlas = Atlas::<f64, 81>::build(&solver, &load, 9).expect("atlas");
            let a = Target::position(0.08, -0.27);
            let b = Target::position(0.081, -0.27);
            let start = solver.inverse(&atlas, &a).expect("reachable");
            for _ in 0..repeat.unwrap_or(1) * 3 {
                black_box(
                    solver
                        .inverse_from(black_box(&start.solution), black_box(&b), &load)
                        .expect("continuous"),
                );
            }
            continue;
        }
        for (p1, p2, m) in PAIRS_KPA {
            let load = robot
                .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
                .expect("in range")
                .with_payload_kg(m);
            let next = robot
                .load_from_pressures_pa(&[(p1 - 1.0) * 1e3, p2 * 1e3])
                .expect("in range")
                .with_payload_kg(m);
            let start = solver.solve(&load).expect("converges");
            let warm = solver.solve_from(&start, &next).expect("converges");
            if let Some(n) = repeat {
                for _ in 0..n {
                    if only_kind.is_none_or(|k| k == "cold") {
                        black_box(solver.solve(black_box(&load)).expect("converges"));
                    }
                    if only_kind.is_none_or(|k| k == "warm") {
                        black_box(
                            solver
                                .solve_from(black_box(&start), black_box(&next))
                                .expect("converges"),
                        );
                    }
                }
            } else {
                let t = start.tip();
                println!(
                    "{name:8} {p1}/{p2} kPa {} g: cold {} iterations (tip {:.12}, {:.12}), warm {}",
                    m * 1e3,
                    start.iterations,
                    t.x_m,
                    t.y_m,
                    warm.iterations
                );
            }
        }
    }
}
