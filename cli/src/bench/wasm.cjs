// `adversar bench wasm`'s Node side: times the facade's workloads (adversar::workload) in wasm and
// prints one JSON line. Arguments: the map file, environment steps, update repetitions.
'use strict';
const fs = require('node:fs');
const { benchEnvSteps, UpdateBench } = require('./adversar_wasm.js');

const [mapPath, stepsArg, repsArg] = process.argv.slice(2);
const map = fs.readFileSync(mapPath, 'utf8');
const steps = Number(stepsArg);
const reps = Number(repsArg);
const WARMUP = 3;

function envStepsPerSecond() {
  benchEnvSteps(map, Math.min(steps, 10000));
  const t0 = performance.now();
  benchEnvSteps(map, steps);
  return steps / ((performance.now() - t0) / 1000);
}

function medianUpdateMs(reference) {
  const bench = new UpdateBench(reference);
  for (let i = 0; i < WARMUP; i++) bench.update();
  const ms = [];
  for (let i = 0; i < reps; i++) {
    const t0 = performance.now();
    bench.update();
    ms.push(performance.now() - t0);
  }
  bench.free();
  ms.sort((a, b) => a - b);
  return ms[Math.floor(reps / 2)];
}

console.log(JSON.stringify({
  env_steps_per_s: envStepsPerSecond(),
  quick_update_ms: medianUpdateMs(false),
  reference_update_ms: medianUpdateMs(true),
}));
