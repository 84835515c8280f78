//! Boundary types: plain data that crosses into JavaScript, separate from the core's own types so
//! the core never learns how the page sees it.
//!
//! Field names are camelCase on the JS side; cells are `[row, col]` pairs, rows from the top.

use adversar::map::{self, MAX_AGENTS, MAX_SIDE, MAX_TARGETS};
use adversar::{MapError, Role};
use serde::{Deserialize, Serialize};

/// One problem with a map, at a cell when it has one.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MapProblem {
    /// Row of the bad cell, or `null` for a problem of the whole map.
    pub row: Option<usize>,
    /// Column of the bad cell, or `null`.
    pub col: Option<usize>,
    /// What is wrong, without the place.
    pub reason: String,
    /// The full message, place included, as the CLI prints it.
    pub message: String,
}

impl MapProblem {
    /// The boundary form of a core map error.
    pub fn from_core(e: &MapError) -> Self {
        let placeless = MapError { row: None, col: None, kind: e.kind.clone() };
        Self { row: e.row, col: e.col, reason: placeless.to_string(), message: e.to_string() }
    }
}

/// The map text format's alphabet and limits as core's parser reads them, so the page's editor
/// keeps no copy of its own.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct MapRules {
    /// The wall character, `#`.
    pub wall: char,
    /// The floor character written, a space.
    pub floor: char,
    /// Every character read as floor (the space and `!`).
    pub floors: Vec<char>,
    /// The start digits in agent order, `1` to `9`.
    pub agents: String,
    /// The target letters in order, `A` to `H`.
    pub targets: String,
    /// The largest side, in cells.
    pub max_side: usize,
    /// The most agents a map may place.
    pub max_agents: usize,
    /// The most targets a map may place.
    pub max_targets: usize,
    /// The longest episode cap `Sim.setEpisodeLength` takes.
    pub max_episode_length: u32,
    /// The largest communication radius `Sim.setCommRadius` takes.
    pub max_comm_radius: u16,
}

impl MapRules {
    /// The rules of core's `map` module.
    pub fn of_core(max_episode_length: u32, max_comm_radius: u16) -> Self {
        Self {
            wall: map::WALL,
            floor: map::FLOOR,
            floors: vec![map::FLOOR, map::FLOOR_READ],
            agents: (0..MAX_AGENTS).map(map::agent_char).collect(),
            targets: (0..MAX_TARGETS).map(map::target_char).collect(),
            max_side: MAX_SIDE,
            max_agents: MAX_AGENTS,
            max_targets: MAX_TARGETS,
            max_episode_length,
            max_comm_radius,
        }
    }
}

/// What the page draws after each tick: a small copy of the simulation's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Frame {
    /// Grid rows.
    pub rows: usize,
    /// Grid columns.
    pub cols: usize,
    /// Steps taken in this episode.
    pub step: u32,
    /// True once the episode terminated or was truncated.
    pub over: bool,
    /// The step at which the last target was found, once it was.
    pub flow_time: Option<u32>,
    /// The oracle lower bound on flow time for this episode, when every target is reachable.
    pub oracle: Option<u32>,
    /// Each agent's cell.
    pub positions: Vec<[u16; 2]>,
    /// Each agent's role: `"cooperative"` or `"adversary"`.
    pub roles: Vec<String>,
    /// Each target's true cell.
    pub targets: Vec<[u16; 2]>,
    /// The step at which each target was found by the team.
    pub found_at: Vec<Option<u32>>,
    /// The team board: each target reported found, truthfully or not.
    pub board: Vec<bool>,
    /// Targets on the board that no cooperative agent found: spoofed by an adversary.
    pub spoofed: Vec<bool>,
    /// Cooperative visits per cell this episode, row-major (the heatmap).
    pub visits: Vec<u32>,
    /// Each agent's most recent cells, oldest first, current cell last.
    pub trails: Vec<Vec<[u16; 2]>>,
    /// The cooperative policy's name.
    pub cooperative: String,
    /// The adversary policy's name.
    pub adversary: String,
    /// The policy head acting for the team now (the policy name for classical baselines).
    pub head: String,
    /// The seed of this episode.
    pub seed: u32,
    /// The communication radius in cells, or `null` for unlimited (everyone hears everyone).
    pub comm_radius: Option<u16>,
    /// Whether adversaries claim the cells they stand on as visited.
    pub falsify: bool,
    /// Pairs of agents that heard each other at this step (every pair without a radius).
    pub links: Vec<[usize; 2]>,
    /// Each agent's copy of the team's knowledge when the scenario keeps copies (a finite radius
    /// or falsifying adversaries), `null` for an adversary; `null` as a whole otherwise.
    pub copies: Option<Vec<Option<AgentCopy>>>,
    /// Steps of the recorded episode (the timeline's length; more than `step` after a seek back).
    pub recorded: usize,
    /// The agent a person plays, if any.
    pub human: Option<usize>,
    /// The step waits for the person's move.
    pub waiting: bool,
    /// An imported episode, played as recorded.
    pub imported: bool,
}

