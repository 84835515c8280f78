//! `adversar shared`: the shared searcher, one network for any team, trained over the distribution
//! of maps, teams, radii and falsification (`shared train`), and its table on held-out sets beside
//! the classical planners and the oracle (`shared evaluate`, in `cmd_shared/evaluate.rs`, on the
//! held-out grid of `cmd_shared/grid.rs`, which `reproduce` plays too).

pub(crate) mod evaluate;
mod figures;
pub(crate) mod grid;
pub(crate) mod paired;
pub(crate) mod report;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use adversar::train::{Distribution, Kickstart, SharedTrainer, TrainConfig};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint;

/// The `shared` subcommands.
#[derive(Debug, Subcommand)]
pub enum SharedCommand {
    /// Train one searcher network and one adversary network over the any-team distribution.
    Train(TrainArgs),
    /// Evaluate shared policies on held-out sets beside every planner of the grid and the oracle:
    /// results.json and RESULTS.md.
    Evaluate(evaluate::EvaluateArgs),
}

/// `adversar shared train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Environment steps, summed over the slots.
    #[arg(long, default_value_t = 200_000)]
    steps: u64,
    /// Environment slots stepped together.
    #[arg(long, default_value_t = 16)]
    envs: usize,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder: `metrics.jsonl`, then `policy.safetensors` and `manifest.json`.
    #[arg(long)]
    out: PathBuf,
    /// The entropy coefficient of both learners (the paper's 0.01, `1 / reward_scale`); the
    /// manifest records it.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    alpha: f64,
    /// A planner that kickstarts the searcher: it labels every searcher step with its move (none
    /// where adversaries falsify), plays a falling share of the early episodes, and the policy
    /// step imitates its labels (a searcher planner; another name is refused with the list).
    #[arg(long)]
    teacher: Option<String>,
    /// The imitation weight at the start (with `--teacher`).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    imitation: f64,
    /// Steps over which the imitation weight falls linearly to 0 (default: the whole run).
    #[arg(long)]
    imitation_steps: Option<u64>,
    /// Steps over which the share of episodes the teacher plays falls from 1 to 0.
    #[arg(long, default_value_t = 0)]
    teacher_plays: u64,
    /// Label the steps of episodes whose adversaries falsify too (by default they carry no label:
    /// the teacher believes the lies).
    #[arg(long)]
    teach_falsified: bool,
    /// A planner that kickstarts the adversary the same way (`shadow`, or `trap` with `--trap-aim`,
    /// whose observation then shows where the trap would go): it labels every adversary
    /// step with its move, plays a falling share of the early episodes' adversaries, and the
    /// adversary's policy step imitates its labels.
    #[arg(long)]
    adversary_teacher: Option<String>,
    /// The adversary's imitation weight at the start (with `--adversary-teacher`).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    adversary_imitation: f64,
    /// Steps over which the adversary's imitation weight falls linearly to 0 (default: the whole run).
    #[arg(long)]
    adversary_imitation_steps: Option<u64>,
    /// Steps over which the share of episodes whose adversaries the teacher plays falls from 1 to 0.
    #[arg(long, default_value_t = 0)]
    adversary_teacher_plays: u64,
    /// The adversary's episode ends for good when every target is found (its reward stops there),
    /// instead of as a time limit: its value then counts how long the search lasts.
    #[arg(long)]
    adversary_ends_at_flow_time: bool,
    /// A searcher's territory (its channels observation) plans its way round the agents right
    /// beside it, as frontier does, so that an agent in its way points it to a way round.
    #[arg(long)]
    plan_around: bool,
    /// An adversary's pursuit (its channels observation) leads where the trapping adversary would
    /// go (a searcher in a corridor, else the doorway worth holding) instead of to the nearest
    /// searcher.
    #[arg(long)]
    trap_aim: bool,
    /// Continue the checkpoint in `--out` (written every 10,000 steps and on Ctrl-C) instead of
    /// starting afresh; the other settings come from the checkpoint.
    #[arg(long)]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The training settings of the shared searcher: the quick preset's learner with `envs` slots.
