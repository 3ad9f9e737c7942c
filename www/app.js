// Quarry web app: the page. The pipeline runs in www/worker.js; the 3D view is the
// wgpu Viewer of the single-threaded build (www/pkg). No bundler.

import initViewerModule, { Viewer } from './pkg/quarry_web.js';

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
const DEMO_GRID = 120;
const MAX_WARNINGS_SHOWN = 500;

const $ = (id) => document.getElementById(id);
const form = $('settings');
const params = new URLSearchParams(location.search);

const state = {
  worker: null,
  ready: null,
  info: null,
  runId: 0,
  running: null, // {id, input, started}
  lastInput: null, // {label, files?, demo?}
  last: null, // figures of the last conversion
  shownId: 0, // the run whose results are on the page (its Torque package may follow)
  torqueName: '',
  scene: null, // {positions, indices, points} shown in the view
  viewer: null,
  urls: [],
  renderQueued: false,
};

// ---------- formatting ----------

const fmtInt = (n) => Math.round(n).toLocaleString('en-US');
const fmtNum = (x, digits = 2) =>
  Number(x).toLocaleString('en-US', { maximumFractionDigits: digits, minimumFractionDigits: 0 });
const fmtMs = (ms) => (ms >= 1000 ? `${fmtNum(ms / 1000, 2)} s` : `${fmtNum(ms, ms < 10 ? 1 : 0)} ms`);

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

function settingsFromUrl() {
  for (const key of SETTINGS) {
    if (!params.has(key)) continue;
    const field = form.elements[key];
    const value = params.get(key);
    if (field.type === 'checkbox') field.checked = !['0', 'false', 'no', 'off'].includes(value.toLowerCase());
    else field.value = value;
  }
}

function applyDefaults(defaults) {
  // The converter's own defaults fill what the URL does not set.
  if (!defaults) return;
  for (const key of SETTINGS) {
    if (params.has(key) || !(key in defaults)) continue;
    const field = form.elements[key];
    const value = defaults[key];
    if (key === 'name') continue; // empty = from the input file
    if (field.type === 'checkbox') field.checked = !!value;
    else if (key === 'scale') field.value = value == null ? 'auto' : String(value);
    else field.value = String(value);
  }
}

function stem(name) {
  const base = name.replace(/^.*[\\/]/, '');
  const dot = base.lastIndexOf('.');
  const s = (dot > 0 ? base.slice(0, dot) : base).replace(/[^A-Za-z0-9_-]+/g, '_').replace(/^_+|_+$/g, '');
  return s || 'quarry';
}

