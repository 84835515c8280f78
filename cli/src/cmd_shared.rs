//! `adversar shared`: the shared searcher, one network for any team, trained over the distribution
//! of maps, teams, radii and falsification (`shared train`), and its table on held-out sets beside
//! the classical planners and the oracle (`shared evaluate`, in `cmd_shared/evaluate.rs`, on the
//! core's held-out grid, `experiment::held_out`, run on every core by `cmd_shared/grid.rs`, which
//! `reproduce` plays too).

pub(crate) mod evaluate;
pub(crate) mod grid;
pub(crate) mod validation;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use adversar::train::{Kickstart, PolicyManifest, SharedRecipe, SharedTrainer};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint;
use crate::drive::{Clock, Driven, Outcome};
use crate::metrics::{Metrics, MetricsFormat};
use validation::Validator;

/// The `shared` subcommands.
#[derive(Debug, Subcommand)]
pub enum SharedCommand {
    /// Train one searcher network and one adversary network over the any-team distribution.
    Train(TrainArgs),
    /// Evaluate shared policies on held-out sets beside every planner of the grid and the oracle:
    /// results.json and RESULTS.md.
    Evaluate(evaluate::EvaluateArgs),
}

/// Which recipe `shared train` starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RecipeArg {
    /// `pretrained/shared`'s: alpha 0.1, 16 slots, frontier teaching the searcher and the trap
    /// teaching the adversary (whose pursuit shows where the trap would go), 100,000 steps.
    Shipped,
    /// The learner alone: the quick preset's settings (alpha 0.01), no teacher, 200,000 steps.
    Bare,
}

/// `adversar shared train`: a recipe, and any of its settings changed by a flag.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// The recipe the other flags change.
    #[arg(long, value_enum, default_value_t = RecipeArg::Shipped)]
    recipe: RecipeArg,
    /// Environment steps, summed over the slots (default: the recipe's).
    #[arg(long)]
    steps: Option<u64>,
    /// Environment slots stepped together (default: the recipe's, 16).
    #[arg(long)]
    envs: Option<usize>,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder: `metrics.jsonl`, then `policy.safetensors` and `manifest.json`.
    #[arg(long)]
    out: PathBuf,
    /// The entropy coefficient of both learners (default: the recipe's); the manifest records it.
    #[arg(long, allow_negative_numbers = true)]
    alpha: Option<f64>,
    /// A planner that kickstarts the searcher, or `none`: it labels every searcher step with its
    /// move (none where adversaries falsify), plays a falling share of the early episodes, and the
    /// policy step imitates its labels (a searcher planner; another name is refused with the list).
    #[arg(long)]
    teacher: Option<String>,
    /// The imitation weight at the start.
    #[arg(long, allow_negative_numbers = true)]
    imitation: Option<f64>,
    /// Steps over which the imitation weight falls linearly to 0.
    #[arg(long)]
    imitation_steps: Option<u64>,
    /// Steps over which the share of episodes the teacher plays falls from 1 to 0.
    #[arg(long)]
    teacher_plays: Option<u64>,
    /// Label the steps of episodes whose adversaries falsify too (by default they carry no label:
    /// the teacher believes the lies).
    #[arg(long)]
    teach_falsified: bool,
    /// A planner that kickstarts the adversary the same way, or `none` (`shadow`, or `trap`, whose
    /// aim the adversary's observation then shows): it labels every adversary step with its move,
    /// plays a falling share of the early episodes' adversaries, and the adversary's policy step
    /// imitates its labels.
    #[arg(long)]
    adversary_teacher: Option<String>,
    /// The adversary's imitation weight at the start.
    #[arg(long, allow_negative_numbers = true)]
    adversary_imitation: Option<f64>,
    /// Steps over which the adversary's imitation weight falls linearly to 0.
    #[arg(long)]
    adversary_imitation_steps: Option<u64>,
    /// Steps over which the share of episodes whose adversaries the teacher plays falls from 1 to 0.
    #[arg(long)]
    adversary_teacher_plays: Option<u64>,
    /// The adversary's episode ends for good when every target is found (its reward stops there),
    /// instead of as a time limit: its value then counts how long the search lasts.
    #[arg(long)]
    adversary_ends_at_flow_time: bool,
    /// Every searcher step costs this much of its reward, and a searcher's episode ends for good at
    /// the flow time: its return then counts the steps until every target is found, beside the
    /// coverage it earns (by default the coverage alone, bootstrapped through the flow time).
    #[arg(long)]
    searcher_step_cost: Option<f32>,
    /// A searcher's territory (its channels observation) plans its way round the agents right
    /// beside it, as frontier does, so that an agent in its way points it to a way round.
    #[arg(long)]
    plan_around: bool,
    /// An adversary's pursuit (its channels observation) leads where the trapping adversary would
    /// go (a searcher in a corridor, else the doorway worth holding) instead of to the nearest
    /// searcher (the shipped recipe has it).
    #[arg(long)]
    trap_aim: bool,
    /// The critic's target leaves out the next state's entropy bonus (a known repair of discrete
    /// SAC whose values keep growing; the paper keeps it).
    #[arg(long)]
    no_critic_entropy: bool,
    /// Learn alpha (from `--alpha`) so that the policies' mean entropy tends to this share of
    /// ln |A|, instead of fixing it (a known repair of discrete SAC; the paper fixes it).
    #[arg(long)]
    target_entropy: Option<f64>,
    /// Environment steps between two validations on the validation set (default: the recipe's,
    /// 10,000); the networks best there ship, the last ones go to `last/`. 0: no validation.
    #[arg(long)]
    validate_every: Option<u64>,
    /// Continue the checkpoint in `--out` (written every 10,000 steps and on Ctrl-C) instead of
    /// starting afresh; the other settings come from the checkpoint.
    #[arg(long)]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The steps `shared train --recipe bare` trains for.
