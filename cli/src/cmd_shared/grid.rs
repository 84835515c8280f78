//! The shared searcher's held-out grid, as `shared evaluate` and `reproduce` both play it: the sets
//! (every family at each size from seeds training never drew, and the reference maps), their
//! cells (a map, a team of 1-4 searchers, no, one or two adversaries of each opposition), and the
//! rows each searcher leaves in a cell. Every cell's instantiations depend on the cell's seed
//! alone, so rows played in separate processes (one per training seed, one for the planners) join
//! into one table; every cell of a map has the map's seed, so teams and oppositions on it are
//! compared on the same instantiations.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use adversar::eval::EvalConfig;
use adversar::experiment::{self, Adversary, Searcher, SharedPolicy};
use adversar::goal::GoalNet;
use adversar::map::{Family, GenerateConfig, generate};
use adversar::train::PolicyManifest;
use adversar::{Map, rng};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

/// Seeds of the held-out generated maps: family `f` at side `s` draws map `k` from stream
/// `(HELD_OUT_SEED + 100 f + s, k)`. Training draws its maps from another stream of its own seed.
const HELD_OUT_SEED: u64 = 0x5EED_7E57_0000;
/// Start cells a held-out generated map is made with (refitted to each team).
const GENERATED_AGENTS: usize = 6;
/// Targets of a held-out generated map.
const GENERATED_TARGETS: usize = 2;
/// `results.json`'s format.
pub const RESULTS_FORMAT: &str = "adversar-shared-results/1";

/// Which sets and cells a grid holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Held-out generated maps per family and size (0: none).
    pub maps: usize,
    /// Map sides of the generated sets.
    pub sizes: Vec<usize>,
    /// Families of the generated sets, by name.
    pub families: Vec<String>,
    /// Team sizes (searchers).
    pub searchers: Vec<usize>,
    /// Instantiations (target placements) per cell.
    pub instantiations: usize,
    /// Steps after which an instantiation counts as unfinished.
    pub cap: u32,
    /// Evaluation seed.
    pub seed: u64,
    /// Every cell of a map plays the map's seed (always true when written by this version). A grid
    /// recorded without it gave each cell a seed of its own; its rows cannot join new ones, so a
    /// `reproduce` folder holding one is refused by its plan check.
    #[serde(default)]
    pub paired_maps: bool,
}

/// The grid's flags, which `shared evaluate` and `goal evaluate` share.
#[derive(Debug, Clone, clap::Args)]
pub struct GridArgs {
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
}

impl GridArgs {
    /// The grid these flags name.
    pub fn spec(&self) -> GridSpec {
        GridSpec {
            maps: self.maps,
            sizes: self.sizes.clone(),
            families: self.families.clone(),
            searchers: self.searchers.clone(),
            instantiations: self.instantiations,
            cap: self.cap,
            seed: self.seed,
            paired_maps: true,
        }
    }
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
    pub opposition: Adversary,
    /// The cell's evaluation seed: its map's, the same for every searcher, team and opposition.
    pub seed: u64,
}

/// One searcher's result in one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Index into the cells.
    pub cell: usize,
    /// `shared`, `goal`, or the name of a planner of `experiment::Searcher::CLASSICAL`.
    pub searcher: String,
    /// The policy (training seed index) whose networks played, if any did: a goal searcher's own
    /// index in a `goal` row.
    pub policy: Option<usize>,
    /// Flow time per instantiation, `None` when unfinished within the cap.
    pub flow_times: Vec<Option<u32>>,
    /// The oracle's bound per instantiation.
    pub oracle: Vec<Option<u32>>,
    /// In a cell of the learned adversary: its moves, and how many of them the shadowing adversary
    /// would have made in the same place (over every instantiation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adversary_moves: Option<[u64; 2]>,
    /// Targets found per instantiation (spoofed ones are not found), and of how many; empty in
    /// results written before they were counted.
    #[serde(default)]
    pub found: Vec<u32>,
    /// See `found`.
    #[serde(default)]
    pub targets: u32,
}

/// `results.json`: the grid's cells and every row played in them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Results {
    /// Always [`RESULTS_FORMAT`].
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

