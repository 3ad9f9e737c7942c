//! k-d regions (thesis 2.4): mesh a big cloud in pieces, in parallel or on many
//! machines, and get exactly the faces the whole cloud gives in one piece.
//!
//! 1. **Split** ([`Plan::new`]): a k-d tree halves the points at the median of the
//!    longest side until every leaf holds at most [`RegionOptions::max_points`].
//! 2. **Borders**: each leaf gets the points of its neighbours within a margin
//!    ([`RegionOptions::margin`] times the leaf's point spacing); they are flagged as
//!    border points.
//! 3. **Mesh** ([`mesh_region`]): every leaf is meshed on its own by a [`Mesher`]
//!    (points in, triangles out), in parallel ([`mesh_in_regions`], rayon: the worker
//!    pool in the page) or as separate processes (`quarry points2tss --region`).
//! 4. **Keep and check**: a leaf keeps only the faces it owns (their lowest-index corner
//!    is one of its own points), so faces made only of border points, which the
//!    neighbours make too, are dropped and every face has one owner. Each face comes
//!    with a witness ball (for a Delaunay mesher, its empty circle): the face is right
//!    when no point outside the leaf's points can be in that ball, which holds when the
//!    ball lies inside the box the border covers. Around every point it owns, the leaf
//!    checks all faces, that the fan is closed (or ends on the cloud's own boundary),
//!    and that the point is used. If anything fails, the border is widened to hold the
//!    failing balls and the leaf is meshed again, up to the whole cloud; so the margin
//!    is a guess for speed, never for correctness.
//! 5. **Merge** ([`merge`]): the seams are reconciled by construction (one owner per
//!    face, every owned star checked): the kept faces of all leaves are exactly the
//!    faces of the unsplit mesh, and sorting them gives the same bytes.
//!
//! This needs a mesher whose face choice is local and canonical: a face depends only
//! on the points in its witness ball, and ties are broken by index order (points are
//! always handed over in ascending global order). [`TerrainMesher`] (the canonical
//! plan-view Delaunay of [`super::terrain`]) is one; a 3D mesher plugs in the same way
//! with [`Space::Volume`] and its faces' circumspheres (or, for a crust, the spheres of
//! the tetrahedra that chose the face) as witnesses.

mod files;
mod kdsplit;
mod terrain_mesher;

pub use files::{
    About, BoxRepr, FaceFile, MANIFEST_FORMAT, Manifest, ManifestRegion, PointFile, RegionFileError,
    decode_faces, decode_points, encode_faces, encode_points, plan_id, region_file_names,
};
pub use terrain_mesher::{TerrainMesher, plan_hull};

use super::{ReconstructError, TerrainOptions, terrain};
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use crate::survey::Warning;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Where the split is made and the borders are measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Space {
    /// Plan view, x and y (2.5D meshers): leaves are columns.
    Plan,
    /// x, y and z (3D meshers).
    Volume,
}

impl Space {
    /// The axes used.
    pub fn axes(self) -> &'static [usize] {
        match self {
            Space::Plan => &[0, 1],
            Space::Volume => &[0, 1, 2],
        }
    }
}

/// A ball in a mesher's [`Space`] (in plan view a disc; z is ignored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Centre.
    pub centre: DVec3,
    /// Radius.
    pub radius: f64,
}

/// What a [`Mesher`] makes of one leaf's points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Meshed {
    /// Triangles indexing the points given.
    pub triangles: Vec<[u32; 3]>,
    /// One per triangle: the ball that must hold no other point of the whole cloud for
    /// the triangle to be one of the whole cloud's faces (a Delaunay face's empty
    /// circle or sphere).
    pub witnesses: Vec<Ball>,
    /// Directed edges `[a, b]` of the triangles that have no twin (the edges where the
    /// mesh ends).
    pub boundary: Vec<[u32; 2]>,
    /// Points left out on purpose (e.g. sharing a plan position with a lower index),
    /// ascending.
    pub dropped: Vec<u32>,
}

