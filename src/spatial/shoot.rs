//! Single shooting: the tip residual and its exact Jacobian, Newton's method and the load
//! path.

use super::algebra::{add, column, cross, det3, norm, quat_to_matrix, scale, sub, Mat3, Vec3};
use super::integrate::{put, step, v3, Flex, FWD};
use super::{Integrator, Options, Rod, Sample, Shape, SpatialError};
use crate::kirchhoff::load_path::{self, Stop};

/// `h κ` the automatic step count aims at (Butcher's order-6 method).
const RK6_STEP_CURVATURE: f64 = 5e-2;
/// The same for RK4.
const RK4_STEP_CURVATURE: f64 = 1.5e-2;
/// Fewest steps per flexible part.
const MIN_STEPS: usize = 32;
/// Most steps per flexible part: bounds time for absurd inputs.
const MAX_STEPS: usize = 1 << 18;
/// Newton stops when the scaled correction is below this...
const NEWTON_TOLERANCE: f64 = 1e-14;
/// ...or when it stops shrinking below this (rounding noise).
const NEWTON_NOISE: f64 = 1e-10;
/// Most Newton iterations per solve.
const NEWTON_ITERATIONS: usize = 60;

pub(super) struct Problem<'a> {
    pub(super) rod: &'a Rod,
    pub(super) integrator: Integrator,
    pub(super) steps: Vec<usize>,
    /// Total mass, payload included, kg.
    pub(super) w_total: f64,
    pub(super) force_scale: f64,
    pub(super) moment_scale: f64,
}

/// Unknowns: `n(0)` then `m(0)`.
pub(super) type Unknowns = [f64; 6];

pub(super) struct Shot {
    pub(super) residual: [f64; 6],
    pub(super) jacobian: [[f64; 6]; 6],
}

impl<'a> Problem<'a> {
    pub(super) fn new(rod: &'a Rod, options: &Options) -> Result<Self, SpatialError> {
        rod.validate()?;
        if options.load_steps == 0 {
            return Err(SpatialError::InvalidInput {
                what: "load_steps".into(),
                reason: "must be at least 1",
            });
        }
        let g = norm(rod.gravity_m_s2);
        let f_tip = norm(rod.tip_force_n);
        let m_tip = norm(rod.tip_moment_n_m);
        let n = rod.sections.len();
        // Walking in from the tip: mass beyond, its first moment along the arc and the arc
        // length to the tip bound every moment of the loads about any point of the rod.
        let mut w_start = vec![0.0; n];
        let mut q_start = vec![0.0; n];
        let mut arc_start = vec![0.0; n];
        let (mut w, mut q, mut arc) = (rod.payload_kg, 0.0, 0.0);
        for (k, s) in rod.sections.iter().enumerate().rev() {
            q += w * s.plate_length_m + 0.5 * s.plate_mass_kg * s.plate_length_m;
            w += s.plate_mass_kg;
            let rho_l = s.linear_density_kg_m * s.length_m;
            q += w * s.length_m + 0.5 * rho_l * s.length_m;
            w += rho_l;
            arc += s.length_m + s.plate_length_m;
            w_start[k] = w;
            q_start[k] = q;
            arc_start[k] = arc;
        }
        let length = rod.length_m();
        let max_ei = rod.sections.iter().map(|s| s.ei_n_m2).fold(0.0, f64::max);
        let max_act = rod
            .sections
            .iter()
            .map(|s| norm(s.moment_n_m))
            .fold(0.0, f64::max);
        let force_scale = g * w + f_tip + 1e-6 * max_ei / (length * length);
        let moment_scale = g * (q + w * rod.base_offset_m)
            + f_tip * length
            + m_tip
            + max_act
            + 1e-6 * max_ei / length;
        let target = match options.integrator {
            Integrator::Rk6 => RK6_STEP_CURVATURE,
            Integrator::Rk4 => RK4_STEP_CURVATURE,
        };
        let mut steps = Vec::with_capacity(n);
        for (k, s) in rod.sections.iter().enumerate() {
            let stiff = s.ei_n_m2.min(s.gj_n_m2);
            let kappa = (norm(s.moment_n_m) + m_tip + f_tip * arc_start[k] + g * q_start[k])
                / stiff
                + ((g * w_start[k] + f_tip) / stiff).sqrt();
            let count = match options.steps_per_section {
                Some(c) if !(2..=MAX_STEPS).contains(&c) => {
                    return Err(SpatialError::InvalidInput {
                        what: "steps_per_section".into(),
                        reason: "must be between 2 and 2^18",
                    })
                }
                Some(c) => c,
                None => {
                    let c = (s.length_m * kappa / target).ceil();
                    if c.is_finite() {
                        (c as usize).clamp(MIN_STEPS, MAX_STEPS)
                    } else {
                        MAX_STEPS
                    }
                }
            };
            steps.push(count);
        }
        Ok(Problem {
            rod,
            integrator: options.integrator,
            steps,
            w_total: w,
            force_scale,
            moment_scale,
        })
    }

