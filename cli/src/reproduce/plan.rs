//! The reproduction's plan: which case studies on which seeds, trained on which map and evaluated
//! on which maps (DECISIONS "Evaluation"), what the classical baselines play, the map-general
//! policy's generated maps, and the settings its output folder is bound to (`plan.json`).

use std::path::{Path, PathBuf};

use adversar::train::{Case, Distribution, Kickstart, Preset, SharedRecipe, TrainConfig};
use adversar::{Map, ObsMode, RewardStructure, Scenario};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::layout::{self, Layout};
use super::names::{BaselineSetting, Classical, MapRole};
use crate::cmd_shared::grid::GridSpec;

pub use adversar::experiment::general::{
    GENERAL_OBSERVATION, GENERAL_TEST_MAPS, GENERAL_TEST_SEED, GENERAL_TRAIN_MAPS, QUICK_GENERAL_STEPS, QUICK_STEPS,
    general_training,
};

/// One map of the plan: the 3-agent version (cases II-IV) and the 2-agent one (case I).
#[derive(Debug, Clone)]
pub struct PlanMap {
    /// Its part in the plan.
    pub role: MapRole,
    /// The file stem(s) it was read from.
    pub name: String,
    /// The map with three start digits.
    pub three: Map,
    /// The map with two start digits.
    pub two: Map,
    /// What the case policies observe on it (the plan's `--observation`).
    pub observation: ObsMode,
}

impl PlanMap {
    /// The base scenario of `case` on this map (paper settings and the plan's observation; the
    /// case transforms it).
    pub fn base(&self, case: Case) -> Result<Scenario> {
        let map = if case == Case::I { self.two.clone() } else { self.three.clone() };
        let mut base = Scenario::paper(&self.name, map, 0, RewardStructure::Baseline)?;
        base.env.observation = self.observation;
        Ok(base)
    }

    /// True for the paper's Map B (the paper's second column).
    pub fn is_map_b(&self) -> bool {
        self.role == MapRole::MapB
    }
}

/// One training run: a case on a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId {
    /// The case study.
    pub case: Case,
    /// The training seed.
    pub seed: u64,
}

impl RunId {
    /// Its folder under the output folder.
    pub fn dir(&self, folder: &Layout) -> PathBuf {
        folder.case_dir(self.case, self.seed)
    }

    /// The run whose learned adversary this run's inference plays (itself for cases III and IV,
    /// case IV's of the same seed for case II), if the case has one.
    pub fn adversary_run(&self) -> Option<RunId> {
        self.case.adversary_from().map(|case| RunId { case, seed: self.seed })
    }
}

/// Everything `adversar reproduce` will do.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Training settings of every case run.
    pub train: TrainConfig,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// The cases asked for, in table order.
    pub cases: Vec<Case>,
    /// The training runs in the order they run: case IV before case II (II plays IV's adversary).
    pub runs: Vec<RunId>,
    /// Training map first, then Map A and Map B.
    pub maps: Vec<PlanMap>,
    /// What the case policies observe.
    pub observation: ObsMode,
    /// The map-general policy's training settings, if it is part of the plan.
    pub general: Option<TrainConfig>,
    /// The output folder.
    pub folder: Layout,
    /// Step cap of every evaluation (the paper's 18000).
    pub cap: u32,
    /// The authors' reference maps, where found: the map-general policy is also tested on them.
    pub reference_maps: Option<PathBuf>,
    /// The shared searcher's training and held-out grid, if it is part of the plan.
    pub shared: Option<SharedPlan>,
}

/// Environment steps of each shared searcher (`pretrained/shared`'s recipe).
pub const SHARED_STEPS: u64 = SharedRecipe::SHIPPED_STEPS;
/// The longest an instantiation of the shared grid plays: a blocked cell plays all of it.
pub const SHARED_CAP: u32 = 3000;

/// How large the shared searcher's held-out grid is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SharedGrid {
    /// One map per family at 16x16, teams of 1 and 3, two instantiations, no reference maps:
    /// pipeline checks.
    Small,
    /// One map per family at 16, 20 and 32, teams of 1-4, three instantiations, the reference maps.
    Quick,
    /// Two maps per family at 16, 20 and 32, teams of 1-4, four instantiations, the reference maps.
    Full,
}

