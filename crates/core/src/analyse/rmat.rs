//! The reduced medial axis (`quarry tss2rmat`, thesis 3.1): the skeleton of a closed
//! surface as a graph of straight segments between ends, junctions and corners, each
//! node with the radius of the largest ball centred there inside the surface.
//!
//! Method:
//! 1. The medial axis from the Delaunay/Voronoi structure: the tetrahedra inside the
//!    surface ([`crate::analyse::tets`]); their circumcentres are the inner Voronoi
//!    vertices, and each sample's farthest one is its inner pole (Amenta's poles),
//!    with the circumradius as its radius. A pole whose ball reaches through the
//!    surface by more than [`RmatOptions::spike`] of its radius (or whose centre is
//!    outside) is a spike of a thinly sampled spot and is dropped.
//! 2. The reduction (3.1: "solids are reduced to points at their centroids and
//!    segments are formed between neighbours"): the inside tetrahedra joined across
//!    their shared faces (the inner Voronoi graph) are ordered by their graph distance
//!    from a root (or, on tetrahedra with no point added, cut into slabs by their
//!    corners' distance: [`SliceOrder`]) and cut into slices [`RmatOptions::step`] times the scale (the 90th
//!    percentile pole radius) thick; each connected piece of a slice becomes a node at
//!    its volume centroid, joined to the pieces it touches. A cross-section of a tunnel
//!    is one piece, so the nodes run down the tunnels' centres and split where they
//!    branch.
//! 3. Clean-up: branches ending within [`RmatOptions::spur`] radii of their junction
//!    are spurs of ragged slices and are dropped; junctions closer to each other than
//!    the sum of their radii share one volume and become one (thesis 3.2); each run
//!    between ends and junctions is cut into straight segments where it strays more
//!    than [`RmatOptions::bend`] radii from straight (Douglas-Peucker), the cuts being
//!    corners; every junction and corner is then placed where the lines fitted to its
//!    segments meet (least squares), and every end where the radius along its run
//!    first reaches the run's typical radius (the medial axis ends one radius short of
//!    a dead end).

use crate::analyse::tets::{TetError, TetMesh, TetOptions, tetrahedralize};
use crate::geom::{DVec3, total_order_key};
use crate::mesh::Mesh;
use crate::reconstruct::delaunay3::circumcenter;
use crate::reconstruct::delaunay3::predicates::orient;
use crate::spatial::TriangleBvh;
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

/// Options of [`rmat`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RmatOptions {
    /// Slice thickness, as a fraction of the scale (the 90th percentile pole radius).
    pub step: f64,
    /// A pole whose ball reaches through the surface by more than this fraction of its
    /// radius is a spike.
    pub spike: f64,
    /// A run is cut into two segments where it strays more than this many radii from
    /// the straight line between its ends.
    pub bend: f64,
    /// A branch from a junction to an end shorter than this many junction radii is a
    /// spur and is dropped.
    pub spur: f64,
    /// What is cut into slices, and by which distance.
    pub ordering: SliceOrder,
    /// The tetrahedra's options ([`TetOptions::delaunay_first`] by default: a closed
    /// reconstruction's Delaunay tetrahedra as they are).
    pub tets: TetOptions,
}

impl RmatOptions {
    /// Default [`RmatOptions::step`].
    pub const DEFAULT_STEP: f64 = 0.4;
    /// Default [`RmatOptions::spike`].
    pub const DEFAULT_SPIKE: f64 = 0.25;
    /// Default [`RmatOptions::bend`].
    pub const DEFAULT_BEND: f64 = 1.5;
    /// Default [`RmatOptions::spur`].
    pub const DEFAULT_SPUR: f64 = 1.5;
}

impl Default for RmatOptions {
    fn default() -> Self {
        RmatOptions {
            step: Self::DEFAULT_STEP,
            spike: Self::DEFAULT_SPIKE,
            bend: Self::DEFAULT_BEND,
            spur: Self::DEFAULT_SPUR,
            ordering: SliceOrder::Auto,
            tets: TetOptions { delaunay_first: true, ..TetOptions::default() },
        }
    }
}

/// How the reduction orders and cuts the solid into slices ([`RmatOptions::ordering`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SliceOrder {
    /// [`SliceOrder::Slabs`] on tetrahedra with no point added (the Delaunay
    /// tetrahedra of the surface's vertices: long and flat along the walls),
    /// [`SliceOrder::Centroids`] on refined ones.
    Auto,
    /// Each tetrahedron at its centroid, graph distance across shared faces (needs
    /// well-shaped tetrahedra: quality-refined ones).
    Centroids,
    /// Each tetrahedron at the mean of its corners' graph distance along the
    /// tetrahedra's edges.
    Corners,
    /// The corners' distance, linear in each tetrahedron, cut exactly at the slice
    /// levels: one item per slab of a tetrahedron between two levels.
    Slabs,
    /// The surface's vertices joined along its edges.
    Surface,
}

impl SliceOrder {
    /// What [`SliceOrder::Auto`] is on `tets`.
    pub fn resolve(self, tets: &TetMesh) -> SliceOrder {
        match self {
            SliceOrder::Auto if tets.steiner == 0 && tets.inside == 0 => SliceOrder::Slabs,
            SliceOrder::Auto => SliceOrder::Centroids,
            other => other,
        }
    }
}

/// Why a surface has no skeleton.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RmatError {
    /// The surface has no tetrahedra (open, degenerate, self-crossing).
    #[error("{0}")]
    Tets(#[from] TetError),
    /// The surface encloses nothing.
    #[error("the surface encloses no volume: there is no medial axis")]
    Empty,
}

/// What a skeleton node is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RmatKind {
    /// One segment ends here (a dead end).
    End,
    /// Two segments meet at an angle (a bend of one run).
    Corner,
    /// Three or more segments meet.
    Junction,
}

impl RmatKind {
    /// The word used in files.
    pub fn name(self) -> &'static str {
        match self {
            RmatKind::End => "end",
            RmatKind::Corner => "corner",
            RmatKind::Junction => "junction",
        }
    }
}

/// A node of the reduced medial axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RmatNode {
    /// Position (the surface's coordinates).
    pub position: DVec3,
    /// Radius of the largest ball centred here inside the surface.
    pub radius: f64,
    /// End, corner or junction.
    pub kind: RmatKind,
}

/// A straight segment between two nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct RmatSegment {
    /// First node.
    pub from: u32,
    /// Second node.
    pub to: u32,
}

/// The reduced medial axis of a closed surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rmat {
    /// Nodes.
    pub nodes: Vec<RmatNode>,
    /// Segments.
    pub segments: Vec<RmatSegment>,
    /// Inner poles found (distinct ones).
    pub poles: usize,
    /// Poles dropped as spikes.
    pub spikes: usize,
    /// The scale: the 90th percentile radius of the kept poles.
    pub scale: f64,
    /// Slice pieces the reduction started from.
    pub slices: usize,
}

impl Rmat {
    /// Node positions moved into the frame of `offset` and back, as a `.rmat` file holds
    /// them (`write::rmat` writes `position + offset`, reads `value - offset`): a skeleton
    /// computed and one read from its file are then the same numbers to the last bit.
    pub fn through_frame(&mut self, offset: DVec3) {
        for n in &mut self.nodes {
            n.position = (n.position + offset) - offset;
        }
    }

