// Fetching the shipped policies of pretrained/ into the catalogue store: the listing and each manifest at start-up, the weights on first use.

import { isLearned } from './build-sim.js';
import { addManifest, attachWeights, learnedEntry, sortLearned } from './catalogue.js';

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
      addManifest(`pretrained:${name}`, name, manifest);
    } catch (e) {
      failed.push(`pretrained/${name}: ${e.message}`);
    }
  }
  sortLearned();
  return failed;
}

/** Fetches the weights of every trained policy in `values`, so a Sim can be built at once; `loading(name)` is told of each. */
export async function prepare(values, loading) {
  for (const value of values.filter(isLearned)) {
    const entry = learnedEntry(value);
    if (!entry || entry.file) continue;
    loading(entry.name);
    const response = await fetch(`pretrained/${encodeURIComponent(entry.name)}/policy.safetensors`);
    if (!response.ok) throw new Error(`pretrained/${entry.name}/policy.safetensors: HTTP ${response.status}`);
    attachWeights(value, new Uint8Array(await response.arrayBuffer()));
  }
}
