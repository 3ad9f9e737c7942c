//! An independent model of what Torque's `map2dif` (Torque Game Engine 1.5.1,
//! `tools/map2dif`) does with a Valve 220 piece before its BSP, and the rules a piece
//! must keep so that every face comes out as written.
//!
//! Written from reading map2dif's source (its licence does not let us ship it; no
//! code is taken). Each rule names the function it models:
//! - `EditGeometry::parseMapFile`: an entity's first key is `classname`; the
//!   worldspawn's brushes are structural, a `detail` entity's detail, a `portal`'s portals.
//! - `WorldSpawnEntity::parseEntityDescription`: `U32(geometry_scale)` must be a power
//!   of two; `light_geometry_scale` is the lumel size, kept as a `U32`.
//! - `CSGPlane::construct` + `EditGeometry::insertPlaneEQ`: the plane through the three
//!   points (a determinant expansion in absolute coordinates), normalised, then merged
//!   into an earlier plane of the same hash bucket (`calcHash(normal, dist)`) when the
//!   normals' dot product exceeds 0.99 and the distances differ by less than 0.01.
//! - `CSGBrush::disambiguate`: two sides on one plane keep one; different textures make
//!   the brush "ambiguous".
//! - `CSGBrush::selfClip`: fewer than 64 planes a brush; every triple of planes meets
//!   (`|det| >= 1e-7`) in a corner kept when no plane has it in front by more than
//!   `gcPlaneDistanceEpsilon` (1e-5); `EditGeometry::insertPoint` welds points closer than
//!   1e-5 across the whole piece; `createBaseWinding` needs 3 to 32 corners a side and
//!   gift-wraps them. A brush that fails is dropped and leaves its corners in
//!   selfClip's static lists, so the brushes after it get wrong windings.
//! - `EditBSPNode::breakWindingS` + `clipWindingToPlaneFront`: a face crossing a BSP
//!   node whose plane is not its own is clipped to both sides; a winding with no point
//!   in front (all within 1e-5) is emptied on both, so a face lying on another plane
//!   of the piece vanishes.
//! - `EditGeometry::fillInLightmapInfo`: a drawn face's lightmap is at most 256 x 256 lumels.
//! - `EditGeometry::remapPlaneIndex`: fewer than 32,768 planes (15-bit indices).
//! - `EditGeometry::markEmptyZones` + `createBrushSurfaces`: faces are drawn only in zone 0
//!   (the outside) or a zone with a portal; with no structural brush there is one zone.
//!
//! Around each of map2dif's tolerances the model keeps a margin (map2dif may run with
//! x87 extended precision; these are f64), and it reports what falls inside it.

#![allow(dead_code)] // each test uses a part

use quarry_core::DVec3;
use quarry_core::write::quake3::{ParsedBrush, parse_map};
use std::collections::HashMap;
use std::fmt;

/// map2dif's constants.
pub const PLANE_DOT: f64 = 0.99;
/// Largest distance difference of two merged planes (map units of the file).
pub const PLANE_DIST: f64 = 0.01;
/// `gcPlaneDistanceEpsilon`: "on a plane" and point welding.
pub const POINT_EPS: f64 = 1e-5;
/// `MaxWindingPoints`.
pub const MAX_WINDING: usize = 32;
/// `selfClip`'s `VectorBufferSize`: planes a brush must stay under.
pub const BRUSH_PLANES_BELOW: usize = 64;
/// Planes a `.dif` can index.
pub const MAX_PLANES: usize = 32_767;
/// Lumels a lightmap side.
pub const MAX_LIGHTMAP: u32 = 256;
/// `intersectPlanes`: determinants below this are parallel planes.
const PARALLEL_DET: f64 = 1e-7;

/// Margins of this model around map2dif's tolerances.
/// Two planes agreeing this well over both faces are the same plane: merging them
/// moves corners by under half the welding distance.
pub const SAME_PLANE: f64 = 5e-6;
/// A corner this close to map2dif's "in front" threshold may go either way.
pub const FRAGILE_LOW: f64 = 1e-6;
/// Upper end of the fragile band.
pub const FRAGILE_HIGH: f64 = 1e-4;
/// A face this close to another plane may be clipped away.
pub const ON_PLANE: f64 = 1e-4;
/// Faces narrower than this (file units) are not searched for other planes they lie on.
const MIN_FACE: f64 = 0.1;
/// A plane whose map2dif distance is off its exact value by more than this.
pub const PRECISION: f64 = 1e-6;

