//! The classical references on the reference Map A (`map354_2`, SPEC 7): every cooperative
//! baseline against the shadowing adversary, checked against the oracle bound.

// An integration test reads the reference map from disk and may panic on a broken fixture; the
// purity lints are for `core`.
#![allow(clippy::disallowed_methods, clippy::unwrap_used)]

/// Every test here reads the reference Map A (`test.sh` skips this module, with a line saying so,
/// when the reference maps are absent).
mod reference_maps {
    use adversar::baseline::{Policy, by_name};
    use adversar::eval::{EvalConfig, EvalReport, evaluate};
    use adversar::map::bfs;
    use adversar::{Map, Pos, RewardStructure, Scenario, TargetMode};

    fn map_a() -> Map {
        let path = adversar_tests::reference_maps_dir().join("map354_2_multi.txt");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Map::parse(&text).unwrap()
    }

    /// Case III's setting: 2 cooperative agents and 1 adversary, the paper's environment.
    fn scenario(targets: TargetMode) -> Scenario {
        let mut s = Scenario::paper("map354_2", map_a(), 1, RewardStructure::Baseline).unwrap();
        s.env.targets = targets;
        s
    }

    fn run(s: &Scenario, coop: &str, adv: &str, cfg: &EvalConfig) -> EvalReport {
        let mut coop: Box<dyn Policy> = by_name(coop).unwrap();
        let mut adv: Box<dyn Policy> = by_name(adv).unwrap();
        evaluate(s, coop.as_mut(), adv.as_mut(), cfg).unwrap()
    }

    #[test]
    fn baselines_on_map_a_respect_the_oracle() {
        let cfg = EvalConfig::paper(0);
        for targets in [TargetMode::Fixed, TargetMode::Random] {
            let s = scenario(targets);
            let mut means = Vec::new();
            for coop in ["random", "nearest", "frontier"] {
                let r = run(&s, coop, "shadow", &cfg);
                assert_eq!(r.flow_times.len(), 12);
                assert_eq!(r.successes, r.flow_times.iter().flatten().count());
                for (flow, bound) in r.flow_times.iter().zip(&r.oracle) {
                    let bound = bound.expect("both targets are reachable");
                    assert!(flow.is_none_or(|f| bound <= f), "{coop}: oracle {bound} above {flow:?}");
                }
                means.push((coop, r.successes, r.mean_all));
            }
            // The planners finish every instantiation within a few hundred steps (measured: 56-221
            // on this map), under a third of the random walk's mean (789-1248).
            let random = means[0].2;
            for &(coop, successes, mean) in &means[1..] {
                assert_eq!(successes, 12, "{coop} {targets:?}");
                assert!(mean < 300.0 && mean * 3.0 < random, "{coop} {targets:?}: {mean} vs random {random}");
            }
        }
    }

    #[test]
    fn fixed_targets_have_a_fixed_oracle() {
        // Map A's starts are (18, 8), (18, 9), (18, 10); A is at (1, 3) and B at (3, 11).
        let s = scenario(TargetMode::Fixed);
        let r = run(&s, "nearest", "none", &EvalConfig { envs: 2, ..EvalConfig::paper(1) });
        let bound = r.oracle[0].unwrap();
        assert_eq!(r.oracle, vec![Some(bound); 2]);
        assert_eq!(r.mean_oracle, Some(bound as f64));
        // The bound by hand: two searchers and two targets, so one searcher walks to both (in its
        // better order) or each walks to one; the flow time is the longer walk, the best split wins.
        let map = &s.map;
        let from = |p: Pos| bfs(map, [p]);
        let d = |a: Pos, b: Pos| from(a).get(map, b).unwrap();
        let (s1, s2) = (map.starts()[0], map.starts()[1]);
        let (a, b) = (map.targets()[0], map.targets()[1]);
        let both = |s: Pos| (d(s, a) + d(a, b)).min(d(s, b) + d(b, a));
        let split = d(s1, a).max(d(s2, b)).min(d(s1, b).max(d(s2, a)));
        assert_eq!(bound, both(s1).min(both(s2)).min(split), "the oracle is not the best assignment's walk");
    }
}