/// A surface mesher the regions can run: points in, triangles out.
///
/// Contract: points arrive in ascending order of their index in the whole cloud, and
/// the faces returned depend only on the points inside their witness balls (ties broken
/// by index order). Then the faces a leaf keeps after the checks are exactly the whole
/// cloud's faces.
pub trait Mesher: Sync {
    /// Where to split and measure.
    fn space(&self) -> Space;
    /// Edges of the whole cloud's mesh boundary that can be known without meshing it
    /// (for a plan-view Delaunay, its convex hull), as directed edges of the triangles.
    /// A leaf's mesh may end on these edges; anywhere else its fan must close.
    fn boundary(&self, points: &[DVec3]) -> Vec<[u32; 2]> {
        let _ = points;
        Vec::new()
    }
    /// Mesh the points. `boundary`: the edges of [`Mesher::boundary`] between two of
    /// these points (local indices).
    ///
    /// # Errors
    /// The points cannot be meshed at all (invalid coordinates).
    fn mesh(&self, points: &[DVec3], boundary: &[[u32; 2]]) -> Result<Meshed, ReconstructError>;
}

/// How a cloud is cut into leaves.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RegionOptions {
    /// Most points a leaf holds (before its border points).
    pub max_points: usize,
    /// First border width, in point spacings of the leaf (sqrt(area / points), the area
    /// taken as the two longest sides of the leaf's points' box). Widened per leaf where
    /// the checks need it.
    pub margin: f64,
}

impl RegionOptions {
    /// Default leaf size: a few leaves per core on a million points; spade meshes
    /// 100k-point leaves faster per point than one 1M-point set (it stays in cache).
    pub const DEFAULT_MAX_POINTS: usize = 131_072;
    /// Default first border: four spacings. Delaunay circles of a survey are rarely
    /// wider than one or two spacings; a wider one widens only its own leaf.
    pub const DEFAULT_MARGIN: f64 = 4.0;
    /// Fewest points a leaf may be asked to hold.
    pub const MIN_MAX_POINTS: usize = 64;
}

impl RegionOptions {
    /// Leaves of at most `max_points` points (at least [`Self::MIN_MAX_POINTS`]), the
    /// default margin.
    pub fn with_max_points(max_points: usize) -> Self {
        RegionOptions { max_points: max_points.max(Self::MIN_MAX_POINTS), ..Self::default() }
    }

    /// The same with a first border of `margin` spacings.
    pub fn with_margin(mut self, margin: f64) -> Self {
        self.margin = margin;
        self
    }
}

impl Default for RegionOptions {
    fn default() -> Self {
        RegionOptions { max_points: Self::DEFAULT_MAX_POINTS, margin: Self::DEFAULT_MARGIN }
    }
}

/// Whether and how to mesh in k-d regions (`ConvertOptions::regions`, the CLI's
/// `--regions`): `off`, `auto`, or the most points per leaf.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Regions {
    /// One piece.
    Off,
    /// Regions of [`RegionOptions::DEFAULT_MAX_POINTS`] for clouds of at least
    /// [`Regions::AUTO_MIN_POINTS`] points, else one piece. The faces are the same
    /// either way; only the time differs.
    #[default]
    Auto,
    /// Leaves of at most this many points.
    MaxPoints(usize),
}

impl Regions {
    /// Smallest cloud `auto` splits: below it one piece is as fast.
    pub const AUTO_MIN_POINTS: usize = 2 * RegionOptions::DEFAULT_MAX_POINTS;

    /// The options for a cloud of `points` points, or `None` for one piece.
    pub fn resolve(self, points: usize) -> Option<RegionOptions> {
        match self {
            Regions::Off => None,
            Regions::Auto if points < Self::AUTO_MIN_POINTS => None,
            Regions::Auto => Some(RegionOptions::default()),
            Regions::MaxPoints(n) if points <= n => None,
            Regions::MaxPoints(n) => Some(RegionOptions::with_max_points(n)),
        }
    }
}

