//! Reading maps and scenarios from files, with errors that name the file and the place in it.

use std::path::{Path, PathBuf};

use adversar::{Map, RewardStructure, Scenario, ScenarioFile};
use anyhow::{Context, Result, anyhow};

/// Reads and validates a map file; the error lists every bad cell with the file name.
pub fn map(path: &Path) -> Result<Map> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read map {}", path.display()))?;
    // Bytes that are not UTF-8 become replacement characters, which the reader reports as binary.
    let text = String::from_utf8_lossy(&bytes);
    Map::parse(&text).map_err(|errors| {
        let lines: Vec<String> = errors.iter().map(|e| format!("{}: {e}", path.display())).collect();
        anyhow!("{} problem(s) in {}:\n{}", errors.len(), path.display(), lines.join("\n"))
    })
}

/// The map files (`.txt`) directly in `dir`, sorted: the reference maps are read in place this
/// way, never copied (they have no licence).
pub fn map_files(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    files.sort();
    Ok(files)
}

/// A scenario from a `.toml`/`.json` scenario file, or from a map file with the paper's settings
/// (`adversaries` last start digits are adversaries).
pub fn scenario(path: &Path, adversaries: usize, reward: RewardStructure) -> Result<Scenario> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scenario").to_owned();
    let is_map = path.extension().is_some_and(|e| e == "txt");
    if is_map {
        let map = map(path)?;
        return Scenario::paper(&stem, map, adversaries, reward).with_context(|| format!("{}", path.display()));
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read scenario {}", path.display()))?;
    let file = ScenarioFile::parse(&text).with_context(|| format!("{}", path.display()))?;
    let map = match (&file.map, &file.map_inline) {
        (Some(rel), None) => self::map(&path.parent().unwrap_or(Path::new(".")).join(rel))?,
        (None, Some(text)) => {
            Map::parse(text).map_err(|e| anyhow!("{}: map_inline: {}", path.display(), adversar::Error::Map(e)))?
        }
        _ => return Err(anyhow!("{}: give exactly one of `map` and `map_inline`", path.display())),
    };
    file.build(&stem, map).with_context(|| format!("{}", path.display()))
}

/// The authors' reference maps folder ([`adversar::reference`]: `ADVERSAR_REFERENCE_MAPS`, else
/// `../shared/reference/maps` beside `repo`), or an error that says where it looked and how to
/// provide it.
pub fn reference_maps(repo: &Path) -> Result<PathBuf> {
    use adversar::reference::{REFERENCE_MAPS_VAR, missing_reference_maps, reference_maps_dir};
    let dir = reference_maps_dir(std::env::var_os(REFERENCE_MAPS_VAR).as_deref(), repo);
    if dir.is_dir() { Ok(dir) } else { Err(anyhow!("{}", missing_reference_maps(&dir))) }
}
