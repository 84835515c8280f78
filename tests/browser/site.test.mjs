// Browser tests of the static site that `adversar site` writes, served as a plain host would serve
// it: Python's http.server, with no special headers, under a subpath. In real headless Chromium:
// the page comes up (isolated by its service worker), plays the default scene to its end, trains
// and evaluates; a share link opened in a second browser gives the same scene and flow time; the
// embed shows the board alone and links to the full page; a reload with the network off still
// plays, trains and evaluates; a new site replaces the old one's cache; a policy trained here is
// listed after a reload; a phone scrolls on
// a swipe and sees the board with Play; the first visit is within 3 MB gzip; and nothing fails or
// comes from outside the site. The publishing workflow is read and checked to call `adversar site`.
//
// Needs ADVERSAR_BIN (the CLI) and ADVERSAR_ROOT (the checkout); scripts/test-browser.sh sets both.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { gzipSync } from 'node:zlib';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, freePort } from './browser.mjs';
import { parse } from 'yaml';

const BIN = process.env.ADVERSAR_BIN;
const ROOT = process.env.ADVERSAR_ROOT;
const SUBPATH = 'user/adversar/';
const SHOTS = process.env.SCREENSHOT_DIR || join(tmpdir(), 'adversar-screenshots');

let served;
let server;
let site;
let browser;
/** Everything that went wrong in any page: console errors, failed or refused requests, foreign requests. */
const problems = [];


/** Resolves once a server on `port` answers. */
async function waitForServer(port) {
  for (let i = 0; i < 100; i += 1) {
    if (await fetch(`http://127.0.0.1:${port}/`).then((r) => r.ok, () => false)) return;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error('python3 -m http.server did not answer');
}

/** Serves `dir` with Python's http.server on `port`; resolves once it answers. */
async function startStatic(dir, port) {
  server = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', dir], { stdio: 'ignore' });
  await waitForServer(port);
}

before(async () => {
  assert.ok(BIN && ROOT, 'set ADVERSAR_BIN and ADVERSAR_ROOT (scripts/test-browser.sh does)');
  mkdirSync(SHOTS, { recursive: true });
  served = mkdtempSync(join(tmpdir(), 'adversar-site-'));
  site = join(served, SUBPATH);
  execFileSync(BIN, ['site', '--out', site, '--root', ROOT], { stdio: 'inherit' });
  const port = await freePort();
  await startStatic(served, port);
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM, headless: true, args: CHROMIUM_ARGS });
  browser.base = `http://127.0.0.1:${port}/${SUBPATH}`;
});

after(async () => {
  await browser?.close();
  server?.kill();
  if (served) rmSync(served, { recursive: true, force: true });
});

/** A fresh browser context (its own profile, as a second person's browser), watched for problems. */
async function newContext(options = {}) {
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 }, ...options });
  context.on('request', (r) => {
    if (!r.url().startsWith(browser.base) && !r.url().startsWith('blob:') && !r.url().startsWith('data:')) problems.push(`outside the site: ${r.url()}`);
  });
  context.on('requestfailed', (r) => {
    // A page that reloads itself under its service worker cancels what it was fetching.
    if (!/ERR_ABORTED/.test(r.failure()?.errorText ?? '')) problems.push(`failed: ${r.url()} (${r.failure()?.errorText})`);
  });
  context.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
  context.on('page', (page) => {
    page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  });
  return context;
}

/** Opens `url` and waits until the page is ready (after the reload that puts it under its service worker). */
async function open(context, url) {
  const page = await context.newPage();
  await page.goto(url);
  await page.waitForFunction(() => document.body?.dataset.ready === 'true', null, { timeout: 60_000 });
  return page;
}

/** The drawn map's rows as text, from the page's own state module. */
const gridOf = (page) => page.evaluate(async () => {
  const { state } = await import(new URL('state.js', location.href).href);
  return state.editor.grid.map((row) => row.join(''));
});

