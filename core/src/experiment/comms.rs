//! The communication grid (`adversar comms`): the adversaries a team meets at each communication
//! radius, and a scenario at a radius. "Unlimited" plays a radius larger than any map, so every
//! row keeps copies of the team's knowledge and the planners read their copy at every radius alike
//! (on a map whose two halves a line of wall separates from end to end they would not hear each
//! other across it).

use super::adversary::Adversary;
use crate::scenario::Scenario;

/// The adversaries of the grid in table order, each with its label in the table; the last is the
/// learned falsifier, played only when a team was trained beside one.
pub const COMMS_ADVERSARIES: [(&str, Adversary); 4] = [
    ("none", Adversary::None),
    ("shadowing", Adversary::SHADOW),
    ("falsifying", Adversary::Falsifying),
    ("learned falsifying", Adversary::LearnedFalsifying),
];

/// `scenario` at communication radius `radius` (`None`: unlimited, a radius larger than any map),
/// with `adversary`'s falsification and whether messages carry their sender's role.
pub fn at_radius(scenario: &Scenario, radius: Option<u16>, adversary: Adversary, roles_known: bool) -> Scenario {
    let mut scenario = scenario.clone();
    scenario.env.comm_radius = Some(radius.unwrap_or(u16::MAX));
    adversary.apply(&mut scenario);
    scenario.env.roles_known = roles_known;
    scenario
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Env;
    use crate::map::Map;

    #[test]
    fn unlimited_keeps_copies_and_a_falsifier_falsifies() {
        let map = Map::parse("######\n#1  A#\n#  2 #\n######\n").unwrap();
        let s = Scenario::paper("room", map, 1, crate::RewardStructure::Baseline).unwrap();
        let falsifying = COMMS_ADVERSARIES[2].1;
        let unlimited = at_radius(&s, None, falsifying, false);
        assert_eq!(unlimited.env.comm_radius, Some(u16::MAX));
        assert!(unlimited.env.falsify && !unlimited.env.roles_known);
        assert!(Env::new(&unlimited, 0).copies().is_some(), "every row keeps copies");
        let near = at_radius(&s, Some(2), COMMS_ADVERSARIES[0].1, true);
        assert_eq!((near.env.comm_radius, near.env.falsify, near.env.roles_known), (Some(2), false, true));
    }
}
