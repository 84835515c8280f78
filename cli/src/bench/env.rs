//! `adversar bench env`: environment steps per second in every observation mode, the breadth-first
//! search under the channels observation and the planners against the straightforward one, and
//! with `--peer`, another environment timed in the same run (the authors' Python one, for example);
//! and what each searcher costs per step as it plays: the planners, the shared step searcher and
//! the goal searcher, side by side in the same run.

use std::path::PathBuf;
use std::time::Instant;

use adversar::{ObsMode, RewardStructure, Scenario};
use anyhow::Result;
use clap::Args;
use serde::Serialize;

/// The target speed of the native environment (steps per second, one thread).
const TARGET_STEPS_PER_S: f64 = 2_000_000.0;

/// Options of `bench env`.
#[derive(Debug, Args)]
pub struct EnvArgs {
    /// A 20x20 map with 3 start digits (2 cooperative + 1 adversary).
    #[arg(long, default_value = "maps/map_a.txt")]
    map: PathBuf,
    /// Steps per measurement.
    #[arg(long, default_value_t = 2_000_000)]
    steps: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Another environment timed in the same run, after ours in the reference mode: a shell
    /// command that steps it with random actions (3 agents, Map A's sizes) and prints
    /// `{"steps_per_s": X}` as its last JSON line. Repeat it for several.
    #[arg(long)]
    peer: Vec<String>,
}

/// A peer's rate and ours in the reference mode beside it.
#[derive(Debug, Serialize)]
struct PeerRow {
    command: String,
    steps_per_s: f64,
    ours_over_peer: f64,
}

#[derive(Debug, Serialize)]
struct Row {
    observation: &'static str,
    steps: u64,
    seconds: f64,
    steps_per_s: f64,
    meets_target: bool,
}

