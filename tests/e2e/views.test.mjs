// Every view of the page read back from the GPU on both backends (headless Chromium:
// WebGPU on SwiftShader's fallback adapter with --enable-unsafe-webgpu, and WebGL2 on
// ANGLE/SwiftShader). Headless Chromium 156 destroys a WebGPU device at its first frame
// on a canvas (no shared-image backing for the swap chain), so the WebGPU page is opened
// with `backend=webgpu-offscreen`: the same device, pipelines and scenes, drawn into no
// canvas. Each view is rendered to a texture and read back; the test keeps the read-backs as PNG artifacts in
// tests/e2e/output/ (views-<backend>-<view>.png) and asserts per view:
// - it is drawn (a share of the pixels differs from the background),
// - it is its own picture (it differs from the plain surface where it should),
// - its own colours are there (skeleton yellow, portals magenta, leak path and overlap red),
// - WebGPU and WebGL2 give the same picture: the same camera and scene, so over a grid of
//   blocks the mean colours agree (a rasteriser may differ on edge pixels only).

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, browser, channelDemo, holedBox, pageReady, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 300_000 };
const BACKENDS = ['webgpu', 'webgl2'];
// The signature's grid of blocks, and what "the same picture" allows.
const BLOCKS = [64, 40];
const BLOCK_TOLERANCE = 24; // mean colour, summed over the three channels
const MOST = 0.97; // share of blocks within the tolerance
let site;

before(async () => {
  site = await server('QUARRY_URL');
  fs.mkdirSync(OUTPUT, { recursive: true });
});

after(() => site?.stop());

/**
 * Read the view back and reduce it in the page: mean colour per block of a BLOCKS grid,
 * the share of pixels unlike the top-left (background) pixel, pixels near each of
 * `colors`, and the read-back as a PNG (base64) when `png`.
 */
function readView(page, name, { colors = [], png = false, against = null } = {}) {
  return page.evaluate(async ({ name, colors, png, against, blocks }) => {
    const v = window.quarry.viewer;
    const px = await v.read_pixels();
    window.__views = window.__views ?? {};
    window.__views[name] = px;
    const base = against ? window.__views[against] : null;
    let differ = 0;
    const canvas = document.getElementById('canvas');
    const [w, h] = [canvas.width, canvas.height];
    if (px.length !== w * h * 4) throw new Error(`read-back of ${px.length} bytes for ${w} x ${h}`);
    const [bx, by] = blocks;
    const sums = new Float64Array(bx * by * 4);
    const near = colors.map(() => 0);
    let drawn = 0;
    for (let y = 0; y < h; y++) {
      const row = Math.min(by - 1, Math.floor((y * by) / h));
      for (let x = 0; x < w; x++) {
        const i = (y * w + x) * 4;
        const b = (row * bx + Math.min(bx - 1, Math.floor((x * bx) / w))) * 4;
        sums[b] += px[i];
        sums[b + 1] += px[i + 1];
        sums[b + 2] += px[i + 2];
        sums[b + 3] += 1;
        if (Math.abs(px[i] - px[0]) + Math.abs(px[i + 1] - px[1]) + Math.abs(px[i + 2] - px[2]) > 30) drawn += 1;
        if (base && Math.abs(px[i] - base[i]) + Math.abs(px[i + 1] - base[i + 1]) + Math.abs(px[i + 2] - base[i + 2]) > 30) differ += 1;
        colors.forEach((c, k) => {
          if (Math.abs(px[i] - c[0]) <= 40 && Math.abs(px[i + 1] - c[1]) <= 40 && Math.abs(px[i + 2] - c[2]) <= 40) near[k] += 1;
        });
      }
    }
    const mean = [];
    for (let b = 0; b < sums.length; b += 4) mean.push(sums[b] / sums[b + 3], sums[b + 1] / sums[b + 3], sums[b + 2] / sums[b + 3]);
    let image = null;
    if (png) {
      const off = new OffscreenCanvas(w, h);
      off.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(px.buffer, px.byteOffset, px.length), w, h), 0, 0);
      const blob = await off.convertToBlob({ type: 'image/png' });
      const bytes = new Uint8Array(await blob.arrayBuffer());
      let s = '';
      for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      image = btoa(s);
    }
    return { backend: v.backend(), size: [w, h], mean, drawn: drawn / (w * h), differ, near, image };
  }, { name, colors, png, against, blocks: BLOCKS });
}

