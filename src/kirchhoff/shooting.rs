//! The shooting problem: step grids, single and multiple shooting, Newton's method, the load
//! path, the nearest-root scan and the dense solve (module docs of [`super`]).

use super::integrate::{step, Flex, State, COLUMNS};
use super::load_path;
use super::*;

/// A stretch of one flexible part integrated from its own initial `(θ, m)` (multiple
/// shooting); the base plate comes before segment 0, a section's plate after its last
/// segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Segment {
    section: usize,
    /// Index of its first step in the section's flexible part.
    first: usize,
    steps: usize,
}

/// Step counts per flexible part and their segments.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Grid {
    steps: Vec<usize>,
    pub(super) segments: Vec<Segment>,
}

impl Grid {
    /// Section `k` cut into `pieces[k]` segments of `per_piece[k]` steps each.
    pub(super) fn new(pieces: &[usize], per_piece: &[usize]) -> Self {
        let mut segments = Vec::new();
        for (section, (&p, &q)) in pieces.iter().zip(per_piece).enumerate() {
            for i in 0..p {
                segments.push(Segment {
                    section,
                    first: i * q,
                    steps: q,
                });
            }
        }
        let steps = pieces.iter().zip(per_piece).map(|(p, q)| p * q).collect();
        Grid { steps, segments }
    }

    /// Unknowns of the multiple-shooting system: `m₀`, then `(θ, m)` at each later
    /// segment's start.
    fn unknowns(&self) -> usize {
        2 * self.segments.len() - 1
    }
}

/// What a single shot from the clamp returns.
#[derive(Clone, Copy, Debug)]
struct Shot {
    /// `F(m₀) = m(tip)`, N·m.
    m_tip: f64,
    /// `F'(m₀) = v(tip)` (the Jacobi field, not normalised).
    slope: f64,
}

/// The multiple-shooting residual at some unknowns.
struct Residual {
    /// Continuity defects `(θ, m)` at each later segment's start, then `m(tip)`.
    values: Vec<f64>,
    /// Row-major Jacobian of `values` with respect to the unknowns.
    jacobian: Vec<f64>,
    /// The stability test (module docs) passed.
    stable: bool,
}

/// A validated rod with its mass tables and grids.
pub(super) struct Problem<'a> {
    pub(super) rod: &'a Rod,
    pub(super) integrator: Integrator,
    pub(super) fine: Grid,
    pub(super) coarse: Grid,
    /// Mass beyond the end of each flexible part (plate included), kg.
    pub(super) w_flex_end: Vec<f64>,
    /// Mass beyond each plate's far end, kg.
    pub(super) w_plate_end: Vec<f64>,
    pub(super) w_total: f64,
    /// Arc length at the start of each flexible part, m.
    pub(super) flex_start: Vec<f64>,
    /// Bound on `|m₀|` over all equilibria at full load, N·m.
    pub(super) moment_bound: f64,
    /// A moment scale for tolerances, N·m.
    pub(super) moment_scale: f64,
}

