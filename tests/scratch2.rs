use ancf_core::*;
#[test]
fn timing() {
    let robot = Robot::<f64>::paper();
    let solver = Solver::<f64, 9>::new(&robot).unwrap();
    for (p1, p2, m) in [
        (100e3, -50e3, 0.03),
        (0.0, 0.0, 0.0),
        (200e3, 200e3, 0.06),
        (-150e3, 100e3, 0.0),
    ] {
        let load = robot
            .load_from_pressures_pa(&[p1, p2])
            .unwrap()
            .with_payload_kg(m);
        let t = std::time::Instant::now();
        let mut it = 0;
        for _ in 0..2000 {
            it = solver
                .solve(std::hint::black_box(&load))
                .unwrap()
                .iterations;
        }
        let dt = t.elapsed().as_secs_f64() / 2000.0;
        println!(
            "{p1} {p2} {m}: {:.2} us, {} it, {:.3} us/it",
            dt * 1e6,
            it,
            dt * 1e6 / it as f64
        );
        let s = solver.solve(&load).unwrap();
        let next = robot
            .load_from_pressures_pa(&[p1 - 1e3, p2])
            .unwrap()
            .with_payload_kg(m);
        let t = std::time::Instant::now();
        for _ in 0..2000 {
            it = solver
                .solve_from(std::hint::black_box(&s), &next)
                .unwrap()
                .iterations;
        }
        let dt = t.elapsed().as_secs_f64() / 2000.0;
        println!("   warm {:.2} us, {} it", dt * 1e6, it);
    }
}
