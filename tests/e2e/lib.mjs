// Shared by the e2e test and the timing script: servers, browser, small readers.

import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const HERE = path.dirname(fileURLToPath(import.meta.url));
export const ROOT = path.resolve(HERE, '../..');
export const CASE = path.join(ROOT, 'tests/cases/demo-pit-40');
export const OUTPUT = path.join(HERE, 'output');

/**
 * The CLI binary to compare the page with: QUARRY_BIN (`none`: no comparison), else the
 * newer of target/debug/quarry and target/release/quarry (a stale one of the two gives
 * an older program's output), else null.
 */
export function cliBinary() {
  if (process.env.QUARRY_BIN === 'none') return null;
  if (process.env.QUARRY_BIN) return process.env.QUARRY_BIN;
  const built = ['target/debug/quarry', 'target/release/quarry']
    .map((p) => path.join(ROOT, p))
    .filter((p) => fs.existsSync(p))
    .map((p) => [fs.statSync(p).mtimeMs, p]);
  built.sort((a, b) => b[0] - a[0]);
  return built[0]?.[1] ?? null;
}

export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const ARGS = [
  '--no-sandbox',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--no-first-run',
  '--enable-unsafe-webgpu',
  '--disable-dev-shm-usage',
];

/** Start scripts/serve.py on a free port; resolves to {url, stop()}. `plain`: no COOP/COEP. */
export function startServer({ plain = false } = {}) {
  const args = [path.join(ROOT, 'scripts/serve.py'), ...(plain ? ['--plain'] : []), '0'];
  const child = spawn('python3', args, { env: { ...process.env, QUARRY_SERVE_QUIET: '1' }, stdio: ['ignore', 'pipe', 'inherit'] });
  return new Promise((resolve, reject) => {
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+/);
      if (m) resolve({ url: m[0], stop: () => child.kill() });
    });
    child.on('exit', (code) => reject(new Error(`serve.py exited (${code})`)));
  });
}

/** The server URL from run.sh's environment, or a server of our own. */
export async function server(envName, opts) {
  if (process.env[envName]) return { url: process.env[envName].replace(/\/$/, ''), stop: () => {} };
  return startServer(opts);
}

