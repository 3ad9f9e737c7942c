// Quarry web app: the input files. Several files are combined into one level; each is
// listed with its size and, after a conversion, what the converter read from it (format,
// points and faces kept, its registration's residuals); each may be removed, and each
// may be placed into the global frame (the thesis's 4-point frame, or reference pairs).

import { el, fmtBytes, fmtInt, sig } from './format.js';

/** A file's placement could not be read; names the file and says what to type. */
export class PlacementError extends Error {
  constructor(file, message) {
    super(`${file}: ${message}`);
    this.file = file;
  }
}

const FRAME_HELP =
  '4 lines of x y z in this file’s coordinates: the global origin, then the global points (1, 0, 0), (0, 1, 0) and (0, 0, 1)';
const PAIRS_HELP = 'one pair a line: x y z in this file, then X Y Z in the global frame (3 lines or more)';

/** Lines of numbers: [[n, ...], ...] (blank lines skipped; commas or spaces between). */
function numberLines(text) {
  return text
    .split('\n')
    .map((l) => l.trim())
    .filter((l) => l)
    .map((l) => l.split(/[\s,;]+/).map(Number));
}

/**
 * A picked coordinate as typed: 12 significant digits of its magnitude (at least of 1),
 * so the rounding of a round trip through the level's origin (-0.05000000000000071)
 * reads as the file's -0.05, and a survey coordinate keeps its micrometres.
 */
export function coordinate(x) {
  const decimals = Math.min(15, Math.max(0, 11 - Math.floor(Math.log10(Math.max(Math.abs(x), 1)))));
  const r = Number(x.toFixed(decimals));
  return String(Object.is(r, -0) ? 0 : r);
}

/** The registration the core takes (see quarry_core::register::Registration), or null. */
export function placement(name, mode, text) {
  if (mode === 'none') return null;
  const lines = numberLines(text);
  const bad = lines.findIndex((l) => l.some((x) => !Number.isFinite(x)));
  if (bad >= 0) throw new PlacementError(name, `${mode === 'frame' ? 'Frame' : 'Reference pairs'}: line ${bad + 1} is not all numbers.`);
  if (mode === 'frame') {
    if (lines.length !== 4 || lines.some((l) => l.length !== 3)) {
      throw new PlacementError(name, `Frame: give ${FRAME_HELP}.`);
    }
    const [origin, x, y, z] = lines;
    return { frame: { origin, x, y, z } };
  }
  if (lines.length < 3 || lines.some((l) => l.length !== 6)) {
    throw new PlacementError(name, `Reference pairs: give ${PAIRS_HELP}.`);
  }
  return { pairs: { pairs: lines.map((l) => ({ local: l.slice(0, 3), global: l.slice(3) })), model: 'auto' } };
}

export class FileList {
  /**
   * `list`: the <ul>; `onChange()` when a file is removed or placed differently;
   * `onPick(i, which)` when a reference pair's point is to be picked in the view
   * (`which`: 'local', in file i's own points, or 'global', in the level's).
   */
  constructor(list, { onChange, onPick } = {}) {
    this.list = list;
    this.onChange = onChange ?? (() => {});
    this.onPick = onPick ?? (() => {});
    this.files = []; // {name, bytes, mode, text}
    this.level = false; // a level is shown: its points are the global frame to pick in
  }

  /** Whether a level is shown (the "Pick in the level" buttons need one). */
  setLevel(shown) {
    this.level = shown;
    for (const b of this.list.querySelectorAll('.pick-global')) {
      b.disabled = !shown;
      b.title = shown ? '' : 'Convert first: the level’s points are the global frame';
    }
  }

  /**
   * A picked point into file i's reference pairs: 'local' starts a new pair with it,
   * 'global' completes the last pair. Returns what to say: {ok, message}.
   */
  addPick(i, which, xyz) {
    const f = this.files[i];
    if (!f) return { ok: false, message: 'That file is no longer in the list.' };
    const coords = [...xyz].map(coordinate).join(' ');
    const lines = f.text.split('\n').filter((l) => l.trim());
    const last = lines.length ? numberLines(lines[lines.length - 1])[0] : null;
    const open = last && last.length === 3;
    if (which === 'local') {
      if (open) lines.pop();
      lines.push(coords);
    } else {
      if (!open) return { ok: false, message: `Pick a point in ${f.name} first, then the same spot in the level.` };
      lines[lines.length - 1] = `${lines[lines.length - 1]}  ${coords}`;
    }
    f.text = `${lines.join('\n')}\n`;
    const text = document.getElementById(`file-${i}-place`);
    if (text) text.value = f.text;
    const done = lines.filter((l) => numberLines(l)[0].length === 6).length;
    const message =
      which === 'local'
        ? `Pair ${lines.length}: ${coords} in ${f.name}. Now pick the same spot in the level.`
        : `Pair ${lines.length} complete (${done} of at least 3).${done >= 3 ? ' Convert to place the file.' : ''}`;
    return { ok: true, message };
  }

  set(files) {
    this.files = files.map((f) => ({ ...f, mode: 'none', text: '' }));
    this.draw();
  }

  add(files) {
    const names = new Set(files.map((f) => f.name));
    this.files = [...this.files.filter((f) => !names.has(f.name)), ...files.map((f) => ({ ...f, mode: 'none', text: '' }))];
    this.draw();
  }

