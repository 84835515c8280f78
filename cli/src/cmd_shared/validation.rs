//! `shared train`'s learning curve on the validation set (`experiment::validation`): every
//! `--validate-every` steps the current networks play it, the figures go into `metrics.jsonl` as
//! `eval/flow_time` (and `eval/flow_time/<family>`), the best so far is kept in `best/` (so an
//! interrupted run resumes with it), and the run's figure, `validation.svg`, draws the curve.

use std::path::{Path, PathBuf};

use adversar::experiment::validation::{self, Cell, Validation};
use adversar::experiment::{Searcher, SharedPolicy};
use adversar::train::{PolicyManifest, SharedTrainer};
use anyhow::{Context, Result};
use plotters::prelude::*;

use crate::checkpoint;
use crate::metrics::Metrics;

/// What the run has validated so far and where the best networks are.
pub(crate) struct Validator {
    cells: Vec<Cell>,
    every: u64,
    best_dir: PathBuf,
    /// The best mean flow time so far, with its step.
    best: Option<(f64, u64)>,
    /// Whether the planners' figures are in the metrics.
    planned: bool,
}

impl Validator {
    /// A validator for the run in `out` validating every `every` steps (none for 0); on resume it
    /// takes up the best that `out/best/` holds.
    pub(crate) fn new(out: &Path, every: u64, resumed: bool) -> Result<Self> {
        let cells = if every > 0 { validation::cells()? } else { Vec::new() };
        Ok(Self::on(cells, out, every, resumed))
    }

    /// [`Validator::new`] on `cells` instead of the whole validation set.
    pub(crate) fn on(cells: Vec<Cell>, out: &Path, every: u64, resumed: bool) -> Self {
        let best_dir = out.join("best");
        let best = if resumed { recorded(&best_dir) } else { None };
        if !resumed {
            let _ = std::fs::remove_dir_all(&best_dir);
        }
        Self { cells, every, best_dir, planned: resumed && best.is_some(), best }
    }

    /// Whether the step `to` crosses a validation point after `from`.
    pub(crate) fn due(&self, from: u64, to: u64) -> bool {
        self.every > 0 && to / self.every > from / self.every
    }

    /// Plays the validation set with the trainer's current networks, writes its metrics lines,
    /// and keeps the networks in `best/` when they are the best so far.
    pub(crate) fn validate(&mut self, trainer: &SharedTrainer, metrics: &mut Metrics) -> Result<Validation> {
        let (weights, manifest) = trainer.export(env!("CARGO_PKG_VERSION"))?;
        let policy = SharedPolicy { manifest: &manifest, weights: &weights, greedy: false };
        let step = trainer.global_step();
        if !self.planned {
            // The planners' figures on the same instantiations, once: the lines to beat.
            for name in ["frontier", "lure"] {
                let v = validation::validate(&self.cells, Searcher::Classical(name), None)?;
                metrics.write(step, &format!("eval/planner/{name}"), v.flow_time)?;
            }
            self.planned = true;
        }
        let v = validation::validate(&self.cells, Searcher::Learned, Some(policy))?;
        metrics.write(step, "eval/flow_time", v.flow_time)?;
        for (family, mean) in &v.by_family {
            metrics.write(step, &format!("eval/flow_time/{family}"), *mean)?;
        }
        metrics.write(step, "eval/finished", v.finished.0 as f64 / v.finished.1 as f64)?;
        if self.best.is_none_or(|(best, _)| v.flow_time < best) {
            self.best = Some((v.flow_time, step));
            write_policy(&self.best_dir, &weights, manifest, Some((v.flow_time, step)), None)?;
        }
        Ok(v)
    }

    /// The best networks' folder and their validation, when a validation ran.
    pub(crate) fn best(&self) -> Option<(&Path, f64, u64)> {
        self.best.map(|(flow, step)| (self.best_dir.as_path(), flow, step))
    }
}

/// The validation `best/manifest.json` records, if it is there.
fn recorded(dir: &Path) -> Option<(f64, u64)> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    let manifest: PolicyManifest = serde_json::from_str(&text).ok()?;
    let v = &manifest.evaluation.as_ref()?["validation"];
    Some((v["flow_time"].as_f64()?, v["global_step"].as_u64()?))
}

/// Writes `policy.safetensors` and `manifest.json` into `dir`, the manifest's `evaluation`
/// carrying the validation and the training time when given.
pub(crate) fn write_policy(
    dir: &Path,
    weights: &[u8],
    mut manifest: PolicyManifest,
    validation: Option<(f64, u64)>,
    train_seconds: Option<f64>,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut evaluation = serde_json::Map::new();
    if let Some(seconds) = train_seconds {
        evaluation.insert("train_seconds".into(), seconds.into());
    }
    if let Some((flow_time, step)) = validation {
        evaluation.insert("validation".into(), serde_json::json!({ "flow_time": flow_time, "global_step": step }));
    }
    manifest.evaluation = Some(evaluation.into());
    checkpoint::write_atomic(&dir.join("policy.safetensors"), weights)?;
    checkpoint::write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    Ok(())
}

/// `validation.svg` beside `metrics.jsonl`: the validation flow time against the steps, overall and
/// per family; nothing when the run validated nothing.
pub(crate) fn draw(out: &Path) -> Result<()> {
    let text = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap_or_default();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for line in text.lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else { continue };
        let Some(name) =
            v["name"].as_str().filter(|n| n.starts_with("eval/flow_time") || n.starts_with("eval/planner/"))
        else {
            continue;
        };
        let (Some(step), Some(value)) = (v["global_step"].as_f64(), v["value"].as_f64()) else { continue };
        let label = match name.strip_prefix("eval/planner/") {
            Some(planner) => planner.to_owned(),
            None => name.strip_prefix("eval/flow_time/").unwrap_or("all").to_owned(),
        };
        match series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, points)) => points.push((step, value)),
            None => series.push((label, vec![(step, value)])),
        }
    }
    if series.is_empty() {
        return Ok(());
    }
    let path = out.join("validation.svg");
    let root = SVGBackend::new(&path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let (x_max, y_max) = points.fold((1.0f64, 1.0f64), |(x, y), p| (x.max(p.0), y.max(p.1)));
    // A planner's figure is measured once: a level line across the run.
    for (label, points) in &mut series {
        if label == "frontier" || label == "lure" {
            let level = points[0].1;
            *points = vec![(0.0, level), (x_max, level)];
        }
    }
    let mut chart = ChartBuilder::on(&root)
        .caption("validation: mean flow time (unfinished at the cap)", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0f64..x_max, 0f64..y_max * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("environment steps")
        .y_desc("flow time")
        .x_label_formatter(&|x| format!("{}k", (*x / 1000.0).round()))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()?;
    for (k, (label, points)) in series.into_iter().enumerate() {
        let colour = if label == "all" { BLACK.to_rgba() } else { Palette99::pick(k).to_rgba() };
        let width = match label.as_str() {
            "all" => 3,
            "frontier" | "lure" => 2,
            _ => 1,
        };
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(width)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