impl fmt::Display for Regions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Regions::Off => write!(f, "off"),
            Regions::Auto => write!(f, "auto"),
            Regions::MaxPoints(n) => write!(f, "{n}"),
        }
    }
}

impl FromStr for Regions {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("off") {
            return Ok(Regions::Off);
        }
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Regions::Auto);
        }
        match s.parse::<usize>() {
            Ok(n) if n >= RegionOptions::MIN_MAX_POINTS => Ok(Regions::MaxPoints(n)),
            Ok(n) => Err(format!(
                "{n} points per region is too few: give at least {} (or auto, or off)",
                RegionOptions::MIN_MAX_POINTS
            )),
            Err(_) => Err(format!(
                "'{s}' is not a region size: give the most points per region (e.g. 100000), auto or off"
            )),
        }
    }
}

impl Serialize for Regions {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Regions {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// What every leaf needs to know of the whole cloud to check its faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Where the split and the borders are measured.
    pub space: Space,
    /// Box of all points.
    pub bounds: Aabb,
    /// [`Mesher::boundary`] of the whole cloud, sorted.
    pub boundary: Vec<[u32; 2]>,
    /// Points in the whole cloud.
    pub points: usize,
}

/// One leaf of a [`Plan`].
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    /// The leaf's part of space (in the plan's [`Space`]; other axes unbounded).
    pub cell: Aabb,
    /// The first border box: every point of the cloud in it is given to the leaf.
    /// Sides at or beyond the cloud's box are infinite.
    pub covered: Aabb,
    /// The points it owns, ascending.
    pub owned: Vec<u32>,
}

/// The k-d split of a cloud with each leaf's first border.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The whole cloud as the leaves see it.
    pub frame: Frame,
    /// Leaves in k-d (depth-first) order: region K is `leaves[K]`.
    pub leaves: Vec<Leaf>,
    /// The options it was made with.
    pub options: RegionOptions,
}

impl Plan {
    /// Split `points` for `mesher`.
    pub fn new(points: &[DVec3], mesher: &dyn Mesher, opts: &RegionOptions) -> Plan {
        let space = mesher.space();
        let bounds = Aabb::from_points(points);
        let mut boundary = mesher.boundary(points);
        boundary.sort_unstable();
        let cells = kdsplit::split(points, space, opts.max_points, bounds);
        let leaves = cells
            .into_iter()
            .map(|c| {
                let margin = opts.margin.max(0.0) * spacing(points, &c.owned, space);
                let mut cell = c.cell;
                unbound_other_axes(&mut cell, space);
                let covered = expand(cell, margin, &bounds, space);
                Leaf { cell, covered, owned: c.owned }
            })
            .collect();
        Plan { frame: Frame { space, bounds, boundary, points: points.len() }, leaves, options: opts.clone() }
    }

    /// Leaf `k`'s points inside `covered`: its own and the border points.
    pub fn gather(&self, points: &[DVec3], k: usize, covered: Aabb) -> RegionInput {
        let space = self.frame.space;
        let mut found: Vec<(u32, bool)> = Vec::new();
        for (j, leaf) in self.leaves.iter().enumerate() {
            if !overlaps(&leaf.cell, &covered, space) {
                continue;
            }
            for &i in &leaf.owned {
                if j == k || inside(points[i as usize], &covered, space) {
                    found.push((i, j == k));
                }
            }
        }
        RegionInput::new(
            k,
            self.leaves[k].cell,
            covered,
            found.into_iter().map(|(i, o)| (i, points[i as usize], o)),
        )
    }
}

