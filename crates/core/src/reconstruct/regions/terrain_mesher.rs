//! The 2.5D mesher for the regions: the canonical plan-view Delaunay triangulation,
//! each face's empty circle as its witness, and the cloud's convex hull as the
//! boundary a leaf's mesh may end on.

use super::{Ball, Meshed, Mesher, Space};
use crate::geom::DVec3;
use crate::reconstruct::ReconstructError;
use crate::reconstruct::delaunay2::plan_delaunay;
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

    fn mesh(&self, points: &[DVec3], boundary: &[[u32; 2]]) -> Result<Meshed, ReconstructError> {
        let dt = plan_delaunay(points)?;
        // Only triangles with two corners on the cloud's hull can have a hull edge.
        let mut on_hull = vec![false; points.len()];
        for e in boundary {
            on_hull[e[0] as usize] = true;
        }
        let witnesses = dt
            .triangles
            .iter()
            .map(|t| {
                let hull_corners = t.iter().filter(|&&v| on_hull[v as usize]).count();
                witness(points, *t, if hull_corners >= 2 { boundary } else { &[] })
            })
            .collect();
        Ok(Meshed { triangles: dt.triangles, witnesses, boundary: dt.hull, dropped: dt.dropped })
    }
}

fn coord(p: DVec3) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

/// The disc that must be empty for triangle `t` to be Delaunay in the whole cloud.
///
/// Usually its circumcircle. When an edge `ab` lies on the cloud's convex hull and the
/// angle opposite it is obtuse, the circle's centre is outside the hull and only the
/// thin cap on the inner side of `ab` can hold points of the cloud (all of them lie
/// inside the hull): the witness is then the small disc around that cap. This keeps
/// nearly flat triangles along a straight survey edge (huge circles) local.
fn witness(points: &[DVec3], t: [u32; 3], boundary: &[[u32; 2]]) -> Ball {
    let [a, b, c] = t.map(|i| points[i as usize]);
    // Twice the signed area, exact in sign and accurate in value.
    let d = 2.0 * orient2d(coord(a), coord(b), coord(c));
    let (bx, by) = (b.x - a.x, b.y - a.y);
    let (cx, cy) = (c.x - a.x, c.y - a.y);
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let (ux, uy) = ((cy * b2 - by * c2) / d, (bx * c2 - cx * b2) / d);
    let circle = Ball { centre: DVec3::new(a.x + ux, a.y + uy, 0.0), radius: (ux * ux + uy * uy).sqrt() };
    for k in 0..3 {
        let (i, j, o) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        if boundary.binary_search(&[i, j]).is_err() {
            continue;
        }
        let (p, q, r) = (points[i as usize], points[j as usize], points[o as usize]);
        let obtuse = (p.x - r.x) * (q.x - r.x) + (p.y - r.y) * (q.y - r.y) < 0.0;
        if !obtuse {
            continue;
        }
        let (ex, ey) = (q.x - p.x, q.y - p.y);
        let len = (ex * ex + ey * ey).sqrt();
        let half = 0.5 * len;
        let rad = circle.radius;
        // Height of the cap on the inner side of pq, in a form without cancellation.
        let h = half * half / (rad + (rad * rad - half * half).max(0.0).sqrt());
        let (nx, ny) = (-ey / len, ex / len);
        let centre = DVec3::new(0.5 * (p.x + q.x) + nx * 0.5 * h, 0.5 * (p.y + q.y) + ny * 0.5 * h, 0.0);
        let radius = (half * half + 0.25 * h * h).sqrt();
        if radius < circle.radius {
            return Ball { centre, radius };
        }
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
        if let Some(p) = points.iter().copied().max_by(|a, b| f(*a).total_cmp(&f(*b)))
            && octagon.last() != Some(&p)
            && octagon.first() != Some(&p)
        {
            octagon.push(p);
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
        }
    }

    #[test]
    fn a_flat_hull_triangle_gets_a_small_witness() {
        // Three points almost on one line along the bottom of the cloud.
        let pts = vec![DVec3::new(0.0, 0.0, 0.0), DVec3::new(10.0, 0.0, 0.0), DVec3::new(5.0, 0.001, 0.0)];
        let plain = witness(&pts, [0, 1, 2], &[]);
        assert!(plain.radius > 1e4, "{plain:?}");
        let capped = witness(&pts, [0, 1, 2], &[[0, 1]]);
        assert!(capped.radius < 5.01 && capped.radius >= 5.0, "{capped:?}");
        assert!((capped.centre.x - 5.0).abs() < 1e-9 && capped.centre.y > 0.0 && capped.centre.y < 0.001);
        // An acute triangle keeps its circumcircle.
        let pts = vec![DVec3::new(0.0, 0.0, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::new(1.0, 1.5, 0.0)];
        let w = witness(&pts, [0, 1, 2], &[[0, 1]]);
        for p in &pts {
            assert!((p.truncate().distance(w.centre.truncate()) - w.radius).abs() < 1e-12);
        }
    }
}