    /// Length of segment `s`.
    pub fn length(&self, s: usize) -> f64 {
        let g = self.segments[s];
        self.nodes[g.from as usize].position.distance(self.nodes[g.to as usize].position)
    }

    /// Nodes of `kind`.
    pub fn count(&self, kind: RmatKind) -> usize {
        self.nodes.iter().filter(|n| n.kind == kind).count()
    }

    /// Segments at each node.
    pub fn degrees(&self) -> Vec<usize> {
        let mut d = vec![0; self.nodes.len()];
        for s in &self.segments {
            d[s.from as usize] += 1;
            d[s.to as usize] += 1;
        }
        d
    }
}

/// An inner pole: a circumcentre of an inside tetrahedron, the farthest of a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pole {
    /// The ball's centre.
    pub center: DVec3,
    /// Its radius.
    pub radius: f64,
    /// The tetrahedron (index into [`TetMesh::tets`]).
    pub tet: u32,
    /// False for a spike.
    pub kept: bool,
}

/// The reduced medial axis of the solid a closed surface bounds.
///
/// # Errors
/// The surface has no tetrahedra ([`TetError`]) or encloses nothing.
pub fn rmat(mesh: &Mesh, opts: &RmatOptions) -> Result<Rmat, RmatError> {
    let tets = tetrahedralize(mesh, &opts.tets)?;
    Ok(reduce(&tets, opts)?.0)
}

/// The inside tetrahedra of `tets` with the surface they fill: shared faces, poles,
/// distances to the surface. Built once and used by [`reduce`] and the thresholds.
pub struct Interior<'a> {
    /// The tetrahedra.
    pub mesh: &'a TetMesh,
    /// The refined surface's triangles.
    pub surface: TriangleBvh,
    /// Centroid of each tetrahedron.
    pub centroid: Vec<DVec3>,
    /// Volume of each tetrahedron.
    pub volume: Vec<f64>,
    /// +1 when the surface's triangles face out of the solid, -1 when they face in.
    pub orientation: f64,
}

impl<'a> Interior<'a> {
    /// Build it.
    pub fn new(mesh: &'a TetMesh) -> Interior<'a> {
        let surface = TriangleBvh::from_parts(&mesh.points, &mesh.surface);
        let mut centroid = Vec::with_capacity(mesh.tets.len());
        let mut volume = Vec::with_capacity(mesh.tets.len());
        for t in &mesh.tets {
            let [a, b, c, d] = t.map(|i| mesh.points[i as usize]);
            centroid.push((a + b + c + d) * 0.25);
            volume.push((b - a).cross(c - a).dot(d - a) / 6.0);
        }
        let orientation = if mesh.surface_volume() >= 0.0 { 1.0 } else { -1.0 };
        Interior { mesh, surface, centroid, volume, orientation }
    }

    /// Distance from `p` to the surface, negative outside the solid.
    pub fn depth(&self, p: DVec3) -> f64 {
        self.depth_within(p, f64::INFINITY)
    }

    /// [`Interior::depth`] when the surface is known to come within `bound` of `p`
    /// (negative infinity when it does not).
    fn depth_within(&self, p: DVec3, bound: f64) -> f64 {
        match self.surface.closest(p, bound, |_| false) {
            Some(c) => {
                // `Closest::distance` is the distance itself (the BVH takes the root).
                let d = c.distance;
                let [a, b, q] = self.surface.corners(c.triangle);
                let n = (b - a).cross(q - a) * self.orientation;
                if n.dot(p - c.point) > 0.0 { -d } else { d }
            }
            None => f64::NEG_INFINITY,
        }
    }

    /// The inner poles: per surface vertex the inside tetrahedron with the largest
    /// circumradius, one pole per distinct tetrahedron (ascending), spikes marked.
    pub fn poles(&self, spike: f64) -> Vec<Pole> {
        let m = self.mesh;
        let radius: Vec<(DVec3, f64)> = m
            .tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|i| m.points[i as usize]);
                let o = circumcenter(a, b, c, d);
                (o, o.distance(a))
            })
            .collect();
        let mut best: Vec<u32> = vec![u32::MAX; m.points.len()];
        for (i, t) in m.tets.iter().enumerate() {
            for &v in t {
                let b = &mut best[v as usize];
                if *b == u32::MAX || radius[i].1 > radius[*b as usize].1 {
                    *b = i as u32;
                }
            }
        }
        let mut on_surface = vec![false; m.points.len()];
        for f in &m.surface {
            for &v in f {
                on_surface[v as usize] = true;
            }
        }
        let mut chosen: Vec<u32> =
            best.iter().zip(&on_surface).filter(|(b, s)| **s && **b != u32::MAX).map(|(b, _)| *b).collect();
        chosen.sort_unstable();
        chosen.dedup();
        let across = self.across();
        chosen
            .par_iter()
            .map(|&t| {
                let (center, r) = radius[t as usize];
                let surface_ball = m.tets[t as usize].iter().all(|&v| on_surface[v as usize]);
                let kept = r.is_finite() && self.kept(&across, t, center, r, spike, surface_ball);
                Pole { center, radius: r, tet: t, kept }
            })
            .collect()
    }

    /// Whether the pole of tetrahedron `t` (centre, radius `r`) is kept: its centre
    /// inside and the surface no nearer than `(1 - spike) r`. A surface nearer than
    /// that drops it whichever side the centre is on; when none is, a walk through
    /// the tetrahedra to the centre shows it inside (the surface's nearest triangle
    /// faces away from it), without the search for the nearest triangle, whose wall
    /// at about `r` all round a medial ball is most of the cost.
    fn kept(
        &self,
        across: &[[u32; 4]],
        t: u32,
        center: DVec3,
        r: f64,
        spike: f64,
        surface_ball: bool,
    ) -> bool {
        let reach = (1.0 - spike) * r;
        if !(reach > 0.0 && reach.is_finite()) {
            return self.kept_by_depth(center, r, spike, surface_ball);
        }
        if self.surface.within(center, reach) {
            return false;
        }
        match self.walk(across, t, center) {
            Some(_) => true,
            None => self.kept_by_depth(center, r, spike, surface_ball),
        }
    }

    /// [`Interior::kept`] from the centre's depth (the nearest triangle's distance,
    /// its side by that triangle's normal).
    fn kept_by_depth(&self, center: DVec3, r: f64, spike: f64, surface_ball: bool) -> bool {
        // A ball through four surface points reaches the surface within its radius:
        // the search may stop there.
        let bound = if surface_ball { r * (1.0 + 1e-9) + f64::MIN_POSITIVE } else { f64::INFINITY };
        let depth = self.depth_within(center, bound);
        depth > 0.0 && depth >= (1.0 - spike) * r
    }

    /// Per tetrahedron, per face (opposite corner `f`), the tetrahedron across it
    /// (`u32::MAX` across the surface).
    fn across(&self) -> Vec<[u32; 4]> {
        let m = self.mesh;
        let mut across = vec![[u32::MAX; 4]; m.tets.len()];
        for &(x, y) in &m.adjacent {
            let (tx, ty) = (m.tets[x as usize], m.tets[y as usize]);
            if let Some(f) = (0..4).find(|&f| !ty.contains(&tx[f])) {
                across[x as usize][f] = y;
            }
            if let Some(f) = (0..4).find(|&f| !tx.contains(&ty[f])) {
                across[y as usize][f] = x;
            }
        }
        across
    }

    /// The inside tetrahedron holding `p`, by a visibility walk from `t` (exact
    /// orientations; it ends on Delaunay tetrahedra); `None` when the walk would
    /// leave the solid, meets a flat tetrahedron or takes over [`WALK_STEPS`].
    fn walk(&self, across: &[[u32; 4]], mut t: u32, p: DVec3) -> Option<u32> {
        let m = self.mesh;
        let q = p.to_array();
        // The face the walk came in by: `p` is strictly on this side of it (the
        // predicate is exact), so it is not tested again.
        let mut came = usize::MAX;
        for _ in 0..WALK_STEPS {
            let corners = m.tets[t as usize];
            let c = corners.map(|v| m.points[v as usize].to_array());
            // The side of face f (corners f + 1, f + 2, f + 3) its own corner f is on,
            // from one orientation of the tetrahedron: (f + 1, f + 2, f + 3, f) is an
            // odd permutation of (0, 1, 2, 3) for even f, an even one for odd f (the
            // predicate is exact, so the signs are too).
            let whole = orient(&c[0], &c[1], &c[2], &c[3]);
            if whole == 0 {
                return None;
            }
            let mut next = None;
            for f in (0..4).filter(|&f| f != came) {
                let [i, j, k] = [(f + 1) % 4, (f + 2) % 4, (f + 3) % 4];
                let own = if f % 2 == 0 { -whole } else { whole };
                if orient(&c[i], &c[j], &c[k], &q) == -own {
                    next = Some(f);
                    break;
                }
            }
            match next {
                None => return Some(t),
                Some(f) if across[t as usize][f] != u32::MAX => {
                    t = across[t as usize][f];
                    // The shared face is opposite the corner the tetrahedron left lacks.
                    let next = m.tets[t as usize];
                    came = (0..4).find(|&g| !corners.contains(&next[g])).unwrap_or(usize::MAX);
                }
                Some(_) => return None,
            }
        }
        None
    }
}

