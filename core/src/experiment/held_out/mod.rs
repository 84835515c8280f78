//! The shared searcher's held-out grid, as `shared evaluate`, `goal evaluate` and `reproduce` play
//! it: the sets (every family at each size from seeds training never drew, and the reference maps a
//! front end reads), their cells (a map, a team of 1-4 searchers, no, one or two adversaries of each
//! opposition), one searcher's row in a cell, and the tables and verdicts over the rows. Every
//! cell's instantiations depend on the cell's seed alone, so rows played in separate processes (one
//! per training seed, one for the planners) join into one table; every cell of a map has the map's
//! seed, so teams and oppositions on it are compared on the same instantiations. Front ends keep the
//! files, the threads and the progress.
//!
//! - [`figures`]: one searcher's figures over a group of cells, shared by the tables.
//! - [`report`]: the summary tables by set, team and opposition.
//! - [`paired`]: the paired tables: what each adversary costs the planners, and team size.
//! - [`judge`]: the goal searcher's verdicts against the planners.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::adversary::Adversary;
use super::any_team::{GRID_ADVERSARIES, Searcher, SharedPolicy, play, play_goal, scenario};
use crate::eval::EvalConfig;
use crate::goal::GoalNet;
use crate::map::{Family, GenerateConfig, Map, generate};
use crate::{Result, rng};

pub mod figures;
pub mod judge;
pub mod paired;
pub mod report;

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

/// A set's name and its named maps.
pub type Set = (String, Vec<(String, Map)>);

/// The generated sets of `spec`: each named family at each side, `spec.maps` maps each, in
/// [`Family::ALL`]'s order.
pub fn generated_sets(spec: &GridSpec) -> Result<Vec<Set>> {
    let mut sets = Vec::new();
    let named = spec.families.iter().map(|f| Family::parse(f)).collect::<Result<Vec<_>>>()?;
    for (f, family) in Family::ALL.into_iter().enumerate() {
        if !named.contains(&family) || spec.maps == 0 {
            continue;
        }
        for &side in &spec.sizes {
            let cfg = GenerateConfig::square(family, side, GENERATED_AGENTS, GENERATED_TARGETS);
            let stream = HELD_OUT_SEED + 100 * f as u64 + side as u64;
            let maps = (0..spec.maps)
                .map(|k| Ok((format!("{}_{k}", family.name()), generate(&cfg, &mut rng::stream(stream, k as u64))?)))
                .collect::<Result<Vec<_>>>()?;
            sets.push((format!("{}-{side}", family.name()), maps));
        }
    }
    Ok(sets)
}

/// Who plays one row: a searcher, the shared policy it (or the learned adversary) plays with and
/// its index, and the goal searcher's networks and index when it is the goal searcher.
#[derive(Debug, Clone, Copy)]
pub struct Entrant<'a> {
    /// The searcher.
    pub searcher: Searcher,
    /// The shared policy and its index.
    pub shared: Option<(usize, SharedPolicy<'a>)>,
    /// The goal searcher's networks and index.
    pub goal: Option<(usize, &'a Arc<GoalNet>)>,
}

/// `player`'s row in cell `c` (`cell`, on `map`) over `spec`'s instantiations; `greedy`: the goal
/// searcher takes its most probable goal.
pub fn play_row(spec: &GridSpec, c: usize, cell: &Cell, map: &Map, player: Entrant<'_>, greedy: bool) -> Result<Row> {
    let name = format!("{}/{}", cell.set, cell.map);
    let scenario = scenario(&name, map, cell.searchers, cell.adversaries, cell.opposition)?;
    let cfg = EvalConfig { envs: spec.instantiations, cap: spec.cap, seed: cell.seed, record: None };
    let shared = player.shared.map(|(_, p)| p);
    let report = match player.goal {
        Some((_, net)) => play_goal(&scenario, net, greedy, cell.opposition, shared, &cfg)?,
        None => play(&scenario, player.searcher, cell.opposition, shared, &cfg)?,
    };
    let adversary_moves = (cell.opposition == Adversary::Learned).then(|| report.adversary_moves());
    Ok(Row {
        cell: c,
        searcher: player.searcher.name().to_owned(),
        policy: player.goal.map(|(g, _)| g).or(player.shared.map(|(p, _)| p)),
        flow_times: report.flow_times,
        oracle: report.oracle,
        adversary_moves,
        found: report.found,
        targets: report.targets,
    })
}

/// Every (set, map, team, opposition) cell, with its evaluation seed: the map's, so that two
/// cells of a map differ only in their team and opposition. Their instantiations are the same
/// where the start cells are (every opposition of one team size); where the team size differs, the
/// targets are drawn from the same stream among candidates that leave out the other start cells.
pub fn cells(spec: &GridSpec, sets: &[(String, Vec<(String, Map)>)]) -> Vec<Cell> {
    let mut cells = Vec::new();
    let mut map_index = 0;
    for (set, maps) in sets {
        for (name, _) in maps {
            let seed = rng::stream_seed(spec.seed, map_index);
            map_index += 1;
            for &searchers in &spec.searchers {
                let mut teams = vec![(0, Adversary::None)];
                for adversaries in [1, 2] {
                    teams.extend(GRID_ADVERSARIES.iter().map(|&o| (adversaries, o)));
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
