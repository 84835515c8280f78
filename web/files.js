// Import: map and scenario text into the editor, shipped maps, policies from disk.
//
// What changes the editor returns, and the caller (controls.js) re-validates; the page renders after.

import { PolicyFile, Sim } from './pkg/adversar_wasm.js';
import { addLearned, nextUpload } from './catalogue.js';
import { defaultRoles, gridFromText, notDrawable, setRoles } from './editor.js';
import { setStatus, state } from './state.js';

/**
 * A map or a scenario (JSON or TOML) into the editor (a scenario also sets the cap and the seed):
 * `{ changed, error }`, the error naming `source`. Text that is no map (empty, binary, too large) or a scenario that does not
 * read leaves the editor as it was; a map with bad cells, and a scenario whose inline map has
 * them, is shown with them.
 */
export function importText(text, name = 'page', source = name) {
  const { editor, rules } = state;
  const trimmed = text.trim();
  const refused = (why) => ({ changed: false, error: `cannot import ${source}: ${why}; the map stays as it was` });
  if (trimmed.startsWith('{') || /^\s*(roles|name|seed|map_inline|\[env\])/m.test(trimmed)) return importScenario(text, refused);
  const why = notDrawable(rules, text);
  if (why) return refused(why);
  editor.grid = gridFromText(rules, text);
  editor.env = null;
  editor.name = name;
  defaultRoles(editor, rules);
  return { changed: true, error: null };
}

function importScenario(text, refused) {
  const { editor, rules, choice } = state;
  let sim;
  try {
    sim = Sim.fromScenario(text);
  } catch (e) {
    // The scenario's inline map is broken: show it with its bad cells.
    const inline = e.cells && text.trim().startsWith('{') ? JSON.parse(text).map_inline : null;
    if (!inline || notDrawable(rules, inline)) return refused(`the scenario does not read: ${e.message}`);
    editor.grid = gridFromText(rules, inline);
    return { changed: true, error: `cannot import the scenario: ${e.message}` };
  }
  const file = JSON.parse(sim.scenarioJson());
  const frame = sim.frame();
  sim.free();
  editor.grid = gridFromText(rules, file.map_inline);
  setRoles(editor, rules, frame.roles);
  editor.env = file.env;
  editor.name = file.name || 'scenario';
  // The scenario's own episode length is its cap, and its seed the seed.
  Object.assign(choice, { cap: file.env.episode_length, capSet: true, seed: frame.seed });
  return { changed: true, error: null };
}

/** The text of a map shipped in `maps/`, or null (said in the status line). */
export async function fetchShippedMap(name) {
  const response = await fetch(`maps/${encodeURIComponent(name)}`);
  if (!response.ok) {
    setStatus(`cannot load ${name}`, true);
    return null;
  }
  return response.text();
}

/** A policy a person chose from disk (its `policy.safetensors` and `manifest.json`): its select value, or null. */
export async function importPolicy(files) {
  const weights = files.find((f) => f.name.endsWith('.safetensors'));
  const manifest = files.find((f) => f.name.endsWith('.json'));
  if (!weights || !manifest) {
    setStatus('choose both files of a policy at once: policy.safetensors and manifest.json', true);
    return null;
  }
  const text = await manifest.text();
  const bytes = new Uint8Array(await weights.arrayBuffer());
  try {
    new PolicyFile('uploaded', text, bytes).free();
  } catch (e) {
    setStatus(`cannot load the policy: ${e.message}`, true);
    return null;
  }
  const [value, name] = nextUpload();
  addLearned(value, name, text, bytes);
  return value;
}
