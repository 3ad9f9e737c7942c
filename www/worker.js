// Quarry's pipeline worker (a module Worker): the page never runs the pipeline itself.
//
// Loads the threaded build (www/pkg-mt, rayon on Web Workers) when the page is
// cross-origin isolated, else the single-threaded one (www/pkg).
//
// page -> worker  {type: 'convert', id, files: [{name, bytes}], demo?: grid | 'mine', options}
// worker -> page  {type: 'ready', build, threads, version, defaults, isolated}
//                 {type: 'progress', id, stage, fraction}
//                 {type: 'done', id, result, files, torque}  (torque: a package follows)
//                 {type: 'torque', id, zip, pieces, ms} | {type: 'torque-error', id, message}
// page -> worker  {type: 'torque', id}  (the page has shown the map: pack the Torque package now)
//                 {type: 'extras', id}  (after the package: the other downloads)
//                 {type: 'brushes', id}  (the level's brushes for the view)
//                 {type: 'walk', id}  (the level's brush sides for the walkthrough)
//                 {type: 'analyse', id}  (the survey surface's skeleton and regions, on demand)
// worker -> page  {type: 'analyse-progress', id, step, fraction}
//                 {type: 'analysis', id, closed, why?, report, tables, skeleton, regions, portals, ms}
//                 | {type: 'analysis-error', id, message}
//                 {type: 'file-points', id, files, index, options}  (file `index`'s own points, to pick in)
//                 {type: 'level-point', id, index}  (the last level's point `index`, exactly)
// worker -> page  {type: 'file-points', id, index, positions, exact} | {type: 'file-points-error', id, index, message}
// worker -> page  {type: 'level-point', id, index, xyz: Float64Array | null}
// worker -> page  {type: 'brushes', id, positions, indices, brushes} | {type: 'brushes-error', id, message}
// worker -> page  {type: 'walk', id, sides, counts, start, scale, shift} | {type: 'walk-error', id, message}
// worker -> page  {type: 'extras', id, surface, points, report, report_json, zip} | {type: 'extras-error', id, message}
//                 {type: 'error', id, message, files, fatal, kind, setting?, change?, value?}
//                   (kind 'settings': the setting named, as in the URL, is at fault; see
//                   crates/web/src/worker.rs)
//                 {type: 'fatal', message}            (the worker cannot start)

let wasm = null;
let exports = null; // the module's own exports (its memory: reported after each run)
let pending = null; // {id, name}: the level of run `id` waits to be packed for Torque
let lastRun = null; // {id, name}: the run whose products the worker keeps (for 'extras')

async function load() {
  let build = 'single';
  let why = self.crossOriginIsolated ? '' : 'the page is not cross-origin isolated';
  if (self.crossOriginIsolated) {
    try {
      const mt = await import('./pkg-mt/quarry_web.js');
      exports = await mt.default();
      await mt.initThreadPool(Math.max(1, navigator.hardwareConcurrency || 2));
      wasm = mt;
      build = 'threads';
    } catch (e) {
      why = `the threaded build failed to start (${e?.message ?? e})`;
      console.warn(`Quarry: ${why}; using the single-threaded build`);
    }
  }
  if (!wasm) {
    const st = await import('./pkg/quarry_web.js');
    exports = await st.default();
    wasm = st;
  }
  postMessage({
    type: 'ready',
    build,
    why,
    threads: wasm.thread_count(),
    version: wasm.version(),
    defaults: wasm.default_options(),
    isolated: !!self.crossOriginIsolated,
  });
}

const ready = load().catch((e) => {
  postMessage({ type: 'fatal', message: `the converter could not start: ${e?.message ?? e}` });
  throw e;
});

function buffersOf(result) {
  const list = [result.map, result.torque, result.surface.positions, result.surface.indices, result.points, result.overlap, result.leak?.path, result.leak?.lin];
  return list.filter((a) => a && a.buffer instanceof ArrayBuffer).map((a) => a.buffer);
}

