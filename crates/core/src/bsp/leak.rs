//! The leak search: flood the empty space from the player start and report the path
//! when it reaches the outside of the playable space (q3map2's leak, thesis 2.7).
//!
//! The space inside the `domain` (the hull's inside) is cut into an octree: a cell that
//! no brush overlaps is empty, one inside a brush is solid, and any other is split until
//! it is [`LeakOptions::cell`] across (less inside the boxes given to refine, where
//! gaps can open, down to [`LeakOptions::fine`]), when it counts as solid. Empty cells are flooded
//! breadth-first across shared faces, so a reported path runs through empty cells only
//! and is free space; gaps narrower than about two cells are not found (q3map2 sees
//! any gap over 0.1 unit).

use super::{BrushTree, Contact};
use crate::geom::{Aabb, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Options of [`find_leak`] (map units). Part of the pipeline's options (`leak`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct LeakOptions {
    /// Search at all (`--no-leak-search` turns it off; [`find_leak`] itself ignores it).
    pub search: bool,
    /// Smallest cell away from the boxes to refine.
    pub cell: f64,
    /// Smallest cell anywhere: inside the boxes to refine (and round the start).
    pub fine: f64,
    /// Cells the octree may hold before the search gives up.
    pub max_cells: usize,
}

impl LeakOptions {
    /// A metre at 32 units a metre: thinner gaps are only looked for where refined.
    pub const DEFAULT_CELL: f64 = 32.0;
    /// Two units: gaps of about 4 units (12 cm at 32 units a metre) are found where refined.
    pub const DEFAULT_FINE: f64 = 2.0;
    /// About 400 MB of cells at most.
    pub const DEFAULT_MAX_CELLS: usize = 16_000_000;
}

impl Default for LeakOptions {
    fn default() -> Self {
        LeakOptions {
            search: true,
            cell: Self::DEFAULT_CELL,
            fine: Self::DEFAULT_FINE,
            max_cells: Self::DEFAULT_MAX_CELLS,
        }
    }
}

/// Where the outside of the playable space is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outside {
    /// Next to the domain's walls: the space between a closed surface's shell and the
    /// hull (extruded levels).
    Boundary,
    /// On the domain's floor under a brush: the space under an open surface's prisms
    /// (intruded levels), where a cell looking up sees solid before the hull's top.
    BelowSurface,
    /// On the domain's ceiling over a brush: the space over an open surface's prisms
    /// when it is extruded (the player under it), where a cell looking down sees solid
    /// before the hull's floor.
    AboveSurface,
}

/// What to search.
#[derive(Clone, Copy, Debug)]
pub struct LeakQuery<'a> {
    /// Where the flood starts (the player start).
    pub start: DVec3,
    /// The space flooded (the hull's inside).
    pub domain: Aabb,
    /// Where the outside is.
    pub outside: Outside,
    /// Boxes where gaps may open (holes in the surface), each with the cell size it
    /// needs (at least [`LeakOptions::fine`]).
    pub refine: &'a [Refine],
    /// Brushes that block the flood but are not part of the level (the limits of the
    /// intended playable space, e.g. a curtain under an open surface's border).
    pub blockers: Option<&'a BrushTree>,
    /// For [`Outside::BelowSurface`] and [`Outside::AboveSurface`]: plan-view loops (x, y) the outside lies within
    /// (even-odd; none: anywhere). Prisms leaning out past an open surface's rim
    /// overhang the space between its curtain and the hull, which is not under it.
    pub within: &'a [Vec<[f64; 2]>],
}

/// A box where cells go down to `cell` across (rounded down to a power of two times
/// [`LeakOptions::fine`]): a gap of about twice that is found there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refine {
    /// Where.
    pub bounds: Aabb,
    /// Largest cell allowed there.
    pub cell: f64,
}

/// A leak: a free path from the outside to the start.
#[derive(Clone, Debug, PartialEq)]
pub struct Leak {
    /// From the outside end to the start, through the centres of the cells and of the
    /// faces between them (q3map2's `.lin` order).
    pub path: Vec<DVec3>,
}

/// The result of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct LeakSearch {
    /// The leak, if the flood reached the outside.
    pub leak: Option<Leak>,
    /// Cells of the octree.
    pub cells: usize,
    /// Empty cells the flood reached.
    pub flooded: usize,
}

