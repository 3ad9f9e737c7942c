//! The walkthrough's state: a Quake III player ([`quarry_core::bsp::walk`]) in the
//! level's brushes, the keys held and where the eye looks. Pure: no browser, so it
//! builds and tests natively; `viewer` feeds it keys, drags and frame times and puts
//! the camera at [`Walkthrough::eye`].
//!
//! Keys (`KeyboardEvent.key`): W/S or Up/Down run forward and back, A/D strafe,
//! Left/Right turn, PageUp/PageDown look up and down, Space jumps, Escape leaves.

use glam::Vec3;
use quarry_core::DVec3;
use quarry_core::bsp::BrushTree;
use quarry_core::bsp::walk::{Intent, Walker};

/// Radians a second the arrow keys turn (Quake's `cl_yawspeed` 140 degrees).
pub const TURN_SPEED: f64 = 140.0 * std::f64::consts::PI / 180.0;
/// Radians a CSS pixel of drag turns the view.
pub const LOOK_SPEED: f64 = 0.004;
/// Highest look up or down (radians): just short of straight.
pub const MAX_PITCH: f64 = 1.55;
/// Frame intervals kept for the frame-rate figure.
pub const FRAMES_KEPT: usize = 120;

/// A key the walkthrough uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    /// Run forward.
    Forward,
    /// Run back.
    Back,
    /// Strafe left.
    Left,
    /// Strafe right.
    Right,
    /// Turn left.
    TurnLeft,
    /// Turn right.
    TurnRight,
    /// Look up.
    LookUp,
    /// Look down.
    LookDown,
    /// Jump.
    Jump,
    /// Leave the walkthrough.
    Leave,
}

impl Key {
    /// The walkthrough's key for `KeyboardEvent.key`, if it uses it.
    pub fn of(key: &str) -> Option<Key> {
        Some(match key {
            "w" | "W" | "ArrowUp" => Key::Forward,
            "s" | "S" | "ArrowDown" => Key::Back,
            "a" | "A" => Key::Left,
            "d" | "D" => Key::Right,
            "ArrowLeft" => Key::TurnLeft,
            "ArrowRight" => Key::TurnRight,
            "PageUp" => Key::LookUp,
            "PageDown" => Key::LookDown,
            " " | "Spacebar" => Key::Jump,
            "Escape" => Key::Leave,
            _ => return None,
        })
    }

    fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// The player in the level and the view from its eye.
pub struct Walkthrough {
    tree: BrushTree,
    walker: Walker,
    /// A map point `p` is `p / scale + shift` in the view's frame.
    scale: f64,
    shift: DVec3,
    held: u16,
    /// Facing, radians around z (0 = +x).
    pub yaw: f64,
    /// Looking up (+) or down (-), radians.
    pub pitch: f64,
    intervals: Vec<f64>,
    next: usize,
    /// Frames drawn.
    pub frames: u64,
}

impl Walkthrough {
    /// Spawn at `start` (map units) in `tree`, facing `yaw`.
    pub fn new(tree: BrushTree, start: DVec3, yaw: f64, scale: f64, shift: DVec3) -> Walkthrough {
        let walker = Walker::new(&tree, start);
        Walkthrough {
            tree,
            walker,
            scale: if scale > 0.0 && scale.is_finite() { scale } else { 1.0 },
            shift,
            held: 0,
            yaw,
            pitch: 0.0,
            intervals: Vec::with_capacity(FRAMES_KEPT),
            next: 0,
            frames: 0,
        }
    }

    /// A key went down (`down`) or up; `Some(key)` when the walkthrough uses it.
    pub fn key(&mut self, key: &str, down: bool) -> Option<Key> {
        let k = Key::of(key)?;
        if down {
            self.held |= k.bit();
        } else {
            self.held &= !k.bit();
        }
        Some(k)
    }

    /// Let go of every key (the page lost the focus).
    pub fn release(&mut self) {
        self.held = 0;
    }

    fn holds(&self, k: Key) -> bool {
        self.held & k.bit() != 0
    }

    /// +1, -1 or 0 as `plus`, `minus`, or both or neither are held.
    fn axis(&self, plus: Key, minus: Key) -> f64 {
        f64::from(u8::from(self.holds(plus))) - f64::from(u8::from(self.holds(minus)))
    }

