//! Parallel insertion by slabs, with no locks: each pass cuts the points still to
//! insert into one slab of space per thread (planes across one axis at the points'
//! quantiles), and thread `k` may touch only the tetrahedra whose finite corners all
//! lie in slab `k`. Ownership is a property of the corners' coordinates, so no thread
//! ever writes a lock: a touch costs a few comparisons on coordinates the predicates
//! load anyway, where a compare-and-swap per tetrahedron (Geogram's scheme, CGAL's
//! lock grid) stalls the pipeline on every cache miss.
//!
//! Why no two threads touch one tetrahedron: a new tetrahedron joins the new point
//! (in the slab) to a facet of a tetrahedron the thread owns, so it is owned too;
//! every tetrahedron a thread reads is its own or a neighbour of its own (the walk
//! and the conflict search step across faces), and a neighbour shares three corners
//! with it, so no other thread can own and change it meanwhile. An insertion that
//! meets a tetrahedron outside its slab (one across the planes) has changed nothing
//! and is deferred.
//!
//! The early BRIO rounds are inserted serially. In each later round the first pass
//! cuts across one axis; the points it deferred lie near the planes and the next pass
//! cuts them across another axis, so few are left for the last, serial pass. Because
//! the perturbed Delaunay tetrahedralization is unique, the result is the serial one,
//! whatever the interleaving.

use super::insert::{self, Geometry, INF, NONE, Outcome, Scratch, Store, VecStore, insert_all};
use super::predicates::P;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Passes smaller than this per thread are inserted serially.
const MIN_RUN: usize = 4096;

/// Tetrahedra reserved per point to insert (a uniform cloud makes about 6.5).
const PER_POINT: usize = 8;

/// Parallel passes per round (one axis each) before the serial remainder.
const PASSES: usize = 3;

/// Points of a run tried for a walk's first tetrahedron in the slab.
const START_TRIES: usize = 64;

/// Tetrahedra in a shared array of atomic words: per slot the corners then the
/// neighbours, as in [`VecStore`]. Relaxed loads and stores: the slabs keep threads
/// apart, the atomics only make the sharing well defined.
struct Shared {
    tets: Vec<[AtomicU32; 8]>,
}

const FREE: [u32; 8] = [NONE; 8];

impl Shared {
    /// The serial store's tetrahedra (same allocation), with room for `capacity`.
    fn from_vec(store: VecStore, capacity: usize) -> Shared {
        let mut tets: Vec<[AtomicU32; 8]> = store.tets.into_iter().map(|r| r.map(AtomicU32::new)).collect();
        if capacity > tets.len() {
            tets.resize_with(capacity, || FREE.map(AtomicU32::new));
        }
        Shared { tets }
    }

    fn capacity(&self) -> usize {
        self.tets.len()
    }

    fn grow(&mut self, capacity: usize) {
        if capacity > self.capacity() {
            self.tets.resize_with(capacity, || FREE.map(AtomicU32::new));
        }
    }

    fn into_vec(self, len: usize) -> VecStore {
        let mut tets: Vec<[u32; 8]> = self.tets.into_iter().map(|r| r.map(AtomicU32::into_inner)).collect();
        tets.truncate(len);
        VecStore { tets, free: Vec::new() }
    }

    fn alive(&self, t: u32) -> bool {
        let r = &self.tets[t as usize];
        r[0].load(Ordering::Relaxed) != NONE || r[1].load(Ordering::Relaxed) != NONE
    }
}

/// A slab: points with `lo <= p[axis] < hi`.
#[derive(Clone, Copy)]
struct Slab {
    axis: usize,
    lo: f64,
    hi: f64,
}

impl Slab {
    const ALL: Slab = Slab { axis: 0, lo: f64::NEG_INFINITY, hi: f64::INFINITY };

    #[inline]
    fn holds(&self, p: &P) -> bool {
        let c = p[self.axis];
        c >= self.lo && c < self.hi
    }
}

