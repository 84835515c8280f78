// Building a Sim from a scene and two sides' policies, as every board of the page plays one.

import { Sim } from './pkg/adversar_wasm.js';

/** Whether a policy select value names a trained policy rather than a classical baseline. */
export const isLearned = (value) => value === 'trained' || value.startsWith('pretrained:') || value.startsWith('uploaded:');

/**
 * A Sim of `scene` = `{ name, map, roles, env, seed, radius }` (`env` null for the paper's
 * settings; `radius` the communication radius, null or absent for unlimited) with
 * `sides.cooperative` and `sides.adversary` playing: each a baseline's name or a trained
 * policy's `PolicyFile`. `cap`, when given, is the episode cap. The Sim is reset to the seed.
 */
export function buildSim(scene, sides, cap) {
  const { name, map, roles, env, seed, radius } = scene;
  const sim = env ? Sim.fromScenario(JSON.stringify({ name, map_inline: map, roles, env, seed })) : new Sim(map, roles);
  try {
    if (cap !== undefined) sim.setEpisodeLength(cap);
    if (radius !== undefined) sim.setCommRadius(radius ?? undefined);
    // A trained side first gets a baseline's place, which `usePolicy` then takes.
    const baseline = (policy, fallback) => (typeof policy === 'string' ? policy : fallback);
    sim.setPolicies(baseline(sides.cooperative, 'nearest'), baseline(sides.adversary, 'none'));
    for (const side of ['cooperative', 'adversary']) {
      if (typeof sides[side] !== 'string') sim.usePolicy(side, sides[side]);
    }
    sim.reset(seed >>> 0);
    return sim;
  } catch (e) {
    sim.free();
    throw e;
  }
}
