//! Orbit camera: yaw and pitch around a target, z up. Pure math, no GPU.

use glam::{Mat4, Vec3, Vec4};

/// An orbit camera looking at `target` from `distance` away.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Point looked at.
    pub target: Vec3,
    /// Distance from the target to the eye.
    pub distance: f32,
    /// Angle around z, radians (0 = eye on +x).
    pub yaw: f32,
    /// Angle above the horizon, radians (pi/2 = looking straight down).
    pub pitch: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Width / height of the viewport.
    pub aspect: f32,
    /// Radius of the scene (for near/far planes and zoom limits).
    pub radius: f32,
    /// A fixed near plane (the walkthrough's eye), else one from the distance.
    pub near: Option<f32>,
}

impl Camera {
    /// Default yaw (radians): looking from the south-east.
    pub const DEFAULT_YAW: f32 = -0.9;
    /// Default pitch (radians): about 50 degrees above the horizon.
    pub const DEFAULT_PITCH: f32 = 0.87;
    /// Radians per pixel dragged.
    pub const ORBIT_SPEED: f32 = 0.008;
    /// Highest pitch: just short of straight down, so "up" stays defined.
    pub const MAX_PITCH: f32 = std::f32::consts::FRAC_PI_2 - 1e-3;

    /// A camera framing the box `lo..hi`.
    pub fn framing(lo: Vec3, hi: Vec3, aspect: f32) -> Self {
        let mut c = Camera {
            target: Vec3::ZERO,
            distance: 1.0,
            yaw: Self::DEFAULT_YAW,
            pitch: Self::DEFAULT_PITCH,
            fov_y: 45f32.to_radians(),
            aspect: aspect.max(1e-3),
            radius: 1.0,
            near: None,
        };
        c.fit(lo, hi);
        c
    }

    /// Look at the centre of `lo..hi` from far enough to see all of it.
    pub fn fit(&mut self, lo: Vec3, hi: Vec3) {
        self.near = None;
        self.target = (lo + hi) * 0.5;
        self.radius = ((hi - lo).length() * 0.5).max(1e-3);
        // The narrower of the vertical and horizontal half-angles.
        let half_v = self.fov_y * 0.5;
        let half = half_v.min((half_v.tan() * self.aspect).atan());
        self.distance = self.radius / half.sin() * 1.05;
    }

    /// Unit vector from the target to the eye.
    pub fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(cp * cy, cp * sy, sp)
    }

    /// Eye position.
    pub fn eye(&self) -> Vec3 {
        self.target + self.back() * self.distance
    }

    /// Screen-up vector: orthogonal to the view direction, never degenerate.
    pub fn up(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sp * cy, -sp * sy, cp)
    }

    /// Projection times view, depth 0..1 (wgpu).
    pub fn view_proj(&self) -> Mat4 {
        let view = look_at_rh(self.eye(), self.target, self.up());
        let near = self
            .near
            .unwrap_or_else(|| (self.distance - self.radius * 2.0).max(self.distance * 1e-3).max(1e-3));
        let far = self.distance + self.radius * 2.0;
        let proj = perspective_rh(self.fov_y, self.aspect, near, far);
        proj * view
    }

    /// Look from `eye` towards `yaw` (radians around z, 0 = +x) and `pitch` (up +),
    /// with the near plane at `near`: a first-person view. The orbit target goes a
    /// near plane ahead, so orbiting after it turns about the eye's surroundings.
    pub fn look_from(&mut self, eye: Vec3, yaw: f32, pitch: f32, near: f32) {
        self.yaw = yaw + std::f32::consts::PI;
        self.pitch = (-pitch).clamp(-Self::MAX_PITCH, Self::MAX_PITCH);
        self.distance = near.max(1e-4);
        self.target = eye - self.back() * self.distance;
        self.near = Some(near.max(1e-4));
    }

    /// Rotate by a drag of `dx, dy` pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * Self::ORBIT_SPEED;
        self.pitch = (self.pitch + dy * Self::ORBIT_SPEED).clamp(-Self::MAX_PITCH, Self::MAX_PITCH);
    }

    /// Move the target by a drag of `dx, dy` pixels in a viewport `height` pixels high.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let per_pixel = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        let right = self.up().cross(self.back());
        self.target += (-dx * right + dy * self.up()) * per_pixel;
    }

    /// Zoom by a wheel `delta` (positive = out), exponential so it feels even.
    pub fn zoom(&mut self, delta: f32) {
        let factor = (delta * 0.001).clamp(-1.0, 1.0).exp();
        self.distance = (self.distance * factor).clamp(self.radius * 0.02, self.radius * 50.0);
    }
}

