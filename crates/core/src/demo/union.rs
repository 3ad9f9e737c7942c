//! Exact solids for the generators: convex solids (intersections of half-spaces) and
//! the boundary of their union, as convex polygons. Enclosed volume and surface area
//! follow from the boundary by the divergence theorem, so a generator knows its
//! answers to rounding error.

use crate::geom::{Aabb, DVec3, Plane};

/// Points closer than this to a plane are on it (metres; the generators' solids span
/// about a hundred metres).
const EPS: f64 = 1e-7;

/// Polygons of less area than this are dropped as slivers of the clipping.
const MIN_AREA: f64 = 1e-10;

/// A convex polygon, counter-clockwise seen from the side its normal points to.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Corners.
    pub vertices: Vec<DVec3>,
    /// Unit normal, out of the solid.
    pub normal: DVec3,
    /// `normal . x` for every point of the polygon.
    pub dist: f64,
}

impl Polygon {
    /// Area.
    pub fn area(&self) -> f64 {
        vector_area(&self.vertices).dot(self.normal)
    }

    /// Whether `p` (assumed on the polygon's plane) is inside or on its border.
    pub fn contains(&self, p: DVec3) -> bool {
        let n = self.vertices.len();
        (0..n).all(|i| {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            (b - a).cross(p - a).dot(self.normal) >= -EPS * (b - a).length()
        })
    }
}

/// Twice the signed area vector halved: the vector area of a closed polygon.
fn vector_area(v: &[DVec3]) -> DVec3 {
    let n = v.len();
    let mut s = DVec3::ZERO;
    for i in 0..n {
        s += v[i].cross(v[(i + 1) % n]);
    }
    s * 0.5
}

/// Split a convex polygon by a plane into the parts inside (`distance <= 0`) and
/// outside. A polygon lying in the plane is inside.
fn split(poly: &[DVec3], plane: &Plane) -> (Vec<DVec3>, Vec<DVec3>) {
    let d: Vec<f64> = poly.iter().map(|p| plane.distance(*p)).collect();
    if d.iter().all(|&x| x <= EPS) {
        return (poly.to_vec(), Vec::new());
    }
    if d.iter().all(|&x| x >= -EPS) {
        return (Vec::new(), poly.to_vec());
    }
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    let n = poly.len();
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, b, da, db) = (poly[i], poly[j], d[i], d[j]);
        if da <= EPS {
            inside.push(a);
        }
        if da >= -EPS {
            outside.push(a);
        }
        if (da < -EPS && db > EPS) || (da > EPS && db < -EPS) {
            let t = da / (da - db);
            let p = a + (b - a) * t;
            inside.push(p);
            outside.push(p);
        }
    }
    (inside, outside)
}

fn polygon_if_any(vertices: Vec<DVec3>, normal: DVec3, dist: f64) -> Option<Polygon> {
    if vertices.len() < 3 {
        return None;
    }
    let p = Polygon { vertices, normal, dist };
    (p.area() > MIN_AREA).then_some(p)
}

/// A convex solid: the points with `plane.distance(p) <= 0` for every plane.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexSolid {
    /// Bounding half-spaces (unit normals pointing out).
    pub planes: Vec<Plane>,
    faces: Vec<Polygon>,
    bounds: Aabb,
}

impl ConvexSolid {
    /// The solid bounded by `planes`; planes that bound nothing make no face.
    /// The solid must be bounded and lie within a few times `max |dist|` of the origin.
    pub fn new(planes: Vec<Plane>) -> ConvexSolid {
        let reach = 10.0 * (planes.iter().map(|p| p.dist.abs()).fold(0.0, f64::max) + 1.0);
        let mut faces = Vec::new();
        for (k, plane) in planes.iter().enumerate() {
            let n = plane.normal;
            let u = n.any_orthonormal_vector();
            let v = n.cross(u);
            let c = n * plane.dist;
            // Counter-clockwise seen from outside (along n): u, v, n is right-handed.
            let mut poly =
                vec![c + (-u - v) * reach, c + (u - v) * reach, c + (u + v) * reach, c + (-u + v) * reach];
            for (j, other) in planes.iter().enumerate() {
                if j == k || poly.is_empty() {
                    continue;
                }
                poly = split(&poly, other).0;
            }
            if let Some(f) = polygon_if_any(poly, n, plane.dist) {
                faces.push(f);
            }
        }
        let bounds = Aabb::from_points(faces.iter().flat_map(|f| f.vertices.iter()));
        ConvexSolid { planes, faces, bounds }
    }

