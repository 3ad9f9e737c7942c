//! The worker's entry points: bytes and options in, typed arrays and figures out.

use crate::buffers::{indices_u32, positions_f32};
use crate::{report, settings};
use js_sys::{Array, Float32Array, Function, Object, Reflect, Uint8Array, Uint32Array};
use quarry_core::DVec3;
use quarry_core::analyse::{GeometryReport, SkeletonReport};
use quarry_core::demo::{self, PitOptions};
use quarry_core::mesh::Mesh;
use quarry_core::pipeline::Stats;
use quarry_core::pipeline::{self, Change, ConvertError, ConvertOptions, Fix, Input};
use quarry_core::solid::Level;
use quarry_core::survey::Warning;
use quarry_core::write::torque::{self, TorqueOptions};
use quarry_core::write::{glb, obj, ply};
use quarry_core::{Progress, Stage, StageTimes};
use serde::Serialize;
use std::cell::RefCell;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// The last conversion, kept so [`torque_package`] and [`extras`] can make their
/// downloads after the page already shows the map (the worker's own thread only; the
/// next conversion replaces it, so memory stays flat).
struct Last {
    level: Level,
    map: Vec<u8>,
    torque: Option<Vec<u8>>,
    /// The leak's path as a q3map2 `.lin` and what the page said of it, when it leaks.
    leak: Option<(Vec<u8>, String)>,
    surface: Mesh,
    points: Vec<DVec3>,
    /// The survey surface before simplification, when closed (what the skeleton is of).
    closed_surface: Option<Mesh>,
    /// Its skeleton's report, once [`analyse`] computed it (for the report downloads).
    skeleton: Option<SkeletonReport>,
    stats: Stats,
    warnings: Vec<Warning>,
    files: Vec<String>,
    options: serde_json::Value,
    times: Vec<(&'static str, f64)>,
    total_ms: f64,
}

thread_local! {
    static LAST: RefCell<Option<Last>> = const { RefCell::new(None) };
}

/// Milliseconds from a monotonic clock (`performance.now()`, else `Date.now()`).
pub(crate) fn now_ms() -> f64 {
    let perf = Reflect::get(&js_sys::global(), &JsValue::from_str("performance")).ok();
    match perf.and_then(|p| p.dyn_into::<web_sys::Performance>().ok()) {
        Some(p) => p.now(),
        None => js_sys::Date::now(),
    }
}

/// Forwards progress to a JS callback and times each stage.
struct TimedProgress<'a> {
    callback: &'a Function,
    times: StageTimes,
}

impl Progress for TimedProgress<'_> {
    fn report(&mut self, stage: Stage, fraction: f64) {
        self.times.record(stage, fraction, now_ms());
        // A throwing callback must not stop the conversion.
        let _ = self.callback.call2(
            &JsValue::NULL,
            &JsValue::from_str(stage.name()),
            &JsValue::from_f64(fraction),
        );
    }
}

fn set(obj: &Object, key: &str, value: &JsValue) -> Result<(), JsError> {
    Reflect::set(obj, &JsValue::from_str(key), value)
        .map(|_| ())
        .map_err(|_| JsError::new(&format!("could not set '{key}' on the result")))
}

fn to_js<T: Serialize>(value: &T) -> Result<JsValue, JsError> {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| JsError::new(&format!("could not pass the result to JavaScript: {e}")))
}

