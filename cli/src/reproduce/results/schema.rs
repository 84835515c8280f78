//! The reproduction's result files: `results.json` (the [`Results`] schema, `adversar-results/1`)
//! and `RESULTS.md`, built from the per-run result files with the paper's numbers beside ours.

use std::fmt::Write as _;
use std::path::Path;

use adversar::ObsMode;
use adversar::eval::EvalReport;
use adversar::summary::{Spread, paper_flow_time, paper_form};
use adversar::train::Case;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::general::{GENERATED, Summary, adversary_of, set_of, summaries};
use super::plan::{GENERAL_OBSERVATION, GENERAL_TEST_MAPS, GENERAL_TEST_SEED, GENERAL_TRAIN_MAPS, Plan};
use super::run::{BASELINE_SETTINGS, BASELINES, EVAL_FILE, MapEval, TIMING_FILE, Timing, read_json};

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
    /// Training time and hardware.
    pub timing: TimingSummary,
    /// Figure files, relative to the output folder.
    pub figures: Vec<String>,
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
    /// Mean flow time over the 12 instantiations (unfinished ones as the cap), across seeds.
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

/// Collects every result file of the plan into [`Results`].
pub fn collect(plan: &Plan, wall_seconds: f64, figures: Vec<String>) -> Result<Results> {
    let mut cases = Vec::new();
    let mut runs = Vec::new();
    for &case in &plan.cases {
        let mut per_map: Vec<Vec<(u64, EvalReport)>> = vec![Vec::new(); plan.maps.len()];
        for &seed in &plan.seeds {
            let dir = super::plan::RunId { case, seed }.dir(&plan.out);
            let evals: Vec<MapEval> = read_json(&dir.join(EVAL_FILE))
                .with_context(|| format!("{}: missing or unreadable", dir.join(EVAL_FILE).display()))?;
            for (k, e) in evals.into_iter().enumerate().take(plan.maps.len()) {
                per_map[k].push((seed, e.report));
            }
            if let Some(t) = read_json::<Timing>(&dir.join(TIMING_FILE)) {
                runs.push((case.name().to_owned(), seed, t.steps, t.train_seconds));
            }
        }
        for (map, reports) in plan.maps.iter().zip(per_map) {
            let paper = (map.role != "training").then(|| PaperNumber {
                form: paper_form(case, map.is_map_b()),
                value: paper_flow_time(case, map.is_map_b()),
            });
            let setting = match case {
                Case::I => "2 agents, no adversary",
                Case::Ii => "2 agents + case IV's learned adversary",
                _ => "2 agents + its learned adversary",
            };
            cases.push(row(case.name(), setting, map.role, &reports, paper, plan.cap));
        }
    }
    let mut baselines = Vec::new();
    let mut by_seed = Vec::new();
    for &seed in &plan.seeds {
        let path = plan.baselines_file(seed);
        let evals: Vec<MapEval> =
            read_json(&path).with_context(|| format!("{}: missing or unreadable", path.display()))?;
        by_seed.push((seed, evals));
    }
    for map in &plan.maps {
        for (setting, _, _) in BASELINE_SETTINGS {
            for name in BASELINES {
                let reports: Vec<(u64, EvalReport)> = by_seed
                    .iter()
                    .filter_map(|(seed, evals)| {
                        evals
                            .iter()
                            .find(|e| e.map_role == map.role && e.setting == setting && e.report.cooperative == name)
                            .map(|e| (*seed, e.report.clone()))
                    })
                    .collect();
                if !reports.is_empty() {
                    baselines.push(row(name, setting, map.role, &reports, None, plan.cap));
                }
            }
        }
    }
    let general = match plan.general {
        Some(_) => Some(general(plan)?),
        None => None,
    };
    let train_seconds: f64 = runs.iter().map(|r| r.3).sum();
    let steps: u64 = runs.iter().map(|r| r.2).sum();
    Ok(Results {
        format: RESULTS_FORMAT.into(),
        code_version: env!("CARGO_PKG_VERSION").into(),
        preset: plan.train.preset.name().into(),
        steps_per_run: plan.train.total_steps,
        observation: plan.observation,
        seeds: plan.seeds.clone(),
        instantiations: 12,
        cap: plan.cap,
        maps: plan.maps.iter().map(|m| MapName { role: m.role.into(), name: m.name.clone() }).collect(),
        cases,
        baselines,
        general,
        timing: TimingSummary {
            runs,
            train_seconds,
            steps_per_second: steps as f64 / train_seconds.max(1e-9),
            wall_seconds,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu: cpu_model(),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        },
        figures,
    })
}

