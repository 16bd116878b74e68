use ancf_core::*;
use nalgebra::DMatrix;
fn mineig(s: &Solver<f64, 65>, q: &Config<f64, 65>, l: &Load<f64>) -> (f64, f64) {
    let k = s.tangent(q, l);
    let m = k.len;
    let mut d = DMatrix::<f64>::zeros(4 * m, 4 * m);
    for j in 0..m {
        for a in 0..4 {
            for b in 0..4 {
                d[(4 * j + a, 4 * j + b)] = k.diag[j][(a, b)];
                if j + 1 < m {
                    d[(4 * j + a, 4 * j + 4 + b)] = k.upper[j][(a, b)];
                    d[(4 * j + 4 + b, 4 * j + a)] = k.upper[j][(a, b)];
                }
            }
        }
    }
    let e = d.symmetric_eigen();
    let mut v: Vec<f64> = e.eigenvalues.iter().cloned().collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (v[0], v[1])
}
#[test]
fn fold() {
    let base = Robot::<f64>::paper().with_base_angle_rad(0.0).unwrap();
    let load = base
        .load_from_pressures_pa(&[150e3, 150e3])
        .unwrap()
        .with_payload_kg(0.1);
    let g0 = Robot::new(base.sections(), base.base(), 0.0).unwrap();
    let s0 = Solver::<f64, 65>::new(&g0).unwrap();
    let mut q = s0.straight();
    let k = 200;
    for i in 1..=k {
        let l = Load::from_torques(&[
            load.torques_n_m()[0] * i as f64 / k as f64,
            load.torques_n_m()[1] * i as f64 / k as f64,
        ])
        .unwrap();
        q = s0.solve_newton_from(&q, &l).unwrap().config;
    }
    let k = 10000;
    for i in 1..=k {
        let s = i as f64 / k as f64;
        let r = Robot::new(base.sections(), base.base(), 9.81 * s).unwrap();
        let sv = Solver::<f64, 65>::new(&r).unwrap();
        match sv.solve_newton_from(&q, &load) {
            Ok(sol) => {
                q = sol.config;
                if i % 500 == 0 || s > 0.575 {
                    let (a, b) = mineig(&sv, &q, &load);
                    println!(
                        "{s:.4} stable {} eig {a:e} {b:e} tip {:?}",
                        sol.stable,
                        sol.tip()
                    );
                }
                if !sol.stable {
                    return;
                }
            }
            Err(e) => {
                println!("fail at {s}: {e}");
                return;
            }
        }
    }
}
