//! The spatial equilibrium: Newton's method on the Legendre-strain generalised forces.
//!
//! # Discrete model
//!
//! Each section's body strain `u = (κ₁, κ₂, τ)` is `u_c(s) = Σₖ q_{ck} Pₖ(2s/l − 1)`,
//! `k < SPATIAL_MODES`. The elastic energy `½ ∫ (u − û)ᵀ K (u − û) ds` is integrated exactly
//! (Legendre orthogonality: `∫ Pⱼ Pₖ ds = l δⱼₖ / (2k + 1)`), so a chamber moment `M` loads
//! only the `P₀` coefficients with the constant force `M l`. The kinematics is a chain of
//! [`SPATIAL_LINKS`] links per section, each integrated by Yoshida's triple jump (sub-steps of
//! `γ₁h, γ₂h, γ₁h`, `γ₁ = 1/(2 − 2^{1/3})`, `γ₂ = 1 − 2γ₁ < 0`, `h = l / SPATIAL_LINKS`) of
//! a symmetric second-order step: a sub-step of length `ℓ` turns by the rotation `exp([ψ]ₓ)`
//! of `ψ = (ℓ/2) u(s_m)` (`s_m` its middle) at its start, runs straight for `ℓ`, and turns by
//! the same `ψ` at its end. Together a fourth-order Lie-group integrator of `R' = R [u]ₓ`,
//! `r' = R e₃`. Each sub-step's weight (`ρ g ℓ`, negative on the backward one: the
//! quadrature of the same composition, also fourth order) acts at its middle; plates are
//! rigid transforms with their weight at their middle; payload and tip force act at the tip.
//!
//! The residual is the exact gradient of that discrete energy: every joint rotation does the
//! virtual work `(R J(ψ) δψ) · m` with `m` the moment of the distal loads about the joint and
//! `J(ψ) = I + b [ψ]ₓ + c [ψ]ₓ²` the exponential's left Jacobian (`super::magnus`). The
//! tangent is its exact derivative (so the symmetric energy Hessian): a forward recursion of
//! the joints' rotation and position Jacobians, with the distal loads' moment and its
//! derivative taken as totals minus prefix sums (two forward passes, no stored history).
//! `exp` rather than the Cayley map (used before): its rotation is exact for a constant strain,
//! which made the chain 6× more accurate on the paper robot at 8 links, so 6 links now beat
//! the old 8 at 16 % fewer instructions; the tangent needs only `J` and its first derivative
//! (`ψ` is linear in the coefficients).

use nalgebra::{Matrix3, RealField, Vector3};

use super::magnus::{coefficients, exp_so3};
use super::robot::{
    SpatialError, SpatialRobot, SpatialSection, MAX_SPATIAL_DOF, MAX_SPATIAL_SECTIONS,
    SPATIAL_DOF_PER_SECTION, SPATIAL_MODES,
};
use crate::scalar::c;

/// Links per section of the kinematic chain (the integrator's steps, three sub-steps each).
/// With `exp` joints, the worst tip error over the peer cases is 4.3·10⁻⁴ L at 6 links (the
/// Cayley joints at 8: 1.4·10⁻³ L); on the paper robot 7.8·10⁻⁵ L (Cayley at 8:
/// 1.3·10⁻⁴ L), on weightless arcs 7.3·10⁻⁷ m (8.0·10⁻⁶ m). 4 links miss 10⁻³ L.
pub const SPATIAL_LINKS: usize = 6;
/// Most backbone samples of a [`SpatialSolution`]: the clamp, the base plate's end, every
/// link end and every plate end.
pub const MAX_SPATIAL_NODES: usize = 2 + MAX_SPATIAL_SECTIONS * (SPATIAL_LINKS + 1);

const D: usize = MAX_SPATIAL_DOF;
/// Newton iterations a load step may take before it is halved: a step that needs more has
/// probably left the branch.
const PATH_ITERATIONS: usize = 12;
/// A chord step (kept factorisation with Broyden's update) must shrink the residual by this
/// factor, or the tangent is refreshed: slower contraction costs more residuals than a new
/// tangent (one tangent ≈ 5 residuals). 0.2 took fewer instructions per cold solve than 0.1
/// or 0.5 on the bench's arms.
const CHORD_CONTRACTION: f64 = 0.2;
/// Relative step tolerance of the intermediate load steps of a cold solve (the final one uses
/// `√ε · 10⁻²`).
const LOOSE_TOLERANCE: f64 = 1e2;
/// Most Broyden steps kept on one factorisation before it is used plain again.
const BROYDEN_STEPS: usize = 8;
type Jac<T> = [[T; D]; 3];
/// A residual pass's point, load factor and load totals `(ΣF, Σ r × F)`.
type Totals<T> = ([T; D], T, Vector3<T>, Vector3<T>);
type Mat<T> = [[T; D]; D];

/// A point of the backbone with its material frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialPose<T: RealField + Copy> {
    /// Position, m (global frame).
    pub position_m: Vector3<T>,
    /// Material frame `(d₁, d₂, d₃)` as columns, `d₃` the tangent.
    pub rotation: Matrix3<T>,
}

/// An equilibrium of a [`SpatialSolver`].
#[derive(Clone, Copy, Debug)]
pub struct SpatialSolution<T: RealField + Copy> {
    coefficients: [T; D],
    dof: usize,
    nodes: [SpatialPose<T>; MAX_SPATIAL_NODES],
    node_count: usize,
    /// The tip (far end of the last plate).
    pub tip: SpatialPose<T>,
    /// Whether the tangent (the energy Hessian) is positive definite: Cholesky succeeds.
    pub stable: bool,
    /// Negative pivots of its `LDLᵀ` factorisation, the count of unstable modes (Sylvester).
    pub negative_pivots: usize,
    /// Newton iterations of the solve, all load steps together.
    pub iterations: usize,
    /// Whether `stable` comes from the tangent at this equilibrium (always, unless
    /// [`SpatialSolver::set_check_stability`] turned it off).
    pub stability_at_solution: bool,
    /// Largest generalised force left, N·m.
    pub residual_n_m: T,
}

