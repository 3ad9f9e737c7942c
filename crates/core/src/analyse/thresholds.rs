//! Volumetric thresholds (thesis 3.2): the solid cut into regions along its reduced
//! medial axis, one per segment and one per junction, with the portals between them.
//!
//! 1. Per segment, its interior spheres: centres every [`ThresholdOptions::spacing`]
//!    radii along it, each as large as fits inside the surface there.
//! 2. Where a segment's sphere centre lies inside a sphere of another segment at the
//!    same node, the two overlap: the farthest such centre from the node is the
//!    junction's extent along that segment (at most [`ThresholdOptions::MAX_EXTENT`]
//!    of the segment's length). Every node where two or more segments meet (junctions
//!    and corners) has a junction region.
//! 3. Each tetrahedron goes to a region by its centroid: the nearest segment, then
//!    the junction at either end if the centroid projects within its extent (the
//!    thesis: "the error produced by leaving the tetrahedra whole and assigning them
//!    based on their centroid is negligible"). Surface triangles are assigned the same
//!    way, for each region's area.
//! 4. A portal where a segment leaves a junction: the plane across the segment at the
//!    junction's extent (pushed along the segment past where the plane still cuts
//!    other workings too), and the surface's section in it around the segment (a
//!    polygon). The smallest cross-section of a segment is the least section area on
//!    planes across it every [`ThresholdOptions::sections`] radii between its portals.

use super::rmat::{Interior, Rmat};
use crate::geom::DVec3;
use crate::geom::distance::closest_point_on_segment;
use std::collections::BTreeMap;
use std::ops::ControlFlow;

/// Options of [`thresholds`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ThresholdOptions {
    /// Sphere spacing along a segment, in its mean radius.
    pub spacing: f64,
    /// Spacing of the sections across a segment, in its mean radius.
    pub sections: f64,
    /// Most sections per segment.
    pub max_sections: usize,
}

impl ThresholdOptions {
    /// Default [`ThresholdOptions::spacing`].
    pub const DEFAULT_SPACING: f64 = 0.25;
    /// Default [`ThresholdOptions::sections`].
    pub const DEFAULT_SECTIONS: f64 = 0.5;
    /// Default [`ThresholdOptions::max_sections`].
    pub const DEFAULT_MAX_SECTIONS: usize = 64;
    /// A junction reaches at most this fraction of a segment's length along it.
    pub const MAX_EXTENT: f64 = 0.45;
    /// A portal's outline keeps within this many of its segment's radii of the skeleton
    /// (a 4 x 4 m drift's corners are 1.4 of its 2 m radius away, more off centre).
    pub const CLEAN_REACH: f64 = 2.5;
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        ThresholdOptions {
            spacing: Self::DEFAULT_SPACING,
            sections: Self::DEFAULT_SECTIONS,
            max_sections: Self::DEFAULT_MAX_SECTIONS,
        }
    }
}

/// What a region is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RegionKind {
    /// The run of segment `n` between its portals.
    Segment(u32),
    /// The volume around node `n` where its segments' spheres overlap.
    Junction(u32),
}

/// A planar section of the surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// The point on the skeleton it is taken at.
    pub center: DVec3,
    /// Unit normal of its plane.
    pub normal: DVec3,
    /// The section's outline, counter-clockwise about `normal`.
    pub polygon: Vec<DVec3>,
    /// Its area.
    pub area: f64,
}

/// A sphere inside the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre (on the skeleton).
    pub center: DVec3,
    /// Radius.
    pub radius: f64,
}

/// One region of the solid.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Segment or junction.
    pub kind: RegionKind,
    /// Volume of its tetrahedra.
    pub volume: f64,
    /// Area of its surface triangles.
    pub area: f64,
    /// Tetrahedra assigned to it.
    pub tets: usize,
    /// Length along the skeleton (a segment's between its portals; 0 for a junction).
    pub length: f64,
    /// The smallest cross-section (a segment: across it between its portals; a
    /// junction: its smallest portal).
    pub smallest: Option<Section>,
    /// The smallest interior sphere of a segment outside the junctions.
    pub smallest_sphere: Option<Sphere>,
}

impl Region {
    /// A region of `kind` with nothing measured yet.
    fn empty(kind: RegionKind) -> Region {
        Region { kind, volume: 0.0, area: 0.0, tets: 0, length: 0.0, smallest: None, smallest_sphere: None }
    }
}

/// The boundary between a junction and a segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Portal {
    /// The junction's region (index into [`Thresholds::regions`]).
    pub junction: u32,
    /// The segment's region.
    pub segment: u32,
    /// The plane (normal from the junction into the segment) and polygon.
    pub section: Section,
}