    pub(super) fn flex(&self, k: usize, load: f64) -> Flex {
        let s = &self.rod.sections[k];
        Flex {
            len: s.length_m,
            ei: s.ei_n_m2,
            gj: s.gj_n_m2,
            u_hat: s.preferred_curvature(),
            f: scale(load * s.linear_density_kg_m, self.rod.gravity_m_s2),
        }
    }

    pub(super) fn g(&self, load: f64) -> Vec3 {
        scale(load, self.rod.gravity_m_s2)
    }

    /// The tip force the shooting must meet at load factor `load`.
    fn tip_force(&self, load: f64) -> Vec3 {
        scale(
            load,
            add(
                self.rod.tip_force_n,
                scale(self.rod.payload_kg, self.rod.gravity_m_s2),
            ),
        )
    }

    /// A rigid plate of length `d` and mass `mass` crossed outwards, with its variational
    /// columns.
    fn plate_fwd(&self, y: &mut [f64; FWD], d: f64, mass: f64, load: f64) {
        let r = quat_to_matrix(&[y[3], y[4], y[5], y[6]]);
        let d3 = column(&r, 2);
        let wg = scale(mass, self.g(load));
        let r_far = add(v3(y, 0), scale(d, d3));
        put(y, 0, r_far);
        let n_far = sub(v3(y, 7), wg);
        put(y, 7, n_far);
        let m_far = sub(
            sub(v3(y, 10), scale(d, cross(d3, n_far))),
            scale(0.5 * d, cross(d3, wg)),
        );
        put(y, 10, m_far);
        {
            for c in 0..6 {
                let o = 13 + 9 * c;
                let dd3 = cross(v3(y, o), d3);
                let dn = v3(y, o + 3);
                let dm = sub(
                    sub(
                        v3(y, o + 6),
                        scale(d, add(cross(dd3, n_far), cross(d3, dn))),
                    ),
                    scale(0.5 * d, cross(dd3, wg)),
                );
                put(y, o + 6, dm);
            }
        }
    }

    /// One shot from the clamp; with `samples`, records the nodes.
    pub(super) fn shoot(&self, z: &Unknowns, load: f64, samples: Option<&mut Vec<Sample>>) -> Shot {
        self.shoot_state(z, load, samples).0
    }