impl<'a> Problem<'a> {
    pub(super) fn new(rod: &'a Rod, options: &Options) -> Result<Self, KirchhoffError> {
        rod.validate()?;
        if options.load_steps == 0 {
            return Err(KirchhoffError::InvalidInput {
                what: "load_steps".into(),
                reason: "must be at least 1",
            });
        }
        let n = rod.sections.len();
        let g = rod.gravity_m_s2.abs();
        // Walking in from the tip: the mass beyond the current point and its first moment
        // about it along the arc, `Q = Σ mᵢ (sᵢ − s)`; `|x(sᵢ) − x(s)| ≤ sᵢ − s` makes
        // `g Q` a bound on the moment of the weights about any point of the rod.
        let mut w_flex_end = vec![0.0; n];
        let mut w_plate_end = vec![0.0; n];
        let mut w_flex_start = vec![0.0; n];
        let mut q_flex_start = vec![0.0; n];
        let (mut w, mut q) = (rod.payload_kg, 0.0);
        for (k, s) in rod.sections.iter().enumerate().rev() {
            w_plate_end[k] = w;
            q += w * s.plate_length_m + 0.5 * s.plate_mass_kg * s.plate_length_m;
            w += s.plate_mass_kg;
            w_flex_end[k] = w;
            let rho_l = s.linear_density_kg_m * s.length_m;
            q += w * s.length_m + 0.5 * rho_l * s.length_m;
            w += rho_l;
            w_flex_start[k] = w;
            q_flex_start[k] = q;
        }
        q += w * rod.base_offset_m;
        let length = rod.length_m();
        let moment_bound = g * q;
        let max_torque = rod
            .sections
            .iter()
            .map(|s| s.torque_n_m.abs())
            .fold(0.0, f64::max);
        let max_ei = rod.sections.iter().map(|s| s.ei_n_m2).fold(0.0, f64::max);
        let moment_scale = moment_bound + max_torque + 1e-6 * max_ei / length;
        let target = match options.integrator {
            Integrator::Rk6 => RK6_STEP_CURVATURE,
            Integrator::Rk4 => RK4_STEP_CURVATURE,
            Integrator::GaussLegendre6 => GL6_STEP_CURVATURE,
        };
        let mut pieces = Vec::with_capacity(n);
        let mut fine = Vec::with_capacity(n);
        let mut coarse = Vec::with_capacity(n);
        let mut flex_start = Vec::with_capacity(n);
        let mut arc = rod.base_offset_m;
        for (k, s) in rod.sections.iter().enumerate() {
            flex_start.push(arc);
            arc += s.length_m + s.plate_length_m;
            // The linearised equations grow at most like exp(∫ √(g W / EI) ds): segments
            // of growth ≤ e² keep each initial-value problem well conditioned.
            let growth = s.length_m * (g * w_flex_start[k] / s.ei_n_m2).sqrt();
            let p = (growth / MAX_SEGMENT_GROWTH).ceil().max(1.0);
            // A bound on the curvature and on the Jacobi field's wave number in the part.
            let kappa = (s.torque_n_m.abs() + g * q_flex_start[k]) / s.ei_n_m2
                + (g * w_flex_start[k] / s.ei_n_m2).sqrt();
            let count = |n: f64| {
                if n.is_finite() {
                    (n.max(1.0) as usize).min(MAX_STEPS)
                } else {
                    MAX_STEPS
                }
            };
            let p = count(p).min(MAX_SEGMENTS);
            let n_fine = match options.steps_per_section {
                Some(n) if !(2..=MAX_STEPS).contains(&n) => {
                    return Err(KirchhoffError::InvalidInput {
                        what: "steps_per_section".into(),
                        reason: "must be between 2 and 2^20",
                    })
                }
                Some(n) => n,
                None => count((s.length_m * kappa / target).ceil()).max(MIN_STEPS),
            };
            let n_coarse = count((s.length_m * kappa / PATH_STEP_CURVATURE).ceil()).max(8);
            let q_fine = n_fine.div_ceil(p);
            pieces.push(p);
            fine.push(q_fine);
            coarse.push(n_coarse.div_ceil(p).min(q_fine));
        }
        Ok(Problem {
            rod,
            integrator: options.integrator,
            fine: Grid::new(&pieces, &fine),
            coarse: Grid::new(&pieces, &coarse),
            w_flex_end,
            w_plate_end,
            w_total: w,
            flex_start,
            moment_bound,
            moment_scale,
        })
    }

    pub(super) fn weightless(&self) -> bool {
        self.moment_bound == 0.0
    }

    /// The unknowns of the weightless rod (arcs, `m ≡ 0`) on the fine grid.
    pub(super) fn unloaded(&self) -> Vec<f64> {
        let mut z = Vec::new();
        self.shoot(0.0, 0.0, &self.fine, Some(&mut z));
        z
    }

    pub(super) fn flex(&self, k: usize, load: f64) -> Flex {
        let s = &self.rod.sections[k];
        Flex {
            len: s.length_m,
            ei: s.ei_n_m2,
            torque: s.torque_n_m,
            rho: s.linear_density_kg_m,
            g: load * self.rod.gravity_m_s2,
            w_end: self.w_flex_end[k],
        }
    }

