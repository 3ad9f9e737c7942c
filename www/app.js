// Quarry web app: the page. The pipeline runs in www/worker.js; the 3D view is the
// wgpu Viewer of the single-threaded build (www/pkg), which listens to its canvas
// itself (mouse, wheel, keys) and recovers from a lost GPU device. No bundler.

import * as wasm from './pkg/quarry_web.js';
import { $, el, fmtArea, fmtBytes, fmtDims, fmtInt, fmtLength, fmtMs, sig } from './format.js';
import { FileList, PlacementError } from './files.js';
import { Settings, SettingsError } from './settings.js';

const { Viewer } = wasm;

const STAGES = [
  ['read', 'Read'],
  ['cloud', 'Combine'],
  ['reconstruct', 'Mesh'],
  ['repair', 'Orient'],
  ['simplify', 'Simplify'],
  ['solid', 'Brushes'],
  ['write', 'Write .map'],
  ['torque', 'Torque'],
];
const DEMO_GRID = 120;
const MAX_WARNINGS_SHOWN = 500;

const form = $('settings');
const params = new URLSearchParams(location.search);
const demoGrid = Number(params.get('grid')) || DEMO_GRID;
// The wasm module on this thread: the viewer, and the core's own setting parsers.
const wasmReady = wasm.default().then(
  () => true,
  (e) => {
    console.error('quarry: the wasm module did not load', e);
    return false;
  },
);

const state = {
  worker: null,
  ready: null,
  info: null,
  runId: 0,
  running: null, // {id, opts, files, stage}
  lastInput: null, // {label, list?, demo?}: list: the files under Input (state.files)
  files: null, // FileList (www/files.js)
  last: null, // figures of the level on the page
  shownId: 0, // the run whose level is on the page (its Torque package may follow)
  torqueName: '',
  scene: null, // {positions, indices, points} shown in the view
  viewer: null,
  urls: [],
  settings: null, // the form (www/settings.js), once the wasm module is in
  pick: null, // {i, which, name, id, waiting, exact?, shown?}: a reference pair's point to pick
  pickId: 0,
};

// ---------- settings <-> URL ----------

/** The settings form, made from the converter's own description of every setting. */
function buildSettings() {
  try {
    state.settings = new Settings(form, wasm, { onChange: settingsChanged });
  } catch (e) {
    console.error('quarry: the settings could not be built', e);
    $('settings-fields').replaceChildren(el('p', { class: 'hint' }, `The settings are unavailable (${e?.message ?? e}); conversions use the defaults.`));
  }
}

const fieldLabel = (key) => state.settings?.label(key) ?? key;

function settingsChanged() {
  $('notices').replaceChildren();
  $('copy-status').textContent = '';
  updateUrl();
}

/** The URL's settings into the form; a bad value is named and replaced by the default. */
function settingsFromUrl() {
  const notices = state.settings?.readLink(params) ?? [];
  $('notices').replaceChildren(...notices.map((n) => el('p', {}, n)));
}

function stem(name) {
  const base = name.replace(/^.*[\\/]/, '');
  const dot = base.lastIndexOf('.');
  const s = (dot > 0 ? base.slice(0, dot) : base).replace(/[^A-Za-z0-9_-]+/g, '_').replace(/^_+|_+$/g, '');
  return s || 'quarry';
}

/** The form as ConvertOptions, or throws a SettingsError naming each field at fault. */
function options(input) {
  const opts = state.settings ? state.settings.options() : {};
  if (!opts.name) opts.name = input.demo ? `demo-${demoKind(input.demo)}` : stem(input.files[0].name);
  return opts;
}

/** `pit` (a grid size) or `mine`. */
function demoKind(demo) {
  return demo === 'mine' ? 'mine' : 'pit';
}

/** The demo a link names (`?demo=pit` or `?demo=mine`), as `run` takes it. */
function demoOfUrl() {
  const kind = params.get('demo');
  if (kind === 'pit') return { label: 'demo pit', demo: demoGrid };
  if (kind === 'mine') return { label: 'demo mine', demo: 'mine' };
  return null;
}

function settingsQuery(demo) {
  const q = new URLSearchParams();
  if (demo) q.set('demo', demoKind(demo));
  state.settings?.query(q);
  for (const keep of ['backend', 'grid', 'notify_ms']) if (params.has(keep)) q.set(keep, params.get(keep));
  if ($('color').value !== 'height') q.set('color', $('color').value);
  if ($('layer').value !== 'surface') q.set('layer', $('layer').value);
  return q;
}

function updateUrl() {
  const demo = state.lastInput ? state.lastInput.demo : demoOfUrl()?.demo;
  history.replaceState(null, '', `${location.pathname}?${settingsQuery(demo)}`);
  $('link').href = `${location.pathname}?${settingsQuery(demo ?? demoGrid)}`;
}

/** Copy the link to these settings (with the demo, so it opens with a level). */
async function copyLink() {
  const url = new URL($('link').getAttribute('href'), location.href).href;
  const status = $('copy-status');
  try {
    await navigator.clipboard.writeText(url);
    status.textContent = 'Link copied.';
  } catch {
    status.textContent = `Copy this link: ${url}`;
  }
  status.dataset.url = url;
}

function markField(key, why = '') {
  state.settings?.mark(key, why);
}

// ---------- progress ----------

function resetStages() {
  $('stages').replaceChildren(
    ...STAGES.map(([key, label]) =>
      el('li', { id: `stage-${key}`, dataset: { stage: key } },
        el('span', { class: 'label' }, label),
        el('span', { class: 'bar' }, el('span')),
        el('span', { class: 'time' }, '')),
    ),
  );
}

function showProgress(stage, fraction) {
  if (state.running) state.running.stage = stage;
  const index = STAGES.findIndex(([k]) => k === stage);
  STAGES.forEach(([key], i) => {
    const li = $(`stage-${key}`);
    if (!li) return;
    const bar = li.querySelector('.bar > span');
    if (i < index) {
      bar.style.width = '100%';
      li.classList.add('done');
    } else if (i === index) {
      bar.style.width = `${Math.round(Math.min(1, Math.max(0, fraction)) * 100)}%`;
      li.classList.toggle('done', fraction >= 1);
    }
  });
}

