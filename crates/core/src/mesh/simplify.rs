//! Surface simplification to a stated tolerance before extrusion (issue 6: fewer
//! brushes): half-edge collapse (a vertex moves onto a neighbour, so every vertex left
//! is a survey point) in the order of Garland and Heckbert's quadric error metric.
//!
//! A collapse is made only when it keeps the surface a manifold (the link condition, no
//! repeated face), folds no triangle over (no moved triangle's normal turns by more
//! than [`SimplifyOptions::max_normal_turn`]), makes no sliver (no new triangle's
//! quality under [`SimplifyOptions::min_quality`] unless the triangles it replaces
//! were already as bad), and keeps every sample of the original surface (its vertices
//! and its triangles' centroids) within the tolerance of the simplified one: each
//! sample is carried by the face nearest to it among those the collapses around it
//! made, and a collapse that would leave a sample further than the tolerance from every
//! new face is refused. A triangle budget ([`SimplifyOptions::max_triangles`]) stops
//! the collapses early, at the count.
//!
//! Borders: a border vertex may only move along its border onto a border neighbour,
//! and only when every original border vertex on the two border edges it joins stays
//! within the tolerance of the one edge that replaces them, so an open pit's rim and
//! its holes keep their shape (within the tolerance) and a straight border loses its
//! inner vertices. Vertices where the surface is not a manifold disk or half-disk
//! (non-manifold edges, bow ties, inconsistent winding) never move. Closed surfaces
//! stay closed.
//!
//! Single-threaded and ordered by (cost, vertex, target): the same output on every
//! target and thread count.

use super::Mesh;
use crate::geom::distance::{closest_point_on_segment, closest_point_on_triangle};
use crate::geom::{DVec3, triangle_area, triangle_normal};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What [`simplify`] may do.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct SimplifyOptions {
    /// How far (file units) any sample of the original surface may end up from the
    /// simplified one.
    pub tolerance: f64,
    /// Largest angle (degrees) a moved triangle's normal may turn by in one collapse.
    pub max_normal_turn: f64,
    /// Least quality (`4√3 area / sum of squared edges`: 1 equilateral, 0 degenerate) a
    /// new triangle may have, unless the triangles it replaces had worse.
    pub min_quality: f64,
    /// Stop once at most this many triangles are left (0: go on while any collapse
    /// keeps within the tolerance). The collapses still come cheapest first, so the
    /// surface stopped at a count is the one the tolerance would give up to there.
    pub max_triangles: usize,
}

impl SimplifyOptions {
    /// [`SimplifyOptions::max_normal_turn`]'s default.
    pub const DEFAULT_MAX_NORMAL_TURN: f64 = 60.0;
    /// [`SimplifyOptions::min_quality`]'s default (an isosceles triangle with a 7
    /// degree apex).
    pub const DEFAULT_MIN_QUALITY: f64 = 0.2;

    /// The defaults with this tolerance.
    pub fn new(tolerance: f64) -> SimplifyOptions {
        SimplifyOptions {
            tolerance,
            max_normal_turn: Self::DEFAULT_MAX_NORMAL_TURN,
            min_quality: Self::DEFAULT_MIN_QUALITY,
            max_triangles: 0,
        }
    }
}

/// What [`simplify`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SimplifyReport {
    /// Triangles before.
    pub triangles_before: usize,
    /// Triangles after.
    pub triangles_after: usize,
    /// Vertices removed (one per collapse).
    pub collapses: usize,
    /// Of those, border vertices moved along their border.
    pub border_collapses: usize,
    /// Vertices that never move (not a manifold disk or half-disk around them).
    pub fixed: usize,
    /// The largest distance of a carried sample from its face: the bound the
    /// collapses kept (at most the tolerance).
    pub carried_max: f64,
    /// Collapses tried and refused, by the rule that refused them.
    pub refused: Refusals,
}

/// Collapses refused, by rule (a vertex may be refused several times before it goes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Refusals {
    /// Not a manifold edge, or the link condition.
    pub link: usize,
    /// A moved triangle's normal would turn past the limit (or vanish).
    pub fold: usize,
    /// A new triangle under the quality floor.
    pub sliver: usize,
    /// A border vertex off the straight edge that would replace its border.
    pub border: usize,
    /// A carried sample (original vertex or centroid) beyond the tolerance of every new face.
    pub carried: usize,
    /// A new face's centroid or edge midpoint beyond the tolerance of the original surface.
    pub back: usize,
}

