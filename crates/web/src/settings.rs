//! The page's settings, made from [`ConvertOptions`] itself: every field of it (as serde
//! writes it, nested fields joined by dots: `offset`, `map.texture`) is a field of the
//! page's form, a key of its URL and a value it checks, with no per-option code here.
//! What kind of field each one is comes from the core: its default (a bool is a toggle,
//! a number a number, a list JSON) and what serde takes (an enum names its variants when
//! given one it does not know, so a new variant or a new enum field shows up as a
//! choice). [`WORDS`] only adds the page's words (label, group, hint, help, choice
//! labels) to the settings it knows; a setting without words gets a label made from its
//! key. Every value is checked by the core's own parsers (serde on `ConvertOptions`), so
//! the page, the URL and the CLI cannot drift apart. Pure Rust (serde_json values):
//! tested natively, over `ConvertOptions` and over a stand-in with every kind of field.
//!
//! The link side (reading a URL's settings, presets) is [`link`].

pub mod link;

pub use link::{FromQuery, PRESETS, Preset, from_query, matching_preset, preset};

use quarry_core::pipeline::ConvertOptions;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::sync::OnceLock;

/// What kind of field a setting is on the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Kind {
    /// Free text the core parses (lengths like `@0.1`, names).
    Text,
    /// One of a few words: `(value, label)`; the null word (when the setting has one)
    /// comes first and stands for null.
    Choice {
        /// The values as the core writes them, with the page's label.
        choices: Vec<(String, String)>,
    },
    /// On or off.
    Toggle,
    /// A number.
    Number {
        /// Whole numbers only (the core's field is an integer).
        integer: bool,
        /// Above zero only (from the page's words; the core checks the rest).
        positive: bool,
    },
    /// A list or another structured value, typed as JSON.
    Json,
}

/// One field of the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// The `ConvertOptions` field as serialised, nested fields joined by dots: the URL key.
    pub key: String,
    /// The field's name on the page ("Offset").
    pub label: String,
    /// The heading it is shown under.
    pub group: String,
    /// How it is entered.
    pub kind: Kind,
    /// What to type, shown under the field ("" for none).
    pub hint: String,
    /// What it does, in a sentence (the field's tooltip).
    pub help: String,
    /// The word that stands for null ("auto", "none") when the core's field is optional.
    pub null: Option<String>,
    /// What an empty field means, when it may be left empty and that is not the default
    /// (the level name: "from the input"); `None`: empty is the default.
    pub blank: Option<String>,
    /// The default as the field shows it.
    pub default: String,
}

/// The page's words for a setting it knows. Everything but `key` may be left empty.
#[derive(Clone, Copy, Debug)]
pub struct Words {
    /// The setting.
    pub key: &'static str,
    /// Its name on the page.
    pub label: &'static str,
    /// Its heading.
    pub group: &'static str,
    /// What to type.
    pub hint: &'static str,
    /// What it does.
    pub help: &'static str,
    /// Labels of some of its choices: `(value, label)`.
    pub choices: &'static [(&'static str, &'static str)],
    /// The word for null, when not "none".
    pub null: Option<&'static str>,
    /// Numbers above zero only.
    pub positive: bool,
    /// What an empty field means, when not the default.
    pub blank: Option<&'static str>,
}

const NO_WORDS: Words = Words {
    key: "",
    label: "",
    group: "",
    hint: "",
    help: "",
    choices: &[],
    null: None,
    positive: false,
    blank: None,
};

const fn words(key: &'static str, label: &'static str, group: &'static str, help: &'static str) -> Words {
    Words { key, label, group, help, ..NO_WORDS }
}

