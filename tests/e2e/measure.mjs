// Time whole conversions in the page, threaded and single-threaded, per stage.
// Not a test: the figures go to stdout and tests/e2e/output/measure.json.
//
//   node tests/e2e/measure.mjs [FILE] [--runs N]
//   (default FILE: ../shared/data/points/kirra_pit_cloud_semicolon.xyz, 3 runs each)
//
// Needs the built app (scripts/build-web.sh). "threads" is served with COOP/COEP;
// "single" without, with service workers blocked, so the page falls back.

import fs from 'node:fs';
import path from 'node:path';
import { OUTPUT, ROOT, browser, startServer } from './lib.mjs';

const argv = process.argv.slice(2);
const runsAt = argv.indexOf('--runs');
const RUNS = runsAt >= 0 ? Number(argv.splice(runsAt, 2)[1]) : 3;
const FILE = path.resolve(argv[0] ?? path.join(ROOT, '../shared/data/points/kirra_pit_cloud_semicolon.xyz'));
const STAGES = ['read', 'cloud', 'reconstruct', 'repair', 'solid', 'write', 'torque', 'total'];
const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};

if (!fs.existsSync(FILE)) {
  console.error(`measure: ${FILE} not found`);
  process.exit(2);
}

async function measure(mode) {
  const srv = await startServer({ plain: mode === 'single' });
  const b = await browser({ serviceWorkers: mode === 'single' ? 'block' : 'allow' });
  const runs = [];
  try {
    const { page } = b;
    await page.goto(`${srv.url}/?backend=webgl2`);
    await page.waitForFunction(() => window.quarry?.info, null, { timeout: 60_000 });
    const info = await page.evaluate(() => window.quarry.info);
    for (let i = 0; i < RUNS; i++) {
      const start = Date.now();
      if (i === 0) await page.setInputFiles('#files', FILE);
      else await page.click('#convert');
      await page.waitForSelector('body[data-state=done], body[data-state=error]', { timeout: 900_000 });
      const wall = Date.now() - start;
      if ((await page.evaluate(() => document.body.dataset.state)) !== 'done') {
        throw new Error(`${mode}: ${await page.locator('#errors').innerText()}`);
      }
      // The Torque package follows the figures: wait for its download link.
      await page.waitForSelector('#download-torque:not([hidden])', { timeout: 900_000 });
      const last = await page.evaluate(() => window.quarry.last);
      runs.push({ wall, ...last });
      console.error(`measure: ${mode} run ${i + 1}: ${Math.round(last.times.total)} ms in the worker, ${wall} ms on the page`);
    }
    return { mode, build: info.build, threads: info.threads, runs };
  } finally {
    await b.close();
    srv.stop();
  }
}

const results = [];
for (const mode of ['threads', 'single']) results.push(await measure(mode));

const stats = results[0].runs[0].stats;
console.log(`\n${path.basename(FILE)}: ${stats.points_read.toLocaleString('en-US')} points read, ` +
  `${stats.points.toLocaleString('en-US')} kept, ${stats.faces.toLocaleString('en-US')} faces, ` +
  `${stats.brushes.toLocaleString('en-US')} brushes; median of ${RUNS} runs, ms\n`);
const header = ['build', 'threads', ...STAGES, 'page'];
console.log(header.map((h) => h.padStart(12)).join(''));
for (const r of results) {
  const row = [r.build, String(r.threads)];
  for (const s of STAGES) row.push(median(r.runs.map((x) => x.times[s])).toFixed(0));
  row.push(median(r.runs.map((x) => x.wall)).toFixed(0));
  console.log(row.map((c) => c.padStart(12)).join(''));
}
console.log('\n"page" = from handing the file to the page until the figures show (read the file, worker round trip, view upload).');

fs.mkdirSync(OUTPUT, { recursive: true });
fs.writeFileSync(path.join(OUTPUT, 'measure.json'), JSON.stringify({ file: FILE, results }, null, 2));
