// `adversar bench wasm`'s Node side: times the facade's workloads (adversar::workload) in wasm and
// prints one JSON line; each figure is a median (RUNS must match the CLI's RUNS). Arguments: the bundle's folder, the map file, environment steps,
// update repetitions, training steps.
'use strict';
const fs = require('node:fs');
// Node 20's V8 (11.3) has relaxed SIMD behind this flag (on by default from V8 11.4); it must be
// set before the module compiles, and an engine that no longer knows it ignores it.
require('node:v8').setFlagsFromString('--experimental-wasm-relaxed-simd');
const [dir, mapPath, stepsArg, repsArg, trainStepsArg] = process.argv.slice(2);
const { benchEnvSteps, benchCriticMatmul, benchPageTraining, UpdateBench } = require(`${dir}/adversar_wasm.js`);

const map = fs.readFileSync(mapPath, 'utf8');
const steps = Number(stepsArg);
const reps = Number(repsArg);
const trainSteps = Number(trainStepsArg);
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

// One untimed run (the first call compiles), then one timed.
function trainingStepsPerSecond() {
  benchPageTraining(map, Math.min(trainSteps, 1000));
  const t0 = performance.now();
  const taken = benchPageTraining(map, trainSteps);
  return taken / ((performance.now() - t0) / 1000);
}

console.log(JSON.stringify({
  env_steps_per_s: envStepsPerSecond(),
  critic_matmul_ms: medianMs(() => benchCriticMatmul(MATMUL_REPS)) / MATMUL_REPS,
  quick_update_ms: medianUpdateMs(false),
  reference_update_ms: medianUpdateMs(true),
  training_steps_per_s: trainingStepsPerSecond(),
}));
