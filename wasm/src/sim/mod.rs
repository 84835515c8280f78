//! The `Sim` handle: one environment with a cooperative and an adversary policy, stepped by the page.
//!
//! Long-lived state stays here; the page calls `step` or `run` and then `frame` for a small copy to
//! draw (Game of Life's split). Every episode is decided by the seed: the environment draws from
//! it, the policies from their own streams of it, so the same seed replays the same episode.

use std::collections::VecDeque;

use adversar::baseline::{self, Policy};
use adversar::env::{Action, Env, TraceHash};
use adversar::experiment::Adversary;
use adversar::rng::{self, Rng};
use adversar::trajectory::Recorder;
use adversar::{ObsMode, Pos, Role, Scenario};
use wasm_bindgen::prelude::*;

use crate::dto::{self, Frame};
use crate::error::{Failure, into_js_error, to_js};
use crate::policy::PolicyFile;
use crate::timeline::{Next, Timeline};

mod replay;

use crate::scene::{comm_radius, page_scenario, parse_scenario, unknown_policy};

/// How many recent cells of each agent a frame carries.
const TRAIL: usize = 32;
/// The longest episode cap `setEpisodeLength` takes.
pub const MAX_EPISODE_LENGTH: u32 = 1_000_000;
/// Stream indices of the two policies' generators (the environment uses the seed itself).
const COOP_STREAM: u64 = 1;
const ADV_STREAM: u64 = 2;

/// A simulation the page drives: a scenario, its environment and the two policies.
#[wasm_bindgen]
pub struct Sim {
    state: SimState,
}

#[wasm_bindgen]
impl Sim {
    /// A simulation of a map in the reference text format; `roles[i]` is the role of start digit
    /// `i + 1` (`"cooperative"` or `"adversary"`). The paper's settings apply otherwise.
    #[wasm_bindgen(constructor)]
    pub fn new(map_text: &str, roles: Vec<String>) -> Result<Sim, JsValue> {
        SimState::from_map(map_text, &roles).map(|state| Sim { state }).map_err(into_js_error)
    }

    /// A simulation of a scenario file (JSON or TOML) whose map is inline (`map_inline`).
    #[wasm_bindgen(js_name = fromScenario)]
    pub fn from_scenario(text: &str) -> Result<Sim, JsValue> {
        SimState::from_scenario(text).map(|state| Sim { state }).map_err(into_js_error)
    }

    /// A simulation that plays a trajectory file (`adversar-trajectory/1`: `adversar eval --record N
    /// --trajectory`, or one this page exported) again, checked first to replay as recorded; it
    /// plays the recorded actions and stops where the recording ends.
    #[wasm_bindgen(js_name = fromTrajectory)]
    pub fn from_trajectory(text: &str) -> Result<Sim, JsValue> {
        SimState::from_trajectory(text).map(|state| Sim { state }).map_err(into_js_error)
    }

    /// The episode so far as a trajectory file (JSON), in the format `adversar eval --record`
    /// writes and `adversar replay` checks.
    #[wasm_bindgen(js_name = trajectoryJson)]
    pub fn trajectory_json(&self) -> String {
        self.state.timeline.trajectory().to_json()
    }

    /// Goes to step `step` of the recorded episode (back or forward), playing it again from the
    /// start; stepping on from there plays the recorded steps until they run out.
    pub fn seek(&mut self, step: u32) -> Result<(), JsValue> {
        self.state.seek(step).map_err(into_js_error)
    }

    /// Lets a person play agent `agent` (0-based; `undefined`: its policy plays it again): each
    /// step then waits for `humanMove`. The recorded steps after this one are dropped.
    #[wasm_bindgen(js_name = setHuman)]
    pub fn set_human(&mut self, agent: Option<u32>) -> Result<(), JsValue> {
        self.state.set_human(agent).map_err(into_js_error)
    }

    /// The person's move for the agent they play (0 up, 1 down, 2 left, 3 right, 4 stay where the
    /// scenario has it), taken by the next step.
    #[wasm_bindgen(js_name = humanMove)]
    pub fn human_move(&mut self, action: u32) -> Result<(), JsValue> {
        self.state.human_move(action).map_err(into_js_error)
    }

    /// What agent `agent` sees and would do now (see `Inspection` in the boundary types).
    pub fn inspect(&self, agent: u32) -> Result<JsValue, JsValue> {
        self.state.inspect(agent).map_err(into_js_error).and_then(|i| to_js(&i))
    }

    /// Chooses the policies by name and restarts the episode with the same seed.
    #[wasm_bindgen(js_name = setPolicies)]
    pub fn set_policies(&mut self, cooperative: &str, adversary: &str) -> Result<(), JsValue> {
        self.state.set_policies(cooperative, adversary).map_err(into_js_error)
    }

