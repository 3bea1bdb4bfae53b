//! The one error type of the solver core.
//!
//! User input at fault (a bad file, a bad job, a loop off its mesh) is kept apart from solver failures
//! (no convergence, NaN) and from internal bugs, as lyon does: the app shows the first kind as "fix your
//! input", the second as "try these settings", the third as "please report".

use std::fmt;

/// Every fallible function of the core returns `Result<T, Error>`.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The input is wrong; the message names the file, element or value at fault.
    Input(String),
    /// An iterative solve stopped before reaching its tolerance.
    NotConverged {
        /// What was being solved ("scale field", "correspondence step 3").
        system: String,
        iterations: usize,
        relative_residual: f64,
        tolerance: f64,
    },
    /// A NaN or infinity appeared; `what` names the stage and the element.
    NonFinite { what: String },
    /// A broken invariant: a bug in the solver, not in the input.
    Internal(String),
}

impl Error {
    /// Shorthand for an input error.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }

    /// Shorthand for an internal error.
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Internal(message.into())
    }

    /// True when the user's input is at fault.
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input(_))
    }

    /// The kind's name as the wasm boundary hands it on (the thrown `Error`'s `kind`): `input`,
    /// `not_converged`, `non_finite` or `internal`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Error::Input(_) => "input",
            Error::NotConverged { .. } => "not_converged",
            Error::NonFinite { .. } => "non_finite",
            Error::Internal(_) => "internal",
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(message) => write!(f, "{message}"),
            Error::NotConverged { system, iterations, relative_residual, tolerance } => write!(
                f,
                "{system}: the solver did not converge: relative residual {relative_residual:.3e} after \
                 {iterations} iterations (tolerance {tolerance:.1e}); try a stronger preconditioner or \
                 check the input for degenerate triangles"
            ),
            Error::NonFinite { what } => write!(f, "non-finite value (NaN or infinity): {what}"),
            Error::Internal(message) => write!(f, "internal error (please report): {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// Checks a stage's points where they are made, so a NaN is reported where it first appears: `stage`
/// ("fitting"), `element` ("shirt vertex"); the error names the first bad index and its value.
///
/// # Errors
/// `Error::NonFinite` naming the stage and the element.
pub fn check_finite_points(stage: &str, element: &str, points: &[glam::DVec3]) -> Result<()> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(i) => Err(Error::NonFinite { what: format!("{stage}: {element} {i} is {:?}; check the input for degenerate triangles near it", points[i]) }),
        None => Ok(()),
    }
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;
