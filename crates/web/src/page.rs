//! The page's settings in JavaScript: the description of every setting, the presets,
//! reading a link, checking a field and building the options `convert` takes. The
//! logic is [`crate::settings`] (pure, tested natively); this only converts values.

use crate::settings::{self, FromQuery, PRESETS};
use serde::Serialize;
use wasm_bindgen::prelude::*;

fn to_js<T: Serialize>(value: &T) -> Result<JsValue, JsError> {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| JsError::new(&format!("could not pass the settings to JavaScript: {e}")))
}

fn pairs(value: JsValue) -> Result<Vec<(String, String)>, JsError> {
    serde_wasm_bindgen::from_value(value)
        .map_err(|e| JsError::new(&format!("expected [[key, text], ...]: {e}")))
}

/// Every setting, in the form's order: `[{key, label, group, kind: {type: "text" |
/// "choice" | "toggle" | "number" | "json", choices?: [[value, label]], integer?,
/// positive?}, hint, help, null, blank, default}]`, made from `ConvertOptions` (see
/// [`crate::settings`]): a field added to it shows up here with no page code.
///
/// # Errors
/// Never in practice (plain data).
#[wasm_bindgen(js_name = settings)]
pub fn setting_fields() -> Result<JsValue, JsError> {
    to_js(&settings::settings())
}

/// The presets: `[{id, label, help, values: [[key, text]]}]`.
///
/// # Errors
/// Never in practice (plain data).
#[wasm_bindgen]
pub fn presets() -> Result<JsValue, JsError> {
    to_js(&PRESETS)
}

/// Read a link's query pairs (`[[key, value]]`, in order): `{texts: [[key, text]] for
/// every setting, preset, notices: [string]}`. `page_keys`: the page's own keys.
///
/// # Errors
/// When `query` is not a list of pairs.
#[wasm_bindgen]
pub fn read_link(query: JsValue, page_keys: Vec<String>) -> Result<JsValue, JsError> {
    let keys: Vec<&str> = page_keys.iter().map(String::as_str).collect();
    let r: FromQuery = settings::from_query(&pairs(query)?, &keys);
    to_js(&r)
}

/// Why `text` is not a value of the setting `key`, in the page's words; `undefined`
/// when it is.
#[wasm_bindgen]
pub fn field_problem(key: &str, text: &str) -> Option<String> {
    settings::parse(key, text).err()
}

/// The options `convert` takes from the fields' texts (`[[key, text]]`): `{options}`,
/// or `{errors: [[key, why]]}` naming every field at fault.
///
/// # Errors
/// When `texts` is not a list of pairs.
#[wasm_bindgen]
pub fn options_from(texts: JsValue) -> Result<JsValue, JsError> {
    #[derive(Serialize)]
    struct Out {
        options: Option<serde_json::Value>,
        errors: Vec<(String, String)>,
    }
    let out = match settings::options(&pairs(texts)?) {
        Ok(o) => Out { options: Some(o), errors: Vec::new() },
        Err(errors) => Out { options: None, errors },
    };
    to_js(&out)
}

/// The preset the fields (`[[key, text]]`) match, or `undefined`.
///
/// # Errors
/// When `texts` is not a list of pairs.
#[wasm_bindgen]
pub fn matching_preset(texts: JsValue) -> Result<Option<String>, JsError> {
    Ok(settings::matching_preset(&pairs(texts)?).map(str::to_string))
}

/// Check one setting as the converter reads it: `name` as in the URL (`offset`,
/// `map.texture`, ...), `value` as `convert` takes it. Returns why it is not valid, in
/// the core's words, or `undefined` when it is.
#[wasm_bindgen]
pub fn check_setting(name: &str, value: JsValue) -> Option<String> {
    match serde_wasm_bindgen::from_value::<serde_json::Value>(value) {
        Ok(v) => settings::check(name, &v),
        Err(e) => Some(e.to_string()),
    }
}
