//! The one error type of the core, with structured variants, and its `Result` alias; and the
//! problems of a map, which [`Error::Map`] lists (their text is written beside the map's limits, in
//! `map`).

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
    /// A trained policy's files do not read (the message names the file and the place).
    #[error("{0}")]
    Policy(String),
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

/// One problem with a map, at a cell when it has one (rows and columns count from 0).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MapError {
    /// Row of the bad cell, if the problem has a place.
    pub row: Option<usize>,
    /// Column of the bad cell, if the problem has a place.
    pub col: Option<usize>,
    /// What is wrong.
    pub kind: MapErrorKind,
}

/// What is wrong with a map.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MapErrorKind {
    /// The text has no rows.
    Empty,
    /// More than 64 rows or columns.
    TooLarge {
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// A character the format does not know (doors included: DECISIONS "Maps").
    UnknownChar(char),
    /// A row whose length differs from the first row's.
    Ragged {
        /// Cells in this row.
        len: usize,
        /// Cells in the first row.
        expected: usize,
    },
    /// A cell of the outer ring that is not a wall.
    MissingBorder,
    /// A start digit used twice.
    DuplicateAgent(u8),
    /// A start digit missing while a higher one is present.
    AgentGap(u8),
    /// The digit `0`, which names no agent.
    ZeroAgent,
    /// No start digit at all.
    NoAgents,
    /// A target letter used twice.
    DuplicateTarget(char),
    /// A target letter missing while a later one is present.
    TargetGap(char),
    /// A letter past `H`.
    TooManyTargets(char),
    /// A target on a wall or outside the grid (maps built in code).
    TargetBlocked,
    /// A start on a wall or outside the grid (maps built in code).
    StartBlocked,
    /// Two things on one cell (maps built in code).
    Overlap,
    /// A target that no agent can walk to.
    Unreachable,
    /// The input is binary data (a NUL byte or bytes that are not UTF-8), not map text.
    NotText,
}

impl MapError {
    /// An error at a cell.
    pub fn at(row: usize, col: usize, kind: MapErrorKind) -> Self {
        Self { row: Some(row), col: Some(col), kind }
    }

    /// An error without a place.
    pub fn whole(kind: MapErrorKind) -> Self {
        Self { row: None, col: None, kind }
    }
}
