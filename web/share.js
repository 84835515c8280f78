// The share link: the drawn scenario, the chosen policies, the seed, the cap, the speed and the overlays as base64url JSON in the URL's hash.

import { mapText, roleList } from './editor.js';
import { state } from './state.js';

/** Puts the state's link (format `v: 1`) in the address bar, replacing the current entry. */
export function saveHash() {
  const { editor, rules, choice } = state;
  const link = {
    v: 1, map: mapText(editor), roles: roleList(editor, rules), coop: choice.cooperative,
    adversary: choice.adversary, seed: choice.seed, env: editor.env, compare: choice.comparing ? choice.compare : null,
    radius: choice.radius, cap: choice.capSet ? choice.cap : null, speed: choice.speed, trails: choice.trails, heatmap: choice.heatmap,
  };
  const bytes = new TextEncoder().encode(JSON.stringify(link));
  let bin = '';
  for (const b of bytes) bin += String.fromCharCode(b);
  const encoded = btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
  history.replaceState(null, '', `#s=${encoded}`);
}

/** A note on a link that cannot be restored: why, in plain words. */
export const unreadable = (why) => `cannot read the shared link: ${why}; showing the default map instead`;

/** The link in `hash`: `{ link }` when it reads, `{ note }` saying why not, `{}` when there is none. */
export function readLink(hash) {
  if (!hash || hash === '#') return {};
  const m = hash.match(/^#s=([A-Za-z0-9_-]+)$/);
  if (!m) return { note: unreadable('it is not an adversar link') };
  let text;
  try {
    const b64 = m[1].replace(/-/g, '+').replace(/_/g, '/');
    const bin = atob(b64 + '='.repeat((4 - (b64.length % 4)) % 4));
    text = new TextDecoder('utf-8', { fatal: true }).decode(Uint8Array.from(bin, (ch) => ch.charCodeAt(0)));
  } catch {
    return { note: unreadable('it was cut short or changed, so it does not decode') };
  }
  let link;
  try {
    link = JSON.parse(text);
  } catch {
    return { note: unreadable('it was cut short or changed, so it does not hold a scenario') };
  }
  if (!link || typeof link !== 'object' || Array.isArray(link)) return { note: unreadable('it does not hold a scenario') };
  if (typeof link.map !== 'string') return { note: unreadable('it carries no map') };
  return { link };
}
