//! The plan cut into pieces that run on their own: one seed's classical baselines, one case run,
//! one map-general policy, one shared searcher, the planners on the shared grid. A local run and a
//! Slurm array task carry a piece out through the same functions; a piece is done when its result
//! file is in the output folder.

use std::fmt;
use std::path::PathBuf;

use adversar::train::Case;
use anyhow::{Result, bail};

use super::layout::{self, Layout};
use super::plan::{Plan, RunId};

/// One independently runnable part of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Piece {
    /// Random, nearest-unvisited and frontier on every map at one seed.
    Baselines(u64),
    /// One case run: trained, then evaluated on every map.
    Case(RunId),
    /// The map-general policy of one seed: trained, then tested on the held-out maps.
    General(u64),
    /// The shared searcher of one seed: trained, then played on the shared grid (with the
    /// planners against its learned adversary).
    Shared(u64),
    /// The planners on the shared grid's cells without a learned adversary (seed-independent).
    SharedPlanners,
}

/// The id of [`Piece::SharedPlanners`].
const SHARED_PLANNERS: &str = "shared_planners";

/// What `--piece collect` names: the results written from every finished piece.
pub const COLLECT: &str = "collect";

impl Piece {
    /// Parses an id as [`fmt::Display`] writes it (`baselines_seed_0`, `case_iv_seed_1`,
    /// `general_seed_2`, `shared_seed_0`, `shared_planners`).
    pub fn parse(id: &str) -> Result<Self> {
        if id == SHARED_PLANNERS {
            return Ok(Self::SharedPlanners);
        }
        let Some((what, seed)) = id.rsplit_once("_seed_") else {
            bail!(
                "piece `{id}`: expected baselines_seed_N, case_<i|ii|iii|iv>_seed_N, general_seed_N, shared_seed_N, \
                 {SHARED_PLANNERS} or {COLLECT}"
            )
        };
        let seed: u64 = seed.parse().map_err(|_| anyhow::anyhow!("piece `{id}`: `{seed}` is not a seed number"))?;
        Ok(match what {
            "baselines" => Self::Baselines(seed),
            "general" => Self::General(seed),
            "shared" => Self::Shared(seed),
            _ => match what.strip_prefix("case_") {
                Some(case) => Self::Case(RunId { case: Case::parse(case)?, seed }),
                None => bail!("piece `{id}`: `{what}` is not baselines, case_<i|ii|iii|iv>, general or shared"),
            },
        })
    }

    /// Every piece of `plan`: each seed's baselines, case runs (case IV before case II),
    /// map-general policy and shared searcher, then the planners on the shared grid.
    pub fn all(plan: &Plan) -> Vec<Self> {
        let mut pieces = Vec::new();
        for &seed in &plan.seeds {
            pieces.push(Self::Baselines(seed));
            pieces.extend(plan.runs.iter().filter(|r| r.seed == seed).map(|id| Self::Case(*id)));
            if plan.general.is_some() {
                pieces.push(Self::General(seed));
            }
            if plan.shared.is_some() {
                pieces.push(Self::Shared(seed));
            }
        }
        if plan.shared.is_some() {
            pieces.push(Self::SharedPlanners);
        }
        pieces
    }

    /// The folder the piece trains in, if it trains.
    fn run_dir(&self, folder: &Layout) -> Option<PathBuf> {
        match self {
            Self::Baselines(_) | Self::SharedPlanners => None,
            Self::Case(id) => Some(id.dir(folder)),
            Self::General(seed) => Some(folder.general_dir(*seed)),
            Self::Shared(seed) => Some(folder.shared_dir(*seed)),
        }
    }

    /// True when the piece's policy is trained (always for the planners, which train nothing).
    pub fn is_trained(&self, folder: &Layout) -> bool {
        self.run_dir(folder).is_none_or(|dir| layout::is_trained(&dir))
    }

    /// True when the piece's result file is written.
    pub fn is_done(&self, folder: &Layout) -> bool {
        match self {
            Self::Baselines(seed) => folder.baselines_file(*seed).is_file(),
            Self::SharedPlanners => folder.shared_planners_file().is_file(),
            _ => self.run_dir(folder).is_some_and(|dir| layout::is_evaluated(&dir)),
        }
    }

    /// The piece whose trained policy this one's evaluation plays besides its own: the case
    /// whose adversary it plays, when that is another case (case II plays case IV's).
    pub fn needs(&self) -> Option<Self> {
        match self {
            Self::Case(id) => id.adversary_run().filter(|a| a != id).map(Self::Case),
            _ => None,
        }
    }
}

impl fmt::Display for Piece {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Baselines(seed) => write!(f, "baselines_seed_{seed}"),
            Self::Case(id) => write!(f, "case_{}_seed_{}", id.case.name().to_ascii_lowercase(), id.seed),
            Self::General(seed) => write!(f, "general_seed_{seed}"),
            Self::Shared(seed) => write!(f, "shared_seed_{seed}"),
            Self::SharedPlanners => f.write_str(SHARED_PLANNERS),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_bad_ids_say_what_is_expected() {
        for piece in [
            Piece::Baselines(0),
            Piece::Case(RunId { case: Case::Ii, seed: 2 }),
            Piece::Case(RunId { case: Case::Iv, seed: 0 }),
            Piece::General(11),
            Piece::Shared(2),
            Piece::SharedPlanners,
        ] {
            assert_eq!(Piece::parse(&piece.to_string()).unwrap(), piece);
        }
        assert_eq!(Piece::parse("case_ii_seed_1").unwrap().needs().unwrap().to_string(), "case_iv_seed_1");
        for bad in ["case_v_seed_0", "general_seed_x", "baselines", "trained_seed_0"] {
            let msg = Piece::parse(bad).unwrap_err().to_string();
            assert!(msg.contains(bad) || msg.contains("case"), "{bad}: {msg}");
        }
    }
}
