//! Shared helpers for the integration tests: where the reference material and our maps live, and reading them.

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `../shared/reference/maps` beside the checkout (read from there, never copied).
pub fn reference_maps_dir() -> PathBuf {
    workspace_root().join("../shared/reference/maps")
}

/// The maps this project ships, `maps/` at the workspace root.
pub fn maps_dir() -> PathBuf {
    workspace_root().join("maps")
}

/// Every `.txt` file in `dir`, sorted by name so failures list in a stable order.
pub fn map_files(dir: &Path) -> Vec<PathBuf> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    let mut files: Vec<PathBuf> = entries
        .map(|entry| entry.unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display())).path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "txt"))
        .collect();
    files.sort();
    files
}

/// The text of a file; the test crate may read files, only `core` must not.
pub fn read_text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The text of `name` in the reference maps directory.
pub fn reference_map_text(name: &str) -> String {
    read_text(&reference_maps_dir().join(name))
}
