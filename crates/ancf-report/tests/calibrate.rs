//! `calibrate` against synthetic truth: poses solved by the core's forward model (not the
//! calibration's code) for known parameters, with and without Gaussian noise; the
//! sensitivities against central differences of whole forward solves; the identifiability
//! warning on data that cannot and can separate two parameters.

use ancf_core::{Base, Robot, Section, Solver};
use ancf_report::calibrate::{calibrate, CalibrateRequest, Loss};
use ancf_report::csv::Table;

type S = Solver<f64, 65>;

/// A robot unlike the paper's.
fn truth() -> Robot<f64> {
    let s1 = Section::new(0.1528, 4, 0.0270, 0.42, [1.05e-6, -1.52e-6], 200e3);
    let s2 = Section::new(0.1528, 4, 0.0161, 0.58, [1.61e-6, -1.33e-6], 200e3);
    let base = Base {
        angle_rad: -core::f64::consts::FRAC_PI_2,
        offset_m: 0.0,
    };
    Robot::new(&[s1, s2], base, 9.81).unwrap()
}

/// The start of a fit that leaves the density alone: the truth's densities, the paper's
/// stiffnesses and chambers.
fn start() -> Robot<f64> {
    let p = Robot::<f64>::paper();
    let mut s = truth().sections().to_vec();
    for (a, b) in s.iter_mut().zip(p.sections()) {
        a.ei_n_m2 = b.ei_n_m2;
        a.chamber_coefficients_m3 = b.chamber_coefficients_m3;
    }
    Robot::new(&s, truth().base(), 9.81).unwrap()
}

/// A small seeded Gaussian stream (xorshift + Box–Muller).
struct Gauss(u64);
impl Gauss {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.unit(), self.unit());
        (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
    }
}

/// The pose grid: 4 × 4 pressure pairs × payloads, markers at the section joint and the tip
/// (on the plates' distal faces where there are plates).
fn poses(robot: &Robot<f64>, payloads: &[f64], noise_m: f64, seed: u64) -> String {
    let solver = S::new(robot).unwrap();
    let mut g = Gauss(
        seed.wrapping_mul(2654435761)
            .wrapping_add(88172645463325252),
    );
    let mut out = String::from("frame,p1_kpa,p2_kpa,payload_kg,s1_x_m,s1_y_m,tip_x_m,tip_y_m\n");
    let mut k = 0;
    for &m in payloads {
        for p1 in [-150.0, -60.0, 40.0, 130.0] {
            for p2 in [-140.0, -30.0, 70.0, 160.0] {
                let load = robot
                    .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
                    .unwrap()
                    .with_payload_kg(m);
                let sol = solver.solve(&load).unwrap();
                // The markers on the plates' distal faces (the nodes without plates).
                let n = sol.config.nodes();
                let (a, b) = (
                    robot.plate_m(n, 0).unwrap()[1],
                    robot.plate_m(n, 1).unwrap()[1],
                );
                let mut v = [a.x, a.y, b.x, b.y];
                for x in &mut v {
                    *x += noise_m * g.normal();
                }
                k += 1;
                out += &format!("{k},{p1},{p2},{m},{},{},{},{}\n", v[0], v[1], v[2], v[3]);
            }
        }
    }
    out
}

fn table(text: &str) -> Table {
    Table::parse(text, "poses.csv").unwrap()
}

#[test]
fn noise_free_poses_are_fitted_exactly() {
    let t = truth();
    let tb = table(&poses(&t, &[0.0, 0.03, 0.06], 0.0, 1));
    let mut req =
        CalibrateRequest::new(Robot::paper(), "paper", &tb, &["ei", "chambers", "density"]);
    req.threads = Some(2);
    let c = calibrate(&req).unwrap();
    let want = [
        0.0270, 0.0161, 1.05e-6, -1.52e-6, 1.61e-6, -1.33e-6, 0.42, 0.58,
    ];
    for (p, w) in c.report.parameters.iter().zip(want) {
        assert!(
            ((p.value - w) / w).abs() <= 1e-8,
            "{}: {} vs {w}",
            p.name,
            p.value
        );
    }
    assert!(c.report.solver.converged);
    assert!(c.report.residuals.rms_m < 1e-9);
    assert_eq!(c.report.unused_columns, vec!["frame".to_string()]);
    assert!(c.report.warnings.iter().any(|w| w.contains("frame")));
}