    /// Turn the view by a drag of `dx, dy` CSS pixels (right turns right, down looks down).
    pub fn look(&mut self, dx: f64, dy: f64) {
        self.yaw -= dx * LOOK_SPEED;
        self.pitch = (self.pitch - dy * LOOK_SPEED).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// What the held keys ask of the player.
    pub fn intent(&self) -> Intent {
        Intent {
            forward: self.axis(Key::Forward, Key::Back),
            right: self.axis(Key::Right, Key::Left),
            jump: self.holds(Key::Jump),
            yaw: self.yaw,
        }
    }

    /// A frame `seconds` after the last: turn by the held keys, move the player in whole
    /// ticks, count the frame. Returns the ticks run.
    pub fn frame(&mut self, seconds: f64) -> u32 {
        let dt = seconds.clamp(0.0, 1.0);
        self.yaw += self.axis(Key::TurnLeft, Key::TurnRight) * TURN_SPEED * dt;
        let look = self.axis(Key::LookUp, Key::LookDown);
        self.pitch = (self.pitch + look * TURN_SPEED * dt).clamp(-MAX_PITCH, MAX_PITCH);
        let intent = self.intent();
        let ticks = self.walker.advance(&self.tree, &intent, dt);
        if self.intervals.len() < FRAMES_KEPT {
            self.intervals.push(seconds);
        } else {
            self.intervals[self.next] = seconds;
        }
        self.next = (self.next + 1) % FRAMES_KEPT;
        self.frames += 1;
        ticks
    }

    /// The mean of the last [`FRAMES_KEPT`] frame intervals, milliseconds (0 before any).
    pub fn mean_frame_ms(&self) -> f64 {
        if self.intervals.is_empty() {
            return 0.0;
        }
        1000.0 * self.intervals.iter().sum::<f64>() / self.intervals.len() as f64
    }

    /// The eye in the view's frame.
    pub fn eye(&self) -> Vec3 {
        let e = self.walker.player.eye() / self.scale + self.shift;
        Vec3::new(e.x as f32, e.y as f32, e.z as f32)
    }

    /// The near plane for the view: four map units, in the view's units.
    pub fn near(&self) -> f32 {
        (4.0 / self.scale) as f32
    }

    /// The walker (the player, ticks, respawns).
    pub fn walker(&self) -> &Walker {
        &self.walker
    }

    /// The brushes walked in.
    pub fn tree(&self) -> &BrushTree {
        &self.tree
    }
}

/// Dynamic resolution for the walkthrough: the share of the canvas's device pixels it
/// draws, lowered while frames take longer than a 60 Hz frame and raised again once
/// they are quick (what game engines do on slow hardware: the view is drawn smaller
/// and stretched, the player moves the same). A software rasteriser spends its time
/// filling pixels: on the pit scan's level in headless Chromium a 640 x 400 view drew
/// a frame in 25 ms where 1280 x 800 took 204 ms (load 14).
#[derive(Clone, Debug, PartialEq)]
pub struct Resolution {
    /// The share of each side drawn (`MIN_SCALE..=1`).
    pub scale: f64,
    /// The frame interval, smoothed (ms).
    ema_ms: f64,
    /// Frames since the scale last changed.
    since: u32,
}

impl Resolution {
    /// The smallest share of each side drawn.
    pub const MIN_SCALE: f64 = 0.35;
    /// Slower than this (ms, smoothed) lowers the scale: a 60 Hz frame and a little.
    pub const SLOW_MS: f64 = 18.0;
    /// Quicker than this raises it again.
    pub const QUICK_MS: f64 = 11.0;
    /// Frames between changes, so the smoothed time shows the last change's effect.
    pub const SETTLE: u32 = 20;
    const STEP: f64 = 0.8;

