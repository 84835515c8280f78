//! The dry run's scripts for a small plan: array sizes, dependencies, threads and the requeue.

use std::path::PathBuf;

use super::script::{self, Common, Dep};
use super::*;
use crate::reproduce::plan::{Plan, PlanArgs};

fn plan(seeds: u64, cases: &str) -> Plan {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let cases = cases.split(',').map(|c| adversar::train::Case::parse(c).unwrap()).collect();
    Plan::new(
        &PlanArgs {
            cases,
            seeds,
            preset: adversar::train::Preset::Quick,
            steps: Some(400),
            observation: adversar::ObsMode::Reference,
            maps_from: None,
            general: true,
            out: std::path::Path::new("/shared/runs/quick"),
            cap: 500,
            reference_maps: None,
        },
        &repo,
    )
    .unwrap()
}

fn common() -> Common {
    let (options, signal_lead_s) = script::options(Some("cpu"), 4, Some("01:00:00"), Some("4G"), &[]).unwrap();
    Common {
        exe: "/shared/bin/adversar".into(),
        workdir: "/shared/adversar".into(),
        out: "/shared/runs/quick".into(),
        plan_args: vec!["--cases".into(), "i,ii,iii,iv".into(), "--seeds".into(), "2".into()],
        reference_maps: None,
        options,
        signal_lead_s,
    }
}

#[test]
fn the_dry_run_submits_one_array_of_pieces_then_case_ii_then_collect() {
    let plan = plan(2, "i,ii,iii,iv");
    let jobs = dry_scripts(&plan, &common());
    let names: Vec<&str> = jobs.iter().map(|(s, _, _)| s.name).collect();
    assert_eq!(names, ["pieces", "case_ii", "collect"]);

    // Per seed: baselines, case IV, I, II (train only), III, general = 6 tasks; 2 seeds.
    let (pieces, text, args) = &jobs[0];
    assert_eq!(pieces.tasks.len(), 12);
    assert!(args.contains(&"--array=0-11".to_owned()), "{args:?}");
    assert!(!args.iter().any(|a| a.starts_with("--dependency")), "the pieces wait for nothing: {args:?}");
    assert!(text.contains("pieces=(baselines_seed_0 case_iv_seed_0 case_i_seed_0 case_ii_seed_0 case_iii_seed_0"));
    assert!(text.contains("train_only=(0 0 0 1 0 0 0 0 0 1 0 0)"), "{text}");
    for line in [
        "#SBATCH --array",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --partition=cpu",
        "#SBATCH --time=01:00:00",
        "#SBATCH --mem=4G",
        "#SBATCH --signal=B:USR1@120",
        "trap 'warned=1; kill -TERM \"$child\" 2>/dev/null' USR1",
        "#SBATCH --requeue",
        "#SBATCH --output=/shared/runs/quick/slurm/logs/pieces_%A_%a.log",
        "export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"",
        "cd /shared/adversar",
        "/shared/bin/adversar reproduce --cases i,ii,iii,iv --seeds 2 --out /shared/runs/quick --quiet --piece \"$piece\"",
        "scontrol requeue \"$task\"",
    ] {
        let wanted = !line.starts_with("#SBATCH --array");
        assert_eq!(text.contains(line), wanted, "{line}:\n{text}");
    }
    assert!(text.contains(&format!("if [ \"$rc\" -eq {INTERRUPTED_EXIT} ] && [ \"$warned\" = 1 ]")));

    // Case II's evaluations wait for their own training and case IV's whole piece, task by task.
    let (case_ii, text, args) = &jobs[1];
    assert_eq!(case_ii.tasks.len(), 2);
    assert!(case_ii.tasks.iter().all(|(_, train_only)| !train_only));
    assert!(args.contains(&"--array=0-1".to_owned()), "{args:?}");
    assert!(args.contains(&"--dependency=afterok:$PIECES_3:$PIECES_1:$PIECES_9:$PIECES_7".to_owned()), "{args:?}");
    assert!(text.contains("pieces=(case_ii_seed_0 case_ii_seed_1)") && text.contains("train_only=(0 0)"));

    let (_, text, args) = &jobs[2];
    assert!(args.contains(&"--dependency=afterok:$PIECES:$CASE_II".to_owned()), "{args:?}");
    assert!(!args.iter().any(|a| a.starts_with("--array")));
    assert!(text.contains("--piece collect") && text.contains("collect_%j.log"));
}

#[test]
fn a_resubmission_sends_only_what_is_missing_and_waits_for_what_is_queued() {
    let plan = plan(1, "ii,iv");
    let all = Piece::all(&plan);
    let iv = Piece::parse("case_iv_seed_0").unwrap();
    let ii = Piece::parse("case_ii_seed_0").unwrap();
    // Baselines done; case IV still running from the first submission; case II trained.
    let pending: Vec<Piece> = all.into_iter().filter(|p| !matches!(p, Piece::Baselines(_))).collect();
    let specs = script::jobs(&pending, &|p| p == ii, &|p, t| (p == iv && !t).then(|| "41_1".to_owned()));
    assert_eq!(specs[0].tasks, [(Piece::General(0), false)]);
    assert_eq!(specs[1].tasks, [(ii, false)]);
    assert_eq!(specs[1].after, [Dep::Queued("41_1".into())]);
    assert_eq!(
        specs[2].after,
        [Dep::Here { job: 0, task: None }, Dep::Here { job: 1, task: None }, Dep::Queued("41_1".into())]
    );
}

#[test]
fn time_limits_and_options_are_checked_in_plain_words() {
    assert_eq!(script::time_seconds("90").unwrap(), 5400);
    assert_eq!(script::time_seconds("1:30").unwrap(), 90);
    assert_eq!(script::time_seconds("02:00:00").unwrap(), 7200);
    assert_eq!(script::time_seconds("1-12").unwrap(), 129_600);
    assert_eq!(script::time_seconds("1-00:00:10").unwrap(), 86_410);
    for bad in ["", "1h", "1:2:3:4", "a-1", "0"] {
        let msg = script::time_seconds(bad).unwrap_err().to_string();
        assert!(msg.contains("--time"), "{bad}: {msg}");
    }
    // A two-minute limit is warned 30 s before it, not 120 s (which would be when it starts).
    let (_, lead) = script::options(None, 1, Some("2"), None, &[]).unwrap();
    assert_eq!(lead, 30);
    let msg = script::options(None, 1, None, None, &["qos=long".into()]).unwrap_err().to_string();
    assert!(msg.contains("--sbatch-arg") && msg.contains("qos=long"), "{msg}");
    assert_eq!(script::quote("it's here"), "'it'\\''s here'");
    assert_eq!(script::quote("/a/b-c_d.e"), "/a/b-c_d.e");
}