    /// An axis-aligned box.
    pub fn cuboid(lo: DVec3, hi: DVec3) -> ConvexSolid {
        ConvexSolid::new(vec![
            Plane { normal: -DVec3::X, dist: -lo.x },
            Plane { normal: DVec3::X, dist: hi.x },
            Plane { normal: -DVec3::Y, dist: -lo.y },
            Plane { normal: DVec3::Y, dist: hi.y },
            Plane { normal: -DVec3::Z, dist: -lo.z },
            Plane { normal: DVec3::Z, dist: hi.z },
        ])
    }

    /// Its faces.
    pub fn faces(&self) -> &[Polygon] {
        &self.faces
    }

    /// Its bounding box.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Whether `p` is inside or on the border.
    pub fn contains(&self, p: DVec3) -> bool {
        self.planes.iter().all(|pl| pl.distance(p) <= EPS)
    }

    /// Whether `p` is inside with at least `margin` to every plane.
    pub fn contains_with_margin(&self, p: DVec3, margin: f64) -> bool {
        self.planes.iter().all(|pl| pl.distance(p) <= -margin)
    }

    /// Volume (divergence theorem over the faces).
    pub fn volume(&self) -> f64 {
        self.faces.iter().map(|f| f.dist * f.area()).sum::<f64>() / 3.0
    }
}

fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    a.min.x <= b.max.x + EPS
        && b.min.x <= a.max.x + EPS
        && a.min.y <= b.max.y + EPS
        && b.min.y <= a.max.y + EPS
        && a.min.z <= b.max.z + EPS
        && b.min.z <= a.max.z + EPS
}

/// The union of convex solids, with its boundary as convex polygons (which may meet
/// in T-junctions: they tile the boundary but are not a conforming mesh).
#[derive(Clone, Debug, PartialEq)]
pub struct UnionSolid {
    /// The convex parts.
    pub parts: Vec<ConvexSolid>,
    /// The boundary of the union, normals pointing out.
    pub boundary: Vec<Polygon>,
}

impl UnionSolid {
    /// The union of `parts`. Faces of one part inside another are removed; where two
    /// parts share a face region the region is boundary once (same side) or not at all
    /// (the parts touch from opposite sides).
    pub fn new(parts: Vec<ConvexSolid>) -> UnionSolid {
        let mut boundary = Vec::new();
        for (i, part) in parts.iter().enumerate() {
            for face in part.faces() {
                let mut pieces = vec![face.vertices.clone()];
                for (j, other) in parts.iter().enumerate() {
                    if j == i || !overlaps(&part.bounds, &other.bounds) {
                        continue;
                    }
                    let mut next = Vec::new();
                    for piece in pieces {
                        subtract(piece, face, i, other, j, &mut next);
                    }
                    pieces = next;
                    if pieces.is_empty() {
                        break;
                    }
                }
                boundary.extend(pieces.into_iter().filter_map(|p| polygon_if_any(p, face.normal, face.dist)));
            }
        }
        UnionSolid { parts, boundary }
    }

    /// Enclosed volume.
    pub fn volume(&self) -> f64 {
        self.boundary.iter().map(|f| f.dist * f.area()).sum::<f64>() / 3.0
    }

    /// Surface area.
    pub fn area(&self) -> f64 {
        self.boundary.iter().map(Polygon::area).sum()
    }

    /// Whether `p` is inside (or on the border of) the union.
    pub fn contains(&self, p: DVec3) -> bool {
        self.parts.iter().any(|s| s.contains(p))
    }

    /// Bounding box.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for s in &self.parts {
            b.extend(s.bounds.min);
            b.extend(s.bounds.max);
        }
        b
    }

    /// The boundary as triangles (each convex polygon fanned from its first corner):
    /// the right area and volume, but T-junctions where polygons meet.
    pub fn triangles(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut v = Vec::new();
        let mut t = Vec::new();
        for f in &self.boundary {
            let base = v.len() as u32;
            v.extend_from_slice(&f.vertices);
            for k in 1..f.vertices.len() as u32 - 1 {
                t.push([base, base + k, base + k + 1]);
            }
        }
        (v, t)
    }
}

