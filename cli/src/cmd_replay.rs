//! `adversar replay FILE`: plays a trajectory file (`adversar eval --record N --trajectory FILE`,
//! or an episode exported from the page) again in the terminal, from its scenario, seed and
//! actions, and checks that every step, every find and the flow time come out as recorded.

use std::path::PathBuf;
use std::time::Duration;

use adversar::trajectory::Trajectory;
use anyhow::{Context, Result};
use clap::Args;

/// Options of `adversar replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The trajectory file (JSON, `adversar-trajectory/1`).
    file: PathBuf,
    /// Print the board every N steps (0: at the start and at the end only).
    #[arg(long, default_value_t = 0)]
    every: usize,
    /// Wait this long after each board printed, to watch it move.
    #[arg(long, default_value_t = 0)]
    delay_ms: u64,
    /// Print no board, only the check.
    #[arg(long)]
    quiet: bool,
}

/// Replays the file; fails, naming the step and agent, when it does not play as recorded.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let path = &args.file;
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let t = Trajectory::parse(&text).with_context(|| format!("{}", path.display()))?;
    let last = t.actions.len();
    let show =
        |step: usize| !args.quiet && (step == 0 || step == last || (args.every > 0 && step.is_multiple_of(args.every)));
    let replayed = t
        .replay_each(|step, env| {
            if show(step) {
                println!("step {step} of {last}:\n{}", env.board_text());
                if args.delay_ms > 0 {
                    std::thread::sleep(Duration::from_millis(args.delay_ms));
                }
            }
        })
        .with_context(|| format!("{} does not replay as recorded", path.display()))?;
    let flow = replayed.flow_time.map_or_else(|| "not every target found".to_owned(), |f| format!("flow time {f}"));
    println!(
        "{}: {} vs {}, {} steps replayed from seed {}: {flow}, as recorded",
        path.display(),
        t.cooperative,
        t.adversary,
        replayed.steps,
        t.env_seed
    );
    Ok(())
}
