// The policy catalogue: the classical baselines, the trained policies (pretrained, uploaded, trained here) and the selects that offer them.
//
// A trained policy is known by its select value (`pretrained:<folder>`, `uploaded:<n>`, `trained`)
// as `{ name, manifest (text), info (parsed in Rust), weights (bytes, fetched on first use), file
// (the PolicyFile handle) }`. Whether it can play the drawn map is judged in Rust from its
// manifest (`PolicyFile.fits`), so what cannot play is disabled, with the reason, before any Play.

import { PolicyFile, policyNames } from './pkg/adversar_wasm.js';
import { isLearned } from './build-sim.js';
import { agents, mapText, roleList } from './editor.js';
import { state } from './state.js';

export const TRAINED = 'trained';
/** How the lists name the baselines. */
const LABELS = {
  random: 'random walk', nearest: 'nearest unvisited', frontier: 'frontier', shadow: 'shadow', none: 'none (stands still)',
  'nearest-trusting': 'nearest unvisited, trusting only itself',
  falsifying: 'falsifying (shadows and claims the cells it stands on as visited)',
};
/** How the lists name what a trained policy observes. */
export const OBSERVATIONS = { reference: "paper's observation", local: 'local window', memory: 'team memory', channels: 'channels (any team)' };
/** The selects and the choice each shows, with the side it offers policies for. */
const SELECTS = [['coop-policy', 'cooperative', 'cooperative'], ['adv-policy', 'adversary', 'adversary'], ['compare-policy', 'compare', 'cooperative']];

/** The trained policies by select value, sorted. */
export const learned = new Map();
/** What the offers below the selects do: `{ trainingMap(value), roles(value, roles) }`, set by main.js. */
let offerActions = null;
export const setOfferActions = (actions) => { offerActions = actions; };

const $ = (id) => document.getElementById(id);

/** The label of a trained policy: its case, the map it was trained on and what it observes. */
export function learnedLabel(info) {
  const how = info.case ? `case ${info.case}` : `${info.steps} steps`;
  // A shared policy drew a new map every episode and plays any team.
  const where = info.shared ? 'any team, generated maps' : `map ${info.trainingMap}`;
  return `${info.name} (${how}, ${where}, ${OBSERVATIONS[info.observation] ?? info.observation})`;
}

/** Why the trained policy `value` cannot play `side` on the drawn map, or ''. */
export function unfit(value, side) {
  const e = learned.get(value);
  const { editor, rules } = state;
  if (!e || state.problems.length || !editor.grid.length) return '';
  const probe = e.file ?? new PolicyFile(e.name, e.manifest, new Uint8Array());
  try {
    return probe.fits(side, mapText(editor), roleList(editor, rules));
  } finally {
    if (!e.file) probe.free();
  }
}

/** The labels of the last `fillPolicies` by side and value: a label changes only with the map or the catalogue. */
const labels = new Map();

/** How a select lists `value` for `side` (kept until the next `fillPolicies`, as the boards draw it every frame). */
export function optionLabel(value, side) {
  const key = `${side}:${value}`;
  if (!labels.has(key)) {
    const e = learned.get(value);
    const why = e ? unfit(value, side) : '';
    labels.set(key, !e ? (value === TRAINED ? 'trained here (train one below)' : LABELS[value] || value)
      : learnedLabel(e.info) + (why ? ' (cannot play this map)' : e.info.quality ? `: ${e.info.quality}` : ''));
  }
  return labels.get(key);
}

