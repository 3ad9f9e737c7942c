// The page as a new user meets it (issue 9): keyboard only, a phone and a laptop
// screen, failed and cancelled runs, bad settings and links, tiny models, and a GPU
// device taken away. Headless Chromium (run by tests/e2e/run.sh).

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, browser, fixture, pageReady, pitPoints, server, settled, viewHash } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
const LONG_NAME = 'survey-export-from-the-mine-planning-software-2026-12-16-final-version-3-corrected';
const BROKEN_DXF = Buffer.from('0\nSECTION\n2\nENTITIES\n0\n3DFACE\n8\n0\n10\nnot-a-number\n20\n1\n30\n2\n');
let site;

before(async () => {
  site = await server('QUARRY_URL');
});

after(() => site?.stop());

/** What has the focus: its form name (or id), size, and whether a focus ring shows. */
const focused = (page) =>
  page.evaluate(() => {
    const e = document.activeElement;
    if (!e || e === document.body) return null;
    const r = e.getBoundingClientRect();
    const s = getComputedStyle(e);
    const ring = s.outlineStyle !== 'none' && parseFloat(s.outlineWidth) >= 2 && s.outlineColor !== 'rgba(0, 0, 0, 0)';
    return { key: e.name || e.id || e.tagName.toLowerCase(), width: r.width, height: r.height, ring };
  });

/** Tab from the top of the page through every stop; returns the stops in order. */
async function tabStops(page) {
  await page.evaluate(() => document.activeElement?.blur());
  const stops = [];
  for (let i = 0; i < 120; i++) {
    await page.keyboard.press('Tab');
    const f = await focused(page);
    if (!f || (stops.length && f.key === stops[0].key)) break;
    stops.push(f);
  }
  return stops;
}

/** Move the focus with Tab until `key` has it. */
async function tabTo(page, key) {
  await page.evaluate(() => document.activeElement?.blur());
  for (let i = 0; i < 120; i++) {
    await page.keyboard.press('Tab');
    if ((await focused(page))?.key === key) return;
  }
  throw new Error(`Tab never reaches ${key}`);
}

const run = (page) => page.evaluate(() => Number(document.body.dataset.run ?? 0));
const camera = (page) => page.evaluate(() => Array.from(window.quarry.viewer.camera()));

