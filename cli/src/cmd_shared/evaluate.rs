//! `adversar shared evaluate`: shared policies (one per training seed) and the classical searchers on
//! held-out sets, every family at each size from seeds training never drew and every reference map,
//! for teams of 1-4 searchers against no, one and two adversaries (shadowing, learned, falsifying
//! within radius 4), with the oracle; `results.json` holds every cell, `RESULTS.md` the tables.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use adversar::eval::EvalConfig;
use adversar::experiment::{self, Opposition, Searcher, SharedPolicy};
use adversar::map::{Family, GenerateConfig, generate};
use adversar::train::{Case, Check, CheckAdversary, PolicyBytes, PolicyManifest};
use adversar::{Map, rng};
use anyhow::{Context, Result, bail};
use clap::Args;
use serde::{Deserialize, Serialize};

use super::report;

/// Seeds of the held-out generated maps: family `f` at side `s` draws map `k` from stream
/// `(HELD_OUT_SEED + 100 f + s, k)`. Training draws its maps from another stream of its own seed.
const HELD_OUT_SEED: u64 = 0x5EED_7E57_0000;
/// Start cells a held-out generated map is made with (refitted to each team).
const GENERATED_AGENTS: usize = 6;
/// Targets of a held-out generated map.
const GENERATED_TARGETS: usize = 2;

/// The held-out sets: each a name and its named maps.
type Sets = Vec<(String, Vec<(String, Map)>)>;

/// `adversar shared evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// A shared policy folder, once per training seed.
    #[arg(long = "policy", required = true)]
    policies: Vec<PathBuf>,
    /// Output folder: `results.json` and `RESULTS.md`.
    #[arg(long)]
    out: PathBuf,
    /// Held-out generated maps per family and size (0: the reference maps alone).
    #[arg(long, default_value_t = 2)]
    maps: usize,
    /// Map sides of the generated sets.
    #[arg(long, value_delimiter = ',', default_value = "16,20,32")]
    sizes: Vec<usize>,
    /// Families of the generated sets (`bars`, `rooms`, `maze`, `caves`); a family's maps are the
    /// same whichever others are named.
    #[arg(long, value_delimiter = ',', default_value = "bars,rooms,maze,caves")]
    families: Vec<String>,
    /// Team sizes (searchers).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4")]
    searchers: Vec<usize>,
    /// Instantiations (target placements) per cell.
    #[arg(long, default_value_t = 4)]
    instantiations: usize,
    /// Steps after which an instantiation counts as unfinished.
    #[arg(long, default_value_t = 3000)]
    cap: u32,
    /// Evaluation seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also ship the first policy into this folder (as `pretrained/shared`): its weights and its
    /// manifest with the table's overall figures and a short check that the tests replay.
    #[arg(long)]
    ship: Option<PathBuf>,
    /// The learned networks take their most probable action instead of sampling one.
    #[arg(long)]
    greedy: bool,
    /// The reference maps folder (default: `ADVERSAR_REFERENCE_MAPS`, else `../shared/reference/maps`);
    /// without it the reference set is left out, with one line saying so.
    #[arg(long)]
    reference_maps: Option<PathBuf>,
}

/// One cell of the grid: a map of a set, a team and an opposition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// The set: `<family>-<side>` or `reference`.
    pub set: String,
    /// The map's name.
    pub map: String,
    /// Searchers.
    pub searchers: usize,
    /// Adversaries.
    pub adversaries: usize,
    /// What the adversaries do.
    pub opposition: Opposition,
    /// The cell's evaluation seed, the same for every searcher.
    pub seed: u64,
}

/// One searcher's result in one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Index into the cells.
    pub cell: usize,
    /// `shared`, `nearest`, `nearest-trusting` or `frontier`.
    pub searcher: String,
    /// The policy (training seed index) whose networks played, if any did.
    pub policy: Option<usize>,
    /// Flow time per instantiation, `None` when unfinished within the cap.
    pub flow_times: Vec<Option<u32>>,
    /// The oracle's bound per instantiation.
    pub oracle: Vec<Option<u32>>,
}

/// `results.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Results {
    /// Always `adversar-shared-results/1`.
    pub format: String,
    /// The policy folders, in index order, with their training seeds and steps.
    pub policies: Vec<(String, u64, u64)>,
    /// The cap of an instantiation.
    pub cap: u32,
    /// Every cell.
    pub cells: Vec<Cell>,
    /// Every searcher's row.
    pub rows: Vec<Row>,
    /// Sets that could not be evaluated, with why.
    pub skipped: Vec<String>,
}

