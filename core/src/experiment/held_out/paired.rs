//! The grid's paired judgments beside the frontier verdict: whether each policy's learned
//! adversary slows the planners more than the shadowing adversary on the same instantiations,
//! and whether flow time falls as searchers are added.

use std::fmt::Write as _;

use crate::experiment::Adversary;
use crate::summary::Spread;
use serde::{Deserialize, Serialize};

use super::figures::{figures, mean, sets, spread_cell};
use super::{Cell, Results};

/// The planners an adversary is judged against.
const PLANNERS: [&str; 2] = ["frontier", "nearest"];

/// One planner's mean flow time against the shadowing adversary and against the learned one, with
/// their spread over the training seeds (the shadowing adversary's rows are the same for every
/// seed, so its spread is nil).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Slowed {
    /// `frontier` or `nearest`.
    pub planner: String,
    /// Against the shadowing adversary.
    pub shadow: Option<Spread>,
    /// Against each seed's learned adversary.
    pub learned: Option<Spread>,
}

/// A set (or every set) at one adversary count: how much each adversary slows the planners.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AdversaryRow {
    /// A set, or `all`.
    pub group: String,
    /// Adversaries in the team's way.
    pub adversaries: usize,
    /// Each planner of [`PLANNERS`].
    pub planners: Vec<Slowed>,
    /// The learned adversary's mean is above the shadowing one's for every planner: an adversary
    /// worth fearing, on this group.
    pub feared: bool,
}

/// A set (or every set): the mean flow time of the shared searcher and of frontier at each team
/// size, over every opposition.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScalingRow {
    /// A set, or `all`.
    pub group: String,
    /// The team sizes, ascending.
    pub searchers: Vec<usize>,
    /// The shared searcher's mean over its seeds at each team size.
    pub shared: Vec<f64>,
    /// Frontier's mean at each team size.
    pub frontier: Vec<f64>,
    /// The shared searcher's mean falls with every searcher added.
    pub shared_falls: bool,
    /// Frontier's does.
    pub frontier_falls: bool,
}

/// The groups both judgments are made on: each set, then every set together.
fn groups(results: &Results) -> Vec<(String, Option<String>)> {
    let mut groups: Vec<(String, Option<String>)> = sets(results).into_iter().map(|s| (s.clone(), Some(s))).collect();
    groups.push(("all".into(), None));
    groups
}

fn in_group(set: &Option<String>, cell: &Cell) -> bool {
    set.as_ref().is_none_or(|s| *s == cell.set)
}

/// The adversary comparison, a row per group and adversary count with both adversaries played.
pub fn adversary_rows(results: &Results) -> Vec<AdversaryRow> {
    let mut rows = Vec::new();
    for (name, set) in groups(results) {
        for adversaries in [1, 2] {
            let against = |planner: &str, o: Adversary| {
                let set = set.clone();
                let keep = move |c: &Cell| in_group(&set, c) && c.adversaries == adversaries && c.opposition == o;
                Spread::of(&figures(results, planner, &keep).per_seed)
            };
            let planners: Vec<Slowed> = PLANNERS
                .iter()
                .map(|&p| Slowed {
                    planner: p.to_owned(),
                    shadow: against(p, Adversary::SHADOW),
                    learned: against(p, Adversary::Learned),
                })
                .collect();
            if planners.iter().any(|s| s.shadow.is_none() || s.learned.is_none()) {
                continue;
            }
            let feared =
                planners.iter().all(|s| s.learned.as_ref().map(|l| l.mean) > s.shadow.as_ref().map(|s| s.mean));
            rows.push(AdversaryRow { group: name.clone(), adversaries, planners, feared });
        }
    }
    rows
}

/// Whether `means` falls strictly at every step.
fn falls(means: &[f64]) -> bool {
    means.windows(2).all(|w| w[1] < w[0])
}

/// Flow time against team size, a row per group with more than one team size.
pub fn scaling_rows(results: &Results) -> Vec<ScalingRow> {
    let mut searchers: Vec<usize> = results.cells.iter().map(|c| c.searchers).collect();
    searchers.sort_unstable();
    searchers.dedup();
    if searchers.len() < 2 {
        return Vec::new();
    }
    let mut rows = Vec::new();
    for (name, set) in groups(results) {
        let at = |searcher: &str, k: usize| {
            let set = set.clone();
            let f = figures(results, searcher, &move |c: &Cell| in_group(&set, c) && c.searchers == k);
            (!f.per_seed.is_empty()).then(|| mean(&f))
        };
        let shared: Option<Vec<f64>> = searchers.iter().map(|&k| at("shared", k)).collect();
        let frontier: Option<Vec<f64>> = searchers.iter().map(|&k| at("frontier", k)).collect();
        if let (Some(shared), Some(frontier)) = (shared, frontier) {
            rows.push(ScalingRow {
                group: name,
                searchers: searchers.clone(),
                shared_falls: falls(&shared),
                frontier_falls: falls(&frontier),
                shared,
                frontier,
            });
        }
    }
    rows
}

fn verdict(yes: bool) -> &'static str {
    if yes { "yes" } else { "**no**" }
}

