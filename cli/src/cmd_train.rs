//! `adversar train`: Algorithm 1 with a progress bar, CleanRL-style metrics, atomic checkpoints at
//! intervals and on Ctrl-C, `--resume`, and final weights as safetensors plus a JSON manifest.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use adversar::RewardStructure;
use adversar::train::{Case, Preset, TrainConfig, Trainer};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint;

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

/// Which preset.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum PresetArg {
    Paper,
    Quick,
}

/// How metrics are written.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum MetricsFormat {
    Jsonl,
    Csv,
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
        if let Some(case) = &args.case {
            scenario = Case::parse(case)?.training(&scenario)?;
        }
        let mut cfg = TrainConfig::preset(match args.preset {
            PresetArg::Paper => Preset::Paper,
            PresetArg::Quick => Preset::Quick,
        });
        if let Some(steps) = args.steps {
            cfg.total_steps = steps;
        }
        Trainer::new(cfg, scenario, args.seed)?
    };
    let metrics_path = args.out.join(match args.metrics {
        MetricsFormat::Jsonl => "metrics.jsonl",
        MetricsFormat::Csv => "metrics.csv",
    });
    let mut metrics = Metrics::open(&metrics_path, args.metrics, args.resume)?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C while the checkpoint is written falls through to the default handler.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let total = trainer.config().total_steps;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(total) };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.global_step());
    let interval = trainer.config().checkpoint_interval;
    let mut next_checkpoint = trainer.global_step().checked_div(interval).map_or(u64::MAX, |k| (k + 1) * interval);
    let start = Instant::now();
    let start_step = trainer.global_step();
    let (mut last_return, mut last_flow) = (f32::NAN, None);
    while !trainer.is_done() {
        if stop.load(Ordering::SeqCst) {
            checkpoint::write(&args.out, &trainer.checkpoint()?)?;
            bar.abandon_with_message("interrupted: checkpoint written; continue with --resume");
            return Ok(());
        }
        let report = match trainer.step() {
            Ok(r) => r,
            Err(e) => {
                bar.abandon();
                return Err(e).context("training stopped; the last checkpoint is intact");
            }
        };
        let step = report.global_step;
        for ep in &report.episodes {
            last_return = ep.coop_return;
            last_flow = ep.flow_time;
            metrics.write(step, "charts/episodic_return", f64::from(ep.coop_return))?;
            metrics.write(step, "charts/adversary_return", f64::from(ep.adv_return))?;
            metrics.write(step, "charts/episodic_length", f64::from(ep.length))?;
            if let Some(f) = ep.flow_time {
                metrics.write(step, "charts/flow_time", f64::from(f))?;
            }
            metrics.write(step, "charts/head", ep.head as f64)?;
        }
        if let Some((coop, adv)) = &report.losses {
            for (name, v) in coop.metrics() {
                metrics.write(step, name, v)?;
            }
            if let Some(adv) = adv {
                for (name, v) in adv.metrics() {
                    metrics.write(step, &name.replace("losses/", "losses/adv_"), v)?;
                }
            }
            metrics.write(step, "charts/beta", f64::from(report.beta))?;
            let sps = (step - start_step) as f64 / start.elapsed().as_secs_f64().max(1e-9);
            metrics.write(step, "charts/SPS", sps)?;
        }
        bar.set_position(step);
        bar.set_message(format!(
            "return {last_return:.1}  flow {}  head {}",
            last_flow.map_or("-".into(), |f| f.to_string()),
            trainer.head()
        ));
        if step >= next_checkpoint {
            checkpoint::write(&args.out, &trainer.checkpoint()?)?;
            next_checkpoint += interval;
        }
    }
    metrics.flush()?;
    checkpoint::write(&args.out, &trainer.checkpoint()?)?;
    let (weights, mut manifest) = trainer.export(env!("CARGO_PKG_VERSION"))?;
    if let Some(case) = &args.case {
        manifest.case = Some(Case::parse(case)?.name().to_owned());
    }
    checkpoint::write_atomic(&args.out.join("policy.safetensors"), &weights)?;
    checkpoint::write_atomic(&args.out.join("manifest.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    bar.finish_with_message(format!("done: policy in {}", args.out.display()));
    eprintln!(
        "trained {} steps in {:.1}s; policy {} + manifest.json",
        trainer.global_step(),
        start.elapsed().as_secs_f64(),
        args.out.join("policy.safetensors").display()
    );
    Ok(())
}

/// A metrics file: one JSON object or CSV row per value.
struct Metrics {
    out: BufWriter<File>,
    format: MetricsFormat,
}

impl Metrics {
    fn open(path: &Path, format: MetricsFormat, append: bool) -> Result<Self> {
        let exists = path.exists();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        let mut out = BufWriter::new(file);
        if matches!(format, MetricsFormat::Csv) && !(append && exists) {
            writeln!(out, "global_step,name,value")?;
        }
        Ok(Self { out, format })
    }

    fn write(&mut self, step: u64, name: &str, value: f64) -> Result<()> {
        match self.format {
            MetricsFormat::Jsonl => {
                writeln!(self.out, "{}", serde_json::json!({"global_step": step, "name": name, "value": value}))?
            }
            MetricsFormat::Csv => writeln!(self.out, "{step},{name},{value}")?,
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        self.out.flush()?;
        Ok(())
    }
}
