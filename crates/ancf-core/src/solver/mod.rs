//! Static equilibrium: Newton's method on the block-tridiagonal tangent, with load paths that
//! keep the answer on the branch continuous with the unloaded robot.
//!
//! A cold solve goes in two stages, the order the physics allows without snapping:
//! 1. **torques only** (weightless): the exact answer is a chain of circular arcs, curvature
//!    `M_i / EI_i` per section, used as the seed of a few Newton steps;
//! 2. **gravity and payload**, ramped from 0 to 1 by a predictor–corrector continuation: the
//!    tangent predicts the next state, Newton corrects it, and a step is kept only when Newton
//!    converges quickly, stays near the prediction and lands on a stable (positive definite)
//!    equilibrium; otherwise the step is halved.
//!
//! Ramping every load at once snaps through on a horizontal robot with a heavy payload, and
//! line searches stall in the narrow valley a large `EA` makes, so neither is used. Inside each
//! corrector, full Newton steps are taken (the first ones may overshoot to large strains and
//! recover: strain is deliberately not clamped), but each update is applied as a *rotation*
//! of the node slopes and element chords rather than a linear increment: the two agree to
//! first order, so Newton stays quadratic, while the rotated iterate stays nearly
//! inextensible instead of climbing the `EA` valley wall. This halves the iteration count.
//!
//! Where the path meets a genuine limit point (the branch folds, or the robot buckles under
//! its own weight), the robot snaps: a pseudo-transient descent finds the stable equilibrium
//! it falls into, the path goes on from there, and [`Solution::snap_throughs`] counts it
//! ([`SolverOptions::snap_through`] turns this into an error instead).
//!
//! A warm solve follows the straight load path from a previous solution's load to the new one,
//! so a sequence of small load changes stays on one branch.
//!
//! # Layout
//!
//! - this file: the public API ([`Solver`]'s constructor and solves, [`Solution`], [`Tip`],
//!   [`SolverOptions`]);
//! - `path`: the continuation along a load path, its step-size control and the snap-through
//!   descent;
//! - `newton`: the one Newton loop both solvers run, and the rotated update;
//! - `system`: the solver's state, the loads along a path, and the assembly of the residual
//!   and the tangent;
//! - `options`: the tuning;
//! - `plates` and `stiffening`: the terms of rigid end plates and of a pressure-dependent EI,
//!   which `system` adds to its assembly (they read the solver's tables from `system`).
//!
//! Each of the first four files uses only the ones listed after it.

use nalgebra::{Matrix4, RealField, Vector2, Vector4};

use crate::config::Config;
use crate::element::{ElementParams, ElementTables};
use crate::error::SolveError;
use crate::load::Load;
use crate::robot::{Robot, MAX_SECTIONS};
use crate::scalar::c;
#[cfg(feature = "kernels")]
use crate::tridiag::BlockTridiag;

mod newton;
mod options;
mod path;
mod plates;
mod reference;
mod stiffening;
mod system;

pub use options::SolverOptions;
pub use system::Solver;

// The internal interface the inverse solver (crate::inverse) builds on, and nothing more:
// - `LoadState` (loads in the assembly's form: `unit_torque`, `with_torques`, `lerp`,
//   `minus_state`) and `Work` (scratch of an iteration: `factor`, `solve`, `residual_mut`);
// - the Newton loop `Solver::newton` over a `NewtonStep`, and its `Fail`;
// - the step-size control `PathStep` of a path, and `PathEnd`;
// - the `Solver` methods `state`, `work`, `assemble`, `load_gradient`, `step_norm`,
//   `rotate`, `rotation_rate`, `length_m` and `finish`.
// Everything else in solver/ is private to it.
pub(crate) use newton::{Fail, NewtonStep};
pub(crate) use path::{PathEnd, PathStep};
pub(crate) use plates::{far_end, tangent_terms};
pub(crate) use system::{LoadState, Work};

use newton::Equilibrium;