impl<T: RealField + Copy> SpatialSolution<T> {
    /// The strain coefficients `q`, section by section, `κ₁, κ₂, τ` each `P₀…P₃`, 1/m.
    pub fn coefficients(&self) -> &[T] {
        &self.coefficients[..self.dof]
    }

    /// The backbone from the clamp to the tip: the clamp, the base plate's end, each link end
    /// and each plate end.
    pub fn backbone(&self) -> &[SpatialPose<T>] {
        &self.nodes[..self.node_count]
    }
}

/// Scratch of one evaluation: totals, prefix sums and Jacobians.
#[derive(Clone, Debug)]
struct Work<T> {
    /// The factors of `h_last` (see [`factor`]) and the LU's row swaps, kept for chord steps
    /// and warm starts.
    lu: Mat<T>,
    piv: [usize; D],
    /// The last tangent factorised (its inertia is the stability).
    h_last: Mat<T>,
    lu_valid: bool,
    /// Whether `lu` holds `LDLᵀ` factors (positive definite tangent) rather than LU.
    ldl: bool,
    /// Negative pivots of `h_last` (`None`: a zero pivot).
    negative: Option<usize>,
    /// The point, load factor and load totals `(ΣF, Σ r × F)` of the last residual pass.
    totals: Option<Totals<T>>,
    /// Whether `lu` and `h_last` are the tangent at the last equilibrium (the tangent does
    /// not depend on the pressures: they load the `P₀` modes by a constant).
    h_at_last: bool,
    /// The residual at the last equilibrium and the moments it had (`at_last`): a warm
    /// solve's first residual is it plus the change of the chamber forces, no chain pass.
    g_last: [T; D],
    m_last: [Vector3<T>; MAX_SPATIAL_SECTIONS],
    at_last: bool,
    g: [T; D],
    h: Mat<T>,
    csum: [[T; 3]; D],
    a_b: Jac<T>,
    jt: Jac<T>,
    jr: Jac<T>,
}

fn hat<T: RealField + Copy>(v: &Vector3<T>) -> Matrix3<T> {
    v.cross_matrix()
}

/// Sub-steps per link: Yoshida's triple jump of the symmetric second-order step.
const SUBSTEPS: usize = 3;

/// Sub-step `j` of the chain: its length as a fraction of the section (negative for the
/// middle, backward sub-step) and the Legendre `P₀…P₃` at its middle.
fn substep<T: RealField + Copy>(j: usize) -> (T, [T; SPATIAL_MODES]) {
    // 1 / (2 − 2^{1/3}).
    let g1 = 1.0 / (2.0 - 1.259_921_049_894_873_2);
    let g2 = 1.0 - 2.0 * g1;
    let (link, sub) = (j / SUBSTEPS, j % SUBSTEPS);
    let (len, mid) = [(g1, 0.5 * g1), (g2, g1 + 0.5 * g2), (g1, 1.0 - 0.5 * g1)][sub];
    let n = SPATIAL_LINKS as f64;
    (c(len / n), legendre(2.0 * (link as f64 + mid) / n - 1.0))
}

/// Legendre `P₀…P₃` at `x ∈ [−1, 1]`.
fn legendre<T: RealField + Copy>(x: f64) -> [T; SPATIAL_MODES] {
    let x = c::<T>(x);
    let half = c::<T>(0.5);
    [
        T::one(),
        x,
        (c::<T>(3.0) * x * x - T::one()) * half,
        (c::<T>(5.0) * x * x * x - c::<T>(3.0) * x) * half,
    ]
}

/// The column of coefficient `k` of component `comp` of section `sec`.
fn col(sec: usize, comp: usize, k: usize) -> usize {
    sec * SPATIAL_DOF_PER_SECTION + comp * SPATIAL_MODES + k
}

/// Equilibria of one [`SpatialRobot`], warm-started from the previous solve.
///
/// Newton's method reuses a factorised tangent, improved by Broyden's update, while it
/// contracts (a chord step is kept only when it shrinks the residual 5×, otherwise the
/// tangent is refreshed), and a warm solve starts from the previous equilibrium with the
/// tangent factorised there.
#[derive(Clone, Debug)]
pub struct SpatialSolver<T: RealField + Copy> {
    model: Model<T>,
    work: Work<T>,
    last: Option<[T; D]>,
    check_stability: bool,
}

/// The discrete model: the robot and its tables.
#[derive(Clone, Debug)]
struct Model<T: RealField + Copy> {
    robot: SpatialRobot<T>,
    sub: [(T, [T; SPATIAL_MODES]); SUBSTEPS * SPATIAL_LINKS],
}

/// What one chain pass does besides the kinematics.
#[derive(Clone, Copy, PartialEq)]
enum Pass {
    /// Load totals only.
    Totals,
    /// Residual and tangent.
    Tangent,
}