/// Typical distance between neighbouring points of a leaf.
fn spacing(points: &[DVec3], owned: &[u32], space: Space) -> f64 {
    let b = Aabb::from_points(owned.iter().map(|&i| &points[i as usize]));
    let size = b.size();
    let mut sides: Vec<f64> = space.axes().iter().map(|&a| size[a]).collect();
    sides.sort_by(|a, b| b.total_cmp(a));
    let n = owned.len().max(1) as f64;
    let area = sides[0] * sides[1];
    if area > 0.0 { (area / n).sqrt() } else { sides[0] / n }
}

fn unbound_other_axes(b: &mut Aabb, space: Space) {
    for a in 0..3 {
        if !space.axes().contains(&a) {
            b.min[a] = f64::NEG_INFINITY;
            b.max[a] = f64::INFINITY;
        }
    }
}

/// `cell` grown by `margin`; sides that reach the cloud's box become infinite (no
/// point lies beyond them).
fn expand(cell: Aabb, margin: f64, bounds: &Aabb, space: Space) -> Aabb {
    let mut c = cell;
    for &a in space.axes() {
        c.min[a] -= margin;
        c.max[a] += margin;
    }
    unbound_beyond(&mut c, bounds, space);
    c
}

fn unbound_beyond(c: &mut Aabb, bounds: &Aabb, space: Space) {
    for &a in space.axes() {
        if c.min[a] <= bounds.min[a] {
            c.min[a] = f64::NEG_INFINITY;
        }
        if c.max[a] >= bounds.max[a] {
            c.max[a] = f64::INFINITY;
        }
    }
    unbound_other_axes(c, space);
}

fn overlaps(a: &Aabb, b: &Aabb, space: Space) -> bool {
    space.axes().iter().all(|&k| a.min[k] <= b.max[k] && b.min[k] <= a.max[k])
}

fn inside(p: DVec3, b: &Aabb, space: Space) -> bool {
    space.axes().iter().all(|&k| p[k] >= b.min[k] && p[k] <= b.max[k])
}

/// True when the box holds the whole cloud (every side infinite).
fn unbounded(b: &Aabb, space: Space) -> bool {
    space.axes().iter().all(|&k| b.min[k] == f64::NEG_INFINITY && b.max[k] == f64::INFINITY)
}

/// One leaf's points as handed to the mesher.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionInput {
    /// Which leaf.
    pub leaf: usize,
    /// The leaf's cell.
    pub cell: Aabb,
    /// Every point of the cloud inside this box is here.
    pub covered: Aabb,
    /// Indices in the whole cloud, ascending.
    pub ids: Vec<u32>,
    /// Their positions.
    pub points: Vec<DVec3>,
    /// Whether the leaf owns each (else a border point).
    pub owned: Vec<bool>,
}

impl RegionInput {
    /// From `(index, position, owned)` in any order (repeats of an index are merged).
    pub fn new(
        leaf: usize,
        cell: Aabb,
        covered: Aabb,
        found: impl IntoIterator<Item = (u32, DVec3, bool)>,
    ) -> Self {
        let mut all: Vec<(u32, DVec3, bool)> = found.into_iter().collect();
        all.sort_unstable_by_key(|f| f.0);
        all.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.2 |= b.2;
                true
            } else {
                false
            }
        });
        RegionInput {
            leaf,
            cell,
            covered,
            ids: all.iter().map(|f| f.0).collect(),
            points: all.iter().map(|f| f.1).collect(),
            owned: all.iter().map(|f| f.2).collect(),
        }
    }

    /// Border points (not owned).
    pub fn border(&self) -> usize {
        self.owned.iter().filter(|&&o| !o).count()
    }
}

/// The faces one leaf keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionFaces {
    /// Which leaf.
    pub leaf: usize,
    /// Faces (indices in the whole cloud), each starting at its lowest corner, sorted.
    pub triangles: Vec<[u32; 3]>,
    /// Owned points the mesher left out on purpose.
    pub dropped: Vec<u32>,
    /// The border box that passed the checks.
    pub covered: Aabb,
    /// Border points meshed with the leaf's own.
    pub border: usize,
}

