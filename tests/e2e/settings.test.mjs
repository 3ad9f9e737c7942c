// Every option in the page (issue 10): the form is made from the converter's own
// description of ConvertOptions, presets per use, the URL carrying every setting, each
// field checked in the page's words as it is typed, a "copy link" button. Headless
// Chromium (run by tests/e2e/run.sh).

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { OUTPUT, browser, download, pageReady, server, settled } from './lib.mjs';

const TIMEOUT = { timeout: 240_000 };
let site;

before(async () => {
  site = await server('QUARRY_URL');
});

after(() => site?.stop());

/** Each field's [key, shown text] as the form has it. */
const shown = (page) =>
  page.evaluate(() =>
    window.quarry.settings.fields.map((f) => {
      const input = document.forms.settings.elements[f.key];
      return [f.key, input ? (input.type === 'checkbox' ? (input.checked ? '1' : '0') : input.value) : null];
    }),
  );

const query = (page) => new URL(page.url()).searchParams;

test('every setting of the converter is a field showing its default, each checked as typed', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page } = b;
    await page.goto(`${site.url}/?backend=webgl2&grid=40`);
    await pageReady(page);

    // One field per ConvertOptions leaf (the defaults as the converter serialises them).
    const { fields, leaves } = await page.evaluate(async () => {
      const m = await import('/www/pkg/quarry_web.js');
      const walk = (o, prefix = '') =>
        Object.entries(o).flatMap(([k, v]) => {
          const key = prefix ? `${prefix}.${k}` : k;
          return v && typeof v === 'object' && !Array.isArray(v) && Object.keys(v).length ? walk(v, key) : [key];
        });
      return { fields: window.quarry.settings.fields, leaves: walk(m.default_options()).sort() };
    });
    assert.deepEqual(fields.map((f) => f.key).sort(), leaves, 'a field for every setting, nothing else');
    for (const key of ['offset', 'max_edge', 'side', 'mesh', 'scale', 'name', 'map.texture', 'map.sky', 'torque']) {
      assert.ok(leaves.includes(key), `${key} is a setting`);
    }
    const texts = new Map(await shown(page));
    for (const f of fields) {
      assert.equal(texts.get(f.key), f.blank ? '' : f.default, `${f.key} shows its default`);
    }
    assert.equal(texts.get('map.texture'), 'organics/dirt');
    assert.equal(texts.get('scale'), 'auto');
    // Each field sits under its group's legend, with its label.
    const groups = await page.evaluate(() =>
      [...document.querySelectorAll('#settings-fields fieldset')].map((fs) => [
        fs.querySelector('legend').textContent,
        [...fs.querySelectorAll('[name]')].map((e) => e.name),
      ]),
    );
    assert.deepEqual(groups.find(([g]) => g === 'Textures')?.[1], ['map.texture', 'map.sky']);
    assert.equal(groups.flatMap(([, names]) => names).length, fields.length);

    // A bad value is named beside its field as it is typed, and goes when corrected.
    await page.fill('input[name=scale]', 'big');
    assert.equal(await page.locator('#err-scale').innerText(), 'Scale: it is neither a positive number nor auto');
    assert.equal(await page.locator('input[name=scale]').getAttribute('aria-invalid'), 'true');
    await page.fill('input[name=offset]', '1 metre');
    assert.match(await page.locator('#err-offset').innerText(), /^Offset: '1 metre' is not a length/);
    await page.click('#demo');
    await page.waitForSelector('body[data-state=error]');
    const error = await page.locator('#errors').innerText();
    assert.match(error, /Correct Offset, Scale under Settings/, error);
    await page.fill('input[name=scale]', '16');
    await page.fill('input[name=offset]', '@0.1');
    assert.equal(await page.locator('#err-scale').innerText(), '');
    assert.equal(await page.locator('input[name=scale]').getAttribute('aria-invalid'), null);

    // A setting with no field code of its own (the texture) reaches the .map and the URL.
    await page.fill('input[name="map.texture"]', 'rock/quarry_grey');
    await page.click('#demo');
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    const map = (await download(page, '#download-map')).bytes.toString('utf8');
    assert.ok(map.includes('rock/quarry_grey'), 'the surface texture is in the .map');
    assert.ok(!map.includes('organics/dirt'), 'and the default is not');
    assert.equal(query(page).get('map.texture'), 'rock/quarry_grey');
    assert.equal(query(page).get('scale'), '16');
    assert.equal(Number(await page.locator('#fig-scale').getAttribute('data-value')), 16);
    assert.equal(query(page).get('offset'), null, 'a default is left out of the URL');
    await page.screenshot({ path: path.join(OUTPUT, 'settings-all-fields.png'), fullPage: true });
  } finally {
    await b.close();
  }
});

