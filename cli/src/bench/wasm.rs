//! `adversar bench wasm`: the environment and one SAC update (quick and reference batch sizes) in
//! wasm under Node against native in the same run, printed as ratios, plus the page bundle's size.
//!
//! Both sides run the same code, `adversar::workload`: natively in a child process at one thread
//! (wasm has one), in wasm through the facade's exports, timed by `wasm.cjs` in Node. The facade
//! is built for wasm32 and given Node glue in `out/bench-wasm/`; the page bundle is `web/pkg/`,
//! built as `adversar serve` builds it. The time from page open to the first frame is measured in
//! the browser tests (`scripts/test-browser.sh` prints it), which own a browser.
//!
//! The bundle's size is given twice: the bytes on disk, and the bytes a visitor downloads, each
//! file's reply from `adversar serve`'s own code to a browser that accepts gzip. The 5 MB target
//! is checked against the download, since a page's budget is what it costs to fetch.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use adversar::sac::SacConfig;
use adversar::workload::{self, UpdateWorkload};
use anyhow::{Context, bail};
use clap::Args;
use serde::{Deserialize, Serialize};

use crate::serve::Site;
use crate::serve::build::{self, Build, Glue};

const CHILD_ENV: &str = "ADVERSAR_BENCH_WASM_CHILD";
const WARMUP: usize = 3;
/// Timed runs of the environment and the matmul, median reported (`wasm.cjs` uses the same).
const RUNS: usize = 5;
/// Products per matmul run (`wasm.cjs` uses the same).
const MATMUL_REPS: u32 = 100;
/// The page's targets: wasm at least half as fast as native, a download of at most 5 MB.
const TARGET_RATIO: f64 = 0.5;
const TARGET_BUNDLE_BYTES: u64 = 5_000_000;
/// A first visit to the static site fetches at most this, gzip-encoded.
const TARGET_FIRST_VISIT_BYTES: u64 = 3_000_000;
/// The page's training at least this fast against native's.
const TARGET_TRAINING_RATIO: f64 = 0.6;

/// Options of `bench wasm`.
#[derive(Debug, Args)]
pub struct WasmArgs {
    /// A map with 3 start digits (2 cooperative + 1 adversary).
    #[arg(long, default_value = "maps/map_a.txt")]
    map: PathBuf,
    /// Environment steps per measurement.
    #[arg(long, default_value_t = 500_000)]
    steps: u32,
    /// Updates per measurement (the median is reported).
    #[arg(long, default_value_t = 15)]
    reps: usize,
    /// Environment steps of the page's training preset per measurement (the quick preset on
    /// `--map`, as "Train here" runs it).
    #[arg(long, default_value_t = 3_000)]
    train_steps: u32,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// One platform's figures.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Figures {
    env_steps_per_s: f64,
    /// One critic net's `[1024, 128] @ [128, 128]` product.
    critic_matmul_ms: f64,
    quick_update_ms: f64,
    reference_update_ms: f64,
    /// The page's training preset ([`workload::page_training`]), environment steps per second.
    training_steps_per_s: f64,
}