/// `[{name, bytes, registration?}]` -> inputs. `bytes` may be a `Uint8Array` or an
/// `ArrayBuffer`; `registration` is `{frame: {origin, x, y, z}}` or `{pairs: {pairs:
/// [{local, global}], model}}` (see `quarry_core::register::Registration`). Several
/// files may come together: a Surpac DTM finds its string file among them by name.
fn inputs(files: &Array) -> Result<Vec<Input>, JsError> {
    let mut out = Vec::with_capacity(files.length() as usize);
    for (i, file) in files.iter().enumerate() {
        let name = Reflect::get(&file, &JsValue::from_str("name"))
            .ok()
            .and_then(|n| n.as_string())
            .ok_or_else(|| JsError::new(&format!("file {}: has no name", i + 1)))?;
        let bytes = Reflect::get(&file, &JsValue::from_str("bytes")).unwrap_or(JsValue::UNDEFINED);
        let bytes = if let Some(a) = bytes.dyn_ref::<Uint8Array>() {
            a.to_vec()
        } else if bytes.is_instance_of::<js_sys::ArrayBuffer>() {
            Uint8Array::new(&bytes).to_vec()
        } else {
            return Err(JsError::new(&format!("{name}: bytes must be a Uint8Array or an ArrayBuffer")));
        };
        let reg = Reflect::get(&file, &JsValue::from_str("registration")).unwrap_or(JsValue::UNDEFINED);
        let registration = if reg.is_undefined() || reg.is_null() {
            None
        } else {
            Some(
                serde_wasm_bindgen::from_value(reg)
                    .map_err(|e| JsError::new(&format!("{name}: registration: {e}")))?,
            )
        };
        let mut input = Input::new(name, bytes);
        input.registration = registration;
        out.push(input);
    }
    Ok(out)
}

/// The wasm32 address space the conversion may still fill: 4 GiB less what the
/// module's memory already holds (the inputs are in it).
fn memory_left() -> Option<u64> {
    #[cfg(target_arch = "wasm32")]
    {
        let used = core::arch::wasm32::memory_size(0) as u64 * 65_536;
        Some((4u64 << 30).saturating_sub(used))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        None
    }
}

/// An `Error` with the message, and what the page needs to word the fix itself:
/// `kind` (`"settings"` or `"input"`), and for a setting its name (`setting`, as in
/// the URL), `change` (`"raise"`, `"at_most"`, `"use"`, `"positive"`, `"valid"`) and
/// `value` (the limit or the value to use).
fn error(message: &str, fix: Option<(&str, &str, JsValue)>) -> JsValue {
    let e = js_sys::Error::new(message);
    let _ = Reflect::set(&e, &"kind".into(), &(if fix.is_some() { "settings" } else { "input" }).into());
    if let Some((setting, change, value)) = fix {
        let _ = Reflect::set(&e, &"setting".into(), &setting.into());
        let _ = Reflect::set(&e, &"change".into(), &change.into());
        let _ = Reflect::set(&e, &"value".into(), &value);
    }
    e.into()
}

fn convert_error(e: &ConvertError) -> JsValue {
    let fix = e.fix().map(|Fix { setting, change }| match change {
        Change::Raise => (setting, "raise", JsValue::UNDEFINED),
        Change::AtMost(x) => (setting, "at_most", JsValue::from_f64(x)),
        Change::Use(v) => (setting, "use", JsValue::from_str(v)),
        Change::Positive => (setting, "positive", JsValue::UNDEFINED),
    });
    error(&e.to_string(), fix)
}

/// Options from JS (`undefined`/`null` = defaults); same names as the URL query. A bad
/// value is named by its setting (its dotted key, e.g. `map.texture`).
fn options(value: JsValue) -> Result<ConvertOptions, JsValue> {
    if value.is_undefined() || value.is_null() {
        return Ok(ConvertOptions::default());
    }
    let json: serde_json::Value =
        serde_wasm_bindgen::from_value(value).map_err(|e| error(&format!("options: {e}"), None))?;
    serde_json::from_value(json.clone()).map_err(|e| {
        let bad = settings::leaves(&json)
            .into_iter()
            .find_map(|(key, v)| settings::check(&key, &v).map(|why| (key, why)));
        match bad {
            Some((name, why)) => error(&format!("{name}: {why}"), Some((&name, "valid", JsValue::UNDEFINED))),
            None => error(&format!("options: {e}"), None),
        }
    })
}

