//! Repair before anything else (thesis 2.5): cleaning, orientation (3.3.1), the umbrella
//! test, hole filling and, when asked, evening out resolution (2.6.2). Each step counts
//! what it changed in [`RepairReport`]; a repaired mesh repaired again is unchanged.

use super::holes::{Fill, HoleOptions, HoleReport, fill_holes};
use super::interpolate::{InterpolateReport, interpolate};
use super::umbrella::{UmbrellaReport, umbrella};
use super::{Adjacency, Mesh, orient, remove_repeated_triangles};
use crate::geom::triangle_normal;
use crate::survey::Warning;
use serde::Serialize;

/// What [`repair`] does beyond cleaning and orienting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepairOptions {
    /// Which holes are filled (by default none).
    pub holes: HoleOptions,
    /// Remove the offending triangles of umbrella types 2 and 3 (only where holes are
    /// filled, so the holes this leaves are closed again).
    pub umbrella: bool,
    /// Even out resolution: split large faces (thesis 2.6.2).
    pub interpolate: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions { holes: HoleOptions::default(), umbrella: true, interpolate: false }
    }
}

/// What [`repair`] found and changed, step by step.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RepairReport {
    /// Triangles removed for repeating another's corners.
    pub repeated: usize,
    /// Zero-area triangles removed.
    pub degenerate: usize,
    /// Edges of more than two triangles (treated as borders).
    pub non_manifold_edges: usize,
    /// Triangles whose winding was reversed (orientation, and again after filling).
    pub flipped: usize,
    /// Edges where the surface cannot be oriented consistently.
    pub conflicts: usize,
    /// The umbrella test.
    pub umbrella: UmbrellaReport,
    /// Hole filling.
    pub holes: HoleReport,
    /// Evening out resolution, when asked for.
    pub interpolate: Option<InterpolateReport>,
}

impl RepairReport {
    /// Whether any step changed the mesh.
    pub fn changed(&self) -> bool {
        self.repeated + self.degenerate + self.flipped + self.umbrella.removed + self.holes.triangles > 0
            || self.interpolate.as_ref().is_some_and(|i| i.triangles > 0)
    }

    /// One line per step, in the order they ran.
    pub fn lines(&self) -> Vec<String> {
        let u = &self.umbrella;
        let h = &self.holes;
        let mut out = vec![
            format!(
                "Cleaning: {} repeated and {} zero-area triangles removed",
                self.repeated, self.degenerate
            ),
            format!(
                "Orientation: {} triangles flipped, {} edges of more than two triangles, {} edges that cannot be oriented",
                self.flipped, self.non_manifold_edges, self.conflicts
            ),
            format!(
                "Umbrella test: {} type 1 (border), {} type 2, {} type 3 vertices; {} triangles removed",
                u.type1, u.type2, u.type3, u.removed
            ),
            format!(
                "Holes: {} found ({} outer rims left as they are); {} filled with {} triangles and {} new vertices (area {:.6}, the largest {} edges round); {} too long, {} without a triangulation",
                h.holes,
                h.rims,
                h.filled,
                h.triangles,
                h.vertices,
                h.area,
                h.largest,
                h.too_long,
                h.unfillable
            ),
        ];
        if let Some(i) = &self.interpolate {
            out.push(format!(
                "Interpolation: {} rounds split {} large faces and {} neighbours: {} triangles and {} vertices added (mean face area {:.6} -> {:.6})",
                i.rounds, i.split, i.conforming, i.triangles, i.vertices, i.mean_area[0], i.mean_area[1]
            ));
        }
        out
    }
}

/// A triangle's corners sorted, and whether they run in an even order from the lowest.
fn winding(t: [u32; 3]) -> ([u32; 3], bool) {
    let mut k = t;
    k.sort_unstable();
    let even = [0, 1, 2].iter().any(|&r| [t[r], t[(r + 1) % 3], t[(r + 2) % 3]] == k);
    (k, even)
}

