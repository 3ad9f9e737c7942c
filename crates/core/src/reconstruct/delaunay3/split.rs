//! Two threads without locks: split the points at a plane, tetrahedralize each half
//! alone with the serial insertion, then redo the border.
//!
//! The points (internal numbers, the global BRIO order) are split by the plane
//! `x_k = m` across the longest axis at about the median into a low half `A`
//! (`x_k <= m`) and a high half `B` (`x_k >= m`); the tie on the plane is broken by the
//! perturbation index, so every point is in exactly one. Both halves are built at once
//! (`rayon::join`) in the global order restricted to them (still random rounds, each
//! in Hilbert order) with the global perturbation keys, so each is the Delaunay
//! tetrahedralization of its half of the same perturbed point set.
//!
//! A finite tetrahedron of `DT(A)` whose circumball lies certainly below the plane
//! (its highest point `c_k + r` under `m` by more than a bound on the rounding
//! error; in doubt it is not) is *good*: its ball holds no point of `B`, so it is a
//! tetrahedron of `DT(P)`. Likewise above for `B`. Hull tetrahedra are never good.
//! `S`, the corners of the tetrahedra that are not good (a thin slab along the plane
//! and the halves' hull vertices), holds every corner of every tetrahedron of `DT(P)`
//! that is not good in a half: for one with corners on both sides, its part `s` in
//! `A` is a Delaunay simplex of `A`, the centres of the balls through `s` empty of
//! `A` form a convex polyhedron whose vertices are the circumcentres of the
//! tetrahedra of `DT(A)` around `s` (unbounded on the hull), and `c_k + r`, convex in
//! the centre, reaches the plane there, so one of those tetrahedra is not good.
//!
//! Then `DT(S)`, serially. Its tetrahedra that belong to `DT(P)` fill exactly what the
//! good ones leave: those with corners on both sides (they cross the gap along the
//! plane that no good tetrahedron reaches, so they overlap what is left), and those
//! with all corners in one half that are tetrahedra of that half's triangulation not
//! good there (looked up by their sorted corners). The faces between a good
//! tetrahedron and one that is not are matched to the kept tetrahedra of `DT(S)` by
//! their corners. The records go to the canonical `finish` as they are, so the output
//! is the serial one byte for byte.
//!
//! Before the last BRIO round (an eighth of the points, a random sample) both halves
//! stop and the border of the sample's halves is counted: above [`MAX_BORDER`] of the
//! sample (points on surfaces around large voids, where balls across the plane are
//! large: half the tunnel network's points; small clouds) the split is given up.
//! `None` then, or when a half or `S` has no volume: the caller uses the locking
//! scheme ([`super::parallel`]).

use super::hash::{Map, Set};
use super::insert::{self, FACES, Geometry, INF, NONE, Scratch, VecStore, is_free};
use super::predicates::P;
use rayon::prelude::*;

/// The most of the sample's points the border may hold (measured: uniform points 8 %
/// of the 125,000 sampled of 1M, 15 % of 200k's 25,000, 25 % of 50k's, 34 % of 20k's;
/// the tunnel network's surfaces 56 % of 37,418).
pub const MAX_BORDER: f64 = 0.2;

/// The merged records: the two halves' stores and `DT(S)`'s one after another,
/// neighbours numbered across all three; tetrahedra left out are free slots.
pub struct Merged {
    parts: [Vec<[u32; 8]>; 3],
    off: [usize; 3],
}

impl super::Records for Merged {
    fn count(&self) -> usize {
        self.off[2] + self.parts[2].len()
    }
    #[inline]
    fn record(&self, t: usize) -> [u32; 8] {
        if t < self.off[1] {
            self.parts[0][t]
        } else if t < self.off[2] {
            self.parts[1][t - self.off[1]]
        } else {
            self.parts[2][t - self.off[2]]
        }
    }
}

