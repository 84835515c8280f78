//! The goal searcher's verdicts on the held-out grid: per set, team size and opposition, its mean
//! flow time (per training seed, with spread) beside every planner's and the oracle's, over the
//! instantiations that some planner (nearest, frontier, lure) finishes; whether it finishes all of
//! those; the instantiations no planner finishes, apart, with the share of targets each team found
//! there; the lies criterion (one falsifying
//! adversary) and whether flow time falls with each added searcher wherever lure's does.

use std::fmt::Write as _;

use crate::experiment::Adversary;
use crate::summary::Spread;

use super::{Cell, Results};

/// The planners whose finishing makes an instantiation count.
const FINISHERS: [&str; 3] = ["nearest", "frontier", "lure"];
/// The planners in the tables' columns.
const PLANNERS: [&str; 4] = ["nearest", "nearest-trusting", "frontier", "lure"];
/// The margin the goal searcher must keep below lure and frontier.
pub const MARGIN: f64 = 0.9;

/// Flow times by (cell, searcher, policy) for quick lookup.
struct Index<'a> {
    results: &'a Results,
    /// `planner[cell][p]`: the planner's flow times in the cell (no policy: the cells without the
    /// learned adversary).
    planner: Vec<Vec<Option<&'a [Option<u32>]>>>,
    /// `goal[seed][cell]`.
    goal: Vec<Vec<Option<&'a [Option<u32>]>>>,
    /// The oracle's bound per cell.
    oracle: Vec<Option<&'a [Option<u32>]>>,
    /// Targets found per instantiation and of how many, as `planner` and `goal` are laid out
    /// (none in results written before they were counted).
    planner_found: Vec<Vec<Option<Found<'a>>>>,
    /// See `planner_found`.
    goal_found: Vec<Vec<Option<Found<'a>>>>,
}

/// A row's targets found per instantiation, and of how many.
type Found<'a> = (&'a [u32], u32);

/// The share of its targets that `found` holds for instantiation `k`, if the row counted them.
fn share(found: Option<Found<'_>>, k: usize) -> Option<f64> {
    let (found, of) = found?;
    Some(f64::from(*found.get(k)?) / f64::from(of.max(1)))
}

impl<'a> Index<'a> {
    fn new(results: &'a Results, seeds: usize) -> Self {
        let cells = results.cells.len();
        let mut planner = vec![vec![None; PLANNERS.len()]; cells];
        let mut goal = vec![vec![None; cells]; seeds];
        let mut oracle = vec![None; cells];
        let mut planner_found = vec![vec![None; PLANNERS.len()]; cells];
        let mut goal_found = vec![vec![None; cells]; seeds];
        for row in &results.rows {
            oracle[row.cell].get_or_insert(row.oracle.as_slice());
            let found = (!row.found.is_empty()).then_some((row.found.as_slice(), row.targets));
            if row.searcher == "goal" {
                if let Some(s) = row.policy.filter(|&s| s < seeds) {
                    goal[s][row.cell] = Some(row.flow_times.as_slice());
                    goal_found[s][row.cell] = found;
                }
            } else if let Some(p) = PLANNERS.iter().position(|n| *n == row.searcher)
                && planner[row.cell][p].is_none()
            {
                planner[row.cell][p] = Some(row.flow_times.as_slice());
                planner_found[row.cell][p] = found;
            }
        }
        Self { results, planner, goal, oracle, planner_found, goal_found }
    }

    /// Whether some planner of [`FINISHERS`] finished instantiation `k` of `cell`.
    fn solvable(&self, cell: usize, k: usize) -> bool {
        FINISHERS.iter().any(|f| {
            let p = PLANNERS.iter().position(|n| n == f).unwrap_or(0);
            self.planner[cell][p].and_then(|t| t.get(k).copied().flatten()).is_some()
        })
    }

    fn at(&self, times: Option<&[Option<u32>]>, k: usize) -> f64 {
        f64::from(times.and_then(|t| t.get(k).copied().flatten()).unwrap_or(self.results.cap))
    }
}

/// One group's figures.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// The group's name.
    pub group: String,
    /// The goal searcher's mean per seed over the solvable instantiations.
    pub goal: Option<Spread>,
    /// Each planner's mean over the same.
    pub planners: Vec<f64>,
    /// The oracle's mean bound over the same.
    pub oracle: f64,
    /// Solvable instantiations, and over every seed those the goal searcher left unfinished.
    pub solvable: usize,
    /// See `solvable`.
    pub goal_unfinished: usize,
    /// Instantiations no planner finishes, and over every seed those the goal searcher finished.
    pub unsolved: usize,
    /// See `unsolved`.
    pub goal_finished_unsolved: usize,
    /// Over the instantiations no planner finishes: the goal searcher's mean share of targets
    /// found per seed, and each planner's (none where the rows did not count them).
    pub unsolved_goal_share: Option<Spread>,
    /// See `unsolved_goal_share`.
    pub unsolved_planner_share: Vec<Option<f64>>,
}

