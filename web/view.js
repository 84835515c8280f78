// The one render path: `render()` draws the whole page from state (controls, selects, status, problems, stats, boards, training and evaluation), each part only when what it shows changed.
//
// Actions change state and then call `render()`, and the frame loop calls it every frame; nothing
// is read back from the page. Writes go through dom.js, which skips what is already shown, and the
// costly parts (options, lists, boards, curves) redraw only when their inputs changed, so a
// render that changes nothing costs next to nothing.

import { copyShown, cellSize, drawBoard } from './board.js';
import { TRAINED, learnedEntry, optionLabel } from './catalogue.js';
import { renderPolicies } from './catalogue-view.js';
import { drawCurves, resetCurves } from './curves.js';
import { $, changed, forget, put, setChecked, setDisabled, setText, setValue } from './dom.js';
import { colCount, mapText, roleList, rowCount, targets } from './editor.js';
import { canRedo, canUndo } from './history.js';
import { renderInstruments } from './instrument-view.js';
import { readPalette } from './palette.js';
import { copyHolders } from './session.js';
import { embedded, fullPageUrl } from './site.js';
import { BOARD_PX, COMPARE_PX, SPEEDS, state } from './state.js';

/** The tool radios by the tool each chooses. */
const TOOLS = { wall: 'tool-wall', erase: 'tool-erase', cooperative: 'tool-coop', adversary: 'tool-adv', target: 'tool-target', move: 'tool-move' };

let palette = null;
/** The plotting library (uPlot), or null: the curves then use a plain canvas. */
let uPlot = null;

/** Reads the colours (once the stylesheet has loaded) and takes the plotting library. */
export function initView(plotting) {
  palette = readPalette();
  uPlot = plotting;
}

/** Draws the page from state. */
export function render() {
  renderStatus();
  // Until the facade has started there is only the status line to show.
  if (!state.rules) return;
  // One key for the drawn map, for the parts that show it.
  const mapKey = `${roleList(state.editor, state.rules).join()}|${mapText(state.editor)}`;
  renderHeader();
  renderControls();
  renderPolicies();
  renderStats(mapKey);
  if (palette) renderBoards(mapKey);
  renderInstruments();
  renderTraining();
  renderEvaluation();
}

/** The version, the fields' limits, the shipped maps and the help dialog. */
function renderHeader() {
  const { rules } = state;
  setText('version', state.version ? `adversar ${state.version}` : '');
  // The embed's link out opens the scene now in the address bar on the full page.
  if (embedded) put($('full-page'), 'href', fullPageUrl());
  if (changed('limits', rules)) {
    for (const id of ['rows', 'cols']) put($(id), 'max', String(rules.maxSide));
    put($('cap'), 'max', String(rules.maxEpisodeLength));
    put($('comm-radius'), 'max', String(rules.maxCommRadius));
  }
  const maps = $('map-select');
  if (changed('maps', state.maps)) {
    maps.replaceChildren(...state.maps.map((name) => new Option(name, name)));
    forget(maps);
  }
  put(maps, 'value', state.choice.map);
  if (changed('help', state.help)) {
    if (state.help) $('help').showModal();
    else $('help').close();
  }
}

/** Every field, box and radio shows the state: what is typed and not yet committed, else the choice. */
function renderControls() {
  const { choice, fields, training, session } = state;
  setValue('rows', fields.rows);
  setValue('cols', fields.cols);
  setValue('import-text', fields.importText);
  setDisabled('undo', !canUndo());
  setDisabled('redo', !canRedo());
  for (const [tool, id] of Object.entries(TOOLS)) setChecked(id, tool === choice.tool);
  setChecked('compare', choice.comparing);
  setText('play', session.playing ? 'Pause' : 'Play');
  setValue('speed', choice.speed);
  const speed = SPEEDS[choice.speed];
  setText('speed-label', speed === Infinity ? 'max' : `${speed} steps/s`);
  setValue('seed', fields.seed ?? choice.seed);
  setValue('cap', fields.cap ?? choice.cap);
  setValue('comm-radius', fields.radius ?? choice.radius ?? '');
  setChecked('trails', choice.trails);
  setChecked('heatmap', choice.heatmap);
  setValue('train-goal', training.settings.goal);
  setValue('train-observation', training.settings.observation);
  setValue('train-steps', training.settings.steps);
  setValue('eval-n', state.evaluation.episodes);
}

/** The status line, the map's problems and what is under the pointer. */
function renderStatus() {
  setText('status', state.status.text);
  put($('status'), 'className', state.status.error ? 'status error' : 'status');
  if (changed('problems', state.problems)) {
    $('errors').replaceChildren(...state.problems.map((p) => {
      const li = document.createElement('li');
      li.textContent = p.message;
      return li;
    }));
  }
  setText('hover', state.hover);
}

/** Whose knowledge the boards show: an agent's index, or null for the truth. */
const knowledgeShown = () => (state.choice.view === 'truth' ? null : Number(state.choice.view));

