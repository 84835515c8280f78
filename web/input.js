// Every control's event: what it carries (read from the event's own target, never from another control) goes into state, one action runs, then the page renders; and the downloads a click asks for.

import { TRAINED, learnedEntry } from './catalogue.js';
import {
  adoptRoles, chooseCap, choosePolicy, chooseRadius, chooseSeed, choiceChanged, clearMap, loadPolicyFiles, loadShippedMap,
  loadText, loadTrainingMap, mapChanged, resizeMap, stepEdit,
} from './controls.js';
import { mapText, roleList } from './editor.js';
import { evaluate, evaluationCsv } from './evaluate.js';
import { becomeAdversary, chooseHuman, humanStep, moveOfKey, playingByHand } from './human.js';
import { chooseInspected } from './inspector.js';
import { attachPointer } from './pointer.js';
import { gifBytes, webmBytes } from './recording.js';
import { ensureBoards, pause, play, resetSession, stepOnce } from './session.js';
import { saveHash } from './share.js';
import { setStatus, state } from './state.js';
import { importTrajectory, seekTo, stepBack, trajectoryText } from './timeline.js';
import { pauseOrResume, startTraining, stopTraining } from './training.js';
import { render } from './view.js';

const $ = (id) => document.getElementById(id);
const newSeed = () => Math.floor(Math.random() * 2 ** 32);
const togglePlay = () => (state.session.playing ? pause() : play());

/** Runs `action(target, event)` on `type` events of the element `id`, then renders (once an async action is done too). */
function on(id, type, action) {
  $(id).addEventListener(type, async (event) => {
    try {
      await action(event.target, event);
    } finally {
      render();
    }
  });
}

/** The undo and redo keys: Ctrl+Z, and Ctrl+Shift+Z or Ctrl+Y (Cmd on a Mac); null for any other key. */
function editKey(event) {
  if (!(event.ctrlKey || event.metaKey) || event.altKey) return null;
  const key = event.key.toLowerCase();
  if (key === 'z') return event.shiftKey ? () => stepEdit(1) : () => stepEdit(-1);
  if (key === 'y' && !event.shiftKey) return () => stepEdit(1);
  return null;
}

/** Keyboard shortcuts: space play/pause, s step, b step back, r reset, n new seed, ? help, undo and redo of the map, and while a person plays an agent the arrows and WASD move it; not while typing. */
async function onKey(event) {
  const typing = event.target.closest?.('input, textarea, select') && event.target.type !== 'checkbox' && event.target.type !== 'radio';
  // A field's own undo stays the field's.
  if (typing) return;
  const edit = editKey(event);
  if (!edit && (event.ctrlKey || event.metaKey || event.altKey)) return;
  const move = moveOfKey(event.key);
  if (move !== undefined && playingByHand()) {
    // The arrow keys move the agent, not the page.
    event.preventDefault();
    humanStep(move);
    render();
    return;
  }
  const actions = {
    ' ': togglePlay, s: stepOnce, b: stepBack, r: () => resetSession(state.choice.seed), n: () => resetSession(newSeed()),
    '?': () => { state.help = !state.help; },
  };
  const action = edit ?? actions[event.key];
  if (!action) return;
  event.preventDefault();
  try {
    await action();
  } finally {
    render();
  }
}

