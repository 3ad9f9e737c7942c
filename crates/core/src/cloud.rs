//! Combine surveys into one cloud: shift the origin, remove repeated points,
//! order by distance from the origin (thesis 4.2).

use crate::geom::{Aabb, DVec3};
use crate::survey::{Survey, Warning};
use rayon::prelude::*;

/// Options for [`combine`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CombineOptions {
    /// Points closer than this on every axis (file units) are one point.
    pub merge_distance: f64,
}

impl CombineOptions {
    /// One micrometre for survey data in metres.
    pub const DEFAULT_MERGE_DISTANCE: f64 = 1e-6;
}

impl Default for CombineOptions {
    fn default() -> Self {
        CombineOptions { merge_distance: Self::DEFAULT_MERGE_DISTANCE }
    }
}

/// The combined point cloud (and the faces that came with it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cloud {
    /// Points relative to `origin`, ordered by distance from it.
    pub points: Vec<DVec3>,
    /// Input faces re-indexed to `points` (degenerate ones dropped).
    pub triangles: Vec<[u32; 3]>,
    /// The file point subtracted from every point (the bounding box centre,
    /// rounded to whole units), so UTM-sized coordinates keep their precision.
    pub origin: DVec3,
    /// Points removed as repeats.
    pub duplicates_removed: usize,
    /// For each point, the survey it first came from (index into the surveys combined).
    pub sources: Vec<u32>,
}

/// Pick the origin shift for a set of surveys: the centre of their bounding box,
/// rounded to whole file units.
pub fn origin_of(surveys: &[Survey]) -> DVec3 {
    let b = Aabb::from_points(surveys.iter().flat_map(|s| s.vertices.iter()));
    if b.is_empty() { DVec3::ZERO } else { b.center().round() }
}

/// Repeated points (the default tolerance: float noise): points in the same cell of a
/// grid of `tol` are one, and so are points closer than [`NOISE`] cells on every axis
/// that float noise put on the two sides of a cell's border (two registered scans of one
/// point, 7-decimal coordinates on a half-cell). Returns (point -> slot, the slots'
/// points); a slot's point is the smallest index of its group. A sort of (cell, index)
/// keys, unique, so the parallel sort is deterministic; the points near a border are
/// marked in the same parallel pass and joined serially.
fn merge_repeated(pts: &[DVec3], tol: f64) -> (Vec<u32>, Vec<u32>) {
    let cell = if tol > 0.0 { tol } else { f64::MIN_POSITIVE };
    // Each point's cell and, in the tuple's padding, the sides of the cell's borders it
    // lies within noise of (2 bits an axis: 1 above, 2 below).
    let mut by_key: Vec<([i64; 3], u32, u8)> = pts
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let s = *p / cell;
            let k = [s.x.round() as i64, s.y.round() as i64, s.z.round() as i64];
            let mut near = 0u8;
            for a in 0..3 {
                let off = s[a] - k[a] as f64;
                if (off.abs() - 0.5).abs() < NOISE {
                    near |= (if off > 0.0 { 1 } else { 2 }) << (2 * a);
                }
            }
            (k, i as u32, near)
        })
        .collect();
    by_key.par_sort_unstable();
    // Runs of one key: each a group, its first entry the smallest index.
    let mut group_of = vec![0u32; pts.len()];
    let mut groups: Vec<([i64; 3], u32)> = Vec::new();
    for &(k, i, _) in &by_key {
        if groups.last().is_none_or(|g| g.0 != k) {
            groups.push((k, i));
        }
        group_of[i as usize] = (groups.len() - 1) as u32;
    }
    // Points within noise of a border: join the group across it (union by smallest index).
    let mut parent: Vec<u32> = (0..groups.len() as u32).collect();
    fn root(parent: &mut [u32], mut g: u32) -> u32 {
        while parent[g as usize] != g {
            parent[g as usize] = parent[parent[g as usize] as usize];
            g = parent[g as usize];
        }
        g
    }
    // (The union's roots do not depend on the order the points are joined in.)
    for &(k, i, near) in by_key.iter().filter(|e| e.2 != 0) {
        let across: [i64; 3] = std::array::from_fn(|a| match (near >> (2 * a)) & 3 {
            1 => 1,
            2 => -1,
            _ => 0,
        });
        let (i, p) = (i as usize, pts[i as usize]);
        // Every combination of the border sides the point is near.
        for mask in 1..8u8 {
            if (0..3).any(|a| mask & (1 << a) != 0 && across[a] == 0) {
                continue;
            }
            let mut kk = k;
            for a in 0..3 {
                if mask & (1 << a) != 0 {
                    kk[a] += across[a];
                }
            }
            let Ok(g) = groups.binary_search_by(|e| e.0.cmp(&kk)) else { continue };
            let q = pts[groups[g].1 as usize];
            if (q - p).abs().max_element() > 2.0 * NOISE * cell {
                continue;
            }
            let (a, b) = (root(&mut parent, group_of[i]), root(&mut parent, g as u32));
            if a != b {
                // The group whose point comes first stays the root.
                let (keep, join) = if groups[a as usize].1 < groups[b as usize].1 { (a, b) } else { (b, a) };
                parent[join as usize] = keep;
            }
        }
    }
    let mut slot_of_group = vec![u32::MAX; groups.len()];
    let mut reps: Vec<u32> = Vec::with_capacity(groups.len());
    for g in 0..groups.len() as u32 {
        let r = root(&mut parent, g);
        if r == g {
            slot_of_group[g as usize] = reps.len() as u32;
            reps.push(groups[g as usize].1);
        }
    }
    let remap = group_of.iter().map(|&g| slot_of_group[root(&mut parent, g) as usize]).collect();
    (remap, reps)
}