// The clock rule in clippy.toml is for the core; front ends own time.
#[allow(clippy::disallowed_methods)]
fn native(map: &adversar::Map, args: &WasmArgs) -> anyhow::Result<Figures> {
    let (steps, reps) = (args.steps, args.reps.max(1));
    let env_ms = median_ms(|| workload::env_steps(map, steps).map(|_| ()))?;
    let critic_matmul_ms = median_ms(|| workload::critic_matmul(MATMUL_REPS).map(|_| ()))? / f64::from(MATMUL_REPS);
    let update_ms = |cfg: SacConfig| -> anyhow::Result<f64> {
        let mut w = UpdateWorkload::new(&cfg, 0)?;
        for _ in 0..WARMUP {
            w.update()?;
        }
        let mut ms = Vec::with_capacity(reps);
        for _ in 0..reps {
            let t = Instant::now();
            w.update()?;
            ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        ms.sort_by(f64::total_cmp);
        Ok(ms[reps / 2])
    };
    Ok(Figures {
        env_steps_per_s: f64::from(steps) / (env_ms / 1e3),
        critic_matmul_ms,
        quick_update_ms: update_ms(SacConfig::quick())?,
        reference_update_ms: update_ms(SacConfig::paper())?,
        training_steps_per_s: training_rate(map, args.train_steps)?,
    })
}

/// The page's training preset on `map` for `steps` steps, in steps/s on this process's threads:
/// one untimed short run, then one timed, as `wasm.cjs` and `browser.mjs` do.
#[allow(clippy::disallowed_methods)]
fn training_rate(map: &adversar::Map, steps: u32) -> anyhow::Result<f64> {
    workload::page_training(map, u64::from(steps.min(1000)), 0)?;
    let t = Instant::now();
    let taken = workload::page_training(map, u64::from(steps), 0)?;
    Ok(taken as f64 / t.elapsed().as_secs_f64())
}

/// The median of [`RUNS`] timed calls of `f`, in ms, after one untimed call.
#[allow(clippy::disallowed_methods)]
fn median_ms(mut f: impl FnMut() -> adversar::Result<()>) -> anyhow::Result<f64> {
    f()?;
    let mut ms = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        let t = Instant::now();
        std::hint::black_box(f()?);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    Ok(ms[RUNS / 2])
}

/// The folder name of a build's files under `out/bench-wasm`.
fn build_name(build: Build) -> &'static str {
    match build {
        Build::Base => "simd128",
        Build::Relaxed => "relaxed",
        Build::Threads => "threads",
    }
}

