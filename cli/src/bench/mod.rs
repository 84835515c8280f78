//! `adversar bench ...`: speed measurements that print a ratio measured or quoted side by side.

use std::process::ExitCode;

use anyhow::Result;
use clap::Subcommand;

mod env;

/// Benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Environment steps per second, single thread, random actions, both observation modes.
    Env(env::EnvArgs),
}

/// Runs a benchmark subcommand.
pub fn run(cmd: BenchCommand) -> Result<ExitCode> {
    match cmd {
        BenchCommand::Env(args) => env::run(&args),
    }
    .map(|()| ExitCode::SUCCESS)
}
