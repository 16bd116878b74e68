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
