//! Fitting a scenario to a trained policy: the observation and actions its manifest was trained
//! with, and, for a plain map, the team it was trained with. Every change is said as a note, and
//! what cannot be fitted is refused with the manifest's reason before anything plays.

use crate::scenario::{Role, Scenario};
use crate::train::PolicyManifest;
use crate::{Error, Result};

/// Where a fitted scenario's team comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeamSource {
    /// The agents and roles as drawn (a scenario file, the page, Python): a policy that was
    /// trained for another team is refused.
    AsDrawn,
    /// A plain map: the map's first start digits play when it has more than the policy was
    /// trained with (as the case studies do: case I's two searchers on a three-agent map), and the
    /// manifest's roles when the counts match. A shared policy plays the map's team as drawn.
    FromManifest,
}

/// A scenario made to fit a policy, and what was changed to fit it.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The scenario the policy plays.
    pub scenario: Scenario,
    /// Each change, in words (`"policy has 2 agents: the map's first 2 start digits play"`).
    pub notes: Vec<String>,
}

/// `scenario` with the team `team` asks for, for the policy `name` with `manifest`.
pub fn fit_team(scenario: &Scenario, manifest: &PolicyManifest, name: &str, team: TeamSource) -> Result<Fitted> {
    let mut scenario = scenario.clone();
    let mut notes = Vec::new();
    if team == TeamSource::AsDrawn || manifest.shared.is_some() {
        // One network plays every searcher (and one every adversary): the team plays as drawn.
        return Ok(Fitted { scenario, notes });
    }
    let n = manifest.n_agents;
    if n < scenario.n_agents() {
        let map = scenario.map.with_starts(scenario.map.starts()[..n].to_vec()).map_err(Error::Map)?;
        let roles = scenario.roles[..n].to_vec();
        scenario = Scenario::new(&scenario.name, map, roles, scenario.env.clone(), scenario.seed)?;
        notes.push(format!("{name} has {n} agents: the map's first {n} start digits play"));
    }
    if n == scenario.n_agents() {
        let roles = (0..n)
            .map(|i| if manifest.adversary_agents.contains(&i) { Role::Adversary } else { Role::Cooperative })
            .collect();
        scenario = Scenario::new(&scenario.name, scenario.map.clone(), roles, scenario.env.clone(), scenario.seed)?;
        if !manifest.adversary_agents.is_empty() {
            let digits = start_digits(&manifest.adversary_agents);
            notes.push(format!("roles from {name}'s manifest: start digit {digits} is the adversary"));
        }
    }
    Ok(Fitted { scenario, notes })
}

/// `scenario` with the observation and the actions the policy `name` was trained with (a note
/// when the observation changes), checked against the manifest for `role`: the side it has
/// weights for, the observation's size, the team and which agents it drives.
pub fn fit_policy(scenario: &Scenario, manifest: &PolicyManifest, name: &str, role: Role) -> Result<Fitted> {
    let mut scenario = scenario.clone();
    let mut notes = Vec::new();
    if manifest.observation != scenario.env.observation {
        notes.push(format!("{name} plays with the {:?} observation of its manifest", manifest.observation));
        scenario.env.observation = manifest.observation;
    }
    scenario.env.stay_action = manifest.n_actions == 5;
    match (&manifest.shared, role) {
        (Some(shared), Role::Cooperative) => scenario.env.plan_around = shared.distribution.plan_around,
        (Some(shared), Role::Adversary) => scenario.env.trap_aim = shared.distribution.trap_aim,
        (None, _) => {}
    }
    check_agents(manifest, name, role, &scenario)?;
    manifest.check_fits(&scenario, role, name)?;
    Ok(Fitted { scenario, notes })
}

/// Every agent of `role` in the scenario must be one the policy has a network for (a shared
/// policy has one network for all of them).
pub fn check_agents(manifest: &PolicyManifest, name: &str, role: Role, scenario: &Scenario) -> Result<()> {
    if manifest.shared.is_some() {
        return Ok(());
    }
    let (trained, side) = match role {
        Role::Cooperative => (&manifest.coop_agents, "cooperative"),
        Role::Adversary => (&manifest.adversary_agents, "adversary"),
    };
    if trained.is_empty() || manifest.n_agents != scenario.n_agents() {
        // The manifest's own check says that more plainly.
        return Ok(());
    }
    let here = scenario.roles.iter().enumerate().filter(|(_, r)| **r == role).map(|(i, _)| i);
    if let Some(stray) = here.into_iter().find(|i| !trained.contains(i)) {
        return Err(Error::Weights(format!(
            "policy `{name}` was trained for {side} agents {}, but agent {} is {side} here",
            start_digits(trained),
            stray + 1
        )));
    }
    Ok(())
}

/// Agent indices as the start digits a person sees (`1, 2`).
fn start_digits(agents: &[usize]) -> String {
    agents.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(", ")
}