/// Run the whole pipeline.
///
/// `files`: `[{name: string, bytes: Uint8Array, registration?}]` (several at once: a
/// Surpac DTM with its string file, data sets to combine); `options`: the fields of
/// `ConvertOptions` (`offset`, `side`, `mesh`, `max_edge`, `scale`, `torque`, `name`,
/// `map`, `read: {classes, thin, chord, columns, format}`, `merge_distance`,
/// `memory_limit`: by default what is left of the wasm 4 GiB); `on_progress(stage,
/// fraction)` is called as stages advance, through each file while it is read.
///
/// Returns `{map, torque, stats, warnings, geometry: [{title, rows: [[name, value]]}]
/// (the survey surface's report, as `quarry geometryinfo` gives it), leak: {message, path
/// (xyz f32, the surface's frame), lin: Uint8Array, holes} or undefined, surface:
/// {positions, indices}, points,
/// times: {read, cloud, reconstruct, repair, solid, write, total} (ms), threads}`.
///
/// # Errors
/// An `Error` with the core's message, unchanged (it names the file, line and what is
/// wrong), and for a setting at fault `kind: "settings"`, `setting`, `change` and `value`
/// (see [`ConvertError::fix`]), so the page can word the fix as its own field.
#[wasm_bindgen]
pub fn convert(files: &Array, options_value: JsValue, on_progress: &Function) -> Result<JsValue, JsValue> {
    let start = now_ms();
    // The last run's products go first: two levels never share the memory.
    LAST.with(|l| *l.borrow_mut() = None);
    let inputs = inputs(files)?;
    let mut opts = options(options_value)?;
    if opts.memory_limit.is_none()
        && let Some(left) = memory_left()
    {
        // The pipeline subtracts the inputs it holds from the limit: they are in `left`'s
        // complement already, so add them back.
        opts.memory_limit = Some(left + inputs.iter().map(|i| i.bytes.len() as u64).sum::<u64>());
    }
    let mut progress = TimedProgress { callback: on_progress, times: StageTimes::default() };
    let result = pipeline::convert(&inputs, &opts, &mut progress);
    let end = now_ms();
    let products = result.map_err(|e| convert_error(&e))?;

    let out = Object::new();
    set(&out, "map", &Uint8Array::from(products.map.as_slice()).into())?;
    let torque = match &products.torque_zip {
        Some(zip) => Uint8Array::from(zip.as_slice()).into(),
        None => JsValue::UNDEFINED,
    };
    set(&out, "torque", &torque)?;
    set(&out, "stats", &to_js(&products.stats)?)?;
    set(&out, "warnings", &to_js(&products.warnings)?)?;
    let files: Vec<String> = inputs.iter().map(|i| i.name.clone()).collect();
    set(&out, "geometry", &to_js(&report::tables(&report::geometry(&files, &products.stats)))?)?;
    let leak = products.leak.as_ref().map(|leak| {
        let message = report::leak_message(&format!("{}.map", opts.name), &products.stats, leak);
        (leak.lin(), message, leak)
    });
    match &leak {
        Some((lin, message, l)) => {
            let o = Object::new();
            set(&o, "message", &JsValue::from_str(message))?;
            let path: Vec<DVec3> = l.surface_path.iter().map(|&p| DVec3::from_array(p)).collect();
            set(&o, "path", &Float32Array::from(positions_f32(&path).as_slice()).into())?;
            set(&o, "lin", &Uint8Array::from(lin.as_slice()).into())?;
            set(&o, "holes", &JsValue::from_f64(l.opening_count as f64))?;
            set(&out, "leak", &o.into())?;
        }
        None => set(&out, "leak", &JsValue::UNDEFINED)?,
    }

    let surface = Object::new();
    let positions = positions_f32(&products.surface.vertices);
    set(&surface, "positions", &Float32Array::from(positions.as_slice()).into())?;
    let indices = indices_u32(&products.surface.triangles);
    set(&surface, "indices", &Uint32Array::from(indices.as_slice()).into())?;
    set(&out, "surface", &surface.into())?;
    let points = positions_f32(&products.points);
    set(&out, "points", &Float32Array::from(points.as_slice()).into())?;
    let overlap: Vec<DVec3> = products.overlap_faces.iter().flatten().copied().collect();
    set(&out, "overlap", &Float32Array::from(positions_f32(&overlap).as_slice()).into())?;
    set(&out, "closed", &JsValue::from_bool(products.closed_surface.is_some()))?;

    let times = Object::new();
    let mut stage_times = Vec::new();
    for stage in Stage::ALL {
        let ms = progress.times.of(stage, end);
        set(&times, stage.name(), &JsValue::from_f64(ms))?;
        stage_times.push((stage.name(), ms));
    }
    set(&times, "total", &JsValue::from_f64(end - start))?;
    set(&out, "times", &times.into())?;
    set(&out, "threads", &JsValue::from_f64(thread_count() as f64))?;
    let last = Last {
        level: products.level,
        map: products.map,
        torque: products.torque_zip,
        leak: leak.map(|(lin, message, _)| (lin, message)),
        surface: products.surface,
        points: products.points,
        closed_surface: products.closed_surface,
        skeleton: None,
        stats: products.stats,
        warnings: products.warnings,
        files,
        options: serde_json::to_value(&opts).unwrap_or_default(),
        times: stage_times,
        total_ms: end - start,
    };
    LAST.with(|l| *l.borrow_mut() = Some(last));
    Ok(out.into())
}

