//! Reproducible, multi-threaded Monte Carlo over the pressure box.
//!
//! **Reproducibility.** Sample `i`'s pressures come from its own SplitMix64 stream seeded
//! from `(seed, i)` ([`sample_pressures_pa`]), so they depend on neither the thread count nor
//! the order in which samples are solved, and each cold solve is deterministic. The samples
//! are handed to the caller's callback **in index order** on the calling thread, so a CSV
//! written from it is byte-identical for a given seed whatever the machine.
//!
//! **Parallelism.** Samples are cut into fixed chunks of [`CHUNK`]; worker threads
//! (`std::thread::scope`, one per core by default) claim chunks from an atomic counter and
//! send finished ones to the calling thread, which re-orders them. Workers stay at most
//! [`WINDOW`] chunks ahead of the oldest chunk not yet handed out, so memory is bounded by
//! `WINDOW · CHUNK` samples, not by the sample count.

use std::collections::BTreeMap;
use std::num::NonZeroUsize;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Condvar, Mutex, PoisonError};

use ancf_core::{Robot, Solution, SolveError, Solver, DEFAULT_NODE_CAPACITY, MAX_SECTIONS};

use crate::WorkspaceError;

/// Samples per work unit. Fixed (not derived from the thread count), so that the optional warm
/// starts, which chain inside a chunk, give the same answers on any machine.
pub const CHUNK: usize = 128;

/// Most chunks a worker may run ahead of the oldest chunk not yet handed to the callback.
pub const WINDOW: usize = 16;

/// How to sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MonteCarlo {
    /// Number of pressure samples.
    pub samples: usize,
    /// Seed of the pressure streams.
    pub seed: u64,
    /// Worker threads; `None` uses `std::thread::available_parallelism()`. The results do not
    /// depend on it.
    pub threads: Option<NonZeroUsize>,
    /// Warm-start each solve from the previous sample of its chunk, visiting the chunk's
    /// samples along a Hilbert curve in pressure space (falling back to a cold solve when a
    /// warm one fails). Faster, still reproducible, but an answer can depend on its
    /// neighbours: a warm solve follows the load path from the previous equilibrium, which can
    /// end on another stable branch than the cold solve from the unloaded robot where the
    /// robot is bistable. Off by default.
    pub warm_start: bool,
}

impl Default for MonteCarlo {
    /// 20 000 samples, seed 1, all cores, cold solves.
    fn default() -> Self {
        MonteCarlo {
            samples: 20_000,
            seed: 1,
            threads: None,
            warm_start: false,
        }
    }
}

/// What became of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// A stable equilibrium: the tip position, m, and how many snap-throughs the load path
    /// met on the way (see [`ancf_core::SolverOptions::snap_through`]).
    Reached {
        /// Tip `(x, y)`, m.
        tip_m: [f64; 2],
        /// Snap-throughs along the load path.
        snap_throughs: usize,
        /// `∂(x, y)/∂P̄_i`, m/Pa, per section `i` (the actuation Jacobian's tip rows, paper
        /// eq. 33, times the torque per signed pressure of the chamber in use); `None` where
        /// the tangent is singular.
        tip_jacobian_m_per_pa: Option<[[f64; 2]; MAX_SECTIONS]>,
    },
    /// The solver converged to an equilibrium that is not stable (not a reachable pose).
    Unstable {
        /// Tip `(x, y)`, m.
        tip_m: [f64; 2],
    },
    /// The solver failed.
    Failed(SolveError),
}

/// One sample: its pressures and what the solver made of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Index, 0-based.
    pub index: usize,
    pressures_pa: [f64; MAX_SECTIONS],
    sections: usize,
    /// The result.
    pub outcome: Outcome,
}

impl Sample {
    /// Signed pressure per section, Pa (`+` chamber 1, `−` chamber 2).
    pub fn pressures_pa(&self) -> &[f64] {
        &self.pressures_pa[..self.sections]
    }

    /// The tip, m, when the sample reached a stable equilibrium.
    pub fn tip_m(&self) -> Option<[f64; 2]> {
        match self.outcome {
            Outcome::Reached { tip_m, .. } => Some(tip_m),
            _ => None,
        }
    }
}

