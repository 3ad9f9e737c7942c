//! One brush per coplanar polygon (issue 6, the first lever on the brush count): the
//! regions of [`super::polygon`] become brushes with their face on the fitted plane,
//! one border plane per side and the containing plane at the offset behind it.
//!
//! Neighbouring brushes must write the same three points for the plane between them
//! (ARCHITECTURE.md, "Invariants"). Every edge of the surface therefore gets one
//! border plane that both brushes beside it write:
//! - an edge alone (between two triangles, or a polygon's side of one edge): the
//!   prism's plane, through the edge along the average of the two face normals, the
//!   lower-numbered end pushed back ([`super::extrude`]);
//! - a *run*: edges one after another on a straight line where a polygon's boundary
//!   goes on without a corner. Its plane goes through the run's two ends along the
//!   sum of its edges' averaged normals; the polygon writes it once, and every brush
//!   across one of its edges (a prism or another polygon) writes it instead of its
//!   own edge's plane. A run's vertices lie within the tolerance of its line, so the
//!   brushes across it move by no more than that.
//!
//! A polygon whose brush would break (not every side a face, thinner than q3map2
//! keeps, border planes fanning out), a run that is not a straight path, or a prism
//! across a run that would break, dissolves the polygons concerned back into their
//! prisms and the planes are worked out again, until nothing breaks.

use super::extrude::{Extrusion, MAX_SPLAY, assemble, border_direction, border_points, prism, splayed};
use super::overlap::{Work, overlap_faces};
use super::polygon::{self, GrowOptions, Region};
use super::{Brush, BrushSource, Side, Surface, brush_vertices, check_brush};
use crate::geom::{Aabb, DVec3, Plane};
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};
use rayon::prelude::*;
use serde::Serialize;

/// What the merge did (lengths in map units inside the solid stage, file units in
/// [`super::Built`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MergeReport {
    /// The tolerance: largest distance of a merged triangle's corner from its polygon's plane.
    pub tolerance: f64,
    /// Surface brushes before the merge (one prism per triangle).
    pub before: usize,
    /// Surface brushes after it (polygons and the prisms left).
    pub after: usize,
    /// Polygon brushes.
    pub polygons: usize,
    /// Triangles in them.
    pub merged: usize,
    /// Largest distance of a merged corner from its polygon's plane.
    pub deviation: f64,
    /// Triangles kept as prisms because overlap handling or a sharp fold shaped them
    /// (or their prisms reach within the tolerance of another face).
    pub kept: usize,
    /// Polygons dissolved back into prisms because their brush (or a neighbour's)
    /// would break.
    pub dissolved: usize,
}

impl std::fmt::Display for MergeReport {
    /// "Merged 155,294 prisms into 41,230 brushes within 0.02 (largest deviation 0.0187)".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Merged {} prisms into {} brushes within {} (largest deviation {:.4})",
            Grouped(self.before),
            Grouped(self.after),
            super::Sig3(self.tolerance),
            self.deviation
        )
    }
}

/// A count with thousands separated by commas.
struct Grouped(usize);

impl std::fmt::Display for Grouped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let digits = self.0.to_string();
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i).is_multiple_of(3) {
                f.write_str(",")?;
            }
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

impl MergeReport {
    pub(crate) fn in_units(mut self, k: f64) -> MergeReport {
        self.tolerance *= k;
        self.deviation *= k;
        self
    }
}

/// The surface's brushes and what the merge did.
pub(crate) struct Merged {
    /// In the order of each brush's first triangle.
    pub brushes: Vec<Brush>,
    pub report: MergeReport,
}

/// The surface and its prisms as overlap handling left them.
pub(crate) struct Prisms<'a> {
    pub mesh: &'a Mesh,
    pub adj: &'a Adjacency,
    /// The prisms, one per triangle that made one.
    pub brushes: &'a [Brush],
    /// Per triangle: its brush in `brushes` (`u32::MAX` for none).
    pub brush_of: &'a [u32],
    /// Per triangle: its prism may be merged or rebuilt (a plain prism at the full depth).
    pub eligible: &'a [bool],
    /// Brush depth (map units).
    pub depth: f64,
    pub min_thickness: f64,
}

const NONE: u32 = u32::MAX;

