//! The batch scripts of a Slurm submission and the `sbatch` lines that submit them, as plain text:
//! one array of pieces, one array of case II evaluations (they play case IV's trained adversary),
//! and the collect job. Pure, so the dry run and its unit test see exactly what is submitted.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use super::super::piece::{COLLECT, Piece};

/// Exit status of `reproduce --piece` when it stopped on a signal with its checkpoint written:
/// the batch script requeues the task (`EX_TEMPFAIL`).
pub const INTERRUPTED_EXIT: u8 = 75;

/// Seconds before the time limit at which Slurm warns a task, when the limit allows.
const SIGNAL_LEAD_S: u64 = 120;

/// What every batch script of a submission shares.
#[derive(Debug, Clone)]
pub struct Common {
    /// The `adversar` binary the tasks run (absolute).
    pub exe: PathBuf,
    /// The folder the tasks start in (absolute): where `maps/` is found, as for the local run.
    pub workdir: PathBuf,
    /// The output folder (absolute).
    pub out: PathBuf,
    /// The plan's own arguments (`--cases ... --cap N`), the same as the local run's.
    pub plan_args: Vec<String>,
    /// The reference maps folder the plan found, handed to the tasks.
    pub reference_maps: Option<PathBuf>,
    /// `#SBATCH` options from `--partition`, `--cpus-per-task`, `--time`, `--mem`, `--sbatch-arg`.
    pub options: Vec<String>,
    /// Seconds before the time limit that the warning signal comes.
    pub signal_lead_s: u64,
}

/// A job of the submission before it has an id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobSpec {
    /// `pieces`, `case_ii` or `collect`: also its script's file stem.
    pub name: &'static str,
    /// Each array task's piece and whether it only trains; empty for the collect job.
    pub tasks: Vec<(Piece, bool)>,
    /// Jobs of the cluster this one waits for (`afterok`), as ids or [`JobRef`]s.
    pub after: Vec<Dep>,
}

/// A dependency on a job of this submission (by its index in the submission) or one already queued.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dep {
    /// Task `task` of the submission's job `job`, or the whole job.
    Here { job: usize, task: Option<usize> },
    /// A job (or `array_task`) already in the queue from an earlier submission.
    Queued(String),
}

impl JobSpec {
    /// The `sbatch` arguments, dependencies resolved through `ids` (`None`: a placeholder such
    /// as `$PIECES`, for the dry run).
    pub fn sbatch_args(&self, script: &Path, ids: &[Option<String>], specs: &[JobSpec]) -> Vec<String> {
        let mut args = vec!["--parsable".to_owned()];
        if !self.tasks.is_empty() {
            args.push(format!("--array=0-{}", self.tasks.len() - 1));
        }
        if !self.after.is_empty() {
            let deps: Vec<String> = self
                .after
                .iter()
                .map(|d| match d {
                    Dep::Here { job, task } => {
                        let id = ids
                            .get(*job)
                            .cloned()
                            .flatten()
                            .unwrap_or_else(|| format!("${}", specs[*job].name.to_ascii_uppercase()));
                        task.map_or(id.clone(), |t| format!("{id}_{t}"))
                    }
                    Dep::Queued(id) => id.clone(),
                })
                .collect();
            args.push(format!("--dependency=afterok:{}", deps.join(":")));
        }
        args.push(script.display().to_string());
        args
    }

