//! Derivatives of an equilibrium with respect to the model's parameters.
//!
//! At an equilibrium `R(q, θ) = 0` (`R = ∂Π/∂q` over the free nodes), so for any parameter
//! `θ` (a stiffness, a density, a chamber coefficient, the base angle) the equilibrium moves
//! by `dq/dθ = −K⁻¹ ∂R/∂θ`, `K = ∂R/∂q` the tangent. The actuation Jacobian is the torque
//! column of this ([`Solver::actuation_jacobian`]). Two pieces are enough for every other
//! column, and this file gives them:
//!
//! - [`Solver::residual`]: `R` at any configuration for this solver's robot and a load, with
//!   the clamped base node taken from *this* robot (so two solvers for robots that differ in
//!   one parameter give `∂R/∂θ` by a difference at the same free nodes);
//! - [`Solver::equilibrium_tangent`]: the tangent at an equilibrium, factored once, which
//!   then solves `K x = b` for as many right-hand sides as there are parameters.
//!
//! `R` is affine in `EI` (the bending tables scale with `EI`, and with the default rule
//! `EA = 700 · EI / l²` so does the axial one; a given `EA` does not depend on `EI`), in the
//! linear density (the weight term) and in the chamber coefficients (the torques `S · P`), so
//! a difference quotient of `R` in any of them is exact up to rounding, whatever the step.
//! That holds for the paper formulation; the accurate one's reference curvature is a
//! nonlinear function of `M / EI` (its torques act through each element's reference), so
//! there a difference quotient in `EI` or in a chamber coefficient is exact only to first
//! order in the step.

use nalgebra::{RealField, Vector4};

use crate::config::Config;
use crate::error::SolveError;
use crate::load::Load;
use crate::solver::{Solution, Solver, Work};

/// The tangent `K` at an equilibrium, factored: solves `K x = b` over the free nodes.
pub struct EquilibriumTangent<T, const N: usize> {
    work: Work<T, N>,
    free: usize,
}

impl<T: RealField + Copy, const N: usize> EquilibriumTangent<T, N> {
    /// Free nodes (`nodes − 1`): the length of a right-hand side.
    pub fn free_nodes(&self) -> usize {
        self.free
    }

    /// Solves `K x = b` in place; `b[j]` belongs to node `j + 1`, and only the first
    /// [`free_nodes`](Self::free_nodes) entries are read and written.
    pub fn solve_in_place(&self, b: &mut [Vector4<T>]) {
        let m = self.free.min(b.len());
        self.work.solve(&mut b[..m]);
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// The residual `R = ∂Π/∂q` at the free nodes of `q` under `load`, into `out` (entry `j`
    /// is node `j + 1`; `out` needs `nodes − 1` entries). The base node of `q` is ignored:
    /// this solver's robot clamps it.
    pub fn residual(
        &self,
        q: &Config<T, N>,
        load: &Load<T>,
        out: &mut [Vector4<T>],
    ) -> Result<(), SolveError> {
        let n = self.node_count();
        if q.len != n || out.len() + 1 < n {
            return Err(SolveError::StartMismatch {
                given: q.len.min(out.len() + 1),
                nodes: n,
            });
        }
        let b = self.robot().base();
        let (sa, ca) = b.angle_rad.sin_cos();
        let mut at = *q;
        at.q[0] = Vector4::new(b.offset_m * ca, b.offset_m * sa, ca, sa);
        let mut all = [Vector4::zeros(); N];
        self.gradient(&at, load, &mut all[..n])?;
        out[..n - 1].copy_from_slice(&all[1..n]);
        Ok(())
    }

    /// The tangent at the equilibrium `sol`, factored for [`EquilibriumTangent::solve_in_place`].
    /// Fails when it is singular (at a fold the derivatives do not exist).
    pub fn equilibrium_tangent(
        &self,
        sol: &Solution<T, N>,
    ) -> Result<EquilibriumTangent<T, N>, SolveError> {
        let n = self.node_count();
        if sol.config.len != n {
            return Err(SolveError::StartMismatch {
                given: sol.config.len,
                nodes: n,
            });
        }
        let mut work = self.work();
        let st = self.state(&sol.load);
        self.assemble(&sol.config, &st, &mut work);
        if !work.factor() {
            return Err(SolveError::Singular);
        }
        Ok(EquilibriumTangent { work, free: n - 1 })
    }
}
