// The page sends no file anywhere (issue 10): after it has loaded, a conversion and its
// downloads make no request at all, and every request while loading is to its own
// origin; its Content-Security-Policy allows no eval and no inline script, and nothing
// on the page breaks it. Headless Chromium (run by tests/e2e/run.sh).

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { browser, download, fixture, pageReady, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
let site;

before(async () => {
  site = await server('QUARRY_URL');
});

after(() => site?.stop());

test('no request leaves the page after load; the CSP has no eval and nothing violates it', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page, context } = b;
    const requests = [];
    context.on('request', (r) => requests.push(r.url()));
    await page.addInitScript(() => {
      window.cspViolations = [];
      document.addEventListener('securitypolicyviolation', (e) => window.cspViolations.push(`${e.violatedDirective}: ${e.blockedURI}`));
    });
    await page.goto(`${site.url}/?backend=webgl2`);
    await pageReady(page);
    // The service worker has cached the app (its own requests, to the page's origin).
    await page.waitForFunction(() => document.documentElement.dataset.offline === 'ready', null, { timeout: 60_000 });
    const origin = new URL(site.url).origin;
    const own = (u) => u.startsWith(`${origin}/`) || u.startsWith('blob:') || u.startsWith('data:');
    assert.deepEqual(requests.filter((u) => !own(u)), [], 'every request while loading is to the page itself');
    assert.ok(requests.some((u) => u.endsWith('.wasm')), `the log sees the loads: ${requests.join(' ')}`);

    const csp = await page.locator('meta[http-equiv=Content-Security-Policy]').getAttribute('content');
    assert.ok(!csp.includes("'unsafe-eval'") && !csp.includes("'unsafe-inline'"), csp);
    assert.match(csp, /script-src 'self' 'wasm-unsafe-eval'/);
    assert.match(csp, /connect-src 'self'/);

    const loaded = requests.length;
    await page.setInputFiles('#files', await fixture(page));
    assert.equal(await settled(page), 'done', await page.locator('#errors').innerText());
    await page.waitForFunction(() => document.body.dataset.extras === document.body.dataset.run, null, { timeout: 60_000 });
    await download(page, '#download-map');
    await download(page, '#download-all');
    const afterLoad = requests.slice(loaded).filter((u) => !u.startsWith('blob:') && !u.startsWith('data:'));
    assert.deepEqual(afterLoad, [], 'converting and downloading sent nothing anywhere');
    assert.deepEqual(await page.evaluate(() => window.cspViolations), [], 'nothing on the page breaks the CSP');
  } finally {
    await b.close();
  }
});
