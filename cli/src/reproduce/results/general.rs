//! The map-general policy's part of the results: its rows per held-out generated map against the
//! shadowing adversary, the means over those maps, and the summary of every (test set, adversary,
//! player) over all maps, instantiations and seeds: finished, mean, median, worst, failure modes.

use adversar::diagnose::FailureMode;
use adversar::eval::EvalReport;
use adversar::experiment::Adversary;
use adversar::summary::Spread;
use anyhow::{Context, Result};

use super::schema::{General, GeneralSeed, Row, Summary, row};
use crate::reproduce::layout::{self, MapEval};
use crate::reproduce::names::{Classical, GeneralSearcher, TestSet};
use crate::reproduce::plan::{GENERAL_TEST_MAPS, GENERAL_TEST_SEED, GENERAL_TRAIN_MAPS, Plan};

/// One evaluation of the map-general policy's `eval.json`, its strings parsed.
struct GeneralEval {
    set: TestSet,
    opponent: Adversary,
    player: GeneralSearcher,
    /// The test map's name.
    map: String,
    report: EvalReport,
}

impl GeneralEval {
    /// Files written before there were several test sets and adversaries name neither: those
    /// were the generated maps against the shadowing adversary.
    fn parse(e: MapEval) -> Result<Self> {
        Ok(Self {
            set: e.set.as_deref().map_or(Ok(TestSet::Generated), TestSet::parse)?,
            opponent: e.adversary.as_deref().map_or(Ok(Adversary::SHADOW), Adversary::parse)?,
            player: GeneralSearcher::parse(&e.setting)?,
            map: e.map_role,
            report: e.report,
        })
    }
}

/// `(player, held-out map's name)`: the key of the map-general policy's rows.
type PlayerOnMap = (GeneralSearcher, String);

/// The map-general policy's rows: for each `(player, map)` one report per training seed, in seed
/// order, then the means over maps.
pub fn general(plan: &Plan) -> Result<General> {
    let mut reports: Vec<(PlayerOnMap, Vec<(u64, EvalReport)>)> = Vec::new();
    let mut by_seed = Vec::new();
    let (mut steps, mut train_seconds) = (0, 0.0);
    for &seed in &plan.seeds {
        let dir = plan.general_dir(seed);
        let path = layout::eval_file(&dir);
        let evals = layout::read_evals(&path)?
            .into_iter()
            .map(GeneralEval::parse)
            .collect::<Result<Vec<_>>>()
            .with_context(|| path.display().to_string())?;
        if let Some(t) = layout::read_timing(&dir) {
            steps = t.steps;
            train_seconds += t.train_seconds;
        }
        for e in evals.iter().filter(|e| e.set == TestSet::Generated && e.opponent == Adversary::SHADOW) {
            let key = (e.player, e.map.clone());
            match reports.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((seed, e.report.clone())),
                None => reports.push((key, vec![(seed, e.report.clone())])),
            }
        }
        by_seed.push((seed, evals));
    }
    let rows: Vec<(GeneralSearcher, Row)> = reports
        .iter()
        .map(|((who, map), reports)| (*who, row(who.name(), "shadow adversary", map, reports, None, plan.cap)))
        .collect();
    // Mean over the held-out maps of `who`'s flow time: over the seeds, or of one seed.
    let mean_of = |who: GeneralSearcher, seed: Option<u64>| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|(p, _)| *p == who)
            .filter_map(|(_, r)| match seed {
                None => Some(r.flow_time.mean),
                Some(seed) => r.per_seed.iter().find(|p| p.seed == seed).map(|p| p.mean_all),
            })
            .collect();
        Spread::of(&v).map_or(f64::NAN, |s| s.mean)
    };
    let nearest = GeneralSearcher::Classical(Classical::Nearest);
    let mean_over_maps = GeneralSearcher::ALL.iter().map(|&w| (w.name().to_owned(), mean_of(w, None))).collect();
    let maps_ahead_of_nearest = rows
        .iter()
        .filter(|(p, _)| *p == GeneralSearcher::General)
        .filter(|(_, g)| {
            rows.iter().any(|(p, n)| *p == nearest && n.map_role == g.map_role && g.flow_time.mean < n.flow_time.mean)
        })
        .count();
    // Each seed's mean over the held-out maps, the general policy against nearest-unvisited.
    let per_seed = plan
        .seeds
        .iter()
        .map(|&seed| GeneralSeed {
            seed,
            general: mean_of(GeneralSearcher::General, Some(seed)),
            nearest: mean_of(nearest, Some(seed)),
        })
        .collect();
    Ok(General {
        training_maps: GENERAL_TRAIN_MAPS,
        test_maps: GENERAL_TEST_MAPS,
        test_seed: GENERAL_TEST_SEED,
        seeds: plan.seeds.clone(),
        steps,
        train_seconds,
        rows: rows.into_iter().map(|(_, r)| r).collect(),
        mean_over_maps,
        maps_ahead_of_nearest,
        per_seed,
        summary: summaries(&by_seed, plan.cap),
    })
}

