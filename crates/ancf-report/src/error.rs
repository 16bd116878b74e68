//! One error type for every command: what kind of failure (so that a front end can pick its
//! exception or exit code) and the one-line message (the core's, prefixed with what failed).

use std::fmt;

use ancf_core::identify::IdentifyError;
use ancf_core::{ActuationError, InverseError, RobotError, SolveError};
use ancf_robot_file::RobotFileError;
use ancf_workspace::WorkspaceError;

/// What kind of failure an [`Error`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The input is wrong: a value out of range, a malformed file, a robot the solver cannot
    /// hold. (Python: `ValueError`.)
    InvalidInput,
    /// The solver found no equilibrium (Newton diverged, a singular tangent, a limit point
    /// on the load path). (Python: `ancf.ConvergenceError`.)
    NoEquilibrium,
    /// No solution within the pressure limits, or the branch followed ends before the
    /// target. (Python: `ancf.UnreachableError`.)
    Unreachable,
    /// The caller asked to stop. (Python: `KeyboardInterrupt`.)
    Interrupted,
    /// A file could not be read or written. (Python: `OSError`.)
    Io,
}

/// A failed command: its [`ErrorKind`] and a one-line message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// What kind of failure.
    pub kind: ErrorKind,
    /// The message, on one line.
    pub message: String,
}

/// The result of a command.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error of `kind`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }

    /// Bad input.
    pub fn invalid(message: impl Into<String>) -> Self {
        Error::new(ErrorKind::InvalidInput, message)
    }

    /// The same error with `prefix: ` before its message.
    #[must_use]
    pub fn context(mut self, prefix: &str) -> Self {
        self.message = format!("{prefix}: {}", self.message);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// The report's kind of a core error kind (the core classifies its own errors by variant).
pub fn core_kind(kind: ancf_core::ErrorKind) -> ErrorKind {
    match kind {
        ancf_core::ErrorKind::InvalidInput => ErrorKind::InvalidInput,
        ancf_core::ErrorKind::Unreachable => ErrorKind::Unreachable,
        // NoEquilibrium, and any kind a later core adds: a solver outcome.
        _ => ErrorKind::NoEquilibrium,
    }
}

impl From<SolveError> for Error {
    fn from(e: SolveError) -> Self {
        Error::new(core_kind(e.kind()), e.to_string())
    }
}

impl From<InverseError> for Error {
    fn from(e: InverseError) -> Self {
        Error::new(core_kind(e.kind()), e.to_string())
    }
}

impl From<RobotError> for Error {
    fn from(e: RobotError) -> Self {
        Error::invalid(e.to_string())
    }
}

impl From<ActuationError> for Error {
    fn from(e: ActuationError) -> Self {
        Error::invalid(e.to_string())
    }
}

impl From<RobotFileError> for Error {
    fn from(e: RobotFileError) -> Self {
        let kind = match e {
            RobotFileError::Io { .. } => ErrorKind::Io,
            _ => ErrorKind::InvalidInput,
        };
        Error::new(kind, e.to_string())
    }
}

impl From<WorkspaceError> for Error {
    fn from(e: WorkspaceError) -> Self {
        match e {
            WorkspaceError::Solver(s) => s.into(),
            other => Error::invalid(other.to_string()),
        }
    }
}

/// Bad data are [`ErrorKind::InvalidInput`]; a failure of the forward model keeps the kind of
/// its solver error (a rig with more nodes than the solver is bad input).
impl From<IdentifyError> for Error {
    fn from(e: IdentifyError) -> Self {
        let kind = match e {
            IdentifyError::Solve { error, .. } => core_kind(error.kind()),
            _ => ErrorKind::InvalidInput,
        };
        Error::new(kind, e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_the_variants() {
        assert_eq!(
            Error::from(InverseError::Solve(SolveError::Singular)).kind,
            ErrorKind::NoEquilibrium
        );
        assert_eq!(
            Error::from(InverseError::Solve(SolveError::TooManyNodes {
                nodes: 81,
                capacity: 65
            }))
            .kind,
            ErrorKind::InvalidInput
        );
        assert_eq!(
            Error::from(InverseError::NoSolution).kind,
            ErrorKind::Unreachable
        );
        assert_eq!(
            Error::from(SolveError::NotConverged {
                iterations: 1,
                residual: 1.0
            })
            .kind,
            ErrorKind::NoEquilibrium
        );
        let e = Error::invalid("bad").context("point 3");
        assert_eq!(
            (e.kind, e.to_string().as_str()),
            (ErrorKind::InvalidInput, "point 3: bad")
        );
    }
}
