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

/// The pose grid: 4 × 4 pressure pairs × payloads, markers at the section joint and the tip.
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
                let n = sol.config.nodes();
                let (a, b) = (n[4], n[8]);
                let mut v = [a[0], a[1], b[0], b[1]];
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
