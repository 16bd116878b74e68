//! The discretised system: the solver's element tables, the loads along a path in the form
//! the assembly uses, and the assembly of the residual (energy gradient) and the tangent (its
//! Hessian) over the free nodes.

use nalgebra::{Matrix4, RealField, Vector2, Vector4};

use crate::config::Config;
use crate::element::ElementTables;
use crate::load::Load;
use crate::robot::{Robot, MAX_SECTIONS};
use crate::scalar::c;
use crate::tridiag::{BlockTridiag, Factor};

use super::options::SolverOptions;

/// A Newton equilibrium solver for one robot, with room for `N` nodes.
///
/// All state lives inline (no heap): the solver holds per-element tables and scratch for the
/// tangent, so `N` sets its size (about 0.5 KiB per node for `f64`).
///
/// ```
/// use ancf_core::{Load, Robot, Solver};
/// let robot = Robot::<f64>::paper();
/// let solver = Solver::<f64, 33>::new(&robot).unwrap();
/// let load = robot.load_from_pressures_pa(&[100e3, -50e3]).unwrap().with_payload_kg(0.03);
/// let sol = solver.solve(&load).unwrap();
/// assert!(sol.stable && sol.tip().y_m < 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct Solver<T, const N: usize> {
    pub(super) robot: Robot<T>,
    /// One per element, base first.
    pub(super) tables: [ElementTables<T>; N],
    /// First and last node of each section.
    pub(super) section_nodes: [(usize, usize); MAX_SECTIONS],
    /// Nodes of the backbone (`1 + Σ elements`), the base node included.
    pub(super) nodes: usize,
    /// The base node `[x, y, x', y']`, held fixed.
    pub(super) base: Vector4<T>,
    /// Total flexible length, m: the scale of position updates.
    pub(super) length: T,
    /// Per element, the length of the plate before its first node, m (0 for most).
    pub(super) joint_plate: [T; N],
    /// Per section, its end plate's length (m) and weight (N).
    pub(super) plates: [(T, T); MAX_SECTIONS],
    /// Whether any plate has a length or a mass (else the plate terms are skipped).
    pub(super) has_plates: bool,
    /// Whether any section's EI grows with its pressure.
    pub(super) has_stiffening: bool,
    /// Newton and continuation settings.
    pub options: SolverOptions<T>,
}

/// The loads along a path, in the form the assembly uses.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LoadState<T> {
    /// Section torques, N·m.
    pub(super) torques: [T; MAX_SECTIONS],
    /// Tip force (payload weight included), N.
    pub(super) force: Vector2<T>,
    /// Fraction of the robot's own weight, 0–1.
    pub(super) gravity: T,
    /// Rise of each section's EI with its pressure, N·m² (0 for constant EI).
    pub(super) stiffening: [T; MAX_SECTIONS],
}

impl<T: RealField + Copy> LoadState<T> {
    /// A unit torque on section `i` and nothing else: a column of `∂R/∂M`.
    pub(crate) fn unit_torque(i: usize) -> Self {
        let mut torques = [T::zero(); MAX_SECTIONS];
        torques[i] = T::one();
        LoadState {
            torques,
            force: Vector2::zeros(),
            gravity: T::zero(),
            stiffening: [T::zero(); MAX_SECTIONS],
        }
    }

    /// The same loads with other section torques.
    pub(crate) fn with_torques(mut self, torques: [T; MAX_SECTIONS]) -> Self {
        self.torques = torques;
        self
    }

    /// The point `s` of the straight path from `self` to `to`.
    pub(crate) fn lerp(&self, to: &Self, s: T) -> Self {
        let mut torques = self.torques;
        for (t, (a, b)) in torques
            .iter_mut()
            .zip(self.torques.iter().zip(to.torques.iter()))
        {
            *t = *a + (*b - *a) * s;
        }
        let mut stiffening = self.stiffening;
        for (t, (a, b)) in stiffening
            .iter_mut()
            .zip(self.stiffening.iter().zip(to.stiffening.iter()))
        {
            *t = *a + (*b - *a) * s;
        }
        LoadState {
            torques,
            force: self.force + (to.force - self.force) * s,
            gravity: self.gravity + (to.gravity - self.gravity) * s,
            stiffening,
        }
    }