/// The adversary comparison under a third-level heading.
pub fn render_adversaries(out: &mut String, rows: &[AdversaryRow]) {
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "\n### the learned adversary against the shadowing one\n\nThe planners' mean flow time against each, on the \
         same instantiations (every opposition of a team on a map plays the map's seed).\n"
    );
    let _ = writeln!(
        out,
        "| set | adversaries | frontier, shadow | frontier, learned | nearest, shadow | nearest, learned | learned slows both more |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for row in rows {
        let cells: Vec<String> = row
            .planners
            .iter()
            .flat_map(|s| [spread_cell(s.shadow.as_ref()), spread_cell(s.learned.as_ref())])
            .collect();
        let _ =
            writeln!(out, "| {} | {} | {} | {} |", row.group, row.adversaries, cells.join(" | "), verdict(row.feared));
    }
}

/// Flow time against team size under a third-level heading.
pub fn render_scaling(out: &mut String, rows: &[ScalingRow]) {
    let Some(first) = rows.first() else { return };
    let sizes: Vec<String> = first.searchers.iter().map(usize::to_string).collect();
    let _ = writeln!(
        out,
        "\n### flow time as searchers are added\n\nMean over every opposition at {} searchers; the shared searcher's \
         is the mean over its seeds.\n",
        sizes.join(", ")
    );
    let _ = writeln!(out, "| set | shared | frontier | shared falls | frontier falls |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    let series = |v: &[f64]| v.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(" / ");
    for row in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            row.group,
            series(&row.shared),
            series(&row.frontier),
            verdict(row.shared_falls),
            verdict(row.frontier_falls)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::Row;
    use super::*;

    fn cell(searchers: usize, adversaries: usize, opposition: Adversary) -> Cell {
        Cell { set: "rooms-16".into(), map: "rooms_0".into(), searchers, adversaries, opposition, seed: 7 }
    }

    fn row(cell: usize, searcher: &str, policy: Option<usize>, flow_times: &[u32]) -> Row {
        Row {
            cell,
            searcher: searcher.into(),
            policy,
            flow_times: flow_times.iter().map(|&t| Some(t)).collect(),
            oracle: vec![Some(1); flow_times.len()],
            adversary_moves: None,
            found: Vec::new(),
            targets: 0,
        }
    }

    #[test]
    fn an_adversary_is_feared_where_it_slows_both_planners_more_and_teams_scale_where_each_searcher_helps() {
        let cells = vec![
            cell(1, 0, Adversary::None),
            cell(1, 1, Adversary::SHADOW),
            cell(1, 1, Adversary::Learned),
            cell(2, 0, Adversary::None),
        ];
        let mut rows = vec![
            row(0, "frontier", None, &[100]),
            row(0, "shared", Some(0), &[90]),
            row(0, "shared", Some(1), &[110]),
            row(1, "frontier", None, &[200]),
            row(1, "nearest", None, &[300]),
            row(3, "frontier", None, &[60]),
            row(3, "shared", Some(0), &[70]),
            row(3, "shared", Some(1), &[130]),
        ];
        // Seed 0's adversary slows both planners more than shadow, seed 1's only frontier.
        for (p, frontier, nearest) in [(0, 260, 400), (1, 240, 200)] {
            rows.push(row(2, "frontier", Some(p), &[frontier]));
            rows.push(row(2, "nearest", Some(p), &[nearest]));
        }
        let results = Results {
            format: String::new(),
            policies: vec![("a".into(), 0, 1), ("b".into(), 1, 1)],
            cap: 1000,
            cells,
            rows,
            skipped: Vec::new(),
        };
        let adversary = adversary_rows(&results);
        assert_eq!(adversary.len(), 2, "rooms-16 and all, one adversary only");
        let frontier = &adversary[0].planners[0];
        assert_eq!((frontier.shadow.as_ref().unwrap().mean, frontier.learned.as_ref().unwrap().mean), (200.0, 250.0));
        assert_eq!(adversary[0].planners[1].learned.as_ref().unwrap().mean, 300.0);
        assert!(!adversary[0].feared, "nearest is slowed as much by either on average");

        let scaling = scaling_rows(&results);
        assert_eq!(scaling[0].searchers, vec![1, 2]);
        // Shared at one searcher: (90 + 110) / 2 over no adversary only (it played no other cell).
        assert_eq!(scaling[0].shared, vec![100.0, 100.0]);
        assert!(!scaling[0].shared_falls, "level is not falling");
        assert!(scaling[0].frontier_falls, "frontier: (100 + 200 + 250) / 3 then 60");
        let mut md = String::new();
        render_adversaries(&mut md, &adversary);
        render_scaling(&mut md, &scaling);
        assert!(
            md.contains("| rooms-16 | 1 | 200.0 ± 0.0 | 250.0 ± 14.1 | 300.0 ± 0.0 | 300.0 ± 141.4 | **no** |"),
            "{md}"
        );
        assert!(md.contains("| rooms-16 | 100.0 / 100.0 | 183.3 / 60.0 | **no** | yes |"), "{md}");
    }
}
