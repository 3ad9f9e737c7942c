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
