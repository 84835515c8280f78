//! Collecting a finished plan's result files (each run's `eval.json` and `timing.json`, each
//! seed's baselines) into [`Results`], rows joined on the typed names of `names`.

use adversar::eval::{EvalReport, INSTANTIATIONS};
use anyhow::{Context, Result};

use super::general::general;
use super::machine::Machine;
use super::schema::{MapName, PaperNumber, RESULTS_FORMAT, Results, Row, Shared, TimingSummary, row};
use crate::reproduce::layout::{self, MapEval};
use crate::reproduce::names::{BaselineSetting, Classical, MapRole};
use crate::reproduce::plan::{BASELINE_SETTINGS, BASELINES, Plan, RunId};

/// Collects every result file of the plan into [`Results`], without figures (they are drawn from
/// these results, then listed in them).
pub fn collect(plan: &Plan, wall_seconds: f64) -> Result<Results> {
    let mut cases = Vec::new();
    let mut runs = Vec::new();
    for &case in &plan.cases {
        let mut per_map: Vec<Vec<(u64, EvalReport)>> = vec![Vec::new(); plan.maps.len()];
        for &seed in &plan.seeds {
            let dir = RunId { case, seed }.dir(&plan.folder);
            let path = layout::eval_file(&dir);
            let mut evals = layout::read_evals(&path)?
                .into_iter()
                .map(|e| Ok((MapRole::parse(&e.map_role)?, e)))
                .collect::<Result<Vec<(MapRole, MapEval)>>>()
                .with_context(|| path.display().to_string())?;
            for (map, reports) in plan.maps.iter().zip(&mut per_map) {
                let k = evals
                    .iter()
                    .position(|(role, _)| *role == map.role)
                    .with_context(|| format!("{}: no evaluation on {}", path.display(), map.role.name()))?;
                reports.push((seed, evals.swap_remove(k).1.report));
            }
            if let Some(t) = layout::read_timing(&dir) {
                runs.push((case.name().to_owned(), seed, t.steps, t.train_seconds));
            }
        }
        for (map, reports) in plan.maps.iter().zip(per_map) {
            let paper = (map.role != MapRole::Training).then(|| PaperNumber {
                form: case.paper_form(map.is_map_b()),
                value: case.paper_flow_time(map.is_map_b()),
            });
            cases.push(row(case.name(), case.setting(), map.role.name(), &reports, paper, plan.cap));
        }
    }
    let baselines = baselines(plan)?;
    let general = match plan.general {
        Some(_) => Some(general(plan)?),
        None => None,
    };
    let shared = match &plan.shared {
        Some(part) => {
            let table = crate::reproduce::shared::collect(plan)?;
            for &seed in &plan.seeds {
                if let Some(t) = layout::read_timing(&plan.shared_dir(seed)) {
                    runs.push(("shared".to_owned(), seed, t.steps, t.train_seconds));
                }
            }
            let grid_dir = |name: &str| format!("shared/{name}");
            Some(Shared {
                results: grid_dir("results.json"),
                table: grid_dir("RESULTS.md"),
                steps: part.train.total_steps,
                grid: part.grid.clone(),
                skipped: table.skipped.clone(),
                tables: adversar::experiment::held_out::report::tables(&table),
            })
        }
        None => None,
    };
    let train_seconds: f64 = runs.iter().map(|r| r.3).sum();
    let steps: u64 = runs.iter().map(|r| r.2).sum();
    let machine = Machine::probe();
    Ok(Results {
        format: RESULTS_FORMAT.into(),
        code_version: env!("CARGO_PKG_VERSION").into(),
        preset: plan.train.preset.name().into(),
        steps_per_run: plan.train.total_steps,
        observation: plan.observation,
        seeds: plan.seeds.clone(),
        instantiations: INSTANTIATIONS,
        cap: plan.cap,
        maps: plan.maps.iter().map(|m| MapName { role: m.role.name().into(), name: m.name.clone() }).collect(),
        cases,
        baselines,
        general,
        shared,
        timing: TimingSummary {
            runs,
            train_seconds,
            steps_per_second: steps as f64 / train_seconds.max(1e-9),
            wall_seconds,
            cores: machine.cores,
            cpu: machine.cpu,
            os: machine.os,
        },
        figures: Vec::new(),
    })
}

/// `(map, setting, policy)`: the key of a classical baseline's evaluation.
type BaselineKey = (MapRole, BaselineSetting, Classical);

/// One row per map, setting and classical policy, over the seeds' baselines files.
fn baselines(plan: &Plan) -> Result<Vec<Row>> {
    let mut by_seed: Vec<(u64, Vec<(BaselineKey, EvalReport)>)> = Vec::new();
    for &seed in &plan.seeds {
        let path = plan.folder.baselines_file(seed);
        let evals = layout::read_evals(&path)?
            .into_iter()
            .map(|e| {
                let key = (
                    MapRole::parse(&e.map_role)?,
                    BaselineSetting::parse(&e.setting)?,
                    Classical::parse(&e.report.cooperative)?,
                );
                Ok((key, e.report))
            })
            .collect::<Result<Vec<_>>>()
            .with_context(|| path.display().to_string())?;
        by_seed.push((seed, evals));
    }
    let mut rows = Vec::new();
    for map in &plan.maps {
        for setting in BASELINE_SETTINGS {
            for coop in BASELINES {
                let key = (map.role, setting, coop);
                let reports: Vec<(u64, EvalReport)> = by_seed
                    .iter()
                    .filter_map(|(seed, evals)| evals.iter().find(|(k, _)| *k == key).map(|(_, r)| (*seed, r.clone())))
                    .collect();
                if !reports.is_empty() {
                    rows.push(row(coop.name(), setting.name(), map.role.name(), &reports, None, plan.cap));
                }
            }
        }
    }
    Ok(rows)
}
