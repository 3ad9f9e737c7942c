// The engineer's geometry in the page (headless Chromium, WebGL2): the demo mine's
// skeleton and regions computed on demand in the worker, the report table beside the
// view and its downloads (the same figures as `quarry geometryinfo --json` when a CLI
// binary is built), the skeleton, regions and portal views (pixel read-back), the
// layer in the URL; on the open demo pit the skeleton choices say why they cannot be.

import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, ROOT, browser, channelDemo, cliBinary, download, pageReady, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
// The generated mine: 7 junctions (where three or more workings meet), 20 segments.
// Measured on the page's 6,813 samples: 6 (two junctions of the shaft's stations come
// within their radii and share one volume), 19 segments, 32 regions.
const JUNCTIONS = 7;
let site;

before(async () => {
  site = await server('QUARRY_URL');
  fs.mkdirSync(OUTPUT, { recursive: true });
});

after(() => site?.stop());

/** The CLI binary, when one is built: lib.mjs `cliBinary` (the newer of debug and release). */
const cli = cliBinary;

/**
 * Read the view back in the page and count there (the pixels stay in the browser):
 * pixels differing from the read-back kept as `keep` earlier, and pixels near each
 * colour of `colors` (within `tol` a channel). `save`: keep this one under that name.
 */
async function pixels(page, { against = null, save = null, colors = [], tol = 30 } = {}) {
  return page.evaluate(async ({ against, save, colors, tol }) => {
    let red = 0; // shaded pure red: red well above green and blue
    const px = await window.quarry.viewer.read_pixels();
    window.__kept = window.__kept ?? {};
    if (save) window.__kept[save] = px;
    const base = against ? window.__kept[against] : null;
    let differ = 0;
    const near = colors.map(() => 0);
    for (let i = 0; i < px.length; i += 4) {
      if (base && Math.abs(px[i] - base[i]) + Math.abs(px[i + 1] - base[i + 1]) + Math.abs(px[i + 2] - base[i + 2]) > 30) differ += 1;
      if (px[i] > 60 && px[i + 1] * 3 < px[i] && px[i + 2] * 3 < px[i]) red += 1;
      colors.forEach((c, k) => {
        if (Math.abs(px[i] - c[0]) <= tol && Math.abs(px[i + 1] - c[1]) <= tol && Math.abs(px[i + 2] - c[2]) <= tol) near[k] += 1;
      });
    }
    return { differ, near, red };
  }, { against, save, colors, tol });
}

async function pickLayer(page, layer) {
  // By keyboard: the select has the focus, the arrow keys change it.
  await page.focus('#layer');
  const options = await page.locator('#layer option').evaluateAll((os) => os.map((o) => o.value));
  const from = options.indexOf(await page.locator('#layer').inputValue());
  const to = options.indexOf(layer);
  for (let i = from; i !== to; i += to > from ? 1 : -1) await page.keyboard.press(to > from ? 'ArrowDown' : 'ArrowUp');
  assert.equal(await page.locator('#layer').inputValue(), layer);
  await page.waitForFunction((l) => document.getElementById('canvas').dataset.layer === l, layer, { timeout: 120_000 });
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
}

