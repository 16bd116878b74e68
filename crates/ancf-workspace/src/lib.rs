//! # ancf-workspace
//!
//! Monte Carlo workspace analysis of planar pneumatic soft continuum robots (paper §V-A; see
//! the model page of ancf-core, `docs/model.md`, section *Workspace*): sample each section's
//! signed pressure uniformly over its range (both chambers), solve each sample's equilibrium
//! with [`ancf_core`], and estimate the area and boundary of the set of reachable tip
//! positions, for a given payload and base angle.
//!
//! - [`sample`]: reproducible, multi-threaded sampling that streams the samples in index order
//!   through a callback (memory bounded by a few chunks, not by the sample count);
//! - [`grid`]: the occupancy grid (with hole filling) that measures the area, and the
//!   boundary polygon;
//! - [`analyse`]: both together for one payload with an [`Estimator`]; [`reduction_pct`] to
//!   compare payloads.
//!
//! The default [`Estimator::PressureCells`] lets each sample mark the linearised tip image of
//! its share of the pressure box (through the actuation Jacobian), on a grid of `L/300`
//! (1.02 mm for the paper robot); [`Estimator::Points`] is the plain point grid, kept as an
//! independent check (the two agree as samples grow; the point grid is far slower to get
//! there).
//!
//! # The paper robot, 20 000 samples, seed 1
//!
//! (The robot: the model page of ancf-core, `docs/model.md`, section *The paper robot*.)
//!
//! | base | 0 g | 30 g | 60 g |
//! |------|-----|------|------|
//! | −90° (hanging) | 387.9 cm² | 273.3 cm² (−29.5 %) | 192.3 cm² (−50.4 %) |
//! | 0° (horizontal) | 597.4 cm² | 519.3 cm² (−13.1 %) | 321.3 cm² (−46.2 %) |
//!
//! The paper reports −37.5 % and −63.8 % hanging down. Ours are smaller, and the reasons are
//! in the model's inputs more than in the sampling (160 000 samples change the hanging-down
//! figures by less than 0.1 %):
//! - the linear density is an assumption (0.5 kg/m; the paper gives none). It matters
//!   less than one might think: 0.25 / 1.0 / 1.26 kg/m give −29.4 / −26.5 / −25.0 % at 30 g
//!   and −52.0 / −45.2 / −42.8 % at 60 g — a heavier arm loses relatively less to a payload;
//! - our sections have no rigid end plates: the paper's sections are 0.175 m with their
//!   plates (0.1528 m flexible), and the plates' lengths and masses sit exactly where they
//!   shorten and load the arm most;
//! - section 1's EI (0.0231 N·m²) fits the paper's own loading test only with an implausible
//!   density in this model (see the model page of ancf-core, `docs/model.md`, section
//!   *Linear density*), so the paper's EI and ours need not describe the same arm;
//! - the paper states neither its sample count nor how it measured the area of its cloud.
//!
//! Each sample is a **cold** solve from the unloaded robot ([`ancf_core::Solver::solve`]),
//! which follows the physical load path, so a sample's tip depends only on its pressures:
//! results are identical for a given seed whatever the thread count. Warm starts are an
//! option ([`MonteCarlo::warm_start`]) for speed.
//!
//! ```
//! use ancf_core::Robot;
//! use std::ops::ControlFlow;
//! use ancf_workspace::{analyse, AreaOptions, MonteCarlo};
//!
//! let robot = Robot::paper();
//! let mc = MonteCarlo { samples: 2000, ..MonteCarlo::default() };
//! let area = AreaOptions::default();
//! let light = analyse(&robot, 0.0, &mc, &area, |_| ControlFlow::Continue(())).unwrap();
//! let heavy = analyse(&robot, 0.06, &mc, &area, |_| ControlFlow::Continue(())).unwrap();
//! assert!(heavy.area.area_m2 < light.area.area_m2);
//! assert_eq!(light.stats.samples, 2000);
//! ```
#![warn(missing_docs)]

use std::fmt;
use std::ops::ControlFlow;

use ancf_core::{Robot, SolveError};

pub mod grid;
pub mod sample;

pub use grid::{default_cell_m, polygon_area_m2, AreaEstimate, OccupancyGrid};
pub use sample::{run, sample_pressures_pa, MonteCarlo, Outcome, RunStats, Sample, CHUNK};

