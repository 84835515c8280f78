//! Tidy checks that keep the architecture invariants of ARCHITECTURE.md true.

use std::path::{Path, PathBuf};

use adversar_tests::{CRATES, ModulePath, modules, read_text, workspace_root};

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

/// The backticked words of `text` (inline code spans, fenced blocks left out).
fn backticked(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, block) in text.split("```").enumerate() {
        if i % 2 == 1 {
            continue;
        }
        for (j, piece) in block.split('`').enumerate() {
            if j % 2 == 1 && !piece.contains(' ') {
                out.push(piece.to_owned());
            }
        }
    }
    out
}

/// Whether `word` occurs in `text` as a whole identifier.
fn has_word(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(at, _)| {
        let ident = |c: char| c.is_alphanumeric() || c == '_';
        !text[..at].chars().next_back().is_some_and(ident) && !text[at + word.len()..].chars().next().is_some_and(ident)
    })
}

/// ARCHITECTURE.md's code map is by crate and module: every module path it names exists (written
/// `core::env::comms`, every segment a module, or `env::comms` and `baseline::by_name` inside some
/// crate, the last segment a module or an item its file names), every repository path it names
/// (from the root: a folder ending in `/`, or a file with an extension) exists, and it names every
/// top-level module of every crate as `crate::module`.
#[test]
fn the_code_map_names_modules_that_exist_and_every_top_level_module() {
    let root = workspace_root();
    let text = read_text(&root.join("ARCHITECTURE.md"));
    let words = backticked(&text);
    let crates: Vec<(&str, std::collections::BTreeMap<ModulePath, PathBuf>)> =
        CRATES.iter().map(|(name, file)| (*name, modules(&root.join(file)))).collect();
    let mut wrong = Vec::new();
    for word in &words {
        let word = word.trim_end_matches("()");
        let segments: Vec<&str> = word.split("::").collect();
        let snake =
            |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if segments.len() < 2
            || !segments.iter().all(|s| snake(s) || s.chars().all(|c| c.is_ascii_uppercase() || c == '_'))
        {
            let file_like = word.ends_with('/') || word.rsplit('/').next().is_some_and(|last| last.contains('.'));
            if word.contains('/')
                && file_like
                && !word.starts_with("../")
                && !word.starts_with("//")
                && !word.contains('*')
            {
                let path = word.trim_end_matches('/');
                if !root.join(path).exists() {
                    wrong.push(format!("`{word}`: no such path in the repository"));
                }
            }
            continue;
        }
        let module = |s: &[&str]| s.iter().map(|x| (*x).to_owned()).collect::<ModulePath>();
        if let Some((_, tree)) = crates.iter().find(|(name, _)| *name == segments[0]) {
            if !tree.contains_key(&module(&segments[1..])) {
                wrong.push(format!("`{word}`: {} has no such module", segments[0]));
            }
            continue;
        }
        // Inside some crate: a module path anywhere below a crate root, or a module and an item.
        let is_module = |path: &[&str]| {
            crates.iter().any(|(_, tree)| {
                tree.keys().any(|m| m.len() >= path.len() && m[m.len() - path.len()..] == module(path))
            })
        };
        let item_of = |path: &[&str], item: &str| {
            crates.iter().any(|(_, tree)| {
                tree.iter().any(|(m, file)| {
                    m.len() >= path.len()
                        && m[m.len() - path.len()..] == module(path)
                        && has_word(&read_text(file), item)
                })
            })
        };
        let (last, head) = segments.split_last().unwrap();
        let known_first = crates.iter().any(|(_, tree)| tree.keys().any(|m| m.contains(&segments[0].to_owned())));
        if known_first && !is_module(&segments) && !item_of(head, last) {
            wrong.push(format!("`{word}`: no module, nor a module and an item its file names"));
        }
    }
    for (name, tree) in &crates {
        for top in tree.keys().filter(|m| m.len() == 1) {
            let named = format!("{name}::{}", top[0]);
            if !words.contains(&named) {
                wrong.push(format!("`{named}` is a top-level module the code map does not name"));
            }
        }
    }
    assert!(wrong.is_empty(), "ARCHITECTURE.md's code map is not true:\n{}", wrong.join("\n"));
}

