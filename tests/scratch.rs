use ancf_core::*;
#[test]
fn sweep() {
    let robot = Robot::<f64>::paper();
    let mut maxit = 0;
    let mut fails = 0;
    let mut n = 0;
    let mut sumit = 0;
    for &ang in &[-90.0f64, 0.0, 90.0, 45.0, -45.0] {
        let robot = robot.with_base_angle_rad(ang.to_radians()).unwrap();
        let solver = Solver::<f64, 65>::new(&robot).unwrap();
        for &m in &[0.0, 0.03, 0.06, 0.1] {
            for i in 0..9 {
                for j in 0..9 {
                    let p1 = -200e3 + 50e3 * i as f64;
                    let p2 = -200e3 + 50e3 * j as f64;
                    let load = robot
                        .load_from_pressures_pa(&[p1, p2])
                        .unwrap()
                        .with_payload_kg(m);
                    n += 1;
                    match solver.solve(&load) {
                        Ok(s) => {
                            maxit = maxit.max(s.iterations);
                            sumit += s.iterations;
                            if !s.stable {
                                println!("unstable {ang} {m} {p1} {p2}");
                            }
                        }
                        Err(e) => {
                            fails += 1;
                            println!("{ang} {m} {p1} {p2}: {e}");
                        }
                    }
                }
            }
        }
    }
    println!(
        "n {n} maxit {maxit} mean {} fails {fails}",
        sumit as f64 / n as f64
    );
}
#[test]
fn one() {
    let robot = Robot::<f64>::paper();
    let ang: f64 = std::env::var("ANG").unwrap_or("0".into()).parse().unwrap();
    let m: f64 = std::env::var("M").unwrap_or("0".into()).parse().unwrap();
    let p1: f64 = std::env::var("P1").unwrap_or("0".into()).parse().unwrap();
    let p2: f64 = std::env::var("P2").unwrap_or("0".into()).parse().unwrap();
    let robot = robot.with_base_angle_rad(ang.to_radians()).unwrap();
    let solver = Solver::<f64, 65>::new(&robot).unwrap();
    let load = robot
        .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
        .unwrap()
        .with_payload_kg(m);
    let s = solver.solve(&load);
    println!("{:?}", s.map(|s| (s.tip(), s.iterations, s.snap_throughs)));
}
