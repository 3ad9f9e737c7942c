//! Surfaces that provoke offset overlap (thesis 3.3.4): a narrow channel (two walls
//! closer than the brush depth, topologically far apart) and a sharp ridge (a knife
//! edge whose neighbours' prisms converge). Both are open surfaces seen from above,
//! made for intrusion, with their visible side counter-clockwise.

use crate::geom::DVec3;
use crate::mesh::Mesh;

/// Two pits either side of a rock wall that thins to `gap` in a round patch: the
/// prisms of one face of the wall cross the other face when the offset exceeds the
/// wall's thickness there (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelOptions {
    /// Length of the pits and the wall (along y).
    pub length: f64,
    /// Depth of the pits below the top of the wall.
    pub depth: f64,
    /// Width of each pit's floor (along x).
    pub pit_width: f64,
    /// Thickness of the wall away from the thin patch.
    pub wall: f64,
    /// Thickness of the wall at the centre of the thin patch.
    pub gap: f64,
    /// Radius of the thin patch on each face of the wall.
    pub patch_radius: f64,
    /// Grid spacing of the surface.
    pub spacing: f64,
}

impl Default for ChannelOptions {
    fn default() -> Self {
        ChannelOptions {
            length: 20.0,
            depth: 10.0,
            pit_width: 8.0,
            wall: 3.0,
            gap: 0.4,
            patch_radius: 4.0,
            spacing: 1.0,
        }
    }
}

/// A knife-edge ridge along y between two flat plains: its flanks meet at an angle of
/// `2 atan(half_width / height)` at the crest (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct RidgeOptions {
    /// Length of the ridge (along y).
    pub length: f64,
    /// Height of the crest above the plains.
    pub height: f64,
    /// Half the ridge's width at its foot.
    pub half_width: f64,
    /// Width of the plain on either side.
    pub plain: f64,
    /// Grid spacing of the surface.
    pub spacing: f64,
}

impl Default for RidgeOptions {
    fn default() -> Self {
        RidgeOptions { length: 20.0, height: 20.0, half_width: 2.0, plain: 6.0, spacing: 1.0 }
    }
}

/// Segments of at most `spacing` along `length` (at least one).
fn segments(length: f64, spacing: f64) -> usize {
    ((length / spacing.max(1e-9)).ceil() as usize).max(1)
}

/// A grid surface: `profile[u]` for each `u` across, repeated at every `y` along, with
/// `shape(u, y, point)` moving each vertex. Quads split along the (u, j)-(u+1, j+1)
/// diagonal; counter-clockwise seen from the front when u runs x-wards (or up a
/// wall facing -x) and y runs y-wards.
fn sweep(profile: &[DVec3], length: f64, spacing: f64, shape: impl Fn(usize, DVec3) -> DVec3) -> Mesh {
    let nj = segments(length, spacing);
    let nu = profile.len();
    let mut v = Vec::with_capacity(nu * (nj + 1));
    for j in 0..=nj {
        let y = length * j as f64 / nj as f64;
        for (u, p) in profile.iter().enumerate() {
            v.push(shape(u, DVec3::new(p.x, y, p.z)));
        }
    }
    let mut t = Vec::with_capacity(2 * (nu - 1) * nj);
    let w = nu as u32;
    for j in 0..nj as u32 {
        for u in 0..(nu - 1) as u32 {
            let k = j * w + u;
            t.push([k, k + 1, k + w + 1]);
            t.push([k, k + w + 1, k + w]);
        }
    }
    Mesh::new(v, t)
}

/// Points from `a` to `b` in `n` equal steps, without `a` (with `b`).
fn run(out: &mut Vec<DVec3>, a: DVec3, b: DVec3, n: usize) {
    for i in 1..=n {
        out.push(a.lerp(b, i as f64 / n as f64));
    }
}

