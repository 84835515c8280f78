//! `adversar bench sac`: times one SAC update at the reference sizes, fused and unbatched, at one
//! thread and at all threads, beside its matrix products alone (the floor on this gemm), and, with
//! `--peer`, a peer implementation round by round in the same run, as ratios.
//!
//! candle's CPU matmul reads `RAYON_NUM_THREADS` on every call and that variable is process-wide,
//! so the one-thread figures come from a child process: the current executable re-run with the
//! same arguments, `RAYON_NUM_THREADS=1` and `ADVERSAR_BENCH_SAC_CHILD=1`, which prints its
//! measurements as one JSON line.

use std::time::Instant;

use adversar::rng::Rng;
use adversar::sac::unbatched::UnbatchedTeam;
use adversar::sac::{Draws, OtherTeam, SacConfig, Team};
use adversar::workload;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::peer::{self, PeerReport};

const CHILD_ENV: &str = "ADVERSAR_BENCH_SAC_CHILD";
const WARMUP: usize = 3;
const REPS: usize = 20;

/// `adversar bench sac`'s flags.
#[derive(Debug, clap::Args)]
pub struct SacArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// A peer implementation timed in the same run: a shell command that prints
    /// `torch-sac-peer.sh`'s JSON and takes `--threads 1,N` (appended), for example
    /// `../shared/peers/torch-sac-peer.sh --variant eager`. Repeat it for several peers.
    #[arg(long, value_name = "COMMAND")]
    peer: Vec<String>,
    /// Rounds of ours then every peer, interleaved (with `--peer`).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=50))]
    rounds: u32,
}

/// Median milliseconds per update at one thread count.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Timings {
    threads: usize,
    fused_coop_ms: f64,
    fused_full_ms: f64,
    /// Process CPU time per fused update (all threads summed): robust to a busy machine,
    /// where wall time also counts waiting for a core.
    fused_coop_cpu_ms: f64,
    fused_full_cpu_ms: f64,
    unbatched_coop_ms: f64,
    unbatched_full_ms: f64,
    /// The fused full update at the memory observation's sizes (`workload::memory_shapes`).
    #[serde(default)]
    memory_full_ms: f64,
    /// The full update's matrix products alone, all independent (`workload::UpdateProducts`):
    /// the floor of the update on this gemm and this many threads.
    #[serde(default)]
    products_ms: f64,
    /// Their arithmetic, GFLOP (a multiply and an add per term).
    #[serde(default)]
    products_gflop: f64,
    /// How many products one full update runs.
    #[serde(default)]
    products: usize,
    /// The same products as the update runs them, each on operands of its own in its own layout
    /// (`UpdateProducts::run_own`): the floor on the update's own operands.
    #[serde(default)]
    products_own_ms: f64,
    /// The same products in their own layouts on one shared, hot pair of operands
    /// (`UpdateProducts::run_layouts`): what the layouts alone cost.
    #[serde(default)]
    products_layouts_ms: f64,
}

/// Median wall-clock milliseconds per call, after a warm-up.
// The clock rule in clippy.toml is for the core; front ends own time.
#[allow(clippy::disallowed_methods)]
pub(super) fn median_ms(f: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    Ok(median_wall_and_cpu_ms(f)?.0)
}

