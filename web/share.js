// The share link: the drawn scenario, the chosen policies and the seed as base64url JSON in the URL's hash.

import { mapText, roleList } from './editor.js';
import { state } from './state.js';

/** Puts the state's link (format `v: 1`) in the address bar, replacing the current entry. */
export function saveHash() {
  const { editor, rules, choice } = state;
  const link = {
    v: 1, map: mapText(editor), roles: roleList(editor, rules), coop: choice.cooperative,
    adversary: choice.adversary, seed: choice.seed, env: editor.env, compare: choice.comparing ? choice.compare : null,
    radius: choice.radius,
  };
  const bytes = new TextEncoder().encode(JSON.stringify(link));
  let bin = '';
  for (const b of bytes) bin += String.fromCharCode(b);
  const encoded = btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
  history.replaceState(null, '', `#s=${encoded}`);
}

/** The link in `hash`: `{ link }` when it reads, `{ note }` saying why not, `{}` when there is none. */
export function readLink(hash) {
  if (!hash || hash === '#') return {};
  const m = hash.match(/^#s=([A-Za-z0-9_-]+)$/);
  if (!m) return { note: 'cannot read the shared link (it is not an adversar link); showing the default map instead' };
  try {
    const b64 = m[1].replace(/-/g, '+').replace(/_/g, '/');
    const bin = atob(b64 + '='.repeat((4 - (b64.length % 4)) % 4));
    return { link: JSON.parse(new TextDecoder().decode(Uint8Array.from(bin, (ch) => ch.charCodeAt(0)))) };
  } catch (e) {
    return { note: `cannot read the shared link (${e.message}); showing the default map instead` };
  }
}

/** Why a link could not be applied, in the same words. */
export const unreadable = (e) => `cannot read the shared link (${e.message}); showing the default map instead`;