/** Saves `data` (text or bytes) as a file named `name`. */
function download(name, data, type) {
  const url = URL.createObjectURL(new Blob([data], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** Board A's episode as a film (`kind` 'gif' or 'webm') at the chosen speed, downloaded; the export says how far it got. */
async function exportFilm(kind) {
  const a = state.session.boards[0];
  if (!a) return setStatus('nothing recorded yet: play or step first', true);
  state.recording = kind;
  const name = kind === 'gif' ? 'GIF' : 'WebM';
  setStatus(`${kind === 'gif' ? 'encoding' : 'recording'} the episode as ${name} ...`);
  render();
  const progress = (done, total) => {
    setStatus(`${kind === 'gif' ? 'encoding' : 'recording'} the episode as ${name}: ${done} of ${total} frames`);
    render();
  };
  try {
    const bytes = await (kind === 'gif' ? gifBytes : webmBytes)(a, progress);
    download(`${state.editor.name}-episode.${kind}`, bytes, kind === 'gif' ? 'image/gif' : 'video/webm');
    setStatus(`exported the episode (${a.frame.recorded} steps) as ${name}: ${(bytes.length / 1024).toFixed(0)} KiB`);
  } catch (e) {
    setStatus(`cannot export the episode as ${name}: ${e.message}`, true);
  } finally {
    state.recording = null;
  }
  return undefined;
}

/** Board A's whole recorded episode as a trajectory file. */
function exportTrajectory() {
  const a = state.session.boards[0];
  if (!a) return setStatus('nothing recorded yet: play or step first', true);
  try {
    download(`${state.editor.name}-episode.json`, trajectoryText(a), 'application/json');
    return setStatus(`exported the episode (${a.frame.recorded} steps) as a trajectory file: adversar replay checks it`);
  } catch (e) {
    return setStatus(`cannot export the episode: ${e.message}`, true);
  }
}

/** Copies the share link, or says where it is. */
async function share() {
  saveHash();
  try {
    await navigator.clipboard.writeText(location.href);
    setStatus('share link copied');
  } catch {
    setStatus('the share link is in the address bar');
  }
}

/** Wires every control's event to the state and one action. */
export function wire() {
  const { choice, fields, training, evaluation } = state;
  attachPointer($('grid'), mapChanged);
  for (const radio of document.querySelectorAll('input[name="tool"]')) on(radio.id, 'change', (target) => { choice.tool = target.value; });
  on('rows', 'input', (target) => { fields.rows = target.value; });
  on('cols', 'input', (target) => { fields.cols = target.value; });
  on('resize', 'click', resizeMap);
  on('clear', 'click', clearMap);
  on('undo', 'click', () => stepEdit(-1));
  on('redo', 'click', () => stepEdit(1));
  on('map-select', 'change', (target) => { choice.map = target.value; });
  on('load-map', 'click', () => loadShippedMap(choice.map));
  on('import-text', 'input', (target) => { fields.importText = target.value; });
  on('import-apply', 'click', () => loadText(fields.importText, 'imported', 'the pasted text'));
  on('import-file', 'change', async (target) => {
    const file = target.files[0];
    if (file) loadText(await file.text(), file.name.replace(/\.[a-z]+$/, ''), file.name);
  });
  on('import-policy', 'change', (target) => loadPolicyFiles([...target.files]));
  on('export-map', 'click', () => download(`${state.editor.name}.txt`, mapText(state.editor), 'text/plain'));
  on('export-scenario', 'click', async () => {
    if (await ensureBoards()) download(`${state.editor.name}.json`, state.session.boards[0].sim.scenarioJson(), 'application/json');
  });
  on('share', 'click', share);
  on('play', 'click', togglePlay);
  on('step', 'click', stepOnce);
  on('step-back', 'click', stepBack);
  on('timeline', 'input', (target) => seekTo(Number(target.value)));
  on('export-trajectory', 'click', exportTrajectory);
  on('export-gif', 'click', () => exportFilm('gif'));
  on('export-webm', 'click', () => exportFilm('webm'));
  on('import-trajectory', 'change', async (target) => {
    const file = target.files[0];
    if (file) importTrajectory(await file.text(), file.name);
  });
  on('inspect-agent', 'change', (target) => chooseInspected(target.value));
  on('human-agent', 'change', (target) => {
    chooseHuman(target.value);
    // The arrow keys then move the agent rather than the select.
    target.blur();
  });
  on('you-adversary', 'click', () => becomeAdversary(state.session.boards[0]?.frame.roles ?? roleList(state.editor, state.rules)));
  on('speed', 'input', (target) => { choice.speed = Number(target.value); });
  on('reset-same', 'click', () => resetSession(choice.seed));
  on('reset-new', 'click', () => resetSession(newSeed()));
  on('seed', 'input', (target) => { fields.seed = target.value; });
  on('seed', 'change', (target) => chooseSeed(target.value));
  on('cap', 'input', (target) => { fields.cap = target.value; });
  on('cap', 'change', (target) => chooseCap(target.value));
  on('comm-radius', 'input', (target) => { fields.radius = target.value; });
  on('comm-radius', 'change', (target) => chooseRadius(target.value));
  on('coop-policy', 'change', (target) => choosePolicy('cooperative', target.value));
  on('adv-policy', 'change', (target) => choosePolicy('adversary', target.value));
  on('compare-policy', 'change', (target) => choosePolicy('compare', target.value));
  on('compare', 'change', (target) => {
    choice.comparing = target.checked;
    // Two boards in lockstep cannot wait for one person's moves: comparing hands the agent back to its policy.
    if (target.checked) Object.assign(choice, { human: null, versus: false });
    choiceChanged();
  });
  on('unfit-offers', 'click', (target) => {
    // The offers' buttons name the policy they offer for.
    const button = target.closest('button');
    if (button?.dataset.policy) loadTrainingMap(button.dataset.policy);
    else if (button?.dataset.roles) adoptRoles(button.dataset.roles);
  });
  on('train-goal', 'change', (target) => { training.settings.goal = target.value; });
  on('train-observation', 'change', (target) => { training.settings.observation = target.value; });
  on('train-steps', 'input', (target) => { training.settings.steps = target.value; });
  on('train-start', 'click', startTraining);
  on('train-pause', 'click', pauseOrResume);
  on('train-stop', 'click', stopTraining);
  on('download-weights', 'click', () => download('policy.safetensors', learnedEntry(TRAINED).weights, 'application/octet-stream'));
  on('download-manifest', 'click', () => download('manifest.json', learnedEntry(TRAINED).manifest, 'application/json'));
  on('trails', 'change', (target) => { choice.trails = target.checked; });
  on('heatmap', 'change', (target) => { choice.heatmap = target.checked; });
  on('knowledge-view', 'change', (target) => { choice.view = target.value; });
  on('eval-n', 'input', (target) => { evaluation.episodes = target.value; });
  on('eval-run', 'click', evaluate);
  on('eval-per', 'change', (target) => { evaluation.perInstantiation = target.checked; });
  on('eval-csv', 'click', () => download(`${state.editor.name}-evaluation.csv`, evaluationCsv(evaluation.table), 'text/csv'));
  on('help-open', 'click', () => { state.help = true; });
  on('help-close', 'click', () => { state.help = false; });
  // Escape closes the dialog without a click.
  on('help', 'close', () => { state.help = false; });
  document.addEventListener('keydown', onKey);
}
