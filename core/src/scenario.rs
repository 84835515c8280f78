//! Scenarios: a map plus the roles of its start cells, the target mode, the reward structure,
//! the observation mode and the episode settings, with the paper's defaults in one constructor.
//!
//! The file format is TOML or JSON with the fields of [`ScenarioFile`]; the map is a path (resolved
//! by the front end, since the core reads no files) or inline text.

use serde::{Deserialize, Serialize};

use crate::map::Map;
use crate::{Error, Result};

/// Which side an agent plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// A searcher of the cooperative team.
    Cooperative,
    /// An adversary that tries to slow the team down.
    Adversary,
}

/// Where the targets are in each episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "mode")]
pub enum TargetMode {
    /// At the map's letters every episode.
    Fixed,
    /// Uniformly over reachable free cells every episode (SPEC 1.3, the reference default).
    Random,
    /// Uniformly within the open box |dr| < radius, |dc| < radius around each letter (SPEC 1.3).
    Box {
        /// Half-width of the box, at least 1.
        radius: u16,
    },
}

/// The reward structure of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardStructure {
    /// Table I: time penalty, target finds, completion, and the adversary's distance reward (Eq. 4).
    Baseline,
    /// Table III: the coverage rewards of Eqs. 5 and 6; episodes run to their length.
    Coverage,
}

/// What an agent observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObsMode {
    /// SPEC 1.7 with four independent wall bits: 17 values for 3 agents and 2 targets.
    Reference,
    /// An egocentric window of walls and own visits, plus the board and neighbour offsets.
    Local,
    /// The team's memory: an egocentric window of walls and the team's visits, which moves lead
    /// towards the nearest reachable cell the team has not visited, the share of such cells in each
    /// direction, plus the board and neighbour offsets.
    Memory,
    /// The same length for any team: windows of walls, of the team's visits as told, of the visits
    /// the agent trusts and of the other agents, the memory summary of what it was told and of what
    /// it trusts, the shares of targets told and trusted found, and the position. Nothing indexed by
    /// agent, so one network plays every searcher of any team.
    Channels,
}

impl ObsMode {
    /// The name scenario files, manifests and messages use: `reference`, `local`, `memory`, `channels`.
    pub fn name(self) -> &'static str {
        match self {
            ObsMode::Reference => "reference",
            ObsMode::Local => "local",
            ObsMode::Memory => "memory",
            ObsMode::Channels => "channels",
        }
    }
}

/// Environment settings, independent of the map. A scenario file gives only what differs from
/// the paper's settings ([`EnvConfig::paper`] of its reward structure); the rest is filled in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "EnvFile")]
pub struct EnvConfig {
    /// Where targets are placed each episode.
    pub targets: TargetMode,
    /// Which reward structure computes the rewards.
    pub reward: RewardStructure,
    /// Which observation vector the agents get.
    pub observation: ObsMode,
    /// Steps after which an episode is truncated.
    pub episode_length: u32,
    /// Probability that an agent's action is replaced by a uniform random one (SPEC 1.4).
    pub random_transition: f32,
    /// Whether adversaries standing on a missing target falsify the team board (DECISIONS).
    pub spoofing: bool,
    /// Whether a fifth action, stay, exists.
    pub stay_action: bool,
    /// Whether the episode terminates once the cooperative agents have found every target.
    pub stop_when_found: bool,
    /// How far (Chebyshev, cells) agents exchange what they know, with lines of wall between
    /// them blocking (`env::comms`); `None`, the default, is unlimited: one shared team knowledge,
    /// as in the paper.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comm_radius: Option<u16>,
    /// Whether adversaries in range also claim the cells they stand on as visited by the team
    /// (their spoofed targets are claimed whenever `spoofing` is on).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub falsify: bool,
    /// Whether a message carries its sender's role, so a receiver can tell teammates from adversaries.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub roles_known: bool,
    /// Whether a searcher's territory in the channels observation plans its way round the agents
    /// right beside it, as frontier does (`env::territory`); a shared policy records which it
    /// learned with, and playing it sets this to match.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub plan_around: bool,
    /// Whether an adversary's pursuit in the channels observation leads where the trapping
    /// adversary aims (`map::holds`: a searcher in a corridor, else a doorway worth holding) instead
    /// of to the nearest searcher; a shared policy records which its adversary learned with, and
    /// playing it sets this to match.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub trap_aim: bool,
}

