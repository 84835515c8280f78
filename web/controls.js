// The controls' actions: each changes the state (the map re-validated in Rust, the policies re-judged, the link saved); the caller renders.

import { validateMap } from './pkg/adversar_wasm.js';
import { isLearned } from './build-sim.js';
import { OBSERVATIONS, bestLearned, learnedEntry, offered, settlePolicies, trainedRoles, unfit } from './catalogue.js';
import { agents, colCount, emptyGrid, freeCells, gridFromText, mapText, notDrawable, resize, rowCount, setRoles, targets } from './editor.js';
import { fetchShippedMap, importPolicy, importText } from './files.js';
import { recordEdit, stepHistory } from './history.js';
import { readWhole } from './numbers.js';
import { resetSession, stopSession } from './session.js';
import { saveHash } from './share.js';
import { SPEEDS, setStatus, state } from './state.js';

/** The rows and columns fields show the map's size. */
export function syncSize() {
  state.fields.rows = String(rowCount(state.editor));
  state.fields.cols = String(colCount(state.editor));
}

/** The map's problems summed up, or its size and contents: `[text, error]` for the status line. */
function mapSummary() {
  const { editor, rules, problems } = state;
  const size = `map ${rowCount(editor)}x${colCount(editor)}`;
  const [n, m] = [agents(editor, rules).length, targets(editor, rules).length];
  // A problem of the whole map has no cell to highlight: its reason is the message.
  const whole = problems.filter((p) => p.row === undefined || p.row === null);
  if (whole.length) return [`${problems.length} problem(s) in the map: ${whole.map((p) => p.reason).join('; ')}`, true];
  if (problems.length) return [`${problems.length} problem(s) in the map: fix the highlighted cells`, true];
  if (!m) return [`${size}: ${n} agent(s) and no target yet: place one with the target tool`, false];
  return [`${size}: ${n} agent(s), ${m} target(s)`, false];
}

/** The cap the map's size calls for: 10 steps per free cell, at least 500, within the facade's limit. */
const sizedCap = () => Math.min(state.rules.maxEpisodeLength, Math.max(500, 10 * freeCells(state.editor, state.rules)));

/** Until a person sets the cap, it follows the drawn map, so the Cap field shows the one the next episode uses. */
function settleCap() {
  if (!state.choice.capSet) state.choice.cap = sizedCap();
}

/**
 * After any edit of the map: it is kept for undo (the edits of one pointer `press` as one), the
 * session ends, Rust judges the map and the policies again.
 */
export function mapChanged(press = null) {
  recordEdit(state.editor, press);
  stopSession();
  state.problems = validateMap(mapText(state.editor));
  setStatus(...mapSummary());
  settleCap();
  settlePolicies();
  saveHash();
}

/** Undo (`by` -1) or redo (+1) of the drawn map; says so when there is nothing to undo or redo. */
export function stepEdit(by) {
  if (!stepHistory(state.editor, by)) return setStatus(by < 0 ? 'nothing to undo' : 'nothing to redo');
  syncSize();
  mapChanged();
  const [text, error] = mapSummary();
  setStatus(`${by < 0 ? 'undone' : 'redone'}: ${text}`, error);
}

/** After the policies, the comparison or the radius changed: the session ends and the link follows. */
export function choiceChanged() {
  stopSession();
  saveHash();
}

/** `text` as a communication radius: `{ radius }` (null when empty: unlimited), or `{ error }` in words. */
export function readRadius(text) {
  const t = String(text).trim();
  if (t === '') return { radius: null };
  const n = Number(t);
  const max = state.rules.maxCommRadius;
  if (!Number.isInteger(n) || n < 0 || n > max) {
    return { error: `communication radius: "${t}" is not a whole number of cells from 0 to ${max}; leave it empty for unlimited` };
  }
  return { radius: n };
}

/** The radius field committed `text`: a good radius restarts the boards with it; a bad one is named and the last one stays. */
export function chooseRadius(text) {
  const { radius, error } = readRadius(text);
  state.fields.radius = null;
  if (error) return setStatus(error, true);
  state.choice.radius = radius;
  choiceChanged();
  setStatus(radius === null ? 'communication unlimited: everyone hears everyone' : `communication radius ${radius}: agents exchange what they know only in range`);
}

/** The largest seed: seeds are 32-bit. */
export const MAX_SEED = 2 ** 32 - 1;

