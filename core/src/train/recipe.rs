//! How the shared searcher is trained, as one value: the learner's settings, what its episodes are
//! drawn from and who teaches each side. `pretrained/shared` is [`SharedRecipe::shipped`];
//! `adversar shared train` starts from it and `adversar reproduce` trains every seed with it.

use super::config::TrainConfig;
use super::distribution::Distribution;
use super::shared::SharedTrainer;
use super::teacher::Kickstart;
use crate::Result;

/// The settings a shared searcher and its adversary train with.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedRecipe {
    /// The learner's settings (the `quick` preset's, with the recipe's slots, steps and alpha).
    pub train: TrainConfig,
    /// What every episode is drawn from.
    pub distribution: Distribution,
    /// The searcher's teacher, if any.
    pub kickstart: Option<Kickstart>,
    /// The adversary's teacher, if any.
    pub adversary_kickstart: Option<Kickstart>,
    /// Environment steps between two validations (`experiment::validation`); the networks best
    /// there ship. 0: none, and the last networks ship.
    pub validate_every: u64,
}

impl SharedRecipe {
    /// The environment steps `pretrained/shared` trained for.
    pub const SHIPPED_STEPS: u64 = 100_000;
    /// The entropy coefficient of both learners in the shipped recipe.
    pub const SHIPPED_ALPHA: f64 = 0.1;
    /// Environment slots stepped together.
    pub const SLOTS: usize = 16;
    /// Environment steps between two validations.
    pub const VALIDATE_EVERY: u64 = 10_000;

    /// The learner alone over `steps` with `envs` slots: the `quick` preset's settings and the
    /// any-team distribution, no teacher.
    pub fn bare(steps: u64, envs: usize) -> Self {
        let mut train = TrainConfig::quick();
        train.total_steps = steps;
        train.n_envs = envs;
        Self {
            train,
            distribution: Distribution::any_team(),
            kickstart: None,
            adversary_kickstart: None,
            validate_every: Self::VALIDATE_EVERY,
        }
    }

    /// `pretrained/shared`'s recipe over `steps`: alpha 0.1 and 16 slots; frontier's labels at a
    /// constant weight 1, frontier playing a share of the episodes falling to 0 at 20,000 steps;
    /// the trapping adversary's labels at a constant weight 20 for the adversary, whose pursuit shows
    /// where the trap would go (`trap_aim`), the trap playing a share falling to 0 at 20,000 steps.
    /// The adversary's weight is 20 because its soft Q-values run to the tens and hundreds: at weight
    /// 1 the labels did not move it (`results/adversary-kick`). Taught by the trap instead of shadow,
    /// the adversary slows the planners more and the searcher that trains against it plays better
    /// (`results/trap-adversary`).
    pub fn shipped(steps: u64) -> Self {
        let mut recipe = Self::bare(steps, Self::SLOTS);
        recipe.train.sac.alpha = Self::SHIPPED_ALPHA;
        recipe.distribution.trap_aim = true;
        recipe.kickstart = Some(Kickstart {
            teacher: "frontier".into(),
            weight: 1.0,
            decay_steps: 1_000_000_000,
            play_steps: 20_000,
            falsified: false,
        });
        // The trap does not read the board, so falsifying episodes are labelled too.
        recipe.adversary_kickstart = Some(Kickstart {
            teacher: "trap".into(),
            weight: 20.0,
            decay_steps: 1_000_000_000,
            play_steps: 20_000,
            falsified: true,
        });
        recipe
    }

    /// A fresh trainer of this recipe with master seed `seed`; a teacher the recipe cannot have is
    /// refused with the reason.
    pub fn trainer(&self, seed: u64) -> Result<SharedTrainer> {
        let mut trainer = SharedTrainer::new(self.train.clone(), self.distribution.clone(), seed)?;
        if let Some(k) = &self.kickstart {
            trainer = trainer.kickstarted(k.clone())?;
        }
        if let Some(k) = &self.adversary_kickstart {
            trainer = trainer.kickstarted_adversary(k.clone())?;
        }
        Ok(trainer)
    }
}
