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

use core::fmt;

use nalgebra::{Matrix4, RealField, Vector2, Vector4};

use crate::config::Config;
use crate::element::{ElementParams, ElementTables};
use crate::load::Load;
use crate::robot::{Robot, MAX_SECTIONS};
use crate::scalar::c;
use crate::tridiag::{BlockTridiag, Factor};

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SolveError {
    /// The robot has more nodes than the solver's capacity `N`.
    TooManyNodes {
        /// Nodes the robot needs (`1 + Σ elements`).
        nodes: usize,
        /// Nodes the solver has room for.
        capacity: usize,
    },
    /// The load gives a different number of torques than the robot has sections.
    WrongTorqueCount {
        /// Torques given.
        given: usize,
        /// Sections of the robot.
        sections: usize,
    },
    /// A load value cannot be used.
    InvalidLoad {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A warm start came from a configuration of another robot.
    StartMismatch {
        /// Nodes of the start configuration.
        given: usize,
        /// Nodes of this robot.
        nodes: usize,
    },
    /// The tangent became singular.
    Singular,
    /// Newton's method did not converge.
    NotConverged {
        /// Iterations spent.
        iterations: usize,
        /// Infinity norm of the residual where it stopped, N or N·m.
        residual: f64,
    },
    /// Along the load path the equilibrium continuous with the start stops existing or
    /// becomes unstable (a limit point: snap-through or buckling) at this fraction of the
    /// load step.
    LimitPoint {
        /// Fraction of the load path reached, 0–1.
        load_fraction: f64,
        /// Which stage: `"torques"` or `"gravity and payload"` for a cold solve, `"load step"`
        /// for a warm one.
        stage: &'static str,
    },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::TooManyNodes { nodes, capacity } => write!(
                f,
                "the robot needs {nodes} nodes but the solver has room for {capacity}; use fewer elements"
            ),
            SolveError::WrongTorqueCount { given, sections } => write!(
                f,
                "{given} torques or pressures given for a robot with {sections} sections"
            ),
            SolveError::InvalidLoad { field, reason } => write!(f, "{field} {reason}"),
            SolveError::StartMismatch { given, nodes } => write!(
                f,
                "the start configuration has {given} nodes but the robot has {nodes}"
            ),
            SolveError::Singular => write!(f, "the tangent stiffness became singular"),
            SolveError::NotConverged { iterations, residual } => write!(
                f,
                "Newton's method did not converge in {iterations} iterations (residual {residual:.3e})"
            ),
            SolveError::LimitPoint { load_fraction, stage } => write!(
                f,
                "no stable equilibrium continuous with the start beyond {:.1} % of the {stage} (snap-through or buckling)",
                load_fraction * 100.0
            ),
        }
    }
}

impl core::error::Error for SolveError {}

/// Tuning of the Newton iterations; the defaults suit `f64` and `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions<T> {
    /// Convergence: the largest Newton update, positions divided by the robot length, falls
    /// below this.
    pub tolerance: T,
    /// Most Newton iterations of one corrector or of a plain Newton solve.
    pub max_iterations: usize,
    /// Most iterations of a whole solve, all stages together.
    pub max_total_iterations: usize,
    /// Largest corrector travel (scaled like `tolerance`) accepted for a continuation step;
    /// a larger one suggests Newton jumped to another branch and the step is halved.
    pub max_corrector_travel: T,
    /// Smallest continuation step before a limit point is declared.
    pub min_step: T,
    /// Convergence tolerance at intermediate points of a load path (they only guide the
    /// path; the end point is solved to `tolerance`).
    pub path_tolerance: T,
    /// Most Newton iterations of one continuation corrector (a slow corrector means the
    /// step was too long).
    pub corrector_iterations: usize,
    /// Largest node rotation a continuation predictor may take in one step, rad.
    pub max_predicted_rotation: T,
    /// At a limit point of the load path (the stable branch folds back or bifurcates), let
    /// the robot snap: descend the energy to the stable equilibrium it falls into and go on
    /// along the path, counting it in [`Solution::snap_throughs`]. When `false`, a limit point
    /// is the error [`SolveError::LimitPoint`].
    pub snap_through: bool,
}

