//! `adversar eval`: run policies on 12 seeded instantiations of a scenario and report flow time as
//! a table or JSON, with the oracle bound for the same seeds.

use std::path::{Path, PathBuf};

use adversar::baseline;
use adversar::eval::{EvalConfig, EvalReport};
use adversar::experiment::{Adversary, OwnedPlayer, Player, TeamSource, compare};
use adversar::{RewardStructure, Scenario};
use anyhow::{Context, Result, anyhow};
use clap::Args;

use crate::policy_dir;

/// Options of `adversar eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Scenario file (`.toml`/`.json`) or map file (`.txt`, paper settings, baseline rewards).
    #[arg(long)]
    scenario: PathBuf,
    /// Cooperative policies, comma-separated: `random`, `nearest`, `frontier`, `lure`, or a trained policy
    /// folder holding `manifest.json` and `policy.safetensors`.
    #[arg(long, default_value = "random,nearest,frontier")]
    policy: String,
    /// The adversaries' policy: `shadow`, `trap` (holds doorways and dead ends), `falsifying`
    /// (shadows and claims every cell it stands on as visited), `random`, `none`, `learned` (the
    /// adversary of the first policy folder in `--policy`, played against every policy), or a
    /// policy folder.
    #[arg(long, default_value = "shadow")]
    adversary: String,
    /// With a map file: how many of the last start digits are adversaries (default: the first
    /// policy folder's roles when the agent counts match, else none).
    #[arg(long)]
    adversaries: Option<usize>,
    /// Instantiations.
    #[arg(long, default_value_t = 12)]
    envs: usize,
    /// Step cap per instantiation.
    #[arg(long, default_value_t = 18_000)]
    cap: u32,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Record the trajectory of instantiation N (0-based): every agent's cell at every step, in
    /// the JSON output's `trajectory`, for finding out why a run is slow or never finishes.
    #[arg(long, value_name = "N")]
    record: Option<usize>,
    /// With `--record N`: write that instantiation of the first policy as a trajectory file
    /// (`adversar-trajectory/1`: scenario, seed, every step's actions and positions), which
    /// `adversar replay`, the page and Python's `adversar.load_trajectory` read.
    #[arg(long, value_name = "FILE.json", requires = "record")]
    trajectory: Option<PathBuf>,
    /// With `--record N`: draw that instantiation's paths, one panel per policy, as an SVG file.
    #[arg(long, value_name = "FILE.svg", requires = "record")]
    figure: Option<PathBuf>,
}

/// Runs the evaluation: reads the files, then `experiment::compare` plays every policy.
pub fn run(args: &EvalArgs) -> Result<()> {
    let scenario = crate::load::scenario(&args.scenario, args.adversaries.unwrap_or(0), RewardStructure::Baseline)?;
    let specs: Vec<&str> = args.policy.split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    if specs.is_empty() {
        anyhow::bail!("--policy: give at least one policy (random, nearest, frontier, or a policy folder)");
    }
    if let Some(n) = args.record.filter(|&n| n >= args.envs) {
        anyhow::bail!("--record {n}: there are only {} instantiations (0 to {})", args.envs, args.envs - 1);
    }
    // Every policy folder is read once, whichever side it plays.
    let mut folders: Vec<OwnedPlayer> = Vec::new();
    for spec in specs.iter().copied().chain([args.adversary.as_str()]) {
        if policy_dir::is_policy_dir(spec) && !folders.iter().any(|f| f.name() == spec) {
            folders.push(policy_dir::read_player(spec)?);
        }
    }
    let folder = |spec: &str| folders.iter().find(|f| f.name() == spec);
    let teams = specs
        .iter()
        .map(|&spec| match folder(spec) {
            Some(f) => Ok(f.player()?),
            None if baseline::by_name(spec).is_some() => Ok(Player::Classical(spec)),
            None => Err(anyhow!(
                "--policy: `{spec}` is neither a classical policy ({}) nor a policy folder",
                baseline::SEARCHERS.join(", ")
            )),
        })
        .collect::<Result<Vec<_>>>()?;
    let first_learned = specs.iter().copied().find_map(folder);
    // A classical adversary is the core's `Adversary` by name (`falsifying` shadows and claims the
    // cells it stands on as visited); `learned` is the first policy folder's own adversary.
    let mut scenario = scenario;
    let adversary = match folder(&args.adversary) {
        Some(f) => f.player()?,
        None => {
            let choice =
                Adversary::parse(&args.adversary).map_err(|e| anyhow!("--adversary: {e}, or a policy folder"))?;
            choice.apply(&mut scenario);
            match choice.planner() {
                Some(name) => Player::Classical(name),
                None => first_learned
                    .ok_or_else(|| {
                        anyhow!("--adversary {}: needs a trained policy folder in --policy", args.adversary)
                    })?
                    .player()?,
            }
        }
    };
    // A plain map takes the team of the first policy folder unless --adversaries says otherwise.
    let is_map = args.scenario.extension().is_some_and(|e| e == "txt");
    let team = if is_map && args.adversaries.is_none() { TeamSource::FromManifest } else { TeamSource::AsDrawn };
    let cfg = EvalConfig { envs: args.envs, cap: args.cap, seed: args.seed, record: args.record };
    let comparison = compare(&scenario, team, &teams, &adversary, &cfg)?;
    if let Some(path) = &args.trajectory {
        let t =
            comparison.reports.first().and_then(|r| r.trajectory.as_ref()).context("no instantiation was recorded")?;
        std::fs::write(path, t.to_json()).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {} ({} steps of {} vs {})", path.display(), t.actions.len(), t.cooperative, t.adversary);
    }
    if let Some(path) = &args.figure {
        figure(path, &comparison.scenario, &comparison.reports)?;
        eprintln!("drew {}", path.display());
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&comparison.reports)?);
    } else {
        for note in &comparison.notes {
            println!("note: {note}");
        }
        print!("{}", table(&comparison.scenario.name, &comparison.reports, &cfg));
    }
    Ok(())
}

