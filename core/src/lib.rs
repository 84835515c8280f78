//! AdverSAR core: the search-and-rescue gridworld, its rewards, the learner and the evaluation.
//!
//! Everything here is pure: no files, clocks, threads, printing or web types.
//! Randomness comes in as seeded generators, time as step counts.

pub mod error;
pub mod map;
pub mod rng;
pub mod sac;

pub use error::{Error, Result};
pub use map::{Cell, Map, MapError, MapErrorKind, Pos};