function showStageTimes(times) {
  for (const [key] of STAGES) {
    const li = $(`stage-${key}`);
    if (!li) continue;
    li.classList.add('done');
    li.querySelector('.bar > span').style.width = '100%';
    // The Torque package is optional: a stage that did not run says so.
    li.querySelector('.time').textContent = key === 'torque' && !times[key] ? 'off' : fmtMs(times[key] ?? 0);
  }
}

// ---------- errors and warnings ----------

function clearErrors() {
  $('errors').replaceChildren();
}

function showError(what, detail, advice) {
  const box = $('errors');
  box.append(el('p', { class: 'what' }, what));
  if (detail) box.append(el('p', { class: 'detail' }, detail));
  if (advice) box.append(el('p', { class: 'advice' }, advice));
  box.scrollIntoView({ block: 'nearest' });
}

/** A setting the converter could not use, in the page's words: which field, which way. */
function fixAdvice(msg) {
  const label = fieldLabel(msg.setting);
  const field = form.elements[msg.setting];
  const now = field ? ` (now ${field.type === 'checkbox' ? (field.checked ? 'on' : 'off') : field.value.trim() || 'empty'})` : '';
  const again = 'then press Convert again.';
  switch (msg.change) {
    case 'raise':
      return `Raise ${label} under Settings${now}, e.g. to @0.2 or a larger length in metres, ${again}`;
    case 'at_most':
      return `Set ${label} under Settings${now} to ${sig(Math.floor(msg.value * 1e4) / 1e4, 4)} or less, or to auto, ${again}`;
    case 'use': {
      const option = field?.tagName === 'SELECT' ? [...field.options].find((o) => o.value === msg.value) : null;
      return `Set ${label} under Settings${now} to ${option ? option.textContent.trim() : msg.value}, ${again}`;
    }
    case 'positive':
      return `Set ${label} under Settings${now} to a positive number or auto, ${again}`;
    default:
      return `Correct ${label} under Settings${now}, ${again}`;
  }
}

function showConversionError(msg) {
  const files = msg.files ?? [];
  const label = files.length ? files.join(', ') : 'the input';
  if (msg.kind === 'settings' && msg.setting) {
    markField(msg.setting);
    showError(`Could not convert ${label} with these settings: ${fieldLabel(msg.setting)}.`, msg.message, fixAdvice(msg));
    return;
  }
  const named = files.some((f) => msg.message.includes(f));
  const detail = named || !files.length ? msg.message : `${files.join(', ')}: ${msg.message}`;
  // The core's read errors start with the file name and say where and what to fix.
  const inFile = files.some((f) => msg.message.startsWith(`${f}:`) || msg.message.startsWith(`${f} `));
  const advice = msg.fatal
    ? 'The converter hit an internal error and was restarted. Please report it with the file; other files still work.'
    : inFile
      ? 'Fix the file at that place or export it again from the survey software, then drop it here again.'
      : 'Check that the files are survey exports (DXF, XYZ/CSV points, PLY, OBJ, STL), ' +
        'or change the settings (e.g. Mesh: Delaunay, another Offset or Max edge), then convert again.';
  // The detail names the file and the place; the title need not repeat a long name.
  showError(inFile ? 'Could not read the file.' : `Could not convert ${label}.`, detail, advice);
}

function showWarnings(warnings) {
  const box = $('warnings');
  const list = $('warnings-list');
  list.replaceChildren();
  if (!warnings.length) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  box.open = warnings.length <= 20;
  $('warnings-title').textContent = `${fmtInt(warnings.length)} warning${warnings.length === 1 ? '' : 's'}`;
  for (const w of warnings.slice(0, MAX_WARNINGS_SHOWN)) {
    let where = w.source ?? '';
    if (w.line != null) where += `:${w.line}`;
    if (w.entity) where += ` (${w.entity})`;
    list.append(el('li', {}, `${where}: ${w.message}`));
  }
  if (warnings.length > MAX_WARNINGS_SHOWN) {
    list.append(el('li', {}, `… and ${fmtInt(warnings.length - MAX_WARNINGS_SHOWN)} more`));
  }
}

// ---------- results ----------

function figure(dl, key, label, text, value) {
  dl.append(el('dt', {}, label), el('dd', { id: `fig-${key}`, dataset: { value: String(value ?? text) } }, text));
}

function download(id, bytes, name, type, what = 'Download') {
  const a = $(id);
  if (!bytes) {
    a.hidden = true;
    a.removeAttribute('href');
    return;
  }
  const url = URL.createObjectURL(new Blob([bytes], { type }));
  state.urls.push(url);
  a.href = url;
  a.download = name;
  a.hidden = false;
  a.textContent = what === 'Download' ? `Download ${name} (${fmtBytes(bytes.byteLength)})` : `${what} (${name.replace(/^.*\./, '.')}, ${fmtBytes(bytes.byteLength)})`;
  a.title = name;
}

/** No level on the page: figures, downloads and the view go (a run starts, fails or is cancelled). */
function clearResults() {
  for (const url of state.urls) URL.revokeObjectURL(url);
  state.urls = [];
  download('download-map', null);
  download('download-torque', null);
  for (const id of ['download-all', 'download-surface', 'download-surface-obj', 'download-surface-glb', 'download-points', 'download-report', 'download-report-json', 'download-lin']) download(id, null);
  $('torque-status').hidden = true;
  $('extras-status').hidden = true;
  $('timings').hidden = true;
  $('geometry').hidden = true;
  $('geometry-body').replaceChildren();
  $('regions').hidden = true;
  $('regions-body').replaceChildren();
  $('analysis-row').hidden = true;
  $('analysis-progress').hidden = true;
  $('analysis-status').textContent = '';
  $('layer-legend').hidden = true;
  delete document.body.dataset.analysis;
  $('figures').replaceChildren();
  showWarnings([]);
  $('results').hidden = true;
  state.last = null;
  state.shownId = 0;
  state.scene = null;
  state.viewer?.stop_walk();
  state.viewer?.clear();
  showWalk(false);
  $('walk').disabled = true;
  $('legend').hidden = true;
  $('empty').hidden = false;
  stopPick();
  state.files?.setLevel(false);
}

