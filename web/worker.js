// The page's module worker: long jobs run here so the page keeps drawing. It speaks
// `{command, ...}` in and `{status, ...}` out.
//
// Commands: `evaluate` plays `episodes` episodes of a scenario (seeds `seed`, `seed + 1`, ...) with
// the chosen policies and reports flow times; `stop` abandons the current job after its episode.
// Training ("train here") joins this protocol once the learner is in the bundle.

import init, { Sim } from './pkg/adversar_wasm.js';

const ready = init();
let stopRequested = false;

self.onmessage = async ({ data }) => {
  await ready;
  try {
    if (data.command === 'evaluate') await evaluate(data);
    else if (data.command === 'stop') stopRequested = true;
    else self.postMessage({ status: 'error', message: `unknown command ${data.command}` });
  } catch (e) {
    self.postMessage({ status: 'error', message: e.message ?? String(e) });
  }
};

function build({ map, roles, env, seed }) {
  if (env) return Sim.fromScenario(JSON.stringify({ name: 'worker', map_inline: map, roles, env, seed }));
  return new Sim(map, roles);
}

async function evaluate(job) {
  stopRequested = false;
  const sim = build(job);
  try {
    sim.setPolicies(job.cooperative, job.adversary);
    const flowTimes = [];
    for (let e = 0; e < job.episodes && !stopRequested; e++) {
      sim.reset((job.seed + e) >>> 0);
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