/// Float noise for [`merge_repeated`], in cells: points this close to a cell's border
/// are checked against the cell across it.
const NOISE: f64 = 1e-3;

/// Points within `tol` of an earlier kept point on every axis are that point (a
/// coarser tolerance than float noise, e.g. two registered scans of one wall): each
/// point, in input order, joins the first kept point within `tol` in its own or a
/// neighbouring grid cell, or is kept. No merged point is farther than `tol` from the
/// point it became (no chains). Returns (point -> slot, the slots' points).
fn merge_within(pts: &[DVec3], tol: f64) -> (Vec<u32>, Vec<u32>) {
    let key = |p: DVec3| -> [i64; 3] {
        [(p.x / tol).floor() as i64, (p.y / tol).floor() as i64, (p.z / tol).floor() as i64]
    };
    let mut by_key: Vec<([i64; 3], u32)> =
        pts.par_iter().enumerate().map(|(i, p)| (key(*p), i as u32)).collect();
    by_key.par_sort_unstable();
    let mut rep_of = vec![u32::MAX; pts.len()];
    for i in 0..pts.len() {
        let p = pts[i];
        let k = key(p);
        let mut best = u32::MAX;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let kk = [k[0] + dx, k[1] + dy, k[2] + dz];
                    let mut j = by_key.partition_point(|e| e.0 < kk);
                    while j < by_key.len() && by_key[j].0 == kk && (by_key[j].1 as usize) < i {
                        let m = by_key[j].1;
                        if rep_of[m as usize] == m
                            && m < best
                            && (pts[m as usize] - p).abs().max_element() <= tol
                        {
                            best = m;
                        }
                        j += 1;
                    }
                }
            }
        }
        rep_of[i] = if best == u32::MAX { i as u32 } else { best };
    }
    let mut slot = vec![u32::MAX; pts.len()];
    let mut reps = Vec::new();
    for i in 0..pts.len() {
        if rep_of[i] == i as u32 {
            slot[i] = reps.len() as u32;
            reps.push(i as u32);
        }
    }
    let remap = rep_of.iter().map(|&r| slot[r as usize]).collect();
    (remap, reps)
}

