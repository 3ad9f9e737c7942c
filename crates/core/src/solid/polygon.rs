//! Coplanar regions of the surface (issue 6, the first lever on the brush count):
//! neighbouring triangles that lie within a tolerance of one plane grow, greedily and
//! in triangle order, into convex polygons that [`super::merge`] makes one brush each.
//!
//! A region stays a disc whose boundary, seen along its fitted normal, turns left at
//! every corner; a boundary vertex where it goes straight on (within
//! [`SIN_STRAIGHT`], and within the tolerance of the line through its neighbours) is
//! no corner: the edges on either side become one side of the polygon, one border
//! plane (a *run*, see [`super::merge`]). The corners are capped so a brush keeps
//! within map2dif's 64 planes and 32-point windings ([`GrowOptions::max_sides`]).

use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};

/// A boundary vertex whose turn has a sine (in the fitted plane) under this is no
/// corner: the boundary goes straight on there.
pub(crate) const SIN_STRAIGHT: f64 = 0.01;

/// A triangle joins a region only when its normal is this close (cosine) to the
/// region's: within the tolerance a small triangle may be steep or even flipped.
const MIN_COS: f64 = 0.5;

/// How regions grow.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GrowOptions {
    /// Largest distance of a region's vertex from its fitted plane (map units).
    pub tolerance: f64,
    /// Most corners (sides) of a polygon.
    pub max_sides: usize,
    /// Most triangles of a region (keeps each step's checks short).
    pub max_triangles: usize,
}

impl GrowOptions {
    /// Corners of a polygon at most: its brush has this many border planes plus its
    /// face and its containing plane, well inside map2dif's 63 planes, and its face
    /// and containing face this many corners, inside map2dif's 32.
    pub const MAX_SIDES: usize = 24;
    /// Triangles of a region at most.
    pub const MAX_TRIANGLES: usize = 256;
}

/// A convex polygon of coplanar triangles.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Region {
    /// Its triangles, sorted.
    pub triangles: Vec<u32>,
    /// Its boundary's vertices, counter-clockwise seen from the front.
    pub boundary: Vec<u32>,
    /// Per boundary edge (from `boundary[i]` to `boundary[i + 1]`): the region's
    /// triangle on it and that triangle's edge index.
    pub edges: Vec<(u32, u8)>,
    /// Per boundary vertex: the boundary goes straight on there (no corner).
    pub straight: Vec<bool>,
    /// Fitted plane: `normal . x = dist`, half-way between its farthest vertices.
    pub normal: DVec3,
    /// See `normal`.
    pub dist: f64,
    /// Largest distance of a vertex of the region from the plane.
    pub deviation: f64,
}

impl Region {
    /// Indices into `boundary` of the corners.
    pub fn corners(&self) -> Vec<usize> {
        (0..self.boundary.len()).filter(|&i| !self.straight[i]).collect()
    }
}

/// Grow regions over the triangles marked `eligible` (in triangle order, each seed
/// the lowest triangle left) and return those of two or more triangles.
pub(crate) fn grow(mesh: &Mesh, adj: &Adjacency, eligible: &[bool], opts: &GrowOptions) -> Vec<Region> {
    let n = mesh.triangles.len();
    let areas: Vec<DVec3> = (0..n)
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (b - a).cross(c - a) * 0.5
        })
        .collect();
    let mut taken = vec![false; n];
    let mut out = Vec::new();
    let ctx = Context { mesh, adj, eligible, areas: &areas, opts };
    for seed in 0..n {
        if taken[seed] || !eligible[seed] || areas[seed].length_squared() <= 0.0 {
            continue;
        }
        let mut g = Growing::new(mesh, seed as u32, &areas);
        taken[seed] = true;
        let mut quiet = 0;
        let mut i = 0;
        while quiet < g.boundary.len() && g.triangles.len() < opts.max_triangles {
            let at = i % g.boundary.len();
            match g.grown(&ctx, &taken, at) {
                Some(bigger) => {
                    for &t in &bigger.triangles[g.triangles.len()..] {
                        taken[t as usize] = true;
                    }
                    g = bigger;
                    quiet = 0;
                }
                None => {
                    quiet += 1;
                    i = at + 1;
                }
            }
        }
        if g.triangles.len() < 2 {
            continue;
        }
        if let Some(r) = g.finish(mesh, opts.tolerance) {
            out.push(r);
        }
    }
    out
}

/// What growing looks at.
struct Context<'a> {
    mesh: &'a Mesh,
    adj: &'a Adjacency,
    eligible: &'a [bool],
    areas: &'a [DVec3],
    opts: &'a GrowOptions,
}

/// A region while it grows.
#[derive(Clone)]
struct Growing {
    triangles: Vec<u32>,
    vertices: Vec<u32>,
    boundary: Vec<u32>,
    edges: Vec<(u32, u8)>,
    area: DVec3,
    weighted: DVec3,
    weight: f64,
}