/// The front door stays a front door: README.md in at most 150 lines, ARCHITECTURE.md in at most
/// 3,500 words, no line of either over 500 characters, and neither dated nor pinned to a commit
/// (figures and their history live in `docs/` and RESULTS.md).
#[test]
fn readme_and_architecture_stay_short_and_undated() {
    let root = workspace_root();
    let readme = read_text(&root.join("README.md"));
    let architecture = read_text(&root.join("ARCHITECTURE.md"));
    let mut wrong = Vec::new();
    let lines = readme.lines().count();
    if lines > 150 {
        wrong.push(format!("README.md has {lines} lines (at most 150)"));
    }
    let words = architecture.split_whitespace().count();
    if words > 3_500 {
        wrong.push(format!("ARCHITECTURE.md has {words} words (at most 3,500)"));
    }
    for (name, text) in [("README.md", &readme), ("ARCHITECTURE.md", &architecture)] {
        for (n, line) in text.lines().enumerate() {
            let chars = line.chars().count();
            if chars > 500 {
                wrong.push(format!("{name}:{}: {chars} characters (at most 500)", n + 1));
            }
            let bytes = line.as_bytes();
            let dated = (0..bytes.len().saturating_sub(9)).any(|i| {
                let d = |k: usize| bytes[i + k].is_ascii_digit();
                bytes[i] == b'2'
                    && d(1)
                    && d(2)
                    && d(3)
                    && bytes[i + 4] == b'-'
                    && d(5)
                    && d(6)
                    && bytes[i + 7] == b'-'
                    && d(8)
                    && d(9)
            });
            let hashed = line.split(|c: char| !c.is_ascii_alphanumeric()).any(|w| {
                (7..=40).contains(&w.len())
                    && w.chars().all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
                    && w.chars().any(|c| c.is_ascii_digit())
                    && w.chars().any(|c| c.is_ascii_lowercase())
            });
            if dated {
                wrong.push(format!("{name}:{}: a date", n + 1));
            }
            if hashed {
                wrong.push(format!("{name}:{}: what looks like a commit hash", n + 1));
            }
        }
    }
    assert!(wrong.is_empty(), "the front door:\n{}", wrong.join("\n"));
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

/// The dependencies that `args` resolve to other features than the workspace build's (every target
/// of every member, as `./test.sh` builds), one line each.
fn resolved_apart(args: &[&str]) -> Vec<String> {
    let workspace = resolved_features(&["--workspace"]);
    resolved_features(args)
        .iter()
        .filter_map(|(package, features)| {
            let all = workspace.get(package)?;
            (all != features).then(|| format!("{package}: workspace [{all}], alone [{features}]"))
        })
        .collect()
}

/// `maturin develop` builds the Python extension alone; it reuses the workspace build's
/// dependencies only when each shared dependency resolves to the same features both ways
/// (`python/Cargo.toml` names the crates whose features the rest of the workspace turns on).
#[test]
fn the_python_extension_resolves_its_dependencies_as_the_workspace_build_does() {
    let differ = resolved_apart(&["-p", "adversar-python", "--edges", "normal,build"]);
    assert!(
        differ.is_empty(),
        "these dependencies of the Python extension resolve to other features when it is built alone, so \
         `scripts/test-python.sh` would compile them (and everything above them) again; add each with the \
         workspace's features to the unified block of python/Cargo.toml:\n{}",
        differ.join("\n")
    );
}

/// `./run.sh` builds the CLI and the wasm facade (natively) alone, with the lint wrapper `./test.sh`
/// sets; it reuses the test build, and the test build reuses it, only when every shared dependency
/// resolves to the same features both ways (`cli/Cargo.toml` names the crates whose features the
/// rest of the workspace turns on).
#[test]
fn the_page_build_resolves_its_dependencies_as_the_test_build_does() {
    let differ = resolved_apart(&["-p", "adversar-cli", "-p", "adversar-wasm", "--edges", "normal,build"]);
    assert!(
        differ.is_empty(),
        "these dependencies resolve to other features in `./run.sh`'s build than in `./test.sh`'s, so each \
         command would compile them (and everything above them) again after the other; add each with the \
         workspace's features to the unified block of cli/Cargo.toml:\n{}",
        differ.join("\n")
    );
    let run = read_text(&workspace_root().join("run.sh"));
    assert!(
        run.contains("cargo build --locked -p adversar-cli -p adversar-wasm"),
        "run.sh no longer builds the packages this test resolves"
    );
    assert!(run.contains("RUSTC_WORKSPACE_WRAPPER"), "run.sh builds without test.sh's lint wrapper");
}