/// The shared searcher's part of the plan: one searcher and one adversary network per seed,
/// trained over the any-team distribution, the searcher kickstarted by frontier and the adversary
/// by the trapping adversary, then played on the grid.
#[derive(Debug, Clone)]
pub struct SharedPlan {
    /// Training settings of each seed.
    pub train: TrainConfig,
    /// What each seed's episodes are drawn from.
    pub distribution: Distribution,
    /// The searcher's kickstart.
    pub kickstart: Kickstart,
    /// The adversary's kickstart.
    pub adversary_kickstart: Kickstart,
    /// The held-out grid.
    pub grid: GridSpec,
    /// Whether the grid includes the reference maps (when they are found).
    pub reference: bool,
}

impl SharedPlan {
    /// The recipe each seed trains with.
    pub fn recipe(&self) -> SharedRecipe {
        SharedRecipe {
            train: self.train.clone(),
            distribution: self.distribution.clone(),
            kickstart: Some(self.kickstart.clone()),
            adversary_kickstart: Some(self.adversary_kickstart.clone()),
            validate_every: SharedRecipe::VALIDATE_EVERY,
        }
    }

    /// `pretrained/shared`'s recipe (`SharedRecipe::shipped`) over `steps`, played on `grid` with
    /// instantiations capped at `cap`.
    pub fn new(steps: u64, grid: SharedGrid, cap: u32) -> Self {
        let recipe = SharedRecipe::shipped(steps);
        let (Some(kickstart), Some(adversary_kickstart)) = (recipe.kickstart, recipe.adversary_kickstart) else {
            unreachable!("the shipped recipe teaches both sides")
        };
        let train = recipe.train;
        let families = adversar::map::Family::ALL.iter().map(|f| f.name().to_owned()).collect();
        let (maps, sizes, searchers, instantiations) = match grid {
            SharedGrid::Small => (1, vec![16], vec![1, 3], 2),
            SharedGrid::Quick => (1, vec![16, 20, 32], vec![1, 2, 3, 4], 3),
            SharedGrid::Full => (2, vec![16, 20, 32], vec![1, 2, 3, 4], 4),
        };
        let grid_spec = GridSpec {
            maps,
            sizes,
            families,
            searchers,
            instantiations,
            cap: cap.min(SHARED_CAP),
            seed: 0,
            paired_maps: true,
        };
        Self {
            train,
            distribution: recipe.distribution,
            kickstart,
            adversary_kickstart,
            grid: grid_spec,
            reference: grid != SharedGrid::Small,
        }
    }
}

/// The command-line choices the plan is made from.
#[derive(Debug, Clone)]
pub struct PlanArgs<'a> {
    /// Cases asked for.
    pub cases: Vec<Case>,
    /// How many seeds (0, 1, ...).
    pub seeds: u64,
    /// The training preset.
    pub preset: Preset,
    /// Steps per run instead of the preset's.
    pub steps: Option<u64>,
    /// What the case policies observe.
    pub observation: ObsMode,
    /// A folder of reference maps instead of our `maps/`.
    pub maps_from: Option<&'a Path>,
    /// Whether to train and test the map-general policy.
    pub general: bool,
    /// The output folder.
    pub out: &'a Path,
    /// Step cap of every evaluation.
    pub cap: u32,
    /// The reference maps folder, if found.
    pub reference_maps: Option<&'a Path>,
    /// The shared searcher's grid, if it is part of the plan.
    pub shared: Option<SharedGrid>,
}

