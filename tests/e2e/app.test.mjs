// End-to-end test of the web app in headless Chromium (run by tests/e2e/run.sh).

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  OUTPUT,
  ROOT,
  browser,
  countBrushes,
  download,
  fixture,
  fnv1a64,
  golden,
  holedBox,
  nonBackgroundShare,
  pageReady,
  server,
  settled,
  startServer,
  viewHash,
} from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
let isolated; // scripts/serve.py: COOP/COEP, threaded build
let plain; // the same files without the headers, like a plain static host

before(async () => {
  isolated = await server('QUARRY_URL');
  plain = await server('QUARRY_PLAIN_URL', { plain: true });
  fs.mkdirSync(OUTPUT, { recursive: true });
});

after(() => {
  isolated?.stop();
  plain?.stop();
});

test('a file from the file input converts; the .map matches the page figures and the native run', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?backend=webgl2&name=quarry`);
    await page.waitForFunction(() => window.quarry?.info, null, { timeout: 60_000 });
    assert.match(await page.locator('#build').textContent(), /Threaded build/, 'threads when cross-origin isolated');

    await page.setInputFiles('#files', await fixture(page));
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());

    const pageBrushes = Number(await page.locator('#fig-brushes').getAttribute('data-value'));
    // The demo pit (535 brushes) is over 128: the bots get their own floor (bot_clip auto).
    const floor = Number(await page.locator('#fig-bot-floor').getAttribute('data-value'));
    assert.ok(floor > 0, "the bots' floor is on the page");
    const map = await download(page, '#download-map');
    assert.equal(map.name, 'quarry.map');
    const brushes = countBrushes(map.bytes.toString('utf8'));
    assert.equal(brushes, pageBrushes + floor, "brushes in the .map = the page's brushes and floor boxes");

    const zip = await download(page, '#download-torque');
    assert.equal(zip.name, 'quarry-torque.zip');
    assert.equal(zip.bytes.subarray(0, 2).toString('latin1'), 'PK', 'the Torque package is a zip');

    const g = golden();
    if (g) {
      assert.equal(String(pageBrushes), g.brushes, 'brushes = the native run');
      assert.equal(String(map.bytes.length), g.map_bytes, 'map size = the native run');
      assert.equal(fnv1a64(map.bytes), g.map_fnv1a64, '.map bytes = the native run');
      assert.equal(fnv1a64(zip.bytes), g.zip_fnv1a64, '.zip bytes = the native run');
    } else {
      t.diagnostic('tests/cases/demo-pit-40/expected.toml is absent: golden figures not compared');
    }

    // Every stage finished, with a time.
    for (const stage of ['read', 'cloud', 'reconstruct', 'repair', 'solid', 'write']) {
      assert.ok(await page.locator(`#stage-${stage}.done`).count(), `${stage} done`);
      assert.match(await page.locator(`#stage-${stage} .time`).textContent(), /\d+(\.\d+)? m?s/);
    }

    // The WebGL2 view shows up in a screenshot (a WebGPU canvas would not).
    assert.equal(await page.evaluate(() => window.quarry.viewer.backend()), 'webgl2');
    await page.waitForTimeout(300);
    const shot = await page.locator('#canvas').screenshot({ path: path.join(OUTPUT, 'webgl2-view.png') });
    const { share } = await nonBackgroundShare(page, shot);
    t.diagnostic(`WebGL2 view: ${(share * 100).toFixed(1)}% of the canvas drawn`);
    assert.ok(share > 0.1, `the view is not blank (${share})`);
    await page.screenshot({ path: path.join(OUTPUT, 'page.png') });

    // Drag rotates, the wheel zooms, a double click goes back to the default view.
    const view = () => viewHash(page);
    const box = await page.locator('#canvas').boundingBox();
    const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
    const initial = await view();
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + 120, cy + 30, { steps: 5 });
    await page.mouse.up();
    const rotated = await view();
    assert.notEqual(rotated, initial, 'dragging rotates the view');
    await page.mouse.wheel(0, -400);
    assert.notEqual(await view(), rotated, 'the wheel zooms');
    await page.mouse.dblclick(cx, cy);
    assert.equal(await view(), initial, 'a double click resets the view');
  } finally {
    await b.close();
  }
});

