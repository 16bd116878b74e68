//! Analytic derivatives against independent checks: central finite differences of the energy
//! (element and assembled), rigid-body invariances, the global force and moment balance at the
//! clamp, and the closed-form circular arcs of a weightless robot.
//!
//! Run with `cargo test --release --test derivatives`.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use ancf_core::element::{ElementParams, ElementTables};
use ancf_core::{Base, Config, Load, Robot, Section, Solver, DEFAULT_EA_FACTOR};
use nalgebra::{DMatrix, SMatrix, SVector, Vector4};

use common::{dense, gradient_of, with_coord, Rng};

/// Relative step of the central differences (of the coordinate's natural scale).
const FD_STEP: f64 = 1e-6;
/// Tolerance of a finite-difference comparison, relative to the largest entry compared.
const FD_TOL: f64 = 1e-6;

fn amax<'a>(it: impl IntoIterator<Item = &'a f64>) -> f64 {
    it.into_iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

// ---------------------------------------------------------------------------------------------
// (a), (b): one element
// ---------------------------------------------------------------------------------------------

fn element_params() -> Vec<ElementParams<f64>> {
    let mut out = Vec::new();
    for &(l, ei, ea) in &[
        // The paper robot's element (default EA rule), a short stiff one, a long soft one.
        (0.0382, 0.0231, None),
        (0.01, 0.05, Some(2.0e4)),
        (0.2, 0.0184, None),
        // So soft that the weight dominates the gradient: checks the gravity terms closely.
        (0.0382, 1e-6, Some(1e-3)),
    ] {
        out.push(ElementParams {
            length_m: l,
            ei_n_m2: ei,
            ea_n: ea.unwrap_or(DEFAULT_EA_FACTOR * ei / (l * l)),
            weight_n_m: 0.5 * 9.81,
        });
    }
    out
}

/// Element states away from equilibrium: explicit stretched, compressed, bent and rotated
/// ones, then random ones mixing all of that.
fn element_states(l: f64, rng: &mut Rng) -> Vec<(Vector4<f64>, Vector4<f64>)> {
    // (chord angle, chord stretch, end-gradient rotations a/b, gradient magnitudes a/b)
    let mut specs: Vec<[f64; 6]> = vec![
        [0.0, 1.2, 0.0, 0.0, 1.2, 1.2],       // stretched 20 %
        [0.0, 0.8, 0.0, 0.0, 0.8, 0.8],       // compressed 20 %
        [0.0, 0.97, 0.4, -0.4, 1.0, 1.0],     // bent into an arc
        [2.1, 1.03, 0.2, 0.1, 1.0, 1.02],     // rotated, slightly bent and stretched
        [-2.7, 1.05, -0.6, 0.9, 0.9, 1.15],   // rotated, S-bent, stretched
        [FRAC_PI_2, 0.9, 1.0, 1.0, 1.1, 0.7], // vertical, kinked
    ];
    for _ in 0..24 {
        specs.push([
            rng.range(-PI, PI),
            rng.range(0.7, 1.3),
            rng.range(-1.2, 1.2),
            rng.range(-1.2, 1.2),
            rng.range(0.7, 1.3),
            rng.range(0.7, 1.3),
        ]);
    }
    specs
        .iter()
        .map(|&[phi, stretch, ra, rb, ma, mb]| {
            // Node positions up to a few element lengths from the origin, as in a robot.
            let (ox, oy) = (rng.range(-5.0, 5.0) * l, rng.range(-5.0, 5.0) * l);
            let (cx, cy) = (l * stretch * phi.cos(), l * stretch * phi.sin());
            (
                Vector4::new(ox, oy, ma * (phi + ra).cos(), ma * (phi + ra).sin()),
                Vector4::new(
                    ox + cx,
                    oy + cy,
                    mb * (phi + rb).cos(),
                    mb * (phi + rb).sin(),
                ),
            )
        })
        .collect()
}

fn split8(e: &SVector<f64, 8>) -> (Vector4<f64>, Vector4<f64>) {
    (
        Vector4::new(e[0], e[1], e[2], e[3]),
        Vector4::new(e[4], e[5], e[6], e[7]),
    )
}

fn join8(qa: &Vector4<f64>, qb: &Vector4<f64>) -> SVector<f64, 8> {
    SVector::<f64, 8>::from_iterator(qa.iter().chain(qb.iter()).copied())
}

/// Natural scale of element coordinate `i`: the element length for positions, 1 for gradients.
fn element_scale(i: usize, l: f64) -> f64 {
    if i % 4 < 2 {
        l
    } else {
        1.0
    }
}

#[test]
fn element_gradient_and_hessian_match_finite_differences() {
    let mut rng = Rng::new(1);
    let mut cases = 0;
    for p in element_params() {
        let t = ElementTables::new(&p);
        let l = p.length_m;
        for (qa, qb) in element_states(l, &mut rng) {
            for &gs in &[0.0, 1.0] {
                let e0 = join8(&qa, &qb);
                let (g, h) = t.gradient_hessian(&qa, &qb, gs);
                let energy = |e: &SVector<f64, 8>| {
                    let (a, b) = split8(e);
                    t.energy(&a, &b, gs)
                };
                let grad = |e: &SVector<f64, 8>| {
                    let (a, b) = split8(e);
                    t.gradient(&a, &b, gs)
                };
                let mut g_fd = SVector::<f64, 8>::zeros();
                let mut h_fd = SMatrix::<f64, 8, 8>::zeros();
                for i in 0..8 {
                    let step = FD_STEP * element_scale(i, l);
                    let (mut ep, mut em) = (e0, e0);
                    ep[i] += step;
                    em[i] -= step;
                    g_fd[i] = (energy(&ep) - energy(&em)) / (2.0 * step);
                    let col = (grad(&ep) - grad(&em)) / (2.0 * step);
                    h_fd.set_column(i, &col);
                }
                let gscale = amax(g.iter());
                let gerr = amax((g - g_fd).iter());
                assert!(
                    gscale > 0.0 && gerr <= FD_TOL * gscale,
                    "element gradient vs FD: l {l}, gravity {gs}, qa {qa:?}, qb {qb:?}: \
                     error {gerr:e} of {gscale:e}\nanalytic {g:?}\nFD {g_fd:?}"
                );
                let hscale = amax(h.iter());
                let herr = amax((h - h_fd).iter());
                assert!(
                    herr <= FD_TOL * hscale,
                    "element Hessian vs FD: l {l}, gravity {gs}, qa {qa:?}, qb {qb:?}: \
                     error {herr:e} of {hscale:e}"
                );
                let asym = amax((h - h.transpose()).iter());
                assert!(
                    asym <= 1e-12 * hscale,
                    "element Hessian not symmetric: {asym:e} of {hscale:e}"
                );
                // The gradient of gradient_hessian and of gradient() are one thing.
                assert_eq!(g, t.gradient(&qa, &qb, gs));
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 4 * 30 * 2);
}

/// Size of the terms the element energy sums, J: the bending sum adds terms of size
/// `(EI / l³) |r|²` over absolute positions, which cancel, so this sets its rounding floor.
fn rounding_scale(p: &ElementParams<f64>, qa: &Vector4<f64>, qb: &Vector4<f64>) -> f64 {
    let l = p.length_m;
    let pos = |q: &Vector4<f64>| q[0].hypot(q[1]);
    let grad = |q: &Vector4<f64>| q[2].hypot(q[3]);
    let size = pos(qa) + pos(qb) + l * (grad(qa) + grad(qb));
    p.ei_n_m2 / (l * l * l) * size * size
}

/// Closed forms for one element: rigid motions leave the elastic energy unchanged; a rigid
/// lift `dy` adds exactly `w l dy`; an undeformed straight element has zero elastic gradient,
/// a weight energy `w l y_mid`, and an elastic Hessian with exactly three zero (rigid-body)
/// eigenvalues and five positive ones.
#[test]
fn element_rigid_motions_and_undeformed_state() {
    let mut rng = Rng::new(2);
    for p in element_params() {
        let t = ElementTables::new(&p);
        let l = p.length_m;
        let w = p.weight_n_m;
        for (qa, qb) in element_states(l, &mut rng) {
            let e0 = t.energy(&qa, &qb, 0.0);
            let scale = e0.abs() + 1e-4 * rounding_scale(&p, &qa, &qb);
            let (phi, dx, dy) = (
                rng.range(-PI, PI),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let (s, c) = phi.sin_cos();
            let rot = |q: &Vector4<f64>| {
                Vector4::new(
                    c * q[0] - s * q[1] + dx,
                    s * q[0] + c * q[1] + dy,
                    c * q[2] - s * q[3],
                    s * q[2] + c * q[3],
                )
            };
            let e1 = t.energy(&rot(&qa), &rot(&qb), 0.0);
            assert!(
                (e1 - e0).abs() <= 1e-10 * scale,
                "elastic energy not invariant under a rigid motion: {e0} vs {e1}"
            );
            let lift = Vector4::new(0.0, dy, 0.0, 0.0);
            let de = t.energy(&(qa + lift), &(qb + lift), 1.0) - t.energy(&qa, &qb, 1.0);
            assert!(
                (de - w * l * dy).abs() <= 1e-10 * (scale + (w * l * dy).abs()),
                "a rigid lift of {dy} m changed the energy by {de}, expected {}",
                w * l * dy
            );
        }
        for k in 0..8 {
            let phi = -PI + k as f64 * PI / 4.0;
            let (s, c) = phi.sin_cos();
            let (ox, oy) = (rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            let qa = Vector4::new(ox, oy, c, s);
            let qb = Vector4::new(ox + l * c, oy + l * s, c, s);
            let (g, h) = t.gradient_hessian(&qa, &qb, 0.0);
            let hscale = amax(h.iter());
            assert!(
                amax(g.iter()) <= 1e-12 * hscale * l,
                "undeformed element has elastic gradient {g:?}"
            );
            let ymid = oy + 0.5 * l * s;
            let eg = t.energy(&qa, &qb, 1.0);
            assert!(
                (eg - w * l * ymid).abs()
                    <= 1e-12 * (w * l * 0.5) + 1e-14 * rounding_scale(&p, &qa, &qb),
                "weight energy {eg}, expected {}",
                w * l * ymid
            );
            let mut ev: Vec<f64> = h.symmetric_eigenvalues().iter().copied().collect();
            ev.sort_by(|a, b| a.total_cmp(b));
            for (i, v) in ev.iter().enumerate() {
                if i < 3 {
                    assert!(
                        v.abs() <= 1e-9 * hscale,
                        "rigid mode eigenvalue {v} ({ev:?})"
                    );
                } else {
                    assert!(
                        *v > 1e-9 * hscale,
                        "deformation mode eigenvalue {v} ({ev:?})"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// (c): the assembled system
// ---------------------------------------------------------------------------------------------

const N: usize = 17;

fn paper_at(angle_rad: f64) -> Robot<f64> {
    Robot::<f64>::paper()
        .with_base_angle_rad(angle_rad)
        .unwrap()
}

fn test_load() -> Load<f64> {
    Load::from_torques(&[0.12, -0.09])
        .unwrap()
        .with_payload_kg(0.03)
        .with_tip_force_n(0.15, -0.05)
}

/// The arcs of the load's torques, every free coordinate perturbed (so not an equilibrium).
fn perturbed(solver: &Solver<f64, N>, load: &Load<f64>, rng: &mut Rng) -> Config<f64, N> {
    let base = solver.arcs(load.torques_n_m());
    let mut nodes: Vec<Vector4<f64>> = base.nodes().to_vec();
    for n in nodes.iter_mut().skip(1) {
        n[0] += rng.range(-2e-3, 2e-3);
        n[1] += rng.range(-2e-3, 2e-3);
        n[2] *= rng.range(0.9, 1.1);
        n[3] *= rng.range(0.9, 1.1);
        n[2] += rng.range(-0.1, 0.1);
        n[3] += rng.range(-0.1, 0.1);
    }
    Config::from_nodes(&nodes).unwrap()
}

fn node_scale(i: usize, robot: &Robot<f64>) -> f64 {
    if i < 2 {
        robot.sections()[0].element_length_m()
    } else {
        1.0
    }
}

/// The paper robot hanging down and horizontal, and a very soft one of the same geometry
/// whose gradient and tangent are dominated by the loads (torques, weight, tip force), so
/// that the comparisons, relative to the largest entry, check those terms closely too.
fn fd_robots() -> Vec<(&'static str, Robot<f64>)> {
    let soft: Vec<Section<f64>> = Robot::<f64>::paper()
        .sections()
        .iter()
        .map(|s| {
            let mut s = s.with_ea_n(0.02);
            s.ei_n_m2 = 2e-5;
            s
        })
        .collect();
    let base = Base {
        angle_rad: -1.2,
        offset_m: 0.01,
    };
    vec![
        ("paper, hanging down", paper_at(-FRAC_PI_2)),
        ("paper, horizontal", paper_at(0.0)),
        ("soft", Robot::new(&soft, base, 9.81).unwrap()),
    ]
}

#[test]
fn assembled_gradient_and_tangent_match_finite_differences() {
    let mut rng = Rng::new(3);
    for (name, robot) in fd_robots() {
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        let load = test_load();
        let n = solver.node_count();
        for trial in 0..3 {
            let q = perturbed(&solver, &load, &mut rng);
            let g = gradient_of(&solver, &q, &load);
            // Gradient at every node, the base node included.
            let mut gerr = 0.0f64;
            let mut gscale = 0.0f64;
            for (k, gk) in g.iter().enumerate() {
                for (i, gki) in gk.iter().enumerate() {
                    let h = FD_STEP * node_scale(i, &robot);
                    let ep = solver.energy(&with_coord(&q, k, i, h), &load);
                    let em = solver.energy(&with_coord(&q, k, i, -h), &load);
                    let fd = (ep - em) / (2.0 * h);
                    gerr = gerr.max((fd - gki).abs());
                    gscale = gscale.max(gki.abs());
                }
            }
            assert_eq!(g.len(), n);
            assert!(
                gscale > 0.0 && gerr <= FD_TOL * gscale,
                "assembled gradient vs FD, {name}, trial {trial}: \
                 error {gerr:e} of {gscale:e}"
            );
            // Tangent over the free nodes, compared as a dense matrix (so the blocks outside
            // the tridiagonal band are checked to be zero too).
            let k = solver.tangent(&q, &load);
            assert_eq!(k.len, n - 1);
            let kd = dense(&k);
            let mut fd = DMatrix::zeros(4 * (n - 1), 4 * (n - 1));
            for j in 1..n {
                for i in 0..4 {
                    let h = FD_STEP * node_scale(i, &robot);
                    let gp = gradient_of(&solver, &with_coord(&q, j, i, h), &load);
                    let gm = gradient_of(&solver, &with_coord(&q, j, i, -h), &load);
                    for r in 1..n {
                        for c in 0..4 {
                            fd[(4 * (r - 1) + c, 4 * (j - 1) + i)] =
                                (gp[r][c] - gm[r][c]) / (2.0 * h);
                        }
                    }
                }
            }
            let kscale = kd.amax();
            let kerr = (&kd - &fd).amax();
            assert!(
                kerr <= FD_TOL * kscale,
                "assembled tangent vs FD, {name}, trial {trial}: \
                 error {kerr:e} of {kscale:e}"
            );
            let asym = (&kd - kd.transpose()).amax();
            assert!(asym <= 1e-12 * kscale, "tangent not symmetric: {asym:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// (d): equilibrium and the reactions at the clamp
// ---------------------------------------------------------------------------------------------
//
// Π = elastic + Σ_e ∫ ρ g y dX − F·r_tip − Σ_i M_i (θ_end,i − θ_start,i), F = tip force +
// (0, −m g). The elastic energy depends on r' and r'' only through lengths, and the torque
// terms on angle differences, so both are unchanged by rigid motions of the whole backbone.
// Hence, at any configuration:
// - translation along x:  Σ_k ∂Π/∂x_k = −F_x;
// - translation along y:  Σ_k ∂Π/∂y_k = W − F_y, W = Σ ρ g L (the rod's weight);
// - rotation about the origin (δr = ẑ × r, δr' = ẑ × r' at every node):
//   Σ_k (−y_k ∂Π/∂x_k + x_k ∂Π/∂y_k − y'_k ∂Π/∂x'_k + x'_k ∂Π/∂y'_k)
//       = ρ g ∫ x dX − (x_tip F_y − y_tip F_x).
// At an equilibrium the free nodes' gradients vanish, so node 0 alone carries these sums:
// minus the clamp's reaction force and moment.

struct Balance {
    fx: f64,
    fy: f64,
    moment: f64,
}

/// The sums above, computed from a gradient.
fn sums(q: &Config<f64, N>, g: &[Vector4<f64>], nodes: std::ops::Range<usize>) -> Balance {
    let mut b = Balance {
        fx: 0.0,
        fy: 0.0,
        moment: 0.0,
    };
    for k in nodes {
        let v = q.nodes()[k];
        b.fx += g[k][0];
        b.fy += g[k][1];
        b.moment += -v[1] * g[k][0] + v[0] * g[k][1] - v[3] * g[k][2] + v[2] * g[k][3];
    }
    b
}

/// The right-hand sides, from the robot and the load alone (Simpson's rule is exact for the
/// cubic Hermite x(ξ), evaluated here from the shape functions of the model page, *Node coordinates and shape functions*).
fn expected(robot: &Robot<f64>, q: &Config<f64, N>, load: &Load<f64>) -> Balance {
    let g = robot.gravity_m_s2();
    let f = (load.tip_force_n.x, load.tip_force_n.y - load.payload_kg * g);
    let mut weight = 0.0;
    let mut moment_x = 0.0;
    let mut k = 0;
    for s in robot.sections() {
        let l = s.element_length_m();
        let w = s.linear_density_kg_m * g;
        weight += w * s.length_m;
        for _ in 0..s.elements {
            let (a, b) = (q.nodes()[k], q.nodes()[k + 1]);
            let hermite = |xi: f64, c: usize| {
                let (x2, x3) = (xi * xi, xi * xi * xi);
                (1.0 - 3.0 * x2 + 2.0 * x3) * a[c]
                    + l * (xi - 2.0 * x2 + x3) * a[c + 2]
                    + (3.0 * x2 - 2.0 * x3) * b[c]
                    + l * (x3 - x2) * b[c + 2]
            };
            let int_x = l / 6.0 * (hermite(0.0, 0) + 4.0 * hermite(0.5, 0) + hermite(1.0, 0));
            moment_x += w * int_x;
            k += 1;
        }
    }
    let tip = q.tip_position_m();
    Balance {
        fx: -f.0,
        fy: weight - f.1,
        moment: moment_x - (tip.x * f.1 - tip.y * f.0),
    }
}

fn loads() -> Vec<Load<f64>> {
    vec![
        Load::from_torques(&[0.12, -0.09])
            .unwrap()
            .with_payload_kg(0.03)
            .with_tip_force_n(0.15, -0.05),
        Load::from_torques(&[-0.2, 0.25])
            .unwrap()
            .with_payload_kg(0.06),
        Load::from_torques(&[0.0, 0.0])
            .unwrap()
            .with_tip_force_n(-0.3, 0.4),
    ]
}

#[test]
fn balance_identities_hold_away_from_equilibrium() {
    let mut rng = Rng::new(4);
    for &angle in &[-FRAC_PI_2, 0.0, 0.7] {
        let robot = paper_at(angle);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        for load in loads() {
            let q = perturbed(&solver, &load, &mut rng);
            let g = gradient_of(&solver, &q, &load);
            let got = sums(&q, &g, 0..solver.node_count());
            let want = expected(&robot, &q, &load);
            // The sums cancel large elastic forces: compare with the gradient's own size.
            let scale = amax(g.iter().flat_map(|v| v.iter()));
            for (name, a, b) in [
                ("x force", got.fx, want.fx),
                ("y force", got.fy, want.fy),
                ("moment", got.moment, want.moment),
            ] {
                assert!(
                    (a - b).abs() <= 1e-11 * scale,
                    "{name} identity at base angle {angle}, load {load:?}: \
                     gradient gives {a}, expected {b} (gradient scale {scale:e})"
                );
            }
        }
    }
}

#[test]
fn converged_solution_has_zero_free_gradient_and_the_clamp_reaction() {
    for &angle in &[-FRAC_PI_2, 0.0] {
        let robot = paper_at(angle);
        let solver = Solver::<f64, N>::new(&robot).unwrap();
        for load in loads() {
            let sol = solver.solve(&load).unwrap();
            assert!(sol.stable);
            let q = sol.config;
            let g = gradient_of(&solver, &q, &load);
            let want = expected(&robot, &q, &load);
            let force_scale = want.fx.abs() + want.fy.abs();
            let torque_scale = load
                .torques_n_m()
                .iter()
                .fold(0.0f64, |m, t| m.max(t.abs()));
            // Position residuals are N, gradient ones N·m: scale the latter by the length.
            let len = robot.length_m();
            let mut res_pos = 0.0f64;
            let mut res_grad = 0.0f64;
            for v in &g[1..] {
                res_pos = res_pos.max(v[0].abs()).max(v[1].abs());
                res_grad = res_grad.max(v[2].abs()).max(v[3].abs());
            }
            let scale = force_scale + torque_scale / len;
            assert!(
                res_pos <= 1e-9 * scale && res_grad <= 1e-9 * scale * len,
                "free-node gradient at the solution (angle {angle}, load {load:?}): \
                 positions {res_pos:e} N, gradients {res_grad:e} N·m, load scale {scale:e} N"
            );
            // The reported residual is this gradient's infinity norm.
            assert!(
                (sol.residual - res_pos.max(res_grad)).abs() <= 1e-12 * scale,
                "reported residual {} vs recomputed {}",
                sol.residual,
                res_pos.max(res_grad)
            );
            // The base node alone balances the loads.
            let got = sums(&q, &g, 0..1);
            for (name, a, b, s) in [
                ("x reaction", got.fx, want.fx, scale),
                ("y reaction", got.fy, want.fy, scale),
                ("clamp moment", got.moment, want.moment, scale * len),
            ] {
                assert!(
                    (a - b).abs() <= 1e-10 * s,
                    "{name} at the solution (angle {angle}, load {load:?}): \
                     base gradient gives {a}, expected {b}"
                );
            }
            // Spelled out for the force: ∂Π/∂x_0 = −F_x, ∂Π/∂y_0 = W + m g − F_tip,y.
            let w: f64 = robot
                .sections()
                .iter()
                .map(|s| s.linear_density_kg_m * 9.81 * s.length_m)
                .sum();
            let fy_expected = w + load.payload_kg * 9.81 - load.tip_force_n.y;
            assert!((g[0][0] + load.tip_force_n.x).abs() <= 1e-10 * scale);
            assert!((g[0][1] - fy_expected).abs() <= 1e-10 * scale);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// (e): the analytic arcs of a weightless robot
// ---------------------------------------------------------------------------------------------

/// Closed form: section i is a circular arc of curvature M_i / EI_i starting where the
/// previous one ends, tangent to it.
fn exact_arc_nodes(robot: &Robot<f64>, torques: &[f64]) -> Vec<(f64, f64, f64)> {
    let b = robot.base();
    let (mut x, mut y, mut th) = (
        b.offset_m * b.angle_rad.cos(),
        b.offset_m * b.angle_rad.sin(),
        b.angle_rad,
    );
    let mut out = vec![(x, y, th)];
    for (s, m) in robot.sections().iter().zip(torques) {
        let kappa = m / s.ei_n_m2;
        let l = s.element_length_m();
        for _ in 0..s.elements {
            let th1 = th + kappa * l;
            if kappa.abs() < 1e-9 {
                x += l * th.cos();
                y += l * th.sin();
            } else {
                x += (th1.sin() - th.sin()) / kappa;
                y += (th.cos() - th1.cos()) / kappa;
            }
            th = th1;
            out.push((x, y, th));
        }
    }
    out
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn arcs_are_the_exact_weightless_shape() {
    let paper = Robot::<f64>::paper();
    let secs = paper.sections();
    for &angle in &[-FRAC_PI_2, 0.0, 1.0] {
        for &elements in &[4usize, 8] {
            let s: Vec<Section<f64>> = secs.iter().map(|s| s.with_elements(elements)).collect();
            let robot = Robot::new(
                &s,
                Base {
                    angle_rad: angle,
                    offset_m: 0.02,
                },
                0.0,
            )
            .unwrap();
            let solver = Solver::<f64, N>::new(&robot).unwrap();
            let len = robot.length_m();
            for &(p1, p2) in &[
                (0.0, 0.0),
                (50e3, -50e3),
                (200e3, 200e3),
                (-200e3, 120e3),
                (-200e3, -200e3),
                (1e3, 0.0),
            ] {
                let load = robot.load_from_pressures_pa(&[p1, p2]).unwrap();
                let arcs = solver.arcs(load.torques_n_m());
                let exact = exact_arc_nodes(&robot, load.torques_n_m());
                for (k, (v, e)) in arcs.nodes().iter().zip(&exact).enumerate() {
                    let dth = wrap(v[3].atan2(v[2]) - e.2);
                    assert!(
                        (v[0] - e.0).abs() <= 1e-12 * len
                            && (v[1] - e.1).abs() <= 1e-12 * len
                            && dth.abs() <= 1e-12
                            && ((v[2] * v[2] + v[3] * v[3]).sqrt() - 1.0).abs() <= 1e-12,
                        "arc node {k} at ({p1}, {p2}) Pa: {v:?}, exact {e:?}"
                    );
                }
                let sol = solver.solve(&load).unwrap();
                let (a, b) = (arcs.tip_position_m(), sol.tip());
                let d = ((a.x - b.x_m).powi(2) + (a.y - b.y_m).powi(2)).sqrt();
                assert!(
                    d <= 1e-3 * len,
                    "weightless solve vs arcs, {elements} elements/section, angle {angle}, \
                     ({p1}, {p2}) Pa: tip differs by {d:e} m = {:e} L",
                    d / len
                );
            }
        }
    }
}
