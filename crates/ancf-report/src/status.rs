//! What happened at one point of a command over many points (a trajectory tracked, a
//! pressure sequence replayed): one type, one label, for every front end and output.

use ancf_core::{InverseError, SolveError};

/// What happened at a point.
#[derive(Clone, Debug, PartialEq)]
pub enum PointStatus {
    /// Solved, continuous with the previous point (or a first point).
    Ok,
    /// Tracking: the previous point's branch does not reach this target (the error says
    /// why); solved afresh on another branch, so the robot would jump here.
    BranchJump(InverseError),
    /// Tracking: no solution within the pressure limits (the error says why); no pressures.
    Unreachable(InverseError),
    /// Replay: solved, but on the way from the previous row the equilibrium reached a limit
    /// point and the robot snapped to another one (this many times): the tip jumps.
    SnapThrough(usize),
    /// Replay: no pressures in the row (the input's status, if any, says why); skipped, the
    /// robot stays.
    Skipped(String),
    /// Replay: the forward solve failed (the next row starts from rest).
    Failed(SolveError),
}

impl PointStatus {
    /// The text of the `status` column and key: `ok`, `branch-jump`,
    /// `unreachable: <reason>`, `snap-through`, `skipped: <why>` or `failed: <why>`.
    pub fn label(&self) -> String {
        match self {
            PointStatus::Ok => "ok".into(),
            PointStatus::BranchJump(_) => "branch-jump".into(),
            PointStatus::Unreachable(why) => format!("unreachable: {}", reason(why)),
            PointStatus::SnapThrough(_) => "snap-through".into(),
            PointStatus::Skipped(why) if why.is_empty() => "skipped: no pressures".into(),
            PointStatus::Skipped(why) => format!("skipped: {why}"),
            PointStatus::Failed(why) => format!("failed: {why}"),
        }
    }

    /// Whether the point has a solution (everything but unreachable, skipped and failed).
    pub fn is_solved(&self) -> bool {
        matches!(
            self,
            PointStatus::Ok | PointStatus::BranchJump(_) | PointStatus::SnapThrough(_)
        )
    }
}

/// Why an inverse solve failed, as the end of a sentence: the core's message without the
/// "unreachable: " with which it states the two unreachable cases (the label adds its own).
pub fn reason(e: &InverseError) -> String {
    match *e {
        InverseError::Unreachable {
            section,
            pressure_pa,
            limit_pa,
        } => format!(
            "section {} would need {:.1} kPa, beyond its {:.1} kPa limit",
            section + 1,
            pressure_pa / 1e3,
            limit_pa / 1e3
        ),
        InverseError::NoSolution => {
            "no stable equilibrium puts the tip there with this payload and base angle".into()
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_are_the_cores_messages_without_their_prefix() {
        let limit = InverseError::Unreachable {
            section: 1,
            pressure_pa: 250e3,
            limit_pa: 200e3,
        };
        for e in [limit, InverseError::NoSolution] {
            assert_eq!(format!("unreachable: {}", reason(&e)), e.to_string());
            assert_eq!(PointStatus::Unreachable(e).label(), e.to_string());
        }
        let fold = InverseError::Fold {
            target_fraction: 0.5,
        };
        assert_eq!(reason(&fold), fold.to_string());
        assert_eq!(
            PointStatus::Unreachable(fold).label(),
            format!("unreachable: {fold}")
        );
    }

    #[test]
    fn labels() {
        assert_eq!(PointStatus::Ok.label(), "ok");
        assert_eq!(
            PointStatus::BranchJump(InverseError::NoSolution).label(),
            "branch-jump"
        );
        assert_eq!(PointStatus::SnapThrough(2).label(), "snap-through");
        assert_eq!(
            PointStatus::Skipped(String::new()).label(),
            "skipped: no pressures"
        );
        assert_eq!(
            PointStatus::Skipped("unreachable: x".into()).label(),
            "skipped: unreachable: x"
        );
        assert!(PointStatus::Failed(SolveError::Singular)
            .label()
            .starts_with("failed: "));
    }
}
