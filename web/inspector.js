// The policy inspector's model: which agent is inspected, and what its policy sees and would do at the board's step (`Sim.inspect`); it draws nothing.

import { state } from './state.js';

/** Board `board`'s inspection of the chosen agent now, or null (no agent chosen, or not on this map). */
export function inspectionOf(board) {
  const agent = state.choice.inspect;
  if (agent === null || !board || agent >= board.frame.positions.length) return null;
  try {
    return board.sim.inspect(agent);
  } catch {
    return null;
  }
}

/** The inspector select chose `value` (an agent's index, '' for nobody); every board's inspection follows. */
export function chooseInspected(value) {
  state.choice.inspect = value === '' ? null : Number(value);
  for (const b of state.session.boards) b.inspection = inspectionOf(b);
}

/** The action names in the facade's order. */
export const ACTIONS = ['up', 'down', 'left', 'right', 'stay'];

/** The head names of the trained policy catalogue entry `entry` (its manifest's), or none. */
export function headNames(entry) {
  try {
    return JSON.parse(entry.manifest).heads ?? [];
  } catch {
    return [];
  }
}
