use super::{Brush, BrushSource, Side, Surface};
use crate::geom::{DVec3, Plane, triangle_normal};
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};
use rayon::prelude::*;

/// The prisms of a mesh and what was done to make them.
#[derive(Clone, Debug, Default)]
pub struct Extrusion {
    /// One brush per non-degenerate triangle, in triangle order.
    pub brushes: Vec<Brush>,
    /// Brushes whose containing plane was dropped (the border planes meet first).
    pub converged: usize,
    /// Brushes rebuilt with straight (face-normal) border planes because the
    /// averaged ones would have made them thinner than allowed.
    pub straightened: usize,
    /// Per brush: `Some(h)` when its containing plane was left out and its border
    /// planes meet `h` units behind its face (the depth it implies), else `None`.
    pub converged_at: Vec<Option<f64>>,
}

/// Shortest edge of a containing face kept, in map units (q3map2 welds under 0.1).
const BACK_FACE_MIN_EDGE: f64 = 0.5;

/// Triangles per rayon task: fixed, so the work split never depends on the pool.
const CHUNK: usize = 4096;

/// Push every triangle back by `depth` (map units) along its own normal into a
/// convex brush (thesis 3.3.2): the front face (the triangle, visible), the
/// containing plane parallel to it at `depth`, and per edge a border plane through
/// the edge along the average of the two adjacent face normals, so neighbours share
/// their border planes exactly and no gap or overlap opens between them.
///
/// The mesh must be oriented with its visible side in front (counter-clockwise);
/// `adj` is its [`Adjacency`].
/// When the three border planes meet before `depth`, the containing plane is left
/// out (a four-sided brush). A brush that would be thinner than `min_thickness` is
/// built with border planes along its own normal instead.
pub fn extrude(mesh: &Mesh, adj: &Adjacency, depth: f64, min_thickness: f64) -> Extrusion {
    extrude_to(mesh, adj, depth, None, min_thickness)
}

/// [`extrude`] with the containing plane of triangle `t` at `depths[t]` (at most
/// `depth`, which still places the border planes' points, so neighbours keep sharing
/// them exactly) where `depths` is given: offset-overlap handling and convergence
/// propagation shorten single prisms this way.
pub(crate) fn extrude_to(
    mesh: &Mesh,
    adj: &Adjacency,
    depth: f64,
    depths: Option<&[f64]>,
    min_thickness: f64,
) -> Extrusion {
    let normals: Vec<DVec3> = (0..mesh.triangles.len()).into_par_iter().map(|t| mesh.normal(t)).collect();
    type Part = (Vec<Brush>, Vec<Option<f64>>, usize, usize);
    let parts: Vec<Part> = (0..mesh.triangles.len())
        .collect::<Vec<_>>()
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut out = Vec::with_capacity(chunk.len());
            let mut apex = Vec::with_capacity(chunk.len());
            let (mut conv, mut straight) = (0, 0);
            for &t in chunk {
                let back = depths.map_or(depth, |d| d[t].min(depth));
                if let Some((b, c, s)) = prism(mesh, adj, &normals, t, (depth, back), min_thickness) {
                    out.push(b);
                    conv += c.is_some() as usize;
                    apex.push(c);
                    straight += s as usize;
                }
            }
            (out, apex, conv, straight)
        })
        .collect();
    let mut ex = Extrusion::default();
    for (b, a, c, s) in parts {
        ex.brushes.extend(b);
        ex.converged_at.extend(a);
        ex.converged += c;
        ex.straightened += s;
    }
    ex
}