pub fn train_config(steps: u64, envs: usize) -> TrainConfig {
    let mut cfg = TrainConfig::quick();
    cfg.total_steps = steps;
    cfg.n_envs = envs;
    cfg
}

/// Runs a subcommand.
pub fn run(cmd: &SharedCommand) -> Result<()> {
    match cmd {
        SharedCommand::Train(args) => train(args),
        SharedCommand::Evaluate(args) => evaluate::run(args),
    }
}

fn train(args: &TrainArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let found = checkpoint::read(&args.out)?;
    let mut trainer = match (found, args.resume) {
        (Some(files), true) => SharedTrainer::resume(&files).context("--resume: the checkpoint cannot be restored")?,
        (None, true) => anyhow::bail!("--resume: no checkpoint in {}", args.out.display()),
        (Some(_), false) => anyhow::bail!(
            "{} already holds a checkpoint: pass --resume to continue it, or choose another --out",
            args.out.display()
        ),
        (None, false) => fresh(args)?,
    };
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(trainer.config().total_steps) };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let Some(seconds) = drive(&mut trainer, &args.out, &bar, &crate::cmd_train::stop_flag(), args.resume)? else {
        bar.abandon_with_message("interrupted: checkpoint written; continue with --resume");
        return Ok(());
    };
    bar.finish_and_clear();
    eprintln!(
        "trained {} steps ({} episodes) in {seconds:.1}s; policy {}",
        trainer.global_step(),
        trainer.episodes(),
        args.out.join("policy.safetensors").display()
    );
    Ok(())
}

/// A new trainer of `args`' settings.
fn fresh(args: &TrainArgs) -> Result<SharedTrainer> {
    let mut cfg = train_config(args.steps, args.envs);
    cfg.sac.alpha = args.alpha;
    let dist = Distribution { plan_around: args.plan_around, trap_aim: args.trap_aim, ..Distribution::any_team() };
    let mut trainer = SharedTrainer::new(cfg, dist, args.seed)?;
    let kickstart = |teacher: &String, weight, decay_steps: Option<u64>, play_steps, falsified| Kickstart {
        teacher: teacher.clone(),
        weight,
        decay_steps: decay_steps.unwrap_or(args.steps),
        play_steps,
        falsified,
    };
    if let Some(teacher) = &args.teacher {
        let k = kickstart(teacher, args.imitation, args.imitation_steps, args.teacher_plays, args.teach_falsified);
        trainer = trainer.kickstarted(k).context("--teacher")?;
    }
    if let Some(teacher) = &args.adversary_teacher {
        let (weight, decay) = (args.adversary_imitation, args.adversary_imitation_steps);
        let k = kickstart(teacher, weight, decay, args.adversary_teacher_plays, true);
        trainer = trainer.kickstarted_adversary(k).context("--adversary-teacher")?;
    }
    if args.adversary_ends_at_flow_time {
        trainer = trainer.adversary_ends_at_flow_time()?;
    }
    Ok(trainer)
}

