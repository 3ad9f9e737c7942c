//! The handlers of thesis 3.3.4 (Fig. 3.4): deform the mesh, make the offsets dynamic,
//! or merge across the channel ([`super::merge`]). Each re-extrudes and re-checks
//! until no overlap is left or its rounds run out.

use super::detect::Pair;
use super::{OverlapHandler, OverlapOptions, OverlapReport, Work, merge};
use crate::geom::{Aabb, DVec3, triangle_area};
use crate::solid::Extrusion;

/// What a handler did: the fixed surface, its extrusion, and the handler's figures
/// (`handler`, `rounds`, `change` and what it moved, shortened, removed or added).
#[derive(Clone, Debug)]
pub(crate) struct Outcome {
    pub work: Work,
    pub extrusion: Extrusion,
    pub report: OverlapReport,
}

impl Outcome {
    pub fn new(handler: OverlapHandler, work: Work, extrusion: Extrusion, rounds: usize) -> Outcome {
        let report = OverlapReport { handler: Some(handler), rounds, ..OverlapReport::default() };
        Outcome { work, extrusion, report }
    }
}

/// Apply one handler (not `Any`) until the extrusion of `work` has no overlap.
/// `None` when it cannot clear it within `opts.max_rounds`.
pub(crate) fn apply(
    handler: OverlapHandler,
    work: Work,
    ex: &Extrusion,
    pairs: &[Pair],
    opts: &OverlapOptions,
) -> Option<Outcome> {
    match handler {
        OverlapHandler::Deform => deform(work, ex, pairs, opts),
        OverlapHandler::DynamicOffset => dynamic_offset(work, ex, pairs, opts),
        OverlapHandler::Merge => merge::merge(work, ex, pairs, opts),
        OverlapHandler::Any => None,
    }
}

/// Whether `pairs` (sorted by owner, other) also holds the reverse of `p`.
fn mutual(pairs: &[Pair], p: &Pair) -> bool {
    pairs.binary_search_by(|q| q.owner.cmp(&p.other).then(q.other.cmp(&p.owner))).is_ok()
}

/// Mesh deformation: every overlap face whose prism reaches another face moves along
/// its normal by as much as the prism reaches past that face's first contact (half of
/// it when both faces reach each other, as each moves); each vertex moves by the mean
/// of its moving faces' moves.
fn deform(mut work: Work, ex: &Extrusion, pairs: &[Pair], opts: &OverlapOptions) -> Option<Outcome> {
    let original = work.mesh.vertices.clone();
    let normals0: Vec<DVec3> = (0..work.mesh.triangles.len()).map(|t| work.mesh.normal(t)).collect();
    let (mut ex, mut pairs) = (ex.clone(), pairs.to_vec());
    let margin = work.touch;
    for round in 1..=opts.max_rounds {
        let brush_of = work.brush_of(&ex);
        let mut need = vec![0.0f64; work.mesh.triangles.len()];
        for p in &pairs {
            let reach = work.reach(&ex, &brush_of, p.owner as usize);
            let mut d = reach + work.touch + margin - p.first_contact;
            if mutual(&pairs, p) {
                d *= 0.5;
            }
            let t = p.owner as usize;
            need[t] = need[t].max(d.max(margin));
        }
        let mut sum = vec![DVec3::ZERO; work.mesh.vertices.len()];
        let mut count = vec![0u32; work.mesh.vertices.len()];
        for (t, &d) in need.iter().enumerate() {
            if d > 0.0 {
                let n = work.mesh.normal(t);
                for &v in &work.mesh.triangles[t] {
                    sum[v as usize] += n * d;
                    count[v as usize] += 1;
                }
            }
        }
        let moved: Vec<(u32, Aabb)> = (0..work.mesh.triangles.len())
            .filter(|&t| work.mesh.triangles[t].iter().any(|&v| count[v as usize] > 0))
            .map(|t| (t as u32, Aabb::from_points(&work.mesh.corners(t))))
            .collect();
        for v in 0..sum.len() {
            if count[v] > 0 {
                work.mesh.vertices[v] += sum[v] / count[v] as f64;
            }
        }
        work.mesh_changed();
        ex = work.extrude();
        work.faces_moved(&ex, &mut pairs, &moved);
        if pairs.is_empty() {
            let mut out = Outcome::new(OverlapHandler::Deform, work, ex, round);
            let moved: Vec<DVec3> =
                out.work.mesh.vertices.iter().zip(&original).map(|(a, b)| *a - *b).collect();
            out.report.moved_vertices = moved.iter().filter(|d| d.length_squared() > 0.0).count();
            out.report.max_displacement = moved.iter().map(|d| d.length()).fold(0.0, f64::max);
            // Volume swept: each face's area times how far it moved along its normal.
            let m = &out.work.mesh;
            out.report.change = (0..m.triangles.len())
                .map(|t| {
                    let tri = m.triangles[t];
                    let [a, b, c] = tri.map(|v| original[v as usize]);
                    let along = tri.iter().map(|&v| moved[v as usize].dot(normals0[t])).sum::<f64>() / 3.0;
                    triangle_area(a, b, c) * along.abs()
                })
                .sum();
            return Some(out);
        }
    }
    None
}

