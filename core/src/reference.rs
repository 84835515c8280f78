//! Where the authors' reference maps are found: one setting, so nothing copies them in.
//!
//! The maps have no licence, so this repository never holds them. A user points
//! [`REFERENCE_MAPS_VAR`] at a copy of the authors' `envs/magw/maps` folder; without it the
//! folder [`REFERENCE_MAPS_DEFAULT`] beside the checkout is tried. Core only computes the path;
//! the front ends read the variable and the files.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// The environment variable naming the reference maps folder.
pub const REFERENCE_MAPS_VAR: &str = "ADVERSAR_REFERENCE_MAPS";

/// The folder tried when the variable is unset, relative to the repository root.
pub const REFERENCE_MAPS_DEFAULT: &str = "../shared/reference/maps";

/// Where a user gets the maps, for messages.
pub const REFERENCE_MAPS_SOURCE: &str = "the authors' AdverSAR repository, folder `envs/magw/maps`";

/// The reference maps folder: the variable's value when set and not empty, else the default
/// beside `repo`.
pub fn reference_maps_dir(var: Option<&OsStr>, repo: &Path) -> PathBuf {
    match var {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => repo.join(REFERENCE_MAPS_DEFAULT),
    }
}

/// The one line said when the folder is missing: where it was looked for and how to provide it.
pub fn missing_reference_maps(dir: &Path) -> String {
    format!(
        "the reference maps are not at {} (get them from {REFERENCE_MAPS_SOURCE} and set \
         {REFERENCE_MAPS_VAR} to that folder)",
        dir.display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_wins_and_an_empty_one_is_unset() {
        let repo = Path::new("/repo");
        assert_eq!(reference_maps_dir(Some(OsStr::new("/maps")), repo), PathBuf::from("/maps"));
        assert_eq!(reference_maps_dir(Some(OsStr::new("")), repo), repo.join("../shared/reference/maps"));
        assert_eq!(reference_maps_dir(None, repo), repo.join("../shared/reference/maps"));
    }
}
