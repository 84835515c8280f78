// The controls' actions: each changes the state (the map re-validated in Rust, the policies re-judged, the link saved); the caller renders.

import { validateMap } from './pkg/adversar_wasm.js';
import { isLearned } from './build-sim.js';
import { OBSERVATIONS, bestLearned, learnedEntry, offered, settlePolicies, trainedRoles, unfit } from './catalogue.js';
import { agents, colCount, emptyGrid, gridFromText, mapText, resize, rowCount, setRoles, targets } from './editor.js';
import { fetchShippedMap, importPolicy, importText } from './files.js';
import { resetSession, stopSession } from './session.js';
import { saveHash } from './share.js';
import { setStatus, state } from './state.js';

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

/** After any edit of the map: the session ends, Rust judges the map and the policies again. */
export function mapChanged() {
  stopSession();
  state.problems = validateMap(mapText(state.editor));
  setStatus(...mapSummary());
  settlePolicies();
  saveHash();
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

/** The seed field committed `text`: every board restarts from it. */
export function chooseSeed(text) {
  state.fields.seed = null;
  return resetSession(Number(text) || 0);
}

/** The cap field committed `text`: the episode cap a person set (within the facade's limit); the session ends. */
export function chooseCap(text) {
  const { choice, rules } = state;
  state.fields.cap = null;
  Object.assign(choice, { capSet: true, cap: Math.max(1, Math.min(rules.maxEpisodeLength, Number(text) || 500)) });
  stopSession();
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

/** The map takes the size in the rows and columns fields. */
export function resizeMap() {
  const { maxSide } = state.rules;
  // The smallest map that holds a cell inside its ring of walls is 3x3.
  const clamp = (n) => Math.max(3, Math.min(maxSide, Number(n) || 20));
  resize(state.editor, state.rules, clamp(state.fields.rows), clamp(state.fields.cols));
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

/** Map or scenario text into the editor. */
export function loadText(text, name) {
  const { changed, error } = importText(text, name);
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

/** Restores what a shared link carries; what it names but is not here is said in `state.linkNote`. */
export function applyLink(link) {
  const { editor, rules, choice } = state;
  editor.grid = gridFromText(rules, link.map);
  setRoles(editor, rules, link.roles || []);
  editor.env = link.env || null;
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
  choice.seed = (link.seed ?? 7) >>> 0;
  const { radius, error } = readRadius(link.radius ?? '');
  if (error) missing.push(`a communication radius of ${link.radius} (${error}; playing unlimited instead)`);
  choice.radius = error ? null : radius;
  if (missing.length) state.linkNote = `the shared link names ${missing.join(', ')}: not here, or it cannot play this map`;
}
