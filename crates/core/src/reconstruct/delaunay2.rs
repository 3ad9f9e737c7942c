//! The plan-view (x, y) Delaunay triangulation behind the 2.5D surface, made
//! independent of the order and the company of its points, so that a k-d region
//! ([`super::regions`]) meshed on its own gives exactly the faces the whole cloud gives.
//!
//! spade's bulk loader gives a Delaunay triangulation with exact predicates. Two
//! choices it makes are not fixed by the geometry, and both are pinned down here:
//! - points sharing a plan position: spade keeps one of them, depending on its sort
//!   order. Here the one with the lowest index is kept, every time;
//! - four or more points on one empty circle (a regular survey grid, rounded
//!   coordinates): any triangulation of that circle's polygon is Delaunay, and spade's
//!   depends on the insertion order. Here every such polygon is re-triangulated as a
//!   fan from its lowest-index corner.
//!
//! With both rules the triangulation depends only on the point set and on the order of
//! the indices, never on which other points were given or in what order spade met them.

use super::ReconstructError;
use crate::geom::DVec3;
use robust::{Coord, incircle};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

#[derive(Clone, Copy)]
struct Vertex {
    pos: Point2<f64>,
    index: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// A canonical plan-view Delaunay triangulation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanTriangulation {
    /// Triangles (indices into the points), counter-clockwise seen from above, in no
    /// particular order.
    pub triangles: Vec<[u32; 3]>,
    /// The convex hull as directed triangle edges `[a, b]` (the triangle is on their
    /// left), every hull point included (collinear ones too).
    pub hull: Vec<[u32; 2]>,
    /// Points left out because a point with a lower index has the same plan position,
    /// ascending.
    pub dropped: Vec<u32>,
}

fn coord(p: DVec3) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

/// The canonical plan-view Delaunay triangulation of `points` (see the module notes).
/// Fewer than three distinct plan positions, or all of them on one line, give no
/// triangles (the caller decides whether that is an error).
///
/// # Errors
/// The triangulator refused a point (a coordinate that is not finite).
pub fn plan_delaunay(points: &[DVec3]) -> Result<PlanTriangulation, ReconstructError> {
    let verts: Vec<Vertex> = points
        .iter()
        .enumerate()
        .map(|(i, p)| Vertex { pos: Point2::new(p.x, p.y), index: i as u32 })
        .collect();
    let dt = DelaunayTriangulation::<Vertex>::bulk_load(verts)
        .map_err(|e| ReconstructError::Triangulator(format!("{e:?}")))?;

    // Points sharing a plan position: whichever of them spade kept, the vertex
    // becomes the one with the lowest index (before the fans below are chosen).
    let mut remap: Vec<u32> = Vec::new();
    let mut dropped = Vec::new();
    if dt.num_vertices() < points.len() {
        // Each missing point shares its position with the vertex spade kept there.
        let mut present = vec![false; points.len()];
        for v in dt.vertices() {
            present[v.data().index as usize] = true;
        }
        remap = (0..points.len() as u32).collect();
        // (kept vertex's index, missing point)
        let mut groups: Vec<(u32, u32)> = Vec::new();
        for (i, p) in points.iter().enumerate() {
            if present[i] {
                continue;
            }
            match dt.locate_vertex(Point2::new(p.x, p.y)) {
                Some(v) => groups.push((v.data().index, i as u32)),
                None => debug_assert!(false, "point {i} is neither a vertex nor a repeat of one"),
            }
        }
        groups.sort_unstable();
        let mut k = 0;
        while k < groups.len() {
            let kept = groups[k].0;
            let mut end = k;
            while end < groups.len() && groups[end].0 == kept {
                end += 1;
            }
            let lowest = groups[k].1.min(kept);
            for &(_, m) in &groups[k..end] {
                remap[m as usize] = lowest;
            }
            remap[kept as usize] = lowest;
            dropped.extend(groups[k..end].iter().map(|g| g.1).chain([kept]).filter(|&x| x != lowest));
            k = end;
        }
        dropped.sort_unstable();
    }
    let index = |v: u32| if remap.is_empty() { v } else { remap[v as usize] };

    // Triangles by spade's face index (0 is the outer face), and the pairs of faces
    // that share an edge and one circle.
    let mut tris: Vec<[u32; 3]> = vec![[u32::MAX; 3]; dt.num_all_faces()];
    for f in dt.inner_faces() {
        tris[f.fix().index()] = f.vertices().map(|v| index(v.data().index));
    }
    let mut cocircular: Vec<(u32, u32)> = Vec::new();
    for e in dt.undirected_edges() {
        let d = e.as_directed();
        let (Some(f), Some(g)) = (d.face().as_inner(), d.rev().face().as_inner()) else {
            continue;
        };
        let (a, b) = (index(d.from().data().index), index(d.to().data().index));
        let c = opposite(tris[f.fix().index()], a, b);
        let o = opposite(tris[g.fix().index()], b, a);
        let [pa, pb, pc, po] = [a, b, c, o].map(|i| coord(points[i as usize]));
        let s = incircle(pa, pb, pc, po);
        debug_assert!(s <= 0.0, "spade returned a non-Delaunay edge {a}-{b}");
        if s == 0.0 {
            cocircular.push((f.fix().index() as u32, g.fix().index() as u32));
        }
    }
    if !cocircular.is_empty() {
        refan(&mut tris, &cocircular);
    }

    let mut hull: Vec<[u32; 2]> = Vec::with_capacity(dt.convex_hull_size());
    for e in dt.convex_hull() {
        // The hull edge has the outer face on its left: its twin is the triangle's edge.
        let t = e.rev();
        hull.push([index(t.from().data().index), index(t.to().data().index)]);
    }
    let triangles: Vec<[u32; 3]> = tris.into_iter().filter(|t| t[0] != u32::MAX).collect();
    Ok(PlanTriangulation { triangles, hull, dropped })
}

