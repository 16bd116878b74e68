use ancf_core::*;
#[test]
fn one() {
    let robot = Robot::<f64>::paper();
    let ang: f64 = std::env::var("ANG").unwrap().parse().unwrap();
    let m: f64 = std::env::var("M").unwrap().parse().unwrap();
    let p1: f64 = std::env::var("P1").unwrap().parse().unwrap();
    let p2: f64 = std::env::var("P2").unwrap().parse().unwrap();
    let robot = robot.with_base_angle_rad(ang.to_radians()).unwrap();
    let solver = Solver::<f64, 65>::new(&robot).unwrap();
    let load = robot
        .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
        .unwrap()
        .with_payload_kg(m);
    let s = solver.solve(&load);
    println!("{:?}", s.map(|s| (s.tip(), s.iterations)));
}
