//! Trained policies as files: the policy weights of both teams as safetensors and a JSON manifest
//! saying how they were trained and what they expect, and [`LearnedPolicy`], which plays them in
//! the evaluation and on the page.

use std::collections::HashMap;

use candle_core::Device;
use serde::{Deserialize, Serialize};

use super::config::TrainConfig;
use super::trainer::Trainer;
use crate::baseline::Policy;
use crate::env::{Action, Env, STAY, target_cell};
use crate::intrinsic::IntrinsicKind;
use crate::rng::Rng;
use crate::sac::{Team, TeamShape};
use crate::scenario::{ObsMode, Role, Scenario, ScenarioFile};
use crate::{Error, Result};

/// The manifest's format tag and version.
pub const POLICY_FORMAT: &str = "adversar-policy/1";

/// What a policy file holds and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyManifest {
    /// Always [`POLICY_FORMAT`].
    pub format: String,
    /// The version of adversar that trained it.
    pub code_version: String,
    /// The training scenario, map inline.
    pub scenario: ScenarioFile,
    /// The paper's case study, if trained as one.
    pub case: Option<String>,
    /// The training settings.
    pub train: TrainConfig,
    /// Master seed.
    pub seed: u64,
    /// Environment steps trained.
    pub steps: u64,
    /// Observation mode the policy reads.
    pub observation: ObsMode,
    /// Agents in the training environment, both teams.
    pub n_agents: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// State length (for the record: policies do not read the state).
    pub state_dim: usize,
    /// Actions.
    pub n_actions: usize,
    /// The cooperative heads, in order.
    pub heads: Vec<IntrinsicKind>,
    /// Global indices of the cooperative agents in training.
    pub coop_agents: Vec<usize>,
    /// Global indices of the adversaries in training (empty: no adversary weights).
    pub adversary_agents: Vec<usize>,
    /// The head selector's probabilities at the end of training.
    pub head_probs: Vec<f64>,
    /// Whether the policy acts with moves into walls masked (renormalised over the open moves):
    /// set for the memory observation's policies; the older policies play as they were trained.
    #[serde(default)]
    pub mask_walls: bool,
    /// Whether moves into a cell another agent stands on are masked too: without it a searcher
    /// can wait at a dead end's mouth for ever while an adversary that cannot get out holds the
    /// target inside. Set for the memory observation's policies.
    #[serde(default)]
    pub mask_agents: bool,
    /// Set for a shared policy (one network for every searcher, one for every adversary): what it
    /// was trained over. `n_agents`, `coop_agents` and `adversary_agents` then describe one
    /// network's single agent, and the policy plays any team of at least one agent of its side.
    #[serde(default)]
    pub shared: Option<SharedSpec>,
    /// Evaluation figures added after training (free-form JSON).
    #[serde(default)]
    pub evaluation: Option<serde_json::Value>,
}

/// What a shared policy was trained over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SharedSpec {
    /// The distribution of maps, teams, targets, radii and falsification of its episodes.
    pub distribution: super::Distribution,
    /// Episodes trained.
    pub episodes: u64,
    /// The teacher that kickstarted it, if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kickstart: Option<super::Kickstart>,
    /// The teacher that kickstarted its adversary, if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adversary_kickstart: Option<super::Kickstart>,
    /// Whether the adversary's episode ended for good at the flow time (else as a time limit).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub adversary_terminal: bool,
    /// What each searcher step cost its reward (its episode then ended for good at the flow time).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub searcher_step_cost: f32,
    /// Whether its adversary read its pursuit of the nearest searcher in the channels observation's
    /// territory slots (every policy trained since; before, an adversary read a territory there, and
    /// such an adversary is refused since the slots no longer hold what it learned from).
    #[serde(default)]
    pub adversary_pursues: bool,
}

