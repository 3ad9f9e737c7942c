//! The 3D view on the page: WebGPU when the browser gives an adapter, else WebGL2.
//!
//! [`Viewer`] owns everything the view needs for as long as it lives: the canvas, the
//! GPU on it ([`gpu::Gpu`]), the scene kept on the CPU, the camera, the canvas's input
//! listeners ([`input::Input`], gloo-events), a `ResizeObserver` and the animation
//! frame (gloo-render). When the browser takes the GPU device away (a driver reset,
//! headless Chromium presenting WebGPU, a lost WebGL context), the viewer puts a fresh
//! canvas in the old one's place (a canvas keeps its first context type), listens to
//! it, opens WebGL2 on it and shows the same scene from the same camera: the page
//! sees the same `Viewer` and the view keeps turning.
//!
//! ```text
//!  canvas events ─▶ Input ─▶ controls::Action ─▶ Camera ─▶ request_render ─▶ Gpu
//!  device lost / webglcontextlost ─▶ recover: new canvas + Input + Gpu (WebGL2)
//! ```

mod gpu;
mod input;

use crate::buffers::{bounds_f32, indices_valid, walk_tree};
use crate::camera::Camera;
use crate::controls::{self, Action};
use crate::walkthrough::{Key, Resolution, Walkthrough};
use glam::Vec3;
use gloo_events::EventListener;
use gloo_render::AnimationFrame;
use gpu::{Gpu, LOST_EVENT, Scene};
use input::Input;
use js_sys::{Float32Array, Float64Array, Uint8Array, Uint32Array};
use quarry_core::DVec3;
use std::cell::RefCell;
use std::rc::{Rc, Weak};
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

/// Device losses the viewer recovers from before it gives up.
pub const MAX_RECOVERIES: u32 = 3;
/// Waits before trying WebGL2 again when it does not open right after a loss.
const OPEN_RETRIES_MS: [u32; 3] = [100, 400, 1500];

/// The view's state, shared by the [`Viewer`] handle and the listeners (which hold
/// it weakly, so dropping the handle drops everything).
pub(crate) struct State {
    canvas: HtmlCanvasElement,
    gpu: Option<Gpu>,
    scene: Scene,
    bounds: Option<([f32; 3], [f32; 3])>,
    camera: Camera,
    /// Listeners on `canvas`, replaced together with it.
    input: Option<Input>,
    resize: Option<(web_sys::ResizeObserver, Closure<dyn FnMut()>)>,
    /// On the window: the device-lost callback's event.
    _lost: Option<EventListener>,
    frame: Option<AnimationFrame>,
    frame_queued: bool,
    recovering: bool,
    recoveries: u32,
    /// `"webgpu"`, `"webgl2"` or `"none"`.
    backend: &'static str,
    /// Why the backend is what it is (`"WebGPU device was lost"`), or empty.
    note: String,
    on_change: Option<js_sys::Function>,
    /// The first-person walkthrough, while it runs, and the orbit camera to go back to.
    walk: Option<(Walkthrough, Camera)>,
    /// Called with `false` when the walkthrough ends from the view (Escape).
    on_walk: Option<js_sys::Function>,
    /// The last walkthrough frame's time stamp (ms) and our work per frame (sum ms, frames).
    walk_clock: (Option<f64>, f64, u64),
    /// The share of the canvas's pixels drawn: below 1 only while walking on a slow device.
    resolution: Resolution,
}

impl State {
    fn apply(&mut self, action: Action) {
        if let Some((w, _)) = &mut self.walk {
            // Walking: a drag turns the eye; wheel, pan and reset do nothing.
            if let Action::Orbit(dx, dy) | Action::Pan(dx, dy) = action {
                w.look(f64::from(dx), f64::from(dy));
            }
            return;
        }
        let height = self.canvas.client_height().max(1) as f32;
        controls::apply(&mut self.camera, action, height, self.bounds);
    }

