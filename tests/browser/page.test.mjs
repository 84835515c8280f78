// Browser tests of the sandbox page in real headless Chromium, as a person would use it: draw a
// wall, place agents and a target by clicking, run the nearest-unvisited baseline until the
// target is found, reopen the share link, evaluate in the worker, train in the worker while the
// page keeps drawing, import a broken map; play pretrained policies, compare two policies, and
// check that the page offers exactly the policies in pretrained/, that every control shows the
// page's state after a person's changes, an action and a restored share link, that the bundle
// and the weights come gzip-encoded; on a phone (touch) and a tablet as well as a desktop, with
// undo and redo, and every field refusing what it cannot take with the reason.
//
// Needs ADVERSAR_BIN (the CLI) and ADVERSAR_ROOT (the checkout); scripts/test-browser.sh sets
// both. Screenshots are written to SCREENSHOT_DIR.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, mkdirSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, desktopBrowser, freePort } from './browser.mjs';

const BIN = process.env.ADVERSAR_BIN;
const ROOT = process.env.ADVERSAR_ROOT;
const SHOTS = process.env.SCREENSHOT_DIR || join(tmpdir(), 'adversar-screenshots');
// The head names a frame may show (which one is active depends on the shipped policy's selector).
const HEAD = /^(minimum|covering|burrowing)$/;

let server;
let baseUrl;
let context;
let profile;
const consoleErrors = [];
/** Requests to anywhere but the served page: the page must load nothing from outside. */
const foreignRequests = [];
/** The `Content-Encoding` each served path came with (the last response for it), '' for none. */
const encodings = new Map();