test('?demo=pit converts the demo on load', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?demo=pit&offset=@0.1&torque=1`);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '14400');
    // Reduced at the default tolerance (issue 6): the 2.5D Delaunay's 28,000-odd faces
    // are simplified, then coplanar ones merged, to at least 3x fewer brushes.
    const faces = Number(await page.locator('#fig-faces').getAttribute('data-value'));
    assert.ok(faces > 27_000 && faces < 2 * 14400, `faces ${faces}`);
    const simplified = Number(await page.locator('#fig-simplified').getAttribute('data-value'));
    assert.ok(simplified > 0 && simplified < faces, `simplified to ${simplified}`);
    const merged = Number(await page.locator('#fig-merged').getAttribute('data-value'));
    assert.ok(merged > 0 && merged <= simplified, `merged into ${merged}`);
    const brushes = Number(await page.locator('#fig-brushes').getAttribute('data-value'));
    assert.ok(brushes > merged && 3 * brushes < faces, `${brushes} brushes for ${faces} faces`);
    // The geometry report measures the open survey surface: no volume.
    const cell = async (name) => page.locator(`#geometry tr[data-row="${name}"] td`).innerText();
    assert.equal(await cell('Closed'), 'no');
    assert.equal(await cell('Volume'), 'N/A');
    assert.equal(await cell('Faces'), String(faces));
    assert.equal(await cell('Reconstructed'), 'terrain');
    const url = new URL(page.url());
    assert.equal(url.searchParams.get('demo'), 'pit');
    // The settings the link named stay in it (even at their defaults); the others are
    // at their defaults and left out.
    for (const key of ['offset', 'torque']) assert.ok(url.searchParams.has(key), `the URL keeps ${key}`);
    for (const key of ['side', 'mesh', 'max_edge', 'scale']) assert.ok(!url.searchParams.has(key), `no ${key} added`);
    // Whatever backend the page picked, the read-back of the view is drawn.
    const read = await page.evaluate(async () => {
      const v = window.quarry.viewer;
      const px = await v.read_pixels();
      const bg = [px[0], px[1], px[2]];
      let drawn = 0;
      for (let i = 0; i < px.length; i += 4) {
        if (px[i] !== bg[0] || px[i + 1] !== bg[1] || px[i + 2] !== bg[2]) drawn += 1;
      }
      return { backend: v.backend(), share: drawn / (px.length / 4) };
    });
    t.diagnostic(`demo view on ${read.backend}: ${(read.share * 100).toFixed(1)}% drawn (read-back)`);
    assert.ok(read.share > 0.1, `the ${read.backend} view is drawn (${read.share})`);
  } finally {
    await b.close();
  }
});

test('a bad file shows an error naming it, and the page still works after', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?backend=webgl2`);
    const garbage = Buffer.from('0\nSECTION\n2\nENTITIES\n0\n3DFACE\n8\n0\n10\nnot-a-number\n20\n1\n30\n2\n');
    await page.setInputFiles('#files', { name: 'broken.dxf', mimeType: 'application/dxf', buffer: garbage });
    assert.equal(await settled(page), 'error');
    const error = await page.locator('#errors').innerText();
    assert.match(error, /broken\.dxf/, `the error names the file: ${error}`);
    assert.ok(await page.locator('#results').isHidden(), 'no results for a failed run');

    await page.setInputFiles('#files', await fixture(page));
    await page.waitForSelector('body[data-state=done]', { timeout: 120_000 });
    assert.equal(await page.locator('#errors').innerText(), '', 'the old error is cleared');
    assert.ok(Number(await page.locator('#fig-brushes').getAttribute('data-value')) > 0);
  } finally {
    await b.close();
  }
});

test('without cross-origin isolation the single-threaded build converts the same bytes', TIMEOUT, async (t) => {
  const b = await browser({ serviceWorkers: 'block' });
  try {
    const { page } = b;
    await page.goto(`${plain.url}/?demo=pit&grid=40&name=quarry&backend=webgl2`);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.match(await page.locator('#build').textContent(), /Single-threaded build/);
    assert.equal(await page.locator('#fig-threads').getAttribute('data-value'), '1');
    const map = await download(page, '#download-map');
    const g = golden();
    if (g) assert.equal(fnv1a64(map.bytes), g.map_fnv1a64, 'single-threaded .map = the native run');
    else t.diagnostic('expected.toml absent: golden not compared');
  } finally {
    await b.close();
  }
});

test("on a plain static host the page's service worker makes it isolated (threads)", TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${plain.url}/?demo=pit&grid=40`);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.match(await page.locator('#build').textContent(), /Threaded build/);
    assert.equal(await page.evaluate(() => window.crossOriginIsolated), true);
  } finally {
    await b.close();
  }
});

