//! `adversar goal evaluate`: goal searchers (one per training seed) on `shared evaluate`'s held-out
//! grid, the same cells and instantiations, beside every planner and the oracle; `results.json`
//! holds every row, `GOAL.md` the tables and verdicts of `judge`.

use std::path::PathBuf;
use std::sync::Arc;

use adversar::goal::{GoalManifest, GoalNet};
use anyhow::{Context, Result};
use clap::Args;

use crate::cmd_shared::grid::{Grid, GridArgs, Results, Which, read_shared};
use adversar::experiment::TrainedPolicy;
use adversar::experiment::held_out::judge;

/// `adversar goal evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// A goal policy folder, once per training seed.
    #[arg(long = "policy", required = true)]
    policies: Vec<PathBuf>,
    /// A shared policy whose learned adversary plays the `learned` cells (without one they are
    /// left out).
    #[arg(long)]
    adversary: Option<PathBuf>,
    /// Output folder: `results.json` and `GOAL.md`.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// The goal searchers take their most probable goal instead of drawing one.
    #[arg(long)]
    greedy: bool,
    /// The reference maps folder (default: `ADVERSAR_REFERENCE_MAPS`, else `../shared/reference/maps`).
    #[arg(long)]
    reference_maps: Option<PathBuf>,
    /// Play nothing: write `GOAL.md` again from this `results.json` of an earlier evaluation (its
    /// `--policy` folders are named only to count the seeds).
    #[arg(long)]
    tables_from: Option<PathBuf>,
}

/// A goal policy folder: its manifest and networks.
pub fn read(dir: &std::path::Path) -> Result<(GoalManifest, GoalNet)> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let path = dir.join("policy.safetensors");
    let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
    adversar::goal::read(&text, &bytes).with_context(|| format!("goal policy {}", dir.display()))
}

pub fn run(args: &EvaluateArgs) -> Result<()> {
    if let Some(path) = &args.tables_from {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let results: Results = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a goal evaluation's results", path.display()))?;
        let md = judge::markdown(&results, results.policies.len(), "`adversar goal evaluate`");
        std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
        crate::checkpoint::write_atomic(&args.out.join("GOAL.md"), md.as_bytes())?;
        println!("{}", args.out.join("GOAL.md").display());
        return Ok(());
    }
    let (manifests, nets): (Vec<GoalManifest>, Vec<Arc<GoalNet>>) = args
        .policies
        .iter()
        .map(|d| read(d).map(|(m, n)| (m, Arc::new(n))))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    let adversary = args.adversary.as_deref().map(read_shared).transpose()?;
    let spec = args.grid.spec();
    let reference = args.reference_maps.clone().unwrap_or_else(Grid::default_reference);
    let grid = Grid::new(&spec, Some(&reference))?;
    for line in &grid.skipped {
        eprintln!("{line}");
    }
    let indexed: Vec<(usize, &Arc<GoalNet>)> = nets.iter().enumerate().collect();
    let shared: Vec<(usize, &TrainedPolicy)> = adversary.iter().map(|a| (usize::MAX, a)).collect();
    let rows =
        grid.play(Which { policies: &shared, goals: &indexed, planners: true, greedy: args.greedy, quiet: false })?;
    // Only the goal searchers' rows carry a policy index; the learned adversary's are the planners'.
    let rows = rows.into_iter().map(|mut r| {
        if r.searcher != "goal" {
            r.policy = None;
        }
        r
    });
    let mut results: Results = grid.results(&[], rows.filter(|r| r.searcher != "shared").collect());
    results.policies =
        args.policies.iter().zip(&manifests).map(|(d, m)| (d.display().to_string(), m.seed, m.steps)).collect();
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    crate::checkpoint::write_atomic(
        &args.out.join("results.json"),
        serde_json::to_string_pretty(&results)?.as_bytes(),
    )?;
    let md = judge::markdown(&results, nets.len(), "`adversar goal evaluate`");
    crate::checkpoint::write_atomic(&args.out.join("GOAL.md"), md.as_bytes())?;
    println!("{}\n{}", args.out.join("results.json").display(), args.out.join("GOAL.md").display());
    Ok(())
}