impl Default for RegionFaces {
    fn default() -> Self {
        RegionFaces {
            leaf: 0,
            triangles: Vec::new(),
            dropped: Vec::new(),
            covered: Aabb { min: DVec3::NEG_INFINITY, max: DVec3::INFINITY },
            border: 0,
        }
    }
}

/// What meshing one leaf gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every face around the leaf's points passed the checks.
    Done(RegionFaces),
    /// The border must hold every point in this wider box: gather again and re-mesh.
    Wider(Aabb),
}

/// Mesh one leaf and check it (see the module notes).
///
/// # Errors
/// The mesher's.
pub fn mesh_region(
    input: &RegionInput,
    frame: &Frame,
    mesher: &dyn Mesher,
) -> Result<Outcome, ReconstructError> {
    let space = frame.space;
    let local = |g: u32| input.ids.binary_search(&g).ok().map(|i| i as u32);
    let mut boundary: Vec<[u32; 2]> = Vec::new();
    for e in &frame.boundary {
        if let (Some(a), Some(b)) = (local(e[0]), local(e[1])) {
            boundary.push([a, b]);
        }
    }
    boundary.sort_unstable();
    let meshed = mesher.mesh(&input.points, &boundary)?;
    if meshed.witnesses.len() != meshed.triangles.len() {
        return Err(ReconstructError::Triangulator(format!(
            "the mesher gave {} witness balls for {} triangles (one each is needed)",
            meshed.witnesses.len(),
            meshed.triangles.len()
        )));
    }
    let n = input.points.len();
    if meshed.triangles.iter().flatten().chain(meshed.dropped.iter()).any(|&v| v as usize >= n) {
        return Err(ReconstructError::Triangulator("the mesher gave an index past its points".into()));
    }

    if !unbounded(&input.covered, space) {
        let mut needed = Aabb::EMPTY;
        let mut widen = false;
        let mut used = vec![false; n];
        let tol = 1e-9 * max_side(&frame.bounds, space);
        for (t, ball) in meshed.triangles.iter().zip(&meshed.witnesses) {
            for &v in t {
                used[v as usize] = true;
            }
            if t.iter().any(|&v| input.owned[v as usize])
                && !covers(&input.covered, &frame.bounds, ball, space, tol)
            {
                extend_by_ball(&mut needed, ball, &frame.bounds, space);
            }
        }
        for &d in &meshed.dropped {
            used[d as usize] = true;
        }
        for e in &meshed.boundary {
            let owned_end = input.owned[e[0] as usize] || input.owned[e[1] as usize];
            if owned_end && boundary.binary_search(e).is_err() {
                widen = true;
            }
        }
        if (0..n).any(|v| input.owned[v] && !used[v]) {
            widen = true;
        }
        if widen || !needed.is_empty() {
            return Ok(Outcome::Wider(wider(input, frame, needed, widen)));
        }
    }

    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(meshed.triangles.len());
    for t in &meshed.triangles {
        let m = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
        if input.owned[t[m] as usize] {
            let mut g = t.map(|v| input.ids[v as usize]);
            g.rotate_left(m);
            triangles.push(g);
        }
    }
    triangles.sort_unstable();
    let dropped =
        meshed.dropped.iter().filter(|&&d| input.owned[d as usize]).map(|&d| input.ids[d as usize]).collect();
    Ok(Outcome::Done(RegionFaces {
        leaf: input.leaf,
        triangles,
        dropped,
        covered: input.covered,
        border: input.border(),
    }))
}

fn max_side(b: &Aabb, space: Space) -> f64 {
    let s = b.size();
    space.axes().iter().map(|&a| s[a]).fold(0.0, f64::max)
}

