//! Synthetic motion-capture poses of the exact Kirchhoff rod ([`crate::kirchhoff`]): the
//! "real arm" of the calibration tests and of the shipped example data set
//! (`examples/data/poses.csv`, written by `examples/calibration_data.rs`).
//!
//! A [`TrueArm`] is a two-or-more-section arm with linear or softening chambers (torque
//! `1000·p·(S_j + Q_j p)` N·m at `p` kPa, the chamber by the pressure's sign, as the model's
//! signed pressures) and optional rigid end plates; each pose is solved by
//! shooting (~1e-13 m), its section-joint and tip markers written in the CSV columns `ancf
//! calibrate` reads, with seeded Gaussian noise added to the written values only.

use crate::kirchhoff::{KirchhoffError, Rod, Section};
use crate::Rng;

/// One flexible section of the true arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueSection {
    /// Flexible length, m.
    pub length_m: f64,
    /// Flexural rigidity, N·m².
    pub ei_n_m2: f64,
    /// Linear density, kg/m.
    pub linear_density_kg_m: f64,
    /// Chamber coefficients (counter-clockwise > 0, clockwise < 0), m³.
    pub chambers_m3: [f64; 2],
    /// Quadratic chamber terms `Q_j`, m³/kPa (0: linear; the opposite sign of `S_j`:
    /// softening, the torque grows less than in proportion to the pressure).
    pub chamber_quadratic_m3_per_kpa: [f64; 2],
    /// Length of the rigid end plate after the flexible part, m (0: none).
    pub plate_length_m: f64,
    /// Mass of that plate, kg.
    pub plate_mass_kg: f64,
}

impl TrueSection {
    /// The torque pair of a signed pressure, N·m: `1000·p·(S_j + Q_j p)`, `p = |P̄|` kPa.
    pub fn torque_n_m(&self, pressure_kpa: f64) -> f64 {
        let j = usize::from(pressure_kpa < 0.0);
        let (p, q) = (pressure_kpa.abs(), self.chamber_quadratic_m3_per_kpa[j]);
        if q == 0.0 {
            // The linear chamber exactly as before (same rounding: the example data).
            return self.chambers_m3[j] * p * 1e3;
        }
        1e3 * p * (self.chambers_m3[j] + q * p)
    }
}

/// The true arm: sections base first, hanging at `base_angle_rad`, gravity 9.81 m/s².
#[derive(Clone, Debug, PartialEq)]
pub struct TrueArm {
    /// The sections.
    pub sections: Vec<TrueSection>,
    /// Base angle, rad.
    pub base_angle_rad: f64,
}

/// One pose: the command, and the exact markers.
#[derive(Clone, Debug, PartialEq)]
pub struct TruePose {
    /// Signed pressures, kPa.
    pub pressures_kpa: Vec<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Exact section-end markers `s1..s{S-1}` (the plates' distal faces) then the tip, m.
    pub markers_m: Vec<[f64; 2]>,
}

impl TrueArm {
    /// An arm unlike the paper's robot (stiffer base, softer and heavier tip section, other
    /// chambers): the calibration's "real arm".
    pub fn unlike_paper() -> Self {
        TrueArm {
            sections: vec![
                TrueSection {
                    length_m: 0.1528,
                    ei_n_m2: 0.0290,
                    linear_density_kg_m: 0.40,
                    chambers_m3: [1.00e-6, -1.60e-6],
                    chamber_quadratic_m3_per_kpa: [0.0; 2],
                    plate_length_m: 0.0,
                    plate_mass_kg: 0.0,
                },
                TrueSection {
                    length_m: 0.1528,
                    ei_n_m2: 0.0150,
                    linear_density_kg_m: 0.62,
                    chambers_m3: [1.70e-6, -1.25e-6],
                    chamber_quadratic_m3_per_kpa: [0.0; 2],
                    plate_length_m: 0.0,
                    plate_mass_kg: 0.0,
                },
            ],
            base_angle_rad: -core::f64::consts::FRAC_PI_2,
        }
    }

