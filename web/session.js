// The session: the boards that play the drawn scenario (one per team policy, two in compare mode), stepped in lockstep; it changes state and draws nothing.

import { buildSim } from './build-sim.js';
import { optionLabel, player } from './catalogue.js';
import { mapText, roleList, targets } from './editor.js';
import { settleHuman } from './human.js';
import { inspectionOf } from './inspector.js';
import { prepare } from './pretrained.js';
import { saveHash } from './share.js';
import { SPEEDS, setStatus, state, teamPolicies } from './state.js';

/** The drawn scenario as `buildSim` takes it, at the chosen seed. */
export function scene() {
  const { editor, rules, choice } = state;
  return {
    name: editor.name, map: mapText(editor), roles: roleList(editor, rules), env: editor.env, seed: choice.seed, radius: choice.radius,
  };
}

/** The episode cap, as the Cap field shows it (until a person sets it, the one the map's size calls for: controls.js keeps it so). */
export const episodeCap = () => state.choice.cap;

/** The run in words: which team policies, which adversary policy, which seed. */
export function describeRun() {
  const { choice } = state;
  const b = choice.comparing ? ` vs ${optionLabel(choice.compare, 'cooperative')}` : '';
  return `team ${optionLabel(choice.cooperative, 'cooperative')}${b}; adversary ${optionLabel(choice.adversary, 'adversary')}; seed ${choice.seed}`;
}

/** The searchers whose own copy of the team's knowledge frame `f` carries (a finite radius or a falsifying adversary), by index. */
export const copyHolders = (f) => (f && f.copies ? f.copies.map((c, i) => (c ? i : null)).filter((i) => i !== null) : []);

/** Whose knowledge the boards show falls back to the truth when board A carries no copy of that searcher. */
function settleView() {
  const holders = copyHolders(state.session.boards[0]?.frame).map(String);
  if (!holders.includes(state.choice.view)) state.choice.view = 'truth';
}

/** Ends the session: the boards' Sims are freed, the next Play builds new ones. */
export function stopSession() {
  pause();
  for (const board of state.session.boards) board.sim.free();
  state.session.boards = [];
  settleView();
}

/** A board playing team policy `policy`; on board A (`first`) the agent a person plays waits for their moves. */
function board(policy, first) {
  const sim = buildSim(scene(), { cooperative: player(policy), adversary: player(state.choice.adversary) }, episodeCap());
  try {
    // An agent the drawn map no longer has plays its policy.
    if (state.choice.human !== null && state.choice.human >= sim.frame().roles.length) Object.assign(state.choice, { human: null, versus: false });
    if (first && state.choice.human !== null) sim.setHuman(state.choice.human);
  } catch (e) {
    sim.free();
    throw e;
  }
  const b = { policy, sim, frame: sim.frame(), inspection: null };
  b.inspection = inspectionOf(b);
  return b;
}

/** Builds the boards from the editor if there are none; false when that is impossible. */
export async function ensureBoards() {
  const { session, problems, choice } = state;
  if (session.boards.length) return true;
  if (problems.length) {
    const whole = problems.filter((p) => p.row === undefined || p.row === null).map((p) => p.reason);
    setStatus(whole.length ? `the map has problems: ${whole.join('; ')}` : 'the map has problems; fix the highlighted cells first', true);
    return false;
  }
  if (!targets(state.editor, state.rules).length) {
    setStatus('the map has no target, so there is nothing to search for: place one with the target tool', true);
    return false;
  }
  try {
    const [a, b] = teamPolicies();
    await prepare([a, choice.adversary, ...(b === undefined ? [] : [b])], (name) => setStatus(`loading ${name} ...`));
    if (session.boards.length) return true;
    session.boards = [board(a, true)];
    let noteB = '';
    if (b !== undefined) {
      // Board B's policy failing leaves board A playing alone, with the reason.
      try {
        session.boards.push(board(b, false));
      } catch (e) {
        noteB = `; board B cannot play: ${e.message}`;
      }
    }
    settleView();
    setStatus(describeRun() + noteB, Boolean(noteB));
    return true;
  } catch (e) {
    stopSession();
    setStatus(e.message, true);
    return false;
  }
}

/** Restarts every board from `seed`. */
export async function resetSession(seed) {
  state.choice.seed = seed >>> 0;
  if (!(await ensureBoards())) return;
  for (const b of state.session.boards) {
    b.sim.reset(state.choice.seed);
  }
  state.human.result = '';
  refreshFrames();
  saveHash();
}

/** A board has nothing left to play: its episode is over, or an imported recording has run out. */
const ended = (b) => b.sim.over || (b.frame.imported && b.frame.step >= b.frame.recorded);
const allOver = () => state.session.boards.every(ended);

export async function play() {
  if (!(await ensureBoards())) return;
  if (allOver()) await resetSession(state.choice.seed);
  Object.assign(state.session, { playing: true, budget: 0, last: performance.now() });
}

export function pause() {
  state.session.playing = false;
}

/** Takes `n` steps on every board (lockstep: each board stops at its own end). */
function advance(n) {
  for (const b of state.session.boards) b.sim.run(n);
}

/** Copies every board's frame, and the inspection of the agent inspected, after steps or a seek. */
export function refreshFrames() {
  for (const b of state.session.boards) {
    b.frame = b.sim.frame();
    b.inspection = inspectionOf(b);
  }
  settleView();
}

export async function stepOnce() {
  if (!(await ensureBoards())) return;
  pause();
  advance(1);
  refreshFrames();
  afterSteps();
  if (state.session.boards[0].frame.waiting) setStatus('waiting for your move: arrow keys or WASD, or click a neighbouring cell');
}

/** How the episode of frame `f` ended (or stands), in words. */
export const outcome = (f) => (f.flowTime !== undefined ? `flow time ${f.flowTime} steps` : `ended at step ${f.step} with targets missing`);

/** Once every board is over, play stops and the status says how each ended. */
function afterSteps() {
  const [a, b] = state.session.boards;
  if (!allOver()) return;
  pause();
  const f = a.frame;
  if (state.choice.human !== null) return settleHuman();
  if (f.imported && !a.sim.over) return setStatus(`the recording ends at step ${f.step}: ${outcome(f)}`);
  if (b) setStatus(`A: ${outcome(f)}; B: ${outcome(b.frame)}`);
  else setStatus(f.flowTime !== undefined ? `every target found: flow time ${f.flowTime} steps`
    : f.step >= a.sim.episodeLength
      ? `the episode cap of ${a.sim.episodeLength} steps ended the episode with targets missing (raise Cap to let it run on)`
      : `episode ended at step ${f.step} with targets missing`);
}

/** One animation frame of play: the steps the speed allows since the last frame. */
export function tick(now) {
  const { session, choice } = state;
  if (session.playing && session.boards.length) {
    const speed = SPEEDS[choice.speed];
    const dt = Math.min(0.25, (now - session.last) / 1000);
    if (speed === Infinity) {
      // As fast as possible while leaving the frame budget for drawing.
      const started = performance.now();
      while (performance.now() - started < 10 && !allOver()) advance(50);
    } else {
      session.budget += dt * speed;
      const n = Math.floor(session.budget);
      session.budget -= n;
      if (n > 0) advance(n);
    }
    refreshFrames();
    afterSteps();
  }
  session.last = now;
}
