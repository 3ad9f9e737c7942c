//! map2dif's rules, as the writer keeps them.
//!
//! Read in map2dif's source (Torque Game Engine 1.5.1, `tools/map2dif`; its licence
//! does not let us ship it, and nothing of it is copied here). map2dif reads every side
//! of a piece as the plane through its three points, merges nearly equal planes, builds
//! each brush's faces from its planes, then a BSP. These are the steps that decide
//! whether a face comes out as written:
//!
//! | map2dif (file, function) | what it does | how the writer keeps it |
//! |---|---|---|
//! | `csgBrush.cc` `CSGPlane::construct` | plane of the three points by a determinant in absolute coordinates: its rounding grows with the cube of the coordinates | local origins keep pieces within +-4000 units; every side's plane is checked against its points ([`PRECISION`]), on the very doubles the text gives back |
//! | `editGeometry.cc` `insertPlaneEQ`, `calcHash` | a plane whose unit normal is within dot 0.99 of an earlier plane of its hash bucket and whose distance differs by less than 0.01 becomes that plane | within a piece, two sides within that tolerance are the same plane (the writer writes the later with the earlier's points: it snaps faces up to 1/16 map unit); a hidden side that is not turns about its edge or moves off; what is left goes to different pieces |
//! | `csgBrush.cc` `CSGBrush::selfClip`, `morianUtil.cc` `createBaseWinding` | a brush takes fewer than 64 planes; its corners are the triple intersections no plane has in front by more than 1e-5; each side needs 3 to 32 corners | every brush's corners are computed from the written text; brushes that fail (or sit within a margin of the 1e-5 test) are not written |
//! | `editGeometry.cc` `insertPoint` | points closer than 1e-5 are one point | distinct corners of a brush are kept 2e-4 apart or more |
//! | `bspNode.cc` `breakWindingS`, `morianUtil.cc` `clipWindingToPlaneFront` | a face lying on a plane of another index is clipped away on both sides (a winding with no point in front is emptied) | no face lies within 2e-4 of another plane of its piece, the same way |
//! | `exportGeometry.cc` `fillInLightmapInfo` | a drawn face's lightmap is at most 256 x 256 lumels | the piece's `light_geometry_scale` grows until every face fits |
//! | `exportGeometry.cc` `remapPlaneIndex` | plane indices have 15 bits | at most 32,767 planes a piece |

use crate::geom::DVec3;

/// `insertPlaneEQ`: normals closer than this dot product may merge.
pub const PLANE_DOT: f64 = 0.99;
/// `insertPlaneEQ`: distances closer than this (file units) may merge.
pub const PLANE_DIST: f64 = 0.01;
/// `gcPlaneDistanceEpsilon`: "on a plane", and the welding distance of points.
pub const POINT_EPS: f64 = 1e-5;
/// `MaxWindingPoints`: corners a side may have.
pub const MAX_WINDING: usize = 32;
/// `selfClip`'s buffer of 64: a brush must have fewer planes.
pub const MAX_BRUSH_PLANES: usize = 63;
/// `remapPlaneIndex`: planes a `.dif` can index.
pub const MAX_PLANES: usize = 32_767;
/// `fillInLightmapInfo`: lumels along each side of a face's lightmap.
pub const MAX_LIGHTMAP: u32 = 256;
/// `intersectPlanes`: three planes whose determinant is below this are parallel.
const PARALLEL_DET: f64 = 1e-7;