/// Whether every point of the cloud that could lie in `ball` lies in `covered`: the
/// ball misses every slab of the cloud's box outside `covered`.
fn covers(covered: &Aabb, bounds: &Aabb, ball: &Ball, space: Space, tol: f64) -> bool {
    let r = ball.radius;
    if !(r.is_finite() && ball.centre.is_finite()) {
        return false;
    }
    let reach = r * (1.0 + 1e-9) + tol;
    // Most balls lie well inside the box.
    if space
        .axes()
        .iter()
        .all(|&a| ball.centre[a] - reach > covered.min[a] && ball.centre[a] + reach < covered.max[a])
    {
        return true;
    }
    let reach2 = reach * reach;
    for &a in space.axes() {
        for low in [true, false] {
            let mut slab = *bounds;
            if low {
                if covered.min[a] <= bounds.min[a] {
                    continue;
                }
                slab.max[a] = covered.min[a];
            } else {
                if covered.max[a] >= bounds.max[a] {
                    continue;
                }
                slab.min[a] = covered.max[a];
            }
            let d2: f64 = space
                .axes()
                .iter()
                .map(|&k| {
                    let c = ball.centre[k];
                    let d = (slab.min[k] - c).max(c - slab.max[k]).max(0.0);
                    d * d
                })
                .sum();
            if d2 <= reach2 {
                return false;
            }
        }
    }
    true
}

/// Grow `needed` by the part of the cloud's box a ball can reach.
fn extend_by_ball(needed: &mut Aabb, ball: &Ball, bounds: &Aabb, space: Space) {
    for &a in space.axes() {
        let (lo, hi) = if ball.radius.is_finite() && ball.centre.is_finite() {
            (ball.centre[a] - ball.radius, ball.centre[a] + ball.radius)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        needed.min[a] = needed.min[a].min(lo.max(bounds.min[a]));
        needed.max[a] = needed.max[a].max(hi.min(bounds.max[a]));
    }
}

/// The next border box: the old one, the failing balls' reach (with a spacing of
/// room), and, where a fan stayed open, twice the old margin all round.
fn wider(input: &RegionInput, frame: &Frame, needed: Aabb, double: bool) -> Aabb {
    let space = frame.space;
    let old = input.covered;
    let mut margin: f64 = 0.0;
    for &a in space.axes() {
        for m in [input.cell.min[a] - old.min[a], old.max[a] - input.cell.max[a]] {
            if m.is_finite() {
                margin = margin.max(m);
            }
        }
    }
    let room = (margin * 0.25).max(1e-6 * max_side(&frame.bounds, space));
    let mut c = old;
    if !needed.is_empty() {
        for &a in space.axes() {
            c.min[a] = c.min[a].min(needed.min[a] - room);
            c.max[a] = c.max[a].max(needed.max[a] + room);
        }
    }
    if double || c == old {
        let grown = expand(input.cell, 2.0 * margin.max(room), &frame.bounds, space);
        for &a in space.axes() {
            c.min[a] = c.min[a].min(grown.min[a]);
            c.max[a] = c.max[a].max(grown.max[a]);
        }
    }
    unbound_beyond(&mut c, &frame.bounds, space);
    c
}

/// Why merging the leaves' faces failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    /// A leaf's faces are missing.
    #[error("region {0} has no faces to merge: mesh it first")]
    Missing(usize),
    /// A leaf's faces were given twice.
    #[error("region {0} was given twice")]
    Repeated(usize),
    /// A leaf index past the plan.
    #[error("region {leaf} does not exist: the plan has {leaves} regions (0 to {last})", last = leaves.saturating_sub(1))]
    Unknown {
        /// The leaf named.
        leaf: usize,
        /// Leaves in the plan.
        leaves: usize,
    },
    /// A face names a point past the cloud.
    #[error("region {leaf} has a face with point {point}, but the cloud has {points} points")]
    PointOutOfRange {
        /// The leaf.
        leaf: usize,
        /// The point named.
        point: u32,
        /// Points in the cloud.
        points: usize,
    },
    /// Two leaves kept faces at the same lowest corner: the ownership rule was broken.
    #[error(
        "regions {0} and {1} both kept faces at point {point}: each point has one owner, so these faces come from two different plans or a damaged faces file",
        point = .2[0]
    )]
    Conflict(usize, usize, [u32; 3]),
    /// A leaf's faces are not in merge order.
    #[error(
        "the faces of region {0} are not in order (each starting at its lowest corner, sorted): the faces file was not written by this tool"
    )]
    Unsorted(usize),
}