    /// `self − other`, component by component.
    pub(crate) fn minus_state(&self, other: &Self) -> Self {
        let mut torques = self.torques;
        for (t, o) in torques.iter_mut().zip(other.torques.iter()) {
            *t -= *o;
        }
        let mut stiffening = self.stiffening;
        for (t, o) in stiffening.iter_mut().zip(other.stiffening.iter()) {
            *t -= *o;
        }
        LoadState {
            torques,
            force: self.force - other.force,
            gravity: self.gravity - other.gravity,
            stiffening,
        }
    }
}

/// Scratch for one Newton iteration.
pub(crate) struct Work<T, const N: usize> {
    /// The tangent over the free nodes.
    pub(super) k: BlockTridiag<T, N>,
    /// Its factorisation.
    pub(super) f: Factor<T, N>,
    /// Whether `f` holds the tangent at the configuration last accepted (within the
    /// convergence tolerance), so a predictor can reuse it.
    pub(super) factored: bool,
    /// The residual over the free nodes (entry `j` is node `j + 1`).
    pub(super) r: [Vector4<T>; N],
}

impl<T: RealField + Copy, const N: usize> Work<T, N> {
    /// Factors the assembled tangent; `false` when it is singular.
    pub(crate) fn factor(&mut self) -> bool {
        self.k.factor_into(&mut self.f)
    }

    /// Solves `K x = b` in place with the last factorisation.
    pub(crate) fn solve(&self, b: &mut [Vector4<T>]) {
        self.f.solve_in_place(b);
    }

