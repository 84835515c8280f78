//! Shared helpers for the integration tests: where the reference material and our maps live, and reading them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use adversar::reference::{REFERENCE_MAPS_VAR, missing_reference_maps, reference_maps_dir as locate};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Name fragment every test that reads the reference maps carries (its module is `reference_maps`),
/// so `test.sh` can skip exactly those when the maps are absent: `--skip reference_maps::`.
pub const REFERENCE_MAPS_TESTS: &str = "reference_maps::";

/// The authors' reference maps (read from where [`REFERENCE_MAPS_VAR`] points, never copied).
///
/// Panics when called from a test outside a `reference_maps` module, so that no test needing
/// the maps escapes `test.sh`'s skip filter, and when the folder is missing, with the line that
/// says how to provide it.
pub fn reference_maps_dir() -> PathBuf {
    let test = std::thread::current().name().unwrap_or_default().to_owned();
    assert!(
        test.contains(REFERENCE_MAPS_TESTS),
        "test `{test}` reads the reference maps, so it must live in a `reference_maps` module"
    );
    let dir = locate(std::env::var_os(REFERENCE_MAPS_VAR).as_deref(), &workspace_root());
    assert!(dir.is_dir(), "{}", missing_reference_maps(&dir));
    dir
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

/// The crates ARCHITECTURE.md maps module by module, with their root files.
pub const CRATES: [(&str, &str); 4] = [
    ("core", "core/src/lib.rs"),
    ("cli", "cli/src/main.rs"),
    ("wasm", "wasm/src/lib.rs"),
    ("python", "python/src/lib.rs"),
];

/// A module's path inside its crate, `[]` for the crate root.
pub type ModulePath = Vec<String>;

/// Every module of the crate whose root file is `root`, with the file that holds it (inline `mod`
/// blocks are part of their file's module).
pub fn modules(root: &Path) -> BTreeMap<ModulePath, PathBuf> {
    fn walk(dir: &Path, prefix: &ModulePath, out: &mut BTreeMap<ModulePath, PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for path in entries {
            let name = path.file_stem().and_then(|n| n.to_str()).unwrap_or("").to_owned();
            if path.is_dir() {
                let mut inner = prefix.clone();
                inner.push(name.clone());
                if path.join("mod.rs").is_file() {
                    out.insert(inner.clone(), path.join("mod.rs"));
                }
                walk(&path, &inner, out);
            } else if path.extension().is_some_and(|e| e == "rs") && !matches!(name.as_str(), "mod" | "lib" | "main") {
                let mut module = prefix.clone();
                module.push(name);
                out.insert(module, path);
            }
        }
    }
    let mut out = BTreeMap::new();
    out.insert(Vec::new(), root.to_path_buf());
    walk(root.parent().unwrap(), &Vec::new(), &mut out);
    out
}