/// The Torque package (pieces + mission, zipped) of the last [`convert`]'s level:
/// the worker calls it right after posting the map, so the page shows the figures
/// first. Returns `{zip: Uint8Array, pieces: number, ms: number}`; the same bytes as
/// `convert` with `torque: true`.
///
/// # Errors
/// When nothing was converted yet, or the core's message (a brush over 64 planes).
#[wasm_bindgen]
pub fn torque_package(name: &str) -> Result<JsValue, JsError> {
    let start = now_ms();
    let mut opts = TorqueOptions::default();
    opts.name = name.to_string();
    let pkg = LAST.with(|last| match last.borrow_mut().as_mut() {
        Some(last) => {
            let pkg = torque::write_package(&last.level, &opts).map_err(|e| JsError::new(&e.to_string()))?;
            last.torque = Some(pkg.zip.clone());
            last.stats.torque_pieces = pkg.pieces.len();
            Ok(pkg)
        }
        None => Err(JsError::new("there is no level to package: convert a file first")),
    })?;
    let out = Object::new();
    set(&out, "zip", &Uint8Array::from(pkg.zip.as_slice()).into())?;
    set(&out, "pieces", &JsValue::from_f64(pkg.pieces.len() as f64))?;
    set(&out, "ms", &JsValue::from_f64(now_ms() - start))?;
    Ok(out.into())
}

