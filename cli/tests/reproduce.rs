//! The whole reproduction pipeline at a tiny size: a few hundred steps per case, one seed, then the
//! result files and figures are checked for their format. A second invocation redoes nothing.

use std::path::PathBuf;
use std::process::Command;

fn adversar() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_adversar"));
    cmd.current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."));
    cmd
}

#[test]
fn tiny_reproduction_writes_results_figures_and_resumes() {
    let out = std::env::temp_dir().join(format!("adversar-reproduce-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = || {
        adversar()
            .args(["reproduce", "--seeds", "1", "--steps", "400", "--cap", "500", "--shared-grid", "small"])
            .args(["--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let first = run();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["format"], "adversar-results/1");
    assert_eq!(json["steps_per_run"], 400);
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4 * 3, "four cases on the training map, Map A and Map B");
    for row in cases {
        assert_eq!(row["instantiations"], 12);
        assert!(row["flow_time"]["mean"].as_f64().unwrap() >= 1.0);
        assert!(row["successes"].as_u64().unwrap() <= 12);
        let paper = &row["paper"];
        if row["map_role"] == "training" {
            assert!(paper.is_null(), "the paper reports nothing for the training map");
        } else {
            assert!(paper["form"].is_string());
        }
    }
    let iv_a = cases.iter().find(|r| r["who"] == "IV" && r["map_role"] == "map_a").unwrap();
    assert_eq!(iv_a["paper"]["value"], 290.0);
    let baselines = json["baselines"].as_array().unwrap();
    assert_eq!(baselines.len(), 3 * 2 * 3, "three classical policies, two settings, three maps");
    for b in baselines {
        let oracle = b["oracle"]["mean"].as_f64().unwrap();
        assert!(oracle >= 1.0 && oracle <= b["flow_time"]["mean"].as_f64().unwrap());
    }
    let general = &json["general"];
    assert_eq!(general["test_maps"].as_u64().unwrap() * 4, general["rows"].as_array().unwrap().len() as u64);
    let per_seed = general["per_seed"].as_array().unwrap();
    assert_eq!(per_seed.len(), 1, "one map-general policy per training seed");
    assert!(per_seed[0]["general"].as_f64().unwrap() >= 1.0 && per_seed[0]["nearest"].as_f64().unwrap() >= 1.0);
    // The summary: every policy of each test set against both adversaries, instantiations counted.
    let summary = general["summary"].as_array().unwrap();
    for adversary in ["shadow", "learned"] {
        let row =
            summary.iter().find(|m| m["set"] == "generated" && m["adversary"] == adversary && m["who"] == "general");
        let row = row.unwrap_or_else(|| panic!("no generated/{adversary} row: {summary:?}"));
        assert_eq!(row["instantiations"].as_u64().unwrap(), general["test_maps"].as_u64().unwrap() * 12);
        assert!(row["finished"].as_u64().unwrap() <= row["instantiations"].as_u64().unwrap());
        assert!(row["median"].as_f64().unwrap() <= f64::from(row["worst"].as_u64().unwrap() as u32));
    }
    // The shared searcher: its small grid's four sets, at the plan's cap, beside every planner.
    let shared = &json["shared"];
    assert_eq!(shared["steps"], 400);
    assert_eq!(shared["grid"]["cap"], 500);
    let by_set = shared["tables"]["by_set"].as_array().unwrap();
    let sets: Vec<&str> = by_set.iter().map(|r| r["group"].as_str().unwrap()).collect();
    assert_eq!(sets, ["bars-16", "rooms-16", "maze-16", "caves-16"]);
    for row in by_set {
        // One map, teams of 1 and 3, seven oppositions, two instantiations.
        assert_eq!(row["shared_finished"][1], 2 * 7 * 2, "{row}");
        let planners: Vec<&str> = row["planners"].as_array().unwrap().iter().map(|p| p[0].as_str().unwrap()).collect();
        assert_eq!(planners, ["nearest", "nearest-trusting", "frontier", "lure"]);
        assert!(row["oracle"].as_f64().unwrap() >= 1.0);
    }
    let teams: Vec<&str> =
        shared["tables"]["by_team"].as_array().unwrap().iter().map(|r| r["group"].as_str().unwrap()).collect();
    assert_eq!(teams, ["1 searchers", "3 searchers"]);
    assert!(shared["skipped"][0].as_str().unwrap().contains("reference set left out"));
    let grid: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("shared/results.json")).unwrap()).unwrap();
    assert_eq!(grid["format"], "adversar-shared-results/1");
    assert_eq!(grid["cells"].as_array().unwrap().len(), 4 * 2 * 7);
    assert!(std::fs::read_to_string(out.join("shared/RESULTS.md")).unwrap().contains("### bars-16 by opposition"));
    assert!(json["timing"]["cores"].as_u64().unwrap() >= 1);
    assert_eq!(json["timing"]["runs"].as_array().unwrap().len(), 5, "four cases and the shared searcher");

    let md = std::fs::read_to_string(out.join("RESULTS.md")).unwrap();
    assert!(md.contains("| case | map | setting | flow time"), "{md}");
    assert!(md.contains("| IV | map_a |") && md.contains("| 290 |"), "{md}");
    assert!(md.contains("## Map-general policy"), "{md}");
    assert!(md.contains("## Shared searcher") && md.contains("| caves-16 |"), "{md}");
    let figures = json["figures"].as_array().unwrap();
    assert_eq!(figures.len(), 5, "{figures:?}");
    for f in figures {
        let text = std::fs::read_to_string(out.join(f.as_str().unwrap())).unwrap();
        assert!(text.starts_with("<svg") && text.contains("</svg>") && text.len() > 1000, "{f}");
    }

    let before = std::fs::metadata(out.join("runs/case_iv_seed_0/eval.json")).unwrap().modified().unwrap();
    let second = run();
    assert!(second.status.success(), "{}", String::from_utf8_lossy(&second.stderr));
    let after = std::fs::metadata(out.join("runs/case_iv_seed_0/eval.json")).unwrap().modified().unwrap();
    assert_eq!(before, after, "a finished run is not redone");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn local_observation_table_and_a_folder_bound_to_its_settings() {
    let out = std::env::temp_dir().join(format!("adversar-reproduce-local-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = |observation: &str| {
        adversar()
            .args(["reproduce", "--cases", "i", "--seeds", "1", "--steps", "300", "--cap", "200", "--no-general"])
            .arg("--no-shared")
            .args(["--quiet", "--observation", observation, "--out"])
            .arg(&out)
            .output()
            .unwrap()
    };
    let first = run("local");
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["observation"], "local");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs/case_i_seed_0/manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["observation"], "local", "the case policy was trained on the local observation");
    let md = std::fs::read_to_string(out.join("RESULTS.md")).unwrap();
    assert!(md.contains("Case policies observe: local"), "{md}");

    // The folder's runs were made with the local observation: the reference one is refused, and
    // nothing already computed is touched.
    let before = std::fs::read(out.join("results.json")).unwrap();
    let other = run("reference");
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("plan.json") && err.contains("`observation`") && err.contains("\"local\""), "{err}");
    assert_eq!(std::fs::read(out.join("results.json")).unwrap(), before);

    let shipped = adversar()
        .args(["reproduce", "--observation", "local", "--pretrained"])
        .arg(out.join("pretrained"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!shipped.status.success());
    let err = String::from_utf8_lossy(&shipped.stderr);
    assert!(err.contains("--pretrained ships the case policies of the reference or the memory observation"), "{err}");
    assert!(!out.join("pretrained").exists());
    std::fs::remove_dir_all(&out).unwrap();
}