impl Plan {
    /// The plan for `args`, its maps read from disk.
    pub fn new(args: &PlanArgs<'_>, repo: &Path) -> Result<Self> {
        let mut train = TrainConfig::preset(args.preset);
        if args.preset == Preset::Quick {
            train.total_steps = QUICK_STEPS;
        }
        let general = args.general.then(|| {
            let mut cfg = train.clone();
            cfg.n_envs = GENERAL_TRAIN_MAPS;
            cfg.total_steps = if args.preset == Preset::Quick { QUICK_GENERAL_STEPS } else { train.total_steps };
            if let Some(s) = args.steps {
                cfg.total_steps = s;
            }
            cfg
        });
        if let Some(s) = args.steps {
            train.total_steps = s;
        }
        let seeds: Vec<u64> = (0..args.seeds).collect();
        let order = Case::training_order(&args.cases);
        let runs = seeds.iter().flat_map(|&seed| order.iter().map(move |&case| RunId { case, seed })).collect();
        let mut cases = args.cases.clone();
        cases.sort_by_key(|c| *c as u8);
        cases.dedup();
        Ok(Self {
            train,
            seeds,
            cases,
            runs,
            maps: maps(args.maps_from, repo, args.observation)?,
            observation: args.observation,
            general,
            folder: Layout::new(args.out),
            cap: args.cap,
            reference_maps: args.reference_maps.map(Path::to_owned),
            shared: args.shared.map(|grid| SharedPlan::new(args.steps.unwrap_or(SHARED_STEPS), grid, args.cap)),
        })
    }

    /// Policy snapshots for the figures of training stages: early (10%) and middle (50%); the
    /// final stage is the trained policy itself.
    pub fn snapshots(&self) -> [u64; 2] {
        let t = self.train.total_steps;
        [(t / 10).max(1), (t / 2).max(1)]
    }

    /// The evaluation protocol at `seed`: the paper's instantiations up to the cap.
    pub fn eval(&self, seed: u64) -> adversar::eval::EvalConfig {
        adversar::eval::EvalConfig { cap: self.cap, ..adversar::eval::EvalConfig::paper(seed) }
    }

    /// The map the cases train on.
    pub fn training_map(&self) -> &PlanMap {
        &self.maps[0]
    }

    /// The folder of the map-general policy trained from `seed`.
    pub fn general_dir(&self, seed: u64) -> PathBuf {
        self.folder.general_dir(seed)
    }

    /// The folder of the shared searcher trained from `seed`.
    pub fn shared_dir(&self, seed: u64) -> PathBuf {
        self.folder.shared_dir(seed)
    }

    /// The folder whose learned adversary run `id`'s inference plays (its own where it has none).
    pub fn adversary_dir(&self, id: RunId) -> PathBuf {
        id.adversary_run().unwrap_or(id).dir(&self.folder)
    }

    /// The settings every run and evaluation in the output folder shares.
    pub fn settings(&self) -> Settings {
        Settings {
            preset: self.train.preset.name().into(),
            steps_per_run: self.train.total_steps,
            general_steps: self.general.as_ref().map(|g| g.total_steps),
            observation: self.observation,
            maps: self.maps.iter().map(|m| format!("{}={}", m.role.name(), m.name)).collect(),
            cap: self.cap,
            shared_steps: self.shared.as_ref().map(|s| s.train.total_steps),
            shared_grid: self.shared.as_ref().map(|s| s.grid.clone()),
            shared_recipe: self.shared.as_ref().map(|s| RecipeRecord {
                distribution: s.distribution.clone(),
                kickstart: s.kickstart.clone(),
                adversary_kickstart: s.adversary_kickstart.clone(),
            }),
        }
    }

    /// Binds the output folder to this plan's [`Settings`]: writes its `plan.json`, or checks the
    /// one already there, so that resuming never mixes runs made with other settings in one table.
    /// Seeds and cases may grow between invocations; the settings may not.
    pub fn claim_out(&self) -> Result<()> {
        let settings = self.check_out()?;
        layout::write_json(&self.folder.plan_file(), &settings)
    }

