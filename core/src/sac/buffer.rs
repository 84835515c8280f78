//! The replay buffer (SPEC 4.5): a preallocated FIFO ring, sampled uniformly with replacement.
//!
//! States and observations are stored losslessly as one code per value (`packed.rs`): they take
//! few distinct values, so a code is one byte, and they are expanded to f32 only for a sampled
//! batch. Per transition that is `w (2 S + 2 N O) + N + 4 + 4 + 1 + 4 N + 2` bytes with `w` = 1
//! (2 or 4 bytes once more than 256 or 65 536 distinct values were stored): actions as u8, the two
//! team rewards as f32, `done` as u8, every agent's next cell as two u16 and the environment index
//! as u16. For the reference sizes (S = 153, N = 3, O = 17) that is 434 bytes, so the paper's 1e6
//! transitions take 434 MB (1.66 GB as f32).

use rand::Rng as _;

use super::packed::PackedF32;
use crate::rng::Rng;
use crate::{Error, Result};

/// One transition as the environment loop hands it over (all agents).
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// Global state `[S]`.
    pub state: &'a [f32],
    /// Observations `[N, O]`.
    pub obs: &'a [f32],
    /// Action index per agent `[N]`.
    pub actions: &'a [u32],
    /// Cooperative team reward.
    pub coop_reward: f32,
    /// Adversary team reward.
    pub adv_reward: f32,
    /// Next global state `[S]`.
    pub next_state: &'a [f32],
    /// Next observations `[N, O]`.
    pub next_obs: &'a [f32],
    /// Terminal (not truncated).
    pub done: bool,
    /// Every agent's next cell `(row, col)` `[N]`, to recompute intrinsic rewards (SPEC 4.6).
    pub next_pos: &'a [[u16; 2]],
    /// Which parallel environment produced it.
    pub env: u16,
}

/// Which team's reward a batch carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardOf {
    /// The cooperative team (buffer D1).
    Coop,
    /// The adversary (buffer D2).
    Adversary,
}

/// A sampled batch for one team's update. Agent-major layouts put each agent's rows together.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// B.
    pub batch_size: usize,
    /// `[B, S]`.
    pub state: Vec<f32>,
    /// `[B, S]`.
    pub next_state: Vec<f32>,
    /// `[N, B, O]`.
    pub obs: Vec<f32>,
    /// `[N, B, O]`.
    pub next_obs: Vec<f32>,
    /// `[N, B]` action indices.
    pub actions: Vec<u32>,
    /// `[B]` this team's reward.
    pub reward: Vec<f32>,
    /// `[H, n_team, B]` intrinsic rewards, filled by the caller when the team has intrinsic critics.
    pub intr_reward: Vec<f32>,
    /// `[B]` 1 for a terminal transition, 0 otherwise (truncation is not terminal).
    pub done: Vec<f32>,
    /// `[N, B]` next cells, for recomputing intrinsic rewards.
    pub next_pos: Vec<[u16; 2]>,
    /// `[B]` environment indices.
    pub env: Vec<u16>,
}

/// Fixed-capacity FIFO ring of transitions.
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    pub(super) capacity: usize,
    pub(super) n_agents: usize,
    pub(super) obs_dim: usize,
    pub(super) state_dim: usize,
    pub(super) len: usize,
    pub(super) next: usize,
    pub(super) state: PackedF32,
    pub(super) next_state: PackedF32,
    pub(super) obs: PackedF32,
    pub(super) next_obs: PackedF32,
    pub(super) actions: Vec<u8>,
    pub(super) coop_reward: Vec<f32>,
    pub(super) adv_reward: Vec<f32>,
    pub(super) done: Vec<u8>,
    pub(super) next_pos: Vec<[u16; 2]>,
    pub(super) env: Vec<u16>,
}

impl ReplayBuffer {
    /// Allocates all storage up front.
    pub fn new(capacity: usize, n_agents: usize, obs_dim: usize, state_dim: usize) -> Result<Self> {
        if capacity == 0 {
            return Err(Error::Config { field: "buffer_size", reason: "must be positive".into() });
        }
        Ok(Self {
            capacity,
            n_agents,
            obs_dim,
            state_dim,
            len: 0,
            next: 0,
            state: PackedF32::zeros(capacity * state_dim),
            next_state: PackedF32::zeros(capacity * state_dim),
            obs: PackedF32::zeros(capacity * n_agents * obs_dim),
            next_obs: PackedF32::zeros(capacity * n_agents * obs_dim),
            actions: vec![0; capacity * n_agents],
            coop_reward: vec![0.0; capacity],
            adv_reward: vec![0.0; capacity],
            done: vec![0; capacity],
            next_pos: vec![[0; 2]; capacity * n_agents],
            env: vec![0; capacity],
        })
    }

