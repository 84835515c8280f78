//! `adversar train`: Algorithm 1 with a progress bar, CleanRL-style metrics, atomic checkpoints at
//! intervals and on Ctrl-C, `--resume`, and final weights as safetensors plus a JSON manifest.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use adversar::train::{Case, Preset, TrainConfig, Trainer};
use adversar::{ObsMode, RewardStructure};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint;
use crate::drive::{Clock, Driven};
use crate::metrics::{Metrics, MetricsFormat};

/// Options of `adversar train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Scenario file (`.toml`/`.json`) or map file (`.txt`, paper settings).
    #[arg(long)]
    scenario: PathBuf,
    /// Settings preset.
    #[arg(long, value_enum, default_value_t = PresetArg::Quick)]
    preset: PresetArg,
    /// Train one of the paper's case studies on this map (i, ii, iii, iv).
    #[arg(long)]
    case: Option<String>,
    /// Environment steps (summed over environments); defaults to the preset's.
    #[arg(long)]
    steps: Option<u64>,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory for metrics, checkpoints and the final policy.
    #[arg(long, default_value = "runs/train")]
    out: PathBuf,
    /// Continue from the last checkpoint in `--out`.
    #[arg(long)]
    resume: bool,
    /// What the agents observe, instead of the scenario's: the paper's `reference`, `local` (own
    /// visits) or `memory` (the team's visits and where the unvisited cells lie).
    #[arg(long, value_enum)]
    observation: Option<ObservationArg>,
    /// Adversaries among the last start digits when `--scenario` is a map and no case is given.
    #[arg(long, default_value_t = 0)]
    adversaries: usize,
    /// Metrics format.
    #[arg(long, value_enum, default_value_t = MetricsFormat::Jsonl)]
    metrics: MetricsFormat,
    /// No progress bar (for logs and tests).
    #[arg(long)]
    quiet: bool,
}

/// Which preset, as a command-line value (`train` and `reproduce`).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PresetArg {
    /// The reference defaults.
    Paper,
    /// Small and fast.
    Quick,
}

impl From<PresetArg> for Preset {
    fn from(p: PresetArg) -> Self {
        match p {
            PresetArg::Paper => Preset::Paper,
            PresetArg::Quick => Preset::Quick,
        }
    }
}

/// The observation of the case policies, as `--observation` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObservationArg {
    /// SPEC 1.7: walls, board, own position, nearby agents (the paper's; no memory).
    Reference,
    /// An egocentric window of walls and the agent's own visits, board, nearby agents.
    Local,
    /// The team's memory: a window of walls and the team's visits, the moves towards the nearest
    /// unvisited cell and the share of unvisited cells per direction, board, nearby agents.
    Memory,
    /// The same length for any team: windows of walls, of told and trusted visits and of the other
    /// agents, the two memory summaries, the board shares.
    Channels,
}

impl From<ObservationArg> for ObsMode {
    fn from(o: ObservationArg) -> Self {
        match o {
            ObservationArg::Reference => ObsMode::Reference,
            ObservationArg::Local => ObsMode::Local,
            ObservationArg::Memory => ObsMode::Memory,
            ObservationArg::Channels => ObsMode::Channels,
        }
    }
}

/// Runs training.
pub fn run(args: &TrainArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut trainer = if args.resume {
        let files = checkpoint::read(&args.out)?
            .with_context(|| format!("--resume: no checkpoint in {}", args.out.display()))?;
        let t = Trainer::resume(&files).context("--resume: the checkpoint cannot be restored")?;
        eprintln!("resuming from step {}", t.global_step());
        t
    } else {
        if checkpoint::read(&args.out)?.is_some() {
            bail!(
                "{} already holds a checkpoint: pass --resume to continue it, or choose another --out",
                args.out.display()
            );
        }
        let mut scenario = crate::load::scenario(&args.scenario, args.adversaries, RewardStructure::Coverage)?;
        if let Some(observation) = args.observation {
            scenario.env.observation = observation.into();
        }
        if let Some(case) = &args.case {
            scenario = Case::parse(case)?.training(&scenario)?;
        }
        let mut cfg = TrainConfig::preset(args.preset.into());
        if let Some(steps) = args.steps {
            cfg.total_steps = steps;
        }
        Trainer::new(cfg, scenario, args.seed)?
    };
    let case = args.case.as_deref().map(Case::parse).transpose()?;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(trainer.config().total_steps) };
    let run = Run { out: &args.out, metrics: args.metrics, resume: args.resume, snapshots: &[], case, bar: &bar };
    let start = Instant::now();
    if drive(&mut trainer, &run, &stop_flag())? == Outcome::Interrupted {
        return Ok(());
    }
    eprintln!(
        "trained {} steps in {:.1}s; policy {} + manifest.json",
        trainer.global_step(),
        start.elapsed().as_secs_f64(),
        args.out.join("policy.safetensors").display()
    );
    Ok(())
}

