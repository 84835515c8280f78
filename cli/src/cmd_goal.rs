//! `adversar goal`: the goal searcher (`core::goal`). `goal train` trains it with PPO over the
//! shared searcher's distribution, its learning curve on the validation set in `metrics.jsonl` and
//! `validation.svg`, the networks best there shipped and the last ones in `last/`; `goal evaluate`
//! judges it on the held-out grid (`cmd_goal/evaluate.rs`, with the core's `experiment::held_out::judge`).

pub(crate) mod evaluate;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use adversar::experiment::Searcher;
use adversar::experiment::validation::{self, Cell};
use adversar::goal::{GoalManifest, GoalNet, GoalTrainer, PpoConfig};
use adversar::train::Distribution;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint;
use crate::drive::{Clock, Driven, Outcome};
use crate::metrics::{Metrics, MetricsFormat};

/// The `goal` subcommands.
#[derive(Debug, Subcommand)]
pub enum GoalCommand {
    /// Train the goal searcher with PPO over the any-team distribution.
    Train(TrainArgs),
    /// Judge goal searchers on the held-out grid beside every planner and the oracle: results.json
    /// and GOAL.md.
    Evaluate(evaluate::EvaluateArgs),
}

/// `adversar goal train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Environment steps.
    #[arg(long, default_value_t = PpoConfig::default().steps)]
    steps: u64,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder: `metrics.jsonl`, `validation.svg`, the best networks as `policy.safetensors`
    /// and `manifest.json`, the last ones in `last/`.
    #[arg(long)]
    out: PathBuf,
    /// Decisions per PPO batch.
    #[arg(long, default_value_t = PpoConfig::default().batch)]
    batch: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = PpoConfig::default().lr)]
    lr: f64,
    /// The entropy bonus.
    #[arg(long, default_value_t = PpoConfig::default().entropy)]
    entropy: f64,
    /// Discount per environment step.
    #[arg(long, default_value_t = PpoConfig::default().gamma)]
    gamma: f64,
    /// Passes over each batch.
    #[arg(long, default_value_t = PpoConfig::default().epochs)]
    epochs: usize,
    /// The actor also reads whether each candidate's first step is the one lure would take.
    #[arg(long)]
    planner_feature: bool,
    /// The actor is also offered lure's step as a candidate, one step at a time (and reads the
    /// planner's feature): it learns where to leave the planner.
    #[arg(long)]
    planner_candidate: bool,
    /// Steps over which an imitation term, minus the log-probability of the candidates whose first
    /// step is lure's, fades from --imitate to nothing (0: none); the team acts with the learner.
    #[arg(long, default_value_t = PpoConfig::default().imitate_until)]
    imitate_until: u64,
    /// The imitation term's weight at step 0.
    #[arg(long, default_value_t = PpoConfig::default().imitate)]
    imitate: f64,
    /// Environment steps between two validations (0: none; the last networks then ship).
    #[arg(long, default_value_t = 50_000)]
    validate_every: u64,
    /// Continue the interrupted run in --out from its checkpoint (written every 100,000 steps and
    /// on Ctrl-C), bit for bit; the settings are the checkpoint's.
    #[arg(long)]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Environment steps between two checkpoints.
const CHECKPOINT_EVERY: u64 = 100_000;
/// The driver's own state in a checkpoint, beside the trainer's files.
const RUN_FILE: &str = "goal_run.json";

/// What the driver carries across a resume: the best validation so far and when it last validated.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
struct RunState {
    best: Option<(f64, u64)>,
    last_validated: u64,
}

pub fn run(cmd: &GoalCommand) -> Result<()> {
    match cmd {
        GoalCommand::Train(args) => train(args),
        GoalCommand::Evaluate(args) => evaluate::run(args),
    }
}

/// The trainer for `args`: a fresh one, or the checkpoint's with `--resume`, with the driver's state.
fn trainer(args: &TrainArgs) -> Result<(GoalTrainer, RunState)> {
    let found = checkpoint::read(&args.out)?;
    match (found, args.resume) {
        (Some(files), true) => {
            let trainer = GoalTrainer::resume(&files).context("--resume: the checkpoint cannot be restored")?;
            let run = files.iter().find(|(n, _)| n == RUN_FILE).map(|(_, b)| serde_json::from_slice(b));
            let run = run.transpose().with_context(|| format!("--resume: {RUN_FILE} does not read"))?;
            Ok((trainer, run.unwrap_or_default()))
        }
        (None, true) => anyhow::bail!("--resume: no checkpoint in {}", args.out.display()),
        (Some(_), false) => anyhow::bail!(
            "{} already holds a checkpoint: pass --resume to continue it, or choose another --out",
            args.out.display()
        ),
        (None, false) => {
            Ok((GoalTrainer::new(config(args), Distribution::any_team(), args.seed)?, RunState::default()))
        }
    }
}

/// The PPO settings of `args`.
fn config(args: &TrainArgs) -> PpoConfig {
    PpoConfig {
        steps: args.steps,
        batch: args.batch,
        lr: args.lr,
        entropy: args.entropy,
        gamma: args.gamma,
        epochs: args.epochs,
        planner_feature: args.planner_feature,
        planner_candidate: args.planner_candidate,
        imitate: args.imitate,
        imitate_until: args.imitate_until,
        ..PpoConfig::default()
    }
}

/// The goal trainer as the one loop drives it, with the driver's state its checkpoints carry.
struct GoalRun<'a> {
    trainer: &'a mut GoalTrainer,
    run: &'a mut RunState,
}