/// Trains `trainer` to its last step in `out`: a line of `metrics.jsonl` per episode and per
/// update (appended to when `resumed`), an atomic checkpoint every `checkpoint_interval` steps,
/// then `policy.safetensors` and `manifest.json` with the training time, which it returns (the
/// seconds of this call), and the checkpoint is removed (a buffer's worth of bytes that a finished
/// run no longer needs). When `stop` is raised first it writes a checkpoint and returns `None`;
/// [`SharedTrainer::resume`] continues it bit for bit.
pub fn drive(
    trainer: &mut SharedTrainer,
    out: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    resumed: bool,
) -> Result<Option<f64>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let metrics_path = out.join("metrics.jsonl");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(resumed)
        .truncate(!resumed)
        .open(&metrics_path)
        .with_context(|| format!("cannot write {}", metrics_path.display()))?;
    let mut metrics = std::io::BufWriter::new(file);
    let interval = trainer.config().checkpoint_interval;
    let mut next_checkpoint = trainer.global_step().checked_div(interval).map_or(u64::MAX, |k| (k + 1) * interval);
    let start = Instant::now();
    let mut recent: Vec<f64> = Vec::new();
    bar.set_position(trainer.global_step());
    while !trainer.is_done() {
        if stop.load(Ordering::SeqCst) {
            metrics.flush()?;
            checkpoint::write(out, &trainer.checkpoint()?)?;
            return Ok(None);
        }
        let report = trainer.step()?;
        for (episode, searchers, adversaries) in &report.episodes {
            let line = serde_json::json!({
                "global_step": report.global_step,
                "searchers": searchers,
                "adversaries": adversaries,
                "length": episode.length,
                "flow_time": episode.flow_time,
                "coop_return": episode.coop_return,
                "adv_return": episode.adv_return,
            });
            writeln!(metrics, "{line}")?;
            recent.push(f64::from(episode.flow_time.unwrap_or(episode.length)));
        }
        if let Some((coop, adv)) = report.losses {
            let named =
                |m: [(&str, f64); 5]| m.into_iter().map(|(k, v)| (k.to_string(), v)).collect::<BTreeMap<_, _>>();
            let line = serde_json::json!({
                "global_step": report.global_step,
                "searcher": named(coop.metrics()),
                "adversary": adv.map(|a| named(a.metrics())),
            });
            writeln!(metrics, "{line}")?;
        }
        if recent.len() >= 50 {
            bar.set_message(format!("episode length {:.0}", recent.iter().sum::<f64>() / recent.len() as f64));
            recent.clear();
        }
        bar.set_position(report.global_step);
        if report.global_step >= next_checkpoint && !trainer.is_done() {
            metrics.flush()?;
            checkpoint::write(out, &trainer.checkpoint()?)?;
            next_checkpoint += interval;
        }
    }
    metrics.flush()?;
    let (weights, mut manifest) = trainer.export(env!("CARGO_PKG_VERSION"))?;
    let seconds = start.elapsed().as_secs_f64();
    manifest.evaluation = Some(serde_json::json!({ "train_seconds": seconds }));
    checkpoint::write_atomic(&out.join("policy.safetensors"), &weights)?;
    checkpoint::write_atomic(&out.join("manifest.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    checkpoint::remove(out)?;
    Ok(Some(seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> TrainConfig {
        let mut cfg = train_config(160, 2);
        (cfg.steps_per_update, cfg.sac.batch_size, cfg.sac.buffer_size, cfg.checkpoint_interval) = (40, 32, 400, 60);
        cfg
    }

    #[test]
    fn a_stopped_run_leaves_a_checkpoint_that_resumes_to_the_same_policy_and_a_finished_one_none() {
        let dir = std::env::temp_dir().join(format!("adversar-shared-drive-{}", std::process::id()));
        let (whole, parts) = (dir.join("whole"), dir.join("parts"));
        let bar = ProgressBar::hidden();
        let mut t = SharedTrainer::new(tiny(), Distribution::any_team(), 2).unwrap();
        assert!(drive(&mut t, &whole, &bar, &AtomicBool::new(false), false).unwrap().is_some());
        assert!(checkpoint::read(&whole).unwrap().is_none(), "a finished run keeps no checkpoint");

        let mut t = SharedTrainer::new(tiny(), Distribution::any_team(), 2).unwrap();
        assert!(drive(&mut t, &parts, &bar, &AtomicBool::new(true), false).unwrap().is_none(), "stopped");
        let files = checkpoint::read(&parts).unwrap().expect("a checkpoint on stop");
        let mut t = SharedTrainer::resume(&files).unwrap();
        assert!(drive(&mut t, &parts, &bar, &AtomicBool::new(false), true).unwrap().is_some());
        let weights = |d: &Path| std::fs::read(d.join("policy.safetensors")).unwrap();
        assert_eq!(weights(&whole), weights(&parts));
        let lines = |d: &Path| std::fs::read_to_string(d.join("metrics.jsonl")).unwrap().lines().count();
        assert_eq!(lines(&whole), lines(&parts), "the resumed run appends to its metrics");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