test('after one load the page works offline: the server gone, it reloads and converts', TIMEOUT, async () => {
  const own = await startServer({ plain: true });
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${own.url}/?backend=webgl2&grid=40`);
    // The first visit installs the worker and reloads once to be isolated: wait it out.
    const controlled = () => window.crossOriginIsolated && navigator.serviceWorker.controller && document.documentElement.dataset.offline === 'ready';
    for (let i = 0; ; i++) {
      try {
        await page.waitForFunction(controlled, null, { timeout: 5_000 });
        break;
      } catch (e) {
        if (i >= 12) throw e;
      }
    }
    await pageReady(page);
    own.stop();
    await new Promise((r) => setTimeout(r, 300));
    await page.goto(`${own.url}/?backend=webgl2&grid=40&demo=pit&offset=@0.2`);
    await pageReady(page);
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '1600');
    assert.match(await page.locator('#build').textContent(), /Threaded build/, 'offline, still isolated and threaded');
    assert.equal(await page.locator('input[name=offset]').inputValue(), '@0.2', 'the link is read offline too');
    const failed = await page.evaluate(() => fetch('/no-such-file').then((r) => r.status, () => 'failed'));
    assert.equal(failed, 'failed', 'the server really is gone');
  } finally {
    await b.close();
    own.stop();
  }
});

test("fifty conversions in a row keep the worker's memory flat", TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?backend=webgl2&grid=40`);
    await pageReady(page);
    const memory = [];
    for (let i = 1; i <= 50; i++) {
      await page.click('#demo');
      await page.waitForFunction((n) => document.body.dataset.run === String(n) && document.body.dataset.state === 'done', i, { timeout: 30_000 });
      // The Torque package and the other downloads of each run are made too.
      await page.waitForFunction((n) => document.body.dataset.extras === String(n), i, { timeout: 30_000 });
      memory.push(await page.evaluate(() => window.quarry.last.memory));
    }
    // wasm memory only grows, to the high-water mark of the largest run so far; with the
    // parallel stages (the leak search's octree) that mark is reached after a varying
    // number of runs (82.7 MB after run 5 and 111.7 MB after run 50 in one run, 111.7 MB
    // at both in another; 79.6 MB to run 27, 108.7 MB from run 28 on in a third). A leak
    // grows on every run: memory may step up to a new mark a few times, never keep
    // growing, and never pass 1.5 times what run 5 needed.
    const firstHalf = Math.max(...memory.slice(0, 25));
    const steps = memory.slice(1).filter((m, i) => m > memory[i]).length;
    t.diagnostic(`worker memory by run: ${memory.map((m) => (m / 1e6).toFixed(1)).join(" ")} MB`);
    t.diagnostic(`worker memory: after run 5 ${memory[4]} B, most in runs 1-25 ${firstHalf} B, after run 50 ${memory[49]} B`);
    assert.ok(memory[4] > 0, 'the worker reports its memory');
    assert.ok(steps <= 3, `worker memory grew on ${steps} of 49 runs: a leak`);
    assert.ok(memory[49] <= memory[4] * 1.5, `after run 50 within 1.5x of run 5: ${memory[4]} -> ${memory[49]}`);
  } finally {
    await b.close();
  }
});

test('Demo mine reconstructs the generated mine as a closed surface and writes its level', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?backend=webgl2`);
    await pageReady(page);
    await page.click('#demo-mine');
    assert.equal(await settled(page, 120_000), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.locator('#fig-method').getAttribute('data-value'), 'closed', 'auto chose the closed method');
    assert.match(await page.locator('#fig-method').innerText(), /closed surface .*chosen from the points/);
    const volume = Number(await page.locator('#fig-closed').getAttribute('data-value'));
    const stats = await page.evaluate(() => window.quarry.last.stats);
    t.diagnostic(`mine: ${stats.points} points, ${stats.faces} faces, ${stats.brushes} brushes, volume ${volume} m³, genus ${stats.closed.genus}`);
    assert.equal(stats.closed.surfaces, 1, 'one connected working');
    assert.ok(!stats.intruded, 'a closed surface is extruded');
    // The generated mine's exact volume is in its file's header (crates/core/src/demo/
    // tunnels.rs); the reconstruction of its samples comes within a few per cent of it.
    const header = await page.evaluate(async () => {
      const m = await import('/www/pkg/quarry_web.js');
      await m.default();
      return new TextDecoder().decode(m.demo_mine().subarray(0, 200)).split('\n')[0];
    });
    const exact = Number(/volume ([0-9.]+) m3/.exec(header)?.[1]);
    t.diagnostic(`exact volume ${exact} m³ (${header})`);
    assert.ok(Math.abs(volume / exact - 1) < 0.03, `volume ${volume} m³ within 3% of the solid's ${exact} m³`);
    // The geometry report beside the figures: the survey surface, closed, its volume.
    assert.ok(await page.locator('#geometry').isVisible(), 'the geometry report is shown');
    const cell = async (name) => page.locator(`#geometry tr[data-row="${name}"] td`).innerText();
    assert.equal(await cell('Closed'), 'yes');
    assert.equal(await cell('Non-manifold edges'), '0');
    assert.equal(await cell('Faces'), String(stats.faces), 'the survey surface, before simplification');
    const reported = Number(await cell('Volume'));
    t.diagnostic(`geometry report: volume ${reported} m³`);
    assert.ok(Math.abs(reported / exact - 1) < 0.03, `reported volume ${reported} m³ within 3% of ${exact} m³`);
    assert.match(await page.locator('#geometry caption').innerText(), /Geometry of the survey surface/);
    const url = new URL(page.url());
    assert.equal(url.searchParams.get('demo'), 'mine', 'the link reproduces the demo');
    const map = await download(page, '#download-map');
    assert.equal(map.name, 'demo-mine.map');
    const text = map.bytes.toString('utf8');
    // An extruded level of over 128 brushes: the bots get a floor in layers (solid::botlayers).
    assert.ok(stats.bot_floor > 0, "the bots' floor boxes are counted");
    assert.equal(countBrushes(text), stats.brushes + stats.bot_floor, "brushes in the .map = the page's brushes and floor boxes");
    assert.match(text, /"classname" "info_player_start"/, 'the player starts inside the mine');
  } finally {
    await b.close();
  }
});


