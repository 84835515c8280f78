//! `adversar reproduce`: trains and evaluates the paper's four case studies over several seeds
//! (and the map-general policy and the shared searcher), resumably, then writes `results.json`,
//! `RESULTS.md` and figures.

pub(crate) mod figures;
mod general;
mod layout;
mod names;
mod piece;
pub(crate) mod plan;
mod pretrained;
mod results;
pub(crate) mod run;
mod shared;
mod slurm;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use adversar::train::Case;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::MultiProgress;

use crate::cmd_train::{ObservationArg, PresetArg};
use piece::{COLLECT, Piece};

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
    /// Skip the shared searcher (one network for any team, trained over generated maps and teams).
    #[arg(long)]
    no_shared: bool,
    /// How large the shared searcher's held-out grid is (default: `quick` with the quick preset,
    /// `full` with the paper preset; `small` for pipeline checks).
    #[arg(long, value_enum)]
    shared_grid: Option<plan::SharedGrid>,
    /// Runs trained (and evaluated) at the same time, each on its own thread.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Carry out one piece of the plan and stop (what each Slurm task runs): `baselines_seed_N`,
    /// `case_<i|ii|iii|iv>_seed_N`, `general_seed_N`, or `collect` to write the results from the
    /// finished pieces. `--out` must already hold the plan's `plan.json`.
    #[arg(long, value_name = "ID", conflicts_with = "slurm")]
    piece: Option<String>,
    /// With `--piece`: train only; the evaluation runs later (case II waits for case IV's adversary).
    #[arg(long, requires = "piece")]
    train_only: bool,
    /// Show which pieces of the Slurm submission in `--out` are done, running, queued or failed.
    #[arg(long, conflicts_with_all = ["slurm", "piece"])]
    status: bool,
    #[command(flatten)]
    slurm: slurm::SlurmArgs,
}

impl ReproduceArgs {
    /// The options that make the plan, as a task passes them on (`maps_from` already resolved).
    fn plan_args(&self, maps_from: Option<&std::path::Path>) -> Result<Vec<String>> {
        let name = |v: Option<clap::builder::PossibleValue>| v.map(|v| v.get_name().to_owned()).unwrap_or_default();
        let mut args = vec![
            "--cases".into(),
            self.cases.clone(),
            "--seeds".into(),
            self.seeds.to_string(),
            "--preset".into(),
            name(self.preset.to_possible_value()),
            "--observation".into(),
            name(self.observation.to_possible_value()),
            "--cap".into(),
            self.cap.to_string(),
        ];
        if let Some(steps) = self.steps {
            args.extend(["--steps".into(), steps.to_string()]);
        }
        if let Some(dir) = maps_from {
            args.extend(["--maps-from".into(), std::path::absolute(dir)?.display().to_string()]);
        }
        if self.no_general {
            args.push("--no-general".into());
        }
        if self.no_shared {
            args.push("--no-shared".into());
        }
        if let Some(grid) = self.shared_grid {
            args.extend(["--shared-grid".into(), name(grid.to_possible_value())]);
        }
        Ok(args)
    }
}

/// Runs the reproduction: here, as Slurm jobs, one piece of it, or the status of a submission.
pub fn run(args: &ReproduceArgs) -> Result<ExitCode> {
    let start = Instant::now();
    if args.status {
        slurm::status(&layout::Layout::new(&args.out))?;
        return Ok(ExitCode::SUCCESS);
    }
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
            if !args.no_general || !args.no_shared {
                eprintln!("the map-general policy and the shared searcher are tested on generated maps only: {e}");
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
            shared: (!args.no_shared).then(|| {
                args.shared_grid.unwrap_or(match args.preset {
                    PresetArg::Quick => plan::SharedGrid::Quick,
                    PresetArg::Paper => plan::SharedGrid::Full,
                })
            }),
        },
        &repo,
    )?;
    if args.slurm.slurm {
        plan.claim_out()?;
        let mut collect = Vec::new();
        if let Some(dest) = &args.pretrained {
            collect.extend(["--pretrained".into(), std::path::absolute(dest)?.display().to_string()]);
        }
        slurm::submit(&plan, &args.slurm, args.plan_args(maps_from.as_deref())?, collect)?;
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(id) = &args.piece {
        return run_piece(&plan, args, id, start);
    }
    plan.claim_out()?;
    let multi = MultiProgress::new();
    if !run::execute(&plan, &multi, args.quiet, args.jobs)? {
        return Ok(ExitCode::SUCCESS);
    }
    finish(&plan, args, start)?;
    Ok(ExitCode::SUCCESS)
}

/// `--piece`: one piece of a plan whose folder is already bound to it (a Slurm task).
fn run_piece(plan: &plan::Plan, args: &ReproduceArgs, id: &str, start: Instant) -> Result<ExitCode> {
    if !plan.folder.plan_file().is_file() {
        anyhow::bail!(
            "{}: not there, so this task cannot see the folder the plan was submitted from; \
             --out must be on a shared filesystem that every node mounts at the same path",
            plan.folder.plan_file().display()
        );
    }
    plan.check_out()?;
    if id == COLLECT {
        let missing: Vec<String> =
            Piece::all(plan).into_iter().filter(|p| !p.is_done(&plan.folder)).map(|p| p.to_string()).collect();
        if !missing.is_empty() {
            anyhow::bail!("cannot collect the results: pieces {} are not done", missing.join(", "));
        }
        finish(plan, args, start)?;
        return Ok(ExitCode::SUCCESS);
    }
    let piece = Piece::parse(id)?;
    if !Piece::all(plan).contains(&piece) {
        anyhow::bail!("piece {piece} is not part of this plan (its cases, seeds and --no-general)");
    }
    if run::run_piece(plan, piece, args.train_only, args.quiet)? {
        eprintln!("piece {piece} done in {:.0} s", start.elapsed().as_secs_f64());
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("piece {piece} interrupted: checkpoint written; running it again continues it");
        Ok(ExitCode::from(slurm::INTERRUPTED_EXIT))
    }
}

/// Writes the results, figures and (if asked) `pretrained/` from the finished pieces.
fn finish(plan: &plan::Plan, args: &ReproduceArgs, start: Instant) -> Result<()> {
    let mut results = results::collect(plan, start.elapsed().as_secs_f64())?;
    results.figures = figures::draw(plan, &results)?;
    // The wall-clock time includes the figures.
    results.timing.wall_seconds = start.elapsed().as_secs_f64();
    results::write(&plan.folder, &results)?;
    if let Some(dest) = &args.pretrained {
        let names = pretrained::export(plan, &results, dest)?;
        eprintln!("shipped {} into {}", names.join(", "), dest.display());
    }
    eprintln!(
        "reproduced {} case runs in {:.0} s: {} and {}",
        plan.runs.len(),
        start.elapsed().as_secs_f64(),
        plan.folder.results_md().display(),
        plan.folder.results_json().display()
    );
    Ok(())
}
