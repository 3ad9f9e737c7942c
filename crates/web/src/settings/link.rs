//! A link's settings: the presets (one per use) and reading a URL's query into the
//! fields, naming every value it could not take and putting the default back.

use super::{Form, Kind, form, is_on};
use serde::Serialize;

/// Settings for one kind of survey: the values it sets (the others go back to their
/// defaults, the level name stays).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Preset {
    /// Its id, the URL's `preset=` value.
    pub id: &'static str,
    /// Its name on the page.
    pub label: &'static str,
    /// What it is for.
    pub help: &'static str,
    /// `(key, value as typed)`. A key the converter does not have (yet) is passed over.
    pub values: &'static [(&'static str, &'static str)],
}

/// The presets, one per use.
pub const PRESETS: &[Preset] = &[
    Preset {
        id: "pit",
        label: "Open pit",
        help: "A scan or survey of an open pit seen from above: re-meshed by 2.5D Delaunay, brushes below the surface, a sky over it",
        values: &[("mesh", "delaunay"), ("max_edge", "@8"), ("side", "intrude"), ("offset", "@0.1")],
    },
    Preset {
        id: "underground",
        label: "Underground",
        help: "Closed surfaces of underground workings (drives, stopes): their own faces kept, points reconstructed as a closed surface (3D), brushes around the outside, the inside open",
        values: &[("mesh", "auto"), ("method", "closed"), ("side", "extrude"), ("offset", "@0.2")],
    },
    Preset {
        id: "terrain",
        label: "Terrain",
        help: "Open ground (a DTM, a contour survey): the whole convex hull kept, thin brushes below, scaled to fit",
        values: &[
            ("mesh", "delaunay"),
            ("max_edge", "none"),
            ("side", "intrude"),
            ("offset", "@0.05"),
            ("scale", "auto"),
        ],
    },
];

/// The preset called `id`.
pub fn preset(id: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.id == id)
}

/// A URL's settings read into the fields: every setting's text (its default when the
/// URL leaves it out or gives a value it cannot be), and a notice for each value or key
/// that was not taken. `page_keys` are the page's own URL keys (`demo`, `backend`, ...),
/// which are not settings but not unknown either.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FromQuery {
    /// `(key, text)` for every setting, in the order of the form.
    pub texts: Vec<(String, String)>,
    /// The preset the link named, if it is one.
    pub preset: Option<String>,
    /// What was not taken, and what the field shows instead.
    pub notices: Vec<String>,
}

/// Read a URL's query pairs into the fields of `ConvertOptions`.
pub fn from_query(pairs: &[(String, String)], page_keys: &[&str]) -> FromQuery {
    form().from_query(pairs, page_keys)
}

/// Which preset the fields of `ConvertOptions` match, if any.
pub fn matching_preset(texts: &[(String, String)]) -> Option<&'static str> {
    form().matching_preset(texts)
}

impl Form {
    /// Read a URL's query pairs: a `preset=` first, then each setting given.
    pub fn from_query(&self, pairs: &[(String, String)], page_keys: &[&str]) -> FromQuery {
        let mut texts: Vec<(String, String)> =
            self.settings.iter().map(|s| (s.key.clone(), s.default.clone())).collect();
        let mut notices = Vec::new();
        let mut preset_id = None;
        if let Some((_, id)) = pairs.iter().find(|(k, _)| k == "preset") {
            match preset(id) {
                Some(p) => {
                    preset_id = Some(p.id.to_string());
                    for (key, value) in p.values {
                        if let Some(t) = texts.iter_mut().find(|(k, _)| k == key) {
                            t.1 = (*value).to_string();
                        }
                    }
                }
                None => {
                    let known: Vec<&str> = PRESETS.iter().map(|p| p.id).collect();
                    notices.push(format!(
                        "The link's preset={id} is not a preset (it is not one of {}); the settings are the defaults.",
                        known.join(", ")
                    ));
                }
            }
        }
        for (key, value) in pairs {
            if key == "preset" || page_keys.contains(&key.as_str()) {
                continue;
            }
            let Some(s) = self.setting(key) else {
                notices.push(format!(
                    "The link's {key}={value} is not a setting of this page; it was left out."
                ));
                continue;
            };
            let why = if value.trim().is_empty() && s.blank.is_none() {
                Some("it is empty".to_string())
            } else {
                self.parse(key, value).err()
            };
            let Some(t) = texts.iter_mut().find(|(k, _)| k == key) else { continue };
            match why {
                Some(why) => {
                    let back = match (&s.kind, t.1.as_str(), &s.blank) {
                        (Kind::Toggle, now, _) => (if is_on(now) { "on" } else { "off" }).to_string(),
                        (_, "", Some(blank)) => blank.clone(),
                        (_, "", None) => "empty".to_string(),
                        (_, now, _) => now.to_string(),
                    };
                    notices.push(format!(
                        "The link's {key}={value} is not a valid {label} ({why}); {label} is back to its default, {back}.",
                        label = s.label
                    ));
                }
                None => t.1 = value.trim().to_string(),
            }
        }
        FromQuery { texts, preset: preset_id, notices }
    }

    /// Which preset the fields match (its values set, every other setting but the level
    /// name at its default), if any.
    pub fn matching_preset(&self, texts: &[(String, String)]) -> Option<&'static str> {
        let value = |key: &str| texts.iter().find(|(k, _)| k == key).and_then(|(k, t)| self.parse(k, t).ok());
        PRESETS
            .iter()
            .find(|p| {
                self.settings.iter().filter(|s| s.blank.is_none()).all(|s| {
                    let want = match p.values.iter().find(|(k, _)| *k == s.key) {
                        Some((k, v)) => self.parse(k, v).ok(),
                        None => Some(self.default_value(&s.key)),
                    };
                    value(&s.key) == want
                })
            })
            .map(|p| p.id)
    }
}