impl Trainer {
    /// The trained policies as safetensors bytes and their manifest.
    pub fn export(&self, code_version: &str) -> Result<(Vec<u8>, PolicyManifest)> {
        let mut tensors = self.coop.policy_tensors("coop");
        if let Some(adv) = &self.adv {
            tensors.extend(adv.policy_tensors("adversary"));
        }
        let bytes = safetensors::serialize(tensors, None).map_err(|e| Error::Weights(e.to_string()))?;
        let env = self.venv.env(0);
        let manifest = PolicyManifest {
            format: POLICY_FORMAT.to_owned(),
            code_version: code_version.to_owned(),
            scenario: self.scenario.to_file(),
            case: None,
            train: self.cfg.clone(),
            seed: self.scenario.seed,
            steps: self.global_step,
            observation: self.scenario.env.observation,
            n_agents: self.scenario.n_agents(),
            obs_dim: env.obs_dim(),
            state_dim: env.state_dim(),
            n_actions: self.scenario.env.n_actions(),
            heads: self.cfg.heads.clone(),
            coop_agents: self.scenario.cooperative(),
            adversary_agents: self.scenario.adversaries(),
            head_probs: self.selector.probs(),
            mask_walls: self.scenario.env.observation == ObsMode::Memory,
            mask_agents: self.scenario.env.observation == ObsMode::Memory,
            shared: None,
            evaluation: None,
        };
        Ok((bytes, manifest))
    }
}

impl PolicyManifest {
    /// Whether `role`'s team of this policy can play `scenario`, judged from the manifest alone
    /// (the weights' shapes are checked when they are loaded): format, that it has weights for that
    /// side, observation mode and size, agent count and actions. The error says what differs.
    pub fn check_fits(&self, scenario: &Scenario, role: Role, name: &str) -> Result<()> {
        if self.format != POLICY_FORMAT {
            return Err(Error::Weights(format!("manifest format `{}`, expected `{POLICY_FORMAT}`", self.format)));
        }
        // A side the policy has no weights for is the first thing to say, whatever else differs.
        let (agents, prefix) = match role {
            Role::Cooperative => (&self.coop_agents, "coop"),
            Role::Adversary => (&self.adversary_agents, "adversary"),
        };
        if agents.is_empty() {
            return Err(Error::Weights(format!("policy `{name}` has no {prefix} weights (trained without them)")));
        }
        let mismatch = |what: &str, file: String, here: String| {
            Err(Error::Weights(format!(
                "policy `{name}` was trained with {what} {file}, but scenario `{}` has {here}",
                scenario.name
            )))
        };
        if let Some(shared) = &self.shared {
            // One network per side reads the channels observation: only the mode and the actions
            // can differ, never the team.
            if role == Role::Adversary && !shared.adversary_pursues {
                return Err(Error::Weights(format!(
                    "policy `{name}`'s adversary was trained when the channels observation gave adversaries a \
                     territory where it now gives the way to the nearest searcher; train it again (its \
                     searcher still plays)"
                )));
            }
            if scenario.env.observation != ObsMode::Channels {
                return mismatch("observation mode", "Channels".into(), format!("{:?}", scenario.env.observation));
            }
            if role == Role::Cooperative && scenario.env.plan_around != shared.distribution.plan_around {
                return mismatch(
                    "its territory planned round the agents beside it",
                    format!("(plan_around) {}", shared.distribution.plan_around),
                    format!("plan_around {}", scenario.env.plan_around),
                );
            }
            if role == Role::Adversary && scenario.env.trap_aim != shared.distribution.trap_aim {
                return mismatch(
                    "its pursuit leading where the trapping adversary aims",
                    format!("(trap_aim) {}", shared.distribution.trap_aim),
                    format!("trap_aim {}", scenario.env.trap_aim),
                );
            }
            if self.n_actions != scenario.env.n_actions() {
                return mismatch("action count", self.n_actions.to_string(), scenario.env.n_actions().to_string());
            }
            return Ok(());
        }
        if self.observation != scenario.env.observation {
            return mismatch(
                "observation mode",
                format!("{:?}", self.observation),
                format!("{:?}", scenario.env.observation),
            );
        }
        if self.n_agents != scenario.n_agents() {
            return mismatch("agent count", self.n_agents.to_string(), scenario.n_agents().to_string());
        }
        let here = crate::env::obs_dim(scenario.env.observation, scenario.n_agents(), scenario.map.targets().len());
        if self.obs_dim != here {
            // The reference and local observations hold one board value per target.
            let trained = self.scenario.map_inline.as_deref().and_then(|t| crate::map::Map::parse(t).ok());
            let targets = trained.map_or_else(String::new, |m| format!(" ({} targets)", m.targets().len()));
            return mismatch(
                "observation size",
                format!("{}{targets}", self.obs_dim),
                format!("{here} ({} targets)", scenario.map.targets().len()),
            );
        }
        if self.n_actions != scenario.env.n_actions() {
            return mismatch("action count", self.n_actions.to_string(), scenario.env.n_actions().to_string());
        }
        Ok(())
    }