/// Rebuild, in `ex` (an extrusion of this mesh), the prisms of `triangles` whose
/// containing depths changed to `depths` (`brush_of[t]`: the index of t's brush).
pub(crate) fn reextrude(
    mesh: &Mesh,
    adj: &Adjacency,
    (depth, depths): (f64, &[f64]),
    min_thickness: f64,
    ex: &mut Extrusion,
    brush_of: &[u32],
    triangles: &[u32],
) {
    let normals: Vec<DVec3> = (0..mesh.triangles.len()).into_par_iter().map(|t| mesh.normal(t)).collect();
    for &t in triangles {
        let b = brush_of[t as usize];
        if b == u32::MAX {
            continue;
        }
        let back = depths[t as usize].min(depth);
        if let Some((brush, c, _)) = prism(mesh, adj, &normals, t as usize, (depth, back), min_thickness) {
            let b = b as usize;
            ex.converged = ex.converged + c.is_some() as usize - ex.converged_at[b].is_some() as usize;
            ex.brushes[b] = brush;
            ex.converged_at[b] = c;
        }
    }
}

/// Direction of the border plane between triangle `t` and its neighbour across edge e.
pub(crate) fn border_direction(adj: &Adjacency, normals: &[DVec3], t: usize, e: usize) -> DVec3 {
    let n = normals[t];
    let nb = adj.neighbours[t][e];
    if nb == NO_NEIGHBOUR {
        return n;
    }
    let sum = n + normals[nb as usize];
    // A fold of more than ~170 degrees: the average says nothing; stay straight.
    if sum.length_squared() < 0.03 { n } else { sum.normalize() }
}

/// One prism: `(depth, back)` are the depth that places the border planes' points and
/// the depth of the containing plane. Returns the brush, the apex depth when the
/// containing plane was left out, and whether the border planes were straightened.
pub(crate) fn prism(
    mesh: &Mesh,
    adj: &Adjacency,
    normals: &[DVec3],
    t: usize,
    (depth, back): (f64, f64),
    min_thickness: f64,
) -> Option<(Brush, Option<f64>, bool)> {
    let tri = mesh.triangles[t];
    let [a, b, c] = mesh.corners(t);
    let n = normals[t];
    if n == DVec3::ZERO || triangle_normal(a, b, c).length() < 1e-9 {
        return None;
    }
    let dirs = [0, 1, 2].map(|e| border_direction(adj, normals, t, e));
    let built = build(tri, [a, b, c], n, dirs, (depth, back), t as u32);
    if let Some((brush, converged, thickness)) = built
        && thickness >= min_thickness
        && !splayed(&brush, [a, b, c], back)
    {
        return Some((brush, converged.then_some(thickness), false));
    }
    let (brush, converged, thickness) = build(tri, [a, b, c], n, [n; 3], (depth, back), t as u32)?;
    Some((brush, converged.then_some(thickness), true))
}

/// How far (times its depth) a corner of a prism's containing face may lie sideways
/// from the corner of its front face: beyond that the border planes fan out (as at
/// the long edges of a sliver, whose border planes are nearly parallel) and the
/// brush would reach far across the level.
pub(crate) const MAX_SPLAY: f64 = 4.0;

/// Whether a corner behind the front face of a prism lies more than [`MAX_SPLAY`]
/// times `back` sideways from the front corner it comes from (the apex, when the
/// containing plane was left out: from every front corner).
pub(crate) fn splayed(brush: &Brush, p: [DVec3; 3], back: f64) -> bool {
    let planes: Vec<Plane> = brush.sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect();
    let far = MAX_SPLAY * back.max(1e-9) + back;
    if planes.len() == 4 {
        return match Plane::intersect3(&planes[1], &planes[2], &planes[3]) {
            Some(q) => p.iter().any(|c| q.distance(*c) > far),
            None => true,
        };
    }
    if planes.len() != 5 {
        return false;
    }
    (0..3).any(|i| {
        let (prev, next) = (planes[1 + (i + 2) % 3], planes[1 + i]);
        match Plane::intersect3(&prev, &next, &planes[4]) {
            Some(q) => q.distance(p[i]) > far,
            None => true,
        }
    })
}