/// Merge the prisms that overlap handling left as plain prisms at the full depth
/// (`ex`, of `work`'s surface) within `tolerance` (map units). Overlap detection and
/// handling work on per-triangle prisms; the merge comes after them and leaves out
/// every triangle they shortened, moved the containing plane of, or whose prism or
/// face comes within the tolerance of another face (a polygon's face may move that
/// far, so it must not reach through anything the prisms cleared).
pub(crate) fn merge_resolved(work: &Work, ex: &Extrusion, tolerance: f64) -> Merged {
    let (mesh, adj) = (&work.mesh, &work.adj);
    let n = mesh.triangles.len();
    let brush_of = work.brush_of(ex);
    let normals: Vec<DVec3> = (0..n).into_par_iter().map(|t| mesh.normal(t)).collect();
    let near = overlap_faces(&work.detect_touching(ex, work.touch - tolerance));
    let eligible: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|t| {
            let b = brush_of[t];
            b != NONE
                && work.depths[t] >= work.depth
                && ex.converged_at[b as usize].is_none()
                && near.binary_search(&(t as u32)).is_err()
                && matches!(
                    prism(mesh, adj, &normals, t, (work.depth, work.depth), work.min_thickness),
                    Some((brush, None, false)) if brush == ex.brushes[b as usize]
                )
        })
        .collect();
    let p = Prisms {
        mesh,
        adj,
        brushes: &ex.brushes,
        brush_of: &brush_of,
        eligible: &eligible,
        depth: work.depth,
        min_thickness: work.min_thickness,
    };
    merge(&p, tolerance)
}

/// Merge the coplanar triangles of `p` within `tolerance` (map units).
pub(crate) fn merge(p: &Prisms, tolerance: f64) -> Merged {
    let n = p.mesh.triangles.len();
    let normals: Vec<DVec3> = (0..n).into_par_iter().map(|t| p.mesh.normal(t)).collect();
    let grow = GrowOptions {
        tolerance,
        max_sides: GrowOptions::MAX_SIDES,
        max_triangles: GrowOptions::MAX_TRIANGLES,
    };
    let regions = polygon::grow(p.mesh, p.adj, p.eligible, &grow);
    let mut alive = vec![true; regions.len()];
    let mut dissolved = 0;
    let planes = Planes { p, normals: &normals, tolerance };
    loop {
        let mut owner = vec![NONE; n];
        for (i, r) in regions.iter().enumerate().filter(|(i, _)| alive[*i]) {
            for &t in &r.triangles {
                owner[t as usize] = i as u32;
            }
        }
        let (runs, mut bad) = planes.runs(&regions, &alive);
        if bad.is_empty() {
            let polygons: Vec<Option<Brush>> = regions
                .par_iter()
                .enumerate()
                .map(|(i, r)| if alive[i] { planes.polygon(r, &runs) } else { None })
                .collect();
            bad.extend((0..regions.len()).filter(|&i| alive[i] && polygons[i].is_none()).map(|i| i as u32));
            let touched: Vec<u32> = (0..n as u32)
                .filter(|&t| owner[t as usize] == NONE && (0..3).any(|e| runs.of(t * 3 + e) != NONE))
                .collect();
            let rebuilt: Vec<(u32, Option<Brush>)> =
                touched.par_iter().map(|&t| (t, planes.prism(t, &runs))).collect();
            for (t, b) in &rebuilt {
                if b.is_none() {
                    for e in 0..3 {
                        let r = runs.of(t * 3 + e);
                        if r != NONE {
                            bad.extend(runs.makers[r as usize].iter().copied());
                        }
                    }
                }
            }
            if bad.is_empty() {
                return finish(p, &regions, &owner, polygons, rebuilt, tolerance, dissolved);
            }
        }
        bad.sort_unstable();
        bad.dedup();
        for r in bad {
            if alive[r as usize] {
                alive[r as usize] = false;
                dissolved += 1;
            }
        }
    }
}

fn finish(
    p: &Prisms,
    regions: &[Region],
    owner: &[u32],
    mut polygons: Vec<Option<Brush>>,
    rebuilt: Vec<(u32, Option<Brush>)>,
    tolerance: f64,
    dissolved: usize,
) -> Merged {
    let n = p.mesh.triangles.len();
    let mut report = MergeReport {
        tolerance,
        before: p.brushes.len(),
        dissolved,
        kept: p.eligible.iter().filter(|e| !**e).count(),
        ..MergeReport::default()
    };
    let mut rebuilt = rebuilt.into_iter().peekable();
    let mut brushes = Vec::with_capacity(p.brushes.len());
    for t in 0..n {
        let o = owner[t];
        if o != NONE {
            let r = &regions[o as usize];
            if r.triangles[0] as usize == t
                && let Some(b) = polygons[o as usize].take()
            {
                brushes.push(b);
                report.polygons += 1;
                report.merged += r.triangles.len();
                report.deviation = report.deviation.max(r.deviation);
            }
            continue;
        }
        if let Some((_, Some(b))) = rebuilt.next_if(|(u, _)| *u as usize == t) {
            brushes.push(b);
        } else if p.brush_of[t] != NONE {
            brushes.push(p.brushes[p.brush_of[t] as usize].clone());
        }
    }
    report.after = brushes.len();
    Merged { brushes, report }
}