/// Where and how [`drive`] runs: the output folder, the metrics format, policy snapshots, the bar.
pub struct Run<'a> {
    /// Output folder: metrics, `checkpoint/`, `snapshots/`, the final policy.
    pub out: &'a Path,
    /// Metrics format.
    pub metrics: MetricsFormat,
    /// Append to the metrics file (the run continues from a checkpoint).
    pub resume: bool,
    /// Global steps at which to save the policy as `snapshots/step_<n>/` (figures of training stages).
    pub snapshots: &'a [u64],
    /// The case study, recorded in the manifests.
    pub case: Option<Case>,
    /// The progress bar to drive (hidden for quiet runs).
    pub bar: &'a ProgressBar,
}

pub use crate::drive::Outcome;

/// The process-wide Ctrl-C flag (the handler is installed once, on first use).
pub fn stop_flag() -> Arc<AtomicBool> {
    static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    STOP.get_or_init(|| {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        // A second Ctrl-C while the checkpoint is written falls through to the default handler.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
        stop
    })
    .clone()
}

/// The case studies' trainer as the one loop drives it, with what its progress line shows.
struct CaseRun<'a> {
    trainer: &'a mut Trainer,
    last_return: f32,
    last_flow: Option<u32>,
}

impl Driven for CaseRun<'_> {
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

    fn step(&mut self, metrics: &mut Metrics, clock: &Clock) -> Result<Option<String>> {
        let report = self.trainer.step()?;
        let step = report.global_step;
        for ep in &report.episodes {
            self.last_return = ep.coop_return;
            self.last_flow = ep.flow_time;
            metrics.episode(step, ep)?;
            metrics.write(step, "charts/head", ep.head as f64)?;
        }
        if let Some((coop, adv)) = &report.losses {
            metrics.losses(step, coop, adv.as_ref())?;
            metrics.write(step, "charts/beta", f64::from(report.beta))?;
            metrics.write(step, "charts/SPS", clock.sps(step))?;
        }
        Ok(Some(format!(
            "return {:.1}  flow {}  head {}",
            self.last_return,
            self.last_flow.map_or("-".into(), |f| f.to_string()),
            self.trainer.head()
        )))
    }
}

/// Trains until done or interrupted: metrics, atomic checkpoints at intervals and on Ctrl-C, policy
/// snapshots, and at the end the policy and its manifest.
pub fn drive(trainer: &mut Trainer, run: &Run<'_>, stop: &AtomicBool) -> Result<Outcome> {
    let metrics_path = run.out.join(match run.metrics {
        MetricsFormat::Jsonl => "metrics.jsonl",
        MetricsFormat::Csv => "metrics.csv",
    });
    let mut metrics = Metrics::open(&metrics_path, run.metrics, run.resume)?;
    let bar = run.bar;
    bar.set_length(trainer.config().total_steps);
    bar.set_style(
        ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut case = CaseRun { trainer, last_return: f32::NAN, last_flow: None };
    let snapshots = |case: &mut CaseRun<'_>, _: u64, _: &mut Metrics, _: &ProgressBar| -> Result<()> {
        let step = case.trainer.global_step();
        for &at in run.snapshots {
            let dir = snapshot_dir(run.out, at);
            if step >= at && !dir.join("manifest.json").is_file() {
                std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
                save_policy(case.trainer, &dir, run.case)?;
            }
        }
        Ok(())
    };
    let (outcome, _) = crate::drive::drive(&mut case, run.out, &mut metrics, bar, stop, snapshots)?;
    if outcome == Outcome::Interrupted {
        return Ok(outcome);
    }
    checkpoint::write(run.out, &trainer.checkpoint()?)?;
    save_policy(trainer, run.out, run.case)?;
    bar.finish_with_message(format!("done: policy in {}", run.out.display()));
    Ok(Outcome::Finished)
}

/// The folder of the policy snapshot taken at global step `at`.
pub fn snapshot_dir(out: &Path, at: u64) -> PathBuf {
    out.join("snapshots").join(format!("step_{at}"))
}

/// Writes the trainer's policy as `dir/policy.safetensors` and `dir/manifest.json` (atomically).
pub fn save_policy(trainer: &Trainer, dir: &Path, case: Option<Case>) -> Result<()> {
    let (weights, mut manifest) = trainer.export(env!("CARGO_PKG_VERSION"))?;
    manifest.case = case.map(|c| c.name().to_owned());
    checkpoint::write_atomic(&dir.join("policy.safetensors"), &weights)?;
    checkpoint::write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())
}
