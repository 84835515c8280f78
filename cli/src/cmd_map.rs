//! `adversar map check|show`: validate maps and render them in the terminal.

use std::path::PathBuf;
use std::process::ExitCode;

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
