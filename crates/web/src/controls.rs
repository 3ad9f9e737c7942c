//! What the mouse, the wheel and the keys do to the view. Pure: no browser, so it
//! builds and tests natively; `viewer::input` feeds it the canvas's events.

use crate::camera::Camera;

/// CSS pixels of drag one arrow key press stands for.
pub const KEY_STEP: f32 = 20.0;
/// Wheel delta one `+` or `-` press stands for.
pub const KEY_ZOOM: f32 = 200.0;
/// Pixels per wheel line (`deltaMode` 1) and per wheel page (`deltaMode` 2).
pub const WHEEL_LINE: f32 = 33.0;
/// See [`WHEEL_LINE`].
pub const WHEEL_PAGE: f32 = 400.0;

/// One change of the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Rotate as a drag of `dx, dy` CSS pixels does.
    Orbit(f32, f32),
    /// Move the target as a drag of `dx, dy` CSS pixels does.
    Pan(f32, f32),
    /// Zoom by a wheel delta (positive = out).
    Zoom(f32),
    /// Back to the default view of what is shown.
    Reset,
}

/// The action of a key press (`KeyboardEvent.key`), if the view uses that key:
/// arrows rotate (with Shift: pan), `+`/`-` and PageUp/PageDown zoom, Home resets.
pub fn key(key: &str, shift: bool) -> Option<Action> {
    let step = |dx: f32, dy: f32| {
        if shift {
            Action::Pan(dx * KEY_STEP, dy * KEY_STEP)
        } else {
            Action::Orbit(dx * KEY_STEP, dy * KEY_STEP)
        }
    };
    Some(match key {
        "ArrowLeft" => step(-1.0, 0.0),
        "ArrowRight" => step(1.0, 0.0),
        "ArrowUp" => step(0.0, -1.0),
        "ArrowDown" => step(0.0, 1.0),
        "+" | "=" | "PageUp" => Action::Zoom(-KEY_ZOOM),
        "-" | "_" | "PageDown" => Action::Zoom(KEY_ZOOM),
        "Home" => Action::Reset,
        _ => return None,
    })
}

/// The zoom of a wheel event (`deltaY`, `deltaMode`: 0 pixels, 1 lines, 2 pages).
pub fn wheel(delta_y: f64, delta_mode: u32) -> Action {
    let unit = match delta_mode {
        1 => WHEEL_LINE,
        2 => WHEEL_PAGE,
        _ => 1.0,
    };
    Action::Zoom(delta_y as f32 * unit)
}

/// A drag: the middle or right button, or Shift, pans; otherwise it rotates.
pub fn drag(dx: f32, dy: f32, pan: bool) -> Action {
    if pan { Action::Pan(dx, dy) } else { Action::Orbit(dx, dy) }
}

/// Apply `action` to `camera`; `height` is the canvas's CSS height (for panning) and
/// `bounds` what is shown (for [`Action::Reset`]).
pub fn apply(camera: &mut Camera, action: Action, height: f32, bounds: Option<([f32; 3], [f32; 3])>) {
    match action {
        Action::Orbit(dx, dy) => camera.orbit(dx, dy),
        Action::Pan(dx, dy) => camera.pan(dx, dy, height),
        Action::Zoom(delta) => camera.zoom(delta),
        Action::Reset => {
            camera.yaw = Camera::DEFAULT_YAW;
            camera.pitch = Camera::DEFAULT_PITCH;
            if let Some((lo, hi)) = bounds {
                camera.fit(lo.into(), hi.into());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn camera() -> Camera {
        Camera::framing(Vec3::splat(-10.0), Vec3::splat(10.0), 1.5)
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn keys_turn_pan_zoom_and_reset() {
        let start = camera();
        let mut c = start.clone();
        let left = key("ArrowLeft", false);
        assert_eq!(left, Some(Action::Orbit(-KEY_STEP, 0.0)));
        apply(&mut c, left.unwrap_or(Action::Reset), 600.0, None);
        assert!((c.yaw - (start.yaw + KEY_STEP * Camera::ORBIT_SPEED)).abs() < 1e-6, "left turns the view");
        apply(&mut c, Action::Orbit(0.0, KEY_STEP), 600.0, None);
        assert!(c.pitch > start.pitch);

        assert_eq!(key("ArrowUp", true), Some(Action::Pan(0.0, -KEY_STEP)));
        apply(&mut c, Action::Pan(0.0, -KEY_STEP), 600.0, None);
        assert!((c.target - start.target).length() > 0.0, "shift-arrow pans");

        let near = c.distance;
        assert_eq!(key("+", false), Some(Action::Zoom(-KEY_ZOOM)));
        apply(&mut c, Action::Zoom(-KEY_ZOOM), 600.0, None);
        assert!(c.distance < near, "+ zooms in");
        assert_eq!(key("PageDown", false), Some(Action::Zoom(KEY_ZOOM)));

        assert_eq!(key("Home", false), Some(Action::Reset));
        apply(&mut c, Action::Reset, 600.0, Some(([-10.0; 3], [10.0; 3])));
        assert_eq!(c, start, "Home goes back to the framed default view");

        for other in ["a", "Enter", " ", "Tab", "Escape"] {
            assert_eq!(key(other, false), None, "{other} is left to the page");
        }
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn wheel_and_drag() {
        assert_eq!(wheel(3.0, 1), Action::Zoom(3.0 * WHEEL_LINE));
        assert_eq!(wheel(-120.0, 0), Action::Zoom(-120.0));
        assert_eq!(wheel(1.0, 2), Action::Zoom(WHEEL_PAGE));
        assert_eq!(drag(5.0, -2.0, false), Action::Orbit(5.0, -2.0));
        assert_eq!(drag(5.0, -2.0, true), Action::Pan(5.0, -2.0));
    }
}