/// Regions and portals of a solid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Thresholds {
    /// Segments first (region `s` is segment `s`), then one junction per node where two
    /// or more segments meet, in node order.
    pub regions: Vec<Region>,
    /// Portals, by junction then segment.
    pub portals: Vec<Portal>,
    /// Total volume of the tetrahedra.
    pub volume: f64,
    /// Total surface area.
    pub area: f64,
    /// Interior spheres of each segment.
    pub spheres: Vec<Vec<Sphere>>,
    /// The region of each of the tetrahedra's surface triangles ([`TetMesh::surface`](
    /// super::tets::TetMesh::surface), in order), as their areas were summed: what a
    /// view colours by region.
    pub surface_regions: Vec<u32>,
}

/// Cut the solid into regions along its skeleton.
pub fn thresholds(inside: &Interior, rmat: &Rmat, opts: &ThresholdOptions) -> Thresholds {
    let nodes = &rmat.nodes;
    let segs = &rmat.segments;
    let degree = rmat.degrees();
    let ends = |s: usize| (nodes[segs[s].from as usize].position, nodes[segs[s].to as usize].position);
    // 1. Spheres.
    let spheres: Vec<Vec<Sphere>> = (0..segs.len())
        .map(|s| {
            let (a, b) = ends(s);
            let r = 0.5 * (nodes[segs[s].from as usize].radius + nodes[segs[s].to as usize].radius);
            let step = (opts.spacing * r).max(1e-9);
            let m = ((a.distance(b) / step).ceil() as usize).clamp(1, 100_000);
            (0..=m)
                .map(|k| {
                    let c = a.lerp(b, k as f64 / m as f64);
                    Sphere { center: c, radius: inside.depth(c).max(0.0) }
                })
                .collect()
        })
        .collect();
    // 2. Extents: extent[(node, segment)].
    let mut at_node: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (s, g) in segs.iter().enumerate() {
        at_node.entry(g.from).or_default().push(s);
        at_node.entry(g.to).or_default().push(s);
    }
    let mut extent: BTreeMap<(u32, usize), f64> = BTreeMap::new();
    // The portal's section where `clean_extent` already cut it.
    let mut portal_at: BTreeMap<(u32, usize), Section> = BTreeMap::new();
    for (&v, list) in &at_node {
        if degree[v as usize] < 2 {
            continue;
        }
        let j = nodes[v as usize].position;
        // Only spheres near the node can overlap another segment's there.
        let near = 4.0 * list.iter().flat_map(|&s| spheres[s].iter()).map(|c| c.radius).fold(0.0, f64::max);
        let close: BTreeMap<usize, Vec<Sphere>> = list
            .iter()
            .map(|&t| (t, spheres[t].iter().copied().filter(|c| c.center.distance(j) < near).collect()))
            .collect();
        for &s in list {
            let len = rmat.length(s);
            let mut e: f64 = 0.0;
            for c in &close[&s] {
                let u = c.center.distance(j);
                if u <= 1e-9 || u > ThresholdOptions::MAX_EXTENT * len {
                    continue;
                }
                let inside_other = list.iter().filter(|&&t| t != s).any(|&t| {
                    close[&t]
                        .iter()
                        .any(|o| o.center.distance(j) > 1e-9 && o.center.distance(c.center) < o.radius)
                });
                if inside_other {
                    e = e.max(u);
                }
            }
            if e == 0.0 {
                e = nodes[v as usize].radius.min(ThresholdOptions::MAX_EXTENT * len);
            }
            let (e, clean) = clean_extent(inside, rmat, v, s, e);
            extent.insert((v, s), e);
            if let Some(section) = clean {
                portal_at.insert((v, s), section);
            }
        }
    }
    // Regions: segments, then junctions.
    let mut junction_region: BTreeMap<u32, u32> = BTreeMap::new();
    let mut regions: Vec<Region> =
        (0..segs.len()).map(|s| Region::empty(RegionKind::Segment(s as u32))).collect();
    for (v, &d) in degree.iter().enumerate() {
        if d >= 2 {
            junction_region.insert(v as u32, regions.len() as u32);
            regions.push(Region::empty(RegionKind::Junction(v as u32)));
        }
    }
    // 3. Assignment.
    let assign = |x: DVec3| -> u32 {
        let mut best = (f64::INFINITY, 0usize);
        for s in 0..segs.len() {
            let (a, b) = ends(s);
            let d = closest_point_on_segment(x, a, b).distance_squared(x);
            if d < best.0 {
                best = (d, s);
            }
        }
        let s = best.1;
        if segs.is_empty() {
            return 0;
        }
        let (a, b) = ends(s);
        let len = a.distance(b);
        let u = if len > 0.0 { (x - a).dot((b - a) / len) } else { 0.0 };
        let g = segs[s];
        if let Some(&e) = extent.get(&(g.from, s))
            && u < e
        {
            return junction_region[&g.from];
        }
        if let Some(&e) = extent.get(&(g.to, s))
            && len - u < e
        {
            return junction_region[&g.to];
        }
        s as u32
    };
    let mesh = inside.mesh;
    let mut volume = 0.0;
    if !regions.is_empty() {
        for (t, &c) in inside.centroid.iter().enumerate() {
            let r = assign(c) as usize;
            regions[r].volume += inside.volume[t];
            regions[r].tets += 1;
            volume += inside.volume[t];
        }
    }
    let mut area = 0.0;
    let mut surface_regions = Vec::with_capacity(if regions.is_empty() { 0 } else { mesh.surface.len() });
    for f in &mesh.surface {
        let [a, b, c] = f.map(|i| mesh.points[i as usize]);
        let x = (b - a).cross(c - a).length() * 0.5;
        area += x;
        if !regions.is_empty() {
            let r = assign((a + b + c) / 3.0);
            regions[r as usize].area += x;
            surface_regions.push(r);
        }
    }
    // 4. Portals and smallest sections.
    let mut portals = Vec::new();
    for (&(v, s), &e) in &extent {
        let g = segs[s];
        let (a, b) = ends(s);
        let dir = if g.from == v { (b - a).normalize_or_zero() } else { (a - b).normalize_or_zero() };
        let j = nodes[v as usize].position;
        let cut = portal_at.remove(&(v, s)).or_else(|| section(inside, j + dir * e, dir));
        if let Some(section) = cut {
            portals.push(Portal { junction: junction_region[&v], segment: s as u32, section });
        }
    }
    for p in &portals {
        let r = &mut regions[p.junction as usize];
        if r.smallest.as_ref().is_none_or(|x| p.section.area < x.area) {
            r.smallest = Some(p.section.clone());
        }
    }
    for s in 0..segs.len() {
        let g = segs[s];
        let (a, b) = ends(s);
        let len = a.distance(b);
        let dir = if len > 0.0 { (b - a) / len } else { DVec3::X };
        let e0 = extent.get(&(g.from, s)).copied().unwrap_or(0.0);
        let e1 = extent.get(&(g.to, s)).copied().unwrap_or(0.0);
        let (lo, hi) = (e0, (len - e1).max(e0));
        regions[s].length = hi - lo;
        let r = 0.5 * (nodes[g.from as usize].radius + nodes[g.to as usize].radius);
        let step = (opts.sections * r).max(1e-9);
        let count = (((hi - lo) / step).floor() as usize + 1).clamp(1, opts.max_sections.max(1));
        for k in 0..count {
            let u = if count == 1 { 0.5 * (lo + hi) } else { lo + (hi - lo) * k as f64 / (count - 1) as f64 };
            if let Some(sec) = section(inside, a + dir * u, dir)
                && regions[s].smallest.as_ref().is_none_or(|x| sec.area < x.area)
            {
                regions[s].smallest = Some(sec);
            }
        }
        for c in &spheres[s] {
            let u = c.center.distance(a);
            if u + 1e-9 >= lo
                && u <= hi + 1e-9
                && regions[s].smallest_sphere.is_none_or(|x: Sphere| c.radius < x.radius)
            {
                regions[s].smallest_sphere = Some(*c);
            }
        }
    }
    Thresholds { regions, portals, volume, area, spheres, surface_regions }
}