/** A fresh Chromium with its own profile; resolves to {context, page, close()}. */
export async function browser({ serviceWorkers = 'allow', viewport = { width: 1280, height: 800 } } = {}) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-e2e-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: ARGS,
    viewport,
    acceptDownloads: true,
    serviceWorkers,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const log = [];
  page.on('console', (m) => log.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => log.push(`pageerror: ${e.message}`));
  return {
    context,
    page,
    log,
    close: async () => {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** Wait until the page finished a conversion (or failed one); returns 'done' or 'error'. */
export async function settled(page, timeout = 120_000) {
  await page.waitForSelector('body[data-state=done], body[data-state=error]', { timeout });
  return page.evaluate(() => document.body.dataset.state);
}

/** FNV-1a 64 as 16 hex digits. */
export function fnv1a64(bytes) {
  let h = 0xcbf29ce484222325n;
  for (const b of bytes) {
    h ^= BigInt(b);
    h = (h * 0x100000001b3n) & 0xffffffffffffffffn;
  }
  return h.toString(16).padStart(16, '0');
}

/** Golden figures of tests/cases/demo-pit-40/expected.toml, or null when absent. */
export function golden() {
  const file = path.join(CASE, 'expected.toml');
  if (!fs.existsSync(file)) return null;
  const out = {};
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    const m = line.match(/^\s*([A-Za-z0-9_]+)\s*=\s*"?([^"#]*?)"?\s*(#.*)?$/);
    if (m) out[m[1]] = m[2];
  }
  return out;
}

/** Brushes of a Quake III .map: `{` blocks opened directly inside an entity. */
export function countBrushes(text) {
  let depth = 0;
  let brushes = 0;
  for (const raw of text.split('\n')) {
    const line = raw.trim();
    if (line.startsWith('//')) continue;
    if (line === '{') {
      depth += 1;
      if (depth === 2) brushes += 1;
    } else if (line === '}') {
      depth -= 1;
      if (depth < 0) throw new Error('unbalanced braces in the .map');
    }
  }
  if (depth !== 0) throw new Error('unclosed block in the .map');
  return brushes;
}

/**
 * Share of pixels of a PNG that differ from its corner pixel, decoded by the browser.
 * Returns {share, corner}.
 */
export async function nonBackgroundShare(page, png) {
  return page.evaluate(async (b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
    const ctx = canvas.getContext('2d');
    ctx.drawImage(bitmap, 0, 0);
    const { data } = ctx.getImageData(0, 0, bitmap.width, bitmap.height);
    const corner = [data[0], data[1], data[2]];
    let other = 0;
    for (let i = 0; i < data.length; i += 4) {
      const d = Math.max(Math.abs(data[i] - corner[0]), Math.abs(data[i + 1] - corner[1]), Math.abs(data[i + 2] - corner[2]));
      if (d > 24) other += 1;
    }
    return { share: other / (data.length / 4), corner };
  }, png.toString('base64'));
}

/** The input fixture: the committed file, else the same bytes from the wasm demo(40). */
export async function fixture(page) {
  const file = path.join(CASE, 'input.xyz');
  if (fs.existsSync(file)) return { name: 'input.xyz', mimeType: 'text/plain', buffer: fs.readFileSync(file) };
  const bytes = await page.evaluate(async () => {
    const m = await import('/www/pkg/quarry_web.js');
    await m.default();
    return Array.from(m.demo(40));
  });
  return { name: 'input.xyz', mimeType: 'text/plain', buffer: Buffer.from(bytes) };
}

/** Click a download link and return {name, bytes}. */
export async function download(page, selector) {
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
  const file = await dl.path();
  return { name: dl.suggestedFilename(), bytes: fs.readFileSync(file) };
}

/**
 * A generated pit as an ASCII point file: `n` x `n` points `spacing` metres apart, a
 * bowl `depth` metres deep (the tests' small, tiny and large inputs).
 */
export function pitPoints(n, spacing = 1, depth = n / 4) {
  const lines = [];
  const c = (n - 1) / 2;
  for (let i = 0; i < n; i++) {
    for (let j = 0; j < n; j++) {
      const r2 = ((i - c) ** 2 + (j - c) ** 2) / (c * c);
      // A little deterministic jitter keeps the Delaunay mesh out of grid ties.
      const jx = (((i * 7919 + j * 104729) % 97) / 97 - 0.5) * 0.1 * spacing;
      const jy = (((i * 104729 + j * 7919) % 89) / 89 - 0.5) * 0.1 * spacing;
      const z = -depth * Math.max(0, 1 - r2);
      lines.push(`${(i * spacing + jx).toPrecision(9)} ${(j * spacing + jy).toPrecision(9)} ${z.toPrecision(9)}`);
    }
  }
  return Buffer.from(`${lines.join('\n')}\n`);
}

/** Wait until the page has read its URL, started its converter and opened its view. */
export async function pageReady(page) {
  await page.waitForFunction(
    () => document.body.dataset.settings === 'ready' && window.quarry?.info && window.quarry.viewer && !window.quarry.viewer.is_lost(),
    null,
    { timeout: 60_000 },
  );
}

/** A hash of the view, read back from the GPU (a WebGPU canvas is blank in screenshots). */
export function viewHash(page) {
  return page.evaluate(async () => {
    const px = await window.quarry.viewer.read_pixels();
    let h = 0;
    for (let i = 0; i < px.length; i += 7) h = (h * 31 + px[i]) >>> 0;
    return h;
  });
}

/** A 40 x 30 x 20 m box of its own faces with its -x wall left out: one hole of 4 edges. */
export function holedBox() {
  const v = [[0, 0, 0], [40, 0, 0], [40, 30, 0], [0, 30, 0], [0, 0, 20], [40, 0, 20], [40, 30, 20], [0, 30, 20]];
  const f = ['1 3 2', '1 4 3', '5 6 7', '5 7 8', '1 2 6', '1 6 5', '2 3 7', '2 7 6', '3 4 8', '3 8 7'];
  const text = v.map((p) => `v ${p.join(' ')}\n`).join('') + f.map((x) => `f ${x}\n`).join('');
  return { name: 'holed-box.obj', mimeType: 'text/plain', buffer: Buffer.from(text) };
}

/** The CLI's channel demo (`quarry demo --shape channel`, two walls 0.4 m apart) as an OBJ buffer, or null without a CLI binary. */
export function channelDemo() {
  const bin = cliBinary();
  if (!bin) return null;
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'quarry-channel-'));
  const obj = path.join(dir, 'channel.obj');
  const made = spawnSync(bin, ['demo', '--shape', 'channel', '-o', obj], { encoding: 'utf8' });
  try {
    if (made.status !== 0) throw new Error(`quarry demo --shape channel: ${made.stderr}`);
    return fs.readFileSync(obj);
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}