    /// The batch script of this job.
    pub fn script(&self, common: &Common) -> String {
        let log = common.out.join("slurm").join("logs");
        let array = !self.tasks.is_empty();
        let pattern = if array { format!("{}_%A_%a.log", self.name) } else { format!("{}_%j.log", self.name) };
        let mut s = String::from("#!/bin/bash\n");
        let mut directive = |line: String| {
            let _ = writeln!(s, "#SBATCH {line}");
        };
        directive(format!("--job-name=adversar-{}", self.name));
        directive(format!("--output={}", log.join(pattern).display()));
        directive("--open-mode=append".into());
        directive("--requeue".into());
        directive(format!("--signal=B:USR1@{}", common.signal_lead_s));
        directive("--kill-on-invalid-dep=yes".into());
        for option in &common.options {
            directive(option.clone());
        }
        s.push_str(
            "# Written by `adversar reproduce --slurm`; every task runs one piece through the local run's code.\n",
        );
        s.push_str("set -u\n");
        let _ = writeln!(s, "cd {}", quote(&common.workdir.display().to_string()));
        s.push_str("export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n");
        if let Some(dir) = &common.reference_maps {
            let _ = writeln!(s, "export ADVERSAR_REFERENCE_MAPS={}", quote(&dir.display().to_string()));
        }
        let mut command: Vec<String> = vec![quote(&common.exe.display().to_string()), "reproduce".into()];
        command.extend(common.plan_args.iter().map(|a| quote(a)));
        command.push("--out".into());
        command.push(quote(&common.out.display().to_string()));
        command.push("--quiet".into());
        if array {
            let ids: Vec<String> = self.tasks.iter().map(|(p, _)| p.to_string()).collect();
            let only: Vec<&str> = self.tasks.iter().map(|(_, t)| if *t { "1" } else { "0" }).collect();
            let _ = writeln!(s, "pieces=({})", ids.join(" "));
            let _ = writeln!(s, "train_only=({})", only.join(" "));
            s.push_str("piece=\"${pieces[$SLURM_ARRAY_TASK_ID]}\"\n");
            s.push_str("task=\"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"\n");
            s.push_str("flags=()\n[ \"${train_only[$SLURM_ARRAY_TASK_ID]}\" = 1 ] && flags=(--train-only)\n");
            command.push("--piece".into());
            command.push("\"$piece\"".into());
            command.push("\"${flags[@]}\"".into());
        } else {
            let _ = writeln!(s, "piece={COLLECT}");
            s.push_str("task=\"$SLURM_JOB_ID\"\n");
            command.push("--piece".into());
            command.push(COLLECT.into());
        }
        s.push_str(
            "echo \"piece $piece, Slurm task $task on $(hostname), restart ${SLURM_RESTART_COUNT:-0}, $(date -u +%FT%TZ)\"\n",
        );
        let _ = writeln!(s, "{} &", command.join(" "));
        s.push_str(concat!(
            "child=$!\n",
            "# Slurm's warning before the time limit (USR1) and scancel's TERM both reach this shell: pass\n",
            "# them on, so the run checkpoints; only after the warning does the task requeue itself.\n",
            "warned=0\n",
            "trap 'warned=1; kill -TERM \"$child\" 2>/dev/null' USR1\n",
            "trap 'kill -TERM \"$child\" 2>/dev/null' TERM\n",
            "wait \"$child\"\n",
            "while kill -0 \"$child\" 2>/dev/null; do wait \"$child\"; done\n",
            "wait \"$child\"; rc=$?\n",
        ));
        let _ = writeln!(s, "if [ \"$rc\" -eq {INTERRUPTED_EXIT} ] && [ \"$warned\" = 1 ]; then");
        s.push_str(concat!(
            "  echo \"piece $piece: checkpoint written before the time limit; requeueing task $task\"\n",
            "  trap '' TERM\n",
            "  scontrol requeue \"$task\"\n",
            "  exit 0\n",
            "fi\n",
            "echo \"piece $piece: exit status $rc, $(date -u +%FT%TZ)\"\n",
            "exit \"$rc\"\n",
        ));
        s
    }
}

/// The jobs that carry out `pieces` (those not done), given what earlier submissions still have in
/// the queue: `queued(piece, train_only)` is the id of a queued or running task doing that.
/// Case II trains in the pieces array and is evaluated in its own array once it and case IV are
/// trained; the collect job waits for everything, queued before or submitted now.
pub fn jobs(
    pieces: &[Piece],
    trained: &dyn Fn(Piece) -> bool,
    queued: &dyn Fn(Piece, bool) -> Option<String>,
) -> Vec<JobSpec> {
    let mut main = Vec::new();
    let mut evals = Vec::new();
    let mut waited = Vec::new();
    for &piece in pieces {
        let needs_eval_job = piece.needs().is_some();
        if needs_eval_job && !trained(piece) {
            match queued(piece, true) {
                Some(id) => waited.push(id),
                None => main.push((piece, true)),
            }
        }
        match queued(piece, false) {
            Some(id) => waited.push(id),
            None if needs_eval_job => evals.push((piece, false)),
            None => main.push((piece, false)),
        }
    }
    let mut specs = Vec::new();
    let mut collect_after = Vec::new();
    if !main.is_empty() {
        specs.push(JobSpec { name: "pieces", tasks: main.clone(), after: Vec::new() });
        collect_after.push(Dep::Here { job: 0, task: None });
    }
    if !evals.is_empty() {
        let mut after = Vec::new();
        for (piece, _) in &evals {
            let own = (*piece, true);
            let adversary = piece.needs().map(|n| (n, false));
            for (p, train_only) in [Some(own), adversary].into_iter().flatten() {
                if let Some(k) = main.iter().position(|m| *m == (p, train_only)) {
                    after.push(Dep::Here { job: 0, task: Some(k) });
                } else if let Some(id) = queued(p, train_only) {
                    after.push(Dep::Queued(id));
                }
            }
        }
        after.dedup();
        collect_after.push(Dep::Here { job: specs.len(), task: None });
        specs.push(JobSpec { name: "case_ii", tasks: evals, after });
    }
    collect_after.extend(waited.into_iter().map(Dep::Queued));
    specs.push(JobSpec { name: COLLECT, tasks: Vec::new(), after: collect_after });
    specs
}

/// `#SBATCH` options from the command line, checked.
pub fn options(
    partition: Option<&str>,
    cpus_per_task: u32,
    time: Option<&str>,
    mem: Option<&str>,
    extra: &[String],
) -> Result<(Vec<String>, u64)> {
    let mut options = Vec::new();
    if let Some(p) = partition {
        options.push(format!("--partition={p}"));
    }
    options.push(format!("--cpus-per-task={cpus_per_task}"));
    let mut lead = SIGNAL_LEAD_S;
    if let Some(t) = time {
        let seconds = time_seconds(t)?;
        // Slurm looks at time limits about every 30 s, so the warning can come up to that much
        // before it is due; a quarter of a short limit still leaves the run most of its time.
        lead = lead.min(seconds / 4).max(1);
        options.push(format!("--time={t}"));
    }
    if let Some(m) = mem {
        options.push(format!("--mem={m}"));
    }
    for arg in extra {
        if !arg.starts_with('-') || arg.contains('\n') {
            bail!(
                "--sbatch-arg `{arg}`: give one sbatch option per --sbatch-arg, starting with `-` (e.g. --sbatch-arg=--qos=long)"
            );
        }
        options.push(arg.clone());
    }
    Ok((options, lead))
}

/// Seconds of a Slurm time limit: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M` or `D-H:M:S`.
pub fn time_seconds(t: &str) -> Result<u64> {
    let bad = || anyhow::anyhow!("--time `{t}`: expected minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS");
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d.parse::<u64>().map_err(|_| bad())?), r),
        None => (None, t),
    };
    let parts = rest.split(':').map(|p| p.parse::<u64>().map_err(|_| bad())).collect::<Result<Vec<_>>>()?;
    let seconds = match (days, parts.as_slice()) {
        (None, [m]) => m * 60,
        (None, [m, s]) => m * 60 + s,
        (None, [h, m, s]) => h * 3600 + m * 60 + s,
        (Some(d), [h]) => d * 86_400 + h * 3600,
        (Some(d), [h, m]) => d * 86_400 + h * 3600 + m * 60,
        (Some(d), [h, m, s]) => d * 86_400 + h * 3600 + m * 60 + s,
        _ => return Err(bad()),
    };
    if seconds == 0 {
        bail!("--time `{t}`: a time limit of zero leaves no time to train");
    }
    Ok(seconds)
}

/// `s` quoted for bash.
pub fn quote(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_./=,:+@%".contains(&b)) {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