/// A shared policy read from its folder.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The folder, as given.
    pub dir: String,
    /// Its manifest (with a `shared` section).
    pub manifest: PolicyManifest,
    /// Its safetensors bytes.
    pub weights: Vec<u8>,
}

impl Loaded {
    /// Reads the shared policy in `dir`; a policy without a `shared` section is refused.
    pub fn read(dir: &Path) -> Result<Self> {
        let manifest = crate::policy_dir::manifest(dir)?;
        if manifest.shared.is_none() {
            bail!("{}: not a shared policy (train one with `adversar shared train`)", dir.display());
        }
        let path = dir.join("policy.safetensors");
        let weights = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        Ok(Self { dir: dir.display().to_string(), manifest, weights })
    }
}

/// The held-out sets and their cells.
#[derive(Debug, Clone)]
pub struct Grid {
    /// What it was made from.
    pub spec: GridSpec,
    /// Each set's name and its named maps.
    sets: Vec<(String, Vec<(String, Map)>)>,
    /// Every (set, map, team, opposition) cell.
    pub cells: Vec<Cell>,
    /// Sets left out, with why.
    pub skipped: Vec<String>,
}

/// Which rows to play: each given policy's own, and the planners' outside the learned cells.
#[derive(Debug, Clone, Copy)]
pub struct Which<'a> {
    /// `(policy index, policy)`: its searcher in every cell, and the planners against its learned
    /// adversary in the `learned` cells.
    pub policies: &'a [(usize, &'a Loaded)],
    /// `(index, networks)` of goal searchers: each one's row in every cell (the `learned` cells only
    /// where a shared policy is given, whose adversary the first one plays).
    pub goals: &'a [(usize, &'a Arc<GoalNet>)],
    /// The planners in the cells without a learned adversary.
    pub planners: bool,
    /// The learned networks take their most probable action.
    pub greedy: bool,
    /// Say nothing about progress (else a bar on a terminal, a line every twentieth of the work
    /// otherwise).
    pub quiet: bool,
}

impl Grid {
    /// The grid of `spec`: its generated sets, and the reference maps in `reference` when it is
    /// named and a folder (else a line in [`Grid::skipped`] says why they are left out).
    pub fn new(spec: &GridSpec, reference: Option<&Path>) -> Result<Self> {
        let mut sets = Vec::new();
        let named = spec.families.iter().map(|f| Family::parse(f)).collect::<adversar::Result<Vec<_>>>()?;
        for (f, family) in Family::ALL.into_iter().enumerate() {
            if !named.contains(&family) || spec.maps == 0 {
                continue;
            }
            for &side in &spec.sizes {
                let cfg = GenerateConfig::square(family, side, GENERATED_AGENTS, GENERATED_TARGETS);
                let stream = HELD_OUT_SEED + 100 * f as u64 + side as u64;
                let maps = (0..spec.maps)
                    .map(|k| {
                        Ok((format!("{}_{k}", family.name()), generate(&cfg, &mut rng::stream(stream, k as u64))?))
                    })
                    .collect::<Result<Vec<_>>>()?;
                sets.push((format!("{}-{side}", family.name()), maps));
            }
        }
        let mut skipped = Vec::new();
        match reference {
            None => skipped.push("reference set left out: not part of this grid".to_owned()),
            Some(dir) if !dir.is_dir() => {
                skipped.push(format!("reference set left out: {}", adversar::reference::missing_reference_maps(dir)));
            }
            Some(dir) => sets.push(("reference".to_owned(), reference_set(dir, &mut skipped)?)),
        }
        let cells = cells(spec, &sets);
        Ok(Self { spec: spec.clone(), sets, cells, skipped })
    }

    /// The reference maps' folder a grid reads when none is named: `ADVERSAR_REFERENCE_MAPS`,
    /// else `../shared/reference/maps`.
    pub fn default_reference() -> PathBuf {
        adversar::reference::reference_maps_dir(
            std::env::var_os(adversar::reference::REFERENCE_MAPS_VAR).as_deref(),
            Path::new("."),
        )
    }