/// Builds the facade with `simd`, gives it Node glue and runs `wasm.cjs` on it; also writes its
/// web glue's wasm as `out/bench-wasm/web/<build>.wasm` for [`in_chromium`].
fn in_node(root: &Path, args: &WasmArgs, simd: Build) -> anyhow::Result<Figures> {
    let wasm = build::cargo_build_wasm(root, simd)?;
    let out_dir = root.join("out").join("bench-wasm");
    let web = out_dir.join("web");
    build::bindgen(&wasm, &web, Glue::Web)?;
    std::fs::rename(web.join(build::BUNDLE_WASM), web.join(format!("{}.wasm", build_name(simd))))?;
    let dir = out_dir.join(build_name(simd));
    std::fs::create_dir_all(&dir)?;
    build::bindgen(&wasm, &dir, Glue::Node)?;
    let script = out_dir.join("bench.cjs");
    std::fs::write(&script, include_str!("wasm.cjs"))?;
    let out = Command::new("node")
        .arg(&script)
        .arg(&dir)
        .arg(&args.map)
        .arg(args.steps.to_string())
        .arg(args.reps.to_string())
        .arg(args.train_steps.to_string())
        .output()
        .context("running node (install Node.js)")?;
    if !out.status.success() {
        bail!("node failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    super::last_json(&String::from_utf8_lossy(&out.stdout))
}

/// What headless Chromium measured: its version and each build's training rate.
#[derive(Debug, Serialize, Deserialize)]
struct Chromium {
    browser: String,
    builds: std::collections::BTreeMap<String, BrowserFigures>,
}

/// One build's figure in Chromium, or why there is none.
#[derive(Debug, Serialize, Deserialize)]
struct BrowserFigures {
    training_steps_per_s: Option<f64>,
    /// Threads it trained on.
    threads: Option<u32>,
    error: Option<String>,
}

/// Runs `browser.mjs`: the page's training preset in headless Chromium for both single-threaded
/// builds and, where a nightly toolchain can build it, the threaded one.
fn in_chromium(root: &Path, args: &WasmArgs) -> anyhow::Result<Chromium> {
    let out_dir = root.join("out").join("bench-wasm");
    let mut builds = Build::SIMD.map(build_name).to_vec();
    match build::nightly_missing(root) {
        Some(why) => eprintln!("no threaded build measured: {why}"),
        None => {
            build::bindgen(
                &build::cargo_build_wasm(root, Build::Threads)?,
                &out_dir.join("web").join("threads"),
                Glue::Web,
            )?;
            builds.push(build_name(Build::Threads));
        }
    }
    let script = out_dir.join("browser.mjs");
    std::fs::write(&script, include_str!("browser.mjs"))?;
    // As scripts/test-browser.sh finds it: $CHROMIUM, else the first chromium on PATH.
    let chromium = std::env::var_os("CHROMIUM").map(PathBuf::from).or_else(|| {
        let path = std::env::var_os("PATH")?;
        std::env::split_paths(&path)
            .flat_map(|dir| ["chromium", "chromium-browser"].map(|name| dir.join(name)))
            .find(|candidate| candidate.is_file())
    });
    let Some(chromium) = chromium else {
        bail!(
            "no Chromium ($CHROMIUM is not set and no chromium is on PATH; `scripts/test-browser.sh --install` installs one)"
        )
    };
    let out = Command::new("node")
        .env("CHROMIUM", chromium)
        .arg(&script)
        .arg(root)
        .arg(out_dir.join("web"))
        .arg(&args.map)
        .arg(args.train_steps.to_string())
        .args(builds)
        .output()
        .context("running node (install Node.js)")?;
    if !out.status.success() {
        bail!(
            "{} (Chromium comes from $CHROMIUM or PATH and playwright-core from tests/browser: \
             `scripts/test-browser.sh --install` sets both up)",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .find(|l| l.contains("Error") || l.contains("rror:"))
                .unwrap_or("node failed")
        );
    }
    super::last_json(&String::from_utf8_lossy(&out.stdout))
}

/// Bytes of some served files: as stored, and as sent to a browser that accepts gzip.
#[derive(Debug, Clone, Copy, Default, Serialize)]
struct Size {
    raw: u64,
    sent: u64,
}

impl std::ops::Add for Size {
    type Output = Self;
    fn add(self, other: Self) -> Self {
        Self { raw: self.raw + other.raw, sent: self.sent + other.sent }
    }
}

/// The files at or below `path` under `root`, as paths relative to `root` joined with `/`.
fn files_below(root: &Path, path: &str) -> Vec<String> {
    let full = root.join(path);
    match std::fs::read_dir(&full) {
        Ok(entries) => {
            let mut names: Vec<String> = entries.flatten().filter_map(|e| e.file_name().into_string().ok()).collect();
            names.sort();
            names.iter().flat_map(|n| files_below(root, &format!("{path}/{n}"))).collect()
        }
        Err(_) if full.is_file() => vec![path.to_owned()],
        Err(_) => Vec::new(),
    }
}

/// The size of the files at or below `path` (under `web/` they are served from the site's root),
/// each sent through [`Site::reply`] as a gzip-accepting browser would get it.
fn served_size(site: &Site, root: &Path, path: &str) -> anyhow::Result<Size> {
    let mut size = Size::default();
    for file in files_below(root, path) {
        let url = format!("/{}", file.strip_prefix("web/").unwrap_or(&file));
        let reply = site.reply(&url, true);
        if reply.status != 200 {
            bail!("adversar serve answers {} to {url}", reply.status);
        }
        size = size + Size { raw: std::fs::metadata(root.join(&file))?.len(), sent: reply.body.len() as u64 };
    }
    Ok(size)
}

/// The static site's folder and what a first visit to it fetches.
struct FirstVisit {
    folder: u64,
    size: Size,
}

/// [`crate::site::first_visit`] of the site this checkout makes, each file counted gzip-encoded.
fn first_visit(root: &Path) -> anyhow::Result<FirstVisit> {
    let files = crate::site::collect(root)?;
    let mut size = Size::default();
    for name in crate::site::first_visit(&files) {
        let bytes = &files[name];
        let sent = crate::serve::gzip::compress(bytes)?.len().min(bytes.len());
        size = size + Size { raw: bytes.len() as u64, sent: sent as u64 };
    }
    Ok(FirstVisit { folder: files.values().map(|b| b.len() as u64).sum(), size })
}

/// Runs the benchmark.
pub fn run(args: &WasmArgs) -> anyhow::Result<()> {
    let map = crate::load::map(&args.map)?;
    if std::env::var_os(CHILD_ENV).is_some() {
        println!("{}", serde_json::to_string(&native(&map, args)?)?);
        return Ok(());
    }
    let root = crate::serve::find_root(None)?;
    let args = WasmArgs { map: args.map.canonicalize()?, ..*args };
    let builds = Build::SIMD.map(|simd| in_node(&root, &args, simd));
    let [base, relaxed] = builds;
    let (base, relaxed) = (base?, relaxed?);
    let chromium = in_chromium(&root, &args);
    let native: Figures = super::one_thread_child(CHILD_ENV, "native benchmark")?;
    // The same training natively on every thread this process has (the CLI's default).
    let threads = crate::threads::in_use();
    let native_all = training_rate(&map, args.train_steps)?;
    build::ensure_bundle(&root)?;
    let site = Site::new(&root)?;
    let bundle = served_size(&site, &root, &format!("web/pkg/{}", build::BUNDLE_WASM))?;
    let bundle_relaxed = served_size(&site, &root, &format!("web/pkg/{}", build::BUNDLE_WASM_RELAXED))?;
    let glue = served_size(&site, &root, "web/pkg/adversar_wasm.js")?;
    let pretrained = served_size(&site, &root, "pretrained")?;
    // A visitor fetches one of the two wasm files; the larger is counted.
    let fetched = if bundle_relaxed.sent > bundle.sent { bundle_relaxed } else { bundle };
    let total = fetched + glue + pretrained;
    let met = total.sent <= TARGET_BUNDLE_BYTES;
    // (what, native, simd128, relaxed); a time is turned into a speed ratio, a rate kept as one.
    let rows = [
        ("environment, steps/s", native.env_steps_per_s, base.env_steps_per_s, relaxed.env_steps_per_s, true),
        (
            "critic-net matmul 1024x128x128, ms",
            native.critic_matmul_ms,
            base.critic_matmul_ms,
            relaxed.critic_matmul_ms,
            false,
        ),
        ("update, quick (batch 256), ms", native.quick_update_ms, base.quick_update_ms, relaxed.quick_update_ms, false),
        (
            "update, reference (batch 1024), ms",
            native.reference_update_ms,
            base.reference_update_ms,
            relaxed.reference_update_ms,
            false,
        ),
        (
            "page training (quick preset), steps/s",
            native.training_steps_per_s,
            base.training_steps_per_s,
            relaxed.training_steps_per_s,
            true,
        ),
    ];
    let speed = |n: f64, w: f64, rate: bool| if rate { w / n } else { n / w };
    if args.json {
        let ratios = |pick: fn(&(&str, f64, f64, f64, bool)) -> f64| {
            rows.iter()
                .map(|r| (r.0.to_owned(), serde_json::json!(speed(r.1, pick(r), r.4))))
                .collect::<serde_json::Map<_, _>>()
        };
        let doc = serde_json::json!({
            "bench": "wasm",
            "native_one_thread": native,
            "wasm_node": base,
            "wasm_node_relaxed_simd": relaxed,
            "native_all_threads": { "threads": threads, "training_steps_per_s": native_all },
            "chromium": chromium.as_ref().map_err(|e| e.to_string()),
            "ratios_wasm_over_native": ratios(|r| r.2),
            "ratios_wasm_relaxed_simd_over_native": ratios(|r| r.3),
            "bundle_wasm_bytes": bundle,
            "bundle_wasm_relaxed_simd_bytes": bundle_relaxed,
            "bundle_js_bytes": glue,
            "pretrained_bytes": pretrained,
            "total_bytes": total,
            "target_bytes": TARGET_BUNDLE_BYTES,
            "target_checked_against": "sent",
            "target_met": met,
            "site_first_visit_bytes": first_visit(&root)?.size,
            "site_first_visit_target_bytes": TARGET_FIRST_VISIT_BYTES,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "bench wasm: {} ({} steps, {} training steps), updates median of {}; native at 1 thread, wasm in Node, \
         the same run",
        args.map.display(),
        args.steps,
        args.train_steps,
        args.reps
    );
    println!(
        "{:<40} {:>10} {:>10} {:>10} {:>9} {:>9}  target (relaxed): >= {TARGET_RATIO}x, training >= {TARGET_TRAINING_RATIO}x",
        "", "native", "simd128", "relaxed", "simd128/n", "relaxed/n"
    );
    for (what, n, b, r, rate) in rows {
        let ratio = speed(n, r, rate);
        let target = if what.starts_with("page training") { TARGET_TRAINING_RATIO } else { TARGET_RATIO };
        let verdict = if what.starts_with("critic-net") {
            "no target: the kernels' product alone, which bounds the update's ratio"
        } else if ratio >= target {
            "met"
        } else {
            "NOT met"
        };
        println!("{what:<40} {n:>10.3} {b:>10.3} {r:>10.3} {:>8.2}x {ratio:>8.2}x  {verdict}", speed(n, b, rate));
    }
    let default_steps = 30_000.0;
    match &chromium {
        Ok(c) => {
            for (build, f) in &c.builds {
                match (f.training_steps_per_s, &f.error) {
                    (Some(rate), _) => {
                        let secs = default_steps / rate;
                        // Timed over fewer steps, the time is this rate's, not a whole run's.
                        let how = if f64::from(args.train_steps) == default_steps {
                            "took".to_string()
                        } else {
                            format!(
                                "would take at this rate (timed over {} steps; --train-steps 30000 times a whole run)",
                                args.train_steps
                            )
                        };
                        println!(
                            "page training in headless Chromium {} ({build}, {} thread(s), a module worker as on the \
                             page): {rate:.1} steps/s, {:.2}x native at 1 thread ({:.1}), {:.2}x native at {threads} \
                             threads ({native_all:.1}); Train here's 30,000 steps {how} {secs:.0} s, target <= 120 s: {}",
                            c.browser,
                            f.threads.unwrap_or(1),
                            rate / native.training_steps_per_s,
                            native.training_steps_per_s,
                            rate / native_all,
                            if secs <= 120.0 { "met" } else { "NOT met" }
                        );
                    }
                    (None, error) => println!(
                        "page training in headless Chromium {} ({build}): failed: {}",
                        c.browser,
                        error.as_deref().unwrap_or("no figure")
                    ),
                }
            }
        }
        Err(e) => println!("page training in headless Chromium: not measured: {e}"),
    }
    let mb = |b: u64| b as f64 / 1e6;
    let kb = |b: u64| b as f64 / 1e3;
    println!(
        "wasm files: {:.2} MB with 128-bit SIMD, {:.2} MB with relaxed SIMD (gzip: {:.2} and {:.2} MB); a visitor \
         fetches one, and the larger is counted below",
        mb(bundle.raw),
        mb(bundle_relaxed.raw),
        mb(bundle.sent),
        mb(bundle_relaxed.sent)
    );
    println!(
        "bundle on disk: {:.2} MB wasm (candle included) + {:.0} KB JS glue + {:.2} MB pretrained = {:.2} MB \
         ({} 5 MB uncompressed)",
        mb(fetched.raw),
        kb(glue.raw),
        mb(pretrained.raw),
        mb(total.raw),
        if total.raw <= TARGET_BUNDLE_BYTES { "within" } else { "over" }
    );
    println!(
        "bundle downloaded (gzip, as adversar serve sends it): {:.2} MB wasm + {:.0} KB JS glue \
         + {:.2} MB pretrained = {:.2} MB; target <= 5 MB: {}",
        mb(fetched.sent),
        kb(glue.sent),
        mb(pretrained.sent),
        mb(total.sent),
        if met { "met" } else { "NOT met" }
    );
    println!(
        "the 5 MB target is checked against the download: a page's budget is what a visitor fetches \
         (all of pretrained/ is counted, though the page fetches a policy's weights only when one is chosen); \
         the browser still compiles {:.2} MB of wasm",
        mb(fetched.raw)
    );
    let visit = first_visit(&root)?;
    println!(
        "site (adversar site): {:.2} MB in the folder; a first visit fetches at most {:.2} MB, {:.2} MB gzip \
         (the page, its service worker's files, one wasm build of each kind, the largest policy's weights); \
         target <= 3 MB gzip: {}",
        mb(visit.folder),
        mb(visit.size.raw),
        mb(visit.size.sent),
        if visit.size.sent <= TARGET_FIRST_VISIT_BYTES { "met" } else { "NOT met" }
    );
    println!("time from page open to first frame: printed by scripts/test-browser.sh (a browser measures it)");
    Ok(())
}