/// One half built and sorted into good tetrahedra and the rest.
struct Half {
    tets: Vec<[u32; 8]>,
    good: Vec<bool>,
    /// The live tetrahedra that are not good.
    bad_list: Vec<u32>,
    /// Whether each vertex (internal number) is a corner of a tetrahedron not good.
    mark: Vec<bool>,
    /// The tetrahedra not good, by [`super::sort_key`].
    bad: Set<u128>,
    dups: Vec<(u32, u32)>,
}

/// Build on two threads as the module says; `None` when a half or the border has no
/// volume, or the sample's border holds more than `max_border` of its points
/// ([`MAX_BORDER`] for [`super::delaunay3`]).
pub fn build(g: &Geometry, rounds: &[usize], max_border: f64) -> Option<(Merged, Vec<(u32, u32)>)> {
    let n = g.pts.len();
    // The longest axis of the bounding box.
    let (lo, hi) = g
        .pts
        .par_iter()
        .with_min_len(1 << 14)
        .fold(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(mut lo, mut hi), p| {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
                (lo, hi)
            },
        )
        .reduce(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(a, b), (c, d)| {
                (std::array::from_fn(|k| a[k].min(c[k])), std::array::from_fn(|k| b[k].max(d[k])))
            },
        );
    let k = (0..3).max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j]))).unwrap_or(0);
    // The pivot: the median of a sample (the points are in random rounds already),
    // ordered by coordinate then perturbation index, so ties are split too.
    let less = |a: u32, b: u32| {
        let (pa, pb) = (g.pts[a as usize][k], g.pts[b as usize][k]);
        pa.total_cmp(&pb).then(g.ids[a as usize].cmp(&g.ids[b as usize]))
    };
    let step = (n / 16_384).max(1);
    let mut sample: Vec<u32> = (0..n as u32).step_by(step).collect();
    let mid = sample.len() / 2;
    let (_, &mut pivot, _) = sample.select_nth_unstable_by(mid, |&a, &b| less(a, b));
    let m = g.pts[pivot as usize][k];
    let low: Vec<bool> = (0..n as u32)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|v| less(v, pivot) == std::cmp::Ordering::Less)
        .collect();
    // The halves up to the last round (an eighth of the points, a random sample): if
    // the border of the sample's halves holds too many of its points (large empty
    // balls across the plane: points on surfaces around voids), redoing it would cost
    // more than the split saves.
    let cut = rounds[rounds.len().saturating_sub(2)];
    let (a, b) = rayon::join(|| start(g, &low, true, cut), || start(g, &low, false, cut));
    let (a, b) = (a?, b?);
    let ((.., ma, _), (.., mb, _)) = rayon::join(
        || classify(g, &a.store.tets, cut, true, k, m),
        || classify(g, &b.store.tets, cut, false, k, m),
    );
    let sampled = ma.iter().zip(&mb).filter(|&(&x, &y)| x || y).count();
    if sampled as f64 > max_border * cut as f64 {
        return None;
    }
    let (mut a, mut b) = rayon::join(|| complete(g, a, true, k, m), || complete(g, b, false, k, m));

    // The border: every corner of a tetrahedron not good, in the global order.
    let border: Vec<u32> = (0..n as u32).filter(|&v| a.mark[v as usize] || b.mark[v as usize]).collect();
    let quad = super::quad_in(g.pts, border.len(), |i| border[i]).ok()?;
    let mut store = VecStore::default();
    store.tets.reserve(border.len() * 7 + 16);
    let hint = insert::first_tet(&mut store, g, quad);
    let mut s = Scratch::new(0x2545_F491_4F6C_DD1D);
    let rest: Vec<u32> = border.into_iter().filter(|v| !quad.contains(v)).collect();
    let (mut dups, mut refused) = (Vec::new(), Vec::new());
    insert::insert_all(&mut store, &mut s, g, &rest, hint, &mut dups, &mut refused);
    debug_assert!(refused.is_empty() && dups.is_empty(), "the border's insertion refused a point");
    let mut st = store.tets;
    // Which of DT(S)'s tetrahedra are DT(P)'s.
    let keep: Vec<bool> = st
        .par_iter()
        .with_min_len(1 << 12)
        .map(|r| {
            if is_free(r) {
                return false;
            }
            let mut sides = r[..4].iter().filter(|&&x| x != INF).map(|&x| low[x as usize]);
            let first = sides.next().unwrap_or(true);
            if sides.any(|l| l != first) {
                return true;
            }
            let key = super::sort_key(r);
            if first { a.bad.contains(&key) } else { b.bad.contains(&key) }
        })
        .collect();

    // Neighbours numbered across the three stores.
    let off = [0, a.tets.len(), a.tets.len() + b.tets.len()];
    let shift = |tets: &mut Vec<[u32; 8]>, by: usize| {
        let by = by as u32;
        tets.par_iter_mut().with_min_len(1 << 12).for_each(|r| {
            for x in &mut r[4..] {
                *x = x.wrapping_add(by);
            }
        });
    };
    shift(&mut b.tets, off[1]);
    shift(&mut st, off[2]);
    // The kept tetrahedra's faces towards ones left out: each meets a good one.
    let mut faces: Map<u128, (u32, u8)> = Map::default();
    for (t, r) in st.iter().enumerate() {
        if !keep[t] {
            continue;
        }
        for f in 0..4 {
            if !keep[r[4 + f] as usize - off[2]] {
                faces.insert(face_key(r, f), (t as u32, f as u8));
            }
        }
    }
    for (h, o) in [(&mut a, off[0]), (&mut b, off[1])] {
        for &t in &h.bad_list {
            let t = t as usize;
            let r = h.tets[t];
            for f in 0..4 {
                let nl = r[4 + f] as usize - o;
                if !h.good[nl] {
                    continue;
                }
                let j = (0..4).find(|&j| h.tets[nl][4 + j] as usize == t + o);
                let Some((j, (s, fs))) = j.and_then(|j| Some((j, faces.remove(&face_key(&h.tets[nl], j))?)))
                else {
                    debug_assert!(false, "a good tetrahedron's face towards the border is not in DT(S)");
                    return None;
                };
                h.tets[nl][4 + j] = (off[2] + s as usize) as u32;
                st[s as usize][4 + usize::from(fs)] = (o + nl) as u32;
            }
        }
    }
    if !faces.is_empty() {
        debug_assert!(false, "{} faces of the border found no good tetrahedron", faces.len());
        return None;
    }
    // Leave out what is not DT(P)'s.
    for h in [&mut a, &mut b] {
        for &t in &h.bad_list {
            let r = &mut h.tets[t as usize];
            r[0] = NONE;
            r[1] = NONE;
        }
    }
    for (r, &kept) in st.iter_mut().zip(&keep) {
        if !kept {
            r[0] = NONE;
            r[1] = NONE;
        }
    }
    a.dups.append(&mut b.dups);
    Some((Merged { parts: [a.tets, b.tets, st], off }, a.dups))
}

