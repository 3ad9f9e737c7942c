import fs from 'node:fs';
import { test } from 'node:test';
import { browser, server, settled } from './lib.mjs';
test('profile the walkthrough', { timeout: 300_000 }, async () => {
  const site = await server('QUARRY_URL');
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?demo=pit&backend=webgl2`);
    await settled(page, 280_000);
    await page.locator('#walk').click();
    await page.waitForFunction(() => document.body.dataset.walk === '1', null, { timeout: 60_000 });
    await page.waitForTimeout(4000);
    const cdp = await page.context().newCDPSession(page);
    await cdp.send('Profiler.enable');
    await cdp.send('Profiler.setSamplingInterval', { interval: 200 });
    await cdp.send('Profiler.start');
    await page.waitForTimeout(4000);
    const { profile } = await cdp.send('Profiler.stop');
    const st = await page.evaluate(() => Array.from(window.quarry.viewer.walk_state()));
    console.log('state', JSON.stringify(st));
    // self time per function
    const self = new Map();
    const dt = profile.timeDeltas; const ids = profile.samples;
    const byId = new Map(profile.nodes.map((n) => [n.id, n]));
    for (let i = 0; i < ids.length; i++) {
      const n = byId.get(ids[i]); const k = `${n.callFrame.functionName || '(anon)'} ${n.callFrame.url.split('/').pop()}:${n.callFrame.lineNumber}`;
      self.set(k, (self.get(k) ?? 0) + (dt[i] ?? 0));
    }
    const total = [...self.values()].reduce((a, b) => a + b, 0);
    const top = [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 40);
    for (const [k, v] of top) console.log((v / 1000).toFixed(1).padStart(8), 'ms', (100 * v / total).toFixed(1).padStart(5), '%', k);
    fs.writeFileSync('/tmp/walk.cpuprofile', JSON.stringify(profile));
  } finally { await b.close(); site.stop(); }
});
