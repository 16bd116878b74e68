//! Helpers shared by the core's integration tests (each test file that needs one declares
//! `mod common;`).
// Every test file compiles this module on its own and uses only part of it.
#![allow(dead_code)]

use ancf_core::tridiag::BlockTridiag;
use ancf_core::{Config, Load, Solver};
use nalgebra::{DMatrix, Vector4};

/// xorshift64: the tests' tiny deterministic generator (no crate needed for it).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from any seed (scrambled, never the all-zero state).
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// A generator starting from exactly this (non-zero) state.
    pub fn from_state(state: u64) -> Self {
        Rng(state.max(1))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in [−1, 1).
    pub fn sym(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// The energy gradient at `q` under `load`, one `[x, y, x', y']` block per node.
pub fn gradient_of<const N: usize>(
    solver: &Solver<f64, N>,
    q: &Config<f64, N>,
    load: &Load<f64>,
) -> Vec<Vector4<f64>> {
    let mut g = vec![Vector4::zeros(); solver.node_count()];
    solver.gradient(q, load, &mut g).unwrap();
    g
}

/// `q` with coordinate `i` of `node` moved by `delta` (for central differences).
pub fn with_coord<const N: usize>(
    q: &Config<f64, N>,
    node: usize,
    i: usize,
    delta: f64,
) -> Config<f64, N> {
    let mut nodes = q.nodes().to_vec();
    nodes[node][i] += delta;
    Config::from_nodes(&nodes).unwrap()
}

/// A block-tridiagonal matrix written out dense (so that its band is checked too).
pub fn dense<const N: usize>(k: &BlockTridiag<f64, N>) -> DMatrix<f64> {
    let m = k.len;
    let mut d = DMatrix::zeros(4 * m, 4 * m);
    for j in 0..m {
        d.view_mut((4 * j, 4 * j), (4, 4)).copy_from(&k.diag[j]);
        if j + 1 < m {
            d.view_mut((4 * j, 4 * j + 4), (4, 4))
                .copy_from(&k.upper[j]);
            d.view_mut((4 * j + 4, 4 * j), (4, 4))
                .copy_from(&k.upper[j].transpose());
        }
    }
    d
}

/// `q` moved at random away from equilibrium, the clamped first node kept: positions by up
/// to ±2 mm, slopes scaled by 0.9–1.1 and shifted by up to ±0.1 (for derivative checks).
pub fn perturbed<const N: usize>(q: &Config<f64, N>, rng: &mut Rng) -> Config<f64, N> {
    let mut nodes = q.nodes().to_vec();
    for v in nodes.iter_mut().skip(1) {
        v[0] += rng.range(-2e-3, 2e-3);
        v[1] += rng.range(-2e-3, 2e-3);
        v[2] = v[2] * rng.range(0.9, 1.1) + rng.range(-0.1, 0.1);
        v[3] = v[3] * rng.range(0.9, 1.1) + rng.range(-0.1, 0.1);
    }
    Config::from_nodes(&nodes).unwrap()
}

/// The central-difference step of node coordinate `i` (positions in m, slopes unitless).
fn fd_step(i: usize) -> f64 {
    1e-6 * if i < 2 { 0.04 } else { 1.0 }
}

/// The analytic gradient against central differences of the energy: the largest
/// difference and the largest gradient entry (the scale to compare it with).
pub fn gradient_fd_error<const N: usize>(
    solver: &Solver<f64, N>,
    q: &Config<f64, N>,
    load: &Load<f64>,
) -> (f64, f64) {
    let g = gradient_of(solver, q, load);
    let (mut err, mut scale) = (0.0f64, 0.0f64);
    for (k, gk) in g.iter().enumerate() {
        for i in 0..4 {
            let h = fd_step(i);
            let fd = (solver.energy(&with_coord(q, k, i, h), load)
                - solver.energy(&with_coord(q, k, i, -h), load))
                / (2.0 * h);
            err = err.max((fd - gk[i]).abs());
            scale = scale.max(gk[i].abs());
        }
    }
    (err, scale)
}

/// The analytic tangent (written out dense) against central differences of the gradient,
/// the clamped first node left out: the largest difference and the largest tangent entry.
pub fn tangent_fd_error<const N: usize>(
    solver: &Solver<f64, N>,
    q: &Config<f64, N>,
    load: &Load<f64>,
) -> (f64, f64) {
    let n = solver.node_count();
    let kd = dense(&solver.tangent(q, load));
    let mut fd = DMatrix::zeros(4 * (n - 1), 4 * (n - 1));
    for j in 1..n {
        for i in 0..4 {
            let h = fd_step(i);
            let gp = gradient_of(solver, &with_coord(q, j, i, h), load);
            let gm = gradient_of(solver, &with_coord(q, j, i, -h), load);
            for r in 1..n {
                for c in 0..4 {
                    fd[(4 * (r - 1) + c, 4 * (j - 1) + i)] = (gp[r][c] - gm[r][c]) / (2.0 * h);
                }
            }
        }
    }
    ((&kd - &fd).amax(), kd.amax())
}

/// The actuation Jacobian (per N·m, times the chamber curve's slope per Pa) against central
/// differences (±50 Pa) of warm forward solves at 130 / −70 kPa with 30 g, away from P = 0
/// (the kink of the chamber selection and of |P|); `what` names the case in a failure.
pub fn assert_actuation_jacobian_matches_fd<const N: usize>(
    robot: &ancf_core::Robot<f64>,
    solver: &Solver<f64, N>,
    what: &str,
) {
    let p = [130e3, -70e3];
    let load = robot
        .load_from_pressures_pa(&p)
        .unwrap()
        .with_payload_kg(0.03);
    let sol = solver.solve(&load).unwrap();
    let jac = solver.actuation_jacobian(&sol).unwrap();
    for i in 0..2 {
        let h = 50.0; // Pa
        let tip = |d: f64| {
            let mut pp = p;
            pp[i] += d;
            let l = robot
                .load_from_pressures_pa(&pp)
                .unwrap()
                .with_payload_kg(0.03);
            solver.solve_from(&sol, &l).unwrap().tip()
        };
        let (a, b) = (tip(h), tip(-h));
        let slope = robot.sections()[i].torque_slope_n_m_per_pa(p[i]);
        let fd = [(a.x_m - b.x_m) / (2.0 * h), (a.y_m - b.y_m) / (2.0 * h)];
        for (r, fd) in fd.into_iter().enumerate() {
            let an = jac.tip[r][i] * slope;
            assert!(
                (an - fd).abs() < 1e-5 * an.abs().max(1e-9),
                "{what}, section {i}, row {r}: {an:e} vs {fd:e}"
            );
        }
    }
}
