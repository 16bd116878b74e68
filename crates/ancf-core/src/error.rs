//! The errors of the core, and the [`ErrorKind`] every one of them maps to.
//!
//! They live apart from the code that raises them so that the modules below the solver
//! (robot, load, actuation) can report errors without depending on it. Each is
//! `#[non_exhaustive]`, `Copy`, and has a `Display` that names the offending field.

use core::fmt;

/// The class of an error, for callers that react to the class rather than the details (as
/// `embedded-hal`'s error kinds do): a front end maps it to an exit status or an exception
/// type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The input is wrong (a robot, load, target or start that cannot be used as given);
    /// the same call will fail again.
    InvalidInput,
    /// The solver found no equilibrium (singular tangent, no convergence, a limit point).
    NoEquilibrium,
    /// The target is out of reach: the branch folds before it, it needs a pressure above a
    /// limit, or no stable solution puts the tip there.
    Unreachable,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ErrorKind::InvalidInput => "invalid input",
            ErrorKind::NoEquilibrium => "no equilibrium",
            ErrorKind::Unreachable => "unreachable",
        })
    }
}

/// Why a robot description was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RobotError {
    /// No section was given.
    NoSections,
    /// More sections than [`MAX_SECTIONS`](crate::MAX_SECTIONS).
    TooManySections {
        /// Sections given.
        count: usize,
        /// Sections supported.
        max: usize,
    },
    /// A field has a value the model cannot use.
    Invalid {
        /// Zero-based section index, or `None` for a robot-wide field.
        section: Option<usize>,
        /// The field, named as in the robot file.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
}

impl fmt::Display for RobotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotError::NoSections => write!(f, "the robot has no section"),
            RobotError::TooManySections { count, max } => {
                write!(
                    f,
                    "the robot has {count} sections; at most {max} are supported"
                )
            }
            RobotError::Invalid {
                section: Some(i),
                field,
                reason,
            } => write!(f, "section {}: {field} {reason}", i + 1),
            RobotError::Invalid {
                section: None,
                field,
                reason,
            } => write!(f, "{field} {reason}"),
        }
    }
}

impl core::error::Error for RobotError {}

impl RobotError {
    /// Always [`ErrorKind::InvalidInput`].
    pub fn kind(&self) -> ErrorKind {
        ErrorKind::InvalidInput
    }
}

/// Why a pressure or torque cannot be applied.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ActuationError {
    /// A different number of values than the robot has sections.
    WrongCount {
        /// Values given.
        given: usize,
        /// Sections of the robot.
        sections: usize,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Zero-based section index.
        section: usize,
    },
    /// The pressure exceeds the section's limit (never clipped silently).
    AboveLimit {
        /// Zero-based section index.
        section: usize,
        /// The pressure asked for, Pa (signed).
        pressure_pa: f64,
        /// The section's limit, Pa.
        limit_pa: f64,
    },
    /// The torque's sign needs a chamber the section does not have.
    NoChamber {
        /// Zero-based section index.
        section: usize,
    },
}

impl fmt::Display for ActuationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ActuationError::WrongCount { given, sections } => {
                write!(f, "{given} pressures given for a robot with {sections} sections")
            }
            ActuationError::NotFinite { section } => {
                write!(f, "section {}: the pressure is not a finite number", section + 1)
            }
            ActuationError::AboveLimit {
                section,
                pressure_pa,
                limit_pa,
            } => write!(
                f,
                "section {}: |{:.1} kPa| exceeds the section's limit of {:.1} kPa",
                section + 1,
                pressure_pa / 1e3,
                limit_pa / 1e3
            ),
            ActuationError::NoChamber { section } => write!(
                f,
                "section {}: that bending direction needs a second chamber, which the section lacks",
                section + 1
            ),
        }
    }
}

impl core::error::Error for ActuationError {}

