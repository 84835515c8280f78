//! Carrying out the plan: each case run trains in its own folder through `adversar train`'s loop
//! (atomic checkpoints, resume), then plays the case's inference scenario on every map; the
//! classical baselines and the map-general policy get their own result files. Every finished piece
//! leaves a file, so an interrupted reproduction continues where it stopped.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use adversar::baseline::{self, Policy};
use adversar::eval::{EvalConfig, EvalReport, evaluate};
use adversar::train::{Case, Trainer};
use adversar::{Role, Scenario};
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar};

use super::general::evaluate_general;
use super::layout::{self, MapEval, Timing};
use super::names::Classical;
use super::piece::Piece;
use super::plan::{BASELINE_SETTINGS, BASELINES, Plan, PlanMap, RunId, general_training};
use super::shared;
use crate::checkpoint;
use crate::cmd_train::{Outcome, Run, drive, stop_flag};
use crate::metrics::MetricsFormat;
use crate::policy_dir;

/// Trains and evaluates everything in the plan that has no result file yet, `jobs` runs at a
/// time: first every training run, seed by seed (each seed's case runs, then its map-general
/// policy), then every evaluation (case II's needs case IV's trained adversary). Returns false
/// when interrupted.
pub fn execute(plan: &Plan, multi: &MultiProgress, quiet: bool, jobs: usize) -> Result<bool> {
    let stop = stop_flag();
    let tasks: Vec<Piece> = Piece::all(plan).into_iter().filter(|p| !matches!(p, Piece::Baselines(_))).collect();
    let overall = bar(multi, quiet, (2 * tasks.len() + plan.seeds.len()) as u64);
    overall.set_style(
        indicatif::ProgressStyle::with_template("reproduce {bar:30} {pos}/{len} parts  elapsed {elapsed}  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    overall.set_message("classical baselines");
    for &seed in &plan.seeds {
        baselines(plan, seed)?;
        overall.inc(1);
    }
    overall.set_message("training");
    let trained = parallel(jobs, &tasks, |task| {
        let done = train_task(plan, *task, multi, quiet, &stop)?;
        overall.inc(u64::from(done));
        Ok(done)
    })?;
    if !trained {
        overall.abandon_with_message("interrupted: run `adversar reproduce` again to continue");
        return Ok(false);
    }
    overall.set_message("evaluation");
    parallel(jobs, &tasks, |task| {
        evaluate_piece(plan, *task)?;
        overall.inc(1);
        Ok(true)
    })?;
    overall.finish_with_message("done");
    Ok(true)
}

/// Carries out one piece, as a Slurm array task does: trains it unless it is trained, then, unless
/// `train_only`, evaluates it. Returns false when interrupted (the checkpoint is written).
pub fn run_piece(plan: &Plan, piece: Piece, train_only: bool, quiet: bool) -> Result<bool> {
    if let Piece::Baselines(seed) = piece {
        baselines(plan, seed)?;
        return Ok(true);
    }
    let stop = stop_flag();
    if !train_task(plan, piece, &MultiProgress::new(), quiet, &stop)? {
        return Ok(false);
    }
    if train_only {
        return Ok(true);
    }
    // Warned while the last steps trained: evaluate in the next allocation, not up to the limit.
    if stop.load(Ordering::SeqCst) {
        return Ok(false);
    }
    if let Some(need) = piece.needs().filter(|n| !n.is_trained(&plan.folder)) {
        anyhow::bail!(
            "piece {piece}: its evaluation plays the trained adversary of piece {need}, which is not trained yet"
        );
    }
    evaluate_piece(plan, piece)?;
    Ok(true)
}

fn evaluate_piece(plan: &Plan, piece: Piece) -> Result<()> {
    match piece {
        Piece::Baselines(seed) => baselines(plan, seed),
        Piece::Case(id) => evaluate_case(plan, id),
        Piece::General(seed) => evaluate_general(plan, seed),
        Piece::Shared(seed) => shared::evaluate_seed(plan, seed),
        Piece::SharedPlanners => shared::evaluate_planners(plan),
    }
}

/// Runs `f` on every item, `jobs` items at a time; false once any call returns false.
pub(crate) fn parallel<T: Sync>(jobs: usize, items: &[T], f: impl Fn(&T) -> Result<bool> + Sync) -> Result<bool> {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs.clamp(1, items.len().max(1)))
            .map(|_| {
                s.spawn(|| -> Result<bool> {
                    loop {
                        let i = next.fetch_add(1, Ordering::SeqCst);
                        let Some(item) = items.get(i) else { return Ok(true) };
                        if !f(item)? {
                            return Ok(false);
                        }
                    }
                })
            })
            .collect();
        let mut all = true;
        for w in workers {
            all &= w.join().map_err(|_| anyhow::anyhow!("a reproduction worker panicked"))??;
        }
        Ok(all)
    })
}