    /// Checks the output folder's `plan.json`, if any, against this plan, and returns the
    /// settings to record; writes nothing (tasks running side by side only read it).
    pub fn check_out(&self) -> Result<serde_json::Value> {
        let path = self.folder.plan_file();
        let mut now = serde_json::to_value(self.settings())?;
        if let Ok(text) = std::fs::read_to_string(&path) {
            let then: serde_json::Value =
                serde_json::from_str(&text).with_context(|| format!("{}: not a reproduction plan", path.display()))?;
            let fields = now.as_object_mut().context("settings are an object")?;
            for (key, value) in fields.iter_mut() {
                let old = then.get(key).unwrap_or(&serde_json::Value::Null);
                // Shared runs made before the recipe was recorded were made with another one.
                if key == "shared_recipe" && old.is_null() && !then["shared_steps"].is_null() {
                    anyhow::bail!(
                        "{}: its shared searchers were trained before the folder recorded their recipe (the \
                         adversary was taught by shadow then), so pass another --out, or remove runs/shared_seed_* \
                         and shared/ and set `shared_recipe` to keep the rest",
                        path.display()
                    );
                }
                // A part left out once (the map-general policy) may be added later, and kept.
                if value.is_null() {
                    *value = old.clone();
                } else if !old.is_null() && old != value {
                    anyhow::bail!(
                        "{}: field `{key}` is {old} there but {value} now; the runs in this folder were made \
                         with other settings, so pass another --out (or the same settings) to keep them",
                        path.display()
                    );
                }
            }
        }
        Ok(now)
    }
}

/// The classical cooperative policies beside every learned result.
pub const BASELINES: [Classical; 3] = [Classical::Random, Classical::Nearest, Classical::Frontier];
/// The settings the classical baselines play in.
pub const BASELINE_SETTINGS: [BaselineSetting; 2] = [BaselineSetting::Alone, BaselineSetting::Shadowed];

/// What a reproduction's output folder is bound to (its `plan.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// The training preset.
    pub preset: String,
    /// Environment steps of each case run.
    pub steps_per_run: u64,
    /// Environment steps of the map-general policy, if it is trained.
    pub general_steps: Option<u64>,
    /// What the case policies observe.
    pub observation: ObsMode,
    /// `role=name` of each map.
    pub maps: Vec<String>,
    /// Step cap of every evaluation.
    pub cap: u32,
    /// Environment steps of each shared searcher, if it is trained.
    #[serde(default)]
    pub shared_steps: Option<u64>,
    /// The shared searcher's held-out grid, if it is played.
    #[serde(default)]
    pub shared_grid: Option<GridSpec>,
    /// What the shared searchers were trained with, if they are trained.
    #[serde(default)]
    pub shared_recipe: Option<RecipeRecord>,
}

/// The shared searcher's recipe as `plan.json` records it (the parts a resume must not change).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecipeRecord {
    /// What its episodes are drawn from.
    pub distribution: Distribution,
    /// The searcher's kickstart.
    pub kickstart: Kickstart,
    /// The adversary's kickstart.
    pub adversary_kickstart: Kickstart,
}

/// Our `maps/` or the reference maps named in DECISIONS "Evaluation".
fn maps(maps_from: Option<&Path>, repo: &Path, observation: ObsMode) -> Result<Vec<PlanMap>> {
    let read = |path: PathBuf| crate::load::map(&path);
    let mut out = Vec::new();
    match maps_from {
        None => {
            for (role, stem) in
                [(MapRole::Training, "training_room"), (MapRole::MapA, "map_a"), (MapRole::MapB, "map_b")]
            {
                let map = read(repo.join("maps").join(format!("{stem}.txt")))?;
                out.push(PlanMap { role, name: stem.into(), three: map.clone(), two: map, observation });
            }
        }
        Some(dir) => {
            for (role, three, two) in [
                (MapRole::Training, "map350_2", "map340_2"),
                (MapRole::MapA, "map354_2", "map344_2"),
                (MapRole::MapB, "map356_2", "map346_2"),
            ] {
                let file = |stem: &str| dir.join(format!("{stem}_multi.txt"));
                out.push(PlanMap {
                    role,
                    name: format!("{three}/{two}"),
                    three: read(file(three)).context("--maps-from")?,
                    two: read(file(two)).context("--maps-from")?,
                    observation,
                });
            }
        }
    }
    Ok(out)
}