function showResult(msg, opts) {
  const { result } = msg;
  const s = result.stats;
  clearResults();
  state.shownId = msg.id;

  download('download-map', result.map, `${opts.name}.map`, 'text/plain');
  download('download-torque', result.torque, `${opts.name}-torque.zip`, 'application/zip');
  state.torqueName = `${opts.name}-torque.zip`;
  state.levelName = opts.name;
  $('torque-status').hidden = !msg.torque;
  $('torque-status').textContent = msg.torque ? 'Packing the Torque pieces…' : '';

  const dl = $('figures');
  figure(dl, 'files', 'Input', msg.files.join(', '));
  figure(dl, 'points-read', 'Points read', fmtInt(s.points_read), s.points_read);
  figure(dl, 'duplicates', 'Duplicates removed', fmtInt(s.duplicates_removed), s.duplicates_removed);
  figure(dl, 'points', 'Points', fmtInt(s.points), s.points);
  figure(dl, 'faces', 'Faces', fmtInt(s.faces), s.faces);
  if (s.method) {
    const m = s.method.method;
    const how = m === 'closed' ? 'closed surface (3D Delaunay)' : 'terrain (2.5D Delaunay)';
    figure(dl, 'method', 'Surface', `${how}${s.method.layering ? ', chosen from the points' : ''}`, m);
  }
  if (s.closed) {
    const c = s.closed;
    const parts = [`${fmtInt(c.surfaces)} surface${c.surfaces === 1 ? '' : 's'}`, `genus ${fmtInt(c.genus)}`, `volume ${sig(c.volume)} m³`];
    if (c.unused_samples) parts.push(`${fmtInt(c.unused_samples)} points left off`);
    figure(dl, 'closed', 'Closed surface', parts.join(', '), c.volume);
  }
  if (s.simplified) {
    const x = s.simplified;
    figure(dl, 'simplified', 'Simplified',
      `${fmtInt(x.triangles_before)} → ${fmtInt(x.triangles_after)} faces within ${fmtLength(x.tolerance)} (largest deviation ${fmtLength(x.deviation)})`,
      x.triangles_after);
  }
  if (s.merge) {
    const m = s.merge;
    figure(dl, 'merged', 'Merged',
      `${fmtInt(m.before)} prisms → ${fmtInt(m.after)} brushes within ${fmtLength(m.tolerance)} (largest deviation ${fmtLength(m.deviation)})`,
      m.after);
  }
  figure(dl, 'brushes', 'Brushes', fmtInt(s.brushes), s.brushes);
  figure(dl, 'prisms', 'Prisms', `${fmtInt(s.prisms)}${s.converged ? ` (${fmtInt(s.converged)} converged)` : ''}`, s.prisms);
  if (s.bot_floor) figure(dl, 'bot-floor', "Bots' floor", `${fmtInt(s.bot_floor)} boxes`, s.bot_floor);
  figure(dl, 'dimensions', 'Dimensions', fmtDims(s.dimensions), s.dimensions.join(' '));
  figure(dl, 'area', 'Area', fmtArea(s.area), s.area);
  figure(dl, 'offset', 'Offset', `${fmtLength(s.offset)}, ${s.intruded ? 'intruded' : 'extruded'}`, s.offset);
  figure(dl, 'scale', 'Scale', `${sig(s.scale)} units per m`, s.scale);
  const t = result.times;
  figure(dl, 'time', 'Time', `${fmtMs(t.total)} (per stage under Progress)`, t.total);
  const backend = state.viewer?.backend() ?? 'none';
  figure(dl, 'backend', '3D view', backendName(backend), backend);
  const build = state.info?.build === 'threads' ? 'threaded' : 'single-threaded';
  figure(dl, 'threads', 'Threads', `${result.threads} (${build} build)`, result.threads);

  state.last = { stats: s, times: t, threads: result.threads, build: state.info?.build, files: msg.files, memory: msg.memory };
  showWarnings(result.warnings);
  state.files.showRead(s.inputs);
  showStageTimes(t);
  showTimings(s, t);
  showGeometry(result.geometry ?? []);
  $('results').hidden = false;
  const leak = result.leak;
  figure(dl, 'leak', 'Leak', leak ? `leaks (${fmtInt(leak.path.length / 3)} points to the player start, in red in the view)` : s.leak_cells ? 'none: sealed' : 'not searched', leak ? 'yes' : 'no');
  if (leak) {
    // A leaking level is written, to look at, but never reported as fine.
    download('download-lin', leak.lin, `${opts.name}.lin`, 'text/plain', 'Leak path');
    showError('The level leaks: a player could fall out of it.', leak.message,
      leak.holes > 0
        ? 'Close the holes in the survey, or set Fill holes to auto or all under Settings, then press Convert again. ' +
          'Load the leak path (.lin) in Radiant as its pointfile to see where it gets out.'
        : 'Load the leak path (.lin) in Radiant as its pointfile to see where it gets out; the path is drawn in red in the view.');
    $('status').textContent = `Written, but the level leaks: ${fmtInt(s.brushes)} brushes in ${fmtMs(t.total)}.`;
    document.body.dataset.state = 'leaked';
  } else {
    $('status').textContent = `Done: ${fmtInt(s.brushes)} brushes in ${fmtMs(t.total)}.`;
    document.body.dataset.state = 'done';
  }

  $('empty').hidden = true;
  state.scene = {
    positions: result.surface.positions,
    indices: result.surface.indices,
    points: result.points,
    path: leak?.path,
    closed: !!result.closed,
    overlap: result.overlap ?? new Float32Array(0),
    analysis: null, // {closed, why?, report, tables, skeleton, regions, portals} from the worker
  };
  state.geometry = result.geometry ?? [];
  $('analysis-row').hidden = false;
  $('analyse').disabled = false;
  $('analysis-status').textContent = result.closed
    ? 'The skeleton, regions and portals are computed when asked for (here or under show).'
    : 'Open surface: the report has its area and dimensions; the skeleton needs a closed surface.';
  showLayerChoices();
  state.viewer?.stop_walk();
  showWalk(false);
  $('walk').disabled = false;
  state.files.setLevel(true);
  showScene();
}

/** The Torque package arrives after the map: enable its download, add its figures. */
function showTorque(msg) {
  const status = $('torque-status');
  if (msg.type === 'torque-error') {
    status.hidden = false;
    status.textContent = `No Torque package: ${msg.message}`;
    return;
  }
  status.hidden = true;
  download('download-torque', msg.zip, state.torqueName, 'application/zip');
  figure($('figures'), 'torque', 'Torque pieces', fmtInt(msg.pieces), msg.pieces);
  const li = $('stage-torque');
  if (li) {
    li.classList.add('done');
    li.querySelector('.bar > span').style.width = '100%';
    li.querySelector('.time').textContent = fmtMs(msg.ms);
  }
  if (state.last) {
    state.last.times = { ...state.last.times, torque: msg.ms };
    showTimings(state.last.stats, state.last.times);
  }
}

