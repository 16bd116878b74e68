//! The accurate formulation: its element derivatives against finite differences, and the
//! solver with it against closed forms and round trips.
//!
//! Run with `cargo test --release --test accurate`.

mod common;

use std::f64::consts::FRAC_PI_2;

use ancf_core::element::{ElementParams, ElementTables};
use ancf_core::{Atlas, Formulation, Load, Robot, Solver, Target, ACCURATE_EA_FACTOR};
use nalgebra::{SMatrix, SVector, Vector4};

use common::Rng;

fn split8(e: &SVector<f64, 8>) -> (Vector4<f64>, Vector4<f64>) {
    (
        Vector4::new(e[0], e[1], e[2], e[3]),
        Vector4::new(e[4], e[5], e[6], e[7]),
    )
}

fn amax<'a>(it: impl IntoIterator<Item = &'a f64>) -> f64 {
    it.into_iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Bent, stretched, rotated element states of length `l` (random around an arc).
fn states(l: f64, rng: &mut Rng) -> Vec<SVector<f64, 8>> {
    (0..40)
        .map(|_| {
            let phi = rng.range(-3.0, 3.0);
            let stretch = rng.range(0.8, 1.2);
            let (ta, tb) = (phi + rng.range(-0.8, 0.8), phi + rng.range(-0.8, 0.8));
            let (ma, mb) = (rng.range(0.8, 1.2), rng.range(0.8, 1.2));
            let (x0, y0) = (rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
            SVector::<f64, 8>::from_column_slice(&[
                x0,
                y0,
                ma * ta.cos(),
                ma * ta.sin(),
                x0 + stretch * l * phi.cos(),
                y0 + stretch * l * phi.sin(),
                mb * tb.cos(),
                mb * tb.sin(),
            ])
        })
        .collect()
}

#[test]
fn accurate_element_gradient_and_hessian_match_finite_differences() {
    let mut rng = Rng::new(11);
    let mut cases = 0;
    for &(l, ei, ea) in &[
        (0.0382, 0.0231, None),
        (0.2, 0.0184, Some(50.0)),
        (1.0, 1.0, None),
    ] {
        let ea = ea.unwrap_or(ACCURATE_EA_FACTOR * ei / (l * l));
        let p = ElementParams {
            length_m: l,
            ei_n_m2: ei,
            ea_n: ea,
            weight_n_m: 0.5 * 9.81,
        };
        let t = ElementTables::new_for(&p, Formulation::Accurate);
        for e0 in states(l, &mut rng) {
            let (qa, qb) = split8(&e0);
            let (g, h) = t.gradient_hessian(&qa, &qb, 1.0);
            let energy = |e: &SVector<f64, 8>| {
                let (a, b) = split8(e);
                t.energy(&a, &b, 1.0)
            };
            let grad = |e: &SVector<f64, 8>| {
                let (a, b) = split8(e);
                t.gradient(&a, &b, 1.0)
            };
            let mut g_fd = SVector::<f64, 8>::zeros();
            let mut h_fd = SMatrix::<f64, 8, 8>::zeros();
            for i in 0..8 {
                let step = 1e-6 * if i % 4 < 2 { l } else { 1.0 };
                let (mut ep, mut em) = (e0, e0);
                ep[i] += step;
                em[i] -= step;
                g_fd[i] = (energy(&ep) - energy(&em)) / (2.0 * step);
                h_fd.set_column(i, &((grad(&ep) - grad(&em)) / (2.0 * step)));
            }
            let (gs, hs) = (amax(g.iter()), amax(h.iter()));
            let gerr = amax((g - g_fd).iter());
            let herr = amax((h - h_fd).iter());
            assert!(gerr <= 1e-6 * gs, "gradient: {gerr:e} of {gs:e}");
            assert!(
                herr <= 1e-6 * hs,
                "Hessian: {herr:e} of {hs:e}\n{h}\n{h_fd}"
            );
            assert!(amax((h - h.transpose()).iter()) <= 1e-12 * hs);
            // The gradient-only path is the same gradient.
            let (mut ga, mut gb) = (Vector4::<f64>::zeros(), Vector4::zeros());
            t.accumulate_gradient(&qa, &qb, &mut ga, &mut gb);
            let (mut ea_, mut eb_) = (Vector4::<f64>::zeros(), Vector4::zeros());
            let (mut h1, mut h2, mut h3) = (SMatrix::zeros(), SMatrix::zeros(), SMatrix::zeros());
            t.accumulate_elastic(&qa, &qb, &mut ea_, &mut eb_, &mut h1, &mut h2, &mut h3);
            let d = amax((ga - ea_).iter()).max(amax((gb - eb_).iter()));
            assert!(
                d <= 1e-12 * gs.max(amax(ea_.iter())),
                "gradient paths differ by {d:e}"
            );
            cases += 1;
        }
    }
    assert_eq!(cases, 120);
}

type S = Solver<f64, 17>;

/// A weightless accurate robot under section torques is a chain of circular arcs (closed
/// form): the actuation is each element's reference (its Hermite interpolant of the arc), so
/// the exact arcs are the equilibrium at any element count, to rounding.
#[test]
fn accurate_weightless_robot_is_a_chain_of_arcs() {
    let torques = [0.02, -0.015];
    let mut errors = Vec::new();
    for n in [1, 2, 4, 8] {
        let robot = Robot::<f64>::paper()
            .with_elements_per_section(n)
            .unwrap()
            .with_formulation(Formulation::Accurate);
        let robot = Robot::new(robot.sections(), robot.base(), 0.0)
            .unwrap()
            .with_formulation(Formulation::Accurate);
        let solver = S::new(&robot).unwrap();
        let sol = solver
            .solve(&Load::from_torques(&torques).unwrap())
            .unwrap();
        // Exact: integrate the arcs.
        let (mut theta, mut x, mut y) = (-FRAC_PI_2, 0.0f64, 0.0f64);
        for (s, m) in robot.sections().iter().zip(torques) {
            let k = m / s.ei_n_m2;
            let t1 = theta + k * s.length_m;
            x += (t1.sin() - theta.sin()) / k;
            y -= (t1.cos() - theta.cos()) / k;
            theta = t1;
        }
        let tip = sol.tip();
        let e = (tip.x_m - x).hypot(tip.y_m - y);
        assert!(sol.stable && e < 1e-13, "{n} el: tip error {e:e} m");
        errors.push(e);
    }
}

/// Forward then inverse with the accurate formulation: the pressures found, commanded from
/// rest, reach the forward tip.
#[test]
fn accurate_forward_inverse_round_trip() {
    let mut rng = Rng::from_state(0xacc);
    for angle in [-90.0f64, 0.0] {
        let robot = Robot::<f64>::paper()
            .with_base_angle_rad(angle.to_radians())
            .unwrap()
            .with_formulation(Formulation::Accurate);
        let solver = S::new(&robot).unwrap();
        let payload = 0.03;
        let load0 = Load::from_torques(&[0.0, 0.0])
            .unwrap()
            .with_payload_kg(payload);
        let atlas = Atlas::<f64, 81>::build(&solver, &load0, 9).unwrap();
        let mut drawn = 0;
        while drawn < 10 {
            let p = [
                (rng.unit() * 2.0 - 1.0) * 180e3,
                (rng.unit() * 2.0 - 1.0) * 180e3,
            ];
            let load = robot
                .load_from_pressures_pa(&p)
                .unwrap()
                .with_payload_kg(payload);
            let fwd = solver.solve(&load).unwrap();
            if fwd.snap_throughs > 0 {
                continue;
            }
            drawn += 1;
            let tip = fwd.tip();
            let inv = solver
                .inverse(&atlas, &Target::position(tip.x_m, tip.y_m))
                .unwrap_or_else(|e| panic!("{angle}°, {p:?} Pa: {e}"));
            let back = robot
                .load_from_pressures_pa(inv.pressures_pa())
                .unwrap()
                .with_payload_kg(payload);
            let hit = solver.solve(&back).unwrap().tip();
            let err = (hit.x_m - tip.x_m).hypot(hit.y_m - tip.y_m);
            assert!(
                err < 1e-6,
                "{angle}°, {p:?} Pa: round trip misses by {err:e} m"
            );
        }
    }
}

/// The default formulation is the paper's, and choosing it explicitly changes nothing, bit
/// for bit; the accurate one gives another (nearby) answer.
#[test]
fn paper_is_the_default_and_unchanged() {
    let robot = Robot::<f64>::paper();
    assert_eq!(robot.formulation(), Formulation::Paper);
    let explicit = robot.with_formulation(Formulation::Paper);
    assert_eq!(explicit, robot);
    let load = robot
        .load_from_pressures_pa(&[120e3, -80e3])
        .unwrap()
        .with_payload_kg(0.03);
    let a = S::new(&robot).unwrap().solve(&load).unwrap();
    let b = S::new(&explicit).unwrap().solve(&load).unwrap();
    assert_eq!(a, b);
    let acc = S::new(&robot.with_formulation(Formulation::Accurate))
        .unwrap()
        .solve(&load)
        .unwrap();
    let d = (acc.tip().x_m - a.tip().x_m).hypot(acc.tip().y_m - a.tip().y_m);
    assert!(d > 1e-6 && d < 2e-3, "formulations differ by {d:e} m");
    assert_eq!(
        Formulation::from_name("accurate"),
        Some(Formulation::Accurate)
    );
    assert_eq!(Formulation::from_name("Accurate"), None);
}
