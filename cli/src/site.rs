//! `adversar site --out DIR`: the page as a static site that any host serves, under any subpath.
//!
//! The folder holds the page and its modules, every wasm build this machine can make with its JS
//! glue, the two browser libraries the page imports, `maps/` and `pretrained/` with the listings
//! that `adversar serve` generates written out as `index.json`, a `_headers` file with the
//! cross-origin isolation headers for hosts that read one, and `sw.js`, the page's service worker
//! (`web/sw.js` with this site's version and file list filled in). Every URL the page uses is
//! relative, so the folder works wherever it is put.
//!
//! The version is a hash of every file's path and bytes: a changed site has a new `sw.js`, so a
//! visitor's browser installs the new service worker and drops the old site's cache.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use serde::Serialize;

use crate::serve::{self, build};

/// Arguments of `adversar site`.
#[derive(Debug, clap::Args)]
pub struct SiteArgs {
    /// The folder to write; it must be empty, missing, or a site this command wrote before (which
    /// is replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// The checkout holding web/, maps/ and pretrained/ (default as for `adversar serve`).
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// Use the wasm builds in web/ as they are, without rebuilding them when stale.
    #[arg(long)]
    pub no_build: bool,
}

/// The file that marks a folder as a site this command wrote, with the site's version and files.
pub const MARKER: &str = "adversar-site.json";

/// The files of the browser libraries the page imports from `web/node_modules`, with their licences.
const LIBRARIES: [&str; 5] = [
    "node_modules/uplot/dist/uPlot.esm.js",
    "node_modules/uplot/dist/uPlot.min.css",
    "node_modules/uplot/LICENSE",
    "node_modules/gifenc/dist/gifenc.esm.js",
    "node_modules/gifenc/LICENSE.md",
];

/// Cross-origin isolation (the threaded build's shared memory) and the page's content policy, as
/// `adversar serve` sends them, for hosts that read a `_headers` file (Netlify, Cloudflare Pages).
const HEADERS: &str = "/*\n  Cross-Origin-Opener-Policy: same-origin\n  Cross-Origin-Embedder-Policy: require-corp\n  \
     X-Content-Type-Options: nosniff\n  Content-Security-Policy: default-src 'self'; script-src 'self' \
     'wasm-unsafe-eval'; img-src 'self' blob: data:\n";

/// What `sw.js` is told about the site, and what [`MARKER`] records.
#[derive(Debug, Serialize)]
pub struct Manifest {
    /// The hash of every file's path and bytes, as 16 hex digits.
    pub version: String,
    /// Fetched when the service worker installs: the page, its modules, the listings, the maps
    /// and the policies' manifests (everything but wasm builds and weights).
    pub precache: Vec<String>,
    /// Every file with its size in bytes; the wasm builds and the weights are cached once fetched.
    pub files: BTreeMap<String, u64>,
}

/// Writes the site and prints where, what it holds and what it left out.
pub fn run(args: &SiteArgs) -> Result<()> {
    let root = serve::find_root(args.root.clone())?;
    if args.no_build {
        if !build::pkg_dir(&root).join(build::BUNDLE_WASM).is_file() {
            bail!("{} is missing; run without --no-build", build::pkg_dir(&root).display());
        }
    } else {
        build::ensure_bundle(&root)?;
    }
    let files = collect(&root)?;
    prepare_out(&args.out)?;
    let manifest = write(&args.out, &files)?;
    let total: u64 = manifest.files.values().sum();
    println!(
        "site {} written to {}: {} files, {:.1} MB; serve the folder from any static host, under any path",
        manifest.version,
        args.out.display(),
        manifest.files.len(),
        total as f64 / 1e6
    );
    if !files.contains_key(&format!("{}/adversar_wasm_bg.wasm", build::PKG_THREADS)) {
        println!(
            "the threaded build is left out ({}): the site trains on one thread",
            build::nightly_missing(&root).unwrap_or_else(|| "it was not built".into())
        );
    }
    Ok(())
}

/// The site's files, by their path in the site, with their bytes (`sw.js` as `web/` has it, with no
/// manifest yet; the marker and the headers come with [`write`]).
pub fn collect(root: &Path) -> Result<BTreeMap<String, Vec<u8>>> {
    let web = root.join("web");
    let mut files = BTreeMap::new();
    let mut add = |name: String, path: &Path| -> Result<()> {
        files.insert(name, std::fs::read(path).with_context(|| format!("reading {}", path.display()))?);
        Ok(())
    };
    for (name, path) in plain_files(&web, |n| [".html", ".js", ".css", ".svg"].iter().any(|x| n.ends_with(x)))? {
        add(name, &path)?;
    }
    for dir in ["pkg", build::PKG_THREADS] {
        for (name, path) in plain_files(&web.join(dir), |n| n.ends_with(".js") || n.ends_with(".wasm"))? {
            add(format!("{dir}/{name}"), &path)?;
        }
    }
    for lib in LIBRARIES {
        let path = web.join(lib);
        if path.is_file() {
            add(lib.to_owned(), &path)?;
        } else {
            println!("{lib} is missing (npm ci in web/): the site draws plain curves and exports no GIF");
        }
    }
    let maps = serve::map_files(&root.join("maps"));
    for name in &maps {
        add(format!("maps/{name}"), &root.join("maps").join(name))?;
    }
    let maps_index = serde_json::to_vec(&maps)?;
    let policies = serve::policy_folders(&root.join("pretrained"));
    for name in &policies {
        for file in ["manifest.json", "policy.safetensors"] {
            add(format!("pretrained/{name}/{file}"), &root.join("pretrained").join(name).join(file))?;
        }
    }
    files.insert("maps/index.json".into(), maps_index);
    files.insert("pretrained/index.json".into(), serde_json::to_vec(&policies)?);
    Ok(files)
}