const BARE_STEPS: u64 = 200_000;

impl TrainArgs {
    /// The recipe the flags ask for: the chosen one, each given flag changing its setting.
    fn recipe(&self) -> SharedRecipe {
        let mut recipe = match self.recipe {
            RecipeArg::Shipped => SharedRecipe::shipped(self.steps.unwrap_or(SharedRecipe::SHIPPED_STEPS)),
            RecipeArg::Bare => SharedRecipe::bare(self.steps.unwrap_or(BARE_STEPS), SharedRecipe::SLOTS),
        };
        let steps = recipe.train.total_steps;
        if let Some(envs) = self.envs {
            recipe.train.n_envs = envs;
        }
        if let Some(alpha) = self.alpha {
            recipe.train.sac.alpha = alpha;
        }
        recipe.train.sac.critic_entropy &= !self.no_critic_entropy;
        if self.target_entropy.is_some() {
            recipe.train.sac.target_entropy = self.target_entropy;
        }
        if let Some(every) = self.validate_every {
            recipe.validate_every = every;
        }
        recipe.distribution.plan_around |= self.plan_around;
        recipe.distribution.trap_aim |= self.trap_aim;
        let side = |kickstart: &mut Option<Kickstart>, teacher: &Option<String>, settings: Settings| {
            match teacher.as_deref() {
                Some("none") => *kickstart = None,
                Some(name) => {
                    let fresh = Kickstart {
                        teacher: name.to_owned(),
                        weight: 1.0,
                        decay_steps: steps,
                        play_steps: 0,
                        falsified: settings.falsified_by_default,
                    };
                    kickstart.get_or_insert(fresh).teacher = name.to_owned();
                }
                None => {}
            }
            if let Some(k) = kickstart {
                k.weight = settings.weight.unwrap_or(k.weight);
                k.decay_steps = settings.decay_steps.unwrap_or(k.decay_steps);
                k.play_steps = settings.play_steps.unwrap_or(k.play_steps);
                k.falsified |= settings.falsified;
            }
        };
        side(
            &mut recipe.kickstart,
            &self.teacher,
            Settings {
                weight: self.imitation,
                decay_steps: self.imitation_steps,
                play_steps: self.teacher_plays,
                falsified: self.teach_falsified,
                falsified_by_default: false,
            },
        );
        side(
            &mut recipe.adversary_kickstart,
            &self.adversary_teacher,
            Settings {
                weight: self.adversary_imitation,
                decay_steps: self.adversary_imitation_steps,
                play_steps: self.adversary_teacher_plays,
                falsified: false,
                falsified_by_default: true,
            },
        );
        recipe
    }
}