impl Verdict {
    fn planner(&self, name: &str) -> f64 {
        PLANNERS.iter().position(|n| *n == name).map_or(f64::NAN, |p| self.planners[p])
    }

    /// The goal searcher's mean over `name`'s.
    pub fn ratio(&self, name: &str) -> f64 {
        self.goal.map_or(f64::NAN, |g| g.mean / self.planner(name))
    }

    /// Finishing everything solvable and at most [`MARGIN`] times each of `against`.
    pub fn holds(&self, against: &[&str]) -> bool {
        self.goal_unfinished == 0 && against.iter().all(|p| self.ratio(p) <= MARGIN)
    }
}

/// The verdict over the cells `keep` selects, for `seeds` goal searchers.
pub fn verdict(results: &Results, seeds: usize, group: &str, keep: &dyn Fn(&Cell) -> bool) -> Verdict {
    let index = Index::new(results, seeds);
    let mut per_seed = vec![(0.0, 0usize); seeds];
    let mut planners = vec![(0.0, 0usize); PLANNERS.len()];
    let mut oracle = (0.0, 0usize);
    let (mut solvable, mut unsolved, mut goal_unfinished, mut goal_finished_unsolved) = (0, 0, 0, 0);
    // Sums of shares of targets found over the unsolved instantiations, and how many were counted.
    let mut goal_share = vec![(0.0, 0usize); seeds];
    let mut planner_share = vec![(0.0, 0usize); PLANNERS.len()];
    let add = |acc: &mut (f64, usize), x: Option<f64>| {
        if let Some(x) = x {
            *acc = (acc.0 + x, acc.1 + 1);
        }
    };
    for (c, cell) in results.cells.iter().enumerate() {
        if !keep(cell) || index.goal.iter().all(|g| g[c].is_none()) {
            continue;
        }
        let n = index.goal.iter().filter_map(|g| g[c]).map(<[_]>::len).max().unwrap_or(0);
        for k in 0..n {
            let finished = |s: usize| index.goal[s][c].and_then(|t| t.get(k).copied().flatten()).is_some();
            if !index.solvable(c, k) {
                unsolved += 1;
                goal_finished_unsolved += (0..seeds).filter(|&s| finished(s)).count();
                for (s, acc) in goal_share.iter_mut().enumerate() {
                    add(acc, share(index.goal_found[s][c], k));
                }
                for (p, acc) in planner_share.iter_mut().enumerate() {
                    add(acc, share(index.planner_found[c][p], k));
                }
                continue;
            }
            solvable += 1;
            for (s, acc) in per_seed.iter_mut().enumerate() {
                acc.0 += index.at(index.goal[s][c], k);
                acc.1 += 1;
                goal_unfinished += usize::from(!finished(s));
            }
            if let Some(b) = index.oracle[c].and_then(|o| o.get(k).copied().flatten()) {
                oracle = (oracle.0 + f64::from(b), oracle.1 + 1);
            }
            for (p, acc) in planners.iter_mut().enumerate() {
                acc.0 += index.at(index.planner[c][p], k);
                acc.1 += 1;
            }
        }
    }
    let means: Vec<f64> = per_seed.iter().filter(|a| a.1 > 0).map(|a| a.0 / a.1 as f64).collect();
    Verdict {
        group: group.to_owned(),
        goal: Spread::of(&means),
        planners: planners.iter().map(|a| a.0 / a.1.max(1) as f64).collect(),
        oracle: oracle.0 / oracle.1.max(1) as f64,
        solvable,
        goal_unfinished,
        unsolved,
        goal_finished_unsolved,
        unsolved_goal_share: Spread::of(
            &goal_share.iter().filter(|a| a.1 > 0).map(|a| a.0 / a.1 as f64).collect::<Vec<_>>(),
        ),
        unsolved_planner_share: planner_share.iter().map(|a| (a.1 > 0).then(|| a.0 / a.1 as f64)).collect(),
    }
}