/// The page's words for the settings it knows, in the order of the form. Settings not
/// here follow by key (serde_json's maps are sorted), under a heading made from their
/// key's first part ("More" for a top-level one).
pub const WORDS: &[Words] = &[
    Words {
        choices: &[("delaunay", "Delaunay"), ("keep", "keep faces")],
        ..words(
            "mesh",
            "Mesh",
            "Surface",
            "Keep the input's faces (auto: when every file has faces), or re-mesh the points with 2.5D Delaunay",
        )
    },
    Words {
        choices: &[("terrain", "terrain (2.5D: pits, ground)"), ("closed", "closed (3D: underground)")],
        ..words(
            "method",
            "Method",
            "Surface",
            "How points become a surface: terrain (2.5D Delaunay: open pits, ground), closed (3D Delaunay and the crust: drives, stopes, caves), or auto (closed when the points are layered in plan view; the figures say which)",
        )
    },
    Words {
        hint: "@factor, metres or none",
        ..words(
            "max_edge",
            "Max edge",
            "Surface",
            "Longest border triangle edge the Delaunay mesh keeps: @x = x times the median edge, metres, or none (the whole convex hull)",
        )
    },
    Words {
        choices: &[("auto", "auto (closed surfaces)"), ("all", "all (not an open rim)")],
        ..words(
            "holes",
            "Fill holes",
            "Surface",
            "Fill holes by Liepa's method: auto those of a closed surface (extruded, or meshed closed), all an open surface's too (never its outer rim), off none (the leak search reports them)",
        )
    },
    words(
        "umbrella",
        "Umbrella test",
        "Surface",
        "Where holes are filled, first remove the triangles that break the umbrella test (fins, pinched sheets) so their holes are filled too",
    ),
    words(
        "interpolate",
        "Interpolate",
        "Surface",
        "Even out resolution: split faces more than one standard deviation above the mean area into four, round after round",
    ),
    Words {
        hint: "auto, none, metres or @factor",
        ..words(
            "tolerance",
            "Tolerance",
            "Brushes",
            "How far the surface may move to need fewer brushes (coplanar triangles merged, the surface simplified): auto (2% of the median edge), none (a brush per triangle), metres, or @x times the median edge",
        )
    },
    Words {
        hint: "@factor or metres",
        ..words(
            "offset",
            "Offset",
            "Brushes",
            "Brush depth: @x = x times the mean edge length, or a length in metres",
        )
    },
    Words {
        choices: &[("intrude", "intrude (open pit)"), ("extrude", "extrude (underground)")],
        ..words(
            "side",
            "Side",
            "Brushes",
            "Intrude: brushes below an open surface (pits, terrain). Extrude: brushes around a closed surface (underground workings).",
        )
    },
    Words {
        hint: "units per metre or auto",
        null: Some("auto"),
        positive: true,
        ..words(
            "scale",
            "Scale",
            "Level",
            "Map units per metre; auto: 32 (a player 1.75 m tall), more for a small model (its longest side at least 8 player heights), less so the level fits the engine's world; auto refuses a level where a player would be over 28 m tall",
        )
    },
    Words {
        hint: "file names",
        blank: Some("from the input"),
        ..words("name", "Level name", "Level", "Names the downloads and the files inside the Torque package")
    },
    Words {
        hint: "shader under textures/",
        ..words(
            "map.texture",
            "Surface texture",
            "Textures",
            "Quake III shader of the surveyed surface, without textures/ (e.g. organics/dirt)",
        )
    },
    Words {
        hint: "shader under textures/",
        ..words(
            "map.sky",
            "Sky",
            "Textures",
            "Quake III sky shader of the ceiling over an open pit, without textures/",
        )
    },
    words(
        "torque",
        "Torque package",
        "Downloads",
        "Also make the Torque package: .map pieces for map2dif and a .mis mission, in a .zip",
    ),
    Words {
        choices: &[
            ("q3map", "q3map (Quake III, 32,768 brushes)"),
            ("q3map2-gtk", "q3map2 of GtkRadiant 1.5 (65,536 brushes)"),
            ("q3map2", "q3map2 2.5.17n (no fixed limit)"),
        ],
        ..words(
            "engine",
            "Compiler",
            "Downloads",
            "The Quake III map compiler the level is for: a level past its limits (brushes, planes, brush sides) is refused with the figure",
        )
    },
    Words {
        choices: &[("auto", "auto (over 128 brushes)")],
        ..words(
            "bot_clip",
            "Bots' floor",
            "Downloads",
            "Give the bots their own stepped floor (axial botclip boxes just under the ground; underground, a floor for each level of drifts and the rock between filled) and put the surface's brushes in a func_pendulum that never moves, so bspc builds the bot navigation in seconds and without warnings: auto (levels of over 128 brushes), on or off",
        )
    },
    Words {
        choices: &[("quake3", "Quake III"), ("valve220", "Valve 220 (TrenchBroom, ericw-tools)")],
        ..words(
            "format",
            "Map format",
            "Downloads",
            "How the .map's brush sides are written: Quake III (q3map2, NetRadiant) or Valve 220 with texture axes (TrenchBroom, ericw-tools)",
        )
    },
    Words {
        hint: "file units",
        ..words(
            "merge_distance",
            "Merge distance",
            "Reading",
            "Points of the combined files closer than this on every axis are one point",
        )
    },
    Words {
        choices: &[("auto", "auto (from the name)")],
        null: Some("auto"),
        ..words(
            "read.format",
            "Format",
            "Reading",
            "Read every file as this format instead of taking it from its name and content",
        )
    },
    Words {
        choices: &[("all", "every point"), ("ground", "ground only (class 2)")],
        ..words(
            "read.classes",
            "LAS points",
            "Reading",
            "Which points of a LAS/LAZ cloud are kept, by classification",
        )
    },
    Words {
        hint: "keep every n-th point",
        ..words(
            "read.thin",
            "Thin",
            "Reading",
            "Keep every n-th point of a point cloud (LAS, text points, PLY); 1 keeps all",
        )
    },
    Words {
        hint: "file units or none (curves skipped)",
        ..words(
            "read.chord",
            "Curve chord",
            "Reading",
            "DXF curves (arcs, circles, splines, bulges) become points no farther than this from the curve; none skips them",
        )
    },
    Words {
        hint: "x,y,z column numbers (e.g. 2,3,4) or auto",
        null: Some("auto"),
        ..words(
            "read.columns",
            "Columns",
            "Reading",
            "Which columns of a text point file hold x, y and z (from 1); auto detects them",
        )
    },
    Words {
        hint: "a whole number or none",
        ..words("read.max_points", "Max points", "Reading", "Refuse an input with more points than this")
    },
    Words {
        hint: "bytes or auto",
        null: Some("auto"),
        ..words(
            "memory_limit",
            "Memory limit",
            "Reading",
            "Memory a conversion may use, in bytes; auto: what is left of the browser's 4 GiB for WebAssembly",
        )
    },
];

