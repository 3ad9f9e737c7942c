//! A panic must never kill the worker silently.
//!
//! On wasm32 a panic aborts: the call that panicked throws `RuntimeError: unreachable`
//! and the message is lost. The hook writes the message to the console and keeps it,
//! so the worker can report it with [`take_panic`] and start afresh.

use std::sync::{Mutex, Once};
use wasm_bindgen::prelude::*;

static LAST: Mutex<Option<String>> = Mutex::new(None);
static INSTALL: Once = Once::new();

/// Install the hook (idempotent). Runs at module start.
#[wasm_bindgen(start)]
pub fn install_panic_hook() {
    INSTALL.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let text = format!(
                "quarry-web panicked (an internal error; please report it with the input file): {info}"
            );
            web_sys::console::error_1(&JsValue::from_str(&text));
            if let Ok(mut last) = LAST.lock() {
                *last = Some(text);
            }
        }));
    });
}

/// The message of the last panic, once; `undefined` when there was none.
#[wasm_bindgen]
pub fn take_panic() -> Option<String> {
    LAST.lock().ok().and_then(|mut last| last.take())
}