    /// Lets a trained policy play one side (`"cooperative"` or `"adversary"`) and restarts the
    /// episode with the same seed. Fails, naming what differs, when the file does not fit this
    /// scenario: observation mode or size, agent count, actions, heads, or which agents it drives.
    #[wasm_bindgen(js_name = usePolicy)]
    pub fn use_policy(&mut self, side: &str, policy: &PolicyFile) -> Result<(), JsValue> {
        self.state.use_policy(side, policy).map_err(into_js_error)
    }

    /// Sets the episode cap (steps after which an unfinished episode ends) and restarts the
    /// episode with the same seed; between 1 and `MAX_EPISODE_LENGTH`.
    #[wasm_bindgen(js_name = setEpisodeLength)]
    pub fn set_episode_length(&mut self, steps: u32) -> Result<(), JsValue> {
        if !(1..=MAX_EPISODE_LENGTH).contains(&steps) {
            return Err(into_js_error(Failure::Input(format!(
                "episode cap: {steps} steps; give between 1 and {MAX_EPISODE_LENGTH}"
            ))));
        }
        self.state.scenario.env.episode_length = steps;
        self.state.reset(self.state.seed);
        Ok(())
    }

    /// Sets the communication radius (`undefined` or `null`: unlimited, the paper's one shared
    /// knowledge) and restarts the episode with the same seed; a whole number of cells from 0 to
    /// `MAX_COMM_RADIUS`.
    #[wasm_bindgen(js_name = setCommRadius)]
    pub fn set_comm_radius(&mut self, radius: Option<f64>) -> Result<(), JsValue> {
        self.state.set_comm_radius(radius).map_err(into_js_error)
    }

    /// The communication radius in cells, `undefined` for unlimited.
    #[wasm_bindgen(getter, js_name = commRadius)]
    pub fn comm_radius(&self) -> Option<u16> {
        self.state.scenario.env.comm_radius
    }

    /// The episode cap in steps.
    #[wasm_bindgen(getter, js_name = episodeLength)]
    pub fn episode_length(&self) -> u32 {
        self.state.scenario.env.episode_length
    }

    /// Starts a new episode from `seed`.
    pub fn reset(&mut self, seed: u32) {
        self.state.reset(seed);
    }

    /// Takes one step; false when the episode was already over (nothing happens then).
    pub fn step(&mut self) -> Result<bool, JsValue> {
        self.state.step().map_err(into_js_error)
    }

    /// Takes up to `n` steps, stopping when the episode ends; returns how many were taken.
    pub fn run(&mut self, n: u32) -> Result<u32, JsValue> {
        let mut taken = 0;
        while taken < n && self.state.step().map_err(into_js_error)? {
            taken += 1;
        }
        Ok(taken)
    }

    /// A copy of what the page draws (see `Frame` in the facade's boundary types).
    pub fn frame(&self) -> Result<JsValue, JsValue> {
        to_js(&self.state.frame())
    }

    /// The trajectory hash of this episode so far, as 16 hex digits.
    #[wasm_bindgen(js_name = traceHash)]
    pub fn trace_hash(&self) -> String {
        format!("{:016x}", self.state.trace.value())
    }

    /// The scenario as JSON (map inline, seed of the current episode).
    #[wasm_bindgen(js_name = scenarioJson)]
    pub fn scenario_json(&self) -> String {
        self.state.scenario_json()
    }

    /// The map in the reference text format.
    #[wasm_bindgen(js_name = mapText)]
    pub fn map_text(&self) -> String {
        self.state.scenario.map.to_text()
    }

    /// Steps taken in this episode.
    #[wasm_bindgen(getter)]
    pub fn t(&self) -> u32 {
        self.state.env.info().t
    }

    /// True once the episode is over.
    #[wasm_bindgen(getter)]
    pub fn over(&self) -> bool {
        self.state.env.is_over()
    }
}

/// The simulation without any JS types, so its logic reads (and could be tested) as plain Rust.
pub(crate) struct SimState {
    scenario: Scenario,
    env: Env,
    coop: Box<dyn Policy>,
    adversary: Box<dyn Policy>,
    /// The head the cooperative policy plays (its name for classical baselines).
    head: String,
    coop_ids: Vec<usize>,
    adv_ids: Vec<usize>,
    /// The observation each side's trained policy reads (none for a classical policy).
    learned_obs: [Option<ObsMode>; 2],
    rngs: (Rng, Rng),
    actions: Vec<Action>,
    trails: Vec<VecDeque<Pos>>,
    trace: TraceHash,
    oracle: Option<u32>,
    seed: u32,
    /// The environment's seed: the page's seed, or an imported episode's.
    env_seed: u64,
    /// The recorded episode, the steps ahead, the agent a person plays.
    timeline: Timeline,
    /// The cooperative trained policy's head probabilities (its manifest's), empty for a baseline.
    head_probs: Vec<f64>,
}

