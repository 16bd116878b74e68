//! One evaluation of the fit at a parameter vector: every kept pose solved (warm from its
//! last accepted equilibrium, one pose per thread), its marker predictions, residuals and,
//! when asked, their derivatives in the solver's unknowns.
//!
//! A pose's derivative column for a robot parameter θ is `∂marker/∂q · dq/dθ + ∂marker/∂θ`
//! with `dq/dθ = −K⁻¹ ∂R/∂θ` ([`ancf_core::EquilibriumTangent`]); `∂R/∂θ` is a difference
//! quotient of the residual at the equilibrium's free nodes between robots that differ in θ
//! only ([`ancf_core::Solver::residual`]). It is exact up to rounding for the parameters the residual
//! is affine in (EI, density, chamber coefficients and curve terms, plate masses, EI(P); a
//! step of 1 % of the value) and second-order for the base angle (1e-5 rad) and the plate
//! lengths (1e-6 of the section's length; error ~1e-8 relative). Where the step would leave
//! the parameter's bound (a plate or density at 0) the quotient is one-sided: two points for
//! an affine parameter (still exact), three for a plate length (`(−3R₀ + 4R₁ − R₂)/2h`, still
//! second order). `∂marker/∂θ` is non-zero for a plate length only: a marker sits on the
//! plate's distal face, `d` along the tangent from the section's last node. The frame moves
//! only the predictions, so its columns are analytic.

use ancf_core::nalgebra::{Matrix2, Vector2, Vector4};
use ancf_core::{Load, Robot};

use super::data::{Attachment, Marker, Pose};
use super::params::{apply, Frame, Param, Target};
use crate::model::{ModelSolver, Sol, N};

/// Everything an evaluation needs that does not change during a fit.
pub struct Problem<'a> {
    /// The start robot.
    pub robot: Robot<f64>,
    /// The start frame.
    pub frame: Frame,
    /// The parameters fitted.
    pub params: &'a [Param],
    /// The markers of the data.
    pub markers: &'a [Marker],
    /// Threads to use (at least 1).
    pub threads: usize,
}

/// One pose at one parameter vector.
#[derive(Clone, Debug)]
pub struct PoseEval {
    /// Its equilibrium.
    pub sol: Sol,
    /// Residual rows (prediction − measurement, m; a tip angle row is scaled by the robot's
    /// length so that all rows are lengths).
    pub rows: Vec<f64>,
    /// Which observation each pair of rows belongs to (`usize::MAX`: the tip angle).
    pub groups: Vec<(usize, usize)>,
    /// Predicted marker positions in the mocap frame, per observation, m.
    pub predicted: Vec<[f64; 2]>,
    /// `∂rows/∂u`, row-major (`rows.len() × params`); empty when not asked for.
    pub jacobian: Vec<f64>,
}

/// The solver for each pose's base angle and, for derivatives, the pair of perturbed robots
/// and solvers of each robot parameter.
struct Solvers {
    nominal: Box<ModelSolver>,
    robot: Robot<f64>,
    perturbed: Vec<Option<Perturbed>>,
}

/// A difference stencil of the residual in one parameter: `∂R/∂θ ≈ Σ w_k R(θ + h_k)`, one
/// robot and solver per point.
struct Perturbed {
    points: Vec<(Robot<f64>, Box<ModelSolver>, f64)>,
}

/// The robot a pose is solved with: the fitted one, with the pose's own base angle moved by
/// the fitted change of the mounting angle.
fn pose_robot(robot: &Robot<f64>, start: &Robot<f64>, pose: &Pose) -> Option<Robot<f64>> {
    match pose.base_angle_rad {
        None => Some(*robot),
        Some(a) => robot
            .with_base_angle_rad(a + robot.base().angle_rad - start.base().angle_rad)
            .ok(),
    }
}