/// Median wall-clock and median process-CPU milliseconds per call.
#[allow(clippy::disallowed_methods)]
fn median_wall_and_cpu_ms(mut f: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<(f64, f64)> {
    for _ in 0..WARMUP {
        f()?;
    }
    let (mut wall, mut cpu) = (Vec::with_capacity(REPS), Vec::with_capacity(REPS));
    for _ in 0..REPS {
        let (t0, c0) = (Instant::now(), cpu_time::ProcessTime::now());
        f()?;
        cpu.push(c0.elapsed().as_secs_f64() * 1e3);
        wall.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[REPS / 2]
    };
    Ok((median(wall), median(cpu)))
}

fn measure(threads: usize) -> anyhow::Result<Timings> {
    let cfg = SacConfig::paper();
    let (csh, ash) = workload::reference_shapes();
    let mut rng = Rng::seed_from_u64(0);
    let mut coop = Team::new(&cfg, &csh, &mut rng)?;
    let mut adv = Team::new(&cfg, &ash, &mut rng)?;
    let batch = workload::random_batch(&csh, cfg.batch_size, &mut rng);
    let b = cfg.batch_size;

    let coop_step = |coop: &mut Team, adv: &Team, rng: &mut Rng| -> anyhow::Result<()> {
        coop.update(&batch, Some(OtherTeam { team: adv, head: 0 }), 0.1, 0, rng)?;
        Ok(())
    };
    let (fused_coop_ms, fused_coop_cpu_ms) = median_wall_and_cpu_ms(|| coop_step(&mut coop, &adv, &mut rng))?;
    let (fused_full_ms, fused_full_cpu_ms) = median_wall_and_cpu_ms(|| {
        coop_step(&mut coop, &adv, &mut rng)?;
        adv.update(&batch, Some(OtherTeam { team: &coop, head: 0 }), 0.0, 0, &mut rng)?;
        Ok(())
    })?;

    let mut u_coop = UnbatchedTeam::from_team(&coop)?;
    let mut u_adv = UnbatchedTeam::from_team(&adv)?;
    let unbatched_coop_ms = median_ms(|| {
        let d = Draws::new(&csh, 1, b, &mut rng);
        u_coop.update_with_draws(&batch, Some((&u_adv, 0)), 0.1, &d)?;
        Ok(())
    })?;
    let unbatched_full_ms = median_ms(|| {
        let d = Draws::new(&csh, 1, b, &mut rng);
        u_coop.update_with_draws(&batch, Some((&u_adv, 0)), 0.1, &d)?;
        let d = Draws::new(&ash, 2, b, &mut rng);
        u_adv.update_with_draws(&batch, Some((&u_coop, 0)), 0.0, &d)?;
        Ok(())
    })?;
    let memory_full_ms = memory_full_ms(&cfg)?;
    let products = workload::UpdateProducts::new(&cfg)?;
    let products_ms = median_ms(|| {
        std::hint::black_box(products.run());
        Ok(())
    })?;
    let products_own_ms = median_ms(|| {
        std::hint::black_box(products.run_own());
        Ok(())
    })?;
    let products_layouts_ms = median_ms(|| {
        std::hint::black_box(products.run_layouts());
        Ok(())
    })?;
    Ok(Timings {
        threads,
        memory_full_ms,
        products_ms,
        products_gflop: products.flops() / 1e9,
        products: products.len(),
        products_own_ms,
        products_layouts_ms,
        fused_coop_ms,
        fused_full_ms,
        fused_coop_cpu_ms,
        fused_full_cpu_ms,
        unbatched_coop_ms,
        unbatched_full_ms,
    })
}

/// Median ms of one full fused update (both teams) at the memory observation's sizes.
fn memory_full_ms(cfg: &SacConfig) -> anyhow::Result<f64> {
    let (csh, ash) = workload::memory_shapes();
    let mut rng = Rng::seed_from_u64(0);
    let mut coop = Team::new(cfg, &csh, &mut rng)?;
    let mut adv = Team::new(cfg, &ash, &mut rng)?;
    let batch = workload::random_batch(&csh, cfg.batch_size, &mut rng);
    median_ms(|| {
        coop.update(&batch, Some(OtherTeam { team: &adv, head: 0 }), 0.1, 0, &mut rng)?;
        adv.update(&batch, Some(OtherTeam { team: &coop, head: 0 }), 0.0, 0, &mut rng)?;
        Ok(())
    })
}

/// Ours at one thread (a child process) and at every thread.
fn ours() -> anyhow::Result<[Timings; 2]> {
    let one: Timings = super::one_thread_child(CHILD_ENV, "one-thread benchmark")?;
    Ok([one, measure(super::threads())?])
}

/// One peer's reports, one per round.
struct PeerRuns {
    command: String,
    reports: Vec<PeerReport>,
}

impl PeerRuns {
    /// The peer's median full update per round at `threads`.
    fn full_ms(&self, threads: usize) -> Vec<f64> {
        self.reports.iter().filter_map(|r| r.full_ms(threads)).collect()
    }

    fn label(&self) -> String {
        self.reports[0].label(&self.command)
    }
}

/// Runs the benchmark and prints a table, or JSON with `--json`.
pub fn run(args: &SacArgs) -> anyhow::Result<()> {
    if std::env::var_os(CHILD_ENV).is_some() {
        println!("{}", serde_json::to_string(&measure(1)?)?);
        return Ok(());
    }
    let rounds = if args.peer.is_empty() { 1 } else { args.rounds as usize };
    let mut mine: Vec<[Timings; 2]> = Vec::with_capacity(rounds);
    let mut peers: Vec<PeerRuns> =
        args.peer.iter().map(|c| PeerRuns { command: c.clone(), reports: Vec::new() }).collect();
    for round in 0..rounds {
        if rounds > 1 {
            eprintln!("round {} of {rounds}: ours, then {} peer(s)", round + 1, peers.len());
        }
        let t = ours()?;
        let threads = [t[0].threads, t[1].threads];
        mine.push(t);
        for p in &mut peers {
            p.reports.push(peer::run(&p.command, &threads)?);
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json_report(&mine, &peers))?);
    } else {
        print_table(&mine, &peers);
    }
    Ok(())
}

