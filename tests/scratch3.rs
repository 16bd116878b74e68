use ancf_core::*;
#[test]
fn warm() {
    let robot = Robot::<f64>::paper();
    let solver = Solver::<f64, 9>::new(&robot).unwrap();
    let load = robot
        .load_from_pressures_pa(&[100e3, -50e3])
        .unwrap()
        .with_payload_kg(0.03);
    let s = solver.solve(&load).unwrap();
    eprintln!("---- warm");
    let next = robot
        .load_from_pressures_pa(&[101e3, -50e3])
        .unwrap()
        .with_payload_kg(0.03);
    let s2 = solver.solve_from(&s, &next).unwrap();
    eprintln!("{} {:e}", s2.iterations, s2.residual);
}
