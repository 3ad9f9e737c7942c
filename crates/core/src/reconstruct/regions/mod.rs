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

mod check;
mod closed_mesher;
mod files;
mod kdsplit;
mod merge;
mod terrain_mesher;

pub use check::{Outcome, RegionFaces, Witness, mesh_region};
pub use merge::{MergeError, Merged, RegionStats, merge};

pub use closed_mesher::{
    closed_from_merged, closed_in_regions, closed_plan, hull_facets, mesh_closed_leaf, mesh_closed_region,
};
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

/// What a [`Mesher`] makes of one leaf's points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Meshed {
    /// Triangles indexing the points given.
    pub triangles: Vec<[u32; 3]>,
    /// One per triangle: the region that must hold no other point of the whole cloud
    /// for the triangle to be one of the whole cloud's faces (a Delaunay face's empty
    /// circle or sphere, or a box around the part of it that matters).
    pub witnesses: Vec<Witness>,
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
    /// these points (local indices); `frame`: the whole cloud as the leaves see it
    /// (its box, and its boundary with positions, e.g. to make witnesses smaller).
    ///
    /// # Errors
    /// The points cannot be meshed at all (invalid coordinates).
    fn mesh(
        &self,
        points: &[DVec3],
        boundary: &[[u32; 2]],
        frame: &Frame,
    ) -> Result<Meshed, ReconstructError>;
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
    /// The ends of the boundary edges with their positions, sorted by index. A leaf
    /// holding one end of a boundary edge is given the other end too, so that its mesh
    /// ends exactly where the whole cloud's does (a survey's straight edge can have hull
    /// edges far longer than any border).
    pub corners: Vec<(u32, DVec3)>,
    /// For a volume mesher, the facets of the cloud's convex hull (each corner triple
    /// ascending, sorted): a leaf's tetrahedra may end on these, anywhere else its
    /// stars must close.
    pub facets: Vec<[u32; 3]>,
}

impl Frame {
    /// The frame of a cloud in `bounds` with its known mesh `boundary` (sorted here)
    /// and the positions of the boundary's ends (`corners`, any order).
    pub fn new(
        space: Space,
        bounds: Aabb,
        mut boundary: Vec<[u32; 2]>,
        points: usize,
        mut corners: Vec<(u32, DVec3)>,
    ) -> Frame {
        boundary.sort_unstable();
        corners.sort_unstable_by_key(|c| c.0);
        corners.dedup_by_key(|c| c.0);
        Frame { space, bounds, boundary, points, corners, facets: Vec::new() }
    }

    /// The same frame with the hull `facets` (any order, corners in any order).
    pub fn with_facets(mut self, mut facets: Vec<[u32; 3]>) -> Frame {
        for f in &mut facets {
            f.sort_unstable();
        }
        facets.sort_unstable();
        facets.dedup();
        self.facets = facets;
        self
    }

    /// The frame of `points` with `boundary`.
    pub fn of(space: Space, points: &[DVec3], boundary: Vec<[u32; 2]>) -> Frame {
        let corners = boundary.iter().flatten().map(|&i| (i, points[i as usize])).collect();
        Frame::new(space, Aabb::from_points(points), boundary, points.len(), corners)
    }

    /// The thin boxes along the boundary edges longer than `margin` that pass `main`
    /// (each the edge's box grown by `margin`), but for those `main` holds already.
    /// The flat triangles between a straight survey edge and the points just inside it
    /// reach along the whole edge, and a leaf's mesh must end on the same edges as the
    /// whole cloud's. Shorter edges need none: the faces along them stay within a
    /// margin of their corners (where one does not, the checks widen the border).
    pub fn strips(&self, main: &Aabb, margin: f64) -> Vec<Aabb> {
        let mut out = Vec::new();
        let at = |i: u32| self.corners.binary_search_by_key(&i, |c| c.0).ok().map(|k| self.corners[k].1);
        for e in &self.boundary {
            let (Some(a), Some(b)) = (at(e[0]), at(e[1])) else { continue };
            let long =
                self.space.axes().iter().map(|&k| (a[k] - b[k]).powi(2)).sum::<f64>() > margin * margin;
            if !long {
                continue;
            }
            let mut strip = Aabb::from_points([&a, &b]);
            unbound_other_axes(&mut strip, self.space);
            let strip = expand(strip, margin, &self.bounds, self.space);
            if overlaps(&strip, main, self.space) && !check::contains(main, &strip, self.space) {
                out.push(strip);
            }
        }
        out
    }

