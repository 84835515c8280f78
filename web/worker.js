// The page's module worker: long jobs run here so the page keeps drawing. It speaks
// `{command, ...}` in and `{status, ...}` out.
//
// Commands:
// - `evaluate` runs the core's evaluation (as `adversar eval`) of `teams` against `adversary`
//   (each a baseline's name or a trained policy's file) on `envs` instantiations of `scene`
//   capped at `cap` from master seed `seed`, and reports the table (`progress`, then `done`).
// - `train` runs the learner (the `quick` preset) on `scenario` from `seed` for `totalSteps`
//   environment steps, in chunks of about CHUNK_MS, posting `training` after each chunk with the
//   episodes that ended and the steps per second (over the last RATE_WINDOW_MS of training, and
//   over the whole run; time paused does not count); `pause`, `resume` and `stop` act between
//   chunks. On pause, stop and the end it posts `policy` with the manifest and the weights so far,
//   and `stopped` or `done` carries the run's rate.

import { loadWorkerWasm } from './wasm.js';

/** How long one training chunk runs before the worker reports and reads its messages. */
const CHUNK_MS = 150;

/** How far back the reported rate looks: long enough that one short chunk (the last one) cannot swing it. */
const RATE_WINDOW_MS = 3000;

/** The facade (`{ wasm, engine }`): threaded where the page allows it, else one thread. */
let facade = null;
const ready = loadWorkerWasm().then((loaded) => {
  facade = loaded;
});
/**
 * The training run: its handle, whether it is paused, the milliseconds it has trained (pauses
 * left out) and `(ms, step)` samples at the end of each chunk over the last RATE_WINDOW_MS.
 */
const training = { trainer: null, paused: false, looping: false, activeMs: 0, samples: [] };

/** Steps per second over the last RATE_WINDOW_MS of training, and over the run. */
function rates() {
  const { activeMs, samples } = training;
  const [first, last] = [samples[0], samples[samples.length - 1]];
  const window = last.ms > first.ms ? (last.step - first.step) / ((last.ms - first.ms) / 1000) : 0;
  return { stepsPerSecond: window, averageStepsPerSecond: activeMs > 0 ? last.step / (activeMs / 1000) : 0 };
}

/** Counts a chunk of `ms` milliseconds that ended at `step`. */
function countChunk(ms, step) {
  training.activeMs += ms;
  const { samples } = training;
  samples.push({ ms: training.activeMs, step });
  while (samples.length > 2 && training.activeMs - samples[1].ms >= RATE_WINDOW_MS) samples.shift();
}

self.onmessage = async ({ data }) => {
  await ready;
  try {
    if (data.command === 'evaluate') evaluate(data);
    else if (data.command === 'train') startTraining(data);
    else if (data.command === 'pause') pauseTraining();
    else if (data.command === 'resume') resumeTraining();
    else if (data.command === 'stop') stopTraining();
    else self.postMessage({ status: 'error', message: `unknown command ${data.command}` });
  } catch (e) {
    self.postMessage({ status: 'error', message: e.message ?? String(e) });
  }
};

/**
 * The core's evaluation (`experiment::compare` through the facade's `Evaluation`, as `adversar
 * eval`): every team of `job.teams` against `job.adversary` on `job.envs` instantiations of
 * `job.scene` capped at `job.cap` steps from master seed `job.seed`; posts `done` with the
 * facade's `EvaluationResult`.
 */
function evaluate(job) {
  const { scene, teams, adversary } = job;
  const { name, map, roles, env, radius } = scene;
  const evaluation = env ? facade.wasm.Evaluation.fromScenario(JSON.stringify({ name, map_inline: map, roles, env, seed: 0 })) : new facade.wasm.Evaluation(map, roles);
  const handles = [];
  const file = (policy) => {
    const handle = new facade.wasm.PolicyFile(policy.name, policy.manifest, policy.weights);
    handles.push(handle);
    return handle;
  };
  try {
    if (radius !== undefined) evaluation.setCommRadius(radius ?? undefined);
    if (typeof adversary === 'string') evaluation.setAdversary(adversary);
    else evaluation.useAdversary(file(adversary));
    for (const team of teams) {
      if (typeof team === 'string') evaluation.addTeam(team);
      else evaluation.addTrainedTeam(file(team));
    }
    self.postMessage({ status: 'progress' });
    self.postMessage({ status: 'done', result: evaluation.run(job.envs, job.cap, job.seed >>> 0) });
  } finally {
    for (const handle of handles) handle.free();
    evaluation.free();
  }
}

function startTraining(job) {
  if (training.trainer) training.trainer.free();
  training.trainer = new facade.wasm.Trainer(job.scenario, job.seed >>> 0, job.totalSteps >>> 0, job.goal, job.observation);
  Object.assign(training, { paused: false, activeMs: 0, samples: [{ ms: 0, step: 0 }] });
  self.postMessage({ status: 'started', totalSteps: training.trainer.totalSteps, engine: facade.engine });
  loop();
}

/** Trains chunk by chunk until paused, stopped or done; yields to the message queue in between. */
async function loop() {
  if (training.looping) return;
  training.looping = true;
  try {
    while (training.trainer && !training.paused) {
      const trainer = training.trainer;
      const started = performance.now();
      const episodes = [];
      let report = null;
      while (performance.now() - started < CHUNK_MS && !trainer.done) {
        report = trainer.stepFor(1);
        episodes.push(...report.episodes);
      }
      if (report) {
        countChunk(performance.now() - started, Number(trainer.globalStep));
        self.postMessage({ status: 'training', ...report, episodes, ...rates() });
      }
      if (trainer.done) {
        finish(true, 'done');
        break;
      }
      await new Promise((resolve) => setTimeout(resolve, 0));
    }
  } catch (e) {
    self.postMessage({ status: 'error', message: e.message ?? String(e) });
    finish(true);
  } finally {
    training.looping = false;
  }
}

/** Sends the policy as trained so far; `last` ends the run. */
function postPolicy(last) {
  const policy = training.trainer.export();
  try {
    const weights = policy.weights();
    self.postMessage(
      { status: 'policy', manifest: policy.manifestJson(), weights, globalStep: Number(training.trainer.globalStep), last },
      [weights.buffer],
    );
  } finally {
    policy.free();
  }
}

/** Ends the run with its policy; `how` is `done` (all steps taken) or `stopped` (asked to stop). */
function finish(last, how = 'stopped') {
  if (!training.trainer) return;
  postPolicy(last);
  if (last) {
    training.trainer.free();
    training.trainer = null;
    self.postMessage({ status: how, ...rates() });
  }
}

function pauseTraining() {
  if (!training.trainer || training.paused) return;
  training.paused = true;
  postPolicy(false);
  self.postMessage({ status: 'paused' });
}

function resumeTraining() {
  if (!training.trainer || !training.paused) return;
  training.paused = false;
  self.postMessage({ status: 'resumed' });
  loop();
}

function stopTraining() {
  if (!training.trainer) return;
  training.paused = true;
  finish(true);
}
