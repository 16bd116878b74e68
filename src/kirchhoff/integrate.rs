//! The right-hand side of the rod's ODE with its variational equations, and the three
//! one-step integrators (module docs of [`super`]; the explicit two in [`super::rk`]).

use super::rk::{rk4, rk6};
use super::Integrator;

/// ODE state: `[θ, m, x, y]` and three variational columns `(u, v)` of `∂(θ, m)`: with
/// respect to the segment's initial `θ`, to its initial `m`, and the Jacobi field of the
/// stability test (module docs).
pub(super) type State = [f64; 10];

/// Where the first variational column sits in a [`State`].
pub(super) const COLUMNS: [usize; 3] = [4, 6, 8];

/// One flexible part, with the load factor already applied to gravity.
#[derive(Clone, Copy, Debug)]
pub(super) struct Flex {
    pub(super) len: f64,
    pub(super) ei: f64,
    pub(super) torque: f64,
    pub(super) rho: f64,
    /// Gravity times load factor, m/s².
    pub(super) g: f64,
    /// Mass beyond the end of the flexible part (its plate included), kg.
    pub(super) w_end: f64,
}

impl Flex {
    /// Right-hand side at local arc length `s` (from the part's start).
    #[inline]
    fn rhs(&self, s: f64, y: &State) -> State {
        let (sn, cs) = y[0].sin_cos();
        let gw = self.g * (self.w_end + self.rho * (self.len - s));
        let gws = gw * sn;
        [
            (y[1] + self.torque) / self.ei,
            gw * cs,
            cs,
            sn,
            y[5] / self.ei,
            -gws * y[4],
            y[7] / self.ei,
            -gws * y[6],
            y[9] / self.ei,
            -gws * y[8],
        ]
    }
}

/// One step of the 3-stage Gauss–Legendre method; the stage equations are solved by
/// fixed-point iteration, which contracts by about `h κ` per sweep at these step sizes.
fn gl6_step(f: &Flex, s: f64, y: &State, h: f64) -> State {
    let r15 = 15f64.sqrt();
    let c = [0.5 - r15 / 10.0, 0.5, 0.5 + r15 / 10.0];
    let a = [
        [5.0 / 36.0, 2.0 / 9.0 - r15 / 15.0, 5.0 / 36.0 - r15 / 30.0],
        [5.0 / 36.0 + r15 / 24.0, 2.0 / 9.0, 5.0 / 36.0 - r15 / 24.0],
        [5.0 / 36.0 + r15 / 30.0, 2.0 / 9.0 + r15 / 15.0, 5.0 / 36.0],
    ];
    let b = [5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0];
    let k0 = f.rhs(s + 0.5 * h, y);
    let mut k = [k0; 3];
    // Per component: the largest change of a stage derivative over its size.
    let mut worst = f64::INFINITY;
    for _ in 0..100 {
        let mut next = k;
        for (i, n) in next.iter_mut().enumerate() {
            let yi: State = core::array::from_fn(|j| {
                y[j] + h * (a[i][0] * k[0][j] + a[i][1] * k[1][j] + a[i][2] * k[2][j])
            });
            *n = f.rhs(s + c[i] * h, &yi);
        }
        worst = (0..y.len())
            .map(|j| {
                let size = (0..3).map(|i| next[i][j].abs()).fold(0.0, f64::max);
                let change = (0..3)
                    .map(|i| (next[i][j] - k[i][j]).abs())
                    .fold(0.0, f64::max);
                if change == 0.0 {
                    0.0
                } else {
                    change / size
                }
            })
            .fold(0.0, f64::max);
        k = next;
        if worst <= 4.0 * f64::EPSILON {
            break;
        }
    }
    // (Written so that NaN fails too.)
    if worst.is_nan() || worst > 1e-12 {
        // The iteration does not contract (a step far too long): fail the shot.
        return [f64::NAN; 10];
    }
    core::array::from_fn(|j| y[j] + h * (b[0] * k[0][j] + b[1] * k[1][j] + b[2] * k[2][j]))
}

pub(super) fn step(integrator: Integrator, f: &Flex, s: f64, y: &State, h: f64) -> State {
    match integrator {
        Integrator::Rk6 => rk6(|s, y| f.rhs(s, y), s, y, h),
        Integrator::Rk4 => rk4(|s, y| f.rhs(s, y), s, y, h),
        Integrator::GaussLegendre6 => gl6_step(f, s, y, h),
    }
}
