// A worker of the threaded build's task pool (`wasm/src/pool.rs`): instantiates the module on the
// shared memory the training worker sends, then runs the kernels' tasks until the page closes.

import { initSync, poolWorker } from './pkg-threads/adversar_wasm.js';

self.onmessage = ({ data: { module, memory } }) => {
  initSync({ module, memory });
  poolWorker();
};
