//! The short check a shipped policy's manifest records: its case's inference scenario on the
//! policy's own training map ([`PolicyManifest::own_inference`]), a few instantiations at a few
//! evaluation seeds. [`Check::measure`] makes it when a policy is shipped and [`Check::replay`]
//! plays it again, so the export and the test that re-checks a shipped policy run the same code.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::case::Case;
use super::export::{LearnedPolicy, PolicyManifest};
use crate::baseline::{self, Policy};
use crate::eval::{EvalConfig, evaluate};
use crate::scenario::Role;
use crate::summary::Spread;
use crate::{Error, Result};

/// Instantiations of the check.
pub const CHECK_ENVS: usize = 4;
/// Step cap of the check.
pub const CHECK_CAP: u32 = 2000;
/// Evaluation seeds whose checks give the spread; the first is the recorded one.
pub const CHECK_SEEDS: [u64; 3] = [0, 1, 2];

/// Who plays the adversary in a check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckAdversary {
    /// No adversary (case I).
    None,
    /// The policy's own learned adversary (cases III and IV).
    Own,
    /// Case IV's learned adversary, shipped beside the policy (case II).
    CaseIv,
    /// The shadowing planner (the map-general policy).
    Shadow,
}

impl CheckAdversary {
    /// The adversary of `case`'s inference, as [`Case::adversary_from`] says.
    pub fn of(case: Case) -> Self {
        match case.adversary_from() {
            None => Self::None,
            Some(from) if from == case => Self::Own,
            Some(_) => Self::CaseIv,
        }
    }
}

/// A policy as the check loads it: its manifest and its weights (`policy.safetensors`).
#[derive(Debug, Clone, Copy)]
pub struct PolicyBytes<'a> {
    /// The manifest.
    pub manifest: &'a PolicyManifest,
    /// The safetensors bytes.
    pub weights: &'a [u8],
    /// A name for messages (the folder).
    pub name: &'a str,
}

/// The check's record in a shipped manifest's `evaluation.check`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The case whose inference scenario is played on the policy's own training map.
    #[serde(serialize_with = "case_name", deserialize_with = "parse_case")]
    pub case: Case,
    /// The adversary.
    pub adversary: CheckAdversary,
    /// Instantiations.
    pub envs: usize,
    /// Step cap.
    pub cap: u32,
    /// Evaluation seed of the recorded number.
    pub seed: u64,
    /// Mean flow time (unfinished as the cap) of this policy at `seed`.
    pub mean_all: f64,
    /// The same check at every seed of [`CHECK_SEEDS`]: how much the number moves with the seed.
    pub spread: Spread,
}

impl Check {
    /// Plays the check at every seed of [`CHECK_SEEDS`]; `sibling` is case IV's policy when the
    /// adversary is [`CheckAdversary::CaseIv`].
    pub fn measure(
        case: Case,
        adversary: CheckAdversary,
        policy: PolicyBytes<'_>,
        sibling: Option<PolicyBytes<'_>>,
    ) -> Result<Self> {
        let mut check = Self {
            case,
            adversary,
            envs: CHECK_ENVS,
            cap: CHECK_CAP,
            seed: CHECK_SEEDS[0],
            mean_all: f64::NAN,
            spread: Spread { n: 0, mean: f64::NAN, std: 0.0, min: f64::NAN, max: f64::NAN },
        };
        let values =
            CHECK_SEEDS.map(|seed| check.replay(seed, policy, sibling)).into_iter().collect::<Result<Vec<_>>>()?;
        check.mean_all = values[0];
        // CHECK_SEEDS is not empty, so there is a spread.
        check.spread = Spread::of(&values).unwrap_or(check.spread);
        Ok(check)
    }

    /// The check's mean flow time for `policy` at evaluation seed `seed`.
    pub fn replay(&self, seed: u64, policy: PolicyBytes<'_>, sibling: Option<PolicyBytes<'_>>) -> Result<f64> {
        let scenario = policy.manifest.own_inference(self.case)?;
        let load = |p: PolicyBytes<'_>, role| LearnedPolicy::load(p.manifest, p.weights, role, &scenario, p.name);
        let mut coop = load(policy, Role::Cooperative)?;
        let mut adversary: Box<dyn Policy> = match self.adversary {
            CheckAdversary::Own => Box::new(load(policy, Role::Adversary)?),
            CheckAdversary::CaseIv => {
                let sibling = sibling.ok_or_else(|| Error::Config {
                    field: "check",
                    reason: format!("{}: case II's check plays case IV's adversary, and none was given", policy.name),
                })?;
                Box::new(load(sibling, Role::Adversary)?)
            }
            CheckAdversary::None => Box::new(baseline::Still),
            CheckAdversary::Shadow => Box::new(baseline::Shadow),
        };
        let cfg = EvalConfig { envs: self.envs, cap: self.cap, seed, record: None };
        Ok(evaluate(&scenario, &mut coop, adversary.as_mut(), &cfg)?.mean_all)
    }
}

/// A case as the check records it: its Roman numeral.
fn case_name<S: Serializer>(case: &Case, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(case.name())
}

fn parse_case<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Case, D::Error> {
    let text = String::deserialize(d)?;
    Case::parse(&text).map_err(serde::de::Error::custom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_reads_as_shipped_manifests_write_it() {
        let text = r#"{"case":"II","adversary":"case_iv","envs":4,"cap":2000,"seed":0,"mean_all":812.5,
            "spread":{"n":3,"mean":900.0,"std":80.0,"min":812.5,"max":990.0}}"#;
        let check: Check = serde_json::from_str(text).unwrap();
        assert_eq!((check.case, check.adversary), (Case::Ii, CheckAdversary::CaseIv));
        let back: Check = serde_json::from_value(serde_json::to_value(&check).unwrap()).unwrap();
        assert_eq!(back, check);
        assert!(serde_json::to_string(&check).unwrap().starts_with(r#"{"case":"II","adversary":"case_iv","#));
        let cases = [Case::I, Case::Ii, Case::Iii, Case::Iv].map(CheckAdversary::of);
        assert_eq!(cases, [CheckAdversary::None, CheckAdversary::CaseIv, CheckAdversary::Own, CheckAdversary::Own]);
    }
}
