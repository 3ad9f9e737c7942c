use super::units::hull_padding;
use super::{Brush, BrushSource, Entity, Side, Surface};
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;

/// Thickness of the hull's slabs, in map units.
pub const HULL_THICKNESS: f64 = 16.0;

/// Clear height a spot needs above it to hold a player (map units; a player is 56).
const HEADROOM: f64 = 128.0;

/// What [`seal`] adds to a level.
#[derive(Clone, Debug, Default)]
pub struct Sealed {
    /// Six structural slabs.
    pub brushes: Vec<Brush>,
    /// `info_player_start` and lights.
    pub entities: Vec<Entity>,
    /// Worldspawn keys (lighting).
    pub worldspawn: Vec<(String, String)>,
}

/// An axis-aligned box brush; `surfaces` in the order -x, +x, -y, +y, -z, +z.
pub fn box_brush(lo: DVec3, hi: DVec3, surfaces: [Surface; 6], detail: bool) -> Brush {
    // For outward normal N pick tangents u, v with u x v = N; the points
    // p0 = c, p1 = c + v, p2 = c + u give (p2-p0) x (p1-p0) = N.
    let d = hi - lo;
    let (x, y, z) = (DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z);
    let faces: [(DVec3, DVec3, DVec3); 6] = [
        (lo, z, y),   // -x: z x y = -x
        (hi, -y, -z), // +x: (-y) x (-z) = +x
        (lo, x, z),   // -y: x x z = -y
        (hi, -z, -x), // +y: (-z) x (-x) = +y
        (lo, y, x),   // -z: y x x = -z
        (hi, -x, -y), // +z: (-x) x (-y) = +z
    ];
    let sides = faces
        .iter()
        .zip(surfaces)
        .map(|(&(c, u, v), surface)| Side { points: [c, c + v, c + u], surface })
        .collect();
    Brush { sides, detail, source: BrushSource::Hull }
}

/// Seal a level: six structural slabs around the surface (map units, visible side
/// in front), the player start on open floor with headroom, and lights.
/// Over an open pit the slabs' inner faces are sky; around underground workings
/// they are caulk.
pub fn seal(mesh: &Mesh, depth: f64, intrude: bool) -> Sealed {
    let bounds = mesh.bounds();
    let (pad, top) = hull_padding(bounds.size(), depth, intrude);
    let margin = DVec3::splat(HULL_THICKNESS);
    let lo = (bounds.min - pad - margin).floor();
    let hi = (bounds.max + top + margin).ceil();
    let t = HULL_THICKNESS;
    let inner = if intrude { Surface::Sky } else { Surface::Hidden };
    let h = Surface::Hidden;
    let slab = |a: DVec3, b: DVec3, inner_side: usize| {
        let mut s = [h; 6];
        s[inner_side] = inner;
        box_brush(a, b, s, false)
    };
    let brushes = vec![
        slab(DVec3::new(lo.x - t, lo.y - t, lo.z - t), DVec3::new(lo.x, hi.y + t, hi.z + t), 1),
        slab(DVec3::new(hi.x, lo.y - t, lo.z - t), DVec3::new(hi.x + t, hi.y + t, hi.z + t), 0),
        slab(DVec3::new(lo.x, lo.y - t, lo.z - t), DVec3::new(hi.x, lo.y, hi.z + t), 3),
        slab(DVec3::new(lo.x, hi.y, lo.z - t), DVec3::new(hi.x, hi.y + t, hi.z + t), 2),
        slab(DVec3::new(lo.x, lo.y, lo.z - t), DVec3::new(hi.x, hi.y, lo.z), 5),
        slab(DVec3::new(lo.x, lo.y, hi.z), DVec3::new(hi.x, hi.y, hi.z + t), 4),
    ];
    let mut spots = standing_spots(mesh, &bounds);
    if spots.is_empty() {
        // No open floor (steep faces only, or a surface seen from below): start in the
        // open in front of the face nearest the middle; the player falls to a floor.
        spots.extend(open_spot(mesh, &bounds).map(|p| (p, f64::INFINITY)));
    }
    let mut entities = Vec::new();
    let fmt = |p: DVec3| format!("{} {} {}", p.x.round(), p.y.round(), p.z.round());
    // Under the lowest roof a player's box fits in (a drift, not the bottom of a shaft
    // the player cannot climb out of); in the open (a pit: no roof anywhere), the spot
    // nearest the middle; where no roofed spot fits, the first.
    let fitting = spots.iter().enumerate().filter(|(_, s)| !s.1.is_nan());
    let start =
        fitting.min_by(|a, b| a.1.1.total_cmp(&b.1.1).then(a.0.cmp(&b.0))).or(spots.first().map(|s| (0, s)));
    if let Some((_, &(first, _))) = start {
        entities.push(Entity {
            classname: "info_player_start".into(),
            // Never under the hull's floor plus a player's feet (the open spot in front of a
            // face seen from below can be under it: bspc then finds no entity in its air).
            keys: vec![
                ("origin".into(), fmt(DVec3::new(first.x, first.y, (first.z + 32.0).max(lo.z + 32.0)))),
                ("angle".into(), "0".into()),
            ],
        });
    }
    for &(p, _) in &spots {
        entities.push(Entity {
            classname: "light".into(),
            // Under the hull's top: a light outside the hull is a leak to q3map2.
            keys: vec![
                ("origin".into(), fmt(DVec3::new(p.x, p.y, (p.z + 96.0).min(hi.z - 8.0).max(p.z + 8.0)))),
                ("light".into(), "600".into()),
            ],
        });
    }
    let worldspawn = vec![("_ambient".to_string(), if intrude { "16" } else { "32" }.to_string())];
    Sealed { brushes, entities, worldspawn }
}

