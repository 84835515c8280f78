//! Building the page's wasm bundle: `cargo build` of the facade for wasm32, then wasm-bindgen's
//! library to write the JS glue into `web/pkg`, only when the bundle is missing or older than its
//! sources.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Instant, SystemTime};

use anyhow::{Context, Result, bail};

/// The file wasm-bindgen writes for the facade; its age decides staleness.
pub const BUNDLE_WASM: &str = "adversar_wasm_bg.wasm";

/// The cargo profile of the bundle (root `Cargo.toml`: release with whole-program LTO).
const PROFILE: &str = "wasm-bundle";

/// Where the bundle goes, relative to the workspace root.
pub fn pkg_dir(root: &Path) -> PathBuf {
    root.join("web").join("pkg")
}

/// True when the bundle exists and is newer than every source it is built from.
pub fn is_fresh(root: &Path) -> bool {
    let Some(built) = modified(&pkg_dir(root).join(BUNDLE_WASM)) else { return false };
    let mut newest = None;
    for source in ["core", "wasm", "Cargo.toml", "Cargo.lock", ".cargo/config.toml"] {
        newest = newest.max(newest_under(&root.join(source)));
    }
    newest.is_none_or(|n| n <= built)
}

/// Builds the bundle unless it is fresh; prints what it does, since a cold build takes minutes.
pub fn ensure_bundle(root: &Path) -> Result<()> {
    if is_fresh(root) {
        return Ok(());
    }
    let started = Instant::now();
    eprintln!(
        "building the wasm bundle (cargo build --target wasm32-unknown-unknown --profile {PROFILE} -p adversar-wasm) ..."
    );
    let wasm = cargo_build_wasm(root)?;
    let pkg = pkg_dir(root);
    bindgen(&wasm, &pkg, Glue::Web)?;
    let size = std::fs::metadata(pkg.join(BUNDLE_WASM)).map(|m| m.len()).unwrap_or(0);
    eprintln!("bundle ready in {:.1} s: {} ({} KiB)", started.elapsed().as_secs_f64(), pkg.display(), size / 1024);
    Ok(())
}

/// Which JS glue wasm-bindgen writes.
#[derive(Debug, Clone, Copy)]
pub enum Glue {
    /// An ES module for the page (`init()` fetches the `.wasm` beside it).
    Web,
    /// A CommonJS module for Node (`adversar bench wasm`).
    Node,
}

/// Writes the bundle for `wasm` into `out`.
pub fn bindgen(wasm: &Path, out: &Path, glue: Glue) -> Result<()> {
    let mut bindgen = wasm_bindgen_cli_support::Bindgen::new();
    // The name section (258 KB) only names functions in stack traces; errors reach the page as
    // messages from the facade's one error conversion.
    bindgen.input_path(wasm).typescript(false).remove_name_section(true);
    match glue {
        // Without omit_default_module_path(false) the web loader has no default URL for the .wasm file.
        Glue::Web => bindgen.web(true)?.omit_default_module_path(false),
        Glue::Node => bindgen.nodejs(true)?,
    };
    bindgen.generate(out).with_context(|| format!("wasm-bindgen on {}", wasm.display()))
}

/// Runs cargo for the facade and returns the path of the `.wasm` it produced.
pub fn cargo_build_wasm(root: &Path) -> Result<PathBuf> {
    ensure_wasm_target(root)?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut child = Command::new(cargo)
        .current_dir(root)
        .args(["build", "--target", "wasm32-unknown-unknown", "--profile", PROFILE, "-p", "adversar-wasm"])
        .arg("--message-format=json-render-diagnostics")
        .stdout(Stdio::piped())
        .spawn()
        .context("cannot run cargo")?;
    let mut artifact = None;
    let stdout = child.stdout.take().context("cargo's stdout")?;
    for line in std::io::BufReader::new(stdout).lines() {
        let line = line?;
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(&line) else { continue };
        if msg["reason"] == "compiler-artifact" && msg["target"]["name"] == "adversar_wasm" {
            let files = msg["filenames"].as_array().into_iter().flatten();
            artifact = files.filter_map(|f| f.as_str()).find(|f| f.ends_with(".wasm")).map(PathBuf::from).or(artifact);
        }
    }
    if !child.wait()?.success() {
        bail!(
            "cargo build of adversar-wasm for {TARGET} failed (its errors are above)",
            TARGET = "wasm32-unknown-unknown"
        );
    }
    artifact.context("cargo built no adversar_wasm.wasm")
}

/// Adds the wasm32 target with rustup when it is missing (as `run.sh` does); without rustup, says
/// which target is missing and the command that adds it.
fn ensure_wasm_target(root: &Path) -> Result<()> {
    const TARGET: &str = "wasm32-unknown-unknown";
    let installed = Command::new("rustup").current_dir(root).args(["target", "list", "--installed"]).output();
    let Ok(installed) = installed else {
        // No rustup: the toolchain was installed some other way; cargo's own error will follow.
        return Ok(());
    };
    if String::from_utf8_lossy(&installed.stdout).lines().any(|l| l.trim() == TARGET) {
        return Ok(());
    }
    eprintln!("the Rust target {TARGET} is missing: running `rustup target add {TARGET}`");
    let added = Command::new("rustup").current_dir(root).args(["target", "add", TARGET]).status();
    match added {
        Ok(status) if status.success() => Ok(()),
        _ => bail!(
            "the page needs the Rust target {TARGET}, and `rustup target add {TARGET}` failed; \
             run it yourself (it downloads the target's standard library), then `adversar serve` again"
        ),
    }
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// The newest modification time of a file or of any file below a folder (build folders skipped).
fn newest_under(path: &Path) -> Option<SystemTime> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_dir() {
        return meta.modified().ok();
    }
    let mut newest = None;
    for entry in std::fs::read_dir(path).ok()?.flatten() {
        let name = entry.file_name();
        if matches!(name.to_str(), Some("target" | "pkg" | "node_modules")) {
            continue;
        }
        newest = newest.max(newest_under(&entry.path()));
    }
    newest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_bundle_is_stale() {
        let dir = std::env::temp_dir().join(format!("adversar-serve-build-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("core")).unwrap();
        std::fs::write(dir.join("core/lib.rs"), "//! x").unwrap();
        assert!(!is_fresh(&dir));
        std::fs::create_dir_all(pkg_dir(&dir)).unwrap();
        std::fs::write(pkg_dir(&dir).join(BUNDLE_WASM), b"\0asm").unwrap();
        assert!(is_fresh(&dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
