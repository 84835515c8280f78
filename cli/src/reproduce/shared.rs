//! The shared searcher's part of the reproduction: each seed's searcher and adversary trained by
//! `shared train`'s loop with `pretrained/shared`'s recipe (frontier teaching the searcher, the trap
//! the adversary), each seed's rows of the held-out grid (its searcher everywhere, the planners
//! against its learned adversary), the planners' rows in the other cells, and the grid's table
//! collected from them.

use std::sync::atomic::AtomicBool;

use adversar::train::SharedTrainer;
use anyhow::{Context, Result};
use indicatif::ProgressBar;

use super::layout::{self, Timing};
use super::plan::{Plan, SharedPlan};
use crate::checkpoint;
use crate::cmd_shared::grid::{Grid, Results, Row, Which, read_shared};
use crate::cmd_shared::{drive, evaluate};

/// The plan's shared part, which the caller has checked is there.
fn part(plan: &Plan) -> Result<&SharedPlan> {
    plan.shared.as_ref().context("the plan has no shared searcher (it was made with --no-shared)")
}

/// The plan's held-out grid, with the reference maps where the plan found them.
fn grid(plan: &Plan) -> Result<Grid> {
    let shared = part(plan)?;
    // Where the plan did not find the reference maps, the grid says where it looked.
    let reference = shared.reference.then(|| plan.reference_maps.clone().unwrap_or_else(Grid::default_reference));
    Grid::new(&shared.grid, reference.as_deref())
}

/// Trains the shared searcher of `seed` unless it is trained, continuing its checkpoint if there
/// is one; false when interrupted (a checkpoint is written).
pub fn train(plan: &Plan, seed: u64, bar: &ProgressBar, stop: &AtomicBool) -> Result<bool> {
    let dir = plan.shared_dir(seed);
    if layout::is_trained(&dir) {
        return Ok(true);
    }
    let shared = part(plan)?;
    let (mut trainer, resumed) = match checkpoint::read(&dir)? {
        Some(files) => (
            SharedTrainer::resume(&files)
                .with_context(|| format!("{}: the checkpoint cannot be restored", dir.display()))?,
            true,
        ),
        None => (shared.recipe().trainer(seed)?, false),
    };
    let before: f64 = layout::read_partial_timing(&dir).map_or(0.0, |t| t.train_seconds);
    let start = std::time::Instant::now();
    let finished = drive(&mut trainer, &dir, bar, stop, resumed, shared.recipe().validate_every)?.is_some();
    let train_seconds = before + start.elapsed().as_secs_f64();
    layout::write_timing(&dir, &Timing { steps: trainer.global_step(), train_seconds, resumed }, finished)?;
    Ok(finished)
}

/// The policy index of `seed`'s shared searcher in the grid's table: its place among the seeds.
fn index(plan: &Plan, seed: u64) -> usize {
    plan.seeds.iter().position(|&s| s == seed).unwrap_or(0)
}

/// Plays `seed`'s rows of the grid into its folder's `eval.json`, unless they are there.
pub fn evaluate_seed(plan: &Plan, seed: u64) -> Result<()> {
    let dir = plan.shared_dir(seed);
    if layout::is_evaluated(&dir) {
        return Ok(());
    }
    let loaded = read_shared(&dir)?;
    let rows = grid(plan)?.play(Which {
        policies: &[(index(plan, seed), &loaded)],
        goals: &[],
        planners: false,
        greedy: false,
        quiet: true,
    })?;
    layout::write_json(&layout::eval_file(&dir), &rows)
}

/// Plays the planners' rows outside the learned cells, unless they are there.
pub fn evaluate_planners(plan: &Plan) -> Result<()> {
    let path = plan.folder.shared_planners_file();
    if path.is_file() {
        return Ok(());
    }
    let rows = grid(plan)?.play(Which { policies: &[], goals: &[], planners: true, greedy: false, quiet: true })?;
    layout::write_json(&path, &rows)
}

/// Joins every seed's rows and the planners' into the grid's table, and writes it into the
/// shared grid's folder (`results.json`, `RESULTS.md`).
pub fn collect(plan: &Plan) -> Result<Results> {
    let grid = grid(plan)?;
    let read = |path: &std::path::Path| -> Result<Vec<Row>> {
        layout::read_json(path).with_context(|| format!("{}: missing or unreadable", path.display()))
    };
    let mut policies = Vec::new();
    let mut rows = read(&plan.folder.shared_planners_file())?;
    for &seed in &plan.seeds {
        let dir = plan.shared_dir(seed);
        policies.push(read_shared(&dir)?);
        rows.extend(read(&layout::eval_file(&dir))?);
    }
    rows.sort_by_key(|r| r.cell);
    let results = grid.results(&policies.iter().collect::<Vec<_>>(), rows);
    evaluate::write(&plan.folder.shared_grid_dir(), &results, "`adversar reproduce`")?;
    Ok(results)
}