    /// Bytes one transition occupies when states and observations take `width` bytes a value.
    pub fn bytes_per_transition(n_agents: usize, obs_dim: usize, state_dim: usize, width: usize) -> usize {
        width * (2 * state_dim + 2 * n_agents * obs_dim) + n_agents + 4 + 4 + 1 + 4 * n_agents + 2
    }

    /// Bytes a state or observation value takes now: 1, 2 or 4 (the widest of the four arrays).
    pub fn value_width(&self) -> usize {
        [&self.state, &self.next_state, &self.obs, &self.next_obs].iter().map(|p| p.width()).max().unwrap_or(1)
    }

    /// Bytes of storage held (the whole capacity, allocated at construction, and the tables of
    /// distinct values).
    pub fn bytes(&self) -> usize {
        let packed: usize = [&self.state, &self.next_state, &self.obs, &self.next_obs].iter().map(|p| p.bytes()).sum();
        packed + self.capacity * Self::bytes_per_transition(self.n_agents, 0, 0, 0)
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The fixed capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Appends a transition, overwriting the oldest when full.
    pub fn push(&mut self, t: &Transition<'_>) -> Result<()> {
        let (n, o, s) = (self.n_agents, self.obs_dim, self.state_dim);
        let sizes_ok = t.state.len() == s
            && t.next_state.len() == s
            && t.obs.len() == n * o
            && t.next_obs.len() == n * o
            && t.actions.len() == n
            && t.next_pos.len() == n;
        if !sizes_ok {
            return Err(Error::Config { field: "transition", reason: "slice lengths do not fit the buffer".into() });
        }
        let Ok(actions) = t.actions.iter().map(|&a| u8::try_from(a)).collect::<std::result::Result<Vec<u8>, _>>()
        else {
            return Err(Error::Actions(format!("action index too large: {:?}", t.actions)));
        };
        let i = self.next;
        self.state.write(i * s, t.state);
        self.next_state.write(i * s, t.next_state);
        self.obs.write(i * n * o, t.obs);
        self.next_obs.write(i * n * o, t.next_obs);
        self.actions[i * n..(i + 1) * n].copy_from_slice(&actions);
        self.next_pos[i * n..(i + 1) * n].copy_from_slice(t.next_pos);
        self.coop_reward[i] = t.coop_reward;
        self.adv_reward[i] = t.adv_reward;
        self.done[i] = u8::from(t.done);
        self.env[i] = t.env;
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// `batch_size` transitions drawn uniformly with replacement, carrying `reward`'s team reward.
    /// `intr_reward` is left empty for the caller to fill from `next_pos` and `env`.
    pub fn sample(&self, batch_size: usize, reward: RewardOf, rng: &mut Rng) -> Result<Batch> {
        if self.len == 0 {
            return Err(Error::Config { field: "buffer", reason: "cannot sample an empty buffer".into() });
        }
        let idx: Vec<usize> = (0..batch_size).map(|_| rng.random_range(0..self.len)).collect();
        Ok(self.gather(&idx, reward))
    }

    /// The batch made of the transitions at ring positions `idx`.
    pub fn gather(&self, idx: &[usize], reward: RewardOf) -> Batch {
        let (n, o, s, b) = (self.n_agents, self.obs_dim, self.state_dim, idx.len());
        let mut batch = Batch {
            batch_size: b,
            state: vec![0.0; b * s],
            next_state: vec![0.0; b * s],
            obs: vec![0.0; n * b * o],
            next_obs: vec![0.0; n * b * o],
            actions: vec![0; n * b],
            reward: Vec::with_capacity(b),
            intr_reward: Vec::new(),
            done: Vec::with_capacity(b),
            next_pos: vec![[0; 2]; n * b],
            env: Vec::with_capacity(b),
        };
        let rewards = match reward {
            RewardOf::Coop => &self.coop_reward,
            RewardOf::Adversary => &self.adv_reward,
        };
        for (k, &i) in idx.iter().enumerate() {
            self.state.read(i * s, &mut batch.state[k * s..(k + 1) * s]);
            self.next_state.read(i * s, &mut batch.next_state[k * s..(k + 1) * s]);
            for a in 0..n {
                let src = (i * n + a) * o;
                let dst = (a * b + k) * o;
                self.obs.read(src, &mut batch.obs[dst..dst + o]);
                self.next_obs.read(src, &mut batch.next_obs[dst..dst + o]);
                batch.actions[a * b + k] = u32::from(self.actions[i * n + a]);
                batch.next_pos[a * b + k] = self.next_pos[i * n + a];
            }
            batch.reward.push(rewards[i]);
            batch.done.push(f32::from(self.done[i]));
            batch.env.push(self.env[i]);
        }
        batch
    }
}