    /// A walkthrough frame at `stamp` (ms): move the player, put the camera at its eye.
    fn walk_frame(&mut self, stamp: f64) {
        let Some((w, _)) = &mut self.walk else { return };
        let dt = self.walk_clock.0.map_or(0.0, |last| (stamp - last).max(0.0) / 1000.0);
        self.walk_clock.0 = Some(stamp);
        w.frame(dt);
        // A changed scale takes effect at the next draw's `fit`.
        self.resolution.frame(dt * 1000.0);
        self.camera.look_from(w.eye(), w.yaw as f32, w.pitch as f32, w.near());
    }

    /// End the walkthrough: the orbit camera as it was.
    fn end_walk(&mut self) -> bool {
        self.resolution = Resolution::default();
        match self.walk.take() {
            Some((_, camera)) => {
                self.camera = camera;
                true
            }
            None => false,
        }
    }

    /// Size the canvas to its CSS box (device pixels, at most 2 per CSS pixel, times the
    /// walkthrough's [`Resolution`]) and the GPU and camera to the canvas.
    fn fit(&mut self) {
        let (cw, ch) = (self.canvas.client_width(), self.canvas.client_height());
        if cw > 0 && ch > 0 {
            let dpr = web_sys::window().map_or(1.0, |w| w.device_pixel_ratio()).clamp(1.0, 2.0)
                * self.resolution.scale;
            let (w, h) = ((f64::from(cw) * dpr).round() as u32, (f64::from(ch) * dpr).round() as u32);
            if self.canvas.width() != w {
                self.canvas.set_width(w);
            }
            if self.canvas.height() != h {
                self.canvas.set_height(h);
            }
        }
        let (w, h) = (self.canvas.width().max(1), self.canvas.height().max(1));
        if let Some(gpu) = &mut self.gpu {
            gpu.resize(w, h);
        }
        self.camera.aspect = w as f32 / h as f32;
    }

    /// Draw now (when the canvas is shown); `false` when the device turned out to be lost.
    fn draw(&mut self) -> bool {
        self.fit();
        let Some(gpu) = &mut self.gpu else { return true };
        if self.canvas.client_width() == 0 || self.canvas.client_height() == 0 {
            return !gpu.is_lost(); // off the page or hidden: nothing to see
        }
        if gpu.is_lost() {
            return false;
        }
        if let Err(e) = gpu.render(&self.camera, &self.scene) {
            web_sys::console::warn_1(&JsValue::from_str(&format!("viewer: {e}")));
        }
        !gpu.is_lost()
    }

    /// Listen to `canvas` from now on (the old canvas's listeners go with it).
    fn adopt(&mut self, canvas: HtmlCanvasElement, view: &Weak<RefCell<State>>) {
        self.input = None;
        if let Some((observer, _)) = &self.resize {
            observer.unobserve(&self.canvas);
            observer.observe(&canvas);
        }
        self.input = Some(Input::attach(&canvas, view));
        self.canvas = canvas;
    }

    fn frame_scene(&mut self) {
        let bounds = bounds_f32(&self.scene.positions).or_else(|| bounds_f32(&self.scene.points));
        self.bounds = bounds;
        if let Some((lo, hi)) = bounds {
            self.scene.heights = [lo[2], hi[2]];
            self.end_walk();
            self.camera.fit(Vec3::from(lo), Vec3::from(hi));
        }
    }
}

/// A key went down or up on the canvas: `true` when the walkthrough took it.
fn walk_key(rc: &Rc<RefCell<State>>, key: &str, down: bool) -> bool {
    let (taken, left) = {
        let mut s = rc.borrow_mut();
        let Some((w, _)) = &mut s.walk else { return false };
        match w.key(key, down) {
            Some(Key::Leave) if down => (true, s.end_walk()),
            Some(_) => (true, false),
            None => (false, false),
        }
    };
    if left {
        let callback = rc.borrow().on_walk.clone();
        if let Some(f) = callback {
            let _ = f.call1(&JsValue::NULL, &JsValue::FALSE);
        }
        request_render(rc);
    }
    taken
}

/// Let go of the walkthrough's keys (the canvas lost the focus).
fn walk_release(rc: &Rc<RefCell<State>>) {
    if let Some((w, _)) = &mut rc.borrow_mut().walk {
        w.release();
    }
}

