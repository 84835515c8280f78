//! What the page hands a Sim or an Evaluation: a drawn map with its roles, a scenario file, a
//! communication radius, a policy name; each refused with the field and the reason.

use adversar::baseline;
use adversar::{Map, Role, Scenario, ScenarioFile};

use crate::dto;
use crate::error::Failure;

/// The largest communication radius `setCommRadius` takes (more than any map's side).
pub const MAX_COMM_RADIUS: u16 = 1_000;

/// A communication radius from the page: a whole number of cells up to [`MAX_COMM_RADIUS`], or
/// none for unlimited.
pub(crate) fn comm_radius(radius: Option<f64>) -> Result<Option<u16>, Failure> {
    match radius {
        None => Ok(None),
        Some(r) if r.fract() == 0.0 && (0.0..=f64::from(MAX_COMM_RADIUS)).contains(&r) => Ok(Some(r as u16)),
        Some(r) => Err(Failure::Input(format!(
            "communication radius: {r} cells; give a whole number of cells from 0 to {MAX_COMM_RADIUS}, or none for \
             unlimited"
        ))),
    }
}

pub(crate) fn page_scenario(text: &str, roles: &[String]) -> Result<Scenario, Failure> {
    let map = Map::parse(text).map_err(adversar::Error::Map)?;
    let roles = roles
        .iter()
        .enumerate()
        .map(|(i, r)| dto::role_from_name(r).ok_or_else(|| Failure::Input(format!("roles[{i}]: unknown role {r:?}"))))
        .collect::<Result<Vec<Role>, _>>()?;
    let env = adversar::EnvConfig::paper(adversar::RewardStructure::Baseline);
    Ok(Scenario::new("page", map, roles, env, 0)?)
}

/// A scenario file (JSON or TOML) with its map inline, and its seed.
pub(crate) fn parse_scenario(text: &str) -> Result<(Scenario, u32), Failure> {
    let file = ScenarioFile::parse(text)?;
    let Some(inline) = file.map_inline.as_deref() else {
        return Err(Failure::Input("the scenario needs its map inline (`map_inline`) in the browser".into()));
    };
    let map = Map::parse(inline).map_err(adversar::Error::Map)?;
    let seed = u32::try_from(file.seed).map_err(|_| Failure::Input("seed: the page takes seeds below 2^32".into()))?;
    Ok((file.build("scenario", map)?, seed))
}

pub(crate) fn unknown_policy(name: &str) -> Failure {
    Failure::Input(format!("unknown policy {name:?} (known: {})", baseline::NAMES.join(", ")))
}