/// The files directly in `dir` whose names `keep` takes, sorted; none when `dir` is missing.
fn plain_files(dir: &Path, keep: impl Fn(&str) -> bool) -> Result<Vec<(String, PathBuf)>> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for entry in entries {
        let entry = entry?;
        let Ok(name) = entry.file_name().into_string() else { continue };
        if entry.path().is_file() && keep(&name) {
            out.push((name, entry.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// Whether `name` is fetched when the service worker installs (see [`Manifest::precache`]).
fn precached(name: &str) -> bool {
    name != "sw.js" && !name.ends_with(".wasm") && !name.ends_with(".safetensors")
}

/// The files a first visit fetches at most: what the service worker installs, the larger of the
/// two single-threaded wasm builds (a browser runs one), the threaded build (its worker's, once the
/// page is isolated) and the largest policy's weights (a policy's weights come only when it plays,
/// and the page plays one at first).
pub fn first_visit(files: &BTreeMap<String, Vec<u8>>) -> Vec<&str> {
    let mut out: Vec<&str> = files.keys().map(String::as_str).filter(|n| precached(n)).collect();
    let largest = |keep: &dyn Fn(&str) -> bool| {
        files.iter().filter(|(n, _)| keep(n)).max_by_key(|(_, b)| b.len()).map(|(n, _)| n.as_str())
    };
    out.extend(largest(&|n| n.starts_with("pkg/") && n.ends_with(".wasm")));
    out.extend(largest(&|n| n.starts_with(build::PKG_THREADS) && n.ends_with(".wasm")));
    out.extend(largest(&|n| n.ends_with(".safetensors")));
    out
}

/// FNV-1a over every path and its bytes: a version that changes with any file of the site.
fn version(files: &BTreeMap<String, Vec<u8>>) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (name, bytes) in files {
        for &b in name.as_bytes().iter().chain([0u8].iter()).chain(bytes).chain([0u8].iter()) {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{hash:016x}")
}

/// The manifest of `files`, and the page and service worker with this site's version in them.
pub fn manifest(files: &BTreeMap<String, Vec<u8>>) -> Manifest {
    let version = version(files);
    let precache = files.keys().filter(|n| precached(n)).cloned().collect();
    let sizes = files.iter().map(|(n, b)| (n.clone(), b.len() as u64)).collect();
    Manifest { version, precache, files: sizes }
}

/// `index.html` with the site's version in a `<meta name="adversar-site">`, which tells the page
/// to register its service worker (a page that `adversar serve` sends has none).
fn stamped_page(page: &[u8], version: &str) -> Result<Vec<u8>> {
    let page = std::str::from_utf8(page).context("web/index.html is not UTF-8")?;
    let meta = format!("<meta name=\"adversar-site\" content=\"{version}\">\n  ");
    let at = page.find("<meta name=\"viewport\"").context("web/index.html has no viewport meta to stamp beside")?;
    Ok(format!("{}{meta}{}", &page[..at], &page[at..]).into_bytes())
}

/// `web/sw.js` with the manifest in place of its `const SITE = null;` line.
fn service_worker(template: &str, manifest: &Manifest) -> Result<Vec<u8>> {
    let line = "const SITE = null;";
    if !template.contains(line) {
        bail!("web/sw.js has no `{line}` line to fill in");
    }
    let lazy: Vec<&String> = manifest.files.keys().filter(|n| !precached(n)).collect();
    let site = serde_json::json!({ "version": manifest.version, "precache": manifest.precache, "lazy": lazy });
    Ok(template.replacen(line, &format!("const SITE = {site};"), 1).into_bytes())
}

/// Refuses an `out` that holds anything but an earlier site, and empties an earlier site.
fn prepare_out(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        bail!("{} is a file, not a folder: give --out a folder to write the site into", out.display());
    }
    match std::fs::read_dir(out).map(|mut entries| entries.next().is_none()) {
        Err(_) | Ok(true) => Ok(()),
        Ok(_) if out.join(MARKER).is_file() => {
            std::fs::remove_dir_all(out).with_context(|| format!("removing the earlier site in {}", out.display()))
        }
        Ok(_) => bail!(
            "{} is not empty and holds no {MARKER}, so it is not a site adversar wrote; choose a new folder or empty it",
            out.display()
        ),
    }
}

/// Writes `files`, the stamped page, `sw.js`, `_headers` and the marker under `out`.
fn write(out: &Path, files: &BTreeMap<String, Vec<u8>>) -> Result<Manifest> {
    let page = files.get("index.html").context("web/ has no index.html")?;
    let sw = files.get("sw.js").context("web/ has no sw.js")?;
    let sw = std::str::from_utf8(sw).context("web/sw.js is not UTF-8")?;
    // The hash covers the page and the worker as `web/` has them, so it changes with either.
    let manifest = manifest(files);
    let mut all = files.clone();
    all.insert("index.html".into(), stamped_page(page, &manifest.version)?);
    all.insert("sw.js".into(), service_worker(sw, &manifest)?);
    all.insert("_headers".into(), HEADERS.as_bytes().to_vec());
    for (name, bytes) in &all {
        let path = out.join(name);
        std::fs::create_dir_all(path.parent().unwrap_or(out))?;
        std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
    }
    let manifest = Manifest { files: all.iter().map(|(n, b)| (n.clone(), b.len() as u64)).collect(), ..manifest };
    std::fs::write(out.join(MARKER), serde_json::to_vec_pretty(&manifest)?)?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(pairs: &[(&str, &str)]) -> BTreeMap<String, Vec<u8>> {
        pairs.iter().map(|(n, b)| ((*n).to_owned(), b.as_bytes().to_vec())).collect()
    }

    #[test]
    fn the_version_changes_with_any_file_and_only_then() {
        let a = files(&[("index.html", "<p>"), ("pkg/x.wasm", "\0asm")]);
        let b = files(&[("index.html", "<p>"), ("pkg/x.wasm", "\0asn")]);
        let c = files(&[("index.htm", "l<p>"), ("pkg/x.wasm", "\0asm")]);
        assert_eq!(version(&a), version(&a.clone()));
        assert_ne!(version(&a), version(&b));
        assert_ne!(version(&a), version(&c), "a byte moved from a name into its file is another site");
    }

    #[test]
    fn wasm_and_weights_are_cached_when_fetched_the_rest_when_installed() {
        let m = manifest(&files(&[
            ("index.html", ""),
            ("main.js", ""),
            ("sw.js", ""),
            ("pkg/adversar_wasm_bg.wasm", ""),
            ("pretrained/a/manifest.json", ""),
            ("pretrained/a/policy.safetensors", ""),
        ]));
        assert_eq!(m.precache, ["index.html", "main.js", "pretrained/a/manifest.json"]);
    }

    #[test]
    fn a_first_visit_fetches_one_build_of_each_kind_and_one_policy() {
        let f = files(&[
            ("index.html", ""),
            ("pkg/adversar_wasm_bg.wasm", "ab"),
            ("pkg/adversar_wasm_relaxed_bg.wasm", "abc"),
            ("pkg-threads/adversar_wasm_bg.wasm", "a"),
            ("pretrained/a/policy.safetensors", "abcd"),
            ("pretrained/b/policy.safetensors", "abcdef"),
        ]);
        assert_eq!(
            first_visit(&f),
            [
                "index.html",
                "pkg/adversar_wasm_relaxed_bg.wasm",
                "pkg-threads/adversar_wasm_bg.wasm",
                "pretrained/b/policy.safetensors"
            ]
        );
    }

    #[test]
    fn the_page_is_stamped_and_the_worker_filled_in() {
        let page = stamped_page(b"<head>\n  <meta name=\"viewport\" content=\"x\">", "00ff").unwrap();
        assert!(String::from_utf8(page).unwrap().contains("<meta name=\"adversar-site\" content=\"00ff\">"));
        let m = manifest(&files(&[("index.html", "")]));
        let sw = String::from_utf8(service_worker("const SITE = null;\nrest", &m).unwrap()).unwrap();
        assert!(sw.starts_with(&format!(
            "const SITE = {{\"lazy\":[],\"precache\":[\"index.html\"],\"version\":\"{}\"}};",
            m.version
        )));
        assert!(service_worker("no line", &m).is_err());
    }

    #[test]
    fn a_folder_that_is_not_a_site_is_left_alone() {
        let dir = std::env::temp_dir().join(format!("adversar-site-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("thesis.tex"), "mine").unwrap();
        let e = prepare_out(&dir).unwrap_err().to_string();
        assert!(e.contains("not a site adversar wrote"), "{e}");
        assert!(dir.join("thesis.tex").is_file());
        std::fs::write(dir.join(MARKER), "{}").unwrap();
        prepare_out(&dir).unwrap();
        assert!(!dir.exists(), "an earlier site is replaced");
        std::fs::write(&dir, "a file").unwrap();
        assert!(prepare_out(&dir).unwrap_err().to_string().contains("is a file, not a folder"));
        std::fs::remove_file(&dir).unwrap();
    }
}