fn solvers(
    problem: &Problem<'_>,
    robot: &Robot<f64>,
    values: &[f64],
    frame: &Frame,
    pose: &Pose,
    derivatives: bool,
) -> Result<Solvers, String> {
    // Built once per distinct pose base angle and evaluation, shared by the threads.
    let r = pose_robot(robot, &problem.robot, pose).ok_or("the base angle is not finite")?;
    let nominal = Box::new(ModelSolver::new(&r).map_err(|e| e.to_string())?);
    let mut perturbed = Vec::new();
    if derivatives {
        for (k, p) in problem.params.iter().enumerate() {
            if !p.target.moves_robot() {
                perturbed.push(None);
                continue;
            }
            let v = values[k];
            let h = p.difference_step(v, &problem.robot);
            let at = |d: f64, w: f64| -> Result<(Robot<f64>, Box<ModelSolver>, f64), String> {
                let mut vs = values.to_vec();
                vs[k] = v + d;
                let (rb, _) =
                    apply(problem.params, &vs, &problem.robot, frame).map_err(|e| e.message)?;
                let rb = pose_robot(&rb, &problem.robot, pose).ok_or("bad base angle")?;
                let s = ModelSolver::new(&rb).map_err(|e| e.to_string())?;
                Ok((rb, Box::new(s), w))
            };
            // At a bound (or where the robot's own check refuses the step down: a curve at
            // the edge of monotone) the quotient looks forward only (exact for an affine
            // parameter, second order with three points for a plate length).
            let down = if v - h >= p.lower {
                at(-h, -0.5 / h).ok()
            } else {
                None
            };
            let points = match down {
                Some(minus) => vec![at(h, 0.5 / h)?, minus],
                None if p.target.affine() => vec![at(h, 1.0 / h)?, at(0.0, -1.0 / h)?],
                None => vec![at(0.0, -1.5 / h)?, at(h, 2.0 / h)?, at(2.0 * h, -0.5 / h)?],
            };
            perturbed.push(Some(Perturbed { points }));
        }
    }
    Ok(Solvers {
        nominal,
        robot: r,
        perturbed,
    })
}

/// The load of a pose on a robot (pressures through its chamber coefficients).
fn load(robot: &Robot<f64>, pose: &Pose) -> Result<Load<f64>, String> {
    Ok(robot
        .load_from_pressures_pa(&pose.pressures_pa)
        .map_err(|e| e.to_string())?
        .with_payload_kg(pose.payload_kg))
}

/// The equilibrium of a pose: plain Newton from its previous equilibrium when that lands on
/// a stable state close by, else the cold solve along the load path, which must not snap.
pub fn solve_pose(
    solver: &ModelSolver,
    load: &Load<f64>,
    prev: Option<&Sol>,
) -> Result<Sol, String> {
    let length = solver.robot().length_m();
    if let Some(p) = prev {
        if let Ok(s) = solver.solve_newton_from(&p.config, load) {
            let moved = s
                .config
                .nodes()
                .iter()
                .zip(p.config.nodes())
                .map(|(a, b)| (a.fixed_rows::<2>(0) - b.fixed_rows::<2>(0)).norm())
                .fold(0.0, f64::max);
            if s.stable && moved < 0.05 * length {
                return Ok(s);
            }
        }
    }
    let s = solver.solve(load).map_err(|e| e.to_string())?;
    if s.snap_throughs > 0 {
        return Err("the load path snaps through to another equilibrium".into());
    }
    if !s.stable {
        return Err("the equilibrium is not stable".into());
    }
    Ok(s)
}

/// The node index a marker is attached to.
fn node_of(robot: &Robot<f64>, m: &Marker) -> usize {
    let s = robot.sections();
    match m.attachment {
        Attachment::Tip => robot.node_count() - 1,
        Attachment::SectionEnd(k) => s[..k].iter().map(|s| s.elements).sum(),
    }
}

/// The section (0-based) whose end a marker sits at: its plate carries the marker.
fn section_of(robot: &Robot<f64>, m: &Marker) -> usize {
    match m.attachment {
        Attachment::Tip => robot.sections().len() - 1,
        Attachment::SectionEnd(k) => k - 1,
    }
}