    /// Integrates segment `j` of `grid` from `y` (at the clamp for `j = 0`, else at the
    /// segment's start), applying the base plate before segment 0 and the section's plate
    /// after its last segment; records the nodes after `y` into `record` when given. Returns
    /// the end state and whether the Jacobi field's `u` stayed positive.
    fn run(
        &self,
        grid: &Grid,
        j: usize,
        load: f64,
        mut y: State,
        mut record: Option<&mut Vec<Sample>>,
    ) -> (State, bool) {
        let seg = grid.segments[j];
        let k = seg.section;
        let f = self.flex(k, load);
        let n = grid.steps[k];
        let h = f.len / n as f64;
        let push = |r: &mut Vec<Sample>, arc: f64, y: &State| {
            r.push(Sample {
                arc_length_m: arc,
                x_m: y[2],
                y_m: y[3],
                angle_rad: y[0],
                moment_n_m: y[1],
            })
        };
        if j == 0 {
            // Massless base plate carrying everything: u = 0 along it, so no column jumps.
            let d = self.rod.base_offset_m;
            let (sn, cs) = y[0].sin_cos();
            y[1] += f.g * cs * d * self.w_total;
            y[2] += d * cs;
            y[3] += d * sn;
            if let Some(r) = record.as_deref_mut() {
                if d > 0.0 {
                    push(r, d, &y);
                }
            }
        }
        let mut u_positive = true;
        let s0 = self.flex_start[k];
        for i in seg.first..seg.first + seg.steps {
            y = step(self.integrator, &f, i as f64 * h, &y, h);
            u_positive &= y[8] > 0.0;
            if let Some(r) = record.as_deref_mut() {
                push(r, s0 + (i + 1) as f64 * h, &y);
            }
        }
        if seg.first + seg.steps == n {
            let s = &self.rod.sections[k];
            let d = s.plate_length_m;
            let (sn, cs) = y[0].sin_cos();
            let lever = f.g * d * (self.w_plate_end[k] + 0.5 * s.plate_mass_kg);
            y[1] += lever * cs;
            for c in COLUMNS {
                y[c + 1] -= lever * sn * y[c];
            }
            y[2] += d * cs;
            y[3] += d * sn;
            if let Some(r) = record {
                push(r, s0 + f.len + d, &y);
            }
        }
        (y, u_positive)
    }

    /// Single shooting from the clamp with `m(0) = m0`; writes the unknowns of the
    /// multiple-shooting system along this trajectory into `unknowns` when given.
    fn shoot(&self, m0: f64, load: f64, grid: &Grid, mut unknowns: Option<&mut Vec<f64>>) -> Shot {
        #[cfg(test)]
        super::tests::SHOTS.with(|c| c.set(c.get() + 1));
        let mut y: State = [0.0; 10];
        y[0] = self.rod.base_angle_rad;
        y[1] = m0;
        y[9] = 1.0;
        if let Some(z) = unknowns.as_deref_mut() {
            z.clear();
            z.push(m0);
        }
        for j in 0..grid.segments.len() {
            if j > 0 {
                if let Some(z) = unknowns.as_deref_mut() {
                    z.extend([y[0], y[1]]);
                }
            }
            y = self.run(grid, j, load, y, None).0;
        }
        Shot {
            m_tip: y[1],
            slope: y[9],
        }
    }

    /// The segment start state for the unknowns `z`, with the Jacobi field `jacobi`
    /// scaled to unit size (only its sign pattern matters) and positions `(x, y)`.
    fn start(&self, z: &[f64], j: usize, jacobi: (f64, f64), position: (f64, f64)) -> State {
        let (theta, m) = if j == 0 {
            (self.rod.base_angle_rad, z[0])
        } else {
            (z[2 * j - 1], z[2 * j])
        };
        let size = jacobi.0.hypot(jacobi.1);
        [
            theta,
            m,
            position.0,
            position.1,
            1.0,
            0.0,
            0.0,
            1.0,
            jacobi.0 / size,
            jacobi.1 / size,
        ]
    }

