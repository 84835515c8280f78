//! Fixed workloads that `adversar bench wasm` times natively and, through the facade, in wasm: the
//! same code on both sides, so the ratio compares the platforms and nothing else.
//!
//! They only compute; the callers hold the clocks.

use rand::Rng as _;

use crate::rng::{Rng, stream};
use crate::sac::{Batch, OtherTeam, SacConfig, Team, TeamShape};
use crate::{Env, Map, Result, RewardStructure, Scenario};

/// Steps the paper's scenario on `map` (last start digit the adversary) `steps` times with uniform
/// random actions, resetting at episode ends; returns a checksum so the work cannot be skipped.
pub fn env_steps(map: &Map, steps: u32) -> Result<f32> {
    let scenario = Scenario::paper("bench", map.clone(), 1, RewardStructure::Baseline)?;
    random_steps(&scenario, u64::from(steps))
}

/// Steps one environment of `scenario` `steps` times with uniform random actions (a fixed
/// stream), resetting at episode ends; returns a checksum so the work cannot be skipped.
pub fn random_steps(scenario: &Scenario, steps: u64) -> Result<f32> {
    let mut env = Env::new(scenario, 1);
    let n_actions = scenario.env.n_actions() as u8;
    let mut rng = stream(2, 0);
    let mut actions = vec![0u8; scenario.n_agents()];
    let mut checksum = 0.0f32;
    for _ in 0..steps {
        for a in &mut actions {
            *a = rng.random_range(0..n_actions);
        }
        let step = env.step(&actions)?;
        checksum += step.observations[0] + step.rewards[0];
        if step.terminated || step.truncated {
            env.reset(None);
        }
    }
    Ok(checksum)
}

/// The page's training ("Train here" with its defaults, the quick preset) on `map` (last start
/// digit the adversary) for `steps` environment steps from `seed`: the searcher's goal (the
/// coverage reward, targets placed at random each episode, episodes run to their length) with the
/// memory observation. Returns the steps taken, so the work cannot be skipped.
pub fn page_training(map: &Map, steps: u64, seed: u64) -> Result<u64> {
    let mut scenario = Scenario::paper("bench", map.clone(), 1, RewardStructure::Coverage)?;
    scenario.env.targets = crate::TargetMode::Random;
    scenario.env.stop_when_found = false;
    scenario.env.observation = crate::ObsMode::Memory;
    let cfg = crate::train::TrainConfig { total_steps: steps, ..crate::train::TrainConfig::quick() };
    let mut trainer = crate::train::Trainer::new(cfg, scenario, seed)?;
    while !trainer.is_done() {
        trainer.step()?;
    }
    Ok(trainer.global_step())
}

