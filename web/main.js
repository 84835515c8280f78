// The sandbox page's entry: starts the wasm facade, loads what the page offers, wires the controls, restores a shared link, and runs the frame loop.
//
// JavaScript owns the canvas, the clicks and the controls; the simulation lives in Rust (the `Sim`
// handle of web/pkg) and hands back a small copied frame after each tick. The state is one object
// (state.js); one render path (view.js) draws the page from it. See ARCHITECTURE.md (`web/`) for
// the modules.

import { mapRules, version } from './pkg/adversar_wasm.js';
import { THREADED_FILES, loadWasm, wasmBuild, wasmFile } from './wasm.js';
import { TRAINED, addLearned, bestLearned } from './catalogue.js';
import { applyLink, loadShippedMap, mapChanged, syncSize } from './controls.js';
import { emptyGrid } from './editor.js';
import { wire } from './input.js';
import { loadPretrainedList } from './pretrained.js';
import { tick } from './session.js';
import { readLink, saveHash, unreadable } from './share.js';
import { embedded, keepForOffline, loadTrained, startSite } from './site.js';
import { setStatus, state } from './state.js';
import { addTitles } from './titles.js';
import { initView, render } from './view.js';

/** The plotting library from `web/node_modules` (`npm ci` in `web/`, which run.sh does), or null. */
async function loadPlotting() {
  const uPlot = await import('./node_modules/uplot/dist/uPlot.esm.js').then((m) => m.default).catch(() => null);
  if (uPlot) {
    const css = document.createElement('link');
    css.rel = 'stylesheet';
    css.href = 'node_modules/uplot/dist/uPlot.min.css';
    document.head.append(css);
  } else {
    console.warn('uPlot is not installed (npm ci in web/): the training curves use a plain canvas');
  }
  return uPlot;
}

/** Every animation frame: play on, draw what changed, count the frame. */
function frame(now) {
  tick(now);
  render();
  state.frames += 1;
  requestAnimationFrame(frame);
}

/** The shared link in the address bar into state; false when there is none or it does not read. */
function restoreLink() {
  const { link, note } = readLink(location.hash);
  state.linkNote = note ?? null;
  if (!link) return false;
  try {
    applyLink(link);
    return true;
  } catch (e) {
    state.linkNote = unreadable(e.message);
    return false;
  }
}

/** The policy trained here on an earlier visit, offered again; a note when it no longer reads. */
async function restoreTrained() {
  const saved = await loadTrained().catch(() => null);
  if (!saved) return null;
  try {
    addLearned(TRAINED, 'trained here', saved.manifest, saved.weights, { name: 'trained here', case: null });
    return null;
  } catch (e) {
    return `the policy trained here on an earlier visit no longer reads (${e.message}); train it again`;
  }
}

async function main() {
  // `?embed`: the board, Play, Reset and speed, and a link to the full page (style.css).
  if (embedded) document.body.classList.add('embed');
  // `adversar site` stamps its version into the page; `adversar serve` sends it unstamped.
  const siteVersion = document.querySelector('meta[name="adversar-site"]')?.content ?? null;
  const siteNote = await startSite(siteVersion, () => setStatus('a new version of this site is ready: reload the page to use it'));
  await loadWasm();
  state.rules = mapRules();
  state.version = `${version()} (${wasmBuild} build)`;
  initView(await loadPlotting());
  const [maps, failed] = await Promise.all([
    fetch('maps/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []),
    loadPretrainedList(),
  ]);
  for (const message of failed) setStatus(message, true);
  const trainedNote = await restoreTrained();
  if (trainedNote) setStatus(trainedNote, true);
  if (siteNote) setStatus(siteNote, true);
  state.maps = maps.filter((n) => n.endsWith('.txt'));
  state.choice.map = state.maps.includes('map_a.txt') ? 'map_a.txt' : (state.maps[0] ?? '');
  wire();
  addTitles(state.rules);
  window.adversarFrames = () => state.frames;

  if (restoreLink()) {
    syncSize();
    mapChanged();
  } else {
    if (maps.includes('map_a.txt')) {
      await loadShippedMap('map_a.txt');
    } else {
      state.editor.grid = emptyGrid(state.rules, 20, 20);
      mapChanged();
    }
    // A first visit watches the best learned searcher that can play the map.
    const best = bestLearned();
    if (best) {
      state.choice.cooperative = best;
      saveHash();
    }
  }
  // What a shared link could not restore is said last, so no later message hides it.
  if (state.linkNote) setStatus(state.linkNote, true);
  render();
  requestAnimationFrame(frame);
  document.body.dataset.ready = 'true';
  // What training and evaluation load, kept for a visit without the network.
  keepForOffline([wasmFile, ...(self.crossOriginIsolated ? THREADED_FILES : [])]);
}

main().catch((e) => {
  setStatus(`failed to start: ${e.message}`, true);
  render();
});