    /// Whether `weights` hold every network this manifest describes (each side it has agents for)
    /// with the shapes it says, so a corrupt or mismatched `policy.safetensors` is refused when it
    /// is loaded rather than when it first plays. The error names the policy and what is wrong.
    pub fn check_weights(&self, weights: &[u8], name: &str) -> Result<()> {
        for (role, agents) in [(Role::Cooperative, &self.coop_agents), (Role::Adversary, &self.adversary_agents)] {
            if !agents.is_empty() {
                LearnedPolicy::from_weights(self, weights, role, name)?;
            }
        }
        Ok(())
    }

    /// `case`'s inference scenario on the map the policy trained on (the first, for map-general
    /// policies), with the policy's observation mode: where a short check of a shipped policy runs.
    ///
    /// A shared policy draws a new map every episode, so its check runs on one fixed generated map
    /// instead ([`shared_check_map`]), with the settings its networks learned to read.
    pub fn own_inference(&self, case: super::Case) -> Result<Scenario> {
        let map = if self.shared.is_some() {
            shared_check_map()?
        } else {
            crate::map::Map::parse(self.scenario.map_inline.as_deref().unwrap_or_default()).map_err(Error::Map)?
        };
        let mut base =
            Scenario::paper(self.scenario.name.as_deref().unwrap_or("own"), map, 0, crate::RewardStructure::Baseline)?;
        base.env.observation = self.observation;
        if let Some(shared) = &self.shared {
            // What its two networks learned to read: a searcher's territory and an adversary's pursuit.
            base.env.plan_around = shared.distribution.plan_around;
            base.env.trap_aim = shared.distribution.trap_aim;
        }
        case.inference(&base)
    }
}

/// The map a shared policy's short check plays: the paper's 20x20 room with wall bars and three
/// start digits, map 0 of stream [`SHARED_CHECK_SEED`], which no training draws from.
pub fn shared_check_map() -> Result<crate::map::Map> {
    crate::map::generate(&crate::map::GenerateConfig::paper(), &mut crate::rng::stream(SHARED_CHECK_SEED, 0))
}

/// The stream of [`shared_check_map`].
pub const SHARED_CHECK_SEED: u64 = 0xC4EC_5EED;

/// A trained team playing as a [`Policy`]: the selector is frozen at its most probable head.
#[derive(Debug)]
pub struct LearnedPolicy {
    name: String,
    team: Team,
    head: usize,
    greedy: bool,
    mask_walls: bool,
    mask_agents: bool,
    /// One network plays every agent it is asked for (a shared policy).
    shared: bool,
    rows: Vec<f32>,
}

impl LearnedPolicy {
    /// Loads `role`'s team from a manifest and weights, checked against the scenario it will play.
    pub fn load(
        manifest: &PolicyManifest,
        weights: &[u8],
        role: Role,
        scenario: &Scenario,
        name: &str,
    ) -> Result<Self> {
        manifest.check_fits(scenario, role, name)?;
        Self::from_weights(manifest, weights, role, name)
    }

    /// `role`'s team from a manifest and weights, without a scenario: the weights must hold every
    /// network of that side with the shapes the manifest says.
    fn from_weights(manifest: &PolicyManifest, weights: &[u8], role: Role, name: &str) -> Result<Self> {
        let shared = manifest.shared.is_some();
        let (agents, n_heads, prefix) = match role {
            Role::Cooperative => (manifest.coop_agents.clone(), manifest.heads.len().max(1), "coop"),
            Role::Adversary => (manifest.adversary_agents.clone(), 1, "adversary"),
        };
        let shape = TeamShape {
            n_agents: manifest.n_agents,
            obs_dim: manifest.obs_dim,
            state_dim: manifest.state_dim,
            n_actions: manifest.n_actions,
            team_agents: agents,
            n_heads,
            intrinsic: false,
        };
        let mut cfg = manifest.train.sac.clone();
        cfg.buffer_size = 1;
        let mut rng = crate::rng::stream(0, 0);
        let mut team = Team::new(&cfg, &shape, &mut rng)?;
        let tensors: HashMap<String, candle_core::Tensor> =
            candle_core::safetensors::load_buffer(weights, &Device::Cpu)
                .map_err(|e| Error::Weights(format!("policy `{name}`: not a readable safetensors file ({e})")))?;
        team.load_policy_tensors(prefix, &tensors).map_err(|e| Error::Weights(format!("policy `{name}`: {e}")))?;
        let head = match role {
            Role::Cooperative => manifest
                .head_probs
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map_or(0, |(h, _)| h)
                .min(n_heads - 1),
            Role::Adversary => 0,
        };
        Ok(Self {
            name: name.to_owned(),
            team,
            head,
            greedy: false,
            mask_walls: manifest.mask_walls,
            mask_agents: manifest.mask_agents,
            shared,
            rows: Vec::new(),
        })
    }