/** The other downloads (surface, points, report, everything) follow the Torque package. */
function askExtras(id) {
  const worker = state.worker;
  $('extras-status').hidden = false;
  $('extras-status').textContent = 'Making the other downloads…';
  setTimeout(() => worker.postMessage({ type: 'extras', id }), 0);
}

function showExtras(msg) {
  const status = $('extras-status');
  if (msg.type === 'extras-error') {
    status.hidden = false;
    status.textContent = `No other downloads: ${msg.message}`;
    return;
  }
  status.hidden = true;
  const name = state.levelName;
  const text = (t) => new TextEncoder().encode(t);
  download('download-all', msg.zip, `${name}-all.zip`, 'application/zip', 'Everything');
  download('download-surface', msg.surface, `${name}-surface.ply`, 'application/octet-stream', 'Surface');
  download('download-surface-obj', msg.surface_obj, `${name}-surface.obj`, 'text/plain', 'Surface');
  download('download-surface-glb', msg.surface_glb, `${name}-surface.glb`, 'model/gltf-binary', 'Surface');
  download('download-points', msg.points, `${name}-points.ply`, 'application/octet-stream', 'Points');
  download('download-report', text(msg.report), `${name}-report.txt`, 'text/plain', 'Report');
  download('download-report-json', text(msg.report_json), `${name}-report.json`, 'application/json', 'Report');
  document.body.dataset.extras = String(msg.id);
  if (state.scene?.analysis?.closed) document.body.dataset.reportSkeleton = String(msg.id);
}

/** The thesis's Tables 5.1/5.2: the level's statistics beside the run time of each tool. */
function showTimings(s, t) {
  const sum = (...keys) => keys.reduce((a, k) => a + (t[k] ?? 0), 0);
  const stats = [
    ['Points', fmtInt(s.points)],
    ['Faces', fmtInt(s.faces)],
    ['Dimensions', `(${s.dimensions.map((d) => sig(d, 5)).join(', ')})`],
    ['Surface area', sig(s.area, 6)],
    ['Brushes', fmtInt(s.brushes)],
  ];
  const tools = [
    ['dx2points (read)', sum('read')],
    ['points2tss (combine, mesh, orient)', sum('cloud', 'reconstruct', 'repair')],
    ['tss2map (simplify, brushes, write)', sum('simplify', 'solid', 'write')],
    ['Torque package', t.torque || null],
    ['Total', t.total + (t.torque || 0)],
  ];
  const rows = Math.max(stats.length, tools.length);
  const body = $('timings-body');
  body.replaceChildren();
  for (let i = 0; i < rows; i++) {
    const [sl, sv] = stats[i] ?? ['', ''];
    const [tl, tv] = tools[i] ?? ['', null];
    const time = tv == null ? 'N/A' : fmtMs(tv);
    body.append(
      el('tr', { dataset: { tool: tl } },
        el('th', { scope: 'row' }, sl), el('td', { class: 'num' }, sv),
        el('th', { scope: 'row' }, tl), el('td', { class: 'num', dataset: { ms: String(tv ?? '') } }, time)),
    );
  }
  $('timings').hidden = false;
}

/** The survey surface's geometry report: a heading row per section, then its rows. */
function showGeometry(sections) {
  const body = $('geometry-body');
  body.replaceChildren();
  for (const { title, rows } of sections) {
    body.append(el('tr', { class: 'section' }, el('th', { scope: 'rowgroup', colspan: '2' }, title)));
    for (const [name, value] of rows) {
      body.append(el('tr', { dataset: { row: name } }, el('th', { scope: 'row' }, name), el('td', { class: 'num' }, value)));
    }
  }
  $('geometry').hidden = sections.length === 0;
}

/** A browser notification when a long conversion finishes (the thesis's --notify). */
const NOTIFY_AFTER_MS = Number(params.get('notify_ms') ?? 10_000);

async function askToNotify() {
  const box = $('notify');
  if (!box.checked) return;
  if (!('Notification' in window)) {
    box.checked = false;
    $('status').textContent = 'This browser has no notifications.';
    return;
  }
  if (Notification.permission !== 'granted' && (await Notification.requestPermission()) !== 'granted') {
    box.checked = false;
    $('status').textContent = 'Notifications are blocked for this page; allow them in the browser to be told.';
  }
}

function notifyDone(msg) {
  const total = msg.result.times.total;
  if (!$('notify').checked || total < NOTIFY_AFTER_MS || !('Notification' in window) || Notification.permission !== 'granted') return;
  const s = msg.result.stats;
  try {
    new Notification('Quarry: the level is ready', {
      body: `${msg.files.join(', ')}: ${fmtInt(s.brushes)} brushes in ${fmtMs(total)}.`,
      tag: 'quarry-done',
    });
    document.body.dataset.notified = String(msg.id);
  } catch (e) {
    console.warn('quarry: no notification', e);
  }
}

// ---------- worker ----------

function startWorker() {
  state.worker?.terminate();
  const worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  state.worker = worker;
  state.ready = new Promise((resolve, reject) => {
    worker.onmessage = (event) => {
      const msg = event.data;
      if (msg.type === 'ready') {
        state.info = msg;
        showBuild(msg);
        resolve(msg);
      } else if (msg.type === 'fatal') {
        $('build').textContent = 'The converter could not start.';
        showError('The converter could not start.', msg.message, 'Reload the page; if it persists, the browser may lack WebAssembly support.');
        reject(new Error(msg.message));
      } else {
        onWorkerMessage(msg);
      }
    };
    worker.onerror = (e) => {
      e.preventDefault?.();
      const message = e.message || 'the worker stopped';
      if (state.running) {
        onWorkerMessage({ type: 'error', id: state.running.id, message, files: state.running.files, fatal: true });
      } else {
        reject(new Error(message));
      }
    };
  });
  state.ready.catch(() => {});
}

function showBuild(info) {
  const text =
    info.build === 'threads'
      ? `Threaded build: ${info.threads} threads · ${info.version}`
      : `Single-threaded build${info.why ? ` (${info.why})` : ''} · ${info.version}`;
  $('build').textContent = text;
  document.body.dataset.build = info.build;
}