/// `GOAL.md`: the tables and the verdicts.
pub fn markdown(results: &Results, seeds: usize, by: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# The goal searcher on the held-out grid\n");
    let _ = writeln!(
        out,
        "Generated by {by}. Mean flow time over the instantiations that some planner (nearest, frontier, lure) \
         finishes within the cap ({} steps), the goal searcher's unfinished ones counted at the cap; the goal \
         searcher's mean is taken per training seed and given as mean ± standard deviation over the {seeds} seeds. \
         A row holds when the goal searcher finishes every such instantiation and its mean is at most {MARGIN}x \
         lure's and frontier's.\n",
        results.cap
    );
    for (dir, seed, steps) in &results.policies {
        let _ = writeln!(out, "- goal policy `{dir}`: training seed {seed}, {steps} steps");
    }
    for line in &results.skipped {
        let _ = writeln!(out, "- {line}");
    }
    let mut sets: Vec<String> = results.cells.iter().map(|c| c.set.clone()).collect();
    sets.dedup();
    let by_set: Vec<Verdict> = sets
        .iter()
        .map(|set| verdict(results, seeds, set, &|c: &Cell| c.set == *set && c.opposition != Adversary::Falsifying))
        .collect();
    table(&mut out, "set (no adversary, shadowing, learned)", &by_set);
    let mut teams: Vec<usize> = results.cells.iter().map(|c| c.searchers).collect();
    teams.sort_unstable();
    teams.dedup();
    let by_team: Vec<Verdict> = teams
        .iter()
        .map(|&k| {
            verdict(results, seeds, &format!("{k} searchers"), &|c: &Cell| {
                c.searchers == k && c.opposition != Adversary::Falsifying
            })
        })
        .collect();
    table(&mut out, "team size (no adversary, shadowing, learned)", &by_team);
    let oppositions = [Adversary::None, Adversary::SHADOW, Adversary::Learned, Adversary::Falsifying];
    let by_opposition: Vec<Verdict> = oppositions
        .iter()
        .map(|&o| verdict(results, seeds, crate::experiment::in_tables(o), &|c: &Cell| c.opposition == o))
        .filter(|v| v.solvable > 0)
        .collect();
    table(&mut out, "opposition", &by_opposition);
    let lies = verdict(results, seeds, "one falsifying adversary", &|c: &Cell| {
        c.opposition == Adversary::Falsifying && c.adversaries == 1
    });
    let lies_hold =
        lies.goal_unfinished == 0 && lies.ratio("nearest-trusting") <= MARGIN && lies.ratio("frontier") <= MARGIN;
    let _ = writeln!(
        out,
        "\n### Lies\n\nAgainst one falsifying adversary at radius 4: {} nearest-trusting's, {} frontier's, {} lure's; \
         {} of {} plays that some planner finishes left unfinished: {}.",
        ratio(lies.ratio("nearest-trusting")),
        ratio(lies.ratio("frontier")),
        ratio(lies.ratio("lure")),
        lies.goal_unfinished,
        lies.solvable * lies.goal.map_or(0, |g| g.n),
        if lies_hold { "holds" } else { "does not hold" }
    );
    scaling(&mut out, results, seeds, &sets);
    let all = verdict(results, seeds, "every cell", &|_| true);
    let _ = writeln!(
        out,
        "\n### Unsolved by every planner\n\n{} instantiations no planner finishes; the goal searcher finished {} of \
         their {} plays over the seeds.",
        all.unsolved,
        all.goal_finished_unsolved,
        all.unsolved * seeds
    );
    unsolved(&mut out, &by_set, &by_opposition);
    out
}

/// The instantiations no planner finishes, by set and by opposition: the share of targets each
/// team found there, and whether the goal searcher's is at least the best planner's.
fn unsolved(out: &mut String, by_set: &[Verdict], by_opposition: &[Verdict]) {
    let rows: Vec<&Verdict> = by_set.iter().chain(by_opposition).filter(|v| v.unsolved > 0).collect();
    if rows.is_empty() {
        return;
    }
    if rows.iter().all(|v| v.unsolved_goal_share.is_none()) {
        let _ = writeln!(
            out,
            "\nThese rows do not count the targets found (written before they were): run goal evaluate again."
        );
        return;
    }
    let _ = writeln!(
        out,
        "\nThe share of targets found there (mean over the instantiations; the goal searcher's per seed, mean ± sd); \
         it holds when the goal searcher's is at least the best planner's.\n\n| group | unsolved | goal | {} | holds |\n|---|---|---|{}---|",
        PLANNERS.join(" | "),
        "---|".repeat(PLANNERS.len())
    );
    for v in rows {
        let share = |x: Option<f64>| x.map_or("–".to_owned(), |x| format!("{x:.2}"));
        let best = v.unsolved_planner_share.iter().flatten().copied().fold(f64::NAN, f64::max);
        let goal = v.unsolved_goal_share.map_or("–".to_owned(), |g| format!("{:.2} ± {:.2}", g.mean, g.std));
        let holds = v.unsolved_goal_share.is_some_and(|g| best.is_nan() || g.mean >= best);
        let planners: Vec<String> = v.unsolved_planner_share.iter().map(|&x| share(x)).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {goal} | {} | {} |",
            v.group,
            v.unsolved,
            planners.join(" | "),
            if holds { "yes" } else { "no" }
        );
    }
}

fn ratio(r: f64) -> String {
    if r.is_finite() { format!("{r:.2}x") } else { "–".to_owned() }
}

