// Quarry web app: the settings form, built from the converter's own description of
// every setting (crates/web/src/settings.rs: key, label, kind, default, help), read
// from and written to the URL, each field checked by the core's parsers as it is typed.

import { $, el } from './format.js';

/** The page's own URL keys: not settings, and not unknown either. */
export const PAGE_KEYS = ['demo', 'grid', 'backend', 'preset', 'view', 'color', 'layer', 'layers', 'notify_ms'];

const fieldId = (key) => `set-${key.replace(/\./g, '-')}`;
const errorId = (key) => `err-${key.replace(/\./g, '-')}`;

/** A field's text could not be taken; `errors` lists every field at fault as [key, why]. */
export class SettingsError extends Error {
  constructor(errors, label, text) {
    const [key, why] = errors[0];
    super(`${label(key)} '${text(key)}': ${why}.`);
    this.errors = errors;
    this.key = key;
  }
}

export class Settings {
  /** `wasm`: the page's module (settings, presets, read_link, field_problem, options_from, matching_preset). */
  constructor(form, wasm, { onChange } = {}) {
    this.form = form;
    this.wasm = wasm;
    this.onChange = onChange ?? (() => {});
    this.fields = wasm.settings();
    this.presets = wasm.presets();
    this.byKey = new Map(this.fields.map((f) => [f.key, f]));
    this.linked = new Set(); // the settings the page's link named: kept in the URL
    this.build();
  }

  label(key) {
    return this.byKey.get(key)?.label ?? key;
  }

  /** The form: the preset chooser, then one fieldset per group, each field with its hint and its error. */
  build() {
    const groups = new Map();
    for (const f of this.fields) {
      if (!groups.has(f.group)) groups.set(f.group, []);
      groups.get(f.group).push(f);
    }
    const preset = el('select', { id: 'preset', name: 'preset', 'aria-describedby': 'preset-help' },
      el('option', { value: '' }, 'custom'),
      ...this.presets.map((p) => el('option', { value: p.id, title: p.help }, p.label)));
    const presetRow = el('div', { class: 'field wide preset' },
      el('label', { for: 'preset' }, 'Use'), preset, el('span', { class: 'hint', id: 'preset-help' }, 'presets per kind of survey'));
    const sets = [...groups].map(([group, fields]) =>
      el('fieldset', { class: 'group', dataset: { group } }, el('legend', {}, group), ...fields.map((f) => this.field(f))));
    $('settings-fields').replaceChildren(presetRow, ...sets);

    preset.addEventListener('change', () => {
      if (preset.value) this.applyPreset(preset.value);
      this.changed();
    });
    for (const f of this.fields) {
      const input = this.input(f.key);
      input.addEventListener(f.kind.type === 'text' || f.kind.type === 'number' ? 'input' : 'change', () => {
        this.validate(f.key);
        this.syncPreset();
        this.changed();
      });
    }
  }

  field(f) {
    const id = fieldId(f.key);
    const described = [];
    const hint = f.hint || (f.blank ? `empty: ${f.blank}` : '');
    if (hint) described.push(`${id}-hint`);
    described.push(errorId(f.key));
    const common = { id, name: f.key, title: f.help, 'aria-describedby': described.join(' ') };
    if (f.kind.type === 'toggle') {
      return el('div', { class: 'field wide', dataset: { key: f.key } },
        el('label', { class: 'check' }, el('input', { type: 'checkbox', ...common }), ` ${f.label}`),
        el('span', { class: 'field-error', id: errorId(f.key), 'aria-live': 'polite' }));
    }
    let input;
    if (f.kind.type === 'choice') {
      input = el('select', common, ...f.kind.choices.map(([value, label]) => el('option', { value }, label)));
    } else {
      input = el('input', { ...common, spellcheck: 'false', autocomplete: 'off', ...(f.blank ? { placeholder: f.blank } : {}) });
    }
    return el('div', { class: 'field', dataset: { key: f.key } },
      el('label', { for: id }, f.label),
      input,
      ...(hint ? [el('span', { class: 'hint', id: `${id}-hint` }, hint)] : []),
      el('span', { class: 'field-error', id: errorId(f.key), 'aria-live': 'polite' }));
  }

