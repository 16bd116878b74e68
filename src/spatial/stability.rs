//! Jacobi's stability test along an equilibrium (module docs).

use super::algebra::{add, column, cross, det3, from_columns, quat_to_matrix, scale, sub, Mat3};
use super::integrate::{put, step, v3, BWD, FWD};
use super::shoot::Problem;

impl Problem<'_> {
    /// Jacobi's condition along the solution (module docs): integrates the equilibrium and
    /// the three Jacobi columns back from the tip; returns `(stable, det η(0))`.
    pub(super) fn jacobi(&self, tip: &[f64; FWD]) -> (bool, f64) {
        let rod = self.rod;
        let mut y = [0.0; BWD];
        y[..13].copy_from_slice(&tip[..13]);
        for c in 0..3 {
            y[13 + 6 * c + c] = 1.0;
        }
        let eta = |y: &[f64; BWD]| -> Mat3 {
            let c = |j: usize| v3(y, 13 + 6 * j);
            from_columns(c(0), c(1), c(2))
        };
        let mut stable = true;
        let plate_back = |y: &mut [f64; BWD], d: f64, mass: f64| {
            let r = quat_to_matrix(&[y[3], y[4], y[5], y[6]]);
            let d3 = column(&r, 2);
            let wg = scale(mass, rod.gravity_m_s2);
            let n_far = v3(y, 7);
            let r_near = sub(v3(y, 0), scale(d, d3));
            put(y, 0, r_near);
            put(y, 7, add(n_far, wg));
            let m_near = add(
                add(v3(y, 10), scale(d, cross(d3, n_far))),
                scale(0.5 * d, cross(d3, wg)),
            );
            put(y, 10, m_near);
            for c in 0..3 {
                let o = 13 + 6 * c;
                let dd3 = cross(v3(y, o), d3);
                let dm = add(
                    add(v3(y, o + 3), scale(d, cross(dd3, n_far))),
                    scale(0.5 * d, cross(dd3, wg)),
                );
                put(y, o + 3, dm);
            }
        };
        for (k, s) in rod.sections.iter().enumerate().rev() {
            if s.plate_length_m > 0.0 || s.plate_mass_kg > 0.0 {
                plate_back(&mut y, s.plate_length_m, s.plate_mass_kg);
            }
            let f = self.flex(k, 1.0);
            let n = self.steps[k];
            let h = f.len / n as f64;
            let rhs = |y: &[f64; BWD]| f.rhs_bwd(y);
            for _ in 0..n {
                y = step(self.integrator, &rhs, &y, -h);
                // NaN fails too.
                if det3(&eta(&y)).partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
                    stable = false;
                }
            }
        }
        if rod.base_offset_m > 0.0 {
            plate_back(&mut y, rod.base_offset_m, 0.0);
        }
        let det = det3(&eta(&y));
        (stable && det > 0.0, det)
    }
}