/** Share of blocks whose mean colours differ by more than the tolerance. */
function unlike(a, b) {
  assert.deepEqual(a.size, b.size, 'the same canvas size');
  let off = 0;
  for (let i = 0; i < a.mean.length; i += 3) {
    const d = Math.abs(a.mean[i] - b.mean[i]) + Math.abs(a.mean[i + 1] - b.mean[i + 1]) + Math.abs(a.mean[i + 2] - b.mean[i + 2]);
    if (d > BLOCK_TOLERANCE) off += 1;
  }
  return off / (a.mean.length / 3);
}

/** Redraw, wait two frames. */
async function frames(page) {
  await page.evaluate(() => window.quarry.requestRender());
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
}

async function showLayer(page, layer) {
  await page.selectOption('#layer', layer);
  await page.waitForFunction((l) => document.getElementById('canvas').dataset.layer === l, layer, { timeout: 120_000 });
  await frames(page);
}

/** Open the page on `backend`; false (with a diagnostic) when Chromium gives it no adapter. */
async function open(t, page, backend, query) {
  await page.goto(`${site.url}/?backend=${backend === 'webgpu' ? 'webgpu-offscreen' : backend}&${query}`);
  // One canvas size on both (the backend's note is not as long on both: the layout moves).
  await pageReady(page);
  await page.evaluate(() => {
    const c = window.quarry.viewer.canvas();
    c.style.setProperty('width', '800px', 'important');
    c.style.setProperty('height', '560px', 'important');
    c.style.setProperty('flex', 'none', 'important');
  });
  await page.waitForFunction(() => window.quarry.viewer.canvas().clientHeight === 560, null, { timeout: 10_000 });
  const got = await page.evaluate(() => window.quarry.viewer.backend());
  if (got !== backend) {
    t.diagnostic(`asked for ${backend}, the page runs ${got}: ${await page.locator('#backend').innerText()}`);
    return false;
  }
  return true;
}

function keep(name, view) {
  if (view.image) fs.writeFileSync(path.join(OUTPUT, `views-${name}.png`), Buffer.from(view.image, 'base64'));
}

/** Views of one job on every backend: `steps(page)` returns {view name: read-back}. */
async function onBothBackends(t, query, steps, setup = async () => {}) {
  const seen = {};
  for (const backend of BACKENDS) {
    const b = await browser();
    try {
      const { page } = b;
      if (!(await open(t, page, backend, query))) {
        // WebGL2 always runs here; WebGPU needs Chromium's adapter (FACTS.md).
        assert.notEqual(backend, 'webgl2', 'WebGL2 must run');
        t.skip(`no ${backend} adapter in this Chromium: its views are not read back`);
        return null;
      }
      await setup(page);
      const views = await steps(page);
      for (const [name, view] of Object.entries(views)) {
        assert.equal(view.backend, backend);
        keep(`${backend}-${name}`, view);
      }
      seen[backend] = views;
    } finally {
      await b.close();
    }
  }
  for (const name of Object.keys(seen.webgl2)) {
    const off = unlike(seen.webgpu[name], seen.webgl2[name]);
    t.diagnostic(`${name}: WebGPU and WebGL2 differ in ${(off * 100).toFixed(1)}% of ${BLOCKS[0]} x ${BLOCKS[1]} blocks`);
    assert.ok(off <= 1 - MOST, `${name}: WebGPU and WebGL2 draw the same picture (${(off * 100).toFixed(1)}% of the blocks differ)`);
  }
  return seen;
}

const YELLOW = [255, 232, 0];
const MAGENTA = [255, 0, 255];
const RED = [255, 0, 0];

