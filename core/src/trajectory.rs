//! Recorded episodes: the trajectory file (`adversar-trajectory/1`) that `adversar eval --record`
//! writes, the page exports and imports, `adversar replay` checks and Python loads. The scenario,
//! the environment's seed and every step's actions are enough to play an episode again (the core
//! is deterministic); the positions, the targets and the flow time are kept beside them, so a
//! replay can be checked against them and a file read without replaying it.

use serde::{Deserialize, Serialize};

use crate::env::{Action, Env};
use crate::map::{Map, Pos};
use crate::scenario::{Scenario, ScenarioFile};
use crate::{Error, Result};

/// The format name a trajectory file carries.
pub const TRAJECTORY_FORMAT: &str = "adversar-trajectory/1";

fn format_name() -> String {
    TRAJECTORY_FORMAT.to_owned()
}

/// One episode, step by step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// [`TRAJECTORY_FORMAT`].
    #[serde(default = "format_name")]
    pub format: String,
    /// Which instantiation of an evaluation (0 for an episode played on the page).
    pub env: usize,
    /// The scenario as played (its map inline), `None` in files from before it was recorded.
    #[serde(default)]
    pub scenario: Option<ScenarioFile>,
    /// The environment's seed: `Env::new(&scenario, env_seed)` starts the episode.
    #[serde(default)]
    pub env_seed: u64,
    /// Who played the cooperative agents.
    #[serde(default)]
    pub cooperative: String,
    /// Who played the adversaries.
    #[serde(default)]
    pub adversary: String,
    /// The episode's targets.
    pub targets: Vec<[u16; 2]>,
    /// `positions[t][i]`: agent `i` after `t` steps (`t = 0` is the start).
    pub positions: Vec<Vec<[u16; 2]>>,
    /// `actions[t][i]`: the action agent `i` chose at step `t + 1` (a random transition may have
    /// replaced it; the environment's seed replays that too).
    #[serde(default)]
    pub actions: Vec<Vec<Action>>,
    /// The step at which each target was found.
    pub found_at: Vec<Option<u32>>,
    /// The step every target was found, if it was.
    #[serde(default)]
    pub flow_time: Option<u32>,
}

/// Records an episode while it is played.
#[derive(Debug, Clone)]
pub struct Recorder {
    trajectory: Trajectory,
}

impl Recorder {
    /// Starts recording `env`, just reset from seed `env_seed` on `scenario`.
    pub fn start(scenario: &Scenario, env: &Env, env_seed: u64, cooperative: &str, adversary: &str) -> Self {
        Self {
            trajectory: Trajectory {
                format: format_name(),
                env: 0,
                scenario: Some(scenario.to_file()),
                env_seed,
                cooperative: cooperative.to_owned(),
                adversary: adversary.to_owned(),
                targets: cells(env.targets()),
                positions: vec![cells(env.positions())],
                actions: Vec::new(),
                found_at: env.found_at().to_vec(),
                flow_time: None,
            },
        }
    }

    /// Which instantiation of an evaluation this is.
    pub fn instantiation(mut self, env: usize) -> Self {
        self.trajectory.env = env;
        self
    }

    /// Records a step: the actions chosen, then `env` after it.
    pub fn step(&mut self, actions: &[Action], env: &Env) {
        self.trajectory.actions.push(actions.to_vec());
        self.trajectory.positions.push(cells(env.positions()));
        self.trajectory.found_at = env.found_at().to_vec();
        self.trajectory.flow_time = env.info().all_found_at;
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> usize {
        self.trajectory.actions.len()
    }

    /// The recording so far.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// Forgets every step after the first `steps` (playing on from an earlier step).
    pub fn truncate(&mut self, steps: usize, env: &Env) {
        self.trajectory.actions.truncate(steps);
        self.trajectory.positions.truncate(steps + 1);
        self.trajectory.found_at = env.found_at().to_vec();
        self.trajectory.flow_time = env.info().all_found_at;
    }

    /// The recording.
    pub fn finish(self) -> Trajectory {
        self.trajectory
    }
}

/// What replaying a trajectory found: it played as recorded.
#[derive(Debug, Clone)]
pub struct Replayed {
    /// Steps played.
    pub steps: usize,
    /// The flow time, as recorded.
    pub flow_time: Option<u32>,
    /// The environment after the last step.
    pub env: Env,
}

impl Trajectory {
    /// Reads a trajectory file (JSON); an error names the line, the column and the field.
    pub fn parse(text: &str) -> Result<Self> {
        let t: Self = serde_json::from_str(text).map_err(|e| Error::Trajectory {
            field: "(json)".into(),
            reason: format!("line {}, column {}: {e}", e.line(), e.column()),
        })?;
        if t.format != TRAJECTORY_FORMAT {
            return Err(bad("format", format!("`{}`, expected `{TRAJECTORY_FORMAT}`", t.format)));
        }
        Ok(t)
    }