/// The longest walk [`Interior::walk`] takes before the search decides instead.
const WALK_STEPS: usize = 4096;

/// [`rmat`] on tetrahedra made already; also hands back the poles.
///
/// # Errors
/// No tetrahedra.
pub fn reduce(tets: &TetMesh, opts: &RmatOptions) -> Result<(Rmat, Vec<Pole>), RmatError> {
    if tets.tets.is_empty() {
        return Err(RmatError::Empty);
    }
    reduce_inside(&Interior::new(tets), opts)
}

/// [`reduce`] on an [`Interior`] built already (the thresholds can then use the same
/// one: its surface BVH is built once).
///
/// # Errors
/// No tetrahedra.
pub fn reduce_inside(inside: &Interior, opts: &RmatOptions) -> Result<(Rmat, Vec<Pole>), RmatError> {
    let tets = inside.mesh;
    if tets.tets.is_empty() {
        return Err(RmatError::Empty);
    }
    let poles = inside.poles(opts.spike);
    let mut radii: Vec<f64> = poles.iter().filter(|p| p.kept).map(|p| p.radius).collect();
    radii.sort_by(f64::total_cmp);
    let scale = if radii.is_empty() {
        // No trustworthy pole: the size of the solid gives the scale.
        (inside.volume.iter().sum::<f64>()).cbrt() * 0.1
    } else {
        radii[(radii.len() * 9 / 10).min(radii.len() - 1)]
    };
    // A slice must be several sample spacings thick or its pieces fall apart (the
    // first runs on the 0.8 m tunnels, at 0.4 scale = 0.64 m, gave 24,319 pieces).
    let spacing = mean_edge(tets);
    let step = (opts.step * scale).max(3.0 * spacing).max(f64::MIN_POSITIVE);
    let mut carrier = match opts.ordering.resolve(tets) {
        SliceOrder::Surface => Carrier::surface(inside),
        SliceOrder::Corners => Carrier::tets_by_corners(inside),
        SliceOrder::Slabs => Carrier::slabs(inside, step),
        SliceOrder::Centroids | SliceOrder::Auto => Carrier::tets(inside),
    };
    let slices = slice(&mut carrier, step);
    let mut graph = SliceGraph::new(inside, &carrier, &slices);
    let slice_count = graph.pos.len();
    graph.prune_spurs(opts.spur);
    let mut out = graph.reduce(inside, opts.bend);
    tidy(&mut out, inside, opts.spur);
    out.poles = poles.len();
    out.spikes = poles.iter().filter(|p| !p.kept).count();
    out.scale = scale;
    out.slices = slice_count;
    Ok((out, poles))
}

/// Mean length of the surface's edges.
fn mean_edge(m: &TetMesh) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for f in &m.surface {
        for k in 0..3 {
            sum += m.points[f[k] as usize].distance(m.points[f[(k + 1) % 3] as usize]);
            n += 1;
        }
    }
    if n > 0 { sum / n as f64 } else { 0.0 }
}

/// Slice pieces: for each tetrahedron its piece, and the number of pieces.
struct Slices {
    piece: Vec<u32>,
    count: usize,
}

#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// What the slices are made of: items with a position, a weight, and neighbour pairs.
struct Carrier {
    pos: Vec<DVec3>,
    weight: Vec<f64>,
    pairs: Vec<(u32, u32)>,
    /// Each item's distance from its piece's root, when not the graph distance
    /// along `pairs`.
    dist: Option<Vec<f64>>,
}

impl Carrier {
    /// The inside tetrahedra (centroids, volumes) joined across shared faces.
    fn tets(inside: &Interior) -> Carrier {
        Carrier {
            pos: inside.centroid.clone(),
            weight: inside.volume.iter().map(|v| v.abs()).collect(),
            pairs: inside.mesh.adjacent.clone(),
            dist: None,
        }
    }

