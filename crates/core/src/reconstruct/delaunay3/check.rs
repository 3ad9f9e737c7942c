//! [`Tetrahedralization::sanity_check`]: every invariant, checked exactly.

use super::Tetrahedralization;
use super::insert::{FACES, Geometry, INF, NONE};
use super::predicates::{P, collinear, orient};

/// At most this many problems are listed (the count is always right).
const LIST: usize = 20;

pub fn check(dt: &Tetrahedralization) -> Vec<String> {
    let mut problems = Vec::new();
    let mut more = 0usize;
    let mut say = |s: String| {
        if problems.len() < LIST {
            problems.push(s);
        } else {
            more += 1;
        }
    };
    let pts: Vec<P> = dt.points.iter().map(|p| p.to_array()).collect();
    let ids: Vec<u32> = (0..pts.len() as u32).collect();
    let g = Geometry { pts: &pts, ids: &ids };
    let nt = dt.tets.len();
    let mut used = vec![false; pts.len()];
    if dt.neighbours.len() != nt {
        say(format!("{} tetrahedra but {} neighbour rows", nt, dt.neighbours.len()));
        return problems;
    }
    for (t, v) in dt.tets.iter().enumerate() {
        let infinite = v.iter().filter(|&&x| x == INF).count();
        if infinite > 1 || (0..4).any(|i| (i + 1..4).any(|j| v[i] == v[j])) {
            say(format!("tetrahedron {t} repeats a corner: {v:?}"));
            continue;
        }
        if v.iter().any(|&x| x != INF && x as usize >= pts.len()) {
            say(format!("tetrahedron {t} names a missing point: {v:?}"));
            continue;
        }
        for &x in v {
            if x != INF {
                used[x as usize] = true;
            }
        }
        if let Some(i) = v.iter().position(|&x| x == INF) {
            let f = FACES[i].map(|k| &pts[v[k] as usize]);
            if collinear(f[0], f[1], f[2]) {
                say(format!("hull tetrahedron {t} {v:?} has a degenerate (collinear) facet"));
            }
        }
        if infinite == 0 {
            let o =
                orient(&pts[v[0] as usize], &pts[v[1] as usize], &pts[v[2] as usize], &pts[v[3] as usize]);
            if o <= 0 {
                say(format!("tetrahedron {t} {v:?} is {}", if o == 0 { "flat" } else { "inverted" }));
            }
        }
        for f in 0..4 {
            let n = dt.neighbours[t][f];
            if n == NONE || n as usize >= nt {
                say(format!("tetrahedron {t} has no neighbour across face {f}"));
                continue;
            }
            let w = dt.tets[n as usize];
            let Some(back) = (0..4).find(|&k| dt.neighbours[n as usize][k] == t as u32) else {
                say(format!("tetrahedron {t} faces {n} across face {f}, but {n} does not face it"));
                continue;
            };
            let mut mine: Vec<u32> = FACES[f].iter().map(|&k| v[k]).collect();
            let mut theirs: Vec<u32> = FACES[back].iter().map(|&k| w[k]).collect();
            // Shared faces run in opposite directions.
            let same_cycle = (0..3).any(|r| (0..3).all(|k| mine[k] == theirs[(3 + r - k) % 3]));
            mine.sort_unstable();
            theirs.sort_unstable();
            if mine != theirs {
                say(format!("tetrahedra {t} and {n} are neighbours but share no face"));
                continue;
            }
            if !same_cycle {
                say(format!("tetrahedra {t} and {n} run their shared face the same way"));
            }
            // Locally Delaunay (perturbed): the far corner is not in conflict. The
            // hull is convex, exactly: no corner beyond a hull facet's plane.
            let far = w[back];
            let hull_corner = v.iter().position(|&x| x == INF).filter(|_| far != INF);
            if let Some(i) = hull_corner {
                let mut q = [&pts[far as usize]; 4];
                for k in 0..4 {
                    if k != i {
                        q[k] = &pts[v[k] as usize];
                    }
                }
                if orient(q[0], q[1], q[2], q[3]) > 0 {
                    say(format!("the hull is not convex at hull tetrahedron {t}: point {far} is beyond it"));
                }
            }
            if far != INF && g.conflict(*v, far) {
                say(format!("face {f} of tetrahedron {t} {v:?} is not Delaunay: point {far} is in conflict"));
            }
        }
    }
    let repeated: Vec<bool> = {
        let mut r = vec![false; pts.len()];
        for d in &dt.duplicates {
            if (d.point as usize) < r.len() {
                r[d.point as usize] = true;
            }
        }
        r
    };
    for (i, (&u, &r)) in used.iter().zip(&repeated).enumerate() {
        if u == r {
            say(format!(
                "point {i} is {}",
                if u {
                    "both a vertex and reported repeated"
                } else {
                    "neither a vertex nor reported repeated"
                }
            ));
        }
    }
    for d in &dt.duplicates {
        let (p, w) = (d.point as usize, d.vertex as usize);
        if p >= pts.len() || w >= pts.len() || pts[p] != pts[w] || !used[w] {
            say(format!("repeat {d:?} does not repeat a vertex"));
        }
    }
    // Euler characteristic of the triangulated 3-sphere (the infinite vertex
    // included): V - E + F - T = 0 with F = 2T.
    let vertices = used.iter().filter(|&&u| u).count() + 1;
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(nt * 6);
    for v in &dt.tets {
        for i in 0..4 {
            for j in i + 1..4 {
                edges.push((v[i].min(v[j]), v[i].max(v[j])));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let chi = vertices as i64 - edges.len() as i64 + 2 * nt as i64 - nt as i64;
    if chi != 0 {
        say(format!("V - E + F - T = {chi}, not 0: the tetrahedra do not tile space once"));
    }
    if more > 0 {
        problems.push(format!("... and {more} more problems"));
    }
    problems
}
