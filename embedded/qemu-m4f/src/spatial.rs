//! The spatial checks: the two-section, three-chamber arm (src/spatial_arm.rs) in `f32` —
//! cold solves (src/cases.rs), a warm 1 kPa step and a cold plus a warm `SpatialInverse`
//! step — against the `f64` answers that build.rs computed on the host.
//!
//! Each part runs in its own never-inlined function, so their solvers (a `SpatialSolver<f32>`
//! is 18.8 KB, mostly 36 × 36 matrices; a `SpatialInverse` holds one, and no copy while it
//! solves) use the same stack region one after the other instead of all living in one
//! frame. Everything is on the stack (no heap, no statics), so the stack high-water mark is
//! the RAM the spatial solver needs.

use ancf_core::nalgebra::{ComplexField, Vector3};
use ancf_core::{
    SpatialError, SpatialInverse, SpatialInverseError, SpatialInverseSolution, SpatialSolution,
    SpatialSolver,
};
use cortex_m_semihosting::hprintln;

use super::{measure, stack_depth_here, Checks, Clock, StackMarks, TIP_TOL_M};
use crate::cases::*;
use crate::spatial_arm::spatial_arm;

/// One f64 reference spatial solution (computed on the host by build.rs).
pub struct SpatialRef {
    tip_m: [f64; 3],
    iterations: usize,
}

/// One f64 reference spatial inverse solution.
pub struct SpatialInvRef {
    tip: SpatialRef,
    pressures_kpa: [f64; 6],
    forward_solves: usize,
}

include!(concat!(env!("OUT_DIR"), "/spatial_reference.rs"));

/// Largest accepted difference between f32 and f64 inverse pressures, kPa.
///
/// The tip moves about 1.5 mm per kPa (≈ 0.3 m over 200 kPa), so 0.1 kPa is the same order
/// as the 1e-4 m tip tolerance, as for the planar inverse (100 Pa).
pub const SPATIAL_PRESSURE_TOL_KPA: f64 = 0.1;
/// A budget the spatial checks' stack must stay within (counted from the top of the stack,
/// so with main's 14.5 KB frame of planar results): what a Cortex-M4F part with 128 KiB of
/// RAM (e.g. STM32F411) can spare. A 64 KiB part is too small for the inverse (see the
/// stack report at the end of the run).
pub const SPATIAL_STACK_BUDGET_BYTES: usize = 96 * 1024;

/// Distance between an f32 point and an f64 one, m (in f64).
fn distance(a: &Vector3<f32>, b: &[f64; 3]) -> f64 {
    let d = [a.x as f64 - b[0], a.y as f64 - b[1], a.z as f64 - b[2]];
    ComplexField::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
}

fn f32s<const K: usize>(p: &[f64; K]) -> [f32; K] {
    p.map(|x| x as f32)
}

/// Runs all spatial checks, then reports the worst tip difference and the stack marks.
pub fn run(checks: &mut Checks, clock: &Clock) {
    let mut stack = StackMarks::new();
    stack.note("main's frame at the spatial checks", stack_depth_here());
    let mut worst = 0.0f64;
    forward(checks, clock, &mut stack, &mut worst);
    inverse(checks, clock, &mut stack, &mut worst);
    hprintln!(
        "spatial: worst f32 tip |d| {:.2e} m (limit {:.0e} m)",
        worst,
        TIP_TOL_M
    );
    let deepest = stack.report();
    checks.check(
        deepest <= SPATIAL_STACK_BUDGET_BYTES,
        format_args!(
            "spatial stack high-water mark {deepest} bytes (budget {SPATIAL_STACK_BUDGET_BYTES})"
        ),
    );
    hprintln!(
        "sizes: SpatialSolver<f32> {} B, SpatialSolution<f32> {} B, SpatialInverse<f32> {} B",
        core::mem::size_of::<SpatialSolver<f32>>(),
        core::mem::size_of::<SpatialSolution<f32>>(),
        core::mem::size_of::<SpatialInverse<f32>>()
    );
}