    /// The multiple-shooting residual and Jacobian at `z`.
    fn residual(&self, z: &[f64], load: f64, grid: &Grid) -> Residual {
        #[cfg(test)]
        super::tests::SHOTS.with(|c| c.set(c.get() + 1));
        let n = grid.unknowns();
        let last = grid.segments.len() - 1;
        let mut values = vec![0.0; n];
        let mut jacobian = vec![0.0; n * n];
        let mut jacobi = (0.0, 1.0);
        let mut stable = true;
        for j in 0..=last {
            let (e, positive) = self.run(grid, j, load, self.start(z, j, jacobi, (0.0, 0.0)), None);
            stable &= positive;
            jacobi = (e[8], e[9]);
            // Rows 2j, 2j + 1: the end (θ, m) of segment j minus the next start.
            let rows: &[(usize, usize)] = if j < last {
                &[(2 * j, 0), (2 * j + 1, 1)]
            } else {
                &[(2 * j, 1)]
            };
            for &(row, what) in rows {
                values[row] = e[what] - if j < last { z[2 * j + 1 + what] } else { 0.0 };
                let at = |col: usize| row * n + col;
                // Columns: ∂/∂θ_j at e[4 + what], ∂/∂m_j at e[6 + what] (θ_0 is fixed).
                if j == 0 {
                    jacobian[at(0)] = e[6 + what];
                } else {
                    jacobian[at(2 * j - 1)] = e[4 + what];
                    jacobian[at(2 * j)] = e[6 + what];
                }
                if j < last {
                    jacobian[at(2 * j + 1 + what)] = -1.0;
                }
            }
        }
        Residual {
            values,
            jacobian,
            stable: stable && jacobi.1 > 0.0,
        }
    }

    /// Scaled size of a change of the unknowns: radians for angles, the moment scale for
    /// moments.
    fn size(&self, dz: &[f64]) -> f64 {
        dz.iter()
            .enumerate()
            .map(|(i, d)| {
                if i % 2 == 1 {
                    d.abs()
                } else {
                    d.abs() / self.moment_scale
                }
            })
            .fold(0.0, f64::max)
    }

    /// Newton's method on the multiple-shooting system from `z`; fails unless the
    /// corrections contract (so it stays on the branch it starts next to). Returns the root
    /// and whether it is stable.
    pub(super) fn newton(
        &self,
        mut z: Vec<f64>,
        load: f64,
        grid: &Grid,
    ) -> Option<(Vec<f64>, bool)> {
        let mut last = f64::INFINITY;
        for _ in 0..30 {
            let r = self.residual(&z, load, grid);
            if r.values.iter().any(|v| !v.is_finite()) {
                return None;
            }
            let mut dz: Vec<f64> = r.values.iter().map(|v| -v).collect();
            let mut a = r.jacobian;
            if !solve_dense(&mut a, &mut dz) {
                return None;
            }
            let size = self.size(&dz);
            for (zi, d) in z.iter_mut().zip(&dz) {
                *zi += d;
            }
            // Converged: the correction is at rounding level (the residual's rounding keeps
            // it from shrinking further), or below 1e-13 of the scales, where the shot
            // before it tells the stability as well as one at the root would.
            if size <= NEWTON_TOLERANCE || (size >= 0.5 * last && last <= NEWTON_NOISE) {
                return Some((z, r.stable));
            }
            if size >= 0.5 * last {
                return None;
            }
            last = size;
        }
        None
    }

    /// The load path from the weightless arcs (`m₀ = 0`) to full load on the coarse grid,
    /// then Newton on the fine grid; returns the fine grid's unknowns.
    pub(super) fn follow_load_path(&self, load_steps: usize) -> Result<Vec<f64>, KirchhoffError> {
        let mut z = Vec::new();
        self.shoot(0.0, 0.0, &self.coarse, Some(&mut z));
        let z = load_path::follow(z, load_steps, |guess, load| {
            match self.newton(guess, load, &self.coarse) {
                Some((root, true)) => Some(root),
                _ => None,
            }
        })
        .map_err(|stop| match stop {
            // Steps this short fail past a loss of stability (the root found is unstable)
            // and at a fold (no root nearby: the rod snaps).
            load_path::Stop::StepTooSmall { load_fraction } => {
                KirchhoffError::LostStability { load_fraction }
            }
            load_path::Stop::TooManySteps { .. } => KirchhoffError::NotConverged {
                what: "the load path (too many load steps)",
            },
        })?;
        if self.coarse == self.fine {
            return Ok(z);
        }
        // Same segments on both grids: the unknowns carry over.
        match self.newton(z, 1.0, &self.fine) {
            Some((root, _)) => Ok(root),
            None => Err(KirchhoffError::NotConverged {
                what: "Newton's method on the fine grid",
            }),
        }
    }