/// One cooperative agent's copy of the team's knowledge, and which of its entries are false.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct AgentCopy {
    /// Per cell, row-major: whether the copy says a teammate stood there.
    pub visited: Vec<bool>,
    /// Per target: whether the copy says it is found.
    pub board: Vec<bool>,
    /// Targets the copy says are found that no cooperative agent found.
    pub false_targets: Vec<usize>,
    /// Cells the copy says are visited that no cooperative agent stood on.
    pub false_cells: Vec<[u16; 2]>,
}

/// The JS name of a role.
pub fn role_name(role: Role) -> &'static str {
    match role {
        Role::Cooperative => "cooperative",
        Role::Adversary => "adversary",
    }
}

/// The role of a JS name.
pub fn role_from_name(name: &str) -> Option<Role> {
    match name {
        "cooperative" | "coop" => Some(Role::Cooperative),
        "adversary" | "adv" => Some(Role::Adversary),
        _ => None,
    }
}

/// What the page shows of a trained policy.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PolicyInfo {
    /// The name the page lists it under (the `pretrained/` folder, or `trained here`).
    pub name: String,
    /// The paper's case study it was trained as (`"IV"`), if any.
    pub case: Option<String>,
    /// The name of the map it was trained on.
    pub training_map: String,
    /// The intrinsic reward of each cooperative head, in order.
    pub heads: Vec<&'static str>,
    /// The selector's head probabilities at the end of training.
    pub head_probs: Vec<f64>,
    /// Agents in training, both sides.
    pub n_agents: usize,
    /// Start digits (1-based) of the cooperative agents in training.
    pub cooperative: Vec<usize>,
    /// Start digits of the adversaries in training (empty: no adversary weights).
    pub adversary: Vec<usize>,
    /// Environment steps trained.
    pub steps: u64,
    /// The training preset's name.
    pub preset: &'static str,
    /// What it observes: `reference` (the paper's), `local` or `memory`; a `Sim` adopts it.
    pub observation: String,
    /// Its measured result from the manifest, in one line, when the manifest has one.
    pub quality: Option<String>,
    /// The mean flow time that line quotes (lower is better), for choosing the best policy.
    pub quality_mean: Option<f64>,
    /// One network for every searcher and one for every adversary: it plays any team.
    pub shared: bool,
}

impl PolicyInfo {
    /// The boundary form of a manifest.
    pub fn of(name: &str, m: &adversar::train::PolicyManifest) -> Self {
        let digits = |agents: &[usize]| agents.iter().map(|i| i + 1).collect();
        Self {
            name: name.to_owned(),
            case: m.case.clone(),
            training_map: m.scenario.name.clone().unwrap_or_else(|| "unnamed".to_owned()),
            heads: m.heads.iter().map(|k| k.name()).collect(),
            head_probs: m.head_probs.clone(),
            n_agents: m.n_agents,
            cooperative: digits(&m.coop_agents),
            adversary: digits(&m.adversary_agents),
            steps: m.steps,
            preset: m.train.preset.name(),
            observation: m.observation.name().to_owned(),
            quality: quality(m).map(|(line, _)| line),
            quality_mean: quality(m).map(|(_, mean)| mean),
            shared: m.shared.is_some(),
        }
    }
}