/// The `[env]` table as written: every field optional.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvFile {
    targets: Option<TargetMode>,
    reward: Option<RewardStructure>,
    observation: Option<ObsMode>,
    episode_length: Option<u32>,
    random_transition: Option<f32>,
    spoofing: Option<bool>,
    stay_action: Option<bool>,
    stop_when_found: Option<bool>,
    comm_radius: Option<u16>,
    falsify: Option<bool>,
    roles_known: Option<bool>,
    plan_around: Option<bool>,
    trap_aim: Option<bool>,
}

impl From<EnvFile> for EnvConfig {
    fn from(f: EnvFile) -> Self {
        let paper = EnvConfig::paper(f.reward.unwrap_or(RewardStructure::Baseline));
        Self {
            targets: f.targets.unwrap_or(paper.targets),
            reward: paper.reward,
            observation: f.observation.unwrap_or(paper.observation),
            episode_length: f.episode_length.unwrap_or(paper.episode_length),
            random_transition: f.random_transition.unwrap_or(paper.random_transition),
            spoofing: f.spoofing.unwrap_or(paper.spoofing),
            stay_action: f.stay_action.unwrap_or(paper.stay_action),
            stop_when_found: f.stop_when_found.unwrap_or(paper.stop_when_found),
            comm_radius: f.comm_radius,
            falsify: f.falsify.unwrap_or(paper.falsify),
            roles_known: f.roles_known.unwrap_or(paper.roles_known),
            plan_around: f.plan_around.unwrap_or(paper.plan_around),
            trap_aim: f.trap_aim.unwrap_or(paper.trap_aim),
        }
    }
}

impl Default for EnvConfig {
    /// The paper's settings with the baseline reward.
    fn default() -> Self {
        EnvConfig::paper(RewardStructure::Baseline)
    }
}

impl EnvConfig {
    /// The paper's settings for a reward structure (SPEC 4.8, DECISIONS).
    ///
    /// The episode length is 500 (ME's default): the reference's 50000 could not finish one
    /// episode within its own default training length (SPEC 4.5).
    pub fn paper(reward: RewardStructure) -> Self {
        Self {
            targets: TargetMode::Fixed,
            reward,
            observation: ObsMode::Reference,
            episode_length: 500,
            random_transition: 0.1,
            spoofing: true,
            stay_action: false,
            stop_when_found: reward == RewardStructure::Baseline,
            comm_radius: None,
            falsify: false,
            roles_known: false,
            plan_around: false,
            trap_aim: false,
        }
    }

    /// Whether each agent keeps its own copy of the team's knowledge: with a finite radius, or
    /// with adversaries that falsify visits. Otherwise the team shares one, as in the paper.
    pub fn keeps_copies(&self) -> bool {
        self.comm_radius.is_some() || self.falsify
    }

    /// Number of discrete actions: 4 moves, plus stay when enabled.
    pub fn n_actions(&self) -> usize {
        if self.stay_action { 5 } else { 4 }
    }

    fn check(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.random_transition) {
            return Err(scenario_err("random_transition", "must be between 0 and 1"));
        }
        if self.episode_length == 0 {
            return Err(scenario_err("episode_length", "must be at least 1"));
        }
        if let TargetMode::Box { radius: 0 } = self.targets {
            return Err(scenario_err("targets.radius", "must be at least 1"));
        }
        Ok(())
    }
}

/// A validated scenario: everything needed to build environments.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// A short name (file stem or given name).
    pub name: String,
    /// The map.
    pub map: Map,
    /// The role of each start digit, index `i` for digit `i + 1`.
    pub roles: Vec<Role>,
    /// Environment settings.
    pub env: EnvConfig,
    /// Master seed.
    pub seed: u64,
}