function onWorkerMessage(msg) {
  if (msg.type === 'torque' || msg.type === 'torque-error') {
    if (msg.id === state.shownId) {
      showTorque(msg);
      askExtras(msg.id);
    }
    return;
  }
  if (msg.type === 'extras' || msg.type === 'extras-error') {
    if (msg.id === state.shownId) showExtras(msg);
    return;
  }
  if (msg.type === 'file-points' || msg.type === 'file-points-error' || msg.type === 'level-point') {
    onPickMessage(msg);
    return;
  }
  if (msg.type === 'walk' || msg.type === 'walk-error') {
    if (msg.id === state.shownId && state.scene) startWalk(msg);
    return;
  }
  if (msg.type === 'analyse-progress' || msg.type === 'analysis' || msg.type === 'analysis-error') {
    if (msg.id === state.shownId && state.scene) onAnalysis(msg);
    return;
  }
  if (msg.type === 'brushes' || msg.type === 'brushes-error') {
    if (msg.id === state.shownId && state.scene) {
      if (msg.type === 'brushes') state.scene.brushes = msg;
      else console.error('brushes', msg.message);
      showLayer();
    }
    return;
  }
  if (!state.running || msg.id !== state.running.id) return;
  if (msg.type === 'progress') {
    showProgress(msg.stage, msg.fraction);
  } else if (msg.type === 'done') {
    const opts = state.running.opts;
    finishRun();
    showResult(msg, opts);
    // Then let the worker pack the Torque package (it waits, so the page gets the cores first).
    if (msg.torque) {
      const worker = state.worker;
      setTimeout(() => worker.postMessage({ type: 'torque', id: msg.id }), 0);
    } else {
      askExtras(msg.id);
    }
    notifyDone(msg);
  } else if (msg.type === 'error') {
    const stage = state.running.stage ?? 'read';
    $(`stage-${stage}`)?.classList.add('failed');
    finishRun();
    clearResults();
    showConversionError(msg);
    const label = STAGES.find(([k]) => k === stage)?.[1] ?? stage;
    $('status').textContent = `Conversion failed (${label}).`;
    document.body.dataset.state = 'error';
    if (msg.fatal) startWorker();
  }
}

function finishRun() {
  state.running = null;
  $('cancel').hidden = true;
  $('convert').disabled = !state.lastInput;
}

async function run(given) {
  clearErrors();
  markField(null);
  await wasmReady;
  let input = given;
  if (given.list) {
    try {
      input = { ...given, files: state.files.inputs() };
    } catch (e) {
      if (!(e instanceof PlacementError)) throw e;
      showError('Check the placement of the files.', e.message, `Correct the placement of ${e.file} under Input, then convert again.`);
      document.body.dataset.state = 'error';
      return;
    }
    if (!input.files.length) return;
  }
  let opts;
  try {
    opts = options(input);
  } catch (e) {
    if (!(e instanceof SettingsError)) throw e;
    const names = e.errors.map(([key]) => fieldLabel(key)).join(', ');
    showError('Check the settings.', e.message, `Correct ${names} under Settings, then convert again.`);
    document.body.dataset.state = 'error';
    return;
  }
  if (state.running) cancel(false);
  clearResults();
  state.lastInput = given;
  updateUrl();
  resetStages();
  const id = ++state.runId;
  const files = input.demo ? [`demo-${demoKind(input.demo)}.xyz`] : input.files.map((f) => f.name);
  state.running = { id, opts, files };
  document.body.dataset.state = 'running';
  document.body.dataset.run = String(id);
  $('status').textContent = `Converting ${files.join(', ')}…`;
  $('cancel').hidden = false;
  $('convert').disabled = true;
  try {
    await state.ready;
  } catch {
    finishRun();
    return;
  }
  if (!state.running || state.running.id !== id) return;
  // Copies, not transfers: "Convert again" reuses the bytes.
  state.worker.postMessage({ type: 'convert', id, files: input.files ?? [], demo: input.demo, options: opts });
}

function cancel(announce = true) {
  if (!state.running) return;
  state.running = null;
  startWorker(); // Terminating is the only way to stop wasm mid-run.
  finishRun();
  if (announce) {
    clearResults();
    $('status').textContent = 'Cancelled.';
    document.body.dataset.state = 'cancelled';
  }
}

/** Files dropped or chosen: they replace the list (`add`: join it), then convert. */
async function runFiles(fileList, add = false) {
  const list = [...fileList];
  if (!list.length) return;
  // Busy from the moment files are given: reading them is part of the run, and a
  // state left from the last run must not show while they are read.
  document.body.dataset.state = 'running';
  const files = await Promise.all(list.map(async (f) => ({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) })));
  if (add) state.files.add(files);
  else state.files.set(files);
  runList();
}

function runList() {
  const names = state.files.files.map((f) => f.name);
  $('add-row').hidden = names.length === 0;
  if (!names.length) {
    if (state.running) cancel(false);
    clearResults();
    state.lastInput = null;
    finishRun();
    $('status').textContent = 'Drop a file or press Demo pit.';
    delete document.body.dataset.state;
    return;
  }
  run({ label: names.join(', '), list: true });
}

// ---------- viewer ----------

const backendName = (b) => (b === 'webgpu' ? 'WebGPU' : b === 'webgl2' ? 'WebGL2' : 'none');

/** The view moved to another device (or gave up): say so. */
function showBackend(backend, note) {
  $('backend').textContent =
    backend === 'none' ? `3D view unavailable${note ? `: ${note}` : ''}` : `3D view: ${backendName(backend)}${note ? ` (${note})` : ''}`;
  document.body.dataset.backend = backend;
  const fig = $('fig-backend');
  if (fig) {
    fig.textContent = backendName(backend);
    fig.dataset.value = backend;
  }
}

/** The legend under the view: what the colours mean, lowest to highest. */
function showLegend() {
  const scene = state.scene;
  const legend = $('legend');
  if (!scene || !state.viewer) {
    legend.hidden = true;
    return;
  }
  if ($('color').value === 'slope') {
    $('legend-low').textContent = '0° flat';
    $('legend-high').textContent = '90° wall';
  } else {
    // Heights in the file's frame: the view is origin-shifted by stats.origin.
    const p = scene.positions;
    let lo = Infinity;
    let hi = -Infinity;
    for (let i = 2; i < p.length; i += 3) {
      if (p[i] < lo) lo = p[i];
      if (p[i] > hi) hi = p[i];
    }
    const z0 = state.last?.stats.origin[2] ?? 0;
    $('legend-low').textContent = Number.isFinite(lo) ? fmtLength(lo + z0) : '';
    $('legend-high').textContent = Number.isFinite(hi) ? fmtLength(hi + z0) : '';
  }
  // A layer in its own colours (regions, overlap faces) has no ramp.
  legend.hidden = ['regions', 'overlap'].includes($('canvas').dataset.layer);
  legend.dataset.color = $('color').value;
}