/// The quality of a triangle: `4√3 area / (sum of squared edge lengths)`.
pub fn triangle_quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = a.distance_squared(b) + b.distance_squared(c) + c.distance_squared(a);
    if s > 0.0 { 4.0 * 3f64.sqrt() * triangle_area(a, b, c) / s } else { 0.0 }
}

/// A symmetric 4x4 quadric `[a²,ab,ac,ad,b²,bc,bd,c²,cd,d²]` of the plane `ax+by+cz+d`.
#[derive(Clone, Copy, Debug, Default)]
struct Quadric([f64; 10]);

impl Quadric {
    fn plane(n: DVec3, p: DVec3, w: f64) -> Quadric {
        let d = -n.dot(p);
        let (a, b, c) = (n.x, n.y, n.z);
        Quadric([a * a, a * b, a * c, a * d, b * b, b * c, b * d, c * c, c * d, d * d].map(|x| x * w))
    }

    fn add(&mut self, o: &Quadric) {
        for (x, y) in self.0.iter_mut().zip(o.0) {
            *x += y;
        }
    }

    fn eval(&self, p: DVec3) -> f64 {
        let q = &self.0;
        let (x, y, z) = (p.x, p.y, p.z);
        q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9]
    }
}

/// How a vertex may move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// A closed fan: it may collapse onto any neighbour.
    Interior,
    /// An open fan: the border runs `prev -> v -> next` (the surface on its left).
    Border { prev: u32, next: u32 },
    /// Not a manifold disk or half-disk: it never moves, nothing moves onto it.
    Fixed,
    /// Removed, or in no triangle.
    Dead,
}

/// A candidate collapse in the queue: the lowest cost first, then the lowest ids.
#[derive(Clone, Copy, Debug)]
struct Entry {
    cost: f64,
    v: u32,
    u: u32,
    version: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    // Reversed: BinaryHeap pops the greatest, we want the cheapest.
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost
            .total_cmp(&self.cost)
            .then(o.v.cmp(&self.v))
            .then(o.u.cmp(&self.u))
            .then(o.version.cmp(&self.version))
    }
}

struct State<'a> {
    pos: &'a [DVec3],
    /// The original triangles, and those around each vertex.
    original: &'a [[u32; 3]],
    original_faces: Vec<Vec<u32>>,
    patch: Vec<u32>,
    tris: Vec<[u32; 3]>,
    alive: Vec<bool>,
    faces: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    kind: Vec<Kind>,
    version: Vec<u32>,
    /// Samples (original vertex ids, then `nv + t` for triangle t's centroid) each face
    /// carries.
    carried: Vec<Vec<u32>>,
    /// Original border vertices on the border edge from v to its `next`.
    border_carried: Vec<Vec<u32>>,
    samples: Vec<DVec3>,
    opts: SimplifyOptions,
    cos_turn: f64,
    heap: BinaryHeap<Entry>,
    // Scratch.
    nv_scratch: Vec<u32>,
    nu_scratch: Vec<u32>,
    assign: Vec<(u32, u32)>,
    border_collapses_done: usize,
    refused: Refusals,
}

