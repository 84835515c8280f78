//! `RESULTS.md` of `adversar shared evaluate`: every searcher's mean flow time with its spread over
//! the training seeds, per set, per team size and per opposition, beside the oracle, whether the
//! shared searcher finished everything at or below frontier's mean, and the paired judgments of
//! `paired` (the learned adversary against shadow, flow time against team size).

use std::fmt::Write as _;

use crate::experiment::{Adversary, Searcher};
use crate::summary::Spread;
use serde::{Deserialize, Serialize};

use super::figures::{Figures, figures, mean, oracle, sets, spread_cell};
use super::paired::{self, AdversaryRow, ScalingRow};
use super::{Cell, Results};

/// A row of a table: its name and which cells it covers.
type Group = (String, Box<dyn Fn(&Cell) -> bool>);

/// A [`Group`] of the cells `keep` selects.
fn group(name: impl Into<String>, keep: impl Fn(&Cell) -> bool + 'static) -> Group {
    (name.into(), Box::new(keep))
}

/// The searchers of the tables, in column order (the learned one first).
fn searchers() -> [&'static str; 5] {
    Searcher::IN_TABLES.map(Searcher::name)
}

/// One row of a table: a group of cells, every searcher's figures over it and the verdict.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SummaryRow {
    /// The group (a set, a team size, an opposition).
    pub group: String,
    /// The shared searcher's mean flow time per training seed.
    pub shared_per_seed: Vec<f64>,
    /// Their mean and standard deviation.
    pub shared: Option<Spread>,
    /// The shared searcher's instantiations finished, and played.
    pub shared_finished: (usize, usize),
    /// Each planner's (`nearest`, `nearest-trusting`, `frontier`, `lure`) mean over the seeds, with
    /// its spread across them, and its unfinished instantiations (no spread: a table made before
    /// the planner was played).
    pub planners: Vec<(String, Option<Spread>, usize)>,
    /// The oracle's mean bound.
    pub oracle: Option<f64>,
    /// Every shared instantiation finished and its mean at or below frontier's.
    pub at_or_below_frontier: bool,
}

/// The rows of a table over `groups`, leaving out groups with no shared instantiation.
fn summary(results: &Results, groups: &[Group]) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for (name, keep) in groups {
        let names = searchers();
        let figs: Vec<Figures> = names.iter().map(|s| figures(results, s, keep.as_ref())).collect();
        let frontier = names.iter().position(|s| *s == "frontier").expect("frontier is a column of the tables");
        if figs[0].finished.1 == 0 {
            continue;
        }
        let all_finished = figs[0].finished.0 == figs[0].finished.1;
        rows.push(SummaryRow {
            group: name.clone(),
            shared_per_seed: figs[0].per_seed.clone(),
            shared: Spread::of(&figs[0].per_seed),
            shared_finished: figs[0].finished,
            planners: names[1..]
                .iter()
                .zip(&figs[1..])
                .map(|(s, f)| ((*s).to_owned(), Spread::of(&f.per_seed), f.finished.1 - f.finished.0))
                .collect(),
            oracle: oracle(results, keep.as_ref()),
            at_or_below_frontier: all_finished && mean(&figs[0]) <= mean(&figs[frontier]),
        });
    }
    rows
}

/// One table: a row per group, the searchers' figures, the oracle and the verdict.
fn table(out: &mut String, results: &Results, title: &str, groups: &[Group]) {
    render(out, title, &summary(results, groups));
}

/// A table of `rows` under a third-level heading `title`.
pub fn render(out: &mut String, title: &str, rows: &[SummaryRow]) {
    let _ = writeln!(out, "\n### {title}\n");
    let _ = writeln!(
        out,
        "| {title} | shared (mean ± std over seeds) | shared finished | nearest | nearest-trusting | frontier | lure | oracle | shared <= frontier, all finished |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for row in rows {
        let planners: Vec<String> = row
            .planners
            .iter()
            .map(|(_, s, unfinished)| {
                let note = if *unfinished > 0 { format!(" ({unfinished} unfinished)") } else { String::new() };
                format!("{}{note}", spread_cell(s.as_ref()))
            })
            .collect();
        let planner = |k: usize| planners.get(k).map_or("-", String::as_str);
        let _ = writeln!(
            out,
            "| {} | {} | {}/{} | {} | {} | {} | {} | {} | {} |",
            row.group,
            spread_cell(row.shared.as_ref()),
            row.shared_finished.0,
            row.shared_finished.1,
            planner(0),
            planner(1),
            planner(2),
            planner(3),
            row.oracle.map_or("-".into(), |o| format!("{o:.1}")),
            if row.at_or_below_frontier { "yes" } else { "**no**" },
        );
    }
}

