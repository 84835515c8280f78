//! Experiments: the protocols every front end runs, so the CLI (`eval`, `reproduce`, `comms`,
//! `shared evaluate`), the page's Evaluate and Python's `evaluate` measure the same way. Front ends
//! keep flags, files, tables and figures; what is played, on which instantiations, and how it is
//! summed up lives here.
//!
//! - [`adversary`]: [`Adversary`], what the adversaries do, for every front end.
//! - [`general`]: the map-general policy's training and test maps.
//! - [`fit`]: a scenario made to fit a trained policy (its observation, actions and team).
//! - [`compare`]: team policies on one scenario against one adversary (`adversar eval`, the page).
//! - [`grid`]: one row of a grid (a team and an adversary over scenarios and seeds, with spread).
//! - [`comms`]: the communication grid's adversaries and a scenario at a radius.
//! - [`any_team`]: the shared searcher's grid cells (any team on any map, every opposition).
//! - [`held_out`]: the held-out grid, its rows, tables and verdicts.
//! - [`trained`]: [`TrainedPolicy`], a trained policy's manifest and weights, for every front end.
//! - [`validation`]: the set a shared searcher is measured on while it trains.

pub mod adversary;
pub mod any_team;
pub mod comms;
pub mod compare;
pub mod fit;
pub mod general;
pub mod grid;
pub mod held_out;
pub mod trained;
pub mod validation;

pub use adversary::Adversary;
pub use any_team::{
    FALSIFY_RADIUS, GRID_ADVERSARIES, Searcher, SharedPolicy, in_tables, play, play_goal, refit, scenario,
};
pub use comms::{COMMS_ADVERSARIES, at_radius};
pub use compare::{Comparison, OwnedPlayer, Player, compare};
pub use fit::{Fitted, TeamSource, check_agents, fit_policy, fit_team};
pub use grid::{Players, SeedRow, over_seeds};
pub use trained::{Manifest, TrainedPolicy};