impl ActuationError {
    /// Always [`ErrorKind::InvalidInput`].
    pub fn kind(&self) -> ErrorKind {
        ErrorKind::InvalidInput
    }
}

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SolveError {
    /// The robot has more nodes than the solver's capacity `N`.
    TooManyNodes {
        /// Nodes the robot needs (`1 + Σ elements`).
        nodes: usize,
        /// Nodes the solver has room for.
        capacity: usize,
    },
    /// The load gives a different number of torques than the robot has sections.
    WrongTorqueCount {
        /// Torques given.
        given: usize,
        /// Sections of the robot.
        sections: usize,
    },
    /// A load value cannot be used.
    InvalidLoad {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A warm start came from a configuration of another robot.
    StartMismatch {
        /// Nodes of the start configuration.
        given: usize,
        /// Nodes of this robot.
        nodes: usize,
    },
    /// The tangent became singular.
    Singular,
    /// Newton's method did not converge.
    NotConverged {
        /// Iterations spent.
        iterations: usize,
        /// Infinity norm of the residual where it stopped, N or N·m.
        residual: f64,
    },
    /// Along the load path the equilibrium continuous with the start stops existing or
    /// becomes unstable (a limit point: snap-through or buckling) at this fraction of the
    /// load step.
    LimitPoint {
        /// Fraction of the load path reached, 0–1.
        load_fraction: f64,
        /// Which stage: `"torques"` or `"gravity and payload"` for a cold solve, `"load step"`
        /// for a warm one.
        stage: &'static str,
    },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::TooManyNodes { nodes, capacity } => write!(
                f,
                "the robot needs {nodes} nodes but the solver has room for {capacity}; use fewer elements"
            ),
            SolveError::WrongTorqueCount { given, sections } => write!(
                f,
                "{given} torques or pressures given for a robot with {sections} sections"
            ),
            SolveError::InvalidLoad { field, reason } => write!(f, "{field} {reason}"),
            SolveError::StartMismatch { given, nodes } => write!(
                f,
                "the start configuration has {given} nodes but the robot has {nodes}"
            ),
            SolveError::Singular => write!(f, "the tangent stiffness became singular"),
            SolveError::NotConverged { iterations, residual } => write!(
                f,
                "Newton's method did not converge in {iterations} iterations (residual {residual:.3e})"
            ),
            SolveError::LimitPoint { load_fraction, stage } => write!(
                f,
                "no stable equilibrium continuous with the start beyond {:.1} % of the {stage} (snap-through or buckling)",
                load_fraction * 100.0
            ),
        }
    }
}

impl core::error::Error for SolveError {}

impl SolveError {
    /// Bad arguments are [`ErrorKind::InvalidInput`]; a failed solve is
    /// [`ErrorKind::NoEquilibrium`].
    pub fn kind(&self) -> ErrorKind {
        match self {
            SolveError::TooManyNodes { .. }
            | SolveError::WrongTorqueCount { .. }
            | SolveError::InvalidLoad { .. }
            | SolveError::StartMismatch { .. } => ErrorKind::InvalidInput,
            SolveError::Singular
            | SolveError::NotConverged { .. }
            | SolveError::LimitPoint { .. } => ErrorKind::NoEquilibrium,
        }
    }
}

/// Why an inverse solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum InverseError {
    /// The target does not match the robot: 2 sections take a position, 3 a position and
    /// an angle; nothing else is square.
    Unsupported {
        /// Sections of the robot.
        sections: usize,
        /// Target components given (2 or 3).
        target_dims: usize,
    },
    /// A target coordinate is NaN or infinite.
    InvalidTarget,
    /// The load (payload, start) was refused.
    Solve(SolveError),
    /// Along the path from the start, the branch folds before the target (the target is
    /// beyond what this branch reaches; continuing would mean jumping to another branch).
    Fold {
        /// Fraction of the way from the start's tip to the target that was reached.
        target_fraction: f64,
    },
    /// A solution exists but needs a pressure above a section's limit.
    Unreachable {
        /// Zero-based section index.
        section: usize,
        /// The signed pressure it needs, Pa.
        pressure_pa: f64,
        /// The section's limit, Pa.
        limit_pa: f64,
    },
    /// No seed led to a stable, forward-consistent solution: the target is outside the
    /// reachable set (for this payload and base angle).
    NoSolution,
}

impl fmt::Display for InverseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InverseError::Unsupported {
                sections,
                target_dims,
            } => write!(
                f,
                "a {target_dims}-component target on a {sections}-section robot is not a square problem: use a position for 2 sections, a position and angle for 3"
            ),
            InverseError::InvalidTarget => write!(f, "the target is not finite"),
            InverseError::Solve(e) => write!(f, "{e}"),
            InverseError::Fold { target_fraction } => write!(
                f,
                "the solution branch ends {:.1} % of the way to the target (the map from pressures to tip folds there)",
                target_fraction * 100.0
            ),
            InverseError::Unreachable {
                section,
                pressure_pa,
                limit_pa,
            } => write!(
                f,
                "unreachable: section {} would need {:.1} kPa, beyond its {:.1} kPa limit",
                section + 1,
                pressure_pa / 1e3,
                limit_pa / 1e3
            ),
            InverseError::NoSolution => write!(
                f,
                "unreachable: no stable equilibrium puts the tip there with this payload and base angle"
            ),
        }
    }
}

impl core::error::Error for InverseError {}

impl From<SolveError> for InverseError {
    fn from(e: SolveError) -> Self {
        InverseError::Solve(e)
    }
}