/** Step, flow time, oracle bound, active head and seed of each board, who is in range, the copy shown, and the team board of targets. */
function renderStats(mapKey) {
  const [a, b] = state.session.boards.map((board) => board.frame);
  const flow = (f) => (f && f.flowTime !== undefined ? f.flowTime : '-');
  setText('stat-step', a ? a.step : 0);
  setText('stat-flow', flow(a));
  setText('stat-oracle', a && a.oracle !== undefined ? a.oracle : '-');
  setText('stat-head', a ? a.head : '-');
  // An imported episode plays the environment seed its file names.
  setText('stat-seed', a ? (a.imported ? state.session.boards[0].envSeed : a.seed) : '-');
  setText('stat-flow-b', flow(b));
  setText('stat-step-b', b ? b.step : '-');
  setText('stat-head-b', b ? b.head : '-');
  renderKnowledgeChoice(a);
  const copy = a ? copyShown(a, knowledgeShown()) : null;
  setText('stat-links', a ? linksText(a) : '-');
  setText('stat-copy', copy ? copyText(copy) : a && a.copies ? 'the truth' : '-');
  if (changed('targets', a, copy, mapKey)) $('targets').replaceChildren(...targets(state.editor, state.rules).map((letter, m) => targetRow(letter, m, a, copy)));
}

/** One target's row of the team board: what the team (or the copy shown) believes of it, and when it was found. */
function targetRow(letter, m, a, copy) {
  const tr = document.createElement('tr');
  let board = 'missing';
  let foundAt = '-';
  if (a) {
    if (a.foundAt[m] !== undefined && a.foundAt[m] !== null) { board = 'found'; foundAt = String(a.foundAt[m]); }
    else if (a.spoofed[m]) board = 'spoofed';
  }
  // The copy shown says what its agent believes.
  if (copy) board = copy.falseTargets.includes(m) ? 'false' : copy.board[m] ? 'found' : 'missing';
  for (const [text, cls] of [[letter, ''], [board, board], [foundAt, '']]) {
    const td = document.createElement('td');
    td.textContent = text;
    if (cls) td.className = cls;
    tr.append(td);
  }
  tr.id = `target-${letter}`;
  return tr;
}

/** Who hears whom in frame `f`, by start digit. */
function linksText(f) {
  if (f.commRadius === undefined || f.commRadius === null) return 'everyone (unlimited)';
  const digit = (i) => state.rules.agents[i];
  return f.links.length ? f.links.map(([a, b]) => `${digit(a)}-${digit(b)}`).join(', ') : 'nobody';
}

/** What a copy holds, and how much of it is false. */
function copyText(copy) {
  const visited = copy.visited.filter(Boolean).length;
  const found = copy.board.filter(Boolean).length;
  return `${visited} cells visited (${copy.falseCells.length} false), ${found} targets found (${copy.falseTargets.length} false)`;
}

/**
 * The Show select offers the truth and, when board A's frame carries copies (a finite radius or a
 * falsifying adversary), each searcher's copy; it is rebuilt only when that list changes.
 */
function renderKnowledgeChoice(f) {
  const select = $('knowledge-view');
  const searchers = copyHolders(f);
  if (changed('knowledge', searchers.join())) {
    select.replaceChildren(new Option('the truth', 'truth'),
      ...searchers.map((i) => new Option(`searcher ${state.rules.agents[i]}'s copy`, String(i))));
    forget(select);
    put(select, 'disabled', !searchers.length);
    put(select, 'title', searchers.length ? "Whose knowledge the board shows: the truth, or one searcher's copy"
      : 'Each searcher keeps its own copy only with a communication radius or a falsifying adversary');
  }
  put(select, 'value', state.choice.view);
}

/** Draws board A (with the editor's problems) and, in compare mode, board B, when what they show changed. */
function renderBoards(mapKey) {
  const { editor, rules, choice, session, problems } = state;
  const [a, b] = session.boards;
  const cell = cellSize(choice.comparing ? COMPARE_PX : BOARD_PX, rowCount(editor), colCount(editor));
  put($('board-b'), 'hidden', !choice.comparing);
  setText('caption-a', choice.comparing ? `A: ${optionLabel(choice.cooperative, 'cooperative')}` : '');
  setText('caption-b', choice.comparing ? `B: ${optionLabel(choice.compare, 'cooperative')}` : '');
  if (!changed('boards', a?.frame, b?.frame, a?.inspection, b?.inspection, problems, mapKey, cell, choice.trails, choice.heatmap, choice.view, choice.comparing)) return;
  const view = (board, shown) => ({
    editor, rules, problems: shown, frame: board?.frame ?? null, cell, trails: choice.trails, heatmap: choice.heatmap,
    knowledge: knowledgeShown(), inspection: board?.inspection ?? null,
  });
  drawBoard($('grid'), view(a, problems), palette);
  if (choice.comparing) drawBoard($('grid-b'), view(b, []), palette);
  if (!document.body.dataset.firstFrameMs) document.body.dataset.firstFrameMs = performance.now().toFixed(0);
}

