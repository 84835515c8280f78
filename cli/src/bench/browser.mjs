// `adversar bench wasm`'s Chromium side: the page's training preset (`benchPageTraining`, the
// quick preset on the map, as "Train here" runs it) in a real headless Chromium, once per build of
// the facade, in a module worker as the page trains. Prints one JSON line:
// {"browser": version, "builds": {name: {"training_steps_per_s": x} | {"error": message}}}.
//
// Arguments: the repository root (playwright-core is found under tests/browser), the folder with
// the web glue and one `<build>.wasm` per single-threaded build (and the threaded build's own
// glue and wasm under `threads/`), the map file, training steps, build names. The threaded build
// trains as the page does: a pool of `navigator.hardwareConcurrency - 1` workers lent to the core.
// The files are served on a free loopback port with the headers that make a page cross-origin
// isolated (as `adversar serve` sends them).
import { readFileSync } from 'node:fs';
import { createServer } from 'node:http';
import { createRequire } from 'node:module';
import { join } from 'node:path';

const [root, dir, mapPath, stepsArg, ...builds] = process.argv.slice(2);
const { chromium } = createRequire(join(root, 'tests', 'browser', 'package.json'))('playwright-core');
const map = readFileSync(mapPath, 'utf8');
const steps = Number(stepsArg);

// The worker loads one build with the web glue, runs one untimed short training (compiling and
// tiering up), then the timed one.
const WORKER = `
self.onmessage = async ({ data: { build, map, steps } }) => {
  try {
    const threaded = build === 'threads';
    const wasm = await import(threaded ? './threads/adversar_wasm.js' : './adversar_wasm.js');
    const file = threaded ? './threads/adversar_wasm_bg.wasm' : './' + build + '.wasm';
    const module = await WebAssembly.compileStreaming(fetch(new URL(file, import.meta.url)));
    const exports = await wasm.default({ module_or_path: module });
    const threads = threaded ? navigator.hardwareConcurrency : 1;
    for (let i = 1; i < threads; i++) {
      const worker = new Worker('pool-worker.js', { type: 'module' });
      worker.postMessage({ module, memory: exports.memory });
    }
    if (threaded) {
      wasm.lendPool();
      while (wasm.poolWorkers() < threads - 1) await new Promise((resolve) => setTimeout(resolve, 10));
    }
    const { benchPageTraining } = wasm;
    benchPageTraining(map, Math.min(steps, 1000));
    const t0 = performance.now();
    const taken = benchPageTraining(map, steps);
    self.postMessage({ training_steps_per_s: taken / ((performance.now() - t0) / 1000), threads });
  } catch (e) {
    self.postMessage({ error: String(e && e.message || e) });
  }
};`;

const POOL_WORKER = `
import { initSync, poolWorker } from './threads/adversar_wasm.js';
self.onmessage = ({ data: { module, memory } }) => {
  initSync({ module, memory });
  poolWorker();
};`;

const TYPES = { '.js': 'text/javascript', '.wasm': 'application/wasm', '.html': 'text/html' };
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || 'chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--no-first-run'],
});
const server = createServer((request, response) => {
  const name = new URL(request.url, 'http://localhost').pathname.slice(1);
  const made = { 'index.html': '<!doctype html><title>bench</title>', 'worker.js': WORKER, 'pool-worker.js': POOL_WORKER };
  let body = made[name];
  if (body === undefined && /^[\w./-]+$/.test(name) && !name.includes('..')) {
    try {
      body = readFileSync(join(dir, name));
    } catch {
      body = undefined;
    }
  }
  response.writeHead(body === undefined ? 404 : 200, {
    'Content-Type': TYPES[name.slice(name.lastIndexOf('.'))] ?? 'application/octet-stream',
    'Cross-Origin-Opener-Policy': 'same-origin',
    'Cross-Origin-Embedder-Policy': 'require-corp',
  });
  response.end(body ?? 'not found');
});
await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
// A loopback origin is a secure context, which cross-origin isolation needs.
const ORIGIN = `http://127.0.0.1:${server.address().port}`;
try {
  const page = await browser.newPage();
  await page.goto(`${ORIGIN}/index.html`);
  const result = { browser: browser.version(), builds: {} };
  for (const build of builds) {
    result.builds[build] = await page.evaluate(
      ({ build, map, steps }) =>
        new Promise((resolve) => {
          const worker = new Worker('worker.js', { type: 'module' });
          worker.onmessage = ({ data }) => {
            worker.terminate();
            resolve(data);
          };
          worker.onerror = (e) => resolve({ error: e.message });
          worker.postMessage({ build, map, steps });
        }),
      { build, map, steps },
    );
  }
  console.log(JSON.stringify(result));
} finally {
  await browser.close();
  server.close();
}
