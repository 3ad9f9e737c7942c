//! The 2.5D mesher for the regions: the canonical plan-view Delaunay triangulation,
//! each face's empty circle as its witness, and the cloud's convex hull as the
//! boundary a leaf's mesh may end on.

use super::{Frame, Meshed, Mesher, Space, Witness};
use crate::geom::Aabb;
use crate::geom::DVec3;
use crate::reconstruct::ReconstructError;
use crate::reconstruct::delaunay2::plan_delaunay;
use rayon::prelude::*;
use robust::{Coord, orient2d};

/// [`super::super::terrain`]'s triangulation as a region [`Mesher`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TerrainMesher;

impl Mesher for TerrainMesher {
    fn space(&self) -> Space {
        Space::Plan
    }

    fn boundary(&self, points: &[DVec3]) -> Vec<[u32; 2]> {
        plan_hull(points)
    }

    fn mesh(
        &self,
        points: &[DVec3],
        _boundary: &[[u32; 2]],
        frame: &Frame,
    ) -> Result<Meshed, ReconstructError> {
        let dt = plan_delaunay(points)?;
        let hull = Hull::new(frame_ring(frame));
        let witnesses = dt.triangles.iter().map(|t| witness(points, *t, &hull)).collect();
        Ok(Meshed { triangles: dt.triangles, witnesses, boundary: dt.hull, dropped: dt.dropped })
    }
}

/// The cloud's hull as a ring, with a coarse grid of the cells that lie wholly inside
/// it (most circle centres are found there in one look-up).
struct Hull {
    ring: Vec<DVec3>,
    origin: DVec3,
    cell: f64,
    side: usize,
    inside: Vec<bool>,
}

impl Hull {
    const SIDE: usize = 64;

    fn new(ring: Vec<DVec3>) -> Hull {
        let b = Aabb::from_points(&ring);
        let cell = b.size().x.max(b.size().y) / Self::SIDE as f64;
        let mut h = Hull { ring, origin: b.min, cell, side: Self::SIDE, inside: Vec::new() };
        if h.ring.len() >= 3 && cell > 0.0 {
            let n = h.side;
            // The ring's span along each grid line y = origin.y + j * cell (convex: one
            // interval), shrunk by a margin far above rounding.
            let eps = 1e-9 * cell * n as f64;
            let spans: Vec<(f64, f64)> = (0..=n)
                .map(|j| {
                    let y = h.origin.y + j as f64 * cell;
                    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                    for k in 0..h.ring.len() {
                        let (p, q) = (h.ring[k], h.ring[(k + 1) % h.ring.len()]);
                        if (p.y - y) * (q.y - y) <= 0.0 && p.y != q.y {
                            let x = p.x + (y - p.y) / (q.y - p.y) * (q.x - p.x);
                            lo = lo.min(x);
                            hi = hi.max(x);
                        }
                    }
                    (lo + eps, hi - eps)
                })
                .collect();
            let mut inside = vec![false; n * n];
            for j in 0..n {
                for i in 0..n {
                    let (x0, x1) = (h.origin.x + i as f64 * cell, h.origin.x + (i + 1) as f64 * cell);
                    inside[j * n + i] = [spans[j], spans[j + 1]].iter().all(|s| s.0 < x0 && x1 < s.1);
                }
            }
            h.inside = inside;
        }
        h
    }

    /// Whether `q` lies inside the ring, cheaply for most points.
    fn contains(&self, q: DVec3) -> bool {
        if !self.inside.is_empty() {
            let (i, j) = ((q.x - self.origin.x) / self.cell, (q.y - self.origin.y) / self.cell);
            if i >= 0.0 && j >= 0.0 && (i as usize) < self.side && (j as usize) < self.side {
                if self.inside[j as usize * self.side + i as usize] {
                    return true;
                }
            } else {
                // Outside the ring's box.
                return false;
            }
        }
        inside_ring(&self.ring, q)
    }

    /// The ring edge that the ray from the ring's first corner through `q` leaves by.
    fn facing(&self, q: DVec3) -> usize {
        let r = &self.ring;
        let (n, o) = (r.len(), r[0]);
        let (mut lo, mut hi) = (1, n - 1);
        if cross(o, r[1], q) < 0.0 {
            return 0;
        }
        if cross(o, r[n - 1], q) > 0.0 {
            return n - 1;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if cross(o, r[mid], q) >= 0.0 { lo = mid } else { hi = mid }
        }
        lo
    }
}