/// One thread's view of the shared store: it may touch the tetrahedra of its slab.
struct ThreadStore<'a> {
    sh: &'a Shared,
    pts: &'a [P],
    slab: Slab,
    /// Free slots this thread owns (reachable by nobody).
    pool: Vec<u32>,
}

impl ThreadStore<'_> {
    /// Whether every finite corner of `t` lies in this thread's slab.
    fn owns(&self, t: u32) -> bool {
        self.may_touch(&self.verts(t))
    }
}

impl Store for ThreadStore<'_> {
    #[inline]
    fn verts(&self, t: u32) -> [u32; 4] {
        let w = &self.sh.tets[t as usize];
        [
            w[0].load(Ordering::Relaxed),
            w[1].load(Ordering::Relaxed),
            w[2].load(Ordering::Relaxed),
            w[3].load(Ordering::Relaxed),
        ]
    }
    #[inline]
    fn nbr(&self, t: u32, f: usize) -> u32 {
        self.sh.tets[t as usize][4 + (f & 3)].load(Ordering::Relaxed)
    }
    #[inline]
    fn write(&mut self, t: u32, v: [u32; 4], n: [u32; 4]) {
        let w = &self.sh.tets[t as usize];
        for k in 0..4 {
            w[k].store(v[k], Ordering::Relaxed);
            w[4 + k].store(n[k], Ordering::Relaxed);
        }
    }
    #[inline]
    fn set_nbr(&mut self, t: u32, f: usize, n: u32) {
        self.sh.tets[t as usize][4 + (f & 3)].store(n, Ordering::Relaxed);
    }
    #[inline(always)]
    fn may_touch(&self, tv: &[u32; 4]) -> bool {
        tv.iter().all(|&x| x == INF || self.slab.holds(&self.pts[x as usize]))
    }
    #[inline]
    fn reserve(&mut self, count: usize) -> bool {
        self.pool.len() >= count
    }
    #[inline]
    fn take(&mut self) -> u32 {
        // After `reserve`: the pool is not empty.
        self.pool.pop().unwrap_or(NONE)
    }
    #[inline]
    fn free(&mut self, t: u32) {
        let w = &self.sh.tets[t as usize];
        w[0].store(NONE, Ordering::Relaxed);
        w[1].store(NONE, Ordering::Relaxed);
        self.pool.push(t);
    }
    fn slots(&self) -> usize {
        self.sh.capacity()
    }
}

/// What one thread did in a parallel pass.
struct RunResult {
    pool: Vec<u32>,
    deferred: Vec<u32>,
    dups: Vec<(u32, u32)>,
    scratch: Scratch,
    hint: u32,
}

/// Slab boundaries across `axis` cutting `pending` into `threads` parts of about
/// equal count: `threads - 1` increasing values.
fn cuts(g: &Geometry, pending: &[u32], axis: usize, threads: usize) -> Vec<f64> {
    let mut c: Vec<f64> = pending.iter().map(|&v| g.pts[v as usize][axis]).collect();
    let mut out = Vec::with_capacity(threads - 1);
    let mut lo = 0;
    for k in 1..threads {
        let at = pending.len() * k / threads;
        if at <= lo || at >= c.len() {
            continue;
        }
        let (_, x, _) = c[lo..].select_nth_unstable_by(at - lo, f64::total_cmp);
        out.push(*x);
        lo = at;
    }
    out.dedup();
    out
}

