//! `adversar bench ...`: speed measurements that print a ratio measured or quoted side by side.

use std::process::ExitCode;

use anyhow::Result;
use clap::Subcommand;

mod env;
mod sac;
mod train;
mod wasm;

/// Benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Environment steps per second, single thread, random actions, both observation modes.
    Env(env::EnvArgs),
    /// The environment and one SAC update in wasm (Node) against native, as ratios; bundle size.
    Wasm(wasm::WasmArgs),
    /// One SAC update at the reference sizes: fused vs unbatched, 1 thread and all threads.
    Sac {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// End-to-end training speed (env-steps/s) of the paper and quick presets.
    Train(train::TrainBenchArgs),
}

/// Runs a benchmark subcommand.
pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Env(args) => env::run(&args),
        BenchCommand::Sac { json } => sac::run(json),
        BenchCommand::Train(args) => train::run(&args),
        BenchCommand::Wasm(args) => wasm::run(&args),
    }
    .map(|()| ExitCode::SUCCESS)
}

/// The thread count candle's CPU kernels use: `RAYON_NUM_THREADS`, else every core.
fn threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}
