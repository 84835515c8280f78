// Write-only DOM helpers for the view modules: each writes a property only when it differs from what it last wrote there, and never reads the page back.

/** The element with `id`. */
export const $ = (id) => document.getElementById(id);

/** What each element was last given, by property. */
const written = new WeakMap();

/** Sets `el[prop] = value` unless that is what it was last set to here. */
export function put(el, prop, value) {
  let last = written.get(el);
  if (!last) written.set(el, (last = {}));
  if (prop in last && Object.is(last[prop], value)) return;
  last[prop] = value;
  el[prop] = value;
}

/** Forgets what `el` was given, as when its options were replaced and its value with them. */
export const forget = (el) => written.delete(el);

/** Shows `text` in the element with `id`. */
export const setText = (id, text) => put($(id), 'textContent', String(text));
/** Shows `value` in the field with `id`. */
export const setValue = (id, value) => put($(id), 'value', String(value));
/** Ticks, or not, the checkbox or radio with `id`. */
export const setChecked = (id, on) => put($(id), 'checked', Boolean(on));
/** Disables, or enables, the control with `id`. */
export const setDisabled = (id, off) => put($(id), 'disabled', Boolean(off));

/**
 * Redraws a part only when its inputs changed: `changed(name, ...deps)` is true on the first call
 * for `name` and whenever a dependency is no longer the same (`Object.is`) as on the last call.
 */
const depsByName = new Map();
export function changed(name, ...deps) {
  const last = depsByName.get(name);
  if (last && last.length === deps.length && last.every((d, i) => Object.is(d, deps[i]))) return false;
  depsByName.set(name, deps);
  return true;
}
