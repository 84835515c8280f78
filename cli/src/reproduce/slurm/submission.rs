//! Planning a submission, without touching the cluster or the disk: whether anything is to be
//! sent, which jobs with which batch scripts (from [`script::jobs`]), which queued collect job the
//! new one replaces, and, once `sbatch` gave a job its id, the record `jobs.json` keeps of it.

use std::path::PathBuf;

use super::super::layout::Layout;
use super::super::piece::{COLLECT, Piece};
use super::script::{self, Common, JobSpec};
use super::{JobRecord, TaskRecord};

/// What the folder and the queue say, as a submission sees them.
pub struct State<'a> {
    /// The plan's pieces that are not done, in plan order.
    pub pending: Vec<Piece>,
    /// True when a piece's policy is trained.
    pub trained: &'a dyn Fn(Piece) -> bool,
    /// The queued or running task doing `(piece id or collect, train_only)`, if any.
    pub queued: &'a dyn Fn(&str, bool) -> Option<String>,
    /// True when `results.json` is written.
    pub collected: bool,
}

/// One job to send: what it runs and its batch script.
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// The job.
    pub spec: JobSpec,
    /// Where its batch script goes.
    pub script: PathBuf,
    /// The batch script.
    pub text: String,
}

/// What a submission does.
#[derive(Debug)]
pub enum Decision {
    /// Every piece is done and its results are written.
    Finished,
    /// Every missing piece, and the collect job, is already in the queue.
    AllQueued,
    /// Send these jobs, in order; then cancel the collect job `replaces`, which would run before
    /// the new pieces (the new collect job waits for everything).
    Send {
        /// The jobs.
        jobs: Vec<Outgoing>,
        /// The queued collect job of an earlier submission.
        replaces: Option<String>,
    },
}

/// Decides the submission of `state`: `common` is what every batch script shares and
/// `collect_args` what only the collect job adds.
pub fn plan(state: &State<'_>, folder: &Layout, common: &Common, collect_args: &[String]) -> Decision {
    if state.pending.is_empty() && state.collected {
        return Decision::Finished;
    }
    let replaces = (state.queued)(COLLECT, false);
    let specs = script::jobs(&state.pending, state.trained, &|p, t| (state.queued)(&p.to_string(), t));
    if specs.len() == 1 && replaces.is_some() {
        return Decision::AllQueued;
    }
    let jobs = specs
        .into_iter()
        .map(|spec| {
            let mut common = common.clone();
            if spec.name == COLLECT {
                common.plan_args.extend(collect_args.iter().cloned());
            }
            Outgoing { script: folder.script(spec.name), text: spec.script(&common), spec }
        })
        .collect();
    Decision::Send { jobs, replaces }
}

/// The record of job `spec`, submitted with `sbatch` as `id`: its tasks (one per array element,
/// or the collect job itself), their logs, and what it waits for.
pub fn record(spec: &JobSpec, id: &str, script: PathBuf, sbatch: &[String], folder: &Layout) -> JobRecord {
    let logs = folder.logs_dir();
    let tasks = if spec.tasks.is_empty() {
        vec![TaskRecord {
            task: id.to_owned(),
            piece: COLLECT.into(),
            train_only: false,
            log: logs.join(format!("{}_{id}.log", spec.name)),
            state: "submitted".into(),
        }]
    } else {
        spec.tasks
            .iter()
            .enumerate()
            .map(|(t, (piece, train_only))| TaskRecord {
                task: format!("{id}_{t}"),
                piece: piece.to_string(),
                train_only: *train_only,
                log: logs.join(format!("{}_{id}_{t}.log", spec.name)),
                state: "submitted".into(),
            })
            .collect()
    };
    let after = sbatch
        .iter()
        .find_map(|a| a.strip_prefix("--dependency=afterok:"))
        .map(|d| d.split(':').map(str::to_owned).collect())
        .unwrap_or_default();
    JobRecord { name: spec.name.into(), id: id.to_owned(), script, after, tasks }
}