    /// The corners' graph distance along the tetrahedra's edges, linear in each
    /// tetrahedron, cut exactly at the slice levels: each item is the slab of one
    /// tetrahedron between two levels (at the centroid of its mid-level section, a
    /// share of the volume by the range it spans), joined to the same slice's slab
    /// across a face that reaches that slice, and to its own tetrahedron's slabs of the
    /// neighbouring slices. A large tetrahedron across a shaft spans several slices:
    /// one item per tetrahedron would join slices far apart.
    fn slabs(inside: &Interior, step: f64) -> Carrier {
        let m = inside.mesh;
        let d = corner_distances(m);
        let bin = |x: f64| (x / step).floor() as i64;
        // Slab items: offsets per tetrahedron, first bin per tetrahedron.
        let mut first = Vec::with_capacity(m.tets.len());
        let mut range = Vec::with_capacity(m.tets.len());
        let mut offsets = Vec::with_capacity(m.tets.len() + 1);
        offsets.push(0u32);
        for t in &m.tets {
            let f = t.map(|v| d[v as usize]);
            let (lo, hi) = (
                f.iter().copied().fold(f64::INFINITY, f64::min),
                f.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            let (a, b) = (bin(lo), bin(hi));
            first.push(a);
            range.push((lo, hi));
            offsets.push(offsets[offsets.len() - 1] + (b - a + 1) as u32);
        }
        let n = offsets[m.tets.len()] as usize;
        let mut pos = vec![DVec3::ZERO; n];
        let mut weight = vec![0.0; n];
        let mut dist = vec![0.0; n];
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(n * 2);
        for (ti, t) in m.tets.iter().enumerate() {
            let p = t.map(|v| m.points[v as usize]);
            let f = t.map(|v| d[v as usize]);
            let (lo, hi) = range[ti];
            let o = offsets[ti] as usize;
            let count = offsets[ti + 1] as usize - o;
            let vol = inside.volume[ti].abs();
            for k in 0..count {
                let b = first[ti] + k as i64;
                let (a, z) = ((b as f64 * step).max(lo), ((b + 1) as f64 * step).min(hi));
                let level = 0.5 * (a + z);
                let share = if hi > lo { ((z - a) / (hi - lo)).max(0.0) } else { 1.0 };
                let (mut sum, mut c) = (DVec3::ZERO, 0usize);
                for (i, j) in super::tets::EDGES {
                    let (fi, fj) = (f[i], f[j]);
                    if fi != fj && (fi.min(fj)..=fi.max(fj)).contains(&level) {
                        sum += p[i] + (p[j] - p[i]) * ((level - fi) / (fj - fi));
                        c += 1;
                    }
                }
                pos[o + k] = if c > 0 { sum / c as f64 } else { inside.centroid[ti] };
                weight[o + k] = vol * share;
                dist[o + k] = (b as f64 + 0.5) * step;
                if k > 0 {
                    pairs.push(((o + k - 1) as u32, (o + k) as u32));
                }
            }
        }
        for &(x, y) in &m.adjacent {
            let (tx, ty) = (&m.tets[x as usize], &m.tets[y as usize]);
            // The shared face's range of slices.
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in tx {
                if ty.contains(v) {
                    lo = lo.min(d[*v as usize]);
                    hi = hi.max(d[*v as usize]);
                }
            }
            for b in bin(lo)..=bin(hi) {
                let ix = offsets[x as usize] + (b - first[x as usize]) as u32;
                let iy = offsets[y as usize] + (b - first[y as usize]) as u32;
                pairs.push((ix.min(iy), ix.max(iy)));
            }
        }
        Carrier { pos, weight, pairs, dist: Some(dist) }
    }

    /// The inside tetrahedra, each at the mean of its corners' graph distances along
    /// the tetrahedra's edges (straight chords through the solid, so close to the
    /// distance inside it even where the tetrahedra are long and flat).
    fn tets_by_corners(inside: &Interior) -> Carrier {
        let m = inside.mesh;
        let d = corner_distances(m);
        let dist = m.tets.iter().map(|t| t.iter().map(|&v| d[v as usize]).sum::<f64>() * 0.25).collect();
        Carrier { dist: Some(dist), ..Carrier::tets(inside) }
    }

    /// The surface's vertices (a third of the area of their triangles each) joined
    /// along its edges.
    fn surface(inside: &Interior) -> Carrier {
        let m = inside.mesh;
        let mut weight = vec![0.0; m.points.len()];
        let mut pairs = Vec::with_capacity(m.surface.len() * 3);
        for f in &m.surface {
            let [a, b, c] = f.map(|i| m.points[i as usize]);
            let w = (b - a).cross(c - a).length() / 6.0;
            for k in 0..3 {
                weight[f[k] as usize] += w;
                let (x, y) = (f[k], f[(k + 1) % 3]);
                pairs.push((x.min(y), x.max(y)));
            }
        }
        pairs.par_sort_unstable();
        pairs.dedup();
        Carrier { pos: m.points.clone(), weight, pairs, dist: None }
    }
}

/// Each point's graph distance from its piece's root along the tetrahedra's edges.
fn corner_distances(m: &TetMesh) -> Vec<f64> {
    // Each point's tetrahedra (filed by corner), then its neighbours: the other corners
    // of those, each once (a stamp per point), ascending: the same lists as sorting
    // the six edges of every tetrahedron, without them.
    let n = m.points.len();
    let (start, around) = file_by(n, m.tets.len() * 4, |put| {
        for (i, t) in m.tets.iter().enumerate() {
            for &v in t {
                put(v, i as u32);
            }
        }
    });
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    // About 2 (points + tetrahedra) of them (Euler).
    let mut nbr: Vec<u32> = Vec::with_capacity(2 * (n + m.tets.len()) + 64);
    let mut stamp = vec![u32::MAX; n];
    for v in 0..n {
        let first = nbr.len();
        for &t in &around[start[v] as usize..start[v + 1] as usize] {
            for &u in &m.tets[t as usize] {
                if u as usize != v && stamp[u as usize] != v as u32 {
                    stamp[u as usize] = v as u32;
                    nbr.push(u);
                }
            }
        }
        nbr[first..].sort_unstable();
        offsets.push(nbr.len() as u32);
    }
    drop(around);
    graph_distance(&m.points, |v| &nbr[offsets[v as usize] as usize..offsets[v as usize + 1] as usize])
}

/// Items filed by key (CSR): offsets per key of `n` and the items, each key's in the
/// order `each` hands them to `put(key, item)` (`total` of them); `each` runs twice,
/// counting and filling.
fn file_by<F>(n: usize, total: usize, each: F) -> (Vec<u32>, Vec<u32>)
where
    F: Fn(&mut dyn FnMut(u32, u32)),
{
    let mut offsets = vec![0u32; n + 1];
    each(&mut |k, _| offsets[k as usize + 1] += 1);
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut items = vec![0u32; total];
    each(&mut |k, x| {
        items[fill[k as usize] as usize] = x;
        fill[k as usize] += 1;
    });
    (offsets, items)
}

/// Neighbour lists (CSR offsets and neighbours) of `n` items from pairs.
fn csr(n: usize, pairs: &[(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    file_by(n, pairs.len() * 2, |put| {
        for &(a, b) in pairs {
            put(a, b);
            put(b, a);
        }
    })
}

/// Graph distance from a root per connected piece (the item with the smallest x,
/// then index, of each piece not yet reached), along `neighbours(item)` with
/// Euclidean edge lengths between `pos`.
fn graph_distance<'n>(pos: &[DVec3], neighbours: impl Fn(u32) -> &'n [u32]) -> Vec<f64> {
    let n = pos.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut order: Vec<(i64, u32)> = (0..n as u32).map(|a| (total_order_key(pos[a as usize].x), a)).collect();
    order.sort_unstable();
    let mut heap = BinaryHeap::new();
    for &(_, root) in &order {
        if dist[root as usize].is_finite() {
            continue;
        }
        dist[root as usize] = 0.0;
        heap.push(Item(0.0, root));
        while let Some(Item(d, t)) = heap.pop() {
            if d > dist[t as usize] {
                continue;
            }
            let here = pos[t as usize];
            for &u in neighbours(t) {
                let e = d + here.distance(pos[u as usize]);
                if e < dist[u as usize] {
                    dist[u as usize] = e;
                    heap.push(Item(e, u));
                }
            }
        }
    }
    dist
}

fn slice(c: &mut Carrier, step: f64) -> Slices {
    let n = c.pos.len();
    let dist = match c.dist.take() {
        Some(d) => d,
        None => {
            let (offsets, nbr) = csr(n, &c.pairs);
            graph_distance(&c.pos, |t| &nbr[offsets[t as usize] as usize..offsets[t as usize + 1] as usize])
        }
    };
    let bin: Vec<i64> = dist.iter().map(|d| (d / step).floor() as i64).collect();
    let mut uf = UnionFind::new(n);
    for &(a, b) in &c.pairs {
        if bin[a as usize] == bin[b as usize] {
            uf.union(a, b);
        }
    }
    merge_fragments(c, &mut uf);
    let mut id = vec![u32::MAX; n];
    let mut piece = vec![0u32; n];
    let mut count = 0;
    for t in 0..n {
        let r = uf.find(t as u32) as usize;
        if id[r] == u32::MAX {
            id[r] = count;
            count += 1;
        }
        piece[t] = id[r];
    }
    Slices { piece, count: count as usize }
}

/// Fragments of a slice (a few tetrahedra by the wall cut off from their slice by the
/// ragged level set) would each become a node and a spur: every piece lighter than
/// [`FRAGMENT`] of the weighted median piece joins the neighbour it shares the most
/// faces with, lightest first, until none is left.
fn merge_fragments(c: &Carrier, uf: &mut UnionFind) {
    let n = c.pos.len();
    for _ in 0..8 {
        // Each item's piece (the roots do not change until the unions below).
        let root: Vec<u32> = (0..n as u32).map(|t| uf.find(t)).collect();
        let mut weight = vec![0.0; n];
        for t in 0..n {
            weight[root[t] as usize] += c.weight[t];
        }
        let mut sizes: Vec<f64> = weight.iter().copied().filter(|&w| w > 0.0).collect();
        sizes.sort_by(f64::total_cmp);
        let total: f64 = sizes.iter().sum();
        let (mut acc, mut median) = (0.0, 0.0);
        for &w in &sizes {
            acc += w;
            if acc >= 0.5 * total {
                median = w;
                break;
            }
        }
        let limit = FRAGMENT * median;
        let mut small: Vec<u32> =
            (0..n as u32).filter(|&r| root[r as usize] == r && weight[r as usize] < limit).collect();
        if small.is_empty() {
            break;
        }
        // The contacts of the small pieces only (piece, neighbour), sorted: each
        // neighbour's count is its run's length.
        let mut is_small = vec![false; n];
        for &r in &small {
            is_small[r as usize] = true;
        }
        let mut contact: Vec<(u32, u32)> = Vec::new();
        for &(a, b) in &c.pairs {
            let (ra, rb) = (root[a as usize], root[b as usize]);
            if ra != rb {
                if is_small[ra as usize] {
                    contact.push((ra, rb));
                }
                if is_small[rb as usize] {
                    contact.push((rb, ra));
                }
            }
        }
        contact.sort_unstable();
        small.sort_by(|&a, &b| weight[a as usize].total_cmp(&weight[b as usize]).then(a.cmp(&b)));
        let mut changed = false;
        for r in small {
            let mut best: Option<(u32, u32)> = None;
            let from = contact.partition_point(|&(x, _)| x < r);
            let mut i = from;
            while i < contact.len() && contact[i].0 == r {
                let o = contact[i].1;
                let mut j = i;
                while j < contact.len() && contact[j] == (r, o) {
                    j += 1;
                }
                let k = (j - i) as u32;
                if best.is_none_or(|(bk, bo)| k > bk || (k == bk && o < bo)) {
                    best = Some((k, o));
                }
                i = j;
            }
            if let Some((_, o)) = best {
                uf.union(r, o);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// A slice piece lighter than this fraction of the weighted median piece is a fragment.
const FRAGMENT: f64 = 0.25;

/// Union-find with path halving; the smaller index is the root.
struct UnionFind(Vec<u32>);

impl UnionFind {
    fn new(n: usize) -> UnionFind {
        UnionFind((0..n as u32).collect())
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            self.0[x as usize] = self.0[self.0[x as usize] as usize];
            x = self.0[x as usize];
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            let (lo, hi) = (a.min(b), a.max(b));
            self.0[hi as usize] = lo;
        }
    }
}

/// The graph of slice pieces.
struct SliceGraph {
    pos: Vec<DVec3>,
    radius: Vec<f64>,
    alive: Vec<bool>,
    adj: Vec<BTreeSet<u32>>,
}

impl SliceGraph {
    fn new(inside: &Interior, c: &Carrier, s: &Slices) -> SliceGraph {
        let mut vol = vec![0.0; s.count];
        let mut sum = vec![DVec3::ZERO; s.count];
        for (t, &p) in s.piece.iter().enumerate() {
            let v = c.weight[t];
            vol[p as usize] += v;
            sum[p as usize] += c.pos[t] * v;
        }
        let pos: Vec<DVec3> =
            sum.iter().zip(&vol).map(|(s, v)| if *v > 0.0 { *s / *v } else { *s }).collect();
        let radius = pos.par_iter().map(|&p| inside.depth(p).max(0.0)).collect();
        let mut adj = vec![BTreeSet::new(); s.count];
        for &(a, b) in &c.pairs {
            let (pa, pb) = (s.piece[a as usize], s.piece[b as usize]);
            if pa != pb {
                adj[pa as usize].insert(pb);
                adj[pb as usize].insert(pa);
            }
        }
        // Pieces of nothing (points no triangle uses) are left out.
        let alive = vol.iter().map(|&v| v > 0.0).collect();
        SliceGraph { pos, radius, alive, adj }
    }

    fn degree(&self, v: u32) -> usize {
        self.adj[v as usize].len()
    }

    /// Drop leaf branches shorter than `spur` radii of the junction they hang from.
    fn prune_spurs(&mut self, spur: f64) {
        loop {
            let mut changed = false;
            for leaf in 0..self.pos.len() as u32 {
                if !self.alive[leaf as usize] || self.degree(leaf) != 1 {
                    continue;
                }
                // Walk to the first node of degree >= 3.
                let mut chain = vec![leaf];
                let mut prev = u32::MAX;
                let mut cur = leaf;
                let mut length = 0.0;
                let junction = loop {
                    let next = self.adj[cur as usize].iter().copied().find(|&x| x != prev);
                    let Some(next) = next else { break None };
                    length += self.pos[cur as usize].distance(self.pos[next as usize]);
                    if self.degree(next) >= 3 {
                        break Some(next);
                    }
                    if self.degree(next) != 2 {
                        break None;
                    }
                    chain.push(next);
                    prev = cur;
                    cur = next;
                };
                let Some(j) = junction else { continue };
                if length < spur * self.radius[j as usize] {
                    for &c in &chain {
                        self.alive[c as usize] = false;
                        for x in std::mem::take(&mut self.adj[c as usize]) {
                            self.adj[x as usize].remove(&c);
                        }
                    }
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// Runs between key nodes (degree != 2), junction clusters, straight segments.
    fn reduce(&self, inside: &Interior, bend: f64) -> Rmat {
        let n = self.pos.len();
        let key = |v: u32| self.alive[v as usize] && self.degree(v) != 2;
        // Runs: from each key node along each neighbour to the next key node.
        let mut runs: Vec<Vec<u32>> = Vec::new();
        let mut seen_edge: BTreeSet<(u32, u32)> = BTreeSet::new();
        let edge = |a: u32, b: u32| (a.min(b), a.max(b));
        for v in 0..n as u32 {
            if !key(v) {
                continue;
            }
            for &w in &self.adj[v as usize] {
                if seen_edge.contains(&edge(v, w)) {
                    continue;
                }
                let mut run = vec![v];
                let (mut prev, mut cur) = (v, w);
                seen_edge.insert(edge(v, w));
                loop {
                    run.push(cur);
                    if key(cur) {
                        break;
                    }
                    let Some(next) = self.adj[cur as usize].iter().copied().find(|&x| x != prev) else {
                        break;
                    };
                    seen_edge.insert(edge(cur, next));
                    prev = cur;
                    cur = next;
                }
                runs.push(run);
            }
        }
        // Rings with no key node: start at their smallest node.
        for v in 0..n as u32 {
            if !self.alive[v as usize] || key(v) || self.adj[v as usize].is_empty() {
                continue;
            }
            let Some(&w) = self.adj[v as usize].iter().find(|&&w| !seen_edge.contains(&edge(v, w))) else {
                continue;
            };
            let mut run = vec![v];
            let (mut prev, mut cur) = (v, w);
            seen_edge.insert(edge(v, w));
            while cur != v {
                run.push(cur);
                let Some(next) = self.adj[cur as usize].iter().copied().find(|&x| x != prev) else { break };
                seen_edge.insert(edge(cur, next));
                prev = cur;
                cur = next;
            }
            run.push(v);
            runs.push(run);
        }
        // Junction clusters: key nodes of degree >= 3 joined by a run shorter than the
        // sum of their radii share one volume.
        let mut uf = UnionFind::new(n);
        let run_length = |r: &[u32]| {
            r.windows(2).map(|w| self.pos[w[0] as usize].distance(self.pos[w[1] as usize])).sum::<f64>()
        };
        let mut merged = vec![false; runs.len()];
        for (i, r) in runs.iter().enumerate() {
            let (a, b) = (r[0], r[r.len() - 1]);
            if a != b
                && self.degree(a) >= 3
                && self.degree(b) >= 3
                && run_length(r) < self.radius[a as usize] + self.radius[b as usize]
            {
                uf.union(a, b);
                merged[i] = true;
            }
        }
        // Nodes of the result: one per cluster root (key nodes), then corners.
        let mut nodes: Vec<RmatNode> = Vec::new();
        let mut node_of: BTreeMap<u32, u32> = BTreeMap::new();
        let mut members: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for v in 0..n as u32 {
            if key(v) {
                members.entry(uf.find(v)).or_default().push(v);
            }
        }
        for (root, m) in &members {
            let p = m.iter().map(|&v| self.pos[v as usize]).sum::<DVec3>() / m.len() as f64;
            node_of.insert(*root, nodes.len() as u32);
            nodes.push(RmatNode { position: p, radius: 0.0, kind: RmatKind::End });
        }
        // Straight pieces of every run, with the slice positions strictly inside each.
        let mut pieces: Vec<(u32, u32, Vec<DVec3>)> = Vec::new();
        let mut run_of: Vec<usize> = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            if merged[i] {
                continue;
            }
            let (a, b) = (node_of[&uf.find(r[0])], node_of[&uf.find(r[r.len() - 1])]);
            let pts: Vec<DVec3> = r.iter().map(|&v| self.pos[v as usize]).collect();
            let rad: Vec<f64> = r.iter().map(|&v| self.radius[v as usize]).collect();
            let mut typical = rad.clone();
            typical.sort_by(f64::total_cmp);
            let tol = bend * typical[typical.len() / 2];
            let mut cuts = vec![0, pts.len() - 1];
            douglas_peucker(&pts, 0, pts.len() - 1, tol, &mut cuts);
            if a == b && cuts.len() == 2 && pts.len() >= 4 {
                // A ring on one node: cut it at its farthest point and at a third.
                cuts.push(pts.len() / 3);
                cuts.push(2 * pts.len() / 3);
            }
            cuts.sort_unstable();
            cuts.dedup();
            let mut ids = Vec::with_capacity(cuts.len());
            for (k, &c) in cuts.iter().enumerate() {
                if k == 0 {
                    ids.push(a);
                } else if k == cuts.len() - 1 {
                    ids.push(b);
                } else {
                    ids.push(nodes.len() as u32);
                    nodes.push(RmatNode { position: pts[c], radius: 0.0, kind: RmatKind::Corner });
                }
            }
            for k in 0..cuts.len() - 1 {
                let inner = pts[cuts[k] + 1..cuts[k + 1]].to_vec();
                pieces.push((ids[k], ids[k + 1], inner));
                run_of.push(i);
            }
        }
        // Lines fitted to each piece's inner points, away from its ends.
        let mut degree = vec![0usize; nodes.len()];
        for p in &pieces {
            degree[p.0 as usize] += 1;
            degree[p.1 as usize] += 1;
        }
        let lines: Vec<Option<(DVec3, DVec3)>> = pieces
            .iter()
            .map(|(a, b, inner)| {
                let (pa, pb) = (nodes[*a as usize].position, nodes[*b as usize].position);
                let ra = inside.depth(pa).max(0.0);
                let rb = inside.depth(pb).max(0.0);
                let keep: Vec<DVec3> =
                    inner.iter().copied().filter(|p| p.distance(pa) > ra && p.distance(pb) > rb).collect();
                fit_line(if keep.len() >= 2 { &keep } else { inner })
            })
            .collect();
        let mut placed: Vec<DVec3> = nodes.iter().map(|n| n.position).collect();
        for (v, node) in nodes.iter().enumerate() {
            if degree[v] < 2 {
                continue;
            }
            let mut m = [[0.0f64; 3]; 3];
            let mut rhs = DVec3::ZERO;
            for (i, (a, b, _)) in pieces.iter().enumerate() {
                if *a as usize != v && *b as usize != v {
                    continue;
                }
                let Some((p, d)) = lines[i] else { continue };
                add_line(&mut m, &mut rhs, p, d);
            }
            // Within three radii of the cluster (whose mean may lie near a wall: then
            // the radius where the lines meet counts).
            if let Some(x) = solve3(m, rhs)
                && x.distance(node.position)
                    < 3.0 * inside.depth(node.position).abs().max(inside.depth(x)).max(f64::MIN_POSITIVE)
            {
                placed[v] = x;
            }
        }
        // Ends: where the radius along the run first reaches its typical radius.
        for (i, (a, b, inner)) in pieces.iter().enumerate() {
            for (end, forward) in [(*a, true), (*b, false)] {
                if degree[end as usize] != 1 || inner.is_empty() {
                    continue;
                }
                // The whole run's slice positions from the end (a corner cut near
                // the end leaves its piece a point or two: the run's radius counts).
                let run = &runs[run_of[i]];
                let mut path: Vec<DVec3> =
                    run[1..run.len() - 1].iter().map(|&v| self.pos[v as usize]).collect();
                if !forward {
                    path.reverse();
                }
                if path.is_empty() {
                    path = inner.clone();
                }
                let r: Vec<f64> = path.iter().map(|&p| inside.depth(p)).collect();
                let mut typical = r.clone();
                typical.sort_by(f64::total_cmp);
                // A run of a few slices has no typical radius (the sump below a shaft's
                // station: three): its deepest point gives it.
                let typical = if typical.len() >= SHORT_RUN {
                    typical[typical.len() / 2]
                } else {
                    typical[typical.len() - 1]
                };
                let target = 0.95 * typical;
                let on_line = |p: DVec3| match lines[i] {
                    Some((q, d)) => q + d * d.dot(p - q),
                    None => p,
                };
                let mut at = on_line(path[path.len() - 1]);
                if let Some(k) = r.iter().position(|&x| x >= target) {
                    // Slice centroids are a slice apart (several sample spacings, as
                    // much as a radius): the end lies between the last one short of
                    // the radius (or the end's own piece) and the first that reaches
                    // it, found on the run's line by bisection on the depth.
                    let before = if k > 0 { path[k - 1] } else { nodes[end as usize].position };
                    at = if k < inner.len() {
                        end_between(inside, on_line(before), on_line(path[k]), target)
                    } else {
                        end_between(inside, before, path[k], target)
                    };
                }
                placed[end as usize] = at;
            }
        }
        let mut segments: Vec<RmatSegment> =
            pieces.iter().filter(|p| p.0 != p.1).map(|p| RmatSegment { from: p.0, to: p.1 }).collect();
        segments.sort_by_key(|s| (s.from.min(s.to), s.from.max(s.to)));
        segments.dedup_by_key(|s| (s.from.min(s.to), s.from.max(s.to)));
        let mut d = vec![0usize; nodes.len()];
        for s in &segments {
            d[s.from as usize] += 1;
            d[s.to as usize] += 1;
        }
        for (v, node) in nodes.iter_mut().enumerate() {
            node.position = placed[v];
            node.radius = inside.depth(placed[v]).max(0.0);
            node.kind = match d[v] {
                0 | 1 => RmatKind::End,
                2 => RmatKind::Corner,
                _ => RmatKind::Junction,
            };
        }
        // Drop nodes without segments (a solid with no run: keep its one node).
        if !segments.is_empty() {
            let mut map = vec![u32::MAX; nodes.len()];
            let mut kept = Vec::new();
            for (v, node) in nodes.iter().enumerate() {
                if d[v] > 0 {
                    map[v] = kept.len() as u32;
                    kept.push(*node);
                }
            }
            for s in &mut segments {
                s.from = map[s.from as usize];
                s.to = map[s.to as usize];
            }
            nodes = kept;
        }
        Rmat { nodes, segments, ..Rmat::default() }
    }
}

/// A run of fewer slices than this has its deepest point as its typical radius.
const SHORT_RUN: usize = 5;

/// A segment shorter than this many radii of its larger end lies inside that end's
/// ball: its two nodes are one (a corner cut twice, a ring of pieces at a junction, the
/// pocket of a corner's outer wall).
const COLLAPSE: f64 = 1.5;

/// A dead end whose tip radius is under this fraction of its base's is a spur.
/// (0.6 dropped the 25 m stub off the shaft's top station, a 4 m drift off a 6 m
/// shaft, at 50k and 200k points.)
const THIN: f64 = 0.5;

/// A corner bending less than this (radians) is no corner: its two segments are one.
const STRAIGHT: f64 = 0.35;

/// Collapse segments shorter than [`COLLAPSE`] radii (the node with more segments, or
/// else the one that is not an end, stays), then straighten corners bending less than
/// [`STRAIGHT`]; kinds and radii follow.
fn tidy(r: &mut Rmat, inside: &Interior, spur: f64) {
    let key = |s: &RmatSegment| (s.from.min(s.to), s.from.max(s.to));
    loop {
        let degree = r.degrees();
        let short = (0..r.segments.len())
            .filter(|&s| {
                let g = r.segments[s];
                let big = r.nodes[g.from as usize].radius.max(r.nodes[g.to as usize].radius);
                r.length(s) < COLLAPSE * big
            })
            .min_by(|&a, &b| r.length(a).total_cmp(&r.length(b)).then(a.cmp(&b)));
        // A dead end shorter than `spur` radii of the node it hangs from, or thinning
        // to under [`THIN`] of that radius (the medial sheet toward a wall's edge, a
        // corner's outer pocket; a drift's face keeps its radius to the end), is a spur.
        let spurs = (0..r.segments.len()).filter(|&s| {
            let g = r.segments[s];
            let (tip, base) = if degree[g.from as usize] == 1 { (g.from, g.to) } else { (g.to, g.from) };
            if degree[tip as usize] != 1 || degree[base as usize] < 3 {
                return false;
            }
            let (t, b) = (r.nodes[tip as usize].radius, r.nodes[base as usize].radius);
            r.length(s) < spur * b || t < THIN * b
        });
        let short = short.or(spurs.min_by(|&a, &b| r.length(a).total_cmp(&r.length(b)).then(a.cmp(&b))));
        let Some(s) = short else { break };
        let g = r.segments[s];
        let (a, b) = (g.from.min(g.to), g.from.max(g.to));
        let (keep, gone) = if degree[b as usize] > degree[a as usize] { (b, a) } else { (a, b) };
        if degree[gone as usize] == 1 && degree[keep as usize] == 2 {
            // A corner next to an end is no corner: the run ends where the end is.
            r.nodes[keep as usize] = r.nodes[gone as usize];
        }
        merge_nodes(r, keep, gone);
    }
    diagonals(r, inside);
    loop {
        let degree = r.degrees();
        let mut straight = None;
        for v in 0..r.nodes.len() {
            if degree[v] != 2 {
                continue;
            }
            let at: Vec<usize> = (0..r.segments.len())
                .filter(|&s| r.segments[s].from as usize == v || r.segments[s].to as usize == v)
                .collect();
            let other = |s: usize| {
                let g = r.segments[s];
                if g.from as usize == v { g.to } else { g.from }
            };
            let (x, y) = (other(at[0]), other(at[1]));
            if x == y {
                continue;
            }
            let p = r.nodes[v].position;
            let (dx, dy) = (p - r.nodes[x as usize].position, r.nodes[y as usize].position - p);
            if dx.angle_between(dy) < STRAIGHT {
                straight = Some((v, at, x, y));
                break;
            }
        }
        let Some((_, at, x, y)) = straight else { break };
        r.segments[at[0]] = RmatSegment { from: x.min(y), to: x.max(y) };
        r.segments.remove(at[1]);
        r.segments.sort_by_key(key);
        r.segments.dedup_by_key(|t| key(t));
        compact(r);
    }
    let degree = r.degrees();
    for (v, node) in r.nodes.iter_mut().enumerate() {
        node.radius = inside.depth(node.position).max(0.0);
        node.kind = match degree[v] {
            0 | 1 => RmatKind::End,
            2 => RmatKind::Corner,
            _ => RmatKind::Junction,
        };
    }
}

/// A segment between two nodes that are not ends, one of them a corner, shorter than
/// this many radii of its larger end is a bend cut across its diagonal.
const DIAGONAL: f64 = 3.0;

/// Two corners each bending less than this (radians) share one bend.
const WIDE: f64 = 1.05;

/// How far the run turns at corner `v` (radians; 0 unless two segments meet there).
fn bend(r: &Rmat, v: u32) -> f64 {
    let other: Vec<u32> = r
        .segments
        .iter()
        .filter_map(|g| {
            if g.from == v {
                Some(g.to)
            } else if g.to == v {
                Some(g.from)
            } else {
                None
            }
        })
        .collect();
    if other.len() != 2 {
        return 0.0;
    }
    let p = r.nodes[v as usize].position;
    (p - r.nodes[other[0] as usize].position).angle_between(r.nodes[other[1] as usize].position - p)
}

/// Bends cut across their diagonal (the slices round a right-angled bend of a square
/// drift along its diagonal medial sheet, and Douglas-Peucker cuts the run at both
/// ends of it): the two nodes become one, where the lines of their other segments
/// meet (when they meet inside the solid, within the segment's length of both).
fn diagonals(r: &mut Rmat, inside: &Interior) {
    let key = |s: &RmatSegment| (s.from.min(s.to), s.from.max(s.to));
    let mut tried: BTreeSet<(u32, u32)> = BTreeSet::new();
    loop {
        let degree = r.degrees();
        let cut = (0..r.segments.len())
            .filter(|&s| {
                let g = r.segments[s];
                let (da, db) = (degree[g.from as usize], degree[g.to as usize]);
                let big = r.nodes[g.from as usize].radius.max(r.nodes[g.to as usize].radius);
                let reach = if da == 2 && db == 2 && bend(r, g.from) < WIDE && bend(r, g.to) < WIDE {
                    5.0
                } else {
                    DIAGONAL
                };
                da >= 2
                    && db >= 2
                    && (da == 2 || db == 2)
                    && r.length(s) < reach * big
                    && !tried.contains(&key(&g))
            })
            .min_by(|&a, &b| r.length(a).total_cmp(&r.length(b)).then(a.cmp(&b)));
        let Some(s) = cut else { break };
        let g = r.segments[s];
        tried.insert(key(&g));
        let (a, b) = (g.from, g.to);
        let mut m = [[0.0f64; 3]; 3];
        let mut rhs = DVec3::ZERO;
        let mut lines = 0;
        for (t, h) in r.segments.iter().enumerate() {
            if t == s {
                continue;
            }
            let (at, other) = if h.from == a || h.from == b {
                (h.from, h.to)
            } else if h.to == a || h.to == b {
                (h.to, h.from)
            } else {
                continue;
            };
            let (p, q) = (r.nodes[at as usize].position, r.nodes[other as usize].position);
            if p == q {
                continue;
            }
            add_line(&mut m, &mut rhs, p, (q - p).normalize());
            lines += 1;
        }
        let length = r.length(s);
        let (pa, pb) = (r.nodes[a as usize].position, r.nodes[b as usize].position);
        let Some(x) = (if lines >= 2 { solve3(m, rhs) } else { None }) else { continue };
        if x.distance(pa) > length || x.distance(pb) > length || inside.depth(x) <= 0.0 {
            continue;
        }
        let (keep, gone) = (a.min(b), a.max(b));
        r.nodes[keep as usize].position = x;
        r.nodes[keep as usize].radius = inside.depth(x);
        merge_nodes(r, keep, gone);
        tried.clear();
    }
}

/// Adds the line through `p` along unit `d` to the least-squares system `m x = rhs` of
/// the point nearest a set of lines: (I - d d^T) x = (I - d d^T) p.
fn add_line(m: &mut [[f64; 3]; 3], rhs: &mut DVec3, p: DVec3, d: DVec3) {
    let proj = |x: DVec3| x - d * d.dot(x);
    for (k, row) in m.iter_mut().enumerate() {
        let e = proj(DVec3::AXES[k]);
        row[0] += e.x;
        row[1] += e.y;
        row[2] += e.z;
    }
    *rhs += proj(p);
}

/// Node `gone` becomes `keep`: segments renumbered, loops and repeats dropped, unused
/// nodes removed.
fn merge_nodes(r: &mut Rmat, keep: u32, gone: u32) {
    let key = |s: &RmatSegment| (s.from.min(s.to), s.from.max(s.to));
    for t in &mut r.segments {
        for v in [&mut t.from, &mut t.to] {
            if *v == gone {
                *v = keep;
            }
        }
    }
    r.segments.retain(|t| t.from != t.to);
    r.segments.sort_by_key(key);
    r.segments.dedup_by_key(|t| key(t));
    compact(r);
}

/// Drop nodes no segment uses (when there are segments), renumbering the rest.
fn compact(r: &mut Rmat) {
    if r.segments.is_empty() {
        return;
    }
    let degree = r.degrees();
    let mut map = vec![u32::MAX; r.nodes.len()];
    let mut kept = Vec::new();
    for (v, node) in r.nodes.iter().enumerate() {
        if degree[v] > 0 {
            map[v] = kept.len() as u32;
            kept.push(*node);
        }
    }
    for s in &mut r.segments {
        s.from = map[s.from as usize];
        s.to = map[s.to as usize];
    }
    r.nodes = kept;
}

/// Where the depth first reaches `target` going from `short` (under it) to `deep`
/// (reaching it), by bisection; `short` when it reaches it already.
fn end_between(inside: &Interior, short: DVec3, deep: DVec3, target: f64) -> DVec3 {
    let (mut lo, mut hi) = (short, deep);
    if inside.depth(lo) >= target {
        return lo;
    }
    // 2^-24 of a slice: well under a sample spacing, a fixed count for determinism.
    for _ in 0..24 {
        let mid = (lo + hi) * 0.5;
        if inside.depth(mid) >= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Douglas-Peucker: indices of the points where the polyline strays more than `tol`.
fn douglas_peucker(p: &[DVec3], i: usize, j: usize, tol: f64, out: &mut Vec<usize>) {
    if j <= i + 1 {
        return;
    }
    let (a, b) = (p[i], p[j]);
    let mut worst = (0.0, i);
    for (k, &q) in p.iter().enumerate().take(j).skip(i + 1) {
        let d = crate::geom::distance::closest_point_on_segment(q, a, b).distance(q);
        if d > worst.0 {
            worst = (d, k);
        }
    }
    if worst.0 > tol {
        out.push(worst.1);
        douglas_peucker(p, i, worst.1, tol, out);
        douglas_peucker(p, worst.1, j, tol, out);
    }
}

/// A line through points (their mean, principal direction), if they spread.
fn fit_line(p: &[DVec3]) -> Option<(DVec3, DVec3)> {
    if p.len() < 2 {
        return None;
    }
    let c = p.iter().copied().sum::<DVec3>() / p.len() as f64;
    // Power iteration on the covariance, started along the chord.
    let mut d = p[p.len() - 1] - p[0];
    if d.length_squared() == 0.0 {
        return None;
    }
    for _ in 0..16 {
        let mut e = DVec3::ZERO;
        for &q in p {
            let x = q - c;
            e += x * x.dot(d);
        }
        if e.length_squared() == 0.0 {
            return None;
        }
        d = e.normalize();
    }
    Some((c, d))
}

/// Solve a symmetric 3x3 system; `None` when it is near singular (parallel lines).
fn solve3(m: [[f64; 3]; 3], b: DVec3) -> Option<DVec3> {
    let a = glam::DMat3::from_cols_array_2d(&m).transpose();
    let det = a.determinant();
    let size = m.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    if size == 0.0 || det.abs() < 1e-3 * size * size * size {
        return None;
    }
    Some(a.inverse() * b)
}

#[cfg(test)]
mod tests;