    /// The residual of the last assembly, free nodes first (`N` entries, the first
    /// `nodes − 1` in use).
    pub(crate) fn residual_mut(&mut self) -> &mut [Vector4<T>; N] {
        &mut self.r
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Total flexible length, m.
    pub(crate) fn length_m(&self) -> T {
        self.length
    }

    /// The loads of `load` in the form the assembly uses, with the full weight.
    pub(crate) fn state(&self, load: &Load<T>) -> LoadState<T> {
        let mut torques = [T::zero(); MAX_SECTIONS];
        torques[..load.torques_n_m().len()].copy_from_slice(load.torques_n_m());
        LoadState {
            torques,
            force: load.tip_force_n
                + Vector2::new(T::zero(), -load.payload_kg * self.robot.gravity_m_s2()),
            gravity: T::one(),
            stiffening: self.stiffening(&torques),
        }
    }

    /// Fresh scratch for this robot's node count.
    pub(crate) fn work(&self) -> Work<T, N> {
        Work {
            k: BlockTridiag::zeros(self.nodes - 1),
            f: Factor::new(self.nodes - 1),
            factored: false,
            r: [Vector4::zeros(); N],
        }
    }

    /// The residual alone (no tangent) into `w.r`.
    pub(super) fn assemble_residual(
        &self,
        q: &Config<T, N>,
        st: &LoadState<T>,
        w: &mut Work<T, N>,
    ) {
        let m = self.nodes - 1;
        for r in w.r.iter_mut().take(m) {
            *r = Vector4::zeros();
        }
        let mut g0 = Vector4::zeros();
        let mut kernels = self.kernels(st);
        for el in 0..m {
            let (qa, qb) = (&q.q[el], &q.q[el + 1]);
            let r = kernels.at(el);
            if el == 0 {
                self.tables[0].accumulate_gradient_about(qa, qb, &mut g0, &mut w.r[0], r);
            } else if self.has_plates && self.plate_before(el) != T::zero() {
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.mapped_elastic(el, qa, qb, &mut rlo[el - 1], &mut rhi[0], None, r);
            } else {
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.tables[el].accumulate_gradient_about(qa, qb, &mut rlo[el - 1], &mut rhi[0], r);
            }
        }
        self.load_gradient(q, st, 1, &mut w.r, None);
    }

    /// Infinity norm of the residual in `work`.
    pub(super) fn residual_norm(&self, work: &Work<T, N>) -> T {
        let mut m = T::zero();
        for r in work.r.iter().take(self.nodes - 1) {
            m = m.max(r.amax());
        }
        m
    }

    /// The residual norm at `q` as an `f64`, for error reports.
    pub(super) fn residual_norm_f64(
        &self,
        q: &Config<T, N>,
        st: &LoadState<T>,
        work: &mut Work<T, N>,
    ) -> f64 {
        self.assemble(q, st, work);
        nalgebra::try_convert(self.residual_norm(work)).unwrap_or(f64::NAN)
    }

    /// Adds the load part of the gradient (gravity, tip force, torques) into `out`, whose
    /// entry 0 is node `first`; with `hess`, also the torque Hessian into the diagonal blocks
    /// (free-node indexing).
    pub(crate) fn load_gradient(
        &self,
        q: &Config<T, N>,
        st: &LoadState<T>,
        first: usize,
        out: &mut [Vector4<T>],
        mut hess: Option<&mut BlockTridiag<T, N>>,
    ) {
        let idx = |node: usize| node.checked_sub(first);
        for el in 0..self.nodes - 1 {
            let g = self.tables[el].gravity_gradient();
            if let Some(a) = idx(el) {
                out[a][1] += st.gravity * g[0];
                out[a][3] += st.gravity * g[1];
            }
            if let Some(b) = idx(el + 1) {
                out[b][1] += st.gravity * g[2];
                out[b][3] += st.gravity * g[3];
            }
        }
        if let Some(t) = idx(self.nodes - 1) {
            out[t][0] -= st.force.x;
            out[t][1] -= st.force.y;
        }
        if self.has_plates {
            self.plate_load_gradient(q, st, first, out, hess.as_deref_mut());
        }
        // The accurate formulation's torques and EI rises act through the elements'
        // reference instead (`reference.rs`).
        if self.by_reference() {
            return;
        }
        if self.has_stiffening {
            self.stiffening_gradient(q, st, first, out, hess.as_deref_mut());
        }
        // Energy Σ_k c_k θ_k with c = +M_i at a section's first node, −M_i at its last.
        for i in 0..self.robot.sections().len() {
            let (a, b) = self.section_nodes[i];
            for (node, coeff) in [(a, st.torques[i]), (b, -st.torques[i])] {
                let Some(j) = idx(node) else { continue };
                let v = q.q[node];
                let (xp, yp) = (v[2], v[3]);
                let r2 = xp * xp + yp * yp;
                out[j][2] -= coeff * yp / r2;
                out[j][3] += coeff * xp / r2;
                if let Some(k) = hess.as_deref_mut() {
                    let r4 = r2 * r2;
                    let two: T = c(2.0);
                    let hxx = coeff * two * xp * yp / r4;
                    let hxy = coeff * (yp * yp - xp * xp) / r4;
                    let d = &mut k.diag[j];
                    d[(2, 2)] += hxx;
                    d[(3, 3)] -= hxx;
                    d[(2, 3)] += hxy;
                    d[(3, 2)] += hxy;
                }
            }
        }
    }

    /// Residual (energy gradient) and tangent over the free nodes.
    pub(crate) fn assemble(&self, q: &Config<T, N>, st: &LoadState<T>, w: &mut Work<T, N>) {
        let m = self.nodes - 1;
        w.k.clear();
        for r in w.r.iter_mut().take(m) {
            *r = Vector4::zeros();
        }
        let (mut g0, mut h0a, mut h0b) = (Vector4::zeros(), Matrix4::zeros(), Matrix4::zeros());
        let mut kernels = self.kernels(st);
        for el in 0..m {
            let (qa, qb) = (&q.q[el], &q.q[el + 1]);
            let r = kernels.at(el);
            if el == 0 {
                self.tables[0].accumulate_elastic_about(
                    qa,
                    qb,
                    &mut g0,
                    &mut w.r[0],
                    &mut h0a,
                    &mut h0b,
                    &mut w.k.diag[0],
                    r,
                );
            } else if self.has_plates && self.plate_before(el) != T::zero() {
                let (dlo, dhi) = w.k.diag.split_at_mut(el);
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.mapped_elastic(
                    el,
                    qa,
                    qb,
                    &mut rlo[el - 1],
                    &mut rhi[0],
                    Some((&mut dlo[el - 1], &mut w.k.upper[el - 1], &mut dhi[0])),
                    r,
                );
            } else {
                let (dlo, dhi) = w.k.diag.split_at_mut(el);
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.tables[el].accumulate_elastic_about(
                    qa,
                    qb,
                    &mut rlo[el - 1],
                    &mut rhi[0],
                    &mut dlo[el - 1],
                    &mut w.k.upper[el - 1],
                    &mut dhi[0],
                    r,
                );
            }
        }
        self.load_gradient(q, st, 1, &mut w.r, Some(&mut w.k));
    }
}