/// Draw at the next animation frame (once, however often it is asked).
fn request_render(rc: &Rc<RefCell<State>>) {
    let mut s = rc.borrow_mut();
    if s.frame_queued {
        return;
    }
    s.frame_queued = true;
    let view = Rc::downgrade(rc);
    // Replacing the handle of a frame that already ran cancels nothing.
    s.frame = Some(gloo_render::request_animation_frame(move |stamp| {
        let Some(rc) = view.upgrade() else { return };
        let (ok, walking) = {
            let mut s = rc.borrow_mut();
            s.frame_queued = false;
            let started = crate::worker::now_ms();
            s.walk_frame(stamp);
            let ok = s.draw();
            let walking = s.walk.is_some();
            if walking {
                s.walk_clock.1 += crate::worker::now_ms() - started;
                s.walk_clock.2 += 1;
            }
            (ok, walking)
        };
        if !ok {
            lost(&view, false);
        } else if walking {
            request_render(&rc); // the walkthrough draws every frame
        }
    }));
}

/// Something says the device may be gone (`mark`: it is): check, after whatever runs
/// now has finished, and recover if so.
fn lost(view: &Weak<RefCell<State>>, mark: bool) {
    let view = view.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let Some(rc) = view.upgrade() else { return };
        let gone = {
            let s = rc.borrow();
            if mark && let Some(gpu) = &s.gpu {
                gpu.mark_lost();
            }
            !s.recovering && s.gpu.as_ref().is_some_and(Gpu::is_lost)
        };
        if gone {
            recover(&rc);
        }
    });
}

/// Tell the page what the view runs on now: `on_change(backend, note)`.
fn notify(rc: &Rc<RefCell<State>>) {
    let (callback, backend, note) = {
        let s = rc.borrow();
        (s.on_change.clone(), s.backend, s.note.clone())
    };
    if let Some(f) = callback {
        let _ = f.call2(&JsValue::NULL, &JsValue::from_str(backend), &JsValue::from_str(&note));
    }
}

/// A new canvas in `old`'s place: the same attributes (id, tabindex, label, class), and
/// the focus when `old` had it.
fn replace_canvas(old: &HtmlCanvasElement) -> Result<HtmlCanvasElement, String> {
    let document = old.owner_document().ok_or("the canvas has no document")?;
    let fresh: HtmlCanvasElement = document
        .create_element("canvas")
        .map_err(|_| "cannot make a canvas")?
        .dyn_into()
        .map_err(|_| "cannot make a canvas")?;
    let attributes = old.attributes();
    for i in 0..attributes.length() {
        if let Some(a) = attributes.item(i) {
            let _ = fresh.set_attribute(&a.name(), &a.value());
        }
    }
    let focused = document.active_element().is_some_and(|e| JsValue::from(e) == JsValue::from(old));
    if old.parent_node().is_some() {
        old.replace_with_with_node_1(&fresh).map_err(|_| "cannot replace the canvas")?;
    }
    if focused {
        let _ = fresh.focus();
    }
    Ok(fresh)
}