impl Scenario {
    /// A scenario with the paper's settings: the first `map.starts().len() - adversaries` starts are
    /// cooperative and the rest adversaries.
    pub fn paper(name: &str, map: Map, adversaries: usize, reward: RewardStructure) -> Result<Self> {
        let n = map.starts().len();
        if adversaries >= n {
            return Err(scenario_err("roles", &format!("{adversaries} adversaries leave no cooperative agent of {n}")));
        }
        let roles = (0..n).map(|i| if i + adversaries < n { Role::Cooperative } else { Role::Adversary }).collect();
        Self::new(name, map, roles, EnvConfig::paper(reward), 0)
    }

    /// Builds and checks a scenario.
    pub fn new(name: &str, map: Map, roles: Vec<Role>, env: EnvConfig, seed: u64) -> Result<Self> {
        env.check()?;
        if roles.len() != map.starts().len() {
            return Err(scenario_err(
                "roles",
                &format!("{} roles given but the map has {} start digits", roles.len(), map.starts().len()),
            ));
        }
        if !roles.contains(&Role::Cooperative) {
            return Err(scenario_err("roles", "at least one agent must be cooperative"));
        }
        Ok(Self { name: name.to_owned(), map, roles, env, seed })
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.roles.len()
    }

    /// Indices of the cooperative agents.
    pub fn cooperative(&self) -> Vec<usize> {
        self.agents_with(Role::Cooperative)
    }

    /// Indices of the adversaries.
    pub fn adversaries(&self) -> Vec<usize> {
        self.agents_with(Role::Adversary)
    }

    fn agents_with(&self, role: Role) -> Vec<usize> {
        self.roles.iter().enumerate().filter(|(_, r)| **r == role).map(|(i, _)| i).collect()
    }

    /// The scenario as a file, with the map inline.
    pub fn to_file(&self) -> ScenarioFile {
        ScenarioFile {
            name: Some(self.name.clone()),
            map: None,
            map_inline: Some(self.map.to_text()),
            roles: self.roles.clone(),
            env: self.env.clone(),
            seed: self.seed,
        }
    }
}

/// The scenario file format (TOML or JSON).
///
/// ```toml
/// name = "map_a"
/// map = "map_a.txt"            # relative to the scenario file; or map_inline = """..."""
/// roles = ["cooperative", "cooperative", "adversary"]
/// seed = 0
/// [env]
/// targets = { mode = "fixed" } # or { mode = "random" } or { mode = "box", radius = 3 }
/// reward = "baseline"          # or "coverage"
/// observation = "reference"    # or "local", "memory" or "channels"
/// episode_length = 500
/// random_transition = 0.1
/// spoofing = true
/// stay_action = false
/// stop_when_found = true
/// comm_radius = 4              # absent: unlimited (the paper's shared knowledge)
/// falsify = false              # adversaries also claim the cells they stand on as visited
/// roles_known = false          # messages carry their sender's role
/// plan_around = false          # a searcher's territory plans round the agents beside it (channels)
/// trap_aim = false             # an adversary's pursuit leads where the trapping adversary aims (channels)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A short name; defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Path of a map file, relative to the scenario file.
    #[serde(default)]
    pub map: Option<String>,
    /// The map text itself.
    #[serde(default)]
    pub map_inline: Option<String>,
    /// Role of each start digit.
    pub roles: Vec<Role>,
    /// Environment settings; missing ones are the paper's.
    #[serde(default)]
    pub env: EnvConfig,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
}

