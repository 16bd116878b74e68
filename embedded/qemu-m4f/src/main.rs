//! The `no_std`, heap-free ancf-core solver in **f32 on a Cortex-M4F** (QEMU `mps2-an386`).
//!
//! Runs, all in `f32` on the hardware FPU, the paper robot's cold forward solves
//! (src/cases.rs), a warm-started 1 kPa step, a warm-started inverse trajectory step
//! (`inverse_from`), an 81-entry atlas (81 more cold solves over the pressure box) and an
//! atlas-seeded cold inverse, and compares every result with the `f64` solution that
//! build.rs computed on the host with the same ancf-core (so the references are never stale).
//! Then the same for the spatial arm (src/spatial.rs: two sections with three chambers
//! each; cold solves in and out of plane and with a payload, a warm step, a cold and a warm
//! `SpatialInverse` step, plus two closed-form checks). Tips must agree within 1e-4 m. Prints one line per check and exits through semihosting
//! with success only when no check failed; a panic or a fault exits with failure too. Run
//! it with `bash scripts/test-embedded.sh` (or `cargo run --release` from this directory).
//!
//! Also reports the stack high-water mark (cortex-m-rt's `paint-stack` fills the stack
//! region with 0xCCCC_CCCC before `main`; the lowest overwritten word marks the deepest use)
//! and the instructions per solve, counted by SysTick while QEMU runs with `-icount shift=0`
//! (QEMU is not cycle-accurate: it executes one instruction per 2^shift ns of virtual time,
//! so SysTick measures *instructions*; real M4 cycles are somewhat more — FP divide and sqrt
//! take 14 cycles, loads 2, taken branches 2–4 — and depend on flash wait states).

#![no_std]
#![no_main]

use core::fmt;
use core::sync::atomic::{AtomicU32, Ordering};

use ancf_core::nalgebra::ComplexField;
use ancf_core::{Atlas, Load, Robot, Solution, Solver, Target};
use cortex_m::peripheral::{syst::SystClkSource, SCB, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};
use panic_semihosting as _;

mod cases;
use cases::*;
mod spatial;
mod spatial_arm;

/// One f64 reference solution (computed on the host by build.rs).
struct Ref {
    x_m: f64,
    y_m: f64,
    iterations: usize,
}

/// One f64 reference inverse solution.
struct InvRef {
    tip: Ref,
    pressures_pa: (f64, f64),
}

include!(concat!(env!("OUT_DIR"), "/reference.rs"));

/// Node capacity: the paper robot has 4 + 4 elements, 9 nodes.
const N: usize = 9;
/// Largest accepted distance between an f32 tip and its f64 reference, m. The f32 forward
/// solves land within ~1e-6 m (f32 resolves the 0.3 m arm to 3e-8 m; the residual test
/// scales with √ε); the f32 inverses stop within their tolerance 0.1 √ε L ≈ 1e-5 m of the
/// target, so 1e-4 m leaves a 10× margin while a 0.1 kPa pressure error (≈ 1e-4 m of tip)
/// already fails.
const TIP_TOL_M: f64 = 1e-4;
/// Largest accepted difference between f32 and f64 inverse pressures, Pa. The tip moves by
/// about 1.5 µm per Pa at most over the pressure box (≈ 0.3 m of travel over 200 kPa), so
/// 100 Pa is the same order as the 1e-4 m tip tolerance (0.05 % of the 200 kPa range).
const PRESSURE_TOL_PA: f64 = 100.0;
/// A check that is known to fail, counted as ignored with this reason while it does (none now:
/// the f32 forward-consistency tolerance of `inverse_all` was fixed in ancf-core).
const ATLAS_INVERSE_KNOWN_ISSUE: Option<&str> = None;
/// A budget the stack must stay within: what a small Cortex-M4F part (e.g. 64 KiB of RAM)
/// can spare.
const STACK_BUDGET_BYTES: usize = 32 * 1024;

// ---------------------------------------------------------------------------------------
// Instruction counting with SysTick (24 bits at the 25 MHz core clock of mps2-an386; the
// wraps are counted by the SysTick exception).