test('keyboard alone reaches and drives every control, each with a visible focus ring', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    // Playwright turns file-chooser interception on without waiting for the browser
    // (updateSubscription is fire-and-forget), so a waitForEvent('filechooser') made in
    // the same breath as the key press can lose the race on a loaded machine and the
    // chooser opens un-intercepted (CI, 2026-12-16). A listener held from the start has
    // interception on long before Enter is pressed.
    page.on('filechooser', () => {});
    await page.goto(`${site.url}/?backend=webgl2&grid=40`);
    await pageReady(page);

    const stops = await tabStops(page);
    const keys = stops.map((s) => s.key);
    // Settings other stages add to ConvertOptions come after the page's own, generated.
    const known = ['preset', 'mesh', 'method', 'max_edge', 'holes', 'umbrella', 'interpolate', 'tolerance', 'offset', 'side', 'scale', 'name', 'map.texture', 'map.sky', 'torque'];
    const fields = await page.evaluate(() => window.quarry.settings.fields.map((f) => f.key));
    const others = fields.filter((k) => !known.includes(k));
    assert.deepEqual(
      keys,
      [
        'choose', 'demo', 'demo-mine', 'notify',
        'preset', 'mesh', 'method', 'max_edge', 'holes', 'umbrella', 'interpolate', 'tolerance', 'offset', 'side', 'scale', 'name', 'map.texture', 'map.sky', 'torque', ...others,
        'link', 'copy-link', 'canvas', 'color', 'layer', 'show-points', 'reset-view',
      ],
      'every control is a Tab stop, and nothing else (not the hidden file input)',
    );
    for (const s of stops) {
      assert.ok(s.ring, `${s.key} shows a focus ring`);
      assert.ok(s.width >= 10 && s.height >= 10, `${s.key} is visible where it has the focus (${s.width}x${s.height})`);
    }

    // Enter and Space on "Demo pit" run the demo.
    await tabTo(page, 'demo');
    await page.keyboard.press('Enter');
    assert.equal(await settled(page, 30_000), 'done', await page.locator('#errors').innerText());
    assert.equal(await run(page), 1, 'Enter ran the demo');
    assert.equal((await focused(page))?.key, 'demo');
    await page.keyboard.press(' ');
    await page.waitForFunction(() => document.body.dataset.run === '2' && document.body.dataset.state === 'done', null, { timeout: 30_000 });

    // Choose files... opens the file chooser.
    await tabTo(page, 'choose');
    const [chooser] = await Promise.all([page.waitForEvent('filechooser', { timeout: 10_000 }), page.keyboard.press('Enter')]);
    await chooser.setFiles(await fixture(page));
    await page.waitForFunction(() => document.body.dataset.run === '3' && document.body.dataset.state === 'done', null, { timeout: 30_000 });
    assert.equal(await page.locator('#fig-files').innerText(), 'input.xyz');
    // The Torque package and the other downloads come after the map.
    await page.waitForFunction(() => document.body.dataset.extras === '3', null, { timeout: 30_000 });

    // With a level on the page, its downloads and Convert again join the stops.
    const afterStops = await tabStops(page);
    const after = afterStops.map((s) => s.key);
    for (const k of ['download-map', 'download-torque', 'convert', 'warnings-title']) assert.ok(after.includes(k), `${k} is a Tab stop: ${after}`);
    for (const s of afterStops) assert.ok(s.ring && s.width >= 10 && s.height >= 10, `${s.key} shows a focus ring`);
    await tabTo(page, 'download-map');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.keyboard.press('Enter')]);
    assert.equal(dl.suggestedFilename(), 'input.map');

    // Settings: type an offset, pick a side, turn Torque off, convert again: all keys.
    const offset = Number(await page.locator('#fig-offset').getAttribute('data-value'));
    await tabTo(page, 'offset');
    await page.keyboard.press('Control+A');
    await page.keyboard.type('@0.2');
    await tabTo(page, 'side');
    await page.keyboard.press('ArrowDown');
    assert.equal(await page.locator('select[name=side]').inputValue(), 'intrude');
    await tabTo(page, 'torque');
    await page.keyboard.press(' ');
    assert.equal(await page.locator('input[name=torque]').isChecked(), false);
    await tabTo(page, 'convert');
    await page.keyboard.press('Enter');
    await page.waitForFunction(() => document.body.dataset.run === '4' && document.body.dataset.state === 'done', null, { timeout: 30_000 });
    const doubled = Number(await page.locator('#fig-offset').getAttribute('data-value'));
    assert.ok(Math.abs(doubled / offset - 2) < 1e-6, `offset @0.2 is twice @0.1: ${offset} -> ${doubled}`);
    const url = new URL(page.url());
    assert.equal(url.searchParams.get('side'), 'intrude');
    assert.equal(url.searchParams.get('torque'), '0');
    assert.ok(await page.locator('#download-torque').isHidden(), 'no Torque package when it is off');

    // The view: arrows rotate, + zooms, Home resets; then the points box and Reset view.
    await tabTo(page, 'canvas');
    const start = await camera(page);
    await page.keyboard.press('ArrowLeft');
    const turned = await camera(page);
    assert.ok(turned[0] > start[0], `ArrowLeft turns the view: yaw ${start[0]} -> ${turned[0]}`);
    await page.keyboard.press('+');
    assert.ok((await camera(page))[2] < turned[2], '+ zooms in');
    await page.keyboard.press('Home');
    assert.deepEqual(await camera(page), start, 'Home resets the view');
    await page.keyboard.press('ArrowRight');
    await tabTo(page, 'show-points');
    await page.keyboard.press(' ');
    assert.equal(await page.locator('#show-points').isChecked(), true);
    await tabTo(page, 'reset-view');
    await page.keyboard.press('Enter');
    assert.deepEqual(await camera(page), start, 'Reset view resets the view');

    // New files redraw the file list: a keyboard user on a row's Remove keeps the focus
    // there (CI 2026-12-17 lost it to the page's body). Cancel comes after the list.
    await tabTo(page, 'file-0-remove');
    await page.setInputFiles('#files', { name: 'large.xyz', mimeType: 'text/plain', buffer: pitPoints(500) });
    // Running from the moment the file is given, but its row and Cancel come once it
    // has been read: wait for both, so that the Tabs below walk the new list.
    await page.waitForSelector('body[data-state=running]');
    await page.waitForSelector('#file-list li[data-name="large.xyz"]');
    await page.waitForSelector('#cancel:not([hidden])');
    assert.equal((await focused(page))?.key, 'file-0-remove', 'the focus stays on the redrawn row');
    // (past the file list's controls: the file just given, its Remove and placement, Add files)
    for (let i = 0; i < 6; i++) {
      await page.keyboard.press('Tab');
      const key = (await focused(page))?.key ?? '';
      if (!key.startsWith('file-') && key !== 'add') break;
    }
    assert.equal((await focused(page))?.key, 'cancel');
    assert.ok((await focused(page)).ring, 'Cancel shows a focus ring');
    await page.keyboard.press('Enter');
    await page.waitForSelector('body[data-state=cancelled]', { timeout: 10_000 });
  } finally {
    await b.close();
  }
});

