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
use crate::serve::build::{self, Glue};

const CHILD_ENV: &str = "ADVERSAR_BENCH_WASM_CHILD";
const WARMUP: usize = 3;
/// Timed runs of the environment and the matmul, median reported (`wasm.cjs` uses the same).
const RUNS: usize = 5;
/// Products per matmul run (`wasm.cjs` uses the same).
const MATMUL_REPS: u32 = 100;
/// The page's targets: wasm at least half as fast as native, a download of at most 5 MB.
const TARGET_RATIO: f64 = 0.5;
const TARGET_BUNDLE_BYTES: u64 = 5_000_000;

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
}

// The clock rule in clippy.toml is for the core; front ends own time.
#[allow(clippy::disallowed_methods)]
fn native(map: &adversar::Map, steps: u32, reps: usize) -> anyhow::Result<Figures> {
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
    })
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

/// Builds the facade with Node glue and runs `wasm.cjs` on it.
fn in_node(root: &Path, args: &WasmArgs) -> anyhow::Result<Figures> {
    let wasm = build::cargo_build_wasm(root)?;
    let dir = root.join("out").join("bench-wasm");
    std::fs::create_dir_all(&dir)?;
    build::bindgen(&wasm, &dir, Glue::Node)?;
    let script = dir.join("bench.cjs");
    std::fs::write(&script, include_str!("wasm.cjs"))?;
    let out = Command::new("node")
        .arg(&script)
        .arg(&args.map)
        .arg(args.steps.to_string())
        .arg(args.reps.to_string())
        .output()
        .context("running node (install Node.js)")?;
    if !out.status.success() {
        bail!("node failed: {}", String::from_utf8_lossy(&out.stderr));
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

/// Runs the benchmark.
pub fn run(args: &WasmArgs) -> anyhow::Result<()> {
    let map = crate::load::map(&args.map)?;
    if std::env::var_os(CHILD_ENV).is_some() {
        println!("{}", serde_json::to_string(&native(&map, args.steps, args.reps.max(1))?)?);
        return Ok(());
    }
    let root = crate::serve::find_root(None)?;
    let args = WasmArgs { map: args.map.canonicalize()?, ..*args };
    let wasm = in_node(&root, &args)?;
    let native: Figures = super::one_thread_child(CHILD_ENV, "native benchmark")?;
    build::ensure_bundle(&root)?;
    let site = Site::new(&root)?;
    let bundle = served_size(&site, &root, &format!("web/pkg/{}", build::BUNDLE_WASM))?;
    let glue = served_size(&site, &root, "web/pkg/adversar_wasm.js")?;
    let pretrained = served_size(&site, &root, "pretrained")?;
    let total = bundle + glue + pretrained;
    let met = total.sent <= TARGET_BUNDLE_BYTES;
    let rows = [
        (
            "environment, steps/s",
            native.env_steps_per_s,
            wasm.env_steps_per_s,
            wasm.env_steps_per_s / native.env_steps_per_s,
        ),
        (
            "critic-net matmul 1024x128x128, ms",
            native.critic_matmul_ms,
            wasm.critic_matmul_ms,
            native.critic_matmul_ms / wasm.critic_matmul_ms,
        ),
        (
            "update, quick (batch 256), ms",
            native.quick_update_ms,
            wasm.quick_update_ms,
            native.quick_update_ms / wasm.quick_update_ms,
        ),
        (
            "update, reference (batch 1024), ms",
            native.reference_update_ms,
            wasm.reference_update_ms,
            native.reference_update_ms / wasm.reference_update_ms,
        ),
    ];
    if args.json {
        let doc = serde_json::json!({
            "bench": "wasm",
            "native_one_thread": native,
            "wasm_node": wasm,
            "ratios_wasm_over_native": rows.iter().map(|r| (r.0.to_owned(), serde_json::json!(r.3))).collect::<serde_json::Map<_, _>>(),
            "bundle_wasm_bytes": bundle,
            "bundle_js_bytes": glue,
            "pretrained_bytes": pretrained,
            "total_bytes": total,
            "target_bytes": TARGET_BUNDLE_BYTES,
            "target_checked_against": "sent",
            "target_met": met,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "bench wasm: {} ({} steps), updates median of {}; native at 1 thread, wasm in Node",
        args.map.display(),
        args.steps,
        args.reps
    );
    println!("{:<36} {:>12} {:>12} {:>14}  target >= {TARGET_RATIO}x", "", "native", "wasm", "wasm speed");
    for (what, n, w, ratio) in rows {
        let verdict = if what.starts_with("critic-net") {
            "no target: the update's kernel alone, which bounds the update's ratio"
        } else if ratio >= TARGET_RATIO {
            "met"
        } else {
            "NOT met"
        };
        println!("{what:<36} {n:>12.3} {w:>12.3} {ratio:>13.2}x  {verdict}");
    }
    let mb = |b: u64| b as f64 / 1e6;
    let kb = |b: u64| b as f64 / 1e3;
    println!(
        "bundle on disk: {:.2} MB wasm (candle included) + {:.0} KB JS glue + {:.2} MB pretrained = {:.2} MB \
         ({} 5 MB uncompressed)",
        mb(bundle.raw),
        kb(glue.raw),
        mb(pretrained.raw),
        mb(total.raw),
        if total.raw <= TARGET_BUNDLE_BYTES { "within" } else { "over" }
    );
    println!(
        "bundle downloaded (gzip, as adversar serve sends it): {:.2} MB wasm + {:.0} KB JS glue \
         + {:.2} MB pretrained = {:.2} MB; target <= 5 MB: {}",
        mb(bundle.sent),
        kb(glue.sent),
        mb(pretrained.sent),
        mb(total.sent),
        if met { "met" } else { "NOT met" }
    );
    println!(
        "the 5 MB target is checked against the download: a page's budget is what a visitor fetches \
         (all of pretrained/ is counted, though the page fetches a policy's weights only when one is chosen); \
         the browser still compiles {:.2} MB of wasm",
        mb(bundle.raw)
    );
    println!("time from page open to first frame: printed by scripts/test-browser.sh (a browser measures it)");
    Ok(())
}