/// Dynamic offsets: every prism that reaches another face gets its containing plane
/// just short of where that face first enters its border planes (parallel to its
/// face, as before); a prism still reaching after that (its small back face dropped)
/// is shortened by a fifth a round. Fails when a prism would become thinner than
/// the engine keeps.
fn dynamic_offset(mut work: Work, ex: &Extrusion, pairs: &[Pair], opts: &OverlapOptions) -> Option<Outcome> {
    let (mut ex, mut pairs) = (ex.clone(), pairs.to_vec());
    let before: Vec<f64> = {
        let brush_of = work.brush_of(&ex);
        (0..work.mesh.triangles.len()).map(|t| work.reach(&ex, &brush_of, t)).collect()
    };
    for round in 1..=opts.max_rounds {
        let changed = shorten(&mut work, &ex, pairs.iter())?;
        work.depths_changed(&mut ex, &mut pairs, &changed);
        if pairs.is_empty() {
            let brush_of = work.brush_of(&ex);
            let m = &work.mesh;
            let mut change = 0.0;
            let mut shortened = 0;
            for t in 0..m.triangles.len() {
                let cut = before[t] - work.reach(&ex, &brush_of, t);
                if cut > 1e-12 {
                    let [a, b, c] = m.corners(t);
                    change += triangle_area(a, b, c) * cut;
                    shortened += 1;
                }
            }
            let mut out = Outcome::new(OverlapHandler::DynamicOffset, work, ex, round);
            out.report.change = change;
            out.report.shortened = shortened;
            return Some(out);
        }
    }
    None
}

/// The last resort after a handler failed: dynamic offsets that stop at the depth
/// [`thin_floor`] instead of failing. No point of a brush that thin lies more than
/// `touch` behind both its front and its back, so no face can reach farther into it:
/// what is left over is only what a prism's border planes still cross (none in
/// practice). Returns the work, its extrusion, the pairs left, the rounds and the
/// prisms shortened.
pub(crate) fn thin_out(
    mut work: Work,
    ex: &Extrusion,
    pairs: &[Pair],
    opts: &OverlapOptions,
) -> (Work, Extrusion, Vec<Pair>, usize, usize, f64) {
    let (mut ex, mut pairs) = (ex.clone(), pairs.to_vec());
    let before = work.depths.clone();
    let mut rounds = 0;
    while rounds < opts.max_rounds && !pairs.is_empty() {
        let brush_of = work.brush_of(&ex);
        let margin = work.touch;
        let mut changed = Vec::new();
        for p in &pairs {
            let t = p.owner as usize;
            let reach = work.reach(&ex, &brush_of, t);
            let target = p.first_contact - work.touch - margin;
            let new = if target < reach { target } else { reach * 0.8 }.max(thin_floor(&work));
            if new < work.depths[t] - 1e-9 {
                work.depths[t] = new;
                changed.push(p.owner);
            }
        }
        if changed.is_empty() {
            break;
        }
        changed.sort_unstable();
        changed.dedup();
        rounds += 1;
        work.depths_changed(&mut ex, &mut pairs, &changed);
    }
    let shortened = work.depths.iter().zip(&before).filter(|(a, b)| a < b).count();
    let change = (0..work.mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = work.mesh.corners(t);
            triangle_area(a, b, c) * (before[t] - work.depths[t]).max(0.0)
        })
        .sum();
    (work, ex, pairs, rounds, shortened, change)
}

/// The depth the last resort thins prisms to: 1.5 times `touch` (under twice it,
/// so nothing reaches deeper than `touch` into the brush), never more than
/// `min_thickness` nor less than 1.2 times q3map2's weld (the sanity check's floor).
pub(crate) fn thin_floor(work: &Work) -> f64 {
    (1.5 * work.touch).min(work.min_thickness).max(1.2 * crate::geom::Q3_WELD)
}

/// Give the prism of each pair's owner a containing plane just short of where the
/// other face first enters it (a fifth shallower when it already is, as when its
/// small back face was dropped). Returns the owners changed (sorted); `None` when one
/// would become thinner than allowed.
pub(crate) fn shorten<'a>(
    work: &mut Work,
    ex: &Extrusion,
    pairs: impl Iterator<Item = &'a Pair>,
) -> Option<Vec<u32>> {
    let brush_of = work.brush_of(ex);
    let margin = work.touch;
    let mut changed = Vec::new();
    for p in pairs {
        let t = p.owner as usize;
        let reach = work.reach(ex, &brush_of, t);
        let target = p.first_contact - work.touch - margin;
        let new = if target < reach { target } else { reach * 0.8 };
        if new < work.depths[t] {
            work.depths[t] = new;
            changed.push(p.owner);
        }
        if work.depths[t] < work.min_thickness {
            return None;
        }
    }
    changed.sort_unstable();
    changed.dedup();
    Some(changed)
}
