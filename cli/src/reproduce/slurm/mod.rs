//! `adversar reproduce --slurm`: the same plan submitted to Slurm as job arrays instead of run
//! here. Each array task runs one piece with `adversar reproduce --piece`; the output folder, its
//! `plan.json` and its result files are the local run's. Job ids and logs go to `slurm/jobs.json`.

mod script;
mod status;
mod submission;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::{Deserialize, Serialize};

pub use script::INTERRUPTED_EXIT;
pub use status::status;

use super::layout::{self, Layout};
use super::piece::Piece;
use super::plan::Plan;
use submission::{Decision, Outgoing};

/// Options of `reproduce --slurm`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// Submit the plan to Slurm (job arrays, a collect job) instead of running it here.
    #[arg(long)]
    pub slurm: bool,
    /// Slurm partition of every job (default: the cluster's default partition).
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// CPUs of each task; the task's learner uses as many threads.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..), requires = "slurm")]
    cpus_per_task: u32,
    /// Time limit of each task (`HH:MM:SS`, or any Slurm time). A task warned before it checkpoints
    /// and requeues itself, so a run longer than the limit resumes where it stopped.
    #[arg(long, value_name = "HH:MM:SS", requires = "slurm")]
    time: Option<String>,
    /// Memory of each task, as sbatch's `--mem` takes it (e.g. `4G`).
    #[arg(long, requires = "slurm")]
    mem: Option<String>,
    /// One more sbatch option for every job (repeatable), e.g. `--sbatch-arg=--qos=long`.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true, requires = "slurm")]
    sbatch_args: Vec<String>,
    /// Write the batch scripts into `--out/slurm/` and print the sbatch commands; submit nothing.
    #[arg(long, requires = "slurm")]
    dry_run: bool,
}

/// `--out/slurm/jobs.json`: every submission's jobs, with the piece and log of each task.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Jobs {
    /// Submissions, oldest first.
    pub submissions: Vec<Submission>,
}

/// One `reproduce --slurm` invocation that submitted jobs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Submission {
    /// Seconds since the Unix epoch at submission.
    pub submitted_unix: u64,
    /// Its jobs in submission order.
    pub jobs: Vec<JobRecord>,
}

/// One submitted job.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JobRecord {
    /// `pieces`, `case_ii` or `collect`.
    pub name: String,
    /// Slurm's job id.
    pub id: String,
    /// The batch script.
    pub script: PathBuf,
    /// What it waited for (`afterok`), as Slurm ids.
    pub after: Vec<String>,
    /// Its tasks: one per array element, or the collect job itself.
    pub tasks: Vec<TaskRecord>,
}

/// One array task (or the collect job).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TaskRecord {
    /// `<job>_<index>` for an array element, the job id for the collect job.
    pub task: String,
    /// The piece it runs.
    pub piece: String,
    /// Whether it only trains (case II, evaluated in the `case_ii` array).
    pub train_only: bool,
    /// Its log file.
    pub log: PathBuf,
    /// Its state when last looked at: `submitted` at submission, then what `--status` saw.
    pub state: String,
}

impl Jobs {
    /// Reads the folder's record, if any.
    pub fn read(folder: &Layout) -> Result<Option<Self>> {
        let path = folder.jobs_file();
        if !path.is_file() {
            return Ok(None);
        }
        layout::read_json(&path)
            .map(Some)
            .with_context(|| format!("{}: not a Slurm job record (move it away to start over)", path.display()))
    }

    /// The newest task that runs `piece` (`collect` for the collect job) with `train_only`.
    pub fn latest(&self, piece: &str, train_only: bool) -> Option<&TaskRecord> {
        self.submissions
            .iter()
            .rev()
            .flat_map(|s| s.jobs.iter().flat_map(|j| j.tasks.iter()))
            .find(|t| t.piece == piece && t.train_only == train_only)
    }
}