/** The form as ConvertOptions, or throws a message for the user. */
function options(input) {
  const f = form.elements;
  const scaleText = f.scale.value.trim();
  let scale = null;
  if (scaleText !== '' && scaleText.toLowerCase() !== 'auto') {
    scale = Number(scaleText);
    if (!Number.isFinite(scale) || scale <= 0) {
      throw new Error(`Scale '${scaleText}' is not a positive number: write e.g. 32, or auto.`);
    }
  }
  const name = f.name.value.trim() || (input.demo ? 'demo-pit' : stem(input.files[0].name));
  return {
    offset: f.offset.value.trim() || '@0.1',
    side: f.side.value,
    mesh: f.mesh.value,
    max_edge: f.max_edge.value.trim() || '@8',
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
  q.set('side', f.side.value);
  q.set('mesh', f.mesh.value);
  q.set('max_edge', f.max_edge.value.trim());
  q.set('scale', f.scale.value.trim() || 'auto');
  q.set('torque', f.torque.checked ? '1' : '0');
  if (f.name.value.trim()) q.set('name', f.name.value.trim());
  for (const keep of ['backend']) if (params.has(keep)) q.set(keep, params.get(keep));
  return q;
}

function updateUrl() {
  const demo = !!state.lastInput?.demo || (!state.lastInput && params.get('demo') === 'pit');
  const q = settingsQuery(demo);
  history.replaceState(null, '', `${location.pathname}?${q}`);
  const link = settingsQuery(true);
  $('link').href = `${location.pathname}?${link}`;
}

// ---------- progress ----------

function resetStages() {
  const list = $('stages');
  list.replaceChildren(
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
}

function showConversionError(msg) {
  const files = msg.files ?? [];
  const label = files.length ? files.join(', ') : 'the input';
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
  showError(`Could not convert ${label}.`, detail, advice);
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

function fmtBytes(n) {
  if (n >= 1 << 20) return `${fmtNum(n / (1 << 20), 1)} MB`;
  if (n >= 1 << 10) return `${fmtNum(n / (1 << 10), 0)} KB`;
  return `${n} B`;
}

function showResult(msg, opts) {
  const { result } = msg;
  const s = result.stats;
  for (const url of state.urls) URL.revokeObjectURL(url);
  state.urls = [];

  download('download-map', result.map, `${opts.name}.map`, 'text/plain');
  download('download-torque', result.torque, `${opts.name}-torque.zip`, 'application/zip');
  state.torqueName = `${opts.name}-torque.zip`;
  $('torque-status').hidden = !msg.torque;
  $('torque-status').textContent = msg.torque ? 'Packing the Torque pieces…' : '';

  const dl = $('figures');
  dl.replaceChildren();
  figure(dl, 'files', 'Input', msg.files.join(', '));
  figure(dl, 'points-read', 'Points read', fmtInt(s.points_read), s.points_read);
  figure(dl, 'duplicates', 'Duplicates removed', fmtInt(s.duplicates_removed), s.duplicates_removed);
  figure(dl, 'points', 'Points', fmtInt(s.points), s.points);
  figure(dl, 'faces', 'Faces', fmtInt(s.faces), s.faces);
  figure(dl, 'brushes', 'Brushes', fmtInt(s.brushes), s.brushes);
  figure(dl, 'prisms', 'Prisms', `${fmtInt(s.prisms)}${s.converged ? ` (${fmtInt(s.converged)} converged)` : ''}`, s.prisms);
  const [dx, dy, dz] = s.dimensions;
  figure(dl, 'dimensions', 'Dimensions', `${fmtNum(dx, 1)} × ${fmtNum(dy, 1)} × ${fmtNum(dz, 1)} m`);
  figure(dl, 'area', 'Area', `${fmtNum(s.area, 0)} m²`, s.area);
  figure(dl, 'offset', 'Offset', `${fmtNum(s.offset, 3)} m, ${s.intruded ? 'intruded' : 'extruded'}`, s.offset);
  figure(dl, 'scale', 'Scale', `${fmtNum(s.scale, 4)} units per m`, s.scale);
  const t = result.times;
  figure(dl, 'time', 'Time', `${fmtMs(t.total)} (per stage under Progress)`, t.total);
  const backend = state.viewer?.backend();
  figure(dl, 'backend', '3D view', backend === 'webgpu' ? 'WebGPU' : backend === 'webgl2' ? 'WebGL2' : 'none', backend ?? 'none');
  const build = state.info?.build === 'threads' ? 'threaded' : 'single-threaded';
  figure(dl, 'threads', 'Threads', `${result.threads} (${build} build)`, result.threads);

  state.last = { stats: s, times: t, threads: result.threads, build: state.info?.build, files: msg.files };
  showWarnings(result.warnings);
  showStageTimes(t);
  $('results').hidden = false;
  $('results').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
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
        applyDefaults(msg.defaults);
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
    state.shownId = msg.id;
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
    showConversionError(msg);
    $('status').textContent = 'Conversion failed.';
    document.body.dataset.state = 'error';
    if (msg.fatal) startWorker();
  }
}

function finishRun() {
  state.running = null;
  $('cancel').hidden = true;
  $('convert').disabled = !state.lastInput;
  $('demo').disabled = false;
}

async function run(input) {
  clearErrors();
  let opts;
  try {
    opts = options(input);
  } catch (e) {
    showError('Check the settings.', e.message);
    return;
  }
  if (state.running) cancel(false);
  state.lastInput = input;
  updateUrl();
  resetStages();
  const id = ++state.runId;
  const files = input.demo ? ['demo-pit.xyz'] : input.files.map((f) => f.name);
  state.running = { id, opts, files, started: performance.now() };
  document.body.dataset.state = 'running';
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

function requestRender() {
  if (!state.viewer || state.renderQueued) return;
  state.renderQueued = true;
  requestAnimationFrame(() => {
    state.renderQueued = false;
    const v = state.viewer;
    if (!v) return;
    if (v.is_lost()) {
      recoverViewer();
      return;
    }
    try {
      v.render();
    } catch (e) {
      console.error('render', e);
    }
    // The device may be lost right after a frame (a reset, or headless Chromium on WebGPU).
    clearTimeout(state.lostCheck);
    state.lostCheck = setTimeout(() => {
      if (state.viewer === v && v.is_lost()) recoverViewer();
    }, 250);
  });
}

function fitCanvas() {
  const canvas = $('canvas');
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    state.viewer?.resize(w, h);
  }
  requestRender();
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
  requestRender();
}

/** Open a viewer on the current canvas; `prefer`: 'webgpu', 'webgl2' or undefined. */
async function openViewer(prefer, note = '') {
  const canvas = $('canvas');
  fitCanvas();
  try {
    state.viewer = await Viewer.create(canvas, prefer);
  } catch (e) {
    state.viewer = null;
    $('backend').textContent = `3D view unavailable: ${e?.message ?? e}`;
    document.body.dataset.backend = 'none';
    return;
  }
  const backend = state.viewer.backend();
  $('backend').textContent = `3D view: ${backend === 'webgpu' ? 'WebGPU' : 'WebGL2'}${note}`;
  document.body.dataset.backend = backend;
  const fig = $('fig-backend');
  if (fig) {
    fig.textContent = backend === 'webgpu' ? 'WebGPU' : 'WebGL2';
    fig.dataset.value = backend;
  }
  state.viewer.set_show_points($('show-points').checked);
  bindCanvas(canvas);
  fitCanvas();
  showScene();
}

/** The GPU device is gone: a new canvas (it keeps its first context type) and WebGL2. */
async function recoverViewer() {
  if (state.recovering) return;
  state.recovering = true;
  const old = state.viewer;
  const was = old?.backend();
  state.viewer = null;
  old?.free();
  const fresh = $('canvas').cloneNode(false);
  $('canvas').replaceWith(fresh);
  state.resizeObserver?.disconnect();
  state.resizeObserver = new ResizeObserver(fitCanvas);
  state.resizeObserver.observe(fresh);
  state.recoveries = (state.recoveries ?? 0) + 1;
  if (state.recoveries <= 3) {
    await openViewer('webgl2', was === 'webgpu' ? ' (WebGPU device was lost)' : ' (GPU device was reset)');
  } else {
    $('backend').textContent = '3D view unavailable: the GPU device keeps getting lost';
  }
  state.recovering = false;
}

function bindCanvas(canvas) {
  if (canvas.dataset.bound) return;
  canvas.dataset.bound = '1';
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 1 || e.button === 2 || e.shiftKey };
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag || !state.viewer) return;
    const dx = e.clientX - drag.x;
    const dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan || e.shiftKey) state.viewer.pan(dx, dy, canvas.clientHeight);
    else state.viewer.orbit(dx, dy);
    requestRender();
  });
  const end = () => (drag = null);
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener(
    'wheel',
    (e) => {
      e.preventDefault();
      if (!state.viewer) return;
      const scale = e.deltaMode === 1 ? 33 : e.deltaMode === 2 ? 400 : 1;
      state.viewer.zoom(e.deltaY * scale);
      requestRender();
    },
    { passive: false },
  );
  canvas.addEventListener('dblclick', () => {
    state.viewer?.reset_view();
    requestRender();
  });
  canvas.addEventListener('keydown', (e) => {
    if (!state.viewer) return;
    const step = 20;
    const keys = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, -step], ArrowDown: [0, step] };
    if (keys[e.key]) {
      e.preventDefault();
      state.viewer.orbit(...keys[e.key]);
    } else if (e.key === '+' || e.key === '=') state.viewer.zoom(-200);
    else if (e.key === '-') state.viewer.zoom(200);
    else return;
    requestRender();
  });
}

