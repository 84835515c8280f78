//! The adversary a team meets: who moves the adversaries (a planner by name, or the network trained
//! beside the team) and whether they falsify, claiming every cell they stand on as visited. One
//! type for every front end: the held-out grid, `comms`, `reproduce`, the page and Python; each
//! table keeps its own label for it (the grid's "falsifying r4", the comms table's "shadowing").

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::baseline::{ADVERSARIES, NAMES};
use crate::scenario::Scenario;
use crate::{Error, Result};

/// What the adversaries do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Adversary {
    /// They stand still (the `none` planner); in a grid cell, there is no adversary at all.
    None,
    /// A classical policy other than `none`, by its [`NAMES`] name: one of [`ADVERSARIES`], or any
    /// planner (every planner can drive either side).
    Planner(&'static str),
    /// The adversary network trained beside the team.
    Learned,
    /// Shadowing adversaries that claim every cell they stand on as visited.
    Falsifying,
    /// The learned adversary, falsifying.
    LearnedFalsifying,
}

impl Adversary {
    /// The shadowing planner: each adversary follows the nearest searcher.
    pub const SHADOW: Adversary = Adversary::Planner("shadow");

    /// The name the page, Python and the result files use.
    pub fn name(self) -> &'static str {
        match self {
            Adversary::None => "none",
            Adversary::Planner(name) => name,
            Adversary::Learned => "learned",
            Adversary::Falsifying => "falsifying",
            Adversary::LearnedFalsifying => "learned falsifying",
        }
    }

    /// The adversary named `name`: a planner's name ([`NAMES`]), `falsifying`, `learned` or
    /// `learned falsifying`.
    pub fn parse(name: &str) -> Result<Adversary> {
        Self::from_name(name).ok_or_else(|| Error::Config {
            field: "adversary",
            reason: format!(
                "no adversary `{name}`: choose one of {}, learned, or any planner",
                Self::planned().map(Self::name).join(", ")
            ),
        })
    }

    fn from_name(name: &str) -> Option<Adversary> {
        Some(match name {
            "none" => Adversary::None,
            "learned" => Adversary::Learned,
            "falsifying" => Adversary::Falsifying,
            "learned falsifying" => Adversary::LearnedFalsifying,
            _ => Adversary::Planner(NAMES.into_iter().find(|n| *n == name)?),
        })
    }

    /// The planned adversaries in the order every front end offers them: [`ADVERSARIES`], with the
    /// falsifying one after `trap`.
    pub fn planned() -> [Adversary; ADVERSARIES.len() + 1] {
        let mut out = [Adversary::None; ADVERSARIES.len() + 1];
        let mut k = 0;
        for name in ADVERSARIES {
            out[k] = Self::from_name(name).unwrap_or(Adversary::None);
            k += 1;
            if name == "trap" {
                out[k] = Adversary::Falsifying;
                k += 1;
            }
        }
        out
    }

    /// The classical policy that moves the adversaries; `None`: the learned network.
    pub fn planner(self) -> Option<&'static str> {
        match self {
            Adversary::None => Some("none"),
            Adversary::Planner(name) => Some(name),
            Adversary::Falsifying => Some("shadow"),
            Adversary::Learned | Adversary::LearnedFalsifying => None,
        }
    }

    /// Whether the adversaries claim every cell they stand on as visited.
    pub fn falsifies(self) -> bool {
        matches!(self, Adversary::Falsifying | Adversary::LearnedFalsifying)
    }

    /// Whether the network trained beside the team moves them.
    pub fn is_learned(self) -> bool {
        self.planner().is_none()
    }

    /// `scenario` with this adversary's falsification (the rest of its settings as they are).
    pub fn apply(self, scenario: &mut Scenario) {
        scenario.env.falsify = self.falsifies();
    }
}

impl fmt::Display for Adversary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Adversary {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Adversary {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Adversary::parse(&name).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_and_others_are_refused_with_the_choices() {
        let all = Adversary::planned().into_iter().chain([Adversary::Learned, Adversary::LearnedFalsifying]);
        for a in all {
            assert_eq!(Adversary::parse(a.name()).unwrap(), a);
            let json = serde_json::to_string(&a).unwrap();
            assert_eq!(serde_json::from_str::<Adversary>(&json).unwrap(), a, "{json}");
        }
        assert_eq!(Adversary::parse("shadow").unwrap(), Adversary::SHADOW);
        let msg = Adversary::parse("kraken").unwrap_err().to_string();
        assert!(msg.contains("kraken") && msg.contains("falsifying") && msg.contains("trap"), "{msg}");
        assert_eq!(Adversary::parse("lure").unwrap().planner(), Some("lure"), "any planner drives either side");
    }

    #[test]
    fn the_page_order_puts_falsifying_after_trap_and_each_plays_its_planner() {
        let names: Vec<_> = Adversary::planned().into_iter().map(Adversary::name).collect();
        assert_eq!(names, ["shadow", "trap", "falsifying", "random", "none"]);
        assert_eq!(Adversary::Falsifying.planner(), Some("shadow"));
        assert!(Adversary::Falsifying.falsifies() && !Adversary::SHADOW.falsifies());
        assert!(Adversary::LearnedFalsifying.is_learned() && Adversary::LearnedFalsifying.falsifies());
        assert_eq!(Adversary::None.planner(), Some("none"));
    }

    #[test]
    fn the_grid_order_is_none_shadow_learned_falsifying() {
        let mut v = [Adversary::Falsifying, Adversary::Learned, Adversary::SHADOW, Adversary::None];
        v.sort();
        assert_eq!(v, [Adversary::None, Adversary::SHADOW, Adversary::Learned, Adversary::Falsifying]);
    }
}
