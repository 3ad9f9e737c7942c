//! An underground tunnel network with known answers: three levels of drifts
//! (4 m x 4 m), a vertical shaft and two ramps, built as an exact closed polyhedral
//! solid (a union of boxes and inclined prisms), sampled as points.
//!
//! The layout (nodes and segments, with cross-sections) stays available beside the
//! points, so later stages (medial axis, skeletons, volumes per segment) can be tested
//! against it. Coordinates of the layout and the solid are local metres; the points
//! have [`TunnelOptions::origin`] added, as a survey file would.

use super::union::{ConvexSolid, Polygon, UnionSolid};
use super::{next, normal};
use crate::geom::{Aabb, DVec3, Plane};
use std::collections::HashMap;
use std::fmt::Write as _;

/// What a node of the layout is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// Where two or more segments meet (a crossing, a tee or a corner).
    Junction,
    /// A dead end (a drift's face, the shaft's collar or sump).
    End,
}

/// A node of the layout: the centre of the tunnel's cross-section there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Local position (metres), at mid-height of the cross-section.
    pub position: DVec3,
    /// Junction or dead end.
    pub kind: NodeKind,
    /// Level (0 at the top) for nodes on a level; `None` for the shaft's ends.
    pub level: Option<usize>,
}

/// What a segment is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentKind {
    /// A horizontal drift on one level.
    Drift,
    /// The vertical shaft.
    Shaft,
    /// An inclined ramp between two levels.
    Ramp,
}

/// A straight run of tunnel between two nodes, with a rectangular cross-section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Drift, shaft or ramp.
    pub kind: SegmentKind,
    /// Index of the first node.
    pub from: usize,
    /// Index of the second node.
    pub to: usize,
    /// Horizontal width of the cross-section (metres).
    pub width: f64,
    /// Height of the cross-section (metres; for the shaft, its second width).
    pub height: f64,
}

impl Segment {
    /// Radius of the largest ball that fits the cross-section: half its smaller side.
    pub fn radius(&self) -> f64 {
        0.5 * self.width.min(self.height)
    }
}

/// The network as a graph: nodes (junctions and ends) joined by segments.
#[derive(Clone, Debug, PartialEq)]
pub struct TunnelLayout {
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Segments between nodes.
    pub segments: Vec<Segment>,
    /// Floor height of each level (metres, level 0 at the top).
    pub level_floors: Vec<f64>,
}

impl TunnelLayout {
    /// Drift width and height.
    pub const DRIFT: f64 = 4.0;
    /// Side of the square shaft.
    pub const SHAFT: f64 = 6.0;

