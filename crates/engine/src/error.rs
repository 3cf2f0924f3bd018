//! Engine errors.  Every failure the caller can cause (bad input) or meet (a collapsed
//! time step, non-finite values) is an error value, never a panic.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum EngineError {
    /// Invalid input: the message names the field and the offending value.
    InvalidInput(String),
    /// The simulation reached a state it cannot continue from (NaN, dt → 0).
    Breakdown(String),
    /// The caller asked to stop (e.g. Ctrl-C); the state is consistent at a step boundary.
    Interrupted,
}

impl EngineError {
    pub fn invalid(msg: impl Into<String>) -> Self {
        EngineError::InvalidInput(msg.into())
    }
}

impl fmt::Display for EngineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EngineError::InvalidInput(m) => write!(f, "invalid input: {m}"),
            EngineError::Breakdown(m) => write!(f, "simulation breakdown: {m}"),
            EngineError::Interrupted => write!(f, "interrupted"),
        }
    }
}

impl std::error::Error for EngineError {}

pub type Result<T> = std::result::Result<T, EngineError>;
