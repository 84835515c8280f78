// The editor model: the drawn map as a grid of characters of the map text format plus a role per start digit.
//
// The alphabet and the limits are the facade's (`mapRules()`, from core's `map` module), passed in
// as `rules`; whether a map is valid is for `validateMap` to say. Everything here changes
// `editor` = `{ grid, roles, env, name }` in place and draws nothing.

/** An empty map of `rows` x `cols`: floor inside a ring of walls. */
export function emptyGrid(rules, rows, cols) {
  return Array.from({ length: rows }, (_, r) =>
    Array.from({ length: cols }, (_, c) => (r === 0 || c === 0 || r === rows - 1 || c === cols - 1 ? rules.wall : rules.floor)));
}

/** The lines of a map text, without the blank lines at its end and the spaces at each line's end. */
function mapLines(text) {
  const lines = text.replace(/\r/g, '').split('\n').map((l) => l.replace(/\s+$/, ''));
  while (lines.length && lines[lines.length - 1] === '') lines.pop();
  return lines;
}

/** The grid of a map text; rows and columns past the largest side are cut off (`tooLarge` says when). */
export function gridFromText(rules, text) {
  return mapLines(text).slice(0, rules.maxSide).map((l) => Array.from(l).slice(0, rules.maxSide));
}

/** Why a map text is no map the page can draw (empty, binary, or larger than the largest side), or ''. */
export function notDrawable(rules, text) {
  if (typeof text !== 'string') return 'it carries no map';
  // Binary data read as text holds control characters or the replacement character.
  if (/[\u0000-\u0008\u000b\u000c\u000e-\u001f\ufffd]/.test(text)) {
    return "this is not a map text file: it holds binary data (a map is rows of '#', ' ', '1'-'9', 'A'-'H')";
  }
  const lines = mapLines(text);
  if (!lines.length) return 'it is empty';
  const [rows, cols] = [lines.length, Math.max(...lines.map((l) => Array.from(l).length))];
  if (rows > rules.maxSide || cols > rules.maxSide) {
    return `the map is ${rows}x${cols}, larger than the ${rules.maxSide}x${rules.maxSide} the page can draw`;
  }
  return '';
}

/** The map in the text format, one line per row. */
export const mapText = (editor) => editor.grid.map((row) => row.join('')).join('\n') + '\n';

export const rowCount = (editor) => editor.grid.length;
export const colCount = (editor) => Math.max(1, ...editor.grid.map((r) => r.length));
/** The character at a cell; `undefined` past the end of a short row. */
export const cellAt = (editor, r, c) => (editor.grid[r] && c < editor.grid[r].length ? editor.grid[r][c] : undefined);
export const isAgent = (rules, ch) => rules.agents.includes(ch);
export const isTarget = (rules, ch) => rules.targets.includes(ch);
export const isFloor = (rules, ch) => rules.floors.includes(ch);
/** A character the format does not know, which the board draws as itself. */
export const isUnknown = (rules, ch) => ch !== rules.wall && !isFloor(rules, ch) && !isAgent(rules, ch) && !isTarget(rules, ch);

function setCell(editor, rules, r, c, ch) {
  const row = editor.grid[r];
  while (row.length < c) row.push(rules.floor);
  row[c] = ch;
}

/** Start digits present, in order. */
export function agents(editor, rules) {
  return editor.grid.flat().filter((ch) => isAgent(rules, ch)).sort();
}

/** Target letters present, in order. */
export function targets(editor, rules) {
  return editor.grid.flat().filter((ch) => isTarget(rules, ch)).sort();
}

/** The role of each start digit in order, as the facade wants them (cooperative unless set). */
export function roleList(editor, rules) {
  const ds = agents(editor, rules);
  const n = ds.length ? rules.agents.indexOf(ds[ds.length - 1]) + 1 : 0;
  return Array.from({ length: n }, (_, i) => editor.roles[rules.agents[i]] || 'cooperative');
}

/** Roles from a list in start-digit order. */
export function setRoles(editor, rules, list) {
  editor.roles = {};
  list.forEach((role, i) => { editor.roles[rules.agents[i]] = role; });
}

