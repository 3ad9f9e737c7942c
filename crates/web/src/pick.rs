//! Picking a point in the view: the one drawn nearest a click on the screen.
//!
//! Registration by reference pairs (issue 10) needs the same spot in two data sets:
//! the page shows one file's points, the user clicks one, and the page takes that
//! point's exact coordinates by its index. Pure (camera maths only), so it is tested
//! natively; the viewer calls it with its camera and the canvas's size.

use glam::{Mat4, Vec3, Vec4Swizzles};

/// Where `p` (scene units) is drawn on a `width` x `height` canvas, in pixels from the
/// top left, and its depth (0 near .. 1 far); `None` when it is behind the eye or
/// outside the near and far planes.
#[must_use]
pub fn screen_of(view_proj: Mat4, p: Vec3, width: f32, height: f32) -> Option<(f32, f32, f32)> {
    let clip = view_proj * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.xyz() / clip.w;
    if !(0.0..=1.0).contains(&ndc.z) {
        return None;
    }
    Some(((ndc.x + 1.0) * 0.5 * width, (1.0 - ndc.y) * 0.5 * height, ndc.z))
}

/// The index of the point of `points` (xyz triples) drawn nearest the pixel `(x, y)`,
/// within `radius` pixels; of points equally near on the screen, the one nearest the
/// eye, then the first. `None` when no point is drawn that near.
#[must_use]
pub fn nearest_on_screen(
    view_proj: Mat4,
    points: &[f32],
    (width, height): (f32, f32),
    (x, y): (f32, f32),
    radius: f32,
) -> Option<usize> {
    let mut best: Option<(f32, f32, usize)> = None;
    for (i, p) in points.as_chunks::<3>().0.iter().enumerate() {
        let Some((sx, sy, depth)) = screen_of(view_proj, Vec3::new(p[0], p[1], p[2]), width, height) else {
            continue;
        };
        let d2 = (sx - x).powi(2) + (sy - y).powi(2);
        if d2 > radius * radius {
            continue;
        }
        if best.is_none_or(|(bd, bz, _)| d2 < bd || (d2 == bd && depth < bz)) {
            best = Some((d2, depth, i));
        }
    }
    best.map(|(_, _, i)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn camera() -> Camera {
        // Looking at the unit box from its framing distance, 800 x 600.
        Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), 800.0 / 600.0)
    }

    #[test]
    fn the_target_is_drawn_in_the_middle_of_the_canvas() {
        let c = camera();
        let (x, y, z) = screen_of(c.view_proj(), c.target, 800.0, 600.0).unwrap();
        assert!((x - 400.0).abs() < 1e-3 && (y - 300.0).abs() < 1e-3, "{x} {y}");
        assert!(z > 0.0 && z < 1.0);
        // Behind the eye: not drawn.
        let behind = c.eye() + (c.eye() - c.target);
        assert_eq!(screen_of(c.view_proj(), behind, 800.0, 600.0), None);
    }

    #[test]
    fn a_click_picks_the_point_drawn_under_it_and_misses_far_from_every_point() {
        let c = camera();
        let vp = c.view_proj();
        let points: Vec<f32> =
            [[-0.8, -0.8, 0.0], [0.0, 0.0, 0.0], [0.7, 0.5, 0.2]].into_iter().flatten().collect();
        for (i, p) in points.as_chunks::<3>().0.iter().enumerate() {
            let (x, y, _) = screen_of(vp, Vec3::new(p[0], p[1], p[2]), 800.0, 600.0).unwrap();
            assert_eq!(nearest_on_screen(vp, &points, (800.0, 600.0), (x + 2.0, y - 1.0), 8.0), Some(i));
        }
        // 8 pixels from nowhere: nothing.
        let (x, y, _) = screen_of(vp, Vec3::ZERO, 800.0, 600.0).unwrap();
        assert_eq!(nearest_on_screen(vp, &points, (800.0, 600.0), (x + 30.0, y + 30.0), 8.0), None);
        assert_eq!(nearest_on_screen(vp, &[], (800.0, 600.0), (x, y), 8.0), None);
    }

    #[test]
    fn of_two_points_on_one_ray_the_nearer_the_eye_is_picked() {
        let c = camera();
        let vp = c.view_proj();
        let toward_eye = (c.eye() - c.target).normalize() * 0.5;
        let far = c.target;
        let near = c.target + toward_eye;
        let points: Vec<f32> = [far, near].iter().flat_map(|p| p.to_array()).collect();
        let (x, y, _) = screen_of(vp, far, 800.0, 600.0).unwrap();
        assert_eq!(nearest_on_screen(vp, &points, (800.0, 600.0), (x, y), 4.0), Some(1));
    }
}