/// Runs the benchmark.
pub fn run(args: &EnvArgs) -> Result<()> {
    let map = crate::load::map(&args.map)?;
    let mut rows = Vec::new();
    let mut peers = Vec::new();
    let modes = [
        (ObsMode::Reference, "reference"),
        (ObsMode::Local, "local"),
        (ObsMode::Memory, "memory"),
        (ObsMode::Channels, "channels"),
    ];
    for (mode, name) in modes {
        let mut scenario = Scenario::paper("bench", map.clone(), 1, RewardStructure::Baseline)?;
        scenario.env.observation = mode;
        // The channels observation runs breadth-first searches over the map for every agent and
        // step: a tenth of the steps keeps its row as long as the others.
        let steps = if mode == ObsMode::Channels { args.steps / 10 } else { args.steps };
        let seconds = time_steps(&scenario, steps)?;
        let sps = steps as f64 / seconds;
        rows.push(Row { observation: name, steps, seconds, steps_per_s: sps, meets_target: sps >= TARGET_STEPS_PER_S });
        if mode == ObsMode::Reference {
            for command in &args.peer {
                let theirs = super::peer::rate(command, "steps_per_s")?;
                peers.push(PeerRow { command: command.clone(), steps_per_s: theirs, ours_over_peer: sps / theirs });
            }
        }
    }
    let search = time_searches(&map)?;
    let searchers = time_searchers(&map)?;
    if args.json {
        let doc = serde_json::json!({
            "bench": "env",
            "results": rows,
            "peer_measured": !peers.is_empty(),
            "peers": peers,
            "breadth_first_search": search,
            "searchers": searchers,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!("bench env: {} ({} agents), single thread, random actions", args.map.display(), map.starts().len());
    println!("{:<10} {:>14} {:>12}  target 2,000,000/s", "obs", "env-steps/s", "seconds");
    for r in &rows {
        println!(
            "{:<10} {:>14.0} {:>12.3}  {}",
            r.observation,
            r.steps_per_s,
            r.seconds,
            if r.meets_target { "met" } else { "NOT met" }
        );
    }
    if peers.is_empty() {
        println!(
            "no peer measured: pass --peer COMMAND (printing {{\"steps_per_s\": X}}) to time another environment in the same run"
        );
    }
    for p in &peers {
        println!(
            "reference mode vs `{}` in this run: {:.0} env-steps/s, ours {:.0}x",
            p.command, p.steps_per_s, p.ours_over_peer
        );
    }
    for s in &search {
        println!(
            "breadth-first search on {}: {:.1} us flat-index (the one everything runs), {:.1} us queue of positions, {:.2}x",
            s.map, s.flat_us, s.positions_us, s.speedup
        );
    }
    let rate = |name: &str| searchers.iter().find(|r| r.searcher == name).map_or(f64::NAN, |r| r.steps_per_s);
    for r in &searchers {
        println!(
            "searcher {:<8} {:>10.0} env-steps/s playing ({} steps), {:.1} us a step",
            r.searcher,
            r.steps_per_s,
            r.steps,
            1e6 / r.steps_per_s
        );
    }
    println!(
        "goal searcher vs the shared step searcher in this run: {:.2}x the time per step",
        rate("shared") / rate("goal")
    );
    let sps = |name: &str| rows.iter().find(|r| r.observation == name).map_or(f64::NAN, |r| r.steps_per_s);
    // The memory observation's budget: at most 2x the cost of the local one, same run.
    let slowdown = sps("local") / sps("memory");
    println!(
        "memory vs local: {slowdown:.2}x slower in this run (budget 2x: {})",
        if slowdown <= 2.0 { "met" } else { "NOT met" }
    );
    Ok(())
}

/// Seconds for `workload::random_steps`: one environment, `steps` uniform random actions.
fn time_steps(scenario: &Scenario, steps: u64) -> Result<f64> {
    let start = Instant::now();
    std::hint::black_box(adversar::workload::random_steps(scenario, steps)?);
    Ok(start.elapsed().as_secs_f64())
}

/// One searcher's rate as it plays.
#[derive(Debug, Serialize)]
struct SearcherRow {
    searcher: &'static str,
    steps: u64,
    steps_per_s: f64,
}

/// Each searcher (two searchers against a shadowing adversary on `--map`, the channels
/// observation, 48 instantiations each) timed over its whole evaluation, acting included: the
/// planners, `pretrained/shared`'s step searcher and `pretrained/goal`'s goal searcher.
fn time_searchers(map: &adversar::Map) -> Result<Vec<SearcherRow>> {
    use adversar::experiment::{Adversary, scenario};
    let s = scenario("bench", map, 2, 1, Adversary::SHADOW)?;
    let cfg = adversar::eval::EvalConfig { envs: 48, cap: 3000, seed: 1, record: None };
    let (shared, shared_weights) = crate::policy_dir::read("pretrained/shared")?;
    let shared_scenario =
        adversar::experiment::fit_policy(&s, &shared, "shared", adversar::Role::Cooperative)?.scenario;
    let goal = adversar::goal::read(
        &std::fs::read_to_string("pretrained/goal/manifest.json")?,
        &std::fs::read("pretrained/goal/policy.safetensors")?,
    )?
    .1;
    let goal = std::sync::Arc::new(goal);
    let mut rows = Vec::new();
    for name in ["frontier", "lure", "shared", "goal"] {
        let (scenario, mut coop): (&Scenario, Box<dyn adversar::baseline::Policy>) = match name {
            "shared" => (
                &shared_scenario,
                Box::new(adversar::train::LearnedPolicy::load(
                    &shared,
                    &shared_weights,
                    adversar::Role::Cooperative,
                    &shared_scenario,
                    "shared",
                )?),
            ),
            "goal" => (&s, Box::new(adversar::goal::GoalPolicy::new(goal.clone(), false))),
            planner => (&s, adversar::baseline::by_name(planner).ok_or_else(|| anyhow::anyhow!("no {planner}"))?),
        };
        let start = Instant::now();
        let report = adversar::eval::evaluate(scenario, coop.as_mut(), &mut adversar::baseline::Shadow, &cfg)?;
        let seconds = start.elapsed().as_secs_f64();
        let steps: u64 = report.flow_times.iter().map(|t| u64::from(t.unwrap_or(cfg.cap))).sum();
        rows.push(SearcherRow { searcher: name, steps, steps_per_s: steps as f64 / seconds });
    }
    Ok(rows)
}

/// One map's breadth-first searches: ours against the straightforward one, same run.
#[derive(Debug, Serialize)]
struct SearchRow {
    map: String,
    /// Mean microseconds of `adversar::map::bfs` from one free cell.
    flat_us: f64,
    /// The same for [`bfs_by_positions`].
    positions_us: f64,
    /// `positions_us / flat_us`.
    speedup: f64,
}

/// A search from every free cell of `--map` and of a generated 32x32 map (each four times), ours
/// and the straightforward one interleaved; both must give the same distances.
fn time_searches(map: &adversar::Map) -> Result<Vec<SearchRow>> {
    use adversar::map::{Family, GenerateConfig, generate};
    let cfg =
        GenerateConfig { rows: 32, cols: 32, agents: 4, targets: 2, family: Family::Rooms, ..GenerateConfig::paper() };
    let large = generate(&cfg, &mut adversar::rng::stream(3, 0))?;
    let mut rows = Vec::new();
    for (name, map) in [("--map".to_owned(), map), ("rooms 32x32".to_owned(), &large)] {
        let cells: Vec<adversar::Pos> = map.free_cells().collect();
        let (mut flat, mut positions) = (0.0, 0.0);
        for _ in 0..4 {
            let start = Instant::now();
            for &c in &cells {
                std::hint::black_box(adversar::map::bfs(map, [c]));
            }
            flat += start.elapsed().as_secs_f64();
            let start = Instant::now();
            for &c in &cells {
                std::hint::black_box(bfs_by_positions(map, c));
            }
            positions += start.elapsed().as_secs_f64();
        }
        for &c in cells.iter().step_by(7) {
            anyhow::ensure!(adversar::map::bfs(map, [c]).as_slice() == bfs_by_positions(map, c), "the searches differ");
        }
        let n = (4 * cells.len()).max(1) as f64;
        rows.push(SearchRow {
            map: name,
            flat_us: flat / n * 1e6,
            positions_us: positions / n * 1e6,
            speedup: positions / flat,
        });
    }
    Ok(rows)
}

/// The search the environment and the planners ran before `adversar::map::bfs` took flat indices:
/// a queue of positions, each cell's neighbours through `Map::neighbours`. The old `bfs` exactly,
/// distances only; the reference in `map/path.rs`'s test also keeps parents and order (the old
/// planner tree), which would make this baseline slower than what was replaced.
fn bfs_by_positions(map: &adversar::Map, source: adversar::Pos) -> Vec<u32> {
    let mut dist = vec![u32::MAX; map.len()];
    let mut queue = std::collections::VecDeque::from([source]);
    dist[map.index(source)] = 0;
    while let Some(p) = queue.pop_front() {
        let d = dist[map.index(p)] + 1;
        for q in map.neighbours(p) {
            if dist[map.index(q)] == u32::MAX {
                dist[map.index(q)] = d;
                queue.push_back(q);
            }
        }
    }
    dist
}
