//! The spatial equilibrium: Newton's method on the Legendre-strain generalised forces.
//!
//! # Discrete model
//!
//! Each section's body strain `u = (κ₁, κ₂, τ)` is `u_c(s) = Σₖ q_{ck} Pₖ(2s/l − 1)`,
//! `k < SPATIAL_MODES`. The elastic energy `½ ∫ (u − û)ᵀ K (u − û) ds` is integrated exactly
//! (Legendre orthogonality: `∫ Pⱼ Pₖ ds = l δⱼₖ / (2k + 1)`), so a chamber moment `M` loads
//! only the `P₀` coefficients with the constant force `M l`. The kinematics is a chain of
//! [`SPATIAL_LINKS`] links per section (`h = l / SPATIAL_LINKS`), each one SE(3) exponential:
//! the fourth-order Magnus step of `R' = R [u]ₓ`, `r' = R e₃` with the strain at the link's
//! two Gauss points, `Ω_u = h/2 (u₋ + u₊) + √3 h²/12 u₋ × u₊`,
//! `Ω_v = h e₃ + √3 h²/12 (u₋ − u₊) × e₃` (`super::magnus`); the link turns by
//! `exp([Ω_u]ₓ)` and moves by `R J(Ω_u) Ω_v`, exact for a constant strain. The distributed
//! weight is the Euler–Maclaurin rule on the link ends (fourth order): `ρ g h` at every inner
//! link end, half of it at the section's two ends, moved inwards by `h/6` along the tangent
//! (the `−h²/12 (r'(l) − r'(0))` correction). Plates are rigid transforms with their weight at
//! their middle; payload and tip force act at the tip.
//!
//! The residual is the exact gradient of that discrete energy: a link's variation turns the
//! distal loads by `R J δΩ_u` about its end and moves them by `R (J δΩ_v + D δΩ_u)`
//! (`D δω = (∂J/∂ω)[δω] Ω_v`), so it does the virtual work `c_u · δΩ_u + c_v · δΩ_v` with
//! `c_u = Jᵀ Rᵀ M + Dᵀ Rᵀ F`, `c_v = Jᵀ Rᵀ F` (`F`, `M` the distal force and its moment about
//! the link's end, the load totals less the prefix sums). The tangent is its exact derivative
//! (the symmetric energy Hessian): a forward recursion of the frames' rotation and position
//! Jacobians plus, per link, the local second derivatives (`∂(Jᵀw)/∂ω`, the Hessian of
//! `f · J(ω) v`, and the commutator's own `∂²Ω_u/∂q²`). Within a section the earlier sections'
//! columns move rigidly, so they are updated once at its end, and the block of a section's rows
//! and earlier columns is the transpose of the earlier rows' later columns, which come whole
//! from the load totals' term. A residual pass stores the links (`Work::links`), and the
//! tangent and the backbone at the same point reuse them.
//!
//! Against the previous chain (Yoshida's triple jump of `exp` joints, 36 joints per section)
//! this takes 6 `exp`s per section and is more accurate: the worst tip over the peer cases
//! 6.2·10⁻⁵ L instead of 4.3·10⁻⁴ L (`docs/spatial-formulation.md`, "Implementation status").

use nalgebra::{Matrix3, RealField, Vector3};

use super::magnus::{coefficients, magnus_link, second_coefficients};
use super::robot::{
    SpatialError, SpatialRobot, SpatialSection, MAX_SPATIAL_DOF, MAX_SPATIAL_SECTIONS,
    SPATIAL_DOF_PER_SECTION, SPATIAL_MODES,
};
use crate::scalar::c;

/// Links per section of the kinematic chain (one fourth-order Magnus step each). At 6 links the
/// worst tip error over the peer cases is 6.2·10⁻⁵ L (the `exp`-joint chain at 6: 4.3·10⁻⁴ L),
/// on the paper robot 5.0·10⁻⁵ L, on weightless arcs 10⁻¹⁴ m (exact for a constant strain).
/// 5 links gave 9.4·10⁻⁵ L on the peer cases for 11 % fewer instructions; 4 links failed the
/// warm-against-cold test. 6 keeps the backbone's node count of the earlier chain.
pub const SPATIAL_LINKS: usize = 6;
/// Most backbone samples of a [`SpatialSolution`]: the clamp, the base plate's end, every
/// link end and every plate end.
pub const MAX_SPATIAL_NODES: usize = 2 + MAX_SPATIAL_SECTIONS * (SPATIAL_LINKS + 1);