function setColor() {
  const what = $('color').value;
  try {
    state.viewer?.set_color(what);
  } catch (e) {
    console.error('viewer', e);
  }
  showLegend();
  updateUrl();
}

function showScene() {
  const v = state.viewer;
  const scene = state.scene;
  showLegend();
  if (!v || !scene) return;
  try {
    v.set_mesh(scene.positions, scene.indices);
    v.set_points(scene.points);
    v.set_path(scene.path ?? new Float32Array(0));
  } catch (e) {
    console.error('viewer', e);
  }
  showLayer();
}

// ---------- skeleton, regions, portals, overlap ----------

/** Views that need the skeleton and regions (computed on demand in the worker). */
const ANALYSED = ['skeleton', 'regions', 'portals'];
const LAYER_NAMES = {
  surface: 'surface',
  brushes: 'brushes (exploded)',
  skeleton: 'skeleton',
  regions: 'regions',
  portals: 'portals',
  overlap: 'overlap',
};

/** The layer choices say what a conversion cannot show, and why. */
function showLayerChoices() {
  const scene = state.scene;
  for (const option of $('layer').options) {
    let why = '';
    if (scene && ANALYSED.includes(option.value) && !scene.closed) why = ' (needs a closed surface)';
    if (scene && option.value === 'overlap' && !scene.overlap.length) why = ' (none found)';
    option.textContent = LAYER_NAMES[option.value] + why;
    option.dataset.unavailable = why ? 'true' : '';
  }
}

/** Ask the worker for the skeleton and regions (once a run). */
function askAnalysis() {
  const scene = state.scene;
  if (!scene || scene.analysis || scene.askedAnalysis) return;
  scene.askedAnalysis = true;
  $('analyse').disabled = true;
  $('analysis-progress').hidden = !scene.closed;
  $('analysis-progress').value = 0;
  $('analysis-status').textContent = scene.closed ? 'Computing the skeleton and regions in the background…' : '';
  document.body.dataset.analysis = 'running';
  state.worker.postMessage({ type: 'analyse', id: state.shownId });
}

const STEP_WORDS = { tetrahedra: 'filling the solid with tetrahedra', skeleton: 'the reduced medial axis', thresholds: 'regions, cross-sections and portals' };
const STEPS = Object.keys(STEP_WORDS);

function onAnalysis(msg) {
  const scene = state.scene;
  if (msg.type === 'analyse-progress') {
    const i = STEPS.indexOf(msg.step);
    $('analysis-progress').value = msg.fraction >= 1 ? STEPS.length : Math.max(0, i);
    $('analysis-status').textContent = `Computing the skeleton and regions: ${STEP_WORDS[msg.step] ?? msg.step}…`;
    return;
  }
  $('analysis-progress').hidden = true;
  if (msg.type === 'analysis-error') {
    scene.askedAnalysis = false;
    $('analyse').disabled = false;
    $('analysis-status').textContent = `No skeleton: ${msg.message}`;
    document.body.dataset.analysis = 'error';
    showLayer();
    return;
  }
  scene.analysis = msg;
  if (!msg.closed) {
    $('analysis-status').textContent = msg.why;
    document.body.dataset.analysis = 'open';
    showLayer();
    return;
  }
  const r = msg.report;
  $('analysis-status').textContent =
    `Skeleton: ${fmtInt(r.junctions)} junctions, ${fmtInt(r.segments)} segments, ${fmtInt(r.regions.length)} regions, ${fmtInt(r.portals)} portals (${fmtMs(msg.ms)}).`;
  showGeometry([...state.geometry, ...msg.tables.filter((t) => t.title !== 'Regions')]);
  showRegions(r);
  document.body.dataset.analysis = 'done';
  showLayer();
  // The report downloads now hold the skeleton and regions too.
  askExtras(state.shownId);
}

/** Every region's figures, one row each (the JSON's `skeleton.regions`). */
function showRegions(report) {
  const body = $('regions-body');
  body.replaceChildren();
  const num = (x, d = 1) => (x == null ? '–' : x.toFixed(d));
  for (const g of report.regions) {
    const name = g.kind === 'segment' ? `Segment ${g.index}` : `Junction at node ${g.index}`;
    body.append(
      el('tr', { dataset: { kind: g.kind, index: String(g.index), volume: String(g.volume), area: String(g.area), smallest: String(g.smallest_section ?? '') } },
        el('th', { scope: 'row' }, name),
        el('td', { class: 'num' }, `${num(g.volume)} m³`),
        el('td', { class: 'num' }, `${num(g.area)} m²`),
        el('td', { class: 'num' }, g.smallest_section == null ? '–' : `${num(g.smallest_section, 2)} m²`),
        el('td', { class: 'num' }, g.kind === 'segment' ? `${num(g.length)} m` : '')),
    );
  }
  $('regions').hidden = false;
}

const sequence = (n) => Uint32Array.from({ length: n }, (_, i) => i);

function concat(a, b, Type) {
  const out = new Type(a.length + b.length);
  out.set(a);
  out.set(b, a.length);
  return out;
}

/** The legend of the layer shown: a swatch and a word for each colour. */
function showLayerLegend(layer, items) {
  const legend = $('layer-legend');
  legend.replaceChildren();
  for (const [rgb, text, line] of items) {
    const swatch = el('span', { class: line ? 'swatch line' : 'swatch', 'aria-hidden': 'true' });
    swatch.style.background = `rgb(${rgb.join(',')})`;
    legend.append(swatch, el('span', {}, text));
  }
  legend.hidden = items.length === 0;
  legend.dataset.layer = layer;
  // The height/slope ramp means nothing on a layer with its own colours.
  if (['regions', 'overlap'].includes(layer)) $('legend').hidden = true;
  else showLegend();
}

