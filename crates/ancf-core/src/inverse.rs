//! Inverse statics for feedforward control (paper §V-B; [the inverse problem](crate::model#the-inverse-problem)): a target tip
//! position (and, for three sections, tip angle) → section torques, configuration and signed
//! pressures.
//!
//! The unknowns are the section torques and all free coordinates; the equations are
//! equilibrium plus "tip = target". Newton's matrix is the block-tridiagonal tangent `K`
//! bordered by the torque columns `B = ∂R/∂M` and the target rows `C = ∂tip/∂q`:
//!
//! ```text
//! [ K  B ] [Δq]   [−R]
//! [ C  0 ] [ΔM] = [−g]      g = tip − target
//! ```
//!
//! solved through `K` (Schur complement): `X = K⁻¹B`, `ΔM = (C X)⁻¹ (g − C K⁻¹R)`,
//! `Δq = −K⁻¹R − X ΔM`, so a step costs `S + 1` block-tridiagonal solves, O(n).
//!
//! **Which solution.** The pressure-to-tip map folds, so a target usually has two (sometimes
//! three) solutions. Along a trajectory ([`Solver::inverse_from`]) the answer is the one
//! continuous with the previous point: the solver follows the straight path between the two
//! targets and reports [`InverseError::Fold`] if the branch ends on the way, instead of
//! jumping. For a single target ([`Solver::inverse`]) the seeds are the nearest entries of an
//! [`Atlas`] of forward solutions; of the distinct stable solutions found, the one with the
//! smallest largest pressure (relative to each section's limit) is returned;
//! [`Solver::inverse_all`] returns all of them. Every solution returned by these two is
//! *forward-consistent*: commanding its pressures from rest (a cold forward solve) gives the
//! same shape, so feedforward works.

use nalgebra::{Matrix3, RealField, Vector3, Vector4};

use crate::config::Config;
use crate::error::{ActuationError, InverseError, SolveError};
use crate::load::Load;
use crate::robot::MAX_SECTIONS;
use crate::scalar::c;
use crate::solver::{Fail, LoadState, NewtonStep, PathEnd, PathStep, Solution, Solver, Tip, Work};

/// Most sections the inverse handles (3: position + angle).
const MAX_INVERSE_SECTIONS: usize = 3;
/// Atlas entries tried as seeds for a single target ([`Solver::inverse`]): the size of a
/// buffer that holds every solution [`Solver::inverse_all`] can find.
pub const INVERSE_SEEDS: usize = 8;

/// What the tip should reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target<T> {
    /// A tip position, m (two sections).
    Position {
        /// x, m.
        x_m: T,
        /// y, m.
        y_m: T,
    },
    /// A tip position, m, and direction, rad (three sections).
    Pose {
        /// x, m.
        x_m: T,
        /// y, m.
        y_m: T,
        /// Tip direction `atan2(y', x')`, rad.
        angle_rad: T,
    },
}

impl<T: RealField + Copy> Target<T> {
    /// A position target, m.
    pub fn position(x_m: T, y_m: T) -> Self {
        Target::Position { x_m, y_m }
    }

    fn dims(&self) -> usize {
        match self {
            Target::Position { .. } => 2,
            Target::Pose { .. } => 3,
        }
    }

    fn values(&self) -> Vector3<T> {
        match *self {
            Target::Position { x_m, y_m } => Vector3::new(x_m, y_m, T::zero()),
            Target::Pose {
                x_m,
                y_m,
                angle_rad,
            } => Vector3::new(x_m, y_m, angle_rad),
        }
    }

    fn is_finite(&self) -> bool {
        self.values().iter().all(|v| v.is_finite())
    }
}

/// An inverse solution: the equilibrium (its load holds the torques) and the signed
/// pressures that produce them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseSolution<T, const N: usize> {
    /// The equilibrium reached.
    pub solution: Solution<T, N>,
    pressures_pa: [T; MAX_SECTIONS],
}