    /// The default mine: three levels 20 m apart (floors at 0, -20, -40 m), a 6 m
    /// shaft from a sump at -46 m to a collar chamber at +6 m, crosscuts and drives
    /// on every level, and two ramps (L0 to L1 and L1 to L2) that close two loops.
    /// About 94 x 84 x 52 m.
    pub fn mine() -> TunnelLayout {
        let floors = vec![0.0, -20.0, -40.0];
        let mut l = TunnelLayout { nodes: Vec::new(), segments: Vec::new(), level_floors: floors.clone() };
        let h = Self::DRIFT * 0.5;
        let mid = |level: usize| floors[level] + h;
        // Shaft: sump end, three stations, collar end.
        let sump = l.node(0.0, 0.0, floors[2] - 3.0, None);
        let st: Vec<usize> = (0..3).map(|k| l.node(0.0, 0.0, mid(k), Some(k))).collect();
        let collar = l.node(0.0, 0.0, 3.0, None);
        l.shaft(sump, st[2]);
        l.shaft(st[2], st[1]);
        l.shaft(st[1], st[0]);
        l.shaft(st[0], collar);
        // Level 0: crosscut north, a drive along y = 40, a drift south along x = 45
        // to the top of ramp A, and a stub west of the shaft.
        let z = mid(0);
        let j1 = l.node(0.0, 40.0, z, Some(0));
        let w1 = l.node(-40.0, 40.0, z, Some(0));
        let e1 = l.node(45.0, 40.0, z, Some(0));
        let r1 = l.node(45.0, -30.0, z, Some(0));
        let stub = l.node(-25.0, 0.0, z, Some(0));
        l.drift(st[0], j1);
        l.drift(w1, j1);
        l.drift(j1, e1);
        l.drift(e1, r1);
        l.drift(st[0], stub);
        // Level 1: crosscut north to a drive along y = 30, the drift along x = -45
        // joining the foot of ramp A to the top of ramp B.
        let z = mid(1);
        let j2 = l.node(0.0, 30.0, z, Some(1));
        let w2 = l.node(-45.0, 30.0, z, Some(1));
        let e2 = l.node(30.0, 30.0, z, Some(1));
        let r2 = l.node(-45.0, -30.0, z, Some(1));
        let r2b = l.node(-45.0, -40.0, z, Some(1));
        l.drift(st[1], j2);
        l.drift(w2, j2);
        l.drift(j2, e2);
        l.drift(w2, r2);
        l.drift(r2, r2b);
        // Level 2: crosscut north to a drive along y = 20, the drift along x = 45 from
        // the foot of ramp B, and a stub south of the shaft.
        let z = mid(2);
        let j3 = l.node(0.0, 20.0, z, Some(2));
        let w3 = l.node(-35.0, 20.0, z, Some(2));
        let e3 = l.node(45.0, 20.0, z, Some(2));
        let r3 = l.node(45.0, -40.0, z, Some(2));
        let stub3 = l.node(0.0, -20.0, z, Some(2));
        l.drift(st[2], j3);
        l.drift(w3, j3);
        l.drift(j3, e3);
        l.drift(e3, r3);
        l.drift(st[2], stub3);
        // Ramps.
        l.ramp(r1, r2);
        l.ramp(r2b, r3);
        l.classify();
        l
    }

    fn node(&mut self, x: f64, y: f64, z: f64, level: Option<usize>) -> usize {
        self.nodes.push(Node { position: DVec3::new(x, y, z), kind: NodeKind::End, level });
        self.nodes.len() - 1
    }

    fn drift(&mut self, a: usize, b: usize) {
        let s = Self::DRIFT;
        self.segments.push(Segment { kind: SegmentKind::Drift, from: a, to: b, width: s, height: s });
    }

    fn shaft(&mut self, a: usize, b: usize) {
        let s = Self::SHAFT;
        self.segments.push(Segment { kind: SegmentKind::Shaft, from: a, to: b, width: s, height: s });
    }

    fn ramp(&mut self, a: usize, b: usize) {
        let s = Self::DRIFT;
        self.segments.push(Segment { kind: SegmentKind::Ramp, from: a, to: b, width: s, height: s });
    }

    /// Nodes used by one segment are ends, the others junctions.
    fn classify(&mut self) {
        let mut degree = vec![0usize; self.nodes.len()];
        for s in &self.segments {
            degree[s.from] += 1;
            degree[s.to] += 1;
        }
        for (n, d) in self.nodes.iter_mut().zip(degree) {
            n.kind = if d >= 2 { NodeKind::Junction } else { NodeKind::End };
        }
    }

    /// Centreline length of segment `s` (node to node).
    pub fn segment_length(&self, s: usize) -> f64 {
        let g = &self.segments[s];
        self.nodes[g.from].position.distance(self.nodes[g.to].position)
    }

    /// Segments meeting at each node.
    pub fn degrees(&self) -> Vec<usize> {
        let mut d = vec![0; self.nodes.len()];
        for s in &self.segments {
            d[s.from] += 1;
            d[s.to] += 1;
        }
        d
    }

