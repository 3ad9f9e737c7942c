// Quarry web app: numbers, units and DOM helpers shared by the page's modules.

export const $ = (id) => document.getElementById(id);

export const fmtInt = (n) => Math.round(n).toLocaleString('en-US');
export const fmtMs = (ms) => (ms >= 1000 ? `${sig(ms / 1000)} s` : `${sig(ms)} ms`);

/** `x` to `digits` significant digits (whole numbers keep all their digits). */
export function sig(x, digits = 3) {
  if (!Number.isFinite(x)) return String(x);
  if (x === 0) return '0';
  const magnitude = Math.floor(Math.log10(Math.abs(x)));
  const decimals = Math.min(20, Math.max(0, digits - 1 - magnitude));
  const rounded = Number(x.toFixed(decimals));
  return rounded.toLocaleString('en-US', { maximumFractionDigits: decimals });
}

/** The unit for lengths around `m` metres: [name, metres per unit]. */
export function lengthUnit(m) {
  const a = Math.abs(m);
  if (a >= 1 || a === 0) return ['m', 1];
  if (a >= 0.01) return ['cm', 0.01];
  return ['mm', 0.001];
}

export const fmtLength = (m) => {
  const [unit, per] = lengthUnit(m);
  return `${sig(m / per)} ${unit}`;
};

export function fmtArea(m2) {
  const a = Math.abs(m2);
  if (a >= 1e6) return `${sig(m2 / 1e6)} km²`;
  if (a >= 1 || a === 0) return `${sig(m2)} m²`;
  if (a >= 1e-4) return `${sig(m2 * 1e4)} cm²`;
  return `${sig(m2 * 1e6)} mm²`;
}

export function fmtDims(dims) {
  const [unit, per] = lengthUnit(Math.max(...dims.map(Math.abs)));
  return `${dims.map((d) => sig(d / per)).join(' × ')} ${unit}`;
}

export function fmtBytes(n) {
  if (n >= 1 << 20) return `${sig(n / (1 << 20))} MB`;
  if (n >= 1 << 10) return `${sig(n / (1 << 10))} KB`;
  return `${n} B`;
}

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