/// Build on `threads` threads. `rounds` are the BRIO rounds' boundaries.
pub fn build(g: &Geometry, quad: [u32; 4], threads: usize, rounds: &[usize]) -> (VecStore, Vec<(u32, u32)>) {
    let n = g.pts.len();
    let mut dups = Vec::new();
    let mut deferred = Vec::new();
    // Serial start: every round too small to share out.
    let first_par =
        rounds.windows(2).position(|w| w[1] - w[0] >= MIN_RUN * threads).unwrap_or(rounds.len() - 1);
    let serial_end = rounds[first_par];
    let mut vstore = VecStore::default();
    // Room for everything, so the shared array takes this allocation as it is.
    vstore.tets.reserve(n * PER_POINT + 1024 * threads + 16);
    let mut hint = insert::first_tet(&mut vstore, g, quad);
    let mut s0 = Scratch::new(0x2545_F491_4F6C_DD1D);
    let early: Vec<u32> = (0..serial_end as u32).filter(|v| !quad.contains(v)).collect();
    hint = insert_all(&mut vstore, &mut s0, g, &early, hint, &mut dups, &mut deferred);
    if serial_end == n {
        return (vstore, dups);
    }
    // Free slots of the serial start go to thread 0.
    let mut pools: Vec<Vec<u32>> = vec![Vec::new(); threads];
    pools[0] = std::mem::take(&mut vstore.free);
    let mut next_fresh = vstore.tets.len();
    let mut sh = Shared::from_vec(vstore, next_fresh);
    let mut scratches: Vec<Scratch> =
        (0..threads).map(|k| Scratch::new(0x9E37_79B9 ^ (k as u64 + 1))).collect();
    scratches[0] = s0;
    for (r, w) in rounds[first_par..].windows(2).enumerate() {
        let mut pending: Vec<u32> = (w[0] as u32..w[1] as u32).filter(|v| !quad.contains(v)).collect();
        for pass in 0..PASSES {
            if pending.len() < MIN_RUN * threads {
                break;
            }
            // Internal indices run along the round's Hilbert curve: keep that order.
            pending.sort_unstable();
            let axis = (r + pass) % 3;
            let cut = cuts(g, &pending, axis, threads);
            let slabs: Vec<Slab> = (0..=cut.len())
                .map(|k| Slab {
                    axis,
                    lo: if k == 0 { f64::NEG_INFINITY } else { cut[k - 1] },
                    hi: cut.get(k).copied().unwrap_or(f64::INFINITY),
                })
                .collect();
            let mut runs: Vec<Vec<u32>> = vec![Vec::new(); slabs.len()];
            for &v in &pending {
                let c = g.pts[v as usize][axis];
                runs[cut.partition_point(|&x| x <= c)].push(v);
            }
            let mut left = Vec::new();
            // A start in each slab: walk (nothing else running) to points spread along
            // the run until one lands on a tetrahedron the slab owns (a run's first
            // points are where the curve crosses into the slab, at a plane), and begin
            // the run there.
            let mut starts = Vec::with_capacity(runs.len());
            for (k, run) in runs.iter_mut().enumerate() {
                let ts = ThreadStore { sh: &sh, pts: g.pts, slab: slabs[k], pool: Vec::new() };
                let tries = run.len().min(START_TRIES);
                let found = (0..tries)
                    .map(|i| run.len() * (2 * i + 1) / (2 * tries))
                    .map(|i| (i, walk_to(&ts, g, run[i], hint)))
                    .find(|&(_, t)| ts.owns(t));
                match found {
                    Some((i, t)) => {
                        run.rotate_left(i);
                        starts.push(t);
                    }
                    None => {
                        left.append(run);
                        starts.push(NONE);
                    }
                }
            }
            for (k, run) in runs.iter().enumerate() {
                give(&mut sh, &mut next_fresh, &mut pools[k], run.len() * PER_POINT + 1024);
            }
            let mut taken: Vec<(Vec<u32>, Scratch)> = pools
                .iter_mut()
                .zip(scratches.iter_mut())
                .take(runs.len())
                .map(|(p, s)| (std::mem::take(p), std::mem::replace(s, Scratch::new(0))))
                .collect();
            let shared = &sh;
            let results: Vec<RunResult> = taken
                .par_drain(..)
                .enumerate()
                .map(|(k, (pool, mut scratch))| {
                    let run = &runs[k];
                    let mut ts = ThreadStore { sh: shared, pts: g.pts, slab: slabs[k], pool };
                    let mut deferred = Vec::new();
                    let mut dups = Vec::new();
                    let mut hint = starts[k];
                    if hint != NONE {
                        for (i, &v) in run.iter().enumerate() {
                            let next = run.get(i + 1).map(|&w| &g.pts[w as usize]);
                            match insert::insert(&mut ts, &mut scratch, g, v, hint, next) {
                                Outcome::Inserted(t) => hint = t,
                                Outcome::Duplicate(w) => dups.push((v, w)),
                                // Nothing changed: the hint is still this thread's.
                                Outcome::Foreign => deferred.push(v),
                                Outcome::NoRoom => {
                                    deferred.extend_from_slice(&run[i..]);
                                    break;
                                }
                            }
                        }
                    }
                    RunResult { pool: ts.pool, deferred, dups, scratch, hint }
                })
                .collect();
            for (k, r) in results.into_iter().enumerate() {
                pools[k] = r.pool;
                scratches[k] = r.scratch;
                left.extend(r.deferred);
                dups.extend(r.dups);
                if r.hint != NONE {
                    hint = r.hint;
                }
            }
            pending = left;
        }
        // The rest on one thread (thread 0's pool; nobody else is running).
        pending.sort_unstable();
        give(&mut sh, &mut next_fresh, &mut pools[0], pending.len() * PER_POINT + 1024);
        let mut ts =
            ThreadStore { sh: &sh, pts: g.pts, slab: Slab::ALL, pool: std::mem::take(&mut pools[0]) };
        let mut stuck = Vec::new();
        hint = insert_all(&mut ts, &mut scratches[0], g, &pending, hint, &mut dups, &mut stuck);
        debug_assert!(stuck.is_empty(), "a lone thread was refused");
        pools[0] = ts.pool;
        hint = live_tet(&sh, hint);
    }
    (sh.into_vec(next_fresh), dups)
}