/// The words the page reads as on and off.
const ON: [&str; 4] = ["1", "true", "yes", "on"];
const OFF: [&str; 4] = ["0", "false", "no", "off"];

/// The form of an options struct: its defaults, how the core checks a value, and one
/// [`Setting`] per leaf.
pub struct Form {
    defaults: Value,
    take: fn(Value) -> Result<(), String>,
    settings: Vec<Setting>,
}

fn take<T: DeserializeOwned>(v: Value) -> Result<(), String> {
    serde_json::from_value::<T>(v).map(|_| ()).map_err(|e| {
        // serde_json adds " at line 0 column 0" to errors of values it did not parse itself.
        let text = e.to_string();
        text.strip_suffix(" at line 0 column 0").map_or(text.clone(), str::to_string)
    })
}

/// The form of `ConvertOptions` (made once).
pub fn form() -> &'static Form {
    static FORM: OnceLock<Form> = OnceLock::new();
    FORM.get_or_init(Form::of::<ConvertOptions>)
}

/// Every setting of `ConvertOptions`, in the order of the form.
pub fn settings() -> &'static [Setting] {
    &form().settings
}

/// The setting called `key`.
pub fn setting(key: &str) -> Option<&'static Setting> {
    form().setting(key)
}

/// `ConvertOptions::default()` as serde writes it.
pub fn default_options() -> Value {
    form().defaults.clone()
}

/// Why the core would not take `value` for `key`, in its own words; `None` when it does.
pub fn check(key: &str, value: &Value) -> Option<String> {
    form().check(key, value)
}

/// A field's text as the value the core takes, or why it is not one (see [`Form::parse`]).
///
/// # Errors
/// When `text` is not a value of the setting.
pub fn parse(key: &str, text: &str) -> Result<Value, String> {
    form().parse(key, text)
}

/// A value as the field shows it (see [`Form::text_of`]).
pub fn text_of(key: &str, value: &Value) -> String {
    form().text_of(key, value)
}

/// The default of `key` as the field shows it.
pub fn default_text(key: &str) -> String {
    form().default_text(key)
}

/// The default of `key`, as the core has it.
pub fn default_value(key: &str) -> Value {
    form().default_value(key)
}

/// The options `convert` takes, from each field's text (see [`Form::options`]).
///
/// # Errors
/// Each field whose text is not a value of its setting, with the reason.
pub fn options(texts: &[(String, String)]) -> Result<Value, Vec<(String, String)>> {
    form().options(texts)
}