fn row(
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

/// `(policy, held-out map)`: the key of the map-general policy's rows.
type PolicyOnMap = (String, String);

/// The map-general policy's rows: for each `(policy, map)` one report per training seed, in seed
/// order, then the means over maps.
fn general(plan: &Plan) -> Result<General> {
    let mut reports: Vec<(PolicyOnMap, Vec<(u64, EvalReport)>)> = Vec::new();
    let mut by_seed = Vec::new();
    let (mut steps, mut train_seconds) = (0, 0.0);
    for &seed in &plan.seeds {
        let dir = plan.general_dir(seed);
        let evals: Vec<MapEval> = read_json(&dir.join(EVAL_FILE))
            .with_context(|| format!("{}: missing or unreadable", dir.join(EVAL_FILE).display()))?;
        if let Some(t) = read_json::<Timing>(&dir.join(TIMING_FILE)) {
            steps = t.steps;
            train_seconds += t.train_seconds;
        }
        for e in evals.iter().filter(|e| set_of(e) == GENERATED && adversary_of(e) == "shadow").cloned() {
            let key = (e.setting.clone(), e.map_role.clone());
            match reports.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((seed, e.report)),
                None => reports.push((key, vec![(seed, e.report)])),
            }
        }
        by_seed.push((seed, evals));
    }
    let rows: Vec<Row> = reports
        .iter()
        .map(|((who, map), reports)| row(who, "shadow adversary", map, reports, None, plan.cap))
        .collect();
    // Mean over the held-out maps of `who`'s flow time: over the seeds, or of one seed.
    let mean_of = |who: &str, seed: Option<u64>| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.who == who)
            .filter_map(|r| match seed {
                None => Some(r.flow_time.mean),
                Some(seed) => r.per_seed.iter().find(|p| p.seed == seed).map(|p| p.mean_all),
            })
            .collect();
        Spread::of(&v).map_or(f64::NAN, |s| s.mean)
    };
    let mean_over_maps =
        ["general", "random", "nearest", "frontier"].iter().map(|w| (w.to_string(), mean_of(w, None))).collect();
    let maps_ahead_of_nearest = rows
        .iter()
        .filter(|r| r.who == "general")
        .filter(|g| {
            rows.iter().any(|n| n.who == "nearest" && n.map_role == g.map_role && g.flow_time.mean < n.flow_time.mean)
        })
        .count();
    // Each seed's mean over the held-out maps, the general policy against nearest-unvisited.
    let per_seed = plan
        .seeds
        .iter()
        .map(|&seed| GeneralSeed {
            seed,
            general: mean_of("general", Some(seed)),
            nearest: mean_of("nearest", Some(seed)),
        })
        .collect();
    Ok(General {
        training_maps: GENERAL_TRAIN_MAPS,
        test_maps: GENERAL_TEST_MAPS,
        test_seed: GENERAL_TEST_SEED,
        seeds: plan.seeds.clone(),
        steps,
        train_seconds,
        rows,
        mean_over_maps,
        maps_ahead_of_nearest,
        per_seed,
        summary: summaries(&by_seed, plan.cap),
    })
}

/// The CPU model named in `/proc/cpuinfo`, where there is one.
fn cpu_model() -> Option<String> {
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    text.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_owned())
}

