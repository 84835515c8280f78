// The policy catalogue, a pure store: the classical baselines, the trained policies (pretrained, uploaded, trained here), their handles and whether each can play the drawn map.
//
// The trained policies live in `state.policies` (state.js). Whether one can play the drawn map is
// judged in Rust from its manifest (`PolicyFile.fits`), so what cannot play is offered disabled,
// with the reason, before any Play. Nothing here touches the page: catalogue-view.js draws the
// selects from `policyOptions`, pretrained.js fetches what is shipped.

import { PolicyFile, policyNames } from './pkg/adversar_wasm.js';
import { isLearned } from './build-sim.js';
import { agents, mapText, roleList } from './editor.js';
import { state } from './state.js';

export const TRAINED = 'trained';
/** How the lists name the baselines. */
const LABELS = {
  random: 'random walk', nearest: 'nearest unvisited', frontier: 'frontier', shadow: 'shadow', none: 'none (stands still)',
  'nearest-trusting': 'nearest unvisited, trusting only itself',
  lure: 'frontier, getting past a blocker (presses into it, or draws it onto a junction)',
  trap: 'trap (holds the doorway that keeps the most unvisited ground)',
  falsifying: 'falsifying (shadows and claims the cells it stands on as visited)',
};
/** How the lists name what a trained policy observes. */
export const OBSERVATIONS = { reference: "paper's observation", local: 'local window', memory: 'team memory', channels: 'channels (any team)', goals: "goals on the team's map" };
/** The side each choice offers policies for. */
export const SIDES = { cooperative: 'cooperative', adversary: 'adversary', compare: 'cooperative' };

/** The trained policy under `value`, or undefined. */
export const learnedEntry = (value) => state.policies.learned.get(value);
/** The trained policies as `[value, entry]` pairs, in the catalogue's order. */
export const learnedEntries = () => [...state.policies.learned.entries()];

/** The label of a trained policy: its case, the map it was trained on and what it observes. */
export function learnedLabel(info) {
  const how = info.case ? `case ${info.case}` : `${info.steps} steps`;
  // A shared policy drew a new map every episode and plays any team.
  const where = info.shared ? 'any team, generated maps' : `map ${info.trainingMap}`;
  return `${info.name} (${how}, ${where}, ${OBSERVATIONS[info.observation] ?? info.observation})`;
}

/** The judgements of the drawn map and the catalogue as they are: forgotten when either changed. */
function judged() {
  const { editor, rules, problems, policies } = state;
  const key = `${policies.revision}|${problems.length}|${roleList(editor, rules).join()}|${mapText(editor)}`;
  if (policies.judged.key !== key) policies.judged = { key, labels: new Map(), unfit: new Map() };
  return policies.judged;
}

/** What the judgements depend on (the catalogue's revision, the drawn map and its roles): the same key, the same options. */
export const judgementKey = () => judged().key;

/** Why the trained policy `value` cannot play `side` on the drawn map, or ''. */
export function unfit(value, side) {
  const e = learnedEntry(value);
  const { editor, rules } = state;
  if (!e || state.problems.length || !editor.grid.length) return '';
  const cache = judged().unfit;
  const key = `${side}:${value}`;
  if (!cache.has(key)) {
    const probe = e.file ?? new PolicyFile(e.name, e.manifest, new Uint8Array());
    try {
      cache.set(key, probe.fits(side, mapText(editor), roleList(editor, rules)));
    } finally {
      if (!e.file) probe.free();
    }
  }
  return cache.get(key);
}

/** How a select lists `value` for `side` (kept while the map and the catalogue stay, as the boards' captions draw it every frame). */
export function optionLabel(value, side) {
  const labels = judged().labels;
  const key = `${side}:${value}`;
  if (!labels.has(key)) {
    const e = learnedEntry(value);
    const why = e ? unfit(value, side) : '';
    labels.set(key, !e ? (value === TRAINED ? 'trained here (train one below)' : LABELS[value] || value)
      : learnedLabel(e.info) + (why ? ' (cannot play this map)' : e.info.quality ? `: ${e.info.quality}` : ''));
  }
  return labels.get(key);
}

/**
 * What a select offers for `side`, in order: the baselines, then the pretrained and uploaded
 * policies that have agents of that side (`group` names them), then the one trained here; each
 * `{ value, label, group, disabled, title }`. A policy that cannot play the drawn map is disabled,
 * with the reason as its title.
 */
export function policyOptions(side) {
  const names = policyNames();
  const list = side === 'adversary' ? names.adversary : names.cooperative;
  const options = list.map((value) => ({ value, label: optionLabel(value, side), group: null, disabled: false, title: '' }));
  const fits = learnedEntries().filter(([, e]) => (side === 'adversary' ? e.info.adversary : e.info.cooperative).length);
  const option = (value, e, group) => {
    const why = unfit(value, side);
    return { value, label: optionLabel(value, side), group, disabled: Boolean(why), title: why || e.info.quality || '' };
  };
  for (const kind of ['pretrained', 'uploaded']) {
    for (const [value, e] of fits.filter(([v]) => v.startsWith(`${kind}:`))) options.push(option(value, e, kind));
  }
  const trained = fits.find(([value]) => value === TRAINED);
  options.push(trained ? option(TRAINED, trained[1], null)
    : { value: TRAINED, label: optionLabel(TRAINED, side), group: null, disabled: true, title: '' });
  return options;
}

/** Whether `value` is offered, and enabled, for choice `key` (`cooperative`, `adversary`, `compare`). */
export const offered = (key, value) => policyOptions(SIDES[key]).some((o) => o.value === value && !o.disabled);