test('presets set their values, the URL carries them, a changed field makes them custom; links copy', TIMEOUT, async () => {
  const b = await browser();
  try {
    const { page, context } = b;
    await context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: site.url });
    await page.goto(`${site.url}/?backend=webgl2&grid=40`);
    await pageReady(page);
    const presets = await page.evaluate(() => window.quarry.settings.presets.map((p) => p.id));
    assert.deepEqual(presets, ['pit', 'underground', 'terrain']);
    assert.equal(await page.locator('#preset').inputValue(), '', 'the defaults are "custom"');

    await page.selectOption('#preset', 'underground');
    let texts = new Map(await shown(page));
    assert.equal(texts.get('mesh'), 'auto');
    assert.equal(texts.get('method'), 'closed');
    assert.equal(texts.get('side'), 'extrude');
    assert.equal(texts.get('offset'), '@0.2');
    assert.equal(query(page).get('preset'), 'underground');
    assert.equal(query(page).get('side'), null, "the preset's values are not repeated in the URL");

    await page.selectOption('#preset', 'terrain');
    texts = new Map(await shown(page));
    assert.equal(texts.get('max_edge'), 'none');
    assert.equal(texts.get('mesh'), 'delaunay');
    assert.equal(texts.get('side'), 'intrude', 'a preset sets all of its values');
    assert.equal(texts.get('offset'), '@0.05');

    // A field changed by hand: the preset chooser says custom, the URL names the field.
    await page.fill('input[name=offset]', '@0.07');
    assert.equal(await page.locator('#preset').inputValue(), '');
    assert.equal(query(page).get('preset'), null);
    assert.equal(query(page).get('offset'), '@0.07');
    assert.equal(query(page).get('max_edge'), 'none');

    // Copy link: the clipboard holds the link, which opens these settings with the demo.
    await page.click('#copy-link');
    await page.waitForFunction(() => document.getElementById('copy-status').textContent !== '');
    assert.equal(await page.locator('#copy-status').innerText(), 'Link copied.');
    const copied = await page.evaluate(() => navigator.clipboard.readText());
    const link = new URL(copied);
    assert.equal(link.searchParams.get('demo'), 'pit');
    assert.equal(link.searchParams.get('offset'), '@0.07');
    await page.goto(copied);
    await pageReady(page);
    assert.equal(await settled(page, 60_000), 'done', await page.locator('#errors').innerText());
    texts = new Map(await shown(page));
    assert.equal(texts.get('offset'), '@0.07');
    assert.equal(texts.get('max_edge'), 'none');

    // A link with a preset, one with a preset that is none.
    await page.goto(`${site.url}/?backend=webgl2&preset=pit`);
    await pageReady(page);
    assert.equal(await page.locator('#preset').inputValue(), 'pit');
    assert.equal(new Map(await shown(page)).get('mesh'), 'delaunay');
    await page.goto(`${site.url}/?backend=webgl2&preset=moon&side=extrude`);
    await pageReady(page);
    const notices = await page.locator('#notices').innerText();
    assert.match(notices, /preset=moon is not a preset \(it is not one of pit, underground, terrain\)/);
    assert.equal(await page.locator('select[name=side]').inputValue(), 'extrude', 'the rest of the link applies');
  } finally {
    await b.close();
  }
});
