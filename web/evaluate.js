// Evaluation in the worker: the chosen policies over many seeds, `{command}` in and `{status}` out, so the page never freezes.

import { playerFiles, prepare, optionLabel } from './catalogue.js';
import { scene } from './session.js';
import { state } from './state.js';
import { $, status } from './view.js';

let worker = null;

function evaluationWorker() {
  if (worker) return worker;
  worker = new Worker('worker.js', { type: 'module' });
  worker.onmessage = ({ data }) => {
    const out = $('eval-result');
    if (data.status === 'progress') out.textContent = `${state.evaluating}: episode ${data.done} of ${data.total} ...`;
    else if (data.status === 'done') {
      const r = data.result;
      out.textContent = `${r.successes}/${r.episodes} finished; mean flow time ${r.meanFlowTime === null ? '-' : r.meanFlowTime.toFixed(1)} steps (${state.evaluating})`;
      $('eval-run').disabled = false;
    } else if (data.status === 'error') {
      out.textContent = `error: ${data.message}`;
      $('eval-run').disabled = false;
    }
  };
  return worker;
}

/** Evaluates the chosen team and adversary policies on the drawn map from the chosen seed on. */
export async function evaluate() {
  const { choice } = state;
  if (state.problems.length) return status('fix the map first', true);
  try {
    await prepare([choice.cooperative, choice.adversary, ...(choice.comparing ? [choice.compare] : [])], (name) => status(`loading ${name} ...`));
  } catch (e) {
    return status(e.message, true);
  }
  const w = evaluationWorker();
  $('eval-run').disabled = true;
  // The previous result goes at once, and the running one names what plays.
  state.evaluating = `team ${optionLabel(choice.cooperative, 'cooperative')}, adversary ${optionLabel(choice.adversary, 'adversary')}`;
  $('eval-result').textContent = `${state.evaluating}: starting ...`;
  w.postMessage({
    command: 'evaluate',
    scene: scene(),
    cooperative: playerFiles(choice.cooperative),
    adversary: playerFiles(choice.adversary),
    episodes: Math.max(1, Math.min(1000, Number($('eval-n').value) || 1)),
  });
}
