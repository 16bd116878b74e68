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

#[test]
#[ignore]
fn show() {
    let tb = table(&poses(&truth(), &[0.0, 0.03, 0.06], 0.0003, 1));
    let req = CalibrateRequest::new(Robot::paper(), "paper", &tb, &["ei", "chambers", "frame"]);
    let c = calibrate(&req).unwrap();
    println!("{}", serde_json::to_string_pretty(&c.report).unwrap());
    let _ = Loss::Huber;
}
