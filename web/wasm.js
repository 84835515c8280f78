// Loads the facade's wasm once per page or worker: the relaxed-SIMD build where this browser
// validates it (its matrix products fuse multiply and add, `core/src/sac/kernels/fused.rs`) and the
// server has it (`./run.sh` serves the page before that build is done), else the 128-bit SIMD
// build. Both files share one JS glue (`adversar serve` checks that they do).

import init from './pkg/adversar_wasm.js';

/** The smallest module that uses `f32x4.relaxed_madd`: it validates exactly where relaxed SIMD runs. */
const V128_ZERO = [0xfd, 0x0c, ...new Array(16).fill(0)];
const RELAXED_PROBE = new Uint8Array([
  0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00, // magic, version
  0x01, 0x05, 0x01, 0x60, 0x00, 0x01, 0x7b, // one type: () -> v128
  0x03, 0x02, 0x01, 0x00, // one function of that type
  0x0a, 0x3d, 0x01, 0x3b, 0x00, ...V128_ZERO, ...V128_ZERO, ...V128_ZERO, 0xfd, 0x85, 0x02, 0x0b, // relaxed_madd(0, 0, 0)
]);

/** Whether this browser runs relaxed SIMD. */
export const relaxedSimd = WebAssembly.validate(RELAXED_PROBE);

/** Which build was loaded, for the page to say (set once `loadWasm` has loaded it). */
export let wasmBuild = '128-bit SIMD';

let loading = null;

/** The relaxed-SIMD build's response where this browser runs it and it is served, else null. */
async function relaxedBuild() {
  if (!relaxedSimd) return null;
  const response = await fetch(new URL('./pkg/adversar_wasm_relaxed_bg.wasm', import.meta.url)).catch(() => null);
  return response?.ok ? response : null;
}

/** Instantiates the facade once; every later call returns the same promise. */
export const loadWasm = () =>
  (loading ??= (async () => {
    const relaxed = await relaxedBuild();
    if (relaxed) {
      wasmBuild = 'relaxed SIMD';
      return init({ module_or_path: relaxed });
    }
    wasmFile = 'pkg/adversar_wasm_bg.wasm';
    return init({ module_or_path: new URL('./pkg/adversar_wasm_bg.wasm', import.meta.url) });
  })());

/** The wasm file `loadWasm` loaded, relative to the page. */
export let wasmFile = 'pkg/adversar_wasm_relaxed_bg.wasm';

/** The threaded build's files, relative to the page. */
export const THREADED_FILES = ['pkg-threads/adversar_wasm.js', 'pkg-threads/adversar_wasm_bg.wasm'];

/** Why training here runs on one thread, in plain words, or null when it may run on more. */
function oneThreadReason(cores) {
  if (!self.crossOriginIsolated) {
    return 'the page is not cross-origin isolated: its host sends no COOP/COEP headers and no service worker isolated it';
  }
  if (!relaxedSimd) return 'the threaded build needs relaxed SIMD, which this browser lacks';
  if (cores < 2) return 'this device offers one core';
  return null;
}

/** At most this many threads train (the worker and its pool's workers). */
const MAX_THREADS = 8;

/**
 * The facade for the page's worker, as `{ wasm, engine }`: `wasm` the module's exports, `engine`
 * words for what it runs on. Where the page is cross-origin isolated (`adversar serve` makes it
 * so) and the threaded build is served (`pkg-threads/`, which needs relaxed SIMD), the threaded
 * build with a task pool of `navigator.hardwareConcurrency - 1` workers lent to the core's kernels
 * (`wasm/src/pool.rs`); else the single-threaded build `loadWasm` picks. Results do not depend on
 * which: the kernels cut their work by its shapes alone.
 */
export async function loadWorkerWasm() {
  const cores = Math.min(MAX_THREADS, navigator.hardwareConcurrency || 1);
  let why = oneThreadReason(cores);
  if (!why) {
    try {
      const wasm = await import('./pkg-threads/adversar_wasm.js');
      // Compiled here, so that the pool's workers instantiate the same module on the same memory.
      const module = await WebAssembly.compileStreaming(fetch(new URL('./pkg-threads/adversar_wasm_bg.wasm', import.meta.url)));
      const exports = await wasm.default({ module_or_path: module });
      for (let i = 1; i < cores; i++) {
        const worker = new Worker(new URL('./pool-worker.js', import.meta.url), { type: 'module' });
        worker.postMessage({ module, memory: exports.memory });
      }
      wasm.lendPool();
      return { wasm, engine: `${cores} threads with relaxed SIMD` };
    } catch (e) {
      // Not served (built without a nightly toolchain) or refused: one thread, said on the page.
      console.warn(`the threaded build did not load (${e.message ?? e}); training on one thread`);
      why = 'the threaded build is not served here';
    }
  }
  await loadWasm();
  return { wasm: await import('./pkg/adversar_wasm.js'), engine: `1 thread with ${wasmBuild} (${why})` };
}