impl ScenarioFile {
    /// Parses TOML, or JSON when the text starts with `{`; an error names the field, what was
    /// there and what it expects, in plain words, with the line where the parser gives one.
    pub fn parse(text: &str) -> Result<Self> {
        if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| {
                let at = format!("line {}, column {}", e.line(), e.column());
                match serde_json::from_str::<serde_json::Value>(text) {
                    Ok(value) => field_error(&value).unwrap_or_else(|| scenario_err("(json)", &format!("{at}: {e}"))),
                    Err(_) => scenario_err("(json)", &format!("{at}: {e}")),
                }
            })
        } else {
            toml::from_str(text).map_err(|e| {
                // Read straight into JSON's plain data, so no second TOML data model is built.
                let value = toml::from_str::<serde_json::Value>(text).ok();
                let plain = value.as_ref().and_then(field_error);
                plain.unwrap_or_else(|| scenario_err("(toml)", e.message())).with_span(text, e.span())
            })
        }
    }

    /// Serialises as TOML.
    pub fn to_toml(&self) -> String {
        // Serialising plain data structs to TOML cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Validates the file with its map (already read by the caller when `map` is a path).
    pub fn build(self, default_name: &str, map: Map) -> Result<Scenario> {
        let name = self.name.unwrap_or_else(|| default_name.to_owned());
        Scenario::new(&name, map, self.roles, self.env, self.seed)
    }
}

/// What each field of a scenario file expects, in plain words.
const EXPECTED: &[(&str, &str)] = &[
    ("name", "a string"),
    ("map", "a string: the map file's path, relative to the scenario file"),
    ("map_inline", "a string: the map's text"),
    ("roles", "a list with one role per start digit, each \"cooperative\" or \"adversary\""),
    ("seed", "a whole number, 0 or more"),
    ("env", "a table of environment settings"),
    ("env.targets", "{ mode = \"fixed\" }, { mode = \"random\" } or { mode = \"box\", radius = N }"),
    ("env.reward", "\"baseline\" or \"coverage\""),
    ("env.observation", "\"reference\", \"local\" or \"memory\""),
    ("env.episode_length", "a whole number of steps, at least 1"),
    ("env.random_transition", "a number between 0 and 1"),
    ("env.spoofing", "true or false"),
    ("env.stay_action", "true or false"),
    ("env.stop_when_found", "true or false"),
    ("env.comm_radius", "a whole number of cells, 0 or more (leave it out for unlimited)"),
    ("env.falsify", "true or false"),
    ("env.roles_known", "true or false"),
    ("env.plan_around", "true or false"),
    ("env.trap_aim", "true or false"),
];

/// The first field of `value` (the file read as plain data) that does not have the type its
/// field needs, or that is unknown or missing, as an error in plain words.
fn field_error(value: &serde_json::Value) -> Option<Error> {
    use serde_json::Value;
    fn fits<T: serde::de::DeserializeOwned>(v: &Value) -> bool {
        serde_json::from_value::<T>(v.clone()).is_ok()
    }
    let bad = |field: &str, got: &Value| {
        let expected = EXPECTED.iter().find(|(f, _)| *f == field).map_or("", |(_, e)| e);
        let got = match got {
            Value::String(s) => format!("the string {s:?}"),
            other => other.to_string(),
        };
        Some(scenario_err(field, &format!("got {got}, expected {expected}")))
    };
    let top = value.as_object()?;
    for (key, v) in top {
        let ok = match key.as_str() {
            "name" | "map" | "map_inline" => fits::<Option<String>>(v),
            "roles" => fits::<Vec<Role>>(v),
            "seed" => fits::<u64>(v),
            "env" => {
                let Some(env) = v.as_object() else { return bad("env", v) };
                for (k, ev) in env {
                    let field = format!("env.{k}");
                    let ok = match k.as_str() {
                        "targets" => fits::<TargetMode>(ev),
                        "reward" => fits::<RewardStructure>(ev),
                        "observation" => fits::<ObsMode>(ev),
                        "episode_length" => fits::<u32>(ev),
                        "random_transition" => fits::<f32>(ev),
                        "spoofing" | "stay_action" | "stop_when_found" | "falsify" | "roles_known" | "plan_around"
                        | "trap_aim" => fits::<bool>(ev),
                        "comm_radius" => fits::<u16>(ev),
                        _ => {
                            let known: Vec<&str> =
                                EXPECTED.iter().filter_map(|(f, _)| f.strip_prefix("env.")).collect();
                            return Some(scenario_err(
                                &field,
                                &format!("unknown setting; the settings are {}", known.join(", ")),
                            ));
                        }
                    };
                    if !ok {
                        return bad(&field, ev);
                    }
                }
                true
            }
            _ => {
                let known: Vec<&str> = EXPECTED.iter().map(|(f, _)| *f).filter(|f| !f.contains('.')).collect();
                return Some(scenario_err(key, &format!("unknown field; a scenario has {}", known.join(", "))));
            }
        };
        if !ok {
            return bad(key, v);
        }
    }
    if !top.contains_key("roles") {
        let expected = EXPECTED.iter().find(|(f, _)| *f == "roles").map_or("", |(_, e)| e);
        return Some(scenario_err("roles", &format!("missing; expected {expected}")));
    }
    None
}

