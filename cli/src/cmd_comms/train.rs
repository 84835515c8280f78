//! The team `adversar comms` trains itself: the map-general setup (memory observation, coverage
//! reward, random targets on the 16 generated training maps, two searchers and an adversary
//! trained alternately as in Algorithm 1) with a finite radius and a falsifying adversary. The
//! adversary claims as visited every cell it stands on, so where it learns to go is what it learns
//! to falsify. One folder per seed; a folder whose policy is there is kept, one with a checkpoint
//! resumes.

use std::path::{Path, PathBuf};

use adversar::train::{Preset, TrainConfig, Trainer};
use anyhow::Result;
use indicatif::{MultiProgress, ProgressBar};

use crate::cmd_train::stop_flag;
use crate::reproduce::plan::{GENERAL_TRAIN_MAPS, general_training};
use crate::reproduce::run::{parallel, train};

/// What to train.
pub struct TrainPlan<'a> {
    /// Parent folder; seed `k` trains in `<out>/seed-<k>`.
    pub out: &'a Path,
    /// The communication radius of the training episodes.
    pub radius: u16,
    /// Environment steps per seed (summed over the 16 training maps).
    pub steps: u64,
    /// Seeds 0..seeds.
    pub seeds: u64,
    /// Seeds trained at a time.
    pub jobs: usize,
    /// No progress bars.
    pub quiet: bool,
}

/// The folder of seed `seed`'s trained team.
pub fn seed_dir(out: &Path, seed: u64) -> PathBuf {
    out.join(format!("seed-{seed}"))
}

/// Trains every seed that has no policy yet; returns the seeds' folders, or `None` when
/// interrupted (each folder then holds a checkpoint to resume from).
pub fn train_teams(plan: &TrainPlan<'_>) -> Result<Option<Vec<PathBuf>>> {
    let (mut scenario, maps) = general_training()?;
    scenario.env.comm_radius = Some(plan.radius);
    scenario.env.falsify = true;
    let mut cfg = TrainConfig::preset(Preset::Quick);
    cfg.n_envs = GENERAL_TRAIN_MAPS;
    cfg.total_steps = plan.steps;
    let seeds: Vec<u64> = (0..plan.seeds).collect();
    let multi = MultiProgress::new();
    let stop = stop_flag();
    let finished = parallel(plan.jobs, &seeds, |&seed| {
        let bar = if plan.quiet { ProgressBar::hidden() } else { multi.add(ProgressBar::new(cfg.total_steps)) };
        bar.set_prefix(format!("comms r{} seed {seed}", plan.radius));
        let done = train(&seed_dir(plan.out, seed), &bar, &stop, None, &[], || {
            Trainer::on_maps(cfg.clone(), scenario.clone(), maps.clone(), seed)
        })?;
        multi.remove(&bar);
        Ok(done)
    })?;
    Ok(finished.then(|| seeds.iter().map(|&s| seed_dir(plan.out, s)).collect()))
}