/// `RESULTS.md`: the case table beside the paper's, the baselines and the oracle, the map-general
/// policy, timing and hardware.
pub fn markdown(r: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Reproduction results ({} preset)\n", r.preset);
    let _ = writeln!(
        s,
        "Generated by `adversar reproduce` (adversar {}): {} environment steps per case run, seeds {:?}, {} instantiations per evaluation, cap {}.",
        r.code_version, r.steps_per_run, r.seeds, r.instantiations, r.cap
    );
    let maps: Vec<String> = r.maps.iter().map(|m| format!("{} = `{}`", m.role, m.name)).collect();
    let _ = writeln!(s, "Maps: {}.", maps.join(", "));
    let observation = observation_name(r.observation);
    let _ = writeln!(s, "Case policies observe: {observation}.\n");
    let _ = writeln!(s, "## Case studies\n");
    let _ = writeln!(
        s,
        "Flow time: mean over the 12 instantiations (an unfinished one counts as the cap), then mean ± sample std across seeds [min, max]. Successes: instantiations that found every target, over all seeds.\n"
    );
    let _ = writeln!(
        s,
        "| case | map | setting | flow time (mean ± std [min, max]) | successes | paper form | paper | oracle |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for c in &r.cases {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {}/{} | {} | {} | {} |",
            c.who,
            c.map_role,
            c.setting,
            spread(&c.flow_time),
            c.successes,
            c.instantiations,
            c.paper_form,
            c.paper.as_ref().map_or("-".into(), |p| p.form.clone()),
            c.oracle.map_or("-".into(), |o| format!("{:.1}", o.mean)),
        );
    }
    let _ = writeln!(s, "\n## Classical baselines (same maps and seeds)\n");
    let _ =
        writeln!(s, "| policy | map | setting | flow time (mean ± std [min, max]) | successes | paper form | oracle |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for b in &r.baselines {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {}/{} | {} | {} |",
            b.who,
            b.map_role,
            b.setting,
            spread(&b.flow_time),
            b.successes,
            b.instantiations,
            b.paper_form,
            b.oracle.map_or("-".into(), |o| format!("{:.1}", o.mean)),
        );
    }
    if let Some(g) = &r.general {
        let _ = writeln!(
            s,
            "\n## Map-general policy ({} observation) on maps training never saw\n",
            GENERAL_OBSERVATION.name()
        );
        if !g.summary.is_empty() {
            let _ = writeln!(
                s,
                "Every instantiation of every test map and training seed (an unfinished one counts as the cap {}). Test sets: `generated` = {} maps of `adversar maps generate --seed {}`, `reference` = the authors' maps with three start digits and a target (none used in training). Adversaries: the shadowing planner, and the policy's own learned adversary (the same seed's).\n",
                r.cap, g.test_maps, g.test_seed
            );
            let _ = writeln!(
                s,
                "| test set | adversary | policy | maps | finished | mean | median | worst | per-seed means | oracle | held by adversary | stalled in pocket |"
            );
            let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
            for m in &g.summary {
                let seeds: Vec<String> = m.per_seed.iter().map(|(seed, v)| format!("{seed}: {v:.1}")).collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {}/{} | {:.1} | {:.1} | {} | {} | {} | {} ({} unfinished) | {} ({} unfinished) |",
                    m.set,
                    m.adversary,
                    m.who,
                    m.maps,
                    m.finished,
                    m.instantiations,
                    m.mean,
                    m.median,
                    if m.finished < m.instantiations { format!(">{}", r.cap) } else { m.worst.to_string() },
                    seeds.join(", "),
                    m.oracle.map_or("-".into(), |o| format!("{o:.1}")),
                    m.held_by_adversary.0,
                    m.held_by_adversary.1,
                    m.stalled_in_pocket.0,
                    m.stalled_in_pocket.1,
                );
            }
            let _ = writeln!(
                s,
                "\nFailure modes, read off every instantiation's steps (`adversar::diagnose`): *held by adversary* = a searcher stood still beside an adversary for {} steps in a row or more (at a dead end's mouth, or trapped in one); *stalled in pocket* = otherwise, the team entered no new cell for {} steps in a row or more (oscillating where everything is visited).",
                adversar::diagnose::HELD_STEPS,
                adversar::diagnose::STALL_STEPS
            );
            let _ = writeln!(s, "\nPer held-out generated map, against the shadowing adversary:\n");
        }
        let _ = writeln!(
            s,
            "One policy per seed {:?}, each trained on {} generated 20x20 maps with random targets for {} steps ({:.0} s in all); tested on {} held-out maps (`adversar maps generate --seed {} --count {}`), each 12 instantiations against a shadowing adversary, with the seed's evaluation seed. Flow times are means over the seeds.\n",
            g.seeds, g.training_maps, g.steps, g.train_seconds, g.test_maps, g.test_seed, g.test_maps
        );
        let _ = writeln!(s, "| policy | mean flow time over held-out maps |");
        let _ = writeln!(s, "|---|---|");
        for (who, m) in &g.mean_over_maps {
            let _ = writeln!(s, "| {who} | {m:.1} |");
        }
        let _ = writeln!(
            s,
            "\nAhead of nearest-unvisited on {} of {} held-out maps (means over the seeds).\n",
            g.maps_ahead_of_nearest, g.test_maps
        );
        let _ = writeln!(s, "| seed | map-general, mean over held-out maps | nearest unvisited, same instantiations |");
        let _ = writeln!(s, "|---|---|---|");
        for p in &g.per_seed {
            let _ = writeln!(s, "| {} | {:.1} | {:.1} |", p.seed, p.general, p.nearest);
        }
        let _ =
            writeln!(s, "\n| map | policy | mean flow time (mean ± std [min, max] over seeds) | successes | oracle |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for row in &g.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {}/{} | {} |",
                row.map_role,
                row.who,
                spread(&row.flow_time),
                row.successes,
                row.instantiations,
                row.oracle.map_or("-".into(), |o| format!("{:.1}", o.mean))
            );
        }
    }
    let t = &r.timing;
    let _ = writeln!(s, "\n## Time and hardware\n");
    let _ = writeln!(
        s,
        "Case runs trained {:.0} s in all ({:.1} min), {:.0} environment steps/s; the last `adversar reproduce` invocation took {:.0} s wall-clock (training, evaluation, figures).",
        t.train_seconds,
        t.train_seconds / 60.0,
        t.steps_per_second,
        t.wall_seconds
    );
    let full = r.steps_per_run as f64 * t.runs.len() as f64 / t.steps_per_second.max(1e-9);
    let _ = writeln!(
        s,
        "At this rate, {} runs of {} steps train in {:.1} h (equal to the measurement when the runs above ran to their full length).",
        t.runs.len(),
        r.steps_per_run,
        full / 3600.0
    );
    let _ = writeln!(
        s,
        "Machine: {} logical cores, {}, {}.\n",
        t.cores,
        t.cpu.as_deref().unwrap_or("CPU model not readable"),
        t.os
    );
    let _ = writeln!(s, "| case | seed | steps | seconds |");
    let _ = writeln!(s, "|---|---|---|---|");
    for (case, seed, steps, secs) in &t.runs {
        let _ = writeln!(s, "| {case} | {seed} | {steps} | {secs:.0} |");
    }
    if !r.figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in &r.figures {
            let _ = writeln!(s, "- [`{f}`]({f})");
        }
    }
    s
}

fn spread(s: &Spread) -> String {
    format!("{:.1} ± {:.1} [{:.0}, {:.0}]", s.mean, s.std, s.min, s.max)
}

/// Writes `results.json` and `RESULTS.md` into `out`.
pub fn write(out: &Path, results: &Results) -> Result<()> {
    super::run::write_json(&out.join("results.json"), results)?;
    crate::checkpoint::write_atomic(&out.join("RESULTS.md"), markdown(results).as_bytes())
}

/// How `RESULTS.md` names an observation mode.
fn observation_name(mode: ObsMode) -> &'static str {
    match mode {
        ObsMode::Reference => "reference (the paper's, SPEC 1.7: no memory of visited cells)",
        ObsMode::Local => "local (beyond the paper: a window of walls and the agent's own visits)",
        ObsMode::Memory => {
            "memory (beyond the paper: a window of walls and the team's visits, and where the nearest unvisited cells lie)"
        }
    }
}
