// Training in the worker: the quick preset on the drawn map with the settings in state, pause/resume/stop, and the policy offered at once.

import { buildSim } from './build-sim.js';
import { TRAINED, addLearned } from './catalogue.js';
import { trainedPolicyArrived } from './controls.js';
import { episodeCap, scene } from './session.js';
import { saveTrained } from './site.js';
import { setStatus, state } from './state.js';

let worker = null;

function trainWorker() {
  if (worker) return worker;
  worker = new Worker('worker.js', { type: 'module' });
  // The frame loop renders what a report changed.
  worker.onmessage = ({ data }) => onTraining(data);
  return worker;
}

/** Starts a run of the settings in state on the drawn map and seed. */
export function startTraining() {
  const t = state.training;
  if (state.problems.length) return setStatus('fix the map first', true);
  let sim;
  try {
    sim = buildSim(scene(), { cooperative: 'nearest', adversary: 'none' }, episodeCap());
  } catch (e) {
    return setStatus(e.message, true);
  }
  // Named after the map on the page, so the trained policy says what it was trained on.
  const file = JSON.parse(sim.scenarioJson());
  file.name = state.editor.name;
  // Training episodes have the paper's length, whatever the playing cap is.
  file.env.episode_length = 500;
  // Against a falsifying adversary the learned adversary falsifies too: it learns where to claim visits.
  if (state.choice.adversary === 'falsifying') file.env.falsify = true;
  const scenario = JSON.stringify(file);
  sim.free();
  Object.assign(t, { run: t.run + 1, points: [], cap: file.env.episode_length, globalStep: 0, stepsPerSecond: 0, averageStepsPerSecond: 0, state: 'starting' });
  const { goal, observation, steps } = t.settings;
  const totalSteps = Math.max(100, Math.min(1_000_000, Number(steps) || 30_000));
  trainWorker().postMessage({ command: 'train', scenario, seed: state.choice.seed, totalSteps, goal, observation });
}

/** Pauses or resumes the run, whichever it is not doing. */
export const pauseOrResume = () => trainWorker().postMessage({ command: state.training.state === 'paused' ? 'resume' : 'pause' });
export const stopTraining = () => trainWorker().postMessage({ command: 'stop' });

/** A report of the worker into the state. */
function onTraining(data) {
  const t = state.training;
  if (data.status === 'started') {
    t.state = 'training';
    t.totalSteps = data.totalSteps;
    t.engine = data.engine;
  } else if (data.status === 'training') {
    Object.assign(t, {
      globalStep: data.globalStep, totalSteps: data.totalSteps, stepsPerSecond: data.stepsPerSecond, averageStepsPerSecond: data.averageStepsPerSecond,
      head: data.head,
    });
    for (const e of data.episodes) {
      t.points.push({ x: e.globalStep, ret: e.coopReturn, flow: e.flowTime ?? e.length, found: e.flowTime !== undefined });
    }
  } else if (data.status === 'paused') t.state = data.status;
  else if (data.status === 'stopped' || data.status === 'done') {
    Object.assign(t, { state: data.status, averageStepsPerSecond: data.averageStepsPerSecond ?? t.averageStepsPerSecond });
  }
  else if (data.status === 'resumed') t.state = 'training';
  else if (data.status === 'policy') {
    // The policy as trained so far: offered in the selects and for download.
    addLearned(TRAINED, 'trained here', data.manifest, data.weights, { name: 'trained here', case: null });
    // Kept for the next visit; a browser that keeps nothing (a private window) says so once.
    saveTrained({ manifest: data.manifest, weights: data.weights }).catch((e) => {
      if (data.last) setStatus(`the trained policy is not kept for the next visit: ${e.message ?? e}`, true);
    });
    trainedPolicyArrived(data.last, data.globalStep);
  } else if (data.status === 'error') {
    Object.assign(t, { state: 'error', error: data.message });
  }
}