/// Why a workspace analysis could not run.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// The payload is negative or not finite.
    InvalidPayload {
        /// The payload given, kg.
        payload_kg: f64,
    },
    /// Zero samples were asked for.
    NoSamples,
    /// The cell size is not positive and finite, or too small for the robot's reach.
    InvalidCell {
        /// The cell size given, m.
        cell_m: f64,
    },
    /// The solver cannot be built for the robot (too many nodes).
    Solver(SolveError),
}

impl fmt::Display for WorkspaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WorkspaceError::InvalidPayload { payload_kg } => {
                write!(f, "payload {payload_kg} kg must be finite and not negative")
            }
            WorkspaceError::NoSamples => write!(f, "at least one sample is needed"),
            WorkspaceError::InvalidCell { cell_m } => write!(
                f,
                "cell size {cell_m} m must be positive, finite and not below 1e-4 of the robot's length"
            ),
            WorkspaceError::Solver(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for WorkspaceError {}

/// The workspace for one payload.
#[derive(Clone, Debug, PartialEq)]
pub struct Workspace {
    /// Payload, kg.
    pub payload_kg: f64,
    /// Sample counts.
    pub stats: RunStats,
    /// Area and boundary.
    pub area: AreaEstimate,
    /// The estimator used.
    pub estimator: Estimator,
    /// Reached tips that fell off the grid (none for a sound model).
    pub off_grid: usize,
}

/// How the samples become an area: which cells of the [`OccupancyGrid`] a reached sample
/// marks. Either way the area is that of the marked cells plus the empty cells they enclose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// Each sample stands for the cell of the pressure box around it (side `w_i N^{-1/S}` for
    /// `S` sections of pressure ranges `w_i`, times `inflation`, clipped to the box) and marks
    /// the grid cells whose centres lie in that cell's **linearised image** — the zonotope
    /// spanned by the columns of `∂tip/∂P̄` (the actuation Jacobian, paper eq. 33). Regions
    /// that the pressure-to-tip map stretches, and so samples thinly, are covered all the same,
    /// so the estimate converges at any cell size as samples grow; the cell can be fine
    /// because marking by cell centres has no half-cell bias at the boundary. The default.
    PressureCells {
        /// Side of each sample's pressure cell relative to the mean spacing `w_i N^{-1/S}`;
        /// above 1 so that randomly placed cells overlap (a point of the box is left
        /// uncovered with probability `≈ exp(−inflation^S)`).
        inflation: f64,
    },
    /// Each sample marks the grid cell its tip falls in: the plain Monte Carlo occupancy
    /// grid. Converges only when the cell shrinks more slowly than the sample spacing in the
    /// most thinly sampled region (see [`default_cell_m`]), and counts every boundary cell
    /// whole (an excess of about half a cell along the boundary).
    Points,
}

impl Default for Estimator {
    fn default() -> Self {
        Estimator::PressureCells {
            inflation: DEFAULT_INFLATION,
        }
    }
}

/// Default [`Estimator::PressureCells`] inflation: 2.5, which leaves `exp(−6.25) = 0.2 %` of
/// a two-section pressure box uncovered by chance (holes that the hole filling closes
/// anyway), while keeping each linearised cell small (its second-order error grows with the
/// square of its size).
pub const DEFAULT_INFLATION: f64 = 2.5;

/// Cap on the extent of one sample's linearised pressure cell along one generator, in units
/// of `inflation · L · N^{-1/S}` (the extent it would have if the map spread the pressure box
/// evenly over a square of the robot's length `L`). Near a limit point the Jacobian grows
/// without bound and the linearisation means nothing; on the paper robot hanging down the
/// largest extent is 1.6 times the median and never capped, with the base horizontal 1 % of
/// the samples (by the folds where the arm curls over) are.
pub const MAX_IMAGE_SPACINGS: f64 = 4.0;

impl Estimator {
    /// The default grid cell, m: `(reach + offset) / 300` (1.02 mm for the paper robot) for
    /// [`Estimator::PressureCells`], which needs no coarser cell with fewer samples;
    /// [`default_cell_m`] for [`Estimator::Points`].
    pub fn default_cell_m(&self, robot: &Robot<f64>, samples: usize) -> f64 {
        match self {
            Estimator::PressureCells { .. } => (robot.reach_m() + robot.base().offset_m) / 300.0,
            Estimator::Points => default_cell_m(robot, samples),
        }
    }