/// One broken rule, with the brush (0-based, in file order) and side it is on.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// An entity whose first key is not `classname` (map2dif stops parsing).
    FirstKey { entity: usize, key: String },
    /// `geometry_scale` or `light_geometry_scale` missing, not a number or not usable.
    Scale { key: &'static str, value: String },
    /// A brush outside a `detail` entity: map2dif makes zones from it and drops faces in
    /// zones with no portal to the outside.
    Structural { brush: usize, entity: String },
    /// A side that is not Valve 220 (`[ u ] [ v ] rot sx sy`, non-zero scales).
    Dialect { brush: usize, side: usize },
    /// Three collinear points: `constructBrushPlane` stops ("degenerate plane").
    Degenerate { brush: usize, side: usize },
    /// map2dif's own arithmetic puts the plane this far from the three points.
    Precision { brush: usize, side: usize, error: f64 },
    /// map2dif merges this side's plane into a different one: the face is built on it.
    Merged { brush: usize, side: usize, into: (usize, usize), dot: f64, dist: f64, deviation: f64 },
    /// Two different planes within map2dif's merge tolerance that its hash may not keep
    /// apart (one bucket, or a bucket at a rounding boundary).
    NearPlanes { brush: usize, side: usize, other: (usize, usize), dot: f64, dist: f64 },
    /// Two sides of one brush on one plane.
    Ambiguous { brush: usize, side: usize, other: usize },
    /// 64 planes or more in one brush.
    BrushPlanes { brush: usize, planes: usize },
    /// A side with fewer than 3 corners ("Bad face on brush. < 3 points").
    FewCorners { brush: usize, side: usize, corners: usize },
    /// A side with more than 32 corners ("> 32 points").
    ManyCorners { brush: usize, side: usize, corners: usize },
    /// The gift wrap of a side's corners found no next point.
    Winding { brush: usize, side: usize },
    /// A corner within the margin of map2dif's "in front" test.
    FragileCorner { brush: usize, planes: [usize; 3], distance: f64 },
    /// Two corners of one side closer than the margin above the weld distance.
    FragileWeld { brush: usize, side: usize, distance: f64 },
    /// A face lying (within the margin above 1e-5) on a plane of the piece other than
    /// its own: the BSP clips it away.
    OnOtherPlane { brush: usize, side: usize, other: (usize, usize), distance: f64 },
    /// A drawn face whose lightmap exceeds 256 lumels.
    Lightmap { brush: usize, side: usize, size: [u32; 2] },
    /// More planes than a `.dif` indexes.
    PiecePlanes { planes: usize },
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Violation::FirstKey { entity, key } => {
                write!(f, "entity {entity}: first key `{key}`, not classname (parseMapFile)")
            }
            Violation::Scale { key, value } => write!(f, "worldspawn `{key}` is `{value}`"),
            Violation::Structural { brush, entity } => {
                write!(f, "brush {brush}: structural ({entity}); its zones may drop faces (markEmptyZones)")
            }
            Violation::Dialect { brush, side } => write!(f, "brush {brush} side {side}: not Valve 220"),
            Violation::Degenerate { brush, side } => {
                write!(f, "brush {brush} side {side}: collinear points (constructBrushPlane)")
            }
            Violation::Precision { brush, side, error } => {
                write!(
                    f,
                    "brush {brush} side {side}: map2dif's plane is {error:e} off its points (CSGPlane::construct)"
                )
            }
            Violation::Merged { brush, side, into, dot, dist, deviation } => write!(
                f,
                "brush {brush} side {side}: merged into brush {} side {} (dot {dot:.6}, distance {dist:e}, \
                 moves the face {deviation:e}) (insertPlaneEQ)",
                into.0, into.1
            ),
            Violation::NearPlanes { brush, side, other, dot, dist } => write!(
                f,
                "brush {brush} side {side}: within merge tolerance of brush {} side {} (dot {dot:.6}, distance {dist:e}) but kept apart",
                other.0, other.1
            ),
            Violation::Ambiguous { brush, side, other } => {
                write!(f, "brush {brush}: sides {other} and {side} on one plane (disambiguate)")
            }
            Violation::BrushPlanes { brush, planes } => {
                write!(f, "brush {brush}: {planes} planes (selfClip takes < 64)")
            }
            Violation::FewCorners { brush, side, corners } => {
                write!(f, "brush {brush} side {side}: {corners} corners (createBaseWinding: < 3 points)")
            }
            Violation::ManyCorners { brush, side, corners } => {
                write!(f, "brush {brush} side {side}: {corners} corners (createBaseWinding: > 32 points)")
            }
            Violation::Winding { brush, side } => write!(f, "brush {brush} side {side}: gift wrap fails"),
            Violation::FragileCorner { brush, planes, distance } => write!(
                f,
                "brush {brush}: corner of sides {planes:?} is {distance:e} in front of another side (selfClip's 1e-5 test)"
            ),
            Violation::FragileWeld { brush, side, distance } => {
                write!(
                    f,
                    "brush {brush} side {side}: two corners {distance:e} apart (insertPoint welds under 1e-5)"
                )
            }
            Violation::OnOtherPlane { brush, side, other, distance } => write!(
                f,
                "brush {brush} side {side}: lies within {distance:e} of the plane of brush {} side {} (breakWindingS clips it away)",
                other.0, other.1
            ),
            Violation::Lightmap { brush, side, size } => {
                write!(f, "brush {brush} side {side}: lightmap {} x {} lumels (max 256)", size[0], size[1])
            }
            Violation::PiecePlanes { planes } => write!(f, "{planes} planes (a .dif indexes 32767)"),
        }
    }
}

/// What the model found in one piece.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub brushes: usize,
    pub detail: usize,
    pub sides: usize,
    /// Unique planes after map2dif's merge.
    pub planes: usize,
    /// Sides whose plane map2dif merged into the same plane written by another side.
    pub same_plane_merges: usize,
    /// Pairs of sides on the same plane that the hash keeps as two planes (harmless).
    pub same_plane_kept_apart: usize,
    /// Corners after welding.
    pub points: usize,
    /// Largest coordinate magnitude in the file.
    pub max_coordinate: f64,
    pub geometry_scale: f64,
    /// Sides by texture name.
    pub textures: std::collections::BTreeMap<String, usize>,
    /// The piece's corners after welding (file units).
    pub corners: Vec<DVec3>,
    /// The corners of its drawn (not `NULL`) faces, a face after another.
    pub drawn_corners: Vec<DVec3>,
    /// Per drawn corner: its brush and side (0-based, in file order).
    pub drawn_sides: Vec<(usize, usize)>,
    pub violations: Vec<Violation>,
}

