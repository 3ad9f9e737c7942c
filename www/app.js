// Quarry web app: the page. The pipeline runs in www/worker.js; the 3D view is the
// wgpu Viewer of the single-threaded build (www/pkg), which listens to its canvas
// itself (mouse, wheel, keys) and recovers from a lost GPU device. No bundler.

import initWasm, { Viewer, check_setting, default_options } from './pkg/quarry_web.js';

const STAGES = [
  ['read', 'Read'],
  ['cloud', 'Combine'],
  ['reconstruct', 'Mesh'],
  ['repair', 'Orient'],
  ['solid', 'Brushes'],
  ['write', 'Write .map'],
  ['torque', 'Torque'],
];
const SETTINGS = ['offset', 'side', 'mesh', 'max_edge', 'scale', 'torque', 'name'];
/** The settings as the page calls them (the core and the URL use the keys). */
const FIELDS = {
  offset: 'Offset',
  max_edge: 'Max edge',
  side: 'Side',
  mesh: 'Mesh',
  scale: 'Scale',
  name: 'Level name',
  torque: 'Torque package',
};
const DEMO_GRID = 120;
const MAX_WARNINGS_SHOWN = 500;

const $ = (id) => document.getElementById(id);
const form = $('settings');
const params = new URLSearchParams(location.search);
const demoGrid = Number(params.get('grid')) || DEMO_GRID;
// The wasm module on this thread: the viewer, and the core's own setting parsers.
const wasmReady = initWasm().then(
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
  lastInput: null, // {label, files?, demo?}
  last: null, // figures of the level on the page
  shownId: 0, // the run whose level is on the page (its Torque package may follow)
  torqueName: '',
  scene: null, // {positions, indices, points} shown in the view
  viewer: null,
  urls: [],
};

// ---------- formatting ----------

const fmtInt = (n) => Math.round(n).toLocaleString('en-US');
const fmtMs = (ms) => (ms >= 1000 ? `${sig(ms / 1000)} s` : `${sig(ms)} ms`);

/** `x` to `digits` significant digits (whole numbers keep all their digits). */
function sig(x, digits = 3) {
  if (!Number.isFinite(x)) return String(x);
  if (x === 0) return '0';
  const magnitude = Math.floor(Math.log10(Math.abs(x)));
  const decimals = Math.min(20, Math.max(0, digits - 1 - magnitude));
  const rounded = Number(x.toFixed(decimals));
  return rounded.toLocaleString('en-US', { maximumFractionDigits: decimals });
}

/** The unit for lengths around `m` metres: [name, metres per unit]. */
function lengthUnit(m) {
  const a = Math.abs(m);
  if (a >= 1 || a === 0) return ['m', 1];
  if (a >= 0.01) return ['cm', 0.01];
  return ['mm', 0.001];
}

const fmtLength = (m) => {
  const [unit, per] = lengthUnit(m);
  return `${sig(m / per)} ${unit}`;
};

function fmtArea(m2) {
  const a = Math.abs(m2);
  if (a >= 1e6) return `${sig(m2 / 1e6)} km²`;
  if (a >= 1 || a === 0) return `${sig(m2)} m²`;
  if (a >= 1e-4) return `${sig(m2 * 1e4)} cm²`;
  return `${sig(m2 * 1e6)} mm²`;
}

function fmtDims(dims) {
  const [unit, per] = lengthUnit(Math.max(...dims.map(Math.abs)));
  return `${dims.map((d) => sig(d / per)).join(' × ')} ${unit}`;
}

function fmtBytes(n) {
  if (n >= 1 << 20) return `${sig(n / (1 << 20))} MB`;
  if (n >= 1 << 10) return `${sig(n / (1 << 10))} KB`;
  return `${n} B`;
}

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// ---------- settings <-> URL ----------

/** The HTML's defaults, replaced by the converter's own when the wasm module loads. */
const defaults = {};
for (const key of SETTINGS) {
  const f = form.elements[key];
  defaults[key] = f.type === 'checkbox' ? f.defaultChecked : f.tagName === 'SELECT' ? f.options[0].value : f.defaultValue;
}

function loadDefaults() {
  try {
    const d = default_options();
    for (const key of ['offset', 'side', 'mesh', 'max_edge', 'torque']) if (key in d) defaults[key] = d[key];
    defaults.scale = d.scale == null ? 'auto' : String(d.scale);
  } catch (e) {
    console.warn('quarry: no default options from the converter', e);
  }
}

function setField(key, value) {
  const field = form.elements[key];
  if (field.type === 'checkbox') field.checked = !!value;
  else field.value = String(value);
}

const shownDefault = (key) => (key === 'torque' ? (defaults.torque ? 'on' : 'off') : String(defaults[key]));