test('the demo mine: skeleton and regions on demand, its report as geometryinfo gives it, drawn in the view', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    const t0 = Date.now();
    const at = (what) => t.diagnostic(`${((Date.now() - t0) / 1000).toFixed(1)} s: ${what}`);
    await page.goto(`${site.url}/?backend=webgl2`);
    await pageReady(page);
    await page.click('#demo-mine');
    assert.equal(await settled(page, 120_000), 'done', await page.locator('#errors').innerText());
    await page.waitForFunction(() => document.body.dataset.extras === document.body.dataset.run, null, { timeout: 60_000 });
    await pixels(page, { save: 'surface' });
    at('converted');

    // The report button, by keyboard; progress shows while the worker computes.
    await page.focus('#analyse');
    await page.keyboard.press('Enter');
    await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.analysis), null, { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.analysis), 'done', await page.locator('#analysis-status').innerText());
    at(await page.locator('#analysis-status').innerText());
    const cell = async (name) => page.locator(`#geometry tr[data-row="${name}"] td`).innerText();
    const junctions = Number(await cell('Junctions'));
    const segments = Number(await cell('Segments'));
    const volume = Number(await cell('Volume'));
    const tetVolume = Number(await cell('Volume (tetrahedra)'));
    t.diagnostic(`${junctions} junctions, ${segments} segments; volume ${volume} m³, tetrahedra ${tetVolume} m³`);
    assert.ok(Math.abs(junctions - JUNCTIONS) <= 1, `${junctions} junctions, the generator's ${JUNCTIONS} within one`);
    assert.ok(Math.abs(segments - 20) <= 2, `${segments} segments, the generator's 20 within two`);
    assert.ok(Math.abs(tetVolume / volume - 1) < 0.001, 'the tetrahedra fill the surface\'s volume');
    const rows = await page.locator('#regions-body tr').evaluateAll((rs) => rs.map((r) => ({ ...r.dataset })));
    assert.ok(rows.length >= segments + junctions, `${rows.length} regions`);
    const sum = rows.reduce((a, r) => a + Number(r.volume), 0);
    assert.ok(Math.abs(sum / tetVolume - 1) < 0.001, `the regions' volumes sum to ${sum}`);
    // Drifts are 4 x 4 m: the segments' smallest cross-sections are about 16 m² (36 m² the shaft).
    const sections = rows.filter((r) => r.kind === 'segment' && r.smallest).map((r) => Number(r.smallest));
    assert.ok(sections.filter((a) => a > 12 && a < 40).length >= sections.length / 2, `sections ${sections.join(' ')}`);

    // The downloads hold it, and say what geometryinfo says.
    await page.waitForFunction(() => document.body.dataset.reportSkeleton === document.body.dataset.run, null, { timeout: 60_000 });
    const json = JSON.parse((await download(page, '#download-report-json')).bytes.toString('utf8'));
    assert.equal(json.geometry.skeleton.junctions, junctions);
    assert.equal(json.geometry.skeleton.regions.length, rows.length);
    const text = (await download(page, '#download-report')).bytes.toString('utf8');
    assert.match(text, /Skeleton and regions/);
    assert.match(text, /Junction at node \d+ +volume/);
    at('downloads');
    const bin = cli();
    if (bin) {
      const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-analysis-'));
      const xyz = path.join(dir, 'demo-mine.xyz');
      const bytes = await page.evaluate(async () => {
        const m = await import('/www/pkg/quarry_web.js');
        await m.default();
        return Array.from(m.demo_mine());
      });
      fs.writeFileSync(xyz, Buffer.from(bytes));
      const run = spawnSync(bin, ['geometryinfo', '--json', xyz], { encoding: 'utf8', timeout: 180_000 });
      fs.rmSync(dir, { recursive: true, force: true });
      assert.equal(run.status, 0, run.stderr);
      const native = JSON.parse(run.stdout);
      t.diagnostic(`${path.relative(ROOT, bin)} geometryinfo --json: ${native.skeleton?.junctions} junctions, volume ${native.volume}`);
      for (const key of ['points', 'faces', 'area', 'volume', 'dimensions']) assert.deepEqual(json.geometry[key], native[key], key);
      assert.deepEqual(json.geometry.skeleton, native.skeleton, 'the page\'s skeleton and regions are geometryinfo\'s');
    } else {
      t.diagnostic('no CLI binary built: the comparison with geometryinfo --json is left to the native test');
    }

    at('compared');
    // The views: the skeleton over the surface, the regions coloured, the portals; the URL keeps the layer.
    await pickLayer(page, 'skeleton');
    const skeleton = await pixels(page, { against: 'surface', colors: [[255, 232, 0]] });
    t.diagnostic(`skeleton: ${skeleton.differ} pixels differ from the surface, ${skeleton.near[0]} yellow`);
    assert.ok(skeleton.near[0] > 50, 'the skeleton is drawn');
    assert.ok(skeleton.differ > 50);
    assert.match(await page.locator('#layer-legend').innerText(), new RegExp(`skeleton \\(${segments} segments, ${junctions} junctions\\)`));
    assert.equal(new URL(page.url()).searchParams.get('layer'), 'skeleton');
    await page.screenshot({ path: path.join(OUTPUT, 'analysis-skeleton.png') });

    await pickLayer(page, 'regions');
    const regions = await pixels(page, { against: 'surface' });
    t.diagnostic(`regions: ${regions.differ} pixels differ from the surface`);
    assert.ok(regions.differ > 1000, 'the regions are coloured');
    assert.ok(await page.locator('#legend').isHidden(), 'no height ramp on the regions');
    assert.match(await page.locator('#layer-legend').innerText(), /segments[^]*junctions/);
    await page.screenshot({ path: path.join(OUTPUT, 'analysis-regions.png') });

    await pickLayer(page, 'portals');
    const portals = await pixels(page, { colors: [[255, 0, 255]] });
    t.diagnostic(`portals: ${portals.near[0]} magenta pixels`);
    assert.ok(portals.near[0] > 20, 'the portals\' outlines are drawn');
    assert.equal(new URL(page.url()).searchParams.get('layer'), 'portals');
    at('views');
  } finally {
    await b.close();
  }
});