    /// `(index, position, false)` for the other end of every boundary edge with one end
    /// among `ids` (sorted) and the other not.
    fn partners(&self, ids: &[u32]) -> Vec<(u32, DVec3, bool)> {
        let has = |i: u32| ids.binary_search(&i).is_ok();
        let mut out = Vec::new();
        for e in &self.boundary {
            for (a, b) in [(e[0], e[1]), (e[1], e[0])] {
                if has(a)
                    && !has(b)
                    && let Ok(k) = self.corners.binary_search_by_key(&b, |c| c.0)
                {
                    out.push((b, self.corners[k].1, false));
                }
            }
        }
        out
    }
}

/// One leaf of a [`Plan`].
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    /// The leaf's part of space (in the plan's [`Space`]; other axes unbounded).
    pub cell: Aabb,
    /// The first border: every point of the cloud in these boxes is given to the leaf
    /// (the main box around the cell, then thin boxes along the boundary edges that
    /// start in it). Sides at or beyond the cloud's box are infinite.
    pub covered: Vec<Aabb>,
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
        Plan::with_frame(points, Frame::of(mesher.space(), points, mesher.boundary(points)), opts)
    }

    /// Split `points`, whose frame is `frame` (e.g. with hull facets).
    pub fn with_frame(points: &[DVec3], frame: Frame, opts: &RegionOptions) -> Plan {
        let space = frame.space;
        let bounds = frame.bounds;
        let cells = kdsplit::split(points, space, opts.max_points, bounds);
        let leaves = cells
            .into_iter()
            .map(|c| {
                let margin = opts.margin.max(0.0) * spacing(points, &c.owned, space);
                let mut cell = c.cell;
                unbound_other_axes(&mut cell, space);
                let main = expand(cell, margin, &bounds, space);
                let mut covered = vec![main];
                covered.extend(frame.strips(&main, margin));
                Leaf { cell, covered, owned: c.owned }
            })
            .collect();
        Plan { frame, leaves, options: opts.clone() }
    }

    /// Leaf `k`'s points: its own, every point inside one of the `covered` boxes, and
    /// the boundary partners of those ([`Frame::corners`]).
    pub fn gather(&self, points: &[DVec3], k: usize, covered: &[Aabb]) -> RegionInput {
        let space = self.frame.space;
        let mut found: Vec<(u32, bool)> = Vec::new();
        for (j, leaf) in self.leaves.iter().enumerate() {
            if j == k {
                found.extend(leaf.owned.iter().map(|&i| (i, true)));
                continue;
            }
            let meets: Vec<&Aabb> = covered.iter().filter(|c| overlaps(&leaf.cell, c, space)).collect();
            if meets.is_empty() {
                continue;
            }
            for &i in &leaf.owned {
                let p = points[i as usize];
                if meets.iter().any(|c| inside(p, c, space)) {
                    found.push((i, false));
                }
            }
        }
        found.sort_unstable();
        let mut input = RegionInput::sorted(k, self.leaves[k].cell, covered.to_vec(), found, points);
        input.add_partners(&self.frame);
        input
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
    /// Every point of the cloud inside these boxes is here (the first is the main box
    /// around the cell; others were added for witnesses that reached past it).
    pub covered: Vec<Aabb>,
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
        covered: Vec<Aabb>,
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

    /// From candidates `(index, position, owned)`: every owned one and the others that
    /// lie inside one of the `covered` boxes, then their boundary partners
    /// ([`Frame::corners`]). For callers that gather a wider border from several
    /// sources, e.g. the neighbouring leaves' files.
    pub fn collect(
        leaf: usize,
        cell: Aabb,
        covered: Vec<Aabb>,
        frame: &Frame,
        candidates: impl IntoIterator<Item = (u32, DVec3, bool)>,
    ) -> Self {
        let keep: Vec<(u32, DVec3, bool)> = candidates
            .into_iter()
            .filter(|c| c.2 || covered.iter().any(|b| inside(c.1, b, frame.space)))
            .collect();
        let mut input = RegionInput::new(leaf, cell, covered, keep);
        input.add_partners(frame);
        input
    }

    /// From `(index, owned)` sorted by index, without repeats of an owned index.
    fn sorted(
        leaf: usize,
        cell: Aabb,
        covered: Vec<Aabb>,
        found: Vec<(u32, bool)>,
        points: &[DVec3],
    ) -> Self {
        let mut input =
            RegionInput { leaf, cell, covered, ids: Vec::new(), points: Vec::new(), owned: Vec::new() };
        for (i, o) in found {
            if input.ids.last() == Some(&i) {
                continue;
            }
            input.ids.push(i);
            input.points.push(points[i as usize]);
            input.owned.push(o);
        }
        input
    }

    /// Add the boundary partners of the points here (as border points: a partner the
    /// leaf owns is here already). The few partners are merged into the sorted list.
    fn add_partners(&mut self, frame: &Frame) {
        let mut extra = frame.partners(&self.ids);
        if extra.is_empty() {
            return;
        }
        extra.sort_unstable_by_key(|e| e.0);
        extra.dedup_by_key(|e| e.0);
        let n = self.ids.len() + extra.len();
        let (mut ids, mut points, mut owned) =
            (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let mut i = 0;
        for (id, p, o) in extra {
            while i < self.ids.len() && self.ids[i] < id {
                ids.push(self.ids[i]);
                points.push(self.points[i]);
                owned.push(self.owned[i]);
                i += 1;
            }
            ids.push(id);
            points.push(p);
            owned.push(o);
        }
        ids.extend_from_slice(&self.ids[i..]);
        points.extend_from_slice(&self.points[i..]);
        owned.extend_from_slice(&self.owned[i..]);
        (self.ids, self.points, self.owned) = (ids, points, owned);
    }

    /// Border points (not owned).
    pub fn border(&self) -> usize {
        self.owned.iter().filter(|&&o| !o).count()
    }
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

/// Mesh one leaf, widening its border until it passes the checks: `gather(boxes)` must
/// give the leaf's points, every point of the cloud inside the boxes and their boundary
/// partners (as [`Plan::gather`] and [`RegionInput::collect`] do). `first`: the leaf's
/// first border ([`Leaf::covered`]). Returns the faces and
/// how many times the border was widened.
///
/// # Errors
/// The mesher's, or `gather`'s.
pub fn mesh_leaf<E: From<ReconstructError>>(
    frame: &Frame,
    mesher: &dyn Mesher,
    first: Vec<Aabb>,
    gather: impl FnMut(&[Aabb]) -> Result<RegionInput, E>,
) -> Result<(RegionFaces, usize), E> {
    widen_until_done(frame, first, gather, |input| mesh_region(input, frame, mesher))
}

/// The widening loop of [`mesh_leaf`] around any one-leaf step (`once`: mesh and check).
fn widen_until_done<const N: usize, E: From<ReconstructError>>(
    frame: &Frame,
    first: Vec<Aabb>,
    mut gather: impl FnMut(&[Aabb]) -> Result<RegionInput, E>,
    mut once: impl FnMut(&RegionInput) -> Result<Outcome<N>, ReconstructError>,
) -> Result<(RegionFaces<N>, usize), E> {
    let mut covered = first;
    let mut widenings = 0;
    loop {
        let input = gather(&covered)?;
        match once(&input)? {
            Outcome::Done(f) => return Ok((f, widenings)),
            Outcome::Wider(c) => {
                widenings += 1;
                covered = c;
                if widenings >= MAX_WIDENINGS {
                    covered = vec![expand(input.cell, f64::INFINITY, &frame.bounds, frame.space)];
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
            mesh_leaf(&plan.frame, mesher, plan.leaves[k].covered.clone(), |c| {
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
    let stats = merged.stats.clone();
    let (mesh, warnings) = terrain_from_merged(points, merged, terrain_opts)?;
    Ok((mesh, stats, warnings))
}

/// The 2.5D surface from the merged faces of [`TerrainMesher`] leaves (the merge step of
/// a distributed run): peeled and ordered exactly as [`terrain`] gives it.
///
/// # Errors
/// As [`terrain`].
pub fn terrain_from_merged(
    points: &[DVec3],
    merged: Merged,
    terrain_opts: &TerrainOptions,
) -> Result<(Mesh, Vec<Warning>), ReconstructError> {
    terrain::finish(points, merged.triangles, merged.dropped, terrain_opts)
}

#[cfg(test)]
mod tests;