    /// [`TrueArm::unlike_paper`] with softening chambers: each chamber's torque at 180 kPa
    /// is `softening` (e.g. 0.15) below the linear one, `Q_j = −softening · S_j / 180 kPa`
    /// (still monotone up to 200 kPa for `softening < 0.45`).
    pub fn unlike_paper_softening(softening: f64) -> Self {
        let mut arm = Self::unlike_paper();
        for s in &mut arm.sections {
            for j in 0..2 {
                s.chamber_quadratic_m3_per_kpa[j] = -softening * s.chambers_m3[j] / 180.0;
            }
        }
        arm
    }

    /// [`TrueArm::unlike_paper`] with rigid end plates (22 mm and 35 g after section 1,
    /// 15 mm and 20 g at the tip), the markers on their distal faces.
    pub fn unlike_paper_with_plates() -> Self {
        let mut arm = Self::unlike_paper();
        for (s, (d, m)) in arm
            .sections
            .iter_mut()
            .zip([(0.022, 0.035), (0.015, 0.020)])
        {
            s.plate_length_m = d;
            s.plate_mass_kg = m;
        }
        arm
    }

    /// The exact pose under signed pressures (kPa) and a payload.
    pub fn pose(&self, pressures_kpa: &[f64], payload_kg: f64) -> Result<TruePose, KirchhoffError> {
        let sections = self
            .sections
            .iter()
            .zip(pressures_kpa)
            .map(|(s, &p)| {
                Section::new(s.length_m, s.ei_n_m2)
                    .with_density(s.linear_density_kg_m)
                    .with_torque(s.torque_n_m(p))
                    .with_plate(s.plate_length_m, s.plate_mass_kg)
            })
            .collect();
        let rod = Rod::new(sections, self.base_angle_rad)
            .with_gravity(9.81)
            .with_payload(payload_kg);
        let shape = rod.solve()?;
        let mut markers_m: Vec<[f64; 2]> = shape.sections[..self.sections.len() - 1]
            .iter()
            .map(|s| [s.plate_end.x_m, s.plate_end.y_m])
            .collect();
        markers_m.push([shape.tip.x_m, shape.tip.y_m]);
        Ok(TruePose {
            pressures_kpa: pressures_kpa.to_vec(),
            payload_kg,
            markers_m,
        })
    }
}

/// The standard pose set: a 4 × 4 grid of signed pressure pairs (both chambers of both
/// sections, up to 180 kPa) at each payload, for a two-section arm.
pub fn pose_grid(payloads_kg: &[f64]) -> Vec<(Vec<f64>, f64)> {
    let mut out = Vec::new();
    for &m in payloads_kg {
        for p1 in [-170.0, -70.0, 50.0, 160.0] {
            for p2 in [-150.0, -40.0, 80.0, 180.0] {
                out.push((vec![p1, p2], m));
            }
        }
    }
    out
}

/// A normal deviate (Box–Muller on the suite's generator).
pub fn normal(rng: &mut Rng) -> f64 {
    let (a, b) = (rng.unit().max(1e-300), rng.unit());
    (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
}

/// The poses as the CSV `ancf calibrate --data` reads, with Gaussian noise of `noise_m` (m,
/// per coordinate) on the markers, and a `frame` column as a mocap export has.
pub fn poses_csv(poses: &[TruePose], noise_m: f64, seed: u64) -> String {
    let mut rng = Rng::new(seed);
    let s = poses.first().map_or(0, |p| p.pressures_kpa.len());
    let mut head: Vec<String> = vec!["frame".into()];
    head.extend((1..=s).map(|i| format!("p{i}_kpa")));
    head.push("payload_kg".into());
    for k in 1..s {
        head.push(format!("s{k}_x_m"));
        head.push(format!("s{k}_y_m"));
    }
    head.push("tip_x_m".into());
    head.push("tip_y_m".into());
    let mut out = head.join(",") + "\n";
    for (i, p) in poses.iter().enumerate() {
        let mut row: Vec<String> = vec![(i + 1).to_string()];
        row.extend(p.pressures_kpa.iter().map(|v| format!("{v}")));
        row.push(format!("{}", p.payload_kg));
        for m in &p.markers_m {
            for v in m {
                row.push(format!("{:.7}", v + noise_m * normal(&mut rng)));
            }
        }
        out += &(row.join(",") + "\n");
    }
    out
}