    /// The root of `F` nearest `guess` (module docs), to machine precision by single
    /// shooting, then polished by multiple shooting; returns the unknowns.
    pub(super) fn nearest_root(&self, guess: f64) -> Result<Vec<f64>, KirchhoffError> {
        let b = self.moment_bound;
        let eval = |m: f64| self.shoot(m, 1.0, &self.fine, None);
        let x0 = guess.clamp(-b, b);
        let first = eval(x0);
        let f0 = first.m_tip;
        let m0 = if f0 == 0.0 {
            x0
        } else {
            // Start the scan at half the Newton step: then the first doublings bracket the
            // root Newton points to, and any root nearer the guess on either side is seen
            // first.
            let newton = (f0 / first.slope).abs();
            let floor = b * (2f64).powi(-30);
            let mut offset = if newton.is_finite() {
                (0.5 * newton).clamp(floor, b / 16.0)
            } else {
                floor
            };
            // Outward scan, both sides at once; the first side to see a sign change wins.
            // `ends[0]` is the upper end reached so far, `ends[1]` the lower one.
            let mut ends = [(x0, f0); 2];
            let mut bracket = None;
            while bracket.is_none() && (ends[0].0 < b || ends[1].0 > -b) {
                let mut found: [Option<(f64, f64, f64, f64)>; 2] = [None, None];
                for (side, dir) in [1.0, -1.0].into_iter().enumerate() {
                    let (p, fp) = ends[side];
                    let x = (x0 + dir * offset).clamp(-b, b);
                    if x == p {
                        continue;
                    }
                    let fx = eval(x).m_tip;
                    if fx.signum() != fp.signum() || fx == 0.0 {
                        found[side] = Some((p, fp, x, fx));
                    }
                    ends[side] = (x, fx);
                }
                let distance = |c: &(f64, f64, f64, f64)| {
                    let (p, fp, x, fx) = *c;
                    let root = if fx == fp {
                        x
                    } else {
                        p - fp * (x - p) / (fx - fp)
                    };
                    (root - x0).abs()
                };
                bracket = match found {
                    [Some(u), Some(d)] => Some(if distance(&u) <= distance(&d) { u } else { d }),
                    [Some(u), None] => Some(u),
                    [None, d] => d,
                };
                offset = if offset < b / 16.0 {
                    2.0 * offset
                } else {
                    offset + b / 16.0
                };
            }
            let (p, fp, x, fx) = bracket.ok_or(KirchhoffError::NoEquilibrium)?;
            if fx == 0.0 {
                x
            } else {
                self.refine(p, fp, x, fx)?
            }
        };
        let mut z = Vec::new();
        self.shoot(m0, 1.0, &self.fine, Some(&mut z));
        if z.len() == 1 {
            return Ok(z);
        }
        self.newton(z, 1.0, &self.fine)
            .map(|(z, _)| z)
            .ok_or(KirchhoffError::NotConverged {
                what: "the multiple-shooting polish",
            })
    }

