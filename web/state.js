// The page's one state object: what is drawn, what is chosen, what plays; the DOM only shows it.

/** Each board's size in pixels, alone and when two are shown side by side. */
export const BOARD_PX = 640;
export const COMPARE_PX = 380;
/** Steps per second of each position of the speed slider. */
export const SPEEDS = [1, 2, 5, 10, 20, 50, 200, Infinity];

export const state = {
  /** The map format's alphabet and limits, from the facade (`mapRules()`), set at start-up. */
  rules: null,
  /** The drawn map: a grid of map characters, the role of each start digit, scenario settings. */
  editor: { grid: [], roles: {}, env: null, name: 'page' },
  /** Every problem `validateMap` found in the drawn map (row, col, reason, message). */
  problems: [],
  /**
   * What the controls chose: the cooperative agents' policy, the adversaries' policy, compare
   * mode's second team policy (select values: a baseline's name, `pretrained:<folder>`,
   * `uploaded:<n>` or `trained`), the seed, the episode cap (`capSet` once a person set it),
   * the speed slider's position, the drawing tool, what the board overlays, the communication
   * radius (null: unlimited) and whose knowledge the board shows (`truth` or an agent's index).
   */
  choice: {
    cooperative: 'nearest', adversary: 'shadow', compare: 'frontier', comparing: false,
    seed: 7, cap: 500, capSet: false, speed: 3, tool: 'wall', trails: true, heatmap: false,
    radius: null, view: 'truth',
  },
  /**
   * The session: one board per team policy played (a second in compare mode), each
   * `{ policy, sim, frame }`, stepped in lockstep; empty until something plays.
   */
  session: { boards: [], playing: false, budget: 0, last: 0 },
  /**
   * The training run in the worker: its state (`idle`, `starting`, `training`, `paused`,
   * `stopped`, `done`, `error`), the curves' points (one per finished episode), its progress, and
   * whether the curves need drawing again.
   */
  training: {
    state: 'idle', points: [], totalSteps: 0, globalStep: 0, stepsPerSecond: 0, head: '-', dirty: true, cap: 500,
  },
  /** What the running evaluation plays, for its progress and result lines. */
  evaluating: '',
  /** What a shared link could not restore, said once start-up is over. */
  linkNote: null,
  /** Animation frames drawn since the page opened (the browser tests read it). */
  frames: 0,
};

/** The team policies of the boards: the team policy, and in compare mode the second one. */
export const teamPolicies = () => (state.choice.comparing ? [state.choice.cooperative, state.choice.compare] : [state.choice.cooperative]);