/// Push a junction's extent `e` along segment `s` (from node `v`) until the section
/// across it there is the segment's own: every corner of the outline within
/// [`ThresholdOptions::CLEAN_REACH`] radii of the skeleton. Near a junction a plane
/// across one drift can also cut the shaft or a crossing drift, and its outline then
/// takes both in (a portal far wider than the drift, reaching other workings): the
/// junction region takes that stretch instead. Steps of half a radius, at most to
/// [`ThresholdOptions::MAX_EXTENT`] of the segment. Returns the extent and its clean
/// section; where none is met, `e` as it was and no section.
fn clean_extent(inside: &Interior, rmat: &Rmat, v: u32, s: usize, e: f64) -> (f64, Option<Section>) {
    let g = rmat.segments[s];
    let (a, b) = (rmat.nodes[g.from as usize].position, rmat.nodes[g.to as usize].position);
    let len = a.distance(b);
    if len <= 0.0 {
        return (e, None);
    }
    // As the portals are cut (step 4), so the section found here is the portal's.
    let dir = if g.from == v { (b - a).normalize_or_zero() } else { (a - b).normalize_or_zero() };
    let j = rmat.nodes[v as usize].position;
    let r = 0.5 * (rmat.nodes[g.from as usize].radius + rmat.nodes[g.to as usize].radius);
    let mut at = e;
    while at <= ThresholdOptions::MAX_EXTENT * len {
        let p = j + dir * at;
        let clean = section(inside, p, dir)
            .filter(|sec| sec.polygon.iter().all(|q| q.distance(p) <= ThresholdOptions::CLEAN_REACH * r));
        if clean.is_some() {
            return (at, clean);
        }
        at += 0.5 * r.max(1e-9);
    }
    (e, None)
}

