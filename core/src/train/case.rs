//! The paper's case studies (Table "Case studies", DECISIONS "Evaluation") as scenario transforms.

use serde::{Deserialize, Serialize};

use crate::scenario::{RewardStructure, Role, Scenario, TargetMode};
use crate::{Error, Result};

/// One of the four case studies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Case {
    /// Coverage reward, 2 cooperative agents in training and inference.
    I,
    /// Coverage reward, 3 cooperative in training; at inference agent 3 is the case IV adversary.
    Ii,
    /// Baseline reward, 2 cooperative + 1 adversary, fixed targets in training.
    Iii,
    /// Coverage reward, 2 cooperative + 1 adversary, alternating training.
    Iv,
}

impl Case {
    /// The four cases in table order.
    pub const ALL: [Case; 4] = [Case::I, Case::Ii, Case::Iii, Case::Iv];

    /// Parses `i`, `ii`, `iii`, `iv` (any case).
    pub fn parse(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "i" | "1" => Ok(Case::I),
            "ii" | "2" => Ok(Case::Ii),
            "iii" | "3" => Ok(Case::Iii),
            "iv" | "4" => Ok(Case::Iv),
            other => Err(Error::Config { field: "case", reason: format!("`{other}` is not one of i, ii, iii, iv") }),
        }
    }

    /// The paper's mean flow time (Table "Mean flow-time during inference") for this case on Map A
    /// or B; `None` stands for ">18000", and the paper reports nothing for the training map.
    pub fn paper_flow_time(self, map_b: bool) -> Option<f64> {
        match (self, map_b) {
            (Case::I, false) => Some(1625.0),
            (Case::I, true) => Some(1302.0),
            (Case::Ii | Case::Iii, _) => None,
            (Case::Iv, false) => Some(290.0),
            (Case::Iv, true) => Some(789.0),
        }
    }

    /// The paper's number as the paper writes it.
    pub fn paper_form(self, map_b: bool) -> String {
        self.paper_flow_time(map_b).map_or(">18000".into(), |v| format!("{v:.0}"))
    }

    /// The Roman numeral.
    pub fn name(self) -> &'static str {
        match self {
            Case::I => "I",
            Case::Ii => "II",
            Case::Iii => "III",
            Case::Iv => "IV",
        }
    }

    /// Where the adversary of this case's inference comes from: none for case I (no adversary),
    /// the run's own learned adversary for cases III and IV, case IV's for case II (its training
    /// had three searchers and no adversary; at inference agent 3 is case IV's adversary).
    pub fn adversary_from(self) -> Option<Case> {
        match self {
            Case::I => None,
            Case::Ii => Some(Case::Iv),
            Case::Iii | Case::Iv => Some(self),
        }
    }

    /// What plays beside the team at inference, in words (the results table's setting).
    pub fn setting(self) -> &'static str {
        match self {
            Case::I => "2 agents, no adversary",
            Case::Ii => "2 agents + case IV's learned adversary",
            Case::Iii | Case::Iv => "2 agents + its learned adversary",
        }
    }

    /// The runs that `asked` needs, in the order they train: a case whose adversary another case
    /// plays comes first (case IV before case II), then the others in table order.
    pub fn training_order(asked: &[Case]) -> Vec<Case> {
        let lent = |c: Case| asked.iter().any(|a| a.adversary_from() == Some(c) && *a != c);
        let first = Case::ALL.into_iter().filter(|&c| lent(c));
        let rest = Case::ALL.into_iter().filter(|&c| asked.contains(&c) && !lent(c));
        first.chain(rest).collect()
    }

    /// The training scenario of this case on a map with at least 3 start digits (2 for case I).
    pub fn training(self, base: &Scenario) -> Result<Scenario> {
        let (n, adversaries, reward) = match self {
            Case::I => (2, 0, RewardStructure::Coverage),
            Case::Ii => (3, 0, RewardStructure::Coverage),
            Case::Iii => (3, 1, RewardStructure::Baseline),
            Case::Iv => (3, 1, RewardStructure::Coverage),
        };
        let mut s = with_agents(base, n, adversaries)?;
        s.env.reward = reward;
        // Coverage training ignores targets and runs to the episode length (paper Section IV-B).
        s.env.stop_when_found = reward == RewardStructure::Baseline;
        if self == Case::Iii {
            s.env.targets = TargetMode::Fixed;
        }
        Ok(s)
    }

    /// The inference scenario on an evaluation map: the team must find the targets; the adversary
    /// is present where the case has one (case II: agent 3 becomes the adversary).
    pub fn inference(self, base: &Scenario) -> Result<Scenario> {
        let (n, adversaries) = match self {
            Case::I => (2, 0),
            Case::Ii | Case::Iii | Case::Iv => (3, 1),
        };
        let mut s = with_agents(base, n, adversaries)?;
        s.env.reward = RewardStructure::Baseline;
        s.env.stop_when_found = true;
        Ok(s)
    }
}

/// `base` with its first `n` start digits, the last `adversaries` of them adversaries.
fn with_agents(base: &Scenario, n: usize, adversaries: usize) -> Result<Scenario> {
    let starts = base.map.starts();
    if starts.len() < n {
        return Err(Error::Scenario {
            field: "map".into(),
            reason: format!("the case needs {n} start digits, the map has {}", starts.len()),
        });
    }
    let map = base.map.with_starts(starts[..n].to_vec()).map_err(Error::Map)?;
    let roles = (0..n).map(|i| if i + adversaries < n { Role::Cooperative } else { Role::Adversary }).collect();
    Scenario::new(&base.name, map, roles, base.env.clone(), base.seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_table() {
        assert_eq!(Case::Iv.paper_form(false), "290");
        assert_eq!(Case::Iv.paper_form(true), "789");
        assert_eq!(Case::Ii.paper_form(false), ">18000");
        assert_eq!(Case::I.paper_flow_time(true), Some(1302.0));
    }

    #[test]
    fn case_iv_trains_before_case_ii_whose_inference_plays_its_adversary() {
        assert_eq!(Case::training_order(&Case::ALL), [Case::Iv, Case::I, Case::Ii, Case::Iii]);
        assert_eq!(Case::training_order(&[Case::Ii]), [Case::Iv, Case::Ii]);
        assert_eq!(Case::training_order(&[Case::Iii, Case::I]), [Case::I, Case::Iii]);
        assert_eq!(Case::Ii.adversary_from(), Some(Case::Iv));
        assert_eq!(Case::I.adversary_from(), None);
    }
}