/// A side's kickstart settings given on the command line.
struct Settings {
    weight: Option<f64>,
    decay_steps: Option<u64>,
    play_steps: Option<u64>,
    falsified: bool,
    /// Whether a teacher named here labels falsified episodes (the adversary's, which does not
    /// read the board).
    falsified_by_default: bool,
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
    let recipe = args.recipe();
    let found = checkpoint::read(&args.out)?;
    let mut trainer = match (found, args.resume) {
        (Some(files), true) => SharedTrainer::resume(&files).context("--resume: the checkpoint cannot be restored")?,
        (None, true) => anyhow::bail!("--resume: no checkpoint in {}", args.out.display()),
        (Some(_), false) => anyhow::bail!(
            "{} already holds a checkpoint: pass --resume to continue it, or choose another --out",
            args.out.display()
        ),
        (None, false) => fresh(args, &recipe)?,
    };
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(trainer.config().total_steps) };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let every = recipe.validate_every;
    let Some(seconds) = drive(&mut trainer, &args.out, &bar, &crate::cmd_train::stop_flag(), args.resume, every)?
    else {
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

/// A new trainer of `recipe`, with `args`' settings that are not the recipe's; a refused teacher
/// is named by its flag.
fn fresh(args: &TrainArgs, recipe: &SharedRecipe) -> Result<SharedTrainer> {
    let mut trainer = SharedTrainer::new(recipe.train.clone(), recipe.distribution.clone(), args.seed)?;
    if let Some(k) = &recipe.kickstart {
        trainer = trainer.kickstarted(k.clone()).context("--teacher")?;
    }
    if let Some(k) = &recipe.adversary_kickstart {
        trainer = trainer.kickstarted_adversary(k.clone()).context("--adversary-teacher")?;
    }
    if args.adversary_ends_at_flow_time {
        trainer = trainer.adversary_ends_at_flow_time()?;
    }
    if let Some(cost) = args.searcher_step_cost {
        trainer = trainer.searcher_step_cost(cost).context("--searcher-step-cost")?;
    }
    Ok(trainer)
}

/// Trains `trainer` to its last step in `out`: `metrics.jsonl` in the one schema of
/// `crate::metrics` (appended to when `resumed`), a validation every `validate_every` steps (none
/// for 0) with its curve in `validation.svg`, an atomic checkpoint every `checkpoint_interval`
/// steps, then `policy.safetensors` and `manifest.json`: the networks best on validation when it
/// ran (the last ones go to `last/`), else the last. It returns the training time of this call in
/// seconds, and the checkpoint is removed (a buffer's worth of bytes that a finished run no longer
/// needs). When `stop` is raised first it writes a checkpoint and returns `None`;
/// [`SharedTrainer::resume`] continues it bit for bit (validation draws nothing from the trainer).
pub fn drive(
    trainer: &mut SharedTrainer,
    out: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    resumed: bool,
    validate_every: u64,
) -> Result<Option<f64>> {
    drive_validated(trainer, out, bar, stop, resumed, Validator::new(out, validate_every, resumed)?)
}

/// The shared trainer as the one loop drives it, with the recent episodes its progress line shows.
struct SharedRun<'a> {
    trainer: &'a mut SharedTrainer,
    recent: Vec<f64>,
}

impl Driven for SharedRun<'_> {
    fn global_step(&self) -> u64 {
        self.trainer.global_step()
    }

    fn is_done(&self) -> bool {
        self.trainer.is_done()
    }

    fn checkpoint_interval(&self) -> u64 {
        self.trainer.config().checkpoint_interval
    }

    fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>> {
        Ok(self.trainer.checkpoint()?)
    }

    fn step(&mut self, metrics: &mut Metrics, _: &Clock) -> Result<Option<String>> {
        let report = self.trainer.step()?;
        let step = report.global_step;
        for (episode, searchers, adversaries) in &report.episodes {
            metrics.episode(step, episode)?;
            metrics.write(step, "charts/searchers", *searchers as f64)?;
            metrics.write(step, "charts/adversaries", *adversaries as f64)?;
            self.recent.push(f64::from(episode.flow_time.unwrap_or(episode.length)));
        }
        if let Some((coop, adv)) = report.losses {
            metrics.losses(step, &coop, adv.as_ref())?;
        }
        if self.recent.len() < 50 {
            return Ok(None);
        }
        let mean = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
        self.recent.clear();
        Ok(Some(format!("episode length {mean:.0}")))
    }
}