/// The section of the surface by the plane through `p` with normal `n`: the smallest
/// closed outline around `p`. `None` when no outline encloses `p`.
pub fn section(inside: &Interior, p: DVec3, n: DVec3) -> Option<Section> {
    let n = n.normalize_or_zero();
    if n == DVec3::ZERO {
        return None;
    }
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let mut reach = 4.0 * inside.depth(p).abs().max(1e-6);
    for _ in 0..4 {
        match outline(inside, p, n, u, v, reach) {
            Some(Ok(s)) => return Some(s),
            Some(Err(())) => reach *= 2.0,
            None => return None,
        }
    }
    None
}

/// `Some(Err)`: an outline around `p` may reach past `reach`; `None`: none is there.
fn outline(
    inside: &Interior,
    p: DVec3,
    n: DVec3,
    u: DVec3,
    v: DVec3,
    reach: f64,
) -> Option<Result<Section, ()>> {
    let b = crate::geom::Aabb { min: p - DVec3::splat(reach), max: p + DVec3::splat(reach) };
    let side = |q: DVec3| n.dot(q - p) >= 0.0;
    // Crossing pieces keyed by the mesh edges they join.
    let mut pieces: Vec<((u32, u32), (u32, u32))> = Vec::new();
    let mut point: BTreeMap<(u32, u32), DVec3> = BTreeMap::new();
    let _ = inside.surface.overlapping_with(&b, |_, corners, idx| {
        let s = corners.map(side);
        if s[0] == s[1] && s[1] == s[2] {
            return ControlFlow::Continue(());
        }
        let mut cross = Vec::with_capacity(2);
        for k in 0..3 {
            let (i, j) = (k, (k + 1) % 3);
            if s[i] != s[j] {
                let key = (idx[i].min(idx[j]), idx[i].max(idx[j]));
                let (a, c) = (corners[i], corners[j]);
                let (da, dc) = (n.dot(a - p), n.dot(c - p));
                let t = da / (da - dc);
                point.entry(key).or_insert_with(|| a + (c - a) * t.clamp(0.0, 1.0));
                cross.push(key);
            }
        }
        if cross.len() == 2 {
            pieces.push((cross[0], cross[1]));
        }
        ControlFlow::Continue(())
    });
    let mut at: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (i, (a, b)) in pieces.iter().enumerate() {
        at.entry(*a).or_default().push(i);
        at.entry(*b).or_default().push(i);
    }
    let mut used = vec![false; pieces.len()];
    let flat = |q: DVec3| [u.dot(q - p), v.dot(q - p)];
    let mut best: Option<Section> = None;
    let mut open_near = false;
    for start in 0..pieces.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let first = pieces[start].0;
        let mut keys = vec![first];
        let mut cur = pieces[start].1;
        let mut closed = false;
        loop {
            if cur == first {
                closed = true;
                break;
            }
            keys.push(cur);
            let Some(&next) = at[&cur].iter().find(|&&i| !used[i]) else { break };
            used[next] = true;
            cur = if pieces[next].0 == cur { pieces[next].1 } else { pieces[next].0 };
        }
        let poly: Vec<[f64; 2]> = keys.iter().map(|k| flat(point[k])).collect();
        if !closed {
            // An open chain leaves the box: it may be part of an outline around p.
            open_near = true;
            continue;
        }
        if !contains(&poly, [0.0, 0.0]) {
            continue;
        }
        let a2 = shoelace(&poly);
        let area = a2.abs();
        if best.as_ref().is_none_or(|s| area < s.area) {
            let mut pts: Vec<DVec3> = keys.iter().map(|k| point[k]).collect();
            if a2 < 0.0 {
                pts.reverse();
            }
            best = Some(Section { center: p, normal: n, polygon: pts, area });
        }
    }
    match best {
        Some(s) => Some(Ok(s)),
        None if open_near => Some(Err(())),
        None => None,
    }
}

fn shoelace(p: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        s += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * s
}

fn contains(p: &[[f64; 2]], q: [f64; 2]) -> bool {
    let mut inside = false;
    let mut j = p.len() - 1;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}
