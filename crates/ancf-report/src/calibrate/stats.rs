//! The statistics of a fit: the Gauss–Newton covariance scaled by the residual variance,
//! standard errors, 95 % intervals (Student t), the correlation matrix and its condition
//! number, and the plain-words warnings when the data cannot tell parameters apart.

use nalgebra::DMatrix;

use super::params::{Param, Target};

/// What the statistics give per fit.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Standard error per parameter, SI (`None`: not determined by the data).
    pub std_error: Vec<Option<f64>>,
    /// The t quantile used for the 95 % intervals.
    pub t95: f64,
    /// Correlation matrix (NaN where a parameter is not determined).
    pub correlation: Vec<Vec<f64>>,
    /// Largest over smallest eigenvalue of the correlation matrix.
    pub condition_number: f64,
    /// Residual standard deviation, m.
    pub sigma_m: f64,
    /// Degrees of freedom (residual rows − parameters).
    pub dof: usize,
    /// Plain-words warnings.
    pub warnings: Vec<String>,
}

/// The 0.975 quantile of Student's t with `dof` degrees of freedom (the core's, as the
/// bench-test identification uses).
pub fn t975(dof: usize) -> f64 {
    if dof == 0 {
        f64::INFINITY
    } else {
        ancf_core::identify::student_t_975(dof)
    }
}

/// Correlation above which two parameters are called indistinguishable: the variance
/// inflation `1/(1 − r²)` passes 100 (their standard errors are ten times what they would be
/// if the data told them apart).
pub const CORRELATION_WARNING: f64 = 0.995;

/// The statistics of the normal matrix `a` (in the unknowns `u`) with `dtheta[i] = dθ_i/du_i`,
/// cost `ssr` (Σ w e², m²) over `rows` residual rows.
pub fn stats(a: &DMatrix<f64>, dtheta: &[f64], ssr: f64, rows: usize, params: &[Param]) -> Stats {
    let p = params.len();
    let dof = rows.saturating_sub(p);
    let sigma2 = if dof > 0 { ssr / dof as f64 } else { f64::NAN };
    // Covariance through the eigen-decomposition of the equilibrated normal matrix, so an
    // undetermined direction shows as such instead of as a huge number.
    let scale: Vec<f64> = (0..p).map(|i| a[(i, i)].sqrt()).collect();
    let mut b = a.clone();
    for i in 0..p {
        for j in 0..p {
            let s = scale[i] * scale[j];
            b[(i, j)] = if s > 0.0 { a[(i, j)] / s } else { 0.0 };
        }
    }
    let eig = b.clone().symmetric_eigen();
    let lmax = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
    let lmin = eig.eigenvalues.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    let condition_number = if lmin > 0.0 {
        lmax / lmin
    } else {
        f64::INFINITY
    };
    let singular = |l: f64| l <= 1e-13 * lmax;
    let mut binv = DMatrix::zeros(p, p);
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        if singular(l) {
            continue;
        }
        let v = eig.eigenvectors.column(k);
        binv += v * v.transpose() / l;
    }
    let undetermined: Vec<bool> = (0..p)
        .map(|i| {
            scale[i] == 0.0
                || eig
                    .eigenvalues
                    .iter()
                    .enumerate()
                    .any(|(k, &l)| singular(l) && eig.eigenvectors[(i, k)].abs() > 1e-3)
        })
        .collect();
    let cov =
        |i: usize, j: usize| sigma2 * binv[(i, j)] / (scale[i] * scale[j]) * dtheta[i] * dtheta[j];
    let std_error: Vec<Option<f64>> = (0..p)
        .map(|i| (!undetermined[i] && sigma2.is_finite()).then(|| cov(i, i).max(0.0).sqrt()))
        .collect();
    let correlation: Vec<Vec<f64>> = (0..p)
        .map(|i| {
            (0..p)
                .map(|j| {
                    if undetermined[i] || undetermined[j] {
                        f64::NAN
                    } else if i == j {
                        1.0
                    } else {
                        binv[(i, j)] / (binv[(i, i)] * binv[(j, j)]).sqrt()
                    }
                })
                .collect()
        })
        .collect();
    let null_directions: Vec<Vec<f64>> = eig
        .eigenvalues
        .iter()
        .enumerate()
        .filter(|(_, &l)| singular(l))
        .map(|(k, _)| eig.eigenvectors.column(k).iter().copied().collect())
        .collect();
    let warnings = warnings(params, &correlation, &null_directions, condition_number);
    Stats {
        std_error,
        t95: t975(dof),
        correlation,
        condition_number,
        sigma_m: sigma2.sqrt(),
        dof,
        warnings,
    }
}