/// Push the parts of `piece` (lying on `face`, a face of part `i`) that are not
/// removed by part `j` onto `out`.
fn subtract(
    piece: Vec<DVec3>,
    face: &Polygon,
    i: usize,
    other: &ConvexSolid,
    j: usize,
    out: &mut Vec<Vec<DVec3>>,
) {
    let coplanar = other.planes.iter().position(|p| {
        p.normal.dot(face.normal).abs() > 1.0 - 1e-12
            && (p.dist * p.normal.dot(face.normal) - face.dist).abs() < EPS
    });
    if let Some(k) = coplanar {
        let same_side = other.planes[k].normal.dot(face.normal) > 0.0;
        // The same boundary region twice: the lower-numbered part keeps it.
        if same_side && j > i {
            out.push(piece);
            return;
        }
    }
    let mut rest = piece;
    for (k, plane) in other.planes.iter().enumerate() {
        if Some(k) == coplanar {
            continue;
        }
        let (inside, outside) = split(&rest, plane);
        if outside.len() >= 3 {
            out.push(outside);
        }
        rest = inside;
        if rest.len() < 3 {
            return;
        }
    }
    // What is left lies inside `other`: removed.
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_has_its_volume_and_area() {
        let b = ConvexSolid::cuboid(DVec3::new(-1.0, 0.0, 2.0), DVec3::new(3.0, 2.0, 5.0));
        assert_eq!(b.faces().len(), 6);
        assert!((b.volume() - 24.0).abs() < 1e-9);
        let u = UnionSolid::new(vec![b]);
        assert!((u.volume() - 24.0).abs() < 1e-9);
        assert!((u.area() - 2.0 * (8.0 + 12.0 + 6.0)).abs() < 1e-9);
    }

    #[test]
    fn crossing_and_touching_boxes() {
        // A plus sign: two 4 x 4 x 4 drifts crossing, 20 m long each.
        let a = ConvexSolid::cuboid(DVec3::new(-10.0, -2.0, 0.0), DVec3::new(10.0, 2.0, 4.0));
        let b = ConvexSolid::cuboid(DVec3::new(-2.0, -10.0, 0.0), DVec3::new(2.0, 10.0, 4.0));
        let u = UnionSolid::new(vec![a, b]);
        let v = 2.0 * 20.0 * 16.0 - 64.0;
        assert!((u.volume() - v).abs() < 1e-9, "{}", u.volume());
        // Floors and roofs: 2 * (2 * 80 - 16); walls: 8 arms of 8 m by 4 m, 4 end faces of 16.
        let area = 2.0 * (160.0 - 16.0) + 8.0 * 32.0 + 4.0 * 16.0;
        assert!((u.area() - area).abs() < 1e-9, "{}", u.area());
        // Two boxes touching face to face: one box of twice the length.
        let c = ConvexSolid::cuboid(DVec3::ZERO, DVec3::new(1.0, 1.0, 1.0));
        let d = ConvexSolid::cuboid(DVec3::new(1.0, 0.0, 0.0), DVec3::new(2.0, 1.0, 1.0));
        let u = UnionSolid::new(vec![c, d]);
        assert!((u.volume() - 2.0).abs() < 1e-9);
        assert!((u.area() - 10.0).abs() < 1e-9, "{}", u.area());
        assert!(u.contains(DVec3::new(1.5, 0.5, 0.5)) && !u.contains(DVec3::new(2.5, 0.5, 0.5)));
    }

    #[test]
    fn an_inclined_prism() {
        // Floor rising 1 in 4 along x, 4 m headroom, 4 m wide, 8 m long.
        let s = 0.25f64;
        let n = DVec3::new(s, 0.0, -1.0).normalize();
        let planes = vec![
            Plane { normal: -DVec3::X, dist: 0.0 },
            Plane { normal: DVec3::X, dist: 8.0 },
            Plane { normal: -DVec3::Y, dist: 0.0 },
            Plane { normal: DVec3::Y, dist: 4.0 },
            Plane { normal: n, dist: 0.0 },
            Plane { normal: -n, dist: 4.0 * n.z.abs() },
        ];
        let p = ConvexSolid::new(planes);
        assert_eq!(p.faces().len(), 6);
        assert!((p.volume() - 8.0 * 4.0 * 4.0).abs() < 1e-9, "{}", p.volume());
    }
}