fn report_forward(
    checks: &mut Checks,
    what: Label<'_>,
    res: Result<SpatialSolution<f32>, SpatialError>,
    r: &SpatialRef,
    insns: u64,
    worst: &mut f64,
) -> Option<SpatialSolution<f32>> {
    match res {
        Ok(s) => {
            let t = s.tip.position_m;
            let d = distance(&t, &r.tip_m);
            *worst = worst.max(d);
            checks.check(
                d <= TIP_TOL_M && s.stable,
                format_args!(
                    "spatial {what}: tip ({:.4}, {:.4}, {:.4}) mm, f64 ({:.4}, {:.4}, {:.4}) mm, \
                     |d| {:.2e} m; iterations f32 {} / f64 {}; {} instructions",
                    t.x * 1e3,
                    t.y * 1e3,
                    t.z * 1e3,
                    r.tip_m[0] * 1e3,
                    r.tip_m[1] * 1e3,
                    r.tip_m[2] * 1e3,
                    d,
                    s.iterations,
                    r.iterations,
                    insns
                ),
            );
            Some(s)
        }
        Err(e) => {
            checks.check(false, format_args!("spatial {what}: {e}"));
            None
        }
    }
}

/// A check's label: the pressures (and payload) it was solved at.
struct Label<'a> {
    kind: &'a str,
    p_kpa: &'a [f64; 6],
    payload_kg: f64,
}

impl core::fmt::Display for Label<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let p = self.p_kpa;
        write!(
            f,
            "{} ({:.0}, {:.0}, {:.0} | {:.0}, {:.0}, {:.0}) kPa, {:.0} g",
            self.kind,
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            self.payload_kg * 1e3
        )
    }
}

/// Cold solves, then the warm step from one of them.
#[inline(never)]
fn forward(checks: &mut Checks, clock: &Clock, stack: &mut StackMarks, worst: &mut f64) {
    stack.note("spatial forward's frame (a solver)", stack_depth_here());
    let mut cold_stack = 0;
    for (k, ((p, m), r)) in SPATIAL_COLD.iter().zip(SPATIAL_COLD_REF.iter()).enumerate() {
        let robot = match spatial_arm::<f32>(*m) {
            Ok(robot) => robot,
            Err(e) => {
                checks.check(false, format_args!("spatial arm: {e}"));
                return;
            }
        };
        let mut solver = SpatialSolver::new(robot);
        let pf = f32s(p);
        let run = measure(clock, || solver.solve_cold(&pf));
        cold_stack = cold_stack.max(run.stack_bytes);
        let label = Label {
            kind: "cold",
            p_kpa: p,
            payload_kg: *m,
        };
        let cold = report_forward(checks, label, run.value, r, run.insns, worst);
        if let (Some(s), SPATIAL_IN_PLANE_CASE) = (&cold, k) {
            let y = s.tip.position_m.y;
            checks.check(
                (y as f64).abs() <= SPATIAL_EXACT_TOL_M,
                format_args!(
                    "spatial in-plane case stays in the x-z plane: tip y {:.2e} m (limit {:.0e} m)",
                    y, SPATIAL_EXACT_TOL_M
                ),
            );
        }
        if let (Some(s), SPATIAL_STRAIGHT_CASE) = (&cold, k) {
            let d = distance(&s.tip.position_m, &[0.0, 0.0, -SPATIAL_LENGTH_M]);
            checks.check(
                d <= SPATIAL_EXACT_TOL_M,
                format_args!(
                    "spatial arm hangs straight: tip |d| {:.2e} m from (0, 0, -{:.4}) m (limit \
                     {:.0e} m)",
                    d, SPATIAL_LENGTH_M, SPATIAL_EXACT_TOL_M
                ),
            );
        }
        if k != SPATIAL_WARM_FROM {
            continue;
        }
        let Some(s0) = cold else {
            checks.check(
                false,
                format_args!("spatial warm step: no cold start solution"),
            );
            continue;
        };
        let mut q = *p;
        for (a, d) in q.iter_mut().zip(SPATIAL_WARM_STEP_KPA) {
            *a += d;
        }
        let qf = f32s(&q);
        let run = measure(clock, || solver.solve(&qf));
        stack.note("spatial warm solve", run.stack_bytes);
        let label = Label {
            kind: "warm step to",
            p_kpa: &q,
            payload_kg: *m,
        };
        let warm = report_forward(
            checks,
            label,
            run.value,
            &SPATIAL_WARM_REF,
            run.insns,
            worst,
        );
        if let Some(w) = warm {
            checks.check(
                w.iterations < s0.iterations,
                format_args!(
                    "spatial warm step takes fewer iterations than cold: {} < {}",
                    w.iterations, s0.iterations
                ),
            );
        }
    }
    stack.note("spatial cold solve", cold_stack);
}

