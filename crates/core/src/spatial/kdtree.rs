//! A k-d tree over points: nearest-neighbour and radius queries without allocation.

use crate::geom::DVec3;

/// Points per leaf range scanned directly.
const BUCKET: usize = 8;

/// Deepest traversal stack (a balanced tree over < 2^32 points is < 33 levels deep).
const STACK: usize = 64;

/// A static k-d tree over points (implicit layout: each range's middle point splits it
/// along the axis where the range is widest). Point `i` keeps its number `i`.
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// use quarry_core::spatial::KdTree;
/// let pts: Vec<DVec3> = (0..100).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
/// let tree = KdTree::new(&pts);
/// let (i, d) = tree.nearest(DVec3::new(42.0, 3.0, 0.0), |_| true).unwrap();
/// assert_eq!((i, d), (42, 3.0));
/// // The nearest point that is not 42 or 41:
/// let (i, _) = tree.nearest(DVec3::new(41.7, 3.0, 0.0), |i| i != 42 && i != 41).unwrap();
/// assert_eq!(i, 43);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KdTree {
    /// Points in tree order.
    points: Vec<DVec3>,
    /// Original number of each point in tree order.
    ids: Vec<u32>,
    /// Split axis of the range whose middle is this position.
    axes: Vec<u8>,
}

fn widest_axis(points: &[(DVec3, u32)]) -> usize {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (p, _) in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let s = hi - lo;
    if s.x >= s.y && s.x >= s.z {
        0
    } else if s.y >= s.z {
        1
    } else {
        2
    }
}

fn build(order: &mut [(DVec3, u32)], axes: &mut [u8]) {
    if order.len() <= BUCKET {
        return;
    }
    let axis = widest_axis(order);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]).then(a.1.cmp(&b.1)));
    axes[mid] = axis as u8;
    let (lo, rest) = order.split_at_mut(mid);
    let (alo, arest) = axes.split_at_mut(mid);
    build(lo, alo);
    build(&mut rest[1..], &mut arest[1..]);
}

impl KdTree {
    /// Build over `points` (non-finite points are kept but never found near anything finite).
    pub fn new(points: &[DVec3]) -> KdTree {
        assert!(points.len() < u32::MAX as usize, "a KdTree holds fewer than 2^32 points");
        let mut order: Vec<(DVec3, u32)> = points.iter().enumerate().map(|(i, p)| (*p, i as u32)).collect();
        let mut axes = vec![0u8; points.len()];
        build(&mut order, &mut axes);
        KdTree { points: order.iter().map(|o| o.0).collect(), ids: order.iter().map(|o| o.1).collect(), axes }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when built over nothing.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The point numbered `i` (as given to [`KdTree::new`]) nearest to `p` among those
    /// `accept` lets through, and its distance. Ties go to the lower number.
    pub fn nearest<A>(&self, p: DVec3, mut accept: A) -> Option<(u32, f64)>
    where
        A: FnMut(u32) -> bool,
    {
        let mut best: Option<(u32, f64)> = None;
        let mut limit = f64::INFINITY;
        self.walk(p, &mut limit, |id, d, limit| {
            let better = match best {
                None => true,
                Some((b, bd)) => d < bd || (d == bd && id < b),
            };
            if better && accept(id) {
                best = Some((id, d));
                *limit = d;
            }
        });
        best.map(|(i, d)| (i, d.sqrt()))
    }

    /// Call `visit(i, distance)` for every point within `radius` of `p` (in tree order).
    pub fn within<V>(&self, p: DVec3, radius: f64, mut visit: V)
    where
        V: FnMut(u32, f64),
    {
        let mut limit = radius * radius;
        self.walk(p, &mut limit, |id, d, limit| {
            if d <= *limit {
                visit(id, d.sqrt());
            }
        });
    }

    /// Visit every point whose squared distance may be <= `limit` (which `f` may lower).
    fn walk<F>(&self, p: DVec3, limit: &mut f64, mut f: F)
    where
        F: FnMut(u32, f64, &mut f64),
    {
        if self.points.is_empty() {
            return;
        }
        let mut stack = [(0u32, 0u32, 0.0f64); STACK];
        stack[0] = (0, self.points.len() as u32, 0.0);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (lo, hi, bound) = stack[top];
            if bound > *limit {
                continue;
            }
            let (lo, hi) = (lo as usize, hi as usize);
            if hi - lo <= BUCKET {
                for k in lo..hi {
                    let d = self.points[k].distance_squared(p);
                    if d <= *limit {
                        f(self.ids[k], d, limit);
                    }
                }
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            let axis = self.axes[mid] as usize;
            let q = self.points[mid];
            let d = q.distance_squared(p);
            if d <= *limit {
                f(self.ids[mid], d, limit);
            }
            let diff = p[axis] - q[axis];
            let (near, far) =
                if diff < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
            let far_bound = bound.max(diff * diff);
            stack[top] = (far.0 as u32, far.1 as u32, far_bound);
            stack[top + 1] = (near.0 as u32, near.1 as u32, bound);
            top += 2;
        }
    }
}