  clear() {
    this.files = [];
    this.draw();
  }

  /** The files as the worker takes them: [{name, bytes, registration?}]; throws a PlacementError. */
  inputs() {
    return this.files.map((f) => {
      const registration = placement(f.name, f.mode, f.text);
      return registration ? { name: f.name, bytes: f.bytes, registration } : { name: f.name, bytes: f.bytes };
    });
  }

  draw() {
    // A keyboard user in the list keeps the focus where it was: the rows are new
    // elements, so the one with the same id takes it (or, when that row is gone, the
    // list's next stop, Add files), never the page's body.
    const had = this.list.contains(document.activeElement) ? document.activeElement.id : null;
    this.list.replaceChildren(...this.files.map((f, i) => this.row(f, i)));
    this.list.hidden = this.files.length === 0;
    if (had !== null) (document.getElementById(had) ?? document.getElementById('add'))?.focus();
  }

  row(f, i) {
    const id = `file-${i}`;
    const remove = el('button', { type: 'button', class: 'button small', id: `${id}-remove`, 'aria-label': `Remove ${f.name}` }, 'Remove');
    remove.addEventListener('click', () => {
      this.files.splice(i, 1);
      this.draw();
      this.onChange('remove');
    });
    const mode = el('select', { id: `${id}-mode`, 'aria-label': `Placement of ${f.name}` },
      el('option', { value: 'none' }, 'as it is'),
      el('option', { value: 'frame' }, 'by a frame (4 points)'),
      el('option', { value: 'pairs' }, 'by reference pairs'));
    mode.value = f.mode;
    const text = el('textarea', { id: `${id}-place`, rows: '4', spellcheck: 'false', 'aria-label': `Placement points of ${f.name}` });
    text.value = f.text;
    const help = el('span', { class: 'hint', id: `${id}-help` });
    const pickLocal = el('button', { type: 'button', class: 'button small pick-local', id: `${id}-pick-local` }, 'Pick in this file');
    const pickGlobal = el('button', { type: 'button', class: 'button small pick-global', id: `${id}-pick-global` }, 'Pick in the level');
    pickGlobal.disabled = !this.level;
    if (!this.level) pickGlobal.title = 'Convert first: the level’s points are the global frame';
    pickLocal.addEventListener('click', () => this.onPick(i, 'local'));
    pickGlobal.addEventListener('click', () => this.onPick(i, 'global'));
    const picks = el('div', { class: 'row pick-row', id: `${id}-picks` }, pickLocal, pickGlobal);
    const showMode = () => {
      text.hidden = mode.value === 'none';
      picks.hidden = mode.value !== 'pairs';
      help.textContent = mode.value === 'frame' ? FRAME_HELP : mode.value === 'pairs' ? PAIRS_HELP : 'in the global frame already';
      text.placeholder = mode.value === 'frame' ? '0 0 0\n1 0 0\n0 1 0\n0 0 1' : '0 0 0  1000 2000 300\n…';
    };
    const summary = el('summary', { id: `${id}-placement`, class: 'small' }, '');
    const showSummary = () => {
      summary.textContent = `Placed ${mode.options[mode.selectedIndex].textContent}`;
    };
    showMode();
    showSummary();
    mode.addEventListener('change', () => {
      f.mode = mode.value;
      showMode();
      showSummary();
    });
    text.addEventListener('change', () => {
      f.text = text.value;
    });
    return el('li', { class: 'file', dataset: { name: f.name } },
      el('div', { class: 'row file-head' },
        el('span', { class: 'file-name', title: f.name }, f.name),
        el('span', { class: 'note' }, fmtBytes(f.bytes.byteLength)),
        remove),
      el('p', { class: 'file-read note', id: `${id}-read` }, ''),
      el('details', { class: 'file-place', ...(f.mode !== 'none' ? { open: '' } : {}) },
        summary,
        el('div', { class: 'file-place-body' }, el('label', { for: `${id}-mode`, class: 'small' }, 'Placed '), mode, help, text, picks)));
  }

  /** What the converter read from each file (stats.inputs of a conversion). */
  showRead(inputs) {
    for (const [i, f] of this.files.entries()) {
      const box = document.getElementById(`file-${i}-read`);
      const s = inputs?.find((x) => x.name === f.name || x.files?.includes(f.name));
      if (!box) continue;
      if (!s) {
        box.textContent = '';
        continue;
      }
      const others = (s.files ?? []).filter((n) => n !== f.name);
      const with_ = others.length ? ` (with ${others.join(', ')})` : '';
      let text = `${s.format}${with_}: ${fmtInt(s.vertices)} points, ${fmtInt(s.triangles)} faces kept`;
      if (s.unused) text += `, ${fmtInt(s.unused)} in no face`;
      if (s.registration) {
        text += `; placed by ${s.registration === 'frame' ? 'its frame' : `${s.registration}, ${s.pairs} pairs`}`;
        if (s.registration !== 'frame') text += `, residuals rms ${sig(s.residual_rms)}, max ${sig(s.residual_max)}`;
      }
      box.textContent = text;
      box.dataset.vertices = String(s.vertices);
      box.dataset.triangles = String(s.triangles);
      if (s.registration) box.dataset.registration = s.registration;
    }
  }
}