/// A marker's position in the robot frame, its derivative by its node's `[x, y, x', y']`,
/// and the unit tangent there (the derivative by the plate length `plate_m`: the marker sits
/// on the plate's distal face, `plate_m` along the tangent from the node).
fn marker_point(
    m: &Marker,
    node: &Vector4<f64>,
    plate_m: f64,
) -> (Vector2<f64>, [Vector2<f64>; 4], Vector2<f64>) {
    let r = Vector2::new(node[0], node[1]);
    let d = Vector2::new(node[2], node[3]);
    let len = d.norm();
    let u = d / len;
    let rot = Matrix2::new(0.0, -1.0, 1.0, 0.0);
    let n = rot * u;
    let along = plate_m + m.tangent_m;
    let p = r + u * along + n * m.normal_m;
    // ∂u/∂d = (I − u uᵀ)/|d|; ∂p/∂d = (t I + n_off R90) ∂u/∂d.
    let du = (Matrix2::identity() - u * u.transpose()) / len;
    let dp = (Matrix2::identity() * along + rot * m.normal_m) * du;
    (
        p,
        [
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, 1.0),
            dp.column(0).into(),
            dp.column(1).into(),
        ],
        u,
    )
}

/// One residual row's linearisation.
struct Row {
    /// The node it depends on.
    node: usize,
    /// `∂row/∂node`.
    g: [f64; 4],
    /// The marker in the robot frame (for the frame rotation's column).
    point: Vector2<f64>,
    /// 0, 1: the marker's x, y; 2: the tip angle.
    axis: usize,
    /// The section whose plate carries the marker, and `∂row/∂(plate length)`.
    plate: Option<(usize, f64)>,
}

/// Wraps an angle difference into (−π, π].
fn wrap(a: f64) -> f64 {
    let t = core::f64::consts::TAU;
    a - t * ((a + core::f64::consts::PI) / t).floor()
}