impl<T: RealField + Copy> SpatialSolver<T> {
    /// A solver for this robot.
    pub fn new(robot: SpatialRobot<T>) -> Self {
        SpatialSolver {
            model: Model {
                robot,
                sub: core::array::from_fn(substep),
            },
            work: Model::work(),
            last: None,
            check_stability: true,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &SpatialRobot<T> {
        &self.model.robot
    }

    /// Forgets the previous solution, so the next solve is cold.
    pub fn reset(&mut self) {
        self.last = None;
        self.work.lu_valid = false;
        self.work.h_at_last = false;
        self.work.at_last = false;
    }

    /// Whether each solve evaluates the tangent at its equilibrium for the stability report
    /// (default `true`). With `false`, [`SpatialSolution::stable`] is the inertia of the last
    /// tangent the solve factorised (after a warm chord solve, possibly the previous
    /// equilibrium's; [`SpatialSolution::stability_at_solution`] says which), which saves
    /// one tangent evaluation per solve.
    pub fn set_check_stability(&mut self, on: bool) {
        self.check_stability = on;
    }

    /// The generalised forces `∂Π/∂q` at strain coefficients `q` (N·m) and, into
    /// `tangent`, their derivative `∂²Π/∂q²` — for checking them (finite differences,
    /// symmetry). `q` and `gradient` have [`SpatialRobot::dof`] entries, `tangent` that many
    /// rows.
    pub fn residual(
        &self,
        pressures_kpa: &[T],
        q: &[T],
        gradient: &mut [T],
        tangent: Option<&mut [[T; MAX_SPATIAL_DOF]]>,
    ) -> Result<(), SpatialError> {
        self.model.residual(pressures_kpa, q, gradient, tangent)
    }

    /// The total potential energy of the discrete model at `q`, J (up to a constant): the
    /// elastic energy less the work of the chambers and of the dead loads.
    pub fn energy(&self, pressures_kpa: &[T], q: &[T]) -> Result<T, SpatialError> {
        self.model.energy(pressures_kpa, q)
    }

    /// The equilibrium at these pressures (kPa, one per chamber, finite, ≥ 0), warm-started
    /// from the previous solve's strain if there is one, otherwise (or if that fails) by the
    /// cold load path: gravity, payload and tip force ramped from 0 — where `q = K⁻¹ M` is
    /// exact — with step halving. A refused input changes nothing.
    pub fn solve(&mut self, pressures_kpa: &[T]) -> Result<SpatialSolution<T>, SpatialError> {
        let m = self.model.robot.moments(pressures_kpa)?;
        let w = &mut self.work;
        let model = &self.model;
        let mut iterations = 0;
        let mut q = [T::zero(); D];
        let mut done = false;
        let mut same = false;
        if let Some(last) = self.last {
            q = last;
            let start = if w.at_last {
                let mut g = w.g_last;
                for (i, s) in model.robot.sections().iter().enumerate() {
                    for comp in 0..3 {
                        g[col(i, comp, 0)] += (w.m_last[i][comp] - m[i][comp]) * s.length_m;
                    }
                }
                Some(g)
            } else {
                None
            };
            if let Some(it) = model.newton(&mut q, &m, T::one(), 12, false, start.as_ref(), w) {
                iterations += it;
                done = true;
                same = it == 0;
            }
        }
        if !done {
            // The load path: from the exact weightless shape, gravity, payload and tip force
            // grow in steps that are kept only when Newton converges quickly (so the path
            // cannot jump to another branch), halved otherwise.
            w.lu_valid = false;
            w.h_at_last = false;
            q = model.unloaded(&m);
            let mut lam = T::zero();
            let mut dl = c::<T>(0.25);
            let mut guard = 0;
            while lam < T::one() {
                guard += 1;
                if guard > 200 || dl < c(1e-4) {
                    w.lu_valid = false;
                    return Err(SpatialError::NotConverged);
                }
                let next = (lam + dl).min(T::one());
                let mut trial = q;
                match model.newton(
                    &mut trial,
                    &m,
                    next,
                    PATH_ITERATIONS,
                    next < T::one(),
                    None,
                    w,
                ) {
                    Some(it) => {
                        iterations += it;
                        q = trial;
                        lam = next;
                        dl *= c(1.5);
                    }
                    None => {
                        w.lu_valid = false;
                        dl *= c(0.5);
                    }
                }
            }
        }
        self.last = Some(q);
        Ok(model.finish(q, &m, iterations, self.check_stability, same, w))
    }

    /// Solves cold, whatever was solved before.
    pub fn solve_cold(&mut self, pressures_kpa: &[T]) -> Result<SpatialSolution<T>, SpatialError> {
        // Validate first, so that a refusal changes nothing.
        self.model.robot.moments(pressures_kpa)?;
        self.reset();
        self.solve(pressures_kpa)
    }
}

impl<T: RealField + Copy> Model<T> {
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The exact weightless answer `q = K⁻¹ M` on the `P₀` modes.
    fn unloaded(&self, m: &[Vector3<T>; MAX_SPATIAL_SECTIONS]) -> [T; D] {
        let mut q = [T::zero(); D];
        for (i, s) in self.robot.sections().iter().enumerate() {
            let k = [s.ei_n_m2, s.ei_n_m2, s.gj_n_m2];
            for comp in 0..3 {
                q[col(i, comp, 0)] = m[i][comp] / k[comp];
            }
        }
        q
    }

    /// One pass along the chain at strain `q` with the loads scaled by `lam`. `totals` are
    /// `(ΣF, Σ r × F)` of all loads (from a [`Pass::Totals`] pass); `record` receives the
    /// backbone.
    #[allow(clippy::too_many_arguments)]
    // Not inlined, so that callgrind counts each pass apart (one call per evaluation).
    #[inline(never)]
    fn pass(
        &self,
        q: &[T; D],
        lam: T,
        pass: Pass,
        totals: (Vector3<T>, Vector3<T>),
        w: &mut Work<T>,
        mut record: Option<&mut SpatialSolution<T>>,
    ) -> (Vector3<T>, Vector3<T>) {
        let robot = &self.robot;
        let n = self.dof();
        let jac = pass == Pass::Tangent;
        let zero = T::zero();
        let half = c::<T>(0.5);
        let e3 = Vector3::z();
        let g = robot.gravity_m_s2 * lam;
        let (f_tot, s_tot) = totals;
        let mut f_b = Vector3::zeros();
        let mut s_b = Vector3::zeros();
        if jac {
            w.a_b = [[zero; D]; 3];
            w.jt = [[zero; D]; 3];
            w.jr = [[zero; D]; 3];
            w.csum = [[zero; 3]; D];
        }
        let mut rot = robot.base_rotation;
        let mut r = robot.base_position_m;
        let push = |rec: &mut Option<&mut SpatialSolution<T>>, r: Vector3<T>, rot: Matrix3<T>| {
            if let Some(sol) = rec.as_deref_mut() {
                sol.nodes[sol.node_count] = SpatialPose {
                    position_m: r,
                    rotation: rot,
                };
                sol.node_count += 1;
            }
        };
        push(&mut record, r, rot);
        r += rot * e3 * robot.base_offset_m;
        push(&mut record, r, rot);

        // A dead load `f` at `p`, whose position Jacobian is `jr − d [t]ₓ jt`.
        let load = |w: &mut Work<T>,
                    na: usize,
                    f_b: &mut Vector3<T>,
                    s_b: &mut Vector3<T>,
                    p: Vector3<T>,
                    f: Vector3<T>,
                    t: Vector3<T>,
                    d: T| {
            *f_b += f;
            *s_b += p.cross(&f);
            if jac {
                // a_b −= [f]ₓ (jr − d [t]ₓ jt), column by column.
                for j in 0..na {
                    let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                    let jr = Vector3::new(w.jr[0][j], w.jr[1][j], w.jr[2][j]);
                    let dp = jr - t.cross(&jt) * d;
                    let v = f.cross(&dp);
                    for a in 0..3 {
                        w.a_b[a][j] -= v[a];
                    }
                }
            }
        };

        for (i, s) in robot.sections().iter().enumerate() {
            let base = i * SPATIAL_DOF_PER_SECTION;
            // Columns of later sections are zero up to here.
            let na = base + SPATIAL_DOF_PER_SECTION;
            for link in 0..SPATIAL_LINKS {
                for sub in 0..SUBSTEPS {
                    let (frac, pk) = &self.sub[link * SUBSTEPS + sub];
                    let h = s.length_m * *frac;
                    let hh = h * half;
                    let weight = g * (s.linear_density_kg_m * h);
                    let mut u = Vector3::zeros();
                    for comp in 0..3 {
                        for k in 0..SPATIAL_MODES {
                            u[comp] += q[base + comp * SPATIAL_MODES + k] * pk[k];
                        }
                    }
                    let psi = u * hh;
                    let turn = exp_so3(&psi);
                    let mut acc = ([[zero; D]; 3], Matrix3::zeros());
                    // Two joints: at the link's start, then at its end.
                    for joint in 0..2 {
                        if pass != Pass::Totals {
                            self.joint(
                                w,
                                na,
                                i,
                                pk,
                                hh,
                                &psi,
                                &rot,
                                &r,
                                f_tot - f_b,
                                (s_tot - s_b) - r.cross(&(f_tot - f_b)),
                                jac,
                                &mut acc,
                            );
                        }
                        rot *= turn;
                        if joint == 0 {
                            let t = rot * e3;
                            load(w, na, &mut f_b, &mut s_b, r + t * hh, weight, t, hh);
                            r += t * h;
                            if jac {
                                for j in 0..na {
                                    let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                                    let v = t.cross(&jt) * h;
                                    for a in 0..3 {
                                        w.jr[a][j] -= v[a];
                                    }
                                }
                            }
                        }
                    }
                    if jac {
                        let (z, ysum) = &acc;
                        for comp in 0..3 {
                            for k in 0..SPATIAL_MODES {
                                let row = base + comp * SPATIAL_MODES + k;
                                let sk = hh * pk[k];
                                for j in 0..na {
                                    w.h[row][j] -= sk * z[comp][j];
                                }
                                for a in 0..3 {
                                    w.csum[row][a] += sk * ysum[(comp, a)];
                                }
                            }
                        }
                    }
                }
                push(&mut record, r, rot);
            }
            let t = rot * e3;
            if s.plate_length_m > zero {
                let dh = s.plate_length_m * half;
                load(
                    w,
                    na,
                    &mut f_b,
                    &mut s_b,
                    r + t * dh,
                    g * s.plate_mass_kg,
                    t,
                    dh,
                );
                r += t * s.plate_length_m;
                if jac {
                    for j in 0..na {
                        let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                        let v = t.cross(&jt) * s.plate_length_m;
                        for a in 0..3 {
                            w.jr[a][j] -= v[a];
                        }
                    }
                }
                push(&mut record, r, rot);
            } else if s.plate_mass_kg > zero {
                load(w, na, &mut f_b, &mut s_b, r, g * s.plate_mass_kg, t, zero);
            }
        }
        let tip_f = g * robot.payload_kg + robot.tip_force_n * lam;
        load(w, n, &mut f_b, &mut s_b, r, tip_f, Vector3::zeros(), zero);
        if let Some(sol) = record {
            sol.tip = SpatialPose {
                position_m: r,
                rotation: rot,
            };
        }
        if jac {
            // The part of every joint's distal moment derivative that needs all loads.
            for a in 0..n {
                for b in 0..n {
                    let mut acc = zero;
                    for k in 0..3 {
                        acc += w.csum[a][k] * w.a_b[k][b];
                    }
                    w.h[a][b] -= acc;
                }
            }
        }
        (f_b, s_b)
    }

    /// One joint of section `sec`: rotation `ψ` after the frame `rot` at `r`, distal force
    /// `f_p` and moment `m_p` about `r`. Adds its virtual work to the residual and, with
    /// `jac`, its derivative to the tangent, then carries the rotation Jacobian across it.
    #[allow(clippy::too_many_arguments)]
    fn joint(
        &self,
        w: &mut Work<T>,
        n: usize,
        sec: usize,
        pk: &[T; SPATIAL_MODES],
        hh: T,
        psi: &Vector3<T>,
        rot: &Matrix3<T>,
        _r: &Vector3<T>,
        f_p: Vector3<T>,
        m_p: Vector3<T>,
        jac: bool,
        acc: &mut (Jac<T>, Matrix3<T>),
    ) {
        let k = coefficients(psi);
        let ph = hat(psi);
        // J(ψ) = I + b [ψ]ₓ + c [ψ]ₓ², the exponential's left Jacobian.
        let jl = Matrix3::identity() + ph * k.b + ph * ph * k.c;
        let wv = rot.transpose() * m_p;
        let cv = jl.transpose() * wv;
        let base = sec * SPATIAL_DOF_PER_SECTION;
        for comp in 0..3 {
            for k in 0..SPATIAL_MODES {
                w.g[base + comp * SPATIAL_MODES + k] -= hh * pk[k] * cv[comp];
            }
        }
        if !jac {
            return;
        }
        // ∂(J(ψ)ᵀ w)/∂ψ, from the derivative of J (`magnus::left_jacobian_derivative`).
        let pw = psi.cross(&wv);
        let dcdpsi = (psi.cross(&pw) * k.c1 - pw * k.b1) * psi.transpose() + hat(&wv) * k.b
            - (ph * hat(&wv) + hat(&pw)) * k.c;
        let y = jl.transpose() * rot.transpose();
        let mh = hat(&m_p);
        let fh = hat(&f_p);
        // Z = Y ([m]ₓ jt + [F]ₓ jr − a_b) + ∂c/∂ψ (h/2) Φ, summed over the sub-step's two
        // joints (same `ψ`, same rows) into `acc` with `Y`, and spread by the caller.
        let (z, ysum) = acc;
        *ysum += y;
        for j in 0..n {
            let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
            let jr = Vector3::new(w.jr[0][j], w.jr[1][j], w.jr[2][j]);
            let ab = Vector3::new(w.a_b[0][j], w.a_b[1][j], w.a_b[2][j]);
            let x = mh * jt + fh * jr - ab;
            let v = y * x;
            for a in 0..3 {
                z[a][j] += v[a];
            }
        }
        for cp in 0..3 {
            for k in 0..SPATIAL_MODES {
                let s = hh * pk[k];
                for a in 0..3 {
                    z[a][base + cp * SPATIAL_MODES + k] += dcdpsi[(a, cp)] * s;
                }
            }
        }
        // δθ after the joint = δθ before + R J(ψ) (h/2) Φ δq.
        let rd = rot * jl;
        for cp in 0..3 {
            for k in 0..SPATIAL_MODES {
                let s = hh * pk[k];
                let j = base + cp * SPATIAL_MODES + k;
                for a in 0..3 {
                    w.jt[a][j] += rd[(a, cp)] * s;
                }
            }
        }
    }

    /// The load part of the residual in one pass: each joint's distal moment
    /// `m = (S − S_b) − r × (F − F_b)` is linear in the unknown totals `F = ΣF`,
    /// `S = Σ r × F`, so their coefficients are summed along the way and multiplied out at
    /// the end. Same numbers as the two passes of the tangent, to rounding.
    // Not inlined, so that callgrind counts each pass apart (one call per evaluation).
    #[inline(never)]
    fn residual_pass(&self, q: &[T; D], lam: T, w: &mut Work<T>) {
        let robot = &self.robot;
        let n = self.dof();
        let half = c::<T>(0.5);
        let e3 = Vector3::z();
        let g = robot.gravity_m_s2 * lam;
        let (mut f_b, mut s_b) = (Vector3::zeros(), Vector3::<T>::zeros());
        // Coefficients of S and of F in the generalised forces.
        let mut gs = [[T::zero(); 3]; D];
        let mut gf = [[T::zero(); 3]; D];
        let mut rot = robot.base_rotation;
        let mut r = robot.base_position_m + rot * e3 * robot.base_offset_m;
        for (i, sec) in robot.sections().iter().enumerate() {
            let base = i * SPATIAL_DOF_PER_SECTION;
            for &(frac, ref pk) in self.sub.iter() {
                let h = sec.length_m * frac;
                let hh = h * half;
                let mut u = Vector3::zeros();
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        u[comp] += q[base + comp * SPATIAL_MODES + k] * pk[k];
                    }
                }
                let psi = u * hh;
                let turn = exp_so3(&psi);
                let k = coefficients(&psi);
                let ph = hat(&psi);
                // J(ψ)ᵀ = I − b [ψ]ₓ + c [ψ]ₓ².
                let dlt = Matrix3::identity() - ph * k.b + ph * ph * k.c;
                // Both joints share `ψ` and the Legendre weights: sum their coefficients,
                // then spread them over the sub-step's rows once.
                let mut ys = Matrix3::zeros();
                let mut yrs = Matrix3::zeros();
                let mut ks = Vector3::zeros();
                for joint in 0..2 {
                    let y = dlt * rot.transpose();
                    yrs += y * hat(&r);
                    ks += y * (r.cross(&f_b) - s_b);
                    ys += y;
                    rot *= turn;
                    if joint == 0 {
                        let t = rot * e3;
                        let f = g * (sec.linear_density_kg_m * h);
                        f_b += f;
                        s_b += (r + t * hh).cross(&f);
                        r += t * h;
                    }
                }
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        let row = base + comp * SPATIAL_MODES + k;
                        let sk = hh * pk[k];
                        w.g[row] -= sk * ks[comp];
                        for a in 0..3 {
                            gs[row][a] += sk * ys[(comp, a)];
                            gf[row][a] -= sk * yrs[(comp, a)];
                        }
                    }
                }
            }
            let t = rot * e3;
            let f = g * sec.plate_mass_kg;
            f_b += f;
            s_b += (r + t * (sec.plate_length_m * half)).cross(&f);
            r += t * sec.plate_length_m;
        }
        let f = g * robot.payload_kg + robot.tip_force_n * lam;
        f_b += f;
        s_b += r.cross(&f);
        for row in 0..n {
            let mut acc = T::zero();
            for a in 0..3 {
                acc += gs[row][a] * s_b[a] + gf[row][a] * f_b[a];
            }
            w.g[row] -= acc;
        }
        w.totals = Some((*q, lam, f_b, s_b));
    }

    /// Residual (and with `tangent` the tangent) at `q`, loads scaled by `lam`.
    fn evaluate(
        &self,
        q: &[T; D],
        m: &[Vector3<T>; MAX_SPATIAL_SECTIONS],
        lam: T,
        tangent: bool,
        w: &mut Work<T>,
    ) {
        let zero = T::zero();
        let n = self.dof();
        w.g = [zero; D];
        if tangent {
            for row in w.h[..n].iter_mut() {
                row[..n].fill(zero);
            }
            // The load totals of the residual just evaluated at this point (Newton refreshes
            // the tangent where it has the residual), else a pass for them.
            let totals = match w.totals {
                Some((tq, tl, f, s)) if tl == lam && tq[..n] == q[..n] => (f, s),
                _ => {
                    let none = (Vector3::zeros(), Vector3::zeros());
                    self.pass(q, lam, Pass::Totals, none, w, None)
                }
            };
            self.pass(q, lam, Pass::Tangent, totals, w, None);
        } else {
            self.residual_pass(q, lam, w);
        }
        for (i, s) in self.robot.sections().iter().enumerate() {
            let k = [s.ei_n_m2, s.ei_n_m2, s.gj_n_m2];
            for comp in 0..3 {
                for j in 0..SPATIAL_MODES {
                    let idx = col(i, comp, j);
                    let kq = k[comp] * s.length_m / c::<T>((2 * j + 1) as f64);
                    w.g[idx] += kq * q[idx];
                    if j == 0 {
                        w.g[idx] -= m[i][comp] * s.length_m;
                    }
                    if tangent {
                        w.h[idx][idx] += kq;
                    }
                }
            }
        }
        let _ = n;
    }

    fn work() -> Work<T> {
        let zero = T::zero();
        Work {
            lu: [[zero; D]; D],
            piv: [0; D],
            h_last: [[zero; D]; D],
            lu_valid: false,
            ldl: false,
            negative: None,
            totals: None,
            h_at_last: false,
            g_last: [zero; D],
            m_last: [Vector3::zeros(); MAX_SPATIAL_SECTIONS],
            at_last: false,
            g: [zero; D],
            h: [[zero; D]; D],
            csum: [[zero; 3]; D],
            a_b: [[zero; D]; 3],
            jt: [[zero; D]; 3],
            jr: [[zero; D]; 3],
        }
    }

    /// See [`SpatialSolver::residual`].
    fn residual(
        &self,
        pressures_kpa: &[T],
        q: &[T],
        gradient: &mut [T],
        tangent: Option<&mut [[T; MAX_SPATIAL_DOF]]>,
    ) -> Result<(), SpatialError> {
        let m = self.robot.moments(pressures_kpa)?;
        let n = self.dof();
        if q.len() != n || gradient.len() != n {
            return Err(SpatialError::Invalid {
                section: None,
                field: "coefficient count",
            });
        }
        let mut qq = [T::zero(); D];
        qq[..n].copy_from_slice(q);
        let mut w = Self::work();
        self.evaluate(&qq, &m, T::one(), tangent.is_some(), &mut w);
        gradient.copy_from_slice(&w.g[..n]);
        if let Some(t) = tangent {
            for (row, src) in t.iter_mut().zip(w.h.iter()).take(n) {
                *row = *src;
            }
        }
        Ok(())
    }

    /// See [`SpatialSolver::energy`].
    fn energy(&self, pressures_kpa: &[T], q: &[T]) -> Result<T, SpatialError> {
        let m = self.robot.moments(pressures_kpa)?;
        let n = self.dof();
        if q.len() != n {
            return Err(SpatialError::Invalid {
                section: None,
                field: "coefficient count",
            });
        }
        let mut qq = [T::zero(); D];
        qq[..n].copy_from_slice(q);
        let mut e = T::zero();
        for (i, s) in self.robot.sections().iter().enumerate() {
            let k = [s.ei_n_m2, s.ei_n_m2, s.gj_n_m2];
            for comp in 0..3 {
                for j in 0..SPATIAL_MODES {
                    let x = qq[col(i, comp, j)];
                    e += k[comp] * s.length_m / c::<T>((2 * j + 1) as f64) * x * x * c(0.5);
                }
                e -= m[i][comp] * s.length_m * qq[col(i, comp, 0)];
            }
        }
        // −Σ f·r = −ΣF·r_ref... computed directly: Σ r × f is not enough, so sum f·r.
        e -= self.load_potential(&qq);
        Ok(e)
    }

    /// `Σ f · r` over the dead loads at full load.
    fn load_potential(&self, q: &[T; D]) -> T {
        let robot = &self.robot;
        let half = c::<T>(0.5);
        let e3 = Vector3::z();
        let g = robot.gravity_m_s2;
        let mut rot = robot.base_rotation;
        let mut r = robot.base_position_m + rot * e3 * robot.base_offset_m;
        let mut acc = T::zero();
        for (i, s) in robot.sections().iter().enumerate() {
            for &(frac, ref pk) in self.sub.iter() {
                let h = s.length_m * frac;
                let mut u = Vector3::zeros();
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        u[comp] += q[col(i, comp, k)] * pk[k];
                    }
                }
                let turn = exp_so3(&(u * h * half));
                rot *= turn;
                let t = rot * e3;
                acc += g.dot(&(r + t * h * half)) * s.linear_density_kg_m * h;
                r += t * h;
                rot *= turn;
            }
            let t = rot * e3;
            acc += g.dot(&(r + t * s.plate_length_m * half)) * s.plate_mass_kg;
            r += t * s.plate_length_m;
        }
        acc + (g * robot.payload_kg + robot.tip_force_n).dot(&r)
    }

    /// Newton at load factor `lam` from `q`; the iteration count on convergence. A chord
    /// step with the kept factorisation (and Broyden's update of it by the full steps since)
    /// is kept when it shrinks the residual by `CHORD_CONTRACTION`; otherwise the tangent is
    /// refreshed at the same point. Fresh steps backtrack on the residual's size
    /// (not the energy: unstable equilibria are saddles and must be found too).
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &self,
        q: &mut [T; D],
        m: &[Vector3<T>; MAX_SPATIAL_SECTIONS],
        lam: T,
        max_iter: usize,
        loose: bool,
        start: Option<&[T; D]>,
        w: &mut Work<T>,
    ) -> Option<usize> {
        let n = self.dof();
        // A point on the way (`loose`) needs only to be on the branch: the next load step
        // starts from it, and only the last one is converged to the full tolerance.
        let tol = T::default_epsilon().sqrt() * c(if loose { LOOSE_TOLERANCE } else { 1e-2 });
        let floor = T::default_epsilon() * c(1e3);
        let norm = |v: &[T; D]| v[..n].iter().fold(T::zero(), |a, x| a.max(x.abs()));
        // A residual this small moves `q` by less than the step tolerance (the smallest
        // diagonal stiffness `min(EI, GJ) l / 7` bounds the tangent's scale from below).
        let kq = |s: &SpatialSection<T>| {
            s.ei_n_m2.min(s.gj_n_m2) * s.length_m / c((2 * SPATIAL_MODES - 1) as f64)
        };
        let sections = self.robot.sections();
        let kmin = sections.iter().fold(kq(&sections[0]), |a, s| a.min(kq(s)));
        let small = |r: T, q: &[T; D]| r <= tol * kmin * (T::one() + norm(q));
        match start {
            Some(g) => w.g = *g,
            None => self.evaluate(q, m, lam, false, w),
        }
        let mut r0 = norm(&w.g);
        if !r0.is_finite() {
            return None;
        }
        if small(r0, q) {
            return Some(0);
        }
        // Broyden's "good" update of the kept factorisation: the full steps taken since it
        // (`sb`, `nb` of them) and their squared lengths. Chord steps alone contract linearly
        // (17× per residual on the cold path's last load step); with the update the rate is
        // superlinear, for two dot products per stored step.
        let mut sb = [[T::zero(); D]; BROYDEN_STEPS];
        let mut ss = [T::zero(); BROYDEN_STEPS];
        let mut nb = 0;
        for it in 0..max_iter {
            let fresh = !w.lu_valid;
            if fresh {
                nb = 0;
                w.h_at_last = false;
                self.evaluate(q, m, lam, true, w);
                copy_square(&mut w.h_last, &w.h, n);
                if !factor(w, n) {
                    return None;
                }
                w.lu_valid = true;
            }
            let g0 = w.g;
            let mut step = w.g;
            factor_solve(w, &mut step, n);
            if nb > 0 {
                // B⁻¹ = Πⱼ (I + sⱼ₊₁ sⱼᵀ/|sⱼ|²) B₀⁻¹ (Kelley, Iterative Methods, §7.3):
                // `step` is −z, so the products apply to it unchanged.
                for j in 0..nb - 1 {
                    let d = dot(&sb[j], &step, n) / ss[j];
                    for i in 0..n {
                        step[i] += sb[j + 1][i] * d;
                    }
                }
                let den = T::one() + dot(&sb[nb - 1], &step, n) / ss[nb - 1];
                if den.abs() < c(0.1) || !den.is_finite() {
                    // The update degenerates: start again from the factorisation.
                    nb = 0;
                    step = w.g;
                    factor_solve(w, &mut step, n);
                } else {
                    for x in step[..n].iter_mut() {
                        *x /= den;
                    }
                }
            }
            let smax = norm(&step);
            if !smax.is_finite() {
                w.lu_valid = false;
                return None;
            }
            let mut alpha = T::one();
            let mut trial = *q;
            let mut r1 = r0;
            let mut kept = false;
            for _ in 0..if fresh { 8 } else { 1 } {
                for j in 0..n {
                    trial[j] = q[j] - step[j] * alpha;
                }
                self.evaluate(&trial, m, lam, false, w);
                r1 = norm(&w.g);
                let target = if fresh { r0 } else { r0 * c(CHORD_CONTRACTION) };
                if r1.is_finite() && (r1 < target || r0 <= floor) {
                    kept = true;
                    break;
                }
                alpha *= c(0.5);
            }
            if !kept && !fresh {
                // The kept tangent no longer contracts: refresh it here.
                w.lu_valid = false;
                w.g = g0;
                continue;
            }
            if !r1.is_finite() {
                return None;
            }
            // Keep a full step for the update (a backtracked one is not a secant of `B`).
            if alpha == T::one() {
                if nb == BROYDEN_STEPS {
                    nb = 0;
                } else {
                    for i in 0..n {
                        sb[nb][i] = -step[i];
                    }
                    ss[nb] = dot(&sb[nb], &sb[nb], n);
                    if ss[nb] > T::zero() {
                        nb += 1;
                    }
                }
            } else {
                nb = 0;
            }
            *q = trial;
            r0 = r1;
            if smax * alpha <= tol * (T::one() + norm(q)) || small(r1, q) {
                return Some(it + 1);
            }
        }
        None
    }

    fn finish(
        &self,
        q: [T; D],
        m: &[Vector3<T>; MAX_SPATIAL_SECTIONS],
        iterations: usize,
        check: bool,
        same: bool,
        w: &mut Work<T>,
    ) -> SpatialSolution<T> {
        let n = self.dof();
        if check && !(same && w.h_at_last && w.lu_valid) {
            // The tangent at the equilibrium: its inertia, and the best chord matrix for the
            // next warm start.
            self.evaluate(&q, m, T::one(), true, w);
            copy_square(&mut w.h_last, &w.h, n);
            w.lu_valid = factor(w, n);
            w.h_at_last = w.lu_valid;
        } else if !check {
            w.h_at_last = false;
        }
        // Otherwise (`same`) the solve did not move from the last equilibrium, where the
        // tangent was factorised.
        // Otherwise `w.g` already holds the residual at `q` and full load: Newton's last
        // evaluation was at its accepted iterate.
        let residual = w.g[..n].iter().fold(T::zero(), |a, x| a.max(x.abs()));
        w.g_last = w.g;
        w.m_last = *m;
        w.at_last = true;
        let negative = w.negative;
        let pose = SpatialPose {
            position_m: Vector3::zeros(),
            rotation: Matrix3::identity(),
        };
        let mut sol = SpatialSolution {
            coefficients: q,
            dof: n,
            nodes: [pose; MAX_SPATIAL_NODES],
            node_count: 0,
            tip: pose,
            stable: negative == Some(0),
            negative_pivots: negative.unwrap_or(n),
            stability_at_solution: check,
            iterations,
            residual_n_m: residual,
        };
        let none = (Vector3::zeros(), Vector3::zeros());
        self.pass(&q, T::one(), Pass::Totals, none, w, Some(&mut sol));
        sol
    }
}

