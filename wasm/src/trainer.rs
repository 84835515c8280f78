//! The `Trainer` handle: the core's learner (the paper's Algorithm 1) with the `quick` preset on
//! the page's scenario, stepped in chunks by the page's module worker.
//!
//! `stepFor(n)` runs `n` trainer steps (each one step of every environment) and reports the
//! episodes that ended, so the worker can post curves between chunks and read `pause` or `stop`
//! messages; the worker measures steps per second, since the facade has no clock. `export` turns
//! the current weights into a `PolicyFile` that a `Sim` plays at once and the page can download.

use adversar::intrinsic::IntrinsicKind;
use adversar::train::{TrainConfig, Trainer as CoreTrainer};
use adversar::{RewardStructure, TargetMode};
use wasm_bindgen::prelude::*;

use crate::dto::{TrainEpisode, TrainProgress};
use crate::error::{Failure, into_js_error, to_js};
use crate::policy::PolicyFile;
use crate::scene::parse_scenario;

/// The name an exported policy carries.
const TRAINED_NAME: &str = "trained here";

/// A training run on the page's scenario.
#[wasm_bindgen]
pub struct Trainer {
    trainer: CoreTrainer,
}

#[wasm_bindgen]
impl Trainer {
    /// The `quick` preset on a scenario file (JSON or TOML, map inline) from `seed`; a positive
    /// `total_steps` replaces the preset's length (environment steps summed over environments).
    ///
    /// `goal` says what is learned on the scenario's map and roles: `"search"` trains a searcher
    /// as case IV does (the coverage reward, targets placed at random each episode, episodes run
    /// to their length), `"fixed"` learns the drawn targets' places as case III does (the baseline
    /// reward, fixed targets). `observation` is `"memory"`, `"reference"` (the paper's) or `"local"`.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: &str, seed: u32, total_steps: u32, goal: &str, observation: &str) -> Result<Trainer, JsValue> {
        let scenario = for_goal(scenario, goal, observation).map_err(into_js_error)?;
        Self::with_config(&scenario, seed, TrainConfig::quick(), total_steps)
    }

    /// Runs up to `n` trainer steps, stopping early once training is done.
    #[wasm_bindgen(js_name = stepFor)]
    pub fn step_for(&mut self, n: u32) -> Result<JsValue, JsValue> {
        let progress = self.advance(n).map_err(into_js_error)?;
        to_js(&progress)
    }

    /// The policies as trained so far, as a file a `Sim` can play and the page can download.
    pub fn export(&self) -> Result<PolicyFile, JsValue> {
        self.policy().map_err(into_js_error)
    }

    /// Environment steps so far, summed over environments (a JS number, not a BigInt).
    #[wasm_bindgen(getter, js_name = globalStep)]
    pub fn global_step(&self) -> f64 {
        self.trainer.global_step() as f64
    }

    /// Environment steps the run aims for.
    #[wasm_bindgen(getter, js_name = totalSteps)]
    pub fn total_steps(&self) -> f64 {
        self.trainer.config().total_steps as f64
    }

    /// True once the run has taken its steps.
    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.trainer.is_done()
    }
}

impl Trainer {
    /// A trainer with explicit settings (the tests shrink the preset).
    pub fn with_config(scenario: &str, seed: u32, cfg: TrainConfig, total_steps: u32) -> Result<Trainer, JsValue> {
        Self::build(scenario, seed, cfg, total_steps).map_err(into_js_error)
    }

    fn build(scenario: &str, seed: u32, mut cfg: TrainConfig, total_steps: u32) -> Result<Self, Failure> {
        let (scenario, _) = parse_scenario(scenario)?;
        if total_steps > 0 {
            cfg.total_steps = u64::from(total_steps);
        }
        Ok(Self { trainer: CoreTrainer::new(cfg, scenario, u64::from(seed))? })
    }

    pub(crate) fn advance(&mut self, n: u32) -> Result<TrainProgress, Failure> {
        let mut episodes = Vec::new();
        let mut losses = None;
        for _ in 0..n {
            if self.trainer.is_done() {
                break;
            }
            let report = self.trainer.step()?;
            let head = |h: usize| self.head_name(h);
            episodes.extend(report.episodes.iter().map(|e| TrainEpisode {
                global_step: report.global_step,
                coop_return: e.coop_return,
                flow_time: e.flow_time,
                length: e.length,
                head: head(e.head),
            }));
            losses = report.losses.map(|(coop, _)| coop).or(losses);
        }
        Ok(TrainProgress {
            global_step: self.trainer.global_step(),
            total_steps: self.trainer.config().total_steps,
            done: self.trainer.is_done(),
            episodes,
            head: self.head_name(self.trainer.head()),
            head_probs: self.trainer.head_probs(),
            qf_loss: losses.as_ref().map(|l| l.qf_loss),
            policy_loss: losses.as_ref().map(|l| l.policy_loss),
        })
    }

    pub(crate) fn policy(&self) -> Result<PolicyFile, Failure> {
        let (weights, manifest) = self.trainer.export(env!("CARGO_PKG_VERSION"))?;
        Ok(PolicyFile::from_parts(TRAINED_NAME, manifest, weights))
    }

    fn head_name(&self, head: usize) -> &'static str {
        self.trainer.config().heads.get(head).map_or("?", |k: &IntrinsicKind| k.name())
    }
}

/// The page's scenario set up for `goal` with `observation`, as a scenario file again.
fn for_goal(text: &str, goal: &str, observation: &str) -> Result<String, Failure> {
    let (mut scenario, seed) = parse_scenario(text)?;
    scenario.env.observation = serde_json::from_value(serde_json::Value::from(observation)).map_err(|_| {
        Failure::Input(format!("observation: {observation:?} is none of \"memory\", \"reference\", \"local\""))
    })?;
    match goal {
        "search" => {
            scenario.env.reward = RewardStructure::Coverage;
            scenario.env.targets = TargetMode::Random;
            scenario.env.stop_when_found = false;
        }
        "fixed" => {
            scenario.env.reward = RewardStructure::Baseline;
            scenario.env.targets = TargetMode::Fixed;
            scenario.env.stop_when_found = true;
        }
        other => return Err(Failure::Input(format!("goal: {other:?} is neither \"search\" nor \"fixed\""))),
    }
    let mut file = scenario.to_file();
    file.seed = u64::from(seed);
    serde_json::to_string(&file).map_err(|e| Failure::Input(format!("scenario: {e}")))
}
