//! `adversar comms`: flow time against the communication radius, for a trained team and the
//! planners, with no adversary, a shadowing one and a falsifying one, on the held-out generated
//! maps; a table (COMMS.md), the numbers (comms.json) and a figure (comms.svg). It first trains a
//! team of its own at a finite radius against a falsifying adversary (`train`), and plays that
//! team and its learned falsifier beside the others.
//!
//! What is played comes from the core (`experiment::comms` for the adversaries and the radius,
//! `experiment::over_seeds` for each row, the same instantiations for every row); this driver
//! reads the policy folders, trains the team, and writes the table, the numbers and the figure.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use adversar::experiment::general::{QUICK_GENERAL_STEPS, general_tests};
use adversar::experiment::{Adversary, COMMS_ADVERSARIES, Player, Players, SeedRow, at_radius, over_seeds};
use adversar::summary::Spread;
use adversar::{Role, Scenario};
use anyhow::{Context, Result, bail};
use clap::Args;
use plotters::prelude::*;
use serde::Serialize;

use crate::policy_dir;

mod train;

/// Options of `adversar comms`.
#[derive(Debug, Args)]
pub struct CommsArgs {
    /// The trained team: a policy folder with the memory observation (default: the shipped
    /// map-general one).
    #[arg(long, default_value = "pretrained/general")]
    policy: PathBuf,
    /// Radii to play, comma-separated; `unlimited` is the paper's one shared knowledge.
    #[arg(long, default_value = "0,2,4,8,unlimited")]
    radii: String,
    /// Evaluation seeds 0..N (each gives every map its own 12 instantiations).
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Held-out generated maps to play (at most the 8 the map-general policy is tested on).
    #[arg(long, default_value_t = 8)]
    maps: usize,
    /// Instantiations per map and seed.
    #[arg(long, default_value_t = 12)]
    envs: usize,
    /// Step cap per instantiation.
    #[arg(long, default_value_t = 3_000)]
    cap: u32,
    /// Whether messages carry their sender's role (what `nearest-trusting` needs to believe teammates).
    #[arg(long)]
    roles_known: bool,
    /// Environment steps of the team trained here at `--train-radius` against a falsifying
    /// adversary, per seed (one team per evaluation seed); 0 trains none.
    #[arg(long, default_value_t = QUICK_GENERAL_STEPS)]
    train_steps: u64,
    /// The communication radius the team trained here learns with.
    #[arg(long, default_value_t = 4)]
    train_radius: u16,
    /// Folder of the trained teams (`seed-<k>` in it; default `<out>/trained`): a folder whose
    /// policy is there is played as it is, so another run can reuse the teams of this one.
    #[arg(long)]
    train_dir: Option<PathBuf>,
    /// Seeds trained at a time.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Folder for COMMS.md, comms.json and comms.svg (and the trained teams unless `--train-dir`).
    #[arg(long, default_value = "results/comms")]
    out: PathBuf,
}

/// The planners beside the learned teams.
const PLANNERS: [&str; 3] = ["nearest", "nearest-trusting", "frontier"];