/** Plays the scene from its start at the fastest speed; resolves with the flow time shown. */
async function playToEnd(page) {
  await page.click('#reset-same');
  await page.fill('#speed', '7');
  await page.dispatchEvent('#speed', 'input');
  await page.dispatchEvent('#speed', 'change');
  await page.click('#play');
  await page.waitForFunction(() => /^\d+$/.test(document.querySelector('#stat-flow').textContent), null, { timeout: 90_000 });
  return Number(await page.locator('#stat-flow').textContent());
}

/** A short Train here run; resolves with the training line at its end. */
async function trainShort(page) {
  await page.fill('#train-steps', '600');
  await page.dispatchEvent('#train-steps', 'change');
  await page.click('#train-start');
  await page.waitForFunction(() => /^done: /.test(document.querySelector('#train-status').textContent), null, { timeout: 180_000 });
  return page.locator('#train-status').textContent();
}

/** Evaluates 3 episodes in the worker; resolves with the rows of the table. */
async function evaluate(page) {
  await page.fill('#eval-n', '3');
  await page.dispatchEvent('#eval-n', 'change');
  await page.click('#eval-run');
  await page.waitForFunction(() => document.querySelectorAll('#eval-rows tr').length > 0, null, { timeout: 120_000 });
  return page.locator('#eval-rows').textContent();
}

test('the publishing workflow builds the site with adversar site and deploys it to GitHub Pages', () => {
  const workflow = parse(readFileSync(join(ROOT, '.github/workflows/pages.yml'), 'utf8'));
  const steps = Object.values(workflow.jobs).flatMap((job) => job.steps ?? []);
  assert.ok(steps.some((s) => /adversar(\S*)? site --out|-- site --out/.test(s.run ?? '')), 'a step runs adversar site');
  assert.ok(steps.some((s) => /actions\/upload-pages-artifact/.test(s.uses ?? '')), 'a step uploads the site');
  assert.ok(steps.some((s) => /actions\/deploy-pages/.test(s.uses ?? '')), 'a step deploys it');
  assert.equal(workflow.permissions?.pages, 'write');
});