    /// Plays the rows `which` selects on every core (`RAYON_NUM_THREADS`), in cell order. The
    /// first failure stops the rest and is returned, naming its cell.
    pub fn play(&self, which: Which<'_>) -> Result<Vec<Row>> {
        let jobs = self.jobs(which);
        if !which.quiet {
            let (cells, n) = (self.cells.len(), self.spec.instantiations);
            eprintln!("{cells} cells, {} evaluations of {n} instantiations", jobs.len());
        }
        let maps: std::collections::HashMap<(&str, &str), &Map> = self
            .sets
            .iter()
            .flat_map(|(set, maps)| maps.iter().map(move |(name, m)| ((set.as_str(), name.as_str()), m)))
            .collect();
        let next = AtomicUsize::new(0);
        let rows = Mutex::new(vec![None; jobs.len()]);
        let failure = Mutex::new(None);
        let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
        let bar = if which.quiet || !terminal {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new(jobs.len() as u64)
        };
        let lines = !which.quiet && !terminal;
        let (done, every, started) = (AtomicUsize::new(0), jobs.len().div_ceil(20).max(1), std::time::Instant::now());
        std::thread::scope(|scope| {
            for _ in 0..crate::threads::requested() {
                scope.spawn(|| {
                    loop {
                        let j = next.fetch_add(1, Ordering::SeqCst);
                        let Some(&(c, searcher, policy, goal)) = jobs.get(j) else { break };
                        let cell = &self.cells[c];
                        let result = (|| -> Result<Row> {
                            let map = maps[&(cell.set.as_str(), cell.map.as_str())];
                            let name = format!("{}/{}", cell.set, cell.map);
                            let scenario =
                                experiment::scenario(&name, map, cell.searchers, cell.adversaries, cell.opposition)?;
                            let cfg = EvalConfig {
                                envs: self.spec.instantiations,
                                cap: self.spec.cap,
                                seed: cell.seed,
                                record: None,
                            };
                            let shared = policy.map(|(_, p): (usize, &Loaded)| SharedPolicy {
                                manifest: &p.manifest,
                                weights: &p.weights,
                                greedy: which.greedy,
                            });
                            let report = match goal {
                                Some((_, net)) => {
                                    experiment::play_goal(&scenario, net, which.greedy, cell.opposition, shared, &cfg)
                                }
                                None => experiment::play(&scenario, searcher, cell.opposition, shared, &cfg),
                            }
                            .with_context(|| {
                                format!(
                                    "{name}: {} searchers, {}",
                                    cell.searchers,
                                    experiment::in_tables(cell.opposition)
                                )
                            })?;
                            let adversary_moves =
                                (cell.opposition == Adversary::Learned).then(|| report.adversary_moves());
                            Ok(Row {
                                cell: c,
                                searcher: searcher.name().to_owned(),
                                policy: goal.map(|(g, _)| g).or(policy.map(|(p, _)| p)),
                                flow_times: report.flow_times,
                                oracle: report.oracle,
                                adversary_moves,
                                found: report.found,
                                targets: report.targets,
                            })
                        })();
                        match result {
                            Ok(row) => rows.lock().expect("rows")[j] = Some(row),
                            Err(e) => {
                                failure.lock().expect("failure").get_or_insert(e);
                                next.store(jobs.len(), Ordering::SeqCst);
                                break;
                            }
                        }
                        bar.inc(1);
                        let finished = done.fetch_add(1, Ordering::SeqCst) + 1;
                        if lines && (finished.is_multiple_of(every) || finished == jobs.len()) {
                            let secs = started.elapsed().as_secs_f64();
                            eprintln!("{finished}/{} evaluations done ({secs:.0} s)", jobs.len());
                        }
                    }
                });
            }
        });
        bar.finish_and_clear();
        if let Some(e) = failure.into_inner().expect("failure") {
            return Err(e);
        }
        Ok(rows.into_inner().expect("rows").into_iter().flatten().collect())
    }