/// The other downloads of the last [`convert`] (call it after [`torque_package`], if
/// any, so the zip holds the package): `{surface: Uint8Array (binary PLY), surface_obj
/// (Wavefront OBJ, absolute file units), surface_glb (binary glTF), points:
/// Uint8Array (binary PLY), report: string, report_json: string, zip: Uint8Array}`,
/// each named by `name` in the zip (`name.map`, `name-torque.zip`, `name-surface.ply`,
/// `name-surface.obj`, `name-surface.glb`, `name-points.ply`, `name-report.txt`,
/// `name-report.json`, and `name.lin` when the level
/// leaks). The PLY files are in file
/// units relative to the level's origin, which their comment gives.
///
/// # Errors
/// When nothing was converted yet.
#[wasm_bindgen]
pub fn extras(name: &str) -> Result<JsValue, JsError> {
    LAST.with(|last| {
        let last = last.borrow();
        let Some(l) = last.as_ref() else {
            return Err(JsError::new("there is nothing to download: convert a file first"));
        };
        let [x, y, z] = l.stats.origin;
        let comment = format!("quarry origin {x} {y} {z}");
        let surface = ply::write_mesh(&l.surface.vertices, &l.surface.triangles, &comment);
        let absolute: Vec<DVec3> =
            l.surface.vertices.iter().map(|p| *p + DVec3::from_array(l.stats.origin)).collect();
        let obj = obj::write_mesh(
            &absolute,
            &l.surface.triangles,
            &format!("quarry surface of {name} (file units)"),
        );
        let glb = glb::write_mesh(
            &l.surface.vertices,
            &l.surface.triangles,
            DVec3::from_array(l.stats.origin),
            &comment,
        );
        let points = ply::write_points(&l.points, &comment);
        let r = report::Report {
            version: format!("quarry-web {}", version()),
            files: &l.files,
            options: &l.options,
            stats: &l.stats,
            times: l.times.clone(),
            total_ms: l.total_ms,
            threads: thread_count(),
            warnings: &l.warnings,
            geometry: GeometryReport { skeleton: l.skeleton.clone(), ..report::geometry(&l.files, &l.stats) },
        };
        let (mut text, json) = (r.text(), r.json());
        text.push('\n');
        text.push_str(&r.geometry.text());
        if let Some((_, message)) = &l.leak {
            text.push_str(&format!("\n{message}\n"));
        }
        let mut entries: Vec<(String, &[u8])> = vec![(format!("{name}.map"), &l.map)];
        if let Some(t) = &l.torque {
            entries.push((format!("{name}-torque.zip"), t));
        }
        if let Some((lin, _)) = &l.leak {
            entries.push((format!("{name}.lin"), lin));
        }
        entries.push((format!("{name}-surface.ply"), &surface));
        entries.push((format!("{name}-surface.obj"), &obj));
        entries.push((format!("{name}-surface.glb"), &glb));
        entries.push((format!("{name}-points.ply"), &points));
        entries.push((format!("{name}-report.txt"), text.as_bytes()));
        entries.push((format!("{name}-report.json"), json.as_bytes()));
        let zip = report::zip_of(&entries).map_err(|e| JsError::new(&e))?;
        let out = Object::new();
        set(&out, "surface", &Uint8Array::from(surface.as_slice()).into())?;
        set(&out, "surface_obj", &Uint8Array::from(obj.as_slice()).into())?;
        set(&out, "surface_glb", &Uint8Array::from(glb.as_slice()).into())?;
        set(&out, "points", &Uint8Array::from(points.as_slice()).into())?;
        set(&out, "report", &JsValue::from_str(&text))?;
        set(&out, "report_json", &JsValue::from_str(&json))?;
        set(&out, "zip", &Uint8Array::from(zip.as_slice()).into())?;
        Ok(out.into())
    })
}

/// The skeleton and regions of the last [`convert`]'s survey surface (before
/// simplification, as `quarry geometryinfo` computes them), on demand: the page asks
/// when the user picks a view or the report that needs them. `on_progress(step,
/// fraction)` is called as each step (`tetrahedra`, `skeleton`, `thresholds`) starts
/// and when all is done.
///
/// Returns `{closed: false, why}` for an open surface, else `{closed: true, report
/// (geometryinfo's `skeleton` section: `junctions`, `segments`, `regions` with each
/// one's `volume`, `area`, `smallest_section`, ...), tables: [{title, rows}], skeleton:
/// {positions, colors} (a line list), regions: {positions, colors} (triangles, each
/// coloured by its region), portals: {positions, colors} (outlines, a line list), ms}`,
/// positions xyz f32 in the surface's frame, colours RGBA bytes a vertex.
///
/// # Errors
/// When nothing was converted yet, or the core's message (no tetrahedra).
#[wasm_bindgen]
pub fn analyse(on_progress: &Function) -> Result<JsValue, JsError> {
    let start = now_ms();
    let views = LAST.with(|last| {
        let last = last.borrow();
        let Some(l) = last.as_ref() else {
            return Err(JsError::new("there is no surface to analyse: convert a file first"));
        };
        let Some(closed) = &l.closed_surface else { return Ok(None) };
        let mut step = |s: quarry_core::analyse::skeleton::Step| {
            let _ = on_progress.call2(&JsValue::NULL, &JsValue::from_str(s.name()), &JsValue::from_f64(0.0));
        };
        crate::analysis::views(closed, DVec3::from_array(l.stats.origin), &mut step)
            .map(Some)
            .map_err(|e| JsError::new(&e))
    })?;
    let out = Object::new();
    let Some(v) = views else {
        set(&out, "closed", &JsValue::FALSE)?;
        set(&out, "why", &JsValue::from_str(crate::analysis::NEEDS_CLOSED))?;
        return Ok(out.into());
    };
    let _ = on_progress.call2(&JsValue::NULL, &JsValue::from_str("thresholds"), &JsValue::from_f64(1.0));
    LAST.with(|last| {
        if let Some(l) = last.borrow_mut().as_mut() {
            l.skeleton = Some(v.report.clone());
        }
    });
    let pair = |(p, c): &(Vec<f32>, Vec<u8>)| -> Result<JsValue, JsError> {
        let o = Object::new();
        set(&o, "positions", &Float32Array::from(p.as_slice()).into())?;
        set(&o, "colors", &Uint8Array::from(c.as_slice()).into())?;
        Ok(o.into())
    };
    set(&out, "closed", &JsValue::TRUE)?;
    set(&out, "report", &to_js(&v.report)?)?;
    set(&out, "tables", &to_js(&v.tables)?)?;
    set(&out, "skeleton", &pair(&v.skeleton)?)?;
    set(&out, "regions", &pair(&v.regions)?)?;
    set(&out, "portals", &pair(&v.portals)?)?;
    set(&out, "ms", &JsValue::from_f64(now_ms() - start))?;
    Ok(out.into())
}

