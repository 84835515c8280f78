//! An episode's timeline on the page: every step's actions recorded as it is played (the
//! trajectory file the page exports), the recorded steps played again after the timeline was
//! scrubbed back or a file was imported (exactly: the core is deterministic), and the agent a
//! person plays, whose move the step waits for.

use adversar::env::{Action, Env};
use adversar::trajectory::{Recorder, Trajectory};

/// Where the next step's actions come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Next {
    /// The policies choose (and a person, for the agent they play).
    Policies,
    /// The recorded actions of this step are played again.
    Recorded,
    /// A person plays an agent and has not moved yet.
    Waiting,
    /// An imported episode has no step left.
    End,
}

/// The recording, the recorded actions ahead, and who plays by hand.
pub(crate) struct Timeline {
    recorder: Recorder,
    /// Every recorded action of the episode, `script[t]` for step `t + 1`: played again while the
    /// episode is before its end (after a seek back, or for an imported file).
    script: Vec<Vec<Action>>,
    /// Who played an imported episode (cooperative, adversary); no policy acts in one.
    pub(crate) imported: Option<(String, String)>,
    /// The agent a person plays.
    pub(crate) human: Option<usize>,
    /// The person's next move.
    pending: Option<Action>,
}

impl Timeline {
    pub(crate) fn new(recorder: Recorder) -> Self {
        Self { recorder, script: Vec::new(), imported: None, human: None, pending: None }
    }

    /// Starts recording a new episode; the recorded actions stay when `keep` (a seek).
    pub(crate) fn restart(&mut self, recorder: Recorder, keep: bool) {
        if !keep {
            self.script = if self.imported.is_some() { self.all_actions() } else { Vec::new() };
        }
        self.recorder = recorder;
        self.pending = None;
    }

    /// Recorded actions to play again from the start (an imported episode, or a seek).
    pub(crate) fn load(&mut self, actions: Vec<Vec<Action>>) {
        self.script = actions;
    }

    /// Where step `t + 1`'s actions come from.
    pub(crate) fn next(&self, t: usize) -> Next {
        if t < self.script.len() {
            Next::Recorded
        } else if self.imported.is_some() {
            Next::End
        } else if self.human.is_some() && self.pending.is_none() {
            Next::Waiting
        } else {
            Next::Policies
        }
    }

    /// After the policies chose: the recorded actions of step `t + 1`, or the person's move.
    pub(crate) fn fill(&mut self, t: usize, actions: &mut [Action]) {
        if let Some(recorded) = self.script.get(t) {
            actions.copy_from_slice(recorded);
        } else if let (Some(h), Some(a)) = (self.human, self.pending.take()) {
            actions[h] = a;
        }
    }

    /// Records a step taken.
    pub(crate) fn record(&mut self, actions: &[Action], env: &Env) {
        self.recorder.step(actions, env);
    }

    /// The person's next move.
    pub(crate) fn set_move(&mut self, action: Action) {
        self.pending = Some(action);
    }

    /// Every action recorded for the episode: what was played, or more where the timeline was
    /// scrubbed back.
    pub(crate) fn all_actions(&self) -> Vec<Vec<Action>> {
        self.recorded().to_vec()
    }

    /// The longer of what was played and what is recorded ahead.
    fn recorded(&self) -> &[Vec<Action>] {
        let played = &self.recorder.trajectory().actions;
        if self.script.len() > played.len() { &self.script } else { played }
    }

    /// The recorded actions of step `t + 1` (played or ahead), without copying the episode.
    pub(crate) fn recorded_at(&self, t: usize) -> Option<&[Action]> {
        self.recorded().get(t).map(Vec::as_slice)
    }

    /// The recorded episode's length in steps.
    pub(crate) fn length(&self) -> usize {
        self.script.len().max(self.recorder.steps())
    }

    /// Keeps the recorded steps up to `t` only, so the episode goes on from there as played now.
    pub(crate) fn branch(&mut self, t: usize) {
        self.script.truncate(t);
    }

    /// The episode recorded so far.
    pub(crate) fn trajectory(&self) -> &Trajectory {
        self.recorder.trajectory()
    }
}