/// A cold inverse (from zero pressure) to a cold case's f64 tip, then one warm tracking step.
#[inline(never)]
fn inverse(checks: &mut Checks, clock: &Clock, stack: &mut StackMarks, worst: &mut f64) {
    let (_, m) = SPATIAL_COLD[SPATIAL_INVERSE_CASE];
    // Borrowed inside the Result rather than moved out of it: one 20 KB copy less in this
    // frame.
    let mut made = spatial_arm::<f32>(m)
        .map_err(SpatialInverseError::from)
        .and_then(|r| SpatialInverse::new(r, &[SPATIAL_LIMIT_KPA as f32; 6]));
    let inv = match &mut made {
        Ok(inv) => inv,
        Err(e) => {
            checks.check(false, format_args!("spatial inverse: {e}"));
            return;
        }
    };
    stack.note(
        "spatial inverse's frame (a SpatialInverse)",
        stack_depth_here(),
    );
    for (k, (r, target)) in SPATIAL_INVERSE_REF
        .iter()
        .zip(SPATIAL_INVERSE_TARGET_M.iter())
        .enumerate()
    {
        let what = if k == 0 {
            "spatial inverse (cold, from 0 kPa)"
        } else {
            let d = SPATIAL_INVERSE_STEP_M;
            hprintln!(
                "spatial inverse: the target moves ({:.1}, {:.1}, {:.1}) mm",
                d[0] * 1e3,
                d[1] * 1e3,
                d[2] * 1e3
            );
            "spatial inverse step (warm)"
        };
        let tf = Vector3::from(f32s(target));
        let run = measure(clock, || inv.solve(tf));
        stack.note(
            if k == 0 {
                "spatial inverse cold"
            } else {
                "spatial inverse warm"
            },
            run.stack_bytes,
        );
        report_inverse(checks, what, run.value, r, target, run.insns, worst);
    }
}

fn report_inverse(
    checks: &mut Checks,
    what: &str,
    res: Result<SpatialInverseSolution<f32>, SpatialInverseError>,
    r: &SpatialInvRef,
    target: &[f64; 3],
    insns: u64,
    worst: &mut f64,
) {
    match res {
        Ok(sol) => {
            let t = sol.equilibrium.tip.position_m;
            let d = distance(&t, &r.tip.tip_m);
            let to_target = distance(&t, target);
            *worst = worst.max(d);
            let p = sol.pressures_kpa();
            let mut dp = 0.0f64;
            for (a, b) in p.iter().zip(r.pressures_kpa) {
                dp = dp.max((*a as f64 - b).abs());
            }
            checks.check(
                d <= TIP_TOL_M
                    && to_target <= TIP_TOL_M
                    && dp <= SPATIAL_PRESSURE_TOL_KPA
                    && sol.equilibrium.stable,
                format_args!(
                    "{what}: pressures ({:.3}, {:.3}, {:.3} | {:.3}, {:.3}, {:.3}) kPa, f64 \
                     ({:.3}, {:.3}, {:.3} | {:.3}, {:.3}, {:.3}) kPa, max diff {:.4} kPa; tip \
                     |d| {:.2e} m, to target {:.2e} m; forward solves f32 {} / f64 {}; {} \
                     instructions",
                    p[0],
                    p[1],
                    p[2],
                    p[3],
                    p[4],
                    p[5],
                    r.pressures_kpa[0],
                    r.pressures_kpa[1],
                    r.pressures_kpa[2],
                    r.pressures_kpa[3],
                    r.pressures_kpa[4],
                    r.pressures_kpa[5],
                    dp,
                    d,
                    to_target,
                    sol.forward_solves,
                    r.forward_solves,
                    insns
                ),
            );
        }
        Err(e) => checks.check(false, format_args!("{what}: {e}")),
    }
}
