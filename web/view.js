// What the page shows of the state: the status line, the map's problems, the episode's stats, the controls' values and the boards.

import { BOARD_PX, COMPARE_PX, SPEEDS, state } from './state.js';
import { cellSize, copyShown, drawBoard } from './board.js';
import { optionLabel } from './catalogue.js';
import { agents, colCount, rowCount, targets } from './editor.js';
import { readPalette } from './palette.js';

export const $ = (id) => document.getElementById(id);
let palette = null;

/** Reads the colours; called once the stylesheet has loaded. */
export function initView() {
  palette = readPalette();
}

/** The colours read by `initView`. */
export const colours = () => palette;

export function status(text, error = false) {
  const el = $('status');
  el.textContent = text;
  el.classList.toggle('error', error);
}

/** Lists the map's problems and sums them up in the status line (or the map's size and contents). */
export function showProblems() {
  const { editor, rules, problems } = state;
  $('errors').replaceChildren(...problems.map((p) => {
    const li = document.createElement('li');
    li.textContent = p.message;
    return li;
  }));
  const size = `map ${rowCount(editor)}x${colCount(editor)}`;
  const [n, m] = [agents(editor, rules).length, targets(editor, rules).length];
  // A problem of the whole map has no cell to highlight: its reason is the message.
  const whole = problems.filter((p) => p.row === undefined || p.row === null);
  if (whole.length) status(`${problems.length} problem(s) in the map: ${whole.map((p) => p.reason).join('; ')}`, true);
  else if (problems.length) status(`${problems.length} problem(s) in the map: fix the highlighted cells`, true);
  else if (!m) status(`${size}: ${n} agent(s) and no target yet: place one with the target tool`);
  else status(`${size}: ${n} agent(s), ${m} target(s)`);
}

/** The run in words: which team policies, which adversary policy, which seed. */
export function describeRun() {
  const { choice } = state;
  const b = choice.comparing ? ` vs ${optionLabel(choice.compare, 'cooperative')}` : '';
  return `team ${optionLabel(choice.cooperative, 'cooperative')}${b}; adversary ${optionLabel(choice.adversary, 'adversary')}; seed ${choice.seed}`;
}

/** The controls show the choice (the selects' options are the catalogue's to fill). */
export function showChoice() {
  const { choice } = state;
  $('coop-policy').value = choice.cooperative;
  $('adv-policy').value = choice.adversary;
  $('compare-policy').value = choice.compare;
  $('compare').checked = choice.comparing;
  $('seed').value = choice.seed;
  $('cap').value = choice.cap;
  $('speed').value = choice.speed;
  const v = SPEEDS[choice.speed];
  $('speed-label').textContent = v === Infinity ? 'max' : `${v} steps/s`;
  $('trails').checked = choice.trails;
  $('heatmap').checked = choice.heatmap;
  $('comm-radius').value = choice.radius ?? '';
  for (const radio of document.querySelectorAll('input[name="tool"]')) radio.checked = radio.value === choice.tool;
  showPlaying();
}

/** The Play button says what it would do. */
export function showPlaying() {
  $('play').textContent = state.session.playing ? 'Pause' : 'Play';
}

/** The cap field shows the episode cap (set from the map's size until a person sets it). */
export function showCap() {
  $('cap').value = state.choice.cap;
}

/** Step, flow time, oracle bound, active head and seed of each board, and the team board of targets. */
export function showStats() {
  const [a, b] = state.session.boards.map((board) => board.frame);
  const flow = (f) => (f && f.flowTime !== undefined ? f.flowTime : '-');
  $('stat-step').textContent = a ? a.step : 0;
  $('stat-flow').textContent = flow(a);
  $('stat-oracle').textContent = a && a.oracle !== undefined ? a.oracle : '-';
  $('stat-head').textContent = a ? a.head : '-';
  $('stat-seed').textContent = a ? a.seed : '-';
  $('stat-flow-b').textContent = flow(b);
  $('stat-step-b').textContent = b ? b.step : '-';
  $('stat-head-b').textContent = b ? b.head : '-';
  showKnowledgeChoice(a);
  const copy = a ? copyShown(a, knowledgeShown()) : null;
  $('stat-links').textContent = a ? linksText(a) : '-';
  $('stat-copy').textContent = copy ? copyText(copy) : a && a.copies ? 'the truth' : '-';
  $('targets').replaceChildren(...targets(state.editor, state.rules).map((letter, m) => {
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
  }));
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

/** Whose knowledge the boards show: an agent's index, or null for the truth. */
export const knowledgeShown = () => (state.choice.view === 'truth' ? null : Number(state.choice.view));

/**
 * The Show select offers the truth and, when board A's frame carries copies (a finite radius or a
 * falsifying adversary), each searcher's copy; it is rebuilt only when that list changes.
 */
function showKnowledgeChoice(f) {
  const select = $('knowledge-view');
  const searchers = f && f.copies ? f.copies.map((c, i) => (c ? i : null)).filter((i) => i !== null) : [];
  const key = searchers.join(',');
  if (select.dataset.key !== key) {
    select.dataset.key = key;
    select.replaceChildren(new Option('the truth', 'truth'),
      ...searchers.map((i) => new Option(`searcher ${state.rules.agents[i]}'s copy`, String(i))));
    select.disabled = !searchers.length;
    select.title = searchers.length ? "Whose knowledge the board shows: the truth, or one searcher's copy"
      : 'Each searcher keeps its own copy only with a communication radius or a falsifying adversary';
  }
  if (!searchers.map(String).includes(state.choice.view)) state.choice.view = 'truth';
  select.value = state.choice.view;
}

/** The size of a board's cells now (smaller when two boards are shown). */
export const boardCell = () => cellSize(state.choice.comparing ? COMPARE_PX : BOARD_PX, rowCount(state.editor), colCount(state.editor));

/** Draws board A (with the editor's problems) and, in compare mode, board B. */
export function draw() {
  const { editor, rules, choice, session } = state;
  const view = (board, problems) => ({
    editor, rules, problems, frame: board?.frame ?? null, cell: boardCell(), trails: choice.trails, heatmap: choice.heatmap,
    knowledge: knowledgeShown(),
  });
  drawBoard($('grid'), view(session.boards[0], state.problems), palette);
  $('board-b').hidden = !choice.comparing;
  if (choice.comparing) drawBoard($('grid-b'), view(session.boards[1], []), palette);
  $('caption-a').textContent = choice.comparing ? `A: ${optionLabel(choice.cooperative, 'cooperative')}` : '';
  $('caption-b').textContent = choice.comparing ? `B: ${optionLabel(choice.compare, 'cooperative')}` : '';
  if (!document.body.dataset.firstFrameMs) document.body.dataset.firstFrameMs = performance.now().toFixed(0);
}
