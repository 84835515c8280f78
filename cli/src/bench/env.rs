//! `adversar bench env`: environment steps per second against the authors' Python environment.

use std::path::PathBuf;
use std::time::Instant;

use adversar::{ObsMode, RewardStructure, Scenario};
use anyhow::Result;
use clap::Args;
use serde::Serialize;

/// The authors' Python environment on this machine kind: 3 agents, in-process, random actions.
const REFERENCE_STEPS_PER_S: f64 = 1455.0;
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
}

#[derive(Debug, Serialize)]
struct Row {
    observation: &'static str,
    steps: u64,
    seconds: f64,
    steps_per_s: f64,
    ratio_to_reference: f64,
    meets_target: bool,
}

/// Runs the benchmark.
pub fn run(args: &EnvArgs) -> Result<()> {
    let map = crate::load::map(&args.map)?;
    let mut rows = Vec::new();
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
            ratio_to_reference: sps / REFERENCE_STEPS_PER_S,
            meets_target: sps >= TARGET_STEPS_PER_S,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!("bench env: {} ({} agents), single thread, random actions", args.map.display(), map.starts().len());
    println!("{:<10} {:>14} {:>12} {:>18}  target 2,000,000/s", "obs", "env-steps/s", "seconds", "x reference 1,455");
    for r in &rows {
        println!(
            "{:<10} {:>14.0} {:>12.3} {:>17.0}x  {}",
            r.observation,
            r.steps_per_s,
            r.seconds,
            r.ratio_to_reference,
            if r.meets_target { "met" } else { "NOT met" }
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
