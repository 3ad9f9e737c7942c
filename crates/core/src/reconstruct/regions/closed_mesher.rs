//! The closed reconstruction ([`closed`]) in k-d regions.
//!
//! Which steps are local: the Delaunay tetrahedra. A finite tetrahedron is one of the
//! whole cloud's when its circumscribed ball holds no other point, so its witness is
//! that ball (grown by a bound on the rounding of its centre); a hull tetrahedron is
//! one when its facet is a facet of the whole cloud's convex hull, which the plan
//! computes once ([`hull_facets`], [`Frame::facets`]). A leaf keeps the finite
//! tetrahedra whose lowest corner it owns, once every tetrahedron around its own points
//! has passed: then its stars are the whole cloud's stars (a closed star inside
//! another is the same star), and the leaves' tetrahedra merged are exactly the whole
//! cloud's.
//!
//! Which steps are global: the inside/outside labels (a greedy flood over every
//! tetrahedron in confidence order), the islands and bubbles, the mending of
//! umbrellas and the report. They run once on the merged tetrahedralization, rebuilt
//! in the very order [`delaunay3`] gives ([`from_tets`]), so the surface is the one
//! the one-piece run gives, triangle for triangle.

use super::check::{covers, max_side, room, wider};
use super::{
    Frame, Merged, Outcome, Plan, RegionFaces, RegionInput, RegionOptions, RegionStats, RegionsError, Space,
    Witness, merge, unbounded, widen_until_done,
};
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use crate::reconstruct::delaunay3::{
    Delaunay3Error, Delaunay3Options, Tetrahedralization, delaunay3, from_tets, predicates,
};
use crate::reconstruct::{ClosedOptions, ClosedReport, ReconstructError, closed, closed_from};
use crate::survey::Warning;
use rayon::prelude::*;

const INF: u32 = Tetrahedralization::INFINITE;

/// The facets of the convex hull of `points` (corner triples ascending, sorted), as
/// the hull tetrahedra of [`delaunay3`] on all of them give them (with the same
/// perturbation on flat hull faces). Only the points not strictly inside the hull of
/// the extreme points in 26 directions are tetrahedralized.
///
/// # Errors
/// As [`delaunay3`] (points that enclose no volume).
pub fn hull_facets(points: &[DVec3]) -> Result<Vec<[u32; 3]>, Delaunay3Error> {
    let candidates = hull_candidates(points);
    let sub: Vec<DVec3> = candidates.iter().map(|&i| points[i as usize]).collect();
    let dt = delaunay3(&sub, &Delaunay3Options::default())?;
    let mut facets: Vec<[u32; 3]> = dt
        .hull()
        .iter()
        .map(|t| {
            let mut g = t.map(|i| candidates[i as usize]);
            g.sort_unstable();
            g
        })
        .collect();
    facets.sort_unstable();
    Ok(facets)
}

/// Indices (ascending) of the points that are not strictly inside the hull of the
/// extreme points (Akl and Toussaint's filter): every point on the cloud's hull is
/// among them, and the hull tetrahedra depend only on those.
fn hull_candidates(points: &[DVec3]) -> Vec<u32> {
    let all = || (0..points.len() as u32).collect();
    let mut extremes: Vec<u32> = Vec::new();
    for dx in -1..=1 {
        for dy in -1..=1 {
            for dz in -1..=1 {
                if (dx, dy, dz) == (0, 0, 0) {
                    continue;
                }
                let d = DVec3::new(f64::from(dx), f64::from(dy), f64::from(dz));
                let best = (0..points.len())
                    .max_by(|&a, &b| points[a].dot(d).total_cmp(&points[b].dot(d)).then(b.cmp(&a)));
                extremes.extend(best.map(|i| i as u32));
            }
        }
    }
    extremes.sort_unstable();
    extremes.dedup();
    let sub: Vec<DVec3> = extremes.iter().map(|&i| points[i as usize]).collect();
    let Ok(dt) = delaunay3(&sub, &Delaunay3Options { threads: 1, ..Delaunay3Options::default() }) else {
        return all();
    };
    let planes: Vec<[[f64; 3]; 3]> =
        dt.hull().iter().map(|t| t.map(|i| sub[i as usize].to_array())).collect();
    (0..points.len() as u32)
        .into_par_iter()
        .with_min_len(4096)
        .filter(|&i| {
            let p = points[i as usize].to_array();
            // Outside or on a facet's plane: `orient` is positive seen from outside.
            planes.iter().any(|[a, b, c]| predicates::orient(a, b, c, &p) >= 0)
        })
        .collect()
}