/// Why no search could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LeakError {
    /// The level has no `info_player_start` to flood from.
    #[error("the level has no player start to flood from")]
    NoStart,
    /// The start is outside the domain.
    #[error("the player start {0} is outside the level's hull")]
    StartOutside(DVec3),
    /// The start is inside a brush.
    #[error("the player start {start} is inside brush {brush}")]
    StartInSolid {
        /// Where.
        start: DVec3,
        /// The brush.
        brush: u32,
    },
    /// The start's finest cell touches a brush: there is no empty cell to flood from.
    #[error(
        "the player start {start} is within {fine} units of a brush (the leak search's finest cell, leak fine)"
    )]
    StartTooClose {
        /// Where.
        start: DVec3,
        /// The finest cell's size.
        fine: f64,
    },
    /// The octree grew past its limit.
    #[error(
        "the leak search gave up after {0} cells (leak max_cells): the level is too large for its cell size (leak cell)"
    )]
    TooLarge(usize),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Empty,
    Solid,
    /// Children at this index, in octant order (x, then y, then z bit).
    Split(u32),
}

#[derive(Clone, Copy, Debug)]
struct Node {
    level: u8,
    coord: [u32; 3],
    kind: Kind,
}

/// A brush of the level (`LEVEL`) or of the blockers.
const BLOCKER: u32 = 1 << 31;

/// The grid: top cells of `2^top` fine cells per axis, fine cells `fine[a]` across.
struct Grid<'a> {
    origin: DVec3,
    fine: DVec3,
    top: u8,
    counts: [u32; 3],
    coarse: u8,
    level: &'a BrushTree,
    blockers: Option<&'a BrushTree>,
    /// Refine boxes with the octree level they go down to.
    refine: Vec<(Aabb, u8)>,
    /// Cells made so far, by every top cell (the limit is on the total).
    made: AtomicUsize,
}

impl Grid<'_> {
    fn cell(&self, level: u8, c: [u32; 3]) -> Aabb {
        let size = self.fine * (1u64 << level) as f64;
        let min = self.origin + DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * size;
        Aabb { min, max: min + size }
    }

    fn contact(&self, id: u32, b: &Aabb) -> Contact {
        match self.blockers {
            Some(t) if id & BLOCKER != 0 => t.contact(id & !BLOCKER, b),
            _ => self.level.contact(id, b),
        }
    }

    /// Fine cells per axis.
    fn extent(&self, a: usize) -> u64 {
        (self.counts[a] as u64) << self.top
    }

    /// Build the subtree of cell (`level`, `c`) into `out[at]` (children appended),
    /// with the brushes `cands` may touch.
    fn build(&self, at: usize, level: u8, c: [u32; 3], cands: &[u32], out: &mut Vec<Node>, limit: usize) {
        if self.made.load(Ordering::Relaxed) > limit {
            return;
        }
        let b = self.cell(level, c);
        let mut near = Vec::new();
        let mut kind = Kind::Empty;
        for &id in cands {
            match self.contact(id, &b) {
                Contact::Apart => {}
                Contact::Inside => {
                    kind = Kind::Solid;
                    near.clear();
                    break;
                }
                Contact::Overlap => near.push(id),
            }
        }
        out[at] = Node { level, coord: c, kind };
        if kind == Kind::Solid || near.is_empty() {
            return;
        }
        let floor = self.refine.iter().filter(|r| r.0.overlaps(&b)).fold(self.coarse, |f, r| f.min(r.1));
        if level <= floor {
            out[at].kind = Kind::Solid;
            return;
        }
        self.made.fetch_add(8, Ordering::Relaxed);
        let first = out.len();
        out.resize(first + 8, Node { level: level - 1, coord: [0; 3], kind: Kind::Empty });
        out[at].kind = Kind::Split(first as u32);
        for k in 0..8u32 {
            let cc = [c[0] * 2 + (k & 1), c[1] * 2 + ((k >> 1) & 1), c[2] * 2 + ((k >> 2) & 1)];
            self.build(first + k as usize, level - 1, cc, &near, out, limit);
        }
    }
}

