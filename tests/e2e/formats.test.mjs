// Every input format the CLI reads converts in the page, to the same .map bytes as the
// CLI writes from the same file (DXF, text points, OBJ, STL, PLY, LAS, LAZ, a Surpac
// STR/DTM pair dropped together). Real files from ../shared/data; the PLY is the
// page's own surface download. The native run is the CLI the Rust tests build
// (lib.mjs cliBinary: the newer of target/debug and target/release); without one, only the page's side.

import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { ROOT, browser, cliBinary, download, fnv1a64, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 600_000 };
const DATA = path.join(ROOT, '../shared/data');
const CLI = cliBinary();
let site;

before(async () => {
  site = await server('QUARRY_URL');
});

after(() => site?.stop());

/** Format, files (relative to ../shared/data), and what the page must read of them. */
const CASES = [
  { format: 'DXF 3DFACE', files: ['dxf/kirra_pitshell_3dface_r2000.dxf'], faces: 489 },
  { format: 'text x y z', files: ['points/pdal_gdal_grid_terrain.xyz'], points: 400 },
  { format: 'OBJ', files: ['mesh/kirra_pitshell_cloudcompare.obj'], points: 264, faces: 489 },
  { format: 'STL', files: ['mesh/trimesh_busted.STL'], faces: 3878 },
  { format: 'LAS 1.2', files: ['points/pdal_1.2-with-color.las'], points: 1065 },
  { format: 'LAZ', files: ['points/pdal_simple.laz'], points: 1065 },
  { format: 'LAS 1.4 PF7', files: ['points/pdal_autzen_bmx_2010_pf7.las'], points: 829 },
  { format: 'Surpac STR/DTM', files: ['surpac/mka_pd_stg4_202406_v1.dtm', 'surpac/mka_pd_stg4_202406_v1.str'], points: 12677 },
];

/** The CLI's .map of `files` named `name` (null without a CLI). */
function nativeMap(files, name) {
  if (!CLI) return null;
  const out = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-fmt-')), `${name}.map`);
  const r = spawnSync(CLI, ['convert', '--name', name, '--output', out, ...files], { encoding: 'utf8', timeout: 300_000 });
  assert.equal(r.status, 0, `the CLI converts ${files.join(' ')}: ${r.stderr}`);
  return fs.readFileSync(out);
}

async function convertInPage(page, files, name) {
  await page.goto(`${site.url}/?backend=webgl2&name=${name}`);
  await page.setInputFiles('#files', files);
  const state = await settled(page, 300_000);
  assert.equal(state, 'done', `${files.join(', ')}: ${await page.locator('#errors').innerText()}`);
  return (await download(page, '#download-map')).bytes;
}

test('every input format converts in the page to the bytes the CLI writes', TIMEOUT, async (t) => {
  if (!fs.existsSync(DATA)) {
    t.skip(`${DATA} is absent: the formats are not tried`);
    return;
  }
  if (!CLI) t.diagnostic('no CLI binary under target/: the .map bytes are not compared with a native run');
  const b = await browser();
  try {
    const { page } = b;
    for (const c of CASES) {
      const files = c.files.map((f) => path.join(DATA, f));
      const name = 'format';
      const map = await convertInPage(page, files, name);
      const read = Number(await page.locator('#fig-points-read').getAttribute('data-value'));
      const faces = Number(await page.locator('#fig-faces').getAttribute('data-value'));
      if (c.points) assert.equal(read, c.points, `${c.format}: points read`);
      if (c.faces) assert.ok(faces > 0, `${c.format}: ${faces} faces`);
      assert.ok(Number(await page.locator('#fig-brushes').getAttribute('data-value')) > 6, `${c.format}: brushes`);
      const native = nativeMap(files, name);
      if (native) assert.equal(fnv1a64(map), fnv1a64(native), `${c.format}: the page's .map = the CLI's`);
      t.diagnostic(`${c.format}: ${read} points read, ${map.length} bytes of .map${native ? ', = the CLI' : ''}`);
    }

    // PLY: the page's own surface download of the text grid, converted again.
    await convertInPage(page, [path.join(DATA, 'points/pdal_gdal_grid_terrain.xyz')], 'grid');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download-surface')]);
    const ply = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-ply-')), 'grid-surface.ply');
    await dl.saveAs(ply);
    const head = fs.readFileSync(ply).subarray(0, 400).toString('latin1');
    assert.ok(head.startsWith('ply'), head);
    const vertices = Number(/element vertex (\d+)/.exec(head)?.[1]);
    const map = await convertInPage(page, [ply], 'format');
    const read = Number(await page.locator('#fig-points-read').getAttribute('data-value'));
    assert.equal(read, vertices, "PLY: every vertex of the page's surface");
    const native = nativeMap([ply], 'format');
    if (native) assert.equal(fnv1a64(map), fnv1a64(native), "PLY: the page's .map = the CLI's");
  } finally {
    await b.close();
  }
});

test('broken files of every format get an error naming the file and where it breaks', TIMEOUT, async (t) => {
  if (!fs.existsSync(DATA)) {
    t.skip(`${DATA} is absent: the broken files are not tried`);
    return;
  }
  const las = fs.readFileSync(path.join(DATA, 'points/pdal_1.2-with-color.las'));
  const ply = Buffer.from('ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0\n');
  const broken = [
    // A LAS file cut in its point records.
    { name: 'cut.las', buffer: las.subarray(0, 900), where: /cut\.las/ },
    // Words, not coordinates.
    { name: 'notes.xyz', buffer: Buffer.from('Survey notes\nbench 3 done, see the drawing\n'), where: /notes\.xyz/ },
    // Text in a number field, line 3.
    { name: 'bad.xyz', buffer: Buffer.from('0 0 0\n1 0 0\n1 one 0\n0 1 0\n'), where: /bad\.xyz.*line 3|line 3.*bad\.xyz/s },
    // A PLY whose last vertex has two numbers.
    { name: 'short.ply', buffer: ply, where: /short\.ply/ },
    // Nothing at all.
    { name: 'empty.stl', buffer: Buffer.alloc(0), where: /empty\.stl/ },
  ];
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2`);
    for (const f of broken) {
      await page.setInputFiles('#files', { name: f.name, mimeType: 'application/octet-stream', buffer: f.buffer });
      assert.equal(await settled(page), 'error', `${f.name} is refused`);
      const error = await page.locator('#errors').innerText();
      assert.match(error, f.where, `${f.name}: ${error}`);
      assert.doesNotMatch(error, /--[a-z]/, `${f.name}: the page's words, not the CLI's flags: ${error}`);
      assert.ok(await page.locator('#results').isHidden(), `${f.name}: no results`);
      t.diagnostic(`${f.name}: ${error.replace(/\s+/g, ' ').slice(0, 200)}`);
    }
  } finally {
    await b.close();
  }
});
