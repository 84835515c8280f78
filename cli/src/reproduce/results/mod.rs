//! The reproduction's result files: `results.json` (the [`Results`] schema) and `RESULTS.md`,
//! collected once from the per-piece result files of a finished plan.

mod collect;
mod general;
mod machine;
mod markdown;
mod schema;

use anyhow::Result;

pub use collect::collect;
pub use markdown::markdown;
pub use schema::{General, Results, Row, Shared};

use super::layout::{self, Layout};

/// Writes `results.json` and `RESULTS.md` into the output folder.
pub fn write(folder: &Layout, results: &Results) -> Result<()> {
    layout::write_json(&folder.results_json(), results)?;
    layout::write_text(&folder.results_md(), &markdown(results))
}