/// The octree: nodes, and each top cell's root.
struct Octree<'a> {
    grid: Grid<'a>,
    nodes: Vec<Node>,
    roots: Vec<u32>,
}

impl Octree<'_> {
    fn top_index(&self, t: [u64; 3]) -> Option<usize> {
        let [nx, ny, nz] = self.grid.counts.map(|n| n as u64);
        (t[0] < nx && t[1] < ny && t[2] < nz).then(|| (t[0] + nx * (t[1] + ny * t[2])) as usize)
    }

    /// The node holding cell (`level`, `c`): a leaf at that level or above, or the
    /// split node at that level.
    fn locate(&self, level: u8, c: [u64; 3]) -> Option<u32> {
        let shift = self.grid.top - level;
        let root = self.top_index(c.map(|x| x >> shift))?;
        let mut id = self.roots[root];
        loop {
            let n = self.nodes[id as usize];
            match n.kind {
                Kind::Split(first) if n.level > level => {
                    let s = n.level - 1 - level;
                    let bit = |a: usize| ((c[a] >> s) & 1) as u32;
                    id = first + (bit(0) | bit(1) << 1 | bit(2) << 2);
                }
                _ => return Some(id),
            }
        }
    }

    /// Empty leaves under `id` on its side `side` (0: low, 1: high) of axis `a`.
    fn face_leaves(&self, id: u32, a: usize, side: u32, out: &mut Vec<u32>) {
        let n = self.nodes[id as usize];
        match n.kind {
            Kind::Empty => out.push(id),
            Kind::Solid => {}
            Kind::Split(first) => {
                for k in 0..8u32 {
                    if (k >> a) & 1 == side {
                        self.face_leaves(first + k, a, side, out);
                    }
                }
            }
        }
    }

    /// The empty leaves across face (`a`, `dir`) of leaf `id`; false when that face is
    /// on the domain's boundary.
    fn across(&self, id: u32, a: usize, dir: i64, out: &mut Vec<u32>) -> bool {
        out.clear();
        let n = self.nodes[id as usize];
        let mut c = n.coord.map(|x| x as i64);
        c[a] += dir;
        let cells = (self.grid.extent(a) >> n.level) as i64;
        if c[a] < 0 || c[a] >= cells {
            return false;
        }
        let c = c.map(|x| x as u64);
        if let Some(m) = self.locate(n.level, c) {
            let side = if dir > 0 { 0 } else { 1 };
            self.face_leaves(m, a, side, out);
        }
        true
    }

    fn bounds(&self, id: u32) -> Aabb {
        let n = self.nodes[id as usize];
        self.grid.cell(n.level, n.coord)
    }

    fn touches_floor(&self, id: u32) -> bool {
        self.nodes[id as usize].coord[2] == 0
    }

    fn touches_ceiling(&self, id: u32) -> bool {
        let n = self.nodes[id as usize];
        ((n.coord[2] as u64 + 1) << n.level) == self.grid.extent(2)
    }

    fn touches_boundary(&self, id: u32) -> bool {
        let n = self.nodes[id as usize];
        (0..3).any(|a| n.coord[a] == 0 || ((n.coord[a] as u64 + 1) << n.level) == self.grid.extent(a))
    }
}

