//! The `Evaluation` handle: the page's Evaluate, the core's `experiment::compare` on the drawn
//! scenario, so the page reports for a map, roles, policies, seed and cap exactly what
//! `adversar eval --json` reports for them.

use adversar::Scenario;
use adversar::eval::EvalConfig;
use adversar::experiment::{Adversary, OwnedPlayer, Player, TeamSource, compare};
use wasm_bindgen::prelude::*;

use crate::dto::EvaluationResult;
use crate::error::{Failure, into_js_error, to_js};
use crate::policy::PolicyFile;
use crate::scene::{comm_radius, page_scenario, parse_scenario, unknown_policy};

/// The most instantiations one evaluation plays.
pub const MAX_INSTANTIATIONS: u32 = 1_000;

/// A scenario, the teams to compare and the adversary they all face.
#[wasm_bindgen]
pub struct Evaluation {
    scenario: Scenario,
    teams: Vec<OwnedPlayer>,
    adversary: OwnedPlayer,
}

#[wasm_bindgen]
impl Evaluation {
    /// An evaluation of a map in the reference text format with a role per start digit (as
    /// `new Sim`), against the shadowing adversary until `setAdversary` says otherwise.
    #[wasm_bindgen(constructor)]
    pub fn new(map_text: &str, roles: Vec<String>) -> Result<Evaluation, JsValue> {
        page_scenario(map_text, &roles).map(Self::of).map_err(into_js_error)
    }

    /// An evaluation of a scenario file (JSON or TOML) with its map inline, as `Sim.fromScenario`.
    #[wasm_bindgen(js_name = fromScenario)]
    pub fn from_scenario(text: &str) -> Result<Evaluation, JsValue> {
        parse_scenario(text).map(|(scenario, _)| Self::of(scenario)).map_err(into_js_error)
    }

    /// The communication radius (none for unlimited), as `Sim.setCommRadius`.
    #[wasm_bindgen(js_name = setCommRadius)]
    pub fn set_comm_radius(&mut self, radius: Option<f64>) -> Result<(), JsValue> {
        self.scenario.env.comm_radius = comm_radius(radius).map_err(into_js_error)?;
        Ok(())
    }

    /// Adds a classical team policy by name (`nearest`, `frontier`, ...).
    #[wasm_bindgen(js_name = addTeam)]
    pub fn add_team(&mut self, name: &str) -> Result<(), JsValue> {
        if adversar::baseline::by_name(name).is_none() {
            return Err(into_js_error(unknown_policy(name)));
        }
        self.teams.push(OwnedPlayer::Classical(name.to_owned()));
        Ok(())
    }

    /// Adds a trained team policy; it must fit the scenario (checked now, before anything plays).
    #[wasm_bindgen(js_name = addTrainedTeam)]
    pub fn add_trained_team(&mut self, file: &PolicyFile) -> Result<(), JsValue> {
        file.fit(&self.scenario, adversar::Role::Cooperative).map_err(into_js_error)?;
        self.teams.push(file.to_player().map_err(into_js_error)?);
        Ok(())
    }

    /// The adversaries' classical policy by name; `falsifying` shadows and claims the cells it
    /// stands on as visited, as on the page's board.
    #[wasm_bindgen(js_name = setAdversary)]
    pub fn set_adversary(&mut self, name: &str) -> Result<(), JsValue> {
        let choice = Adversary::parse(name).ok().filter(|a| !a.is_learned());
        let Some((choice, planner)) = choice.and_then(|a| Some((a, a.planner()?))) else {
            return Err(into_js_error(unknown_policy(name)));
        };
        choice.apply(&mut self.scenario);
        self.adversary = OwnedPlayer::Classical(planner.to_owned());
        Ok(())
    }

    /// A trained adversary; it must fit the scenario (checked now).
    #[wasm_bindgen(js_name = useAdversary)]
    pub fn use_adversary(&mut self, file: &PolicyFile) -> Result<(), JsValue> {
        file.fit(&self.scenario, adversar::Role::Adversary).map_err(into_js_error)?;
        self.scenario.env.falsify = false;
        self.adversary = file.to_player().map_err(into_js_error)?;
        Ok(())
    }

    /// Plays every team on `envs` seeded instantiations capped at `cap` steps from master seed
    /// `seed` (the core's evaluation, as `adversar eval --envs --cap --seed`), and returns an
    /// `EvaluationResult`: a row per team, in the order added, with the oracle bound.
    pub fn run(&self, envs: u32, cap: u32, seed: u32) -> Result<JsValue, JsValue> {
        self.measure(envs, cap, seed).map_err(into_js_error).and_then(|r| to_js(&r))
    }
}

impl Evaluation {
    fn of(scenario: Scenario) -> Self {
        Self { scenario, teams: Vec::new(), adversary: OwnedPlayer::Classical("shadow".to_owned()) }
    }

    pub(crate) fn measure(&self, envs: u32, cap: u32, seed: u32) -> Result<EvaluationResult, Failure> {
        if !(1..=MAX_INSTANTIATIONS).contains(&envs) {
            return Err(Failure::Input(format!(
                "instantiations: {envs}; give a whole number from 1 to {MAX_INSTANTIATIONS}"
            )));
        }
        if !(1..=crate::sim::MAX_EPISODE_LENGTH).contains(&cap) {
            return Err(Failure::Input(format!(
                "cap: {cap} steps; give a whole number from 1 to {}",
                crate::sim::MAX_EPISODE_LENGTH
            )));
        }
        let teams = self.teams.iter().map(OwnedPlayer::player).collect::<adversar::Result<Vec<Player<'_>>>>()?;
        let cfg = EvalConfig { envs: envs as usize, cap, seed: u64::from(seed), record: None };
        let comparison = compare(&self.scenario, TeamSource::AsDrawn, &teams, &self.adversary.player()?, &cfg)?;
        Ok(EvaluationResult::of(&comparison, &cfg))
    }
}