/// Simplify `mesh` by half-edge collapses within `opts.tolerance` (see the module's
/// doc). The result has only the vertices still used, in their original order, and the
/// remaining triangles in their original order.
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, Mesh};
/// use quarry_core::mesh::{simplify, SimplifyOptions};
/// // A flat 5 x 5 grid of 32 triangles becomes the 2 of its square.
/// let n = 5;
/// let v = (0..n * n).map(|i| DVec3::new((i % n) as f64, (i / n) as f64, 0.0)).collect();
/// let mut t = Vec::new();
/// for j in 0..n - 1 {
///     for i in 0..n - 1 {
///         let a = (j * n + i) as u32;
///         t.push([a, a + 1, a + n as u32 + 1]);
///         t.push([a, a + n as u32 + 1, a + n as u32]);
///     }
/// }
/// let (out, report) = simplify(&Mesh::new(v, t), &SimplifyOptions::new(0.01));
/// assert_eq!((report.triangles_before, out.triangles.len()), (32, 2));
/// ```
pub fn simplify(mesh: &Mesh, opts: &SimplifyOptions) -> (Mesh, SimplifyReport) {
    let nv = mesh.vertices.len();
    let nt = mesh.triangles.len();
    let mut report = SimplifyReport { triangles_before: nt, ..SimplifyReport::default() };
    let mut faces: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &c in tri {
            faces[c as usize].push(t as u32);
        }
    }
    let mut samples = mesh.vertices.clone();
    samples.extend((0..nt).map(|t| {
        let [a, b, c] = mesh.corners(t);
        (a + b + c) / 3.0
    }));
    let mut st = State {
        pos: &mesh.vertices,
        original: &mesh.triangles,
        original_faces: faces.clone(),
        patch: Vec::new(),
        tris: mesh.triangles.clone(),
        alive: vec![true; nt],
        faces,
        quadric: vec![Quadric::default(); nv],
        kind: vec![Kind::Dead; nv],
        version: vec![0; nv],
        carried: (0..nt).map(|t| vec![(nv + t) as u32]).collect(),
        border_carried: vec![Vec::new(); nv],
        samples,
        opts: *opts,
        cos_turn: opts.max_normal_turn.to_radians().cos(),
        heap: BinaryHeap::new(),
        nv_scratch: Vec::new(),
        nu_scratch: Vec::new(),
        assign: Vec::new(),
        border_collapses_done: 0,
        refused: Refusals::default(),
    };
    let valid = opts.tolerance.is_finite() && opts.tolerance >= 0.0;
    for t in 0..nt {
        let [a, b, c] = mesh.corners(t);
        let n = triangle_normal(a, b, c);
        let area = 0.5 * n.length();
        if area > 0.0 {
            let q = Quadric::plane(n.normalize(), a, area);
            for &v in &mesh.triangles[t] {
                st.quadric[v as usize].add(&q);
            }
        }
    }
    for v in 0..nv {
        st.kind[v] = st.classify(v as u32);
    }
    // Border edges pull their ends towards the border's own line (a plane through the
    // edge, across the surface), so rims are the last to go.
    for v in 0..nv {
        if let Kind::Border { next, .. } = st.kind[v] {
            let (a, b) = (mesh.vertices[v], mesh.vertices[next as usize]);
            if let Some(&t) = st.faces[v].iter().find(|&&t| st.tris[t as usize].contains(&next)) {
                let [p, q, r] = mesh.corners(t as usize);
                let n = triangle_normal(p, q, r).normalize_or_zero();
                let across = (b - a).cross(n).normalize_or_zero();
                let q = Quadric::plane(across, a, a.distance_squared(b));
                st.quadric[v].add(&q);
                st.quadric[next as usize].add(&q);
            }
        }
    }
    report.fixed = st.kind.iter().filter(|k| **k == Kind::Fixed).count();
    if valid {
        for v in 0..nv as u32 {
            st.push_best(v, None);
        }
        let mut left = nt;
        while let Some(e) = st.heap.pop() {
            if left <= opts.max_triangles {
                break;
            }
            if e.version != st.version[e.v as usize]
                || matches!(st.kind[e.v as usize], Kind::Dead | Kind::Fixed)
            {
                continue;
            }
            if let Some(removed) = st.try_collapse(e.v, e.u) {
                report.collapses += 1;
                left -= removed;
            } else {
                st.push_best(e.v, Some((e.cost, e.u)));
            }
        }
    }
    report.border_collapses = st.border_collapses_done;
    report.refused = st.refused;
    // The bound kept, measured on the carried samples.
    let mut carried_max = 0.0f64;
    for t in 0..nt {
        if st.alive[t] {
            let [a, b, c] = st.tris[t].map(|i| mesh.vertices[i as usize]);
            for &s in &st.carried[t] {
                let p = st.samples[s as usize];
                carried_max = carried_max.max(closest_point_on_triangle(p, a, b, c).distance(p));
            }
        }
    }
    report.carried_max = carried_max;
    let mut index = vec![u32::MAX; nv];
    let mut vertices = Vec::new();
    for v in 0..nv {
        if !st.faces[v].is_empty() {
            index[v] = vertices.len() as u32;
            vertices.push(mesh.vertices[v]);
        }
    }
    let triangles: Vec<[u32; 3]> =
        (0..nt).filter(|&t| st.alive[t]).map(|t| st.tris[t].map(|i| index[i as usize])).collect();
    report.triangles_after = triangles.len();
    (Mesh::new(vertices, triangles), report)
}