/// Top `pool` up to `want` free slots from the fresh end of the store.
fn give(sh: &mut Shared, next_fresh: &mut usize, pool: &mut Vec<u32>, want: usize) {
    if pool.len() < want {
        let more = want - pool.len();
        if sh.capacity() < *next_fresh + more {
            sh.grow(*next_fresh + more);
        }
        pool.extend(*next_fresh as u32..(*next_fresh + more) as u32);
        *next_fresh += more;
    }
}

/// Walk (read-only, nothing else running) from `from` to the tetrahedron that holds
/// point `v`, or a hull tetrahedron whose facet it sees.
fn walk_to(ts: &ThreadStore, g: &Geometry, v: u32, from: u32) -> u32 {
    let mut t = from;
    for _ in 0..1_000_000 {
        let tv = ts.verts(t);
        if let Some(i) = tv.iter().position(|&x| x == INF) {
            // Outside the hull: done if the point sees this facet, else step inside.
            if g.conflict(tv, v) {
                return t;
            }
            t = ts.nbr(t, i);
            continue;
        }
        let mut next = NONE;
        for f in 0..4 {
            let mut q = [&g.pts[v as usize]; 4];
            for k in 0..4 {
                if k != f {
                    q[k] = &g.pts[tv[k] as usize];
                }
            }
            if super::predicates::orient(q[0], q[1], q[2], q[3]) < 0 {
                next = ts.nbr(t, f);
                break;
            }
        }
        if next == NONE {
            return t;
        }
        t = next;
    }
    t
}

/// `t` if it is alive, else any live tetrahedron (nothing else running).
fn live_tet(sh: &Shared, t: u32) -> u32 {
    if (t as usize) < sh.capacity() && sh.alive(t) {
        return t;
    }
    (0..sh.capacity() as u32).find(|&t| sh.alive(t)).unwrap_or(0)
}