/// The corner of `t` that is neither `a` nor `b`.
fn opposite(t: [u32; 3], a: u32, b: u32) -> u32 {
    t.into_iter().find(|&v| v != a && v != b).unwrap_or(t[0])
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// Re-triangulate every polygon of co-circular triangles (faces joined by the pairs)
/// as a fan from its lowest-index corner. `tris` is indexed by face; unused slots hold
/// `u32::MAX`.
fn refan(tris: &mut [[u32; 3]], pairs: &[(u32, u32)]) {
    let mut parent: Vec<u32> = (0..tris.len() as u32).collect();
    for &(f, g) in pairs {
        let (rf, rg) = (find(&mut parent, f), find(&mut parent, g));
        if rf != rg {
            parent[rf.max(rg) as usize] = rf.min(rg);
        }
    }
    // Faces of each polygon, polygons in order of their first face.
    let mut members: Vec<(u32, u32)> = Vec::new();
    for &(f, g) in pairs {
        members.push((find(&mut parent, f), f));
        members.push((find(&mut parent, g), g));
    }
    members.sort_unstable();
    members.dedup();
    let mut i = 0;
    while i < members.len() {
        let root = members[i].0;
        let mut j = i;
        while j < members.len() && members[j].0 == root {
            j += 1;
        }
        let faces: Vec<u32> = members[i..j].iter().map(|m| m.1).collect();
        fan_polygon(tris, &faces);
        i = j;
    }
}

/// Replace `faces` (a convex polygon's triangulation, counter-clockwise) by the fan
/// from the polygon's lowest-index corner.
fn fan_polygon(tris: &mut [[u32; 3]], faces: &[u32]) {
    // Directed edges of the faces; the polygon's boundary is those without a twin.
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(faces.len() * 3);
    for &f in faces {
        let t = tris[f as usize];
        for k in 0..3 {
            edges.push((t[k], t[(k + 1) % 3]));
        }
    }
    edges.sort_unstable();
    let boundary: Vec<(u32, u32)> =
        edges.iter().copied().filter(|&(a, b)| edges.binary_search(&(b, a)).is_err()).collect();
    // Walk the boundary from its lowest corner: `boundary` is sorted by its start.
    let Some(&(start, _)) = boundary.first() else { return };
    let mut ring = vec![start];
    let mut at = start;
    while ring.len() <= boundary.len() {
        let Ok(k) = boundary.binary_search_by(|e| e.0.cmp(&at)) else { return };
        at = boundary[k].1;
        if at == start {
            break;
        }
        ring.push(at);
    }
    if ring.len() != faces.len() + 2 {
        debug_assert!(false, "a co-circular polygon's boundary is not one ring: {ring:?}");
        return;
    }
    for (k, &f) in faces.iter().enumerate() {
        tris[f as usize] = [ring[0], ring[k + 1], ring[k + 2]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut t: Vec<[u32; 3]>) -> Vec<[u32; 3]> {
        for x in &mut t {
            let m = (0..3).min_by_key(|&k| x[k]).unwrap_or(0);
            x.rotate_left(m);
        }
        t.sort_unstable();
        t
    }

    #[test]
    fn a_grid_is_fanned_from_each_cells_lowest_corner() {
        // A 3 x 3 grid: every cell is a co-circular square.
        let pts: Vec<DVec3> = (0..9).map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0)).collect();
        let t = plan_delaunay(&pts).unwrap();
        // Cell (0,0) has corners 0, 1, 4, 3: the fan from 0 cuts it along 0-4.
        let want = sorted(vec![
            [0, 1, 4],
            [0, 4, 3],
            [1, 2, 5],
            [1, 5, 4],
            [3, 4, 7],
            [3, 7, 6],
            [4, 5, 8],
            [4, 8, 7],
        ]);
        assert_eq!(sorted(t.triangles), want);
        assert_eq!(t.hull.len(), 8);
        assert!(t.dropped.is_empty());
    }

    #[test]
    fn a_subset_gives_the_same_faces_where_its_circles_are_inside() {
        // A grid with a regular octagon inside: many co-circular sets, and a subset
        // that spade loads in another order (its centre moves).
        let mut pts: Vec<DVec3> = (0..64).map(|i| DVec3::new((i % 8) as f64, (i / 8) as f64, 0.0)).collect();
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4 + 0.1;
            pts.push(DVec3::new(3.5 + 0.4 * a.cos(), 3.5 + 0.4 * a.sin(), 0.0));
        }
        let all = sorted(plan_delaunay(&pts).unwrap().triangles);
        // The subset x <= 5, indices kept in order (so lowest stays lowest).
        let keep: Vec<u32> = (0..pts.len() as u32).filter(|&i| pts[i as usize].x <= 5.0).collect();
        let sub: Vec<DVec3> = keep.iter().map(|&i| pts[i as usize]).collect();
        let part = sorted(
            plan_delaunay(&sub).unwrap().triangles.iter().map(|t| t.map(|v| keep[v as usize])).collect(),
        );
        // Every face of the whole cloud with all corners at x <= 3 has its circle
        // inside x < 5 (cells are unit squares), so the subset must have it.
        let inner: Vec<[u32; 3]> =
            all.iter().copied().filter(|t| t.iter().all(|&v| pts[v as usize].x <= 3.0)).collect();
        assert!(inner.len() > 30, "{}", inner.len());
        for t in &inner {
            assert!(
                part.binary_search(t).is_ok(),
                "face {t:?} of the whole cloud is missing from the subset"
            );
        }
        // Same points again in other company (repeats appended) give the same faces.
        let mut more = pts.clone();
        more.extend(pts.iter().take(10).copied());
        let t = plan_delaunay(&more).unwrap();
        assert_eq!(t.dropped, (72..82).collect::<Vec<u32>>());
        assert_eq!(sorted(t.triangles), all);
    }

    #[test]
    fn the_lowest_index_of_a_shared_plan_position_is_kept() {
        let mut pts = vec![
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.2, 0.0),
        ];
        pts.push(DVec3::new(-0.0, 0.0, 9.0));
        pts.insert(0, DVec3::new(1.0, 1.2, 3.0));
        let t = plan_delaunay(&pts).unwrap();
        assert_eq!(t.dropped, vec![4, 5]);
        assert!(t.triangles.iter().all(|tri| !tri.contains(&4) && !tri.contains(&5)));
        assert!(t.triangles.iter().any(|tri| tri.contains(&0)));
    }
}