/// The value at a dotted `key` of `options`.
fn at<'a>(options: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(options, |v, part| v.get(part))
}

/// Every leaf of `value` by its dotted key (objects are walked into; anything else,
/// null and lists included, is a leaf).
pub fn leaves(value: &Value) -> Vec<(String, Value)> {
    fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
        match v {
            Value::Object(map) if !map.is_empty() || prefix.is_empty() => {
                for (k, child) in map {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    walk(&key, child, out);
                }
            }
            _ => out.push((prefix.to_string(), v.clone())),
        }
    }
    let mut out = Vec::new();
    walk("", value, &mut out);
    out
}

/// `{a: {b: value}}` for the key `a.b`.
fn nest(key: &str, value: Value) -> Value {
    key.rsplit('.').fold(value, |v, part| {
        let mut m = Map::new();
        m.insert(part.to_string(), v);
        Value::Object(m)
    })
}

/// Put `value` at the dotted `key` of the object `into`.
fn insert(into: &mut Map<String, Value>, key: &str, value: Value) {
    match key.split_once('.') {
        None => {
            into.insert(key.to_string(), value);
        }
        Some((head, rest)) => {
            let child = into.entry(head.to_string()).or_insert_with(|| Value::Object(Map::new()));
            if !child.is_object() {
                *child = Value::Object(Map::new());
            }
            if let Value::Object(m) = child {
                insert(m, rest, value);
            }
        }
    }
}

/// The variants serde names when refusing an unknown one: "unknown variant `?`,
/// expected one of `a`, `b`" (or "expected `a`"). `None`: not an enum of words.
fn variants(error: &str) -> Option<Vec<String>> {
    let rest = error.split_once("unknown variant")?.1;
    let rest = rest.split_once("expected")?.1;
    let names: Vec<String> = rest.split('`').skip(1).step_by(2).map(str::to_string).collect();
    (!names.is_empty()).then_some(names)
}

/// "max_edge" -> "Max edge".
fn humane(part: &str) -> String {
    let words = part.replace(['_', '-'], " ");
    let mut chars = words.chars();
    chars.next().map_or(String::new(), |c| c.to_uppercase().chain(chars).collect())
}

impl Form {
    /// The form of `T`: one setting per leaf of `T::default()`, each kind found by
    /// asking serde what it takes.
    pub fn of<T: Serialize + DeserializeOwned + Default>() -> Form {
        let defaults = serde_json::to_value(T::default()).unwrap_or(Value::Null);
        let mut form = Form { defaults, take: take::<T>, settings: Vec::new() };
        let leaves = leaves(&form.defaults);
        let known = WORDS.iter().filter(|w| leaves.iter().any(|(k, _)| k == w.key));
        let rest = leaves.iter().filter(|(k, _)| !WORDS.iter().any(|w| w.key == k));
        let order: Vec<(&str, Words)> =
            known.map(|w| (w.key, *w)).chain(rest.map(|(k, _)| (k.as_str(), NO_WORDS))).collect();
        let settings = order
            .into_iter()
            .filter_map(|(key, w)| at(&form.defaults, key).map(|d| form.infer(key, d, &w)))
            .collect();
        form.settings = settings;
        form
    }

    /// Whether the core takes `value` at `key`.
    fn takes(&self, key: &str, value: Value) -> Result<(), String> {
        (self.take)(nest(key, value))
    }

