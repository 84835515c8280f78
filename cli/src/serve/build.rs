//! Building the page's wasm bundle: `cargo build` of the facade for wasm32, then wasm-bindgen's
//! library to write the JS glue into `web/pkg`, only when the bundle is missing or older than its
//! sources.
//!
//! The facade is built three times. With 128-bit SIMD (every browser the page targets), and with
//! relaxed SIMD as well, whose products fuse multiply and add (`core/src/sac/kernels/fused.rs`):
//! both `.wasm` files sit in `web/pkg` beside one JS glue (the builds export and import the same
//! functions, which is checked here), and the page loads the relaxed one where the browser
//! validates it (`web/wasm.js`). And with threads (relaxed SIMD, atomics and shared memory) into
//! `web/pkg-threads`, which the page's worker trains with where the page is cross-origin isolated
//! (`wasm/src/pool.rs`). Rust builds threads for wasm only on a nightly toolchain with its
//! standard library's source (`-Z build-std`); without one that build is skipped, saying how to
//! add it, and the page trains on one thread.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Instant, SystemTime};

use anyhow::{Context, Result, bail};

/// The file wasm-bindgen writes for the facade; its age decides staleness.
pub const BUNDLE_WASM: &str = "adversar_wasm_bg.wasm";

/// The facade built with relaxed SIMD, beside [`BUNDLE_WASM`] (the page's `web/wasm.js` names it).
pub const BUNDLE_WASM_RELAXED: &str = "adversar_wasm_relaxed_bg.wasm";

/// The JS glue wasm-bindgen writes for the page.
const GLUE_JS: &str = "adversar_wasm.js";

/// The threaded build's folder beside `web/pkg`.
pub const PKG_THREADS: &str = "pkg-threads";

/// The nightly toolchain the threaded build uses (whichever `nightly` rustup has).
const NIGHTLY: &str = "nightly";

/// Which wasm build of the facade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Build {
    /// 128-bit SIMD (`.cargo/config.toml`'s flags).
    Base,
    /// 128-bit and relaxed SIMD.
    Relaxed,
    /// Relaxed SIMD with threads: atomics, a shared memory of at most 2 GiB, the standard library
    /// rebuilt with them (nightly).
    Threads,
}

impl Build {
    /// The two single-threaded builds, the base one first.
    pub const SIMD: [Build; 2] = [Build::Base, Build::Relaxed];

    /// `RUSTFLAGS` (which replace `.cargo/config.toml`'s target flags) and the target folder,
    /// each build its own so that none evicts another's artifacts; none for the base build.
    fn flags(self) -> Option<(&'static str, &'static str)> {
        match self {
            Build::Base => None,
            Build::Relaxed => Some(("-C target-feature=+simd128,+relaxed-simd", "wasm-relaxed")),
            Build::Threads => Some((
                "-C target-feature=+atomics,+bulk-memory,+mutable-globals,+simd128,+relaxed-simd \
                 -C link-arg=--shared-memory -C link-arg=--import-memory -C link-arg=--max-memory=2147483648 \
                 -C link-arg=--export=__wasm_init_tls -C link-arg=--export=__tls_size \
                 -C link-arg=--export=__tls_align -C link-arg=--export=__tls_base",
                "wasm-threads",
            )),
        }
    }
}

/// The cargo profile of the bundle (root `Cargo.toml`: release with whole-program LTO).
const PROFILE: &str = "wasm-bundle";

/// Where the bundle goes, relative to the workspace root.
pub fn pkg_dir(root: &Path) -> PathBuf {
    root.join("web").join("pkg")
}

/// True when the bundle exists and is newer than every source it is built from.
pub fn is_fresh(root: &Path) -> bool {
    built_after_sources(root, &[BUNDLE_WASM, BUNDLE_WASM_RELAXED])
}