/// Who plays the cooperative part.
enum CommsTeam {
    /// One policy folder, the same for every evaluation seed.
    Fixed(String),
    /// The team trained here, seed `k` for evaluation seed `k`.
    Trained,
    /// A classical policy by name.
    Planner(&'static str),
}

/// One (radius, adversary, team) cell of the table.
#[derive(Debug, Serialize)]
struct Row {
    radius: Option<u16>,
    adversary: &'static str,
    team: String,
    /// Per evaluation seed over every map: mean flow time, finished and played, oracle bound.
    #[serde(flatten)]
    result: SeedRow,
}

/// Runs the experiment.
pub fn run(args: &CommsArgs) -> Result<()> {
    let radii = parse_radii(&args.radii)?;
    let maps: Vec<Scenario> = general_tests()?.into_iter().take(args.maps).collect();
    if maps.is_empty() || args.seeds == 0 {
        bail!("--maps and --seeds must be at least 1");
    }
    let trained_dirs = if args.train_steps == 0 {
        Vec::new()
    } else {
        let plan = train::TrainPlan {
            out: &args.train_dir.clone().unwrap_or_else(|| args.out.join("trained")),
            radius: args.train_radius,
            steps: args.train_steps,
            seeds: args.seeds,
            jobs: args.jobs,
            quiet: args.quiet,
        };
        match train::train_teams(&plan)? {
            Some(dirs) => dirs,
            None => bail!("interrupted; run the same command again to continue training"),
        }
    };
    let spec = args.policy.to_string_lossy().into_owned();
    let mut teams = vec![(
        args.policy.file_name().and_then(|n| n.to_str()).unwrap_or("trained").to_owned(),
        CommsTeam::Fixed(spec.clone()),
    )];
    if !trained_dirs.is_empty() {
        teams.push((trained_name(args), CommsTeam::Trained));
    }
    teams.extend(PLANNERS.map(|p| (p.to_owned(), CommsTeam::Planner(p))));
    let adversaries: Vec<(&str, Adversary)> =
        COMMS_ADVERSARIES.into_iter().filter(|(_, a)| !a.is_learned() || !trained_dirs.is_empty()).collect();
    let dir_of = |seed: u64| trained_dirs[seed as usize].to_string_lossy().into_owned();
    // Every policy folder is read once, before anything plays.
    let mut folders = std::collections::HashMap::new();
    for dir in std::iter::once(spec.clone()).chain((0..trained_dirs.len() as u64).map(dir_of)) {
        let player = policy_dir::read_player(&dir)?;
        folders.insert(dir, player);
    }
    let mut rows = Vec::new();
    for &radius in &radii {
        for &(adversary_name, adversary) in &adversaries {
            for (team_name, team) in &teams {
                let scenarios: Vec<Scenario> =
                    maps.iter().map(|base| at_radius(base, radius, adversary, args.roles_known)).collect();
                let players = |scenario: &Scenario, seed: u64| -> adversar::Result<Players> {
                    let learned = |dir: &str, role| folders[dir].player()?.policy(scenario, role);
                    let coop = match team {
                        CommsTeam::Fixed(spec) => learned(spec, Role::Cooperative)?,
                        CommsTeam::Trained => learned(&dir_of(seed), Role::Cooperative)?,
                        CommsTeam::Planner(name) => Player::Classical(name).policy(scenario, Role::Cooperative)?,
                    };
                    let adv = match adversary.planner() {
                        Some(name) => Player::Classical(name).policy(scenario, Role::Adversary)?,
                        None => learned(&dir_of(seed), Role::Adversary)?,
                    };
                    Ok((coop, adv))
                };
                let result = over_seeds(&scenarios, 0..args.seeds, args.envs, args.cap, players)
                    .with_context(|| format!("radius {}, {}, {team_name}", radius_name(radius), adversary_name))?;
                let row = Row { radius, adversary: adversary_name, team: team_name.clone(), result };
                eprintln!(
                    "radius {}, {}, {team_name}: {}",
                    radius_name(radius),
                    adversary_name,
                    spread(&row.result.mean_per_seed)
                );
                rows.push(row);
            }
        }
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let json = serde_json::json!({
        "policy": spec,
        "trained": (!trained_dirs.is_empty()).then(|| serde_json::json!({
            "radius": args.train_radius,
            "steps": args.train_steps,
            "falsify": true,
            "folders": trained_dirs.iter().map(|d| d.strip_prefix(&args.out).unwrap_or(d)).collect::<Vec<_>>(),
        })),
        "maps": maps.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
        "seeds": args.seeds,
        "envs": args.envs,
        "cap": args.cap,
        "roles_known": args.roles_known,
        "rows": rows,
    });
    std::fs::write(args.out.join("comms.json"), serde_json::to_string_pretty(&json)?)?;
    std::fs::write(args.out.join("COMMS.md"), table(args, &maps, !trained_dirs.is_empty(), &rows))?;
    let team_names: Vec<String> = teams.iter().map(|(n, _)| n.clone()).collect();
    figure(&args.out.join("comms.svg"), &radii, &adversaries, &team_names, &rows)?;
    println!("wrote {}/COMMS.md, comms.json and comms.svg", args.out.display());
    Ok(())
}

/// The trained team's name in the table.
fn trained_name(args: &CommsArgs) -> String {
    format!("trained r{} falsified", args.train_radius)
}

/// `0,2,unlimited` as radii (`None` for unlimited), with an error that names the bad entry.
fn parse_radii(text: &str) -> Result<Vec<Option<u16>>> {
    let radii = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| match s {
            "unlimited" => Ok(None),
            n => n
                .parse::<u16>()
                .map(Some)
                .with_context(|| format!("--radii: `{n}` is neither a whole number of cells nor `unlimited`")),
        })
        .collect::<Result<Vec<_>>>()?;
    if radii.is_empty() {
        bail!("--radii: give at least one radius, for example 0,2,4,8,unlimited");
    }
    Ok(radii)
}

fn radius_name(radius: Option<u16>) -> String {
    radius.map_or_else(|| "unlimited".to_owned(), |r| r.to_string())
}

fn mean(values: &[f64]) -> f64 {
    Spread::of(values).map_or(0.0, |s| s.mean)
}

/// `mean (min-max)` over the seeds.
fn spread(values: &[f64]) -> String {
    Spread::of(values).map_or_else(|| "-".to_owned(), |s| format!("{:.0} ({:.0}-{:.0})", s.mean, s.min, s.max))
}

fn table(args: &CommsArgs, maps: &[Scenario], trained: bool, rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Flow time against the communication radius\n");
    let _ = writeln!(
        s,
        "`adversar comms --policy {} --radii {} --seeds {} --maps {} --envs {} --cap {}{}`: {} held-out generated \
         maps ({}), {} instantiations each per evaluation seed 0..{}, the same for every row. Each cell is the mean \
         flow time over every instantiation (an unfinished one counted as the cap), as the mean over the seeds with \
         the seeds' range, then finished / played. Unlimited is a radius larger than the map, so the planners read \
         their own copy of the team's knowledge at every radius; `nearest-trusting` believes only what it trusts. \
         Messages carry their sender's role: {}.\n",
        args.policy.display(),
        args.radii,
        args.seeds,
        args.maps,
        args.envs,
        args.cap,
        if args.roles_known { " --roles-known" } else { "" },
        maps.len(),
        maps.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "),
        args.envs,
        args.seeds,
        if args.roles_known { "yes" } else { "no (so `nearest-trusting` believes only its own visits)" },
    );
    if trained {
        let _ = writeln!(
            s,
            "`{}` is a team trained here, one per seed (`--train-steps {}`, seed k plays evaluation seed k): the \
             map-general setup (memory observation, coverage reward, random targets on the 16 generated training \
             maps, alternating training) at radius {} against an adversary that falsifies, claiming every cell it \
             stands on as visited. `learned falsifying` is that seed's adversary, trained beside it.\n",
            trained_name(args),
            args.train_steps,
            args.train_radius,
        );
    }
    let _ = writeln!(s, "| radius | adversary | team | flow time | finished | oracle |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {}/{} | {:.0} |",
            radius_name(r.radius),
            r.adversary,
            r.team,
            spread(&r.result.mean_per_seed),
            r.result.finished,
            r.result.played,
            mean(&r.result.oracle_per_seed)
        );
    }
    s
}