const RELOAD: u32 = 0x00FF_FFFF;
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// SysTick ticks since it was started.
fn ticks() -> u64 {
    cortex_m::interrupt::free(|_| {
        let mut wraps = WRAPS.load(Ordering::Relaxed) as u64;
        let mut current = SYST::get_current();
        if SCB::is_pendst_pending() {
            // Wrapped but not yet counted (interrupts are masked here): read again, after
            // the wrap for sure.
            current = SYST::get_current();
            wraps += 1;
        }
        (wraps << 24) + (RELOAD - current) as u64
    })
}

/// Exactly `2 n` instructions (`subs`, `bne`), to calibrate ticks against instructions.
#[inline(never)]
fn calibration_loop(n: u32) {
    // SAFETY: a register-only countdown loop; it touches no memory and no other register.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, {0}, #1",
            "bne 2b",
            inout(reg) n => _,
            options(nomem, nostack),
        );
    }
}

struct Clock {
    /// Instructions per SysTick tick (40 with `-icount shift=0`: 1 ns per instruction,
    /// 40 ns per tick).
    insns_per_tick: f64,
}

impl Clock {
    fn insns(&self, ticks: u64) -> u64 {
        (ticks as f64 * self.insns_per_tick + 0.5) as u64
    }
}

/// What one measured call returned and cost.
struct Measured<R> {
    value: R,
    /// Instructions executed (see [`Clock`]).
    insns: u64,
    /// Stack high-water mark during the call, bytes from the top of the stack (so it
    /// includes main's frame).
    stack_bytes: usize,
}

/// Runs `f` on a freshly painted stack; returns its result, the instructions it took and
/// the deepest stack it reached. Never inlined, so `f`'s frames stay out of main's.
#[inline(never)]
fn measure<R>(clock: &Clock, f: impl FnOnce() -> R) -> Measured<R> {
    repaint_stack();
    let t0 = ticks();
    let value = f();
    let t1 = ticks();
    Measured {
        value,
        insns: clock.insns(t1 - t0),
        stack_bytes: stack_high_water_bytes(),
    }
}

// ---------------------------------------------------------------------------------------
// Checks.

struct Checks {
    passed: usize,
    failed: usize,
    ignored: usize,
    /// While set, a failing check is a known issue: counted as ignored, not failed.
    known_issue: Option<&'static str>,
}

impl Checks {
    fn check(&mut self, ok: bool, what: fmt::Arguments<'_>) {
        if let Some(issue) = self.known_issue {
            if ok {
                self.passed += 1;
                hprintln!(
                    "check ok     {} (no longer a known issue: make it a hard check)",
                    what
                );
            } else {
                self.ignored += 1;
                hprintln!("check IGNORED {} -- known issue: {}", what, issue);
            }
        } else if ok {
            self.passed += 1;
            hprintln!("check ok     {}", what);
        } else {
            self.failed += 1;
            hprintln!("check FAILED {}", what);
        }
    }
}

/// Distance between an f32 tip and its f64 reference, m (computed in f64).
fn tip_distance(s: &Solution<f32, N>, r: &Ref) -> f64 {
    let t = s.tip();
    let (dx, dy) = (t.x_m as f64 - r.x_m, t.y_m as f64 - r.y_m);
    // f64 math on the M4F is software (libm through nalgebra), fine for reporting.
    ComplexField::hypot(dx, dy)
}

fn mm(v: f32) -> f32 {
    v * 1e3
}

