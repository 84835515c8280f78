// Browser test of the page as `./run.sh` serves it: `adversar serve --serve-while-building`, with the
// relaxed-SIMD build taken away first. The server answers before that build is back; a page loaded
// then runs the build the server had (the 128-bit SIMD one while the relaxed file is missing), names
// it in its footer, and plays an episode to its end; once the server says every build is ready, a
// new visit runs the relaxed-SIMD build. Nothing fails in either page.
//
// Needs ADVERSAR_BIN (the CLI) and ADVERSAR_ROOT (the checkout); scripts/test-browser.sh sets both.
// The relaxed build comes back into the checkout's web/pkg, as `./run.sh` would put it there.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { desktopBrowser, freePort } from './browser.mjs';

const BIN = process.env.ADVERSAR_BIN;
const ROOT = process.env.ADVERSAR_ROOT;
const RELAXED = 'adversar_wasm_relaxed_bg.wasm';

let server;
let profile;
let context;
let log = '';
const problems = [];

/** Resolves once the server's output matches `pattern` (its stdout and stderr together). */
function waitFor(pattern, timeout) {
  return new Promise((resolve, reject) => {
    const started = Date.now();
    const poll = setInterval(() => {
      const m = log.match(pattern);
      if (m) {
        clearInterval(poll);
        resolve(m);
      } else if (Date.now() - started > timeout) {
        clearInterval(poll);
        reject(new Error(`no ${pattern} from adversar serve within ${timeout} ms:\n${log}`));
      }
    }, 100);
  });
}

before(async () => {
  assert.ok(BIN && ROOT, 'set ADVERSAR_BIN and ADVERSAR_ROOT (scripts/test-browser.sh does)');
  rmSync(join(ROOT, 'web', 'pkg', RELAXED), { force: true });
  const port = await freePort();
  server = spawn(BIN, ['serve', '--serve-while-building', '--port', String(port), '--root', ROOT], {
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  for (const stream of [server.stdout, server.stderr]) {
    stream.on('data', (chunk) => {
      log += chunk;
      process.stderr.write(chunk);
    });
  }
  ({ context, profile } = await desktopBrowser());
});

after(async () => {
  if (context) await context.close();
  if (server) server.kill();
  if (profile) rmSync(profile, { recursive: true, force: true });
});

/** A page at `url`, its relaxed-SIMD request's status, and the build its footer names once loaded. */
async function visit(url) {
  const page = await context.newPage();
  let relaxed = null;
  page.on('response', (r) => { if (r.url().endsWith(RELAXED)) relaxed = r.status(); });
  // The browser reports the missing relaxed build's 404 itself; that one is expected.
  page.on('console', (msg) => {
    const missing = relaxed === 404 && /status of 404/.test(msg.text());
    if (msg.type() === 'error' && !missing) problems.push(`${url}: ${msg.text()}`);
  });
  page.on('pageerror', (err) => problems.push(`${url}: ${err.message}`));
  await page.goto(url);
  await page.waitForFunction(() => /SIMD build\)/.test(document.querySelector('#version').textContent), null, { timeout: 60_000 });
  const footer = await page.locator('#version').textContent();
  return { page, relaxed, footer };
}

test('the page is served while the faster builds are made, and runs each once it is there', async () => {
  const [, url] = await waitFor(/serving (http:\/\/127\.0\.0\.1:\d+\/)/, 600_000);
  const first = await visit(url);
  // The page asks for the relaxed build and runs what it got: the 128-bit one while it was missing.
  const had = first.relaxed === 200;
  assert.match(first.footer, had ? /\(relaxed SIMD build\)/ : /\(128-bit SIMD build\)/, `relaxed: ${first.relaxed}`);
  console.log(`first visit: ${first.footer} (the relaxed build answered ${first.relaxed})`);
  await first.page.selectOption('#coop-policy', 'frontier');
  await first.page.fill('#speed', '7');
  await first.page.dispatchEvent('#speed', 'input');
  await first.page.click('#play');
  await first.page.waitForFunction(() => /every target found: flow time \d+ steps/.test(document.querySelector('#status').textContent), null, { timeout: 60_000 });
  await first.page.close();

  await waitFor(/every wasm build is ready/, 900_000);
  assert.ok(existsSync(join(ROOT, 'web', 'pkg', RELAXED)), 'the relaxed build is back in web/pkg');
  const second = await visit(url);
  assert.equal(second.relaxed, 200);
  assert.match(second.footer, /\(relaxed SIMD build\)/);
  await second.page.close();
  assert.deepEqual(problems, []);
});