/// Runs the evaluation and writes the results.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    let mut loaded = Vec::new();
    for dir in &args.policies {
        let manifest = crate::policy_dir::manifest(dir)?;
        if manifest.shared.is_none() {
            bail!("{}: not a shared policy (train one with `adversar shared train`)", dir.display());
        }
        let path = dir.join("policy.safetensors");
        let weights = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        loaded.push((dir.display().to_string(), manifest, weights));
    }
    let (sets, skipped) = test_maps(args)?;
    for line in &skipped {
        eprintln!("{line}");
    }
    let cells = grid(args, &sets);
    let jobs: Vec<(usize, Searcher, Option<usize>)> = cells
        .iter()
        .enumerate()
        .flat_map(|(c, cell)| {
            let per_policy = |s| (0..loaded.len()).map(move |p| (c, s, Some(p)));
            let mut jobs: Vec<_> = per_policy(Searcher::Learned).collect();
            for s in Searcher::CLASSICAL {
                if cell.opposition == Opposition::Learned {
                    jobs.extend(per_policy(s));
                } else {
                    jobs.push((c, s, None));
                }
            }
            jobs
        })
        .collect();
    eprintln!("{} cells, {} evaluations of {} instantiations", cells.len(), jobs.len(), args.instantiations);
    let maps: std::collections::HashMap<(&str, &str), &Map> = sets
        .iter()
        .flat_map(|(set, maps)| maps.iter().map(move |(name, m)| ((set.as_str(), name.as_str()), m)))
        .collect();
    let next = AtomicUsize::new(0);
    let rows = Mutex::new(vec![None; jobs.len()]);
    let failure = Mutex::new(None);
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    // Without a terminal the bar is hidden: a line every twentieth of the grid says how far it is.
    let lines = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let (done, every, started) = (AtomicUsize::new(0), jobs.len().div_ceil(20).max(1), std::time::Instant::now());
    std::thread::scope(|scope| {
        for _ in 0..crate::threads::requested() {
            scope.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(c, searcher, policy)) = jobs.get(j) else { break };
                    let cell = &cells[c];
                    let result = (|| -> Result<Row> {
                        let map = maps[&(cell.set.as_str(), cell.map.as_str())];
                        let name = format!("{}/{}", cell.set, cell.map);
                        let scenario =
                            experiment::scenario(&name, map, cell.searchers, cell.adversaries, cell.opposition)?;
                        let cfg =
                            EvalConfig { envs: args.instantiations, cap: args.cap, seed: cell.seed, record: None };
                        let shared = policy.map(|p| SharedPolicy {
                            manifest: &loaded[p].1,
                            weights: &loaded[p].2,
                            greedy: args.greedy,
                        });
                        let report = experiment::play(&scenario, searcher, cell.opposition, shared, &cfg)
                            .with_context(|| {
                                format!("{name}: {} searchers, {}", cell.searchers, cell.opposition.name())
                            })?;
                        Ok(Row {
                            cell: c,
                            searcher: searcher.name().to_owned(),
                            policy,
                            flow_times: report.flow_times,
                            oracle: report.oracle,
                        })
                    })();
                    match result {
                        Ok(row) => rows.lock().expect("rows")[j] = Some(row),
                        Err(e) => {
                            failure.lock().expect("failure").get_or_insert(e);
                            break;
                        }
                    }
                    bar.inc(1);
                    let finished = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if lines && (finished.is_multiple_of(every) || finished == jobs.len()) {
                        eprintln!(
                            "{finished}/{} evaluations done ({:.0} s)",
                            jobs.len(),
                            started.elapsed().as_secs_f64()
                        );
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let rows: Vec<Row> = rows.into_inner().expect("rows").into_iter().flatten().collect();
    let policies =
        loaded.iter().map(|(dir, m, _): &(String, PolicyManifest, Vec<u8>)| (dir.clone(), m.seed, m.steps)).collect();
    let results = Results { format: "adversar-shared-results/1".into(), policies, cap: args.cap, cells, rows, skipped };
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let json = args.out.join("results.json");
    std::fs::write(&json, serde_json::to_string_pretty(&results)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    let md = args.out.join("RESULTS.md");
    std::fs::write(&md, report::markdown(&results)).with_context(|| format!("cannot write {}", md.display()))?;
    println!("{}\n{}", json.display(), md.display());
    if let Some(dir) = &args.ship {
        let (name, manifest, weights) = &loaded[0];
        ship(dir, &results, manifest, weights, name)?;
        println!("shipped {name} into {}", dir.display());
    }
    Ok(())
}

/// Writes policy 0 into `dir` with the table's overall figures for it (`results.shared_summary`,
/// the line the page shows) and the short check `tests/tests/pretrained.rs` replays.
fn ship(dir: &Path, results: &Results, manifest: &PolicyManifest, weights: &[u8], name: &str) -> Result<()> {
    let overall = |searcher: &str| {
        let (mut sum, mut n, mut finished) = (0.0, 0usize, 0usize);
        for row in results.rows.iter().filter(|r| r.searcher == searcher && r.policy.is_none_or(|p| p == 0)) {
            for t in &row.flow_times {
                sum += f64::from(t.unwrap_or(results.cap));
                n += 1;
                finished += usize::from(t.is_some());
            }
        }
        (sum / n.max(1) as f64, finished, n)
    };
    let (mean, finished, instantiations) = overall("shared");
    let summary = serde_json::json!({
        "mean": mean,
        "finished": finished,
        "instantiations": instantiations,
        "frontier": overall("frontier").0,
        "nearest": overall("nearest").0,
        "cap": results.cap,
    });
    let policy = PolicyBytes { manifest, weights, name };
    let check = Check::measure(Case::Iv, CheckAdversary::Own, policy, None)?;
    let mut shipped = manifest.clone();
    let mut evaluation = shipped.evaluation.take().unwrap_or_else(|| serde_json::json!({}));
    evaluation["check"] = serde_json::to_value(&check)?;
    evaluation["results"] = serde_json::json!({ "shared_summary": summary });
    shipped.evaluation = Some(evaluation);
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    crate::checkpoint::write_atomic(&dir.join("policy.safetensors"), weights)?;
    crate::checkpoint::write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&shipped)?.as_bytes())
}

/// The held-out sets: every family at every size, and the reference maps when found; the sets
/// left out, with why.
fn test_maps(args: &EvaluateArgs) -> Result<(Sets, Vec<String>)> {
    let mut sets = Vec::new();
    let named = args.families.iter().map(|f| Family::parse(f)).collect::<adversar::Result<Vec<_>>>()?;
    for (f, family) in Family::ALL.into_iter().enumerate() {
        // `--maps 0` leaves the generated sets out.
        if !named.contains(&family) || args.maps == 0 {
            continue;
        }
        for &side in &args.sizes {
            let cfg = GenerateConfig {
                rows: side,
                cols: side,
                agents: GENERATED_AGENTS,
                targets: GENERATED_TARGETS,
                family,
                ..GenerateConfig::paper()
            };
            let stream = HELD_OUT_SEED + 100 * f as u64 + side as u64;
            let maps = (0..args.maps)
                .map(|k| Ok((format!("{}_{k}", family.name()), generate(&cfg, &mut rng::stream(stream, k as u64))?)))
                .collect::<Result<Vec<_>>>()?;
            sets.push((format!("{}-{side}", family.name()), maps));
        }
    }
    let dir = args.reference_maps.clone().unwrap_or_else(|| {
        adversar::reference::reference_maps_dir(
            std::env::var_os(adversar::reference::REFERENCE_MAPS_VAR).as_deref(),
            Path::new("."),
        )
    });
    let mut skipped = Vec::new();
    if dir.is_dir() {
        let mut maps = Vec::new();
        for path in crate::load::map_files(&dir)? {
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map").trim_end_matches("_multi").to_owned();
            let map = crate::load::map(&path)?;
            if map.targets().is_empty() {
                skipped.push(format!("reference map {name} left out: it has no target, so no flow time"));
                continue;
            }
            maps.push((name, map));
        }
        sets.push(("reference".to_owned(), maps));
    } else {
        skipped.push(format!("reference set left out: {}", adversar::reference::missing_reference_maps(&dir)));
    }
    Ok((sets, skipped))
}

/// Every (set, map, team, opposition) cell, with its evaluation seed.
fn grid(args: &EvaluateArgs, sets: &Sets) -> Vec<Cell> {
    let mut cells = Vec::new();
    for (set, maps) in sets {
        for (name, _) in maps {
            for &searchers in &args.searchers {
                let mut teams = vec![(0, Opposition::None)];
                for adversaries in [1, 2] {
                    teams.extend(Opposition::WITH_ADVERSARIES.iter().map(|&o| (adversaries, o)));
                }
                for (adversaries, opposition) in teams {
                    let seed = rng::stream_seed(args.seed, cells.len() as u64);
                    cells.push(Cell { set: set.clone(), map: name.clone(), searchers, adversaries, opposition, seed });
                }
            }
        }
    }
    cells
}