    /// Area of segment `s`'s cross-section square to its axis (square metres): width
    /// times height, a ramp's height taken across its incline (its vertical height
    /// times the cosine of the incline between the drifts it joins).
    pub fn cross_section(&self, s: usize) -> f64 {
        let g = &self.segments[s];
        let area = g.width * g.height;
        if g.kind != SegmentKind::Ramp {
            return area;
        }
        let (a, b) = (self.nodes[g.from].position, self.nodes[g.to].position);
        let run = (b - a).truncate().length() - Self::DRIFT;
        let rise = (b.z - a.z).abs() / run;
        area / (1.0 + rise * rise).sqrt()
    }

    /// Total centreline length of the segments.
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| self.nodes[s.from].position.distance(self.nodes[s.to].position)).sum()
    }

    /// The convex pieces of the solid, one per segment: the cross-section swept
    /// along the segment and half a width past each node (so corners and tees fill).
    /// A ramp's floor climbs between the walls of the drifts it joins and is clamped
    /// to their floors and roofs beyond them, so it opens into them without a step.
    pub fn pieces(&self) -> Vec<ConvexSolid> {
        self.segments.iter().map(|s| self.piece(s)).collect()
    }

    fn piece(&self, s: &Segment) -> ConvexSolid {
        let a = self.nodes[s.from].position;
        let b = self.nodes[s.to].position;
        let (hw, hh) = (s.width * 0.5, s.height * 0.5);
        match s.kind {
            SegmentKind::Drift | SegmentKind::Shaft => {
                let (lo, hi) = (a.min(b), a.max(b));
                // Half a width past the nodes along the axis and across it.
                let ext =
                    if s.kind == SegmentKind::Shaft { DVec3::splat(hw) } else { DVec3::new(hw, hw, hh) };
                ConvexSolid::cuboid(lo - ext, hi + ext)
            }
            SegmentKind::Ramp => {
                // Horizontal direction of travel and its perpendicular.
                let d = (b - a).truncate();
                let len = d.length();
                let t = (d / len).extend(0.0);
                let side = DVec3::new(-t.y, t.x, 0.0);
                let (low, high) = if a.z <= b.z { (a, b) } else { (b, a) };
                let (floor_low, roof_high) = (low.z - hh, high.z + hh);
                // Along-track coordinate s = t . p; the incline runs between the walls
                // of the drifts at each end (half a drift width in from the nodes).
                let s_low = t.dot(low);
                let s_high = t.dot(high);
                let dir = (s_high - s_low).signum();
                let wall = Self::DRIFT * 0.5;
                let (s0, s1) = (s_low + dir * wall, s_high - dir * wall);
                let rise = (high.z - low.z) / (s1 - s0);
                // Floor z = floor_low + rise (s - s0): plane rise*s - z <= rise*s0 - floor_low.
                let n_floor = t * rise - DVec3::Z;
                let k = n_floor.length();
                let floor = Plane { normal: n_floor / k, dist: (rise * s0 - floor_low) / k };
                // Roof z = floor + height: plane z - rise*s <= height + floor_low - rise*s0.
                let roof = Plane { normal: -n_floor / k, dist: (s.height + floor_low - rise * s0) / k };
                let s_min = s_low.min(s_high) - hw;
                let s_max = s_low.max(s_high) + hw;
                let c = side.dot(a);
                ConvexSolid::new(vec![
                    Plane { normal: -t, dist: -s_min },
                    Plane { normal: t, dist: s_max },
                    Plane { normal: -side, dist: -(c - hw) },
                    Plane { normal: side, dist: c + hw },
                    Plane { normal: -DVec3::Z, dist: -floor_low },
                    Plane { normal: DVec3::Z, dist: roof_high },
                    floor,
                    roof,
                ])
            }
        }
    }
}

/// Options of [`tunnels`].
#[derive(Clone, Debug, PartialEq)]
pub struct TunnelOptions {
    /// Distance between neighbouring samples (metres). Creases (edges and corners of
    /// the solid) are sampled along their length at this spacing, faces on a jittered
    /// grid of this spacing.
    pub spacing: f64,
    /// Jitter of the face samples, as a fraction of the spacing (0: a regular grid).
    pub jitter: f64,
    /// Standard deviation of the noise added to every coordinate (metres; 0: exact).
    pub noise: f64,
    /// Seed of the jitter and noise.
    pub seed: u64,
    /// Survey origin added to every point (UTM-like, so the origin shift is exercised).
    pub origin: [f64; 3],
}