/// [`drive`] with `validator`.
fn drive_validated(
    trainer: &mut SharedTrainer,
    out: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    resumed: bool,
    mut validator: Validator,
) -> Result<Option<f64>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut metrics = Metrics::open(&out.join("metrics.jsonl"), MetricsFormat::Jsonl, resumed)?;
    let mut run = SharedRun { trainer, recent: Vec::new() };
    let validations = |run: &mut SharedRun<'_>, before: u64, metrics: &mut Metrics, bar: &ProgressBar| -> Result<()> {
        let step = run.trainer.global_step();
        if validator.due(before, step) && !run.trainer.is_done() {
            let v = validator.validate(run.trainer, metrics)?;
            bar.println(format!("step {step}: validation flow time {:.1}", v.flow_time));
        }
        Ok(())
    };
    let (outcome, clock) = crate::drive::drive(&mut run, out, &mut metrics, bar, stop, validations)?;
    if outcome == Outcome::Interrupted {
        return Ok(None);
    }
    let last = if validator.best().is_some() { Some(validator.validate(trainer, &mut metrics)?) } else { None };
    metrics.flush()?;
    let seconds = clock.seconds();
    let (weights, manifest) = trainer.export(env!("CARGO_PKG_VERSION"))?;
    match (validator.best(), last) {
        (Some((best_dir, flow, at)), Some(last)) if at != trainer.global_step() => {
            // An earlier step was better: it ships, the last networks stay beside it.
            let step = trainer.global_step();
            validation::write_policy(
                &out.join("last"),
                &weights,
                manifest,
                Some((last.flow_time, step)),
                Some(seconds),
            )?;
            let best: PolicyManifest = serde_json::from_slice(&std::fs::read(best_dir.join("manifest.json"))?)?;
            let best_weights = std::fs::read(best_dir.join("policy.safetensors"))?;
            validation::write_policy(out, &best_weights, best, Some((flow, at)), Some(seconds))?;
        }
        (best, _) => {
            let v = best.map(|(_, flow, at)| (flow, at));
            validation::write_policy(out, &weights, manifest, v, Some(seconds))?;
        }
    }
    let _ = std::fs::remove_dir_all(out.join("best"));
    validation::draw(out)?;
    checkpoint::remove(out)?;
    Ok(Some(seconds))
}

#[cfg(test)]
mod tests {
    use adversar::train::{Distribution, TrainConfig};

    use super::*;

    /// `shared train`'s flags over a bare command line.
    fn parsed(flags: &[&str]) -> TrainArgs {
        #[derive(clap::Parser)]
        struct Line {
            #[command(flatten)]
            args: TrainArgs,
        }
        let line = ["shared-train", "--out", "o"].iter().chain(flags);
        <Line as clap::Parser>::try_parse_from(line).unwrap().args
    }

    #[test]
    fn shared_train_with_no_flags_trains_the_shipped_recipe_and_each_flag_changes_one_setting() {
        assert_eq!(parsed(&[]).recipe(), SharedRecipe::shipped(SharedRecipe::SHIPPED_STEPS));
        let plan = crate::reproduce::plan::SharedPlan::new(500, crate::reproduce::plan::SharedGrid::Small, 300);
        assert_eq!(plan.recipe(), SharedRecipe::shipped(500), "reproduce trains the same recipe");
        assert_eq!(parsed(&["--recipe", "bare"]).recipe(), SharedRecipe::bare(BARE_STEPS, SharedRecipe::SLOTS));
        let changed =
            parsed(&["--alpha", "0.2", "--teacher", "lure", "--teacher-plays", "7", "--adversary-teacher", "none"]);
        let recipe = changed.recipe();
        let k = recipe.kickstart.unwrap();
        assert_eq!((recipe.train.sac.alpha, k.teacher.as_str(), k.play_steps, k.weight), (0.2, "lure", 7, 1.0));
        assert!(recipe.adversary_kickstart.is_none());
        let repaired = parsed(&["--no-critic-entropy", "--target-entropy", "0.5"]).recipe().train.sac;
        assert!(!repaired.critic_entropy && repaired.target_entropy == Some(0.5));
        let taught = parsed(&["--recipe", "bare", "--teacher", "frontier", "--steps", "900"]).recipe();
        assert_eq!(
            taught.kickstart.unwrap().decay_steps,
            900,
            "a teacher added to the bare recipe decays over the run"
        );
    }

