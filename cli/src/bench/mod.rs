//! `adversar bench ...`: speed measurements that print a ratio measured or quoted side by side.

use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Subcommand;

mod env;
mod peer;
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
    /// One SAC update at the reference sizes: fused vs unbatched, 1 thread and all threads, and
    /// with `--peer` a peer implementation timed in the same run.
    Sac(sac::SacArgs),
    /// End-to-end training speed (env-steps/s) of the paper and quick presets.
    Train(train::TrainBenchArgs),
}

/// Runs a benchmark subcommand.
pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Env(args) => env::run(&args),
        BenchCommand::Sac(args) => sac::run(&args),
        BenchCommand::Train(args) => train::run(&args),
        BenchCommand::Wasm(args) => wasm::run(&args),
    }
    .map(|()| ExitCode::SUCCESS)
}

/// The thread count candle's CPU kernels use in this process (see `crate::threads`).
fn threads() -> usize {
    crate::threads::in_use()
}

/// Re-runs this executable with the same arguments, one thread (`RAYON_NUM_THREADS=1`, and
/// candle's pool too) and `child_env=1`, and parses the last JSON line it prints: candle reads
/// the thread count from the process-wide environment, so a one-thread figure needs its own process.
fn one_thread_child<T: serde::de::DeserializeOwned>(child_env: &str, what: &str) -> Result<T> {
    let exe = std::env::current_exe().context("locating the current executable")?;
    let out = std::process::Command::new(exe)
        .args(std::env::args_os().skip(1))
        .env("RAYON_NUM_THREADS", "1")
        .env("CANDLE_NUM_THREADS", "1")
        .env(child_env, "1")
        .output()
        .with_context(|| format!("running the {what} child"))?;
    if !out.status.success() {
        bail!("{what} child failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    last_json(&String::from_utf8_lossy(&out.stdout)).with_context(|| format!("reading the {what} child's output"))
}

/// The last line of `text` that starts with `{`, parsed as JSON.
fn last_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T> {
    let line = text.lines().rev().find(|l| l.starts_with('{')).context("no JSON line")?;
    Ok(serde_json::from_str(line)?)
}