/** Why `value` is not a valid value of the field `key`, in the core's words; '' when it is. */
function settingProblem(key, value, haveWasm) {
  const field = form.elements[key];
  if (key === 'name' || value.trim() === '') return ''; // empty: the default
  if (key === 'torque') return /^(1|0|true|false|yes|no|on|off)$/i.test(value) ? '' : 'it is neither on (1) nor off (0)';
  if (key === 'scale') {
    if (value.trim() === '' || value.trim().toLowerCase() === 'auto') return '';
    const x = Number(value);
    return Number.isFinite(x) && x > 0 ? '' : 'it is neither a positive number nor auto';
  }
  if (field.tagName === 'SELECT' && ![...field.options].some((o) => o.value === value)) {
    const known = [...field.options].map((o) => o.value).join(', ');
    return `it is not one of ${known}`;
  }
  if (haveWasm) return check_setting(key, value) ?? '';
  return '';
}

/** The URL's settings into the form; a bad value is named and replaced by the default. */
function settingsFromUrl(haveWasm) {
  const notices = [];
  for (const key of SETTINGS) {
    if (!params.has(key)) {
      if (key !== 'name') setField(key, defaults[key]);
      continue;
    }
    const value = params.get(key);
    const why = value.trim() === '' && key !== 'name' ? 'it is empty' : settingProblem(key, value, haveWasm);
    if (why) {
      setField(key, defaults[key]);
      notices.push(
        `The link's ${key}=${value} is not a valid ${FIELDS[key]} (${why}); ${FIELDS[key]} is back to its default, ${shownDefault(key)}.`,
      );
    } else if (key === 'torque') {
      setField(key, /^(1|true|yes|on)$/i.test(value));
    } else {
      setField(key, value);
    }
  }
  $('notices').replaceChildren(...notices.map((n) => el('p', {}, n)));
}

function stem(name) {
  const base = name.replace(/^.*[\\/]/, '');
  const dot = base.lastIndexOf('.');
  const s = (dot > 0 ? base.slice(0, dot) : base).replace(/[^A-Za-z0-9_-]+/g, '_').replace(/^_+|_+$/g, '');
  return s || 'quarry';
}

class SettingsError extends Error {
  constructor(key, message) {
    super(message);
    this.key = key;
  }
}

/** The form as ConvertOptions, or throws a SettingsError naming the field. */
function options(input, haveWasm) {
  const f = form.elements;
  for (const key of ['offset', 'max_edge', 'scale']) {
    const value = f[key].value.trim();
    const why = settingProblem(key, value, haveWasm);
    if (why) throw new SettingsError(key, `${FIELDS[key]} '${value}': ${why}.`);
  }
  const scaleText = f.scale.value.trim();
  const scale = scaleText === '' || scaleText.toLowerCase() === 'auto' ? null : Number(scaleText);
  const name = f.name.value.trim() || (input.demo ? 'demo-pit' : stem(input.files[0].name));
  return {
    offset: f.offset.value.trim() || String(defaults.offset),
    side: f.side.value,
    mesh: f.mesh.value,
    max_edge: f.max_edge.value.trim() || String(defaults.max_edge),
    scale,
    torque: f.torque.checked,
    name,
  };
}

function settingsQuery(demo) {
  const q = new URLSearchParams();
  if (demo) q.set('demo', 'pit');
  const f = form.elements;
  q.set('offset', f.offset.value.trim());
  q.set('side', f.side.value || String(defaults.side));
  q.set('mesh', f.mesh.value || String(defaults.mesh));
  q.set('max_edge', f.max_edge.value.trim());
  q.set('scale', f.scale.value.trim() || 'auto');
  q.set('torque', f.torque.checked ? '1' : '0');
  if (f.name.value.trim()) q.set('name', f.name.value.trim());
  for (const keep of ['backend', 'grid']) if (params.has(keep)) q.set(keep, params.get(keep));
  return q;
}

function updateUrl() {
  const demo = !!state.lastInput?.demo || (!state.lastInput && params.get('demo') === 'pit');
  history.replaceState(null, '', `${location.pathname}?${settingsQuery(demo)}`);
  $('link').href = `${location.pathname}?${settingsQuery(true)}`;
}

