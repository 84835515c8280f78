//! PPO for the goal searcher (MAPPO's recipe, one network shared by every searcher): rollouts over
//! the shared searcher's training distribution, semi-MDP returns discounted over the steps each
//! goal lasts, GAE, a clipped ratio, a few epochs per batch, and a critic that reads the team's
//! privileged state (where the targets are) during training only.
//!
//! Every searcher's choices form its own chain of decisions; decision `j` started at step `t_j`
//! earns `R_j = Σ_{t_j ≤ k < t_{j+1}} γ^(k - t_j) r_k` and hands on `γ^(t_{j+1} - t_j)`. The team's
//! reward `r_k` is `step_reward` every step until every target is found, so the return is minus the
//! discounted flow time: the objective itself.

use std::sync::Arc;

use candle_core::{DType, Device, Tensor};
use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::candidates::{BASE_FEATURES, FEATURES, LURE_FEATURES, LURE_STEP, MAX_CANDIDATES};
use super::net::{GoalNet, STATE};
use super::policy::{Decision, GoalPolicy};
use crate::baseline::{Policy, Shadow};
use crate::env::{Action, Env};
use crate::map::bfs;
use crate::rng::{self, Rng};
use crate::sac::adam::{Adam, clip_grad_norm, grads_of};
use crate::scenario::Role;
use crate::train::Distribution;
use crate::{Error, Result};

/// PPO's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PpoConfig {
    /// Environment steps to train.
    pub steps: u64,
    /// Decisions per batch (whole episodes are played until the batch has at least this many).
    pub batch: usize,
    /// Passes over each batch.
    pub epochs: usize,
    /// Decisions per minibatch.
    pub minibatch: usize,
    /// The ratio's clip.
    pub clip: f64,
    /// Discount per environment step.
    pub gamma: f64,
    /// GAE's lambda, per decision.
    pub lambda: f64,
    /// Adam's learning rate.
    pub lr: f64,
    /// The entropy bonus.
    pub entropy: f64,
    /// The value loss's weight.
    pub value_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// The team's reward per step until every target is found.
    pub step_reward: f64,
    /// The actor also reads whether a candidate's first step is lure's.
    #[serde(default)]
    pub planner_feature: bool,
    /// The actor is also offered lure's step as a candidate (and reads the planner's feature).
    #[serde(default)]
    pub planner_candidate: bool,
    /// The imitation term's weight at step 0: minus the log-probability the actor gives the
    /// candidates whose first step is lure's, added to the loss and fading linearly to nothing at
    /// `imitate_until` steps. The team acts with the actor throughout (DAgger's states), so what it
    /// learns past lure it learns from the flow time.
    #[serde(default)]
    pub imitate: f64,
    /// The step at which the imitation term reaches zero (0: no imitation).
    #[serde(default)]
    pub imitate_until: u64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            steps: 1_000_000,
            batch: 2048,
            epochs: 4,
            minibatch: 256,
            clip: 0.2,
            gamma: 0.995,
            lambda: 0.95,
            lr: 3e-4,
            entropy: 0.01,
            value_coef: 0.5,
            max_grad_norm: 0.5,
            step_reward: -0.01,
            planner_feature: false,
            planner_candidate: false,
            imitate: 1.0,
            imitate_until: 0,
        }
    }
}

impl PpoConfig {
    /// Refuses settings PPO cannot run with, naming the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: &str| Err(Error::Config { field, reason: reason.into() });
        if self.batch == 0 || self.minibatch == 0 || self.epochs == 0 {
            return bad("batch", "batch, minibatch and epochs are at least 1");
        }
        if !(0.0..=1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.lambda) {
            return bad("gamma", "gamma and lambda lie in [0, 1]");
        }
        if !(self.lr > 0.0 && self.clip > 0.0 && self.max_grad_norm > 0.0) {
            return bad("lr", "the learning rate, the clip and the gradient clip are positive");
        }
        if !(self.imitate.is_finite() && self.imitate >= 0.0) {
            return bad("imitate", "the imitation weight is a number at least 0");
        }
        Ok(())
    }
}

