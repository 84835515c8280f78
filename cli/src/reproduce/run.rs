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
use serde::{Deserialize, Serialize};

use super::general::evaluate_general;
use super::piece::Piece;
use super::plan::{Plan, PlanMap, RunId, general_training};
use crate::checkpoint;
use crate::cmd_train::{MetricsFormat, Outcome, Run, drive, stop_flag};
use crate::policy_dir;

/// Result file of a run's evaluation.
pub const EVAL_FILE: &str = "eval.json";
/// Result file of a run's training time.
pub const TIMING_FILE: &str = "timing.json";

/// One evaluation of a policy on one map of the plan.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MapEval {
    /// `training`, `map_a`, `map_b`, or a generated map's name.
    pub map_role: String,
    /// What played: the case, or a classical policy with its setting.
    pub setting: String,
    /// The map-general policy's adversary (`shadow` or `learned`; none given: `shadow`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adversary: Option<String>,
    /// The map-general policy's test set (`generated` or `reference`; none given: `generated`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set: Option<String>,
    /// The evaluation (12 instantiations, cap 18000).
    pub report: EvalReport,
}

/// How long a run trained.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Timing {
    /// Environment steps trained.
    pub steps: u64,
    /// Wall-clock seconds of training, summed over the invocations that trained it.
    pub train_seconds: f64,
    /// Whether the run was continued from a checkpoint.
    pub resumed: bool,
}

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
    if let Some(need) = piece.needs().filter(|n| !n.is_trained(&plan.out)) {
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
    }
}

/// Runs `f` on every item, `jobs` items at a time; false once any call returns false.
fn parallel<T: Sync>(jobs: usize, items: &[T], f: impl Fn(&T) -> Result<bool> + Sync) -> Result<bool> {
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
        Piece::Baselines(_) => true,
        Piece::Case(id) => {
            let training = id.case.training(&plan.training_map().base(id.case)?)?;
            let run_bar = bar(multi, quiet, plan.train.total_steps);
            run_bar.set_prefix(format!("case {:<3} seed {}", id.case.name(), id.seed));
            let done = train(&id.dir(&plan.out), &run_bar, stop, Some(id.case), &plan.snapshots(), || {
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
fn train(
    dir: &Path,
    bar: &ProgressBar,
    stop: &AtomicBool,
    case: Option<Case>,
    snapshots: &[u64],
    fresh: impl FnOnce() -> adversar::Result<Trainer>,
) -> Result<bool> {
    if dir.join("manifest.json").is_file() && dir.join(TIMING_FILE).is_file() {
        return Ok(true);
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let (mut trainer, resumed) = match checkpoint::read(dir)? {
        Some(files) => (
            Trainer::resume(&files).with_context(|| format!("{}: the checkpoint cannot be restored", dir.display()))?,
            true,
        ),
        None => (fresh()?, false),
    };
    let before: f64 = read_json::<Timing>(&dir.join("timing.partial.json")).map_or(0.0, |t| t.train_seconds);
    let start = Instant::now();
    let run = Run { out: dir, metrics: MetricsFormat::Jsonl, resume: resumed, snapshots, case, bar };
    let outcome = drive(&mut trainer, &run, stop)?;
    let timing =
        Timing { steps: trainer.global_step(), train_seconds: before + start.elapsed().as_secs_f64(), resumed };
    if outcome == Outcome::Interrupted {
        write_json(&dir.join("timing.partial.json"), &timing)?;
        return Ok(false);
    }
    write_json(&dir.join(TIMING_FILE), &timing)?;
    Ok(true)
}

/// The case's learned team plays its inference scenario on every map of the plan.
fn evaluate_case(plan: &Plan, id: RunId) -> Result<()> {
    let dir = id.dir(&plan.out);
    if dir.join(EVAL_FILE).is_file() {
        return Ok(());
    }
    let mut evals = Vec::new();
    for map in &plan.maps {
        let report = play_case(&dir, &adversary_dir(plan, id), id.case, map, &plan.eval(id.seed))?;
        evals.push(MapEval {
            map_role: map.role.into(),
            setting: format!("case {}", id.case.name()),
            adversary: None,
            set: None,
            report,
        });
    }
    write_json(&dir.join(EVAL_FILE), &evals)
}

/// Where the adversary of a case's inference comes from: its own run, case IV's for case II.
pub fn adversary_dir(plan: &Plan, id: RunId) -> std::path::PathBuf {
    match id.case {
        Case::Ii => RunId { case: Case::Iv, seed: id.seed }.dir(&plan.out),
        _ => id.dir(&plan.out),
    }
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

/// Settings the classical baselines play in: the case I team alone, and two searchers against a
/// shadowing adversary (cases II-IV).
pub const BASELINE_SETTINGS: [(&str, Case, &str); 2] =
    [("2 agents, no adversary", Case::I, "none"), ("2 agents + shadow adversary", Case::Iv, "shadow")];
/// The classical cooperative policies beside every learned result.
pub const BASELINES: [&str; 3] = ["random", "nearest", "frontier"];

/// Random, nearest-unvisited and frontier on every map, same seeds as the learned runs.
fn baselines(plan: &Plan, seed: u64) -> Result<()> {
    let path = plan.baselines_file(seed);
    if path.is_file() {
        return Ok(());
    }
    let mut evals = Vec::new();
    for map in &plan.maps {
        for (setting, case, adversary) in BASELINE_SETTINGS {
            let scenario = case.inference(&map.base(case)?)?;
            for name in BASELINES {
                let report = classical(&scenario, name, adversary, &plan.eval(seed))?;
                evals.push(MapEval {
                    map_role: map.role.into(),
                    setting: setting.into(),
                    adversary: None,
                    set: None,
                    report,
                });
            }
        }
    }
    write_json(&path, &evals)
}

fn classical(scenario: &Scenario, coop: &str, adversary: &str, cfg: &EvalConfig) -> Result<EvalReport> {
    let mut c = baseline::by_name(coop).with_context(|| format!("no classical policy `{coop}`"))?;
    let mut a = baseline::by_name(adversary).with_context(|| format!("no classical policy `{adversary}`"))?;
    Ok(evaluate(scenario, c.as_mut(), a.as_mut(), cfg)?)
}

/// Writes `value` as pretty JSON, atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
    }
    checkpoint::write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
}

/// Writes `text` to `path`, atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    checkpoint::write_atomic(path, text.as_bytes())
}

/// Reads a JSON file written by [`write_json`], if it is there and readable.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Option<T> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}