impl Growing {
    fn new(mesh: &Mesh, seed: u32, areas: &[DVec3]) -> Growing {
        let tri = mesh.triangles[seed as usize];
        let [a, b, c] = mesh.corners(seed as usize);
        let w = areas[seed as usize].length();
        Growing {
            triangles: vec![seed],
            vertices: tri.to_vec(),
            boundary: tri.to_vec(),
            edges: vec![(seed, 0), (seed, 1), (seed, 2)],
            area: areas[seed as usize],
            weighted: (a + b + c) / 3.0 * w,
            weight: w,
        }
    }

    /// The region with the triangle across boundary edge `i`, or with it and the
    /// triangle across one of its own new edges (filling the notch it would leave: on
    /// a grid a region widens a row this way); `None` when neither stays a flat
    /// convex polygon.
    fn grown(&self, ctx: &Context, taken: &[bool], i: usize) -> Option<Growing> {
        let one = self.with(ctx, taken, i)?;
        if one.sound(ctx) {
            return Some(one);
        }
        let t = *one.triangles.last()?;
        (0..one.edges.len())
            .filter(|&j| one.edges[j].0 == t)
            .filter_map(|j| one.with(ctx, taken, j))
            .find(|two| two.sound(ctx))
    }

    /// The region with the triangle across boundary edge `i` added (a disc still),
    /// unchecked for flatness and convexity.
    fn with(&self, ctx: &Context, taken: &[bool], i: usize) -> Option<Growing> {
        let (r, e) = self.edges[i];
        let t = ctx.adj.neighbours[r as usize][e as usize];
        if t == NO_NEIGHBOUR || taken[t as usize] || !ctx.eligible[t as usize] || self.triangles.contains(&t)
        {
            return None;
        }
        let tri = ctx.mesh.triangles[t as usize];
        let len = self.boundary.len();
        let (a, b) = (self.boundary[i], self.boundary[(i + 1) % len]);
        // The triangle goes b -> a -> c.
        let k = (0..3).find(|&k| tri[k] == b && tri[(k + 1) % 3] == a)?;
        let c = tri[(k + 2) % 3];
        let edge_ac = (t, ((k + 1) % 3) as u8); // a -> c
        let edge_cb = (t, ((k + 2) % 3) as u8); // c -> b
        let area = self.area + ctx.areas[t as usize];
        let normal = area.normalize_or_zero();
        if normal == DVec3::ZERO || ctx.areas[t as usize].normalize_or_zero().dot(normal) < MIN_COS {
            return None;
        }
        let (prev, next) = ((i + len - 1) % len, (i + 2) % len);
        let mut g = self.clone();
        let new_vertex = !self.vertices.contains(&c);
        if new_vertex {
            g.boundary.insert(i + 1, c);
            g.edges[i] = edge_ac;
            g.edges.insert(i + 1, edge_cb);
            g.vertices.push(c);
        } else if self.boundary[prev] == c && self.boundary[next] != c {
            // Fills the notch at a: edges c -> a -> b become c -> b.
            g.boundary.remove(i);
            g.edges.remove(i);
            let j = (i + len - 1) % len;
            let j = if j >= g.edges.len() { g.edges.len() - 1 } else { j };
            g.edges[j] = edge_cb;
        } else if self.boundary[next] == c && self.boundary[prev] != c {
            // Fills the notch at b: edges a -> b -> c become a -> c.
            let ib = (i + 1) % len;
            g.boundary.remove(ib);
            g.edges.remove(ib);
            let i2 = if ib < i { i - 1 } else { i };
            g.edges[i2] = edge_ac;
        } else {
            return None;
        }
        let w = ctx.areas[t as usize].length();
        let [pa, pb, pc] = ctx.mesh.corners(t as usize);
        g.weighted += (pa + pb + pc) / 3.0 * w;
        g.weight += w;
        g.area = area;
        g.triangles.push(t);
        Some(g)
    }