/// How many of `before`'s triangles (unique corners) `after` holds the other way round.
fn flipped(before: &[[u32; 3]], after: &[[u32; 3]]) -> usize {
    let mut was: Vec<([u32; 3], bool)> = before.iter().map(|&t| winding(t)).collect();
    was.sort_unstable();
    after
        .iter()
        .filter(|&&t| {
            let (k, even) = winding(t);
            was.binary_search_by(|w| w.0.cmp(&k)).is_ok_and(|i| was[i].1 != even)
        })
        .count()
}

/// Clean and orient a raw surface: drop degenerate and repeated triangles, [`orient`];
/// then, as `opts` says, the umbrella test, hole filling (and orienting again, so a
/// surface closed by it faces outward) and interpolation. Everything dropped, odd or
/// added is reported; the warnings say it in words.
pub fn repair(mut mesh: Mesh, opts: &RepairOptions) -> (Mesh, RepairReport, Vec<Warning>) {
    let mut warnings = Vec::new();
    let mut report = RepairReport::default();
    let before = mesh.triangles.len();
    let repeated = remove_repeated_triangles(&mut mesh.triangles);
    let vertices = &mesh.vertices;
    mesh.triangles.retain(|t| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let n = triangle_normal(a, b, c).length();
        let longest = a.distance_squared(b).max(b.distance_squared(c)).max(c.distance_squared(a));
        n.partial_cmp(&(1e-12 * longest)) == Some(std::cmp::Ordering::Greater)
    });
    let degenerate = before - repeated - mesh.triangles.len();
    report.repeated = repeated;
    report.degenerate = degenerate;
    if repeated > 0 {
        warnings.push(Warning::new("repair", format!("removed {repeated} repeated triangles")));
    }
    if degenerate > 0 {
        warnings
            .push(Warning::new("repair", format!("removed {degenerate} degenerate (zero-area) triangles")));
    }
    let adj = Adjacency::new(&mesh);
    report.non_manifold_edges = adj.non_manifold_edges;
    if adj.non_manifold_edges > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "{} edges are shared by more than two triangles; they are treated as borders",
                adj.non_manifold_edges
            ),
        ));
    }
    let cleaned = mesh.triangles.clone();
    let o = orient(&mut mesh, &adj);
    report.flipped = o.flipped;
    report.conflicts = o.conflicts;
    if o.conflicts > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "{} edges join triangles that cannot be oriented consistently (non-orientable surface)",
                o.conflicts
            ),
        ));
    }
    let filling = opts.holes.fill != Fill::Off;
    report.umbrella = umbrella(&mut mesh, filling && opts.umbrella);
    if report.umbrella.removed > 0 {
        let u = &report.umbrella;
        warnings.push(Warning::new(
            "repair",
            format!(
                "removed {} triangles round {} vertices whose neighbours form a cycle and more (umbrella types 2 and 3); their holes are filled",
                u.removed,
                u.type2 + u.type3
            ),
        ));
    }
    if adj.border_edges > 0 || report.umbrella.removed > 0 {
        report.holes = fill_holes(&mut mesh, &opts.holes);
    }
    let h = &report.holes;
    if h.filled > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "filled {} holes with {} triangles (the largest had {} edges)",
                h.filled, h.triangles, h.largest
            ),
        ));
        let adj = Adjacency::new(&mesh);
        if orient(&mut mesh, &adj).flipped > 0 {
            report.flipped = flipped(&cleaned, &mesh.triangles);
        }
    }
    if filling && h.too_long + h.unfillable > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "{} holes left open: {} have more than {} edges, {} cannot be triangulated without repeating an edge",
                h.too_long + h.unfillable,
                h.too_long,
                opts.holes.max_edges,
                h.unfillable
            ),
        ));
    }
    if opts.interpolate {
        report.interpolate = Some(interpolate(&mut mesh, InterpolateReport::MAX_ROUNDS));
    }
    (mesh, report, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::DVec3;

    fn cube() -> Mesh {
        let v = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Outward CCW faces.
        let t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = 0
            [4, 5, 6],
            [5, 7, 6], // z = 1
            [0, 1, 4],
            [1, 5, 4], // y = 0
            [2, 6, 3],
            [3, 6, 7], // y = 1
            [0, 4, 2],
            [2, 4, 6], // x = 0
            [1, 3, 5],
            [3, 7, 5], // x = 1
        ];
        Mesh::new(v, t)
    }

    #[test]
    fn scrambled_cube_is_oriented_outward() {
        let mut m = cube();
        let reference = m.signed_volume();
        assert!((reference - 1.0).abs() < 1e-12);
        for t in [0usize, 3, 4, 7, 11] {
            m.triangles[t].swap(1, 2);
        }
        m.triangles.iter_mut().for_each(|t| t.swap(0, 1)); // all inside-out now, but mixed
        let (m, _, w) = repair(m, &RepairOptions::default());
        assert!(w.is_empty(), "{w:?}");
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
        let adj = Adjacency::new(&m);
        assert_eq!(adj.border_edges, 0);
    }

    #[test]
    fn open_surface_faces_up_and_degenerates_go() {
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.2),
            DVec3::new(2.0, 2.0, 0.4),
        ];
        // Second triangle wound the other way; third degenerate (collinear 0,3,4).
        let m = Mesh::new(v, vec![[0, 2, 1], [1, 2, 3], [0, 3, 4], [0, 2, 1]]);
        let (m, _, w) = repair(m, &RepairOptions::default());
        assert_eq!(m.triangles.len(), 2);
        assert_eq!(w.len(), 2);
        for t in 0..2 {
            assert!(m.normal(t).z > 0.0);
        }
    }

    #[test]
    fn repair_removes_a_fin_fills_a_hole_evens_out_and_then_changes_nothing() {
        let mut m = crate::mesh::holes::tests::icosphere(2);
        let v0 = m.signed_volume();
        // A hole round vertex 0 (its fan of 5), a fin on an edge of the last triangle.
        m.triangles.retain(|t| !t.contains(&0));
        let [a, b, _] = *m.triangles.last().unwrap_or(&[0, 0, 0]);
        m.vertices.push(DVec3::new(0.1, 2.0, 0.3));
        let fin = m.vertices.len() as u32 - 1;
        m.triangles.push([a, b, fin]);
        let opts = RepairOptions {
            holes: HoleOptions { fill: Fill::Every, ..HoleOptions::default() },
            umbrella: true,
            interpolate: true,
        };
        let (m1, r, w) = repair(m, &opts);
        assert_eq!((r.non_manifold_edges, r.umbrella.type2, r.umbrella.removed), (1, 2, 1), "{r:?}");
        assert_eq!((r.holes.holes, r.holes.filled, r.holes.largest), (1, 1, 5), "{r:?}");
        let adj = Adjacency::new(&m1);
        assert_eq!((adj.border_edges, adj.non_manifold_edges), (0, 0));
        assert!((m1.signed_volume() - v0).abs() < 0.02 * v0, "{} vs {v0}", m1.signed_volume());
        assert!(
            w.iter().any(|w| w.message == "filled 1 holes with 5 triangles (the largest had 5 edges)"),
            "{w:?}"
        );
        assert!(r.changed());
        assert_eq!(r.lines().len(), 5);
        // Twice: nothing changes.
        let (m2, r2, w2) = repair(m1.clone(), &opts);
        assert!(!r2.changed() && w2.is_empty(), "{r2:?} {w2:?}");
        assert_eq!(m2, m1);
        // Without hole filling the fin is counted, not removed.
        let mut m3 = m1.clone();
        m3.triangles.push([a, b, fin]);
        let (_, r3, _) = repair(m3, &RepairOptions::default());
        assert_eq!((r3.umbrella.type2, r3.umbrella.removed, r3.holes.filled), (2, 0, 0));
    }
}
