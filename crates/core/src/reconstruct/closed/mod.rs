//! Closed surfaces from points (thesis 2.6.5): underground workings, caves, any
//! scanned body, where a height field cannot hold the shape.
//!
//! The crust family reconstructs from the Delaunay tetrahedralization of the samples:
//! 1. [`delaunay3`](super::delaunay3) of the points;
//! 2. every Delaunay ball is labelled inside or outside with the power crust's
//!    labelling (Amenta, Choi, Kolluri 2001: balls meeting deeply share a side, balls
//!    meeting shallowly and the two poles of a sample are on opposite sides), grown
//!    greedily from the outside by confidence;
//! 3. the surface is the boundary of the inside tetrahedra, as in Tight Cocone
//!    (Dey and Goswami 2003): closed and oriented by construction, with the samples
//!    as its vertices. Stray islands and bubbles are dropped, and every vertex whose
//!    umbrella is not one disk is mended by relabelling the tetrahedra around it, so
//!    the surface is a 2-manifold.
//!
//! Where the sampling is too thin for the shape, the surface still closes (large
//! triangles bridge the gap) and the report says where: the samples it could not
//! put on the surface, and the places closed over by large triangles, with counts
//! and bounding boxes.

mod label;
mod manifold;

use super::ReconstructError;
use super::delaunay3::{Delaunay3Error, Delaunay3Options, Tetrahedralization, delaunay3};
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use crate::survey::Warning;
use label::{Balls, Side};

/// Options of [`closed`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ClosedOptions {
    /// Inside pieces with less than this fraction of the largest piece's volume are
    /// dropped (and outside bubbles as small, filled).
    pub min_component: f64,
    /// A surface triangle with an edge longer than this many times the local sample
    /// spacing (its corners' nearest-neighbour distances) bridges thin sampling.
    pub thin_factor: f64,
    /// The tetrahedralization's options (threads).
    pub delaunay: Delaunay3Options,
}

impl ClosedOptions {
    /// Default [`ClosedOptions::min_component`].
    pub const DEFAULT_MIN_COMPONENT: f64 = 1e-3;
    /// Default [`ClosedOptions::thin_factor`].
    pub const DEFAULT_THIN_FACTOR: f64 = 4.0;
    /// Places listed in a warning.
    pub const LISTED_PLACES: usize = 3;
}

impl Default for ClosedOptions {
    fn default() -> Self {
        ClosedOptions {
            min_component: Self::DEFAULT_MIN_COMPONENT,
            thin_factor: Self::DEFAULT_THIN_FACTOR,
            delaunay: Delaunay3Options::default(),
        }
    }
}

/// A place on the surface and how much is there.
#[derive(Clone, Debug, PartialEq)]
pub struct Place {
    /// Samples (or triangles) in it.
    pub count: usize,
    /// Its bounding box.
    pub bounds: Aabb,
}

/// What [`closed`] found and did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClosedReport {
    /// Distinct points tetrahedralized.
    pub points: usize,
    /// Finite tetrahedra.
    pub tets: usize,
    /// Tetrahedra inside the surface.
    pub inside: usize,
    /// Inside pieces dropped as too small.
    pub islands: usize,
    /// Enclosed outside pockets filled as too small.
    pub bubbles: usize,
    /// Vertices whose umbrella had to be mended, tetrahedra relabelled for it, and
    /// vertices taken off the surface because mending failed.
    pub mended: (usize, usize, usize),
    /// Closed surfaces (connected components) and their total genus.
    pub surfaces: usize,
    /// Sum of the surfaces' genera (handles: tunnel loops).
    pub genus: usize,
    /// Samples left off the surface, by place (largest first).
    pub unused: Vec<Place>,
    /// Places closed over by large triangles (thin sampling), largest first.
    pub bridged: Vec<Place>,
}

impl ClosedReport {
    /// Samples left off the surface.
    pub fn unused_samples(&self) -> usize {
        self.unused.iter().map(|p| p.count).sum()
    }

    /// Triangles bridging thin sampling.
    pub fn bridging_triangles(&self) -> usize {
        self.bridged.iter().map(|p| p.count).sum()
    }
}

impl From<Delaunay3Error> for ReconstructError {
    fn from(e: Delaunay3Error) -> Self {
        match e {
            Delaunay3Error::Coplanar { points, normal } => {
                ReconstructError::Flat { points, normal: normal.to_array() }
            }
            Delaunay3Error::Collinear { points } => ReconstructError::Collinear(points),
            Delaunay3Error::TooFewPoints { distinct } => ReconstructError::TooFewPoints(distinct),
            other => ReconstructError::Triangulator(other.to_string()),
        }
    }
}