impl InverseError {
    /// Bad targets are [`ErrorKind::InvalidInput`]; folds, pressure limits and "no solution"
    /// are [`ErrorKind::Unreachable`]; a refused or failed solve has its own kind.
    pub fn kind(&self) -> ErrorKind {
        match self {
            InverseError::Unsupported { .. } | InverseError::InvalidTarget => {
                ErrorKind::InvalidInput
            }
            InverseError::Solve(s) => s.kind(),
            InverseError::Fold { .. }
            | InverseError::Unreachable { .. }
            | InverseError::NoSolution => ErrorKind::Unreachable,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Each test lists every variant with its expected kind; the exhaustive matches (no
    // wildcard) stop a new variant from compiling until it is listed.

    #[test]
    fn solve_error_kinds() {
        let all = [
            (
                SolveError::TooManyNodes {
                    nodes: 70,
                    capacity: 65,
                },
                ErrorKind::InvalidInput,
            ),
            (
                SolveError::WrongTorqueCount {
                    given: 1,
                    sections: 2,
                },
                ErrorKind::InvalidInput,
            ),
            (
                SolveError::InvalidLoad {
                    field: "payload_kg",
                    reason: "must be finite",
                },
                ErrorKind::InvalidInput,
            ),
            (
                SolveError::StartMismatch {
                    given: 9,
                    nodes: 17,
                },
                ErrorKind::InvalidInput,
            ),
            (SolveError::Singular, ErrorKind::NoEquilibrium),
            (
                SolveError::NotConverged {
                    iterations: 25,
                    residual: 1.0,
                },
                ErrorKind::NoEquilibrium,
            ),
            (
                SolveError::LimitPoint {
                    load_fraction: 0.5,
                    stage: "load step",
                },
                ErrorKind::NoEquilibrium,
            ),
        ];
        for (e, expected) in all {
            // Every variant is listed above.
            match e {
                SolveError::TooManyNodes { .. }
                | SolveError::WrongTorqueCount { .. }
                | SolveError::InvalidLoad { .. }
                | SolveError::StartMismatch { .. }
                | SolveError::Singular
                | SolveError::NotConverged { .. }
                | SolveError::LimitPoint { .. } => {}
            }
            assert_eq!(e.kind(), expected, "{e:?}");
        }
    }

    #[test]
    fn inverse_error_kinds() {
        let solve_input = SolveError::StartMismatch {
            given: 9,
            nodes: 17,
        };
        let solve_failed = SolveError::Singular;
        let all = [
            (
                InverseError::Unsupported {
                    sections: 2,
                    target_dims: 3,
                },
                ErrorKind::InvalidInput,
            ),
            (InverseError::InvalidTarget, ErrorKind::InvalidInput),
            (InverseError::Solve(solve_input), ErrorKind::InvalidInput),
            (InverseError::Solve(solve_failed), ErrorKind::NoEquilibrium),
            (
                InverseError::Fold {
                    target_fraction: 0.5,
                },
                ErrorKind::Unreachable,
            ),
            (
                InverseError::Unreachable {
                    section: 0,
                    pressure_pa: 250e3,
                    limit_pa: 200e3,
                },
                ErrorKind::Unreachable,
            ),
            (InverseError::NoSolution, ErrorKind::Unreachable),
        ];
        for (e, expected) in all {
            // Every variant is listed above.
            match e {
                InverseError::Unsupported { .. }
                | InverseError::InvalidTarget
                | InverseError::Solve(_)
                | InverseError::Fold { .. }
                | InverseError::Unreachable { .. }
                | InverseError::NoSolution => {}
            }
            assert_eq!(e.kind(), expected, "{e:?}");
        }
    }

    #[test]
    fn robot_and_actuation_errors_are_invalid_input() {
        let robot = [
            RobotError::NoSections,
            RobotError::TooManySections { count: 9, max: 8 },
            RobotError::Invalid {
                section: Some(0),
                field: "ei_n_m2",
                reason: "must be positive",
            },
        ];
        for e in robot {
            match e {
                RobotError::NoSections
                | RobotError::TooManySections { .. }
                | RobotError::Invalid { .. } => {}
            }
            assert_eq!(e.kind(), ErrorKind::InvalidInput, "{e:?}");
        }
        let actuation = [
            ActuationError::WrongCount {
                given: 1,
                sections: 2,
            },
            ActuationError::NotFinite { section: 0 },
            ActuationError::AboveLimit {
                section: 1,
                pressure_pa: 250e3,
                limit_pa: 200e3,
            },
            ActuationError::NoChamber { section: 0 },
        ];
        for e in actuation {
            match e {
                ActuationError::WrongCount { .. }
                | ActuationError::NotFinite { .. }
                | ActuationError::AboveLimit { .. }
                | ActuationError::NoChamber { .. } => {}
            }
            assert_eq!(e.kind(), ErrorKind::InvalidInput, "{e:?}");
        }
    }
}
