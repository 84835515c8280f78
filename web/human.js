// A person plays an agent: the agent taken over, each move given (a key or a click on a neighbouring cell) and stepped, and "you are the adversary" scored against the policy's own adversary on the same seed; it draws nothing.

import { buildSim } from './build-sim.js';
import { learnedEntry, optionLabel, player, unfit } from './catalogue.js';
import { episodeCap, outcome, refreshFrames, scene, stopSession } from './session.js';
import { saveHash } from './share.js';
import { setStatus, state } from './state.js';

/** The action of each move key: arrows and WASD, and `x` or `.` to stay (where the scenario has it). */
const KEYS = {
  ArrowUp: 0, w: 0, W: 0, ArrowDown: 1, s: 1, S: 1, ArrowLeft: 2, a: 2, A: 2, ArrowRight: 3, d: 3, D: 3, x: 4, X: 4, '.': 4,
};

/** The action a key gives the agent played by hand, or undefined for any other key. */
export const moveOfKey = (key) => KEYS[key];

/** Whether a person plays an agent on board A now. */
export const playingByHand = () => state.choice.human !== null && state.session.boards.length > 0;

/** Board A's frame says the step waits for the person's move. */
export const waitingForMove = () => Boolean(state.session.boards[0]?.frame.waiting);

/** The Play by hand select chose `value` (an agent's index, '' for the policies): the session starts again with it. */
export function chooseHuman(value) {
  const agent = value === '' ? null : Number(value);
  Object.assign(state.choice, { human: agent, versus: false });
  if (agent !== null) state.choice.comparing = false;
  state.human.result = '';
  stopSession();
  saveHash();
  setStatus(agent === null ? 'every agent plays its policy' : `you play agent ${state.rules.agents[agent]}: arrow keys or WASD, or click a neighbouring cell; the others wait for your move`);
}

/** "You are the adversary": the person plays the map's first adversary against the team policy. */
export function becomeAdversary(roles) {
  const agent = roles.indexOf('adversary');
  if (agent < 0) return setStatus('this map has no adversary start: give a start digit the adversary role (Adversary tool) first', true);
  chooseHuman(String(agent));
  state.choice.versus = true;
  return setStatus(`you are the adversary (agent ${state.rules.agents[agent]}): keep ${optionLabel(state.choice.cooperative, 'cooperative')} from finding the targets; arrow keys or WASD, or click a neighbouring cell`);
}

/** The move from cell `from` to the neighbouring cell `to` (or the same cell: stay), or undefined when it is no neighbour. */
export function moveBetween([r0, c0], [r1, c1]) {
  const key = `${r1 - r0},${c1 - c0}`;
  return { '-1,0': 0, '1,0': 1, '0,-1': 2, '0,1': 3, '0,0': 4 }[key];
}

/** The person's move `action` for their agent on board A, and the one step it lets happen. */
export function humanStep(action) {
  const a = state.session.boards[0];
  if (!a || state.choice.human === null) return;
  if (a.sim.over) return setStatus('the episode is over: reset to play again');
  try {
    a.sim.humanMove(action);
    a.sim.step();
  } catch (e) {
    return setStatus(`your move: ${e.message}`, true);
  }
  refreshFrames();
  if (a.sim.over) return settleHuman();
  return setStatus(`step ${a.frame.step}: your move`);
}

/** A click on cell (r, c) of board A while a person plays an agent: the move to it when it neighbours the agent (the agent's own cell: stay). */
export function humanClick(r, c) {
  const a = state.session.boards[0];
  const from = a.frame.positions[state.choice.human];
  const move = moveBetween(from, [r, c]);
  if (move === undefined) return setStatus(`click a cell next to agent ${state.rules.agents[state.choice.human]} (or the agent itself to stay)`, true);
  return humanStep(move);
}

/** The adversary policy the person is measured against: the team's own trained adversary when it has one that fits, else the chosen one. */
function opponent() {
  const team = state.choice.cooperative;
  const e = learnedEntry(team);
  return e && e.info.adversary.length && !unfit(team, 'adversary') ? team : state.choice.adversary;
}

/** Once the human episode is over: its outcome, and in "you are the adversary" the policy's flow time on the same seed and cap. */
export function settleHuman() {
  const a = state.session.boards[0];
  if (!a || state.choice.human === null || !a.sim.over) return;
  const mine = `you played agent ${state.rules.agents[state.choice.human]}: ${outcome(a.frame)}`;
  if (!state.choice.versus) {
    state.human.result = mine;
  } else {
    const adversary = opponent();
    let theirs;
    try {
      const sim = buildSim(scene(), { cooperative: player(state.choice.cooperative), adversary: player(adversary) }, episodeCap());
      sim.run(episodeCap());
      theirs = outcome(sim.frame());
      sim.free();
    } catch (e) {
      theirs = `cannot play: ${e.message}`;
    }
    const whose = adversary === state.choice.cooperative ? "the policy's own adversary" : `the adversary ${optionLabel(adversary, 'adversary')}`;
    state.human.result = `you as the adversary: ${outcome(a.frame)}; ${whose} on seed ${state.choice.seed}: ${theirs}`;
  }
  setStatus(state.human.result);
}
