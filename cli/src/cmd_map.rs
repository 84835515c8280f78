//! `adversar map check|show`: validate maps and render them in the terminal.

use std::path::PathBuf;
use std::process::ExitCode;

use adversar::map::{Family, GenerateConfig, generate};
use adversar::{Map, Pos};
use anyhow::Result;
use clap::Subcommand;

/// Map subcommands.
#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// Validate map files and print every error with row and column.
    Check {
        /// Map files in the reference text format.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Render a map in the terminal.
    Show {
        /// A map file.
        file: PathBuf,
    },
    /// Generate random solvable maps (every free cell reachable) of one family.
    Generate {
        /// Seed: map k of seed s is always the same map.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// How many maps.
        #[arg(long, default_value_t = 1)]
        count: usize,
        /// Size as ROWSxCOLS, border included.
        #[arg(long, default_value = "20x20")]
        size: String,
        /// Agent start cells.
        #[arg(long, default_value_t = 3)]
        agents: usize,
        /// Targets.
        #[arg(long, default_value_t = 2)]
        targets: usize,
        /// The family: bars (a walled room with wall bars), rooms (rooms joined by doors), maze, caves.
        #[arg(long, default_value = "bars", value_parser = ["bars", "rooms", "maze", "caves"])]
        family: String,
        /// Folder to write `gen_<seed>_<k>.txt` (`<family>_<seed>_<k>.txt` for the other families) into; without it the maps are printed.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs a map subcommand.
pub fn run(cmd: MapCommand) -> Result<ExitCode> {
    match cmd {
        MapCommand::Check { files } => {
            let mut bad = 0;
            for file in &files {
                match crate::load::map(file) {
                    Ok(map) => println!(
                        "ok  {}: {}x{}, {} agents, {} targets",
                        file.display(),
                        map.rows(),
                        map.cols(),
                        map.starts().len(),
                        map.targets().len()
                    ),
                    Err(e) => {
                        bad += 1;
                        println!("BAD {e:#}");
                    }
                }
            }
            println!("{} of {} maps valid", files.len() - bad, files.len());
            Ok(if bad == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
        }
        MapCommand::Generate { seed, count, size, agents, targets, family, out } => {
            let (rows, cols) = size
                .split_once('x')
                .and_then(|(r, c)| Some((r.trim().parse().ok()?, c.trim().parse().ok()?)))
                .ok_or_else(|| anyhow::anyhow!("--size: `{size}` is not ROWSxCOLS, e.g. 20x20"))?;
            let family = Family::parse(&family)?;
            let cfg = GenerateConfig { rows, cols, agents, targets, family, ..GenerateConfig::paper() };
            if let Some(dir) = &out {
                std::fs::create_dir_all(dir)?;
            }
            for k in 0..count {
                let map = generate(&cfg, &mut adversar::rng::stream(seed, k as u64))?;
                match &out {
                    Some(dir) => {
                        // The bars family keeps the name the map-general policy's sets were written with.
                        let prefix = if family == Family::Bars { "gen" } else { family.name() };
                        let path = dir.join(format!("{prefix}_{seed}_{k}.txt"));
                        std::fs::write(&path, map.to_text())?;
                        println!("{}", path.display());
                    }
                    None => println!("{}", map.to_text()),
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        MapCommand::Show { file } => {
            let map = crate::load::map(&file)?;
            print!("{}", render(&map));
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The map drawn with block characters: walls solid, agents as digits, targets as letters.
pub fn render(map: &Map) -> String {
    let mut out = String::new();
    for r in 0..map.rows() {
        for c in 0..map.cols() {
            let ch = map.char_at(Pos::new(r, c));
            match ch {
                '#' => out.push_str("██"),
                ' ' => out.push_str("· "),
                _ => {
                    out.push(ch);
                    out.push(' ');
                }
            }
        }
        out.push('\n');
    }
    out.push_str(&format!(
        "{}x{}, {} agents (digits), {} targets (letters)\n",
        map.rows(),
        map.cols(),
        map.starts().len(),
        map.targets().len()
    ));
    out
}