/** The training run's buttons, progress bar and status line, the downloads, and the curves when new points came. */
function renderTraining() {
  const t = state.training;
  const busy = t.state === 'training' || t.state === 'paused' || t.state === 'starting';
  // The rate falls once the replay buffer holds a batch: from then on every 100 steps also run
  // the update cycles, which cost more than the steps themselves.
  const left = t.stepsPerSecond > 0 ? Math.max(0, t.totalSteps - t.globalStep) / t.stepsPerSecond : 0;
  const eta = t.state === 'training' && left > 0 ? `, about ${left < 90 ? `${left.toFixed(0)} s` : `${(left / 60).toFixed(0)} min`} left` : '';
  setDisabled('train-start', busy);
  setDisabled('train-pause', !busy);
  setText('train-pause', t.state === 'paused' ? 'Resume' : 'Pause');
  setDisabled('train-stop', !busy);
  put($('train-progress'), 'max', Math.max(1, t.totalSteps));
  put($('train-progress'), 'value', t.globalStep);
  const pct = t.totalSteps ? ((100 * t.globalStep) / t.totalSteps).toFixed(0) : 0;
  // While it trains, the rate of the last few seconds; once it ended, the rate over the run.
  const ended = t.state === 'done' || t.state === 'stopped';
  const rate = `${ended ? `${t.averageStepsPerSecond.toFixed(0)} steps/s over the run` : `${t.stepsPerSecond.toFixed(0)} steps/s`}${t.engine ? ` on ${t.engine}` : ''}`;
  setText('train-status', t.state === 'error' ? `error: ${t.error}` : t.state === 'idle'
    ? 'quick preset on this map and seed; steps/s falls once the updates start (when the replay buffer holds a batch, after a few hundred steps), since every 100 steps then also train the networks'
    : `${t.state}: ${t.globalStep} / ${t.totalSteps} steps (${pct}%), ${rate}, head ${t.head}, ${t.points.length} episodes${eta}`);
  const nothingTrained = !learnedEntry(TRAINED);
  setDisabled('download-weights', nothingTrained);
  setDisabled('download-manifest', nothingTrained);
  if (changed('run', t.run)) resetCurves();
  // Each report of the worker moves the step on; a new run starts new points.
  if (palette && changed('curves', t.points, t.points.length, t.globalStep, t.totalSteps)) {
    drawCurves({ canvas: $('train-curve'), host: $('train-plots'), uPlot, run: t, palette });
  }
}

/** The evaluation's button, its progress or error line, and its table with the settings it played. */
function renderEvaluation() {
  const e = state.evaluation;
  setDisabled('eval-run', e.running);
  setText('eval-result', e.result);
  setValue('eval-n', e.episodes);
  setChecked('eval-per', e.perInstantiation);
  const table = e.table;
  put($('eval-table'), 'hidden', !table);
  put($('eval-actions'), 'hidden', !table);
  put($('eval-per-table'), 'hidden', !table || !e.perInstantiation);
  if (!changed('evaluation', table)) return;
  if (!table) {
    $('eval-rows').replaceChildren();
    setText('eval-settings', '');
    setText('eval-per-table', '');
    return;
  }
  const f = (v) => (v === null || v === undefined ? '-' : v.toFixed(1));
  $('eval-rows').replaceChildren(...table.rows.map((r, k) => {
    const tr = document.createElement('tr');
    const name = optionLabel(e.teams[k] ?? r.cooperative, 'cooperative');
    for (const text of [name, `${r.successes}/${r.flowTimes.length}`, f(r.meanAll), f(r.median), f(r.std), `${r.min}-${r.max}`, f(r.meanOracle)]) {
      const td = document.createElement('td');
      td.textContent = text;
      tr.append(td);
    }
    return tr;
  }));
  setText('eval-settings', `against ${optionLabel(e.adversary, 'adversary')}: ${table.envs} instantiations per team from master seed ${table.seed}, cap ${table.cap} steps (an unfinished one counts as the cap in mean, median and spread); the same instantiations for every team, as adversar eval --envs ${table.envs} --cap ${table.cap} --seed ${table.seed} plays them; oracle: the bound when the targets are known.${table.notes.length ? ` Note: ${table.notes.join('; ')}.` : ''}`);
  const per = table.rows.map((r) => `${r.cooperative.padEnd(22)} ${r.flowTimes.map((t) => t ?? '-').join(' ')}`);
  per.push(`${'oracle bound'.padEnd(22)} ${(table.rows[0]?.oracle ?? []).map((t) => t ?? '-').join(' ')}`);
  setText('eval-per-table', `flow time of each instantiation (- = not finished within ${table.cap}):\n${per.join('\n')}`);
}