impl<T: RealField + Copy, const N: usize> InverseSolution<T, N> {
    /// A solution from its parts, as an earlier one gave them (a saved result restored):
    /// the equilibrium and its signed pressures, Pa, one per section.
    pub fn from_parts(solution: Solution<T, N>, pressures_pa: &[T]) -> Self {
        let mut p = [T::zero(); MAX_SECTIONS];
        for (d, s) in p.iter_mut().zip(pressures_pa) {
            *d = *s;
        }
        InverseSolution {
            solution,
            pressures_pa: p,
        }
    }

    /// Signed pressures per section, Pa ([signed pressures](crate::model#signed-pressures)).
    pub fn pressures_pa(&self) -> &[T] {
        &self.pressures_pa[..self.solution.load.torques_n_m().len()]
    }

    /// Section torques, N·m.
    pub fn torques_n_m(&self) -> &[T] {
        self.solution.load.torques_n_m()
    }
}

/// One forward solution of the atlas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtlasEntry<T> {
    /// Section torques, N·m.
    pub torques_n_m: [T; MAX_SECTIONS],
    /// The tip they give (cold forward solve).
    pub tip: Tip<T>,
}

/// A coarse table of forward solutions over the pressure box, for one payload and base angle:
/// the seeds of a cold inverse solve. Fixed size (`A` entries at most), no heap.
///
/// At the straight unactuated configuration the tip Jacobian is singular (hanging down, the
/// tip cannot move vertically to first order), so Newton from there fails for many targets;
/// the nearest atlas entries are good starts instead.
#[derive(Clone, Debug)]
pub struct Atlas<T, const A: usize> {
    entries: [AtlasEntry<T>; A],
    len: usize,
    load: Load<T>,
}

impl<T: RealField + Copy, const A: usize> Atlas<T, A> {
    /// Cold forward solves on a grid of `per_section` signed pressures per section, from −limit
    /// to +limit, under `load`'s payload and tip force (its torques are ignored). Grid points
    /// that do not converge are left out.
    pub fn build<const N: usize>(
        solver: &Solver<T, N>,
        load: &Load<T>,
        per_section: usize,
    ) -> Result<Self, InverseError> {
        let secs = solver.robot().sections();
        let s = secs.len();
        let mut total: usize = 1;
        for _ in 0..s {
            total = total.saturating_mul(per_section.max(2));
        }
        if total > A || s > MAX_INVERSE_SECTIONS {
            return Err(InverseError::Unsupported {
                sections: s,
                target_dims: s,
            });
        }
        let per = per_section.max(2);
        let empty = AtlasEntry {
            torques_n_m: [T::zero(); MAX_SECTIONS],
            tip: Tip {
                x_m: T::zero(),
                y_m: T::zero(),
                angle_rad: T::zero(),
            },
        };
        let mut atlas = Atlas {
            entries: [empty; A],
            len: 0,
            load: with_torques(load, &[T::zero(); MAX_SECTIONS][..s])?,
        };
        for idx in 0..total {
            let mut rest = idx;
            let mut torques = [T::zero(); MAX_SECTIONS];
            for (i, sec) in secs.iter().enumerate() {
                let level = rest % per;
                rest /= per;
                let frac = c::<T>(level as f64) / c((per - 1) as f64);
                let p = sec.max_pressure_pa * (frac * c(2.0) - T::one());
                torques[i] = match sec.torque_from_signed_pressure_pa(i, p) {
                    Ok(m) => m,
                    Err(_) => T::zero(),
                };
            }
            let l = with_torques(load, &torques[..s])?;
            if let Ok(sol) = solver.solve(&l) {
                if sol.stable && sol.snap_throughs == 0 {
                    atlas.entries[atlas.len] = AtlasEntry {
                        torques_n_m: torques,
                        tip: sol.tip(),
                    };
                    atlas.len += 1;
                }
            }
        }
        Ok(atlas)
    }

    /// The entries, in grid order.
    pub fn entries(&self) -> &[AtlasEntry<T>] {
        &self.entries[..self.len]
    }