impl Report {
    /// The first `n` violations, one a line.
    pub fn summary(&self, n: usize) -> String {
        let mut s = format!("{} violations", self.violations.len());
        for v in self.violations.iter().take(n) {
            s.push_str("\n  ");
            s.push_str(&v.to_string());
        }
        s
    }
}

/// A plane as map2dif stores it: `normal . x + dist = 0`, normal out of the brush.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Eq {
    n: DVec3,
    d: f64,
}

impl Eq {
    fn distance(&self, p: DVec3) -> f64 {
        self.n.dot(p) + self.d
    }
    fn neg(self) -> Eq {
        Eq { n: -self.n, d: -self.d }
    }
}

/// `CSGPlane::construct`: the plane of three points by the determinant expansion in
/// absolute coordinates (its rounding grows with the cube of the coordinates), then
/// normalised as `insertPlaneEQ` does. `None` for collinear points.
fn construct(p: &[DVec3; 3]) -> Option<Eq> {
    let (a, b, c) = (p[0], p[1], p[2]);
    let nx = a.y * b.z - a.y * c.z + c.y * a.z - b.y * a.z + b.y * c.z - c.y * b.z;
    let ny = a.x * b.z - a.x * c.z + c.x * a.z - b.x * a.z + b.x * c.z - c.x * b.z;
    let nz = a.x * b.y - a.x * c.y + c.x * a.y - b.x * a.y + b.x * c.y - c.x * b.y;
    let d = a.x * b.y * c.z - a.x * b.z * c.y + a.y * b.z * c.x - a.y * b.x * c.z + a.z * b.x * c.y
        - a.z * b.y * c.x;
    let n = DVec3::new(-nx, ny, -nz);
    if n == DVec3::ZERO {
        return None;
    }
    let len = n.length();
    Some(Eq { n: n / len, d: d / len })
}

/// The same plane computed relative to the first point (what the points mean).
fn exact(p: &[DVec3; 3]) -> Option<Eq> {
    let n = (p[2] - p[0]).cross(p[1] - p[0]);
    let len = n.length();
    if len == 0.0 {
        return None;
    }
    let n = n / len;
    Some(Eq { n, d: -n.dot(p[0]) })
}

/// `calcHash(normal, dist)`: the bucket of map2dif's plane table.
fn plane_hash(e: &Eq) -> u32 {
    let mul = e.n.x.abs().max(e.n.y.abs()).max(e.n.z.abs());
    let mul = (mul * 100.0 + 0.5).floor() / 100.0;
    let val = mul * ((e.d.abs() * 100.0 + 0.5).floor() / 100.0);
    (val as u32) % (1 << 12)
}

/// Whether `plane_hash` of `e` sits so near a rounding boundary of the hash that
/// map2dif's arithmetic might put it in the next bucket.
fn hash_uncertain(e: &Eq) -> bool {
    let edge = |x: f64| x != x.round() && (x - x.round()).abs() < 1e-7;
    let m = e.n.x.abs().max(e.n.y.abs()).max(e.n.z.abs());
    let r = (e.d.abs() * 100.0 + 0.5).floor() / 100.0;
    edge(m * 100.0 + 0.5) || edge(e.d.abs() * 100.0 + 0.5) || edge((m * 100.0 + 0.5).floor() / 100.0 * r)
}

/// Cell of the near-plane grid: normals closer than dot 0.99 differ by < 0.1415 in
/// every component, distances by < 0.01.
fn near_key(e: &Eq) -> [i64; 4] {
    [
        (e.n.x / 0.15).floor() as i64,
        (e.n.y / 0.15).floor() as i64,
        (e.n.z / 0.15).floor() as i64,
        (e.d / PLANE_DIST).floor() as i64,
    ]
}

fn mergeable(a: &Eq, b: &Eq) -> bool {
    a.n.dot(b.n) > PLANE_DOT && (a.d - b.d).abs() < PLANE_DIST
}

/// map2dif's plane table: entry `2i` as inserted, `2i + 1` its negation.
struct Planes {
    eqs: Vec<Eq>,
    /// The side that wrote each plane pair.
    owner: Vec<(usize, usize)>,
    chains: HashMap<u32, Vec<u32>>,
    grid: HashMap<[i64; 4], Vec<u32>>,
}

impl Planes {
    fn new() -> Planes {
        Planes { eqs: Vec::new(), owner: Vec::new(), chains: HashMap::new(), grid: HashMap::new() }
    }

    /// What `insertPlaneEQ` returns for `e`: an earlier entry of the same hash chain
    /// (newest first) within tolerance, else a new pair.
    fn lookup(&self, e: &Eq) -> Option<u32> {
        let chain = self.chains.get(&plane_hash(e))?;
        chain.iter().rev().copied().find(|&i| mergeable(e, &self.eqs[i as usize]))
    }

    /// Every entry within tolerance, whatever its hash.
    fn near(&self, e: &Eq) -> Vec<u32> {
        let k = near_key(e);
        let mut out = Vec::new();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for dd in -1..=1 {
                        if let Some(v) = self.grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz, k[3] + dd]) {
                            out.extend(v.iter().copied().filter(|&i| mergeable(e, &self.eqs[i as usize])));
                        }
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    fn insert(&mut self, e: Eq, owner: (usize, usize)) -> u32 {
        let i = self.eqs.len() as u32;
        for (idx, eq) in [(i, e), (i + 1, e.neg())] {
            self.eqs.push(eq);
            self.chains.entry(plane_hash(&eq)).or_default().push(idx);
            self.grid.entry(near_key(&eq)).or_default().push(idx);
        }
        self.owner.push(owner);
        i
    }
}

