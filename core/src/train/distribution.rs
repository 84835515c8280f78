//! The distribution the shared searcher trains over: every episode a fresh generated map (family and
//! size drawn), a team of searchers and adversaries, targets, a communication radius and whether
//! the adversaries falsify, drawn from one seeded stream.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::map::{Family, GenerateConfig, generate};
use crate::rng::Rng;
use crate::scenario::{EnvConfig, ObsMode, RewardStructure, Role, Scenario, TargetMode};
use crate::{Error, Result};

/// What one episode may be: each range inclusive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// The map families, drawn uniformly.
    pub families: Vec<Family>,
    /// Square maps of this many rows and columns, border included, drawn uniformly.
    pub sides: (usize, usize),
    /// Searchers (cooperative agents).
    pub searchers: (usize, usize),
    /// Adversaries.
    pub adversaries: (usize, usize),
    /// Targets.
    pub targets: (usize, usize),
    /// Communication radii, drawn uniformly; `None` is unlimited.
    pub radii: Vec<Option<u16>>,
    /// Share of the episodes with adversaries in which they falsify (roles then unknown).
    pub falsify: f64,
    /// Moves replaced by a random one (the paper's random transitions).
    pub random_transition: f32,
    /// Whether a searcher's territory plans its way round the agents beside it
    /// (`EnvConfig::plan_around`); a policy trained before it was recorded did not.
    #[serde(default)]
    pub plan_around: bool,
    /// Whether an adversary's pursuit leads where the trapping adversary aims
    /// (`EnvConfig::trap_aim`); a policy trained before it was recorded did not.
    #[serde(default)]
    pub trap_aim: bool,
}

impl Distribution {
    /// The shared searcher's training distribution: all four families from 12x12 to 32x32, 1-4
    /// searchers against 0-2 adversaries, 1-4 targets, unlimited radius or 2, 4 or 8, and a third of
    /// the episodes with adversaries falsifying.
    pub fn any_team() -> Self {
        Self {
            families: Family::ALL.to_vec(),
            sides: (12, 32),
            searchers: (1, 4),
            adversaries: (0, 2),
            targets: (1, 4),
            radii: vec![None, Some(2), Some(4), Some(8)],
            falsify: 1.0 / 3.0,
            random_transition: 0.1,
            plan_around: false,
            trap_aim: false,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: &str| Err(Error::Config { field, reason: reason.into() });
        let ordered = |(lo, hi): (usize, usize)| lo <= hi;
        if self.families.is_empty() || self.radii.is_empty() {
            return bad("families", "at least one family and one radius");
        }
        if !(ordered(self.sides) && ordered(self.searchers) && ordered(self.adversaries) && ordered(self.targets)) {
            return bad("sides", "every range needs its low end at or below its high end");
        }
        if self.sides.0 < 12 || self.sides.1 > crate::map::MAX_SIDE {
            return bad("sides", "maps from 12 to 64 cells across");
        }
        if self.searchers.0 == 0 || self.targets.0 == 0 {
            return bad("searchers", "at least one searcher and one target");
        }
        if self.searchers.1 + self.adversaries.1 > crate::map::MAX_AGENTS || self.targets.1 > crate::map::MAX_TARGETS {
            return bad("searchers", "more agents or targets than a map holds");
        }
        if !(0.0..=1.0).contains(&self.falsify) || !(0.0..=1.0).contains(&self.random_transition) {
            return bad("falsify", "shares lie in [0, 1]");
        }
        Ok(())
    }

    /// How long an episode on a map of `side` cells across may run in training: long enough for one
    /// searcher to cover the map.
    pub fn episode_length(side: usize) -> u32 {
        (side * side) as u32
    }

    /// One episode's scenario, every draw from `rng`.
    pub fn draw(&self, rng: &mut Rng) -> Result<Scenario> {
        let pick = |rng: &mut Rng, (lo, hi): (usize, usize)| rng.random_range(lo..=hi);
        let family = self.families[rng.random_range(0..self.families.len())];
        let side = pick(rng, self.sides);
        let searchers = pick(rng, self.searchers);
        let adversaries = pick(rng, self.adversaries);
        let targets = pick(rng, self.targets);
        let radius = self.radii[rng.random_range(0..self.radii.len())];
        let falsify = adversaries > 0 && rng.random_bool(self.falsify);
        let agents = searchers + adversaries;
        let cfg = GenerateConfig { rows: side, cols: side, agents, targets, family, ..GenerateConfig::paper() };
        let map = generate(&cfg, rng)?;
        // Searchers and adversaries start mixed in the cluster: the start digits' order is random.
        let mut roles = vec![Role::Cooperative; searchers];
        roles.extend(std::iter::repeat_n(Role::Adversary, adversaries));
        for i in (1..roles.len()).rev() {
            roles.swap(i, rng.random_range(0..=i));
        }
        let mut env = EnvConfig::paper(RewardStructure::Coverage);
        env.observation = ObsMode::Channels;
        env.targets = TargetMode::Fixed;
        env.random_transition = self.random_transition;
        env.episode_length = Self::episode_length(side);
        env.comm_radius = radius;
        env.falsify = falsify;
        env.roles_known = !falsify;
        env.plan_around = self.plan_around;
        env.trap_aim = self.trap_aim;
        Scenario::new(&format!("{}-{side}", family.name()), map, roles, env, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn draws_cover_the_ranges_and_are_seeded() {
        let dist = Distribution::any_team();
        dist.validate().unwrap();
        let mut rng = Rng::seed_from_u64(1);
        let (mut teams, mut families, mut falsified) =
            (std::collections::BTreeSet::new(), std::collections::BTreeSet::new(), 0);
        // Enough draws to meet small caves that close up (drawn again, not refused).
        for _ in 0..1000 {
            let s = dist.draw(&mut rng).unwrap();
            let (k, a) = (s.cooperative().len(), s.adversaries().len());
            assert!((1..=4).contains(&k) && a <= 2);
            assert!((12..=32).contains(&s.map.rows()) && s.map.rows() == s.map.cols());
            assert!((1..=4).contains(&s.map.targets().len()));
            assert_eq!(s.env.observation, ObsMode::Channels);
            assert!(!s.env.falsify || a > 0, "no falsifying without adversaries");
            falsified += usize::from(s.env.falsify);
            teams.insert((k, a));
            families.insert(s.name.split('-').next().unwrap().to_owned());
        }
        assert_eq!(teams.len(), 12, "every team of 1-4 searchers and 0-2 adversaries drawn");
        assert_eq!(families.len(), 4);
        assert!(falsified > 100, "{falsified}");
        let a = dist.draw(&mut Rng::seed_from_u64(9)).unwrap();
        let b = dist.draw(&mut Rng::seed_from_u64(9)).unwrap();
        assert_eq!(a.map, b.map);
        assert_eq!(a.roles, b.roles);
        assert!(!a.env.plan_around);
        let around = Distribution { plan_around: true, ..Distribution::any_team() };
        let c = around.draw(&mut Rng::seed_from_u64(9)).unwrap();
        assert!(c.env.plan_around && c.map == a.map, "the same draws, planning round agents");
    }

    #[test]
    fn bad_ranges_are_refused() {
        let mut d = Distribution::any_team();
        d.searchers = (0, 2);
        assert!(d.validate().is_err());
        let mut d = Distribution::any_team();
        d.sides = (20, 16);
        assert!(d.validate().is_err());
    }
}