/// The device is gone: a fresh canvas with its own listeners, WebGL2 on it, the same
/// scene and camera. At most [`MAX_RECOVERIES`] times.
fn recover(rc: &Rc<RefCell<State>>) {
    let view = Rc::downgrade(rc);
    let canvas = {
        let mut s = rc.borrow_mut();
        let was = s.gpu.take().map(|g| g.backend);
        s.recoveries += 1;
        web_sys::console::info_1(&JsValue::from_str(&format!(
            "viewer: the {} device is lost; recovery {} on a new canvas with WebGL2",
            was.unwrap_or("GPU"),
            s.recoveries
        )));
        match replace_canvas(&s.canvas) {
            Ok(fresh) => s.adopt(fresh, &view),
            Err(e) => s.note = e,
        }
        if s.recoveries > MAX_RECOVERIES {
            s.backend = "none";
            s.note = "the GPU device keeps getting lost".into();
            None
        } else {
            s.recovering = true;
            s.note =
                if was == Some("webgpu") { "WebGPU device was lost" } else { "GPU device was reset" }.into();
            Some(s.canvas.clone())
        }
    };
    let Some(canvas) = canvas else {
        notify(rc);
        return;
    };
    wasm_bindgen_futures::spawn_local(async move {
        // Right after a loss the browser may refuse a context for a moment (Chromium
        // does after `device.destroy()`): try again a little later.
        let mut opened = Gpu::open(&canvas, "webgl2").await;
        for wait in OPEN_RETRIES_MS {
            if opened.is_ok() || view.upgrade().is_none() {
                break;
            }
            web_sys::console::info_1(&JsValue::from_str(&format!(
                "viewer: WebGL2 did not open ({}); trying again in {wait} ms",
                opened.as_ref().err().map_or("", String::as_str)
            )));
            gloo_timers::future::TimeoutFuture::new(wait).await;
            opened = Gpu::open(&canvas, "webgl2").await;
        }
        let Some(rc) = view.upgrade() else { return };
        {
            let mut s = rc.borrow_mut();
            s.recovering = false;
            if s.canvas != canvas {
                return; // replaced again meanwhile
            }
            match opened {
                Ok(mut gpu) => {
                    gpu.show(&s.scene);
                    s.backend = gpu.backend;
                    s.gpu = Some(gpu);
                }
                Err(e) => {
                    s.backend = "none";
                    s.note = e;
                }
            }
        }
        notify(&rc);
        request_render(&rc);
    });
}

/// The overlap view's arrays (see [`crate::buffers::overlap_view`]): `{positions,
/// colors, lines, lineColors}` for `swap_mesh` with a sequence, `set_colors` and
/// `set_lines`.
///
/// # Errors
/// Never in practice (plain arrays).
#[wasm_bindgen(js_name = overlapView)]
pub fn overlap_view(
    positions: &Float32Array,
    indices: &Uint32Array,
    faces: &Float32Array,
) -> Result<JsValue, JsError> {
    let ((p, c), (l, lc)) =
        crate::buffers::overlap_view(&positions.to_vec(), &indices.to_vec(), &faces.to_vec());
    let out = js_sys::Object::new();
    let set = |key: &str, value: JsValue| {
        js_sys::Reflect::set(&out, &JsValue::from_str(key), &value)
            .map(|_| ())
            .map_err(|_| JsError::new("overlapView: could not build its result"))
    };
    set("positions", Float32Array::from(p.as_slice()).into())?;
    set("colors", Uint8Array::from(c.as_slice()).into())?;
    set("lines", Float32Array::from(l.as_slice()).into())?;
    set("lineColors", Uint8Array::from(lc.as_slice()).into())?;
    Ok(out.into())
}

/// The 3D view. Create with `await Viewer.create(canvas)`; it listens to the canvas
/// itself (drag: rotate, right/middle/Shift-drag: pan, wheel: zoom, double click:
/// reset; keys when focused: arrows rotate, Shift+arrows pan, `+`/`-` zoom, Home resets)
/// and draws when something changed.
#[wasm_bindgen]
pub struct Viewer {
    state: Rc<RefCell<State>>,
}