/// What one update measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Update {
    /// Environment steps so far.
    pub global_step: u64,
    /// Episodes in the batch, and how many found every target.
    pub episodes: (usize, usize),
    /// Mean episode length of the batch (a truncated one at its length).
    pub episode_length: f64,
    /// Decisions in the batch.
    pub decisions: usize,
    /// Mean steps a goal lasted.
    pub goal_steps: f64,
    /// The clipped surrogate's loss, the value loss and the policy's entropy (last epoch's means).
    pub policy_loss: f64,
    /// See `policy_loss`.
    pub value_loss: f64,
    /// See `policy_loss`.
    pub entropy: f64,
    /// The mean approximate KL divergence from the batch's policy and the share of clipped ratios.
    pub approx_kl: f64,
    /// See `approx_kl`.
    pub clip_fraction: f64,
    /// Minus the mean log-probability of lure's candidates (last epoch's mean), and the weight it
    /// had in the loss.
    #[serde(default)]
    pub imitation_loss: f64,
    /// See `imitation_loss`.
    #[serde(default)]
    pub imitation_weight: f64,
    /// The global gradient norm before clipping (mean over minibatches).
    pub grad_norm: f64,
    /// The critic's mean value over the batch and the mean Monte Carlo return of the same states.
    pub value_mean: f64,
    /// See `value_mean`.
    pub return_mean: f64,
}

/// Whole episodes' decisions, the states that truncated chains bootstrap from, the episodes
/// played, how many found every target, and their mean length.
#[derive(Debug)]
struct Batch {
    samples: Vec<Sample>,
    bootstrap: Vec<[f32; STATE]>,
    episodes: usize,
    finished: usize,
    length: f64,
}

/// One decision in a batch, with what followed it.
#[derive(Debug, Clone)]
struct Sample {
    decision: Decision,
    state: [f32; STATE],
    /// Discounted reward until the agent's next decision (or the episode's end).
    reward: f64,
    /// Steps until then.
    steps: u32,
    /// How the chain goes on: the next decision's index, or the end.
    next: Next,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Next {
    Decision(usize),
    /// Every target found: nothing follows.
    Done,
    /// Cut off by the episode's length: the state there is bootstrapped.
    Truncated(usize),
}

/// The goal searcher's trainer.
#[derive(Debug)]
pub struct GoalTrainer {
    pub(super) cfg: PpoConfig,
    pub(super) dist: Distribution,
    pub(super) net: Arc<GoalNet>,
    pub(super) adam: Adam,
    /// Scenario and environment draws.
    pub(super) rng: Rng,
    /// The policy's and the adversaries' streams, and minibatch shuffles.
    pub(super) act_rng: Rng,
    pub(super) global_step: u64,
    pub(super) updates: u64,
    pub(super) seed: u64,
}

impl GoalTrainer {
    /// A fresh trainer of seed `seed`.
    pub fn new(cfg: PpoConfig, dist: Distribution, seed: u64) -> Result<Self> {
        cfg.validate()?;
        dist.validate()?;
        let inputs = match (cfg.planner_candidate, cfg.planner_feature) {
            (true, _) => FEATURES,
            (false, true) => LURE_FEATURES,
            (false, false) => BASE_FEATURES,
        };
        let net = Arc::new(GoalNet::new(inputs, &mut rng::stream(seed, 0))?);
        let adam = Adam::new(&net.vars(), cfg.lr, 1e-5, 0.0)?;
        Ok(Self {
            cfg,
            dist,
            net,
            adam,
            rng: rng::stream(seed, 1),
            act_rng: rng::stream(seed, 2),
            global_step: 0,
            updates: 0,
            seed,
        })
    }

    /// The networks being trained.
    pub fn net(&self) -> &Arc<GoalNet> {
        &self.net
    }

    /// Steps so far.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }

    /// The master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The settings.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// The distribution it trains over.
    pub fn distribution(&self) -> &Distribution {
        &self.dist
    }

    /// Whether the budget is spent.
    pub fn is_done(&self) -> bool {
        self.global_step >= self.cfg.steps
    }

    /// One batch of rollouts and its update.
    pub fn step(&mut self) -> Result<Update> {
        let Batch { samples, bootstrap, episodes, finished, length } = self.collect()?;
        let (advantages, returns, values) = self.advantages(&samples, &bootstrap)?;
        let mut update = self.update(&samples, &advantages, &returns)?;
        self.updates += 1;
        update.episodes = (episodes, finished);
        update.episode_length = length;
        update.decisions = samples.len();
        update.goal_steps = samples.iter().map(|s| f64::from(s.steps)).sum::<f64>() / samples.len().max(1) as f64;
        update.value_mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len().max(1) as f64;
        update.return_mean = returns.iter().map(|&r| f64::from(r)).sum::<f64>() / returns.len().max(1) as f64;
        update.global_step = self.global_step;
        Ok(update)
    }

