//! `adversar reproduce`: trains and evaluates the paper's four case studies over several seeds
//! (and the map-general policy), resumably, then writes `results.json`, `RESULTS.md` and figures.

pub(crate) mod figures;
mod general;
mod plan;
mod pretrained;
mod results;
mod run;

use std::path::PathBuf;
use std::time::Instant;

use adversar::ObsMode;
use adversar::train::Case;
use anyhow::{Context, Result};
use clap::Args;
use indicatif::MultiProgress;

use crate::cmd_train::PresetArg;

/// Options of `adversar reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Case studies, comma-separated (i, ii, iii, iv); case II also trains case IV for its adversary.
    #[arg(long, default_value = "i,ii,iii,iv")]
    cases: String,
    /// Training seeds per case (0, 1, ...).
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Training preset.
    #[arg(long, value_enum, default_value_t = PresetArg::Quick)]
    preset: PresetArg,
    /// Environment steps per run instead of the preset's (for tiny pipeline checks).
    #[arg(long)]
    steps: Option<u64>,
    /// What the case policies observe: the paper's memoryless reference observation, or the local
    /// window with the agent's own visit memory (beyond the paper; a supplementary table).
    #[arg(long, value_enum, default_value_t = ObservationArg::Reference)]
    observation: ObservationArg,
    /// Use the reference maps named in DECISIONS instead of our `maps/`, from this folder; with no
    /// folder, from `ADVERSAR_REFERENCE_MAPS` (else `../shared/reference/maps` beside the checkout).
    #[arg(long, num_args = 0..=1, value_name = "DIR")]
    maps_from: Option<Option<PathBuf>>,
    /// Step cap of every evaluation (the paper's 18000; lower only for pipeline checks).
    #[arg(long, default_value_t = 18_000)]
    cap: u32,
    /// Output folder: runs, result files, figures.
    #[arg(long, default_value = "runs/reproduce")]
    out: PathBuf,
    /// Also copy the first seed's policies, with their evaluation, into this folder (e.g. `pretrained`).
    #[arg(long)]
    pretrained: Option<PathBuf>,
    /// Skip the map-general policy.
    #[arg(long)]
    no_general: bool,
    /// Runs trained (and evaluated) at the same time, each on its own thread.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// The observation of the case policies, as `--observation` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObservationArg {
    /// SPEC 1.7: walls, board, own position, nearby agents (the paper's; no memory).
    Reference,
    /// An egocentric window of walls and the agent's own visits, board, nearby agents.
    Local,
    /// The team's memory: a window of walls and the team's visits, the moves towards the nearest
    /// unvisited cell and the share of unvisited cells per direction, board, nearby agents.
    Memory,
}

impl From<ObservationArg> for ObsMode {
    fn from(o: ObservationArg) -> Self {
        match o {
            ObservationArg::Reference => ObsMode::Reference,
            ObservationArg::Local => ObsMode::Local,
            ObservationArg::Memory => ObsMode::Memory,
        }
    }
}

/// Runs the reproduction.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    let start = Instant::now();
    if args.pretrained.is_some() && args.observation == ObservationArg::Local {
        anyhow::bail!(
            "--pretrained ships the case policies of the reference or the memory observation; \
             drop --pretrained or choose --observation reference or memory"
        );
    }
    let cases = args
        .cases
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(Case::parse)
        .collect::<Result<Vec<_>, _>>()?;
    // Our maps are read from the working directory's `maps/`, else from the source tree's.
    let here = PathBuf::from(".");
    let repo = if here.join("maps/training_room.txt").is_file() {
        here
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    };
    let maps_from = match &args.maps_from {
        None => None,
        Some(Some(dir)) => Some(dir.clone()),
        Some(None) => Some(crate::load::reference_maps(&repo).context("--maps-from")?),
    };
    // The map-general policy is also tested on the reference maps, when they are there.
    let reference_maps = match crate::load::reference_maps(&repo) {
        Ok(dir) => Some(dir),
        Err(e) => {
            if !args.no_general {
                eprintln!("the map-general policy is tested on generated maps only: {e}");
            }
            None
        }
    };
    let plan = plan::Plan::new(
        &plan::PlanArgs {
            cases,
            seeds: args.seeds,
            preset: args.preset.into(),
            steps: args.steps,
            observation: args.observation.into(),
            maps_from: maps_from.as_deref(),
            general: !args.no_general,
            out: &args.out,
            cap: args.cap,
            reference_maps: reference_maps.as_deref(),
        },
        &repo,
    )?;
    plan.claim_out()?;
    let multi = MultiProgress::new();
    if !run::execute(&plan, &multi, args.quiet, args.jobs)? {
        return Ok(());
    }
    let partial = results::collect(&plan, start.elapsed().as_secs_f64(), Vec::new())?;
    let figures = figures::draw(&plan, &partial)?;
    let results = results::collect(&plan, start.elapsed().as_secs_f64(), figures)?;
    results::write(&args.out, &results)?;
    if let Some(dest) = &args.pretrained {
        let names = pretrained::export(&plan, &results, dest)?;
        eprintln!("shipped {} into {}", names.join(", "), dest.display());
    }
    eprintln!(
        "reproduced {} case runs in {:.0} s: {} and {}",
        plan.runs.len(),
        start.elapsed().as_secs_f64(),
        args.out.join("RESULTS.md").display(),
        args.out.join("results.json").display()
    );
    Ok(())
}
