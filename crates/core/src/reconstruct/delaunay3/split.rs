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
//! is the serial one byte for byte. What of `finish` needs no `DT(S)` runs beside it:
//! its keys and histograms of the halves while one thread builds `DT(S)`, its ordering
//! of the tetrahedra (by keys, from the corners alone) while one thread matches the
//! faces.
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

/// What [`build`] gives: the merged records, their canonical order and the repeats
/// found (internal numbers: the point, the vertex it repeats).
pub type Built = (Merged, super::Placed, Vec<(u32, u32)>);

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
pub fn build(g: &Geometry, rounds: &[usize], max_border: f64) -> Option<Built> {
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
    // Neighbours numbered across the three stores.
    let (la, lb) = (a.tets.len(), b.tets.len());
    let off = [0, la, la + lb];
    // `finish`'s keys and histograms of the halves (the good tetrahedra) on one
    // thread while the other builds DT(S), which they do not need; room past the
    // halves for DT(S)'s (calloc: untouched pages cost nothing).
    let mut keys = vec![0u128; la + lb + border.len() * 8 + 64];
    let (ka, kb) = keys[..la + lb].split_at_mut(la);
    let (built, (mut hists, hb)) = rayon::join(
        || dt_border(g, &border, quad, &low, &a.bad, &b.bad),
        || {
            rayon::join(
                || half_keys(n, &mut a.tets, &a.good, 0, ka, 0),
                || half_keys(n, &mut b.tets, &b.good, off[1] as u32, kb, off[1]),
            )
        },
    );
    hists.extend(hb);
    let (mut st, keep) = built;
    // Every neighbour in DT(S)'s store shifted past the halves'.
    let by = off[2] as u32;
    st.par_iter_mut().with_min_len(1 << 12).for_each(|r| {
        for x in &mut r[4..] {
            *x = x.wrapping_add(by);
        }
    });
    // DT(S)'s keys: its kept tetrahedra.
    let count = off[2] + st.len();
    if keys.len() < count {
        keys.resize(count, 0);
    }
    keys.truncate(count);
    let hs =
        super::hist_of(n, &mut keys[off[2]..], |t| if keep[t] { super::sort_key(&st[t]) } else { u128::MAX });
    hists.push((off[2], count, hs));
    // The faces matched on one thread while the others order the tetrahedra by their
    // keys (the corners, which the matching does not change).
    let (linked, placed) = rayon::join(
        || link(&mut a, &mut b, &mut st, &keep, off),
        || super::place(n, super::Keyed { keys, hists }),
    );
    linked?;
    a.dups.append(&mut b.dups);
    Some((Merged { parts: [a.tets, b.tets, st], off }, placed, a.dups))
}

/// Link the kept tetrahedra of `DT(S)` (`st`, where `keep`) to the good ones of the
/// halves across the faces between them, and leave out (free) the rest; `off`: where
/// each store starts in the merged numbering. `None` if a face finds no twin.
fn link(a: &mut Half, b: &mut Half, st: &mut [[u32; 8]], keep: &[bool], off: [usize; 3]) -> Option<()> {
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
    for (h, o) in [(&mut *a, off[0]), (&mut *b, off[1])] {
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
    for h in [a, b] {
        for &t in &h.bad_list {
            let r = &mut h.tets[t as usize];
            r[0] = NONE;
            r[1] = NONE;
        }
    }
    for (r, &kept) in st.iter_mut().zip(keep) {
        if !kept {
            r[0] = NONE;
            r[1] = NONE;
        }
    }
    Some(())
}

/// `DT(S)` for the border `border` (its first four `quad`, in general position) and
/// which of its slots are `DT(P)`'s tetrahedra: those with corners on both sides and
/// those of one half not good there (in `bad_low`, `bad_high`).
fn dt_border(
    g: &Geometry,
    border: &[u32],
    quad: [u32; 4],
    low: &[bool],
    bad_low: &Set<u128>,
    bad_high: &Set<u128>,
) -> (Vec<[u32; 8]>, Vec<bool>) {
    let mut store = VecStore::default();
    store.tets.reserve(border.len() * 7 + 16);
    let hint = insert::first_tet(&mut store, g, quad);
    let mut s = Scratch::new(0x2545_F491_4F6C_DD1D);
    let rest: Vec<u32> = border.iter().copied().filter(|v| !quad.contains(v)).collect();
    let (mut dups, mut refused) = (Vec::new(), Vec::new());
    insert::insert_all(&mut store, &mut s, g, &rest, hint, &mut dups, &mut refused);
    debug_assert!(refused.is_empty() && dups.is_empty(), "the border's insertion refused a point");
    let st = store.tets;
    let keep = st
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
            if first { bad_low.contains(&key) } else { bad_high.contains(&key) }
        })
        .collect();
    (st, keep)
}

/// A half's part of `finish`'s first pass (`keys`: of its slots, the first `base`):
/// the good tetrahedra's keys, `u128::MAX` for the rest, histograms of last corners in
/// two parts in parallel; every neighbour shifted by `by` on the way.
fn half_keys(
    n: usize,
    tets: &mut [[u32; 8]],
    good: &[bool],
    by: u32,
    keys: &mut [u128],
    base: usize,
) -> Vec<(usize, usize, Vec<u32>)> {
    let per = tets.len().div_ceil(2).max(1);
    tets.par_chunks_mut(per)
        .zip(keys.par_chunks_mut(per))
        .zip(good.par_chunks(per))
        .enumerate()
        .map(|(c, ((tc, kc), gc))| {
            if by != 0 {
                for r in tc.iter_mut() {
                    for x in &mut r[4..] {
                        *x = x.wrapping_add(by);
                    }
                }
            }
            let first = base + c * per;
            let h = super::hist_of(n, kc, |i| if gc[i] { super::sort_key(&tc[i]) } else { u128::MAX });
            (first, first + kc.len(), h)
        })
        .collect()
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
        // Touch the corners of a tetrahedron a few slots on: their loads (scattered
        // points) then overlap this one's arithmetic instead of stalling it.
        if let Some(f) = tets.get(t + AHEAD) {
            for &x in &f[..4] {
                if let Some(p) = g.pts.get(x as usize) {
                    std::hint::black_box(p[0]);
                }
            }
        }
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

/// How far ahead [`classify`] touches the corners it will need.
const AHEAD: usize = 8;

/// Whether the circumball of finite tetrahedron `tv` lies certainly on its side of the
/// plane `x_k = m` (below it for `low`), beyond a bound on the floating-point error.
fn clear_of_plane(g: &Geometry, tv: [u32; 4], k: usize, m: f64, low: bool) -> bool {
    if tv.contains(&INF) {
        return false;
    }
    // By reference: copies of the points through the stack stall the loads after them.
    let [a, b, c, d] = tv.map(|v| &g.pts[v as usize]);
    let sub = |p: &P, q: &P| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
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
