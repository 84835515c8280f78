//! Tidy checks that keep the architecture invariants of ARCHITECTURE.md true.

use std::path::{Path, PathBuf};

use adversar_tests::{read_text, workspace_root};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir()
            && !matches!(name, "target" | "node_modules" | "pkg" | "pkg-threads" | "out")
            && !name.starts_with('.')
        {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn files_in(crate_dir: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    rust_files(&workspace_root().join(crate_dir), &mut out);
    assert!(!out.is_empty(), "no Rust files under {crate_dir}");
    out
}

/// Architecture Invariant: core has no platform code.
#[test]
fn core_is_pure() {
    let forbidden = [
        "wasm_bindgen",
        "web_sys",
        "js_sys",
        "Instant::now",
        "SystemTime",
        "std::fs",
        "std::net",
        "std::process",
        "println!",
        "eprintln!",
        "print!(",
        "dbg!(",
        "thread::spawn",
        "thread_rng",
        "rand::rng()",
        "cfg(target_arch",
        "std::env::var",
    ];
    let mut hits = Vec::new();
    for file in files_in("core/src") {
        for (n, line) in read_text(&file).lines().enumerate() {
            for word in forbidden {
                if line.contains(word) && !line.trim_start().starts_with("//") {
                    hits.push(format!("{}:{}: `{word}`", file.display(), n + 1));
                }
            }
        }
    }
    assert!(hits.is_empty(), "core must stay pure:\n{}", hits.join("\n"));
}

/// Every Rust file opens with a `//!` line saying what it is.
#[test]
fn every_file_has_a_module_doc() {
    let mut missing = Vec::new();
    for dir in ["core", "cli", "wasm", "python", "tests"] {
        for file in files_in(dir) {
            let text = read_text(&file);
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            if !first.starts_with("//!") {
                missing.push(file.display().to_string());
            }
        }
    }
    assert!(missing.is_empty(), "files without a `//!` first line:\n{}", missing.join("\n"));
}

/// Every Python module of the binding opens with a docstring saying what it is.
#[test]
fn every_python_module_has_a_docstring() {
    let mut missing = Vec::new();
    for dir in ["python/adversar", "python/tests"] {
        let entries = std::fs::read_dir(workspace_root().join(dir)).unwrap_or_else(|e| panic!("{dir}: {e}"));
        for path in entries.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "py")) {
            let text = read_text(&path);
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            if !first.starts_with("\"\"\"") {
                missing.push(path.display().to_string());
            }
        }
    }
    assert!(missing.is_empty(), "Python modules without a docstring first:\n{}", missing.join("\n"));
}

/// Architecture Invariant: only the python crate depends on PyO3 or NumPy's bindings.
#[test]
fn only_python_touches_pyo3() {
    for krate in ["core", "cli", "wasm", "tests"] {
        let manifest = read_text(&workspace_root().join(krate).join("Cargo.toml"));
        for dep in ["pyo3", "numpy"] {
            let uses = manifest.lines().any(|l| l.trim_start().starts_with(dep));
            assert!(!uses, "{krate}/Cargo.toml depends on {dep}");
        }
    }
    let python = read_text(&workspace_root().join("python/Cargo.toml"));
    assert!(python.lines().any(|l| l.starts_with("pyo3")), "python/Cargo.toml no longer names pyo3");
}

/// Architecture Invariant: only the wasm crate depends on wasm-bindgen, js-sys or web-sys.
#[test]
fn only_wasm_touches_the_web() {
    for krate in ["core", "cli", "python", "tests"] {
        let manifest = read_text(&workspace_root().join(krate).join("Cargo.toml"));
        for dep in ["wasm-bindgen", "js-sys", "web-sys", "serde-wasm-bindgen"] {
            let uses = manifest.lines().any(|l| l.trim_start().starts_with(dep) && !l.contains("cli-support"));
            assert!(!uses, "{krate}/Cargo.toml depends on {dep}");
        }
    }
}

/// Every source file under `dir` (Rust, JavaScript, Python, shell, the page's HTML and CSS), as
/// paths relative to the workspace root with `/` separators.
fn source_files(root: &Path, dir: &Path, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        // Build outputs and what commands write (`out/`, the bundles), not sources.
        let built = matches!(name, "target" | "node_modules" | "pkg" | "pkg-threads" | "__pycache__")
            || (dir == root && name == "out");
        let skipped = built || name.starts_with('.');
        if path.is_dir() && !skipped {
            source_files(root, &path, out);
        } else if path.is_file()
            && path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| matches!(e, "rs" | "js" | "mjs" | "py" | "sh" | "html" | "css"))
        {
            let rel = path.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
            out.push(rel);
        }
    }
}

