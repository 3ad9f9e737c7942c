//! quarry-web in headless Chromium:
//! `CHROMEDRIVER=/usr/bin/chromedriver cargo test -p quarry-web --target wasm32-unknown-unknown`
//! (Chrome flags in crates/web/webdriver.json).
//!
//! - the .map and Torque .zip made in wasm are byte-identical to the native run
//!   (figures in tests/cases/demo-pit-40/expected.toml, written from the native CLI);
//! - the viewer draws the demo surface on WebGL2 and WebGPU (pixels read back from a
//!   texture: a WebGPU canvas is blank in headless screenshots).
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
        Err(e) => panic!("convert failed: {:?}", JsValue::from(e)),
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
    assert_eq!(f64::from(indices.length() / 3), get(&stats, "faces").as_f64().unwrap_or(-1.0));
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
        Err(e) => panic!("convert failed: {:?}", JsValue::from(e)),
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
            let msg = get(&JsValue::from(e), "message").as_string().unwrap_or_default();
            assert!(msg.contains("broken.dxf"), "{msg}");
        }
    }
    let bad = Object::new();
    let _ = Reflect::set(&bad, &"offset".into(), &"deep".into());
    assert!(quarry_web::convert(&demo_files(), bad.into(), &noop).is_err(), "a bad option is an error");
}

fn canvas(size: u32) -> web_sys::HtmlCanvasElement {
    let document = web_sys::window().and_then(|w| w.document()).expect("a document");
    let canvas: web_sys::HtmlCanvasElement =
        document.create_element("canvas").expect("canvas").dyn_into().expect("a canvas element");
    canvas.set_width(size);
    canvas.set_height(size);
    if let Some(body) = document.body() {
        let _ = body.append_child(&canvas);
    }
    canvas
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
    let mut viewer = match Viewer::new(canvas(160), Some("webgl2".into())).await {
        Ok(v) => v,
        Err(e) => panic!("no WebGL2 viewer: {:?}", JsValue::from(e)),
    };
    assert_eq!(viewer.backend(), "webgl2");
    renders_surface(&mut viewer).await;
}

#[wasm_bindgen_test]
async fn viewer_webgpu_draws_the_pit() {
    let mut viewer = match Viewer::new(canvas(160), Some("webgpu".into())).await {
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
