//! A bounding volume hierarchy over axis-aligned boxes: built once by median splits,
//! queried by box, ray or nearest item without allocating.

use crate::geom::{Aabb, DVec3};
use std::ops::ControlFlow;

/// Items per leaf.
pub const LEAF_SIZE: usize = 4;

/// Deepest traversal stack a query needs: median splits halve every level, so a tree
/// of up to 2^32 items is at most 32 levels deep and a depth-first walk holds at most
/// one pending sibling per level.
const STACK: usize = 64;

/// Subtrees at least this large are built on two threads.
const PARALLEL_ITEMS: usize = 8192;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    bounds: Aabb,
    /// Leaf: first item in `items`; interior: index of the right child (the left is next).
    index: u32,
    /// Items in the leaf; 0 for an interior node.
    count: u32,
}

/// A bounding volume hierarchy over boxes (triangles, brushes, anything with a box).
///
/// Items are numbered as in the slice given to [`Bvh::new`]. The tree has a fixed shape
/// for a given item count and the splits use unique keys, so it is the same on every
/// target and thread count. Queries never allocate: they walk a fixed-size stack.
///
/// # Examples
/// ```
/// use quarry_core::geom::{Aabb, DVec3};
/// use quarry_core::spatial::Bvh;
/// let boxes: Vec<Aabb> = (0..10)
///     .map(|i| Aabb { min: DVec3::splat(i as f64), max: DVec3::splat(i as f64 + 0.5) })
///     .collect();
/// let bvh = Bvh::new(&boxes);
/// let mut hits = Vec::new();
/// let probe = Aabb { min: DVec3::splat(2.2), max: DVec3::splat(4.1) };
/// bvh.query_box(&probe, |i| {
///     hits.push(i);
///     std::ops::ControlFlow::Continue(())
/// });
/// hits.sort();
/// assert_eq!(hits, vec![2, 3, 4]);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
    /// The box of each entry of `items` (leaf order).
    boxes: Vec<Aabb>,
}

/// Nodes of the subtree over `m` items (the shape depends on `m` alone).
fn node_count(m: usize) -> usize {
    if m <= LEAF_SIZE { 1 } else { 1 + node_count(m / 2) + node_count(m - m / 2) }
}

fn bounds_of(items: &[Entry], boxes: &[Aabb]) -> Aabb {
    items.iter().fold(Aabb::EMPTY, |b, e| b.union(&boxes[e.item as usize]))
}

/// An item during the build, with its box's centre beside it: the splits read and move
/// these in sequence instead of looking each centre up.
#[derive(Clone, Copy)]
struct Entry {
    centre: [f64; 3],
    item: u32,
}

/// Build the subtree over `items` (which start at `first` in the item order) into
/// `nodes` (whose first entry is node number `base`); returns its box. Boxes are
/// gathered bottom-up, so each level costs one pass over its items' centres only.
fn build(items: &mut [Entry], first: u32, nodes: &mut [Node], base: u32, boxes: &[Aabb]) -> Aabb {
    let Some((node, rest)) = nodes.split_first_mut() else { return Aabb::EMPTY };
    if items.len() <= LEAF_SIZE {
        let bounds = bounds_of(items, boxes);
        *node = Node { bounds, index: first, count: items.len() as u32 };
        return bounds;
    }
    // Split at the median centre along the longest axis of the centres' box.
    let mut cb = Aabb::EMPTY;
    for e in items.iter() {
        cb.extend(DVec3::from_array(e.centre));
    }
    let size = cb.size();
    let axis = if size.x >= size.y && size.x >= size.z {
        0
    } else if size.y >= size.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| {
        a.centre[axis].total_cmp(&b.centre[axis]).then(a.item.cmp(&b.item))
    });
    let left_nodes = node_count(mid);
    let (li, ri) = items.split_at_mut(mid);
    let (ln, rn) = rest.split_at_mut(left_nodes);
    let right_first = first + mid as u32;
    let right_base = base + 1 + left_nodes as u32;
    let (lb, rb) = if li.len() + ri.len() >= PARALLEL_ITEMS {
        rayon::join(
            || build(li, first, ln, base + 1, boxes),
            || build(ri, right_first, rn, right_base, boxes),
        )
    } else {
        (build(li, first, ln, base + 1, boxes), build(ri, right_first, rn, right_base, boxes))
    };
    let bounds = lb.union(&rb);
    *node = Node { bounds, index: right_base, count: 0 };
    bounds
}

