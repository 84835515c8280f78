//! The dry run's scripts for a small plan (array sizes, dependencies, threads, the requeue), and
//! the submission's plan and records, none of which touch the cluster.

use std::path::PathBuf;

use super::script::{self, Common, Dep};
use super::*;
use crate::reproduce::piece::COLLECT;
use crate::reproduce::plan::{Plan, PlanArgs};

fn plan(seeds: u64, cases: &str) -> Plan {
    plan_with(seeds, cases, None)
}

fn plan_with(seeds: u64, cases: &str, shared: Option<crate::reproduce::plan::SharedGrid>) -> Plan {
    plan_in(seeds, cases, shared, std::path::Path::new("/shared/runs/quick"))
}

fn plan_in(seeds: u64, cases: &str, shared: Option<crate::reproduce::plan::SharedGrid>, out: &std::path::Path) -> Plan {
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
            out,
            cap: 500,
            reference_maps: None,
            shared,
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
fn the_shared_searcher_is_a_piece_per_seed_and_one_for_the_planners_before_collect() {
    let plan = plan_with(2, "iv", Some(crate::reproduce::plan::SharedGrid::Small));
    let ids: Vec<String> = Piece::all(&plan).iter().map(ToString::to_string).collect();
    assert_eq!(
        ids,
        [
            "baselines_seed_0",
            "case_iv_seed_0",
            "general_seed_0",
            "shared_seed_0",
            "baselines_seed_1",
            "case_iv_seed_1",
            "general_seed_1",
            "shared_seed_1",
            "shared_planners"
        ]
    );
    let jobs = dry_scripts(&plan, &common());
    let names: Vec<&str> = jobs.iter().map(|(s, _, _)| s.name).collect();
    assert_eq!(names, ["pieces", "collect"], "nothing waits for another piece");
    let (pieces, text, _) = &jobs[0];
    assert_eq!(pieces.tasks.len(), 9);
    assert!(text.contains("shared_seed_1 shared_planners)"), "{text}");
    let settings = plan.settings();
    assert_eq!(settings.shared_steps, Some(400), "--steps sets the shared searcher's steps too");
    let grid = settings.shared_grid.unwrap();
    assert_eq!((grid.cap, grid.sizes, grid.searchers), (500, vec![16], vec![1, 3]), "the small grid at the plan's cap");
    let recipe = settings.shared_recipe.unwrap();
    assert_eq!(recipe.adversary_kickstart.teacher, "trap");
    assert!(recipe.distribution.trap_aim, "the adversary sees where the trap would go");
}

#[test]
fn a_folder_whose_shared_runs_had_another_recipe_or_none_recorded_is_refused() {
    let out = std::env::temp_dir().join(format!("adversar-recipe-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let plan = plan_in(1, "iv", Some(crate::reproduce::plan::SharedGrid::Small), &out);
    plan.claim_out().unwrap();
    plan.check_out().expect("the same plan is its own");
    let file = out.join("plan.json");
    let mut json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    json["shared_recipe"]["adversary_kickstart"]["teacher"] = "shadow".into();
    std::fs::write(&file, json.to_string()).unwrap();
    let e = plan.check_out().unwrap_err().to_string();
    assert!(e.contains("`shared_recipe`") && e.contains("shadow"), "{e}");
    json.as_object_mut().unwrap().remove("shared_recipe");
    std::fs::write(&file, json.to_string()).unwrap();
    let e = plan.check_out().unwrap_err().to_string();
    assert!(e.contains("before the folder recorded their recipe"), "{e}");
    std::fs::remove_dir_all(&out).unwrap();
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

#[test]
fn a_submission_sends_nothing_when_done_or_queued_and_replaces_a_queued_collect_job() {
    let plan = plan(1, "ii,iv");
    let common = common();
    let folder = plan.folder.clone();
    let all = Piece::all(&plan);
    let plan_with = |pending: Vec<Piece>, queued: &dyn Fn(&str, bool) -> Option<String>, collected| {
        let state = submission::State { pending, trained: &|_| false, queued, collected };
        submission::plan(&state, &folder, &common, &["--pretrained".into(), "/shared/pretrained".into()])
    };
    assert!(matches!(plan_with(Vec::new(), &|_, _| None, true), Decision::Finished));
    // Everything missing is queued, and so is the collect job: nothing new.
    let everything = |_: &str, _: bool| Some("7".to_owned());
    assert!(matches!(plan_with(all.clone(), &everything, false), Decision::AllQueued));
    // Nothing done but results missing: the collect job alone, waiting for nothing.
    let Decision::Send { jobs, replaces } = plan_with(Vec::new(), &|_, _| None, false) else { panic!("sends") };
    assert_eq!((jobs.len(), replaces), (1, None));
    // A queued collect job is replaced; only the collect job's script gets `--pretrained`.
    let collect_queued = |p: &str, _: bool| (p == COLLECT).then(|| "9".to_owned());
    let Decision::Send { jobs, replaces } = plan_with(all, &collect_queued, false) else { panic!("sends") };
    assert_eq!(replaces.as_deref(), Some("9"));
    let names: Vec<&str> = jobs.iter().map(|j| j.spec.name).collect();
    assert_eq!(names, ["pieces", "case_ii", COLLECT]);
    assert_eq!(jobs[2].script, PathBuf::from("/shared/runs/quick/slurm/collect.sh"));
    for job in &jobs {
        assert_eq!(job.text.contains("--pretrained /shared/pretrained"), job.spec.name == COLLECT, "{}", job.text);
    }
}

#[test]
fn a_submitted_job_is_recorded_with_its_tasks_logs_and_dependencies() {
    let plan = plan(1, "ii,iv");
    let specs = script::jobs(&Piece::all(&plan), &|_| false, &|_, _| None);
    let sbatch = specs[1].sbatch_args(&PathBuf::from("case_ii.sh"), &[Some("41".into()), None, None], &specs);
    let record = submission::record(&specs[1], "42", "case_ii.sh".into(), &sbatch, &plan.folder);
    assert_eq!((record.name.as_str(), record.id.as_str()), ("case_ii", "42"));
    assert_eq!(record.after, ["41_2", "41_1"]);
    let task = &record.tasks[0];
    assert_eq!((task.task.as_str(), task.piece.as_str(), task.train_only), ("42_0", "case_ii_seed_0", false));
    assert_eq!(task.log, PathBuf::from("/shared/runs/quick/slurm/logs/case_ii_42_0.log"));
    let collect = submission::record(&specs[2], "43", "collect.sh".into(), &[], &plan.folder);
    assert_eq!((collect.tasks.len(), collect.tasks[0].task.as_str()), (1, "43"));
    assert_eq!(collect.tasks[0].piece, COLLECT);
    assert!(collect.after.is_empty());
}