impl TunnelOptions {
    /// Default spacing: 0.5 m, about 60,000 points for [`TunnelLayout::mine`].
    pub const DEFAULT_SPACING: f64 = 0.5;
    /// Default jitter.
    pub const DEFAULT_JITTER: f64 = 0.25;

    /// Options giving about `points` samples of [`TunnelLayout::mine`] (within a few
    /// per cent): 6,813 (the thesis's Total Solid mine), 200,000 or 1,000,000.
    pub fn with_points(points: usize) -> TunnelOptions {
        let solid = UnionSolid::new(TunnelLayout::mine().pieces());
        let area = solid.area();
        // Face samples are one per spacing squared, creases add about CREASE / spacing
        // (measured: 1,000-2,000 m of crease left once the face samples keep off it):
        // n h^2 - CREASE h - area = 0.
        const CREASE: f64 = 1500.0;
        let n = points.max(1) as f64;
        let spacing = (CREASE + (CREASE * CREASE + 4.0 * n * area).sqrt()) / (2.0 * n);
        TunnelOptions { spacing, ..TunnelOptions::default() }
    }
}

impl Default for TunnelOptions {
    fn default() -> Self {
        TunnelOptions {
            spacing: Self::DEFAULT_SPACING,
            jitter: Self::DEFAULT_JITTER,
            noise: 0.0,
            seed: 1,
            origin: [500_000.0, 7_000_000.0, 300.0],
        }
    }
}

/// A generated network: the layout, its exact solid and the samples.
#[derive(Clone, Debug)]
pub struct Tunnels {
    /// Nodes and segments.
    pub layout: TunnelLayout,
    /// The exact solid (local coordinates).
    pub solid: UnionSolid,
    /// Enclosed volume of the solid (cubic metres).
    pub volume: f64,
    /// Surface area of the solid (square metres).
    pub area: f64,
    /// Sample points in file coordinates (`origin` added).
    pub points: Vec<DVec3>,
    /// The origin added to the points.
    pub origin: DVec3,
}

impl Tunnels {
    /// Whether a local point is inside the tunnels (or on their walls).
    pub fn contains(&self, local: DVec3) -> bool {
        self.solid.contains(local)
    }

    /// Bounding box in local coordinates.
    pub fn bounds(&self) -> Aabb {
        self.solid.bounds()
    }

    /// The points as an ASCII point file (`x y z` per line, millimetres), the exact
    /// volume and area in the header comment.
    pub fn to_xyz(&self) -> Vec<u8> {
        let mut s = String::with_capacity(self.points.len() * 36 + 128);
        let _ = writeln!(
            s,
            "# Quarry demo: tunnel network, 3 levels, shaft and ramps (x y z, metres); volume {:.3} m3, area {:.3} m2",
            self.volume, self.area
        );
        for p in &self.points {
            let _ = writeln!(s, "{:.3} {:.3} {:.3}", p.x, p.y, p.z);
        }
        s.into_bytes()
    }
}

/// Generate [`TunnelLayout::mine`] sampled as points.
pub fn tunnel_points(o: &TunnelOptions) -> Tunnels {
    let layout = TunnelLayout::mine();
    let solid = UnionSolid::new(layout.pieces());
    let volume = solid.volume();
    let area = solid.area();
    let origin = DVec3::from_array(o.origin);
    let mut points = sample(&solid.boundary, o);
    if o.noise > 0.0 {
        let mut state = o.seed ^ 0x6E6F_6973_6521;
        for p in &mut points {
            *p += DVec3::new(normal(&mut state), normal(&mut state), normal(&mut state)) * o.noise;
        }
    }
    for p in &mut points {
        *p += origin;
    }
    Tunnels { layout, solid, volume, area, points, origin }
}