/// True when every one of `files` in `web/pkg` exists and is newer than every source.
fn built_after_sources(root: &Path, files: &[&str]) -> bool {
    let built = files.iter().map(|f| modified(&pkg_dir(root).join(f)));
    let Some(built) = built.min().flatten() else { return false };
    let mut newest = None;
    for source in ["core", "wasm", "Cargo.toml", "Cargo.lock", ".cargo/config.toml"] {
        newest = newest.max(newest_under(&root.join(source)));
    }
    newest.is_none_or(|n| n <= built)
}

/// Builds the bundle unless it is fresh; prints what it does, since a cold build takes minutes.
pub fn ensure_bundle(root: &Path) -> Result<()> {
    if ensure_base(root)? {
        build_rest(root)?;
    }
    Ok(())
}

/// Builds the 128-bit SIMD bundle and its JS glue unless they are fresh, and takes a stale
/// relaxed-SIMD or threaded build away, so the page runs on this one alone until [`build_rest`]
/// is done. False when the whole bundle is fresh (there is nothing more to build).
pub fn ensure_base(root: &Path) -> Result<bool> {
    if is_fresh(root) {
        return Ok(false);
    }
    let pkg = pkg_dir(root);
    let _ = std::fs::remove_file(pkg.join(BUNDLE_WASM_RELAXED));
    // A threaded bundle from older sources must not stay behind.
    let _ = std::fs::remove_dir_all(root.join("web").join(PKG_THREADS));
    if !built_after_sources(root, &[BUNDLE_WASM]) {
        let started = Instant::now();
        eprintln!(
            "building the page's wasm (cargo build --target wasm32-unknown-unknown --profile {PROFILE} -p adversar-wasm) ..."
        );
        bindgen(&cargo_build_wasm(root, Build::Base)?, &pkg, Glue::Web)?;
        let size = std::fs::metadata(pkg.join(BUNDLE_WASM)).map(|m| m.len()).unwrap_or(0) / 1024;
        eprintln!("128-bit SIMD build ready in {:.1} s ({size} KiB)", started.elapsed().as_secs_f64());
    }
    Ok(true)
}

/// Builds the relaxed-SIMD bundle beside the base one (checking that both share one JS glue) and,
/// where rustup's nightly with rust-src is there, the threaded one; each appears in `web/` whole,
/// renamed into place once written.
pub fn build_rest(root: &Path) -> Result<()> {
    let started = Instant::now();
    eprintln!("building the relaxed-SIMD and threaded wasm builds ...");
    let pkg = pkg_dir(root);
    let relaxed = target_dir(root).join("relaxed-glue");
    bindgen(&cargo_build_wasm(root, Build::Relaxed)?, &relaxed, Glue::Web)?;
    let glue = |dir: &Path| {
        std::fs::read(dir.join(GLUE_JS)).with_context(|| format!("reading {}", dir.join(GLUE_JS).display()))
    };
    if glue(&pkg)? != glue(&relaxed)? {
        bail!(
            "the relaxed-SIMD build's JS glue ({}) differs from the base build's ({}): the page loads both \
             .wasm files with one glue, so they must export and import the same functions",
            relaxed.join(GLUE_JS).display(),
            pkg.join(GLUE_JS).display()
        );
    }
    let partial = pkg.join(format!("{BUNDLE_WASM_RELAXED}.partial"));
    std::fs::copy(relaxed.join(BUNDLE_WASM), &partial).context("copying the relaxed-SIMD wasm")?;
    std::fs::rename(&partial, pkg.join(BUNDLE_WASM_RELAXED)).context("placing the relaxed-SIMD wasm")?;
    let threads = root.join("web").join(PKG_THREADS);
    // The threaded build rides on a nightly toolchain: when it cannot be built, or fails (a
    // nightly's regression), the page still works, on one thread, and says so.
    match nightly_missing(root) {
        Some(why) => eprintln!("no threaded bundle: {why}; the page trains on one thread"),
        None => {
            let partial = target_dir(root).join("threads-glue");
            let _ = std::fs::remove_dir_all(&partial);
            let built = cargo_build_wasm(root, Build::Threads)
                .and_then(|wasm| bindgen(&wasm, &partial, Glue::Web))
                .and_then(|()| std::fs::rename(&partial, &threads).context("placing the threaded build"));
            if let Err(e) = built {
                let _ = std::fs::remove_dir_all(&threads);
                eprintln!("no threaded bundle: its build failed ({e:#}); the page trains on one thread");
            }
        }
    }
    let size = |f: &str| std::fs::metadata(pkg.join(f)).map(|m| m.len()).unwrap_or(0) / 1024;
    eprintln!(
        "bundle ready in {:.1} s: {} ({} KiB, relaxed SIMD {} KiB)",
        started.elapsed().as_secs_f64(),
        pkg.display(),
        size(BUNDLE_WASM),
        size(BUNDLE_WASM_RELAXED)
    );
    Ok(())
}