test('the demo mine: surface by height and slope, points, brushes, skeleton, regions, portals read back alike on WebGPU and WebGL2', TIMEOUT, async (t) => {
  const seen = await onBothBackends(t, 'demo=mine', async (page) => {
    assert.equal(await settled(page, 120_000), 'done', await page.locator('#errors').innerText());
    await page.waitForFunction(() => document.body.dataset.extras === document.body.dataset.run, null, { timeout: 60_000 });
    await frames(page);
    const views = {};
    const read = (name, opts = {}) => readView(page, name, { png: true, against: 'height', ...opts });
    views.height = await read('height', { against: null });
    await page.selectOption('#color', 'slope');
    await frames(page);
    views.slope = await read('slope');
    await page.selectOption('#color', 'height');
    await page.check('#show-points');
    await frames(page);
    views.points = await read('points');
    await page.uncheck('#show-points');
    await showLayer(page, 'brushes');
    views.brushes = await read('brushes');
    await showLayer(page, 'skeleton');
    views.skeleton = await read('skeleton', { colors: [YELLOW] });
    await showLayer(page, 'regions');
    views.regions = await read('regions');
    await showLayer(page, 'portals');
    views.portals = await read('portals', { colors: [MAGENTA] });
    return views;
  });
  if (!seen) return;
  for (const [backend, v] of Object.entries(seen)) {
    t.diagnostic(`${backend}: drawn ${Object.entries(v).map(([k, x]) => `${k} ${(x.drawn * 100).toFixed(0)}%`).join(', ')}; ${v.skeleton.near[0]} yellow, ${v.portals.near[0]} magenta`);
    t.diagnostic(`${backend}: pixels unlike the surface by height: ${Object.entries(v).filter(([k]) => k !== 'height').map(([k, x]) => `${k} ${x.differ}`).join(', ')}`);
    for (const [name, view] of Object.entries(v)) assert.ok(view.drawn > 0.05, `${backend} ${name} is drawn (${view.drawn})`);
    for (const name of ['slope', 'points', 'brushes', 'skeleton', 'regions', 'portals']) {
      assert.ok(v[name].differ > 1000, `${backend}: ${name} is not the surface by height (${v[name].differ} pixels differ)`);
    }
    assert.ok(v.skeleton.near[0] > 100, `${backend}: the skeleton is drawn in yellow`);
    assert.ok(v.portals.near[0] > 100, `${backend}: the portals are drawn in magenta`);
  }
});

test('the leak path and the overlap faces read back alike on WebGPU and WebGL2', TIMEOUT, async (t) => {
  const leak = await onBothBackends(t, 'side=extrude&holes=off&name=box', async (page) => {
    await page.setInputFiles('#files', holedBox());
    await page.waitForSelector('body[data-state=leaked], body[data-state=done], body[data-state=error]', { timeout: 120_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'leaked', await page.locator('#errors').innerText());
    await frames(page);
    return { leak: await readView(page, 'leak', { png: true, colors: [RED] }) };
  });
  if (!leak) return;
  for (const [backend, v] of Object.entries(leak)) {
    t.diagnostic(`${backend}: leak path ${v.leak.near[0]} red pixels`);
    assert.ok(v.leak.near[0] > 20, `${backend}: the leak path is drawn in red`);
  }

  const buffer = channelDemo();
  if (!buffer) {
    t.diagnostic('no CLI binary built to write the channel demo: the overlap view is not read back');
    return;
  }
  const overlap = await onBothBackends(t, 'offset=1&layer=overlap', async (page) => {
    await page.setInputFiles('#files', { name: 'channel.obj', mimeType: 'text/plain', buffer });
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    await page.waitForFunction(() => document.getElementById('canvas').dataset.layer === 'overlap', null, { timeout: 30_000 });
    await frames(page);
    return { overlap: await readView(page, 'overlap', { png: true, colors: [RED] }) };
  });
  for (const [backend, v] of Object.entries(overlap)) {
    t.diagnostic(`${backend}: overlap ${v.overlap.near[0]} red pixels`);
    assert.ok(v.overlap.near[0] > 100, `${backend}: the overlap faces are drawn in red`);
  }
});
