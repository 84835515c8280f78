// Keeps the page on one render path by reading web/*.js (no browser): every input goes into state, one render draws from it, nothing is read back from the DOM.
//
// Each module of web/ is one of four kinds, by name below; a module not named is a model module:
// - input (INPUT): the controls' events. A control's `.value`, `.checked` or `.files` is read only
//   here, and only off the event's own element (`target.value`), never off another control.
// - view (VIEW): draws the page from state. It writes the page and reads nothing of it back.
// - entry (ENTRY): main.js, which starts the page and runs the frame loop.
// - model (every other module, the catalogue store among them): state, stores, actions, fetchers,
//   the worker. It never reaches the page (no `document`, no elements, no `$(`) and imports no
//   input, view or entry module, so it can neither read the DOM nor draw.
// And everywhere:
// - nothing reads a control's state back (`.value`, `.checked`, `.disabled`, `.files`, `.options`,
//   `.selectedIndex`, `.selectedOptions`, `.open`, `.textContent`, `.innerHTML`, `.className`,
//   `.hidden`) but the input modules in the one form above;
// - only the view modules write the page (`.value`, `.checked`, `.disabled`, `.textContent`,
//   `.innerHTML`, `.className` or `.hidden` assigned, `replaceChildren`, `showModal`);
// - every module opens with a `//` line saying what it is.
// Comments are left out of the checks. Run: `node --test render-path.test.mjs` (in tests/browser).

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const WEB = join(dirname(fileURLToPath(import.meta.url)), '..', '..', 'web');
const INPUT = ['input.js', 'pointer.js'];
const VIEW = ['view.js', 'dom.js', 'catalogue-view.js', 'board.js', 'curves.js', 'palette.js', 'titles.js', 'instrument-view.js', 'recording.js'];
const ENTRY = ['main.js'];
/** The catalogue's store and fetcher: model modules, whatever the lists above say. */
const STORE = ['catalogue.js', 'pretrained.js', 'state.js'];

const PROPS = 'value|checked|disabled|files|options|selectedIndex|selectedOptions|open|textContent|innerHTML|className|hidden';
/** A read of a control's state: the property, not assigned to (`==` and `===` are reads). */
const READ = new RegExp(`(\\w+)?\\??\\.(${PROPS})\\b(?!\\s*=(?!=))`, 'g');
/** A write to the page. */
const WRITE = /\.(value|checked|disabled|textContent|innerHTML|className|hidden)\s*=(?!=)|\.(replaceChildren|showModal)\s*\(/g;
/** Reaching the page from a module. */
const PAGE = /\bdocument\b|getElementById|querySelector|createElement|new Option\b|(?<![\w.])\$\(/g;

const modules = readdirSync(WEB).filter((name) => name.endsWith('.js')).sort();
const kind = (name) => (INPUT.includes(name) ? 'input' : VIEW.includes(name) ? 'view' : ENTRY.includes(name) ? 'entry' : 'model');

/** The module's lines with comments blanked (line comments, `/* ... *\/` blocks, JSDoc), numbered from 1. */
function codeLines(name) {
  const text = readFileSync(join(WEB, name), 'utf8').replace(/\/\*[\s\S]*?\*\//g, (block) => block.replace(/[^\n]/g, ' '));
  return text.split('\n').map((line, i) => [i + 1, line.replace(/(^|\s)\/\/.*$/, '')]);
}

/** Each line of the code of `name` with a match of `pattern` that `allowed(match)` does not let through, as `web/name:line: text`. */
function hits(name, pattern, allowed = () => false) {
  const out = [];
  for (const [n, line] of codeLines(name)) {
    if ([...line.matchAll(pattern)].some((m) => !allowed(m))) out.push(`web/${name}:${n}: ${line.trim()}`);
  }
  return out;
}

test('every module the lists name exists, and the catalogue store is a model module', () => {
  for (const name of [...INPUT, ...VIEW, ...ENTRY, ...STORE]) assert.ok(existsSync(join(WEB, name)), `web/${name} is listed but missing`);
  for (const name of STORE) assert.equal(kind(name), 'model', `web/${name} must stay a model module`);
});

test('every module opens with a // line saying what it is', () => {
  const bare = modules.filter((name) => !/^\/\/ \S/.test(readFileSync(join(WEB, name), 'utf8')));
  assert.deepEqual(bare, [], 'modules without a one-line header comment');
});

test('model modules never reach the page nor import what does', () => {
  const found = [];
  for (const name of modules.filter((n) => kind(n) === 'model')) {
    found.push(...hits(name, PAGE));
    const imports = /from\s+'\.\/([\w-]+\.js)'/g;
    found.push(...hits(name, imports, (m) => kind(m[1]) === 'model'));
  }
  assert.deepEqual(found, [], 'a model module touches the page or imports an input, view or entry module');
});

test('nothing reads a control back but the input modules, off the event\'s own target', () => {
  const found = [];
  for (const name of modules) {
    const own = (m) => INPUT.includes(name) && m[1] === 'target' && ['value', 'checked', 'files'].includes(m[2]);
    // Model modules cannot reach an element, so a read there is of their own data.
    if (kind(name) !== 'model') found.push(...hits(name, READ, own));
  }
  assert.deepEqual(found, [], 'reads of the page outside an input handler\'s own target');
});

test('only the view modules write the page', () => {
  const found = [];
  for (const name of modules.filter((n) => kind(n) !== 'view')) found.push(...hits(name, WRITE));
  assert.deepEqual(found, [], 'writes to the page outside the view modules');
});