/** The part of `box` inside the viewport's height, in pixels. */
const onScreen = (box, height) => Math.min(box.bottom, height) - Math.max(box.top, 0);

async function layout(page) {
  return page.evaluate(() => {
    const box = (id) => document.getElementById(id).getBoundingClientRect().toJSON();
    const panel = box('results');
    const figures = [...document.querySelectorAll('#figures dd, #results .downloads .button:not([hidden])')].map((e) => {
      const r = e.getBoundingClientRect();
      return { id: e.id, right: r.right, overflow: e.scrollWidth - e.clientWidth };
    });
    return {
      width: innerWidth,
      height: innerHeight,
      scrollWidth: document.documentElement.scrollWidth,
      // The window's scroll and the side column's (it scrolls by itself on a wide screen).
      scrollY: scrollY + document.querySelector('.side').scrollTop,
      errors: box('errors'),
      canvas: box('canvas'),
      panel,
      figures,
    };
  });
}

for (const viewport of [
  { width: 1280, height: 800 },
  { width: 390, height: 844 },
]) {
  test(`at ${viewport.width}x${viewport.height} the errors and the view are on screen, nothing runs off it`, TIMEOUT, async () => {
    const b = await browser({ viewport });
    try {
      const { page } = b;
      await page.goto(`${site.url}/?backend=webgl2`);
      await pageReady(page);
      const broken = { name: `${LONG_NAME}.dxf`, mimeType: 'application/dxf', buffer: BROKEN_DXF };
      const errorOnScreen = (l, when) => {
        assert.ok(l.errors.height > 20, `the error shows ${when}`);
        const where = `${Math.round(l.errors.top)}..${Math.round(l.errors.bottom)} of ${l.height}`;
        assert.ok(l.errors.top >= 0 && l.errors.bottom <= l.height, `the whole error is on screen ${when} (${where})`);
        assert.ok(l.errors.bottom + l.scrollY <= l.height, `the error is on the first screen ${when}, not below the fold`);
        const seen = Math.round(onScreen(l.canvas, l.height));
        assert.ok(seen >= 150, `the view is on screen with the error ${when} (${seen} px of it)`);
        assert.ok(l.scrollWidth <= l.width, `no sideways scrolling ${when}: ${l.scrollWidth} px`);
      };

      // A new user's first file fails.
      await page.setInputFiles('#files', broken);
      assert.equal(await settled(page), 'error');
      errorOnScreen(await layout(page), 'on a fresh page');

      const input = await fixture(page);
      await page.setInputFiles('#files', { ...input, name: `${LONG_NAME}.xyz` });
      assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
      let l = await layout(page);
      await page.screenshot({ path: path.join(OUTPUT, `level-${viewport.width}.png`), fullPage: true });
      assert.ok(l.scrollWidth <= l.width, `no sideways scrolling: ${l.scrollWidth} px wide on a ${l.width} px screen`);
      for (const f of l.figures) {
        assert.ok(f.right <= l.panel.right + 0.5 && f.overflow <= 0, `${f.id || 'a download'} stays inside the Level panel`);
      }
      assert.equal(await page.locator('#fig-files').innerText(), `${LONG_NAME}.xyz`);
      const viewTop = l.canvas.top + l.scrollY;
      assert.ok(viewTop <= l.height - 200, `the view starts on the first screen (at ${Math.round(viewTop)} px)`);
      assert.ok(l.canvas.height >= 250, `the view is big enough to see (${Math.round(l.canvas.height)} px high)`);

      // Then one fails after a level was shown.
      await page.setInputFiles('#files', broken);
      assert.equal(await settled(page), 'error');
      await page.screenshot({ path: path.join(OUTPUT, `error-${viewport.width}.png`) });
      errorOnScreen(await layout(page), 'after a level');
    } finally {
      await b.close();
    }
  });
}