/// The split of `points` for the closed reconstruction: in space, with the cloud's
/// hull facets in the frame.
///
/// # Errors
/// Points that enclose no volume.
pub fn closed_plan(points: &[DVec3], opts: &RegionOptions) -> Result<Plan, ReconstructError> {
    let facets = hull_facets(points)?;
    let frame = Frame::of(Space::Volume, points, Vec::new()).with_facets(facets);
    Ok(Plan::with_frame(points, frame, opts))
}

/// A ball holding the circumscribed ball of the tetrahedron, whatever the rounding of
/// its centre (an error bound from the determinant and the edge lengths); an infinite
/// one when the tetrahedron is too flat to bound it.
fn circumball(p: [DVec3; 4]) -> Witness {
    let [a, b, c, d] = p;
    let (ba, ca, da) = (b - a, c - a, d - a);
    let (lb, lc, ld) = (ba.length_squared(), ca.length_squared(), da.length_squared());
    let den = 2.0 * ba.dot(ca.cross(da));
    let num = ca.cross(da) * lb + da.cross(ba) * lc + ba.cross(ca) * ld;
    let centre = a + num / den;
    let (nb, nc, nd) = (lb.sqrt(), lc.sqrt(), ld.sqrt());
    let size = nb * nc * nd;
    let terms = nc * nd * lb + nd * nb * lc + nb * nc * ld;
    let err = 64.0 * f64::EPSILON * (terms + num.length() * size / den.abs()) / den.abs();
    let radius = p.iter().map(|q| q.distance(centre)).fold(0.0, f64::max) + 2.0 * err;
    if !(centre.is_finite() && radius.is_finite()) || err > 1e6 * size.cbrt() {
        return Witness::ball(DVec3::ZERO, f64::INFINITY);
    }
    Witness::ball(centre, radius)
}

/// One leaf of the closed reconstruction: the Delaunay tetrahedralization of its
/// points, checked (every tetrahedron around an owned point has its ball inside what
/// the border covers, or its hull facet is one of the cloud's), its finite tetrahedra
/// kept by their lowest corner. A leaf too flat to tetrahedralize asks for a wider
/// border.
///
/// # Errors
/// The tetrahedralization's, once the leaf holds the whole cloud.
pub fn mesh_closed_region(input: &RegionInput, frame: &Frame) -> Result<Outcome<4>, ReconstructError> {
    let space = frame.space;
    let whole = input.covered.iter().any(|c| unbounded(c, space));
    let one = Delaunay3Options { threads: 1, ..Delaunay3Options::default() };
    let dt = match delaunay3(&input.points, &one) {
        Ok(dt) => dt,
        Err(
            Delaunay3Error::Coplanar { .. }
            | Delaunay3Error::Collinear { .. }
            | Delaunay3Error::TooFewPoints { .. },
        ) if !whole => return Ok(Outcome::Wider(wider(input, frame, Vec::new(), true))),
        Err(e) => return Err(e.into()),
    };
    let owned = |v: u32| v != INF && input.owned[v as usize];
    if !whole {
        let tol = 1e-9 * max_side(&frame.bounds, space);
        let reach = room(input, frame);
        let mut failing: Vec<Aabb> = Vec::new();
        let mut open = false;
        for (t, v) in dt.tets().iter().enumerate() {
            if !v.iter().any(|&x| owned(x)) {
                continue;
            }
            if let Some(i) = v.iter().position(|&x| x == INF) {
                let mut f = dt.face(t, i).map(|x| input.ids[x as usize]);
                f.sort_unstable();
                open |= frame.facets.binary_search(&f).is_err();
            } else {
                let w = circumball(v.map(|x| input.points[x as usize]));
                if !covers(&input.covered, &frame.bounds, &w, space, tol) {
                    failing.push(w.reach_box(&frame.bounds, space, reach));
                }
            }
        }
        if open || !failing.is_empty() {
            return Ok(Outcome::Wider(wider(input, frame, failing, open)));
        }
    }
    // Canonical corners start at the lowest index, and local order is global order.
    let triangles = dt
        .finite_tets()
        .map(|t| dt.tets()[t])
        .filter(|v| owned(v[0]))
        .map(|v| v.map(|x| input.ids[x as usize]))
        .collect();
    let dropped =
        dt.duplicates().iter().filter(|d| owned(d.point)).map(|d| input.ids[d.point as usize]).collect();
    Ok(Outcome::Done(RegionFaces { leaf: input.leaf, triangles, dropped, border: input.border() }))
}

