//! The reproduction's output folder: every path under `--out`, the per-piece result files'
//! formats ([`MapEval`], [`Timing`]) and every JSON read and write. The bottom layer of
//! `reproduce`: it knows folders and files, not what a plan does with them.

use std::path::{Path, PathBuf};

use adversar::eval::EvalReport;
use adversar::train::Case;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::checkpoint;

/// A run folder's evaluation results (a list of [`MapEval`]).
const EVAL_FILE: &str = "eval.json";
/// A run folder's training time ([`Timing`]), written when training finished.
const TIMING_FILE: &str = "timing.json";
/// The training time so far of an interrupted run.
const PARTIAL_TIMING_FILE: &str = "timing.partial.json";
/// A trained policy's manifest (`cmd_train::save_policy` writes it with the weights).
const MANIFEST_FILE: &str = "manifest.json";
/// A run's training metrics, one JSON object a line (`cmd_train`'s `--metrics jsonl`).
const METRICS_FILE: &str = "metrics.jsonl";

/// One evaluation of a policy on one map of the plan (an element of `eval.json` and of the
/// baselines' files).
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

/// How long a run trained (`timing.json`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Timing {
    /// Environment steps trained.
    pub steps: u64,
    /// Wall-clock seconds of training, summed over the invocations that trained it.
    pub train_seconds: f64,
    /// Whether the run was continued from a checkpoint.
    pub resumed: bool,
}

/// The output folder of one reproduction and the name of everything in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    out: PathBuf,
}

impl Layout {
    /// The folder `out` (`--out`).
    pub fn new(out: &Path) -> Self {
        Self { out: out.to_owned() }
    }

    /// The output folder itself.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// The same folder named by an absolute path (what Slurm tasks on other nodes are given).
    pub fn absolute(&self) -> Result<Self> {
        Ok(Self::new(&std::path::absolute(&self.out).with_context(|| format!("--out {}", self.out.display()))?))
    }

    /// The folder of case `case`'s run trained from `seed`.
    pub fn case_dir(&self, case: Case, seed: u64) -> PathBuf {
        self.out.join("runs").join(format!("case_{}_seed_{seed}", case.name().to_ascii_lowercase()))
    }

    /// The folder of the map-general policy trained from `seed`.
    pub fn general_dir(&self, seed: u64) -> PathBuf {
        self.out.join("runs").join(format!("general_seed_{seed}"))
    }

    /// The folder of the shared searcher trained from `seed` (its `eval.json` holds its rows of the
    /// shared grid).
    pub fn shared_dir(&self, seed: u64) -> PathBuf {
        self.out.join("runs").join(format!("shared_seed_{seed}"))
    }

    /// The shared grid's folder: the planners' rows, and the grid's own `results.json` and
    /// `RESULTS.md` once collected.
    pub fn shared_grid_dir(&self) -> PathBuf {
        self.out.join("shared")
    }

    /// The planners' rows of the shared grid outside its learned cells.
    pub fn shared_planners_file(&self) -> PathBuf {
        self.shared_grid_dir().join("planners.json")
    }

    /// The classical baselines' result file of `seed`.
    pub fn baselines_file(&self, seed: u64) -> PathBuf {
        self.out.join("baselines").join(format!("seed_{seed}.json"))
    }

    /// `plan.json`: the settings the folder is bound to.
    pub fn plan_file(&self) -> PathBuf {
        self.out.join("plan.json")
    }

    /// `results.json`.
    pub fn results_json(&self) -> PathBuf {
        self.out.join("results.json")
    }

    /// `RESULTS.md`.
    pub fn results_md(&self) -> PathBuf {
        self.out.join("RESULTS.md")
    }

    /// True when the results of every piece are collected (`results.json` and `RESULTS.md`).
    pub fn has_results(&self) -> bool {
        self.results_json().is_file() && self.results_md().is_file()
    }

    /// The figures' folder.
    pub fn figures_dir(&self) -> PathBuf {
        self.out.join("figures")
    }

    /// Figure `name` as `results.json` lists it: relative to the output folder.
    pub fn figure_name(name: &str) -> String {
        format!("figures/{name}")
    }

    /// The Slurm submission's folder: batch scripts and `jobs.json`.
    pub fn slurm_dir(&self) -> PathBuf {
        self.out.join("slurm")
    }

    /// The Slurm tasks' logs.
    pub fn logs_dir(&self) -> PathBuf {
        self.slurm_dir().join("logs")
    }

    /// The batch script of the Slurm job `name`.
    pub fn script(&self, name: &str) -> PathBuf {
        self.slurm_dir().join(format!("{name}.sh"))
    }

    /// `slurm/jobs.json`: every submission's jobs.
    pub fn jobs_file(&self) -> PathBuf {
        self.slurm_dir().join("jobs.json")
    }
}

/// A run folder's `eval.json`.
pub fn eval_file(run: &Path) -> PathBuf {
    run.join(EVAL_FILE)
}

/// A run folder's training metrics.
pub fn metrics_file(run: &Path) -> PathBuf {
    run.join(METRICS_FILE)
}

/// True when the run in `run` trained to the end: its policy and its `timing.json` are there.
pub fn is_trained(run: &Path) -> bool {
    run.join(MANIFEST_FILE).is_file() && run.join(TIMING_FILE).is_file()
}

/// True when the run in `run` is evaluated.
pub fn is_evaluated(run: &Path) -> bool {
    eval_file(run).is_file()
}

/// The run's training time, if it trained to the end.
pub fn read_timing(run: &Path) -> Option<Timing> {
    read_json(&run.join(TIMING_FILE))
}

/// The training time an interrupted run recorded, if any.
pub fn read_partial_timing(run: &Path) -> Option<Timing> {
    read_json(&run.join(PARTIAL_TIMING_FILE))
}

/// Records the run's training time: final when it trained to the end, else partial.
pub fn write_timing(run: &Path, timing: &Timing, finished: bool) -> Result<()> {
    write_json(&run.join(if finished { TIMING_FILE } else { PARTIAL_TIMING_FILE }), timing)
}

/// The evaluations in `path` (a run's `eval.json` or a baselines file), which must be there.
pub fn read_evals(path: &Path) -> Result<Vec<MapEval>> {
    read_json(path).with_context(|| format!("{}: missing or unreadable", path.display()))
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

/// Creates `dir` and the folders above it.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}