/// Combine surveys (already registered into one frame).
pub fn combine(surveys: &[Survey], opts: &CombineOptions) -> Cloud {
    let origin = origin_of(surveys);
    let total: usize = surveys.iter().map(|s| s.vertices.len()).sum();
    let mut pts: Vec<DVec3> = Vec::with_capacity(total);
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut starts: Vec<usize> = Vec::with_capacity(surveys.len());
    for s in surveys {
        starts.push(pts.len());
        let base = pts.len() as u32;
        pts.extend(s.vertices.iter().map(|p| *p - origin));
        tris.extend(s.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    let (remap, reps) = if opts.merge_distance > CombineOptions::DEFAULT_MERGE_DISTANCE {
        merge_within(&pts, opts.merge_distance)
    } else {
        merge_repeated(&pts, opts.merge_distance)
    };
    let duplicates_removed = pts.len() - reps.len();
    // Order survivors by distance from the origin (ties by position).
    // The keys side by side (f64::total_cmp's order as integers), so the sort reads
    // them in sequence instead of looking each point up.
    let total = crate::geom::total_order_key;
    let mut keyed: Vec<([i64; 4], u32)> = (0..reps.len() as u32)
        .into_par_iter()
        .map(|a| {
            let p = pts[reps[a as usize] as usize];
            ([total(p.length_squared()), total(p.x), total(p.y), total(p.z)], a)
        })
        .collect();
    keyed.par_sort_unstable();
    let order: Vec<u32> = keyed.into_iter().map(|(_, a)| a).collect();
    let mut rank = vec![0u32; reps.len()];
    for (r, &o) in order.iter().enumerate() {
        rank[o as usize] = r as u32;
    }
    let points: Vec<DVec3> = order.iter().map(|&o| pts[reps[o as usize] as usize]).collect();
    // Representatives are the smallest index of their group: the first survey's point.
    let source_of = |i: u32| (starts.partition_point(|&s| s <= i as usize) - 1) as u32;
    let sources: Vec<u32> = order.iter().map(|&o| source_of(reps[o as usize])).collect();
    let mut triangles = Vec::with_capacity(tris.len());
    for t in tris {
        let m = t.map(|v| rank[remap[v as usize] as usize]);
        if m[0] != m[1] && m[1] != m[2] && m[0] != m[2] {
            triangles.push(m);
        }
    }
    Cloud { points, triangles, origin, duplicates_removed, sources }
}

/// The plan-view box (x, y) of a survey's vertices.
fn plan_box(s: &Survey) -> Aabb {
    let mut b = Aabb::from_points(&s.vertices);
    if !b.is_empty() {
        b.min.z = 0.0;
        b.max.z = 0.0;
    }
    b
}

/// Warnings for pairs of surveys whose plan-view boxes do not meet: a 2.5D surface of
/// both joins them by long border triangles only, which the triangulation peels off.
pub fn plan_overlaps(surveys: &[Survey]) -> Vec<Warning> {
    let boxes: Vec<Aabb> = surveys.iter().map(plan_box).collect();
    let mut out = Vec::new();
    for i in 0..surveys.len() {
        for j in i + 1..surveys.len() {
            let (a, b) = (boxes[i], boxes[j]);
            if a.is_empty() || b.is_empty() {
                continue;
            }
            let apart = a.max.x < b.min.x || b.max.x < a.min.x || a.max.y < b.min.y || b.max.y < a.min.y;
            if apart {
                let show =
                    |b: Aabb| format!("x {:.1}..{:.1}, y {:.1}..{:.1}", b.min.x, b.max.x, b.min.y, b.max.y);
                out.push(Warning::new(
                    surveys[i].name.clone(),
                    format!(
                        "does not overlap {} in plan view ({} and {}): are they in the same frame? \
                         (register one onto the other)",
                        surveys[j].name,
                        show(a),
                        show(b)
                    ),
                ));
            }
        }
    }
    out
}

/// For each of `n` surveys, how many of its cloud points are in none of `triangles`.
/// Vertices past the cloud's points (added by repair: hole filling, interpolation)
/// are no survey's.
pub fn unused(cloud: &Cloud, triangles: &[[u32; 3]], n: usize) -> Vec<usize> {
    let mut used = vec![false; cloud.points.len()];
    for t in triangles {
        for &i in t {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
    }
    let mut out = vec![0usize; n];
    for (i, &u) in used.iter().enumerate() {
        if !u && let Some(k) = cloud.sources.get(i) {
            out[*k as usize] += 1;
        }
    }
    out
}

/// Warnings for surveys that the re-meshed surface leaves out: most of their points in
/// no face (peeled off with the long border triangles), and faces of theirs that lost a
/// corner.
pub fn left_out(surveys: &[Survey], cloud: &Cloud, triangles: &[[u32; 3]]) -> Vec<Warning> {
    let unused = unused(cloud, triangles, surveys.len());
    let mut have = vec![0usize; surveys.len()];
    for &k in &cloud.sources {
        have[k as usize] += 1;
    }
    let mut out = Vec::new();
    for (k, s) in surveys.iter().enumerate() {
        let (n, gone) = (have[k], unused[k]);
        if n == 0 || gone == 0 {
            continue;
        }
        let faces = if s.triangles.is_empty() {
            String::new()
        } else {
            format!(
                " its {} faces were re-meshed from their points with the other inputs';",
                s.triangles.len()
            )
        };
        if gone * 2 > n || (!s.triangles.is_empty() && gone * 10 > n) {
            out.push(Warning::new(
                s.name.clone(),
                format!(
                    "{gone} of its {n} points are in no face of the surface:{faces} the 2.5D \
                     triangulation peeled them off with its long border triangles, so this input \
                     does not overlap the others where it matters; convert it on its own, keep \
                     the input faces (set the `mesh` setting to keep) or allow longer border edges \
                     (the `max_edge` setting)"
                ),
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn survey(v: &[[f64; 3]], t: &[[u32; 3]]) -> Survey {
        Survey {
            name: "t".into(),
            vertices: v.iter().map(|p| DVec3::from_array(*p)).collect(),
            triangles: t.to_vec(),
            ..Survey::default()
        }
    }

    #[test]
    fn points_within_a_coarse_tolerance_merge_across_cell_borders() {
        // Pairs 0.004 apart, placed to straddle grid lines of 0.01 in every way.
        let mut v = Vec::new();
        for i in 0..50 {
            let base = [i as f64 * 1.003, 7.0 + i as f64 * 0.0371, 3.0];
            v.push(base);
            v.push([base[0] + 0.004, base[1] - 0.004, base[2] + 0.004]);
        }
        let c = combine(&[survey(&v, &[])], &CombineOptions { merge_distance: 0.01 });
        assert_eq!(c.points.len(), 50);
        assert_eq!(c.duplicates_removed, 50);
        // Chains do not collapse: points 0.006 apart in a row keep every other one.
        let row: Vec<[f64; 3]> = (0..10).map(|i| [i as f64 * 0.006, 0.0, 0.0]).collect();
        let c = combine(&[survey(&row, &[])], &CombineOptions { merge_distance: 0.01 });
        assert_eq!(
            c.points.len(),
            5,
            "0, 0.012, 0.024, 0.036, 0.048 are kept; each other point joins the one before"
        );
    }

    #[test]
    fn float_noise_across_a_cell_border_is_one_point() {
        // 7-decimal coordinates on a half-cell of the default 1e-6 grid, and their twins
        // after a round trip through a registration (a few ulps off): one point each.
        let v: Vec<[f64; 3]> =
            (0..40).map(|i| [15.011_797_5 + i as f64, 2.000_000_5 * i as f64, -4.482_164_5]).collect();
        let mut all = v.clone();
        for (i, p) in v.iter().enumerate() {
            let e = if i % 2 == 0 { 4e-15 } else { -4e-15 };
            all.push([p[0] + e, p[1] - e, p[2] + e]);
        }
        let c = combine(&[survey(&all, &[])], &CombineOptions::default());
        assert_eq!(c.points.len(), 40);
        assert_eq!(c.duplicates_removed, 40);
        // The first survey's point is kept.
        let mut kept: Vec<[f64; 3]> = c.points.iter().map(|p| (*p + c.origin).to_array()).collect();
        kept.sort_by(|a, b| a[0].total_cmp(&b[0]));
        for (k, p) in kept.iter().zip(&v) {
            assert!((DVec3::from_array(*k) - DVec3::from_array(*p)).abs().max_element() < 1e-9);
        }
        // Points a whole cell apart stay two.
        let apart = [[0.5e-6, 0.0, 0.0], [1.5e-6, 0.0, 0.0]];
        assert_eq!(combine(&[survey(&apart, &[])], &CombineOptions::default()).points.len(), 2);
    }

    #[test]
    fn repeated_points_are_removed_and_faces_reindexed() {
        let a = survey(&[[1e6, 0.0, 0.0], [1e6 + 1.0, 0.0, 0.0], [1e6, 1.0, 0.0]], &[[0, 1, 2]]);
        let b = survey(&[[1e6, 0.0, 0.0], [1e6 + 1.0, 1.0, 0.0]], &[]);
        let c = combine(&[a, b], &CombineOptions::default());
        assert_eq!(c.points.len(), 4);
        assert_eq!(c.duplicates_removed, 1);
        assert_eq!(c.origin, DVec3::new(1e6 + 1.0, 1.0, 0.0));
        assert_eq!(c.triangles.len(), 1);
        // Ordered by distance from the origin.
        for w in c.points.windows(2) {
            assert!(w[0].length() <= w[1].length());
        }
        // The repeated point is credited to the first survey.
        assert_eq!(c.sources.iter().filter(|&&k| k == 0).count(), 3);
        assert_eq!(c.sources.iter().filter(|&&k| k == 1).count(), 1);
        let t = c.triangles[0].map(|i| c.points[i as usize] + c.origin);
        assert_eq!(t[0], DVec3::new(1e6, 0.0, 0.0));
        assert_eq!(t[1], DVec3::new(1e6 + 1.0, 0.0, 0.0));
        assert_eq!(t[2], DVec3::new(1e6, 1.0, 0.0));
    }
}