/// Margins the writer keeps around map2dif's tolerances (map2dif may compute with x87
/// extended precision; this model uses f64). Two planes that agree this well over
/// both faces are the same plane: merging them moves corners by less than half
/// map2dif's welding distance. The writer makes them the very same plane.
pub const SAME_PLANE: f64 = 2.5e-6;
/// Planes that agree this well are already written as one.
pub const IDENTICAL: f64 = 1e-9;
/// A face this close to another plane may be clipped away.
pub const ON_PLANE: f64 = 2e-4;
/// A corner this close to the 1e-5 "in front" test, or two corners this close, may
/// go either way in map2dif.
pub const FRAGILE: f64 = 2e-4;
/// Largest error allowed in map2dif's plane arithmetic (file units).
pub const PRECISION: f64 = 5e-7;
/// A nearly equal plane is snapped onto the one map2dif merges it into when that
/// moves its face by at most this many map units (1/16, 2 mm at 32 map units a metre)
/// and by at least [`SNAP_MIN`].
pub const SNAP: f64 = 1.0 / 16.0;
/// Smallest snapping move (file units), twice map2dif's welding distance: a face moved
/// less would leave its corners just outside the welding distance of its neighbours'.
pub const SNAP_MIN: f64 = 2e-5;

/// A plane as map2dif stores it: `n . x + d = 0`, `n` a unit normal out of the brush.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eq {
    /// Unit normal.
    pub n: DVec3,
    /// Offset.
    pub d: f64,
}

impl Eq {
    /// Signed distance (positive in front, outside the brush).
    #[inline]
    pub fn distance(&self, p: DVec3) -> f64 {
        self.n.dot(p) + self.d
    }
}

/// The plane map2dif computes from a side's three points (`CSGPlane::construct`: a
/// determinant expansion in absolute coordinates, then normalised), with its error
/// against the points' exact plane: at the points, or as far out as `radius` (the
/// largest coordinate of the piece, where a tilt of the normal moves the plane most).
/// `None` for collinear points.
pub fn construct(p: &[DVec3; 3], radius: f64) -> Option<(Eq, f64)> {
    let (a, b, c) = (p[0], p[1], p[2]);
    let nx = a.y * b.z - a.y * c.z + c.y * a.z - b.y * a.z + b.y * c.z - c.y * b.z;
    let ny = a.x * b.z - a.x * c.z + c.x * a.z - b.x * a.z + b.x * c.z - c.x * b.z;
    let nz = a.x * b.y - a.x * c.y + c.x * a.y - b.x * a.y + b.x * c.y - c.x * b.y;
    let det = a.x * b.y * c.z - a.x * b.z * c.y + a.y * b.z * c.x - a.y * b.x * c.z + a.z * b.x * c.y
        - a.z * b.y * c.x;
    let n = DVec3::new(-nx, ny, -nz);
    let len = n.length();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    let eq = Eq { n: n / len, d: det / len };
    // The same plane relative to the first point: what the three points mean.
    let e = (c - a).cross(b - a);
    let elen = e.length();
    if elen == 0.0 {
        return None;
    }
    let en = e / elen;
    let reach = a.abs().max(b.abs()).max(c.abs()).max_element().max(radius).max(1.0);
    let error = (eq.d + en.dot(a)).abs() + (eq.n - en).length() * reach;
    Some((eq, error))
}

/// `calcHash(normal, dist)`: map2dif's plane bucket. Only planes of one bucket merge.
#[inline]
pub fn bucket(e: &Eq) -> u32 {
    let (mul, r) = hash_parts(e);
    ((mul * r) as u64 % (1 << 12)) as u32
}

/// `calcHash`'s two factors: the largest normal component and the offset, each
/// rounded to hundredths (`floor(x * 100 + 0.5) / 100`; the values are not negative,
/// so the floor is a truncation).
#[inline]
fn hash_parts(e: &Eq) -> (f64, f64) {
    let mul = hash_mul(e.n);
    let r = (e.d.abs() * 100.0 + 0.5) as u64 as f64 / 100.0;
    (mul, r)
}

/// `calcHash`'s first factor: the largest component of normal `n`, rounded to hundredths.
#[inline]
pub fn hash_mul(n: DVec3) -> f64 {
    let m = n.x.abs().max(n.y.abs()).max(n.z.abs());
    (m * 100.0 + 0.5) as u64 as f64 / 100.0
}

/// [`bucket`] of a plane whose normal gives `mul` ([`hash_mul`]) and whose offset's
/// magnitude times 100 is `d100` (`|d| * 100`).
#[inline]
pub fn bucket_of(mul: f64, d100: f64) -> u32 {
    let r = (d100 + 0.5) as u64 as f64 / 100.0;
    ((mul * r) as u64 % (1 << 12)) as u32
}