/// The summaries of every (test set, adversary, player) in the general runs' evaluations, in the
/// order they first appear.
fn summaries(by_seed: &[(u64, Vec<GeneralEval>)], cap: u32) -> Vec<Summary> {
    let mut keys: Vec<(TestSet, Adversary, GeneralSearcher)> = Vec::new();
    for (_, evals) in by_seed {
        for e in evals {
            let key = (e.set, e.opponent, e.player);
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    keys.into_iter()
        .map(|(set, adversary, who)| {
            let mut all = Vec::new();
            let mut oracle = Vec::new();
            let mut modes = Vec::new();
            let mut per_seed = Vec::new();
            let mut maps = 0;
            for (seed, evals) in by_seed {
                let mine: Vec<&GeneralEval> =
                    evals.iter().filter(|e| e.set == set && e.opponent == adversary && e.player == who).collect();
                maps = maps.max(mine.len());
                let flows: Vec<u32> =
                    mine.iter().flat_map(|e| e.report.flow_times.iter().map(|f| f.unwrap_or(cap))).collect();
                if !flows.is_empty() {
                    per_seed.push((*seed, mean(&flows)));
                }
                all.extend(mine.iter().flat_map(|e| e.report.flow_times.iter().copied()));
                oracle.extend(mine.iter().flat_map(|e| e.report.oracle.iter().flatten().copied()));
                modes.extend(mine.iter().flat_map(|e| {
                    e.report.diagnoses.iter().zip(&e.report.flow_times).map(|(d, f)| (d.mode(), f.is_none()))
                }));
            }
            let count = |mode: FailureMode| {
                let hit: Vec<bool> = modes.iter().filter(|(m, _)| *m == Some(mode)).map(|(_, u)| *u).collect();
                (hit.len(), hit.iter().filter(|u| **u).count())
            };
            let flows: Vec<u32> = all.iter().map(|f| f.unwrap_or(cap)).collect();
            let mut sorted = flows.clone();
            sorted.sort_unstable();
            Summary {
                set: set.name().into(),
                adversary: adversary.name().into(),
                who: who.name().into(),
                maps,
                finished: all.iter().flatten().count(),
                instantiations: all.len(),
                mean: mean(&flows),
                median: median(&sorted),
                worst: sorted.last().copied().unwrap_or(0),
                per_seed,
                oracle: (!oracle.is_empty()).then(|| mean(&oracle)),
                held_by_adversary: count(FailureMode::HeldByAdversary),
                stalled_in_pocket: count(FailureMode::StalledInPocket),
            }
        })
        .collect()
}

fn mean(v: &[u32]) -> f64 {
    v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64
}

fn median(sorted: &[u32]) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => f64::from(sorted[n / 2]),
        n => (f64::from(sorted[n / 2 - 1]) + f64::from(sorted[n / 2])) / 2.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[1, 5, 9]), 5.0);
        assert_eq!(median(&[1, 3, 5, 9]), 4.0);
        assert!(median(&[]).is_nan());
    }
}