/// Counts of a finished run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunStats {
    /// Samples handed to the callback.
    pub samples: usize,
    /// Samples that reached a stable equilibrium.
    pub reached: usize,
    /// Samples that did not (solver failures and unstable equilibria).
    pub failed: usize,
    /// Of `failed`, those whose equilibrium was unstable.
    pub unstable: usize,
    /// Of `reached`, those whose load path snapped through at least once.
    pub snapped: usize,
    /// Newton iterations, all samples.
    pub iterations: u64,
    /// Threads used.
    pub threads: usize,
}

/// SplitMix64's output function (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64: tiny, fast, passes BigCrush; enough for sampling a box.
#[derive(Clone, Copy, Debug)]
struct SplitMix64(u64);

impl SplitMix64 {
    /// The stream of sample `index` under `seed`: seeds are mixed twice so that neighbouring
    /// indices (or seeds) start far apart, and no stream is a shifted copy of another's.
    fn for_sample(seed: u64, index: usize) -> Self {
        SplitMix64(mix64(seed.wrapping_mul(GOLDEN) ^ mix64(index as u64)))
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix64(self.0)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The signed pressures of sample `index` under `seed`, Pa: uniform over each section's range,
/// `[−P_max, P_max)` for a two-chamber section (both chambers, one at a time), `[0, P_max)`
/// for a single-chamber one.
pub fn sample_pressures_pa(robot: &Robot<f64>, seed: u64, index: usize) -> [f64; MAX_SECTIONS] {
    let mut rng = SplitMix64::for_sample(seed, index);
    let mut p = [0.0; MAX_SECTIONS];
    for (v, s) in p.iter_mut().zip(robot.sections()) {
        let u = rng.next_f64();
        *v = if s.chambers >= 2 {
            s.max_pressure_pa * (2.0 * u - 1.0)
        } else {
            s.max_pressure_pa * u
        };
    }
    p
}

type CliSolver = Solver<f64, DEFAULT_NODE_CAPACITY>;

fn outcome(
    solver: &CliSolver,
    pressures_pa: &[f64],
    result: &Result<Solution<f64, DEFAULT_NODE_CAPACITY>, SolveError>,
) -> Outcome {
    match result {
        Ok(sol) => {
            let t = sol.tip();
            if sol.stable {
                Outcome::Reached {
                    tip_m: [t.x_m, t.y_m],
                    snap_throughs: sol.snap_throughs,
                    tip_jacobian_m_per_pa: tip_jacobian(solver, pressures_pa, sol),
                }
            } else {
                Outcome::Unstable {
                    tip_m: [t.x_m, t.y_m],
                }
            }
        }
        Err(e) => Outcome::Failed(*e),
    }
}

/// `∂tip/∂P̄_i` from the actuation Jacobian: `∂M_i/∂P̄_i` is the slope of the chamber curve
/// ([`ancf_core::Section::torque_slope_n_m_per_pa`]; `S_1` for `P̄_i ≥ 0` and `−S_2` below
/// when the chambers are linear).
fn tip_jacobian(
    solver: &CliSolver,
    pressures_pa: &[f64],
    sol: &Solution<f64, DEFAULT_NODE_CAPACITY>,
) -> Option<[[f64; 2]; MAX_SECTIONS]> {
    let jac = solver.actuation_jacobian(sol).ok()?;
    let mut out = [[0.0; 2]; MAX_SECTIONS];
    for (i, (s, p)) in solver
        .robot()
        .sections()
        .iter()
        .zip(pressures_pa)
        .enumerate()
    {
        let p = if s.chambers < 2 { p.max(0.0) } else { *p };
        let slope = s.torque_slope_n_m_per_pa(p);
        out[i] = [jac.tip[0][i] * slope, jac.tip[1][i] * slope];
    }
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}

/// Position along a Hilbert curve of order 16 of a point in the unit square (for the visiting
/// order of warm starts: consecutive samples are close in pressure space).
fn hilbert_index(x: f64, y: f64) -> u64 {
    const ORDER: u32 = 16;
    let n = 1u64 << ORDER;
    let q = |v: f64| ((v.clamp(0.0, 1.0) * (n - 1) as f64) as u64).min(n - 1);
    let (mut x, mut y) = (q(x), q(y));
    let mut d = 0u64;
    let mut s = n / 2;
    while s > 0 {
        let rx = u64::from(x & s > 0);
        let ry = u64::from(y & s > 0);
        d += s * s * ((3 * rx) ^ ry);
        // Rotate the quadrant.
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// Solves chunk `c`: samples `c·CHUNK ..` (cold, or warm along a Hilbert order).
fn solve_chunk(
    solver: &CliSolver,
    robot: &Robot<f64>,
    payload_kg: f64,
    mc: &MonteCarlo,
    c: usize,
    iterations: &mut u64,
) -> Vec<Sample> {
    let first = c * CHUNK;
    let last = (first + CHUNK).min(mc.samples);
    let sections = robot.sections().len();
    let mut out: Vec<Sample> = (first..last)
        .map(|index| Sample {
            index,
            pressures_pa: sample_pressures_pa(robot, mc.seed, index),
            sections,
            outcome: Outcome::Failed(SolveError::Singular),
        })
        .collect();
    let load_of = |s: &Sample| {
        robot
            .load_from_pressures_pa(s.pressures_pa())
            .map(|l| l.with_payload_kg(payload_kg))
    };
    let mut count = |r: &Result<Solution<f64, DEFAULT_NODE_CAPACITY>, SolveError>| {
        if let Ok(s) = r {
            *iterations += s.iterations as u64;
        }
    };
    if !mc.warm_start {
        for s in &mut out {
            // Sampled pressures are within the limits by construction.
            let r = match load_of(s) {
                Ok(load) => solver.solve(&load),
                Err(_) => Err(SolveError::InvalidLoad {
                    field: "pressures",
                    reason: "outside the section's range",
                }),
            };
            count(&r);
            s.outcome = outcome(solver, s.pressures_pa(), &r);
        }
        return out;
    }
    // Warm starts along a Hilbert curve through the first two sections' pressures.
    let unit = |p: f64, i: usize| {
        let s = &robot.sections()[i];
        if s.chambers >= 2 {
            0.5 + 0.5 * p / s.max_pressure_pa
        } else {
            p / s.max_pressure_pa
        }
    };
    let mut order: Vec<(u64, usize)> = out
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let p = s.pressures_pa();
            let x = unit(p[0], 0);
            let y = if p.len() > 1 { unit(p[1], 1) } else { 0.0 };
            (hilbert_index(x, y), k)
        })
        .collect();
    order.sort_unstable();
    let mut previous: Option<Solution<f64, DEFAULT_NODE_CAPACITY>> = None;
    for (_, k) in order {
        let Ok(load) = load_of(&out[k]) else {
            continue;
        };
        let mut r = match &previous {
            Some(prev) => solver.solve_from(prev, &load),
            None => solver.solve(&load),
        };
        if r.as_ref().map_or(true, |s| !s.stable) && previous.is_some() {
            r = solver.solve(&load);
        }
        count(&r);
        out[k].outcome = outcome(solver, out[k].pressures_pa(), &r);
        previous = match r {
            Ok(s) if s.stable => Some(s),
            _ => None,
        };
    }
    out
}

/// Runs the Monte Carlo for one payload and hands every sample, in index order, to
/// `on_sample` (on the calling thread). Return `ControlFlow::Break(())` from it to stop early
/// (the stats then count the samples handed out so far).
///
/// Errors only for setup problems: a robot with more nodes than the solver's capacity
/// ([`DEFAULT_NODE_CAPACITY`]), a bad payload, no samples asked for. Solver failures of
/// single samples are [`Outcome::Failed`].
pub fn run(
    robot: &Robot<f64>,
    payload_kg: f64,
    mc: &MonteCarlo,
    mut on_sample: impl FnMut(&Sample) -> ControlFlow<()>,
) -> Result<RunStats, WorkspaceError> {
    if !(payload_kg.is_finite() && payload_kg >= 0.0) {
        return Err(WorkspaceError::InvalidPayload { payload_kg });
    }
    if mc.samples == 0 {
        return Err(WorkspaceError::NoSamples);
    }
    let solver = CliSolver::new(robot).map_err(WorkspaceError::Solver)?;
    let chunks = mc.samples.div_ceil(CHUNK);
    let threads = mc
        .threads
        .or_else(|| std::thread::available_parallelism().ok())
        .map_or(1, NonZeroUsize::get)
        .min(chunks)
        .max(1);

    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Chunks handed out so far, guarded for the workers' look-ahead window.
    let emitted = Mutex::new(0usize);
    let advanced = Condvar::new();
    let (tx, rx) = mpsc::channel::<(usize, Vec<Sample>, u64)>();
    let mut stats = RunStats {
        threads,
        ..RunStats::default()
    };

    std::thread::scope(|scope| {
        for _ in 0..threads {
            let tx = tx.clone();
            let (solver, next, stop, emitted, advanced) =
                (&solver, &next, &stop, &emitted, &advanced);
            scope.spawn(move || loop {
                let c = next.fetch_add(1, Ordering::Relaxed);
                if c >= chunks || stop.load(Ordering::Relaxed) {
                    break;
                }
                {
                    let mut e = emitted.lock().unwrap_or_else(PoisonError::into_inner);
                    while c >= *e + WINDOW && !stop.load(Ordering::Relaxed) {
                        e = advanced.wait(e).unwrap_or_else(PoisonError::into_inner);
                    }
                }
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let mut iterations = 0;
                let samples = solve_chunk(solver, robot, payload_kg, mc, c, &mut iterations);
                if tx.send((c, samples, iterations)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut pending = BTreeMap::new();
        let mut want = 0usize;
        'receive: for (c, samples, iterations) in rx.iter() {
            stats.iterations += iterations;
            pending.insert(c, samples);
            while let Some(samples) = pending.remove(&want) {
                for s in &samples {
                    stats.samples += 1;
                    match s.outcome {
                        Outcome::Reached { snap_throughs, .. } => {
                            stats.reached += 1;
                            if snap_throughs > 0 {
                                stats.snapped += 1;
                            }
                        }
                        Outcome::Unstable { .. } => {
                            stats.failed += 1;
                            stats.unstable += 1;
                        }
                        Outcome::Failed(_) => stats.failed += 1,
                    }
                    if on_sample(s).is_break() {
                        stop.store(true, Ordering::Relaxed);
                        let _lock = emitted.lock().unwrap_or_else(PoisonError::into_inner);
                        advanced.notify_all();
                        break 'receive;
                    }
                }
                want += 1;
                *emitted.lock().unwrap_or_else(PoisonError::into_inner) = want;
                advanced.notify_all();
            }
        }
        // Dropping the receiver makes any worker's next send fail, so all of them end.
        drop(rx);
    });
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_and_are_uniform() {
        let robot = Robot::paper();
        let a = sample_pressures_pa(&robot, 1, 0);
        let b = sample_pressures_pa(&robot, 1, 1);
        let c = sample_pressures_pa(&robot, 2, 0);
        assert_ne!(a, b);
        assert_ne!(a, c);
        let n = 20_000;
        let mean: f64 = (0..n)
            .map(|i| sample_pressures_pa(&robot, 7, i)[0] / 200e3)
            .sum::<f64>()
            / n as f64;
        // Uniform on [-1, 1): standard deviation of the mean is 1/sqrt(3n) = 0.004.
        assert!(mean.abs() < 0.02, "{mean}");
    }

    #[test]
    fn hilbert_order_makes_a_short_path() {
        assert_eq!(hilbert_index(0.0, 0.0), 0);
        let mut rng = SplitMix64::for_sample(3, 0);
        let pts: Vec<(f64, f64)> = (0..1000)
            .map(|_| (rng.next_f64(), rng.next_f64()))
            .collect();
        let length = |p: &[(f64, f64)]| {
            p.windows(2)
                .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
                .sum::<f64>()
        };
        let mut sorted = pts.clone();
        sorted.sort_by_key(|&(x, y)| hilbert_index(x, y));
        // Random order: ~0.52 per step; a space-filling order: ~1/sqrt(n) per step.
        assert!(
            length(&sorted) < 0.1 * length(&pts),
            "{} vs {}",
            length(&sorted),
            length(&pts)
        );
    }
}