fn table(out: &mut String, title: &str, rows: &[Verdict]) {
    let _ = writeln!(out, "\n### By {title}\n");
    let _ = writeln!(
        out,
        "| group | goal | {} | oracle | goal / lure | goal / frontier | goal unfinished | holds |",
        PLANNERS.join(" | ")
    );
    let _ = writeln!(out, "|---|---|{}---|---|---|---|---|", "---|".repeat(PLANNERS.len()));
    for v in rows {
        let goal = v.goal.map_or("–".to_owned(), |g| format!("{:.1} ± {:.1}", g.mean, g.std));
        let planners: Vec<String> = v.planners.iter().map(|m| format!("{m:.1}")).collect();
        let _ = writeln!(
            out,
            "| {} | {goal} | {} | {:.1} | {} | {} | {} of {} | {} |",
            v.group,
            planners.join(" | "),
            v.oracle,
            ratio(v.ratio("lure")),
            ratio(v.ratio("frontier")),
            v.goal_unfinished,
            v.solvable * v.goal.map_or(0, |g| g.n),
            if v.holds(&["lure", "frontier"]) { "yes" } else { "no" }
        );
    }
}

/// Whether the goal searcher's flow time falls with each added searcher wherever lure's does, per
/// set (no adversary).
fn scaling(out: &mut String, results: &Results, seeds: usize, sets: &[String]) {
    let _ = writeln!(
        out,
        "\n### Team size (no adversary)\n\n| set | goal by team size | lure by team size | holds |\n|---|---|---|---|"
    );
    let mut teams: Vec<usize> = results.cells.iter().map(|c| c.searchers).collect();
    teams.sort_unstable();
    teams.dedup();
    for set in sets {
        let v: Vec<Verdict> = teams
            .iter()
            .map(|&k| {
                verdict(results, seeds, set, &|c: &Cell| {
                    c.set == *set && c.searchers == k && c.opposition == Adversary::None
                })
            })
            .collect();
        let goal: Vec<f64> = v.iter().map(|x| x.goal.map_or(f64::NAN, |g| g.mean)).collect();
        let lure: Vec<f64> = v.iter().map(|x| x.planner("lure")).collect();
        let holds = (1..goal.len()).all(|k| lure[k] >= lure[k - 1] || goal[k] < goal[k - 1]);
        let show = |xs: &[f64]| xs.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(", ");
        let _ = writeln!(out, "| {set} | {} | {} | {} |", show(&goal), show(&lure), if holds { "yes" } else { "no" });
    }
}

#[cfg(test)]
mod tests {
    use super::super::{RESULTS_FORMAT, Row};
    use super::*;

    /// One cell of two instantiations with 3 targets; no planner finishes the second.
    fn results(goal_found: u32) -> Results {
        let row = |searcher: &str, policy, flow: [Option<u32>; 2], found: [u32; 2]| Row {
            cell: 0,
            searcher: searcher.to_owned(),
            policy,
            flow_times: flow.to_vec(),
            oracle: vec![Some(5), Some(6)],
            adversary_moves: None,
            found: found.to_vec(),
            targets: 3,
        };
        let mut rows: Vec<Row> =
            PLANNERS.iter().map(|p| row(p, None, [Some(40), None], [3, if *p == "lure" { 2 } else { 1 }])).collect();
        rows.push(row("goal", Some(0), [Some(30), None], [3, goal_found]));
        let cell = Cell {
            set: "maze-16".into(),
            map: "m".into(),
            searchers: 1,
            adversaries: 1,
            opposition: Adversary::SHADOW,
            seed: 1,
        };
        Results {
            format: RESULTS_FORMAT.into(),
            policies: Vec::new(),
            cap: 100,
            cells: vec![cell],
            rows,
            skipped: Vec::new(),
        }
    }

    #[test]
    fn unsolved_instantiations_are_judged_by_the_share_of_targets_found_against_the_best_planner() {
        let v = verdict(&results(2), 1, "all", &|_| true);
        assert_eq!((v.solvable, v.unsolved), (1, 1));
        assert_eq!(v.goal.unwrap().mean, 30.0, "the unsolved instantiation is not in the mean");
        assert!((v.unsolved_goal_share.unwrap().mean - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(v.unsolved_planner_share[3], Some(2.0 / 3.0), "lure found 2 of 3");
        assert!(
            markdown(&results(2), 1, "test")
                .contains("| maze-16 | 1 | 0.67 ± 0.00 | 0.33 | 0.33 | 0.33 | 0.67 | yes |")
        );
        assert!(
            markdown(&results(1), 1, "test").contains("| maze-16 | 1 | 0.33 ± 0.00 | 0.33 | 0.33 | 0.33 | 0.67 | no |")
        );
    }
}
