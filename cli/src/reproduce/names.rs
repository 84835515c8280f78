//! The typed names of what plays where in the reproduction: the plan's map roles, the classical
//! policies, the baselines' settings, and the map-general policy's test sets and players (its
//! adversaries are the core's `experiment::Adversary`). Each has the one string the result files carry, and is parsed back from it here, so
//! the results join rows on these types rather than on strings.

use anyhow::{Context, Result, bail};

use adversar::train::Case;

/// Generates `name` and `parse` for a fieldless enum from `(variant, string)` pairs.
macro_rules! named {
    ($ty:ident, $what:literal, [$(($variant:ident, $name:literal)),+ $(,)?]) => {
        impl $ty {
            /// The string the result files carry.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }

            /// The value whose [`Self::name`] is `s`.
            pub fn parse(s: &str) -> Result<Self> {
                match s {
                    $($name => Ok($ty::$variant),)+
                    other => bail!("`{other}` is not a {} the reproduction knows", $what),
                }
            }
        }
    };
}

/// A map's part in the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapRole {
    /// The map the cases train on (the paper reports nothing on it).
    Training,
    /// The paper's Map A (its first column).
    MapA,
    /// The paper's Map B (its second column).
    MapB,
}
named!(MapRole, "map role", [(Training, "training"), (MapA, "map_a"), (MapB, "map_b")]);

/// A classical cooperative policy of `adversar::baseline`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Classical {
    /// Uniformly random moves.
    Random,
    /// Towards the nearest unvisited cell.
    Nearest,
    /// Towards the frontier of the visited region.
    Frontier,
}
named!(Classical, "classical policy", [(Random, "random"), (Nearest, "nearest"), (Frontier, "frontier")]);

impl Classical {
    /// The core's policy of this name.
    pub fn policy(self) -> Result<Box<dyn adversar::baseline::Policy>> {
        adversar::baseline::by_name(self.name()).with_context(|| format!("no classical policy `{}`", self.name()))
    }
}

/// The settings the classical baselines play in beside the learned results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaselineSetting {
    /// The case I team alone.
    Alone,
    /// Two searchers against a shadowing adversary (cases II-IV).
    Shadowed,
}
named!(
    BaselineSetting,
    "baseline setting",
    [(Alone, "2 agents, no adversary"), (Shadowed, "2 agents + shadow adversary")]
);

impl BaselineSetting {
    /// The case whose inference scenario it plays.
    pub fn case(self) -> Case {
        match self {
            Self::Alone => Case::I,
            Self::Shadowed => Case::Iv,
        }
    }

    /// The classical adversary, by `adversar::baseline::by_name`'s name.
    pub fn adversary(self) -> &'static str {
        match self {
            Self::Alone => "none",
            Self::Shadowed => "shadow",
        }
    }
}

/// A test set of the map-general policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TestSet {
    /// Held-out generated maps.
    Generated,
    /// The authors' reference maps with three start digits.
    Reference,
}
named!(TestSet, "test set", [(Generated, "generated"), (Reference, "reference")]);

/// Who searches in the map-general policy's evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeneralSearcher {
    /// The map-general policy.
    General,
    /// A classical policy on the same instantiations.
    Classical(Classical),
}

impl GeneralSearcher {
    /// Every player the map-general summary lists, in its order.
    pub const ALL: [GeneralSearcher; 4] = [
        GeneralSearcher::General,
        GeneralSearcher::Classical(Classical::Random),
        GeneralSearcher::Classical(Classical::Nearest),
        GeneralSearcher::Classical(Classical::Frontier),
    ];

    /// The string the result files carry.
    pub fn name(self) -> &'static str {
        match self {
            Self::General => "general",
            Self::Classical(c) => c.name(),
        }
    }

    /// The player whose [`Self::name`] is `s`.
    pub fn parse(s: &str) -> Result<Self> {
        if s == "general" { Ok(Self::General) } else { Ok(Self::Classical(Classical::parse(s)?)) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_and_others_are_refused() {
        for r in [MapRole::Training, MapRole::MapA, MapRole::MapB] {
            assert_eq!(MapRole::parse(r.name()).unwrap(), r);
        }
        for s in [BaselineSetting::Alone, BaselineSetting::Shadowed] {
            assert_eq!(BaselineSetting::parse(s.name()).unwrap(), s);
        }
        for p in GeneralSearcher::ALL {
            assert_eq!(GeneralSearcher::parse(p.name()).unwrap(), p);
        }
        for t in [TestSet::Reference, TestSet::Generated] {
            assert_eq!(TestSet::parse(t.name()).unwrap(), t);
        }
        let msg = Classical::parse("genius").unwrap_err().to_string();
        assert!(msg.contains("genius") && msg.contains("classical policy"), "{msg}");
    }
}