impl SimState {
    fn from_map(text: &str, roles: &[String]) -> Result<Self, Failure> {
        Ok(Self::build(page_scenario(text, roles)?))
    }

    fn from_scenario(text: &str) -> Result<Self, Failure> {
        let (scenario, seed) = parse_scenario(text)?;
        let mut state = Self::build(scenario);
        state.reset(seed);
        Ok(state)
    }

    fn build(scenario: Scenario) -> Self {
        let seed = 0;
        let n = scenario.n_agents();
        let env = Env::new(&scenario, u64::from(seed));
        let recorder = Recorder::start(&scenario, &env, u64::from(seed), "nearest", "shadow");
        let mut state = Self {
            env,
            coop: policy("nearest"),
            adversary: policy("shadow"),
            head: "nearest".to_owned(),
            coop_ids: scenario.cooperative(),
            adv_ids: scenario.adversaries(),
            learned_obs: [None, None],
            rngs: seeded_rngs(seed),
            actions: vec![0; n],
            trails: vec![VecDeque::with_capacity(TRAIL); n],
            trace: TraceHash::new(),
            oracle: None,
            seed,
            env_seed: u64::from(seed),
            timeline: Timeline::new(recorder),
            head_probs: Vec::new(),
            scenario,
        };
        state.reset(seed);
        state
    }

    fn set_policies(&mut self, cooperative: &str, adversary: &str) -> Result<(), Failure> {
        // Both names are checked before either side changes, so a bad one leaves the Sim as it was.
        let coop = baseline::by_name(cooperative).ok_or_else(|| unknown_policy(cooperative))?;
        let choice = Adversary::parse(adversary).ok().filter(|a| !a.is_learned());
        let planner = choice.and_then(Adversary::planner).ok_or_else(|| unknown_policy(adversary))?;
        let adv = baseline::by_name(planner).ok_or_else(|| unknown_policy(adversary))?;
        (self.coop, self.adversary) = (coop, adv);
        self.timeline.imported = None;
        self.head_probs.clear();
        if let Some(choice) = choice {
            choice.apply(&mut self.scenario);
        }
        self.learned_obs = [None, None];
        self.head = cooperative.to_owned();
        self.reset(self.seed);
        Ok(())
    }

    fn set_comm_radius(&mut self, radius: Option<f64>) -> Result<(), Failure> {
        let radius = comm_radius(radius)?;
        self.scenario.env.comm_radius = radius;
        self.reset(self.seed);
        Ok(())
    }

    pub(crate) fn use_policy(&mut self, side: &str, file: &PolicyFile) -> Result<(), Failure> {
        let role = dto::role_from_name(side)
            .ok_or_else(|| Failure::Input(format!("side: {side:?} is neither \"cooperative\" nor \"adversary\"")))?;
        // A trained policy fixes what it observes: the simulation adopts it, unless the other
        // side's trained policy reads another observation (a goal searcher reads none).
        let wanted = file.observation();
        let (mine, other) = match role {
            Role::Cooperative => (0, 1),
            Role::Adversary => (1, 0),
        };
        if let Some(wanted) = wanted
            && let Some(theirs) = self.learned_obs[other].filter(|&o| o != wanted)
        {
            return Err(Failure::Input(format!(
                "policy `{}` reads the {} observation, but the other side's trained policy reads the {} one; \
                 choose policies of one observation",
                file.name(),
                wanted.name(),
                theirs.name()
            )));
        }
        let scenario = file.fit(&self.scenario, role)?;
        let (player, head) = file.player(role, &scenario)?;
        self.scenario = scenario;
        self.timeline.imported = None;
        self.learned_obs[mine] = wanted;
        match role {
            Role::Cooperative => {
                self.coop = player;
                self.head = head;
                self.head_probs = file.head_probs();
            }
            Role::Adversary => self.adversary = player,
        }
        self.reset(self.seed);
        Ok(())
    }

    fn reset(&mut self, seed: u32) {
        self.seed = seed;
        if self.timeline.imported.is_none() {
            self.env_seed = u64::from(seed);
        }
        self.restart(false);
    }