    /// Safeguarded Newton on a sign-changing bracket `[p, x]` of single shooting.
    fn refine(&self, p: f64, fp: f64, x: f64, fx: f64) -> Result<f64, KirchhoffError> {
        let (mut neg, mut pos) = if fp < 0.0 { (p, x) } else { (x, p) };
        let tiny = 1e-300 + f64::EPSILON * 1e-6 * self.moment_bound;
        // Start from the secant estimate.
        let mut m = p - fp * (x - p) / (fx - fp);
        let mut last_step = (x - p).abs();
        for _ in 0..200 {
            let shot = self.shoot(m, 1.0, &self.fine, None);
            let f = shot.m_tip;
            if f == 0.0 {
                return Ok(m);
            }
            if f < 0.0 {
                neg = m;
            } else {
                pos = m;
            }
            let (lo, hi) = if neg < pos { (neg, pos) } else { (pos, neg) };
            // (An overflowing slope, on absurdly long soft rods, leaves bisection.)
            let newton = if shot.slope.is_finite() && shot.slope != 0.0 {
                m - f / shot.slope
            } else {
                f64::NAN
            };
            let next = if newton > lo && newton < hi && (newton - m).abs() < 0.5 * last_step {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let dm = (next - m).abs();
            last_step = dm.max(f64::MIN_POSITIVE);
            m = next;
            if dm <= 2.0 * f64::EPSILON * m.abs() + tiny || hi - lo <= tiny {
                return Ok(m);
            }
        }
        Err(KirchhoffError::NotConverged {
            what: "the bracketed root search",
        })
    }

    /// Records the shape at the unknowns `z`.
    pub(super) fn finish(&self, z: &[f64], load: f64) -> Result<Shape, KirchhoffError> {
        let grid = &self.fine;
        let total: usize = grid.steps.iter().sum::<usize>() + grid.steps.len() + 2;
        let mut samples = Vec::with_capacity(total);
        samples.push(Sample {
            arc_length_m: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            angle_rad: self.rod.base_angle_rad,
            moment_n_m: z[0],
        });
        let last = grid.segments.len() - 1;
        let (mut jacobi, mut position) = ((0.0, 1.0), (0.0, 0.0));
        let (mut stable, mut defect, mut residual) = (true, 0.0f64, 0.0);
        for j in 0..=last {
            let y0 = self.start(z, j, jacobi, position);
            let (e, positive) = self.run(grid, j, load, y0, Some(&mut samples));
            stable &= positive;
            jacobi = (e[8], e[9]);
            position = (e[2], e[3]);
            if j < last {
                defect = defect
                    .max((e[0] - z[2 * j + 1]).abs())
                    .max((e[1] - z[2 * j + 2]).abs() / self.moment_scale);
            } else {
                residual = e[1];
            }
        }
        stable &= jacobi.1 > 0.0;
        let reached = defect <= 1e-9 && residual.abs() <= 1e-9 * self.moment_scale;
        if !reached {
            return Err(KirchhoffError::NotConverged {
                what: "the shooting (equilibrium not reached)",
            });
        }
        let mut flex = Vec::with_capacity(grid.steps.len());
        let mut sections = Vec::with_capacity(grid.steps.len());
        let pose = |s: &Sample| Pose {
            x_m: s.x_m,
            y_m: s.y_m,
            angle_rad: s.angle_rad,
        };
        let mut first = if self.rod.base_offset_m > 0.0 { 1 } else { 0 };
        for (k, &n) in grid.steps.iter().enumerate() {
            let start = &samples[first];
            flex.push(FlexRecord {
                part: self.flex(k, load),
                w_plate_end: self.w_plate_end[k],
                s0: start.arc_length_m,
                steps: n,
                first,
            });
            sections.push(SectionPoses {
                start: pose(start),
                flexible_end: pose(&samples[first + n]),
                plate_end: pose(&samples[first + n + 1]),
            });
            first += n + 1;
        }
        let tip = sections
            .last()
            .map(|s| s.plate_end)
            .ok_or(KirchhoffError::InvalidInput {
                what: "sections".into(),
                reason: "at least one section is needed",
            })?;
        Ok(Shape {
            tip,
            sections,
            base_moment_n_m: z[0],
            tip_moment_residual_n_m: residual,
            stable,
            rod: self.rod.clone(),
            flex,
            samples,
            integrator: self.integrator,
        })
    }
}

/// Solves `a x = b` in place (`a` row-major `n × n`, `b` becomes `x`) by Gaussian
/// elimination with partial pivoting; `false` if `a` is singular. Partial pivoting, not
/// the block recursion of the shooting chain, is what keeps multiple shooting well
/// conditioned.
fn solve_dense(a: &mut [f64], b: &mut [f64]) -> bool {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .unwrap_or(c);
        if a[p * n + c] == 0.0 || !a[p * n + c].is_finite() {
            return false;
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            b.swap(p, c);
        }
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            if f != 0.0 {
                for k in c..n {
                    a[r * n + k] -= f * a[c * n + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut s = b[c];
        for k in c + 1..n {
            s -= a[c * n + k] * b[k];
        }
        b[c] = s / a[c * n + c];
    }
    true
}
