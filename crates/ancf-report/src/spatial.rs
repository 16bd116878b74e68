//! Spatial forward statics (`ancf forward` on a `dimensions = 3` robot file): one
//! non-negative pressure per chamber and a payload in; the 3-D equilibrium out, and its
//! report.
//!
//! A separate request and report from the planar [`crate::forward`], so that the planar
//! keys, values and output stay exactly as they are.

use std::path::Path;
use std::time::{Duration, Instant};

use ancf_core::nalgebra::{Matrix3, UnitQuaternion};
use ancf_core::{SpatialError, SpatialRobot, SpatialSolution, SpatialSolver};
use ancf_robot_file::spatial::{load_spatial, SpatialRobotSpec};
use serde::Serialize;

use crate::error::{Error, ErrorKind, Result};
use crate::input::{check_payload, num, Names};

/// A spatial robot read from a file, with its label (the path as given).
#[derive(Clone, Debug)]
pub struct SpatialModel {
    /// The robot and its pressure limits.
    pub spec: SpatialRobotSpec,
    /// The path as given.
    pub label: String,
}

impl SpatialModel {
    /// Reads a spatial robot file.
    pub fn load(path: &Path) -> Result<Self> {
        Ok(SpatialModel {
            spec: load_spatial(path)?,
            label: path.display().to_string(),
        })
    }

    /// Solves one forward problem from the straight, unloaded arm.
    pub fn forward(&self, req: &SpatialForwardRequest<'_>) -> Result<SpatialForward> {
        check_payload(req.payload_kg, req.names)?;
        let limits = self.spec.chamber_limits_kpa();
        let p = req.pressures_kpa;
        let key = req.names.of("pressures_kpa");
        if p.len() != limits.len() {
            return Err(Error::invalid(format!(
                "{key}: {} values given for a spatial robot with {} chambers (one per chamber, section by section)",
                p.len(),
                limits.len()
            )));
        }
        for (j, (v, max)) in p.iter().zip(&limits).enumerate() {
            if !v.is_finite() || *v < 0.0 {
                return Err(Error::invalid(format!(
                    "{key}: chamber {} has {} kPa; a spatial robot's pressures are ≥ 0 (one regulator per chamber)",
                    j + 1,
                    num(*v)
                )));
            }
            if v > max {
                return Err(Error::invalid(format!(
                    "{key}: chamber {} has {} kPa, above its section's max_pressure_kpa {}",
                    j + 1,
                    num(*v),
                    num(*max)
                )));
            }
        }
        let robot = self
            .spec
            .robot
            .with_payload(req.payload_kg)
            .map_err(spatial_error)?;
        let mut solver = SpatialSolver::new(robot);
        let start = Instant::now();
        let solution = solver.solve_cold(p).map_err(spatial_error)?;
        let solve_time = start.elapsed();
        Ok(SpatialForward {
            robot,
            solution,
            pressures_kpa: p.to_vec(),
            payload_kg: req.payload_kg,
            solve_time,
        })
    }
}

/// The core's refusal as an [`Error`] of the right kind.
pub fn spatial_error(e: SpatialError) -> Error {
    let kind = match e {
        SpatialError::NotConverged => ErrorKind::NoEquilibrium,
        _ => ErrorKind::InvalidInput,
    };
    Error::new(kind, e.to_string())
}

/// One spatial forward problem.
#[derive(Clone, Copy, Debug)]
pub struct SpatialForwardRequest<'a> {
    /// One pressure per chamber, section by section, kPa (≥ 0, at most the section's limit).
    pub pressures_kpa: &'a [f64],
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// How messages name the inputs.
    pub names: Names,
}

/// The outcome of a spatial forward solve.
#[derive(Clone, Debug)]
pub struct SpatialForward {
    /// The robot solved (with the payload).
    pub robot: SpatialRobot<f64>,
    /// The equilibrium.
    pub solution: SpatialSolution<f64>,
    /// The pressures, kPa.
    pub pressures_kpa: Vec<f64>,
    /// The payload, kg.
    pub payload_kg: f64,
    /// Time of the solve.
    pub solve_time: Duration,
}

/// A rotation matrix as a unit quaternion `[w, x, y, z]` with `w ≥ 0`.
pub fn quaternion_of(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_matrix(r);
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let s = if w < 0.0 { -1.0 } else { 1.0 };
    [s * w, s * x, s * y, s * z].map(|v| v + 0.0)
}

impl SpatialForward {
    /// The tip position, m.
    pub fn tip_m(&self) -> [f64; 3] {
        let p = self.solution.tip.position_m;
        [p.x, p.y, p.z]
    }

    /// The backbone points `[x, y, z]`, m, from the clamp to the tip.
    pub fn backbone_m(&self) -> Vec<[f64; 3]> {
        self.solution
            .backbone()
            .iter()
            .map(|n| [n.position_m.x, n.position_m.y, n.position_m.z])
            .collect()
    }

    /// The report (the JSON of `ancf forward --json` on a spatial robot).
    pub fn report(&self) -> SpatialForwardReport {
        let r = self.solution.tip.rotation;
        SpatialForwardReport {
            dimensions: 3,
            tip_m: self.tip_m(),
            tip_quaternion: quaternion_of(&r),
            tip_rotation: [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)] + 0.0)),
            backbone_m: self.backbone_m(),
            pressures_kpa: self.pressures_kpa.clone(),
            payload_kg: self.payload_kg,
            iterations: self.solution.iterations,
            residual_n_m: self.solution.residual_n_m,
            stable: self.solution.stable,
            negative_pivots: self.solution.negative_pivots,
        }
    }
}

/// The report of a spatial forward solve (its keys are a contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpatialForwardReport {
    /// Always 3 (tells a spatial report from a planar one).
    pub dimensions: u32,
    /// Tip position `[x, y, z]`, m (global frame).
    pub tip_m: [f64; 3],
    /// Tip orientation as a unit quaternion `[w, x, y, z]` (`w ≥ 0`), from the global axes
    /// to the tip's material frame.
    pub tip_quaternion: [f64; 4],
    /// The same rotation as a matrix, rows; its columns are `d₁, d₂, d₃` (tangent).
    pub tip_rotation: [[f64; 3]; 3],
    /// Backbone points `[x, y, z]`, m: the clamp, the base plate's end, each link end and
    /// each plate end (plates with a length only).
    pub backbone_m: Vec<[f64; 3]>,
    /// One pressure per chamber, section by section, kPa.
    pub pressures_kpa: Vec<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Newton iterations, all load steps.
    pub iterations: usize,
    /// Largest generalised force left, N·m.
    pub residual_n_m: f64,
    /// Whether the full spatial tangent is positive definite.
    pub stable: bool,
    /// Unstable modes (negative pivots of the tangent).
    pub negative_pivots: usize,
}