/// The faces of every leaf, merged.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Merged {
    /// The whole cloud's faces, each starting at its lowest corner, sorted.
    pub triangles: Vec<[u32; 3]>,
    /// Points the mesher left out on purpose.
    pub dropped: usize,
    /// Figures.
    pub stats: RegionStats,
}

/// Figures of a run in regions.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RegionStats {
    /// Leaves meshed.
    pub leaves: usize,
    /// Border points meshed (summed over the leaves).
    pub border_points: usize,
    /// Leaves whose border had to be widened past the first margin.
    pub widened: usize,
}

/// Merge the faces of all `leaves` leaves of a cloud of `points` points.
///
/// # Errors
/// A leaf missing, repeated or unknown; a face naming a point past the cloud; two
/// leaves keeping one face.
pub fn merge(faces: Vec<RegionFaces>, leaves: usize, points: usize) -> Result<Merged, MergeError> {
    let mut by_leaf: Vec<Option<RegionFaces>> = vec![None; leaves];
    for f in faces {
        let k = f.leaf;
        let slot = by_leaf.get_mut(k).ok_or(MergeError::Unknown { leaf: k, leaves })?;
        if slot.is_some() {
            return Err(MergeError::Repeated(k));
        }
        if let Some(&p) = f.triangles.iter().flatten().find(|&&p| p as usize >= points) {
            return Err(MergeError::PointOutOfRange { leaf: k, point: p, points });
        }
        *slot = Some(f);
    }
    // Each leaf's faces are sorted and start at their lowest corner, and each corner
    // has one owner: walking the corners in order merges the lists without a sort.
    let mut leaves_faces: Vec<RegionFaces> = Vec::with_capacity(leaves);
    for (k, f) in by_leaf.into_iter().enumerate() {
        leaves_faces.push(f.ok_or(MergeError::Missing(k))?);
    }
    const NONE: u32 = u32::MAX;
    let mut owner = vec![NONE; points];
    let mut out = Merged::default();
    let mut total = 0;
    for (k, f) in leaves_faces.iter().enumerate() {
        out.dropped += f.dropped.len();
        out.stats.leaves += 1;
        out.stats.border_points += f.border;
        total += f.triangles.len();
        let mut last = NONE;
        for t in &f.triangles {
            if t[0] == last {
                continue;
            }
            last = t[0];
            let o = &mut owner[t[0] as usize];
            if *o != NONE {
                return Err(MergeError::Conflict(*o as usize, k, *t));
            }
            *o = k as u32;
        }
        if f.triangles.windows(2).any(|w| w[0] >= w[1])
            || f.triangles.iter().any(|t| t[0] > t[1] || t[0] > t[2])
        {
            return Err(MergeError::Unsorted(k));
        }
    }
    let mut cursor = vec![0usize; leaves];
    out.triangles.reserve_exact(total);
    for v in 0..points as u32 {
        let o = owner[v as usize];
        if o == NONE {
            continue;
        }
        let (list, at) = (&leaves_faces[o as usize].triangles, &mut cursor[o as usize]);
        while *at < list.len() && list[*at][0] == v {
            out.triangles.push(list[*at]);
            *at += 1;
        }
    }
    Ok(out)
}

