//! The actuation Jacobian (paper eq. 33) at an equilibrium, in flat row-major arrays.

use ancf_core::ActuationJacobian;

use crate::error::{Error, Result};
use crate::model::{Model, Sol, N};

/// The actuation Jacobian in arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian {
    /// Sections (columns).
    pub sections: usize,
    /// Nodes (base included, its rows zero).
    pub nodes: usize,
    /// Tip x, y (m) and angle (rad) per N·m of each section's torque: row-major (3, S).
    pub tip_per_n_m: Vec<f64>,
    /// The same per kPa of each section's signed pressure (the chamber its torque's sign
    /// selects; chamber 1 at zero torque): row-major (3, S).
    pub tip_per_kpa: Vec<f64>,
    /// `∂q_k/∂M_i`: row-major (n, 4, S).
    pub nodes_per_n_m: Vec<f64>,
}

impl Model {
    /// The actuation Jacobian at an equilibrium of this model.
    pub fn actuation_jacobian(&self, solution: &Sol) -> Result<Jacobian> {
        // Boxed: the Jacobian holds a column of every node per section.
        let jac: Box<ActuationJacobian<f64, N>> = Box::new(
            self.solver()
                .actuation_jacobian(solution)
                .map_err(|e| Error::from(e).context("actuation Jacobian"))?,
        );
        let s = jac.sections;
        let n = self.solver().node_count();
        let mut tip_per_n_m = vec![0.0; 3 * s];
        let mut tip_per_kpa = vec![0.0; 3 * s];
        let torques = solution.torques_n_m();
        for i in 0..s {
            let dm_dp_pa = self.robot().sections()[i].torque_slope_at_torque_n_m_per_pa(torques[i]);
            for r in 0..3 {
                tip_per_n_m[r * s + i] = jac.tip[r][i];
                tip_per_kpa[r * s + i] = jac.tip[r][i] * dm_dp_pa * 1e3;
            }
        }
        let mut nodes_per_n_m = vec![0.0; n * 4 * s];
        for k in 1..n {
            for c in 0..4 {
                for i in 0..s {
                    nodes_per_n_m[(k * 4 + c) * s + i] = jac.columns[i][k - 1][c];
                }
            }
        }
        Ok(Jacobian {
            sections: s,
            nodes: n,
            tip_per_n_m,
            tip_per_kpa,
            nodes_per_n_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::forward::{Actuation, ForwardRequest};
    use crate::input::Names;
    use ancf_core::Robot;

    #[test]
    fn the_jacobian_matches_a_finite_difference() {
        let m: Arc<Model> = Model::new(Robot::paper()).unwrap();
        let f = |m1: f64| {
            let t = [m1, -0.05];
            let req =
                ForwardRequest::new(Actuation::TorquesNm(&t), Names::Keys).with_payload_kg(0.03);
            m.forward(&req).unwrap()
        };
        let base = f(0.1);
        let j = m.actuation_jacobian(&base.solution).unwrap();
        let h = 1e-6;
        let (a, b) = (f(0.1 + h).solution.tip(), f(0.1 - h).solution.tip());
        let fd_x = (a.x_m - b.x_m) / (2.0 * h);
        assert!(
            (j.tip_per_n_m[0] - fd_x).abs() < 1e-5 * fd_x.abs().max(1.0),
            "{} {fd_x}",
            j.tip_per_n_m[0]
        );
        assert_eq!(j.nodes_per_n_m.len(), 9 * 4 * 2);
        assert!(j.nodes_per_n_m[..8].iter().all(|v| *v == 0.0));
        // Section 1 at positive torque: chamber 1, 1.23e-6 m³ = 1.23e-3 N·m per kPa.
        assert!((j.tip_per_kpa[0] - j.tip_per_n_m[0] * 1.23e-3).abs() < 1e-15);
    }
}