/// map2dif's piece-wide point table (`insertPoint`): points closer than 1e-5 are one.
struct Points {
    pts: Vec<DVec3>,
    grid: HashMap<[i64; 3], Vec<u32>>,
}

const POINT_CELL: f64 = 1e-3;

impl Points {
    fn new() -> Points {
        Points { pts: Vec::new(), grid: HashMap::new() }
    }

    fn key(p: DVec3) -> [i64; 3] {
        [
            (p.x / POINT_CELL).floor() as i64,
            (p.y / POINT_CELL).floor() as i64,
            (p.z / POINT_CELL).floor() as i64,
        ]
    }

    fn insert(&mut self, p: DVec3) -> u32 {
        let k = Self::key(p);
        let mut best: Option<u32> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = self.grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &i in v {
                            let q = self.pts[i as usize];
                            let d = q - p;
                            if d.x.abs() < POINT_EPS
                                && d.y.abs() < POINT_EPS
                                && d.z.abs() < POINT_EPS
                                && d.length() < POINT_EPS
                                && best.is_none_or(|b| i < b)
                            {
                                best = Some(i);
                            }
                        }
                    }
                }
            }
        }
        if let Some(b) = best {
            return b;
        }
        let i = self.pts.len() as u32;
        self.pts.push(p);
        self.grid.entry(k).or_default().push(i);
        i
    }
}

/// `intersectPlanes`: the corner of three planes, `None` when nearly parallel.
fn intersect(a: &Eq, b: &Eq, c: &Eq) -> Option<DVec3> {
    let det = a.n.dot(b.n.cross(c.n));
    if det.abs() < PARALLEL_DET {
        return None;
    }
    // n_i . x = -d_i
    let x = (b.n.cross(c.n) * -a.d + c.n.cross(a.n) * -b.d + a.n.cross(b.n) * -c.d) / det;
    Some(x)
}

/// Corners of one brush: for each plane, the corners on it (in the order found).
/// `fragile` collects triples whose corner sits in the margin of the 1e-5 test.
fn corners(
    planes: &[Eq],
    mut weld: impl FnMut(DVec3) -> u32,
    fragile: &mut Vec<([usize; 3], f64)>,
) -> Vec<Vec<u32>> {
    let n = planes.len();
    let mut on: Vec<Vec<u32>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(p) = intersect(&planes[i], &planes[j], &planes[k]) else { continue };
                let mut worst = f64::NEG_INFINITY;
                for (l, pl) in planes.iter().enumerate() {
                    if l != i && l != j && l != k {
                        worst = worst.max(pl.distance(p));
                    }
                }
                if worst > FRAGILE_LOW && worst < FRAGILE_HIGH {
                    fragile.push(([i, j, k], worst));
                }
                if worst > POINT_EPS {
                    continue;
                }
                let idx = weld(p);
                for s in [i, j, k] {
                    if !on[s].contains(&idx) {
                        on[s].push(idx);
                    }
                }
            }
        }
    }
    on
}

/// `createBaseWinding`'s gift wrap: from the last corner, repeatedly the corner with a
/// negative turn about the normal that is closest in angle. False when none is found.
fn gift_wrap(points: &[DVec3], normal: DVec3) -> bool {
    if points.len() < 3 {
        return false;
    }
    let centroid = points.iter().fold(DVec3::ZERO, |s, p| s + *p) / points.len() as f64;
    let mut left: Vec<DVec3> = points.to_vec();
    let mut curr = left.pop().unwrap_or(DVec3::ZERO);
    while !left.is_empty() {
        let cv = (curr - centroid).normalize();
        let mut best: Option<(usize, f64)> = None;
        for (i, t) in left.iter().enumerate() {
            let tv = (*t - centroid).normalize();
            let cross = cv.cross(tv).normalize();
            if cross.dot(normal) < 0.0 {
                let v = tv.dot(cv);
                if best.is_none_or(|(_, b)| v > b) {
                    best = Some((i, v));
                }
            }
        }
        let Some((i, _)) = best else { return false };
        curr = left.remove(i);
    }
    true
}

/// `fillInLightmapInfo`: lumels of a face along the two axes it is projected on.
fn lightmap_size(points: &[DVec3], normal: DVec3, lumel: f64) -> [u32; 2] {
    let a = normal.abs();
    let (sc, tc) = if a.x >= a.y && a.x >= a.z {
        (1, 2)
    } else if a.y >= a.z {
        (0, 2)
    } else {
        (0, 1)
    };
    let mut out = [0u32; 2];
    for (o, axis) in [sc, tc].into_iter().enumerate() {
        let lo = points.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min) / lumel;
        let hi = points.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max) / lumel;
        let start = if lo - lo.floor() < 0.5 { (lo - 1.0).floor() } else { lo.floor() };
        let end = if hi.ceil() - hi < 0.5 { (hi + 1.0).ceil() } else { hi.ceil() };
        out[o] = (end - start + 0.5) as u32;
    }
    out
}

fn is_null(texture: &str) -> bool {
    ["NULL", "ORIGIN", "TRIGGER"].iter().any(|t| texture.eq_ignore_ascii_case(t))
}