    /// `(cell, searcher, policy)` of every row `which` selects, cell by cell.
    fn jobs<'a>(&self, which: Which<'a>) -> Vec<Job<'a>> {
        let mut jobs = Vec::new();
        for (c, cell) in self.cells.iter().enumerate() {
            jobs.extend(which.policies.iter().map(|&(p, l)| (c, Searcher::Learned, Some((p, l)), None)));
            let adversary = which.policies.first().copied();
            if cell.opposition != Adversary::Learned || adversary.is_some() {
                jobs.extend(which.goals.iter().map(|&(g, net)| (c, Searcher::Goal, adversary, Some((g, net)))));
            }
            for s in Searcher::CLASSICAL {
                if cell.opposition == Adversary::Learned {
                    jobs.extend(which.policies.iter().map(|&(p, l)| (c, s, Some((p, l)), None)));
                } else if which.planners {
                    jobs.push((c, s, None, None));
                }
            }
        }
        jobs
    }

    /// The table of `rows` played by `policies` (in index order).
    pub fn results(&self, policies: &[&Loaded], rows: Vec<Row>) -> Results {
        Results {
            format: RESULTS_FORMAT.into(),
            policies: policies.iter().map(|p| (p.dir.clone(), p.manifest.seed, p.manifest.steps)).collect(),
            cap: self.spec.cap,
            cells: self.cells.clone(),
            rows,
            skipped: self.skipped.clone(),
        }
    }
}

/// The reference maps in `dir` with at least one target, by name; a line in `skipped` for each
/// map left out.
fn reference_set(dir: &Path, skipped: &mut Vec<String>) -> Result<Vec<(String, Map)>> {
    let mut maps = Vec::new();
    for path in crate::load::map_files(dir)? {
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map");
        let name = stem.trim_end_matches("_multi").to_owned();
        let map = crate::load::map(&path)?;
        if map.targets().is_empty() {
            skipped.push(format!("reference map {name} left out: it has no target, so no flow time"));
            continue;
        }
        maps.push((name, map));
    }
    Ok(maps)
}

/// One row to play: its cell, its searcher, the shared policy (index and networks) it plays with
/// and the goal searcher's networks (index and networks) when it is the goal searcher.
type Job<'a> = (usize, Searcher, Option<(usize, &'a Loaded)>, Option<(usize, &'a Arc<GoalNet>)>);

/// Every (set, map, team, opposition) cell, with its evaluation seed: the map's, so that two
/// cells of a map differ only in their team and opposition. Their instantiations are the same
/// where the start cells are (every opposition of one team size); where the team size differs, the
/// targets are drawn from the same stream among candidates that leave out the other start cells.
fn cells(spec: &GridSpec, sets: &[(String, Vec<(String, Map)>)]) -> Vec<Cell> {
    let mut cells = Vec::new();
    let mut map_index = 0;
    for (set, maps) in sets {
        for (name, _) in maps {
            let seed = rng::stream_seed(spec.seed, map_index);
            map_index += 1;
            for &searchers in &spec.searchers {
                let mut teams = vec![(0, Adversary::None)];
                for adversaries in [1, 2] {
                    teams.extend(experiment::GRID_ADVERSARIES.iter().map(|&o| (adversaries, o)));
                }
                for (adversaries, opposition) in teams {
                    cells.push(Cell { set: set.clone(), map: name.clone(), searchers, adversaries, opposition, seed });
                }
            }
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_of_a_map_plays_the_maps_seed_and_maps_differ() {
        let map = Map::parse("#####\n#1 A#\n#2  #\n#####\n").unwrap();
        let two = vec![("a".to_owned(), map.clone()), ("b".to_owned(), map.clone())];
        let sets = vec![("s".to_owned(), two), ("t".to_owned(), vec![("c".to_owned(), map)])];
        let spec = GridSpec {
            maps: 1,
            sizes: vec![16],
            families: Vec::new(),
            searchers: vec![1, 2],
            instantiations: 1,
            cap: 10,
            seed: 5,
            paired_maps: true,
        };
        let cells = cells(&spec, &sets);
        assert_eq!(cells.len(), 3 * 2 * 7, "maps x teams x (none + 2 x 3 oppositions)");
        let seeds = |name: &str| {
            let mut s: Vec<u64> = cells.iter().filter(|c| c.map == name).map(|c| c.seed).collect();
            s.dedup();
            s
        };
        let (a, b, c) = (seeds("a"), seeds("b"), seeds("c"));
        assert_eq!((a.len(), b.len(), c.len()), (1, 1, 1), "one seed per map");
        assert!(a[0] != b[0] && b[0] != c[0] && a[0] != c[0], "each map its own seed");
    }
}