/// Flood the empty space of `tree` (and `q.blockers`) inside `q.domain` from `q.start`.
///
/// # Errors
/// The start is outside the domain or inside a brush, or the octree grew too large.
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// use quarry_core::bsp::{BrushTree, LeakOptions, LeakQuery, Outside, find_leak};
/// use quarry_core::geom::Aabb;
/// use quarry_core::solid::{Surface, box_brush};
/// // A 512-unit room of 16-unit walls, with a window in the +x wall.
/// let w = |lo: [f64; 3], hi: [f64; 3]| {
///     box_brush(DVec3::from_array(lo), DVec3::from_array(hi), [Surface::Hidden; 6], false)
/// };
/// let mut walls = vec![
///     w([0.0, 0.0, 0.0], [512.0, 512.0, 16.0]),
///     w([0.0, 0.0, 496.0], [512.0, 512.0, 512.0]),
///     w([0.0, 0.0, 0.0], [16.0, 512.0, 512.0]),
///     w([0.0, 0.0, 0.0], [512.0, 16.0, 512.0]),
///     w([0.0, 496.0, 0.0], [512.0, 512.0, 512.0]),
/// ];
/// walls.push(w([496.0, 0.0, 0.0], [512.0, 512.0, 200.0])); // +x wall below the window
/// walls.push(w([496.0, 0.0, 264.0], [512.0, 512.0, 512.0])); // and above it
/// let tree = BrushTree::new(&walls);
/// let domain = Aabb { min: DVec3::splat(-64.0), max: DVec3::splat(576.0) };
/// let q = LeakQuery { start: DVec3::splat(256.0), domain, outside: Outside::Boundary, refine: &[], blockers: None, within: &[] };
/// let found = find_leak(&tree, &q, &LeakOptions::default()).unwrap();
/// let path = found.leak.unwrap().path;
/// assert_eq!(*path.last().unwrap(), DVec3::splat(256.0));
/// // It goes out through the window: in the wall (496 <= x <= 512) only between z = 200 and 264.
/// let in_wall: Vec<_> = path.iter().filter(|p| p.x >= 496.0 && p.x <= 512.0).collect();
/// assert!(!in_wall.is_empty() && in_wall.iter().all(|p| p.z > 200.0 && p.z < 264.0));
/// ```
pub fn find_leak(tree: &BrushTree, q: &LeakQuery, opts: &LeakOptions) -> Result<LeakSearch, LeakError> {
    let d = q.domain;
    if !d.contains(q.start) {
        return Err(LeakError::StartOutside(q.start));
    }
    if let Some(brush) = tree.solid_at(q.start) {
        return Err(LeakError::StartInSolid { start: q.start, brush });
    }
    let fine = opts.fine.max(1e-6);
    let coarse = (opts.cell / fine).max(1.0).log2().round() as u8;
    let size = d.size();
    let widest = size.max_element();
    let top = ((widest / (16.0 * fine)).max(1.0).log2().ceil() as u8).max(coarse).min(40);
    let span = fine * (1u64 << top) as f64;
    let counts = [size.x, size.y, size.z].map(|e| ((e / span).ceil() as u32).max(1));
    let finesize = DVec3::new(
        size.x / (counts[0] as u64 * (1u64 << top)) as f64,
        size.y / (counts[1] as u64 * (1u64 << top)) as f64,
        size.z / (counts[2] as u64 * (1u64 << top)) as f64,
    );
    let level_of = |cell: f64| ((cell / fine).max(1.0).log2().floor() as u8).min(coarse);
    let mut refine: Vec<(Aabb, u8)> = q.refine.iter().map(|r| (r.bounds, level_of(r.cell))).collect();
    refine.push((Aabb { min: q.start, max: q.start }.expanded(opts.cell), 0));
    let grid = Grid {
        origin: d.min,
        fine: finesize,
        top,
        counts,
        coarse,
        level: tree,
        blockers: q.blockers,
        refine,
        made: AtomicUsize::new(0),
    };

    // Every top cell on its own (in parallel), then joined in order.
    let tops: Vec<[u32; 3]> = (0..counts[2])
        .flat_map(|z| (0..counts[1]).flat_map(move |y| (0..counts[0]).map(move |x| [x, y, z])))
        .collect();
    // Whether the limit is passed does not depend on the order the top cells are built
    // in: the count only stops growing once it is past.
    let limit = opts.max_cells;
    let parts: Vec<Vec<Node>> = tops
        .par_iter()
        .map(|&c| {
            let b = grid.cell(top, c);
            let mut cands = Vec::new();
            let _ = tree.bvh.query_box(&b, |i| {
                cands.push(i);
                ControlFlow::Continue(())
            });
            if let Some(t) = q.blockers {
                let _ = t.bvh.query_box(&b, |i| {
                    cands.push(i | BLOCKER);
                    ControlFlow::Continue(())
                });
            }
            let mut out = vec![Node { level: top, coord: c, kind: Kind::Empty }];
            grid.build(0, top, c, &cands, &mut out, limit);
            out
        })
        .collect();
    let total: usize = parts.iter().map(Vec::len).sum();
    if grid.made.load(Ordering::Relaxed) > limit {
        return Err(LeakError::TooLarge(total));
    }
    let mut nodes = Vec::with_capacity(total);
    let mut roots = Vec::with_capacity(parts.len());
    for part in parts {
        let base = nodes.len() as u32;
        roots.push(base);
        nodes.extend(part.into_iter().map(|mut n| {
            if let Kind::Split(f) = n.kind {
                n.kind = Kind::Split(f + base);
            }
            n
        }));
    }
    let oct = Octree { grid, nodes, roots };
    flood(&oct, tree, q)
}