const D: usize = MAX_SPATIAL_DOF;
/// Most links of a chain.
const LINKS: usize = MAX_SPATIAL_SECTIONS * SPATIAL_LINKS;
/// Newton iterations a load step may take before it is halved: a step that needs more has
/// probably left the branch.
const PATH_ITERATIONS: usize = 12;
/// A chord step (kept factorisation with Broyden's update) must shrink the residual by this
/// factor, or the tangent is refreshed: slower contraction costs more residuals than a new
/// tangent. With the Magnus chain a tangent costs about 7 residuals (it was 5), and 0.5 took
/// 0.85 M instructions per cold solve on the bench's arms against 0.95 M at 0.2.
const CHORD_CONTRACTION: f64 = 0.5;
/// A kept chord step that shrank the residual by less than this factor refreshes the tangent
/// at its new point for the next step.
const CHORD_REFRESH: f64 = 0.1;
/// Relative step tolerance of the intermediate load steps of a cold solve (the final one uses
/// `√ε · 10⁻²`): `√ε · 10⁴ ≈ 1.5·10⁻⁴` is enough to start the next step on the branch (0.79 M
/// instructions per cold solve against 0.85 M at 10²; the branch tests pass).
const LOOSE_TOLERANCE: f64 = 1e4;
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
struct Work<T: RealField + Copy> {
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
    /// not depend on the chamber torques, which load the `P₀` modes by a constant; it does
    /// on a pressure-dependent EI, through `k`).
    h_at_last: bool,
    /// The residual at the last equilibrium and the moments it had (`at_last`): a warm
    /// solve's first residual is it plus the change of the chamber forces, no chain pass.
    g_last: [T; D],
    m_last: [Vector3<T>; MAX_SPATIAL_SECTIONS],
    at_last: bool,
    /// Each section's stiffness `(EI, EI, GJ)` of the current evaluation and of the last
    /// equilibrium (they differ with pressure-dependent EI: the warm first residual then
    /// adds `(K − K_last) q`).
    k: [Vector3<T>; MAX_SPATIAL_SECTIONS],
    k_last: [Vector3<T>; MAX_SPATIAL_SECTIONS],
    g: [T; D],
    h: Mat<T>,
    csum: [[T; 3]; D],
    a_b: Jac<T>,
    jt: Jac<T>,
    jr: Jac<T>,
    /// The links of the last kinematics pass (at `totals`' point).
    links: [LinkRec<T>; LINKS],
}

fn hat<T: RealField + Copy>(v: &Vector3<T>) -> Matrix3<T> {
    v.cross_matrix()
}

/// `√3 / 12`, the weight of the Magnus generator's commutator.
const SQRT3_12: f64 = 0.144_337_567_297_406_43;

/// The Legendre `P₀…P₃` at link `j`'s two Gauss points `h/2 (1 ∓ 1/√3)` (section-relative).
fn gauss<T: RealField + Copy>(j: usize) -> ([T; SPATIAL_MODES], [T; SPATIAL_MODES]) {
    let n = SPATIAL_LINKS as f64;
    // 1 / (2√3).
    let off = 0.288_675_134_594_812_9;
    let at = |x: f64| legendre(2.0 * (j as f64 + x) / n - 1.0);
    (at(0.5 - off), at(0.5 + off))
}

/// One link's stored kinematics (a residual pass leaves them for the tangent at the same
/// point).
#[derive(Clone, Copy, Debug)]
struct LinkRec<T: RealField + Copy> {
    /// The frame at the link's start.
    rot0: Matrix3<T>,
    /// `P = R₀ J(Ω_u)` and `Q = R₀ D`, `D δω = (∂J/∂ω)[δω] Ω_v`.
    p: Matrix3<T>,
    q: Matrix3<T>,
    /// Start and end positions, the frame at the end and its tangent.
    r0: Vector3<T>,
    r1: Vector3<T>,
    rot1: Matrix3<T>,
    t1: Vector3<T>,
    /// The Magnus generator `(Ω_u, Ω_v)` and the strain at the Gauss points.
    om: Vector3<T>,
    ov: Vector3<T>,
    um: Vector3<T>,
    up: Vector3<T>,
    /// The prefix sums `ΣF`, `Σ p × F` of the loads before the link's end.
    f_b: Vector3<T>,
    s_b: Vector3<T>,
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
    /// The pressures of the last equilibrium (kPa): the chambers' torque slopes there give
    /// [`SpatialSolver::tip_pressure_jacobian`] for nonlinear torque curves.
    last_pressures_kpa: [T; MAX_SPATIAL_PRESSURES],
    /// Whether any section's EI depends on the pressures (then `work.k` is set per solve).
    stiffening: bool,
    check_stability: bool,
}

/// The discrete model: the robot and its tables.
#[derive(Clone, Debug)]
struct Model<T: RealField + Copy> {
    robot: SpatialRobot<T>,
    gauss: [([T; SPATIAL_MODES], [T; SPATIAL_MODES]); SPATIAL_LINKS],
}