    fn tiny() -> TrainConfig {
        let mut cfg = SharedRecipe::bare(160, 2).train;
        (cfg.steps_per_update, cfg.sac.batch_size, cfg.sac.buffer_size, cfg.checkpoint_interval) = (40, 32, 400, 60);
        cfg
    }

    #[test]
    fn a_validated_run_logs_its_curve_in_the_one_schema_and_ships_the_networks_best_on_validation() {
        let out = std::env::temp_dir().join(format!("adversar-shared-validated-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut t = SharedTrainer::new(tiny(), Distribution::any_team(), 4).unwrap();
        // A tenth of the validation set, every family and opposition still in it.
        let cells = adversar::experiment::validation::cells().unwrap().into_iter().step_by(10).collect();
        let validator = Validator::on(cells, &out, 80, false);
        let stop = AtomicBool::new(false);
        assert!(drive_validated(&mut t, &out, &ProgressBar::hidden(), &stop, false, validator).unwrap().is_some());
        let lines: Vec<serde_json::Value> = std::fs::read_to_string(out.join("metrics.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        for line in &lines {
            let keys: Vec<&String> = line.as_object().unwrap().keys().collect();
            assert_eq!(keys, ["global_step", "name", "value"], "{line}");
        }
        let curve: Vec<(u64, f64)> = lines
            .iter()
            .filter(|l| l["name"] == "eval/flow_time")
            .map(|l| (l["global_step"].as_u64().unwrap(), l["value"].as_f64().unwrap()))
            .collect();
        assert_eq!(
            curve.iter().map(|c| c.0).collect::<Vec<_>>(),
            [80, 160],
            "a validation every 80 steps and at the end"
        );
        for family in adversar::map::Family::ALL {
            let name = format!("eval/flow_time/{}", family.name());
            assert_eq!(lines.iter().filter(|l| l["name"] == name.as_str()).count(), 2, "{name}");
        }
        let (best_step, best) = curve.iter().copied().fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
        let shipped = &manifest["evaluation"]["validation"];
        assert_eq!((shipped["global_step"].as_u64(), shipped["flow_time"].as_f64()), (Some(best_step), Some(best)));
        assert_eq!(out.join("last").is_dir(), best_step != 160, "the last networks beside the best ones");
        assert!(out.join("validation.svg").is_file() && !out.join("best").exists());
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_stopped_run_leaves_a_checkpoint_that_resumes_to_the_same_policy_and_a_finished_one_none() {
        let dir = std::env::temp_dir().join(format!("adversar-shared-drive-{}", std::process::id()));
        let (whole, parts) = (dir.join("whole"), dir.join("parts"));
        let bar = ProgressBar::hidden();
        let mut t = SharedTrainer::new(tiny(), Distribution::any_team(), 2).unwrap();
        assert!(drive(&mut t, &whole, &bar, &AtomicBool::new(false), false, 0).unwrap().is_some());
        assert!(checkpoint::read(&whole).unwrap().is_none(), "a finished run keeps no checkpoint");

        let mut t = SharedTrainer::new(tiny(), Distribution::any_team(), 2).unwrap();
        assert!(drive(&mut t, &parts, &bar, &AtomicBool::new(true), false, 0).unwrap().is_none(), "stopped");
        let files = checkpoint::read(&parts).unwrap().expect("a checkpoint on stop");
        let mut t = SharedTrainer::resume(&files).unwrap();
        assert!(drive(&mut t, &parts, &bar, &AtomicBool::new(false), true, 0).unwrap().is_some());
        let weights = |d: &Path| std::fs::read(d.join("policy.safetensors")).unwrap();
        assert_eq!(weights(&whole), weights(&parts));
        let lines = |d: &Path| std::fs::read_to_string(d.join("metrics.jsonl")).unwrap().lines().count();
        assert_eq!(lines(&whole), lines(&parts), "the resumed run appends to its metrics");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