/// A marker by hand: node position plus offsets along the unit tangent and normal, then the
/// frame (independent of the calibration's own marker code).
fn marker(n: &ancf_core::nalgebra::Vector4<f64>, t_m: f64, n_m: f64, frame: [f64; 3]) -> [f64; 2] {
    let len = (n[2] * n[2] + n[3] * n[3]).sqrt();
    let (ux, uy) = (n[2] / len, n[3] / len);
    let (px, py) = (n[0] + t_m * ux - n_m * uy, n[1] + t_m * uy + n_m * ux);
    let (s, c) = frame[2].sin_cos();
    [c * px - s * py + frame[0], s * px + c * py + frame[1]]
}

#[test]
fn sensitivities_match_central_differences_of_whole_solves() {
    use ancf_report::calibrate::data::{poses_from_table, MarkerOffset, MarkerOffsets};
    use ancf_report::calibrate::evaluate::Problem;
    use ancf_report::calibrate::params::{apply, expand, get, Frame};

    let start = truth().with_base_angle_rad(-1.3).unwrap();
    let fit: Vec<String> = ["ei", "chambers", "density", "base-angle", "frame"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let params = expand(&fit, &start).unwrap();
    let mut offsets = MarkerOffsets::new();
    offsets.insert(
        "tip".into(),
        MarkerOffset {
            tangent_m: 0.004,
            normal_m: 0.012,
        },
    );
    offsets.insert(
        "s1".into(),
        MarkerOffset {
            tangent_m: -0.003,
            normal_m: -0.009,
        },
    );
    let text = "p1_kpa,p2_kpa,payload_kg,s1_x_m,s1_y_m,tip_x_m,tip_y_m,tip_angle_deg\n120,-90,0.03,0,0,0,0,0\n-60,150,0,0,0,0,0,0\n";
    let tb = table(text);
    let data = poses_from_table(&tb, &start, &offsets, false).unwrap();
    // A frame away from zero, so that the rotation's columns are not trivial.
    let frame0 = Frame {
        x_m: 0.01,
        y_m: -0.02,
        angle_deg: 7.0,
    };
    let problem = Problem {
        robot: start,
        frame: frame0,
        params: &params,
        markers: &data.markers,
        threads: 1,
    };
    let u: Vec<f64> = params
        .iter()
        .map(|p| p.unknown(get(p.target, &start, &frame0)))
        .collect();
    let poses: Vec<_> = data.poses.iter().collect();
    let evals = problem.evaluate(&u, &poses, &[None, None], true).unwrap();
    let np = params.len();
    for (pose, e) in poses.iter().zip(&evals) {
        for j in 0..np {
            // Central difference of whole cold forward solves in the unknown u_j.
            let h = 1e-5;
            let mut rows = [[0.0; 5]; 2];
            for (side, d) in [h, -h].into_iter().enumerate() {
                let mut uu = u.clone();
                uu[j] += d;
                let values: Vec<f64> = params.iter().zip(&uu).map(|(p, &u)| p.value(u)).collect();
                let (robot, frame) = apply(&params, &values, &start, &frame0).unwrap();
                let load = robot
                    .load_from_pressures_pa(&pose.pressures_pa)
                    .unwrap()
                    .with_payload_kg(pose.payload_kg);
                let sol = S::new(&robot).unwrap().solve(&load).unwrap();
                let n = sol.config.nodes();
                let f = [frame.x_m, frame.y_m, frame.angle_deg.to_radians()];
                let a = marker(&n[4], -0.003, -0.009, f);
                let b = marker(&n[8], 0.004, 0.012, f);
                let ang = n[8][3].atan2(n[8][2]) + f[2];
                rows[side] = [a[0], a[1], b[0], b[1], ang * robot.length_m()];
            }
            for (r, (up, down)) in rows[0].iter().zip(&rows[1]).enumerate() {
                let fd = (up - down) / (2.0 * h);
                let an = e.jacobian[r * np + j];
                assert!(
                    (fd - an).abs() <= 2e-6 * fd.abs().max(1e-3),
                    "{} row {r}: analytic {an:e}, central difference {fd:e}",
                    params[j].name
                );
            }
        }
    }
}

#[test]
fn intervals_cover_the_truth_in_repeated_noisy_trials() {
    let t = truth();
    let names = [
        "section1.ei_n_m2",
        "section2.ei_n_m2",
        "section1.chamber_coefficients_m3[0]",
        "section1.chamber_coefficients_m3[1]",
        "section2.chamber_coefficients_m3[0]",
        "section2.chamber_coefficients_m3[1]",
    ];
    let want = [0.0270, 0.0161, 1.05e-6, -1.52e-6, 1.61e-6, -1.33e-6];
    let mut covered = [0usize; 6];
    let trials = 100;
    for seed in 0..trials {
        let tb = table(&poses(&t, &[0.0, 0.05], 0.0003, seed + 100));
        let c = calibrate(&CalibrateRequest::new(
            start(),
            "start",
            &tb,
            &["ei", "chambers"],
        ))
        .unwrap();
        for (k, p) in c.report.parameters.iter().enumerate() {
            assert_eq!(p.name, names[k]);
            let [lo, hi] = p.ci95.unwrap();
            if lo <= want[k] && want[k] <= hi {
                covered[k] += 1;
            }
        }
    }
    for (k, n) in covered.iter().enumerate() {
        assert!(
            *n * 100 >= 85 * trials as usize,
            "{}: covered in {n} of {trials}",
            names[k]
        );
    }
    println!("coverage per parameter of {trials}: {covered:?}");
}

#[test]
fn identifiability_warning_needs_data_that_cannot_separate() {
    let t = truth();
    let fit = ["ei", "chambers", "density"];
    // Without payloads, scaling EI, the chambers and the density together leaves every
    // shape unchanged: the data cannot separate them.
    let tb = table(&poses(&t, &[0.0], 0.0003, 7));
    let c = calibrate(&CalibrateRequest::new(Robot::paper(), "paper", &tb, &fit)).unwrap();
    let w: Vec<&String> = c
        .report
        .warnings
        .iter()
        .filter(|w| w.contains("told apart"))
        .collect();
    assert!(
        !w.is_empty(),
        "{:?} {}",
        c.report.warnings,
        c.report.condition_number
    );
    assert!(w.iter().any(|w| w.contains("payload")), "{w:?}");
    // With payloads they are separated, and nothing is said.
    let tb = table(&poses(&t, &[0.0, 0.03, 0.06], 0.0003, 7));
    let c = calibrate(&CalibrateRequest::new(Robot::paper(), "paper", &tb, &fit)).unwrap();
    assert!(
        !c.report.warnings.iter().any(|w| w.contains("told apart")
            || w.contains("determined")
            || w.contains("dependent")),
        "{:?} {}",
        c.report.warnings,
        c.report.condition_number
    );
}

#[test]
fn huber_loss_resists_a_swapped_marker_and_failing_poses_are_left_out() {
    let t = truth();
    let mut text = poses(&t, &[0.0, 0.05], 0.0002, 3);
    // Swap the two markers of one row (the mocap mixed them up).
    let lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[5].split(',').map(String::from).collect();
    f.swap(4, 6);
    f.swap(5, 7);
    let swapped = f.join(",");
    text = lines
        .iter()
        .enumerate()
        .map(|(i, l)| if i == 5 { swapped.clone() } else { l.clone() })
        .collect::<Vec<_>>()
        .join("\n");
    // A horizontal pose that snaps through with the start parameters (README: 60 g at 150/200 kPa).
    text = text.replace("frame,p1_kpa", "base_angle_deg,frame,p1_kpa");
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        out.push(if i == 0 {
            l.to_string()
        } else {
            format!(",{l}")
        });
    }
    out.push("0,99,150,200,0.06,,,0.1,0.1".into());
    let text = out.join("\n") + "\n";
    let tb = table(&text);
    let err = |loss| {
        let mut r = CalibrateRequest::new(start(), "start", &tb, &["ei", "chambers"]);
        r.loss = loss;
        let c = calibrate(&r).unwrap();
        assert_eq!(c.report.left_out.len(), 1, "{:?}", c.report.left_out);
        assert!(
            c.report.left_out[0].reason.contains("snap"),
            "{:?}",
            c.report.left_out
        );
        assert_eq!(c.report.residuals.markers[1].worst[0].line, 6);
        let want = [0.0270, 0.0161, 1.05e-6, -1.52e-6, 1.61e-6, -1.33e-6];
        c.report
            .parameters
            .iter()
            .zip(want)
            .map(|(p, w)| ((p.value - w) / w).abs())
            .fold(0.0, f64::max)
    };
    let (l2, huber) = (err(Loss::L2), err(Loss::Huber));
    assert!(
        huber < 0.01 && huber < 0.3 * l2,
        "worst relative error: l2 {l2:.4}, huber {huber:.4}"
    );
}