    /// The payload and tip force the atlas was built for.
    pub fn load(&self) -> &Load<T> {
        &self.load
    }

    /// Indices of the `out.len()` entries whose tips are nearest `target` (the angle, for a
    /// pose, weighted by `length_m`), nearest first; returns how many were written.
    pub fn nearest(&self, target: &Target<T>, length_m: T, out: &mut [usize]) -> usize {
        let t = target.values();
        let dims = target.dims();
        let dist = |e: &AtlasEntry<T>| {
            let dx = e.tip.x_m - t[0];
            let dy = e.tip.y_m - t[1];
            let mut d = dx * dx + dy * dy;
            if dims == 3 {
                let da = wrap(e.tip.angle_rad - t[2]) * length_m;
                d += da * da;
            }
            d
        };
        let k = out.len().min(self.len);
        // Partial selection sort: k is small.
        let mut taken = 0;
        while taken < k {
            let mut best: Option<(usize, T)> = None;
            for (i, e) in self.entries().iter().enumerate() {
                if out[..taken].contains(&i) {
                    continue;
                }
                let d = dist(e);
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((i, d));
                }
            }
            match best {
                Some((i, _)) => out[taken] = i,
                None => break,
            }
            taken += 1;
        }
        taken
    }
}

/// The tip Jacobian and the full actuation Jacobian `J_M = −K⁻¹ ∂R/∂M` (paper eq. 33):
/// how the configuration and the tip move per unit section torque at an equilibrium.
#[derive(Clone, Debug)]
pub struct ActuationJacobian<T, const N: usize> {
    /// `∂q_k/∂M_i` for free node `k = j + 1` in `columns[i][j]`.
    pub columns: [[Vector4<T>; N]; MAX_SECTIONS],
    /// Rows x, y (m per N·m) and tip angle (rad per N·m), one column per section.
    pub tip: [[T; MAX_SECTIONS]; 3],
    /// Sections (columns in use).
    pub sections: usize,
    /// Free nodes (rows of each column in use).
    pub free_nodes: usize,
}

fn wrap<T: RealField + Copy>(a: T) -> T {
    let mut a = a;
    while a > T::pi() {
        a -= T::two_pi();
    }
    while a < -T::pi() {
        a += T::two_pi();
    }
    a
}

fn with_torques<T: RealField + Copy>(
    load: &Load<T>,
    torques: &[T],
) -> Result<Load<T>, InverseError> {
    let mut l = Load::from_torques(torques)?;
    l.payload_kg = load.payload_kg;
    l.tip_force_n = load.tip_force_n;
    Ok(l)
}

/// The bordered system's pieces at one configuration: `X = K⁻¹B` and the Schur matrix `C X`.
struct Bordered<T, const N: usize> {
    x: [[Vector4<T>; N]; MAX_INVERSE_SECTIONS],
    schur: Matrix3<T>,
}

/// The inverse Newton system at a fixed target and loads: equilibrium and "tip = target",
/// the section torques being unknowns too, updated by each step with the configuration.
struct TipOnTarget<'a, T> {
    torques: &'a mut [T; MAX_SECTIONS],
    /// The loads besides the torques.
    base: &'a LoadState<T>,
    target: Vector3<T>,
    dims: usize,
    /// Scale of the torque updates in the convergence test, N·m.
    torque_scale: T,
}