/** The view's layer: the surface, the brushes exploded, or the engineer's geometry over it. */
function showLayer() {
  const v = state.viewer;
  const scene = state.scene;
  const layer = $('layer').value;
  const canvas = $('canvas');
  const note = $('layer-status');
  if (!v || !scene) return;
  if (layer === 'brushes' && !scene.brushes) {
    if (!scene.askedBrushes) {
      scene.askedBrushes = true;
      note.hidden = false;
      note.textContent = 'Building the brush view…';
      state.worker.postMessage({ type: 'brushes', id: state.shownId });
    }
    return;
  }
  let shown = layer;
  let message = '';
  const a = scene.analysis;
  if (ANALYSED.includes(layer)) {
    if (!scene.closed) {
      shown = 'surface';
      message = a?.why ?? 'The skeleton, regions and portals need a closed surface: this survey\u2019s surface is open.';
      if (!a) askAnalysis(); // the worker's own words follow
    } else if (!a) {
      shown = 'surface';
      message = 'Computing the skeleton and regions…';
      askAnalysis();
    } else if (!a.closed) {
      shown = 'surface';
      message = a.why;
    }
  } else if (layer === 'overlap' && !scene.overlap.length) {
    shown = 'surface';
    message = 'No overlap faces: the offset brushes of this surface reach through no other face.';
  }
  note.hidden = !message;
  note.textContent = message;
  try {
    let lines = null;
    let legend = [];
    if (shown === 'brushes') v.swap_mesh(scene.brushes.positions, scene.brushes.indices);
    else if (shown === 'regions') {
      v.swap_mesh(a.regions.positions, sequence(a.regions.positions.length / 3));
      v.set_colors(a.regions.colors);
      legend = [[[40, 150, 220], 'segments (a shade each)'], [[240, 150, 40], 'junctions']];
    } else if (shown === 'overlap') {
      const m = wasm.overlapView(scene.positions, scene.indices, scene.overlap);
      v.swap_mesh(m.positions, sequence(m.positions.length / 3));
      v.set_colors(m.colors);
      lines = { positions: m.lines, colors: m.lineColors };
      legend = [[[255, 0, 0], `overlap faces (${fmtInt(scene.overlap.length / 9)}, as found)`], [[150, 150, 150], 'the rest of the surface']];
    } else v.swap_mesh(scene.positions, scene.indices);
    if (shown === 'skeleton') {
      lines = a.skeleton;
      legend = [[[255, 232, 0], `skeleton (${fmtInt(a.report.segments)} segments, ${fmtInt(a.report.junctions)} junctions)`, true]];
    } else if (shown === 'portals') {
      lines = {
        positions: concat(a.skeleton.positions, a.portals.positions, Float32Array),
        colors: concat(a.skeleton.colors, a.portals.colors, Uint8Array),
      };
      legend = [[[255, 0, 255], `hint portals (${fmtInt(a.report.portals)})`, true], [[255, 232, 0], 'skeleton', true]];
    }
    v.set_lines(lines?.positions ?? new Float32Array(0), lines?.colors ?? new Uint8Array(0));
    showLayerLegend(shown, legend);
    canvas.dataset.layer = shown;
    canvas.dataset.brushes = shown === 'brushes' ? String(scene.brushes.brushes) : '';
  } catch (e) {
    console.error('viewer', e);
  }
}

// ---------- walkthrough ----------

/** The Walk button and its note, for walking (`on`) or not. */
function showWalk(on, note = '') {
  const button = $('walk');
  button.setAttribute('aria-pressed', on ? 'true' : 'false');
  button.textContent = on ? 'Leave walk' : 'Walk';
  document.body.dataset.walk = on ? '1' : '';
  $('walk-status').hidden = !note;
  $('walk-status').textContent = note;
}

/** Walk, or leave the walkthrough: the level's brushes come from the worker once a run. */
function toggleWalk() {
  const v = state.viewer;
  if (!v || !state.scene) return;
  if (v.walking()) {
    v.stop_walk();
    showWalk(false);
    return;
  }
  stopPick();
  showWalk(false, 'Loading the level\u2019s brushes\u2026');
  state.worker.postMessage({ type: 'walk', id: state.shownId });
}

function startWalk(msg) {
  const v = state.viewer;
  if (!v) return;
  if (msg.type === 'walk-error' || !msg.start) {
    showWalk(false, msg.message ?? 'The level has no player start to walk from.');
    return;
  }
  try {
    v.walk(msg.sides, msg.counts, msg.start, msg.scale, msg.shift);
    showWalk(true, 'W A S D or arrows: run and turn \u00b7 drag: look \u00b7 Space: jump \u00b7 Esc: leave');
  } catch (e) {
    showWalk(false, e?.message ?? String(e));
  }
}

// ---------- picking reference pairs in the view ----------
// A pair's local point is picked among the file's own points (read by the worker, shown
// alone), its global point among the level's points (the last conversion's, the global
// frame). The worker gives the exact coordinates of the point picked by its index.

/** Say what picking waits for (`note`), or hide the line. */
function showPick(note) {
  $('pick-status').hidden = !note;
  $('pick-status').textContent = note ?? '';
  document.body.dataset.pick = state.pick ? state.pick.which : '';
}

/** Leave picking: the level's view as it was (`note`: what to say after). */
function stopPick(note) {
  const was = state.pick;
  state.pick = null;
  if (was?.shown) {
    // The file's own points were shown alone: the level comes back.
    state.viewer?.clear();
    showScene();
    $('empty').hidden = !!state.scene;
  }
  if (was) state.viewer?.set_show_points($('show-points').checked);
  showPick(note);
}

/** Pick file i's point (`which` 'local') or the level's (`which` 'global') with the next click. */
function startPick(i, which) {
  const f = state.files.files[i];
  if (!f) return;
  stopPick();
  if (state.viewer?.walking()) {
    state.viewer.stop_walk();
    showWalk(false);
  }
  if (!state.viewer) {
    showPick('Picking needs the 3D view, which is unavailable: type the pairs instead.');
    return;
  }
  if (which === 'global') {
    if (!state.scene) {
      showPick('Convert first: the level\u2019s points are the global frame to pick in.');
      return;
    }
    state.pick = { i, which, name: f.name };
    state.viewer.set_show_points(true);
    showPick(`Click the spot in the level that matches the point picked in ${f.name} (Esc stops).`);
    return;
  }
  let opts;
  try {
    opts = options({ files: state.files.files });
  } catch (e) {
    if (!(e instanceof SettingsError)) throw e;
    showPick(`Check the settings first: ${e.message}`);
    return;
  }
  const id = ++state.pickId;
  state.pick = { i, which, name: f.name, id, waiting: true };
  showPick(`Reading the points of ${f.name}\u2026`);
  const files = state.files.files.map(({ name, bytes }) => ({ name, bytes }));
  state.worker.postMessage({ type: 'file-points', id, files, index: i, options: opts });
}

