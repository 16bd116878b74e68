//! Our spatial solver (`ancf_core::SpatialSolver`: Legendre strain, 4 modes × 3 components
//! per section) on the spatial peer cases: each case's rod mapped to a `SpatialRobot`, or the
//! reason why it cannot be. Shared by the example and by `tests/spatial_peer_cases.rs`.
//!
//! The mapping: sections, densities, base pose, gravity, payload and tip force carry over
//! one to one. The robot cases (group d) keep their three chambers and pressures, so a solver
//! can be warm-started from the previous pressure set. A section's body moment without twist
//! becomes one chamber at `α = atan2(m₁, −m₂)` with `S = |m| / 1000` m³ at 1 kPa (the same
//! preferred curvature `û = K⁻¹ m`). The solver's energy has no dead tip moment (a dead
//! moment does no conservative work under finite rotations) and its chambers make no twisting
//! moment, so a tip moment is mapped only where a preferred curvature is exactly the same
//! load: a weightless rod with no other load, where the internal moment is the constant `M`
//! and the rod turns about it, so `Rᵀ(s) M = R₀ᵀ M` on every cross section; and only if
//! `R₀ᵀ M` has no twist component. Everything else is reported as not applicable.

use ancf_core::nalgebra::Vector3;
use ancf_core::{SpatialRobot, SpatialSection, SpatialSolver};
use ancf_suite::spatial::{quat_to_matrix, Section};

use crate::cases::{Case, CHAMBER_DEG, ROBOT_COEFFICIENT_M3};