/// An equilibrium and how it was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution<T, const N: usize> {
    /// The configuration.
    pub config: Config<T, N>,
    /// The load it is in equilibrium with.
    pub load: Load<T>,
    /// Newton iterations spent, all stages together.
    pub iterations: usize,
    /// Infinity norm of the energy gradient at the free nodes, N (positions) or N·m
    /// (gradients).
    pub residual: T,
    /// Whether the tangent is positive definite there (a stable equilibrium).
    pub stable: bool,
    /// How many times the load path met a limit point and the robot snapped through to
    /// another stable equilibrium (0 when the answer is continuous with the start; see
    /// [`SolverOptions::snap_through`]).
    pub snap_throughs: usize,
}

/// Tip pose of a solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tip<T> {
    /// Tip x, m.
    pub x_m: T,
    /// Tip y, m.
    pub y_m: T,
    /// Tip direction, rad, in (−π, π].
    pub angle_rad: T,
}

impl<T: RealField + Copy, const N: usize> Solution<T, N> {
    /// Tip position and direction.
    pub fn tip(&self) -> Tip<T> {
        let p = self.config.tip_position_m();
        Tip {
            x_m: p.x,
            y_m: p.y,
            angle_rad: self.config.tip_angle_rad(),
        }
    }

    /// The section torques it was solved for, N·m.
    pub fn torques_n_m(&self) -> &[T] {
        self.load.torques_n_m()
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Prepares a solver for `robot`. Fails when the robot has more than `N` nodes.
    pub fn new(robot: &Robot<T>) -> Result<Self, SolveError> {
        let nodes = robot.node_count();
        if nodes > N {
            return Err(SolveError::TooManyNodes { nodes, capacity: N });
        }
        let g = robot.gravity_m_s2();
        let first = &robot.sections()[0];
        let dummy = ElementTables::new(&ElementParams {
            length_m: first.element_length_m(),
            ei_n_m2: first.ei_n_m2,
            ea_n: first.ea_resolved_n(),
            weight_n_m: first.linear_density_kg_m * g,
        });
        let mut tables = [dummy; N];
        let mut section_nodes = [(0, 0); MAX_SECTIONS];
        let mut joint_plate = [T::zero(); N];
        let mut plates = [(T::zero(), T::zero()); MAX_SECTIONS];
        let mut e = 0;
        for (i, s) in robot.sections().iter().enumerate() {
            plates[i] = (s.plate_length_m, s.plate_mass_kg * g);
            if i > 0 {
                joint_plate[e] = robot.sections()[i - 1].plate_length_m;
            }
            let f = robot.formulation();
            let t = ElementTables::new_for(
                &ElementParams {
                    length_m: s.element_length_m(),
                    ei_n_m2: s.ei_n_m2,
                    ea_n: s.ea_for_n(f),
                    weight_n_m: s.linear_density_kg_m * g,
                },
                f,
            );
            section_nodes[i] = (e, e + s.elements);
            for _ in 0..s.elements {
                tables[e] = t;
                e += 1;
            }
        }
        let b = robot.base();
        let (sa, ca) = b.angle_rad.sin_cos();
        Ok(Solver {
            robot: *robot,
            tables,
            section_nodes,
            nodes,
            base: Vector4::new(b.offset_m * ca, b.offset_m * sa, ca, sa),
            length: robot.length_m(),
            joint_plate,
            has_plates: plates
                .iter()
                .any(|&(d, w)| d != T::zero() || w != T::zero()),
            has_stiffening: robot
                .sections()
                .iter()
                .any(|s| s.ei_per_kpa_n_m2 != T::zero()),
            plates,
            options: SolverOptions::for_formulation(robot.formulation()),
        })
    }

    /// The robot this solver was built for.
    pub fn robot(&self) -> &Robot<T> {
        &self.robot
    }

    /// Nodes of the discretised backbone.
    pub fn node_count(&self) -> usize {
        self.nodes
    }

    /// Samples the backbone curve of `q` (the cubic Hermite interpolation inside each
    /// element), `per_element` points per element plus the base node, calling
    /// `f(section_index, point_m)` in order from the base: for drawing.
    pub fn sample_backbone(
        &self,
        q: &Config<T, N>,
        per_element: usize,
        mut f: impl FnMut(usize, Vector2<T>),
    ) {
        let b = q.q[0];
        f(0, Vector2::new(b[0], b[1]));
        let mut e = 0;
        for (i, s) in self.robot.sections().iter().enumerate() {
            for _ in 0..s.elements {
                for k in 1..=per_element.max(1) {
                    let xi = c::<T>(k as f64) / c(per_element.max(1) as f64);
                    f(i, s.backbone_point_m(&q.q[e], &q.q[e + 1], xi));
                }
                e += 1;
            }
        }
    }

    /// The straight, unloaded configuration along the base direction.
    pub fn straight(&self) -> Config<T, N> {
        let mut q = [Vector4::zeros(); N];
        let dir = Vector2::new(self.base[2], self.base[3]);
        let mut x = T::zero();
        let mut k = 0;
        q[0] = self.base;
        for s in self.robot.sections() {
            let l = s.element_length_m();
            for _ in 0..s.elements {
                x += l;
                k += 1;
                let p = Vector2::new(self.base[0], self.base[1]) + dir * x;
                q[k] = Vector4::new(p.x, p.y, dir.x, dir.y);
            }
            x += s.plate_length_m;
        }
        self.config(q)
    }

    /// The exact weightless shape under section torques: one circular arc per section with
    /// curvature `M_i / EI_i`, sampled at the nodes (the seed of a cold solve).
    pub fn arcs(&self, torques_n_m: &[T]) -> Config<T, N> {
        let mut q = [Vector4::zeros(); N];
        q[0] = self.base;
        let mut theta = self.robot.base().angle_rad;
        let mut p = Vector2::new(self.base[0], self.base[1]);
        let mut k = 0;
        for (i, s) in self.robot.sections().iter().enumerate() {
            let m = torques_n_m.get(i).copied().unwrap_or(T::zero());
            let kappa = if self.has_stiffening {
                m / (s.ei_n_m2 + s.stiffening_of_torque(m).0)
            } else {
                m / s.ei_n_m2
            };
            let l = s.element_length_m();
            let dth = kappa * l;
            for _ in 0..s.elements {
                // Chord of an arc of length l turning by dth: exact, and fine as dth → 0.
                let half = dth * c(0.5);
                let chord = if half.abs() > c(1e-6) {
                    l * half.sin() / half
                } else {
                    l * (T::one() - half * half / c(6.0))
                };
                let mid = theta + half;
                p += Vector2::new(mid.cos(), mid.sin()) * chord;
                theta += dth;
                k += 1;
                q[k] = Vector4::new(p.x, p.y, theta.cos(), theta.sin());
            }
            if s.plate_length_m != T::zero() {
                p += Vector2::new(theta.cos(), theta.sin()) * s.plate_length_m;
            }
        }
        self.config(q)
    }

    /// A configuration of this robot's nodes (with its tip plate).
    fn config(&self, q: [Vector4<T>; N]) -> Config<T, N> {
        Config {
            q,
            len: self.nodes,
            tip_plate_m: self.tip_plate_m(),
        }
    }

    /// Length of the tip plate (the last section's), m.
    pub(crate) fn tip_plate_m(&self) -> T {
        self.plates[self.robot.sections().len() - 1].0
    }

    /// Equilibrium under `load`, from the unloaded robot, on the branch continuous with it
    /// (see the module docs for the load path).
    pub fn solve(&self, load: &Load<T>) -> Result<Solution<T, N>, SolveError> {
        load.validate(self.robot.sections().len())?;
        let full = self.state(load);
        let torques_only = LoadState {
            torques: full.torques,
            force: Vector2::zeros(),
            gravity: T::zero(),
            stiffening: full.stiffening,
        };
        let mut work = self.work();
        let mut iterations = 0;
        // Stage 1: weightless arcs, polished by Newton. Should that fail (very large
        // torques on few elements), follow the torque path from the straight rod instead.
        let mut q = self.arcs(load.torques_n_m());
        let mut snaps = 0;
        let loose = self.options.path_tolerance;
        match self.newton(
            &mut Equilibrium {
                load: &torques_only,
            },
            &mut q,
            &mut work,
            &mut iterations,
            self.options.max_iterations,
            loose,
            None,
        ) {
            Ok(true) => {}
            _ => {
                q = self.straight();
                let zero = LoadState {
                    torques: [T::zero(); MAX_SECTIONS],
                    force: Vector2::zeros(),
                    gravity: T::zero(),
                    stiffening: [T::zero(); MAX_SECTIONS],
                };
                snaps = self
                    .follow(
                        &mut q,
                        &zero,
                        &torques_only,
                        &mut work,
                        &mut iterations,
                        "torques",
                    )?
                    .snaps;
            }
        }
        // Stage 2: gravity and payload.
        let mut end = self.follow(
            &mut q,
            &torques_only,
            &full,
            &mut work,
            &mut iterations,
            "gravity and payload",
        )?;
        end.snaps += snaps;
        Ok(self.finish(q, load, &full, &mut work, iterations, end))
    }

    /// Equilibrium under `load`, following the load path from a previous solution (warm start
    /// for sequences: stays on the previous solution's branch).
    pub fn solve_from(
        &self,
        start: &Solution<T, N>,
        load: &Load<T>,
    ) -> Result<Solution<T, N>, SolveError> {
        load.validate(self.robot.sections().len())?;
        start.load.validate(self.robot.sections().len())?;
        if start.config.len != self.nodes {
            return Err(SolveError::StartMismatch {
                given: start.config.len,
                nodes: self.nodes,
            });
        }
        let from = self.state(&start.load);
        let to = self.state(load);
        let mut work = self.work();
        let mut iterations = 0;
        let mut q = start.config;
        q.tip_plate_m = self.tip_plate_m();
        let end = self.follow(&mut q, &from, &to, &mut work, &mut iterations, "load step")?;
        Ok(self.finish(q, load, &to, &mut work, iterations, end))
    }

    /// Plain Newton iterations from any configuration with the full load: fast, but with no
    /// guarantee about which equilibrium it lands on.
    pub fn solve_newton_from(
        &self,
        start: &Config<T, N>,
        load: &Load<T>,
    ) -> Result<Solution<T, N>, SolveError> {
        load.validate(self.robot.sections().len())?;
        if start.len != self.nodes {
            return Err(SolveError::StartMismatch {
                given: start.len,
                nodes: self.nodes,
            });
        }
        let st = self.state(load);
        let mut work = self.work();
        let mut iterations = 0;
        let mut q = *start;
        q.q[0] = self.base;
        q.tip_plate_m = self.tip_plate_m();
        match self.newton(
            &mut Equilibrium { load: &st },
            &mut q,
            &mut work,
            &mut iterations,
            self.options.max_iterations,
            self.options.tolerance,
            None,
        ) {
            Ok(stable) => Ok(self.finish(
                q,
                load,
                &st,
                &mut work,
                iterations,
                PathEnd { stable, snaps: 0 },
            )),
            Err(Fail::Singular) => Err(SolveError::Singular),
            Err(_) => Err(SolveError::NotConverged {
                iterations,
                residual: self.residual_norm_f64(&q, &st, &mut work),
            }),
        }
    }

    /// Total potential energy `Π(q)`, J ([energy](crate::model#energy-and-equilibrium)). The torque term uses the node angles
    /// `atan2(y', x')` as they are, so compare energies only of nearby configurations.
    pub fn energy(&self, q: &Config<T, N>, load: &Load<T>) -> T {
        let st = self.state(load);
        let mut kernels = self.kernels(&st);
        let mut e = T::zero();
        for el in 0..self.nodes - 1 {
            let d = self.plate_before(el);
            let qa = if d != T::zero() {
                plates::far_end(&q.q[el], d)
            } else {
                q.q[el]
            };
            let r = kernels.at(el);
            e += self.tables[el].energy_about(&qa, &q.q[el + 1], st.gravity, r);
        }
        if self.has_plates {
            e += self.plate_energy(q, &st);
        }
        let tip = q.q[self.nodes - 1];
        e -= st.force.x * tip[0] + st.force.y * tip[1];
        if self.by_reference() {
            // The torques and EI rises are in the elements' reference.
            return e;
        }
        if self.has_stiffening {
            e += self.stiffening_energy(q, &st);
        }
        for i in 0..self.robot.sections().len() {
            let (a, b) = self.section_nodes[i];
            e -= st.torques[i] * (q.node_angle_rad(b) - q.node_angle_rad(a));
        }
        e
    }

    /// Energy gradient `∂Π/∂q` at every node (the base node's entry is reported too, though it
    /// is held fixed: it is the reaction at the clamp with the sign reversed).
    ///
    /// `out` needs one entry per node; a shorter one, or a configuration of another robot, is
    /// the error [`SolveError::StartMismatch`].
    pub fn gradient(
        &self,
        q: &Config<T, N>,
        load: &Load<T>,
        out: &mut [Vector4<T>],
    ) -> Result<(), SolveError> {
        if out.len() < self.nodes || q.len != self.nodes {
            return Err(SolveError::StartMismatch {
                given: out.len().min(q.len),
                nodes: self.nodes,
            });
        }
        let st = self.state(load);
        let (mut haa, mut hab, mut hbb) = (Matrix4::zeros(), Matrix4::zeros(), Matrix4::zeros());
        for g in out.iter_mut().take(self.nodes) {
            *g = Vector4::zeros();
        }
        let mut kernels = self.kernels(&st);
        for el in 0..self.nodes - 1 {
            let (lo, hi) = out.split_at_mut(el + 1);
            let r = kernels.at(el);
            if self.plate_before(el) != T::zero() {
                let hess = Some((&mut haa, &mut hab, &mut hbb));
                let (qa, qb) = (&q.q[el], &q.q[el + 1]);
                self.mapped_elastic(el, qa, qb, &mut lo[el], &mut hi[0], hess, r);
                continue;
            }
            self.tables[el].accumulate_elastic_about(
                &q.q[el],
                &q.q[el + 1],
                &mut lo[el],
                &mut hi[0],
                &mut haa,
                &mut hab,
                &mut hbb,
                r,
            );
        }
        self.load_gradient(q, &st, 0, out, None);
        Ok(())
    }

    /// The tangent (Hessian of `Π`) over the free nodes `1..n` (feature `kernels`).
    #[cfg(feature = "kernels")]
    pub fn tangent(&self, q: &Config<T, N>, load: &Load<T>) -> BlockTridiag<T, N> {
        let st = self.state(load);
        let mut w = self.work();
        self.assemble(q, &st, &mut w);
        w.k
    }

    /// The solution at the end of a solve: `q` with its residual under `st`.
    pub(crate) fn finish(
        &self,
        q: Config<T, N>,
        load: &Load<T>,
        st: &LoadState<T>,
        work: &mut Work<T, N>,
        iterations: usize,
        end: PathEnd,
    ) -> Solution<T, N> {
        let mut q = q;
        q.tip_plate_m = self.tip_plate_m();
        self.assemble_residual(&q, st, work);
        let residual = self.residual_norm(work);
        Solution {
            config: q,
            load: *load,
            iterations,
            residual,
            stable: end.stable,
            snap_throughs: end.snaps,
        }
    }
}