impl Problem<'_> {
    /// Evaluates one pose at SI values `values`.
    fn pose(
        &self,
        sv: &Solvers,
        frame: &Frame,
        u: &[f64],
        pose: &Pose,
        prev: Option<&Sol>,
        derivatives: bool,
    ) -> Result<PoseEval, String> {
        let ld = load(&sv.robot, pose)?;
        let sol = solve_pose(&sv.nominal, &ld, prev)?;
        let (sf, cf) = frame.angle_deg.to_radians().sin_cos();
        let rf = Matrix2::new(cf, -sf, sf, cf);
        let drf = Matrix2::new(-sf, -cf, cf, -sf);
        let t = Vector2::new(frame.x_m, frame.y_m);
        let length = sv.robot.length_m();
        let nodes = sol.config.nodes();
        let mut rows = Vec::new();
        let mut groups = Vec::new();
        let mut predicted = Vec::new();
        // Per row: the node it depends on and ∂row/∂node, the robot-frame point, the axis,
        // and the plate it sits on with ∂row/∂(plate length).
        let mut lin: Vec<Row> = Vec::new();
        for o in &pose.observations {
            let m = &self.markers[o.marker];
            let node = node_of(&sv.robot, m);
            let sec = section_of(&sv.robot, m);
            let plate = sv.robot.sections()[sec].plate_length_m;
            let (p, dp, unit) = marker_point(m, &nodes[node], plate);
            let pm = rf * p + t;
            predicted.push([pm.x, pm.y]);
            groups.push((rows.len(), 2));
            for axis in 0..2 {
                rows.push(pm[axis] - o.xy_m[axis]);
                let mut g = [0.0; 4];
                for (c, d) in dp.iter().enumerate() {
                    g[c] = (rf * d)[axis];
                }
                lin.push(Row {
                    node,
                    g,
                    point: p,
                    axis,
                    plate: Some((sec, (rf * unit)[axis])),
                });
            }
        }
        if let Some(measured) = pose.tip_angle_rad {
            let tip = nodes[nodes.len() - 1];
            let a = tip[3].atan2(tip[2]) + frame.angle_deg.to_radians();
            groups.push((rows.len(), 1));
            rows.push(length * wrap(a - measured));
            let r2 = tip[2] * tip[2] + tip[3] * tip[3];
            let g = [0.0, 0.0, -length * tip[3] / r2, length * tip[2] / r2];
            lin.push(Row {
                node: nodes.len() - 1,
                g,
                point: Vector2::zeros(),
                axis: 2,
                plate: None,
            });
        }
        let p = self.params.len();
        let mut jacobian = Vec::new();
        if derivatives {
            jacobian = vec![0.0; rows.len() * p];
            let tangent = sv
                .nominal
                .equilibrium_tangent(&sol)
                .map_err(|e| e.to_string())?;
            let free = tangent.free_nodes();
            let mut acc = [Vector4::zeros(); N];
            let mut r = [Vector4::zeros(); N];
            for (j, param) in self.params.iter().enumerate() {
                let dtheta = param.derivative(u[j]);
                if let Some(pt) = &sv.perturbed[j] {
                    acc[..free].fill(Vector4::zeros());
                    for (rb, solver, w) in &pt.points {
                        let l = load(rb, pose)?;
                        solver
                            .residual(&sol.config, &l, &mut r[..free])
                            .map_err(|e| e.to_string())?;
                        for (a, b) in acc.iter_mut().zip(&r).take(free) {
                            *a += b * *w;
                        }
                    }
                    // dq/dθ = −K⁻¹ ∂R/∂θ: the sign goes in with the right-hand side.
                    for a in acc.iter_mut().take(free) {
                        *a = -*a;
                    }
                    tangent.solve_in_place(&mut acc[..free]);
                    for (row, l) in lin.iter().enumerate() {
                        let dq = acc[l.node - 1];
                        let mut v: f64 = (0..4).map(|c| l.g[c] * dq[c]).sum();
                        if let (Target::PlateLength(i), Some((sec, du))) = (param.target, l.plate) {
                            if i == sec {
                                v += du;
                            }
                        }
                        jacobian[row * p + j] = v * dtheta;
                    }
                } else {
                    for (row, l) in lin.iter().enumerate() {
                        let v = match (param.target, l.axis) {
                            (Target::FrameX, 0) | (Target::FrameY, 1) => 1.0,
                            (Target::FrameAngle, 2) => length,
                            (Target::FrameAngle, a) => (drf * l.point)[a],
                            _ => 0.0,
                        };
                        jacobian[row * p + j] = v * dtheta;
                    }
                }
            }
        }
        Ok(PoseEval {
            sol,
            rows,
            groups,
            predicted,
            jacobian,
        })
    }

    /// Evaluates every pose at the unknowns `u`, poses split over the threads in contiguous
    /// blocks (each pose's result depends only on it and its `prev`, so any thread count
    /// gives the same numbers). The first failing pose's index and reason is the error.
    pub fn evaluate(
        &self,
        u: &[f64],
        poses: &[&Pose],
        prev: &[Option<Sol>],
        derivatives: bool,
    ) -> Result<Vec<PoseEval>, (usize, String)> {
        let values: Vec<f64> = self
            .params
            .iter()
            .zip(u)
            .map(|(p, &u)| p.value(u))
            .collect();
        let (robot, frame) =
            apply(self.params, &values, &self.robot, &self.frame).map_err(|e| (0, e.message))?;
        // One set of solvers per distinct pose base angle (most data sets have one).
        let mut sets: Vec<(Option<u64>, Solvers)> = Vec::new();
        let mut set_of = Vec::with_capacity(poses.len());
        for (i, pose) in poses.iter().enumerate() {
            let key = pose.base_angle_rad.map(f64::to_bits);
            let k = match sets.iter().position(|(k, _)| *k == key) {
                Some(k) => k,
                None => {
                    let sv = solvers(self, &robot, &values, &frame, pose, derivatives)
                        .map_err(|e| (i, e))?;
                    sets.push((key, sv));
                    sets.len() - 1
                }
            };
            set_of.push(k);
        }
        let n = poses.len();
        let threads = self.threads.clamp(1, n.max(1));
        let chunk = n.div_ceil(threads).max(1);
        let mut out: Vec<Option<Result<PoseEval, String>>> = (0..n).map(|_| None).collect();
        std::thread::scope(|scope| {
            for (block, slots) in out.chunks_mut(chunk).enumerate() {
                let (sets, set_of, frame) = (&sets, &set_of, &frame);
                scope.spawn(move || {
                    for (k, slot) in slots.iter_mut().enumerate() {
                        let i = block * chunk + k;
                        let sv = &sets[set_of[i]].1;
                        *slot =
                            Some(self.pose(sv, frame, u, poses[i], prev[i].as_ref(), derivatives));
                    }
                });
            }
        });
        let mut evals = Vec::with_capacity(n);
        for (i, r) in out.into_iter().enumerate() {
            match r {
                Some(Ok(e)) => evals.push(e),
                Some(Err(e)) => return Err((i, e)),
                None => return Err((i, "not evaluated".into())),
            }
        }
        Ok(evals)
    }
}
