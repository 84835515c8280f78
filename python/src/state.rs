//! What a handle's pickle carries beside its construction arguments: its state, as JSON bytes.
//!
//! Each handle's `__reduce__` gives `(class, construction arguments, state)`; pickle (and
//! `copy.deepcopy`, cloudpickle, process pools) rebuilds the handle from the arguments and hands it
//! the state through `__setstate__`. The state is made of the core's own snapshots (`EnvSnapshot`,
//! `RngState`, `PolicyMemory`; training checkpoints store the first two the same way) in one JSON
//! object tagged with [`FORMAT`], so that bytes from another version are refused with a message.

use adversar::baseline::PolicyMemory;
use adversar::env::{EnvSnapshot, RngState};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Failure, Result};

/// The name and version of the state's layout.
pub(crate) const FORMAT: &str = "adversar-python-state/1";

/// An `Env`'s episode and the trajectory hash of it so far.
#[derive(Serialize, Deserialize)]
pub(crate) struct EnvState {
    pub snapshot: EnvSnapshot,
    pub trace: u64,
}

/// A `VecEnv`'s master seed (a seeded reset changes it), every episode and the pooled visit counts.
#[derive(Serialize, Deserialize)]
pub(crate) struct VecEnvState {
    pub seed: u64,
    pub envs: Vec<EnvSnapshot>,
    pub counts: Vec<u32>,
}

/// A `Baseline`'s stream and what its policy remembers of the episode.
#[derive(Serialize, Deserialize)]
pub(crate) struct BaselineState {
    pub rng: RngState,
    pub memory: PolicyMemory,
}

#[derive(Serialize, Deserialize)]
struct Tagged<T> {
    format: String,
    state: T,
}

/// The tag alone, read before the state so that another layout is named, not misparsed.
#[derive(Deserialize)]
struct Format {
    format: String,
}

/// The state as the bytes a pickle carries.
pub(crate) fn encode<T: Serialize>(state: T) -> Result<Vec<u8>> {
    serde_json::to_vec(&Tagged { format: FORMAT.to_owned(), state }).map_err(|e| Failure::Input(format!("state: {e}")))
}

/// The state [`encode`] wrote.
pub(crate) fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T> {
    let refused = |why: String| Failure::Input(format!("state: {why}; expected what a handle pickled as {FORMAT}"));
    let Format { format } = serde_json::from_slice(bytes).map_err(|e| refused(e.to_string()))?;
    if format != FORMAT {
        return Err(refused(format!("its format is {format}")));
    }
    let tagged: Tagged<T> = serde_json::from_slice(bytes).map_err(|e| refused(e.to_string()))?;
    Ok(tagged.state)
}