/**
 * The learned searcher a first visit watches, and a learned choice falls back to: among the
 * map-general policies that can play the drawn map, a shared one (any team) first, then the best
 * measured mean. Shared policies come first because the means of the two kinds are taken on
 * different grids and cannot be compared; on Map A itself (`adversar eval`, 48 instantiations
 * against shadow) the shipped shared searcher takes 58.9 steps, the map-general team 138.0.
 */
export function bestLearned() {
  const candidates = learnedEntries()
    .filter(([value, e]) => value !== TRAINED && !e.info.case && e.info.qualityMean != null)
    .filter(([value]) => !unfit(value, 'cooperative'))
    .sort(([, a], [, b]) => Number(Boolean(b.info.shared)) - Number(Boolean(a.info.shared)) || a.info.qualityMean - b.info.qualityMean);
  return candidates.length ? candidates[0][0] : null;
}

/**
 * Every choice the drawn map or the catalogue no longer offers falls back: a learned team to the
 * best learned team that can play (the shared searcher plays any team), else to the first option.
 */
export function settlePolicies() {
  for (const [key, side] of Object.entries(SIDES)) {
    const value = state.choice[key];
    if (offered(key, value)) continue;
    const best = side === 'cooperative' && isLearned(value) ? bestLearned() : null;
    state.choice[key] = best && offered(key, best) ? best : policyOptions(side).find((o) => !o.disabled).value;
  }
}

/** The catalogue changed: its judgements and labels are made again. */
const touched = () => { state.policies.revision += 1; };

/** Adds a trained policy known by its manifest alone (its weights come with `attachWeights`); throws when the manifest does not read. */
export function addManifest(value, name, manifest) {
  // The manifest is read in Rust (a PolicyFile without weights), which also sums up its results.
  const probe = new PolicyFile(name, manifest, new Uint8Array());
  const info = probe.info();
  probe.free();
  state.policies.learned.set(value, { name, manifest, info, weights: null, file: null });
  touched();
}

/** Lists the trained policies sorted by select value (the server's listing has its own order). */
export function sortLearned() {
  const { learned } = state.policies;
  const sorted = [...learned.entries()].sort(([a], [b]) => a.localeCompare(b));
  learned.clear();
  for (const [k, v] of sorted) learned.set(k, v);
  touched();
}

/** Gives the trained policy `value` its weights, and with them the handle that plays it. */
export function attachWeights(value, weights) {
  const entry = learnedEntry(value);
  entry.weights = weights;
  entry.file = new PolicyFile(entry.name, entry.manifest, weights);
}

/** Adds a trained policy under `value` (replacing one there); throws when the files do not read. */
export function addLearned(value, name, manifest, weights, extra = {}) {
  const file = new PolicyFile(name, manifest, weights);
  const old = learnedEntry(value);
  if (old && old.file) old.file.free();
  state.policies.learned.set(value, { name, manifest, info: { ...file.info(), ...extra }, weights, file });
  touched();
}

/** The next free `uploaded:<n>`, with its name. */
export function nextUpload() {
  const n = [...state.policies.learned.keys()].filter((k) => k.startsWith('uploaded:')).length + 1;
  return [`uploaded:${n}`, `uploaded ${n}`];
}

/** What plays a side: a baseline's name, or the trained policy's `PolicyFile` (weights attached). */
export const player = (value) => (isLearned(value) ? learnedEntry(value).file : value);
/** A side as the worker takes it: a baseline's name, or the trained policy's files. */
export function playerFiles(value) {
  if (!isLearned(value)) return value;
  const { name, manifest, weights } = learnedEntry(value);
  return { name, manifest, weights };
}

/** The roles a trained policy learned with, in start-digit order (its manifest's scenario). */
export const trainedRoles = (value) => JSON.parse(learnedEntry(value).manifest).scenario.roles;

/**
 * Each trained team that cannot play the drawn map: `{ value, name, why, roles }`, where `roles`
 * (else null) are its own when only the roles differ (as many agents as it was trained with).
 */
export function unfitTeams() {
  const { editor, rules } = state;
  return learnedEntries()
    .filter(([, e]) => e.info.cooperative.length)
    .map(([value, e]) => ({ value, name: e.name, why: unfit(value, 'cooperative') }))
    .filter(({ why }) => why)
    .map((team) => {
      const roles = trainedRoles(team.value);
      const differ = roles.length === agents(editor, rules).length && roles.join() !== roleList(editor, rules).join();
      return { ...team, roles: differ ? roles : null };
    });
}

/** The chosen trained policies in words, each with its agents and measured result. */
export function policyInfo() {
  const lines = [];
  for (const [label, key] of [['team', 'cooperative'], ['adversary', 'adversary']]) {
    const e = learnedEntry(state.choice[key]);
    if (!e) continue;
    const adv = e.info.adversary.length ? `, adversary ${e.info.adversary.join(', ')}` : '';
    const quality = e.info.quality ? `\n  measured: ${e.info.quality}` : '';
    const shared = e.info.observation === 'goals'
      ? "one network chooses every searcher's goal, a planner walks it there; it plays no adversary"
      : 'one network for every searcher, one for every adversary';
    const agentsText = e.info.shared ? shared : `agents ${e.info.cooperative.join(', ')}${adv}`;
    lines.push(`${label}: ${learnedLabel(e.info)}; ${agentsText}${quality}`);
  }
  return lines.join('\n');
}