/// The channel surface (see [`ChannelOptions`]), y from 0 to `length`, the top of the
/// wall at z = 0 and x = 0 its middle.
///
/// # Examples
/// ```
/// use quarry_core::demo::{ChannelOptions, channel};
/// let m = channel(&ChannelOptions::default());
/// assert!(m.sanity_check().is_empty());
/// assert_eq!(m.triangles.len(), 2 * 20 * (8 + 10 + 3 + 10 + 8));
/// ```
pub fn channel(o: &ChannelOptions) -> Mesh {
    let s = o.spacing;
    let (h, half) = (o.depth, o.wall * 0.5);
    let (nf, nw, nt) = (segments(o.pit_width, s), segments(h, s), segments(o.wall, s));
    let x0 = -half - o.pit_width;
    let mut p = vec![DVec3::new(x0, 0.0, -h)];
    run(&mut p, DVec3::new(x0, 0.0, -h), DVec3::new(-half, 0.0, -h), nf);
    let wall_a = p.len()..p.len() + nw - 1;
    run(&mut p, DVec3::new(-half, 0.0, -h), DVec3::new(-half, 0.0, 0.0), nw);
    run(&mut p, DVec3::new(-half, 0.0, 0.0), DVec3::new(half, 0.0, 0.0), nt);
    let wall_b = p.len()..p.len() + nw - 1;
    run(&mut p, DVec3::new(half, 0.0, 0.0), DVec3::new(half, 0.0, -h), nw);
    run(&mut p, DVec3::new(half, 0.0, -h), DVec3::new(half + o.pit_width, 0.0, -h), nf);
    let centre = (o.length * 0.5, -h * 0.5);
    let thin = (o.wall - o.gap) * 0.5;
    sweep(&p, o.length, s, |u, q| {
        let side = if wall_a.contains(&u) {
            1.0
        } else if wall_b.contains(&u) {
            -1.0
        } else {
            return q;
        };
        let r2 = ((q.y - centre.0).powi(2) + (q.z - centre.1).powi(2)) / (o.patch_radius * o.patch_radius);
        let bulge = if r2 < 1.0 { thin * (1.0 - r2) * (1.0 - r2) } else { 0.0 };
        DVec3::new(q.x + side * bulge, q.y, q.z)
    })
}

/// The ridge surface (see [`RidgeOptions`]): crest along x = 0 at z = `height`,
/// plains at z = 0, y from 0 to `length`.
///
/// # Examples
/// ```
/// use quarry_core::demo::{RidgeOptions, ridge};
/// let m = ridge(&RidgeOptions::default());
/// assert!(m.sanity_check().is_empty());
/// assert_eq!(m.vertices.iter().filter(|v| v.z == 20.0).count(), 21);
/// ```
pub fn ridge(o: &RidgeOptions) -> Mesh {
    let s = o.spacing;
    let n = segments(o.half_width + o.plain, s);
    let reach = o.half_width + o.plain;
    let profile: Vec<DVec3> = (0..=2 * n)
        .map(|i| {
            let x = -reach + reach * i as f64 / n as f64;
            let z = o.height * (1.0 - x.abs() / o.half_width).max(0.0);
            DVec3::new(x, 0.0, z)
        })
        .collect();
    sweep(&profile, o.length, s, |_, q| q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Adjacency;

    #[test]
    fn channel_faces_the_pits_and_thins_to_the_gap() {
        let o = ChannelOptions::default();
        let m = channel(&o);
        let adj = Adjacency::new(&m);
        assert_eq!(adj.non_manifold_edges, 0);
        // Open along its four sides only: 2 * 20 along y, 2 * 39 across.
        assert_eq!(adj.border_edges, 2 * 20 + 2 * 39);
        // Floors look up, wall A looks at pit A (-x), wall B at pit B (+x).
        for t in 0..m.triangles.len() {
            let [a, b, c] = m.corners(t);
            let g = (a + b + c) / 3.0;
            let n = m.normal(t);
            if g.z < -9.99 || g.z > -0.01 && g.x.abs() < 1.5 {
                assert!(n.z > 0.99, "floor or top {t}: {n}");
            } else if g.x < 0.0 {
                assert!(n.x < -0.5, "wall A {t}: {n}");
            } else {
                assert!(n.x > 0.5, "wall B {t}: {n}");
            }
        }
        // The two wall vertices at the patch centre are `gap` apart.
        let c: Vec<DVec3> = m.vertices.iter().copied().filter(|v| v.y == 10.0 && v.z == -5.0).collect();
        assert_eq!(c.len(), 2);
        assert!((c[0].distance(c[1]) - o.gap).abs() < 1e-12);
    }

    #[test]
    fn ridge_is_a_knife_edge() {
        let m = ridge(&RidgeOptions::default());
        assert!(m.normal(0).z > 0.99, "plain looks up");
        // Steepest faces: the flanks at 1 in 10.
        let steep = (0..m.triangles.len()).map(|t| m.normal(t).z).fold(1.0, f64::min);
        assert!((steep - 1.0 / 101f64.sqrt()).abs() < 1e-12, "{steep}");
    }
}