test('the static site under a subpath, from a server that sends no headers', async (t) => {
  const context = await newContext();
  const page = await open(context, browser.base);
  let flow;
  let link;
  let scene;

  await t.test('the page is ready, isolated by its service worker, with every URL inside the site', async () => {
    assert.ok(await page.evaluate(() => Boolean(navigator.serviceWorker.controller)), 'the service worker controls the page');
    assert.ok(await page.evaluate(() => self.crossOriginIsolated), 'cross-origin isolated with no header from the host');
    assert.match(await page.locator('#coop-policy').inputValue(), /^pretrained:/, 'a pretrained searcher plays first');
  });

  await t.test('the default scene plays to its end', async () => {
    flow = await playToEnd(page);
    assert.ok(flow > 0);
    await page.click('#share');
    link = page.url();
    scene = {
      seed: await page.locator('#seed').inputValue(),
      coop: await page.locator('#coop-policy').inputValue(),
      adv: await page.locator('#adv-policy').inputValue(),
      speed: await page.locator('#speed').inputValue(),
      cap: await page.locator('#cap').inputValue(),
      map: await gridOf(page),
    };
    assert.ok(link.startsWith(`${browser.base}#s=`), `the share link ${link} carries the site's own address`);
  });

  await t.test('a short Train here run, on threads where the page is isolated', async () => {
    const end = await trainShort(page);
    const cores = Math.min(8, await page.evaluate(() => navigator.hardwareConcurrency));
    assert.match(end, cores > 1 ? new RegExp(`on ${cores} threads with relaxed SIMD`) : /on 1 thread with relaxed SIMD \(this device offers one core\)/);
  });

  await t.test('Evaluate', async () => {
    assert.match(await evaluate(page), /\d/);
  });

  await t.test('the first visit fetched at most 3 MB, counted as a gzip-serving host sends it', async () => {
    // Everything the page or its service worker fetched is in the site's cache.
    const cached = await page.evaluate(async () => {
      const urls = [];
      for (const name of await caches.keys()) for (const r of await (await caches.open(name)).keys()) urls.push(r.url);
      return urls;
    });
    const bytes = [...new Set(cached)].map((url) => {
      const path = new URL(url).pathname.slice(`/${SUBPATH}`.length) || 'index.html';
      return gzipSync(readFileSync(join(site, path)), { level: 9 }).length;
    });
    const total = bytes.reduce((a, b) => a + b, 0);
    console.log(`first visit: ${bytes.length} files, ${(total / 1e6).toFixed(2)} MB gzip`);
    assert.ok(total <= 3_000_000, `the first visit fetched ${(total / 1e6).toFixed(2)} MB gzip`);
  });

  await t.test('a policy trained here is still listed after a reload', async () => {
    await page.reload();
    await page.waitForFunction(() => document.body?.dataset.ready === 'true', null, { timeout: 60_000 });
    assert.equal(await page.locator('#coop-policy option[value="trained"]').count(), 1);
  });

  await t.test('the share link, opened in a second browser, gives the same scene and flow time', async () => {
    const other = await newContext();
    const second = await open(other, link);
    assert.equal(await second.locator('#seed').inputValue(), scene.seed);
    assert.equal(await second.locator('#coop-policy').inputValue(), scene.coop);
    assert.equal(await second.locator('#adv-policy').inputValue(), scene.adv);
    assert.equal(await second.locator('#speed').inputValue(), scene.speed);
    assert.equal(await second.locator('#cap').inputValue(), scene.cap);
    assert.deepEqual(await gridOf(second), scene.map);
    assert.equal(await playToEnd(second), flow);
    await other.close();
  });

  await t.test('the embed: the board with Play, Reset and speed, and a link to the same scene on the full page', async () => {
    const embed = await open(context, link.replace('#', '?embed#'));
    for (const id of ['#grid', '#play', '#reset-same', '#speed', '#full-page']) assert.ok(await embed.locator(id).isVisible(), `${id} shows`);
    for (const id of ['header', '#edit-panel', '#train-panel', '#run-panel', '#step', '#reset-new']) assert.ok(!(await embed.locator(id).first().isVisible()), `${id} is hidden`);
    assert.equal(await playToEnd(embed), flow);
    await embed.screenshot({ path: join(SHOTS, '60-embed.png') });
    const [full] = await Promise.all([context.waitForEvent('page'), embed.click('#full-page')]);
    await full.waitForFunction(() => document.body?.dataset.ready === 'true', null, { timeout: 60_000 });
    assert.ok(!new URL(full.url()).searchParams.has('embed'), full.url());
    assert.equal(new URL(full.url()).hash, new URL(link).hash, 'the full page opens the same scene');
    assert.ok(await full.locator('#edit-panel').isVisible());
    await full.close();
    await embed.close();
  });

  await t.test('the embed in an <iframe> of a course page on another origin plays the scene', async () => {
    const course = mkdtempSync(join(tmpdir(), 'adversar-course-'));
    writeFileSync(join(course, 'index.html'), `<!doctype html><title>A course</title><link rel="icon" href="data:,">
      <h1>Week 3</h1><iframe src="${link.replace('#', '?embed#')}" width="680" height="760" loading="lazy"></iframe>`);
    const port = await freePort();
    const other = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', course], { stdio: 'ignore' });
    try {
      await waitForServer(port);
      // A visitor of the course page: its own browser, and a page of another origin around the embed.
      const visitor = await browser.newContext({ viewport: { width: 1000, height: 900 } });
      const page = await visitor.newPage();
      page.on('console', (m) => { if (m.type() === 'error') problems.push(`course page console: ${m.text()}`); });
      page.on('pageerror', (e) => problems.push(`course page error: ${e.message}`));
      await page.goto(`http://127.0.0.1:${port}/`);
      await page.waitForFunction(() => document.querySelector('iframe')?.contentWindow, null, { timeout: 10_000 });
      const frame = await (await page.$('iframe')).contentFrame();
      await frame.waitForFunction(() => document.body?.dataset.ready === 'true', null, { timeout: 60_000 });
      assert.equal(await playToEnd(frame), flow);
      await visitor.close();
    } finally {
      other.kill();
      rmSync(course, { recursive: true, force: true });
    }
  });

  await t.test('offline: a reload with the network off still plays, trains and evaluates', async () => {
    await context.setOffline(true);
    await page.reload();
    await page.waitForFunction(() => document.body?.dataset.ready === 'true', null, { timeout: 60_000 });
    // The shipped searcher of the first visit, whose weights came then.
    await page.selectOption('#coop-policy', scene.coop);
    assert.equal(await playToEnd(page), flow);
    assert.match(await trainShort(page), /^done: /);
    assert.match(await evaluate(page), /\d/);
    await context.setOffline(false);
  });

  await t.test('a new site replaces the old: its worker takes over, drops the old cache, and the open page says to reload', async () => {
    const sw = join(site, 'sw.js');
    const text = readFileSync(sw, 'utf8');
    const old = text.match(/"version":"([0-9a-f]+)"/)[1];
    writeFileSync(sw, text.replace(`"version":"${old}"`, '"version":"0123456789abcdef"'));
    await page.evaluate(() => navigator.serviceWorker.getRegistration().then((r) => r.update()));
    await page.waitForFunction(async () => (await caches.keys()).join() === 'adversar-0123456789abcdef', null, { timeout: 30_000 });
    await page.waitForFunction(() => /a new version of this site is ready/.test(document.querySelector('#status').textContent), null, { timeout: 10_000 });
  });
  await context.close();
});

