// Several input files (issue 10): each listed with what the converter read from it, each
// removable, more added, each placed into the global frame by the thesis's 4-point frame
// or by reference pairs, with the residuals shown. Headless Chromium (run.sh).

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { browser, pageReady, pitPoints, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
let site;

before(async () => {
  site = await server('QUARRY_URL');
});

after(() => site?.stop());

/** A 30 x 30 pit cut in two files of 450 points; the second moved by (dx, dy) in its own frame. */
function halves(dx, dy) {
  const lines = pitPoints(30).toString().trim().split('\n');
  const moved = lines.slice(450).map((l) => {
    const [x, y, z] = l.split(' ').map(Number);
    return `${x + dx} ${y + dy} ${z}`;
  });
  return [
    { name: 'west.xyz', mimeType: 'text/plain', buffer: Buffer.from(`${lines.slice(0, 450).join('\n')}\n`) },
    { name: 'east.xyz', mimeType: 'text/plain', buffer: Buffer.from(`${moved.join('\n')}\n`) },
  ];
}

const run = (page) => page.evaluate(() => Number(document.body.dataset.run ?? 0));
const rows = (page) =>
  page.evaluate(() =>
    [...document.querySelectorAll('#file-list li')].map((li) => {
      const read = li.querySelector('.file-read');
      return { name: li.dataset.name, vertices: Number(read.dataset.vertices ?? -1), text: read.textContent };
    }),
  );
const dims = async (page) => (await page.locator('#fig-dimensions').getAttribute('data-value')).split(' ').map(Number);

async function nextRun(page, before) {
  await page.waitForFunction((n) => Number(document.body.dataset.run) > n, before, { timeout: 30_000 });
  return settled(page, 60_000);
}

test('several files are listed with what was read, removed, added and placed by a frame or pairs', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&grid=40`);
    await pageReady(page);
    const [west, east] = halves(0, 0);
    await page.setInputFiles('#files', [west, east]);
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    let r = await rows(page);
    assert.deepEqual(r.map((x) => [x.name, x.vertices]), [['west.xyz', 450], ['east.xyz', 450]]);
    assert.match(r[0].text, /^points: 450 points, 0 faces kept/);
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '900');

    // Remove one: the other converts alone.
    let n = await run(page);
    await page.click('#file-1-remove');
    assert.equal(await nextRun(page, n), 'done', await page.locator('#errors').innerText());
    assert.deepEqual((await rows(page)).map((x) => x.name), ['west.xyz']);
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '450');

    // Add the other half again, this time in its own frame 1000 m east, 2000 m north.
    const [, farEast] = halves(1000, 2000);
    n = await run(page);
    await page.setInputFiles('#add-files', farEast);
    assert.equal(await nextRun(page, n), 'done', await page.locator('#errors').innerText());
    assert.deepEqual((await rows(page)).map((x) => x.name), ['west.xyz', 'east.xyz']);
    assert.ok((await dims(page))[0] > 1000, `unplaced, the halves lie 1 km apart: ${await dims(page)}`);

    // A frame typed wrong is named before anything runs.
    await page.click('#file-1-placement');
    await page.selectOption('#file-1-mode', 'frame');
    await page.fill('#file-1-place', '1000 2000');
    n = await run(page);
    await page.click('#convert');
    await page.waitForSelector('body[data-state=error]');
    assert.match(await page.locator('#errors').innerText(), /east\.xyz: Frame: give 4 lines of x y z/);
    assert.equal(await run(page), n, 'nothing was converted');

    // The thesis's frame: local coordinates of the global origin and of the unit points.
    await page.fill('#file-1-place', '1000 2000 0\n1001 2000 0\n1000 2001 0\n1000 2000 1');
    await page.click('#convert');
    assert.equal(await nextRun(page, n), 'done', await page.locator('#errors').innerText());
    const placed = await dims(page);
    assert.ok(Math.abs(placed[0] - 29) < 0.5 && Math.abs(placed[1] - 29) < 0.5, `the frame puts the halves together: ${placed}`);
    r = await rows(page);
    assert.match(r[1].text, /placed by its frame/);

    // Reference pairs: four points of the east half, in its frame and in the global one.
    await page.selectOption('#file-1-mode', 'pairs');
    await page.fill('#file-1-place', '1015 2000 0  15 0 0\n1029 2000 0  29 0 0\n1015 2029 0  15 29 0\n1020 2010 5  20 10 5');
    n = await run(page);
    await page.click('#convert');
    assert.equal(await nextRun(page, n), 'done', await page.locator('#errors').innerText());
    const paired = await dims(page);
    assert.ok(Math.abs(paired[0] - placed[0]) < 1e-3 && Math.abs(paired[1] - placed[1]) < 1e-3, `${paired} = ${placed}`);
    r = await rows(page);
    assert.match(r[1].text, /placed by (affine|similarity), 4 pairs, residuals rms [\d.e-]+, max [\d.e-]+/);
  } finally {
    await b.close();
  }
});

test('reference pairs are picked in the view: a point of the file, then the same spot in the level', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&grid=40`);
    await pageReady(page);
    // The same 30 x 30 pit twice: east.xyz turned a quarter about z and moved, in its own frame.
    const west = pitPoints(30).toString().trim().split('\n').map((l) => l.split(' ').map(Number));
    const turn = ([x, y, z]) => [45 - y, x + 5, z + 3];
    const east = west.map(turn);
    const file = (name, pts) => ({ name, mimeType: 'text/plain', buffer: Buffer.from(`${pts.map((p) => p.join(' ')).join('\n')}\n`) });
    await page.setInputFiles('#files', [file('west.xyz', west), file('east.xyz', east)]);
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '1800', 'unplaced, both pits are kept');

    await page.click('#file-1-placement');
    await page.selectOption('#file-1-mode', 'pairs');
    assert.ok(await page.locator('#file-1-pick-local').isVisible());
    assert.equal(await page.locator('#file-1-pick-global').isDisabled(), false, 'a level is shown');
    const canvas = await page.locator('#canvas').boundingBox();
    const clickAt = async ([x, y, z]) => {
      const at = await page.evaluate(([a, b, c]) => [...quarry.viewer.screen_of(a, b, c)], [x, y, z]);
      assert.equal(at.length, 2, `(${x}, ${y}, ${z}) is in view`);
      await page.mouse.click(canvas.x + at[0], canvas.y + at[1]);
    };
    const pickState = (which) => page.waitForFunction((w) => (document.body.dataset.pick ?? '') === w, which, { timeout: 30_000 });
    const origin = await page.evaluate(() => [...quarry.last.stats.origin]);

    // A click on no point says so and keeps waiting.
    await page.click('#file-1-pick-local');
    await pickState('local');
    await page.mouse.click(canvas.x + 3, canvas.y + 3);
    assert.match(await page.locator('#pick-status').innerText(), /No point there: click on a point of east\.xyz/);
    // Esc leaves picking: nothing was added.
    await page.keyboard.press('Escape');
    await pickState('');
    assert.equal(await page.inputValue('#file-1-place'), '');

    // Four pairs: grid corners and the pit's deepest point, in east's frame, then in the level.
    const picks = [0, 870, 29, 465];
    for (const [k, idx] of picks.entries()) {
      await page.click('#file-1-pick-local');
      await pickState('local');
      await page.waitForFunction(() => /Click a point of east\.xyz \(900 points/.test(document.getElementById('pick-status').textContent));
      // The file's own points are shown relative to its first point.
      await clickAt(east[idx].map((v, a) => v - east[0][a]));
      await pickState('global');
      assert.match(await page.locator('#pick-status').innerText(), new RegExp(`Pair ${k + 1}: .* in east\\.xyz\\. Now pick the same spot in the level`));
      await clickAt(west[idx].map((v, a) => v - origin[a]));
      await pickState('');
      assert.match(await page.locator('#pick-status').innerText(), new RegExp(`Pair ${k + 1} complete \\(${k + 1} of at least 3\\)`));
    }
    // The pairs are the points' exact coordinates, east's then west's.
    const lines = (await page.inputValue('#file-1-place')).trim().split('\n').map((l) => l.trim().split(/\s+/).map(Number));
    const want = picks.map((i) => [...east[i], ...west[i]]);
    assert.deepEqual(lines.map((l) => l.length), [6, 6, 6, 6]);
    for (const [k, l] of lines.entries()) {
      assert.ok(l.every((v, a) => Math.abs(v - want[k][a]) < 1e-9), `pair ${k + 1}: ${l} is ${want[k]}`);
    }
    assert.ok(!/\d{14}/.test(await page.inputValue('#file-1-place')), 'no rounding noise in the text');

    // Placed by them, the two pits fall on each other: every east point merges with its west twin.
    const n = await run(page);
    await page.click('#convert');
    assert.equal(await nextRun(page, n), 'done', await page.locator('#errors').innerText());
    const r = await rows(page);
    const m = r[1].text.match(/placed by (affine|similarity), 4 pairs, residuals rms ([\d.e+-]+), max ([\d.e+-]+)/);
    assert.ok(m, r[1].text);
    assert.ok(Number(m[3]) < 1e-6, `residuals ${m[2]}, ${m[3]}`);
    assert.equal(await page.locator('#fig-points').getAttribute('data-value'), '900', r[1].text);
  } finally {
    await b.close();
  }
});