/** Default roles for a loaded map: the paper's setting, the last start is the adversary (3+ agents). */
export function defaultRoles(editor, rules) {
  const ds = agents(editor, rules);
  editor.roles = {};
  ds.forEach((d, i) => { editor.roles[d] = ds.length >= 3 && i === ds.length - 1 ? 'adversary' : 'cooperative'; });
}

/** After removing a digit or letter, close the gap so digits and letters stay contiguous. */
function renumber(editor, rules, removed) {
  const closeGap = (alphabet, k) => (ch) => {
    const i = alphabet.indexOf(ch);
    return i > k ? alphabet[i - 1] : ch;
  };
  if (isAgent(rules, removed)) {
    const k = rules.agents.indexOf(removed);
    const roles = {};
    for (const [d, role] of Object.entries(editor.roles)) {
      const i = rules.agents.indexOf(d);
      if (i >= 0 && i < k) roles[d] = role;
      else if (i > k) roles[rules.agents[i - 1]] = role;
    }
    editor.roles = roles;
    replaceAll(editor, closeGap(rules.agents, k));
  } else if (isTarget(rules, removed)) {
    replaceAll(editor, closeGap(rules.targets, rules.targets.indexOf(removed)));
  }
}

function replaceAll(editor, f) {
  editor.grid = editor.grid.map((row) => row.map(f));
}

/**
 * Applies a drawing tool at a cell: `{ changed }`, or `{ changed: false, refused }` with the reason
 * when a limit of the format stops it.
 */
export function applyTool(editor, rules, tool, r, c) {
  const unchanged = { changed: false };
  if (r < 0 || r >= rowCount(editor) || c < 0 || c >= colCount(editor)) return unchanged;
  const before = cellAt(editor, r, c) ?? rules.floor;
  const occupied = isAgent(rules, before) || isTarget(rules, before);
  let after = before;
  if (tool === 'wall') after = rules.wall;
  else if (tool === 'erase') after = rules.floor;
  else if (tool === 'cooperative' || tool === 'adversary') {
    if (isAgent(rules, before)) {
      if (editor.roles[before] === tool) return unchanged;
      editor.roles[before] = tool;
      return { changed: true };
    }
    const n = agents(editor, rules).length;
    if (n >= rules.maxAgents) return { changed: false, refused: `at most ${rules.maxAgents} agents` };
    after = rules.agents[n];
    editor.roles[after] = tool;
  } else if (tool === 'target') {
    if (isTarget(rules, before)) return unchanged;
    const n = targets(editor, rules).length;
    if (n >= rules.maxTargets) {
      return { changed: false, refused: `at most ${rules.maxTargets} targets (${rules.targets[0]}-${rules.targets[rules.maxTargets - 1]})` };
    }
    after = rules.targets[n];
  }
  if (after === before) return unchanged;
  setCell(editor, rules, r, c, after);
  // Whatever stood here is gone: close the gap in the digits or letters.
  if (occupied) renumber(editor, rules, before);
  return { changed: true };
}

/** Moves the agent or target at `from` onto the floor cell `to`; true when it moved. */
export function moveEntity(editor, rules, [r0, c0], [r, c]) {
  const dest = cellAt(editor, r, c);
  if ((r === r0 && c === c0) || dest === undefined || !isFloor(rules, dest)) return false;
  setCell(editor, rules, r, c, cellAt(editor, r0, c0));
  setCell(editor, rules, r0, c0, rules.floor);
  return true;
}

/** Resizes to `rows` x `cols`: the interior is kept, the border moves with the edge. */
export function resize(editor, rules, rows, cols) {
  const old = editor.grid;
  editor.grid = emptyGrid(rules, rows, cols);
  // The old border does not stay as walls inside the new map.
  const [oldR, oldC] = [old.length, old[0]?.length ?? 0];
  for (let i = 1; i < Math.min(rows, oldR) - 1; i++) {
    for (let j = 1; j < Math.min(cols, oldC) - 1; j++) editor.grid[i][j] = old[i][j];
  }
  // Agents cut off by the resize lose their roles.
  const present = agents(editor, rules);
  for (const d of Object.keys(editor.roles)) if (!present.includes(d)) delete editor.roles[d];
}

/** The free cells of the drawn map (what the default episode cap is sized by). */
export const freeCells = (editor, rules) => editor.grid.flat().filter((ch) => ch !== rules.wall).length;
