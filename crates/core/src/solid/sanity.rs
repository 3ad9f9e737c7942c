use super::{Brush, Level};
use crate::geom::{Aabb, DVec3, Plane, Q3_WELD, WORLD_HALF};
use std::fmt;

/// A brush that q3map2 would break or drop.
#[derive(Clone, Debug, PartialEq)]
pub struct BrushProblem {
    /// Index of the brush in the level.
    pub brush: usize,
    /// What is wrong.
    pub what: String,
}

impl fmt::Display for BrushProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "brush {}: {}", self.brush, self.what)
    }
}

/// Tolerance for "a point is on a plane", in map units.
const ON_PLANE: f64 = 1e-6;

/// Buffers reused from brush to brush (no allocation per brush on the hot path:
/// in the threaded wasm build every allocation takes the allocator's lock).
#[derive(Default)]
struct Scratch {
    planes: Vec<Plane>,
    vertices: Vec<(DVec3, u64)>,
}

/// The brush's planes into `out`; false when a side's points are collinear.
fn planes_into(brush: &Brush, out: &mut Vec<Plane>) -> bool {
    out.clear();
    for s in &brush.sides {
        match Plane::from_map_points(&s.points) {
            Some(p) => out.push(p),
            None => return false,
        }
    }
    true
}

/// Corners of a brush's polytope (every point where three of its planes meet and
/// that is inside all others), each once.
pub fn brush_vertices(brush: &Brush) -> Vec<DVec3> {
    let mut scratch = Scratch::default();
    if !planes_into(brush, &mut scratch.planes) {
        return Vec::new();
    }
    vertices_of(&scratch.planes, &mut scratch.vertices);
    scratch.vertices.iter().map(|(p, _)| *p).collect()
}

/// The faces of a brush's polytope, one a side that is a face (a redundant side has
/// none): `(side index, corners)`, the corners counter-clockwise seen from outside
/// (so a fan from the first gives outward triangles). Empty when a side's points are
/// collinear.
pub fn brush_faces(brush: &Brush) -> Vec<(usize, Vec<DVec3>)> {
    let mut scratch = Scratch::default();
    if !planes_into(brush, &mut scratch.planes) {
        return Vec::new();
    }
    vertices_of(&scratch.planes, &mut scratch.vertices);
    let mut out = Vec::new();
    for (i, plane) in scratch.planes.iter().enumerate().take(64) {
        let mut corners: Vec<DVec3> =
            scratch.vertices.iter().filter(|(_, m)| m & (1 << i) != 0).map(|(p, _)| *p).collect();
        if corners.len() < 3 {
            continue;
        }
        let centre = corners.iter().copied().sum::<DVec3>() / corners.len() as f64;
        let n = plane.normal;
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        // Counter-clockwise about the outward normal.
        corners.sort_by(|a, b| {
            let (da, db) = (*a - centre, *b - centre);
            da.dot(v).atan2(da.dot(u)).total_cmp(&db.dot(v).atan2(db.dot(u)))
        });
        out.push((i, corners));
    }
    out
}

/// Vertices with the bit set of the planes they lie on.
fn vertices_of(pl: &[Plane], out: &mut Vec<(DVec3, u64)>) {
    let n = pl.len().min(64);
    out.clear();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(p) = Plane::intersect3(&pl[i], &pl[j], &pl[k]) else { continue };
                let scale = 1.0 + p.abs().max_element();
                if pl[..n].iter().any(|q| q.distance(p) > ON_PLANE * scale) {
                    continue;
                }
                let mask = pl[..n]
                    .iter()
                    .enumerate()
                    .filter(|(_, q)| q.distance(p).abs() <= ON_PLANE * scale)
                    .fold(0u64, |m, (x, _)| m | (1 << x));
                if let Some(v) = out.iter_mut().find(|(q, _)| q.distance(p) <= ON_PLANE * scale) {
                    v.1 |= mask;
                } else {
                    out.push((p, mask));
                }
            }
        }
    }
}

/// Every problem of one brush: fewer than 4 sides, a side that is not a face of
/// the polytope (redundant or collinear points), a polytope thinner than
/// [`Q3_WELD`] across any side, an edge shorter than that, or a corner outside
/// the +-65536 world.
pub fn check_brush(brush: &Brush) -> Vec<String> {
    inspect_brush(brush, &mut Scratch::default()).0
}

/// [`check_brush`] and the brush's bounding box, from one computation of its corners.
fn inspect_brush(brush: &Brush, scratch: &mut Scratch) -> (Vec<String>, Aabb) {
    let mut out = Vec::new();
    let mut bounds = Aabb::EMPTY;
    if brush.sides.len() < 4 {
        out.push(format!("{} sides (at least 4 needed)", brush.sides.len()));
        return (out, bounds);
    }
    if !planes_into(brush, &mut scratch.planes) {
        out.push("a side's three points are collinear".into());
        return (out, bounds);
    }
    let pl = &scratch.planes;
    vertices_of(pl, &mut scratch.vertices);
    let verts = &scratch.vertices;
    for (p, _) in verts {
        bounds.extend(*p);
    }
    if verts.len() < 4 {
        out.push(format!("degenerate: {} corners", verts.len()));
        return (out, bounds);
    }
    for (s, plane) in pl.iter().enumerate() {
        let on = verts.iter().filter(|(_, m)| m & (1 << s) != 0).count();
        if on < 3 {
            out.push(format!("side {s} is not a face of the brush ({on} corners on it)"));
        }
        let thick = verts.iter().map(|(p, _)| -plane.distance(*p)).fold(0.0, f64::max);
        if thick < Q3_WELD {
            out.push(format!("only {thick:.4} units thick behind side {s} (q3map2 needs {Q3_WELD})"));
        }
    }
    for (i, (p, mp)) in verts.iter().enumerate() {
        if p.abs().max_element() > WORLD_HALF {
            out.push(format!("corner {p} is outside the +-{WORLD_HALF} world"));
        }
        for (q, mq) in &verts[i + 1..] {
            // An edge: two corners sharing at least two planes.
            if (mp & mq).count_ones() >= 2 && p.distance(*q) < Q3_WELD {
                out.push(format!("edge {p} - {q} is shorter than {Q3_WELD} units"));
            }
        }
    }
    (out, bounds)
}

/// Check every brush of a level (in parallel, reported in brush order).
pub fn sanity_check(level: &Level) -> Vec<BrushProblem> {
    inspect(&level.brushes).0
}

/// Every problem of every brush, and the box around all their corners.
pub(crate) fn inspect(brushes: &[Brush]) -> (Vec<BrushProblem>, Aabb) {
    use rayon::prelude::*;
    let parts: Vec<(Vec<BrushProblem>, Aabb)> = brushes
        .par_chunks(4096)
        .enumerate()
        .map(|(c, chunk)| {
            let mut problems = Vec::new();
            let mut bounds = Aabb::EMPTY;
            let mut scratch = Scratch::default();
            for (i, b) in chunk.iter().enumerate() {
                let (p, bb) = inspect_brush(b, &mut scratch);
                problems.extend(p.into_iter().map(|what| BrushProblem { brush: c * 4096 + i, what }));
                if !bb.is_empty() {
                    bounds.extend(bb.min);
                    bounds.extend(bb.max);
                }
            }
            (problems, bounds)
        })
        .collect();
    let mut problems = Vec::new();
    let mut bounds = Aabb::EMPTY;
    for (p, b) in parts {
        problems.extend(p);
        if !b.is_empty() {
            bounds.extend(b.min);
            bounds.extend(b.max);
        }
    }
    (problems, bounds)
}