/// What poses would tell two kinds of parameter apart.
fn separating_poses(a: Target, b: Target) -> &'static str {
    use Target::*;
    match (a, b) {
        (Ei(_), Chamber(..)) | (Chamber(..), Ei(_)) => {
            "poses with different payloads separate them (a payload bends against EI alone, not through the chambers)"
        }
        (Ei(_), Density(_)) | (Density(_), Ei(_)) => {
            "poses with payloads, or at other base angles, separate them (weight and stiffness then scale differently)"
        }
        (Chamber(..), Chamber(..)) => {
            "poses that pressurise each chamber on its own, at several pressures, separate them"
        }
        (Chamber(..), Density(_)) | (Density(_), Chamber(..)) => {
            "poses at several pressures with and without payload separate them"
        }
        (ChamberQuadratic(..) | ChamberCubic(..), EiPressure(_))
        | (EiPressure(_), ChamberQuadratic(..) | ChamberCubic(..)) => {
            "poses with different payloads at the same pressures separate them (a payload bends against the pressurised EI, not through the chamber torque)"
        }
        (Chamber(..) | ChamberQuadratic(..) | ChamberCubic(..), Chamber(..) | ChamberQuadratic(..) | ChamberCubic(..)) => {
            "poses at low and at high pressure on each chamber separate a chamber's coefficient from its curve terms"
        }
        (PlateMass(_), Density(_)) | (Density(_), PlateMass(_)) => {
            "markers at every section end, with poses bent both ways, separate a plate's weight (at the section's end) from the section's own (along it)"
        }
        (PlateLength(_), _) | (_, PlateLength(_)) => {
            "markers at the section ends, with poses bent both ways, separate a plate's length from the bending"
        }
        (BaseAngle, FrameAngle) | (FrameAngle, BaseAngle) => {
            "the mounting angle and the mocap rotation look alike unless gravity tells them apart: poses with payloads and unpressurised poses separate them"
        }
        (FrameX | FrameY | FrameAngle, _) | (_, FrameX | FrameY | FrameAngle) => {
            "poses spread over more of the workspace, with markers on more than one section, separate the robot from the mocap frame"
        }
        _ => "poses that vary the loads each acts through separate them",
    }
}

fn warnings(
    params: &[Param],
    corr: &[Vec<f64>],
    null_directions: &[Vec<f64>],
    cond: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    // Directions the data do not see at all: the parameters that move along one.
    for v in null_directions {
        let mut idx: Vec<usize> = (0..params.len()).filter(|&i| v[i].abs() > 0.1).collect();
        idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
        match idx.as_slice() {
            [] => {}
            [i] => out.push(format!(
                "{} is not determined by these data (no pose moves the markers through it)",
                params[*i].name
            )),
            [i, j, ..] => {
                let names: Vec<&str> = idx.iter().map(|&k| params[k].name.as_str()).collect();
                out.push(format!(
                    "{} cannot be told apart by these data (changed together they leave every marker in place): {}",
                    names.join(", "),
                    separating_poses(params[*i].target, params[*j].target)
                ));
            }
        }
    }
    let mut pair_warned = false;
    for i in 0..params.len() {
        for j in i + 1..params.len() {
            let r = corr[i][j];
            if r.abs() >= CORRELATION_WARNING {
                pair_warned = true;
                out.push(format!(
                    "{} and {} cannot be told apart by these data (correlation {r:+.4}): {}",
                    params[i].name,
                    params[j].name,
                    separating_poses(params[i].target, params[j].target)
                ));
            }
        }
    }
    if !pair_warned && null_directions.is_empty() && cond > 1e8 {
        out.push(format!(
            "the parameters are nearly dependent on these data (condition number {cond:.2e}): their intervals are wide; poses that vary pressures, payload and base angle more widely would separate them"
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // Published two-sided 95 % values.
        for (dof, t) in [
            (3, 3.182),
            (5, 2.571),
            (10, 2.228),
            (30, 2.042),
            (120, 1.980),
        ] {
            assert!((t975(dof) - t).abs() < 3e-3 * t, "{dof}: {}", t975(dof));
        }
    }
}
