// The page's module worker: long jobs run here so the page keeps drawing. It speaks
// `{command, ...}` in and `{status, ...}` out.
//
// Commands:
// - `evaluate` plays `episodes` episodes of `scene` (seeds `scene.seed`, `scene.seed + 1`, ...)
//   with `cooperative` and `adversary` (a baseline's name or a trained policy's file) and reports
//   flow times (`progress`, then `done`).
// - `train` runs the learner (the `quick` preset) on `scenario` from `seed` for `totalSteps`
//   environment steps, in chunks of about CHUNK_MS, posting `training` after each chunk with the
//   episodes that ended and the steps per second; `pause`, `resume` and `stop` act between chunks.
//   On pause, stop and the end it posts `policy` with the manifest and the weights so far.
// - `stop` also abandons an evaluation after its current episode.

import init, { Trainer } from './pkg/adversar_wasm.js';
import { buildSimFromFiles } from './build-sim.js';

/** How long one training chunk runs before the worker reports and reads its messages. */
const CHUNK_MS = 150;

const ready = init();
let stopRequested = false;
/** The training run: its handle and whether it is paused. */
const training = { trainer: null, paused: false, looping: false };

self.onmessage = async ({ data }) => {
  await ready;
  try {
    if (data.command === 'evaluate') await evaluate(data);
    else if (data.command === 'train') startTraining(data);
    else if (data.command === 'pause') pauseTraining();
    else if (data.command === 'resume') resumeTraining();
    else if (data.command === 'stop') {
      stopRequested = true;
      stopTraining();
    } else self.postMessage({ status: 'error', message: `unknown command ${data.command}` });
  } catch (e) {
    self.postMessage({ status: 'error', message: e.message ?? String(e) });
  }
};

async function evaluate(job) {
  stopRequested = false;
  const { scene, cooperative, adversary } = job;
  const sim = buildSimFromFiles(scene, { cooperative, adversary });
  try {
    const flowTimes = [];
    for (let e = 0; e < job.episodes && !stopRequested; e++) {
      sim.reset((scene.seed + e) >>> 0);
      while (!sim.over) sim.run(1000);
      const frame = sim.frame();
      flowTimes.push(frame.flowTime ?? null);
      if ((e + 1) % 10 === 0) {
        self.postMessage({ status: 'progress', done: e + 1, total: job.episodes });
        // Let a `stop` message in between batches.
        await new Promise((resolve) => setTimeout(resolve, 0));
      }
    }
    const finished = flowTimes.filter((t) => t !== null);
    const meanFlowTime = finished.length ? finished.reduce((a, b) => a + b, 0) / finished.length : null;
    self.postMessage({
      status: 'done',
      result: { episodes: flowTimes.length, successes: finished.length, meanFlowTime, flowTimes },
    });
  } finally {
    sim.free();
  }
}

function startTraining(job) {
  if (training.trainer) training.trainer.free();
  training.trainer = new Trainer(job.scenario, job.seed >>> 0, job.totalSteps >>> 0, job.goal, job.observation);
  training.paused = false;
  self.postMessage({ status: 'started', totalSteps: training.trainer.totalSteps });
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
      const before = trainer.globalStep;
      const episodes = [];
      let report = null;
      while (performance.now() - started < CHUNK_MS && !trainer.done) {
        report = trainer.stepFor(1);
        episodes.push(...report.episodes);
      }
      const seconds = (performance.now() - started) / 1000;
      if (report) {
        const stepsPerSecond = seconds > 0 ? Number(trainer.globalStep - before) / seconds : 0;
        self.postMessage({ status: 'training', ...report, episodes, stepsPerSecond });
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
    self.postMessage({ status: how });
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
