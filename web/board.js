// The board renderer: draws a grid, and a frame or the editor's agents and targets, from what it is given.
//
// It reads nothing from the page: `view` = `{ editor, rules, frame, problems, cell, trails, heatmap,
// knowledge, inspection }` says what to draw (the frame of a playing Sim, or null for the map being
// edited; the problems to highlight, or none; whose copy of the team's knowledge to show, an agent's
// index or null for the truth; the inspected agent's `Sim.inspect`, or none) and `palette` the colours.

import { cellAt, colCount, isAgent, isTarget, isUnknown, rowCount } from './editor.js';
import { heatColor } from './palette.js';

/** The cell size in pixels that fits a `rows` x `cols` grid in `px` (at least 4). */
export const cellSize = (px, rows, cols) => Math.max(4, Math.floor(px / Math.max(rows, cols)));

/** Draws one board on `canvas`, resizing it to the grid. */
export function drawBoard(canvas, view, palette) {
  const { editor, frame: f, cell: s } = view;
  const [rows, cols] = [rowCount(editor), colCount(editor)];
  const w = cols * s;
  const h = rows * s;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext('2d');
  g.fillStyle = palette.floor;
  g.fillRect(0, 0, w, h);
  const heat = f && view.heatmap ? f.visits : null;
  const maxHeat = heat ? Math.max(1, ...heat) : 1;
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      const ch = cellAt(editor, r, c);
      if (ch === undefined) {
        g.fillStyle = palette.outside;
        g.fillRect(c * s, r * s, s, s);
      } else if (ch === view.rules.wall) {
        g.fillStyle = palette.wall;
        g.fillRect(c * s, r * s, s, s);
      } else if (heat && heat[r * cols + c] > 0 && f.cols === cols) {
        g.fillStyle = heatColor(palette, 0.15 + 0.7 * Math.sqrt(heat[r * cols + c] / maxHeat));
        g.fillRect(c * s, r * s, s, s);
      }
      g.strokeStyle = palette.grid;
      g.strokeRect(c * s + 0.5, r * s + 0.5, s - 1, s - 1);
    }
  }
  if (f) drawFrame(g, f, s, view, palette); else drawEditorEntities(g, view, s, palette);
  if (f && view.inspection) drawInspection(g, f, view.inspection, s, palette);
  drawProblems(g, view, s, palette);
}

/** The unit step of each action (up, down, left, right, stay) as [row, col]. */
const MOVES = [[-1, 0], [1, 0], [0, -1], [0, 1], [0, 0]];

/**
 * What the inspected agent sees and would do: its observation window outlined, an arrow per
 * action sized by its probability (a learned policy), or one arrow for the action it took or
 * takes next (a planner, or a recording played again).
 */
function drawInspection(g, f, inspection, s, palette) {
  const { agent, probs, window: area } = inspection;
  g.strokeStyle = palette.inspect;
  g.lineWidth = Math.max(1.5, s / 10);
  if (area) {
    const [top, left, bottom, right] = area;
    g.setLineDash([Math.max(3, s / 3), Math.max(2, s / 5)]);
    g.strokeRect(left * s + 1, top * s + 1, (right - left + 1) * s - 2, (bottom - top + 1) * s - 2);
    g.setLineDash([]);
  }
  const [r, c] = f.positions[agent];
  const shown = probs ?? MOVES.map((_, k) => (k === (inspection.nextAction ?? inspection.lastAction) ? 1 : 0));
  shown.forEach((p, k) => { if (p > 0.005) arrow(g, r, c, MOVES[k], p, s, palette.inspect); });
  g.lineWidth = 1;
}

/** An arrow from the centre of cell (r, c) along `move`, as long as `p` of a cell and a half (a ring for staying). */
function arrow(g, r, c, [dr, dc], p, s, color) {
  const [x, y] = [(c + 0.5) * s, (r + 0.5) * s];
  g.strokeStyle = color;
  g.fillStyle = color;
  g.lineWidth = Math.max(1.5, s * (0.05 + 0.15 * p));
  if (!dr && !dc) {
    g.beginPath();
    g.arc(x, y, s * (0.15 + 0.35 * p), 0, Math.PI * 2);
    g.stroke();
    return;
  }
  const len = s * (0.3 + 1.2 * p);
  const [x1, y1] = [x + dc * len, y + dr * len];
  g.beginPath();
  g.moveTo(x, y);
  g.lineTo(x1, y1);
  g.stroke();
  const head = Math.max(3, s * 0.25);
  g.beginPath();
  g.moveTo(x1 + dc * head, y1 + dr * head);
  g.lineTo(x1 - dr * head * 0.7, y1 + dc * head * 0.7);
  g.lineTo(x1 + dr * head * 0.7, y1 - dc * head * 0.7);
  g.closePath();
  g.fill();
}

/** The problems' cells outlined, and unknown characters drawn as themselves so the reason shows in place. */
function drawProblems(g, { editor, rules, problems }, s, palette) {
  for (const p of problems) {
    if (p.row === undefined || p.row === null) continue;
    const c = p.col ?? 0;
    g.strokeStyle = palette.bad;
    g.lineWidth = Math.max(2, s / 8);
    g.strokeRect(c * s + 1, p.row * s + 1, s - 2, s - 2);
    g.fillStyle = palette.badFill;
    g.fillRect(c * s, p.row * s, s, s);
    g.lineWidth = 1;
  }
  if (!problems.length) return;
  editor.grid.forEach((row, r) => row.forEach((ch, c) => {
    if (isUnknown(rules, ch)) label(g, ch, c, r, s, palette.bad);
  }));
}