    /// A frame `interval_ms` after the last: returns `true` when the scale changed.
    pub fn frame(&mut self, interval_ms: f64) -> bool {
        if !(interval_ms > 0.0 && interval_ms.is_finite()) {
            return false;
        }
        self.ema_ms = if self.ema_ms == 0.0 { interval_ms } else { 0.85 * self.ema_ms + 0.15 * interval_ms };
        self.since = self.since.saturating_add(1);
        if self.since < Self::SETTLE {
            return false;
        }
        let was = self.scale;
        if self.ema_ms > Self::SLOW_MS {
            self.scale = (self.scale * Self::STEP).max(Self::MIN_SCALE);
        } else if self.ema_ms < Self::QUICK_MS {
            self.scale = (self.scale / Self::STEP).min(1.0);
        }
        if self.scale == was {
            return false;
        }
        self.since = 0;
        true
    }
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution { scale: 1.0, ema_ms: 0.0, since: 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quarry_core::solid::{Surface, box_brush};

    fn floor() -> BrushTree {
        BrushTree::new(&[box_brush(
            DVec3::new(-4096.0, -4096.0, -16.0),
            DVec3::new(4096.0, 4096.0, 0.0),
            [Surface::Hidden; 6],
            false,
        )])
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn keys_run_turn_and_leave() {
        assert_eq!(Key::of("w"), Some(Key::Forward));
        assert_eq!(Key::of("ArrowLeft"), Some(Key::TurnLeft));
        assert_eq!(Key::of("Escape"), Some(Key::Leave));
        assert_eq!(Key::of("Tab"), None, "Tab is left to the page");
        let mut w = Walkthrough::new(floor(), DVec3::new(0.0, 0.0, 24.5), 0.0, 32.0, DVec3::ZERO);
        w.key("w", true);
        w.key("d", true);
        let i = w.intent();
        assert_eq!((i.forward, i.right, i.jump), (1.0, 1.0, false));
        w.key("d", false);
        for _ in 0..60 {
            w.frame(1.0 / 60.0);
        }
        let p = w.walker().player;
        assert!(p.origin.x > 200.0 && p.origin.y.abs() < 1e-6, "ran along +x: {}", p.origin);
        assert!(p.ground.is_some());
        // Half a second of the left arrow turns 70 degrees.
        w.release();
        w.key("ArrowLeft", true);
        for _ in 0..30 {
            w.frame(1.0 / 60.0);
        }
        assert!((w.yaw.to_degrees() - 70.0).abs() < 0.5, "{}", w.yaw.to_degrees());
        assert!((w.mean_frame_ms() - 1000.0 / 60.0).abs() < 1e-6);
        assert_eq!(w.frames, 90);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn the_eye_is_in_the_view_s_frame() {
        let shift = DVec3::new(10.0, 20.0, 30.0);
        let w = Walkthrough::new(floor(), DVec3::new(64.0, 32.0, 24.5), 0.0, 32.0, shift);
        // Eye 50 units over the feet (26 over the origin), a map unit a 32nd of a metre.
        let e = w.eye();
        assert!((e - Vec3::new(12.0, 21.0, 30.0 + (24.5 + 26.0) / 32.0)).length() < 1e-4, "{e}");
        let mut w = w;
        w.look(100.0, 1e6);
        assert!((w.yaw + 0.4).abs() < 1e-9 && w.pitch == -MAX_PITCH);
        assert!((w.near() - 0.125).abs() < 1e-6);
    }

    #[test]
    fn slow_frames_lower_the_resolution_and_quick_ones_raise_it_back() {
        let mut r = Resolution::default();
        // 60 Hz: nothing changes.
        assert!((0..200).all(|_| !r.frame(1000.0 / 60.0)));
        assert_eq!(r.scale, 1.0);
        // 200 ms frames: down a step per settle period, to the floor and no further.
        let mut changes = 0;
        for _ in 0..400 {
            changes += usize::from(r.frame(200.0));
        }
        assert_eq!(r.scale, Resolution::MIN_SCALE);
        assert_eq!(changes, 5, "1 -> 0.8 -> 0.64 -> 0.512 -> 0.41 -> 0.35");
        // A frame between the thresholds holds the scale; quick frames raise it to 1.
        for _ in 0..200 {
            r.frame(15.0);
        }
        assert_eq!(r.scale, Resolution::MIN_SCALE);
        for _ in 0..400 {
            r.frame(5.0);
        }
        assert_eq!(r.scale, 1.0);
        // A hidden tab's zero or broken intervals count for nothing.
        assert!(!r.frame(0.0) && !r.frame(f64::NAN));
    }
}