/// The border planes of the edges.
struct Planes<'a> {
    p: &'a Prisms<'a>,
    normals: &'a [DVec3],
    tolerance: f64,
}

/// The runs of one round.
struct Runs {
    /// Per half-edge (3 t + e): its run, or [`NONE`].
    of_edge: Vec<u32>,
    /// Per run: its ends (vertex indices, the lower first) and the pushed-back point.
    ends: Vec<(u32, u32, DVec3)>,
    /// Per run: the polygons whose straight boundary made it.
    makers: Vec<Vec<u32>>,
}

impl Runs {
    fn of(&self, h: u32) -> u32 {
        self.of_edge[h as usize]
    }
}

impl Planes<'_> {
    /// The half-edge across half-edge `h` (3 t + e), if any.
    fn partner(&self, h: u32) -> Option<u32> {
        let (t, e) = ((h / 3) as usize, (h % 3) as usize);
        let nb = self.p.adj.neighbours[t][e];
        if nb == NO_NEIGHBOUR {
            return None;
        }
        let tri = self.p.mesh.triangles[t];
        let (a, b) = (tri[e], tri[(e + 1) % 3]);
        let other = self.p.mesh.triangles[nb as usize];
        (0..3).find(|&k| other[k] == b && other[(k + 1) % 3] == a).map(|k| nb * 3 + k as u32)
    }

    fn ends_of(&self, h: u32) -> (u32, u32) {
        let tri = self.p.mesh.triangles[(h / 3) as usize];
        let e = (h % 3) as usize;
        (tri[e], tri[(e + 1) % 3])
    }

    /// The runs of the living polygons; the polygons to dissolve when a run is bad.
    fn runs(&self, regions: &[Region], alive: &[bool]) -> (Runs, Vec<u32>) {
        let n3 = self.p.mesh.triangles.len() * 3;
        let key = |h: u32| self.partner(h).map_or(h, |q| q.min(h));
        let mut parent: Vec<u32> = Vec::new();
        let mut index = vec![NONE; n3];
        let mut keys: Vec<u32> = Vec::new();
        let mut links: Vec<(u32, u32, u32)> = Vec::new();
        let mut slot = |k: u32, parent: &mut Vec<u32>, keys: &mut Vec<u32>| -> u32 {
            if index[k as usize] == NONE {
                index[k as usize] = parent.len() as u32;
                parent.push(parent.len() as u32);
                keys.push(k);
            }
            index[k as usize]
        };
        for (ri, r) in regions.iter().enumerate().filter(|(i, _)| alive[*i]) {
            let len = r.boundary.len();
            for i in 0..len {
                if !r.straight[i] {
                    continue;
                }
                let (t0, e0) = r.edges[(i + len - 1) % len];
                let (t1, e1) = r.edges[i];
                let a = slot(key(t0 * 3 + e0 as u32), &mut parent, &mut keys);
                let b = slot(key(t1 * 3 + e1 as u32), &mut parent, &mut keys);
                links.push((a, b, ri as u32));
            }
        }
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                parent[x as usize] = parent[parent[x as usize] as usize];
                x = parent[x as usize];
            }
            x
        }
        for &(a, b, _) in &links {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
        // Runs numbered by their lowest slot (slots are made in a fixed order).
        let mut run_of_root = vec![NONE; parent.len()];
        let mut members: Vec<Vec<u32>> = Vec::new();
        for s in 0..parent.len() as u32 {
            let r = root(&mut parent, s);
            if run_of_root[r as usize] == NONE {
                run_of_root[r as usize] = members.len() as u32;
                members.push(Vec::new());
            }
            members[run_of_root[r as usize] as usize].push(keys[s as usize]);
        }
        let mut makers = vec![Vec::new(); members.len()];
        for &(a, _, ri) in &links {
            let run = run_of_root[root(&mut parent, a) as usize] as usize;
            makers[run].push(ri);
        }
        let mut bad = Vec::new();
        let mut of_edge = vec![NONE; n3];
        let mut ends = Vec::with_capacity(members.len());
        for (run, edges) in members.iter().enumerate() {
            match self.run_plane(edges) {
                Some(end) => {
                    for &h in edges {
                        of_edge[h as usize] = run as u32;
                        if let Some(q) = self.partner(h) {
                            of_edge[q as usize] = run as u32;
                        }
                    }
                    ends.push(end);
                }
                None => {
                    bad.extend(makers[run].iter().copied());
                    ends.push((0, 0, DVec3::ZERO));
                }
            }
        }
        makers.iter_mut().for_each(|m| {
            m.sort_unstable();
            m.dedup();
        });
        (Runs { of_edge, ends, makers }, bad)
    }

    /// The ends and pushed-back point of a run of edges (canonical half-edges), or
    /// `None` when they are no straight path within the tolerance, or a brush beside
    /// them may not be rebuilt.
    fn run_plane(&self, edges: &[u32]) -> Option<(u32, u32, DVec3)> {
        let p = self.p;
        let mut degree: Vec<(u32, u32)> = Vec::with_capacity(edges.len() * 2);
        let mut sum = DVec3::ZERO;
        for &h in edges {
            let (t, e) = ((h / 3) as usize, (h % 3) as usize);
            if !p.eligible[t] || self.partner(h).is_some_and(|q| !p.eligible[(q / 3) as usize]) {
                return None;
            }
            let (a, b) = self.ends_of(h);
            degree.push((a, 1));
            degree.push((b, 1));
            sum += border_direction(p.adj, self.normals, t, e);
        }
        degree.sort_unstable();
        let mut ends = Vec::new();
        let mut i = 0;
        while i < degree.len() {
            let mut j = i + 1;
            while j < degree.len() && degree[j].0 == degree[i].0 {
                j += 1;
            }
            match j - i {
                1 => ends.push(degree[i].0),
                2 => {}
                _ => return None,
            }
            i = j;
        }
        let [a, b] = ends[..] else { return None };
        let (pa, pb) = (p.mesh.vertices[a as usize], p.mesh.vertices[b as usize]);
        let ab = pb - pa;
        if ab.length() <= 0.0 || sum.length() < 1e-6 {
            return None;
        }
        for &(v, _) in &degree {
            let off = (p.mesh.vertices[v as usize] - pa).cross(ab).length() / ab.length();
            if off > self.tolerance {
                return None;
            }
        }
        Some((a, b, border_points((a, pa), (b, pb), sum.normalize(), p.depth)[2]))
    }

    /// The three points of the border plane under half-edge `h`, for the brush whose
    /// front goes round along `h`.
    fn side(&self, h: u32, runs: &Runs) -> [DVec3; 3] {
        let p = self.p;
        let (u, v) = self.ends_of(h);
        let (pu, pv) = (p.mesh.vertices[u as usize], p.mesh.vertices[v as usize]);
        match runs.of(h) {
            NONE => {
                let dir = border_direction(p.adj, self.normals, (h / 3) as usize, (h % 3) as usize);
                border_points((u, pu), (v, pv), dir, p.depth)
            }
            r => {
                let (a, b, w) = runs.ends[r as usize];
                let (pa, pb) = (p.mesh.vertices[a as usize], p.mesh.vertices[b as usize]);
                if (pv - pu).dot(pb - pa) > 0.0 { [pa, pb, w] } else { [pb, pa, w] }
            }
        }
    }

    /// The prism of triangle `t` with the planes of its edges' runs; `None` when it
    /// would break.
    fn prism(&self, t: u32, runs: &Runs) -> Option<Brush> {
        let p = self.p;
        let corners = p.mesh.corners(t as usize);
        let sides = [0, 1, 2].map(|e| self.side(t * 3 + e, runs));
        let (brush, _, thickness) = assemble(corners, self.normals[t as usize], sides, p.depth, t)?;
        (thickness >= p.min_thickness && !splayed(&brush, corners, p.depth) && check_brush(&brush).is_empty())
            .then_some(brush)
    }

    /// The brush of a polygon; `None` when it would break.
    fn polygon(&self, r: &Region, runs: &Runs) -> Option<Brush> {
        let p = self.p;
        let corners = r.corners();
        let k = corners.len();
        if k < 3 {
            return None;
        }
        let (n, depth) = (r.normal, p.depth);
        let on_plane = |v: u32| {
            let x = p.mesh.vertices[v as usize];
            x - n * (n.dot(x) - r.dist)
        };
        let q = [0, k / 3, 2 * k / 3].map(|i| on_plane(r.boundary[corners[i]]));
        let mut sides = Vec::with_capacity(k + 2);
        sides.push(Side { points: [q[0], q[2], q[1]], surface: Surface::Visible });
        let len = r.boundary.len();
        for (ci, &c) in corners.iter().enumerate() {
            let next = corners[(ci + 1) % k];
            let (t, e) = r.edges[c];
            let h = t * 3 + e as u32;
            // Every edge of a side of several is on the one run.
            let mut i = (c + 1) % len;
            while i != next {
                let (t2, e2) = r.edges[i];
                if runs.of(t2 * 3 + e2 as u32) != runs.of(h) || runs.of(h) == NONE {
                    return None;
                }
                i = (i + 1) % len;
            }
            sides.push(Side { points: self.side(h, runs), surface: Surface::Hidden });
        }
        sides.push(Side { points: q.map(|x| x - n * depth), surface: Surface::Hidden });
        let brush = Brush { sides, detail: true, source: BrushSource::Polygon(r.triangles[0]) };
        if !check_brush(&brush).is_empty() {
            return None;
        }
        // The visible face: one corner near each of the polygon's, nothing fanned out.
        let front = Plane::from_map_points(&brush.sides[0].points)?;
        let verts = brush_vertices(&brush);
        let mut bounds = Aabb::EMPTY;
        for &v in &r.boundary {
            bounds.extend(p.mesh.vertices[v as usize]);
        }
        let reach = bounds.expanded((MAX_SPLAY + 1.0) * depth);
        let near = 4.0 * self.tolerance + crate::geom::Q3_WELD;
        let mut on_front = 0;
        for v in &verts {
            if !reach.contains(*v) {
                return None;
            }
            if front.distance(*v).abs() <= 1e-6 * (1.0 + v.abs().max_element()) {
                on_front += 1;
                if !corners.iter().any(|&c| on_plane(r.boundary[c]).distance(*v) <= near) {
                    return None;
                }
            }
        }
        (on_front == k).then_some(brush)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::solid::polygon::tests::grid;

    fn merged(m: &Mesh, tolerance: f64) -> Merged {
        let adj = Adjacency::new(m);
        let ex = super::super::extrude(m, &adj, 8.0, 0.25);
        let brush_of: Vec<u32> = (0..m.triangles.len() as u32).collect();
        let eligible = vec![true; m.triangles.len()];
        let p = Prisms {
            mesh: m,
            adj: &adj,
            brushes: &ex.brushes,
            brush_of: &brush_of,
            eligible: &eligible,
            depth: 8.0,
            min_thickness: 0.25,
        };
        merge(&p, tolerance)
    }

    #[test]
    fn the_report_reads_as_a_sentence() {
        let r = MergeReport {
            tolerance: 0.02,
            before: 155_294,
            after: 41_230,
            deviation: 0.01874,
            ..Default::default()
        };
        assert_eq!(
            r.to_string(),
            "Merged 155,294 prisms into 41,230 brushes within 0.02 (largest deviation 0.0187)"
        );
        assert_eq!(Grouped(999).to_string(), "999");
        assert_eq!(Grouped(1_000_000).to_string(), "1,000,000");
    }

    #[test]
    fn a_flat_grid_becomes_a_few_sound_brushes() {
        let m = grid(6, |_, _| 0.0);
        let out = merged(&m, 0.5);
        assert_eq!(out.report.before, 50);
        assert!(out.report.after <= 6, "{:?}", out.report);
        assert_eq!(out.report.merged, 50);
        assert_eq!(out.report.deviation, 0.0);
        for b in &out.brushes {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
            assert_eq!(b.sides.iter().filter(|s| s.surface == Surface::Visible).count(), 1);
        }
    }

    #[test]
    fn a_tilted_noisy_plane_merges_within_the_tolerance() {
        let m =
            grid(6, |i, j| i as f64 * 10.0 + j as f64 * 3.0 + if (i + j) % 2 == 0 { 0.02 } else { -0.02 });
        let out = merged(&m, 0.05);
        assert!(out.report.after < out.report.before / 3, "{:?}", out.report);
        assert!(out.report.deviation <= 0.05 && out.report.deviation > 0.0, "{:?}", out.report);
        for b in &out.brushes {
            assert!(check_brush(b).is_empty(), "{:?}", check_brush(b));
        }
    }

    #[test]
    fn no_tolerance_worth_the_name_keeps_the_prisms() {
        let m = grid(4, |i, j| (i * j) as f64 * 5.0);
        let out = merged(&m, 1e-9);
        assert_eq!(out.report.after, out.report.before);
        let ex = super::super::extrude(&m, &Adjacency::new(&m), 8.0, 0.25);
        assert_eq!(out.brushes, ex.brushes, "unmerged prisms are written as they were");
    }
}
