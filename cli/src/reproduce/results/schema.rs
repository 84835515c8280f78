//! The `results.json` schema (`adversar-results/1`): what one reproduction measured, row by row,
//! with the paper's numbers beside ours. A file format: every field is documented and stays.

use adversar::ObsMode;
use adversar::eval::EvalReport;
use adversar::summary::Spread;
use serde::{Deserialize, Serialize};

/// The format tag of `results.json`.
pub const RESULTS_FORMAT: &str = "adversar-results/1";

/// Everything `results.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Results {
    /// Always [`RESULTS_FORMAT`].
    pub format: String,
    /// The version of adversar that produced it.
    pub code_version: String,
    /// The training preset (`paper` or `quick`).
    pub preset: String,
    /// Environment steps of each case run.
    pub steps_per_run: u64,
    /// What the case policies observe: `reference` (the paper's) or `local`.
    #[serde(default = "reference")]
    pub observation: ObsMode,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Instantiations per evaluation.
    pub instantiations: usize,
    /// Step cap per instantiation.
    pub cap: u32,
    /// The maps: role (`training`, `map_a`, `map_b`) and file name(s).
    pub maps: Vec<MapName>,
    /// One row per case and map.
    pub cases: Vec<Row>,
    /// One row per classical policy, setting and map.
    pub baselines: Vec<Row>,
    /// The map-general policy on held-out generated maps, if trained.
    pub general: Option<General>,
    /// The shared searcher on its held-out grid, if trained.
    #[serde(default)]
    pub shared: Option<Shared>,
    /// Training time and hardware.
    pub timing: TimingSummary,
    /// Figure files, relative to the output folder.
    pub figures: Vec<String>,
}

/// The shared searcher's summary; every cell and row are in [`Shared::results`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Shared {
    /// The grid's own `results.json` (every cell and row), relative to the output folder.
    pub results: String,
    /// The grid's own `RESULTS.md` (with a table per set and opposition), relative to the output folder.
    pub table: String,
    /// Environment steps of each seed's searcher.
    pub steps: u64,
    /// What the grid holds.
    pub grid: crate::cmd_shared::grid::GridSpec,
    /// Sets left out, with why.
    pub skipped: Vec<String>,
    /// The rows of the set, team and opposition tables.
    pub tables: adversar::experiment::held_out::report::Tables,
}

fn reference() -> ObsMode {
    ObsMode::Reference
}

/// A map of the plan.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MapName {
    /// `training`, `map_a` or `map_b`.
    pub role: String,
    /// The file stem(s).
    pub name: String,
}

/// One policy in one setting on one map, over the seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The case (`I`..`IV`) or the classical policy's name.
    pub who: String,
    /// What plays beside it (the adversary setting).
    pub setting: String,
    /// `training`, `map_a`, `map_b` or a generated map's name.
    pub map_role: String,
    /// Per seed: the evaluation's summary.
    pub per_seed: Vec<SeedResult>,
    /// Mean flow time over the evaluation's instantiations (unfinished ones as the cap), across seeds.
    pub flow_time: Spread,
    /// Instantiations that found every target, summed over seeds.
    pub successes: usize,
    /// Instantiations, summed over seeds.
    pub instantiations: usize,
    /// The paper's form over all seeds: the mean when every instantiation succeeded, else `>cap`.
    pub paper_form: String,
    /// Mean oracle bound (targets known) across seeds.
    pub oracle: Option<Spread>,
    /// The paper's number for this case and map, if the paper reports one (`None` = `>18000`).
    pub paper: Option<PaperNumber>,
}

/// The paper's Table "Mean flow-time during inference" entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PaperNumber {
    /// As printed: `290`, `>18000`.
    pub form: String,
    /// The number, when the paper gives one.
    pub value: Option<f64>,
}

/// One seed's evaluation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedResult {
    /// Training (and evaluation) seed.
    pub seed: u64,
    /// Instantiations that found every target.
    pub successes: usize,
    /// Mean flow time, unfinished instantiations counted as the cap.
    pub mean_all: f64,
    /// Mean flow time of the finished ones.
    pub mean_successes: Option<f64>,
    /// The paper's form.
    pub paper_form: String,
    /// The reference code's summed counter (SPEC 3.6), mean over instantiations.
    pub mean_reference_summed_counter: f64,
    /// Mean oracle bound.
    pub mean_oracle: Option<f64>,
}