/** Starts `adversar serve` and resolves with its URL once it prints it (a cold bundle build takes minutes). */
function startServer(port) {
  return new Promise((resolve, reject) => {
    server = spawn(BIN, ['serve', '--port', String(port), '--root', ROOT], { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    server.stdout.on('data', (chunk) => {
      out += chunk;
      const m = out.match(/serving (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) resolve(m[1]);
    });
    server.once('exit', (code) => reject(new Error(`adversar serve exited with ${code}`)));
  });
}

before(async () => {
  assert.ok(BIN && ROOT, 'set ADVERSAR_BIN and ADVERSAR_ROOT (scripts/test-browser.sh does)');
  mkdirSync(SHOTS, { recursive: true });
  console.log(`screenshots: ${SHOTS}`);
  baseUrl = await startServer(await freePort());
  ({ context, profile } = await desktopBrowser());
});

after(async () => {
  if (context) await context.close();
  if (server) server.kill();
  if (profile) rmSync(profile, { recursive: true, force: true });
});

async function openPage(url) {
  const page = await context.newPage();
  page.on('console', (msg) => { if (msg.type() === 'error') consoleErrors.push(`${url}: ${msg.text()}`); });
  page.on('pageerror', (err) => consoleErrors.push(`${url}: ${err.message}`));
  page.on('request', (request) => {
    const u = request.url();
    if (!u.startsWith(baseUrl) && !u.startsWith('blob:') && !u.startsWith('data:')) foreignRequests.push(u);
  });
  page.on('response', (response) => {
    const u = response.url();
    if (u.startsWith(baseUrl)) encodings.set(new URL(u).pathname, response.headers()['content-encoding'] ?? '');
  });
  // Each request's start and end, printed when the page is slow to open, to show what held it up.
  const opened = Date.now();
  const timeline = [];
  const mark = (what) => (request) => timeline.push(`${Date.now() - opened} ms ${what} ${request.url().replace(baseUrl, '/')}`);
  page.on('request', mark('asked'));
  page.on('requestfinished', mark('done'));
  page.on('requestfailed', mark('failed'));
  try {
    await page.goto(url);
    await page.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  } finally {
    if (Date.now() - opened > 5_000) console.log(`slow page open of ${url}:\n  ${timeline.join('\n  ')}`);
  }
  return page;
}

/** Clicks the centre of grid cell (row, col). */
async function clickCell(page, row, col, cols) {
  const box = await page.locator('#grid').boundingBox();
  const s = box.width / cols;
  await page.mouse.click(box.x + (col + 0.5) * s, box.y + (row + 0.5) * s);
}

async function dragCells(page, [r0, c0], [r1, c1], cols) {
  const box = await page.locator('#grid').boundingBox();
  const s = box.width / cols;
  await page.mouse.move(box.x + (c0 + 0.5) * s, box.y + (r0 + 0.5) * s);
  await page.mouse.down();
  const steps = Math.max(Math.abs(r1 - r0), Math.abs(c1 - c0)) * 2;
  await page.mouse.move(box.x + (c1 + 0.5) * s, box.y + (r1 + 0.5) * s, { steps });
  await page.mouse.up();
}

test('draw, search, share, evaluate, import a broken map', async (t) => {
  const page = await openPage(baseUrl);
  await page.screenshot({ path: join(SHOTS, '01-opened.png') });
  assert.match(await page.locator('#status').textContent(), /map 20x20: 3 agent\(s\), 2 target\(s\)/);

  await t.test('draw a wall, two searchers and a target', async () => {
    await page.fill('#rows', '10');
    await page.fill('#cols', '10');
    await page.click('#resize');
    await page.click('#clear');
    await page.check('#tool-wall');
    await dragCells(page, [2, 5], [6, 5], 10);
    await page.check('#tool-coop');
    await clickCell(page, 8, 1, 10);
    await clickCell(page, 8, 2, 10);
    await page.check('#tool-target');
    await clickCell(page, 2, 8, 10);
    assert.equal(await page.locator('#status').textContent(), 'map 10x10: 2 agent(s), 1 target(s)');
    assert.equal(await page.locator('#errors li').count(), 0);
    await page.screenshot({ path: join(SHOTS, '02-drawn.png') });
  });

  await t.test('resizing moves the border with the edge', async () => {
    await page.fill('#rows', '12');
    await page.fill('#cols', '12');
    await page.click('#resize');
    const [file] = await Promise.all([page.waitForEvent('download'), page.click('#export-map')]);
    const path = join(SHOTS, 'resized.txt');
    await file.saveAs(path);
    const lines = readFileSync(path, 'utf8').split('\n');
    // The old border (row 9, column 9) is floor now; the new edge is walls.
    assert.equal(lines[9].slice(1, 11), '          ', lines.join('\n'));
    assert.equal(lines[3][9], ' ', lines.join('\n'));
    assert.equal(lines[11], '############');
    assert.ok(lines.every((l, i) => i === 12 || (l[0] === '#' && l[11] === '#')), lines.join('\n'));
    // Back to 10x10: the drawing is as it was.
    await page.fill('#rows', '10');
    await page.fill('#cols', '10');
    await page.click('#resize');
    assert.equal(await page.locator('#status').textContent(), 'map 10x10: 2 agent(s), 1 target(s)');
  });

  await t.test('the nearest-unvisited baseline finds the target and shows the flow time', async () => {
    await page.selectOption('#coop-policy', 'nearest');
    await page.selectOption('#adv-policy', 'none');
    await page.fill('#speed', '7');
    await page.dispatchEvent('#speed', 'input');
    await page.click('#play');
    await page.waitForFunction(() => document.querySelector('#stat-flow').textContent !== '-', null, { timeout: 30_000 });
    const flow = Number(await page.locator('#stat-flow').textContent());
    const oracle = Number(await page.locator('#stat-oracle').textContent());
    const step = Number(await page.locator('#stat-step').textContent());
    // Agent 2 at (8,2) to A at (2,8) around the wall in column 5 rows 2-6: 12 steps at best.
    assert.equal(oracle, 12);
    assert.ok(Number.isInteger(flow) && flow >= oracle, `flow time ${flow}, oracle ${oracle}`);
    assert.equal(step, flow, 'the episode stops when the last target is found');
    assert.equal(await page.locator('#target-A td').nth(1).textContent(), 'found');
    assert.equal(await page.locator('#target-A td').nth(2).textContent(), String(flow));
    assert.equal(await page.locator('#status').textContent(), `every target found: flow time ${flow} steps`);
    await page.screenshot({ path: join(SHOTS, '03-found.png') });
  });

  await t.test('the episode cap is a control, and the status says when it ended an episode', async () => {
    // Set from the map's size until changed: 10 steps per free cell, at least 500.
    assert.ok(Number(await page.locator('#cap').inputValue()) >= 500);
    await page.fill('#cap', '3');
    await page.dispatchEvent('#cap', 'change');
    await page.click('#play');
    await page.waitForFunction(() => /episode cap of 3 steps/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    assert.equal(await page.locator('#stat-step').textContent(), '3');
    await page.fill('#cap', '500');
    await page.dispatchEvent('#cap', 'change');
  });

  await t.test('the share link restores the scenario', async () => {
    await page.click('#share');
    const url = page.url();
    assert.match(url, /#s=[A-Za-z0-9_-]+$/);
    const again = await openPage(url);
    assert.equal(await again.locator('#status').textContent(), 'map 10x10: 2 agent(s), 1 target(s)');
    assert.equal(await again.locator('#coop-policy').inputValue(), 'nearest');
    assert.equal(await again.locator('#adv-policy').inputValue(), 'none');
    await again.click('#step');
    assert.equal(await again.locator('#stat-step').textContent(), '1');
    await again.close();
  });

  await t.test('evaluation runs in the worker while the page keeps drawing', async () => {
    // Enough episodes that the evaluation lasts long enough to count frames in.
    await page.fill('#eval-n', '1000');
    // Count animation frames from the click until the table shows, in the page: were the
    // evaluation on the page's thread, or the frame loop stopped, no frame would come meanwhile.
    const during = await page.evaluate(() => new Promise((resolve) => {
      const table = document.querySelector('#eval-table');
      const started = performance.now();
      const before = window.adversarFrames();
      const poll = () => {
        if (table.hidden) return requestAnimationFrame(poll);
        resolve({ frames: window.adversarFrames() - before, ms: performance.now() - started });
      };
      document.querySelector('#eval-run').click();
      requestAnimationFrame(poll);
    }));
    console.log(`evaluation: ${during.frames} animation frames in ${during.ms.toFixed(0)} ms`);
    assert.ok(during.ms >= 300, `the evaluation took ${during.ms.toFixed(0)} ms: too short to count frames in`);
    assert.ok(during.frames >= during.ms / 100, `only ${during.frames} animation frames in ${during.ms.toFixed(0)} ms of evaluation`);
    const rows = await page.locator('#eval-rows tr').allTextContents();
    // The chosen team is nearest-unvisited itself, so it and frontier are the rows.
    assert.equal(rows.length, 2, rows.join(' | '));
    assert.match(rows[0], /^nearest unvisited1000\/1000/);
    assert.match(await page.locator('#eval-settings').textContent(), /1000 instantiations per team from master seed \d+, cap \d+ steps/);
  });

  await t.test('training runs in the worker: the curve grows while frames keep coming', async () => {
    await page.fill('#train-steps', '20000');
    await page.click('#train-start');
    await page.waitForFunction(() => /^training: /.test(document.querySelector('#train-status').textContent), null, { timeout: 60_000 });
    // Count animation frames over two seconds of training: the page must not freeze.
    const framesBefore = await page.evaluate(() => window.adversarFrames());
    await page.waitForTimeout(2000);
    const framesAfter = await page.evaluate(() => window.adversarFrames());
    assert.ok(framesAfter - framesBefore >= 20, `only ${framesAfter - framesBefore} animation frames in 2 s of training`);
    await page.waitForFunction(() => Number(document.querySelector('#train-curve').dataset.points) >= 3, null, { timeout: 240_000 });
    // The curves are uPlot charts with axes: steps trained, and flow time from 0 to the cap.
    assert.equal(await page.locator('#train-plots .uplot').count(), 2);
    const legend = await page.locator('#train-plots').textContent();
    assert.match(legend, /Flow time per episode.*mean of the last 10/, legend);
    assert.match(await page.locator('#train-status').textContent(), /steps\/s on \d+ threads? with [^,]+, head (minimum|covering|burrowing), \d+ episodes/);

    await page.click('#train-pause');
    await page.waitForFunction(() => document.querySelector('#train-pause').textContent === 'Resume', null, { timeout: 60_000 });
    assert.match(await page.locator('#train-status').textContent(), /^paused: /);
    // The policy as trained so far is offered at once.
    assert.equal(await page.locator('#coop-policy option[value="trained"]').isDisabled(), false);
    await page.click('#train-pause');
    await page.waitForFunction(() => /^training: /.test(document.querySelector('#train-status').textContent), null, { timeout: 60_000 });
    await page.screenshot({ path: join(SHOTS, '05-training.png'), fullPage: true });
    await page.click('#train-stop');
    // Stopped is not done: the status says which.
    await page.waitForFunction(() => /^stopped: /.test(document.querySelector('#train-status').textContent), null, { timeout: 120_000 });
    assert.equal(await page.locator('#coop-policy').inputValue(), 'trained');
    assert.match(await page.locator('#status').textContent(), /trained policy ready after \d+ steps/);

    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-weights')]);
    assert.equal(download.suggestedFilename(), 'policy.safetensors');
    const [manifest] = await Promise.all([page.waitForEvent('download'), page.click('#download-manifest')]);
    assert.equal(manifest.suggestedFilename(), 'manifest.json');
    // The two downloaded files load back as a policy that plays at once.
    const files = [join(SHOTS, 'policy.safetensors'), join(SHOTS, 'manifest.json')];
    await download.saveAs(files[0]);
    await manifest.saveAs(files[1]);
    await page.setInputFiles('#import-policy', files);
    await page.waitForFunction(() => /^loaded uploaded 1/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    assert.match(await page.locator('#status').textContent(), /^loaded uploaded 1: it is now the team policy$/);
    assert.equal(await page.locator('#coop-policy').inputValue(), 'uploaded:1');

    // The trained policy plays the map it was trained on.
    await page.click('#play');
    await page.waitForFunction(() => /flow time|targets missing/.test(document.querySelector('#status').textContent), null, { timeout: 120_000 });
    assert.match(await page.locator('#stat-head').textContent(), HEAD);
    await page.screenshot({ path: join(SHOTS, '06-trained-plays.png'), fullPage: true });
  });

  await t.test('a searcher trained here to the end finds the target on its map', async () => {
    // The default: learn to search (coverage reward, random targets) with the team memory.
    assert.equal(await page.locator('#train-goal').inputValue(), 'search');
    assert.equal(await page.locator('#train-observation').inputValue(), 'memory');
    await page.fill('#train-steps', '3000');
    // Every line the training status shows, to compare the rate at the end with the rate during the run.
    await page.evaluate(() => {
      window.trainStatuses = [];
      const el = document.querySelector('#train-status');
      new MutationObserver(() => window.trainStatuses.push(el.textContent)).observe(el, { childList: true, characterData: true, subtree: true });
    });
    await page.click('#train-start');
    await page.waitForFunction(() => /^done: /.test(document.querySelector('#train-status').textContent), null, { timeout: 300_000 });
    assert.equal(await page.locator('#coop-policy').inputValue(), 'trained');
    const statuses = await page.evaluate(() => window.trainStatuses);
    const rate = (line) => Number(line.match(/, (\d+) steps\/s/)[1]);
    const during = statuses.filter((line) => /^training: /.test(line)).map(rate);
    const end = await page.locator('#train-status').textContent();
    assert.match(end, /^done: 3000 \/ 3000 steps \(100%\), \d+ steps\/s over the run on /);
    // The worker trains on every core with the threaded build where it is served (the page is
    // cross-origin isolated), else on one thread, with relaxed SIMD where Chromium validates it.
    const threaded = existsSync(join(ROOT, 'web', 'pkg-threads', 'adversar_wasm_bg.wasm'));
    const cores = Math.min(8, await page.evaluate(() => navigator.hardwareConcurrency));
    const engine = threaded && cores > 1 ? `${cores} threads with relaxed SIMD, head` : '1 thread with relaxed SIMD (';
    assert.ok(end.includes(`over the run on ${engine}`), `${end}: expected "${engine}"`);
    const last = during[during.length - 1];
    assert.ok(rate(end) <= 2 * last && rate(end) >= last / 2, `the run ended at ${rate(end)} steps/s; it ran at ${during.join(', ')}`);
    // The curves' axes are in the page's text colour, and the return chart has several y ticks.
    const axes = await page.evaluate(async () => {
      const { chartAxes } = await import(new URL('curves.js', location.href).href);
      const text = getComputedStyle(document.documentElement).getPropertyValue('--text').trim();
      return { ...chartAxes(), text };
    });
    for (const chart of ['ret', 'flow']) {
      assert.equal(axes[chart].color, axes.text, `${chart}: axis text in the page's text colour`);
      assert.ok(axes[chart].ticks.length >= 3, `${chart}: y ticks ${axes[chart].ticks}`);
    }
    await page.fill('#speed', '7');
    await page.dispatchEvent('#speed', 'input');
    await page.click('#play');
    await page.waitForFunction(() => /flow time|targets missing/.test(document.querySelector('#status').textContent), null, { timeout: 120_000 });
    assert.match(await page.locator('#status').textContent(), /^every target found: flow time \d+ steps$/);
  });

  await t.test('a broken map shows every bad cell with its reason', async () => {
    await page.fill('#import-text', '#####\n#1?A#\n  2 #\n#####\n');
    await page.click('#import-apply');
    const errors = await page.locator('#errors li').allTextContents();
    assert.ok(errors.some((e) => e.startsWith('row 1, column 2: unknown character')), errors.join('\n'));
    assert.ok(errors.some((e) => e.startsWith('row 2, column 0: the outer ring must be walls')), errors.join('\n'));
    assert.match(await page.locator('#status').textContent(), /problem\(s\) in the map/);
    await page.click('#play');
    assert.match(await page.locator('#status').textContent(), /fix the highlighted cells first/);
    await page.screenshot({ path: join(SHOTS, '04-broken.png') });
  });

  await t.test('a map without a searcher, without a target, with a stray letter or binary: each says so', async () => {
    const statusAfter = async (text) => {
      await page.fill('#import-text', text);
      await page.click('#import-apply');
      return page.locator('#status').textContent();
    };
    assert.match(await statusAfter('#####\n#  A#\n#####\n'), /problem\(s\) in the map: the map has no agent start/);
    await page.click('#play');
    assert.match(await page.locator('#status').textContent(), /the map has problems: the map has no agent start/);
    assert.match(await statusAfter('#####\n#1  #\n#####\n'), /no target yet: place one with the target tool/);
    await page.click('#play');
    assert.match(await page.locator('#status').textContent(), /no target, so there is nothing to search for/);
    await statusAfter('#####\n#1 X#\n#####\n');
    const errors = await page.locator('#errors li').allTextContents();
    assert.ok(errors.some((e) => e.includes("'X' is not a target letter")), errors.join('\n'));
    assert.match(await statusAfter('\u0089PNG\u0000\u0000garbage'), /not a map text file/);
  });

  await page.close();
});

test('pretrained policies: listed as in pretrained/, played, compared, shared', async (t) => {
  const page = await openPage(baseUrl);
  console.log(`time from page open to first frame: ${await page.evaluate(() => document.body.dataset.firstFrameMs)} ms`);

  await t.test('the page lists exactly the policy folders of pretrained/', async () => {
    const dir = join(ROOT, 'pretrained');
    const folders = readdirSync(dir).filter((n) => existsSync(join(dir, n, 'manifest.json'))).sort();
    assert.ok(folders.length >= 4, folders.join(', '));
    const offered = await page.locator('#coop-policy optgroup[label="pretrained"] option').evaluateAll(
      (os) => os.map((o) => [o.value, o.textContent]));
    assert.deepEqual(offered.map(([v]) => v), folders.map((f) => `pretrained:${f}`));
    // Each is shown with its case (or its steps), the map it was trained on and what it observes,
    // from its manifest; one that cannot play the open map says so.
    const manifests = Object.fromEntries(
      folders.map((f) => [f, JSON.parse(readFileSync(join(dir, f, 'manifest.json'), 'utf8'))]));
    const observations = { reference: "paper's observation", local: 'local window', memory: 'team memory', channels: 'channels (any team)' };
    for (const [value, label] of offered) {
      const m = manifests[value.slice('pretrained:'.length)];
      const how = m.case ? `case ${m.case}` : `${m.steps} steps`;
      // A shared policy drew its maps per episode and plays any team; so does the goal searcher,
      // which reads goals on the team's map rather than an observation.
      const goal = m.format === 'adversar-goal-policy/1';
      const where = m.shared || goal ? 'any team, generated maps' : `map ${m.scenario.name}`;
      const observation = goal ? "goals on the team's map" : observations[m.observation];
      const want = `${value.slice('pretrained:'.length)} (${how}, ${where}, ${observation})`;
      assert.ok(label === want || label.startsWith(`${want}: `) || label === `${want} (cannot play this map)`, `${label} / ${want}`);
    }
    // Map A has three agents: case I's two-agent team is disabled before anyone presses Play, with
    // the reason as its tooltip; the others can play it.
    const caseI = page.locator('#coop-policy option[value="pretrained:case_i"]');
    assert.equal(await caseI.isDisabled(), true);
    assert.match(await caseI.getAttribute('title'), /agent count 2.*has 3/);
    assert.equal(await page.locator('#coop-policy option[value="pretrained:general"]').isDisabled(), false);
    // A first visit watches the shared searcher (any team), which states its measured result.
    assert.equal(await page.locator('#coop-policy').inputValue(), 'pretrained:shared');
    assert.match(await page.locator('#policy-info').textContent(), /measured: any team, held-out sets: \d+\/\d+ finished/);
    // Only policies with adversary weights are offered for the adversary.
    const adversaries = await page.locator('#adv-policy optgroup[label="pretrained"] option').evaluateAll((os) => os.map((o) => o.value));
    const withAdversary = folders.filter((f) => (manifests[f].adversary_agents ?? []).length > 0).map((f) => `pretrained:${f}`);
    assert.ok(withAdversary.includes('pretrained:case_iv'), withAdversary.join(', '));
    assert.deepEqual(adversaries, withAdversary);
    assert.deepEqual(await page.locator('#adv-policy > option').evaluateAll((os) => os.map((o) => o.value).slice(0, 5)),
      ['shadow', 'trap', 'falsifying', 'random', 'none']);
  });

  await t.test('where only the roles differ, a policy brings its roles', async () => {
    // Map A with three searchers: the map-general team learned with start 3 as the adversary.
    const mapA = readFileSync(join(ROOT, 'maps', 'map_a.txt'), 'utf8');
    const link = page.url().replace(/#.*$/, '') + '#s=' + Buffer.from(JSON.stringify({
      v: 1, map: mapA, roles: ['cooperative', 'cooperative', 'cooperative'], coop: 'nearest', adversary: 'none', seed: 7,
    })).toString('base64url');
    const three = await openPage(link);
    assert.equal(await three.locator('#coop-policy option[value="pretrained:general"]').isDisabled(), true);
    await three.click('#unfit-offers button[data-roles="pretrained:general"]');
    assert.equal(await three.locator('#coop-policy').inputValue(), 'pretrained:general');
    assert.match(await three.locator('#status').textContent(), /roles changed for general: start 3 is the adversary/);
    await three.close();
  });

  await t.test('a pretrained team and adversary play Map A with the active head shown', async () => {
    await page.selectOption('#coop-policy', 'pretrained:case_iv');
    await page.selectOption('#adv-policy', 'pretrained:case_iv');
    assert.match(await page.locator('#policy-info').textContent(), /case IV, map training_room/);
    await page.fill('#seed', '11');
    await page.dispatchEvent('#seed', 'change');
    await page.fill('#speed', '7');
    await page.dispatchEvent('#speed', 'input');
    await page.click('#play');
    await page.waitForFunction(() => /flow time|targets missing/.test(document.querySelector('#status').textContent), null, { timeout: 120_000 });
    assert.match(await page.locator('#stat-head').textContent(), HEAD);
    assert.equal(await page.locator('#stat-seed').textContent(), '11');
    const step = Number(await page.locator('#stat-step').textContent());
    // The cap follows the map's size (10 steps per free cell, at least 500).
    const cap = Number(await page.locator('#cap').inputValue());
    assert.ok(cap >= 500 && step > 0 && step <= cap, `step ${step}, cap ${cap}`);
    await page.screenshot({ path: join(SHOTS, '07-pretrained.png') });
  });

  await t.test('the share link carries the policies and the seed', async () => {
    await page.click('#share');
    const again = await openPage(page.url());
    assert.equal(await again.locator('#coop-policy').inputValue(), 'pretrained:case_iv');
    assert.equal(await again.locator('#adv-policy').inputValue(), 'pretrained:case_iv');
    assert.equal(await again.locator('#seed').inputValue(), '11');
    // A link naming a policy that is not here, and a corrupted link, each say what happened.
    const missing = page.url().replace(/#s=.*/, '#s=' + Buffer.from(JSON.stringify({
      v: 1, map: '#####\n#1 A#\n#####\n', roles: ['cooperative'], coop: 'pretrained:nowhere', adversary: 'none', seed: 3,
    })).toString('base64url'));
    const strange = await openPage(missing);
    // The page plays the best learned team that can play the one-searcher map instead: the shared one.
    assert.match(await strange.locator('#status').textContent(), /names pretrained:nowhere \(playing pretrained:shared instead\)/);
    await strange.close();
    const corrupt = await openPage(page.url().replace(/#s=.*/, '#s=@@broken'));
    assert.match(await corrupt.locator('#status').textContent(), /cannot read the shared link/);
    await corrupt.close();
    await again.click('#step');
    // The click is handled once the restored policies have loaded.
    await again.waitForFunction(() => document.querySelector('#stat-step').textContent === '1', null, { timeout: 30_000 });
    assert.match(await again.locator('#stat-head').textContent(), HEAD);
    await again.close();
  });

  await t.test('compare: two team policies on the same map and seed in lockstep', async () => {
    await page.selectOption('#coop-policy', 'nearest');
    await page.selectOption('#adv-policy', 'shadow');
    await page.check('#compare');
    await page.selectOption('#compare-policy', 'pretrained:case_iii');
    await page.fill('#speed', '3');
    await page.dispatchEvent('#speed', 'input');
    await page.click('#play');
    await page.waitForFunction(() => Number(document.querySelector('#stat-step').textContent) >= 3, null, { timeout: 30_000 });
    await page.click('#play');
    // Paused mid-episode: both boards are at the same step.
    const a = await page.locator('#stat-step').textContent();
    assert.equal(await page.locator('#stat-step-b').textContent(), a);
    assert.ok(await page.locator('#grid-b').isVisible());
    assert.match(await page.locator('#stat-head-b').textContent(), HEAD);
    await page.fill('#speed', '7');
    await page.dispatchEvent('#speed', 'input');
    await page.click('#play');
    await page.waitForFunction(() => /^A: .*; B: .*/.test(document.querySelector('#status').textContent), null, { timeout: 120_000 });
    const text = await page.locator('#status').textContent();
    // Each board ended on its own, and the status says how, as its stats show: the flow time,
    // or the step it ended at with targets missing.
    for (const [board, suffix] of [['A', ''], ['B', '-b']]) {
      const flow = await page.locator(`#stat-flow${suffix}`).textContent();
      const step = await page.locator(`#stat-step${suffix}`).textContent();
      const said = flow === '-' ? `${board}: ended at step ${step} with targets missing` : `${board}: flow time ${flow} steps`;
      assert.ok(text.includes(said), `${text} / ${said}`);
    }
    await page.screenshot({ path: join(SHOTS, '08-compare.png'), fullPage: true });
  });

  await page.close();
});

test('every pretrained policy plays a map it can play; the searchers find every target', async (t) => {
  const dir = join(ROOT, 'pretrained');
  const folders = readdirSync(dir).filter((n) => existsSync(join(dir, n, 'manifest.json'))).sort();
  const page = await openPage(baseUrl);
  // On Map A, case I's two-agent team is offered its own training map.
  assert.equal(await page.locator('#unfit-offers button[data-policy="pretrained:case_i"]').count(), 1);
  for (const folder of folders) {
    await t.test(folder, async () => {
      const manifest = JSON.parse(readFileSync(join(dir, folder, 'manifest.json'), 'utf8'));
      const value = `pretrained:${folder}`;
      await page.click('#load-map');
      await page.waitForFunction(() => /^map 20x20: 3 agent/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
      const offer = page.locator(`#unfit-offers button[data-policy="${value}"]`);
      const onOwnMap = (await offer.count()) > 0;
      if (onOwnMap) {
        await offer.click();
        assert.match(await page.locator('#status').textContent(), /the map .* was trained on: it plays the team/);
      } else {
        await page.selectOption('#coop-policy', value);
      }
      assert.equal(await page.locator('#coop-policy').inputValue(), value);
      await page.fill('#speed', '7');
      await page.dispatchEvent('#speed', 'input');
      await page.click('#play');
      await page.waitForFunction(() => /flow time|targets missing/.test(document.querySelector('#status').textContent), null, { timeout: 240_000 });
      const check = manifest.evaluation?.check;
      // The searchers (team memory, every case but III, which learns fixed targets, and the goal
      // searcher) finish on any map; a policy on its own training map finishes where its
      // manifest's short check did. The paper's observation mostly does not finish at all
      // (RESULTS.md), so those only play.
      const goal = manifest.format === 'adversar-goal-policy/1';
      const searcher = goal || (manifest.observation === 'memory' && manifest.case !== 'III');
      if (searcher || (onOwnMap && check && check.spread.max < check.cap)) {
        assert.match(await page.locator('#status').textContent(), /^every target found: flow time \d+ steps$/, folder);
      }
    });
  }
  await page.close();
});

test('the shared searcher plays any team a person draws: 1, 3 and 4 searchers against 0-2 adversaries', async (t) => {
  // A 14x14 room with a wall bar and two targets; the start digits are laid out left to right.
  const room = (starts) => {
    const rows = Array.from({ length: 14 }, (_, r) => Array.from({ length: 14 }, (_, c) => (r === 0 || c === 0 || r === 13 || c === 13 ? '#' : ' ')));
    for (let c = 3; c < 10; c += 1) rows[6][c] = '#';
    rows[2][11] = 'A';
    rows[10][4] = 'B';
    starts.forEach((_, i) => { rows[12][1 + i] = String(i + 1); });
    return rows.map((r) => r.join('')).join('\n') + '\n';
  };
  const teams = [
    ['1 searcher, no adversary', ['cooperative'], 'none'],
    ['3 searchers, its own learned adversary', ['cooperative', 'cooperative', 'adversary', 'cooperative'], 'pretrained:shared'],
    ['4 searchers, 2 shadowing adversaries', ['cooperative', 'cooperative', 'cooperative', 'adversary', 'cooperative', 'adversary'], 'shadow'],
  ];
  for (const [name, roles, adversary] of teams) {
    await t.test(name, async () => {
      // The link names the map-general team, which plays only its own three agents: the page
      // offers the best learned team that can play the drawn one instead, the shared searcher.
      const link = baseUrl.replace(/#.*$/, '') + '#s=' + Buffer.from(JSON.stringify({
        v: 1, map: room(roles), roles, coop: 'pretrained:general', adversary, seed: 3,
      })).toString('base64url');
      const page = await openPage(link);
      await page.waitForFunction(() => document.querySelector('#coop-policy').value === 'pretrained:shared', null, { timeout: 30_000 });
      assert.equal(await page.locator('#coop-policy option[value="pretrained:shared"]').isDisabled(), false);
      assert.equal(await page.locator('#coop-policy option[value="pretrained:general"]').isDisabled(), true);
      if (adversary !== 'none') await page.selectOption('#adv-policy', adversary);
      assert.match(await page.locator('#policy-info').textContent(), /one network for every searcher/);
      await page.fill('#speed', '7');
      await page.dispatchEvent('#speed', 'input');
      await page.click('#play');
      await page.waitForFunction(() => /flow time|targets missing/.test(document.querySelector('#status').textContent), null, { timeout: 240_000 });
      assert.match(await page.locator('#status').textContent(), /^every target found: flow time \d+ steps$/, name);
      await page.close();
    });
  }
});

test('communication within a radius: links, each searcher\'s copy, false entries, a bad radius named', async (t) => {
  const page = await openPage(baseUrl);
  await page.selectOption('#coop-policy', 'nearest');
  await page.selectOption('#adv-policy', 'falsifying');
  const stepTo = async (n) => page.evaluate(async (n) => {
    while (Number(document.querySelector('#stat-step').textContent) < n && !/flow time|missing/.test(document.querySelector('#status').textContent)) {
      document.querySelector('#step').click();
      await new Promise((r) => setTimeout(r, 0));
    }
  }, n);

  await t.test('a radius restarts the boards; agents in range are listed and each searcher\'s copy can be shown', async () => {
    await page.fill('#comm-radius', '3');
    await page.dispatchEvent('#comm-radius', 'change');
    assert.match(await page.locator('#status').textContent(), /^communication radius 3/);
    await stepTo(60);
    const links = await page.locator('#stat-links').textContent();
    assert.match(links, /^(nobody|\d-\d(, \d-\d)*)$/, links);
    const options = await page.locator('#knowledge-view option').evaluateAll((os) => os.map((o) => o.value));
    assert.equal(options[0], 'truth');
    assert.ok(options.length >= 2, `the Show select offers each searcher's copy: ${options}`);
    assert.equal(await page.locator('#knowledge-view').isDisabled(), false);
    assert.equal(await page.locator('#stat-copy').textContent(), 'the truth');
    // Some searcher's copy holds cells the falsifying shadow claimed; each copy's line says how many.
    let planted = 0;
    for (const value of options.slice(1)) {
      await page.selectOption('#knowledge-view', value);
      const line = await page.locator('#stat-copy').textContent();
      const m = line.match(/^(\d+) cells visited \((\d+) false\), (\d+) targets found \((\d+) false\)$/);
      assert.ok(m, line);
      assert.ok(Number(m[1]) > 0 && Number(m[2]) <= Number(m[1]), line);
      planted += Number(m[2]);
    }
    assert.ok(planted > 0, 'after 60 steps of a falsifying shadow some copy holds false cells');
    await page.screenshot({ path: join(SHOTS, '20-copy.png') });
  });

  await t.test('a bad radius is named in the status and the last one stays', async () => {
    await page.fill('#comm-radius', '-2');
    await page.dispatchEvent('#comm-radius', 'change');
    assert.match(await page.locator('#status').textContent(), /^communication radius: "-2" is not a whole number of cells/);
    assert.equal(await page.locator('#status').getAttribute('class'), 'status error');
    assert.equal(await page.locator('#comm-radius').inputValue(), '3');
  });

  await t.test('the share link carries the radius', async () => {
    await page.click('#share');
    const again = await openPage(page.url());
    assert.equal(await again.locator('#comm-radius').inputValue(), '3');
    assert.equal(await again.locator('#adv-policy').inputValue(), 'falsifying');
    await again.close();
  });

  await t.test('an empty radius is unlimited again', async () => {
    await page.fill('#comm-radius', '');
    await page.dispatchEvent('#comm-radius', 'change');
    await stepTo(2);
    assert.equal(await page.locator('#stat-links').textContent(), 'everyone (unlimited)');
  });
  await page.close();
});

/**
 * Where a control of `page` does not show the page's state, each as `id: shows X, state says Y`:
 * the state is the page's own module (the same URL imports the same instance), and the policy
 * selects must offer and disable exactly what the catalogue store says.
 */
function disagreements(page) {
  return page.evaluate(async () => {
    const { state, SPEEDS } = await import(new URL('state.js', location.href).href);
    const { policyOptions } = await import(new URL('catalogue.js', location.href).href);
    const { choice, fields, training, evaluation } = state;
    const el = (id) => document.getElementById(id);
    const wanted = {
      'coop-policy': ['value', choice.cooperative], 'adv-policy': ['value', choice.adversary], 'compare-policy': ['value', choice.compare],
      compare: ['checked', choice.comparing], seed: ['value', String(fields.seed ?? choice.seed)], cap: ['value', String(fields.cap ?? choice.cap)],
      'comm-radius': ['value', String(fields.radius ?? choice.radius ?? '')], speed: ['value', String(choice.speed)],
      'speed-label': ['textContent', SPEEDS[choice.speed] === Infinity ? 'max' : `${SPEEDS[choice.speed]} steps/s`],
      trails: ['checked', choice.trails], heatmap: ['checked', choice.heatmap], 'knowledge-view': ['value', choice.view],
      rows: ['value', fields.rows], cols: ['value', fields.cols], 'import-text': ['value', fields.importText], 'map-select': ['value', choice.map],
      'train-goal': ['value', training.settings.goal], 'train-observation': ['value', training.settings.observation],
      'train-steps': ['value', training.settings.steps], 'eval-n': ['value', evaluation.episodes],
      play: ['textContent', state.session.playing ? 'Pause' : 'Play'], status: ['textContent', state.status.text],
    };
    for (const radio of document.querySelectorAll('input[name="tool"]')) wanted[radio.id] = ['checked', radio.value === choice.tool];
    const out = Object.entries(wanted).filter(([id, [prop, value]]) => el(id)[prop] !== value)
      .map(([id, [prop, value]]) => `${id}: shows ${prop} ${JSON.stringify(el(id)[prop])}, state says ${JSON.stringify(value)}`);
    for (const [id, side] of [['coop-policy', 'cooperative'], ['adv-policy', 'adversary'], ['compare-policy', 'cooperative']]) {
      const shown = [...el(id).options].map((o) => `${o.value}${o.disabled ? ' (disabled)' : ''}`).join(', ');
      const store = policyOptions(side).map((o) => `${o.value}${o.disabled ? ' (disabled)' : ''}`).join(', ');
      if (shown !== store) out.push(`${id}: offers ${shown}, the catalogue says ${store}`);
    }
    return out;
  });
}

test('one render path: what a person sets goes into state and shows; an action and a share link redraw every control from state', async (t) => {
  const page = await openPage(baseUrl);
  const stateOf = () => page.evaluate(async () => {
    const { state } = await import(new URL('state.js', location.href).href);
    return JSON.parse(JSON.stringify({ choice: state.choice, fields: state.fields, settings: state.training.settings, episodes: state.evaluation.episodes }));
  });
  assert.deepEqual(await disagreements(page), [], 'as opened');

  await t.test('every control a person changes is in state, and the page shows the state', async () => {
    await page.selectOption('#coop-policy', 'frontier');
    await page.selectOption('#adv-policy', 'random');
    await page.check('#compare');
    await page.selectOption('#compare-policy', 'nearest');
    await page.check('#tool-target');
    await page.uncheck('#trails');
    await page.check('#heatmap');
    // A field commits when a person leaves it.
    for (const [id, text] of [['#seed', '42'], ['#cap', '321'], ['#comm-radius', '4']]) {
      await page.fill(id, text);
      await page.press(id, 'Tab');
    }
    await page.fill('#speed', '5');
    await page.dispatchEvent('#speed', 'input');
    await page.selectOption('#train-goal', 'fixed');
    await page.selectOption('#train-observation', 'local');
    for (const [id, text] of [['#train-steps', '1234'], ['#eval-n', '7'], ['#rows', '15'], ['#cols', '16'], ['#import-text', '#####\n#1 A#\n#####\n']]) {
      await page.fill(id, text);
    }
    const { choice, fields, settings, episodes } = await stateOf();
    assert.deepEqual(
      [choice.cooperative, choice.adversary, choice.comparing, choice.compare, choice.tool, choice.trails, choice.heatmap],
      ['frontier', 'random', true, 'nearest', 'target', false, true]);
    assert.deepEqual([choice.seed, choice.cap, choice.capSet, choice.radius, choice.speed], [42, 321, true, 4, 5]);
    assert.deepEqual(fields, { rows: '15', cols: '16', importText: '#####\n#1 A#\n#####\n', seed: null, cap: null, radius: null });
    assert.deepEqual([settings, episodes], [{ goal: 'fixed', observation: 'local', steps: '1234' }, '7']);
    assert.deepEqual(await disagreements(page), []);
    // A radius the state refuses leaves the field showing the one it keeps.
    await page.fill('#comm-radius', '-1');
    await page.press('#comm-radius', 'Tab');
    assert.equal((await stateOf()).choice.radius, 4);
    assert.equal(await page.locator('#comm-radius').inputValue(), '4');
    assert.deepEqual(await disagreements(page), []);
  });

  await t.test('an action redraws what it changed: a loaded map resets the size fields and re-judges the policies', async () => {
    await page.click('#load-map');
    await page.waitForFunction(() => /^map 20x20: 3 agent/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    assert.deepEqual([(await stateOf()).fields.rows, await page.locator('#rows').inputValue()], ['20', '20']);
    assert.deepEqual(await disagreements(page), []);
    // A click plays a step: the stats and the Play button show the session.
    await page.click('#step');
    assert.equal(await page.locator('#stat-step').textContent(), '1');
    assert.deepEqual(await disagreements(page), []);
  });

  await t.test('a share link restores what it carries, and every control shows the restored state', async () => {
    await page.click('#share');
    const again = await openPage(page.url());
    const restored = await again.evaluate(async () => (await import(new URL('state.js', location.href).href)).state.choice);
    assert.deepEqual(
      [restored.cooperative, restored.adversary, restored.comparing, restored.compare, restored.seed, restored.radius],
      ['frontier', 'random', true, 'nearest', 42, 4]);
    assert.deepEqual(await disagreements(again), []);
    assert.equal(await again.locator('#comm-radius').inputValue(), '4');
    assert.ok(await again.locator('#compare').isChecked());
    await again.close();
  });
  await page.close();
});

/** The drawn map's rows as text, from the page's own state module (the same URL imports the same instance). */
const gridOf = (page) => page.evaluate(async () => {
  const { state } = await import(new URL('state.js', location.href).href);
  return state.editor.grid.map((row) => row.join(''));
});

/** The status line, and whether it says an error. */
async function statusOf(page) {
  return { text: await page.locator('#status').textContent(), error: (await page.locator('#status').getAttribute('class')) === 'status error' };
}

/** A browser of its own for pages at another screen size, watched for errors like the others. */
async function screenPage(viewport, extra = {}) {
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM, headless: true, args: CHROMIUM_ARGS });
  const ctx = await browser.newContext({ viewport, ...extra });
  const page = await ctx.newPage();
  page.on('console', (msg) => { if (msg.type() === 'error') consoleErrors.push(`${viewport.width}x${viewport.height}: ${msg.text()}`); });
  page.on('pageerror', (err) => consoleErrors.push(`${viewport.width}x${viewport.height}: ${err.message}`));
  await page.goto(baseUrl);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  return { page, close: () => browser.close() };
}

/** The centre of grid cell (row, col) of a board of `cols` columns, in the viewport, once the board is in view. */
async function cellCentre(page, row, col, cols) {
  await page.locator('#grid').scrollIntoViewIfNeeded();
  const box = await page.locator('#grid').boundingBox();
  const s = box.width / cols;
  return { x: box.x + (col + 0.5) * s, y: box.y + (row + 0.5) * s };
}

test('a phone: the board fits the width, the tools and Play come before training, touch draws and moves', async () => {
  const { page, close } = await screenPage({ width: 390, height: 844 }, { hasTouch: true, isMobile: true, deviceScaleFactor: 2 });
  try {
    assert.ok(await page.evaluate(() => document.documentElement.scrollWidth <= innerWidth), 'the page is no wider than the phone');
    const grid = await page.locator('#grid').boundingBox();
    assert.ok(grid.x >= 0 && grid.x + grid.width <= 390, `the board spans ${grid.x} to ${grid.x + grid.width}`);
    const train = await page.locator('#train-panel').boundingBox();
    for (const id of ['#tool-wall', '#tool-erase', '#tool-coop', '#tool-adv', '#tool-target', '#tool-move', '#play']) {
      const box = await page.locator(id).boundingBox();
      assert.ok(box.x >= 0 && box.x + box.width <= 390, `${id} is off the side of the screen`);
      assert.ok(box.y + box.height < train.y, `${id} at ${box.y} comes after the Train panel at ${train.y}`);
    }
    await page.screenshot({ path: join(SHOTS, '30-phone.png'), fullPage: true });

    // A tap with the wall tool draws a wall on an empty board.
    await page.tap('#clear');
    assert.equal((await gridOf(page))[5][5], ' ');
    await page.tap('#tool-wall');
    const wall = await cellCentre(page, 5, 5, 20);
    await page.touchscreen.tap(wall.x, wall.y);
    assert.equal((await gridOf(page))[5][5], '#', 'a tap draws a wall');
    // A target placed by a tap moves where a finger drags it.
    await page.tap('#tool-target');
    const from = await cellCentre(page, 8, 4, 20);
    await page.touchscreen.tap(from.x, from.y);
    assert.equal((await gridOf(page))[8][4], 'A');
    await page.tap('#tool-move');
    const to = await cellCentre(page, 8, 12, 20);
    const cdp = await page.context().newCDPSession(page);
    const touch = (type, { x, y }) => cdp.send('Input.dispatchTouchEvent', { type, touchPoints: type === 'touchEnd' ? [] : [{ x, y }] });
    await touch('touchStart', from);
    for (let k = 1; k <= 8; k += 1) await touch('touchMove', { x: from.x + ((to.x - from.x) * k) / 8, y: from.y });
    await touch('touchEnd', to);
    const moved = await gridOf(page);
    assert.deepEqual([moved[8][4], moved[8][12]], [' ', 'A'], 'the finger moved the target');
    assert.ok(await page.evaluate(() => document.documentElement.scrollWidth <= innerWidth), 'still no wider than the phone');
  } finally {
    await close();
  }
});

test('a tablet: compare puts the two boards side by side', async () => {
  const { page, close } = await screenPage({ width: 1024, height: 768 });
  try {
    await page.check('#compare');
    const [a, b] = [await page.locator('#grid').boundingBox(), await page.locator('#grid-b').boundingBox()];
    assert.ok(Math.abs(a.y - b.y) < 2, `board A at y ${a.y}, board B at y ${b.y}: not side by side`);
    assert.ok(b.x >= a.x + a.width && b.x + b.width <= 1024, `board A ${a.x}+${a.width}, board B ${b.x}+${b.width}`);
    await page.screenshot({ path: join(SHOTS, '31-tablet-compare.png') });
  } finally {
    await close();
  }
});

test('the page as an instrument: every field says what it refused and keeps what was there', async (t) => {
  const page = await openPage(baseUrl);
  const maxCap = await page.evaluate(async () => (await import(new URL('state.js', location.href).href)).state.rules.maxEpisodeLength);

  await t.test('undo and redo: buttons and keys, a dragged stroke as one edit', async () => {
    assert.equal(await page.locator('#undo').isDisabled(), true, 'nothing to undo on a fresh page');
    await page.click('#clear');
    const empty = await gridOf(page);
    await page.check('#tool-wall');
    await dragCells(page, [3, 3], [3, 9], 20);
    const drawn = await gridOf(page);
    assert.equal(drawn[3].slice(3, 10), '#######');
    await page.click('#undo');
    assert.deepEqual(await gridOf(page), empty, 'one undo takes the whole stroke back');
    assert.match((await statusOf(page)).text, /^undone: 1 problem\(s\) in the map: the map has no agent start/);
    await page.click('#redo');
    assert.deepEqual(await gridOf(page), drawn);
    assert.equal(await page.locator('#redo').isDisabled(), true);
    await page.locator('#grid').focus().catch(() => {});
    await page.click('body', { position: { x: 5, y: 5 } });
    await page.keyboard.press('Control+z');
    assert.deepEqual(await gridOf(page), empty, 'Ctrl+Z');
    await page.keyboard.press('Control+Shift+Z');
    assert.deepEqual(await gridOf(page), drawn, 'Ctrl+Shift+Z');
    await page.keyboard.press('Control+z');
    await page.keyboard.press('Control+y');
    assert.deepEqual(await gridOf(page), drawn, 'Ctrl+Y');
    // Undo reaches back past the Clear to the map the page opened with.
    await page.click('#undo');
    await page.click('#undo');
    assert.match((await statusOf(page)).text, /^undone: map 20x20: 3 agent\(s\), 2 target\(s\)$/);
    await page.click('#redo');
    assert.deepEqual(await gridOf(page), empty);
    assert.deepEqual(await disagreements(page), []);
  });

  await t.test('importing a file that is no map leaves the map as it was', async () => {
    const before = await gridOf(page);
    await page.setInputFiles('#import-file', { name: 'photo.png', mimeType: 'image/png', buffer: Buffer.from([0x89, 0x50, 0x4e, 0x47, 0, 0, 0x1a, 0xff, 0xfe]) });
    await page.waitForFunction(() => /photo\.png/.test(document.querySelector('#status').textContent));
    let status = await statusOf(page);
    assert.match(status.text, /^cannot import photo\.png: this is not a map text file: it holds binary data .*; the map stays as it was$/);
    assert.ok(status.error);
    assert.deepEqual(await gridOf(page), before);
    const huge = Array.from({ length: 200 }, (_, r) => (r === 0 || r === 199 ? '#'.repeat(200) : `#1${' '.repeat(196)}A#`)).join('\n');
    await page.setInputFiles('#import-file', { name: 'huge.txt', mimeType: 'text/plain', buffer: Buffer.from(huge) });
    await page.waitForFunction(() => /huge\.txt/.test(document.querySelector('#status').textContent));
    status = await statusOf(page);
    assert.match(status.text, /^cannot import huge\.txt: the map is 200x200, larger than the 64x64 the page can draw; the map stays as it was$/);
    assert.deepEqual(await gridOf(page), before);
    await page.fill('#import-text', '{ "map_inline": 3');
    await page.click('#import-apply');
    assert.match((await statusOf(page)).text, /^cannot import the pasted text: the scenario does not read: .*; the map stays as it was$/);
    assert.deepEqual(await gridOf(page), before);
  });

  await t.test('resize says what it refuses and the map stays', async () => {
    await page.click('#load-map');
    await page.waitForFunction(() => /^map 20x20: 3 agent/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    const before = await gridOf(page);
    for (const [rows, cols, said] of [['0', '0', 'Rows: "0"'], ['1000', '1000', 'Rows: "1000"'], ['2', '70', 'Rows: "2"'], ['20', '70', 'Cols: "70"']]) {
      await page.fill('#rows', rows);
      await page.fill('#cols', cols);
      await page.click('#resize');
      const status = await statusOf(page);
      assert.ok(status.error, status.text);
      assert.equal(status.text, `${said} is not a whole number from 3 to 64 (a map is 3x3 to 64x64); the map stays 20x20`);
      assert.deepEqual(await gridOf(page), before);
      assert.deepEqual([await page.locator('#rows').inputValue(), await page.locator('#cols').inputValue()], ['20', '20']);
    }
  });

  await t.test('the Cap field shows the cap that plays, and refuses a cap out of range', async () => {
    // At load the cap follows the map's size, and the field shows the one the first episode plays.
    const shown = Number(await page.locator('#cap').inputValue());
    assert.ok(shown >= 500, String(shown));
    await page.selectOption('#coop-policy', 'nearest');
    await page.click('#step');
    const used = () => page.evaluate(async () => (await import(new URL('state.js', location.href).href)).state.session.boards[0].sim.episodeLength);
    assert.equal(await used(), shown, 'the first episode plays the cap the field shows');
    for (const bad of ['-5', '0', String(maxCap + 1), '2.5']) {
      await page.fill('#cap', bad);
      await page.press('#cap', 'Tab');
      const status = await statusOf(page);
      assert.equal(status.text, `Cap: "${bad}" is not a whole number of steps from 1 to ${maxCap}; the cap stays ${shown}`);
      assert.ok(status.error);
      assert.equal(await page.locator('#cap').inputValue(), String(shown));
    }
    await page.fill('#cap', '321');
    await page.press('#cap', 'Tab');
    await page.click('#step');
    assert.equal(await used(), 321);
    // Emptied, it follows the map again.
    await page.fill('#cap', '');
    await page.press('#cap', 'Tab');
    assert.equal(await page.locator('#cap').inputValue(), String(shown));
    assert.match((await statusOf(page)).text, new RegExp(`^Cap: ${shown} steps, from the map's size`));
    assert.deepEqual(await disagreements(page), []);
  });

  await t.test('the seed refuses what it would wrap', async () => {
    await page.fill('#seed', '9');
    await page.press('#seed', 'Tab');
    for (const bad of ['-1', '99999999999', '4294967296', '1.5']) {
      await page.fill('#seed', bad);
      await page.press('#seed', 'Tab');
      const status = await statusOf(page);
      assert.equal(status.text, `Seed: "${bad}" is not a whole number from 0 to 4294967295; the seed stays 9`);
      assert.ok(status.error);
      assert.equal(await page.locator('#seed').inputValue(), '9');
    }
    await page.fill('#seed', '4294967295');
    await page.press('#seed', 'Tab');
    assert.equal(await page.locator('#stat-seed').textContent(), '4294967295');
  });

  await t.test('the share link carries the cap, the speed and the overlays', async () => {
    await page.fill('#cap', '432');
    await page.press('#cap', 'Tab');
    await page.fill('#speed', '5');
    await page.dispatchEvent('#speed', 'input');
    await page.uncheck('#trails');
    await page.check('#heatmap');
    await page.click('#share');
    const again = await openPage(page.url());
    assert.equal(await again.locator('#cap').inputValue(), '432');
    assert.equal(await again.locator('#speed').inputValue(), '5');
    assert.equal(await again.locator('#trails').isChecked(), false);
    assert.equal(await again.locator('#heatmap').isChecked(), true);
    assert.equal(await again.locator('#seed').inputValue(), '4294967295');
    assert.deepEqual(await disagreements(again), []);
    await again.close();
  });

  await t.test('a broken share link says why in plain words', async () => {
    const base = page.url().replace(/#.*$/, '');
    const link = (value) => `${base}#s=${Buffer.from(JSON.stringify(value)).toString('base64url')}`;
    const square = (n) => `${Array.from({ length: n }, (_, r) => (r === 0 || r === n - 1 ? '#'.repeat(n) : `#1${' '.repeat(n - 4)}A#`)).join('\n')}\n`;
    const cases = [
      [`${base}#s=abcde`, /^cannot read the shared link: it was cut short or changed, so it does not decode; showing the default map instead$/],
      [`${base}#s=${Buffer.from('{"v":1,"map":').toString('base64url')}`, /^cannot read the shared link: it was cut short or changed, so it does not hold a scenario; showing the default map instead$/],
      [link({ v: 1, seed: 3 }), /^cannot read the shared link: it carries no map; showing the default map instead$/],
      [link({ v: 1, map: square(200), roles: ['cooperative'] }), /^cannot read the shared link: the map is 200x200, larger than the 64x64 the page can draw; showing the default map instead$/],
      [link({ v: 1, map: '#####\n#1 A#\n#####\n', roles: ['cooperative'], seed: -1, cap: 0, speed: 9 }),
        /^the shared link holds Seed: "-1" is not a whole number from 0 to 4294967295 \(playing 7 instead\); Cap: "0" .*; Speed: "9" is not a whole number from 0 to 7 \(playing the default speed instead\)$/],
    ];
    for (const [url, said] of cases) {
      const opened = await openPage(url);
      const text = await opened.locator('#status').textContent();
      assert.match(text, said, url);
      assert.doesNotMatch(text, /Cannot read properties|atob|undefined|JSON/, text);
      await opened.close();
    }
  });

  await t.test('the help dialog opens at its top, with its keys styled', async () => {
    await page.setViewportSize({ width: 900, height: 420 });
    await page.click('#help-open');
    const dialog = page.locator('#help');
    await dialog.waitFor();
    assert.ok(await dialog.evaluate((d) => d.scrollHeight > d.clientHeight), 'the dialog is taller than the screen here');
    assert.equal(await dialog.evaluate((d) => d.scrollTop), 0);
    assert.ok(await page.locator('#help h2').isVisible());
    const kbd = await page.locator('#help kbd').first().evaluate((k) => {
      const s = getComputedStyle(k);
      return { border: s.borderTopStyle, width: s.borderTopWidth, font: s.fontFamily };
    });
    assert.equal(kbd.border, 'solid');
    assert.notEqual(kbd.width, '0px');
    assert.match(kbd.font, /mono/);
    await page.keyboard.press('Escape');
    assert.equal(await dialog.isVisible(), false);
    await page.setViewportSize({ width: 1400, height: 900 });
  });

  await t.test('choosing a policy, or trained teams that cannot play the map, never moves Play', async () => {
    await page.click('#load-map');
    await page.waitForFunction(() => /^map 20x20: 3 agent/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    const where = async () => page.locator('#play').boundingBox();
    await page.selectOption('#coop-policy', 'nearest');
    const first = await where();
    assert.ok(await page.locator('#unfit-offers li').count() > 0, 'map A has teams that cannot play it');
    for (const value of ['pretrained:general', 'pretrained:case_iv', 'frontier']) {
      await page.selectOption('#coop-policy', value);
      assert.deepEqual(await where(), first, value);
    }
    await page.selectOption('#adv-policy', 'pretrained:case_iv');
    assert.deepEqual(await where(), first, 'a learned adversary');
  });
  await page.close();
});

/** The text of stat `id` (`#stat-step`, `#stat-flow`, ...). */
const stat = async (page, id) => page.locator(`#stat-${id}`).textContent();

/** Sets the speed slider to position `n` as a person drags it. */
async function setSpeed(page, n) {
  await page.fill('#speed', String(n));
  await page.dispatchEvent('#speed', 'input');
}

/** Clicks `selector` and saves the download it starts under SHOTS as `name`; resolves with the path. */
async function downloadOf(page, selector, name, timeout = 120_000) {
  const [file] = await Promise.all([page.waitForEvent('download', { timeout }), page.click(selector)]);
  const path = join(SHOTS, name);
  await file.saveAs(path);
  return path;
}

/** `adversar replay --quiet FILE`'s flow time ('-' when not every target was found); throws when it does not replay. */
function cliReplay(path) {
  const out = execFileSync(BIN, ['replay', '--quiet', path], { encoding: 'utf8' });
  const m = out.match(/flow time (\d+), as recorded/);
  assert.ok(m || /not every target found, as recorded/.test(out), out);
  return m ? m[1] : '-';
}

const ended = /flow time|targets missing|recording ends/;

test('record and replay: the timeline scrubs back and forth, the episode exports, replays in the CLI, imports back, and films as GIF and WebM', async (t) => {
  const page = await openPage(baseUrl);
  await page.selectOption('#coop-policy', 'frontier');
  await page.selectOption('#adv-policy', 'shadow');
  await setSpeed(page, 7);
  await page.click('#play');
  await page.waitForFunction((re) => new RegExp(re).test(document.querySelector('#status').textContent), ended.source, { timeout: 60_000 });
  const flow = await stat(page, 'flow');
  const last = Number(await stat(page, 'step'));
  assert.match(flow, /^\d+$/, 'frontier finds both targets on Map A');
  assert.equal(String(last), flow);
  let exported;

  await t.test('the slider and Step back scrub the episode; the stats and the team board follow; stepping on reaches the same flow time', async () => {
    await page.fill('#timeline', '10');
    await page.dispatchEvent('#timeline', 'input');
    assert.equal(await stat(page, 'step'), '10');
    assert.equal(await stat(page, 'flow'), '-');
    assert.equal(await page.locator('#timeline-label').textContent(), `step 10 of ${last}`);
    assert.equal(await page.locator('#target-A td').nth(1).textContent(), 'missing', 'no target is found at step 10');
    await page.click('#step-back');
    assert.equal(await stat(page, 'step'), '9');
    await page.keyboard.press('b');
    assert.equal(await stat(page, 'step'), '8');
    await page.click('#step');
    assert.equal(await stat(page, 'step'), '9');
    await page.screenshot({ path: join(SHOTS, '40-scrubbed.png') });
    await page.click('#play');
    await page.waitForFunction((re) => new RegExp(re).test(document.querySelector('#status').textContent), ended.source, { timeout: 60_000 });
    assert.equal(await stat(page, 'flow'), flow, 'the replayed steps and the policies on from there give the same flow time');
    assert.equal(await stat(page, 'step'), String(last));
  });

  await t.test('the episode exports as a trajectory file that adversar replay checks, with the same flow time', async () => {
    // Scrubbed back, the export is still the whole episode.
    await page.fill('#timeline', '5');
    await page.dispatchEvent('#timeline', 'input');
    exported = await downloadOf(page, '#export-trajectory', 'episode.json');
    assert.equal(JSON.parse(readFileSync(exported, 'utf8')).format, 'adversar-trajectory/1');
    assert.equal(cliReplay(exported), flow);
    assert.equal(await stat(page, 'step'), '5', 'the export leaves the timeline where it was');
  });

  await t.test('the exported file imports back and plays to the same flow time', async () => {
    await page.setInputFiles('#import-trajectory', exported);
    await page.waitForFunction(() => /^imported episode\.json/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    assert.equal(await stat(page, 'step'), '0');
    assert.match(await page.locator('#timeline-label').textContent(), new RegExp(`^step 0 of ${last} \\(imported\\)`));
    await page.click('#play');
    await page.waitForFunction((re) => new RegExp(re).test(document.querySelector('#status').textContent), ended.source, { timeout: 60_000 });
    assert.equal(await stat(page, 'flow'), flow);
  });

  await t.test('a corrupt file is refused with the reason, and the board stays', async () => {
    await page.fill('#timeline', '7');
    await page.dispatchEvent('#timeline', 'input');
    const file = JSON.parse(readFileSync(exported, 'utf8'));
    // Step 3's recorded positions no longer follow from its actions.
    file.positions[3] = file.positions[3].map(([r, c]) => [r + 5, c + 5]);
    const cases = [
      ['broken.json', Buffer.from(JSON.stringify(file)), /^cannot import broken\.json: .+; the board stays as it was$/],
      ['garbage.json', Buffer.from('{"format": "adversar-trajectory/1", "scenario": 3'), /^cannot import garbage\.json: .+; the board stays as it was$/],
    ];
    for (const [name, buffer, message] of cases) {
      await page.setInputFiles('#import-trajectory', { name, mimeType: 'application/json', buffer });
      await page.waitForFunction((n) => document.querySelector('#status').textContent.includes(n), name, { timeout: 30_000 });
      assert.match(await page.locator('#status').textContent(), message);
      assert.equal(await page.locator('#status').getAttribute('class'), 'status error');
      assert.equal(await stat(page, 'step'), '7', `${name}: the board stays`);
      assert.match(await page.locator('#timeline-label').textContent(), /\(imported\)$/);
    }
  });

  await t.test('the episode exports as an animated GIF and as WebM at the chosen speed', async () => {
    await setSpeed(page, 5);
    const gif = readFileSync(await downloadOf(page, '#export-gif', 'episode.gif'));
    assert.equal(gif.subarray(0, 6).toString('latin1'), 'GIF89a');
    // Each frame has its graphic control extension (0x21 0xF9 0x04).
    let frames = 0;
    for (let i = 0; i + 2 < gif.length; i++) if (gif[i] === 0x21 && gif[i + 1] === 0xf9 && gif[i + 2] === 0x04) frames++;
    assert.ok(frames > 1, `${frames} frames`);
    const webm = readFileSync(await downloadOf(page, '#export-webm', 'episode.webm'));
    assert.ok(webm.length > 0);
    assert.deepEqual([...webm.subarray(0, 4)], [0x1a, 0x45, 0xdf, 0xa3], 'the WebM (EBML) magic bytes');
    assert.match(await page.locator('#status').textContent(), /^exported the episode .* as WebM/);
  });
  await page.close();
});

test('in compare mode the timeline drives both boards', async () => {
  const page = await openPage(baseUrl);
  await page.selectOption('#coop-policy', 'frontier');
  await page.selectOption('#adv-policy', 'shadow');
  await page.check('#compare');
  await page.selectOption('#compare-policy', 'nearest');
  await setSpeed(page, 7);
  await page.click('#play');
  await page.waitForFunction(() => /^A: .*; B: .*/.test(document.querySelector('#status').textContent), null, { timeout: 60_000 });
  const flows = [await stat(page, 'flow'), await stat(page, 'flow-b')];
  await page.fill('#timeline', '6');
  await page.dispatchEvent('#timeline', 'input');
  assert.deepEqual([await stat(page, 'step'), await stat(page, 'step-b')], ['6', '6']);
  await page.click('#step-back');
  assert.deepEqual([await stat(page, 'step'), await stat(page, 'step-b')], ['5', '5']);
  await page.click('#play');
  await page.waitForFunction(() => /^A: .*; B: .*/.test(document.querySelector('#status').textContent), null, { timeout: 60_000 });
  assert.deepEqual([await stat(page, 'flow'), await stat(page, 'flow-b')], flows, 'both boards replay to their flow times');
  await page.close();
});

test('the policy inspector: a learned team\'s action and head probabilities as arrows, its window; a planner said so', async (t) => {
  const page = await openPage(baseUrl);
  await page.selectOption('#coop-policy', 'pretrained:general');
  await page.selectOption('#adv-policy', 'shadow');
  await page.selectOption('#inspect-agent', '0');
  await page.click('#step');
  await page.waitForFunction(() => document.querySelector('#stat-step').textContent === '1', null, { timeout: 60_000 });

  await t.test('the learned searcher: four probabilities summing to 1, head probabilities, its observation window', async () => {
    const inspector = page.locator('#inspector');
    const probs = (await inspector.getAttribute('data-probs')).split(',').map(Number);
    assert.equal(probs.length, 4, 'up, down, left, right on Map A');
    assert.ok(Math.abs(probs.reduce((s, p) => s + p, 0) - 1) < 0.02, probs.join());
    assert.equal(await inspector.getAttribute('data-kind'), 'learned');
    const text = await inspector.textContent();
    assert.match(text, /action probabilities: up [\d.]+, down [\d.]+, left [\d.]+, right [\d.]+ \(sum 1\.00\)/);
    assert.match(text, /head selector: minimum [\d.]+, covering [\d.]+, burrowing [\d.]+/);
    const window = (await inspector.getAttribute('data-window')).split(',').map(Number);
    assert.equal(window.length, 4);
    assert.match(text, /observation window: rows \d+-\d+, columns \d+-\d+/);
    const drawn = await page.evaluate(async () => {
      const { state } = await import(new URL('state.js', location.href).href);
      return state.session.boards[0].inspection;
    });
    assert.deepEqual(drawn.window, window, 'the board draws the window the text reports');
    await page.screenshot({ path: join(SHOTS, '41-inspector.png') });
  });

  await t.test('scrubbed back, it inspects the replayed step', async () => {
    await page.click('#step');
    await page.click('#step-back');
    assert.equal(await stat(page, 'step'), '1');
    assert.match(await page.locator('#inspector').textContent(), /step 1\n/);
    assert.equal(await page.locator('#inspector').getAttribute('data-kind'), 'learned');
  });

  await t.test('a planner draws from no probabilities: the inspector says so', async () => {
    await page.selectOption('#coop-policy', 'nearest');
    await page.click('#step');
    await page.waitForFunction(() => document.querySelector('#stat-step').textContent === '1', null, { timeout: 60_000 });
    assert.equal(await page.locator('#inspector').getAttribute('data-kind'), 'planner');
    assert.match(await page.locator('#inspector').textContent(), /a planner/);
  });
  await page.close();
});

test('a person plays an agent: the board waits for each move; "you are the adversary" is scored against the policy\'s own adversary', async (t) => {
  const page = await openPage(baseUrl);
  await page.selectOption('#coop-policy', 'nearest');
  await page.selectOption('#adv-policy', 'shadow');
  await page.fill('#cap', '12');
  await page.dispatchEvent('#cap', 'change');

  await t.test('take over the adversary (agent 3): one step per key, none without', async () => {
    await page.selectOption('#human-agent', '2');
    await page.click('#play');
    await page.waitForSelector('body[data-waiting="true"]', { timeout: 30_000 });
    await page.waitForTimeout(300);
    assert.equal(await stat(page, 'step'), '0', 'the board waits for the move');
    const scrolled = await page.evaluate(() => window.scrollY);
    await page.keyboard.press('ArrowLeft');
    assert.equal(await stat(page, 'step'), '1');
    await page.keyboard.press('w');
    assert.equal(await stat(page, 'step'), '2');
    await page.waitForTimeout(300);
    assert.equal(await stat(page, 'step'), '2', 'no move, no step');
    assert.equal(await page.evaluate(() => window.scrollY), scrolled, 'the arrow keys do not scroll the page');
    // A click on a neighbouring cell is a move too.
    const [r, c] = await page.evaluate(async () => {
      const { state } = await import(new URL('state.js', location.href).href);
      return state.session.boards[0].frame.positions[2];
    });
    await clickCell(page, r, c + 3, 20);
    assert.match(await page.locator('#status').textContent(), /^click a cell next to agent 3/);
    assert.equal(await stat(page, 'step'), '2', 'a cell that is no neighbour is no move, and the map is not edited');
    await clickCell(page, r, c - 1, 20);
    assert.equal(await stat(page, 'step'), '3', 'clicking a neighbouring cell moves there');
    // A key while typing in a field moves nothing.
    await page.focus('#import-text');
    await page.keyboard.press('ArrowUp');
    assert.equal(await stat(page, 'step'), '3');
  });

  await t.test('"you are the adversary" ends with the comparison line, and the episode exports like any other', async () => {
    await page.selectOption('#coop-policy', 'pretrained:general');
    await page.click('#you-adversary');
    await page.click('#play');
    await page.waitForSelector('body[data-waiting="true"]', { timeout: 60_000 });
    for (let k = 0; k < 20 && !(await page.locator('#human-result').textContent()); k++) await page.keyboard.press(k % 2 ? 'ArrowRight' : 'ArrowUp');
    const line = await page.locator('#human-result').textContent();
    assert.match(line, /^you as the adversary: (flow time \d+ steps|ended at step 12 with targets missing); the policy's own adversary on seed 7: (flow time \d+ steps|ended at step \d+ with targets missing)$/);
    assert.equal(await stat(page, 'step'), '12', 'the cap of 12 ends it');
    await page.screenshot({ path: join(SHOTS, '42-you-are-the-adversary.png') });
    const path = await downloadOf(page, '#export-trajectory', 'human.json');
    assert.equal(cliReplay(path), await stat(page, 'flow'));
  });
  await page.close();
});

test('the wasm bundle (the relaxed-SIMD build alone) and the policy weights the page fetched came gzip-encoded', () => {
  // The page became ready, so the browser decoded and compiled the gzip bundle it was sent:
  // Chromium runs relaxed SIMD, so that build alone (web/wasm.js's probe), not both.
  assert.equal(encodings.get('/pkg/adversar_wasm_relaxed_bg.wasm'), 'gzip');
  assert.ok(!encodings.has('/pkg/adversar_wasm_bg.wasm'), 'the 128-bit build was fetched as well');
  const weights = [...encodings].filter(([path]) => path.endsWith('/policy.safetensors'));
  assert.ok(weights.length > 0, 'the earlier tests fetched policy weights');
  for (const [path, encoding] of weights) assert.equal(encoding, 'gzip', path);
});

test('no console errors and nothing loaded from outside localhost', () => {
  assert.deepEqual(consoleErrors, [], 'no console errors');
  assert.deepEqual(foreignRequests, [], 'requests outside the served page');
});

test("the page's evaluation is the CLI's: the same map, roles, policies, seed and cap give adversar eval --json's numbers", async (t) => {
  const page = await openPage(baseUrl);
  // The page opens on Map A: three start digits, the third the adversary.
  assert.match(await page.locator('#status').textContent(), /^map 20x20: 3 agent\(s\)/);
  await page.selectOption('#coop-policy', 'pretrained:general');
  await page.selectOption('#adv-policy', 'shadow');
  for (const [id, value] of [['#seed', '31'], ['#cap', '1500'], ['#eval-n', '5']]) {
    await page.fill(id, value);
    await page.dispatchEvent(id, 'change');
  }
  await page.click('#eval-run');
  await page.waitForSelector('#eval-table:not([hidden])', { timeout: 300_000 });
  const table = await page.evaluate(async () => {
    const { state } = await import(new URL('state.js', location.href).href);
    return JSON.parse(JSON.stringify({ table: state.evaluation.table, map: state.editor.grid.map((r) => r.join('')).join('\n') }));
  });
  const dir = mkdtempSync(join(tmpdir(), 'adversar-eval-'));
  try {
    const map = join(dir, 'map_a.txt');
    writeFileSync(map, `${table.map}\n`);
    const general = join(ROOT, 'pretrained', 'general');
    const out = execFileSync(BIN, ['eval', '--scenario', map, '--adversaries', '1', '--policy', `${general},nearest,frontier`,
      '--adversary', 'shadow', '--envs', '5', '--cap', '1500', '--seed', '31', '--json'], { encoding: 'utf8' });
    const cli = JSON.parse(out);
    assert.deepEqual(table.table.rows.map((r) => r.flowTimes), cli.map((r) => r.flow_times), 'flow time of every instantiation');
    assert.deepEqual(table.table.rows.map((r) => r.oracle), cli.map((r) => r.oracle), 'oracle bounds');
    assert.deepEqual(table.table.rows.map((r) => r.meanAll), cli.map((r) => r.mean_all));
    assert.deepEqual([table.table.cap, table.table.seed, table.table.envs], [1500, 31, 5]);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }

  await t.test('every instantiation on demand, and the table as CSV', async () => {
    await page.check('#eval-per');
    assert.match(await page.locator('#eval-per-table').textContent(), /oracle bound/);
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#eval-csv')]);
    const csv = readFileSync(await download.path(), 'utf8').trim().split('\n');
    assert.equal(csv[0], 'team,adversary,instantiation,flow_time,finished,oracle,cap,seed');
    assert.equal(csv.length, 1 + 3 * 5, 'a line per team and instantiation');
  });

  await t.test('an episode count out of range is refused with the reason, and the table stays', async () => {
    await page.fill('#eval-n', '0');
    await page.click('#eval-run');
    assert.match(await page.locator('#status').textContent(), /Episodes: "0" is not a whole number from 1 to 1000/);
    assert.equal(await page.locator('#eval-table').isHidden(), false);
  });
  await page.close();
});

test('a policy whose weights do not hold what its manifest describes is refused when it is loaded, not at Play', async () => {
  const manifest = { name: 'manifest.json', mimeType: 'application/json', buffer: readFileSync(join(ROOT, 'pretrained', 'general', 'manifest.json')) };
  const cases = [
    ['corrupt bytes', Buffer.from('not a safetensors file at all'), /^cannot load the policy: .*not a readable safetensors file/],
    ["case I's weights under the map-general manifest", readFileSync(join(ROOT, 'pretrained', 'case_i', 'policy.safetensors')), /^cannot load the policy: weights: policy `uploaded`: (?!not a readable)/],
  ];
  for (const [what, bytes, message] of cases) {
    const page = await openPage(baseUrl);
    const before = await page.locator('#coop-policy').inputValue();
    await page.setInputFiles('#import-policy', [manifest, { name: 'policy.safetensors', mimeType: 'application/octet-stream', buffer: bytes }]);
    await page.waitForFunction(() => /cannot load the policy/.test(document.querySelector('#status').textContent), null, { timeout: 30_000 });
    assert.match(await page.locator('#status').textContent(), message, what);
    assert.equal(await page.locator('#coop-policy').inputValue(), before, `${what}: the team policy stays`);
    assert.equal(await page.locator('#coop-policy option[value^="uploaded:"]').count(), 0, `${what}: nothing was added`);
    await page.close();
  }
});