#[wasm_bindgen]
impl Viewer {
    /// Open the viewer on `canvas`. `prefer`: `"webgpu"` (WebGPU only), `"webgl2"`
    /// (WebGL2 only), `"webgpu-offscreen"` (WebGPU drawing to no canvas, for read-back
    /// tests where the browser cannot present a WebGPU canvas) or anything else /
    /// `undefined` (WebGPU, else WebGL2).
    ///
    /// # Errors
    /// When the browser offers neither WebGPU nor WebGL2.
    #[wasm_bindgen(js_name = create)]
    pub async fn new(canvas: HtmlCanvasElement, prefer: Option<String>) -> Result<Viewer, JsError> {
        let prefer = prefer.unwrap_or_default();
        let gpu = Gpu::open(&canvas, &prefer).await.map_err(|e| JsError::new(&e))?;
        let note = if prefer == "webgpu-offscreen" { "off screen, for read-back only" } else { "" };
        let (w, h) = gpu.size();
        let state = Rc::new(RefCell::new(State {
            canvas: canvas.clone(),
            backend: gpu.backend,
            gpu: Some(gpu),
            scene: Scene { heights: [-1.0, 1.0], ..Scene::default() },
            bounds: None,
            camera: Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), w as f32 / h as f32),
            input: None,
            resize: None,
            _lost: None,
            frame: None,
            frame_queued: false,
            recovering: false,
            recoveries: 0,
            note: note.to_string(),
            on_change: None,
            walk: None,
            on_walk: None,
            walk_clock: (None, 0.0, 0),
            resolution: Resolution::default(),
        }));
        let view = Rc::downgrade(&state);
        {
            let mut s = state.borrow_mut();
            s.input = Some(Input::attach(&canvas, &view));
            let v = view.clone();
            let on_resize = Closure::<dyn FnMut()>::new(move || {
                if let Some(rc) = v.upgrade() {
                    request_render(&rc);
                }
            });
            if let Ok(observer) = web_sys::ResizeObserver::new(on_resize.as_ref().unchecked_ref()) {
                observer.observe(&canvas);
                s.resize = Some((observer, on_resize));
            }
            if let Some(window) = web_sys::window() {
                let v = view.clone();
                s._lost = Some(EventListener::new(&window, LOST_EVENT, move |_| lost(&v, false)));
            }
        }
        Ok(Viewer { state })
    }

    /// `"webgpu"`, `"webgl2"`, or `"none"` when the view gave up.
    pub fn backend(&self) -> String {
        self.state.borrow().backend.to_string()
    }

    /// Why the backend is what it is (e.g. `WebGPU device was lost`), or empty.
    pub fn note(&self) -> String {
        self.state.borrow().note.clone()
    }

    /// Call `callback(backend, note)` whenever the view moves to another device.
    pub fn on_change(&self, callback: Option<js_sys::Function>) {
        self.state.borrow_mut().on_change = callback;
    }

    /// The canvas drawn on now (a new one after a device loss).
    pub fn canvas(&self) -> HtmlCanvasElement {
        self.state.borrow().canvas.clone()
    }

    /// Device losses recovered from so far.
    pub fn recoveries(&self) -> u32 {
        self.state.borrow().recoveries
    }

    /// Whether nothing can draw right now (recovering from a device loss, or given up).
    pub fn is_lost(&self) -> bool {
        let s = self.state.borrow();
        s.gpu.as_ref().is_none_or(Gpu::is_lost)
    }

    /// Take the GPU device away as a driver reset would (for the tests): the view
    /// recovers on a new canvas with WebGL2.
    pub fn lose_device(&self) {
        let s = self.state.borrow();
        if let Some(gpu) = &s.gpu {
            gpu.lose(&s.canvas);
        }
    }

    /// The camera: `[yaw, pitch, distance, target x, y, z]` (radians, scene units).
    pub fn camera(&self) -> Vec<f32> {
        let c = &self.state.borrow().camera;
        vec![c.yaw, c.pitch, c.distance, c.target.x, c.target.y, c.target.z]
    }

    /// Show the surface: `positions` xyz (origin-shifted f32), `indices` in triangles.
    /// Frames the camera on it.
    ///
    /// # Errors
    /// When an index is out of range or the arrays are not whole triples.
    pub fn set_mesh(&mut self, positions: &Float32Array, indices: &Uint32Array) -> Result<(), JsError> {
        let p = positions.to_vec();
        let i = indices.to_vec();
        if !p.len().is_multiple_of(3) || !indices_valid(&i, p.len() / 3) {
            return Err(JsError::new(
                "set_mesh: positions must be xyz triples and indices whole triangles within them",
            ));
        }
        self.change(|s| {
            s.scene.positions = p;
            s.scene.indices = i;
            s.scene.colors.clear();
            s.frame_scene();
        });
        Ok(())
    }

    /// Show another mesh of the same level (the brushes instead of the surface) with the
    /// camera left where it is.
    ///
    /// # Errors
    /// As [`Viewer::set_mesh`].
    pub fn swap_mesh(&mut self, positions: &Float32Array, indices: &Uint32Array) -> Result<(), JsError> {
        let p = positions.to_vec();
        let i = indices.to_vec();
        if !p.len().is_multiple_of(3) || !indices_valid(&i, p.len() / 3) {
            return Err(JsError::new(
                "swap_mesh: positions must be xyz triples and indices whole triangles within them",
            ));
        }
        self.change(|s| {
            s.scene.positions = p;
            s.scene.indices = i;
            s.scene.colors.clear();
        });
        Ok(())
    }

    /// Colour the mesh shown (after [`Viewer::set_mesh`] or [`Viewer::swap_mesh`]) with
    /// its own colours: RGBA bytes a vertex (the regions, the overlap faces), shaded
    /// like the surface. Empty: the colour ramp again.
    ///
    /// # Errors
    /// When there are not four bytes for each vertex.
    pub fn set_colors(&mut self, colors: &Uint8Array) -> Result<(), JsError> {
        let c = colors.to_vec();
        let vertices = self.state.borrow().scene.positions.len() / 3;
        if !c.is_empty() && c.len() != vertices * 4 {
            return Err(JsError::new(&format!(
                "set_colors: {} bytes for {vertices} vertices (4 bytes, RGBA, a vertex)",
                c.len()
            )));
        }
        self.change(|s| s.scene.colors = c);
        Ok(())
    }

    /// Show line segments over everything (the skeleton, the portals' outlines):
    /// `positions` a line list (xyz f32, two vertices a segment, the surface's frame),
    /// `colors` RGBA bytes a vertex. Empty: none.
    ///
    /// # Errors
    /// When the arrays are not whole segments with a colour a vertex.
    pub fn set_lines(&mut self, positions: &Float32Array, colors: &Uint8Array) -> Result<(), JsError> {
        let (p, c) = (positions.to_vec(), colors.to_vec());
        if !p.len().is_multiple_of(6) || c.len() / 4 != p.len() / 3 || !c.len().is_multiple_of(4) {
            return Err(JsError::new(
                "set_lines: positions must be pairs of xyz triples and colors 4 bytes for each of them",
            ));
        }
        self.change(|s| {
            s.scene.lines = p;
            s.scene.line_colors = c;
        });
        Ok(())
    }

    /// Show points (xyz f32); framed only when there is no surface.
    ///
    /// # Errors
    /// When the array is not whole triples.
    pub fn set_points(&mut self, positions: &Float32Array) -> Result<(), JsError> {
        let p = positions.to_vec();
        if !p.len().is_multiple_of(3) {
            return Err(JsError::new("set_points: positions must be xyz triples"));
        }
        self.change(|s| {
            s.scene.points = p;
            if s.scene.positions.is_empty() {
                s.frame_scene();
            }
        });
        Ok(())
    }

    /// Show a path (xyz f32, the surface's frame) as a line drawn over everything: the
    /// leak's path from the outside of the level to the player start. Empty: none.
    ///
    /// # Errors
    /// When the array is not whole triples.
    pub fn set_path(&mut self, positions: &Float32Array) -> Result<(), JsError> {
        let p = positions.to_vec();
        if !p.len().is_multiple_of(3) {
            return Err(JsError::new("set_path: positions must be xyz triples"));
        }
        self.change(|s| s.scene.path = p);
        Ok(())
    }

    /// Remove the surface, points, path and lines.
    pub fn clear(&mut self) {
        self.change(|s| {
            s.scene.positions.clear();
            s.scene.indices.clear();
            s.scene.points.clear();
            s.scene.path.clear();
            s.scene.colors.clear();
            s.scene.lines.clear();
            s.scene.line_colors.clear();
            s.bounds = None;
        });
    }

    /// Draw the points too (they are always drawn when there is no surface).
    pub fn set_show_points(&mut self, show: bool) {
        self.state.borrow_mut().scene.show_points = show;
        request_render(&self.state);
    }

    /// What the surface's colour shows: `height` or `slope`.
    ///
    /// # Errors
    /// Any other word.
    pub fn set_color(&mut self, what: &str) -> Result<(), JsError> {
        let color = match what {
            "height" => gpu::Color::Height,
            "slope" => gpu::Color::Slope,
            other => {
                return Err(JsError::new(&format!("colour by '{other}': it is neither height nor slope")));
            }
        };
        self.state.borrow_mut().scene.color = color;
        request_render(&self.state);
        Ok(())
    }

    /// Rotate by a drag of `dx, dy` CSS pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.act(Action::Orbit(dx, dy));
    }

    /// Pan by a drag of `dx, dy` CSS pixels.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        self.act(Action::Pan(dx, dy));
    }

    /// Zoom by a wheel delta (positive = out).
    pub fn zoom(&mut self, delta: f32) {
        self.act(Action::Zoom(delta));
    }

    /// Set the view angles in degrees: yaw around z, pitch above the horizon (90 = top-down).
    pub fn set_view(&mut self, yaw_deg: f32, pitch_deg: f32) {
        {
            let c = &mut self.state.borrow_mut().camera;
            c.yaw = yaw_deg.to_radians();
            c.pitch = pitch_deg.to_radians().clamp(-Camera::MAX_PITCH, Camera::MAX_PITCH);
        }
        request_render(&self.state);
    }

    /// Back to the default view of what is shown.
    pub fn reset_view(&mut self) {
        self.act(Action::Reset);
    }

    /// Draw at the next animation frame.
    pub fn request_render(&self) {
        request_render(&self.state);
    }

    /// Render the current view into a texture of the canvas' size and read it back:
    /// resolves to RGBA bytes, row by row from the top (`width * height * 4`).
    pub fn read_pixels(&mut self) -> js_sys::Promise {
        let pending = self.read_pixels_future();
        wasm_bindgen_futures::future_to_promise(async move {
            match pending.await {
                Ok(bytes) => Ok(Uint8Array::from(bytes.as_slice()).into()),
                Err(e) => Err(JsError::new(&e).into()),
            }
        })
    }

    /// Walk the level as a Quake III player: `sides` every brush side's three map
    /// points (9 numbers a side), `counts` the sides of each brush (the worker's
    /// `walk_level`), `start` the player start (map units), a map point `p` at
    /// `p / scale + shift` in the view. The view looks from the player's eye and draws
    /// every frame until [`Viewer::stop_walk`] or Escape; keys as in `walkthrough`,
    /// a drag turns the eye.
    ///
    /// # Errors
    /// When the arrays do not fit together, or `start`/`shift` are not three numbers.
    pub fn walk(
        &mut self,
        sides: &Float64Array,
        counts: &Uint32Array,
        start: &Float64Array,
        scale: f64,
        shift: &Float64Array,
    ) -> Result<(), JsError> {
        let (start, shift) = (start.to_vec(), shift.to_vec());
        if start.len() != 3 || shift.len() != 3 {
            return Err(JsError::new("walk: start and shift must be three numbers each"));
        }
        let tree = walk_tree(&sides.to_vec(), &counts.to_vec())
            .ok_or_else(|| JsError::new("walk: sides must hold 9 numbers for every side counted"))?;
        let start = DVec3::from_slice(&start);
        // Facing the way the orbit view looked.
        let yaw = f64::from(self.state.borrow().camera.yaw) + std::f64::consts::PI;
        let w = Walkthrough::new(tree, start, yaw, scale, DVec3::from_slice(&shift));
        {
            let mut s = self.state.borrow_mut();
            let orbit = s.walk.take().map_or_else(|| s.camera.clone(), |(_, c)| c);
            s.walk = Some((w, orbit));
            s.walk_clock = (None, 0.0, 0);
            let _ = s.canvas.focus();
        }
        request_render(&self.state);
        Ok(())
    }

    /// End the walkthrough (the orbit view comes back as it was).
    pub fn stop_walk(&mut self) {
        if self.state.borrow_mut().end_walk() {
            request_render(&self.state);
        }
    }

    /// Whether the walkthrough runs.
    pub fn walking(&self) -> bool {
        self.state.borrow().walk.is_some()
    }

    /// Call `callback(false)` when the walkthrough ends from the view (Escape).
    pub fn on_walk(&self, callback: Option<js_sys::Function>) {
        self.state.borrow_mut().on_walk = callback;
    }

    /// The walkthrough's figures: `[x, y, z (the player's origin, map units), standing
    /// (1/0), ticks, respawns, mean frame interval ms (last 120), frames, mean work ms
    /// a frame (moving and drawing), stuck (1/0), yaw, pitch (radians), the share of
    /// each side of the canvas drawn (dynamic resolution), surface triangles the last
    /// frame drew (the rest were outside the view's frustum), surface triangles in all]`;
    /// empty when not walking.
    pub fn walk_state(&self) -> Vec<f64> {
        let s = self.state.borrow();
        let Some((w, _)) = &s.walk else { return Vec::new() };
        let wk = w.walker();
        let p = wk.player;
        let work = if s.walk_clock.2 > 0 { s.walk_clock.1 / s.walk_clock.2 as f64 } else { 0.0 };
        vec![
            p.origin.x,
            p.origin.y,
            p.origin.z,
            f64::from(u8::from(p.ground.is_some())),
            wk.ticks as f64,
            f64::from(wk.respawns),
            w.mean_frame_ms(),
            w.frames as f64,
            work,
            f64::from(u8::from(p.stuck)),
            w.yaw,
            w.pitch,
            s.resolution.scale,
            f64::from(s.gpu.as_ref().map_or(0, Gpu::drawn)),
            (s.scene.indices.len() / 3) as f64,
        ]
    }

    /// The index of the shown point drawn nearest `(x, y)` (CSS pixels from the canvas's
    /// top left, as a mouse event's `offsetX`/`offsetY`) within `radius` CSS pixels, or
    /// -1 when none is (see [`crate::pick::nearest_on_screen`]). The page takes the
    /// point's exact coordinates by this index: picking reference pairs.
    pub fn pick_point(&self, x: f32, y: f32, radius: f32) -> i32 {
        let s = self.state.borrow();
        let size = (s.canvas.client_width() as f32, s.canvas.client_height() as f32);
        crate::pick::nearest_on_screen(s.camera.view_proj(), &s.scene.points, size, (x, y), radius)
            .and_then(|i| i32::try_from(i).ok())
            .unwrap_or(-1)
    }

    /// Where the scene point `(x, y, z)` is drawn: `[x, y]` in CSS pixels from the
    /// canvas's top left, or empty when it is not in view (the tests click there).
    pub fn screen_of(&self, x: f32, y: f32, z: f32) -> Vec<f32> {
        let s = self.state.borrow();
        let (w, h) = (s.canvas.client_width() as f32, s.canvas.client_height() as f32);
        crate::pick::screen_of(s.camera.view_proj(), Vec3::new(x, y, z), w, h)
            .map(|(sx, sy, _)| vec![sx, sy])
            .unwrap_or_default()
    }

    /// Width of the render target in pixels.
    pub fn width(&self) -> u32 {
        self.state.borrow().canvas.width()
    }

    /// Height of the render target in pixels.
    pub fn height(&self) -> u32 {
        self.state.borrow().canvas.height()
    }
}

impl Viewer {
    fn change(&self, f: impl FnOnce(&mut State)) {
        {
            let mut s = self.state.borrow_mut();
            f(&mut s);
            let State { gpu, scene, .. } = &mut *s;
            if let Some(gpu) = gpu {
                gpu.show(scene);
            }
        }
        request_render(&self.state);
    }

    fn act(&self, action: Action) {
        self.state.borrow_mut().apply(action);
        request_render(&self.state);
    }

    /// The read-back of [`Viewer::read_pixels`], for Rust callers (the tests).
    pub fn read_pixels_future(&self) -> impl std::future::Future<Output = Result<Vec<u8>, String>> + use<> {
        let pending = {
            let mut s = self.state.borrow_mut();
            s.fit();
            let State { gpu, camera, scene, recovering, .. } = &mut *s;
            match gpu {
                Some(gpu) if !gpu.is_lost() => Ok(gpu.read_pixels(camera, scene)),
                _ if *recovering => Err("the view is recovering from a lost GPU device".to_string()),
                _ => Err("the GPU device was lost".to_string()),
            }
        };
        async move { pending?.await }
    }
}