    /// Whole episodes until the batch holds `cfg.batch` decisions.
    fn collect(&mut self) -> Result<Batch> {
        let mut samples: Vec<Sample> = Vec::new();
        let mut bootstrap = Vec::new();
        let (mut episodes, mut finished, mut length) = (0, 0, 0u64);
        let mut policy = GoalPolicy::new(self.net.clone(), false).recording();
        while samples.len() < self.cfg.batch {
            let mut scenario = self.dist.draw(&mut self.rng)?;
            // The mission ends when every target is found, as in evaluation: that is the objective.
            scenario.env.stop_when_found = true;
            let mut env = Env::new(&scenario, self.rng.random());
            let (coop, adv) = (scenario.cooperative(), scenario.adversaries());
            policy.reset(&env);
            let mut adversary = Shadow;
            let mut actions: Vec<Action> = vec![0; env.roles().len()];
            // Per agent, the open decision's sample and the discount its next reward gets.
            let mut open: Vec<Option<(usize, f64)>> = vec![None; env.roles().len()];
            let end = loop {
                policy.act(&env, &coop, &mut self.act_rng, &mut actions);
                adversary.act(&env, &adv, &mut self.act_rng, &mut actions);
                for decision in policy.take_decisions() {
                    let i = decision.agent;
                    let state = state(&env, i);
                    if let Some((k, _)) = open[i] {
                        samples[k].next = Next::Decision(samples.len());
                    }
                    open[i] = Some((samples.len(), 1.0));
                    samples.push(Sample { decision, state, reward: 0.0, steps: 0, next: Next::Done });
                }
                let step = env.step(&actions)?;
                let (terminated, truncated) = (step.terminated, step.truncated);
                for (k, discount) in open.iter_mut().flatten() {
                    samples[*k].reward += *discount * self.cfg.step_reward;
                    samples[*k].steps += 1;
                    *discount *= self.cfg.gamma;
                }
                if terminated || truncated {
                    break terminated;
                }
            };
            episodes += 1;
            finished += usize::from(end);
            length += u64::from(env.info().t);
            self.global_step += u64::from(env.info().t);
            if !end {
                for (i, o) in open.iter().enumerate() {
                    if let Some((k, _)) = o {
                        samples[*k].next = Next::Truncated(bootstrap.len());
                        bootstrap.push(state(&env, i));
                    }
                }
            }
        }
        Ok(Batch { samples, bootstrap, episodes, finished, length: length as f64 / episodes.max(1) as f64 })
    }

    /// GAE over every chain: the advantages, the returns the critic is fitted to, and its values.
    fn advantages(&self, samples: &[Sample], bootstrap: &[[f32; STATE]]) -> Result<(Vec<f32>, Vec<f32>, Vec<f32>)> {
        let values = self.values(samples.iter().map(|s| &s.state))?;
        let tails = self.values(bootstrap.iter())?;
        let n = samples.len();
        let mut adv = vec![0.0f64; n];
        // Later decisions come later in the batch, so one backward pass sees each successor first.
        for k in (0..n).rev() {
            let s = &samples[k];
            let carry = self.cfg.gamma.powi(s.steps as i32);
            let (next_value, next_adv) = match s.next {
                Next::Decision(j) => (f64::from(values[j]), adv[j]),
                Next::Done => (0.0, 0.0),
                Next::Truncated(b) => (f64::from(tails[b]), 0.0),
            };
            let delta = s.reward + carry * next_value - f64::from(values[k]);
            adv[k] = delta + carry * self.cfg.lambda * next_adv;
        }
        let returns = adv.iter().zip(&values).map(|(a, &v)| (*a + f64::from(v)) as f32).collect();
        Ok((adv.into_iter().map(|a| a as f32).collect(), returns, values))
    }

    fn values<'a>(&self, states: impl Iterator<Item = &'a [f32; STATE]>) -> Result<Vec<f32>> {
        let flat: Vec<f32> = states.flatten().copied().collect();
        if flat.is_empty() {
            return Ok(Vec::new());
        }
        let s = Tensor::from_vec(flat.clone(), (flat.len() / STATE, STATE), &Device::Cpu)?;
        Ok(self.net.values(&s)?.to_vec1()?)
    }