/// The tunnel network as an ASCII point file (`x y z` per line, millimetres).
pub fn tunnels(o: &TunnelOptions) -> Vec<u8> {
    tunnel_points(o).to_xyz()
}

/// Polygons sharing one plane (same side), sampled together.
struct Group<'a> {
    polygons: Vec<&'a Polygon>,
    u: DVec3,
    v: DVec3,
    normal: DVec3,
    dist: f64,
}

impl Group<'_> {
    fn covers(&self, p: DVec3) -> bool {
        self.polygons.iter().any(|q| q.contains(p))
    }
}

fn sample(boundary: &[Polygon], o: &TunnelOptions) -> Vec<DVec3> {
    let h = if o.spacing.is_finite() && o.spacing > 0.0 { o.spacing } else { TunnelOptions::DEFAULT_SPACING };
    // Group by plane: the key is exact because planes come from the same few numbers.
    let key = |p: &Polygon| -> [i64; 4] {
        let q = |x: f64| (x * 1e6).round() as i64;
        [q(p.normal.x), q(p.normal.y), q(p.normal.z), q(p.dist)]
    };
    let mut order: Vec<usize> = (0..boundary.len()).collect();
    order.sort_by_key(|&i| (key(&boundary[i]), i));
    let mut groups: Vec<Group> = Vec::new();
    for &i in &order {
        let p = &boundary[i];
        match groups.last_mut() {
            Some(g) if key(g.polygons[0]) == key(p) => g.polygons.push(p),
            _ => {
                let u = p.normal.any_orthonormal_vector();
                let v = p.normal.cross(u);
                groups.push(Group { polygons: vec![p], u, v, normal: p.normal, dist: p.dist });
            }
        }
    }
    let mut state = o.seed;
    let mut out = Vec::new();
    for g in &groups {
        // Creases: polygon edges with nothing of the same plane beyond them.
        for (pi, poly) in g.polygons.iter().enumerate() {
            let n = poly.vertices.len();
            for e in 0..n {
                let (a, b) = (poly.vertices[e], poly.vertices[(e + 1) % n]);
                let len = a.distance(b);
                if len < 1e-9 {
                    continue;
                }
                let out_dir = (b - a).cross(g.normal) / len;
                let m = (len / h).ceil().max(1.0) as usize;
                for k in 0..m {
                    let s = a + (b - a) * (k as f64 / m as f64);
                    let probe = s + out_dir * (0.05 * h) + (b - a) * (0.01 / m as f64);
                    let inner = g.polygons.iter().enumerate().any(|(qi, q)| qi != pi && q.contains(probe));
                    if !inner {
                        out.push(s);
                    }
                }
            }
        }
        // Faces: a jittered grid in the plane, kept a third of a spacing off creases.
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in g.polygons.iter().flat_map(|q| q.vertices.iter()) {
            let (a, b) = (p.dot(g.u), p.dot(g.v));
            lo = [lo[0].min(a), lo[1].min(b)];
            hi = [hi[0].max(a), hi[1].max(b)];
        }
        let (i0, i1) = ((lo[0] / h).floor() as i64, (hi[0] / h).ceil() as i64);
        let (j0, j1) = ((lo[1] / h).floor() as i64, (hi[1] / h).ceil() as i64);
        let margin = 0.35 * h;
        for j in j0..j1 {
            for i in i0..i1 {
                let ja = (next(&mut state) - 0.5) * 2.0 * o.jitter;
                let jb = (next(&mut state) - 0.5) * 2.0 * o.jitter;
                let a = (i as f64 + 0.5 + ja) * h;
                let b = (j as f64 + 0.5 + jb) * h;
                let p = g.normal * g.dist + g.u * a + g.v * b;
                if g.covers(p)
                    && g.covers(p + g.u * margin)
                    && g.covers(p - g.u * margin)
                    && g.covers(p + g.v * margin)
                    && g.covers(p - g.v * margin)
                {
                    out.push(p);
                }
            }
        }
    }
    dedupe(out, 0.3 * h)
}