/** The seed field committed `text`: every board restarts from it; a seed out of range is named and the last one stays. */
export function chooseSeed(text) {
  state.fields.seed = null;
  const { n, error } = readWhole('Seed', text, 0, MAX_SEED);
  if (error) return setStatus(`${error}; the seed stays ${state.choice.seed}`, true);
  return resetSession(n);
}

/**
 * The cap field committed `text`: the episode cap a person set, or, when emptied, the one the map's
 * size calls for again; the session ends. A cap out of range is named and the last one stays.
 */
export function chooseCap(text) {
  const { choice, rules } = state;
  state.fields.cap = null;
  if (String(text).trim() === '') {
    choice.capSet = false;
    settleCap();
    choiceChanged();
    return setStatus(`Cap: ${choice.cap} steps, from the map's size (10 per free cell, at least 500)`);
  }
  const { n, error } = readWhole('Cap', text, 1, rules.maxEpisodeLength, 'steps');
  if (error) return setStatus(`${error}; the cap stays ${choice.cap}`, true);
  Object.assign(choice, { capSet: true, cap: n });
  choiceChanged();
  setStatus(`Cap: an unfinished episode ends after ${n} steps`);
}

/** A select chose `value` for choice `key` (`cooperative`, `adversary`, `compare`). */
export function choosePolicy(key, value) {
  state.choice[key] = value;
  choiceChanged();
  // A trained policy brings its observation: say so when it is not the paper's.
  const e = learnedEntry(value);
  if (e && e.info.observation !== 'reference') {
    setStatus(`${e.name} plays with its own observation: ${OBSERVATIONS[e.info.observation] ?? e.info.observation}`);
  }
}

/** The map takes the size in the rows and columns fields; a size out of range is named and the map stays. */
export function resizeMap() {
  const { editor, rules, fields } = state;
  // The smallest map that holds a cell inside its ring of walls is 3x3.
  const rows = readWhole('Rows', fields.rows, 3, rules.maxSide);
  const cols = readWhole('Cols', fields.cols, 3, rules.maxSide);
  const error = rows.error ?? cols.error;
  if (error) {
    const size = `${rowCount(editor)}x${colCount(editor)}`;
    syncSize();
    return setStatus(`${error} (a map is 3x3 to ${rules.maxSide}x${rules.maxSide}); the map stays ${size}`, true);
  }
  resize(editor, rules, rows.n, cols.n);
  syncSize();
  mapChanged();
}

export function clearMap() {
  const { editor, rules } = state;
  editor.grid = emptyGrid(rules, rowCount(editor), colCount(editor));
  editor.roles = {};
  editor.env = null;
  // A cleared map is a new one: exports are no longer named after the map it replaced.
  editor.name = 'untitled';
  mapChanged();
}

/** Map or scenario text into the editor; `source` names it when it is refused. */
export function loadText(text, name, source = name) {
  const { changed, error } = importText(text, name, source);
  if (changed) {
    syncSize();
    mapChanged();
  }
  if (error) setStatus(error, true);
}

export async function loadShippedMap(name) {
  const text = await fetchShippedMap(name);
  if (text !== null) loadText(text, name.replace(/\.[a-z]+$/, ''));
}

/** Makes the trained policy `value` the team's when it can play the drawn map; returns why not, or ''. */
function makeTeam(value) {
  const why = unfit(value, 'cooperative');
  if (!why) {
    state.choice.cooperative = value;
    choiceChanged();
  }
  return why;
}

export async function loadPolicyFiles(files) {
  const value = await importPolicy(files);
  if (!value) return;
  settlePolicies();
  const { name } = learnedEntry(value);
  const why = makeTeam(value);
  setStatus(why ? `loaded ${name}, which cannot play this map: ${why}` : `loaded ${name}: it is now the team policy`, Boolean(why));
}

/** Gives the drawn map's start digits the roles the trained policy `value` learned with, then picks it. */
export function adoptRoles(value) {
  const trained = trainedRoles(value);
  setRoles(state.editor, state.rules, trained);
  mapChanged();
  if (makeTeam(value)) return;
  const adversaries = trained.map((r, i) => (r === 'adversary' ? i + 1 : null)).filter((d) => d);
  setStatus(`roles changed for ${learnedEntry(value).name}: ${adversaries.length ? `start ${adversaries.join(', ')} is the adversary` : 'every start is a searcher'}`);
}

