//! Shared helpers for the integration tests: where the reference material lives.

use std::path::PathBuf;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `../shared/reference/maps` beside the checkout (read from there, never copied).
pub fn reference_maps_dir() -> PathBuf {
    workspace_root().join("../shared/reference/maps")
}
