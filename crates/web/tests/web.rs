//! quarry-web in headless Chromium:
//! `CHROMEDRIVER=/usr/bin/chromedriver cargo test -p quarry-web --target wasm32-unknown-unknown`
//! (Chrome flags in crates/web/webdriver.json).
//!
//! - the .map and Torque .zip made in wasm are byte-identical to the native run
//!   (figures in tests/cases/demo-pit-40/expected.toml, written from the native CLI);
//! - the viewer draws the demo surface on WebGL2 and WebGPU (pixels read back from a
//!   texture: a WebGPU canvas is blank in headless screenshots);
//! - the viewer listens to its canvas itself (keys, drags, the wheel), and after a lost
//!   device it draws on a new canvas with WebGL2 and listens to that one;
//! - settings errors carry the setting's name for the page; `check_setting` uses the
//!   core's own parsers.
#![cfg(target_arch = "wasm32")]

use js_sys::{Array, Float32Array, Object, Reflect, Uint8Array, Uint32Array};
use quarry_core::NoProgress;
use quarry_core::demo::{self, PitOptions};
use quarry_core::pipeline::{self, ConvertOptions, Input};
use quarry_web::Viewer;
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

const EXPECTED: &str = include_str!("../../../tests/cases/demo-pit-40/expected.toml");

/// FNV-1a, 64 bits.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The value of `key = value` in expected.toml, quotes removed.
fn expected(key: &str) -> String {
    for line in EXPECTED.lines() {
        if let Some((k, v)) = line.split_once('=')
            && k.trim() == key
        {
            return v.trim().trim_matches('"').to_string();
        }
    }
    panic!("expected.toml has no `{key}`");
}

#[expect(clippy::field_reassign_with_default, reason = "PitOptions is non_exhaustive")]
fn demo_bytes(grid: usize) -> Vec<u8> {
    let mut o = PitOptions::default();
    o.grid = grid;
    demo::pit(&o)
}

fn log(msg: &str) {
    web_sys::console::log_1(&JsValue::from_str(msg));
}

#[wasm_bindgen_test]
fn fnv_reference_values() {
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
}

#[wasm_bindgen_test]
fn core_in_wasm_matches_native() {
    let input = Input::new("demo-pit.xyz", demo_bytes(40));
    let out = match pipeline::convert(&[input], &ConvertOptions::default(), &mut NoProgress) {
        Ok(out) => out,
        Err(e) => panic!("convert failed: {e}"),
    };
    assert_eq!(out.map.len().to_string(), expected("map_bytes"), "map size");
    assert_eq!(format!("{:016x}", fnv1a64(&out.map)), expected("map_fnv1a64"), "map hash");
    let zip = out.torque_zip.as_deref().unwrap_or_default();
    assert!(zip.starts_with(b"PK"), "the Torque package is a zip");
    assert_eq!(format!("{:016x}", fnv1a64(zip)), expected("zip_fnv1a64"), "zip hash");
    assert_eq!(out.stats.brushes.to_string(), expected("brushes"), "brushes");
}