test('a level that leaks is not called done: the page names the hole, draws the path and offers the .lin', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${isolated.url}/?backend=webgl2&side=extrude&holes=off&name=box`);
    await pageReady(page);
    await page.setInputFiles('#files', holedBox());
    await page.waitForSelector('body[data-state=leaked], body[data-state=done], body[data-state=error]', { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'leaked', await page.locator('#errors').innerText());
    const error = await page.locator('#errors').innerText();
    t.diagnostic(error);
    assert.match(error, /The level leaks/);
    assert.match(error, /box\.map leaks: the flood from the player start at \(.+\) reached the outside of the level at \(.+\) in \d+ steps/);
    assert.match(error, /the largest 4 edges round \(0\.0 15\.0 10\.0\)/, 'the hole, in the survey\'s units');
    assert.match(error, /Fill holes/, 'the fix in the page\'s words');
    assert.doesNotMatch(error, /--/, 'no CLI flags in the page');
    assert.match(await page.locator('#status').innerText(), /^Written, but the level leaks/);
    assert.equal(await page.locator('#fig-leak').getAttribute('data-value'), 'yes');
    const lin = await download(page, '#download-lin');
    assert.equal(lin.name, 'box.lin');
    const lines = lin.bytes.toString('utf8').trim().split('\n');
    assert.ok(lines.length >= 3 && lines.every((l) => /^-?\d+\.\d{6} -?\d+\.\d{6} -?\d+\.\d{6}$/.test(l)), lines.join('\n'));
    // The path is drawn in pure red over the surface.
    const red = await page.evaluate(async () => {
      const px = await window.quarry.viewer.read_pixels();
      let n = 0;
      for (let i = 0; i < px.length; i += 4) if (px[i] > 200 && px[i + 1] < 40 && px[i + 2] < 40) n += 1;
      return n;
    });
    t.diagnostic(`leak path: ${lines.length} points, ${red} red pixels`);
    await page.waitForFunction(() => document.body.dataset.extras === document.body.dataset.run, null, { timeout: 60_000 });
    const all = (await download(page, '#download-all')).bytes;
    assert.ok(all.includes(Buffer.from('box.lin')), 'the zip of everything holds the .lin');
    assert.ok(red > 20, `the leak path is drawn (${red} red pixels)`);

    // With the holes filled (the default for an extruded surface) it is sealed.
    await page.goto(`${isolated.url}/?backend=webgl2&side=extrude&name=box`);
    await pageReady(page);
    await page.setInputFiles('#files', holedBox());
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.locator('#fig-leak').getAttribute('data-value'), 'no');
    assert.ok(await page.locator('#download-lin').isHidden(), 'no leak path to download');
    const pixels = await page.evaluate(async () => {
      const px = await window.quarry.viewer.read_pixels();
      let n = 0;
      for (let i = 0; i < px.length; i += 4) if (px[i] > 200 && px[i + 1] < 40 && px[i + 2] < 40) n += 1;
      return n;
    });
    assert.equal(pixels, 0, 'no path drawn for a sealed level');
  } finally {
    await b.close();
  }
});
