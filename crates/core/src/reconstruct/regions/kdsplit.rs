//! The k-d split of thesis 2.4 (Fig. 2.9): halve the points at the median of the
//! longest side of their box, again and again, until every leaf holds at most the
//! threshold. Splitting by count rather than by space (an octree) keeps the leaves even
//! where the survey's density is not.

use super::Space;
use crate::geom::{Aabb, DVec3};

/// One leaf of the split.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Cell {
    /// The leaf's part of space: a point belongs to it when it lies in the box, lower
    /// sides closed, upper sides open (closed on the cloud's own upper sides).
    pub cell: Aabb,
    /// The points it holds, ascending.
    pub owned: Vec<u32>,
}

/// Leaves of at most `max_points` points each (more only where every point shares one
/// position in `space`, which no split can separate), in depth-first order. `bounds` is
/// the box of all points.
pub(super) fn split(points: &[DVec3], space: Space, max_points: usize, bounds: Aabb) -> Vec<Cell> {
    let mut ids: Vec<u32> = (0..points.len() as u32).collect();
    let mut out = Vec::new();
    if !ids.is_empty() {
        node(points, space, max_points.max(1), bounds, &mut ids, &mut out);
    }
    out
}

/// Below this many points a node is split on the calling thread.
const PARALLEL_NODE: usize = 1 << 16;

fn node(points: &[DVec3], space: Space, max: usize, cell: Aabb, ids: &mut [u32], out: &mut Vec<Cell>) {
    if ids.len() <= max {
        return leaf(cell, ids, out);
    }
    let Some((axis, value, left_len)) = choose(points, space, ids) else {
        return leaf(cell, ids, out);
    };
    let (left, right) = ids.split_at_mut(left_len);
    let (mut lc, mut rc) = (cell, cell);
    lc.max[axis] = value;
    rc.min[axis] = value;
    if left.len() + right.len() > PARALLEL_NODE {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        rayon::join(
            || node(points, space, max, lc, left, &mut lo),
            || node(points, space, max, rc, right, &mut hi),
        );
        out.extend(lo);
        out.extend(hi);
    } else {
        node(points, space, max, lc, left, out);
        node(points, space, max, rc, right, out);
    }
}

fn leaf(cell: Aabb, ids: &[u32], out: &mut Vec<Cell>) {
    let mut owned = ids.to_vec();
    owned.sort_unstable();
    out.push(Cell { cell, owned });
}

/// Split `ids` in place: the axis, the split value (points with a coordinate below it
/// go left) and how many went left. `None` when the points cannot be separated.
fn choose(points: &[DVec3], space: Space, ids: &mut [u32]) -> Option<(usize, f64, usize)> {
    let b = Aabb::from_points(ids.iter().map(|&i| &points[i as usize]));
    let size = b.size();
    let mut axes: Vec<usize> = space.axes().to_vec();
    // Longest side first; ties by axis order.
    axes.sort_by(|&a, &c| size[c].total_cmp(&size[a]).then(a.cmp(&c)));
    for axis in axes {
        if size[axis] <= 0.0 {
            continue;
        }
        let mid = ids.len() / 2;
        let key = |i: &u32| points[*i as usize][axis];
        ids.select_nth_unstable_by(mid, |a, c| key(a).total_cmp(&key(c)).then(a.cmp(c)));
        let median = key(&ids[mid]);
        // Points equal to the median go right; if that leaves the left empty, they go
        // left instead (split just above the median).
        let mut value = median;
        let mut left = partition(ids, |i| key(i) < value);
        if left == 0 {
            value = median.next_up();
            left = partition(ids, |i| key(i) < value);
        }
        if left > 0 && left < ids.len() {
            return Some((axis, value, left));
        }
    }
    None
}

/// Move the ids satisfying `pred` to the front; returns how many.
fn partition(ids: &mut [u32], pred: impl Fn(&u32) -> bool) -> usize {
    let mut k = 0;
    for i in 0..ids.len() {
        if pred(&ids[i]) {
            ids.swap(k, i);
            k += 1;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaves_are_under_the_threshold_and_own_every_point_once() {
        // A dense cluster beside a sparse field: the count split keeps leaves even.
        let mut pts = Vec::new();
        for i in 0..2000 {
            let (x, y) = ((i * 7919 % 1000) as f64 / 1000.0, (i * 104_729 % 997) as f64 / 997.0);
            pts.push(DVec3::new(x * 0.1, y * 0.1, 0.0));
            pts.push(DVec3::new(10.0 * x, 10.0 * y, 0.0));
        }
        let bounds = Aabb::from_points(&pts);
        let cells = split(&pts, Space::Plan, 300, bounds);
        let mut seen = vec![0u8; pts.len()];
        for c in &cells {
            assert!(c.owned.len() <= 300 && c.owned.len() >= 100, "{}", c.owned.len());
            for &i in &c.owned {
                seen[i as usize] += 1;
                let p = pts[i as usize];
                assert!(p.x >= c.cell.min.x && p.y >= c.cell.min.y);
                assert!(p.x < c.cell.max.x || p.x == bounds.max.x);
                assert!(p.y < c.cell.max.y || p.y == bounds.max.y);
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert_eq!(cells, split(&pts, Space::Plan, 300, bounds));
    }

    #[test]
    fn repeated_coordinates_split_or_stay_together() {
        // 500 points on x = 0 and x = 1 only, and 50 identical points.
        let mut pts: Vec<DVec3> = (0..500).map(|i| DVec3::new((i % 2) as f64, 0.0, 0.0)).collect();
        pts.extend((0..50).map(|_| DVec3::new(5.0, 5.0, 1.0)));
        let bounds = Aabb::from_points(&pts);
        let cells = split(&pts, Space::Plan, 10, bounds);
        let total: usize = cells.iter().map(|c| c.owned.len()).sum();
        assert_eq!(total, 550);
        // Identical plan positions cannot be separated.
        assert!(cells.iter().any(|c| c.owned.len() >= 50));
        // In space, the z = 1 points still cannot be split from each other.
        let cells = split(&pts, Space::Volume, 10, bounds);
        assert_eq!(cells.iter().map(|c| c.owned.len()).sum::<usize>(), 550);
    }
}
