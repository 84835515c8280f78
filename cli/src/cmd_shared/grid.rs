//! The held-out grid's front end for `shared evaluate`, `goal evaluate` and `reproduce`: its flags,
//! the reference maps read from their folder beside the core's generated sets
//! (`adversar::experiment::held_out`), shared policies read from their folders, and the rows played
//! on every core with progress.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use adversar::Map;
use adversar::experiment::held_out::{self, Entrant, Set};
pub use adversar::experiment::held_out::{Cell, GridSpec, RESULTS_FORMAT, Results, Row};
use adversar::experiment::{self, Adversary, OwnedPlayer, Searcher, TrainedPolicy};
use adversar::goal::GoalNet;
use anyhow::{Context, Result, bail};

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

/// The shared policy in the folder `dir`, as the core's [`TrainedPolicy`] named by the folder; a
/// policy that is not a shared one is refused.
pub fn read_shared(dir: &Path) -> Result<TrainedPolicy> {
    let policy = match crate::policy_dir::read_player(&dir.display().to_string())? {
        OwnedPlayer::Trained(t) => t,
        OwnedPlayer::Classical(name) => bail!("{name}: not a policy folder"),
    };
    policy.shared(false)?;
    Ok(policy)
}

/// The held-out sets and their cells.
#[derive(Debug, Clone)]
pub struct Grid {
    /// What it was made from.
    pub spec: GridSpec,
    /// Each set's name and its named maps.
    sets: Vec<Set>,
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
    pub policies: &'a [(usize, &'a TrainedPolicy)],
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
        let mut sets = held_out::generated_sets(spec)?;
        let mut skipped = Vec::new();
        match reference {
            None => skipped.push("reference set left out: not part of this grid".to_owned()),
            Some(dir) if !dir.is_dir() => {
                skipped.push(format!("reference set left out: {}", adversar::reference::missing_reference_maps(dir)));
            }
            Some(dir) => sets.push(("reference".to_owned(), reference_set(dir, &mut skipped)?)),
        }
        let cells = held_out::cells(spec, &sets);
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
                        let map = maps[&(cell.set.as_str(), cell.map.as_str())];
                        let shared =
                            policy.map(|(p, t): (usize, &TrainedPolicy)| t.shared(which.greedy).map(|s| (p, s)));
                        let result = shared
                            .transpose()
                            .and_then(|shared| {
                                let entrant = Entrant { searcher, shared, goal };
                                held_out::play_row(&self.spec, c, cell, map, entrant, which.greedy)
                            })
                            .with_context(|| {
                                format!(
                                    "{}/{}: {} searchers, {}",
                                    cell.set,
                                    cell.map,
                                    cell.searchers,
                                    experiment::in_tables(cell.opposition)
                                )
                            });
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
    pub fn results(&self, policies: &[&TrainedPolicy], rows: Vec<Row>) -> Results {
        Results {
            format: RESULTS_FORMAT.into(),
            policies: policies
                .iter()
                .map(|p| p.team_manifest().map_or((p.name.clone(), 0, 0), |m| (p.name.clone(), m.seed, m.steps)))
                .collect(),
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
type Job<'a> = (usize, Searcher, Option<(usize, &'a TrainedPolicy)>, Option<(usize, &'a Arc<GoalNet>)>);