/// Whether [`bucket`] of `e` is near a rounding boundary of map2dif's hash, where its
/// arithmetic (perhaps x87 extended precision) could put it in the next bucket.
pub fn bucket_uncertain(e: &Eq) -> bool {
    // Values landing exactly on a boundary are exact in any precision.
    let near = |x: f64| {
        let f = x - x as u64 as f64;
        f != 0.0 && (f < 1e-7 || f > 1.0 - 1e-7)
    };
    let m = e.n.x.abs().max(e.n.y.abs()).max(e.n.z.abs());
    let (mul, r) = hash_parts(e);
    near(m * 100.0 + 0.5) || near(e.d.abs() * 100.0 + 0.5) || near(mul * r)
}

/// Why a brush cannot be written as it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flaw {
    /// Three collinear points on a side (`constructBrushPlane`).
    Degenerate,
    /// map2dif's arithmetic moves a side's plane by more than [`PRECISION`].
    Precision,
    /// 64 planes or more.
    TooManyPlanes,
    /// A side with fewer than 3 corners.
    FewCorners,
    /// A side with more than 32 corners.
    ManyCorners,
    /// A corner or a pair of corners inside the margin of map2dif's 1e-5 tests.
    Fragile,
    /// Two of its own sides on nearly one plane.
    SelfConflict,
}

impl Flaw {
    /// What is wrong, in a few words.
    pub fn describe(self) -> &'static str {
        match self {
            Flaw::Degenerate => "three points of a side on one line",
            Flaw::Precision => "map2dif's plane arithmetic moves a side",
            Flaw::TooManyPlanes => "64 planes or more",
            Flaw::FewCorners => "a side with fewer than 3 corners",
            Flaw::ManyCorners => "a side with more than 32 corners",
            Flaw::Fragile => "a corner at map2dif's 1e-5 tolerance",
            Flaw::SelfConflict => "two of its sides on nearly one plane",
        }
    }
}

/// `intersectPlanes` + `selfClip` + `createBaseWinding`'s counts on one brush's planes:
/// its corners appended to `pts`, with a bit per side each lies on appended to `on`,
/// or the flaw that stops map2dif (or comes within the margins of its tests). On a
/// flaw the vectors are left as they came.
pub fn corners(eqs: &[Eq], pts: &mut Vec<DVec3>, on: &mut Vec<u64>) -> Result<(), Flaw> {
    let n = eqs.len();
    if n > MAX_BRUSH_PLANES {
        return Err(Flaw::TooManyPlanes);
    }
    let base = pts.len();
    let result = corners_at(eqs, base, pts, on);
    if result.is_err() {
        pts.truncate(base);
        on.truncate(base);
    }
    result
}

fn corners_at(eqs: &[Eq], base: usize, pts: &mut Vec<DVec3>, on: &mut Vec<u64>) -> Result<(), Flaw> {
    let n = eqs.len();
    // Cross products of every pair, once.
    let mut cross = [[DVec3::ZERO; 8]; 8];
    let small = n <= 8;
    if small {
        for j in 0..n {
            for k in j + 1..n {
                cross[j][k] = eqs[j].n.cross(eqs[k].n);
            }
        }
    }
    let cr = |j: usize, k: usize| if small { cross[j][k] } else { eqs[j].n.cross(eqs[k].n) };
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let jk = cr(j, k);
                let det = eqs[i].n.dot(jk);
                if det.abs() < PARALLEL_DET {
                    continue;
                }
                // n_i . x = -d_i for the three planes.
                let p = (jk * -eqs[i].d - cr(i, k) * -eqs[j].d + cr(i, j) * -eqs[k].d) / det;
                let mut worst = f64::NEG_INFINITY;
                for (l, e) in eqs.iter().enumerate() {
                    if l != i && l != j && l != k {
                        worst = worst.max(e.distance(p));
                    }
                }
                if worst > POINT_EPS {
                    if worst < FRAGILE {
                        return Err(Flaw::Fragile);
                    }
                    continue;
                }
                if worst > POINT_EPS * 0.1 {
                    return Err(Flaw::Fragile);
                }
                let bits = (1u64 << i) | (1 << j) | (1 << k);
                let mut found = false;
                for at in base..pts.len() {
                    let d2 = pts[at].distance_squared(p);
                    if d2 < FRAGILE * FRAGILE {
                        if d2 >= (POINT_EPS * 0.1) * (POINT_EPS * 0.1) {
                            return Err(Flaw::Fragile);
                        }
                        on[at] |= bits;
                        found = true;
                        break;
                    }
                }
                if !found {
                    pts.push(p);
                    on.push(bits);
                }
            }
        }
    }
    for s in 0..n {
        let count = on[base..].iter().filter(|m| *m & (1 << s) != 0).count();
        if count < 3 {
            return Err(Flaw::FewCorners);
        }
        if count > MAX_WINDING {
            return Err(Flaw::ManyCorners);
        }
    }
    Ok(())
}