impl<T: RealField + Copy> SpatialSolver<T> {
    /// A solver for this robot.
    pub fn new(robot: SpatialRobot<T>) -> Self {
        let mut work = Model::work();
        // The stiffness at zero pressure: `(EI₀, EI₀, GJ₀)` bit for bit (`k · 0 = 0`), the
        // only one a robot without EI(P) ever uses, so its solves skip the per-solve update.
        let zero = [T::zero(); MAX_SPATIAL_PRESSURES];
        if let Ok(k) = robot.stiffness_at(&zero[..robot.chamber_count()]) {
            work.k = k;
            work.k_last = k;
        }
        SpatialSolver {
            stiffening: robot.has_pressure_stiffness(),
            model: Model {
                robot,
                gauss: core::array::from_fn(gauss),
            },
            work,
            last: None,
            last_pressures_kpa: [T::zero(); MAX_SPATIAL_PRESSURES],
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
        if self.stiffening {
            self.work.k = self.model.robot.stiffness_at(pressures_kpa)?;
        }
        let stiffening = self.stiffening;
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
                    if stiffening && s.ei_per_kpa_n_m2 != T::zero() {
                        // Pressure-dependent EI: the elastic forces change by `(K − K_last) q`
                        // (skipped otherwise, so that constant-EI numbers stay bit for bit).
                        for comp in 0..3 {
                            let dk = (w.k[i][comp] - w.k_last[i][comp]) * s.length_m;
                            for j in 0..SPATIAL_MODES {
                                let idx = col(i, comp, j);
                                g[idx] += dk / c::<T>((2 * j + 1) as f64) * q[idx];
                            }
                        }
                    }
                }
                Some(g)
            } else {
                None
            };
            if let Some(it) = model.newton(&mut q, &m, T::one(), 12, false, start.as_ref(), w) {
                iterations += it;
                done = true;
                // The kept tangent is this point's only if the stiffness is the same too.
                same = it == 0 && (!stiffening || w.k == w.k_last);
            }
        }
        if !done {
            // The load path: from the exact weightless shape, gravity, payload and tip force
            // grow in steps that are kept only when Newton converges quickly (so the path
            // cannot jump to another branch), halved otherwise.
            w.lu_valid = false;
            w.h_at_last = false;
            q = model.unloaded(&m, &w.k);
            // The previous point of the path: the next step starts from the secant's
            // extrapolation, not from the last point.
            let (mut q_prev, mut lam_prev) = (q, T::zero());
            let mut lam = T::zero();
            // With the secant start, a first step of 0.4 took 7 % fewer instructions per cold
            // solve and 0.5 still passed the branch tests, but 0.6 jumped to the tipped-over
            // branch of the `GJ = EI/3` arm: 0.25 keeps a margin of more than 2×.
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
                if lam > T::zero() {
                    let f = (next - lam) / (lam - lam_prev);
                    for j in 0..model.dof() {
                        trial[j] += (q[j] - q_prev[j]) * f;
                    }
                }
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
                        (q_prev, lam_prev) = (q, lam);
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
        self.last_pressures_kpa[..pressures_kpa.len()].copy_from_slice(pressures_kpa);
        Ok(model.finish(q, &m, iterations, self.check_stability, same, w))
    }

    /// Solves cold, whatever was solved before.
    pub fn solve_cold(&mut self, pressures_kpa: &[T]) -> Result<SpatialSolution<T>, SpatialError> {
        // Validate first, so that a refusal changes nothing.
        self.model.robot.moments(pressures_kpa)?;
        if self.stiffening {
            self.model.robot.stiffness_at(pressures_kpa)?;
        }
        self.reset();
        self.solve(pressures_kpa)
    }
}

impl<T: RealField + Copy> Model<T> {
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The exact weightless answer `q = K⁻¹ M` on the `P₀` modes (`k` the sections'
    /// stiffness at the pressures).
    fn unloaded(
        &self,
        m: &[Vector3<T>; MAX_SPATIAL_SECTIONS],
        k: &[Vector3<T>; MAX_SPATIAL_SECTIONS],
    ) -> [T; D] {
        let mut q = [T::zero(); D];
        for i in 0..self.robot.sections().len() {
            for comp in 0..3 {
                q[col(i, comp, 0)] = m[i][comp] / k[i][comp];
            }
        }
        q
    }

    /// The kinematics at `q`, loads scaled by `lam`: every link's Magnus transform, the
    /// frames, and the prefix load sums before each link's end, into `w.links`; returns the
    /// load totals `(ΣF, Σ r × F)` and the load potential `Σ f · p`. `record` receives the
    /// backbone.
    // Not inlined, so that callgrind counts each pass apart (one call per evaluation).
    #[inline(never)]
    fn kinematics(
        &self,
        q: &[T; D],
        lam: T,
        w: &mut Work<T>,
        mut record: Option<&mut SpatialSolution<T>>,
    ) -> (Vector3<T>, Vector3<T>, T) {
        let robot = &self.robot;
        let half = c::<T>(0.5);
        let e3 = Vector3::z();
        let g = robot.gravity_m_s2 * lam;
        // The prefix sums `(ΣF, Σ p × F, Σ F · p)` of the loads so far.
        let mut acc = (Vector3::zeros(), Vector3::zeros(), T::zero());
        fn load<T: RealField + Copy>(
            acc: &mut (Vector3<T>, Vector3<T>, T),
            p: Vector3<T>,
            f: Vector3<T>,
        ) {
            acc.0 += f;
            acc.1 += p.cross(&f);
            acc.2 += f.dot(&p);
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
        for (i, s) in robot.sections().iter().enumerate() {
            let base = i * SPATIAL_DOF_PER_SECTION;
            let h = s.length_m / c::<T>(SPATIAL_LINKS as f64);
            let weight = g * (s.linear_density_kg_m * h);
            let sixth = h / c::<T>(6.0);
            // Euler–Maclaurin: half weights at the section's ends, moved inwards by h/6 along
            // the tangent (the −h²/12 (r'(l) − r'(0)) correction of the trapezoid rule).
            load(&mut acc, r + rot * e3 * sixth, weight * half);
            for link in 0..SPATIAL_LINKS {
                let (pm, pp) = &self.gauss[link];
                let mut um = Vector3::zeros();
                let mut up = Vector3::zeros();
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        let x = q[base + comp * SPATIAL_MODES + k];
                        um[comp] += x * pm[k];
                        up[comp] += x * pp[k];
                    }
                }
                let (om, ov) = magnus_link(&um, &up, h);
                let k = coefficients(&om);
                let p = hat(&om);
                // [ω]ₓ² = ω ωᵀ − |ω|² I, cheaper than the product.
                let pp2 = om * om.transpose() - Matrix3::identity() * om.norm_squared();
                let jl = Matrix3::identity() + p * k.b + pp2 * k.c;
                let turn = Matrix3::identity() + p * k.a + pp2 * k.b;
                // D δω = (∂J/∂ω)[δω] Ω_v, the position increment's derivative in Ω_u.
                let wv = om.cross(&ov);
                let wwv = om.cross(&wv);
                let dm = (wv * k.b1 + wwv * k.c1) * om.transpose() - hat(&ov) * k.b
                    + (om * ov.transpose() - ov * om.transpose() * c::<T>(2.0)
                        + Matrix3::identity() * om.dot(&ov))
                        * k.c;
                let r0 = r;
                r += rot * (jl * ov);
                let rec = &mut w.links[i * SPATIAL_LINKS + link];
                rec.rot0 = rot;
                rec.p = rot * jl;
                rec.q = rot * dm;
                rec.r0 = r0;
                rec.r1 = r;
                rec.om = om;
                rec.ov = ov;
                rec.um = um;
                rec.up = up;
                rec.f_b = acc.0;
                rec.s_b = acc.1;
                rot *= turn;
                let t = rot * e3;
                rec.rot1 = rot;
                rec.t1 = t;
                if link + 1 < SPATIAL_LINKS {
                    load(&mut acc, r, weight);
                } else {
                    load(&mut acc, r - t * sixth, weight * half);
                }
                push(&mut record, r, rot);
            }
            let t = rot * e3;
            load(
                &mut acc,
                r + t * (s.plate_length_m * half),
                g * s.plate_mass_kg,
            );
            if s.plate_length_m > T::zero() {
                r += t * s.plate_length_m;
                push(&mut record, r, rot);
            }
        }
        load(&mut acc, r, g * robot.payload_kg + robot.tip_force_n * lam);
        if let Some(sol) = record {
            sol.tip = SpatialPose {
                position_m: r,
                rotation: rot,
            };
        }
        acc
    }