/// A half inserted up to the sample's end: the store and what is left to insert.
struct Partial {
    store: VecStore,
    s: Scratch,
    hint: u32,
    rest: Vec<u32>,
    dups: Vec<(u32, u32)>,
}

/// Start the half `low[v] == side`: its points before `cut` (internal numbers; on
/// its own thread).
fn start(g: &Geometry, low: &[bool], side: bool, cut: usize) -> Option<Partial> {
    let n = g.pts.len();
    let list: Vec<u32> = (0..n as u32).filter(|&v| low[v as usize] == side).collect();
    let quad = super::quad_in(g.pts, list.len(), |i| list[i]).ok()?;
    let mut store = VecStore::default();
    store.tets.reserve(list.len() * 7 + 16);
    let hint = insert::first_tet(&mut store, g, quad);
    let mut s = Scratch::new(0x2545_F491_4F6C_DD1D);
    let mut rest: Vec<u32> = list.into_iter().filter(|v| !quad.contains(v)).collect();
    let early = rest.partition_point(|&v| (v as usize) < cut);
    let (mut dups, mut refused) = (Vec::new(), Vec::new());
    let hint = insert::insert_all(&mut store, &mut s, g, &rest[..early], hint, &mut dups, &mut refused);
    debug_assert!(refused.is_empty(), "serial insertion refused");
    rest.drain(..early);
    Some(Partial { store, s, hint, rest, dups })
}

