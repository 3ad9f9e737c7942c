// The walkthrough in headless Chromium (WebGL2): a Quake III player in the level's
// brushes, moved by the keyboard, turned by a drag, left with Escape; and its frame
// time on the pit scan's level, measured with the page's own clock (a figure, not
// an assertion: speed goals live in benchmarks).

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, ROOT, browser, server, settled, viewHash } from './lib.mjs';

const TIMEOUT = { timeout: 600_000 };
const SCAN = path.join(ROOT, '../shared/data/points/kirra_pit_cloud_semicolon.xyz');
let site;

before(async () => {
  site = await server('QUARRY_URL');
  fs.mkdirSync(OUTPUT, { recursive: true });
});

after(() => site?.stop());

/** The viewer's walk figures, by name. */
async function walkState(page) {
  const v = await page.evaluate(() => Array.from(window.quarry.viewer.walk_state()));
  if (!v.length) return null;
  const [x, y, z, standing, ticks, respawns, frameMs, frames, workMs, stuck, yaw, pitch, scale, drawn, triangles] = v;
  return { x, y, z, standing, ticks, respawns, frameMs, frames, workMs, stuck, yaw, pitch, scale, drawn, triangles };
}

/** Hold `key` on the focused canvas for `ms`. */
async function hold(page, key, ms) {
  await page.keyboard.down(key);
  await page.waitForTimeout(ms);
  await page.keyboard.up(key);
}

test('the walkthrough runs and turns on the demo pit, by keyboard alone, and Escape leaves it', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?demo=pit&grid=40&backend=webgl2`);
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    const orbit = await viewHash(page);
    assert.equal(await page.locator('#walk').isDisabled(), false, 'Walk is offered after a conversion');

    // Keyboard only: focus the button, Enter walks.
    await page.locator('#walk').focus();
    await page.keyboard.press('Enter');
    await page.waitForFunction(() => document.body.dataset.walk === '1', null, { timeout: 30_000 });
    assert.equal(await page.locator('#walk').getAttribute('aria-pressed'), 'true');
    assert.match(await page.locator('#walk-status').textContent(), /Esc: leave/);
    assert.ok(await page.evaluate(() => document.activeElement?.id === 'canvas'), 'the view takes the keys');

    // Spawned at the player start, it falls to the pit and stands.
    await page.waitForTimeout(1500);
    const start = await walkState(page);
    assert.equal(start.standing, 1, 'stands on the pit');
    assert.equal(start.stuck, 0);
    assert.ok(start.frames > 10, `${start.frames} frames drawn`);
    assert.ok(start.drawn > 0 && start.drawn <= start.triangles, `drew ${start.drawn} of ${start.triangles}`);

    // W runs forward (Quake III's 320 units a second, less the bench edges it meets).
    await hold(page, 'w', 1500);
    await page.waitForTimeout(500);
    const ran = await walkState(page);
    const moved = Math.hypot(ran.x - start.x, ran.y - start.y);
    assert.ok(moved > 150, `ran ${moved.toFixed(0)} units`);
    assert.equal(ran.standing, 1, 'stands again after the run');
    assert.equal(ran.respawns, 0, 'never fell out of the level');
    assert.equal(ran.stuck, 0, 'never inside a brush');

    await page.locator('#canvas').screenshot({ path: path.join(OUTPUT, 'walk-demo-pit.png') });

    // The left arrow turns; a drag on the view looks.
    await hold(page, 'ArrowLeft', 500);
    const turned = await walkState(page);
    assert.ok(turned.yaw - ran.yaw > 0.5, `turned ${(turned.yaw - ran.yaw).toFixed(2)} rad`);
    const box = await page.locator('#canvas').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2 + 100, { steps: 5 });
    await page.mouse.up();
    assert.ok((await walkState(page)).pitch < -0.2, 'dragging down looks down');

    const walking = await viewHash(page);
    assert.notEqual(walking, orbit, 'the view is the eye of the player');

    // Escape leaves: the orbit view as it was.
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => document.body.dataset.walk === '', null, { timeout: 10_000 });
    assert.equal(await walkState(page), null);
    assert.equal(await page.locator('#walk').textContent(), 'Walk');
    await page.waitForTimeout(200);
    assert.equal(await viewHash(page), orbit, 'the orbit view comes back unchanged');
  } finally {
    await b.close();
  }
});

test("the walkthrough's frame time on the pit scan's level", TIMEOUT, async (t) => {
  if (!fs.existsSync(SCAN)) {
    t.skip(`${SCAN} is absent (../shared/data): the scan's frame time is not measured`);
    return;
  }
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2`);
    await page.setInputFiles('#files', SCAN);
    assert.equal(await settled(page, 480_000), 'done', await page.locator('#errors').innerText());
    const brushes = Number(await page.locator('#fig-brushes').getAttribute('data-value'));
    await page.locator('#walk').click();
    await page.waitForFunction(() => document.body.dataset.walk === '1', null, { timeout: 60_000 });
    await page.waitForTimeout(1000);
    await hold(page, 'w', 3000);
    // Standing still after the run: the dynamic resolution has settled, and the last 120
    // frames are the settled ones.
    await page.waitForTimeout(6000);
    const s = await walkState(page);
    assert.equal(s.stuck, 0);
    assert.equal(s.respawns, 0, 'never fell out of the level');
    const figures = {
      brushes,
      frames: s.frames,
      mean_frame_interval_ms: Number(s.frameMs.toFixed(2)),
      frames_per_second: Number((1000 / s.frameMs).toFixed(1)),
      mean_work_ms: Number(s.workMs.toFixed(2)),
      ticks: s.ticks,
      // The dynamic resolution's share of each side of the canvas drawn at the end.
      render_scale: Number(s.scale.toFixed(3)),
      // Surface triangles the last frame drew, of all: the rest lay outside the view.
      drawn_triangles: s.drawn,
      surface_triangles: s.triangles,
      canvas: await page.evaluate(() => [document.getElementById('canvas').width, document.getElementById('canvas').height]),
    };
    assert.ok(s.scale >= 0.35 && s.scale <= 1, `render scale ${s.scale}`);
    assert.ok(s.drawn > 0 && s.drawn < s.triangles, `drew ${s.drawn} of ${s.triangles} surface triangles`);
    fs.writeFileSync(path.join(OUTPUT, 'walk-scan.json'), `${JSON.stringify(figures, null, 2)}\n`);
    t.diagnostic(`pit scan walkthrough: ${JSON.stringify(figures)}`);
  } finally {
    await b.close();
  }
});