/// Build one prism; returns the brush, whether the containing plane was dropped,
/// and its thickness (depth of its deepest point behind the front face).
fn build(
    tri: [u32; 3],
    p: [DVec3; 3],
    n: DVec3,
    dirs: [DVec3; 3],
    (depth, back): (f64, f64),
    id: u32,
) -> Option<(Brush, bool, f64)> {
    let borders = [0, 1, 2].map(|e| {
        let (i, j) = (e, (e + 1) % 3);
        border_points((tri[i], p[i]), (tri[j], p[j]), dirs[e], depth)
    });
    assemble(p, n, borders, back, id)
}

/// The three points of the border plane through the edge from `a` to `b` (vertex
/// index and position, in the order the brush's front goes round) along `dir`: the
/// end with the lower vertex index is pushed back, so both brushes sharing the edge
/// write the same three points (in opposite order): one plane, exactly.
pub(crate) fn border_points(
    (ia, pa): (u32, DVec3),
    (ib, pb): (u32, DVec3),
    dir: DVec3,
    depth: f64,
) -> [DVec3; 3] {
    let w = if ia < ib { pa } else { pb };
    let reach = depth.max(pa.distance(pb));
    [pa, pb, w - dir * reach]
}

/// A prism of the triangle `p` (normal `n`) from its three border planes' points
/// (edge e from corner e to e+1), the containing plane at `back`.
pub(crate) fn assemble(
    p: [DVec3; 3],
    n: DVec3,
    border_sides: [[DVec3; 3]; 3],
    back: f64,
    id: u32,
) -> Option<(Brush, bool, f64)> {
    let mut sides = Vec::with_capacity(5);
    // Front (a)(c)(b): clockwise seen from the front, so the normal points out.
    sides.push(Side { points: [p[0], p[2], p[1]], surface: Surface::Visible });
    let mut borders = [Plane { normal: n, dist: 0.0 }; 3];
    for (e, points) in border_sides.into_iter().enumerate() {
        borders[e] = Plane::from_map_points(&points)?;
        sides.push(Side { points, surface: Surface::Hidden });
    }
    let front = Plane { normal: n, dist: n.dot(p[0]) };
    // Where do the border planes meet? Depth of that apex behind the front face.
    let apex_depth = Plane::intersect3(&borders[0], &borders[1], &borders[2])
        .map(|x| -front.distance(x))
        .filter(|h| *h > 0.0);
    // Also drop it when the back face would come out so small that q3map2 welds
    // its corners: the cross-section of the border cone shrinks as (h - depth) / h.
    let shortest = p[0].distance(p[1]).min(p[1].distance(p[2])).min(p[2].distance(p[0]));
    let converged =
        matches!(apex_depth, Some(h) if h <= back || (h - back) / h * shortest < BACK_FACE_MIN_EDGE);
    let thickness = match apex_depth {
        Some(h) if converged => h,
        _ => back,
    };
    if !converged {
        // Containing plane (a')(b')(c').
        let q = p.map(|x| x - n * back);
        sides.push(Side { points: [q[0], q[1], q[2]], surface: Surface::Hidden });
    }
    Some((Brush { sides, detail: true, source: BrushSource::Triangle(id) }, converged, thickness))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::sanity::check_brush;

    fn flat_grid() -> Mesh {
        // 3 x 3 vertices, 8 triangles, z = 0, counter-clockwise from above.
        let mut v = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                v.push(DVec3::new(i as f64 * 64.0, j as f64 * 64.0, 0.0));
            }
        }
        let mut t = Vec::new();
        for j in 0..2u32 {
            for i in 0..2u32 {
                let k = j * 3 + i;
                t.push([k, k + 1, k + 4]);
                t.push([k, k + 4, k + 3]);
            }
        }
        Mesh::new(v, t)
    }

    #[test]
    fn flat_surface_gives_upright_prisms_with_outward_planes() {
        let m = flat_grid();
        let ex = extrude(&m, &Adjacency::new(&m), 8.0, 0.25);
        assert_eq!(ex.brushes.len(), 8);
        assert_eq!(ex.converged, 0);
        for b in &ex.brushes {
            assert_eq!(b.sides.len(), 5);
            let front = Plane::from_map_points(&b.sides[0].points).unwrap();
            assert!((front.normal - DVec3::Z).length() < 1e-12, "front faces up");
            let back = Plane::from_map_points(&b.sides[4].points).unwrap();
            assert!((back.normal + DVec3::Z).length() < 1e-12, "back faces down");
            assert!((back.dist - 8.0).abs() < 1e-12, "back plane at z = -8");
            for s in &b.sides[1..4] {
                let pl = Plane::from_map_points(&s.points).unwrap();
                assert!(pl.normal.z.abs() < 1e-12, "border planes are vertical on a flat surface");
            }
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
    }

    #[test]
    fn neighbours_share_border_planes_exactly() {
        let mut m = flat_grid();
        m.vertices[4].z = 20.0; // a hill in the middle
        let ex = extrude(&m, &Adjacency::new(&m), 4.0, 0.25);
        let adj = Adjacency::new(&m);
        let planes = |t: usize| -> Vec<Plane> {
            ex.brushes[t].sides[1..4].iter().map(|s| Plane::from_map_points(&s.points).unwrap()).collect()
        };
        let mut shared = 0;
        for t in 0..m.triangles.len() {
            for e in 0..3 {
                let nb = adj.neighbours[t][e];
                if nb == NO_NEIGHBOUR {
                    continue;
                }
                let mine = planes(t)[e];
                let opposite = planes(nb as usize)
                    .iter()
                    .any(|q| (mine.normal + q.normal).length() < 1e-12 && (mine.dist + q.dist).abs() < 1e-9);
                assert!(opposite, "triangle {t} edge {e} has no opposite plane in {nb}");
                shared += 1;
            }
        }
        // A 2 x 2 grid of split squares has 8 interior edges, seen from both sides.
        assert_eq!(shared, 16);
        for b in &ex.brushes {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
    }

    #[test]
    fn sharp_ridge_drops_the_containing_plane() {
        // Two triangles folded at 30 degrees: a knife edge.
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 100.0, 0.0),
            DVec3::new(5.0, 50.0, -60.0),
            DVec3::new(-5.0, 50.0, -60.0),
        ];
        let m = Mesh::new(v, vec![[0, 2, 1], [0, 1, 3]]);
        let ex = extrude(&m, &Adjacency::new(&m), 40.0, 0.25);
        assert_eq!(ex.brushes.len(), 2);
        for b in &ex.brushes {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
    }

    #[test]
    fn a_sliver_between_folds_is_built_straight_not_fanned_across_the_level() {
        // A sliver 100 long and 0.5 wide between two faces folded down at about 80
        // degrees on either side: its long border planes along the averaged normals
        // lean towards each other at nearly the same angle, so their line of meeting
        // (a corner of the containing face) runs far off sideways.
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(100.0, 0.0, 0.0),
            DVec3::new(50.0, 0.5, 0.0),
            DVec3::new(50.0, -2.0, -12.0),
            DVec3::new(50.0, 2.6, -11.0),
        ];
        let m = Mesh::new(v, vec![[0, 1, 2], [0, 3, 1], [1, 4, 2]]);
        let depth = 4.0;
        let ex = extrude(&m, &Adjacency::new(&m), depth, 0.25);
        let sliver = ex.brushes.iter().find(|b| b.source == BrushSource::Triangle(0)).unwrap();
        let corners = crate::solid::brush_vertices(sliver);
        assert!(!corners.is_empty());
        let front = m.corners(0);
        let far = corners
            .iter()
            .map(|c| front.iter().map(|f| f.distance(*c)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        assert!(far <= (MAX_SPLAY + 1.0) * depth, "a corner {far} units from the sliver");
        assert!(ex.straightened >= 1);
        assert!(check_brush(sliver).is_empty(), "{:?}", check_brush(sliver));
    }
}
