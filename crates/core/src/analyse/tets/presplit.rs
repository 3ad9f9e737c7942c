//! Well-shaped surface triangles before the quality refinement (issue 8).
//!
//! A simplified surface has long thin triangles on its flat stretches (a drift's wall
//! as a few 40 m strips 0.3 m wide). Their diametral spheres are huge, so every point
//! the refinement adds near them destroys or encroaches them, and splitting their
//! longest edge one midpoint at a time cascades across the neighbouring faces (68 s
//! for the demo mine's 970 triangles). TetGen and CGAL's Mesh_3 refine the facets in
//! 2D first; so do we, per triangle: each edge is cut into equal pieces no longer
//! than [`SIZE`] times the smallest height of its two triangles, and each triangle
//! cut so is filled by a constrained Delaunay triangulation of its outline refined to
//! [`MIN_ANGLE`] (spade), the outline kept. Every new point lies on its triangle, so
//! the surface keeps its shape, area and enclosed volume; a triangle already well
//! shaped (its height near its longest edge) is left as it is.

use crate::geom::DVec3;
use spade::{AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};

/// Longest piece of an edge, times the smallest height of the triangles on it.
pub const SIZE: f64 = 5.0;

/// Pieces an edge is cut into at most.
pub const MOST_PIECES: usize = 256;

/// Smallest angle the 2D refinement of a cut triangle aims at, degrees.
pub const MIN_ANGLE: f64 = 25.0;

/// The surface `tris` on `points` with its thin triangles cut: all points (the input's
/// first, then the added ones), the triangles, and the input triangle each lies in.
pub fn presplit(points: &[DVec3], tris: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<u32>) {
    let mut pts = points.to_vec();
    let corners = |f: [u32; 3]| f.map(|i| points[i as usize]);
    let height = |f: [u32; 3]| {
        let [a, b, c] = corners(f);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        if longest > 0.0 { (b - a).cross(c - a).length() / longest } else { 0.0 }
    };
    // Each edge's smallest height, then its pieces (edges sorted by key: a fixed order).
    let mut edges: Vec<(u64, f64)> = Vec::with_capacity(3 * tris.len());
    for &f in tris {
        let h = height(f);
        for k in 0..3 {
            edges.push((super::surface::edge_key(f[k], f[(k + 1) % 3]), h));
        }
    }
    edges.sort_unstable_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
    edges.dedup_by_key(|e| e.0);
    // Per edge: the first added point's index and the count (points a + (b - a) k / n,
    // a the lower vertex).
    let mut cut: Vec<(u64, u32, u32)> = Vec::new();
    for &(key, h) in &edges {
        let (a, b) = ((key >> 32) as u32, key as u32);
        let len = points[a as usize].distance(points[b as usize]);
        let n = if h > 0.0 { (len / (SIZE * h)).ceil().clamp(1.0, MOST_PIECES as f64) as usize } else { 1 };
        if n > 1 {
            let first = pts.len() as u32;
            let (pa, pb) = (points[a as usize], points[b as usize]);
            for k in 1..n {
                pts.push(pa + (pb - pa) * (k as f64 / n as f64));
            }
            cut.push((key, first, n as u32));
        }
    }
    let pieces = |x: u32, y: u32| -> Vec<u32> {
        let key = super::surface::edge_key(x, y);
        let Ok(i) = cut.binary_search_by_key(&key, |c| c.0) else { return vec![x] };
        let (_, first, n) = cut[i];
        let mut run: Vec<u32> = vec![x];
        if x < y {
            run.extend(first..first + n - 1);
        } else {
            run.extend((first..first + n - 1).rev());
        }
        run
    };
    let mut out = Vec::with_capacity(tris.len());
    let mut origin = Vec::with_capacity(tris.len());
    for (t, &f) in tris.iter().enumerate() {
        let outline: Vec<u32> = (0..3).flat_map(|k| pieces(f[k], f[(k + 1) % 3])).collect();
        if outline.len() == 3 {
            out.push(f);
            origin.push(t as u32);
            continue;
        }
        let before = out.len();
        if !fill(&mut pts, &outline, f, &mut out) {
            // Spade refused the outline (never seen): a fan from the centroid instead.
            out.truncate(before);
            let [a, b, c] = corners(f);
            let m = pts.len() as u32;
            pts.push((a + b + c) / 3.0);
            for k in 0..outline.len() {
                out.push([outline[k], outline[(k + 1) % outline.len()], m]);
            }
        }
        origin.resize(out.len(), t as u32);
    }
    (pts, out, origin)
}

/// Triangulate the outline (counter-clockwise seen from the side triangle `f`'s normal
/// points to) of triangle `f`, refined inside; new points are appended to `pts`.
fn fill(pts: &mut Vec<DVec3>, outline: &[u32], f: [u32; 3], out: &mut Vec<[u32; 3]>) -> bool {
    let [a, b, c] = f.map(|i| pts[i as usize]);
    let u = (b - a).normalize();
    let n = (b - a).cross(c - a).normalize();
    let w = n.cross(u);
    let flat = |p: DVec3| Point2::new((p - a).dot(u), (p - a).dot(w));
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(outline.len());
    for &v in outline {
        match cdt.insert(flat(pts[v as usize])) {
            Ok(h) => handles.push(h),
            Err(_) => return false,
        }
    }
    // spade numbers its vertices in insertion order: the outline's first.
    if handles.iter().enumerate().any(|(i, h)| h.index() != i) {
        return false;
    }
    for i in 0..handles.len() {
        let (p, q) = (handles[i], handles[(i + 1) % handles.len()]);
        if !cdt.can_add_constraint(p, q) {
            return false;
        }
        cdt.add_constraint(p, q);
    }
    let params = RefinementParameters::<f64>::new()
        .with_angle_limit(AngleLimit::from_deg(MIN_ANGLE))
        .keep_constraint_edges()
        .exclude_outer_faces(true)
        .with_max_additional_vertices(8 * outline.len() + 64);
    let result = cdt.refine(params);
    let excluded: std::collections::HashSet<_> = result.excluded_faces.into_iter().collect();
    let mut index: Vec<u32> = outline.to_vec();
    for v in cdt.vertices().skip(outline.len()) {
        let p = v.position();
        index.push(pts.len() as u32);
        pts.push(a + u * p.x + w * p.y);
    }
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        out.push(face.vertices().map(|v| index[v.fix().index()]));
    }
    true
}
