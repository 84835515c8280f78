//! The one error type of the core, with structured variants, and its `Result` alias.

use crate::map::MapError;

/// Everything that can go wrong inside the core.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A map failed to parse or validate; every bad cell is listed.
    #[error("invalid map:\n{}", format_map_errors(.0))]
    Map(Vec<MapError>),
    /// A scenario file or value is wrong; `field` names the place.
    #[error("scenario field `{field}`: {reason}")]
    Scenario {
        /// Dotted path of the offending field, e.g. `roles[2]`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A trajectory file is wrong or does not replay as recorded; `field` names the place.
    #[error("trajectory field `{field}`: {reason}")]
    Trajectory {
        /// Dotted path of the offending field, e.g. `positions[5][0]`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The actions passed to `step` do not fit the environment.
    #[error("actions: {0}")]
    Actions(String),
    /// A configuration value is out of range.
    #[error("config `{field}`: {reason}")]
    Config {
        /// The field name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A checkpoint or weights file does not fit what it is loaded into.
    #[error("weights: {0}")]
    Weights(String),
    /// Training produced a non-finite loss.
    #[error("non-finite {what} at update {update} (env step {step})")]
    NonFinite {
        /// Which quantity, e.g. `losses/qf_loss`.
        what: String,
        /// Update counter.
        update: u64,
        /// Environment step counter.
        step: u64,
    },
    /// An error from the tensor library.
    #[error("tensor: {0}")]
    Tensor(String),
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

fn format_map_errors(errors: &[MapError]) -> String {
    errors.iter().map(|e| format!("  {e}")).collect::<Vec<_>>().join("\n")
}

impl From<candle_core::Error> for Error {
    fn from(e: candle_core::Error) -> Self {
        Error::Tensor(e.to_string())
    }
}