fn get(obj: &JsValue, key: &str) -> JsValue {
    Reflect::get(obj, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn demo_files() -> Array {
    let file = Object::new();
    let _ = Reflect::set(&file, &"name".into(), &"demo-pit.xyz".into());
    let _ = Reflect::set(&file, &"bytes".into(), &quarry_web::demo(40).into());
    Array::of1(&file)
}

/// The same through the worker API (typed arrays in and out), with progress.
#[wasm_bindgen_test]
fn worker_api_matches_native_and_reports_progress() {
    let seen = Array::new();
    let seen2 = seen.clone();
    let cb = wasm_bindgen::closure::Closure::<dyn FnMut(String, f64)>::new(move |stage: String, f: f64| {
        seen2.push(&format!("{stage}:{f}").into());
    });
    let options = Object::new();
    let result = match quarry_web::convert(&demo_files(), options.into(), cb.as_ref().unchecked_ref()) {
        Ok(r) => r,
        Err(e) => panic!("convert failed: {:?}", e),
    };
    let map = Uint8Array::new(&get(&result, "map")).to_vec();
    assert_eq!(format!("{:016x}", fnv1a64(&map)), expected("map_fnv1a64"));
    let zip = Uint8Array::new(&get(&result, "torque")).to_vec();
    assert_eq!(format!("{:016x}", fnv1a64(&zip)), expected("zip_fnv1a64"));
    let stats = get(&result, "stats");
    assert_eq!(get(&stats, "brushes").as_f64().map(|b| b.to_string()), Some(expected("brushes")));
    let surface = get(&result, "surface");
    let positions = Float32Array::new(&get(&surface, "positions"));
    let indices = Uint32Array::new(&get(&surface, "indices"));
    assert_eq!(positions.length() % 3, 0);
    // The surface the brushes were made of: simplified to the tolerance from the survey
    // surface's `faces`.
    let simplified = get(&stats, "simplified");
    let drawn =
        if simplified.is_object() { get(&simplified, "triangles_after") } else { get(&stats, "faces") };
    assert_eq!(f64::from(indices.length() / 3), drawn.as_f64().unwrap_or(-1.0));
    assert!(drawn.as_f64() <= get(&stats, "faces").as_f64());
    let times = get(&result, "times");
    for stage in ["read", "cloud", "reconstruct", "repair", "solid", "write", "total"] {
        assert!(get(&times, stage).as_f64().is_some_and(|t| t >= 0.0), "time of {stage}");
    }
    let seen: Vec<String> = seen.iter().filter_map(|v| v.as_string()).collect();
    for stage in ["read", "reconstruct", "solid", "write"] {
        assert!(seen.iter().any(|s| s == &format!("{stage}:1")), "{stage} finished: {seen:?}");
    }
}

/// The page's path: convert without Torque, then package the kept level: the same zip.
#[wasm_bindgen_test]
fn torque_package_after_convert_matches_native() {
    let cb = wasm_bindgen::closure::Closure::<dyn FnMut(String, f64)>::new(|_: String, _: f64| {});
    let options = Object::new();
    let _ = Reflect::set(&options, &"torque".into(), &JsValue::FALSE);
    let result = match quarry_web::convert(&demo_files(), options.into(), cb.as_ref().unchecked_ref()) {
        Ok(r) => r,
        Err(e) => panic!("convert failed: {:?}", e),
    };
    assert!(get(&result, "torque").is_undefined(), "no package when torque is off");
    let pkg = match quarry_web::torque_package("quarry") {
        Ok(p) => p,
        Err(e) => panic!("torque_package failed: {:?}", JsValue::from(e)),
    };
    let zip = Uint8Array::new(&get(&pkg, "zip")).to_vec();
    assert_eq!(format!("{:016x}", fnv1a64(&zip)), expected("zip_fnv1a64"));
    assert_eq!(get(&pkg, "pieces").as_f64().map(|p| p.to_string()), Some(expected("torque_pieces")));
}

#[wasm_bindgen_test]
fn worker_api_error_names_the_file() {
    let file = Object::new();
    let _ = Reflect::set(&file, &"name".into(), &"broken.dxf".into());
    let garbage = Uint8Array::from(&b"0\nSECTION\n2\nENTITIES\n0\n3DFACE\n10\nnot-a-number\n"[..]);
    let _ = Reflect::set(&file, &"bytes".into(), &garbage.into());
    let noop = js_sys::Function::new_no_args("");
    match quarry_web::convert(&Array::of1(&file), JsValue::UNDEFINED, &noop) {
        Ok(_) => panic!("garbage converted"),
        Err(e) => {
            let msg = get(&e, "message").as_string().unwrap_or_default();
            assert!(msg.contains("broken.dxf"), "{msg}");
        }
    }
    let bad = Object::new();
    let _ = Reflect::set(&bad, &"offset".into(), &"deep".into());
    assert!(quarry_web::convert(&demo_files(), bad.into(), &noop).is_err(), "a bad option is an error");
}

/// A canvas of `size` x `size` pixels, on the page or (`shown: false`) off it: the viewer
/// draws only what is shown, and headless Chromium loses a WebGPU device that presents
/// a frame, so the drawing tests read back from canvases off the page.
fn canvas_of(size: u32, shown: bool) -> web_sys::HtmlCanvasElement {
    let document = web_sys::window().and_then(|w| w.document()).expect("a document");
    let canvas: web_sys::HtmlCanvasElement =
        document.create_element("canvas").expect("canvas").dyn_into().expect("a canvas element");
    canvas.set_width(size);
    canvas.set_height(size);
    if shown && let Some(body) = document.body() {
        let _ = body.append_child(&canvas);
    }
    canvas
}

fn canvas(size: u32) -> web_sys::HtmlCanvasElement {
    canvas_of(size, true)
}

/// The demo surface (grid 40) as GPU arrays.
fn demo_surface() -> (Float32Array, Uint32Array) {
    let input = Input::new("demo-pit.xyz", demo_bytes(40));
    let out = match pipeline::convert(&[input], &ConvertOptions::default(), &mut NoProgress) {
        Ok(out) => out,
        Err(e) => panic!("convert failed: {e}"),
    };
    let p = quarry_web::buffers::positions_f32(&out.surface.vertices);
    let i = quarry_web::buffers::indices_u32(&out.surface.triangles);
    (Float32Array::from(p.as_slice()), Uint32Array::from(i.as_slice()))
}

async fn read(viewer: &mut Viewer) -> Vec<u8> {
    match viewer.read_pixels_future().await {
        Ok(px) => px,
        Err(e) => panic!("read-back failed: {e}"),
    }
}

/// Draw the demo pit and check the read-back pixels.
async fn renders_surface(viewer: &mut Viewer) {
    const SIZE: usize = 160;
    let empty = read(viewer).await;
    assert_eq!(empty.len(), SIZE * SIZE * 4);
    let background = [empty[0], empty[1], empty[2], empty[3]];
    assert!(empty.as_chunks::<4>().0.iter().all(|p| *p == background), "an empty view is all background");

    let (positions, indices) = demo_surface();
    if let Err(e) = viewer.set_mesh(&positions, &indices) {
        panic!("set_mesh: {:?}", JsValue::from(e));
    }
    // Top-down: the centre pixel is the pit floor, the lowest part (blue end of the ramp).
    viewer.set_view(-90.0, 90.0);
    let px = read(viewer).await;
    let drawn = px.as_chunks::<4>().0.iter().filter(|p| **p != background).count();
    log(&format!("{}: {drawn} of {} pixels drawn (top-down)", viewer.backend(), SIZE * SIZE));
    assert!(drawn > SIZE * SIZE / 3, "top-down view covers the canvas: {drawn}");
    let c = (SIZE / 2 * SIZE + SIZE / 2) * 4;
    let (r, g, b) = (px[c], px[c + 1], px[c + 2]);
    log(&format!("{}: centre pixel {r} {g} {b}", viewer.backend()));
    assert!(b > r + 40 && b > g, "pit floor is blue: {r} {g} {b}");

    // The default view shows the whole pit, with bench faces of several shades.
    viewer.reset_view();
    let px = read(viewer).await;
    let drawn: Vec<&[u8; 4]> = px.as_chunks::<4>().0.iter().filter(|p| **p != background).collect();
    assert!(drawn.len() > SIZE * SIZE / 5, "default view: {}", drawn.len());
    let mut shades: Vec<[u8; 3]> = drawn.iter().map(|p| [p[0] / 16, p[1] / 16, p[2] / 16]).collect();
    shades.sort_unstable();
    shades.dedup();
    assert!(shades.len() > 10, "shading and height colours vary: {} shades", shades.len());
}

#[wasm_bindgen_test]
async fn viewer_webgl2_draws_the_pit() {
    let mut viewer = match Viewer::new(canvas_of(160, false), Some("webgl2".into())).await {
        Ok(v) => v,
        Err(e) => panic!("no WebGL2 viewer: {:?}", JsValue::from(e)),
    };
    assert_eq!(viewer.backend(), "webgl2");
    renders_surface(&mut viewer).await;
}

#[wasm_bindgen_test]
async fn viewer_webgpu_draws_the_pit() {
    let mut viewer = match Viewer::new(canvas_of(160, false), Some("webgpu".into())).await {
        Ok(v) => v,
        Err(e) => {
            let msg = get(&JsValue::from(e), "message").as_string().unwrap_or_default();
            log(&format!("SKIPPED: no WebGPU adapter in this browser ({msg})"));
            return;
        }
    };
    assert_eq!(viewer.backend(), "webgpu");
    renders_surface(&mut viewer).await;
}

/// Dispatch a DOM event on `target`: `kind` is the constructor (`KeyboardEvent`,
/// `PointerEvent`, `WheelEvent`, `MouseEvent`), `init` its options as JSON.
fn dispatch(target: &web_sys::HtmlCanvasElement, kind: &str, event: &str, init: &str) {
    let f = js_sys::Function::new_with_args(
        "t, kind, type, init",
        "t.dispatchEvent(new globalThis[kind](type, Object.assign({bubbles: true, cancelable: true}, JSON.parse(init))))",
    );
    let args = Array::of4(&target.into(), &kind.into(), &event.into(), &init.into());
    if let Err(e) = f.apply(&JsValue::NULL, &args) {
        panic!("dispatch {kind} {event}: {e:?}");
    }
}

fn yaw(viewer: &Viewer) -> f32 {
    viewer.camera()[0]
}

async fn sleep_ms(ms: u32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        let f = js_sys::Function::new_with_args("r, ms", "setTimeout(r, ms)");
        let _ = f.call2(&JsValue::NULL, &resolve, &JsValue::from(ms));
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

/// Keys, drags, the wheel and double clicks on the canvas move the camera.
async fn input_turns_the_view(viewer: &Viewer, canvas: &web_sys::HtmlCanvasElement) {
    let before = viewer.camera();
    dispatch(canvas, "KeyboardEvent", "keydown", r#"{"key":"ArrowLeft"}"#);
    let step = quarry_web::controls::KEY_STEP * quarry_web::camera::Camera::ORBIT_SPEED;
    assert!(
        (yaw(viewer) - (before[0] + step)).abs() < 1e-5,
        "ArrowLeft turns: {:?} -> {:?}",
        before,
        viewer.camera()
    );
    let turned = yaw(viewer);
    dispatch(
        canvas,
        "PointerEvent",
        "pointerdown",
        r#"{"pointerId":7,"clientX":10,"clientY":10,"button":0}"#,
    );
    dispatch(canvas, "PointerEvent", "pointermove", r#"{"pointerId":7,"clientX":60,"clientY":10}"#);
    dispatch(canvas, "PointerEvent", "pointerup", r#"{"pointerId":7,"clientX":60,"clientY":10}"#);
    let dragged = turned - 50.0 * quarry_web::camera::Camera::ORBIT_SPEED;
    assert!((yaw(viewer) - dragged).abs() < 1e-5, "a drag turns: {} -> {}", turned, yaw(viewer));
    dispatch(canvas, "PointerEvent", "pointermove", r#"{"pointerId":7,"clientX":90,"clientY":10}"#);
    assert!((yaw(viewer) - dragged).abs() < 1e-5, "no turning after the button is up");
    let distance = viewer.camera()[2];
    dispatch(canvas, "WheelEvent", "wheel", r#"{"deltaY":120}"#);
    assert!(viewer.camera()[2] > distance, "the wheel zooms out");
    dispatch(canvas, "MouseEvent", "dblclick", "{}");
    assert!((yaw(viewer) - quarry_web::camera::Camera::DEFAULT_YAW).abs() < 1e-6, "a double click resets");
}

#[wasm_bindgen_test]
async fn viewer_listens_to_its_canvas() {
    let canvas = canvas(160);
    let mut viewer = match Viewer::new(canvas.clone(), Some("webgl2".into())).await {
        Ok(v) => v,
        Err(e) => panic!("no WebGL2 viewer: {:?}", JsValue::from(e)),
    };
    let (positions, indices) = demo_surface();
    if let Err(e) = viewer.set_mesh(&positions, &indices) {
        panic!("set_mesh: {:?}", JsValue::from(e));
    }
    input_turns_the_view(&viewer, &canvas).await;
    // Keys the view does not use are left to the page.
    let before = viewer.camera();
    dispatch(&canvas, "KeyboardEvent", "keydown", r#"{"key":"Tab"}"#);
    dispatch(&canvas, "KeyboardEvent", "keydown", r#"{"key":"ArrowLeft","ctrlKey":true}"#);
    assert_eq!(viewer.camera(), before);
}

/// Wait until the viewer has recovered `n` times and draws again.
async fn recovered(viewer: &Viewer, n: u32) {
    for _ in 0..500 {
        if viewer.recoveries() >= n && !viewer.is_lost() {
            return;
        }
        sleep_ms(20).await;
    }
    panic!("no recovery {n} after 10 s: backend {}, note {}", viewer.backend(), viewer.note());
}

/// After a lost device the view draws on a new canvas with WebGL2, in the old one's
/// place, and listens to the new canvas (the old one's listeners are gone with it).
async fn recovers_and_listens(mut viewer: Viewer) -> Viewer {
    // Headless Chromium may lose a presented WebGPU device by itself: start settled.
    recovered(&viewer, viewer.recoveries()).await;
    let old = viewer.canvas();
    let was = viewer.backend();
    let n = viewer.recoveries() + 1;
    viewer.lose_device();
    recovered(&viewer, n).await;
    assert_eq!(viewer.backend(), "webgl2", "after losing {was}");
    assert_eq!(
        viewer.note(),
        if was == "webgpu" { "WebGPU device was lost" } else { "GPU device was reset" }
    );
    let fresh = viewer.canvas();
    assert!(JsValue::from(&fresh) != JsValue::from(&old), "a new canvas");
    assert!(old.parent_node().is_none(), "the old canvas left the page");
    assert_eq!(fresh.id(), old.id(), "the new canvas keeps the old one's attributes");
    assert!(fresh.parent_node().is_some(), "in the old one's place");

    let before = viewer.camera();
    dispatch(&old, "KeyboardEvent", "keydown", r#"{"key":"ArrowLeft"}"#);
    assert_eq!(viewer.camera(), before, "the old canvas no longer drives the view");
    input_turns_the_view(&viewer, &fresh).await;

    // The same scene, drawn: top-down, the centre is the blue pit floor.
    viewer.set_view(-90.0, 90.0);
    let px = read(&mut viewer).await;
    let c = (80 * 160 + 80) * 4;
    assert!(px[c + 2] > px[c] + 40, "the pit floor is drawn after recovery: {:?}", &px[c..c + 4]);
    viewer
}

#[wasm_bindgen_test]
async fn viewer_recovers_from_a_lost_device_with_its_input() {
    let canvas = canvas(160);
    canvas.set_id("recovering-view");
    let _ = canvas.set_attribute("tabindex", "0");
    // WebGPU when the browser has it (the loss the page meets in headless Chromium),
    // then WebGL2 lost in turn.
    let mut viewer = match Viewer::new(canvas, None).await {
        Ok(v) => v,
        Err(e) => panic!("no viewer: {:?}", JsValue::from(e)),
    };
    log(&format!("recovery test starts on {}", viewer.backend()));
    let (positions, indices) = demo_surface();
    if let Err(e) = viewer.set_mesh(&positions, &indices) {
        panic!("set_mesh: {:?}", JsValue::from(e));
    }
    let viewer = recovers_and_listens(viewer).await;
    let viewer = recovers_and_listens(viewer).await;
    assert!(viewer.recoveries() >= 2);
}

#[wasm_bindgen_test]
fn settings_errors_name_the_setting() {
    let noop = js_sys::Function::new_no_args("");
    let thin = Object::new();
    let _ = Reflect::set(&thin, &"offset".into(), &"0.00001".into());
    let e = match quarry_web::convert(&demo_files(), thin.into(), &noop) {
        Ok(_) => panic!("converted with a 0.00001 offset"),
        Err(e) => e,
    };
    assert_eq!(get(&e, "kind").as_string().as_deref(), Some("settings"));
    assert_eq!(get(&e, "setting").as_string().as_deref(), Some("offset"));
    assert_eq!(get(&e, "change").as_string().as_deref(), Some("raise"));
    let message = get(&e, "message").as_string().unwrap_or_default();
    assert!(message.contains("offset 0.00001") && !message.contains("--"), "{message}");

    let bad = Object::new();
    let _ = Reflect::set(&bad, &"side".into(), &"sideways".into());
    let e = match quarry_web::convert(&demo_files(), bad.into(), &noop) {
        Ok(_) => panic!("converted sideways"),
        Err(e) => e,
    };
    assert_eq!(get(&e, "setting").as_string().as_deref(), Some("side"), "{:?}", get(&e, "message"));

    assert_eq!(quarry_web::check_setting("offset", "@0.2".into()), None);
    assert_eq!(quarry_web::check_setting("max_edge", "none".into()), None);
    assert_eq!(quarry_web::check_setting("side", "intrude".into()), None);
    let why = quarry_web::check_setting("offset", "abc".into()).unwrap_or_default();
    assert!(why.contains("'abc' is not a length"), "{why}");
    let why = quarry_web::check_setting("side", "sideways".into()).unwrap_or_default();
    assert!(why.contains("sideways") && why.contains("intrude"), "{why}");
    assert!(quarry_web::check_setting("colour", "red".into()).is_some());
}

/// The page's settings API: every field from `ConvertOptions`, and the options it builds
/// from the fields' texts (nested keys, numbers) are what `convert` takes.
#[wasm_bindgen_test]
fn page_settings_build_options_convert_takes() {
    let fields: Array = quarry_web::setting_fields().expect("fields").unchecked_into();
    let keys: Vec<String> = fields.iter().filter_map(|f| get(&f, "key").as_string()).collect();
    for key in ["offset", "side", "scale", "map.texture", "torque"] {
        assert!(keys.iter().any(|k| k == key), "{key} in {keys:?}");
    }
    let pair = |k: &str, v: &str| Array::of2(&k.into(), &v.into());
    let texts =
        Array::of3(&pair("map.texture", "rock/quarry_grey"), &pair("scale", "16"), &pair("torque", "0"));
    let out = quarry_web::options_from(texts.into()).expect("options");
    let options = get(&out, "options");
    assert_eq!(get(&get(&options, "map"), "texture").as_string().as_deref(), Some("rock/quarry_grey"));
    let noop = js_sys::Function::new_no_args("");
    let result = quarry_web::convert(&demo_files(), options, &noop).expect("converts");
    let map = Uint8Array::new(&get(&result, "map")).to_vec();
    let text = String::from_utf8_lossy(&map);
    assert!(text.contains("rock/quarry_grey") && !text.contains("organics/dirt"));
    assert_eq!(get(&get(&result, "stats"), "scale").as_f64(), Some(16.0));

    let bad = Array::of2(&pair("offset", "abc"), &pair("side", "up"));
    let out = quarry_web::options_from(bad.into()).expect("a list of errors");
    let errors: Array = get(&out, "errors").unchecked_into();
    assert_eq!(errors.length(), 2);
    let link = Array::of2(&pair("demo", "pit"), &pair("side", "sideways"));
    let r = quarry_web::read_link(link.into(), vec!["demo".into()]).expect("read");
    let notices: Array = get(&r, "notices").unchecked_into();
    assert_eq!(notices.length(), 1, "{:?}", notices.get(0));
}