function drawEditorEntities(g, { editor, rules }, s, palette) {
  editor.grid.forEach((row, r) => row.forEach((ch, c) => {
    if (isTarget(rules, ch)) drawTarget(g, c, r, s, palette.target, ch, palette);
    else if (isAgent(rules, ch)) drawAgent(g, c, r, s, editor.roles[ch] === 'adversary' ? palette.adv : palette.coop, ch, palette);
  }));
}

/** The copy of agent `knowledge` in frame `f`, when the frame carries one. */
export const copyShown = (f, knowledge) => (knowledge === null || !f.copies ? null : f.copies[knowledge] ?? null);

function drawFrame(g, f, s, { rules, trails, knowledge }, palette) {
  const found = (m) => f.foundAt[m] !== undefined && f.foundAt[m] !== null;
  const copy = copyShown(f, knowledge);
  if (copy) drawCopy(g, f, copy, s, palette);
  f.targets.forEach(([r, c], m) => {
    let color = found(m) ? palette.found : f.spoofed[m] ? palette.spoofed : palette.target;
    // A copy shows what its agent believes: found only when it was told, false when an adversary told it.
    if (copy) color = copy.falseTargets.includes(m) ? palette.false : copy.board[m] ? palette.found : palette.target;
    drawTarget(g, c, r, s, color, rules.targets[m], palette);
    if (copy && copy.falseTargets.includes(m)) cross(g, c, r, s, palette.label);
  });
  if (f.commRadius !== undefined && f.commRadius !== null) drawLinks(g, f, s, palette);
  if (trails) {
    f.trails.forEach((trail, i) => {
      if (trail.length < 2) return;
      g.strokeStyle = f.roles[i] === 'adversary' ? palette.trailAdv : palette.trail;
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
    drawAgent(g, c, r, s, f.roles[i] === 'adversary' ? palette.adv : palette.coop, rules.agents[i], palette);
  });
  // A found or spoofed target under an agent stays visible: a ring in its colour over the agent.
  f.targets.forEach(([r, c], m) => {
    if (!(found(m) || f.spoofed[m]) || !f.positions.some(([pr, pc]) => pr === r && pc === c)) return;
    g.strokeStyle = found(m) ? palette.found : palette.spoofed;
    g.lineWidth = Math.max(2, s / 7);
    const pad = Math.max(1, s * 0.08);
    g.strokeRect(c * s + pad, r * s + pad, s - 2 * pad, s - 2 * pad);
    g.lineWidth = 1;
  });
}

/** The cells a copy believes visited, tinted, and the false ones crossed out. */
function drawCopy(g, f, copy, s, palette) {
  g.fillStyle = palette.told;
  copy.visited.forEach((v, k) => {
    if (v) g.fillRect((k % f.cols) * s, Math.floor(k / f.cols) * s, s, s);
  });
  for (const [r, c] of copy.falseCells) cross(g, c, r, s, palette.false);
}

/** A dashed line between each pair of agents in range. */
function drawLinks(g, f, s, palette) {
  g.strokeStyle = palette.link;
  g.lineWidth = Math.max(1, s / 10);
  g.setLineDash([Math.max(2, s / 4), Math.max(2, s / 5)]);
  for (const [a, b] of f.links) {
    const [[ra, ca], [rb, cb]] = [f.positions[a], f.positions[b]];
    g.beginPath();
    g.moveTo((ca + 0.5) * s, (ra + 0.5) * s);
    g.lineTo((cb + 0.5) * s, (rb + 0.5) * s);
    g.stroke();
  }
  g.setLineDash([]);
  g.lineWidth = 1;
}

function cross(g, c, r, s, color) {
  const pad = Math.max(1, s * 0.2);
  g.strokeStyle = color;
  g.lineWidth = Math.max(1.5, s / 8);
  g.beginPath();
  g.moveTo(c * s + pad, r * s + pad);
  g.lineTo((c + 1) * s - pad, (r + 1) * s - pad);
  g.moveTo((c + 1) * s - pad, r * s + pad);
  g.lineTo(c * s + pad, (r + 1) * s - pad);
  g.stroke();
  g.lineWidth = 1;
}

function drawTarget(g, c, r, s, color, text, palette) {
  const pad = Math.max(1, s * 0.12);
  g.fillStyle = color;
  g.fillRect(c * s + pad, r * s + pad, s - 2 * pad, s - 2 * pad);
  label(g, text, c, r, s, palette.label);
}

function drawAgent(g, c, r, s, color, text, palette) {
  g.fillStyle = color;
  g.beginPath();
  g.arc((c + 0.5) * s, (r + 0.5) * s, s * 0.42, 0, Math.PI * 2);
  g.fill();
  label(g, text, c, r, s, palette.label);
}

function label(g, text, c, r, s, color) {
  if (s < 10) return;
  g.fillStyle = color;
  g.font = `bold ${Math.floor(s * 0.6)}px system-ui, sans-serif`;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(text, (c + 0.5) * s, (r + 0.55) * s);
}