impl<T: RealField + Copy, const N: usize> NewtonStep<T, N> for TipOnTarget<'_, T> {
    fn step(
        &mut self,
        solver: &Solver<T, N>,
        q: &mut Config<T, N>,
        w: &mut Work<T, N>,
    ) -> Result<T, Fail> {
        let m = solver.node_count() - 1;
        solver.assemble(q, &solver.retorque(self.base, *self.torques), w);
        let b = solver
            .bordered(q, w, self.dims, self.torques)
            .ok_or(Fail::Singular)?;
        let g = solver.tip_values(q, self.target[2]) - self.target;
        let r = w.residual_mut();
        for r in r.iter_mut().take(m) {
            *r = -*r;
        }
        let mut rr = *r;
        let dm = solver
            .bordered_solve(q, w, &b, &mut rr, -g, self.dims)
            .ok_or(Fail::Singular)?;
        let mut step = solver.step_norm(&rr[..m]);
        for i in 0..self.dims {
            self.torques[i] += dm[i];
            step = step.max(dm[i].abs() / self.torque_scale);
        }
        *q = solver.rotate(q, &rr[..m], T::one());
        Ok(step)
    }
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// `C v`: the target rows applied to a vector over the free nodes.
    fn target_rows(&self, q: &Config<T, N>, v: &[Vector4<T>], dims: usize) -> Vector3<T> {
        let j = self.node_count() - 2;
        let t = q.q[self.node_count() - 1];
        let r2 = t[2] * t[2] + t[3] * t[3];
        let angle = if dims == 3 {
            (t[2] * v[j][3] - t[3] * v[j][2]) / r2
        } else {
            T::zero()
        };
        let d = self.tip_plate_m();
        if d == T::zero() {
            return Vector3::new(v[j][0], v[j][1], angle);
        }
        // The tip is r + d·t: its change adds d·(∂t/∂r')·δr'.
        let (_, a, _) = crate::solver::tangent_terms(
            nalgebra::Vector2::new(t[2], t[3]),
            nalgebra::Vector2::zeros(),
        );
        let dp = a * nalgebra::Vector2::new(v[j][2], v[j][3]) * d;
        Vector3::new(v[j][0] + dp.x, v[j][1] + dp.y, angle)
    }

    /// Tip values (x, y, angle continuous with `reference`).
    fn tip_values(&self, q: &Config<T, N>, reference: T) -> Vector3<T> {
        let p = q.tip_position_m();
        let a = reference + wrap(q.tip_angle_rad() - reference);
        Vector3::new(p.x, p.y, a)
    }

    /// Factors `K` (already assembled in `w`) and builds `X = K⁻¹B` and `C X`.
    /// (The problem is square: `dims` target rows, `dims` sections.)
    fn bordered(
        &self,
        q: &Config<T, N>,
        w: &mut Work<T, N>,
        dims: usize,
        torques: &[T; MAX_SECTIONS],
    ) -> Option<Bordered<T, N>> {
        let m = self.node_count() - 1;
        if !w.factor() {
            return None;
        }
        let mut b = Bordered {
            x: [[Vector4::zeros(); N]; MAX_INVERSE_SECTIONS],
            schur: Matrix3::identity(),
        };
        for i in 0..dims {
            let at = self.retorque(&LoadState::unit_torque(0), *torques);
            let column = self.torque_column(i, torques);
            self.load_derivative(q, &at, &column, 1, &mut b.x[i]);
            w.solve(&mut b.x[i][..m]);
            let col = self.target_rows(q, &b.x[i], dims);
            for r in 0..dims {
                b.schur[(r, i)] = col[r];
            }
        }
        Some(b)
    }

    /// Solves the bordered system for right-hand sides `(rr, rg)`:
    /// `K Δq + B ΔM = rr`, `C Δq = rg`; `rr` is replaced by `Δq`, `ΔM` returned.
    fn bordered_solve(
        &self,
        q: &Config<T, N>,
        w: &Work<T, N>,
        b: &Bordered<T, N>,
        rr: &mut [Vector4<T>],
        rg: Vector3<T>,
        dims: usize,
    ) -> Option<Vector3<T>> {
        let m = self.node_count() - 1;
        w.solve(&mut rr[..m]);
        let cy = self.target_rows(q, rr, dims);
        let mut rhs = cy - rg;
        if dims == 2 {
            rhs[2] = T::zero();
        }
        let dm = b.schur.lu().solve(&rhs)?;
        if !dm.iter().all(|v| v.is_finite()) {
            return None;
        }
        for j in 0..m {
            for i in 0..dims {
                rr[j] -= b.x[i][j] * dm[i];
            }
        }
        Some(dm)
    }

    fn check_inverse(&self, target: &Target<T>) -> Result<usize, InverseError> {
        let s = self.robot().sections().len();
        let dims = target.dims();
        if !target.is_finite() {
            return Err(InverseError::InvalidTarget);
        }
        if s != dims || s > MAX_INVERSE_SECTIONS {
            return Err(InverseError::Unsupported {
                sections: s,
                target_dims: dims,
            });
        }
        Ok(s)
    }

    /// Newton on the bordered system at fixed target and loads; `torques` are unknowns.
    #[allow(clippy::too_many_arguments)]
    fn inverse_newton(
        &self,
        q: &mut Config<T, N>,
        torques: &mut [T; MAX_SECTIONS],
        base: &LoadState<T>,
        target: Vector3<T>,
        dims: usize,
        w: &mut Work<T, N>,
        total: &mut usize,
        tol: T,
        anchor: Option<(&Config<T, N>, T)>,
    ) -> Result<bool, Fail> {
        let mut system = TipOnTarget {
            torques,
            base,
            target,
            dims,
            torque_scale: self.torque_scale(),
        };
        let max_iter = self
            .options
            .corrector_iterations
            .max(self.options.max_iterations);
        self.newton(&mut system, q, w, total, max_iter, tol, anchor)
    }

    /// Torque scale for convergence tests: the stiffest section's `EI / L`, N·m.
    fn torque_scale(&self) -> T {
        self.robot()
            .sections()
            .iter()
            .fold(T::zero(), |acc, s| acc.max(s.ei_n_m2 / s.length_m))
    }

    /// Inverse solve continuous with `start`: follows the straight path from the start's tip
    /// to `target` (and from its payload to `load`'s), keeping equilibrium and stability, so
    /// consecutive trajectory points stay on one branch. `load`'s torques are ignored.
    ///
    /// Errs with [`InverseError::Fold`] when the branch ends before the target and with
    /// [`InverseError::Unreachable`] when the solution needs more than a section's limit.
    pub fn inverse_from(
        &self,
        start: &Solution<T, N>,
        target: &Target<T>,
        load: &Load<T>,
    ) -> Result<InverseSolution<T, N>, InverseError> {
        let s = self.check_inverse(target)?;
        if start.config.len != self.node_count() {
            return Err(SolveError::StartMismatch {
                given: start.config.len,
                nodes: self.node_count(),
            }
            .into());
        }
        let load = with_torques(load, start.load.torques_n_m())?;
        load.validate(s)?;
        let dims = target.dims();
        let opts = self.options;
        let m = self.node_count() - 1;
        let mut q = start.config;
        let mut torques = [T::zero(); MAX_SECTIONS];
        torques[..s].copy_from_slice(start.load.torques_n_m());
        let from_load = self.state(&start.load);
        let to_load = self.state(&load);
        let t0 = self.tip_values(&q, target.values()[2]);
        let mut t1 = target.values();
        if dims == 2 {
            t1[2] = T::zero();
        }
        let t0 = if dims == 2 {
            Vector3::new(t0[0], t0[1], T::zero())
        } else {
            t0
        };
        let mut w = self.work();
        let mut total = 0;
        let mut path = PathStep::new();
        let mut stable = true;
        let delta_load = to_load.minus_state(&from_load);
        while !path.done() {
            let lambda = path.lambda;
            if total >= opts.max_total_iterations {
                return Err(SolveError::NotConverged {
                    iterations: total,
                    residual: f64::NAN,
                }
                .into());
            }
            // Predictor: d(q, M)/dλ from the bordered tangent with the load change on the
            // equilibrium rows and the target change on the target rows.
            let st = self.retorque(&from_load.lerp(&to_load, lambda), torques);
            total += 1;
            self.assemble(&q, &st, &mut w);
            let b = self
                .bordered(&q, &mut w, dims, &torques)
                .ok_or(SolveError::Singular)?;
            let mut rr = [Vector4::zeros(); N];
            self.load_derivative(&q, &st, &delta_load, 1, &mut rr);
            for r in rr.iter_mut().take(m) {
                *r = -*r;
            }
            let dt = t1 - t0;
            let dm = self
                .bordered_solve(&q, &w, &b, &mut rr, dt, dims)
                .ok_or(SolveError::Singular)?;
            let target_l = path.propose(self.rotation_rate(&q, &rr[..m]), &opts);
            let step = target_l - lambda;
            let mut trial = self.rotate(&q, &rr[..m], step);
            let mut trial_m = torques;
            for i in 0..s {
                trial_m[i] += dm[i] * step;
            }
            let predicted = trial;
            let tol = PathStep::tolerance(target_l, &opts);
            let goal = t0 + dt * target_l;
            let before = total;
            let base = from_load
                .lerp(&to_load, target_l)
                .with_torques([T::zero(); MAX_SECTIONS]);
            let accepted = match self.inverse_newton(
                &mut trial,
                &mut trial_m,
                &base,
                goal,
                dims,
                &mut w,
                &mut total,
                tol,
                Some((&predicted, opts.max_corrector_travel)),
            ) {
                Ok(st) => {
                    stable = st;
                    st
                }
                Err(_) => false,
            };
            if accepted {
                q = trial;
                torques = trial_m;
                path.accept(target_l, total - before);
            } else if !path.reject(&opts) {
                return Err(InverseError::Fold {
                    target_fraction: nalgebra::try_convert(lambda).unwrap_or(f64::NAN),
                });
            }
        }
        let load = with_torques(&load, &torques[..s])?;
        let st = self.state(&load);
        let sol = self.finish(q, &load, &st, &mut w, total, PathEnd { stable, snaps: 0 });
        self.with_pressures(sol)
    }

    fn with_pressures(&self, sol: Solution<T, N>) -> Result<InverseSolution<T, N>, InverseError> {
        let mut p = [T::zero(); MAX_SECTIONS];
        for (i, sec) in self.robot().sections().iter().enumerate() {
            let m = sol.load.torques_n_m()[i];
            p[i] = match sec.signed_pressure_from_torque_pa(i, m) {
                Ok(p) => p,
                Err(ActuationError::AboveLimit {
                    section,
                    pressure_pa,
                    limit_pa,
                }) => {
                    return Err(InverseError::Unreachable {
                        section,
                        pressure_pa,
                        limit_pa,
                    })
                }
                Err(_) => return Err(InverseError::NoSolution),
            };
        }
        Ok(InverseSolution {
            solution: sol,
            pressures_pa: p,
        })
    }

    /// All distinct stable, forward-consistent solutions found from the [`INVERSE_SEEDS`] atlas
    /// entries nearest `target`, written into `out` (smallest largest relative pressure
    /// first); returns how many. Solutions beyond a pressure limit are left out; if every
    /// solution found was, the error says by how much.
    pub fn inverse_all<const A: usize>(
        &self,
        atlas: &Atlas<T, A>,
        target: &Target<T>,
        out: &mut [InverseSolution<T, N>],
    ) -> Result<usize, InverseError> {
        let s = self.check_inverse(target)?;
        let mut seeds = [0usize; INVERSE_SEEDS];
        let k = atlas.nearest(target, self.length_m(), &mut seeds);
        let mut found = 0;
        let mut over_limit: Option<InverseError> = None;
        // Agreement tolerances: far below any physical effect in f64, and above the
        // rounding floor of f32 (whose solves differ by micrometres).
        let rel = (self.options.tolerance * c(5.0)).max(c(1e-7));
        let tol_pos = self.length_m() * rel;
        let tol_torque = self.torque_scale() * rel * c(10.0);
        for &i in &seeds[..k] {
            let e = &atlas.entries()[i];
            let l = with_torques(atlas.load(), &e.torques_n_m[..s])?;
            let Ok(start) = self.solve(&l) else { continue };
            let sol = match self.inverse_from(&start, target, atlas.load()) {
                Ok(sol) => sol,
                Err(err @ InverseError::Unreachable { .. }) => {
                    over_limit.get_or_insert(err);
                    continue;
                }
                Err(_) => continue,
            };
            if !sol.solution.stable {
                continue;
            }
            // Forward consistency: from rest, these pressures must give this shape.
            let Ok(fwd) = self.solve(&sol.solution.load) else {
                continue;
            };
            if fwd.snap_throughs > 0
                || (fwd.config.tip_position_m() - sol.solution.config.tip_position_m()).norm()
                    > tol_pos
            {
                continue;
            }
            let duplicate = out[..found].iter().any(|o| {
                o.torques_n_m()
                    .iter()
                    .zip(sol.torques_n_m())
                    .all(|(a, b)| (*a - *b).abs() <= tol_torque)
            });
            if duplicate {
                continue;
            }
            if found < out.len() {
                out[found] = sol;
                found += 1;
            }
        }
        if found == 0 {
            return Err(over_limit.unwrap_or(InverseError::NoSolution));
        }
        // Order by the largest pressure relative to its section's limit.
        let key = |o: &InverseSolution<T, N>| {
            o.pressures_pa()
                .iter()
                .zip(self.robot().sections())
                .fold(T::zero(), |acc, (p, sec)| {
                    acc.max(p.abs() / sec.max_pressure_pa)
                })
        };
        for a in 1..found {
            let mut b = a;
            while b > 0 && key(&out[b]) < key(&out[b - 1]) {
                out.swap(b, b - 1);
                b -= 1;
            }
        }
        Ok(found)
    }

    /// Inverse solve for a single target: of the solutions [`Solver::inverse_all`] finds,
    /// the one with the smallest largest pressure relative to the section limits.
    pub fn inverse<const A: usize>(
        &self,
        atlas: &Atlas<T, A>,
        target: &Target<T>,
    ) -> Result<InverseSolution<T, N>, InverseError> {
        let mut out: [InverseSolution<T, N>; INVERSE_SEEDS] =
            core::array::from_fn(|_| self.placeholder());
        // `inverse_all` errs rather than return no solution, so out[0] is a real one.
        self.inverse_all(atlas, target, &mut out)?;
        Ok(out[0])
    }

    fn placeholder(&self) -> InverseSolution<T, N> {
        let q = self.straight();
        InverseSolution {
            solution: Solution {
                config: q,
                load: Load::from_torques(&[]).unwrap_or_else(|_| unreachable!("empty torques fit")),
                iterations: 0,
                residual: T::zero(),
                stable: false,
                snap_throughs: 0,
            },
            pressures_pa: [T::zero(); MAX_SECTIONS],
        }
    }

    /// The actuation Jacobian at an equilibrium (paper eq. 33): `J_M = −K⁻¹ ∂R/∂M`, with its
    /// tip rows (x, y, angle). Fails when the tangent is singular.
    pub fn actuation_jacobian(
        &self,
        sol: &Solution<T, N>,
    ) -> Result<ActuationJacobian<T, N>, SolveError> {
        let m = self.node_count() - 1;
        let s = self.robot().sections().len();
        let mut w = self.work();
        let st = self.state(&sol.load);
        self.assemble(&sol.config, &st, &mut w);
        if !w.factor() {
            return Err(SolveError::Singular);
        }
        let mut torques = [T::zero(); MAX_SECTIONS];
        torques[..s].copy_from_slice(sol.load.torques_n_m());
        let mut jac = ActuationJacobian {
            columns: [[Vector4::zeros(); N]; MAX_SECTIONS],
            tip: [[T::zero(); MAX_SECTIONS]; 3],
            sections: s,
            free_nodes: m,
        };
        for i in 0..s {
            let col = &mut jac.columns[i];
            let column = self.torque_column(i, &torques);
            self.load_derivative(&sol.config, &st, &column, 1, col);
            w.solve(&mut col[..m]);
            for v in col.iter_mut().take(m) {
                *v = -*v;
            }
            let t = self.target_rows(&sol.config, col, 3);
            for r in 0..3 {
                jac.tip[r][i] = t[r];
            }
        }
        Ok(jac)
    }
}
