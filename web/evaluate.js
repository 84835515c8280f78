// Evaluation in the worker: the chosen policies over the episode count in state, `{command}` in and `{status}` out, so the page never freezes.

import { optionLabel, playerFiles } from './catalogue.js';
import { prepare } from './pretrained.js';
import { scene } from './session.js';
import { setStatus, state } from './state.js';

let worker = null;

/** A report of the worker into the state (the frame loop renders it). */
function onEvaluation(data) {
  const e = state.evaluation;
  if (data.status === 'progress') e.result = `${e.what}: episode ${data.done} of ${data.total} ...`;
  else if (data.status === 'done') {
    const r = data.result;
    e.result = `${r.successes}/${r.episodes} finished; mean flow time ${r.meanFlowTime === null ? '-' : r.meanFlowTime.toFixed(1)} steps (${e.what})`;
    e.running = false;
  } else if (data.status === 'error') {
    e.result = `error: ${data.message}`;
    e.running = false;
  }
}

function evaluationWorker() {
  if (worker) return worker;
  worker = new Worker('worker.js', { type: 'module' });
  worker.onmessage = ({ data }) => onEvaluation(data);
  return worker;
}

/** Evaluates the chosen team and adversary policies on the drawn map from the chosen seed on. */
export async function evaluate() {
  const { choice, evaluation } = state;
  if (state.problems.length) return setStatus('fix the map first', true);
  try {
    await prepare([choice.cooperative, choice.adversary, ...(choice.comparing ? [choice.compare] : [])], (name) => setStatus(`loading ${name} ...`));
  } catch (e) {
    return setStatus(e.message, true);
  }
  const w = evaluationWorker();
  // The previous result goes at once, and the running one names what plays.
  const what = `team ${optionLabel(choice.cooperative, 'cooperative')}, adversary ${optionLabel(choice.adversary, 'adversary')}`;
  Object.assign(evaluation, { running: true, what, result: `${what}: starting ...` });
  w.postMessage({
    command: 'evaluate',
    scene: scene(),
    cooperative: playerFiles(choice.cooperative),
    adversary: playerFiles(choice.adversary),
    episodes: Math.max(1, Math.min(1000, Number(evaluation.episodes) || 1)),
  });
}