test('the demo pit is open: area and dimensions only, and the skeleton choice says why', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&demo=pit&grid=40&layer=skeleton`);
    await pageReady(page);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.match(await page.locator('#layer option[value=skeleton]').innerText(), /needs a closed surface/);
    assert.match(await page.locator('#layer option[value=regions]').innerText(), /needs a closed surface/);
    await page.waitForFunction(() => document.body.dataset.analysis === 'open', null, { timeout: 60_000 });
    const why = await page.locator('#layer-status').innerText();
    assert.match(why, /need a closed surface/);
    assert.match(why, /area and dimensions only/);
    assert.equal(await page.locator('#canvas').getAttribute('data-layer'), 'surface', 'the surface stays in view');
    const cell = async (name) => page.locator(`#geometry tr[data-row="${name}"] td`).innerText();
    assert.equal(await cell('Volume'), 'N/A');
    assert.ok(Number(await cell('Surface Area')) > 0);
    assert.ok(await page.locator('#regions').isHidden());
  } finally {
    await b.close();
  }
});

test('offset overlap: the faces found are drawn in red (the channel demo of the CLI)', TIMEOUT, async (t) => {
  const buffer = channelDemo();
  if (!buffer) {
    t.skip('no CLI binary built to write the channel demo');
    return;
  }
  const b = await browser();
  try {
    const { page } = b;
    // A 1 m offset: the wall thins to 0.4 m, so its prisms reach through the other side.
    await page.goto(`${site.url}/?backend=webgl2&offset=1&layer=overlap`);
    await pageReady(page);
    await page.setInputFiles('#files', { name: 'channel.obj', mimeType: 'text/plain', buffer });
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    assert.doesNotMatch(await page.locator('#notices').innerText(), /layer/, 'the layer is the page\'s own key');
    const found = await page.evaluate(() => window.quarry.last.stats.overlap.found_faces);
    t.diagnostic(`${found} overlap faces found`);
    assert.ok(found > 0);
    await page.waitForFunction(() => document.getElementById('canvas').dataset.layer === 'overlap', null, { timeout: 30_000 });
    assert.match(await page.locator('#layer-legend').innerText(), new RegExp(`overlap faces \\(${found}, as found\\)`));
    assert.match(await page.locator('#layer option[value=skeleton]').innerText(), /needs a closed surface/);
    const { red } = await pixels(page);
    t.diagnostic(`${red} red pixels`);
    await page.screenshot({ path: path.join(OUTPUT, 'analysis-overlap.png') });
    assert.ok(red > 100, 'the overlap faces are red');
  } finally {
    await b.close();
  }
});