impl PolicyInfo {
    /// The boundary form of a goal searcher's manifest: it plays the searchers of any team.
    pub fn of_goal(name: &str, m: &adversar::goal::GoalManifest) -> Self {
        Self {
            name: name.to_owned(),
            case: None,
            training_map: "any map (generated, every family)".to_owned(),
            heads: vec!["goal"],
            head_probs: vec![1.0],
            // One network for every searcher, as a shared policy's: start digit 1 stands for them all.
            n_agents: 1,
            cooperative: vec![1],
            adversary: Vec::new(),
            steps: m.steps,
            preset: "ppo",
            observation: "goals".to_owned(),
            quality: m.validation.map(|v| format!("validation set: mean {v:.0} steps")),
            // Not measured on the shared policy's grid, so never chosen over it as the default.
            quality_mean: None,
            shared: true,
        }
    }
}

/// The manifest's measured result as one line and the mean it quotes: for a shared policy, every
/// held-out set, team and opposition beside frontier and nearest-unvisited; for a map-general
/// policy, the held-out generated maps against the shadowing adversary beside nearest-unvisited;
/// for a case policy, its mean on the training map over the seeds.
fn quality(m: &adversar::train::PolicyManifest) -> Option<(String, f64)> {
    let results = m.evaluation.as_ref()?.get("results")?;
    if let Some(s) = results.get("shared_summary") {
        // A shared policy: every held-out set, team and opposition of `adversar shared evaluate`.
        let mean = s["mean"].as_f64()?;
        let line = format!(
            "any team, held-out sets: {}/{} finished, mean {:.0} steps (frontier {:.0}, nearest-unvisited {:.0})",
            s["finished"].as_u64()?,
            s["instantiations"].as_u64()?,
            mean,
            s["frontier"].as_f64()?,
            s["nearest"].as_f64()?
        );
        return Some((line, mean));
    }
    if let Some(summary) = results.get("summary").and_then(|s| s.as_array()) {
        let find = |who: &str| {
            summary.iter().find(|r| r["set"] == "generated" && r["adversary"] == "shadow" && r["who"] == who)
        };
        let (me, nearest) = (find("general")?, find("nearest")?);
        let mean = me["mean"].as_f64()?;
        let line = format!(
            "held-out maps: {}/{} finished, mean {:.0} steps (nearest-unvisited {:.0})",
            me["finished"].as_u64()?,
            me["instantiations"].as_u64()?,
            mean,
            nearest["mean"].as_f64()?
        );
        return Some((line, mean));
    }
    let rows = results.as_array()?;
    let own = rows.iter().find(|r| r["map_role"] == "training")?;
    let mean = own["flow_time"]["mean"].as_f64()?;
    let line = format!(
        "training map: {}/{} finished, mean {:.0} steps",
        own["successes"].as_u64()?,
        own["instantiations"].as_u64()?,
        mean
    );
    Some((line, mean))
}

/// One finished training episode, for the page's curves.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TrainEpisode {
    /// Environment steps trained when it ended (the curves' x axis).
    pub global_step: u64,
    /// Undiscounted cooperative return.
    pub coop_return: f32,
    /// Steps until every target was found, if it was.
    pub flow_time: Option<u32>,
    /// Steps in the episode.
    pub length: u32,
    /// The name of the head that acted.
    pub head: &'static str,
}

/// What a `Trainer.stepFor` call did; steps per second are the page's to measure.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TrainProgress {
    /// Environment steps so far, summed over environments.
    pub global_step: u64,
    /// Environment steps the run aims for.
    pub total_steps: u64,
    /// True once `total_steps` were taken.
    pub done: bool,
    /// Episodes that ended during the call.
    pub episodes: Vec<TrainEpisode>,
    /// The head acting now.
    pub head: &'static str,
    /// The selector's head probabilities now.
    pub head_probs: Vec<f64>,
    /// Mean critic loss of the last update cycle in the call, if one ran.
    pub qf_loss: Option<f64>,
    /// Mean policy loss of that cycle.
    pub policy_loss: Option<f64>,
}