/// The update's main kernel alone: one critic net's dense product at the reference sizes,
/// `[1024, 128] @ [128, 128]` through the kernels' product (`gemm`, or with relaxed SIMD in wasm
/// the fused one), `reps` times; returns a checksum. Most of an update's time is such products,
/// so this ratio bounds the update's.
pub fn critic_matmul(reps: u32) -> Result<f32> {
    use crate::sac::kernels::{View, matmul_new};
    let mut rng = stream(3, 0);
    let mut uniform = |n: usize| (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
    let (a, b) = (uniform(1024 * 128), uniform(128 * 128));
    let mut checksum = 0.0f32;
    for _ in 0..reps {
        checksum += matmul_new(&a, View::dense(0, 1024, 128), &b, View::dense(0, 128, 128))[0];
    }
    Ok(checksum)
}

/// Both teams of the reference setting (2 cooperative with 3 heads + 1 adversary, obs 17,
/// state 153, 4 actions) and one random batch, ready for repeated updates.
#[derive(Debug)]
pub struct UpdateWorkload {
    coop: Team,
    adv: Team,
    batch: Batch,
    rng: Rng,
}

impl UpdateWorkload {
    /// The learner at `cfg`'s sizes (batch size included), seeded.
    pub fn new(cfg: &SacConfig, seed: u64) -> Result<Self> {
        let (coop_shape, adv_shape) = reference_shapes();
        let mut rng = stream(seed, 0);
        let coop = Team::new(cfg, &coop_shape, &mut rng)?;
        let adv = Team::new(cfg, &adv_shape, &mut rng)?;
        let batch = random_batch(&coop_shape, cfg.batch_size, &mut rng);
        Ok(Self { coop, adv, batch, rng })
    }

    /// One update of each team (Algorithm 1's cooperative then adversary step).
    pub fn update(&mut self) -> Result<()> {
        let Self { coop, adv, batch, rng } = self;
        coop.update(batch, Some(OtherTeam { team: adv, head: 0 }), 0.1, 0, rng)?;
        adv.update(batch, Some(OtherTeam { team: coop, head: 0 }), 0.0, 0, rng)?;
        Ok(())
    }
}

/// The matrix products of one full update (both teams, [`UpdateWorkload`]) alone: their shapes
/// recorded from the update's own gemm calls, then run on fixed operands, every product an
/// independent task on the worker pool, largest first. Nothing orders them and nothing else
/// runs, so no update on this gemm and this pool can be faster than [`UpdateProducts::run`]: the
/// update's floor, which `adversar bench sac` prints beside it.
#[cfg(feature = "bench")]
#[derive(Debug)]
pub struct UpdateProducts {
    /// `(m, k, n)` of each product, the most arithmetic first.
    shapes: Vec<(usize, usize, usize)>,
    lhs: Vec<f32>,
    rhs: Vec<f32>,
    /// Each product as the update ran it, with operands of its own laid out as its own were:
    /// the floor on the update's own operands ([`UpdateProducts::run_own`]).
    own: Vec<OwnProduct>,
    /// One left and one right buffer as long as the longest view reaches, shared by every
    /// product: the recorded layouts on hot operands ([`UpdateProducts::run_layouts`]).
    shared: (Vec<f32>, Vec<f32>),
}

/// One recorded product with buffers of its own, each as long as its view reaches.
#[cfg(feature = "bench")]
#[derive(Debug)]
struct OwnProduct {
    product: crate::sac::kernels::recording::Product,
    lhs: Vec<f32>,
    rhs: Vec<f32>,
    dst: std::sync::Mutex<Vec<f32>>,
}

/// The length of a buffer that holds every element of `v`.
#[cfg(feature = "bench")]
fn extent(v: &crate::sac::kernels::View) -> usize {
    if v.rows == 0 || v.cols == 0 { v.offset } else { v.offset + (v.rows - 1) * v.rs + (v.cols - 1) * v.cs + 1 }
}

#[cfg(feature = "bench")]
impl UpdateProducts {
    /// The products of one full update at `cfg`'s sizes (recorded after one update to warm up).
    pub fn new(cfg: &SacConfig) -> Result<Self> {
        let mut update = UpdateWorkload::new(cfg, 0)?;
        Ok(Self::of_shapes(recorded(|| update.update())?))
    }

    /// The products of one update of each team a trainer holds, apart: the cooperative team's,
    /// and the adversary's where there is one (its update also reads the cooperative policy).
    pub fn of_teams(cfg: &SacConfig, coop: &TeamShape, adv: Option<&TeamShape>) -> Result<(Self, Option<Self>)> {
        let mut rng = stream(5, 0);
        let mut coop_team = Team::new(cfg, coop, &mut rng)?;
        let mut adv_team = adv.map(|a| Team::new(cfg, a, &mut rng)).transpose()?;
        let batch = random_batch(coop, cfg.batch_size, &mut rng);
        let mut coop_update = |rng: &mut Rng| {
            let other = adv_team.as_ref().map(|team| OtherTeam { team, head: 0 });
            coop_team.update(&batch, other, 0.1, 0, rng).map(|_| ())
        };
        let coop_shapes = recorded(|| coop_update(&mut rng))?;
        let Some(adv_team) = adv_team.as_mut() else { return Ok((Self::of_shapes(coop_shapes), None)) };
        let mut adv_update = |rng: &mut Rng| {
            adv_team.update(&batch, Some(OtherTeam { team: &coop_team, head: 0 }), 0.0, 0, rng).map(|_| ())
        };
        let adv_shapes = recorded(|| adv_update(&mut rng))?;
        Ok((Self::of_shapes(coop_shapes), Some(Self::of_shapes(adv_shapes))))
    }

    /// Fixed operands for the recorded `products`' shapes, the most arithmetic first, and each
    /// product again with operands of its own in its own layout.
    fn of_shapes(products: Vec<crate::sac::kernels::recording::Product>) -> Self {
        let mut shapes: Vec<(usize, usize, usize)> = products.iter().map(|p| p.shape()).collect();
        shapes.sort_by_key(|&(m, k, n)| std::cmp::Reverse(m * k * n));
        let mut rng = stream(4, 0);
        let mut uniform = |n: usize| (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
        let lhs = uniform(shapes.iter().map(|&(m, k, _)| m * k).max().unwrap_or(0));
        let rhs = uniform(shapes.iter().map(|&(_, k, n)| k * n).max().unwrap_or(0));
        let mut longest = |view: fn(&crate::sac::kernels::recording::Product) -> usize| {
            uniform(products.iter().map(view).max().unwrap_or(0))
        };
        let shared = (longest(|p| extent(&p.l)), longest(|p| extent(&p.r)));
        let own = products
            .into_iter()
            .map(|product| OwnProduct {
                lhs: uniform(extent(&product.l)),
                rhs: uniform(extent(&product.r)),
                dst: std::sync::Mutex::new(uniform(extent(&product.d))),
                product,
            })
            .collect();
        Self { shapes, lhs, rhs, own, shared }
    }

    /// Number of products.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Floating-point operations of all of them (a multiply and an add per term).
    pub fn flops(&self) -> f64 {
        self.shapes.iter().map(|&(m, k, n)| 2.0 * (m * k * n) as f64).sum()
    }

    /// Runs every product once; returns a checksum so the work cannot be skipped.
    pub fn run(&self) -> f32 {
        use crate::sac::kernels::{View, for_each_task, lock, matmul_new};
        let sums: Vec<std::sync::Mutex<f32>> = self.shapes.iter().map(|_| std::sync::Mutex::new(0.0)).collect();
        for_each_task(self.shapes.len(), |i| {
            let (m, k, n) = self.shapes[i];
            let out = matmul_new(&self.lhs, View::dense(0, m, k), &self.rhs, View::dense(0, k, n));
            *lock(&sums[i]) = out.first().copied().unwrap_or(0.0);
        });
        sums.iter().map(|s| *lock(s)).sum()
    }

    /// Runs every product once as the update ran it: its own operands (so none is hot from the
    /// product before), its own layouts (transposed and strided views, accumulating where it
    /// accumulated), as independent tasks; returns a checksum so the work cannot be skipped.
    pub fn run_own(&self) -> f32 {
        use crate::sac::kernels::{for_each_task, lock, matmul};
        for_each_task(self.own.len(), |i| {
            let OwnProduct { product: p, lhs, rhs, dst } = &self.own[i];
            matmul(&mut lock(dst), p.d, lhs, p.l, rhs, p.r, p.accumulate);
        });
        self.own.iter().map(|o| lock_first(&o.dst)).sum()
    }
}

#[cfg(feature = "bench")]
impl UpdateProducts {
    /// Runs every product once in the layout the update gives it (as [`Self::run_own`]) but on
    /// one shared pair of operands, hot from the product before: what the layouts alone cost.
    pub fn run_layouts(&self) -> f32 {
        use crate::sac::kernels::{for_each_task, lock, matmul};
        let (lhs, rhs) = &self.shared;
        for_each_task(self.own.len(), |i| {
            let OwnProduct { product: p, dst, .. } = &self.own[i];
            matmul(&mut lock(dst), p.d, lhs, p.l, rhs, p.r, p.accumulate);
        });
        self.own.iter().map(|o| lock_first(&o.dst)).sum()
    }
}

#[cfg(feature = "bench")]
fn lock_first(dst: &std::sync::Mutex<Vec<f32>>) -> f32 {
    crate::sac::kernels::lock(dst).first().copied().unwrap_or(0.0)
}

/// The shapes of the products `f` runs, recorded on its second call (the first warms up).
#[cfg(feature = "bench")]
fn recorded(mut f: impl FnMut() -> Result<()>) -> Result<Vec<crate::sac::kernels::recording::Product>> {
    f()?;
    let (done, shapes) = crate::sac::kernels::recording::shapes_of(f);
    done?;
    Ok(shapes)
}

/// The reference setting's two teams: 2 cooperative agents with 3 heads and intrinsic critics,
/// 1 adversary with one head; obs 17, state 153, 4 actions.
pub fn reference_shapes() -> (TeamShape, TeamShape) {
    let coop = TeamShape {
        n_agents: 3,
        obs_dim: 17,
        state_dim: 153,
        n_actions: 4,
        team_agents: vec![0, 1],
        n_heads: 3,
        intrinsic: true,
    };
    let adv = TeamShape { team_agents: vec![2], n_heads: 1, intrinsic: false, ..coop.clone() };
    (coop, adv)
}

/// The same teams as [`reference_shapes`] with the memory observation's sizes (3 agents on a
/// 20x20 map): a longer observation, and a state of every agent's observation.
pub fn memory_shapes() -> (TeamShape, TeamShape) {
    let (mut coop, mut adv) = reference_shapes();
    let obs = crate::env::obs_dim(crate::ObsMode::Memory, 3, 2);
    let state = crate::env::state_dim(crate::ObsMode::Memory, 3, 2, 20, 20);
    for sh in [&mut coop, &mut adv] {
        sh.obs_dim = obs;
        sh.state_dim = state;
    }
    (coop, adv)
}

/// A batch of `b` uniform random transitions for `sh`'s team (values in [-1, 1), valid actions).
pub fn random_batch(sh: &TeamShape, b: usize, rng: &mut Rng) -> Batch {
    let (n, o, s) = (sh.n_agents, sh.obs_dim, sh.state_dim);
    let mut f = |len: usize| (0..len).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
    let (state, next_state, obs, next_obs) = (f(b * s), f(b * s), f(n * b * o), f(n * b * o));
    let (reward, intr_reward) = (f(b), f(sh.n_heads * sh.n_team() * b));
    let actions = (0..n * b).map(|_| rng.random_range(0..sh.n_actions as u32)).collect();
    let done = (0..b).map(|_| f32::from(rng.random_range(0..50) == 0)).collect();
    Batch {
        batch_size: b,
        state,
        next_state,
        obs,
        next_obs,
        actions,
        reward,
        intr_reward,
        done,
        next_pos: vec![[0, 0]; n * b],
        env: vec![0; b],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workloads_run_and_repeat() {
        let map = Map::parse("#######\n#  A  #\n#1 2 3#\n#######\n").unwrap();
        assert_eq!(env_steps(&map, 300).unwrap(), env_steps(&map, 300).unwrap(), "one seed, one run");
        assert_eq!(critic_matmul(2).unwrap(), 2.0 * critic_matmul(1).unwrap());
        // The page's training takes the steps it is given, past the first update cycle.
        assert_eq!(page_training(&map, 600, 0).unwrap(), 600);
        let mut cfg = SacConfig::quick();
        cfg.batch_size = 16;
        let mut w = UpdateWorkload::new(&cfg, 0).unwrap();
        w.update().unwrap();
        assert_eq!((w.coop.n_updates, w.adv.n_updates), (1, 1));
    }

    /// The recording sees the critic's per-net products: per update, three forward passes and
    /// the encoding's gradient multiply `[B, C] @ [C, C]` once per net (12 cooperative, 1
    /// adversary). Other tests of this process may add products of their own, never remove any.
    #[cfg(feature = "bench")]
    #[test]
    fn an_updates_products_are_recorded_and_run() {
        let mut cfg = SacConfig::quick();
        cfg.batch_size = 16;
        let products = UpdateProducts::new(&cfg).unwrap();
        let (b, c) = (cfg.batch_size, cfg.critic_hidden);
        let per_net = products.shapes.iter().filter(|&&s| s == (b, c, c)).count();
        assert!(per_net >= 4 * 13, "{per_net} products of [B, C] @ [C, C]");
        let sum: f64 = products.shapes.iter().map(|&(m, k, n)| 2.0 * (m * k * n) as f64).sum();
        assert_eq!(products.flops(), sum);
        assert!(products.shapes.windows(2).all(|w| w[0].0 * w[0].1 * w[0].2 >= w[1].0 * w[1].1 * w[1].2));
        assert!(products.run().is_finite());
        assert_eq!(products.own.len(), products.shapes.len(), "each product again, in its own layout");
        assert!(products.run_own().is_finite() && products.run_layouts().is_finite());
    }

    /// Each team's products recorded apart: the cooperative team's 12 critic nets and the
    /// adversary's one each multiply `[B, C] @ [C, C]` four times per update (the recording is
    /// process-wide, so other tests may add products, never remove any).
    #[cfg(feature = "bench")]
    #[test]
    fn each_teams_products_are_recorded_apart() {
        let mut cfg = SacConfig::quick();
        cfg.batch_size = 16;
        let (b, c) = (cfg.batch_size, cfg.critic_hidden);
        let (coop_shape, adv_shape) = reference_shapes();
        let (coop, adv) = UpdateProducts::of_teams(&cfg, &coop_shape, Some(&adv_shape)).unwrap();
        let adv = adv.unwrap();
        let per_net = |p: &UpdateProducts| p.shapes.iter().filter(|&&(m, k, n)| m <= b && (k, n) == (c, c)).count();
        assert!(per_net(&coop) >= 4 * 12, "{} cooperative products of [B, C] @ [C, C]", per_net(&coop));
        assert!(per_net(&adv) >= 4, "{} adversary products of [B, C] @ [C, C]", per_net(&adv));
        // Only lower bounds: products other tests run meanwhile may land in either recording.
        assert!(adv.run().is_finite());
        // Without adversaries the cooperative team is every agent.
        let whole = TeamShape { n_agents: 2, ..coop_shape };
        let (alone, none) = UpdateProducts::of_teams(&cfg, &whole, None).unwrap();
        assert!(none.is_none() && per_net(&alone) >= 4 * 12);
    }
}