    /// Takes the most probable action instead of sampling (the reference samples, SPEC 3.5).
    pub fn greedy(mut self, greedy: bool) -> Self {
        self.greedy = greedy;
        self
    }

    /// Plays head `head` instead of the selector's most probable one.
    pub fn with_head(mut self, head: usize) -> Self {
        self.head = head.min(self.team.shape.n_heads - 1);
        self
    }

    /// The head that acts.
    pub fn head(&self) -> usize {
        self.head
    }
}

impl Policy for LearnedPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, _env: &Env) {}

    fn action_probs(&self, env: &Env, agent: usize) -> Option<Vec<f32>> {
        let d = env.obs_dim();
        let obs = env.observations();
        // The team's rows as `act` builds them, so the probabilities are the ones it draws from.
        let played: Vec<usize> = if self.shared { vec![agent] } else { self.team.shape.team_agents.clone() };
        let k = played.iter().position(|&t| t == agent)?;
        let rows: Vec<f32> = played.iter().flat_map(|&i| obs[i * d..(i + 1) * d].iter().copied()).collect();
        let probs =
            if self.shared { self.team.probs_shared(&rows, self.head) } else { self.team.probs(&rows, self.head) };
        let n = self.team.shape.n_actions;
        let mut p = probs.ok()?.get(k * n..(k + 1) * n)?.to_vec();
        if self.mask_walls {
            mask_blocked_moves(env, agent, self.mask_agents, &mut p);
        }
        Some(p)
    }

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let d = env.obs_dim();
        let obs = env.observations();
        // A shared network plays exactly the agents asked for; a per-agent team its own agents.
        let played: Vec<usize> = if self.shared { agents.to_vec() } else { self.team.shape.team_agents.clone() };
        self.rows.clear();
        for &i in &played {
            self.rows.extend_from_slice(&obs[i * d..(i + 1) * d]);
        }
        let (walls, agents_too) = (self.mask_walls, self.mask_agents);
        let adjust = |k: usize, p: &mut [f32]| {
            if walls {
                mask_blocked_moves(env, played[k], agents_too, p);
            }
        };
        let acted = if played.is_empty() {
            Ok(Vec::new())
        } else if self.shared {
            self.team.act_shared(&self.rows, self.head, self.greedy, rng, adjust)
        } else {
            self.team.act_adjusted(&self.rows, self.head, self.greedy, rng, adjust)
        };
        match acted {
            Ok(actions) => {
                for &i in agents {
                    // An agent this team was not trained for gets an invalid action, which the
                    // evaluation reports as an error instead of playing something made up.
                    let k = played.iter().position(|&t| t == i);
                    out[i] = k.map_or(Action::MAX, |k| actions[k] as Action);
                }
            }
            // Shapes were checked at load; should the forward pass still fail, the invalid action
            // makes the evaluation stop with an error.
            Err(_) => agents.iter().for_each(|&i| out[i] = Action::MAX),
        }
    }
}

/// Zeroes the probabilities of agent `i`'s moves that a wall or the edge blocks (and, with
/// `agents_too`, another agent's cell) and renormalises (left as they are when every move is
/// blocked; staying is never blocked).
fn mask_blocked_moves(env: &Env, i: usize, agents_too: bool, p: &mut [f32]) {
    let here = env.positions()[i];
    for (a, v) in p.iter_mut().enumerate() {
        let to = target_cell(env.map(), here, a as Action);
        let held = agents_too && env.positions().iter().enumerate().any(|(j, &q)| j != i && q == to);
        if a != usize::from(STAY) && (to == here || held) {
            *v = 0.0;
        }
    }
    let sum: f32 = p.iter().sum();
    if sum > 0.0 {
        p.iter_mut().for_each(|v| *v /= sum);
    }
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}