    /// `cfg.epochs` passes of shuffled minibatches.
    fn update(&mut self, samples: &[Sample], advantages: &[f32], returns: &[f32]) -> Result<Update> {
        let n = samples.len();
        let mean = advantages.iter().map(|&a| f64::from(a)).sum::<f64>() / n as f64;
        let std = (advantages.iter().map(|&a| (f64::from(a) - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let normal: Vec<f32> = advantages.iter().map(|&a| ((f64::from(a) - mean) / (std + 1e-8)) as f32).collect();
        let mut order: Vec<usize> = (0..n).collect();
        let mut out = Update::default();
        let vars = self.net.vars();
        let weight = self.imitation_weight();
        out.imitation_weight = weight;
        for _ in 0..self.cfg.epochs {
            for i in (1..n).rev() {
                order.swap(i, self.act_rng.random_range(0..=i));
            }
            let mut sums = [0.0f64; 7];
            let mut batches = 0;
            for chunk in order.chunks(self.cfg.minibatch) {
                let batch = Minibatch::new(samples, &normal, returns, chunk, self.net.inputs())?;
                let log_probs = self.net.log_probs(&batch.x, &batch.mask)?;
                let new = log_probs.gather(&batch.choice, 1)?.squeeze(1)?;
                let ratio = (&new - &batch.old)?.exp()?;
                let unclipped = (&ratio * &batch.adv)?;
                let clipped = (ratio.clamp(1.0 - self.cfg.clip, 1.0 + self.cfg.clip)? * &batch.adv)?;
                let policy_loss = unclipped.minimum(&clipped)?.mean_all()?.neg()?;
                let entropy = (log_probs.exp()? * &log_probs)?.broadcast_mul(&batch.mask)?.sum(1)?.mean_all()?.neg()?;
                let value_loss = (self.net.values(&batch.state)? - &batch.ret)?.sqr()?.mean_all()?;
                let imitation = imitation_loss(&log_probs, &batch.teacher)?;
                let loss = ((&policy_loss - (&entropy * self.cfg.entropy)?)? + (&value_loss * self.cfg.value_coef)?)?;
                let loss = if weight > 0.0 { (loss + (&imitation * weight)?)? } else { loss };
                let mut grads = grads_of(&loss.backward()?, &vars)?;
                let norm = clip_grad_norm(&mut grads, self.cfg.max_grad_norm)?;
                for g in &grads {
                    if g.flatten_all()?.to_vec1::<f32>()?.iter().any(|x| !x.is_finite()) {
                        return Err(Error::NonFinite {
                            what: "the goal searcher's gradient".into(),
                            update: self.updates,
                            step: self.global_step,
                        });
                    }
                }
                self.adam.step(&vars, &grads)?;
                let log_ratio = (&new - &batch.old)?;
                let kl = ((log_ratio.exp()? - 1.0)? - &log_ratio)?.mean_all()?.to_scalar::<f32>()?;
                let ratio: Vec<f32> = log_ratio.exp()?.to_vec1()?;
                let clip = ratio.iter().filter(|r| (**r as f64 - 1.0).abs() > self.cfg.clip).count() as f64
                    / ratio.len() as f64;
                let scalar = |t: &Tensor| -> Result<f64> { Ok(f64::from(t.to_scalar::<f32>()?)) };
                let row = [
                    scalar(&policy_loss)?,
                    scalar(&value_loss)?,
                    scalar(&entropy)?,
                    f64::from(kl),
                    clip,
                    norm,
                    scalar(&imitation)?,
                ];
                for (s, v) in sums.iter_mut().zip(row) {
                    *s += v;
                }
                batches += 1;
            }
            let b = f64::from(batches);
            [
                out.policy_loss,
                out.value_loss,
                out.entropy,
                out.approx_kl,
                out.clip_fraction,
                out.grad_norm,
                out.imitation_loss,
            ] = sums.map(|s| s / b);
        }
        Ok(out)
    }

    /// The imitation term's weight now: `imitate` fading linearly to 0 at `imitate_until`.
    fn imitation_weight(&self) -> f64 {
        if self.global_step >= self.cfg.imitate_until {
            return 0.0;
        }
        self.cfg.imitate * (1.0 - self.global_step as f64 / self.cfg.imitate_until as f64)
    }
}

/// Minus the mean over decisions of the log of the probability the actor gives the candidates whose
/// first step is lure's (`teacher` is 1 there); decisions where none is lure's do not count.
fn imitation_loss(log_probs: &Tensor, teacher: &Tensor) -> Result<Tensor> {
    let mass = (log_probs.exp()? * teacher)?.sum(1)?;
    let counts = teacher.sum(1)?.clamp(0.0, 1.0)?;
    let log_mass = mass.clamp(1e-8, 1.0)?.log()?;
    let n = counts.sum_all()?.clamp(1.0, f64::INFINITY)?;
    Ok((log_mass * &counts)?.sum_all()?.div(&n)?.neg()?)
}

/// One minibatch as tensors, candidates padded to [`MAX_CANDIDATES`].
struct Minibatch {
    x: Tensor,
    mask: Tensor,
    /// 1 at the candidates whose first step is lure's.
    teacher: Tensor,
    choice: Tensor,
    old: Tensor,
    adv: Tensor,
    ret: Tensor,
    state: Tensor,
}

impl Minibatch {
    fn new(samples: &[Sample], adv: &[f32], ret: &[f32], chunk: &[usize], inputs: usize) -> Result<Self> {
        let m = chunk.len();
        let mut x = vec![0.0f32; m * MAX_CANDIDATES * inputs];
        let mut mask = vec![0.0f32; m * MAX_CANDIDATES];
        let mut teacher = vec![0.0f32; m * MAX_CANDIDATES];
        for (r, &k) in chunk.iter().enumerate() {
            for (c, f) in samples[k].decision.features.iter().enumerate().take(MAX_CANDIDATES) {
                let at = (r * MAX_CANDIDATES + c) * inputs;
                x[at..at + inputs].copy_from_slice(&f[..inputs]);
                mask[r * MAX_CANDIDATES + c] = 1.0;
                teacher[r * MAX_CANDIDATES + c] = f[LURE_STEP];
            }
        }
        let dev = &Device::Cpu;
        let pick = |v: &[f32]| -> Vec<f32> { chunk.iter().map(|&k| v[k]).collect() };
        let states: Vec<f32> = chunk.iter().flat_map(|&k| samples[k].state).collect();
        Ok(Self {
            x: Tensor::from_vec(x, (m, MAX_CANDIDATES, inputs), dev)?,
            mask: Tensor::from_vec(mask, (m, MAX_CANDIDATES), dev)?,
            teacher: Tensor::from_vec(teacher, (m, MAX_CANDIDATES), dev)?,
            choice: Tensor::from_vec(
                chunk.iter().map(|&k| samples[k].decision.choice as u32).collect::<Vec<_>>(),
                (m, 1),
                dev,
            )?,
            old: Tensor::from_vec(chunk.iter().map(|&k| samples[k].decision.log_prob).collect::<Vec<_>>(), m, dev)?,
            adv: Tensor::from_vec(pick(adv), m, dev)?,
            ret: Tensor::from_vec(pick(ret), m, dev)?,
            state: Tensor::from_vec(states, (m, STATE), dev)?.to_dtype(DType::F32)?,
        })
    }
}

/// The critic's privileged state at a decision of searcher `i`: how much the team has covered, its
/// size and settings, the time gone, and how far the searchers are from the targets not yet found.
pub fn state(env: &Env, i: usize) -> [f32; STATE] {
    let map = env.map();
    let scale = (map.rows() + map.cols()) as f32;
    let free = map.free_cells().count().max(1) as f32;
    let visited = |p| env.team_visits()[map.index(p)] > 0;
    let covered = map.free_cells().filter(|&p| visited(p)).count() as f32;
    let frontier = map.free_cells().filter(|&p| !visited(p) && map.neighbours(p).any(visited)).count() as f32;
    let searchers: Vec<_> =
        env.roles().iter().zip(env.positions()).filter(|(r, _)| **r == Role::Cooperative).map(|(_, &p)| p).collect();
    let adversaries = env.roles().len() - searchers.len();
    let missing: Vec<_> =
        env.targets().iter().zip(env.found_at()).filter(|(_, f)| f.is_none()).map(|(&t, _)| t).collect();
    let team = bfs(map, searchers.iter().copied());
    let own = bfs(map, [env.positions()[i]]);
    let far = |d: &crate::map::Distances, t| d.get(map, t).map_or(1.0, |d| d as f32 / scale);
    let to_team: Vec<f32> = missing.iter().map(|&t| far(&team, t)).collect();
    let cfg = env.config();
    [
        covered / free,
        frontier / free,
        searchers.len() as f32 / 4.0,
        adversaries as f32 / 2.0,
        f32::from(u8::from(cfg.falsify)),
        f32::from(u8::from(cfg.keeps_copies())),
        env.info().t as f32 / cfg.episode_length.max(1) as f32,
        missing.len() as f32 / env.targets().len().max(1) as f32,
        to_team.iter().copied().fold(f32::INFINITY, f32::min).min(1.0) * f32::from(u8::from(!missing.is_empty())),
        to_team.iter().sum::<f32>() / to_team.len().max(1) as f32,
        missing.iter().map(|&t| far(&own, t)).fold(1.0, f32::min) * f32::from(u8::from(!missing.is_empty())),
        map.rows() as f32 / 32.0,
    ]
}
