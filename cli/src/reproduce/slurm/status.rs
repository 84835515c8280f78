//! `adversar reproduce --status --out DIR`: which pieces of a Slurm submission are done, running,
//! queued or failed, from the output folder's result files, `slurm/jobs.json` and `squeue`.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};

use super::super::layout::{self, Layout};
use super::super::piece::{COLLECT, Piece};
use super::{Jobs, TaskRecord};

/// Slurm's view of this user's queue: task id (`123_4` for array elements) to `(state, reason)`.
pub fn squeue() -> Result<HashMap<String, (String, String)>> {
    super::which("squeue")?;
    let output =
        Command::new("squeue").args(["--me", "-h", "-r", "-o", "%i|%T|%r"]).output().context("cannot run squeue")?;
    if !output.status.success() {
        bail!("squeue failed ({}): {}", output.status, String::from_utf8_lossy(&output.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|l| {
            let mut f = l.trim().splitn(3, '|');
            Some((f.next()?.to_owned(), (f.next()?.to_owned(), f.next().unwrap_or_default().to_owned())))
        })
        .collect())
}

/// The state of one task: `done` from the folder, else the queue's word, else `failed`.
fn state_of(task: &TaskRecord, folder: &Layout, queue: &HashMap<String, (String, String)>) -> (String, Option<String>) {
    let finished = if task.piece == COLLECT {
        folder.has_results()
    } else {
        match Piece::parse(&task.piece) {
            Ok(p) if task.train_only => p.is_trained(folder),
            Ok(p) => p.is_done(folder),
            Err(_) => false,
        }
    };
    if finished {
        return ("done".into(), None);
    }
    match queue.get(&task.task) {
        Some((state, reason)) => {
            let word = match state.as_str() {
                "PENDING" | "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED" => "queued",
                "RUNNING" | "COMPLETING" | "CONFIGURING" | "STAGE_OUT" => "running",
                other => return (other.to_ascii_lowercase(), Some(reason.clone())),
            };
            let reason = (!reason.is_empty() && reason != "None").then(|| reason.clone());
            (word.into(), reason)
        }
        None => ("failed".into(), ended(&task.task)),
    }
}

/// How Slurm says a task that left the queue ended (`CANCELLED, exit code 0:15`), while the
/// controller still remembers it (`MinJobAge`; accounting may be off).
fn ended(task: &str) -> Option<String> {
    let output = Command::new("scontrol").args(["-o", "show", "job", task]).output().ok()?;
    let text = String::from_utf8_lossy(&output.stdout);
    let field = |name: &str| {
        text.split_whitespace().find_map(|f| f.strip_prefix(name).and_then(|v| v.strip_prefix('='))).map(str::to_owned)
    };
    let state = field("JobState")?;
    Some(match field("ExitCode") {
        Some(code) => format!("Slurm: {state}, exit code {code}"),
        None => format!("Slurm: {state}"),
    })
}

/// Prints the state of every piece of the submissions in `out`, and records it in `jobs.json`.
pub fn status(folder: &Layout) -> Result<()> {
    let out = folder.out();
    let Some(mut jobs) = Jobs::read(folder)? else {
        bail!(
            "{}: no Slurm submission here (`adversar reproduce --slurm --out {}` makes one)",
            folder.jobs_file().display(),
            out.display()
        );
    };
    let queue = squeue()?;
    let mut seen: Vec<(String, bool)> = Vec::new();
    let mut rows = Vec::new();
    for submission in jobs.submissions.iter_mut().rev() {
        for job in &mut submission.jobs {
            for task in &mut job.tasks {
                let (state, reason) = state_of(task, folder, &queue);
                task.state.clone_from(&state);
                let key = (task.piece.clone(), task.train_only);
                if !seen.contains(&key) {
                    seen.push(key);
                    rows.push((task.clone(), state, reason));
                }
            }
        }
    }
    layout::write_json(&folder.jobs_file(), &jobs)?;
    rows.reverse();
    let count = |s: &str| rows.iter().filter(|r| r.1 == s).count();
    println!(
        "{}: {} tasks: {} done, {} running, {} queued, {} failed",
        out.display(),
        rows.len(),
        count("done"),
        count("running"),
        count("queued"),
        count("failed")
    );
    println!("{:<24} {:<10} {:<12} log", "piece", "state", "task");
    for (task, state, reason) in &rows {
        let name = if task.train_only { format!("{} (train)", task.piece) } else { task.piece.clone() };
        let mut line = format!("{name:<24} {state:<10} {:<12}", task.task);
        if state != "done" {
            line.push(' ');
            line.push_str(&task.log.display().to_string());
        }
        if let Some(r) = reason {
            line.push_str(&format!(" ({r})"));
        }
        println!("{line}");
        if state == "failed"
            && let Some(last) = last_line(&task.log)
        {
            println!("    last log line: {last}");
        }
    }
    if count("failed") > 0 {
        println!("resubmit what is missing with the same `adversar reproduce ... --slurm --out {}`", out.display());
    }
    Ok(())
}

fn last_line(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    text.lines().rev().find(|l| !l.trim().is_empty()).map(str::to_owned)
}
