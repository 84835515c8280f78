// The sandbox page: JavaScript owns the canvas, the clicks and the controls; the simulation lives
// in Rust (the `Sim` handle of web/pkg) and hands back a small copied frame after each tick.
//
// The editor's model is a grid of characters in the reference map format ('#' wall, ' ' floor,
// '1'-'9' agent starts, 'A'-'H' targets), plus one role per start digit. Every edit re-validates
// the map in Rust, which reports every bad cell with its reason; the page highlights them.
//
// Policies are classical baselines by name, pretrained policies (`pretrained:<folder>`, their
// manifest and weights fetched from the server) or the one trained here (`trained`, sent back by
// the training worker). Compare mode plays a second simulation with another team policy on the
// same map and seed, stepped in lockstep with the first.

import init, { PolicyFile, Sim, validateMap, policyNames, version } from './pkg/adversar_wasm.js';

const MAX_SIDE = 64;
const CANVAS_PX = 640;
/** Each board's size when two are shown side by side. */
const COMPARE_PX = 380;
const TRAINED = 'trained';
const SPEEDS = [1, 2, 5, 10, 20, 50, 200, Infinity];
const LABELS = {
  random: 'random walk',
  nearest: 'nearest unvisited',
  frontier: 'frontier',
  shadow: 'shadow',
  none: 'none (stands still)',
};
const COLORS = {
  wall: '#52606d', floor: '#0b0f14', grid: '#18202a', coop: '#4da3ff', adv: '#ff5d5d',
  target: '#ffb347', found: '#5fd37a', spoofed: '#c77dff', bad: '#ff3b3b', text: '#0b0f14',
  heat: 'rgba(40, 200, 190, 0.7)', trail: 'rgba(77, 163, 255, 0.55)',
};

const $ = (id) => document.getElementById(id);

/** The editor: a grid of cell characters and the role of each start digit. */
const editor = { grid: [], roles: {}, env: null, name: 'page' };
/** Everything about the running simulation; `simB`/`frameB` are compare mode's second board. */
const run = {
  sim: null, frame: null, simB: null, frameB: null, playing: false, budget: 0, last: 0, seed: 7, capSet: false,
};
/**
 * Trained policies by select value: `{ name, manifest (text), info (parsed), weights (Uint8Array,
 * fetched on first use), file (the PolicyFile handle) }`.
 */
const learned = new Map();
/** The training run in the worker: its curve points and progress. */
const training = {
  worker: null, state: 'idle', points: [], totalSteps: 0, globalStep: 0, stepsPerSecond: 0, head: '-', dirty: true, cap: 500,
};
let problems = [];
let drag = null;

// ---------------------------------------------------------------------------------------------
// The map model.

function emptyGrid(rows, cols) {
  return Array.from({ length: rows }, (_, r) =>
    Array.from({ length: cols }, (_, c) => (r === 0 || c === 0 || r === rows - 1 || c === cols - 1 ? '#' : ' ')));
}

function gridFromText(text) {
  const lines = text.replace(/\r/g, '').split('\n');
  while (lines.length && lines[lines.length - 1].trim() === '') lines.pop();
  return lines.slice(0, MAX_SIDE).map((l) => Array.from(l.replace(/\s+$/, '')).slice(0, MAX_SIDE));
}

function mapText() {
  return editor.grid.map((row) => row.join('')).join('\n') + '\n';
}

const rows = () => editor.grid.length;
const cols = () => Math.max(1, ...editor.grid.map((r) => r.length));
const cellAt = (r, c) => (editor.grid[r] && c < editor.grid[r].length ? editor.grid[r][c] : undefined);
const isDigit = (ch) => ch >= '1' && ch <= '9';
const isTarget = (ch) => ch >= 'A' && ch <= 'H';

function setCell(r, c, ch) {
  const row = editor.grid[r];
  while (row.length < c) row.push(' ');
  row[c] = ch;
}

/** Start digits present, in order. */
function digits() {
  const found = [];
  for (const row of editor.grid) for (const ch of row) if (isDigit(ch)) found.push(ch);
  return found.sort();
}

function letters() {
  const found = [];
  for (const row of editor.grid) for (const ch of row) if (isTarget(ch)) found.push(ch);
  return found.sort();
}

/** The role of each digit 1..n, in order, as the facade wants them. */
function roleList() {
  const n = digits().length ? Number(digits()[digits().length - 1]) : 0;
  return Array.from({ length: n }, (_, i) => editor.roles[String(i + 1)] || 'cooperative');
}

/** Default roles for a loaded map: the paper's setting, the last start is the adversary (3+ agents). */
function defaultRoles() {
  const ds = digits();
  editor.roles = {};
  ds.forEach((d, i) => { editor.roles[d] = ds.length >= 3 && i === ds.length - 1 ? 'adversary' : 'cooperative'; });
}

/** After removing a digit or letter, close the gap so digits and letters stay contiguous. */
function renumber(removed) {
  if (isDigit(removed)) {
    const k = Number(removed);
    const roles = {};
    for (const [d, role] of Object.entries(editor.roles)) {
      const n = Number(d);
      if (n < k) roles[d] = role;
      else if (n > k) roles[String(n - 1)] = role;
    }
    editor.roles = roles;
    replaceAll((ch) => (isDigit(ch) && Number(ch) > k ? String(Number(ch) - 1) : ch));
  } else if (isTarget(removed)) {
    const k = removed.charCodeAt(0);
    replaceAll((ch) => (isTarget(ch) && ch.charCodeAt(0) > k ? String.fromCharCode(ch.charCodeAt(0) - 1) : ch));
  }
}

function replaceAll(f) {
  editor.grid = editor.grid.map((row) => row.map(f));
}