/// What an `Evaluation` measured: the settings it played and a row per team.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct EvaluationResult {
    /// The scenario's name.
    pub scenario: String,
    /// Instantiations per team.
    pub envs: usize,
    /// Steps after which an instantiation counts as unfinished.
    pub cap: u32,
    /// The master seed of the instantiations.
    pub seed: u64,
    /// What was changed to let a trained policy play, in words.
    pub notes: Vec<String>,
    /// One row per team, in the order added.
    pub rows: Vec<EvaluationRow>,
}

/// One team's evaluation.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct EvaluationRow {
    /// The team policy's name.
    pub cooperative: String,
    /// The adversary policy's name.
    pub adversary: String,
    /// Each instantiation's flow time, `null` when it did not finish within the cap.
    pub flow_times: Vec<Option<u32>>,
    /// Instantiations finished.
    pub successes: usize,
    /// Mean flow time over every instantiation, an unfinished one counted as the cap.
    pub mean_all: f64,
    /// Mean flow time over the finished ones, `null` when none finished.
    pub mean_successes: Option<f64>,
    /// Median over every instantiation, an unfinished one counted as the cap.
    pub median: f64,
    /// Sample standard deviation over every instantiation, the same way.
    pub std: f64,
    /// The smallest and the largest, the same way.
    pub min: f64,
    /// The largest.
    pub max: f64,
    /// Each instantiation's oracle bound (targets known).
    pub oracle: Vec<Option<u32>>,
    /// The mean oracle bound.
    pub mean_oracle: Option<f64>,
}

impl EvaluationResult {
    /// The boundary form of a core comparison.
    pub fn of(c: &adversar::experiment::Comparison, cfg: &adversar::eval::EvalConfig) -> Self {
        let rows = c
            .reports
            .iter()
            .map(|r| {
                let spread = r.spread_all();
                EvaluationRow {
                    cooperative: r.cooperative.clone(),
                    adversary: r.adversary.clone(),
                    flow_times: r.flow_times.clone(),
                    successes: r.successes,
                    mean_all: r.mean_all,
                    mean_successes: r.mean_successes,
                    median: r.median_all(),
                    std: spread.map_or(0.0, |s| s.std),
                    min: spread.map_or(0.0, |s| s.min),
                    max: spread.map_or(0.0, |s| s.max),
                    oracle: r.oracle.clone(),
                    mean_oracle: r.mean_oracle,
                }
            })
            .collect();
        Self {
            scenario: c.scenario.name.clone(),
            envs: cfg.envs,
            cap: cfg.cap,
            seed: cfg.seed,
            notes: c.notes.clone(),
            rows,
        }
    }
}

/// What one agent sees and would do now (`Sim.inspect`).
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Inspection {
    /// The agent (0-based).
    pub agent: usize,
    /// The policy that plays it.
    pub policy: String,
    /// The probabilities it acts with (up, down, left, right, and stay where the scenario has it)
    /// for a learned policy; `null` for a planner, which draws from none.
    pub probs: Option<Vec<f32>>,
    /// The head selector's probabilities of a learned team (empty otherwise).
    pub head_probs: Vec<f64>,
    /// The action it took at the last step.
    pub last_action: Option<u8>,
    /// The recorded action of the next step, where the episode plays a recording.
    pub next_action: Option<u8>,
    /// The cells its observation window covers, `[top, left, bottom, right]` within the grid;
    /// `null` for the paper's observation, which has no window.
    pub window: Option<[i32; 4]>,
    /// The observation the scenario gives it.
    pub observation: String,
    /// A goal searcher's last choice: its candidates (`kind`, `cell`, `prob`) and the chosen one's
    /// index; `null` for every other policy.
    pub goal: Option<adversar::baseline::GoalChoice>,
}