/** Reads `pretrained/index.json` and each listed folder's manifest (the weights come on first use); returns what failed. */
export async function loadPretrainedList() {
  const failed = [];
  const listed = await fetch('pretrained/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []);
  const manifests = await Promise.all(listed.map(async (name) => {
    const response = await fetch(`pretrained/${encodeURIComponent(name)}/manifest.json`).catch((e) => e);
    if (response instanceof Response && response.ok) return [name, await response.text()];
    failed.push(`pretrained/${name}/manifest.json: ${response instanceof Response ? `HTTP ${response.status}` : response.message}`);
    return [name, null];
  }));
  for (const [name, manifest] of manifests) {
    if (manifest === null) continue;
    try {
      // The manifest is read in Rust (a PolicyFile without weights), which also sums up its results.
      const probe = new PolicyFile(name, manifest, new Uint8Array());
      const info = probe.info();
      probe.free();
      learned.set(`pretrained:${name}`, { name, manifest, info, weights: null, file: null });
    } catch (e) {
      failed.push(`pretrained/${name}: ${e.message}`);
    }
  }
  // The listing's order is the server's; list them sorted.
  const sorted = [...learned.entries()].sort(([a], [b]) => a.localeCompare(b));
  learned.clear();
  for (const [k, v] of sorted) learned.set(k, v);
  return failed;
}

/** Fetches the weights of every trained policy in `values`, so a Sim can be built at once; `loading(name)` is told of each. */
export async function prepare(values, loading) {
  for (const value of values.filter(isLearned)) {
    const entry = learned.get(value);
    if (!entry || entry.file) continue;
    loading(entry.name);
    const response = await fetch(`pretrained/${encodeURIComponent(entry.name)}/policy.safetensors`);
    if (!response.ok) throw new Error(`pretrained/${entry.name}/policy.safetensors: HTTP ${response.status}`);
    entry.weights = new Uint8Array(await response.arrayBuffer());
    entry.file = new PolicyFile(entry.name, entry.manifest, entry.weights);
  }
}

/** What plays a side: a baseline's name, or the trained policy's `PolicyFile` (prepared). */
export const player = (value) => (isLearned(value) ? learned.get(value).file : value);
/** A side as the worker takes it: a baseline's name, or the trained policy's files. */
export function playerFiles(value) {
  if (!isLearned(value)) return value;
  const { name, manifest, weights } = learned.get(value);
  return { name, manifest, weights };
}

/** Adds a trained policy under `value` (replacing one there); throws when the files do not read. */
export function addLearned(value, name, manifest, weights, extra = {}) {
  const file = new PolicyFile(name, manifest, weights);
  const old = learned.get(value);
  if (old && old.file) old.file.free();
  labels.clear();
  learned.set(value, { name, manifest, info: { ...file.info(), ...extra }, weights, file });
}

/** The next free `uploaded:<n>`, with its name. */
export function nextUpload() {
  const n = [...learned.keys()].filter((k) => k.startsWith('uploaded:')).length + 1;
  return [`uploaded:${n}`, `uploaded ${n}`];
}

/** The map-general trained policy with the best measured mean that can play the drawn map. */
export function bestLearned() {
  const candidates = [...learned.entries()]
    .filter(([value, e]) => value !== TRAINED && !e.info.case && e.info.qualityMean != null)
    .filter(([value]) => !unfit(value, 'cooperative'))
    .sort(([, a], [, b]) => a.info.qualityMean - b.info.qualityMean);
  return candidates.length ? candidates[0][0] : null;
}

/** Whether `value` is offered and enabled in the select of choice `key`. */
export function offered(key, value) {
  const [id] = SELECTS.find(([, k]) => k === key);
  return [...$(id).options].some((o) => o.value === value && !o.disabled);
}

/**
 * Fills the three selects (baselines, then pretrained and uploaded policies, then the one trained
 * here) and shows the choice in them; a choice that is no longer offered falls back to the first.
 */
export function fillPolicies() {
  labels.clear();
  const names = policyNames();
  for (const [id, key, side] of SELECTS) {
    const select = $(id);
    const list = side === 'adversary' ? names.adversary : names.cooperative;
    select.replaceChildren(...list.map((n) => new Option(optionLabel(n, side), n)));
    const fits = [...learned.entries()].filter(([, e]) => (side === 'adversary' ? e.info.adversary : e.info.cooperative).length);
    // A policy that cannot play the drawn map is listed disabled, with the reason as its tooltip.
    const option = (value, e) => {
      const why = unfit(value, side);
      const o = new Option(optionLabel(value, side), value);
      o.disabled = Boolean(why);
      o.title = why || e.info.quality || '';
      return o;
    };
    for (const kind of ['pretrained', 'uploaded']) {
      const listed = fits.filter(([value]) => value.startsWith(`${kind}:`));
      if (!listed.length) continue;
      const group = document.createElement('optgroup');
      group.label = kind;
      for (const [value, e] of listed) group.append(option(value, e));
      select.append(group);
    }
    const trained = fits.find(([value]) => value === TRAINED);
    const here = trained ? option(TRAINED, trained[1]) : new Option(optionLabel(TRAINED, side), TRAINED);
    if (!trained) here.disabled = true;
    select.append(here);
    if (offered(key, state.choice[key])) {
      select.value = state.choice[key];
    } else {
      // A learned team that cannot play the new map gives way to the best learned team that can
      // (the shared searcher plays any team), else to the first option.
      const best = side === 'cooperative' && isLearned(state.choice[key]) ? bestLearned() : null;
      if (best && offered(key, best)) select.value = best;
      state.choice[key] = select.value;
    }
  }
  showOffers();
}

/** For each trained team that cannot play the drawn map: the reason, and its own training map. */
function showOffers() {
  const { editor, rules } = state;
  const offers = [...learned.entries()]
    .filter(([, e]) => e.info.cooperative.length)
    .map(([value, e]) => [value, e, unfit(value, 'cooperative')])
    .filter(([, , why]) => why);
  $('unfit-offers').replaceChildren(...offers.map(([value, e, why]) => {
    const li = document.createElement('li');
    const button = document.createElement('button');
    button.textContent = `load ${e.name}'s training map`;
    button.dataset.policy = value;
    button.title = why;
    button.onclick = () => offerActions.trainingMap(value);
    li.append(`${e.name} cannot play this map. `, button);
    // Where only the roles differ (as many agents as it was trained with), its roles can follow.
    const trained = JSON.parse(e.manifest).scenario.roles;
    if (trained.length === agents(editor, rules).length && trained.join() !== roleList(editor, rules).join()) {
      const roles = document.createElement('button');
      roles.textContent = 'use its roles here';
      roles.dataset.roles = value;
      roles.onclick = () => offerActions.roles(value, trained);
      li.append(' ', roles);
    }
    return li;
  }));
}

/** The chosen trained policies, each with its agents and measured result. */
export function showPolicyInfo() {
  const lines = [];
  for (const [label, key] of [['team', 'cooperative'], ['adversary', 'adversary']]) {
    const e = learned.get(state.choice[key]);
    if (!e) continue;
    const adv = e.info.adversary.length ? `, adversary ${e.info.adversary.join(', ')}` : '';
    const quality = e.info.quality ? `\n  measured: ${e.info.quality}` : '';
    const agentsText = e.info.shared ? 'one network for every searcher, one for every adversary' : `agents ${e.info.cooperative.join(', ')}${adv}`;
    lines.push(`${label}: ${learnedLabel(e.info)}; ${agentsText}${quality}`);
  }
  $('policy-info').textContent = lines.join('\n');
}