/// `fillInLightmapInfo`: the lumels of a face along the two axes it is projected on.
pub fn lightmap_size(points: impl Iterator<Item = DVec3> + Clone, normal: DVec3, lumel: f64) -> [u32; 2] {
    let a = normal.abs();
    let axes = if a.x >= a.y && a.x >= a.z {
        [1, 2]
    } else if a.y >= a.z {
        [0, 2]
    } else {
        [0, 1]
    };
    axes.map(|axis| {
        let lo = points.clone().map(|p| p[axis]).fold(f64::INFINITY, f64::min) / lumel;
        let hi = points.clone().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max) / lumel;
        let start = if lo - lo.floor() < 0.5 { (lo - 1.0).floor() } else { lo.floor() };
        let end = if hi.ceil() - hi < 0.5 { (hi + 1.0).ceil() } else { hi.ceil() };
        (end - start + 0.5).max(0.0) as u32
    })
}

/// The planes of a group in map2dif's buckets (`calcHash`), each bucket a chain
/// searched newest first as `insertPlaneEQ` does; every plane is stored with its
/// negation (entries `2i` and `2i + 1`) and the side that wrote it. An entry's plane,
/// link and owner are stored together: a chain's walk reads one place an entry.
#[derive(Clone, Debug)]
pub struct Table {
    heads: Vec<u32>,
    entries: Vec<Entry>,
}

/// One entry of a [`Table`]: its plane, the next entry of its bucket, the side that
/// wrote it.
#[derive(Clone, Copy, Debug)]
struct Entry {
    eq: Eq,
    next: u32,
    owner: u32,
}

impl Default for Table {
    fn default() -> Self {
        Table { heads: vec![u32::MAX; 1 << 12], entries: Vec::new() }
    }
}

impl Table {
    /// The entry `insertPlaneEQ` returns for `e`, if an earlier plane takes it.
    pub fn lookup(&self, e: &Eq) -> Option<u32> {
        self.chain(bucket(e)).find(|&i| {
            let q = &self.entries[i as usize].eq;
            e.n.dot(q.n) > PLANE_DOT && (e.d - q.d).abs() < PLANE_DIST
        })
    }

    /// The entries of bucket `b`, newest first.
    pub fn chain(&self, b: u32) -> impl Iterator<Item = u32> + '_ {
        let mut i = self.heads[(b % (1 << 12)) as usize];
        std::iter::from_fn(move || {
            if i == u32::MAX {
                return None;
            }
            let cur = i;
            i = self.entries[i as usize].next;
            Some(cur)
        })
    }

    /// Add `e` (and its negation), written by side `owner`.
    pub fn insert(&mut self, e: Eq, owner: u32) {
        let i = self.entries.len() as u32;
        for (k, eq) in [e, Eq { n: -e.n, d: -e.d }].into_iter().enumerate() {
            let h = bucket(&eq) as usize;
            self.entries.push(Entry { eq, next: self.heads[h], owner });
            self.heads[h] = i + k as u32;
        }
    }

    /// The plane of entry `i`.
    pub fn eq(&self, i: u32) -> Eq {
        self.entries[i as usize].eq
    }

    /// The side that wrote entry `i`, and whether the entry is its negation.
    pub fn owner(&self, i: u32) -> (u32, bool) {
        (self.entries[i as usize].owner, i & 1 == 1)
    }
}

