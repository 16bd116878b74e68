// The scenarios, shared by build.rs (solved in f64 on the host: the references) and
// src/main.rs (solved in f32 on the Cortex-M4F). Plain f64 constants, no dependencies.

/// Cold forward solves of the paper robot: signed pressures of sections 1 and 2 (Pa) and the
/// payload at the tip (kg).
pub const COLD: [(f64, f64, f64); 5] = [
    (0.0, 0.0, 0.0),       // hanging straight
    (120e3, -80e3, 0.03),  // the README example, 30 g
    (200e3, 200e3, 0.0),   // both sections at the limit, curled up
    (-200e3, 150e3, 0.03), // S shape, 30 g
    (60e3, 180e3, 0.03),   // 30 g; also the target of the atlas inverse
];

/// The warm-started step starts from this cold case ...
pub const WARM_FROM: usize = 1;
/// ... and changes its pressures by this much, Pa (a 1 kPa step on section 1).
pub const WARM_STEP_PA: (f64, f64) = (1e3, 0.0);

/// The inverse trajectory step starts from the warm solution and moves the tip target by
/// this much, m.
pub const INVERSE_STEP_M: (f64, f64) = (3e-3, 2e-3);

/// The cold inverse (atlas seeds) aims at the f64 tip of this cold case, with its payload.
pub const ATLAS_TARGET_CASE: usize = 4;
/// Atlas grid: pressures per section (9 × 9 = 81 entries).
pub const ATLAS_PER_SECTION: usize = 9;

// --- Spatial arm (the two paper sections with three chambers each, src/spatial_arm.rs) ---

/// Cold spatial forward solves: chamber pressures (kPa, section 1's chambers at 0°, 120°,
/// 240°, then section 2's) and the payload at the tip (kg).
pub const SPATIAL_COLD: [([f64; 6], f64); 4] = [
    // One chamber at the limit: section 1 bends in the x–z plane, section 2 follows.
    ([200.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0),
    // Out of plane: the sections bend towards different sides, the tip leaves every
    // coordinate plane.
    ([0.0, 150.0, 0.0, 0.0, 0.0, 120.0], 0.0),
    // All six chambers, 30 g at the tip.
    ([120.0, 0.0, 60.0, 20.0, 180.0, 40.0], 0.03),
    // No pressure, 30 g: hangs straight down, tip exactly at (0, 0, -0.3056) m.
    ([0.0; 6], 0.03),
];
/// This cold case bends in the x–z plane only (chamber 1 at 0° makes a moment about y; the
/// base frame and gravity are exact in f32), so its tip's y must be 0 whatever the precision.
pub const SPATIAL_IN_PLANE_CASE: usize = 0;
/// This cold case hangs straight: its tip must be at (0, 0, -SPATIAL_LENGTH_M) (closed form).
pub const SPATIAL_STRAIGHT_CASE: usize = 3;
/// Length of the spatial arm, m (two 0.1528 m sections, no plates).
pub const SPATIAL_LENGTH_M: f64 = 2.0 * 0.1528;
/// Limit for the closed-form checks, m: f32 resolves 0.3 m to 3e-8 m, the solver's residual
/// test leaves far less than 1e-6 m on a straight or planar arm.
pub const SPATIAL_EXACT_TOL_M: f64 = 1e-6;
/// The spatial warm step starts from this cold case ...
pub const SPATIAL_WARM_FROM: usize = 2;
/// ... and changes its pressures by this much, kPa (1 kPa on two chambers).
pub const SPATIAL_WARM_STEP_KPA: [f64; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
/// The spatial inverse (payload of this cold case, limits 200 kPa) first aims cold, from zero
/// pressure, at the f64 tip of this cold case ...
pub const SPATIAL_INVERSE_CASE: usize = 2;
/// ... then takes one warm tracking step with the target moved by this much, m.
pub const SPATIAL_INVERSE_STEP_M: [f64; 3] = [2e-3, -1e-3, 1e-3];
/// Pressure limit of every chamber for the inverse, kPa.
pub const SPATIAL_LIMIT_KPA: f64 = 200.0;