impl<T: RealField + Copy> Default for SolverOptions<T> {
    fn default() -> Self {
        let eps = T::default_epsilon();
        SolverOptions {
            // Well above the rounding floor of either float; Newton's quadratic convergence
            // makes the last update far smaller than the error it leaves.
            tolerance: if eps < c(1e-10) { c(1e-9) } else { c(2e-5) },
            max_iterations: 25,
            max_total_iterations: 400,
            max_corrector_travel: c(0.15),
            min_step: c(1.0 / 1024.0),
            path_tolerance: c(1e-4),
            corrector_iterations: 8,
            max_predicted_rotation: c(0.6),
            snap_through: true,
        }
    }
}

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

/// The loads along a path, in the form the assembly uses.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LoadState<T> {
    pub(crate) torques: [T; MAX_SECTIONS],
    pub(crate) force: Vector2<T>,
    pub(crate) gravity: T,
}

impl<T: RealField + Copy> LoadState<T> {
    pub(crate) fn lerp(&self, to: &Self, s: T) -> Self {
        let mut torques = self.torques;
        for (t, (a, b)) in torques
            .iter_mut()
            .zip(self.torques.iter().zip(to.torques.iter()))
        {
            *t = *a + (*b - *a) * s;
        }
        LoadState {
            torques,
            force: self.force + (to.force - self.force) * s,
            gravity: self.gravity + (to.gravity - self.gravity) * s,
        }
    }
}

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
    robot: Robot<T>,
    tables: [ElementTables<T>; N],
    /// First and last node of each section.
    pub(crate) section_nodes: [(usize, usize); MAX_SECTIONS],
    pub(crate) nodes: usize,
    base: Vector4<T>,
    pub(crate) length: T,
    /// Newton and continuation settings.
    pub options: SolverOptions<T>,
}

/// `(sin φ, cos φ − 1, sin φ − φ)`, by series for the small angles of late Newton steps
/// (cheaper than `sin_cos`, and free of cancellation).
#[inline]
fn rotation_terms<T: RealField + Copy>(phi: T) -> (T, T, T) {
    if phi.abs() < c(0.05) {
        let p2 = phi * phi;
        let cm1 = -p2 * (c::<T>(0.5) - p2 * (c::<T>(1.0 / 24.0) - p2 * c::<T>(1.0 / 720.0)));
        let smx = -phi
            * p2
            * (c::<T>(1.0 / 6.0) - p2 * (c::<T>(1.0 / 120.0) - p2 * c::<T>(1.0 / 5040.0)));
        (phi + smx, cm1, smx)
    } else {
        let (sn, cs) = phi.sin_cos();
        (sn, cs - T::one(), sn - phi)
    }
}

/// The convergence test of the Newton loops: the scaled update falls below `tol`, or, past
/// `sqrt(tol)`, stops shrinking fourfold (rounding noise has been reached).
pub(crate) struct Progress<T> {
    tol: T,
    near: T,
    previous: T,
}

impl<T: RealField + Copy> Progress<T> {
    pub(crate) fn new(tol: T) -> Self {
        Progress {
            tol,
            near: tol.sqrt(),
            previous: T::max_value().unwrap_or(T::one() / tol),
        }
    }

    /// Records an update's size; `true` when that update converged the iteration.
    pub(crate) fn converged(&mut self, step: T) -> bool {
        let done = step <= self.tol || (step <= self.near && step * c(4.0) > self.previous);
        self.previous = step;
        done
    }
}

/// Step-size control of a path parameter λ from 0 to 1 (loads for the forward solve, target
/// and payload for the inverse): the predictor's step is capped so that no node is predicted
/// to turn more than `max_predicted_rotation`, doubled after a quick corrector and halved
/// after a failed one, down to `min_step` (a limit point).
pub(crate) struct PathStep<T> {
    pub(crate) lambda: T,
    h: T,
}

impl<T: RealField + Copy> PathStep<T> {
    pub(crate) fn new() -> Self {
        PathStep {
            lambda: T::zero(),
            h: T::one(),
        }
    }

    pub(crate) fn done(&self) -> bool {
        self.lambda >= T::one()
    }