/// Whether any of the box `lo..hi` may be inside the clip volume of `view_proj`
/// (depth 0..1): false only when the whole box is behind one of the frustum's six
/// planes (Gribb and Hartmann's planes from the matrix's rows), so a box it keeps may
/// still be unseen, but one it drops never shows a pixel.
pub fn frustum_keeps(view_proj: &Mat4, lo: [f32; 3], hi: [f32; 3]) -> bool {
    let (r0, r1, r2, r3) = (view_proj.row(0), view_proj.row(1), view_proj.row(2), view_proj.row(3));
    // w + x, w - x, w + y, w - y, z (near: depth 0), w - z (far).
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].iter().all(|plane| {
        // The box's corner farthest along the plane's normal.
        let p = Vec3::new(
            if plane.x >= 0.0 { hi[0] } else { lo[0] },
            if plane.y >= 0.0 { hi[1] } else { lo[1] },
            if plane.z >= 0.0 { hi[2] } else { lo[2] },
        );
        plane.truncate().dot(p) + plane.w >= 0.0
    })
}

/// Right-handed view matrix (camera looks down -z).
fn look_at_rh(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Right-handed perspective projection with depth 0..1.
fn perspective_rh(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let h = 1.0 / (fov_y * 0.5).tan();
    let w = h / aspect;
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(w, 0.0, 0.0, 0.0),
        Vec4::new(0.0, h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn frames_the_box() {
        let c = Camera::framing(Vec3::new(-10.0, -10.0, -5.0), Vec3::new(10.0, 10.0, 5.0), 1.5);
        assert!(near(c.target, Vec3::ZERO));
        // Every corner projects inside the clip volume.
        for &x in &[-10.0, 10.0] {
            for &y in &[-10.0, 10.0] {
                for &z in &[-5.0, 5.0] {
                    let p = c.view_proj() * Vec4::new(x, y, z, 1.0);
                    let n = p / p.w;
                    assert!(n.x.abs() <= 1.0 && n.y.abs() <= 1.0, "{n}");
                    assert!((0.0..=1.0).contains(&n.z), "{n}");
                }
            }
        }
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn target_projects_to_centre_and_up_is_orthogonal() {
        let mut c = Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), 1.0);
        for pitch in [-1.2, 0.0, 0.5, Camera::MAX_PITCH] {
            c.pitch = pitch;
            assert!(c.up().dot(c.back()).abs() < 1e-5);
            let p = c.view_proj() * c.target.extend(1.0);
            assert!((p.x / p.w).abs() < 1e-4 && (p.y / p.w).abs() < 1e-4);
        }
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn a_first_person_view_looks_from_the_eye() {
        let mut c = Camera::framing(Vec3::splat(-100.0), Vec3::splat(100.0), 1.0);
        let eye = Vec3::new(5.0, -3.0, 2.0);
        c.look_from(eye, 0.0, 0.0, 0.1);
        assert!(near(c.eye(), eye));
        // Facing +x: a point ahead projects to the centre, one behind is clipped.
        let ahead = c.view_proj() * Vec4::new(50.0, -3.0, 2.0, 1.0);
        assert!((ahead.x / ahead.w).abs() < 1e-4 && (ahead.y / ahead.w).abs() < 1e-4 && ahead.w > 0.0);
        let behind = c.view_proj() * Vec4::new(-50.0, -3.0, 2.0, 1.0);
        assert!(behind.w < 0.0);
        // Facing +y, looking 30 degrees up: a point up ahead is centred.
        c.look_from(eye, std::f32::consts::FRAC_PI_2, 30f32.to_radians(), 0.1);
        let up = c.view_proj() * (eye + Vec3::new(0.0, 10.0, 10.0 * 30f32.to_radians().tan())).extend(1.0);
        assert!((up.x / up.w).abs() < 1e-4 && (up.y / up.w).abs() < 1e-4, "{up}");
        // A point just past the near plane is in the depth range.
        let close = c.view_proj() * (eye + Vec3::new(0.0, 0.2, 0.0)).extend(1.0);
        assert!((0.0..=1.0).contains(&(close.z / close.w)));
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn the_frustum_drops_boxes_behind_beside_and_past_the_far_plane_only() {
        let mut c = Camera::framing(Vec3::splat(-1000.0), Vec3::splat(1000.0), 1.6);
        // At the origin facing +x, a 45 degree vertical field of view.
        c.look_from(Vec3::ZERO, 0.0, 0.0, 0.5);
        let m = c.view_proj();
        let keeps = |lo: [f32; 3], hi: [f32; 3]| frustum_keeps(&m, lo, hi);
        assert!(keeps([90.0, -5.0, -5.0], [110.0, 5.0, 5.0]), "ahead");
        assert!(!keeps([-110.0, -5.0, -5.0], [-90.0, 5.0, 5.0]), "behind");
        // Beside: 100 ahead, the half-width seen is 100 * tan(22.5 deg) * 1.6 = 66.3.
        assert!(!keeps([95.0, 70.0, -5.0], [105.0, 80.0, 5.0]), "left of the view");
        assert!(keeps([95.0, 60.0, -5.0], [105.0, 70.0, 5.0]), "over the left edge");
        assert!(!keeps([95.0, -5.0, 45.0], [105.0, 5.0, 55.0]), "above: half-height 41.4");
        assert!(keeps([95.0, -5.0, 35.0], [105.0, 5.0, 45.0]), "over the top edge");
        // A box around the eye is kept though none of its corners is in view.
        assert!(keeps([-10.0, -10.0, -10.0], [10.0, 10.0, 10.0]), "around the eye");
        // Far plane: distance + 2 radii (the radius of the framed box is 1732).
        assert!(!keeps([4000.0, -5.0, -5.0], [4010.0, 5.0, 5.0]), "past the far plane");
        // Every corner the frustum projects inside the clip volume is in a kept box.
        for k in 0..200 {
            let t = k as f32 * 0.37;
            let p = Vec3::new(20.0 + 30.0 * t.cos().abs() * 10.0, 40.0 * t.sin(), 25.0 * (t * 1.7).cos());
            let q = m * p.extend(1.0);
            let n = q / q.w;
            if q.w > 0.0 && n.x.abs() <= 1.0 && n.y.abs() <= 1.0 && (0.0..=1.0).contains(&n.z) {
                assert!(keeps((p - 0.01).to_array(), (p + 0.01).to_array()), "{p} is seen");
            }
        }
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn orbit_clamps_and_zoom_limits() {
        let mut c = Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), 1.0);
        c.orbit(0.0, 1e6);
        assert_eq!(c.pitch, Camera::MAX_PITCH);
        c.zoom(1e9);
        assert!(c.distance <= c.radius * 50.0 + 1e-3);
        let before = c.target;
        c.pan(10.0, 0.0, 100.0);
        assert!((c.target - before).length() > 0.0);
        assert!((c.target - before).dot(c.back()).abs() < 1e-4);
    }
}
