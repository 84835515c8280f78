//! The workloads of `adversar bench wasm` (`adversar::workload`), exported so that Node can time
//! them in wasm while the CLI times the same code natively.

use adversar::Map;
use adversar::sac::SacConfig;
use adversar::workload::{self, UpdateWorkload};
use wasm_bindgen::prelude::*;

use crate::error::{Failure, into_js_error};

/// Steps the paper's scenario on a map `steps` times with random actions; returns a checksum.
#[wasm_bindgen(js_name = benchEnvSteps)]
pub fn bench_env_steps(map_text: &str, steps: u32) -> Result<f32, JsValue> {
    let map = Map::parse(map_text).map_err(|e| into_js_error(Failure::Core(adversar::Error::Map(e))))?;
    workload::env_steps(&map, steps).map_err(|e| into_js_error(e.into()))
}

/// The page's training preset on a map for `steps` environment steps; returns the steps taken.
#[wasm_bindgen(js_name = benchPageTraining)]
pub fn bench_page_training(map_text: &str, steps: u32) -> Result<f64, JsValue> {
    let map = Map::parse(map_text).map_err(|e| into_js_error(Failure::Core(adversar::Error::Map(e))))?;
    let taken = workload::page_training(&map, u64::from(steps), 0).map_err(|e| into_js_error(e.into()))?;
    Ok(taken as f64)
}

/// One critic net's `[1024, 128] @ [128, 128]` product, `reps` times; returns a checksum.
#[wasm_bindgen(js_name = benchCriticMatmul)]
pub fn bench_critic_matmul(reps: u32) -> Result<f32, JsValue> {
    workload::critic_matmul(reps).map_err(|e| into_js_error(e.into()))
}

/// Both teams of the reference setting and a random batch, updated on demand.
#[wasm_bindgen]
pub struct UpdateBench {
    workload: UpdateWorkload,
}

#[wasm_bindgen]
impl UpdateBench {
    /// The learner at the `quick` batch size (256) or, with `reference`, the paper's (1024).
    #[wasm_bindgen(constructor)]
    pub fn new(reference: bool) -> Result<UpdateBench, JsValue> {
        let cfg = if reference { SacConfig::paper() } else { SacConfig::quick() };
        let workload = UpdateWorkload::new(&cfg, 0).map_err(|e| into_js_error(e.into()))?;
        Ok(Self { workload })
    }

    /// One cooperative and one adversary update.
    pub fn update(&mut self) -> Result<(), JsValue> {
        self.workload.update().map_err(|e| into_js_error(e.into()))
    }
}