/// [`mesh_closed_region`], widening the border until the leaf passes (as
/// [`super::mesh_leaf`]). Returns the leaf's tetrahedra and how many times it widened.
///
/// # Errors
/// As [`mesh_closed_region`], or `gather`'s.
pub fn mesh_closed_leaf<E: From<ReconstructError>>(
    frame: &Frame,
    first: Vec<Aabb>,
    gather: impl FnMut(&[Aabb]) -> Result<RegionInput, E>,
) -> Result<(RegionFaces<4>, usize), E> {
    widen_until_done(frame, first, gather, |input| mesh_closed_region(input, frame))
}

/// [`closed`] with its Delaunay tetrahedra made in k-d regions (leaves in parallel,
/// rayon) and the global steps run once on their merge: the same surface, report and
/// warnings. A cloud that encloses no volume gets [`closed`]'s own error.
///
/// # Errors
/// As [`closed`].
///
/// # Examples
/// ```
/// use quarry_core::demo::{tunnel_points, TunnelOptions};
/// use quarry_core::reconstruct::{closed, ClosedOptions};
/// use quarry_core::reconstruct::regions::{closed_in_regions, RegionOptions};
/// let pts = tunnel_points(&TunnelOptions::with_points(3000)).points;
/// let (split, _, _, stats) = closed_in_regions(&pts, &ClosedOptions::default(), &RegionOptions::with_max_points(800)).unwrap();
/// let (whole, _, _) = closed(&pts, &ClosedOptions::default()).unwrap();
/// assert!(stats.leaves >= 4);
/// assert_eq!(split, whole);
/// ```
pub fn closed_in_regions(
    points: &[DVec3],
    closed_opts: &ClosedOptions,
    opts: &RegionOptions,
) -> Result<(Mesh, ClosedReport, Vec<Warning>, RegionStats), ReconstructError> {
    let Ok(plan) = closed_plan(points, opts) else {
        let (mesh, report, warnings) = closed(points, closed_opts)?;
        return Ok((mesh, report, warnings, RegionStats::default()));
    };
    let results: Vec<Result<(RegionFaces<4>, usize), ReconstructError>> = (0..plan.leaves.len())
        .into_par_iter()
        .map(|k| {
            mesh_closed_leaf(&plan.frame, plan.leaves[k].covered.clone(), |c| {
                Ok::<_, ReconstructError>(plan.gather(points, k, c))
            })
        })
        .collect();
    let mut cells = Vec::with_capacity(results.len());
    let mut widened = 0;
    for r in results {
        let (f, w) = r?;
        widened += usize::from(w > 0);
        cells.push(f);
    }
    let mut merged = merge(cells, plan.leaves.len(), points.len())
        .map_err(|e| ReconstructError::from(RegionsError::Merge(e)))?;
    merged.stats.widened = widened;
    let stats = merged.stats.clone();
    let (mesh, report, warnings) = closed_from_merged(points, merged, closed_opts)?;
    Ok((mesh, report, warnings, stats))
}

/// The closed surface from the merged tetrahedra of every leaf (the merge step of a
/// distributed run): the tetrahedralization rebuilt in [`delaunay3`]'s order, then the
/// global steps of [`closed`].
///
/// # Errors
/// Tetrahedra that do not fit together (files from different plans).
pub fn closed_from_merged(
    points: &[DVec3],
    merged: Merged<4>,
    closed_opts: &ClosedOptions,
) -> Result<(Mesh, ClosedReport, Vec<Warning>), ReconstructError> {
    let dt = from_tets(points, &merged.triangles, closed_opts.delaunay.seed)?;
    Ok(closed_from(&dt, closed_opts))
}

impl From<RegionsError> for ReconstructError {
    fn from(e: RegionsError) -> Self {
        match e {
            RegionsError::Reconstruct(e) => e,
            RegionsError::Merge(e) => ReconstructError::Triangulator(e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests;