/// The truth with the model extensions: end plates (the second section's at 0 when
/// `tip_plate` is false), softening chamber curves (a cubic on section 1's first chamber)
/// and a pressure-stiffened EI.
fn extended(tip_plate: bool) -> Robot<f64> {
    let t = truth();
    let s = t.sections();
    let s1 = s[0]
        .with_plate(0.021, 0.035)
        .with_chamber_curve(&[-1.2e-9, 1.5e-9], &[-1.0e-12, 0.0])
        .with_ei_per_kpa_n_m2(2.0e-5);
    let s2 = s[1]
        .with_plate(
            if tip_plate { 0.014 } else { 0.0 },
            if tip_plate { 0.02 } else { 0.0 },
        )
        .with_chamber_curve(&[-2.0e-9, 1.1e-9], &[])
        .with_ei_per_kpa_n_m2(-1.0e-5);
    Robot::new(&[s1, s2], t.base(), 9.81).unwrap()
}

#[test]
fn extension_sensitivities_match_central_differences_of_whole_solves() {
    use ancf_report::calibrate::data::{poses_from_table, MarkerOffset, MarkerOffsets};
    use ancf_report::calibrate::evaluate::Problem;
    use ancf_report::calibrate::params::{apply, expand, get, Frame};

    let fit: Vec<String> = ["ei", "plates", "chamber-curves", "ei-pressure", "density"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut offsets = MarkerOffsets::new();
    offsets.insert(
        "tip".into(),
        MarkerOffset {
            tangent_m: 0.004,
            normal_m: 0.012,
        },
    );
    offsets.insert(
        "s1".into(),
        MarkerOffset {
            tangent_m: -0.003,
            normal_m: -0.009,
        },
    );
    let text = "p1_kpa,p2_kpa,payload_kg,s1_x_m,s1_y_m,tip_x_m,tip_y_m,tip_angle_deg\n120,-90,0.03,0,0,0,0,0\n-60,150,0,0,0,0,0,0\n";
    let tb = table(text);
    // With every plate positive (log scaling, central stencils), and with the tip plate at
    // 0 (plain from 0, one-sided stencils: three points for the length, two for the mass).
    for tip_plate in [true, false] {
        let start = extended(tip_plate);
        let params = expand(&fit, &start).unwrap();
        assert_eq!(params.len(), 2 + 4 + 5 + 2 + 2);
        let data = poses_from_table(&tb, &start, &offsets, false).unwrap();
        let frame0 = Frame::default();
        let problem = Problem {
            robot: start,
            frame: frame0,
            params: &params,
            markers: &data.markers,
            threads: 1,
        };
        let u: Vec<f64> = params
            .iter()
            .map(|p| p.unknown(get(p.target, &start, &frame0)))
            .collect();
        let poses: Vec<_> = data.poses.iter().collect();
        let evals = problem.evaluate(&u, &poses, &[None, None], true).unwrap();
        let np = params.len();
        // The markers by hand: the plate's far end from the core's `plate_m`, then the
        // offsets along the unit tangent and normal there.
        let rows_at = |uu: &[f64], pose: &ancf_report::calibrate::data::Pose| -> [f64; 5] {
            let values: Vec<f64> = params.iter().zip(uu).map(|(p, &u)| p.value(u)).collect();
            let (robot, _) = apply(&params, &values, &start, &frame0).unwrap();
            let load = robot
                .load_from_pressures_pa(&pose.pressures_pa)
                .unwrap()
                .with_payload_kg(pose.payload_kg);
            let sol = S::new(&robot).unwrap().solve(&load).unwrap();
            let n = sol.config.nodes();
            let face = |k: usize, node: usize| {
                let e = robot.plate_m(n, k).unwrap()[1];
                ancf_core::nalgebra::Vector4::new(e.x, e.y, n[node][2], n[node][3])
            };
            let a = marker(&face(0, 4), -0.003, -0.009, [0.0; 3]);
            let b = marker(&face(1, 8), 0.004, 0.012, [0.0; 3]);
            let ang = n[8][3].atan2(n[8][2]);
            [a[0], a[1], b[0], b[1], ang * robot.length_m()]
        };
        for (pose, e) in poses.iter().zip(&evals) {
            for j in 0..np {
                // 1e-4: the central (and forward 3-point) truncation error ~1e-8 relative,
                // above the cold solves' own noise divided by the step.
                let h = 1e-4;
                let shifted = |d: f64| {
                    let mut uu = u.clone();
                    uu[j] += d;
                    rows_at(&uu, pose)
                };
                // Central where both sides are valid robots, else the forward 3-point rule.
                let fd: Vec<f64> = if u[j] - h >= params[j].lower_unknown() {
                    let (up, down) = (shifted(h), shifted(-h));
                    up.iter()
                        .zip(&down)
                        .map(|(a, b)| (a - b) / (2.0 * h))
                        .collect()
                } else {
                    let (r0, r1, r2) = (shifted(0.0), shifted(h), shifted(2.0 * h));
                    (0..5)
                        .map(|k| (-3.0 * r0[k] + 4.0 * r1[k] - r2[k]) / (2.0 * h))
                        .collect()
                };
                for (r, fd) in fd.iter().enumerate() {
                    let an = e.jacobian[r * np + j];
                    assert!(
                        (fd - an).abs() <= 2e-6 * fd.abs().max(1e-3),
                        "tip plate {tip_plate}: {} row {r}: analytic {an:e}, difference {fd:e}",
                        params[j].name
                    );
                }
            }
        }
    }
}

#[test]
fn extension_parameters_are_fitted_exactly_without_noise() {
    // Two fits of the extended truth: the plates from none (0, plain scaling) with EI 15 %
    // off; the chamber curves and EI(P) from linear chambers and a constant EI, with the
    // linear coefficients and EI 15 % off. Both return to the truth. (Quadratic curves: the
    // grid has two pressures per chamber, which a linear and a quadratic term fit exactly.)
    let t = extended(true);
    let mut q = t.sections().to_vec();
    q[0] = q[0].with_chamber_curve(&[-1.2e-9, 1.5e-9], &[]);
    let t = Robot::new(&q, t.base(), 9.81).unwrap();
    let tb = table(&poses(&t, &[0.0, 0.03, 0.06], 0.0, 5));
    let s = t.sections();
    let off = |f: &dyn Fn(&mut Section<f64>)| {
        let mut v = s.to_vec();
        for x in &mut v {
            x.ei_n_m2 *= 1.15;
            f(x);
        }
        Robot::new(&v, t.base(), 9.81).unwrap()
    };
    let no_plates = off(&|x| *x = x.with_plate(0.0, 0.0));
    let linear = off(&|x| {
        *x = x.with_chamber_curve(&[], &[]).with_ei_per_kpa_n_m2(0.0);
        for c in &mut x.chamber_coefficients_m3 {
            *c *= 0.85;
        }
    });
    let cases: [(Robot<f64>, &[&str], Vec<f64>); 2] = [
        (
            no_plates,
            &["ei", "plates"],
            vec![
                s[0].ei_n_m2,
                s[1].ei_n_m2,
                s[0].plate_length_m,
                s[0].plate_mass_kg,
                s[1].plate_length_m,
                s[1].plate_mass_kg,
            ],
        ),
        (
            linear,
            &["ei", "chambers", "chamber-curves", "ei-pressure"],
            vec![
                s[0].ei_n_m2,
                s[1].ei_n_m2,
                s[0].chamber_coefficients_m3[0],
                s[0].chamber_coefficients_m3[1],
                s[1].chamber_coefficients_m3[0],
                s[1].chamber_coefficients_m3[1],
                s[0].chamber_quadratic_m3_per_kpa[0],
                s[0].chamber_quadratic_m3_per_kpa[1],
                s[1].chamber_quadratic_m3_per_kpa[0],
                s[1].chamber_quadratic_m3_per_kpa[1],
                s[0].ei_per_kpa_n_m2,
                s[1].ei_per_kpa_n_m2,
            ],
        ),
    ];
    for (start, fit, want) in cases {
        let c = calibrate(&CalibrateRequest::new(start, "start", &tb, fit)).unwrap();
        println!(
            "{fit:?}: {} LM steps, {} kept, cost {:e}",
            c.report.solver.iterations, c.report.solver.accepted, c.report.solver.cost_m2
        );
        assert_eq!(c.report.parameters.len(), want.len());
        for (p, w) in c.report.parameters.iter().zip(want) {
            assert!(
                ((p.value - w) / w).abs() <= 1e-6,
                "{}: {} vs {w} (start {})",
                p.name,
                p.value,
                p.start
            );
        }
        assert!(c.report.residuals.rms_m < 1e-9);
    }
}

#[test]
fn a_plate_pushed_below_zero_stays_on_its_bound() {
    // Data without plates, plates fitted from 0 with EI: the optimum is at the bound 0 (the
    // data want no plate), the projected steps keep both plates there and EI is exact.
    let t = truth();
    let tb = table(&poses(&t, &[0.0, 0.04], 0.0, 9));
    let mut s0 = t.sections().to_vec();
    for s in &mut s0 {
        s.ei_n_m2 *= 0.9;
    }
    let start = Robot::new(&s0, t.base(), 9.81).unwrap();
    let c = calibrate(&CalibrateRequest::new(
        start,
        "start",
        &tb,
        &["ei", "plates"],
    ))
    .unwrap();
    for p in &c.report.parameters {
        assert!(
            p.value.is_finite() && p.value >= 0.0,
            "{}: {}",
            p.name,
            p.value
        );
    }
    assert!(((c.report.parameters[0].value - 0.0270) / 0.0270).abs() < 1e-6);
    assert!(((c.report.parameters[1].value - 0.0161) / 0.0161).abs() < 1e-6);
    for k in [2, 4] {
        assert!(
            c.report.parameters[k].value < 1e-9,
            "{:?}",
            c.report.parameters[k]
        );
    }
}

#[test]
fn a_step_across_buckling_is_rejected_and_the_fit_still_ends() {
    // The arm points up; one pose is unpressurised and straight with a payload below the
    // buckling load of the true EI. The start is 4× as stiff, so the first Gauss–Newton
    // step in log EI overshoots (the deflections grow like 1/EI) to a fifth of the truth,
    // below the buckling EI of that pose: the straight pose is then unstable and the step
    // must be rejected like one that raises the cost.
    let t0 = truth();
    let mut s = t0.sections().to_vec();
    s[0].linear_density_kg_m = 0.15;
    s[1].linear_density_kg_m = 0.2;
    let up = Base {
        angle_rad: core::f64::consts::FRAC_PI_2,
        offset_m: 0.0,
    };
    let t = Robot::new(&s, up, 9.81).unwrap();
    let solver = S::new(&t).unwrap();
    let mut text = String::from("p1_kpa,p2_kpa,payload_kg,s1_x_m,s1_y_m,tip_x_m,tip_y_m\n");
    let mut cases = vec![(0.0, 0.0, 0.03)];
    for p1 in [-60.0, 40.0] {
        for p2 in [-50.0, 30.0, 70.0] {
            cases.push((p1, p2, 0.0));
        }
    }
    for (p1, p2, m) in cases {
        let load = t
            .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
            .unwrap()
            .with_payload_kg(m);
        let sol = solver.solve(&load).unwrap();
        assert_eq!(sol.snap_throughs, 0);
        assert!(sol.stable);
        let n = sol.config.nodes();
        text += &format!(
            "{p1},{p2},{m},{},{},{},{}\n",
            n[4][0], n[4][1], n[8][0], n[8][1]
        );
    }
    let mut s0 = s.clone();
    for s in &mut s0 {
        s.ei_n_m2 *= 4.0;
    }
    let start = Robot::new(&s0, up, 9.81).unwrap();
    let tb = table(&text);
    let c = calibrate(&CalibrateRequest::new(start, "start", &tb, &["ei"])).unwrap();
    println!(
        "buckling: {} steps, {} kept, {} failed, {:?}",
        c.report.solver.iterations,
        c.report.solver.accepted,
        c.report.solver.failed_steps,
        c.report
            .parameters
            .iter()
            .map(|p| p.value)
            .collect::<Vec<_>>()
    );
    assert!(c.report.left_out.is_empty(), "{:?}", c.report.left_out);
    assert!(c.report.solver.failed_steps >= 1);
    assert!(c.report.solver.converged);
    for (p, w) in c.report.parameters.iter().zip([0.0270, 0.0161]) {
        assert!(
            p.value.is_finite() && ((p.value - w) / w).abs() < 1e-6,
            "{p:?}"
        );
        assert!(p.std_error.is_some_and(f64::is_finite));
    }
}

#[test]
fn log_space_intervals_are_asymmetric_and_keep_their_sign() {
    let tb = table(&poses(&truth(), &[0.0, 0.05], 0.0003, 100));
    let c = calibrate(&CalibrateRequest::new(
        start(),
        "start",
        &tb,
        &["ei", "chambers"],
    ))
    .unwrap();
    for p in &c.report.parameters {
        let [lo, hi] = p.ci95.unwrap();
        let se = p.std_error.unwrap();
        // exp(u ± a) around e^u: the upper arm is the longer one, and the bounds keep the
        // value's sign; the log-space half-width a = t·se/|θ| ties them to the std error.
        assert!(lo * p.value > 0.0 && hi * p.value > 0.0, "{p:?}");
        assert!(lo < p.value && p.value < hi);
        let (near, far) = if p.value > 0.0 {
            (p.value - lo, hi - p.value)
        } else {
            (hi - p.value, p.value - lo)
        };
        assert!(far > near, "{p:?}");
        let a = (hi / p.value).ln().abs();
        assert!(
            ((lo / p.value).ln() + (hi / p.value).ln()).abs() < 1e-12,
            "{p:?}"
        );
        let t = a / (se / p.value.abs());
        assert!(t > 1.96 && t < 2.1, "{}: t {t}", p.name);
    }
}

#[test]
fn curve_and_pressure_stiffening_need_payload_variation() {
    // Without payloads a softer chamber curve and a stiffer EI(P) bend the arm alike (the
    // arm's own weight barely tells them apart): the warning names the pair and payloads.
    // With payloads at the same pressures they separate and nothing is said.
    let t = extended(true);
    let fit = ["chamber-curves", "ei-pressure"];
    let warned = |payloads: &[f64]| -> Vec<String> {
        let tb = table(&poses(&t, payloads, 0.0003, 21));
        let c = calibrate(&CalibrateRequest::new(t, "truth", &tb, &fit)).unwrap();
        c.report
            .warnings
            .into_iter()
            .filter(|w| w.contains("told apart"))
            .collect()
    };
    let w = warned(&[0.0]);
    assert!(
        w.iter().any(|w| w.contains("chamber_quadratic")
            && w.contains("ei_per_kpa_n_m2")
            && w.contains("payloads")),
        "{w:?}"
    );
    assert!(warned(&[0.0, 0.03, 0.06]).is_empty());
}