/** Share of the read-back view that is not background. */
const drawnShare = (page) =>
  page.evaluate(async () => {
    const px = await window.quarry.viewer.read_pixels();
    let drawn = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (px[i] !== px[0] || px[i + 1] !== px[1] || px[i + 2] !== px[2]) drawn += 1;
    }
    return drawn / (px.length / 4);
  });

test('a failed or cancelled conversion leaves no earlier level on the page', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    const level = async () => {
      await page.setInputFiles('#files', await fixture(page));
      assert.equal(await settled(page), 'done');
      assert.ok(await page.locator('#results').isVisible());
      assert.ok(await page.locator('#download-map').getAttribute('href'));
      assert.ok((await drawnShare(page)) > 0.1, 'the level is in the view');
    };
    const gone = async (what) => {
      assert.ok(await page.locator('#results').isHidden(), `no figures after ${what}`);
      assert.equal(await page.locator('#download-map').getAttribute('href'), null, `no download after ${what}`);
      assert.equal(await page.locator('#figures dd').count(), 0);
      assert.ok(await page.locator('#empty').isVisible(), `the view says it is empty after ${what}`);
      assert.equal(await drawnShare(page), 0, `nothing drawn after ${what}`);
      assert.equal(await page.evaluate(() => window.quarry.last), null);
    };
    await page.goto(`${site.url}/?backend=webgl2`);
    await pageReady(page);

    await level();
    await page.setInputFiles('#files', { name: 'broken.dxf', mimeType: 'application/dxf', buffer: BROKEN_DXF });
    assert.equal(await settled(page), 'error');
    assert.match(await page.locator('#status').innerText(), /^Conversion failed/);
    await gone('a failed conversion');

    await level();
    await page.setInputFiles('#files', { name: 'large.xyz', mimeType: 'text/plain', buffer: pitPoints(500) });
    await page.waitForSelector('body[data-state=running]');
    await page.click('#cancel');
    await page.waitForSelector('body[data-state=cancelled]');
    assert.equal(await page.locator('#status').innerText(), 'Cancelled.');
    await gone('Cancel');
  } finally {
    await b.close();
  }
});

/** `12.3 cm²` -> value in metres (squared), for comparing with a figure's data-value. */
function metres(text) {
  const m = text.match(/^([\d,.]+) (mm|cm|m|km)(²?)/);
  assert.ok(m, `a number with a unit: ${text}`);
  const per = { mm: 1e-3, cm: 1e-2, m: 1, km: 1e3 }[m[2]];
  return Number(m[1].replace(/,/g, '')) * (m[3] ? per * per : per);
}

