//! # quarry-web
//!
//! Quarry in the browser. A thin adapter: the pipeline is `quarry-core`, unchanged.
//!
//! ```text
//!  page (www/app.js) ──postMessage──▶ worker (www/worker.js)
//!      │                                   │ convert(files, options, on_progress)
//!      │                                   ▼
//!      │                          quarry_core::pipeline::convert  (rayon pool when threaded)
//!      │◀── progress, result (Uint8Array, Float32Array, stats, warnings, stage times)
//!      ▼
//!  Viewer (wgpu: WebGPU, else WebGL2) on the page's canvas: it listens to the canvas
//!  itself (gloo-events) and recovers from a lost GPU device on a new canvas
//! ```
//!
//! Two builds: single-threaded (stable, page + worker, with the viewer) and threaded
//! (nightly, atomics, `threads` feature, worker only). The worker picks the threaded one
//! when the page is cross-origin isolated.
//!
//! Everything that touches JavaScript is compiled for `wasm32` only; the pure parts
//! ([`buffers`], [`camera`], [`controls`], [`pick`], [`walkthrough`]) build and test natively too.

pub mod buffers;
pub mod camera;
pub mod controls;
pub mod pick;
pub mod report;
pub mod settings;
pub mod walkthrough;

#[cfg(target_arch = "wasm32")]
mod page;
#[cfg(target_arch = "wasm32")]
mod panic;
#[cfg(all(target_arch = "wasm32", feature = "viewer"))]
mod viewer;
#[cfg(target_arch = "wasm32")]
mod worker;

#[cfg(target_arch = "wasm32")]
pub use page::{
    check_setting, field_problem, matching_preset, options_from, presets, read_link, setting_fields,
};
#[cfg(target_arch = "wasm32")]
pub use panic::{install_panic_hook, take_panic};
#[cfg(all(target_arch = "wasm32", feature = "viewer"))]
pub use viewer::Viewer;
#[cfg(target_arch = "wasm32")]
pub use worker::{
    convert, default_options, demo, extras, file_points, level_point, thread_count, torque_package, version,
    walk_level,
};

/// Start the rayon pool on Web Workers (threaded build only): `await initThreadPool(n)`.
#[cfg(all(target_arch = "wasm32", feature = "threads"))]
pub use wasm_bindgen_rayon::init_thread_pool;