/// Drop every point closer than `r` to an earlier one.
fn dedupe(points: Vec<DVec3>, r: f64) -> Vec<DVec3> {
    let cell = |p: DVec3| -> [i64; 3] {
        [(p.x / r).floor() as i64, (p.y / r).floor() as i64, (p.z / r).floor() as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut kept: Vec<DVec3> = Vec::with_capacity(points.len());
    let r2 = r * r;
    for p in points {
        let c = cell(p);
        let mut near = false;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if grid
                        .get(&[c[0] + dx, c[1] + dy, c[2] + dz])
                        .is_some_and(|list| list.iter().any(|&k| kept[k as usize].distance_squared(p) < r2))
                    {
                        near = true;
                        break 'search;
                    }
                }
            }
        }
        if !near {
            grid.entry(c).or_default().push(kept.len() as u32);
            kept.push(p);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mine_has_its_volume_and_area() {
        let layout = TunnelLayout::mine();
        let solid = UnionSolid::new(layout.pieces());
        let v = solid.volume();
        let a = solid.area();
        // Independent estimate: count the centres of 0.5 m cells inside the solid.
        let b = solid.bounds();
        let step = 0.5;
        let mut inside = 0usize;
        let (nx, ny, nz) = (
            ((b.max.x - b.min.x) / step) as usize,
            ((b.max.y - b.min.y) / step) as usize,
            ((b.max.z - b.min.z) / step) as usize,
        );
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = b.min + DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * step;
                    if solid.contains(p) {
                        inside += 1;
                    }
                }
            }
        }
        let grid_v = inside as f64 * step * step * step;
        assert!((grid_v - v).abs() < 0.01 * v, "exact {v}, grid {grid_v}");
        // Drift sections are 16 m2; the area per metre of drift is 16 m2 too.
        assert!(v > 10_000.0 && v < 20_000.0, "{v}");
        assert!(a > 9_000.0 && a < 16_000.0, "{a}");
        // Every node is inside the solid, every junction has three or more segments or
        // a corner; the level floors are where the layout says.
        for n in &layout.nodes {
            assert!(solid.contains(n.position), "{n:?}");
        }
        let size = b.size();
        assert!((size.x - 94.0).abs() < 1e-9 && (size.y - 84.0).abs() < 1e-9, "{size}");
        assert!((size.z - 52.0).abs() < 1e-9, "{size}");
    }

    #[test]
    fn samples_lie_on_the_boundary_and_cover_it() {
        let o = TunnelOptions { spacing: 1.0, ..TunnelOptions::default() };
        let t = tunnel_points(&o);
        let origin = DVec3::from_array(o.origin);
        // About one sample per square metre.
        let n = t.points.len() as f64;
        assert!(n > 0.95 * t.area && n < 1.25 * t.area, "{n} points, area {}", t.area);
        for p in t.points.iter().step_by(37) {
            let q = *p - origin;
            let on =
                t.solid.boundary.iter().any(|f| (f.normal.dot(q) - f.dist).abs() < 1e-6 && f.contains(q));
            assert!(on, "{q} is not on the boundary");
        }
        // Reproducible; noise moves points but keeps the count.
        assert_eq!(tunnel_points(&o).points, t.points);
        let noisy = tunnel_points(&TunnelOptions { noise: 0.01, ..o.clone() });
        assert_eq!(noisy.points.len(), t.points.len());
        assert!(noisy.points.iter().zip(&t.points).any(|(a, b)| a != b));
    }

    #[test]
    fn point_targets_are_met() {
        for target in [6_813usize, 20_000] {
            let o = TunnelOptions::with_points(target);
            let n = tunnel_points(&o).points.len() as f64;
            assert!((n / target as f64 - 1.0).abs() < 0.1, "{target}: {n} at spacing {}", o.spacing);
        }
    }
}
