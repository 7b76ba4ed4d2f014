//! One error type: every message names what was being read or written and the problem.

use std::io;

#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// An I/O error while doing `what` (e.g. "reading photon map out/ring.pm").
    #[error("{what}: {error}")]
    Io { what: String, error: io::Error },
    /// The data is not a valid photon file, or a photon is not storable.
    #[error("{what}: {problem}")]
    Invalid { what: String, problem: String },
}

impl MapError {
    pub(crate) fn io(what: &str, error: io::Error) -> MapError {
        MapError::Io {
            what: what.to_string(),
            error,
        }
    }

    pub(crate) fn invalid(what: &str, problem: impl Into<String>) -> MapError {
        MapError::Invalid {
            what: what.to_string(),
            problem: problem.into(),
        }
    }
}