  input(key) {
    return this.form.elements[key];
  }

  text(key) {
    const input = this.input(key);
    if (!input) return '';
    return input.type === 'checkbox' ? (input.checked ? '1' : '0') : input.value.trim();
  }

  setText(key, text) {
    const input = this.input(key);
    if (!input) return;
    if (input.type === 'checkbox') input.checked = /^(1|true|yes|on)$/i.test(text);
    else input.value = text;
  }

  /** Every field as [key, text]. */
  texts() {
    return this.fields.map((f) => [f.key, this.text(f.key)]);
  }

  /** The page's words beside a field: why its text is not a value of the setting ('' when it is). */
  validate(key) {
    const why = this.wasm.field_problem(key, this.text(key)) ?? '';
    this.show(key, why);
    return why;
  }

  show(key, why) {
    const input = this.input(key);
    const box = document.getElementById(errorId(key));
    if (box) box.textContent = why ? `${this.label(key)}: ${why}` : '';
    if (input) {
      if (why) input.setAttribute('aria-invalid', 'true');
      else input.removeAttribute('aria-invalid');
    }
  }

  /** Mark `key` as the field at fault (a conversion's settings error), or clear every mark. */
  mark(key, why = '') {
    for (const f of this.fields) if (f.key !== key) this.show(f.key, this.wasm.field_problem(f.key, this.text(f.key)) ?? '');
    if (key) {
      this.input(key)?.setAttribute('aria-invalid', 'true');
      const box = document.getElementById(errorId(key));
      if (box && why) box.textContent = why;
    }
  }

  /** The options `convert` takes, or throws a SettingsError naming each field at fault. */
  options() {
    const out = this.wasm.options_from(this.texts());
    for (const f of this.fields) this.show(f.key, '');
    if (out.errors.length) {
      for (const [key, why] of out.errors) this.show(key, why);
      throw new SettingsError(out.errors, (k) => this.label(k), (k) => this.text(k));
    }
    return out.options;
  }

  /** The URL's settings into the form: returns the notices for what was not taken. */
  readLink(params) {
    const r = this.wasm.read_link([...params.entries()], PAGE_KEYS);
    this.linked = new Set([...params.keys()].filter((k) => this.byKey.has(k)));
    for (const [key, text] of r.texts) this.setText(key, text);
    this.syncPreset();
    return r.notices;
  }

  applyPreset(id) {
    const p = this.presets.find((x) => x.id === id);
    if (!p) return;
    for (const f of this.fields) {
      if (f.blank) continue; // the level name stays
      const given = p.values.find(([k]) => k === f.key);
      this.setText(f.key, given ? given[1] : f.default);
      this.show(f.key, '');
    }
    $('preset').value = id;
  }

  /** The preset chooser shows the preset the fields match, else "custom". */
  syncPreset() {
    const select = $('preset');
    if (select) select.value = this.wasm.matching_preset(this.texts()) ?? '';
  }

  preset() {
    return $('preset')?.value || '';
  }

  /**
   * The settings as URL pairs: the preset they match, then each setting that differs
   * from the preset's value (or the default), or that the page's link named.
   */
  query(q = new URLSearchParams()) {
    const id = this.preset();
    const preset = this.presets.find((p) => p.id === id);
    if (preset) q.set('preset', id);
    for (const [key, text] of this.texts()) {
      const f = this.byKey.get(key);
      if (text === '' && f?.blank) continue;
      const base = preset?.values.find(([k]) => k === key)?.[1] ?? f?.default;
      if (text !== base || this.linked.has(key)) q.set(key, text);
    }
    return q;
  }

  changed() {
    this.onChange();
  }
}