/// The last [`convert`]'s surface brushes for the view, exploded (each shrunk by
/// `shrink`, 0..1, towards its centre), in the surface's frame: `{positions: Float32Array,
/// indices: Uint32Array, brushes: number}`.
///
/// # Errors
/// When nothing was converted yet.
#[wasm_bindgen]
pub fn brushes(shrink: f64) -> Result<JsValue, JsError> {
    LAST.with(|last| {
        let last = last.borrow();
        let Some(l) = last.as_ref() else {
            return Err(JsError::new("there are no brushes to show: convert a file first"));
        };
        let (corners, triangles, count) =
            crate::buffers::brush_mesh(&l.level, DVec3::from_array(l.stats.origin), shrink);
        let out = Object::new();
        set(&out, "positions", &Float32Array::from(positions_f32(&corners).as_slice()).into())?;
        set(&out, "indices", &Uint32Array::from(indices_u32(&triangles).as_slice()).into())?;
        set(&out, "brushes", &JsValue::from_f64(count as f64))?;
        Ok(out.into())
    })
}

/// The last [`convert`]'s level for the walkthrough: `{sides: Float64Array (every
/// side's three map points, 9 numbers a side), counts: Uint32Array (sides a brush),
/// start: Float64Array (the info_player_start, map units) or null, scale: number,
/// shift: Float64Array}`, where a map point `p` is `p / scale + shift` in the
/// surface's frame (the view's).
///
/// # Errors
/// When nothing was converted yet.
#[wasm_bindgen]
pub fn walk_level() -> Result<JsValue, JsError> {
    LAST.with(|last| {
        let last = last.borrow();
        let Some(l) = last.as_ref() else {
            return Err(JsError::new("there is no level to walk: convert a file first"));
        };
        let (sides, counts) = crate::buffers::walk_sides(&l.level);
        let shift = DVec3::from_array(l.level.units.origin) - DVec3::from_array(l.stats.origin);
        let out = Object::new();
        set(&out, "sides", &js_sys::Float64Array::from(sides.as_slice()).into())?;
        set(&out, "counts", &Uint32Array::from(counts.as_slice()).into())?;
        let start = quarry_core::bsp::player_start(&l.level)
            .map_or(JsValue::NULL, |p| js_sys::Float64Array::from(p.to_array().as_slice()).into());
        set(&out, "start", &start)?;
        set(&out, "scale", &JsValue::from_f64(l.level.units.scale))?;
        set(&out, "shift", &js_sys::Float64Array::from(shift.to_array().as_slice()).into())?;
        Ok(out.into())
    })
}

