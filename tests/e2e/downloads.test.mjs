// The level's downloads besides the map (issue 10): surface and points (PLY), the
// report (text and JSON), one .zip of everything; the thesis-style table of figures and
// run times; a browser notification when a conversion finishes. Headless Chromium (run
// by tests/e2e/run.sh).

import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, browser, download, pageReady, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
let site;

before(async () => {
  site = await server('QUARRY_URL');
  fs.mkdirSync(OUTPUT, { recursive: true });
});

after(() => site?.stop());

/** The entries of a .zip as {name: bytes} (Python's zipfile reads it: an independent reader). */
function unzip(bytes) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-zip-'));
  try {
    const file = path.join(dir, 'all.zip');
    fs.writeFileSync(file, bytes);
    const out = execFileSync('python3', [
      '-c',
      'import base64, json, sys, zipfile\nz = zipfile.ZipFile(sys.argv[1])\nassert z.testzip() is None\n' +
        'print(json.dumps({n: base64.b64encode(z.read(n)).decode() for n in z.namelist()}))',
      file,
    ], { maxBuffer: 256 << 20 });
    return Object.fromEntries(Object.entries(JSON.parse(out)).map(([k, v]) => [k, Buffer.from(v, 'base64')]));
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

/** A binary PLY's header: {vertex, face} counts and the comment lines. */
function plyHeader(bytes) {
  const end = bytes.indexOf('end_header\n');
  assert.ok(end > 0, 'a PLY header');
  const head = bytes.subarray(0, end).toString('latin1');
  assert.match(head, /^ply\nformat binary_little_endian 1\.0\n/);
  const count = (el) => Number(head.match(new RegExp(`element ${el} (\\d+)`))?.[1] ?? 0);
  return { vertex: count('vertex'), face: count('face'), comments: head.match(/^comment .*$/gm) ?? [], body: bytes.length - end - 11 };
}

test('surface, points, report and a zip of everything download; the table and a notification tell the run', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    // A stand-in for the browser's notifications: records what the page shows.
    await page.addInitScript(() => {
      window.shownNotes = [];
      window.Notification = class {
        static permission = 'default';
        static requestPermission() {
          window.Notification.permission = 'granted';
          return Promise.resolve('granted');
        }
        constructor(title, opts) {
          window.shownNotes.push({ title, body: opts?.body ?? '' });
        }
      };
    });
    await page.goto(`${site.url}/?backend=webgl2&grid=40&notify_ms=0`);
    await pageReady(page);
    await page.check('#notify');
    await page.waitForFunction(() => window.Notification.permission === 'granted');
    await page.click('#demo');
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    await page.waitForFunction(() => document.body.dataset.extras === document.body.dataset.run, null, { timeout: 60_000 });
    const fig = async (key) => Number(await page.locator(`#fig-${key}`).getAttribute('data-value'));
    const [points, faces, brushes] = [await fig('points'), await fig('faces'), await fig('brushes')];
    assert.equal(points, 1600);

    const surface = await download(page, '#download-surface');
    assert.equal(surface.name, 'demo-pit-surface.ply');
    const sh = plyHeader(surface.bytes);
    assert.ok(sh.vertex > 0 && sh.vertex <= points, `the surface's vertices are points: ${sh.vertex} of ${points}`);
    // The surface written is the one the brushes were made of: simplified to the
    // tolerance (the page's Simplified figure) from the survey surface's faces.
    const simplified = (await fig('simplified')) ?? faces;
    assert.ok(simplified <= faces, `simplified ${simplified} of ${faces}`);
    assert.equal(sh.face, simplified, 'the faces the page counts');
    assert.equal(sh.body, sh.vertex * 24 + sh.face * 13, 'double x y z, then uchar 3 + 3 ints per face');
    assert.ok(sh.comments.some((c) => /^comment quarry origin -?[\d.e-]+ -?[\d.e-]+ -?[\d.e-]+$/.test(c)), sh.comments.join('\n'));
    // The same surface as OBJ (absolute file units) and binary glTF (origin-relative f32).
    const obj = await download(page, '#download-surface-obj');
    assert.equal(obj.name, 'demo-pit-surface.obj');
    const lines = obj.bytes.toString('utf8').split('\n');
    assert.equal(lines.filter((l) => l.startsWith('v ')).length, sh.vertex, 'OBJ: every vertex');
    assert.equal(lines.filter((l) => l.startsWith('f ')).length, sh.face, 'OBJ: every face');
    const glb = (await download(page, '#download-surface-glb')).bytes;
    assert.equal(glb.subarray(0, 4).toString('latin1'), 'glTF');
    assert.equal(glb.readUInt32LE(8), glb.length, 'glb: its length');
    const gltf = JSON.parse(glb.subarray(20, 20 + glb.readUInt32LE(12)).toString('utf8'));
    assert.equal(gltf.accessors[0].count, sh.vertex, 'glb: every vertex');
    assert.equal(gltf.accessors[1].count, sh.face * 3, 'glb: every face');
    assert.equal(gltf.asset.extras.origin.length, 3);
    const pts = plyHeader((await download(page, '#download-points')).bytes);
    assert.equal(pts.vertex, points);
    assert.equal(pts.face, 0);

    const report = await download(page, '#download-report');
    assert.equal(report.name, 'demo-pit-report.txt');
    const text = report.bytes.toString('utf8');
    assert.match(text, /^quarry-web .* - demo-pit\.xyz$/m);
    assert.match(text, /^Read 1600 points and 0 faces$/m);
    assert.ok(text.includes(`${brushes} brushes: `), text);
    assert.match(text, /Torque package of \d+ pieces/);
    // The geometry report of the survey surface follows (geometryinfo's sections).
    assert.match(text, /^Statistics of demo-pit\.xyz$/m);
    assert.match(text, new RegExp(`^Faces +${faces}$`, 'm'));
    assert.match(text, /^Volume +N\/A$/m);
    const json = JSON.parse((await download(page, '#download-report-json')).bytes.toString('utf8'));
    assert.equal(json.stats.brushes, brushes);
    assert.equal(json.stats.points, points);
    assert.equal(json.stats.geometry.faces, faces);
    assert.equal(json.stats.geometry.closed, false);
    assert.deepEqual(json.files, ['demo-pit.xyz']);
    assert.equal(json.options.name, 'demo-pit');
    assert.ok(json.stats.torque_pieces > 0, 'the package was made before the report');

    const all = await download(page, '#download-all');
    assert.equal(all.name, 'demo-pit-all.zip');
    const entries = unzip(all.bytes);
    assert.deepEqual(Object.keys(entries), [
      'demo-pit.map',
      'demo-pit-torque.zip',
      'demo-pit-surface.ply',
      'demo-pit-surface.obj',
      'demo-pit-surface.glb',
      'demo-pit-points.ply',
      'demo-pit-report.txt',
      'demo-pit-report.json',
    ]);
    const map = await download(page, '#download-map');
    assert.ok(entries['demo-pit.map'].equals(map.bytes), 'the zip holds the same .map');
    assert.ok(entries['demo-pit-torque.zip'].equals((await download(page, '#download-torque')).bytes), 'and the same package');
    assert.ok(entries['demo-pit-surface.ply'].equals(surface.bytes));
    assert.ok(entries['demo-pit-surface.obj'].equals(obj.bytes) && entries['demo-pit-surface.glb'].equals(glb));

    // The thesis's table: the figures beside each tool's run time.
    const table = await page.evaluate(() =>
      [...document.querySelectorAll('#timings-body tr')].map((tr) => [...tr.children].map((c) => c.textContent)),
    );
    assert.deepEqual(table.map((r) => r[0]), ['Points', 'Faces', 'Dimensions', 'Surface area', 'Brushes']);
    assert.equal(table[0][1], '1,600');
    assert.equal(table[4][1], brushes.toLocaleString('en-US'));
    assert.deepEqual(table.map((r) => r[2]), [
      'dx2points (read)',
      'points2tss (combine, mesh, orient)',
      'tss2map (simplify, brushes, write)',
      'Torque package',
      'Total',
    ]);
    const ms = await page.evaluate(() => [...document.querySelectorAll('#timings-body td[data-ms]')].map((td) => Number(td.dataset.ms)));
    assert.ok(ms.every((x) => x >= 0) && ms[4] >= ms[0] + ms[1] + ms[2] + ms[3] - 1, `the total is at least the sum: ${ms}`);
    assert.ok(ms[3] > 0, 'the Torque package time is in');

    const notes = await page.evaluate(() => window.shownNotes);
    assert.equal(notes.length, 1, JSON.stringify(notes));
    assert.equal(notes[0].title, 'Quarry: the level is ready');
    assert.ok(notes[0].body.includes(`${brushes.toLocaleString('en-US')} brushes`), notes[0].body);
    await page.screenshot({ path: path.join(OUTPUT, 'downloads.png'), fullPage: true });

    // A conversion that fails takes every download away.
    await page.fill('input[name=offset]', '0.00001');
    await page.click('#demo');
    assert.equal(await settled(page), 'error');
    for (const id of ['download-all', 'download-surface', 'download-surface-obj', 'download-surface-glb', 'download-points', 'download-report', 'download-report-json']) {
      assert.ok(await page.locator(`#${id}`).isHidden(), `${id} is gone`);
    }
    assert.ok(await page.locator('#timings').isHidden());
  } finally {
    await b.close();
  }
});