    fn infer(&self, key: &str, default: &Value, w: &Words) -> Setting {
        let null_word = w.null.unwrap_or("none");
        let probe = self.takes(key, Value::String("?".into())).err().and_then(|e| variants(&e));
        let (kind, null) = match default {
            Value::Bool(_) => (Kind::Toggle, None),
            Value::Number(n) => {
                let integer = !n.is_f64() || self.takes(key, serde_json::json!(0.5)).is_err();
                (Kind::Number { integer, positive: w.positive }, None)
            }
            Value::String(_) => match probe {
                Some(names) => (Kind::Choice { choices: self.choices(names, None, w) }, None),
                None => (Kind::Text, None),
            },
            Value::Null => {
                if let Some(names) = probe {
                    (Kind::Choice { choices: self.choices(names, Some(null_word), w) }, Some(null_word))
                } else if self.takes(key, serde_json::json!(1)).is_ok() {
                    let integer = self.takes(key, serde_json::json!(0.5)).is_err();
                    (Kind::Number { integer, positive: w.positive }, Some(null_word))
                } else if self.takes(key, Value::String("x".into())).is_ok() {
                    (Kind::Text, Some(null_word))
                } else {
                    (Kind::Json, Some(null_word))
                }
            }
            _ => (Kind::Json, None),
        };
        let (group, label) = match key.rsplit_once('.') {
            Some((head, last)) => (humane(head.split('.').next().unwrap_or(head)), humane(last)),
            None => ("More".to_string(), humane(key)),
        };
        let hint = if !w.hint.is_empty() {
            w.hint.to_string()
        } else {
            let or_null = null.map_or(String::new(), |n| format!(" or {n}"));
            match &kind {
                Kind::Number { integer: true, .. } => format!("a whole number{or_null}"),
                Kind::Number { .. } => format!("a number{or_null}"),
                Kind::Json => format!("JSON, e.g. {}", serde_json::to_string(default).unwrap_or_default()),
                Kind::Text if null.is_some() => format!("empty: {null_word}"),
                _ => String::new(),
            }
        };
        let mut s = Setting {
            key: key.to_string(),
            label: if w.label.is_empty() { label } else { w.label.to_string() },
            group: if w.group.is_empty() { group } else { w.group.to_string() },
            kind,
            hint,
            help: if w.help.is_empty() {
                format!("The converter's {key} setting (the same in the link and on the command line)")
            } else {
                w.help.to_string()
            },
            null: null.map(str::to_string),
            blank: w.blank.map(str::to_string),
            default: String::new(),
        };
        if s.blank.is_none() {
            s.default = text_as(&s, default);
        }
        s
    }

    fn choices(&self, names: Vec<String>, null: Option<&str>, w: &Words) -> Vec<(String, String)> {
        let label =
            |v: &str| w.choices.iter().find(|(c, _)| *c == v).map_or(v.to_string(), |(_, l)| l.to_string());
        null.map(|n| (n.to_string(), label(n)))
            .into_iter()
            .chain(names.iter().map(|v| (v.clone(), label(v))))
            .collect()
    }

    /// Every setting, in the order of the form.
    pub fn settings(&self) -> &[Setting] {
        &self.settings
    }

    /// The setting called `key`.
    pub fn setting(&self, key: &str) -> Option<&Setting> {
        self.settings.iter().find(|s| s.key == key)
    }

    /// The default of `key`, as the core has it.
    pub fn default_value(&self, key: &str) -> Value {
        at(&self.defaults, key).cloned().unwrap_or(Value::Null)
    }

    /// The default of `key` as the field shows it.
    pub fn default_text(&self, key: &str) -> String {
        self.text_of(key, &self.default_value(key))
    }

    /// Why the core would not take `value` for `key`, in its own words; `None` when it does.
    pub fn check(&self, key: &str, value: &Value) -> Option<String> {
        if at(&self.defaults, key).is_none() {
            return Some(format!("there is no setting called {key}"));
        }
        self.takes(key, value.clone()).err()
    }