async function startViewer() {
  fitCanvas();
  try {
    await initViewerModule();
  } catch (e) {
    $('backend').textContent = `3D view unavailable: ${e?.message ?? e}`;
    return;
  }
  state.resizeObserver = new ResizeObserver(fitCanvas);
  state.resizeObserver.observe($('canvas'));
  await openViewer(params.get('backend') ?? undefined);
}

// ---------- wiring ----------

function wire() {
  const drop = $('drop');
  const input = $('files');
  input.addEventListener('change', () => {
    runFiles(input.files);
    input.value = '';
  });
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
  drop.addEventListener('keydown', (e) => {
    if (e.key === 'Enter' || e.key === ' ') {
      e.preventDefault();
      input.click();
    }
  });
  $('demo').addEventListener('click', () => run({ label: 'demo pit', demo: DEMO_GRID }));
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    if (state.lastInput) run(state.lastInput);
  });
  form.addEventListener('change', updateUrl);
  $('cancel').addEventListener('click', () => cancel());
  $('show-points').addEventListener('change', (e) => {
    state.viewer?.set_show_points(e.target.checked);
    requestRender();
  });
  $('reset-view').addEventListener('click', () => {
    state.viewer?.reset_view();
    requestRender();
  });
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
  requestRender,
});

settingsFromUrl();
resetStages();
wire();
updateUrl();
startWorker();
startViewer();
if (params.get('demo') === 'pit') {
  const grid = Number(params.get('grid')) || DEMO_GRID;
  run({ label: 'demo pit', demo: grid });
}