/// Check one piece's `.map` text against map2dif's rules.
///
/// # Errors
/// The text does not parse as a `.map`.
pub fn check_piece(text: &str) -> Result<Report, String> {
    let map = parse_map(text)?;
    let mut r = Report::default();
    let mut v = Vec::new();

    // Entities, scales, brush types.
    let mut brushes: Vec<&ParsedBrush> = Vec::new();
    let mut lumel = 32.0;
    r.geometry_scale = 32.0;
    for (i, e) in map.entities.iter().enumerate() {
        match e.keys.first() {
            Some((k, _)) if k.eq_ignore_ascii_case("classname") => {}
            other => v.push(Violation::FirstKey {
                entity: i,
                key: other.map(|(k, _)| k.clone()).unwrap_or_default(),
            }),
        }
        let class = e.classname().unwrap_or("").to_ascii_lowercase();
        if class == "worldspawn" {
            for (key, slot) in
                [("geometry_scale", &mut r.geometry_scale), ("light_geometry_scale", &mut lumel)]
            {
                if let Some(val) = e.get(key) {
                    let key: &'static str =
                        if key == "geometry_scale" { "geometry_scale" } else { "light_geometry_scale" };
                    match val.trim().parse::<f64>() {
                        Ok(x) if x >= 1.0 && (x as u32).is_power_of_two() && x == x.trunc() => *slot = x,
                        _ => v.push(Violation::Scale { key, value: val.to_string() }),
                    }
                }
            }
        }
        for b in &e.brushes {
            if class != "detail" {
                v.push(Violation::Structural { brush: brushes.len(), entity: class.clone() });
            } else {
                r.detail += 1;
            }
            brushes.push(b);
        }
    }
    r.brushes = brushes.len();

    // Every side's plane: map2dif's arithmetic against the points' own plane.
    let mut own: Vec<Vec<Option<Eq>>> = Vec::with_capacity(brushes.len());
    for (bi, b) in brushes.iter().enumerate() {
        let mut row = Vec::with_capacity(b.sides.len());
        for (si, s) in b.sides.iter().enumerate() {
            r.sides += 1;
            *r.textures.entry(s.texture.clone()).or_default() += 1;
            for p in &s.points {
                r.max_coordinate = r.max_coordinate.max(p.abs().max_element());
            }
            if s.numbers.len() != 11 || s.numbers[9] == 0.0 || s.numbers[10] == 0.0 {
                v.push(Violation::Dialect { brush: bi, side: si });
            }
            let e = construct(&s.points);
            match (e, exact(&s.points)) {
                (Some(e), Some(x)) => {
                    let error = (e.d - x.d).abs().max((e.n - x.n).length() * r.max_coordinate);
                    if error > PRECISION {
                        v.push(Violation::Precision { brush: bi, side: si, error });
                    }
                }
                _ => v.push(Violation::Degenerate { brush: bi, side: si }),
            }
            row.push(e);
        }
        own.push(row);
    }

    // Each side's face with its own planes (no welding): what the writer meant.
    let mut faces: Vec<Vec<Vec<DVec3>>> = Vec::with_capacity(brushes.len());
    for row in &own {
        let planes: Vec<Eq> = row.iter().flatten().copied().collect();
        let mut pts = Vec::new();
        let on = corners(
            &planes,
            |p| {
                pts.push(p);
                (pts.len() - 1) as u32
            },
            &mut Vec::new(),
        );
        let mut face = Vec::with_capacity(row.len());
        let mut k = 0;
        for e in row {
            if e.is_some() {
                face.push(on[k].iter().map(|&i| pts[i as usize]).collect());
                k += 1;
            } else {
                face.push(Vec::new());
            }
        }
        faces.push(face);
    }
    let same = |a: &Eq, fa: &[DVec3], b: &Eq, fb: &[DVec3]| -> f64 {
        let x = fa.iter().map(|p| b.distance(*p).abs()).fold(0.0, f64::max);
        let y = fb.iter().map(|p| a.distance(*p).abs()).fold(0.0, f64::max);
        x.max(y)
    };

    // insertPlaneEQ in file order.
    let mut table = Planes::new();
    let mut index: Vec<Vec<Option<u32>>> = Vec::with_capacity(brushes.len());
    for (bi, row) in own.iter().enumerate() {
        let mut ids = Vec::with_capacity(row.len());
        for (si, e) in row.iter().enumerate() {
            let Some(e) = e else {
                ids.push(None);
                continue;
            };
            let face = &faces[bi][si];
            let merged = table.lookup(e);
            // Every earlier plane within tolerance, whatever map2dif's hash says.
            for j in table.near(e) {
                let other = table.owner[(j / 2) as usize];
                let eq = table.eqs[j as usize];
                let dev = same(e, face, &eq, &faces[other.0][other.1]);
                let dot = e.n.dot(eq.n);
                let dist = (e.d - eq.d).abs();
                if Some(j) == merged {
                    if dev <= SAME_PLANE {
                        r.same_plane_merges += 1;
                    } else {
                        v.push(Violation::Merged {
                            brush: bi,
                            side: si,
                            into: other,
                            dot,
                            dist,
                            deviation: dev,
                        });
                    }
                } else if dev <= SAME_PLANE {
                    r.same_plane_kept_apart += 1;
                } else if merged.is_none()
                    && (hash_uncertain(e) || hash_uncertain(&eq) || plane_hash(e) == plane_hash(&eq))
                {
                    v.push(Violation::NearPlanes { brush: bi, side: si, other, dot, dist });
                }
            }
            ids.push(Some(match merged {
                Some(j) => j,
                None => table.insert(*e, (bi, si)),
            }));
        }
        index.push(ids);
    }
    r.planes = table.eqs.len() / 2;
    if r.planes > MAX_PLANES {
        v.push(Violation::PiecePlanes { planes: r.planes });
    }

    // disambiguate, then selfClip with the planes map2dif ended up with.
    let mut points = Points::new();
    let mut windings: Vec<Vec<(usize, u32, Vec<DVec3>)>> = vec![Vec::new(); brushes.len()];
    for (bi, b) in brushes.iter().enumerate() {
        let mut kept: Vec<(usize, u32)> = Vec::new();
        for (si, id) in index[bi].iter().enumerate() {
            let Some(id) = *id else { continue };
            if let Some(&(first, _)) = kept.iter().find(|(_, k)| *k == id) {
                v.push(Violation::Ambiguous { brush: bi, side: si, other: first });
                continue;
            }
            kept.push((si, id));
        }
        if kept.len() >= BRUSH_PLANES_BELOW {
            v.push(Violation::BrushPlanes { brush: bi, planes: kept.len() });
            continue;
        }
        let planes: Vec<Eq> = kept.iter().map(|&(_, id)| table.eqs[id as usize]).collect();
        let mut fragile = Vec::new();
        let on = corners(&planes, |p| points.insert(p), &mut fragile);
        for (t, distance) in fragile {
            v.push(Violation::FragileCorner { brush: bi, planes: t.map(|k| kept[k].0), distance });
        }
        for (k, &(si, _)) in kept.iter().enumerate() {
            let pts: Vec<DVec3> = on[k].iter().map(|&i| points.pts[i as usize]).collect();
            if pts.len() < 3 {
                v.push(Violation::FewCorners { brush: bi, side: si, corners: pts.len() });
                continue;
            }
            if pts.len() > MAX_WINDING {
                v.push(Violation::ManyCorners { brush: bi, side: si, corners: pts.len() });
                continue;
            }
            if !gift_wrap(&pts, planes[k].n) {
                v.push(Violation::Winding { brush: bi, side: si });
            }
            let mut closest = f64::INFINITY;
            for a in 0..pts.len() {
                for c in a + 1..pts.len() {
                    closest = closest.min(pts[a].distance(pts[c]));
                }
            }
            if closest < FRAGILE_HIGH {
                v.push(Violation::FragileWeld { brush: bi, side: si, distance: closest });
            }
            windings[bi].push((si, kept[k].1, pts.clone()));
            if !is_null(&b.sides[si].texture) {
                r.drawn_corners.extend_from_slice(&pts);
                r.drawn_sides.extend(std::iter::repeat_n((bi, si), pts.len()));
                let size = lightmap_size(&pts, planes[k].n, lumel.trunc().max(1.0));
                if size[0] > MAX_LIGHTMAP || size[1] > MAX_LIGHTMAP {
                    v.push(Violation::Lightmap { brush: bi, side: si, size });
                }
            }
        }
    }
    r.points = points.pts.len();
    r.corners = points.pts.clone();

    // breakWindingS: faces on another plane. Planes are binned by their normal (cells
    // of 2 * (2 ON_PLANE / MIN_FACE)); a face looks in the cells around its own.
    let cell = 4.0 * ON_PLANE / MIN_FACE;
    let key =
        |n: DVec3| [(n.x / cell).floor() as i64, (n.y / cell).floor() as i64, (n.z / cell).floor() as i64];
    let mut bins: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for i in (0..table.eqs.len()).step_by(2) {
        for n in [table.eqs[i].n, -table.eqs[i].n] {
            bins.entry(key(n)).or_default().push(i as u32);
        }
    }
    for (bi, row) in windings.iter().enumerate() {
        for &(si, id, ref pts) in row {
            let own_pair = id & !1;
            let n = table.eqs[id as usize].n;
            let k = key(n);
            // A plane sits in the cells of its normal and of the opposite one, which
            // are far apart: among the cells around a face's it is met once.
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(list) = bins.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else { continue };
                        for &j in list {
                            if j == own_pair {
                                continue;
                            }
                            let e = table.eqs[j as usize];
                            let distance = pts.iter().map(|p| e.distance(*p).abs()).fold(0.0, f64::max);
                            if distance <= ON_PLANE {
                                v.push(Violation::OnOtherPlane {
                                    brush: bi,
                                    side: si,
                                    other: table.owner[(j / 2) as usize],
                                    distance,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    r.violations = v;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_map(lo: [f64; 3], hi: [f64; 3], class: &str) -> String {
        let [x0, y0, z0] = lo;
        let [x1, y1, z1] = hi;
        // Three points clockwise seen from outside, per face.
        let faces = [
            format!("( {x0} {y0} {z0} ) ( {x0} {y1} {z0} ) ( {x0} {y0} {z1} )"),
            format!("( {x1} {y0} {z0} ) ( {x1} {y0} {z1} ) ( {x1} {y1} {z0} )"),
            format!("( {x0} {y0} {z0} ) ( {x0} {y0} {z1} ) ( {x1} {y0} {z0} )"),
            format!("( {x0} {y1} {z0} ) ( {x1} {y1} {z0} ) ( {x0} {y1} {z1} )"),
            format!("( {x0} {y0} {z0} ) ( {x1} {y0} {z0} ) ( {x0} {y1} {z0} )"),
            format!("( {x0} {y0} {z1} ) ( {x0} {y1} {z1} ) ( {x1} {y0} {z1} )"),
        ];
        let mut s = String::from("{\n\"classname\" \"worldspawn\"\n\"geometry_scale\" \"32.0\"\n}\n");
        s.push_str(&format!("{{\n\"classname\" \"{class}\"\n{{\n"));
        for f in faces {
            s.push_str(&f);
            s.push_str(" rock [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5\n");
        }
        s.push_str("}\n}\n");
        s
    }

    #[test]
    fn a_box_is_six_faces_of_four_corners() {
        let r = check_piece(&box_map([0.0, 0.0, 0.0], [64.0, 32.0, 16.0], "detail")).expect("parses");
        assert!(r.violations.is_empty(), "{}", r.summary(10));
        assert_eq!((r.brushes, r.detail, r.sides, r.planes, r.points), (1, 1, 6, 6, 8));
    }

    #[test]
    fn plane_orientation_matches_q3map2() {
        // The box's +z side: outward normal +z, the centre behind it.
        let p = [DVec3::new(0.0, 0.0, 16.0), DVec3::new(0.0, 32.0, 16.0), DVec3::new(64.0, 0.0, 16.0)];
        let e = construct(&p).expect("plane");
        assert!((e.n - DVec3::Z).length() < 1e-12, "{:?}", e.n);
        assert!(e.distance(DVec3::new(32.0, 16.0, 8.0)) < 0.0);
        let q = quarry_core::geom::Plane::from_map_points(&p).expect("plane");
        assert!((q.normal - e.n).length() < 1e-12);
    }

    #[test]
    fn worldspawn_brushes_are_structural() {
        let text = box_map([0.0; 3], [8.0; 3], "worldspawn");
        let r = check_piece(&text).expect("parses");
        assert!(matches!(r.violations[0], Violation::Structural { brush: 0, .. }), "{}", r.summary(3));
    }

    #[test]
    fn near_planes_merge_and_bend_a_face() {
        // Two boxes side by side whose tops differ by 0.005 units: map2dif makes them one.
        let mut a = box_map([0.0, 0.0, 0.0], [64.0, 64.0, 16.0], "detail");
        let b = box_map([64.0, 0.0, 0.0], [128.0, 64.0, 16.005], "detail");
        a.push_str(&b[b.find("{\n\"classname\" \"detail\"").expect("detail")..]);
        let r = check_piece(&a).expect("parses");
        assert!(
            r.violations
                .iter()
                .any(|x| matches!(x, Violation::Merged { brush: 1, side: 5, into: (0, 5), .. })),
            "{}",
            r.summary(10)
        );
        // The shared wall x = 64 is one plane written twice: a harmless merge.
        assert!(r.same_plane_merges >= 3, "{}", r.same_plane_merges);
    }

    #[test]
    fn a_side_that_misses_its_brush_has_no_corners() {
        let mut text = box_map([0.0; 3], [16.0; 3], "detail");
        // A seventh side far outside the box: it touches nothing.
        let extra = "( 0 0 40 ) ( 0 16 40 ) ( 16 0 40 ) rock [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5\n";
        let at = text.rfind("}\n}\n").expect("end");
        text.insert_str(at, extra);
        let r = check_piece(&text).expect("parses");
        assert!(
            r.violations.iter().any(|x| matches!(x, Violation::FewCorners { brush: 0, side: 6, corners: 0 })),
            "{}",
            r.summary(10)
        );
    }

    #[test]
    fn a_face_on_another_plane_is_clipped_away() {
        // Far from the origin two tops 2e-6 apart in slope are not merged (their offsets
        // differ by more than 0.01), yet one lies within 1e-4 of the other's plane.
        let mut a = box_map([10000.0, 0.0, 0.0], [10064.0, 64.0, 16.0], "detail");
        let b = box_map([10064.0, 0.0, 0.0], [10128.0, 64.0, 16.0], "detail");
        let b = b.replace(
            "( 10064 0 16 ) ( 10064 64 16 ) ( 10128 0 16 )",
            "( 10064 0 16 ) ( 10064 64 16 ) ( 10128 0 15.99992 )",
        );
        a.push_str(&b[b.find("{\n\"classname\" \"detail\"").expect("detail")..]);
        let r = check_piece(&a).expect("parses");
        assert!(
            r.violations
                .iter()
                .any(|x| matches!(x, Violation::OnOtherPlane { brush: 1, side: 5, other: (0, 5), .. })),
            "{}",
            r.summary(10)
        );
    }

    #[test]
    fn huge_coordinates_lose_map2dif_plane_precision() {
        let r = check_piece(&box_map([60000.3, 60000.3, 60000.3], [60001.7, 60001.7, 60001.7], "detail"))
            .expect("parses");
        assert!(r.violations.iter().any(|x| matches!(x, Violation::Precision { .. })), "{}", r.summary(10));
    }

    #[test]
    fn lightmaps_are_capped() {
        let r = check_piece(&box_map([0.0; 3], [9000.0, 64.0, 64.0], "detail")).expect("parses");
        assert!(r.violations.iter().any(|x| matches!(x, Violation::Lightmap { .. })), "{}", r.summary(10));
    }

    /// A detail prism of `n` vertical sides around the z axis (radius 200, height 16).
    fn prism_map(n: usize) -> String {
        let mut s = String::from("{\n\"classname\" \"worldspawn\"\n\"geometry_scale\" \"32.0\"\n}\n");
        s.push_str("{\n\"classname\" \"detail\"\n{\n");
        let v = |i: usize| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            DVec3::new(200.0 * a.cos(), 200.0 * a.sin(), 0.0)
        };
        let tail = " rock [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5\n";
        for i in 0..n {
            // (p2 - p0) x (p1 - p0) points out: p1 straight up, p2 the next corner.
            let (a, b) = (v(i), v(i + 1));
            s.push_str(&format!("( {} {} 0 ) ( {} {} 16 ) ( {} {} 0 ){tail}", a.x, a.y, a.x, a.y, b.x, b.y));
        }
        s.push_str(&format!("( 0 0 16 ) ( 0 1 16 ) ( 1 0 16 ){tail}"));
        s.push_str(&format!("( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ){tail}"));
        s.push_str("}\n}\n");
        s
    }

    #[test]
    fn a_prism_of_30_sides_is_fine_and_of_34_has_too_many_corners() {
        let r = check_piece(&prism_map(30)).expect("parses");
        assert!(r.violations.is_empty(), "{}", r.summary(10));
        assert_eq!((r.sides, r.planes, r.points), (32, 32, 60));
        let r = check_piece(&prism_map(34)).expect("parses");
        let many: Vec<usize> = r
            .violations
            .iter()
            .filter_map(|x| match x {
                Violation::ManyCorners { brush: 0, side, corners: 34 } => Some(*side),
                _ => None,
            })
            .collect();
        assert_eq!(many, [34, 35], "{}", r.summary(10));
    }

    /// A detail brush of `n` planes tangent to a sphere of radius 200: rings at the
    /// equator and at 40 degrees up and down, and the poles (no two normals within
    /// map2dif's 0.99).
    fn ball_map(n: usize) -> String {
        let mut normals = vec![DVec3::Z, DVec3::NEG_Z];
        let rings = [(0.0_f64, n - 2 - 2 * ((n - 2) / 3)), (40.0, (n - 2) / 3), (-40.0, (n - 2) / 3)];
        for (lat, count) in rings {
            let (sl, cl) = lat.to_radians().sin_cos();
            for i in 0..count {
                let a = (i as f64 + lat / 80.0) / count as f64 * std::f64::consts::TAU;
                normals.push(DVec3::new(cl * a.cos(), cl * a.sin(), sl));
            }
        }
        assert_eq!(normals.len(), n);
        let mut s = String::from("{\n\"classname\" \"worldspawn\"\n\"geometry_scale\" \"32.0\"\n}\n");
        s.push_str("{\n\"classname\" \"detail\"\n{\n");
        for nm in normals {
            // t1 x t2 = n: (p2 - p0) x (p1 - p0) points out with p1 = p0 + t2, p2 = p0 + t1.
            let t1 = nm.any_orthonormal_vector();
            let t2 = nm.cross(t1);
            let (p0, p1, p2) = (nm * 200.0, nm * 200.0 + t2 * 50.0, nm * 200.0 + t1 * 50.0);
            s.push_str(&format!(
                "( {} {} {} ) ( {} {} {} ) ( {} {} {} ) rock [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5\n",
                p0.x, p0.y, p0.z, p1.x, p1.y, p1.z, p2.x, p2.y, p2.z
            ));
        }
        s.push_str("}\n}\n");
        s
    }

    #[test]
    fn a_brush_of_64_planes_is_refused() {
        let r = check_piece(&ball_map(63)).expect("parses");
        assert!(!r.violations.iter().any(|x| matches!(x, Violation::BrushPlanes { .. })), "{}", r.summary(5));
        assert_eq!(r.planes, 63);
        let r = check_piece(&ball_map(64)).expect("parses");
        assert_eq!(r.violations, [Violation::BrushPlanes { brush: 0, planes: 64 }], "{}", r.summary(5));
    }

    #[test]
    fn classname_first_and_valve_220() {
        let text = box_map([0.0; 3], [8.0; 3], "detail").replacen(
            "{\n\"classname\" \"detail\"",
            "{\n\"origin\" \"0 0 0\"\n\"classname\" \"detail\"",
            1,
        );
        let r = check_piece(&text).expect("parses");
        assert_eq!(r.violations, [Violation::FirstKey { entity: 1, key: "origin".into() }]);
        // A Quake III side (no texture axes) in a Torque piece.
        let text = box_map([0.0; 3], [8.0; 3], "detail").replacen(
            " rock [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5",
            " rock 0 0 0 0.5 0.5 0 0 0",
            1,
        );
        let r = check_piece(&text).expect("parses");
        assert_eq!(r.violations, [Violation::Dialect { brush: 0, side: 0 }]);
        assert_eq!(r.textures.get("rock"), Some(&6));
    }

    #[test]
    fn more_than_32767_planes_in_a_piece() {
        // 5,462 boxes on a diagonal, no plane shared: 32,772 planes.
        let mut text = box_map([0.0; 3], [8.0; 3], "detail");
        let end = text.rfind("}\n}\n").expect("end");
        text.truncate(end);
        text.push_str("}\n");
        for i in 1..5462 {
            let lo = [i as f64 * 20.0; 3];
            let one = box_map(lo, lo.map(|x| x + 8.0), "detail");
            let start = one.find("{\n(").expect("brush");
            let stop = one.rfind("}\n}\n").expect("end");
            text.push_str(&one[start..stop]);
            text.push_str("}\n");
        }
        text.push_str("}\n");
        let r = check_piece(&text).expect("parses");
        assert_eq!((r.brushes, r.planes), (5462, 32_772));
        assert!(r.violations.contains(&Violation::PiecePlanes { planes: 32_772 }), "{}", r.summary(5));
    }
}