function markField(key) {
  for (const k of SETTINGS) form.elements[k].removeAttribute('aria-invalid');
  if (key && form.elements[key]) form.elements[key].setAttribute('aria-invalid', 'true');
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
  const label = FIELDS[msg.setting] ?? msg.setting;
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
    showError(`Could not convert ${label} with these settings: ${FIELDS[msg.setting] ?? msg.setting}.`, msg.message, fixAdvice(msg));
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

function download(id, bytes, name, type) {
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
  a.textContent = `Download ${name} (${fmtBytes(bytes.byteLength)})`;
}

/** No level on the page: figures, downloads and the view go (a run starts, fails or is cancelled). */
function clearResults() {
  for (const url of state.urls) URL.revokeObjectURL(url);
  state.urls = [];
  download('download-map', null);
  download('download-torque', null);
  $('torque-status').hidden = true;
  $('figures').replaceChildren();
  showWarnings([]);
  $('results').hidden = true;
  state.last = null;
  state.shownId = 0;
  state.scene = null;
  state.viewer?.clear();
  $('empty').hidden = false;
}

function showResult(msg, opts) {
  const { result } = msg;
  const s = result.stats;
  clearResults();
  state.shownId = msg.id;

  download('download-map', result.map, `${opts.name}.map`, 'text/plain');
  download('download-torque', result.torque, `${opts.name}-torque.zip`, 'application/zip');
  state.torqueName = `${opts.name}-torque.zip`;
  $('torque-status').hidden = !msg.torque;
  $('torque-status').textContent = msg.torque ? 'Packing the Torque pieces…' : '';

  const dl = $('figures');
  figure(dl, 'files', 'Input', msg.files.join(', '));
  figure(dl, 'points-read', 'Points read', fmtInt(s.points_read), s.points_read);
  figure(dl, 'duplicates', 'Duplicates removed', fmtInt(s.duplicates_removed), s.duplicates_removed);
  figure(dl, 'points', 'Points', fmtInt(s.points), s.points);
  figure(dl, 'faces', 'Faces', fmtInt(s.faces), s.faces);
  figure(dl, 'brushes', 'Brushes', fmtInt(s.brushes), s.brushes);
  figure(dl, 'prisms', 'Prisms', `${fmtInt(s.prisms)}${s.converged ? ` (${fmtInt(s.converged)} converged)` : ''}`, s.prisms);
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

  state.last = { stats: s, times: t, threads: result.threads, build: state.info?.build, files: msg.files };
  showWarnings(result.warnings);
  showStageTimes(t);
  $('results').hidden = false;
  $('status').textContent = `Done: ${fmtInt(s.brushes)} brushes in ${fmtMs(t.total)}.`;
  document.body.dataset.state = 'done';

  $('empty').hidden = true;
  state.scene = { positions: result.surface.positions, indices: result.surface.indices, points: result.points };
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
  if (state.last) state.last.times = { ...state.last.times, torque: msg.ms };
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
    if (msg.id === state.shownId) showTorque(msg);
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
    }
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

async function run(input) {
  clearErrors();
  markField(null);
  const haveWasm = await wasmReady;
  let opts;
  try {
    opts = options(input, haveWasm);
  } catch (e) {
    if (e instanceof SettingsError) markField(e.key);
    showError('Check the settings.', e.message, e.key ? `Correct ${FIELDS[e.key]} under Settings, then convert again.` : '');
    document.body.dataset.state = 'error';
    return;
  }
  if (state.running) cancel(false);
  clearResults();
  state.lastInput = input;
  updateUrl();
  resetStages();
  const id = ++state.runId;
  const files = input.demo ? ['demo-pit.xyz'] : input.files.map((f) => f.name);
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

async function runFiles(fileList) {
  const list = [...fileList];
  if (!list.length) return;
  const files = await Promise.all(list.map(async (f) => ({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) })));
  run({ label: files.map((f) => f.name).join(', '), files });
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

function showScene() {
  const v = state.viewer;
  const scene = state.scene;
  if (!v || !scene) return;
  try {
    v.set_mesh(scene.positions, scene.indices);
    v.set_points(scene.points);
  } catch (e) {
    console.error('viewer', e);
  }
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
  showBackend(state.viewer.backend(), state.viewer.note());
  state.viewer.set_show_points($('show-points').checked);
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
  $('demo').addEventListener('click', () => run({ label: 'demo pit', demo: demoGrid }));
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    if (state.lastInput) run(state.lastInput);
  });
  form.addEventListener('change', (e) => {
    e.target.removeAttribute?.('aria-invalid');
    $('notices').replaceChildren();
    updateUrl();
  });
  $('cancel').addEventListener('click', () => cancel());
  $('show-points').addEventListener('change', (e) => state.viewer?.set_show_points(e.target.checked));
  $('reset-view').addEventListener('click', () => state.viewer?.reset_view());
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
  checkSetting: (key, value) => check_setting(key, value),
});

resetStages();
wire();
startWorker();
startViewer();
wasmReady.then((haveWasm) => {
  if (haveWasm) loadDefaults();
  settingsFromUrl(haveWasm);
  updateUrl();
  document.body.dataset.settings = 'ready';
  if (params.get('demo') === 'pit') run({ label: 'demo pit', demo: demoGrid });
});