    /// A new episode from the environment's seed; the recorded actions stay when `keep` (a seek).
    fn restart(&mut self, keep: bool) {
        self.env = Env::new(&self.scenario, self.env_seed);
        self.rngs = seeded_rngs(self.seed);
        self.coop.reset(&self.env);
        self.adversary.reset(&self.env);
        self.trace = TraceHash::new();
        self.oracle = adversar::oracle::oracle_flow_time(&self.env);
        for (trail, &p) in self.trails.iter_mut().zip(self.env.positions()) {
            trail.clear();
            trail.push_back(p);
        }
        let (coop, adversary) = self.names();
        let recorder = Recorder::start(&self.scenario, &self.env, self.env_seed, &coop, &adversary);
        self.timeline.restart(recorder, keep);
    }

    /// Who plays each side, as the frame and the recording name them.
    fn names(&self) -> (String, String) {
        match &self.timeline.imported {
            Some(names) => names.clone(),
            None => (self.coop.name().to_owned(), self.adversary.name().to_owned()),
        }
    }

    fn step(&mut self) -> Result<bool, Failure> {
        if self.env.is_over() {
            return Ok(false);
        }
        let t = self.env.info().t as usize;
        if matches!(self.timeline.next(t), Next::Waiting | Next::End) {
            return Ok(false);
        }
        if self.timeline.imported.is_none() {
            // The policies act even where recorded actions are played again, so their memories and
            // streams stand where they stood when the step was first played.
            self.coop.act(&self.env, &self.coop_ids, &mut self.rngs.0, &mut self.actions);
            self.adversary.act(&self.env, &self.adv_ids, &mut self.rngs.1, &mut self.actions);
        }
        self.timeline.fill(t, &mut self.actions);
        self.env.step(&self.actions)?;
        self.timeline.record(&self.actions, &self.env);
        self.trace.record(self.env.positions());
        for (trail, &p) in self.trails.iter_mut().zip(self.env.positions()) {
            if trail.len() == TRAIL {
                trail.pop_front();
            }
            trail.push_back(p);
        }
        Ok(true)
    }

    fn frame(&self) -> Frame {
        let env = &self.env;
        let (cooperative, adversary) = self.names();
        let cell = |p: &Pos| [p.row, p.col];
        Frame {
            rows: env.map().rows(),
            cols: env.map().cols(),
            step: env.info().t,
            over: env.is_over(),
            flow_time: env.info().all_found_at,
            oracle: self.oracle,
            positions: env.positions().iter().map(cell).collect(),
            roles: env.roles().iter().map(|&r| dto::role_name(r).to_owned()).collect(),
            targets: env.targets().iter().map(cell).collect(),
            found_at: env.found_at().to_vec(),
            board: env.board().to_vec(),
            spoofed: env.board().iter().zip(env.found_at()).map(|(&b, f)| b && f.is_none()).collect(),
            visits: env.team_visits().to_vec(),
            trails: self.trails.iter().map(|t| t.iter().map(cell).collect()).collect(),
            cooperative,
            adversary,
            head: self.head.clone(),
            seed: self.seed,
            comm_radius: self.scenario.env.comm_radius,
            falsify: self.scenario.env.falsify,
            links: env.links().into_iter().map(|(a, b)| [a, b]).collect(),
            copies: env.copies().map(|_| (0..env.roles().len()).map(|i| self.copy_of(i)).collect()),
            recorded: self.timeline.length(),
            human: self.timeline.human,
            waiting: !env.is_over() && self.timeline.next(env.info().t as usize) == Next::Waiting,
            imported: self.timeline.imported.is_some(),
        }
    }

    /// Cooperative agent `i`'s copy of the team's knowledge; `None` for an adversary.
    fn copy_of(&self, i: usize) -> Option<dto::AgentCopy> {
        let env = &self.env;
        if env.roles()[i] != Role::Cooperative {
            return None;
        }
        let map = env.map();
        let visited = (0..map.rows())
            .flat_map(|row| (0..map.cols()).map(move |col| Pos::new(row, col)))
            .map(|p| map.is_free(p) && env.believes_visited(i, p, false))
            .collect();
        let wrong = env.false_claims(i);
        Some(dto::AgentCopy {
            visited,
            board: env.board_of(i).to_vec(),
            false_targets: wrong.targets,
            false_cells: wrong.cells.iter().map(|p| [p.row, p.col]).collect(),
        })
    }

    fn scenario_json(&self) -> String {
        let mut file = self.scenario.to_file();
        file.seed = u64::from(self.seed);
        // Plain data structs always serialise.
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }
}

/// The page's scenario of a drawn map: `roles[i]` for start digit `i + 1`, the paper's settings.
fn policy(name: &str) -> Box<dyn Policy> {
    // Only called with names from `baseline::NAMES`.
    baseline::by_name(name).expect("a baseline of that name exists")
}

fn seeded_rngs(seed: u32) -> (Rng, Rng) {
    (rng::stream(u64::from(seed), COOP_STREAM), rng::stream(u64::from(seed), ADV_STREAM))
}