/// The frame's boundary as a closed ring of positions (counter-clockwise), or empty
/// when the edges do not close into one ring (then no witness is made smaller).
fn frame_ring(frame: &Frame) -> Vec<DVec3> {
    let Some(first) = frame.boundary.first() else { return Vec::new() };
    let at = |i: u32| frame.corners.binary_search_by_key(&i, |c| c.0).ok().map(|k| frame.corners[k].1);
    let mut out = Vec::with_capacity(frame.boundary.len());
    let mut v = first[0];
    loop {
        let Some(p) = at(v) else { return Vec::new() };
        out.push(p);
        let Ok(k) = frame.boundary.binary_search_by(|e| e[0].cmp(&v)) else { return Vec::new() };
        v = frame.boundary[k][1];
        if v == first[0] {
            break;
        }
        if out.len() > frame.boundary.len() {
            return Vec::new();
        }
    }
    if out.len() == frame.boundary.len() && out.len() >= 3 { out } else { Vec::new() }
}

fn coord(p: DVec3) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

fn cross(o: DVec3, a: DVec3, b: DVec3) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Whether `q` lies inside the convex counter-clockwise `ring` (floating point; near
/// the border either answer is safe for [`witness`]).
fn inside_ring(ring: &[DVec3], q: DVec3) -> bool {
    let n = ring.len();
    let o = ring[0];
    if cross(o, ring[1], q) < 0.0 || cross(o, ring[n - 1], q) > 0.0 {
        return false;
    }
    // The wedge o, ring[i], ring[i + 1] that holds q.
    let (mut lo, mut hi) = (1, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if cross(o, ring[mid], q) >= 0.0 { lo = mid } else { hi = mid }
    }
    cross(ring[lo], ring[hi], q) >= 0.0
}

/// The disc that must be empty of other points for triangle `t` to be Delaunay in the
/// whole cloud; `hull`: the cloud's convex hull as a ring (or empty).
///
/// Usually its circumcircle. But every point of the cloud lies inside the hull, so
/// only the part of the circle inside the hull matters. When the circle's centre is
/// outside the hull, the line of a hull edge separates it, and the part inside lies in
/// the cap that line cuts off: the witness is the small disc around that cap (for the
/// edge that cuts deepest). This keeps the huge circles of the flat triangles along a
/// straight survey edge local.
fn witness(points: &[DVec3], t: [u32; 3], hull: &Hull) -> Witness {
    let [a, b, c] = t.map(|i| points[i as usize]);
    // Twice the signed area, exact in sign and accurate in value.
    let d = 2.0 * orient2d(coord(a), coord(b), coord(c));
    let (bx, by) = (b.x - a.x, b.y - a.y);
    let (cx, cy) = (c.x - a.x, c.y - a.y);
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let (ux, uy) = ((cy * b2 - by * c2) / d, (bx * c2 - cx * b2) / d);
    let r = (ux * ux + uy * uy).sqrt();
    let centre = DVec3::new(a.x + ux, a.y + uy, 0.0);
    let circle = Witness::ball(centre, r);
    let ring = &hull.ring;
    if ring.len() < 3 || !r.is_finite() || hull.contains(centre) {
        return circle;
    }
    // Of the hull edges facing the triangle, the one whose line leaves the centre
    // farthest outside (any hull edge gives a valid cap; these give small ones).
    let n = ring.len();
    let g = (a + b + c) / 3.0;
    let mut candidates = Vec::with_capacity(6);
    for q in [g, centre] {
        let f = hull.facing(q);
        candidates.extend([(f + n - 1) % n, f, (f + 1) % n]);
    }
    candidates.sort_unstable();
    candidates.dedup();
    let mut best: Option<(f64, DVec3, f64, f64)> = None;
    for k in candidates {
        let (p, q) = (ring[k], ring[(k + 1) % n]);
        let (ex, ey) = (q.x - p.x, q.y - p.y);
        let len = (ex * ex + ey * ey).sqrt();
        if len == 0.0 {
            continue;
        }
        let (dx, dy) = (ex / len, ey / len);
        let outside = (centre.x - p.x) * dy - (centre.y - p.y) * dx;
        if best.is_none_or(|b| outside > b.0) {
            best = Some((outside, p, dx, dy));
        }
    }
    let Some((outside, p, dx, dy)) = best else { return circle };
    if outside.is_nan() || outside <= 0.0 || outside >= r {
        // A centre not outside any edge line, or a circle wholly outside one (it can
        // hold no point: any small ball will do, but keep the circle to stay simple).
        return circle;
    }
    // The line meets the circle around the centre's foot on it.
    let along = (centre.x - p.x) * dx + (centre.y - p.y) * dy;
    let foot = DVec3::new(p.x + along * dx, p.y + along * dy, 0.0);
    let h = r - outside;
    let half = (h * (r + outside)).sqrt();
    // Inside normal (the hull is on the edge's left).
    let (nx, ny) = (-dy, dx);
    // The cap lies in the rectangle along the chord, h deep: around it either a disc
    // or the rectangle's box, whichever is smaller.
    let ball_r = (half * half + 0.25 * h * h).sqrt();
    let mut rect = Aabb::EMPTY;
    for (s_, d_) in [(-half, 0.0), (half, 0.0), (-half, h), (half, h)] {
        rect.extend(DVec3::new(foot.x + s_ * dx + d_ * nx, foot.y + s_ * dy + d_ * ny, 0.0));
    }
    let size = rect.size();
    if size.x * size.y < std::f64::consts::PI * ball_r * ball_r && size.x.max(size.y) < 2.0 * r {
        return Witness::Box(rect);
    }
    if ball_r < r {
        return Witness::ball(DVec3::new(foot.x + 0.5 * h * nx, foot.y + 0.5 * h * ny, 0.0), ball_r);
    }
    circle
}

/// The convex hull of the points in plan view as directed edges with the inside on
/// their left (counter-clockwise), every point on it included (collinear ones too);
/// of points sharing a plan position, the lowest index. The same edges as
/// [`plan_delaunay`]'s hull, found without triangulating.
pub fn plan_hull(points: &[DVec3]) -> Vec<[u32; 2]> {
    // Akl-Toussaint: points strictly inside the octagon of extreme points are not on
    // the hull.
    let extremes: [fn(DVec3) -> f64; 8] =
        [|p| -p.y, |p| p.x - p.y, |p| p.x, |p| p.x + p.y, |p| p.y, |p| p.y - p.x, |p| -p.x, |p| -p.x - p.y];
    let mut octagon: Vec<DVec3> = Vec::with_capacity(8);
    for f in extremes {
        // The last point of largest value (ties by index: the same on any thread count).
        let best = (0..points.len())
            .into_par_iter()
            .map(|i| (f(points[i]), i))
            .reduce_with(|a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 > a.1) { b } else { a });
        if let Some((_, i)) = best {
            let p = points[i];
            if octagon.last() != Some(&p) && octagon.first() != Some(&p) {
                octagon.push(p);
            }
        }
    }
    // Plain floating point with a margin far above its rounding error: a point is
    // thrown out only when it is certainly inside (keeping a few more is harmless).
    let strictly_inside = |p: DVec3| -> bool {
        octagon.len() >= 3
            && (0..octagon.len()).all(|k| {
                let (a, b) = (octagon[k], octagon[(k + 1) % octagon.len()]);
                let (ux, uy, vx, vy) = (b.x - a.x, b.y - a.y, p.x - a.x, p.y - a.y);
                let det = ux * vy - uy * vx;
                det > 1e-9 * (ux.abs() + uy.abs()) * (vx.abs() + vy.abs())
            })
    };
    let mut cand: Vec<u32> =
        (0..points.len() as u32).filter(|&i| !strictly_inside(points[i as usize])).collect();
    let key = |i: u32| (points[i as usize].x + 0.0, points[i as usize].y + 0.0);
    cand.sort_unstable_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(a.cmp(&b))
    });
    cand.dedup_by(|b, a| key(*a) == key(*b));
    if cand.len() < 2 {
        return Vec::new();
    }
    // Andrew's monotone chain, keeping collinear points (pop on right turns only).
    let turn = |a: u32, b: u32, c: u32| {
        orient2d(coord(points[a as usize]), coord(points[b as usize]), coord(points[c as usize]))
    };
    let mut chain: Vec<u32> = Vec::with_capacity(cand.len() + 1);
    for pass in [false, true] {
        let start = chain.len();
        let iter: Box<dyn Iterator<Item = &u32>> =
            if pass { Box::new(cand.iter().rev()) } else { Box::new(cand.iter()) };
        for &p in iter {
            while chain.len() >= start + 2 && turn(chain[chain.len() - 2], chain[chain.len() - 1], p) < 0.0 {
                chain.pop();
            }
            chain.push(p);
        }
        chain.pop();
    }
    (0..chain.len()).map(|k| [chain[k], chain[(k + 1) % chain.len()]]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut e: Vec<[u32; 2]>) -> Vec<[u32; 2]> {
        e.sort_unstable();
        e
    }

    #[test]
    fn the_hull_is_the_triangulations_hull() {
        // A jittered field, a grid with collinear sides, and repeated plan positions.
        let mut state = 7u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let field: Vec<DVec3> = (0..500).map(|_| DVec3::new(rnd() * 10.0, rnd() * 7.0, rnd())).collect();
        let mut grid: Vec<DVec3> =
            (0..100).map(|i| DVec3::new((i % 10) as f64, (i / 10) as f64, 0.0)).collect();
        grid.push(DVec3::new(0.0, 5.0, 1.0));
        grid.insert(0, DVec3::new(9.0, 9.0, 2.0));
        for pts in [field, grid] {
            let dt = plan_delaunay(&pts).unwrap();
            assert_eq!(sorted(plan_hull(&pts)), sorted(dt.hull.clone()));
            // The grid look-up agrees with the exact walk.
            let hull = Hull::new(frame_ring(&Frame::of(Space::Plan, &pts, dt.hull)));
            assert!(hull.inside.iter().filter(|&&i| i).count() > 2000, "the grid finds the inside");
            for _ in 0..2000 {
                let q = DVec3::new(rnd() * 12.0 - 1.0, rnd() * 12.0 - 1.0, 0.0);
                assert_eq!(hull.contains(q), inside_ring(&hull.ring, q), "{q}");
            }
        }
    }

    fn witness_with(points: &[DVec3], t: [u32; 3], boundary: &[[u32; 2]]) -> Witness {
        let frame = Frame::of(Space::Plan, points, boundary.to_vec());
        witness(points, t, &Hull::new(frame_ring(&frame)))
    }

    #[test]
    fn a_flat_triangle_by_a_straight_edge_gets_a_small_witness() {
        // A cloud whose bottom edge is the line y = 0 from x = 0 to 10; the triangle
        // 4, 5, 6 is almost flat just above it (a huge circle centred far below).
        let pts = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(10.0, 5.0, 0.0),
            DVec3::new(0.0, 5.0, 0.0),
            DVec3::new(4.0, 0.01, 0.0),
            DVec3::new(6.0, 0.01, 0.0),
            DVec3::new(5.0, 0.0101, 0.0),
        ];
        let hull = [[0, 1], [1, 2], [2, 3], [3, 0]];
        let t = [4, 5, 6];
        let Witness::Ball { radius, .. } = witness_with(&pts, t, &[]) else { panic!("a circle") };
        assert!(radius > 1000.0, "{radius}");
        // With the hull known: a thin box along the edge, over the cap above y = 0
        // (the circle of radius 5000 crosses y = 0 at x = 5 -+ 10).
        let Witness::Box(b) = witness_with(&pts, t, &hull) else { panic!("a box") };
        assert!(b.min.y.abs() < 1e-9 && b.max.y < 0.0102 && b.max.y >= 0.0101, "{b:?}");
        assert!((b.min.x + 5.05).abs() < 0.01 && (b.max.x - 15.05).abs() < 0.01, "{b:?}");
        // A triangle whose circle's centre is inside the hull keeps its circle.
        let Witness::Ball { centre, radius } = witness_with(&pts, [0, 1, 2], &hull) else {
            panic!("a circle")
        };
        for p in &pts[..3] {
            assert!((p.truncate().distance(centre.truncate()) - radius).abs() < 1e-12);
        }
        let ring = frame_ring(&Frame::of(Space::Plan, &pts, hull.to_vec()));
        assert!(inside_ring(&ring, DVec3::new(5.0, 2.0, 0.0)));
    }
}
