//! The one training loop every trainer runs (the case studies', the shared searcher's and the goal
//! searcher's): steps until the budget is spent, each step's metrics in the one schema of
//! `cli::metrics`, a checkpoint each time the step count crosses a multiple of the interval and on
//! Ctrl-C, and the progress bar. What a run does at its end (the policy it ships) stays with it.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::ProgressBar;

use crate::checkpoint;
use crate::metrics::Metrics;

/// A trainer the loop drives.
pub trait Driven {
    /// Environment steps so far.
    fn global_step(&self) -> u64;
    /// Whether the budget is spent.
    fn is_done(&self) -> bool;
    /// Steps between two checkpoints.
    fn checkpoint_interval(&self) -> u64;
    /// The files of a checkpoint that continues this run bit for bit.
    fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>>;
    /// One step of training, its metrics written to `metrics` (`clock` gives the rate so far); the
    /// progress bar's new message, if any.
    fn step(&mut self, metrics: &mut Metrics, clock: &Clock) -> Result<Option<String>>;
}

/// How [`drive`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The budget is spent.
    Finished,
    /// Ctrl-C: a checkpoint is written; continue with `--resume`.
    Interrupted,
}

/// When the run (or this session of it) started, for its rate.
#[derive(Debug)]
pub struct Clock {
    start: Instant,
    start_step: u64,
}

impl Clock {
    /// Environment steps per second from the start of this session to `step`.
    pub fn sps(&self, step: u64) -> f64 {
        (step - self.start_step) as f64 / self.start.elapsed().as_secs_f64().max(1e-9)
    }

    /// Seconds since the start of this session.
    pub fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// Trains `trainer` until its budget is spent or `stop` is set, checkpointing into `out`;
/// `after(trainer, before, metrics, bar)` runs after every step (validations, snapshots), with the
/// step count `before` it. The last checkpoint of a finished run is the caller's to write or remove.
pub fn drive<T: Driven>(
    trainer: &mut T,
    out: &Path,
    metrics: &mut Metrics,
    bar: &ProgressBar,
    stop: &AtomicBool,
    mut after: impl FnMut(&mut T, u64, &mut Metrics, &ProgressBar) -> Result<()>,
) -> Result<(Outcome, Clock)> {
    let interval = trainer.checkpoint_interval();
    let mut next_checkpoint = trainer.global_step().checked_div(interval).map_or(u64::MAX, |k| (k + 1) * interval);
    let clock = Clock { start: Instant::now(), start_step: trainer.global_step() };
    bar.set_position(trainer.global_step());
    while !trainer.is_done() {
        if stop.load(Ordering::SeqCst) {
            metrics.flush()?;
            checkpoint::write(out, &trainer.checkpoint()?)?;
            bar.abandon_with_message("interrupted: checkpoint written; continue with --resume");
            return Ok((Outcome::Interrupted, clock));
        }
        let before = trainer.global_step();
        let message = match trainer.step(metrics, &clock) {
            Ok(m) => m,
            Err(e) => {
                bar.abandon();
                return Err(e).context("training stopped; the last checkpoint is intact");
            }
        };
        after(trainer, before, metrics, bar)?;
        let step = trainer.global_step();
        bar.set_position(step);
        if let Some(m) = message {
            bar.set_message(m);
        }
        if step >= next_checkpoint && !trainer.is_done() {
            metrics.flush()?;
            checkpoint::write(out, &trainer.checkpoint()?)?;
            while next_checkpoint <= step {
                next_checkpoint += interval;
            }
        }
    }
    metrics.flush()?;
    Ok((Outcome::Finished, clock))
}