fn dot<T: RealField + Copy>(a: &[T; D], b: &[T; D], n: usize) -> T {
    a[..n]
        .iter()
        .zip(&b[..n])
        .fold(T::zero(), |acc, (x, y)| acc + *x * *y)
}

/// The leading `n × n` block of `src` into `dst` (the rest is never read).
fn copy_square<T: Copy>(dst: &mut Mat<T>, src: &Mat<T>, n: usize) {
    for (d, s) in dst[..n].iter_mut().zip(&src[..n]) {
        d[..n].copy_from_slice(&s[..n]);
    }
}

/// LU factorisation with partial pivoting in place; false if singular.
fn lu_factor<T: RealField + Copy>(a: &mut Mat<T>, piv: &mut [usize; D], n: usize) -> bool {
    for k in 0..n {
        let mut p = k;
        for i in k + 1..n {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if a[p][k] == T::zero() || !a[p][k].is_finite() {
            return false;
        }
        a.swap(k, p);
        piv[k] = p;
        let inv = T::one() / a[k][k];
        for i in k + 1..n {
            let f = a[i][k] * inv;
            a[i][k] = f;
            if f != T::zero() {
                for j in k + 1..n {
                    let v = a[k][j];
                    a[i][j] -= f * v;
                }
            }
        }
    }
    true
}

/// Solves with the factors of [`lu_factor`], in place.
fn lu_solve<T: RealField + Copy>(a: &Mat<T>, piv: &[usize; D], b: &mut [T; D], n: usize) {
    for k in 0..n {
        b.swap(k, piv[k]);
        let bk = b[k];
        for i in k + 1..n {
            b[i] -= a[i][k] * bk;
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= a[k][j] * b[j];
        }
        b[k] = s / a[k][k];
    }
}

/// Factorises `h_last` into `lu` for the Newton solves and records its inertia in
/// `negative`: one `LDLᵀ` gives both when the tangent is positive definite (then it is
/// stable without pivoting); otherwise LU with partial pivoting solves. False if singular.
fn factor<T: RealField + Copy>(w: &mut Work<T>, n: usize) -> bool {
    copy_square(&mut w.lu, &w.h_last, n);
    w.negative = ldl_factor(&mut w.lu, n);
    w.ldl = w.negative == Some(0);
    if w.ldl {
        return true;
    }
    copy_square(&mut w.lu, &w.h_last, n);
    lu_factor(&mut w.lu, &mut w.piv, n)
}

/// Solves with the factors of [`factor`], in place.
fn factor_solve<T: RealField + Copy>(w: &Work<T>, b: &mut [T; D], n: usize) {
    if !w.ldl {
        lu_solve(&w.lu, &w.piv, b, n);
        return;
    }
    let a = &w.lu;
    for k in 0..n {
        let bk = b[k];
        for i in k + 1..n {
            b[i] -= a[i][k] * bk;
        }
    }
    for k in 0..n {
        b[k] /= a[k][k];
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= a[j][k] * b[j];
        }
        b[k] = s;
    }
}

