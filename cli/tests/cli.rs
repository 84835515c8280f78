//! End-to-end tests of the `adversar` binary: exit codes, messages that name the place, JSON.

use std::path::PathBuf;
use std::process::Command;

fn adversar() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_adversar"));
    cmd.current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."));
    cmd
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("adversar-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn map_check_reports_every_bad_cell_with_file_row_and_column() {
    let bad = scratch("bad.txt", "#####\n#1x1#\n#  #\n#####\n");
    let out = adversar().args(["map", "check", "maps/map_a.txt"]).arg(&bad).output().unwrap();
    assert!(!out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("ok  maps/map_a.txt"), "{text}");
    assert!(text.contains("bad.txt: row 1, column 2: unknown character 'x'"), "{text}");
    assert!(text.contains("row 1, column 3: agent 1 appears twice"), "{text}");
    assert!(text.contains("row 2, column 4: ragged row"), "{text}");
    assert!(text.contains("1 of 2 maps valid"), "{text}");
}

#[test]
fn eval_json_has_every_policy_and_the_oracle_is_a_lower_bound() {
    let out = adversar()
        .args(["eval", "--scenario", "maps/map_a.txt", "--adversaries", "1", "--envs", "4", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let reports = reports.as_array().unwrap();
    let names: Vec<&str> = reports.iter().map(|r| r["cooperative"].as_str().unwrap()).collect();
    assert_eq!(names, ["random", "nearest", "frontier"]);
    for r in reports {
        let who = &r["cooperative"];
        let flows = r["flow_times"].as_array().unwrap();
        let oracle = r["oracle"].as_array().unwrap();
        assert_eq!((flows.len(), oracle.len()), (4, 4), "{who}");
        // Seeded, and at the paper's cap of 18000 steps every policy finishes every instantiation
        // on Map A (random, the slowest, in under 3000), so each one has a flow time to bound.
        for (k, (f, o)) in flows.iter().zip(oracle).enumerate() {
            let f = f.as_u64().unwrap_or_else(|| panic!("{who}: instantiation {k} did not finish"));
            let o = o.as_u64().unwrap_or_else(|| panic!("{who}: instantiation {k} has no oracle bound"));
            assert!(o >= 1 && o <= f, "oracle {o} above flow time {f} for {who}");
        }
    }
}

#[test]
fn bad_flags_and_files_get_clear_errors() {
    let out = adversar().args(["eval", "--scenario", "maps/nope.txt"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read map maps/nope.txt"));
    let out = adversar().args(["eval", "--scenario", "maps/map_a.txt", "--policy", "genius"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--policy: `genius` is neither"));
    let scenario = scratch("s.toml", "roles = [\"cooperative\"]\nmap = \"x.txt\"\n[env]\nreward = \"baseline\"\n");
    let out = adversar().arg("eval").arg("--scenario").arg(&scenario).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // Every missing `[env]` field takes the paper's value; the missing map file is named.
    assert!(err.contains("cannot read map") && err.contains("x.txt"), "{err}");
}

#[test]
fn every_shipped_scenario_evaluates() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    paths.sort();
    let names: Vec<String> = paths.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    // The examples `scenario.rs` documents; a new one is added here, so none goes unevaluated.
    assert_eq!(
        names,
        [
            "corridor_local.json",
            "map_a_shadow.toml",
            "training_room_coverage.toml",
            "training_room_coverage_local.toml"
        ]
    );
    for path in &paths {
        let out = adversar()
            .args(["eval", "--policy", "nearest", "--envs", "2", "--cap", "2000", "--json", "--scenario"])
            .arg(path)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
        let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let reports = reports.as_array().unwrap_or_else(|| panic!("{}: no reports", path.display()));
        assert_eq!(reports.len(), 1, "{}: one report for the one policy", path.display());
        assert_eq!(reports[0]["cooperative"], "nearest", "{}", path.display());
        // Nearest-unvisited finishes each of these small scenarios well within the cap.
        let flows = reports[0]["flow_times"].as_array().unwrap();
        assert_eq!(flows.len(), 2, "{}", path.display());
        assert!(flows.iter().all(|f| f.as_u64().is_some_and(|f| f >= 1)), "{}: {flows:?}", path.display());
    }
}

#[test]
fn eval_plays_every_pretrained_policy_on_a_plain_map_file() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut seen = 0;
    for entry in std::fs::read_dir(root.join("pretrained")).unwrap() {
        let dir = entry.unwrap().path();
        if !dir.join("manifest.json").is_file() {
            continue;
        }
        // No --adversaries and no observation: both come from the policy's manifest.
        let spec = format!("{},nearest", dir.display());
        let out = adversar()
            .args(["eval", "--scenario", "maps/map_a.txt", "--envs", "2", "--cap", "400", "--policy", &spec, "--json"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}: {}", dir.display(), String::from_utf8_lossy(&out.stderr));
        let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let reports = reports.as_array().unwrap();
        let names: Vec<&str> = reports.iter().map(|r| r["cooperative"].as_str().unwrap()).collect();
        assert_eq!(names, [dir.display().to_string().as_str(), "nearest"]);
        assert_eq!(reports[0]["oracle"], reports[1]["oracle"], "{}: the same instantiations for both", dir.display());
        for r in reports {
            let flows = r["flow_times"].as_array().unwrap();
            assert_eq!(flows.len(), 2);
            assert!(
                flows.iter().all(|f| f.is_null() || f.as_u64().is_some_and(|f| (1..=400).contains(&f))),
                "{flows:?}"
            );
            assert_eq!(r["successes"].as_u64().unwrap() as usize, flows.iter().filter(|f| !f.is_null()).count());
        }
        seen += 1;
    }
    assert!(seen >= 5, "expected the shipped policies in pretrained/, found {seen}");
}

#[test]
fn a_learned_adversary_plays_every_row_with_its_own_observation() {
    let out = adversar()
        .args(["eval", "--scenario", "maps/map_a.txt", "--envs", "2", "--cap", "400"])
        .args(["--policy", "pretrained/general,nearest", "--adversary", "learned"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("note: roles from pretrained/general's manifest"), "{text}");
    assert!(text.contains("observation of pretrained/general's adversary"), "{text}");
}

#[test]
fn a_minimal_scenario_file_takes_the_paper_settings() {
    // Only the map and the roles: every `[env]` field is the paper's.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let map = root.join("maps/map_a.txt");
    let text =
        format!("map = {:?}\nroles = [\"cooperative\", \"cooperative\", \"adversary\"]\n", map.display().to_string());
    let scenario = scratch("minimal.toml", &text);
    let out = adversar()
        .args(["eval", "--policy", "nearest", "--envs", "2", "--cap", "2000", "--json", "--scenario"])
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(reports[0]["adversary"], "shadow");
    assert_eq!(reports[0]["flow_times"].as_array().unwrap().len(), 2);
}

#[test]
fn eval_records_an_instantiation_and_draws_it() {
    let svg = std::env::temp_dir().join(format!("adversar-cli-test-{}-figure.svg", std::process::id()));
    let out = adversar()
        .args(["eval", "--scenario", "maps/map_a.txt", "--adversaries", "1", "--envs", "3", "--cap", "400"])
        .args(["--policy", "nearest,frontier", "--record", "2", "--json", "--figure"])
        .arg(&svg)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let trajectory = &reports[1]["trajectory"];
    assert_eq!(trajectory["env"], 2);
    assert_eq!(trajectory["positions"][0].as_array().unwrap().len(), 3, "every agent's cell at the start");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("<svg") && text.contains("frontier vs shadow, instantiation 2"),
        "{}",
        &text[..200.min(text.len())]
    );
    let out =
        adversar().args(["eval", "--scenario", "maps/map_a.txt", "--envs", "3", "--record", "3"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--record 3: there are only 3 instantiations"));
}

#[test]
fn a_recorded_trajectory_replays_and_a_tampered_one_is_named() {
    let file = std::env::temp_dir().join(format!("adversar-cli-test-{}-trajectory.json", std::process::id()));
    let out = adversar()
        .args(["eval", "--scenario", "maps/map_a.txt", "--adversaries", "1", "--envs", "3", "--cap", "2000"])
        .args(["--policy", "pretrained/general,nearest", "--record", "1", "--json", "--trajectory"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reports: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let flow = reports[0]["flow_times"][1].clone();
    let written: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(written["format"], "adversar-trajectory/1");
    assert_eq!(written["flow_time"], flow, "the file's flow time is the evaluation's");
    assert_eq!(written["actions"].as_array().unwrap().len() + 1, written["positions"].as_array().unwrap().len());
    let replay = adversar().args(["replay", "--every", "50"]).arg(&file).output().unwrap();
    let text = String::from_utf8_lossy(&replay.stdout);
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    assert!(text.contains(&format!("flow time {flow}, as recorded")) && text.contains("step 50 of"), "{text}");
    // One agent moved by hand at step 5: the replay names the step and the agent.
    let mut tampered = written.clone();
    tampered["positions"][5][0] = serde_json::json!([1, 1]);
    std::fs::write(&file, tampered.to_string()).unwrap();
    let bad = adversar().args(["replay", "--quiet"]).arg(&file).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("trajectory field `positions[5][0]`: agent 1"), "{err}");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn bench_env_times_a_peer_in_the_same_run_and_says_when_there_is_none() {
    let out = adversar()
        .args(["bench", "env", "--steps", "2000", "--json", "--peer", r#"echo '{"steps_per_s": 1000}'"#])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ours = doc["results"][0]["steps_per_s"].as_f64().unwrap();
    assert_eq!(doc["results"][0]["observation"], "reference");
    assert_eq!(doc["peer_measured"], true);
    let ratio = doc["peers"][0]["ours_over_peer"].as_f64().unwrap();
    assert!((ratio - ours / 1000.0).abs() < 1e-9 * ratio, "{doc}");
    let modes: Vec<&str> =
        doc["results"].as_array().unwrap().iter().map(|r| r["observation"].as_str().unwrap()).collect();
    assert_eq!(modes, ["reference", "local", "memory", "channels"]);
    let searches = doc["breadth_first_search"].as_array().unwrap();
    assert_eq!(searches.len(), 2, "Map A and a generated 32x32 map: {doc}");
    assert!(searches.iter().all(|s| s["speedup"].as_f64().unwrap() > 0.0));

    let out = adversar().args(["bench", "env", "--steps", "2000"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("no peer measured"), "{text}");
    let out = adversar().args(["bench", "env", "--steps", "2000", "--peer", "echo '{}'"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("without a positive number `steps_per_s`"), "{err}");
}

#[test]
fn comms_trains_a_team_and_writes_a_row_per_radius_adversary_and_team_and_names_a_bad_radius() {
    let out = std::env::temp_dir().join(format!("adversar-cli-comms-{}", std::process::id()));
    let run = adversar()
        .args(["comms", "--maps", "1", "--seeds", "1", "--envs", "2", "--cap", "400", "--radii", "0,unlimited"])
        .args(["--train-steps", "400", "--train-radius", "2", "--quiet"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("comms.json")).unwrap()).unwrap();
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 4 * 5, "2 radii x 4 adversaries x (shipped team + team trained here + 3 planners)");
    assert_eq!(doc["trained"]["radius"], 2);
    let trained = out.join("trained/seed-0");
    assert!(trained.join("policy.safetensors").is_file() && trained.join("manifest.json").is_file());
    for r in rows {
        assert_eq!(r["played"], 2);
        assert!(r["mean_per_seed"][0].as_f64().unwrap() >= r["oracle_per_seed"][0].as_f64().unwrap(), "{r}");
    }
    let table = std::fs::read_to_string(out.join("COMMS.md")).unwrap();
    assert!(table.contains("| unlimited | falsifying | nearest-trusting |"), "{table}");
    assert!(table.contains("| 0 | learned falsifying | trained r2 falsified |"), "{table}");
    assert!(std::fs::read_to_string(out.join("comms.svg")).unwrap().contains("communication radius"));

    let bad = adversar().args(["comms", "--radii", "2,far"]).output().unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("`far` is neither"), "{err}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_shared_searcher_trains_plays_any_team_and_is_tabled_beside_the_planners() {
    let dir = std::env::temp_dir().join(format!("adversar-cli-shared-{}", std::process::id()));
    let policy = dir.join("policy");
    let out = adversar()
        .args(["shared", "train", "--steps", "400", "--envs", "2", "--seed", "3", "--quiet", "--out"])
        .arg(&policy)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!policy.join("checkpoint").exists(), "a finished run keeps no checkpoint");
    let resume = adversar().args(["shared", "train", "--resume", "--quiet", "--out"]).arg(&policy).output().unwrap();
    assert!(!resume.status.success());
    assert!(String::from_utf8_lossy(&resume.stderr).contains("--resume: no checkpoint in"), "{resume:?}");
    // The map has three start digits; the shared policy plays the map's team as drawn, one
    // adversary included, and its own adversary too.
    let eval = adversar()
        .args(["eval", "--scenario", "maps/map_a.txt", "--adversaries", "1", "--envs", "2", "--cap", "400", "--json"])
        .args(["--adversary", "learned", "--policy"])
        .arg(&policy)
        .output()
        .unwrap();
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
    let reports: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert_eq!(reports[0]["flow_times"].as_array().unwrap().len(), 2);
    let table = dir.join("table");
    let missing = dir.join("no-reference-maps-here");
    let out = adversar()
        .args(["shared", "evaluate", "--maps", "1", "--sizes", "12", "--searchers", "3", "--instantiations", "1"])
        .args(["--cap", "300", "--policy"])
        .arg(&policy)
        .arg("--out")
        .arg(&table)
        .arg("--reference-maps")
        .arg(&missing)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reference set left out"));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(table.join("results.json")).unwrap()).unwrap();
    // Four families at one size, one map each, one team size, seven oppositions.
    assert_eq!(results["cells"].as_array().unwrap().len(), 4 * 7);
    let rows = results["rows"].as_array().unwrap();
    for who in ["shared", "nearest", "nearest-trusting", "frontier", "lure"] {
        assert!(rows.iter().filter(|r| r["searcher"] == who).count() >= 4 * 7, "{who}");
    }
    // The learned adversary's cells count its moves and those shadow would have made too.
    let cells = results["cells"].as_array().unwrap();
    for r in rows {
        let learned = cells[r["cell"].as_u64().unwrap() as usize]["opposition"] == "learned";
        let moves = &r["adversary_moves"];
        assert_eq!(learned, moves.is_array(), "{r}");
        if learned {
            assert!(moves[0].as_u64().unwrap() >= moves[1].as_u64().unwrap() && moves[0].as_u64().unwrap() > 0, "{r}");
        }
    }
    // RESULTS.md is made from results.json: a row for every set and team size the cells hold,
    // and the learned adversary's share of shadow's moves summed from the rows.
    let md = std::fs::read_to_string(table.join("RESULTS.md")).unwrap();
    let mut groups: Vec<String> = cells.iter().map(|c| format!("| {} |", c["set"].as_str().unwrap())).collect();
    groups.extend(cells.iter().map(|c| format!("| {} searchers |", c["searchers"])));
    for group in &groups {
        assert!(md.lines().any(|l| l.starts_with(group.as_str())), "no row {group} in\n{md}");
    }
    let [all, shadow] = rows.iter().filter(|r| r["adversary_moves"].is_array()).fold([0, 0], |[a, s], r| {
        let moves = &r["adversary_moves"];
        [a + moves[0].as_u64().unwrap(), s + moves[1].as_u64().unwrap()]
    });
    let share = format!("{:.1}% of its {all} moves", 100.0 * shadow as f64 / all as f64);
    assert!(md.contains(&share), "the adversary's share {share} is not in\n{md}");
    // `--families` keeps the named families' sets alone; an unknown family is named.
    let rooms = dir.join("rooms");
    let only = |families: &str| {
        adversar()
            .args(["shared", "evaluate", "--maps", "1", "--sizes", "12", "--searchers", "1", "--instantiations", "1"])
            .args(["--cap", "300", "--families", families, "--policy"])
            .arg(&policy)
            .arg("--out")
            .arg(&rooms)
            .arg("--reference-maps")
            .arg(&missing)
            .output()
            .unwrap()
    };
    let out = only("rooms");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rooms.join("results.json")).unwrap()).unwrap();
    let cells = results["cells"].as_array().unwrap();
    assert!(cells.len() == 7 && cells.iter().all(|c| c["set"] == "rooms-12"), "{cells:?}");
    let out = only("rooms,lakes");
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("unknown map family `lakes`"));
    let refused = adversar()
        .args(["shared", "evaluate", "--policy", "pretrained/general", "--out"])
        .arg(&table)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not a shared policy"));
}

#[test]
fn shared_train_refuses_a_negative_entropy_coefficient_before_training() {
    let out = std::env::temp_dir().join(format!("adversar-cli-test-{}-alpha", std::process::id()));
    let run = adversar()
        .args(["shared", "train", "--steps", "100", "--alpha", "-0.5", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && err.contains("config `alpha`: must be zero or positive, got -0.5"), "{err}");
    assert!(!out.join("policy.safetensors").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn shared_train_refuses_a_teacher_that_is_not_of_its_side_before_training() {
    let out = std::env::temp_dir().join(format!("adversar-cli-test-{}-teacher", std::process::id()));
    for (flags, says) in [
        (&["--teacher", "shadow"][..], "unknown teacher \"shadow\"; one of frontier, lure, nearest, nearest-trusting"),
        (&["--teacher", "frontier", "--imitation", "-1"][..], "imitation weight"),
        (&["--adversary-teacher", "frontier"][..], "unknown teacher \"frontier\"; one of shadow"),
    ] {
        let run = adversar()
            .args(["shared", "train", "--steps", "100", "--quiet"])
            .args(flags)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && err.contains(flags[0]) && err.contains(says), "{err}");
        assert!(!out.join("policy.safetensors").exists());
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn resuming_another_learners_checkpoint_is_refused_naming_both_learners() {
    let out = std::env::temp_dir().join(format!("adversar-cli-cross-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // A checkpoint as `shared train` leaves it, given to `goal train --resume`, and the other way round.
    for (written, resumed, found, wanted) in [
        ("shared_trainer.json", ["goal", "train"], "shared searcher's SAC", "goal searcher's PPO"),
        ("goal_trainer.json", ["shared", "train"], "goal searcher's PPO", "shared searcher's SAC"),
    ] {
        let dir = out.join("checkpoint");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(written), "{}").unwrap();
        let run = adversar().args(resumed).args(["--resume", "--quiet", "--out"]).arg(&out).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{stderr}");
        assert!(stderr.contains(found) && stderr.contains(wanted), "{stderr}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}
