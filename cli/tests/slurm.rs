//! `adversar reproduce --slurm` on a real Slurm cluster (`scripts/test-slurm.sh` starts a one-node
//! one and runs these): the tiny pipeline gives the local run's results, and so do small plans
//! whose case IV task is cancelled while it trains and resubmitted, or is warned of its time
//! limit, checkpoints and requeues itself. Ignored by `cargo test` alone, which has no cluster.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A folder every task reaches (the test script gives one inside the checkout).
fn base() -> PathBuf {
    let dir =
        std::env::var_os("ADVERSAR_SLURM_TEST_DIR").map_or_else(|| repo().join("target/slurm-test"), PathBuf::from);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn adversar(args: &[&str], out: &Path) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_adversar"))
        .current_dir(repo())
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    eprintln!(
        "$ adversar {} --out {}\n{}{}",
        args.join(" "),
        out.display(),
        text(&output.stdout),
        text(&output.stderr)
    );
    output
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn fresh(name: &str) -> PathBuf {
    let out = base().join(name);
    let _ = std::fs::remove_dir_all(&out);
    out
}

const TINY: [&str; 10] =
    ["reproduce", "--seeds", "1", "--steps", "400", "--cap", "500", "--shared-grid", "small", "--quiet"];

/// The tiny pipeline run here, and its wall time.
fn local_tiny() -> (serde_json::Value, f64) {
    let out = fresh("local");
    let start = Instant::now();
    assert!(adversar(&TINY, &out).status.success());
    (results(&out), start.elapsed().as_secs_f64())
}

fn results(out: &Path) -> serde_json::Value {
    if !out.join("results.json").is_file() && out.join("slurm/logs").is_dir() {
        dump(out);
        panic!("{}: no results.json", out.display());
    }
    serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
}

/// The learned and classical tables of two runs are the same, digit for digit.
fn assert_same_tables(a: &serde_json::Value, b: &serde_json::Value) {
    assert!(a["cases"].as_array().is_some_and(|c| !c.is_empty()), "no case table: {a}");
    let tables = |v: &serde_json::Value| {
        let mut v = v.clone();
        // How long the map-general policy trained is a time, not a result.
        if let Some(general) = v["general"].as_object_mut() {
            general.remove("train_seconds");
        }
        v
    };
    let (a, b) = (tables(a), tables(b));
    for key in ["cases", "baselines", "general", "shared"] {
        assert!(a[key] == b[key], "`{key}` differs between the local run and the Slurm run:\n{}\n{}", a[key], b[key]);
    }
}

/// This user's tasks in the queue (`id state`).
fn queue() -> Vec<String> {
    let out = Command::new("squeue").args(["--me", "-h", "-r", "-o", "%i %T"]).output().unwrap();
    text(&out.stdout).lines().map(str::to_owned).collect()
}

/// Waits until the queue is empty, showing the status and the logs if it takes too long.
fn wait_for_queue(out: &Path, limit: Duration) {
    let start = Instant::now();
    while !queue().is_empty() {
        if start.elapsed() > limit {
            dump(out);
            panic!("the queue did not drain in {limit:?}: {:?}", queue());
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// The submission's status and every log, for a failure's message.
/// Case IV's piece (task 1 of the pieces job `printed` names) once it runs and has begun to train.
fn case_iv_training(printed: &str, out: &Path) -> String {
    let job = printed.split("submitted pieces as job ").nth(1).unwrap().split(':').next().unwrap();
    let task = format!("{job}_1");
    let metrics = out.join("runs/case_iv_seed_0/metrics.jsonl");
    let start = Instant::now();
    while !(queue().contains(&format!("{task} RUNNING")) && metrics.is_file()) {
        assert!(start.elapsed() < Duration::from_secs(300), "{task} never trained: {:?}", queue());
        std::thread::sleep(Duration::from_millis(100));
    }
    task
}

fn dump(out: &Path) {
    adversar(&["reproduce", "--status"], out);
    for log in std::fs::read_dir(out.join("slurm/logs")).unwrap() {
        let log = log.unwrap().path();
        eprintln!("--- {}\n{}", log.display(), std::fs::read_to_string(&log).unwrap_or_default());
    }
}

fn submit(args: &[&str], out: &Path) -> String {
    let output = adversar(args, out);
    assert!(output.status.success(), "the submission failed");
    text(&output.stdout)
}

#[test]
#[ignore = "needs a Slurm cluster: scripts/test-slurm.sh starts one and runs these"]
fn the_tiny_pipeline_through_slurm_gives_the_local_results() {
    let (local, local_s) = local_tiny();
    assert!(local["shared"]["tables"]["by_set"].as_array().is_some_and(|s| !s.is_empty()), "no shared table");
    let out = fresh("slurm");
    let start = Instant::now();
    let printed = submit(&[&TINY[..], &["--slurm", "--cpus-per-task", "1"]].concat(), &out);
    assert!(printed.contains("submitted pieces as job") && printed.contains("8 task(s)"), "{printed}");
    assert!(printed.contains("submitted case_ii") && printed.contains("submitted collect"), "{printed}");
    wait_for_queue(&out, Duration::from_secs(600));
    let slurm_s = start.elapsed().as_secs_f64();
    assert_same_tables(&local, &results(&out));
    let status = adversar(&["reproduce", "--status"], &out);
    let shown = text(&status.stdout);
    assert!(shown.contains("10 tasks: 10 done, 0 running, 0 queued, 0 failed"), "{shown}");
    let again = submit(&[&TINY[..], &["--slurm"]].concat(), &out);
    assert!(again.contains("nothing to submit"), "{again}");
    println!(
        "slurm overhead: the tiny pipeline took {local_s:.0} s here and {slurm_s:.0} s through the one-node \
         cluster (1 CPU per task), {:.2}x",
        slurm_s / local_s
    );
}

#[test]
#[ignore = "needs a Slurm cluster: scripts/test-slurm.sh starts one and runs these"]
fn a_cancelled_task_is_reported_and_only_what_is_missing_is_resubmitted() {
    // Case IV trains long enough here (several seconds) to be cancelled while it runs; case II
    // plays its adversary, so its evaluation waits for it too.
    let plan = [
        "reproduce",
        "--cases",
        "iv,ii",
        "--seeds",
        "1",
        "--no-general",
        "--no-shared",
        "--steps",
        "6000",
        "--cap",
        "500",
        "--quiet",
    ];
    let here = fresh("cancelled-local");
    assert!(adversar(&plan, &here).status.success());
    let out = fresh("cancelled");
    let printed = submit(&[&plan[..], &["--slurm"]].concat(), &out);
    let task = case_iv_training(&printed, &out);
    assert!(Command::new("scancel").arg(&task).status().unwrap().success());
    wait_for_queue(&out, Duration::from_secs(600));
    assert!(!out.join("runs/case_iv_seed_0/eval.json").is_file(), "case IV finished before it was cancelled");
    let status = text(&adversar(&["reproduce", "--status"], &out).stdout);
    let line = status.lines().find(|l| l.starts_with("case_iv_seed_0 ")).unwrap();
    assert!(line.contains("failed") && line.contains(&format!("pieces_{task}.log")), "{status}");
    assert!(line.contains("Slurm: CANCELLED"), "how it ended, from scontrol: {status}");
    assert!(status.contains("resubmit what is missing"), "{status}");

    let again = submit(&[&plan[..], &["--slurm"]].concat(), &out);
    let pieces = again.lines().find(|l| l.starts_with("submitted pieces as job")).unwrap_or_default();
    assert!(pieces.ends_with(": 1 task(s)"), "only case IV trains again: {again}");
    wait_for_queue(&out, Duration::from_secs(600));
    assert_same_tables(&results(&here), &results(&out));
}

#[test]
#[ignore = "needs a Slurm cluster: scripts/test-slurm.sh starts one and runs these"]
fn a_task_warned_of_its_time_limit_checkpoints_requeues_and_finishes_the_same() {
    // Slurm sends the warning itself (`--signal=B:USR1@lead`, which the script's unit tests
    // check) at a moment its 30 s polling decides; waiting for it made the task run out its limit
    // again and again on a slow machine, each cut costing minutes. Here the test sends that same
    // signal to the batch shell once training runs, so the cut comes exactly once.
    let plan = [
        "reproduce",
        "--cases",
        "iv",
        "--seeds",
        "1",
        "--no-general",
        "--no-shared",
        "--steps",
        "8000",
        "--cap",
        "500",
        "--quiet",
    ];
    let out = fresh("time-limit");
    let printed = submit(&[&plan[..], &["--slurm", "--time", "30"]].concat(), &out);
    let task = case_iv_training(&printed, &out);
    let warn = Command::new("scancel").args(["--batch", "--signal=USR1", &task]).status().unwrap();
    assert!(warn.success());
    let here = fresh("time-limit-local");
    assert!(adversar(&plan, &here).status.success());
    wait_for_queue(&out, Duration::from_secs(600));
    let logs: String = std::fs::read_dir(out.join("slurm/logs"))
        .unwrap()
        .map(|l| std::fs::read_to_string(l.unwrap().path()).unwrap_or_default())
        .collect();
    assert!(logs.contains("checkpoint written before the time limit; requeueing task"), "{logs}");
    assert!(logs.contains("restart 1"), "the task ran again after its requeue: {logs}");
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs/case_iv_seed_0/timing.json")).unwrap()).unwrap();
    assert_eq!(timing["resumed"], true, "{timing}");
    assert_same_tables(&results(&here), &results(&out));
}
