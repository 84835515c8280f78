//! Builds a core `Scenario` from what `parallel_env` and `VecEnv` are given: a scenario file's text
//! or a map's text, the number of adversaries, environment settings that override the paper's (or
//! the file's), and a seed; and the maps the module carries.
//!
//! Settings go through the core's own scenario-file reader, so a wrong one is refused with the
//! message a scenario file would get (`scenario field `env.reward`: got ..., expected ...`).

use adversar::map::{GenerateConfig, generate};
use adversar::{Map, RewardStructure, Scenario, ScenarioFile, rng};
use serde_json::{Map as JsonMap, Value, json};

use crate::error::{Failure, Result};

/// The project's own maps (`maps/`), compiled in so an installed wheel needs no checkout.
pub(crate) const MAPS: [(&str, &str); 3] = [
    ("training_room", include_str!("../../maps/training_room.txt")),
    ("map_a", include_str!("../../maps/map_a.txt")),
    ("map_b", include_str!("../../maps/map_b.txt")),
];

/// `Source`'s fields in order, as the handles' constructors take them and their pickles carry them.
pub(crate) type Args = (Option<String>, Option<String>, usize, String, Option<u64>);

/// What a scenario is built from; the Python layer has read any files already. A handle keeps it:
/// its pickle rebuilds the handle from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Source {
    /// A scenario file's text (TOML or JSON), or `None` for a plain map.
    pub scenario: Option<String>,
    /// The map's text: a plain map, or the map a scenario file names by path.
    pub map: Option<String>,
    /// With a plain map: the last `adversaries` start digits are adversaries.
    pub adversaries: usize,
    /// A JSON object of `[env]` settings that override the paper's or the file's.
    pub settings: String,
    /// The master seed, overriding the file's.
    pub seed: Option<u64>,
}

impl Source {
    /// The source of a constructor's arguments.
    pub fn new((scenario, map, adversaries, settings, seed): Args) -> Self {
        Self { scenario, map, adversaries, settings, seed }
    }

    /// The constructor's arguments again.
    pub fn args(&self) -> Args {
        (self.scenario.clone(), self.map.clone(), self.adversaries, self.settings.clone(), self.seed)
    }

    /// The validated scenario.
    pub fn build(&self) -> Result<Scenario> {
        let settings: JsonMap<String, Value> = serde_json::from_str(&self.settings)
            .map_err(|e| Failure::Input(format!("settings: {e}; expected a JSON object")))?;
        let mut scenario = match self.scenario.as_deref() {
            Some(text) => {
                let file = ScenarioFile::parse(text)?;
                let map_text = match (&file.map_inline, self.map.as_deref()) {
                    (Some(inline), _) => inline.clone(),
                    (None, Some(text)) => text.to_owned(),
                    (None, None) => {
                        return Err(Failure::Input(
                            "the scenario names its map by path; pass the scenario as a file path so the map \
                             can be read beside it, or inline the map (`map_inline`)"
                                .into(),
                        ));
                    }
                };
                let mut value = serde_json::to_value(&file).map_err(|e| Failure::Input(e.to_string()))?;
                if let Some(env) = value.get_mut("env").and_then(Value::as_object_mut) {
                    env.extend(settings);
                }
                let file = ScenarioFile::parse(&value.to_string())?;
                file.build("scenario", Map::parse(&map_text)?)?
            }
            None => {
                let text = self.map.as_deref().ok_or_else(|| Failure::Input("give a map or a scenario".into()))?;
                let map = Map::parse(text)?;
                // The core's paper scenario decides the roles (and refuses too many adversaries).
                let roles = Scenario::paper("map", map.clone(), self.adversaries, RewardStructure::Baseline)?.roles;
                // Only the given settings: the rest are the paper's for the chosen reward structure.
                let file = ScenarioFile::parse(&json!({ "roles": roles, "env": settings }).to_string())?;
                file.build("map", map)?
            }
        };
        if let Some(seed) = self.seed {
            scenario.seed = seed;
        }
        Ok(scenario)
    }
}

/// Map `index` of `adversar map generate --seed seed` (the same map, cell for cell), as text.
pub(crate) fn generated_map(seed: u64, index: u64, cfg: &GenerateConfig) -> Result<String> {
    Ok(generate(cfg, &mut rng::stream(seed, index))?.to_text())
}