/// Submits what `plan` still needs (or, with `--dry-run`, writes the scripts and prints the
/// commands). `plan_args` are the plan's own options, `collect_args` what only the collect job adds.
pub fn submit(plan: &Plan, args: &SlurmArgs, plan_args: Vec<String>, collect_args: Vec<String>) -> Result<()> {
    let folder = plan.folder.absolute()?;
    let out = folder.out();
    let exe = std::env::current_exe().context("cannot find the adversar binary to run in the tasks")?;
    let workdir = std::env::current_dir().context("cannot read the working directory")?;
    if !args.dry_run {
        which("sbatch")?;
        check_reachable(&[("--out", out), ("the adversar binary", &exe), ("the working directory", &workdir)], args)?;
    }
    let (options, signal_lead_s) = script::options(
        args.partition.as_deref(),
        args.cpus_per_task,
        args.time.as_deref(),
        args.mem.as_deref(),
        &args.sbatch_args,
    )?;
    let mut record = Jobs::read(&folder)?.unwrap_or_default();
    let queue = if args.dry_run { HashMap::new() } else { status::squeue()? };
    let queued = |piece: &str, train_only: bool| {
        record.latest(piece, train_only).filter(|t| queue.contains_key(&t.task)).map(|t| t.task.clone())
    };
    let state = submission::State {
        pending: Piece::all(plan).into_iter().filter(|p| !p.is_done(&folder)).collect(),
        trained: &|p| p.is_trained(&folder),
        queued: &queued,
        collected: folder.results_json().is_file(),
    };
    let common = script::Common {
        exe,
        workdir,
        out: out.to_owned(),
        plan_args,
        reference_maps: plan.reference_maps.as_deref().map(std::path::absolute).transpose()?,
        options,
        signal_lead_s,
    };
    let (outgoing, replaces) = match submission::plan(&state, &folder, &common, &collect_args) {
        Decision::Finished => {
            println!("every piece of {} is done and its results are written; nothing to submit", out.display());
            return Ok(());
        }
        Decision::AllQueued => {
            println!("nothing new to submit: every missing piece, and the collect job, is already in the queue");
            return Ok(());
        }
        Decision::Send { jobs, replaces } => (jobs, replaces),
    };
    let jobs = send(&folder, &outgoing, args.dry_run)?;
    if args.dry_run {
        println!("dry run: the scripts are in {}; nothing was submitted", folder.slurm_dir().display());
        return Ok(());
    }
    if let Some(old) = replaces {
        // The new collect job waits for everything; the old one would run before the new pieces.
        let _ = Command::new("scancel").arg(&old).status();
    }
    let submitted_unix = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    record.submissions.push(Submission { submitted_unix, jobs });
    layout::write_json(&folder.jobs_file(), &record)?;
    println!("follow it with: adversar reproduce --status --out {}", out.display());
    Ok(())
}

/// Writes the batch scripts of `outgoing` and submits them in order, each waiting for the ids of
/// those before it; with `dry_run`, prints the `sbatch` lines instead. Returns the records.
fn send(folder: &Layout, outgoing: &[Outgoing], dry_run: bool) -> Result<Vec<JobRecord>> {
    layout::create_dir(&folder.logs_dir())?;
    let specs: Vec<script::JobSpec> = outgoing.iter().map(|o| o.spec.clone()).collect();
    let mut ids: Vec<Option<String>> = vec![None; specs.len()];
    let mut jobs = Vec::new();
    for (k, job) in outgoing.iter().enumerate() {
        layout::write_text(&job.script, &job.text)?;
        let sbatch = job.spec.sbatch_args(&job.script, &ids, &specs);
        if dry_run {
            let shown: Vec<String> = sbatch.iter().map(|a| script::quote(a)).collect();
            println!("{}=$(sbatch {})", job.spec.name.to_ascii_uppercase(), shown.join(" "));
            continue;
        }
        let id = run_sbatch(job.spec.name, &sbatch)?;
        let record = submission::record(&job.spec, &id, job.script.clone(), &sbatch, folder);
        println!("submitted {} as job {id}: {} task(s)", job.spec.name, record.tasks.len());
        jobs.push(record);
        ids[k] = Some(id);
    }
    Ok(jobs)
}