    /// Flat within the tolerance (plane through the area-weighted centroid), convex,
    /// with at most the sides allowed.
    fn sound(&self, ctx: &Context) -> bool {
        let normal = self.area.normalize_or_zero();
        let centre = self.weighted / self.weight;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in &self.vertices {
            let d = normal.dot(ctx.mesh.vertices[v as usize] - centre);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        hi - lo <= 2.0 * ctx.opts.tolerance
            && classify(ctx.mesh, &self.boundary, normal, ctx.opts.tolerance)
                .is_some_and(|s| corner_count(&s) <= ctx.opts.max_sides)
    }

    /// The region with its final plane; `None` when seen along that plane's normal it
    /// is not convex after all.
    fn finish(mut self, mesh: &Mesh, tolerance: f64) -> Option<Region> {
        let normal = self.area.normalize();
        let centre = self.weighted / self.weight;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in &self.vertices {
            let d = normal.dot(mesh.vertices[v as usize] - centre);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        let mid = 0.5 * (lo + hi);
        let straight = classify(mesh, &self.boundary, normal, tolerance)?;
        self.triangles.sort_unstable();
        Some(Region {
            triangles: self.triangles,
            boundary: self.boundary,
            edges: self.edges,
            straight,
            normal,
            dist: normal.dot(centre) + mid,
            deviation: 0.5 * (hi - lo),
        })
    }
}

/// Per boundary vertex whether the boundary goes straight on there; `None` when it
/// turns right anywhere (not convex), or goes straight by more than `straight_off`
/// off the line through its neighbours, or turns less or more than once round.
pub(crate) fn classify(mesh: &Mesh, boundary: &[u32], normal: DVec3, straight_off: f64) -> Option<Vec<bool>> {
    let len = boundary.len();
    let p = |i: usize| mesh.vertices[boundary[i % len] as usize];
    let mut out = Vec::with_capacity(len);
    let mut turning = 0.0;
    for i in 0..len {
        let (a, b, c) = (p(i + len - 1), p(i), p(i + 1));
        let (u, w) = (b - a, c - b);
        let (lu, lw) = (u.length(), w.length());
        if lu <= 0.0 || lw <= 0.0 {
            return None;
        }
        let sin = u.cross(w).dot(normal) / (lu * lw);
        let cos = u.dot(w) / (lu * lw);
        if sin.abs() <= SIN_STRAIGHT && cos > 0.0 {
            // Straight on: b must lie near the line a-c.
            let ac = c - a;
            let off = (b - a).cross(ac).length() / ac.length().max(1e-300);
            if off > straight_off {
                return None;
            }
            out.push(true);
        } else if sin > 0.0 {
            out.push(false);
        } else {
            return None;
        }
        turning += sin.atan2(cos);
    }
    ((turning - std::f64::consts::TAU).abs() < 0.5).then_some(out)
}

fn corner_count(straight: &[bool]) -> usize {
    straight.iter().filter(|s| !**s).count()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `n` x `n` vertices 64 apart at height `z(i, j)`, two triangles a square.
    pub(crate) fn grid(n: u32, z: impl Fn(u32, u32) -> f64) -> Mesh {
        let mut v = Vec::new();
        for j in 0..n {
            for i in 0..n {
                v.push(DVec3::new(i as f64 * 64.0, j as f64 * 64.0, z(i, j)));
            }
        }
        let mut t = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let k = j * n + i;
                t.push([k, k + 1, k + n + 1]);
                t.push([k, k + n + 1, k + n]);
            }
        }
        Mesh::new(v, t)
    }

    fn opts(tolerance: f64) -> GrowOptions {
        GrowOptions {
            tolerance,
            max_sides: GrowOptions::MAX_SIDES,
            max_triangles: GrowOptions::MAX_TRIANGLES,
        }
    }

    #[test]
    fn a_flat_grid_grows_into_convex_strips() {
        let m = grid(5, |_, _| 0.0);
        let adj = Adjacency::new(&m);
        let regions = grow(&m, &adj, &vec![true; m.triangles.len()], &opts(0.5));
        let covered: usize = regions.iter().map(|r| r.triangles.len()).sum();
        assert_eq!(covered, 32, "every triangle of a flat grid is in a region");
        assert!(regions.len() <= 4, "{} regions", regions.len());
        for r in &regions {
            assert!(r.corners().len() >= 3 && r.corners().len() <= 4, "{:?}", r.corners());
            assert!((r.normal - DVec3::Z).length() < 1e-12);
            assert_eq!(r.deviation, 0.0);
            assert!(classify(&m, &r.boundary, r.normal, 1e-9).is_some());
        }
    }

    #[test]
    fn a_curved_surface_within_a_tight_tolerance_stays_in_triangles() {
        // A saddle, z = x y / 400: no four corners of it are coplanar (a bowl of
        // x^2 + y^2 would be: its squares are planar).
        let m = grid(6, |i, j| {
            let (x, y) = (i as f64 * 64.0 - 160.0, j as f64 * 64.0 - 160.0);
            x * y / 400.0
        });
        let adj = Adjacency::new(&m);
        let regions = grow(&m, &adj, &vec![true; m.triangles.len()], &opts(0.01));
        let covered: usize = regions.iter().map(|r| r.triangles.len()).sum();
        assert!(covered <= m.triangles.len() / 5, "{covered} of {} triangles merged", m.triangles.len());
        for r in &regions {
            assert!(r.deviation <= 0.01 + 1e-12);
        }
    }

    #[test]
    fn ineligible_triangles_stay_out_and_sides_are_capped() {
        let m = grid(5, |_, _| 0.0);
        let adj = Adjacency::new(&m);
        let mut eligible = vec![true; m.triangles.len()];
        eligible[5] = false;
        let o = GrowOptions { max_sides: 3, ..opts(0.5) };
        let regions = grow(&m, &adj, &eligible, &o);
        for r in &regions {
            assert!(!r.triangles.contains(&5));
            assert!(r.corners().len() <= 3);
        }
    }
}