/// The recorded instantiation of every report side by side, one panel per policy.
fn figure(path: &Path, scenario: &Scenario, reports: &[EvalReport]) -> Result<()> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (420 * reports.len().max(1) as u32, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let panels = root.split_evenly((1, reports.len().max(1)));
    for (area, r) in panels.iter().zip(reports) {
        let Some(t) = &r.trajectory else { continue };
        let outcome = r.flow_times[t.env].map_or(format!("not done in {}", r.config.cap), |f| format!("flow time {f}"));
        let title = format!("{} vs {}, instantiation {}: {outcome}", r.cooperative, r.adversary, t.env);
        crate::reproduce::figures::panel(area, &title, &scenario.map, &scenario.roles, t)?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// The human-readable report.
fn table(name: &str, reports: &[EvalReport], cfg: &EvalConfig) -> String {
    let mut out = format!("scenario {name}: {} instantiations, cap {}, seed {}\n", cfg.envs, cfg.cap, cfg.seed);
    out.push_str(&format!(
        "{:<22} {:<10} {:>9} {:>12} {:>12} {:>14} {:>10}\n",
        "policy", "adversary", "successes", "mean (done)", "paper form", "ref. summed*", "oracle"
    ));
    for r in reports {
        out.push_str(&format!(
            "{:<22} {:<10} {:>6}/{:<2} {:>12} {:>12} {:>14.1} {:>10}\n",
            r.cooperative,
            r.adversary,
            r.successes,
            r.flow_times.len(),
            r.mean_successes.map_or("-".into(), |m| format!("{m:.1}")),
            r.paper_form,
            r.mean_reference_summed_counter,
            r.mean_oracle.map_or("-".into(), |m| format!("{m:.1}")),
        ));
    }
    out.push_str("\nper-instantiation flow time (- = not finished within the cap):\n");
    for r in reports {
        let cells: Vec<String> = r.flow_times.iter().map(|f| f.map_or("-".into(), |f| f.to_string())).collect();
        out.push_str(&format!("  {:<20} {}\n", r.cooperative, cells.join(" ")));
    }
    if let Some(r) = reports.first() {
        let cells: Vec<String> = r.oracle.iter().map(|f| f.map_or("-".into(), |f| f.to_string())).collect();
        out.push_str(&format!("  {:<20} {}\n", "oracle bound", cells.join(" ")));
    }
    out.push_str(&format!(
        "\nfailure modes (held = a searcher stood still beside an adversary for {} steps or more; stalled = \
         otherwise no new cell for {} steps or more):\n",
        adversar::diagnose::HELD_STEPS,
        adversar::diagnose::STALL_STEPS
    ));
    for r in reports {
        let with = |mode| {
            let k: Vec<String> = (0..r.diagnoses.len())
                .filter(|&k| r.diagnoses[k].mode() == Some(mode))
                .map(|k| k.to_string())
                .collect();
            if k.is_empty() { "none".to_owned() } else { format!("{} (instantiations {})", k.len(), k.join(" ")) }
        };
        out.push_str(&format!(
            "  {:<20} held {}, stalled {}\n",
            r.cooperative,
            with(adversar::diagnose::FailureMode::HeldByAdversary),
            with(adversar::diagnose::FailureMode::StalledInPocket)
        ));
    }
    if reports.iter().any(|r| r.adversary_moves()[0] > 0) {
        out.push_str("\nthe adversary's moves that the shadowing adversary would have made in the same place:\n");
        for r in reports {
            let [all, shadow] = r.adversary_moves();
            out.push_str(&format!(
                "  {:<20} {:.1}% of {all}\n",
                r.cooperative,
                100.0 * shadow as f64 / all.max(1) as f64
            ));
        }
    }
    out.push_str(
        "\n* the reference code's counter (SPEC 3.6) sums steps over all instantiations; shown so the\n  paper's numbers can be read both ways. Flow time here is per instantiation (DECISIONS).\n",
    );
    out
}