/// The tables' rows, as `reproduce`'s `results.json` carries them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tables {
    /// A row per set.
    pub by_set: Vec<SummaryRow>,
    /// A row per team size.
    pub by_team: Vec<SummaryRow>,
    /// A row per number and kind of adversaries.
    pub by_opposition: Vec<SummaryRow>,
    /// The learned adversary against the shadowing one, per set and adversary count.
    #[serde(default)]
    pub adversaries: Vec<AdversaryRow>,
    /// Flow time against team size, per set.
    #[serde(default)]
    pub scaling: Vec<ScalingRow>,
}

fn set_groups(results: &Results) -> Vec<Group> {
    sets(results)
        .into_iter()
        .map(|s| {
            let name = s.clone();
            group(s, move |c: &Cell| c.set == name)
        })
        .collect()
}

fn team_groups(results: &Results) -> Vec<Group> {
    let mut teams: Vec<usize> = results.cells.iter().map(|c| c.searchers).collect();
    teams.sort_unstable();
    teams.dedup();
    teams.iter().map(|&k| group(format!("{k} searchers"), move |c: &Cell| c.searchers == k)).collect()
}

fn opposition_groups() -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    for adversaries in [0usize, 1, 2] {
        for o in [Adversary::None, Adversary::SHADOW, Adversary::Learned, Adversary::Falsifying] {
            let keep = move |c: &Cell| c.adversaries == adversaries && c.opposition == o;
            groups.push(group(format!("{adversaries} x {}", crate::experiment::in_tables(o)), keep));
        }
    }
    groups
}

/// The rows of the set, team and opposition tables.
pub fn tables(results: &Results) -> Tables {
    Tables {
        by_set: summary(results, &set_groups(results)),
        by_team: summary(results, &team_groups(results)),
        by_opposition: summary(results, &opposition_groups()),
        adversaries: paired::adversary_rows(results),
        scaling: paired::scaling_rows(results),
    }
}

/// The whole `RESULTS.md`, saying it was generated by `by`.
pub fn markdown(results: &Results, by: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# The shared searcher on held-out sets\n");
    out.push_str(&body(results, by));
    out
}

/// `RESULTS.md` without its title: the tables, under third-level headings.
pub fn body(results: &Results, by: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Generated by {by}. Mean flow time (steps until every target is found) over every \
         instantiation of the group, an unfinished one counted as the cap ({} steps); the shared searcher's mean is \
         taken per training seed and given as mean ± standard deviation over the {} seeds. Classical searchers face \
         each seed's learned adversary in the `learned` cells, so their figures have a spread there too. Every \
         searcher plays the same instantiations (targets) in a cell; the oracle knows the targets.\n",
        results.cap,
        results.policies.len()
    );
    for (dir, seed, steps) in &results.policies {
        let _ = writeln!(out, "- policy `{dir}`: training seed {seed}, {steps} steps");
    }
    for line in &results.skipped {
        let _ = writeln!(out, "- {line}");
    }
    adversary_moves(&mut out, results);
    table(&mut out, results, "set", &set_groups(results));
    table(&mut out, results, "team", &team_groups(results));
    table(&mut out, results, "adversaries", &opposition_groups());
    paired::render_scaling(&mut out, &paired::scaling_rows(results));
    paired::render_adversaries(&mut out, &paired::adversary_rows(results));
    let sets = sets(results);
    for set in &sets {
        let groups: Vec<Group> = crate::experiment::GRID_ADVERSARIES
            .iter()
            .copied()
            .chain([Adversary::None])
            .map(|o| {
                let name = set.clone();
                group(crate::experiment::in_tables(o), move |c: &Cell| c.set == name && c.opposition == o)
            })
            .collect();
        table(&mut out, results, &format!("{set} by opposition"), &groups);
    }
    out
}

/// What each policy's learned adversary plays, in one number: the share of its moves in the
/// `learned` cells (against every searcher) that the shadowing adversary would have made.
fn adversary_moves(out: &mut String, results: &Results) {
    for (p, (dir, _, _)) in results.policies.iter().enumerate() {
        let [all, shadow] = results
            .rows
            .iter()
            .filter(|r| r.policy == Some(p))
            .filter_map(|r| r.adversary_moves)
            .fold([0, 0], |[m, s], [rm, rs]| [m + rm, s + rs]);
        if all > 0 {
            let share = 100.0 * shadow as f64 / all as f64;
            let _ = writeln!(
                out,
                "- policy `{dir}`'s adversary makes the shadowing adversary's move on {share:.1}% of its {all} moves"
            );
        }
    }
}
