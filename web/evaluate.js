// Evaluation in the worker: the core's evaluation (as `adversar eval`) of the chosen team beside nearest-unvisited and frontier against the chosen adversary, `{command}` in and `{status}` out, so the page never freezes; and its table as CSV.

import { optionLabel, playerFiles } from './catalogue.js';
import { prepare } from './pretrained.js';
import { episodeCap, scene } from './session.js';
import { setStatus, state } from './state.js';

/** The planners every evaluation shows beside the chosen team. */
export const BESIDE = ['nearest', 'frontier'];
/** The most instantiations one evaluation plays (the facade's limit). */
export const MAX_EPISODES = 1000;

let worker = null;

/** A report of the worker into the state (the frame loop renders it). */
function onEvaluation(data) {
  const e = state.evaluation;
  if (data.status === 'progress') e.result = `${e.what}: playing ${e.envs} instantiations per team ...`;
  else if (data.status === 'done') {
    Object.assign(e, { table: data.result, running: false, result: '' });
  } else if (data.status === 'error') {
    Object.assign(e, { table: null, running: false, result: `error: ${data.message}` });
  }
}

function evaluationWorker() {
  if (worker) return worker;
  worker = new Worker('worker.js', { type: 'module' });
  worker.onmessage = ({ data }) => onEvaluation(data);
  return worker;
}

/** The episode count as typed, or why it is refused. */
export function episodesOf(text) {
  const n = Number(text);
  if (String(text).trim() === '' || !Number.isInteger(n) || n < 1 || n > MAX_EPISODES) {
    return { error: `Episodes: "${text}" is not a whole number from 1 to ${MAX_EPISODES}` };
  }
  return { n };
}

/** The team policies an evaluation plays: the chosen one (and compare mode's), then the planners beside them. */
export function evaluatedTeams() {
  const { choice } = state;
  const chosen = [choice.cooperative, ...(choice.comparing ? [choice.compare] : [])];
  return [...new Set([...chosen, ...BESIDE])];
}

/** Evaluates the chosen team and adversary policies on the drawn map with the episode cap and seed chosen. */
export async function evaluate() {
  const { choice, evaluation } = state;
  if (state.problems.length) return setStatus('fix the map first', true);
  const episodes = episodesOf(evaluation.episodes);
  if (episodes.error) return setStatus(episodes.error, true);
  const teams = evaluatedTeams();
  try {
    await prepare([...teams, choice.adversary], (name) => setStatus(`loading ${name} ...`));
  } catch (e) {
    return setStatus(e.message, true);
  }
  const what = `adversary ${optionLabel(choice.adversary, 'adversary')}`;
  const cap = episodeCap();
  Object.assign(evaluation, {
    running: true, what, envs: episodes.n, teams, adversary: choice.adversary, table: null, result: `${what}: starting ...`,
  });
  evaluationWorker().postMessage({
    command: 'evaluate',
    scene: scene(),
    teams: teams.map(playerFiles),
    adversary: playerFiles(choice.adversary),
    envs: episodes.n,
    cap,
    seed: choice.seed,
  });
}

/** The evaluation table as CSV: one line per team and instantiation, with its oracle bound. */
export function evaluationCsv(table) {
  const lines = ['team,adversary,instantiation,flow_time,finished,oracle,cap,seed'];
  for (const row of table.rows) {
    row.flowTimes.forEach((flow, k) => {
      lines.push([row.cooperative, row.adversary, k, flow ?? table.cap, flow !== null, row.oracle[k] ?? '', table.cap, table.seed]
        .map((v) => (/[",]/.test(String(v)) ? `"${String(v).replace(/"/g, '""')}"` : v)).join(','));
    });
  }
  return `${lines.join('\n')}\n`;
}
