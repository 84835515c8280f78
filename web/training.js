// Training in the worker: the quick preset on the drawn map, live curves, pause/resume/stop, and the policy offered at once.

import { buildSim } from './build-sim.js';
import { TRAINED, addLearned } from './catalogue.js';
import { drawCurves, resetCurves } from './curves.js';
import { episodeCap, scene } from './session.js';
import { state } from './state.js';
import { $, colours, status } from './view.js';

let worker = null;
/** The plotting library (uPlot), or null: the curves then use a plain canvas. */
let uPlot = null;
/** What to do with a policy the worker sent: `(last, globalStep)`, set by `initTraining`. */
let onPolicy = null;

/** Sets the plotting library and what happens when a policy arrives. */
export function initTraining(plotting, policyArrived) {
  uPlot = plotting;
  onPolicy = policyArrived;
  showTraining();
}

function trainWorker() {
  if (worker) return worker;
  worker = new Worker('worker.js', { type: 'module' });
  worker.onmessage = ({ data }) => onTraining(data);
  return worker;
}

export function startTraining() {
  const t = state.training;
  if (state.problems.length) return status('fix the map first', true);
  let sim;
  try {
    sim = buildSim(scene(), { cooperative: 'nearest', adversary: 'none' }, episodeCap());
  } catch (e) {
    return status(e.message, true);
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
  resetCurves();
  Object.assign(t, { points: [], cap: file.env.episode_length, globalStep: 0, stepsPerSecond: 0, state: 'starting', dirty: true });
  const totalSteps = Math.max(100, Math.min(1_000_000, Number($('train-steps').value) || 30_000));
  const goal = $('train-goal').value;
  const observation = $('train-observation').value;
  trainWorker().postMessage({ command: 'train', scenario, seed: state.choice.seed, totalSteps, goal, observation });
  showTraining();
}

/** Pauses or resumes the run, whichever it is not doing. */
export const pauseOrResume = () => trainWorker().postMessage({ command: state.training.state === 'paused' ? 'resume' : 'pause' });
export const stopTraining = () => trainWorker().postMessage({ command: 'stop' });

function onTraining(data) {
  const t = state.training;
  if (data.status === 'started') {
    t.state = 'training';
    t.totalSteps = data.totalSteps;
  } else if (data.status === 'training') {
    Object.assign(t, { globalStep: data.globalStep, totalSteps: data.totalSteps, stepsPerSecond: data.stepsPerSecond, head: data.head });
    for (const e of data.episodes) {
      t.points.push({ x: e.globalStep, ret: e.coopReturn, flow: e.flowTime ?? e.length, found: e.flowTime !== undefined });
    }
    t.dirty = true;
  } else if (['paused', 'stopped', 'done'].includes(data.status)) t.state = data.status;
  else if (data.status === 'resumed') t.state = 'training';
  else if (data.status === 'policy') {
    // The policy as trained so far: offered in the selects and for download.
    addLearned(TRAINED, 'trained here', data.manifest, data.weights, { name: 'trained here', case: null });
    onPolicy(data.last, data.globalStep);
    $('download-weights').disabled = false;
    $('download-manifest').disabled = false;
  } else if (data.status === 'error') {
    t.state = 'error';
    $('train-status').textContent = `error: ${data.message}`;
  }
  showTraining();
}

/** The buttons, the progress bar and the status line of the run. */
export function showTraining() {
  const t = state.training;
  const busy = t.state === 'training' || t.state === 'paused' || t.state === 'starting';
  // The rate falls once the replay buffer holds a batch: from then on every 100 steps also run
  // the update cycles, which cost more than the steps themselves.
  const left = t.stepsPerSecond > 0 ? Math.max(0, t.totalSteps - t.globalStep) / t.stepsPerSecond : 0;
  const eta = t.state === 'training' && left > 0 ? `, about ${left < 90 ? `${left.toFixed(0)} s` : `${(left / 60).toFixed(0)} min`} left` : '';
  $('train-start').disabled = busy;
  $('train-pause').disabled = !busy;
  $('train-pause').textContent = t.state === 'paused' ? 'Resume' : 'Pause';
  $('train-stop').disabled = !busy;
  $('train-progress').max = Math.max(1, t.totalSteps);
  $('train-progress').value = t.globalStep;
  if (t.state !== 'error') {
    const pct = t.totalSteps ? ((100 * t.globalStep) / t.totalSteps).toFixed(0) : 0;
    $('train-status').textContent = t.state === 'idle'
      ? 'quick preset on this map and seed; steps/s falls once the updates start (when the replay buffer holds a batch, after a few hundred steps), since every 100 steps then also train the networks'
      : `${t.state}: ${t.globalStep} / ${t.totalSteps} steps (${pct}%), ${t.stepsPerSecond.toFixed(0)} steps/s, head ${t.head}, ${t.points.length} episodes${eta}`;
  }
}

/** Draws the curves when new points came since the last draw (called every animation frame). */
export function showCurves() {
  if (!state.training.dirty) return;
  state.training.dirty = false;
  drawCurves({ canvas: $('train-curve'), host: $('train-plots'), uPlot, run: state.training, palette: colours() });
}