    /// The next λ to try, given the predicted rotation rate (rad per unit λ).
    pub(crate) fn propose(&mut self, rate: T, opts: &SolverOptions<T>) -> T {
        if rate * self.h > opts.max_predicted_rotation {
            self.h = (opts.max_predicted_rotation / rate).max(opts.min_step);
        }
        (self.lambda + self.h).min(T::one())
    }

    /// The corrector's tolerance at `target`: loose on the way (the points only guide the
    /// path), tight at the end.
    pub(crate) fn tolerance(target: T, opts: &SolverOptions<T>) -> T {
        if target < T::one() {
            opts.path_tolerance
        } else {
            opts.tolerance
        }
    }

    /// The step to `target` was kept; a corrector of at most 4 iterations doubles the next.
    pub(crate) fn accept(&mut self, target: T, iterations: usize) {
        self.lambda = target;
        if iterations <= 4 {
            self.h = (self.h * c(2.0)).min(T::one());
        }
    }

    /// The step failed: halve it. `false` when it fell below `min_step`: a limit point at
    /// `lambda`.
    pub(crate) fn reject(&mut self, opts: &SolverOptions<T>) -> bool {
        self.h *= c(0.5);
        self.h >= opts.min_step
    }

    /// Goes on from `lambda` (past a snap) with a small step.
    pub(crate) fn resume(&mut self, lambda: T) {
        self.lambda = lambda;
        self.h = c(1.0 / 16.0);
    }
}

/// How a load path ended.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PathEnd {
    pub(crate) stable: bool,
    pub(crate) snaps: usize,
}

/// Most snap-throughs along one load path.
const MAX_SNAPS: usize = 4;
/// Target size of one pseudo-time step while snapping (scaled like the tolerance).
const DESCENT_STEP: f64 = 0.05;
/// Most iterations of one energy descent.
const DESCENT_ITERATIONS: usize = 150;

/// Scratch for one Newton iteration.
pub(crate) struct Work<T, const N: usize> {
    pub(crate) k: BlockTridiag<T, N>,
    pub(crate) f: Factor<T, N>,
    /// Whether `f` holds the tangent at the configuration last accepted (within the
    /// convergence tolerance), so a predictor can reuse it.
    pub(crate) factored: bool,
    pub(crate) r: [Vector4<T>; N],
}