/// Reconstruct the closed surface the points sample.
///
/// Returns the surface (every point as a vertex; triangles counter-clockwise seen
/// from outside), what was done, and warnings that say where the sampling was too
/// thin.
///
/// # Errors
/// Points that enclose no volume (all in a plane, on a line, fewer than four).
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// use quarry_core::reconstruct::{closed, ClosedOptions};
/// // A sampled sphere of radius 10.
/// let n = 2000;
/// let pts: Vec<DVec3> = (0..n).map(|i| {
///     let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
///     let (r, a) = ((1.0 - z * z).sqrt(), i as f64 * 2.399963229728653);
///     DVec3::new(r * a.cos(), r * a.sin(), z) * 10.0
/// }).collect();
/// let (mesh, report, _) = closed(&pts, &ClosedOptions::default()).unwrap();
/// assert_eq!((report.surfaces, report.genus), (1, 0));
/// let v = mesh.signed_volume();
/// assert!((v / (4.0 / 3.0 * std::f64::consts::PI * 1000.0) - 1.0).abs() < 0.01);
/// ```
pub fn closed(
    points: &[DVec3],
    opts: &ClosedOptions,
) -> Result<(Mesh, ClosedReport, Vec<Warning>), ReconstructError> {
    let dt = delaunay3(points, &opts.delaunay)?;
    Ok(closed_from(&dt, opts))
}

/// [`closed`] on a tetrahedralization made already (its points are the cloud): the
/// global steps (labels, islands and bubbles, mending, the report), for a run whose
/// Delaunay tetrahedra were made in k-d regions and merged
/// ([`super::delaunay3::from_tets`]).
pub fn closed_from(dt: &Tetrahedralization, opts: &ClosedOptions) -> (Mesh, ClosedReport, Vec<Warning>) {
    let points = dt.points();
    let star = dt.vertex_tets();
    let balls = Balls::new(dt);
    let spacing = spacing(dt);
    let labels = label::label(dt, &balls, &star, &spacing);
    let mut side = labels.side;
    let cleaned = manifold::clean(dt, &mut side, opts.min_component);
    let repaired = manifold::make_manifold(dt, &star, &mut side, &labels.confidence);
    let triangles = manifold::boundary(dt, &side);
    let mut report = ClosedReport {
        points: points.len() - dt.duplicates().len(),
        tets: dt.finite_count(),
        inside: side.iter().filter(|&&s| s == Side::In).count(),
        islands: cleaned.islands,
        bubbles: cleaned.bubbles,
        mended: (repaired.vertices, repaired.flipped, repaired.carved),
        ..ClosedReport::default()
    };
    let mesh = Mesh::new(points.to_vec(), triangles);
    (report.surfaces, report.genus) = topology(&mesh);
    report.unused = unused_places(dt, &mesh);
    report.bridged = bridged_places(&mesh, &spacing, opts.thin_factor);
    let warnings = warnings(&report);
    (mesh, report, warnings)
}

/// Connected surfaces and their total genus, from V - E + F = 2 - 2g per surface.
fn topology(mesh: &Mesh) -> (usize, usize) {
    let n = mesh.vertices.len();
    let mut uf = UnionFind::new(n);
    for t in &mesh.triangles {
        uf.union(t[0], t[1]);
        uf.union(t[1], t[2]);
    }
    let mut used = vec![false; n];
    for t in &mesh.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    // Per root: vertices, faces (edges = 3F/2 on a closed surface).
    let mut v = vec![0i64; n];
    let mut f = vec![0i64; n];
    for (i, &u) in used.iter().enumerate() {
        if u {
            v[uf.find(i as u32) as usize] += 1;
        }
    }
    for t in &mesh.triangles {
        f[uf.find(t[0]) as usize] += 1;
    }
    let (mut surfaces, mut genus) = (0, 0);
    for r in 0..n {
        if f[r] > 0 {
            surfaces += 1;
            let chi = v[r] - 3 * f[r] / 2 + f[r];
            genus += ((2 - chi) / 2).max(0) as usize;
        }
    }
    (surfaces, genus)
}

/// Each vertex's nearest-neighbour distance (shortest Delaunay edge).
fn spacing(dt: &Tetrahedralization) -> Vec<f64> {
    let p = dt.points();
    let mut s = vec![f64::INFINITY; p.len()];
    for t in dt.finite_tets() {
        let v = dt.tets()[t];
        for i in 0..4 {
            for j in i + 1..4 {
                let d = p[v[i] as usize].distance(p[v[j] as usize]);
                s[v[i] as usize] = s[v[i] as usize].min(d);
                s[v[j] as usize] = s[v[j] as usize].min(d);
            }
        }
    }
    s
}