    /// The load part of the residual from the stored links and the totals: link `k`'s
    /// transform `exp(Ω)` turns the distal loads by `R₀ J(Ω_u) δΩ_u` about its end and moves
    /// them by `R₀ δ(J(Ω_u) Ω_v)`, so it does the virtual work `c_u · δΩ_u + c_v · δΩ_v` with
    /// `c_u = Pᵀ M + Qᵀ F`, `c_v = Pᵀ F` (`P = R₀ J`, `Q = R₀ D`, `F`, `M` the distal force
    /// and its moment about the link's end).
    fn residual_links(&self, f_tot: Vector3<T>, s_tot: Vector3<T>, w: &mut Work<T>) {
        let half = c::<T>(0.5);
        let e3 = Vector3::<T>::z();
        for (i, s) in self.robot.sections().iter().enumerate() {
            let base = i * SPATIAL_DOF_PER_SECTION;
            let h = s.length_m / c::<T>(SPATIAL_LINKS as f64);
            let hh = h * half;
            let kk = h * h * c::<T>(SQRT3_12);
            for link in 0..SPATIAL_LINKS {
                let rec = &w.links[i * SPATIAL_LINKS + link];
                let (pm, pp) = &self.gauss[link];
                let f_d = f_tot - rec.f_b;
                let m_d = (s_tot - rec.s_b) - rec.r1.cross(&f_d);
                let cu = rec.p.tr_mul(&m_d) + rec.q.tr_mul(&f_d);
                let cv = rec.p.tr_mul(&f_d);
                let ev = e3.cross(&cv) * kk;
                let wm = cu * hh + rec.up.cross(&cu) * kk + ev;
                let wp = cu * hh - rec.um.cross(&cu) * kk - ev;
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        w.g[base + comp * SPATIAL_MODES + k] -= pm[k] * wm[comp] + pp[k] * wp[comp];
                    }
                }
            }
        }
    }

    /// The tangent's load part, from the stored links and the totals: a forward recursion of
    /// the frames' rotation and position Jacobians `jt`, `jr` and of the prefix moment's
    /// derivative `a_b`; the distal moment's derivative is the totals' (`csum · a_b` at the
    /// end) less the prefix's.
    // Not inlined, so that callgrind counts each pass apart (one call per evaluation).
    #[inline(never)]
    fn tangent_links(&self, lam: T, f_tot: Vector3<T>, s_tot: Vector3<T>, w: &mut Work<T>) {
        let robot = &self.robot;
        let n = self.dof();
        let zero = T::zero();
        let half = c::<T>(0.5);
        let e3 = Vector3::z();
        let g = robot.gravity_m_s2 * lam;
        w.a_b = [[zero; D]; 3];
        w.jt = [[zero; D]; 3];
        w.jr = [[zero; D]; 3];
        w.csum = [[zero; 3]; D];
        // A dead load `f` at `p = r + d t`, whose position Jacobian is `jr − d [t]ₓ jt`, on
        // columns `lo..na`.
        let load = |w: &mut Work<T>, lo: usize, na: usize, f: Vector3<T>, t: Vector3<T>, d: T| {
            for j in lo..na {
                let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                let jr = Vector3::new(w.jr[0][j], w.jr[1][j], w.jr[2][j]);
                let v = f.cross(&(jr - t.cross(&jt) * d));
                for a in 0..3 {
                    w.a_b[a][j] -= v[a];
                }
            }
        };
        for (i, s) in robot.sections().iter().enumerate() {
            let base = i * SPATIAL_DOF_PER_SECTION;
            let na = base + SPATIAL_DOF_PER_SECTION;
            let h = s.length_m / c::<T>(SPATIAL_LINKS as f64);
            let hh = h * half;
            let kk = h * h * c::<T>(SQRT3_12);
            let weight = g * (s.linear_density_kg_m * h);
            let sixth = h / c::<T>(6.0);
            // Within the section, the earlier sections' columns move rigidly:
            // `δp = δr_s + δθ × (p − r_s)`. Their load sums are kept as `ΣF` and
            // `Σ [f]ₓ [p − r_s]ₓ` and applied at the section's end.
            let r_s = w.links[i * SPATIAL_LINKS].r0;
            let t0 = w.links[i * SPATIAL_LINKS].rot0 * e3;
            let mut f_sec = weight * half;
            let mut m_sec = hat(&f_sec) * hat(&(t0 * sixth));
            for link in 0..SPATIAL_LINKS {
                let rec = w.links[i * SPATIAL_LINKS + link];
                let (pm, pp) = &self.gauss[link];
                let f_d = f_tot - rec.f_b;
                let m_d = (s_tot - rec.s_b) - rec.r1.cross(&f_d);
                let cu = rec.p.tr_mul(&m_d) + rec.q.tr_mul(&f_d);
                let cv = rec.p.tr_mul(&f_d);
                let ev = e3.cross(&cv) * kk;
                let wm = cu * hh + rec.up.cross(&cu) * kk + ev;
                let wp = cu * hh - rec.um.cross(&cu) * kk - ev;
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        w.g[base + comp * SPATIAL_MODES + k] -= pm[k] * wm[comp] + pp[k] * wp[comp];
                    }
                }
                // The local second derivatives (in the link's start frame): of `Jᵀ w` and
                // `Dᵀ f` in Ω_u (`mu`), of `Dᵀ f` in Ω_v (`gv = lfᵀ`), of `Jᵀ f` in Ω_u (`lf`).
                let wl = rec.rot0.tr_mul(&m_d);
                let fl = rec.rot0.tr_mul(&f_d);
                let (om, ov) = (rec.om, rec.ov);
                let k = coefficients(&om);
                let (b2, c2) = second_coefficients(&om, &k);
                let ph = hat(&om);
                let jt_of = |x: &Vector3<T>| {
                    let px = om.cross(x);
                    (om.cross(&px) * k.c1 - px * k.b1) * om.transpose() + hat(x) * k.b
                        - (ph * hat(x) + hat(&px)) * k.c
                };
                let lw = jt_of(&wl);
                let lf = jt_of(&fl);
                let gv = lf.transpose();
                // E = ∇²φ of φ(ω) = f · J(ω) v (symmetric).
                let nv = ov.cross(&fl);
                let alpha = om.dot(&nv);
                let (wf, wvd, fv) = (om.dot(&fl), om.dot(&ov), fl.dot(&ov));
                let beta = wvd * wf - om.norm_squared() * fv;
                let gb = ov * wf + fl * wvd - om * (fv * c::<T>(2.0));
                let two = c::<T>(2.0);
                let e = om * om.transpose() * (b2 * alpha + c2 * beta)
                    + (om * nv.transpose() + nv * om.transpose()) * k.b1
                    + Matrix3::identity() * (k.b1 * alpha + k.c1 * beta)
                    + (om * gb.transpose() + gb * om.transpose()) * k.c1
                    + (ov * fl.transpose() + fl * ov.transpose()
                        - Matrix3::identity() * (fv * two))
                        * k.c;
                let mu = lw + e;
                // Each link's rows take `Φ₋ᵀ w₋ + Φ₊ᵀ w₊` with `w± = B±ᵀ c_u ± k [e₃]ₓ c_v`
                // (`B₋ᵀ = h/2 + k [u₊]ₓ`, `B₊ᵀ = h/2 − k [u₋]ₓ`); folded into 3 × 3 matrices
                // so that a column costs six products: `w± = T± δθ + R± δr₁ − K± δs_b`.
                let pt = rec.p.transpose();
                let qt = rec.q.transpose();
                let e3k = hat(&e3) * kk;
                let eye = Matrix3::identity() * hh;
                let bm = eye + hat(&rec.up) * kk;
                let bp = eye - hat(&rec.um) * kk;
                let (km, kp) = (bm * pt, bp * pt);
                let (lm, lp) = (bm * qt + e3k * pt, bp * qt - e3k * pt);
                let (mh, fh) = (hat(&m_d), hat(&f_d));
                let (tm, tp) = (km * mh + lm * fh, kp * mh + lp * fh);
                let (rm, rp) = (km * fh, kp * fh);
                // The own columns: δΩ_u, δΩ_v per unit coefficient, the local second
                // derivatives' share of `w±`, and the commutator's own `(δA_u)ᵀ c_u`.
                // Everything of column (comp, m) is `P₋ₘ x₋ + P₊ₘ x₊` of per-component vectors:
                // δΩ_u = P₋ₘ B₋e + P₊ₘ B₊e, δΩ_v = −k (P₋ₘ − P₊ₘ) e₃ × e.
                // Per own column: δθ₁'s and δr₁'s own parts, and the `w±` shares.
                let mut own = [[Vector3::zeros(); 4]; SPATIAL_DOF_PER_SECTION];
                for comp in 0..3 {
                    let ec = Vector3::ith(comp, T::one());
                    let b_m = ec * hh - rec.up.cross(&ec) * kk;
                    let b_p = ec * hh + rec.um.cross(&ec) * kk;
                    let ve = e3.cross(&ec) * kk;
                    let ex = cu.cross(&ec) * kk;
                    // The local second derivatives applied to (δΩ_u, δΩ_v) at P₋ = 1 and at
                    // P₊ = 1: `vu = μ δΩ_u + G δΩ_v`, `vv = L_f δΩ_u`.
                    let gve = gv * ve;
                    let (vu_m, vu_p) = (mu * b_m - gve, mu * b_p + gve);
                    let (vv_m, vv_p) = (e3k * (lf * b_m), e3k * (lf * b_p));
                    let basis = [
                        (rec.p * b_m, rec.p * b_p),
                        (rec.q * b_m - rec.p * ve, rec.q * b_p + rec.p * ve),
                        (bm * vu_m + vv_m, bm * vu_p + vv_p - ex),
                        (bp * vu_m - vv_m + ex, bp * vu_p - vv_p),
                    ];
                    for m in 0..SPATIAL_MODES {
                        let l = comp * SPATIAL_MODES + m;
                        for (o, (x_m, x_p)) in own[l].iter_mut().zip(&basis) {
                            *o = x_m * pm[m] + x_p * pp[m];
                        }
                    }
                }
                // δr₁ = δr₀ + δθ₀ × (r₁ − r₀) + P δΩ_v + Q δΩ_u; δθ₁ = δθ₀ + P δΩ_u.
                // Only the own columns: the rows' earlier-section columns are the transpose
                // of the earlier rows' later-section columns (the Hessian is symmetric), which
                // come whole from the totals' term at the end.
                let dr = rec.r1 - rec.r0;
                for j in base..na {
                    let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                    let [dt, dr_own, mut wm, mut wp] = own[j - base];
                    let jr =
                        Vector3::new(w.jr[0][j], w.jr[1][j], w.jr[2][j]) + jt.cross(&dr) + dr_own;
                    let ab = Vector3::new(w.a_b[0][j], w.a_b[1][j], w.a_b[2][j]);
                    for a in 0..3 {
                        w.jt[a][j] += dt[a];
                    }
                    for a in 0..3 {
                        w.jr[a][j] = jr[a];
                    }
                    wm += tm * jt + rm * jr - km * ab;
                    wp += tp * jt + rp * jr - kp * ab;
                    for comp in 0..3 {
                        for k in 0..SPATIAL_MODES {
                            w.h[base + comp * SPATIAL_MODES + k][j] -=
                                pm[k] * wm[comp] + pp[k] * wp[comp];
                        }
                    }
                }
                // The distal moment's dependence on the totals: c_u ∋ Pᵀ S.
                for comp in 0..3 {
                    for k in 0..SPATIAL_MODES {
                        for a in 0..3 {
                            w.csum[base + comp * SPATIAL_MODES + k][a] +=
                                pm[k] * km[(comp, a)] + pp[k] * kp[(comp, a)];
                        }
                    }
                }
                let t = rec.t1;
                let (f, d) = if link + 1 < SPATIAL_LINKS {
                    (weight, zero)
                } else {
                    (weight * half, -sixth)
                };
                load(w, base, na, f, t, d);
                f_sec += f;
                m_sec += hat(&f) * hat(&(rec.r1 + t * d - r_s));
            }
            let last = w.links[i * SPATIAL_LINKS + SPATIAL_LINKS - 1];
            let t = last.t1;
            let f = g * s.plate_mass_kg;
            load(w, base, na, f, t, s.plate_length_m * half);
            f_sec += f;
            m_sec += hat(&f) * hat(&(last.r1 + t * (s.plate_length_m * half) - r_s));
            if s.plate_length_m > zero {
                for j in base..na {
                    let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                    let v = t.cross(&jt) * s.plate_length_m;
                    for a in 0..3 {
                        w.jr[a][j] -= v[a];
                    }
                }
            }
            // The earlier sections' columns across the whole section at once.
            let span = last.r1 + t * s.plate_length_m - r_s;
            for j in 0..base {
                let jt = Vector3::new(w.jt[0][j], w.jt[1][j], w.jt[2][j]);
                let jr = Vector3::new(w.jr[0][j], w.jr[1][j], w.jr[2][j]);
                let v = f_sec.cross(&jr) - m_sec * jt;
                let r = jr + jt.cross(&span);
                for a in 0..3 {
                    w.a_b[a][j] -= v[a];
                    w.jr[a][j] = r[a];
                }
            }
        }
        let tip_f = g * robot.payload_kg + robot.tip_force_n * lam;
        load(w, 0, n, tip_f, Vector3::zeros(), zero);
        // The part of every link's distal moment derivative that needs all loads, on and
        // above the diagonal blocks; the blocks below are their transposes.
        for a in 0..n {
            let sec = a / SPATIAL_DOF_PER_SECTION;
            for b in sec * SPATIAL_DOF_PER_SECTION..n {
                let mut acc = zero;
                for k in 0..3 {
                    acc += w.csum[a][k] * w.a_b[k][b];
                }
                w.h[a][b] -= acc;
            }
        }
        for a in SPATIAL_DOF_PER_SECTION..n {
            let sec = a / SPATIAL_DOF_PER_SECTION;
            for b in 0..sec * SPATIAL_DOF_PER_SECTION {
                w.h[a][b] = w.h[b][a];
            }
        }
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
        }
        // The links stored by the residual just evaluated at this point (Newton refreshes the
        // tangent where it has the residual), else a kinematics pass for them.
        let (f, s) = match w.totals {
            Some((tq, tl, f, s)) if tangent && tl == lam && tq[..n] == q[..n] => (f, s),
            _ => {
                let (f, s, _) = self.kinematics(q, lam, w, None);
                w.totals = Some((*q, lam, f, s));
                (f, s)
            }
        };
        if tangent {
            self.tangent_links(lam, f, s, w);
        } else {
            self.residual_links(f, s, w);
        }
        for (i, s) in self.robot.sections().iter().enumerate() {
            let k = w.k[i];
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
            k: [Vector3::zeros(); MAX_SPATIAL_SECTIONS],
            k_last: [Vector3::zeros(); MAX_SPATIAL_SECTIONS],
            g: [zero; D],
            h: [[zero; D]; D],
            csum: [[zero; 3]; D],
            a_b: [[zero; D]; 3],
            jt: [[zero; D]; 3],
            jr: [[zero; D]; 3],
            links: [LinkRec {
                rot0: Matrix3::zeros(),
                p: Matrix3::zeros(),
                q: Matrix3::zeros(),
                r0: Vector3::zeros(),
                r1: Vector3::zeros(),
                rot1: Matrix3::zeros(),
                t1: Vector3::zeros(),
                om: Vector3::zeros(),
                ov: Vector3::zeros(),
                um: Vector3::zeros(),
                up: Vector3::zeros(),
                f_b: Vector3::zeros(),
                s_b: Vector3::zeros(),
            }; LINKS],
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
        let k = self.robot.stiffness_at(pressures_kpa)?;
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
        w.k = k;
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
        let kk = self.robot.stiffness_at(pressures_kpa)?;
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
            let k = kk[i];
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

    /// `Σ f · p` over the dead loads at full load.
    fn load_potential(&self, q: &[T; D]) -> T {
        let mut w = Self::work();
        self.kinematics(q, T::one(), &mut w, None).2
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
        let kq = |i: usize, s: &SpatialSection<T>| {
            w.k[i][0].min(w.k[i][2]) * s.length_m / c((2 * SPATIAL_MODES - 1) as f64)
        };
        let sections = self.robot.sections();
        let kmin = sections
            .iter()
            .enumerate()
            .fold(kq(0, &sections[0]), |a, (i, s)| a.min(kq(i, s)));
        let small = |r: T, q: &[T; D]| r <= tol * kmin * (T::one() + norm(q));
        // A warm start (from the last equilibrium) refreshes a slowly contracting tangent
        // early; the load path keeps it for the next load step.
        let warm = start.is_some();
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
            if warm && !fresh && r1 > r0 * c(CHORD_REFRESH) {
                // Kept, but contracting slowly: the next step refreshes the tangent here.
                w.lu_valid = false;
            }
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
        w.k_last = w.k;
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
        match w.totals {
            // The links at `q` are stored (Newton's last residual or the tangent was there):
            // the backbone is theirs, no pass needed.
            Some((tq, tl, _, _)) if tl == T::one() && tq[..n] == q[..n] => {
                self.backbone(w, &mut sol)
            }
            _ => {
                let (f, s, _) = self.kinematics(&q, T::one(), w, Some(&mut sol));
                w.totals = Some((q, T::one(), f, s));
            }
        }
        sol
    }

    /// The backbone of [`Model::kinematics`] from its stored links (same nodes, same numbers).
    fn backbone(&self, w: &Work<T>, sol: &mut SpatialSolution<T>) {
        let robot = &self.robot;
        let mut push = |r: Vector3<T>, rot: Matrix3<T>| {
            sol.nodes[sol.node_count] = SpatialPose {
                position_m: r,
                rotation: rot,
            };
            sol.node_count += 1;
        };
        let (mut r, mut rot) = (robot.base_position_m, robot.base_rotation);
        push(r, rot);
        r += rot * Vector3::z() * robot.base_offset_m;
        push(r, rot);
        for (i, s) in robot.sections().iter().enumerate() {
            for rec in &w.links[i * SPATIAL_LINKS..(i + 1) * SPATIAL_LINKS] {
                (r, rot) = (rec.r1, rec.rot1);
                push(r, rot);
            }
            if s.plate_length_m > T::zero() {
                r += rot * Vector3::z() * s.plate_length_m;
                push(r, rot);
            }
        }
        sol.tip = SpatialPose {
            position_m: r,
            rotation: rot,
        };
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
    // Row-wise dot products over contiguous rows (`L` below the diagonal, `Lᵀ` above it,
    // written by `ldl_factor`): the same operations in the same order as the column-wise
    // sweeps, so the same bits, without strided loads or bounds checks.
    let a = &w.lu;
    for i in 1..n {
        let (done, rest) = b.split_at_mut(i);
        rest[0] = a[i][..i]
            .iter()
            .zip(done.iter())
            .fold(rest[0], |s, (l, x)| s - *l * *x);
    }
    for k in 0..n {
        b[k] /= a[k][k];
    }
    for k in (0..n).rev() {
        let (head, done) = b.split_at_mut(k + 1);
        head[k] = a[k][k + 1..n]
            .iter()
            .zip(done[..n - k - 1].iter())
            .fold(head[k], |s, (l, x)| s - *l * *x);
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
    // Only the lower triangle is updated: half the work (`L` is mirrored above for the solves).
    let mut colk = [T::zero(); D];
    for k in 0..n {
        let d = a[k][k];
        if d == T::zero() || !d.is_finite() {
            return None;
        }
        if d < T::zero() {
            negative += 1;
        }
        for i in k + 1..n {
            colk[i] = a[i][k];
        }
        for i in k + 1..n {
            let f = colk[i] / d;
            if f != T::zero() {
                for (x, c) in a[i][k + 1..i + 1].iter_mut().zip(&colk[k + 1..i + 1]) {
                    *x -= f * *c;
                }
            }
            a[i][k] = f;
            // `Lᵀ` too (the upper triangle is not read again here): `factor_solve`'s back
            // substitution then reads rows.
            a[k][i] = f;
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
    /// `Q(q, p) = K(p) q − f(p) − Q_loads(q) = 0`: `∂q/∂p = H⁻¹ (B − K' q)`, with `H` the
    /// tangent factorised at the equilibrium, `B = ∂f/∂p` (chambers load only the `P₀`
    /// modes, with `l · τ'(p) (sin α, −cos α, 0)` per kPa, `τ'` the torque curve's slope
    /// `1000 (S + 2Qp + 3Cp²)` at the equilibrium's pressures: `1000 S` for linear
    /// chambers) and `K' = ∂K/∂p` (0 unless EI depends on the pressures); then
    /// `J_tip ∂q/∂p`.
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
        let q = self.last.as_ref()?;
        // `J_tip H⁻¹ e` for a load vector `e`, the tip's six rows.
        let tip_rows = |dq: &mut [T; D]| {
            factor_solve(w, dq, n);
            let mut out = [[zero; 3]; 2];
            for a in 0..3 {
                for k in 0..n {
                    out[0][a] += w.jr[a][k] * dq[k];
                    out[1][a] += w.jt[a][k] * dq[k];
                }
            }
            out
        };
        for (i, s) in self.model.robot.sections().iter().enumerate() {
            if s.ei_per_kpa_n_m2 == zero && s.chambers > 2 {
                // Constant EI: every chamber loads the section's `x` and `y` `P₀` modes
                // only, so its column is `τ' l (sin α J_x − cos α J_y)` of the two responses
                // (two solves for the section's chambers, not one each).
                let mut ex = [zero; D];
                ex[col(i, 0, 0)] = T::one();
                let jx = tip_rows(&mut ex);
                let mut ey = [zero; D];
                ey[col(i, 1, 0)] = T::one();
                let jy = tip_rows(&mut ey);
                for ch in &s.chamber[..s.chambers] {
                    let tau = ch.slope_n_m_per_kpa(self.last_pressures_kpa[j]) * s.length_m;
                    let (sx, sy) = (ch.angle_rad.sin() * tau, -ch.angle_rad.cos() * tau);
                    for a in 0..3 {
                        let dr = jx[0][a] * sx + jy[0][a] * sy;
                        let dt = jx[1][a] * sx + jy[1][a] * sy;
                        if !(dr.is_finite() && dt.is_finite()) {
                            return None;
                        }
                        out.position_m_kpa[a][j] = dr;
                        out.rotation_rad_kpa[a][j] = dt;
                    }
                    j += 1;
                }
                continue;
            }
            for ch in &s.chamber[..s.chambers] {
                let tau = ch.slope_n_m_per_kpa(self.last_pressures_kpa[j]) * s.length_m;
                let mut dq = [zero; D];
                dq[col(i, 0, 0)] = ch.angle_rad.sin() * tau;
                dq[col(i, 1, 0)] = -ch.angle_rad.cos() * tau;
                if s.ei_per_kpa_n_m2 != zero {
                    // Pressure-dependent EI: `∂(K q)/∂pⱼ = K' q` on all the section's modes,
                    // `K' = k (1, 1, GJ/EI)` (`SpatialRobot::stiffness`).
                    let k = s.ei_per_kpa_n_m2;
                    let dk = [k, k, s.gj_n_m2 / s.ei_n_m2 * k];
                    for (comp, d) in dk.iter().enumerate() {
                        for m in 0..SPATIAL_MODES {
                            let idx = col(i, comp, m);
                            dq[idx] -= *d * s.length_m / c::<T>((2 * m + 1) as f64) * q[idx];
                        }
                    }
                }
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