/// Insert the rest of a started half and sort its tetrahedra (on its own thread).
fn complete(g: &Geometry, mut p: Partial, side: bool, k: usize, m: f64) -> Half {
    let mut refused = Vec::new();
    insert::insert_all(&mut p.store, &mut p.s, g, &p.rest, p.hint, &mut p.dups, &mut refused);
    debug_assert!(refused.is_empty(), "serial insertion refused");
    let tets = p.store.tets;
    let (good, bad_list, mark, bad) = classify(g, &tets, g.pts.len(), side, k, m);
    Half { tets, good, bad_list, mark, bad, dups: p.dups }
}

/// Which of `tets` are good, the live ones that are not (their slots, their corners
/// below `n`, their keys by [`super::sort_key`]).
fn classify(
    g: &Geometry,
    tets: &[[u32; 8]],
    n: usize,
    side: bool,
    k: usize,
    m: f64,
) -> (Vec<bool>, Vec<u32>, Vec<bool>, Set<u128>) {
    let mut good = vec![false; tets.len()];
    let mut bad_list = Vec::new();
    let mut mark = vec![false; n];
    let mut bad = Set::default();
    for (t, r) in tets.iter().enumerate() {
        if is_free(r) {
            continue;
        }
        let tv = [r[0], r[1], r[2], r[3]];
        if clear_of_plane(g, tv, k, m, side) {
            good[t] = true;
        } else {
            for &x in &tv {
                // The sample's halves may hold a first four from beyond it.
                if (x as usize) < n {
                    mark[x as usize] = true;
                }
            }
            bad.insert(super::sort_key(r));
            bad_list.push(t as u32);
        }
    }
    (good, bad_list, mark, bad)
}

/// Whether the circumball of finite tetrahedron `tv` lies certainly on its side of the
/// plane `x_k = m` (below it for `low`), beyond a bound on the floating-point error.
fn clear_of_plane(g: &Geometry, tv: [u32; 4], k: usize, m: f64, low: bool) -> bool {
    if tv.contains(&INF) {
        return false;
    }
    let [a, b, c, d] = tv.map(|v| g.pts[v as usize]);
    let sub = |p: P, q: P| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let cross =
        |p: P, q: P| [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    let dot = |p: P, q: P| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let (ba, ca, da) = (sub(b, a), sub(c, a), sub(d, a));
    let (lb, lc, ld) = (dot(ba, ba), dot(ca, ca), dot(da, da));
    let (x1, x2, x3) = (cross(ca, da), cross(da, ba), cross(ba, ca));
    let den = 2.0 * dot(ba, x1);
    if den.is_nan() || den <= 0.0 {
        return false;
    }
    let off: P = std::array::from_fn(|i| (x1[i] * lb + x2[i] * lc + x3[i] * ld) / den);
    let r = dot(off, off).sqrt();
    let l = lb.max(lc).max(ld).sqrt();
    // Rounding: the numerators' error is a small multiple of eps l^4, the
    // denominator's of eps l^3 (a few dozen roundings each); 1024 is ample.
    let eps = f64::EPSILON;
    let err = 1024.0 * eps * l * l * l * (l + r) / den + 16.0 * eps * (a[k].abs() + m.abs() + r + l);
    if !err.is_finite() {
        return false;
    }
    let centre = a[k] + off[k];
    if low { centre + r + err < m } else { centre - r - err > m }
}

/// A face's corners (face `f` of record `r`), sorted and packed.
#[inline]
fn face_key(r: &[u32; 8], f: usize) -> u128 {
    let mut v = FACES[f].map(|i| r[i]);
    v.sort_unstable();
    (u128::from(v[0]) << 64) | (u128::from(v[1]) << 32) | u128::from(v[2])
}