/// Samples that are no vertex of the surface (repeats aside), grouped by the
/// Delaunay edges between them.
fn unused_places(dt: &Tetrahedralization, mesh: &Mesh) -> Vec<Place> {
    let n = mesh.vertices.len();
    let mut on = vec![false; n];
    for t in &mesh.triangles {
        for &v in t {
            on[v as usize] = true;
        }
    }
    for d in dt.duplicates() {
        on[d.point as usize] = true;
    }
    let mut uf = UnionFind::new(n);
    for t in dt.finite_tets() {
        let v = dt.tets()[t];
        for i in 0..4 {
            for j in i + 1..4 {
                if !on[v[i] as usize] && !on[v[j] as usize] {
                    uf.union(v[i], v[j]);
                }
            }
        }
    }
    places((0..n).filter(|&i| !on[i]).map(|i| (uf.find(i as u32), mesh.vertices[i])))
}

/// Surface triangles longer than `factor` times their corners' spacing, grouped by
/// shared corners.
fn bridged_places(mesh: &Mesh, spacing: &[f64], factor: f64) -> Vec<Place> {
    let mut uf = UnionFind::new(mesh.vertices.len());
    let mut big = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let local = tri.iter().map(|&v| spacing[v as usize]).fold(0.0, f64::max);
        if longest > factor * local {
            uf.union(tri[0], tri[1]);
            uf.union(tri[1], tri[2]);
            big.push(t);
        }
    }
    places(big.iter().map(|&t| {
        let [a, b, c] = mesh.corners(t);
        (uf.find(mesh.triangles[t][0]), (a + b + c) / 3.0)
    }))
}

/// Group `(key, point)` pairs by key: count and box per group, largest first (ties
/// by key, so the order is fixed).
fn places(items: impl Iterator<Item = (u32, DVec3)>) -> Vec<Place> {
    let mut items: Vec<(u32, DVec3)> = items.collect();
    items.sort_by_key(|e| e.0);
    let mut out: Vec<(u32, Place)> = Vec::new();
    for (k, p) in items {
        match out.last_mut() {
            Some((key, place)) if *key == k => {
                place.count += 1;
                place.bounds.extend(p);
            }
            _ => {
                let mut bounds = Aabb::EMPTY;
                bounds.extend(p);
                out.push((k, Place { count: 1, bounds }));
            }
        }
    }
    out.sort_by(|a, b| b.1.count.cmp(&a.1.count).then(a.0.cmp(&b.0)));
    out.into_iter().map(|e| e.1).collect()
}

fn describe(places: &[Place]) -> String {
    let listed: Vec<String> = places
        .iter()
        .take(ClosedOptions::LISTED_PLACES)
        .map(|p| {
            let (a, b) = (p.bounds.min, p.bounds.max);
            format!(
                "{} in ({:.2}, {:.2}, {:.2})-({:.2}, {:.2}, {:.2})",
                p.count, a.x, a.y, a.z, b.x, b.y, b.z
            )
        })
        .collect();
    let more = places.len().saturating_sub(ClosedOptions::LISTED_PLACES);
    let tail = if more > 0 { format!(" and {more} more places") } else { String::new() };
    format!("{}{tail}", listed.join(", "))
}

fn warnings(r: &ClosedReport) -> Vec<Warning> {
    let mut w = Vec::new();
    let src = "reconstruct";
    if !r.unused.is_empty() {
        w.push(Warning::new(
            src,
            format!(
                "{} samples in {} places are not on the closed surface (sampled too thinly there, or noise): {}",
                r.unused_samples(),
                r.unused.len(),
                describe(&r.unused)
            ),
        ));
    }
    if !r.bridged.is_empty() {
        w.push(Warning::new(
            src,
            format!(
                "the closed surface spans thinly sampled gaps with {} large triangles in {} places: {}",
                r.bridging_triangles(),
                r.bridged.len(),
                describe(&r.bridged)
            ),
        ));
    }
    if r.islands + r.bubbles > 0 {
        w.push(Warning::new(
            src,
            format!(
                "dropped {} small detached pieces and filled {} small enclosed pockets",
                r.islands, r.bubbles
            ),
        ));
    }
    if r.mended.2 > 0 {
        w.push(Warning::new(
            src,
            format!("{} samples were taken off the surface to keep it a 2-manifold", r.mended.2),
        ));
    }
    w
}

/// Union-find over vertex indices (path halving, union by index: deterministic).
struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> UnionFind {
        UnionFind { parent: (0..n as u32).collect() }
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let g = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = g;
            x = g;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi as usize] = lo;
        }
    }
}

#[cfg(test)]
mod tests;