/// Parameter interval `[t0, t1]` in which the ray `origin + t * dir` (with `inv` =
/// 1 / dir per axis) is inside `b`, clipped to `[0, t_max]`.
fn slab(b: &Aabb, origin: DVec3, inv: DVec3, t_max: f64) -> Option<f64> {
    let t1 = (b.min - origin) * inv;
    let t2 = (b.max - origin) * inv;
    // NaN (0 * inf on a face) is treated as "inside" by min/max ordering below.
    let lo = t1.min(t2);
    let hi = t1.max(t2);
    let enter = lo.x.max(lo.y).max(lo.z).max(0.0);
    let exit = hi.x.min(hi.y).min(hi.z).min(t_max);
    (enter <= exit).then_some(enter)
}

impl Bvh {
    /// Build over `boxes` (item `i` is `boxes[i]`). Empty boxes are allowed and never found.
    pub fn new(boxes: &[Aabb]) -> Bvh {
        if boxes.is_empty() {
            return Bvh::default();
        }
        assert!(boxes.len() < u32::MAX as usize, "a Bvh holds fewer than 2^32 items");
        let mut entries: Vec<Entry> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| Entry {
                centre: if b.is_empty() { [0.0; 3] } else { b.center().to_array() },
                item: i as u32,
            })
            .collect();
        let placeholder = Node { bounds: Aabb::EMPTY, index: 0, count: 0 };
        let mut nodes = vec![placeholder; node_count(boxes.len())];
        build(&mut entries, 0, &mut nodes, 0, boxes);
        let items: Vec<u32> = entries.iter().map(|e| e.item).collect();
        let boxes = items.iter().map(|&i| boxes[i as usize]).collect();
        Bvh { nodes, items, boxes }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when built over nothing.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Item numbers in the tree's leaf order: neighbours in space are close in this
    /// order, so walking items in it keeps queries on nearby nodes (and in cache).
    pub fn order(&self) -> &[u32] {
        &self.items
    }

    /// The box around every item.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Call `visit` with every item whose box overlaps `b` (closed boxes: touching
    /// counts), in tree order, until it returns `Break`.
    pub fn query_box<F>(&self, b: &Aabb, mut visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.walk(|n| n.overlaps(b), |slot| visit(self.items[slot as usize]))
    }

    /// [`Bvh::query_box`] giving each item's position in [`Bvh::order`] instead of its
    /// number: data kept in that order is read in sequence.
    pub fn query_box_slots<F>(&self, b: &Aabb, visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.walk(|n| n.overlaps(b), visit)
    }

    /// Call `visit` with every item whose box holds `p`.
    pub fn query_point<F>(&self, p: DVec3, visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.query_box(&Aabb { min: p, max: p }, visit)
    }

    /// Whether `hit(slot)` is true for some item whose box comes within `max_dist` of
    /// `p` (`slot`: its position in [`Bvh::order`]). Stops at the first; the items'
    /// own boxes are checked before `hit`, and any order will do (no nearest first).
    pub fn any_within_slots<H>(&self, p: DVec3, max_dist: f64, mut hit: H) -> bool
    where
        H: FnMut(u32) -> bool,
    {
        let limit = max_dist * max_dist;
        let found = self.walk(
            |b| b.distance_squared(p) <= limit,
            |slot| if hit(slot) { ControlFlow::Break(()) } else { ControlFlow::Continue(()) },
        );
        found.is_break()
    }