/// Trains one task in its folder; false when interrupted.
fn train_task(plan: &Plan, task: Piece, multi: &MultiProgress, quiet: bool, stop: &AtomicBool) -> Result<bool> {
    let done = match task {
        Piece::Baselines(_) | Piece::SharedPlanners => true,
        Piece::Shared(seed) => {
            let steps = plan.shared.as_ref().map_or(0, |s| s.train.total_steps);
            let run_bar = bar(multi, quiet, steps);
            run_bar.set_prefix(format!("shared   seed {seed}"));
            let done = shared::train(plan, seed, &run_bar, stop)?;
            multi.remove(&run_bar);
            done
        }
        Piece::Case(id) => {
            let training = id.case.training(&plan.training_map().base(id.case)?)?;
            let run_bar = bar(multi, quiet, plan.train.total_steps);
            run_bar.set_prefix(format!("case {:<3} seed {}", id.case.name(), id.seed));
            let done = train(&id.dir(&plan.folder), &run_bar, stop, Some(id.case), &plan.snapshots(), || {
                Trainer::new(plan.train.clone(), training.clone(), id.seed)
            })?;
            multi.remove(&run_bar);
            done
        }
        Piece::General(seed) => {
            let cfg = plan.general.clone().unwrap_or_else(|| plan.train.clone());
            let run_bar = bar(multi, quiet, cfg.total_steps);
            run_bar.set_prefix(format!("general  seed {seed}"));
            let (scenario, maps) = general_training()?;
            let done = train(&plan.general_dir(seed), &run_bar, stop, None, &[], || {
                Trainer::on_maps(cfg.clone(), scenario.clone(), maps.clone(), seed)
            })?;
            multi.remove(&run_bar);
            done
        }
    };
    Ok(done)
}

fn bar(multi: &MultiProgress, quiet: bool, len: u64) -> ProgressBar {
    if quiet { ProgressBar::hidden() } else { multi.add(ProgressBar::new(len)) }
}

/// Trains in `dir` unless its policy is there: resumes a checkpoint, else starts `fresh()`.
/// Returns false when interrupted.
pub(crate) fn train(
    dir: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    case: Option<Case>,
    snapshots: &[u64],
    fresh: impl FnOnce() -> adversar::Result<Trainer>,
) -> Result<bool> {
    if layout::is_trained(dir) {
        return Ok(true);
    }
    layout::create_dir(dir)?;
    let (mut trainer, resumed) = match checkpoint::read(dir)? {
        Some(files) => (
            Trainer::resume(&files).with_context(|| format!("{}: the checkpoint cannot be restored", dir.display()))?,
            true,
        ),
        None => (fresh()?, false),
    };
    let before: f64 = layout::read_partial_timing(dir).map_or(0.0, |t| t.train_seconds);
    let start = Instant::now();
    let run = Run { out: dir, metrics: MetricsFormat::Jsonl, resume: resumed, snapshots, case, bar };
    let outcome = drive(&mut trainer, &run, stop)?;
    let timing =
        Timing { steps: trainer.global_step(), train_seconds: before + start.elapsed().as_secs_f64(), resumed };
    let finished = outcome != Outcome::Interrupted;
    layout::write_timing(dir, &timing, finished)?;
    Ok(finished)
}

/// The case's learned team plays its inference scenario on every map of the plan.
fn evaluate_case(plan: &Plan, id: RunId) -> Result<()> {
    let dir = id.dir(&plan.folder);
    if layout::is_evaluated(&dir) {
        return Ok(());
    }
    let mut evals = Vec::new();
    for map in &plan.maps {
        let report = play_case(&dir, &plan.adversary_dir(id), id.case, map, &plan.eval(id.seed))?;
        evals.push(MapEval {
            map_role: map.role.name().into(),
            setting: format!("case {}", id.case.name()),
            adversary: None,
            set: None,
            report,
        });
    }
    layout::write_json(&layout::eval_file(&dir), &evals)
}

/// Plays policy folder `dir` (and the adversary of `adv_dir`) in `case`'s inference scenario on `map`.
pub fn play_case(dir: &Path, adv_dir: &Path, case: Case, map: &PlanMap, cfg: &EvalConfig) -> Result<EvalReport> {
    let scenario = case.inference(&map.base(case)?)?;
    let spec = dir.to_string_lossy();
    let mut coop = policy_dir::load(&spec, &scenario, Role::Cooperative)?;
    let mut adv: Box<dyn Policy> = if scenario.adversaries().is_empty() {
        Box::new(baseline::Still)
    } else {
        Box::new(policy_dir::load(&adv_dir.to_string_lossy(), &scenario, Role::Adversary)?)
    };
    evaluate(&scenario, &mut coop, adv.as_mut(), cfg)
        .with_context(|| format!("evaluating {} on {}", dir.display(), map.name))
}

/// Random, nearest-unvisited and frontier on every map, same seeds as the learned runs.
fn baselines(plan: &Plan, seed: u64) -> Result<()> {
    let path = plan.folder.baselines_file(seed);
    if path.is_file() {
        return Ok(());
    }
    let mut evals = Vec::new();
    for map in &plan.maps {
        for setting in BASELINE_SETTINGS {
            let case = setting.case();
            let scenario = case.inference(&map.base(case)?)?;
            for coop in BASELINES {
                let report = classical(&scenario, coop, setting.adversary(), &plan.eval(seed))?;
                evals.push(MapEval {
                    map_role: map.role.name().into(),
                    setting: setting.name().into(),
                    adversary: None,
                    set: None,
                    report,
                });
            }
        }
    }
    layout::write_json(&path, &evals)
}

/// Classical policy `coop` against the classical adversary `adversary` in `scenario`.
fn classical(scenario: &Scenario, coop: Classical, adversary: &str, cfg: &EvalConfig) -> Result<EvalReport> {
    let mut c = coop.policy()?;
    let mut a = baseline::by_name(adversary).with_context(|| format!("no classical policy `{adversary}`"))?;
    Ok(evaluate(scenario, c.as_mut(), a.as_mut(), cfg)?)
}