/// Per round, the peer's full update over ours at the thread count of `slot` (0: one thread).
fn ratios(mine: &[[Timings; 2]], p: &PeerRuns, slot: usize) -> Vec<f64> {
    mine.iter()
        .zip(&p.reports)
        .map(|(t, r)| r.full_ms(t[slot].threads).unwrap_or(f64::NAN) / t[slot].fused_full_ms)
        .collect()
}

fn json_report(mine: &[[Timings; 2]], peers: &[PeerRuns]) -> serde_json::Value {
    let last = &mine[mine.len() - 1];
    let rows: Vec<serde_json::Value> = (0..2)
        .map(|slot| {
            let t = &last[slot];
            let peer_rows: Vec<serde_json::Value> = peers
                .iter()
                .map(|p| {
                    serde_json::json!({
                        "command": p.command,
                        "label": p.label(),
                        "full_ms_per_round": p.full_ms(t.threads),
                        "peer_over_ours_per_round": ratios(mine, p, slot),
                    })
                })
                .collect();
            serde_json::json!({
                "threads": t.threads,
                "fused_full_ms_per_round": mine.iter().map(|m| m[slot].fused_full_ms).collect::<Vec<_>>(),
                "fused_coop_ms": t.fused_coop_ms,
                "fused_full_ms": t.fused_full_ms,
                "fused_coop_cpu_ms": t.fused_coop_cpu_ms,
                "fused_full_cpu_ms": t.fused_full_cpu_ms,
                "unbatched_coop_ms": t.unbatched_coop_ms,
                "unbatched_full_ms": t.unbatched_full_ms,
                "speedup_full_vs_unbatched": t.unbatched_full_ms / t.fused_full_ms,
                "memory_full_ms": t.memory_full_ms,
                "memory_vs_reference_full": t.memory_full_ms / t.fused_full_ms,
                "products": t.products,
                "products_gflop": t.products_gflop,
                "products_alone_ms": t.products_ms,
                "full_over_products_alone": t.fused_full_ms / t.products_ms,
                "products_own_operands_ms": t.products_own_ms,
                "full_over_products_own_operands": t.fused_full_ms / t.products_own_ms,
                "products_own_layouts_hot_ms": t.products_layouts_ms,
                "peers": peer_rows,
            })
        })
        .collect();
    serde_json::json!({
        "bench": "sac_update",
        "sizes": { "agents": 3, "coop": 2, "adversary": 1, "obs": 17, "state": 153, "actions": 4,
                   "batch": 1024, "coop_heads": 3, "critic_hidden": 128 },
        "median_of": REPS,
        "rounds": mine.len(),
        "peer_measured": !peers.is_empty(),
        "results": rows,
    })
}