    /// One line that states the estimator and its resolution, for reports.
    pub fn describe(&self, cell_m: f64) -> String {
        match self {
            Estimator::PressureCells { inflation } => format!(
                "occupancy grid of {:.3} mm cells marked by the linearised tip images (actuation Jacobian) of each sample's pressure cell ({inflation} x the mean spacing), plus enclosed holes; area = marked cells x cell area; boundary = outer edge of the largest edge-connected patch through the cell-edge midpoints",
                cell_m * 1e3
            ),
            Estimator::Points => format!(
                "occupancy grid of {:.3} mm cells holding a reached tip, plus enclosed holes; area = marked cells x cell area; boundary = outer edge of the largest edge-connected patch through the cell-edge midpoints",
                cell_m * 1e3
            ),
        }
    }
}

/// Where and how to estimate the area.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AreaOptions {
    /// The estimator.
    pub estimator: Estimator,
    /// Grid cell, m; `None` for the estimator's default.
    pub cell_m: Option<f64>,
}

/// Samples the workspace of `robot` under `payload_kg` and estimates its area (see
/// [`Estimator`]). Every sample is also handed to `on_sample`, in index order (for a CSV or a
/// plot); break from it to stop early.
pub fn analyse(
    robot: &Robot<f64>,
    payload_kg: f64,
    mc: &MonteCarlo,
    area: &AreaOptions,
    mut on_sample: impl FnMut(&Sample) -> ControlFlow<()>,
) -> Result<Workspace, WorkspaceError> {
    let cell = area
        .cell_m
        .unwrap_or_else(|| area.estimator.default_cell_m(robot, mc.samples));
    if !(cell.is_finite() && cell > 0.0 && cell >= 1e-4 * robot.length_m()) {
        return Err(WorkspaceError::InvalidCell { cell_m: cell });
    }
    let mut grid = OccupancyGrid::for_robot(robot, cell);
    let sections = robot.sections();
    // Each section's signed-pressure range and the side of a sample's pressure cell.
    let per_axis = (mc.samples.max(1) as f64).powf(-1.0 / sections.len() as f64);
    let ranges: Vec<(f64, f64, f64)> = sections
        .iter()
        .map(|s| {
            let lo = if s.chambers >= 2 {
                -s.max_pressure_pa
            } else {
                0.0
            };
            let hi = s.max_pressure_pa;
            let side = match area.estimator {
                Estimator::PressureCells { inflation } => inflation * (hi - lo) * per_axis,
                Estimator::Points => 0.0,
            };
            (lo, hi, side)
        })
        .collect();
    let inflation = match area.estimator {
        Estimator::PressureCells { inflation } => inflation,
        Estimator::Points => 0.0,
    };
    let cap = MAX_IMAGE_SPACINGS * inflation * robot.reach_m() * per_axis;
    let mut generators = Vec::with_capacity(sections.len());
    let stats = run(robot, payload_kg, mc, |s| {
        if let Outcome::Reached {
            tip_m,
            tip_jacobian_m_per_pa,
            ..
        } = s.outcome
        {
            match (area.estimator, tip_jacobian_m_per_pa) {
                (Estimator::PressureCells { .. }, Some(jac)) => {
                    generators.clear();
                    for (i, (&p, &(lo, hi, side))) in
                        s.pressures_pa().iter().zip(&ranges).enumerate()
                    {
                        let g = jac[i];
                        let a = (p - 0.5 * side).max(lo) - p;
                        let b = (p + 0.5 * side).min(hi) - p;
                        // Cap the tip-space extent near limit points.
                        let extent = (b - a) * g[0].hypot(g[1]);
                        let k = if extent > cap { cap / extent } else { 1.0 };
                        generators.push((g, k * a, k * b));
                    }
                    grid.insert_zonotope(tip_m, &generators);
                }
                _ => {
                    grid.insert(tip_m);
                }
            }
        }
        on_sample(s)
    })?;
    Ok(Workspace {
        payload_kg,
        stats,
        area: grid.estimate(),
        estimator: area.estimator,
        off_grid: grid.outside(),
    })
}

/// The reduction of `area` relative to `reference`, %: positive when `area` is smaller.
pub fn reduction_pct(reference_m2: f64, area_m2: f64) -> f64 {
    if reference_m2 > 0.0 {
        100.0 * (1.0 - area_m2 / reference_m2)
    } else {
        0.0
    }
}