/// One panel per adversary: mean flow time against the radius, a line per team.
fn figure(
    path: &Path,
    radii: &[Option<u16>],
    adversaries: &[(&str, Adversary)],
    teams: &[String],
    rows: &[Row],
) -> Result<()> {
    let root = SVGBackend::new(path, (400 * adversaries.len() as u32, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let top = rows.iter().flat_map(|r| r.result.mean_per_seed.iter().copied()).fold(1.0, f64::max) * 1.1;
    let panels = root.split_evenly((1, adversaries.len()));
    for (adversary, area) in adversaries.iter().map(|a| a.0).zip(panels.iter()) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("adversary: {adversary}"), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5f64..radii.len() as f64 - 0.5, 0f64..top)?;
        chart
            .configure_mesh()
            .x_labels(radii.len())
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 {
                    radii.get(k as usize).map_or_else(String::new, |r| radius_name(*r))
                } else {
                    String::new()
                }
            })
            .x_desc("communication radius")
            .y_desc("mean flow time (steps)")
            .draw()?;
        for (k, team) in teams.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let points: Vec<(f64, f64)> = radii
                .iter()
                .enumerate()
                .filter_map(|(x, radius)| {
                    rows.iter()
                        .find(|r| r.radius == *radius && r.adversary == adversary && r.team == *team)
                        .map(|r| (x as f64, mean(&r.result.mean_per_seed)))
                })
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(team.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour));
            chart.draw_series(points.into_iter().map(|p| Circle::new(p, 3, colour.filled())))?;
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_radii;

    #[test]
    fn radii_parse_and_a_bad_one_is_named() {
        assert_eq!(parse_radii("0, 4,unlimited").unwrap(), vec![Some(0), Some(4), None]);
        let err = format!("{:#}", parse_radii("2,far").unwrap_err());
        assert!(err.contains("`far` is neither"), "{err}");
        assert!(parse_radii(" , ").is_err());
    }
}
