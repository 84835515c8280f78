// The episode's timeline: every board's recorded episode scrubbed back and forth, stepped backwards, exported as a trajectory file and imported from one; it changes state and draws nothing.

import { Sim } from './pkg/adversar_wasm.js';
import { mapChanged, syncSize } from './controls.js';
import { gridFromText, setRoles } from './editor.js';
import { pause, refreshFrames } from './session.js';
import { setStatus, state } from './state.js';

/** The longest recorded episode of the boards, in steps (0 with none). */
export const recordedSteps = () => Math.max(0, ...state.session.boards.map((b) => b.frame.recorded));

/** Every board goes to step `step` of its recording (a board whose recording is shorter goes to its end); play pauses. */
export function seekTo(step) {
  const { boards } = state.session;
  if (!boards.length) return;
  pause();
  try {
    for (const b of boards) b.sim.seek(Math.max(0, Math.min(step, b.frame.recorded)));
  } catch (e) {
    setStatus(`timeline: ${e.message}`, true);
  }
  refreshFrames();
  const a = boards[0].frame;
  setStatus(`step ${a.step} of ${recordedSteps()} recorded${a.step < a.recorded ? ': Step and Play replay the recorded steps, then the policies play on' : ''}`);
}

/** One step back on every board. */
export function stepBack() {
  const a = state.session.boards[0];
  if (!a) return setStatus('nothing recorded yet: play or step first');
  if (a.frame.step === 0) return setStatus('already at the start of the episode');
  return seekTo(a.frame.step - 1);
}

/** Board `board`'s whole recorded episode as a trajectory file (`adversar-trajectory/1`), wherever its timeline stands. */
export function trajectoryText(board) {
  const { step, recorded } = board.frame;
  if (step >= recorded) return board.sim.trajectoryJson();
  board.sim.seek(recorded);
  const text = board.sim.trajectoryJson();
  board.sim.seek(step);
  return text;
}

/** The environment seed a trajectory file names, as written (it can exceed what a JS number holds exactly). */
const envSeedOf = (text) => text.match(/"env_seed"\s*:\s*(\d+)/)?.[1] ?? '-';

/**
 * A trajectory file (`adversar-trajectory/1`) `text`, named `source`, onto the page: its map into
 * the editor and one board that replays it. A file that does not replay as recorded is refused
 * with the reason, and the map and the boards stay as they were.
 */
export function importTrajectory(text, source) {
  let sim;
  try {
    sim = Sim.fromTrajectory(text);
  } catch (e) {
    return setStatus(`cannot import ${source}: ${e.message}; the board stays as it was`, true);
  }
  const { editor, rules, choice } = state;
  const scenario = JSON.parse(sim.scenarioJson());
  const frame = sim.frame();
  editor.grid = gridFromText(rules, sim.mapText());
  setRoles(editor, rules, frame.roles);
  editor.env = scenario.env;
  editor.name = source.replace(/\.[a-z]+$/, '');
  Object.assign(choice, { cap: scenario.env.episode_length, capSet: true, comparing: false, human: null, versus: false });
  syncSize();
  mapChanged();
  state.human.result = '';
  state.session.boards = [{ policy: 'imported', sim, frame, inspection: null, envSeed: envSeedOf(text) }];
  refreshFrames();
  setStatus(`imported ${source}: ${frame.cooperative} vs ${frame.adversary}, ${frame.recorded} recorded steps; Play replays it`);
}
