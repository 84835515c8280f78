//! The browser facade over the adversar core: a few opaque handles (`Sim`, `PolicyFile`,
//! `Trainer`, `Evaluation`), boundary types of its own (`dto`), and one error conversion (`error`).
//!
//! This crate is the only one that touches `wasm-bindgen`, `js-sys` or `serde-wasm-bindgen`, and
//! the only place getrandom's wasm backend is switched on. It holds no logic the core lacks: it
//! picks policies by name or loads trained ones, steps the environment or the learner, and copies
//! a frame out for the page to draw. `bench` holds the workloads `adversar bench wasm` times.

pub mod bench;
pub mod dto;
mod error;
mod evaluate;
mod policy;
#[cfg(target_feature = "atomics")]
mod pool;
mod scene;
mod sim;
mod timeline;
mod trainer;

pub use evaluate::Evaluation;
pub use policy::PolicyFile;
pub use sim::Sim;
pub use trainer::Trainer;

use adversar::Map;
use wasm_bindgen::prelude::*;

use crate::dto::{MapProblem, MapRules};
use crate::error::to_js;

/// Every problem of a map text, each with row, column and reason; an empty array when it is valid.
#[wasm_bindgen(js_name = validateMap)]
pub fn validate_map(text: &str) -> Result<JsValue, JsValue> {
    let problems: Vec<MapProblem> = match Map::parse(text) {
        Ok(_) => Vec::new(),
        Err(errors) => errors.iter().map(MapProblem::from_core).collect(),
    };
    to_js(&problems)
}

/// The map text format's alphabet and limits (`MapRules`), from core's `map` module: the page's
/// editor places and counts characters by these, and `validateMap` judges the result.
#[wasm_bindgen(js_name = mapRules)]
pub fn map_rules() -> Result<JsValue, JsValue> {
    to_js(&MapRules::of_core(sim::MAX_EPISODE_LENGTH, scene::MAX_COMM_RADIUS))
}

/// The policy names the page may offer: `{ cooperative: [...], adversary: [...] }`.
#[wasm_bindgen(js_name = policyNames)]
pub fn policy_names() -> Result<JsValue, JsValue> {
    #[derive(serde::Serialize)]
    struct Names {
        cooperative: Vec<&'static str>,
        adversary: Vec<&'static str>,
    }
    // The core's lists in their order.
    let adversary = adversar::experiment::Adversary::planned().map(adversar::experiment::Adversary::name).to_vec();
    to_js(&Names { cooperative: adversar::baseline::SEARCHERS.to_vec(), adversary })
}

/// The facade's version, for the page's footer and for checking a stale bundle.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_owned()
}
