//! The `adversar` command line: check, show and generate maps, evaluate, train, reproduce the
//! paper (here or on Slurm), benchmark, and serve the page.

use clap::{Parser, Subcommand};

mod alloc;
mod bench;
mod checkpoint;
mod cmd_comms;
mod cmd_eval;
mod cmd_goal;
mod cmd_map;
mod cmd_replay;
mod cmd_shared;
mod cmd_train;
mod drive;
mod load;
mod metrics;
mod policy_dir;
mod reproduce;
mod serve;
mod site;
mod threads;

/// Adversarial search and rescue with multi-agent reinforcement learning.
#[derive(Debug, Parser)]
#[command(name = "adversar", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate, render and generate maps.
    #[command(subcommand, alias = "maps")]
    Map(cmd_map::MapCommand),
    /// Evaluate policies: flow time over seeded instantiations, with the oracle bound.
    Eval(cmd_eval::EvalArgs),
    /// Play a trajectory file again in the terminal and check it gives what it recorded.
    Replay(cmd_replay::ReplayArgs),
    /// Flow time against the communication radius, with honest and falsifying adversaries.
    Comms(cmd_comms::CommsArgs),
    /// Train with the paper's Algorithm 1 (multi-head discrete SAC, alternating teams).
    Train(cmd_train::TrainArgs),
    /// One searcher network for any team: train it over maps and teams, evaluate it on held-out sets.
    #[command(subcommand)]
    Shared(cmd_shared::SharedCommand),
    /// The goal searcher: each searcher chooses where to go next, a planner walks it there.
    #[command(subcommand)]
    Goal(cmd_goal::GoalCommand),
    /// Reproduce the paper's case studies: train, evaluate, write RESULTS.md, results.json, figures.
    Reproduce(reproduce::ReproduceArgs),
    /// Measure speed against reference figures.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Build the wasm bundle if needed and serve the page on 127.0.0.1.
    Serve(serve::ServeArgs),
    /// Write the page as a static site that any host serves, under any path, and that works offline.
    Site(site::SiteArgs),
}

fn main() -> std::process::ExitCode {
    alloc::keep_freed_memory_mapped();
    threads::configure();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Map(cmd) => cmd_map::run(cmd),
        Command::Eval(args) => cmd_eval::run(&args).map(|()| std::process::ExitCode::SUCCESS),
        Command::Replay(args) => cmd_replay::run(&args).map(|()| std::process::ExitCode::SUCCESS),
        Command::Comms(args) => cmd_comms::run(&args).map(|()| std::process::ExitCode::SUCCESS),
        Command::Train(args) => cmd_train::run(&args).map(|()| std::process::ExitCode::SUCCESS),
        Command::Shared(cmd) => cmd_shared::run(&cmd).map(|()| std::process::ExitCode::SUCCESS),
        Command::Goal(cmd) => cmd_goal::run(&cmd).map(|()| std::process::ExitCode::SUCCESS),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Bench(cmd) => bench::run(cmd),
        Command::Serve(args) => serve::run(args),
        Command::Site(args) => site::run(&args).map(|()| std::process::ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;

    /// `docs/cli.md` is the reference of every subcommand and flag, generated from the clap
    /// definitions above by clap-markdown; this fails while it is stale, and with
    /// `ADVERSAR_BLESS=1` it writes the current one instead.
    #[test]
    fn docs_cli_md_is_generated_from_the_current_definitions() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/cli.md");
        let options = clap_markdown::MarkdownOptions::new().show_footer(false).show_table_of_contents(true);
        let current = clap_markdown::help_markdown_custom::<Cli>(&options);
        if std::env::var_os("ADVERSAR_BLESS").is_some() {
            std::fs::write(&path, &current).expect("docs/cli.md is writable");
            return;
        }
        let written = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            written == current,
            "docs/cli.md is stale: regenerate it with `ADVERSAR_BLESS=1 cargo test -p adversar-cli docs_cli`"
        );
    }
}