/// Runs `sbatch`, returning the job id it printed.
fn run_sbatch(name: &str, args: &[String]) -> Result<String> {
    let output = Command::new("sbatch").args(args).output().context("cannot run sbatch")?;
    if !output.status.success() {
        bail!("sbatch rejected the {name} job ({}): {}", output.status, String::from_utf8_lossy(&output.stderr).trim());
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let id = text.trim().split(';').next().unwrap_or_default().to_owned();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        bail!("sbatch accepted the {name} job but printed no job id: `{}`", text.trim());
    }
    Ok(id)
}

/// Fails with a plain message when the Slurm command `name` is not on `PATH`.
pub fn which(name: &str) -> Result<()> {
    let found =
        std::env::var_os("PATH").is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join(name).is_file()));
    if !found {
        bail!(
            "{name} not found on PATH: --slurm submits through Slurm's {name}, so run it on a machine of the \
             cluster (a login node), or drop --slurm to run here; --dry-run writes the scripts without it"
        );
    }
    Ok(())
}

/// Node-local folders that no other node sees.
const LOCAL_ROOTS: [&str; 4] = ["/tmp", "/var/tmp", "/dev/shm", "/run"];

/// Every task must reach the output folder, the binary and the working directory at the same
/// paths: fine on a one-node cluster that is this machine, otherwise refused on node-local storage.
fn check_reachable(paths: &[(&str, &Path)], args: &SlurmArgs) -> Result<()> {
    let mut sinfo = Command::new("sinfo");
    sinfo.args(["-h", "-N", "-o", "%N"]);
    if let Some(p) = &args.partition {
        sinfo.args(["-p", p]);
    }
    let nodes = sinfo.output().context("cannot run sinfo")?;
    if !nodes.status.success() {
        bail!("sinfo failed ({}): {}", nodes.status, String::from_utf8_lossy(&nodes.stderr).trim());
    }
    let mut names: Vec<String> = String::from_utf8_lossy(&nodes.stdout).lines().map(|l| l.trim().to_owned()).collect();
    names.sort();
    names.dedup();
    if names.is_empty() {
        bail!("the partition {} has no nodes", args.partition.as_deref().unwrap_or("(default)"));
    }
    if names.len() == 1 && short_hostname().is_some_and(|h| h == names[0]) {
        return Ok(());
    }
    let mounts = std::fs::read_to_string("/proc/mounts").unwrap_or_default();
    for (what, path) in paths {
        let on_tmpfs = mount_type(&mounts, path).is_some_and(|t| t == "tmpfs");
        if on_tmpfs || LOCAL_ROOTS.iter().any(|r| path.starts_with(r)) {
            bail!(
                "{what} {} is on this machine's local storage, which the {} nodes of the cluster cannot reach: \
                 it must be on a shared filesystem that every node mounts at the same path (a home or project folder)",
                path.display(),
                names.len()
            );
        }
    }
    Ok(())
}

fn short_hostname() -> Option<String> {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname").ok()?;
    Some(name.trim().split('.').next()?.to_owned())
}

/// The filesystem type of the longest mount point above `path` in `/proc/mounts`.
fn mount_type(mounts: &str, path: &Path) -> Option<String> {
    mounts
        .lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            let (_dev, point, kind) = (f.next()?, f.next()?, f.next()?);
            path.starts_with(point).then(|| (point.len(), kind.to_owned()))
        })
        .max_by_key(|(len, _)| *len)
        .map(|(_, kind)| kind)
}

/// The batch scripts of `plan` for a dry run, in submission order: what the unit tests read.
#[cfg(test)]
fn dry_scripts(plan: &Plan, common: &script::Common) -> Vec<(script::JobSpec, String, Vec<String>)> {
    let state =
        submission::State { pending: Piece::all(plan), trained: &|_| false, queued: &|_, _| None, collected: false };
    let Decision::Send { jobs, .. } = submission::plan(&state, &plan.folder, common, &[]) else {
        panic!("a plan with nothing done sends its jobs")
    };
    let specs: Vec<script::JobSpec> = jobs.iter().map(|o| o.spec.clone()).collect();
    let ids = vec![None; specs.len()];
    jobs.into_iter()
        .map(|o| {
            let args = o.spec.sbatch_args(&o.script, &ids, &specs);
            (o.spec, o.text, args)
        })
        .collect()
}

#[cfg(test)]
mod tests;