/** Applies the current tool at a cell; returns true when the map changed. */
function applyTool(tool, r, c) {
  if (r < 0 || r >= rows() || c < 0 || c >= cols()) return false;
  const before = cellAt(r, c) ?? ' ';
  const occupied = isDigit(before) || isTarget(before);
  let after = before;
  if (tool === 'wall') after = '#';
  else if (tool === 'erase') after = ' ';
  else if (tool === 'cooperative' || tool === 'adversary') {
    if (isDigit(before)) {
      if (editor.roles[before] === tool) return false;
      editor.roles[before] = tool;
      return true;
    }
    const n = digits().length;
    if (n >= 9) {
      status('at most 9 agents', true);
      return false;
    }
    after = String(n + 1);
    editor.roles[after] = tool;
  } else if (tool === 'target') {
    if (isTarget(before)) return false;
    const n = letters().length;
    if (n >= 8) {
      status('at most 8 targets (A-H)', true);
      return false;
    }
    after = String.fromCharCode(65 + n);
  }
  if (after === before) return false;
  setCell(r, c, after);
  // Whatever stood here is gone: close the gap in the digits or letters.
  if (occupied) renumber(before);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Validation, the simulation and the share link.

/** The episode cap of the controls; until a person sets it, one the drawn map's size calls for. */
function episodeCap() {
  if (!run.capSet) {
    const free = editor.grid.flat().filter((ch) => ch !== '#').length;
    $('cap').value = Math.max(500, 10 * free);
  }
  return Math.max(1, Math.min(1_000_000, Number($('cap').value) || 500));
}

function mapChanged() {
  stopSim();
  problems = validateMap(mapText());
  showProblems();
  fillPolicies();
  saveHash();
  draw();
}

function showProblems() {
  const list = $('errors');
  list.replaceChildren(...problems.map((p) => {
    const li = document.createElement('li');
    li.textContent = p.message;
    return li;
  }));
  // A problem of the whole map has no cell to highlight: its reason is the message.
  const whole = problems.filter((p) => p.row === undefined || p.row === null);
  if (whole.length) status(`${problems.length} problem(s) in the map: ${whole.map((p) => p.reason).join('; ')}`, true);
  else if (problems.length) status(`${problems.length} problem(s) in the map: fix the highlighted cells`, true);
  else if (!letters().length) status(`map ${rows()}x${cols()}: ${digits().length} agent(s) and no target yet: place one with the target tool`);
  else status(`map ${rows()}x${cols()}: ${digits().length} agent(s), ${letters().length} target(s)`);
}

function status(text, error = false) {
  const el = $('status');
  el.textContent = text;
  el.classList.toggle('error', error);
}

function stopSim() {
  pause();
  for (const key of ['sim', 'simB']) if (run[key]) run[key].free();
  run.sim = null;
  run.frame = null;
  run.simB = null;
  run.frameB = null;
  showStats();
}

const isLearned = (value) => value === TRAINED || value.startsWith('pretrained:') || value.startsWith('uploaded:');
const comparing = () => $('compare').checked;

/** Fetches the weights of every trained policy the selects name, so building a Sim can be synchronous. */
async function preparePolicies() {
  const values = [$('coop-policy').value, $('adv-policy').value];
  if (comparing()) values.push($('compare-policy').value);
  for (const value of values.filter(isLearned)) {
    const entry = learned.get(value);
    if (!entry || entry.file) continue;
    status(`loading ${entry.name} ...`);
    const response = await fetch(`pretrained/${encodeURIComponent(entry.name)}/policy.safetensors`);
    if (!response.ok) throw new Error(`pretrained/${entry.name}/policy.safetensors: HTTP ${response.status}`);
    entry.weights = new Uint8Array(await response.arrayBuffer());
    entry.file = new PolicyFile(entry.name, entry.manifest, entry.weights);
  }
}

/** A simulation of the editor's scenario with the given team and adversary policies. */
function buildSim(coop, adversary) {
  const roles = roleList();
  const sim = editor.env
    ? Sim.fromScenario(JSON.stringify({ name: editor.name, map_inline: mapText(), roles, env: editor.env, seed: run.seed }))
    : new Sim(mapText(), roles);
  try {
    sim.setEpisodeLength(episodeCap());
    sim.setPolicies(isLearned(coop) ? 'nearest' : coop, isLearned(adversary) ? 'none' : adversary);
    if (isLearned(coop)) sim.usePolicy('cooperative', learned.get(coop).file);
    if (isLearned(adversary)) sim.usePolicy('adversary', learned.get(adversary).file);
    sim.reset(run.seed);
    return sim;
  } catch (e) {
    sim.free();
    throw e;
  }
}

/** Builds the simulations from the editor if there are none; false when that is impossible. */
async function ensureSim() {
  if (run.sim) return true;
  if (problems.length) {
    const whole = problems.filter((p) => p.row === undefined || p.row === null).map((p) => p.reason);
    status(whole.length ? `the map has problems: ${whole.join('; ')}` : 'the map has problems; fix the highlighted cells first', true);
    return false;
  }
  if (!letters().length) {
    status('the map has no target, so there is nothing to search for: place one with the target tool', true);
    return false;
  }
  try {
    await preparePolicies();
    if (run.sim) return true;
    run.sim = buildSim($('coop-policy').value, $('adv-policy').value);
    run.frame = run.sim.frame();
    let noteB = '';
    if (comparing()) {
      // Board B's policy failing leaves board A playing alone, with the reason.
      try {
        run.simB = buildSim($('compare-policy').value, $('adv-policy').value);
        run.frameB = run.simB.frame();
      } catch (e) {
        noteB = `; board B cannot play: ${e.message}`;
      }
    }
    status(describeRun() + noteB, Boolean(noteB));
    return true;
  } catch (e) {
    stopSim();
    status(e.message, true);
    return false;
  }
}

function describeRun() {
  const name = (id) => $(id).selectedOptions[0]?.textContent ?? $(id).value;
  const b = comparing() ? ` vs ${name('compare-policy')}` : '';
  return `team ${name('coop-policy')}${b}; adversary ${name('adv-policy')}; seed ${run.seed}`;
}

async function resetSim(seed) {
  run.seed = seed >>> 0;
  $('seed').value = run.seed;
  if (!(await ensureSim())) return;
  for (const [sim, key] of [[run.sim, 'frame'], [run.simB, 'frameB']]) {
    if (!sim) continue;
    sim.reset(run.seed);
    run[key] = sim.frame();
  }
  saveHash();
  showStats();
  draw();
}

function saveHash() {
  const state = {
    v: 1, map: mapText(), roles: roleList(), coop: $('coop-policy').value,
    adversary: $('adv-policy').value, seed: run.seed, env: editor.env,
    compare: comparing() ? $('compare-policy').value : null,
  };
  const bytes = new TextEncoder().encode(JSON.stringify(state));
  let bin = '';
  for (const b of bytes) bin += String.fromCharCode(b);
  const encoded = btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
  history.replaceState(null, '', `#s=${encoded}`);
}

function loadHash() {
  if (!location.hash || location.hash === '#') return false;
  const m = location.hash.match(/^#s=([A-Za-z0-9_-]+)$/);
  if (!m) {
    run.linkNote = 'cannot read the shared link (it is not an adversar link); showing the default map instead';
    return false;
  }
  try {
    const b64 = m[1].replace(/-/g, '+').replace(/_/g, '/');
    const bin = atob(b64 + '='.repeat((4 - (b64.length % 4)) % 4));
    const state = JSON.parse(new TextDecoder().decode(Uint8Array.from(bin, (ch) => ch.charCodeAt(0))));
    editor.grid = gridFromText(state.map);
    editor.roles = {};
    (state.roles || []).forEach((role, i) => { editor.roles[String(i + 1)] = role; });
    editor.env = state.env || null;
    // The selects judge the policies against the shared map before any is chosen.
    problems = validateMap(mapText());
    fillPolicies();
    const missing = [];
    for (const [id, value] of [['coop-policy', state.coop], ['adv-policy', state.adversary]]) {
      if (value && !selectIfKnown(id, value)) missing.push(`${value} (playing ${$(id).value} instead)`);
    }
    $('compare').checked = Boolean(state.compare);
    if (state.compare && !selectIfKnown('compare-policy', state.compare)) {
      missing.push(`${state.compare} (comparing with ${$('compare-policy').value} instead)`);
    }
    run.seed = (state.seed ?? 7) >>> 0;
    $('seed').value = run.seed;
    if (missing.length) {
      run.linkNote = `the shared link names ${missing.join(', ')}: not here, or it cannot play this map`;
    }
    return true;
  } catch (e) {
    run.linkNote = `cannot read the shared link (${e.message}); showing the default map instead`;
    return false;
  }
}

/** Selects `value` in select `id` when it is offered and enabled; false when it is not. */
function selectIfKnown(id, value) {
  const select = $(id);
  const known = [...select.options].some((o) => o.value === value && !o.disabled);
  if (known) select.value = value;
  return known;
}

// ---------------------------------------------------------------------------------------------
// Playing.

const allOver = () => run.sim.over && (!run.simB || run.simB.over);

async function play() {
  if (!(await ensureSim())) return;
  if (allOver()) await resetSim(run.seed);
  run.playing = true;
  run.budget = 0;
  run.last = performance.now();
  $('play').textContent = 'Pause';
}

function pause() {
  run.playing = false;
  $('play').textContent = 'Play';
}

/** Takes `n` steps on every board (lockstep: each board stops at its own end). */
function advance(n) {
  run.sim.run(n);
  if (run.simB) run.simB.run(n);
}

function refreshFrames() {
  run.frame = run.sim.frame();
  if (run.simB) run.frameB = run.simB.frame();
}

async function stepOnce() {
  if (!(await ensureSim())) return;
  pause();
  advance(1);
  refreshFrames();
  afterSteps();
}

function outcome(f) {
  return f.flowTime !== undefined ? `flow time ${f.flowTime} steps` : `ended at step ${f.step} with targets missing`;
}

function afterSteps() {
  showStats();
  if (allOver()) {
    pause();
    const f = run.frame;
    if (run.frameB) status(`A: ${outcome(f)}; B: ${outcome(run.frameB)}`);
    else status(f.flowTime !== undefined ? `every target found: flow time ${f.flowTime} steps`
      : f.step >= run.sim.episodeLength
        ? `the episode cap of ${run.sim.episodeLength} steps ended the episode with targets missing (raise Cap to let it run on)`
        : `episode ended at step ${f.step} with targets missing`);
  }
  draw();
}

function tick(now) {
  if (run.playing && run.sim) {
    const speed = SPEEDS[Number($('speed').value)];
    const dt = Math.min(0.25, (now - run.last) / 1000);
    if (speed === Infinity) {
      // As fast as possible while leaving the frame budget for drawing.
      const started = performance.now();
      while (performance.now() - started < 10 && !allOver()) advance(50);
    } else {
      run.budget += dt * speed;
      const n = Math.floor(run.budget);
      run.budget -= n;
      if (n > 0) advance(n);
    }
    refreshFrames();
    afterSteps();
  }
  if (training.dirty) drawCurves();
  run.last = now;
  frames += 1;
  requestAnimationFrame(tick);
}

/** Keyboard shortcuts: space play/pause, s step, r reset, n new seed, ? help; not while typing. */
function onKey(event) {
  const typing = event.target.closest?.('input, textarea, select') && event.target.type !== 'checkbox' && event.target.type !== 'radio';
  if (typing || event.ctrlKey || event.metaKey || event.altKey) return;
  const actions = {
    ' ': () => (run.playing ? pause() : play()),
    s: stepOnce,
    r: () => resetSim(Number($('seed').value) || 0),
    n: () => resetSim(Math.floor(Math.random() * 2 ** 32)),
    '?': () => ($('help').open ? $('help').close() : $('help').showModal()),
  };
  const action = actions[event.key];
  if (!action) return;
  event.preventDefault();
  action();
}

/** A tooltip on every control that has none in the markup; the legend's swatches in the palette. */
function addTitles() {
  for (const el of document.querySelectorAll('.legend .sw')) el.style.background = COLORS[el.classList[1]];
  const titles = {
    'tool-wall': 'Paint walls: click or drag on the grid', 'tool-erase': 'Erase walls, agents and targets',
    'tool-coop': 'Place a searcher (a cooperative agent)', 'tool-adv': 'Place an adversary, which tries to slow the team down',
    'tool-target': 'Place a target; the team does not know where it is', 'tool-move': 'Drag an agent or a target to another cell',
    rows: 'Rows of the grid (3 to 64)', cols: 'Columns of the grid (3 to 64)',
    resize: 'Resize to the rows and columns above; the border moves with the edge', clear: 'An empty map of this size',
    'map-select': 'Maps shipped in maps/', 'load-map': 'Load the chosen map', share: 'Copy a link that restores the map, roles, policies and seed',
    'import-file': 'Import a map (.txt) or a scenario (.json or .toml)', 'import-text': 'Paste a map or a scenario here',
    'import-apply': 'Import the pasted text', 'export-map': 'Download the map as text',
    'export-scenario': 'Download the map with its roles and settings as a scenario file',
    'coop-policy': "The team's policy: a classical planner or a trained policy (with its observation and measured result)",
    'adv-policy': "The adversaries' policy", compare: 'Play a second team policy on the same map, adversary and seed, side by side',
    'compare-policy': 'The second team policy', play: 'Play or pause (space)', step: 'One step (s)',
    speed: 'Steps per second', seed: 'The seed: the same seed replays the same episode',
    'reset-same': 'Restart with the same seed (r)', 'reset-new': 'Restart with a new seed (n)',
    trails: 'Show the last cells of each agent', heatmap: "Colour cells by the team's visits",
    'train-steps': 'Environment steps to train, summed over the 4 parallel environments',
    'train-start': 'Train on this map and seed in the background', 'train-pause': 'Pause (the policy so far is offered) or resume',
    'train-stop': 'Stop and keep the policy so far', 'download-weights': "Download the trained policy's weights",
    'download-manifest': "Download the trained policy's manifest", 'eval-run': 'Evaluate the chosen policies over many seeds',
    'eval-n': 'Instantiations to evaluate',
  };
  for (const [id, title] of Object.entries(titles)) {
    const el = $(id);
    if (el && !el.title) el.title = title;
  }
}

/** Animation frames drawn since the page opened (the browser tests read it). */
let frames = 0;
window.adversarFrames = () => frames;

function showStats() {
  const f = run.frame;
  $('stat-step').textContent = f ? f.step : 0;
  $('stat-flow').textContent = f && f.flowTime !== undefined ? f.flowTime : '-';
  $('stat-oracle').textContent = f && f.oracle !== undefined ? f.oracle : '-';
  $('stat-head').textContent = f ? f.head : '-';
  $('stat-seed').textContent = f ? f.seed : '-';
  const b = run.frameB;
  $('stat-flow-b').textContent = b && b.flowTime !== undefined ? b.flowTime : '-';
  $('stat-step-b').textContent = b ? b.step : '-';
  $('stat-head-b').textContent = b ? b.head : '-';
  const body = $('targets');
  const ls = letters();
  body.replaceChildren(...ls.map((letter, m) => {
    const tr = document.createElement('tr');
    let board = 'missing';
    let foundAt = '-';
    if (f) {
      if (f.foundAt[m] !== undefined && f.foundAt[m] !== null) { board = 'found'; foundAt = String(f.foundAt[m]); }
      else if (f.spoofed[m]) board = 'spoofed';
    }
    for (const [text, cls] of [[letter, ''], [board, board], [foundAt, '']]) {
      const td = document.createElement('td');
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
    }
    tr.id = `target-${letter}`;
    return tr;
  }));
}

// ---------------------------------------------------------------------------------------------
// Drawing.

function cellSize() {
  const px = comparing() ? COMPARE_PX : CANVAS_PX;
  return Math.max(4, Math.floor(px / Math.max(rows(), cols())));
}

/** Draws board A (with the editor's problems) and, in compare mode, board B. */
function draw() {
  drawBoard($('grid'), run.frame, true);
  $('board-b').hidden = !comparing();
  if (comparing()) drawBoard($('grid-b'), run.frameB, false);
  $('caption-a').textContent = comparing() ? `A: ${$('coop-policy').selectedOptions[0]?.textContent ?? ''}` : '';
  $('caption-b').textContent = comparing() ? `B: ${$('compare-policy').selectedOptions[0]?.textContent ?? ''}` : '';
  if (!document.body.dataset.firstFrameMs) document.body.dataset.firstFrameMs = performance.now().toFixed(0);
}

function drawBoard(canvas, f, editable) {
  const s = cellSize();
  const w = cols() * s;
  const h = rows() * s;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext('2d');
  g.fillStyle = COLORS.floor;
  g.fillRect(0, 0, w, h);
  const heat = f && $('heatmap').checked ? f.visits : null;
  const maxHeat = heat ? Math.max(1, ...heat) : 1;
  for (let r = 0; r < rows(); r++) {
    for (let c = 0; c < cols(); c++) {
      const ch = cellAt(r, c);
      if (ch === undefined) {
        g.fillStyle = '#000';
        g.fillRect(c * s, r * s, s, s);
      } else if (ch === '#') {
        g.fillStyle = COLORS.wall;
        g.fillRect(c * s, r * s, s, s);
      } else if (heat && heat[r * cols() + c] > 0 && f.cols === cols()) {
        const a = 0.15 + 0.7 * Math.sqrt(heat[r * cols() + c] / maxHeat);
        // Teal, so the heatmap never reads as the targets' orange.
        g.fillStyle = `rgba(40, 200, 190, ${a.toFixed(3)})`;
        g.fillRect(c * s, r * s, s, s);
      }
      g.strokeStyle = COLORS.grid;
      g.strokeRect(c * s + 0.5, r * s + 0.5, s - 1, s - 1);
    }
  }
  if (f) drawFrame(g, f, s); else drawEditorEntities(g, s);
  if (!editable) return;
  for (const p of problems) {
    if (p.row === undefined || p.row === null) continue;
    const c = p.col ?? 0;
    g.strokeStyle = COLORS.bad;
    g.lineWidth = Math.max(2, s / 8);
    g.strokeRect(c * s + 1, p.row * s + 1, s - 2, s - 2);
    g.fillStyle = 'rgba(255, 59, 59, 0.3)';
    g.fillRect(c * s, p.row * s, s, s);
    g.lineWidth = 1;
  }
  // Unknown characters are drawn as themselves so the reason is visible in place.
  for (let r = 0; r < rows(); r++) {
    for (let c = 0; c < editor.grid[r].length; c++) {
      const ch = editor.grid[r][c];
      if (ch !== '#' && ch !== ' ' && ch !== '!' && !isDigit(ch) && !isTarget(ch)) label(g, ch, c, r, s, COLORS.bad);
    }
  }
}

function drawEditorEntities(g, s) {
  for (let r = 0; r < rows(); r++) {
    for (let c = 0; c < editor.grid[r].length; c++) {
      const ch = editor.grid[r][c];
      if (isTarget(ch)) drawTarget(g, c, r, s, COLORS.target, ch);
      else if (isDigit(ch)) drawAgent(g, c, r, s, editor.roles[ch] === 'adversary' ? COLORS.adv : COLORS.coop, ch);
    }
  }
}

function drawFrame(g, f, s) {
  f.targets.forEach(([r, c], m) => {
    const found = f.foundAt[m] !== undefined && f.foundAt[m] !== null;
    const color = found ? COLORS.found : f.spoofed[m] ? COLORS.spoofed : COLORS.target;
    drawTarget(g, c, r, s, color, String.fromCharCode(65 + m));
  });
  if ($('trails').checked) {
    f.trails.forEach((trail, i) => {
      if (trail.length < 2) return;
      g.strokeStyle = f.roles[i] === 'adversary' ? 'rgba(255, 93, 93, 0.55)' : 'rgba(77, 163, 255, 0.55)';
      g.lineWidth = Math.max(1.5, s / 6);
      g.beginPath();
      trail.forEach(([r, c], k) => {
        const x = (c + 0.5) * s;
        const y = (r + 0.5) * s;
        if (k === 0) g.moveTo(x, y); else g.lineTo(x, y);
      });
      g.stroke();
      g.lineWidth = 1;
    });
  }
  f.positions.forEach(([r, c], i) => {
    drawAgent(g, c, r, s, f.roles[i] === 'adversary' ? COLORS.adv : COLORS.coop, String(i + 1));
  });
  // A found or spoofed target under an agent stays visible: a ring in its colour over the agent.
  f.targets.forEach(([r, c], m) => {
    const found = f.foundAt[m] !== undefined && f.foundAt[m] !== null;
    if (!(found || f.spoofed[m]) || !f.positions.some(([pr, pc]) => pr === r && pc === c)) return;
    g.strokeStyle = found ? COLORS.found : COLORS.spoofed;
    g.lineWidth = Math.max(2, s / 7);
    const pad = Math.max(1, s * 0.08);
    g.strokeRect(c * s + pad, r * s + pad, s - 2 * pad, s - 2 * pad);
    g.lineWidth = 1;
  });
}

function drawTarget(g, c, r, s, color, text) {
  const pad = Math.max(1, s * 0.12);
  g.fillStyle = color;
  g.fillRect(c * s + pad, r * s + pad, s - 2 * pad, s - 2 * pad);
  label(g, text, c, r, s, COLORS.text);
}

function drawAgent(g, c, r, s, color, text) {
  g.fillStyle = color;
  g.beginPath();
  g.arc((c + 0.5) * s, (r + 0.5) * s, s * 0.42, 0, Math.PI * 2);
  g.fill();
  label(g, text, c, r, s, COLORS.text);
}

function label(g, text, c, r, s, color) {
  if (s < 10) return;
  g.fillStyle = color;
  g.font = `bold ${Math.floor(s * 0.6)}px system-ui, sans-serif`;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(text, (c + 0.5) * s, (r + 0.55) * s);
}

// ---------------------------------------------------------------------------------------------
// Mouse editing.

function cellOf(event) {
  const canvas = $('grid');
  const rect = canvas.getBoundingClientRect();
  const s = cellSize() * (rect.width / canvas.width);
  return [Math.floor((event.clientY - rect.top) / s), Math.floor((event.clientX - rect.left) / s)];
}

const tool = () => document.querySelector('input[name="tool"]:checked').value;

function onDown(event) {
  event.preventDefault();
  const [r, c] = cellOf(event);
  const t = tool();
  if (t === 'move') {
    const ch = cellAt(r, c);
    if (ch && (isDigit(ch) || isTarget(ch))) drag = { move: [r, c] };
    return;
  }
  drag = { tool: t, last: `${r},${c}` };
  if (applyTool(t, r, c)) mapChanged();
}

function onMove(event) {
  const [r, c] = cellOf(event);
  const here = problems.filter((p) => p.row === r && p.col === c).map((p) => p.reason);
  const ch = cellAt(r, c);
  $('hover').textContent = r >= 0 && r < rows() && c >= 0 && c < cols()
    ? `row ${r}, column ${c}${ch && isDigit(ch) ? `: agent ${ch} (${editor.roles[ch] || 'cooperative'})` : ''}${here.length ? ` - ${here.join('; ')}` : ''}`
    : '';
  if (!drag || drag.move) return;
  const key = `${r},${c}`;
  if (key === drag.last) return;
  drag.last = key;
  // Dragging paints walls or erases; placing tools place once per click.
  if ((drag.tool === 'wall' || drag.tool === 'erase') && applyTool(drag.tool, r, c)) mapChanged();
}

function onUp(event) {
  if (drag && drag.move) {
    const [r0, c0] = drag.move;
    const [r, c] = cellOf(event);
    const dest = cellAt(r, c);
    if ((r !== r0 || c !== c0) && (dest === ' ' || dest === '!')) {
      setCell(r, c, cellAt(r0, c0));
      setCell(r0, c0, ' ');
      mapChanged();
    }
  }
  drag = null;
}

// ---------------------------------------------------------------------------------------------
// Loading, importing and exporting.

function loadText(text, name = 'page') {
  const trimmed = text.trim();
  if (trimmed.startsWith('{') || /^\s*(roles|name|seed|map_inline|\[env\])/m.test(trimmed)) {
    return loadScenario(text);
  }
  editor.grid = gridFromText(text);
  if (!editor.grid.length) editor.grid = emptyGrid(20, 20);
  editor.env = null;
  editor.name = name;
  defaultRoles();
  syncSize();
  mapChanged();
}

function loadScenario(text) {
  let sim;
  try {
    sim = Sim.fromScenario(text);
  } catch (e) {
    if (e.cells) {
      // The scenario's inline map is broken: show it with its bad cells.
      const inline = text.trim().startsWith('{') ? JSON.parse(text).map_inline : null;
      if (inline) { editor.grid = gridFromText(inline); syncSize(); mapChanged(); }
    }
    status(`cannot import the scenario: ${e.message}`, true);
    return;
  }
  const file = JSON.parse(sim.scenarioJson());
  const frame = sim.frame();
  sim.free();
  editor.grid = gridFromText(file.map_inline);
  editor.roles = {};
  frame.roles.forEach((role, i) => { editor.roles[String(i + 1)] = role; });
  editor.env = file.env;
  editor.name = file.name || 'scenario';
  // The scenario's own episode length is its cap.
  $('cap').value = file.env.episode_length;
  run.capSet = true;
  run.seed = frame.seed;
  $('seed').value = run.seed;
  syncSize();
  mapChanged();
}

function syncSize() {
  $('rows').value = rows();
  $('cols').value = cols();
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

async function exportScenario() {
  if (!(await ensureSim())) return;
  download(`${editor.name}.json`, run.sim.scenarioJson(), 'application/json');
}

async function fetchJson(url, fallback) {
  try {
    const response = await fetch(url);
    return response.ok ? await response.json() : fallback;
  } catch {
    return fallback;
  }
}

async function loadShippedMap(name) {
  const response = await fetch(`maps/${encodeURIComponent(name)}`);
  if (!response.ok) return status(`cannot load ${name}`, true);
  loadText(await response.text(), name.replace(/\.[a-z]+$/, ''));
}

// ---------------------------------------------------------------------------------------------
// Evaluation in the worker: `{command}` in, `{status}` out, so the page never freezes.

let worker = null;

/** What the worker needs to rebuild a trained policy: its name, manifest text and weights. */
function policyJob(value) {
  if (!isLearned(value)) return null;
  const { name, manifest, weights } = learned.get(value);
  return { name, manifest, weights };
}

/** What the running evaluation plays, for its progress and result lines. */
let evaluating = '';

async function evaluate() {
  if (problems.length) return status('fix the map first', true);
  try {
    await preparePolicies();
  } catch (e) {
    return status(e.message, true);
  }
  if (!worker) {
    worker = new Worker('worker.js', { type: 'module' });
    worker.onmessage = ({ data }) => {
      const out = $('eval-result');
      if (data.status === 'progress') out.textContent = `${evaluating}: episode ${data.done} of ${data.total} ...`;
      else if (data.status === 'done') {
        const r = data.result;
        out.textContent = `${r.successes}/${r.episodes} finished; mean flow time ${r.meanFlowTime === null ? '-' : r.meanFlowTime.toFixed(1)} steps (${evaluating})`;
        $('eval-run').disabled = false;
      } else if (data.status === 'error') {
        out.textContent = `error: ${data.message}`;
        $('eval-run').disabled = false;
      }
    };
  }
  $('eval-run').disabled = true;
  // The previous result goes at once, and the running one names what plays.
  const name = (id) => $(id).selectedOptions[0]?.textContent ?? $(id).value;
  evaluating = `team ${name('coop-policy')}, adversary ${name('adv-policy')}`;
  $('eval-result').textContent = `${evaluating}: starting ...`;
  worker.postMessage({
    command: 'evaluate',
    map: mapText(),
    roles: roleList(),
    env: editor.env,
    cooperative: isLearned($('coop-policy').value) ? 'nearest' : $('coop-policy').value,
    adversary: isLearned($('adv-policy').value) ? 'none' : $('adv-policy').value,
    cooperativeFile: policyJob($('coop-policy').value),
    adversaryFile: policyJob($('adv-policy').value),
    episodes: Math.max(1, Math.min(1000, Number($('eval-n').value) || 1)),
    seed: run.seed,
  });
}

// ---------------------------------------------------------------------------------------------
// Start-up.

/** How the lists name what a trained policy observes. */
const OBSERVATIONS = { reference: "paper's observation", local: 'local window', memory: 'team memory' };

/** The label of a trained policy: its case, the map it was trained on and what it observes. */
function learnedLabel(info) {
  const how = info.case ? `case ${info.case}` : `${info.steps} steps`;
  return `${info.name} (${how}, map ${info.trainingMap}, ${OBSERVATIONS[info.observation] ?? info.observation})`;
}

/**
 * Why the trained policy of select value `value` cannot play `side` on the drawn map, or ''.
 * Judged in Rust from the manifest (a `Sim` adopts the policy's observation), before any Play.
 */
function unfit(value, side) {
  const e = learned.get(value);
  if (!e || problems.length || !editor.grid.length) return '';
  const probe = e.file ?? new PolicyFile(e.name, e.manifest, new Uint8Array());
  try {
    return probe.fits(side, mapText(), roleList());
  } finally {
    if (!e.file) probe.free();
  }
}

/** The map-general trained policy with the best measured mean that can play the drawn map. */
function bestLearned() {
  const candidates = [...learned.entries()]
    .filter(([value, e]) => value !== TRAINED && !e.info.case && e.info.qualityMean != null)
    .filter(([value]) => !unfit(value, 'cooperative'))
    .sort(([, a], [, b]) => a.info.qualityMean - b.info.qualityMean);
  return candidates.length ? candidates[0][0] : null;
}

/** Fills the three policy selects: baselines, then pretrained policies, then the one trained here. */
function fillPolicies() {
  const names = policyNames();
  const fill = (id, list, side) => {
    const select = $(id);
    const keep = select.value;
    select.replaceChildren(...list.map((n) => new Option(LABELS[n] || n, n)));
    const fits = [...learned.entries()].filter(([, e]) => (side === 'adversary' ? e.info.adversary : e.info.cooperative).length);
    // A policy that cannot play the drawn map is listed disabled, with the reason as its tooltip.
    const option = (value, e) => {
      const why = unfit(value, side);
      const quality = e.info.quality ? `: ${e.info.quality}` : '';
      const o = new Option(learnedLabel(e.info) + (why ? ' (cannot play this map)' : quality), value);
      o.disabled = Boolean(why);
      o.title = why || e.info.quality || '';
      return o;
    };
    for (const kind of ['pretrained', 'uploaded']) {
      const listed = fits.filter(([value]) => value.startsWith(`${kind}:`));
      if (!listed.length) continue;
      const group = document.createElement('optgroup');
      group.label = kind;
      for (const [value, e] of listed) group.append(option(value, e));
      select.append(group);
    }
    const trained = fits.find(([value]) => value === TRAINED);
    const here = trained ? option(TRAINED, trained[1]) : new Option('trained here (train one below)', TRAINED);
    if (!trained) here.disabled = true;
    select.append(here);
    if ([...select.options].some((o) => o.value === keep && !o.disabled)) select.value = keep;
  };
  fill('coop-policy', names.cooperative, 'cooperative');
  fill('adv-policy', names.adversary, 'adversary');
  fill('compare-policy', names.cooperative, 'cooperative');
  offerTrainingMaps();
}

/** For each trained team that cannot play the drawn map: the reason, and its own training map. */
function offerTrainingMaps() {
  const offers = [...learned.entries()]
    .filter(([, e]) => e.info.cooperative.length)
    .map(([value, e]) => [value, e, unfit(value, 'cooperative')])
    .filter(([, , why]) => why);
  $('unfit-offers').replaceChildren(...offers.map(([value, e, why]) => {
    const li = document.createElement('li');
    const button = document.createElement('button');
    button.textContent = `load ${e.name}'s training map`;
    button.dataset.policy = value;
    button.title = why;
    button.onclick = () => loadTrainingMap(value);
    li.append(`${e.name} cannot play this map. `, button);
    // Where only the roles differ (as many agents as it was trained with), its roles can follow.
    const trained = JSON.parse(e.manifest).scenario.roles;
    if (trained.length === digits().length && trained.join() !== roleList().join()) {
      const roles = document.createElement('button');
      roles.textContent = 'use its roles here';
      roles.dataset.roles = value;
      roles.onclick = () => adoptRoles(value, trained);
      li.append(' ', roles);
    }
    return li;
  }));
}

/** Gives the drawn map's start digits the roles a trained policy learned with, then picks it. */
function adoptRoles(value, trained) {
  editor.roles = {};
  trained.forEach((role, i) => { editor.roles[String(i + 1)] = role; });
  mapChanged();
  if (!unfit(value, 'cooperative')) {
    $('coop-policy').value = value;
    stopSim();
    saveHash();
    showPolicyInfo();
    draw();
    const adversaries = trained.map((r, i) => (r === 'adversary' ? i + 1 : null)).filter((d) => d);
    status(`roles changed for ${learned.get(value).name}: ${adversaries.length ? `start ${adversaries.join(', ')} is the adversary` : 'every start is a searcher'}`);
  }
}

/** Loads the map and roles a trained policy learned on (paper settings) and makes it the team. */
function loadTrainingMap(value) {
  const scenario = JSON.parse(learned.get(value).manifest).scenario;
  editor.grid = gridFromText(scenario.map_inline);
  editor.roles = {};
  scenario.roles.forEach((role, i) => { editor.roles[String(i + 1)] = role; });
  editor.env = null;
  editor.name = scenario.name || 'training map';
  syncSize();
  mapChanged();
  if (!unfit(value, 'cooperative')) {
    $('coop-policy').value = value;
    // Its adversary plays too when it has one; otherwise the shadowing planner.
    const hasAdversary = scenario.roles.includes('adversary');
    $('adv-policy').value = hasAdversary && !unfit(value, 'adversary') && learned.get(value).info.adversary.length ? value : (hasAdversary ? 'shadow' : 'none');
    stopSim();
    saveHash();
    showPolicyInfo();
    draw();
    status(`loaded ${editor.name}, the map ${learned.get(value).name} was trained on: it plays the team`);
  }
}

/** Loads a policy a person chose from disk: its `policy.safetensors` and `manifest.json`. */
async function loadPolicyFiles(files) {
  const weights = files.find((f) => f.name.endsWith('.safetensors'));
  const manifest = files.find((f) => f.name.endsWith('.json'));
  if (!weights || !manifest) {
    status('choose both files of a policy at once: policy.safetensors and manifest.json', true);
    return;
  }
  let file;
  const text = await manifest.text();
  const bytes = new Uint8Array(await weights.arrayBuffer());
  try {
    file = new PolicyFile('uploaded', text, bytes);
  } catch (e) {
    status(`cannot load the policy: ${e.message}`, true);
    return;
  }
  const n = [...learned.keys()].filter((k) => k.startsWith('uploaded:')).length + 1;
  const name = `uploaded ${n}`;
  file.free();
  file = new PolicyFile(name, text, bytes);
  const info = file.info();
  learned.set(`uploaded:${n}`, { name, manifest: text, info, weights: bytes, file });
  fillPolicies();
  const why = unfit(`uploaded:${n}`, 'cooperative');
  if (!why) {
    $('coop-policy').value = `uploaded:${n}`;
    stopSim();
    saveHash();
    showPolicyInfo();
    draw();
  }
  status(why ? `loaded ${name}, which cannot play this map: ${why}` : `loaded ${name}: it is now the team policy`, Boolean(why));
}

/** Reads `pretrained/index.json` and each listed folder's manifest (the weights come on first use). */
async function loadPretrainedList() {
  const folders = await fetchJson('pretrained/index.json', []);
  // One at a time: Chromium with --disable-background-networking (the test machines' flags)
  // left the fifth of five parallel fetches pending for 20 s.
  for (const name of folders) {
    const response = await fetch(`pretrained/${encodeURIComponent(name)}/manifest.json`);
    if (!response.ok) continue;
    const manifest = await response.text();
    // The manifest is read in Rust (a PolicyFile without weights), which also sums up its results.
    let info;
    try {
      const probe = new PolicyFile(name, manifest, new Uint8Array());
      info = probe.info();
      probe.free();
    } catch (e) {
      status(`pretrained/${name}: ${e.message}`, true);
      continue;
    }
    learned.set(`pretrained:${name}`, { name, manifest, info, weights: null, file: null });
  }
  // The listing's order is the server's; list them sorted.
  const sorted = [...learned.entries()].sort(([a], [b]) => a.localeCompare(b));
  learned.clear();
  for (const [k, v] of sorted) learned.set(k, v);
}

function showPolicyInfo() {
  const lines = [];
  for (const [label, id] of [['team', 'coop-policy'], ['adversary', 'adv-policy']]) {
    const e = learned.get($(id).value);
    if (!e) continue;
    const adv = e.info.adversary.length ? `, adversary ${e.info.adversary.join(', ')}` : '';
    const quality = e.info.quality ? `\n  measured: ${e.info.quality}` : '';
    lines.push(`${label}: ${learnedLabel(e.info)}; agents ${e.info.cooperative.join(', ')}${adv}${quality}`);
  }
  $('policy-info').textContent = lines.join('\n');
}

// ---------------------------------------------------------------------------------------------
// Training in the worker: the quick preset, live curves, pause/resume/stop, the result at once.

function trainWorker() {
  if (training.worker) return training.worker;
  training.worker = new Worker('worker.js', { type: 'module' });
  training.worker.onmessage = ({ data }) => onTraining(data);
  return training.worker;
}

async function startTraining() {
  if (problems.length) return status('fix the map first', true);
  let sim;
  try {
    sim = buildSim('nearest', 'none');
  } catch (e) {
    return status(e.message, true);
  }
  // Named after the map on the page, so the trained policy says what it was trained on.
  const file = JSON.parse(sim.scenarioJson());
  file.name = editor.name;
  // Training episodes have the paper's length, whatever the playing cap is.
  file.env.episode_length = 500;
  const scenario = JSON.stringify(file);
  sim.free();
  training.points = [];
  training.cap = file.env.episode_length;
  if (charts) {
    charts.ret.destroy();
    charts.flow.destroy();
    charts = null;
  }
  training.globalStep = 0;
  training.stepsPerSecond = 0;
  training.state = 'starting';
  training.dirty = true;
  const totalSteps = Math.max(100, Math.min(1_000_000, Number($('train-steps').value) || 30_000));
  const goal = $('train-goal').value;
  const observation = $('train-observation').value;
  trainWorker().postMessage({ command: 'train', scenario, seed: run.seed, totalSteps, goal, observation });
  showTraining();
}

function onTraining(data) {
  if (data.status === 'started') {
    training.state = 'training';
    training.totalSteps = data.totalSteps;
  } else if (data.status === 'training') {
    training.globalStep = data.globalStep;
    training.totalSteps = data.totalSteps;
    training.stepsPerSecond = data.stepsPerSecond;
    training.head = data.head;
    for (const e of data.episodes) {
      training.points.push({ x: e.globalStep, ret: e.coopReturn, flow: e.flowTime ?? e.length, found: e.flowTime !== undefined });
    }
    training.dirty = true;
  } else if (data.status === 'paused') training.state = 'paused';
  else if (data.status === 'resumed') training.state = 'training';
  else if (data.status === 'stopped') training.state = 'stopped';
  else if (data.status === 'done') training.state = 'done';
  else if (data.status === 'policy') receivePolicy(data);
  else if (data.status === 'error') {
    training.state = 'error';
    $('train-status').textContent = `error: ${data.message}`;
  }
  showTraining();
}

/** The worker sent the policy as trained so far: offer it in the selects and for download. */
function receivePolicy({ manifest, weights, globalStep, last }) {
  const old = learned.get(TRAINED);
  if (old && old.file) old.file.free();
  const file = new PolicyFile('trained here', manifest, weights);
  const raw = file.info();
  const info = { ...raw, name: 'trained here', case: null };
  learned.set(TRAINED, { name: 'trained here', manifest, info, weights, file });
  fillPolicies();
  if (last) {
    // Play it at once: the finished run becomes the team policy.
    $('coop-policy').value = TRAINED;
    stopSim();
    saveHash();
    showPolicyInfo();
    draw();
    status(`trained policy ready after ${globalStep} steps: it is now the team policy`);
  } else if ([$('coop-policy').value, $('adv-policy').value, $('compare-policy').value].includes(TRAINED)) {
    stopSim();
    draw();
  }
  $('download-weights').disabled = false;
  $('download-manifest').disabled = false;
}

function showTraining() {
  const t = training;
  const busy = t.state === 'training' || t.state === 'paused' || t.state === 'starting';
  // The rate falls once the replay buffer holds a batch: from then on every 100 steps also run
  // the update cycles, which cost more than the steps themselves.
  const left = t.stepsPerSecond > 0 ? Math.max(0, t.totalSteps - t.globalStep) / t.stepsPerSecond : 0;
  const eta = t.state === 'training' && left > 0 ? `, about ${left < 90 ? `${left.toFixed(0)} s` : `${(left / 60).toFixed(0)} min`} left` : '';
  $('train-start').disabled = busy;
  $('train-pause').disabled = !busy;
  $('train-pause').textContent = t.state === 'paused' ? 'Resume' : 'Pause';
  $('train-stop').disabled = !busy;
  $('train-progress').max = Math.max(1, t.totalSteps);
  $('train-progress').value = t.globalStep;
  if (t.state !== 'error') {
    const pct = t.totalSteps ? ((100 * t.globalStep) / t.totalSteps).toFixed(0) : 0;
    $('train-status').textContent = t.state === 'idle'
      ? 'quick preset on this map and seed; steps/s falls once the updates start (when the replay buffer holds a batch, after a few hundred steps), since every 100 steps then also train the networks'
      : `${t.state}: ${t.globalStep} / ${t.totalSteps} steps (${pct}%), ${t.stepsPerSecond.toFixed(0)} steps/s, head ${t.head}, ${t.points.length} episodes${eta}`;
  }
}

/**
 * The plotting library, uPlot, served from `web/node_modules` (`npm ci` in `web/`, which run.sh
 * does); `null` when it is not installed, and the curves fall back to a plain canvas.
 */
let uPlot = null;
/** The two uPlot charts of the training run (return, flow time), made on the first points. */
let charts = null;

/** A running mean over the last `k` values, so the trend shows through the noise. */
function runningMean(ys, k = 10) {
  return ys.map((_, i) => {
    const window = ys.slice(Math.max(0, i - k + 1), i + 1);
    return window.reduce((a, y) => a + y, 0) / window.length;
  });
}

/** Return and flow time per finished training episode against environment steps, with uPlot. */
function drawCharts() {
  const xs = training.points.map((p) => p.x);
  const data = (key) => {
    const ys = training.points.map((p) => p[key]);
    return [xs, ys, runningMean(ys)];
  };
  if (!charts) {
    const host = $('train-plots');
    host.replaceChildren();
    const chart = (title, unit, color, range) => new uPlot({
      title, width: 640, height: 150,
      scales: { x: { time: false, range: () => [0, Math.max(1, training.totalSteps)] }, y: range ? { range } : { auto: true } },
      axes: [{ label: 'environment steps trained', stroke: COLORS.wall }, { label: unit, stroke: COLORS.wall }],
      series: [
        { label: 'steps' },
        { label: 'episode', stroke: color, paths: () => null, points: { show: true, size: 4, fill: color } },
        { label: 'mean of the last 10', stroke: color, width: 2, points: { show: false } },
      ],
    }, [[], [], []], host);
    charts = {
      ret: chart('Return per episode', 'return', COLORS.coop, null),
      // Flow time runs from 0 to the episode cap: an episode that did not find every target
      // shows at the cap, so the scale does not jump with the noise.
      flow: chart('Flow time per episode (the cap when not every target was found)', 'steps', COLORS.found, () => [0, training.cap]),
    };
  }
  charts.ret.setData(data('ret'));
  charts.flow.setData(data('flow'));
}

/** Return and flow time per finished training episode, with a running mean, on one canvas. */
function drawCurves() {
  training.dirty = false;
  const canvas = $('train-curve');
  canvas.dataset.points = String(training.points.length);
  if (uPlot) {
    canvas.hidden = true;
    drawCharts();
    return;
  }
  const g = canvas.getContext('2d');
  const { width: w, height: h } = canvas;
  g.fillStyle = '#0b0f14';
  g.fillRect(0, 0, w, h);
  const half = h / 2;
  // The x axis grows with the run, so early points are not crammed at the left.
  const xMax = Math.max(1, training.globalStep, ...training.points.map((p) => p.x));
  const series = [
    { key: 'ret', label: 'return', color: COLORS.coop, top: 0 },
    { key: 'flow', label: 'flow time (episode length if not all found)', color: COLORS.found, top: half },
  ];
  g.font = '11px system-ui, sans-serif';
  g.textBaseline = 'top';
  for (const { key, label, color, top } of series) {
    const ys = training.points.map((p) => p[key]);
    const lo = ys.length ? Math.min(...ys) : 0;
    const hi = ys.length ? Math.max(...ys) : 1;
    const span = hi - lo || 1;
    const px = (x) => 30 + ((w - 36) * x) / xMax;
    const py = (y) => top + half - 6 - ((half - 22) * (y - lo)) / span;
    g.strokeStyle = COLORS.grid;
    g.strokeRect(30.5, top + 16.5, w - 36, half - 22);
    g.fillStyle = COLORS.wall;
    g.fillText(`${label}  [${lo.toFixed(1)} .. ${hi.toFixed(1)}]`, 32, top + 2);
    g.fillStyle = color;
    for (const p of training.points) g.fillRect(px(p.x) - 1.5, py(p[key]) - 1.5, 3, 3);
    // A running mean over the last 10 episodes shows the trend through the noise.
    g.strokeStyle = color;
    g.beginPath();
    training.points.forEach((p, i) => {
      const window = training.points.slice(Math.max(0, i - 9), i + 1);
      const mean = window.reduce((a, q) => a + q[key], 0) / window.length;
      if (i === 0) g.moveTo(px(p.x), py(mean)); else g.lineTo(px(p.x), py(mean));
    });
    g.stroke();
  }
}

// ---------------------------------------------------------------------------------------------
// Start-up.

async function main() {
  await init();
  uPlot = await import('./node_modules/uplot/dist/uPlot.esm.js').then((m) => m.default).catch(() => null);
  if (uPlot) {
    const css = document.createElement('link');
    css.rel = 'stylesheet';
    css.href = 'node_modules/uplot/dist/uPlot.min.css';
    document.head.append(css);
  } else {
    console.warn('uPlot is not installed (npm ci in web/): the training curves use a plain canvas');
  }
  $('version').textContent = `adversar ${version()}`;
  const [maps] = await Promise.all([fetchJson('maps/index.json', []), loadPretrainedList()]);
  fillPolicies();
  $('coop-policy').value = 'nearest';
  $('adv-policy').value = 'shadow';
  $('compare-policy').value = 'frontier';
  $('compare-policy').value = 'frontier';
  $('map-select').replaceChildren(...maps.filter((n) => n.endsWith('.txt')).map((n) => new Option(n, n)));
  if (maps.includes('map_a.txt')) $('map-select').value = 'map_a.txt';

  const canvas = $('grid');
  canvas.addEventListener('mousedown', onDown);
  canvas.addEventListener('mousemove', onMove);
  canvas.addEventListener('mouseleave', () => { $('hover').textContent = ''; });
  window.addEventListener('mouseup', onUp);
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());

  $('resize').onclick = () => {
    const r = Math.max(3, Math.min(MAX_SIDE, Number($('rows').value) || 20));
    const c = Math.max(3, Math.min(MAX_SIDE, Number($('cols').value) || 20));
    const old = editor.grid;
    editor.grid = emptyGrid(r, c);
    // The interior is kept; the border moves with the edge (the old one does not stay as walls).
    const [oldR, oldC] = [old.length, old[0]?.length ?? 0];
    for (let i = 1; i < Math.min(r, oldR) - 1; i++) {
      for (let j = 1; j < Math.min(c, oldC) - 1; j++) editor.grid[i][j] = old[i][j];
    }
    // Entities cut off by the resize leave gaps; close them.
    for (const d of Object.keys(editor.roles)) if (!digits().includes(d)) delete editor.roles[d];
    syncSize();
    mapChanged();
  };
  $('clear').onclick = () => {
    editor.grid = emptyGrid(rows(), cols());
    editor.roles = {};
    editor.env = null;
    // A cleared map is a new one: exports are no longer named after the map it replaced.
    editor.name = 'untitled';
    mapChanged();
  };
  $('load-map').onclick = () => loadShippedMap($('map-select').value);
  $('import-apply').onclick = () => loadText($('import-text').value, 'imported');
  $('import-file').onchange = async (e) => {
    const file = e.target.files[0];
    if (file) loadText(await file.text(), file.name.replace(/\.[a-z]+$/, ''));
  };
  $('import-policy').onchange = (e) => loadPolicyFiles([...e.target.files]);
  $('export-map').onclick = () => download(`${editor.name}.txt`, mapText(), 'text/plain');
  $('export-scenario').onclick = exportScenario;
  $('share').onclick = async () => {
    saveHash();
    try {
      await navigator.clipboard.writeText(location.href);
      status('share link copied');
    } catch {
      status('the share link is in the address bar');
    }
  };
  $('play').onclick = () => (run.playing ? pause() : play());
  $('step').onclick = stepOnce;
  const speedLabel = () => {
    const v = SPEEDS[Number($('speed').value)];
    $('speed-label').textContent = v === Infinity ? 'max' : `${v} steps/s`;
  };
  $('speed').oninput = speedLabel;
  speedLabel();
  $('reset-same').onclick = () => resetSim(Number($('seed').value) || 0);
  $('reset-new').onclick = () => resetSim(Math.floor(Math.random() * 2 ** 32));
  $('seed').onchange = () => resetSim(Number($('seed').value) || 0);
  $('cap').onchange = () => {
    run.capSet = true;
    stopSim();
    draw();
  };
  $('coop-policy').onchange = $('adv-policy').onchange = $('compare-policy').onchange = $('compare').onchange = (event) => {
    stopSim();
    saveHash();
    showPolicyInfo();
    draw();
    // A trained policy brings its observation: say so when it is not the paper's.
    const e = learned.get(event.target.value);
    if (e && e.info.observation !== 'reference') {
      status(`${e.name} plays with its own observation: ${OBSERVATIONS[e.info.observation] ?? e.info.observation}`);
    }
  };
  $('train-start').onclick = startTraining;
  $('train-pause').onclick = () => trainWorker().postMessage({ command: training.state === 'paused' ? 'resume' : 'pause' });
  $('train-stop').onclick = () => trainWorker().postMessage({ command: 'stop' });
  $('download-weights').onclick = () => download('policy.safetensors', learned.get(TRAINED).weights, 'application/octet-stream');
  $('download-manifest').onclick = () => download('manifest.json', learned.get(TRAINED).manifest, 'application/json');
  showTraining();
  $('trails').onchange = $('heatmap').onchange = draw;
  $('help-open').onclick = () => $('help').showModal();
  $('help-close').onclick = () => $('help').close();
  document.addEventListener('keydown', onKey);
  addTitles();
  $('eval-run').onclick = evaluate;

  if (loadHash()) {
    syncSize();
    showPolicyInfo();
    mapChanged();
  } else {
    if (maps.includes('map_a.txt')) {
      await loadShippedMap('map_a.txt');
    } else {
      editor.grid = emptyGrid(20, 20);
      mapChanged();
    }
    // A first visit watches the best learned searcher that can play the map.
    const best = bestLearned();
    if (best) {
      $('coop-policy').value = best;
      saveHash();
      showPolicyInfo();
    }
  }
  // What a shared link could not restore is said last, so no later message hides it.
  if (run.linkNote) status(run.linkNote, true);
  requestAnimationFrame(tick);
  document.body.dataset.ready = 'true';
}

main().catch((e) => status(`failed to start: ${e.message}`, true));
