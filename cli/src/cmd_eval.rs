//! `adversar eval`: run policies on 12 seeded instantiations of a scenario and report flow time as
//! a table or JSON, with the oracle bound for the same seeds.

use std::path::{Path, PathBuf};

use adversar::baseline::{self, Policy};
use adversar::eval::{EvalConfig, EvalReport, evaluate};
use adversar::{RewardStructure, Role, Scenario};
use anyhow::{Context, Result, anyhow};
use clap::Args;

use crate::policy_dir;

/// Options of `adversar eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Scenario file (`.toml`/`.json`) or map file (`.txt`, paper settings, baseline rewards).
    #[arg(long)]
    scenario: PathBuf,
    /// Cooperative policies, comma-separated: `random`, `nearest`, `frontier`, or a trained policy
    /// folder holding `manifest.json` and `policy.safetensors`.
    #[arg(long, default_value = "random,nearest,frontier")]
    policy: String,
    /// The adversaries' policy: `shadow`, `random`, `none`, `learned` (the adversary of the first
    /// policy folder in `--policy`, played against every policy), or a policy folder.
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
    /// With `--record N`: draw that instantiation's paths, one panel per policy, as an SVG file.
    #[arg(long, value_name = "FILE.svg", requires = "record")]
    figure: Option<PathBuf>,
}

/// Runs the evaluation.
pub fn run(args: &EvalArgs) -> Result<()> {
    let mut scenario = crate::load::scenario(&args.scenario, args.adversaries.unwrap_or(0), RewardStructure::Baseline)?;
    let specs: Vec<&str> = args.policy.split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    let mut notes = Vec::new();
    let is_map = args.scenario.extension().is_some_and(|e| e == "txt");
    let first_learned: Option<&str> = specs.iter().copied().find(|s| policy_dir::is_policy_dir(s));
    if let (true, None, Some(spec)) = (is_map, args.adversaries, first_learned) {
        scenario = agents_of(spec, scenario, &mut notes)?;
    }
    // A learned adversary reads its own observation, so every row plays with it (the classical
    // policies read the environment, not the observation).
    let adversary_dir = match args.adversary.as_str() {
        "learned" => first_learned,
        other if policy_dir::is_policy_dir(other) => Some(other),
        _ => None,
    };
    if let Some(dir) = adversary_dir {
        let observation = policy_dir::manifest(Path::new(dir))?.observation;
        if observation != scenario.env.observation {
            notes.push(format!("every row plays with the {observation:?} observation of {dir}'s adversary"));
            scenario.env.observation = observation;
        }
    }
    if let Some(n) = args.record.filter(|&n| n >= args.envs) {
        anyhow::bail!("--record {n}: there are only {} instantiations (0 to {})", args.envs, args.envs - 1);
    }
    let cfg = EvalConfig { envs: args.envs, cap: args.cap, seed: args.seed, record: args.record };
    let mut reports = Vec::new();
    for spec in specs {
        let mut scenario = scenario.clone();
        if policy_dir::is_policy_dir(spec) {
            let m = policy_dir::manifest(Path::new(spec))?;
            if m.observation != scenario.env.observation {
                notes.push(format!("{spec} plays with the {:?} observation of its manifest", m.observation));
                scenario.env.observation = m.observation;
            }
            scenario.env.stay_action = m.n_actions == 5;
        }
        let (mut coop, mut adversary) = policies(spec, &args.adversary, first_learned, &scenario)?;
        let report = evaluate(&scenario, coop.as_mut(), adversary.as_mut(), &cfg)
            .with_context(|| format!("evaluating `{spec}`"))?;
        reports.push(report);
    }
    if let Some(path) = &args.figure {
        figure(path, &scenario, &reports)?;
        eprintln!("drew {}", path.display());
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        for note in &notes {
            println!("note: {note}");
        }
        print!("{}", table(&scenario.name, &reports, &cfg));
    }
    Ok(())
}

/// A plain map's scenario with the agents the policy in folder `spec` was trained with: the map's
/// first start digits when it has more (as the case studies do: case I's two searchers on a
/// three-agent map), then the manifest's roles when the counts match. Each change is a note.
fn agents_of(spec: &str, mut scenario: Scenario, notes: &mut Vec<String>) -> Result<Scenario> {
    let m = policy_dir::manifest(Path::new(spec))?;
    if m.shared.is_some() {
        // One network plays every searcher (and one every adversary): the map's team plays as drawn.
        return Ok(scenario);
    }
    if m.n_agents < scenario.n_agents() {
        let starts = scenario.map.starts()[..m.n_agents].to_vec();
        let map = scenario.map.with_starts(starts).map_err(|e| anyhow!("{}", adversar::Error::Map(e)))?;
        let roles = scenario.roles[..m.n_agents].to_vec();
        scenario = Scenario::new(&scenario.name, map, roles, scenario.env.clone(), scenario.seed)?;
        notes.push(format!("{spec} has {} agents: the map's first {} start digits play", m.n_agents, m.n_agents));
    }
    if m.n_agents == scenario.n_agents() {
        let roles = (0..m.n_agents)
            .map(|i| if m.adversary_agents.contains(&i) { Role::Adversary } else { Role::Cooperative })
            .collect();
        scenario = Scenario::new(&scenario.name, scenario.map.clone(), roles, scenario.env.clone(), scenario.seed)?;
        if !m.adversary_agents.is_empty() {
            let digits: Vec<String> = m.adversary_agents.iter().map(|i| (i + 1).to_string()).collect();
            notes.push(format!("roles from {spec}'s manifest: start digit {} is the adversary", digits.join(", ")));
        }
    }
    Ok(scenario)
}

/// The cooperative and adversary policies for a `--policy` entry and `--adversary`.
fn policies(
    spec: &str,
    adversary: &str,
    first_learned: Option<&str>,
    scenario: &Scenario,
) -> Result<(Box<dyn Policy>, Box<dyn Policy>)> {
    let learned = policy_dir::is_policy_dir(spec);
    let coop: Box<dyn Policy> = if learned {
        Box::new(policy_dir::load(spec, scenario, Role::Cooperative)?)
    } else {
        baseline::by_name(spec).ok_or_else(|| {
            anyhow!("--policy: `{spec}` is neither a classical policy (random, nearest, frontier) nor a policy folder")
        })?
    };
    let adv: Box<dyn Policy> = if adversary == "learned" {
        let from =
            first_learned.ok_or_else(|| anyhow!("--adversary learned needs a trained policy folder in --policy"))?;
        Box::new(policy_dir::load(from, scenario, Role::Adversary)?)
    } else if policy_dir::is_policy_dir(adversary) {
        Box::new(policy_dir::load(adversary, scenario, Role::Adversary)?)
    } else {
        baseline::by_name(adversary).ok_or_else(|| {
            anyhow!("--adversary: `{adversary}` is not one of shadow, random, none, learned, or a policy folder")
        })?
    };
    Ok((coop, adv))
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
    out.push_str(
        "\n* the reference code's counter (SPEC 3.6) sums steps over all instantiations; shown so the\n  paper's numbers can be read both ways. Flow time here is per instantiation (DECISIONS).\n",
    );
    out
}
