// The editor's undo and redo: every drawn map a person made, in order, with the place of the one shown; no DOM.
//
// Each entry is a copy of the editor (`grid`, `roles`, `env`, `name`). The edits of one pointer
// press (a dragged wall) share its number and make one entry, so one undo takes the whole stroke back.

import { state } from './state.js';

/** The most maps kept; the oldest go first. */
export const HISTORY_LIMIT = 200;

const copyOf = (editor) => ({
  grid: editor.grid.map((row) => [...row]), roles: { ...editor.roles }, env: editor.env ? structuredClone(editor.env) : null, name: editor.name,
});
const keyOf = (entry) => JSON.stringify(entry);

/** Keeps the drawn map as the newest entry (unless it is the one shown); a later edit of the same `press` replaces it. */
export function recordEdit(editor, press = null) {
  const h = state.history;
  const entry = copyOf(editor);
  const key = keyOf(entry);
  const shown = h.entries[h.at];
  if (shown && shown.key === key) return;
  h.entries.length = h.at + 1;
  if (shown && press !== null && shown.press === press && h.at > 0) h.entries[h.at] = { entry, key, press };
  else h.entries.push({ entry, key, press });
  if (h.entries.length > HISTORY_LIMIT) h.entries.splice(0, h.entries.length - HISTORY_LIMIT);
  h.at = h.entries.length - 1;
}

/** Whether there is an earlier map to go back to, or a later one to go forward to. */
export const canUndo = () => state.history.at > 0;
export const canRedo = () => state.history.at < state.history.entries.length - 1;

/** Puts the entry `by` steps from the one shown (-1 undo, +1 redo) into `editor`; false when there is none. */
export function stepHistory(editor, by) {
  const h = state.history;
  const next = h.at + by;
  if (next < 0 || next >= h.entries.length) return false;
  h.at = next;
  Object.assign(editor, copyOf(h.entries[next].entry));
  return true;
}
