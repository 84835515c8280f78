//! `adversar bench ...`: speed measurements that print a ratio measured or quoted side by side.

use std::process::ExitCode;

use anyhow::Result;
use clap::Subcommand;

mod env;
mod sac;

/// Benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Environment steps per second, single thread, random actions, both observation modes.
    Env(env::EnvArgs),
    /// One SAC update at the reference sizes: fused vs unbatched, 1 thread and all threads.
    Sac {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a benchmark subcommand.
pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Env(args) => env::run(&args),
        BenchCommand::Sac { json } => sac::run(json),
    }
    .map(|()| ExitCode::SUCCESS)
}