/** Loads the map and roles a trained policy learned on (paper settings) and makes it the team. */
export function loadTrainingMap(value) {
  const { editor, rules, choice } = state;
  const entry = learnedEntry(value);
  const scenario = JSON.parse(entry.manifest).scenario;
  editor.grid = gridFromText(rules, scenario.map_inline);
  setRoles(editor, rules, scenario.roles);
  editor.env = null;
  editor.name = scenario.name || 'training map';
  syncSize();
  mapChanged();
  if (unfit(value, 'cooperative')) return;
  choice.cooperative = value;
  // Its adversary plays too when it has one; otherwise the shadowing planner.
  const hasAdversary = scenario.roles.includes('adversary');
  choice.adversary = hasAdversary && !unfit(value, 'adversary') && entry.info.adversary.length ? value : (hasAdversary ? 'shadow' : 'none');
  choiceChanged();
  setStatus(`loaded ${editor.name}, the map ${entry.name} was trained on: it plays the team`);
}

/** The worker sent a policy: offered at once; the finished run becomes the team policy. */
export function trainedPolicyArrived(last, globalStep) {
  settlePolicies();
  const { choice } = state;
  if (last) {
    choice.cooperative = 'trained';
    choiceChanged();
    setStatus(`trained policy ready after ${globalStep} steps: it is now the team policy`);
  } else if ([choice.cooperative, choice.adversary, choice.compare].includes('trained')) {
    stopSession();
  }
}

/** Whether `value` is a list of roles (each `cooperative` or `adversary`). */
const isRoleList = (value) => Array.isArray(value) && value.every((r) => r === 'cooperative' || r === 'adversary');

/**
 * Restores what a shared link carries; throws, in plain words, when its map cannot be shown (the
 * page then keeps its default map). What it names but is not here, or holds out of range, is said
 * in `state.linkNote` and the page's own setting plays instead.
 */
export function applyLink(link) {
  const { editor, rules, choice } = state;
  const why = notDrawable(rules, link.map);
  if (why) throw new Error(why);
  if (link.roles !== undefined && !isRoleList(link.roles)) throw new Error('its roles are not a list of cooperative and adversary');
  editor.grid = gridFromText(rules, link.map);
  setRoles(editor, rules, link.roles || []);
  editor.env = link.env && typeof link.env === 'object' ? link.env : null;
  // The policies are judged against the shared map before any is chosen.
  state.problems = validateMap(mapText(editor));
  settlePolicies();
  const missing = [];
  for (const [key, value] of [['cooperative', link.coop], ['adversary', link.adversary]]) {
    if (!value) continue;
    if (offered(key, value)) {
      choice[key] = value;
    } else {
      // A learned team that cannot play the shared map gives way to the best learned team that can.
      const best = key === 'cooperative' && isLearned(value) ? bestLearned() : null;
      if (best && offered(key, best)) choice[key] = best;
      missing.push(`${value} (playing ${choice[key]} instead)`);
    }
  }
  choice.comparing = Boolean(link.compare);
  if (link.compare) {
    if (offered('compare', link.compare)) choice.compare = link.compare;
    else missing.push(`${link.compare} (comparing with ${choice.compare} instead)`);
  }
  // What the link holds out of range, each with what plays instead.
  const refused = [];
  const number = (field, value, lo, hi, fallback, set) => {
    if (value === undefined || value === null) return;
    const { n, error } = readWhole(field, value, lo, hi);
    if (error) refused.push(`${error} (playing ${fallback} instead)`);
    else set(n);
  };
  number('Seed', link.seed, 0, MAX_SEED, choice.seed, (n) => { choice.seed = n; });
  number('Cap', link.cap, 1, rules.maxEpisodeLength, 'the cap from the map', (n) => Object.assign(choice, { cap: n, capSet: true }));
  number('Speed', link.speed, 0, SPEEDS.length - 1, 'the default speed', (n) => { choice.speed = n; });
  for (const key of ['trails', 'heatmap']) if (typeof link[key] === 'boolean') choice[key] = link[key];
  const { radius, error } = readRadius(link.radius ?? '');
  if (error) refused.push(`${error} (playing unlimited instead)`);
  choice.radius = error ? null : radius;
  const notes = [
    missing.length ? `the shared link names ${missing.join(', ')}: not here, or it cannot play this map` : '',
    refused.length ? `the shared link holds ${refused.join('; ')}` : '',
  ];
  if (missing.length || refused.length) state.linkNote = notes.filter(Boolean).join('. ');
}