    /// [`Problem::shoot`], also returning the whole state at the tip.
    pub(super) fn shoot_state(
        &self,
        z: &Unknowns,
        load: f64,
        mut samples: Option<&mut Vec<Sample>>,
    ) -> (Shot, [f64; FWD]) {
        let rod = self.rod;
        let mut y = [0.0; FWD];
        put(&mut y, 0, rod.base_position_m);
        let q0 = rod.base_orientation;
        let qn = q0.iter().map(|x| x * x).sum::<f64>().sqrt();
        y[3..7].copy_from_slice(&[q0[0] / qn, q0[1] / qn, q0[2] / qn, q0[3] / qn]);
        y[7..13].copy_from_slice(z);
        for c in 0..6 {
            // Column c: unit change of unknown c (δn for c < 3, δm otherwise).
            y[13 + 9 * c + 3 + c] = 1.0;
        }
        let mut arc = 0.0;
        let record = |y: &[f64; FWD], arc: f64, out: &mut Option<&mut Vec<Sample>>| {
            if let Some(v) = out.as_deref_mut() {
                v.push(sample_of(y, arc));
            }
        };
        record(&y, arc, &mut samples);
        if rod.base_offset_m > 0.0 {
            self.plate_fwd(&mut y, rod.base_offset_m, 0.0, load);
            arc += rod.base_offset_m;
            record(&y, arc, &mut samples);
        }
        for (k, s) in rod.sections.iter().enumerate() {
            let f = self.flex(k, load);
            let n = self.steps[k];
            let h = f.len / n as f64;
            let rhs = |y: &[f64; FWD]| f.rhs_fwd(y);
            for i in 0..n {
                y = step(self.integrator, &rhs, &y, h);
                record(&y, arc + (i + 1) as f64 * h, &mut samples);
            }
            arc += s.length_m;
            if s.plate_length_m > 0.0 || s.plate_mass_kg > 0.0 {
                self.plate_fwd(&mut y, s.plate_length_m, s.plate_mass_kg, load);
                arc += s.plate_length_m;
                record(&y, arc, &mut samples);
            }
        }
        let ft = self.tip_force(load);
        let mt = rod.tip_moment_n_m;
        let mut residual = [0.0; 6];
        for i in 0..3 {
            residual[i] = (y[7 + i] - ft[i]) / self.force_scale;
            residual[3 + i] = (y[10 + i] - mt[i]) / self.moment_scale;
        }
        let mut jacobian = [[0.0; 6]; 6];
        for (c, col_scale) in (0..6).map(|c| {
            (
                c,
                if c < 3 {
                    self.force_scale
                } else {
                    self.moment_scale
                },
            )
        }) {
            let o = 13 + 9 * c;
            for i in 0..3 {
                jacobian[i][c] = y[o + 3 + i] * col_scale / self.force_scale;
                jacobian[3 + i][c] = y[o + 6 + i] * col_scale / self.moment_scale;
            }
        }
        (Shot { residual, jacobian }, y)
    }

    /// Newton's method from `z` at load factor `load`; returns the unknowns and iterations.
    pub(super) fn newton(&self, z: &Unknowns, load: f64) -> Option<(Unknowns, usize)> {
        let scales = [
            self.force_scale,
            self.force_scale,
            self.force_scale,
            self.moment_scale,
            self.moment_scale,
            self.moment_scale,
        ];
        // Scaled unknowns.
        let mut x: [f64; 6] = core::array::from_fn(|i| z[i] / scales[i]);
        let unscale = |x: &[f64; 6]| -> Unknowns { core::array::from_fn(|i| x[i] * scales[i]) };
        let mut shot = self.shoot(&unscale(&x), load, None);
        let mut fnorm = inf_norm(&shot.residual);
        let mut last_dx = f64::INFINITY;
        for it in 1..=NEWTON_ITERATIONS {
            if !fnorm.is_finite() {
                return None;
            }
            let mut rhs = shot.residual.map(|v| -v);
            if !solve6(&mut shot.jacobian, &mut rhs) {
                return None;
            }
            let dx = inf_norm(&rhs);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let trial: [f64; 6] = core::array::from_fn(|i| x[i] + t * rhs[i]);
                let s = self.shoot(&unscale(&trial), load, None);
                let n = inf_norm(&s.residual);
                if n.is_finite() && (n < fnorm || n <= 1e-15 || dx < NEWTON_NOISE) {
                    x = trial;
                    shot = s;
                    fnorm = n;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                return None;
            }
            if dx < NEWTON_TOLERANCE || (dx < NEWTON_NOISE && dx >= 0.5 * last_dx) {
                return Some((unscale(&x), it));
            }
            last_dx = dx;
        }
        None
    }

