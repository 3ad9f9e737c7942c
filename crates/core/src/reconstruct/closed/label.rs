//! Inside/outside labels for the Delaunay tetrahedra: the power crust's labelling
//! (Amenta, Choi and Kolluri 2001) run on every Delaunay ball.
//!
//! Each finite tetrahedron's circumscribed ball is a Voronoi vertex's ball. Two
//! balls that meet deeply (at a small angle) lie on the same side of a well-sampled
//! surface; two that meet shallowly (nearly touching from either side of a surface
//! triangle) lie on opposite sides; the two poles of a sample (the farthest Voronoi
//! vertices of its cell, one each way) lie on opposite sides. Starting from the
//! infinite tetrahedra (outside), the most confident unlabelled ball is labelled
//! first, and its label spreads with those confidences (a greedy, deterministic
//! flood in the order of a priority queue).

use crate::geom::DVec3;
use crate::reconstruct::delaunay3::Tetrahedralization;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const INF: u32 = Tetrahedralization::INFINITE;

/// A tetrahedron's label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Not decided yet.
    Unknown,
    /// Inside the solid.
    In,
    /// Outside (the infinite tetrahedra and everything labelled with them).
    Out,
}

/// Circumscribed balls of the finite tetrahedra (centre, radius); the infinite ones
/// get a radius of infinity.
pub struct Balls {
    pub centre: Vec<DVec3>,
    pub radius: Vec<f64>,
}

impl Balls {
    pub fn new(dt: &Tetrahedralization) -> Balls {
        let n = dt.tets().len();
        let mut centre = vec![DVec3::ZERO; n];
        let mut radius = vec![f64::INFINITY; n];
        let p = dt.points();
        for t in 0..n {
            if dt.is_finite(t) {
                let c = dt.circumcenter(t);
                let r = c.distance(p[dt.tets()[t][0] as usize]);
                if c.is_finite() && r.is_finite() {
                    centre[t] = c;
                    radius[t] = r;
                }
            }
        }
        Balls { centre, radius }
    }
}

/// Cosine of the angle at which the balls of `t` and its neighbour across face `f`
/// meet: 1 for the same ball, -1 for balls that touch from either side. Both pass
/// through the face's circumcircle, so with the face's plane (normal n, circle
/// centre m, radius rho) and the balls' signed heights h = (c - m) . n,
/// cos = (rho^2 + h1 h2) / (r1 r2), which stays accurate for flat tetrahedra. For an
/// infinite neighbour (the half-space beyond a hull facet) it is the signed distance
/// of t's centre beyond the facet over t's radius.
fn meeting(dt: &Tetrahedralization, balls: &Balls, t: usize, f: usize) -> f64 {
    let p = dt.points();
    let [a, b, c] = dt.face(t, f).map(|i| if i == INF { DVec3::ZERO } else { p[i as usize] });
    let nb = dt.neighbours()[t][f] as usize;
    // Face normal pointing out of t.
    let n = (b - a).cross(c - a);
    let len = n.length();
    if len.is_nan() || len <= 0.0 || !balls.radius[t].is_finite() {
        return 0.0;
    }
    let n = n / len;
    let (ct, rt) = (balls.centre[t], balls.radius[t]);
    if !balls.radius[nb].is_finite() {
        return ((ct - a).dot(n) / rt).clamp(-1.0, 1.0);
    }
    let (cn, rn) = (balls.centre[nb], balls.radius[nb]);
    // Circumcentre of the face: the foot of t's centre on the face's plane.
    let ht = (ct - a).dot(n);
    let m = ct - n * ht;
    let hn = (cn - m).dot(n);
    let rho2 = (rt * rt - ht * ht).max(0.0);
    ((rho2 + ht * hn) / (rt * rn)).clamp(-1.0, 1.0)
}

/// Pole pairs: for each sample, its two poles (tetrahedra) and the confidence that
/// they lie on opposite sides. The outer pole of a hull sample is its hull
/// tetrahedron (outside by definition). A sample whose Voronoi cell is not long and
/// thin (a pole nearer than its nearest neighbour: a sample inside a volume, such as
/// the inner points of a filled grid) says nothing about sides and is skipped.
fn pole_pairs(
    dt: &Tetrahedralization,
    balls: &Balls,
    star: &(Vec<u32>, Vec<u32>),
    spacing: &[f64],
) -> Vec<(u32, u32, f32)> {
    let p = dt.points();
    let (offsets, tets) = star;
    let mut pairs = Vec::new();
    for v in 0..p.len() {
        let around = &tets[offsets[v] as usize..offsets[v + 1] as usize];
        if around.is_empty() {
            continue;
        }
        let s = p[v];
        // Outer pole: a hull tetrahedron (direction: the mean outward hull normal),
        // else the farthest finite centre.
        let mut hull_dir = DVec3::ZERO;
        let mut hull_tet = None;
        for &t in around {
            let tv = dt.tets()[t as usize];
            if let Some(i) = tv.iter().position(|&x| x == INF) {
                let [a, b, c] = dt.face(t as usize, i).map(|k| p[k as usize]);
                // The face opposite the infinite corner faces into the hull.
                hull_dir -= (b - a).cross(c - a).normalize_or_zero();
                hull_tet = Some(t);
            }
        }
        let (outer, dir) = match hull_tet {
            Some(t) => (t, hull_dir),
            None => {
                let Some(&t) = around.iter().max_by(|&&x, &&y| {
                    let dx = balls.centre[x as usize].distance_squared(s);
                    let dy = balls.centre[y as usize].distance_squared(s);
                    dx.total_cmp(&dy).then(y.cmp(&x))
                }) else {
                    continue;
                };
                (t, balls.centre[t as usize] - s)
            }
        };
        if dir.length_squared() == 0.0 {
            continue;
        }
        // Inner pole: the farthest centre on the other side.
        let mut best: Option<(f64, u32)> = None;
        for &t in around {
            if !balls.radius[t as usize].is_finite() {
                continue;
            }
            let d = balls.centre[t as usize] - s;
            if d.dot(dir) >= 0.0 {
                continue;
            }
            let l = d.length_squared();
            if best.is_none_or(|(bl, bt)| l > bl || (l == bl && t < bt)) {
                best = Some((l, t));
            }
        }
        if let Some((l, inner)) = best {
            let near = spacing[v];
            let outer_far = hull_tet.is_some() || balls.centre[outer as usize].distance(s) >= near;
            let inner_far = l.sqrt() >= if hull_tet.is_some() { 0.5 * near } else { near };
            if !(outer_far && inner_far) {
                continue;
            }
            let d = balls.centre[inner as usize] - s;
            let w = -(d.normalize_or_zero().dot(dir.normalize_or_zero()));
            if w > 0.0 {
                pairs.push((outer, inner, w as f32));
            }
        }
    }
    pairs
}