/// The backticked words of `text` that look like paths (`core/src/env/mod.rs`, `sac/`, `run.sh`).
fn backticked_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, piece) in text.split('`').enumerate() {
        if i % 2 == 1 && !piece.contains(' ') && (piece.contains('/') || piece.contains('.')) {
            out.push(piece.trim_start_matches("./").to_owned());
        }
    }
    out
}

/// Whether `name` names `file` and no other of `files`: it is `file`'s path or a tail of it that
/// starts at a folder boundary (`sac/update.rs` for `core/src/sac/update.rs`), and a folder
/// (`sac/kernels/`) names its `mod.rs`.
fn names(name: &str, file: &str, files: &[String]) -> bool {
    let target = match name.strip_suffix('/') {
        Some(folder) => format!("{folder}/mod.rs"),
        None => name.to_owned(),
    };
    let tail = |f: &str| f == target || f.ends_with(&format!("/{target}"));
    tail(file) && files.iter().filter(|f| tail(f)).count() == 1
}

/// ARCHITECTURE.md's code map names every source file, each unambiguously, so that a file added
/// without its line fails here rather than going unmentioned.
#[test]
fn the_code_map_names_every_source_file() {
    let root = workspace_root();
    let mut files = Vec::new();
    source_files(&root, &root, &mut files);
    files.sort();
    let map = backticked_paths(&read_text(&root.join("ARCHITECTURE.md")));
    let unnamed: Vec<&String> = files.iter().filter(|f| !map.iter().any(|n| names(n, f, &files))).collect();
    assert!(
        unnamed.is_empty(),
        "ARCHITECTURE.md does not name these {} source files (a backticked path, or a tail of it that names only that file):\n{}",
        unnamed.len(),
        unnamed.iter().map(|f| f.as_str()).collect::<Vec<_>>().join("\n")
    );
}

/// Comments speak of the code, never of the tracker: no source file mentions an issue number.
#[test]
fn no_comment_names_an_issue() {
    let root = workspace_root();
    let mut files = Vec::new();
    source_files(&root, &root, &mut files);
    let mut hits = Vec::new();
    for file in &files {
        for (n, line) in read_text(&root.join(file)).lines().enumerate() {
            let lower = line.to_lowercase();
            let mentions = ["issue ", "issue #", "issues "].iter().any(|w| {
                lower.match_indices(w).any(|(i, w)| {
                    lower[i + w.len()..].trim_start_matches('#').starts_with(|c: char| c.is_ascii_digit())
                })
            });
            if mentions {
                hits.push(format!("{file}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(hits.is_empty(), "comments that name an issue number:\n{}", hits.join("\n"));
}

/// Every crate's features as `cargo tree` resolves them for `args`: `name version` to features.
fn resolved_features(args: &[&str]) -> std::collections::BTreeMap<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(workspace_root())
        .args(["tree", "--locked", "--offline", "--prefix", "none", "--format", "{p}|{f}"])
        .args(args)
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "cargo tree {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).expect("cargo tree prints UTF-8");
    text.lines()
        .filter(|l| !l.contains("(/")) // workspace members: their features are ours to choose
        .filter_map(|l| {
            let (package, features) = l.trim_end_matches(" (*)").split_once('|')?;
            Some((package.trim_end_matches(" (proc-macro)").to_string(), features.trim().to_string()))
        })
        .collect()
}

/// `maturin develop` builds the Python extension alone; it reuses the workspace build's
/// dependencies only when each shared dependency resolves to the same features both ways
/// (`python/Cargo.toml` names the crates whose features the rest of the workspace turns on).
#[test]
fn the_python_extension_resolves_its_dependencies_as_the_workspace_build_does() {
    let workspace = resolved_features(&["--workspace"]);
    let python = resolved_features(&["-p", "adversar-python", "--edges", "normal,build"]);
    let differ: Vec<String> = python
        .iter()
        .filter_map(|(package, features)| {
            let all = workspace.get(package)?;
            (all != features).then(|| format!("{package}: workspace [{all}], python alone [{features}]"))
        })
        .collect();
    assert!(
        differ.is_empty(),
        "these dependencies of the Python extension resolve to other features when it is built alone, so \
         `scripts/test-python.sh` would compile them (and everything above them) again; add each with the \
         workspace's features to the unified block of python/Cargo.toml:\n{}",
        differ.join("\n")
    );
}
