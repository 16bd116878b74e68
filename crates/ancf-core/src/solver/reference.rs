//! The actuation of the accurate formulation as a reference configuration
//! ([model page](crate::model#the-accurate-formulation)): a section torque `M` makes each of
//! the section's elements stress-free on its own cubic Hermite interpolant of the arc of
//! curvature `κ0 = M/EI` (instead of the torque pairs `M (θ_end − θ_start)` the paper
//! formulation's load applies), and a pressure-dependent EI is the elements' EI itself.
//! The residual is then nonlinear in the torques, so a load change enters the predictors
//! and the actuation columns through [`Solver::load_derivative`].

use nalgebra::{RealField, Vector2, Vector4};

use crate::config::Config;
use crate::element_accurate::{Expanded, SectionReference};
use crate::formulation::Formulation;

use super::plates::{far_end, tangent_terms};
use super::system::{LoadState, Solver};

/// The section kernels along an assembly's element loop, built when the loop enters a
/// section (one at a time, so the stack does not grow with the section count); always
/// `None` for the paper formulation.
pub(crate) struct Kernels<'a, T, const N: usize> {
    solver: &'a Solver<T, N>,
    st: &'a LoadState<T>,
    /// Elements `start..end` share `kernel`.
    start: usize,
    end: usize,
    kernel: Option<Expanded<T>>,
}

impl<T: RealField + Copy, const N: usize> Kernels<'_, T, N> {
    /// The kernel of element `el`.
    #[inline]
    pub(crate) fn at(&mut self, el: usize) -> Option<&Expanded<T>> {
        if !self.solver.by_reference() {
            return None;
        }
        if el < self.start || el >= self.end {
            let i = self.solver.section_of(el);
            (self.start, self.end) = self.solver.section_nodes[i];
            self.kernel = self.solver.section_reference(self.st, i).and_then(|r| {
                let t = self.solver.tables[self.start].accurate()?;
                Some(t.kernel(&r.reference))
            });
        }
        self.kernel.as_ref()
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Whether the elements are the accurate formulation's (actuated by their reference).
    #[inline]
    pub(crate) fn by_reference(&self) -> bool {
        self.robot.formulation() == Formulation::Accurate
    }

    /// The section of element `el`.
    #[inline]
    pub(crate) fn section_of(&self, el: usize) -> usize {
        let n = self.robot.sections().len();
        (0..n)
            .find(|&i| el < self.section_nodes[i].1)
            .unwrap_or(n - 1)
    }

    /// Section `i`'s reference under the torques and EI rises of `st` (a few sines), `None`
    /// for the paper formulation.
    pub(crate) fn section_reference(
        &self,
        st: &LoadState<T>,
        i: usize,
    ) -> Option<SectionReference<T>> {
        if !self.by_reference() {
            return None;
        }
        let t = self.tables[self.section_nodes[i].0].accurate()?;
        let dei = st.stiffening[i];
        Some(SectionReference::new(
            t,
            st.torques[i],
            self.robot.sections()[i].ei_n_m2 + dei,
            dei != T::zero(),
        ))
    }

    /// The section kernels under `st`, for one loop over the elements.
    pub(crate) fn kernels<'a>(&'a self, st: &'a LoadState<T>) -> Kernels<'a, T, N> {
        Kernels {
            solver: self,
            st,
            start: 0,
            end: 0,
            kernel: None,
        }
    }

    /// The derivative of the residual along a change `delta` of the loads at the loads `at`,
    /// added into `out` (entry 0 is node `first`): the load gradient of `delta` (the residual
    /// is affine in the weight, the tip force and, with the paper formulation, the torques),
    /// plus with the accurate formulation the change of every element's reference.
    pub(crate) fn load_derivative(
        &self,
        q: &Config<T, N>,
        at: &LoadState<T>,
        delta: &LoadState<T>,
        first: usize,
        out: &mut [Vector4<T>],
    ) {
        self.load_gradient(q, delta, first, out, None);
        for i in 0..self.robot.sections().len() {
            let (dm, dei) = (delta.torques[i], delta.stiffening[i]);
            if dm == T::zero() && dei == T::zero() {
                continue;
            }
            let Some(r) = self.section_reference(at, i) else {
                return;
            };
            let d = r.derivative(dm, dei);
            let (a, b) = self.section_nodes[i];
            let Some(t) = self.tables[a].accurate() else {
                return;
            };
            let kernel = t.kernel(&r.reference);
            for el in a..b {
                let qa = &q.q[el];
                let plate = self.plate_before(el);
                let qm = if plate != T::zero() {
                    far_end(qa, plate)
                } else {
                    *qa
                };
                let (mut gm, mut gb) = (Vector4::zeros(), Vector4::zeros());
                kernel.accumulate_reference_derivative(&qm, &q.q[el + 1], &d, &mut gm, &mut gb);
                let ga = if plate != T::zero() {
                    // Through the plate map [r + d·t, r'] (as `mapped_elastic`).
                    let (_, jac, _) = tangent_terms(Vector2::new(qa[2], qa[3]), Vector2::zeros());
                    let gs = jac * Vector2::new(gm[0], gm[1]) * plate;
                    Vector4::new(gm[0], gm[1], gm[2] + gs.x, gm[3] + gs.y)
                } else {
                    gm
                };
                if let Some(j) = el.checked_sub(first) {
                    out[j] += ga;
                }
                if let Some(j) = (el + 1).checked_sub(first) {
                    out[j] += gb;
                }
            }
        }
    }
}
