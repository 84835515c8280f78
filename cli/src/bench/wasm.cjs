// `adversar bench wasm`'s Node side: times the facade's workloads (adversar::workload) in wasm and
// prints one JSON line; each figure is a median (RUNS must match the CLI's RUNS). Arguments: the map file, environment steps, update repetitions.
'use strict';
const fs = require('node:fs');
const { benchEnvSteps, benchCriticMatmul, UpdateBench } = require('./adversar_wasm.js');

const [mapPath, stepsArg, repsArg] = process.argv.slice(2);
const map = fs.readFileSync(mapPath, 'utf8');
const steps = Number(stepsArg);
const reps = Number(repsArg);
const WARMUP = 3;

const RUNS = 5;
const MATMUL_REPS = 100;

function median(xs) {
  xs.sort((a, b) => a - b);
  return xs[Math.floor(xs.length / 2)];
}

// The median of RUNS timed calls of `f`, in ms, after one untimed call.
function medianMs(f) {
  f();
  const ms = [];
  for (let i = 0; i < RUNS; i++) {
    const t0 = performance.now();
    f();
    ms.push(performance.now() - t0);
  }
  return median(ms);
}

function envStepsPerSecond() {
  return steps / (medianMs(() => benchEnvSteps(map, steps)) / 1000);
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
  return median(ms);
}

console.log(JSON.stringify({
  env_steps_per_s: envStepsPerSecond(),
  critic_matmul_ms: medianMs(() => benchCriticMatmul(MATMUL_REPS)) / MATMUL_REPS,
  quick_update_ms: medianUpdateMs(false),
  reference_update_ms: medianUpdateMs(true),
}));