/// Breadth-first flood from the start's cell to the first outside cell.
fn flood(oct: &Octree, tree: &BrushTree, q: &LeakQuery) -> Result<LeakSearch, LeakError> {
    let g = &oct.grid;
    let rel = (q.start - g.origin) / g.fine;
    let fine_cell = [0, 1, 2].map(|a| (rel[a].floor().max(0.0) as u64).min(g.extent(a) - 1));
    let Some(start) = oct.locate(0, fine_cell) else { return Err(LeakError::StartOutside(q.start)) };
    let mut search = LeakSearch { leak: None, cells: oct.nodes.len(), flooded: 0 };
    if oct.nodes[start as usize].kind != Kind::Empty {
        // The start's cell is too close to a brush to be empty even at the finest size.
        return Err(LeakError::StartTooClose { start: q.start, fine: g.fine.max_element() });
    }
    let outside = |id: u32| match q.outside {
        Outside::Boundary => oct.touches_boundary(id),
        Outside::BelowSurface => {
            if !oct.touches_floor(id) {
                return false;
            }
            let b = oct.bounds(id);
            let from = DVec3::new((b.min.x + b.max.x) * 0.5, (b.min.y + b.max.y) * 0.5, b.min.z);
            let up = q.domain.max.z - from.z - 1e-6 * (1.0 + q.domain.max.z.abs());
            tree.ray(from, DVec3::Z, up.max(0.0)).is_some()
                && (q.within.is_empty() || inside_loops(q.within, from))
        }
        Outside::AboveSurface => {
            if !oct.touches_ceiling(id) {
                return false;
            }
            let b = oct.bounds(id);
            let from = DVec3::new((b.min.x + b.max.x) * 0.5, (b.min.y + b.max.y) * 0.5, b.max.z);
            let down = from.z - q.domain.min.z - 1e-6 * (1.0 + q.domain.min.z.abs());
            tree.ray(from, -DVec3::Z, down.max(0.0)).is_some()
                && (q.within.is_empty() || inside_loops(q.within, from))
        }
    };
    let mut parent = vec![u32::MAX; oct.nodes.len()];
    parent[start as usize] = start;
    let mut queue = VecDeque::from([start]);
    let mut across = Vec::new();
    while let Some(id) = queue.pop_front() {
        search.flooded += 1;
        if outside(id) {
            search.leak = Some(Leak { path: path(oct, &parent, id, q.start) });
            return Ok(search);
        }
        for a in 0..3 {
            for dir in [-1i64, 1] {
                oct.across(id, a, dir, &mut across);
                for &n in &across {
                    if parent[n as usize] == u32::MAX {
                        parent[n as usize] = id;
                        queue.push_back(n);
                    }
                }
            }
        }
    }
    Ok(search)
}

/// Whether `p` (x, y) is inside the loops, even-odd.
fn inside_loops(loops: &[Vec<[f64; 2]>], p: DVec3) -> bool {
    let mut inside = false;
    for ring in loops {
        for (i, a) in ring.iter().enumerate() {
            let b = ring[(i + 1) % ring.len()];
            if (a[1] > p.y) != (b[1] > p.y) && p.x < a[0] + (p.y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
                inside = !inside;
            }
        }
    }
    inside
}

/// The cells' chain from `end` back to the start, through cell and shared-face centres.
fn path(oct: &Octree, parent: &[u32], end: u32, start: DVec3) -> Vec<DVec3> {
    let mut out = vec![oct.bounds(end).center()];
    let mut id = end;
    while parent[id as usize] != id {
        let next = parent[id as usize];
        let (a, b) = (oct.bounds(id), oct.bounds(next));
        let shared = Aabb { min: a.min.max(b.min), max: a.max.min(b.max) };
        out.push(shared.center());
        out.push(b.center());
        id = next;
    }
    out.push(start);
    out
}