/// Open floor spots: centroids of walkable triangles (normal within ~45 degrees of
/// up) with [`HEADROOM`] of clear space above, one per cell of a 3 x 3 plan grid,
/// the cell nearest the middle first, each with the height of the roof over it
/// (infinity under the sky; NaN under a roof where a player's box does not fit).
fn standing_spots(mesh: &Mesh, bounds: &Aabb) -> Vec<(DVec3, f64)> {
    const CELLS: usize = 3;
    const TRIES: usize = 4;
    let size = bounds.size();
    let cell_of = |p: DVec3| {
        let fx = ((p.x - bounds.min.x) / size.x.max(1e-9) * CELLS as f64) as usize;
        let fy = ((p.y - bounds.min.y) / size.y.max(1e-9) * CELLS as f64) as usize;
        fx.min(CELLS - 1) + CELLS * fy.min(CELLS - 1)
    };
    let mut buckets: Vec<Vec<(f64, usize)>> = vec![Vec::new(); CELLS * CELLS];
    for t in 0..mesh.triangles.len() {
        if mesh.normal(t).z < 0.7 {
            continue;
        }
        let [a, b, c] = mesh.corners(t);
        let g = (a + b + c) / 3.0;
        let cell = cell_of(g);
        let (cx, cy) = (cell % CELLS, cell / CELLS);
        let centre = DVec3::new(
            bounds.min.x + (cx as f64 + 0.5) * size.x / CELLS as f64,
            bounds.min.y + (cy as f64 + 0.5) * size.y / CELLS as f64,
            0.0,
        );
        let d = (g - centre).truncate().length_squared();
        buckets[cell].push((d, t));
    }
    // Middle cell first, then the others in order.
    let middle = CELLS / 2 + CELLS * (CELLS / 2);
    let order = std::iter::once(middle).chain((0..CELLS * CELLS).filter(|&c| c != middle));
    let boxes: Vec<Aabb> = (0..mesh.triangles.len()).map(|t| Aabb::from_points(&mesh.corners(t))).collect();
    let mut spots = Vec::new();
    for cell in order {
        let b = &mut buckets[cell];
        b.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for &(_, t) in b.iter().take(TRIES) {
            let [p, q, r] = mesh.corners(t);
            let g = (p + q + r) / 3.0;
            let roof = roof_above(mesh, &boxes, t, g, f64::INFINITY);
            if roof >= HEADROOM {
                // Under a roof the start must fit the player's box too (below).
                let fits = roof.is_infinite() || box_fits(mesh, &boxes, g);
                spots.push((g, if fits { roof } else { f64::NAN }));
                break;
            }
        }
    }
    spots
}

/// A point [`HEADROOM`] / 2 in front of (on the visible side of) the face nearest the
/// plan middle whose front is clear for [`HEADROOM`].
fn open_spot(mesh: &Mesh, bounds: &Aabb) -> Option<DVec3> {
    let middle = bounds.center().truncate();
    let mut order: Vec<(f64, usize)> = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (((a + b + c) / 3.0).truncate().distance_squared(middle), t)
        })
        .collect();
    order.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    order.iter().take(64).find_map(|&(_, t)| {
        let [a, b, c] = mesh.corners(t);
        let (g, n) = ((a + b + c) / 3.0, mesh.normal(t));
        let clear = (0..mesh.triangles.len())
            .filter(|&u| u != t)
            .all(|u| ray_hits(mesh.corners(u), g, n).is_none_or(|d| d > HEADROOM));
        (clear && n.is_finite()).then(|| g + n * (HEADROOM / 2.0))
    })
}