/// The points of input `index` of `files` (as [`convert`] takes them) in that file's own
/// frame, as read with `options` and placed by no registration: what the page shows to
/// pick a reference pair's local point. A Surpac DTM is read with its string file.
/// Returns `{positions: Float32Array (for the view: relative to the file's first point),
/// exact: Float64Array (the file's coordinates)}`; the page takes a picked point's
/// coordinates from `exact` by its index.
///
/// # Errors
/// The file cannot be read (the core's message, naming the file and line), or `index`
/// is not one of `files`.
#[wasm_bindgen]
pub fn file_points(files: &Array, index: usize, options_value: JsValue) -> Result<JsValue, JsValue> {
    let mut inputs = inputs(files)?;
    let opts = options(options_value)?;
    for input in &mut inputs {
        input.registration = None;
    }
    let (parts, ropts) = pipeline::plan(&inputs, &opts).map_err(|e| convert_error(&e))?;
    let Some(part) = parts.into_iter().find(|p| p.inputs().contains(&index)) else {
        return Err(JsError::new(&format!(
            "there is no file {} to show: {} were given",
            index + 1,
            inputs.len()
        ))
        .into());
    };
    let (survey, _) = pipeline::read_part(&inputs, part, &ropts, &mut quarry_core::NoProgress)
        .map_err(|e| convert_error(&e))?;
    let shift = survey.vertices.first().copied().unwrap_or(DVec3::ZERO);
    let view: Vec<DVec3> = survey.vertices.iter().map(|&p| p - shift).collect();
    let exact: Vec<f64> = survey.vertices.iter().flat_map(|p| p.to_array()).collect();
    let out = Object::new();
    set(&out, "positions", &Float32Array::from(positions_f32(&view).as_slice()).into())?;
    set(&out, "exact", &js_sys::Float64Array::from(exact.as_slice()).into())?;
    Ok(out.into())
}

/// Point `index` of the last [`convert`]'s points (the view's, in the same order) in the
/// global frame, exactly: `[x, y, z]`, or `null` when there is no such point.
#[wasm_bindgen]
pub fn level_point(index: usize) -> JsValue {
    LAST.with(|last| {
        let last = last.borrow();
        last.as_ref()
            .and_then(|l| l.points.get(index).map(|&p| p + DVec3::from_array(l.stats.origin)))
            .map_or(JsValue::NULL, |p| js_sys::Float64Array::from(p.to_array().as_slice()).into())
    })
}

/// The built-in demo: a benched open pit, `grid` x `grid` points, as an ASCII point file
/// (name it `demo-pit.xyz`).
#[wasm_bindgen]
#[expect(clippy::field_reassign_with_default, reason = "PitOptions is non_exhaustive")]
pub fn demo(grid: u32) -> Uint8Array {
    let mut o = PitOptions::default();
    o.grid = (grid as usize).clamp(2, 4096);
    Uint8Array::from(demo::pit(&o).as_slice())
}

/// The built-in underground demo: the generated mine of three levels joined by a shaft
/// and ramps, in 6,813 points like the thesis's Total Solid mine, as an ASCII point file
/// (name it `demo-mine.xyz`; its header comment gives the solid's exact volume and
/// area): points only, so `method` auto chooses the closed reconstruction.
#[wasm_bindgen]
pub fn demo_mine() -> Uint8Array {
    Uint8Array::from(demo::tunnels(&demo::TunnelOptions::with_points(6_813)).as_slice())
}

/// The default options, as `convert` takes them (the page fills its form from them).
///
/// # Errors
/// Never in practice (plain data).
#[wasm_bindgen]
pub fn default_options() -> Result<JsValue, JsError> {
    to_js(&ConvertOptions::default())
}

/// Threads the pipeline runs on (1 in the single-threaded build).
#[wasm_bindgen]
pub fn thread_count() -> usize {
    if cfg!(feature = "threads") { rayon::current_num_threads() } else { 1 }
}

/// Crate version and build flavour, e.g. `0.1.0 (threads)`.
#[wasm_bindgen]
pub fn version() -> String {
    let flavour = if cfg!(feature = "threads") { "threads" } else { "single-threaded" };
    format!("{} ({flavour})", env!("CARGO_PKG_VERSION"))
}
