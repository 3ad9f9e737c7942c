//! The canvas's mouse, wheel and key listeners, held by gloo-events for as long as the
//! viewer draws on that canvas: [`Input`] is made together with the canvas it listens to
//! and dropped with it (which removes the listeners), so a new canvas after a device loss
//! always gets its own.

use super::{State, lost, request_render, walk_key, walk_release};
use crate::controls::{self, Action};
use gloo_events::{EventListener, EventListenerOptions};
use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};
use wasm_bindgen::JsCast;
use web_sys::{Event, HtmlCanvasElement, KeyboardEvent, PointerEvent, WheelEvent};

/// A drag in progress.
#[derive(Clone, Copy)]
struct Drag {
    pointer: i32,
    x: i32,
    y: i32,
    pan: bool,
}

/// The listeners on one canvas. Dropping it removes them.
pub(super) struct Input {
    _listeners: Vec<EventListener>,
}

/// Do `action` on the view (if it still exists) and draw it.
fn act(view: &Weak<RefCell<State>>, action: Action) {
    if let Some(rc) = view.upgrade() {
        rc.borrow_mut().apply(action);
        request_render(&rc);
    }
}

impl Input {
    /// Listen to `canvas` for `view`.
    pub fn attach(canvas: &HtmlCanvasElement, view: &Weak<RefCell<State>>) -> Input {
        let drag: Rc<Cell<Option<Drag>>> = Rc::new(Cell::new(None));
        let mut listeners = Vec::new();
        let prevent = EventListenerOptions::enable_prevent_default();

        let (d, c) = (drag.clone(), canvas.clone());
        listeners.push(EventListener::new(canvas, "pointerdown", move |e| {
            let Some(e) = e.dyn_ref::<PointerEvent>() else { return };
            // A synthetic or already-released pointer cannot be captured: drag without.
            let _ = c.set_pointer_capture(e.pointer_id());
            let pan = e.button() == 1 || e.button() == 2 || e.shift_key();
            d.set(Some(Drag { pointer: e.pointer_id(), x: e.client_x(), y: e.client_y(), pan }));
        }));

        let (d, v) = (drag.clone(), view.clone());
        listeners.push(EventListener::new(canvas, "pointermove", move |e| {
            let Some(e) = e.dyn_ref::<PointerEvent>() else { return };
            let Some(mut g) = d.get().filter(|g| g.pointer == e.pointer_id()) else { return };
            let (dx, dy) = ((e.client_x() - g.x) as f32, (e.client_y() - g.y) as f32);
            (g.x, g.y) = (e.client_x(), e.client_y());
            d.set(Some(g));
            act(&v, controls::drag(dx, dy, g.pan || e.shift_key()));
        }));

        for end in ["pointerup", "pointercancel", "lostpointercapture"] {
            let d = drag.clone();
            listeners.push(EventListener::new(canvas, end, move |e| {
                let id = e.dyn_ref::<PointerEvent>().map(PointerEvent::pointer_id);
                if d.get().is_some_and(|g| Some(g.pointer) == id) {
                    d.set(None);
                }
            }));
        }

        let v = view.clone();
        listeners.push(EventListener::new_with_options(canvas, "wheel", prevent, move |e| {
            let Some(w) = e.dyn_ref::<WheelEvent>() else { return };
            e.prevent_default();
            act(&v, controls::wheel(w.delta_y(), w.delta_mode()));
        }));

        let v = view.clone();
        listeners.push(EventListener::new(canvas, "dblclick", move |_| act(&v, Action::Reset)));

        listeners.push(EventListener::new_with_options(canvas, "contextmenu", prevent, |e: &Event| {
            e.prevent_default();
        }));

        let v = view.clone();
        listeners.push(EventListener::new_with_options(canvas, "keydown", prevent, move |e| {
            let Some(k) = e.dyn_ref::<KeyboardEvent>() else { return };
            if k.ctrl_key() || k.meta_key() || k.alt_key() {
                return; // the browser's shortcuts
            }
            if let Some(rc) = v.upgrade()
                && walk_key(&rc, &k.key(), true)
            {
                e.prevent_default();
                return;
            }
            if let Some(action) = controls::key(&k.key(), k.shift_key()) {
                e.prevent_default();
                act(&v, action);
            }
        }));

        let v = view.clone();
        listeners.push(EventListener::new(canvas, "keyup", move |e| {
            let Some(k) = e.dyn_ref::<KeyboardEvent>() else { return };
            if let Some(rc) = v.upgrade() {
                walk_key(&rc, &k.key(), false);
            }
        }));

        let v = view.clone();
        listeners.push(EventListener::new(canvas, "blur", move |_| {
            if let Some(rc) = v.upgrade() {
                walk_release(&rc);
            }
        }));

        // A WebGL context lost with this canvas (a GPU reset, or WEBGL_lose_context).
        let v = view.clone();
        listeners.push(EventListener::new(canvas, "webglcontextlost", move |_| {
            web_sys::console::warn_1(&"viewer: the WebGL context was lost".into());
            lost(&v, true);
        }));

        Input { _listeners: listeners }
    }
}