    /// Depth-first walk into nodes whose box passes `enter`, visiting the leaf-order
    /// positions of the items whose boxes pass it.
    fn walk<E, V>(&self, enter: E, mut visit: V) -> ControlFlow<()>
    where
        E: Fn(&Aabb) -> bool,
        V: FnMut(u32) -> ControlFlow<()>,
    {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        if !enter(&self.nodes[0].bounds) {
            return ControlFlow::Continue(());
        }
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let id = stack[top];
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                for slot in node.index..node.index + node.count {
                    if enter(&self.boxes[slot as usize]) {
                        visit(slot)?;
                    }
                }
                continue;
            }
            // Children whose boxes pass go on the stack, the left one on top, so
            // leaves come out in item order.
            if enter(&self.nodes[node.index as usize].bounds) {
                stack[top] = node.index;
                top += 1;
            }
            if enter(&self.nodes[id as usize + 1].bounds) {
                stack[top] = id + 1;
                top += 1;
            }
        }
        ControlFlow::Continue(())
    }

    /// The nearest item along the ray `origin + t * dir`, `0 <= t <= t_max`.
    /// `hit(item, best)` returns the item's own hit parameter when it is hit before
    /// `best`; the search keeps the smallest. Children are visited near first, and
    /// subtrees entered after the best hit so far are skipped.
    pub fn ray<H>(&self, origin: DVec3, dir: DVec3, t_max: f64, hit: H) -> Option<(u32, f64)>
    where
        H: FnMut(u32, f64) -> Option<f64>,
    {
        self.sweep(origin, dir, t_max, DVec3::ZERO, hit)
    }

    /// [`Bvh::ray`] for a box of half extents `half` moved along the ray: every box
    /// is grown by `half` before it is tested (a swept-box trace, as collision needs).
    pub fn sweep<H>(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        half: DVec3,
        mut hit: H,
    ) -> Option<(u32, f64)>
    where
        H: FnMut(u32, f64) -> Option<f64>,
    {
        if self.nodes.is_empty() {
            return None;
        }
        let grow = |b: &Aabb| Aabb { min: b.min - half, max: b.max + half };
        let inv = dir.recip();
        let mut best: Option<(u32, f64)> = None;
        let mut limit = t_max;
        let mut stack = [(0u32, 0.0f64); STACK];
        let mut top = 0;
        if let Some(t) = slab(&grow(&self.nodes[0].bounds), origin, inv, limit) {
            stack[0] = (0, t);
            top = 1;
        }
        while top > 0 {
            top -= 1;
            let (id, enter) = stack[top];
            if enter > limit {
                continue;
            }
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                let start = node.index as usize;
                for &item in &self.items[start..start + node.count as usize] {
                    if let Some(t) = hit(item, limit)
                        && t <= limit
                    {
                        limit = t;
                        best = Some((item, t));
                    }
                }
                continue;
            }
            let (l, r) = (id + 1, node.index);
            let tl = slab(&grow(&self.nodes[l as usize].bounds), origin, inv, limit);
            let tr = slab(&grow(&self.nodes[r as usize].bounds), origin, inv, limit);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    // Far child first on the stack, so the near one is popped next.
                    let (near, far) = if a <= b { ((l, a), (r, b)) } else { ((r, b), (l, a)) };
                    stack[top] = far;
                    stack[top + 1] = near;
                    top += 2;
                }
                (Some(a), None) => {
                    stack[top] = (l, a);
                    top += 1;
                }
                (None, Some(b)) => {
                    stack[top] = (r, b);
                    top += 1;
                }
                (None, None) => {}
            }
        }
        best
    }

    /// The item nearest to `p`: `dist2(item, best)` returns the item's squared distance
    /// when it is below `best` (the best squared distance so far), else `None`.
    /// Items farther than `max_dist` are not considered.
    pub fn nearest<D>(&self, p: DVec3, max_dist: f64, mut dist2: D) -> Option<(u32, f64)>
    where
        D: FnMut(u32, f64) -> Option<f64>,
    {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<(u32, f64)> = None;
        let mut limit = max_dist * max_dist;
        let mut stack = [(0u32, 0.0f64); STACK];
        stack[0] = (0, self.nodes[0].bounds.distance_squared(p));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (id, d) = stack[top];
            if d > limit {
                continue;
            }
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                let start = node.index as usize;
                for &item in &self.items[start..start + node.count as usize] {
                    if let Some(e) = dist2(item, limit)
                        && e <= limit
                    {
                        limit = e;
                        best = Some((item, e));
                    }
                }
                continue;
            }
            let (l, r) = (id + 1, node.index);
            let dl = self.nodes[l as usize].bounds.distance_squared(p);
            let dr = self.nodes[r as usize].bounds.distance_squared(p);
            let (near, far) = if dl <= dr { ((l, dl), (r, dr)) } else { ((r, dr), (l, dl)) };
            stack[top] = far;
            stack[top + 1] = near;
            top += 2;
        }
        best.map(|(i, d)| (i, d.sqrt()))
    }
}