/// Labels and the confidence each was decided with.
pub struct Labels {
    pub side: Vec<Side>,
    pub confidence: Vec<f32>,
}

/// Label every tetrahedron in or out.
/// `spacing`: each sample's nearest-neighbour distance.
pub fn label(dt: &Tetrahedralization, balls: &Balls, star: &(Vec<u32>, Vec<u32>), spacing: &[f64]) -> Labels {
    let n = dt.tets().len();
    let pairs = pole_pairs(dt, balls, star, spacing);
    // Opposite-side partners per tetrahedron (CSR).
    let mut start = vec![0u32; n + 1];
    for &(a, b, _) in &pairs {
        start[a as usize + 1] += 1;
        start[b as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut partner = vec![(0u32, 0f32); start[n] as usize];
    for &(a, b, w) in &pairs {
        partner[fill[a as usize] as usize] = (b, w);
        fill[a as usize] += 1;
        partner[fill[b as usize] as usize] = (a, w);
        fill[b as usize] += 1;
    }
    let mut flood = Flood {
        dt,
        balls,
        start: &start,
        partner: &partner,
        side: vec![Side::Unknown; n],
        confidence: vec![0f32; n],
        w_in: vec![0f32; n],
        w_out: vec![0f32; n],
        heap: BinaryHeap::new(),
    };
    for t in 0..n {
        if !dt.is_finite(t) {
            flood.decide(t, Side::Out, 1.0);
        }
    }
    while let Some((k, Reverse(t))) = flood.heap.pop() {
        let t = t as usize;
        if flood.side[t] != Side::Unknown {
            continue;
        }
        let (wi, wo) = (flood.w_in[t], flood.w_out[t]);
        if k != key(wi.max(wo)) {
            continue; // stale entry
        }
        let s = if wi > wo { Side::In } else { Side::Out };
        flood.decide(t, s, wi.max(wo));
    }
    let Flood { mut side, confidence, .. } = flood;
    for s in &mut side {
        if *s == Side::Unknown {
            *s = Side::Out;
        }
    }
    Labels { side, confidence }
}

/// Confidences in [0, 1] as ordered integers (positive floats order as their bits).
fn key(w: f32) -> u32 {
    w.max(0.0).to_bits()
}

/// The greedy flood's state.
struct Flood<'a> {
    dt: &'a Tetrahedralization,
    balls: &'a Balls,
    start: &'a [u32],
    partner: &'a [(u32, f32)],
    side: Vec<Side>,
    confidence: Vec<f32>,
    w_in: Vec<f32>,
    w_out: Vec<f32>,
    heap: BinaryHeap<(u32, Reverse<u32>)>,
}

impl Flood<'_> {
    /// Evidence `w` that `t` is inside (or outside).
    fn evidence(&mut self, t: u32, inside: bool, w: f32) {
        let t = t as usize;
        if self.side[t] != Side::Unknown || w.is_nan() || w <= 0.0 {
            return;
        }
        let slot = if inside { &mut self.w_in[t] } else { &mut self.w_out[t] };
        if w > *slot {
            *slot = w;
            self.heap.push((key(self.w_in[t].max(self.w_out[t])), Reverse(t as u32)));
        }
    }

    /// Label `t` and pass the evidence on to its neighbours and pole partners.
    fn decide(&mut self, t: usize, s: Side, c: f32) {
        let dt = self.dt;
        self.side[t] = s;
        self.confidence[t] = c;
        let inside = s == Side::In;
        for f in 0..4 {
            let nb = dt.neighbours()[t][f];
            if self.side[nb as usize] != Side::Unknown {
                continue;
            }
            let cos = if dt.is_finite(t) {
                meeting(dt, self.balls, t, f)
            } else if dt.is_finite(nb as usize) {
                // From the outside half-space: only "same side" (the power crust's
                // outer poles at infinity); the opposite side comes from pole pairs.
                let back = (0..4).find(|&k| dt.neighbours()[nb as usize][k] == t as u32).unwrap_or(0);
                meeting(dt, self.balls, nb as usize, back).max(0.0)
            } else {
                0.0
            };
            if cos >= 0.0 {
                self.evidence(nb, inside, cos as f32);
            } else {
                self.evidence(nb, !inside, (-cos) as f32);
            }
        }
        for k in self.start[t] as usize..self.start[t + 1] as usize {
            let (o, w) = self.partner[k];
            self.evidence(o, !inside, w);
        }
    }
}