/// Why meshing in regions failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegionsError {
    /// A leaf could not be meshed.
    #[error(transparent)]
    Reconstruct(#[from] ReconstructError),
    /// The leaves' faces could not be merged.
    #[error(transparent)]
    Merge(#[from] MergeError),
}

/// After this many widenings a leaf is given the whole cloud (a border that keeps
/// failing is cheaper to end than to grow by small steps).
pub const MAX_WIDENINGS: usize = 6;

/// Mesh one leaf, widening its border until it passes the checks: `gather(box)` must
/// give the leaf's points and every point of the cloud inside `box`. Returns the faces
/// and how many times the border was widened.
///
/// # Errors
/// The mesher's, or `gather`'s.
pub fn mesh_leaf<E: From<ReconstructError>>(
    frame: &Frame,
    mesher: &dyn Mesher,
    first: Aabb,
    mut gather: impl FnMut(Aabb) -> Result<RegionInput, E>,
) -> Result<(RegionFaces, usize), E> {
    let mut covered = first;
    let mut widenings = 0;
    loop {
        let input = gather(covered)?;
        match mesh_region(&input, frame, mesher)? {
            Outcome::Done(f) => return Ok((f, widenings)),
            Outcome::Wider(c) => {
                widenings += 1;
                covered = c;
                if widenings >= MAX_WIDENINGS {
                    covered = expand(input.cell, f64::INFINITY, &frame.bounds, frame.space);
                }
            }
        }
    }
}

/// Split, mesh every leaf in parallel (rayon), merge: the same faces as `mesher` on
/// the whole cloud, sorted.
///
/// # Errors
/// The first failing leaf's error (in leaf order), or a merge error.
pub fn mesh_in_regions(
    points: &[DVec3],
    mesher: &dyn Mesher,
    opts: &RegionOptions,
) -> Result<Merged, RegionsError> {
    let plan = Plan::new(points, mesher, opts);
    let results: Vec<Result<(RegionFaces, usize), ReconstructError>> = (0..plan.leaves.len())
        .into_par_iter()
        .map(|k| {
            mesh_leaf(&plan.frame, mesher, plan.leaves[k].covered, |c| {
                Ok::<_, ReconstructError>(plan.gather(points, k, c))
            })
        })
        .collect();
    let mut faces = Vec::with_capacity(results.len());
    let mut widened = 0;
    for r in results {
        let (f, w) = r?;
        widened += usize::from(w > 0);
        faces.push(f);
    }
    let mut merged = merge(faces, plan.leaves.len(), points.len())?;
    merged.stats.widened = widened;
    Ok(merged)
}

/// [`terrain`] in k-d regions: the same mesh and warnings, meshed leaf by leaf.
///
/// # Errors
/// As [`terrain`].
///
/// # Examples
/// ```
/// use quarry_core::demo::{pit_points, PitOptions};
/// use quarry_core::reconstruct::{terrain, TerrainOptions};
/// use quarry_core::reconstruct::regions::{terrain_in_regions, RegionOptions};
/// let pts = pit_points(&PitOptions { grid: 60, ..Default::default() });
/// let opts = RegionOptions::with_max_points(500);
/// let (split, stats, _) = terrain_in_regions(&pts, &TerrainOptions::default(), &opts).unwrap();
/// let (whole, _) = terrain(&pts, &TerrainOptions::default()).unwrap();
/// assert!(stats.leaves >= 8);
/// assert_eq!(split, whole);
/// ```
pub fn terrain_in_regions(
    points: &[DVec3],
    terrain_opts: &TerrainOptions,
    opts: &RegionOptions,
) -> Result<(Mesh, RegionStats, Vec<Warning>), ReconstructError> {
    let merged = match mesh_in_regions(points, &TerrainMesher, opts) {
        Ok(m) => m,
        Err(RegionsError::Reconstruct(e)) => return Err(e),
        Err(RegionsError::Merge(e)) => return Err(ReconstructError::Triangulator(e.to_string())),
    };
    let (mesh, warnings) = terrain::finish(points, merged.triangles, merged.dropped, terrain_opts)?;
    Ok((mesh, merged.stats, warnings))
}

#[cfg(test)]
mod tests;