impl Driven for GoalRun<'_> {
    fn global_step(&self) -> u64 {
        self.trainer.global_step()
    }

    fn is_done(&self) -> bool {
        self.trainer.is_done()
    }

    fn checkpoint_interval(&self) -> u64 {
        CHECKPOINT_EVERY
    }

    fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let mut files = self.trainer.checkpoint()?;
        files.push((RUN_FILE.to_owned(), serde_json::to_vec(&*self.run)?));
        Ok(files)
    }

    fn step(&mut self, metrics: &mut Metrics, clock: &Clock) -> Result<Option<String>> {
        let u = self.trainer.step()?;
        let step = u.global_step;
        for (name, value) in [
            ("charts/episode_length", u.episode_length),
            ("charts/finished", u.episodes.1 as f64 / u.episodes.0.max(1) as f64),
            ("charts/goal_steps", u.goal_steps),
            ("losses/policy_loss", u.policy_loss),
            ("losses/value_loss", u.value_loss),
            ("losses/entropy", u.entropy),
            ("losses/approx_kl", u.approx_kl),
            ("losses/clipfrac", u.clip_fraction),
            ("losses/grad_norm", u.grad_norm),
            ("losses/imitation_loss", u.imitation_loss),
            ("losses/imitation_weight", u.imitation_weight),
            ("values/value", u.value_mean),
            ("values/return", u.return_mean),
            ("charts/SPS", clock.sps(step)),
        ] {
            metrics.write(step, name, value)?;
        }
        metrics.flush()?;
        Ok(None)
    }
}

fn train(args: &TrainArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let (mut trainer, mut run) = trainer(args)?;
    let mut metrics = Metrics::open(&args.out.join("metrics.jsonl"), MetricsFormat::Jsonl, args.resume)?;
    let cells = if args.validate_every > 0 { validation::cells()? } else { Vec::new() };
    if !cells.is_empty() && !args.resume {
        // The planners' figures on the same instantiations: the lines to beat.
        for name in ["frontier", "lure"] {
            let v = validation::validate(&cells, Searcher::Classical(name), None)?;
            metrics.write(0, &format!("eval/planner/{name}"), v.flow_time)?;
        }
    }
    let bar = progress(args, trainer.config().steps);
    let mut goal = GoalRun { trainer: &mut trainer, run: &mut run };
    let validations = |goal: &mut GoalRun<'_>, _: u64, metrics: &mut Metrics, bar: &ProgressBar| -> Result<()> {
        let step = goal.trainer.global_step();
        let due = step / args.validate_every.max(1) > goal.run.last_validated / args.validate_every.max(1);
        if cells.is_empty() || !(due || goal.trainer.is_done()) {
            return Ok(());
        }
        goal.run.last_validated = step;
        let flow = validate(&cells, goal.trainer.net(), step, metrics)?;
        if goal.run.best.is_none_or(|(b, _)| flow < b) {
            goal.run.best = Some((flow, step));
            let manifest = GoalManifest::of(goal.trainer, env!("CARGO_PKG_VERSION"), Some(flow));
            write_policy(&args.out, goal.trainer.net(), &manifest)?;
        }
        bar.set_message(format!("validation {flow:.1} (best {:.1})", goal.run.best.map_or(flow, |b| b.0)));
        Ok(())
    };
    let stop = crate::cmd_train::stop_flag();
    let (outcome, clock) = crate::drive::drive(&mut goal, &args.out, &mut metrics, &bar, &stop, validations)?;
    if outcome == Outcome::Interrupted {
        return Ok(());
    }
    bar.finish_and_clear();
    // A finished run needs no checkpoint.
    checkpoint::remove(&args.out)?;
    let best = run.best;
    write_policy(&args.out.join("last"), trainer.net(), &GoalManifest::of(&trainer, env!("CARGO_PKG_VERSION"), None))?;
    if best.is_none() {
        write_policy(&args.out, trainer.net(), &GoalManifest::of(&trainer, env!("CARGO_PKG_VERSION"), None))?;
    }
    crate::cmd_shared::validation::draw(&args.out)?;
    match best {
        Some((flow, step)) => println!(
            "trained {} steps in {:.0} s; best validation flow time {flow:.1} at step {step}, in {}",
            trainer.global_step(),
            clock.seconds(),
            args.out.display()
        ),
        None => println!("trained {} steps; wrote {}", trainer.global_step(), args.out.display()),
    }
    Ok(())
}

fn validate(cells: &[Cell], net: &Arc<GoalNet>, step: u64, metrics: &mut Metrics) -> Result<f64> {
    let v = validation::validate_goal(cells, net)?;
    metrics.write(step, "eval/flow_time", v.flow_time)?;
    for (family, mean) in &v.by_family {
        metrics.write(step, &format!("eval/flow_time/{family}"), *mean)?;
    }
    metrics.write(step, "eval/finished", v.finished.0 as f64 / v.finished.1 as f64)?;
    Ok(v.flow_time)
}

/// Writes `policy.safetensors` and `manifest.json` into `dir`.
fn write_policy(dir: &Path, net: &GoalNet, manifest: &GoalManifest) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    checkpoint::write_atomic(&dir.join("policy.safetensors"), &net.to_bytes()?)?;
    checkpoint::write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(manifest)?.as_bytes())
}

fn progress(args: &TrainArgs, steps: u64) -> ProgressBar {
    if args.quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps {per_sec} eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
