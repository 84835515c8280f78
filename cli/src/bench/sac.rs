//! `adversar bench sac`: times one SAC update at the reference sizes, fused and unbatched, at one
//! thread and at all threads, against the authors' PyTorch figures on this machine.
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

const CHILD_ENV: &str = "ADVERSAR_BENCH_SAC_CHILD";
const WARMUP: usize = 3;
const REPS: usize = 20;

/// The authors' PyTorch update times on this machine, ms: (full at 2 threads, full at 1 thread,
/// cooperative only at 2 threads, cooperative only at 1 thread).
const TORCH_MS: (f64, f64, f64, f64) = (177.0, 220.0, 106.0, 135.0);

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
}

// The clock rule in clippy.toml is for the core; front ends own time.
#[allow(clippy::disallowed_methods)]
fn median_ms(f: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<f64> {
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
    Ok(Timings {
        threads,
        memory_full_ms,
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

/// Runs the benchmark and prints a table, or JSON with `json`.
pub fn run(json: bool) -> anyhow::Result<()> {
    if std::env::var_os(CHILD_ENV).is_some() {
        println!("{}", serde_json::to_string(&measure(1)?)?);
        return Ok(());
    }
    let one: Timings = super::one_thread_child(CHILD_ENV, "one-thread benchmark")?;
    let all = measure(super::threads())?;
    let (t_full2, t_full1, t_coop2, t_coop1) = TORCH_MS;
    let torch = |t: &Timings| if t.threads == 1 { (t_full1, t_coop1) } else { (t_full2, t_coop2) };
    if json {
        let rows: Vec<serde_json::Value> = [&one, &all]
            .iter()
            .map(|t| {
                let (tf, tc) = torch(t);
                serde_json::json!({
                    "threads": t.threads,
                    "fused_coop_ms": t.fused_coop_ms,
                    "fused_full_ms": t.fused_full_ms,
                    "fused_coop_cpu_ms": t.fused_coop_cpu_ms,
                    "fused_full_cpu_ms": t.fused_full_cpu_ms,
                    "unbatched_coop_ms": t.unbatched_coop_ms,
                    "unbatched_full_ms": t.unbatched_full_ms,
                    "pytorch_coop_ms": tc,
                    "pytorch_full_ms": tf,
                    "speedup_full_vs_pytorch": tf / t.fused_full_ms,
                    "speedup_full_vs_unbatched": t.unbatched_full_ms / t.fused_full_ms,
                    "memory_full_ms": t.memory_full_ms,
                    "memory_vs_reference_full": t.memory_full_ms / t.fused_full_ms,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "bench": "sac_update",
            "sizes": { "agents": 3, "coop": 2, "adversary": 1, "obs": 17, "state": 153, "actions": 4,
                       "batch": 1024, "coop_heads": 3, "critic_hidden": 128 },
            "median_of": REPS,
            "results": rows,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!("SAC update, reference sizes (2 coop + 1 adversary, batch 1024), median of {REPS}, ms/update");
    println!(
        "{:>7}  {:>22}  {:>10}  {:>8}  {:>8}  {:>9}  {:>8}",
        "threads", "what", "fused", "cpu ms", "pytorch", "x pytorch", "x loops"
    );
    for t in [&one, &all] {
        let (tf, tc) = torch(t);
        for (what, fused, cpu, loops, pt) in [
            ("cooperative only", t.fused_coop_ms, t.fused_coop_cpu_ms, t.unbatched_coop_ms, tc),
            ("cooperative+adversary", t.fused_full_ms, t.fused_full_cpu_ms, t.unbatched_full_ms, tf),
        ] {
            println!(
                "{:>7}  {what:>22}  {fused:>10.1}  {cpu:>8.1}  {pt:>8.0}  {:>9.2}  {:>8.2}",
                t.threads,
                pt / fused,
                loops / fused
            );
        }
    }
    println!(
        "(unbatched loops: cooperative only {:.1} / {:.1} ms, full {:.1} / {:.1} ms at 1 / {} threads)",
        one.unbatched_coop_ms, all.unbatched_coop_ms, one.unbatched_full_ms, all.unbatched_full_ms, all.threads
    );
    println!("(cpu ms: process CPU time per update, all threads summed; wall time also counts waiting for a core)");
    let (csh, _) = workload::memory_shapes();
    for t in [&one, &all] {
        println!(
            "memory observation (obs {}, state {}): full update {:.1} ms at {} thread(s), {:.2}x the reference sizes' in this run",
            csh.obs_dim,
            csh.state_dim,
            t.memory_full_ms,
            t.threads,
            t.memory_full_ms / t.fused_full_ms
        );
    }
    Ok(())
}