fn kpa(v: f64) -> f64 {
    v * 1e-3
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    let mut checks = Checks {
        passed: 0,
        failed: 0,
        ignored: 0,
        known_issue: None,
    };
    let mut stack = StackMarks::new();

    hprintln!("ancf-core on a Cortex-M4F (QEMU mps2-an386), f32 vs host f64");

    // The FPU: present (MVFR0 single-precision field = 2) and enabled by cortex-m-rt's reset
    // handler (CPACR CP10/CP11 full access). Without it the first VFP instruction would fault.
    let cpacr = cp.SCB.cpacr.read();
    // SAFETY: MVFR0 is a read-only, word-aligned register of the System Control Space, present
    // on every Cortex-M4F; reading it has no side effect.
    let mvfr0 = unsafe { core::ptr::read_volatile(0xE000_EF40 as *const u32) };
    checks.check(
        (cpacr >> 20) & 0xF == 0xF && (mvfr0 >> 4) & 0xF == 2,
        format_args!("FPU present and enabled (CPACR {cpacr:#010x}, MVFR0 {mvfr0:#010x})"),
    );

    // SysTick on the core clock, free running.
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // Writing CVR cleared it to 0; it loads RELOAD on the next tick. Start counting after.
    while SYST::get_current() == 0 {}
    const CAL: u32 = 1_000_000;
    let t0 = ticks();
    calibration_loop(CAL);
    let cal_ticks = ticks() - t0;
    let clock = Clock {
        insns_per_tick: if cal_ticks > 0 {
            (2 * CAL) as f64 / cal_ticks as f64
        } else {
            0.0
        },
    };
    hprintln!(
        "timing: {} instructions = {} SysTick ticks ({:.2} instructions/tick; 40.00 means \
         QEMU ran with -icount shift=0, and the counts below are instructions; otherwise \
         they are meaningless)",
        2 * CAL,
        cal_ticks,
        clock.insns_per_tick
    );

    let robot = Robot::<f32>::paper();
    let solver = Solver::<f32, N>::new(&robot).unwrap();
    let load = |p1: f64, p2: f64, m: f64| -> Load<f32> {
        robot
            .load_from_pressures_pa(&[p1 as f32, p2 as f32])
            .unwrap()
            .with_payload_kg(m as f32)
    };

    stack.note(
        "main's frame (robot, solver, solutions)",
        stack_depth_here(),
    );

    // (1) Cold forward solves.
    let mut cold_stack = 0;
    let mut start: Option<Solution<f32, N>> = None;
    for (i, (&(p1, p2, m), r)) in COLD.iter().zip(COLD_REF.iter()).enumerate() {
        let run = measure(&clock, || solver.solve(&load(p1, p2, m)));
        cold_stack = cold_stack.max(run.stack_bytes);
        let insns = run.insns;
        match run.value {
            Ok(s) => {
                let d = tip_distance(&s, r);
                let t = s.tip();
                checks.check(
                    d <= TIP_TOL_M && s.stable,
                    format_args!(
                        "cold ({:.0}, {:.0}) kPa, {:.0} g: tip ({:.4}, {:.4}) mm, f64 ({:.4}, \
                         {:.4}) mm, |d| {:.2e} m; iterations f32 {} / f64 {}; {} instructions",
                        kpa(p1),
                        kpa(p2),
                        m * 1e3,
                        mm(t.x_m),
                        mm(t.y_m),
                        r.x_m * 1e3,
                        r.y_m * 1e3,
                        d,
                        s.iterations,
                        r.iterations,
                        insns
                    ),
                );
                if i == WARM_FROM {
                    start = Some(s);
                }
            }
            Err(e) => checks.check(
                false,
                format_args!(
                    "cold ({:.0}, {:.0}) kPa, {:.0} g: {e}",
                    kpa(p1),
                    kpa(p2),
                    m * 1e3
                ),
            ),
        }
    }

    stack.note("cold solve", cold_stack);

    // (2) A warm-started 1 kPa step.
    let (p1, p2, m) = COLD[WARM_FROM];
    let (q1, q2) = (p1 + WARM_STEP_PA.0, p2 + WARM_STEP_PA.1);
    let mut warm: Option<Solution<f32, N>> = None;
    if let Some(s0) = &start {
        let run = measure(&clock, || solver.solve_from(s0, &load(q1, q2, m)));
        stack.note("warm solve_from", run.stack_bytes);
        let insns = run.insns;
        match run.value {
            Ok(s) => {
                let d = tip_distance(&s, &WARM_REF);
                let t = s.tip();
                checks.check(
                    d <= TIP_TOL_M && s.stable && s.iterations < s0.iterations,
                    format_args!(
                        "warm step to ({:.0}, {:.0}) kPa, {:.0} g: tip ({:.4}, {:.4}) mm, f64 \
                         ({:.4}, {:.4}) mm, |d| {:.2e} m; iterations f32 {} / f64 {} (cold {}); \
                         {} instructions",
                        kpa(q1),
                        kpa(q2),
                        m * 1e3,
                        mm(t.x_m),
                        mm(t.y_m),
                        WARM_REF.x_m * 1e3,
                        WARM_REF.y_m * 1e3,
                        d,
                        s.iterations,
                        WARM_REF.iterations,
                        s0.iterations,
                        insns
                    ),
                );
                warm = Some(s);
            }
            Err(e) => checks.check(false, format_args!("warm step: {e}")),
        }
    } else {
        checks.check(false, format_args!("warm step: no cold start solution"));
    }

    // (3) A warm-started inverse trajectory step: the target moves from the warm tip.
    let payload = Load::<f32>::from_torques(&[0.0, 0.0])
        .unwrap()
        .with_payload_kg(m as f32);
    if let Some(w) = &warm {
        let (tx, ty) = INVERSE_TARGET_M;
        hprintln!(
            "inverse_from: the target moves ({:.1}, {:.1}) mm from the warm tip",
            INVERSE_STEP_M.0 * 1e3,
            INVERSE_STEP_M.1 * 1e3
        );
        let target = Target::position(tx as f32, ty as f32);
        let run = measure(&clock, || solver.inverse_from(w, &target, &payload));
        stack.note("inverse_from", run.stack_bytes);
        report_inverse(
            &mut checks,
            "inverse_from step",
            run.value,
            &INVERSE_REF,
            run.insns,
        );
    } else {
        checks.check(
            false,
            format_args!("inverse_from step: no warm start solution"),
        );
    }

    // (4) The atlas: 81 cold forward solves over the whole pressure box, each tip compared
    // with f64; then an atlas-seeded cold inverse.
    let (_, _, am) = COLD[ATLAS_TARGET_CASE];
    let apayload = Load::<f32>::from_torques(&[0.0, 0.0])
        .unwrap()
        .with_payload_kg(am as f32);
    let run = measure(&clock, || {
        Atlas::<f32, 81>::build(&solver, &apayload, ATLAS_PER_SECTION)
    });
    stack.note("Atlas::build", run.stack_bytes);
    let insns = run.insns;
    match run.value {
        Ok(atlas) => {
            let n = atlas.entries().len();
            // Entries are in grid order (section 1 fastest) when none was left out.
            let (mut worst, mut worst_at) = (0.0f64, 0);
            for (i, (e, &(x, y))) in atlas.entries().iter().zip(ATLAS_REF.iter()).enumerate() {
                let d = ComplexField::hypot(e.tip.x_m as f64 - x, e.tip.y_m as f64 - y);
                if d > worst {
                    (worst, worst_at) = (d, i);
                }
            }
            let per = ATLAS_PER_SECTION;
            let grid_kpa = |level: usize| -200.0 + 400.0 * level as f64 / (per - 1) as f64;
            checks.check(
                n == ATLAS_REF.len() && worst <= TIP_TOL_M,
                format_args!(
                    "atlas 9 x 9 at {:.0} g: {n} stable entries (f64 {}), worst tip |d| {:.2e} \
                     m at ({:.0}, {:.0}) kPa; {} instructions ({} per cold solve)",
                    am * 1e3,
                    ATLAS_REF.len(),
                    worst,
                    grid_kpa(worst_at % per),
                    grid_kpa(worst_at / per),
                    insns,
                    insns / (per * per) as u64
                ),
            );
            let (tx, ty) = ATLAS_TARGET_M;
            let target = Target::position(tx as f32, ty as f32);
            let run = measure(&clock, || solver.inverse(&atlas, &target));
            stack.note("inverse (atlas seeds)", run.stack_bytes);
            checks.known_issue = ATLAS_INVERSE_KNOWN_ISSUE;
            report_inverse(
                &mut checks,
                "atlas inverse",
                run.value,
                &ATLAS_INVERSE_REF,
                run.insns,
            );
            checks.known_issue = None;
        }
        Err(e) => checks.check(false, format_args!("atlas: {e}")),
    }

    // Stack high-water marks (each from the top of the stack, so they include main's frame,
    // which holds the solver, the atlas and the solutions).
    let deepest = stack.report();
    checks.check(
        deepest <= STACK_BUDGET_BYTES,
        format_args!("stack high-water mark {deepest} bytes (budget {STACK_BUDGET_BYTES})"),
    );
    hprintln!(
        "sizes: Solver<f32, 9> {} B, Solution<f32, 9> {} B, Atlas<f32, 81> {} B",
        core::mem::size_of::<Solver<f32, N>>(),
        core::mem::size_of::<Solution<f32, N>>(),
        core::mem::size_of::<Atlas<f32, 81>>()
    );

    // (5) The spatial arm (src/spatial.rs).
    spatial::run(&mut checks, &clock);

    hprintln!(
        "checks: {} passed; {} failed; {} ignored",
        checks.passed,
        checks.failed,
        checks.ignored
    );
    debug::exit(if checks.failed == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

fn report_inverse(
    checks: &mut Checks,
    what: &str,
    res: Result<ancf_core::InverseSolution<f32, N>, ancf_core::InverseError>,
    r: &InvRef,
    insns: u64,
) {
    match res {
        Ok(inv) => {
            let d = tip_distance(&inv.solution, &r.tip);
            let p = inv.pressures_pa();
            let (dp1, dp2) = (
                p[0] as f64 - r.pressures_pa.0,
                p[1] as f64 - r.pressures_pa.1,
            );
            let t = inv.solution.tip();
            checks.check(
                d <= TIP_TOL_M
                    && dp1.abs() <= PRESSURE_TOL_PA
                    && dp2.abs() <= PRESSURE_TOL_PA
                    && inv.solution.stable,
                format_args!(
                    "{what}: pressures ({:.3}, {:.3}) kPa, f64 ({:.3}, {:.3}) kPa, diff ({:.1}, \
                     {:.1}) Pa; tip ({:.4}, {:.4}) mm, |d| {:.2e} m; iterations f32 {} / f64 \
                     {}; {} instructions",
                    p[0] * 1e-3,
                    p[1] * 1e-3,
                    kpa(r.pressures_pa.0),
                    kpa(r.pressures_pa.1),
                    dp1,
                    dp2,
                    mm(t.x_m),
                    mm(t.y_m),
                    d,
                    inv.solution.iterations,
                    r.tip.iterations,
                    insns
                ),
            );
        }
        Err(e) => checks.check(false, format_args!("{what}: {e}")),
    }
}

/// Paints the free stack (from its bottom to just below the current stack pointer) again, so
/// that the next high-water mark measures the code that runs next.
#[inline(never)]
fn repaint_stack() {
    let sp: usize;
    // SAFETY: copies the stack pointer into a register; no memory is touched.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack)) };
    let mut p = cortex_m_rt::heap_start() as usize;
    // Only below this function's frame (nothing there is live: no call happens until done).
    while p + 4 <= sp - 16 {
        // SAFETY: a word-aligned address inside the stack region and below every live frame
        // (see above), so no value that anything reads is overwritten.
        unsafe { core::ptr::write_volatile(p as *mut u32, cortex_m_rt::STACK_PAINT_VALUE) };
        p += 4;
    }
}

/// Bytes of stack in use by the caller of this function (from the top to its stack pointer).
#[inline(never)]
fn stack_depth_here() -> usize {
    extern "C" {
        static _stack_start: u32;
    }
    let sp: usize;
    // SAFETY: copies the stack pointer into a register; no memory is touched.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack)) };
    core::ptr::addr_of!(_stack_start) as usize - sp
}

/// High-water marks of the phases, for one report at the end.
struct StackMarks {
    marks: [(&'static str, usize); 8],
    len: usize,
}

impl StackMarks {
    fn new() -> Self {
        StackMarks {
            marks: [("", 0); 8],
            len: 0,
        }
    }

    fn note(&mut self, what: &'static str, bytes: usize) {
        if self.len < self.marks.len() {
            self.marks[self.len] = (what, bytes);
            self.len += 1;
        }
    }

    /// Prints the marks (the first is main's own depth, the others also relative to it);
    /// returns the deepest.
    fn report(&self) -> usize {
        let base = self.marks[0].1;
        let mut deepest = 0;
        for (i, &(what, bytes)) in self.marks[..self.len].iter().enumerate() {
            if i == 0 {
                hprintln!("stack: {what}: {bytes} bytes");
            } else {
                hprintln!(
                    "stack: {what}: {bytes} bytes ({} beyond main's frame)",
                    bytes - base
                );
            }
            deepest = deepest.max(bytes);
        }
        deepest
    }
}

/// Bytes of stack in use at the deepest point since the last painting.
fn stack_high_water_bytes() -> usize {
    extern "C" {
        static _stack_start: u32;
    }
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = cortex_m_rt::heap_start() as usize; // = _stack_end, the bottom of the stack
    while p < top {
        // SAFETY: a word-aligned read inside the stack region [_stack_end, _stack_start),
        // RAM that the program owns.
        let word = unsafe { core::ptr::read_volatile(p as *const u32) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        p += 4;
    }
    top - p
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    hprintln!("HardFault at pc {:#010x}: {:?}", ef.pc(), ef);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    hprintln!("unexpected exception {irqn}");
    debug::exit(debug::EXIT_FAILURE);
}