pub(crate) enum Fail {
    Singular,
    Diverged,
    NotConverged,
    Wandered,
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
        let mut e = 0;
        for (i, s) in robot.sections().iter().enumerate() {
            let t = ElementTables::new(&ElementParams {
                length_m: s.element_length_m(),
                ei_n_m2: s.ei_n_m2,
                ea_n: s.ea_resolved_n(),
                weight_n_m: s.linear_density_kg_m * g,
            });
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
            options: SolverOptions::default(),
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
                    f(
                        i,
                        crate::element::position(s.element_length_m(), &q.q[e], &q.q[e + 1], xi),
                    );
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
        }
        Config { q, len: self.nodes }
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
            let kappa = torques_n_m.get(i).copied().unwrap_or(T::zero()) / s.ei_n_m2;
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
        }
        Config { q, len: self.nodes }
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
        };
        let mut work = self.work();
        let mut iterations = 0;
        // Stage 1: weightless arcs, polished by Newton. Should that fail (very large
        // torques on few elements), follow the torque path from the straight rod instead.
        let mut q = self.arcs(load.torques_n_m());
        let mut snaps = 0;
        let loose = self.options.path_tolerance;
        match self.newton(
            &mut q,
            &torques_only,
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
        match self.newton(
            &mut q,
            &st,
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

    /// Total potential energy `Π(q)`, J (DESIGN.md §1.2). The torque term uses the node angles
    /// `atan2(y', x')` as they are, so compare energies only of nearby configurations.
    pub fn energy(&self, q: &Config<T, N>, load: &Load<T>) -> T {
        let st = self.state(load);
        let mut e = T::zero();
        for el in 0..self.nodes - 1 {
            e += self.tables[el].energy(&q.q[el], &q.q[el + 1], st.gravity);
        }
        let tip = q.q[self.nodes - 1];
        e -= st.force.x * tip[0] + st.force.y * tip[1];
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
        for el in 0..self.nodes - 1 {
            let (lo, hi) = out.split_at_mut(el + 1);
            self.tables[el].accumulate_elastic(
                &q.q[el],
                &q.q[el + 1],
                &mut lo[el],
                &mut hi[0],
                &mut haa,
                &mut hab,
                &mut hbb,
            );
        }
        self.load_gradient(q, &st, 0, out, None);
        Ok(())
    }

    /// The tangent (Hessian of `Π`) over the free nodes `1..n`.
    pub fn tangent(&self, q: &Config<T, N>, load: &Load<T>) -> BlockTridiag<T, N> {
        let st = self.state(load);
        let mut w = self.work();
        self.assemble(q, &st, &mut w);
        w.k
    }

    pub(crate) fn state(&self, load: &Load<T>) -> LoadState<T> {
        let mut torques = [T::zero(); MAX_SECTIONS];
        torques[..load.torques_n_m().len()].copy_from_slice(load.torques_n_m());
        LoadState {
            torques,
            force: load.tip_force_n
                + Vector2::new(T::zero(), -load.payload_kg * self.robot.gravity_m_s2()),
            gravity: T::one(),
        }
    }

    pub(crate) fn work(&self) -> Work<T, N> {
        Work {
            k: BlockTridiag::zeros(self.nodes - 1),
            f: Factor::new(self.nodes - 1),
            factored: false,
            r: [Vector4::zeros(); N],
        }
    }

    pub(crate) fn finish(
        &self,
        q: Config<T, N>,
        load: &Load<T>,
        st: &LoadState<T>,
        work: &mut Work<T, N>,
        iterations: usize,
        end: PathEnd,
    ) -> Solution<T, N> {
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

    /// The residual alone (no tangent) into `w.r`.
    fn assemble_residual(&self, q: &Config<T, N>, st: &LoadState<T>, w: &mut Work<T, N>) {
        let m = self.nodes - 1;
        for r in w.r.iter_mut().take(m) {
            *r = Vector4::zeros();
        }
        let mut g0 = Vector4::zeros();
        for el in 0..m {
            let (qa, qb) = (&q.q[el], &q.q[el + 1]);
            if el == 0 {
                self.tables[0].accumulate_gradient(qa, qb, &mut g0, &mut w.r[0]);
            } else {
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.tables[el].accumulate_gradient(qa, qb, &mut rlo[el - 1], &mut rhi[0]);
            }
        }
        self.load_gradient(q, st, 1, &mut w.r, None);
    }

    pub(crate) fn residual_norm(&self, work: &Work<T, N>) -> T {
        let mut m = T::zero();
        for r in work.r.iter().take(self.nodes - 1) {
            m = m.max(r.amax());
        }
        m
    }

    fn residual_norm_f64(&self, q: &Config<T, N>, st: &LoadState<T>, work: &mut Work<T, N>) -> f64 {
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
        for el in 0..m {
            let (qa, qb) = (&q.q[el], &q.q[el + 1]);
            if el == 0 {
                self.tables[0].accumulate_elastic(
                    qa,
                    qb,
                    &mut g0,
                    &mut w.r[0],
                    &mut h0a,
                    &mut h0b,
                    &mut w.k.diag[0],
                );
            } else {
                let (dlo, dhi) = w.k.diag.split_at_mut(el);
                let (rlo, rhi) = w.r.split_at_mut(el);
                self.tables[el].accumulate_elastic(
                    qa,
                    qb,
                    &mut rlo[el - 1],
                    &mut rhi[0],
                    &mut dlo[el - 1],
                    &mut w.k.upper[el - 1],
                    &mut dhi[0],
                );
            }
        }
        self.load_gradient(q, st, 1, &mut w.r, Some(&mut w.k));
    }

    /// Newton iterations at a fixed load. `Ok(stable)` on convergence.
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &self,
        q: &mut Config<T, N>,
        st: &LoadState<T>,
        w: &mut Work<T, N>,
        total: &mut usize,
        max_iter: usize,
        tol: T,
        anchor: Option<(&Config<T, N>, T)>,
    ) -> Result<bool, Fail> {
        let m = self.nodes - 1;
        let mut progress = Progress::new(tol);
        w.factored = false;
        for _ in 0..max_iter {
            if *total >= self.options.max_total_iterations {
                return Err(Fail::NotConverged);
            }
            *total += 1;
            self.assemble(q, st, w);
            if !w.k.factor_into(&mut w.f) {
                return Err(Fail::Singular);
            }
            w.f.solve_in_place(&mut w.r[..m]);
            let step = self.step_norm(&w.r[..m]);
            *q = self.rotate(q, &w.r[..m], -T::one());
            if !step.is_finite() {
                return Err(Fail::Diverged);
            }
            if progress.converged(step) {
                w.factored = true;
                return Ok(w.f.is_positive_definite());
            }
            if self.wandered(q, anchor) {
                return Err(Fail::Wandered);
            }
        }
        Err(Fail::NotConverged)
    }

    /// Whether a corrector has left the prediction's neighbourhood (`anchor`, bound): it is
    /// heading for another branch (or nowhere), so stop now rather than after max_iter.
    pub(crate) fn wandered(&self, q: &Config<T, N>, anchor: Option<(&Config<T, N>, T)>) -> bool {
        match anchor {
            Some((a, bound)) => self.travel(q, a) > bound,
            None => false,
        }
    }

    /// Scaled infinity norm of an update: positions over the robot length, gradients as
    /// they are.
    pub(crate) fn step_norm(&self, dq: &[Vector4<T>]) -> T {
        let inv_len = T::one() / self.length;
        let mut norm = T::zero();
        for d in dq.iter() {
            norm = norm
                .max(d[0].abs() * inv_len)
                .max(d[1].abs() * inv_len)
                .max(d[2].abs())
                .max(d[3].abs());
        }
        if norm.is_finite() {
            norm
        } else {
            T::max_value().unwrap_or(norm)
        }
    }

    /// Predictor–corrector continuation from `from` (where `q` is in equilibrium) to `to`.
    /// Follows the load path from `from` (where `q` is in equilibrium) to `to`.
    fn follow(
        &self,
        q: &mut Config<T, N>,
        from: &LoadState<T>,
        to: &LoadState<T>,
        w: &mut Work<T, N>,
        total: &mut usize,
        stage: &'static str,
    ) -> Result<PathEnd, SolveError> {
        let m = self.nodes - 1;
        let opts = self.options;
        let delta = to.minus_state(from);
        let mut path = PathStep::new();
        let mut tangent: [Vector4<T>; N] = [Vector4::zeros(); N];
        let mut have_tangent = false;
        let mut rate = T::zero();
        let mut stable = true;
        let mut snaps = 0;
        while !path.done() {
            let lambda = path.lambda;
            if *total >= opts.max_total_iterations {
                return Err(SolveError::NotConverged {
                    iterations: *total,
                    residual: self.residual_norm_f64(q, &from.lerp(to, lambda), w),
                });
            }
            if !have_tangent {
                // Predictor: dq/dλ = −K⁻¹ ∂R/∂λ, and ∂R/∂λ is the load gradient of the load
                // difference (the residual is affine in the loads). The last corrector's
                // factorisation is the tangent here, to within its tolerance.
                if !w.factored {
                    *total += 1;
                    self.assemble(q, &from.lerp(to, lambda), w);
                    if !w.k.factor_into(&mut w.f) {
                        return Err(SolveError::Singular);
                    }
                }
                for t in tangent.iter_mut().take(m) {
                    *t = Vector4::zeros();
                }
                self.load_gradient(q, &delta, 1, &mut tangent, None);
                w.f.solve_in_place(&mut tangent[..m]);
                rate = self.rotation_rate(q, &tangent[..m]);
                have_tangent = true;
            }
            let target = path.propose(rate, &opts);
            let mut trial = self.rotate(q, &tangent[..m], lambda - target);
            let predicted = trial;
            let before = *total;
            let tol = PathStep::tolerance(target, &opts);
            let outcome = self.newton(
                &mut trial,
                &from.lerp(to, target),
                w,
                total,
                opts.corrector_iterations,
                tol,
                Some((&predicted, opts.max_corrector_travel)),
            );
            let accepted = match outcome {
                Ok(st) => {
                    stable = st;
                    st && self.travel(&trial, &predicted) <= opts.max_corrector_travel
                }
                Err(_) => false,
            };
            if accepted {
                *q = trial;
                path.accept(target, *total - before);
                have_tangent = false;
            } else if !path.reject(&opts) {
                let limit = SolveError::LimitPoint {
                    load_fraction: nalgebra::try_convert(lambda).unwrap_or(f64::NAN),
                    stage,
                };
                if !opts.snap_through || snaps >= MAX_SNAPS {
                    return Err(limit);
                }
                // Just past the limit point the branch is gone: let the robot fall into
                // the stable equilibrium below it, then go on along the path.
                let past = (lambda + opts.min_step * c(4.0)).min(T::one());
                let mut fallen = *q;
                if !self.descend(&mut fallen, &from.lerp(to, past), w, total) {
                    return Err(limit);
                }
                *q = fallen;
                path.resume(past);
                snaps += 1;
                stable = true;
                have_tangent = false;
            }
        }
        Ok(PathEnd { stable, snaps })
    }

    /// Pseudo-transient continuation to a stable equilibrium at a fixed load: implicit
    /// gradient-flow steps `(K + s·M) Δ = −R` with a diagonal metric `M` and a shift `s` (the
    /// inverse time step) set by the size of the last step: steps of about `DESCENT_STEP`
    /// while the robot falls, and the shift shrinks to zero (plain Newton) as it settles. The
    /// shift keeps every step's matrix positive definite, so it cannot settle on
    /// a saddle; treating the stiff axial term implicitly is what lets it cross the narrow
    /// valley a large `EA` makes, where energy line searches crawl. `true` on convergence to a
    /// stable point.
    fn descend(
        &self,
        q: &mut Config<T, N>,
        st: &LoadState<T>,
        w: &mut Work<T, N>,
        total: &mut usize,
    ) -> bool {
        let m = self.nodes - 1;
        // Stiffness scale: the softest section's EI / L, N·m per rad; positions weigh 1/L².
        let mut mu = T::max_value().unwrap_or(T::one());
        for sct in self.robot.sections() {
            mu = mu.min(sct.ei_n_m2 / sct.length_m);
        }
        let pos_metric = mu / (self.length * self.length);
        let mut shift = T::one();
        let mut previous: Option<T> = None;
        w.factored = false;
        // Tip the robot 1e-4 rad counter-clockwise (more towards the tip) before it falls:
        // harmless where the fall has a direction, and the tie-break where it has none (a
        // perfectly symmetric robot buckling under its own weight).
        let mut tilt: [Vector4<T>; N] = [Vector4::zeros(); N];
        for (k, d) in tilt.iter_mut().enumerate().take(m) {
            let v = q.q[k + 1];
            let a: T = c(1e-4 * ((k + 1) as f64) / (m as f64));
            *d = Vector4::new(T::zero(), T::zero(), -v[3] * a, v[2] * a);
        }
        *q = self.rotate(q, &tilt[..m], T::one());
        for _ in 0..DESCENT_ITERATIONS {
            if *total >= self.options.max_total_iterations {
                return false;
            }
            *total += 1;
            self.assemble(q, st, w);
            // Time-step control by the size of the last step: steps of about `DESCENT_STEP`
            // while the robot falls, growing (shift → 0, plain Newton) as it settles. (The
            // residual is no guide here: it grows while the robot rolls off the saddle.)
            if let Some(p) = previous {
                shift *= (p / c(DESCENT_STEP)).max(c(0.25)).min(c(4.0));
            }
            if shift < c(1e-8) {
                shift = T::zero();
            }
            let mut applied = T::zero();
            loop {
                if shift > applied {
                    let add = shift - applied;
                    for j in 0..m {
                        let d = &mut w.k.diag[j];
                        d[(0, 0)] += add * pos_metric;
                        d[(1, 1)] += add * pos_metric;
                        d[(2, 2)] += add * mu;
                        d[(3, 3)] += add * mu;
                    }
                    applied = shift;
                }
                if w.k.factor_into(&mut w.f) && w.f.is_positive_definite() {
                    break;
                }
                shift = if shift == T::zero() {
                    c(1e-6)
                } else {
                    shift * c(4.0)
                };
                if shift > c(1e8) {
                    return false;
                }
            }
            w.f.solve_in_place(&mut w.r[..m]);
            let step = self.step_norm(&w.r[..m]);
            if !step.is_finite() {
                return false;
            }
            if step > c::<T>(4.0 * DESCENT_STEP) {
                // Too long for a time step (the shifted tangent is nearly singular): take
                // a shorter one instead.
                shift = (shift * c(4.0)).max(c(1e-4));
                previous = None;
                continue;
            }
            *q = self.rotate(q, &w.r[..m], -T::one());
            previous = Some(step);
            if step <= self.options.tolerance {
                // Converged; confirm with the unshifted tangent that it is a minimum.
                *total += 1;
                self.assemble(q, st, w);
                let stable = w.k.factor_into(&mut w.f) && w.f.is_positive_definite();
                w.factored = stable;
                return stable;
            }
        }
        false
    }

    /// The predictor's configuration: `q + s·dq` to first order, with the rotations it
    /// implies carried out exactly instead of linearly. A plain linear step stretches the rod
    /// at second order in the rotation (`|r'|` grows like `1 + φ²/2`), and the large `EA`
    /// then sends Newton wandering; rotating node gradients and element chords keeps the
    /// prediction nearly inextensible.
    pub(crate) fn rotate(&self, q: &Config<T, N>, dq: &[Vector4<T>], s: T) -> Config<T, N> {
        let mut out = *q;
        let mut prev_rot = T::zero();
        let mut carried = Vector2::zeros();
        for k in 1..self.nodes {
            let v = q.q[k];
            let d = dq[k - 1] * s;
            let (xp, yp) = (v[2], v[3]);
            let r2 = xp * xp + yp * yp;
            // Rotation and relative stretch of the node gradient, to first order.
            let rot = (xp * d[3] - yp * d[2]) / r2;
            let stretch = T::one() + (xp * d[2] + yp * d[3]) / r2;
            let (sr, cr1, _) = rotation_terms(rot);
            let cr = T::one() + cr1;
            let g = Vector2::new(cr * xp - sr * yp, sr * xp + cr * yp) * stretch;
            // The element chord turns by the mean of its end rotations; add the part of that
            // rotation beyond its linearisation.
            let phi = (prev_rot + rot) * c(0.5);
            let chord = Vector2::new(v[0] - q.q[k - 1][0], v[1] - q.q[k - 1][1]);
            let (_, cp1, spx) = rotation_terms(phi);
            let perp = Vector2::new(-chord.y, chord.x);
            carried += chord * cp1 + perp * spx;
            out.q[k] = Vector4::new(v[0] + d[0] + carried.x, v[1] + d[1] + carried.y, g.x, g.y);
            prev_rot = rot;
        }
        out
    }

    /// Largest node rotation rate `|dθ/dλ|` of a tangent, rad per unit load step.
    pub(crate) fn rotation_rate(&self, q: &Config<T, N>, dq: &[Vector4<T>]) -> T {
        let mut rate = T::zero();
        for k in 1..self.nodes {
            let v = q.q[k];
            let d = dq[k - 1];
            let r2 = v[2] * v[2] + v[3] * v[3];
            rate = rate.max(((v[2] * d[3] - v[3] * d[2]) / r2).abs());
        }
        rate
    }

    pub(crate) fn travel(&self, a: &Config<T, N>, b: &Config<T, N>) -> T {
        let inv_len = T::one() / self.length;
        let mut norm = T::zero();
        for k in 1..self.nodes {
            let d = a.q[k] - b.q[k];
            norm = norm
                .max(d[0].abs() * inv_len)
                .max(d[1].abs() * inv_len)
                .max(d[2].abs())
                .max(d[3].abs());
        }
        norm
    }
}

impl<T: RealField + Copy> LoadState<T> {
    /// `self − other`, component by component.
    pub(crate) fn minus_state(&self, other: &Self) -> Self {
        let mut torques = self.torques;
        for (t, o) in torques.iter_mut().zip(other.torques.iter()) {
            *t -= *o;
        }
        LoadState {
            torques,
            force: self.force - other.force,
            gravity: self.gravity - other.gravity,
        }
    }
}