function onPickMessage(msg) {
  const pick = state.pick;
  if (!pick || msg.id !== pick.id) return;
  if (msg.type === 'file-points-error') {
    stopPick(msg.message);
    return;
  }
  if (msg.type === 'level-point') {
    pickDone(msg.xyz);
    return;
  }
  pick.waiting = false;
  pick.exact = msg.exact;
  pick.shown = true;
  const v = state.viewer;
  v.clear();
  v.set_points(msg.positions);
  v.set_show_points(true);
  $('empty').hidden = true;
  showPick(`Click a point of ${pick.name} (${fmtInt(msg.exact.length / 3)} points; Esc stops).`);
}

/** A click on the view while picking: the point under it, if any. */
function pickAt(x, y) {
  const pick = state.pick;
  if (!pick || pick.waiting || !state.viewer) return;
  const index = state.viewer.pick_point(x, y, 10);
  if (index < 0) {
    showPick(`No point there: click on a point of ${pick.which === 'local' ? pick.name : 'the level'} (Esc stops).`);
    return;
  }
  if (pick.which === 'local') {
    pickDone(pick.exact.slice(index * 3, index * 3 + 3));
  } else {
    pick.id = ++state.pickId;
    pick.waiting = true;
    state.worker.postMessage({ type: 'level-point', id: pick.id, index });
  }
}

function pickDone(xyz) {
  const pick = state.pick;
  if (!xyz) {
    stopPick('That point is no longer in the level: convert again, then pick.');
    return;
  }
  const { ok, message } = state.files.addPick(pick.i, pick.which, xyz);
  if (ok && pick.which === 'local' && state.scene) {
    // Straight on to the same spot in the level.
    stopPick();
    startPick(pick.i, 'global');
    showPick(`${message} (Esc stops.)`);
    return;
  }
  stopPick(message);
}

/** Clicks on the view (not drags) while picking; Esc leaves picking. */
function wirePick() {
  const view = $('canvas').parentElement;
  let down = null;
  view.addEventListener('pointerdown', (e) => {
    down = e.target instanceof HTMLCanvasElement ? [e.clientX, e.clientY] : null;
  });
  view.addEventListener('click', (e) => {
    if (!state.pick || !(e.target instanceof HTMLCanvasElement) || !down) return;
    if (Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return; // a drag turned the view
    const r = e.target.getBoundingClientRect();
    pickAt(e.clientX - r.left, e.clientY - r.top);
  });
  document.addEventListener('keydown', (e) => {
    if (e.key === 'Escape' && state.pick) stopPick();
  });
}

async function startViewer() {
  if (!(await wasmReady)) {
    showBackend('none', 'the WebAssembly module did not load');
    return;
  }
  try {
    state.viewer = await Viewer.create($('canvas'), params.get('backend') ?? undefined);
  } catch (e) {
    showBackend('none', e?.message ?? String(e));
    return;
  }
  state.viewer.on_change(showBackend);
  state.viewer.on_walk(() => showWalk(false));
  showBackend(state.viewer.backend(), state.viewer.note());
  state.viewer.set_show_points($('show-points').checked);
  state.viewer.set_color($('color').value);
  showScene();
}

// ---------- wiring ----------

function wire() {
  const drop = $('drop');
  const input = $('files');
  input.addEventListener('change', () => {
    runFiles(input.files);
    input.value = '';
  });
  $('choose').addEventListener('click', () => input.click());
  for (const type of ['dragenter', 'dragover']) {
    document.addEventListener(type, (e) => {
      e.preventDefault();
      drop.classList.add('over');
    });
  }
  document.addEventListener('dragleave', (e) => {
    if (!e.relatedTarget) drop.classList.remove('over');
  });
  document.addEventListener('drop', (e) => {
    e.preventDefault();
    drop.classList.remove('over');
    if (e.dataTransfer?.files?.length) runFiles(e.dataTransfer.files);
  });
  $('demo').addEventListener('click', () => {
    state.files.clear();
    $('add-row').hidden = true;
    run({ label: 'demo pit', demo: demoGrid });
  });
  $('demo-mine').addEventListener('click', () => {
    state.files.clear();
    $('add-row').hidden = true;
    run({ label: 'demo mine', demo: 'mine' });
  });
  const add = $('add-files');
  add.addEventListener('change', () => {
    runFiles(add.files, true);
    add.value = '';
  });
  $('add').addEventListener('click', () => add.click());
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    if (state.lastInput) run(state.lastInput);
  });
  $('copy-link').addEventListener('click', copyLink);
  $('notify').addEventListener('change', askToNotify);
  $('cancel').addEventListener('click', () => cancel());
  $('show-points').addEventListener('change', (e) => state.viewer?.set_show_points(e.target.checked));
  $('layer').addEventListener('change', () => {
    showLayer();
    updateUrl();
  });
  if (Object.keys(LAYER_NAMES).includes(params.get('layer'))) $('layer').value = params.get('layer');
  $('analyse').addEventListener('click', askAnalysis);
  $('color').addEventListener('change', setColor);
  if (['height', 'slope'].includes(params.get('color'))) $('color').value = params.get('color');
  $('reset-view').addEventListener('click', () => state.viewer?.reset_view());
  $('walk').addEventListener('click', toggleWalk);
  wirePick();
}

// A read-only handle for the browser tests and the timing script.
window.quarry = Object.freeze({
  get viewer() {
    return state.viewer;
  },
  get info() {
    return state.info;
  },
  get last() {
    return state.last;
  },
  requestRender: () => state.viewer?.request_render(),
  checkSetting: (key, value) => wasm.check_setting(key, value),
  get settings() {
    return state.settings;
  },
});

state.files = new FileList($('file-list'), { onChange: runList, onPick: startPick });
resetStages();
wire();
startWorker();
startViewer();
wasmReady.then((haveWasm) => {
  if (haveWasm) buildSettings();
  settingsFromUrl();
  updateUrl();
  document.body.dataset.settings = 'ready';
  const demo = demoOfUrl();
  if (demo) run(demo);
});