impl State<'_> {
    /// Where `v`'s corner sits in triangle `t`: (next, prev) around it.
    fn around(&self, t: u32, v: u32) -> (u32, u32) {
        let tri = self.tris[t as usize];
        let k = tri.iter().position(|&c| c == v).unwrap_or(0);
        (tri[(k + 1) % 3], tri[(k + 2) % 3])
    }

    /// A vertex's kind from its fan: each face (v, next, prev) is followed, across the
    /// edge v-next, by the face whose prev is that next.
    fn classify(&self, v: u32) -> Kind {
        let f = &self.faces[v as usize];
        if f.is_empty() {
            return Kind::Dead;
        }
        let np: Vec<(u32, u32)> = f.iter().map(|&t| self.around(t, v)).collect();
        for i in 0..np.len() {
            for j in i + 1..np.len() {
                if np[i].0 == np[j].0 || np[i].1 == np[j].1 {
                    return Kind::Fixed;
                }
            }
        }
        let starts: Vec<usize> = (0..np.len()).filter(|&i| !np.iter().any(|x| x.0 == np[i].1)).collect();
        if starts.len() > 1 {
            return Kind::Fixed;
        }
        let start = starts.first().copied().unwrap_or(0);
        let (mut at, mut seen) = (start, 1);
        while let Some(next) = np.iter().position(|x| x.1 == np[at].0) {
            if next == start {
                break;
            }
            at = next;
            seen += 1;
            if seen > np.len() {
                return Kind::Fixed;
            }
        }
        if seen != np.len() {
            return Kind::Fixed;
        }
        if starts.is_empty() { Kind::Interior } else { Kind::Border { prev: np[start].1, next: np[at].0 } }
    }

    /// The vertices sharing an edge with `v`, sorted.
    fn neighbours(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        for &t in &self.faces[v as usize] {
            out.extend(self.tris[t as usize].iter().copied().filter(|&c| c != v));
        }
        out.sort_unstable();
        out.dedup();
    }

    fn cost(&self, v: u32, u: u32) -> f64 {
        let mut q = self.quadric[v as usize];
        q.add(&self.quadric[u as usize]);
        q.eval(self.pos[u as usize]).max(0.0)
    }

    fn movable_onto(&self, u: u32) -> bool {
        matches!(self.kind[u as usize], Kind::Interior | Kind::Border { .. })
    }

    /// Queue `v`'s cheapest collapse that comes after `after` in (cost, target) order.
    fn push_best(&mut self, v: u32, after: Option<(f64, u32)>) {
        let mut cands = std::mem::take(&mut self.nv_scratch);
        match self.kind[v as usize] {
            Kind::Interior => self.neighbours(v, &mut cands),
            Kind::Border { prev, next } => {
                cands.clear();
                cands.extend([prev.min(next), prev.max(next)]);
            }
            Kind::Fixed | Kind::Dead => cands.clear(),
        }
        let mut best: Option<(f64, u32)> = None;
        for &u in &cands {
            if !self.movable_onto(u) {
                continue;
            }
            let c = (self.cost(v, u), u);
            let later =
                |a: (f64, u32), b: (f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)) == Ordering::Greater;
            if after.is_some_and(|a| !later(c, a)) {
                continue;
            }
            if best.is_none_or(|b| later(b, c)) {
                best = Some(c);
            }
        }
        self.nv_scratch = cands;
        if let Some((cost, u)) = best {
            self.heap.push(Entry { cost, v, u, version: self.version[v as usize] });
        }
    }

    /// Collapse `v` onto `u` when every rule allows it; the triangles removed.
    fn try_collapse(&mut self, v: u32, u: u32) -> Option<usize> {
        let (vi, ui) = (v as usize, u as usize);
        // Border collapses run along the border only; `seg` is the border edge that
        // replaces the two meeting at v, `key` where its samples are kept.
        let border = match (self.kind[vi], self.kind[ui]) {
            (Kind::Interior, Kind::Interior | Kind::Border { .. }) => None,
            (Kind::Border { prev, next }, Kind::Border { prev: up, next: un }) => {
                if u == next && up == v && un != prev {
                    Some((prev, u))
                } else if u == prev && un == v && up != next {
                    Some((u, next))
                } else {
                    return None;
                }
            }
            _ => return None,
        };
        let fv = std::mem::take(&mut self.faces[vi]);
        let ok = self.check(v, u, &fv, border);
        if !ok {
            self.faces[vi] = fv;
            return None;
        }
        // Apply.
        let removed: Vec<u32> = fv.iter().copied().filter(|&t| self.tris[t as usize].contains(&u)).collect();
        for &t in &removed {
            self.alive[t as usize] = false;
            self.carried[t as usize].clear();
            for c in self.tris[t as usize] {
                if c != v {
                    self.faces[c as usize].retain(|&x| x != t);
                }
            }
        }
        for &t in &fv {
            if self.alive[t as usize] {
                for c in self.tris[t as usize].iter_mut() {
                    if *c == v {
                        *c = u;
                    }
                }
                self.carried[t as usize].clear();
                self.faces[ui].push(t);
            }
        }
        for &(s, t) in &self.assign {
            self.carried[t as usize].push(s);
        }
        let qv = self.quadric[vi];
        self.quadric[ui].add(&qv);
        if let Some((key, _)) = border {
            let mut moved = std::mem::take(&mut self.border_carried[vi]);
            let list = &mut self.border_carried[key as usize];
            list.push(v);
            list.append(&mut moved);
            self.border_collapses_done += 1;
        }
        self.kind[vi] = Kind::Dead;
        self.version[vi] += 1;
        let mut around = std::mem::take(&mut self.nu_scratch);
        self.neighbours(u, &mut around);
        around.push(u);
        for &w in &around {
            self.kind[w as usize] = self.classify(w);
            self.version[w as usize] += 1;
        }
        for &w in &around {
            self.push_best(w, None);
        }
        self.nu_scratch = around;
        Some(removed.len())
    }

    /// Every rule for collapsing `v` (faces `fv`) onto `u`; fills `self.assign` with
    /// the face each sample goes to.
    fn check(&mut self, v: u32, u: u32, fv: &[u32], border: Option<(u32, u32)>) -> bool {
        let removed = fv.iter().filter(|&&t| self.tris[t as usize].contains(&u)).count();
        if removed != if border.is_some() { 1 } else { 2 } {
            self.refused.link += 1;
            return false;
        }
        // Link condition: u and v share exactly the opposite corners of the faces on uv.
        let mut opposite = [u32::MAX; 2];
        let mut k = 0;
        for &t in fv {
            let tri = self.tris[t as usize];
            if tri.contains(&u) {
                opposite[k] = tri.iter().copied().find(|&c| c != u && c != v).unwrap_or(u32::MAX);
                k += 1;
            }
        }
        let opposite = &opposite[..k];
        let (mut nv, mut nu) = (std::mem::take(&mut self.nv_scratch), std::mem::take(&mut self.nu_scratch));
        nv.clear();
        for &t in fv {
            nv.extend(self.tris[t as usize].iter().copied().filter(|&c| c != v));
        }
        nv.sort_unstable();
        nv.dedup();
        self.neighbours(u, &mut nu);
        let common = nv.iter().filter(|x| nu.binary_search(x).is_ok()).count();
        let link = common == opposite.len() && opposite.iter().all(|o| nu.binary_search(o).is_ok());
        self.nv_scratch = nv;
        self.nu_scratch = nu;
        if !link {
            self.refused.link += 1;
            return false;
        }
        let p = |i: u32| self.pos[i as usize];
        let mut worst_old = f64::INFINITY;
        for &t in fv {
            let [a, b, c] = self.tris[t as usize].map(p);
            worst_old = worst_old.min(triangle_quality(a, b, c));
        }
        let floor = self.opts.min_quality.min(worst_old);
        let mut moved: Vec<(u32, [DVec3; 3])> = Vec::with_capacity(fv.len());
        for &t in fv {
            let tri = self.tris[t as usize];
            if tri.contains(&u) {
                continue;
            }
            let others: Vec<u32> = tri.iter().copied().filter(|&c| c != v).collect();
            if others.iter().all(|o| opposite.contains(o)) {
                self.refused.link += 1;
                return false; // it would repeat a face (a tetrahedron's last collapse)
            }
            let old = tri.map(p);
            let new = tri.map(|c| if c == v { p(u) } else { p(c) });
            let (n0, n1) = (triangle_normal(old[0], old[1], old[2]), triangle_normal(new[0], new[1], new[2]));
            let (l0, l1) = (n0.length(), n1.length());
            if l1 <= 0.0 || n0.dot(n1) < self.cos_turn * l0 * l1 {
                self.refused.fold += 1;
                return false;
            }
            if triangle_quality(new[0], new[1], new[2]) < floor {
                self.refused.sliver += 1;
                return false;
            }
            moved.push((t, new));
        }
        if moved.is_empty() {
            return false;
        }
        let tol = self.opts.tolerance;
        if let Some((a, b)) = border {
            let (pa, pb) = (p(a), p(b));
            let on = |s: u32| closest_point_on_segment(p(s), pa, pb).distance(p(s)) <= tol;
            let key_list = &self.border_carried[a as usize];
            let v_list = &self.border_carried[v as usize];
            if !on(v) || !key_list.iter().all(|&s| on(s)) || !v_list.iter().all(|&s| on(s)) {
                self.refused.border += 1;
                return false;
            }
        }
        self.assign.clear();
        // The faces a sample may go to: the moved ones, and u's that stay as they are.
        let kept = moved.len();
        for &t in &self.faces[u as usize] {
            let tri = self.tris[t as usize];
            if !tri.contains(&v) {
                moved.push((t, tri.map(p)));
            }
        }
        let carried =
            std::iter::once(v).chain(fv.iter().flat_map(|&t| self.carried[t as usize].iter().copied()));
        for s in carried {
            let q = self.samples[s as usize];
            let mut best = (f64::INFINITY, u32::MAX);
            for (t, [a, b, c]) in &moved {
                let d = closest_point_on_triangle(q, *a, *b, *c).distance_squared(q);
                if d < best.0 {
                    best = (d, *t);
                }
            }
            if best.0.sqrt() > tol {
                self.refused.carried += 1;
                return false;
            }
            self.assign.push((s, best.1));
        }
        moved.truncate(kept);
        // Back: the new faces' centroids and the midpoints of their new edges (u to the
        // link) lie within the tolerance of the original triangles here (those whose
        // centroids the fan carries, and those around u and v). The faces' other
        // samples were checked when they were made, so by induction every vertex, edge
        // midpoint and centroid of the result is within the tolerance of the original.
        let nv = self.pos.len() as u32;
        let mut patch = std::mem::take(&mut self.patch);
        patch.clear();
        for &s in fv.iter().flat_map(|&t| self.carried[t as usize].iter()) {
            if s >= nv {
                patch.push(s - nv);
            } else {
                patch.extend_from_slice(&self.original_faces[s as usize]);
            }
        }
        patch.extend_from_slice(&self.original_faces[v as usize]);
        patch.extend_from_slice(&self.original_faces[u as usize]);
        patch.sort_unstable();
        patch.dedup();
        let tol2 = tol * tol;
        let near = |q: DVec3| {
            patch.iter().any(|&t| {
                let [a, b, c] = self.original[t as usize].map(p);
                closest_point_on_triangle(q, a, b, c).distance_squared(q) <= tol2
            })
        };
        let pu = p(u);
        let ok = moved.iter().all(|(t, [a, b, c])| {
            let o = self.tris[*t as usize].iter().position(|&x| x == v).unwrap_or(0);
            let next = [*a, *b, *c][(o + 1) % 3];
            near((*a + *b + *c) / 3.0) && near((pu + next) * 0.5)
        });
        self.patch = patch;
        if !ok {
            self.refused.back += 1;
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::{self, RidgeOptions};
    use crate::mesh::Adjacency;
    use crate::spatial::deviation;

    /// An n x n vertex grid over [0, n-1]², heights from `z`.
    fn grid(n: usize, z: impl Fn(usize, usize) -> f64) -> Mesh {
        let v = (0..n * n).map(|k| DVec3::new((k % n) as f64, (k / n) as f64, z(k % n, k / n))).collect();
        let mut t = Vec::new();
        let w = n as u32;
        for j in 0..w - 1 {
            for i in 0..w - 1 {
                let a = j * w + i;
                t.push([a, a + 1, a + w + 1]);
                t.push([a, a + w + 1, a + w]);
            }
        }
        Mesh::new(v, t)
    }

    /// The border loop's vertices (positions), sorted.
    fn border_points(m: &Mesh) -> Vec<[f64; 3]> {
        let adj = Adjacency::new(m);
        let mut out: Vec<[f64; 3]> = Vec::new();
        for (t, n) in adj.neighbours.iter().enumerate() {
            for e in 0..3 {
                if n[e] == crate::mesh::NO_NEIGHBOUR {
                    out.push(m.vertices[m.triangles[t][e] as usize].to_array());
                }
            }
        }
        out.sort_by(|a, b| a.partial_cmp(b).unwrap_or(Ordering::Equal));
        out
    }

    #[test]
    fn a_flat_grid_becomes_its_two_triangles() {
        let m = grid(21, |_, _| 3.0);
        let (s, r) = simplify(&m, &SimplifyOptions::new(0.01));
        assert_eq!((r.triangles_before, r.triangles_after, s.triangles.len()), (800, 2, 2));
        assert_eq!(r.collapses, 441 - 4);
        assert_eq!(r.border_collapses, 4 * 19);
        assert!(deviation(&m, &s).max() < 1e-12, "{:?}", deviation(&m, &s));
        assert!((s.area() - 400.0).abs() < 1e-9);
        assert!(s.normal(0).z > 0.999 && s.normal(1).z > 0.999);
        // Every vertex left is one of the grid's corners.
        let mut corners: Vec<[f64; 3]> = s.vertices.iter().map(|p| p.to_array()).collect();
        corners.sort_by(|a, b| a.partial_cmp(b).unwrap_or(Ordering::Equal));
        assert_eq!(corners, vec![[0.0, 0.0, 3.0], [0.0, 20.0, 3.0], [20.0, 0.0, 3.0], [20.0, 20.0, 3.0]]);
    }

    #[test]
    fn a_ragged_border_is_kept_exactly() {
        // Flat inside, the border vertices up and down by 0.5 in turn: none may move.
        let n = 15;
        let m = grid(n, |i, j| {
            let on_border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
            if on_border { if (i + j) % 2 == 0 { 0.5 } else { -0.5 } } else { 0.0 }
        });
        let (s, r) = simplify(&m, &SimplifyOptions::new(0.05));
        assert_eq!(r.border_collapses, 0);
        assert_eq!(border_points(&s), border_points(&m));
        assert_eq!(Adjacency::new(&s).border_edges, 4 * (n - 1));
        assert!(s.triangles.len() < m.triangles.len() / 2, "{}", s.triangles.len());
        let d = deviation(&m, &s);
        assert!(d.forward <= 0.05 && r.carried_max <= 0.05, "{d:?} {r:?}");
    }

    #[test]
    fn noise_stays_within_the_tolerance() {
        let mut state = 7u64;
        let noise: Vec<f64> = (0..40 * 40).map(|_| demo::next(&mut state) * 0.3).collect();
        let m = grid(40, |i, j| noise[j * 40 + i] + 0.05 * i as f64);
        for tol in [0.05, 0.1, 0.2] {
            let (s, r) = simplify(&m, &SimplifyOptions::new(tol));
            let d = deviation(&m, &s);
            assert!(d.forward <= tol + 1e-12 && r.carried_max <= tol, "{tol}: {d:?} {r:?}");
            assert!(s.triangles.len() < m.triangles.len(), "{tol}");
            assert_eq!(Adjacency::new(&s).non_manifold_edges, 0);
            // Nothing folded over: every triangle still faces up.
            assert!((0..s.triangles.len()).all(|t| s.normal(t).z > 0.0));
            assert!(
                (0..s.triangles.len()).all(|t| {
                    let [a, b, c] = s.corners(t);
                    triangle_quality(a, b, c) >= SimplifyOptions::DEFAULT_MIN_QUALITY
                }),
                "{tol}: a sliver"
            );
        }
    }

    #[test]
    fn a_knife_edge_ridge_keeps_its_crest() {
        let m = demo::ridge(&RidgeOptions::default());
        let (s, r) = simplify(&m, &SimplifyOptions::new(0.01));
        // Two plains and two flanks, each a rectangle once simplified (up to slivers
        // the quality bound refuses).
        assert!(s.triangles.len() <= 24, "{r:?}");
        assert!(deviation(&m, &s).max() < 1e-12, "{:?}", deviation(&m, &s));
        let top = s.vertices.iter().filter(|p| p.z == 20.0).count();
        assert!(top >= 2, "the crest's ends stay");
        assert!((s.area() - m.area()).abs() < 1e-9 * m.area());
    }

    /// An icosphere of radius 10, `k` times subdivided (faces out): holes' test sphere.
    fn sphere(k: u32) -> Mesh {
        let mut m = crate::mesh::holes::tests::icosphere(k);
        for v in &mut m.vertices {
            *v *= 10.0;
        }
        m
    }

    #[test]
    fn a_sphere_stays_closed_and_keeps_its_volume() {
        let m = sphere(4);
        assert!(m.signed_volume() > 0.0);
        let tol = 0.05;
        let (s, r) = simplify(&m, &SimplifyOptions::new(tol));
        let adj = Adjacency::new(&s);
        assert_eq!((adj.border_edges, adj.non_manifold_edges), (0, 0));
        assert!(s.triangles.len() * 2 < m.triangles.len(), "{r:?}");
        // Every point moved inward by at most the tolerance (the vertices stay on the
        // sphere, the chords only cut deeper): the volume lost is at most area x tol.
        let lost = m.signed_volume() - s.signed_volume();
        assert!(lost >= 0.0 && lost <= m.area() * tol, "{lost} of {}", m.signed_volume());
        let d = deviation(&m, &s);
        assert!(d.forward <= tol, "{d:?}");
        // Euler: a closed genus-0 surface.
        assert_eq!(
            s.vertices.len() as i64 - (3 * s.triangles.len() / 2) as i64 + s.triangles.len() as i64,
            2
        );
    }

    #[test]
    fn the_same_surface_gives_the_same_bytes() {
        let mut state = 3u64;
        let noise: Vec<f64> = (0..30 * 30).map(|_| demo::next(&mut state) * 0.2).collect();
        let m = grid(30, |i, j| noise[j * 30 + i]);
        let a = simplify(&m, &SimplifyOptions::new(0.1));
        let b = simplify(&m, &SimplifyOptions::new(0.1));
        assert_eq!(a, b);
        // Zero tolerance: only exactly flat places go (none here but the corners).
        let (z, _) = simplify(&m, &SimplifyOptions::new(0.0));
        assert!(deviation(&m, &z).forward < 1e-12);
    }

    #[test]
    fn a_triangle_budget_stops_the_cheapest_first_collapses() {
        let mut state = 11u64;
        let noise: Vec<f64> = (0..30 * 30).map(|_| demo::next(&mut state) * 0.2).collect();
        let m = grid(30, |i, j| noise[j * 30 + i] + 0.1 * i as f64);
        let tol = 0.3;
        let (free, _) = simplify(&m, &SimplifyOptions::new(tol));
        let mut opts = SimplifyOptions::new(tol);
        opts.max_triangles = 800;
        let (capped, r) = simplify(&m, &opts);
        assert!(free.triangles.len() < 800, "{}", free.triangles.len());
        // Each collapse removes one or two triangles: the count lands on the budget or one under.
        assert!((799..=800).contains(&capped.triangles.len()), "{}", capped.triangles.len());
        assert_eq!(r.triangles_after, capped.triangles.len());
        let (d_capped, d_free) = (deviation(&m, &capped).max(), deviation(&m, &free).max());
        assert!(d_capped <= d_free && d_free <= tol + 1e-12, "{d_capped} {d_free}");
    }

    #[test]
    fn a_tetrahedron_and_a_triangle_stay_as_they_are() {
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let tet = Mesh::new(v.clone(), vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]);
        let (s, _) = simplify(&tet, &SimplifyOptions::new(10.0));
        assert_eq!(s.triangles.len(), 4);
        let tri = Mesh::new(v, vec![[0, 1, 2]]);
        assert_eq!(simplify(&tri, &SimplifyOptions::new(10.0)).0.triangles.len(), 1);
    }
}
