//! `evaluate`: the core's `experiment::compare` on an environment's scenario, the evaluation
//! `adversar eval` and the page run, so Python gets the same numbers for the same scenario,
//! policies, seed and cap.

use adversar::eval::EvalConfig;
use adversar::experiment::{Adversary, OwnedPlayer, Player, TeamSource, compare};
use pyo3::prelude::*;

use crate::env::Env;
use crate::error::{Failure, Result};

/// A side as Python gives it: a classical policy's name, or a trained policy's name, manifest
/// (JSON text) and weights.
#[derive(FromPyObject)]
pub enum Side {
    /// A classical policy by name.
    #[pyo3(transparent)]
    Classical(String),
    /// `(name, manifest_json, weights)`.
    Trained((String, String, Vec<u8>)),
}

/// A side with its manifest read.
fn read(side: Side) -> Result<OwnedPlayer> {
    Ok(match side {
        Side::Classical(name) => OwnedPlayer::Classical(name),
        Side::Trained((name, manifest, weights)) => OwnedPlayer::from_files(&name, &manifest, weights)?,
    })
}

/// Plays every team of `teams` against `adversary` on `envs` instantiations of `env`'s scenario
/// capped at `cap` steps from master seed `seed`, with the scenario's team as drawn, recording
/// instantiation `record` when given; returns the JSON of `adversar eval --json`'s reports and the
/// notes of what was fitted.
#[pyfunction]
#[pyo3(signature = (env, teams, adversary, envs, cap, seed, record=None))]
pub fn evaluate(
    env: PyRef<'_, Env>,
    teams: Vec<Side>,
    adversary: Side,
    envs: usize,
    cap: u32,
    seed: u64,
    record: Option<usize>,
) -> Result<(String, Vec<String>)> {
    if let Some(k) = record.filter(|&k| k >= envs) {
        return Err(Failure::Input(format!(
            "record: instantiation {k}, but there are only {envs} (0 to {})",
            envs.saturating_sub(1)
        )));
    }
    let teams = teams.into_iter().map(read).collect::<Result<Vec<_>>>()?;
    // A classical adversary is the core's `Adversary` by name (`falsifying` shadows and claims the
    // cells it stands on as visited); a trained one plays as its manifest says.
    let mut scenario = env.scenario().clone();
    let adversary = match adversary {
        Side::Classical(name) => {
            let choice = Adversary::parse(&name)?;
            let planner = choice
                .planner()
                .ok_or_else(|| Failure::Input(format!("adversary: `{name}` is a trained policy: give its folder")))?;
            choice.apply(&mut scenario);
            OwnedPlayer::Classical(planner.to_owned())
        }
        trained => read(trained)?,
    };
    let players = teams.iter().map(OwnedPlayer::player).collect::<adversar::Result<Vec<Player<'_>>>>()?;
    let cfg = EvalConfig { envs, cap, seed, record };
    let comparison = compare(&scenario, TeamSource::AsDrawn, &players, &adversary.player()?, &cfg)?;
    let json = serde_json::to_string(&comparison.reports).map_err(|e| Failure::Input(e.to_string()))?;
    Ok((json, comparison.notes))
}

/// Reads a trajectory file's text (`adversar-trajectory/1`) and, when `replay`, plays it again in
/// the core, checking every step, every find and the flow time; returns the file as JSON and the
/// steps replayed (0 without `replay`). A file that does not replay is refused, naming the step.
#[pyfunction]
#[pyo3(signature = (text, replay=true))]
pub fn load_trajectory(text: &str, replay: bool) -> Result<(String, usize)> {
    let t = adversar::trajectory::Trajectory::parse(text)?;
    let steps = if replay { t.replay()?.steps } else { 0 };
    Ok((t.to_json(), steps))
}
