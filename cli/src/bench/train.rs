//! `adversar bench train`: end-to-end training speed (environment steps per second, rollouts and
//! update cycles together) of the `paper` preset, with the `quick` preset measured in the same run
//! and, with `--peer`, another trainer (the authors' code, for example) timed between the two.
//! Each preset is printed beside its products bound: the rate at which one update cycle's matrix
//! products alone, on the trainer's own team sizes, would fill all the time between cycles.
//!
//! Timing starts after the first update cycle, so the figure is the steady state: every
//! `steps_per_update` environment steps one cycle of `N_iter,c` + `N_iter,adv` updates. The
//! default 20 000 timed steps are long enough for slowdowns that build up over a run (subnormal
//! weights did, once) to show.

use std::path::PathBuf;
use std::time::Instant;

use adversar::RewardStructure;
use adversar::train::{Case, Preset, TrainConfig, Trainer};
use adversar::workload::UpdateProducts;
use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

/// Arguments of `adversar bench train`.
#[derive(Debug, Args)]
pub struct TrainBenchArgs {
    /// Map or scenario to train on.
    #[arg(long, default_value = "maps/training_room.txt")]
    scenario: PathBuf,
    /// Case study whose training scenario is used (i, ii, iii, iv).
    #[arg(long, default_value = "iv")]
    case: String,
    /// Environment steps (summed over environments) to time after the first update cycle.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Training seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Another trainer timed in the same run, between the two presets: a shell command that
    /// trains the paper's setting and prints `{"env_steps_per_s": X}` as its last JSON line.
    /// Repeat it for several.
    #[arg(long)]
    peer: Vec<String>,
}

/// A peer's rate and the paper preset's beside it.
#[derive(Debug, Serialize)]
struct PeerRow {
    command: String,
    env_steps_per_s: f64,
    paper_over_peer: f64,
}

/// One preset's measurement.
#[derive(Debug, Serialize)]
struct Row {
    preset: &'static str,
    n_envs: usize,
    batch_size: usize,
    updates_per_cycle: usize,
    timed_steps: u64,
    seconds: f64,
    env_steps_per_s: f64,
    /// Hours for the preset's `total_steps` at this speed.
    hours_for_total: f64,
    total_steps: u64,
    /// The most env-steps/s this preset could reach here if its updates took only their matrix
    /// products' time (`UpdateProducts` of the trainer's own teams, at this thread count) and
    /// nothing else cost anything: `steps_per_update` over a cycle's products.
    products_bound_env_steps_per_s: f64,
}

// The clock rule in clippy.toml is for the core; front ends own time.
#[allow(clippy::disallowed_methods)]
fn measure(preset: Preset, args: &TrainBenchArgs) -> Result<Row> {
    let base = crate::load::scenario(&args.scenario, 1, RewardStructure::Coverage)?;
    let scenario = Case::parse(&args.case)?.training(&base)?;
    let cfg = TrainConfig::preset(preset);
    let (n_envs, batch_size, total_steps) = (cfg.n_envs, cfg.sac.batch_size, cfg.total_steps);
    let updates_per_cycle = cfg.coop_updates + if scenario.adversaries().is_empty() { 0 } else { cfg.adv_updates };
    let mut trainer = Trainer::new(cfg, scenario, args.seed)?;
    let products_bound_env_steps_per_s = products_bound(&trainer)?;
    // Warm-up: fill the buffer to one batch and run the first cycle (allocations, caches).
    while trainer.step()?.losses.is_none() {}
    let start_step = trainer.global_step();
    let t0 = Instant::now();
    while trainer.global_step() - start_step < args.steps {
        trainer.step()?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let timed_steps = trainer.global_step() - start_step;
    let sps = timed_steps as f64 / seconds;
    Ok(Row {
        preset: preset.name(),
        n_envs,
        batch_size,
        updates_per_cycle,
        timed_steps,
        seconds,
        env_steps_per_s: sps,
        hours_for_total: total_steps as f64 / sps / 3600.0,
        total_steps,
        products_bound_env_steps_per_s,
    })
}

/// Env-steps/s at which one update cycle's matrix products alone, run as independent tasks on
/// every thread (the floor `bench sac` prints), take all the time between two cycles.
fn products_bound(trainer: &Trainer) -> Result<f64> {
    let cfg = trainer.config();
    let adv_shape = trainer.adversary().map(|t| &t.shape);
    let (coop, adv) = UpdateProducts::of_teams(&cfg.sac, &trainer.coop().shape, adv_shape)?;
    let floor = |p: &UpdateProducts| {
        super::sac::median_ms(|| {
            std::hint::black_box(p.run());
            Ok(())
        })
    };
    let mut cycle_ms = cfg.coop_updates as f64 * floor(&coop)?;
    if let Some(adv) = &adv {
        cycle_ms += cfg.adv_updates as f64 * floor(adv)?;
    }
    Ok(cfg.steps_per_update as f64 / (cycle_ms / 1e3))
}

/// Runs the benchmark: the paper preset, then the quick one, on the same scenario.
pub fn run(args: &TrainBenchArgs) -> Result<()> {
    let preset = |p: Preset| measure(p, args).with_context(|| format!("benchmarking the {} preset", p.name()));
    let paper = preset(Preset::Paper)?;
    let mut peers = Vec::new();
    for command in &args.peer {
        let theirs = super::peer::rate(command, "env_steps_per_s")?;
        peers.push(PeerRow {
            command: command.clone(),
            env_steps_per_s: theirs,
            paper_over_peer: paper.env_steps_per_s / theirs,
        });
    }
    let rows = [paper, preset(Preset::Quick)?];
    if args.json {
        let doc = serde_json::json!({
            "bench": "train",
            "scenario": args.scenario,
            "case": args.case,
            "threads": super::threads(),
            "results": rows,
            "peer_measured": !peers.is_empty(),
            "peers": peers,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "End-to-end training, {} case {}, {} thread(s); timed after the first update cycle",
        args.scenario.display(),
        args.case,
        super::threads()
    );
    println!(
        "{:>7}  {:>5}  {:>6}  {:>13}  {:>8}  {:>10}  {:>14}  {:>8}  {:>18}",
        "preset", "envs", "batch", "updates/cycle", "steps", "steps/s", "products bound", "of bound", "hours for total"
    );
    for r in &rows {
        println!(
            "{:>7}  {:>5}  {:>6}  {:>13}  {:>8}  {:>10.1}  {:>14.1}  {:>7.2}x  {:>10.1} ({} steps)",
            r.preset,
            r.n_envs,
            r.batch_size,
            r.updates_per_cycle,
            r.timed_steps,
            r.env_steps_per_s,
            r.products_bound_env_steps_per_s,
            r.env_steps_per_s / r.products_bound_env_steps_per_s,
            r.hours_for_total,
            r.total_steps
        );
    }
    println!(
        "(products bound: the env-steps/s at which an update cycle's matrix products alone, on {} thread(s), would take all the time; no training on this gemm and machine can be faster)",
        super::threads()
    );
    if peers.is_empty() {
        println!(
            "no peer measured: pass --peer COMMAND (printing {{\"env_steps_per_s\": X}}) to time another trainer in the same run"
        );
    }
    for p in &peers {
        println!(
            "paper preset vs `{}` in this run: {:.1} env-steps/s, ours {:.2}x",
            p.command, p.env_steps_per_s, p.paper_over_peer
        );
    }
    Ok(())
}
