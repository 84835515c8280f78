//! A Sim's timeline, hand play and inspection: a trajectory file played again, a seek back and
//! forth in the recorded episode, the agent a person plays, and what an agent sees and would do.

use adversar::env::Action;
use adversar::trajectory::Trajectory;
use adversar::{ObsMode, Role};

use super::SimState;
use crate::dto;
use crate::error::Failure;

impl SimState {
    /// A Sim that plays an exported or recorded episode again (`adversar-trajectory/1`), checked
    /// to replay as recorded before anything is shown.
    pub(super) fn from_trajectory(text: &str) -> Result<Self, Failure> {
        let t = Trajectory::parse(text)?;
        t.replay()?;
        let mut state = Self::build(t.scenario()?);
        state.timeline.imported = Some((t.cooperative.clone(), t.adversary.clone()));
        state.env_seed = t.env_seed;
        state.timeline.load(t.actions);
        state.restart(true);
        Ok(state)
    }

    /// The episode at step `step` of its recording: played again from the start.
    pub(super) fn seek(&mut self, step: u32) -> Result<(), Failure> {
        let length = self.timeline.length();
        let step = usize::try_from(step).unwrap_or(usize::MAX);
        if step > length {
            return Err(Failure::Input(format!("step {step}: the episode has {length} recorded steps")));
        }
        let actions = self.timeline.all_actions();
        self.restart(true);
        self.timeline.load(actions);
        while (self.env.info().t as usize) < step && self.step()? {}
        Ok(())
    }

    /// Agent `agent` is played by a person from now on (`None`: by its policy again); the steps
    /// recorded after this one are dropped, so the episode goes on as played now.
    pub(super) fn set_human(&mut self, agent: Option<u32>) -> Result<(), Failure> {
        let n = self.env.roles().len();
        let agent = match agent {
            Some(a) if (a as usize) < n => Some(a as usize),
            Some(a) => return Err(Failure::Input(format!("agent {a}: the map has agents 0 to {}", n - 1))),
            None => None,
        };
        if self.timeline.imported.is_some() && agent.is_some() {
            return Err(Failure::Input(
                "an imported episode plays as recorded; play it live to take an agent over".into(),
            ));
        }
        self.timeline.human = agent;
        self.timeline.branch(self.env.info().t as usize);
        Ok(())
    }

    /// The person's move for the agent they play, taken at the next step.
    pub(super) fn human_move(&mut self, action: u32) -> Result<(), Failure> {
        let n_actions = self.scenario.env.n_actions();
        if self.timeline.human.is_none() {
            return Err(Failure::Input("no agent is played by hand (setHuman first)".into()));
        }
        match Action::try_from(action).ok().filter(|&a| usize::from(a) < n_actions) {
            Some(a) => {
                self.timeline.branch(self.env.info().t as usize);
                self.timeline.set_move(a);
                Ok(())
            }
            None => Err(Failure::Input(format!(
                "action {action}: give 0 to {} (up, down, left, right{})",
                n_actions - 1,
                if n_actions == 5 { ", stay" } else { "" }
            ))),
        }
    }

    /// What agent `agent` sees and would do now (`Inspection`).
    pub(super) fn inspect(&self, agent: u32) -> Result<dto::Inspection, Failure> {
        let n = self.env.roles().len();
        let i = agent as usize;
        if i >= n {
            return Err(Failure::Input(format!("agent {agent}: the map has agents 0 to {}", n - 1)));
        }
        let cooperative = self.env.roles()[i] == Role::Cooperative;
        let policy = if cooperative { &self.coop } else { &self.adversary };
        let probs = if self.timeline.imported.is_some() { None } else { policy.action_probs(&self.env, i) };
        let t = self.env.info().t as usize;
        let last = t.checked_sub(1).and_then(|k| self.timeline.trajectory().actions.get(k)).map(|a| a[i]);
        let next = self.timeline.recorded_at(t).map(|a| a[i]);
        let p = self.env.positions()[i];
        let mode = self.scenario.env.observation;
        let window = (mode != ObsMode::Reference).then(|| {
            let r = adversar::env::LOCAL_RADIUS;
            let (rows, cols) = (self.env.map().rows() as i32, self.env.map().cols() as i32);
            let (row, col) = (i32::from(p.row), i32::from(p.col));
            [(row - r).max(0), (col - r).max(0), (row + r).min(rows - 1), (col + r).min(cols - 1)]
        });
        Ok(dto::Inspection {
            agent: i,
            policy: policy.name().to_owned(),
            probs,
            head_probs: if cooperative { self.head_probs.clone() } else { Vec::new() },
            last_action: last,
            next_action: next,
            window,
            observation: mode.name().to_owned(),
            goal: if self.timeline.imported.is_some() { None } else { policy.goal_choice(i) },
        })
    }
}
