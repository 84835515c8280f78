// Pointer editing on board A (mouse, pen or touch): press or drag to draw with the chosen tool, drag to move an agent or a target, hover to read a cell, or, while a person plays an agent, click a neighbouring cell to move it; each event changes state, then the page renders.

import { humanClick, playingByHand } from './human.js';
import { applyTool, cellAt, colCount, isAgent, isTarget, moveEntity, rowCount } from './editor.js';
import { setStatus, state } from './state.js';
import { render } from './view.js';

/** The press in progress: `{ tool, last, press, pending }` while drawing (`pending`: the cell a finger pressed, not drawn yet), `{ move: [r, c], press }` while moving. */
let drag = null;
/** Counts presses, so the edits of one press (a dragged wall) undo as one. */
let presses = 0;

/**
 * Edits the map from the pointer on `canvas`; `changed(press)` runs after every change to the
 * map, with the press it belongs to.
 */
export function attachPointer(canvas, changed) {
  // The board fills the canvas, a cell per column across its shown width.
  const cellOf = (event) => {
    const rect = canvas.getBoundingClientRect();
    const s = rect.width / colCount(state.editor);
    return [Math.floor((event.clientY - rect.top) / s), Math.floor((event.clientX - rect.left) / s)];
  };
  const apply = (tool, r, c) => {
    const { changed: did, refused } = applyTool(state.editor, state.rules, tool, r, c);
    if (refused) setStatus(refused, true);
    if (did) changed(drag.press);
  };
  canvas.addEventListener('pointerdown', (event) => {
    if (event.button !== 0) return;
    event.preventDefault();
    // While a person plays an agent, a click moves it: the map is not edited under a playing board.
    if (playingByHand()) {
      humanClick(...cellOf(event));
      render();
      return;
    }
    // A touch that starts on the board stays the board's until it lifts, off the board too.
    canvas.setPointerCapture(event.pointerId);
    const [r, c] = cellOf(event);
    const { tool } = state.choice;
    presses += 1;
    if (tool === 'move') {
      const ch = cellAt(state.editor, r, c);
      if (ch && (isAgent(state.rules, ch) || isTarget(state.rules, ch))) drag = { move: [r, c], press: presses };
      return;
    }
    drag = { tool, last: `${r},${c}`, press: presses };
    // A finger may be starting a swipe that scrolls the page (the board lets up and down swipes
    // scroll): it draws once it lifts where it was, or moves sideways onto another cell.
    if (event.pointerType === 'touch') {
      Object.assign(drag, { pending: [r, c], x: event.clientX, y: event.clientY });
      return;
    }
    apply(tool, r, c);
    render();
  });
  /** Draws the cell a finger pressed, once it is a tap or a drag and not a swipe. */
  const settle = () => {
    if (!drag?.pending) return;
    const [r, c] = drag.pending;
    drag.pending = null;
    apply(drag.tool, r, c);
  };
  canvas.addEventListener('pointermove', (event) => {
    const [r, c] = cellOf(event);
    state.hover = hoverText(r, c);
    const key = `${r},${c}`;
    // Dragging paints walls or erases; placing tools place once per click.
    // Up or down, a finger that has not drawn yet is scrolling (the browser cancels it); sideways it draws.
    if (drag?.pending && Math.abs(event.clientX - drag.x) <= Math.max(8, Math.abs(event.clientY - drag.y))) return render();
    if (drag && !drag.move && key !== drag.last) {
      settle();
      drag.last = key;
      if (drag.tool === 'wall' || drag.tool === 'erase') apply(drag.tool, r, c);
    }
    render();
  });
  canvas.addEventListener('pointerleave', () => {
    state.hover = '';
    render();
  });
  const release = (event) => {
    settle();
    if (drag && drag.move && moveEntity(state.editor, state.rules, drag.move, cellOf(event))) changed(drag.press);
    drag = null;
    render();
  };
  canvas.addEventListener('pointerup', release);
  // The browser took the touch for a scroll: what it pressed is not drawn.
  canvas.addEventListener('pointercancel', () => { drag = null; });
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
}

/** The cell under the pointer in words: its place, the agent there and its role, and the problems there. */
function hoverText(r, c) {
  const { editor, rules, problems } = state;
  if (r < 0 || r >= rowCount(editor) || c < 0 || c >= colCount(editor)) return '';
  const here = problems.filter((p) => p.row === r && p.col === c).map((p) => p.reason);
  const ch = cellAt(editor, r, c);
  const agent = ch && isAgent(rules, ch) ? `: agent ${ch} (${editor.roles[ch] || 'cooperative'})` : '';
  return `row ${r}, column ${c}${agent}${here.length ? ` - ${here.join('; ')}` : ''}`;
}
