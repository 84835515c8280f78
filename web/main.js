// The sandbox page's entry: starts the wasm facade, wires the controls to the modules' actions, and runs the frame loop.
//
// JavaScript owns the canvas, the clicks and the controls; the simulation lives in Rust (the `Sim`
// handle of web/pkg) and hands back a small copied frame after each tick. The state is one object
// (state.js); the DOM shows it. See ARCHITECTURE.md (`web/`) for the modules.

import init, { mapRules, version } from './pkg/adversar_wasm.js';
import { TRAINED, bestLearned, learned, loadPretrainedList, setOfferActions, showPolicyInfo } from './catalogue.js';
import {
  adoptRoles, applyLink, chooseRadius, choiceChanged, choosePolicy, clearMap, loadPolicyFiles, loadShippedMap, loadText,
  loadTrainingMap, mapChanged, resizeMap, syncSize, trainedPolicyArrived,
} from './controls.js';
import { emptyGrid, mapText } from './editor.js';
import { evaluate } from './evaluate.js';
import { download } from './files.js';
import { attachPointer } from './pointer.js';
import { ensureBoards, play, pause, resetSession, stepOnce, stopSession, tick } from './session.js';
import { readLink, saveHash } from './share.js';
import { state } from './state.js';
import { initTraining, pauseOrResume, showCurves, startTraining, stopTraining } from './training.js';
import { addTitles } from './titles.js';
import { $, draw, initView, showChoice, showStats, status } from './view.js';

const newSeed = () => Math.floor(Math.random() * 2 ** 32);
const togglePlay = () => (state.session.playing ? pause() : play());
const toggleHelp = () => ($('help').open ? $('help').close() : $('help').showModal());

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

/** Keyboard shortcuts: space play/pause, s step, r reset, n new seed, ? help; not while typing. */
function onKey(event) {
  const typing = event.target.closest?.('input, textarea, select') && event.target.type !== 'checkbox' && event.target.type !== 'radio';
  if (typing || event.ctrlKey || event.metaKey || event.altKey) return;
  const actions = { ' ': togglePlay, s: stepOnce, r: () => resetSession(state.choice.seed), n: () => resetSession(newSeed()), '?': toggleHelp };
  const action = actions[event.key];
  if (!action) return;
  event.preventDefault();
  action();
}

/** Every control's event, each to one action. */
function wire() {
  const { choice } = state;
  attachPointer($('grid'), mapChanged);
  for (const radio of document.querySelectorAll('input[name="tool"]')) radio.onchange = () => { choice.tool = radio.value; };
  $('resize').onclick = () => resizeMap($('rows').value, $('cols').value);
  $('clear').onclick = clearMap;
  $('load-map').onclick = () => loadShippedMap($('map-select').value);
  $('import-apply').onclick = () => loadText($('import-text').value, 'imported');
  $('import-file').onchange = async (e) => {
    const file = e.target.files[0];
    if (file) loadText(await file.text(), file.name.replace(/\.[a-z]+$/, ''));
  };
  $('import-policy').onchange = (e) => loadPolicyFiles([...e.target.files]);
  $('export-map').onclick = () => download(`${state.editor.name}.txt`, mapText(state.editor), 'text/plain');
  $('export-scenario').onclick = async () => {
    if (await ensureBoards()) download(`${state.editor.name}.json`, state.session.boards[0].sim.scenarioJson(), 'application/json');
  };
  $('share').onclick = async () => {
    saveHash();
    try {
      await navigator.clipboard.writeText(location.href);
      status('share link copied');
    } catch {
      status('the share link is in the address bar');
    }
  };
  $('play').onclick = togglePlay;
  $('step').onclick = stepOnce;
  $('speed').oninput = () => { choice.speed = Number($('speed').value); showChoice(); };
  $('reset-same').onclick = () => resetSession(choice.seed);
  $('reset-new').onclick = () => resetSession(newSeed());
  $('seed').onchange = () => resetSession(Number($('seed').value) || 0);
  $('cap').onchange = () => {
    Object.assign(choice, { capSet: true, cap: Math.max(1, Math.min(state.rules.maxEpisodeLength, Number($('cap').value) || 500)) });
    stopSession();
    draw();
  };
  $('coop-policy').onchange = () => choosePolicy('cooperative', $('coop-policy').value);
  $('adv-policy').onchange = () => choosePolicy('adversary', $('adv-policy').value);
  $('compare-policy').onchange = () => choosePolicy('compare', $('compare-policy').value);
  $('compare').onchange = () => { choice.comparing = $('compare').checked; choiceChanged(); };
  $('train-start').onclick = startTraining;
  $('train-pause').onclick = pauseOrResume;
  $('train-stop').onclick = stopTraining;
  $('download-weights').onclick = () => download('policy.safetensors', learned.get(TRAINED).weights, 'application/octet-stream');
  $('download-manifest').onclick = () => download('manifest.json', learned.get(TRAINED).manifest, 'application/json');
  $('trails').onchange = () => { choice.trails = $('trails').checked; draw(); };
  $('heatmap').onchange = () => { choice.heatmap = $('heatmap').checked; draw(); };
  $('comm-radius').onchange = () => chooseRadius($('comm-radius').value);
  $('knowledge-view').onchange = () => { choice.view = $('knowledge-view').value; showStats(); draw(); };
  $('help-open').onclick = () => $('help').showModal();
  $('help-close').onclick = () => $('help').close();
  $('eval-run').onclick = evaluate;
  document.addEventListener('keydown', onKey);
}

/** Every animation frame: play on, draw new training points, count the frame. */
function frame(now) {
  tick(now);
  showCurves();
  state.frames += 1;
  requestAnimationFrame(frame);
}

async function main() {
  await init();
  state.rules = mapRules();
  initView();
  initTraining(await loadPlotting(), trainedPolicyArrived);
  setOfferActions({ trainingMap: loadTrainingMap, roles: adoptRoles });
  $('version').textContent = `adversar ${version()}`;
  for (const id of ['rows', 'cols']) $(id).max = state.rules.maxSide;
  $('cap').max = state.rules.maxEpisodeLength;
  $('comm-radius').max = state.rules.maxCommRadius;
  const [maps, failed] = await Promise.all([
    fetch('maps/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []),
    loadPretrainedList(),
  ]);
  for (const message of failed) status(message, true);
  $('map-select').replaceChildren(...maps.filter((n) => n.endsWith('.txt')).map((n) => new Option(n, n)));
  if (maps.includes('map_a.txt')) $('map-select').value = 'map_a.txt';
  showChoice();
  wire();
  addTitles(state.rules);
  window.adversarFrames = () => state.frames;

  const { link, note } = readLink(location.hash);
  state.linkNote = note ?? null;
  let linked = false;
  if (link) {
    try {
      applyLink(link);
      linked = true;
    } catch (e) {
      state.linkNote = `cannot read the shared link (${e.message}); showing the default map instead`;
    }
  }
  if (linked) {
    syncSize();
    showPolicyInfo();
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
      showChoice();
      saveHash();
      showPolicyInfo();
    }
  }
  // What a shared link could not restore is said last, so no later message hides it.
  if (state.linkNote) status(state.linkNote, true);
  requestAnimationFrame(frame);
  document.body.dataset.ready = 'true';
}

main().catch((e) => status(`failed to start: ${e.message}`, true));