test("messages speak the page's words; bad links are named and fall back; tiny figures keep their digits", TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&grid=40&offset=abc&side=sideways&torque=maybe&max_edge=@4`);
    await pageReady(page);

    const notices = await page.locator('#notices').innerText();
    for (const part of ['offset=abc', 'Offset', '@0.1', 'side=sideways', 'Side', 'auto', 'torque=maybe']) {
      assert.ok(notices.includes(part), `the notice names ${part}: ${notices}`);
    }
    assert.equal(await page.locator('input[name=offset]').inputValue(), '@0.1');
    assert.equal(await page.locator('select[name=side]').inputValue(), 'auto', 'never blank');
    assert.equal(await page.locator('input[name=max_edge]').inputValue(), '@4', 'good values are kept');
    assert.equal(await page.locator('input[name=torque]').isChecked(), true);
    let url = new URL(page.url());
    assert.equal(url.searchParams.get('offset'), '@0.1');
    assert.equal(url.searchParams.get('side'), 'auto');
    assert.equal(url.searchParams.get('torque'), '1');
    assert.equal(url.searchParams.get('max_edge'), '@4');
    // The page's choices are the core's words.
    const choices = await page.evaluate(() =>
      [...document.querySelectorAll('#settings-fields fieldset select option')].map((o) => {
        const key = o.parentElement.name;
        const f = window.quarry.settings.byKey.get(key);
        // The null word ("none", "auto") stands for null, as the converter takes it.
        const value = f.null && o.value === f.null ? null : o.value;
        return [key, o.value, window.quarry.checkSetting(key, value) ?? null];
      }),
    );
    for (const [name, value, why] of choices) assert.equal(why, null, `${name}=${value} is a setting the converter knows`);

    // A value the converter cannot parse is named by its field before anything runs.
    await page.fill('input[name=offset]', 'abc');
    await page.click('#demo');
    await page.waitForSelector('body[data-state=error]');
    let error = await page.locator('#errors').innerText();
    assert.match(error, /Offset 'abc'/);
    assert.equal(await page.locator('input[name=offset]').getAttribute('aria-invalid'), 'true');
    assert.equal(await run(page), 0, 'nothing was converted');

    // The core's settings errors, worded as the page's fields.
    await page.fill('input[name=offset]', '0.00001');
    await page.click('#demo');
    assert.equal(await settled(page), 'error');
    error = await page.locator('#errors').innerText();
    assert.ok(!error.includes('--'), `no command-line flags on the page: ${error}`);
    assert.ok(!error.includes('the file'), `a setting is not blamed on the file: ${error}`);
    assert.match(error, /Raise Offset under Settings \(now 0\.00001\)/);
    assert.equal(await page.locator('input[name=offset]').getAttribute('aria-invalid'), 'true');

    await page.fill('input[name=offset]', '@0.1');
    await page.selectOption('select[name=mesh]', 'keep');
    await page.click('#demo');
    assert.equal(await settled(page), 'error');
    error = await page.locator('#errors').innerText();
    assert.ok(!error.includes('--'), error);
    assert.match(error, /Set Mesh under Settings \(now keep\) to Delaunay/);

    // A 1 cm pit at 2,000 units per metre: figures with their digits and units.
    await page.selectOption('select[name=mesh]', 'auto');
    await page.fill('input[name=scale]', '2000');
    await page.setInputFiles('#files', { name: 'tiny.xyz', mimeType: 'text/plain', buffer: pitPoints(6, 0.002, 0.0005) });
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    for (const key of ['area', 'offset', 'dimensions', 'scale']) {
      const text = await page.locator(`#fig-${key}`).innerText();
      assert.ok(!/(^|\s)0 (mm|cm|m|km)/.test(text), `${key} is not shown as 0: ${text}`);
    }
    for (const key of ['area', 'offset']) {
      const text = await page.locator(`#fig-${key}`).innerText();
      const value = Number(await page.locator(`#fig-${key}`).getAttribute('data-value'));
      assert.ok(Math.abs(metres(text) / value - 1) < 0.01, `${key} ${text} shows ${value} to 3 digits`);
    }
    const dims = (await page.locator('#fig-dimensions').getAttribute('data-value')).split(' ').map(Number);
    const shown = (await page.locator('#fig-dimensions').innerText()).match(/[\d.,]+/g).map(Number);
    const unit = metres(`1 ${(await page.locator('#fig-dimensions').innerText()).split(' ').pop()}`);
    dims.forEach((d, i) => assert.ok(d === 0 || Math.abs((shown[i] * unit) / d - 1) < 0.01, `dimension ${i}: ${shown[i]} for ${d}`));
    assert.match(await page.locator('#fig-scale').innerText(), /^2,000 units per m$/);
    url = new URL(page.url());
    assert.equal(url.searchParams.get('scale'), '2000');
  } finally {
    await b.close();
  }
});