fn scenario_err(field: &str, reason: &str) -> Error {
    Error::Scenario { field: field.to_owned(), reason: reason.to_owned() }
}

impl Error {
    fn with_span(self, text: &str, span: Option<std::ops::Range<usize>>) -> Self {
        match (self, span) {
            (Error::Scenario { field, reason }, Some(span)) => {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                Error::Scenario { field: format!("{field} line {line}"), reason }
            }
            (e, _) => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "#####\n#1 A#\n#2 3#\n#####\n";

    #[test]
    fn toml_round_trip() {
        let map = Map::parse(MAP).unwrap();
        let s = Scenario::paper("t", map.clone(), 1, RewardStructure::Coverage).unwrap();
        assert_eq!(s.roles, vec![Role::Cooperative, Role::Cooperative, Role::Adversary]);
        let text = s.to_file().to_toml();
        let back = ScenarioFile::parse(&text).unwrap().build("x", map).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn a_scenario_file_needs_only_what_differs_from_the_paper() {
        let file = ScenarioFile::parse("roles = [\"cooperative\"]\n[env]\nreward = \"coverage\"\n").unwrap();
        assert_eq!(file.env, EnvConfig::paper(RewardStructure::Coverage));
        assert!(!file.env.stop_when_found, "the coverage reward's own default");
        let file = ScenarioFile::parse("roles = [\"cooperative\"]\n").unwrap();
        assert_eq!(file.env, EnvConfig::paper(RewardStructure::Baseline));
        let err = ScenarioFile::parse("roles = [\"cooperative\"]\n[env]\nrewards = 1\n").unwrap_err();
        assert!(err.to_string().contains("env.rewards") && err.to_string().contains("unknown setting"), "{err}");
    }

    #[test]
    fn errors_say_in_plain_words_what_a_field_expects() {
        let err = ScenarioFile::parse(r#"{"roles": ["cooperative"], "env": {"reward": 12}}"#).unwrap_err();
        assert_eq!(err.to_string(), "scenario field `env.reward`: got 12, expected \"baseline\" or \"coverage\"");
        let err = ScenarioFile::parse("roles = [\"pilot\"]\n").unwrap_err().to_string();
        assert!(err.contains("`roles line 1`") && err.contains("\"cooperative\" or \"adversary\""), "{err}");
        let err = ScenarioFile::parse("seed = 3\n").unwrap_err().to_string();
        assert!(err.contains("field `roles") && err.contains("missing; expected a list"), "{err}");
        let err = ScenarioFile::parse("roles = []\n[env]\nobservation = \"memry\"\n").unwrap_err().to_string();
        assert!(err.contains("env.observation") && err.contains("\"memory\""), "{err}");
    }

    #[test]
    fn errors_name_the_field() {
        let map = Map::parse(MAP).unwrap();
        let err = Scenario::new("t", map, vec![Role::Cooperative], EnvConfig::paper(RewardStructure::Baseline), 0)
            .unwrap_err();
        assert!(err.to_string().contains("roles"), "{err}");
        let err = ScenarioFile::parse("roles = [\"pilot\"]\n").unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
    }
}