/// `LDLᵀ` of the symmetric part of `A` in place (`L` below the diagonal, `D` on it) and its
/// negative pivots (the count of negative eigenvalues, by Sylvester's law of inertia);
/// `None` at a zero pivot.
fn ldl_factor<T: RealField + Copy>(a: &mut Mat<T>, n: usize) -> Option<usize> {
    for i in 0..n {
        for j in i + 1..n {
            let s = (a[i][j] + a[j][i]) * c(0.5);
            a[i][j] = s;
            a[j][i] = s;
        }
    }
    let mut negative = 0;
    for k in 0..n {
        let d = a[k][k];
        if d == T::zero() || !d.is_finite() {
            return None;
        }
        if d < T::zero() {
            negative += 1;
        }
        for i in k + 1..n {
            let f = a[i][k] / d;
            if f != T::zero() {
                for j in k + 1..n {
                    let v = a[k][j];
                    a[i][j] -= f * v;
                }
            }
            a[i][k] = f;
        }
    }
    Some(negative)
}

// ===== Accessors for the spatial inverse (`spatial/inverse.rs`). Additive only: they read
// the state a solve leaves behind (the tangent factorised at the equilibrium and the tip
// Jacobians of its tangent pass) and change nothing. =====
impl<T: RealField + Copy> SpatialSolver<T> {
    /// The tip's sensitivity to the chamber pressures at the last equilibrium: position
    /// `∂r_tip/∂p` (m/kPa) and rotation `∂θ_tip/∂p` (rad/kPa, the spatial angle, `δR = [δθ]ₓ R`),
    /// one column per chamber (robot order). From the implicit function theorem on
    /// `Q(q, p) = K q − B p − Q_loads(q) = 0`: `∂q/∂p = H⁻¹ B`, with `H` the tangent
    /// factorised at the equilibrium and `B` constant (chambers load only the `P₀` modes
    /// with `l · 1000 S (sin α, −cos α, 0)` per kPa); then `J_tip ∂q/∂p`.
    ///
    /// `None` unless the last call was a successful solve with the stability check on (the
    /// default), so that the factorisation and the tip Jacobians belong to that
    /// equilibrium, and its tangent is regular.
    pub fn tip_pressure_jacobian(&self) -> Option<TipPressureJacobian<T>> {
        let w = &self.work;
        // `h_at_last`: the kept factors (and the tip Jacobians of the same tangent pass) are
        // those of the tangent at the last equilibrium.
        if self.last.is_none() || !self.check_stability || !w.lu_valid || !w.h_at_last {
            return None;
        }
        let n = self.model.dof();
        let zero = T::zero();
        let mut out = TipPressureJacobian {
            position_m_kpa: [[zero; MAX_SPATIAL_PRESSURES]; 3],
            rotation_rad_kpa: [[zero; MAX_SPATIAL_PRESSURES]; 3],
        };
        let mut j = 0;
        for (i, s) in self.model.robot.sections().iter().enumerate() {
            for ch in &s.chamber[..s.chambers] {
                let tau = c::<T>(1000.0) * ch.coefficient_m3 * s.length_m;
                let mut dq = [zero; D];
                dq[col(i, 0, 0)] = ch.angle_rad.sin() * tau;
                dq[col(i, 1, 0)] = -ch.angle_rad.cos() * tau;
                factor_solve(w, &mut dq, n);
                for a in 0..3 {
                    let (mut dr, mut dt) = (zero, zero);
                    for k in 0..n {
                        dr += w.jr[a][k] * dq[k];
                        dt += w.jt[a][k] * dq[k];
                    }
                    if !(dr.is_finite() && dt.is_finite()) {
                        return None;
                    }
                    out.position_m_kpa[a][j] = dr;
                    out.rotation_rad_kpa[a][j] = dt;
                }
                j += 1;
            }
        }
        Some(out)
    }
}

/// Most chamber pressures of a spatial robot.
pub const MAX_SPATIAL_PRESSURES: usize = MAX_SPATIAL_SECTIONS * super::robot::MAX_SPATIAL_CHAMBERS;

/// [`SpatialSolver::tip_pressure_jacobian`]: rows are the global `x, y, z`, columns the
/// chambers (the first [`SpatialRobot::chamber_count`] are used).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipPressureJacobian<T> {
    /// `∂r_tip/∂p`, m/kPa.
    pub position_m_kpa: [[T; MAX_SPATIAL_PRESSURES]; 3],
    /// `∂θ_tip/∂p`, rad/kPa (the tip frame turns by `[δθ]ₓ R`).
    pub rotation_rad_kpa: [[T; MAX_SPATIAL_PRESSURES]; 3],
}