    pub(super) fn follow_load_path(
        &self,
        load_steps: usize,
    ) -> Result<(Unknowns, usize), SpatialError> {
        let mt = self.rod.tip_moment_n_m;
        // Weightless: n ≡ 0, m ≡ M_tip exactly.
        let weightless: Unknowns = [0.0, 0.0, 0.0, mt[0], mt[1], mt[2]];
        let (z, mut iterations) = self
            .newton(&weightless, 0.0)
            .ok_or(SpatialError::NotConverged { load_fraction: 0.0 })?;
        if self.w_total == 0.0 && norm(self.rod.tip_force_n) == 0.0 {
            return Ok((z, iterations));
        }
        let z = load_path::follow(z, load_steps, |guess, load| {
            let (root, it) = self.newton(&guess, load)?;
            iterations += it;
            Some(root)
        })
        .map_err(|stop| match stop {
            Stop::StepTooSmall { load_fraction } | Stop::TooManySteps { load_fraction } => {
                SpatialError::NotConverged { load_fraction }
            }
        })?;
        Ok((z, iterations))
    }

    pub(super) fn finish(&self, z: &(Unknowns, usize)) -> Result<Shape, SpatialError> {
        let (z, iterations) = z;
        let mut samples = Vec::new();
        let (shot, tip_state) = self.shoot_state(z, 1.0, Some(&mut samples));
        let (stable, jacobi_det) = self.jacobi(&tip_state);
        let jmm: Mat3 =
            core::array::from_fn(|i| core::array::from_fn(|j| shot.jacobian[3 + i][3 + j]));
        let residual = inf_norm(&shot.residual);
        let tip = *samples.last().expect("at least the clamp is sampled");
        if !samples.iter().all(|s| {
            s.position_m
                .iter()
                .chain(&s.orientation)
                .chain(&s.force_n)
                .chain(&s.moment_n_m)
                .all(|v| v.is_finite())
        }) {
            return Err(SpatialError::NotConverged { load_fraction: 1.0 });
        }
        Ok(Shape {
            tip,
            base_force_n: [z[0], z[1], z[2]],
            base_moment_n_m: [z[3], z[4], z[5]],
            residual,
            stable,
            jacobi_det,
            tip_jacobian_det: det3(&jmm),
            newton_iterations: *iterations,
            samples,
        })
    }
}

fn sample_of(y: &[f64], arc: f64) -> Sample {
    let q = [y[3], y[4], y[5], y[6]];
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    Sample {
        arc_length_m: arc,
        position_m: v3(y, 0),
        orientation: [q[0] / n, q[1] / n, q[2] / n, q[3] / n],
        force_n: v3(y, 7),
        moment_n_m: v3(y, 10),
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0,
        |a: f64, x| if x.is_nan() { f64::NAN } else { a.max(x.abs()) },
    )
}

/// Solves `a x = b` in place (`b` becomes `x`) by LU with partial pivoting; `false` if
/// singular.
fn solve6(a: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> bool {
    for col in 0..6 {
        let p = (col..6)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[p][col].abs().partial_cmp(&1e-300) != Some(core::cmp::Ordering::Greater) {
            return false;
        }
        a.swap(col, p);
        b.swap(col, p);
        let pivot = a[col];
        for row in col + 1..6 {
            let f = a[row][col] / pivot[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    for col in (0..6).rev() {
        let mut s = b[col];
        for k in col + 1..6 {
            s -= a[col][k] * b[k];
        }
        b[col] = s / a[col][col];
    }
    b.iter().all(|v| v.is_finite())
}
