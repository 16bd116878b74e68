//! The sensitivity API: `dq/dθ = −K⁻¹ ∂R/∂θ` from `Solver::residual` (two robots that
//! differ in θ) and `Solver::equilibrium_tangent`, against central differences of whole
//! forward solves; the torque column against the actuation Jacobian.

// Node-indexed arrays, as the formulas are written.
#![allow(clippy::needless_range_loop)]

use ancf_core::nalgebra::Vector4;
use ancf_core::{Load, Robot, Solver};

type S = Solver<f64, 33>;

fn with_ei(r: &Robot<f64>, i: usize, ei: f64) -> Robot<f64> {
    let mut s = r.sections().to_vec();
    s[i].ei_n_m2 = ei;
    Robot::new(&s, r.base(), r.gravity_m_s2()).unwrap()
}

#[test]
fn ei_derivative_matches_central_differences_of_solves() {
    let robot = Robot::<f64>::paper().with_elements_per_section(6).unwrap();
    let load = robot
        .load_from_pressures_pa(&[120e3, -90e3])
        .unwrap()
        .with_payload_kg(0.03);
    let solver = S::new(&robot).unwrap();
    let sol = solver.solve(&load).unwrap();
    let k = solver.equilibrium_tangent(&sol).unwrap();
    let m = k.free_nodes();
    for i in 0..2 {
        let ei = robot.sections()[i].ei_n_m2;
        // The residual is affine in EI: any step gives the exact quotient.
        let (hi, lo) = (
            S::new(&with_ei(&robot, i, 1.1 * ei)).unwrap(),
            S::new(&with_ei(&robot, i, 0.9 * ei)).unwrap(),
        );
        let (mut a, mut b) = ([Vector4::zeros(); 33], [Vector4::zeros(); 33]);
        hi.residual(&sol.config, &load, &mut a[..m]).unwrap();
        lo.residual(&sol.config, &load, &mut b[..m]).unwrap();
        for j in 0..m {
            a[j] = -(a[j] - b[j]) / (0.2 * ei);
        }
        k.solve_in_place(&mut a[..m]);
        // Central difference of whole solves.
        let h = 1e-4 * ei;
        let tp = S::new(&with_ei(&robot, i, ei + h))
            .unwrap()
            .solve(&load)
            .unwrap();
        let tm = S::new(&with_ei(&robot, i, ei - h))
            .unwrap()
            .solve(&load)
            .unwrap();
        for j in 0..m {
            let fd = (tp.config.nodes()[j + 1] - tm.config.nodes()[j + 1]) / (2.0 * h);
            let scale = fd.amax().max(1e-2);
            assert!(
                (fd - a[j]).amax() <= 2e-6 * scale,
                "EI{} node {}: {fd:?} vs {:?}",
                i + 1,
                j + 1,
                a[j]
            );
        }
    }
}

#[test]
fn torque_column_is_the_actuation_jacobian() {
    let robot = Robot::<f64>::paper();
    let load = robot.load_from_pressures_pa(&[60e3, 150e3]).unwrap();
    let solver = S::new(&robot).unwrap();
    let sol = solver.solve(&load).unwrap();
    let k = solver.equilibrium_tangent(&sol).unwrap();
    let jac = solver.actuation_jacobian(&sol).unwrap();
    let m = k.free_nodes();
    let t = load.torques_n_m().to_vec();
    for i in 0..2 {
        let d = 1e-3;
        let (mut up, mut dn) = (t.clone(), t.clone());
        up[i] += d;
        dn[i] -= d;
        let (mut a, mut b) = ([Vector4::zeros(); 33], [Vector4::zeros(); 33]);
        solver
            .residual(&sol.config, &Load::from_torques(&up).unwrap(), &mut a[..m])
            .unwrap();
        solver
            .residual(&sol.config, &Load::from_torques(&dn).unwrap(), &mut b[..m])
            .unwrap();
        for j in 0..m {
            a[j] = -(a[j] - b[j]) / (2.0 * d);
        }
        k.solve_in_place(&mut a[..m]);
        let tip = a[m - 1];
        assert!((tip[0] - jac.tip[0][i]).abs() <= 1e-9 * jac.tip[0][i].abs().max(1e-3));
        assert!((tip[1] - jac.tip[1][i]).abs() <= 1e-9 * jac.tip[1][i].abs().max(1e-3));
    }
    // A configuration of another size is an error, not a panic.
    let other = S::new(&robot.with_elements_per_section(5).unwrap()).unwrap();
    let mut out = [Vector4::zeros(); 33];
    assert!(other.residual(&sol.config, &load, &mut out).is_err());
    assert!(other.equilibrium_tangent(&sol).is_err());
}