/// How far along `dir` from `from` the ray meets the triangle, if it does.
fn ray_hits([a, b, c]: [DVec3; 3], from: DVec3, dir: DVec3) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = from - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = dir.dot(q) / det;
    let d = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && d > 1e-9).then_some(d)
}

/// How far above `from` the first triangle other than `own` is, looking no higher
/// than `top` (infinity when none is below it: open sky, or a roof past `top`).
fn roof_above(mesh: &Mesh, boxes: &[Aabb], own: usize, from: DVec3, top: f64) -> f64 {
    let mut roof = f64::INFINITY;
    heights_at(mesh, boxes, from, from.z, top, |t, z| {
        if t != own && z > from.z + 1e-6 && z < top {
            roof = roof.min(z - from.z);
        }
    });
    roof
}

/// Whether a player's box (32 units square, [`HEADROOM`] tall) stood at `spot` on a
/// floor fits: over each corner a floor within a step below the spot and the headroom
/// clear above it (a spot by a wall or at a drift's end has a corner out of the
/// tunnel, over no floor of its own).
fn box_fits(mesh: &Mesh, boxes: &[Aabb], spot: DVec3) -> bool {
    const HALF: f64 = 16.0;
    const STEP: f64 = 18.0;
    [(-HALF, -HALF), (HALF, -HALF), (-HALF, HALF), (HALF, HALF)].iter().all(|&(dx, dy)| {
        let c = spot + DVec3::new(dx, dy, 0.0);
        let (mut floor, mut roof) = (f64::NEG_INFINITY, f64::INFINITY);
        heights_at(mesh, boxes, c, spot.z - STEP, spot.z + HEADROOM, |_, z| {
            if z <= spot.z + STEP * 0.5 {
                floor = floor.max(z);
            } else {
                roof = roof.min(z);
            }
        });
        floor >= spot.z - STEP && roof - floor.max(spot.z) >= HEADROOM
    })
}

/// Call `f(triangle, z)` for every triangle the vertical line through `at` crosses
/// between heights `lo` and `hi` (by the triangles' boxes, then exactly in plan).
fn heights_at(mesh: &Mesh, boxes: &[Aabb], at: DVec3, lo: f64, hi: f64, mut f: impl FnMut(usize, f64)) {
    for (t, b) in boxes.iter().enumerate() {
        if at.x < b.min.x
            || at.x > b.max.x
            || at.y < b.min.y
            || at.y > b.max.y
            || b.max.z < lo
            || b.min.z > hi
        {
            continue;
        }
        let [a, bb, c] = mesh.corners(t);
        // Barycentric test in plan view, then the height at that point.
        let (v0, v1, v2) = ((bb - a).truncate(), (c - a).truncate(), (at - a).truncate());
        let den = v0.perp_dot(v1);
        if den.abs() < 1e-12 {
            continue;
        }
        let s = v2.perp_dot(v1) / den;
        let u = v0.perp_dot(v2) / den;
        if s < 0.0 || u < 0.0 || s + u > 1.0 {
            continue;
        }
        f(t, a.z + s * (bb.z - a.z) + u * (c.z - a.z));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Plane;
    use crate::solid::sanity::check_brush;

    #[test]
    fn box_brush_planes_point_out() {
        let b =
            box_brush(DVec3::new(-1.0, -2.0, -3.0), DVec3::new(4.0, 5.0, 6.0), [Surface::Hidden; 6], false);
        let want = [-DVec3::X, DVec3::X, -DVec3::Y, DVec3::Y, -DVec3::Z, DVec3::Z];
        let dist = [1.0, 4.0, 2.0, 5.0, 3.0, 6.0];
        for ((s, w), d) in b.sides.iter().zip(want).zip(dist) {
            let p = Plane::from_map_points(&s.points).unwrap();
            assert!((p.normal - w).length() < 1e-12, "{:?} vs {w}", p.normal);
            assert!((p.dist - d).abs() < 1e-12);
        }
        assert!(check_brush(&b).is_empty());
    }
}
