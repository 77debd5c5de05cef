//! Restricted least-squares fit of sampled angles (§6.2), periodic closure (§6.3) and the
//! seed's weighted average of wingbeats (§6.3).

use thiserror::Error;

use crate::wingbeat::Wingbeat;

/// Errors of the fitting routines.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FitError {
    /// A linear system of the fit is singular.
    #[error("{what}: the linear system is singular")]
    Singular {
        /// Which system.
        what: String,
    },
}

/// Make `wb` periodic: continuous to the 4th derivative at both stroke boundaries and across
/// the wrap from upstroke to the next downstroke (§6.3, 9 repeats, middle wingbeat kept).
pub fn periodic_closure(wb: &Wingbeat) -> Result<Wingbeat, FitError> {
    let _ = wb;
    Err(FitError::Singular {
        what: "periodic closure not implemented yet".into(),
    })
}