test('where no service worker may run, the page trains on one thread and says why', async () => {
  const context = await newContext({ serviceWorkers: 'block' });
  const page = await open(context, browser.base);
  assert.equal(await page.evaluate(() => self.crossOriginIsolated), false);
  assert.match(await trainShort(page), /on 1 thread with relaxed SIMD \(the page is not cross-origin isolated: its host sends no COOP\/COEP headers/);
  await context.close();
});

test('a phone: a swipe over the board scrolls the page, and the board and Play are in view together', async () => {
  const context = await newContext({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true, deviceScaleFactor: 2 });
  const page = await open(context, browser.base);
  const inView = async (id) => {
    const box = await page.locator(id).boundingBox();
    return box.y >= 0 && box.y + box.height <= 844 && box.x >= 0 && box.x + box.width <= 390;
  };
  assert.ok(await inView('#play'), 'Play is in view');
  await page.screenshot({ path: join(SHOTS, '61-site-phone.png') });
  const grid = await page.locator('#grid').boundingBox();
  assert.ok(grid.y + grid.height / 2 <= 844, 'the board is in view');
  const before = await gridOf(page);
  // A finger swipes up over the board, as a person scrolls down the page.
  const cdp = await context.newCDPSession(page);
  const touch = (type, x, y) => cdp.send('Input.dispatchTouchEvent', { type, touchPoints: type === 'touchEnd' ? [] : [{ x, y }] });
  const [x, y] = [grid.x + grid.width / 2, grid.y + grid.height * 0.8];
  await touch('touchStart', x, y);
  for (let k = 1; k <= 20; k += 1) {
    await touch('touchMove', x, y - k * 20);
    await page.waitForTimeout(16);
  }
  await touch('touchEnd', x, y - 400);
  await page.waitForFunction(() => scrollY > 100, null, { timeout: 10_000 });
  assert.ok(await inView('#play'), 'Play stays in view while the board scrolls by');
  assert.deepEqual(await gridOf(page), before, 'the swipe drew nothing');
  await context.close();
});

test('no console errors, no failed requests and nothing from outside the site', () => {
  assert.deepEqual(problems, []);
});
