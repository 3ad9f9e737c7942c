//! The limits of the playable space, for the leak search: the surface's openings (its
//! border loops other than an open surface's outer rim) and, along that rim, a curtain
//! of blocking brushes that are not written to the level. The hull stands a little way
//! off the rim of an open pit, so without the curtain the space under the prisms would
//! always be reachable round the rim (through a slot too narrow for a player). An open
//! surface extruded (`--extrude` on a pit: the prisms above it, the player under it, as
//! under the back of a stope) is the same upside down: the curtain stands over its rim
//! up to the hull's top, and the space over the prisms is the outside.

use super::{Brush, BrushSource, Side, Surface};
use crate::geom::{Aabb, DVec3, Plane};
use crate::mesh::{Adjacency, Mesh, border_loops, is_rim, plan_area};

/// A hole in the surface: a loop of edges with a face on one side only.
#[derive(Clone, Debug, PartialEq)]
pub struct Opening {
    /// Edges round it.
    pub edges: usize,
    /// The faces along it (triangles of the surface as extruded), in loop order.
    pub faces: Vec<u32>,
    /// Mean of its corners (map units).
    pub centre: DVec3,
    /// Box of its corners (map units).
    pub bounds: Aabb,
    /// Its width: twice its area over its perimeter (a slot's width, half a round
    /// hole's diameter; map units).
    pub width: f64,
}

/// What [`limits`] finds.
#[derive(Clone, Debug, Default)]
pub struct Limits {
    /// The openings, largest first.
    pub openings: Vec<Opening>,
    /// Blocking brushes under an open surface's outer rim (over it when extruded; not
    /// part of the level).
    pub curtain: Vec<Brush>,
    /// The outer rim loops in plan view (x, y; map units): the space under the
    /// surface (over it when extruded) lies inside them, that between the curtain and
    /// the hull outside.
    pub rim: Vec<Vec<[f64; 2]>>,
}

/// A brush from outward planes, each side written as three points near `near`.
fn brush_of_planes(planes: &[Plane], near: DVec3) -> Brush {
    let sides = planes
        .iter()
        .map(|p| {
            let c = near - p.normal * p.distance(near);
            let u = p.normal.any_orthonormal_vector();
            let v = p.normal.cross(u);
            // (p2 - p0) x (p1 - p0) = u x v = normal.
            Side { points: [c, c + v * 64.0, c + u * 64.0], surface: Surface::Hidden }
        })
        .collect();
    Brush { sides, detail: true, source: BrushSource::Hull }
}

/// Find the openings of `mesh` (map units, visible side in front) and its outer rim
/// with the curtain along it, `thickness` wide: for an intruded surface under the rim
/// down to `floor` (z), for an extruded one over it up to `ceiling`.
pub fn limits(
    mesh: &Mesh,
    adj: &Adjacency,
    intrude: bool,
    floor: f64,
    ceiling: f64,
    thickness: f64,
) -> Limits {
    let mut out = Limits::default();
    let plan = mesh.bounds();
    for ring in border_loops(mesh, adj) {
        let pos = |v: u32| mesh.vertices[v as usize];
        let rim = if intrude { is_rim(mesh, &ring) } else { extruded_rim(mesh, &ring, &plan) };
        if rim {
            out.rim.push(ring.iter().map(|&(a, _, _)| [pos(a).x, pos(a).y]).collect());
            for &(a, b, _) in &ring {
                // Extruded, the surface is seen from below: it lies right of a -> b.
                let brush = if intrude {
                    curtain(pos(a), pos(b), floor, thickness, false)
                } else {
                    curtain(pos(b), pos(a), ceiling, thickness, true)
                };
                out.curtain.extend(brush);
            }
            continue;
        }
        let corners: Vec<DVec3> = ring.iter().map(|e| pos(e.0)).collect();
        let centre = corners.iter().copied().sum::<DVec3>() / corners.len() as f64;
        let mut faces: Vec<u32> = ring.iter().map(|e| e.2).collect();
        faces.dedup();
        // Newell's vector area and the perimeter.
        let vector_area: DVec3 =
            ring.iter().map(|&(a, b, _)| (pos(a) - centre).cross(pos(b) - centre)).sum::<DVec3>() * 0.5;
        let perimeter: f64 = ring.iter().map(|&(a, b, _)| pos(a).distance(pos(b))).sum();
        let width = if perimeter > 0.0 { 2.0 * vector_area.length() / perimeter } else { 0.0 };
        out.openings.push(Opening {
            edges: ring.len(),
            faces,
            centre,
            bounds: Aabb::from_points(&corners),
            width,
        });
    }
    out.openings.sort_by(|a, b| b.edges.cmp(&a.edges).then(a.faces.cmp(&b.faces)));
    out
}

/// Whether `ring` is the outer rim of an open surface that was extruded (`mesh` turned
/// over, its visible side down): the loop [`is_rim`] calls the rim of the surface as
/// measured (counter-clockwise seen from above, so clockwise here; the repair keeps it
/// open by the same rule) and that spans the whole surface in plan. A hole in a closed
/// surface never spans it.
fn extruded_rim(mesh: &Mesh, ring: &[crate::mesh::BorderEdge], plan: &Aabb) -> bool {
    if plan_area(mesh, ring) >= 0.0 {
        return false;
    }
    let corners: Vec<DVec3> = ring.iter().map(|e| mesh.vertices[e.0 as usize]).collect();
    let b = Aabb::from_points(&corners);
    let slack = 1e-3 * plan.size().truncate().max_element();
    b.min.x <= plan.min.x + slack
        && b.min.y <= plan.min.y + slack
        && b.max.x >= plan.max.x - slack
        && b.max.y >= plan.max.y - slack
}