/// A case as our solver sees it: the robot and its pressures, kPa (one per chamber).
pub struct Mapped {
    /// The robot.
    pub robot: SpatialRobot<f64>,
    /// The pressures, kPa.
    pub pressures_kpa: Vec<f64>,
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// A body moment without twist as one chamber at 1 kPa (`None` if there is none).
fn moment_chamber(s: SpatialSection<f64>, m: [f64; 3]) -> (SpatialSection<f64>, Option<f64>) {
    let b = (m[0] * m[0] + m[1] * m[1]).sqrt();
    if b == 0.0 {
        return (s, None);
    }
    (s.with_chamber(m[0].atan2(-m[1]), b / 1000.0), Some(1.0))
}

/// The case for our solver, or why it is not applicable (one line).
pub fn map(case: &Case) -> Result<Mapped, String> {
    let rod = &case.rod;
    let r0 = quat_to_matrix(&rod.base_orientation);
    // The tip moment in the base's material frame.
    let mt = rod.tip_moment_n_m;
    let mut mb = [0, 1, 2].map(|j| r0[0][j] * mt[0] + r0[1][j] * mt[1] + r0[2][j] * mt[2]);
    let has_tip_moment = norm(mt) > 0.0;
    if has_tip_moment {
        let other_loads = norm(rod.gravity_m_s2) > 0.0
            || rod.payload_kg != 0.0
            || norm(rod.tip_force_n) > 0.0
            || rod.sections.iter().any(|s| norm(s.moment_n_m) > 0.0);
        if other_loads {
            return Err(
                "dead tip moment together with other loads: no conservative \
                        equivalent in our energy formulation"
                    .into(),
            );
        }
        if mb[2].abs() > 1e-12 * norm(mb) {
            return Err(format!(
                "dead tip moment with a twisting component ({:.3e} N·m): our chambers make \
                 bending moments only, and for GJ ≠ EI the body moment precesses, so no \
                 constant preferred curvature is the same load",
                mb[2]
            ));
        }
        // Round-off of the rotation, not a twisting load.
        mb[2] = 0.0;
    }
    let mut sections = Vec::new();
    let mut pressures_kpa = Vec::new();
    for (k, s) in rod.sections.iter().enumerate() {
        let Section {
            length_m,
            ei_n_m2,
            gj_n_m2,
            linear_density_kg_m,
            moment_n_m,
            plate_length_m,
            plate_mass_kg,
        } = *s;
        let mut out = SpatialSection::new(length_m, ei_n_m2, gj_n_m2)
            .with_density(linear_density_kg_m)
            .with_plate(plate_length_m, plate_mass_kg);
        if let Some(p) = case.pressures_kpa {
            // The robot's own chambers, so that the pressures can change on one solver.
            for (j, deg) in CHAMBER_DEG.iter().enumerate() {
                out = out.with_chamber(deg.to_radians(), ROBOT_COEFFICIENT_M3[k]);
                pressures_kpa.push(p[k][j]);
            }
        } else {
            let m = if has_tip_moment { mb } else { moment_n_m };
            if m[2].abs() > 1e-12 * norm(m) {
                return Err(
                    "section moment with a twisting component: our chambers make \
                            bending moments only"
                        .into(),
                );
            }
            let (with, p) = moment_chamber(out, m);
            out = with;
            pressures_kpa.extend(p);
        }
        sections.push(out);
    }
    let v = Vector3::from;
    let robot = SpatialRobot::new(&sections, rod.base_orientation)
        .and_then(|r| r.with_base_position(v(rod.base_position_m)))
        .and_then(|r| r.with_base_offset(rod.base_offset_m))
        .and_then(|r| r.with_gravity(v(rod.gravity_m_s2)))
        .and_then(|r| r.with_payload(rod.payload_kg))
        .and_then(|r| r.with_tip_force(v(rod.tip_force_n)))
        .map_err(|e| format!("refused by our solver: {e}"))?;
    Ok(Mapped {
        robot,
        pressures_kpa,
    })
}

/// Our result on one case: tip, stability, and median cold and warm times per solve, s.
pub struct Ours {
    /// Tip position, m.
    pub tip_m: [f64; 3],
    /// Whether the solver reports the equilibrium stable.
    pub stable: bool,
    /// Unknowns of the solve.
    pub dof: usize,
    /// Median time of a cold solve, s.
    pub cold_s: f64,
    /// Median time of a solve warm-started from `warm_from`'s equilibrium, s.
    pub warm_s: Option<f64>,
    /// Tip of the warm solve, m (the same equilibrium on a stable branch).
    pub warm_tip_m: Option<[f64; 3]>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Solves `case` cold (`repeats` timed solves, at least one) and, if `warm_from` holds the
/// pressures of the previous case on the same robot, warm from that case's equilibrium.
pub fn run(m: &Mapped, warm_from: Option<&[f64]>, repeats: usize) -> Result<Ours, String> {
    let mut solver = SpatialSolver::new(m.robot);
    let p = m.pressures_kpa.as_slice();
    let mut cold = Vec::new();
    let mut solution = None;
    for _ in 0..repeats.max(1) {
        let t = std::time::Instant::now();
        let s = solver.solve_cold(p);
        cold.push(t.elapsed().as_secs_f64());
        solution = Some(s.map_err(|e| format!("our solver: {e}"))?);
    }
    let s = solution.expect("at least one solve");
    let mut warm_tip_m = None;
    let warm_s = match warm_from {
        Some(prev) => {
            let mut warm = Vec::new();
            for _ in 0..repeats.max(1) {
                solver
                    .solve_cold(prev)
                    .map_err(|e| format!("our solver, previous case: {e}"))?;
                let t = std::time::Instant::now();
                let w = solver.solve(p);
                warm.push(t.elapsed().as_secs_f64());
                let w = w.map_err(|e| format!("our solver, warm: {e}"))?;
                let t = w.tip.position_m;
                warm_tip_m = Some([t[0], t[1], t[2]]);
            }
            Some(median(warm))
        }
        None => None,
    };
    let tip = s.tip.position_m;
    Ok(Ours {
        tip_m: [tip[0], tip[1], tip[2]],
        stable: s.stable,
        dof: m.robot.dof(),
        cold_s: median(cold),
        warm_s,
        warm_tip_m,
    })
}