/// Cargo's target folder (`CARGO_TARGET_DIR`, else `target` under the workspace).
fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), |d| root.join(d))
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
    // Node's glue keeps it, so that `node --cpu-prof` on the benchmark names wasm's functions.
    bindgen.input_path(wasm).typescript(false).remove_name_section(matches!(glue, Glue::Web));
    match glue {
        // Without omit_default_module_path(false) the web loader has no default URL for the .wasm file.
        Glue::Web => bindgen.web(true)?.omit_default_module_path(false),
        Glue::Node => bindgen.nodejs(true)?,
    };
    bindgen.generate(out).with_context(|| format!("wasm-bindgen on {}", wasm.display()))
}

/// Why the threaded build cannot run here, if it cannot: it needs rustup's nightly toolchain with
/// the wasm32 target and the standard library's source.
pub fn nightly_missing(root: &Path) -> Option<String> {
    let fix = format!("rustup toolchain install {NIGHTLY} --component rust-src --target wasm32-unknown-unknown");
    let sysroot =
        Command::new("rustup").current_dir(root).args(["run", NIGHTLY, "rustc", "--print", "sysroot"]).output();
    let sysroot = match sysroot {
        Ok(out) if out.status.success() => PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()),
        _ => return Some(format!("it needs rustup's {NIGHTLY} toolchain (`{fix}`)")),
    };
    let rustlib = sysroot.join("lib").join("rustlib");
    if !rustlib.join("src").join("rust").join("library").is_dir() {
        return Some(format!("{NIGHTLY} lacks the standard library's source (`{fix}`)"));
    }
    if !rustlib.join("wasm32-unknown-unknown").is_dir() {
        return Some(format!("{NIGHTLY} lacks the wasm32 target (`{fix}`)"));
    }
    None
}

/// Runs cargo for the facade's `build` and returns the path of the `.wasm` it produced.
pub fn cargo_build_wasm(root: &Path, build: Build) -> Result<PathBuf> {
    ensure_wasm_target(root)?;
    let mut command = if build == Build::Threads {
        // The nightly cargo through rustup; a wrapper set for the stable toolchain (clippy's
        // driver, say) would not fit its rustc.
        let mut c = Command::new("rustup");
        c.args(["run", NIGHTLY, "cargo"])
            .env_remove("RUSTC_WORKSPACE_WRAPPER")
            .env_remove("RUSTC_WRAPPER")
            .env_remove("RUSTC");
        c
    } else {
        Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
    };
    command.current_dir(root);
    command.args(["build", "--target", "wasm32-unknown-unknown", "--profile", PROFILE, "-p", "adversar-wasm"]);
    if let Some((flags, dir)) = build.flags() {
        // RUSTFLAGS replaces `.cargo/config.toml`'s target flags, so simd128 is named again; with
        // `--target` it reaches the wasm crates only, not build scripts.
        command.env("RUSTFLAGS", flags);
        command.arg("--target-dir").arg(target_dir(root).join(dir));
    }
    if build == Build::Threads {
        command.args(["-Z", "build-std=std,panic_abort"]);
    }
    let mut child = command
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
        // Without the relaxed-SIMD file the bundle is still stale.
        assert!(!is_fresh(&dir));
        std::fs::write(pkg_dir(&dir).join(BUNDLE_WASM_RELAXED), b"\0asm").unwrap();
        assert!(is_fresh(&dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