/// The curtain brush along rim edge `a -> b` (the surface to its left in plan view),
/// from the edge down to `end` (z), or up to it when `up`.
fn curtain(a: DVec3, b: DVec3, end: f64, thickness: f64, up: bool) -> Option<Brush> {
    let plan = (b - a).truncate();
    let len = plan.length();
    if len < 1e-6 {
        return None;
    }
    let dir = (plan / len).extend(0.0);
    let left = DVec3::new(-dir.y, dir.x, 0.0);
    // Past each end by a unit, so neighbours overlap at the corners.
    let reach = 1.0;
    let lift = DVec3::Z * 0.5;
    let mut top = (-left).cross(b - a).normalize_or_zero();
    if top.z < 0.0 {
        top = -top;
    }
    if top.z < 1e-6 {
        return None;
    }
    let planes = [
        Plane { normal: left, dist: left.dot(a) },
        Plane { normal: -left, dist: -left.dot(a) + thickness },
        Plane { normal: -dir, dist: -dir.dot(a) + reach },
        Plane { normal: dir, dist: dir.dot(b) + reach },
        if up {
            Plane { normal: -top, dist: -top.dot(a - lift) }
        } else {
            Plane { normal: top, dist: top.dot(a + lift) }
        },
        if up {
            Plane { normal: DVec3::Z, dist: end + 1.0 }
        } else {
            Plane { normal: -DVec3::Z, dist: -(end - 1.0) }
        },
    ];
    Some(brush_of_planes(&planes, (a + b) * 0.5 - left * thickness * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::sanity::check_brush;

    fn grid(n: u32, skip: Option<usize>) -> Mesh {
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push(DVec3::new(i as f64 * 32.0, j as f64 * 32.0, ((i + j) % 3) as f64));
            }
        }
        let mut t = Vec::new();
        let w = n + 1;
        for j in 0..n {
            for i in 0..n {
                let k = j * w + i;
                t.push([k, k + 1, k + w + 1]);
                t.push([k, k + w + 1, k + w]);
            }
        }
        if let Some(s) = skip {
            t.remove(s);
        }
        Mesh::new(v, t)
    }

    #[test]
    fn an_open_sheet_has_a_curtain_and_a_missing_face_is_an_opening() {
        let m = grid(4, None);
        let l = limits(&m, &Adjacency::new(&m), true, -100.0, 100.0, 8.0);
        assert!(l.openings.is_empty());
        assert_eq!(l.curtain.len(), 16);
        assert_eq!((l.rim.len(), l.rim[0].len()), (1, 16));
        for b in &l.curtain {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
        let m = grid(4, Some(12));
        let l = limits(&m, &Adjacency::new(&m), true, -100.0, 100.0, 8.0);
        assert_eq!(l.openings.len(), 1);
        assert_eq!(l.openings[0].edges, 3);
        assert_eq!(l.openings[0].faces.len(), 3);
        // A right triangle of legs 32 (area 512, perimeter 32 + 32 + 45.25), flat to
        // within the grid's unit steps.
        let w = 2.0 * 512.0 / (64.0 + 32.0 * 2f64.sqrt());
        assert!((l.openings[0].width - w).abs() < 0.2, "{}", l.openings[0].width);
        assert_eq!(l.curtain.len(), 16);
        // Extruded (turned over, as `build_level` hands it), the rim is still the rim,
        // with its curtain over it up to the ceiling; the missing face is an opening.
        let mut down = m.clone();
        down.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let l = limits(&down, &Adjacency::new(&down), false, -100.0, 100.0, 8.0);
        assert_eq!(l.openings.iter().map(|o| o.edges).collect::<Vec<_>>(), vec![3]);
        assert_eq!((l.rim.len(), l.curtain.len()), (1, 16));
        for b in &l.curtain {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
        // Just outside the rim's y = 0 side: blocked from the surface's height up to the
        // ceiling, free below it (the player's side).
        let inside = |p: DVec3| {
            l.curtain.iter().any(|b| {
                b.sides.iter().all(|s| {
                    let [p0, p1, p2] = s.points;
                    let n = (p2 - p0).cross(p1 - p0).normalize();
                    n.dot(p - p0) <= 0.0
                })
            })
        };
        for z in [5.0, 50.0, 99.0] {
            assert!(inside(DVec3::new(48.0, -2.0, z)), "{z}");
        }
        assert!(!inside(DVec3::new(48.0, -2.0, -5.0)));
        // Measured with its visible side down (so not turned over here), the sheet's
        // outer loop is no rim of an extruded surface: an opening, as a closed
        // surface's holes are.
        let l = limits(&m, &Adjacency::new(&m), false, -100.0, 100.0, 8.0);
        assert_eq!(l.openings.iter().map(|o| o.edges).collect::<Vec<_>>(), vec![16, 3]);
        assert!(l.curtain.is_empty());
    }
}
