// The page's one state object and every store the page keeps: what is drawn, chosen, typed, playing and known; the DOM only shows it.

/** Each board's size in pixels, alone and when two are shown side by side. */
export const BOARD_PX = 640;
export const COMPARE_PX = 380;
/** Steps per second of each position of the speed slider. */
export const SPEEDS = [1, 2, 5, 10, 20, 50, 200, Infinity];

export const state = {
  /** The map format's alphabet and limits, from the facade (`mapRules()`), set at start-up. */
  rules: null,
  /** The facade's version, shown in the header. */
  version: '',
  /** The drawn map: a grid of map characters, the role of each start digit, scenario settings. */
  editor: { grid: [], roles: {}, env: null, name: 'page' },
  /** Every drawn map in order for undo and redo (`{ entry, key, press }`), and the place of the one shown. */
  history: { entries: [], at: -1 },
  /** Every problem `validateMap` found in the drawn map (row, col, reason, message). */
  problems: [],
  /** The maps shipped in `maps/` (names from `maps/index.json`). */
  maps: [],
  /**
   * What the controls chose: the cooperative agents' policy, the adversaries' policy, compare
   * mode's second team policy (select values: a baseline's name, `pretrained:<folder>`,
   * `uploaded:<n>` or `trained`), the seed, the episode cap (the one the next episode uses: sized
   * from the map until a person sets it, `capSet`),
   * the speed slider's position, the drawing tool, what the board overlays, the communication
   * radius (null: unlimited), whose knowledge the board shows (`truth` or an agent's index) and
   * the shipped map the Maps select names, the agent the inspector shows and the agent a person
   * plays (indices, null for none), and whether that person plays "you are the adversary".
   */
  choice: {
    cooperative: 'nearest', adversary: 'shadow', compare: 'frontier', comparing: false,
    seed: 7, cap: 500, capSet: false, speed: 3, tool: 'wall', trails: true, heatmap: false,
    radius: null, view: 'truth', map: '', inspect: null, human: null, versus: false,
  },
  /**
   * What is typed into the text fields: the size fields and the import text as they stand, and
   * the seed, cap and radius fields' text not yet committed by their change event (null: the
   * field shows the choice).
   */
  fields: { rows: '20', cols: '20', importText: '', seed: null, cap: null, radius: null },
  /**
   * The catalogue of trained policies by select value (`pretrained:<folder>`, `uploaded:<n>`,
   * `trained`), each `{ name, manifest (text), info (parsed in Rust), weights (bytes, fetched on
   * first use), file (the PolicyFile handle) }`; `revision` counts its changes, and `judged` caches
   * the option labels and the fit judgements for one map and revision (`key`).
   */
  policies: { learned: new Map(), revision: 0, judged: { key: null, labels: new Map(), unfit: new Map() } },
  /**
   * The session: one board per team policy played (a second in compare mode), each
   * `{ policy, sim, frame, inspection }` (an imported episode's board also `envSeed`), stepped in
   * lockstep; empty until something plays.
   */
  session: { boards: [], playing: false, budget: 0, last: 0 },
  /** How the last episode a person played ended, and against the policy's adversary ('' until it ends). */
  human: { result: '' },
  /** The GIF or WebM export under way (`'gif'`, `'webm'`), or null. */
  recording: null,
  /**
   * The training run in the worker: the settings of the next run (goal, observation, steps as
   * typed), which run it is (`run` counts them), its state (`idle`, `starting`, `training`,
   * `paused`, `stopped`, `done`, `error`, with `error` the message), the curves' points (one per
   * finished episode) and its progress (the rate over the last seconds of training, and over the
   * whole run, pauses left out).
   */
  training: {
    settings: { goal: 'search', observation: 'memory', steps: '30000' },
    run: 0, state: 'idle', error: '', points: [], totalSteps: 0, globalStep: 0, stepsPerSecond: 0, averageStepsPerSecond: 0, engine: '', head: '-', cap: 500,
  },
  /**
   * The evaluation in the worker: its episode count as typed, whether it runs, what it plays (in
   * words, and the select values of its teams, one per row, and of its adversary), the
   * instantiations asked for, its progress or error line, its table (the facade's
   * `EvaluationResult`, null until one is done) and whether the table shows every instantiation.
   */
  evaluation: {
    episodes: '12', running: false, what: '', teams: [], adversary: '', envs: 0, result: '', table: null, perInstantiation: false,
  },
  /** The status line: its text and whether it reports an error. */
  status: { text: '', error: false },
  /** What the cell under the pointer holds, in words ('' off the board). */
  hover: '',
  /** Whether the help dialog is open. */
  help: false,
  /** What a shared link could not restore, said once start-up is over. */
  linkNote: null,
  /** Animation frames drawn since the page opened (the browser tests read it). */
  frames: 0,
};

/** The team policies of the boards: the team policy, and in compare mode the second one. */
export const teamPolicies = () => (state.choice.comparing ? [state.choice.cooperative, state.choice.compare] : [state.choice.cooperative]);

/** Says `text` in the status line, as an error when `error`. */
export function setStatus(text, error = false) {
  state.status = { text, error };
}