test('after a forced GPU device loss the view runs on WebGL2 and still turns with the mouse and keys', TIMEOUT, async (t) => {
  const b = await browser();
  try {
    const { page } = b;
    // WebGPU first: headless Chromium destroys a WebGPU device at its first frame on a
    // canvas (views.test.mjs), so the first device is WebGPU off screen, taken away by
    // `device.destroy()`; the view recovers on WebGL2, and a second loss (a lost WebGL
    // context) once more.
    await page.goto(`${site.url}/?backend=webgpu-offscreen&demo=pit&grid=40`);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    await pageReady(page);
    const view = () => viewHash(page);
    for (let loss = 1; loss <= 2; loss++) {
      const before = await page.evaluate(() => [window.quarry.viewer.backend(), window.quarry.viewer.recoveries()]);
      t.diagnostic(`loss ${loss}: the view runs on ${before[0]} after ${before[1]} recoveries`);
      assert.equal(before[0], loss === 1 ? 'webgpu' : 'webgl2', 'WebGPU, then WebGL2 after the first loss');
      await page.evaluate(() => window.quarry.viewer.lose_device());
      await page.waitForFunction((n) => window.quarry.viewer.recoveries() > n && !window.quarry.viewer.is_lost(), before[1], { timeout: 15_000 });
      assert.equal(await page.evaluate(() => window.quarry.viewer.backend()), 'webgl2');
      assert.match(await page.locator('#backend').innerText(), /3D view: WebGL2 \((WebGPU device was lost|GPU device was reset)\)/);
      assert.ok(await page.locator('#canvas').count() === 1, 'one canvas, in the old one\'s place');

      const box = await page.locator('#canvas').boundingBox();
      const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
      const start = await camera(page);
      const shown = await view();
      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.mouse.move(cx + 120, cy + 30, { steps: 5 });
      await page.mouse.up();
      const dragged = await camera(page);
      assert.ok(Math.abs(dragged[0] - start[0]) > 0.5, `dragging turns the recovered view: yaw ${start[0]} -> ${dragged[0]}`);
      assert.notEqual(await view(), shown, 'and it draws the turned view');
      // The click of the drag focused the canvas: keys turn it too.
      await page.keyboard.press('ArrowLeft');
      assert.ok((await camera(page))[0] > dragged[0], 'ArrowLeft turns the recovered view');
      await page.mouse.wheel(0, -400);
      assert.ok((await camera(page))[2] < dragged[2], 'the wheel zooms the recovered view');
    }
  } finally {
    await b.close();
  }
});

test('the view colours the surface by height or by slope, with a legend, or shows the brushes exploded; the URL keeps the choice', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&grid=40&demo=pit`);
    await pageReady(page);
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    await page.evaluate(() => window.quarry.requestRender());
    const byHeight = await viewHash(page);
    assert.equal(await page.locator('#legend').getAttribute('data-color'), 'height');
    const [low, high] = [await page.locator('#legend-low').innerText(), await page.locator('#legend-high').innerText()];
    assert.match(low, /^-?[\d.,]+ (mm|cm|m)$/);
    assert.match(high, /^-?[\d.,]+ (mm|cm|m)$/);
    assert.notEqual(low, high, 'the pit has a depth');

    await page.selectOption('#color', 'slope');
    const bySlope = await viewHash(page);
    assert.notEqual(bySlope, byHeight, 'the slope colours differ from the height colours');
    assert.equal(await page.locator('#legend-low').innerText(), '0° flat');
    assert.equal(await page.locator('#legend-high').innerText(), '90° wall');
    assert.equal(new URL(page.url()).searchParams.get('color'), 'slope');
    await page.screenshot({ path: path.join(OUTPUT, 'view-slope.png') });

    await page.selectOption('#color', 'height');
    assert.equal(await viewHash(page), byHeight, 'back to the height colours, the same pixels');
    assert.equal(new URL(page.url()).searchParams.get('color'), null);

    // The brushes, exploded: another picture of the same level, the camera kept; and back.
    const cameraBefore = await camera(page);
    await page.selectOption('#layer', 'brushes');
    await page.waitForSelector('#canvas[data-layer=brushes]', { timeout: 30_000 });
    const prisms = Number(await page.locator('#fig-prisms').getAttribute('data-value'));
    assert.equal(Number(await page.locator('#canvas').getAttribute('data-brushes')), prisms, 'every surface brush drawn');
    assert.deepEqual(await camera(page), cameraBefore, 'the camera stays');
    await page.evaluate(() => window.quarry.requestRender());
    const byBrushes = await viewHash(page);
    assert.notEqual(byBrushes, byHeight, 'the brushes are not the surface');
    assert.equal(new URL(page.url()).searchParams.get('layer'), 'brushes');
    await page.screenshot({ path: path.join(OUTPUT, 'view-brushes.png') });
    await page.selectOption('#layer', 'surface');
    await page.waitForSelector('#canvas[data-layer=surface]');
    assert.equal(await viewHash(page), byHeight, 'back to the surface, the same pixels');
    assert.equal(new URL(page.url()).searchParams.get('layer'), null);

    // A link with color=slope opens in slope colours.
    await page.goto(`${site.url}/?backend=webgl2&grid=40&demo=pit&color=slope`);
    await pageReady(page);
    assert.equal(await settled(page, 60_000), 'done');
    assert.equal(await page.locator('#color').inputValue(), 'slope');
    assert.equal(await page.locator('#legend-low').innerText(), '0° flat');
  } finally {
    await b.close();
  }
});