/// The buckets to search for planes near `e` whose faces may meet it: its own and
/// `reach` (offset units) either side, and those map2dif's arithmetic might give it
/// instead (see [`bucket_uncertain`]).
pub fn buckets_near(e: &Eq, reach: f64, out: &mut Vec<u32>) {
    out.clear();
    let (mul, r) = hash_parts(e);
    let span = (reach * mul).ceil().clamp(1.0, 64.0) as i64;
    let centre = (mul * r) as i64;
    for b in centre - span..=centre + span {
        out.push(b.rem_euclid(1 << 12) as u32);
    }
    if bucket_uncertain(e) {
        for dm in [-0.01, 0.01] {
            for dr in [-0.01, 0.0, 0.01] {
                let v = ((mul + dm) * (r + dr)).max(0.0) as i64;
                out.push(v.rem_euclid(1 << 12) as u32);
            }
        }
        out.sort_unstable();
        out.dedup();
    } else if span * 2 + 1 > 1 << 12 {
        out.sort_unstable();
        out.dedup();
    }
}

/// Greedy layers: each brush (in group order) takes the lowest layer that holds none
/// of the earlier brushes it conflicts with. `skip` brushes get `u32::MAX`.
pub fn layers(count: usize, pairs: &[(u32, u32)], skip: &[bool]) -> Vec<u32> {
    let mut layer = vec![0u32; count];
    let mut earlier: Vec<Vec<u32>> = vec![Vec::new(); count];
    for &(a, b) in pairs {
        earlier[b as usize].push(a);
    }
    let mut taken = Vec::new();
    for b in 0..count {
        if skip[b] {
            layer[b] = u32::MAX;
            continue;
        }
        taken.clear();
        taken.extend(earlier[b].iter().map(|&a| layer[a as usize]).filter(|&l| l != u32::MAX));
        taken.sort_unstable();
        taken.dedup();
        let mut l = 0;
        for &t in &taken {
            if t == l {
                l += 1;
            } else if t > l {
                break;
            }
        }
        layer[b] = l;
    }
    layer
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// The six planes of a box, outward.
    fn box_eqs(lo: DVec3, hi: DVec3) -> Vec<Eq> {
        vec![
            Eq { n: -DVec3::X, d: lo.x },
            Eq { n: DVec3::X, d: -hi.x },
            Eq { n: -DVec3::Y, d: lo.y },
            Eq { n: DVec3::Y, d: -hi.y },
            Eq { n: -DVec3::Z, d: lo.z },
            Eq { n: DVec3::Z, d: -hi.z },
        ]
    }

    fn count(on: &[u64], s: usize) -> usize {
        on.iter().filter(|m| *m & (1 << s) != 0).count()
    }

    #[test]
    fn construct_matches_the_outward_normal() {
        // +z side, clockwise seen from above: normal (p2-p0) x (p1-p0) = +z.
        let p = [v(0.0, 0.0, 16.0), v(0.0, 32.0, 16.0), v(64.0, 0.0, 16.0)];
        let (e, err) = construct(&p, 0.0).unwrap();
        assert!((e.n - DVec3::Z).length() < 1e-15);
        assert_eq!(e.d, -16.0);
        assert!(err < 1e-12);
        assert!(construct(&[v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), v(2.0, 2.0, 2.0)], 0.0).is_none());
    }

    #[test]
    fn construct_loses_precision_far_out() {
        let o = 60_000.3;
        let p = [v(o, o, o + 0.7), v(o, o + 0.7, o + 0.7), v(o + 0.7, o, o + 0.7)];
        let (_, err) = construct(&p, 0.0).unwrap();
        assert!(err > PRECISION, "{err}");
    }

    #[test]
    fn a_box_has_four_corners_a_side() {
        let (mut pts, mut on) = (vec![DVec3::ONE], vec![0]);
        corners(&box_eqs(v(0.0, 0.0, 0.0), v(4.0, 2.0, 1.0)), &mut pts, &mut on).unwrap();
        assert_eq!(pts.len(), 9, "appended after what was there");
        for s in 0..6 {
            assert_eq!(count(&on[1..], s), 4);
        }
        assert!(pts[1..].contains(&v(4.0, 2.0, 1.0)));
    }

    #[test]
    fn a_plane_that_misses_the_brush_has_no_corners() {
        let (mut pts, mut on) = (Vec::new(), Vec::new());
        let mut eqs = box_eqs(v(0.0, 0.0, 0.0), v(4.0, 2.0, 1.0));
        eqs.push(Eq { n: DVec3::Z, d: -5.0 });
        assert_eq!(corners(&eqs, &mut pts, &mut on), Err(Flaw::FewCorners));
        assert!(pts.is_empty() && on.is_empty(), "left as they came");
        // Touching the box along an edge only: two corners.
        let mut eqs = box_eqs(v(0.0, 0.0, 0.0), v(4.0, 2.0, 1.0));
        let n = v(1.0, 0.0, 1.0).normalize();
        eqs.push(Eq { n, d: -n.dot(v(4.0, 0.0, 1.0)) });
        assert_eq!(corners(&eqs, &mut pts, &mut on), Err(Flaw::FewCorners));
    }

    #[test]
    fn a_corner_on_the_edge_of_the_test_is_fragile() {
        // A cut through the box's corner (4, 2, 1) missing it by 5e-5.
        let mut eqs = box_eqs(v(0.0, 0.0, 0.0), v(4.0, 2.0, 1.0));
        let n = v(1.0, 1.0, 1.0).normalize();
        eqs.push(Eq { n, d: -n.dot(v(4.0, 2.0, 1.0)) + 5e-5 });
        assert_eq!(corners(&eqs, &mut Vec::new(), &mut Vec::new()), Err(Flaw::Fragile));
    }

    #[test]
    fn lightmap_size_counts_lumels_with_borders() {
        let square = [v(0.0, 0.0, 0.0), v(320.0, 0.0, 0.0), v(320.0, 320.0, 0.0), v(0.0, 320.0, 0.0)];
        // 10 lumels of 32 plus a border each side.
        assert_eq!(lightmap_size(square.iter().copied(), DVec3::Z, 32.0), [12, 12]);
        assert_eq!(lightmap_size(square.iter().copied(), DVec3::Z, 64.0), [7, 7]);
    }

    #[test]
    fn the_table_merges_as_map2dif_does() {
        let mut t = Table::default();
        let a = Eq { n: DVec3::Z, d: -16.0 };
        t.insert(a, 7);
        // 0.004 higher: merged; its negation finds the negated entry.
        assert_eq!(t.lookup(&Eq { n: DVec3::Z, d: -16.004 }), Some(0));
        assert_eq!(t.lookup(&Eq { n: -DVec3::Z, d: 16.004 }), Some(1));
        assert_eq!(t.owner(1), (7, true));
        // 0.02 higher, or 10 degrees off: not merged.
        assert_eq!(t.lookup(&Eq { n: DVec3::Z, d: -16.02 }), None);
        let n = v(0.0, (10f64).to_radians().sin(), (10f64).to_radians().cos());
        assert_eq!(t.lookup(&Eq { n, d: -16.0 }), None);
        let mut b = Vec::new();
        buckets_near(&a, 0.5, &mut b);
        assert_eq!(b, vec![15, 16, 17]);
    }

    #[test]
    fn layers_are_greedy_and_skip_flawed_brushes() {
        let pairs = vec![(0, 1), (0, 2), (1, 2), (2, 3)];
        assert_eq!(layers(5, &pairs, &[false; 5]), vec![0, 1, 2, 0, 0]);
        assert_eq!(layers(4, &pairs, &[false, true, false, false]), vec![0, u32::MAX, 1, 0]);
    }
}
