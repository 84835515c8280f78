//! The layers ARCHITECTURE.md states, kept: no import cycle between the modules of a crate, and no
//! top-level module that imports one stated above it.
//!
//! A module's imports are the `crate::`, `super::` and `self::` paths in its file (in `use` trees and
//! inline), each resolved to the deepest module it names. An import between a module and one of its
//! ancestors is the ordinary shape of a Rust module (a parent re-exports its children, a child uses
//! its parent's types) and is left out; any other import is lifted to the two sibling modules under
//! the pair's nearest common ancestor, and the siblings of each parent must form no cycle. Test
//! modules (`tests`, `*_tests`, and any `#[cfg(test)]` item) are left out: what a test reaches for
//! is not a layer's dependency.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use adversar_tests::{CRATES, ModulePath, modules, read_text, workspace_root};

/// `text` with its comments, string literals and character literals blanked out, lines kept.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied().unwrap_or('\0');
        if c == '/' && next == '/' {
            while i < chars.len() && chars[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == '*' {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
        } else if c == 'r'
            && (next == '"' || next == '#')
            && !chars.get(i.wrapping_sub(1)).is_some_and(|p| p.is_alphanumeric() || *p == '_')
        {
            let mut hashes = 0;
            let mut j = i + 1;
            while chars.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if chars.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            let close: String = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
            let rest: String = chars[j + 1..].iter().collect();
            let len = rest.find(&close).map_or(rest.chars().count(), |at| rest[..at].chars().count() + close.len());
            out.extend(chars[i..(j + 1 + len).min(chars.len())].iter().map(|&c| blank(c)));
            i = j + 1 + len;
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < chars.len() {
                    out.push(blank(chars[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' && (chars.get(i + 2) == Some(&'\'') || next == '\\') {
            // A character literal ('a', '\n', '\u{..}'); a lifetime ('a) has no closing quote.
            out.push(' ');
            i += 1;
            while i < chars.len() && chars[i] != '\'' {
                if chars[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                out.push(' ');
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// `code` (already [`code_only`]) with every `#[cfg(test)]` item blanked out: an inline test
/// module's imports are the test's.
fn without_tests(code: &str) -> String {
    let mut out = code.to_owned();
    let mut from = 0;
    while let Some(found) = out[from..].find("#[cfg(test)]") {
        let at = from + found;
        // The item runs to the end of its first brace block, or to a `;` before any brace.
        let rest = &out[at..];
        let end = match (rest.find('{'), rest.find(';')) {
            (Some(open), semi) if semi.is_none_or(|s| s > open) => {
                let mut depth = 0;
                let mut end = rest.len();
                for (k, ch) in rest[open..].char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = open + k + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                end
            }
            (_, Some(semi)) => semi + 1,
            _ => rest.len(),
        };
        let blanked: String = out[at..at + end].chars().map(|c| if c == '\n' { '\n' } else { ' ' }).collect();
        out.replace_range(at..at + end, &blanked);
        from = at + end;
    }
    out
}

/// The paths a `use` tree names, expanded (`a::{b, c::d}` gives `a::b` and `a::c::d`).
fn expand_use_tree(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap_or("").trim().trim_end_matches("::*");
        return if path.is_empty() { Vec::new() } else { vec![path.replace(' ', "")] };
    };
    let prefix = tree[..open].trim().trim_end_matches("::").replace(' ', "");
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    items.push(&inner[start..]);
    let mut out = Vec::new();
    for item in items {
        for tail in expand_use_tree(item) {
            out.push(if tail == "self" || prefix.is_empty() {
                if tail == "self" { prefix.clone() } else { tail }
            } else {
                format!("{prefix}::{tail}")
            });
        }
    }
    out
}

/// Every path the file names that starts at `crate`, `super` or `self`, with its line.
fn paths_in(code: &str) -> Vec<(usize, String)> {
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    let mut out = Vec::new();
    let ident_end = |s: &str| s.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(s.len());
    // `use` trees, which may hold groups.
    let mut search = 0;
    while let Some(found) = code[search..].find("use ") {
        let at = search + found;
        search = at + 4;
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let Some(end) = code[at..].find(';') else { break };
        for path in expand_use_tree(&code[at + 4..at + end]) {
            out.push((line_of(at), path));
        }
    }
    // Inline paths (`crate::env::Env::new`), also those inside `use` trees without groups.
    for start in ["crate::", "super::", "self::"] {
        for (at, _) in code.match_indices(start) {
            if code[..at].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let mut end = at;
            loop {
                let seg = ident_end(&code[end..]);
                if seg == 0 {
                    break;
                }
                end += seg;
                if code[end..].starts_with("::") && ident_end(&code[end + 2..]) > 0 {
                    end += 2;
                } else {
                    break;
                }
            }
            out.push((line_of(at), code[at..end].to_owned()));
        }
    }
    out
}

/// The modules of a crate and the names each re-exports (`pub use env::Env` in the root makes
/// `crate::Env` name `env`).
struct Crate {
    modules: BTreeMap<ModulePath, PathBuf>,
    reexports: BTreeMap<(ModulePath, String), ModulePath>,
}

impl Crate {
    fn read(root: &Path) -> Self {
        let modules = modules(root);
        let mut krate = Crate { modules, reexports: BTreeMap::new() };
        let mut found = Vec::new();
        for (module, file) in &krate.modules {
            let code = code_only(&read_text(file));
            for (at, _) in code.match_indices("use ") {
                let head = code[..at].trim_end();
                if !(head.ends_with("pub") || head.ends_with("pub(crate)") || head.ends_with("pub(super)")) {
                    continue;
                }
                let Some(end) = code[at..].find(';') else { continue };
                for path in expand_use_tree(&code[at + 4..at + end]) {
                    let rooted =
                        if path.starts_with("crate::") || path.starts_with("super::") || path.starts_with("self::") {
                            path.clone()
                        } else {
                            format!("self::{path}")
                        };
                    let name = path.rsplit("::").next().unwrap_or("").to_owned();
                    if let Some(target) = krate.resolve(&rooted, module) {
                        found.push(((module.clone(), name), target));
                    }
                }
            }
        }
        krate.reexports.extend(found);
        krate
    }

    /// The deepest module that `path`, seen from module `from`, names (through the names a module
    /// re-exports); `None` for a path that leaves the crate.
    fn resolve(&self, path: &str, from: &ModulePath) -> Option<ModulePath> {
        let mut segments = path.split("::");
        let mut module = match segments.next()? {
            "crate" => Vec::new(),
            "self" => from.clone(),
            "super" => from[..from.len().checked_sub(1)?].to_vec(),
            _ => return None,
        };
        for segment in segments {
            if segment == "super" {
                module.pop()?;
                continue;
            }
            let mut deeper = module.clone();
            deeper.push(segment.to_owned());
            if self.modules.contains_key(&deeper) {
                module = deeper;
            } else if let Some(target) = self.reexports.get(&(module.clone(), segment.to_owned())) {
                return Some(target.clone());
            } else {
                break;
            }
        }
        Some(module)
    }
}

/// For each parent module, its children's imports of each other: `(from, to)` to the places seen.
type SiblingEdges = BTreeMap<ModulePath, BTreeMap<(String, String), Vec<String>>>;

fn sibling_edges(krate_root: &str) -> SiblingEdges {
    let root = workspace_root();
    let krate = Crate::read(&root.join(krate_root));
    let mut edges = SiblingEdges::new();
    for (module, file) in &krate.modules {
        if module.last().is_some_and(|m| m == "tests" || m.ends_with("_tests")) {
            continue; // a test module's imports are the test's, not the layer's
        }
        let code = without_tests(&code_only(&read_text(file)));
        for (line, path) in paths_in(&code) {
            let Some(target) = krate.resolve(&path, module) else { continue };
            let common = module.iter().zip(&target).take_while(|(a, b)| a == b).count();
            if common == module.len() || common == target.len() {
                continue; // a module and its ancestor
            }
            let place = format!("{}:{line} `{path}`", file.strip_prefix(&root).unwrap_or(file).display());
            edges
                .entry(module[..common].to_vec())
                .or_default()
                .entry((module[common].clone(), target[common].clone()))
                .or_default()
                .push(place);
        }
    }
    edges
}

/// The strongly connected components of more than one node of the graph `edges`.
fn cycles(edges: &BTreeMap<(String, String), Vec<String>>) -> Vec<BTreeSet<String>> {
    let nodes: BTreeSet<&String> = edges.keys().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &String| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(node) = stack.pop() {
            for (a, b) in edges.keys() {
                if *a == node && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<&String, BTreeSet<String>> = nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut out: Vec<BTreeSet<String>> = Vec::new();
    for node in &nodes {
        let component: BTreeSet<String> = nodes
            .iter()
            .filter(|m| reachable[*node].contains(**m) && reachable[**m].contains(*node))
            .map(|m| (*m).clone())
            .collect();
        if component.len() > 1 && !out.contains(&component) {
            out.push(component);
        }
    }
    out
}

/// Architecture Invariant: the modules of a crate import each other without a cycle.
#[test]
fn no_module_imports_form_a_cycle() {
    let mut report = Vec::new();
    for (krate, root) in CRATES {
        for (parent, edges) in sibling_edges(root) {
            for component in cycles(&edges) {
                let scope =
                    if parent.is_empty() { krate.to_owned() } else { format!("{krate}::{}", parent.join("::")) };
                report.push(format!("in {scope}: {}", component.iter().cloned().collect::<Vec<_>>().join(", ")));
                for ((a, b), places) in &edges {
                    if component.contains(a) && component.contains(b) {
                        report.push(format!("    {a} -> {b}: {}", places[0]));
                    }
                }
            }
        }
    }
    assert!(
        report.is_empty(),
        "import cycles between modules (each with one place per import):\n{}",
        report.join("\n")
    );
}

/// The layers ARCHITECTURE.md states in its ```` ```layers ```` block: for each crate, its top-level
/// modules from the lowest layer up, layers separated by `<` and modules of one layer by `,`.
fn stated_layers() -> BTreeMap<String, Vec<BTreeSet<String>>> {
    let text = read_text(&workspace_root().join("ARCHITECTURE.md"));
    let block =
        text.split("```layers").nth(1).expect("ARCHITECTURE.md has a ```layers block").split("```").next().unwrap();
    let mut out = BTreeMap::new();
    for line in block.lines().filter(|l| !l.trim().is_empty()) {
        let (krate, layers) =
            line.split_once(':').unwrap_or_else(|| panic!("a layers line is `crate: a, b < c`: {line}"));
        let layers = layers
            .split('<')
            .map(|layer| layer.split(',').map(|m| m.trim().to_owned()).filter(|m| !m.is_empty()).collect())
            .collect();
        out.insert(krate.trim().to_owned(), layers);
    }
    out
}

/// Architecture Invariant: a top-level module imports only modules of its own layer or below, and
/// ARCHITECTURE.md places every top-level module of every crate in exactly one layer.
#[test]
fn imports_follow_the_stated_layers() {
    let stated = stated_layers();
    let mut report = Vec::new();
    for (krate, root) in CRATES {
        let layers = stated.get(krate).unwrap_or_else(|| panic!("ARCHITECTURE.md states no layers for {krate}"));
        let top: BTreeSet<String> =
            modules(&workspace_root().join(root)).into_keys().filter(|m| m.len() == 1).map(|m| m[0].clone()).collect();
        let named: Vec<&String> = layers.iter().flatten().collect();
        let level = |m: &str| layers.iter().position(|layer| layer.contains(m));
        for module in &top {
            if named.iter().filter(|n| **n == module).count() != 1 {
                report.push(format!("{krate}: top-level module `{module}` is not named exactly once in the layers"));
            }
        }
        for module in named.iter().filter(|m| !top.contains(**m)) {
            report.push(format!("{krate}: the layers name `{module}`, which is not a top-level module"));
        }
        let edges = sibling_edges(root).remove(&Vec::new()).unwrap_or_default();
        for ((a, b), places) in &edges {
            if let (Some(from), Some(to)) = (level(a), level(b))
                && to > from
            {
                report.push(format!("{krate}: `{a}` imports `{b}`, a layer above it: {}", places[0]));
            }
        }
    }
    assert!(report.is_empty(), "imports against ARCHITECTURE.md's layers:\n{}", report.join("\n"));
}

/// The analysis itself, on hand-written text: groups, `self`, `super` and comments.
#[test]
fn the_import_reader_expands_groups_and_skips_comments_and_strings() {
    assert_eq!(
        expand_use_tree("crate::{env::{Env, self}, map::Map as M}"),
        ["crate::env::Env", "crate::env", "crate::map::Map"]
    );
    let code = code_only(
        "// use crate::a;\nlet s = \"crate::b\"; use super::c::D;\nx = crate::e::f(); /* crate::g */ let c = '\"';",
    );
    let paths: Vec<String> = paths_in(&code).into_iter().map(|(_, p)| p).collect();
    assert!(paths.contains(&"super::c::D".to_owned()) && paths.contains(&"crate::e::f".to_owned()), "{paths:?}");
    assert!(!paths.iter().any(|p| p.contains("::a") || p.contains("::b") || p.contains("::g")), "{paths:?}");
    let mut edges = BTreeMap::new();
    edges.insert(("a".to_owned(), "b".to_owned()), vec![String::new()]);
    assert!(cycles(&edges).is_empty());
    edges.insert(("b".to_owned(), "a".to_owned()), vec![String::new()]);
    assert_eq!(cycles(&edges), [BTreeSet::from(["a".to_owned(), "b".to_owned()])]);
}