    /// The file's text (pretty JSON).
    pub fn to_json(&self) -> String {
        // Plain data; serialising it cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The scenario the episode was played on.
    pub fn scenario(&self) -> Result<Scenario> {
        let file =
            self.scenario.clone().ok_or_else(|| bad("scenario", "missing: this file cannot be replayed".into()))?;
        let text = file
            .map_inline
            .clone()
            .ok_or_else(|| bad("scenario.map_inline", "missing: the map must be inline".into()))?;
        let map = Map::parse(&text).map_err(Error::Map)?;
        file.build("trajectory", map)
    }

    /// The environment after the first `steps` recorded steps, each checked against the recorded
    /// positions: an error names the first step and agent that differ.
    pub fn env_after(&self, steps: usize) -> Result<Env> {
        self.play(steps, |_, _| {})
    }

    /// Plays every recorded step again and checks the positions, the finds and the flow time.
    pub fn replay(&self) -> Result<Replayed> {
        self.replay_each(|_, _| {})
    }

    /// [`Trajectory::replay`], calling `on_step(t, env)` at the start (`t = 0`) and after each step.
    pub fn replay_each(&self, on_step: impl FnMut(usize, &Env)) -> Result<Replayed> {
        let env = self.play(self.actions.len(), on_step)?;
        if env.found_at() != self.found_at.as_slice() {
            return Err(bad("found_at", format!("replayed {:?}, recorded {:?}", env.found_at(), self.found_at)));
        }
        let flow_time = env.info().all_found_at;
        if flow_time != self.flow_time {
            return Err(bad("flow_time", format!("replayed {flow_time:?}, recorded {:?}", self.flow_time)));
        }
        Ok(Replayed { steps: self.actions.len(), flow_time, env })
    }

    fn play(&self, steps: usize, mut on_step: impl FnMut(usize, &Env)) -> Result<Env> {
        if steps > self.actions.len() {
            return Err(bad("actions", format!("{} steps recorded, not {steps}", self.actions.len())));
        }
        let scenario = self.scenario()?;
        let mut env = Env::new(&scenario, self.env_seed);
        if cells(env.targets()) != self.targets {
            return Err(bad("targets", "the scenario and seed place the targets elsewhere than recorded".into()));
        }
        self.check_positions(0, &env)?;
        on_step(0, &env);
        for (t, actions) in self.actions[..steps].iter().enumerate() {
            env.step(actions).map_err(|e| bad(&format!("actions[{t}]"), e.to_string()))?;
            self.check_positions(t + 1, &env)?;
            on_step(t + 1, &env);
        }
        Ok(env)
    }

    fn check_positions(&self, t: usize, env: &Env) -> Result<()> {
        let Some(recorded) = self.positions.get(t) else { return Ok(()) };
        let now = cells(env.positions());
        match now.iter().zip(recorded).position(|(a, b)| a != b) {
            None if now.len() == recorded.len() => Ok(()),
            None => Err(bad(
                &format!("positions[{t}]"),
                format!("{} agents, the scenario has {}", recorded.len(), now.len()),
            )),
            Some(i) => Err(bad(
                &format!("positions[{t}][{i}]"),
                format!("agent {} replays to {:?}, recorded {:?}", i + 1, now[i], recorded[i]),
            )),
        }
    }
}

fn bad(field: &str, reason: String) -> Error {
    Error::Trajectory { field: field.to_owned(), reason }
}

/// Cells as `[row, col]` pairs.
pub fn cells(ps: &[Pos]) -> Vec<[u16; 2]> {
    ps.iter().map(|p| [p.row, p.col]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline;
    use crate::scenario::RewardStructure;

    fn played(seed: u64) -> Trajectory {
        let map = Map::parse("########\n#1    A#\n#  ##  #\n#2    3#\n########\n").unwrap();
        let mut s = Scenario::paper("room", map, 1, RewardStructure::Baseline).unwrap();
        s.env.random_transition = 0.3;
        let mut env = Env::new(&s, seed);
        let mut rec = Recorder::start(&s, &env, seed, "random", "shadow");
        let (mut coop, mut adv) = (baseline::by_name("random").unwrap(), baseline::by_name("shadow").unwrap());
        let mut rng = crate::rng::stream(seed, 1);
        let mut actions = vec![0; 3];
        while !env.is_over() {
            coop.act(&env, &[0, 1], &mut rng, &mut actions);
            adv.act(&env, &[2], &mut rng, &mut actions);
            env.step(&actions).unwrap();
            rec.step(&actions, &env);
        }
        rec.finish()
    }

    #[test]
    fn a_recorded_episode_replays_from_its_file_and_a_changed_one_is_named() {
        let t = played(4);
        let again = Trajectory::parse(&t.to_json()).unwrap();
        assert_eq!(again, t);
        let replayed = again.replay().unwrap();
        assert_eq!((replayed.steps, replayed.flow_time), (t.actions.len(), t.flow_time));
        assert!(t.flow_time.is_some(), "random walk finds the target in a small room within 500 steps");
        let mut moved = t.clone();
        moved.positions[3][1] = [1, 1];
        let err = moved.replay().unwrap_err().to_string();
        assert!(err.contains("trajectory field `positions[3][1]`: agent 2"), "{err}");
        let mut seed = t.clone();
        seed.env_seed += 1;
        assert!(seed.replay().is_err(), "another seed draws other random transitions");
        assert_eq!(t.env_after(2).unwrap().positions().len(), 3);
        assert!(Trajectory::parse("{\"format\": \"x\"}").unwrap_err().to_string().contains("line 1"));
        let mut old = serde_json::to_value(&t).unwrap();
        old["format"] = "adversar-trajectory/9".into();
        assert!(Trajectory::parse(&old.to_string()).unwrap_err().to_string().contains("adversar-trajectory/9"));
    }
}