fn print_table(mine: &[[Timings; 2]], peers: &[PeerRuns]) {
    let last = &mine[mine.len() - 1];
    println!("SAC update, reference sizes (2 coop + 1 adversary, batch 1024), median of {REPS}, ms/update");
    println!("{:>7}  {:>22}  {:>10}  {:>8}  {:>8}", "threads", "what", "fused", "cpu ms", "x loops");
    for t in last {
        for (what, fused, cpu, loops) in [
            ("cooperative only", t.fused_coop_ms, t.fused_coop_cpu_ms, t.unbatched_coop_ms),
            ("cooperative+adversary", t.fused_full_ms, t.fused_full_cpu_ms, t.unbatched_full_ms),
        ] {
            println!("{:>7}  {what:>22}  {fused:>10.1}  {cpu:>8.1}  {:>8.2}", t.threads, loops / fused);
        }
    }
    println!("(cpu ms: process CPU time per update, all threads summed; wall time also counts waiting for a core)");
    let (csh, _) = workload::memory_shapes();
    for t in last {
        println!(
            "memory observation (obs {}, state {}): full update {:.1} ms at {} thread(s), {:.2}x the reference sizes' in this run",
            csh.obs_dim,
            csh.state_dim,
            t.memory_full_ms,
            t.threads,
            t.memory_full_ms / t.fused_full_ms
        );
    }
    for t in last {
        println!(
            "floor: the full update's {} matrix products alone ({:.2} GFLOP), all independent tasks, take {:.1} ms at {} thread(s) ({:.0} GFLOP/s); the update takes {:.2}x that",
            t.products,
            t.products_gflop,
            t.products_ms,
            t.threads,
            t.products_gflop / t.products_ms * 1e3,
            t.fused_full_ms / t.products_ms
        );
    }
    for t in last {
        println!(
            "floor on the update's own operands: the same products, each on operands of its own in the layout the update gives it (transposed, strided, accumulating), take {:.1} ms at {} thread(s) ({:.2}x the hot floor; their layouts on one hot pair of operands {:.1} ms, {:.2}x); the update takes {:.2}x that",
            t.products_own_ms,
            t.threads,
            t.products_own_ms / t.products_ms,
            t.products_layouts_ms,
            t.products_layouts_ms / t.products_ms,
            t.fused_full_ms / t.products_own_ms
        );
    }
    if peers.is_empty() {
        println!(
            "no peer measured: pass --peer COMMAND (for example ../shared/peers/torch-sac-peer.sh) to time one in the same run"
        );
        return;
    }
    println!(
        "\nfull update against peers in this run, {} rounds interleaved (median, min-max over rounds)",
        mine.len()
    );
    println!("{:>7}  {:>28}  {:>18}  {:>18}  {:>20}", "threads", "peer", "ours ms", "peer ms", "peer / ours");
    for slot in 0..2 {
        let threads = last[slot].threads;
        let (om, olo, ohi) = peer::spread(&mine.iter().map(|t| t[slot].fused_full_ms).collect::<Vec<_>>());
        let mut fastest: Option<(f64, String)> = None;
        for p in peers {
            let (pm, plo, phi) = peer::spread(&p.full_ms(threads));
            let (rm, rlo, rhi) = peer::spread(&ratios(mine, p, slot));
            println!(
                "{threads:>7}  {:>28}  {om:>6.1} ({olo:.1}-{ohi:.1})  {pm:>6.1} ({plo:.1}-{phi:.1})  {rm:>6.2}x ({rlo:.2}-{rhi:.2})",
                p.label()
            );
            if fastest.as_ref().is_none_or(|(b, _)| pm < *b) {
                fastest = Some((pm, p.label()));
            }
        }
        if let (Some((_, label)), true) = (fastest, peers.len() > 1) {
            println!("{threads:>7}  fastest peer at {threads} thread(s): {label}");
        }
    }
}