/// The map-general policy's results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct General {
    /// Generated maps it trained on.
    pub training_maps: usize,
    /// Held-out generated maps it was tested on (`adversar maps generate --seed 2`).
    pub test_maps: usize,
    /// Seed of the held-out maps.
    pub test_seed: u64,
    /// Training seeds: one policy each, each evaluated with its own evaluation seed.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Environment steps trained, per seed.
    pub steps: u64,
    /// Wall-clock seconds of training, summed over the seeds.
    pub train_seconds: f64,
    /// Per held-out map and policy (`general`, `random`, `nearest`, `frontier`), over the seeds.
    pub rows: Vec<Row>,
    /// Mean over held-out maps of each policy's mean flow time (itself a mean over the seeds):
    /// `(policy, mean)`.
    pub mean_over_maps: Vec<(String, f64)>,
    /// Held-out maps on which the general policy's mean flow time is below nearest-unvisited's.
    pub maps_ahead_of_nearest: usize,
    /// Each seed's mean over the held-out maps.
    #[serde(default)]
    pub per_seed: Vec<GeneralSeed>,
    /// Every (test set, adversary, policy) over all maps, instantiations and seeds: finished,
    /// mean, median, worst.
    #[serde(default)]
    pub summary: Vec<Summary>,
}

/// One training seed of the map-general policy: its mean flow time over the held-out maps, and
/// nearest-unvisited's on the same instantiations.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GeneralSeed {
    /// The training (and evaluation) seed.
    pub seed: u64,
    /// The map-general policy's mean over the held-out maps.
    pub general: f64,
    /// Nearest-unvisited's mean over the same maps and instantiations.
    pub nearest: f64,
}

/// Training time and the machine.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingSummary {
    /// Per case run: `(case, seed, steps, seconds)`.
    pub runs: Vec<(String, u64, u64, f64)>,
    /// Training seconds summed over the case runs.
    pub train_seconds: f64,
    /// Environment steps per second over all case runs.
    pub steps_per_second: f64,
    /// Wall-clock seconds of the last `adversar reproduce` invocation (training, evaluation, figures).
    pub wall_seconds: f64,
    /// Logical cores (`std::thread::available_parallelism`).
    pub cores: usize,
    /// The CPU model, from `/proc/cpuinfo` where readable.
    pub cpu: Option<String>,
    /// The operating system and architecture.
    pub os: String,
}

/// One policy over a whole test set against one adversary: every instantiation of every map and
/// training seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// `generated` or `reference` (a `names::TestSet`).
    pub set: String,
    /// `shadow` or `learned` (an `experiment::Adversary`).
    pub adversary: String,
    /// `general` or a classical policy.
    pub who: String,
    /// Maps in the set.
    pub maps: usize,
    /// Instantiations that found every target.
    pub finished: usize,
    /// Instantiations, over maps and seeds.
    pub instantiations: usize,
    /// Mean flow time, an unfinished instantiation counted as the cap.
    pub mean: f64,
    /// Median flow time (unfinished as the cap).
    pub median: f64,
    /// The slowest instantiation (the cap when one did not finish).
    pub worst: u32,
    /// Each training seed's mean over the set, in seed order.
    pub per_seed: Vec<(u64, f64)>,
    /// Mean oracle bound (targets known) over the same instantiations.
    #[serde(default)]
    pub oracle: Option<f64>,
    /// Instantiations in which a searcher stood still beside an adversary for
    /// [`adversar::diagnose::HELD_STEPS`] steps or more, and how many of them did not finish.
    #[serde(default)]
    pub held_by_adversary: (usize, usize),
    /// Instantiations, not held, in which the team reached no new cell for
    /// [`adversar::diagnose::STALL_STEPS`] steps or more, and how many of them did not finish.
    #[serde(default)]
    pub stalled_in_pocket: (usize, usize),
}

/// One policy's row: each seed's evaluation and their spread.
pub(super) fn row(
    who: &str,
    setting: &str,
    map_role: &str,
    reports: &[(u64, EvalReport)],
    paper: Option<PaperNumber>,
    cap: u32,
) -> Row {
    let per_seed: Vec<SeedResult> = reports
        .iter()
        .map(|(seed, r)| SeedResult {
            seed: *seed,
            successes: r.successes,
            mean_all: r.mean_all,
            mean_successes: r.mean_successes,
            paper_form: r.paper_form.clone(),
            mean_reference_summed_counter: r.mean_reference_summed_counter,
            mean_oracle: r.mean_oracle,
        })
        .collect();
    let means: Vec<f64> = per_seed.iter().map(|s| s.mean_all).collect();
    let flow_time =
        Spread::of(&means).unwrap_or(Spread { n: 0, mean: f64::NAN, std: 0.0, min: f64::NAN, max: f64::NAN });
    let successes = reports.iter().map(|(_, r)| r.successes).sum();
    let instantiations = reports.iter().map(|(_, r)| r.flow_times.len()).sum();
    let oracle: Vec<f64> = per_seed.iter().filter_map(|s| s.mean_oracle).collect();
    Row {
        who: who.into(),
        setting: setting.into(),
        map_role: map_role.into(),
        per_seed,
        flow_time,
        successes,
        instantiations,
        paper_form: adversar::eval::paper_form(successes, instantiations, flow_time.mean, cap),
        oracle: Spread::of(&oracle),
        paper,
    }
}