    /// A field's text as the value the core takes, or why it is not one (the page's
    /// words: it follows "… is not a valid Offset (" in a notice, and stands beside the
    /// field). An empty text is the default (or null, for a setting with a `blank`).
    ///
    /// # Errors
    /// When `text` is not a value of the setting: not one of the choices, not a number,
    /// not a length the core parses, and so on.
    pub fn parse(&self, key: &str, text: &str) -> Result<Value, String> {
        let Some(s) = self.setting(key) else { return Err(format!("there is no setting called {key}")) };
        let t = text.trim();
        if t.is_empty() {
            return Ok(if s.blank.is_some() { Value::Null } else { self.default_value(key) });
        }
        if s.null.as_deref().is_some_and(|n| t.eq_ignore_ascii_case(n)) {
            return Ok(Value::Null);
        }
        let or_null = s.null.as_deref().map_or(String::new(), |n| format!(" nor {n}"));
        let value = match &s.kind {
            Kind::Toggle => {
                let lower = t.to_ascii_lowercase();
                if ON.contains(&lower.as_str()) {
                    Value::Bool(true)
                } else if OFF.contains(&lower.as_str()) {
                    Value::Bool(false)
                } else {
                    return Err("it is neither on (1) nor off (0)".into());
                }
            }
            Kind::Choice { choices } => {
                if !choices.iter().any(|(v, _)| v == t) {
                    let known: Vec<&str> = choices.iter().map(|(v, _)| v.as_str()).collect();
                    return Err(format!("it is not one of {}", known.join(", ")));
                }
                Value::String(t.to_string())
            }
            Kind::Number { integer: true, positive } => {
                let whole = if *positive { "a whole number above 0" } else { "a whole number" };
                let bad = || {
                    if or_null.is_empty() {
                        format!("it is not {whole}")
                    } else {
                        format!("it is neither {whole}{or_null}")
                    }
                };
                let v = if let Ok(i) = t.parse::<i64>() {
                    Value::from(i)
                } else if let Ok(u) = t.parse::<u64>() {
                    Value::from(u)
                } else {
                    return Err(bad());
                };
                if *positive && v.as_i64().is_some_and(|i| i <= 0) {
                    return Err(bad());
                }
                if self.takes(key, v.clone()).is_err() && v.as_i64().is_some_and(|i| i < 0) {
                    return Err(if or_null.is_empty() {
                        "it is not a whole number of 0 or more".into()
                    } else {
                        format!("it is neither a whole number of 0 or more{or_null}")
                    });
                }
                v
            }
            Kind::Number { integer: false, positive } => {
                let a = if *positive { "a positive number" } else { "a number" };
                let bad = || {
                    if or_null.is_empty() {
                        format!("it is not {a}")
                    } else {
                        format!("it is neither {a}{or_null}")
                    }
                };
                let x: f64 = t.parse().map_err(|_| bad())?;
                if !x.is_finite() || (*positive && x <= 0.0) {
                    return Err(bad());
                }
                serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
            }
            // A list may be typed without its brackets, as on the command line (2,3,4).
            Kind::Json => match serde_json::from_str(t) {
                Ok(v) => v,
                Err(e) => match serde_json::from_str(&format!("[{t}]")) {
                    Ok(v) if !t.starts_with(['[', '{', '"']) => v,
                    _ => return Err(format!("it is not JSON ({e})")),
                },
            },
            Kind::Text => Value::String(t.to_string()),
        };
        match self.check(key, &value) {
            Some(why) => Err(why),
            None => Ok(value),
        }
    }

    /// A value as the field shows it (and the URL carries it): the null word for null,
    /// `1`/`0` for a toggle, JSON for a list, the text itself otherwise.
    pub fn text_of(&self, key: &str, value: &Value) -> String {
        match self.setting(key) {
            Some(s) => text_as(s, value),
            None => serde_json::to_string(value).unwrap_or_default(),
        }
    }

    /// The options `convert` takes, from each field's text: `Ok` with the nested object,
    /// or `Err` with every field at fault as `(key, why)`. Keys left out keep their
    /// defaults; a blank level name is left out (the caller names the level).
    ///
    /// # Errors
    /// Each field whose text is not a value of its setting, with the reason.
    pub fn options(&self, texts: &[(String, String)]) -> Result<Value, Vec<(String, String)>> {
        let mut out = Map::new();
        let mut bad = Vec::new();
        for (key, text) in texts {
            match self.parse(key, text) {
                Ok(Value::Null) if self.setting(key).is_some_and(|s| s.blank.is_some()) => {}
                Ok(v) => insert(&mut out, key, v),
                Err(why) => bad.push((key.clone(), why)),
            }
        }
        if bad.is_empty() { Ok(Value::Object(out)) } else { Err(bad) }
    }
}

fn text_as(s: &Setting, value: &Value) -> String {
    match value {
        Value::Null => s.null.clone().unwrap_or_default(),
        Value::Bool(b) => if *b { "1" } else { "0" }.to_string(),
        Value::String(t) => t.clone(),
        Value::Number(n) => match n.as_f64() {
            _ if !n.is_f64() => n.to_string(),
            // Whole numbers without ".0"; others in Rust's shortest round-trip form.
            Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{}", x as i64),
            Some(x) => format!("{x}"),
            None => n.to_string(),
        },
        other => serde_json::to_string(other).unwrap_or_default(),
    }
}

/// Whether a toggle's text reads as on.
pub fn is_on(text: &str) -> bool {
    ON.contains(&text.trim().to_ascii_lowercase().as_str())
}

#[cfg(test)]
mod tests;
