//! `adversar bench env`: environment steps per second in every observation mode, and with
//! `--peer`, another environment timed in the same run (the authors' Python one, for example).

use std::path::PathBuf;
use std::time::Instant;

use adversar::{ObsMode, RewardStructure, Scenario};
use anyhow::Result;
use clap::Args;
use serde::Serialize;

/// The target speed of the native environment (steps per second, one thread).
const TARGET_STEPS_PER_S: f64 = 2_000_000.0;

/// Options of `bench env`.
#[derive(Debug, Args)]
pub struct EnvArgs {
    /// A 20x20 map with 3 start digits (2 cooperative + 1 adversary).
    #[arg(long, default_value = "maps/map_a.txt")]
    map: PathBuf,
    /// Steps per measurement.
    #[arg(long, default_value_t = 2_000_000)]
    steps: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Another environment timed in the same run, after ours in the reference mode: a shell
    /// command that steps it with random actions (3 agents, Map A's sizes) and prints
    /// `{"steps_per_s": X}` as its last JSON line. Repeat it for several.
    #[arg(long)]
    peer: Vec<String>,
}

/// A peer's rate and ours in the reference mode beside it.
#[derive(Debug, Serialize)]
struct PeerRow {
    command: String,
    steps_per_s: f64,
    ours_over_peer: f64,
}

#[derive(Debug, Serialize)]
struct Row {
    observation: &'static str,
    steps: u64,
    seconds: f64,
    steps_per_s: f64,
    meets_target: bool,
}

/// Runs the benchmark.
pub fn run(args: &EnvArgs) -> Result<()> {
    let map = crate::load::map(&args.map)?;
    let mut rows = Vec::new();
    let mut peers = Vec::new();
    for (mode, name) in [(ObsMode::Reference, "reference"), (ObsMode::Local, "local"), (ObsMode::Memory, "memory")] {
        let mut scenario = Scenario::paper("bench", map.clone(), 1, RewardStructure::Baseline)?;
        scenario.env.observation = mode;
        let seconds = time_steps(&scenario, args.steps)?;
        let sps = args.steps as f64 / seconds;
        rows.push(Row {
            observation: name,
            steps: args.steps,
            seconds,
            steps_per_s: sps,
            meets_target: sps >= TARGET_STEPS_PER_S,
        });
        if mode == ObsMode::Reference {
            for command in &args.peer {
                let theirs = super::peer::rate(command, "steps_per_s")?;
                peers.push(PeerRow { command: command.clone(), steps_per_s: theirs, ours_over_peer: sps / theirs });
            }
        }
    }
    if args.json {
        let doc =
            serde_json::json!({ "bench": "env", "results": rows, "peer_measured": !peers.is_empty(), "peers": peers });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!("bench env: {} ({} agents), single thread, random actions", args.map.display(), map.starts().len());
    println!("{:<10} {:>14} {:>12}  target 2,000,000/s", "obs", "env-steps/s", "seconds");
    for r in &rows {
        println!(
            "{:<10} {:>14.0} {:>12.3}  {}",
            r.observation,
            r.steps_per_s,
            r.seconds,
            if r.meets_target { "met" } else { "NOT met" }
        );
    }
    if peers.is_empty() {
        println!(
            "no peer measured: pass --peer COMMAND (printing {{\"steps_per_s\": X}}) to time another environment in the same run"
        );
    }
    for p in &peers {
        println!(
            "reference mode vs `{}` in this run: {:.0} env-steps/s, ours {:.0}x",
            p.command, p.steps_per_s, p.ours_over_peer
        );
    }
    let sps = |name: &str| rows.iter().find(|r| r.observation == name).map_or(f64::NAN, |r| r.steps_per_s);
    // The memory observation's budget: at most 2x the cost of the local one, same run.
    let slowdown = sps("local") / sps("memory");
    println!(
        "memory vs local: {slowdown:.2}x slower in this run (budget 2x: {})",
        if slowdown <= 2.0 { "met" } else { "NOT met" }
    );
    Ok(())
}

/// Seconds for `workload::random_steps`: one environment, `steps` uniform random actions.
fn time_steps(scenario: &Scenario, steps: u64) -> Result<f64> {
    let start = Instant::now();
    std::hint::black_box(adversar::workload::random_steps(scenario, steps)?);
    Ok(start.elapsed().as_secs_f64())
}