function convert({ id, files, demo, options }) {
  pending = null;
  lastRun = null;
  if (demo === 'mine') {
    files = [{ name: 'demo-mine.xyz', bytes: wasm.demo_mine() }];
  } else if (demo) {
    files = [{ name: 'demo-pit.xyz', bytes: wasm.demo(demo) }];
  }
  const names = files.map((f) => f.name);
  // Progress, thinned out: a stage change, its end, or every 1% / 50 ms.
  let last = { stage: '', fraction: -1, time: 0 };
  const onProgress = (stage, fraction) => {
    const now = performance.now();
    if (stage !== last.stage || fraction >= 1 || fraction - last.fraction >= 0.01 || now - last.time > 50) {
      last = { stage, fraction, time: now };
      postMessage({ type: 'progress', id, stage, fraction });
    }
  };
  // The Torque package is made after the map is posted, so the figures show first.
  const torque = (options?.torque ?? true) !== false;
  let result;
  try {
    result = wasm.convert(files, { ...(options ?? {}), torque: false }, onProgress);
  } catch (e) {
    const panic = wasm.take_panic();
    const fatal = !!panic || e instanceof WebAssembly.RuntimeError;
    const message = panic ?? (fatal ? `internal error (${e.message}); please report it with the input file` : e?.message ?? String(e));
    // kind 'settings': the setting named (as in the URL) is at fault, not the file.
    const fix = fatal ? {} : { kind: e?.kind, setting: e?.setting, change: e?.change, value: e?.value };
    postMessage({ type: 'error', id, message, files: names, fatal, ...fix });
    if (fatal) close(); // The module may be broken after a trap: the page starts a new worker.
    return;
  }
  // The module's memory after the run (it never shrinks: flat over many runs means no leak).
  const memory = exports?.memory?.buffer?.byteLength ?? 0;
  postMessage({ type: 'done', id, result, files: names, torque, memory }, buffersOf(result));
  // Packed when the page asks, after it has shown the map: on a small machine the
  // packing would otherwise take the cores the page needs to show the results.
  pending = torque ? { id, name: options?.name ?? 'quarry' } : null;
  lastRun = { id, name: options?.name ?? 'quarry' };
}

function extras({ id }) {
  if (!lastRun || lastRun.id !== id) return;
  try {
    const x = wasm.extras(lastRun.name);
    postMessage({ type: 'extras', id, ...x }, [x.surface.buffer, x.surface_obj.buffer, x.surface_glb.buffer, x.points.buffer, x.zip.buffer]);
  } catch (e) {
    postMessage({ type: 'extras-error', id, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

function brushes({ id }) {
  if (!lastRun || lastRun.id !== id) return;
  try {
    const b = wasm.brushes(0.15);
    postMessage({ type: 'brushes', id, ...b }, [b.positions.buffer, b.indices.buffer]);
  } catch (e) {
    postMessage({ type: 'brushes-error', id, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

function walk({ id }) {
  if (!lastRun || lastRun.id !== id) return;
  try {
    const w = wasm.walk_level();
    postMessage({ type: 'walk', id, ...w }, [w.sides.buffer, w.counts.buffer]);
  } catch (e) {
    postMessage({ type: 'walk-error', id, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

function analyse({ id }) {
  if (!lastRun || lastRun.id !== id) return;
  try {
    const a = wasm.analyse((step, fraction) => postMessage({ type: 'analyse-progress', id, step, fraction }));
    const buffers = a.closed ? [a.skeleton, a.regions, a.portals].flatMap((x) => [x.positions.buffer, x.colors.buffer]) : [];
    postMessage({ type: 'analysis', id, ...a }, buffers);
  } catch (e) {
    postMessage({ type: 'analysis-error', id, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

function filePoints({ id, files, index, options }) {
  try {
    const p = wasm.file_points(files, index, options);
    postMessage({ type: 'file-points', id, index, ...p }, [p.positions.buffer, p.exact.buffer]);
  } catch (e) {
    postMessage({ type: 'file-points-error', id, index, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

function levelPoint({ id, index }) {
  postMessage({ type: 'level-point', id, index, xyz: wasm.level_point(index) });
}

function packTorque({ id }) {
  if (!pending || pending.id !== id) return;
  const { name } = pending;
  pending = null;
  try {
    const t = wasm.torque_package(name);
    postMessage({ type: 'torque', id, zip: t.zip, pieces: t.pieces, ms: t.ms }, [t.zip.buffer]);
  } catch (e) {
    postMessage({ type: 'torque-error', id, message: wasm.take_panic() ?? e?.message ?? String(e) });
  }
}

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    await ready;
  } catch {
    return;
  }
  if (msg?.type === 'convert') convert(msg);
  else if (msg?.type === 'torque') packTorque(msg);
  else if (msg?.type === 'extras') extras(msg);
  else if (msg?.type === 'brushes') brushes(msg);
  else if (msg?.type === 'walk') walk(msg);
  else if (msg?.type === 'analyse') analyse(msg);
  else if (msg?.type === 'file-points') filePoints(msg);
  else if (msg?.type === 'level-point') levelPoint(msg);
};
